"""FFNN: scaling by hand, learning a smooth function, rebuild from hparams, errors."""

import json

import numpy as np
import pandas as pd
import pytest
import torch

from neurofuzzy.dataset import FlightDataset
from neurofuzzy.ffnn import FFNN
from neurofuzzy.metrics import r2_score
from neurofuzzy.training import fit_iterative


def test_forward_scaling_by_hand():
    model = FFNN(2, hidden=(3,), x_min=[0.0, -10.0], x_max=[2.0, 10.0], y_mean=5.0, y_std=2.0,
                 dtype=torch.float64)
    x = torch.tensor([[0.0, -10.0], [1.0, 0.0], [2.0, 10.0], [3.0, 20.0]], dtype=torch.float64)
    z = torch.tensor([[-1.0, -1.0], [0.0, 0.0], [1.0, 1.0], [2.0, 2.0]], dtype=torch.float64)
    first, last = model.layers[0], model.layers[2]
    expected = (torch.tanh(z @ first.weight.T + first.bias) @ last.weight.T + last.bias)[:, 0]
    torch.testing.assert_close(model(x), expected * 2.0 + 5.0)
    assert model(x).shape == (4,)


def test_learns_smooth_function_on_held_out_blocks():
    rng = np.random.default_rng(0)
    n = 600
    t = np.arange(n) * 0.25
    # a smooth trajectory through the input plane, target sin-shaped in both inputs
    x1 = 3.0 * np.sin(0.05 * t) + 0.3 * rng.standard_normal(n)
    x2 = 200.0 + 50.0 * np.cos(0.031 * t) + 5.0 * rng.standard_normal(n)
    table = pd.DataFrame({"t": t, "a": x1, "b": x2, "y": np.sin(x1) * np.cos((x2 - 200.0) / 40.0)})
    ds = FlightDataset(table, ["a", "b"], "y", val_fraction=0.2, seed=1)
    torch.manual_seed(0)
    model = FFNN.from_dataset(ds, hidden=(16, 16), dtype=torch.float64)
    x, y = ds.train_tensors()
    result = fit_iterative(model, x, y, method="lbfgs", iterations=300)
    xv, yv = ds.val_tensors()
    with torch.no_grad():
        r2_val = float(r2_score(model(xv), yv))
    assert r2_val > 0.99, (r2_val, result.history[-1])


def test_hparams_rebuild_identical_outputs():
    torch.manual_seed(3)
    model = FFNN(3, hidden=(5, 4), activation="gelu", dropout=0.2, x_min=[0, 1, 2], x_max=[1, 2, 4],
                 y_mean=0.5, y_std=3.0, input_names=["alpha", "q", "de"])
    hparams = json.loads(json.dumps(model.hparams))
    rebuilt = FFNN(**hparams)
    rebuilt.load_state_dict(model.state_dict())
    model.eval()
    rebuilt.eval()
    x = torch.rand(7, 3)
    assert torch.equal(model(x), rebuilt(x))
    assert rebuilt.input_names == ["alpha", "q", "de"]
    assert model.n_parameters == (3 * 5 + 5) + (5 * 4 + 4) + (4 + 1)


def test_gradcheck_float64():
    torch.manual_seed(0)
    model = FFNN(2, hidden=(4,), x_min=[-1, 0], x_max=[1, 5], y_std=2.0, dtype="float64")
    x = torch.rand(5, 2, dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(model, (x,))
    model(x).sum().backward()
    assert all(p.grad is not None and p.grad.abs().sum() > 0 for p in model.parameters())


def test_default_dtype_and_linear_model():
    model = FFNN(2, hidden=())
    assert model.layers[0].weight.dtype == torch.float32
    assert len(model.layers) == 1
    assert model(torch.zeros(3, 2, dtype=torch.float64)).dtype == torch.float32


def test_errors():
    with pytest.raises(ValueError, match=r"Invalid activation \"swish\". Must be one of \['tanh'"):
        FFNN(2, activation="swish")
    with pytest.raises(ValueError, match=r"x_max must exceed x_min.*x1: \[1.0, 1.0\]"):
        FFNN(2, x_min=[0, 1], x_max=[1, 1])
    with pytest.raises(ValueError, match="y_std must be positive"):
        FFNN(2, y_std=0.0)
    with pytest.raises(ValueError, match="hidden"):
        FFNN(2, hidden=(8, 0))
    with pytest.raises(ValueError, match="dropout"):
        FFNN(2, dropout=1.0)
    with pytest.raises(ValueError, match=r"shape \(B, 2\), got \(4, 3\)"):
        FFNN(2)(torch.zeros(4, 3))
    with pytest.raises(ValueError, match="x_min must have shape"):
        FFNN(2, x_min=[0, 0, 0])


@pytest.mark.parametrize("activation", ["tanh", "sigmoid", "relu", "softplus", "elu", "silu", "gelu"])
def test_varpro_objective_gradient_equals_finite_differences(activation):
    from neurofuzzy.ffnn import _Objective

    torch.manual_seed(0)
    model = FFNN(3, hidden=(5, 4), activation=activation, x_min=[0, -1, 2], x_max=[1, 1, 5],
                 y_mean=0.3, y_std=2.0, dtype=torch.float64)
    x = torch.rand(40, 3, dtype=torch.float64) * torch.tensor([1.0, 2.0, 3.0]) + torch.tensor([0.0, -1.0, 2.0])
    y = torch.sin(3 * x[:, 0]) + x[:, 1] * x[:, 2]
    objective = _Objective(model, x, y, weight_decay=1e-3)
    theta = objective.theta()
    _, grad = objective(theta)
    step = 1e-6
    numeric = np.array([
        (objective(theta + step * e)[0] - objective(theta - step * e)[0]) / (2 * step)
        for e in np.eye(theta.size)
    ])
    np.testing.assert_allclose(grad, numeric, rtol=1e-5, atol=1e-8)


def _mackey_glass_dataset():
    from conftest import MACKEY_GLASS

    columns = ["x_tm18", "x_tm12", "x_tm6", "x_t", "x_tp6"]
    train = FlightDataset(MACKEY_GLASS / "jang-example4-data.trn", columns[:4], columns[4], columns=columns)
    test = FlightDataset(MACKEY_GLASS / "jang-example4-data.chk", columns[:4], columns[4], columns=columns,
                         split=None)
    return train, test


def test_varpro_reaches_mlpregressor_accuracy_on_mackey_glass():
    # issue 15: MLPRegressor 16-16 tanh L-BFGS reaches test RMSE 0.0029-0.0030 after 1000-1200
    # iterations on these 400 rows; the variable-projection fit gets below 0.003 in 200
    train, test = _mackey_glass_dataset()
    torch.manual_seed(0)
    model = FFNN.from_dataset(train, hidden=(16, 16), dtype=torch.float64)
    result = fit_iterative(model, *train.train_tensors(), method="varpro", iterations=200)
    with torch.no_grad():
        rmse = float(((model(test.x) - test.y) ** 2).mean().sqrt())
    assert rmse <= 0.003, rmse
    assert result.iterations == 200 and result.stop_reason == "iterations"
    assert result.history[-1]["r2_train"] > 0.9998


def test_varpro_early_stopping_keeps_the_best_validation_weights():
    train, _ = _mackey_glass_dataset()
    torch.manual_seed(1)
    model = FFNN.from_dataset(train, hidden=(16, 16), dtype=torch.float32)  # fitted in float64
    x_val, y_val = train.val_tensors()
    result = fit_iterative(model, *train.train_tensors(), x_val=x_val, y_val=y_val, method="varpro",
                           iterations=400, patience=20)
    best = min(result.history, key=lambda row: row["loss_val"])
    assert result.best_iteration == best["iteration"]
    assert model.layers[0].weight.dtype == torch.float32
    with torch.no_grad():
        mse_val = float(((model(x_val).double() - y_val) ** 2).mean())
    assert mse_val == pytest.approx(best["loss_val"], rel=1e-4)
    if result.stop_reason == "patience":
        assert result.iterations == best["iteration"] + 20


def test_varpro_resumed_from_a_checkpoint_reaches_the_uninterrupted_weights():
    torch.manual_seed(2)
    x = torch.rand(80, 2, dtype=torch.float64)
    y = torch.sin(4 * x[:, 0]) * x[:, 1]
    states = []

    def fresh():
        torch.manual_seed(3)
        return FFNN(2, hidden=(6,), x_min=[0, 0], x_max=[1, 1], y_mean=float(y.mean()),
                    y_std=float(y.std()), dtype=torch.float64)

    whole = fresh()
    fit_iterative(whole, x, y, method="varpro", iterations=30, checkpoint=states.append, checkpoint_every=10)
    resumed = fresh()
    result = fit_iterative(resumed, x, y, method="varpro", iterations=30, resume=states[0])
    assert result.iterations == 30
    for a, b in zip(whole.parameters(), resumed.parameters()):
        assert torch.equal(a, b)


def test_varpro_linear_model_is_one_solve_and_errors():
    x = torch.rand(50, 2, dtype=torch.float64)
    y = 1.0 + 2.0 * x[:, 0] - 3.0 * x[:, 1]
    model = FFNN(2, hidden=(), x_min=[0, 0], x_max=[1, 1], y_mean=float(y.mean()), y_std=float(y.std()),
                 dtype=torch.float64)
    result = fit_iterative(model, x, y, method="varpro", iterations=50)
    assert result.iterations == 1 and result.stop_reason == "converged"
    with torch.no_grad():
        assert torch.allclose(model(x), y, atol=1e-8)
    with pytest.raises(ValueError, match='"varpro" fits an FFNN, got Linear'):
        fit_iterative(torch.nn.Linear(2, 1), x, y[:, None][:, 0], method="varpro")
    with pytest.raises(ValueError, match="cannot select some of them"):
        fit_iterative(model, x, y, method="varpro", parameters=[model.layers[0].bias])
