"""fit_iterative: known optima, LM against Adam, early stopping, checkpoint/resume, errors."""

import io
import math
import warnings

import pytest
import torch
from torch import nn

from neurofuzzy.errors import FitWarning
from neurofuzzy.flm import FuzzyLogicModel
from neurofuzzy.training import FitDivergedError, FitResult, fit_iterative


def _mlp(seed=1, dropout=0.0, width=12):
    torch.manual_seed(seed)
    return nn.Sequential(
        nn.Linear(2, width),
        nn.Tanh(),
        nn.Dropout(dropout),
        nn.Linear(width, 1),
        nn.Flatten(0),  # (B, 1) -> (B,)
    ).double()


def _data(n=200, seed=0):
    g = torch.Generator().manual_seed(seed)
    x = torch.rand(n, 2, generator=g, dtype=torch.float64) * 2 - 1
    y = torch.sin(2 * x[:, 0]) * torch.cos(x[:, 1])
    return x, y


def _linear_problem():
    g = torch.Generator().manual_seed(3)
    x = torch.randn(50, 3, generator=g, dtype=torch.float64)
    y = x @ torch.tensor([1.0, -2.0, 0.5], dtype=torch.float64) + 0.1 * torch.randn(
        50, generator=g, dtype=torch.float64
    )
    return x, y


def _linear_model():
    model = nn.Sequential(nn.Linear(3, 1, bias=False), nn.Flatten(0)).double()
    nn.init.zeros_(model[0].weight)
    return model


@pytest.mark.parametrize("method", ["lm", "lbfgs"])
def test_linear_model_reaches_ridge_optimum(method):
    x, y = _linear_problem()
    wd = 0.3
    n, s = x.shape[0], y.var()
    # minimum of mean(r^2) / var(y) + wd/2 |w|^2: (2/(N s) X'X + wd I) w = 2/(N s) X'y
    normal = 2 / (n * s) * x.T @ x + wd * torch.eye(3, dtype=x.dtype)
    expected = torch.linalg.solve(normal, 2 / (n * s) * x.T @ y)
    model = _linear_model()
    fit_iterative(model, x, y, method=method, iterations=30, weight_decay=wd)
    torch.testing.assert_close(model[0].weight.detach().reshape(-1), expected, rtol=1e-6, atol=1e-8)


def test_objective_is_independent_of_the_target_units():
    """An FFNN (target standardised inside) fitted with weight decay on y and on 1e-3 y (a
    C_l-sized target) ends with the same weights: the objective is MSE / var(y) + decay."""
    from neurofuzzy.ffnn import FFNN

    x, y = _linear_problem()
    weights = []
    for factor in (1.0, 1e-3):
        torch.manual_seed(0)
        target = factor * y
        model = FFNN(3, hidden=(4,), x_min=x.min(0).values, x_max=x.max(0).values,
                     y_mean=float(target.mean()), y_std=float(target.std()), dtype=torch.float64)
        fit_iterative(model, x, target, method="lbfgs", iterations=30, weight_decay=1e-2)
        weights.append(torch.cat([p.detach().reshape(-1) for p in model.parameters()]))
    torch.testing.assert_close(weights[1], weights[0], rtol=1e-5, atol=1e-7)


def test_lm_converges_in_fewer_iterations_than_adam():
    x, y = _data()
    target = 1e-3

    def first_below(result):
        hits = [row["iteration"] for row in result.history if row["loss"] < target]
        return hits[0] if hits else None

    lm = fit_iterative(_mlp(), x, y, method="lm", iterations=50)
    adam = fit_iterative(_mlp(), x, y, method="adam", lr=1e-2, iterations=300)
    assert first_below(lm) is not None and first_below(lm) <= 30
    assert first_below(adam) is None or first_below(adam) > 3 * first_below(lm)
    assert lm.history[-1]["loss"] < adam.history[-1]["loss"]


def test_history_callback_and_progress():
    x, y = _data(100)
    xv, yv = _data(40, seed=1)
    seen = []

    class Bar:
        updates = 0
        postfix = None

        def update(self, n):
            Bar.updates += n

        def set_postfix(self, values, refresh=True):
            Bar.postfix = values

    result = fit_iterative(
        _mlp(), x, y, x_val=xv, y_val=yv, iterations=5,
        callback=lambda i, row: seen.append((i, row)), progress=Bar(),
    )
    assert isinstance(result, FitResult) and result.iterations == 5
    assert [i for i, _ in seen] == [1, 2, 3, 4, 5]
    assert set(seen[0][1]) == {"iteration", "loss", "r2_train", "loss_val", "r2_val"}
    assert Bar.updates == 5 and "loss" in Bar.postfix
    assert result.history[-1] == seen[-1][1]
    assert result.stop_reason == "iterations" and not result.stopped_early


def test_early_stopping_restores_best_weights():
    x, y = _data(100)
    # a validation target opposite to the training one: the better the fit, the worse the
    # validation MSE, so its minimum is at the first iteration
    xv, yv = x.clone(), -y
    model = _mlp()
    states = {}

    def remember(i, row):
        states[i] = {k: v.clone() for k, v in model.state_dict().items()}

    result = fit_iterative(
        model, x, y, x_val=xv, y_val=yv, iterations=200, patience=4, lr=1e-2, callback=remember
    )
    assert result.stopped_early and result.stop_reason == "patience"
    assert result.iterations == result.best_iteration + 4
    losses = [row["loss_val"] for row in result.history]
    assert result.best_iteration == 1 + losses.index(min(losses))
    for key, value in model.state_dict().items():
        assert torch.equal(value, states[result.best_iteration][key])


def _roundtrip(state):
    buffer = io.BytesIO()
    torch.save(state, buffer)
    buffer.seek(0)
    return torch.load(buffer, weights_only=True)


@pytest.mark.parametrize(
    "method, options",
    [
        ("adam", {"batch_size": 32, "lr": 1e-2}),
        ("lbfgs", {}),
        ("lm", {"weight_decay": 1e-4}),
    ],
)
def test_resume_reaches_the_same_weights(method, options):
    x, y = _data(120)
    xv, yv = _data(40, seed=1)
    dropout = 0.1 if method == "adam" else 0.0
    states = []
    torch.manual_seed(7)
    full_model = _mlp(dropout=dropout)
    torch.manual_seed(7)
    full = fit_iterative(
        full_model, x, y, x_val=xv, y_val=yv, method=method, iterations=12, patience=50,
        checkpoint=lambda s: states.append(_roundtrip(s)), checkpoint_every=4, **options,
    )
    assert [s["iteration"] for s in states] == [4, 8, 12]

    resumed_model = _mlp(seed=99, dropout=dropout)  # other initial weights: all come from state
    torch.manual_seed(1234)  # other RNG state: restored from the checkpoint
    resumed = fit_iterative(
        resumed_model, x, y, x_val=xv, y_val=yv, method=method, iterations=12, patience=50,
        resume=states[0], **options,
    )
    for key, value in full_model.state_dict().items():
        assert torch.equal(value, resumed_model.state_dict()[key]), key
    assert resumed.history == full.history
    assert resumed.best_iteration == full.best_iteration


def test_parameters_subset_only_those_change():
    x, y = _data(80)
    model = _mlp()
    first_before = model[0].weight.detach().clone()
    fit_iterative(model, x, y, iterations=5, parameters=model[3].parameters())
    assert torch.equal(model[0].weight, first_before)


def test_fuzzy_model_lm_with_learnable_peaks():
    x, y = _data(300)
    model = FuzzyLogicModel(2, [3, 3], x_min=[-1, -1], x_max=[1, 1], learnable_peaks=True)
    result = fit_iterative(model, x, y, method="lm", iterations=15)
    assert result.history[-1]["r2_train"] > 0.99
    peaks = model.partitions[0].peaks
    assert not torch.allclose(peaks, torch.tensor([0.0, 0.5, 1.0], dtype=peaks.dtype))


def test_float32_model_on_float64_data():
    x, y = _data(60)
    model = _mlp().float()
    with torch.no_grad():
        initial = float(((model(x.float()) - y.float()) ** 2).mean())
    result = fit_iterative(model, x, y, method="lm", iterations=3)
    assert model[0].weight.dtype == torch.float32
    assert result.history[-1]["loss"] < 0.5 * initial


def test_errors():
    x, y = _data(20)
    model = _mlp()
    valid = r"Invalid method \"sgd\". Must be one of \['adam', 'lbfgs', 'lm', 'varpro'\]"
    with pytest.raises(ValueError, match=valid):
        fit_iterative(model, x, y, method="sgd")
    with pytest.raises(ValueError, match="only for method \"adam\""):
        fit_iterative(model, x, y, method="lbfgs", batch_size=4)
    with pytest.raises(ValueError, match="needs validation data"):
        fit_iterative(model, x, y, patience=3)
    with pytest.raises(ValueError, match=r"\(N, k\).*\(20, 2\) and \(19,\)"):
        fit_iterative(model, x, y[:-1])
    with pytest.raises(ValueError, match="both checkpoint and checkpoint_every"):
        fit_iterative(model, x, y, checkpoint_every=3)
    with pytest.raises(ValueError, match="not parameters of the model"):
        fit_iterative(model, x, y, parameters=[nn.Parameter(torch.zeros(2))])
    with pytest.raises(ValueError, match="NaN"):
        fit_iterative(model, x, torch.full_like(y, float("nan")))
    states = []
    fit_iterative(model, x, y, iterations=2, checkpoint=states.append, checkpoint_every=1)
    with pytest.raises(ValueError, match="expected version 1 of 'lm'"):
        fit_iterative(model, x, y, method="lm", resume=states[0])


def test_interrupt_in_callback_keeps_that_iterations_checkpoint():
    x, y = _data(60)
    states = []

    def interrupt(iteration, row):
        if iteration == 8:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        fit_iterative(_mlp(), x, y, iterations=20, callback=interrupt,
                      checkpoint=states.append, checkpoint_every=4)
    assert states[-1]["iteration"] == 8 and len(states[-1]["history"]) == 8


def test_flat_objective_is_converged_not_stuck():
    # a model whose output does not depend on its parameter: the LM finds no decrease
    class Constant(nn.Module):
        def __init__(self):
            super().__init__()
            self.unused = nn.Parameter(torch.zeros(1, dtype=torch.float64))

        def forward(self, x):
            return x[:, 0] * 0.0 + self.unused.detach()

    x, y = _data(20)
    # it predicts 0, worse than the mean of y: the fit says so
    with pytest.warns(FitWarning, match=r"training R\^2 = -.* < 0, worse than predicting"):
        result = fit_iterative(Constant(), x, y, method="lm", iterations=10)
    assert result.stop_reason == "converged" and result.iterations == 1


# --- divergence -----------------------------------------------------------------------------


@pytest.mark.parametrize("lr", [math.inf, math.nan, -1.0, 0.0])
def test_lr_must_be_positive_and_finite(lr):
    x, y = _data(20)
    with pytest.raises(ValueError, match=rf"lr must be a positive finite number, got {lr!r}"):
        fit_iterative(_mlp(), x, y, lr=lr)


@pytest.mark.parametrize("weight_decay", [math.inf, math.nan, -1.0])
def test_weight_decay_must_be_finite_and_not_negative(weight_decay):
    x, y = _data(20)
    with pytest.raises(ValueError, match=r"weight_decay must be a finite number >= 0, got"):
        fit_iterative(_mlp(), x, y, weight_decay=weight_decay)


def test_adam_at_a_huge_lr_raises_at_the_first_iteration_and_restores_the_weights():
    x, y = _data(100)
    model = _mlp()
    start = {k: v.clone() for k, v in model.state_dict().items()}
    states, rows = [], []
    with pytest.raises(FitDivergedError, match=r"the adam fit diverged at iteration 1: the training "
                       r"loss \(MSE\) .* times its start .*\(lr=1e\+06\).*use a smaller lr, e\.g\. "
                       r"0\.01") as caught:
        fit_iterative(model, x, y, lr=1e6, iterations=50, checkpoint=states.append,
                      checkpoint_every=1, callback=lambda i, row: rows.append(row))
    error = caught.value
    assert isinstance(error, ValueError)
    assert (error.method, error.iteration, error.lr, error.suggested_lr) == ("adam", 1, 1e6, 1e-2)
    # no checkpoint and no callback of the diverged iteration; the weights are the starting ones
    assert states == [] and rows == []
    for key, value in model.state_dict().items():
        assert torch.equal(value, start[key]), key


def test_nan_loss_is_a_divergence_with_the_iteration():
    class Root(nn.Module):
        """y_hat = sqrt(w) x: a step that takes w below zero gives NaN."""

        def __init__(self):
            super().__init__()
            self.w = nn.Parameter(torch.tensor(0.01, dtype=torch.float64))

        def forward(self, x):
            return torch.sqrt(self.w) * x[:, 0]

    x, _ = _data(50)
    y = -2.0 * x[:, 0]  # sqrt(w) cannot reach -2: the gradient drives w down, Adam's first step by 1
    model = Root()
    with pytest.raises(FitDivergedError, match=r"iteration 1: the training loss \(MSE\) is nan") as caught:
        fit_iterative(model, x, y, lr=1.0, iterations=5)
    assert caught.value.suggested_lr == pytest.approx(0.01)
    assert model.w.item() == 0.01


def test_a_recovering_spike_is_not_a_divergence():
    # Adam at lr 1 on this network rises above its starting loss before it settles (measured
    # 10x on the FFNN); that is not a divergence.
    x, y = _data(100)
    model = _mlp()
    with torch.no_grad():
        start = float(((model(x) - y) ** 2).mean())
    result = fit_iterative(model, x, y, lr=1.0, iterations=60)
    losses = [row["loss"] for row in result.history]
    assert max(losses) > start  # the spike the check must tolerate
    assert losses[-1] < start


def test_checkpoint_keeps_the_starting_loss_for_a_resumed_divergence_check():
    x, y = _data(60)
    model = _mlp()
    with torch.no_grad():
        start = float(((model(x) - y) ** 2).mean())
    states = []
    fit_iterative(model, x, y, iterations=4, checkpoint=states.append, checkpoint_every=2)
    assert [s["start_loss"] for s in states] == [start, start]
    resumed = fit_iterative(_mlp(), x, y, iterations=8, resume=states[-1])
    assert resumed.iterations == 8


def test_a_fit_ending_worse_than_the_mean_warns():
    x, y = _data(60)
    model = _linear_model()
    y = y + 5.0  # no bias: the model cannot reach the mean in two small steps
    with pytest.warns(FitWarning, match=r"the adam fit ended with training R\^2 = .* < 0"):
        fit_iterative(model, x[:, :1].repeat(1, 3), y, lr=1e-3, iterations=2)
    with warnings.catch_warnings():
        warnings.simplefilter("error", FitWarning)
        fit_iterative(_mlp(), x, y - 5.0, iterations=50)  # a fit that works is silent
