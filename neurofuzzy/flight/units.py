"""Units of FDR files and reports, and their conversion to SI.

Files, configs and reports use recorder units (deg, kt, ft, ft/min, g, %, degC, lb, ...);
inside the library everything is SI and radians. Each unit is registered once here as
``si = factor * value + offset`` with the SI unit it converts to. An unknown unit is an error
that lists the known ones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["KNOWN_UNITS", "KNOT", "FOOT", "G0", "RAD_PER_DEG", "DEG_PER_RAD", "si_unit", "to_si", "from_si"]

KNOT = 1852.0 / 3600.0  # m/s per knot (international nautical mile)
FOOT = 0.3048  # m per foot
G0 = 9.80665  # m/s^2 per g (standard gravity)
RAD_PER_DEG = math.pi / 180.0  # degrees -> radians: x_rad = x_deg * RAD_PER_DEG
DEG_PER_RAD = 180.0 / math.pi  # radians -> degrees: x_deg = x_rad * DEG_PER_RAD
_LB = 0.45359237  # kg per pound


@dataclass(frozen=True)
class _Unit:
    si: str
    factor: float
    offset: float = 0.0


_REGISTRY: dict[str, _Unit] = {
    # time
    "s": _Unit("s", 1.0),
    "min": _Unit("s", 60.0),
    "h": _Unit("s", 3600.0),
    # length
    "m": _Unit("m", 1.0),
    "ft": _Unit("m", FOOT),
    "km": _Unit("m", 1000.0),
    "nm": _Unit("m", 1852.0),
    # speed
    "m/s": _Unit("m/s", 1.0),
    "kt": _Unit("m/s", KNOT),
    "km/h": _Unit("m/s", 1000.0 / 3600.0),
    "ft/s": _Unit("m/s", FOOT),
    "ft/min": _Unit("m/s", FOOT / 60.0),
    "fpm": _Unit("m/s", FOOT / 60.0),
    # acceleration (specific force)
    "m/s^2": _Unit("m/s^2", 1.0),
    "g": _Unit("m/s^2", G0),
    # angles and rates
    "rad": _Unit("rad", 1.0),
    "deg": _Unit("rad", math.pi / 180.0),
    "rad/s": _Unit("rad/s", 1.0),
    "deg/s": _Unit("rad/s", math.pi / 180.0),
    # temperature
    "K": _Unit("K", 1.0),
    "degC": _Unit("K", 1.0, 273.15),
    # mass and mass flow
    "kg": _Unit("kg", 1.0),
    "lb": _Unit("kg", _LB),
    "kg/s": _Unit("kg/s", 1.0),
    "kg/h": _Unit("kg/s", 1.0 / 3600.0),
    "lb/h": _Unit("kg/s", _LB / 3600.0),
    # pressure
    "Pa": _Unit("Pa", 1.0),
    "hPa": _Unit("Pa", 100.0),
    "inHg": _Unit("Pa", 3386.389),
    # dimensionless: percent stays percent (N1, N2), "-" for ratios, Mach and discretes
    "%": _Unit("%", 1.0),
    "-": _Unit("-", 1.0),
    "Mach": _Unit("-", 1.0),
    # wind variation per unit distance (windshear criteria): (m/s)/m = 1/s
    "1/s": _Unit("1/s", 1.0),
    "kt/100ft": _Unit("1/s", KNOT / (100.0 * FOOT)),
    "kt/nm": _Unit("1/s", KNOT / 1852.0),
}

KNOWN_UNITS: tuple[str, ...] = tuple(_REGISTRY)


def _lookup(unit: str, where: str | None) -> _Unit:
    try:
        return _REGISTRY[unit]
    except (KeyError, TypeError):
        prefix = f"{where}: " if where else ""
        raise ValueError(
            f"{prefix}unknown unit {unit!r}; known units: {', '.join(KNOWN_UNITS)}"
        ) from None


def si_unit(unit: str, *, where: str | None = None) -> str:
    """The SI unit that ``unit`` converts to (``"kt"`` -> ``"m/s"``).

    ``where`` (a file, column or key) prefixes the error message of an unknown unit.
    """
    return _lookup(unit, where).si


def to_si(values, unit: str, *, where: str | None = None) -> np.ndarray:
    """Convert ``values`` (any shape) from ``unit`` to its SI unit; returns a float array, same shape."""
    u = _lookup(unit, where)
    return u.factor * np.asarray(values, dtype=float) + u.offset


def from_si(values, unit: str, *, where: str | None = None) -> np.ndarray:
    """Convert SI ``values`` (any shape) to ``unit``; the inverse of :func:`to_si`."""
    u = _lookup(unit, where)
    return (np.asarray(values, dtype=float) - u.offset) / u.factor
