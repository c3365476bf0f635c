"""Thrust between the spool-speed samples, from the axial force equation.

The recorder holds N1 and N2 every 4 s (paper, section II), and an autothrottle moves the thrust
within that time: interpolated spool speeds miss 1-2 kN of the 737's thrust on the JSBSim
scenarios, and the axial-force coefficient Cx = (m a_x - T) / (qbar S) carries that error.
The longitudinal accelerometer, recorded at 4 Hz, measures thrust and aerodynamic force together,

    m a_x = T + qbar S Cx                                   (body x; thrust along body x)

and the two change differently: Cx follows the angle of attack and the elevator within a few
thousandths (a linear model in 1, alpha, alpha^2, de and q cbar/(2V) explains 95 % of the
JSBSim 737's Cx on the default scenario), the thrust changes smoothly (spool inertia). A linear
Kalman filter with a Rauch-Tung-Striebel smoother (:mod:`neurofuzzy.flight.smoother`) over the state

    x = (T, dT/dt, c_1 .. c_5),   d(dT/dt)/dt = white noise,   dc_j/dt = white noise (slow)

with the measurements

    T_i = n_e T_engine(N_i)            at each spool sample (all engines merged, symmetric thrust)
    m a_x = T + qbar S (c . phi)       at each airborne row, phi = (1, alpha, alpha^2, de, q cbar/(2V))

separates them: the spool samples fix the thrust every few seconds, and between them the part of
the axial force that the slowly varying linear Cx model does not explain and that is smooth
enough for an engine goes into the thrust. The processed Cx is still the measured force minus
this thrust; the linear model enters only through the thrust's departures from the spool samples,
which its random walk (``thrust_acceleration``) keeps slow. Measured on the JSBSim scenarios
(crosswind / microburst / calm, airborne rows): thrust RMS error 2.2 / 1.4 / 1.3 kN from the
interpolated N2 -> 1.2 / 1.0 / 0.8 kN, and Cx R^2 against the truth 0.91 / 0.97 / 0.56 -> 0.966
/ 0.983 / 0.734 (``bench/compat_accuracy.py``; :mod:`neurofuzzy.flight.coefficients`). Where a
model of Cx is fitted to this table, the thrust's departures carry the linear model's view of
Cx at the time scale of the gaps: a nonlinear or unsteady Cx effect slower than a few seconds
and uncorrelated with alpha, de and q is partly read as thrust.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurofuzzy.flight.smoother import rts_smoother

__all__ = ["AxialThrust", "axial_regressors", "smooth_thrust", "REGRESSORS"]

#: The linear axial-force model's regressors, in :func:`axial_regressors` order.
REGRESSORS = ("1", "alpha", "alpha^2", "de", "q cbar/(2V)")


@dataclass(frozen=True)
class AxialThrust:
    """Options of :func:`smooth_thrust`; thrust levels relative to the rated total thrust
    ``T_rated`` (all engines' maximum).

    Attributes:
        thrust_acceleration: random-walk density of dT/dt [T_rated / s^1.5]; the default
            0.01 is 1.7 kN/s^1.5 on the 737. Cx R^2 on the crosswind / microburst / calm
            scenarios for 0.004 / 0.006 / 0.01 / 0.015 / 0.02: 0.946 / 0.958 / 0.966 / 0.969 /
            0.970, 0.981 / 0.983 / 0.983 / 0.980 / 0.978, 0.684 / 0.711 / 0.734 / 0.736 /
            0.722 (a narrower walk smooths the autothrottle's changes away, a wider one gives the
            model's misfit to the thrust); ``model_std`` 0.003 / 0.007 instead of 0.005 moved
            them by less than 0.01.
        model_std: 1-sigma misfit of the linear Cx model [-] (the default scenario's: 0.005).
        sample_std: 1-sigma of the thrust at a spool sample [T_rated] (quantisation and noise of
            the spool speed through the engine model, and the model's own error).
        parameter_walk: random-walk density of the model coefficients [1/sqrt(s)].
        parameter_std: prior 1-sigma of the model coefficients (mean 0) [-].
    """

    thrust_acceleration: float = 0.01
    model_std: float = 0.005
    sample_std: float = 0.002
    parameter_walk: float = 1e-4
    parameter_std: float = 3.0

    def __post_init__(self):
        for name in ("thrust_acceleration", "model_std", "sample_std", "parameter_walk", "parameter_std"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
                raise ValueError(f"AxialThrust.{name} must be a positive number, got {value!r}")


def axial_regressors(alpha, de, q_hat) -> np.ndarray:
    """The model's regressors :data:`REGRESSORS` ``(N, 5)`` from alpha, de [rad] and
    q cbar/(2V) [-], each ``(N,)``."""
    alpha = np.asarray(alpha, dtype=float)
    return np.stack([np.ones_like(alpha), alpha, alpha**2, np.asarray(de, float), np.asarray(q_hat, float)],
                    axis=1)


def smooth_thrust(t, sample_times, sample_thrust, axial_force, qbar_s, regressors, use, rated_thrust,
                  options: AxialThrust | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Total thrust at the rows from spool samples and the axial force (module docstring).

    Args:
        t: row times ``(N,)`` [s], increasing.
        sample_times: times of the spool samples ``(M,)`` [s] (any order; outside the rows' span
            they are not used).
        sample_thrust: total thrust at those samples ``(M,)`` [N] (engine model of the spool speed
            times the number of engines).
        axial_force: m a_x at the CG ``(N,)`` [N] (bias-corrected specific force times mass).
        qbar_s: qbar S ``(N,)`` [N].
        regressors: ``(N, m)``, e.g. :func:`axial_regressors`.
        use: ``(N,)`` bool, rows whose axial force is a measurement (airborne, finite).
        rated_thrust: rated total thrust [N], the scale of the options.
        options: :class:`AxialThrust`.

    Returns:
        ``(T, T_std)``, each ``(N,)`` [N]: smoothed total thrust and its 1-sigma.

    Raises:
        ValueError: shapes that do not match, fewer than two finite spool samples in the span.
    """
    opts = AxialThrust() if options is None else options
    t = np.asarray(t, dtype=float)
    phi = np.asarray(regressors, dtype=float)
    force, qs, use = (np.asarray(a) for a in (axial_force, qbar_s, use))
    n_rows, m = phi.shape
    if not (t.shape == force.shape == qs.shape == use.shape == (n_rows,)):
        raise ValueError(
            f"t, axial_force, qbar_s, use must all have shape ({n_rows},) like the regressors' rows; got "
            f"{t.shape}, {force.shape}, {qs.shape}, {use.shape}"
        )
    ts, Ts = np.asarray(sample_times, dtype=float), np.asarray(sample_thrust, dtype=float)
    inside = np.isfinite(ts) & np.isfinite(Ts) & (ts >= t[0]) & (ts <= t[-1])
    ts, Ts = ts[inside], Ts[inside]
    if ts.size < 2:
        raise ValueError(f"need at least two finite spool samples within t = {t[0]:.2f}..{t[-1]:.2f} s, got {ts.size}")
    use = use.astype(bool) & np.isfinite(force) & np.isfinite(qs) & np.isfinite(phi).all(axis=1)

    # one timeline: rows and samples, a sample before a row at the same time
    times = np.concatenate([ts, t])
    kind = np.concatenate([np.zeros(ts.size, int), np.ones(n_rows, int)])
    index = np.concatenate([np.arange(ts.size), np.arange(n_rows)])
    order = np.lexsort((kind, times))
    times, kind, index = times[order], kind[order], index[order]

    n = 2 + m
    q_t = (opts.thrust_acceleration * rated_thrust) ** 2
    q_c = opts.parameter_walk**2
    r_sample = (opts.sample_std * rated_thrust) ** 2
    x = np.zeros(n)
    x[0] = Ts[np.argmin(np.abs(ts - t[0]))]
    P = np.diag([(0.05 * rated_thrust) ** 2, (0.02 * rated_thrust) ** 2] + [opts.parameter_std**2] * m)
    K = times.size
    x_f, P_f = np.empty((K, n)), np.empty((K, n, n))
    x_p, P_p = np.empty((K, n)), np.empty((K, n, n))
    transitions = np.empty((K - 1, n, n))  # row k: step k -> k + 1
    h_sample = np.zeros(n)
    h_sample[0] = 1.0
    for k in range(K):
        if k:
            dt = times[k] - times[k - 1]
            # integrated random walk of T (Bar-Shalom et al. 2001, sec. 6.2.2), random walks of c
            F = np.eye(n)
            F[0, 1] = dt
            P = F @ P @ F.T
            P[0, 0] += q_t * dt**3 / 3.0
            P[0, 1] += q_t * dt**2 / 2.0
            P[1, 0] += q_t * dt**2 / 2.0
            P[1, 1] += q_t * dt
            P[2:, 2:].flat[:: m + 1] += q_c * dt
            x = F @ x
            transitions[k - 1] = F
        x_p[k], P_p[k] = x, P
        if kind[k] == 0:
            h, z, r = h_sample, Ts[index[k]], r_sample
        elif use[index[k]]:
            i = index[k]
            h = np.concatenate([[1.0, 0.0], qs[i] * phi[i]])
            z, r = force[i], (opts.model_std * qs[i]) ** 2
        else:
            h = None
        if h is not None:
            Ph = P @ h
            gain = Ph / (h @ Ph + r)
            x = x + gain * (z - h @ x)
            P = P - np.outer(gain, Ph)
            P = 0.5 * (P + P.T)
        x_f[k], P_f[k] = x, P

    rows = np.flatnonzero(kind == 1)
    x_s, P_rows = rts_smoother(x_f, P_f, x_p, P_p, transitions, rows)
    out_T, out_var = np.empty(n_rows), np.empty(n_rows)
    out_T[index[rows]], out_var[index[rows]] = x_s[rows, 0], P_rows[:, 0, 0]
    return out_T, np.sqrt(np.maximum(out_var, 0.0))
