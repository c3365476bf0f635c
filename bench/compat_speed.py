"""Speed of the compatibility check (filter + RTS smoother) against filterpy's EKF on the same model.

The default scenario (crosswind_landing) is flown from a higher start so that the record lasts
about 300 s (the issue's target: filter + smoother in under 3 s on 2 cores). Rows:

- ``reconstruct``: the whole public call (channels -> events, filter, smoother, output table)
  with the defaults (side-force, normal-force and the three moment relations, 44 states).
- ``forward + RTS``: this module's filter and smoother alone, on the prepared events of the
  side-force model (26 states), the model the filterpy row runs too.
- ``filterpy EKF + RTS``: ``filterpy.kalman.ExtendedKalmanFilter`` stepped over the same events
  (same state equations, transition matrix, measurement models and noise; one vector update per
  step with all its samples, angle-wrapped residuals; no gating), followed by this module's RTS
  pass (filterpy has no EKF smoother).
- ``reconstruct + extract_coefficients``: the issue's processing (filter, smoother, coefficients
  with the axial-force thrust smoother), also scaled to 300 s of record against the target.

Ratios are against ``forward + RTS`` measured in the same run. Run: ``python bench/compat_speed.py``.
"""

from __future__ import annotations

import argparse
import math
import time
import warnings
from types import SimpleNamespace

import numpy as np
import pandas as pd
import yaml
from filterpy.kalman import ExtendedKalmanFilter

from neurofuzzy._paths import CONFIG_DIR
from neurofuzzy.errors import NeurofuzzyWarning
from neurofuzzy.flight import compat
from neurofuzzy.flight import kinematics as km
from neurofuzzy.flight.aircraft import load_aircraft
from neurofuzzy.flight.coefficients import extract_coefficients
from neurofuzzy.flight.fdr import read_fdr
from neurofuzzy.simulation.simulate import simulate
from neurofuzzy.flight.smoother import rts_smooth, rts_smoother


class _KinematicEKF(ExtendedKalmanFilter):
    """filterpy EKF whose prior is the kinematic model's 2nd-order Taylor step."""

    def __init__(self, dim_x):
        super().__init__(dim_x=dim_x, dim_z=1)
        self.x_next = None

    def predict_x(self, u=0):
        self.x = self.x_next


def _filterpy_run(prep, opts):
    """Forward pass with filterpy; returns its arrays for the RTS smoother (rts_smoother)."""
    x0, P0, steps, accel, g, q, events, step_of_event, R = prep
    n, K = len(x0), len(steps)
    ekf = _KinematicEKF(n)
    ekf.x, ekf.P = x0.copy(), P0.copy()
    x_filt, x_pred = np.empty((K, n)), np.empty((K, n))
    P_filt, P_pred = np.empty((K, n, n)), np.empty((K, n, n))
    Phis = np.empty((K - 1, n, n))
    ptr = np.searchsorted(step_of_event, np.arange(K + 1))
    angle = np.array([c in km.ANGLE_MEASUREMENTS for c in events.names])
    for k in range(K):
        if k:
            dt = steps[k] - steps[k - 1]
            ekf.x_next, ekf.F = km.transition(ekf.x, accel[k - 1], accel[k], dt, g)
            ekf.Q = np.diag(q * dt)
            ekf.predict()
            Phis[k - 1] = ekf.F
        x_pred[k], P_pred[k] = ekf.x, ekf.P
        j = np.arange(ptr[k], ptr[k + 1])
        if len(j):
            chans = events.channel[j]

            def hx(x, j=j, chans=chans):
                return np.array([km.measurement(events.names[c], x, (events.aux0[i], events.aux1[i]))[0]
                                 for i, c in zip(j, chans)])

            def jac(x, j=j, chans=chans):
                return np.stack([km.measurement(events.names[c], x, (events.aux0[i], events.aux1[i]))[1]
                                 for i, c in zip(j, chans)])

            def residual(a, b, wrap=angle[chans]):
                d = a - b
                d[wrap] = np.remainder(d[wrap] + math.pi, 2 * math.pi) - math.pi
                return d

            ekf.update(events.value[j], jac, hx, R=np.diag(R[chans]), residual=residual)
        x_filt[k], P_filt[k] = ekf.x, ekf.P
    return SimpleNamespace(x_filt=x_filt, P_filt=P_filt, x_pred=x_pred, P_pred=P_pred, Phi=Phis)


def _prepare(record, opts):
    """The filter's inputs exactly as reconstruct builds them (private helpers of compat)."""
    ac = load_aircraft()
    chans = compat._measurement_channels(record, opts, ac, True)
    span = [record[c].t for c in compat.MANDATORY]
    t0, t1 = min(t[0] for t in span), max(t[-1] for t in span)
    events = compat._events(chans)
    out_t = compat.uniform_grid(t0, t1, opts.output_rate)
    steps = np.unique(np.round(np.concatenate([events.time, out_t]), 6))
    step_of_event = np.searchsorted(steps, np.round(events.time, 6))
    out_idx = np.searchsorted(steps, np.round(out_t, 6))
    accel, in_gap, _ = compat._inputs(record, steps, opts, False)
    names = km.state_names(True)
    x0, P0 = compat._initial_state(chans, names, opts, ac, steps[0], 0.0, (0.0, 0.0))
    q = compat._process_noise(len(names), opts, compat._angular_acceleration_noise(opts, ()))
    R = np.array([compat._MEASUREMENT_STD[c] ** 2 for c in events.names])
    g = compat._gravity(record, opts)
    return (x0, P0, steps, accel, g, q, events, step_of_event, R), in_gap, out_idx


def _best_interleaved(funs: dict, repeat: int) -> dict:
    """Best time of each function over ``repeat`` rounds, the functions run in turn each round
    (so a burst of load on the shared machine hits all of them alike)."""
    best = {name: math.inf for name in funs}
    for _ in range(repeat):
        for name, fun in funs.items():
            start = time.perf_counter()
            fun()
            best[name] = min(best[name], time.perf_counter() - start)
    return best


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--start-height-ft", type=float, default=2700.0)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)
    with open(CONFIG_DIR / "scenarios" / "crosswind_landing.yaml") as fh:
        scenario = yaml.safe_load(fh)
    scenario["approach"]["start_height_ft"] = args.start_height_ft
    fdr_table, _ = simulate(scenario)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NeurofuzzyWarning)
        record = read_fdr(fdr_table)
        opts = compat.CompatOptions()
        prep, in_gap, out_idx = _prepare(record, opts)
        x0, P0, steps, accel, g, q, events, step_of_event, R = prep

        def ours():
            run = compat._forward(x0, P0, steps, accel, g, np.repeat(q[None, :], len(steps), axis=0), events, step_of_event, R, opts, {})
            rts_smooth(run.history, out_idx)

        def reference():
            run = _filterpy_run(prep, opts)
            rts_smoother(run.x_filt, run.P_filt, run.x_pred, run.P_pred, run.Phi, out_idx)

        def processing():
            extract_coefficients(compat.reconstruct(record), record)

        rows = list(_best_interleaved(
            {"reconstruct": lambda: compat.reconstruct(record), "forward + RTS": ours,
             "filterpy EKF + RTS": reference, "reconstruct + extract_coefficients": processing},
            args.repeat,
        ).items())
    duration = float(steps[-1] - steps[0])
    base = rows[1][1]
    table = pd.DataFrame(
        [{"method": m, "seconds": s, "ratio vs forward + RTS": s / base,
          "record s": duration, "steps": len(steps), "samples": len(events.time)} for m, s in rows]
    )
    print(f"record {duration:.1f} s, {len(steps)} filter steps, {len(events.time)} measurement samples, "
          f"{len(x0)} states; best of {args.repeat}")
    print(table.to_string(index=False, float_format="{:.3g}".format))
    total = rows[3][1] * 300.0 / duration
    print(f"processing scaled to 300 s of record: {total:.2f} s (target < 3 s on 2 cores): "
          f"{'met' if total < 3.0 else 'missed'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
