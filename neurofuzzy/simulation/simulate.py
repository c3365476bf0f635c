"""JSBSim landing in a scripted wind -> (FDR table, truth table).

A scenario (``configs/scenarios/*.yaml``, parsed by :func:`load_scenario` into typed
dataclasses) sets the runway, the approach, the wind field (:mod:`neurofuzzy.simulation.wind`), the
pilot (:mod:`neurofuzzy.simulation.pilot`), the sampling of the true derivatives
(:mod:`neurofuzzy.simulation.wind_tunnel`) and the recorder (an opaque mapping handed to
``RecorderConfig.from_dict``). Files use feet, knots and degrees in keys that say so; inside,
SI and radians.

Initialisation (notes/jsbsim-737.md pitfall 2): the crab angle and the air-relative path angle
that put the ground track on the runway heading and the ground path on the glide path are
solved for the start wind; the aircraft is trimmed longitudinally in still air at that heading
and path angle, then re-initialised with the wind and the ground-relative body velocities.

Truth rows are aligned on JSBSim's step structure: ``FGFDMExec::Run`` first integrates the state
(Propagate), then computes the auxiliary values (alpha, qbar, ...), the FCS, the engines, the
forces and moments and the accelerations at the new state. Each row therefore holds everything
read after one ``run()``, with the pilot's commands and the wind set before it. Specific forces
are computed from the same step's forces (``accelerations/N*`` lag one step).

The aircraft is the scenario's ``aircraft`` config (``configs/aircraft/737.yaml`` by default, or
``787-8.yaml``): its ``jsbsim_model`` in the project's JSBSim root
(:mod:`neurofuzzy.simulation.jsbsim_root`), its flap table and gear height. Fuel is frozen
(``jsbsim_root.open_fdm``): mass, CG and inertia stay those of the config for the whole flight.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from neurofuzzy._paths import CONFIG_DIR
from neurofuzzy.config import ConfigError, from_mapping, read_yaml
from neurofuzzy.flight.aircraft import load_aircraft
from neurofuzzy.flight.frames import ned_to_body, runway_components
from neurofuzzy.simulation.jsbsim_root import FLAP_POSITION, flap_settings, open_fdm, surface_gearing
from neurofuzzy.simulation.pilot import Controls, Pilot, PilotConfig, PilotInput
from neurofuzzy.simulation.recorder import RecorderConfig, record
from neurofuzzy.flight.units import FOOT, KNOT
from neurofuzzy.simulation.wind import WindConfig, WindField
from neurofuzzy.simulation.wind_tunnel import true_derivatives

__all__ = [
    "simulate",
    "fly",
    "load_scenario",
    "landing_summary",
    "sample_derivatives",
    "Scenario",
    "RunwayConfig",
    "ApproachConfig",
    "DerivativeSampling",
    "SCENARIO_DIR",
]

SCENARIO_DIR = CONFIG_DIR / "scenarios"

_LBF = 4.4482216152605
_PSF = 47.88025898
_SLUG = 14.59390294
_SLUG_FT3 = _SLUG / FOOT**3
# WGS-84 (NIMA TR8350.2): semi-major axis [m], first eccentricity squared
_WGS84_A = 6378137.0
_WGS84_E2 = 6.69437999014e-3


@dataclass(frozen=True)
class RunwayConfig:
    """Runway: landing direction [deg true], threshold position (geodetic) and elevation."""

    heading_deg: float = 53.0
    threshold_lat_deg: float = 22.3
    threshold_lon_deg: float = 113.9
    elevation_ft: float = 0.0


@dataclass(frozen=True)
class ApproachConfig:
    """ILS approach: start height (main gear, AGL), glide path, aim point past the threshold,
    approach speed, landing flap angle (within the aircraft config's ``flap_table``: the 737's
    landing detents are 30 and 40 deg, the 787-8 model's flap runs to 35 deg) and the end of the
    run after touchdown."""

    start_height_ft: float = 1500.0
    glide_path_deg: float = 3.0
    aim_point_m: float = 300.0
    airspeed_kt: float = 140.0
    flaps_deg: float = 30.0
    lateral_offset_m: float = 0.0
    rollout_s: float = 10.0
    max_time_s: float = 400.0
    rate_hz: float = 120.0

    def __post_init__(self):
        if not 20.0 <= self.flaps_deg <= 40.0:
            raise ValueError(f"approach.flaps_deg must be within 20..40 deg (landing flaps), got {self.flaps_deg!r}")
        if not self.rate_hz >= 40.0:
            raise ValueError(f"approach.rate_hz must be >= 40 Hz, got {self.rate_hz!r}")
        if not 0.5 <= self.glide_path_deg <= 6.0:
            raise ValueError(f"approach.glide_path_deg must be within 0.5..6 deg, got {self.glide_path_deg!r}")


@dataclass(frozen=True)
class DerivativeSampling:
    """True local derivatives by the virtual wind tunnel every ``interval_s`` of airborne flight."""

    interval_s: float = 1.0
    enabled: bool = True

    def __post_init__(self):
        if not self.interval_s > 0:
            raise ValueError(f"derivatives.interval_s must be positive, got {self.interval_s!r}")


@dataclass(frozen=True)
class Scenario:
    """A landing scenario (see ``configs/scenarios/*.yaml``)."""

    name: str
    description: str = ""
    aircraft: str = "aircraft/737.yaml"
    seed: int = 0
    runway: RunwayConfig = field(default_factory=RunwayConfig)
    approach: ApproachConfig = field(default_factory=ApproachConfig)
    wind: WindConfig = field(default_factory=WindConfig)
    pilot: PilotConfig = field(default_factory=PilotConfig)
    derivatives: DerivativeSampling = field(default_factory=DerivativeSampling)
    recorder: dict = field(default_factory=dict)
    source: str = ""

    @property
    def aircraft_path(self) -> Path:
        """The aircraft YAML (relative paths are relative to the top-level ``configs/``)."""
        path = Path(self.aircraft)
        return path if path.is_absolute() else CONFIG_DIR / path


def load_scenario(path_or_dict: str | Path | dict | Scenario) -> Scenario:
    """Scenario from a YAML file, a built-in name (``"crosswind_landing"``), a member of the
    family of natural flights (``"natural:17"``, :mod:`neurofuzzy.simulation.family`) or a
    mapping.

    Unknown keys and wrong types raise ``ValueError``/``TypeError`` naming the key path
    (``wind.turbulence.wind_20ft_kt``) and the file.
    """
    if isinstance(path_or_dict, Scenario):
        return path_or_dict
    if isinstance(path_or_dict, str) and path_or_dict.startswith("natural:"):
        from neurofuzzy.simulation.family import natural_flight  # the family builds on this module

        number = path_or_dict[len("natural:"):]
        if not number.isdigit():
            raise ValueError(f"scenario {path_or_dict!r}: a natural flight is 'natural:<seed>' with a "
                             "non-negative integer seed")
        return natural_flight(int(number)).scenario
    if isinstance(path_or_dict, dict):
        raw, source = path_or_dict, "<scenario mapping>"
    elif isinstance(path_or_dict, (str, Path)):
        path = Path(path_or_dict)
        if not path.is_file() and (SCENARIO_DIR / f"{path_or_dict}.yaml").is_file():
            path = SCENARIO_DIR / f"{path_or_dict}.yaml"
        if not path.is_file():
            builtin = sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))
            raise FileNotFoundError(f"scenario {path_or_dict!s} not found (built-in scenarios: {builtin})")
        raw = read_yaml(path, "scenario")
        source = str(path)
    else:
        raise TypeError(f"scenario must be a path, a mapping or a Scenario, got {type(path_or_dict).__name__}")
    if isinstance(raw, dict) and "source" in raw:
        raise ValueError(f"{source}: source: not a scenario key (the loader records the file)")
    try:
        scenario = from_mapping(Scenario, raw, "")
    except ConfigError as exc:
        raise type(exc)(f"{source}: {exc}") from exc
    return dataclasses.replace(scenario, source=source)


# --- geometry ---------------------------------------------------------------------------------

class _RunwayFrame:
    """Flat-earth runway coordinates about the threshold (WGS-84 radii of curvature there)."""

    def __init__(self, runway: RunwayConfig):
        self.lat0 = math.radians(runway.threshold_lat_deg)
        self.lon0 = math.radians(runway.threshold_lon_deg)
        self.heading = math.radians(runway.heading_deg)
        s2 = math.sin(self.lat0) ** 2
        # meridian radius M = a (1 - e^2) / (1 - e^2 sin^2 lat)^1.5, prime vertical N = a / sqrt(...)
        self.r_north = _WGS84_A * (1.0 - _WGS84_E2) / (1.0 - _WGS84_E2 * s2) ** 1.5
        self.r_east = _WGS84_A / math.sqrt(1.0 - _WGS84_E2 * s2) * math.cos(self.lat0)
        self.c, self.s = math.cos(self.heading), math.sin(self.heading)

    def north_east(self, lat, lon):
        """(x_N, y_E) [m] from the threshold for geodetic lat, lon [rad] (arrays or floats)."""
        return (lat - self.lat0) * self.r_north, (lon - self.lon0) * self.r_east

    def runway(self, x_n, y_e):
        """(x along the landing direction, y right of the centre line) [m]."""
        return x_n * self.c + y_e * self.s, -x_n * self.s + y_e * self.c

    def lat_lon(self, x, y):
        """Geodetic lat, lon [rad] of runway coordinates x, y [m]."""
        x_n, y_e = x * self.c - y * self.s, x * self.s + y * self.c
        return self.lat0 + x_n / self.r_north, self.lon0 + y_e / self.r_east


# --- JSBSim property groups ----------------------------------------------------------------------

# integrated state (Propagate, first in FGFDMExec::Run)
_STATE = (
    "simulation/sim-time-sec", "position/lat-geod-rad", "position/long-gc-rad", "position/h-agl-ft",
    "velocities/u-fps", "velocities/v-fps", "velocities/w-fps",
    "velocities/v-north-fps", "velocities/v-east-fps", "velocities/v-down-fps",
    "velocities/p-rad_sec", "velocities/q-rad_sec", "velocities/r-rad_sec",
    "attitude/phi-rad", "attitude/theta-rad", "attitude/psi-rad",
)
# computed in the same run() from that state: auxiliary, atmosphere, wind, FCS, engines, forces
_AUX = (
    "aero/alpha-rad", "aero/beta-rad", "velocities/vt-fps", "velocities/vc-kts", "velocities/mach",
    "aero/qbar-psf", "aero/alphadot-rad_sec", "aero/betadot-rad_sec", "aero/h_b-mac-ft",
    "atmosphere/total-wind-north-fps", "atmosphere/total-wind-east-fps", "atmosphere/total-wind-down-fps",
    "atmosphere/rho-slugs_ft3", "atmosphere/T-R", "atmosphere/pressure-altitude",
    "fcs/elevator-pos-rad", "fcs/left-aileron-pos-rad", "fcs/rudder-pos-rad", FLAP_POSITION,
    "propulsion/engine[0]/thrust-lbs", "propulsion/engine[1]/thrust-lbs",
    "propulsion/engine[0]/n1", "propulsion/engine[1]/n1", "propulsion/engine[0]/n2", "propulsion/engine[1]/n2",
    "forces/fbx-aero-lbs", "forces/fby-aero-lbs", "forces/fbz-aero-lbs",
    "moments/l-aero-lbsft", "moments/m-aero-lbsft", "moments/n-aero-lbsft",
    "forces/fbx-prop-lbs", "forces/fby-prop-lbs", "forces/fbz-prop-lbs",
    "forces/fbx-gear-lbs", "forces/fby-gear-lbs", "forces/fbz-gear-lbs",
    "accelerations/pdot-rad_sec2", "accelerations/qdot-rad_sec2", "accelerations/rdot-rad_sec2",
    "inertia/mass-slugs", "gear/unit[0]/WOW", "gear/unit[1]/WOW", "gear/unit[2]/WOW",
    "gear/unit[1]/AGL-ft", "gear/unit[2]/AGL-ft",
    "metrics/Sw-sqft", "metrics/bw-ft", "metrics/cbarw-ft",
)
_COMMANDS = (
    "fcs/elevator-cmd-norm", "fcs/aileron-cmd-norm", "fcs/rudder-cmd-norm",
    "fcs/throttle-cmd-norm[0]", "fcs/throttle-cmd-norm[1]",
    "fcs/left-brake-cmd-norm", "fcs/right-brake-cmd-norm", "fcs/spoiler-cmd-norm", "fcs/steer-cmd-norm",
    "atmosphere/wind-north-fps", "atmosphere/wind-east-fps", "atmosphere/wind-down-fps",
    "atmosphere/gust-north-fps", "atmosphere/gust-east-fps", "atmosphere/gust-down-fps",
)


class _Nodes:
    """Cached property nodes of one group (``get_double_value`` per node; no name lookups)."""

    def __init__(self, fdm, names):
        manager = fdm.get_property_manager()
        self.get = [manager.get_node(n, False).get_double_value for n in names]
        self.set = [manager.get_node(n, False).set_double_value for n in names]

    def read_into(self, row: np.ndarray) -> list[float]:
        """Fill ``row`` and return the values as Python floats (cheaper scalar arithmetic)."""
        values = [get() for get in self.get]
        row[:] = values
        return values


def _solve_crab(v_air: float, wind_ned, heading: float, glide_path: float):
    """Crab heading and air-relative path angle for a ground track along ``heading`` descending
    at ``glide_path`` below the horizon, in the wind ``wind_ned`` (air velocity, NED, m/s).

    Air velocity a = V (cos g cos psi, cos g sin psi, -sin g) with ground velocity a + W:
    cross-track  V cos g sin(psi - psi_rwy) + W_right = 0,
    path         -(V_D) = tan(glide_path) * along-track ground speed.
    Solved by fixed-point iteration (converges in a few steps for |W| << V).
    """
    w_n, w_e, w_d = wind_ned
    along_w = w_n * math.cos(heading) + w_e * math.sin(heading)
    right_w = -w_n * math.sin(heading) + w_e * math.cos(heading)
    gamma_a = -glide_path
    crab = 0.0
    for _ in range(20):
        v_h = v_air * math.cos(gamma_a)
        if abs(right_w) >= v_h:
            raise ValueError(f"crosswind {right_w:.1f} m/s exceeds the horizontal airspeed {v_h:.1f} m/s")
        crab = math.asin(-right_w / v_h)
        ground_along = v_h * math.cos(crab) + along_w
        # climb rate of the ground path = V sin(gamma_a) - W_D = -tan(gs) * ground_along
        gamma_a = math.asin((w_d - math.tan(glide_path) * ground_along) / v_air)
    return heading + crab, gamma_a


def _initialise(fdm, scenario: Scenario, frame: _RunwayFrame, wind: WindField, gearing, aircraft):
    """Position, trim and re-initialise with wind (module docstring); returns (trim, theta)."""
    ap = scenario.approach
    gear_height = aircraft.gear_height
    gs = math.radians(ap.glide_path_deg)
    h0 = ap.start_height_ft * FOOT + gear_height
    x0 = ap.aim_point_m - (h0 - gear_height) / math.tan(gs)
    y0 = ap.lateral_offset_m
    lat, lon = frame.lat_lon(x0, y0)
    fdm["ic/terrain-elevation-ft"] = scenario.runway.elevation_ft
    fdm["ic/lat-geod-rad"] = lat
    fdm["ic/long-gc-rad"] = lon
    fdm["ic/h-agl-ft"] = h0 / FOOT
    fdm["ic/vc-kts"] = ap.airspeed_kt
    v_air = fdm["ic/vt-fps"] * FOOT
    w0 = tuple(float(c) for c in wind.mean(x0, y0, h0))
    psi, gamma_a = _solve_crab(v_air, w0, frame.heading, gs)
    flaps = flap_settings(aircraft.jsbsim_model, aircraft.flap_table, math.radians(ap.flaps_deg))
    for name, value in (*flaps.items(), ("gear/gear-cmd-norm", 1.0), ("gear/gear-pos-norm", 1.0)):
        fdm[name] = value
    fdm["ic/psi-true-rad"] = psi
    fdm["ic/gamma-rad"] = gamma_a
    fdm.run_ic()
    fdm["propulsion/set-running"] = -1
    fdm.do_trim(0)
    theta = fdm["attitude/theta-rad"]
    de = fdm["fcs/elevator-pos-rad"]
    throttle = fdm["fcs/throttle-cmd-norm[0]"]
    # move the trim into the elevator command (the pilot commands the total surface position)
    fdm["fcs/pitch-trim-cmd-norm"] = 0.0
    fdm["fcs/elevator-cmd-norm"] = de / gearing["de"]
    # re-initialise with the wind and ground-relative body velocities
    air_ned = v_air * np.array([math.cos(gamma_a) * math.cos(psi), math.cos(gamma_a) * math.sin(psi),
                                -math.sin(gamma_a)])
    uvw = ned_to_body(0.0, theta, psi) @ (air_ned + np.array(w0))
    # horizontal IC wind as magnitude and the direction the air moves TO (ic/vw-north-fps and
    # ic/vw-down-fps do not reach the winds model in JSBSim 1.3.3); the vertical wind enters with
    # the first step's atmosphere/wind-down-fps
    fdm["ic/vw-mag-fps"] = math.hypot(w0[0], w0[1]) / FOOT
    fdm["ic/vw-dir-deg"] = math.degrees(math.atan2(w0[1], w0[0]))
    fdm["ic/theta-rad"], fdm["ic/phi-rad"], fdm["ic/psi-true-rad"] = theta, 0.0, psi
    fdm["ic/u-fps"], fdm["ic/v-fps"], fdm["ic/w-fps"] = (float(c) / FOOT for c in uvw)
    fdm["ic/p-rad_sec"] = fdm["ic/q-rad_sec"] = fdm["ic/r-rad_sec"] = 0.0
    fdm.run_ic()
    return Controls(de=de, throttle=throttle), theta


def fly(scenario: Scenario | str | Path | dict) -> pd.DataFrame:
    """Fly a scenario and return the truth table (docs/interfaces.md "Truth table").

    Returns a DataFrame of ``N`` rows at ``approach.rate_hz`` from the start through touchdown
    and ``approach.rollout_s`` of rollout, with ``attrs``: ``scenario``, ``runway_heading`` [rad],
    ``touchdown_time`` [s] (first main-gear weight on wheels), ``seed``, ``aircraft`` (YAML path),
    ``derivatives`` (DataFrame, one row per sampled airborne instant), ``phases`` (pilot phase
    start times [s]). Raises ``RuntimeError`` if no touchdown happens within
    ``approach.max_time_s``.
    """
    scenario = load_scenario(scenario)
    aircraft = load_aircraft(scenario.aircraft_path)
    ap = scenario.approach
    dt = 1.0 / ap.rate_hz
    fdm = open_fdm(aircraft.jsbsim_model, dt)
    gearing = surface_gearing(aircraft.jsbsim_model)
    frame = _RunwayFrame(scenario.runway)
    wind = WindField(scenario.wind, runway_heading=frame.heading, seed=scenario.seed)
    trim, theta0 = _initialise(fdm, scenario, frame, wind, gearing, aircraft)
    pilot = Pilot(scenario.pilot, runway_heading=frame.heading, glide_path=math.radians(ap.glide_path_deg),
                  aim_point=ap.aim_point_m, airspeed=ap.airspeed_kt * KNOT, trim=trim, trim_theta=theta0)

    state, aux, cmd = _Nodes(fdm, _STATE), _Nodes(fdm, _AUX), _Nodes(fdm, _COMMANDS)
    n_max = int(round(ap.max_time_s / dt)) + 1
    s_log = np.empty((n_max, len(_STATE)))
    a_log = np.empty((n_max, len(_AUX)))
    ia = {n: i for i, n in enumerate(_AUX)}
    i_vc, i_vt = ia["velocities/vc-kts"], ia["velocities/vt-fps"]
    i_g1, i_g2 = ia["gear/unit[1]/AGL-ft"], ia["gear/unit[2]/AGL-ft"]
    i_w0, i_w1, i_w2 = ia["gear/unit[0]/WOW"], ia["gear/unit[1]/WOW"], ia["gear/unit[2]/WOW"]
    set_cmd = cmd.set
    # the current state and its auxiliary values (after run_ic, then after each step)
    row = state.read_into(np.empty(len(_STATE)))
    prev = aux.read_into(np.empty(len(_AUX)))
    touchdown_step = None
    n = 0
    for k in range(n_max):
        t, lat, lon, h_ft = row[0], row[1], row[2], row[3]
        x_n, y_e = frame.north_east(lat, lon)
        x, y = frame.runway(x_n, y_e)
        h = h_ft * FOOT
        v_n, v_e, v_d = row[7] * FOOT, row[8] * FOOT, row[9] * FOOT
        w_mean = wind.mean(x, y, h)
        w_gust = wind.discrete_gusts(x)
        w_turb = wind.turbulence(h, prev[i_vt] * FOOT, dt, mean_wind=(float(w_mean[0]), float(w_mean[1])))
        controls = pilot(PilotInput(
            t=t, x=x, y=y, h=h, h_gear=min(prev[i_g1], prev[i_g2]) * FOOT,
            x_dot=v_n * frame.c + v_e * frame.s, y_dot=-v_n * frame.s + v_e * frame.c, hdot=-v_d,
            V_cas=prev[i_vc] * KNOT, theta=row[14], phi=row[13], psi=row[15],
            p=row[10], q=row[11], r=row[12],
            wow_main=bool(prev[i_w1] or prev[i_w2]), wow_nose=bool(prev[i_w0]),
        ))
        values = (
            controls.de / gearing["de"], controls.da / gearing["da"], controls.dr / gearing["dr"],
            controls.throttle, controls.throttle, controls.brake, controls.brake,
            controls.spoiler, controls.steer,
            # mean wind into atmosphere/wind-*, discrete gusts + turbulence into atmosphere/gust-*
            float(w_mean[0]) / FOOT, float(w_mean[1]) / FOOT, float(w_mean[2]) / FOOT,
            (float(w_gust[0]) + w_turb[0]) / FOOT, (float(w_gust[1]) + w_turb[1]) / FOOT,
            (float(w_gust[2]) + w_turb[2]) / FOOT,
        )
        for setter, value in zip(set_cmd, values):
            setter(value)
        fdm.run()
        row = state.read_into(s_log[k])
        prev = aux.read_into(a_log[k])
        n = k + 1
        if touchdown_step is None and (prev[i_w1] or prev[i_w2]):
            touchdown_step = k
        if touchdown_step is not None and (k - touchdown_step) * dt >= ap.rollout_s:
            break
    if touchdown_step is None:
        raise RuntimeError(
            f"scenario {scenario.name!r}: no main-gear touchdown within approach.max_time_s = {ap.max_time_s} s"
        )
    truth = _truth_table(s_log[:n], a_log[:n], frame, aircraft)
    truth.attrs.update(
        scenario=scenario.name,
        runway_heading=frame.heading,
        touchdown_time=float(truth["t"].iloc[touchdown_step]),
        seed=scenario.seed,
        aircraft=str(scenario.aircraft_path),
        phases=dict(pilot.phase_times),
        field_elevation=scenario.runway.elevation_ft * FOOT,
    )
    if aircraft.type is not None:
        truth.attrs["aircraft_type"] = aircraft.type
    truth.attrs["derivatives"] = sample_derivatives(truth, scenario, aircraft)
    return truth


def _truth_table(s: np.ndarray, a: np.ndarray, frame: _RunwayFrame, aircraft) -> pd.DataFrame:
    """Truth columns in SI from the logged property groups ``s (N, n_state)``, ``a (N, n_aux)``."""
    S = {n: s[:, i] for i, n in enumerate(_STATE)}
    A = {n: a[:, i] for i, n in enumerate(_AUX)}
    qbar_psf = A["aero/qbar-psf"]
    area, span, chord = A["metrics/Sw-sqft"], A["metrics/bw-ft"], A["metrics/cbarw-ft"]
    qs = qbar_psf * area
    x_n, y_e = frame.north_east(S["position/lat-geod-rad"], S["position/long-gc-rad"])
    w_n, w_e, w_d = (A[f"atmosphere/total-wind-{c}-fps"] * FOOT for c in ("north", "east", "down"))
    w_x, w_y, w_z = runway_components(w_n, w_e, w_d, frame.heading)
    mass_slug = A["inertia/mass-slugs"]
    # specific force at the CG: (F_aero + F_prop + F_gear) / m  (body axes)
    spec = {
        ax: (A[f"forces/fb{ax}-aero-lbs"] + A[f"forces/fb{ax}-prop-lbs"] + A[f"forces/fb{ax}-gear-lbs"])
        / mass_slug * FOOT
        for ax in ("x", "y", "z")
    }
    with np.errstate(divide="ignore", invalid="ignore"):
        coeffs = {
            # Cx = X/(qbar S), Cy = Y/(qbar S), CN = -Z/(qbar S)   (body axes, about the CG)
            "Cx": A["forces/fbx-aero-lbs"] / qs,
            "Cy": A["forces/fby-aero-lbs"] / qs,
            "CN": -A["forces/fbz-aero-lbs"] / qs,
            # Cl = L/(qbar S b), Cm = M/(qbar S cbar), Cn = N/(qbar S b)
            "Cl": A["moments/l-aero-lbsft"] / (qs * span),
            "Cm": A["moments/m-aero-lbsft"] / (qs * chord),
            "Cn": A["moments/n-aero-lbsft"] / (qs * span),
        }
    h = S["position/h-agl-ft"] * FOOT
    cols = {
        "t": S["simulation/sim-time-sec"],
        "alpha": A["aero/alpha-rad"], "beta": A["aero/beta-rad"], "V": A["velocities/vt-fps"] * FOOT,
        "p": S["velocities/p-rad_sec"], "q": S["velocities/q-rad_sec"], "r": S["velocities/r-rad_sec"],
        "phi": S["attitude/phi-rad"], "theta": S["attitude/theta-rad"], "psi": S["attitude/psi-rad"],
        "h": h, "h_b": A["aero/h_b-mac-ft"],
        "W_N": w_n, "W_E": w_e, "W_D": w_d, "W_x": w_x, "W_y": w_y, "W_z": w_z,
        **coeffs,
        "mach": A["velocities/mach"], "qbar": qbar_psf * _PSF,
        "de": A["fcs/elevator-pos-rad"], "da": A["fcs/left-aileron-pos-rad"], "dr": A["fcs/rudder-pos-rad"],
        # neither JSBSim model has a stabilizer: pitch trim is in the elevator
        "ds": np.zeros(len(h)),
        "df": aircraft.flap_angle(A[FLAP_POSITION]),
        "thrust_1": A["propulsion/engine[0]/thrust-lbs"] * _LBF,
        "thrust_2": A["propulsion/engine[1]/thrust-lbs"] * _LBF,
        "N1_1": A["propulsion/engine[0]/n1"], "N1_2": A["propulsion/engine[1]/n1"],
        "N2_1": A["propulsion/engine[0]/n2"], "N2_2": A["propulsion/engine[1]/n2"],
        "wow": ((A["gear/unit[1]/WOW"] > 0) | (A["gear/unit[2]/WOW"] > 0)).astype(np.int64),
        "u": S["velocities/u-fps"] * FOOT, "v": S["velocities/v-fps"] * FOOT, "w": S["velocities/w-fps"] * FOOT,
        "V_N": S["velocities/v-north-fps"] * FOOT, "V_E": S["velocities/v-east-fps"] * FOOT,
        "V_D": S["velocities/v-down-fps"] * FOOT,
        "x_N": x_n, "y_E": y_e,
        "lat": S["position/lat-geod-rad"], "lon": S["position/long-gc-rad"],
        # radio altitude: mean height of the two main-gear contact points
        "h_radio": 0.5 * (A["gear/unit[1]/AGL-ft"] + A["gear/unit[2]/AGL-ft"]) * FOOT,
        "a_x": spec["x"], "a_y": spec["y"], "a_N": -spec["z"],
        "alpha_dot": A["aero/alphadot-rad_sec"], "beta_dot": A["aero/betadot-rad_sec"],
        "p_dot": A["accelerations/pdot-rad_sec2"], "q_dot": A["accelerations/qdot-rad_sec2"],
        "r_dot": A["accelerations/rdot-rad_sec2"],
        "rho": A["atmosphere/rho-slugs_ft3"] * _SLUG_FT3, "T_s": A["atmosphere/T-R"] / 1.8,
        "h_p": A["atmosphere/pressure-altitude"] * FOOT, "mass": mass_slug * _SLUG,
    }
    return pd.DataFrame(cols)


def sample_derivatives(truth: pd.DataFrame, scenario: Scenario, aircraft=None) -> pd.DataFrame:
    """True derivatives (:func:`~neurofuzzy.simulation.wind_tunnel.true_derivatives`) at the truth
    rows every ``scenario.derivatives.interval_s`` of airborne flight (before touchdown).

    Returns a DataFrame ``(B, 6 + n_derivatives)`` (column ``t`` first); empty (column ``t``
    only) when the scenario disables the sampling.
    """
    sampling = scenario.derivatives
    if not sampling.enabled:
        return pd.DataFrame({"t": np.zeros(0)})
    t = truth["t"].to_numpy()
    airborne = t < truth.attrs["touchdown_time"]
    targets = np.arange(t[0], t[airborne][-1], sampling.interval_s)
    rows = np.searchsorted(t, targets)
    sampled = truth.iloc[rows]
    # h_b as logged (ground effect at the flight's attitude); the CG altitude for the atmosphere
    conditions = sampled[["t", "V", "alpha", "beta", "h_b", "p", "q", "r", "de", "da", "dr", "df"]].assign(
        altitude=sampled["h"].to_numpy() + scenario.runway.elevation_ft * FOOT
    )
    return true_derivatives(conditions, aircraft=aircraft or scenario.aircraft_path).reset_index(drop=True)


def simulate(scenario: Scenario | str | Path | dict) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Fly ``scenario`` and emulate its flight data recorder.

    Returns ``(fdr_table, truth_table)``: the FDR table in the FDR-file layout
    (``neurofuzzy.simulation.recorder.record``, configured by the scenario's ``recorder:`` section,
    whose ``seed`` sets the recorder noise) and the truth table of :func:`fly`.
    """
    scenario = load_scenario(scenario)
    truth = fly(scenario)
    fdr = record(truth, RecorderConfig.from_dict(scenario.recorder))
    return fdr, truth


def landing_summary(truth: pd.DataFrame) -> dict[str, float]:
    """Touchdown figures of a truth table (the first main-gear weight-on-wheels row).

    Returns a dict (SI and radians): ``touchdown_time`` [s], ``x`` [m past the threshold],
    ``y`` [m right of the centre line], ``sink_rate`` [m/s, down positive], ``bank``,
    ``pitch``, ``crab`` (heading minus runway heading) [rad], ``airspeed`` [m/s TAS], and the
    largest ``max_abs_bank_airborne`` over the last 10 s before touchdown [rad].
    """
    t = truth["t"].to_numpy()
    i = int(np.searchsorted(t, truth.attrs["touchdown_time"]))
    heading = truth.attrs["runway_heading"]
    x_n, y_e = truth["x_N"].to_numpy(), truth["y_E"].to_numpy()
    c, s = math.cos(heading), math.sin(heading)
    last = (t >= t[i] - 10.0) & (t < t[i])
    row = truth.iloc[i]
    return {
        "touchdown_time": float(t[i]),
        "x": float(x_n[i] * c + y_e[i] * s),
        "y": float(-x_n[i] * s + y_e[i] * c),
        "sink_rate": float(row["V_D"]),
        "bank": float(row["phi"]),
        "pitch": float(row["theta"]),
        "crab": float(math.remainder(row["psi"] - heading, 2.0 * math.pi)),
        "airspeed": float(row["V"]),
        "max_abs_bank_airborne": float(np.abs(truth["phi"].to_numpy()[last]).max()) if last.any() else float("nan"),
    }
