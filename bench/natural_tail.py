"""Where the wind and vane-bias errors of the natural family come from (issue 10, the tail).

For each flight of :mod:`neurofuzzy.simulation.family` (default: ``natural_accuracy.TUNING_SEEDS``),
flown and read through a mapping as in ``bench/natural_accuracy.py``, the compatibility check runs
twice, smoothed (the default) and forward only (``smoother=False``), and this prints per flight:

- W_x, W_y, W_z RMS error [kt] over the airborne rows from 5 s after the start to
  :data:`LOW_S` before touchdown (``before``) and over the last :data:`LOW_S` s (``low``), and the
  truth's own content faster than :data:`FAST_S` s in the low part (``fast``: RMS of the truth
  less its centred ``FAST_S``-s mean): the gusts whose length scale shrinks with height near the
  ground, which the 1-Hz vane and airspeed cannot follow;
- the magnitude of the mean sideslip error [deg] (the offset that the side-force relation's CY0
  takes);
- the vane-bias error [deg] at the middle row, and the forward filter's vane-bias 1-sigma [deg]
  one second before touchdown and at the end of the record: what the airborne part and what the
  rollout tell about it.

Run: ``python bench/natural_tail.py [--seeds ...] [--set option=value ...] [--workers 2]``.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compat_accuracy import DEG, KT, _parse_value  # noqa: E402
from natural_accuracy import TUNING_SEEDS, record_flight  # noqa: E402

#: the last seconds before touchdown measured apart [s]
LOW_S = 15.0
#: the window of the centred mean whose residual is the truth's fast content [s]
FAST_S = 1.0


def _error(state: pd.DataFrame, truth: pd.DataFrame, column: str) -> np.ndarray:
    """State minus truth (interpolated to the state times), ``(m,)``."""
    return state[column].to_numpy() - np.interp(state["t"], truth["t"], truth[column])


def _fast_content(truth: pd.DataFrame, column: str, rows: np.ndarray) -> float:
    """RMS of the truth less its centred :data:`FAST_S`-s moving mean over ``rows`` of the truth."""
    values = truth[column].to_numpy()
    k = max(1, int(round(FAST_S / float(np.median(np.diff(truth["t"]))))))
    return float(np.sqrt(np.mean((values - np.convolve(values, np.ones(k) / k, mode="same"))[rows] ** 2)))


def _flight(seed: int, options: dict) -> dict:
    """The measures of one flight (a worker process)."""
    from neurofuzzy.errors import NeurofuzzyWarning
    from neurofuzzy.flight.compat import reconstruct
    from neurofuzzy.pipeline.stages import read_stage
    from neurofuzzy.simulation.recorder import RecorderConfig

    with tempfile.TemporaryDirectory(prefix="natural-tail-") as folder, warnings.catch_warnings():
        warnings.simplefilter("ignore", NeurofuzzyWarning)
        flight, _, truth, config = record_flight(seed, Path(folder), options, derivatives=False)
        read = read_stage(Path(folder) / "fdr.csv", config.record)
        smoothed = reconstruct(read.record, read.aircraft, options=config.compat)
        forward = reconstruct(read.record, read.aircraft, options=config.compat, smoother=False)
    td, t = truth.attrs["touchdown_time"], smoothed["t"].to_numpy()
    airborne = (t > t[0] + 5.0) & (t < td)
    low = airborne & (t > td - LOW_S)
    truth_low = ((truth["t"] > td - LOW_S) & (truth["t"] < td)).to_numpy()
    row = {k: flight.story[k] for k in ("seed", "aircraft", "story", "turbulence")}
    for column in ("W_x", "W_y", "W_z"):
        error = _error(smoothed, truth, column) / KT
        row[f"{column} before"] = float(np.sqrt(np.mean(error[airborne & ~low] ** 2)))
        row[f"{column} low"] = float(np.sqrt(np.mean(error[low] ** 2)))
        row[f"{column} fast"] = _fast_content(truth, column, truth_low) / KT
    row["|beta mean|"] = abs(float(np.mean(_error(smoothed, truth, "beta")[airborne]))) / DEG
    bias = RecorderConfig.from_dict(flight.scenario.recorder).biases_si()["alpha"]
    middle = smoothed[airborne].iloc[int(airborne.sum()) // 2]
    row["d b_alpha"] = abs(middle["b_alpha"] - bias) / DEG
    before_touchdown = np.searchsorted(forward["t"], td - 1.0)
    row["b_alpha std air"] = float(forward["b_alpha_std"].iloc[before_touchdown]) / DEG
    row["b_alpha std end"] = float(forward["b_alpha_std"].iloc[-1]) / DEG
    return row


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=list(TUNING_SEEDS))
    parser.add_argument("--set", nargs="*", default=[], metavar="OPTION=VALUE", help="CompatOptions for every flight")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    options = {k: _parse_value(v) for k, v in (item.split("=", 1) for item in args.set)}
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        rows = pd.DataFrame(list(pool.map(_flight, args.seeds, [options] * len(args.seeds))))
    numbers = rows.drop(columns=["seed", "aircraft", "story", "turbulence"])
    summary = pd.DataFrame({"median": numbers.median(), "90 %": numbers.quantile(0.9)}).T
    with pd.option_context("display.width", 250, "display.max_columns", 40, "display.float_format", "{:.3g}".format):
        print(rows.to_string(index=False))
        print()
        print(summary.to_string())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
