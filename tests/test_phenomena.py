"""Phenomena detector (neurofuzzy.analysis.phenomena) on analytic models with planted effects of
known size, and on flat (linear) ones where it must find nothing. The 737-phenomena's terms in
JSBSim against the wind tunnel are tested in tests/test_wind_tunnel.py."""

import math

import numpy as np
import pandas as pd
import pytest
import torch

from neurofuzzy.analysis.ensemble import ModelEnsemble
from neurofuzzy.analysis.phenomena import PHENOMENA, PhenomenaConfig, detect_phenomena, reconstructed_angles

B, CBAR, V = 28.86, 3.75, 75.0
H_FREE = PhenomenaConfig().h_b_free
INPUTS = ["alpha", "beta", "r", "dr", "h_b", "alpha_dot", "beta_dot"]


def _ground(h_b):
    """G(h_b) = (h_free - h_b)/h_free below h_free, else 0: 1 on the ground."""
    return torch.clamp((H_FREE - h_b) / H_FREE, min=0.0)


class Planted:
    """An analytic coefficient model (the AeroModel interface) with the phenomena planted at
    ``scale`` (0: the linear aircraft)."""

    def __init__(self, coefficient: str, scale: float = 1.0):
        self.coefficient, self.scale = coefficient, scale
        self.input_names = INPUTS
        self.envelope = {}

    def __call__(self, x):
        a, beta, r, dr, h_b, adot, bdot = x.unbind(1)
        s, g = self.scale, _ground(h_b)
        if self.coefficient == "Cn":
            # Cnb = 0.275 + 3 k beta^2 + m G: a cubic's central difference is exact up to k delta^2,
            # which cancels in the differences the detector takes
            cnb_beta = 0.275 * beta - 2.0 * s * beta ** 3 - 0.1 * s * g * beta
            cndr = (-0.2 + 0.1 * s * g) * dr
            cnr = (-0.35 + 0.6 * s * g) * r * B / (2 * V)
            return cnb_beta + cndr + cnr - 0.5 * s * bdot * B / (2 * V)
        if self.coefficient == "Cy":
            return -1.2 * beta + 1.0 * s * bdot * B / (2 * V)
        if self.coefficient == "CN":
            return 0.2 + 4.5 * a + 5.0 * s * adot * CBAR / (2 * V)
        return -1.5 * a - 4.0 * s * g * beta ** 2  # Cm


@pytest.fixture(scope="module")
def path():
    """60 s at 4 Hz: beta 0 for 30 s, then -6 deg; h_b from 2.0 down to 0.05; rudder into the
    sideslip, small yaw rate and rates of alpha and beta."""
    t = np.arange(0.0, 60.0, 0.25)
    rng = np.random.default_rng(0)
    beta = np.where(t < 30.0, 0.0, math.radians(-6.0)) + math.radians(0.2) * np.sin(t)
    return pd.DataFrame({
        "t": t, "V": V, "alpha": math.radians(5.0), "beta": beta, "h_b": np.linspace(2.0, 0.05, len(t)),
        "r": 0.01 * rng.standard_normal(len(t)), "dr": np.where(t < 30.0, 0.0, -0.15),
        "alpha_dot": 0.02 * rng.standard_normal(len(t)), "beta_dot": 0.02 * rng.standard_normal(len(t)),
    })


def _ensemble(coefficient, scale, spread=0.05):
    members = [Planted(coefficient, scale * (1.0 + spread * k)) for k in (-1.0, -0.5, 0.5, 1.0)]
    return ModelEnsemble(members, central=Planted(coefficient, scale))


def _models(scale):
    return {c: _ensemble(c, scale) for c in ("Cn", "Cy", "CN", "Cm")}


def _expected(path):
    """The planted sizes, by the module docstring's definitions."""
    config = PhenomenaConfig()
    cross = np.abs(path["beta"]) >= math.radians(config.beta_large_deg)
    free, ground = path[cross & (path["h_b"] >= config.h_b_free)], path[cross & (path["h_b"] <= config.h_b_ground)]
    g = (H_FREE - ground["h_b"]) / H_FREE
    unstable = path[(-0.35 + 0.6 * np.clip((H_FREE - path["h_b"]) / H_FREE, 0, None)) > 0]
    return {
        "Cnb_sideslip": float((-6.0 * free["beta"] ** 2).mean()),
        "Cnb_ground": float((-0.1 * g).mean()),
        "Cndr_ground": float((0.1 * g).mean()),
        "Cm_crosswind_ground": float((-4.0 * g * ground["beta"] ** 2).mean()),
        "Cnr_unstable": float((-0.35 + 0.6 * (H_FREE - unstable["h_b"]) / H_FREE).mean()),
        "Cn_beta_loop": -0.5, "Cy_beta_loop": 1.0, "CN_alpha_loop": 5.0,
    }, unstable["t"]


def test_finds_every_planted_phenomenon_with_its_size_and_place(path):
    result = detect_phenomena(_models(1.0), path, b=B, cbar=CBAR)
    table = result.table.set_index("phenomenon")
    expected, unstable_t = _expected(path)
    assert list(table.index) == list(PHENOMENA)
    # the unstable band is where it was planted (h_b below 0.29: the last seconds); its edge moves
    # by the rows where the band's lower bound (members 5 % less unstable) is still below zero
    assert table.loc["Cnr_unstable", "t_first"] == pytest.approx(unstable_t.min(), abs=1.0)
    assert table.loc["Cnr_unstable", "t_last"] == pytest.approx(unstable_t.max(), abs=0.01)
    band = path[path["t"].between(table.loc["Cnr_unstable", "t_first"], table.loc["Cnr_unstable", "t_last"])]
    expected["Cnr_unstable"] = float((-0.35 + 0.6 * (H_FREE - band["h_b"]) / H_FREE).mean())
    for name, value in expected.items():
        row = table.loc[name]
        assert row["found"], name
        assert row["estimate"] == pytest.approx(value, rel=0.02), name
        assert row["lower"] <= row["estimate"] <= row["upper"], name
    # the paper's loop directions: Cn counterclockwise (negative Cnbdot), Cy and CN clockwise
    assert table.loc["Cn_beta_loop", "direction"] == "counterclockwise"
    assert table.loc["Cy_beta_loop", "direction"] == table.loc["CN_alpha_loop", "direction"] == "clockwise"
    assert set(result.histories) == {"Cnb_sideslip", "Cnb_ground", "Cndr_ground", "Cm_crosswind_ground",
                                     "Cnr_unstable"}


def test_finds_nothing_on_the_linear_aircraft(path):
    table = detect_phenomena(_models(0.0), path, b=B, cbar=CBAR).table.set_index("phenomenon")
    assert not table["found"].any()
    static = ["Cnb_sideslip", "Cnb_ground", "Cndr_ground", "Cm_crosswind_ground", "Cn_beta_loop",
              "Cy_beta_loop", "CN_alpha_loop"]
    np.testing.assert_allclose(table.loc[static, "estimate"].to_numpy(dtype=float), 0.0, atol=1e-9)
    # no row with unstable yaw damping
    assert table.loc["Cnr_unstable", "rows"] == 0


def test_a_band_that_spans_zero_is_not_found(path):
    # members scattered about zero around a central model with the effect
    models = _models(1.0)
    models["Cn"] = ModelEnsemble([Planted("Cn", s) for s in (-1.0, -0.5, 0.5, 1.0)], central=Planted("Cn", 1.0))
    table = detect_phenomena(models, path, b=B, cbar=CBAR).table.set_index("phenomenon")
    assert not table.loc["Cnb_ground", "found"] and not table.loc["Cn_beta_loop", "found"]
    assert table.loc["Cy_beta_loop", "found"]


def test_a_band_many_times_wider_than_its_value_is_not_identifiable(path):
    # members from 1 to 8 times the planted effect: the band excludes zero but is 7 times wider
    models = _models(1.0)
    models["Cn"] = ModelEnsemble([Planted("Cn", s) for s in (1.0, 2.0, 4.0, 8.0)], central=Planted("Cn", 1.0))
    table = detect_phenomena(models, path, b=B, cbar=CBAR).table.set_index("phenomenon")
    for name in ("Cnb_ground", "Cndr_ground", "Cn_beta_loop"):
        assert table.loc[name, "lower"] * table.loc[name, "upper"] > 0, name
        assert not table.loc[name, "found"] and table.loc[name, "reason"].startswith("band too wide"), name
    loose = detect_phenomena(models, path, b=B, cbar=CBAR, config=PhenomenaConfig(max_relative_width=10.0))
    assert loose.table.set_index("phenomenon").loc["Cnb_ground", "found"]
    with pytest.raises(ValueError, match="max_relative_width"):
        PhenomenaConfig(max_relative_width=0.0)


def test_single_models_and_missing_coefficients(path):
    models = {"Cy": Planted("Cy")}
    table = detect_phenomena(models, path, b=B, cbar=CBAR).table
    assert list(table["phenomenon"]) == ["Cy_beta_loop"]
    assert table["found"].iloc[0] and math.isnan(table["lower"].iloc[0])


_LOOP_NAMES = ["Cn_beta_loop", "Cy_beta_loop", "CN_alpha_loop"]


def test_a_loop_against_an_angle_read_from_its_own_relation_is_not_identifiable(path):
    table = detect_phenomena(_models(1.0), path, b=B, cbar=CBAR,
                             reconstructed=reconstructed_angles({"side_force": True})).table.set_index("phenomenon")
    # the planted Cy-beta loop is still measured (+1.0) but not found; Cn's beta loop and every other is
    assert table.loc["Cy_beta_loop", "estimate"] == pytest.approx(1.0, rel=0.02)
    assert not table.loc["Cy_beta_loop", "found"] and not table.loc["Cy_beta_loop", "identifiable"]
    assert table.loc["Cy_beta_loop", "reason"] == "beta reconstructed from the Cy relation (no vane)"
    others = table.drop(index="Cy_beta_loop")
    assert others["found"].all() and others["identifiable"].all() and (others["reason"] == "").all()
    assert reconstructed_angles({"side_force": False}) == {}
    with pytest.raises(ValueError, match="side_force"):
        reconstructed_angles({"options": {}})
    with pytest.raises(ValueError, match="'phi'"):
        detect_phenomena(_models(1.0), path, b=B, cbar=CBAR, reconstructed={"phi": "Cy"})


def test_a_loop_changing_sign_under_a_reconstruction_variant_is_not_identifiable(path):
    # variant "flipped": every loop of the opposite sign; "halved": the same sign at half the size
    variants = {"flipped": {c: Planted(c, -1.0) for c in ("Cy", "CN")}, "halved": {c: _ensemble(c, 0.5) for c in ("Cy", "CN")}}
    table = detect_phenomena(_models(1.0), path, b=B, cbar=CBAR, variants=variants).table.set_index("phenomenon")
    for name, size in (("Cy_beta_loop", 1.0), ("CN_alpha_loop", 5.0)):
        assert not table.loc[name, "found"] and not table.loc[name, "identifiable"], name
        assert table.loc[name, "reason"] == "sign changes under reconstruction variant(s) flipped"
        assert table.loc[name, "variant_min"] == pytest.approx(-size, rel=0.02)
        assert table.loc[name, "variant_max"] == pytest.approx(0.5 * size, rel=0.02)
    # the variants have no Cn model: its loop is not compared; the static phenomena never are
    assert math.isnan(table.loc["Cn_beta_loop", "variant_min"])
    assert table.drop(index=["Cy_beta_loop", "CN_alpha_loop"])["found"].all()
    halved = detect_phenomena(_models(1.0), path, b=B, cbar=CBAR, variants={"halved": variants["halved"]})
    assert halved.table.set_index("phenomenon").loc[_LOOP_NAMES, "found"].all()


def test_a_loop_the_free_air_models_do_not_find_is_not_identifiable(path):
    # fitted out of ground effect: no CN-alpha loop (a ground-effect stand-in), the Cy one kept
    free_air = {"CN": _ensemble("CN", 0.0), "Cy": _ensemble("Cy", 1.0)}
    table = detect_phenomena(_models(1.0), path, b=B, cbar=CBAR, free_air=free_air).table.set_index("phenomenon")
    assert not table.loc["CN_alpha_loop", "found"] and not table.loc["CN_alpha_loop", "identifiable"]
    assert table.loc["CN_alpha_loop", "reason"].startswith("not found out of ground effect (")
    assert table.loc["CN_alpha_loop", "free_air"] == pytest.approx(0.0, abs=1e-9)
    assert table.loc["Cy_beta_loop", "found"] and table.loc["Cy_beta_loop", "free_air"] == pytest.approx(1.0, rel=0.02)
    assert table.loc["Cn_beta_loop", "found"] and math.isnan(table.loc["Cn_beta_loop", "free_air"])


def test_bad_input_raises(path):
    with pytest.raises(ValueError, match="h_b"):
        detect_phenomena(_models(1.0), path.drop(columns="h_b"), b=B, cbar=CBAR)
    with pytest.raises(ValueError, match="no rows"):
        detect_phenomena(_models(1.0), path.iloc[:0], b=B, cbar=CBAR)
    with pytest.raises(ValueError, match="h_b_ground < h_b_free"):
        PhenomenaConfig(h_b_ground=0.8)
    with pytest.raises(ValueError, match="not phenomena"):
        PhenomenaConfig(min_effect={"Cxyz": 1.0})


def _best_shift(estimate, t, t_truth, truth, span=0.5, step=0.005):
    """The shift ``s`` [s] minimising the RMS of ``estimate(t) - truth(t + s)``."""
    shifts = np.arange(-span, span + step / 2, step)
    rms = [np.sqrt(np.mean((estimate - np.interp(t + s, t_truth, truth)) ** 2)) for s in shifts]
    return float(shifts[int(np.argmin(rms))])


@pytest.fixture(scope="module")
def linear_737_flight():
    """The phenomena flight with the linear JSBSim 737 through the pipeline's first stages."""
    from neurofuzzy.pipeline.config import RecordConfig
    from neurofuzzy.pipeline.stages import coefficients_stage, compat_stage, read_stage
    from neurofuzzy.simulation.simulate import load_scenario, simulate

    scenario = load_scenario("phenomena_crosswind_737")
    fdr, truth = simulate(scenario)
    read = read_stage(fdr, RecordConfig(aircraft=str(scenario.aircraft_path)))
    compat = compat_stage(read)
    return read, coefficients_stage(read, compat).processed, truth, compat.diagnostics


@pytest.mark.slow
def test_linear_737_reconstruction_has_no_time_shift(linear_737_flight):
    """The recorder has no time offsets, so the reconstructed angles, their rates and the
    coefficients line up with the truth (measured best shifts 0-25 ms, against the 50-100 ms a
    reconstruction lag would need to make the Cy-beta loop the models show)."""
    from scipy.signal import butter, sosfiltfilt

    from neurofuzzy.flight.coefficients import CoefficientOptions, _derivative

    read, processed, truth, _ = linear_737_flight
    rows = processed["model_row"].to_numpy(dtype=bool)
    path = processed[rows]
    t, t_truth = path["t"].to_numpy(), truth["t"].to_numpy()
    # the truth low-passed (zero phase) to what a 4-Hz record holds
    sos = butter(4, 1.5, fs=1.0 / np.median(np.diff(t_truth)), output="sos")
    smooth = {c: sosfiltfilt(sos, truth[c].to_numpy()) for c in ("alpha", "beta", "Cy", "CN", "Cn")}
    for name in smooth:
        assert abs(_best_shift(path[name].to_numpy(), t, t_truth, smooth[name])) <= 0.05, name
    for angle in ("alpha", "beta"):
        # the processing's own derivative of the true angle at the rows (JSBSim's alphadot and
        # betadot columns omit the wind's rate: they are not d(angle)/dt)
        t_all = processed["t"].to_numpy()
        rate = _derivative(np.interp(t_all, t_truth, truth[angle].to_numpy()), t_all[1] - t_all[0], CoefficientOptions())
        assert abs(_best_shift(path[f"{angle}_dot"].to_numpy(), t, t_all, rate)) <= 0.05, angle



@pytest.mark.slow
def test_no_false_phenomenon_on_the_linear_737(linear_737_flight, tmp_path):
    """The linear 737 has none of the phenomena: neither the FLMs nor the FFNNs (the pipeline's
    models and ensembles) may find one, with the loops' provenance (beta read from the Cy
    relation) and the loop models refitted out of ground effect. Without those two rules both
    kinds found a Cy-beta loop (FLM +0.43, FFNN +0.61) and the FFNN a CN-alpha loop (+13.4) on
    this flight (bench/README.md, issue 11)."""
    from neurofuzzy.pipeline.config import EnsemblesConfig, ModelsConfig
    from neurofuzzy.pipeline.stages import models_stage

    read, processed, _, compat = linear_737_flight
    config = PhenomenaConfig()
    path = processed[processed["model_row"].to_numpy(dtype=bool)]
    models = ModelsConfig(coefficients={"Cm": "eq1", "CN": "eq1", "Cy": "eq2", "Cn": "eq2"})
    fitted = models_stage(path, models, EnsemblesConfig(), runs_dir=tmp_path / "all").ensembles
    free = processed["model_row"].to_numpy(dtype=bool) & (processed["h_b"].to_numpy() >= config.h_b_free)
    loops = ModelsConfig(coefficients={"CN": "eq1", "Cy": "eq2", "Cn": "eq2"}, rows="free_air_row")
    free_air = models_stage(processed.assign(free_air_row=free), loops, EnsemblesConfig(),
                            runs_dir=tmp_path / "free").ensembles
    for kind in ("FLM", "FFNN"):
        table = detect_phenomena(fitted[kind], path, aircraft=read.aircraft, config=config,
                                 reconstructed=reconstructed_angles(compat), free_air=free_air[kind]).table
        assert list(table["phenomenon"]) == list(PHENOMENA), kind
        assert not table["found"].any(), (kind, table[table["found"]].to_dict("records"))
