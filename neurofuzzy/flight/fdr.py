"""FDR files: read, validate and write flight-data-recorder tables.

A decoded FDR file (the project's own, written by :func:`write_fdr`, or a real one such as the
A330 sample in ``shared/data/a330-climb``) is a CSV with one time column and one column per
recorded parameter, each column holding values only at its own sample instants (NaN elsewhere).
A mapping config (``configs/fdr/*.yaml``, schema :class:`FDRMapping`, ``docs/interfaces.md``
"FDR mapping") says which column holds which canonical channel, in which unit, how derived
channels are formed, and what the file cannot say: the aircraft type, the runway heading, the
field elevation, the magnetic variation and the touchdown time. :func:`read_fdr`'s keyword
arguments override those (the command line passes them), the mapping overrides the file's own
first-line meta.

Channels sampled at different instants are aligned by linear interpolation where they combine,
never by needing common samples: the second column of a left/right pair is interpolated to the
first's instants (``combine``), the pressure altitude and the static temperature to the CAS
instants (TAS from CAS), the Mach and temperature alike, and the longitude to the latitude's
instants (so GPS fixes are pairs); samples of the first series outside the second's time span
are not formed. The magnetic variation is a constant.

:func:`read_fdr` returns an :class:`FDRRecord`: one :class:`Channel` per canonical channel, in SI
units, with only its own samples at their own times and the rate inferred from them. Bad input is
an error (missing file, not a CSV, a duplicated column name, a short row inside the file, missing
mandatory channels, bad times, unknown units, values outside physical ranges) or a
:class:`~neurofuzzy.errors.DataWarning` naming the channel and the time (flat-lined channels,
gaps, a truncated last line, which is left out, a pressure altitude derived from the radio or GPS
height); nothing is dropped, clipped or filled silently.

Canonical channels and SI units: ``docs/interfaces.md``, "FDR record".
"""

from __future__ import annotations

import csv
import io
import json
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, Mapping

import numpy as np
import pandas as pd

from neurofuzzy._paths import CONFIG_DIR
from neurofuzzy.config import ConfigError, from_mapping, read_yaml
from neurofuzzy.errors import DataWarning
from neurofuzzy.flight import units
from neurofuzzy.flight.units import G0, RAD_PER_DEG
from neurofuzzy.flight.aircraft import check_aircraft_type, load_aircraft
from neurofuzzy.flight.atmosphere import speed_of_sound, tas_from_cas

__all__ = [
    "Channel",
    "FDRRecord",
    "ChannelMapping",
    "FDRMapping",
    "RunwayInfo",
    "ValidationConfig",
    "load_mapping",
    "mapping_path",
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


_SPECS: dict[str, _Spec] = {
    # mandatory (docs/interfaces.md "FDR record")
    "a_x": _Spec("m/s^2", -5 * G0, 5 * G0, True, True),
    "a_y": _Spec("m/s^2", -5 * G0, 5 * G0, True, True),
    "a_N": _Spec("m/s^2", -3 * G0, 6 * G0, True, True),
    "theta": _Spec("rad", -90 * RAD_PER_DEG, 90 * RAD_PER_DEG, True, True),
    "phi": _Spec("rad", -180 * RAD_PER_DEG, 180 * RAD_PER_DEG, True),
    "psi": _Spec("rad", -360 * RAD_PER_DEG, 360 * RAD_PER_DEG, True),
    "V_G": _Spec("m/s", 0.0, 400.0, True, True),
    "drift": _Spec("rad", -90 * RAD_PER_DEG, 90 * RAD_PER_DEG, True),
    "hdot": _Spec("m/s", -100.0, 100.0, True, True),
    "alpha": _Spec("rad", -90 * RAD_PER_DEG, 90 * RAD_PER_DEG, True, True),
    "V_a": _Spec("m/s", 0.0, 400.0, True, True),
    "de": _Spec("rad", -60 * RAD_PER_DEG, 60 * RAD_PER_DEG, True),
    "da": _Spec("rad", -60 * RAD_PER_DEG, 60 * RAD_PER_DEG, True),
    "dr": _Spec("rad", -60 * RAD_PER_DEG, 60 * RAD_PER_DEG, True),
    # optional
    "ds": _Spec("rad", -60 * RAD_PER_DEG, 60 * RAD_PER_DEG),
    "df": _Spec("rad", -60 * RAD_PER_DEG, 60 * RAD_PER_DEG),
    "N1_1": _Spec("%", 0.0, 130.0),
    "N1_2": _Spec("%", 0.0, 130.0),
    "N2_1": _Spec("%", 0.0, 130.0),
    "N2_2": _Spec("%", 0.0, 130.0),
    "wind_speed": _Spec("m/s", 0.0, 150.0),
    "wind_from": _Spec("rad", -360 * RAD_PER_DEG, 360 * RAD_PER_DEG),
    "h_radio": _Spec("m", -20.0, 3000.0, flatline=True),
    "lat": _Spec("rad", -90 * RAD_PER_DEG, 90 * RAD_PER_DEG),
    "lon": _Spec("rad", -360 * RAD_PER_DEG, 360 * RAD_PER_DEG),
    "h_p": _Spec("m", -700.0, 15000.0, flatline=True),
    "h_gps": _Spec("m", -700.0, 15000.0, flatline=True),
    "T_s": _Spec("K", 173.15, 333.15),
    "mach": _Spec("-", 0.0, 1.0),
    "wow": _Spec("-", 0.0, 1.0),
    "V_N": _Spec("m/s", -400.0, 400.0),
    "V_E": _Spec("m/s", -400.0, 400.0),
}
MANDATORY_CHANNELS: tuple[str, ...] = tuple(n for n, s in _SPECS.items() if s.mandatory)
OPTIONAL_CHANNELS: tuple[str, ...] = tuple(n for n, s in _SPECS.items() if not s.mandatory)
_DISCRETE = ("wow",)
_PRESSURE_ALTITUDE_SOURCES = ("h_p", "h_radio", "h_gps")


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
        source: where it came from (file columns, unit, conversion, interpolation, derivation).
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
        meta: ``source`` (path), ``mapping`` (name), and where known ``aircraft_type``,
            ``runway_heading`` [rad, true], ``field_elevation`` [m], ``magnetic_variation`` [rad,
            east positive], ``touchdown_time`` [s]; ``provenance`` says for each of these whether
            it came from the ``"argument"`` of :func:`read_fdr`, the ``"mapping"`` or the
            ``"file"``; a file written by :func:`write_fdr` adds its own (scenario, recorder, ...).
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
# mapping configs: the YAML schema (read by neurofuzzy.config.from_mapping), then the parsed form
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class _ChannelEntry:
    """One ``channels.<name>`` entry of a mapping YAML (see :class:`ChannelMapping`)."""

    column: str | None = None
    columns: tuple[str, str] | None = None
    unit: str
    combine: Literal["mean", "half_difference"] | None = None
    scale: float = 1.0
    offset: float = 0.0
    heading: Literal["true", "magnetic"] = "true"
    airspeed: Literal["tas", "cas", "mach"] = "tas"
    lookup: Literal["flap_table"] | None = None

    def __post_init__(self):
        if (self.column is None) == (self.columns is None):
            raise ValueError("give exactly one of 'column' (a name) or 'columns' (a list of 2 names)")
        if self.columns is not None and self.combine is None:
            raise ValueError("'columns' needs combine: one of ['mean', 'half_difference']")
        if self.column is not None and self.combine is not None:
            raise ValueError(f"combine {self.combine!r} needs 'columns' (2 names)")
        if not (math.isfinite(self.scale) and math.isfinite(self.offset)):
            raise ValueError(f"scale and offset must be finite, got {self.scale!r}, {self.offset!r}")


@dataclass(frozen=True)
class _TimeEntry:
    column: str
    unit: str = "s"


@dataclass(frozen=True)
class RunwayInfo:
    """The ``runway`` section of a mapping: the runway of the landing (or take-off) recorded.

    ``heading_deg``: heading of the landing direction [deg], true, or magnetic with
    ``heading_reference: magnetic`` (then true = magnetic + the mapping's
    ``magnetic_variation_deg``); it sets the runway axes of W_x (head wind) and W_y (crosswind).
    ``field_elevation_ft``: elevation of the runway above mean sea level [ft]; with no pressure
    altitude recorded, the pressure altitude is the radio height plus it (:func:`read_fdr`).
    """

    heading_deg: float | None = None
    heading_reference: Literal["true", "magnetic"] = "true"
    field_elevation_ft: float | None = None


@dataclass(frozen=True, kw_only=True)
class _MappingFile:
    """The top level of a mapping YAML (docs/interfaces.md, "FDR mapping")."""

    name: str
    description: str = ""
    aircraft_type: str | None = None
    time: _TimeEntry
    magnetic_variation_deg: float | None = None
    runway: RunwayInfo = field(default_factory=RunwayInfo)
    touchdown_time_s: float | None = None
    channels: dict[str, _ChannelEntry]


@dataclass(frozen=True)
class ChannelMapping:
    """How one canonical channel is read from a file.

    The file value is corrected as ``scale * raw + offset`` (in the file's ``unit``) and then
    converted to SI. With two ``columns``, ``combine`` forms the channel: ``"mean"`` (left/right
    pair, e.g. AOAL/AOAR) or ``"half_difference"`` ((first - second)/2, e.g. aileron from the
    left/right inboard pair: positive = left trailing edge down, right up = roll to the right).
    The second column is interpolated linearly to the first's sample times; samples of the first
    column outside the second's time span are not formed. ``heading="magnetic"`` (``psi`` only)
    adds the magnetic variation; ``airspeed="cas"`` (``V_a`` only) converts calibrated to true
    airspeed with the record's ``h_p`` and ``T_s`` (linearly interpolated to the CAS instants);
    ``airspeed="mach"`` reads a Mach column (unit ``-``) and forms TAS = M a(T_s).
    ``lookup="flap_table"`` (``df`` only, unit ``-``): a normalised (0..1) or detent flap channel
    whose values the aircraft config's ``flap_table`` maps to the flap angle.
    """

    columns: tuple[str, ...]
    unit: str
    combine: str | None = None
    scale: float = 1.0
    offset: float = 0.0
    heading: str = "true"
    airspeed: str = "tas"
    lookup: str | None = None

    @classmethod
    def from_dict(cls, name: str, data: Mapping[str, Any], *, where: str = "mapping") -> "ChannelMapping":
        """Build from a YAML mapping entry; unknown keys, wrong types and units name the key."""
        key = f"channels.{name}"
        try:
            entry = from_mapping(_ChannelEntry, data, key)
        except ConfigError as exc:
            raise type(exc)(f"{where}: {exc}") from exc
        return cls._from_entry(name, entry, f"{where}: {key}")

    @classmethod
    def _from_entry(cls, name: str, entry: _ChannelEntry, here: str) -> "ChannelMapping":
        if entry.heading != "true" and name != "psi":
            raise ConfigError(f"{here}.heading: 'heading' applies to channel psi only")
        if entry.airspeed != "tas" and name != "V_a":
            raise ConfigError(f"{here}.airspeed: 'airspeed' applies to channel V_a only")
        if entry.lookup is not None and name != "df":
            raise ConfigError(f"{here}.lookup: 'lookup: flap_table' applies to channel df only")
        si = units.si_unit(entry.unit, where=f"{here}.unit")
        expected = "-" if (entry.airspeed == "mach" or entry.lookup is not None) else _SPECS[name].si
        if si != expected:
            hint = ""
            if name == "df" and si == "-":
                hint = (" (a normalised or detent flap: add 'lookup: flap_table' and give the aircraft "
                        "config a flap_table)")
            raise ConfigError(f"{here}.unit {entry.unit!r} converts to {si}, expected a unit of {expected}{hint}")
        columns = (entry.column,) if entry.column is not None else tuple(entry.columns)
        return cls(columns, entry.unit, entry.combine, entry.scale, entry.offset, entry.heading,
                   entry.airspeed, entry.lookup)


@dataclass(frozen=True)
class FDRMapping:
    """A file format: the time column, per canonical channel its :class:`ChannelMapping`, and the
    facts about the flight the file does not hold.

    YAML form (``configs/fdr/*.yaml``; every key but ``name``, ``time`` and ``channels`` optional)::

        name: a330
        description: ...
        aircraft_type: A330              # checked against the aircraft config's type
        time: {column: t_s, unit: s}
        magnetic_variation_deg: -2.1     # east positive: true = magnetic + variation
        runway: {heading_deg: 53.0, heading_reference: true, field_elevation_ft: 28.0}
        touchdown_time_s: 141.3          # on the file's time axis
        channels:
          a_x: {column: LONG, unit: g}
          alpha: {columns: [AOAL, AOAR], combine: mean, unit: deg}
          df: {column: FLAP_NORM, unit: "-", lookup: flap_table}
          ...

    Attributes (SI): ``magnetic_variation`` [rad, east positive], ``runway_heading`` [rad, true],
    ``field_elevation`` [m], ``touchdown_time`` [s]; ``None`` where the mapping does not say.
    """

    name: str
    time_column: str
    channels: dict[str, ChannelMapping]
    time_unit: str = "s"
    magnetic_variation: float | None = None
    description: str = ""
    aircraft_type: str | None = None
    runway_heading: float | None = None
    field_elevation: float | None = None
    touchdown_time: float | None = None

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, where: str = "mapping") -> "FDRMapping":
        """Build from a parsed YAML mapping; unknown keys, wrong types, unknown channels and units
        are :class:`~neurofuzzy.config.ConfigError` naming ``where`` and the key path."""
        try:
            spec = from_mapping(_MappingFile, data, "")
        except ConfigError as exc:
            raise type(exc)(f"{where}: {exc}") from exc
        if units.si_unit(spec.time.unit, where=f"{where}: time.unit") != "s":
            raise ConfigError(f"{where}: time.unit {spec.time.unit!r} is not a unit of time")
        unknown = sorted(set(spec.channels) - set(_SPECS))
        if unknown:
            raise ConfigError(f"{where}: channels: unknown channel(s) {unknown}; canonical channels: {list(_SPECS)}")
        channels = {
            name: ChannelMapping._from_entry(name, entry, f"{where}: channels.{name}")
            for name, entry in spec.channels.items()
        }
        if "V_a" in channels:
            kind = channels["V_a"].airspeed
            if kind == "mach" and "T_s" not in channels:
                raise ConfigError(f"{where}: channels.V_a: V_a from MACH needs channel(s) ['T_s'] in the mapping")
            if kind == "cas":
                missing = (["T_s"] if "T_s" not in channels else []) + (
                    [] if any(c in channels for c in _PRESSURE_ALTITUDE_SOURCES)
                    else ["h_p (or h_radio with a field elevation, or h_gps)"])
                if missing:
                    raise ConfigError(f"{where}: channels.V_a: V_a from CAS needs channel(s) {missing} in the mapping")
        variation = None if spec.magnetic_variation_deg is None else spec.magnetic_variation_deg * RAD_PER_DEG
        heading = spec.runway.heading_deg
        if heading is not None and spec.runway.heading_reference == "magnetic":
            if variation is None:
                raise ConfigError(
                    f"{where}: runway.heading_reference 'magnetic' needs magnetic_variation_deg "
                    "(true = magnetic + variation)"
                )
            heading = heading + spec.magnetic_variation_deg
        return cls(
            name=spec.name,
            time_column=spec.time.column,
            channels=channels,
            time_unit=spec.time.unit,
            magnetic_variation=variation,
            description=spec.description,
            aircraft_type=spec.aircraft_type,
            runway_heading=None if heading is None else math.radians(heading % 360.0),
            field_elevation=None if spec.runway.field_elevation_ft is None else units.to_si(
                spec.runway.field_elevation_ft, "ft").item(),
            touchdown_time=spec.touchdown_time_s,
        )


def load_mapping(mapping: str | Path | Mapping[str, Any] | FDRMapping) -> FDRMapping:
    """An :class:`FDRMapping` from a built-in name (``"neurofuzzy"``, ``"a330"``), a YAML path, a
    dict, or an :class:`FDRMapping` (returned as is).

    Raises:
        ValueError: an unknown built-in name (listing them). FileNotFoundError: no such file.
        ConfigError: invalid YAML, unknown keys, wrong types, unknown channels or units (naming
        the file and the key path).
    """
    if isinstance(mapping, FDRMapping):
        return mapping
    if isinstance(mapping, Mapping):
        return FDRMapping.from_dict(mapping)
    if not isinstance(mapping, (str, Path)):
        raise TypeError(f"mapping must be a built-in name, a YAML path, a dict or an FDRMapping, got {mapping!r}")
    path = mapping_path(mapping)
    return FDRMapping.from_dict(read_yaml(path, "FDR mapping"), where=str(path))


def mapping_path(mapping: str | Path) -> Path:
    """The YAML file of a mapping given as a built-in name (no suffix: ``configs/fdr/<name>.yaml``)
    or a path.

    Raises:
        ValueError: an unknown built-in name (listing them). FileNotFoundError: no such file.
    """
    path = Path(mapping)
    if not path.suffix:
        path = MAPPING_DIR / f"{mapping}.yaml"
        if not path.is_file():
            builtin = sorted(p.stem for p in MAPPING_DIR.glob("*.yaml"))
            raise ValueError(f"unknown FDR mapping {str(mapping)!r}; built-in: {builtin}, or a YAML path")
    if not path.is_file():
        raise FileNotFoundError(f"FDR mapping file {path} does not exist")
    return path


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
    out_of_range: Literal["error", "warn"] = "error"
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
        """Build from a dict (:func:`neurofuzzy.config.from_mapping`); unknown keys name the key."""
        return from_mapping(cls, data, "ValidationConfig")


# ----------------------------------------------------------------------------------------------
# reading
# ----------------------------------------------------------------------------------------------


def _duplicated(columns, where: str) -> None:
    seen: dict[str, int] = {}
    for i, name in enumerate(columns):
        if name in seen:
            raise ValueError(
                f"{where}: column name {name!r} appears twice (columns {seen[name] + 1} and {i + 1} of the "
                "header); each column needs its own name"
            )
        seen[name] = i


def _field_counts(text: str, first_line: int) -> list[tuple[int, int]]:
    """``(file line number, number of fields)`` of every non-blank line of ``text``, whose first
    line is line ``first_line`` of the file (1-based)."""
    lines = text.split("\n")
    if '"' in text:  # quoted fields may hold commas: let the csv module split them
        counts = [len(row) for row in csv.reader(io.StringIO(text))]
        numbers = [first_line + i for i, line in enumerate(lines) if line.strip()]
        return list(zip(numbers, counts))
    return [(first_line + i, line.count(",") + 1) for i, line in enumerate(lines) if line.strip()]


def _short_rows(text: str, first_line: int, where: str) -> bool:
    """Check the field count of every row against the header's. A short last row (a truncated
    file) is reported with a DataWarning; returns True when the table's last row must be left out.
    A short row elsewhere is an error (pandas would fill it with NaN)."""
    counts = _field_counts(text, first_line)
    if len(counts) < 2:
        return False
    expected = counts[0][1]
    short = [(line, n) for line, n in counts[1:] if n < expected]
    if not short:
        return False
    last_line = counts[-1][0]
    inside = [(line, n) for line, n in short if line != last_line]
    if inside:
        listed = ", ".join(f"line {line} ({n} fields)" for line, n in inside[:5])
        more = f" and {len(inside) - 5} more" if len(inside) > 5 else ""
        raise ValueError(
            f"{where}: {len(inside)} row(s) with fewer fields than the header's {expected}: {listed}{more}; "
            "every row needs a value or NaN in every column"
        )
    line, n = short[-1]
    warnings.warn(
        f"{where}: line {line} (the last) has {n} of the header's {expected} fields: a truncated file; "
        "that row is left out",
        DataWarning,
        stacklevel=4,
    )
    return True


def _read_table(source: str | Path | pd.DataFrame) -> tuple[pd.DataFrame, dict[str, Any], str]:
    """The raw table, the meta it carries and a name for messages."""
    if isinstance(source, pd.DataFrame):
        _duplicated(list(source.columns), "<DataFrame>")
        return source, dict(source.attrs), "<DataFrame>"
    path = Path(source)
    if not path.exists():
        raise FileNotFoundError(f"FDR file {path} does not exist")
    if not path.is_file():
        raise ValueError(f"FDR file {path} is not a file")
    meta: dict[str, Any] = {}
    skip = 0
    try:
        text = path.read_text(encoding="utf-8")
        if text.startswith(_META_PREFIX):
            first, _, text = text.partition("\n")
            meta = json.loads(first[len(_META_PREFIX):])
            skip = 1
        header = next(csv.reader(io.StringIO(text.partition("\n")[0])), [])
        _duplicated(header, f"FDR file {path}")
        truncated = _short_rows(text, skip + 1, f"FDR file {path}")
        table = pd.read_csv(io.StringIO(text), encoding="utf-8", low_memory=False)
    except (UnicodeDecodeError, pd.errors.ParserError, pd.errors.EmptyDataError, json.JSONDecodeError) as exc:
        raise ValueError(f"FDR file {path} is not a readable CSV table: {exc}") from None
    if table.shape[1] < 2:
        raise ValueError(
            f"FDR file {path} is not a CSV FDR table: found {table.shape[1]} column(s), "
            "expected a time column and channel columns separated by commas"
        )
    if truncated:
        table = table.iloc[:-1]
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


def _rate(ts: np.ndarray) -> float:
    return 1.0 / float(np.median(np.diff(ts))) if len(ts) > 1 else float("nan")


def _interpolate(t: np.ndarray, ts: np.ndarray, vs: np.ndarray, gap_periods: float):
    """``vs`` (samples at ``ts``) linearly interpolated at ``t`` ``(n,)``, and the mask ``(n,)`` of
    the instants where that is an interpolation: inside the samples' span and not across a gap of
    more than ``gap_periods`` of their sample periods."""
    inside = (t >= ts[0]) & (t <= ts[-1])
    if len(ts) < 2:
        return np.full(t.shape, vs[0] if len(vs) else np.nan), inside
    max_gap = gap_periods / _rate(ts)
    j = np.clip(np.searchsorted(ts, t, side="right"), 1, len(ts) - 1)  # ts[j - 1] <= t <= ts[j]
    bridged = (ts[j] - ts[j - 1] <= max_gap) | (ts[j - 1] == t) | (ts[j] == t)
    return np.interp(t, ts, vs), inside & bridged


def _channel_samples(
    table: pd.DataFrame, t: np.ndarray, name: str, cm: ChannelMapping, where: str, gap_periods: float
) -> tuple[np.ndarray, np.ndarray, str]:
    """Sample times [s], values (file unit, or SI where the unit converts) and a source
    description of one mapped channel."""
    series = [_samples(t, cm.scale * _numeric(table, c, where) + cm.offset) for c in cm.columns]
    for column, (ts, _) in zip(cm.columns, series):
        if len(ts) == 0:
            raise _NoSamples(f"column {column!r} has no samples")
    if cm.combine is None:
        ts, vs = series[0]
        source = f"{cm.columns[0]} [{cm.unit}]"
    else:
        (t1, v1), (t2, v2) = series
        b, formed = _interpolate(t1, t2, v2, gap_periods)
        ts, a, b = t1[formed], v1[formed], b[formed]
        if len(ts) == 0:
            raise _NoSamples(f"columns {list(cm.columns)} do not overlap in time")
        # mean of a left/right pair, or (first - second)/2 of a differential pair
        vs = 0.5 * (a + b) if cm.combine == "mean" else 0.5 * (a - b)
        source = f"{cm.combine}({cm.columns[0]}, {cm.columns[1]} interpolated linearly) [{cm.unit}]"
    if cm.scale != 1.0 or cm.offset != 0.0:
        source += f" x {cm.scale:g} + {cm.offset:g}"
    return ts, units.to_si(vs, cm.unit, where=f"{where}: channel {name}"), source


class _NoSamples(Exception):
    """A mapped channel whose columns hold no usable samples."""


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


def _true_airspeed(raw: Channel, kind: str, channels: Mapping[str, Channel], gap_periods: float) -> Channel:
    """V_a (TAS) from CAS or Mach at the raw sample times where the channels it needs (linearly
    interpolated to them) have samples around."""
    formed = np.ones(len(raw), dtype=bool)
    at = {}
    for name in ("h_p", "T_s") if kind == "cas" else ("T_s",):
        at[name], ok = _interpolate(raw.t, channels[name].t, channels[name].values, gap_periods)
        formed &= ok
    t = raw.t[formed]
    if kind == "cas":
        tas = tas_from_cas(raw.values[formed], at["h_p"][formed], at["T_s"][formed])
        source = f"TAS from CAS {raw.source}, h_p and T_s interpolated linearly"
    else:
        # V = M a(T_s)
        tas = raw.values[formed] * speed_of_sound(at["T_s"][formed])
        source = f"TAS = Mach {raw.source} x a(T_s), T_s interpolated linearly"
    return Channel("V_a", t, tas, "m/s", _rate(t), source)


def _gps_pairs(channels: dict[str, Channel], gap_periods: float) -> None:
    """Longitude linearly interpolated to the latitude's instants (in place), so that each GPS
    fix is a (lat, lon) pair; latitudes outside the longitude's span or gaps are left out."""
    if "lat" not in channels or "lon" not in channels:
        return
    lat, lon = channels["lat"], channels["lon"]
    if np.array_equal(lat.t, lon.t):
        return
    # interpolate the unwrapped longitude, then wrap back to the recorded convention
    values, formed = _interpolate(lat.t, lon.t, np.unwrap(lon.values), gap_periods)
    if lon.values.min() < 0.0 or lon.values.max() <= math.pi:
        values = np.angle(np.exp(1j * values))
    else:
        values = np.mod(values, 2.0 * math.pi)
    t = lat.t[formed]
    channels["lat"] = Channel("lat", t, lat.values[formed], lat.unit, _rate(t), lat.source)
    channels["lon"] = Channel(
        "lon", t, values[formed], lon.unit, _rate(t), f"{lon.source} interpolated linearly to the lat instants"
    )


def _pressure_altitude(channels: dict[str, Channel], field_elevation: float | None,
                       gap_periods: float, where: str) -> None:
    """With no recorded ``h_p``: h_p = field elevation + radio height, and the GPS height where the
    radio height has no samples (in place, with a DataWarning saying so)."""
    if "h_p" in channels:
        return
    radio = channels.get("h_radio") if field_elevation is not None else None
    gps = channels.get("h_gps")
    if radio is None and gps is None:
        if "h_radio" in channels:
            warnings.warn(
                f"{where}: no pressure altitude h_p and no field elevation: give runway.field_elevation_ft "
                "in the mapping or field_elevation_ft= (--field-elevation) to form h_p from the radio height; "
                "without it the density comes from a sea-level ISA",
                DataWarning, stacklevel=3,
            )
        return
    parts, times, values = [], [], []
    if radio is not None:
        times.append(radio.t)
        values.append(radio.values + field_elevation)
        parts.append(f"field elevation {field_elevation / units.FOOT:.0f} ft + radio height ({len(radio)} samples)")
    if gps is not None:
        use = np.ones(len(gps), dtype=bool)
        if radio is not None:
            _, covered = _interpolate(gps.t, radio.t, radio.values, gap_periods)
            use = ~covered
        if use.any():
            times.append(gps.t[use])
            values.append(gps.values[use])
            parts.append(f"GPS height ({int(use.sum())} samples{' where the radio height has none' if radio else ''})")
    t = np.concatenate(times)
    order = np.argsort(t, kind="stable")
    t, v = t[order], np.concatenate(values)[order]
    source = "derived: " + " and ".join(parts) + ", geometric height as ISA pressure altitude"
    channels["h_p"] = Channel("h_p", t, v, "m", _rate(t), source)
    warnings.warn(
        f"{where}: no pressure altitude h_p recorded: h_p = {' and '.join(parts)} (geometric height taken as "
        "the ISA pressure altitude: a sea-level pressure 10 hPa off the standard moves it by 83 m, 0.8 % of the "
        "density)",
        DataWarning, stacklevel=3,
    )


def _number(key: str, value, lo: float = -math.inf, hi: float = math.inf) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float, np.number)) or not math.isfinite(value):
        raise TypeError(f"read_fdr: {key} must be a finite number or None, got {value!r}")
    if not lo <= value <= hi:
        raise ValueError(f"read_fdr: {key} = {value!r} is outside [{lo:g}, {hi:g}]")
    return float(value)


_FACTS = ("aircraft_type", "runway_heading", "field_elevation", "magnetic_variation", "touchdown_time")


def _facts(file_meta: Mapping[str, Any], mapping: FDRMapping, arguments: Mapping[str, Any]):
    """The flight's facts (SI) and where each came from: the argument, else the mapping, else the
    file's own meta; keys absent where nobody says."""
    facts, provenance = {}, {}
    for key in _FACTS:
        for origin, value in (("argument", arguments.get(key)), ("mapping", getattr(mapping, key)),
                              ("file", file_meta.get(key))):
            if value is not None:
                facts[key], provenance[key] = value, origin
                break
    return facts, provenance


def read_fdr(
    path_or_frame: str | Path | pd.DataFrame,
    mapping: str | Path | Mapping[str, Any] | FDRMapping | None = None,
    *,
    validation: ValidationConfig | None = None,
    aircraft=None,
    aircraft_type: str | None = None,
    runway_heading_deg: float | None = None,
    field_elevation_ft: float | None = None,
    magnetic_variation_deg: float | None = None,
    touchdown_time_s: float | None = None,
    allow_aircraft_mismatch: bool = False,
) -> FDRRecord:
    """Read and validate an FDR table.

    Args:
        path_or_frame: a CSV path, or a DataFrame in file layout (e.g. the output of
            :func:`neurofuzzy.simulation.record`; its ``attrs`` become the meta).
        mapping: a built-in mapping name (``"neurofuzzy"``, ``"a330"``), a YAML path, a dict or an
            :class:`FDRMapping`; ``None`` detects the project's own format.
        validation: checks to apply (default :class:`ValidationConfig()`).
        aircraft: an aircraft config (:func:`~neurofuzzy.flight.aircraft.load_aircraft`): its
            ``flap_table`` maps a ``lookup: flap_table`` flap channel, and its type is checked
            against the record's (:func:`~neurofuzzy.flight.aircraft.check_aircraft_type`).
            ``None``: no check (a flap lookup then is an error).
        aircraft_type, runway_heading_deg (true), field_elevation_ft, magnetic_variation_deg
            (east positive), touchdown_time_s (on the file's time axis): facts about the flight;
            each replaces the mapping's, which replaces the file's own meta.
        allow_aircraft_mismatch: a type mismatch is a DataWarning instead of an error.

    Returns:
        :class:`FDRRecord` with channels in SI units at their own sample times, ``record.time``
        the file's time grid ``(T,)`` and ``record.meta``: ``source``, ``mapping`` and, where known,
        ``aircraft_type``, ``runway_heading`` [rad], ``field_elevation`` [m], ``magnetic_variation``
        [rad], ``touchdown_time`` [s], with ``provenance`` (``"argument"``, ``"mapping"`` or
        ``"file"`` for each), and ``aircraft_check`` (the result of the type check) with an aircraft.

    Raises:
        FileNotFoundError: the file does not exist.
        ValueError: not a CSV; a column name twice; a short row inside the file; missing time
            column, empty/duplicated/decreasing times; missing mandatory channels (the message
            lists them and the optional ones); non-numeric cells; unknown units; values outside
            physical ranges (unless ``out_of_range="warn"``); a magnetic heading without a
            magnetic variation; a flap lookup without a flap table, or outside it; V_a from CAS
            without a pressure altitude; a touchdown time outside the record; an aircraft type
            mismatch (unless allowed). TypeError: a non-numeric fact.

    Warns:
        DataWarning: flat-lined channels, gaps, optional channels the mapping names but the file
        does not hold, a truncated last line (left out), a pressure altitude derived from the
        radio or GPS height (each message names the channel and the times).
    """
    config = validation or ValidationConfig()
    arguments = {
        "aircraft_type": aircraft_type,
        "runway_heading": None if runway_heading_deg is None else math.radians(
            _number("runway_heading_deg", runway_heading_deg) % 360.0),
        "field_elevation": None if field_elevation_ft is None else units.to_si(
            _number("field_elevation_ft", field_elevation_ft, -2000.0, 16000.0), "ft").item(),
        "magnetic_variation": None if magnetic_variation_deg is None else math.radians(
            _number("magnetic_variation_deg", magnetic_variation_deg, -180.0, 180.0)),
        "touchdown_time": _number("touchdown_time_s", touchdown_time_s),
    }
    if aircraft_type is not None and not (isinstance(aircraft_type, str) and aircraft_type.strip()):
        raise TypeError(f"read_fdr: aircraft_type must be a non-empty string or None, got {aircraft_type!r}")
    table, file_meta, where = _read_table(path_or_frame)
    mapping = _detect_mapping(table, file_meta, where) if mapping is None else load_mapping(mapping)
    grid = _time_grid(table, mapping, where)
    facts, provenance = _facts(file_meta, mapping, arguments)
    touchdown = facts.get("touchdown_time")
    if touchdown is not None and not grid[0] <= touchdown <= grid[-1]:
        raise ValueError(
            f"{where}: touchdown time {touchdown:.6g} s ({provenance['touchdown_time']}) is outside the "
            f"record's time span {grid[0]:.6g}..{grid[-1]:.6g} s"
        )

    samples: dict[str, tuple[np.ndarray, np.ndarray, str]] = {}
    missing: list[str] = []
    for name, cm in mapping.channels.items():
        absent = [c for c in cm.columns if c not in table.columns]
        problem = f"column(s) {absent} not in the file" if absent else None
        if problem is None:
            try:
                samples[name] = _channel_samples(table, grid, name, cm, where, config.gap_periods)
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

    ac = load_aircraft(aircraft) if aircraft is not None else None
    channels: dict[str, Channel] = {}
    for name, (ts, vs, source) in samples.items():
        cm = mapping.channels[name]
        if cm.heading == "magnetic":
            variation = facts.get("magnetic_variation")
            if variation is None:
                raise ValueError(
                    f"{where}: channel psi is a magnetic heading (mapping {mapping.name}) but the magnetic "
                    "variation is unknown: give magnetic_variation_deg in the mapping or as an argument"
                )
            # true heading = magnetic heading + magnetic variation (east positive)
            vs = np.mod(vs + variation, 2.0 * math.pi)
            source += f" + magnetic variation {math.degrees(variation):g} deg"
        if cm.lookup == "flap_table":
            if ac is None:
                raise ValueError(
                    f"{where}: channel df ({source}) is read through the aircraft's flap_table: pass aircraft="
                )
            try:
                vs = ac.flap_angle(vs)
            except ValueError as exc:
                raise ValueError(f"{where}: channel df ({source}): {exc}") from None
            source += f" through the flap_table of {ac.name}"
        channels[name] = Channel(name, ts, vs, _SPECS[name].si, _rate(ts), source)
    _gps_pairs(channels, config.gap_periods)
    _pressure_altitude(channels, facts.get("field_elevation"), config.gap_periods, where)
    kind = mapping.channels["V_a"].airspeed
    if kind != "tas":
        absent = [n for n in ("h_p", "T_s")[kind == "mach":] if n not in channels]
        if absent:
            raise ValueError(
                f"{where}: V_a from {kind.upper()} needs channel(s) {absent}, which the record lacks"
                + (" (h_p: recorded, or the radio height with a field elevation, or h_gps)" if "h_p" in absent else "")
            )
        channels["V_a"] = _true_airspeed(channels["V_a"], kind, channels, config.gap_periods)

    for ch in channels.values():
        if len(ch) < 2 and _SPECS[ch.name].mandatory:
            raise ValueError(f"{where}: mandatory channel {ch.name} ({ch.source}) has {len(ch)} sample(s), needs >= 2")
        _check_range(ch, config, where)
        _check_flatline(ch, config, where)
        _check_gaps(ch, grid, config, where)

    meta = {k: v for k, v in file_meta.items() if k not in ("format", *_FACTS, "provenance")}
    meta.update(source=where, mapping=mapping.name, **facts, provenance=provenance)
    record = FDRRecord(channels, meta, grid)
    if ac is not None:
        record.meta["aircraft_check"] = check_aircraft_type(record, ac, allow_mismatch=allow_aircraft_mismatch)
    return record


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
    written ``NaN`` like decoded recordings. The time column (``t_s``, the project's own mapping's)
    is written with the shortest decimal form that reads back to the same double, so its times
    stay exactly on their grid at any magnitude; the other columns with 10 significant digits.
    :func:`read_fdr` reads it back with the same values.

    Returns the path written.
    """
    if not isinstance(fdr_table, pd.DataFrame):
        raise TypeError(f"write_fdr: fdr_table must be a pandas DataFrame, got {type(fdr_table).__name__}")
    path = Path(path)
    if not path.parent.is_dir():
        raise FileNotFoundError(f"write_fdr: folder {path.parent} does not exist")
    meta = _json_meta(fdr_table.attrs)
    table = fdr_table
    time_column = load_mapping("neurofuzzy").time_column
    if time_column in table.columns:
        table = table.copy()
        # repr of a float: the shortest string that parses back to the same double
        table[time_column] = [repr(float(x)) if np.isfinite(x) else "NaN" for x in fdr_table[time_column]]
    with open(path, "w", encoding="utf-8", newline="") as fh:
        fh.write(_META_PREFIX + json.dumps(meta) + "\n")
        table.to_csv(fh, index=False, na_rep="NaN", float_format="%.10g")
    return path
