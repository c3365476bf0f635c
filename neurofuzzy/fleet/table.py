"""The fleet table: one row per flight, in Parquet (pyarrow) and CSV, with one fixed schema.

Columns (units in the names; ``td``: at touchdown; winds in runway axes as in the state table:
head wind, crosswind from the left positive, downdraft positive):

=============================  ==================================================================
flight, path, stage            the flight's name, its FDR file, ``screen`` or ``analyse``
status, failed_stage, error    ``ok`` or ``failed``; the stage that failed; its one-line error
error_type                     the exception's class (``FilterDivergenceError``, ``ValueError``...)
input_sha256, config_sha256    the FDR file's digest and the resolved config's (resume keys)
aircraft, aircraft_config      the record's aircraft type (else the config's); the config's name
runway_heading_deg             true, as the record was read
field_elevation_ft             as the record was read
duration_s, touchdown_time_s   the record's span; touchdown on its time base (empty: none)
max_F_bar, t_max_F_bar_s       the largest 1-km F-bar (Eq. 12) and where: time,
before_touchdown_max_F_bar_s   ... seconds before touchdown,
height_max_F_bar_ft            ... and the CG height above the runway there
F_bar_threshold                the alert threshold (``windshear.threshold``)
n_exceedances, exceedances     stretches above it: ``start-end s (peak F-bar)``; ``; ``-separated
headwind_td_kt, crosswind_td_kt, downdraft_td_kt, wind_speed_td_kt, wind_from_td_deg
nis_max, nis_max_channel       the largest mean normalised innovation squared and its channel
filter_warnings                FilterWarnings (NIS divergence suspected, gated outliers)
observability_warning          an ObservabilityWarning (sideslip/crosswind not separable)
outliers                       innovations gated as outliers
observability_median           median sideslip/crosswind observability; ``separable``
trajectory_rms_m               integrated trajectory against GPS
quality_flags, quality_channels  spikes and stuck stretches (:mod:`neurofuzzy.flight.quality`)
plausibility_certain, plausibility_suspect, plausibility_findings  cross-checks
                               (:mod:`neurofuzzy.flight.plausibility`)
warnings                       distinct warnings of the flight's stages
r2_val_min, r2_val_min_model   ``analyse``: the weakest model's held-out R^2 and which it is
run_dir, report                ``analyse``: the flight's run folder and report
derivative_rows                ``analyse``: rows of its derivatives along the path
seconds, cpu_seconds           the task's wall and CPU time (the worker process's, all threads)
worker, worker_peak_rss_mb     the worker process (host:pid) and its peak resident memory so far
                               (:data:`RUN_COLUMNS`: these differ between runs)
=============================  ==================================================================
"""

from __future__ import annotations

import os
from pathlib import Path

import pandas as pd

__all__ = ["COLUMNS", "RUN_COLUMNS", "fleet_table", "write_table", "read_table", "table_paths"]

_STRING, _FLOAT, _INT, _BOOL = "string", "Float64", "Int64", "boolean"
#: Every column and its pandas dtype (nullable: a failed flight leaves the data columns empty).
COLUMNS: dict[str, str] = {
    "flight": _STRING, "path": _STRING, "stage": _STRING, "status": _STRING, "failed_stage": _STRING,
    "error": _STRING, "error_type": _STRING, "input_sha256": _STRING, "config_sha256": _STRING,
    "aircraft": _STRING, "aircraft_config": _STRING, "runway_heading_deg": _FLOAT, "field_elevation_ft": _FLOAT,
    "duration_s": _FLOAT, "touchdown_time_s": _FLOAT,
    "max_F_bar": _FLOAT, "t_max_F_bar_s": _FLOAT, "before_touchdown_max_F_bar_s": _FLOAT,
    "height_max_F_bar_ft": _FLOAT, "F_bar_threshold": _FLOAT, "n_exceedances": _INT, "exceedances": _STRING,
    "headwind_td_kt": _FLOAT, "crosswind_td_kt": _FLOAT, "downdraft_td_kt": _FLOAT, "wind_speed_td_kt": _FLOAT,
    "wind_from_td_deg": _FLOAT,
    "nis_max": _FLOAT, "nis_max_channel": _STRING, "filter_warnings": _INT, "observability_warning": _BOOL,
    "outliers": _INT, "observability_median": _FLOAT, "separable": _BOOL, "trajectory_rms_m": _FLOAT,
    "quality_flags": _INT, "quality_channels": _STRING, "plausibility_certain": _INT,
    "plausibility_suspect": _INT, "plausibility_findings": _STRING, "warnings": _INT,
    "r2_val_min": _FLOAT, "r2_val_min_model": _STRING, "run_dir": _STRING, "report": _STRING,
    "derivative_rows": _INT,
    "seconds": _FLOAT, "cpu_seconds": _FLOAT, "worker": _STRING, "worker_peak_rss_mb": _FLOAT,
}
#: Columns that say how a task ran, not what it found: they differ between runs and workers.
RUN_COLUMNS = ("seconds", "cpu_seconds", "worker", "worker_peak_rss_mb")


def fleet_table(rows: list[dict]) -> pd.DataFrame:
    """The fleet table of ``rows`` (dicts from :func:`~neurofuzzy.fleet.tasks.run_flight`),
    sorted by flight, every column of :data:`COLUMNS` in its dtype (missing values empty)."""
    unknown = sorted({k for row in rows for k in row} - set(COLUMNS))
    if unknown:
        raise ValueError(f"fleet_table: unknown column(s) {unknown}; the schema is neurofuzzy.fleet.table.COLUMNS")
    table = pd.DataFrame([{c: row.get(c) for c in COLUMNS} for row in rows], columns=list(COLUMNS))
    table = table.astype(COLUMNS)
    return table.sort_values("flight", kind="stable").reset_index(drop=True)


def table_paths(out: str | Path, stage: str) -> dict[str, Path]:
    """Where :func:`write_table` puts the table of ``stage``: ``parquet`` and ``csv``."""
    out = Path(out)
    return {"parquet": out / f"fleet_{stage}.parquet", "csv": out / f"fleet_{stage}.csv"}


def _replace(path: Path, write) -> None:
    """Write through a temporary file and rename it into place (readers never see half a file)."""
    tmp = path.with_name(f".{path.name}.tmp")
    write(tmp)
    os.replace(tmp, path)


def write_table(table: pd.DataFrame, out: str | Path, stage: str) -> dict[str, Path]:
    """Write the fleet table as ``fleet_<stage>.parquet`` and ``fleet_<stage>.csv`` in ``out``."""
    paths = table_paths(out, stage)
    _replace(paths["parquet"], lambda p: table.to_parquet(p, engine="pyarrow", index=False))
    _replace(paths["csv"], lambda p: table.to_csv(p, index=False))
    return paths


def read_table(path: str | Path) -> pd.DataFrame:
    """A fleet table back from its Parquet file, in the schema's dtypes."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"fleet table {path} does not exist")
    table = pd.read_parquet(path, engine="pyarrow")
    missing = sorted(set(COLUMNS) - set(table.columns))
    if missing:
        raise ValueError(f"{path}: not a fleet table: missing column(s) {missing}")
    return table[list(COLUMNS)].astype(COLUMNS)
