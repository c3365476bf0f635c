"""Flight-data-recorder emulation: a truth table -> an FDR table in file layout.

The recorder has exactly the paper's channels at the paper's rates (section II): a_x, a_y 4 Hz;
a_N 8 Hz; theta, phi 4 Hz; psi 1 Hz; ground speed, drift angle, vertical speed, alpha (vane),
airspeed (CAS) 1 Hz; aileron, rudder, elevator 4 Hz; stabilizer, flap 1 Hz; N1, N2 and the
recorder's own wind every 4 s; plus radio altitude, GPS latitude/longitude, pressure altitude and
SAT at 1 Hz and weight on wheels at 4 Hz. No p, q, r or beta.

The table has the layout of decoded recordings (``shared/data/a330-climb``): one time column on
the grid of the fastest channel (8 Hz), each channel NaN between its own samples. Sample ``i`` of a
channel is taken at ``t0 + phase + i / rate`` (``t0`` the truth's first time) and written in the
grid row at or before that time, as a decoder truncates word times to its grid. Each channel is
recorded in the file unit of ``configs/fdr/neurofuzzy.yaml`` as

    recorded = LSB * round(((1 + scale) * true(t - time_offset) + bias + noise) / LSB)

with noise ~ N(0, noise^2); ``scale``, ``bias``, ``noise`` and ``LSB`` in the file unit (g, deg,
kt, ft, ft/min, %, degC). Defaults are modelled on the A330 DAR frame (CHANNELS.md LSBs: 0.0039 g,
0.35 deg attitudes, 0.088 deg surfaces, 1 kt ground speed, 16 ft/min, ...) with accelerometer
biases of a few milli-g. The airspeed channel is the computed airspeed (CAS), as recorders hold it;
its errors apply to CAS.

Like an IRS, the recorder computes no drift angle below 5 kt ground speed
(:data:`DRIFT_MIN_GROUND_SPEED`): those drift samples are absent (a gap that ``read_fdr`` reports).
Weight on wheels is a discrete, recorded 0/1 without errors (only rate, phase and time offset).

The recorder's own wind is computed as an air-data computer does, never copied from the truth
wind: the ground-velocity vector (V_N, V_E) minus the true airspeed along the body x-axis
direction at the vane angle (sideslip ignored), horizontal part, averaged over a trailing window.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any, Mapping

import numpy as np
import pandas as pd

from neurofuzzy._tables import require_columns, require_finite
from neurofuzzy.flight import units
from neurofuzzy.flight.atmosphere import cas_from_tas
from neurofuzzy.flight.fdr import load_mapping
from neurofuzzy.flight.frames import body_to_ned, wind_from_direction, wrap_angle
from neurofuzzy.flight.units import KNOT

__all__ = ["ChannelRecording", "RecorderConfig", "record", "TRUTH_COLUMNS", "DRIFT_MIN_GROUND_SPEED"]


@dataclass(frozen=True)
class ChannelRecording:
    """How one channel is sampled and corrupted; amounts in the channel's file unit.

    Attributes:
        rate_hz: samples per second.
        phase: time of the first sample after the record start [s], ``0 <= phase < 1/rate_hz``.
        lsb: quantisation step (least significant bit) or ``None`` for none.
        noise: standard deviation of white noise.
        bias: constant bias.
        scale: scale-factor error (``recorded = (1 + scale) * true + ...``), dimensionless.
        time_offset: sensor lag [s]: the sample at ``t`` holds the true value at ``t - time_offset``.
    """

    rate_hz: float
    phase: float = 0.0
    lsb: float | None = None
    noise: float = 0.0
    bias: float = 0.0
    scale: float = 0.0
    time_offset: float = 0.0

    def validate(self, name: str) -> None:
        """Raise ``ValueError`` naming ``channels.<name>.<key>`` for an impossible setting."""
        where = f"RecorderConfig: channels.{name}"
        if not self.rate_hz > 0:
            raise ValueError(f"{where}.rate_hz must be > 0, got {self.rate_hz!r}")
        if not 0.0 <= self.phase < 1.0 / self.rate_hz:
            raise ValueError(
                f"{where}.phase must be in [0, {1.0 / self.rate_hz:g}) s (one sample period), got {self.phase!r}"
            )
        if self.lsb is not None and not self.lsb > 0:
            raise ValueError(f"{where}.lsb must be > 0 or null, got {self.lsb!r}")
        if not self.noise >= 0:
            raise ValueError(f"{where}.noise must be >= 0, got {self.noise!r}")


_ATT = 180.0 / 512.0  # 0.35 deg: attitude/heading/vane word LSB of the A330 frame
_SURF = 45.0 / 512.0  # 0.088 deg: control-surface LSB
_GPS = 180.0 / 2**20  # 0.00017 deg: GPS latitude/longitude LSB

# rate [Hz], phase [s], lsb, noise, bias (file units: g, deg, kt, ft/min, ft, %, degC)
_DEFAULTS: dict[str, ChannelRecording] = {
    "a_x": ChannelRecording(4.0, 0.125, 0.00390625, 0.002, 0.003),
    "a_y": ChannelRecording(4.0, 0.125, 0.00390625, 0.002, -0.002),
    "a_N": ChannelRecording(8.0, 0.0, 0.00390625, 0.003, 0.004),
    "theta": ChannelRecording(4.0, 0.0, _ATT, 0.05),
    "phi": ChannelRecording(4.0, 0.125, _ATT, 0.05),
    "psi": ChannelRecording(1.0, 0.75, _ATT, 0.05),
    "V_G": ChannelRecording(1.0, 0.625, 1.0, 0.3),
    "drift": ChannelRecording(1.0, 0.375, _SURF, 0.05),
    "hdot": ChannelRecording(1.0, 0.125, 16.0, 10.0),
    "alpha": ChannelRecording(1.0, 0.375, _ATT, 0.1),
    "V_a": ChannelRecording(1.0, 0.125, 0.125, 0.3),
    "de": ChannelRecording(4.0, 0.0, _SURF, 0.02),
    "da": ChannelRecording(4.0, 0.125, _SURF, 0.02),
    "dr": ChannelRecording(4.0, 0.125, _SURF, 0.02),
    "ds": ChannelRecording(1.0, 0.25, 0.0439453125),
    "df": ChannelRecording(1.0, 0.375, 0.25),
    "N1_1": ChannelRecording(0.25, 0.0, 0.03125, 0.05),
    "N1_2": ChannelRecording(0.25, 0.5, 0.03125, 0.05),
    "N2_1": ChannelRecording(0.25, 0.125, 0.0625, 0.05),
    "N2_2": ChannelRecording(0.25, 0.625, 0.0625, 0.05),
    "wind_speed": ChannelRecording(0.25, 0.5, 1.0),
    "wind_from": ChannelRecording(0.25, 0.5, 360.0 / 512.0),
    "h_radio": ChannelRecording(1.0, 0.125, 1.0, 0.5),
    "lat": ChannelRecording(1.0, 0.25, _GPS),
    "lon": ChannelRecording(1.0, 0.25, _GPS),
    "h_p": ChannelRecording(1.0, 0.25, 4.0),
    "T_s": ChannelRecording(1.0, 0.375, 0.25),
    "wow": ChannelRecording(4.0, 0.0),
}
DRIFT_MIN_GROUND_SPEED = 5.0 * KNOT  # m/s (5 kt): below it the drift angle is not computed
_WRAP_360 = ("psi", "wind_from")  # recorded in [0, 360) deg
_CARRIED = ("scenario", "runway_heading", "touchdown_time", "field_elevation", "aircraft_type")  # truth.attrs -> meta
_DISCRETE = ("wow",)

# Truth-table columns (docs/interfaces.md "Truth table") the recorder reads.
TRUTH_COLUMNS: tuple[str, ...] = (
    "t", "a_x", "a_y", "a_N", "theta", "phi", "psi", "V_N", "V_E", "V_D", "alpha", "V",
    "de", "da", "dr", "ds", "df", "N1_1", "N1_2", "N2_1", "N2_2", "h_radio", "lat", "lon",
    "h_p", "T_s", "wow",
)


def _number(where: str, value: Any, *, allow_none: bool = False) -> float | None:
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        expected = "a number or null" if allow_none else "a number"
        raise TypeError(f"{where} must be {expected}, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class RecorderConfig:
    """Recorder settings: per-channel sampling and errors, the air-data wind window, the seed.

    Attributes:
        channels: name -> :class:`ChannelRecording` (all channels of the format; defaults above).
        wind_window: trailing averaging window of the recorder's own wind [s].
        seed: noise seed (``record(..., seed=)`` overrides it).
    """

    channels: dict[str, ChannelRecording] = field(default_factory=lambda: dict(_DEFAULTS))
    wind_window: float = 4.0
    seed: int = 0

    def __post_init__(self):
        unknown = sorted(set(self.channels) - set(_DEFAULTS))
        missing = sorted(set(_DEFAULTS) - set(self.channels))
        if unknown or missing:
            raise ValueError(
                f"RecorderConfig: channels must be exactly {list(_DEFAULTS)}; "
                f"unknown {unknown}, missing {missing}"
            )
        for name, ch in self.channels.items():
            ch.validate(name)
        for name in _DISCRETE:
            ch = self.channels[name]
            if ch.lsb is not None or ch.noise or ch.bias or ch.scale:
                raise ValueError(
                    f"RecorderConfig: channels.{name} is a discrete (0/1): lsb, noise, bias and scale "
                    f"do not apply, got lsb={ch.lsb}, noise={ch.noise}, bias={ch.bias}, scale={ch.scale}"
                )
        if not self.wind_window > 0:
            raise ValueError(f"RecorderConfig: wind_window must be > 0 s, got {self.wind_window!r}")

    @classmethod
    def from_dict(cls, mapping: Mapping[str, Any] | None) -> "RecorderConfig":
        """Defaults overridden by ``mapping`` (e.g. a scenario's ``recorder:`` section)::

            {"seed": 3, "wind_window": 4.0, "channels": {"a_x": {"bias": 0.005, "lsb": null}}}

        Unknown keys and channels and wrong types are errors naming the key.
        """
        mapping = dict(mapping or {})
        allowed = ("channels", "wind_window", "seed")
        unknown = sorted(set(mapping) - set(allowed))
        if unknown:
            raise ValueError(f"RecorderConfig: unknown key(s) {unknown}; allowed: {list(allowed)}")
        seed = mapping.get("seed", 0)
        if isinstance(seed, bool) or not isinstance(seed, int):
            raise TypeError(f"RecorderConfig: seed must be an integer, got {seed!r}")
        window = _number("RecorderConfig: wind_window", mapping.get("wind_window", 4.0))
        overrides = mapping.get("channels", {}) or {}
        if not isinstance(overrides, Mapping):
            raise TypeError(f"RecorderConfig: channels must be a mapping channel -> settings, got {overrides!r}")
        channels = dict(_DEFAULTS)
        keys = tuple(f.name for f in fields(ChannelRecording))
        for name, settings in overrides.items():
            if name not in _DEFAULTS:
                raise ValueError(f"RecorderConfig: unknown channel {name!r}; channels: {list(_DEFAULTS)}")
            if not isinstance(settings, Mapping):
                raise TypeError(f"RecorderConfig: channels.{name} must be a mapping of settings, got {settings!r}")
            bad = sorted(set(settings) - set(keys))
            if bad:
                raise ValueError(f"RecorderConfig: channels.{name}: unknown key(s) {bad}; allowed: {list(keys)}")
            values = {
                k: _number(f"RecorderConfig: channels.{name}.{k}", v, allow_none=(k == "lsb"))
                for k, v in settings.items()
            }
            channels[name] = replace(channels[name], **values)
        return cls(channels=channels, wind_window=window, seed=seed)

    def to_dict(self) -> dict[str, Any]:
        """JSON/YAML-serialisable form, accepted by :meth:`from_dict`."""
        return {
            "channels": {n: asdict(c) for n, c in self.channels.items()},
            "wind_window": self.wind_window,
            "seed": self.seed,
        }

    def biases_si(self) -> dict[str, float]:
        """Injected constant bias of each channel in SI units (``a_x`` [m/s^2], ``theta`` [rad],
        ``V_a`` [m/s of CAS], ...), for comparison with what a filter estimates."""
        unit = _file_units()
        return {
            n: float(units.to_si(c.bias, unit[n]) - units.to_si(0.0, unit[n])) for n, c in self.channels.items()
        }


def _file_units() -> dict[str, str]:
    return {n: cm.unit for n, cm in load_mapping("neurofuzzy").channels.items()}


def _check_truth(truth: pd.DataFrame) -> np.ndarray:
    if not isinstance(truth, pd.DataFrame):
        raise TypeError(f"record: truth must be a pandas DataFrame (the truth table), got {type(truth).__name__}")
    require_columns(truth, TRUTH_COLUMNS, "record: truth table")
    require_finite(truth, TRUTH_COLUMNS, "record: truth table")
    t = truth["t"].to_numpy(dtype=float)
    if len(t) < 2 or (np.diff(t) <= 0).any():
        raise ValueError("record: truth column 't' must hold at least 2 strictly increasing times [s]")
    return t


def _adc_wind(truth: pd.DataFrame, t: np.ndarray, window: float) -> tuple[np.ndarray, np.ndarray]:
    """Air-data-computer wind (N, E) [m/s] at the truth times, trailing average over ``window``."""
    col = {c: truth[c].to_numpy(dtype=float) for c in ("V", "alpha", "phi", "theta", "psi", "V_N", "V_E")}
    # air velocity with sideslip ignored: body (V cos alpha, 0, V sin alpha), rotated to NED
    V, alpha = col["V"], col["alpha"]
    v_body = np.stack([V * np.cos(alpha), np.zeros_like(t), V * np.sin(alpha)], axis=-1)  # (n, 3)
    v_air = np.einsum("nij,nj->ni", body_to_ned(col["phi"], col["theta"], col["psi"]), v_body)  # (n, 3)
    # wind = ground velocity - air velocity (horizontal)
    wind = np.stack([col["V_N"] - v_air[:, 0], col["V_E"] - v_air[:, 1]], axis=-1)  # (n, 2)
    # trailing mean (1/w) * integral_{t-w}^{t} W dt, from the cumulative trapezoid integral;
    # the first `window` seconds average over [t0, t]
    steps = 0.5 * (wind[1:] + wind[:-1]) * np.diff(t)[:, None]  # (n - 1, 2)
    integral = np.concatenate([np.zeros((1, 2)), np.cumsum(steps, axis=0)])  # (n, 2)
    start = np.maximum(t - window, t[0])
    lagged = np.stack([np.interp(start, t, integral[:, k]) for k in range(2)], axis=-1)  # (n, 2)
    span = t - start
    mean = wind.copy()  # at t0 the window is empty: the instantaneous value
    later = span > 0
    mean[later] = (integral[later] - lagged[later]) / span[later, None]
    return mean[:, 0], mean[:, 1]


def _true_series(truth: pd.DataFrame, t: np.ndarray, window: float) -> dict[str, np.ndarray]:
    """True value of every channel at the truth times, SI; angles that wrap are unwrapped."""
    col = {c: truth[c].to_numpy(dtype=float) for c in TRUTH_COLUMNS}
    series = {n: col[n] for n in _DEFAULTS if n in col}
    psi = np.unwrap(col["psi"])
    series["psi"] = psi
    series["V_G"] = np.hypot(col["V_N"], col["V_E"])
    # drift = track - heading
    series["drift"] = np.unwrap(wrap_angle(np.arctan2(col["V_E"], col["V_N"]) - psi))
    series["hdot"] = -col["V_D"]
    series["V_a"] = cas_from_tas(col["V"], col["h_p"], col["T_s"])
    w_n, w_e = _adc_wind(truth, t, window)
    speed, direction = wind_from_direction(w_n, w_e)
    series["wind_speed"] = speed
    series["wind_from"] = np.unwrap(direction)
    return series


def _sample_offsets(ch: ChannelRecording, t: np.ndarray, ground_speed: np.ndarray | None) -> np.ndarray:
    """Sample times of one channel after the record start ``t[0]`` [s], ``(n,)``: every
    ``1/rate`` from ``phase`` while the truth covers ``t - time_offset``; with ``ground_speed``
    (drift) only where it is at least :data:`DRIFT_MIN_GROUND_SPEED`."""
    count = int(math.floor((t[-1] - t[0] - ch.phase) * ch.rate_hz + 1e-9)) + 1
    offsets = ch.phase + np.arange(max(count, 0)) / ch.rate_hz
    measured = t[0] + offsets - ch.time_offset
    keep = (measured >= t[0]) & (measured <= t[-1])
    if ground_speed is not None:
        # no computed data below the IRS's minimum ground speed: the sample is not recorded
        keep &= np.interp(measured, t, ground_speed) >= DRIFT_MIN_GROUND_SPEED
    return offsets[keep]


def _corrupt(true_file: np.ndarray, ch: ChannelRecording, rng: np.random.Generator) -> np.ndarray:
    """recorded = LSB round(((1 + scale) true + bias + noise) / LSB), file units, ``(n,)``."""
    values = (1.0 + ch.scale) * true_file + ch.bias + ch.noise * rng.standard_normal(len(true_file))
    return values if ch.lsb is None else ch.lsb * np.round(values / ch.lsb)


def record(
    truth: pd.DataFrame,
    config: RecorderConfig | Mapping[str, Any] | None = None,
    *,
    seed: int | None = None,
) -> pd.DataFrame:
    """Emulate the flight data recorder on a truth table.

    Args:
        truth: truth table (``docs/interfaces.md``), columns :data:`TRUTH_COLUMNS` at least, SI;
            ``truth.attrs`` ``scenario``, ``runway_heading``, ``touchdown_time``, ``field_elevation``,
            ``aircraft_type`` are carried over (``read_fdr`` reads the last four as the file's facts).
        config: :class:`RecorderConfig`, a dict for :meth:`RecorderConfig.from_dict`, or ``None``
            (defaults).
        seed: noise seed; ``None`` uses ``config.seed``. The same seed gives the same table.

    Returns:
        FDR table in file layout, shape ``(T, 1 + 28)``: ``t_s`` on the 8-Hz grid from the truth's
        first time, then one column per channel named and in the unit of
        ``configs/fdr/neurofuzzy.yaml``, NaN between the channel's samples. ``attrs``: ``format``
        ``"neurofuzzy"``, the carried truth attrs, ``recorder`` (``config.to_dict()`` with the seed
        used) and ``biases_si`` (the injected biases, SI).
    """
    if not isinstance(config, RecorderConfig):
        config = RecorderConfig.from_dict(config)
    seed = config.seed if seed is None else seed
    t = _check_truth(truth)
    mapping = load_mapping("neurofuzzy")
    series = _true_series(truth, t, config.wind_window)

    grid_hz = max(c.rate_hz for c in config.channels.values())
    n_rows = int(math.floor((t[-1] - t[0]) * grid_hz + 1e-9)) + 1
    table = {mapping.time_column: t[0] + np.arange(n_rows) / grid_hz}
    for name, cm in mapping.channels.items():
        ch = config.channels[name]
        offsets = _sample_offsets(ch, t, series["V_G"] if name == "drift" else None)  # (n,) from t0
        true_si = np.interp(t[0] + offsets - ch.time_offset, t, series[name])
        if name == "drift":
            true_si = wrap_angle(true_si)
        if name in _DISCRETE:
            values = (true_si >= 0.5).astype(float)
        else:
            rng = np.random.default_rng([seed, zlib.crc32(name.encode())])
            values = _corrupt(units.from_si(true_si, cm.unit), ch, rng)
            if name in _WRAP_360:
                values = np.mod(values, 360.0)
        column = np.full(n_rows, np.nan)
        column[np.floor(offsets * grid_hz + 1e-9).astype(int)] = values  # grid row at or before the sample
        table[cm.columns[0]] = column

    frame = pd.DataFrame(table)
    carried = {k: truth.attrs[k] for k in _CARRIED if k in truth.attrs}
    frame.attrs.update(
        format="neurofuzzy",
        **{k: (float(v) if isinstance(v, (int, float, np.number)) else str(v)) for k, v in carried.items()},
        recorder={**config.to_dict(), "seed": seed},
        biases_si=config.biases_si(),
    )
    return frame
