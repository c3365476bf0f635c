"""Derivatives of analytic models with known derivatives: central differences, autograd, tables, bands."""

import math

import numpy as np
import pandas as pd
import pytest
import torch

from neurofuzzy.analysis.derivatives import (
    DERIVATIVES,
    TABLE4_COLUMNS,
    SetPointConfig,
    autograd_gradient,
    central_difference,
    common_envelope,
    derivative,
    derivative_spec,
    derivatives_along_path,
    excitation,
    identifiability,
    local_slope,
    local_slope_difference,
    reference_lengths,
    set_point_conditions,
    set_point_table,
    set_point_truth,
)
from neurofuzzy.analysis.ensemble import (
    BandConfig,
    IdentifiabilityConfig,
    ModelEnsemble,
    block_bootstrap,
    identifiable,
    refit_ensemble,
)
from neurofuzzy.errors import EnvelopeWarning

from _analytic import Analytic as _Analytic

DEG = math.pi / 180
B_SPAN, CBAR, V0 = 34.3, 3.41, 70.0


def Analytic(names, fn, envelope=None):
    return _Analytic(names, fn, envelope, half_width=1.0)


# Cm = Cm0 + Cma a + Cmde de + Cmq q cbar/2V + Cmadot adot cbar/2V + 3 a^2 (so Cma(a) = Cma + 6 a)
CM0, CMA, CMDE, CMQ, CMADOT = 0.05, -1.2, -1.1, -20.0, -6.0


def cm_model():
    def fn(c):
        return (CM0 + CMA * c["alpha"] + CMDE * c["de"] + CMQ * c["q"] * CBAR / (2 * V0)
                + CMADOT * c["alpha_dot"] * CBAR / (2 * V0) + 3.0 * c["alpha"] ** 2)
    return Analytic(["alpha", "alpha_dot", "q", "de", "mach"], fn)


CNB, CNR = 0.12, -0.25


def cn_model():
    def fn(c):
        return CNB * c["beta"] + CNR * c["r"] * B_SPAN / (2 * V0) - 0.1 * c["dr"] + 0.0 * c["p"]
    return Analytic(["beta", "r", "dr", "p"], fn)


def conditions(n=5):
    rng = np.random.default_rng(0)
    return pd.DataFrame({
        "t": np.arange(n, dtype=float), "alpha": rng.uniform(-0.05, 0.15, n), "alpha_dot": rng.normal(0, 0.02, n),
        "q": rng.normal(0, 0.02, n), "de": rng.uniform(-0.1, 0.1, n), "mach": 0.2, "beta": rng.uniform(-0.1, 0.1, n),
        "r": rng.normal(0, 0.02, n), "dr": rng.normal(0, 0.02, n), "p": 0.0, "V": V0,
    })


def test_registry_names():
    for name in ("CNa", "Cma", "Cmde", "Cmq", "CYb", "Cnb", "Cnr", "Cndr", "Clb", "Clp"):
        assert name in DERIVATIVES
    assert derivative_spec("Cmq").input == "q" and derivative_spec("Cmq").reference == "cbar"
    assert derivative_spec("Cnr").coefficient == "Cn" and derivative_spec("Cnr").reference == "b"
    assert derivative_spec("CYb").coefficient == "Cy"
    with pytest.raises(ValueError, match='Unknown derivative "Cmzz"'):
        derivative_spec("Cmzz")


def test_central_difference_of_quadratic_is_exact_tangent():
    frame = conditions()
    got = central_difference(cm_model(), frame, "alpha")
    # central difference of a quadratic is exact: d/da (Cma a + 3 a^2) = Cma + 6 a
    np.testing.assert_allclose(got, CMA + 6.0 * frame["alpha"], rtol=0, atol=1e-10)


def test_central_difference_custom_delta_and_bad_delta():
    frame = conditions()
    got = central_difference(cm_model(), frame, "de", delta=0.3)
    np.testing.assert_allclose(got, CMDE, atol=1e-12)
    with pytest.raises(ValueError, match="delta for input 'de'"):
        central_difference(cm_model(), frame, "de", delta=-1.0)


def test_autograd_matches_analytic_gradient():
    frame = conditions()
    grad = autograd_gradient(cm_model(), frame)
    assert list(grad.columns) == cm_model().input_names
    np.testing.assert_allclose(grad["alpha"], CMA + 6.0 * frame["alpha"], atol=1e-12)
    np.testing.assert_allclose(grad["q"], CMQ * CBAR / (2 * V0), atol=1e-12)
    np.testing.assert_allclose(grad["mach"], 0.0, atol=1e-12)


@pytest.mark.parametrize("method", ["central", "autograd"])
def test_rate_derivatives_are_non_dimensional(method):
    frame = conditions()
    cmq = derivative(cm_model(), frame, "Cmq", method=method, b=B_SPAN, cbar=CBAR)
    np.testing.assert_allclose(cmq["estimate"], CMQ, rtol=1e-9)
    assert cmq["lower"].isna().all()
    cmadot = derivative(cm_model(), frame, "Cmadot", method=method, b=B_SPAN, cbar=CBAR)
    np.testing.assert_allclose(cmadot["estimate"], CMADOT, rtol=1e-9)
    cnr = derivative(cn_model(), frame, "Cnr", method=method, b=B_SPAN, cbar=CBAR)
    np.testing.assert_allclose(cnr["estimate"], CNR, rtol=1e-9)


def test_rate_derivative_needs_lengths_and_airspeed():
    frame = conditions()
    with pytest.raises(ValueError, match="pass aircraft= or b= and cbar="):
        derivative(cm_model(), frame, "Cmq")
    with pytest.raises(ValueError, match="airspeed column 'V'"):
        derivative(cm_model(), frame.drop(columns="V"), "Cmq", b=B_SPAN, cbar=CBAR)


def test_missing_input_and_missing_column_are_named():
    frame = conditions()
    with pytest.raises(ValueError, match="no input 'h_b'"):
        central_difference(cm_model(), frame, "h_b")
    with pytest.raises(ValueError, match=r"lack the model input column\(s\) \['de'\]"):
        central_difference(cm_model(), frame.drop(columns="de"), "alpha")
    with pytest.raises(ValueError, match="non-finite"):
        central_difference(cm_model(), frame.assign(mach=np.nan), "alpha")


def test_reference_lengths_from_aircraft_like():
    class Plane:
        b, cbar = 30.0, 4.0

    assert reference_lengths(Plane()).b == 30.0
    assert reference_lengths(Plane(), cbar=2.0).cbar == 2.0
    with pytest.raises(ValueError, match="pass an Aircraft"):
        reference_lengths(None, b=3.0)


def test_along_path_time_histories():
    frame = conditions(7)
    out = derivatives_along_path({"Cm": cm_model(), "Cn": cn_model()}, frame, ["Cma", "Cmde", "Cnr", "Cndr"],
                                 b=B_SPAN, cbar=CBAR)
    assert list(out.columns) == ["t", "Cma", "Cmde", "Cnr", "Cndr"]
    np.testing.assert_allclose(out["Cma"], CMA + 6 * frame["alpha"], atol=1e-10)
    np.testing.assert_allclose(out["Cndr"], -0.1, atol=1e-12)
    with pytest.raises(ValueError, match="needs a model of 'CN'"):
        derivatives_along_path({"Cm": cm_model()}, frame, ["CNa"])


def flight():
    n = 40
    return pd.DataFrame({
        "t": np.arange(n) * 0.25, "alpha": np.linspace(0.02, 0.08, n), "beta": 0.01,
        "alpha_dot": np.linspace(-0.3, 0.3, n), "q": np.linspace(0.1, -0.1, n), "r": np.linspace(-0.2, 0.2, n),
        "p": np.linspace(0.1, -0.1, n), "de": np.linspace(-0.1, 0.0, n), "dr": 0.02, "mach": 0.2, "V": V0,
        "phi": np.linspace(-0.05, 0.05, n), "hdot": np.linspace(-4.0, -1.0, n),
        "airborne": np.r_[np.ones(n - 4, bool), np.zeros(4, bool)],
    })


def test_set_point_conditions_follow_table4_rules():
    fl = flight()
    sp = set_point_conditions(fl, overrides={"dr": 0.0})
    assert list(sp["condition"]) == ["alpha=0 deg", "alpha=5 deg", "alpha=10 deg",
                                     "beta=0 deg", "beta=-5 deg", "beta=-10 deg"]
    air = fl[fl["airborne"]]
    np.testing.assert_allclose(sp["alpha"][:3], np.array([0, 5, 10]) * DEG)
    np.testing.assert_allclose(sp["beta"][3:], np.array([0, -5, -10]) * DEG)
    # the flight never flew zero sideslip (beta 0.01 rad throughout): the alpha sweep takes the
    # flown value nearest to zero; where it crosses zero, zero
    np.testing.assert_allclose(sp["beta"][:3], 0.01)
    crossing = set_point_conditions(fl.assign(beta=np.linspace(-0.02, 0.03, len(fl))))
    np.testing.assert_allclose(crossing["beta"][:3], 0.0)
    np.testing.assert_allclose(sp["alpha"][3:], air["alpha"].mean())
    np.testing.assert_allclose(sp["de"], air["de"].mean())  # controls at their flight (airborne) mean
    for name in ("alpha_dot", "q", "r", "p", "phi", "dr"):
        np.testing.assert_allclose(sp[name], 0.0)
    # an approach never flies hdot = 0: the set point takes the flown value nearest to zero
    np.testing.assert_allclose(sp["hdot"], air["hdot"].max())
    with pytest.raises(ValueError, match="override 'zz'"):
        set_point_conditions(fl, overrides={"zz": 1.0})


def test_flown_set_points_are_the_quantiles_of_the_flown_angles():
    """alpha uniform over 2..6 deg and beta over -3..+1 deg: the 10/50/90 % quantiles are
    2.4/4/5.6 and -2.6/-1/+0.6 deg; the paper's grid ignores the flight."""
    n = 401
    fl = pd.DataFrame({"alpha": np.linspace(2.0, 6.0, n) * DEG, "beta": np.linspace(-3.0, 1.0, n) * DEG})
    alpha, beta = SetPointConfig().angles(fl)
    np.testing.assert_allclose(alpha, (2.4, 4.0, 5.6))
    np.testing.assert_allclose(beta, (-2.6, -1.0, 0.6))
    assert SetPointConfig(grid="paper").angles(fl) == ((0.0, 5.0, 10.0), (0.0, -5.0, -10.0))
    # a flight that held one angle: its quantiles round to one set point, given once
    steady = fl.assign(beta=0.5 * DEG)
    assert SetPointConfig().angles(steady)[1] == (0.5,)
    conditions = set_point_conditions(fl, alpha_deg=alpha, beta_deg=beta)
    assert list(conditions["condition"]) == ["alpha=2.4 deg", "alpha=4 deg", "alpha=5.6 deg",
                                             "beta=-2.6 deg", "beta=-1 deg", "beta=0.6 deg"]
    pd.testing.assert_frame_equal(SetPointConfig().conditions(fl), conditions)


@pytest.mark.parametrize("bad, match", [
    ({"quantiles": (0.1, 1.5)}, "quantiles"), ({"quantiles": ()}, "quantiles"),
    ({"resolution_deg": 0.0}, "resolution_deg"), ({"alpha_deg": (5.0, math.nan)}, "alpha_deg"),
])
def test_set_point_config_rejects_bad_values(bad, match):
    with pytest.raises(ValueError, match=match):
        SetPointConfig(**bad)


def test_flown_set_points_need_finite_angles():
    fl = pd.DataFrame({"alpha": [0.05, np.nan, 0.06], "beta": [0.0, 0.0, 0.0]})
    with pytest.raises(ValueError, match="finite 'alpha'.*1 not finite"):
        SetPointConfig().angles(fl)


def test_a_set_point_held_near_zero_lies_inside_every_models_envelope():
    """Models fitted on a training split of the rows have a narrower envelope than the flight:
    the set point's value nearest to zero is taken inside all of them, not at the flight's edge."""

    class Fitted:
        def __init__(self, **envelope):
            self.envelope = envelope

    fl = flight()
    air = fl[fl["airborne"]]
    models = [Fitted(hdot=(-3.5, -1.6), q=(-0.1, 0.1)), Fitted(hdot=(-3.9, -1.8))]
    assert common_envelope(models) == {"hdot": (-3.5, -1.8), "q": (-0.1, 0.1)}
    sp = set_point_conditions(fl, envelope=common_envelope(models))
    np.testing.assert_allclose(sp["hdot"], -1.8)  # the flight's own nearest value is air["hdot"].max()
    assert air["hdot"].max() > -1.8
    np.testing.assert_allclose(sp["q"], 0.0)  # zero inside: unchanged
    with pytest.raises(ValueError, match=r"do not overlap in \['hdot'\]"):
        common_envelope([Fitted(hdot=(-3.0, -2.0)), Fitted(hdot=(-1.5, -1.0))])


def test_set_point_table_long_format_with_truth():
    sp = set_point_conditions(flight())
    models = {"FLM": {"Cm": cm_model(), "Cn": cn_model()}, "FFNN": {"Cm": cm_model(), "Cn": cn_model()}}
    truth = pd.DataFrame({"derivative": ["Cma"] * 3, "condition": ["alpha=0 deg", "alpha=5 deg", "alpha=10 deg"],
                          "truth": [-1.2, -1.0, -0.8]})
    table = set_point_table(models, sp, ["Cma", "Cnb"], b=B_SPAN, cbar=CBAR, truth=truth)
    assert tuple(table.columns) == TABLE4_COLUMNS
    assert len(table) == 2 * 2 * 3
    flm = table[(table.model == "FLM") & (table.derivative == "Cma")]
    np.testing.assert_allclose(flm["estimate"], CMA + 6 * np.array([0, 5, 10]) * DEG, atol=1e-10)
    np.testing.assert_allclose(flm["truth"], [-1.2, -1.0, -0.8])
    assert table[table.derivative == "Cnb"]["truth"].isna().all()
    assert set(table[table.derivative == "Cnb"]["condition"]) == {"beta=0 deg", "beta=-5 deg", "beta=-10 deg"}
    with pytest.raises(ValueError, match="truth lacks"):
        set_point_table(models, sp, ["Cma"], truth=truth.drop(columns="truth"))


def test_set_point_truth_long_form_on_the_matching_sweep():
    sp = set_point_conditions(flight())
    true = pd.DataFrame({"Cma": np.arange(6.0), "Cnb": 10 + np.arange(6.0), "CLa": 0.0})  # CLa: not ours
    truth = set_point_truth(sp, true)
    assert list(truth.columns) == ["derivative", "condition", "truth"]
    assert truth[truth.derivative == "Cma"]["truth"].tolist() == [0.0, 1.0, 2.0]
    assert truth[truth.derivative == "Cnb"]["condition"].tolist() == ["beta=0 deg", "beta=-5 deg", "beta=-10 deg"]
    assert truth[truth.derivative == "Cnb"]["truth"].tolist() == [13.0, 14.0, 15.0]
    assert "CLa" not in set(truth.derivative)
    with pytest.raises(ValueError, match="5 truth rows for 6"):
        set_point_truth(sp, true.iloc[:5])


def linear_module():
    return torch.nn.Linear(1, 1, bias=True, dtype=torch.float64)


class Wrapped:
    """A loaded-model stand-in: .module, input_names, envelope, __call__."""

    def __init__(self, module, envelope):
        self.module = module
        self.input_names = ["alpha"]
        self.envelope = envelope

    def __call__(self, x):
        return self.module(x).reshape(-1)


def _least_squares(module, x, y):
    design = torch.cat([x, torch.ones_like(x[:, :1])], dim=1)  # (N, 2)
    solution = torch.linalg.lstsq(design, y[:, None]).solution[:, 0]
    with torch.no_grad():
        module.weight.copy_(solution[:1][None, :])
        module.bias.copy_(solution[1:])


def test_block_bootstrap_is_contiguous_and_reproducible():
    a = block_bootstrap(100, n_replicates=3, block_length=10, seed=1)
    b = block_bootstrap(100, n_replicates=3, block_length=10, seed=1)
    assert all(np.array_equal(u, v) for u, v in zip(a, b))
    for index in a:
        assert index.shape == (100,) and index.min() >= 0 and index.max() < 100
        assert np.all(np.diff(index.reshape(10, 10), axis=1) == 1)
    with pytest.raises(ValueError, match="block_length 200 exceeds n_rows 100"):
        block_bootstrap(100, n_replicates=1, block_length=200)


def test_ensemble_band_matches_the_standard_error_and_shrinks_with_noise():
    rng = np.random.default_rng(3)
    x = torch.as_tensor(np.linspace(-0.1, 0.2, 400)[:, None])
    bands = []
    for noise in (0.05, 0.005):
        y = torch.as_tensor(2.0 * x[:, 0].numpy() + rng.normal(0, noise, 400))
        central = Wrapped(linear_module(), {"alpha": (-0.1, 0.2)})
        _least_squares(central.module, x, y)
        ensemble = refit_ensemble(central, x, y, _least_squares, n_members=30, block_length=20, seed=0)
        d = derivative(ensemble, {"alpha": [0.05]}, "CNa")
        width = d["upper"][0] - d["lower"][0]
        assert d["lower"][0] <= d["estimate"][0] <= d["upper"][0]
        # a 5-95 % band spans about 2 x 1.645 standard errors of the slope, noise / (sqrt(N) std(x))
        standard_error = noise / (math.sqrt(400) * float(x[:, 0].std()))
        assert 0.5 < width / (2 * 1.645 * standard_error) < 2.0
        assert abs(d["estimate"][0] - 2.0) < 4 * standard_error
        bands.append(d["upper"][0] - d["lower"][0])
        assert d["estimate"][0] == pytest.approx(float(central.module.weight.detach()), abs=1e-9)
    assert bands[1] < bands[0] / 3


def test_band_config_sigma_and_errors():
    samples = np.array([[1.0, 0.0], [3.0, 0.0]])
    lower, upper = BandConfig(kind="sigma", n_sigma=1.0).interval(samples)
    np.testing.assert_allclose(lower, [2 - math.sqrt(2), 0.0])
    np.testing.assert_allclose(upper, [2 + math.sqrt(2), 0.0])
    with pytest.raises(ValueError, match='invalid kind "box"'):
        BandConfig(kind="box")
    with pytest.raises(ValueError, match="at least 2 members"):
        ModelEnsemble([cm_model()])


def test_identifiability_rule_and_table():
    flag, reason = identifiable([1.0, 1.0, 1.0, 1.0], [0.9, 0.0, 0.9, np.nan], [1.1, 2.0, 1.1, np.nan],
                                [10.0, 10.0, 1.0, 10.0], IdentifiabilityConfig(0.5, 3.0))
    assert flag.tolist() == [True, False, False, False]
    assert reason.tolist() == ["identified", "band too wide", "input not excited", "no ensemble"]
    narrow = Analytic(["alpha", "alpha_dot", "q", "de", "mach"], cm_model().fn,
                      {"alpha": (0.0, 0.2), "alpha_dot": (-0.1, 0.1), "q": (-0.01, 0.01),
                       "de": (-0.1, 0.1), "mach": (0.1, 0.3)})
    assert excitation(narrow, "q") == pytest.approx(0.02 / DEG)
    members = [narrow, narrow]
    ensemble = ModelEnsemble(members)
    sp = set_point_conditions(flight())
    models = {"FLM": {"Cm": ensemble}}
    table = set_point_table(models, sp, ["Cma", "Cmq"], b=B_SPAN, cbar=CBAR)
    out = identifiability(table, models)
    assert out.loc[out.derivative == "Cma", "identifiable"].all()
    assert (out.loc[out.derivative == "Cmq", "reason"] == "input not excited").all()
    assert (out["outside"] == "").all()
    assert out["support"].isna().all()
    # training rows cover alpha 0-6 deg only: the 10 deg set point has no support there
    rng = np.random.default_rng(0)
    training = pd.DataFrame({"alpha": np.linspace(0.0, 6.0, 200) * DEG, "q": 0.0,
                             "alpha_dot": rng.normal(0.0, 0.02, 200), "de": rng.normal(0.0, 0.05, 200),
                             "mach": rng.uniform(0.2, 0.22, 200)})
    training["Cm"] = narrow.fn(training)  # the model's own coefficient: the local fit agrees with it
    out = identifiability(table, models, conditions=sp, training=training, b=B_SPAN, cbar=CBAR)
    cma = out[out.derivative == "Cma"]
    assert cma["reason"].tolist() == ["identified", "identified", "sparse data"]
    # independent inputs: alpha's variance inflation near 0 and 5 deg is about 1 (not inflated)
    assert cma["variance_inflation"].iloc[:2].between(1.0, 1.3).all()
    assert cma["support"].iloc[1] == float(np.sum(np.abs(training["alpha"] - 5 * DEG) <= 2 * DEG))
    # the local fit of the rows within 1 deg of 5 deg: the quadratic's tangent slope there
    assert cma["local_slope"].iloc[1] == pytest.approx(CMA + 6.0 * 5 * DEG, rel=5e-3)
    with pytest.raises(ValueError, match="need the set-point conditions"):
        identifiability(table, models, training=training)
    # a narrower alpha envelope: the 10 deg set point is extrapolated, and the table warns
    narrower = Analytic(narrow.input_names, narrow.fn, {**narrow.envelope, "alpha": (0.0, 0.1)})
    models = {"FLM": {"Cm": ModelEnsemble([narrower, narrower])}}
    with pytest.warns(EnvelopeWarning, match=r"FLM Cm, alpha sweep.*\['alpha'\]"):
        table = set_point_table(models, sp, ["Cma"], b=B_SPAN, cbar=CBAR)
    out = identifiability(table, models, conditions=sp)
    assert out["reason"].tolist() == ["identified", "identified", "extrapolated"]
    assert out["outside"].tolist() == ["", "", "alpha"]


def test_confounded_inputs_are_not_identified():
    """A natural flight's elevator follows alpha (no doublets): the variance inflation of the
    perturbed input near the set point, 1 / (1 - rho^2) with one other varying input, flags it."""
    flag, reason = identifiable([1.0, 1.0], [0.9, 0.9], [1.1, 1.1], 10.0,
                                IdentifiabilityConfig(0.5, 3.0, max_variance_inflation=5.0),
                                variance_inflation=[2.0, 50.0])
    assert reason.tolist() == ["identified", "inputs confounded"]
    model = Analytic(["alpha", "alpha_dot", "q", "de", "mach"], lambda c: -1.0 * c["alpha"] - 1.1 * c["de"],
                     {"alpha": (0.0, 0.2), "alpha_dot": (-0.1, 0.1), "q": (-0.01, 0.01), "de": (-0.1, 0.1),
                      "mach": (0.1, 0.3)})
    models = {"FLM": {"Cm": ModelEnsemble([model, model])}}
    sp = set_point_conditions(flight())
    table = set_point_table(models, sp, ["Cma", "Cmde"], b=B_SPAN, cbar=CBAR)
    rng = np.random.default_rng(1)
    alpha = np.linspace(0.0, 12.0, 2000) * DEG
    de = -0.5 * alpha + rng.normal(0.0, 0.1 * DEG, alpha.size)  # the elevator tracks alpha
    training = pd.DataFrame({"alpha": alpha, "de": de, "q": 0.0, "alpha_dot": 0.0, "mach": 0.21})
    training["Cm"] = model.fn(training)
    config = IdentifiabilityConfig(0.5, 3.0, max_variance_inflation=10.0)
    out = identifiability(table, models, conditions=sp, training=training, config=config)
    near = np.abs(alpha - 5 * DEG) <= 2 * DEG  # the rows within 2 steps (1 deg) of alpha = 5 deg
    rho = np.corrcoef(alpha[near], de[near])[0, 1]
    at5 = out[out.condition == out.condition.iloc[1]].set_index("derivative")
    assert at5.loc["Cma", "variance_inflation"] == pytest.approx(1.0 / (1.0 - rho ** 2), rel=1e-9)
    assert at5.loc["Cmde", "variance_inflation"] == pytest.approx(1.0 / (1.0 - rho ** 2), rel=1e-9)
    assert (at5["reason"] == "inputs confounded").all()
    # the same rows with an independent elevator: identified
    training["de"] = rng.normal(0.0, 2.0 * DEG, alpha.size)
    training["Cm"] = model.fn(training)
    out = identifiability(table, models, conditions=sp, training=training, config=config)
    assert (out[out.condition == out.condition.iloc[1]]["reason"] == "identified").all()
    with pytest.raises(ValueError, match="no column"):
        identifiability(table, models, conditions=sp, training=training.drop(columns="mach"), config=config)


def test_local_slope_is_the_least_squares_slope_near_the_set_point():
    """Cm = 0.1 - 1.2 alpha - 1.1 de - 20 q cbar/2V, noise-free, with the elevator and q moving:
    the local fit gives Cma and Cmde exactly, and Cmq per q cbar/2V (the fit's per-rad/s slope
    times 2V/cbar); too few rows, or an input that does not move near the set point, give NaN."""
    rng = np.random.default_rng(3)
    n = 400
    rows = pd.DataFrame({"alpha": rng.uniform(0.0, 10.0, n) * DEG, "de": rng.normal(0.0, 2.0, n) * DEG,
                         "q": rng.normal(0.0, 1.0, n) * DEG, "mach": 0.2})
    rows["Cm"] = 0.1 - 1.2 * rows["alpha"] - 1.1 * rows["de"] - 20.0 * rows["q"] * CBAR / (2 * V0)
    point = {"alpha": 5 * DEG, "de": 0.0, "q": 0.0, "mach": 0.2, "V": V0}
    inputs = ["alpha", "de", "q", "mach"]
    lengths = reference_lengths(b=B_SPAN, cbar=CBAR)
    assert local_slope(rows, point, inputs, "Cma", "alpha") == pytest.approx(-1.2, rel=1e-9)
    assert local_slope(rows, point, inputs, "Cmde", "alpha") == pytest.approx(-1.1, rel=1e-9)
    assert local_slope(rows, point, inputs, "Cmq", "alpha", lengths=lengths) == pytest.approx(-20.0, rel=1e-9)
    with pytest.raises(ValueError, match="pass lengths"):
        local_slope(rows, point, inputs, "Cmq", "alpha")
    # no rows within one step (1 deg) of alpha = 20 deg; the elevator fixed near 5 deg
    assert math.isnan(local_slope(rows, {**point, "alpha": 20 * DEG}, inputs, "Cma", "alpha"))
    still = rows.assign(de=np.where(np.abs(rows["alpha"] - 5 * DEG) <= DEG, 0.01, rows["de"]))
    assert math.isnan(local_slope(still, point, inputs, "Cmde", "alpha"))
    with pytest.raises(ValueError, match=r"no column\(s\) \['Cm'\]"):
        local_slope(rows.drop(columns="Cm"), point, inputs, "Cma", "alpha")
    np.testing.assert_allclose(local_slope_difference([4.0, 4.0, -2.0], [4.4, np.nan, -1.0]), [0.1, math.inf, 0.5])


def test_a_model_linear_across_a_kink_fails_the_local_slope_check():
    """The data have CN with slope 5.8 below alpha = 2.3 deg and 3.25 above (the 787-8's lift
    table); a model linear across the flown 0-5 deg gives a slope between: the local fit within
    one step (1 deg) of the set point reads the data's own slope there (5.8 at 0.5 deg, 3.25 at
    4 deg), the model is more than 6 % off both and is "local fit disagrees"; the same data with
    one slope (4.4) pass."""
    alpha = np.linspace(0.0, 5.0, 1001) * DEG
    kink = 2.3 * DEG

    def rows_of(cn):
        return pd.DataFrame({"alpha": alpha, "q": 0.0, "mach": 0.2, "CN": cn})

    kinked = rows_of(0.2 + 5.8 * np.minimum(alpha, kink) + 3.25 * np.maximum(alpha - kink, 0.0))
    slope = np.polyfit(alpha, kinked["CN"], 1)[0]  # the straight line through all the rows
    model = Analytic(["alpha", "q", "mach"], lambda c: 0.2 + slope * c["alpha"],
                     {"alpha": (0.0, 5 * DEG), "q": (-0.01, 0.01), "mach": (0.1, 0.3)})
    models = {"FLM": {"CN": ModelEnsemble([model, model])}}
    sp = set_point_conditions(kinked.assign(beta=0.0), alpha_deg=(0.5, 4.0), beta_deg=())
    table = set_point_table(models, sp, ["CNa"])
    out = identifiability(table, models, conditions=sp, training=kinked).set_index("condition")
    np.testing.assert_allclose(out["local_slope"], [5.8, 3.25], rtol=1e-9)
    np.testing.assert_allclose(out["local_slope_difference"], [abs(slope - 5.8) / slope, abs(slope - 3.25) / slope],
                               rtol=1e-9)
    assert 3.25 < slope < 5.8 and (out["local_slope_difference"] > 0.06).all()
    assert (out["reason"] == "local fit disagrees").all() and not out["identifiable"].any()
    # the check off (inf) leaves them identified; one slope in the data passes it
    off = identifiability(table, models, conditions=sp, training=kinked,
                          config=IdentifiabilityConfig(max_local_slope_difference=math.inf))
    assert off["identifiable"].all()
    straight = rows_of(0.2 + slope * alpha)
    assert identifiability(table, models, conditions=sp, training=straight)["identifiable"].all()


def test_the_local_slope_check_in_the_rule_and_its_config():
    flag, reason = identifiable([1.0, 1.0, 1.0], [0.9, 0.9, 0.9], [1.1, 1.1, 1.1], 10.0,
                                IdentifiabilityConfig(max_local_slope_difference=0.06),
                                reconstruction_change=[0.0, 0.0, 0.5], local_slope_difference=[0.05, 0.07, 0.07])
    assert reason.tolist() == ["identified", "local fit disagrees", "reconstruction-sensitive"]
    for key in ("max_local_slope_difference", "local_slope_steps"):
        with pytest.raises(ValueError, match=key):
            IdentifiabilityConfig(**{key: 0.0})


def test_models_that_disagree_are_not_identified():
    flag, reason = identifiable([1.0, 1.0, 1.0], [0.9, 0.9, 0.0], [1.1, 1.1, 2.0], 10.0,
                                IdentifiabilityConfig(0.5, 3.0, max_model_disagreement=0.1),
                                disagreement=[0.05, 0.2, 0.2])
    assert reason.tolist() == ["identified", "models disagree", "band too wide"]
    # two kinds of model of Cm: alpha slopes -1.0 and -1.3 (26 % apart), the same elevator slope
    def cm(cma):
        return Analytic(["alpha", "alpha_dot", "q", "de", "mach"], lambda c: cma * c["alpha"] - 1.1 * c["de"])

    models = {"FLM": {"Cm": ModelEnsemble([cm(-1.0)] * 2)}, "FFNN": {"Cm": ModelEnsemble([cm(-1.3)] * 2)}}
    sp = set_point_conditions(flight())
    out = identifiability(set_point_table(models, sp, ["Cma", "Cmde"], b=B_SPAN, cbar=CBAR), models)
    cma, cmde = out[out.derivative == "Cma"], out[out.derivative == "Cmde"]
    np.testing.assert_allclose(cma["disagreement"], 0.3 / 1.15, rtol=1e-6)
    assert (cma["reason"] == "models disagree").all()
    np.testing.assert_allclose(cmde["disagreement"], 0.0, atol=1e-9)
    assert cmde["identifiable"].all()
    # one kind alone: no cross-check
    flm = {"FLM": models["FLM"]}
    alone = identifiability(set_point_table(flm, sp, ["Cma"], b=B_SPAN, cbar=CBAR), flm)
    assert alone["disagreement"].isna().all() and alone["identifiable"].all()


def test_end_to_end_fitted_flm_saved_and_loaded(tmp_path):
    """An FLM fitted by least squares on data of known derivatives, exported and loaded, then analysed."""
    from neurofuzzy.analysis.ensemble import bootstrap_flm
    from neurofuzzy.export import load_model, save_model
    from neurofuzzy.flm import FuzzyLogicModel
    from neurofuzzy.least_squares import fit_least_squares

    rng = np.random.default_rng(7)
    n = 1500
    t = np.arange(n) * 0.25
    data = pd.DataFrame({
        "t": t, "alpha": (5 + 6 * np.sin(0.05 * t) + rng.normal(0, 0.5, n)) * DEG,
        "de": (-3 + 5 * np.sin(0.11 * t + 1)) * DEG, "q": (2.5 * np.sin(0.3 * t)) * DEG,
        "alpha_dot": 0.02 * DEG * np.sin(0.7 * t), "V": V0,
    })
    # Cm = 0.1 - 1.2 alpha + 3 alpha^2 - 1.1 de - 20 q cbar/2V (no alpha_dot effect)
    cm = (0.1 - 1.2 * data.alpha + 3 * data.alpha ** 2 - 1.1 * data.de - 20 * data.q * CBAR / (2 * V0)
          + rng.normal(0, 0.002, n))
    names = ["alpha", "de", "q", "alpha_dot"]
    x = torch.as_tensor(data[names].to_numpy().copy())
    y = torch.as_tensor(cm.to_numpy().copy())
    flm = FuzzyLogicModel(4, [3, 1, 1, 1], x_min=x.min(0).values, x_max=x.max(0).values, input_names=names)
    fit_least_squares(flm, x, y)
    loaded = load_model(save_model(flm, tmp_path / "cm.pt", {"target": "Cm"}))
    flight_rows = data.assign(beta=0.0)
    sp = set_point_conditions(flight_rows, alpha_deg=(0.0, 5.0, 10.0))
    ensemble = bootstrap_flm(loaded, x, y, n_members=20, block_length=100, seed=1)
    models = {"FLM": {"Cm": ensemble}}
    table = set_point_table(models, sp, ["Cma", "Cmde", "Cmq", "Cmadot"], b=B_SPAN, cbar=CBAR)
    by = {(r.derivative, r.condition): r for r in table.itertuples()}
    for a in (0.0, 5.0, 10.0):
        row = by["Cma", f"alpha={a:g} deg"]
        assert row.estimate == pytest.approx(-1.2 + 6 * a * DEG, abs=0.15)
        row = by["Cmde", f"alpha={a:g} deg"]
        assert row.estimate == pytest.approx(-1.1, rel=0.03)
        assert row.lower <= -1.1 + 0.02 and row.upper >= -1.1 - 0.02
        assert by["Cmq", f"alpha={a:g} deg"].estimate == pytest.approx(-20.0, rel=0.15)
    # autograd agrees with central differences on the loaded model (FLM is piecewise smooth)
    grad = derivative(loaded, sp[sp.sweep == "alpha"], "Cmde", method="autograd")["estimate"]
    np.testing.assert_allclose(grad, table[table.derivative == "Cmde"]["estimate"], rtol=1e-6)
    verdict = identifiability(table, models)
    assert verdict.loc[verdict.derivative == "Cmde", "identifiable"].all()
    assert (verdict.loc[verdict.derivative == "Cmadot", "reason"] == "input not excited").all()


def test_ffnn_seed_ensemble_members_differ_and_bracket_the_slope():
    from neurofuzzy.analysis.ensemble import ffnn_ensemble
    from neurofuzzy.ffnn import FFNN
    from neurofuzzy.training import fit_iterative

    x = torch.linspace(-0.2, 0.2, 200, dtype=torch.float64)[:, None]
    y = 3.0 * x[:, 0] + 0.01 * torch.sin(40 * x[:, 0])
    net = FFNN(1, hidden=(6,), x_min=x.min(0).values, x_max=x.max(0).values, input_names=["alpha"],
               dtype=torch.float64)
    # the central model is fitted first, as the pipeline's is: the band is built around it
    fit_iterative(net, x, y, seed=4, method="lbfgs", iterations=15)
    central = Wrapped(net, {"alpha": (-0.2, 0.2)})
    ensemble = ffnn_ensemble(central, x, y, n_members=3, seed=5, method="lbfgs", iterations=15)
    weights = [next(m.module.parameters()).detach().clone() for m in ensemble.members]
    assert not torch.allclose(weights[0], weights[1])
    d = derivative(ensemble, {"alpha": [0.0, 0.1]}, "CNa")
    for low, high in zip(d["lower"], d["upper"]):
        assert low < high and low == pytest.approx(3.0, abs=0.3) and high == pytest.approx(3.0, abs=0.3)
