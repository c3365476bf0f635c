"""Peak memory of processing an FDR record (reconstruct + extract_coefficients) against its length.

Records: the crosswind scenario (163 s) and long approaches made by the simulator: the calm
scenario flown down a 0.5-deg glide path from the height that makes the flight last about 30 min
and 2 h (JSBSim at 40 Hz, no wind-tunnel derivatives; the record has every channel of the
project's recorder, so the filter has its 44 states and 16 steps per second of record). Each record
is written once (``--cache``, default a temporary folder) and processed in a fresh interpreter,
which reports its peak resident memory (``ru_maxrss``), the resident memory after reading the file
(interpreter, numpy, pandas, scipy and the record) and the wall time. ``--history-mb`` is passed
to ``reconstruct`` (CompatOptions.history_mb: the memory for the stored forward pass; beyond it
segments are recomputed for the smoother).

    .venv/bin/python bench/memory.py                       # 163 s, 30 min, 2 h
    .venv/bin/python bench/memory.py --lengths 163 1800 --history-mb 1e6   # everything stored

Target (issue 12): a 2-h record in under 2 GB.
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

KNOT = 1852.0 / 3600.0
FOOT = 0.3048


def _start_height_ft(seconds: float, cas_kt: float = 140.0, glide_deg: float = 0.5) -> float:
    """Start height for a flight of ``seconds`` down ``glide_deg``: h = V_TAS t tan(glide), with
    the TAS over the descent about CAS (1 + 0.0085 h0 / 1000 ft) (ISA, the mean of the path)."""
    h_ft = 1000.0
    for _ in range(50):
        tas = cas_kt * KNOT * (1.0 + 0.0085 * h_ft / 1000.0)
        h_ft = tas * seconds * math.tan(math.radians(glide_deg)) / FOOT
    return h_ft


def _make_record(seconds: float, folder: Path) -> Path:
    """The FDR file of a flight of about ``seconds`` (cached in ``folder``)."""
    path = folder / f"record_{int(seconds)}s.csv"
    if path.is_file():
        return path
    from neurofuzzy.config import read_yaml
    from neurofuzzy._paths import CONFIG_DIR
    from neurofuzzy.flight.fdr import write_fdr
    from neurofuzzy.simulation.simulate import simulate

    if seconds <= 200.0:
        scenario = "crosswind_landing"
    else:
        scenario = read_yaml(CONFIG_DIR / "scenarios" / "calm_landing.yaml")
        scenario["name"] = f"calm_long_{int(seconds)}s"
        scenario["approach"].update(start_height_ft=_start_height_ft(seconds), glide_path_deg=0.5,
                                    max_time_s=seconds * 1.5 + 300.0, rate_hz=40.0)
        scenario["derivatives"] = {"enabled": False}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fdr, _ = simulate(scenario)
    return write_fdr(fdr, path)


def _child(path: str, history_mb: float) -> None:
    """Process one record and print one JSON line."""
    import numpy as np  # noqa: F401  (counted in the baseline)

    from neurofuzzy.errors import NeurofuzzyWarning
    from neurofuzzy.flight.coefficients import extract_coefficients
    from neurofuzzy.flight.compat import reconstruct
    from neurofuzzy.flight.fdr import ValidationConfig, read_fdr

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NeurofuzzyWarning)
        # the long approaches start above the radio altimeter's 3000-m range: kept, with a warning
        record = read_fdr(path, validation=ValidationConfig(out_of_range="warn"))
        baseline = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
        start = time.perf_counter()
        state = reconstruct(record, history_mb=history_mb)
        processed = extract_coefficients(state, record)
        seconds = time.perf_counter() - start
    span = float(record["a_N"].t[-1] - record["a_N"].t[0])
    print(json.dumps({
        "record_s": span, "rows": len(processed), "baseline_mb": baseline,
        "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, "seconds": seconds,
    }))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--lengths", type=float, nargs="+", default=[163.0, 1800.0, 7200.0],
                        help="record lengths [s] (163: the crosswind scenario)")
    parser.add_argument("--history-mb", type=float, default=512.0)
    parser.add_argument("--cache", type=Path, default=Path(tempfile.gettempdir()) / "neurofuzzy-memory-bench")
    parser.add_argument("--child", nargs=2, metavar=("PATH", "HISTORY_MB"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        _child(args.child[0], float(args.child[1]))
        return 0
    args.cache.mkdir(parents=True, exist_ok=True)
    rows = []
    for seconds in args.lengths:
        path = _make_record(seconds, args.cache)
        out = subprocess.run([sys.executable, __file__, "--child", str(path), str(args.history_mb)],
                             capture_output=True, text=True)
        if out.returncode:
            print(out.stderr, file=sys.stderr)
            return out.returncode
        rows.append(json.loads(out.stdout.strip().splitlines()[-1]))
    print(f"reconstruct + extract_coefficients, history_mb {args.history_mb:g}; one fresh interpreter per record")
    print(f"{'record':>10} {'rows':>7} {'after read MB':>14} {'peak MB':>8} {'peak - read MB':>15} {'time s':>7}")
    for r in rows:
        length = f"{r['record_s'] / 60:.1f} min" if r["record_s"] >= 600 else f"{r['record_s']:.0f} s"
        print(f"{length:>10} {r['rows']:>7} {r['baseline_mb']:>14.0f} {r['peak_mb']:>8.0f} "
              f"{r['peak_mb'] - r['baseline_mb']:>15.0f} {r['seconds']:>7.0f}")
    longest = max(rows, key=lambda r: r["record_s"])
    if longest["record_s"] >= 7000.0:
        verdict = "met" if longest["peak_mb"] < 2048.0 else "missed"
        print(f"target: a 2-h record in under 2 GB: {verdict} ({longest['peak_mb']:.0f} MB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
