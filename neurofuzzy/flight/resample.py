"""Resampling of one FDR channel to a uniform rate with a monotone cubic (PCHIP) spline.

The paper (section II) interpolates the recorded channels "with a monotone cubic spline method to
result in a set of data with a uniform sampling rate of 4 Hz". PCHIP (Fritsch & Carlson, SIAM J.
Numer. Anal. 17, 1980; ``scipy.interpolate.PchipInterpolator``) preserves monotonicity of the data
between samples, so it never overshoots a step the way a natural cubic spline does.

A gap (two consecutive valid samples farther apart than ``max_gap``, including a run of NaN
samples) is not bridged: the grid points strictly inside it are NaN and a ``DataWarning`` names
the gap's start and end. Grid points outside the span of the valid samples are NaN too (no
extrapolation); one within :func:`time_tolerance` of the first or last sample takes its value (times
read from a file carry the rounding of their decimal form).
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.interpolate import PchipInterpolator

from neurofuzzy.errors import DataWarning

__all__ = ["resample", "uniform_grid", "time_tolerance", "is_uniform"]

# Default gap limit: this many median sample intervals of the channel.
_GAP_INTERVALS = 2.5


def time_tolerance(times, step: float) -> float:
    """How far [s] times of a uniform grid of ``step`` [s] may stray from it and still count as on
    it: 1e-6 of the step (clock jitter a recorder does not have) plus the rounding of times of this
    magnitude written with 10 significant digits (2e-9 of the largest |t|: 2 us at 1000 s).
    Files written by an older :func:`~neurofuzzy.flight.fdr.write_fdr` (``%.10g``) hold such times."""
    t = np.asarray(times, dtype=float)
    magnitude = float(np.max(np.abs(t))) if t.size else 0.0
    return 1e-6 * abs(step) + 2e-9 * magnitude + 1e-12


def is_uniform(times) -> bool:
    """Whether ``times`` ``(N,)`` [s] (N >= 2, increasing) are a uniform grid within
    :func:`time_tolerance` of their mean step."""
    t = np.asarray(times, dtype=float)
    if t.ndim != 1 or t.size < 2:
        return False
    steps = np.diff(t)
    step = (t[-1] - t[0]) / (t.size - 1)
    return bool(step > 0 and np.all(np.abs(steps - step) <= time_tolerance(t, step)))


def uniform_grid(start: float, stop: float, rate: float) -> np.ndarray:
    """Times ``k / rate`` (integer k) with ``start <= t <= stop``, shape ``(M,)`` [s].

    Aligned to multiples of ``1 / rate`` so that grids of different channels coincide.
    """
    if not (np.isfinite(rate) and rate > 0):
        raise ValueError(f"rate must be a positive number [Hz], got {rate!r}")
    k0 = int(np.ceil(start * rate - 1e-9))
    k1 = int(np.floor(stop * rate + 1e-9))
    return np.arange(k0, k1 + 1, dtype=float) / rate


def resample(
    times,
    values,
    rate: float = 4.0,
    *,
    max_gap: float | None = None,
    start: float | None = None,
    stop: float | None = None,
    period: float | None = None,
    name: str = "values",
) -> tuple[np.ndarray, np.ndarray]:
    """PCHIP-resample one channel to a uniform grid.

    Args:
        times: sample times, shape ``(N,)`` [s], strictly increasing.
        values: samples, shape ``(N,)``; NaN marks a missing sample.
        rate: output rate [Hz].
        max_gap: longest interval [s] between valid samples that is interpolated; longer ones are
            gaps (NaN, reported). Default: 2.5 times the median sample interval of the channel.
        start, stop: span of the grid [s]; default the first and last sample time.
        period: for angles that wrap (heading: ``2 pi``), the samples are unwrapped before
            interpolation and the result is wrapped back to ``[0, period)``.
        name: channel name used in error and warning messages.

    Returns:
        ``(grid, resampled)``, both shape ``(M,)``; the grid holds the multiples of ``1 / rate``
        in ``[start, stop]``.

    Raises:
        ValueError: mismatched shapes, non-increasing or non-finite times, fewer than two valid
            samples, non-positive ``rate``/``max_gap``/``period``.
    """
    t = np.asarray(times, dtype=float)
    y = np.asarray(values, dtype=float)
    if t.ndim != 1 or y.shape != t.shape:
        raise ValueError(f"{name}: times and values must both have shape (N,), got {t.shape} and {y.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError(f"{name}: times must be finite")
    if np.any(np.diff(t) <= 0):
        i = int(np.argmax(np.diff(t) <= 0))
        raise ValueError(f"{name}: times must be strictly increasing; t[{i}]={t[i]} >= t[{i + 1}]={t[i + 1]}")
    if not (np.isfinite(rate) and rate > 0):
        raise ValueError(f"{name}: rate must be a positive number [Hz], got {rate!r}")
    if period is not None and not period > 0:
        raise ValueError(f"{name}: period must be positive, got {period!r}")
    valid = np.isfinite(y)
    if valid.sum() < 2:
        raise ValueError(f"{name}: need at least two valid (non-NaN) samples, got {int(valid.sum())}")
    tv, yv = t[valid], y[valid]
    if period is not None:
        yv = np.unwrap(yv, period=period)
    if max_gap is None:
        max_gap = _GAP_INTERVALS * float(np.median(np.diff(t)))
    elif not max_gap > 0:
        raise ValueError(f"{name}: max_gap must be positive [s], got {max_gap!r}")

    grid = uniform_grid(t[0] if start is None else start, t[-1] if stop is None else stop, rate)
    out = np.full(grid.shape, np.nan)
    # a grid point on the first or last sample within the rounding of the times counts as on it
    tol = time_tolerance(tv, float(np.median(np.diff(t))))
    inside = (grid >= tv[0] - tol) & (grid <= tv[-1] + tol)
    out[inside] = PchipInterpolator(tv, yv, extrapolate=False)(np.clip(grid[inside], tv[0], tv[-1]))

    spacing = np.diff(tv)
    for i in np.flatnonzero(spacing > max_gap):
        gap_start, gap_end = tv[i], tv[i + 1]
        out[(grid > gap_start) & (grid < gap_end)] = np.nan
        warnings.warn(
            f"{name}: gap of {gap_end - gap_start:.3g} s from t={gap_start:.3f} s to t={gap_end:.3f} s "
            f"(longer than max_gap={max_gap:.3g} s) left as NaN, not interpolated",
            DataWarning,
            stacklevel=2,
        )
    if period is not None:
        out = np.mod(out, period)
    return grid, out
