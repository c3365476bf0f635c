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
