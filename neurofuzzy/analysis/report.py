"""The run report: ``report.md`` and ``report.html`` with the paper's tables and figures, plus CSVs.

:func:`write_report` takes plain DataFrames and figure paths (so a pipeline can call it), writes
every table as CSV next to the report under fixed names, then renders Markdown and HTML from the
same content (images by relative path). :func:`rebuild_report` renders the report again from the
CSVs and PNGs found in a run folder (``python -m neurofuzzy report RUN_DIR``).

Files in the run folder:

- ``table2_wind.csv`` (Table 2: wind along the path), ``table3_models.csv`` (:data:`TABLE3_COLUMNS`),
  ``table4_derivatives.csv`` (:data:`neurofuzzy.analysis.derivatives.TABLE4_COLUMNS`);
- ``report_flight.csv`` (``quantity``, ``value``, ``unit``), ``report_figures.csv`` (``file``,
  ``caption``), further tables shown in the report as ``report_table_<name>.csv``, and series
  behind the figures as ``data_<name>.csv``.
"""

from __future__ import annotations

import html
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from neurofuzzy.analysis import figures
from neurofuzzy.analysis.derivatives import TABLE4_COLUMNS, evaluate
from neurofuzzy.analysis.section6 import IDENTIFIABILITY_COLUMNS, AnalysisConfig, ModelAnalysis, analyse_models
from neurofuzzy.flight.units import DEG_PER_RAD

__all__ = [
    "TABLE3_COLUMNS",
    "TABLE_FILES",
    "FIGURE_CAPTIONS",
    "flight_summary",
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
_FIGURES_FILE = "report_figures.csv"
_EXTRA_PREFIX = "report_table_"
_DATA_PREFIX = "data_"

#: Default caption of each figure file name the project writes (see ``analysis/figures.py``).
FIGURE_CAPTIONS: dict[str, str] = {
    "fig01_flight.png": "The flight: height of the CG above ground, true airspeed, angle of attack and "
                        "sideslip, and control deflections against time (cf. the paper's Fig. 1).",
    "fig05_coefficients.png": "Aerodynamic coefficients from the flight data (measured) and as estimated by "
                              "the fuzzy-logic model (FLM) and the neural net (FFNN) (cf. Fig. 5).",
    "fig06_longitudinal_derivatives.png": "Longitudinal stability and control derivatives along the flight "
                                          "path, about the instantaneous condition, with ensemble bands (cf. Fig. 6).",
    "fig07_lateral_derivatives.png": "Lateral-directional stability, damping and control derivatives along the "
                                     "flight path, with ensemble bands (cf. Fig. 7).",
    "fig07b_oscillatory_derivatives.png": "Oscillatory derivatives along the flight path by the small-amplitude "
                                          "oscillation method (k1 = 0.05, amplitude 2.5 deg, 1 deg near the "
                                          "envelope edge): (C_Na)osc, (C_ma)osc (Eqs. 8-9), the pitch damping "
                                          "C_mq + C_madot and (C_nr)osc (Eq. 10).",
    "fig08_ground_effect_CN.png": "Normal-force coefficient C_N and oscillatory derivative (C_Na)osc against h/b "
                                  "at alpha = 3 deg: static and dynamic ground effect, with and without sideslip "
                                  "(cf. Fig. 8).",
    "fig09_ground_effect_Cm.png": "Pitching-moment coefficient C_m and oscillatory derivative (C_ma)osc against "
                                  "h/b at alpha = 3 deg (cf. Fig. 9).",
    "fig10_ground_effect_Cmde.png": "Elevator effectiveness C_mde against h/b at alpha = 3 deg (cf. Fig. 10).",
    "fig11_hysteresis.png": "Hysteresis loops of C_y and C_n in pure sideslipping motions at several reduced "
                            "frequencies k2; clockwise loops mean positive, counterclockwise negative "
                            "beta-dot damping (cf. Fig. 11).",
    "fig12_windshear.png": "Head wind, crosswind and the F factor with its 1-km average against the "
                           "threshold (cf. Fig. 12).",
}

#: Titles of known extra tables (``report_table_<name>.csv``).
_EXTRA_TITLES = {
    "identifiability": "Identifiability of the set-point derivatives",
    "hysteresis": "Hysteresis loops in pure sideslip",
    "oscillatory": "Oscillatory derivatives",
    "ground_effect": "Ground effect at alpha = 3 deg",
    "not_applicable": "Analyses this flight holds nothing for",
}

#: What a reader needs to read a known extra table, shown above it.
_EXTRA_NOTES = {
    "identifiability": (
        "A set-point derivative is identified when its ensemble band is narrow against the estimate "
        "(relative_width), the input it is taken with was excited in the flight (excitation: its training "
        "range in perturbation steps), enough training rows lie near the condition (support), the condition "
        "is inside the training envelope (outside), and the FLM and the FFNN agree (disagreement: the spread "
        "of their estimates over the mean |estimate|). The band measures how much refits vary and the "
        "agreement the model form; neither sees an error both models share."
    ),
}



def flight_summary(processed: pd.DataFrame, meta: Mapping[str, object] | None = None) -> pd.DataFrame:
    """What the reader needs to know of the flight: DataFrame with ``quantity``, ``value``, ``unit``.

    From the processed table (``t``, ``V``, ``h``, ``alpha``, ``beta``; ``airborne``, ``phi``
    where present) and ``meta`` (e.g. scenario, aircraft, source file), shown first as text.
    """
    missing = [c for c in ("t", "V", "h", "alpha", "beta") if c not in processed.columns]
    if missing:
        raise ValueError(f"flight_summary: the processed table lacks the column(s) {missing}")
    rows: list[tuple[str, object, str]] = [(str(k), str(v), "") for k, v in (meta or {}).items()]
    t = processed["t"].to_numpy(dtype=np.float64)
    rows += [("samples", str(len(processed)), ""), ("start time", f"{t[0]:.2f}", "s"),
             ("duration", f"{t[-1] - t[0]:.2f}", "s")]
    if "airborne" in processed.columns:
        on_ground = ~processed["airborne"].astype(bool).to_numpy()
        if on_ground.any():
            rows.append(("first time on the ground (touchdown)", f"{t[np.argmax(on_ground)]:.2f}", "s"))
    rows += [
        ("height of the CG above ground, first / last", f"{processed['h'].iloc[0]:.1f} / {processed['h'].iloc[-1]:.1f}", "m"),
        ("true airspeed, min / max", f"{processed['V'].min():.1f} / {processed['V'].max():.1f}", "m/s"),
        ("angle of attack, min / max", f"{processed['alpha'].min() * DEG_PER_RAD:.2f} / {processed['alpha'].max() * DEG_PER_RAD:.2f}", "deg"),
        ("sideslip, min / max", f"{processed['beta'].min() * DEG_PER_RAD:.2f} / {processed['beta'].max() * DEG_PER_RAD:.2f}", "deg"),
    ]
    if "phi" in processed.columns:
        rows.append(("largest bank angle", f"{processed['phi'].abs().max() * DEG_PER_RAD:.2f}", "deg"))
    return pd.DataFrame(rows, columns=["quantity", "value", "unit"])


@dataclass
class _Block:
    """One piece of report content: a heading, a paragraph, a table or a figure."""

    kind: str
    text: str = ""
    table: pd.DataFrame | None = None
    path: str = ""


def _cell(value: object) -> str:
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (float, np.floating)):
        if not math.isfinite(value):
            return "n/a"
        return f"{value:.4g}"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    return str(value)


def _markdown_table(table: pd.DataFrame) -> str:
    header = "| " + " | ".join(str(c) for c in table.columns) + " |"
    rule = "|" + "|".join("---" for _ in table.columns) + "|"
    body = ["| " + " | ".join(_cell(v).replace("|", "\\|") for v in row) + " |"
            for row in table.itertuples(index=False)]
    return "\n".join([header, rule, *body])


def _html_table(table: pd.DataFrame) -> str:
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in table.columns)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(_cell(v))}</td>" for v in row) + "</tr>"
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
        elif block.kind == "paragraph":
            parts.append(block.text)
        elif block.kind == "table":
            parts.append((f"*{block.text}*\n\n" if block.text else "") + _markdown_table(block.table))
        elif block.kind == "figure":
            parts.append(f"![{block.text}]({block.path})\n\n*{block.text}*")
    return "\n\n".join(parts) + "\n"


_CSS = ("body{font-family:sans-serif;max-width:70em;margin:2em auto;line-height:1.4}"
        "table{border-collapse:collapse;margin:0.5em 0 1.5em}td,th{border:1px solid #bbb;padding:2px 8px;"
        "text-align:right}th{background:#eee}img{max-width:100%}figcaption{font-style:italic}")


def _render_html(blocks: Sequence[_Block], title: str) -> str:
    parts = [f"<!DOCTYPE html>\n<html>\n<head><meta charset=\"utf-8\"><title>{html.escape(title)}</title>"
             f"<style>{_CSS}</style></head>\n<body>"]
    for block in blocks:
        if block.kind == "title":
            parts.append(f"<h1>{html.escape(block.text)}</h1>")
        elif block.kind == "heading":
            parts.append(f"<h2>{html.escape(block.text)}</h2>")
        elif block.kind == "paragraph":
            parts.append(f"<p>{html.escape(block.text)}</p>")
        elif block.kind == "table":
            caption = f"<p><em>{html.escape(block.text)}</em></p>\n" if block.text else ""
            parts.append(caption + _html_table(block.table))
        elif block.kind == "figure":
            parts.append(f"<figure><img src=\"{html.escape(block.path)}\" alt=\"{html.escape(block.text)}\">"
                         f"<figcaption>{html.escape(block.text)}</figcaption></figure>")
    parts.append("</body>\n</html>\n")
    return "\n".join(parts)


def _check_columns(table: pd.DataFrame, expected: Sequence[str], name: str) -> pd.DataFrame:
    if not isinstance(table, pd.DataFrame):
        raise TypeError(f"write_report: {name} must be a DataFrame, got {type(table).__name__}")
    if tuple(table.columns) != tuple(expected):
        raise ValueError(f"write_report: {name} must have the columns {list(expected)}, got {list(table.columns)}")
    return table


def _table3_display(table3: pd.DataFrame, r2_target: float) -> tuple[pd.DataFrame, str]:
    shown = table3.copy()
    shown["meets target"] = shown["r2_val"] >= r2_target
    short = shown[~shown["meets target"]]
    if short.empty:
        verdict = f"All {len(shown)} models reach R^2 >= {r2_target:g} on the held-out blocks."
    else:
        listed = ", ".join(f"{r.coefficient} {r.model} ({_cell(r.r2_val)})" for r in short.itertuples())
        verdict = (f"{len(shown) - len(short)} of {len(shown)} models reach R^2 >= {r2_target:g} on the held-out "
                   f"blocks; below it: {listed}.")
    return shown, verdict


def _table4_display(table4: pd.DataFrame) -> pd.DataFrame:
    """Table 4 side by side: one row per (derivative, condition), per model estimate, band, error."""
    keys = list(dict.fromkeys(zip(table4["derivative"], table4["condition"])))
    records = []
    for derivative, condition in keys:
        rows = table4[(table4["derivative"] == derivative) & (table4["condition"] == condition)]
        truth = rows["truth"].dropna()
        record: dict[str, object] = {"derivative": derivative, "condition": condition,
                                     "truth": float(truth.iloc[0]) if len(truth) else float("nan")}
        for row in rows.itertuples():
            record[row.model] = row.estimate
            record[f"{row.model} band"] = (f"[{_cell(row.lower)}, {_cell(row.upper)}]"
                                           if np.isfinite(row.lower) and np.isfinite(row.upper) else "n/a")
            if np.isfinite(record["truth"]) and record["truth"] != 0:
                record[f"{row.model} error %"] = 100.0 * (row.estimate - record["truth"]) / abs(record["truth"])
        records.append(record)
    return pd.DataFrame.from_records(records)


def _relative(path: Path, run_dir: Path) -> str:
    """``path`` as seen from ``run_dir``; ``path`` is a file as written (absolute, or relative to
    the current directory, e.g. ``runs/x/fig.png``) or a name inside the run folder."""
    resolved = path if path.is_absolute() or path.exists() else run_dir / path
    try:
        return resolved.resolve().relative_to(run_dir.resolve()).as_posix()
    except ValueError as exc:
        raise ValueError(f"write_report: figure {path} is not inside the run folder {run_dir}") from exc


def write_report(
    run_dir: str | Path,
    *,
    flight: pd.DataFrame | None = None,
    table2: pd.DataFrame | None = None,
    table3: pd.DataFrame | None = None,
    table4: pd.DataFrame | None = None,
    figures: Mapping[str | Path, str] | Sequence[str | Path] | None = None,
    extra_tables: Mapping[str, pd.DataFrame] | None = None,
    data_tables: Mapping[str, pd.DataFrame] | None = None,
    title: str = "Aerodynamic analysis of a windshear landing from its flight data",
    r2_target: float = 0.95,
) -> Path:
    """Write the tables as CSV and ``report.md`` / ``report.html`` into ``run_dir``; returns the .md path.

    ``flight``: :func:`flight_summary` frame. ``table2``: the wind table (any columns).
    ``table3``: :data:`TABLE3_COLUMNS`; ``table4``: ``TABLE4_COLUMNS`` (exact order).
    ``figures``: PNG paths inside ``run_dir`` (relative to it or absolute), mapped to captions or
    listed (then the caption is :data:`FIGURE_CAPTIONS` by file name, else the file name).
    ``extra_tables``: name -> DataFrame, written as ``report_table_<name>.csv`` and shown.
    ``data_tables``: name -> DataFrame, written as ``data_<name>.csv`` and listed, not shown
    (long series such as derivative time histories). Sections whose
    input is ``None`` say that the run did not produce them.
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise ValueError(f"write_report: run folder {run_dir} does not exist")
    if flight is not None:
        _check_columns(flight, ("quantity", "value", "unit"), "flight").to_csv(run_dir / _FLIGHT_FILE, index=False)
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
        figure_list = [(_relative(Path(p), run_dir), str(c)) for p, c in figures.items()]
    else:
        figure_list = [(_relative(Path(p), run_dir), FIGURE_CAPTIONS.get(Path(p).name, Path(p).name))
                       for p in figures]
    pd.DataFrame(figure_list, columns=["file", "caption"]).to_csv(run_dir / _FIGURES_FILE, index=False)
    return rebuild_report(run_dir, title=title, r2_target=r2_target)


def _read(path: Path) -> pd.DataFrame | None:
    return pd.read_csv(path) if path.is_file() else None


def rebuild_report(
    run_dir: str | Path,
    *,
    title: str = "Aerodynamic analysis of a windshear landing from its flight data",
    r2_target: float = 0.95,
) -> Path:
    """Render ``report.md`` and ``report.html`` from the CSVs and PNGs in ``run_dir``; returns the .md path.

    PNGs listed in ``report_figures.csv`` come first with their captions, then any other PNG in
    ``run_dir`` or its subfolders (sorted, caption from :data:`FIGURE_CAPTIONS` or the file name).
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise ValueError(f"rebuild_report: run folder {run_dir} does not exist")
    blocks = [_Block("title", title), _Block("paragraph", (
        "Wind reconstructed along the flight path by an extended Kalman filter and smoother over the flight-data-"
        "recorder channels; aerodynamic coefficients from the six-degree-of-freedom equations; unsteady models of "
        "each coefficient by a fuzzy-logic model (FLM) and a feed-forward neural net (FFNN); and from the models "
        "the stability and control derivatives, oscillatory derivatives, ground effect and hysteresis. Angles in "
        "the tables are in degrees where labelled, derivatives per radian, rate derivatives per q cbar/2V, "
        "p b/2V, r b/2V."))]

    blocks.append(_Block("heading", "The flight"))
    # text table: empty units stay empty strings, not NaN
    flight = pd.read_csv(run_dir / _FLIGHT_FILE, dtype=str, keep_default_na=False) \
        if (run_dir / _FLIGHT_FILE).is_file() else None
    if flight is None:
        blocks.append(_Block("paragraph", "No flight summary was written for this run."))
    else:
        blocks.append(_Block("table", "", flight))

    blocks.append(_Block("heading", "Table 2: wind along the flight path"))
    table2 = _read(run_dir / TABLE_FILES["table2"])
    blocks.append(_Block("table", "", table2) if table2 is not None
                  else _Block("paragraph", "No wind table (table2_wind.csv) in this run."))

    blocks.append(_Block("heading", "Table 3: model accuracy"))
    table3 = _read(run_dir / TABLE_FILES["table3"])
    if table3 is None:
        blocks.append(_Block("paragraph", "No model table (table3_models.csv) in this run."))
    else:
        shown, verdict = _table3_display(table3, r2_target)
        blocks.append(_Block("paragraph", "R^2 (Eq. 6) on the training rows and on held-out contiguous time blocks, "
                                          "fitting iterations and wall seconds. " + verdict))
        blocks.append(_Block("table", "", shown))

    blocks.append(_Block("heading", "Table 4: derivatives at set points"))
    table4 = _read(run_dir / TABLE_FILES["table4"])
    if table4 is None:
        blocks.append(_Block("paragraph", "No derivative table (table4_derivatives.csv) in this run."))
    else:
        blocks.append(_Block("paragraph", (
            "Central differences (delta = 1 deg) about set points in the form of the paper's Table 4: alpha at "
            "0/5/10 deg for the longitudinal derivatives, beta at 0/-5/-10 deg for the lateral ones, controls at "
            "their flight averages, dynamic inputs zero. Bands are the ensemble intervals (n/a: no ensemble); "
            "truth is the simulation's own derivative at the same condition where the flight was simulated.")))
        blocks.append(_Block("table", "", _table4_display(table4)))

    extras = sorted(run_dir.glob(f"{_EXTRA_PREFIX}*.csv"))
    for path in extras:
        name = path.stem[len(_EXTRA_PREFIX):]
        blocks.append(_Block("heading", _EXTRA_TITLES.get(name, name.replace("_", " "))))
        if name in _EXTRA_NOTES:
            blocks.append(_Block("paragraph", _EXTRA_NOTES[name]))
        blocks.append(_Block("table", "", pd.read_csv(path)))

    data_files = sorted(path.name for path in run_dir.glob(f"{_DATA_PREFIX}*.csv"))
    if data_files:
        blocks.append(_Block("heading", "Data files"))
        blocks.append(_Block("paragraph", "Series behind the figures, as CSV next to this report: "
                                          + ", ".join(data_files) + "."))

    blocks.append(_Block("heading", "Figures"))
    listed = _read(run_dir / _FIGURES_FILE)
    figure_list = [] if listed is None else list(zip(listed["file"].astype(str), listed["caption"].astype(str)))
    seen = {file for file, _ in figure_list}
    for path in sorted(run_dir.rglob("*.png")):
        relative = path.relative_to(run_dir).as_posix()
        if relative not in seen:
            figure_list.append((relative, FIGURE_CAPTIONS.get(path.name, path.name)))
    if not figure_list:
        blocks.append(_Block("paragraph", "No figures in this run."))
    for number, (file, caption) in enumerate(figure_list, start=1):
        if not (run_dir / file).is_file():
            raise ValueError(f"rebuild_report: {_FIGURES_FILE} lists {file}, which is not in {run_dir}")
        blocks.append(_Block("figure", f"Figure {number}. {caption}", path=file))

    markdown = run_dir / "report.md"
    markdown.write_text(_render_markdown(blocks), encoding="utf-8")
    (run_dir / "report.html").write_text(_render_html(blocks, title), encoding="utf-8")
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
    extra_figures: Mapping[str | Path, str | None] | None = None,
    config: AnalysisConfig | None = None,
) -> Path:
    """Draw Figs. 1, 5-11 (and the oscillatory derivatives along the path) of an analysed flight
    and write the report with Tables 2-4, the identifiability and hysteresis tables and the data
    series into ``run_dir``; returns the path of ``report.md``.

    ``processed``: the processed table of the flight; ``models``: label -> coefficient -> model or
    :class:`~neurofuzzy.analysis.ensemble.ModelEnsemble` (Fig. 5); ``result``: their
    :class:`~neurofuzzy.analysis.section6.ModelAnalysis`. ``table2``/``table3``: the wind and
    model-accuracy tables; ``path_truth``: true derivatives along the path (``t`` and names);
    ``extra_figures``: further PNGs in ``run_dir`` (e.g. the windshear figure) -> caption, or
    ``None`` for the default caption of its file name (:data:`FIGURE_CAPTIONS`).
    """
    config = config or AnalysisConfig()
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    airborne = result.airborne(processed)
    touchdown = result.touchdown
    written: dict[Path, str] = {}

    def figure(path: Path) -> None:
        written[path] = FIGURE_CAPTIONS[path.name]

    figure(figures.flight_overview(processed, run_dir / "fig01_flight.png"))
    coefficients = [c for c in ("Cx", "CN", "Cm", "Cy", "Cl", "Cn")
                    if c in processed.columns and any(c in by for by in models.values())]
    # Fig. 5 over the airborne rows, where the models were trained
    predictions = {label: {c: evaluate(by[c], airborne) for c in coefficients if c in by}
                   for label, by in models.items()}
    figure(figures.coefficient_histories(airborne, predictions, run_dir / "fig05_coefficients.png", coefficients))
    histories = result.histories
    figure(figures.derivative_histories(histories, config.longitudinal_path,
                                        run_dir / "fig06_longitudinal_derivatives.png",
                                        title="Longitudinal stability and control derivatives",
                                        label=config.path_model, truth=path_truth, touchdown=touchdown))
    figure(figures.derivative_histories(histories, config.lateral_path, run_dir / "fig07_lateral_derivatives.png",
                                        title="Lateral-directional derivatives", label=config.path_model,
                                        truth=path_truth, touchdown=touchdown))
    figure(figures.derivative_histories(result.oscillatory, config.oscillatory_path,
                                        run_dir / "fig07b_oscillatory_derivatives.png",
                                        title="Oscillatory derivatives (small-amplitude oscillation)",
                                        label=config.path_model, touchdown=touchdown))
    ground = result.ground_effect
    if ground is not None:
        figure(figures.ground_effect_curves(ground, ["CN", "CNa_osc"], run_dir / "fig08_ground_effect_CN.png"))
        figure(figures.ground_effect_curves(ground, ["Cm", "Cma_osc"], run_dir / "fig09_ground_effect_Cm.png"))
        figure(figures.ground_effect_curves(ground, ["Cmde"], run_dir / "fig10_ground_effect_Cmde.png",
                                            title="Elevator effectiveness at alpha = 3 deg"))
    figure(figures.hysteresis_loops(result.loops, run_dir / "fig11_hysteresis.png"))

    for path, caption in (extra_figures or {}).items():
        if caption is None and Path(path).name not in FIGURE_CAPTIONS:
            raise ValueError(f"render_analysis: no default caption for {Path(path).name}; pass one")
        written[Path(path)] = (
            caption if caption is not None else FIGURE_CAPTIONS[Path(path).name])
    return write_report(
        run_dir,
        flight=flight_summary(processed, meta),
        table2=table2,
        table3=table3,
        table4=result.table4,
        figures=written,
        extra_tables={"identifiability": result.identifiability[list(IDENTIFIABILITY_COLUMNS)],
                      "hysteresis": result.loop_table,
                      **({"not_applicable": pd.DataFrame(list(result.not_applicable.items()),
                                                         columns=["analysis", "why"])}
                         if result.not_applicable else {})},
        data_tables={"derivatives_path": histories, "oscillatory_path": result.oscillatory,
                     **({} if ground is None else {"ground_effect": ground})},
        title=config.title,
        r2_target=config.r2_target,
    )
