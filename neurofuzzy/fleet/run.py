"""A fleet on Dask distributed: one task per flight, results written as each finishes, reruns resume.

The cluster: a ``LocalCluster`` of ``n_workers`` processes (default: the machine's cores), one
thread each, whose torch, OpenMP and BLAS thread pools are held to one thread with passive
waiting (torch's workers spin while they wait: beside other CPU-bound processes a fit runs many
times slower, see :mod:`neurofuzzy._threads`); or the existing scheduler at ``scheduler``
(``tcp://host:port``), whose workers must see the FDR files and the output folder at the same
paths (a shared filesystem) and run with one thread each for the same reason.

Output folder ``out``::

    fleet_<stage>.parquet, .csv    the fleet table (neurofuzzy.fleet.table), one row per flight
    report_<stage>.md              the fleet report (neurofuzzy.fleet.report)
    results/<flight>.<stage>.json  one flight's row, written when it finishes (the resume state)
    analyse: derivatives/<flight>.parquet  its derivatives along the path with their conditions
             flights/<flight>/             its run folder (report, models, tables: as ``analyse``)
             envelope.parquet/.csv, deviations.parquet/.csv, envelope_flights.csv

Resume: a flight whose ``results/<flight>.<stage>.json`` holds the same FDR-file digest and
the same digest of its resolved config (:func:`~neurofuzzy.fleet.tasks.config_digest`) is not
run again; a changed file or config redoes it. A flight that failed is finished too (it would
fail again) unless ``retry_failed``; a task the cluster lost (a worker killed, ``failed_stage =
"cluster"``) is not finished and runs again. An interrupted run (Ctrl-C, a crash of the client) keeps
every result written so far, and the tables are written for them on the way out.
"""

from __future__ import annotations

import json
import logging
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd
from tqdm.auto import tqdm

from neurofuzzy.fleet.envelope import EnvelopeConfig, FleetEnvelope, fleet_envelope
from neurofuzzy.fleet.manifest import FlightSpec
from neurofuzzy.fleet.table import fleet_table, write_table
from neurofuzzy.fleet.tasks import (STAGES, FlightResult, config_digest, file_digest, flight_config, run_flight,
                                    warm_worker)
from neurofuzzy.pipeline.config import PipelineConfig

__all__ = ["FleetRun", "run_fleet", "WORKER_ENV", "result_path", "load_results"]

#: Environment of the local cluster's worker processes: one thread per pool, passive waiting.
WORKER_ENV = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
              "OMP_WAIT_POLICY": "PASSIVE"}


@dataclass
class FleetRun:
    """What :func:`run_fleet` did: the fleet ``table`` (every flight with a result), the flights
    run this time (``ran``) and skipped as finished (``skipped``), the dashboard address, the files
    written and, for ``analyse``, the :class:`~neurofuzzy.fleet.envelope.FleetEnvelope`."""

    out: Path
    stage: str
    table: pd.DataFrame
    ran: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    dashboard: str | None = None
    n_workers: int = 0
    files: dict[str, Path] = field(default_factory=dict)
    envelope: FleetEnvelope | None = None


def result_path(out: str | Path, flight: str, stage: str) -> Path:
    """The file of one flight's result: ``out/results/<flight>.<stage>.json``."""
    return Path(out) / "results" / f"{flight}.{stage}.json"


def _write_json(path: Path, data: dict) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(data, indent=1, default=str) + "\n")
    os.replace(tmp, path)  # a reader (or a rerun) sees the old result or the new, never half


def _read_result(path: Path) -> dict | None:
    """A result file's contents; ``None`` for a missing or unreadable one (the flight is redone)."""
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and isinstance(data.get("row"), dict) else None


def load_results(out: str | Path, flights: Sequence[FlightSpec], stage: str) -> dict[str, dict]:
    """flight -> its stored result (``row``, ``warnings``) in ``out``, for the flights that have one."""
    found = {}
    for spec in flights:
        data = _read_result(result_path(out, spec.flight, stage))
        if data is not None:
            found[spec.flight] = data
    return found


def _store(out: Path, stage: str, result: FlightResult) -> None:
    flight = result.row["flight"]
    if result.derivatives is not None:
        path = out / "derivatives" / f"{flight}.parquet"
        tmp = path.with_name(f".{path.name}.tmp")
        result.derivatives.to_parquet(tmp, engine="pyarrow", index=False)
        os.replace(tmp, path)
    _write_json(result_path(out, flight, stage), {"row": result.row, "warnings": result.warnings})


def _failed_row(spec: FlightSpec, stage: str, digests: tuple, exc: BaseException) -> dict:
    """The row of a task the cluster lost (a worker killed, a result that did not come back)."""
    return {"flight": spec.flight, "path": str(spec.path), "stage": stage, "status": "failed",
            "failed_stage": "cluster", "error": " ".join(str(exc).split()) or type(exc).__name__,
            "error_type": type(exc).__name__, "input_sha256": digests[0], "config_sha256": digests[1]}


def _cluster(scheduler: str | None, n_workers: int | None, dashboard_address: str | None):
    from distributed import Client, LocalCluster

    if scheduler is not None:
        client, cluster = Client(scheduler), None
    else:
        n = n_workers or os.cpu_count() or 1
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, env=dict(WORKER_ENV),
                               dashboard_address=dashboard_address, silence_logs=logging.ERROR)
        client = Client(cluster)
    client.run(warm_worker)
    return client, cluster


def _envelope(out: Path, table: pd.DataFrame, config: EnvelopeConfig | None) -> tuple[FleetEnvelope, dict]:
    ok = table[(table["status"] == "ok")]
    derivatives, aircraft = {}, {}
    for row in ok.itertuples():
        path = out / "derivatives" / f"{row.flight}.parquet"
        if path.is_file():
            derivatives[row.flight] = pd.read_parquet(path, engine="pyarrow")
            aircraft[row.flight] = row.aircraft
    normal = [f for f in derivatives if int(ok.loc[ok["flight"] == f, "n_exceedances"].iloc[0]) == 0]
    envelope = fleet_envelope(derivatives, aircraft, normal=normal, config=config)
    files = {}
    for name, frame in (("envelope", envelope.envelope), ("deviations", envelope.deviations)):
        frame.to_parquet(out / f"{name}.parquet", engine="pyarrow", index=False)
        frame.to_csv(out / f"{name}.csv", index=False)
        files[name] = out / f"{name}.parquet"
    envelope.flights.to_csv(out / "envelope_flights.csv", index=False)
    files["envelope_flights"] = out / "envelope_flights.csv"
    return envelope, files


def run_fleet(
    flights: Sequence[FlightSpec],
    config: PipelineConfig | None = None,
    *,
    stage: str = "screen",
    out: str | Path,
    scheduler: str | None = None,
    n_workers: int | None = None,
    retry_failed: bool = False,
    envelope: EnvelopeConfig | None = None,
    progress: bool = False,
    dashboard_address: str | None = ":8787",
    on_start: Callable[[str | None, int, int, int], None] | None = None,
    on_result: Callable[[dict], None] | None = None,
) -> FleetRun:
    """Run ``stage`` on every flight not finished yet, on Dask (module docstring).

    Args:
        flights: the flights (:func:`~neurofuzzy.fleet.manifest.load_flights`); unique names.
        config: the pipeline config every flight starts from (defaults when None); each flight's
            manifest facts replace its record section (:func:`~neurofuzzy.fleet.tasks.flight_config`).
        stage: ``screen`` or ``analyse``.
        out: the output folder (created; reused by a rerun, which resumes).
        scheduler: address of an existing Dask scheduler; None: a local cluster.
        n_workers: local cluster size (default: the machine's cores).
        retry_failed: run the flights that failed before again.
        envelope: bins and band of the fleet envelope (``analyse``).
        progress: a tqdm bar over the flights.
        dashboard_address: the local cluster's dashboard (``":0"``: any free port; None: none).
        on_start: called once the cluster is up with (dashboard link, workers, flights to run,
            flights skipped).
        on_result: called with each flight's row as it is stored; an exception raised there
            stops the run like Ctrl-C (what is stored stays).

    Returns:
        the :class:`FleetRun`. The tables are written also when the run is interrupted.
    """
    if stage not in STAGES:
        raise ValueError(f'Invalid fleet stage "{stage}". Must be one of {list(STAGES)}')
    names = [spec.flight for spec in flights]
    duplicated = sorted({n for n in names if names.count(n) > 1})
    if duplicated:
        raise ValueError(f"run_fleet: flight name(s) {duplicated} appear more than once")
    config = config or PipelineConfig()
    out = Path(out)
    for folder in ("results", *(("derivatives", "flights") if stage == "analyse" else ())):
        (out / folder).mkdir(parents=True, exist_ok=True)
    stored = load_results(out, flights, stage)
    todo, skipped, digests = [], [], {}
    for spec in flights:
        cfg = flight_config(config, spec)
        digests[spec.flight] = (file_digest(spec.path), config_digest(cfg, stage))
        row = stored.get(spec.flight, {}).get("row")
        finished = (row is not None and digests[spec.flight][0] is not None
                    and (row.get("input_sha256"), row.get("config_sha256")) == digests[spec.flight]
                    and (row.get("status") == "ok" or (not retry_failed and row.get("failed_stage") != "cluster")))
        (skipped if finished else todo).append(spec if not finished else spec.flight)
    rows = {name: stored[name]["row"] for name in skipped}
    run = FleetRun(out, stage, fleet_table([]), skipped=skipped)
    client = cluster = None
    try:
        if todo:
            client, cluster = _cluster(scheduler, n_workers, dashboard_address)
            run.dashboard = client.dashboard_link if dashboard_address is not None or scheduler else None
            run.n_workers = len(client.scheduler_info().get("workers", {}))
        if on_start is not None:
            on_start(run.dashboard, run.n_workers, len(todo), len(skipped))
        if todo:
            from distributed import as_completed

            futures, by_key = [], {}
            for spec in todo:
                cfg = flight_config(config, spec)
                run_dir = out / "flights" / spec.flight if stage == "analyse" else None
                future = client.submit(run_flight, spec, cfg, stage, run_dir=run_dir,
                                       input_sha256=digests[spec.flight][0],
                                       key=f"{stage}-{spec.flight}-{digests[spec.flight][1][:12]}", pure=False)
                futures.append(future)
                by_key[future.key] = spec
            with tqdm(total=len(todo), desc=f"fleet {stage}", unit="flight", disable=not progress) as bar:
                for future in as_completed(futures):
                    spec = by_key[future.key]
                    try:
                        result = future.result()
                    except Exception as exc:  # noqa: BLE001 - the cluster lost this task; record it
                        result = FlightResult(_failed_row(spec, stage, digests[spec.flight], exc))
                    _store(out, stage, result)
                    rows[spec.flight] = result.row
                    run.ran.append(spec.flight)
                    bar.update(1)
                    if on_result is not None:
                        on_result(result.row)
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
        run.table = fleet_table([rows[n] for n in names if n in rows])
        run.files.update(write_table(run.table, out, stage))
        if stage == "analyse":
            run.envelope, files = _envelope(out, run.table, envelope)
            run.files.update(files)
        from neurofuzzy.fleet.report import write_report

        run.files["report"] = write_report(out, run.table, stage, not_run=[n for n in names if n not in rows],
                                           envelope=run.envelope)
    return run

