"""Windshear hazard: F factor (Eqs. 11-12), criteria, Table 1 crosswinds, with known answers."""

import math

import numpy as np
import pandas as pd
import pytest

from neurofuzzy.analysis.windshear import (
    AIRSPEED_CHANGE_THRESHOLD,
    VERTICAL_SPEED_CHANGE_THRESHOLD,
    WindshearConfig,
    airspeed_variation,
    exceedances,
    f_factor,
    f_factor_average,
    hazard_table,
    horizontal_wind_shear,
    surface_wind_components,
    surface_wind_table,
    vertical_speed_variation,
    vertical_wind_shear,
)
from neurofuzzy.flight import units

G = 9.80665
KT = 1852.0 / 3600.0


def test_linear_head_wind_decrease_gives_known_f():
    t = np.arange(0.0, 60.0, 0.25)
    rate = -1.5  # m/s per s: head wind falling
    F = f_factor(t, 20.0 + rate * t, np.zeros_like(t), np.full_like(t, 70.0))
    # F = -(dW_x/dt)/g = 1.5/9.80665 everywhere, the ends included (exact for a line)
    np.testing.assert_allclose(F, 1.5 / G, rtol=1e-9)


def test_constant_downdraft_gives_wz_over_v():
    t = np.arange(0.0, 30.0, 0.25)
    V = 60.0 + 0.5 * t
    F = f_factor(t, np.full_like(t, 10.0), np.full_like(t, 3.0), V)
    np.testing.assert_allclose(F, 3.0 / V, rtol=1e-12)
    # an updraft (W_z < 0) and a rising head wind both give negative F
    F_up = f_factor(t, 10.0 + 0.5 * t, np.full_like(t, -3.0), V)
    assert (F_up < 0).all()


def test_head_wind_rate_is_smoothed_over_the_window(rng):
    t = np.arange(0.0, 100.0, 0.25)
    noise = rng.normal(0.0, 0.5, len(t))
    raw = -np.gradient(noise, t) / G
    F = f_factor(t, noise, np.zeros_like(t), np.full_like(t, 70.0), window=4.0)
    assert F.std() < 0.2 * raw.std()
    with pytest.raises(ValueError, match="fewer than 2 samples"):
        f_factor(t, noise, np.zeros_like(t), np.full_like(t, 70.0), window=0.1)


def test_path_average_of_constant_and_linear_profiles():
    t = np.arange(0.0, 100.0 + 1e-9, 0.25)
    speed = np.full_like(t, 50.0)  # 5 km of path
    F_bar = f_factor_average(t, np.full_like(t, 0.07), speed)
    covered = ~np.isnan(F_bar)
    np.testing.assert_allclose(F_bar[covered], 0.07)
    # covered where the km around the aircraft lies in the record: 500 m = 10 s from each end
    assert np.isnan(F_bar[t < 10.0 - 1e-9]).all() and np.isnan(F_bar[t > 90.0 + 1e-9]).all()
    assert covered[(t >= 10.0) & (t <= 90.0)].all()
    # F linear in path: the centred average equals the value at the centre
    s = 50.0 * t
    F_bar = f_factor_average(t, 1e-4 * s, speed)
    np.testing.assert_allclose(F_bar[covered], 1e-4 * s[covered], rtol=1e-9)
    # Eq. 12 as printed (start anchor): average over [x, x + L]
    F_start = f_factor_average(t, 1e-4 * s, speed, anchor="start")
    ok = ~np.isnan(F_start)
    np.testing.assert_allclose(F_start[ok], 1e-4 * (s[ok] + 500.0), rtol=1e-9)
    assert ok[t <= 80.0].all() and not ok[t > 80.0 + 1e-9].any()


def test_path_average_of_a_500_m_pulse_is_one_half():
    t = np.arange(0.0, 200.0, 0.05)
    speed = np.full_like(t, 70.0)
    s = 70.0 * t
    F = np.where((s >= 5000.0) & (s < 5500.0), 0.2, 0.0)
    F_bar = f_factor_average(t, F, speed)
    assert np.nanmax(F_bar) == pytest.approx(0.1, abs=2e-3)  # 0.2 over half the km
    # path speed varies: the average is over distance, not time
    speed2 = np.where(t < 100.0, 40.0, 80.0)
    F2 = np.where(t < 100.0, 0.3, 0.0)  # 4 km at 0.3, then 0
    F_bar2 = f_factor_average(t, F2, speed2, L=1000.0, anchor="end")
    i = np.searchsorted(t, 100.0 + 6.25)  # 500 m after the change at 80 m/s
    assert F_bar2[i] == pytest.approx(0.15, abs=3e-3)


def test_exceedances_start_end_and_peak():
    t = np.arange(0.0, 20.0, 1.0)
    x = np.zeros_like(t)
    x[5:9] = [0.1, 0.2, 0.2, 0.1]  # crosses 0.13 between 5-6 and 8-9 s
    x[15:] = 0.5  # above until the end
    x[12] = np.nan
    ex = exceedances(t, x, threshold=0.13)
    assert len(ex) == 2
    assert ex.loc[0, "start"] == pytest.approx(5.3)
    assert ex.loc[0, "end"] == pytest.approx(7.7)
    assert ex.loc[0, "peak"] == pytest.approx(0.2)
    assert ex.loc[1, "start"] == pytest.approx(14.0 + 0.13 / 0.5)
    assert ex.loc[1, "end"] == 19.0
    assert exceedances(t, np.zeros_like(t)).empty


def test_airspeed_and_vertical_speed_criteria():
    t = np.arange(0.0, 60.0, 0.25)
    V = np.where(t < 30.0, 70.0, 70.0 - 10.0 * KT * np.minimum(t - 30.0, 2.0))  # loses 20 kt in 2 s
    dV = airspeed_variation(t, V, window=10.0)
    assert dV[t < 30.0].max() == 0.0
    assert dV[np.searchsorted(t, 35.0)] == pytest.approx(20.0 * KT)
    assert dV[-1] == 0.0  # steady again for more than the window
    assert (dV > AIRSPEED_CHANGE_THRESHOLD).any()
    hdot = np.where(t < 20.0, -3.5, -3.5 - 3.0)  # sink rate up by 590 ft/min
    dh = vertical_speed_variation(t, hdot, window=5.0)
    assert dh.max() == pytest.approx(3.0)
    assert dh.max() > VERTICAL_SPEED_CHANGE_THRESHOLD == pytest.approx(2.54)


def test_wind_variation_per_unit_distance():
    t = np.arange(0.0, 60.0, 0.25)
    h = 500.0 - 3.5 * t
    W = 10.0 + 0.02 * h  # 0.02 (m/s)/m of height
    shear = vertical_wind_shear(t, h, W)
    np.testing.assert_allclose(shear, 0.02, rtol=1e-9)
    # 0.02 1/s = 0.02 * 30.48 / 0.5144 kt/100 ft = 1.185 kt/100 ft
    assert units.from_si(0.02, "kt/100ft") == pytest.approx(0.02 * 30.48 / KT)
    speed = np.full_like(t, 70.0)
    W = 20.0 - 1e-3 * 70.0 * t  # -1e-3 (m/s)/m along the path
    np.testing.assert_allclose(horizontal_wind_shear(t, speed, W), -1e-3, rtol=1e-9)
    assert units.from_si(-1e-3, "kt/nm") == pytest.approx(-1.852 / KT)
    # level flight: no height change, the vertical gradient is undefined
    assert np.isnan(vertical_wind_shear(t, np.full_like(t, 300.0), W)).all()
    # a flare at 0.3 m/s: 1.5 m of height in the 5-s window (std 0.45 m < 1.5 m): undefined
    flare = vertical_wind_shear(t, 20.0 - 0.3 * t, W)
    assert np.isnan(flare).all()
    np.testing.assert_allclose(vertical_wind_shear(t, 20.0 - 0.3 * t, 10.0 + 0.02 * (20.0 - 0.3 * t), min_spread=0.1), 0.02)


# The paper's Table 1: UTC, 05L WD/WS, 05L crosswind, 05L/23R WD/WS, 05L/23R crosswind (all L)
TABLE1 = [
    ("13:47", 6, 19.2, 13.1, 11, 23.3, 14.3),
    ("13:48", 1, 16.1, 12.0, 1, 35.1, 26.1),
    ("13:49", 351, 21.4, 18.1, 3, 36.0, 25.9),
    ("13:50", 9, 19.3, 12.4, 10, 35.8, 22.5),
    ("13:51", 23, 19.0, 8.3, 8, 29.6, 19.4),
    ("13:52", 5, 30.6, 21.3, 345, 38.5, 34.6),
]


def _table1_crosswinds(heading_deg):
    computed, printed = [], []
    for _, d1, s1, x1, d2, s2, x2 in TABLE1:
        for d, s, x in ((d1, s1, x1), (d2, s2, x2)):
            _, cross = surface_wind_components(math.radians(d), s * KT, math.radians(heading_deg))
            computed.append(cross / KT)
            printed.append(x)
    return np.array(computed), np.array(printed)


def test_table1_first_row_on_runway_053():
    head, cross = surface_wind_components(math.radians(6.0), 19.2 * KT, math.radians(53.0))
    # 19.2 sin(47 deg) = 14.04 kt from the left, head wind 19.2 cos(47) = 13.09 kt
    assert cross / KT == pytest.approx(19.2 * math.sin(math.radians(47.0)))
    assert head / KT == pytest.approx(19.2 * math.cos(math.radians(47.0)))
    # on 053 the printed (L) 13.1 kt is not reproduced: it equals the head-wind component
    assert abs(cross / KT - 13.1) > 0.9 and head / KT == pytest.approx(13.1, abs=0.05)


def test_table1_rows_are_consistent_with_runway_heading_049():
    # All 12 printed crosswinds are reproduced to the printed 0.1 kt with a runway heading of
    # 049 deg (e.g. 053 deg magnetic with ~4 deg W variation, wind directions true); with 053 deg
    # every row is 0.7 to 1.9 kt higher than printed.
    computed, printed = _table1_crosswinds(49.0)
    np.testing.assert_allclose(computed, printed, atol=0.051)
    computed_053, _ = _table1_crosswinds(53.0)
    assert ((computed_053 - printed) > 0.6).all()
    # the heading that fits the table best, by least squares over a 0.1-deg grid
    headings = np.arange(45.0, 57.0, 0.1)
    sse = [np.sum((_table1_crosswinds(h)[0] - printed) ** 2) for h in headings]
    assert headings[int(np.argmin(sse))] == pytest.approx(49.0, abs=0.15)


def test_surface_wind_table_form():
    times = [row[0] for row in TABLE1]
    d = np.radians([row[1] for row in TABLE1])
    s = np.array([row[2] for row in TABLE1]) * KT
    table = surface_wind_table(times, d, s, math.radians(49.0))
    assert list(table.columns) == ["time", "direction_from", "speed", "head_wind", "crosswind", "side"]
    assert list(table["time"]) == times
    assert (table["side"] == "L").all()
    np.testing.assert_allclose(table["crosswind"] / KT, [r[3] for r in TABLE1], atol=0.051)
    # a wind from the right of the runway is "R"
    right = surface_wind_table(["x"], [math.radians(90.0)], [10.0], math.radians(49.0))
    assert right.loc[0, "side"] == "R"
    with pytest.raises(ValueError, match="same length"):
        surface_wind_table(["a", "b"], d, s, 0.0)


def _state(duration=120.0, rate=4.0):
    t = np.arange(0.0, duration, 1.0 / rate)
    W_x = np.where(t < 60.0, 15.0, 15.0 - 1.0 * np.minimum(t - 60.0, 15.0))  # falls 15 m/s in 15 s
    return pd.DataFrame(
        {"t": t, "W_x": W_x, "W_z": np.zeros_like(t), "V": np.full_like(t, 70.0), "u": np.full_like(t, 70.0),
         "v": np.zeros_like(t), "w": np.zeros_like(t), "h": 600.0 - 3.5 * t}
    )


def test_hazard_table_finds_the_exceedance():
    state = _state()
    haz = hazard_table(state)
    assert list(haz.columns) == [
        "t", "F", "F_bar", "airspeed_variation", "vertical_speed_variation", "vertical_shear", "horizontal_shear", "hdot",
    ]
    # F = 1/g = 0.102 during the 15-s (1050-m) fall: its km average exceeds neither 0.13 ...
    assert np.nanmax(haz["F"]) == pytest.approx(1.0 / G, rel=1e-6)
    assert exceedances(haz["t"], haz["F_bar"], 0.13).empty
    # ... but the 0.1 hazard level, centred on the middle of the fall (67.5 s)
    ex = exceedances(haz["t"], haz["F_bar"], 0.1)
    assert len(ex) == 1 and 0.5 * (ex.loc[0, "start"] + ex.loc[0, "end"]) == pytest.approx(67.5, abs=0.3)
    np.testing.assert_allclose(haz["hdot"], -3.5, rtol=1e-9)


def test_windshear_config_and_input_errors():
    with pytest.raises(ValueError, match=r"^WindshearConfig\.window: unknown key"):
        WindshearConfig.from_dict({"window": 2.0})
    with pytest.raises(ValueError, match="path_length"):
        WindshearConfig(path_length=-1.0)
    t = np.arange(0.0, 10.0, 0.25)
    with pytest.raises(ValueError, match="V must be a positive airspeed"):
        f_factor(t, np.zeros_like(t), np.zeros_like(t), np.zeros_like(t))
    with pytest.raises(ValueError, match="W_x has 3 samples, expected 40"):
        f_factor(t, np.zeros(3), np.zeros_like(t), np.ones_like(t))
    with pytest.raises(ValueError, match="W_z is not finite at index 2"):
        f_factor(t, np.zeros_like(t), np.where(t == 0.5, np.nan, 0.0), np.ones_like(t))
    with pytest.raises(ValueError, match="strictly increasing"):
        f_factor(t[::-1], np.zeros_like(t), np.zeros_like(t), np.ones_like(t))
    with pytest.raises(ValueError, match="anchor"):
        f_factor_average(t, np.zeros_like(t), np.ones_like(t), anchor="middle")
    with pytest.raises(ValueError, match="speed must be >= 0"):
        f_factor_average(t, np.zeros_like(t), -np.ones_like(t))
    with pytest.raises(ValueError, match=r"missing column\(s\) \['h'\]"):
        hazard_table(_state().drop(columns=["h"]))


def test_hazard_table_from_the_path_when_the_body_velocities_are_absent():
    """A table with the wind and the path (x_N, y_E, h) but no u, v, w: the path speed comes from
    the path's slopes (70 m/s along a 3.5 m/s descent here), and the criteria match the body-axis
    form to the rounding of the slopes."""
    state = _state()
    from_body = hazard_table(state)
    # the same flight: 70 m/s along track heading 30 deg
    along = np.sqrt(70.0 ** 2 - 3.5 ** 2) * state["t"]
    path = state.drop(columns=["u", "v", "w"]).assign(x_N=along * np.cos(0.5236), y_E=along * np.sin(0.5236))
    from_path = hazard_table(path)
    np.testing.assert_allclose(from_path["F_bar"], from_body["F_bar"], rtol=1e-6, atol=1e-12, equal_nan=True)
    np.testing.assert_allclose(from_path["horizontal_shear"], from_body["horizontal_shear"], rtol=1e-6, atol=1e-12,
                               equal_nan=True)
    with pytest.raises(ValueError, match="needs the body velocities u, v, w or the path x_N, y_E"):
        hazard_table(path.drop(columns=["y_E"]))
