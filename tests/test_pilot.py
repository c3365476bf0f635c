"""Pilot model: phase sequence, loop signs, decrab, command lag and rate limits, identification
inputs, autothrottle (gust filter, lever rate limit, retard), sample-and-hold, config errors."""

import dataclasses
import math

import pytest

from neurofuzzy.simulation.autothrottle import Autothrottle, AutothrottleConfig
from neurofuzzy.simulation.excitation import Excitation, excitation_shape
from neurofuzzy.simulation.pilot import Controls, Pilot, PilotConfig, PilotInput

FT = 0.3048
HEADING = math.radians(53.0)
GS = math.radians(3.0)
TRIM = Controls(de=-0.12, throttle=0.5)


def _pilot(**config):
    return Pilot(PilotConfig(**config), runway_heading=HEADING, glide_path=GS, aim_point=300.0,
                 airspeed=74.0, trim=TRIM, trim_theta=0.03)


def _on_glide_path(t=0.0, x=-3000.0, **changes):
    h = (300.0 - x) * math.tan(GS)
    state = PilotInput(t=t, x=x, y=0.0, h=h + 1.2, h_gear=h, x_dot=70.0, y_dot=0.0,
                       hdot=-70.0 * math.tan(GS), V_cas=74.0, theta=0.03, phi=0.0, psi=HEADING,
                       p=0.0, q=0.0, r=0.0, wow_main=False, wow_nose=False)
    return dataclasses.replace(state, **changes)


def test_on_the_glide_path_in_trim_the_commands_are_the_trim():
    c = _pilot()(_on_glide_path())
    assert c.de == pytest.approx(TRIM.de, abs=1e-4)
    assert c.throttle == pytest.approx(TRIM.throttle, abs=1e-3)
    assert c.da == pytest.approx(0.0) and c.dr == 0.0


def test_glide_path_and_airspeed_loop_signs():
    s = _on_glide_path()
    high = _pilot()(dataclasses.replace(s, h_gear=s.h_gear + 20.0))
    low = _pilot()(dataclasses.replace(s, h_gear=s.h_gear - 20.0))
    # above the glide path: nose down (positive elevator); below: nose up
    assert high.de > TRIM.de > low.de
    slow = _pilot()(dataclasses.replace(s, V_cas=70.0))
    fast = _pilot()(dataclasses.replace(s, V_cas=78.0))
    assert slow.throttle > TRIM.throttle > fast.throttle


def test_localizer_banks_back_toward_the_centre_line():
    right = _pilot()(_on_glide_path(y=30.0))
    left = _pilot()(_on_glide_path(y=-30.0))
    # right of the centre line: roll left (negative aileron)
    assert right.da < 0 < left.da
    assert right.da == pytest.approx(-left.da)


def test_phase_sequence_and_flare():
    pilot = _pilot()
    pilot(_on_glide_path(t=0.0))
    assert pilot.phase == "approach"
    pilot(_on_glide_path(t=1.0, x=-(60 * FT) / math.tan(GS) + 300.0))
    assert pilot.phase == "manual"
    flare_state = _on_glide_path(t=2.0, x=-(30 * FT) / math.tan(GS) + 300.0)
    pilot(flare_state)
    assert pilot.phase == "flare"
    # the flare time constant makes the commanded sink continuous at entry:
    # (h_f + h_0)/tau = sink with h_0 = tau * sink_td
    sink_td = 2.0 * FT
    assert (flare_state.h_gear / pilot._flare_tau + sink_td) == pytest.approx(-flare_state.hdot)
    pilot(dataclasses.replace(flare_state, t=3.0, wow_main=True))
    assert pilot.phase == "rollout"
    assert list(pilot.phase_times) == ["approach", "manual", "flare", "rollout"]
    rolling = pilot(dataclasses.replace(flare_state, t=4.0, wow_main=True, wow_nose=True, h_gear=0.0))
    assert rolling.throttle == 0.0 and rolling.spoiler == 1.0 and rolling.brake > 0


def _fly(pilot, state, seconds, rate_hz=40.0):
    """Call ``pilot`` at ``rate_hz`` for ``seconds`` on a frozen ``state``; the last commands."""
    for k in range(int(round(seconds * rate_hz)) + 1):
        c = pilot(dataclasses.replace(state, t=state.t + k / rate_hz))
    return c


def test_decrab_rudder_is_lagged_rate_limited_and_held_at_the_limit():
    pilot = _pilot(decrab_height_ft=40.0, decrab_rudder_limit_deg=10.0, rudder_rate_deg_s=15.0)
    crab = math.radians(-12.0)  # nose left of the runway, into a wind from the left
    low = _on_glide_path(x=300.0 - (30 * FT) / math.tan(GS), psi=HEADING + crab)
    first = pilot(low)
    # one 40 Hz step: the rudder moves toward the command by at most the rate limit times dt
    assert -math.radians(15.0) / 40.0 - 1e-12 <= first.dr < 0.0
    # downwind (negative, nose-right) rudder, settling on the limit
    assert _fly(pilot, low, 3.0).dr == pytest.approx(-math.radians(10.0), abs=1e-4)
    high = _pilot()(_on_glide_path(psi=HEADING + crab))
    assert high.dr == 0.0  # no rudder above the decrab height


def test_surface_command_lag_and_rate_limit():
    # a 2-degree bank error: the aileron command grows through the lag, never faster than the limit
    pilot = _pilot(aileron_rate_deg_s=5.0, command_lag_s=0.2)
    state = _on_glide_path(phi=math.radians(-2.0))
    previous = 0.0
    for k in range(40):
        da = pilot(dataclasses.replace(state, t=k / 40.0)).da
        assert 0.0 < da - previous <= math.radians(5.0) / 40.0 + 1e-12
        previous = da
    # without a rate limit that binds, the first step is the exact lag: (1 - exp(-dt/tau)) of the command
    fast = _pilot(aileron_rate_deg_s=1000.0, command_lag_s=0.2)
    command = _pilot(aileron_rate_deg_s=1000.0, command_lag_s=1e-6)(state).da
    assert fast(state).da == pytest.approx(command * (1.0 - math.exp(-1.0 / (40.0 * 0.2))))


def test_retard_to_idle_at_the_retard_rate():
    pilot = _pilot(retard_height_ft=25.0)
    low = _on_glide_path(x=300.0 - (10 * FT) / math.tan(GS))
    rate = AutothrottleConfig().retard_rate_per_s
    first = pilot(low).throttle
    assert first == pytest.approx(TRIM.throttle - rate / 40.0)
    seconds = TRIM.throttle / rate
    assert _fly(pilot, low, 0.9 * seconds).throttle > 0.0
    later = dataclasses.replace(low, t=low.t + 0.9 * seconds + 0.025)
    assert _fly(pilot, later, 0.2 * seconds).throttle == 0.0


def test_autothrottle_filters_gusts_and_limits_the_lever_rate():
    config = AutothrottleConfig()
    dt = 0.025
    # a gust: the airspeed falls by 1 m/s over 2 s while the ground speed holds; the filtered
    # speed follows with tau_w, so the lever moves much less than under the unfiltered law
    def gust_response(cfg):
        at = Autothrottle(cfg, speed=74.0, lever=0.5)
        for k in range(81):
            lever = at.step(dt, V_cas=74.0 - 0.5 * k * dt, V_ground=70.0, retard=False)
        return lever - 0.5
    filtered, unfiltered = gust_response(config), gust_response(dataclasses.replace(config, gust_filter_s=1e-6))
    assert 0.0 < filtered < 0.3 * unfiltered
    # a real loss of speed (ground speed drops with the airspeed) passes the filter: the lever
    # moves, never faster than its rate limit
    loss = Autothrottle(config, speed=74.0, lever=0.5)
    levers = [loss.step(dt, V_cas=74.0, V_ground=70.0, retard=False)]
    for _ in range(200):
        levers.append(loss.step(dt, V_cas=64.0, V_ground=60.0, retard=False))
    steps = [b - a for a, b in zip(levers, levers[1:])]
    assert max(steps) <= config.lever_rate_per_s * dt + 1e-12
    assert levers[-1] == pytest.approx(0.5 + 200 * config.lever_rate_per_s * dt)
    # the lever stays within its stops
    for _ in range(2000):
        lever = loss.step(dt, V_cas=64.0, V_ground=60.0, retard=False)
    assert lever == 1.0


def test_excitation_shapes():
    # doublet: +1 for one pulse, -1 for one; 3-2-1-1: +3, -2, +1, -1 pulses
    assert [excitation_shape("doublet", a, 1.0) for a in (-0.1, 0.5, 1.5, 2.5)] == [0.0, 1.0, -1.0, 0.0]
    ages = [0.5 + k for k in range(8)]
    assert [excitation_shape("3211", a, 1.0) for a in ages] == [1, 1, 1, -1, -1, 1, -1, 0]
    assert Excitation("rudder", 100.0, shape="3211", pulse_s=0.8).duration_s == pytest.approx(5.6)


def test_excitation_reaches_the_surface_through_the_lag_and_sample_and_hold():
    inputs = (Excitation("rudder", start_height_ft=2000.0, amplitude_deg=2.0, pulse_s=1.0),)
    pilot = _pilot(rate_hz=10.0, command_lag_s=0.1, rudder_rate_deg_s=100.0, excitation=inputs)
    out = {}
    for k in range(60):
        t = k * 0.05
        out[round(t, 2)] = pilot(_on_glide_path(t=t)).dr
    a = math.radians(2.0)
    # +a for the first second, -a for the next, settling through the 0.1 s lag
    assert out[0.9] == pytest.approx(a, rel=1e-3) and out[1.9] == pytest.approx(-a, rel=1e-3)
    assert 0.0 < out[0.1] < a and out[2.9] == pytest.approx(0.0, abs=1e-3 * a)
    # 10 Hz updates: the command at 0.05 s is the one held from 0.0 s
    assert pilot(_on_glide_path(t=3.45)) is pilot(_on_glide_path(t=3.46))


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: Excitation("spoiler", 100.0), "Invalid excitation surface"),
        (lambda: Excitation("rudder", 100.0, shape="sine"), "Invalid excitation shape"),
        (lambda: Excitation("rudder", 100.0, pulse_s=0.0), "pulse_s"),
        (lambda: PilotConfig(command_lag_s=0.0), "command_lag_s"),
        (lambda: PilotConfig(rudder_rate_deg_s=-1.0), "rudder_rate_deg_s"),
        (lambda: AutothrottleConfig(lever_rate_per_s=0.0), "lever_rate_per_s"),
        (lambda: AutothrottleConfig(speed_gain=-0.1), "speed_gain"),
        (lambda: PilotConfig(disconnect_height_ft=30.0, flare_height_ft=40.0), "disconnect_height_ft"),
        (lambda: PilotConfig(rate_hz=0.0), "rate_hz"),
    ],
)
def test_bad_pilot_config_raises(make, match):
    with pytest.raises(ValueError, match=match):
        make()
