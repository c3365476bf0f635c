"""Wind field: schedule (FROM convention, shorter-arc interpolation), 1-cos gusts, Dryden
turbulence statistics, Oseguera-Bowles microburst."""

import math

import numpy as np
import pytest

from neurofuzzy.flight.frames import runway_components, wind_from_direction, wrap_angle
from neurofuzzy.simulation.wind import (
    GustConfig,
    MicroburstConfig,
    SchedulePoint,
    TurbulenceConfig,
    WindConfig,
    WindField,
    dryden_scales,
    microburst_velocity,
)

KT = 1852.0 / 3600.0


def _field(**kwargs):
    return WindField(WindConfig(**kwargs), runway_heading=math.radians(53.0), seed=3)


def test_schedule_from_convention_and_runway_components():
    # wind FROM 008 deg at 55 kt on runway 053: 45 deg from the left, head and cross 38.9 kt
    field = _field(schedule=(SchedulePoint(-1000.0, 8.0, 55.0), SchedulePoint(1000.0, 8.0, 55.0)))
    w_n, w_e = field.schedule(0.0)
    speed, wind_from = wind_from_direction(w_n, w_e)
    assert speed == pytest.approx(55.0 * KT)
    assert math.degrees(wind_from) == pytest.approx(8.0)
    # the air moves TO 188 deg: south and slightly west
    assert w_n < 0 and w_e < 0
    head, cross, down = runway_components(w_n, w_e, 0.0, math.radians(53.0))
    assert head == pytest.approx(55.0 * KT * math.cos(math.radians(45.0)))
    assert cross == pytest.approx(55.0 * KT * math.sin(math.radians(45.0)))  # from the left: positive


def test_schedule_interpolates_speed_linearly_and_direction_along_the_shorter_arc():
    field = _field(schedule=(SchedulePoint(0.0, 350.0, 10.0), SchedulePoint(100.0, 10.0, 30.0)))
    w_n, w_e = field.schedule(np.array([-50.0, 50.0, 150.0]))
    speed, wind_from = wind_from_direction(w_n, w_e)
    np.testing.assert_allclose(speed, np.array([10.0, 20.0, 30.0]) * KT)
    # midway between 350 and 010 is 000 (north), not 180; beyond the ends the end values hold
    np.testing.assert_allclose(np.degrees(wrap_angle(wind_from)), [-10.0, 0.0, 10.0], atol=1e-9)


def test_height_coordinate_schedule_and_empty_schedule():
    field = _field(coordinate="height", schedule=(SchedulePoint(0.0, 90.0, 0.0), SchedulePoint(100.0, 90.0, 20.0)))
    w_n, w_e, w_d = field.mean(x=-5000.0, y=0.0, h=50.0)
    assert w_e == pytest.approx(-10.0 * KT)  # from the east at 10 kt: the air moves west
    assert w_n == pytest.approx(0.0, abs=1e-12) and w_d == 0.0
    calm = _field()
    assert calm.mean(np.zeros(3), np.zeros(3), np.ones(3))[0].shape == (3,)
    np.testing.assert_array_equal(calm.mean(np.zeros(3), np.zeros(3), np.ones(3))[0], 0.0)


def test_one_minus_cosine_gust_shape_and_axes():
    gust = GustConfig(start_m=100.0, length_m=200.0, amplitude_kt=10.0, axis="lateral")
    field = WindField(WindConfig(gusts=(gust,)), runway_heading=math.radians(90.0))
    x = np.array([50.0, 100.0, 150.0, 200.0, 250.0, 300.0, 350.0])
    w_n, w_e, w_d = field.discrete_gusts(x)
    # runway 090: "right" of the runway is south, so a lateral gust is a negative W_N
    expected = 10.0 * KT * np.array([0.0, 0.0, 0.5, 1.0, 0.5, 0.0, 0.0])
    np.testing.assert_allclose(-w_n, expected, atol=1e-12)
    np.testing.assert_allclose(w_e, 0.0, atol=1e-12)
    np.testing.assert_array_equal(w_d, 0.0)
    vertical = WindField(WindConfig(gusts=(GustConfig(0.0, 100.0, 4.0, "vertical"),)), runway_heading=0.0)
    assert vertical.discrete_gusts(50.0)[2] == pytest.approx(4.0 * KT)  # downdraft positive
    longitudinal = WindField(WindConfig(gusts=(GustConfig(0.0, 100.0, 4.0, "longitudinal"),)), runway_heading=0.0)
    assert longitudinal.discrete_gusts(50.0)[0] == pytest.approx(4.0 * KT)  # along the landing direction


def test_dryden_scales_follow_mil_f_8785c():
    h = 100.0 * 0.3048
    l_u, l_v, l_w, s_u, s_v, s_w = dryden_scales(h, 30.0 * KT)
    assert l_w == pytest.approx(h)
    assert l_u == pytest.approx(100.0 / (0.177 + 0.0823) ** 1.2 * 0.3048)
    assert s_w == pytest.approx(3.0 * KT)
    assert s_u == pytest.approx(3.0 * KT / (0.177 + 0.0823) ** 0.4)
    assert l_v == l_u and s_v == s_u


def test_dryden_variance_and_correlation():
    # constant height and speed; the exact discretisation allows a coarse step
    h, speed, dt, n = 30.0, 70.0, 0.25, 20000
    field = WindField(WindConfig(turbulence=TurbulenceConfig(wind_20ft_kt=30.0)), runway_heading=0.0, seed=11)
    series = np.array([field.turbulence(h, speed, dt) for _ in range(n)])  # (n, 3): N (u), E (v), D (w)
    scales = dryden_scales(h, 30.0 * KT)
    for axis in range(3):
        length, sigma = scales[axis], scales[3 + axis]
        x = series[:, axis]
        assert x.std() == pytest.approx(sigma, rel=0.06), axis
        rho = np.corrcoef(x[:-1], x[1:])[0, 1]
        T = length / speed
        # Dryden autocorrelation at lag dt: u exp(-dt/T); v, w (1 - dt/(2T)) exp(-dt/T)
        expected = math.exp(-dt / T) if axis == 0 else (1.0 - dt / (2.0 * T)) * math.exp(-dt / T)
        assert rho == pytest.approx(expected, abs=0.03), axis


def test_turbulence_axes_follow_the_mean_wind():
    # MIL-F-8785C low altitude: u (first-order spectrum) along the horizontal mean wind, v across
    cfg = WindConfig(turbulence=TurbulenceConfig(wind_20ft_kt=30.0))
    runway = WindField(cfg, runway_heading=0.0, seed=3)
    wind_east = WindField(cfg, runway_heading=0.0, seed=3)
    calm = WindField(cfg, runway_heading=0.0, seed=3)
    for _ in range(50):
        n0, e0, d0 = runway.turbulence(30.0, 70.0, 0.05)
        n1, e1, d1 = wind_east.turbulence(30.0, 70.0, 0.05, mean_wind=(0.0, 10.0))  # air moving east
        n2, e2, d2 = calm.turbulence(30.0, 70.0, 0.05, mean_wind=(0.1, 0.0))
        # same filters and noise: the runway-axis u (north) is the east component, v (east) the south
        assert (e1, -n1, d1) == pytest.approx((n0, e0, d0))
        assert (n2, e2, d2) == (n0, e0, d0)


def test_turbulence_is_deterministic_for_a_seed_and_off_when_disabled():
    cfg = WindConfig(turbulence=TurbulenceConfig(wind_20ft_kt=20.0))
    a = [WindField(cfg, runway_heading=0.0, seed=5).turbulence(50.0, 70.0, 0.01) for _ in range(3)]
    assert a[0] == a[1] == a[2]
    b = WindField(cfg, runway_heading=0.0, seed=6).turbulence(50.0, 70.0, 0.01)
    assert b != a[0]
    off = WindField(WindConfig(turbulence=TurbulenceConfig(enabled=False)), runway_heading=0.0)
    assert off.turbulence(50.0, 70.0, 0.01) == (0.0, 0.0, 0.0)


MB = MicroburstConfig(center_x_m=0.0, radius_m=600.0, outflow_height_m=60.0, outflow_max_kt=30.0)


def test_microburst_symmetry_outflow_and_peak():
    r = np.array([300.0, 672.5, 1500.0])
    z = np.full(3, 60.0)
    ux, uy, wd = microburst_velocity(r, 0.0 * r, z, MB)
    ux_m, _, wd_m = microburst_velocity(-r, 0.0 * r, z, MB)
    np.testing.assert_allclose(ux_m, -ux)  # radial outflow, antisymmetric
    np.testing.assert_allclose(wd_m, wd)
    assert np.all(ux > 0)  # outward
    np.testing.assert_array_equal(uy, 0.0)
    # rotated by 30 deg: the same radial speed along the new radius
    c, s = math.cos(math.radians(30.0)), math.sin(math.radians(30.0))
    rx, ry, _ = microburst_velocity(r * c, r * s, z, MB)
    np.testing.assert_allclose(np.hypot(rx, ry), ux)
    np.testing.assert_allclose(np.arctan2(ry, rx), math.radians(30.0))
    # peak outflow at r = 1.1209 R, z close to z_m is the configured maximum
    assert ux[1] == pytest.approx(30.0 * KT, rel=2e-3)
    # downdraft (positive down) in the core, no outflow at the centre
    ux0, _, wd0 = microburst_velocity(0.0, 0.0, 200.0, MB)
    assert wd0 > 5.0 and ux0 == pytest.approx(0.0, abs=1e-9)


def test_microburst_conserves_mass():
    # axisymmetric continuity (1/r) d(r u)/dr + dw/dz = 0, by central differences
    r, z, d = 500.0, 120.0, 0.01
    u = lambda rr, zz: microburst_velocity(rr, 0.0, zz, MB)[0]
    w_up = lambda rr, zz: -microburst_velocity(rr, 0.0, zz, MB)[2]
    div = ((r + d) * u(r + d, z) - (r - d) * u(r - d, z)) / (2 * d * r) + (w_up(r, z + d) - w_up(r, z - d)) / (2 * d)
    assert abs(div) < 1e-7


def test_microburst_in_the_field_is_at_its_runway_position():
    field = WindField(WindConfig(microbursts=(MicroburstConfig(center_x_m=-3000.0, center_y_m=0.0),)),
                      runway_heading=math.radians(53.0))
    # before the centre the outflow is a head wind, after it a tail wind
    before = runway_components(*field.mean(-3800.0, 0.0, 100.0), math.radians(53.0))
    after = runway_components(*field.mean(-2200.0, 0.0, 100.0), math.radians(53.0))
    assert before[0] > 5.0 and after[0] < -5.0
    assert before[1] == pytest.approx(0.0, abs=1e-9)
    assert before[0] == pytest.approx(-after[0])


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: GustConfig(0.0, 100.0, 1.0, axis="sideways"), "Invalid gust axis"),
        (lambda: GustConfig(0.0, 0.0, 1.0), "length_m"),
        (lambda: WindConfig(coordinate="time"), "Invalid wind coordinate"),
        (lambda: WindConfig(schedule=(SchedulePoint(10.0, 0.0, 1.0), SchedulePoint(5.0, 0.0, 1.0))), "increase"),
        (lambda: TurbulenceConfig(wind_20ft_kt=-1.0), "wind_20ft_kt"),
        (lambda: MicroburstConfig(center_x_m=0.0, radius_m=0.0), "radius_m"),
    ],
)
def test_bad_wind_config_raises(make, match):
    with pytest.raises(ValueError, match=match):
        make()
