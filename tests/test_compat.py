"""Compatibility check (EKF + RTS) on synthetic records of known truth, Jacobians, errors."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pandas as pd
import pytest

from neurofuzzy.errors import DataWarning, FilterWarning, ObservabilityWarning
from neurofuzzy.flight import kinematics as km
from neurofuzzy.flight.aircraft import load_aircraft
from neurofuzzy.flight.atmosphere import G0, density, isa_pressure, isa_temperature
from neurofuzzy.flight import compat
from neurofuzzy.flight.compat import CompatOptions, reconstruct, wind_table
from neurofuzzy.flight.fdr import Channel, FDRRecord
from neurofuzzy.flight.frames import ned_to_body, runway_components
from neurofuzzy.flight.quality import QualityReport

DEG = math.pi / 180.0
RATES = {
    "a_x": 4.0, "a_y": 4.0, "a_N": 8.0, "theta": 4.0, "phi": 4.0, "psi": 1.0, "V_G": 1.0,
    "drift": 1.0, "hdot": 1.0, "alpha": 1.0, "V_a": 1.0, "dr": 4.0, "h_radio": 1.0,
    "wind_speed": 0.25, "wind_from": 0.25,
}
NOISE = {
    "a_x": 0.02, "a_y": 0.02, "a_N": 0.03, "theta": 0.1 * DEG, "phi": 0.1 * DEG, "psi": 0.2 * DEG,
    "V_G": 0.3, "drift": 0.2 * DEG, "hdot": 0.2, "alpha": 0.2 * DEG, "V_a": 0.3, "dr": 0.0,
    "h_radio": 0.5, "wind_speed": 0.0, "wind_from": 0.0,
}
BIASES = {"a_x": 0.04, "a_y": -0.03, "a_N": 0.05, "alpha": 0.0}
RUNWAY = 50.0 * DEG


def _flight(duration, turns, cy_beta, seed, dt=0.02, gusts=True):
    """Integrate the kinematic equations (RK4, 50 Hz) of an approach with a known wind
    (constant plus slow sinusoidal gusts when ``gusts``).

    Bank follows a schedule (coordinated turns when ``turns``), airspeed and glide path are held
    by specific-force feedback, the lateral specific force is the side-force relation
    a_y = qbar S / m (CYb beta + CYdr dr). Returns a truth DataFrame.
    """
    ac = load_aircraft()
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration + dt / 2, dt)
    rho = float(density(isa_pressure(200.0), isa_temperature(200.0)))
    k_side = rho * ac.S / (2.0 * ac.mass)
    gust_f = rng.uniform(0.05, 0.2, 3)
    amp = (1.5, 1.0, 0.5) if gusts else (0.0, 0.0, 0.0)
    w_ref = 72.0 * math.tan(1.0 * DEG)

    def wind(tt):
        return (-7.0 + amp[0] * math.sin(gust_f[0] * tt), 4.0 + amp[1] * math.sin(gust_f[1] * tt + 1.0),
                amp[2] * math.sin(gust_f[2] * tt))

    def bank(tt):
        return 20.0 * DEG * math.sin(2 * math.pi * tt / 60.0) if turns else 0.3 * DEG * math.sin(0.3 * tt)

    def controls(tt, x):
        u, v, w, phi, theta, psi = x[:6]
        p = 1.0 * (bank(tt) - phi)
        q = 0.3 * DEG * math.sin(0.4 * tt) + 0.2 * (2.0 * DEG - theta)
        r = G0 * math.sin(phi) * math.cos(theta) / u
        L, _ = km.dcm(phi, theta, psi)
        wn, we, wd = wind(tt)
        ua, vb, wa = (u - L[0, 0] * wn - L[0, 1] * we - L[0, 2] * wd,
                      v - L[1, 0] * wn - L[1, 1] * we - L[1, 2] * wd,
                      w - L[2, 0] * wn - L[2, 1] * we - L[2, 2] * wd)
        V = math.sqrt(ua * ua + vb * vb + wa * wa)
        beta = math.asin(vb / V)
        dr = 1.0 * DEG * math.sin(0.2 * tt)
        ay = k_side * V * V * (cy_beta * beta + 0.1 * dr)
        ax = G0 * math.sin(theta) - r * v + q * w + 0.2 * (72.0 - u)
        az = -G0 * math.cos(theta) * math.cos(phi) - q * u + p * v + 0.2 * (w_ref - w)
        return (p, q, r), (ax, ay, az), dr, V, beta, math.atan2(wa, ua), L

    def deriv(tt, x):
        (p, q, r), (ax, ay, az), _, _, _, _, L = controls(tt, x)
        u, v, w, phi, theta, psi = x[:6]
        sf, cf, ct = math.sin(phi), math.cos(phi), math.cos(theta)
        vn = L.T @ x[:3]
        return np.array([
            r * v - q * w - G0 * math.sin(theta) + ax,
            p * w - r * u + G0 * ct * sf + ay,
            q * u - p * v + G0 * ct * cf + az,
            p + math.tan(theta) * (q * sf + r * cf),
            q * cf - r * sf,
            (q * sf + r * cf) / ct,
            -vn[2], vn[0], vn[1],
        ])

    x = np.array([72.0, 0.0, w_ref, 0.0, 2.0 * DEG, RUNWAY - 5 * DEG, 300.0, -5000.0, 0.0])
    rows = []
    for tt in t:
        (p, q, r), (ax, ay, az), dr, V, beta, alpha, _ = controls(tt, x)
        rows.append([tt, *x, p, q, r, ax, ay, -az, dr, V, beta, alpha, *wind(tt)])
        k1 = deriv(tt, x)
        k2 = deriv(tt + dt / 2, x + dt / 2 * k1)
        k3 = deriv(tt + dt / 2, x + dt / 2 * k2)
        k4 = deriv(tt + dt, x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    cols = ["t", "u", "v", "w", "phi", "theta", "psi", "h", "x_N", "y_E", "p", "q", "r",
            "a_x", "a_y", "a_N", "dr", "V", "beta", "alpha", "W_N", "W_E", "W_D"]
    truth = pd.DataFrame(rows, columns=cols)
    L = ned_to_body(truth["phi"], truth["theta"], truth["psi"])
    v_ned = np.einsum("mji,mj->mi", L, truth[["u", "v", "w"]].to_numpy())
    truth["V_N"], truth["V_E"], truth["V_D"] = v_ned.T
    truth["W_x"], truth["W_y"], truth["W_z"] = runway_components(truth["W_N"], truth["W_E"], truth["W_D"], RUNWAY)
    return truth


def _gear_below_cg(truth):
    """(L_EB r)_down of the 737's radio-altimeter point r at the truth's attitudes [m]."""
    rx, ry, rz = load_aircraft().radio_altimeter
    phi, theta = truth["phi"], truth["theta"]
    return -np.sin(theta) * rx + np.sin(phi) * np.cos(theta) * ry + np.cos(phi) * np.cos(theta) * rz


def _record(truth, *, noise=True, biases=None, seed=1, offsets=True):
    """Sample the truth at each channel's own rate (with a phase offset), add noise and biases."""
    rng = np.random.default_rng(seed)
    biases = BIASES if biases is None else biases
    V_G = np.hypot(truth["V_N"], truth["V_E"])
    series = {
        "a_x": truth["a_x"], "a_y": truth["a_y"], "a_N": truth["a_N"], "theta": truth["theta"],
        "phi": truth["phi"], "psi": np.mod(truth["psi"], 2 * math.pi), "V_G": V_G,
        "drift": np.angle(np.exp(1j * (np.arctan2(truth["V_E"], truth["V_N"]) - truth["psi"]))),
        "hdot": -truth["V_D"], "alpha": truth["alpha"], "V_a": truth["V"], "dr": truth["dr"],
        # the radio height is the main gear's (the 737 config's radio_altimeter point), h the CG's
        "h_radio": truth["h"] - _gear_below_cg(truth), "wind_speed": np.hypot(truth["W_N"], truth["W_E"]),
        "wind_from": np.mod(np.arctan2(-truth["W_E"], -truth["W_N"]), 2 * math.pi),
    }
    channels = {}
    t_truth = truth["t"].to_numpy()
    for i, (name, values) in enumerate(series.items()):
        rate = RATES[name]
        start = (0.02 * (i % 5) if offsets else 0.0)
        ts = np.arange(start, t_truth[-1], 1.0 / rate)
        idx = np.round(ts / (t_truth[1] - t_truth[0])).astype(int)
        ts = t_truth[idx]
        v = np.asarray(values)[idx] + biases.get(name, 0.0)
        if noise:
            v = v + rng.normal(0.0, NOISE[name], len(v))
        channels[name] = Channel(name, ts, v, "SI", rate, "synthetic")
    return FDRRecord(channels, {"runway_heading": RUNWAY, "touchdown_time": float(t_truth[-1]) - 5.0})


@pytest.fixture(scope="module")
def straight():
    return _flight(120.0, turns=False, cy_beta=-1.19, seed=3)


@pytest.fixture(scope="module")
def turning():
    return _flight(120.0, turns=True, cy_beta=-1.19, seed=4)


@pytest.fixture(scope="module")
def turning_record(turning):
    return _record(turning)


@pytest.fixture(scope="module")
def turning_state(turning_record):
    return reconstruct(turning_record)


def _rms(state, truth, column, after=0.0):
    rows = state["t"] >= after
    ref = np.interp(state["t"][rows], truth["t"], truth[column])
    return float(np.sqrt(np.mean((state[column][rows] - ref) ** 2)))


# ----------------------------------------------------------------------------------------------
# Jacobians
# ----------------------------------------------------------------------------------------------


def _random_state(rng, side_force=True):
    x = np.zeros(len(km.BASE_STATES))
    x[km.U:km.W + 1] = [70.0, 3.0, 4.0]
    x[km.PHI:km.PSI + 1] = [0.2, 0.1, 0.9]
    x[km.H], x[km.P:km.R + 1], x[km.PD:km.RD + 1] = 200.0, [0.02, -0.01, 0.03], [0.01, 0.02, -0.01]
    x[km.WN:km.WD + 1] = [-8.0, 5.0, 1.0]
    x[km.BAX:km.BPS + 1] = [0.03, -0.02, 0.05, 0.004, 0.01]
    if side_force:
        x = np.concatenate([x, [0.01, -1.1, 0.05, 0.9, 5.2]])  # CY0, CYb, CYdr, CN0, CNa
    return x + rng.normal(0, 1e-3, x.shape)


def _fd_jacobian(fun, x, eps=1e-6):
    cols = []
    for i in range(len(x)):
        e = np.zeros_like(x)
        e[i] = eps
        cols.append((np.asarray(fun(x + e)) - np.asarray(fun(x - e))) / (2 * eps))
    return np.stack(cols, axis=-1)


def test_state_jacobian_matches_finite_differences(rng):
    x = _random_state(rng)
    accel = np.array([0.5, 0.2, 9.5])
    _, A = km.derivative(x, accel)
    A_fd = _fd_jacobian(lambda z: km.derivative(z, accel)[0], x)
    np.testing.assert_allclose(A, A_fd, atol=1e-6, rtol=1e-6)


def test_transition_matrix_matches_finite_differences(rng):
    x = _random_state(rng)
    a0, a1 = np.array([0.5, 0.2, 9.5]), np.array([0.6, 0.1, 9.7])
    # Phi = I + A dt + A^2 dt^2 / 2 omits the derivative of A itself in the dt^2 term, so it is the
    # Jacobian of the step up to O(dt^2 |dA/dx f|): exact to 1e-5 at dt = 1 ms, 2e-2 at 125 ms.
    for dt, atol in ((1e-3, 1e-5), (0.125, 2e-2)):
        _, Phi = km.transition(x, a0, a1, dt)
        Phi_fd = _fd_jacobian(lambda z: km.transition(z, a0, a1, dt)[0], x)
        np.testing.assert_allclose(Phi, Phi_fd, atol=atol)


@pytest.mark.parametrize("channel", [c for c in km.MEASUREMENTS if not c.startswith("moment")])
def test_measurement_jacobians_match_finite_differences(rng, channel):
    x = _random_state(rng)
    aux = (0.02, 0.5 * 1.2 * 108.8 / 48534.0)
    _, h = km.measurement(channel, x, aux)
    h_fd = _fd_jacobian(lambda z: km.measurement(channel, z, aux)[0], x)
    np.testing.assert_allclose(h, h_fd, atol=1e-7, rtol=1e-6)


@pytest.mark.parametrize("channel", ["moment_l", "moment_m", "moment_n"])
def test_moment_relation_jacobians(rng, channel):
    x = np.concatenate([_random_state(rng), rng.normal(0.0, 0.3, len(km.MOMENT_STATES))])
    assert len(x) == len(km.state_names(True, True, True))
    aux = (17.0, 0.24, 0.03, -0.02)  # Q, b / 2V, control, rudder (pitch: measured CN)
    y, h = km.measurement(channel, x, aux)
    h_fd = _fd_jacobian(lambda z: km.measurement(channel, z, aux)[0], x)
    air = np.r_[km.U:km.PSI + 1, km.WN:km.WD + 1]  # the states beta and alpha depend on
    other = np.setdiff1d(np.arange(len(x)), air)
    np.testing.assert_allclose(h[other], h_fd[other], atol=1e-7, rtol=1e-6)
    # no relation updates the air data: sideslip enters the lateral ones as an input (a
    # gradient there would be nonzero), the pitch one has the measured CN instead of alpha
    assert np.all(h[air] == 0.0)
    assert (channel == "moment_m") == np.all(h_fd[air] == 0.0)
    # 0 = rate_dot - Q (theta . regressors) with the rate_dot column 1
    rate_dot = {"moment_l": km.PD, "moment_m": km.QD, "moment_n": km.RD}[channel]
    assert h[rate_dot] == 1.0


def test_moment_increments_drive_the_angular_accelerations(rng):
    """Over a filter step the relations' change Q (theta . phi) is added to p_dot, q_dot, r_dot,
    so the random walk is on what they leave unexplained; the transition matrix gets its gradient
    (exact for the parameters, rates and angular accelerations; sideslip enters as an input)."""
    x = np.concatenate([_random_state(rng), rng.normal(0.0, 0.3, len(km.MOMENT_STATES))])
    a0, a1, dt = np.array([0.5, 0.2, 9.5]), np.array([0.6, 0.1, 9.7]), 1e-3
    inputs = {  # (Q, s, control, second input, known acceleration) at steps 0 and 1: the controls
        # move, and in pitch the engines' moment
        "moment_l": np.array([[17.0, 0.2, 0.03, -0.02, 0.0], [17.1, 0.2, 0.05, -0.01, 0.0]]),
        "moment_m": np.array([[2.0, 0.03, -0.05, 0.6, 0.004], [2.0, 0.03, -0.07, 0.62, 0.0065]]),
        "moment_n": np.array([[9.0, 0.2, 0.03, -0.02, 0.0], [9.1, 0.2, 0.05, -0.01, 0.0]]),
    }

    def step(z):
        z1, Phi = km.transition(z, a0, a1, dt)
        return compat._add_moment_increments(z, z1, Phi, inputs, 1), Phi

    x1, Phi = step(x)
    plain, _ = km.transition(x, a0, a1, dt)
    for name, aux in inputs.items():
        rate = km.MOMENT_RATE[name]
        expected = (km.moment_model(name, x1, aux[1, :4])[0] + aux[1, 4]
                    - km.moment_model(name, x, aux[0, :4])[0] - aux[0, 4])
        assert x1[rate] - plain[rate] == pytest.approx(expected, rel=1e-9)
        assert abs(expected) > 1e-3  # the control steps move it
    others = np.setdiff1d(np.arange(len(x)), [km.PD, km.QD, km.RD])
    np.testing.assert_array_equal(x1[others], plain[others])
    Phi_fd = _fd_jacobian(lambda z: step(z)[0], x)
    # exact in the parameters and angular accelerations; the pitch row in everything but the air
    # data (CN_m, measured, stands in for alpha); the lateral rows leave out sideslip's change,
    # also through the states that move it over the step (rates, angles, velocities, wind)
    parameters = np.arange(len(km.BASE_STATES) + 5, len(x))
    np.testing.assert_allclose(Phi[:, parameters], Phi_fd[:, parameters], atol=1e-6)
    np.testing.assert_allclose(Phi[:, km.PD:km.RD + 1], Phi_fd[:, km.PD:km.RD + 1], atol=1e-5)  # O(dt^2) via beta
    not_air = np.setdiff1d(np.arange(len(x)), np.r_[km.U:km.PSI + 1, km.WN:km.WD + 1])
    np.testing.assert_allclose(Phi[km.QD, not_air], Phi_fd[km.QD, not_air], atol=1e-6)
    # on the ground (NaN inputs) nothing is added
    grounded = {name: np.vstack([aux[0], np.full(5, np.nan)]) for name, aux in inputs.items()}
    z1, Phi_g = km.transition(x, a0, a1, dt)
    np.testing.assert_array_equal(compat._add_moment_increments(x, z1, Phi_g, grounded, 1), plain)


def test_pitch_relation_reads_the_measured_cn_at_the_accelerometer_samples(turning_record):
    # the pitch relation runs at the a_N samples (8 Hz) inside the elevator's record, its second
    # input CN_m = a_N / (k V^2) there (a centred moving mean over moment_cn_window samples), the
    # elevator linear between its 4-Hz samples (a ramp: exact)
    record = FDRRecord(dict(turning_record.channels), turning_record.meta)
    t_an = record["a_N"].t
    inside = slice(3, 3 + 2 * ((len(t_an) - 7) // 2) + 1)  # the elevator's first to last sample
    t_de = t_an[inside][::2]
    record.channels["de"] = Channel("de", t_de, 0.01 * t_de - 0.05, "rad", 4.0)
    aircraft = load_aircraft()
    t_va, va = compat._true_airspeed(record)
    cn = record["a_N"].values / (compat._side_force_factor(record, t_an, aircraft) * np.interp(t_an, t_va, va) ** 2)
    for window in (1, 3):
        t, _, _, _, de, second = compat._moment_channels(record, aircraft, ("pitch",), window)["moment_m"]
        np.testing.assert_array_equal(t, t_an[inside])
        np.testing.assert_allclose(de, 0.01 * t - 0.05, rtol=0, atol=1e-15)
        expected = cn if window == 1 else np.convolve(cn, np.ones(3) / 3, mode="same")
        np.testing.assert_allclose(second, expected[inside], rtol=1e-12)
    assert np.std(np.diff(second)) < np.std(np.diff(cn[inside]))  # the mean removes sample noise


def test_pitch_relation_carries_the_engines_pitching_moment(turning_record):
    # the pitch pseudo-measurement's value is sum_i z_i T_i / Iyy, the thrust from each engine's
    # recorded N2 through the aircraft's thrust model: 0 = q_dot - Q (theta . phi) - that
    from neurofuzzy.flight.engine import thrust

    record = FDRRecord(dict(turning_record.channels), turning_record.meta)
    t_an = record["a_N"].t
    record.channels["de"] = Channel("de", t_an[::2], np.zeros(len(t_an[::2])), "rad", 4.0)
    aircraft = load_aircraft("787-8")
    bare = compat._moment_channels(record, aircraft, ("pitch",), 3)["moment_m"]
    np.testing.assert_array_equal(bare[1], 0.0)  # no spool speeds recorded: nothing known
    t_n2 = np.arange(0.0, t_an[-1], 4.0)
    for i, level in ((1, 80.0), (2, 90.0)):  # the engines at different spool speeds, constant
        record.channels[f"N2_{i}"] = Channel(f"N2_{i}", t_n2, np.full(len(t_n2), level), "%", 0.25)
    t, known, *_ = compat._moment_channels(record, aircraft, ("pitch",), 3)["moment_m"]
    t_va, va = compat._true_airspeed(record)
    hp = np.interp(t, *compat._samples(record, "h_p")) if "h_p" in record else np.zeros(len(t))
    temperature = np.interp(t, *compat._samples(record, "T_s")) if "T_s" in record else isa_temperature(hp)
    rho = compat._side_force_factor(record, t, aircraft) * 2.0 * aircraft.mass / aircraft.S
    mach = np.interp(t, t_va, va) / np.sqrt(1.4 * 287.05287 * temperature)
    expected = sum(e.position[2] * thrust(np.full(len(t), n2), mach, rho, aircraft.thrust_model)
                   for e, n2 in zip(aircraft.engines, (80.0, 90.0))) / aircraft.Iyy
    np.testing.assert_allclose(known, expected, rtol=1e-6)
    assert aircraft.engines[0].position[2] > 1.0 and np.all(known > 1e-3)  # below the CG: nose up
    off = compat._moment_channels(record, aircraft, ("pitch",), 3, thrust_moment=False)["moment_m"]
    np.testing.assert_array_equal(off[1], 0.0)


def test_relations_stop_at_the_last_sample_without_weight_on_wheels(turning_record):
    # the contact lies anywhere between the last wow sample without weight and the first with
    # it: the moment relations (controls and the centred mean of CN_m) stop at the former, so a
    # gear spike of a_N after it reaches no relation; the step noise keeps the midpoint rule
    record = FDRRecord(dict(turning_record.channels), turning_record.meta)
    t_an = record["a_N"].t
    contact = float(t_an[len(t_an) // 2])
    t_wow = np.arange(0.0, t_an[-1], 0.25)
    last_air = float(t_wow[t_wow < contact][-1])
    record.channels["wow"] = Channel("wow", t_wow, (t_wow >= contact).astype(float), "", 4.0)
    aircraft = load_aircraft()
    times = np.array([last_air - 0.01, last_air + 0.01, 0.5 * (last_air + contact) + 0.13])
    np.testing.assert_array_equal(compat._on_ground(record, times, aircraft, possibly=True), [False, True, True])
    np.testing.assert_array_equal(compat._on_ground(record, times, aircraft), [False, False, True])
    record.channels["de"] = Channel("de", t_an[::2], np.zeros(len(t_an[::2])), "rad", 4.0)
    quiet = compat._moment_channels(record, aircraft, ("pitch",), 3)["moment_m"]
    spike = record["a_N"].values + np.where(t_an > last_air, 30.0, 0.0)  # the gear's force after the last sample
    record.channels["a_N"] = Channel("a_N", t_an, spike, "m/s^2", 8.0)
    t, *_, second = compat._moment_channels(record, aircraft, ("pitch",), 3)["moment_m"]
    assert t[-1] <= last_air
    np.testing.assert_array_equal(second, quiet[-1])


def test_moment_relation_option(turning_record):
    with pytest.raises(ValueError, match="moment_relation"):
        CompatOptions(moment_relation=("roll", "heave"))
    with pytest.raises(ValueError, match="moment_relation"):
        CompatOptions(moment_relation=("roll", "roll"))
    assert "da" not in turning_record  # default None: no relation without the controls
    with pytest.raises(ValueError, match=r"lacks channel\(s\) \['da'\].*moment"):
        reconstruct(turning_record, moment_relation=("roll",))


def test_step_process_noise_adds_gap_and_ground_terms():
    opts = CompatOptions(gap_accel_std=2.0, q_angular_acceleration_ground=3.0, q_velocity_ground=0.5)
    q = np.arange(1.0, len(km.state_names(True)) + 1)
    in_gap = np.array([False, True, False, True])
    on_ground = np.array([False, False, True, True])
    steps = compat._step_process_noise(q, in_gap, on_ground, opts)
    assert steps.shape == (4, len(q))
    np.testing.assert_array_equal(steps[0], q)  # airborne, no gap
    extra = steps - q
    velocity, rate_dot = slice(km.U, km.W + 1), slice(km.PD, km.RD + 1)
    np.testing.assert_allclose(extra[:, velocity], [[0.0] * 3, [4.0] * 3, [0.25] * 3, [4.25] * 3])
    np.testing.assert_allclose(extra[:, rate_dot], [[0.0] * 3, [0.0] * 3, [9.0] * 3, [9.0] * 3])
    others = np.setdiff1d(np.arange(len(q)), np.r_[km.U:km.W + 1, km.PD:km.RD + 1])
    assert np.all(extra[:, others] == 0.0)


def test_unknown_measurement_channel_is_an_error(rng):
    with pytest.raises(ValueError, match="unknown measurement channel 'V_x'"):
        km.measurement("V_x", _random_state(rng))


# ----------------------------------------------------------------------------------------------
# accuracy on synthetic records
# ----------------------------------------------------------------------------------------------


def test_noiseless_record_recovers_the_truth():
    """Constant wind, no noise, the filter told so: after a 5-s transient only the discretisation
    error remains, except in the weakly separable alpha-vane bias / vertical wind pair."""
    truth = _flight(60.0, turns=True, cy_beta=-1.19, seed=5, gusts=False)
    record = _record(truth, noise=False, biases={"a_x": 0.04, "a_y": -0.03, "a_N": 0.05})
    small = {c: 0.1 * s for c, s in compat._MEASUREMENT_STD.items()}
    state = reconstruct(record, measurement_std=small, q_wind=0.01, q_velocity=0.005)
    assert not state.attrs["outliers"]
    tol = {"u": 0.005, "v": 0.005, "w": 0.002, "phi": 0.001 * DEG, "theta": 0.001 * DEG, "V": 0.02,
           "beta": 0.02 * DEG, "W_N": 0.03, "W_E": 0.03, "p": 0.005 * DEG, "q": 0.005 * DEG,
           "r": 0.005 * DEG, "h": 0.002, "alpha": 0.1 * DEG, "W_D": 0.1}
    for column, limit in tol.items():
        assert _rms(state, truth, column, after=5.0) < limit, column
    mid = state.iloc[len(state) // 2]
    assert abs(mid["b_alpha"]) < 2 * mid["b_alpha_std"]
    np.testing.assert_allclose(state[["b_ax", "b_ay", "b_aN"]].iloc[len(state) // 2], [0.04, -0.03, 0.05], atol=1e-3)


def test_injected_biases_are_recovered(turning_state):
    state = turning_state
    mid = state.iloc[len(state) // 2]
    for name, bias in (("b_ax", BIASES["a_x"]), ("b_ay", BIASES["a_y"]), ("b_aN", BIASES["a_N"])):
        assert abs(mid[name] - bias) < 0.003 * G0, name
        assert abs(mid[name] - bias) < 4 * mid[f"{name}_std"], name


def test_side_force_relation_gives_crosswind_and_sideslip_on_a_straight_approach(straight):
    state = reconstruct(_record(straight))
    assert _rms(state, straight, "W_y") < 0.77  # 1.5 kt
    assert _rms(state, straight, "beta") < 0.5 * DEG
    assert _rms(state, straight, "W_x") < 0.77
    assert _rms(state, straight, "W_z") < 0.51
    for rate in ("p", "q", "r"):
        assert _rms(state, straight, rate) < 0.3 * DEG
    assert state.attrs["observability"]["separable"]
    assert state["observability"].median() > 0.8


def test_smoother_beats_filter(turning, turning_record, turning_state):
    smoothed = turning_state
    filtered = reconstruct(turning_record, smoother=False)
    for column in ("W_N", "W_E", "beta", "p", "q", "r"):
        assert _rms(smoothed, turning, column) < _rms(filtered, turning, column), column


# The synthetic wind is smooth (slow sinusoids): with the wind's random walk set to match
# (q_wind=1) the turns' information is not washed out; the default q_wind=3 suits turbulence.


def test_observability_warning_on_straight_record_without_side_force(straight):
    with pytest.warns(ObservabilityWarning, match="not separable"):
        state = reconstruct(_record(straight), side_force=False, q_wind=1.0)
    assert not state.attrs["observability"]["separable"]
    assert _rms(state, straight, "W_y") > 3.0  # crosswind traded against sideslip


def test_no_observability_warning_with_turns(turning, turning_record):
    with warnings.catch_warnings():
        warnings.simplefilter("error", ObservabilityWarning)
        # kinematics alone: no side-force or normal-force relation
        state = reconstruct(turning_record, side_force=False, normal_force=False, q_wind=1.0)
    assert state.attrs["observability"]["separable"]
    assert state.attrs["observability"]["heading_range_deg"] > 30.0
    assert _rms(state, turning, "W_y") < 2.0  # a few kt: turns separate crosswind, roughly


# ----------------------------------------------------------------------------------------------
# multi-rate, options, robustness
# ----------------------------------------------------------------------------------------------


def test_multirate_updates_use_only_real_samples(turning_record, turning_state):
    record, state = turning_record, turning_state
    updates = state.attrs["updates"]
    assert updates["psi"] == len(record["psi"].t)  # 1 Hz: one update a second, no more
    assert updates["theta"] == len(record["theta"].t)
    assert updates["V_G"] == len(record["V_G"].t)
    assert "wind_speed" not in updates and "W_N" not in updates  # recorded wind only compared


def test_resampled_mode_updates_every_channel_at_4hz(turning, turning_record):
    record = turning_record
    state = reconstruct(record, multirate=False)
    span = record["V_G"].t[-1] - record["V_G"].t[0]
    assert state.attrs["updates"]["psi"] == pytest.approx(4 * span, abs=8)
    assert _rms(state, turning, "W_x") < 1.0


def test_output_columns_follow_the_contract(turning_state):
    state = turning_state
    expected = ["t", "u", "v", "w", "V", "alpha", "beta", "phi", "theta", "psi", "p", "q", "r",
                "p_dot", "q_dot", "r_dot", "h", "x_N", "y_E", "W_N", "W_E", "W_D", "W_x", "W_y",
                "W_z", "wind_speed", "wind_from", "b_ax", "b_ay", "b_aN", "b_alpha", "b_psi",
                "CY0", "CYb", "CYdr", "outlier", "observability"]
    for column in expected:
        assert column in state.columns, column
    for column in ("beta_std", "W_y_std", "p_std", "wind_from_std"):
        assert (state[column] > 0).all(), column
    dt = np.diff(state["t"])
    np.testing.assert_allclose(dt, 0.125)  # output_rate: 8 Hz by default
    assert not state.isna().any().any()


def test_unknown_option_is_named():
    with pytest.raises(TypeError, match="smoothing_factor"):
        reconstruct(None, smoothing_factor=3)


def test_bad_option_value():
    with pytest.raises(ValueError, match="gate_sigma"):
        CompatOptions(gate_sigma=-1.0)
    for bad in (0, 2.5, True):
        with pytest.raises(ValueError, match=r"^CompatOptions\.moment_cn_window: expected (int|a positive number)"):
            CompatOptions(moment_cn_window=bad)
    with pytest.raises(ValueError, match=r"measurement_std: expected channels from .*\(unknown \['Vx'\]\)"):
        CompatOptions(measurement_std={"Vx": 1.0})


def test_angular_acceleration_noise_per_axis():
    def density(moment=(), **options):
        opts = CompatOptions(**options)
        return compat._process_noise(len(km.state_names(True)), opts, compat._angular_acceleration_noise(opts, moment))

    q = density(q_angular_acceleration=(0.1, 0.2, 0.3))
    np.testing.assert_allclose(q[km.PD:km.RD + 1], [0.01, 0.04, 0.09])
    np.testing.assert_allclose(q[km.P:km.R + 1], [1e-8, 4e-8, 9e-8])
    np.testing.assert_allclose(density(q_angular_acceleration=0.1)[km.PD:km.RD + 1], 0.01)
    # default: a wider random walk on the axes with a moment relation, which carries the fast part
    np.testing.assert_allclose(density()[km.PD:km.RD + 1], np.square([0.05, 0.03, 0.05]))
    np.testing.assert_allclose(density(("roll", "yaw"))[km.PD:km.RD + 1], np.square([0.1, 0.03, 0.1]))
    np.testing.assert_allclose(density(("roll", "pitch", "yaw"))[km.PD:km.RD + 1], np.square([0.1, 0.02, 0.1]))
    np.testing.assert_allclose(density(("roll", "yaw"), q_angular_acceleration=0.1)[km.PD:km.RD + 1], 0.01)
    for bad in ((0.1, 0.2), (0.1, -0.2, 0.3), -0.1, "0.1"):
        with pytest.raises(ValueError, match="q_angular_acceleration"):
            CompatOptions(q_angular_acceleration=bad)


def test_missing_mandatory_channel(turning):
    record = _record(turning)
    del record.channels["drift"]
    del record.channels["V_a"]
    with pytest.raises(ValueError, match=r"lacks channel\(s\) \['drift', 'V_a'\]"):
        reconstruct(record)


def test_outlier_spike_is_gated_and_flagged(turning):
    record = _record(turning)
    ch = record["theta"]
    values = ch.values.copy()
    spike = len(values) // 2
    values[spike] += 5.0 * DEG
    record.channels["theta"] = Channel("theta", ch.t, values, ch.unit, ch.rate_hz, ch.source)
    with pytest.warns(FilterWarning, match="gated as outliers"):
        # the filter's own gating: without the screening, which would leave the spike out first
        state = reconstruct(record, quality=QualityReport())
    outliers = state.attrs["outliers"]
    assert [o["channel"] for o in outliers] == ["theta"]
    assert outliers[0]["t"] == pytest.approx(ch.t[spike])
    row = np.argmin(np.abs(state["t"] - ch.t[spike]))
    assert state["outlier"].iloc[row] and state["outlier"].sum() == 1
    assert _rms(state, turning, "theta") < 0.1 * DEG


def test_nan_run_in_a_measurement_channel_means_no_updates(turning):
    record = _record(turning)
    ch = record["V_G"]
    values = ch.values.copy()
    values[40:60] = np.nan
    record.channels["V_G"] = Channel("V_G", ch.t, values, ch.unit, ch.rate_hz, ch.source)
    state = reconstruct(record)
    assert state.attrs["updates"]["V_G"] == np.isfinite(values).sum()
    inside = (state["t"] > ch.t[45]) & (state["t"] < ch.t[55])
    outside = (state["t"] > ch.t[80]) & (state["t"] < ch.t[100])
    assert state.loc[inside, "u_std"].mean() > state.loc[outside, "u_std"].mean()


def test_time_gap_in_the_accelerometers_is_reported(turning):
    record = _record(turning)
    for name in ("a_x", "a_y", "a_N"):
        ch = record[name]
        keep = (ch.t < 50.0) | (ch.t > 54.0)
        record.channels[name] = Channel(name, ch.t[keep], ch.values[keep], ch.unit, ch.rate_hz, ch.source)
    with pytest.warns(DataWarning) as caught:
        state = reconstruct(record)
    messages = [str(w.message) for w in caught]
    for name in ("a_x", "a_y", "a_N"):
        assert any(m.startswith(f"input channel {name}: no sample from t=49.") for m in messages), name
    gaps = state.attrs["gaps"]
    assert {g["channel"] for g in gaps} == {"a_x", "a_y", "a_N"}
    in_gap = (state["t"] > 51) & (state["t"] < 53)
    assert state.loc[in_gap, "u_std"].mean() > 2 * state["u_std"].median()


def test_wind_table_in_paper_form(turning, turning_record, turning_state):
    record, state = turning_record, turning_state
    ws, wd = record["wind_speed"], record["wind_from"]
    touchdown = ws.t[-5] + 8.0  # rows at -20, -8 and 0 s fall on recorder samples (every 4 s)
    table = wind_table(state, record, times_before_touchdown=(20.0, 8.0, 0.0, 2.0), touchdown_time=touchdown)
    assert list(table.columns) == ["t_rel", "t", "WS_fdr_kt", "WS_est_kt", "WD_fdr_deg", "WD_est_deg",
                                   "Wx_est_kt", "Wy_est_kt"]
    np.testing.assert_allclose(table["t_rel"], [-20.0, -8.0, 0.0, -2.0])
    kt = 1852.0 / 3600.0
    np.testing.assert_allclose(table["WS_fdr_kt"][:3], ws.values[[-8, -5, -3]] / kt)
    np.testing.assert_allclose(table["WD_fdr_deg"][:3], wd.values[[-8, -5, -3]] / DEG)
    assert np.isnan(table["WS_fdr_kt"].iloc[3])  # no recorder sample within 0.5 s
    for _, row in table.iterrows():
        i = np.argmin(np.abs(turning["t"] - row["t"]))
        assert row["Wx_est_kt"] == pytest.approx(turning["W_x"].iloc[i] / kt, abs=1.5)
        assert row["Wy_est_kt"] == pytest.approx(turning["W_y"].iloc[i] / kt, abs=1.5)
        assert row["WS_est_kt"] == pytest.approx(row["WS_fdr_kt"], abs=1.5) or np.isnan(row["WS_fdr_kt"])
    with pytest.raises(ValueError, match="outside the state table's span"):
        wind_table(state, record, times_before_touchdown=(500.0,), touchdown_time=touchdown)


def _with_gps(record, truth, lat0=0.39, lon0=1.99):
    """Add lat/lon channels (1 Hz) of the truth positions about (lat0, lon0) [rad]."""
    from neurofuzzy.flight.trajectory import _A_WGS84, _E2_WGS84

    s2 = math.sin(lat0) ** 2
    r_m = _A_WGS84 * (1 - _E2_WGS84) / (1 - _E2_WGS84 * s2) ** 1.5
    r_n = _A_WGS84 / math.sqrt(1 - _E2_WGS84 * s2)
    t = record["psi"].t
    lat = lat0 + np.interp(t, truth["t"], truth["x_N"]) / r_m
    lon = lon0 + np.interp(t, truth["t"], truth["y_E"]) / (r_n * math.cos(lat0))
    channels = dict(record.channels)
    channels["lat"] = Channel("lat", t, lat, "rad", 1.0, "synthetic")
    channels["lon"] = Channel("lon", t, lon, "rad", 1.0, "synthetic")
    return FDRRecord(channels, record.meta)


def test_integrated_trajectory_matches_gps(turning, turning_record):
    from neurofuzzy.flight.trajectory import trajectory_vs_gps

    record = _with_gps(turning_record, turning)
    state = reconstruct(record, gps_position=False)
    table, rms = trajectory_vs_gps(state, record)
    assert rms == pytest.approx(state.attrs["trajectory_rms"])
    assert rms < 10.0  # m over 2 min of dead reckoning from the corrected data
    assert len(table) == len(record["lat"].t)  # every fix lies inside the state's span
    assert "x_N" not in state.attrs["updates"]  # GPS compared, not fed
    fed = reconstruct(record)  # fed by default
    assert fed.attrs["updates"]["x_N"] == len(record["lat"].t)
    assert fed.attrs["trajectory_rms"] < rms
    # with the threshold in the meta, x_N, y_E are from the threshold, as in the truth table
    at_threshold = FDRRecord(record.channels, {**record.meta, "threshold_lat": 0.39, "threshold_lon": 1.99})
    state = reconstruct(at_threshold)
    assert _rms(state, turning, "x_N") < 15.0 and _rms(state, turning, "y_E") < 15.0


def test_recorded_wind_is_fed_only_on_request(turning_record):
    state = reconstruct(turning_record, recorded_wind=True)
    assert state.attrs["updates"]["W_N"] == len(turning_record["wind_speed"].t)


def test_side_force_without_priors_is_an_error(turning_record):
    import dataclasses

    bare = dataclasses.replace(load_aircraft(), side_force={})
    with pytest.raises(ValueError, match=r"side_force priors \['CY0', 'CYb', 'CYdr'\] missing"):
        reconstruct(turning_record, bare, side_force=True)
    state = reconstruct(turning_record, bare)  # default: off without priors
    assert not state.attrs["side_force"] and "CYb" not in state.columns


@pytest.mark.slow
def test_jsbsim_default_scenario_meets_the_accuracy_targets():
    """Issue 4 targets on the default (crosswind, turbulent) JSBSim landing, airborne part.

    W_z against the truth at the same instants: the normal-force relation (on with the 737's CNa
    prior) reads alpha, hence W_z, between the 1-Hz vane samples from the 8-Hz a_N."""
    from neurofuzzy._paths import CONFIG_DIR
    from neurofuzzy.flight.fdr import read_fdr
    from neurofuzzy.simulation.recorder import RecorderConfig
    from neurofuzzy.simulation.simulate import load_scenario, simulate

    scenario = load_scenario(CONFIG_DIR / "scenarios" / "crosswind_landing.yaml")
    fdr_table, truth = simulate(scenario)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataWarning)
        record = read_fdr(fdr_table)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FilterWarning)  # touchdown jolts are gated, by design
        state = reconstruct(record)
    air = state[(state["t"] > 5.0) & (state["t"] < truth.attrs["touchdown_time"])]
    kt = 1852.0 / 3600.0
    assert _rms(air, truth, "W_x") < 1.5 * kt
    assert _rms(air, truth, "W_y") < 1.5 * kt
    assert _rms(air, truth, "beta") < 0.5 * DEG
    for rate in ("p", "q", "r"):
        assert _rms(air, truth, rate) < 0.3 * DEG, rate
    assert _rms(air, truth, "W_z") < 1.0 * kt
    biases = RecorderConfig.from_dict(scenario.recorder).biases_si()
    mid = air.iloc[len(air) // 2]
    for state_name, channel in (("b_ax", "a_x"), ("b_ay", "a_y"), ("b_aN", "a_N")):
        assert abs(mid[state_name] - biases[channel]) < 0.003 * G0, state_name


def test_normal_force_relation_follows_the_aircraft_prior(turning_record, tmp_path):
    # the 737 config has a CNa prior: the relation is on by default, with that prior
    state = reconstruct(turning_record)
    assert {"CN0", "CNa", "CN0_std", "CNa_std"} <= set(state.columns)
    assert state.attrs["options"]["normal_force"] is True
    assert tuple(state.attrs["options"]["normal_force_prior"]) == (4.5, 1.0)
    airborne = turning_record["a_N"].t  # the synthetic flight never touches down
    assert state.attrs["updates"]["a_N"] + sum(o["channel"] == "a_N" for o in state.attrs["outliers"]) == len(airborne)
    assert "CN0" not in reconstruct(turning_record, normal_force=False).columns
    # an aircraft without the prior: off by default, and asking for it needs a prior
    from neurofuzzy.flight.aircraft import DEFAULT_AIRCRAFT

    text = DEFAULT_AIRCRAFT.read_text()
    without = tmp_path / "no_cna.yaml"
    without.write_text(text[:text.index("normal_force:")] + text[text.index("CNa: {mean: 4.5, std: 1.0}") + 26:])
    assert "CN0" not in reconstruct(turning_record, without).columns
    with pytest.raises(ValueError, match="no normal_force CNa prior"):
        reconstruct(turning_record, without, normal_force=True)
    assert "CN0" in reconstruct(turning_record, without, normal_force=True, normal_force_prior=(5.0, 1.0)).columns
    with pytest.raises(ValueError, match="normal_force_prior"):
        CompatOptions(normal_force_prior=(5.5, 0.0))
