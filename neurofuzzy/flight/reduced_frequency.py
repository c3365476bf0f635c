"""Reduced frequencies from local harmonic fits (paper section III; Lan et al., refs. 6, 8).

Around every sample a sinusoid of unknown frequency, phase and offset,
``x(t) ~ c + a sin(w (t - t_i)) + b cos(w (t - t_i))``, is fitted by least squares to the samples
within ``window / 2`` of ``t_i``; ``w_i`` is the frequency with the smallest residual (a grid search
over ``[pi / window, pi / dt]``, i.e. from half a cycle per window to the Nyquist frequency,
refined by a parabola through the three best grid points). Then ``k_i = w_i L / V_i``.

The reference length ``L`` is the convention, and it is always explicit:

- the paper's longitudinal k1 = w1 cbar / V: ``L = cbar``;
- the usual longitudinal k1 = w1 cbar / (2V): ``L = cbar / 2``;
- the paper's (and the usual) lateral k2 = w2 b / (2V): ``L = b / 2``.

Accuracy (4 Hz, 8 s window, tests/test_reduced_frequency.py): within 2 % from one cycle per
window up; below that (e.g. 0.5 rad/s, 0.6 cycles in 8 s) a sinusoid is barely distinguishable
from a trend and w comes out within ~5-10 %: lengthen the window for slow motions.

A window in which the signal does not move (RMS about its mean below ``min_amplitude``) has no
harmonic content: there ``w = 0`` and ``k = 0`` (a constant signal gives k = 0 everywhere).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurofuzzy.flight.resample import is_uniform

__all__ = ["HarmonicFit", "local_frequency", "reduced_frequency"]


@dataclass(frozen=True)
class HarmonicFit:
    """Options of the local harmonic fit.

    window: length of the sliding window [s] (centred on each sample; truncated at the ends).
    n_frequencies: size of the frequency grid between ``pi / window`` and the Nyquist frequency.
    min_amplitude: RMS of the window's signal about its mean below which ``w = 0`` [signal units].
    min_samples: fewest samples a window must hold.
    """

    window: float = 8.0
    n_frequencies: int = 200
    min_amplitude: float = 5e-4
    min_samples: int = 5

    def __post_init__(self):
        if not self.window > 0:
            raise ValueError(f"HarmonicFit.window must be positive [s], got {self.window!r}")
        if self.n_frequencies < 3:
            raise ValueError(f"HarmonicFit.n_frequencies must be >= 3, got {self.n_frequencies!r}")
        if not self.min_amplitude >= 0:
            raise ValueError(f"HarmonicFit.min_amplitude must be >= 0, got {self.min_amplitude!r}")
        if self.min_samples < 4:
            raise ValueError(
                f"HarmonicFit.min_samples must be >= 4 (3 parameters + 1), got {self.min_samples!r}"
            )


def _check_series(t, x, name):
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if t.ndim != 1 or x.shape != t.shape:
        raise ValueError(f"t and {name} must be 1-D arrays of the same length, got {t.shape} and {x.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x))):
        raise ValueError(f"t and {name} must be finite; {name} has {int(np.sum(~np.isfinite(x)))} NaN/inf")
    if t.size < 2 or not np.all(np.diff(t) > 0):
        raise ValueError("t must hold at least 2 strictly increasing times [s]")
    return t, x


def local_frequency(t, x, fit: HarmonicFit | None = None):
    """Frequency [rad/s] of the sinusoid fitted to ``x`` around each sample.

    Args:
        t: times [s], shape ``(N,)``, uniform and strictly increasing.
        x: signal, shape ``(N,)`` (e.g. alpha or phi [rad]).
        fit: options; ``HarmonicFit()`` when None.

    Returns:
        ``(N,)`` frequency w_i [rad/s]; 0 where the window's signal does not move.
    """
    fit = HarmonicFit() if fit is None else fit
    t, x = _check_series(t, x, "x")
    n = t.size
    dt = (t[-1] - t[0]) / (n - 1)
    if not is_uniform(t):  # within the rounding of times of this magnitude
        raise ValueError("t must be a uniform time grid (resample first)")
    half = int(np.floor(fit.window / 2.0 / dt + 1e-9))
    offsets = np.arange(-half, half + 1)  # (M,) window samples relative to its centre
    index = np.arange(n)[:, None] + offsets[None, :]  # (N, M)
    mask = (index >= 0) & (index < n)  # (N, M); windows are truncated at the ends
    count = mask.sum(axis=1)  # (N,)
    if np.any(count < fit.min_samples):
        raise ValueError(
            f"window {fit.window} s holds only {int(count.min())} samples somewhere; "
            f"need at least {fit.min_samples}: lengthen HarmonicFit.window"
        )
    m = mask.astype(float)
    xw = np.where(mask, x[np.clip(index, 0, n - 1)], 0.0)  # (N, M)
    mean = xw.sum(axis=1) / count
    xw = np.where(mask, xw - mean[:, None], 0.0)  # centred: the offset column of A^T x is 0
    total = np.sum(xw**2, axis=1)  # (N,)

    omegas = np.linspace(np.pi / fit.window, np.pi / dt, fit.n_frequencies)  # (G,)
    phase = offsets[:, None] * dt * omegas[None, :]  # (M, G) = w (t_j - t_i)
    sin, cos = np.sin(phase), np.cos(phase)
    # Normal equations of x ~ c0 + a sin + b cos in every window, for every frequency at once:
    # window sums are products of the (N, M) masks/data with the (M, G) kernels.
    s1, c1 = m @ sin, m @ cos  # (N, G)
    ss, sc, cc = m @ sin**2, m @ (sin * cos), m @ cos**2  # (N, G)
    sx, cx = xw @ sin, xw @ cos  # (N, G); the offset's A^T x is 0 (x centred)
    k = count[:, None].astype(float)
    # eliminating c0 leaves the 2x2 system [[a, b], [b, d]] (a_s, b_c) = (sx, cx)  (Schur complement)
    a, b, d = ss - s1 * s1 / k, sc - s1 * c1 / k, cc - c1 * c1 / k
    det = a * d - b * b
    ok = det > 1e-12 * np.maximum(a * d, 1e-300)
    det = np.where(ok, det, 1.0)
    # SSE = x^T x - beta^T A^T x
    explained = np.where(ok, (d * sx * sx - 2.0 * b * sx * cx + a * cx * cx) / det, 0.0)  # (N, G)
    residual = (total[:, None] - explained).T  # (G, N)

    best = np.argmin(residual, axis=0)  # (N,)
    inner = np.clip(best, 1, fit.n_frequencies - 2)
    cols = np.arange(n)
    r0, r1, r2 = residual[inner - 1, cols], residual[inner, cols], residual[inner + 1, cols]
    curvature = r0 - 2.0 * r1 + r2
    # vertex of the parabola through the three grid points around the minimum
    shift = np.where(curvature > 0, 0.5 * (r0 - r2) / np.where(curvature > 0, curvature, 1.0), 0.0)
    step = omegas[1] - omegas[0]
    omega = np.where(best == inner, omegas[inner] + np.clip(shift, -1.0, 1.0) * step, omegas[best])
    rms = np.sqrt(total / count)
    return np.where(rms < fit.min_amplitude, 0.0, omega)


def reduced_frequency(t, x, V, reference_length: float, fit: HarmonicFit | None = None):
    """Reduced frequency k = w L / V of ``x`` from local harmonic fits.

    Args:
        t: times [s], shape ``(N,)``.
        x: the signal whose local harmonic motion defines the frequency, shape ``(N,)``
           (alpha for k1, phi for k2 in the paper) [rad].
        V: true airspeed [m/s], shape ``(N,)`` or scalar.
        reference_length: L [m]: cbar for the paper's k1 = w cbar / V, cbar / 2 for the usual
            k1 = w cbar / (2V), b / 2 for k2 = w b / (2V) (see the module docstring).
        fit: options of the harmonic fit.

    Returns:
        ``(N,)`` reduced frequency [-]; 0 where ``x`` does not move.
    """
    if not reference_length > 0:
        raise ValueError(f"reference_length must be positive [m], got {reference_length!r}")
    omega = local_frequency(t, x, fit)
    V = np.broadcast_to(np.asarray(V, dtype=float), omega.shape)
    if np.any(~(V > 0)):
        raise ValueError(f"V must be positive [m/s], got minimum {float(np.nanmin(V))!r}")
    # k = w L / V   (paper nomenclature: k1 = w1 cbar / V, k2 = w2 b / 2V)
    return omega * reference_length / V
