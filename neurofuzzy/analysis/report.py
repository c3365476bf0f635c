"""The run report: ``report.md`` and a self-contained ``report.html``, findings first, then the
paper's tables and figures, plus the CSVs behind them.

:func:`write_report` takes plain DataFrames, facts and figure paths (so a pipeline can call it),
writes every table as CSV next to the report under fixed names, then renders Markdown and HTML
from the same content: the Markdown shows images by relative path, the HTML embeds each PNG as a
``data:`` URI so that the one file can be mailed or opened anywhere. :func:`rebuild_report`
renders the report again from the CSVs and PNGs found in a run folder
(``python -m neurofuzzy report RUN_DIR``).

The first screen is the findings, in words and numbers, built from those files: the flight, the
windshear verdict (the 1-km F-bar of Eq. 12 against its threshold), the derivatives the tool calls
identified with their bands, what is not identified and why, and how the flight compares with the
paper's findings (directional stability, yaw damping, control effectiveness, ground effect).

Files in the run folder:

- ``table2_wind.csv`` (Table 2: wind along the path; ``*_true_*`` columns for a simulated flight),
  ``table3_models.csv`` (:data:`TABLE3_COLUMNS`), ``table4_derivatives.csv``
  (:data:`neurofuzzy.analysis.derivatives.TABLE4_COLUMNS`);
- ``report_flight.csv`` (``quantity``, ``value``, ``unit``), ``report_facts.csv`` (``key``,
  ``value``: what the findings need, e.g. ``aircraft``, ``phase``, ``touchdown_s``,
  ``windshear_threshold``), ``report_figures.csv`` (``file``, ``caption``), further tables as
  ``report_table_<name>.csv``, and series behind the figures as ``data_<name>.csv``.
"""

from __future__ import annotations

import base64
import html
import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from neurofuzzy._tables import first_ground_time
from neurofuzzy.analysis import figures
from neurofuzzy.analysis.derivatives import TABLE4_COLUMNS, evaluate
from neurofuzzy.analysis.figures import derivative_label
from neurofuzzy.analysis.section6 import (
    EXTRAPOLATION_COLUMNS,
    AnalysisConfig,
    ModelAnalysis,
    analyse_models,
    identifiability_columns,
)
from neurofuzzy.flight.frames import runway_components, wind_from_direction
from neurofuzzy.flight.units import DEG_PER_RAD, FOOT, KNOT

__all__ = [
    "TABLE3_COLUMNS",
    "TABLE_FILES",
    "FIGURE_CAPTIONS",
    "flight_summary",
    "flight_facts",
    "table2_with_truth",
    "write_report",
    "rebuild_report",
    "AnalysisConfig",
    "analysis_report",
    "render_analysis",
]

#: Columns of Table 3 (model accuracy), in order.
TABLE3_COLUMNS = ("coefficient", "model", "r2_train", "r2_val", "iterations", "seconds")
#: Fixed CSV names of the paper's tables.
TABLE_FILES = {"table2": "table2_wind.csv", "table3": "table3_models.csv", "table4": "table4_derivatives.csv"}
_FLIGHT_FILE = "report_flight.csv"
_FACTS_FILE = "report_facts.csv"
_FIGURES_FILE = "report_figures.csv"
_EXTRA_PREFIX = "report_table_"
_DATA_PREFIX = "data_"
_KT_PER_MPS = 1.0 / KNOT
_FT_PER_M = 1.0 / FOOT

#: Default caption of each figure file name the project writes (see ``analysis/figures.py`` and
#: ``flight/figures.py``); a model run's ``prediction.png`` is captioned from its folder name.
FIGURE_CAPTIONS: dict[str, str] = {
    "fig1_flight_data.png": "Time histories of the flight data: the recorded channels (dots) against the "
                            "compatibility check's estimates (lines), the instrument biases, body rates, controls, "
                            "engine speeds and reduced frequencies (cf. the paper's Fig. 1).",
    "fig2_trajectory.png": "Ground track integrated from the corrected flight data against GPS, with the wind "
                           "along it; height and the wind in runway axes against time (cf. Fig. 2).",
    "fig3_heading.png": "Heading, track angle and rudder against time (cf. Fig. 3).",
    "fig01_flight.png": "The flight: height of the CG above ground, true airspeed, angle of attack and "
                        "sideslip, and control deflections.",
    "fig05_coefficients.png": "Aerodynamic coefficients from the flight data (black) and as estimated by "
                              "the fuzzy-logic model (FLM) and the neural net (FFNN) over the airborne rows "
                              "(cf. Fig. 5).",
    "fig06_longitudinal_derivatives.png": "Longitudinal stability and control derivatives along the flight "
                                          "path about the instantaneous condition, FLM and FFNN with their 5-95 % "
                                          "ensemble bands, and the simulator's truth where known (cf. Fig. 6).",
    "fig07_lateral_derivatives.png": "Lateral-directional stability, damping and control derivatives along the "
                                     "flight path (Cnb, Cnr, Cndr, Clb, Clp, CYb), FLM and FFNN with their bands, "
                                     "and the truth where known (cf. Fig. 7).",
    "fig07b_oscillatory_derivatives.png": "Oscillatory derivatives of the FLM along the flight path by the "
                                          "small-amplitude oscillation method (k1 = 0.05, amplitude 2.5 deg, 1 deg "
                                          "near the envelope edge): (CNa)osc, (Cma)osc (Eqs. 8-9), the pitch damping "
                                          "Cmq + Cmadot and (Cnr)osc (Eq. 10).",
    "fig08_ground_effect_CN.png": "Normal-force coefficient C_N and (CNa)osc of the FLM against h/b at alpha = "
                                  "3 deg: static and dynamic ground effect, with and without sideslip; the band "
                                  "is the static case's (cf. Fig. 8).",
    "fig09_ground_effect_Cm.png": "Pitching-moment coefficient C_m and (Cma)osc of the FLM against h/b at "
                                  "alpha = 3 deg (cf. Fig. 9).",
    "fig10_ground_effect_Cmde.png": "Elevator effectiveness Cmde of the FLM against h/b at alpha = 3 deg "
                                    "(cf. Fig. 10).",
    "fig11_hysteresis.png": "Loops of C_y and C_n of the FLM in pure sideslip at two mean sideslips and "
                            "three reduced frequencies k2; clockwise loops mean positive, counterclockwise "
                            "negative beta-dot damping (cf. Fig. 11).",
    "fig12_windshear.png": "Head wind, crosswind and downdraft in knots (estimated; the truth in black "
                           "where known) and the F factor with its 1-km average against the threshold "
                           "(cf. Fig. 12).",
}
_MODEL_KINDS = {"flm": "FLM", "ffnn": "FFNN"}

#: Titles of known extra tables (``report_table_<name>.csv``).
_EXTRA_TITLES = {
    "identifiability": "Identifiability of the set-point derivatives",
    "hysteresis": "Hysteresis loops in pure sideslip",
    "ground_effect": "Ground effect at alpha = 3 deg",
    "not_applicable": "Analyses this flight holds nothing for",
    "windshear_exceedances": "Windshear exceedances",
    "extrapolation": "Where the analyses drive a model outside its training envelope",
}
#: The sign a derivative has on a stable, controllable transport (for the "implausible" flag).
_EXPECTED_SIGN = {"CNa": 1, "Cma": -1, "Cmde": -1, "CYb": -1, "Cnb": 1, "Cndr": -1, "Cnr": -1, "Clb": -1,
                  "Clp": -1}
#: An estimate this far from the truth [%] is flagged.
_ERROR_FLAG_PERCENT = 20.0
#: A Table-2 wind estimate this far from the truth (or, without one, the recorder) is flagged [kt].
_WIND_FLAG_KT = 5.0


def _number(value: float, digits: int = 4) -> str:
    """``value`` to ``digits`` significant digits, never "-0"."""
    if not math.isfinite(value):
        return "n/a"
    text = f"{value:.{digits}g}"
    return text[1:] if re.fullmatch(r"-0(\.0*)?", text) else text


def _touchdown(processed: pd.DataFrame, meta: Mapping[str, object]) -> float | None:
    """The touchdown time [s]: the record's (``meta["touchdown_time"]``), else the first ground row."""
    given = meta.get("touchdown_time")
    if given is not None and math.isfinite(float(given)):
        return float(given)
    return first_ground_time(processed)


def _phase(processed: pd.DataFrame, touchdown: float | None) -> str:
    """``"landing"`` where the flight touches down, else ``"climb"``/``"descent"`` by more than
    100 m of height gained or lost, else ``"flight"``."""
    if touchdown is not None:
        return "landing"
    rise = float(processed["h"].iloc[-1] - processed["h"].iloc[0])
    return "climb" if rise > 100.0 else "descent" if rise < -100.0 else "flight"


def flight_facts(processed: pd.DataFrame, meta: Mapping[str, object] | None = None) -> dict[str, str]:
    """What the findings and the title need of the flight: ``aircraft``, ``scenario``, ``source``,
    ``phase`` (landing, climb, descent, flight), ``touchdown_s``, ``runway_heading_deg`` (those
    known), as strings."""
    meta = dict(meta or {})
    touchdown = _touchdown(processed, meta)
    facts = {key: str(meta[key]) for key in ("aircraft", "scenario", "source") if meta.get(key) is not None}
    facts["phase"] = _phase(processed, touchdown)
    if touchdown is not None:
        facts["touchdown_s"] = repr(touchdown)
    if meta.get("runway_heading_deg") is not None:
        facts["runway_heading_deg"] = repr(float(meta["runway_heading_deg"]))
    return facts


def flight_summary(processed: pd.DataFrame, meta: Mapping[str, object] | None = None) -> pd.DataFrame:
    """What the reader needs to know of the flight: DataFrame with ``quantity``, ``value``, ``unit``.

    From the processed table (``t``, ``V``, ``h``, ``alpha``, ``beta``; ``airborne``, ``phi``
    where present) and ``meta`` (``aircraft``, ``scenario``, ``source``, ``touchdown_time`` [s],
    ``runway_heading_deg``; other keys are shown as they are). Speeds in kt, heights in ft,
    angles in deg (the report's units); angles over the airborne rows.
    """
    missing = [c for c in ("t", "V", "h", "alpha", "beta") if c not in processed.columns]
    if missing:
        raise ValueError(f"flight_summary: the processed table lacks the column(s) {missing}")
    meta = dict(meta or {})
    touchdown = _touchdown(processed, meta)
    named = {"aircraft": "aircraft", "scenario": "scenario (simulated)", "source": "FDR file"}
    rows: list[tuple[str, object, str]] = [(named[k], str(meta[k]), "") for k in named if meta.get(k) is not None]
    rows += [(str(k), str(v), "") for k, v in meta.items()
             if k not in named and k not in ("touchdown_time", "runway_heading_deg")]
    if meta.get("runway_heading_deg") is not None:
        rows.append(("runway heading", f"{float(meta['runway_heading_deg']):.0f}", "deg true"))
    t = processed["t"].to_numpy(dtype=np.float64)
    rows += [("phase", _phase(processed, touchdown), ""), ("samples", str(len(processed)), ""),
             ("start time", f"{t[0]:.2f}", "s"), ("duration", f"{t[-1] - t[0]:.2f}", "s")]
    if touchdown is not None:
        rows.append(("touchdown", f"{touchdown:.2f}", "s (time 0 in the figures)"))
    airborne = processed[processed["airborne"].astype(bool)] if "airborne" in processed.columns else processed
    if airborne.empty:
        airborne = processed
    h = processed["h"] * _FT_PER_M
    rows += [
        ("height of the CG above ground, first / last", f"{h.iloc[0]:.0f} / {h.iloc[-1]:.0f}", "ft"),
        ("true airspeed, min / max (airborne)",
         f"{airborne['V'].min() * _KT_PER_MPS:.0f} / {airborne['V'].max() * _KT_PER_MPS:.0f}", "kt"),
        ("angle of attack, min / max (airborne)",
         f"{airborne['alpha'].min() * DEG_PER_RAD:.1f} / {airborne['alpha'].max() * DEG_PER_RAD:.1f}", "deg"),
        ("sideslip, min / max (airborne)",
         f"{airborne['beta'].min() * DEG_PER_RAD:.1f} / {airborne['beta'].max() * DEG_PER_RAD:.1f}", "deg"),
    ]
    if "phi" in processed.columns:
        rows.append(("largest bank angle (airborne)", f"{airborne['phi'].abs().max() * DEG_PER_RAD:.1f}", "deg"))
    return pd.DataFrame(rows, columns=["quantity", "value", "unit"])


def table2_with_truth(table2: pd.DataFrame, truth: pd.DataFrame, runway_heading: float) -> pd.DataFrame:
    """Table 2 with the simulator's wind beside the estimate: ``WS_true_kt``, ``WD_true_deg``,
    ``Wx_true_kt``, ``Wy_true_kt`` at each row's ``t``, from the truth table (``t``, ``W_N``,
    ``W_E`` [m/s]) in the same runway axes (``runway_heading`` [rad]) as the estimate."""
    missing = [c for c in ("t", "W_N", "W_E") if c not in truth.columns]
    if missing:
        raise ValueError(f"table2_with_truth: the truth table lacks the column(s) {missing}")
    t = table2["t"].to_numpy(dtype=np.float64)
    w_n, w_e = (np.interp(t, truth["t"], truth[c]) for c in ("W_N", "W_E"))
    speed, frm = wind_from_direction(w_n, w_e)
    w_x, w_y, _ = runway_components(w_n, w_e, 0.0, runway_heading)
    out = table2.copy()
    for name, values in (("WS_true_kt", speed * _KT_PER_MPS), ("WD_true_deg", frm * DEG_PER_RAD),
                         ("Wx_true_kt", w_x * _KT_PER_MPS), ("Wy_true_kt", w_y * _KT_PER_MPS)):
        out[name] = values
    return out


@dataclass
class _Block:
    """One piece of report content: a title, heading, paragraph, list, table or figure.

    ``text`` may hold Markdown links ``[text](target)`` and ``**bold**``, rendered in both formats;
    ``anchor`` is the id a heading, table or figure is linked by."""

    kind: str
    text: str = ""
    table: pd.DataFrame | None = None
    path: str = ""
    anchor: str = ""
    items: tuple[str, ...] = ()


def _cell(value: object) -> str:
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (float, np.floating)):
        return _number(float(value))
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if value is None or (isinstance(value, str) and value == "nan"):
        return "n/a"
    return str(value)


def _markdown_table(table: pd.DataFrame) -> str:
    header = "| " + " | ".join(str(c) for c in table.columns) + " |"
    rule = "|" + "|".join("---" for _ in table.columns) + "|"
    body = ["| " + " | ".join(_cell(v).replace("|", "\\|") for v in row) + " |"
            for row in table.itertuples(index=False)]
    return "\n".join([header, rule, *body])


_LINK = re.compile(r"\[([^\]]+)\]\(([^)\s]+)\)")
_BOLD = re.compile(r"\*\*([^*]+)\*\*")


def _inline_html(text: str) -> str:
    """Escape ``text`` and render its Markdown links and bold."""
    out, last = [], 0
    for match in _LINK.finditer(text):
        out.append(html.escape(text[last:match.start()]))
        out.append(f'<a href="{html.escape(match.group(2))}">{html.escape(match.group(1))}</a>')
        last = match.end()
    out.append(html.escape(text[last:]))
    return _BOLD.sub(r"<strong>\1</strong>", "".join(out))


def _html_table(table: pd.DataFrame) -> str:
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in table.columns)
    body = "".join(
        "<tr>" + "".join(f"<td>{_inline_html(_cell(v))}</td>" for v in row) + "</tr>"
        for row in table.itertuples(index=False)
    )
    return f"<table>\n<thead><tr>{head}</tr></thead>\n<tbody>{body}</tbody>\n</table>"


def _render_markdown(blocks: Sequence[_Block]) -> str:
    parts = []
    for block in blocks:
        if block.kind == "title":
            parts.append(f"# {block.text}")
        elif block.kind == "heading":
            parts.append(f"## {block.text}")
        elif block.kind == "subheading":
            parts.append(f"### {block.text}")
        elif block.kind == "paragraph":
            parts.append(block.text)
        elif block.kind == "list":
            parts.append("\n".join(f"- {item}" for item in block.items))
        elif block.kind == "table":
            parts.append((f"*{block.text}*\n\n" if block.text else "") + _markdown_table(block.table))
        elif block.kind == "figure":
            parts.append(f"![{block.text}]({block.path})\n\n*{block.text}*")
    return "\n\n".join(parts) + "\n"


_CSS = ("body{font-family:sans-serif;max-width:72em;margin:2em auto;padding:0 1em;line-height:1.45}"
        "table{border-collapse:collapse;margin:0.5em 0 1.5em;font-size:0.9em}"
        "td,th{border:1px solid #bbb;padding:2px 8px;text-align:right}th{background:#eee}"
        "td:first-child,th:first-child{text-align:left}img{max-width:100%}"
        "figure{margin:1.5em 0}figcaption{font-style:italic}"
        "#findings{background:#f6f8fa;border:1px solid #d0d7de;padding:0.5em 1.5em}")


def _data_uri(path: Path) -> str:
    return "data:image/png;base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def _render_html(blocks: Sequence[_Block], title: str, run_dir: Path) -> str:
    parts = [f"<!DOCTYPE html>\n<html lang=\"en\">\n<head><meta charset=\"utf-8\"><title>{html.escape(title)}"
             f"</title><style>{_CSS}</style></head>\n<body>"]
    in_findings = False
    for block in blocks:
        anchor = f' id="{html.escape(block.anchor)}"' if block.anchor else ""
        if block.kind == "heading" and in_findings:
            parts.append("</section>")
            in_findings = False
        if block.kind == "title":
            parts.append(f"<h1>{html.escape(block.text)}</h1>")
        elif block.kind == "heading" and block.anchor == "findings":
            parts.append(f"<section id=\"findings\"><h2>{html.escape(block.text)}</h2>")
            in_findings = True
        elif block.kind == "heading":
            parts.append(f"<h2{anchor}>{html.escape(block.text)}</h2>")
        elif block.kind == "subheading":
            parts.append(f"<h3{anchor}>{html.escape(block.text)}</h3>")
        elif block.kind == "paragraph":
            parts.append(f"<p>{_inline_html(block.text)}</p>")
        elif block.kind == "list":
            parts.append("<ul>" + "".join(f"<li>{_inline_html(item)}</li>" for item in block.items) + "</ul>")
        elif block.kind == "table":
            caption = f"<p{anchor}><em>{_inline_html(block.text)}</em></p>\n" if block.text else ""
            parts.append(caption + _html_table(block.table))
        elif block.kind == "figure":
            parts.append(f"<figure{anchor}><img src=\"{_data_uri(run_dir / block.path)}\" "
                         f"alt=\"{html.escape(block.text)}\"><figcaption>{_inline_html(block.text)}"
                         f" (<a href=\"{html.escape(block.path)}\">{html.escape(block.path)}</a>)</figcaption></figure>")
    if in_findings:
        parts.append("</section>")
    parts.append("</body>\n</html>\n")
    return "\n".join(parts)


def _check_columns(table: pd.DataFrame, expected: Sequence[str], name: str) -> pd.DataFrame:
    if not isinstance(table, pd.DataFrame):
        raise TypeError(f"write_report: {name} must be a DataFrame, got {type(table).__name__}")
    if tuple(table.columns) != tuple(expected):
        raise ValueError(f"write_report: {name} must have the columns {list(expected)}, got {list(table.columns)}")
    return table


_TABLE2_NAMES = {
    "t_rel": "time from touchdown [s]", "t": "time [s]",
    "WS_fdr_kt": "wind speed, recorded [kt]", "WS_est_kt": "wind speed, estimated [kt]",
    "WS_true_kt": "wind speed, true [kt]",
    "WD_fdr_deg": "wind from, recorded [deg]", "WD_est_deg": "wind from, estimated [deg]",
    "WD_true_deg": "wind from, true [deg]",
    "Wx_est_kt": "head wind, estimated [kt]", "Wx_true_kt": "head wind, true [kt]",
    "Wy_est_kt": "crosswind from the left, estimated [kt]", "Wy_true_kt": "crosswind from the left, true [kt]",
}


def _table2_display(table2: pd.DataFrame) -> pd.DataFrame:
    """Table 2 with readable names, the truth beside each estimate, and a flag column: the
    estimated speed more than :data:`_WIND_FLAG_KT` off the truth (or, without one, the recorder)."""
    order = [c for c in _TABLE2_NAMES if c in table2.columns]
    shown = table2[order + [c for c in table2.columns if c not in _TABLE2_NAMES]].copy()
    if "t_rel" in shown.columns:
        # the paper's rows are whole seconds from touchdown: no "-0"
        shown["t_rel"] = [_number(float(v), 3) for v in shown["t_rel"]]
    flags = []
    for row in table2.itertuples(index=False):
        row = row._asdict()
        notes = []
        reference, what = (row.get("WS_true_kt"), "the truth") if "WS_true_kt" in row else (row.get("WS_fdr_kt"), "the recorder")
        if reference is not None and math.isfinite(reference) and math.isfinite(row.get("WS_est_kt", math.nan)):
            off = row["WS_est_kt"] - reference
            if abs(off) > _WIND_FLAG_KT:
                notes.append(f"estimate {off:+.0f} kt off {what}")
        if row.get("t_rel", 0.0) > 0.0:
            notes.append("after touchdown (on the ground)")
        flags.append("; ".join(notes))
    shown["flag"] = flags
    return shown.rename(columns=_TABLE2_NAMES)


def _table3_display(table3: pd.DataFrame, r2_target: float) -> tuple[pd.DataFrame, str]:
    meets = table3["r2_val"] >= r2_target
    short = table3[~meets]
    if short.empty:
        verdict = f"All {len(table3)} models reach R^2 >= {r2_target:g} on the held-out blocks."
    else:
        listed = ", ".join(f"{r.coefficient} {r.model} ({_cell(r.r2_val)})" for r in short.itertuples())
        verdict = (f"{len(table3) - len(short)} of {len(table3)} models reach R^2 >= {r2_target:g} on the held-out "
                   f"blocks; below it: {listed}.")
    shown = table3.rename(columns={"r2_train": "R^2 training rows", "r2_val": "R^2 held-out blocks",
                                   "iterations": "fitting iterations", "seconds": "fit time [s]"})
    shown[f"held-out R^2 >= {r2_target:g}"] = meets.to_numpy()
    return shown, verdict


def _band(lower: float, upper: float) -> str:
    return f"[{_number(lower)}, {_number(upper)}]" if math.isfinite(lower) and math.isfinite(upper) else "n/a"


def _identified(identifiability: pd.DataFrame) -> np.ndarray:
    """The ``identifiable`` column as booleans ``(n,)``, whether read back from the CSV (strings)
    or computed (bools)."""
    return identifiability["identifiable"].astype(str).isin(["True", "true", "1"]).to_numpy()


def _verdict_texts(identifiability: pd.DataFrame) -> list[str]:
    """Per row, "yes" or the reason it is not identified."""
    return ["yes" if ok else str(reason) for ok, reason in zip(_identified(identifiability), identifiability["reason"])]


def _verdicts(identifiability: pd.DataFrame | None) -> dict[tuple[str, str, str], str]:
    """(derivative, condition, model) -> "yes" or the reason it is not identified."""
    if identifiability is None:
        return {}
    keys = zip(identifiability["derivative"], identifiability["condition"], identifiability["model"])
    return dict(zip(keys, _verdict_texts(identifiability)))


def _table4_display(table4: pd.DataFrame, identifiability: pd.DataFrame | None) -> pd.DataFrame:
    """Table 4 side by side: one row per (derivative, condition); per model the estimate, its
    5-95 % band, the error against the truth where known, the identifiability verdict; and a
    flag for implausible values (a sign no stable transport has; more than 20 % off the truth)."""
    verdicts = _verdicts(identifiability)
    keys = list(dict.fromkeys(zip(table4["derivative"], table4["condition"])))
    has_truth = table4["truth"].notna().any()
    records = []
    for derivative, condition in keys:
        rows = table4[(table4["derivative"] == derivative) & (table4["condition"] == condition)]
        truth = rows["truth"].dropna()
        true_value = float(truth.iloc[0]) if len(truth) else math.nan
        record: dict[str, object] = {"derivative": derivative, "condition": condition,
                                     "unit": derivative_label(derivative).split(" ", 1)[1].strip("[]")}
        if has_truth:
            record["truth"] = true_value
        flags = []
        for row in rows.itertuples():
            record[row.model] = row.estimate
            record[f"{row.model} 5-95 % band"] = _band(row.lower, row.upper)
            if has_truth:
                error = (100.0 * (row.estimate - true_value) / abs(true_value)
                         if math.isfinite(true_value) and true_value != 0 else math.nan)
                record[f"{row.model} error [%]"] = error
                if math.isfinite(error) and abs(error) > _ERROR_FLAG_PERCENT:
                    flags.append(f"{row.model} {error:+.0f} % off the truth")
            if verdicts:
                record[f"{row.model} identified"] = verdicts.get((derivative, condition, row.model), "n/a")
            sign = _EXPECTED_SIGN.get(derivative)
            if sign is not None and math.isfinite(row.estimate) and row.estimate * sign < 0:
                flags.append(f"{row.model} sign implausible (a stable, controllable transport has "
                             f"{derivative} {'> 0' if sign > 0 else '< 0'})")
        record["flag"] = "; ".join(flags)
        records.append(record)
    return pd.DataFrame.from_records(records)


def _identifiability_display(identifiability: pd.DataFrame) -> pd.DataFrame:
    """The verdicts compact: one row per derivative, one column per condition, "FLM yes, FFNN
    models disagree" in each cell."""
    table = identifiability.copy()
    table["verdict"] = _verdict_texts(table)
    conditions = list(dict.fromkeys(table["condition"]))
    rows = []
    for derivative in dict.fromkeys(table["derivative"]):
        record = {"derivative": derivative}
        for condition in conditions:
            cell = table[(table["derivative"] == derivative) & (table["condition"] == condition)]
            record[condition] = "; ".join(f"{r.model} {r.verdict}" for r in cell.itertuples()) or ""
        rows.append(record)
    return pd.DataFrame.from_records(rows)


def _loop_provenance(loops: pd.DataFrame, reconstructed: Mapping[str, str]) -> pd.DataFrame:
    """The sideslip loop table with a ``damping_from_record`` column: ``"no: ..."`` on the rows of
    a coefficient whose own relation gave the compatibility check its sideslip (``reconstructed``,
    angle -> coefficient, e.g. ``{"beta": "Cy"}`` with the side-force relation and no vane), whose
    phase against beta is then the filter's blend, not the aircraft's (bench/README.md, issue 11,
    fourth pass); ``"yes"`` elsewhere. A copy; ``loops`` is not changed."""
    from_relation = reconstructed.get("beta")
    out = loops.copy()
    out["damping_from_record"] = [
        f"no: beta was read from the {c} side-force relation (no sideslip vane)" if c == from_relation else "yes"
        for c in loops["coefficient"]]
    return out


def _hysteresis_display(loops: pd.DataFrame) -> tuple[pd.DataFrame, str]:
    names = {"model": "model", "coefficient": "coefficient", "beta_mean_deg": "mean sideslip [deg]",
             "amplitude_deg": "amplitude [deg]", "k2": "k2 [-]", "direction": "loop direction",
             "mean_value": "coefficient averaged over the loop [-]",
             "stiffness": "C_beta, in-phase [1/rad]", "damping": "C_betadot, out-of-phase [per betadot b/2V]",
             "signed_area": "signed area [rad]", "damping_from_record": "damping held by the record"}
    shown = loops[[c for c in names if c in loops.columns]].rename(columns=names)
    shown["mean sideslip [deg]"] = [f"{v:+.0f}" for v in loops["beta_mean_deg"]]
    model = str(loops["model"].iloc[0]) if "model" in loops.columns and len(loops) else "the path model"
    note = (f"Loops of the {model} in pure sideslip, beta = mean + amplitude sin(wt), at each mean sideslip "
            "and reduced frequency k2; the in-phase part is the static derivative C_beta, the out-of-phase part "
            "the beta-dot damping.")
    same = []
    for coefficient, rows in loops.groupby("coefficient", sort=False):
        per_mean = rows.groupby("beta_mean_deg")[["stiffness", "damping"]].apply(lambda r: tuple(np.round(r.to_numpy().ravel(), 6)))
        if len(per_mean) > 1 and len(set(per_mean)) == 1:
            same.append(coefficient)
    if same:
        note += (f" For {', '.join(same)} the stiffness and damping are the same at every mean sideslip: the "
                 f"{model}'s model is linear in beta over the loops (one membership function on beta, or beta "
                 "within one of them), so the loops differ only in their level (the averaged coefficient).")
    if "damping_from_record" in loops.columns:
        held = sorted({c for c, d in zip(loops["coefficient"], loops["damping_from_record"]) if d != "yes"})
        if held:
            note += (f" The damping and direction of the {', '.join(held)} loops are not findings: the record has no "
                     "sideslip vane, so the compatibility check read beta from that coefficient's own side-force "
                     "relation, and their phase against beta is the filter's blend of that relation with the "
                     "kinematics (it gives a loop on an aircraft that has none).")
    return shown, note


def _ground_effect_display(ground: pd.DataFrame) -> pd.DataFrame:
    """Per quantity and case: the value out of ground effect (the largest h/b), at the lowest h/b,
    and the change, with the band width at the lowest h/b."""
    records = []
    for quantity in ("CN", "CNa_osc", "Cm", "Cma_osc", "Cmde"):
        if quantity not in ground.columns:
            continue
        for case, rows in ground.groupby("case", sort=False):
            rows = rows.sort_values("h_b")
            low, high = rows.iloc[0], rows.iloc[-1]
            change = float(low[quantity] - high[quantity])
            width = (float(low[f"{quantity}_upper"] - low[f"{quantity}_lower"])
                     if f"{quantity}_lower" in rows.columns else math.nan)
            records.append({"quantity": derivative_label(quantity) if quantity.endswith("_osc") or quantity == "Cmde"
                            else f"{quantity} [-]", "case": case,
                            f"at h/b = {_number(float(high['h_b']), 3)}": float(high[quantity]),
                            "at the lowest h/b": float(low[quantity]), "lowest h/b": float(low["h_b"]),
                            "change": change,
                            "change [%]": 100.0 * change / abs(float(high[quantity])) if float(high[quantity]) else math.nan,
                            "band width at the lowest h/b": width})
    return pd.DataFrame.from_records(records)


_REASONS = {
    "extrapolated": "the set point lies outside the flown envelope",
    "sparse data": "fewer training rows lie near the set point than the rule asks",
    "input not excited": "the input was not moved enough in the flight",
    "inputs confounded": "the input moved together with the model's other inputs near the set point",
    "band too wide": "refits of the model disagree (the band is wide against the value)",
    "models disagree": "the FLM and the FFNN differ by more than the tolerance",
    "no ensemble": "the model has no ensemble, so no band",
    "reconstruction-sensitive": "the derivative moves when the flight is reprocessed under another defensible "
                                "setting of the compatibility check (the filter's own model shapes it, not the data alone)",
    "local fit disagrees": "a straight-line fit of the data near the set point gives another slope than the model "
                           "(the model carries the slope in from data farther off)",
}


def _float(facts: Mapping[str, str], key: str) -> float | None:
    value = facts.get(key)
    try:
        return None if value in (None, "", "None") else float(value)
    except ValueError:
        return None


def _title(facts: Mapping[str, str], exceedances: int | None) -> str:
    aircraft = facts.get("aircraft", "a jet transport")
    phase = facts.get("phase", "flight")
    simulated = "simulated " if facts.get("scenario") else ""
    windshear = " through windshear" if exceedances else ""
    subject = f"{simulated}{aircraft}"
    article = "an" if subject[:1].upper() in "AEIOU" else "a"
    return f"Aerodynamic analysis of {article} {subject} {phase}{windshear}, from its flight data"


def _at(t: float, touchdown: float | None) -> str:
    if touchdown is None:
        return f"t = {t:.1f} s"
    rel = t - touchdown
    if abs(rel) < 0.05:
        return "at touchdown"
    return f"{abs(rel):.1f} s {'before' if rel < 0 else 'after'} touchdown"


def _flight_finding(facts: Mapping[str, str], flight: pd.DataFrame | None, table2: pd.DataFrame | None,
                    state: pd.DataFrame | None) -> str:
    values = {} if flight is None else dict(zip(flight["quantity"], flight["value"]))
    aircraft = facts.get("aircraft", "The aircraft")
    scenario = f" (simulated scenario {facts['scenario']})" if facts.get("scenario") else ""
    text = f"**The flight.** {aircraft}, {facts.get('phase', 'flight')}{scenario}"
    if "duration" in values:
        text += f": {float(values['duration']):.0f} s of flight data"
    heights = values.get("height of the CG above ground, first / last")
    if heights:
        text += f", height {heights.replace(' / ', ' ft to ')} ft"
    speeds = values.get("true airspeed, min / max (airborne)")
    if speeds:
        text += f", true airspeed {speeds.replace(' / ', ' to ')} kt"
    touchdown = _float(facts, "touchdown_s")
    if touchdown is not None:
        text += f"; touchdown at t = {touchdown:.2f} s (time 0 in the figures)"
    heading = _float(facts, "runway_heading_deg")
    if heading is not None:
        text += f" on a runway heading {heading:.0f} deg true"
    text += ". "
    if table2 is not None and len(table2) and {"t_rel", "WS_est_kt", "WD_est_deg", "Wx_est_kt", "Wy_est_kt"} <= set(table2):
        def wind(row, suffix="est"):
            return (f"{row[f'WS_{suffix}_kt']:.0f} kt from {row[f'WD_{suffix}_deg']:.0f} deg (head wind "
                    f"{row[f'Wx_{suffix}_kt']:.0f} kt, crosswind {_number(round(row[f'Wy_{suffix}_kt']), 3)} kt)")
        first = table2.iloc[0]
        last = table2.iloc[int(np.argmin(np.abs(table2["t_rel"].to_numpy())))]
        truth = "WS_true_kt" in table2.columns
        text += (f"**Wind** (estimated): {wind(first)} {abs(first['t_rel']):.0f} s before touchdown"
                 + (f" (true {wind(first, 'true')})" if truth else "")
                 + f", {wind(last)} at touchdown" + (f" (true {wind(last, 'true')})" if truth else "") + ".")
    elif state is not None and {"wind_speed", "wind_from"} <= set(state.columns):
        speed = state["wind_speed"] * _KT_PER_MPS
        frm = np.degrees(state["wind_from"].to_numpy())
        text += (f"**Wind** (estimated): {speed.iloc[0]:.0f} kt from {frm[0]:.0f} deg at the start, "
                 f"{speed.iloc[-1]:.0f} kt from {frm[-1]:.0f} deg at the end, {speed.min():.0f} to "
                 f"{speed.max():.0f} kt in between.")
    return text


def _windshear_finding(facts: Mapping[str, str], hazard: pd.DataFrame | None, truth_hazard: pd.DataFrame | None,
                       found: pd.DataFrame | None) -> tuple[str, int | None]:
    if hazard is None or not hazard["F_bar"].notna().any():
        return "**Windshear.** No F-factor series (data_windshear.csv) in this run.", None
    threshold = _float(facts, "windshear_threshold") or 0.13
    touchdown = _float(facts, "touchdown_s")
    peak = int(np.nanargmax(hazard["F_bar"].to_numpy()))
    f_max, t_max = float(hazard["F_bar"].iloc[peak]), float(hazard["t"].iloc[peak])
    true = ""
    if truth_hazard is not None and truth_hazard["F_bar"].notna().any():
        true = f" (true wind: {np.nanmax(truth_hazard['F_bar'].to_numpy()):.3f})"
    n = 0 if found is None else len(found)
    if n == 0:
        return (f"**Windshear: none.** The 1-km average F factor (F-bar, Eq. 12) peaks at {f_max:.3f} "
                f"({_at(t_max, touchdown)}){true}, below the {threshold:g} threshold: no exceedance.", 0)
    def span(start: float, end: float) -> str:
        if touchdown is None:
            return f"t = {start:.1f} to {end:.1f} s"
        return f"{start - touchdown:+.1f} to {end - touchdown:+.1f} s from touchdown"

    spans = "; ".join(f"{span(float(r.start), float(r.end))} (peak {float(r.peak):.3f})" for r in found.itertuples())
    return (f"**Windshear: F-bar exceeds {threshold:g}** in {n} interval(s): {spans}. The 1-km average F "
            f"factor (Eq. 12) peaks at {f_max:.3f} ({_at(t_max, touchdown)}){true}.", n)


def _identified_items(table4: pd.DataFrame, identifiability: pd.DataFrame | None) -> list[str]:
    verdicts = _verdicts(identifiability)
    items = []
    for derivative, rows in table4.groupby("derivative", sort=False):
        parts = []
        for model, by_model in rows.groupby("model", sort=False):
            found = [r for r in by_model.itertuples() if verdicts.get((derivative, r.condition, model)) == "yes"]
            if not found:
                continue
            # the same estimate, band and truth at several set points (a model linear in the
            # swept angle) is written once, with its conditions together
            shown: dict[tuple[str, str], list[str]] = {}
            for r in found:
                truth = f" (truth {_number(r.truth, 3)})" if math.isfinite(r.truth) else ""
                shown.setdefault((f"{_number(r.estimate)} {_band(r.lower, r.upper)}", truth), []).append(r.condition)
            values = ", ".join(f"{estimate} at {_conditions_text(conditions)}{truth}"
                               for (estimate, truth), conditions in shown.items())
            parts.append(f"{model} {values}")
        if parts:
            unit = derivative_label(derivative).split(" ", 1)[1]
            items.append(f"**{derivative}** {unit}: " + "; ".join(parts))
    return items


def _not_identified(identifiability: pd.DataFrame | None) -> str:
    if identifiability is None or identifiability.empty:
        return "No identifiability verdicts in this run."
    not_ok = identifiability[~_identified(identifiability)]
    total = len(identifiability)
    if not_ok.empty:
        return f"All {total} set-point estimates are identified."
    parts = []
    for reason, rows in not_ok.groupby("reason", sort=False):
        where = ", ".join(dict.fromkeys(f"{r.derivative} at {r.condition}" for r in rows.itertuples()))
        if reason == "extrapolated":
            where = ", ".join(dict.fromkeys(rows["condition"]))
        parts.append(f"{len(rows)} {reason} ({_REASONS.get(reason, reason)}: {where})")
    return (f"**Not identified:** {len(not_ok)} of {total} set-point estimates (derivative, condition, model): "
            + "; ".join(parts) + ". The full verdicts are in the [identifiability table](#identifiability).")


def _truth_finding(table4: pd.DataFrame, identifiability: pd.DataFrame | None) -> str | None:
    if not table4["truth"].notna().any():
        return None
    verdicts = _verdicts(identifiability)
    parts = []
    for model, rows in table4.groupby("model", sort=False):
        ok = rows[[verdicts.get((r.derivative, r.condition, model)) == "yes" for r in rows.itertuples()]]
        ok = ok[ok["truth"].notna() & (ok["truth"] != 0)]
        if ok.empty:
            continue
        error = 100.0 * (ok["estimate"] - ok["truth"]).abs() / ok["truth"].abs()
        worst = ok.iloc[int(np.argmax(error.to_numpy()))]
        parts.append(f"{model} median {error.median():.1f} %, largest {error.max():.1f} % ({worst['derivative']} at "
                     f"{worst['condition']})")
    if not parts:
        return None
    return ("**Against the simulator's truth** (identified estimates, |error| over |truth|): " + "; ".join(parts)
            + f". Estimates more than {_ERROR_FLAG_PERCENT:g} % off are flagged in [Table 4](#table-4).")


def _final_rows(path: pd.DataFrame, touchdown: float | None, seconds: float = 10.0) -> pd.DataFrame:
    end = touchdown if touchdown is not None else float(path["t"].max())
    return path[path["t"] >= end - seconds]


#: a ground-effect change below this is rounding, not a dependence on h/b (a model without h/b)
_NO_CHANGE = 1e-9


def _paper_items(facts: Mapping[str, str], path: pd.DataFrame | None, ground: pd.DataFrame | None,
                 not_applicable: pd.DataFrame | None,
                 verdicts: Mapping[tuple[str, str, str], str] | None = None) -> list[str]:
    """The flight against the paper's findings (section VI): directional instability (Cnb < 0) and
    unstable yaw damping (Cnr > 0) a few seconds before touchdown, a positive Cndr (lost rudder
    effectiveness) in the final 10 s, a more positive Cmde and a larger (CNa)osc near the ground
    in dynamic ground effect with sideslip. ``verdicts`` (:func:`_verdicts`): a derivative the
    path model has identified at no set point is said to be the model's reading, not a finding."""
    items = []
    model = facts.get("path_model", "FLM")
    touchdown = _float(facts, "touchdown_s")
    final = "in the final 10 s before touchdown" if touchdown is not None else "in the final 10 s of the record"
    if path is not None and len(path):
        last = _final_rows(path, touchdown)

        def span(name: str) -> str:
            return (f"{_number(path[name].min(), 3)} to {_number(path[name].max(), 3)} along the path, "
                    f"{_number(last[name].min(), 3)} to {_number(last[name].max(), 3)} {final}")

        def sign(name: str, adverse: int, found: str, not_seen: str) -> str:
            # the paper's adverse sign counts where the band along the path lies wholly on
            # that side; an estimate that crosses zero inside its band is not resolved
            lower, upper = f"{name}_lower", f"{name}_upper"
            wholly = ((path[lower] > 0) if adverse > 0 else (path[upper] < 0)) if lower in path else None
            touches = (path[name] > 0) if adverse > 0 else (path[name] < 0)
            if wholly is not None and wholly.any():
                text = f"{found} (band wholly {'positive' if adverse > 0 else 'negative'} in {int(wholly.sum())} rows)"
            elif touches.any():
                text = (f"the estimate crosses zero in {int(touches.sum())} rows but its band includes zero "
                        "there: not resolved, no finding")
            else:
                text = not_seen
            reasons = [v for (d, _, m), v in (verdicts or {}).items() if d == name and m == model]
            if reasons and "yes" not in reasons:
                text += (f" (but {name} is identified at no set point of Table 4: "
                         f"{', '.join(dict.fromkeys(reasons))}; the model's reading, not a finding)")
            return text

        if "Cnb" in path.columns:
            items.append(f"**Directional stability** ({model} Cnb [1/rad]): {span('Cnb')}: "
                         + sign("Cnb", -1, "it turns negative, a directional instability as the paper found",
                                "positive throughout, stable: the paper's directional instability "
                                "(Cnb < 0 before touchdown) is not seen") + ".")
        if "Cnr" in path.columns:
            items.append(f"**Yaw damping** ({model} Cnr [per r b/2V]): {span('Cnr')}: "
                         + sign("Cnr", +1, "it turns positive, unstable yaw damping as in the paper",
                                "negative throughout, damped: the paper's unstable yaw damping (+Cnr) is not seen")
                         + ".")
        control = []
        if "Cndr" in path.columns:
            control.append(f"rudder Cndr {span('Cndr')}: "
                           + sign("Cndr", +1, "positive, lost rudder effectiveness as in the paper",
                                  "negative throughout, the rudder stays effective (the paper: positive in the "
                                  "final 10 s)"))
        if "Cmde" in path.columns:
            control.append(f"elevator Cmde {span('Cmde')}: "
                           + sign("Cmde", +1, "positive, lost elevator effectiveness",
                                  "negative throughout, the elevator stays effective"))
        if control:
            items.append(f"**Control effectiveness** ({model}, per rad): " + "; ".join(control) + ".")
    if ground is not None and len(ground):
        rows = _ground_effect_display(ground)

        def change(quantity: str, case: str) -> str:
            hit = rows[(rows["quantity"].str.startswith(quantity + " ")) & (rows["case"] == case)]
            if hit.empty:
                return "n/a"
            r = hit.iloc[0]
            if abs(r["change"]) < _NO_CHANGE:
                return "0 (the model does not depend on h/b there)"
            return f"{_number(r['change'], 2)} ({r['change [%]']:+.1f} %; band {_number(r['band width at the lowest h/b'], 2)} wide)"

        items.append(
            f"**Ground effect** ({model}, alpha = 3 deg, from h/b = 1 down to the lowest h/b flown): C_N changes by "
            f"{change('CN', 'static')} static and {change('CN', 'dynamic, sideslip')} dynamic with sideslip; "
            f"(CNa)osc by {change('(CNa)osc', 'static')} static and {change('(CNa)osc', 'dynamic, sideslip')} "
            f"dynamic with sideslip; Cmde by {change('Cmde', 'static')} static and {change('Cmde', 'static, sideslip')} "
            "with sideslip. The paper found (CNa)osc increased and Cmde more positive (less effective) near the "
            "ground in dynamic ground effect with sideslip; a change smaller than its band is not resolved.")
    elif not_applicable is not None:
        for row in not_applicable.itertuples():
            if str(row.analysis).startswith("ground effect"):
                items.append(f"**Ground effect:** not analysed: {row.why}.")
    return items


def _relative(path: Path, run_dir: Path) -> str:
    """``path`` as seen from ``run_dir``; ``path`` is a file as written (absolute, or relative to
    the current directory, e.g. ``runs/x/fig.png``) or a name inside the run folder."""
    resolved = path if path.is_absolute() or path.exists() else run_dir / path
    try:
        return resolved.resolve().relative_to(run_dir.resolve()).as_posix()
    except ValueError as exc:
        raise ValueError(f"write_report: figure {path} is not inside the run folder {run_dir}") from exc


def _default_caption(relative: str) -> str:
    """The caption of a figure file the project writes: :data:`FIGURE_CAPTIONS` by name; a model
    run's ``<coefficient>_<kind>/prediction.png`` from its folder; else the file name."""
    path = Path(relative)
    if path.name in FIGURE_CAPTIONS:
        return FIGURE_CAPTIONS[path.name]
    if path.name == "prediction.png" and "_" in path.parent.name:
        coefficient, kind = path.parent.name.rsplit("_", 1)
        model = _MODEL_KINDS.get(kind, kind)
        return (f"The {model} model of {coefficient}: predicted against measured {coefficient} on the rows the "
                f"training run held out ({path.parent.as_posix()}).")
    return path.name


def write_report(
    run_dir: str | Path,
    *,
    flight: pd.DataFrame | None = None,
    facts: Mapping[str, str] | None = None,
    table2: pd.DataFrame | None = None,
    table3: pd.DataFrame | None = None,
    table4: pd.DataFrame | None = None,
    figures: Mapping[str | Path, str] | Sequence[str | Path] | None = None,
    extra_tables: Mapping[str, pd.DataFrame] | None = None,
    data_tables: Mapping[str, pd.DataFrame] | None = None,
    title: str = "",
    r2_target: float = 0.95,
) -> Path:
    """Write the tables as CSV and ``report.md`` / ``report.html`` into ``run_dir``; returns the .md path.

    ``flight``: :func:`flight_summary` frame; ``facts``: :func:`flight_facts` and the windshear
    threshold (``windshear_threshold``), written as ``report_facts.csv``. ``table2``: the wind
    table (``t_rel``, ``t``, ``WS_*``, ...). ``table3``: :data:`TABLE3_COLUMNS`; ``table4``:
    ``TABLE4_COLUMNS`` (exact order). ``figures``: PNG paths inside ``run_dir`` (relative to it
    or absolute), mapped to captions (``None``: the default) or listed (then the caption is
    :data:`FIGURE_CAPTIONS` by file name, else the file name). ``extra_tables``: name ->
    DataFrame, written as ``report_table_<name>.csv`` and shown. ``data_tables``: name ->
    DataFrame, written as ``data_<name>.csv`` and linked, not shown (long series such as
    derivative time histories). ``title``: empty for one from the facts. Sections whose input is
    ``None`` say that the run did not produce them.
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise ValueError(f"write_report: run folder {run_dir} does not exist")
    if flight is not None:
        _check_columns(flight, ("quantity", "value", "unit"), "flight").to_csv(run_dir / _FLIGHT_FILE, index=False)
    if facts is not None:
        pd.DataFrame(list(facts.items()), columns=["key", "value"]).to_csv(run_dir / _FACTS_FILE, index=False)
    if table2 is not None:
        if not isinstance(table2, pd.DataFrame):
            raise TypeError(f"write_report: table2 must be a DataFrame, got {type(table2).__name__}")
        table2.to_csv(run_dir / TABLE_FILES["table2"], index=False)
    if table3 is not None:
        _check_columns(table3, TABLE3_COLUMNS, "table3").to_csv(run_dir / TABLE_FILES["table3"], index=False)
    if table4 is not None:
        _check_columns(table4, TABLE4_COLUMNS, "table4").to_csv(run_dir / TABLE_FILES["table4"], index=False)
    for prefix, tables in ((_EXTRA_PREFIX, extra_tables), (_DATA_PREFIX, data_tables)):
        for name, table in (tables or {}).items():
            if not name.replace("_", "").isalnum():
                raise ValueError(f"write_report: table name {name!r} must be letters, digits and underscores")
            if not isinstance(table, pd.DataFrame):
                raise TypeError(f"write_report: table {name!r} must be a DataFrame, got {type(table).__name__}")
            table.to_csv(run_dir / f"{prefix}{name}.csv", index=False)
    if figures is None:
        figure_list: list[tuple[str, str]] = []
    elif isinstance(figures, Mapping):
        figure_list = []
        for p, c in figures.items():
            relative = _relative(Path(p), run_dir)
            figure_list.append((relative, _default_caption(relative) if c is None else str(c)))
    else:
        figure_list = [(relative, _default_caption(relative))
                       for relative in (_relative(Path(p), run_dir) for p in figures)]
    pd.DataFrame(figure_list, columns=["file", "caption"]).to_csv(run_dir / _FIGURES_FILE, index=False)
    return rebuild_report(run_dir, title=title, r2_target=r2_target)


def _read(path: Path) -> pd.DataFrame | None:
    return pd.read_csv(path) if path.is_file() else None


def _text_table(path: Path) -> pd.DataFrame | None:
    # text tables: empty cells stay empty strings, not NaN
    return pd.read_csv(path, dtype=str, keep_default_na=False) if path.is_file() else None


def _link(name: str, run_dir: Path) -> str:
    return f"[{name}]({name})" if (run_dir / name).is_file() else name


def _sweep_angles(conditions: Sequence[str], sweep: str) -> str:
    """The angles of the ``sweep`` conditions (labels ``"<sweep>=<angle> deg"``) joined by "/"."""
    return "/".join(c[len(sweep) + 1:-len(" deg")] for c in conditions
                    if c.startswith(f"{sweep}=") and c.endswith(" deg"))


def _conditions_text(conditions: Sequence[str]) -> str:
    """Set-point labels of one sweep together (``"beta=-0.4/0/0.4 deg"``), else listed."""
    for sweep in ("alpha", "beta"):
        angles = _sweep_angles(conditions, sweep)
        if angles and angles.count("/") == len(conditions) - 1:
            return f"{sweep}={angles} deg"
    return ", ".join(conditions)


def _set_point_text(table4: pd.DataFrame, facts: Mapping[str, str]) -> str:
    """Where the set points of ``table4`` lie: the angles of its conditions and, from ``facts``
    (``set_point_grid``, ``set_point_quantiles``), how they were chosen."""
    conditions = list(dict.fromkeys(table4["condition"].astype(str)))
    angles = {sweep: _sweep_angles(conditions, sweep) for sweep in ("alpha", "beta")}
    text = ", ".join(f"{sweep} at {angles[sweep]} deg for the {kind} derivatives"
                     for sweep, kind in (("alpha", "longitudinal"), ("beta", "lateral")) if angles[sweep])
    if facts.get("set_point_grid") == "flown":
        return text + (f" (the {facts.get('set_point_quantiles', '')} quantiles of the rows the models were "
                       "trained on: the flown conditions)")
    if facts.get("set_point_grid") == "paper":
        return text + " (the paper's fixed angles, flown or not)"
    return text


def rebuild_report(run_dir: str | Path, *, title: str | None = None, r2_target: float = 0.95) -> Path:
    """Render ``report.md`` and ``report.html`` from the CSVs and PNGs in ``run_dir``; returns the .md path.

    The findings come first, then the tables, the data files (linked) and the figures, numbered
    once. PNGs listed in ``report_figures.csv`` come first with their captions, then any other
    PNG in ``run_dir`` or its subfolders (sorted; model runs' prediction figures last).
    ``title``: ``None`` or empty for one built from the flight's facts.
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise ValueError(f"rebuild_report: run folder {run_dir} does not exist")
    facts_table = _text_table(run_dir / _FACTS_FILE)
    facts = {} if facts_table is None else dict(zip(facts_table["key"], facts_table["value"]))
    flight = _text_table(run_dir / _FLIGHT_FILE)
    table2 = _read(run_dir / TABLE_FILES["table2"])
    table3 = _read(run_dir / TABLE_FILES["table3"])
    table4 = _read(run_dir / TABLE_FILES["table4"])
    extra = {path.stem[len(_EXTRA_PREFIX):]: path for path in sorted(run_dir.glob(f"{_EXTRA_PREFIX}*.csv"))}
    identifiability = _read(extra["identifiability"]) if "identifiability" in extra else None
    hazard = _read(run_dir / f"{_DATA_PREFIX}windshear.csv")
    truth_hazard = _read(run_dir / f"{_DATA_PREFIX}windshear_truth.csv")
    found = _read(extra["windshear_exceedances"]) if "windshear_exceedances" in extra else None
    path = _read(run_dir / f"{_DATA_PREFIX}derivatives_path.csv")
    ground = _read(run_dir / f"{_DATA_PREFIX}ground_effect.csv")
    not_applicable = _text_table(extra["not_applicable"]) if "not_applicable" in extra else None
    extrapolation = _text_table(extra["extrapolation"]) if "extrapolation" in extra else None
    state = _read(run_dir / "process" / "state.csv")

    windshear_text, n_exceedances = _windshear_finding(facts, hazard, truth_hazard, found)
    title = title or _title(facts, n_exceedances)
    blocks = [_Block("title", title)]
    blocks.append(_Block("heading", "Findings", anchor="findings"))
    blocks.append(_Block("paragraph", _flight_finding(facts, flight, table2, state)))
    blocks.append(_Block("paragraph", windshear_text))
    if table4 is not None:
        identified = _identified_items(table4, identifiability)
        blocks.append(_Block("paragraph", (
            "**Identified derivatives** (estimate and its 5-95 % band at the set points of [Table 4](#table-4); "
            "per radian, rate derivatives per q cbar/2V, p b/2V, r b/2V)" + (":" if identified else ": none.")
        )))
        if identified:
            blocks.append(_Block("list", items=tuple(identified)))
        blocks.append(_Block("paragraph", _not_identified(identifiability)))
        truth_text = _truth_finding(table4, identifiability)
        if truth_text:
            blocks.append(_Block("paragraph", truth_text))
    paper = _paper_items(facts, path, ground, not_applicable, _verdicts(identifiability))
    if paper:
        blocks.append(_Block("paragraph", "**Against the paper's findings** (its incident aircraft: directional "
                                          "instability, unstable yaw damping and lost rudder effectiveness in the "
                                          "final seconds, an adverse dynamic ground effect in crosswind, and F-bar "
                                          "below 0.13):"))
        blocks.append(_Block("list", items=tuple(paper)))
    if extrapolation is not None and len(extrapolation):
        counts = ", ".join(f"{model} {len(rows)}" for model, rows in extrapolation.groupby("model", sort=False))
        blocks.append(_Block("paragraph", (
            f"**Extrapolation:** the analyses evaluate the models outside their training envelope in "
            f"{len(extrapolation)} places ({counts}); values there are the models' extrapolation, "
            "[listed here](#extrapolation).")))
    blocks.append(_Block("paragraph", (
        "**What the bands are.** A model's band is the 5-95 % interval of the derivative over its ensemble: "
        "the FLM refitted on block-bootstrap resamples of the training rows, the FFNN retrained from other "
        "random initialisations, each beside the primary model fitted once on all rows. Where the primary "
        "model lies outside its refits' interval the band is widened to reach it, so every band contains its "
        "own estimate. A band measures how much refits vary, not the model form: an error both models share "
        "is not in it.")))

    contents = [("The flight", "flight"), ("Table 2: wind", "table-2"), ("Table 3: models", "table-3"),
                ("Table 4: derivatives", "table-4"), ("Identifiability", "identifiability"),
                ("Hysteresis", "hysteresis"), ("Ground effect", "ground-effect"),
                ("Extrapolation", "extrapolation"), ("Data files", "data-files"), ("Figures", "figures")]
    present = {"table-2": table2 is not None, "table-3": table3 is not None, "table-4": table4 is not None,
               "identifiability": identifiability is not None, "hysteresis": "hysteresis" in extra,
               "ground-effect": ground is not None, "extrapolation": extrapolation is not None}
    blocks.append(_Block("paragraph", "Contents: " + " · ".join(
        f"[{text}](#{anchor})" for text, anchor in contents if present.get(anchor, True))))

    blocks.append(_Block("heading", "The flight", anchor="flight"))
    if flight is None:
        blocks.append(_Block("paragraph", "No flight summary was written for this run."))
    else:
        blocks.append(_Block("table", "Table 1. The flight.", flight))

    if table2 is not None:
        blocks.append(_Block("heading", "Table 2: wind along the flight path", anchor="table-2"))
        blocks.append(_Block("paragraph", (
            "Wind at the paper's times before touchdown (negative: after), recorded by the FDR where it has a "
            "sample, estimated by the compatibility check" + (", and the simulator's truth" if "WS_true_kt" in table2
                                                               else "") + f"; speeds in kt, directions the wind "
            f"blows from, head wind and crosswind in runway axes. Flag: the estimated speed more than "
            f"{_WIND_FLAG_KT:g} kt off " + ("the truth" if "WS_true_kt" in table2 else "the recorder") + ".")))
        blocks.append(_Block("table", "Table 2. Wind along the flight path.", _table2_display(table2)))
    elif facts.get("phase") != "landing":
        blocks.append(_Block("heading", "Table 2: wind along the flight path", anchor="table-2"))
        blocks.append(_Block("paragraph", "No Table 2: the paper's table is timed from touchdown, and this "
                                          f"{facts.get('phase', 'flight')} has none. The wind along the path is "
                                          "in [Fig. 12's data](data_windshear.csv) and process/state.csv."))

    blocks.append(_Block("heading", "Table 3: model accuracy", anchor="table-3"))
    if table3 is None:
        blocks.append(_Block("paragraph", "No model table (table3_models.csv) in this run."))
    else:
        shown, verdict = _table3_display(table3, r2_target)
        blocks.append(_Block("paragraph", "R^2 (Eq. 6) on the training rows and on held-out contiguous time blocks, "
                                          "fitting iterations (FLM: structure-search steps and fits) and wall "
                                          "seconds. " + verdict))
        blocks.append(_Block("table", "Table 3. Model accuracy.", shown))

    blocks.append(_Block("heading", "Table 4: derivatives at set points", anchor="table-4"))
    if table4 is None:
        blocks.append(_Block("paragraph", "No derivative table (table4_derivatives.csv) in this run."))
    else:
        blocks.append(_Block("paragraph", (
            "Central differences (delta = 1 deg) about set points in the form of the paper's Table 4: "
            + _set_point_text(table4, facts) + ", controls at their flight averages, dynamic inputs zero "
            "(or their flown value nearest zero). Bands: 5-95 % over the ensemble, built around the primary "
            "model (n/a: no ensemble)" + ("; truth: the simulator's own derivative at the same condition"
                                          if table4["truth"].notna().any() else "")
            + "; identified: yes, or why not; flag: a sign no stable, controllable transport has"
            + (f", or more than {_ERROR_FLAG_PERCENT:g} % off the truth" if table4["truth"].notna().any() else "")
            + ".")))
        blocks.append(_Block("table", "Table 4. Derivatives at set points.", _table4_display(table4, identifiability)))

    if identifiability is not None:
        blocks.append(_Block("heading", _EXTRA_TITLES["identifiability"], anchor="identifiability"))
        blocks.append(_Block("paragraph", (
            "A set-point derivative is identified when its band is narrow against the estimate, the input it is "
            "taken with was excited in the flight, enough training rows lie near the condition, the condition is "
            "inside the training envelope, and the FLM and the FFNN agree. The band measures how much refits vary "
            "and the agreement the model form; neither sees an error both models share. Every number behind the "
            f"verdicts: {_link(extra['identifiability'].name, run_dir)}.")))
        blocks.append(_Block("table", "Table 5. Identifiability verdict per derivative, condition and model.",
                             _identifiability_display(identifiability)))
    number = 6
    if "hysteresis" in extra:
        shown, note = _hysteresis_display(_read(extra["hysteresis"]))
        blocks.append(_Block("heading", _EXTRA_TITLES["hysteresis"], anchor="hysteresis"))
        blocks.append(_Block("paragraph", note))
        blocks.append(_Block("table", f"Table {number}. Hysteresis loops in pure sideslip.", shown))
        number += 1
    if ground is not None:
        blocks.append(_Block("heading", _EXTRA_TITLES["ground_effect"], anchor="ground-effect"))
        blocks.append(_Block("paragraph", "Each quantity out of ground effect (the largest h/b) and at the lowest "
                                          "h/b the flight reached, per case; a change smaller than the band "
                                          "width is not resolved."))
        blocks.append(_Block("table", f"Table {number}. Ground effect at alpha = 3 deg.",
                             _ground_effect_display(ground)))
        number += 1
    for name in ("not_applicable", "windshear_exceedances"):
        if name in extra:
            table = _text_table(extra[name])
            blocks.append(_Block("heading", _EXTRA_TITLES[name], anchor=name.replace("_", "-")))
            if table.empty:
                blocks.append(_Block("paragraph", "None."))
            else:
                if name == "windshear_exceedances":
                    table = table.rename(columns={"start": "start [s]", "end": "end [s]", "peak": "peak F-bar [-]"})
                blocks.append(_Block("table", f"Table {number}. {_EXTRA_TITLES[name]}.", table))
                number += 1
    if extrapolation is not None:
        blocks.append(_Block("heading", _EXTRA_TITLES["extrapolation"], anchor="extrapolation"))
        if extrapolation.empty:
            blocks.append(_Block("paragraph", "None: every analysis stayed inside the models' training envelopes."))
        else:
            blocks.append(_Block("table", f"Table {number}. Where the analyses drive a model outside its "
                                          "training envelope.", extrapolation))
            number += 1
    for name, path_ in extra.items():
        if name not in _EXTRA_TITLES:
            blocks.append(_Block("heading", name.replace("_", " ").capitalize(), anchor=name.replace("_", "-")))
            blocks.append(_Block("table", f"Table {number}. {name.replace('_', ' ')}.", _read(path_)))
            number += 1

    data_files = sorted(p.name for p in run_dir.glob(f"{_DATA_PREFIX}*.csv"))
    tables = [name for name in (*TABLE_FILES.values(), *(p.name for p in extra.values())) if (run_dir / name).is_file()]
    blocks.append(_Block("heading", "Data files", anchor="data-files"))
    blocks.append(_Block("paragraph", "Every table above as CSV: " + ", ".join(_link(n, run_dir) for n in tables)
                         + (". Series behind the figures: " + ", ".join(_link(n, run_dir) for n in data_files)
                            if data_files else "") + "."))

    blocks.append(_Block("heading", "Figures", anchor="figures"))
    listed = _read(run_dir / _FIGURES_FILE)
    figure_list = [] if listed is None else list(zip(listed["file"].astype(str), listed["caption"].astype(str)))
    seen = {file for file, _ in figure_list}
    found_pngs = [p.relative_to(run_dir).as_posix() for p in sorted(run_dir.rglob("*.png"))]
    # further figures, the training runs' prediction figures last
    for relative in sorted((r for r in found_pngs if r not in seen), key=lambda r: (r.endswith("prediction.png"), r)):
        figure_list.append((relative, _default_caption(relative)))
    if not figure_list:
        blocks.append(_Block("paragraph", "No figures in this run."))
    for n, (file, caption) in enumerate(figure_list, start=1):
        if not (run_dir / file).is_file():
            raise ValueError(f"rebuild_report: {_FIGURES_FILE} lists {file}, which is not in {run_dir}")
        blocks.append(_Block("figure", f"Figure {n}. {caption}", path=file, anchor=f"figure-{n}"))

    markdown = run_dir / "report.md"
    markdown.write_text(_render_markdown(blocks), encoding="utf-8")
    (run_dir / "report.html").write_text(_render_html(blocks, title, run_dir), encoding="utf-8")
    return markdown


def analysis_report(
    run_dir: str | Path,
    processed: pd.DataFrame,
    models: Mapping[str, Mapping[str, object]],
    *,
    aircraft: object,
    table2: pd.DataFrame | None = None,
    table3: pd.DataFrame | None = None,
    truth: pd.DataFrame | None = None,
    true_derivatives: Callable[[pd.DataFrame], pd.DataFrame] | None = None,
    path_truth: pd.DataFrame | None = None,
    meta: Mapping[str, object] | None = None,
    extra_figures: Mapping[str | Path, str | None] | None = None,
    config: AnalysisConfig | None = None,
) -> Path:
    """Run the section-VI analyses on the models (:func:`~neurofuzzy.analysis.section6.analyse_models`)
    and write the whole report into ``run_dir`` (:func:`render_analysis`); returns ``report.md``.

    Arguments as those two functions take them; ``truth``/``true_derivatives`` and ``config`` go
    to the analyses, the rest to the rendering.
    """
    config = config or AnalysisConfig()
    result = analyse_models(processed, models, aircraft=aircraft, truth=truth,
                            true_derivatives=true_derivatives, config=config)
    return render_analysis(run_dir, processed, models, result, table2=table2, table3=table3,
                           path_truth=path_truth, meta=meta, extra_figures=extra_figures, config=config)


def render_analysis(
    run_dir: str | Path,
    processed: pd.DataFrame,
    models: Mapping[str, Mapping[str, object]],
    result: ModelAnalysis,
    *,
    table2: pd.DataFrame | None = None,
    table3: pd.DataFrame | None = None,
    path_truth: pd.DataFrame | None = None,
    meta: Mapping[str, object] | None = None,
    facts: Mapping[str, str] | None = None,
    extra_figures: Mapping[str | Path, str | None] | None = None,
    data_tables: Mapping[str, pd.DataFrame] | None = None,
    config: AnalysisConfig | None = None,
    reconstructed: Mapping[str, str] | None = None,
) -> Path:
    """Draw Figs. 1, 5-11 (and the oscillatory derivatives along the path) of an analysed flight
    and write the report with Tables 2-4, the identifiability and hysteresis tables and the data
    series into ``run_dir``; returns the path of ``report.md``.

    ``processed``: the processed table of the flight; ``models``: label -> coefficient -> model or
    :class:`~neurofuzzy.analysis.ensemble.ModelEnsemble` (Fig. 5); ``result``: their
    :class:`~neurofuzzy.analysis.section6.ModelAnalysis`. ``table2``/``table3``: the wind and
    model-accuracy tables; ``path_truth``: true derivatives along the path (``t`` and names);
    ``meta``: facts of the flight for :func:`flight_summary` (``touchdown_time`` [s] the time
    origin of the figures where given); ``facts``: further facts for the findings (e.g.
    ``windshear_threshold``); ``extra_figures``: further PNGs in ``run_dir`` (e.g. the windshear
    figure) -> caption, or ``None`` for the default caption of its file name
    (:data:`FIGURE_CAPTIONS`); ``data_tables``: further series written as ``data_<name>.csv``.
    ``reconstructed``: angle -> the coefficient whose relation the compatibility check read the
    angle from (:func:`neurofuzzy.analysis.phenomena.reconstructed_angles`); the hysteresis table
    then says which loops' damping the record cannot hold.
    """
    config = config or AnalysisConfig()
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    meta = dict(meta or {})
    airborne = result.airborne(processed)
    touchdown = _touchdown(processed, meta)
    written: dict[Path, str | None] = {}
    written[figures.flight_overview(processed, run_dir / "fig01_flight.png", touchdown=touchdown)] = None
    coefficients = [c for c in ("Cx", "CN", "Cm", "Cy", "Cl", "Cn")
                    if c in processed.columns and any(c in by for by in models.values())]
    # Fig. 5 over the airborne rows, where the models were trained
    predictions = {label: {c: evaluate(by[c], airborne) for c in coefficients if c in by}
                   for label, by in models.items()}
    written[figures.coefficient_histories(airborne, predictions, run_dir / "fig05_coefficients.png", coefficients,
                                          touchdown=touchdown)] = None
    histories = result.model_histories or {config.path_model: result.histories}
    written[figures.derivative_histories(histories, config.longitudinal_path,
                                         run_dir / "fig06_longitudinal_derivatives.png",
                                         title="Longitudinal stability and control derivatives",
                                         truth=path_truth, touchdown=touchdown)] = None
    written[figures.derivative_histories(histories, config.lateral_path, run_dir / "fig07_lateral_derivatives.png",
                                         title="Lateral-directional derivatives", truth=path_truth,
                                         touchdown=touchdown)] = None
    written[figures.derivative_histories({config.path_model: result.oscillatory}, config.oscillatory_path,
                                         run_dir / "fig07b_oscillatory_derivatives.png",
                                         title="Oscillatory derivatives (small-amplitude oscillation)",
                                         touchdown=touchdown)] = None
    ground = result.ground_effect
    if ground is not None:
        written[figures.ground_effect_curves(ground, ["CN", "CNa_osc"], run_dir / "fig08_ground_effect_CN.png",
                                             model=config.path_model)] = None
        written[figures.ground_effect_curves(ground, ["Cm", "Cma_osc"], run_dir / "fig09_ground_effect_Cm.png",
                                             model=config.path_model)] = None
        written[figures.ground_effect_curves(ground, ["Cmde"], run_dir / "fig10_ground_effect_Cmde.png",
                                             title="Elevator effectiveness at alpha = 3 deg",
                                             model=config.path_model)] = None
    written[figures.hysteresis_loops(result.loops, run_dir / "fig11_hysteresis.png", model=config.path_model)] = None
    written.update({Path(path): caption for path, caption in (extra_figures or {}).items()})
    # the processing's figures (process/fig1-3, the paper's Figs. 1-3) first, then by file name
    ordered = dict(sorted(written.items(), key=lambda item: (item[0].parent.name != "process", item[0].name)))
    return write_report(
        run_dir,
        flight=flight_summary(processed, meta),
        facts={**flight_facts(processed, meta), "path_model": config.path_model,
               "set_point_grid": config.set_points.grid,
               "set_point_quantiles": "/".join(f"{q:g}" for q in config.set_points.quantiles), **(facts or {})},
        table2=table2,
        table3=table3,
        table4=result.table4,
        figures=ordered,
        extra_tables={"identifiability": result.identifiability[identifiability_columns(result.identifiability)],
                      "hysteresis": _loop_provenance(result.loop_table, reconstructed or {}),
                      "extrapolation": result.extrapolation[list(EXTRAPOLATION_COLUMNS)],
                      **({"not_applicable": pd.DataFrame(list(result.not_applicable.items()),
                                                         columns=["analysis", "why"])}
                         if result.not_applicable else {})},
        data_tables={"derivatives_path": result.histories, "oscillatory_path": result.oscillatory,
                     **{f"derivatives_path_{label.lower()}": frame for label, frame in histories.items()
                        if label != config.path_model},
                     **({} if ground is None else {"ground_effect": ground}), **(data_tables or {})},
        title=config.title,
        r2_target=config.r2_target,
    )
