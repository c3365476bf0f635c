"""Model files: round trips of FLM and FFNN, prediction by name, envelope warning, errors."""

import warnings

import numpy as np
import pandas as pd
import pytest
import torch

from neurofuzzy.dataset import FlightDataset
from neurofuzzy.errors import EnvelopeWarning
from neurofuzzy.export import FORMAT_VERSION, load_model, save_model
from neurofuzzy.ffnn import FFNN
from neurofuzzy.flm import FuzzyLogicModel


def _flm():
    torch.manual_seed(0)
    model = FuzzyLogicModel(
        2, [3, 2], x_min=[-0.1, -0.5], x_max=[0.3, 0.5], learnable_peaks=True,
        input_names=["alpha", "q"],
    )
    with torch.no_grad():
        model.coefficients.normal_()
        model.partitions[0].raw_widths.fill_(0.4)  # uneven peaks must survive the round trip
    return model


def _ffnn():
    torch.manual_seed(0)
    return FFNN(2, hidden=(6, 5), x_min=[-0.1, -0.5], x_max=[0.3, 0.5], y_mean=0.2, y_std=0.05,
                input_names=["alpha", "q"])


def _frame(n=20):
    g = np.random.default_rng(0)
    return pd.DataFrame(
        {"alpha": g.uniform(-0.1, 0.3, n), "q": g.uniform(-0.5, 0.5, n), "other": np.arange(n)}
    )


@pytest.mark.parametrize("make, kind", [(_flm, "flm"), (_ffnn, "ffnn")])
def test_round_trip_identical(tmp_path, make, kind):
    model = make()
    model.eval()
    metadata = {
        "target": "Cm",
        "units": {"alpha": "rad", "q": "rad/s", "Cm": "-"},
        "metrics": {"r2_val": np.float64(0.987), "mse": 1e-5},
        "config": {"model": {"kind": kind}, "inputs": ["alpha", "q"]},
        "run": "test-run",
    }
    path = save_model(model, tmp_path / "sub" / "model.pt", metadata)
    # self-describing, loadable without pickled classes
    raw = torch.load(path, weights_only=True)
    assert raw["format_version"] == FORMAT_VERSION and raw["kind"] == kind
    assert raw["scaling"]["x_min"] == pytest.approx([-0.1, -0.5])

    loaded = load_model(path)
    assert loaded.kind == kind and type(loaded.module) is type(model)
    assert loaded.input_names == ["alpha", "q"] and loaded.target == "Cm"
    assert loaded.units == {"alpha": "rad", "q": "rad/s", "Cm": "-"}
    assert loaded.envelope == {"alpha": pytest.approx((-0.1, 0.3)), "q": pytest.approx((-0.5, 0.5))}
    assert loaded.metadata["metrics"] == {"r2_val": 0.987, "mse": 1e-5}
    assert loaded.metadata["config"]["model"]["kind"] == kind
    assert loaded.metadata["run"] == "test-run"

    frame = _frame()
    x = torch.tensor(frame[["alpha", "q"]].to_numpy(), dtype=model.x_min.dtype)
    with torch.no_grad():
        expected = model(x)
    assert torch.equal(loaded(x), expected)
    np.testing.assert_array_equal(loaded.predict(frame), expected.numpy().astype(np.float64))
    # a dict by name, any column order, gives the same
    by_name = {"q": frame["q"].to_numpy(), "alpha": frame["alpha"].to_numpy()}
    np.testing.assert_array_equal(loaded.predict(by_name), loaded.predict(frame))


def test_call_is_differentiable(tmp_path):
    model = _flm()
    loaded = load_model(save_model(model, tmp_path / "m.pt"))
    x = torch.tensor([[0.05, 0.1], [0.2, -0.3]], dtype=torch.float64, requires_grad=True)
    (grad,) = torch.autograd.grad(loaded(x).sum(), x)
    x_ref = x.detach().clone().requires_grad_(True)
    (grad_ref,) = torch.autograd.grad(model(x_ref).sum(), x_ref)
    assert torch.equal(grad, grad_ref) and grad.abs().sum() > 0


def test_envelope_from_dataset_and_default(tmp_path):
    t = np.arange(50) * 0.25
    table = pd.DataFrame({"t": t, "alpha": np.sin(t) * 0.1, "q": np.cos(t), "Cm": np.sin(2 * t)})
    ds = FlightDataset(table, ["alpha", "q"], "Cm")
    model = FFNN.from_dataset(ds, hidden=(3,))
    loaded = load_model(save_model(model, tmp_path / "m.pt", dataset=ds))
    assert loaded.target == "Cm"
    assert loaded.units == {"alpha": "rad", "q": "rad/s", "Cm": "-"}
    assert loaded.envelope == ds.envelope
    plain = load_model(save_model(_ffnn(), tmp_path / "p.pt"))
    assert plain.target is None and plain.units == {"alpha": None, "q": None}


def test_missing_inputs_listed(tmp_path):
    loaded = load_model(save_model(_ffnn(), tmp_path / "m.pt"))
    listed = r"missing input\(s\) \['q'\]; the model needs \['alpha', 'q'\]"
    with pytest.raises(ValueError, match=listed):
        loaded.predict({"alpha": [0.1]})
    with pytest.raises(ValueError, match="do not broadcast"):
        loaded.predict({"alpha": [0.1, 0.2], "q": [0.0, 0.1, 0.2]})
    with pytest.raises(ValueError, match="'q' has non-finite values, first at sample 1"):
        loaded.predict({"alpha": [0.1, 0.2], "q": [0.0, np.nan]})


def test_envelope_warning_names_input_and_distance(tmp_path):
    loaded = load_model(
        save_model(_ffnn(), tmp_path / "m.pt", {"units": {"alpha": "rad", "q": "rad/s"}})
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        inside = loaded.predict({"alpha": [0.0, 0.3], "q": 0.0})  # scalars broadcast
    assert inside.shape == (2,)
    with pytest.warns(EnvelopeWarning, match=r"'alpha' is outside .*\[-0.1, 0.3\] rad in 2 of 3 "
                      r"samples, by up to 0.2 rad \(50% of the range\)"):
        loaded.predict({"alpha": [0.0, 0.5, -0.2], "q": 0.0})


def test_unknown_version_kind_and_foreign_files(tmp_path):
    path = save_model(_ffnn(), tmp_path / "m.pt")
    # as another writer would make them, without the digest (a changed key fails the digest)
    content = {k: v for k, v in torch.load(path, weights_only=True).items() if k != "digest"}
    torch.save({**content, "format_version": 99}, tmp_path / "v.pt")
    unsupported = r"format version 99 is not supported; .* reads versions \[1\]"
    with pytest.raises(ValueError, match=unsupported):
        load_model(tmp_path / "v.pt")
    torch.save({**content, "kind": "anfis"}, tmp_path / "k.pt")
    unknown = r"unknown model kind 'anfis'; must be one of \['flm', 'ffnn'\]"
    with pytest.raises(ValueError, match=unknown):
        load_model(tmp_path / "k.pt")
    torch.save({"weights": torch.zeros(2)}, tmp_path / "f.pt")
    with pytest.raises(ValueError, match="not a neurofuzzy model file"):
        load_model(tmp_path / "f.pt")


def test_save_errors(tmp_path):
    with pytest.raises(TypeError, match="cannot export a Linear"):
        save_model(torch.nn.Linear(2, 1), tmp_path / "m.pt")
    with pytest.raises(TypeError, match=r"metadata.config.when: a object"):
        save_model(_ffnn(), tmp_path / "m.pt", {"config": {"when": object()}})
    with pytest.raises(ValueError, match="exactly the inputs"):
        save_model(_ffnn(), tmp_path / "m.pt", {"envelope": {"alpha": (0, 1)}})
    with pytest.raises(ValueError, match=r"metadata.units names \['beta'\]"):
        save_model(_ffnn(), tmp_path / "m.pt", {"units": {"beta": "rad"}})
