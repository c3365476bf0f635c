"""Fleet mode: cost per flight, throughput on 1 and 2 workers, memory, projection to 10,000 flights.

Simulates the default 150-s approach (``crosswind_landing``) once and writes its FDR file, then:

1. ``screen`` of that flight in this process, one torch thread (``run_flight``, as a worker runs
   it, imports warm): wall and CPU seconds, the best and the median of ``--repeats``;
2. ``analyse`` of it once on a fresh one-worker cluster (the whole ``analyse``: 12 models,
   ensembles, section VI, report): wall and CPU seconds and the worker's peak memory
   (``--no-analyse`` skips it);
3. the screen of a fleet of ``--flights`` copies of it on a ``LocalCluster`` of 1, then 2
   single-threaded workers (fresh output folders): throughput from the first submission to the
   last result (the cluster's start, which includes each worker's import of the pipeline, is
   timed apart), the workers' peak resident memory, and the
   load average of the machine over the run (other processes share the cores);
4. the projection to a 10,000-flight fleet: flights per hour per 100 cores from the CPU seconds
   per flight, and the hours 100 cores take.

CPU seconds are the honest cost per core on a shared machine: wall time there includes waiting
for the cores that other processes hold. Prints a Markdown table.

Run: ``.venv/bin/python bench/fleet_scaling.py [--flights 12] [--repeats 3] [--fleet-repeats 3] [--no-analyse]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
import warnings
from pathlib import Path


def _flight(folder: Path) -> tuple[Path, float]:
    from neurofuzzy.flight.fdr import write_fdr
    from neurofuzzy.simulation import simulate

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fdr, truth = simulate("crosswind_landing")
    return write_fdr(fdr, folder / "crosswind_landing.csv"), float(truth["t"].iloc[-1] - truth["t"].iloc[0])


def _in_process(fdr: Path, stage: str, repeats: int, out: Path) -> list[dict]:
    from neurofuzzy._threads import torch_threads
    from neurofuzzy.fleet.manifest import FlightSpec
    from neurofuzzy.fleet.tasks import run_flight
    from neurofuzzy.pipeline.config import PipelineConfig

    spec, rows = FlightSpec("bench", fdr), []
    with torch_threads(1):
        for k in range(repeats):
            row = run_flight(spec, PipelineConfig(), stage, run_dir=out / f"{stage}-{k}").row
            if row["status"] != "ok":
                raise RuntimeError(f"{stage} failed: {row['error']}")
            rows.append(row)
    return rows


def _fleet(fdr: Path, n_flights: int, n_workers: int, out: Path, stage: str = "screen") -> dict:
    from neurofuzzy.fleet.manifest import FlightSpec
    from neurofuzzy.fleet.run import run_fleet

    folder = out / "src"
    folder.mkdir(parents=True)
    for k in range(n_flights):
        os.link(fdr, folder / f"F{k:03d}.csv")
    flights = [FlightSpec(f"F{k:03d}", folder / f"F{k:03d}.csv") for k in range(n_flights)]
    marks = {"begin": time.perf_counter()}
    loads = []

    def started(*_):
        marks["started"] = time.perf_counter()
        loads.append(os.getloadavg()[0])

    def stored(_row):
        marks["last"] = time.perf_counter()
        loads.append(os.getloadavg()[0])

    run = run_fleet(flights, out=out / "run", stage=stage, n_workers=n_workers, dashboard_address=None,
                    on_start=started, on_result=stored)
    end = time.perf_counter()
    table = run.table
    if not (table["status"] == "ok").all():
        raise RuntimeError(f"fleet run failed: {table.loc[table['status'] != 'ok', 'error'].tolist()}")
    # throughput over the flights: first submission to last result; the fleet table and report,
    # written once after the last result, are timed apart (finish_s)
    span = marks["last"] - marks["started"]
    return {"workers": n_workers, "startup_s": marks["started"] - marks["begin"], "span_s": span,
            "finish_s": end - marks["last"],
            "flights_per_min": 60.0 * n_flights / span, "task_wall_s": float(table["seconds"].median()),
            # the workers' busy share of the span: what the scheduling keeps of n_workers cores,
            # whatever speed the cores run at
            "utilisation": float(table["seconds"].sum()) / (n_workers * span),
            "task_cpu_s": float(table["cpu_seconds"].median()),
            "rss_mb": float(table["worker_peak_rss_mb"].max()), "load": statistics.mean(loads)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--flights", type=int, default=12, help="fleet size of the throughput runs (default 12)")
    parser.add_argument("--repeats", type=int, default=3, help="in-process screens (default 3)")
    parser.add_argument("--fleet-repeats", type=int, default=3,
                        help="1- and 2-worker fleet runs, interleaved (default 3; the ratio is their median)")
    parser.add_argument("--no-analyse", dest="analyse", action="store_false", help="skip the analyse timing")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    cores = os.cpu_count()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        fdr, duration = _flight(tmp)
        print(f"flight: crosswind_landing, {duration:.0f} s; machine: {cores} cores, "
              f"load average {os.getloadavg()[0]:.1f} at the start", flush=True)
        _in_process(fdr, "screen", 1, tmp)  # warm-up: imports, first-call caches
        screens = _in_process(fdr, "screen", args.repeats, tmp)
        s_wall = [r["seconds"] for r in screens]
        s_cpu = [r["cpu_seconds"] for r in screens]
        per150 = 150.0 / duration
        print(f"screen in process: wall {min(s_wall):.2f} s best / {statistics.median(s_wall):.2f} s median, "
              f"CPU {min(s_cpu):.2f} / {statistics.median(s_cpu):.2f} s", flush=True)
        analyse = None
        if args.analyse:  # on a fresh single worker, as a fleet runs it (its memory is the worker's own)
            a = _fleet(fdr, 1, 1, tmp / "analyse", stage="analyse")
            analyse = {"seconds": a["task_wall_s"], "cpu_seconds": a["task_cpu_s"], "worker_peak_rss_mb": a["rss_mb"]}
            print(f"analyse on one worker: wall {analyse['seconds']:.0f} s, CPU {analyse['cpu_seconds']:.0f} s, "
                  f"peak RSS {analyse['worker_peak_rss_mb']:.0f} MB, load {a['load']:.1f}", flush=True)
        pairs = []  # (1-worker run, 2-worker run), interleaved so that a load change hits both
        for k in range(args.fleet_repeats):
            pair = []
            for n_workers in (1, 2):
                pair.append(_fleet(fdr, args.flights, n_workers, tmp / f"w{n_workers}-{k}"))
                r = pair[-1]
                print(f"{n_workers} worker(s): {r['flights_per_min']:.2f} flights/min over {r['span_s']:.1f} s "
                      f"(cluster start {r['startup_s']:.1f} s), task wall {r['task_wall_s']:.2f} s / CPU "
                      f"{r['task_cpu_s']:.2f} s, peak RSS {r['rss_mb']:.0f} MB, load {r['load']:.1f}", flush=True)
            pairs.append(pair)
    ratios = sorted(two["flights_per_min"] / one["flights_per_min"] for one, two in pairs)
    # what 2 workers would give with a core each: twice the tasks at their measured CPU cost
    cpu_ratios = sorted(2.0 * one["task_cpu_s"] / two["task_cpu_s"] for one, two in pairs)
    speedup, cpu_speedup = statistics.median(ratios), statistics.median(cpu_ratios)
    # the rows per worker count: the run of median throughput
    runs = [sorted((pair[w] for pair in pairs), key=lambda r: r["flights_per_min"])[len(pairs) // 2] for w in (0, 1)]
    cpu_screen = statistics.median(s_cpu) * per150
    print()
    print("| quantity | measured | target |")
    print("|---|---|---|")
    print(f"| screen, per 150-s flight per core (CPU) | {cpu_screen:.2f} s (wall {statistics.median(s_wall) * per150:.2f} s) "
          f"| <= 5 s |")
    if analyse is not None:
        print(f"| analyse, per flight per core (CPU) | {analyse['cpu_seconds'] / 60:.1f} min "
              f"(wall {analyse['seconds'] / 60:.1f} min) | <= 3 min |")
    for r in runs:
        print(f"| screen throughput, {r['workers']} worker(s) | {r['flights_per_min']:.2f} flights/min "
              f"(task wall {r['task_wall_s']:.2f} s, CPU {r['task_cpu_s']:.2f} s; load avg {r['load']:.1f}) | |")
    spread = f"median of {len(ratios)}, range {ratios[0]:.2f}-{ratios[-1]:.2f}"
    print(f"| 2 workers / 1 worker, wall | {speedup:.2f}x ({spread}) | >= 1.8x |")
    print(f"| 2 workers / 1 worker, a core each (2 x CPU per task on 1 / on 2) | {cpu_speedup:.2f}x "
          f"(range {cpu_ratios[0]:.2f}-{cpu_ratios[-1]:.2f}) | |")
    print(f"| cluster start (1 / 2 workers) | {runs[0]['startup_s']:.1f} / {runs[1]['startup_s']:.1f} s | |")
    utilisation = [sorted(pair[w]["utilisation"] for pair in pairs) for w in (0, 1)]
    print(f"| workers busy (task seconds / workers x span), 1 / 2 workers | {statistics.median(utilisation[0]):.2f} / "
          f"{statistics.median(utilisation[1]):.2f} (lowest {utilisation[0][0]:.2f} / {utilisation[1][0]:.2f}) | |")
    print(f"| fleet table and report after the last flight (1 / 2 workers) | {runs[0]['finish_s']:.1f} / "
          f"{runs[1]['finish_s']:.1f} s | |")
    rss = max(r["rss_mb"] for r in runs)
    print(f"| memory per worker (peak RSS, screen) | {rss:.0f} MB | |")
    if analyse is not None:
        print(f"| memory per worker (peak RSS, analyse) | {analyse['worker_peak_rss_mb']:.0f} MB | |")
    per_hour = 100 * 3600.0 / cpu_screen
    print(f"| projection, screen: flights per hour per 100 cores | {per_hour:,.0f}; 10,000 flights in "
          f"{10_000 / per_hour * 60:.0f} min | |")
    if analyse is not None:
        a_hour = 100 * 3600.0 / analyse["cpu_seconds"]
        print(f"| projection, analyse: flights per hour per 100 cores | {a_hour:,.0f}; 10,000 flights in "
              f"{10_000 / a_hour:.1f} h | |")


if __name__ == "__main__":
    main()
