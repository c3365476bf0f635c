"""Thrust between spool samples from the axial force equation (neurofuzzy.flight.axial_thrust)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import PchipInterpolator

from neurofuzzy.flight.axial_thrust import AxialThrust, axial_regressors, smooth_thrust

RATED = 170e3  # N, two engines


def _flight(seed=0, duration=120.0, rate=4.0):
    """A known split: thrust a sum of slow swings (an autothrottle), Cx exactly linear in the
    regressors with gust-driven alpha; samples of the thrust in pairs every 4 s (0.5 s apart)."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration, 1.0 / rate)
    thrust = 60e3 + 8e3 * np.sin(2 * np.pi * t / 23.0) + 5e3 * np.sin(2 * np.pi * t / 9.0 + 1.0)
    alpha = np.radians(4.0 + 1.5 * np.sin(2 * np.pi * t / 3.1) + 0.8 * rng.standard_normal(t.size).cumsum() / 20)
    de = np.radians(-2.0 + 1.0 * np.sin(2 * np.pi * t / 5.3))
    q_hat = 0.002 * np.sin(2 * np.pi * t / 4.2)
    phi = axial_regressors(alpha, de, q_hat)
    c = np.array([-0.08, 0.35, 1.2, 0.01, 0.3])
    qbar_s = 330e3 * (1.0 + 0.05 * np.sin(2 * np.pi * t / 40.0))
    force = thrust + qbar_s * (phi @ c) + 0.001 * qbar_s * rng.standard_normal(t.size)
    sample_times = np.sort(np.concatenate([np.arange(0.0, duration, 4.0), np.arange(0.5, duration, 4.0)]))
    samples = np.interp(sample_times, t, thrust)
    return t, thrust, phi, qbar_s, force, sample_times, samples


def _rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def test_axial_force_recovers_the_thrust_between_samples():
    t, thrust, phi, qbar_s, force, ts, samples = _flight()
    use = np.ones(t.size, bool)
    smoothed, std = smooth_thrust(t, ts, samples, force, qbar_s, phi, use, RATED)
    interpolated = PchipInterpolator(ts, samples, extrapolate=True)(t)
    inner = (t > 8.0) & (t < t[-1] - 8.0)
    assert _rms((interpolated - thrust)[inner]) > 1.0e3  # the 9-s swing between 4-s samples
    assert _rms((smoothed - thrust)[inner]) < 0.3 * _rms((interpolated - thrust)[inner])
    assert np.all(std > 0) and np.all(std < 0.05 * RATED)
    # the 1-sigma covers the error
    assert np.mean(np.abs(smoothed - thrust)[inner] < 2.0 * std[inner]) > 0.8


def test_without_axial_rows_the_samples_alone_decide():
    t, thrust, phi, qbar_s, force, ts, samples = _flight()
    none = np.zeros(t.size, bool)
    smoothed, std = smooth_thrust(t, ts, samples, force, qbar_s, phi, none, RATED)
    at_samples = np.searchsorted(t, ts)
    ok = at_samples < t.size
    np.testing.assert_allclose(smoothed[at_samples[ok]], samples[ok], atol=3.0 * AxialThrust().sample_std * RATED)
    # between samples the uncertainty grows: largest in the 3.5-s gaps, smallest at the samples
    assert std[at_samples[ok]].mean() < std.mean()
    # rows whose force is NaN are not measurements (same answer as use=False there)
    nan_force = np.full(t.size, np.nan)
    again, _ = smooth_thrust(t, ts, samples, nan_force, qbar_s, phi, np.ones(t.size, bool), RATED)
    np.testing.assert_allclose(again, smoothed)


def test_samples_outside_the_rows_and_bad_input():
    t, thrust, phi, qbar_s, force, ts, samples = _flight()
    use = np.ones(t.size, bool)
    with pytest.raises(ValueError, match="at least two finite spool samples"):
        smooth_thrust(t, ts + 1000.0, samples, force, qbar_s, phi, use, RATED)
    with pytest.raises(ValueError, match=r"shape \(480,\)"):
        smooth_thrust(t, ts, samples, force[:-1], qbar_s, phi, use, RATED)
    for bad in (0.0, -1.0, float("nan"), True):
        with pytest.raises(ValueError, match="AxialThrust.model_std"):
            AxialThrust(model_std=bad)
