"""Pilot model of a jet-transport landing: coupled ILS approach, flare, decrab, touchdown, rollout.

Phases (heights of the main gear above the ground unless noted):

1. ``approach``: coupled approach as an autopilot flies it. Glide path: vertical-speed command
   hdot_c = -V_x tan(gamma_gs) - K_gs (h - h_gs) (h_gs the height of the glide path at the
   aircraft's distance), a pitch command theta_c = theta_0 + (hdot_c + V_x tan(gamma_gs))/V_x
   (the path-angle change, fed forward) + PI of the vertical-speed error, and the pitch loop
   de = de_0 - K_theta (theta_c - theta) + K_q q (positive elevator pitches nose down).
   Localizer: lateral-velocity command ydot_c = -y / tau_y, bank command
   phi_c = K_ydot (ydot_c - ydot) (PI, limited), roll loop
   da = K_phi (phi_c - phi) + K_phi,i int(phi_c - phi) - K_p p (the integral holds the
   into-wind aileron against the dihedral effect in a sideslip).
   Airspeed: the autothrottle (:mod:`neurofuzzy.simulation.autothrottle`: gust-filtered speed,
   rate-limited thrust levers), engaged through the manual landing down to its retard.
   The 737 model's own yaw damper works on the rudder; the pilot model adds none in the approach.
2. ``manual`` from the autopilot disconnect height (paper: 9 s before touchdown, about 70 ft): the
   same loops flown by hand, with the manual gains.
3. ``flare`` from the flare height: exponential flare hdot_c = -(h + h_0)/tau, with tau chosen at
   flare entry so the vertical speed is continuous and h_0 = tau x (target touchdown sink rate);
   autothrottle retard to idle at the retard height.
4. decrab below the decrab height (not a phase of its own; with the manual loops and the
   flare): rudder toward the runway heading
   dr = K_psi (psi - psi_rwy) + K_r r within a rudder limit, bank into wind from the localizer
   loop within a bank limit (a partial decrab when the crosswind exceeds what they allow).
5. ``rollout`` from main-gear touchdown: idle, ground spoilers, nose lowered at a pitch rate,
   brakes once the nose gear is down, rudder and nose-wheel steering toward the centre line,
   wings held level.

Surface commands (every phase): the loop command plus any identification input
(:mod:`neurofuzzy.simulation.excitation`, doublets and 3-2-1-1 sequences in the coupled approach)
passes through a first-order command lag and a rate limit per surface,
    d(delta)/dt = clip((delta_c - delta) / tau_c, -rate_max, +rate_max),
the bandwidth of the autopilot servos and of a pilot's hand (the human operator's effective
neuromuscular lag is 0.1-0.3 s: McRuer & Krendel, AGARD-AG-188, 1974). The JSBSim 737 has no
actuator dynamics, so without it every step of a loop or of an input would reach the surface
in one time step. The rate limits are those of transport autopilot servos and of hand flying,
well below the 40-60 deg/s of the hydraulic actuators, which never limit here.
Units: SI and radians (the config's ``*_ft``, ``*_deg`` keys are converted once).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from neurofuzzy.simulation.autothrottle import Autothrottle, AutothrottleConfig
from neurofuzzy.simulation.excitation import Excitation, excitation_shape
from neurofuzzy.flight.units import FOOT, RAD_PER_DEG

__all__ = ["Pilot", "PilotConfig", "PilotInput", "Controls", "LoopGains"]



@dataclass(frozen=True)
class LoopGains:
    """Gains of one set of loops (coupled approach or hand flying); SI and radians."""

    glide_path: float = 0.15  # (m/s of vertical speed) per m below/above the glide path
    vertical_speed: float = 0.03  # rad of pitch per m/s of vertical-speed error
    vertical_speed_integral: float = 0.01  # rad per m (integral of the vertical-speed error)
    pitch: float = 2.0  # rad of elevator per rad of pitch error
    pitch_rate: float = 1.0  # rad of elevator per rad/s of pitch rate
    localizer_time_s: float = 12.0  # tau_y: lateral-velocity command -y / tau_y
    lateral_speed: float = 0.04  # rad of bank per m/s of lateral-velocity error
    lateral_speed_integral: float = 0.004  # rad of bank per m
    roll: float = 1.5  # rad of aileron per rad of bank error
    roll_integral: float = 1.0  # rad of aileron per rad s of bank error (holds into-wind aileron)
    roll_rate: float = 0.8  # rad of aileron per rad/s of roll rate


@dataclass(frozen=True)
class PilotConfig:
    """The ``pilot:`` section of a scenario (heights of the main gear unless noted)."""

    disconnect_height_ft: float = 70.0
    flare_height_ft: float = 35.0
    touchdown_sink_fps: float = 2.0
    retard_height_ft: float = 25.0  # autothrottle retard (Boeing FCOM: about 25 ft radio altitude)
    decrab_height_ft: float = 40.0
    decrab_rudder_limit_deg: float = 15.0
    heading_gain: float = 1.5  # rad of rudder per rad of heading error (decrab, rollout)
    yaw_rate_gain: float = 1.5  # rad of rudder per rad/s of yaw rate
    bank_limit_deg: float = 25.0
    decrab_bank_limit_deg: float = 5.0
    rollout_pitch_rate_deg_s: float = 2.0
    rollout_centerline_gain: float = 0.01  # rad of heading command per m off the centre line
    rollout_centerline_rate_gain: float = 0.05  # rad per m/s of lateral velocity
    brake: float = 0.6  # brake command (0..1) after nose-gear touchdown
    rate_hz: float = 40.0  # pilot/autopilot update rate (sample and hold)
    command_lag_s: float = 0.1  # tau_c of the surface commands (servo / hand bandwidth, 1.6 Hz)
    elevator_rate_deg_s: float = 10.0  # surface command rate limits
    aileron_rate_deg_s: float = 20.0
    rudder_rate_deg_s: float = 15.0
    autothrottle: AutothrottleConfig = field(default_factory=AutothrottleConfig)
    coupled: LoopGains = field(default_factory=LoopGains)
    manual: LoopGains = field(
        default_factory=lambda: LoopGains(glide_path=0.1, vertical_speed=0.025, pitch=1.5, lateral_speed=0.03)
    )
    excitation: tuple[Excitation, ...] = ()

    def __post_init__(self):
        if not self.disconnect_height_ft >= self.flare_height_ft > 0:
            raise ValueError(
                "pilot: need disconnect_height_ft >= flare_height_ft > 0, got "
                f"{self.disconnect_height_ft!r} and {self.flare_height_ft!r}"
            )
        for name in ("rate_hz", "command_lag_s", "elevator_rate_deg_s", "aileron_rate_deg_s", "rudder_rate_deg_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"pilot: {name} must be positive, got {getattr(self, name)!r}")


@dataclass
class PilotInput:
    """What the pilot sees at one instant (SI, radians; runway axes x along, y right).

    ``h_gear`` is the main-gear height above the ground, ``h`` the CG height; ``x_dot``,
    ``y_dot`` the ground velocity in runway axes; ``hdot`` the vertical speed (up);
    ``V_cas`` the calibrated airspeed; ``wow_main``, ``wow_nose`` weight on wheels.
    """

    t: float
    x: float
    y: float
    h: float
    h_gear: float
    x_dot: float
    y_dot: float
    hdot: float
    V_cas: float
    theta: float
    phi: float
    psi: float
    p: float
    q: float
    r: float
    wow_main: bool
    wow_nose: bool


@dataclass
class Controls:
    """Pilot commands: surfaces [rad] (elevator + nose down, aileron + right wing down, rudder
    + nose left), throttle, brake, spoiler [0..1], nose-wheel steering [-1..1, + right]."""

    de: float
    da: float = 0.0
    dr: float = 0.0
    throttle: float = 0.0
    brake: float = 0.0
    spoiler: float = 0.0
    steer: float = 0.0


def _limit(value: float, bound: float) -> float:
    return max(-bound, min(bound, value))


class _SurfaceCommand:
    """Command lag and rate limit of one surface (module docstring):
    d(delta)/dt = clip((delta_c - delta)/tau_c, -rate_max, rate_max), one step of ``dt``."""

    def __init__(self, value: float, lag_s: float, rate_max: float):
        self.value = value
        self.lag_s = lag_s
        self.rate_max = rate_max

    def step(self, command: float, dt: float) -> float:
        # first-order lag, exact over dt: delta += (delta_c - delta)(1 - exp(-dt/tau_c)), rate-limited
        change = (command - self.value) * (1.0 - math.exp(-dt / self.lag_s))
        self.value += _limit(change, self.rate_max * dt)
        return self.value


class Pilot:
    """Stateful pilot: call :meth:`__call__` every simulation step with a :class:`PilotInput`.

    Args:
        config: gains and timings.
        runway_heading: landing direction [rad true].
        glide_path: glide-path angle [rad] (positive, e.g. 3 deg).
        aim_point: distance of the glide-path origin past the threshold [m].
        airspeed: commanded calibrated airspeed [m/s].
        trim: the trimmed controls at the start (``de``, ``throttle``).
        trim_theta: pitch attitude of the trimmed approach [rad].
    """

    def __init__(self, config: PilotConfig, *, runway_heading: float, glide_path: float,
                 aim_point: float, airspeed: float, trim: Controls, trim_theta: float):
        self.config = config
        self.runway_heading = runway_heading
        self.tan_gs = math.tan(glide_path)
        self.aim_point = aim_point
        self.airspeed = airspeed
        self.trim = trim
        self.trim_theta = trim_theta
        self.phase = "approach"
        self.phase_times: dict[str, float] = {"approach": 0.0}
        self._period = 1.0 / config.rate_hz
        self._next_update = -math.inf
        self._held = Controls(de=trim.de, throttle=trim.throttle)
        self._autothrottle = Autothrottle(config.autothrottle, speed=airspeed, lever=trim.throttle)
        self._surfaces = {
            "elevator": _SurfaceCommand(trim.de, config.command_lag_s, config.elevator_rate_deg_s * RAD_PER_DEG),
            "aileron": _SurfaceCommand(0.0, config.command_lag_s, config.aileron_rate_deg_s * RAD_PER_DEG),
            "rudder": _SurfaceCommand(0.0, config.command_lag_s, config.rudder_rate_deg_s * RAD_PER_DEG),
        }
        self._hdot_int = 0.0
        self._y_int = 0.0
        self._phi_int = 0.0
        self._flare_tau = 0.0
        self._theta_0 = None
        self._last_t = None
        self._excitation_start: dict[int, float] = {}

    def _enter(self, phase: str, t: float) -> None:
        self.phase = phase
        self.phase_times[phase] = t

    def _update_phase(self, s: PilotInput) -> None:
        c = self.config
        if self.phase != "rollout" and s.wow_main:
            self._enter("rollout", s.t)
            self._theta_0 = s.theta
        elif self.phase == "approach" and s.h_gear <= c.disconnect_height_ft * FOOT:
            self._enter("manual", s.t)
        elif self.phase == "manual" and s.h_gear <= c.flare_height_ft * FOOT:
            self._enter("flare", s.t)
            # (an entry sink below twice the touchdown sink flares as if at twice it: tau > 0)
            sink = max(-s.hdot, 2.0 * c.touchdown_sink_fps * FOOT)
            # continuous entry: (h_f + h_0)/tau = sink, h_0 = tau * sink_td
            self._flare_tau = s.h_gear / (sink - c.touchdown_sink_fps * FOOT)

    def __call__(self, s: PilotInput) -> Controls:
        """Commands for this step (updated at ``rate_hz``, held in between)."""
        if s.t + 1e-9 < self._next_update:
            return self._held
        dt = self._period if self._last_t is None else s.t - self._last_t
        self._last_t = s.t
        self._next_update = s.t + self._period
        self._update_phase(s)
        loops = self._rollout(s) if self.phase == "rollout" else self._airborne(s, dt)
        inputs = self._excitation(s)
        shaped = {name: self._surfaces[name].step(getattr(loops, key) + inputs[name], dt)
                  for name, key in (("elevator", "de"), ("aileron", "da"), ("rudder", "dr"))}
        self._held = Controls(de=shaped["elevator"], da=shaped["aileron"], dr=shaped["rudder"],
                              throttle=loops.throttle, brake=loops.brake, spoiler=loops.spoiler,
                              steer=loops.steer)
        return self._held

    def _excitation(self, s: PilotInput) -> dict[str, float]:
        """The identification inputs now, per surface [rad]; each starts in the coupled approach."""
        offsets = {"elevator": 0.0, "aileron": 0.0, "rudder": 0.0}
        for i, e in enumerate(self.config.excitation):
            if i not in self._excitation_start:
                if s.h <= e.start_height_ft * FOOT and self.phase == "approach":
                    self._excitation_start[i] = s.t
                else:
                    continue
            age = s.t - self._excitation_start[i]
            offsets[e.surface] += e.amplitude_deg * RAD_PER_DEG * excitation_shape(e.shape, age, e.pulse_s)
        return offsets

    def _airborne(self, s: PilotInput, dt: float) -> Controls:
        c = self.config
        g = c.coupled if self.phase == "approach" else c.manual
        # longitudinal: vertical-speed command
        if self.phase == "flare":
            # exponential flare: hdot_c = -(h + h_0)/tau, h_0 = tau * sink_td
            hdot_c = -(s.h_gear / self._flare_tau + c.touchdown_sink_fps * FOOT)
        else:
            h_gs = (self.aim_point - s.x) * self.tan_gs
            hdot_c = -s.x_dot * self.tan_gs - g.glide_path * (s.h_gear - h_gs)
        e_hdot = hdot_c - s.hdot
        self._hdot_int += e_hdot * dt
        # pitch = trim + feed-forward of the path-angle change (hdot_c - hdot_gs)/V_x + PI feedback
        hdot_gs = -s.x_dot * self.tan_gs
        feed_forward = (hdot_c - hdot_gs) / max(s.x_dot, 1.0)  # (ground speed >> 1 m/s airborne)
        theta_c = (self.trim_theta + feed_forward + g.vertical_speed * e_hdot
                   + g.vertical_speed_integral * self._hdot_int)
        de = self.trim.de - g.pitch * (theta_c - s.theta) + g.pitch_rate * s.q
        # lateral: localizer through a lateral-velocity command and the bank angle
        bank_limit = (c.decrab_bank_limit_deg if s.h_gear <= c.decrab_height_ft * FOOT else c.bank_limit_deg) * RAD_PER_DEG
        e_y = -s.y / g.localizer_time_s - s.y_dot
        self._y_int += e_y * dt
        phi_c = _limit(g.lateral_speed * e_y + g.lateral_speed_integral * self._y_int, bank_limit)
        e_phi = phi_c - s.phi
        self._phi_int += e_phi * dt
        da = g.roll * e_phi + g.roll_integral * self._phi_int - g.roll_rate * s.p
        # decrab: rudder toward the runway heading within the rudder limit
        dr = 0.0
        if s.h_gear <= c.decrab_height_ft * FOOT:
            psi_err = math.remainder(s.psi - self.runway_heading, 2.0 * math.pi)
            dr = _limit(c.heading_gain * psi_err + c.yaw_rate_gain * s.r, c.decrab_rudder_limit_deg * RAD_PER_DEG)
        # speed: autothrottle, retard to idle below the retard height
        throttle = self._autothrottle.step(dt, V_cas=s.V_cas, V_ground=s.x_dot,
                                           retard=s.h_gear <= c.retard_height_ft * FOOT)
        return Controls(de=de, da=da, dr=dr, throttle=throttle)

    def _rollout(self, s: PilotInput) -> Controls:
        c = self.config
        g = c.manual
        # lower the nose at a constant pitch rate, then hold it down
        theta_c = self._theta_0 - c.rollout_pitch_rate_deg_s * RAD_PER_DEG * (s.t - self.phase_times["rollout"])
        de = self.trim.de - g.pitch * (theta_c - s.theta) + g.pitch_rate * s.q
        if s.wow_nose:
            de = 0.0
        # heading command toward the centre line, flown with rudder and nose-wheel steering
        psi_c = self.runway_heading - c.rollout_centerline_gain * s.y - c.rollout_centerline_rate_gain * s.y_dot
        psi_err = math.remainder(s.psi - psi_c, 2.0 * math.pi)
        dr = _limit(c.heading_gain * psi_err + c.yaw_rate_gain * s.r, 20.0 * RAD_PER_DEG)
        da = g.roll * (0.0 - s.phi) - g.roll_rate * s.p
        return Controls(
            de=de, da=da, dr=dr, throttle=0.0, spoiler=1.0,
            brake=c.brake if s.wow_nose else 0.0, steer=_limit(-dr / (20.0 * RAD_PER_DEG), 1.0),
        )
