"""Coefficients from the 6-DOF equations: hand-computed cases and JSBSim to machine precision."""

import dataclasses
import warnings

import numpy as np
import pandas as pd
import pytest

from neurofuzzy.errors import DataWarning
from neurofuzzy.flight.aircraft import load_aircraft
from neurofuzzy.flight.atmosphere import G0
from neurofuzzy.flight.coefficients import (
    PROCESSED_COLUMNS,
    CoefficientOptions,
    aerodynamic_coefficients,
    coefficient_r2,
    extract_coefficients,
    specific_force_at_cg,
)
from neurofuzzy.flight.fdr import Channel, FDRRecord

from _coefficients_jsbsim import aircraft_root, fly

FT = 0.3048
LBF = 4.4482216152605
SLUG = 14.59390293720636  # kg
SLUG_FT2 = SLUG * FT**2  # kg m^2
INCH = 0.0254
G_FT = G0 / FT  # JSBSim's standard gravity [ft/s^2]


@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    return fly(aircraft_root(tmp_path_factory.mktemp("jsbsim")))


@pytest.fixture(scope="module")
def aircraft():
    return load_aircraft()


def _jsbsim_inertia(f, rows):
    """JSBSim's tensor from its inertia/* properties ``(n, 3, 3)`` [kg m^2]: J13 = +ixz,
    J12 = -ixy, J23 = -iyz (measured: this reproduces accelerations/p,q,r-idot exactly)."""
    i = {k: f[f"inertia/{k}-slugs_ft2"][rows] * SLUG_FT2 for k in ("ixx", "iyy", "izz", "ixz", "ixy", "iyz")}
    return np.stack(
        [
            np.stack([i["ixx"], -i["ixy"], i["ixz"]], -1),
            np.stack([-i["ixy"], i["iyy"], -i["iyz"]], -1),
            np.stack([i["ixz"], -i["iyz"], i["izz"]], -1),
        ],
        axis=-2,
    )


def _engine_positions(f, k):
    """Engine positions from the CG at step k, body axes [m] (737.xml: x=540, y=-+193, z=-40 in)."""
    cg = np.array([f["inertia/cg-x-in"][k], f["inertia/cg-y-in"][k], f["inertia/cg-z-in"][k]])
    structural = np.array([[540.0, -193.0, -40.0], [540.0, 193.0, -40.0]])
    # structural (x aft, y right, z up) -> body (x forward, y right, z down)
    return (structural - cg) * np.array([-1.0, 1.0, -1.0]) * INCH


def _jsbsim_truth(f, rows, S, b, cbar):
    qs = f["aero/qbar-psf"][rows] * LBF / FT**2 * S
    return {
        "Cx": f["forces/fbx-aero-lbs"][rows] * LBF / qs,
        "Cy": f["forces/fby-aero-lbs"][rows] * LBF / qs,
        "CN": -f["forces/fbz-aero-lbs"][rows] * LBF / qs,
        "Cl": f["moments/l-aero-lbsft"][rows] * LBF * FT / (qs * b),
        "Cm": f["moments/m-aero-lbsft"][rows] * LBF * FT / (qs * cbar),
        "Cn": f["moments/n-aero-lbsft"][rows] * LBF * FT / (qs * b),
    }


def _rates(f, rows, kind="velocities/{}i-rad_sec"):
    return np.stack([f[kind.format(a)][rows] for a in "pqr"], axis=1)


def test_machine_precision_against_jsbsim(flight, aircraft):
    """Exact 120 Hz JSBSim states through our equations give JSBSim's aero forces and moments.

    accelerations/N* is one step late (notes, pitfall): N at step k+1 belongs to the forces,
    mass and state at step k. Rates are the inertial ones (JSBSim integrates on a rotating earth).
    """
    f = flight
    rows = np.arange(len(f["t"]) - 1)
    a_cg = G_FT * FT * np.stack(
        [f["accelerations/Nx"][rows + 1], f["accelerations/Ny"][rows + 1], -f["accelerations/Nz"][rows + 1]],
        axis=1,
    )
    thrust = np.stack([f[f"propulsion/engine[{i}]/thrust-lbs"][rows] for i in range(2)], 1) * LBF
    S, b, cbar = aircraft.S, aircraft.b, aircraft.cbar
    truth = _jsbsim_truth(f, rows, S, b, cbar)
    ours = {c: np.empty(rows.size) for c in truth}
    inertia = _jsbsim_inertia(f, rows)
    for k in rows:  # the CG (hence the engine arms) moves with the fuel burn
        one = aerodynamic_coefficients(
            a_cg[k:k + 1], _rates(f, [k]), _rates(f, [k], "accelerations/{}idot-rad_sec2"),
            thrust[k:k + 1], _engine_positions(f, k), f["inertia/mass-slugs"][k] * SLUG, inertia[k],
            f["aero/qbar-psf"][k:k + 1] * LBF / FT**2, S, b, cbar,
        )
        for c in ours:
            ours[c][k] = one[c][0]
    # JSBSim works in ft and lbf: the unit conversions are exact, the reference lengths cancel
    for c in truth:
        scale = np.max(np.abs(truth[c]))
        assert np.max(np.abs(ours[c] - truth[c])) < 1e-9 * scale, c
    # the moments carry real excitation (the test would not see a wrong Ixz sign otherwise)
    assert np.ptp(truth["Cl"]) > 0.01 and np.ptp(truth["Cn"]) > 0.005


def test_wrong_ixz_sign_is_detected(flight, aircraft):
    f = flight
    rows = np.arange(len(f["t"]) - 1)
    inertia = _jsbsim_inertia(f, rows)
    flipped = inertia.copy()
    flipped[:, 0, 2] *= -1.0
    flipped[:, 2, 0] *= -1.0
    qbar = f["aero/qbar-psf"][rows] * LBF / FT**2
    args = dict(engine_thrust=np.stack([f[f"propulsion/engine[{i}]/thrust-lbs"][rows] for i in range(2)], 1) * LBF,
                engine_positions=_engine_positions(f, 0), mass=f["inertia/mass-slugs"][rows] * SLUG,
                qbar=qbar, S=aircraft.S, b=aircraft.b, cbar=aircraft.cbar)
    a_cg = np.zeros((rows.size, 3))
    omega = _rates(f, rows)
    omega_dot = _rates(f, rows, "accelerations/{}idot-rad_sec2")
    right = aerodynamic_coefficients(a_cg, omega, omega_dot, inertia=inertia, **args)
    wrong = aerodynamic_coefficients(a_cg, omega, omega_dot, inertia=flipped, **args)
    truth = _jsbsim_truth(f, rows, aircraft.S, aircraft.b, aircraft.cbar)
    error_right = np.max(np.abs(right["Cn"] - truth["Cn"]))
    error_wrong = np.max(np.abs(wrong["Cn"] - truth["Cn"]))
    assert error_wrong > 1e3 * error_right


def test_config_matches_jsbsim_mass_properties(flight, aircraft):
    f = flight
    J = _jsbsim_inertia(f, [0])[0]
    np.testing.assert_allclose(aircraft.inertia_tensor, J, rtol=2e-6, atol=1.0)
    assert aircraft.mass == pytest.approx(f["inertia/mass-slugs"][0] * SLUG, rel=1e-6)
    for engine, position in zip(aircraft.engines, _engine_positions(f, 0)):
        np.testing.assert_allclose(engine.position, position, atol=1e-4)


def test_hand_computed_level_flight():
    # 1 g up (a_z = -g), no rotation, 40 kN per engine: CN = m g / (qbar S), Cx = -2T / (qbar S),
    # engines at y = -+5 m with equal thrust: no yawing moment; at z = +0.5 m: pitch up by 2 T 0.5.
    m, qbar, S, b, c, T = 50000.0, 3000.0, 100.0, 30.0, 4.0, 40000.0
    out = aerodynamic_coefficients(
        [[0.0, 0.0, -G0]], [[0.0, 0.0, 0.0]], [[0.0, 0.0, 0.0]], [[T, T]],
        [[2.0, -5.0, 0.5], [2.0, 5.0, 0.5]], m, np.diag([1e6, 2e6, 3e6]), [qbar], S, b, c,
    )
    assert out["CN"][0] == pytest.approx(m * G0 / (qbar * S))
    assert out["Cx"][0] == pytest.approx(-2 * T / (qbar * S))
    assert out["Cy"][0] == pytest.approx(0.0)
    # r x (T, 0, 0) = (0, z T, -y T); summed: M_thrust = 2 z T; aero M = -2 z T
    assert out["Cm"][0] == pytest.approx(-2 * 0.5 * T / (qbar * S * c))
    assert out["Cn"][0] == pytest.approx(0.0, abs=1e-15)
    assert out["Cl"][0] == pytest.approx(0.0, abs=1e-15)


def test_hand_computed_euler_equations():
    # Etkin & Reid sec. 4.7, moment equations with I_xz: M = I_y q_dot + (I_x - I_z) p r + I_xz (p^2 - r^2),
    # L = I_x p_dot - I_xz r_dot + (I_z - I_y) q r - I_xz p q, N = I_z r_dot - I_xz p_dot + (I_y - I_x) p q + I_xz q r
    Ix, Iy, Iz, Ixz = 1e6, 2e6, 2.6e6, -3e4
    J = np.array([[Ix, 0, -Ixz], [0, Iy, 0], [-Ixz, 0, Iz]])
    p, q, r, pd_, qd, rd = 0.1, -0.05, 0.2, 0.3, 0.4, -0.5
    out = aerodynamic_coefficients([[0, 0, 0]], [[p, q, r]], [[pd_, qd, rd]], [[0.0]], [[0, 0, 0]],
                                   1.0, J, [1.0], 1.0, 1.0, 1.0)
    assert out["Cm"][0] == pytest.approx(Iy * qd + (Ix - Iz) * p * r + Ixz * (p**2 - r**2))
    assert out["Cl"][0] == pytest.approx(Ix * pd_ - Ixz * rd + (Iz - Iy) * q * r - Ixz * p * q)
    assert out["Cn"][0] == pytest.approx(Iz * rd - Ixz * pd_ + (Iy - Ix) * p * q + Ixz * q * r)


def test_accelerometer_position_correction():
    # yawing at r with r_dot, sensor 10 m ahead: it senses -r^2 x (centripetal) and r_dot x (y)
    r, rd, x = 0.2, 0.5, 10.0
    measured = np.array([[1.0 - r**2 * x, 2.0 + rd * x, -G0]])
    a_cg = specific_force_at_cg(measured, [[0.0, 0.0, r]], [[0.0, 0.0, rd]], [x, 0.0, 0.0])
    np.testing.assert_allclose(a_cg, [[1.0, 2.0, -G0]], atol=1e-12)


def test_mismatched_engines_raise():
    with pytest.raises(ValueError, match="2 engines, engine_positions 1"):
        aerodynamic_coefficients([[0, 0, 0]], [[0, 0, 0]], [[0, 0, 0]], [[1.0, 1.0]], [[0, 0, 0]],
                                 1.0, np.eye(3), [1.0], 1.0, 1.0, 1.0)


# ---------------------------------------------------------------------------------------------
# extract_coefficients on an exact record: the JSBSim flight at 40 Hz
# ---------------------------------------------------------------------------------------------

def _exact_inputs(f, every=3):
    """State table and FDR record with JSBSim's exact values on a 40 Hz grid."""
    rows = np.arange(0, len(f["t"]) - 1, every)
    t = np.round(f["t"][rows] * 40.0) / 40.0
    deg = 1.0
    state = pd.DataFrame({
        "t": t,
        "u": f["velocities/u-fps"][rows] * FT, "v": f["velocities/v-fps"][rows] * FT,
        "w": f["velocities/w-fps"][rows] * FT, "V": f["velocities/vt-fps"][rows] * FT,
        "alpha": f["aero/alpha-rad"][rows], "beta": f["aero/beta-rad"][rows],
        "phi": f["attitude/phi-rad"][rows], "theta": f["attitude/theta-rad"][rows],
        "psi": f["attitude/psi-rad"][rows],
        "p": f["velocities/pi-rad_sec"][rows], "q": f["velocities/qi-rad_sec"][rows],
        "r": f["velocities/ri-rad_sec"][rows],
        "p_dot": f["accelerations/pidot-rad_sec2"][rows], "q_dot": f["accelerations/qidot-rad_sec2"][rows],
        "r_dot": f["accelerations/ridot-rad_sec2"][rows],
        "h": f["position/h-agl-ft"][rows] * FT,
        "b_ax": 0.01, "b_ay": -0.02, "b_aN": 0.03,
    })
    values = {
        "a_x": G0 * f["accelerations/Nx"][rows + 1] + 0.01,
        "a_y": G0 * f["accelerations/Ny"][rows + 1] - 0.02,
        "a_N": G0 * f["accelerations/Nz"][rows + 1] + 0.03,
        "de": f["fcs/elevator-pos-rad"][rows], "da": f["fcs/left-aileron-pos-rad"][rows] * deg,
        "dr": f["fcs/rudder-pos-rad"][rows],
        "N2_1": f["propulsion/engine[0]/n2"][rows], "N2_2": f["propulsion/engine[1]/n2"][rows],
        "h_p": f["atmosphere/pressure-altitude"][rows] * FT, "T_s": f["atmosphere/T-R"][rows] / 1.8,
        "wow": np.zeros(rows.size),
    }
    units = {"a_x": "m/s^2", "a_y": "m/s^2", "a_N": "m/s^2", "N2_1": "%", "N2_2": "%", "h_p": "m",
             "T_s": "K", "wow": "-"}
    record = FDRRecord({n: Channel(n, t, v, units.get(n, "rad"), 40.0) for n, v in values.items()})
    return state, record, rows


INDIVIDUAL = CoefficientOptions(engines="individual")  # the test flight retards engine 1 only


def test_extract_coefficients_on_exact_record(flight, aircraft):
    state, record, rows = _exact_inputs(flight)
    with pytest.warns(DataWarning) as caught:
        processed = extract_coefficients(state, record, aircraft, options=INDIVIDUAL)
    messages = " ".join(str(w.message) for w in caught)
    assert "no 'ds' channel" in messages and "no 'df' channel" in messages
    assert list(processed.columns) == list(PROCESSED_COLUMNS)
    truth = _jsbsim_truth(flight, rows, aircraft.S, aircraft.b, aircraft.cbar)
    # config mass and inertia (no fuel burn, no Ixy/Iyz), our ISA density, thrust model: 1e-4
    for c in truth:
        scale = np.ptp(truth[c]) + np.max(np.abs(truth[c]))
        assert np.max(np.abs(processed[c] - truth[c])) < 2e-4 * scale, c
    np.testing.assert_allclose(processed["qbar"], flight["aero/qbar-psf"][rows] * LBF / FT**2, rtol=2e-5)
    np.testing.assert_allclose(processed["mach"], flight["velocities/mach"][rows], rtol=2e-5)
    np.testing.assert_allclose(processed["h_b"], flight["aero/h_b-mac-ft"][rows], rtol=1e-6)
    np.testing.assert_allclose(processed["hdot"], flight["velocities/h-dot-fps"][rows] * FT, atol=1e-6)
    assert processed["airborne"].all()
    assert processed["ds"].isna().all() and processed.attrs["spool"] == "N2"


def test_rows_outside_a_channel_span_are_not_produced(flight, aircraft):
    # h_p ends before the other channels: no density there, so no thrust and no coefficients;
    # those rows are left out with a warning that says so, the rest are complete
    state, record, _ = _exact_inputs(flight)
    h_p = record["h_p"]
    keep = h_p.t <= h_p.t[int(0.8 * len(h_p.t))]
    record.channels["h_p"] = Channel("h_p", h_p.t[keep], h_p.values[keep], "m", 40.0)
    with pytest.warns(DataWarning) as caught:
        processed = extract_coefficients(state, record, aircraft, options=INDIVIDUAL)
    assert any("not produced" in str(w.message) for w in caught)
    last = h_p.t[keep][-1]
    assert processed["t"].iloc[-1] <= last and (state["t"] > last).any()
    assert processed[["Cx", "Cy", "CN", "Cl", "Cm", "Cn", "mach"]].notna().all().all()


def test_ground_rows_are_flagged_not_dropped(flight, aircraft):
    state, record, _ = _exact_inputs(flight)
    wow = np.where(record["wow"].t > 3.0, 1.0, 0.0)
    record.channels["wow"] = Channel("wow", record["wow"].t, wow, "-", 40.0)
    with pytest.warns(DataWarning):
        processed = extract_coefficients(state, record, aircraft, options=INDIVIDUAL)
    assert len(processed) == len(state)
    np.testing.assert_array_equal(processed["airborne"], state["t"] <= 3.0)
    assert processed.attrs["airborne_source"] == "wow"


def test_airborne_from_radio_altitude_without_wow(flight, aircraft):
    state, record, _ = _exact_inputs(flight)
    del record.channels["wow"]
    t = record["a_x"].t
    record.channels["h_radio"] = Channel("h_radio", t, np.maximum(10.0 - 3.0 * t, 0.0), "m", 40.0)
    with pytest.warns(DataWarning):
        processed = extract_coefficients(state, record, aircraft, options=INDIVIDUAL)
    # 10 - 3 t < 0.5 m from t = 3.1667 s
    np.testing.assert_array_equal(processed["airborne"], state["t"] < 9.5 / 3.0)


def test_symmetric_engines_merge_and_check(flight, aircraft):
    state, record, rows = _exact_inputs(flight)
    with pytest.warns(DataWarning) as caught:
        extract_coefficients(state, record, aircraft)
    assert any("engines are not symmetric" in str(w.message) for w in caught)
    # both engines recorded from engine 2 (steady), at staggered times: no warning, same thrust
    n2 = record["N2_2"]
    record.channels["N2_1"] = Channel("N2_1", n2.t[::2], n2.values[::2], "%", 20.0)
    record.channels["N2_2"] = Channel("N2_2", n2.t[1::2], n2.values[1::2], "%", 20.0)
    with pytest.warns(DataWarning) as caught:
        symmetric = extract_coefficients(state, record, aircraft)
    assert not any("symmetric" in str(w.message) for w in caught)
    truth = _jsbsim_truth(flight, rows, aircraft.S, aircraft.b, aircraft.cbar)
    # engine 1 really ran slower: Cx and Cn of the symmetric reading are off, Cy is not
    assert np.max(np.abs(symmetric["Cy"] - truth["Cy"])) < 1e-3 * np.max(np.abs(truth["Cy"]))
    assert np.max(np.abs(symmetric["Cn"] - truth["Cn"])) > 1e-3


def test_k1_convention_setting(flight, aircraft):
    state, record, _ = _exact_inputs(flight)
    with pytest.warns(DataWarning):
        chord = extract_coefficients(state, record, aircraft, options=INDIVIDUAL)
        semi = extract_coefficients(state, record, aircraft,
                                    options=CoefficientOptions(k1_convention="semichord", engines="individual"))
    np.testing.assert_allclose(semi["k1"], chord["k1"] / 2.0)
    np.testing.assert_allclose(semi["k2"], chord["k2"])
    assert semi.attrs["k1_reference_length"] == pytest.approx(aircraft.cbar / 2)


def test_alpha_dot_and_beta_dot_are_the_derivatives(flight, aircraft):
    state, record, rows = _exact_inputs(flight)
    options = CoefficientOptions(derivative_window=0.2, engines="individual")  # 9 samples at 40 Hz
    with pytest.warns(DataWarning):
        processed = extract_coefficients(state, record, aircraft, options=options)
    inner = slice(5, -5)
    for name in ("alpha", "beta"):
        jsbsim = flight[f"aero/{name}dot-rad_sec"][rows]
        error = np.max(np.abs(processed[f"{name}_dot"].to_numpy() - jsbsim)[inner])
        assert error < 0.02 * np.max(np.abs(jsbsim)), name


@pytest.mark.filterwarnings("ignore:record has no 'd[sf]' channel")  # the test record has neither
def test_bad_input_raises(flight, aircraft):
    state, record, _ = _exact_inputs(flight)
    with pytest.raises(ValueError, match=r"missing column\(s\) \['b_ax'\]"):
        extract_coefficients(state.drop(columns="b_ax"), record, aircraft)
    broken = state.copy()
    broken.loc[5, "q"] = np.nan
    with pytest.raises(ValueError, match="column 'q' has 1 NaN"):
        extract_coefficients(broken, record, aircraft)
    with pytest.raises(ValueError, match="uniform"):
        extract_coefficients(state.drop(index=[3]), record, aircraft)
    no_n = FDRRecord({k: v for k, v in record.channels.items() if not k.startswith("N2")})
    with pytest.raises(ValueError, match=r"no \['N1_1', 'N1_2'\]"):
        extract_coefficients(state, no_n, aircraft)
    with pytest.raises(ValueError, match='Invalid k1_convention "half"'):
        CoefficientOptions(k1_convention="half")
    with pytest.raises(ValueError, match='Invalid engines "two"'):
        CoefficientOptions(engines="two")
    with pytest.raises(TypeError, match="CoefficientOptions"):
        extract_coefficients(state, record, aircraft, options={"engines": "individual"})
    with pytest.raises(TypeError, match="DataFrame"):
        extract_coefficients(state.to_numpy(), record, aircraft)
    with pytest.raises(ValueError, match="has no thrust_model section"):
        extract_coefficients(state, record, dataclasses.replace(aircraft, thrust_model=None))
    with pytest.raises(TypeError, match="axial_thrust must be an AxialThrust or None"):
        CoefficientOptions(axial_thrust={"model_std": 0.01})


def test_coefficient_r2_known_values():
    t = np.arange(0.0, 10.0, 0.25)
    truth = pd.DataFrame({"t": t, **{c: np.sin(t + i) for i, c in enumerate(("Cx", "Cy", "CN", "Cl", "Cm", "Cn"))}})
    processed = truth.copy()
    processed["Cm"] = truth["Cm"] + 0.1
    processed["airborne"] = t < 8.0
    scores = coefficient_r2(processed, truth)
    assert scores["Cx"] == pytest.approx(1.0)
    y = truth["Cm"][t < 8.0]
    assert scores["Cm"] == pytest.approx(1.0 - len(y) * 0.01 / np.sum((y - y.mean()) ** 2))
    assert scores["n_rows"] == 32


def test_rows_at_the_accelerometer_samples(flight, aircraft):
    """Accelerometers sampled 1/120 s after the state rows: the table follows their samples."""
    state, record, rows = _exact_inputs(flight)
    shifted = rows[:-1] + 1
    t = record["a_x"].t[:-1] + 1.0 / 120.0
    for name, axis, bias in (("a_x", "Nx", 0.01), ("a_y", "Ny", -0.02), ("a_N", "Nz", 0.03)):
        values = G0 * flight[f"accelerations/{axis}"][shifted + 1] + bias
        record.channels[name] = Channel(name, t, values, "m/s^2", 40.0)
    with pytest.warns(DataWarning):
        on_samples = extract_coefficients(state, record, aircraft, options=INDIVIDUAL)
        on_state = extract_coefficients(state, record, aircraft,
                                        options=CoefficientOptions(engines="individual", row_times="state"))
    np.testing.assert_allclose(on_samples["t"], t[t <= state["t"].iloc[-1]])
    # state rows before the first and after the last accelerometer sample: not produced
    np.testing.assert_allclose(on_state["t"], state["t"][(state["t"] >= t[0]) & (state["t"] <= t[-1])])
    truth = _jsbsim_truth(flight, shifted[: len(on_samples)], aircraft.S, aircraft.b, aircraft.cbar)
    error = np.abs(on_samples["Cy"] - truth["Cy"])
    assert np.nanmax(error) < 2e-3 * np.max(np.abs(truth["Cy"]))
    with pytest.raises(ValueError, match="row_times 'N3_1'"):
        extract_coefficients(state, record, aircraft, options=CoefficientOptions(row_times="N3_1"))


@pytest.mark.slow
def test_default_scenario_coefficient_accuracy():
    """simulate -> read_fdr -> reconstruct -> extract_coefficients on the default scenario.

    Issue 4 targets R^2 >= 0.95 for all six; measured (rows at the a_x samples, airborne):
    Cx 0.966, Cy 0.988, CN 0.980, Cl 0.992, Cm 0.956, Cn 0.983. Without the moment relations
    of the compatibility check Cl 0.963, Cm 0.896, Cn 0.850; with the thrust from the
    interpolated N2 alone (no axial-force smoother) Cx 0.912. Cm is limited by the pitch
    acceleration from 4 Hz attitudes (coefficients module docstring).
    """
    from neurofuzzy.flight.compat import reconstruct
    from neurofuzzy.flight.fdr import read_fdr
    from neurofuzzy.simulation.simulate import simulate

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fdr, truth = simulate("crosswind_landing")
        record = read_fdr(fdr)
        state = reconstruct(record)
        processed = extract_coefficients(state, record)
        spool_only = extract_coefficients(state, record, options=CoefficientOptions(axial_thrust=None))
        plain = extract_coefficients(reconstruct(record, moment_relation=()), record)
    scores = coefficient_r2(processed, truth)
    floors = {"Cx": 0.95, "Cy": 0.95, "CN": 0.95, "Cl": 0.95, "Cm": 0.95, "Cn": 0.95}  # the target
    assert all(scores[c] >= floor for c, floor in floors.items()), scores
    plain_scores = coefficient_r2(plain, truth)
    assert scores["Cn"] > plain_scores["Cn"] + 0.1 and scores["Cl"] > plain_scores["Cl"], (scores, plain_scores)
    assert scores["Cm"] > plain_scores["Cm"] + 0.03, (scores, plain_scores)
    assert scores["Cx"] > coefficient_r2(spool_only, truth)["Cx"] + 0.03
    rows = processed["airborne"] & processed["Cx"].notna()
    thrust = np.interp(processed["t"][rows], truth["t"], truth["thrust_1"] + truth["thrust_2"])
    assert np.sqrt(np.mean((processed["thrust"][rows] - thrust) ** 2)) < 1.5e3  # N; 2.2 kN from N2 alone
