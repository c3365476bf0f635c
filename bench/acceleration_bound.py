"""The limit of the angular accelerations, and so of Cl, Cm, Cn, on the natural flights (issue 10).

Per flight of the family (the flights of ``bench/natural_accuracy.py``: its seeds, its
simulation, its neutral layout and mapping, read and processed by the compat stages) and per
axis (``p_dot`` from the recorded ``phi``, ``q_dot`` from ``theta``, ``r_dot`` from ``psi``):

- ``bound``: the Wiener bound (B) of :mod:`neurofuzzy.flight.information`, the best R^2 any
  linear estimator in the channel's band can reach from that attitude channel at its recorder
  rate, LSB and noise (the flight's own recorder config), on the Welch spectrum of the true
  acceleration over the scored rows (5 s after the start to touchdown);
- ``lost``: the share of the acceleration's variance above the channel's Nyquist frequency;
- ``record bound``: the same bound from the recorded attitude alone (its Welch spectrum minus the
  noise floor where it stands out: an upper bound, what an investigator can compute on an FDR);
- ``fused bound``: the multichannel bound (C) from the true signals of the channels the
  compatibility check reads that axis from (:data:`FUSED`: its kinematics and its moment
  relation's regressors, e.g. theta, a_N, elevator and the vane for q_dot) at their recorder
  rates, LSBs and noise, on 16-s Welch cross-spectra (the attitudes differentiated twice first);
- ``filter``: the R^2 of the compatibility check's smoothed acceleration against the truth (the
  measure of ``natural_accuracy``), ``spline``: the oracle-smoothed spline reference;
- ``Cl / Cm / Cn``: the processed coefficient's R^2, and ``C bound``: what the fused bound
  allows it, ``1 - (1 - fused bound) k`` with ``k = var(J_ii omega_dot_i / (qbar S l)) / var(C)``
  from the truth (the coefficient's error taken as its inertia term's alone: an upper bound);
- the attitude channels' quantisation + noise error (recorded minus the true attitude at the
  sample instant) against the white floor ``LSB^2/12 + noise^2``, in the 0.1-1 Hz band;
- what would lift both bounds (:data:`LIFTS`): the attitude channels at 8 Hz, with a 0.088-deg
  LSB (a 12-bit word), both, both with 0.01-deg noise instead of the recorder's 0.05, without
  quantisation or noise (the 4-Hz rate's own limit), an 8-Hz body-rate gyro beside them
  (0.05-deg/s LSB, 0.02-deg/s noise; assumed values, no recorder of the family has one), and
  (fused only) every fused channel without quantisation or noise, at its rate and at 16 Hz
  (what is left is the Welch estimate's own resolution);
- ``fused + null``: the fused bound with an independent white channel beside (its gain is the
  estimate's upward bias per channel, about ``(1 - R^2) / segments``), and ``fused debiased``:
  the fused bounds less that bias for every channel (:func:`_debiased`, rough; printed only).

The single-channel bound holds any attitude-only estimate (the spline); the filter, which also
reads the accelerometers and the surfaces through its moment relations, is held by the fused
one. Medians and the value 90 % of the flights meet (10th percentile) are printed, and on how
many flights the filter and the spline are within each bound.

Run: ``python bench/acceleration_bound.py [--tuning | --seeds ...] [--csv rows.csv]`` (one
process, one torch thread; about 10 s per flight), or ``--rows rows.csv`` to print the tables of
saved rows without flying.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
from compat_accuracy import ANGULAR_ACCELERATIONS, DEG, G  # noqa: E402
from natural_accuracy import BENCH_SEEDS, TUNING_SEEDS, _spline_reference, process_recorded, record_flight  # noqa: E402

from neurofuzzy.flight.information import (  # noqa: E402
    RecordedChannel,
    acceleration_bound,
    acceleration_psd,
    acceleration_psd_from_record,
    coherent_bound,
    cross_spectra,
)

#: axis -> (the attitude channel that holds it, the moment coefficient, its inertia, its length)
AXES = {"p_dot": ("phi", "Cl", "Ixx", "b"), "q_dot": ("theta", "Cm", "Iyy", "cbar"), "r_dot": ("psi", "Cn", "Izz", "b")}
#: axis -> the recorded channels the compatibility check reads it from (its kinematics and its
#: moment relation's regressors), for the multichannel bound (C)
FUSED = {"p_dot": ("phi", "psi", "a_y", "da", "dr"), "q_dot": ("theta", "a_N", "de", "alpha"),
         "r_dot": ("psi", "phi", "a_y", "da", "dr")}
_ATTITUDES = ("phi", "theta", "psi")
_FILE_UNIT = {"a_y": G, "a_N": G}  # SI per file unit; every other channel here is in deg
SEGMENT_S = 16.0
#: an assumed body-rate gyro (no recorder of the family has one): 8 Hz, 0.05-deg/s LSB, 0.02 deg/s noise
GYRO = {"p_dot": "p", "q_dot": "q", "r_dot": "r"}
_GYRO = RecordedChannel(8.0, lsb=0.05 * DEG, noise=0.02 * DEG, integrations=1)


@dataclasses.dataclass(frozen=True)
class Lift:
    """A recorder change: ``settings`` replace the attitude channels' (every fused channel's
    where ``every``), and the body-rate gyro :data:`_GYRO` joins where ``gyro``."""

    settings: dict
    gyro: bool = False
    every: bool = False


LIFTS = {
    "8 Hz": Lift({"rate_hz": 8.0}),
    "LSB 0.088": Lift({"lsb": 0.088 * DEG}),
    "8 Hz, LSB 0.088": Lift({"rate_hz": 8.0, "lsb": 0.088 * DEG}),
    "8 Hz, LSB 0.088, noise 0.01": Lift({"rate_hz": 8.0, "lsb": 0.088 * DEG, "noise": 0.01 * DEG}),
    "no LSB/noise": Lift({"lsb": None, "noise": 0.0}),
    "+ rate gyro": Lift({}, gyro=True),
    "every channel no LSB/noise": Lift({"lsb": None, "noise": 0.0}, every=True),
    "every channel 16 Hz, no LSB/noise": Lift({"rate_hz": 16.0, "lsb": None, "noise": 0.0}, every=True),
}


def _channels(scenario) -> dict[str, RecordedChannel]:
    """The flight's recorded channels as its recorder config samples them (file units -> SI)."""
    from neurofuzzy.simulation.recorder import RecorderConfig

    config = RecorderConfig.from_dict(scenario.recorder).channels
    out = {}
    for name in sorted(set(_ATTITUDES).union(*FUSED.values())):
        ch, unit = config[name], _FILE_UNIT.get(name, DEG)
        out[name] = RecordedChannel(ch.rate_hz, lsb=None if ch.lsb is None else ch.lsb * unit, noise=ch.noise * unit)
    return out


def _attitude_bound(spectrum, channel: RecordedChannel, lift: Lift | None = None) -> float:
    """(B) of ``axis`` on the true spectrum from its attitude channel, changed by ``lift``."""
    channels = [dataclasses.replace(channel, **lift.settings) if lift else channel]
    return acceleration_bound(*spectrum, channels + ([_GYRO] if lift and lift.gyro else [])).r2_max


def _fused_bound(truth: pd.DataFrame, window, axis: str, channels: dict[str, RecordedChannel],
                 lift: Lift | None = None, null: bool = False) -> float:
    """(C) of ``axis`` from the true signals of its :data:`FUSED` channels (attitudes
    differentiated twice against leakage), changed by ``lift``; with ``null`` an independent
    white channel beside them (what the bound gains from it is the estimate's upward bias)."""
    rate = 1.0 / float(np.median(np.diff(truth["t"])))
    names = FUSED[axis] + ((GYRO[axis],) if lift and lift.gyro else ())
    signals, recorded, derivatives = [], [], []
    for name in names:
        x = truth.loc[window, name].to_numpy()
        order = 2 if name in _ATTITUDES else 1 if name in GYRO.values() else 0
        x = np.unwrap(x) if name == "psi" else x
        for _ in range(order):
            x = np.gradient(x, 1.0 / rate)
        signals.append(x)
        derivatives.append(order)
        channel = _GYRO if name in GYRO.values() else channels[name]
        changed = lift is not None and (lift.every or name in _ATTITUDES) and name not in GYRO.values()
        recorded.append(dataclasses.replace(channel, **lift.settings) if changed else channel)
    if null:
        signals.append(np.random.default_rng(0).standard_normal(len(signals[0])))
        recorded.append(RecordedChannel(rate, noise=0.0))
        derivatives.append(0)
    spectra = cross_spectra(truth.loc[window, axis].to_numpy(), np.stack(signals, axis=1), rate, segment_s=SEGMENT_S)
    return coherent_bound(*spectra, recorded, derivatives)


def _processed(seed: int, folder: Path):
    """Flight ``seed`` of the family as ``natural_accuracy`` flies it with ``--stages compat``:
    (flight, truth, read, compat, coefficients)."""
    from neurofuzzy.errors import NeurofuzzyWarning

    flight, _, truth, config = record_flight(seed, folder, derivatives=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NeurofuzzyWarning)
        read, compat, coefficients = process_recorded(folder, config)
    return flight, truth, read, compat, coefficients


def _recorded(record, name: str, start: float, end: float) -> np.ndarray:
    """The channel's samples in [start, end] (SI), checked to be uniform and without gaps."""
    ch = record.channels[name]
    t, values = np.asarray(ch.t, dtype=float), np.asarray(ch.values, dtype=float)
    keep = (t >= start) & (t <= end)
    t, values = t[keep], values[keep]
    if np.ptp(np.diff(t)) > 1e-6 or not np.isfinite(values).all():
        raise ValueError(f"channel {name}: not uniformly sampled without gaps in [{start:g}, {end:g}] s")
    return np.unwrap(values) if name == "psi" else values


def _quantisation_ratio(record, truth, recorder: dict, name: str, channel: RecordedChannel,
                        start: float, end: float) -> float:
    """Measured density of (recorded - true at the sample instant) over the white floor, 0.1-1 Hz."""
    from scipy.signal import welch

    ch = record.channels[name]
    t = np.asarray(ch.t, dtype=float)
    keep = (t >= start) & (t <= end)
    offset = recorder["channels"].get(name, {}).get("time_offset", 0.0)
    error = np.asarray(ch.values, dtype=float)[keep] - np.interp(t[keep] - offset, truth["t"], truth[name])
    f, s = welch(error, fs=channel.rate_hz, nperseg=int(SEGMENT_S * channel.rate_hz), detrend="constant")
    band = (f >= 0.1) & (f <= 1.0)
    return float(np.mean(s[band]) / channel.noise_density)


def measure(seed: int) -> dict:
    """One flight's row: per axis the bounds, the filter's, spline's and coefficient's R^2, lifts."""
    import torch

    from neurofuzzy.flight.aircraft import load_aircraft
    from neurofuzzy.flight.coefficients import coefficient_r2

    torch.set_num_threads(1)
    started, cpu = time.perf_counter(), time.process_time()
    with tempfile.TemporaryDirectory(prefix="bound-") as folder:
        flight, truth, read, compat, coefficients = _processed(seed, Path(folder))
    aircraft = load_aircraft(flight.scenario.aircraft_path)
    channels = _channels(flight.scenario)
    state, td = compat.state, float(truth.attrs["touchdown_time"])
    start = float(state["t"].iloc[0]) + 5.0
    airborne = state[(state["t"] > start) & (state["t"] < td)]
    window = (truth["t"] > start) & (truth["t"] < td)
    rate = 1.0 / float(np.median(np.diff(truth["t"])))
    row = {k: flight.story[k] for k in ("seed", "aircraft", "story", "turbulence")}
    filter_r2 = coefficient_r2(airborne.assign(airborne=True), truth, columns=ANGULAR_ACCELERATIONS)
    spline_r2 = _spline_reference(read.record, airborne["t"].to_numpy(), truth)
    processed = coefficients.processed
    coefficient = coefficient_r2(processed[processed["t"] > start], truth)
    qbar = truth.loc[window, "qbar"].to_numpy()
    row["scored s"] = td - start
    for axis, (name, c, inertia, length) in AXES.items():
        channel = channels[name]
        spectrum = acceleration_psd(truth.loc[window, axis].to_numpy(), rate, segment_s=SEGMENT_S)
        bound = acceleration_bound(*spectrum, [channel])
        recorded = _recorded(read.record, name, start, td)
        record_only = {z: acceleration_bound(*acceleration_psd_from_record(recorded, channel, segment_s=SEGMENT_S,
                                                                           detection=z), [channel]).r2_max
                       for z in (3.0, 0.0)}  # standing out by 3 standard errors, plain subtraction
        fused = _fused_bound(truth, window, axis, channels)
        # k = var(J_ii omega_dot_i / (qbar S l)) / var(C): the coefficient's share in its inertia term
        term = (getattr(aircraft, inertia) * truth.loc[window, axis].to_numpy()
                / (qbar * aircraft.S * getattr(aircraft, length)))
        share = float(np.var(term) / np.var(truth.loc[window, c].to_numpy()))
        row.update({f"{axis} bound": bound.r2_max, f"{axis} lost": bound.lost_above_nyquist,
                    f"{axis} record bound": record_only[3.0], f"{axis} record bound (plain)": record_only[0.0],
                    f"{axis} fused bound": fused,
                    f"{axis} fused + null": _fused_bound(truth, window, axis, channels, null=True),
                    f"{axis} filter": filter_r2[axis], f"{axis} spline": spline_r2[axis],
                    f"{c}": coefficient[c], f"{c} share": share, f"{c} bound": 1.0 - (1.0 - fused) * share})
        for lift_name, lift in LIFTS.items():
            row[f"{axis} fused {lift_name}"] = _fused_bound(truth, window, axis, channels, lift)
            if not lift.every:
                row[f"{axis} bound {lift_name}"] = _attitude_bound(spectrum, channel, lift)
    for name in ("phi", "theta"):
        row[f"{name} error / white"] = _quantisation_ratio(read.record, truth, flight.scenario.recorder, name,
                                                           channels[name], start, td)
    row["seconds"], row["cpu s"] = time.perf_counter() - started, time.process_time() - cpu
    return row


def _percentiles(rows: pd.DataFrame, columns) -> pd.DataFrame:
    """Median and the value 90 % of the flights meet (the 10th percentile of an R^2)."""
    return pd.DataFrame({"median": rows[columns].median(), "90% of flights": rows[columns].quantile(0.1),
                         "worst": rows[columns].min()})


def _debiased(rows: pd.DataFrame) -> pd.DataFrame:
    """``rows`` with the fused bounds less their estimated upward bias and the coefficient bounds
    on them: the null channel's gain ``g`` (a coherence of about ``1 / segments`` of what is left
    unexplained) taken for every channel, scaled by what each bound leaves unexplained,
    ``R - m g (1 - R) / (1 - R_0)`` (``R_0`` the fused bound as recorded, ``m`` the channels, one
    more with the rate gyro). Rough: the bias of an informative channel is not measured apart.
    Columns ``<axis> fused debiased``, ``<C> bound debiased`` and, per lift,
    ``<C> bound debiased <lift>``."""
    out = rows.copy()
    for axis, (_, c, _, _) in AXES.items():
        base = rows[f"{axis} fused bound"]
        gain = rows[f"{axis} fused + null"] - base

        def debiased(r2, channels):
            return r2 - channels * gain * (1.0 - r2) / (1.0 - base)

        out[f"{axis} fused debiased"] = debiased(base, len(FUSED[axis]))
        out[f"{c} bound debiased"] = 1.0 - (1.0 - out[f"{axis} fused debiased"]) * rows[f"{c} share"]
        for name, lift in LIFTS.items():
            r2 = debiased(rows[f"{axis} fused {name}"], len(FUSED[axis]) + lift.gyro)
            out[f"{c} bound debiased {name}"] = 1.0 - (1.0 - r2) * rows[f"{c} share"]
    return out


def report(rows: pd.DataFrame) -> None:
    """The tables of the module docstring."""
    pd.set_option("display.width", 200)
    pd.set_option("display.float_format", "{:.3f}".format)
    rows = _debiased(rows)
    for axis, (_, c, _, _) in AXES.items():
        columns = [f"{axis} {k}" for k in ("bound", "lost", "record bound", "record bound (plain)", "fused bound",
                                           "fused + null", "fused debiased", "filter", "spline")]
        table = _percentiles(rows, columns + [c, f"{c} bound", f"{c} bound debiased", f"{c} share"])
        print(f"\n{axis} ({len(rows)} flights)\n{table.to_string()}")
        for estimate in ("filter", "spline"):
            counts = [f"{int((rows[f'{axis} {estimate}'] <= rows[f'{axis} {b}']).sum())} / {len(rows)} within the {b}"
                      for b in ("bound", "fused bound", "fused debiased")]
            print(f"{estimate}: " + ", ".join(counts))
        over = rows.loc[rows[f"{axis} filter"] > rows[f"{axis} fused bound"], ["seed", f"{axis} filter", f"{axis} fused bound"]]
        if len(over):
            print(f"filter above the fused bound:\n{over.to_string(index=False)}")
        gap = rows.assign(gap=rows[f"{axis} fused bound"] - rows[f"{axis} filter"]).nlargest(5, "gap")
        print(f"largest gaps, fused bound - filter:\n"
              f"{gap[['seed', 'aircraft', 'story', 'turbulence', f'{axis} filter', f'{axis} fused bound', c, f'{c} bound']].to_string(index=False)}")
        for bound in (f"{c} bound", f"{c} bound debiased"):
            print(f"{bound} >= 0.9 on {int((rows[bound] >= 0.9).sum())} / {len(rows)}, >= 0.8 on "
                  f"{int((rows[bound] >= 0.8).sum())}; processed {c} within it on {int((rows[c] <= rows[bound]).sum())}")
        lifts = ([f"{axis} bound"] + [f"{axis} bound {n}" for n, lift in LIFTS.items() if not lift.every]
                 + [f"{axis} fused bound"] + [f"{axis} fused {n}" for n in LIFTS])
        print(f"what would lift it (the attitude channels changed):\n{_percentiles(rows, lifts).to_string()}")
        debiased = [f"{c} bound debiased"] + [f"{c} bound debiased {n}" for n in LIFTS]
        print(f"{c} bound on the debiased fused bounds, and flights >= 0.8:\n"
              f"{_percentiles(rows, debiased).assign(**{'>= 0.8': (rows[debiased] >= 0.8).sum()}).to_string()}")
    errors = ["phi error / white", "theta error / white"]
    print(f"\nquantisation + noise error density over the white floor, 0.1-1 Hz:\n"
          f"{pd.DataFrame({'median': rows[errors].median(), 'min': rows[errors].min(), 'max': rows[errors].max()}).to_string()}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=None, help="flights of the family (default BENCH_SEEDS)")
    parser.add_argument("--tuning", action="store_true", help="the tuning seeds (TUNING_SEEDS) instead")
    parser.add_argument("--csv", type=Path, default=None, help="write the per-flight rows here")
    parser.add_argument("--rows", type=Path, default=None, help="no flights: print the tables of saved rows")
    args = parser.parse_args(argv)
    if args.rows is not None:
        report(pd.read_csv(args.rows))
        return 0
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    seeds = args.seeds or (TUNING_SEEDS if args.tuning else BENCH_SEEDS)
    started, cpu = time.perf_counter(), time.process_time()
    rows = []
    for seed in seeds:
        rows.append(measure(seed))
        print(f"seed {seed}: " + ", ".join(f"{k} {v:.3f}" for k, v in rows[-1].items()
                                           if k.endswith(("bound", "filter")) and isinstance(v, float)), flush=True)
    rows = pd.DataFrame(rows)
    if args.csv is not None:
        rows.to_csv(args.csv, index=False)
    report(rows)
    print(f"\n{len(seeds)} flights, {time.perf_counter() - started:.0f} s wall, {time.process_time() - cpu:.0f} s CPU")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
