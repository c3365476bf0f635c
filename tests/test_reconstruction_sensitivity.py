"""The reconstruction-sensitivity check: refits on a planted variant, the verdict it gives, its config."""

import dataclasses
import math

import numpy as np
import pandas as pd
import pytest
import torch

from neurofuzzy.analysis.derivatives import (
    ReferenceLengths,
    identifiability,
    identifiability_verdict,
    set_point_conditions,
    set_point_table,
)
from neurofuzzy.analysis.ensemble import IdentifiabilityConfig, bootstrap_flm
from neurofuzzy.analysis.reconstruction_sensitivity import (
    VARIANTS,
    TrainingRows,
    reconstruction_sensitivity,
    refit_consequents,
    relative_change,
    variant_setup,
)
from neurofuzzy.config import ConfigError
from neurofuzzy.export import load_model, save_model
from neurofuzzy.ffnn import FFNN
from neurofuzzy.flight.aircraft import load_aircraft
from neurofuzzy.flight.compat import CompatOptions
from neurofuzzy.flm import FuzzyLogicModel
from neurofuzzy.least_squares import fit_least_squares
from neurofuzzy.pipeline.config import load_pipeline_config

DEG = math.pi / 180
LENGTHS = ReferenceLengths(b=34.3, cbar=3.96)


def _flight(n: int = 1200, seed: int = 3) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.25
    alpha = (5 + 5 * np.sin(0.05 * t) + rng.normal(0, 0.3, n)) * DEG
    beta = (-4 + 6 * np.sin(0.07 * t + 1) + rng.normal(0, 0.3, n)) * DEG
    # CN = 0.2 + 4.5 alpha, Cy = -1.2 beta: CNa 4.5, CYb -1.2 everywhere
    return pd.DataFrame({"t": t, "alpha": alpha, "beta": beta, "CN": 0.2 + 4.5 * alpha + rng.normal(0, 0.002, n),
                         "Cy": -1.2 * beta + rng.normal(0, 0.002, n), "airborne": True})


def _ensemble(table: pd.DataFrame, target: str, tmp_path):
    names = ["alpha", "beta"]
    x, y = torch.as_tensor(table[names].to_numpy().copy()), torch.as_tensor(table[target].to_numpy().copy())
    flm = FuzzyLogicModel(2, [2, 2], x_min=x.min(0).values, x_max=x.max(0).values, input_names=names)
    fit_least_squares(flm, x, y)
    loaded = load_model(save_model(flm, tmp_path / f"{target}.pt", {"target": target}))
    return bootstrap_flm(loaded, x, y, n_members=5, seed=1)


def test_a_derivative_a_planted_variant_moves_is_flagged_and_one_it_leaves_is_kept(tmp_path):
    """The variant's processed table has Cy = -1.8 beta (its CYb 50 % off the default's) and CN
    unchanged: CYb's change is 0.5 and it becomes "reconstruction-sensitive" under a 15 % limit,
    CNa's is 0 and it stays identified."""
    baseline = _flight()
    variant = baseline.assign(Cy=1.5 * baseline["Cy"])
    models = {"FLM": {"CN": _ensemble(baseline, "CN", tmp_path), "Cy": _ensemble(baseline, "Cy", tmp_path)}}
    training = {"FLM": {c: TrainingRows(baseline["t"].to_numpy(), c, 1e-8) for c in ("CN", "Cy")}}
    set_points = set_point_conditions(baseline, alpha_deg=(5.0,), beta_deg=(-4.0,))
    names = ["CNa", "CYb"]
    sensitivity = reconstruction_sensitivity(models, training, baseline, {"planted": variant}, set_points, names,
                                             aircraft=LENGTHS)
    by = sensitivity.set_index("derivative")
    assert by.loc["CNa", "refit"] == pytest.approx(4.5, rel=0.01)
    assert by.loc["CYb", "refit"] == pytest.approx(-1.2, rel=0.01)
    assert by.loc["CYb", "planted"] == pytest.approx(-1.8, rel=0.01)
    assert by.loc["CNa", "reconstruction_change"] == pytest.approx(0.0, abs=1e-9)
    assert by.loc["CYb", "reconstruction_change"] == pytest.approx(0.5, rel=1e-6)
    assert by.loc["CYb", "reconstruction_variant"] == "planted"

    table = set_point_table(models, set_points, names, aircraft=LENGTHS)
    config = IdentifiabilityConfig(max_reconstruction_change=0.15)
    verdict = identifiability(table, models, conditions=set_points, training=baseline, config=config)
    assert verdict["identifiable"].all()  # before the check
    merged = verdict.merge(sensitivity[["derivative", "condition", "model", "reconstruction_change"]],
                           on=["derivative", "condition", "model"])
    after = identifiability_verdict(merged, config).set_index("derivative")
    assert after.loc["CYb", "reason"] == "reconstruction-sensitive" and not after.loc["CYb", "identifiable"]
    assert after.loc["CNa", "reason"] == "identified" and after.loc["CNa", "identifiable"]
    # a limit above the change keeps both, as does an infinite one (no check); the default's 10 % flags CYb
    for limit in (0.6, math.inf):
        assert identifiability_verdict(merged, IdentifiabilityConfig(max_reconstruction_change=limit))["identifiable"].all()
    assert list(identifiability_verdict(merged).set_index("derivative").loc[["CNa", "CYb"], "identifiable"]) == [True, False]


def test_the_verdict_of_a_table_is_the_verdict_identifiability_gave():
    """identifiability_verdict on the columns identifiability wrote reproduces its flags (the
    check the bench's rescore and the pipeline's sensitivity stage rely on)."""
    table = pd.DataFrame({"derivative": ["CNa"] * 4, "condition": ["a", "b", "c", "d"], "model": "FLM",
                          "estimate": [4.0, 4.0, 4.0, 4.0], "lower": [3.9, 2.0, 3.9, np.nan],
                          "upper": [4.1, 6.0, 4.1, np.nan], "excitation": [10.0, 10.0, 1.0, 10.0],
                          "outside": ["", "", "", ""], "disagreement": np.nan, "support": 50.0,
                          "variance_inflation": 1.0})
    out = identifiability_verdict(table)
    assert list(out["reason"]) == ["identified", "band too wide", "input not excited", "no ensemble"]


def test_the_ffnn_output_layer_refit_recovers_a_target_linear_in_its_features():
    """With the hidden layers kept, a target 2 f(x) + 0.5 (f the network's own output) is linear in
    its features: the refit reproduces it exactly."""
    torch.manual_seed(0)
    x = torch.rand(300, 2, dtype=torch.float64)
    net = FFNN(2, hidden=(5,), x_min=[0.0, 0.0], x_max=[1.0, 1.0], input_names=["alpha", "beta"],
               dtype=torch.float64)
    with torch.no_grad():
        y = 2.0 * net(x) + 0.5
    refitted = refit_consequents(net, x, y, ridge=0.0)
    with torch.no_grad():
        np.testing.assert_allclose(refitted(x).numpy(), y.numpy(), atol=1e-8)
        assert not torch.allclose(net(x), y)  # the original is untouched
    with pytest.raises(TypeError, match="expected an FLM or FFNN"):
        refit_consequents(torch.nn.Linear(2, 1), x, y)


def test_the_variants_change_only_what_they_name():
    aircraft = load_aircraft(None)
    options = CompatOptions()
    loose, same = variant_setup("angular_acceleration_4x", options, aircraft, ("roll", "pitch", "yaw"))
    assert loose.q_angular_acceleration == pytest.approx((0.4, 0.08, 0.4)) and same is aircraft
    loose, _ = variant_setup("angular_acceleration_4x", options, aircraft, ("pitch",))
    assert loose.q_angular_acceleration == pytest.approx((0.2, 0.08, 0.2))
    _, low = variant_setup("side_force_prior_low", options, aircraft, ())
    assert low.side_force["CYb"].mean == pytest.approx(0.8 * aircraft.side_force["CYb"].mean)
    assert low.side_force["CY0"] == aircraft.side_force["CY0"] and low.normal_force == aircraft.normal_force
    wide, _ = variant_setup("normal_force_prior_wide", options, aircraft, ())
    prior = aircraft.normal_force["CNa"]
    assert wide.normal_force_prior == pytest.approx((prior.mean, 3.0 * prior.std))
    off, _ = variant_setup("no_moment_relation", options, aircraft, ("roll",))
    assert off.moment_relation == ()
    # where the record has no relation to switch off, or the aircraft no CNa prior, nothing to rerun
    assert variant_setup("no_moment_relation", options, aircraft, ()) is None
    no_prior = dataclasses.replace(aircraft, normal_force={})
    assert variant_setup("normal_force_prior_low", options, no_prior, ()) is None
    with pytest.raises(ValueError, match=r'"nope" is unknown\. Must be one of \[.*no_moment_relation'):
        variant_setup("nope", options, aircraft, ())


def test_relative_change_takes_the_largest_finite_change():
    t = pd.DataFrame({"refit": [1.0, 0.0, 2.0, np.nan], "a": [1.1, 0.0, np.nan, 1.0], "b": [0.5, 1.0, 2.2, np.nan]})
    out = relative_change(t, ["a", "b"])
    np.testing.assert_allclose(out["reconstruction_change"], [0.5, math.inf, 0.1, np.nan])
    assert list(out["reconstruction_variant"]) == ["b", "b", "b", ""]


def test_a_variant_table_without_a_training_row_is_an_error(tmp_path):
    baseline = _flight(200)
    models = {"FLM": {"CN": _ensemble(baseline, "CN", tmp_path)}}
    training = {"FLM": {"CN": TrainingRows(baseline["t"].to_numpy(), "CN")}}
    with pytest.raises(ValueError, match=r"the short processed table has no row at t = \[49\.75\]"):
        reconstruction_sensitivity(models, training, baseline, {"short": baseline.iloc[:-1]},
                                   set_point_conditions(baseline), ["CNa"], aircraft=LENGTHS)


@pytest.mark.parametrize("identifiability_section, message", [
    ({"reconstruction_variants": ["nope"]}, r"^analysis.*reconstruction_variants must be distinct names among \["),
    ({"reconstruction_variants": ["no_moment_relation", "no_moment_relation"]}, r"reconstruction_variants"),
    ({"max_reconstruction_change": -0.1}, r"^analysis.*max_reconstruction_change must be positive"),
    ({"max_reconstruction_change": "x"}, r"^analysis\.identifiability\.max_reconstruction_change: expected float"),
])
def test_config_errors_name_the_key(identifiability_section, message):
    with pytest.raises(ConfigError, match=message):
        load_pipeline_config({"analysis": {"identifiability": identifiability_section}})


def test_every_variant_has_a_description():
    assert all(v.description for v in VARIANTS.values())
