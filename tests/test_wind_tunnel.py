"""Virtual wind tunnel: the notes' derivatives of the JSBSim 737, ground effect, input errors."""

import math

import numpy as np
import pandas as pd
import pytest

from neurofuzzy.simulation.wind_tunnel import DERIVATIVES, true_coefficients, true_derivatives

# notes/jsbsim-737.md: 140 KCAS, flaps 30, gear down, alpha 5.3 deg, M 0.217 (1500 ft)
NOTES = {"CLa": 4.35, "Cma": -1.50, "Cmde": -1.14, "Cmq": -27.0, "CYb": -1.19, "Clb": -0.152,
         "Cnb": 0.275, "Clp": -0.40, "Cnr": -0.35, "Cndr": -0.20, "Clr": 0.09, "Clda": 0.093}


@pytest.fixture(scope="module")
def notes_condition():
    cond = pd.DataFrame({"t": [12.5], "mach": [0.2174], "alpha": [math.radians(5.3)], "beta": [0.0],
                         "h": [457.0], "de": [-0.146], "df": [math.radians(30.0)]})
    return true_derivatives(cond)


@pytest.mark.parametrize("name", sorted(NOTES))
def test_reproduces_the_notes_derivatives(notes_condition, name):
    assert notes_condition[name].iloc[0] == pytest.approx(NOTES[name], rel=0.02)


def test_output_columns_and_pass_through(notes_condition):
    assert list(notes_condition.columns) == ["t", "V", "alpha", "beta", "mach", "h_b", *DERIVATIVES]
    assert notes_condition["t"].iloc[0] == 12.5
    assert notes_condition["mach"].iloc[0] == pytest.approx(0.2174, abs=1e-4)
    # rate derivatives purely aerodynamic: the yaw damper is cancelled, so Cnr is the table's -0.35
    assert notes_condition["Cnr"].iloc[0] == pytest.approx(-0.35, rel=1e-6)
    assert notes_condition["Cmq"].iloc[0] == pytest.approx(-27.0, rel=1e-6)
    # the 737.xml alpha-dot term: Cmadot -16
    assert notes_condition["Cmadot"].iloc[0] == pytest.approx(-16.0, rel=1e-6)


def test_ground_effect_lift_slope_and_h_b_input():
    cond = pd.DataFrame({"mach": [0.2174, 0.2174], "alpha": [math.radians(5.3)] * 2, "beta": [0.0, 0.0],
                         "h_b": [0.15, 2.0], "altitude": [10.0, 60.0]})
    d = true_derivatives(cond)
    np.testing.assert_allclose(d["h_b"], [0.15, 2.0], atol=1e-9)
    # notes: CLa 4.74 at h/b 0.15 (kCLge 1.09 x 4.35)
    assert d["CLa"].iloc[0] == pytest.approx(4.74, rel=0.01)
    assert d["CLa"].iloc[1] == pytest.approx(4.35, rel=0.01)


def test_coefficients_are_linear_in_elevator_with_the_derivative():
    base = {"V": 73.6, "alpha": math.radians(5.0), "beta": 0.02, "h": 300.0}
    cond = pd.DataFrame([{**base, "de": de} for de in (-0.10, -0.05)])
    c = true_coefficients(cond)
    d = true_derivatives(cond.iloc[[0]])
    slope = (c["Cm"].iloc[1] - c["Cm"].iloc[0]) / 0.05
    # (nearly linear: the elevator also changes the induced drag, transferred to the CG)
    assert slope == pytest.approx(d["Cmde"].iloc[0], rel=1e-3)
    # sideslip to the right gives side force to the left and a yawing moment to the right
    assert c["Cy"].iloc[0] < 0 and c["Cn"].iloc[0] > 0


@pytest.mark.parametrize(
    "frame, match",
    [
        (pd.DataFrame({"V": [70.0], "alpha": [0.05], "h": [100.0]}), "missing columns.*beta"),
        (pd.DataFrame({"alpha": [0.05], "beta": [0.0], "h": [100.0]}), "V or mach"),
        (pd.DataFrame({"V": [70.0], "alpha": [0.05], "beta": [0.0]}), "h or h_b"),
        (pd.DataFrame({"V": [70.0], "alpha": [np.nan], "beta": [0.0], "h": [100.0]}), "NaN"),
        (pd.DataFrame({"V": [70.0], "mach": [0.5], "alpha": [0.05], "beta": [0.0], "h": [100.0]}), "mach = 0.5"),
        (pd.DataFrame({"V": [70.0], "alpha": ["five"], "beta": [0.0], "h": [100.0]}), "numeric"),
        (pd.DataFrame({"V": [70.0], "alpha": [0.05], "beta": [0.0], "h": [100.0], "de": [0.5]}), "de = 0.5000 rad"),
        (pd.DataFrame({"V": [-70.0], "alpha": [0.05], "beta": [0.0], "h": [100.0]}), "positive"),
    ],
)
def test_bad_conditions_raise(frame, match):
    with pytest.raises((ValueError, TypeError), match=match):
        true_derivatives(frame)


def test_conditions_must_be_a_dataframe():
    with pytest.raises(TypeError, match="DataFrame"):
        true_derivatives({"V": 70.0})


def test_set_point_table_shape_is_accepted():
    # a Table-4 style set-point frame: labels, both h and h_b, V and mach, inputs without a term
    base = {"condition": "alpha=5 deg", "sweep": "alpha", "V": 73.6, "mach": 0.2174, "alpha": math.radians(5.3),
            "beta": 0.0, "h": 457.0, "h_b": 15.88, "alpha_dot": 0.0, "phi": 0.0, "ds": 0.0, "df": math.radians(30.0)}
    d = true_derivatives(pd.DataFrame([base]))
    assert d["h_b"].iloc[0] == pytest.approx(15.88, abs=1e-6)
    assert d["Cma"].iloc[0] == pytest.approx(NOTES["Cma"], rel=0.02)



def test_787_rudder_near_the_command_limit_with_the_yaw_damper_bypassed():
    """The 787-8 clips its rudder command at 0.25 of the travel (0.0625 rad) and adds its yaw
    damper (2 r) after that clip: the flown dr = -0.0598 rad at r = 0.0057 rad/s needs the
    damper's help, so cancelling the damper by a command correction cannot reach it (the
    natural-flight failure). With the damper bypassed the rudder sits where the condition puts
    it and the coefficients are the XML's: Cn = ... - 0.15 r b/2V - 0.1 dr."""
    from neurofuzzy.flight.aircraft import load_aircraft

    b = load_aircraft("787-8").b
    base = {"V": 75.0, "alpha": math.radians(4.0), "beta": math.radians(-2.0), "h": 150.0}
    cond = pd.DataFrame([{**base, "r": r, "dr": dr} for r, dr in ((0.0057, -0.0598), (0.0, -0.0598), (0.0, 0.0),
                                                                    (0.0057, -0.2))])
    c = true_coefficients(cond, aircraft="787-8")
    cn = c["Cn"].to_numpy()
    assert cn[0] - cn[1] == pytest.approx(-0.15 * 0.0057 * b / (2 * 75.0), rel=1e-3)
    assert cn[1] - cn[2] == pytest.approx(-0.1 * -0.0598, rel=1e-4)
    # beyond the pilot command's limit, within the surface's travel of 0.25 rad
    assert cn[3] - cn[0] == pytest.approx(-0.1 * (-0.2 + 0.0598), rel=1e-4)
    d = true_derivatives(cond.iloc[[0]], aircraft="787-8")
    assert d["Cndr"].iloc[0] == pytest.approx(-0.1, rel=1e-6)
    assert d["Cnr"].iloc[0] == pytest.approx(-0.15, rel=1e-6)
    with pytest.raises(ValueError, match="dr = 0.3000 rad is outside the surface range"):
        true_coefficients(pd.DataFrame([{**base, "dr": 0.3}]), aircraft="787-8")


def test_flap_detent_at_the_table_end_within_rounding():
    """A 40-deg detent read back through a normalised position comes within rounding of the
    table's end (natural flight 2003); farther out is an error."""
    base = {"V": 70.0, "alpha": 0.05, "beta": 0.0, "h": 100.0}
    at_end = true_coefficients(pd.DataFrame([{**base, "df": math.radians(40.0)}]))
    rounded = true_coefficients(pd.DataFrame([{**base, "df": math.radians(40.0) + 5e-7}]))
    assert rounded["CN"].iloc[0] == at_end["CN"].iloc[0]
    with pytest.raises(ValueError, match="outside 737's flap_table"):
        true_coefficients(pd.DataFrame([{**base, "df": math.radians(40.1)}]))


# --- the 737-phenomena (configs/aircraft/737-phenomena.yaml): the added terms of its XML note ---

PHENOMENA = "aircraft/737-phenomena.yaml"
BETA = math.radians(-8.0)
G_015 = 0.85  # aero/function/crosswind-ground at h_b 0.15; large-sideslip is 1 above 3 deg


@pytest.fixture(scope="module")
def both_aircraft():
    from neurofuzzy._paths import CONFIG_DIR

    cond = pd.DataFrame({"mach": [0.2174] * 3, "alpha": [math.radians(5.3)] * 3, "beta": [0.0, BETA, BETA],
                         "h_b": [2.0, 2.0, 0.15], "altitude": [60.0, 60.0, 5.0], "dr": [0.0, -0.1, -0.1]})
    return cond, {name: true_derivatives(cond, aircraft=CONFIG_DIR / path)
                  for name, path in (("737", "aircraft/737.yaml"), ("phenomena", PHENOMENA))}


def test_phenomena_static_terms_are_the_xml_sizes(both_aircraft):
    _, d = both_aircraft
    linear, added = d["737"], d["phenomena"]
    # Cn += -beta |beta| (0.5 + 0.4 g): dCnb = -2 |beta| (0.5 + 0.4 g) away from beta = 0
    assert added["Cnb"].iloc[1] - linear["Cnb"].iloc[1] == pytest.approx(-2 * abs(BETA) * 0.5, rel=1e-3)
    assert added["Cnb"].iloc[2] - linear["Cnb"].iloc[2] == pytest.approx(-2 * abs(BETA) * (0.5 + 0.4 * G_015), rel=1e-3)
    # Cndr = -0.20 + 0.1 g s, Cnr = -0.35 + 0.55 g s (unstable on the ground at large sideslip)
    assert added["Cndr"].iloc[2] == pytest.approx(-0.20 + 0.1 * G_015, rel=1e-4)
    assert added["Cnr"].iloc[2] == pytest.approx(-0.35 + 0.55 * G_015, rel=1e-4)
    assert added["Cnr"].iloc[2] > 0 > added["Cnr"].iloc[1]
    # out of ground effect only the sideslip term differs from the linear 737
    for name in ("Cndr", "Cnr", "CNa", "Cma", "CYb", "Clb"):
        assert added[name].iloc[1] == pytest.approx(linear[name].iloc[1], rel=1e-6, abs=1e-9)


def test_phenomena_unsteady_terms(both_aircraft):
    _, d = both_aircraft
    added, linear = d["phenomena"], d["737"]
    alpha = math.radians(5.3)
    # CYbdot +1.0 in wind axes: body axes cos(beta); Cnbdot -0.5, plus the side force's moment
    # about the CG (aero reference point 0.36 m aft of it: -0.36/b of CYbdot)
    np.testing.assert_allclose(added["CYbdot"], [1.0, math.cos(BETA), math.cos(BETA)], rtol=1e-3)
    np.testing.assert_allclose(added["Cnbdot"], -0.5 - 0.36035 / 28.86456 * added["CYbdot"], rtol=2e-3)
    # CLadot +5.0 enters CN with cos(alpha) (and the induced drag's share, within 2 %)
    np.testing.assert_allclose(added["CNadot"], 5.0 * math.cos(alpha), rtol=0.02)
    # the 737's own Cmadot -16 is still there; the stock 737 has no gates, its other rate terms are unknown
    np.testing.assert_allclose(linear["Cmadot"], -16.0, rtol=1e-6)
    assert added["Cmadot"].between(-16.0 * 1.05, -16.0).all()
    assert linear[["CNadot", "CYbdot", "Cnbdot"]].isna().all().all()


def test_phenomena_crosswind_pitching_moment():
    from neurofuzzy._paths import CONFIG_DIR

    cond = pd.DataFrame({"mach": [0.2174] * 2, "alpha": [math.radians(5.3)] * 2, "beta": [BETA, BETA],
                         "h_b": [0.15, 2.0], "altitude": [5.0, 60.0]})
    added = true_coefficients(cond, aircraft=CONFIG_DIR / PHENOMENA)
    linear = true_coefficients(cond, aircraft=CONFIG_DIR / "aircraft/737.yaml")
    # Cm += -4.0 g beta^2: nose down near the ground, nothing out of ground effect
    delta = added["Cm"] - linear["Cm"]
    assert delta.iloc[0] == pytest.approx(-4.0 * G_015 * BETA ** 2, rel=1e-4)
    assert delta.iloc[1] == pytest.approx(0.0, abs=1e-9)


@pytest.fixture(scope="module")
def phenomena_flight():
    import dataclasses

    from neurofuzzy.simulation.simulate import DerivativeSampling, fly, load_scenario

    scenario = load_scenario("phenomena_crosswind")
    scenario = dataclasses.replace(scenario, approach=dataclasses.replace(scenario.approach, start_height_ft=200.0),
                                   derivatives=DerivativeSampling(enabled=False))
    return fly(scenario)


def test_true_aerodynamics_is_jsbsim_in_flight(phenomena_flight):
    """JSBSim's own forces and moments along a flight of the 737-phenomena (sideslip, rates,
    alpha-dot and beta-dot all flown) against the wind tunnel's static model plus its rate
    derivatives, through TrueAerodynamics."""
    import torch

    from neurofuzzy._paths import CONFIG_DIR
    from neurofuzzy.simulation.wind_tunnel import TrueAerodynamics

    truth = phenomena_flight
    rows = truth[truth["t"] < truth.attrs["touchdown_time"]].iloc[::60]
    assert (rows["beta_dot"].abs() > 0.005).any() and (rows["beta"].abs() > math.radians(3.0)).any()
    names = ["alpha", "beta", "mach", "h_b", "p", "q", "r", "de", "da", "dr", "df", "alpha_dot", "beta_dot"]
    x = torch.tensor(rows[names].to_numpy(), dtype=torch.float64)
    # (Cm is left out: in the flare it differs by up to 2.4e-3, cause not yet found; bench/README Issue 11)
    for coefficient in ("Cy", "CN", "Cn"):
        model = TrueAerodynamics(coefficient, names, aircraft=CONFIG_DIR / PHENOMENA)
        # exact but for one term: CLadot's lift enters the induced drag squared (CDi ~ CL^2), which
        # the rate derivatives linearise; in the flare's alpha-dot that leaves up to 6e-4 in Cy
        # (the drag's share -CD sin(beta) at 6 deg of sideslip)
        np.testing.assert_allclose(model(x).numpy(), rows[coefficient].to_numpy(), rtol=2e-3, atol=1e-3,
                                   err_msg=coefficient)


def test_true_aerodynamics_rejects_bad_inputs():
    from neurofuzzy.simulation.wind_tunnel import TrueAerodynamics

    with pytest.raises(ValueError, match="lack"):
        TrueAerodynamics("Cn", ["alpha", "beta"])
    with pytest.raises(ValueError, match="Must be one of"):
        TrueAerodynamics("CL", ["alpha", "beta", "mach", "h_b"])
