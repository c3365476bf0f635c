"""Compatibility check: extended Kalman filter and Rauch-Tung-Striebel smoother over the kinematics.

The paper (section III) checks the FDR channels for consistency with the kinematic equations and
estimates the unrecorded sideslip, body rates and the three-dimensional wind with an EKF. Here the
state equations of :mod:`neurofuzzy.flight.kinematics` are propagated with the measured specific
forces as inputs (Klein & Morelli 2006, sec. 10.2; Jategaonkar 2015, sec. 7.2), every recorded
channel updates the state only at its own sample times (multi-rate; heading at 1 Hz is one update a
second), and a Rauch-Tung-Striebel smoother runs backwards over the whole record (Rauch, Tung &
Striebel, AIAA J. 3, 1965; Gelb, *Applied Optimal Estimation*, 1974, sec. 5.4).

Observability. With the kinematics alone a straight approach leaves crosswind and sideslip
inseparable: airspeed fixes the air-relative velocity only to a circle. The filter reports, per
output row, ``observability`` = 1 - (smoothed std of the lateral air-relative velocity
``V sin(beta)``) / (its prior std, that of one wind component's random walk at that time): 0 when
the data told nothing about sideslip against crosswind, 1 when they fix it, and warns
(``ObservabilityWarning``) where the median over the airborne rows is below a threshold. The
remedy is the aerodynamic side-force relation a_y = qbar S / m (CY0 + CYb beta + CYdr dr) as a
measurement of the lateral specific force (airborne samples), with CY0, CYb, CYdr as states whose
Gaussian priors come from the aircraft config (on where the config has them). beta is then scaled
by the prior CYb: a CYb estimated downstream reflects that prior, whereas Cnb, Cnr, Cndr come from
the yawing moment, which the relation does not involve (they inherit the beta estimate, not the
CYb value). The kinematics fix beta only up to a constant offset (it trades with a steady
crosswind), and CY0 takes that offset too (CY0 + CYb beta unchanged): the relation fixes it only
as well as CY0 is known. With the configs' CY0 prior (1-sigma 0.02, 1 deg of beta) the gusts near
the ground that the wind's random walk cannot follow pulled CY0, and the 787-8 crosswind flights
of bench/natural_accuracy.py's tuning seeds carried a 0.6-0.9 deg sideslip offset (W_y 1.8-2.8 kt
off) over the whole approach (forward filter: CY0 0 -> 0.017 within the last 5 s; 0.01 kt W_y
offset on the same flight without turbulence). A transport with symmetric thrust has little side
force at zero sideslip and rudder, and a constant lateral specific force is the accelerometer bias
b_ay, which the kinematics estimate: ``side_force_offset_std`` (0.01) is CY0's prior 1-sigma.

Alpha-vane bias against vertical wind: both shift the measured angle of attack by about the same
amount (delta alpha ~ delta W_D / V) and separate only through changes of airspeed and pitch
attitude. What separates them is the ground (``ground_vertical_wind``, on by default): on the
runway the air next to it has no mean vertical motion, so each a_N sample with weight on wheels
is a pseudo-measurement W_D = 0 (1-sigma 1 m/s: the turbulence there); the rollout's vane then
reads the bias (alpha is the attitude on the runway) and the smoother carries it back over the
flight. On the tuning flights of bench/natural_accuracy.py (5 s of rollout then) it took the vane-bias
error from 0.51 / 1.18 deg (median / 90th percentile) to 0.20 / 0.60 deg and W_z from 1.50 / 3.03
to 0.91 / 1.91 kt RMS; in severe turbulence with a bounced touchdown (2.3 s on the ground) the
ground's own vertical gusts leave it 1.2 deg off. ``state.attrs["observability"]["b_alpha_W_D_correlation"]`` (``analyse``'s
diagnostics.json: compat.observability) is their smoothed correlation (near +-1: not separated; b_alpha stays near its prior and W_z carries the
difference). It is 0.96 on the synthetic approaches and on the A330 climb: there the data do not
support a vane-bias estimate better than about 1 deg, and W_z is uncertain by that much times V.

Vertical-wind bandwidth: the vane and airspeed are sampled at 1 Hz, so with the kinematics alone
gusts faster than about 0.5 Hz leave no trace. The normal-force relation (``normal_force``) reads
alpha between the vane samples from the 8-Hz a_N (a_N = qbar S / m (CN0 + CNa alpha), CN0 a random
walk, CNa with a Gaussian prior). It is on where the aircraft config gives a CNa prior: elevator,
flap and flare changes of CN in calm air, or the thrust's normal component and flap retraction in
a climb, otherwise pull the vane bias. Unlike CYb, CNa is fixed by the data (the vane measures
alpha's scale), so the downstream CN and its derivatives do not inherit the prior.

Moment relations. No rate gyro is recorded: between the 4-Hz attitude samples the angular
accelerations would be random walks, and their fast, control- and gust-driven part smoothed
away. With ``moment_relation`` each airborne sample of the aileron is a pseudo-measurement
(equation error in the filter; Klein & Morelli 2006 sec. 5.1; joint state and parameter
estimation, Jategaonkar 2015 sec. 7.2)

    0 = p_dot - Q_l (l_0 + l_b beta + l_p p b/(2V) + l_r r b/(2V) + l_da da + l_dr dr),  Q_l = qbar S b / Ixx

with r_dot and n_* (Izz) alike, and 0 = q_dot - Q_m (m_0 + m_N CN_m + m_q q cbar/(2V) + m_de de)
- sum_i z_i T_i / Iyy at the accelerometer's airborne samples (Iyy, cbar; ``moment_thrust``: the
engines' pitching moment from the recorded spool speeds, the aircraft's thrust model and engine
positions, a known input), CN_m = a_N / (qbar S / m) the measured normal-force coefficient (a
centred mean of ``moment_cn_window`` samples, by default none) and de linear between its
samples: alpha's pitching moment is (Cma / CNa) CN about the aerodynamic centre, and the 8-Hz
accelerometer sees the gusts between the vane samples. The pitch relation runs at the 8-Hz a_N,
not at the 4-Hz elevator, because gusts drive q_dot through alpha faster than the attitudes
resolve: on the 787-8 flights of bench/natural_accuracy.py's tuning seeds 37-55 % of q_dot's
variance lies above 0.5 Hz and 16-22 % above 2 Hz (737: 6-11 % and 2-5 %), and at the elevator
samples CN_m's 2-4 Hz band is lost (without the 3-sample mean it aliases). The gains are
states that start at 0 (no prior aerodynamic model; they absorb the inertia coupling through
Ixz), so a relation says only that the angular accelerations follow
the recorded controls, sideslip and rates linearly with slowly varying gains; l_0, m_0, n_0
follow trims, flaps and thrust asymmetry. By default each relation runs where the record has its
controls (da and dr; de), airborne up to the last ``wow`` sample without weight (the contact lies
anywhere up to the next one: the gear's touchdown forces must reach no relation). The air data enter only as inputs (zero gradient), so the relations
never move the wind. Over each filter step the change of Q (theta . phi), with the inputs linear
between their samples, is added to p_dot, q_dot, r_dot: the random walk is on what the relations
leave unexplained, so it does not shrink their gains.

Accuracy (bench/compat_accuracy.py, against the JSBSim truth, crosswind / microburst / calm
scenarios with the default options; the tables and the history of the options are in
bench/README.md): W_z 0.90 / 0.57 / 0.65 kt RMS; R^2 of Cm 0.967 / 0.916 / 0.66 (0.956 / 0.896 /
0.725 with the pitch relation at the elevator samples: in calm air the 8-Hz CN_m carries more
accelerometer noise than gusts), Cn 0.985 / 0.893, Cl 0.993 / 0.954. What limits it: the 1-Hz
vane and the vane-bias/vertical-wind ambiguity (W_z), the 4-Hz attitudes with a 0.35-deg LSB and
the absence of rate gyros (the moment coefficients; natural flights without identification
inputs excite the relations less, issue 10); the relations carry the linear structure only as
far as the data do not contradict it.

Recorded wind. ``wind_speed``/``wind_from`` (computed by the air-data computer assuming zero
sideslip) are never fed to the filter unless ``recorded_wind=True``; :func:`wind_table` compares
them with the estimate in the form of the paper's Table 2.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import asdict, dataclass, field, fields, replace

import numpy as np
import pandas as pd
from scipy.ndimage import uniform_filter1d

from neurofuzzy.config import check_fields, positive
from neurofuzzy.errors import DataWarning, FilterDivergenceError, FilterWarning, ObservabilityWarning
from neurofuzzy.flight import kinematics as km
from neurofuzzy.flight.aircraft import Aircraft, load_aircraft
from neurofuzzy.flight.atmosphere import G0, density, isa_pressure, isa_temperature, speed_of_sound
from neurofuzzy.flight.engine import thrust
from neurofuzzy.flight.frames import runway_components, wind_from_direction
from neurofuzzy.flight.quality import QualityReport, screen_record
from neurofuzzy.flight.resample import resample, uniform_grid
from neurofuzzy.flight.smoother import ForwardHistory, ForwardSegment, filtered_pass, rts_smooth
from neurofuzzy.flight.trajectory import gps_positions, trajectory_vs_gps
from neurofuzzy.flight.units import KNOT, RAD_PER_DEG

__all__ = ["CompatOptions", "reconstruct", "wind_table", "MANDATORY", "STATE_COLUMNS"]


# Channels the filter cannot run without (inputs and the kinematic measurements).
MANDATORY = ("a_x", "a_y", "a_N", "theta", "phi", "psi", "V_G", "drift", "hdot", "alpha", "V_a")

# Default 1-sigma measurement noise, SI (quantisation, sensor noise, small timing errors).
_MEASUREMENT_STD = {
    "theta": 0.2 * RAD_PER_DEG, "phi": 0.2 * RAD_PER_DEG, "psi": 0.3 * RAD_PER_DEG, "V_G": 0.5, "drift": 0.3 * RAD_PER_DEG,
    "hdot": 0.3, "alpha": 0.3 * RAD_PER_DEG, "V_a": 0.5, "h_radio": 1.0, "V_N": 0.3, "V_E": 0.3,
    "x_N": 5.0, "y_E": 5.0, "a_y": 0.05, "a_N": 0.1, "W_N": 1.0, "W_E": 1.0, "W_D": 1.0,
    "moment_l": 0.005, "moment_m": 0.01, "moment_n": 0.005,
}
# moment_m: the pitch relation's equation error at the 8-Hz a_N samples, 0.002-0.016 rad/s^2 RMS
# (median 0.0065) on the tuning seeds of bench/natural_accuracy.py with lag-1 correlation
# 0.15-0.55; tuning seeds 0.005 / 0.007 / 0.01 / 0.014: q_dot R^2 median 0.779 / 0.783 / 0.788 /
# 0.792, q 0.084 / 0.079 / 0.075 / 0.074 deg/s RMS (0.074 at 0.005 with the 4-Hz relation).

# Axes of the moment relation -> pseudo-measurement channel, first parameter index, count.
MOMENT_AXES = {"roll": ("moment_l", km.L0, 6), "pitch": ("moment_m", km.M0, 4), "yaw": ("moment_n", km.N0, 6)}

# Random-walk density of each angular acceleration [rad/s^2/sqrt(s)] without / with its moment
# relation (CompatOptions.q_angular_acceleration).
_Q_ANGULAR_ACCELERATION = {"roll": (0.05, 0.1), "pitch": (0.03, 0.02), "yaw": (0.05, 0.1)}

# States whose smoothed covariance block is kept at the output rows: the derived outputs' gradients
# (air data, wind: _derived) are zero elsewhere, and b_alpha for its correlation with W_D.
_COVARIANCE_BLOCK = [km.U, km.V, km.W, km.PHI, km.THE, km.PSI, km.WN, km.WE, km.WD, km.BAL]

# Filter steps per stored segment of the forward pass (64 s of record, 48 MB with 44 states).
_SEGMENT_STEPS = 1024

# 1-sigma of a state held at its initial value (kept non-zero so the predicted covariance of the
# smoother stays invertible).
_HELD_STD = 1e-6

STATE_COLUMNS = (
    "t", "u", "v", "w", "V", "alpha", "beta", "phi", "theta", "psi", "p", "q", "r", "p_dot",
    "q_dot", "r_dot", "h", "x_N", "y_E", "W_N", "W_E", "W_D", "W_x", "W_y", "W_z", "wind_speed",
    "wind_from", "b_ax", "b_ay", "b_aN", "b_alpha", "b_psi",
)
_STD_COLUMNS = (
    "u", "v", "w", "V", "alpha", "beta", "phi", "theta", "psi", "p", "q", "r", "p_dot", "q_dot",
    "r_dot", "h", "x_N", "y_E", "W_N", "W_E", "W_D", "W_x", "W_y", "W_z", "wind_speed",
    "wind_from", "b_ax", "b_ay", "b_aN", "b_alpha", "b_psi",
)


@dataclass
class CompatOptions:
    """Options of :func:`reconstruct` (SI units, radians; noise densities per sqrt(s)).

    Attributes:
        multirate: each channel updates only at its own samples (default); ``False`` is the
            paper's way: every channel PCHIP-resampled to ``resample_rate`` first.
        resample_rate: rate of that resampling [Hz].
        output_rate: rows of the state table [Hz] (aligned to multiples of ``1 / output_rate``);
            default 8 Hz, the fastest channel (a_N): the coefficients' rows at the accelerometer
            samples then read smoothed states, not interpolated ones (Cl 0.97 -> 0.98, Cn 0.94 ->
            0.96 R^2 against the truth on the crosswind scenario; 4 Hz costs less).
        smoother: run the RTS smoother (default); ``False`` returns the forward filter's estimate.
        side_force: use the side-force relation on a_y; ``None``: when the aircraft has priors.
        side_force_offset_std: 1-sigma of CY0's prior (the side force at zero sideslip and rudder),
            in place of the aircraft config's; ``None``: the config's (module docstring,
            "Observability"). Chosen on the tuning seeds of bench/natural_accuracy.py: with the
            configs' 0.02 / 0.01 / 0.005 / held, W_y 0.73 / 0.69 / 0.69 / 0.69 kt RMS median,
            2.58 / 1.08 / 0.91 / 0.91 at the 90th percentile, beta 0.28 / 0.27 / 0.26 / 0.25 and
            0.86 / 0.37 / 0.31 / 0.31 deg, the vane bias and W_z unchanged; on the shared A330
            climb (generic side-force prior) the wind against the recorder's (which assumes zero
            sideslip) 2.47 / 2.84 / 3.29 / 3.92 kt RMS: 0.01, not tighter.
        normal_force: use the normal-force relation a_N = qbar S / m (CN0 + CNa alpha) on the
            8-Hz a_N (airborne), CN0 a random walk (``q_normal_force``) that absorbs controls,
            flaps, pitch rate and ground effect, CNa with the Gaussian prior
            ``normal_force_prior`` (mean, std) [1/rad]: alpha, hence W_z, between vane samples.
            ``None`` (default): when the aircraft config has a CNa prior (its ``normal_force``
            section), as for the side-force relation, and the filter is multi-rate.
        normal_force_prior: (mean, std) of CNa [1/rad]; ``None``: the aircraft config's.
        moment_relation: axes (``"roll"``, ``"pitch"``, ``"yaw"``) with a moment relation on the
            angular acceleration (module docstring, "Moment relation"); ``None`` (default): roll
            and yaw when the record has da and dr, pitch when it has de; ``()``: none. Its noise is
            ``measurement_std["moment_l" / "moment_m" / "moment_n"]`` [rad/s^2].
        moment_thrust: the pitch relation adds the engines' pitching moment ``sum z_i T_i / Iyy``
            (thrust from the recorded N2, else N1, and the aircraft's thrust model) as a known
            part of q_dot; nothing where the record has no spool speeds or the aircraft no thrust
            model. On the 787-8 (engines 1.19 m below the CG) it is 0.0022 in Cm, half of the
            aerodynamic Cm's 0.0042 (seed 2008); chosen on the tuning seeds (bench/README.md,
            issue 10 fifth pass: 787-8 q_dot R^2 +0.005, the 737 unchanged).
        moment_cn_window: samples of the 8-Hz a_N in the centred moving mean that gives the
            pitch relation its CN_m (the accelerometer's 0.0039-g LSB and noise; 1: none, the
            default). With the relation at the elevator's 4-Hz samples 3 was best (it kept CN_m
            from aliasing); at the accelerometer's samples the mean only removes gust content: on
            the tuning seeds 1 / 3 (moment_m noise 0.005), q_dot R^2 median 0.670 / 0.585 (787-8),
            0.882 / 0.871 (737).
        std0_moment, std0_moment_damping: prior 1-sigma (mean 0) of the moment-relation
            parameters, and of the rate derivatives l_p, l_r / m_q / n_p, n_r (roll, pitch, yaw).
        q_moment, q_moment_bias: random walks of those parameters and of l_0, m_0, n_0 [1/sqrt(s)].
        ground_vertical_wind: on the ground (weight on wheels, else radio height) the vertical
            wind is a pseudo-measurement ``W_D = 0`` at the a_N samples, 1-sigma
            ``measurement_std["W_D"]`` (1 m/s: the turbulence next to the runway, white at 8 Hz);
            module docstring, "Alpha-vane bias against vertical wind".
        gps_position: feed lat/lon as position measurements (default), where the record has
            them and no ground-velocity components ``V_N``, ``V_E``: the ground track they give
            against heading + drift fixes the heading bias (0.53 / 1.13 deg median / 90th
            percentile error without them, 0.016 / 0.035 deg with them on the tuning flights of
            bench/natural_accuracy.py). Where the record has ``V_N``, ``V_E`` (IRS velocities,
            true north) those fix the track, and the positions, which lag and which a
            de-identified record alters, are only compared: fed beside them on the shared A330
            record they took the wind 9.8 kt RMS off the recorder's own (2.3 kt without).
            ``False``: GPS only compared.
        recorded_wind: feed the recorder's wind channels as measurements (default off).
        runway_heading: runway axes for W_x, W_y [rad]; default ``record.meta["runway_heading"]``.
        gravity: [m/s^2]; default the WGS-84 normal gravity at the mean GPS latitude and the
            mean pressure altitude when the record has ``lat`` (else 9.80665). A 0.02 m/s^2
            error (22 deg latitude against the standard value) would go into the a_N bias.
        gate_sigma: innovations beyond this many sigma are gated as outliers.
        max_consecutive_gated: after this many gated samples in a row a channel's next sample is
            accepted (a lasting step is not an outlier) and a FilterWarning is issued.
        nis_limit, nis_window: divergence check, moving mean of the normalised innovation squared
            over ``nis_window`` samples of a channel above ``nis_limit`` (expected value 1).
        observability_threshold: ObservabilityWarning when the median observability is below.
        max_input_gap: accelerometer gaps longer than this [s] are reported; inside them the
            specific force is interpolated linearly and ``gap_accel_std`` [m/s^2] of white noise
            is added to the velocity process noise.
        h_radio_max: radio-height samples above this [m] are not used (the flat-earth height
            state is the height above the runway; higher up the radio height follows the terrain).
        measurement_std: 1-sigma noise per channel, overriding the defaults.
        q_*: process-noise densities: ``q_velocity`` [m/s/sqrt(s)] (accelerometer noise),
            ``q_angle`` [rad/sqrt(s)], ``q_height``, ``q_position`` [m/sqrt(s)],
            ``q_angular_acceleration`` [rad/s^2/sqrt(s)] (random walk of p_dot, q_dot, r_dot, or
            with a moment relation of its part the relation leaves unexplained; one number for
            all three or (roll, pitch, yaw); ``None`` (default): 0.05 / 0.03 / 0.05, and 0.10 /
            0.02 / 0.10 on the axes with a relation), ``q_angular_acceleration_ground``
            [rad/s^2/sqrt(s)] (added on the ground: the gear's forces and moments at touchdown
            and in the rollout are in no relation), ``q_velocity_ground`` [m/s/sqrt(s)] (added on
            the ground: the 4-Hz a_x, a_y and 8-Hz a_N miss the gear's impulses between their
            samples; without it the filter can diverge after touchdown and the smoother carry a
            wrong vane bias back over the flight), ``q_wind`` [m/s/sqrt(s)] (random walk; 3 suits
            moderate turbulence, about 1 a smooth wind), ``q_accel_bias`` [m/s^2/sqrt(s)],
            ``q_angle_bias`` [rad/sqrt(s)], ``q_side_force`` [1/sqrt(s)]. How each default was
            chosen, with the sweeps: bench/README.md.
        std0_*: initial 1-sigma of the state groups (CY priors come from the aircraft, CY0's std
            from ``side_force_offset_std``).
        history_mb: memory for the stored forward pass [MiB] (46 kB per filter step with the 44
            states, 16 steps per second of record: 512 MiB hold about 12 minutes); the smoother
            recomputes the segments beyond it from checkpoints, with the same result and a
            second forward run over them (:mod:`neurofuzzy.flight.smoother`, "Memory").
    """

    multirate: bool = True
    resample_rate: float = 4.0
    output_rate: float = 8.0
    smoother: bool = True
    side_force: bool | None = None
    side_force_offset_std: float | None = 0.01
    normal_force: bool | None = None
    normal_force_prior: tuple[float, float] | None = None
    moment_relation: tuple[str, ...] | None = None
    std0_moment: float = 1.0
    std0_moment_damping: tuple[float, float, float] = (1.0, 30.0, 1.0)
    q_moment: float = 1e-3
    q_moment_bias: float = 1e-3
    ground_vertical_wind: bool = True
    gps_position: bool = True
    recorded_wind: bool = False
    runway_heading: float | None = None
    gravity: float | None = None
    gate_sigma: float = 5.0
    max_consecutive_gated: int = 3
    nis_limit: float = 10.0
    nis_window: int = 20
    observability_threshold: float = 0.5
    max_input_gap: float = 1.0
    gap_accel_std: float = 1.0
    h_radio_max: float = 750.0
    measurement_std: dict[str, float] = field(default_factory=dict)
    q_velocity: float = 0.05
    q_angle: float = 1e-4
    q_height: float = 0.05
    q_position: float = 0.05
    q_angular_acceleration: float | tuple[float, float, float] | None = None
    q_angular_acceleration_ground: float = 1.0
    q_velocity_ground: float = 0.3
    moment_cn_window: int = 1
    moment_thrust: bool = True
    q_wind: float = 3.0
    q_accel_bias: float = 1e-5
    q_angle_bias: float = 1e-6
    q_side_force: float = 1e-5
    q_normal_force: float = 0.01
    std0_velocity: float = 2.0
    std0_angle: float = 2.0 * RAD_PER_DEG
    std0_height: float = 10.0
    std0_position: float = 50.0
    std0_rate: float = 3.0 * RAD_PER_DEG
    std0_rate_dot: float = 3.0 * RAD_PER_DEG
    std0_wind: float = 10.0
    std0_accel_bias: float = 0.02 * G0
    std0_alpha_bias: float = 1.0 * RAD_PER_DEG
    std0_heading_bias: float = 3.0 * RAD_PER_DEG
    history_mb: float = 512.0

    def __post_init__(self):
        check_fields(self, _OPTION_RULES, positive, where="CompatOptions")


def _normal_force_prior(value) -> str | None:
    return None if value is None or value[1] > 0 else "null or [mean, std > 0] [1/rad]"


def _moment_axes(value) -> str | None:
    if value is None or (set(value) <= set(MOMENT_AXES) and len(set(value)) == len(value)):
        return None
    return f"null or distinct axes from {list(MOMENT_AXES)}"


def _angular_acceleration_noise(value) -> str | None:
    if isinstance(value, tuple) and len(value) != 3:
        return "null, a positive number or three of them (roll, pitch, yaw) [rad/s^2/sqrt(s)]"
    return positive(value)


def _measurement_std(value) -> str | None:
    unknown = sorted(set(value) - set(_MEASUREMENT_STD))
    if unknown:
        return f"channels from {sorted(_MEASUREMENT_STD)} (unknown {unknown})"
    return None if all(positive(v) is None for v in value.values()) else "positive standard deviations"


def _unit_interval(value) -> str | None:
    return None if 0.0 <= value <= 1.0 else "a value in [0, 1]"


def _anything(value) -> None:
    return None


#: Value rules of the options beyond their annotated types; every other number must be positive.
_OPTION_RULES = {
    "normal_force_prior": _normal_force_prior,
    "moment_relation": _moment_axes,
    "q_angular_acceleration": _angular_acceleration_noise,
    "measurement_std": _measurement_std,
    "observability_threshold": _unit_interval,
    "runway_heading": _anything,
}


def _resolve_options(options: CompatOptions | None, overrides: dict) -> CompatOptions:
    if options is not None and not isinstance(options, CompatOptions):
        raise TypeError(f"options must be a CompatOptions or None, got {type(options).__name__}")
    valid = {f.name for f in fields(CompatOptions)}
    unknown = sorted(set(overrides) - valid)
    if unknown:
        raise TypeError(f"reconstruct: unknown option(s) {unknown}; valid options: {sorted(valid)}")
    base = asdict(options) if options is not None else {}
    return CompatOptions(**{**base, **overrides})


# ----------------------------------------------------------------------------------------------
# channels -> measurement events
# ----------------------------------------------------------------------------------------------


def _samples(record, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Finite samples ``(t, values)`` of one channel, each ``(m,)``."""
    ch = record[name]
    t, y = np.asarray(ch.t, dtype=float), np.asarray(ch.values, dtype=float)
    ok = np.isfinite(y) & np.isfinite(t)
    return t[ok], y[ok]


def _resolve_normal_force(opts: CompatOptions, aircraft: Aircraft) -> CompatOptions:
    """``normal_force`` and its CNa prior resolved against the aircraft config."""
    prior = aircraft.normal_force.get("CNa")
    # by default only multi-rate: resampled, the vane is already interpolated between its samples
    # and the relation then fights that interpolation (W_z 3.0 kt RMS on the crosswind scenario)
    use = (prior is not None and opts.multirate) if opts.normal_force is None else opts.normal_force
    if not use:
        return replace(opts, normal_force=False)
    if opts.normal_force_prior is not None:
        return replace(opts, normal_force=True)
    if prior is None:
        raise ValueError(f"aircraft {aircraft.name} ({aircraft.source}): no normal_force CNa prior; give one in "
                         "the aircraft YAML or the option normal_force_prior=(mean, std)")
    return replace(opts, normal_force=True, normal_force_prior=(prior.mean, prior.std))


def _check_record(record, side_force: bool, moment: tuple[str, ...] = ()) -> None:
    if not hasattr(record, "channels") or not hasattr(record, "meta"):
        raise TypeError(f"record must be an FDRRecord (see read_fdr), got {type(record).__name__}")
    controls = {"roll": ("da", "dr"), "pitch": ("de",), "yaw": ("da", "dr")}
    needed = MANDATORY + (("dr",) if side_force else ())
    needed += tuple(sorted({c for a in moment for c in controls[a]} - set(needed)))
    missing = [c for c in needed if c not in record]
    if "V_a" in missing and "mach" in record and "T_s" in record:
        missing.remove("V_a")
    if missing:
        raise ValueError(
            f"record lacks channel(s) {missing} needed by the compatibility check; mandatory: "
            f"{list(MANDATORY)} (+ dr with the side-force relation, da, dr for the roll and yaw moment "
            "relations, de for the pitch one; V_a may come from mach and T_s)"
        )
    for name in needed:
        if name in record and np.count_nonzero(np.isfinite(np.asarray(record[name].values, float))) < 2:
            raise ValueError(f"record channel {name!r} has fewer than 2 finite samples")


def _moment_axes(record, opts: CompatOptions) -> tuple[str, ...]:
    """The axes of the moment relation: the option, or where it is None roll and yaw when the
    record has both da and dr, and pitch when it has de."""
    if opts.moment_relation is not None:
        return tuple(opts.moment_relation)
    lateral = "da" in record and "dr" in record
    recorded = {"roll": lateral, "pitch": "de" in record, "yaw": lateral}
    return tuple(axis for axis in MOMENT_AXES if recorded[axis])


def _true_airspeed(record) -> tuple[np.ndarray, np.ndarray]:
    """V_a samples, or TAS = M a(T_s) at the mach samples when V_a is not recorded."""
    if "V_a" in record:
        return _samples(record, "V_a")
    t, mach = _samples(record, "mach")
    tt, ts = _samples(record, "T_s")
    return t, mach * speed_of_sound(np.interp(t, tt, ts))


def _on_ground(record, times: np.ndarray, aircraft: Aircraft, *, possibly: bool = False) -> np.ndarray:
    """Boolean ``(m,)``: weight on wheels (``wow`` interpolated, > 0.5), or radio height below the
    gear height + 1 m. ``possibly``: with ``wow``, weight on wheels at the sample at or after a
    time or at the one before it (the contact can be anywhere between a sample without weight and
    the next with it): where the gear's forces must not enter an airborne relation."""
    if "wow" in record:
        t, wow = _samples(record, "wow")
        if not possibly:
            return np.interp(times, t, wow) > 0.5
        on = wow > 0.5
        after = np.minimum(np.searchsorted(t, times), len(t) - 1)
        return on[after] | on[np.maximum(after - 1, 0)]
    if "h_radio" in record:
        t, hr = _samples(record, "h_radio")
        return np.interp(times, t, hr) < aircraft.gear_height + 1.0
    return np.zeros(times.shape, dtype=bool)


def _side_force_factor(record, times: np.ndarray, aircraft: Aircraft) -> np.ndarray:
    """k = rho S / (2 m) [1/m] at ``times`` ``(m,)`` (:func:`_air_density`)."""
    return _air_density(record, times) * aircraft.S / (2.0 * aircraft.mass)


def _air_density(record, times: np.ndarray) -> np.ndarray:
    """rho [kg/m^3] at ``times`` ``(m,)``: from h_p and T_s, else ISA at h_p, else at h_radio, else
    ISA sea level (with a DataWarning)."""
    if "h_p" in record:
        t, hp = _samples(record, "h_p")
        hp = np.interp(times, t, hp)
        if "T_s" in record:
            tt, ts = _samples(record, "T_s")
            temp = np.interp(times, tt, ts)
        else:
            temp = isa_temperature(hp)
        rho = density(isa_pressure(hp), temp)
    elif "h_radio" in record:
        t, hr = _samples(record, "h_radio")
        hr = np.interp(times, t, hr)
        rho = density(isa_pressure(hr), isa_temperature(hr))
    else:
        warnings.warn(
            "record has neither h_p nor h_radio: the side-force relation uses ISA sea-level density",
            DataWarning, stacklevel=4,
        )
        rho = np.full(times.shape, density(isa_pressure(0.0), isa_temperature(0.0)))
    return rho


@dataclass
class _Events:
    """Measurement samples of all channels sorted by time: ``channel (m,)`` index into
    ``names``, ``value (m,)``, ``aux (m, 4)`` (inputs of the aerodynamic relations, see
    :func:`kinematics.measurement`) and ``time (m,)``."""

    names: list[str]
    channel: np.ndarray
    value: np.ndarray
    aux: np.ndarray
    time: np.ndarray

    @property
    def aux0(self) -> np.ndarray:
        """First input column ``(m,)`` (the side-force relation's rudder; bench/compat_speed.py)."""
        return self.aux[:, 0]

    @property
    def aux1(self) -> np.ndarray:
        """Second input column ``(m,)`` (the side-force factor k)."""
        return self.aux[:, 1]


def _measurement_channels(record, opts: CompatOptions, aircraft: Aircraft, side_force: bool,
                          moment: tuple[str, ...] = ()):
    """``dict name -> (t, z, *aux)`` of the measurements the filter uses (finite samples)."""
    chans = {}
    for name in ("theta", "phi", "psi", "V_G", "drift", "hdot", "alpha", "V_N", "V_E"):
        if name in record:
            chans[name] = _samples(record, name)
    if "h_radio" in record:
        t, hr = _samples(record, "h_radio")
        # above h_radio_max the radio height follows the terrain, not the filter's flat datum
        low = hr <= opts.h_radio_max
        if low.any():
            # the radio height is that of the config's radio_altimeter point (the main gear), the
            # state's h that of the CG: kinematics.radio_height takes the point as its aux
            antenna = [np.full(int(low.sum()), c) for c in aircraft.radio_altimeter]
            chans["h_radio"] = (t[low], hr[low], *antenna)
    chans["V_a"] = _true_airspeed(record)
    if opts.gps_position and "lat" in record and "lon" in record and not ("V_N" in record and "V_E" in record):
        t, x_n, y_e = gps_positions(record, _gps_reference(record))
        chans["x_N"], chans["y_E"] = (t, x_n), (t, y_e)
    if opts.ground_vertical_wind:
        t, _ = _samples(record, "a_N")
        t = t[_on_ground(record, t, aircraft)]
        if len(t):
            chans["W_D"] = (t, np.zeros(len(t)))
    if opts.recorded_wind and "wind_speed" in record and "wind_from" in record:
        t, speed = _samples(record, "wind_speed")
        tf, frm = _samples(record, "wind_from")
        frm = np.interp(t, tf, np.unwrap(frm))  # direction at the speed samples
        # the air moves towards wind_from + pi
        chans["W_N"] = (t, -speed * np.cos(frm))
        chans["W_E"] = (t, -speed * np.sin(frm))
    if side_force:
        t, ay = _samples(record, "a_y")
        t_dr, dr = _samples(record, "dr")
        airborne = ~_on_ground(record, t, aircraft)
        t, ay = t[airborne], ay[airborne]
        chans["a_y"] = (t, ay, np.interp(t, t_dr, dr), _side_force_factor(record, t, aircraft))
    if opts.normal_force:
        t, an = _samples(record, "a_N")
        airborne = ~_on_ground(record, t, aircraft)
        t, an = t[airborne], an[airborne]
        chans["a_N"] = (t, an, np.zeros(len(t)), _side_force_factor(record, t, aircraft))
    if moment:
        chans.update(_moment_channels(record, aircraft, moment, opts.moment_cn_window, opts.moment_thrust))
    return chans


def _thrust_pitch_acceleration(record, times: np.ndarray, aircraft: Aircraft) -> np.ndarray:
    """The engines' pitching acceleration ``sum_i z_i T_i / Iyy`` [rad/s^2] at ``times`` ``(m,)``
    (thrust T_i along body x at the engine position r_i: M = r_i x (T_i, 0, 0), M_y = z_i T_i),
    each engine's thrust from its interpolated spool speed (N2, else N1; :func:`engine.thrust`);
    zeros where the aircraft has no thrust model or the record no spool speed of every engine."""
    names = {spool: [f"{spool}_{i + 1}" for i in range(len(aircraft.engines))] for spool in ("N2", "N1")}
    spool = next((s for s, cols in names.items() if all(c in record for c in cols)), None)
    if aircraft.thrust_model is None or spool is None or not aircraft.engines:
        return np.zeros(times.shape)
    t_va, va = _true_airspeed(record)
    rho = _air_density(record, times)
    if "T_s" in record:
        temperature = np.interp(times, *_samples(record, "T_s"))
    else:  # ISA at the pressure height (or sea level)
        temperature = isa_temperature(np.interp(times, *_samples(record, "h_p")) if "h_p" in record else 0.0)
    mach = np.interp(times, t_va, va) / speed_of_sound(temperature)
    moment = np.zeros(times.shape)
    for engine, name in zip(aircraft.engines, names[spool]):
        speed = np.interp(times, *_samples(record, name))
        moment += engine.position[2] * thrust(speed, mach, rho, aircraft.thrust_model, spool=spool)
    return moment / aircraft.Iyy


def _relation_samples(record, aircraft: Aircraft, control: str,
                      times: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Sample times ``(m,)`` [s] of one moment relation and its control there [rad]: the airborne
    samples of ``control`` where ``times`` is None, else those of ``times`` (already airborne)
    within the control's record, the control linear between its samples."""
    t, u = _samples(record, control)
    if times is None:
        airborne = ~_on_ground(record, t, aircraft, possibly=True)
        return t[airborne], u[airborne]
    inside = times[(times >= t[0]) & (times <= t[-1])]
    return inside, np.interp(inside, t, u)


def _moment_channels(record, aircraft: Aircraft, axes, cn_window: int, thrust_moment: bool = True) -> dict:
    """Pseudo-measurements of the moment relations of ``axes``, airborne: the lateral ones at the
    aileron samples, the pitch one at the accelerometer's a_N samples (module docstring, "Moment
    relations"): the angular acceleration the relation does not model (the engines' pitching
    moment with ``thrust_moment``, else 0) and the relation's inputs."""
    t_va, va = _true_airspeed(record)
    t_an, a_n = _samples(record, "a_N")
    airborne = ~_on_ground(record, t_an, aircraft, possibly=True)  # the mean must not reach the gear's forces
    t_an, a_n = t_an[airborne], a_n[airborne]
    # CN_m = a_N / (qbar S / m) = a_N / (k V^2): the normal-force coefficient the 8-Hz accelerometer
    # measures (its bias over k V^2 goes into m_0)
    cn_measured = a_n / (_side_force_factor(record, t_an, aircraft) * np.interp(t_an, t_va, va) ** 2)
    if cn_window > 1:  # centred moving mean over the accelerometer's samples (its LSB and noise)
        cn_measured = uniform_filter1d(cn_measured, cn_window, mode="nearest")
    second_inputs = {"CN_m": (t_an, cn_measured)}
    if "dr" in record:
        second_inputs["dr"] = _samples(record, "dr")
    out = {}
    for name, control, second, length, inertia in (
        ("moment_l", "da", "dr", aircraft.b, aircraft.Ixx),
        ("moment_m", "de", "CN_m", aircraft.cbar, aircraft.Iyy),
        ("moment_n", "da", "dr", aircraft.b, aircraft.Izz),
    ):
        if name not in (MOMENT_AXES[a][0] for a in axes):
            continue
        t, u = _relation_samples(record, aircraft, control, t_an if name == "moment_m" else None)
        speed = np.interp(t, t_va, va)
        # Q = qbar S l / I = (rho S / (2 m)) m V^2 l / I
        gain = _side_force_factor(record, t, aircraft) * aircraft.mass * speed**2 * length / inertia
        known = (_thrust_pitch_acceleration(record, t, aircraft) if thrust_moment and name == "moment_m"
                 else np.zeros(len(t)))
        out[name] = (t, known, gain, length / (2.0 * speed), u, np.interp(t, *second_inputs[second]))
    return out


def _gps_reference(record) -> tuple[float, float] | None:
    """Origin of x_N, y_E: ``record.meta`` ``threshold_lat``/``threshold_lon`` [rad] (the runway
    threshold, as in the truth table) where given, else ``None`` (the first GPS fix)."""
    ref = (record.meta.get("threshold_lat"), record.meta.get("threshold_lon"))
    return ref if all(v is not None and np.isfinite(v) for v in ref) else None


def _initial_position(record, t0: float) -> tuple[float, float]:
    """(x_N, y_E) at t0 from the GPS fixes about :func:`_gps_reference`; (0, 0) without GPS."""
    if "lat" not in record or "lon" not in record:
        return 0.0, 0.0
    t, x_n, y_e = gps_positions(record, _gps_reference(record))
    return float(np.interp(t0, t, x_n)), float(np.interp(t0, t, y_e))


def _resampled(chans: dict, start: float, stop: float, rate: float) -> dict:
    """The paper's way: every measurement channel PCHIP-resampled to one grid."""
    out = {}
    for name, item in chans.items():
        period = 2.0 * math.pi if name == "psi" else None
        grid, z = resample(item[0], item[1], rate, start=start, stop=stop, period=period, name=name)
        aux = [np.interp(grid, item[0], a) for a in item[2:]]
        ok = np.isfinite(z)
        out[name] = (grid[ok], z[ok], *(a[ok] for a in aux))
    return out


def _events(chans: dict) -> _Events:
    names = list(chans)
    channel = np.concatenate([np.full(len(item[0]), i) for i, item in enumerate(chans.values())])
    time = np.concatenate([item[0] for item in chans.values()])
    value = np.concatenate([item[1] for item in chans.values()])
    aux = np.zeros((len(time), 4))
    start = 0
    for item in chans.values():
        for j, a in enumerate(item[2:]):
            aux[start:start + len(item[0]), j] = a
        start += len(item[0])
    order = np.lexsort((channel, time))
    return _Events(names, channel[order], value[order], aux[order], time[order])


def _inputs(record, steps: np.ndarray, opts: CompatOptions, resampled: bool):
    """Specific forces at the steps ``(K, 3)`` and the boolean mask ``(K,)`` of steps in a gap."""
    accel = np.empty((len(steps), 3))
    in_gap = np.zeros(len(steps), dtype=bool)
    gaps = []
    for j, name in enumerate(("a_x", "a_y", "a_N")):
        t, y = _samples(record, name)
        if resampled:
            grid, y = resample(t, y, opts.resample_rate, name=name)
            ok = np.isfinite(y)
            t, y = grid[ok], y[ok]
        accel[:, j] = np.interp(steps, t, y)
        edges = np.concatenate([[steps[0]], t, [steps[-1]]])
        for i in np.flatnonzero(np.diff(edges) > opts.max_input_gap):
            lo, hi = edges[i], edges[i + 1]
            in_gap |= (steps > lo) & (steps < hi)
            gaps.append({"channel": name, "start": float(lo), "end": float(hi)})
            warnings.warn(
                f"input channel {name}: no sample from t={lo:.3f} s to t={hi:.3f} s "
                f"(longer than max_input_gap={opts.max_input_gap} s); specific force interpolated "
                f"there with {opts.gap_accel_std} m/s^2 of added process noise",
                DataWarning, stacklevel=3,
            )
    return accel, in_gap, gaps


# ----------------------------------------------------------------------------------------------
# filter
# ----------------------------------------------------------------------------------------------


def _initial_state(chans: dict, names: tuple[str, ...], opts: CompatOptions, aircraft: Aircraft, t0: float,
                   h0: float, position0: tuple[float, float]):
    """Initial state ``(n,)`` from the first samples (beta = 0) and diagonal covariance ``(n, n)``.

    The height starts from the radio height where it is used, else from ``h0``; the position
    from ``position0`` (x_N, y_E) [m].

    The heading bias is estimated (prior ``std0_heading_bias``) only when an absolute track
    reference is measured (IRS ``V_N``/``V_E`` or GPS positions); otherwise the whole solution
    could rotate with it, so it is held at 0 and the recorded heading is the reference.
    """

    def first(name, default=0.0):
        if name not in chans or not len(chans[name][0]):
            return default
        t, z = chans[name][0], chans[name][1]
        return float(np.interp(t0, t, np.unwrap(z) if name == "psi" else z))

    x = np.zeros(len(names))
    phi, theta, psi = first("phi"), first("theta"), first("psi")
    x[km.PHI], x[km.THE], x[km.PSI] = phi, theta, psi
    track = psi + first("drift")
    v_ned = np.array([first("V_G") * math.cos(track), first("V_G") * math.sin(track), -first("hdot")])
    L, _ = km.dcm(phi, theta, psi)
    x[km.U:km.W + 1] = L @ v_ned
    va, alpha = first("V_a"), first("alpha")
    # air velocity with beta = 0:  v_a = V (cos alpha, 0, sin alpha)
    air = va * np.array([math.cos(alpha), 0.0, math.sin(alpha)])
    x[km.WN:km.WD + 1] = L.T @ (x[km.U:km.W + 1] - air)
    if "h_radio" in chans and len(chans["h_radio"][0]):
        # CG height h = h_radio + (L_EB r)_down, r the radio altimeter's point; with h = 0 in x,
        # radio_height(x) = -(L_EB r)_down at the first attitude
        x[km.H] = first("h_radio") - km.radio_height(x, aircraft.radio_altimeter)[0]
    else:
        x[km.H] = h0
    x[km.XN], x[km.YE] = position0
    std = np.empty(len(names))
    std[km.U:km.W + 1] = opts.std0_velocity
    std[km.PHI:km.PSI + 1] = opts.std0_angle
    std[km.H] = opts.std0_height
    std[km.XN:km.YE + 1] = opts.std0_position
    std[km.P:km.R + 1] = opts.std0_rate
    std[km.PD:km.RD + 1] = opts.std0_rate_dot
    std[km.WN:km.WD + 1] = opts.std0_wind
    std[km.BAX:km.BAN + 1] = opts.std0_accel_bias
    std[km.BAL] = opts.std0_alpha_bias
    track_reference = any(c in chans for c in ("V_N", "V_E", "x_N", "y_E"))
    std[km.BPS] = opts.std0_heading_bias if track_reference else _HELD_STD
    if "l_0" in names:
        std[km.L0:] = opts.std0_moment
        damping = opts.std0_moment_damping
        std[km.L0 + 2], std[km.L0 + 3], std[km.M0 + 2] = damping[0], damping[0], damping[1]
        std[km.N0 + 2], std[km.N0 + 3] = damping[2], damping[2]
        for channel, start, count in MOMENT_AXES.values():
            if channel not in chans:
                std[start:start + count] = _HELD_STD
    if "CN0" in names and "a_N" in chans:
        cna, cna_std = opts.normal_force_prior
        k = float(np.interp(t0, chans["a_N"][0], chans["a_N"][3]))
        # CN0 from the first a_N sample: a_N = k V^2 (CN0 + CNa alpha)
        x[km.CN0] = first("a_N") / (k * va * va) - cna * alpha
        x[km.CNA], std[km.CN0], std[km.CNA] = cna, 0.2, cna_std
    elif "CN0" in names:
        std[km.CN0], std[km.CNA] = _HELD_STD, _HELD_STD
    for i, key in zip((km.CY0, km.CYB, km.CYDR), km.SIDE_FORCE_STATES):
        if i < len(names):
            if "a_y" not in chans:
                x[i], std[i] = 0.0, _HELD_STD
                continue
            prior = aircraft.side_force[key]
            offset = i == km.CY0 and opts.side_force_offset_std is not None
            x[i], std[i] = prior.mean, opts.side_force_offset_std if offset else prior.std
    return x, np.diag(std**2)


def _angular_acceleration_noise(opts: CompatOptions, moment: tuple[str, ...]) -> np.ndarray:
    """Random-walk densities of p_dot, q_dot, r_dot ``(3,)`` [rad/s^2/sqrt(s)]: the option, or
    where it is None :data:`_Q_ANGULAR_ACCELERATION` by axis, with or without its moment relation."""
    if opts.q_angular_acceleration is not None:
        return np.broadcast_to(np.asarray(opts.q_angular_acceleration, dtype=float), (3,))
    return np.array([_Q_ANGULAR_ACCELERATION[axis][axis in moment] for axis in MOMENT_AXES])


def _process_noise(n: int, opts: CompatOptions, q_rate_dot: np.ndarray) -> np.ndarray:
    """Continuous white-noise densities, diagonal ``(n,)`` [unit^2 / s]; ``q_rate_dot`` ``(3,)``
    the angular accelerations' (roll, pitch, yaw)."""
    q = np.empty(n)
    q[km.U:km.W + 1] = opts.q_velocity
    q[km.PHI:km.PSI + 1] = opts.q_angle
    q[km.H] = opts.q_height
    q[km.XN:km.YE + 1] = opts.q_position
    q[km.P:km.R + 1] = 1e-3 * q_rate_dot
    q[km.PD:km.RD + 1] = q_rate_dot
    q[km.WN:km.WD + 1] = opts.q_wind
    q[km.BAX:km.BAN + 1] = opts.q_accel_bias
    q[km.BAL:km.BPS + 1] = opts.q_angle_bias
    q[km.CY0:km.CYDR + 1] = opts.q_side_force
    q[km.CN0:km.CN0 + 1] = opts.q_normal_force
    q[km.CNA:km.CNA + 1] = opts.q_side_force
    q[km.L0:] = opts.q_moment
    q[[i for i in (km.L0, km.M0, km.N0) if i < n]] = opts.q_moment_bias
    return q**2


def _step_process_noise(q: np.ndarray, in_gap: np.ndarray, on_ground: np.ndarray, opts: CompatOptions) -> np.ndarray:
    """Process-noise densities per step ``(K, n)``: ``q`` ``(n,)`` airborne, plus white specific
    force in accelerometer gaps, and on the ground the gear's forces and moments between the
    accelerometer samples."""
    q_steps = np.repeat(q[None, :], len(in_gap), axis=0)
    q_steps[in_gap, km.U:km.W + 1] += opts.gap_accel_std**2
    q_steps[on_ground, km.PD:km.RD + 1] += opts.q_angular_acceleration_ground**2
    q_steps[on_ground, km.U:km.W + 1] += opts.q_velocity_ground**2
    return q_steps


@dataclass
class _FilterRun:
    history: ForwardHistory  # the stored forward pass (smoother.py, "Memory")
    nis: list  # per channel: list of (time, nis, accepted)
    outliers: list  # dicts: channel, t, value, predicted, sigma

    # whole-pass arrays, for inspection (they hold the whole pass in memory)
    @property
    def x_filt(self) -> np.ndarray:  # (K, n)
        return self.history.concatenated("x_filt")

    @property
    def P_filt(self) -> np.ndarray:  # (K, n, n)
        return self.history.concatenated("P_filt")

    @property
    def x_pred(self) -> np.ndarray:  # (K, n)
        return self.history.concatenated("x_pred")

    @property
    def P_pred(self) -> np.ndarray:  # (K, n, n)
        return self.history.concatenated("P_pred")

    @property
    def Phi(self) -> np.ndarray:  # (K - 1, n, n)
        return self.history.concatenated("into")[1:]


def _gravity(record, opts: CompatOptions) -> float:
    if opts.gravity is not None:
        return float(opts.gravity)
    if "lat" not in record:
        return G0
    height = float(np.mean(_samples(record, "h_p")[1])) if "h_p" in record else 0.0
    return km.normal_gravity(float(np.mean(_samples(record, "lat")[1])), height)


def _moment_inputs(chans: dict, steps: np.ndarray, on_ground: np.ndarray) -> dict[str, np.ndarray]:
    """The moment relations' inputs ``(Q, s, control, second input, known acceleration)`` at
    every filter step ``(K, 5)``, linear between their samples, NaN on the ground (where no
    relation holds); the known acceleration is the pseudo-measurement's value (the engines'
    pitching moment)."""
    out = {}
    for name in km.MOMENT_RATE:
        if name in chans:
            t, known, *inputs = chans[name]
            aux = np.stack([np.interp(steps, t, a) for a in (*inputs, known)], axis=1)  # (K, 5)
            aux[on_ground] = np.nan
            out[name] = aux
    return out


def _add_moment_increments(x0: np.ndarray, x1: np.ndarray, Phi: np.ndarray, inputs: dict, k: int) -> np.ndarray:
    """The predicted state ``x1`` at step ``k`` (from ``x0`` at step k - 1) with the relations'
    change of the angular accelerations over the step added, ``rate_dot += Q_k (theta . phi_k) -
    Q_k-1 (theta . phi_k-1)``, so that the random walk is on what the relations leave unexplained
    (module docstring, "Moment relation"); ``x1`` and ``Phi`` ``(n, n)``, which gets the gradient
    of that change, are updated in place."""
    active = [name for name, aux in inputs.items() if not (np.isnan(aux[k - 1, 0]) or np.isnan(aux[k, 0]))]
    lateral = any(name != "moment_m" for name in active)
    beta0 = km.air_data(x0)[0][2] if lateral else None
    beta1 = km.air_data(x1)[0][2] if lateral else None
    for name in active:
        aux = inputs[name]
        m0, g0 = km.moment_model(name, x0, aux[k - 1, :4], beta0)
        m1, g1 = km.moment_model(name, x1, aux[k, :4], beta1)
        rate = km.MOMENT_RATE[name]  # g0, g1 are zero at the rate_dot states
        x1[rate] += m1 + aux[k, 4] - m0 - aux[k - 1, 4]  # + the known (thrust) acceleration's change
        Phi[rate] += g1 @ Phi - g0
    return x1


def _forward(x0, P0, steps, accel, g, q_steps, events: _Events, step_of_event, R, opts,
             moment_inputs: dict, *, segment_steps: int | None = None) -> _FilterRun:
    """Extended Kalman filter with sequential scalar updates (Gelb 1974, sec. 6.1), stored by
    segments of ``segment_steps`` within ``opts.history_mb`` (smoother.py, "Memory").

    Raises:
        FilterDivergenceError: non-finite state or covariance.
    """
    n, K = x0.shape[0], len(steps)
    segment_steps = _SEGMENT_STEPS if segment_steps is None else segment_steps
    ptr = np.searchsorted(step_of_event, np.arange(K + 1))
    names = events.names
    angle = [nm in km.ANGLE_MEASUREMENTS for nm in names]
    gate2 = opts.gate_sigma**2
    nis = [[] for _ in names]
    outliers = []
    beyond = [None]  # the last sample accepted beyond the gate: (channel, t, value, predicted)

    def run(k0: int, k1: int, x, P, consecutive: list, log: bool):
        """Steps k0 .. k1 - 1 from the filtered ``x, P`` of step k0 - 1 (``x0, P0`` before step 0);
        ``log``: record innovations and outliers and warn (the first pass, not a replay)."""
        seg = ForwardSegment.empty(k0, k1 - k0, n)
        for k in range(k0, k1):
            i = k - k0
            if k:
                dt = steps[k] - steps[k - 1]
                x_prev = x
                x, Phi = km.transition(x, accel[k - 1], accel[k], dt, g)
                if moment_inputs:
                    x = _add_moment_increments(x_prev, x, Phi, moment_inputs, k)
                # P_k+1|k = Phi P Phi^T + Q dt   (rectangular rule for the discrete process noise)
                P = Phi @ P @ Phi.T
                P.flat[:: n + 1] += q_steps[k] * dt  # diagonal
                seg.into[i] = Phi
            else:
                seg.into[i] = np.eye(n)
            seg.x_pred[i], seg.P_pred[i] = x, P
            for j in range(ptr[k], ptr[k + 1]):
                c = events.channel[j]
                y, h = km.measurement(names[c], x, events.aux[j])
                # innovation nu = z - h(x);  heading and drift innovations wrapped to (-pi, pi]
                nu = events.value[j] - y
                if angle[c]:
                    nu = math.remainder(nu, 2.0 * math.pi)
                Ph = P @ h
                # S = H P H^T + R
                S = h @ Ph + R[c]
                ratio = nu * nu / S
                if ratio > gate2 and consecutive[c] < opts.max_consecutive_gated:
                    consecutive[c] += 1
                    if log:
                        nis[c].append((events.time[j], ratio, False))
                        outliers.append({"channel": names[c], "t": float(events.time[j]),
                                         "value": float(events.value[j]), "predicted": float(y),
                                         "sigma": float(math.sqrt(S))})
                    continue
                if ratio > gate2:
                    beyond[0] = (names[c], float(events.time[j]), float(events.value[j]), float(y))
                    if log:
                        warnings.warn(
                            f"channel {names[c]}: {consecutive[c]} consecutive samples beyond "
                            f"{opts.gate_sigma} sigma up to t={events.time[j]:.3f} s; accepting the next one "
                            "(a lasting step, or the filter is diverging)",
                            FilterWarning, stacklevel=4,
                        )
                consecutive[c] = 0
                if log:
                    nis[c].append((events.time[j], ratio, True))
                # K = P H^T / S;  x = x + K nu;  P = P - K S K^T
                gain = Ph / S
                x = x + gain * nu
                P = P - np.outer(gain, Ph)
            P = 0.5 * (P + P.T)
            if not (np.all(np.isfinite(x)) and np.all(np.isfinite(P))):
                inputs = [f"{name} (dynamic pressure from V_a, controls)" for name, aux in moment_inputs.items()
                          if np.isinf(aux[max(k - 1, 0):k + 1]).any()]
                inputs += ["specific forces"] if not np.all(np.isfinite(accel[max(k - 1, 0):k + 1])) else []
                raise _divergence(k, steps, x, P, seg.x_pred[i], beyond[0], inputs)
            seg.x_filt[i], seg.P_filt[i] = x, P
        return seg, x, P

    def replay(k0: int, k1: int, checkpoint) -> ForwardSegment:
        x, P, consecutive = checkpoint
        with np.errstate(over="ignore", invalid="ignore"):
            return run(k0, k1, x, P, list(consecutive), log=False)[0]

    history = ForwardHistory(replay, max_bytes=opts.history_mb * 2.0**20)
    x, P, consecutive = x0.copy(), P0.copy(), [0] * len(names)
    for k0 in range(0, K, segment_steps):
        checkpoint = (x.copy(), P.copy(), tuple(consecutive))
        # overflow on the way to a non-finite state is reported by FilterDivergenceError, not numpy
        with np.errstate(over="ignore", invalid="ignore"):
            seg, x, P = run(k0, min(k0 + segment_steps, K), x, P, consecutive, log=True)
        history.add(seg, checkpoint)
    return _FilterRun(history, nis, outliers)


def _divergence(k: int, steps, x, P, x_pred, beyond, inputs=()) -> FilterDivergenceError:
    """The error of a non-finite state or covariance at step ``k``: which states, the time, the
    inputs of the step that are infinite, and the last sample accepted beyond the gate
    (``(channel, t, value, predicted)`` or None), the usual way in: an absurd sample accepted
    after ``max_consecutive_gated`` gated ones."""
    names = km.state_names(True, True, True)[: len(x)]
    bad = [names[i] for i in range(len(x)) if not (np.isfinite(x[i]) and np.isfinite(P[i, i]))]
    shown = ", ".join(bad[:8]) + (f" and {len(bad) - 8} more" if len(bad) > 8 else "") if bad else \
        "covariance (off-diagonal)"
    where = "in the prediction from the previous step" if not np.all(np.isfinite(x_pred)) else "in the updates"
    cause = f"; infinite inputs: {', '.join(inputs)}" if inputs else ""
    if beyond is not None:
        cause += (f"; the last sample accepted beyond the gate: channel {beyond[0]} at t={beyond[1]:.3f} s, "
                 f"{beyond[2]:.6g} against predicted {beyond[3]:.6g}")
    return FilterDivergenceError(
        f"Kalman filter diverged at t={steps[k]:.3f} s ({where}): non-finite {shown}{cause}. Check the "
        "channels' units and values (check_plausibility, screen_record) and the measurement_std and q_* "
        "options against the data's noise"
    )


def _check_divergence(run: _FilterRun, names: list[str], opts: CompatOptions) -> dict[str, float]:
    """Mean NIS per channel; FilterWarning where a moving mean over ``nis_window`` accepted
    samples exceeds ``nis_limit`` (a consistent filter has E[NIS] = 1; Bar-Shalom, Li &
    Kirubarajan, *Estimation with Applications to Tracking and Navigation*, 2001, sec. 5.4)."""
    means = {}
    window = opts.nis_window
    for name, entries in zip(names, run.nis):
        accepted = np.array([(t, r) for t, r, ok in entries if ok]).reshape(-1, 2)  # (m, 2)
        means[name] = float(accepted[:, 1].mean()) if len(accepted) else math.nan
        if len(accepted) < window:
            continue
        moving = np.convolve(accepted[:, 1], np.ones(window) / window, mode="valid")  # (m - window + 1,)
        high = np.flatnonzero(moving > opts.nis_limit)
        if len(high):
            t0, t1 = accepted[high[0], 0], accepted[high[-1] + window - 1, 0]
            warnings.warn(
                f"channel {name}: normalised innovation squared averages up to {moving.max():.3g} "
                f"(limit {opts.nis_limit}, expected 1) between t={t0:.3f} s and t={t1:.3f} s: "
                "filter divergence or a noise level above measurement_std",
                FilterWarning, stacklevel=3,
            )
    return means


def _runway_heading(opts: CompatOptions, record, v_n: np.ndarray, v_e: np.ndarray) -> tuple[float, str]:
    if opts.runway_heading is not None:
        return float(opts.runway_heading), "option"
    meta = record.meta.get("runway_heading")
    if meta is not None and np.isfinite(meta):
        return float(meta), "record.meta"
    # circular mean of the ground track
    heading = float(np.mod(math.atan2(np.sum(v_e / np.hypot(v_n, v_e)), np.sum(v_n / np.hypot(v_n, v_e))), 2 * math.pi))
    warnings.warn(
        f"runway heading unknown (no option runway_heading, no record.meta['runway_heading']); "
        f"W_x, W_y are along/across the mean ground track {heading / RAD_PER_DEG:.1f} deg",
        DataWarning, stacklevel=3,
    )
    return heading, "mean ground track"


def _derived(x: np.ndarray, heading: float):
    """Derived outputs of one state ``(n,)``: values ``(9,)`` and gradients ``(9, n)`` of
    V, alpha, beta, W_x, W_y, W_z, wind_speed, wind_from and the lateral air velocity v_a."""
    n = x.shape[0]
    L, dL = km.dcm(x[km.PHI], x[km.THE], x[km.PSI])
    (V, alpha, beta), G = km.air_data(x, L, dL)
    va, J = km.air_velocity(x, L, dL)
    wn, we, wd = x[km.WN], x[km.WE], x[km.WD]
    w_x, w_y, w_z = runway_components(wn, we, wd, heading)
    speed, frm = wind_from_direction(wn, we)
    c, s = math.cos(heading), math.sin(heading)
    D = np.zeros((9, n))
    D[0:3] = G
    D[3, km.WN], D[3, km.WE] = -c, -s
    D[4, km.WN], D[4, km.WE] = -s, c
    D[5, km.WD] = 1.0
    s2 = max(float(speed) ** 2, 1e-12)
    D[6, km.WN], D[6, km.WE] = wn / math.sqrt(s2), we / math.sqrt(s2)
    # wind_from = atan2(-W_E, -W_N): d/dW_N = -W_E / s^2, d/dW_E = W_N / s^2
    D[7, km.WN], D[7, km.WE] = -we / s2, wn / s2
    D[8] = J[1]
    return np.array([V, alpha, beta, w_x, w_y, w_z, speed, frm, va[1]]), D


def reconstruct(record, aircraft=None, *, options: CompatOptions | None = None, quality: QualityReport | None = None,
                **overrides) -> pd.DataFrame:
    """Compatibility check of an FDR record: EKF over the kinematic equations + RTS smoother.

    Args:
        record: :class:`~neurofuzzy.flight.fdr.FDRRecord` (SI channels at their own rates); needs
            ``a_x, a_y, a_N, theta, phi, psi, V_G, drift, hdot, alpha, V_a`` (``V_a`` may come
            from ``mach`` and ``T_s``), and ``dr`` with the side-force relation. Optional channels
            used: ``h_radio``, ``V_N``, ``V_E`` (IRS), ``lat``/``lon`` (GPS, compared; fed with
            ``gps_position``), ``wow``, ``h_p``, ``T_s``.
        aircraft: :class:`~neurofuzzy.flight.aircraft.Aircraft`, a YAML path, or ``None`` (JSBSim 737).
        options: a :class:`CompatOptions`; keyword ``overrides`` replace single fields.
        quality: spikes and stuck stretches (:class:`~neurofuzzy.flight.quality.QualityReport`)
            whose samples are left out of the filter's inputs and measurements (NaN: an input is
            interpolated across, with gap noise beyond ``max_input_gap``; a control's samples
            leave its moment relation); ``None``: :func:`~neurofuzzy.flight.quality.screen_record`
            of the record with the defaults; ``QualityReport()``: none.

    Returns:
        The state table, one row per output time (``output_rate``, default 8 Hz), SI units
        (``x_N``, ``y_E`` from the runway threshold when ``record.meta`` has ``threshold_lat``,
        ``threshold_lon``, else from the first GPS fix, else from the start):
        :data:`STATE_COLUMNS` (``psi`` and ``wind_from`` in [0, 2 pi), ``p_dot, q_dot, r_dot``
        the smoothed angular-acceleration states, biases as measured minus true), ``CY0, CYb,
        CYdr`` with the side-force relation, the moment-relation parameters of the axes used
        (:data:`~neurofuzzy.flight.kinematics.MOMENT_STATES`, ``l_*`` roll, ``m_*`` pitch,
        ``n_*`` yaw), ``<name>_std`` 1-sigma columns from the smoothed
        covariance, ``outlier`` (a gated sample nearest this row) and ``observability`` in [0, 1].
        ``attrs``: ``options``, ``side_force``, ``moment_relation`` (the axes used), ``runway_heading``, ``updates`` (accepted samples
        per channel), ``outliers`` (list of dicts), ``nis_mean``, ``gaps``, ``observability``
        (summary), ``trajectory_rms`` [m] against GPS (``None`` without GPS), ``quality`` (the
        flagged stretches left out: dicts of channel, t_start, t_end, kind and the evidence).

    Raises:
        TypeError: unknown option or wrong option type; record not an FDRRecord.
        ValueError: missing mandatory channels, channels with fewer than 2 finite samples, bad
            option values, side-force relation requested for an aircraft without priors, a moment
            relation requested on a record without its controls (da, dr; de for pitch).
        FilterDivergenceError (a ValueError): the filter or the smoother diverged; the message
            names the states, the time and the channel updated last.

    Warns:
        FilterWarning: gated outliers, innovation statistics beyond ``nis_limit``.
        ObservabilityWarning: sideslip and crosswind not separable on this record.
        DataWarning: accelerometer gaps, unknown runway heading, spikes and stuck stretches left out.
    """
    opts = _resolve_options(options, overrides)
    ac = load_aircraft(aircraft)
    if quality is not None and not isinstance(quality, QualityReport):
        raise TypeError(f"quality must be a QualityReport (screen_record) or None, got {type(quality).__name__}")
    screening = screen_record(record, ac) if quality is None else quality
    screening.warn("Their samples are left out of the compatibility check (attrs['quality']).")
    record = screening.cleaned(record)
    side_force = bool(ac.side_force) if opts.side_force is None else opts.side_force
    if side_force:
        missing = [k for k in km.SIDE_FORCE_STATES if k not in ac.side_force]
        if missing:
            raise ValueError(f"aircraft {ac.name} ({ac.source}): side_force priors {missing} missing; "
                             "give them in the aircraft YAML or run with side_force=False")
    opts = _resolve_normal_force(opts, ac)
    moment = _moment_axes(record, opts)
    _check_record(record, side_force, moment)
    names = km.state_names(side_force, opts.normal_force, bool(moment))
    n = len(names)

    chans = _measurement_channels(record, opts, ac, side_force, moment)
    span = [np.asarray(record[c].t, float) for c in MANDATORY if c in record]
    t_start, t_end = min(t[0] for t in span), max(t[-1] for t in span)
    if not opts.multirate:
        chans = _resampled(chans, t_start, t_end, opts.resample_rate)
    events = _events(chans)
    out_t = uniform_grid(t_start, t_end, opts.output_rate)
    steps = np.unique(np.round(np.concatenate([events.time, out_t]), 6))  # (K,)
    step_of_event = np.searchsorted(steps, np.round(events.time, 6))
    out_idx = np.searchsorted(steps, np.round(out_t, 6))
    accel, in_gap, gaps = _inputs(record, steps, opts, not opts.multirate)

    # without a usable radio height the height is the pressure altitude at the start + integrated hdot
    # (less the field elevation where it is known: the height above the runway)
    h0 = 0.0
    if "h_p" in record:
        h0 = float(np.interp(steps[0], *_samples(record, "h_p"))) - record.meta.get("field_elevation", 0.0)
    x0, P0 = _initial_state(chans, names, opts, ac, steps[0], h0, _initial_position(record, steps[0]))
    q = _process_noise(n, opts, _angular_acceleration_noise(opts, moment))
    on_ground = _on_ground(record, steps, ac)
    q_steps = _step_process_noise(q, in_gap, on_ground, opts)
    R = np.array([opts.measurement_std.get(c, _MEASUREMENT_STD[c]) ** 2 for c in events.names])
    gravity = _gravity(record, opts)
    moment_inputs = _moment_inputs(chans, steps, on_ground)
    run = _forward(x0, P0, steps, accel, gravity, q_steps, events, step_of_event, R, opts, moment_inputs)
    nis_mean = _check_divergence(run, events.names, opts)
    if run.outliers:
        counts = pd.Series([o["channel"] for o in run.outliers]).value_counts().to_dict()
        warnings.warn(
            f"{len(run.outliers)} measurement(s) gated as outliers beyond {opts.gate_sigma} sigma "
            f"(per channel {counts}; first at t={run.outliers[0]['t']:.3f} s in {run.outliers[0]['channel']}); "
            "flagged in the 'outlier' column and attrs['outliers']",
            FilterWarning, stacklevel=2,
        )
    if opts.smoother:
        try:
            smoothed = rts_smooth(run.history, out_idx, _COVARIANCE_BLOCK)
        except np.linalg.LinAlgError as exc:
            raise FilterDivergenceError(
                f"RTS smoother diverged: a predicted covariance is singular ({exc}); check the channels' "
                "units and values (check_plausibility) and the q_* options"
            ) from exc
    else:
        smoothed = filtered_pass(run.history, out_idx, _COVARIANCE_BLOCK)
    x_out = smoothed.x[out_idx]

    # ground velocity for the runway-heading fallback
    L_out = np.stack([km.dcm(*x[km.PHI:km.PSI + 1])[0] for x in x_out])  # (M, 3, 3)
    v_ned = np.einsum("mij,mi->mj", L_out, x_out[:, km.U:km.W + 1])  # (M, 3) = L^T uvw
    heading, heading_source = _runway_heading(opts, record, v_ned[:, 0], v_ned[:, 1])

    values = np.empty((len(x_out), 9))
    D = np.empty((len(x_out), 9, len(_COVARIANCE_BLOCK)))  # (M, 9, b): the gradients' non-zero columns
    for m, x in enumerate(x_out):
        values[m], gradient = _derived(x, heading)
        D[m] = gradient[:, _COVARIANCE_BLOCK]
    derived_std = np.sqrt(np.einsum("mdi,mij,mdj->md", D, smoothed.covariance, D))  # (M, 9)
    state_std = np.sqrt(smoothed.variance)  # (M, n)

    table = {"t": out_t}
    for i, name in enumerate(names):
        table[name] = x_out[:, i]
        table[f"{name}_std"] = state_std[:, i]
    table["psi"] = np.mod(x_out[:, km.PSI], 2.0 * math.pi)
    for i, name in enumerate(("V", "alpha", "beta", "W_x", "W_y", "W_z", "wind_speed", "wind_from")):
        table[name] = values[:, i]
        table[f"{name}_std"] = derived_std[:, i]

    # observability: fraction of the prior std of the lateral air velocity removed by the data
    prior_std = np.sqrt(opts.std0_wind**2 + opts.q_wind**2 * (out_t - steps[0]))
    observability = np.clip(1.0 - derived_std[:, 8] / prior_std, 0.0, 1.0)
    flags = np.zeros(len(out_t), dtype=bool)
    if run.outliers and len(out_t) > 1:
        mids = 0.5 * (out_t[1:] + out_t[:-1])
        flags[np.searchsorted(mids, [o["t"] for o in run.outliers])] = True
    aero = ((km.SIDE_FORCE_STATES if side_force else ()) + (km.NORMAL_FORCE_STATES if opts.normal_force else ())
            + tuple(names[i] for a in moment
                    for i in range(MOMENT_AXES[a][1], MOMENT_AXES[a][1] + MOMENT_AXES[a][2])))
    columns = list(STATE_COLUMNS) + list(aero)
    std_columns = [f"{c}_std" for c in _STD_COLUMNS + aero]
    state = pd.DataFrame({c: table[c] for c in columns + std_columns})
    state["outlier"] = flags
    state["observability"] = observability

    airborne = ~_on_ground(record, out_t, ac)
    summary = _observability_summary(state, smoothed.covariance, airborne, side_force, opts)
    trajectory_rms = None
    if "lat" in record and "lon" in record:
        trajectory_rms = trajectory_vs_gps(state, record)[1]
    state.attrs.update(
        options=asdict(opts), side_force=side_force, moment_relation=moment, aircraft=ac.name, gravity=gravity, runway_heading=heading,
        runway_heading_source=heading_source,
        updates={c: sum(ok for _, _, ok in e) for c, e in zip(events.names, run.nis)},
        outliers=run.outliers, nis_mean=nis_mean, gaps=gaps, observability=summary,
        trajectory_rms=trajectory_rms,
        quality=[{"channel": f.channel, "t_start": f.t_start, "t_end": f.t_end, "kind": f.kind, **f.evidence}
                 for f in screening.flags],
    )
    return state


def _observability_summary(state, covariance, airborne, side_force: bool, opts: CompatOptions) -> dict:
    """Observability statistics over the airborne rows; ``covariance`` ``(M, b, b)`` the smoothed
    block of :data:`_COVARIANCE_BLOCK` at the rows."""
    rows = airborne if airborne.any() else np.ones(len(state), dtype=bool)
    obs = state["observability"].to_numpy()[rows]
    psi = np.unwrap(state["psi"].to_numpy()[rows])
    mid = np.flatnonzero(rows)[len(obs) // 2]
    P = covariance[mid]
    bal, wd = _COVARIANCE_BLOCK.index(km.BAL), _COVARIANCE_BLOCK.index(km.WD)
    corr = P[bal, wd] / math.sqrt(P[bal, bal] * P[wd, wd])
    summary = {
        "median": float(np.median(obs)), "min": float(obs.min()),
        "threshold": opts.observability_threshold, "side_force": side_force,
        "heading_range_deg": float((psi.max() - psi.min()) / RAD_PER_DEG),
        "b_alpha_W_D_correlation": float(corr),
    }
    summary["separable"] = summary["median"] >= opts.observability_threshold
    if not summary["separable"]:
        warnings.warn(
            f"sideslip and crosswind are not separable on this record: median observability "
            f"{summary['median']:.2f} < {opts.observability_threshold} (heading range "
            f"{summary['heading_range_deg']:.1f} deg, side-force relation "
            f"{'on' if side_force else 'off'}); beta and W_y are set mostly by the initial guess "
            "(beta = 0) and the wind's random walk. Use the side-force relation (aircraft priors).",
            ObservabilityWarning, stacklevel=3,
        )
    return summary


_TABLE2_TIMES = (60.0, 40.0, 20.0, 8.0, 7.0, 6.0, 5.0, 4.0, 3.0, 2.0, 1.0, 0.0, -1.0)


def wind_table(state: pd.DataFrame, record, times_before_touchdown=_TABLE2_TIMES, touchdown_time=None,
               *, tolerance: float = 0.5) -> pd.DataFrame:
    """Recorded against estimated wind in the form of the paper's Table 2.

    Args:
        state: output of :func:`reconstruct`.
        record: the FDR record (``wind_speed`` [m/s], ``wind_from`` [rad] where recorded).
        times_before_touchdown: seconds before touchdown (negative: after), one row each.
        touchdown_time: [s]; default ``record.meta["touchdown_time"]``.
        tolerance: a recorded sample within this many seconds of a row's time is shown there [s].

    Returns:
        One row per time, columns ``t_rel`` [s, t - t0], ``t`` [s], ``WS_fdr_kt``, ``WS_est_kt``
        [kt], ``WD_fdr_deg``, ``WD_est_deg`` [deg, direction the wind blows FROM, 0..360],
        ``Wx_est_kt`` (head wind), ``Wy_est_kt`` (crosswind from the left) [kt]. Knots and degrees
        because this is a report table. FDR cells are NaN where the recorder has no sample.

    Raises:
        ValueError: no touchdown time; a time outside the state table's span.
    """
    if touchdown_time is None:
        touchdown_time = record.meta.get("touchdown_time")
    if touchdown_time is None or not np.isfinite(touchdown_time):
        raise ValueError("wind_table needs touchdown_time (argument or record.meta['touchdown_time'])")
    rel = -np.asarray(times_before_touchdown, dtype=float)
    t = touchdown_time + rel
    t_state = state["t"].to_numpy()
    outside = t[(t < t_state[0]) | (t > t_state[-1])]
    if len(outside):
        raise ValueError(
            f"wind_table: times {outside.tolist()} s are outside the state table's span "
            f"{t_state[0]:.3f}..{t_state[-1]:.3f} s (touchdown at {touchdown_time} s)"
        )
    w_n, w_e = (np.interp(t, t_state, state[c]) for c in ("W_N", "W_E"))
    speed, frm = wind_from_direction(w_n, w_e)
    heading = state.attrs.get("runway_heading", 0.0)
    w_x, w_y, _ = runway_components(w_n, w_e, 0.0, heading)

    def recorded(name):
        if name not in record:
            return np.full(t.shape, np.nan)
        ts, ys = _samples(record, name)
        i = np.clip(np.searchsorted(ts, t), 1, len(ts) - 1)
        nearest = np.where(np.abs(ts[i - 1] - t) <= np.abs(ts[i] - t), i - 1, i)
        return np.where(np.abs(ts[nearest] - t) <= tolerance, ys[nearest], np.nan)

    return pd.DataFrame({
        "t_rel": rel, "t": t,
        "WS_fdr_kt": recorded("wind_speed") / KNOT, "WS_est_kt": speed / KNOT,
        "WD_fdr_deg": np.mod(recorded("wind_from"), 2 * math.pi) / RAD_PER_DEG, "WD_est_deg": frm / RAD_PER_DEG,
        "Wx_est_kt": w_x / KNOT, "Wy_est_kt": w_y / KNOT,
    })
