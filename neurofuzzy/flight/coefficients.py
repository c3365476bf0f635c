"""Aerodynamic coefficients from the 6-DOF equations of motion (paper section III, end).

Body axes (x forward, y right, z down), about the CG. With the specific force ``a`` at the CG
(non-gravitational force per unit mass), the body rates ``w`` and angular accelerations ``w_dot``
(inertial; the flat non-rotating earth of the FDR analysis), the engines' thrust ``T_i`` along
body x at ``r_i`` from the CG:

    F_aero = m a - sum_i (T_i, 0, 0)                                    (Newton, body axes)
    M_aero = J w_dot + w x (J w) - sum_i r_i x (T_i, 0, 0)              (Euler)

(Etkin & Reid, *Dynamics of Flight*, 3rd ed., sec. 4.7; Klein & Morelli, *Aircraft System
Identification*, 2006, sec. 3.2; ``J`` the inertia tensor with J13 = -Ixz), and

    Cx = X / (qbar S),  Cy = Y / (qbar S),  CN = -Z / (qbar S),
    Cl = L / (qbar S b),  Cm = M / (qbar S cbar),  Cn = N / (qbar S b).

From an FDR record (:func:`extract_coefficients`) the specific force is the recorded
accelerometer triad (a_x, a_y, a_N with a_z = -a_N) corrected for the biases the compatibility
check estimated (measured = true + bias) and for the accelerometer position ``r_a``:
a_cg = a_meas - [w_dot x r_a + w x (w x r_a)]. Rates and angular accelerations come from the
state table (the smoother's p, q, r, p_dot, q_dot, r_dot); thrust from the recorded N2 (N1 where
N2 is not recorded) through the aircraft's engine model (:mod:`neurofuzzy.flight.engine`) at the
spool samples, and between them from the axial force equation
(:mod:`neurofuzzy.flight.axial_thrust`; columns ``thrust``, ``thrust_std``).

Rows. By default the table has one row per sample of the accelerometer a_x (inside the state's
span): the specific forces carry broadband (turbulence) content that interpolation between their
4-Hz samples would smear, whereas the smoothed state is interpolated to those times with little
loss (PCHIP; heading unwrapped). ``row_times="state"`` keeps the state's rows instead. Rows are
produced where every channel the coefficients need has data: at the record's ends a 1-Hz or 4-s
channel (air data, engines) starts later and ends earlier than the accelerometers, and those edge
rows are left out with a DataWarning that gives the span; a gap inside the record stays as rows
with NaN (warned).

Accuracy and what limits it (bench/compat_accuracy.py, R^2 of the airborne rows against the
JSBSim truth, crosswind / microburst scenarios with the default options; the tables and the
history of the options are in bench/README.md):
- Cx 0.967 / 0.983, Cy 0.99 / 0.88, CN 0.98 / 0.99, Cl 0.993 / 0.954, Cm 0.956 / 0.898, Cn
  0.985 / 0.893. On turbulence seeds the options were not chosen on, Cm and Cx are about 0.94.
- The moments are limited by the angular accelerations: no rate gyro is recorded, so they come
  from the 4-Hz pitch and roll attitudes (0.35-deg LSB) and the 1-Hz heading, from a_y and the
  8-Hz a_N through the velocity kinematics, and from the moment relations in the 4-Hz controls
  (:mod:`neurofuzzy.flight.compat`). With the truth's angular accelerations Cl, Cm, Cn reach 1.00.
  What would improve them: recorded body rates (rate gyros at 8 Hz or more, the most effective);
  attitudes at 8 Hz or with a finer LSB; the angle of attack at 4 Hz or more.
- Cx is limited by the thrust: the spool speed is recorded every 4 s per engine and the throttle
  not at all. Between the spool samples the thrust comes from the axial force equation
  (:mod:`neurofuzzy.flight.axial_thrust`; ``thrust_std`` its 1-sigma, which covers 83-98 % of the
  errors within 2 sigma: the linear Cx model's misfit is not white). ``axial_thrust=None``
  keeps the interpolated spool speeds.

Air data:
- density from the recorded pressure altitude ``h_p`` and static temperature ``T_s``
  (rho = p(h_p) / (R T_s)); ``h_p`` alone: ISA temperature at ``h_p``; neither: ISA at the
  record's field elevation plus the state's height ``h`` (a DataWarning says so), or without a
  field elevation at ``h`` (a sea-level field; a DataWarning says so). ``read_fdr`` forms ``h_p``
  from the radio height and the field elevation (or the GPS height) where it is not recorded;
- qbar = rho V^2 / 2 with the state's true airspeed ``V``; mach = V / a(T), a = sqrt(gamma R T);
- h_b = height of the aerodynamic reference point above the ground over the span, the definition
  of JSBSim's ``aero/h_b-mac-ft`` (FGAuxiliary: (h_agl,cg - (L_EB r_arp)_down) / b, with r_arp the
  aircraft config's ``aero_reference_point``; despite the name it is not the MAC's height);
- hdot = -V_D from the state's ground-relative body velocities and Euler angles (kinematic, not
  differentiated);
- alpha_dot, beta_dot: Savitzky-Golay derivatives (local polynomial of ``derivative_order`` over
  ``derivative_window`` seconds) of the state's alpha and beta.

Rows on the ground keep their values and have ``airborne = False``: gear forces are then in the
accelerometers (notes: pitfall 6), so the downstream airborne analysis excludes them by default.
On the ground means: weight on wheels where ``wow`` is recorded (a direct measurement; a row
next to a wow sample that reads 1 counts as on the ground); at rows without wow data, the radio
altitude below ``ground_radio_altitude`` (a radio altimeter reads ~0 at main-gear contact; the
simulation's ``h_radio`` is the main-gear height); at rows without either, the state's CG height
``h`` below the aircraft's ``gear_height`` (the CG height with the gear on the ground).

Rows that read a spike or a stuck stretch of any channel (:mod:`neurofuzzy.flight.quality`;
within one sample period of it) keep their values and have ``quality_ok = False``; ``model_row =
airborne & quality_ok``, where every coefficient and control is defined, are the rows to fit
models on. A 3-sample 5-g spike of a_N on the crosswind scenario leaves 3 rows out (one of CN
6.4); on the others CN and Cm score R^2 0.98 and 0.96, as on
the valid record (before the screening: -2.9 and 0.57 on every airborne row).
"""

from __future__ import annotations

import warnings
from dataclasses import asdict, dataclass, field

import numpy as np
import pandas as pd
from scipy.interpolate import PchipInterpolator
from scipy.signal import butter, savgol_filter, sosfiltfilt

from neurofuzzy._tables import require_columns, require_finite
from neurofuzzy.errors import DataWarning
from neurofuzzy.flight.aircraft import Aircraft, load_aircraft
from neurofuzzy.flight.atmosphere import density, isa_pressure, isa_temperature, speed_of_sound
from neurofuzzy.flight.axial_thrust import AxialThrust, axial_regressors, smooth_thrust
from neurofuzzy.flight.engine import thrust
from neurofuzzy.flight.frames import body_to_ned
from neurofuzzy.flight.quality import QualityReport, screen_record
from neurofuzzy.flight.reduced_frequency import HarmonicFit, reduced_frequency
from neurofuzzy.flight.resample import is_uniform, resample, time_tolerance
from neurofuzzy.metrics import r2_score

__all__ = [
    "CoefficientOptions",
    "COEFFICIENTS",
    "PROCESSED_COLUMNS",
    "K1_CONVENTIONS",
    "specific_force_at_cg",
    "aerodynamic_coefficients",
    "extract_coefficients",
    "coefficient_r2",
]

COEFFICIENTS = ("Cx", "Cy", "CN", "Cl", "Cm", "Cn")
PROCESSED_COLUMNS = (
    "t", "Cx", "Cy", "CN", "Cl", "Cm", "Cn", "mach", "qbar", "V", "h", "h_b", "hdot", "alpha",
    "alpha_dot", "beta", "beta_dot", "phi", "p", "q", "r", "de", "da", "dr", "ds", "df", "k1", "k2",
    "thrust", "thrust_std", "airborne", "quality_ok", "model_row",
)
#: k1 = w1 L / V with L = cbar ("chord": the paper's k1 = w1 cbar / V) or cbar / 2 ("semichord":
#: the usual k1 = w1 cbar / (2V)). k2 is always w2 b / (2V).
K1_CONVENTIONS = {"chord": 1.0, "semichord": 0.5}
_STATE_COLUMNS = (
    "t", "u", "v", "w", "V", "alpha", "beta", "phi", "theta", "psi", "p", "q", "r",
    "p_dot", "q_dot", "r_dot", "h", "b_ax", "b_ay", "b_aN",
)
_CONTROLS = ("de", "da", "dr", "ds", "df")
_OPTIONAL_CONTROLS = ("ds", "df")
_ENGINE_MODES = ("symmetric", "individual")


@dataclass(frozen=True)
class CoefficientOptions:
    """Options of :func:`extract_coefficients`.

    k1_convention: ``"chord"`` (the paper's k1 = w1 cbar / V, default) or ``"semichord"``
        (k1 = w1 cbar / (2V)); see :data:`K1_CONVENTIONS`.
    harmonic_fit: window and grid of the local harmonic fits for k1 (on alpha) and k2 (on phi).
    derivative_window: Savitzky-Golay window for alpha_dot and beta_dot [s]. The default 2.75 s
        (11 samples at 4 Hz) scored best on the default scenario (R^2 against the true alpha_dot
        0.50, beta_dot 0.35; 1.25 s: 0.33, -0.02): the true rates carry turbulence content
        that the 4 Hz state does not resolve, so a longer window loses less than it smooths.
    derivative_order: polynomial order of that window.
    spool: ``"auto"`` (N2 where both engines' N2 are recorded, else N1), ``"N2"`` or ``"N1"``.
    engines: ``"symmetric"`` (default): all engines run at one spool speed, recorded by the
        engines' channels at their staggered sample times (a recorder samples N2 every 4 s, engine
        2 at another phase than engine 1), so the merged samples resolve it better and no
        spurious differential thrust from interpolating each engine separately enters Cn; a DataWarning fires where the engines' records
        disagree by more than ``asymmetry_tolerance``. ``"individual"``: each engine from its own
        channel (asymmetric thrust, engine failures).
    asymmetry_tolerance: RMS difference [% spool speed] between samples of different engines
        less than 1 s apart above which ``engines="symmetric"`` warns (it sees only asymmetries
        larger than the change of the spool speed over that spacing).
    row_times: ``"a_x"`` (default): one row per sample of the longitudinal accelerometer; or any
        channel name; or ``"state"``: the state table's rows (module docstring, "Rows").
    mass: aircraft mass [kg]; ``None``: the aircraft config's.
    ground_radio_altitude: radio altitude [m] below which a row is on the ground, used only where
        ``wow`` is not recorded (module docstring).
    axial_thrust: :class:`~neurofuzzy.flight.axial_thrust.AxialThrust` (default): the thrust
        between the spool samples from the axial force equation (with ``engines="symmetric"``);
        ``None``: the interpolated spool speeds alone (module docstring, "Cx").
    """

    k1_convention: str = "chord"
    harmonic_fit: HarmonicFit = field(default_factory=HarmonicFit)
    derivative_window: float = 2.75
    derivative_order: int = 2
    spool: str = "auto"
    engines: str = "symmetric"
    asymmetry_tolerance: float = 5.0
    row_times: str = "a_x"
    mass: float | None = None
    ground_radio_altitude: float = 0.5
    axial_thrust: AxialThrust | None = field(default_factory=AxialThrust)

    def __post_init__(self):
        if self.k1_convention not in K1_CONVENTIONS:
            raise ValueError(
                f'Invalid k1_convention "{self.k1_convention}". Must be one of {list(K1_CONVENTIONS)}'
            )
        if self.spool not in ("auto", "N2", "N1"):
            raise ValueError(f'Invalid spool "{self.spool}". Must be one of [\'auto\', \'N2\', \'N1\']')
        if self.engines not in _ENGINE_MODES:
            raise ValueError(f'Invalid engines "{self.engines}". Must be one of {list(_ENGINE_MODES)}')
        if not self.asymmetry_tolerance > 0:
            raise ValueError(f"asymmetry_tolerance must be positive [%], got {self.asymmetry_tolerance!r}")
        if not isinstance(self.harmonic_fit, HarmonicFit):
            raise TypeError(f"harmonic_fit must be a HarmonicFit, got {self.harmonic_fit!r}")
        if not self.derivative_window > 0:
            raise ValueError(f"derivative_window must be positive [s], got {self.derivative_window!r}")
        if self.derivative_order < 1:
            raise ValueError(f"derivative_order must be >= 1, got {self.derivative_order!r}")
        if self.mass is not None and not self.mass > 0:
            raise ValueError(f"mass must be positive [kg] or None, got {self.mass!r}")
        if self.axial_thrust is not None and not isinstance(self.axial_thrust, AxialThrust):
            raise TypeError(f"axial_thrust must be an AxialThrust or None, got {self.axial_thrust!r}")
        if not np.isfinite(self.ground_radio_altitude):
            raise ValueError(f"ground_radio_altitude must be finite [m], got {self.ground_radio_altitude!r}")


def specific_force_at_cg(a_measured, omega, omega_dot, position):
    """Specific force at the CG from an accelerometer at ``position`` [m, body axes from the CG].

    a_cg = a_meas - [w_dot x r + w x (w x r)]   (rigid-body kinematics; Klein & Morelli 2006, sec. 10.2)

    Args: ``a_measured`` ``(N, 3)`` [m/s^2]; ``omega`` ``(N, 3)`` [rad/s]; ``omega_dot``
    ``(N, 3)`` [rad/s^2]; ``position`` ``(3,)`` [m]. Returns ``(N, 3)`` [m/s^2].
    """
    r = np.broadcast_to(np.asarray(position, dtype=float), np.shape(omega))
    omega = np.asarray(omega, dtype=float)
    return np.asarray(a_measured, dtype=float) - (
        np.cross(omega_dot, r) + np.cross(omega, np.cross(omega, r))
    )


def aerodynamic_coefficients(a_cg, omega, omega_dot, engine_thrust, engine_positions, mass,
                             inertia, qbar, S, b, cbar) -> dict[str, np.ndarray]:
    """The six body-axis coefficients about the CG from the motion (module docstring).

    Args:
        a_cg: specific force at the CG, body axes, ``(N, 3)`` [m/s^2].
        omega: body rates p, q, r, ``(N, 3)`` [rad/s].
        omega_dot: their time derivatives, ``(N, 3)`` [rad/s^2].
        engine_thrust: thrust of each engine along body x, ``(N, n_engines)`` [N].
        engine_positions: engine positions from the CG, body axes, ``(n_engines, 3)`` [m].
        mass: ``()`` or ``(N,)`` [kg].
        inertia: inertia tensor about the CG, ``(3, 3)`` or ``(N, 3, 3)`` [kg m^2].
        qbar: dynamic pressure, ``(N,)`` [Pa].
        S, b, cbar: reference area [m^2], span and mean chord [m].

    Returns:
        dict ``Cx, Cy, CN, Cl, Cm, Cn`` -> ``(N,)``.
    """
    a_cg, omega, omega_dot = (np.asarray(x, dtype=float) for x in (a_cg, omega, omega_dot))
    n = a_cg.shape[0]
    thrust_n = np.asarray(engine_thrust, dtype=float).reshape(n, -1)  # (N, n_engines)
    positions = np.asarray(engine_positions, dtype=float).reshape(-1, 3)  # (n_engines, 3)
    if thrust_n.shape[1] != positions.shape[0]:
        raise ValueError(
            f"engine_thrust has {thrust_n.shape[1]} engines, engine_positions {positions.shape[0]}"
        )
    mass = np.asarray(mass, dtype=float)
    J = np.broadcast_to(np.asarray(inertia, dtype=float), (n, 3, 3))  # (N, 3, 3)
    thrust_vectors = np.zeros(thrust_n.shape + (3,))  # (N, n_engines, 3)
    thrust_vectors[..., 0] = thrust_n
    # F_aero = m a - sum_i T_i   (Newton in body axes: Etkin & Reid sec. 4.7; Klein & Morelli sec. 3.2)
    force = mass.reshape(-1, 1) * a_cg - thrust_vectors.sum(axis=1)  # (N, 3)
    J_omega = np.einsum("nij,nj->ni", J, omega)  # (N, 3)
    # M_aero = J w_dot + w x J w - sum_i r_i x T_i   (Euler: Etkin & Reid sec. 4.7; Klein & Morelli sec. 3.2)
    moment = (
        np.einsum("nij,nj->ni", J, omega_dot)
        + np.cross(omega, J_omega)
        - np.cross(positions[None, :, :], thrust_vectors).sum(axis=1)
    )  # (N, 3)
    qs = np.asarray(qbar, dtype=float) * S  # (N,)
    return {
        "Cx": force[:, 0] / qs,
        "Cy": force[:, 1] / qs,
        "CN": -force[:, 2] / qs,
        "Cl": moment[:, 0] / (qs * b),
        "Cm": moment[:, 1] / (qs * cbar),
        "Cn": moment[:, 2] / (qs * b),
    }


def _check_state(state: pd.DataFrame) -> np.ndarray:
    if not isinstance(state, pd.DataFrame):
        raise TypeError(f"state must be the DataFrame of reconstruct(), got {type(state).__name__}")
    require_columns(state, _STATE_COLUMNS, "state table (docs/interfaces.md 'State table')")
    require_finite(state, _STATE_COLUMNS, "state table")
    t = state["t"].to_numpy(dtype=float)
    dt = np.diff(t)
    if t.size < 2 or not np.all(dt > 0) or not np.allclose(dt, dt[0], rtol=1e-6, atol=1e-9):
        raise ValueError("state table: column 't' must be a uniform, strictly increasing time grid [s]")
    return t


def _resampled(times, values, t, name, max_gap=None):
    """Samples ``(times, values)`` PCHIP-resampled to the uniform times ``t`` ``(N,)`` (any phase);
    NaN in gaps and outside the samples' span (:func:`neurofuzzy.flight.resample.resample`)."""
    rate = (t.size - 1) / (t[-1] - t[0])  # the mean step: robust to rounded times
    phase = t[0] - np.floor(t[0] * rate) / rate  # resample() grids are multiples of 1/rate
    index = np.round((t - phase) * rate).astype(np.int64)  # (N,)
    if not np.allclose(index / rate + phase, t, rtol=0.0, atol=time_tolerance(t, 1.0 / rate)):
        raise ValueError(f"channel {name!r}: the row times are not a uniform grid of rate {rate:g} Hz")
    half_step = 0.5 / rate
    grid, resampled = resample(np.asarray(times) - phase, values, rate, start=t[0] - phase - half_step,
                               stop=t[-1] - phase + half_step, max_gap=max_gap, name=name)
    out = np.full(t.shape, np.nan)
    found = np.searchsorted(np.round(grid * rate).astype(np.int64), index)
    hit = found < grid.size
    hit[hit] = np.round(grid[found[hit]] * rate).astype(np.int64) == index[hit]
    out[hit] = resampled[found[hit]]
    return out


def _on_state_times(record, name: str, t: np.ndarray) -> np.ndarray:
    """Channel ``name`` at the row times ``t`` ``(N,)`` (uniform)."""
    ch = record[name]
    return _resampled(ch.t, ch.values, t, name)


def _rows(state: pd.DataFrame, record, row_times: str) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Row times ``(N,)`` and the state columns there (module docstring, "Rows")."""
    t_state = _check_state(state)
    col = {c: state[c].to_numpy(dtype=float) for c in _STATE_COLUMNS}
    if row_times == "state":
        return t_state, col
    if row_times not in record:
        raise ValueError(f"row_times {row_times!r}: the record has no such channel; use 'state' or a channel")
    t = record[row_times].t
    t = t[(t >= t_state[0]) & (t <= t_state[-1])]
    if not is_uniform(t):  # within the rounding of times of this magnitude
        steps = np.diff(t)
        i = int(np.argmax(steps))
        raise ValueError(
            f"row_times {row_times!r}: its samples inside the state's span are not uniform (a "
            f"{steps[i]:.3g}-s gap at t = {t[i]:.3f}..{t[i + 1]:.3f} s against {np.median(steps):.3g}-s steps); "
            "to process a record with gaps take the state's rows, which run through the gap with NaN "
            "coefficients there (row_times='state'; on the command line --set coefficients.row_times=state)")
    col["psi"] = np.unwrap(col["psi"])
    # the smoothed state between its rows: PCHIP (no overshoot)
    out = {c: PchipInterpolator(t_state, v)(t) for c, v in col.items()}
    out["psi"] = np.mod(out["psi"], 2.0 * np.pi)
    out["t"] = t
    return t, out


def _density_and_temperature(record, t, h):
    """rho [kg/m^3], T [K] at ``t`` ``(N,)``, and a description of their source."""
    if "h_p" in record:
        h_p = _on_state_times(record, "h_p", t)
        if "T_s" in record:
            temp, source = _on_state_times(record, "T_s", t), "h_p, T_s"
        else:
            temp, source = isa_temperature(h_p), "h_p, ISA temperature"
        # rho = p(h_p) / (R T)
        return density(isa_pressure(h_p), temp), temp, source
    elevation = record.meta.get("field_elevation")
    if elevation is not None:
        # the state's h is the height above the runway
        warnings.warn(
            f"record has no pressure altitude h_p: density and Mach use the ISA at the field elevation "
            f"{elevation:.0f} m + the state's height h",
            DataWarning,
            stacklevel=3,
        )
        temp = isa_temperature(elevation + h)
        return density(isa_pressure(elevation + h), temp), temp, "ISA at field elevation + h"
    warnings.warn(
        "record has no pressure altitude h_p and no field elevation: density and Mach use the ISA at "
        "the state's height h (a sea-level field; a 600-ft field makes CN 1.4 % low); give the field "
        "elevation (read_fdr field_elevation_ft, the mapping's runway.field_elevation_ft)",
        DataWarning,
        stacklevel=3,
    )
    temp = isa_temperature(h)
    return density(isa_pressure(h), temp), temp, "ISA at h (sea-level field)"


def _merged_spool(record, names, tolerance) -> tuple[np.ndarray, np.ndarray, float]:
    """The samples of all engines' channels as one spool-speed series (symmetric engines):
    times ``(M,)``, values ``(M,)`` (the mean of coincident samples) and the longest gap [s] that
    is not a gap (judged on each engine's own sampling, not on the merged, clustered times).

    Symmetry is checked on the pairs of samples of different engines less than 1 s apart.
    """
    channels = [record[c] for c in names]
    times = np.concatenate([c.t for c in channels])
    values = np.concatenate([c.values for c in channels])
    engine = np.concatenate([np.full(len(c), i) for i, c in enumerate(channels)])
    order = np.argsort(times, kind="stable")
    times, values, engine = times[order], values[order], engine[order]
    close = (np.diff(times) < 1.0) & (engine[1:] != engine[:-1])
    difference = (values[1:] - values[:-1])[close]
    difference = difference[np.isfinite(difference)]
    if difference.size and np.sqrt(np.mean(difference**2)) > tolerance:
        warnings.warn(
            f"channels {names} differ by {np.sqrt(np.mean(difference**2)):.2f} % RMS between samples "
            f"less than 1 s apart (tolerance {tolerance} %): the engines are not symmetric; "
            "use engines='individual'",
            DataWarning,
            stacklevel=4,
        )
    unique, inverse = np.unique(times, return_inverse=True)
    merged = np.bincount(inverse, weights=values) / np.bincount(inverse)
    max_gap = 2.5 * max(float(np.median(np.diff(c.t))) for c in channels)
    return unique, merged, max_gap


def _engine_thrust(record, t, mach, rho, aircraft: Aircraft, options: CoefficientOptions):
    """Thrust of each engine at the rows ``(N, n_engines)`` [N] from the interpolated spool
    speeds, the spool used, and with ``engines="symmetric"`` the total thrust at the spool samples
    ``(times (M,), thrust (M,))`` (else None)."""
    if aircraft.thrust_model is None:
        raise ValueError(f"aircraft {aircraft.name} ({aircraft.source}) has no thrust_model section")
    n_engines = len(aircraft.engines)
    names = {s: [f"{s}_{i + 1}" for i in range(n_engines)] for s in ("N2", "N1")}
    spool = options.spool
    if spool == "auto":
        spool = "N2" if all(c in record for c in names["N2"]) else "N1"
    missing = [c for c in names[spool] if c not in record]
    if missing:
        raise ValueError(
            f"record has no {missing} channel(s): thrust of the {n_engines} engines needs "
            f"{names[spool]} (or the other spool with spool='auto')"
        )

    def engine_model(speed, mach, rho):
        finite = np.isfinite(speed) & np.isfinite(mach) & np.isfinite(rho)
        out = np.full(speed.shape, np.nan)
        out[finite] = thrust(speed[finite], mach[finite], rho[finite], aircraft.thrust_model, spool=spool)
        return out

    samples = None
    if options.engines == "symmetric":
        times, speeds, max_gap = _merged_spool(record, names[spool], options.asymmetry_tolerance)
        merged = _resampled(times, speeds, t, "+".join(names[spool]), max_gap=max_gap)
        per_engine = np.repeat(engine_model(merged, mach, rho)[:, None], n_engines, axis=1)  # (N, n_e)
        span = (times >= t[0]) & (times <= t[-1])
        times, speeds = times[span], speeds[span]
        samples = (times, n_engines * engine_model(speeds, np.interp(times, t, mach), np.interp(times, t, rho)))
    else:
        per_engine = np.stack(
            [engine_model(_on_state_times(record, c, t), mach, rho) for c in names[spool]], axis=1
        )  # (N, n_e)
    return per_engine, spool, samples


def _airborne(record, t, h, aircraft: Aircraft, options: CoefficientOptions) -> tuple[np.ndarray, str]:
    """``(N,)`` True where airborne, and the criteria used (module docstring).

    Each criterion decides the rows where its channel has data; the next one the rest.
    """
    ground = np.full(t.shape, np.nan)  # 1 ground, 0 airborne, NaN undecided
    sources = []
    if "wow" in record:
        # any weight on wheels in the interval around a row counts: the wheels may touch between
        # two wow samples, and the gear forces are then already in the accelerometers
        wow = _on_state_times(record, "wow", t)
        ground = np.where(np.isfinite(wow), wow > 0.0, np.nan)
        sources.append("wow")
    if "h_radio" in record and np.isnan(ground).any():
        radio = _on_state_times(record, "h_radio", t)
        ground = np.where(np.isnan(ground) & np.isfinite(radio), radio < options.ground_radio_altitude, ground)
        sources.append(f"h_radio < {options.ground_radio_altitude} m")
    if np.isnan(ground).any():
        ground = np.where(np.isnan(ground), h < aircraft.gear_height, ground)
        sources.append(f"state h < gear_height {aircraft.gear_height} m")
    return ground == 0.0, ", then ".join(sources)


def _derivative(x, dt, options: CoefficientOptions):
    n_window = int(round(options.derivative_window / dt)) // 2 * 2 + 1
    if n_window <= options.derivative_order:
        raise ValueError(
            f"derivative_window {options.derivative_window} s is {n_window} samples at dt = {dt} s; "
            f"need more than derivative_order = {options.derivative_order}"
        )
    # Savitzky-Golay: derivative of the local least-squares polynomial
    return savgol_filter(x, n_window, options.derivative_order, deriv=1, delta=dt, mode="interp")


def extract_coefficients(state: pd.DataFrame, record, aircraft=None, *,
                         options: CoefficientOptions | None = None,
                         quality: QualityReport | None = None) -> pd.DataFrame:
    """The processed table: coefficients, air data, controls, reduced frequencies, airborne flag.

    Args:
        state: the state table of :func:`neurofuzzy.flight.reconstruct` (uniform times; needs
            ``t, u, v, w, V, alpha, beta, phi, theta, psi, p, q, r, p_dot, q_dot, r_dot, h,
            b_ax, b_ay, b_aN``), ``(N, ...)``.
        record: the :class:`~neurofuzzy.flight.fdr.FDRRecord` it came from (accelerometers,
            controls, N1/N2, and h_p, T_s, wow, h_radio where recorded).
        aircraft: :class:`~neurofuzzy.flight.aircraft.Aircraft`, a YAML path, or None (JSBSim 737).
        options: :class:`CoefficientOptions`.
        quality: the record's spikes and stuck stretches
            (:class:`~neurofuzzy.flight.quality.QualityReport`); ``None``:
            :func:`~neurofuzzy.flight.quality.screen_record` with the defaults, as ``reconstruct``
            does; ``QualityReport()``: none.

    Returns:
        DataFrame ``(N, 33)`` with :data:`PROCESSED_COLUMNS` (SI, radians; docs/interfaces.md
        "Processed table"). NaN where a needed channel has no data (outside its span or in a gap;
        a DataWarning counts them). ``quality_ok`` is False on the rows within one sample period
        of a flagged sample of any channel (the row's coefficients and inputs read it, the
        state there was bridged over it); such rows keep their values. ``model_row =
        airborne & quality_ok`` where every coefficient and control is defined: the rows to fit
        models on. ``attrs``: ``options``, ``aircraft``,
        ``spool``, ``density``, ``airborne_source``, ``k1_reference_length`` [m], ``quality``
        (the flagged stretches, dicts).

    Raises:
        TypeError: state not a DataFrame. ValueError: missing state columns or channels, NaN in
        the state, non-uniform state times, an aircraft without a thrust model.
    """
    options = CoefficientOptions() if options is None else options
    if not isinstance(options, CoefficientOptions):
        raise TypeError(f"options must be a CoefficientOptions, got {options!r}")
    ac = load_aircraft(aircraft)
    missing = [c for c in ("a_x", "a_y", "a_N", "de", "da", "dr") if c not in record]
    if missing:
        raise ValueError(f"record has no {missing} channel(s); extract_coefficients needs them")
    t, col = _rows(state, record, options.row_times)
    dt = t[1] - t[0]
    omega = np.stack([col["p"], col["q"], col["r"]], axis=1)  # (N, 3)
    omega_dot = np.stack([col["p_dot"], col["q_dot"], col["r_dot"]], axis=1)  # (N, 3)

    # measured = true + bias; a_z = -a_N (body z down)
    a_measured = np.stack(
        [
            _on_state_times(record, "a_x", t) - col["b_ax"],
            _on_state_times(record, "a_y", t) - col["b_ay"],
            -(_on_state_times(record, "a_N", t) - col["b_aN"]),
        ],
        axis=1,
    )  # (N, 3)
    a_cg = specific_force_at_cg(a_measured, omega, omega_dot, ac.accelerometer_position)

    rho, temperature, density_source = _density_and_temperature(record, t, col["h"])
    # qbar = rho V^2 / 2;  M = V / sqrt(gamma R T)
    qbar = 0.5 * rho * col["V"] ** 2
    mach = col["V"] / speed_of_sound(temperature)
    controls = {}
    for name in _CONTROLS:
        if name in record:
            controls[name] = _on_state_times(record, name, t)
        elif name in _OPTIONAL_CONTROLS:
            warnings.warn(f"record has no {name!r} channel: column {name} is NaN", DataWarning,
                          stacklevel=2)
            controls[name] = np.full(t.shape, np.nan)
    airborne, airborne_source = _airborne(record, t, col["h"], ac, options)
    if quality is not None and not isinstance(quality, QualityReport):
        raise TypeError(f"quality must be a QualityReport (screen_record) or None, got {type(quality).__name__}")
    screening = screen_record(record, ac) if quality is None else quality
    quality_ok = ~screening.rows_touched(t, record)
    mass = ac.mass if options.mass is None else options.mass

    engine_thrust, spool, samples = _engine_thrust(record, t, mach, rho, ac, options)
    thrust_total, thrust_std = engine_thrust.sum(axis=1), np.full(t.shape, np.nan)
    if options.axial_thrust is not None and samples is not None:
        n_engines = len(ac.engines)
        rated = n_engines * (1.0 - ac.thrust_model.bleed) * ac.thrust_model.max_thrust
        q_hat = col["q"] * ac.cbar / (2.0 * col["V"])
        smoothed, thrust_std = smooth_thrust(
            t, *samples, mass * a_cg[:, 0], qbar * ac.S, axial_regressors(col["alpha"], controls["de"], q_hat),
            airborne & quality_ok, rated, options.axial_thrust,
        )
        # no thrust where the spool speeds have none (gaps, outside their span): nothing is bridged
        covered = np.isfinite(thrust_total)
        thrust_total = np.where(covered, smoothed, np.nan)
        thrust_std = np.where(covered, thrust_std, np.nan)
        engine_thrust = np.repeat(thrust_total[:, None] / n_engines, n_engines, axis=1)
    coefficients = aerodynamic_coefficients(
        a_cg, omega, omega_dot, engine_thrust, [e.position for e in ac.engines], mass,
        ac.inertia_tensor, qbar, ac.S, ac.b, ac.cbar,
    )

    L_eb = body_to_ned(col["phi"], col["theta"], col["psi"])  # (N, 3, 3)
    # h_b = (h_cg - (L_EB r_arp)_down) / b   (JSBSim FGAuxiliary, aero/h_b-mac-ft)
    h_b = (col["h"] - L_eb[:, 2, :] @ np.asarray(ac.aero_reference_point)) / ac.b
    # hdot = -V_D = -(L_EB (u, v, w))_down
    hdot = -np.einsum("nj,nj->n", L_eb[:, 2, :], np.stack([col["u"], col["v"], col["w"]], axis=1))

    k1_length = K1_CONVENTIONS[options.k1_convention] * ac.cbar
    table = pd.DataFrame({
        "t": t,
        **coefficients,
        "mach": mach,
        "qbar": qbar,
        "V": col["V"],
        "h": col["h"],
        "h_b": h_b,
        "hdot": hdot,
        "alpha": col["alpha"],
        "alpha_dot": _derivative(col["alpha"], dt, options),
        "beta": col["beta"],
        "beta_dot": _derivative(col["beta"], dt, options),
        "phi": col["phi"],
        "p": col["p"],
        "q": col["q"],
        "r": col["r"],
        **controls,
        "k1": reduced_frequency(t, col["alpha"], col["V"], k1_length, options.harmonic_fit),
        "k2": reduced_frequency(t, col["phi"], col["V"], ac.b / 2.0, options.harmonic_fit),
        "thrust": thrust_total,
        "thrust_std": thrust_std,
        "airborne": airborne,
        "quality_ok": quality_ok,
        "model_row": airborne & quality_ok,
    })[list(PROCESSED_COLUMNS)]
    incomplete = table[list(COEFFICIENTS) + ["mach", "de", "da", "dr"]].isna().any(axis=1).to_numpy()
    complete = np.flatnonzero(~incomplete)
    if complete.size == 0:
        raise ValueError("no row has all the channels the coefficients need (accelerometers, air data, "
                         "controls, engines); their time spans do not overlap")
    # Rows before the first complete one and after the last lie outside some channel's span (a 1-Hz
    # or 4-s channel starts later and ends earlier than the accelerometers): they are not produced.
    first, last = complete[0], complete[-1]
    if first > 0 or last < len(table) - 1:
        warnings.warn(
            f"processed rows cover t = {t[first]:.2f}..{t[last]:.2f} s, where every channel has data: "
            f"{first} row(s) at the start and {len(table) - 1 - last} at the end of the state's span lie "
            "outside a channel's span and are not produced",
            DataWarning,
            stacklevel=2,
        )
        table = table.iloc[first:last + 1].reset_index(drop=True)
        incomplete, t = incomplete[first:last + 1], t[first:last + 1]
    if incomplete.any():
        rows = np.flatnonzero(incomplete)
        # a row with a NaN coefficient or control is no model row: the models fit only complete rows
        table["model_row"] = table["model_row"].to_numpy() & ~incomplete
        warnings.warn(
            f"{rows.size} of {len(table)} rows (t = {t[rows[0]]:.2f} s first) have NaN coefficients "
            "or controls: a channel has a gap there (model_row is False on them)",
            DataWarning,
            stacklevel=2,
        )
    flagged = ~table["quality_ok"].to_numpy()
    if flagged.any():
        warnings.warn(
            f"{int(flagged.sum())} of {len(table)} rows (t = {table['t'].iloc[np.argmax(flagged)]:.2f} s first) "
            f"touch samples flagged as spikes or stuck ({', '.join(screening.channels)}): quality_ok and "
            "model_row are False there (attrs['quality'])",
            DataWarning,
            stacklevel=2,
        )
    table.attrs.update(
        options=asdict(options), aircraft=ac.name, spool=spool, density=density_source,
        airborne_source=airborne_source, k1_reference_length=k1_length,
        quality=[{"channel": f.channel, "t_start": f.t_start, "t_end": f.t_end, "kind": f.kind, **f.evidence}
                 for f in screening.flags],
    )
    return table


def coefficient_r2(processed: pd.DataFrame, truth: pd.DataFrame, *, airborne_only: bool = True,
                   truth_bandwidth: float | None = None, columns=COEFFICIENTS) -> dict[str, float]:
    """R^2 (Eq. 6) of the processed coefficients against the truth table's, per coefficient.

    The truth (at the simulation rate) is linearly interpolated to the processed times; rows with
    ``airborne = False`` (when ``airborne_only``) and rows with NaN are left out of the score.
    With ``truth_bandwidth`` [Hz] the truth is first low-pass filtered (4th-order Butterworth,
    forward and backward: zero phase) to what a record of that bandwidth can hold (the Nyquist
    frequency of a 4 Hz record is 2 Hz); the truth's content above it is not recoverable from the
    record and would otherwise be scored as estimation error.

    Args: ``processed`` ``(N, ...)`` from :func:`extract_coefficients`; ``truth`` ``(M, ...)``
    from :func:`neurofuzzy.simulation.simulate` (columns ``t`` and the coefficients).
    Returns: dict coefficient -> R^2, plus ``"n_rows"`` (rows scored).
    """
    missing = [c for c in ("t", *columns) if c not in truth.columns or c not in processed.columns]
    if missing:
        raise ValueError(f"coefficient_r2: columns {missing} missing in the processed or truth table")
    t = processed["t"].to_numpy(dtype=float)
    t_truth = truth["t"].to_numpy(dtype=float)
    rows = (t >= t_truth[0]) & (t <= t_truth[-1])
    if airborne_only:
        rows &= processed["airborne"].to_numpy(dtype=bool)
    true_columns = {c: truth[c].to_numpy(dtype=float) for c in columns}
    if truth_bandwidth is not None:
        rate = 1.0 / np.median(np.diff(t_truth))
        if not 0 < truth_bandwidth < rate / 2:
            raise ValueError(
                f"truth_bandwidth must be in (0, {rate / 2:g}) Hz (the truth's Nyquist), got {truth_bandwidth!r}"
            )
        sos = butter(4, truth_bandwidth, fs=rate, output="sos")
        # the ground roll's gear forces would ring into the airborne rows: filter the airborne span
        span = t_truth <= t[rows].max() + 5.0 / truth_bandwidth if rows.any() else slice(None)
        for c in columns:
            true_columns[c] = np.interp(t_truth, t_truth[span], sosfiltfilt(sos, true_columns[c][span]))
    estimated = processed.loc[rows, list(columns)].to_numpy(dtype=float)  # (n, 6)
    true = np.stack([np.interp(t[rows], t_truth, true_columns[c]) for c in columns], 1)  # (n, 6)
    finite = np.isfinite(estimated).all(axis=1) & np.isfinite(true).all(axis=1)
    if not finite.any():
        raise ValueError("coefficient_r2: no rows left to score (none airborne, finite and in the truth's span)")
    scores = {c: r2_score(estimated[finite, j], true[finite, j]) for j, c in enumerate(columns)}
    scores["n_rows"] = int(finite.sum())
    return scores
