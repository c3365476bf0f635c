"""How much of an angular acceleration a record can hold: the Wiener bound.

A flight data recorder without rate gyros holds the angular accelerations ``p_dot, q_dot, r_dot``
only through the attitudes, sampled at a few hertz and quantised. Any linear estimator of the
acceleration ``a(t)`` from such a channel (a smoothing spline differentiated twice, a Kalman
smoother with a kinematic model, ...) is bounded by the non-causal Wiener filter of a stationary
process (Wiener 1949; Papoulis & Pillai, *Probability, Random Variables and Stochastic
Processes*, 4th ed., sec. 13-3; Van Trees, *Detection, Estimation and Modulation Theory* I,
sec. 6.2). With ``S_a(f)`` the one-sided power spectral density of the acceleration [(rad/s^2)^2/Hz],
a channel that records its ``n``-fold integral (``n = 2`` an attitude, ``n = 1`` a rate gyro)
sees the signal

    S_c(f) = S_a(f) / (2 pi f)^(2n)

at ``f`` below its Nyquist frequency ``f_N = rate / 2``, plus the white noise of the recorder
(LSB quantisation as uniform noise, Widrow & Kollar, *Quantization Noise*, 2008, ch. 4)

    sigma^2 = LSB^2 / 12 + noise^2,    N = 2 sigma^2 / rate        (one-sided density)

and the channel's own content above ``f_N``, folded into the band (aliasing) where it is
indistinguishable from the signal at ``f``:

    A(f) = sum_{k >= 1} S_c(k rate - f) + S_c(k rate + f)

The estimator is restricted to the channel's band (a reconstruction from samples that knows
nothing about where their content came from); the acceleration's content above ``f_N`` is lost.
Per frequency the signal-to-noise ratio and the fraction of the acceleration the estimate
recovers are, for independent channels i (information adds, Van Trees sec. 6.2.3),

    SNR(f) = sum_i S_c,i(f) / (A_i(f) + N_i)     (0 above channel i's f_N)
    W(f)   = SNR(f) / (1 + SNR(f))                                        (Wiener gain)

and the best achievable R^2 of the estimate against the true acceleration (time-averaged,
infinitely long stationary record) is

    R^2_max = int S_a(f) W(f) df / int S_a(f) df                                      (B)

The error left is ``int S_a (1 - W) df``: for a Gaussian process this is also the Bayesian
(Van Trees) Cramer-Rao bound of the acceleration, so no estimator, linear or not, does better on
a Gaussian process with these channels. The deterministic Cramer-Rao bound (no prior on the
signal) is different: for the ``n``-th derivative of a degree-``n`` polynomial fitted by least
squares to a window of samples it is :func:`local_fit_acceleration_std`, the white-noise part of
what a local fit gets wrong, without its bias from the signal's higher terms; it shows how the
noise floor scales with the window, rate and LSB, and the Wiener bound is that trade-off made
optimally.

Two ways to get ``S_a``: :func:`acceleration_psd` from a true acceleration series (a simulation's
truth: the bench), and :func:`acceleration_psd_from_record` from the recorded attitude alone (its
Welch spectrum minus the known noise floor, times ``(2 pi f)^(2n)``), which an investigator can
compute on an FDR file. The record's spectrum holds nothing above ``f_N``: its aliased content is
already folded in and counted as signal, so the record-only bound is optimistic about aliasing.

Limits: stationarity (an approach is not; the bound is for the spectrum averaged over the
record); quantisation as white noise, which holds when the signal moves by an LSB or more between
samples (a pitch attitude moving 0.04 deg per 4-Hz sample under a 0.35-deg LSB has its
quantisation error concentrated below 1 Hz, not white); channel noises independent; aliased
content treated as noise independent of the other channels; time skews between the channel and
the truth not counted (a skew ``d`` unknown to the estimator multiplies ``W`` by
``2 cos(2 pi f d) - 1``). Other channels a filter fuses through a model (accelerometers, control
surfaces through the moment relations) are outside the bound unless given as channels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

__all__ = ["RecordedChannel", "AccelerationBound", "acceleration_bound", "acceleration_psd",
           "acceleration_psd_from_record", "local_fit_acceleration_std"]


@dataclass(frozen=True)
class RecordedChannel:
    """A recorded channel that holds an angular acceleration integrated ``integrations`` times.

    Attributes:
        rate_hz: samples per second (uniform).
        lsb: quantisation step in SI (rad for an attitude, rad/s for a rate gyro) or ``None``.
        noise: standard deviation of the white noise in SI, besides the quantisation.
        integrations: 2 for an attitude (phi, theta, psi), 1 for a rate gyro (p, q, r).
    """

    rate_hz: float
    lsb: float | None = None
    noise: float = 0.0
    integrations: int = 2

    def __post_init__(self):
        if isinstance(self.rate_hz, bool) or not (isinstance(self.rate_hz, (int, float)) and self.rate_hz > 0
                                                   and math.isfinite(self.rate_hz)):
            raise ValueError(f"RecordedChannel.rate_hz must be a finite number > 0 [Hz], got {self.rate_hz!r}")
        if self.lsb is not None and not (isinstance(self.lsb, (int, float)) and self.lsb > 0 and math.isfinite(self.lsb)):
            raise ValueError(f"RecordedChannel.lsb must be a finite number > 0 (SI) or None, got {self.lsb!r}")
        if not (isinstance(self.noise, (int, float)) and self.noise >= 0 and math.isfinite(self.noise)):
            raise ValueError(f"RecordedChannel.noise must be a finite number >= 0 (SI), got {self.noise!r}")
        if self.integrations not in (1, 2):
            raise ValueError(f"RecordedChannel.integrations must be 1 (a rate gyro) or 2 (an attitude), "
                             f"got {self.integrations!r}")

    @property
    def variance(self) -> float:
        """White-noise variance of a sample: ``LSB^2 / 12 + noise^2`` (SI squared)."""
        return (self.lsb ** 2 / 12.0 if self.lsb is not None else 0.0) + self.noise ** 2

    @property
    def noise_density(self) -> float:
        """One-sided noise density of the recorded quantity, ``N = 2 sigma^2 / rate`` (SI^2/Hz)."""
        return 2.0 * self.variance / self.rate_hz

    @property
    def nyquist_hz(self) -> float:
        return 0.5 * self.rate_hz


@dataclass(frozen=True)
class AccelerationBound:
    """The Wiener bound (B) on one spectrum.

    Attributes:
        r2_max: best achievable R^2 of an acceleration estimate, ``int S_a W / int S_a``.
        lost_above_nyquist: share of the acceleration's variance above the fastest channel's
            Nyquist frequency (content no estimate in the channels' band can hold).
        frequency: ``(F,)`` [Hz]; ``gain``: ``(F,)`` the Wiener gain ``W(f)`` in [0, 1].
    """

    r2_max: float
    lost_above_nyquist: float
    frequency: np.ndarray
    gain: np.ndarray


def _spectrum(frequency, psd) -> tuple[np.ndarray, np.ndarray]:
    f = np.asarray(frequency, dtype=float)
    s = np.asarray(psd, dtype=float)
    if f.ndim != 1 or s.shape != f.shape or len(f) < 2:
        raise ValueError(f"acceleration_bound: frequency and psd must be 1-D arrays of the same length >= 2, "
                         f"got shapes {f.shape} and {s.shape}")
    if not (np.isfinite(f).all() and np.isfinite(s).all()):
        raise ValueError("acceleration_bound: frequency and psd must be finite (no NaN or inf)")
    if f[0] < 0 or (np.diff(f) <= 0).any():
        raise ValueError(f"acceleration_bound: frequency must be >= 0 and strictly increasing [Hz], "
                         f"got {f[0]:g} .. {f[-1]:g}")
    if (s < 0).any():
        raise ValueError(f"acceleration_bound: psd must be >= 0, got a minimum of {s.min():g}")
    if not np.trapezoid(s, f) > 0:
        raise ValueError("acceleration_bound: the acceleration psd integrates to 0: no signal to bound")
    return f, s


def acceleration_bound(frequency, psd, channels: Sequence[RecordedChannel]) -> AccelerationBound:
    """The Wiener bound (B, module docstring) of an acceleration with spectrum ``psd`` recorded
    through ``channels``.

    Args:
        frequency: ``(F,)`` one-sided frequency grid [Hz], from 0 or above, strictly increasing;
            it should reach well above the channels' Nyquist frequencies (their aliases are
            read on it; content beyond its end counts as none).
        psd: ``(F,)`` one-sided power spectral density of the acceleration [(rad/s^2)^2/Hz].
        channels: one or more :class:`RecordedChannel` recording it.

    Returns: :class:`AccelerationBound`.
    """
    f, s_a = _spectrum(frequency, psd)
    channels = tuple(channels)
    if not channels or not all(isinstance(c, RecordedChannel) for c in channels):
        raise TypeError(f"acceleration_bound: channels must be one or more RecordedChannel, got {channels!r}")
    omega = 2.0 * math.pi * f
    snr = np.zeros_like(f)
    for ch in channels:
        # S_c(f) = S_a(f) / (2 pi f)^(2n); the record's content at f = 0 is unbounded (SNR inf)
        with np.errstate(divide="ignore", invalid="ignore"):
            s_c = np.where(omega > 0, s_a / omega ** (2 * ch.integrations), 0.0)
        band = f <= ch.nyquist_hz
        # A(f) = sum_k S_c(k rate - f) + S_c(k rate + f), read on the grid (0 beyond its end)
        folds = int(math.ceil(f[-1] / ch.rate_hz)) + 1
        aliased = sum(np.interp(k * ch.rate_hz - f[band], f, s_c, left=0.0, right=0.0)
                      + np.interp(k * ch.rate_hz + f[band], f, s_c, left=0.0, right=0.0)
                      for k in range(1, folds + 1))
        floor = aliased + ch.noise_density
        with np.errstate(divide="ignore", invalid="ignore"):
            # SNR_i(f) = S_c,i(f) / (A_i(f) + N_i)
            ratio = s_c[band] / floor
        # inf where nothing competes with the signal, and at f = 0
        ratio[(floor == 0) | (omega[band] == 0)] = np.inf
        snr[band] += ratio
    # W = SNR / (1 + SNR) = 1 - 1 / (1 + SNR)
    gain = 1.0 - 1.0 / (1.0 + snr)
    total = np.trapezoid(s_a, f)
    fastest = max(ch.nyquist_hz for ch in channels)
    above = f >= fastest
    lost = float(np.trapezoid(s_a[above], f[above]) / total) if above.sum() > 1 else 0.0
    return AccelerationBound(float(np.trapezoid(s_a * gain, f) / total), lost, f, gain)


def _welch(values, rate_hz: float, segment_s: float, where: str) -> tuple[np.ndarray, np.ndarray]:
    from scipy.signal import welch

    x = np.asarray(values, dtype=float)
    if x.ndim != 1:
        raise ValueError(f"{where}: values must be a 1-D series, got shape {x.shape}")
    if not np.isfinite(x).all():
        raise ValueError(f"{where}: values must be finite; {int((~np.isfinite(x)).sum())} of {len(x)} are "
                         f"NaN or inf (give one uniformly sampled stretch without gaps)")
    if not (segment_s > 0 and math.isfinite(segment_s)):
        raise ValueError(f"{where}: segment_s must be a finite number > 0 [s], got {segment_s!r}")
    per_segment = int(round(segment_s * rate_hz))
    if per_segment < 8 or len(x) < per_segment:
        raise ValueError(f"{where}: a {segment_s:g}-s Welch segment at {rate_hz:g} Hz is {per_segment} samples; "
                         f"need at least 8 and at most the series' {len(x)}")
    # one-sided density, Hann windows overlapping by half, a straight line removed from each
    return welch(x, fs=rate_hz, nperseg=per_segment, detrend="linear")


def acceleration_psd(values, rate_hz: float, *, segment_s: float = 16.0) -> tuple[np.ndarray, np.ndarray]:
    """Welch spectrum of a true acceleration series (a simulation's ``q_dot``, ...).

    Args: ``values`` ``(N,)`` uniformly sampled at ``rate_hz`` [Hz], finite; ``segment_s`` the
    Welch segment [s] (the frequency resolution is its inverse).
    Returns: ``frequency`` ``(F,)`` [Hz] and the one-sided ``psd`` ``(F,)`` [unit^2/Hz], for
    :func:`acceleration_bound`.
    """
    if not (isinstance(rate_hz, (int, float)) and rate_hz > 0 and math.isfinite(rate_hz)):
        raise ValueError(f"acceleration_psd: rate_hz must be a finite number > 0, got {rate_hz!r}")
    return _welch(values, rate_hz, segment_s, "acceleration_psd")


def acceleration_psd_from_record(values, channel: RecordedChannel, *, segment_s: float = 16.0,
                                 detection: float = 3.0) -> tuple[np.ndarray, np.ndarray]:
    """The acceleration's spectrum from the recorded channel alone.

    ``S_a(f) = (2 pi f)^(2n) (S_y(f) - N)`` where the Welch spectrum ``S_y`` of the recorded
    samples stands out of the channel's noise floor ``N = 2 sigma^2 / rate``, 0 elsewhere, up to
    the channel's Nyquist frequency (``n = channel.integrations``). "Stands out": ``S_y > N (1 +
    detection / sqrt(K))``, ``K`` the Welch segments (a Welch estimate of white noise has a
    relative standard error of about ``1 / sqrt(K)``); without the test, the floor's
    fluctuations, weighted by ``(2 pi f)^(2n)``, would pass for acceleration near the Nyquist
    frequency. Content the record cannot tell from its noise is counted as none, and what the
    record aliased into its band as signal, so the bound on this spectrum is an upper one: the
    acceleration hidden under the floor would add to the denominator of (B), with little gain.
    On a simulated Gaussian record (tests/test_information.py: 128-512 s at 4 Hz, attitude roll-off
    f^-6 from 0.4 Hz, 0.1-deg noise) the true bound is 0.49 and this one 0.50-0.76 over seeds
    and segments of 16-32 s: an upper bound, loose where much of the acceleration is under the
    floor; with ``detection = 0`` (plain subtraction) the floor's fluctuations make it 0.24-0.40.

    Args: ``values`` ``(N,)`` the recorded channel in SI (rad, rad/s), uniformly at
    ``channel.rate_hz``, no gaps; ``segment_s`` the Welch segment [s]; ``detection`` the
    threshold in standard errors (>= 0).
    Returns: ``frequency`` ``(F,)`` [Hz] and ``psd`` ``(F,)`` [(rad/s^2)^2/Hz].
    """
    if not isinstance(channel, RecordedChannel):
        raise TypeError(f"acceleration_psd_from_record: channel must be a RecordedChannel, got {channel!r}")
    if not (isinstance(detection, (int, float)) and math.isfinite(detection) and detection >= 0):
        raise ValueError(f"acceleration_psd_from_record: detection must be a finite number >= 0, got {detection!r}")
    f, s_y = _welch(values, channel.rate_hz, segment_s, "acceleration_psd_from_record")
    per_segment = int(round(segment_s * channel.rate_hz))
    segments = (len(values) - per_segment) // (per_segment // 2) + 1  # half-overlapping
    floor = channel.noise_density
    detected = s_y > floor * (1.0 + detection / math.sqrt(segments))
    # S_a = (2 pi f)^(2n) (S_y - N) where detected
    return f, np.where(detected, (2.0 * math.pi * f) ** (2 * channel.integrations) * (s_y - floor), 0.0)


def local_fit_acceleration_std(channel: RecordedChannel, window_s: float) -> float:
    """Deterministic Cramer-Rao bound of the acceleration from a local polynomial fit.

    A polynomial of degree ``n = channel.integrations`` fitted by least squares to the samples of
    a centred window of ``window_s`` (``M = floor(window_s rate) + 1`` samples at ``t_j``) gives
    the ``n``-th derivative ``n! c_n`` with variance ``sigma^2 (n!)^2 [(X^T X)^-1]_nn``
    (``X_jk = t_j^k``): with white Gaussian noise least squares is efficient, so this is the
    Cramer-Rao bound for that signal model. Only the noise part: the bias from the signal's
    higher terms, which grows with the window, is not in it.

    Returns: the acceleration's standard deviation [rad/s^2 for SI channels].
    """
    if not isinstance(channel, RecordedChannel):
        raise TypeError(f"local_fit_acceleration_std: channel must be a RecordedChannel, got {channel!r}")
    n = channel.integrations
    if not (isinstance(window_s, (int, float)) and math.isfinite(window_s) and window_s > 0):
        raise ValueError(f"local_fit_acceleration_std: window_s must be a finite number > 0 [s], got {window_s!r}")
    count = int(math.floor(window_s * channel.rate_hz + 1e-9)) + 1
    if count < n + 1:
        raise ValueError(f"local_fit_acceleration_std: a {window_s:g}-s window at {channel.rate_hz:g} Hz holds "
                         f"{count} samples; a degree-{n} fit needs at least {n + 1}")
    t = (np.arange(count) - 0.5 * (count - 1)) / channel.rate_hz  # (M,)
    x = np.vander(t, n + 1, increasing=True)  # (M, n + 1)
    # var(n! c_n) = sigma^2 (n!)^2 [(X^T X)^-1]_nn
    return math.factorial(n) * math.sqrt(channel.variance * np.linalg.inv(x.T @ x)[n, n])
