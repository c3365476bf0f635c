"""FDR files: read, validate and write flight-data-recorder tables.

A decoded FDR file (the project's own, written by :func:`write_fdr`, or a real one such as the
A330 sample in ``shared/data/a330-climb``) is a CSV with one time column on the grid of the
fastest channel and one column per recorded parameter, NaN between that parameter's own samples.
A mapping config (``configs/fdr/*.yaml``) says which column holds which canonical channel, in
which unit, and how derived channels are formed (mean of a left/right pair, aileron from a pair,
magnetic heading plus variation, TAS from CAS with SAT and pressure altitude).

:func:`read_fdr` returns an :class:`FDRRecord`: one :class:`Channel` per canonical channel, in SI
units, with only its own samples at their own times and the rate inferred from them. Bad input is
an error (missing file, not a CSV, missing mandatory channels, bad times, unknown units, values
outside physical ranges) or a :class:`~neurofuzzy.errors.DataWarning` naming the channel and the
time (flat-lined channels, gaps); nothing is dropped, clipped or filled silently.

Canonical channels and SI units: ``docs/interfaces.md``, "FDR record".
"""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import pandas as pd
import yaml

from neurofuzzy._paths import CONFIG_DIR
from neurofuzzy.errors import DataWarning
from neurofuzzy.flight import units
from neurofuzzy.flight.atmosphere import speed_of_sound, tas_from_cas

__all__ = [
    "Channel",
    "FDRRecord",
    "ChannelMapping",
    "FDRMapping",
    "ValidationConfig",
    "load_mapping",
    "read_fdr",
    "write_fdr",
    "MANDATORY_CHANNELS",
    "OPTIONAL_CHANNELS",
    "MAPPING_DIR",
]

MAPPING_DIR = CONFIG_DIR / "fdr"
_META_PREFIX = "# neurofuzzy-fdr "  # first line of a file written by write_fdr, then JSON meta


@dataclass(frozen=True)
class _Spec:
    """Canonical channel: SI unit, physical range (SI), mandatory, checked for flat-lining."""

    si: str
    lo: float
    hi: float
    mandatory: bool = False
    flatline: bool = False


_G = 9.80665
_DEG = math.pi / 180.0
_SPECS: dict[str, _Spec] = {
    # mandatory (docs/interfaces.md "FDR record")
    "a_x": _Spec("m/s^2", -5 * _G, 5 * _G, True, True),
    "a_y": _Spec("m/s^2", -5 * _G, 5 * _G, True, True),
    "a_N": _Spec("m/s^2", -3 * _G, 6 * _G, True, True),
    "theta": _Spec("rad", -90 * _DEG, 90 * _DEG, True, True),
    "phi": _Spec("rad", -180 * _DEG, 180 * _DEG, True),
    "psi": _Spec("rad", -360 * _DEG, 360 * _DEG, True),
    "V_G": _Spec("m/s", 0.0, 400.0, True, True),
    "drift": _Spec("rad", -90 * _DEG, 90 * _DEG, True),
    "hdot": _Spec("m/s", -100.0, 100.0, True, True),
    "alpha": _Spec("rad", -90 * _DEG, 90 * _DEG, True, True),
    "V_a": _Spec("m/s", 0.0, 400.0, True, True),
    "de": _Spec("rad", -60 * _DEG, 60 * _DEG, True),
    "da": _Spec("rad", -60 * _DEG, 60 * _DEG, True),
    "dr": _Spec("rad", -60 * _DEG, 60 * _DEG, True),
    # optional
    "ds": _Spec("rad", -60 * _DEG, 60 * _DEG),
    "df": _Spec("rad", -60 * _DEG, 60 * _DEG),
    "N1_1": _Spec("%", 0.0, 130.0),
    "N1_2": _Spec("%", 0.0, 130.0),
    "N2_1": _Spec("%", 0.0, 130.0),
    "N2_2": _Spec("%", 0.0, 130.0),
    "wind_speed": _Spec("m/s", 0.0, 150.0),
    "wind_from": _Spec("rad", -360 * _DEG, 360 * _DEG),
    "h_radio": _Spec("m", -20.0, 3000.0, flatline=True),
    "lat": _Spec("rad", -90 * _DEG, 90 * _DEG),
    "lon": _Spec("rad", -360 * _DEG, 360 * _DEG),
    "h_p": _Spec("m", -700.0, 15000.0, flatline=True),
    "T_s": _Spec("K", 173.15, 333.15),
    "mach": _Spec("-", 0.0, 1.0),
    "wow": _Spec("-", 0.0, 1.0),
    "V_N": _Spec("m/s", -400.0, 400.0),
    "V_E": _Spec("m/s", -400.0, 400.0),
}
MANDATORY_CHANNELS: tuple[str, ...] = tuple(n for n, s in _SPECS.items() if s.mandatory)
OPTIONAL_CHANNELS: tuple[str, ...] = tuple(n for n, s in _SPECS.items() if not s.mandatory)
_DISCRETE = ("wow",)
_COMBINE = ("mean", "half_difference")
_HEADING_REFERENCES = ("true", "magnetic")
_AIRSPEEDS = ("tas", "cas", "mach")
_AIRSPEED_NEEDS = {"cas": ("h_p", "T_s"), "mach": ("T_s",)}


# ----------------------------------------------------------------------------------------------
# record
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Channel:
    """One recorded channel in SI units, only its own samples.

    Attributes:
        name: canonical channel name (``docs/interfaces.md``).
        t: sample times, ``(n,)`` [s], strictly increasing.
        values: samples, ``(n,)``, in ``unit``.
        unit: SI unit (``"rad"``, ``"m/s"``, ``"m/s^2"``, ``"%"``, ...).
        rate_hz: sample rate inferred from the samples (1 / median spacing) [Hz].
        source: where it came from (file columns, unit, conversion).
    """

    name: str
    t: np.ndarray
    values: np.ndarray
    unit: str
    rate_hz: float
    source: str = ""

    def __len__(self) -> int:
        return len(self.t)


class FDRRecord:
    """A decoded flight-data record: canonical channels at their own rates, SI units.

    Args:
        channels: ``dict`` name -> :class:`Channel`.
        meta: source path, mapping name, ``runway_heading`` [rad] and ``touchdown_time`` [s] where
            known, ``magnetic_variation`` [rad], ...
        time: the file's time grid ``(T,)`` [s]; default the union of the channels' sample times.
    """

    def __init__(
        self,
        channels: Mapping[str, Channel],
        meta: Mapping[str, Any] | None = None,
        time: np.ndarray | None = None,
    ):
        self.channels: dict[str, Channel] = dict(channels)
        self.meta: dict[str, Any] = dict(meta or {})
        if time is None:
            time = np.unique(np.concatenate([c.t for c in self.channels.values()] or [[]]))
        self.time = np.asarray(time, dtype=float)

    def __getitem__(self, name: str) -> Channel:
        try:
            return self.channels[name]
        except KeyError:
            raise KeyError(
                f"channel {name!r} is not in this record; present: {', '.join(self.channels)}"
            ) from None

    def __contains__(self, name: object) -> bool:
        return name in self.channels

    @property
    def names(self) -> list[str]:
        """Channel names in record order."""
        return list(self.channels)

    @property
    def rates(self) -> dict[str, float]:
        """Inferred sample rate of each channel [Hz]."""
        return {n: c.rate_hz for n, c in self.channels.items()}

    def to_frame(self) -> pd.DataFrame:
        """The record on its time grid: column ``t`` [s] and one SI column per channel, NaN between
        a channel's samples. Shape ``(T, 1 + n_channels)``."""
        frame = pd.DataFrame({"t": self.time})
        for name, ch in self.channels.items():
            rows = np.searchsorted(self.time, ch.t)
            on_grid = rows < len(self.time)
            on_grid[on_grid] = self.time[rows[on_grid]] == ch.t[on_grid]
            if not on_grid.all():
                t_off = ch.t[np.flatnonzero(~on_grid)[0]]
                raise ValueError(f"channel {name!r}: sample time {t_off:.6g} s is not on the record's time grid")
            column = np.full(len(self.time), np.nan)
            column[rows] = ch.values
            frame[name] = column
        return frame

    def __repr__(self) -> str:
        span = f"{self.time[0]:.3f}..{self.time[-1]:.3f} s" if len(self.time) else "empty"
        return f"FDRRecord({len(self.channels)} channels, {span}, source={self.meta.get('source')!r})"


# ----------------------------------------------------------------------------------------------
# mapping configs
# ----------------------------------------------------------------------------------------------


def _require_type(where: str, key: str, value: Any, types: type | tuple[type, ...], expected: str):
    if isinstance(value, bool) or not isinstance(value, types):
        raise TypeError(f"{where}: {key} must be {expected}, got {value!r}")
    return value


def _reject_unknown(where: str, data: Mapping[str, Any], allowed: tuple[str, ...]):
    unknown = sorted(set(data) - set(allowed))
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {unknown}; allowed: {list(allowed)}")


@dataclass(frozen=True)
class ChannelMapping:
    """How one canonical channel is read from a file.

    The file value is corrected as ``scale * raw + offset`` (in the file's ``unit``) and then
    converted to SI. With two ``columns``, ``combine`` forms the channel: ``"mean"`` (left/right
    pair, e.g. AOAL/AOAR) or ``"half_difference"`` ((first - second)/2, e.g. aileron from the
    left/right inboard pair: positive = left trailing edge down, right up = roll to the right).
    The second column is interpolated linearly to the first's sample times; samples of the first
    column outside the second's time span are not formed. ``heading="magnetic"`` (``psi`` only)
    adds the mapping's magnetic variation; ``airspeed="cas"`` (``V_a`` only) converts calibrated
    to true airspeed with the record's ``h_p`` and ``T_s``; ``airspeed="mach"`` reads a Mach
    column (unit ``-``) and forms TAS = M a(T_s).
    """

    columns: tuple[str, ...]
    unit: str
    combine: str | None = None
    scale: float = 1.0
    offset: float = 0.0
    heading: str = "true"
    airspeed: str = "tas"

    _KEYS = ("column", "columns", "unit", "combine", "scale", "offset", "heading", "airspeed")

    @classmethod
    def from_dict(cls, name: str, data: Mapping[str, Any], *, where: str = "mapping") -> "ChannelMapping":
        """Build from a YAML mapping entry; unknown keys and wrong types name the key."""
        here = f"{where}: channels.{name}"
        _require_type(here, "entry", data, dict, "a mapping (column, unit, ...)")
        _reject_unknown(here, data, cls._KEYS)
        if ("column" in data) == ("columns" in data):
            raise ValueError(f"{here}: give exactly one of 'column' (str) or 'columns' (list of 2)")
        if "column" in data:
            columns = (_require_type(here, "column", data["column"], str, "a column name"),)
        else:
            cols = _require_type(here, "columns", data["columns"], list, "a list of 2 column names")
            if len(cols) != 2 or not all(isinstance(c, str) for c in cols):
                raise ValueError(f"{here}: columns must be 2 column names, got {cols!r}")
            columns = tuple(cols)
        if "unit" not in data:
            raise ValueError(f"{here}: missing key 'unit'")
        unit = _require_type(here, "unit", data["unit"], str, "a unit name")
        combine = data.get("combine")
        if len(columns) == 2 and combine not in _COMBINE:
            raise ValueError(f"{here}: combine must be one of {list(_COMBINE)}, got {combine!r}")
        if len(columns) == 1 and combine is not None:
            raise ValueError(f"{here}: combine {combine!r} needs 'columns' (2 names)")
        scale = float(_require_type(here, "scale", data.get("scale", 1.0), (int, float), "a number"))
        offset = float(_require_type(here, "offset", data.get("offset", 0.0), (int, float), "a number"))
        heading = data.get("heading", "true")
        if heading not in _HEADING_REFERENCES:
            raise ValueError(f"{here}: heading must be one of {list(_HEADING_REFERENCES)}, got {heading!r}")
        if heading != "true" and name != "psi":
            raise ValueError(f"{here}: 'heading' applies to channel psi only")
        airspeed = data.get("airspeed", "tas")
        if airspeed not in _AIRSPEEDS:
            raise ValueError(f"{here}: airspeed must be one of {list(_AIRSPEEDS)}, got {airspeed!r}")
        if airspeed != "tas" and name != "V_a":
            raise ValueError(f"{here}: 'airspeed' applies to channel V_a only")
        return cls(columns, unit, combine, scale, offset, heading, airspeed)


@dataclass(frozen=True)
class FDRMapping:
    """A file format: the time column and, per canonical channel, its :class:`ChannelMapping`.

    YAML form (``configs/fdr/*.yaml``)::

        name: a330
        description: ...
        time: {column: t_s, unit: s}
        magnetic_variation_deg: -2.1     # east positive: true = magnetic + variation
        channels:
          a_x: {column: LONG, unit: g}
          alpha: {columns: [AOAL, AOAR], combine: mean, unit: deg}
          ...
    """

    name: str
    time_column: str
    channels: dict[str, ChannelMapping]
    time_unit: str = "s"
    magnetic_variation: float = 0.0  # rad, east positive
    description: str = ""

    _KEYS = ("name", "description", "time", "magnetic_variation_deg", "channels")

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, where: str = "mapping") -> "FDRMapping":
        """Build from a parsed YAML mapping; unknown keys, channels and units are errors."""
        _require_type(where, "mapping", data, dict, "a mapping with keys name, time, channels")
        _reject_unknown(where, data, cls._KEYS)
        for key in ("name", "time", "channels"):
            if key not in data:
                raise ValueError(f"{where}: missing key {key!r}")
        name = _require_type(where, "name", data["name"], str, "a string")
        time = _require_type(where, "time", data["time"], dict, "a mapping {column, unit}")
        _reject_unknown(f"{where}: time", time, ("column", "unit"))
        time_column = _require_type(where, "time.column", time.get("column"), str, "a column name")
        time_unit = _require_type(where, "time.unit", time.get("unit", "s"), str, "a unit name")
        if units.si_unit(time_unit, where=f"{where}: time.unit") != "s":
            raise ValueError(f"{where}: time.unit {time_unit!r} is not a unit of time")
        variation = _require_type(
            where, "magnetic_variation_deg", data.get("magnetic_variation_deg", 0.0), (int, float), "a number [deg]"
        )
        raw_channels = _require_type(where, "channels", data["channels"], dict, "a mapping channel -> entry")
        unknown = sorted(set(raw_channels) - set(_SPECS))
        if unknown:
            raise ValueError(f"{where}: unknown channel(s) {unknown}; canonical channels: {list(_SPECS)}")
        channels = {}
        for ch_name, entry in raw_channels.items():
            cm = ChannelMapping.from_dict(ch_name, entry, where=where)
            si = units.si_unit(cm.unit, where=f"{where}: channels.{ch_name}.unit")
            expected = "-" if cm.airspeed == "mach" else _SPECS[ch_name].si
            if si != expected:
                raise ValueError(
                    f"{where}: channels.{ch_name}.unit {cm.unit!r} converts to {si}, expected a unit of {expected}"
                )
            channels[ch_name] = cm
        if "V_a" in channels and channels["V_a"].airspeed != "tas":
            kind = channels["V_a"].airspeed
            missing = [c for c in _AIRSPEED_NEEDS[kind] if c not in channels]
            if missing:
                raise ValueError(f"{where}: V_a from {kind.upper()} needs channel(s) {missing} in the mapping")
        return cls(
            name=name,
            time_column=time_column,
            channels=channels,
            time_unit=time_unit,
            magnetic_variation=float(variation) * _DEG,
            description=str(data.get("description", "")),
        )


def load_mapping(mapping: str | Path | Mapping[str, Any] | FDRMapping) -> FDRMapping:
    """An :class:`FDRMapping` from a built-in name (``"neurofuzzy"``, ``"a330"``), a YAML path, a
    dict, or an :class:`FDRMapping` (returned as is)."""
    if isinstance(mapping, FDRMapping):
        return mapping
    if isinstance(mapping, Mapping):
        return FDRMapping.from_dict(mapping)
    path = Path(mapping)
    if not path.suffix:
        path = MAPPING_DIR / f"{mapping}.yaml"
        if not path.is_file():
            builtin = sorted(p.stem for p in MAPPING_DIR.glob("*.yaml"))
            raise ValueError(f"unknown FDR mapping {str(mapping)!r}; built-in: {builtin}, or a YAML path")
    if not path.is_file():
        raise FileNotFoundError(f"FDR mapping file {path} does not exist")
    with open(path) as fh:
        data = yaml.safe_load(fh)
    return FDRMapping.from_dict(data, where=str(path))


# ----------------------------------------------------------------------------------------------
# validation options
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ValidationConfig:
    """Checks applied by :func:`read_fdr`.

    Attributes:
        gap_periods: a channel without samples for longer than this many of its own sample periods
            (inside the record, or at its start or end) is a gap: DataWarning with start/end time.
        out_of_range: ``"error"`` (ValueError) or ``"warn"`` (DataWarning, values kept) for values
            outside a channel's physical range.
        flatline_min_samples: a continuous sensor channel (accelerations, pitch, speeds, alpha,
            sink rate, altitudes) whose every sample is identical over at least this many samples
            is flat-lined: DataWarning.
    """

    gap_periods: float = 3.0
    out_of_range: str = "error"
    flatline_min_samples: int = 20

    def __post_init__(self):
        if not (isinstance(self.gap_periods, (int, float)) and self.gap_periods > 1.0):
            raise ValueError(f"ValidationConfig.gap_periods must be a number > 1, got {self.gap_periods!r}")
        if self.out_of_range not in ("error", "warn"):
            raise ValueError(f"ValidationConfig.out_of_range must be 'error' or 'warn', got {self.out_of_range!r}")
        if not (isinstance(self.flatline_min_samples, int) and self.flatline_min_samples >= 2):
            raise ValueError(
                f"ValidationConfig.flatline_min_samples must be an integer >= 2, got {self.flatline_min_samples!r}"
            )

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "ValidationConfig":
        """Build from a dict; unknown keys name the key."""
        _reject_unknown("ValidationConfig", data, tuple(f.name for f in fields(cls)))
        return cls(**data)


# ----------------------------------------------------------------------------------------------
# reading
# ----------------------------------------------------------------------------------------------


def _read_table(source: str | Path | pd.DataFrame) -> tuple[pd.DataFrame, dict[str, Any], str]:
    """The raw table, the meta it carries and a name for messages."""
    if isinstance(source, pd.DataFrame):
        return source, dict(source.attrs), "<DataFrame>"
    path = Path(source)
    if not path.exists():
        raise FileNotFoundError(f"FDR file {path} does not exist")
    if not path.is_file():
        raise ValueError(f"FDR file {path} is not a file")
    meta: dict[str, Any] = {}
    skip = 0
    try:
        with open(path, encoding="utf-8") as fh:
            first = fh.readline()
        if first.startswith(_META_PREFIX):
            meta = json.loads(first[len(_META_PREFIX):])
            skip = 1
        table = pd.read_csv(path, skiprows=skip, encoding="utf-8", low_memory=False)
    except (UnicodeDecodeError, pd.errors.ParserError, pd.errors.EmptyDataError, json.JSONDecodeError) as exc:
        raise ValueError(f"FDR file {path} is not a readable CSV table: {exc}") from None
    if table.shape[1] < 2:
        raise ValueError(
            f"FDR file {path} is not a CSV FDR table: found {table.shape[1]} column(s), "
            "expected a time column and channel columns separated by commas"
        )
    return table, meta, str(path)


def _numeric(table: pd.DataFrame, column: str, where: str) -> np.ndarray:
    values = pd.to_numeric(table[column], errors="coerce").to_numpy(dtype=float)
    bad = np.isnan(values) & table[column].notna().to_numpy()
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"{where}: column {column!r} row {row} holds {table[column].iloc[row]!r}, expected a number or NaN"
        )
    return values


def _time_grid(table: pd.DataFrame, mapping: FDRMapping, where: str) -> np.ndarray:
    if mapping.time_column not in table.columns:
        raise ValueError(f"{where}: time column {mapping.time_column!r} (mapping {mapping.name}) is missing")
    t = units.to_si(_numeric(table, mapping.time_column, where), mapping.time_unit)
    if np.isnan(t).any():
        row = int(np.flatnonzero(np.isnan(t))[0])
        raise ValueError(f"{where}: time column {mapping.time_column!r} is empty at row {row}")
    dt = np.diff(t)
    if (dt <= 0).any():
        row = int(np.flatnonzero(dt <= 0)[0]) + 1
        kind = "duplicated" if dt[row - 1] == 0 else "non-monotonic (decreasing)"
        raise ValueError(
            f"{where}: time column {mapping.time_column!r} is {kind} at row {row}: "
            f"t = {t[row - 1]:.6g} then {t[row]:.6g} s; times must increase strictly"
        )
    return t


def _samples(t: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    keep = ~np.isnan(values)
    return t[keep], values[keep]


def _align(t1, v1, t2, v2):
    """Second series linearly interpolated at the first's times within the second's span."""
    inside = (t1 >= t2[0]) & (t1 <= t2[-1])
    return t1[inside], v1[inside], np.interp(t1[inside], t2, v2)


def _channel_samples(
    table: pd.DataFrame, t: np.ndarray, name: str, cm: ChannelMapping, where: str
) -> tuple[np.ndarray, np.ndarray, str]:
    """Sample times [s], SI values and a source description of one mapped channel."""
    series = [_samples(t, cm.scale * _numeric(table, c, where) + cm.offset) for c in cm.columns]
    for column, (ts, _) in zip(cm.columns, series):
        if len(ts) == 0:
            raise _NoSamples(f"column {column!r} has no samples")
    if cm.combine is None:
        ts, vs = series[0]
        source = f"{cm.columns[0]} [{cm.unit}]"
    else:
        (t1, v1), (t2, v2) = series
        ts, a, b = _align(t1, v1, t2, v2)
        if len(ts) == 0:
            raise _NoSamples(f"columns {list(cm.columns)} do not overlap in time")
        # mean of a left/right pair, or (first - second)/2 of a differential pair
        vs = 0.5 * (a + b) if cm.combine == "mean" else 0.5 * (a - b)
        source = f"{cm.combine}({cm.columns[0]}, {cm.columns[1]} interpolated) [{cm.unit}]"
    if cm.scale != 1.0 or cm.offset != 0.0:
        source += f" x {cm.scale:g} + {cm.offset:g}"
    return ts, units.to_si(vs, cm.unit, where=f"{where}: channel {name}"), source


class _NoSamples(Exception):
    """A mapped channel whose columns hold no usable samples."""


def _rate(ts: np.ndarray) -> float:
    return 1.0 / float(np.median(np.diff(ts))) if len(ts) > 1 else float("nan")


def _check_range(ch: Channel, config: ValidationConfig, where: str):
    spec = _SPECS[ch.name]
    if ch.name in _DISCRETE:
        bad = ~np.isin(ch.values, (0.0, 1.0))
        expected = "0 or 1"
    else:
        bad = ~((ch.values >= spec.lo) & (ch.values <= spec.hi))
        expected = f"[{spec.lo:.6g}, {spec.hi:.6g}] {spec.si}"
    if not bad.any():
        return
    i = int(np.flatnonzero(bad)[0])
    message = (
        f"{where}: channel {ch.name} ({ch.source}) has {int(bad.sum())} value(s) outside its physical "
        f"range {expected}; first at t = {ch.t[i]:.3f} s: {ch.values[i]:.6g} {spec.si}"
    )
    if config.out_of_range == "error":
        raise ValueError(message + " (ValidationConfig(out_of_range='warn') keeps them with a warning)")
    warnings.warn(message, DataWarning, stacklevel=3)


def _check_flatline(ch: Channel, config: ValidationConfig, where: str):
    checked = _SPECS[ch.name].flatline and len(ch) >= config.flatline_min_samples
    if checked and np.all(ch.values == ch.values[0]):
        warnings.warn(
            f"{where}: channel {ch.name} ({ch.source}) is flat-lined: all {len(ch)} samples from "
            f"t = {ch.t[0]:.3f} to {ch.t[-1]:.3f} s equal {ch.values[0]:.6g} {ch.unit}",
            DataWarning,
            stacklevel=3,
        )


def _check_gaps(ch: Channel, grid: np.ndarray, config: ValidationConfig, where: str):
    if not np.isfinite(ch.rate_hz):
        return
    limit = config.gap_periods / ch.rate_hz
    edges = np.concatenate([[grid[0]], ch.t, [grid[-1]]])
    spans = np.diff(edges)
    # a gap inside the record, or no samples near the record's start or end
    found = np.flatnonzero(spans > limit)
    if len(found) == 0:
        return
    listed = ", ".join(f"{edges[i]:.3f}..{edges[i + 1]:.3f} s" for i in found[:5])
    more = f" and {len(found) - 5} more" if len(found) > 5 else ""
    warnings.warn(
        f"{where}: channel {ch.name} ({ch.source}) has {len(found)} gap(s) longer than "
        f"{limit:.3g} s ({config.gap_periods:g} sample periods at {ch.rate_hz:.4g} Hz): {listed}{more}",
        DataWarning,
        stacklevel=3,
    )


def _detect_mapping(table: pd.DataFrame, meta: Mapping[str, Any], where: str) -> FDRMapping:
    own = load_mapping("neurofuzzy")
    columns = [c for cm in own.channels.values() for c in cm.columns]
    present = sum(c in table.columns for c in columns)
    if meta.get("format") == "neurofuzzy" or (own.time_column in table.columns and 2 * present >= len(columns)):
        return own
    builtin = sorted(p.stem for p in MAPPING_DIR.glob("*.yaml"))
    raise ValueError(
        f"{where}: not in the project's own FDR format (time column {own.time_column!r} and "
        f"{present} of its {len(columns)} channel columns found); pass mapping= a built-in name "
        f"{builtin} or the path of a mapping YAML"
    )


def _true_airspeed(raw: Channel, kind: str, channels: Mapping[str, Channel]) -> Channel:
    """V_a (TAS) from CAS or Mach at the raw sample times within the span of the channels used."""
    needs = [channels[n] for n in _AIRSPEED_NEEDS[kind]]
    inside = (raw.t >= max(c.t[0] for c in needs)) & (raw.t <= min(c.t[-1] for c in needs))
    t = raw.t[inside]
    t_s = np.interp(t, channels["T_s"].t, channels["T_s"].values)
    if kind == "cas":
        tas = tas_from_cas(raw.values[inside], np.interp(t, channels["h_p"].t, channels["h_p"].values), t_s)
        source = f"TAS from CAS {raw.source}, h_p and T_s interpolated"
    else:
        # V = M a(T_s)
        tas = raw.values[inside] * speed_of_sound(t_s)
        source = f"TAS = Mach {raw.source} x a(T_s), T_s interpolated"
    return Channel("V_a", t, tas, "m/s", _rate(t), source)


def read_fdr(
    path_or_frame: str | Path | pd.DataFrame,
    mapping: str | Path | Mapping[str, Any] | FDRMapping | None = None,
    *,
    validation: ValidationConfig | None = None,
) -> FDRRecord:
    """Read and validate an FDR table.

    Args:
        path_or_frame: a CSV path, or a DataFrame in file layout (e.g. the output of
            :func:`neurofuzzy.simulation.record`; its ``attrs`` become the meta).
        mapping: a built-in mapping name (``"neurofuzzy"``, ``"a330"``), a YAML path, a dict or an
            :class:`FDRMapping`; ``None`` detects the project's own format.
        validation: checks to apply (default :class:`ValidationConfig()`).

    Returns:
        :class:`FDRRecord` with channels in SI units at their own sample times, ``record.time``
        the file's time grid ``(T,)`` and ``record.meta`` (``source``, ``mapping``,
        ``magnetic_variation`` [rad], ``runway_heading`` [rad] and ``touchdown_time`` [s] where
        the file carries them).

    Raises:
        FileNotFoundError: the file does not exist.
        ValueError: not a CSV; missing time column, empty/duplicated/decreasing times; missing
            mandatory channels (the message lists them and the optional ones); non-numeric cells;
            unknown units; values outside physical ranges (unless ``out_of_range="warn"``).

    Warns:
        DataWarning: flat-lined channels, gaps, optional channels the mapping names but the file
        does not hold (each message names the channel and the times).
    """
    config = validation or ValidationConfig()
    table, file_meta, where = _read_table(path_or_frame)
    mapping = _detect_mapping(table, file_meta, where) if mapping is None else load_mapping(mapping)
    grid = _time_grid(table, mapping, where)

    samples: dict[str, tuple[np.ndarray, np.ndarray, str]] = {}
    missing: list[str] = []
    for name, cm in mapping.channels.items():
        absent = [c for c in cm.columns if c not in table.columns]
        problem = f"column(s) {absent} not in the file" if absent else None
        if problem is None:
            try:
                samples[name] = _channel_samples(table, grid, name, cm, where)
            except _NoSamples as exc:
                problem = str(exc)
        if problem is None:
            continue
        if _SPECS[name].mandatory:
            missing.append(f"{name} ({problem})")
        else:
            warnings.warn(f"{where}: optional channel {name}: {problem}; not in the record", DataWarning, stacklevel=2)
    missing += [f"{n} (not in mapping {mapping.name})" for n in MANDATORY_CHANNELS if n not in mapping.channels]
    if missing:
        raise ValueError(
            f"{where}: missing mandatory channel(s): {'; '.join(missing)}. "
            f"Mandatory: {', '.join(MANDATORY_CHANNELS)}. Optional: {', '.join(OPTIONAL_CHANNELS)}"
        )

    channels: dict[str, Channel] = {}
    for name, (ts, vs, source) in samples.items():
        cm = mapping.channels[name]
        if cm.heading == "magnetic":
            # true heading = magnetic heading + magnetic variation (east positive)
            vs = np.mod(vs + mapping.magnetic_variation, 2.0 * math.pi)
            source += f" + magnetic variation {mapping.magnetic_variation / _DEG:g} deg"
        channels[name] = Channel(name, ts, vs, _SPECS[name].si, _rate(ts), source)
    kind = mapping.channels["V_a"].airspeed
    if kind != "tas":
        absent = [n for n in _AIRSPEED_NEEDS[kind] if n not in channels]
        if absent:
            raise ValueError(f"{where}: V_a from {kind.upper()} needs channel(s) {absent}, which the file lacks")
        channels["V_a"] = _true_airspeed(channels["V_a"], kind, channels)

    for ch in channels.values():
        if len(ch) < 2 and _SPECS[ch.name].mandatory:
            raise ValueError(f"{where}: mandatory channel {ch.name} ({ch.source}) has {len(ch)} sample(s), needs >= 2")
        _check_range(ch, config, where)
        _check_flatline(ch, config, where)
        _check_gaps(ch, grid, config, where)

    meta = {k: v for k, v in file_meta.items() if k != "format"}
    meta.update(source=where, mapping=mapping.name, magnetic_variation=mapping.magnetic_variation)
    return FDRRecord(channels, meta, grid)


# ----------------------------------------------------------------------------------------------
# writing
# ----------------------------------------------------------------------------------------------


def _json_meta(attrs: Mapping[str, Any]) -> dict[str, Any]:
    meta = {}
    for key, value in attrs.items():
        if isinstance(value, (np.floating, np.integer)):
            value = value.item()
        try:
            json.dumps(value)
        except TypeError:
            raise TypeError(
                f"write_fdr: attrs[{key!r}] = {type(value).__name__} is not JSON-serialisable; "
                "FDR meta must be numbers, strings, lists or dicts"
            ) from None
        meta[key] = value
    return meta


def write_fdr(fdr_table: pd.DataFrame, path: str | Path) -> Path:
    """Write an FDR table in file layout (e.g. from :func:`neurofuzzy.simulation.record`) as CSV.

    The first line is ``# neurofuzzy-fdr {json}`` with ``fdr_table.attrs`` (runway heading,
    touchdown time, scenario, recorder config, ...), then the header and rows; missing samples are
    written ``NaN`` like decoded recordings. :func:`read_fdr` reads it back with the same values.

    Returns the path written.
    """
    if not isinstance(fdr_table, pd.DataFrame):
        raise TypeError(f"write_fdr: fdr_table must be a pandas DataFrame, got {type(fdr_table).__name__}")
    path = Path(path)
    if not path.parent.is_dir():
        raise FileNotFoundError(f"write_fdr: folder {path.parent} does not exist")
    meta = _json_meta(fdr_table.attrs)
    with open(path, "w", encoding="utf-8", newline="") as fh:
        fh.write(_META_PREFIX + json.dumps(meta) + "\n")
        fdr_table.to_csv(fh, index=False, na_rep="NaN", float_format="%.10g")
    return path
