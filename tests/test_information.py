"""The Wiener bound of an angular acceleration from a sampled, quantised, noisy record
(neurofuzzy.flight.information), on spectra whose bound is known in closed form and on a
simulated record with its optimal estimator built by hand."""

import math

import numpy as np
import pytest

from neurofuzzy.flight.information import (
    RecordedChannel,
    acceleration_bound,
    acceleration_psd,
    acceleration_psd_from_record,
    coherent_bound,
    cross_spectra,
    local_fit_acceleration_std,
)

DEG = math.pi / 180.0
GRID = np.linspace(0.0, 40.0, 40001)  # Hz, 1 mHz steps


def _band(f, low, high, attitude_density, integrations=2):
    """An acceleration spectrum whose integral (n = integrations) has the flat density
    ``attitude_density`` on [low, high] and nothing elsewhere: S_a = c (2 pi f)^(2n)."""
    return np.where((f >= low) & (f <= high), attitude_density * (2 * math.pi * f) ** (2 * integrations), 0.0)


@pytest.mark.parametrize("integrations", [2, 1])
def test_flat_band_below_nyquist_gives_snr_over_one_plus_snr(integrations):
    channel = RecordedChannel(rate_hz=4.0, lsb=0.35 * DEG, noise=0.05 * DEG, integrations=integrations)
    c = 3.0 * channel.noise_density  # SNR 3 on the whole band
    bound = acceleration_bound(GRID, _band(GRID, 0.2, 1.5, c, integrations), [channel])
    assert bound.r2_max == pytest.approx(3.0 / 4.0, rel=1e-9)
    assert bound.lost_above_nyquist == 0.0


def test_noise_density_is_lsb_squared_over_12_plus_noise_squared_spread_over_nyquist():
    channel = RecordedChannel(rate_hz=4.0, lsb=0.35, noise=0.05)
    assert channel.variance == pytest.approx(0.35 ** 2 / 12 + 0.05 ** 2)
    assert channel.noise_density == pytest.approx(2 * channel.variance / 4.0)


def test_two_channels_add_their_snr():
    attitude = RecordedChannel(rate_hz=4.0, noise=0.1 * DEG)
    gyro = RecordedChannel(rate_hz=8.0, noise=0.05 * DEG, integrations=1)
    f0, c = 0.8, 2.0 * attitude.noise_density  # a narrow band around f0 with attitude SNR 2
    s_a = _band(GRID, f0 - 0.005, f0 + 0.005, c)
    snr_gyro = c * (2 * math.pi * f0) ** 2 / gyro.noise_density  # the rate's density at f0 over its floor
    expected = (2.0 + snr_gyro) / (1.0 + 2.0 + snr_gyro)
    assert acceleration_bound(GRID, s_a, [attitude, gyro]).r2_max == pytest.approx(expected, rel=2e-3)
    assert acceleration_bound(GRID, s_a, [attitude]).r2_max == pytest.approx(2.0 / 3.0, rel=2e-3)


def test_signal_entirely_above_nyquist_gives_zero():
    channel = RecordedChannel(rate_hz=4.0, lsb=0.35 * DEG)
    bound = acceleration_bound(GRID, _band(GRID, 2.5, 6.0, 1e-6), [channel])
    assert bound.r2_max == 0.0
    assert bound.lost_above_nyquist == pytest.approx(1.0)


def test_content_above_nyquist_is_lost_and_its_alias_is_noise_in_the_band():
    # attitude density c on [0.5, 1.5] Hz and the same on [2.5, 3.5] Hz, which a 4-Hz record
    # folds onto [0.5, 1.5]: in the band SNR = c / (c + N), and the upper band's acceleration is lost
    channel = RecordedChannel(rate_hz=4.0, noise=0.1 * DEG)
    c = channel.noise_density
    s_a = _band(GRID, 0.5, 1.5, c) + _band(GRID, 2.5, 3.5, c)
    snr = c / (c + channel.noise_density)
    low, high = (1.5 ** 5 - 0.5 ** 5), (3.5 ** 5 - 2.5 ** 5)  # int f^4 df over each band, times 5
    expected = snr / (1 + snr) * low / (low + high)
    bound = acceleration_bound(GRID, s_a, [channel])
    assert bound.r2_max == pytest.approx(expected, rel=2e-3)
    assert bound.lost_above_nyquist == pytest.approx(high / (low + high), rel=2e-3)


def _aircraft_like(f):
    """A pitch-acceleration spectrum: an attitude response rolling off as f^-6 above 0.4 Hz."""
    return (2 * math.pi * f) ** 4 * (0.3 * DEG) ** 2 / (1 + (f / 0.4) ** 6)


def test_bound_falls_as_the_lsb_grows_and_as_the_rate_falls():
    s_a = _aircraft_like(GRID)
    by_lsb = [acceleration_bound(GRID, s_a, [RecordedChannel(4.0, lsb=lsb * DEG, noise=0.02 * DEG)]).r2_max
              for lsb in (0.02, 0.09, 0.18, 0.35, 0.7, 1.4)]
    by_rate = [acceleration_bound(GRID, s_a, [RecordedChannel(rate, lsb=0.35 * DEG, noise=0.05 * DEG)]).r2_max
               for rate in (32.0, 16.0, 8.0, 4.0, 2.0, 1.0)]
    assert all(a > b for a, b in zip(by_lsb, by_lsb[1:])), by_lsb
    assert all(a > b for a, b in zip(by_rate, by_rate[1:])), by_rate
    assert 0.0 < by_lsb[-1] < by_lsb[0] < 1.0


def _simulated_record(seed=0, seconds=512.0, fine_hz=64.0, rate_hz=4.0, noise=0.1 * DEG):
    """A Gaussian pitch acceleration with spectrum :func:`_aircraft_like` band-limited to below
    the record's Nyquist, on a fine grid; its attitude sampled at ``rate_hz`` with white noise."""
    rng = np.random.default_rng(seed)
    n = int(seconds * fine_hz)
    f = np.fft.rfftfreq(n, 1.0 / fine_hz)
    s_a = np.where((f > 0.02) & (f < 0.45 * rate_hz), _aircraft_like(f), 0.0)
    # one-sided S(f): E|X_k|^2 = S fs n / 2 makes var(x) = int S df
    spectrum = np.sqrt(s_a * fine_hz * n / 2) * (rng.standard_normal(len(f)) + 1j * rng.standard_normal(len(f))) / math.sqrt(2)
    a = np.fft.irfft(spectrum, n)  # (n,)
    with np.errstate(divide="ignore", invalid="ignore"):
        theta = np.fft.irfft(np.where(f > 0, -spectrum / (2 * math.pi * f) ** 2, 0.0), n)  # theta'' = a
    step = int(fine_hz / rate_hz)
    y = theta[::step] + noise * rng.standard_normal(n // step)  # (n / step,)
    return f, s_a, a, y, step


def test_a_hand_built_wiener_estimator_reaches_the_bound_and_the_estimated_spectra_find_it():
    channel = RecordedChannel(rate_hz=4.0, noise=0.1 * DEG)
    f, s_a, a, y, step = _simulated_record()
    bound = acceleration_bound(f, s_a, [channel]).r2_max
    assert 0.3 < bound < 0.9  # a case where noise matters
    # the optimal estimate of a at the samples: A = -(2 pi f)^2 S_theta / (S_theta + N) Y
    g = np.fft.rfftfreq(len(y), 1.0 / channel.rate_hz)
    s_theta = np.interp(g, f, s_a) / np.where(g > 0, (2 * math.pi * g) ** 4, np.inf)
    estimate = np.fft.irfft(-(2 * math.pi * g) ** 2 * s_theta / (s_theta + channel.noise_density) * np.fft.rfft(y), len(y))
    truth = a[::step]
    achieved = 1 - np.sum((estimate - truth) ** 2) / np.sum((truth - truth.mean()) ** 2)
    assert achieved == pytest.approx(bound, abs=0.02)
    # the same bound from the truth's Welch spectrum and from the record alone
    from_truth = acceleration_bound(*acceleration_psd(a, 64.0, segment_s=32.0), [channel]).r2_max
    from_record = acceleration_bound(*acceleration_psd_from_record(y, channel, segment_s=32.0), [channel]).r2_max
    assert from_truth == pytest.approx(bound, abs=0.03)
    # the record alone cannot see the acceleration under its floor: an upper bound, never far below
    assert bound - 0.02 < from_record < 1.0
    assert from_record > acceleration_bound(*acceleration_psd_from_record(y, channel, segment_s=32.0, detection=0.0),
                                            [channel]).r2_max


def test_multichannel_bound_on_the_attitude_alone_is_the_single_channel_bound_and_noise_channels_add_nothing():
    channel = RecordedChannel(rate_hz=4.0, noise=0.1 * DEG)
    f, s_a, a, _, _ = _simulated_record()
    single = acceleration_bound(f, s_a, [channel]).r2_max
    # the attitude's second derivative on the fine grid is the acceleration itself
    spectra = cross_spectra(a, a[:, None], 64.0, segment_s=16.0)
    assert coherent_bound(*spectra, [channel], derivatives=[2]) == pytest.approx(single, abs=0.03)
    # an independent channel: the bound rises only by the estimate's bias (about 1 / segments)
    other = np.random.default_rng(5).standard_normal(len(a))
    both = coherent_bound(*cross_spectra(a, np.stack([a, other], axis=1), 64.0, segment_s=16.0),
                          [channel, RecordedChannel(4.0, noise=0.01)], derivatives=[2, 0])
    assert 0.0 <= both - coherent_bound(*spectra, [channel], derivatives=[2]) < 0.03
    # a second attitude channel with its own noise: SNRs add, the bound rises
    assert coherent_bound(*cross_spectra(a, np.stack([a, a], axis=1), 64.0, segment_s=16.0),
                          [channel, channel], derivatives=[2, 2]) > single + 0.05


def test_multichannel_bound_rejects_bad_shapes():
    f, s_aa, s_ay, s_yy = cross_spectra(np.random.default_rng(0).standard_normal(1000), np.ones((1000, 1)).cumsum(0), 10.0)
    with pytest.raises(ValueError, match="s_ay must be"):
        coherent_bound(f, s_aa, s_ay, s_yy, [RecordedChannel(4.0), RecordedChannel(4.0)])
    with pytest.raises(ValueError, match="derivatives must be"):
        coherent_bound(f, s_aa, s_ay, s_yy, [RecordedChannel(4.0)], derivatives=[-1])
    with pytest.raises(ValueError, match="signals"):
        cross_spectra(np.zeros(1000), np.zeros(1000), 10.0)


def test_local_fit_cramer_rao_is_the_three_and_two_point_difference():
    attitude = RecordedChannel(rate_hz=4.0, lsb=0.35 * DEG, noise=0.05 * DEG)
    # 3 samples: theta'' = (y_1 - 2 y_0 + y_-1) / h^2, variance 6 sigma^2 / h^4
    assert local_fit_acceleration_std(attitude, 0.5) == pytest.approx(math.sqrt(6 * attitude.variance) * 4.0 ** 2)
    gyro = RecordedChannel(rate_hz=8.0, noise=0.05 * DEG, integrations=1)
    # 2 samples: q' = (y_1 - y_0) / h, variance 2 sigma^2 / h^2
    assert local_fit_acceleration_std(gyro, 0.125) == pytest.approx(math.sqrt(2 * gyro.variance) * 8.0)
    stds = [local_fit_acceleration_std(attitude, w) for w in (0.5, 1.0, 2.0, 4.0)]
    assert all(a > b for a, b in zip(stds, stds[1:]))


@pytest.mark.parametrize("kwargs, match", [
    ({"rate_hz": 0.0}, "rate_hz"), ({"rate_hz": 4.0, "lsb": -0.1}, "lsb"),
    ({"rate_hz": 4.0, "noise": float("nan")}, "noise"), ({"rate_hz": 4.0, "integrations": 3}, "integrations"),
])
def test_bad_channel_is_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        RecordedChannel(**kwargs)


def test_bad_spectra_and_series_are_named():
    channel = RecordedChannel(4.0, noise=0.001)
    f = np.linspace(0.0, 10.0, 101)
    with pytest.raises(ValueError, match="psd must be >= 0"):
        acceleration_bound(f, -np.ones_like(f), [channel])
    with pytest.raises(ValueError, match="strictly increasing"):
        acceleration_bound(f[::-1], np.ones_like(f), [channel])
    with pytest.raises(ValueError, match="same length"):
        acceleration_bound(f, np.ones(5), [channel])
    with pytest.raises(ValueError, match="integrates to 0"):
        acceleration_bound(f, np.zeros_like(f), [channel])
    with pytest.raises(TypeError, match="RecordedChannel"):
        acceleration_bound(f, np.ones_like(f), [])
    y = np.zeros(400)
    y[7] = np.nan
    with pytest.raises(ValueError, match="1 of 400 are NaN"):
        acceleration_psd_from_record(y, channel)
    with pytest.raises(ValueError, match="Welch segment"):
        acceleration_psd(np.zeros(100), 4.0, segment_s=60.0)
    with pytest.raises(ValueError, match="detection"):
        acceleration_psd_from_record(np.zeros(400), channel, detection=-1.0)
    with pytest.raises(ValueError, match="needs at least 3"):
        local_fit_acceleration_std(channel, 0.25)
