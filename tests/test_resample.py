"""PCHIP resampling: known values, monotonicity (no overshoot), gaps, angles, bad input."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from neurofuzzy.errors import DataWarning
from neurofuzzy.flight.resample import resample, uniform_grid


def test_uniform_grid_is_aligned_to_multiples_of_the_period():
    np.testing.assert_allclose(uniform_grid(0.1, 1.0, 4.0), [0.25, 0.5, 0.75, 1.0])
    with pytest.raises(ValueError, match="rate must be a positive number"):
        uniform_grid(0.0, 1.0, 0.0)


def test_samples_on_the_grid_are_reproduced_and_a_cubic_inside_is_close():
    t = np.arange(0.0, 10.01, 1.0)
    y = 0.5 * t - 0.02 * t**2
    grid, out = resample(t, y, rate=4.0)
    np.testing.assert_allclose(grid, np.arange(0.0, 10.01, 0.25))
    np.testing.assert_allclose(out[::4], y)  # the samples themselves
    exact = 0.5 * grid - 0.02 * grid**2
    assert np.max(np.abs(out - exact)) < 0.01


def test_linear_data_is_reproduced_exactly():
    t = np.array([0.0, 1.0, 2.0, 3.0])
    grid, out = resample(t, 2.0 * t + 1.0, rate=8.0)
    np.testing.assert_allclose(out, 2.0 * grid + 1.0)


def test_monotone_data_stays_monotone_and_a_step_does_not_overshoot():
    t = np.arange(0.0, 12.0, 1.0)
    step = np.where(t < 6, 0.0, 1.0)  # a cubic spline rings at such a step; PCHIP does not
    _, out = resample(t, step, rate=4.0)
    assert np.all(np.diff(out) >= -1e-12)
    assert out.min() >= 0.0 and out.max() <= 1.0
    rng = np.random.default_rng(0)
    y = np.cumsum(rng.uniform(0.0, 1.0, 50))
    _, out = resample(np.arange(50.0), y, rate=10.0)
    assert np.all(np.diff(out) >= -1e-12)


def test_a_long_gap_is_reported_and_left_as_nan():
    t = np.concatenate([np.arange(0.0, 5.0, 1.0), np.arange(12.0, 16.0, 1.0)])
    y = t.copy()
    with pytest.warns(DataWarning, match=r"gap of 8 s from t=4.000 s to t=12.000 s"):
        grid, out = resample(t, y, rate=4.0)
    inside = (grid > 4.0) & (grid < 12.0)
    assert np.isnan(out[inside]).all()
    assert np.isfinite(out[~inside]).all()
    np.testing.assert_allclose(out[grid == 4.0], 4.0)


def test_a_nan_run_is_a_gap_and_a_short_one_is_bridged():
    t = np.arange(0.0, 20.0, 1.0)
    y = np.sin(0.2 * t)
    y_short = y.copy()
    y_short[5] = np.nan  # 2-s spacing: within 2.5 median intervals
    with warnings.catch_warnings():
        warnings.simplefilter("error", DataWarning)
        _, out = resample(t, y_short, rate=4.0)
    assert np.isfinite(out).all()
    y_long = y.copy()
    y_long[5:10] = np.nan
    with pytest.warns(DataWarning, match="t=4.000 s to t=10.000 s"):
        grid, out = resample(t, y_long, rate=4.0)
    assert np.isnan(out[(grid > 4.0) & (grid < 10.0)]).all()


def test_explicit_max_gap_and_span():
    t = np.array([0.0, 1.0, 3.0, 4.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error", DataWarning)
        resample(t, t, rate=2.0, max_gap=2.5)
    with pytest.warns(DataWarning):
        resample(t, t, rate=2.0, max_gap=1.5)
    grid, out = resample(t, t, rate=1.0, start=-1.0, stop=5.0)
    np.testing.assert_allclose(grid, np.arange(-1.0, 5.01, 1.0))
    assert np.isnan(out[0]) and np.isnan(out[-1])  # no extrapolation


def test_heading_through_north_is_interpolated_the_short_way():
    t = np.array([0.0, 1.0, 2.0])
    psi = np.mod(np.array([358.0, 0.0, 2.0]) * math.pi / 180.0, 2 * math.pi)
    _, out = resample(t, psi, rate=2.0, period=2 * math.pi)
    expected = np.mod(np.array([358.0, 359.0, 0.0, 1.0, 2.0]) * math.pi / 180.0, 2 * math.pi)
    np.testing.assert_allclose(out, expected, atol=1e-9)


@pytest.mark.parametrize(
    "times, values, kwargs, message",
    [
        ([0.0, 1.0, 2.0], [1.0, 2.0], {}, "must both have shape"),
        ([0.0, 2.0, 1.0], [1.0, 2.0, 3.0], {}, r"strictly increasing; t\[1\]=2.0"),
        ([0.0, np.nan, 2.0], [1.0, 2.0, 3.0], {}, "times must be finite"),
        ([0.0, 1.0, 2.0], [np.nan, 2.0, np.nan], {}, "at least two valid"),
        ([0.0, 1.0, 2.0], [1.0, 2.0, 3.0], {"max_gap": 0.0}, "max_gap must be positive"),
        ([0.0, 1.0, 2.0], [1.0, 2.0, 3.0], {"rate": -4.0}, "rate must be a positive"),
        ([0.0, 1.0, 2.0], [1.0, 2.0, 3.0], {"period": 0.0}, "period must be positive"),
    ],
)
def test_bad_input_names_the_channel(times, values, kwargs, message):
    with pytest.raises(ValueError, match=message):
        resample(np.array(times), np.array(values), name="theta", **kwargs)
    with pytest.raises(ValueError, match="^theta"):
        resample(np.array(times), np.array(values), name="theta", **kwargs)


def test_uniformity_is_judged_relative_to_the_time_magnitude():
    from neurofuzzy.flight.resample import is_uniform, time_tolerance

    # a 4-Hz grid from 980 s past 1000 s, written with 10 significant digits: the decimal lost at
    # 1000 s makes one step 0.3 us short, more than 1e-6 of the step (the old absolute check)
    t = 980.0 + 1.0 / 120.0 + 0.125 + np.arange(160) / 4.0
    ten_digits = np.array([float(f"{x:.10g}") for x in t])
    steps = np.diff(ten_digits)
    assert np.ptp(steps) > 2.5e-7
    assert is_uniform(t) and is_uniform(ten_digits)
    assert time_tolerance(ten_digits, 0.25) == pytest.approx(1e-6 * 0.25 + 2e-9 * ten_digits.max() + 1e-12)
    jitter = ten_digits.copy()
    jitter[50] += 1e-4  # a real timing error of 0.1 ms
    assert not is_uniform(jitter)
    assert not is_uniform(t[:1]) and not is_uniform(t[::-1])


def test_a_grid_point_on_the_first_sample_within_rounding_takes_its_value():
    # samples from 999.75 s + 3e-8 s (a time read back with its decimal rounding): the grid
    # point 999.75 lies 3e-8 s before the first sample
    times = 999.75 + np.arange(10) * 0.25 + 3e-8
    values = np.arange(10.0)
    grid, out = resample(times, values, rate=4.0, start=999.75, stop=1002.0)
    assert grid[0] == 999.75 and out[0] == 0.0  # not NaN
    grid, out = resample(times, values, rate=4.0, start=999.5, stop=1002.0)
    assert np.isnan(out[0]) and out[1] == 0.0  # a quarter step before: outside, no extrapolation
