"""Screening of recorded channels for spikes and stuck stretches inside the physical range.

``read_fdr`` rejects values outside a channel's physical range and warns for a channel that is
flat over the whole record; what lies inside the range passes. Two faults remain that corrupt the
compatibility check without leaving the range: a few samples far from their neighbours (a
*spike*: a parity error, a bit flip in a high-order bit, a decoder slip) and a channel frozen at
one value for a stretch of the record (a *stuck* sensor or surface synchro). An accelerometer is an
input of the filter, not a measurement, so its spikes are never gated as innovations: a 3-sample
5-g spike of a_N integrated into the velocity moved the accelerometer bias and the smoothed wind
over the whole 163-s crosswind record (W_z error 0.80 -> 3.1 kt RMS; left out, 0.80). :func:`screen_record` finds both
faults per channel and returns a :class:`QualityReport`; the compatibility check
(:func:`neurofuzzy.flight.compat.reconstruct`) leaves the flagged samples out of its inputs and
measurements, and :func:`neurofuzzy.flight.coefficients.extract_coefficients` marks the rows they
touch (``quality_ok``).

Spikes: a Hampel filter (Hampel 1974; Pearson, "Outliers in process modeling and
identification", IEEE Trans. Control Syst. Technol. 10, 2002) on each sensor channel's own
samples. With the running median ``m_i`` and the median absolute deviation ``MAD_i`` of the
residuals ``|x_j - m_j|`` over a centred window of ``2 h + 1`` samples,

    sigma_i = 1.4826 max(MAD_i, MAD_global)      (1.4826: MAD -> standard deviation of a Gaussian)
    spike_i  <=>  |x_i - m_i| > k sigma_i  and  |x_i - m_i| > d_min(channel)

``h`` is ``window_s`` (1 s) of samples, at least 3, so a spike of up to ``h`` samples (3 at 1 Hz,
8 at 8 Hz) is outvoted by the median. ``MAD_global``, the MAD of the channel's non-zero residuals
over the whole record, keeps sigma from collapsing where a quantised channel sits on one or two
values (local MAD 0); it is left out where fewer than 5 % of the residuals are non-zero (a channel
that holds still). The threshold ``k = 8``: for Gaussian noise a residual beyond 8 sigma has a
probability of 1e-15, none in any record; turbulence is heavy-tailed, and on the valid records (the
four JSBSim scenarios, the synthetic flights of tests/test_compat.py and the A330 climb) the
largest airborne residual that also exceeded a fifth of its channel's ``d_min`` was 5.0 sigma
(airspeed in the microburst). ``d_min`` (``spike_min_deviation``) is a deviation no aircraft makes
within one sample and back: 0.2 g longitudinal and lateral, 0.5 g normal, 2.5 deg of pitch (10
deg/s and back at 4 Hz), 5 deg of roll and of drift, 3 deg of heading and vane, 10 kt of airspeed
or ground speed, 3 m/s of vertical speed, 10 m of radio and 20 m of pressure height, 2 K, Mach
0.02. It decides where the channel is quantised coarsely (its sigma is then one step, and a
single step is many sigma); the largest airborne deviation of the valid records was 0.63 of it
(drift in the crosswind scenario's gusts, 3.2 deg). The 5-g spike is 4 g from its median.
Samples within ``ground_margin_s`` of a sample on the ground are not judged for the
accelerometers (the touchdown impact is a real spike, 0.7 g above its neighbours on the calm
scenario), nor are the control surfaces, whose pilot and identification inputs (1-s pulses of a
3-2-1-1 sequence are 4 samples at 4 Hz) are as short as a fault; they are screened for stuck
stretches only.

Stuck stretches: a run of identical consecutive samples (a frozen digital word repeats exactly)
lasting at least ``stuck_min_s`` (10 s) and more than ``stuck_factor`` (8) times the channel's own
95th-percentile run length on the rest of the record, which needs ``stuck_min_runs`` (20) other
runs. A quantised channel in smooth air sits on one value for a while: of the airborne runs of
10 s or more in the valid records, the longest against its channel's 95th percentile was 5.0
times it (A330 vertical speed, 10 s at a 16-ft/min LSB; the A330 Mach held 32 s, 4.4 times);
an 8-Hz a_N stuck at 1.000 g for 100 s is 800 samples against a normal 2. A channel with fewer runs than that is judged only when it must move in flight
(:data:`ACTIVE_CHANNELS`: accelerometers, pitch attitude, airspeed, ground speed, vertical speed,
vane and elevator): one value for ``stuck_whole_s`` (30 s) airborne is stuck. The roll attitude
is not in that list: the calm scenario holds it on its zero bin for all 131 s. Ground runs are not
flagged (a parked aircraft holds every channel). Flap, stabilizer, spool speeds, temperature and
the discretes move in steps or not at all and are not judged.

Limits: a spike longer than ``h`` samples, or one smaller than ``d_min``, passes; so does a channel
stuck for less than ``stuck_min_s``, or one that still varies (a drifting sensor); the
plausibility checks (:mod:`neurofuzzy.flight.plausibility`) and the filter's innovation gating
catch some of those.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field, fields, replace

import numpy as np
from scipy.ndimage import median_filter

from neurofuzzy.errors import DataWarning
from neurofuzzy.flight.units import G0, KNOT, RAD_PER_DEG

__all__ = [
    "QualityFlag",
    "QualityOptions",
    "QualityReport",
    "screen_record",
    "ACTIVE_CHANNELS",
    "SPIKE_MIN_DEVIATION",
    "STUCK_CHANNELS",
]

KINDS = ("spike", "stuck")

# Sensor channels screened for spikes and the smallest deviation from the running median that
# counts (SI): a change the aircraft cannot make within one sample and back.
SPIKE_MIN_DEVIATION: dict[str, float] = {
    "a_x": 0.2 * G0, "a_y": 0.2 * G0, "a_N": 0.5 * G0,
    "theta": 2.5 * RAD_PER_DEG, "phi": 5.0 * RAD_PER_DEG, "psi": 3.0 * RAD_PER_DEG,
    "alpha": 3.0 * RAD_PER_DEG, "drift": 5.0 * RAD_PER_DEG,
    "V_G": 10.0 * KNOT, "V_a": 10.0 * KNOT, "V_N": 10.0 * KNOT, "V_E": 10.0 * KNOT,
    "hdot": 3.0, "h_radio": 10.0, "h_p": 20.0, "T_s": 2.0, "mach": 0.02,
}
_ACCELEROMETERS = ("a_x", "a_y", "a_N")
_WRAPPED = ("psi",)

# Channels screened for stuck runs, and those that must move in flight (judged even when the
# record holds too few runs to say what the channel's normal is).
STUCK_CHANNELS = (
    "a_x", "a_y", "a_N", "theta", "phi", "psi", "V_G", "drift", "hdot", "alpha", "V_a",
    "de", "da", "dr", "h_radio", "h_p", "mach", "V_N", "V_E",
)
ACTIVE_CHANNELS = ("a_x", "a_y", "a_N", "theta", "V_G", "hdot", "alpha", "V_a", "de")


@dataclass(frozen=True)
class QualityOptions:
    """Thresholds of :func:`screen_record` (module docstring for their choice).

    Attributes:
        spike_threshold: ``k``, robust standard deviations from the running median.
        window_s: half-width of the running median [s] (at least 3 samples).
        spike_min_deviation: per channel, the smallest deviation that counts [SI]; overrides
            :data:`SPIKE_MIN_DEVIATION` per key; a channel not in the result is not screened for
            spikes.
        ground_margin_s: accelerometer samples this close to a ground sample are not judged [s].
        stuck_min_s: shortest stuck run [s].
        stuck_factor: a stuck run is longer than this many times the channel's 95th-percentile run.
        stuck_min_runs: other runs needed to know that percentile.
        stuck_whole_s: with fewer runs, a channel of :data:`ACTIVE_CHANNELS` holding one value
            this long airborne is stuck [s].
    """

    spike_threshold: float = 8.0
    window_s: float = 1.0
    spike_min_deviation: dict[str, float] = field(default_factory=dict)
    ground_margin_s: float = 1.0
    stuck_min_s: float = 10.0
    stuck_factor: float = 8.0
    stuck_min_runs: int = 20
    stuck_whole_s: float = 30.0

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "spike_min_deviation":
                if not isinstance(value, dict):
                    raise TypeError("QualityOptions.spike_min_deviation must be a dict channel -> SI value, "
                                    f"got {value!r}")
                bad = {k: v for k, v in value.items() if not (_is_number(v) and v > 0)}
                if bad:
                    raise ValueError(f"QualityOptions.spike_min_deviation: values must be positive numbers, got {bad}")
            elif f.name == "stuck_min_runs":
                if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                    raise ValueError(f"QualityOptions.stuck_min_runs must be a positive integer, got {value!r}")
            elif not (_is_number(value) and value > 0):
                raise ValueError(f"QualityOptions.{f.name} must be a positive number, got {value!r}")

    @property
    def min_deviation(self) -> dict[str, float]:
        """:data:`SPIKE_MIN_DEVIATION` with the overrides."""
        return {**SPIKE_MIN_DEVIATION, **self.spike_min_deviation}


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


@dataclass(frozen=True)
class QualityFlag:
    """One flagged stretch of one channel.

    Attributes:
        channel: canonical channel name.
        t_start, t_end: times of its first and last flagged sample [s].
        kind: ``"spike"`` or ``"stuck"``.
        evidence: numbers behind the verdict (in ``unit``): for a spike ``samples``, ``value``
            (the sample furthest from its median), ``median``, ``sigma``, ``deviation_sigma``; for a
            stuck run ``samples``, ``value``, ``duration_s``, ``normal_run_s`` (the channel's
            95th-percentile run, NaN where it had too few runs).
        unit: the channel's SI unit.
    """

    channel: str
    t_start: float
    t_end: float
    kind: str
    evidence: dict[str, float]
    unit: str = ""

    def describe(self) -> str:
        """One line naming channel, kind, times and evidence."""
        e = self.evidence
        if self.kind == "spike":
            return (f"{self.channel}: spike of {int(e['samples'])} sample(s) at "
                    f"t={self.t_start:.3f}..{self.t_end:.3f} s, {e['value']:.4g} {self.unit} against a running "
                    f"median {e['median']:.4g} {self.unit}, "
                    f"{e['deviation_sigma']:.0f} robust sigma")
        normal = "too few other runs to compare" if math.isnan(e["normal_run_s"]) else \
            f"its normal run {e['normal_run_s']:.2f} s"
        return (f"{self.channel}: stuck at {e['value']:.6g} {self.unit} for {e['duration_s']:.1f} s "
                f"({int(e['samples'])} samples, t={self.t_start:.3f}..{self.t_end:.3f} s; {normal})")


@dataclass(frozen=True)
class QualityReport:
    """Result of :func:`screen_record`: the flagged stretches, in channel then time order.

    ``QualityReport()`` (no flags) passed to ``reconstruct``/``extract_coefficients`` turns the
    screening off.
    """

    flags: tuple[QualityFlag, ...] = ()
    options: QualityOptions = field(default_factory=QualityOptions)

    def __bool__(self) -> bool:
        return bool(self.flags)

    @property
    def channels(self) -> list[str]:
        """Channels with at least one flag."""
        return sorted({f.channel for f in self.flags})

    def flagged(self, channel: str, t: np.ndarray) -> np.ndarray:
        """Boolean ``(n,)``: the samples at times ``t`` ``(n,)`` of ``channel`` inside a flag."""
        t = np.asarray(t, dtype=float)
        out = np.zeros(t.shape, dtype=bool)
        for f in self.flags:
            if f.channel == channel:
                out |= (t >= f.t_start) & (t <= f.t_end)
        return out

    def rows_touched(self, t: np.ndarray, record) -> np.ndarray:
        """Boolean ``(N,)``: rows at times ``t`` ``(N,)`` within one sample period of ``record``'s
        channel (its interpolation support) of a flagged stretch of any channel."""
        t = np.asarray(t, dtype=float)
        out = np.zeros(t.shape, dtype=bool)
        for f in self.flags:
            pad = 1.0 / record[f.channel].rate_hz if f.channel in record else 0.0
            out |= (t >= f.t_start - pad) & (t <= f.t_end + pad)
        return out

    def cleaned(self, record):
        """A copy of ``record`` with the flagged samples set to NaN (the compatibility check uses
        only finite samples). A channel left with fewer than 2 finite samples is dropped unless the
        filter cannot run without it."""
        from neurofuzzy.flight.compat import MANDATORY
        from neurofuzzy.flight.fdr import Channel, FDRRecord

        if not self.flags:
            return record
        channels = dict(record.channels)
        for name in self.channels:
            if name not in channels:
                continue
            ch = channels[name]
            values = np.where(self.flagged(name, ch.t), np.nan, np.asarray(ch.values, dtype=float))
            if np.count_nonzero(np.isfinite(values)) < 2 and name not in MANDATORY:
                del channels[name]
                continue
            channels[name] = Channel(name, ch.t, values, ch.unit, ch.rate_hz, f"{ch.source}; flagged samples NaN")
        return FDRRecord(channels, record.meta, record.time)

    def warn(self, what: str = "", stacklevel: int = 2) -> None:
        """One DataWarning listing every flag (nothing without flags); ``what`` says what was done
        with them."""
        if not self.flags:
            return
        lines = "; ".join(f.describe() for f in self.flags)
        suffix = f" {what}" if what else ""
        warnings.warn(f"{len(self.flags)} spike/stuck stretch(es) flagged: {lines}.{suffix}", DataWarning,
                      stacklevel=stacklevel + 1)


# ----------------------------------------------------------------------------------------------
# screening
# ----------------------------------------------------------------------------------------------


def screen_record(record, aircraft=None, *, options: QualityOptions | None = None) -> QualityReport:
    """Spikes and stuck stretches of every screened channel of ``record`` (module docstring).

    Args:
        record: :class:`~neurofuzzy.flight.fdr.FDRRecord` (SI channels at their own rates).
        aircraft: :class:`~neurofuzzy.flight.aircraft.Aircraft`, a YAML path or ``None`` (the
            JSBSim 737); its gear height decides the ground samples where ``wow`` is not recorded.
        options: :class:`QualityOptions`.

    Returns:
        :class:`QualityReport`. Issues no warning (:meth:`QualityReport.warn`).

    Raises:
        TypeError: ``record`` is not an FDRRecord, ``options`` not QualityOptions.
    """
    from neurofuzzy.flight.aircraft import load_aircraft

    if not hasattr(record, "channels") or not hasattr(record, "meta"):
        raise TypeError(f"record must be an FDRRecord (see read_fdr), got {type(record).__name__}")
    options = QualityOptions() if options is None else options
    if not isinstance(options, QualityOptions):
        raise TypeError(f"options must be a QualityOptions or None, got {type(options).__name__}")
    gear_height = load_aircraft(aircraft).gear_height
    flags: list[QualityFlag] = []
    deviation = options.min_deviation
    for name, ch in record.channels.items():
        t, y = np.asarray(ch.t, dtype=float), np.asarray(ch.values, dtype=float)
        ok = np.isfinite(t) & np.isfinite(y)
        t, y = t[ok], y[ok]
        if len(t) < 7:
            continue
        ground = _on_ground(record, t, gear_height)
        if name in deviation:
            judged = ~_near(t, t[ground], options.ground_margin_s) if name in _ACCELEROMETERS else np.ones(len(t), bool)
            flags += _spikes(name, t, y, ch.rate_hz, judged, deviation[name], options)
        if name in STUCK_CHANNELS:
            flags += _stuck(name, t, y, ch.rate_hz, ground, options)
    flags = [replace(f, unit=record[f.channel].unit) for f in flags]
    return QualityReport(tuple(flags), options)


def _on_ground(record, t: np.ndarray, gear_height: float) -> np.ndarray:
    """Boolean ``(n,)`` at times ``t``: weight on wheels (``wow``, interpolated) or else the radio
    height below the gear height + 1 m, as the compatibility check decides; all False without
    either channel."""
    for name, test in (("wow", lambda v: v > 0.5), ("h_radio", lambda v: v < gear_height + 1.0)):
        if name in record:
            ts, vs = np.asarray(record[name].t, float), np.asarray(record[name].values, float)
            keep = np.isfinite(vs)
            if keep.any():
                return test(np.interp(t, ts[keep], vs[keep]))
    return np.zeros(t.shape, dtype=bool)


def _near(t: np.ndarray, events: np.ndarray, margin: float) -> np.ndarray:
    """Boolean ``(n,)``: ``t`` within ``margin`` of any of the sorted ``events``."""
    if not len(events):
        return np.zeros(t.shape, dtype=bool)
    i = np.clip(np.searchsorted(events, t), 1, max(len(events) - 1, 1))
    nearest = np.minimum(np.abs(events[i - 1] - t), np.abs(events[np.minimum(i, len(events) - 1)] - t))
    return nearest <= margin


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """``[(first, last)]`` index ranges of the runs of True in ``mask`` ``(n,)``."""
    padded = np.concatenate([[False], mask, [False]])
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2])]


def _spikes(name, t, y, rate, judged, min_deviation, options: QualityOptions) -> list[QualityFlag]:
    """Hampel filter of one channel's samples ``t, y`` ``(n,)``."""
    if name in _WRAPPED:
        y = np.unwrap(y)
    h = max(3, int(round(options.window_s * rate)))
    # m_i = median(x_i-h .. x_i+h);  MAD_i = median |x_j - m_j| over the same window
    median = median_filter(y, size=2 * h + 1, mode="nearest")
    residual = y - median
    mad = median_filter(np.abs(residual), size=2 * h + 1, mode="nearest")
    # sigma_i = 1.4826 max(MAD_i, MAD_global), MAD_global over the non-zero residuals (a quantised
    # channel's median sits on a level); none where they are rare (a channel that holds still)
    nonzero = np.abs(residual[residual != 0.0])
    floor = np.median(nonzero) if len(nonzero) >= 0.05 * len(residual) else 0.0
    sigma = 1.4826 * np.maximum(mad, floor)
    deviation = np.abs(residual)
    spike = judged & (deviation > options.spike_threshold * sigma) & (deviation > min_deviation)
    flags = []
    for first, last in _runs(spike):
        worst = first + int(np.argmax(deviation[first:last + 1]))
        flags.append(QualityFlag(name, float(t[first]), float(t[last]), "spike", {
            "samples": float(last - first + 1), "value": float(y[worst]), "median": float(median[worst]),
            "sigma": float(sigma[worst]),
            "deviation_sigma": float(deviation[worst] / sigma[worst]) if sigma[worst] > 0 else math.inf,
        }))
    return flags


def _stuck(name, t, y, rate, ground, options: QualityOptions) -> list[QualityFlag]:
    """Runs of identical samples of one channel ``t, y`` ``(n,)`` longer than its normal."""
    change = np.flatnonzero(np.diff(y) != 0.0)
    starts = np.concatenate([[0], change + 1])
    ends = np.concatenate([change, [len(y) - 1]])
    lengths = ends - starts + 1  # samples per run
    min_samples = options.stuck_min_s * rate
    flags = []
    for i in np.flatnonzero(lengths >= min_samples):
        first, last = int(starts[i]), int(ends[i])
        if ground[first:last + 1].mean() > 0.5:
            continue  # on the ground a channel may hold still
        others = np.delete(lengths, i)
        if len(others) >= options.stuck_min_runs:
            normal = float(np.percentile(others, 95))
            if lengths[i] <= options.stuck_factor * normal:
                continue
            normal_s = normal / rate
        else:
            if name not in ACTIVE_CHANNELS or lengths[i] < options.stuck_whole_s * rate:
                continue
            normal_s = math.nan
        flags.append(QualityFlag(name, float(t[first]), float(t[last]), "stuck", {
            "samples": float(lengths[i]), "value": float(y[first]),
            "duration_s": float(t[last] - t[first] + 1.0 / rate), "normal_run_s": normal_s,
        }))
    return flags
