"""The fleet report (Markdown): counts, distributions, the exceedances, the failed flights and,
after ``analyse``, the flights whose derivatives leave the fleet envelope."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from neurofuzzy.fleet.envelope import FleetEnvelope

__all__ = ["fleet_report", "write_report", "DISTRIBUTION_COLUMNS"]

#: Columns whose distribution over the flights the report gives, with their labels.
DISTRIBUTION_COLUMNS = {
    "max_F_bar": "max 1-km F-bar",
    "headwind_td_kt": "head wind at touchdown [kt]",
    "crosswind_td_kt": "crosswind at touchdown [kt, from the left +]",
    "downdraft_td_kt": "downdraft at touchdown [kt]",
    "nis_max": "largest mean NIS",
    "observability_median": "sideslip/crosswind observability (median)",
    "trajectory_rms_m": "trajectory vs GPS [m RMS]",
    "duration_s": "record length [s]",
    "seconds": "task time [s]",
}


def _number(value, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)) or value is pd.NA:
        return ""
    if isinstance(value, (float, np.floating)):
        return f"{value:.{digits}g}"
    return str(value)


def _table(frame: pd.DataFrame) -> list[str]:
    """A Markdown table (cells with ``|`` escaped)."""
    if frame.empty:
        return ["(none)"]
    head = "| " + " | ".join(map(str, frame.columns)) + " |"
    rule = "|" + "|".join("---" for _ in frame.columns) + "|"
    body = ["| " + " | ".join(_number(v).replace("|", "\\|") for v in row) + " |"
            for row in frame.itertuples(index=False)]
    return [head, rule, *body]


def _distributions(ok: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for (aircraft,), group in ok.groupby(["aircraft"], sort=True):
        for column, label in DISTRIBUTION_COLUMNS.items():
            v = pd.to_numeric(group[column], errors="coerce").dropna().to_numpy(float)
            if not len(v):
                continue
            q = np.quantile(v, [0.0, 0.25, 0.5, 0.75, 1.0])
            rows.append({"aircraft": aircraft, "quantity": label, "flights": len(v), "min": q[0], "25 %": q[1],
                         "median": q[2], "75 %": q[3], "max": q[4]})
    return pd.DataFrame(rows)


def fleet_report(table: pd.DataFrame, stage: str, *, not_run: list[str] = (),
                 envelope: FleetEnvelope | None = None) -> str:
    """The report's Markdown text for a fleet table (:mod:`neurofuzzy.fleet.table`)."""
    ok = table[table["status"] == "ok"]
    failed = table[table["status"] == "failed"]
    threshold = ok["F_bar_threshold"].dropna()
    above = ok[ok["n_exceedances"].fillna(0) > 0].sort_values("max_F_bar", ascending=False)
    lines = [f"# Fleet report: {stage}", "",
             f"{len(table)} flight(s) with a result: {len(ok)} ok, {len(failed)} failed"
             + (f"; {len(not_run)} not run yet (interrupted; a rerun resumes)" if not_run else "") + ".",
             f"{len(above)} flight(s) exceed the 1-km F-bar threshold"
             + (f" {threshold.iloc[0]:g}" if len(threshold) else "") + ".", ""]
    by_type = ok.groupby("aircraft").size()
    if len(by_type):
        lines += ["Aircraft types: " + ", ".join(f"{k} ({v})" for k, v in by_type.items()) + ".", ""]
    lines += ["## Windshear exceedances", "",
              "Flights whose 1-km averaged F factor (Eqs. 11-12, from the estimated wind) exceeds the "
              "threshold, largest first.", ""]
    lines += _table(above[["flight", "aircraft", "max_F_bar", "t_max_F_bar_s", "before_touchdown_max_F_bar_s",
                           "height_max_F_bar_ft", "exceedances"]].rename(columns={
                               "before_touchdown_max_F_bar_s": "s before touchdown",
                               "height_max_F_bar_ft": "height [ft]", "t_max_F_bar_s": "t [s]"}))
    lines += ["", "## Distributions", "", "Over the flights that completed, per aircraft type.", ""]
    lines += _table(_distributions(ok))
    health = ok[(ok["filter_warnings"].fillna(0) > 0) | ok["observability_warning"].fillna(False)
                | (ok["quality_flags"].fillna(0) > 0) | (ok["plausibility_certain"].fillna(0) > 0)
                | (ok["plausibility_suspect"].fillna(0) > 0)]
    lines += ["", "## Filter health and data quality", "",
              "Flights with filter warnings (NIS above its limit, gated outliers), an observability warning, "
              "spikes or stuck stretches, or plausibility findings.", ""]
    lines += _table(health[["flight", "nis_max", "nis_max_channel", "filter_warnings", "observability_warning",
                            "quality_flags", "quality_channels", "plausibility_certain", "plausibility_suspect",
                            "plausibility_findings"]])
    lines += ["", "## Failed flights", ""]
    lines += _table(failed[["flight", "path", "failed_stage", "error_type", "error"]])
    if not_run:
        lines += ["", "## Not run yet", "", ", ".join(not_run)]
    if envelope is not None:
        flagged = envelope.flights[envelope.flights["outside"] > 0].sort_values("outside", ascending=False)
        lines += ["", "## Fleet envelope", "",
                  f"Derivatives binned by alpha, beta and h/b; the envelope of each bin is the median and "
                  f"band over the normal flights (no exceedance): {len(envelope.envelope)} bin(s) with an "
                  f"envelope. Flights with values outside it (envelope.parquet, deviations.parquet):", ""]
        lines += _table(flagged[["flight", "aircraft", "normal", "compared", "outside", "max_abs_z", "worst"]])
    return "\n".join(lines) + "\n"


def write_report(out: str | Path, table: pd.DataFrame, stage: str, *, not_run: list[str] = (),
                 envelope: FleetEnvelope | None = None) -> Path:
    """Write :func:`fleet_report` as ``out/report_<stage>.md``; returns its path."""
    path = Path(out) / f"report_{stage}.md"
    path.write_text(fleet_report(table, stage, not_run=list(not_run), envelope=envelope))
    return path
