"""The stages of ``analyse``, each a function with a typed result, and :func:`analyse` that chains them.

::

    read_stage          FDR file + mapping + aircraft        -> RecordStage (record, aircraft)
    compat_stage        EKF + RTS smoother                   -> CompatStage (state, Table 2)
    coefficients_stage  6-DOF equations                      -> CoefficientsStage (processed)
    models_stage        12 models and their ensembles        -> ModelsStage (runs, Table 3, ensembles)
    windshear_stage     F factor (Eqs. 11-12)                -> WindshearStage (hazard, exceedances)
    analysis_stage      section VI                           -> ModelAnalysis (Table 4, paths, ...)
    sensitivity_stage   reconstruction variants, refits      -> SensitivityStage (the verdict's changes)
    report_stage        figures, tables, report.md/.html     -> Path of report.md

Every stage result carries its diagnostics as plain data (``diagnostics``), which :func:`analyse`
gathers into the run folder's ``diagnostics.json``; the resolved config goes to ``config.yaml``
beside it, so ``analyse FDR --config RUN/config.yaml`` reproduces the run. A simulated flight
passes its :class:`Truth` along, and the tables and figures show it; the stages themselves never
touch the simulator.

Run folder::

    config.yaml  diagnostics.json  report.md  report.html  table2_wind.csv  table3_models.csv
    table4_derivatives.csv  fig01 ... fig12  data_*.csv  report_*.csv
    data_reconstruction_sensitivity.csv  (with analysis.identifiability.reconstruction_variants)
    process/     state.csv  processed.csv  fig1_flight_data.png  fig2_trajectory.png  fig3_heading.png
    models/      <coefficient>_<kind>/  (a training run each: config.yaml, model.pt, TensorBoard events)
"""

from __future__ import annotations

import contextlib
import dataclasses
import inspect
import json
import math
import time
import warnings
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import yaml
from tqdm.auto import tqdm

from neurofuzzy._threads import torch_threads
from neurofuzzy.analysis import figures as analysis_figures
from neurofuzzy.analysis.derivatives import identifiability_verdict
from neurofuzzy.analysis.ensemble import ModelEnsemble, bootstrap_flm, ffnn_ensemble
from neurofuzzy.analysis.phenomena import reconstructed_angles
from neurofuzzy.analysis.reconstruction_sensitivity import TrainingRows, reconstruction_sensitivity, variant_setup
from neurofuzzy.analysis.report import render_analysis, table2_with_truth
from neurofuzzy.analysis.section6 import ModelAnalysis, analyse_models
from neurofuzzy.analysis.windshear import WindshearConfig, exceedances, hazard_table
from neurofuzzy.export import load_model
from neurofuzzy.flight.aircraft import Aircraft, load_aircraft
from neurofuzzy.flight.coefficients import CoefficientOptions, extract_coefficients
from neurofuzzy.flight.compat import CompatOptions, reconstruct, wind_table
from neurofuzzy.flight.fdr import FDRRecord, read_fdr
from neurofuzzy.flight.figures import flight_data_figure, heading_figure, trajectory_figure
from neurofuzzy.flight.plausibility import PlausibilityReport, check_plausibility, enforce_plausibility
from neurofuzzy.pipeline.config import (
    COEFFICIENTS,
    ModelRunTemplate,
    ModelsConfig,
    PipelineConfig,
    RecordConfig,
    EnsemblesConfig,
    config_to_dict,
)
from neurofuzzy.trainer import RunResult, build_dataset, run as train_run

__all__ = [
    "Truth",
    "RecordStage",
    "CompatStage",
    "CoefficientsStage",
    "ModelsStage",
    "WindshearStage",
    "SensitivityStage",
    "AnalyseResult",
    "read_stage",
    "compat_stage",
    "coefficients_stage",
    "models_stage",
    "consequent_ridge",
    "windshear_stage",
    "analysis_stage",
    "sensitivity_stage",
    "with_sensitivity",
    "report_stage",
    "write_processing",
    "analyse",
    "FILES",
    "PROCESS_FILES",
]

LABELS = {"flm": "FLM", "ffnn": "FFNN"}
#: Files of the run folder that the stages write (relative to it).
FILES = {
    "config": "config.yaml",
    "diagnostics": "diagnostics.json",
    "process": "process",
    "models": "models",
    "windshear": "data_windshear.csv",
    "sensitivity": "data_reconstruction_sensitivity.csv",
    "exceedances": "report_table_windshear_exceedances.csv",
    "fig12": "fig12_windshear.png",
}
#: Files of the processing stages (read, compat, coefficients), inside their folder.
PROCESS_FILES = {
    "state": "state.csv",
    "processed": "processed.csv",
    "table2": "table2_wind.csv",
    "fig1": "fig1_flight_data.png",
    "fig2": "fig2_trajectory.png",
    "fig3": "fig3_heading.png",
}
_CAPTIONS = {
    "fig1": "Fig. 1 Time histories of flight data.",
    "fig2": "Fig. 2 Flight trajectory with horizontal and vertical wind profiles.",
    "fig3": "Fig. 3 Time histories of heading, tracking angles, and rudder position.",
}
#: The paper's Table 2 times [s before touchdown] (wind_table's default).
_TABLE2_TIMES = inspect.signature(wind_table).parameters["times_before_touchdown"].default


# ----------------------------------------------------------------------------------------------
# results
# ----------------------------------------------------------------------------------------------


@dataclass
class Truth:
    """What a simulated flight knows and a recorded one does not; every field is optional.

    ``table``: the truth time history (``docs/interfaces.md``, Truth table); ``path_derivatives``:
    true derivatives along the path (``t`` and names); ``set_point_derivatives``: a function from
    set-point conditions (processed-table columns, SI) to a row per condition with a column per
    derivative name (the simulator's virtual wind tunnel); ``meta``: scenario facts for the report.
    """

    table: pd.DataFrame | None = None
    path_derivatives: pd.DataFrame | None = None
    set_point_derivatives: Callable[[pd.DataFrame], pd.DataFrame] | None = None
    meta: dict = field(default_factory=dict)


@dataclass
class RecordStage:
    """The record read through its mapping (SI channels), the aircraft it is analysed with, and
    the cross-checks of its channels (``plausibility``; its certain findings stopped the read)."""

    record: FDRRecord
    aircraft: Aircraft
    plausibility: PlausibilityReport | None = None
    diagnostics: dict = field(default_factory=dict)


@dataclass
class CompatStage:
    """The compatibility check: the state table ``(N, ...)`` (``docs/interfaces.md``) and the
    Table 2 wind comparison at the paper's times the record covers (None without a touchdown
    time); ``diagnostics``: options, updates, outliers, NIS, gaps, observability, GPS residual."""

    state: pd.DataFrame
    table2: pd.DataFrame | None
    diagnostics: dict = field(default_factory=dict)


@dataclass
class CoefficientsStage:
    """The processed table the models train on (``docs/interfaces.md``) and how it was made."""

    processed: pd.DataFrame
    diagnostics: dict = field(default_factory=dict)


@dataclass
class ModelsStage:
    """The trained models: ``runs[label][coefficient]`` (training runs), ``table3`` (model
    accuracy, the paper's Table 3) and ``ensembles[label][coefficient]`` (the bands)."""

    runs: dict[str, dict[str, RunResult]]
    table3: pd.DataFrame
    ensembles: dict[str, dict[str, ModelEnsemble]]
    diagnostics: dict = field(default_factory=dict)


@dataclass
class WindshearStage:
    """The hazard along the path (:func:`~neurofuzzy.analysis.windshear.hazard_table`), its
    exceedances of the threshold, and the same from the truth where there is one."""

    hazard: pd.DataFrame
    exceedances: pd.DataFrame
    truth_hazard: pd.DataFrame | None = None
    diagnostics: dict = field(default_factory=dict)


@dataclass
class SensitivityStage:
    """The reconstruction-sensitivity check
    (:func:`~neurofuzzy.analysis.reconstruction_sensitivity.reconstruction_sensitivity`): per
    derivative, condition and model the refit on the default reconstruction (``refit``), on each
    variant (a column each) and the largest relative change; empty without variants."""

    table: pd.DataFrame
    diagnostics: dict = field(default_factory=dict)


@dataclass
class AnalyseResult:
    """Everything :func:`analyse` produced; ``seconds``: wall time per stage."""

    run_dir: Path
    config: PipelineConfig
    record: RecordStage
    compat: CompatStage
    coefficients: CoefficientsStage
    models: ModelsStage
    windshear: WindshearStage
    analysis: ModelAnalysis
    report: Path
    seconds: dict[str, float] = field(default_factory=dict)
    sensitivity: SensitivityStage | None = None


# ----------------------------------------------------------------------------------------------
# stages
# ----------------------------------------------------------------------------------------------


def _plain(value):
    """Diagnostics as JSON data: numpy scalars and arrays become numbers and lists."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, (np.floating, float)):
        return None if not math.isfinite(float(value)) else float(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, Path):
        return str(value)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return _plain(dataclasses.asdict(value))
    return value


def read_stage(fdr: str | Path | pd.DataFrame, config: RecordConfig | None = None) -> RecordStage:
    """Read and validate the FDR file through its mapping, load the aircraft config, and
    cross-check the channels against each other (:mod:`neurofuzzy.flight.plausibility`).

    Raises: the errors of :func:`~neurofuzzy.flight.fdr.read_fdr` and
    :func:`~neurofuzzy.flight.aircraft.load_aircraft` (ValueError, FileNotFoundError); ValueError
    where channels certainly contradict each other (a unit or scale slip), naming them.

    Warns: DataWarning for the findings that are suspect, not certain.
    """
    config = config or RecordConfig()
    aircraft = load_aircraft(config.aircraft)
    # the config's facts replace the mapping's, which replace the file's own
    record = read_fdr(fdr, config.mapping, aircraft=aircraft, runway_heading_deg=config.runway_heading_deg,
                      field_elevation_ft=config.field_elevation_ft,
                      magnetic_variation_deg=config.magnetic_variation_deg,
                      touchdown_time_s=config.touchdown_time_s,
                      allow_aircraft_mismatch=config.allow_aircraft_mismatch)
    # the channels against each other before the filter sees them: certain findings stop here
    plausibility = check_plausibility(record, aircraft)
    enforce_plausibility(plausibility, source=str(record.meta.get("source", "record")))
    diagnostics = {
        "source": str(record.meta.get("source", "")),
        "plausibility": {"checks": plausibility.checks, "statistics": plausibility.statistics,
                         "suspect": [f.message() for f in plausibility.suspect]},
        "aircraft": aircraft.name,
        "channels": {name: {"rate_hz": ch.rate_hz, "samples": len(ch), "source": ch.source}
                     for name, ch in record.channels.items()},
        "meta": {k: v for k, v in record.meta.items() if isinstance(v, (str, int, float, bool, type(None)))},
    }
    return RecordStage(record, aircraft, plausibility, _plain(diagnostics))


def compat_stage(read: RecordStage, options: CompatOptions | None = None) -> CompatStage:
    """EKF + RTS smoother over the kinematics (:func:`~neurofuzzy.flight.compat.reconstruct`),
    and Table 2 at the paper's times the record covers where it has a touchdown time."""
    state = reconstruct(read.record, read.aircraft, options=options or CompatOptions())
    diagnostics = _plain(dict(state.attrs))
    state.attrs.clear()
    table2 = None
    touchdown = read.record.meta.get("touchdown_time")
    if touchdown is not None:
        span = (touchdown - state["t"].iloc[-1], touchdown - state["t"].iloc[0])
        times = [s for s in _TABLE2_TIMES if span[0] <= s <= span[1]]
        table2 = wind_table(state, read.record, times) if times else None
    return CompatStage(state, table2, diagnostics)


def coefficients_stage(read: RecordStage, compat: CompatStage,
                       options: CoefficientOptions | None = None) -> CoefficientsStage:
    """The six coefficients from the 6-DOF equations
    (:func:`~neurofuzzy.flight.coefficients.extract_coefficients`)."""
    processed = extract_coefficients(compat.state, read.record, read.aircraft, options=options)
    diagnostics = _plain(dict(processed.attrs))
    processed.attrs.clear()
    diagnostics["rows"] = len(processed)
    diagnostics["airborne_rows"] = int(processed["airborne"].sum()) if "airborne" in processed else None
    return CoefficientsStage(processed, diagnostics)


def _run_config(template: ModelRunTemplate, kind: str, coefficient: str, inputs: list[str], rows: str,
                train: str | pd.DataFrame, runs_dir: Path) -> dict:
    """The training run config of one coefficient model (``neurofuzzy.trainer.config``)."""
    raw = config_to_dict(template)
    return {
        "name": f"{coefficient}_{kind}",
        "seed": raw["seed"],
        "model": raw["model"],
        "structure": raw["structure"],
        "fit": raw["fit"],
        "data": {"train": train, "rows": rows, "inputs": list(inputs), "target": coefficient,
                 "split": raw["split"], "val_fraction": raw["val_fraction"], "n_blocks": raw["n_blocks"]},
        "output": {"runs_dir": str(runs_dir), "tensorboard": raw["tensorboard"]},
    }


def consequent_ridge(result: RunResult) -> float:
    """The ridge of the least-squares solve that gave a trained FLM its consequents: the
    structure search's (resolved where ``structure.ridge`` was left to the search) after a
    search, else ``fit.ridge``. Refits of the model (bootstrap members, the reconstruction
    variants) use the same, so that a refit on the model's own rows is the model."""
    return result.config.fit.ridge if result.structure is None else float(result.structure.ridge)


def _ensemble(result: RunResult, train: str | pd.DataFrame, config: EnsemblesConfig) -> ModelEnsemble:
    """Bootstrap refits (FLM) or fresh seeds (FFNN) of one trained model, on its own training rows."""
    loaded = load_model(result.run_dir / "model.pt")
    cfg = result.config
    dataset = build_dataset(cfg, train)
    x, y = dataset.train_tensors()
    if cfg.model.kind == "flm":
        return bootstrap_flm(loaded, x, y, n_members=config.flm_members, ridge=consequent_ridge(result))
    x_val, y_val = dataset.val_tensors()
    return ffnn_ensemble(loaded, x, y, n_members=config.ffnn_members, method=cfg.fit_method,
                         iterations=cfg.fit.iterations, lr=cfg.fit.lr, weight_decay=cfg.fit.weight_decay,
                         x_val=x_val, y_val=y_val, patience=cfg.fit.patience)


def models_stage(train: str | Path | pd.DataFrame, config: ModelsConfig | None = None,
                 ensembles: EnsemblesConfig | None = None, *, runs_dir: str | Path,
                 progress: bool = False) -> ModelsStage:
    """Train the coefficient models of ``config`` on the processed table and their ensembles.

    Args:
        train: the processed table, or the path of its CSV (then each model's ``config.yaml``
            names it, and ``python -m train RUN/models/<model>/config.yaml`` retrains it).
        config: which coefficients, on which inputs, with which run template per kind.
        ensembles: the ensemble sizes.
        runs_dir: where the models' training runs go (one folder each).
        progress: tqdm bars over the models and the ensembles.
    """
    config, ensembles = config or ModelsConfig(), ensembles or EnsemblesConfig()
    train = str(train) if isinstance(train, Path) else train
    jobs = [(coefficient, kind) for coefficient in COEFFICIENTS if coefficient in config.coefficients
            for kind in config.kinds]
    runs: dict[str, dict[str, RunResult]] = {}
    rows = []
    for coefficient, kind in tqdm(jobs, desc="models", unit="model", disable=not progress):
        inputs = config.input_sets[config.coefficients[coefficient]]
        result = train_run(_run_config(getattr(config, kind), kind, coefficient, inputs, config.rows, train,
                                       Path(runs_dir)))
        runs.setdefault(LABELS[kind], {})[coefficient] = result
        m = result.metrics
        rows.append({"coefficient": coefficient, "model": LABELS[kind], "r2_train": m["r2_train"],
                     "r2_val": m["r2_val"], "iterations": m["iterations"], "seconds": m["seconds"]})
    models = {label: {c: None for c in by} for label, by in runs.items()}
    for label, coefficient in tqdm([(lb, c) for lb, by in runs.items() for c in by], desc="ensembles",
                                   unit="model", disable=not progress):
        models[label][coefficient] = _ensemble(runs[label][coefficient], train, ensembles)
    diagnostics = {f"{row['coefficient']}_{row['model']}": {
        **{k: row[k] for k in ("r2_train", "r2_val", "iterations", "seconds")},
        **({"mf_counts": runs[row["model"]][row["coefficient"]].metrics["mf_counts"]}
           if "mf_counts" in runs[row["model"]][row["coefficient"]].metrics else {}),
    } for row in rows}
    return ModelsStage(runs, pd.DataFrame(rows), models, _plain(diagnostics))


def windshear_stage(state: pd.DataFrame, config: WindshearConfig | None = None,
                    truth: pd.DataFrame | None = None) -> WindshearStage:
    """The F factor along the path (Eqs. 11-12) from the estimated wind, its exceedances, and the
    same from the truth table where one is given."""
    config = config or WindshearConfig()
    hazard = hazard_table(state, config)
    found = exceedances(hazard["t"], hazard["F_bar"], config.threshold)
    truth_hazard = None if truth is None else hazard_table(truth, config)
    f_bar = hazard["F_bar"].to_numpy()
    peak = int(np.nanargmax(f_bar)) if np.isfinite(f_bar).any() else None
    diagnostics = {"threshold": config.threshold, "exceedances": len(found),
                   "max_F_bar": None if peak is None else float(f_bar[peak]),
                   "t_max_F_bar": None if peak is None else float(hazard["t"].iloc[peak])}
    return WindshearStage(hazard, found, truth_hazard, _plain(diagnostics))


def analysis_stage(processed: pd.DataFrame, models: ModelsStage, aircraft: Aircraft,
                   config=None, truth: Truth | None = None, *, rows: str = "model_row") -> ModelAnalysis:
    """The section-VI analyses (:func:`~neurofuzzy.analysis.section6.analyse_models`) of the
    ensembles, with the true derivatives at the same set points where the truth provides them;
    ``rows`` the models' training rows (``models.rows`` of the config)."""
    return analyse_models(processed, models.ensembles, aircraft=aircraft, config=config, rows=rows,
                          true_derivatives=None if truth is None else truth.set_point_derivatives)


def sensitivity_stage(read: RecordStage, compat: CompatStage, coefficients: CoefficientsStage, models: ModelsStage,
                      analysis: ModelAnalysis, config: PipelineConfig,
                      variants: tuple[str, ...] | None = None) -> SensitivityStage:
    """The reconstruction-sensitivity check: the compatibility check and the coefficients rerun
    under each variant (``variants``, default ``analysis.identifiability.reconstruction_variants``;
    :data:`~neurofuzzy.analysis.reconstruction_sensitivity.VARIANTS`) around ``config.compat``,
    every model's consequents refitted on its training rows of each, the set-point derivatives
    taken again. The variants' own filter warnings are counted in the diagnostics, not repeated."""
    variants = config.analysis.identifiability.reconstruction_variants if variants is None else tuple(variants)
    if not variants:
        return SensitivityStage(pd.DataFrame(), {"variants": []})
    moment_axes = tuple(compat.diagnostics.get("moment_relation") or ())
    processed, caught_warnings = {}, {}
    for name in variants:
        setup = variant_setup(name, config.compat, read.aircraft, moment_axes)
        if setup is None:  # this record's reconstruction is the default's under the variant
            processed[name], caught_warnings[name] = coefficients.processed, 0
            continue
        options, aircraft = setup
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                state = compat_stage(dataclasses.replace(read, aircraft=aircraft), options)
                processed[name] = coefficients_stage(read, state, config.coefficients).processed
            except ValueError as exc:
                raise ValueError(f"analysis.identifiability.reconstruction_variants: the record does not "
                                 f"reprocess under {name!r} ({exc}); leave that variant out") from exc
        caught_warnings[name] = len({(w.category, str(w.message)) for w in caught})
    training = {}
    for label, by_coefficient in models.runs.items():
        for coefficient, run in by_coefficient.items():
            dataset = build_dataset(run.config, coefficients.processed)
            training.setdefault(label, {})[coefficient] = TrainingRows(
                dataset.time[dataset.train_index].numpy(), run.config.data.target, consequent_ridge(run))
    table = reconstruction_sensitivity(models.ensembles, training, coefficients.processed, processed,
                                       analysis.set_points, config.analysis.set_point_derivatives,
                                       aircraft=read.aircraft)
    return SensitivityStage(table, _plain({"variants": list(variants), "warnings": caught_warnings}))


def with_sensitivity(analysis: ModelAnalysis, sensitivity: SensitivityStage, config) -> ModelAnalysis:
    """``analysis`` with the check's ``reconstruction_change`` and ``reconstruction_variant`` in its
    identifiability table and the verdict taken again under ``config``
    (:class:`~neurofuzzy.analysis.ensemble.IdentifiabilityConfig`)."""
    if sensitivity.table.empty:
        return analysis
    keys = ["derivative", "condition", "model"]
    columns = keys + ["reconstruction_change", "reconstruction_variant"]
    table = analysis.identifiability.drop(columns=columns[3:], errors="ignore").merge(
        sensitivity.table[columns], on=keys, how="left", validate="one_to_one")
    return dataclasses.replace(analysis, identifiability=identifiability_verdict(table, config))


def write_processing(out: str | Path, record: RecordStage, compat: CompatStage,
                     coefficients: CoefficientsStage) -> dict[Path, str]:
    """Write the processing stages' tables (:data:`PROCESS_FILES`: state, processed, Table 2) and
    the paper's Figs. 1-3 into ``out`` (created); returns the figures' paths -> captions."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    state, processed = compat.state, coefficients.processed
    state.to_csv(out / PROCESS_FILES["state"], index=False)
    processed.to_csv(out / PROCESS_FILES["processed"], index=False)
    if compat.table2 is not None:
        compat.table2.to_csv(out / PROCESS_FILES["table2"], index=False)
    return {
        flight_data_figure(state, processed, record.record, out / PROCESS_FILES["fig1"]): _CAPTIONS["fig1"],
        trajectory_figure(state, record.record, out / PROCESS_FILES["fig2"]): _CAPTIONS["fig2"],
        heading_figure(state, record.record, out / PROCESS_FILES["fig3"]): _CAPTIONS["fig3"],
    }


def report_stage(run_dir: Path, record: RecordStage, compat: CompatStage, coefficients: CoefficientsStage,
                 models: ModelsStage, windshear: WindshearStage, analysis: ModelAnalysis, config: PipelineConfig,
                 truth: Truth | None = None, figures: Mapping[Path, str] | None = None) -> Path:
    """Fig. 12 and the report with Tables 2-4 and Figs. 1, 5-11; ``figures``: further figures
    already drawn (Figs. 1-3 of the processing), captioned by the report's defaults. A simulated
    flight's truth goes beside the estimates: the true wind in Table 2 and Fig. 12."""
    run_dir = Path(run_dir)
    touchdown = record.record.meta.get("touchdown_time")
    heading = compat.state.attrs.get("runway_heading")
    windshear.hazard.to_csv(run_dir / FILES["windshear"], index=False)
    windshear.exceedances.to_csv(run_dir / FILES["exceedances"], index=False)
    true_wind = None if truth is None else truth.table
    fig12 = analysis_figures.windshear_history(compat.state, windshear.hazard, run_dir / FILES["fig12"],
                                               truth=true_wind, truth_hazard=windshear.truth_hazard,
                                               threshold=config.windshear.threshold, touchdown=touchdown)
    source = record.diagnostics.get("source")
    if source is not None and Path(source).resolve().is_relative_to(run_dir.resolve()):
        source = Path(source).resolve().relative_to(run_dir.resolve()).as_posix()
    meta = {"aircraft": record.aircraft.name, "source": source,
            "scenario": None if truth is None else truth.meta.get("scenario"),
            "touchdown_time": touchdown if touchdown is not None else (None if truth is None else truth.meta.get("touchdown_time")),
            "runway_heading_deg": None if heading is None else math.degrees(heading) % 360.0}
    table2 = compat.table2
    if table2 is not None and true_wind is not None:
        table2 = table2_with_truth(table2, true_wind, 0.0 if heading is None else heading)
    return render_analysis(run_dir, coefficients.processed, models.ensembles, analysis, table2=table2,
                           table3=models.table3, path_truth=None if truth is None else truth.path_derivatives,
                           meta={k: v for k, v in meta.items() if v is not None},
                           facts={"windshear_threshold": repr(config.windshear.threshold)},
                           extra_figures={**{path: None for path in (figures or {})}, fig12: None},
                           data_tables=None if windshear.truth_hazard is None
                           else {"windshear_truth": windshear.truth_hazard},
                           config=config.analysis, reconstructed=reconstructed_angles(compat.diagnostics))


# ----------------------------------------------------------------------------------------------
# the chain
# ----------------------------------------------------------------------------------------------


class _Observer:
    """Stage callbacks of :func:`analyse`; the command line passes one that prints."""

    @contextlib.contextmanager
    def stage(self, name: str, what: str) -> Iterator[dict]:
        yield {}


def analyse(
    fdr: str | Path | pd.DataFrame,
    config: PipelineConfig | None = None,
    *,
    run_dir: str | Path,
    truth: Truth | None = None,
    observer: _Observer | None = None,
    progress: bool = False,
) -> AnalyseResult:
    """The whole chain on one FDR file into ``run_dir`` (created; see the module docstring).

    Args:
        fdr: the FDR file (or a DataFrame in file layout).
        config: the pipeline config (defaults when None).
        run_dir: the run folder; must be new or empty.
        truth: what a simulated flight knows, shown beside the estimates.
        observer: an object whose ``stage(name, what)`` context manager wraps each stage and
            receives a dict to put a one-line ``summary`` in (the command line prints it).
        progress: tqdm bars on the long stages.

    Raises: the errors of the stages (ValueError, TypeError, FileNotFoundError), before any file
    is written where they come from the config or the record.
    """
    config = config or PipelineConfig()
    observer = observer or _Observer()
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / FILES["config"]).write_text(yaml.safe_dump(config_to_dict(config), sort_keys=False))
    seconds: dict[str, float] = {}
    stage_warnings: dict[str, list[str]] = {}
    diagnostics: dict[str, object] = {}

    @contextlib.contextmanager
    def stage(name: str, what: str):
        started = time.perf_counter()
        with observer.stage(name, what) as outcome:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                yield outcome
            # each distinct warning once into the diagnostics, then on to the caller's handlers
            distinct = {(w.category, str(w.message)): w for w in caught}
            if distinct:
                stage_warnings[name] = [f"{category.__name__}: {message}" for category, message in distinct]
            for w in distinct.values():
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        seconds[name] = time.perf_counter() - started

    def write_diagnostics():
        (run_dir / FILES["diagnostics"]).write_text(
            json.dumps({"seconds": seconds, "warnings": stage_warnings, **diagnostics}, indent=2, default=str)
            + "\n")

    with stage("read", "reading the FDR file through its mapping") as outcome:
        record = read_stage(fdr, config.record)
        diagnostics["record"] = record.diagnostics
        outcome["summary"] = (f"{len(record.record.channels)} channels over "
                              f"{record.record.time[-1] - record.record.time[0]:.0f} s; aircraft {record.aircraft.name}")
    with torch_threads(config.threads):
        with stage("compat", "compatibility check: EKF + RTS smoother, wind") as outcome:
            compat = compat_stage(record, config.compat)
            diagnostics["compat"] = compat.diagnostics
            outcome["summary"] = f"{len(compat.state)} state rows"
        with stage("coefficients", "coefficients from the 6-DOF equations") as outcome:
            coefficients = coefficients_stage(record, compat, config.coefficients)
            diagnostics["coefficients"] = coefficients.diagnostics
            process_figures = write_processing(run_dir / FILES["process"], record, compat, coefficients)
            outcome["summary"] = f"{coefficients.diagnostics['airborne_rows']} airborne rows"
        write_diagnostics()
        with stage("models", "training the coefficient models (FLM structure search, FFNN) and ensembles"):
            models = models_stage(run_dir / FILES["process"] / PROCESS_FILES["processed"], config.models, config.ensembles,
                                  runs_dir=run_dir / FILES["models"], progress=progress)
            diagnostics["models"] = models.diagnostics
        with stage("windshear", "windshear hazard along the path (F factor, Eqs. 11-12)") as outcome:
            windshear = windshear_stage(compat.state, config.windshear, None if truth is None else truth.table)
            diagnostics["windshear"] = windshear.diagnostics
            peak = windshear.diagnostics["max_F_bar"]
            outcome["summary"] = (f"max 1-km F-bar {peak if peak is None else round(peak, 3)} "
                                  f"(threshold {config.windshear.threshold}); "
                                  f"{windshear.diagnostics['exceedances']} exceedance(s)")
        with stage("analysis", "section-VI analyses: derivatives, oscillation, ground effect, hysteresis"):
            analysis = analysis_stage(coefficients.processed, models, record.aircraft, config.analysis, truth,
                                      rows=config.models.rows)
            # one EnvelopeWarning per model reaches the console; each place it sums up, here
            diagnostics["analysis"] = {"extrapolation": analysis.extrapolation.to_dict("records")}
        sensitivity = None
        if config.analysis.identifiability.reconstruction_variants:
            with stage("sensitivity", "reconstruction sensitivity: compat and coefficients under the variants, "
                                      "the models' consequents refitted") as outcome:
                sensitivity = sensitivity_stage(record, compat, coefficients, models, analysis, config)
                analysis = with_sensitivity(analysis, sensitivity, config.analysis.identifiability)
                diagnostics["sensitivity"] = sensitivity.diagnostics
                sensitivity.table.to_csv(run_dir / FILES["sensitivity"], index=False)
                flagged = int((analysis.identifiability["reason"] == "reconstruction-sensitive").sum())
                outcome["summary"] = (f"{len(sensitivity.diagnostics['variants'])} variant(s); "
                                      f"{flagged} derivative(s) reconstruction-sensitive")
        with stage("report", "figures and report"):
            report = report_stage(run_dir, record, compat, coefficients, models, windshear, analysis, config, truth,
                                  process_figures)
    write_diagnostics()
    return AnalyseResult(run_dir, config, record, compat, coefficients, models, windshear, analysis, report, seconds,
                         sensitivity)
