"""The limit that the thrust puts on Cx on the family of natural flights (issue 10, fifth pass).

Cx = (m a_x - T) / (qbar S) (:mod:`neurofuzzy.flight.coefficients`): every newton of thrust error
is a Cx error of 1 / (qbar S). The record holds N2 every 4 s per engine and no throttle; the
processing turns the N2 samples into thrust through the engine model
(:mod:`neurofuzzy.flight.engine`) and fills the time between them from the axial force
(:mod:`neurofuzzy.flight.axial_thrust`). Per flight this bench flies and processes the record
(``bench/natural_accuracy.py``'s :func:`record_flight` and :func:`process_recorded`, the compat
stages only) and scores Cx against the truth, on the airborne rows from 5 s after the start, with
the processed thrust replaced by:

- ``processed``: the processing as it is (N2 samples and the axial-force smoother);
- ``N2 interp``: the recorded N2 interpolated, no smoother (``axial_thrust=None``);
- ``true T``: JSBSim's own thrust (truth columns ``thrust_1 + thrust_2``, from
  ``propulsion/engine[i]/thrust-lbs``), the limit of any thrust estimate;
- ``true N2``: the engine model of the TRUE N2 at the simulation rate, with the truth's Mach and
  density (``truth N2_i, mach, rho``): what the engine model loses by itself, without the 4-s
  sampling; ``true N2 every 1 s`` / ``2 s``: that thrust sampled every 1 or 2 s and interpolated
  (PCHIP, no smoother): what a recorder with N2 at a higher rate could give.

Since the thrust enters Cx linearly, each variant's Cx is the processed Cx plus
(T_processed - T_variant) / (qbar S) at the rows (qbar the processing's own). The thrust RMS errors
[kN, all engines] against the truth are printed beside the R^2.

The other factors of Cx = (m a_x - T) / (qbar S), to show what limits Cx once the thrust is exact
(each with the true thrust unless named otherwise): ``true a_x`` (the truth's specific force at
the CG, the processed thrust), ``true T+m`` (the truth's mass), ``true T+a_x``, ``true T+qbar``,
``true T+skew`` (the recorded a_x moved back by its injected time skew, PCHIP between its 4-Hz
samples), ``true T, rows at a_x times`` (each row scored at its a_x sample's true time t - skew,
against the truth there: what an estimate of the a_x channel's skew could give), ``all true``
(every factor from the truth: 1.000 checks the decomposition). ``a_x err`` is the processed
specific force at the CG minus the truth's [g].

Per aircraft (737, 787-8) the table gives the median and the 10th percentile (the value 90 % of
flights meet) of each R^2, and the median thrust RMS error.

Run: ``python bench/thrust_limit.py [--tuning] [--seeds ...] [--set key=value ...]`` (``--set``
sets :class:`~neurofuzzy.flight.axial_thrust.AxialThrust` options of the processed variant). One
process; 2-6 s per flight on the 2-core machine (the 24 bench flights in about a minute).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.interpolate import PchipInterpolator

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compat_accuracy import G, _parse_value  # noqa: E402
from natural_accuracy import BENCH_SEEDS, TUNING_SEEDS, _r2, process_recorded, record_flight  # noqa: E402

KN = 1000.0
SAMPLING = (1.0, 2.0)  # s: spool speeds recorded more often than every 4 s
VARIANTS = ("processed", "N2 interp", "true T", "true N2", *(f"true N2 every {k:g} s" for k in SAMPLING))
FACTORS = ("true a_x", "true T+m", "true T+a_x", "true T+qbar", "true T+skew", "true T, rows at a_x times",
           "all true")


def true_n2_thrust(truth: pd.DataFrame, aircraft) -> np.ndarray:
    """Total thrust [N] at the truth's rows ``(M,)`` from the engine model of the true N2 of each
    engine, with the truth's Mach and density."""
    from neurofuzzy.flight.engine import thrust

    n_engines = len(aircraft.engines)
    return sum(thrust(truth[f"N2_{i + 1}"].to_numpy(float), truth["mach"].to_numpy(float),
                      truth["rho"].to_numpy(float), aircraft.thrust_model) for i in range(n_engines))


def _sampled(values, times, period, t):
    """``values`` at ``times`` sampled every ``period`` seconds and PCHIP-interpolated to ``t``."""
    grid = np.arange(times[0], times[-1], period)
    return PchipInterpolator(grid, np.interp(grid, times, values))(t)


def _flight(seed: int, folder: Path, axial: dict) -> dict:
    from neurofuzzy.errors import NeurofuzzyWarning
    from neurofuzzy.flight.axial_thrust import AxialThrust
    from neurofuzzy.pipeline.stages import coefficients_stage

    started, cpu = time.perf_counter(), time.process_time()
    flight, aircraft, truth, config = record_flight(seed, folder, derivatives=False)
    config = dataclasses.replace(config, coefficients=dataclasses.replace(
        config.coefficients, axial_thrust=AxialThrust(**axial)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NeurofuzzyWarning)
        read, compat, coefficients = process_recorded(folder, config)
        interp = coefficients_stage(read, compat, dataclasses.replace(config.coefficients, axial_thrust=None))
    processed = coefficients.processed
    rows = processed["airborne"].to_numpy(bool) & (processed["t"] > processed["t"].iloc[0] + 5.0).to_numpy()
    rows &= processed["Cx"].notna().to_numpy()
    p = processed[rows]
    t = p["t"].to_numpy(float)
    t_truth = truth["t"].to_numpy(float)
    qs = p["qbar"].to_numpy(float) * aircraft.S
    true_thrust = (truth["thrust_1"] + truth["thrust_2"]).to_numpy(float)
    n2_thrust = true_n2_thrust(truth, aircraft)
    thrusts = {
        "processed": p["thrust"].to_numpy(float),
        "N2 interp": interp.processed.set_index("t")["thrust"].reindex(t).to_numpy(float),
        "true T": np.interp(t, t_truth, true_thrust),
        "true N2": np.interp(t, t_truth, n2_thrust),
        **{f"true N2 every {k:g} s": _sampled(n2_thrust, t_truth, k, t) for k in SAMPLING},
    }
    cx_true = np.interp(t, t_truth, truth["Cx"].to_numpy(float))
    row = {k: flight.story[k] for k in ("seed", "aircraft", "story", "turbulence")}
    for name, T in thrusts.items():
        cx = p["Cx"].to_numpy(float) + (thrusts["processed"] - T) / qs
        row[f"R2 {name}"] = _r2(cx, cx_true)
        row[f"T RMS {name} kN"] = float(np.sqrt(np.nanmean((T - thrusts["true T"]) ** 2)) / KN)
    # the other factors of Cx = (m a_x - T) / (qbar S), one at a time
    mass = aircraft.mass
    a_cg = (p["Cx"].to_numpy(float) * qs + thrusts["processed"]) / mass  # the processing's a_x at the CG
    truth_at = {c: np.interp(t, t_truth, truth[c].to_numpy(float)) for c in ("mass", "a_x", "qbar")}
    qs_true = truth_at["qbar"] * aircraft.S
    # the recorded a_x put back at its true times (its time skew known; PCHIP between its samples)
    a_x = read.record["a_x"]
    skew = flight.scenario.recorder["channels"].get("a_x", {}).get("time_offset", 0.0)
    retimed = a_cg + PchipInterpolator(a_x.t, a_x.values)(t + skew) - PchipInterpolator(a_x.t, a_x.values)(t)
    T_true = thrusts["true T"]
    for name, (m, a, T, q) in {
        "true a_x": (mass, truth_at["a_x"], thrusts["processed"], qs),
        "true T+m": (truth_at["mass"], a_cg, T_true, qs),
        "true T+a_x": (mass, truth_at["a_x"], T_true, qs),
        "true T+qbar": (mass, a_cg, T_true, qs_true),
        "true T+skew": (mass, retimed, T_true, qs),
        "all true": (truth_at["mass"], truth_at["a_x"], T_true, qs_true),
    }.items():
        row[f"R2 {name}"] = _r2((m * a - T) / q, cx_true)
    # each row scored at its a_x sample's true time t - skew (no interpolation of a_x needed)
    shifted = t - skew
    row["R2 true T, rows at a_x times"] = _r2((mass * a_cg - np.interp(shifted, t_truth, true_thrust)) / qs,
                                              np.interp(shifted, t_truth, truth["Cx"].to_numpy(float)))
    a_error = (a_cg - truth_at["a_x"]) / G
    row["a_x err mean g"], row["a_x err std g"] = float(np.mean(a_error)), float(np.std(a_error))
    row["Cx std"] = float(np.std(cx_true))
    row["T std kN"] = float(np.std(thrusts["true T"]) / KN)
    row["seconds"], row["cpu s"] = time.perf_counter() - started, time.process_time() - cpu
    return row


def summary(rows: pd.DataFrame) -> pd.DataFrame:
    """Per aircraft and in all: median and 10th percentile of each R^2, median thrust RMS."""
    out = []
    for name, group in [*rows.groupby("aircraft"), ("all", rows)]:
        entry = {"aircraft": name, "flights": len(group)}
        for v in VARIANTS:
            r2 = group[f"R2 {v}"]
            entry[f"R2 {v}"] = f"{r2.median():.3f} / {r2.quantile(0.1):.3f}"
            entry[f"T RMS {v} kN"] = f"{group[f'T RMS {v} kN'].median():.2f}"
        for v in FACTORS:
            entry[f"R2 {v}"] = f"{group[f'R2 {v}'].median():.3f} / {group[f'R2 {v}'].quantile(0.1):.3f}"
        out.append(entry)
    return pd.DataFrame(out).set_index("aircraft")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=None, help="flights (default BENCH_SEEDS)")
    parser.add_argument("--tuning", action="store_true", help="the tuning seeds (TUNING_SEEDS)")
    parser.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE", help="AxialThrust options")
    parser.add_argument("--csv", type=Path, default=None, help="write the per-flight rows here")
    args = parser.parse_args(argv)
    seeds = args.seeds or (TUNING_SEEDS if args.tuning else BENCH_SEEDS)
    axial = {key: _parse_value(value) for key, value in (item.split("=", 1) for item in args.set)}
    import torch

    torch.set_num_threads(1)
    rows = []
    with tempfile.TemporaryDirectory(prefix="thrust-limit-") as folder:
        for seed in seeds:
            rows.append(_flight(seed, Path(folder) / str(seed), axial))
            print(" ".join(f"{k}={v:.3f}" if isinstance(v, float) else f"{k}={v}" for k, v in rows[-1].items()),
                  flush=True)
    table = pd.DataFrame(rows)
    if args.csv is not None:
        table.to_csv(args.csv, index=False)
    with pd.option_context("display.width", 250, "display.max_columns", 30):
        print(summary(table).T.to_string())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
