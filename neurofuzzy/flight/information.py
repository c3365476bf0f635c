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
surfaces through the moment relations) are outside (B); :func:`coherent_bound` is its
multichannel form on measured cross-spectra, for any set of recorded channels (the attitude, the
accelerometers, the surfaces) whatever their relation to the acceleration (Papoulis & Pillai
sec. 13-3, the vector Wiener filter):

    R^2_max = int s_ay(f)^H (S_yy(f) + diag(N_i + A_i(f)))^-1 s_ay(f) df / int S_a(f) df    (C)

with ``s_ay`` the cross-spectra of the acceleration with the channels' true signals and
``S_yy`` their cross-spectral matrix; a channel counts only below its Nyquist frequency. On a
single channel that records the acceleration's double integral, (C) is (B). Estimated from one
record of ``K`` Welch segments, (C) is biased up: a coherence estimate from ``K`` segments of
an independent signal is about ``1 / K`` per channel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

__all__ = ["RecordedChannel", "AccelerationBound", "acceleration_bound", "acceleration_psd",
           "acceleration_psd_from_record", "cross_spectra", "coherent_bound", "local_fit_acceleration_std"]


def _require_number(where: str, value, *, minimum: float, strict: bool = False, unit: str = "") -> None:
    """Raise ``ValueError`` naming ``where`` unless ``value`` is a finite number above ``minimum``."""
    ok = (isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
          and math.isfinite(value) and (value > minimum if strict else value >= minimum))
    if not ok:
        relation = ">" if strict else ">="
        raise ValueError(f"{where} must be a finite number {relation} {minimum:g}{f' [{unit}]' if unit else ''}, "
                         f"got {value!r}")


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
        _require_number("RecordedChannel.rate_hz", self.rate_hz, minimum=0.0, strict=True, unit="Hz")
        if self.lsb is not None:
            _require_number("RecordedChannel.lsb", self.lsb, minimum=0.0, strict=True, unit="SI, or None")
        _require_number("RecordedChannel.noise", self.noise, minimum=0.0, unit="SI")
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
    _require_number(f"{where}: segment_s", segment_s, minimum=0.0, strict=True, unit="s")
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
    _require_number("acceleration_psd: rate_hz", rate_hz, minimum=0.0, strict=True, unit="Hz")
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
    record aliased into its band as signal, so the bound on this spectrum is meant as an upper
    one: the acceleration hidden under the floor would add to the denominator of (B), with little
    gain. It is so only roughly: on the natural flights (``bench/acceleration_bound.py``, 48-131 s
    records) it is above the truth's bound on 21 / 22 / 24 of 24 flights in roll / pitch / yaw,
    by a median 0.05 / 0.23 / 0.24.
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
    _require_number("acceleration_psd_from_record: detection", detection, minimum=0.0)
    f, s_y = _welch(values, channel.rate_hz, segment_s, "acceleration_psd_from_record")
    per_segment = int(round(segment_s * channel.rate_hz))
    segments = (len(values) - per_segment) // (per_segment // 2) + 1  # half-overlapping
    floor = channel.noise_density
    detected = s_y > floor * (1.0 + detection / math.sqrt(segments))
    # S_a = (2 pi f)^(2n) (S_y - N) where detected
    return f, np.where(detected, (2.0 * math.pi * f) ** (2 * channel.integrations) * (s_y - floor), 0.0)


def cross_spectra(acceleration, signals, rate_hz: float, *,
                  segment_s: float = 4.0) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Welch auto- and cross-spectra of a true acceleration and the true signals of channels.

    Args: ``acceleration`` ``(N,)`` and ``signals`` ``(N, m)`` uniformly sampled at ``rate_hz``
    (a simulation's truth), finite; ``segment_s`` the Welch segment [s] (short segments: many of
    them, less bias in (C)).
    Returns: ``frequency`` ``(F,)``, ``s_aa`` ``(F,)``, ``s_ay`` ``(F, m)`` (complex),
    ``s_yy`` ``(F, m, m)`` (complex, Hermitian), one-sided, for :func:`coherent_bound`.
    """
    from scipy.signal import csd

    a = np.asarray(acceleration, dtype=float)
    y = np.asarray(signals, dtype=float)
    if y.ndim != 2 or a.ndim != 1 or len(y) != len(a):
        raise ValueError(f"cross_spectra: acceleration must be (N,) and signals (N, m), "
                         f"got shapes {a.shape} and {y.shape}")
    f, s_aa = _welch(a, rate_hz, segment_s, "cross_spectra")
    for j in range(y.shape[1]):
        _welch(y[:, j], rate_hz, segment_s, f"cross_spectra: signal {j}")  # the same checks per column
    options = {"fs": rate_hz, "nperseg": int(round(segment_s * rate_hz)), "detrend": "linear"}
    m = y.shape[1]
    s_ay = np.stack([csd(y[:, j], a, **options)[1] for j in range(m)], axis=1)  # (F, m): E[Y_j^* A]
    s_yy = np.empty((len(f), m, m), dtype=complex)
    for i in range(m):
        for j in range(m):
            s_yy[:, i, j] = csd(y[:, i], y[:, j], **options)[1]  # E[Y_i^* Y_j]
    return f, s_aa, s_ay, s_yy


def coherent_bound(frequency, s_aa, s_ay, s_yy, channels: Sequence[RecordedChannel],
                   derivatives: Sequence[int] | None = None) -> float:
    """The multichannel Wiener bound (C, module docstring) on measured cross-spectra.

    Args: the outputs of :func:`cross_spectra` (``(F,)``, ``(F,)``, ``(F, m)``, ``(F, m, m)``);
    the ``m`` channels that record the signals, in the same order (their rate, LSB and noise, in
    the recorded quantity's SI unit; ``integrations`` is not used: the cross-spectra carry each
    channel's relation to the acceleration); ``derivatives`` ``(m,)``: how many times each signal
    was differentiated from what its channel records (default none). Differentiating an attitude
    twice before the Welch estimate keeps its steep spectrum from leaking into the band where the
    acceleration is; the noise and the aliases are then scaled by ``(2 pi f)^(2 d)`` (a
    differentiation changes no information, only the estimate's leakage).
    Returns: the best achievable R^2 of an acceleration estimate from the channels together.
    """
    f, s_a = _spectrum(frequency, s_aa)
    s_ay, s_yy = np.asarray(s_ay), np.asarray(s_yy)
    channels = tuple(channels)
    m = len(channels)
    if not channels or not all(isinstance(c, RecordedChannel) for c in channels):
        raise TypeError(f"coherent_bound: channels must be one or more RecordedChannel, got {channels!r}")
    if s_ay.shape != (len(f), m) or s_yy.shape != (len(f), m, m):
        raise ValueError(f"coherent_bound: s_ay must be ({len(f)}, {m}) and s_yy ({len(f)}, {m}, {m}) for "
                         f"{m} channels, got {s_ay.shape} and {s_yy.shape}")
    derivatives = (0,) * m if derivatives is None else tuple(derivatives)
    if len(derivatives) != m or not all(isinstance(d, (int, np.integer)) and d >= 0 for d in derivatives):
        raise ValueError(f"coherent_bound: derivatives must be {m} integers >= 0, got {derivatives!r}")
    s_yy = s_yy.copy()
    s_ay = s_ay.copy()
    omega = 2.0 * math.pi * f
    for i, (ch, d) in enumerate(zip(channels, derivatives)):
        # back to what the channel records: S / (2 pi f)^(2d)
        with np.errstate(divide="ignore", invalid="ignore"):
            own = np.where(omega > 0, s_yy[:, i, i].real / omega ** (2 * d), 0.0)
        folds = int(math.ceil(f[-1] / ch.rate_hz)) + 1
        # N_i + A_i(f) on the diagonal, A_i the channel's own content folded into its band
        aliased = sum(np.interp(k * ch.rate_hz - f, f, own, left=0.0, right=0.0)
                      + np.interp(k * ch.rate_hz + f, f, own, left=0.0, right=0.0) for k in range(1, folds + 1))
        s_yy[:, i, i] += (ch.noise_density + aliased) * omega ** (2 * d)
        # above its Nyquist frequency the channel holds nothing: uncoupled, unit variance
        above = f > ch.nyquist_hz
        s_yy[above, i, :] = 0.0
        s_yy[above, :, i] = 0.0
        s_yy[above, i, i] = 1.0
        s_ay[above, i] = 0.0
    # recovered density s_ay^H S_yy^-1 s_ay, (F,); a pseudo-inverse where S_yy is singular (at f = 0
    # a differentiated channel has no noise left)
    solved = np.einsum("fij,fj->fi", np.linalg.pinv(s_yy, hermitian=True), s_ay)  # (F, m)
    recovered = np.einsum("fi,fi->f", s_ay.conj(), solved).real
    return float(np.trapezoid(np.clip(recovered, 0.0, s_a), f) / np.trapezoid(s_a, f))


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
    _require_number("local_fit_acceleration_std: window_s", window_s, minimum=0.0, strict=True, unit="s")
    count = int(math.floor(window_s * channel.rate_hz + 1e-9)) + 1
    if count < n + 1:
        raise ValueError(f"local_fit_acceleration_std: a {window_s:g}-s window at {channel.rate_hz:g} Hz holds "
                         f"{count} samples; a degree-{n} fit needs at least {n + 1}")
    t = (np.arange(count) - 0.5 * (count - 1)) / channel.rate_hz  # (M,)
    x = np.vander(t, n + 1, increasing=True)  # (M, n + 1)
    # var(n! c_n) = sigma^2 (n!)^2 [(X^T X)^-1]_nn
    return math.factorial(n) * math.sqrt(channel.variance * np.linalg.inv(x.T @ x)[n, n])
