"""Windshear hazard: the F factor (paper Eqs. 11-12) and the other operational criteria.

Sign conventions (runway axes, ``docs/interfaces.md``): ``W_x`` is the head wind (air moving
against the landing direction, positive), ``W_z`` the downdraft (air moving down, positive).
The paper writes Eq. 11 as F = Wx'/g + W_z/V_a with Bowles' W_x along the path positive as a TAIL
wind; with the head wind positive that is

    F = -(dW_x/dt) / g + W_z / V_a          (Eq. 11)

so F > 0 is a loss of performance: a falling head wind (rising tail wind) or a downdraft. The
head-wind rate is the slope of a local least-squares straight line over a centred window
(default 2 s; truncated to the available samples at the record's ends), which is exact for a
linear profile and suppresses the noise of an estimated wind. Eq. 12 averages F over L = 1 km of
flight path (Bowles 1990; Proctor, Hinton & Bowles 2000: hazardous above 0.1, alert at 0.13, the
paper's threshold).

Other criteria (FAA AC 00-54, Pilot Windshear Guide): airspeed changes larger than 15 kt and
vertical-speed changes larger than 500 ft/min, here taken as the range of the signal within a
trailing window (default 10 s); wind variation per unit distance, vertical (per unit height,
reported in kt/100 ft) and horizontal (per unit path length, kt/nm), all SI inside (1/s).

Surface-wind reports (the paper's Table 1: time, direction FROM, speed) give head wind and
crosswind against the runway through :func:`neurofuzzy.flight.frames.runway_components`.
Checked on Table 1 (``tests/test_windshear.py``): all twelve printed crosswinds, both anemometer
columns, are reproduced to the printed 0.1 kt with a runway heading of 049 deg, while the 053 deg
the paper gives for 05L makes every one 0.7-1.9 kt larger; the table was evidently computed with
049 deg (e.g. 053 deg magnetic and about 4 deg W variation with true wind directions; our
inference, the paper does not say).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, Mapping

import numpy as np
import pandas as pd

from neurofuzzy._tables import require_columns
from neurofuzzy.config import from_mapping
from neurofuzzy.flight.atmosphere import G0
from neurofuzzy.flight.frames import runway_components
from neurofuzzy.flight.units import FOOT, KNOT

__all__ = [
    "F_THRESHOLD",
    "PATH_LENGTH",
    "AIRSPEED_CHANGE_THRESHOLD",
    "VERTICAL_SPEED_CHANGE_THRESHOLD",
    "WindshearConfig",
    "f_factor",
    "f_factor_average",
    "exceedances",
    "airspeed_variation",
    "vertical_speed_variation",
    "vertical_wind_shear",
    "horizontal_wind_shear",
    "surface_wind_components",
    "surface_wind_table",
    "hazard_table",
]

F_THRESHOLD = 0.13  # 1-km averaged F factor alert level used by the paper
PATH_LENGTH = 1000.0  # m, averaging length of Eq. 12
AIRSPEED_CHANGE_THRESHOLD = 15.0 * KNOT  # 15 kt in m/s
VERTICAL_SPEED_CHANGE_THRESHOLD = 500.0 * FOOT / 60.0  # 500 ft/min in m/s


@dataclass(frozen=True)
class WindshearConfig:
    """Options of :func:`hazard_table`.

    Attributes:
        derivative_window: centred window of the head-wind rate [s].
        path_length: averaging length L of Eq. 12 [m].
        threshold: F-bar alert level [-].
        variation_window: trailing window of the airspeed and vertical-speed variations [s].
        shear_window: centred window of the wind variation per unit distance [s].
    """

    derivative_window: float = 2.0
    path_length: float = PATH_LENGTH
    threshold: float = F_THRESHOLD
    variation_window: float = 10.0
    shear_window: float = 5.0

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
                raise ValueError(f"WindshearConfig.{f.name} must be a positive number, got {value!r}")

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "WindshearConfig":
        """Build from a dict; unknown keys and wrong types name the key."""
        return from_mapping(cls, data, "WindshearConfig")


def _series(name: str, values, n: int | None = None) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional (N,), got shape {arr.shape}")
    if n is not None and len(arr) != n:
        raise ValueError(f"{name} has {len(arr)} samples, expected {n} (same as t)")
    if not np.isfinite(arr).all():
        i = int(np.flatnonzero(~np.isfinite(arr))[0])
        raise ValueError(f"{name} is not finite at index {i} ({arr[i]!r})")
    return arr


def _times(t) -> np.ndarray:
    t = _series("t", t)
    if len(t) < 2 or (np.diff(t) <= 0).any():
        raise ValueError("t must hold at least 2 strictly increasing times [s]")
    return t


def _local_slope(
    t: np.ndarray, x: np.ndarray, y: np.ndarray, window: float, min_spread: float = 0.0
) -> np.ndarray:
    """Least-squares slope dy/dx of the samples with |t_j - t_i| <= window/2, for every i.

    ``t``, ``x``, ``y``: ``(N,)``. NaN where x does not vary within the window, or where its
    standard deviation there is below ``min_spread`` (the slope is then ill-determined).
    """
    if not window > 0:
        raise ValueError(f"window must be > 0 s, got {window!r}")
    lo = np.searchsorted(t, t - 0.5 * window, side="left")
    hi = np.searchsorted(t, t + 0.5 * window, side="right")
    if (hi - lo < 2).any():
        i = int(np.flatnonzero(hi - lo < 2)[0])
        raise ValueError(f"window {window:g} s holds fewer than 2 samples around t = {t[i]:.3f} s; widen it")
    xc, yc = x - x.mean(), y - y.mean()  # centred for numerical conditioning

    def window_sum(v):
        c = np.concatenate([[0.0], np.cumsum(v)])
        return c[hi] - c[lo]

    n = (hi - lo).astype(float)
    sx, sy, sxx, sxy = window_sum(xc), window_sum(yc), window_sum(xc * xc), window_sum(xc * yc)
    # slope = (n Sxy - Sx Sy) / (n Sxx - Sx^2)   (ordinary least squares)
    den = n * sxx - sx * sx
    # x (nearly) constant in the window, or spread too little: slope undefined
    flat = (den <= 1e-12 * n * sxx) | (np.sqrt(np.maximum(den, 0.0)) / n < min_spread)
    slope = np.full(len(t), np.nan)
    slope[~flat] = (n * sxy - sx * sy)[~flat] / den[~flat]
    return slope


def f_factor(t, W_x, W_z, V, *, window: float = 2.0) -> np.ndarray:
    """F factor along the path, Eq. 11.

    Args:
        t: times ``(N,)`` [s], strictly increasing.
        W_x: head wind ``(N,)`` [m/s] (positive against the landing direction).
        W_z: downdraft ``(N,)`` [m/s] (positive down).
        V: true airspeed ``(N,)`` [m/s], positive.
        window: centred window of the head-wind rate [s].

    Returns:
        F ``(N,)`` [-], positive = loss of performance.
    """
    t = _times(t)
    n = len(t)
    W_x, W_z, V = _series("W_x", W_x, n), _series("W_z", W_z, n), _series("V", V, n)
    if (V <= 0).any():
        i = int(np.flatnonzero(V <= 0)[0])
        raise ValueError(f"V must be a positive airspeed, got {V[i]!r} at t = {t[i]:.3f} s")
    wx_dot = _local_slope(t, t, W_x, window)
    # F = -(dW_x/dt)/g + W_z/V   (Eq. 11, head wind positive)
    return -wx_dot / G0 + W_z / V


def f_factor_average(t, F, speed, L: float = PATH_LENGTH, *, anchor: str = "centre") -> np.ndarray:
    """1-km path average of the F factor, Eq. 12: F_bar = (1/L) int_x^{x+L} F ds.

    The path coordinate is s(t) = int speed dt (trapezoid). ``anchor`` says to which time the
    average over [x, x + L] is reported: ``"start"`` (at x, Eq. 12 as printed), ``"centre"``
    (at x + L/2, the default: the km around the aircraft) or ``"end"`` (at x + L, what a
    real-time system knows).

    Args:
        t: times ``(N,)`` [s]; F: F factor ``(N,)``; speed: ground (or path) speed ``(N,)`` [m/s], >= 0.
        L: averaging length [m].

    Returns:
        F_bar ``(N,)``; NaN where the averaging interval is not covered by the record (the first
        or last part of the path, depending on ``anchor``): the average is undefined there.
    """
    t = _times(t)
    n = len(t)
    F, speed = _series("F", F, n), _series("speed", speed, n)
    if (speed < 0).any():
        i = int(np.flatnonzero(speed < 0)[0])
        raise ValueError(f"speed must be >= 0, got {speed[i]!r} at t = {t[i]:.3f} s")
    if not L > 0:
        raise ValueError(f"L must be a positive path length [m], got {L!r}")
    shifts = {"start": (0.0, 1.0), "centre": (-0.5, 0.5), "end": (-1.0, 0.0)}
    if anchor not in shifts:
        raise ValueError(f"anchor must be one of {list(shifts)}, got {anchor!r}")
    dt = np.diff(t)
    s = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * dt)])  # path [m]
    # G(s) = int_0^s F ds = int F (ds/dt) dt
    g = np.concatenate([[0.0], np.cumsum(0.5 * (F[1:] * speed[1:] + F[:-1] * speed[:-1]) * dt)])
    a, b = s + shifts[anchor][0] * L, s + shifts[anchor][1] * L
    covered = (a >= s[0]) & (b <= s[-1])
    out = np.full(n, np.nan)
    # F_bar = (G(x + L) - G(x)) / L   (Eq. 12)
    out[covered] = (np.interp(b[covered], s, g) - np.interp(a[covered], s, g)) / L
    return out


def exceedances(t, x, threshold: float = F_THRESHOLD) -> pd.DataFrame:
    """Intervals where ``x`` exceeds ``threshold``.

    Args:
        t: times ``(N,)`` [s]; x: signal ``(N,)`` (e.g. F_bar); NaN samples count as not exceeding.

    Returns:
        DataFrame with one row per interval: ``start``, ``end`` [s] (threshold crossings
        interpolated linearly between samples; the record's first/last time where it begins or
        ends above), ``peak`` (largest value of x in the interval).
    """
    t = _times(t)
    x = np.asarray(x, dtype=float)
    if x.shape != t.shape:
        raise ValueError(f"x has shape {x.shape}, expected {t.shape} (same as t)")
    above = np.nan_to_num(x, nan=-np.inf) > threshold
    edges = np.diff(above.astype(int))
    starts = list(np.flatnonzero(edges == 1) + 1)
    ends = list(np.flatnonzero(edges == -1))
    if above[0]:
        starts.insert(0, 0)
    if above[-1]:
        ends.append(len(t) - 1)

    def crossing(i, j):
        # linear interpolation between sample i (one side) and j (other side)
        if not (np.isfinite(x[i]) and np.isfinite(x[j])):
            return t[j] if above[j] else t[i]
        return t[i] + (threshold - x[i]) * (t[j] - t[i]) / (x[j] - x[i])

    rows = []
    for i0, i1 in zip(starts, ends):
        start = t[0] if i0 == 0 else crossing(i0 - 1, i0)
        end = t[-1] if i1 == len(t) - 1 else crossing(i1, i1 + 1)
        rows.append({"start": start, "end": end, "peak": float(np.nanmax(x[i0 : i1 + 1]))})
    return pd.DataFrame(rows, columns=["start", "end", "peak"])


def _trailing_range(t: np.ndarray, x: np.ndarray, window: float) -> np.ndarray:
    if not window > 0:
        raise ValueError(f"window must be > 0 s, got {window!r}")
    series = pd.Series(x, index=pd.to_timedelta(t - t[0], unit="s"))
    roll = series.rolling(pd.Timedelta(seconds=window))  # samples in (t - window, t]
    return (roll.max() - roll.min()).to_numpy()


def airspeed_variation(t, V_a, *, window: float = 10.0) -> np.ndarray:
    """Airspeed change: range (max - min) of ``V_a`` within the trailing ``window`` [s].

    Args: t ``(N,)`` [s], V_a ``(N,)`` [m/s]. Returns ``(N,)`` [m/s]; compare with
    :data:`AIRSPEED_CHANGE_THRESHOLD` (15 kt).
    """
    t = _times(t)
    return _trailing_range(t, _series("V_a", V_a, len(t)), window)


def vertical_speed_variation(t, hdot, *, window: float = 10.0) -> np.ndarray:
    """Vertical-speed change: range of ``hdot`` within the trailing ``window`` [s].

    Args: t ``(N,)`` [s], hdot ``(N,)`` [m/s]. Returns ``(N,)`` [m/s]; compare with
    :data:`VERTICAL_SPEED_CHANGE_THRESHOLD` (500 ft/min).
    """
    t = _times(t)
    return _trailing_range(t, _series("hdot", hdot, len(t)), window)


def vertical_wind_shear(t, h, W, *, window: float = 5.0, min_spread: float = 1.5) -> np.ndarray:
    """Wind variation per unit height dW/dh [1/s]: least-squares slope of ``W`` against ``h`` over
    a centred time ``window`` [s].

    Args: t, h [m], W [m/s] (e.g. head wind), each ``(N,)``; ``min_spread`` [m]: the least
    standard deviation of h within the window (1.5 m: about 5 m, 17 ft, of height change at a steady
    descent) for the gradient to be defined. Returns ``(N,)`` [1/s]
    (``units.from_si(x, "kt/100ft")`` for reports); NaN where h changes less than that (level
    flight, the flare, the ground roll).
    """
    t = _times(t)
    return _local_slope(t, _series("h", h, len(t)), _series("W", W, len(t)), window, min_spread)


def horizontal_wind_shear(t, speed, W, *, window: float = 5.0, min_spread: float = 30.0) -> np.ndarray:
    """Wind variation per unit path length dW/ds [1/s], s = int speed dt, over a centred ``window``.

    Args: t [s], speed [m/s] (ground speed), W [m/s], each ``(N,)``; ``min_spread`` [m]: the
    least standard deviation of s within the window. Returns ``(N,)`` [1/s]
    (``units.from_si(x, "kt/nm")`` for reports); NaN where the aircraft moves less than that.
    """
    t = _times(t)
    speed = _series("speed", speed, len(t))
    s = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(t))])
    return _local_slope(t, s, _series("W", W, len(t)), window, min_spread)


def surface_wind_components(direction_from, speed, runway_heading):
    """Head wind and crosswind of a surface-wind report against a runway.

    Args:
        direction_from: direction the wind blows FROM [rad, true], any shape.
        speed: wind speed [m/s], same shape.
        runway_heading: runway heading [rad] (scalar or broadcastable).

    Returns:
        ``(head_wind, crosswind)`` [m/s]: head wind positive, crosswind positive FROM THE LEFT
        (the paper's "(L)").
    """
    direction_from = np.asarray(direction_from, dtype=float)
    speed = np.asarray(speed, dtype=float)
    # the air moves TOWARDS direction_from + pi
    w_n, w_e = -speed * np.cos(direction_from), -speed * np.sin(direction_from)
    head, cross, _ = runway_components(w_n, w_e, 0.0, runway_heading)
    return head, cross


def surface_wind_table(time, direction_from, speed, runway_heading) -> pd.DataFrame:
    """Table 1 form: one row per report with head wind and crosswind against the runway.

    Args:
        time: report times ``(M,)`` (any labels, kept as given); direction_from [rad] ``(M,)``;
        speed [m/s] ``(M,)``; runway_heading [rad].

    Returns:
        DataFrame ``time``, ``direction_from`` [rad], ``speed`` [m/s], ``head_wind`` [m/s],
        ``crosswind`` [m/s, magnitude], ``side`` (``"L"`` wind from the left, ``"R"`` from the
        right, ``""`` none).
    """
    direction_from = np.atleast_1d(np.asarray(direction_from, dtype=float))
    speed = np.atleast_1d(np.asarray(speed, dtype=float))
    if direction_from.shape != speed.shape or len(np.atleast_1d(time)) != len(speed):
        raise ValueError(
            f"time, direction_from and speed must have the same length, got "
            f"{len(np.atleast_1d(time))}, {len(direction_from)}, {len(speed)}"
        )
    head, cross = surface_wind_components(direction_from, speed, runway_heading)
    side = np.where(cross > 0, "L", np.where(cross < 0, "R", ""))
    return pd.DataFrame(
        {
            "time": list(np.atleast_1d(time)),
            "direction_from": direction_from,
            "speed": speed,
            "head_wind": head,
            "crosswind": np.abs(cross),
            "side": side,
        }
    )


def hazard_table(table: pd.DataFrame, config: WindshearConfig | None = None) -> pd.DataFrame:
    """All criteria along the path from a state (or truth) table.

    Args:
        table: columns ``t`` [s], ``W_x``, ``W_z``, ``V`` (TAS) [m/s], ``h`` [m], and the path
            speed's source: either ``u``, ``v``, ``w`` (ground-relative body velocity) [m/s], or
            the path ``x_N``, ``y_E`` [m] (with ``h``), whose local slopes over
            ``derivative_window`` give the ground velocity (``docs/interfaces.md`` state table).
        config: :class:`WindshearConfig` (defaults when ``None``).

    Returns:
        DataFrame ``(N, 8)``: ``t``, ``F``, ``F_bar`` (Eq. 12, centre-anchored; NaN where the km
        is not covered), ``airspeed_variation``, ``vertical_speed_variation`` [m/s],
        ``vertical_shear``, ``horizontal_shear`` [1/s] (of the head wind), ``hdot`` [m/s].
    """
    config = config or WindshearConfig()
    body = all(c in table.columns for c in ("u", "v", "w"))
    velocity = ["u", "v", "w"] if body else ["x_N", "y_E"]
    needed = ["t", "W_x", "W_z", "V", "h"]
    if not body and not all(c in table.columns for c in velocity):
        raise ValueError("hazard_table: the path speed needs the body velocities u, v, w or the path x_N, y_E; "
                         f"the table has neither (columns: {', '.join(map(str, table.columns))})")
    require_columns(table, needed + velocity, "hazard_table")
    t = _times(table["t"])
    col = {c: _series(c, table[c], len(t)) for c in needed[1:] + velocity}
    hdot = _local_slope(t, t, col["h"], config.derivative_window)
    if body:
        path_speed = np.sqrt(col["u"] ** 2 + col["v"] ** 2 + col["w"] ** 2)
    else:
        # |d(x_N, y_E, -h)/dt|: the ground-relative speed along the path
        north, east = (_local_slope(t, t, col[c], config.derivative_window) for c in velocity)
        path_speed = np.sqrt(north ** 2 + east ** 2 + hdot ** 2)
    F = f_factor(t, col["W_x"], col["W_z"], col["V"], window=config.derivative_window)
    return pd.DataFrame(
        {
            "t": t,
            "F": F,
            "F_bar": f_factor_average(t, F, path_speed, config.path_length),
            "airspeed_variation": airspeed_variation(t, col["V"], window=config.variation_window),
            "vertical_speed_variation": vertical_speed_variation(t, hdot, window=config.variation_window),
            "vertical_shear": vertical_wind_shear(t, col["h"], col["W_x"], window=config.shear_window),
            "horizontal_shear": horizontal_wind_shear(t, path_speed, col["W_x"], window=config.shear_window),
            "hdot": hdot,
        }
    )
