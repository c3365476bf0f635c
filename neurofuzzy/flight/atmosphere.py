"""International Standard Atmosphere (troposphere) and airspeed conversions.

ICAO Doc 7488 / ISO 2533 below 11 km; CAS <-> TAS through the compressible (subsonic) pitot
relations (e.g. Gracey, NASA RP-1046, 1980). SI throughout.
"""

from __future__ import annotations

import numpy as np

from neurofuzzy.flight.units import G0  # standard gravity, defined once in units

__all__ = [
    "G0",
    "R_AIR",
    "GAMMA",
    "T0",
    "P0",
    "RHO0",
    "A0",
    "isa_pressure",
    "isa_temperature",
    "density",
    "speed_of_sound",
    "tas_from_cas",
    "cas_from_tas",
    "mach_from_tas",
]

R_AIR = 287.05287  # J/(kg K)
GAMMA = 1.4
T0 = 288.15  # K
P0 = 101325.0  # Pa
RHO0 = P0 / (R_AIR * T0)  # 1.225 kg/m^3
A0 = np.sqrt(GAMMA * R_AIR * T0)  # 340.29 m/s
_LAPSE = 0.0065  # K/m, troposphere
_H_TROPOPAUSE = 11000.0  # m


def _check_troposphere(h_p):
    h_p = np.asarray(h_p, dtype=float)
    if np.any(h_p > _H_TROPOPAUSE):
        raise ValueError(
            f"pressure altitude {float(np.nanmax(h_p)):.0f} m is above the tropopause (11000 m); "
            "only the ISA troposphere is implemented"
        )
    return h_p


def isa_temperature(h_p):
    """ISA temperature [K] at pressure altitude ``h_p`` [m]: T = T0 - 0.0065 h."""
    return T0 - _LAPSE * _check_troposphere(h_p)


def isa_pressure(h_p):
    """Static pressure [Pa] at pressure altitude ``h_p`` [m]: p = p0 (T/T0)^(g0/(L R))."""
    return P0 * (isa_temperature(h_p) / T0) ** (G0 / (_LAPSE * R_AIR))


def density(p_static, t_static):
    """Air density [kg/m^3] from the gas law rho = p / (R T)."""
    return np.asarray(p_static, dtype=float) / (R_AIR * np.asarray(t_static, dtype=float))


def speed_of_sound(t_static):
    """a = sqrt(gamma R T) [m/s]."""
    return np.sqrt(GAMMA * R_AIR * np.asarray(t_static, dtype=float))


def _impact_pressure_from_cas(cas):
    # qc = p0 [(1 + 0.2 (Vc/a0)^2)^3.5 - 1]   (subsonic, isentropic)
    return P0 * ((1.0 + 0.2 * (np.asarray(cas, dtype=float) / A0) ** 2) ** 3.5 - 1.0)


def tas_from_cas(cas, h_p, t_static):
    """True airspeed [m/s] from calibrated airspeed [m/s], pressure altitude [m], SAT [K]."""
    qc = _impact_pressure_from_cas(cas)
    p = isa_pressure(h_p)
    # M = sqrt(5 [(qc/p + 1)^(2/7) - 1]);  V = M a(T)
    mach = np.sqrt(5.0 * ((qc / p + 1.0) ** (2.0 / 7.0) - 1.0))
    return mach * speed_of_sound(t_static)


def mach_from_tas(tas, t_static):
    """Mach number from true airspeed [m/s] and SAT [K]."""
    return np.asarray(tas, dtype=float) / speed_of_sound(t_static)


def cas_from_tas(tas, h_p, t_static):
    """Calibrated airspeed [m/s] from true airspeed [m/s], pressure altitude [m], SAT [K]."""
    mach = mach_from_tas(tas, t_static)
    p = isa_pressure(h_p)
    qc = p * ((1.0 + 0.2 * mach**2) ** 3.5 - 1.0)
    return A0 * np.sqrt(5.0 * ((qc / P0 + 1.0) ** (2.0 / 7.0) - 1.0))
