"""``analyse`` stage by stage, on an idle machine and beside CPU-bound jobs.

Simulates a 150-s approach once (the default scenario), writes its FDR file, then times
``python -m neurofuzzy analyse`` on it as a user runs it (a fresh process each time, imports
included), idle and beside ``--load`` CPU-bound processes (pure-Python busy loops, one per core by
default), for each intra-op thread setting of ``--threads`` (the config's ``threads``: ``auto``
is the default of one thread; ``2`` is torch's own default on this machine). The stage times come
from the run folder's ``diagnostics.json``.

Run: ``.venv/bin/python bench/analyse_speed.py [--repeats 1] [--threads auto 2] [--load 2]``.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

STAGES = ("read", "compat", "coefficients", "models", "windshear", "analysis", "sensitivity", "report")


def _busy() -> None:
    while True:
        pass


def _flight(folder: Path) -> Path:
    from neurofuzzy.flight.fdr import write_fdr
    from neurofuzzy.simulation import simulate

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fdr, _ = simulate("crosswind_landing")
    return write_fdr(fdr, folder / "crosswind_landing.csv")


def _analyse(fdr: Path, out: Path, threads: str) -> dict:
    command = [sys.executable, "-m", "neurofuzzy", "analyse", str(fdr), "--out", str(out)]
    if threads != "auto":
        command += ["--set", f"threads={threads}"]
    started = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True)
    wall = time.perf_counter() - started
    if done.returncode != 0:
        raise RuntimeError(f"analyse failed: {done.stderr[-2000:]}")
    seconds = json.loads((out / "diagnostics.json").read_text())["seconds"]
    return {"wall": wall, **seconds}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--threads", nargs="+", default=["auto", "2"])
    parser.add_argument("--load", type=int, default=os.cpu_count() or 2, help="CPU-bound jobs beside it")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        fdr = _flight(tmp)
        rows = []
        for load in (0, args.load):
            jobs = [multiprocessing.Process(target=_busy, daemon=True) for _ in range(load)]
            for job in jobs:
                job.start()
            try:
                for threads in args.threads:
                    for repeat in range(args.repeats):
                        out = tmp / f"run-{load}-{threads}-{repeat}"
                        rows.append({"load": load, "threads": threads, **_analyse(fdr, out, threads)})
            finally:
                for job in jobs:
                    job.terminate()
    print(f"analyse on a 150-s approach ({os.cpu_count()} cores), seconds; median over {args.repeats} run(s)")
    header = ["jobs beside", "threads", "wall", *STAGES]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for load in sorted({r["load"] for r in rows}):
        for threads in args.threads:
            picked = [r for r in rows if r["load"] == load and r["threads"] == threads]
            median = {k: sorted(r[k] for r in picked)[len(picked) // 2] for k in ("wall", *STAGES)}
            print(f"| {load} | {threads} | " + " | ".join(f"{median[k]:.1f}" for k in ("wall", *STAGES)) + " |")
    idle = {t: [r["wall"] for r in rows if r["load"] == 0 and r["threads"] == t] for t in args.threads}
    loaded = {t: [r["wall"] for r in rows if r["load"] > 0 and r["threads"] == t] for t in args.threads}
    for t in args.threads:
        if idle[t] and loaded[t]:
            print(f"threads {t}: loaded / idle = {sorted(loaded[t])[len(loaded[t]) // 2] / sorted(idle[t])[len(idle[t]) // 2]:.2f}")


if __name__ == "__main__":
    main()
