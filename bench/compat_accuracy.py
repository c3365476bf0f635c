"""Accuracy of the compatibility check against the JSBSim truth (issue 4 targets).

For each scenario (default = crosswind_landing, microburst_approach, calm_landing): simulate,
write/read the FDR table (read_fdr), reconstruct with and without the side-force relation and,
the paper's way, with every channel PCHIP-resampled to 4 Hz first (``multirate=False``), and
with the normal-force relation added (``normal_force=True``), and compare the airborne part (before touchdown, after a 5-s start-up) with the truth table.

Columns: RMS errors of W_x, W_y, W_z [kt], beta [deg], p, q, r [deg/s]; W_z also against the
truth low-passed to the 1-Hz air-data Nyquist band (a 2-s moving mean: gusts faster than the
vane samples carry no information in this record); accelerometer-bias errors against the values
injected by the scenario's recorder config [g]; the estimated alpha-vane bias (none is injected);
R^2 of the smoothed angular accelerations p_dot, q_dot, r_dot (they bound the moment coefficients);
median observability; GPS trajectory RMS [m]; filter + smoother time [s]; and the coefficient
R^2 against the truth coefficients (extract_coefficients on the state). Both R^2 groups are
:func:`neurofuzzy.flight.coefficients.coefficient_r2` on the airborne rows; with
``--truth-bandwidth 2`` against the truth low-passed to the 4-Hz record's Nyquist band (what the
record can hold at best). On the calm scenario the lateral truth (p_dot, r_dot, Cy, Cl, Cn) is
nearly constant, so its R^2 is not meaningful (large negative numbers from tiny errors).

Run: ``python bench/compat_accuracy.py [--scenarios a b ...] [--set option=value ...] [--seed N]
[--truth-bandwidth HZ]``; ``--seed`` flies every scenario with another turbulence and sensor-noise
seed than its config's (the options were chosen on the configs' seeds: other seeds are held out).
Targets: W_x < 1.5 kt, W_z < 1 kt; with the side force W_y < 1.5 kt, beta < 0.5 deg; p, q, r
< 0.3 deg/s; biases within 0.003 g.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time
import warnings

import numpy as np
import pandas as pd

from neurofuzzy._paths import CONFIG_DIR
from neurofuzzy.errors import NeurofuzzyWarning
from neurofuzzy.flight.coefficients import coefficient_r2, extract_coefficients
from neurofuzzy.flight.compat import reconstruct
from neurofuzzy.flight.fdr import read_fdr
from neurofuzzy.simulation.recorder import RecorderConfig
from neurofuzzy.simulation.simulate import load_scenario, simulate

KT = 1852.0 / 3600.0
DEG = math.pi / 180.0
G = 9.80665
SCENARIOS = ("crosswind_landing", "microburst_approach", "calm_landing")
COEFFICIENTS = ("Cx", "Cy", "CN", "Cl", "Cm", "Cn")
ANGULAR_ACCELERATIONS = ("p_dot", "q_dot", "r_dot")


def _rms(state, truth, column, scale, low_pass_s=None):
    ref = np.interp(state["t"], truth["t"], truth[column])
    if low_pass_s is not None:
        dt = float(state["t"].iloc[1] - state["t"].iloc[0])
        k = max(1, int(round(low_pass_s / dt)))
        full = np.interp(np.arange(truth["t"].iloc[0], truth["t"].iloc[-1], dt), truth["t"], truth[column])
        smooth = np.convolve(full, np.ones(k) / k, mode="same")
        ref = np.interp(state["t"], np.arange(truth["t"].iloc[0], truth["t"].iloc[-1], dt), smooth)
    return float(np.sqrt(np.mean((state[column].to_numpy() - ref) ** 2)) / scale)


def _row(name, label, record, truth, biases, options, truth_bandwidth=None):
    start = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", NeurofuzzyWarning)
        state = reconstruct(record, **options)
    seconds = time.perf_counter() - start
    td = truth.attrs["touchdown_time"]
    airborne = state[(state["t"] > state["t"].iloc[0] + 5.0) & (state["t"] < td)]
    mid = airborne.iloc[len(airborne) // 2]
    row = {
        "scenario": name, "run": label,
        "W_x kt": _rms(airborne, truth, "W_x", KT), "W_y kt": _rms(airborne, truth, "W_y", KT),
        "W_z kt": _rms(airborne, truth, "W_z", KT),
        "W_z 0.5Hz kt": _rms(airborne, truth, "W_z", KT, low_pass_s=2.0),
        "beta deg": _rms(airborne, truth, "beta", DEG),
        "p deg/s": _rms(airborne, truth, "p", DEG), "q deg/s": _rms(airborne, truth, "q", DEG),
        "r deg/s": _rms(airborne, truth, "r", DEG),
        "d b_ax g": (mid["b_ax"] - biases["a_x"]) / G, "d b_ay g": (mid["b_ay"] - biases["a_y"]) / G,
        "d b_aN g": (mid["b_aN"] - biases["a_N"]) / G, "b_alpha deg": mid["b_alpha"] / DEG,
        "obs": state.attrs["observability"]["median"],
        "GPS m": state.attrs["trajectory_rms"], "time s": seconds,
        "warnings": len(caught),
    }
    rates = coefficient_r2(airborne.assign(airborne=True), truth, truth_bandwidth=truth_bandwidth,
                           columns=ANGULAR_ACCELERATIONS)
    row.update({f"R2 {c}": rates[c] for c in ANGULAR_ACCELERATIONS})
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", NeurofuzzyWarning)
            processed = extract_coefficients(state, record)
        use = processed[processed["t"] > processed["t"].iloc[0] + 5.0]
        scores = coefficient_r2(use, truth, truth_bandwidth=truth_bandwidth)
        row.update({f"R2 {c}": scores[c] for c in COEFFICIENTS})
    except (ValueError, KeyError) as exc:  # coefficients are another part; report, do not hide
        row["R2 error"] = str(exc)[:60]
    return row


def _parse_value(text):
    """A number, true/false/none, a tuple ``(a,b)`` / ``()`` of such values, or the text itself."""
    if text.startswith("(") and text.endswith(")"):
        return tuple(_parse_value(item.strip()) for item in text[1:-1].split(",") if item.strip())
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return {"true": True, "false": False, "none": None}.get(text.lower(), text)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scenarios", nargs="+", default=list(SCENARIOS))
    parser.add_argument("--set", nargs="*", default=[], metavar="OPTION=VALUE",
                        help="reconstruct options for every run, e.g. q_wind=2.0 moment_relation=()")
    parser.add_argument("--seed", type=int, default=None,
                        help="turbulence/noise seed for every scenario instead of its own (a held-out flight)")
    parser.add_argument("--truth-bandwidth", type=float, default=None, metavar="HZ",
                        help="score the R^2 columns against the truth low-passed to HZ (2: a 4-Hz record's Nyquist band)")
    args = parser.parse_args(argv)
    options = {k: _parse_value(v) for k, v in (item.split("=", 1) for item in args.set)}
    rows = []
    for name in args.scenarios:
        scenario = load_scenario(CONFIG_DIR / "scenarios" / f"{name}.yaml")
        if args.seed is not None:
            scenario = dataclasses.replace(scenario, seed=args.seed)
        fdr_table, truth = simulate(scenario)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", NeurofuzzyWarning)
            record = read_fdr(fdr_table)
        biases = RecorderConfig.from_dict(scenario.recorder).biases_si()
        for label, extra in (("side force", {}), ("kinematics only", {"side_force": False}),
                             ("side force, 4 Hz", {"multirate": False}),
                             ("side + normal force", {"normal_force": True})):
            rows.append(_row(name, label, record, truth, biases, {**options, **extra}, args.truth_bandwidth))
    table = pd.DataFrame(rows)
    with pd.option_context("display.width", 250, "display.max_columns", 40, "display.float_format", "{:.3g}".format):
        print(table.to_string(index=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
