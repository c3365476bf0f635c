"""Plausibility cross-checks of a record before the compatibility check runs.

``read_fdr`` checks each channel against its physical range; a channel in the wrong unit often
stays inside it. CAS recorded in m/s where the mapping says kt reads as 77 kt instead of 150; the
filter then explains the difference with a 71-kt wind, and every coefficient follows. The checks
here compare channels that measure the same motion through independent sensors, each with a
scale (unit) as the hypothesis under test:

- ``airspeed_vs_ground_speed``: the wind triangle. The horizontal ground velocity (V_G along the
  track psi + drift, or the IRS V_N, V_E) minus the horizontal air velocity (V_a cos gamma along
  the heading, zero sideslip) is the wind. With the recorder's own wind (``wind_speed``,
  ``wind_from``) the airspeed scale ``s`` is fitted, minimising the median of
  |V_ground - s V_air - W_recorded|; without it, the median wind speed must stay below a bound
  that grows with height (:func:`wind_bound`: 40 m/s, 78 kt, up to 1000 m; 130 m/s at 10 km).
  Where V_a came from CAS, the scale is applied to the CAS (``tas_from_cas`` of the scaled CAS):
  the mapping error is in the CAS column.
- ``mach_vs_airspeed``: the recorded Mach against V_a / a(T_s) (ISA temperature at h_p without
  T_s), where V_a does not itself come from the Mach.
- ``ground_speed_vs_position``: V_G against the speed of the GPS positions over 10 s.
- ``hdot_vs_altitude_rate``: the vertical speed against the rate of the pressure altitude (times
  T_s / T_ISA, the geometric rate), or of the radio height below ``h_radio_max``, both over 10 s;
  a slope of -1 is a sign error.
- ``radio_height_vs_glide_path``: the radio height against the integrated vertical speed below
  ``h_radio_max`` (flat terrain under the path), fitted with an offset.
- ``airspeed_vs_flight_path``: the vertical speed against the airspeed along the flight path of
  the attitudes, hdot = V_a sin(gamma), with V_a scaled by each speed-unit ratio (where the record
  climbs or descends at 1.5 deg or more): a test of the airspeed's unit that needs no wind.
- ``attitude_vs_flight_path``: the pitch attitude and the vane against the flight-path angle
  gamma = asin(hdot / V_a): sin gamma = cos alpha sin theta - sin alpha cos theta cos phi (zero
  sideslip and vertical wind; Etkin & Reid sec. 4.4), tried with theta and alpha each as recorded
  and times 57.3 (a value in rad mapped as deg); and the roll attitude against the turn rate,
  tan phi = V psi' / g (coordinated turn), where the record turns.

A finding is ``certain`` when the recorded scale is contradicted far beyond the model's error and
a unit ratio (from :mod:`neurofuzzy.flight.units`, e.g. kt/m/s = 1.944) restores the agreement;
``suspect`` when the contradiction is clear but no unit explains it, or the evidence is weaker.
Thresholds were set against the valid records, where each check's statistic stays far inside
them (four JSBSim scenarios, the two synthetic flights of tests/test_compat.py and the A330
climb; in brackets the worst of them; ``PlausibilityReport.statistics`` has them per record):
fitted wind-triangle scale within 0.2 of 1 [1.00], or a median misfit against the recorded wind
below 10 m/s [1.7 m/s]; Mach over V_a / a within 0.1 of 1 [0.992]; V_G over the GPS speed
within 0.15 of 1 [0.995]; vertical-speed slope within 0.3 of 1 [0.96, the A330]; radio-height
slope within 0.3 of 1 [0.99]; the median flight-path misfit is 0.14-0.60 deg as recorded and
5.8 deg or more with theta or alpha x57.3, and a finding needs the alternative to cut it by 1.5
(certain: by 3, or with the channel within +-0.3 deg over the whole airborne record); the turn's
bank over the recorded roll attitude within 1/3..3 [0.94-0.99] where the record turns at a
10-deg bank for 10 s; the flight-path misfit with the airspeed scaled by a unit ratio (from the mapped unit)
at least 1.68 times that as recorded [the short-final scenario], and a finding needs the ratio
to cut it by 2.5 (a CAS in m/s read as kt: by 3.4 to 20).

:func:`check_plausibility` returns the findings (it never raises on a finding);
:func:`enforce_plausibility` raises one ``ValueError`` naming every certain finding and warns a
``DataWarning`` for the suspect ones. Limits: a check runs only where its channels are recorded
and the flight exercises them (``PlausibilityReport.checks`` says why one was skipped): a
straight flight does not test the roll attitude's scale, level flight not the vertical speed's;
a scale error below about 20 % passes them all (the filter's scale states and the coefficient
fits see it as a bias).
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass, field

import numpy as np

from neurofuzzy.errors import DataWarning
from neurofuzzy.flight.atmosphere import isa_temperature, speed_of_sound, tas_from_cas, cas_from_tas
from neurofuzzy.flight.units import DEG_PER_RAD, G0, KNOT, KNOWN_UNITS, RAD_PER_DEG, si_unit, to_si

__all__ = [
    "PlausibilityFinding",
    "PlausibilityReport",
    "check_plausibility",
    "enforce_plausibility",
    "wind_bound",
    "SEVERITIES",
    "CHECKS",
]

SEVERITIES = ("certain", "suspect")
CHECKS = (
    "airspeed_vs_ground_speed", "mach_vs_airspeed", "ground_speed_vs_position", "hdot_vs_altitude_rate",
    "radio_height_vs_glide_path", "attitude_vs_flight_path", "airspeed_vs_flight_path",
)
_H_RADIO_MAX = 750.0  # m: above it the radio height follows the terrain (compat's h_radio_max)
_MIN_AIRSPEED = 30.0  # m/s: slower samples (taxi, stop) are not compared
_UNIT_TOLERANCE = 0.10  # a fitted scale within 10 % of a unit ratio is that ratio
_SMALL_ANGLE = 0.3 * RAD_PER_DEG  # rad mapped as deg leaves attitudes 57x small: within +-0.3 deg
# a turn: the coordinated-turn bank atan(V psi' / g) beyond this (a crab or decrab is no turn)
_TURN_BANK = 10.0 * RAD_PER_DEG


@dataclass(frozen=True)
class PlausibilityFinding:
    """One contradiction between channels.

    Attributes:
        channel: the channel held responsible.
        check: one of :data:`CHECKS`.
        evidence: the numbers (SI, or named with their unit: ``median_wind_kt``, ...).
        cause: the likely cause, a unit or a scale (``"CAS looks like m/s mapped as kt: x1.944"``).
        severity: ``"certain"`` or ``"suspect"``.
    """

    channel: str
    check: str
    evidence: dict[str, float]
    cause: str
    severity: str

    def message(self) -> str:
        """One line: channel, check, evidence, likely cause."""
        numbers = ", ".join(f"{k} {v:.4g}" for k, v in self.evidence.items())
        return f"{self.channel}: {self.check} ({numbers}); likely cause: {self.cause}"


@dataclass(frozen=True)
class PlausibilityReport:
    """Result of :func:`check_plausibility`.

    Attributes:
        findings: the contradictions found.
        checks: for each of :data:`CHECKS`, ``"ok"``, ``"finding"`` or ``"skipped: <why>"``.
        statistics: per check that ran, its statistics as recorded (fitted scale, misfit, slope,
            ...), found or not: the margin to the thresholds.
    """

    findings: tuple[PlausibilityFinding, ...] = ()
    checks: dict[str, str] = field(default_factory=dict)
    statistics: dict[str, dict[str, float]] = field(default_factory=dict)

    @property
    def certain(self) -> list[PlausibilityFinding]:
        return [f for f in self.findings if f.severity == "certain"]

    @property
    def suspect(self) -> list[PlausibilityFinding]:
        return [f for f in self.findings if f.severity == "suspect"]


def enforce_plausibility(report: PlausibilityReport, *, source: str = "record") -> None:
    """Raise for the certain findings, warn for the suspect ones.

    Raises:
        ValueError: one message naming, for every certain finding, the channel, the check, the
            evidence and the likely cause (``source``, e.g. the file, leads it).

    Warns:
        DataWarning: the suspect findings, in one message.
    """
    if not isinstance(report, PlausibilityReport):
        raise TypeError(f"report must be a PlausibilityReport (check_plausibility), got {type(report).__name__}")
    if report.suspect:
        warnings.warn(f"{source}: implausible channel(s), not certain: "
                      + "; ".join(f.message() for f in report.suspect), DataWarning, stacklevel=2)
    if report.certain:
        raise ValueError(f"{source}: channel(s) contradict each other: "
                         + "; ".join(f.message() for f in report.certain)
                         + ". Fix the unit in the FDR mapping (or the file) and read it again")


def wind_bound(height) -> np.ndarray:
    """The largest plausible horizontal wind [m/s] at ``height`` [m] (pressure altitude): 40 m/s
    (78 kt) up to 1000 m, rising linearly to 130 m/s (253 kt, the strongest jet streams) at 10 km."""
    h = np.clip(np.asarray(height, dtype=float), 1000.0, 10000.0)
    return 40.0 + 90.0 * (h - 1000.0) / 9000.0


# ----------------------------------------------------------------------------------------------
# helpers
# ----------------------------------------------------------------------------------------------


def _samples(record, name):
    ch = record[name]
    t, y = np.asarray(ch.t, float), np.asarray(ch.values, float)
    ok = np.isfinite(t) & np.isfinite(y)
    t, y = t[ok], y[ok]
    if name in ("psi", "wind_from"):
        y = np.unwrap(y)
    return t, y


def _at(record, name, t) -> np.ndarray:
    """Channel ``name`` linearly interpolated to ``t`` ``(n,)``, NaN outside its samples' span."""
    ts, ys = _samples(record, name)
    if len(ts) < 2:
        return np.full(np.shape(t), np.nan)
    out = np.interp(t, ts, ys)
    return np.where((t >= ts[0]) & (t <= ts[-1]), out, np.nan)


def _has(record, *names) -> bool:
    return all(n in record and np.count_nonzero(np.isfinite(np.asarray(record[n].values, float))) >= 2
               for n in names)


def _airborne(record, t, gear_height: float) -> np.ndarray:
    """Boolean ``(n,)``: not on the ground (wow, else radio height above the gear height + 1 m)."""
    for name, ground in (("wow", lambda v: v > 0.5), ("h_radio", lambda v: v < gear_height + 1.0)):
        if _has(record, name):
            v = _at(record, name, t)
            return ~(ground(v) & np.isfinite(v))
    return np.ones(np.shape(t), dtype=bool)


def _mapped_unit(record, name) -> str | None:
    """The file unit the mapping gave ``name`` (parsed from the channel's source: ``col [kt]``)."""
    found = re.findall(r"\[([^\]]+)\]", record[name].source or "")
    return found[0] if found and found[0] in KNOWN_UNITS else None


def _factor(unit: str) -> float:
    return float(to_si(1.0, unit) - to_si(0.0, unit))


def _unit_cause(record, name: str, scale: float, label: str | None = None) -> str | None:
    """``"<label> looks like <unit> mapped as <mapped>: x<ratio>"`` where ``scale`` (true / read)
    is within 10 % of the ratio of two units of the channel's dimension; ``None`` otherwise."""
    label = label or name
    mapped = _mapped_unit(record, name)
    si = record[name].unit
    units = [u for u in KNOWN_UNITS if _safe_si(u) == si and u != "fpm"]
    pairs = [(u, mapped) for u in units if u != mapped] if mapped else \
        [(a, b) for a in units for b in units if a != b]
    best = None
    for true_unit, read_unit in pairs:
        ratio = _factor(true_unit) / _factor(read_unit)
        error = abs(math.log(scale / ratio)) if scale > 0 else math.inf
        if error < math.log1p(_UNIT_TOLERANCE) and (best is None or error < best[0]):
            best = (error, true_unit, read_unit, ratio)
    if best is None:
        return None
    return f"{label} looks like {best[1]} mapped as {best[2]}: x{best[3]:.4g}"


def _safe_si(unit: str) -> str | None:
    try:
        return si_unit(unit)
    except ValueError:
        return None


def _stat(context: dict, check: str, **values) -> None:
    context.setdefault("statistics", {}).setdefault(check, {}).update({k: float(v) for k, v in values.items()})


def _windowed_rate(t_ref, t, y, half: float = 5.0) -> np.ndarray:
    """(y(t + half) - y(t - half)) / (2 half) at ``t_ref``, y linear between its samples ``t, y``;
    NaN where the window leaves the samples."""
    lo, hi = t_ref - half, t_ref + half
    rate = (np.interp(hi, t, y) - np.interp(lo, t, y)) / (2.0 * half)
    return np.where((lo >= t[0]) & (hi <= t[-1]), rate, np.nan)


def _slope(x, y) -> tuple[float, float]:
    """Least-squares slope of ``y = s x`` through the origin and its R^2 (about y's mean)."""
    s = float(np.sum(x * y) / np.sum(x * x))
    residual = y - s * x
    total = np.sum((y - y.mean()) ** 2)
    return s, float(1.0 - np.sum(residual**2) / total) if total > 0 else math.nan


# ----------------------------------------------------------------------------------------------
# the checks
# ----------------------------------------------------------------------------------------------


def check_plausibility(record, aircraft=None) -> PlausibilityReport:
    """Cross-check the channels of ``record`` (module docstring).

    Args:
        record: :class:`~neurofuzzy.flight.fdr.FDRRecord` (SI channels at their own rates).
        aircraft: :class:`~neurofuzzy.flight.aircraft.Aircraft`, a YAML path or ``None`` (the
            JSBSim 737): its gear height decides the ground samples without ``wow``.

    Returns:
        :class:`PlausibilityReport` (findings, and which checks ran).

    Raises:
        TypeError: ``record`` is not an FDRRecord.
    """
    from neurofuzzy.flight.aircraft import load_aircraft

    if not hasattr(record, "channels") or not hasattr(record, "meta"):
        raise TypeError(f"record must be an FDRRecord (see read_fdr), got {type(record).__name__}")
    gear_height = load_aircraft(aircraft).gear_height
    findings: list[PlausibilityFinding] = []
    checks: dict[str, str] = {}
    context: dict[str, float] = {}
    for name, check in (
        ("ground_speed_vs_position", _ground_speed_vs_position),
        ("airspeed_vs_ground_speed", _airspeed_vs_ground_speed),
        ("mach_vs_airspeed", _mach_vs_airspeed),
        ("hdot_vs_altitude_rate", _hdot_vs_altitude_rate),
        ("radio_height_vs_glide_path", _radio_height_vs_glide_path),
        ("attitude_vs_flight_path", _attitude_vs_flight_path),
        ("airspeed_vs_flight_path", _airspeed_vs_flight_path),
    ):
        outcome = check(record, gear_height, context)
        if isinstance(outcome, str):
            checks[name] = outcome
            continue
        findings += outcome
        checks[name] = "finding" if outcome else "ok"
    return PlausibilityReport(tuple(findings), {c: checks[c] for c in CHECKS}, context.get("statistics", {}))


def _ground_speed_vs_position(record, gear_height, context):
    if not _has(record, "V_G", "lat", "lon"):
        return "skipped: needs V_G, lat, lon"
    t = _samples(record, "V_G")[0]
    lat, lon = _at(record, "lat", t), _at(record, "lon", t)
    earth = 6371000.0
    north = _windowed_rate(t, t, np.nan_to_num(lat)) * earth
    east = _windowed_rate(t, t, np.nan_to_num(lon)) * earth * np.cos(np.nan_to_num(lat))
    v_gps = np.hypot(north, east)
    v_g = _at(record, "V_G", t)
    use = np.isfinite(v_gps) & np.isfinite(lat) & np.isfinite(lon) & (v_gps > _MIN_AIRSPEED) \
        & _airborne(record, t, gear_height)
    if use.sum() < 20:
        return "skipped: fewer than 20 airborne samples above 30 m/s with GPS"
    ratio = float(np.median(v_g[use] / v_gps[use]))
    context["V_G_scale"] = 1.0 / ratio
    _stat(context, "ground_speed_vs_position", V_G_over_gps_speed=ratio)
    if abs(ratio - 1.0) <= 0.15:
        return []
    cause = _unit_cause(record, "V_G", 1.0 / ratio)
    return [PlausibilityFinding("V_G", "ground_speed_vs_position",
                                {"V_G_over_gps_speed": ratio, "samples": float(use.sum())},
                                cause or f"V_G scale x{1.0 / ratio:.3g} (or the GPS positions)",
                                "certain" if cause else "suspect")]


def _air_speed_hypothesis(record, t):
    """``f(scale) -> TAS (n,)`` at ``t``: the recorded V_a with its airspeed channel scaled
    (the CAS where V_a was formed from it, else V_a itself), and the label of that channel."""
    va = _at(record, "V_a", t)
    source = record["V_a"].source or ""
    if source.startswith("TAS from CAS") and _has(record, "h_p", "T_s"):
        h_p = np.clip(_at(record, "h_p", t), -500.0, 11000.0)
        t_s = _at(record, "T_s", t)
        cas = cas_from_tas(va, h_p, t_s)
        return (lambda s: tas_from_cas(s * cas, h_p, t_s)), "CAS"
    return (lambda s: s * va), "V_a"


def _airspeed_vs_ground_speed(record, gear_height, context):
    if not _has(record, "V_a", "psi") or not (_has(record, "V_N", "V_E") or _has(record, "V_G", "drift")):
        return "skipped: needs V_a, psi and V_G, drift (or V_N, V_E)"
    t = _samples(record, "V_a")[0]
    psi = _at(record, "psi", t)
    if _has(record, "V_N", "V_E"):
        g_n, g_e = _at(record, "V_N", t), _at(record, "V_E", t)
    else:
        v_g, track = _at(record, "V_G", t), psi + _at(record, "drift", t)
        g_n, g_e = v_g * np.cos(track), v_g * np.sin(track)
    va = _at(record, "V_a", t)
    hdot = _at(record, "hdot", t) if _has(record, "hdot") else np.zeros(len(t))
    use = np.isfinite(psi + g_n + g_e + va + hdot) & (va > _MIN_AIRSPEED) & _airborne(record, t, gear_height)
    recorded_wind = _has(record, "wind_speed", "wind_from")
    if recorded_wind:
        speed, frm = _at(record, "wind_speed", t), _at(record, "wind_from", t)
        use &= np.isfinite(speed + frm)
    if use.sum() < 20:
        return "skipped: fewer than 20 airborne samples above 30 m/s"
    t, psi, g_n, g_e, va, hdot = (a[use] for a in (t, psi, g_n, g_e, va, hdot))
    airspeed, label = _air_speed_hypothesis(record, t)

    def wind(scale):
        """Horizontal wind (W_N, W_E) ``(2, n)`` if the airspeed channel had this scale."""
        tas = airspeed(scale)
        # horizontal air speed V cos(gamma), gamma = asin(hdot / V)
        horizontal = tas * np.cos(np.arcsin(np.clip(hdot / tas, -1.0, 1.0)))
        return np.stack([g_n - horizontal * np.cos(psi), g_e - horizontal * np.sin(psi)])

    scales = np.exp(np.linspace(math.log(0.1), math.log(10.0), 461))  # 1 % steps
    height = np.nanmedian(_at(record, "h_p", t)) if _has(record, "h_p") else 0.0
    bound = float(wind_bound(height))
    w1 = wind(1.0)
    median_wind = float(np.median(np.hypot(*w1)))
    evidence = {"median_wind_kt": median_wind / KNOT, "wind_bound_kt": bound / KNOT}
    if recorded_wind:
        w_rec = np.stack([-speed[use] * np.cos(frm[use]), -speed[use] * np.sin(frm[use])])
        misfit = np.array([np.median(np.hypot(*(wind(s) - w_rec))) for s in scales])
        best = float(scales[np.argmin(misfit)])
        misfit_1 = float(np.median(np.hypot(*(w1 - w_rec))))
        misfit_best = float(misfit.min())
        context["airspeed_scale"] = best
        _stat(context, "airspeed_vs_ground_speed", fitted_scale=best, misfit_recorded_wind_m_s=misfit_1,
              median_wind_m_s=median_wind)
        evidence.update(fitted_scale=best, misfit_recorded_wind_kt=misfit_1 / KNOT,
                        misfit_at_fitted_scale_kt=misfit_best / KNOT)
        if abs(best - 1.0) <= 0.2 and misfit_1 <= 10.0:
            return []
        if misfit_1 <= 10.0:
            return []
        cause = _unit_cause(record, "V_a", best, label) if label == "V_a" else _cas_cause(record, best)
        if cause and misfit_best < 0.5 * misfit_1 and abs(best - 1.0) > 0.2:
            return [PlausibilityFinding("V_a", "airspeed_vs_ground_speed", evidence, cause, "certain")]
        return [PlausibilityFinding(
            "V_a", "airspeed_vs_ground_speed", evidence,
            cause or (f"airspeed scale x{best:.3g}, or the recorded wind, heading or ground speed"
                      if abs(best - 1.0) > 0.2 else "the recorded wind, or heading or ground speed"),
            "suspect")]
    _stat(context, "airspeed_vs_ground_speed", median_wind_m_s=median_wind, wind_bound_m_s=bound)
    if median_wind <= bound:
        return []
    m_best, s_best = min((float(np.median(np.hypot(*wind(r)))), r) for r in _speed_ratios(record))
    evidence.update(best_unit_scale=s_best, median_wind_at_best_kt=m_best / KNOT)
    context["airspeed_scale"] = s_best
    cause = _unit_cause(record, "V_a", s_best, label) if label == "V_a" else _cas_cause(record, s_best)
    certain = cause is not None and m_best < 0.5 * bound and median_wind > 1.5 * bound
    return [PlausibilityFinding("V_a", "airspeed_vs_ground_speed", evidence,
                                cause or "airspeed or ground speed scale (no unit explains it)",
                                "certain" if certain else "suspect")]


def _speed_ratios(record) -> list[float]:
    """Scales (true / read) of an airspeed recorded in another speed unit (m/s, kt, km/h, ft/s)
    than the one its mapping names (all pairs where the mapping's unit is not known), those at
    least 30 % from 1 (ft/s against km/h, 1.097, is within any check's error)."""
    speeds = ("m/s", "kt", "km/h", "ft/s")
    mapped = _mapped_unit(record, "V_a")
    read_units = [mapped] if mapped in speeds else speeds
    ratios = {round(_factor(a) / _factor(b), 9) for a in speeds for b in read_units if a != b}
    return sorted(r for r in ratios if abs(math.log(r)) > math.log(1.3))


def _cas_cause(record, scale: float) -> str | None:
    """The unit cause for a CAS-derived V_a: the scale acts on the mapped CAS column's unit."""
    mapped = _mapped_unit(record, "V_a")
    units = ("m/s", "kt", "km/h", "ft/s")
    best = None
    for true_unit in units:
        for read_unit in ([mapped] if mapped else units):
            if true_unit == read_unit:
                continue
            ratio = _factor(true_unit) / _factor(read_unit)
            error = abs(math.log(scale / ratio))
            if error < math.log1p(_UNIT_TOLERANCE) and (best is None or error < best[0]):
                best = (error, true_unit, read_unit, ratio)
    return None if best is None else f"CAS looks like {best[1]} mapped as {best[2]}: x{best[3]:.4g}"


def _mach_vs_airspeed(record, gear_height, context):
    if not _has(record, "mach", "V_a") or not (_has(record, "T_s") or _has(record, "h_p")):
        return "skipped: needs mach, V_a and T_s or h_p"
    if (record["V_a"].source or "").startswith("TAS = Mach"):
        return "skipped: V_a was formed from the Mach"
    t = _samples(record, "mach")[0]
    temperature = _at(record, "T_s", t) if _has(record, "T_s") else \
        isa_temperature(np.clip(_at(record, "h_p", t), -500.0, 11000.0))
    mach, va = _at(record, "mach", t), _at(record, "V_a", t)
    use = np.isfinite(mach + va + temperature) & (va > _MIN_AIRSPEED) & (mach > 0.05) \
        & _airborne(record, t, gear_height)
    if use.sum() < 10:
        return "skipped: fewer than 10 airborne samples"
    from_airspeed = va[use] / speed_of_sound(temperature[use])
    ratio = float(np.median(mach[use] / from_airspeed))
    _stat(context, "mach_vs_airspeed", mach_over_mach_from_V_a=ratio)
    if abs(ratio - 1.0) <= 0.1:
        return []
    evidence = {"median_mach_recorded": float(np.median(mach[use])),
                "median_mach_from_V_a": float(np.median(from_airspeed)), "ratio": ratio}
    scale_va = context.get("airspeed_scale")
    # which one is wrong: the wind triangle says whether V_a's scale is off by about this ratio
    # V_a read f times too large gives ratio 1 / f, the wind triangle's scale (true / read) 1 / f too
    if scale_va is not None and abs(math.log(scale_va / ratio)) < math.log(1.3):
        label = "CAS" if (record["V_a"].source or "").startswith("TAS from CAS") else "V_a"
        cause = _cas_cause(record, ratio) if label == "CAS" else _unit_cause(record, "V_a", ratio)
        return [PlausibilityFinding("V_a", "mach_vs_airspeed", evidence,
                                    cause or f"{label} scale x{ratio:.3g} (the wind triangle agrees)",
                                    "certain" if cause else "suspect")]
    if scale_va is not None and abs(scale_va - 1.0) <= 0.2:
        return [PlausibilityFinding("mach", "mach_vs_airspeed", evidence,
                                    f"mach scale x{1.0 / ratio:.3g} (V_a agrees with the ground speed)", "certain")]
    return [PlausibilityFinding("V_a", "mach_vs_airspeed", evidence,
                                f"V_a (or mach) scale: Mach / (V_a / a) = {ratio:.3g}", "suspect")]


def _hdot_vs_altitude_rate(record, gear_height, context):
    if not _has(record, "hdot") or not (_has(record, "h_p") or _has(record, "h_radio")):
        return "skipped: needs hdot and h_p or h_radio"
    t_h, hdot_samples = _samples(record, "hdot")
    t = t_h
    hdot = _windowed_rate(t, t_h, np.cumsum(np.concatenate([[0.0], 0.5 * (hdot_samples[1:] + hdot_samples[:-1])
                                                             * np.diff(t_h)])))  # mean hdot over 10 s
    airborne = _airborne(record, t, gear_height)
    slopes = {}
    for reference in ("h_p", "h_radio"):
        if not _has(record, reference):
            continue
        t_r, y_r = _samples(record, reference)
        rate = _windowed_rate(t, t_r, y_r)
        use = np.isfinite(rate + hdot) & airborne
        if reference == "h_p" and _has(record, "T_s"):
            # geometric rate = pressure-altitude rate x T / T_ISA(h_p)
            rate = rate * _at(record, "T_s", t) / isa_temperature(np.clip(_at(record, "h_p", t), -500.0, 11000.0))
            use &= np.isfinite(rate)
        if reference == "h_radio":
            use &= _at(record, "h_radio", t) <= _H_RADIO_MAX
        if use.sum() < 20 or max(np.sqrt(np.mean(rate[use] ** 2)), np.sqrt(np.mean(hdot[use] ** 2))) < 1.0:
            continue  # level flight: nothing to compare
        slopes[reference] = _slope(rate[use], hdot[use]) + (int(use.sum()),)
        _stat(context, "hdot_vs_altitude_rate", **{f"slope_vs_d{reference}_dt": slopes[reference][0]})
    if not slopes:
        return "skipped: no 20 airborne samples climbing or descending faster than 1 m/s RMS"
    reference = "h_p" if "h_p" in slopes else "h_radio"
    s, r2, n = slopes[reference]
    context["hdot_slope"] = s
    evidence = {f"slope_hdot_vs_d{reference}_dt": s, "r2": r2, "samples": float(n)}
    if abs(s - 1.0) <= 0.3:
        return []
    if abs(s + 1.0) <= 0.3 and r2 > 0.8:
        return [PlausibilityFinding("hdot", "hdot_vs_altitude_rate", evidence,
                                    "hdot sign inverted (recorded positive down?)", "certain")]
    other = "h_radio" if reference == "h_p" else None
    if other in slopes and abs(slopes[other][0] - 1.0) <= 0.3:
        # hdot agrees with the radio height: the pressure altitude's scale is off
        # (hdot = s dh_p/dt: h_p reads 1 / s of the true height change)
        cause = _unit_cause(record, "h_p", s)
        return [PlausibilityFinding("h_p", "hdot_vs_altitude_rate",
                                    {**evidence, "slope_hdot_vs_dh_radio_dt": slopes[other][0]},
                                    cause or f"h_p scale x{s:.3g}", "certain" if cause and r2 > 0.8 else "suspect")]
    cause = _unit_cause(record, "hdot", 1.0 / s)
    if cause is None and reference == "h_p":
        alternative = _unit_cause(record, "h_p", s)
        cause = f"hdot scale x{1.0 / s:.3g}" + (f", or {alternative}" if alternative else "")
        return [PlausibilityFinding("hdot", "hdot_vs_altitude_rate", evidence, cause, "suspect")]
    return [PlausibilityFinding("hdot", "hdot_vs_altitude_rate", evidence,
                                cause or f"hdot scale x{1.0 / s:.3g}", "certain" if cause and r2 > 0.8 else "suspect")]


def _radio_height_vs_glide_path(record, gear_height, context):
    if not _has(record, "h_radio", "hdot"):
        return "skipped: needs h_radio and hdot"
    t, h = _samples(record, "h_radio")
    t_h, hdot = _samples(record, "hdot")
    use = (h <= _H_RADIO_MAX) & _airborne(record, t, gear_height) & (t >= t_h[0]) & (t <= t_h[-1])
    if use.sum() < 20:
        return "skipped: fewer than 20 airborne radio heights below 750 m"
    t, h = t[use], h[use]
    # z(t) = integral of hdot (trapezoids on the hdot samples, linear between them)
    fine = np.union1d(t_h, t)
    rate = np.interp(fine, t_h, hdot)
    z_fine = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(fine))])
    z = np.interp(t, fine, z_fine)
    if np.ptp(z) < 30.0:
        return "skipped: the integrated vertical speed changes by less than 30 m"
    s, r2 = _slope(z - z.mean(), h - h.mean())
    _stat(context, "radio_height_vs_glide_path", slope=s, r2=r2)
    evidence = {"slope_h_radio_vs_integrated_hdot": s, "r2": r2, "samples": float(len(t))}
    if abs(s - 1.0) <= 0.3:
        return []
    hdot_slope = context.get("hdot_slope")
    if hdot_slope is not None and abs(math.log(abs(s * hdot_slope))) < math.log(1.3):
        return []  # hdot itself is off by this factor: reported by hdot_vs_altitude_rate
    cause = _unit_cause(record, "h_radio", 1.0 / s)  # h_radio reads s times the true change
    return [PlausibilityFinding("h_radio", "radio_height_vs_glide_path", evidence,
                                cause or f"h_radio scale x{1.0 / s:.3g}, or terrain under the path",
                                "certain" if cause and r2 > 0.9 else "suspect")]


def _attitude_vs_flight_path(record, gear_height, context):
    findings = []
    outcome = []
    if _has(record, "theta", "alpha", "hdot", "V_a"):
        found = _pitch_scale(record, gear_height, context)
        if isinstance(found, str):
            outcome.append(found)
        else:
            findings += found
    else:
        outcome.append("pitch: needs theta, alpha, hdot, V_a")
    if _has(record, "phi", "psi", "V_a"):
        found = _roll_scale(record, gear_height, context)
        if isinstance(found, str):
            outcome.append(found)
        else:
            findings += found
    else:
        outcome.append("roll: needs phi, psi, V_a")
    if not findings and len(outcome) == 2:
        return "skipped: " + "; ".join(outcome)
    return findings


def _pitch_scale(record, gear_height, context):
    t = _samples(record, "alpha")[0]
    theta, alpha = _at(record, "theta", t), _at(record, "alpha", t)
    phi = _at(record, "phi", t) if _has(record, "phi") else np.zeros(len(t))
    hdot, va = _at(record, "hdot", t), _at(record, "V_a", t)
    use = np.isfinite(theta + alpha + phi + hdot + va) & (va > _MIN_AIRSPEED) & _airborne(record, t, gear_height)
    if use.sum() < 30:
        return "pitch: fewer than 30 airborne samples"
    theta, alpha, phi, hdot, va = (a[use] for a in (theta, alpha, phi, hdot, va))
    gamma = np.arcsin(np.clip(hdot / va, -1.0, 1.0))

    def misfit(s_theta, s_alpha):
        th, al = s_theta * theta, s_alpha * alpha
        # sin gamma = cos alpha sin theta - sin alpha cos theta cos phi   (zero sideslip)
        predicted = np.arcsin(np.clip(np.cos(al) * np.sin(th) - np.sin(al) * np.cos(th) * np.cos(phi), -1, 1))
        return float(np.median(np.abs(predicted - gamma)))

    trials = {(a, b): misfit(a, b) for a in (1.0, DEG_PER_RAD) for b in (1.0, DEG_PER_RAD)}
    (s_theta, s_alpha), best = min(trials.items(), key=lambda kv: kv[1])
    as_recorded = trials[(1.0, 1.0)]
    _stat(context, "attitude_vs_flight_path", flight_path_misfit_deg=as_recorded * DEG_PER_RAD,
          best_other_misfit_deg=min(v for k, v in trials.items() if k != (1.0, 1.0)) * DEG_PER_RAD)
    findings = []
    context["attitude_scaled"] = (s_theta, s_alpha) != (1.0, 1.0) and best < as_recorded / 1.5
    for name, scale, values in (("theta", s_theta, theta), ("alpha", s_alpha, alpha)):
        small = float(np.max(np.abs(values))) < _SMALL_ANGLE
        evidence = {"max_abs_deg_as_recorded": float(np.max(np.abs(values))) * DEG_PER_RAD,
                    "flight_path_misfit_deg_as_recorded": as_recorded * DEG_PER_RAD}
        if scale != 1.0 and best < as_recorded / 1.5:
            # the flight path prefers this channel x57.3
            evidence[f"flight_path_misfit_deg_{name}_x57"] = best * DEG_PER_RAD
            cause = _unit_cause(record, name, scale) or f"{name} scale x{scale:.3g}"
            certain = small or best < as_recorded / 3.0
            findings.append(PlausibilityFinding(name, "attitude_vs_flight_path", evidence, cause,
                                                "certain" if certain else "suspect"))
        elif small:
            findings.append(PlausibilityFinding(
                name, "attitude_vs_flight_path", evidence,
                f"{name} within +-0.3 deg over the whole airborne record: in rad mapped as deg "
                f"(x{DEG_PER_RAD:.4g})?", "suspect"))
    return findings


def _roll_scale(record, gear_height, context):
    t = _samples(record, "phi")[0]
    t_psi, psi = _samples(record, "psi")
    turn = _windowed_rate(t, t_psi, psi, half=3.0)  # psi' [rad/s]
    phi, va = _at(record, "phi", t), _at(record, "V_a", t)
    use = np.isfinite(turn + phi + va) & (va > _MIN_AIRSPEED) & _airborne(record, t, gear_height)
    # tan phi = V psi' / g  (coordinated turn)
    bank = np.arctan(va * turn / G0)
    turning = use & (np.abs(bank) > _TURN_BANK)
    seconds = turning.sum() / record["phi"].rate_hz
    if seconds < 10.0:
        return "roll: the record does not turn (10 s at the turn rate of a 10-deg bank)"
    # bank of the turn against the recorded roll attitude, where the record turns
    scale = float(np.median(np.abs(bank[turning])) / max(float(np.median(np.abs(phi[turning]))), 1e-9))
    evidence = {"max_abs_deg_as_recorded": float(np.max(np.abs(phi[use]))) * DEG_PER_RAD,
                "median_turn_bank_deg": float(np.median(np.abs(bank[turning]))) * DEG_PER_RAD,
                "turn_bank_over_phi": scale, "turning_s": float(seconds)}
    _stat(context, "attitude_vs_flight_path", turn_bank_over_phi=scale)
    if 1.0 / 3.0 <= scale <= 3.0:
        return []
    cause = _unit_cause(record, "phi", scale)
    return [PlausibilityFinding("phi", "attitude_vs_flight_path", evidence,
                                cause or f"phi scale x{scale:.3g}, or a sideslipping (uncoordinated) turn",
                                "certain" if cause else "suspect")]


def _airspeed_vs_flight_path(record, gear_height, context):
    """The airspeed against the climb or descent: hdot = V_a sin(gamma_a), gamma_a from the
    attitudes and the vane (zero sideslip and vertical wind), tried with the airspeed channel
    scaled by each speed-unit ratio; independent of the ground speed and the recorded wind."""
    if not _has(record, "theta", "alpha", "hdot", "V_a"):
        return "skipped: needs theta, alpha, hdot, V_a"
    if context.get("attitude_scaled"):
        return "skipped: the attitudes' own scale is off (attitude_vs_flight_path)"
    t = _samples(record, "alpha")[0]
    theta, alpha, hdot, va = (_at(record, n, t) for n in ("theta", "alpha", "hdot", "V_a"))
    phi = _at(record, "phi", t) if _has(record, "phi") else np.zeros(len(t))
    use = np.isfinite(theta + alpha + phi + hdot + va) & (va > _MIN_AIRSPEED) & _airborne(record, t, gear_height)
    if use.sum() < 30:
        return "skipped: fewer than 30 airborne samples"
    t, theta, alpha, phi, hdot = (a[use] for a in (t, theta, alpha, phi, hdot))
    # sin gamma_a = cos alpha sin theta - sin alpha cos theta cos phi
    gamma = np.arcsin(np.clip(np.cos(alpha) * np.sin(theta) - np.sin(alpha) * np.cos(theta) * np.cos(phi), -1, 1))
    if np.median(np.abs(gamma)) < 1.5 * RAD_PER_DEG:
        return "skipped: level flight (median flight-path angle below 1.5 deg)"
    airspeed, label = _air_speed_hypothesis(record, t)

    def misfit(scale):
        return float(np.median(np.abs(np.arcsin(np.clip(hdot / airspeed(scale), -1.0, 1.0)) - gamma)))

    as_recorded = misfit(1.0)
    best, scale = min((misfit(r), r) for r in _speed_ratios(record))
    _stat(context, "airspeed_vs_flight_path", misfit_deg=as_recorded * DEG_PER_RAD,
          best_unit_misfit_deg=best * DEG_PER_RAD, best_unit_scale=scale)
    if best >= as_recorded / 2.5:
        return []
    evidence = {"flight_path_misfit_deg_as_recorded": as_recorded * DEG_PER_RAD,
                "flight_path_misfit_deg_scaled": best * DEG_PER_RAD, "scale": scale}
    cause = _cas_cause(record, scale) if label == "CAS" else _unit_cause(record, "V_a", scale)
    # the wind triangle with the recorded wind is the stronger test: where it found the scale
    # right, this is the vane or a vertical wind
    contradicted = abs(context.get("airspeed_scale", scale) - 1.0) <= 0.2
    certain = cause is not None and best < as_recorded / 3.0 and best < RAD_PER_DEG and not contradicted
    return [PlausibilityFinding("V_a", "airspeed_vs_flight_path", evidence,
                                cause or f"{label} scale x{scale:.4g}", "certain" if certain else "suspect")]
