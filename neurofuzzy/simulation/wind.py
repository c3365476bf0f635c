"""Scenario wind field: mean-wind schedule, 1-cos discrete gusts, Dryden turbulence, microburst.

The field is evaluated along the flight path in runway coordinates: ``x`` [m] along the landing
direction from the runway threshold (negative on the approach), ``y`` [m] to the right of the
centre line, ``h`` [m] above the ground. All velocities returned are the velocity of the air
(the direction it moves TO) in NED axes [m/s]; schedules in the scenario files give the
direction the wind blows FROM, as forecasts and recorders do.

Parts (each optional, summed):

- ``schedule``: mean wind against distance to the threshold or against height AGL. Since the
  touchdown time is not known before the flight, the schedule is not indexed by time: the
  default coordinate is ``x`` (distance), which maps to time-to-touchdown through the ground
  speed and keeps advancing through flare and rollout (height stops changing at touchdown).
  The FROM direction is interpolated along the shorter arc, the speed linearly; beyond the end
  points the end values hold.
- ``gusts``: 1-cos discrete gusts (MIL-F-8785C sec. 3.7.4), placed along ``x``.
- ``turbulence``: translational Dryden turbulence (MIL-F-8785C / MIL-HDBK-1797 low-altitude
  model), in the low-altitude model's axes: u along the horizontal mean wind, v across it,
  w down (runway axes where there is no mean wind), from a seeded generator; no rotational
  turbulence (see notes/jsbsim-737.md pitfall 5).
- ``microbursts``: the Oseguera-Bowles axisymmetric downburst (NASA TM-100632, 1988).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from neurofuzzy.flight.units import FOOT, KNOT

__all__ = [
    "WindField",
    "WindConfig",
    "SchedulePoint",
    "GustConfig",
    "TurbulenceConfig",
    "MicroburstConfig",
    "dryden_scales",
    "microburst_velocity",
]

_SCHEDULE_COORDINATES = ("distance", "height")
_GUST_AXES = ("longitudinal", "lateral", "vertical")
# Oseguera-Bowles shape constants (TM-100632, eq. 3): c1, c2 of the vertical profile.
_OB_C1 = -0.15
_OB_C2 = -3.2175
# max over x of (1 - exp(-x^2)) / x, reached at x = r/R = 1.1209
_OB_RADIAL_PEAK = 0.638160
_SQRT3 = math.sqrt(3.0)


@dataclass(frozen=True)
class SchedulePoint:
    """One point of the mean-wind schedule: at ``at`` (m of distance or height), wind FROM
    ``from_deg`` [deg true] at ``speed_kt`` [kt]."""

    at: float
    from_deg: float
    speed_kt: float


@dataclass(frozen=True)
class GustConfig:
    """A 1-cos discrete gust starting at ``start_m`` (runway x) over ``length_m`` of path.

    ``amplitude_kt`` is the peak air velocity: along the landing direction (longitudinal, a tail
    wind for a positive value), to the right of the runway (lateral, a crosswind from the left),
    or down (vertical, a downdraft).
    """

    start_m: float
    length_m: float
    amplitude_kt: float
    axis: str = "lateral"

    def __post_init__(self):
        if self.axis not in _GUST_AXES:
            raise ValueError(f'Invalid gust axis "{self.axis}". Must be one of {list(_GUST_AXES)}')
        if not self.length_m > 0:
            raise ValueError(f"gust length_m must be positive, got {self.length_m!r}")


@dataclass(frozen=True)
class TurbulenceConfig:
    """Dryden turbulence of intensity ``wind_20ft_kt`` (wind speed at 20 ft, MIL-F-8785C:
    sigma_w = 0.1 W20; light 15 kt, moderate 30 kt, severe 45 kt)."""

    wind_20ft_kt: float = 15.0
    enabled: bool = True

    def __post_init__(self):
        if self.wind_20ft_kt < 0:
            raise ValueError(f"turbulence wind_20ft_kt must be >= 0, got {self.wind_20ft_kt!r}")


@dataclass(frozen=True)
class MicroburstConfig:
    """Oseguera-Bowles microburst centred at runway (``center_x_m``, ``center_y_m``).

    ``radius_m`` is the downdraft column radius R, ``outflow_height_m`` the height z_m of the
    strongest outflow and ``outflow_max_kt`` the largest horizontal outflow speed (at r = 1.12 R,
    z = z_m), which fixes the model's scale factor lambda.
    """

    center_x_m: float
    radius_m: float = 600.0
    outflow_height_m: float = 60.0
    outflow_max_kt: float = 30.0
    center_y_m: float = 0.0

    def __post_init__(self):
        for name in ("radius_m", "outflow_height_m", "outflow_max_kt"):
            if not getattr(self, name) > 0:
                raise ValueError(f"microburst {name} must be positive, got {getattr(self, name)!r}")


@dataclass(frozen=True)
class WindConfig:
    """The ``wind:`` section of a scenario."""

    coordinate: str = "distance"
    schedule: tuple[SchedulePoint, ...] = ()
    gusts: tuple[GustConfig, ...] = ()
    turbulence: TurbulenceConfig | None = None
    microbursts: tuple[MicroburstConfig, ...] = ()

    def __post_init__(self):
        if self.coordinate not in _SCHEDULE_COORDINATES:
            raise ValueError(
                f'Invalid wind coordinate "{self.coordinate}". Must be one of {list(_SCHEDULE_COORDINATES)}'
            )
        at = [p.at for p in self.schedule]
        if any(b <= a for a, b in zip(at, at[1:])):
            raise ValueError(f"wind schedule: the 'at' values must increase strictly, got {at}")


def dryden_scales(h, wind_20ft):
    """Low-altitude Dryden scales (MIL-F-8785C sec. 3.7.2.3; MIL-HDBK-1797 fig. 262).

    Args:
        h: height above ground [m], float or array ``(...)``; evaluated within 10-1000 ft, the
            range of the low-altitude model (below 10 ft the 10-ft scales hold, above 1000 ft
            the 1000-ft ones, where the low-altitude model meets the medium-altitude one).
        wind_20ft: wind speed at 20 ft [m/s].

    Above 1000 ft MIL-HDBK-1797 interpolates linearly to the medium/high-altitude model at
    2000 ft (L = 1750 ft, sigma from the probability-of-exceedance chart, a function of the
    intensity level rather than of W20); that part is not modelled: the 1000-ft values hold,
    so a 1500-ft start has slightly shorter scales (1000 ft instead of about 1375 ft at 1500 ft)
    for its first ~50 s.

    Returns:
        ``(L_u, L_v, L_w, sigma_u, sigma_v, sigma_w)`` [m, m, m, m/s, m/s, m/s], each ``(...)``.
    """
    h_ft = np.clip(h / FOOT, 10.0, 1000.0)
    # L_w = h,  L_u = L_v = h / (0.177 + 0.000823 h)^1.2   (h in ft)
    base = 0.177 + 0.000823 * h_ft
    l_w = h_ft * FOOT
    l_u = h_ft / base**1.2 * FOOT
    # sigma_w = 0.1 W20,  sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4
    sigma_w = 0.1 * wind_20ft + 0.0 * h_ft
    sigma_u = sigma_w / base**0.4
    return l_u, l_u, l_w, sigma_u, sigma_u, sigma_w


class _DrydenAxis:
    """One Dryden shaping filter, realised as two first-order lags of time constant T = L/V.

    State x = (x1, x2): x1 = w/(1 + T s), x2 = x1/(1 + T s), driven by white noise w of
    two-sided intensity q. Longitudinal output x1 (form 1/(1 + T s), q = 2 sigma^2 T);
    lateral and vertical output sqrt(3) x1 + (1 - sqrt(3)) x2, which equals
    x2 + sqrt(3) T dx2/dt, the form (1 + sqrt(3) T s)/(1 + T s)^2 (q = sigma^2 T). Both q follow
    from the stationary covariance P11 = q/(2T), P12 = P22 = q/(4T), so the output variance is
    sigma^2 exactly. Discretised exactly (matrix exponential and Van Loan integral of the noise).
    """

    def __init__(self, first_order: bool):
        self.first_order = first_order
        self.state = (0.0, 0.0)

    def step(self, dt: float, length: float, speed: float, sigma: float, noise) -> float:
        rho = dt * speed / length  # dt / T
        a = math.exp(-rho)
        e = a * a
        # Phi = exp(A dt) = a [[1, 0], [dt/T, 1]]   with A = [[-1/T, 0], [1/T, -1/T]]
        x1, x2 = self.state
        x2 = a * (x2 + rho * x1)
        x1 = a * x1
        # Q = q/T^2 int_0^dt e^(-2 tau/T) [[1, tau/T], [tau/T, tau^2/T^2]] dtau, which with
        # q = c sigma^2 T is c sigma^2 [(1-e)/2, (1-e(1+2 rho))/4, (2-e(2+4 rho+4 rho^2))/8]
        c = (2.0 if self.first_order else 1.0) * sigma * sigma
        q11 = c * 0.5 * (1.0 - e)
        q12 = c * 0.25 * (1.0 - e * (1.0 + 2.0 * rho))
        q22 = c * 0.125 * (2.0 - e * (2.0 + 4.0 * rho + 4.0 * rho * rho))
        # n = chol(Q) xi  (the max guards round-off of a positive semi-definite Q)
        l11 = math.sqrt(q11)
        l21 = q12 / l11
        l22 = math.sqrt(max(q22 - l21 * l21, 0.0))
        x1 += l11 * noise[0]
        x2 += l21 * noise[0] + l22 * noise[1]
        self.state = (x1, x2)
        if self.first_order:
            return x1
        return _SQRT3 * x1 + (1.0 - _SQRT3) * x2


def microburst_velocity(r_x, r_y, h, config: MicroburstConfig):
    """Oseguera-Bowles microburst air velocity (NASA TM-100632, eqs. 1-3).

    u = lambda R^2/(2 r) [1 - exp(-(r/R)^2)] [exp(c1 z/z_m) - exp(c2 z/z_m)]            (outflow)
    w = -lambda {z_m/c1 [exp(c1 z/z_m) - 1] - z_m/c2 [exp(c2 z/z_m) - 1]} exp(-(r/R)^2)  (up)

    Args:
        r_x, r_y: horizontal position relative to the burst centre [m], floats or arrays
            broadcasting to ``(...)``, any orthogonal horizontal axes; the outflow is along them.
        h: height above the ground [m], float or array ``(...)``.

    Returns:
        ``(u_x, u_y, w_down)`` [m/s], each ``(...)``: radial outflow split along the axes of
        ``r_x``, ``r_y``, and the downdraft (positive down).
    """
    z = h
    R, z_m = config.radius_m, config.outflow_height_m
    # lambda from u_max = lambda R/2 * 0.6382 * max_z[exp(c1 z/zm) - exp(c2 z/zm)]
    lam = 2.0 * config.outflow_max_kt * KNOT / (R * _OB_RADIAL_PEAK * _ob_vertical_peak())
    r2 = r_x**2 + r_y**2
    vertical = np.exp(_OB_C1 * z / z_m) - np.exp(_OB_C2 * z / z_m)
    # u/r = lambda R^2/(2 r^2) (1 - exp(-r^2/R^2)) G(z); as r -> 0 the bracket ratio tends to 1
    q = np.maximum(r2 / R**2, 1e-12)
    u_over_r = 0.5 * lam * (-np.expm1(-q) / q) * vertical
    w_up = -lam * (
        z_m / _OB_C1 * (np.exp(_OB_C1 * z / z_m) - 1.0) - z_m / _OB_C2 * (np.exp(_OB_C2 * z / z_m) - 1.0)
    ) * np.exp(-r2 / R**2)
    return u_over_r * r_x, u_over_r * r_y, -w_up


def _ob_vertical_peak() -> float:
    # max_z of exp(c1 z) - exp(c2 z) (z in units of z_m), at z = ln(c2/c1)/(c1 - c2)
    z = math.log(_OB_C2 / _OB_C1) / (_OB_C1 - _OB_C2)
    return math.exp(_OB_C1 * z) - math.exp(_OB_C2 * z)


class WindField:
    """The wind of one scenario along the flight path.

    Args:
        config: the scenario's :class:`WindConfig`.
        runway_heading: true heading of the landing direction [rad].
        seed: seed of the turbulence generator (``numpy.random.default_rng``).

    ``mean(x, y, h)`` is the deterministic part (schedule + microbursts), vectorised;
    ``gust(x, h, speed, dt)`` advances the turbulence by one step of ``dt`` and returns the
    stochastic and discrete-gust part. Both return air velocity (TO) in NED [m/s].
    """

    def __init__(self, config: WindConfig, *, runway_heading: float, seed: int = 0):
        self.config = config
        self.runway_heading = float(runway_heading)
        self._c, self._s = math.cos(runway_heading), math.sin(runway_heading)
        self._rng = np.random.default_rng(seed)
        self._axes = (_DrydenAxis(True), _DrydenAxis(False), _DrydenAxis(False))
        pts = config.schedule
        self._at = np.array([p.at for p in pts], dtype=float)
        self._speed = np.array([p.speed_kt for p in pts], dtype=float) * KNOT
        # FROM directions unwrapped so that linear interpolation takes the shorter arc
        self._from = np.unwrap(np.radians([p.from_deg for p in pts])) if pts else np.zeros(0)

    def _runway_to_ned(self, along, right):
        # runway axes (along landing direction, right) -> (north, east)
        return along * self._c - right * self._s, along * self._s + right * self._c

    def schedule(self, coordinate):
        """Scheduled mean wind at ``coordinate`` (x [m] or h [m]; a float or an array ``(...)``)
        -> ``(W_N, W_E)`` [m/s] (air velocity, TO), same shape."""
        if self._at.size == 0:
            return 0.0 * coordinate, 0.0 * coordinate
        speed = np.interp(coordinate, self._at, self._speed)
        wind_from = np.interp(coordinate, self._at, self._from)
        # the air moves TO wind_from + pi
        return -speed * np.cos(wind_from), -speed * np.sin(wind_from)

    def mean(self, x, y, h):
        """Schedule + microbursts at runway position ``x``, ``y`` [m] and height ``h`` [m AGL]
        (floats, or arrays broadcasting to ``(...)``) -> ``(W_N, W_E, W_D)`` [m/s]."""
        w_n, w_e = self.schedule(x if self.config.coordinate == "distance" else h)
        w_d = 0.0 * (x + y + h)
        for burst in self.config.microbursts:
            u_along, u_right, down = microburst_velocity(x - burst.center_x_m, y - burst.center_y_m, h, burst)
            d_n, d_e = self._runway_to_ned(u_along, u_right)
            w_n, w_e, w_d = w_n + d_n, w_e + d_e, w_d + down
        return w_n + 0.0 * w_d, w_e + 0.0 * w_d, w_d  # broadcast to the common shape

    def discrete_gusts(self, x):
        """Sum of the 1-cos gusts at runway ``x`` [m] (a float or an array ``(...)``) ->
        ``(W_N, W_E, W_D)`` [m/s], same shape."""
        comp = dict.fromkeys(_GUST_AXES, 0.0 * x)
        for gust in self.config.gusts:
            s = (x - gust.start_m) / gust.length_m
            inside = (s >= 0.0) & (s <= 1.0)
            # v = V_m/2 (1 - cos(2 pi s)), 0 <= s <= 1   (MIL-F-8785C 3.7.4, d_m = length/2)
            comp[gust.axis] = comp[gust.axis] + inside * (0.5 * gust.amplitude_kt * KNOT) * (1.0 - np.cos(2.0 * np.pi * s))
        w_n, w_e = self._runway_to_ned(comp["longitudinal"], comp["lateral"])
        return w_n, w_e, comp["vertical"]

    def turbulence(self, h: float, speed: float, dt: float,
                   mean_wind: tuple[float, float] | None = None) -> tuple[float, float, float]:
        """Advance the Dryden filters one step ``dt`` [s] at height ``h`` [m] and airspeed
        ``speed`` [m/s] (time constants L/V; below 1 m/s, e.g. at a standstill, those of 1 m/s);
        returns the turbulence ``(W_N, W_E, W_D)`` [m/s] (zeros if disabled).

        ``mean_wind`` ``(W_N, W_E)`` [m/s] orients the longitudinal component along the
        horizontal mean wind (MIL-F-8785C 3.7.2.3, low altitude); None or a calm (below
        0.5 m/s) gives runway axes."""
        turb = self.config.turbulence
        if turb is None or not turb.enabled or turb.wind_20ft_kt == 0.0:
            return 0.0, 0.0, 0.0
        l_u, l_v, l_w, s_u, s_v, s_w = (float(v) for v in dryden_scales(h, turb.wind_20ft_kt * KNOT))
        noise = self._rng.standard_normal(6).tolist()
        speed = max(speed, 1.0)
        u = self._axes[0].step(dt, l_u, speed, s_u, noise[0:2])
        v = self._axes[1].step(dt, l_v, speed, s_v, noise[2:4])
        w = self._axes[2].step(dt, l_w, speed, s_w, noise[4:6])
        if mean_wind is not None and math.hypot(*mean_wind) >= 0.5:
            # u along the mean wind (the direction the air moves TO), v to its right
            c, s = (float(m) / math.hypot(*mean_wind) for m in mean_wind)
            return u * c - v * s, u * s + v * c, w
        w_n, w_e = self._runway_to_ned(u, v)
        return w_n, w_e, w
