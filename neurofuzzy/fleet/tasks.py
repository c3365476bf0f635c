"""One flight = one task: the stages of :mod:`neurofuzzy.pipeline.stages`, run on one FDR file.

- ``screen``: :func:`~neurofuzzy.pipeline.stages.read_stage`,
  :func:`~neurofuzzy.pipeline.stages.compat_stage`,
  :func:`~neurofuzzy.pipeline.stages.coefficients_stage` and
  :func:`~neurofuzzy.pipeline.stages.windshear_stage`, with the same config sections
  ``analyse`` gives them, plus the plausibility cross-checks
  (:func:`~neurofuzzy.flight.plausibility.check_plausibility`, as ``read_stage`` ran them: certain
  findings stop the flight, suspect ones are counted); nothing is
  written.
- ``analyse``: :func:`~neurofuzzy.pipeline.stages.analyse` itself into the flight's run folder,
  and the derivatives along the path (the path model's, ``ModelAnalysis.histories``) with the
  conditions they hold at (``alpha``, ``beta`` [rad], ``h_b``) for the fleet envelope.

Either way the result is one row of the fleet table (:mod:`neurofuzzy.fleet.table` documents
the columns) built from the stage results. :func:`run_flight` never raises for a flight's own
failure: it returns a row with ``status = "failed"``, the stage that failed and the error line,
so one bad file does not stop a fleet.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib
import json
import math
import os
import resource
import shutil
import socket
import time
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pandas as pd

from neurofuzzy.fleet.manifest import FlightSpec
from neurofuzzy.flight.aircraft import aircraft_path
from neurofuzzy.flight.fdr import mapping_path
from neurofuzzy.flight.units import DEG_PER_RAD, FOOT, KNOT
from neurofuzzy.pipeline.config import PipelineConfig, config_to_dict

__all__ = ["STAGES", "SCREEN_STAGES", "FlightResult", "flight_config", "config_digest", "file_digest",
           "run_flight", "warm_worker"]

#: The fleet stages: the cheap screen of every flight and the whole analyse.
STAGES = ("screen", "analyse")
#: The pipeline stages the screen runs, in order.
SCREEN_STAGES = ("read", "compat", "coefficients", "windshear")
# changes when a row's meaning changes, so old results are redone
_ROW_VERSION = 1
#: Derivative-table columns besides the derivatives: time and the conditions (SI, rad).
CONDITION_COLUMNS = ("t", "alpha", "beta", "h_b")


@dataclass
class FlightResult:
    """What one task returns: its fleet-table ``row``, the derivatives along the path
    (``analyse`` only: ``CONDITION_COLUMNS`` then one column per derivative, per rad) and the
    distinct warnings of its stages (``Category: message``)."""

    row: dict
    derivatives: pd.DataFrame | None = None
    warnings: list[str] = field(default_factory=list)


def flight_config(config: PipelineConfig, spec: FlightSpec) -> PipelineConfig:
    """``config`` with the record facts the manifest gives for this flight (those it leaves
    empty keep the config's)."""
    given = {k: getattr(spec, k) for k in ("mapping", "aircraft", "runway_heading_deg", "field_elevation_ft")
             if getattr(spec, k) is not None}
    return config.replace(record=replace(config.record, **given)) if given else config


def warm_worker() -> None:
    """Import what a flight's task runs (the pipeline's stages, torch, the models), once per worker
    process at the cluster's start: the first task of each worker then costs what the others do,
    and a worker that cannot import fails before any flight is given to it."""
    importlib.import_module("neurofuzzy.pipeline.stages")


def config_digest(config: PipelineConfig, stage: str) -> str:
    """SHA-256 of the resolved config (every default written out), of the contents of the
    mapping and aircraft files it names, and of the stage: a result made with another config,
    an edited mapping or aircraft file, or for another stage, is redone."""
    record = config.record
    files = {"mapping": None if record.mapping is None else _named_file_digest(mapping_path, record.mapping),
             "aircraft": _named_file_digest(aircraft_path, record.aircraft)}
    payload = json.dumps({"stage": stage, "row_version": _ROW_VERSION, "config": config_to_dict(config),
                          "files": files}, sort_keys=True, default=str)
    return hashlib.sha256(payload.encode()).hexdigest()


def _named_file_digest(resolve, name) -> str | None:
    """The digest of the file a config names (``None`` where it does not resolve: the task
    itself then fails with the loader's error, recorded in its row)."""
    try:
        return file_digest(resolve(name))
    except (ValueError, OSError):
        return None


def file_digest(path: str | Path) -> str | None:
    """SHA-256 of a file's bytes (``None`` where it cannot be read)."""
    digest = hashlib.sha256()
    try:
        with open(path, "rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                digest.update(block)
    except OSError:
        return None
    return digest.hexdigest()


# ----------------------------------------------------------------------------------------------
# the row
# ----------------------------------------------------------------------------------------------


def _finite(value) -> float | None:
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def _at(state: pd.DataFrame, column: str, t: float) -> float:
    return float(np.interp(t, state["t"].to_numpy(), state[column].to_numpy()))


def _exceedance_text(found: pd.DataFrame) -> str:
    return "; ".join(f"{r.start:.1f}-{r.end:.1f} s (peak {r.peak:.3f})" for r in found.itertuples())


def _screen_columns(read, compat, windshear, plausibility, caught: list[str]) -> dict:
    """The screen's columns from the stage results (see :mod:`neurofuzzy.fleet.table`)."""
    record, state, ws = read.record, compat.state, windshear.diagnostics
    meta = record.meta
    touchdown = _finite(meta.get("touchdown_time"))
    heading = _finite(meta.get("runway_heading"))
    row = {
        "aircraft": meta.get("aircraft_type") or read.aircraft.type or read.aircraft.name,
        "aircraft_config": read.aircraft.name,
        "runway_heading_deg": None if heading is None else heading * DEG_PER_RAD,
        "field_elevation_ft": None if meta.get("field_elevation") is None else float(meta["field_elevation"]) / FOOT,
        "duration_s": float(record.time[-1] - record.time[0]),
        "touchdown_time_s": touchdown,
        "max_F_bar": _finite(ws["max_F_bar"]),
        "t_max_F_bar_s": _finite(ws["t_max_F_bar"]),
        "before_touchdown_max_F_bar_s": None,
        "height_max_F_bar_ft": None,
        "F_bar_threshold": float(ws["threshold"]),
        "n_exceedances": int(ws["exceedances"]),
        "exceedances": _exceedance_text(windshear.exceedances),
    }
    if row["t_max_F_bar_s"] is not None:
        row["height_max_F_bar_ft"] = _at(state, "h", row["t_max_F_bar_s"]) / FOOT
        if touchdown is not None:
            row["before_touchdown_max_F_bar_s"] = touchdown - row["t_max_F_bar_s"]
    # the wind at touchdown (state table, runway axes); NaN without a touchdown in the record
    inside = touchdown is not None and state["t"].iloc[0] <= touchdown <= state["t"].iloc[-1]
    for column, name in (("W_x", "headwind_td_kt"), ("W_y", "crosswind_td_kt"), ("W_z", "downdraft_td_kt"),
                         ("wind_speed", "wind_speed_td_kt")):
        row[name] = _at(state, column, touchdown) / KNOT if inside else None
    row["wind_from_td_deg"] = (float(state["wind_from"].iloc[int(np.argmin(np.abs(state["t"] - touchdown)))])
                               * DEG_PER_RAD) if inside else None
    # filter health
    diag = compat.diagnostics
    nis = {k: v for k, v in (diag.get("nis_mean") or {}).items() if v is not None}
    observability = diag.get("observability") or {}
    row.update({
        "nis_max": max(nis.values()) if nis else None,
        "nis_max_channel": max(nis, key=nis.get) if nis else "",
        "filter_warnings": sum(w.startswith("FilterWarning") for w in caught),
        "observability_warning": any(w.startswith("ObservabilityWarning") for w in caught),
        "outliers": len(diag.get("outliers") or []),
        "observability_median": _finite(observability.get("median")),
        "separable": observability.get("separable"),
        "trajectory_rms_m": _finite(diag.get("trajectory_rms")),
    })
    # data quality: spikes and stuck stretches (as the filter used them), plausibility cross-checks
    quality = diag.get("quality") or []
    row.update({
        "quality_flags": len(quality),
        "quality_channels": ",".join(sorted({q["channel"] for q in quality})),
        "plausibility_certain": len(plausibility.certain),
        "plausibility_suspect": len(plausibility.suspect),
        "plausibility_findings": "; ".join(f"{f.severity}: {f.message()}" for f in plausibility.findings),
        "warnings": len(caught),
    })
    return row


def _derivatives(analysis, processed: pd.DataFrame) -> pd.DataFrame:
    """The path derivatives (estimates, not the band columns) beside their conditions."""
    histories = analysis.histories
    names = [c for c in histories.columns if c != "t" and not c.endswith(("_lower", "_upper"))]
    conditions = processed.loc[histories.index, list(CONDITION_COLUMNS)].reset_index(drop=True)
    return pd.concat([conditions, histories[names].reset_index(drop=True)], axis=1)


# ----------------------------------------------------------------------------------------------
# the task
# ----------------------------------------------------------------------------------------------


class _StageTracker:
    """The observer of :func:`~neurofuzzy.pipeline.stages.analyse`: remembers the stage running."""

    def __init__(self):
        self.current = "read"

    @contextlib.contextmanager
    def stage(self, name: str, what: str):
        self.current = name
        yield {}


def _screen(spec: FlightSpec, config: PipelineConfig, tracker: _StageTracker):
    from neurofuzzy._threads import torch_threads
    from neurofuzzy.pipeline.stages import coefficients_stage, compat_stage, read_stage, windshear_stage

    tracker.current = "read"
    read = read_stage(spec.path, config.record)
    with torch_threads(config.threads):
        tracker.current = "compat"
        compat = compat_stage(read, config.compat)
        tracker.current = "coefficients"
        coefficients = coefficients_stage(read, compat, config.coefficients)
        tracker.current = "windshear"
        windshear = windshear_stage(compat.state, config.windshear)
    return read, compat, coefficients, windshear, read.plausibility, None


def _analyse(spec: FlightSpec, config: PipelineConfig, run_dir: Path, tracker: _StageTracker):
    from neurofuzzy.pipeline.stages import analyse

    if run_dir.exists():
        shutil.rmtree(run_dir)  # a redone flight starts from an empty run folder
    result = analyse(spec.path, config, run_dir=run_dir, observer=tracker)
    return result.record, result.compat, result.coefficients, result.windshear, result.record.plausibility, result


def _peak_rss_mb() -> float:
    """This process's peak resident memory [MB]: Linux's VmHWM (of this process's own memory;
    ``ru_maxrss`` would carry the peak of the process it was forked from across the exec of a
    spawned worker), else ``ru_maxrss``."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return float(line.split()[1]) / 1024.0  # kB
    except OSError:
        pass
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / 1024.0 if os.uname().sysname == "Linux" else peak / 2**20  # KiB on Linux, bytes on macOS


def _one_line(exc: BaseException) -> str:
    message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
    text = " ".join(str(message).split())
    return text or type(exc).__name__


def run_flight(spec: FlightSpec, config: PipelineConfig, stage: str = "screen", *,
               run_dir: str | Path | None = None, input_sha256: str | None = None) -> FlightResult:
    """Run one flight through ``stage`` (module docstring) with ``config`` already made for it
    (:func:`flight_config`); ``run_dir``: the flight's run folder (``analyse`` only; emptied
    first); ``input_sha256``: the file's digest, recorded in the row (computed when ``None``).

    Returns the :class:`FlightResult`; a failure of the flight (any exception of its stages) is a
    row with ``status = "failed"``, ``failed_stage`` and ``error`` (one line), not an exception.
    """
    if stage not in STAGES:
        raise ValueError(f'Invalid fleet stage "{stage}". Must be one of {list(STAGES)}')
    if stage == "analyse" and run_dir is None:
        raise ValueError("run_flight: the analyse stage needs the flight's run_dir")
    started, cpu_started = time.perf_counter(), time.process_time()
    tracker = _StageTracker()
    row = {"flight": spec.flight, "path": str(spec.path), "stage": stage, "status": "ok", "failed_stage": "",
           "error": "", "error_type": "",
           "input_sha256": input_sha256 if input_sha256 is not None else file_digest(spec.path),
           "config_sha256": config_digest(config, stage)}
    derivatives = None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            if stage == "screen":
                *stages, result = _screen(spec, config, tracker)
            else:
                *stages, result = _analyse(spec, config, Path(run_dir), tracker)
        except Exception as exc:  # noqa: BLE001 - a flight's failure is data for the fleet table
            row.update(status="failed", failed_stage=tracker.current, error=_one_line(exc),
                       error_type=type(exc).__name__)
            stages = None
    distinct = list(dict.fromkeys(f"{w.category.__name__}: {w.message}" for w in caught))
    if stages is not None:
        read, compat, coefficients, windshear, plausibility = stages
        row.update(_screen_columns(read, compat, windshear, plausibility, distinct))
        if result is not None:
            table3 = result.models.table3
            worst = table3.loc[table3["r2_val"].idxmin()] if len(table3) else None
            row.update({
                "r2_val_min": None if worst is None else _finite(worst["r2_val"]),
                "r2_val_min_model": "" if worst is None else f"{worst['coefficient']} {worst['model']}",
                "run_dir": str(result.run_dir),
                "report": str(result.report),
            })
            derivatives = _derivatives(result.analysis, coefficients.processed)
            row["derivative_rows"] = len(derivatives)
    row.update({
        "seconds": time.perf_counter() - started,
        # this process's CPU time (all its threads): the task's cost on a busy machine
        "cpu_seconds": time.process_time() - cpu_started,
        "worker": f"{socket.gethostname()}:{os.getpid()}",
        "worker_peak_rss_mb": _peak_rss_mb(),
    })
    return FlightResult(row, derivatives, distinct)
