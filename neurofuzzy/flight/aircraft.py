"""Aircraft constants: reference geometry, mass, inertia, engines, gear, flap table, priors.

Loaded from ``configs/aircraft/*.yaml`` (SI, body axes x forward, y right, z down, positions from
the CG). The file's schema is a set of dataclasses read with :func:`neurofuzzy.config.read_yaml`
and checked by :func:`neurofuzzy.config.from_mapping`: an unknown key, a missing required key or
a wrong type is a :class:`~neurofuzzy.config.ConfigError` naming the file and the key path
(``configs/aircraft/737.yaml: thrust_model.milthrust: unknown key; ...``). What each key means,
which are required and what each prior does: ``docs/aircraft-config.md``.

Wherever the API takes ``aircraft``: an :class:`Aircraft`, the path of such a file, a built-in
name (``"737"``, ``"787-8"``, ``"a330"``: ``configs/aircraft/<name>.yaml``) or ``None`` (the
JSBSim 737) is accepted. :func:`check_aircraft_type` compares the type a record's mapping names
with the aircraft config's ``type``.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np

from neurofuzzy._paths import CONFIG_DIR
from neurofuzzy.config import ConfigError, from_mapping, read_yaml
from neurofuzzy.errors import DataWarning

__all__ = [
    "Aircraft",
    "Engine",
    "Prior",
    "TurbineThrustModel",
    "load_aircraft",
    "aircraft_path",
    "check_aircraft_type",
    "types_match",
    "AIRCRAFT_DIR",
    "DEFAULT_AIRCRAFT",
]

AIRCRAFT_DIR = CONFIG_DIR / "aircraft"
DEFAULT_AIRCRAFT = AIRCRAFT_DIR / "737.yaml"


@dataclass(frozen=True)
class Prior:
    """Gaussian prior of an aerodynamic parameter (mean, 1-sigma > 0)."""

    mean: float
    std: float

    def __post_init__(self):
        if not (math.isfinite(self.mean) and math.isfinite(self.std) and self.std > 0):
            raise ValueError(f"a prior needs a finite mean and std > 0, got mean {self.mean!r}, std {self.std!r}")


Vector = tuple[float, float, float]


@dataclass(frozen=True)
class Engine:
    """One engine: thrust along body x at ``position`` (body axes from the CG, m)."""

    name: str
    position: Vector


@dataclass(frozen=True)
class TurbineThrustModel:
    """Steady thrust of a JSBSim turbine engine (``FGTurbine``) from its spool speed.

    T = (1 - bleed) T_mil [Idle(M, h_rho) + (1 - Idle(M, h_rho)) Mil(M, h_rho) N2n^2],
    N2n = (N2 - idle_n2) / (max_n2 - idle_n2); the tables are bilinear in Mach (rows) and density
    altitude ``h_rho`` [m] (columns). See :func:`neurofuzzy.flight.engine.thrust`.

    Shapes: ``density_altitude`` ``(n_h,)``; ``idle_mach`` ``(n_i,)`` and ``idle_table``
    ``(n_i, n_h)``; ``mil_mach`` ``(n_m,)`` and ``mil_table`` ``(n_m, n_h)``.
    """

    max_thrust: float  # N per engine (JSBSim <milthrust>)
    bleed: float  # fraction of thrust lost to bleed air (JSBSim <bleed>)
    idle_n1: float  # %
    idle_n2: float  # %
    max_n1: float  # %
    max_n2: float  # %
    density_altitude: tuple[float, ...]  # m
    idle_mach: tuple[float, ...]
    idle_table: tuple[tuple[float, ...], ...]
    mil_mach: tuple[float, ...]
    mil_table: tuple[tuple[float, ...], ...]


@dataclass(frozen=True)
class Aircraft:
    """Constants of one aircraft, SI units, body axes (x forward, y right, z down).

    ``Ixz`` is the textbook product of inertia (tensor element J13 = -Ixz, the convention of Etkin
    & Reid); ``accelerometer_position``, ``aero_reference_point`` and ``radio_altimeter`` are
    body-axis vectors from the CG [m]; ``radio_altimeter`` is the point whose height above the
    ground the radio-height channel gives (the main gear's contact point where, as usual, the
    altimeter is calibrated to read 0 at touchdown); ``gear_height`` the CG height with the main
    gear on the ground at zero pitch. ``flap_table`` maps a normalised or detent flap channel to
    the flap angle: ``(recorded values (n,), angles (n,) [rad])``, or ``None``. ``thrust_model``
    is the engine model of :mod:`neurofuzzy.flight.engine` (None if not given). ``type`` is what
    :func:`check_aircraft_type` compares with a record's ``aircraft_type``; ``approximate``
    marks a config whose mass properties or geometry are estimates, not a model's own values.
    """

    name: str
    S: float
    b: float
    cbar: float
    mass: float
    Ixx: float
    Iyy: float
    Izz: float
    Ixz: float
    gear_height: float
    engines: tuple[Engine, ...]
    cg_structural: Vector = (0.0, 0.0, 0.0)
    accelerometer_position: Vector = (0.0, 0.0, 0.0)
    aero_reference_point: Vector = (0.0, 0.0, 0.0)
    side_force: dict[str, Prior] = field(default_factory=dict)
    normal_force: dict[str, Prior] = field(default_factory=dict)
    thrust_model: TurbineThrustModel | None = None
    jsbsim_model: str | None = None
    source: str | None = None
    type: str | None = None
    radio_altimeter: Vector | None = None
    flap_table: tuple[tuple[float, ...], tuple[float, ...]] | None = None
    approximate: bool = False

    def __post_init__(self):
        if self.radio_altimeter is None:
            # default: the radio height is the height of the point gear_height below the CG
            object.__setattr__(self, "radio_altimeter", (0.0, 0.0, float(self.gear_height)))

    @property
    def inertia_tensor(self) -> np.ndarray:
        """Inertia tensor about the CG, ``(3, 3)`` [kg m^2] (textbook Ixz convention, J13 = -Ixz)."""
        return np.array(
            [[self.Ixx, 0.0, -self.Ixz], [0.0, self.Iyy, 0.0], [-self.Ixz, 0.0, self.Izz]]
        )

    def flap_angle(self, recorded) -> np.ndarray:
        """Flap angle [rad] of normalised or detent flap values (any shape), linear between the
        entries of ``flap_table``.

        Raises:
            ValueError: no flap table, or values outside its range (named, with the range).
        """
        if self.flap_table is None:
            raise ValueError(
                f"aircraft {self.name} ({self.source}) has no flap_table: a normalised or detent flap "
                "channel needs one (docs/aircraft-config.md, 'flap_table')"
            )
        x = np.asarray(recorded, dtype=float)
        keys, angles = self.flap_table
        bad = ~((x >= keys[0]) & (x <= keys[-1]))
        if bad.any():
            raise ValueError(
                f"aircraft {self.name} ({self.source}): {int(bad.sum())} flap value(s) outside the "
                f"flap_table's range [{keys[0]:g}, {keys[-1]:g}], first {float(x[bad].flat[0]):g}"
            )
        return np.interp(x, keys, angles)


# ----------------------------------------------------------------------------------------------
# the YAML schema (configs/aircraft/*.yaml), read by neurofuzzy.config.from_mapping
# ----------------------------------------------------------------------------------------------


def _positive(**values: float) -> None:
    for key, value in values.items():
        if not value > 0:
            raise ValueError(f"{key} must be positive, got {value!r}")


@dataclass(frozen=True)
class _Reference:
    S: float  # m^2
    b: float  # m
    cbar: float  # m

    def __post_init__(self):
        _positive(S=self.S, b=self.b, cbar=self.cbar)


@dataclass(frozen=True)
class _Inertia:
    Ixx: float  # kg m^2
    Iyy: float
    Izz: float
    Ixz: float  # textbook product of inertia (J13 = -Ixz)

    def __post_init__(self):
        _positive(Ixx=self.Ixx, Iyy=self.Iyy, Izz=self.Izz)


@dataclass(frozen=True)
class _EngineEntry:
    name: str
    position: Vector


@dataclass(frozen=True)
class _SideForce:
    """Priors of the side-force relation a_y = qbar S / m (CY0 + CYb beta + CYdr dr)."""

    CY0: Prior | None = None
    CYb: Prior | None = None
    CYdr: Prior | None = None


@dataclass(frozen=True)
class _NormalForce:
    """Prior of the normal-force slope of the relation a_N = qbar S / m (CN0 + CNa alpha)."""

    CNa: Prior | None = None


def _increasing(key: str, axis: tuple[float, ...]) -> None:
    if len(axis) < 2 or not all(b > a for a, b in zip(axis, axis[1:])):
        raise ValueError(f"{key} must be strictly increasing with >= 2 values, got {list(axis)}")


@dataclass(frozen=True)
class _ThrustTable:
    mach: tuple[float, ...]
    table: tuple[tuple[float, ...], ...]

    def __post_init__(self):
        _increasing("mach", self.mach)


@dataclass(frozen=True)
class _ThrustModel:
    type: Literal["jsbsim_turbine"]
    max_thrust: float  # N
    bleed: float
    idle_n1: float
    idle_n2: float
    max_n1: float
    max_n2: float
    density_altitude: tuple[float, ...]  # m
    idle_thrust: _ThrustTable
    mil_thrust: _ThrustTable

    def __post_init__(self):
        _positive(max_thrust=self.max_thrust, idle_n1=self.idle_n1, idle_n2=self.idle_n2,
                  max_n1=self.max_n1, max_n2=self.max_n2)
        if not 0.0 <= self.bleed < 1.0:
            raise ValueError(f"bleed must be a number in [0, 1), got {self.bleed!r}")
        _increasing("density_altitude", self.density_altitude)
        n_h = len(self.density_altitude)
        for key, section in (("idle_thrust", self.idle_thrust), ("mil_thrust", self.mil_thrust)):
            if len(section.table) != len(section.mach) or any(len(row) != n_h for row in section.table):
                raise ValueError(
                    f"{key}.table must be {len(section.mach)} rows (one per mach value) of {n_h} "
                    f"numbers (one per density_altitude value), got {[list(r) for r in section.table]}"
                )
        if not (self.max_n1 > self.idle_n1 and self.max_n2 > self.idle_n2):
            raise ValueError(
                "needs max_n1 > idle_n1 and max_n2 > idle_n2, got idle/max N1 "
                f"{self.idle_n1}/{self.max_n1}, N2 {self.idle_n2}/{self.max_n2}"
            )


@dataclass(frozen=True, kw_only=True)
class _AircraftFile:
    """The top level of an aircraft YAML (docs/aircraft-config.md)."""

    name: str
    type: str | None = None
    approximate: bool = False
    jsbsim_model: str | None = None
    reference: _Reference
    mass: float
    inertia: _Inertia
    cg_structural: Vector = (0.0, 0.0, 0.0)
    accelerometer_position: Vector = (0.0, 0.0, 0.0)
    aero_reference_point: Vector = (0.0, 0.0, 0.0)
    gear_height: float
    radio_altimeter: Vector | None = None
    engines: tuple[_EngineEntry, ...]
    flap_table: dict[float, float] | None = None  # recorded value -> flap angle [deg]
    side_force: _SideForce = field(default_factory=_SideForce)
    normal_force: _NormalForce = field(default_factory=_NormalForce)
    thrust_model: _ThrustModel | None = None

    def __post_init__(self):
        _positive(mass=self.mass, gear_height=self.gear_height)
        if not self.engines:
            raise ValueError("engines must be a non-empty list of {name, position}")
        if self.flap_table is not None and len(self.flap_table) < 2:
            raise ValueError(f"flap_table needs >= 2 entries (recorded value: angle [deg]), got {self.flap_table!r}")
        if self.type is not None and not self.type.strip():
            raise ValueError("type must be a non-empty aircraft type (e.g. 737, A330-300) or null")


def _priors(section) -> dict[str, Prior]:
    values = {f.name: getattr(section, f.name) for f in dataclasses.fields(section)}
    return {name: prior for name, prior in values.items() if prior is not None}


def _build(raw: dict, source: str) -> Aircraft:
    """An :class:`Aircraft` from a parsed YAML mapping; errors name ``source`` and the key path."""
    try:
        spec = from_mapping(_AircraftFile, raw, "")
    except ConfigError as exc:
        raise type(exc)(f"{source}: {exc}") from exc
    flap = None
    if spec.flap_table is not None:
        keys = sorted(spec.flap_table)
        flap = (tuple(keys), tuple(math.radians(spec.flap_table[k]) for k in keys))
    thrust = None
    if spec.thrust_model is not None:
        tm = spec.thrust_model
        thrust = TurbineThrustModel(
            max_thrust=tm.max_thrust, bleed=tm.bleed, idle_n1=tm.idle_n1, idle_n2=tm.idle_n2,
            max_n1=tm.max_n1, max_n2=tm.max_n2, density_altitude=tm.density_altitude,
            idle_mach=tm.idle_thrust.mach, idle_table=tm.idle_thrust.table,
            mil_mach=tm.mil_thrust.mach, mil_table=tm.mil_thrust.table,
        )
    return Aircraft(
        name=spec.name,
        S=spec.reference.S, b=spec.reference.b, cbar=spec.reference.cbar,
        mass=spec.mass,
        Ixx=spec.inertia.Ixx, Iyy=spec.inertia.Iyy, Izz=spec.inertia.Izz, Ixz=spec.inertia.Ixz,
        gear_height=spec.gear_height,
        engines=tuple(Engine(e.name, e.position) for e in spec.engines),
        cg_structural=spec.cg_structural,
        accelerometer_position=spec.accelerometer_position,
        aero_reference_point=spec.aero_reference_point,
        side_force=_priors(spec.side_force),
        normal_force=_priors(spec.normal_force),
        thrust_model=thrust,
        jsbsim_model=spec.jsbsim_model,
        source=source,
        type=spec.type,
        radio_altimeter=spec.radio_altimeter,
        flap_table=flap,
        approximate=spec.approximate,
    )


def load_aircraft(aircraft: Aircraft | str | Path | None = None) -> Aircraft:
    """Return an :class:`Aircraft` from an instance, a YAML path, a built-in name
    (``configs/aircraft/<name>.yaml``) or ``None`` (the JSBSim 737).

    Raises:
        FileNotFoundError: no such file or built-in name (the message lists the built-ins).
        ConfigError: not valid YAML, an unknown key, a missing required key or a wrong type,
            naming the file and the key path. TypeError: ``aircraft`` of another type.
    """
    if isinstance(aircraft, Aircraft):
        return aircraft
    if not isinstance(aircraft, (str, Path, type(None))):
        raise TypeError(
            f"aircraft must be an Aircraft, a path to a YAML file, a built-in name or None, got {aircraft!r}"
        )
    path = aircraft_path(aircraft)
    return _build(read_yaml(path, "aircraft config"), str(path))


def aircraft_path(aircraft: str | Path | None = None) -> Path:
    """The YAML file of an aircraft config given as a path, a built-in name
    (``configs/aircraft/<name>.yaml``) or ``None`` (the JSBSim 737).

    Raises:
        FileNotFoundError: no such file or built-in name (the message lists the built-ins).
    """
    path = DEFAULT_AIRCRAFT if aircraft is None else Path(aircraft)
    if not path.is_file() and isinstance(aircraft, str) and (AIRCRAFT_DIR / f"{aircraft}.yaml").is_file():
        path = AIRCRAFT_DIR / f"{aircraft}.yaml"
    if not path.is_file():
        builtin = sorted(p.stem for p in AIRCRAFT_DIR.glob("*.yaml"))
        raise FileNotFoundError(f"aircraft config {str(path)!r} does not exist (built-in: {builtin})")
    return path


# ----------------------------------------------------------------------------------------------
# the aircraft type named by a record's mapping
# ----------------------------------------------------------------------------------------------


def _normalised(name: str) -> str:
    return "".join(name.split()).upper()


def types_match(recorded: str, configured: str) -> bool:
    """Whether a record's aircraft type names the config's type.

    Case and spaces are ignored; a family matches its variants and the other way round (``A330``
    matches ``A330-300``: the part before a ``-`` is the family), two variants must be equal
    (``A330-200`` does not match ``A330-300``).
    """
    a, b = _normalised(recorded), _normalised(configured)
    return a == b or b.startswith(a + "-") or a.startswith(b + "-")


def check_aircraft_type(record, aircraft=None, *, allow_mismatch: bool = False) -> str | None:
    """Check the aircraft type a record names (``record.meta["aircraft_type"]``, from the mapping,
    the file or ``read_fdr``'s argument) against the aircraft config's ``type``.

    Args:
        record: an :class:`~neurofuzzy.flight.fdr.FDRRecord` (anything with a ``meta`` dict).
        aircraft: as for :func:`load_aircraft`.
        allow_mismatch: a mismatch is then a :class:`~neurofuzzy.errors.DataWarning`, not an error.

    Returns:
        ``"match"``, ``"mismatch allowed"``, or ``None`` where the record or the config names no
        type (nothing to check).

    Raises:
        ValueError: the types differ (:func:`types_match`), naming both and the override.
    """
    ac = load_aircraft(aircraft)
    recorded = record.meta.get("aircraft_type")
    if recorded is None or ac.type is None:
        return None
    if types_match(str(recorded), ac.type):
        return "match"
    message = (
        f"record {record.meta.get('source', '')!r} is of aircraft type {recorded!r} "
        f"(mapping {record.meta.get('mapping')!r}), but the aircraft config {ac.source} is of type "
        f"{ac.type!r} ({ac.name})"
    )
    if not allow_mismatch:
        raise ValueError(
            message + "; give the aircraft config of that type, or allow the mismatch "
            "(allow_aircraft_mismatch / --allow-aircraft-mismatch)"
        )
    warnings.warn(message + "; processing anyway (mismatch allowed)", DataWarning, stacklevel=2)
    return "mismatch allowed"
