"""fit_least_squares: exact consequents of a known TSK system, warnings, dense = sparse."""

import os
import subprocess
import sys
import warnings

import numpy as np
import pytest
import torch
from conftest import MACKEY_GLASS

import neurofuzzy.least_squares as least_squares
from neurofuzzy.errors import FitWarning
from neurofuzzy.flm import FuzzyLogicModel
from neurofuzzy.least_squares import fit_least_squares

F64 = torch.float64


def _known_tsk(mf_counts, n_samples, low=-0.3, high=1.3, seed=0):
    """A random piecewise-linear TSK system and samples of it over [low, high] (scaled units)."""
    generator = torch.Generator().manual_seed(seed)
    k = len(mf_counts)
    x_min = torch.linspace(-2.0, 1.0, k, dtype=F64)
    x_max = x_min + torch.linspace(1.0, 5.0, k, dtype=F64)
    truth = FuzzyLogicModel(k, mf_counts, x_min=x_min, x_max=x_max)
    with torch.no_grad():
        truth.coefficients.copy_(
            torch.randn(truth.coefficients.shape, generator=generator, dtype=F64)
        )
    z = low + (high - low) * torch.rand(n_samples, k, generator=generator, dtype=F64)
    x = x_min + z * (x_max - x_min)
    with torch.no_grad():
        y = truth(x)
    return truth, x, y


def _fresh(truth):
    return FuzzyLogicModel(**truth.hparams)


def test_recovers_exact_consequents_of_a_known_tsk_system():
    # Samples beyond the shoulders make every consequent identifiable (inside [0, 1] the
    # directions p_r = 1, p_0 = -peak of input r's MF leave the output unchanged).
    truth, x, y = _known_tsk([3, 2, 1, 2], 4000)
    model = _fresh(truth)
    result = fit_least_squares(model, x, y, ridge=0.0)
    assert torch.allclose(model.coefficients, truth.coefficients, atol=1e-8)
    assert result.iterations == 1 and result.seconds > 0
    assert result.history[0]["loss"] < 1e-20
    assert result.history[0]["r2_train"] == pytest.approx(1.0, abs=1e-12)


def test_default_ridge_reproduces_the_output_inside_the_range():
    truth, x, y = _known_tsk([3, 3, 1], 3000, low=0.0, high=1.0)
    model = _fresh(truth)
    fit_least_squares(model, x, y)
    x_test = truth.x_min + torch.rand(500, 3, dtype=F64) * (truth.x_max - truth.x_min)
    with torch.no_grad():
        assert torch.allclose(model(x_test), truth(x_test), atol=1e-6)


def test_fit_is_the_sse_minimum():
    truth, x, y = _known_tsk([2, 3], 600)
    y = y + 0.1 * torch.sin(7 * x[:, 0]) * torch.cos(3 * x[:, 1])  # not representable
    model = _fresh(truth)
    fit_least_squares(model, x, y, ridge=0.0)
    best = ((model(x) - y) ** 2).sum()
    (grad,) = torch.autograd.grad(best, model.coefficients)
    assert grad.abs().max() < 1e-9 * len(y)
    with torch.no_grad():
        model.coefficients.add_(1e-3 * torch.randn_like(model.coefficients))
        assert ((model(x) - y) ** 2).sum() > best


def test_chunked_and_sparse_paths_equal_the_dense_solve(monkeypatch):
    truth, x, y = _known_tsk([3, 1, 4, 2], 3000)
    dense = _fresh(truth)
    fit_least_squares(dense, x, y, ridge=1e-10)
    chunked = _fresh(truth)
    fit_least_squares(chunked, x, y, ridge=1e-10, chunk_size=37)
    monkeypatch.setattr(least_squares, "_DENSE_MAX_PARAMETERS", 10)
    sparse = _fresh(truth)
    fit_least_squares(sparse, x, y, ridge=1e-10)
    assert torch.allclose(chunked.coefficients, dense.coefficients, atol=1e-9)
    assert torch.allclose(sparse.coefficients, dense.coefficients, atol=1e-9)
    assert torch.allclose(sparse.coefficients, truth.coefficients, atol=1e-6)


def test_banded_solve_equals_the_dense_one(monkeypatch):
    # 2 x 5 x 4 x 3 functions on 4 of 6 inputs: P = 840; cells renumbered by decreasing count
    # (strides 24, 6, 2, 1) are at most 33 apart, blocks of 34 * 7 = 238 parameters
    truth, x, y = _known_tsk([2, 1, 5, 4, 1, 3], 6000)
    y = y + 0.05 * torch.sin(9 * x[:, 2])  # not representable
    banded = _fresh(truth)
    fit_banded = fit_least_squares(banded, x, y, ridge=1e-8)
    monkeypatch.setattr(least_squares, "_BANDED_MAX_FRACTION", 0.0)
    dense = _fresh(truth)
    fit_dense = fit_least_squares(dense, x, y, ridge=1e-8)
    assert least_squares._band_order(banded)[1] == 33
    with torch.no_grad():
        assert torch.allclose(banded(x), dense(x), atol=1e-9)
    assert fit_banded.history[0]["r2_train"] == pytest.approx(fit_dense.history[0]["r2_train"], abs=1e-12)


def test_kernel_solve_with_fewer_samples_than_parameters_equals_the_normal_equations(monkeypatch):
    truth, x, y = _known_tsk([4, 4, 3, 2], 300, low=0.0, high=1.0)  # 96 cells x 5 = 480 > 300
    y = y + 0.1 * torch.sin(7 * x[:, 0])
    x_test = truth.x_min + torch.rand(1000, 4, dtype=F64) * (truth.x_max - truth.x_min)
    fits = {}
    for name, limit in (("kernel", 4096), ("normal", 0)):
        monkeypatch.setattr(least_squares, "_DUAL_MAX_SAMPLES", limit)
        model = _fresh(truth)
        with pytest.warns(FitWarning, match="300 samples for 480"):
            result = fit_least_squares(model, x, y, ridge=1e-6)
        with torch.no_grad():
            fits[name] = (model(x), model(x_test), result.history[0])
    (train_k, test_k, row_k), (train_n, test_n, row_n) = fits["kernel"], fits["normal"]
    assert torch.allclose(train_k, train_n, atol=1e-8) and torch.allclose(test_k, test_n, atol=1e-6)
    assert row_k["ridge"] == pytest.approx(row_n["ridge"], rel=1e-12)
    assert row_k["r2_train"] == pytest.approx(row_n["r2_train"], abs=1e-10)


def test_reported_fit_equals_the_model_output():
    # loss and R^2 come from the solve (normal blocks or kernel residual), not a forward pass
    for counts, n in (([3, 2, 2], 2000), ([4, 4, 3], 150)):
        truth, x, y = _known_tsk(counts, n, low=0.0, high=1.0)
        y = y + 0.2 * torch.cos(5 * x[:, 1])
        model = _fresh(truth)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FitWarning)
            row = fit_least_squares(model, x, y).history[0]
        with torch.no_grad():
            y_hat = model(x)
        assert row["loss"] == pytest.approx(float(((y_hat - y) ** 2).mean()), rel=1e-8)
        assert row["r2_train"] == pytest.approx(float(1 - ((y_hat - y) ** 2).sum() / ((y - y.mean()) ** 2).sum()), abs=1e-10)


def test_unfired_cells_warn_by_membership_index():
    truth, x, y = _known_tsk([3, 2], 500, low=0.0, high=0.45)  # input 0 never reaches its MF 2
    model = FuzzyLogicModel(2, [3, 2], x_min=truth.x_min, x_max=truth.x_max,
                            input_names=["alpha", "q"])
    with pytest.warns(FitWarning, match=r"2 of 6 fuzzy cells.*\(alpha=2, q=0\), \(alpha=2, q=1\)"):
        fit_least_squares(model, x, y)
    assert torch.allclose(model(x), y, atol=1e-6)
    # the unfired cells fall back to the global linear fit, the least-squares plane of all samples
    plane = FuzzyLogicModel(2, [1, 1], x_min=truth.x_min, x_max=truth.x_max)
    fit_least_squares(plane, x, y)
    assert torch.allclose(model.coefficients[4:], plane.coefficients.expand(2, 3), atol=1e-10)
    beyond = truth.x_min + torch.tensor([[2.0, 0.5]], dtype=F64) * (truth.x_max - truth.x_min)
    assert torch.allclose(model(beyond), plane(beyond), atol=1e-10)


@pytest.mark.parametrize("dense_max", [4096, 5])
def test_singular_normal_matrix_without_ridge_warns_and_solves(dense_max, monkeypatch):
    monkeypatch.setattr(least_squares, "_DENSE_MAX_PARAMETERS", dense_max)  # dense, sparse path
    truth, x, y = _known_tsk([3, 2], 500, low=0.0, high=0.45)
    model = _fresh(truth)
    with pytest.warns(FitWarning) as record:
        fit_least_squares(model, x, y, ridge=0.0)
    assert any("singular" in str(w.message) for w in record)
    assert torch.allclose(model(x), y, atol=1e-8)


def test_too_few_samples_warn():
    truth, x, y = _known_tsk([2, 2], 10)
    with pytest.warns(FitWarning, match="10 samples for 12 consequent parameters"):
        fit_least_squares(_fresh(truth), x, y)


def test_all_single_mf_is_ordinary_linear_regression():
    generator = torch.Generator().manual_seed(3)
    x = torch.randn(200, 3, generator=generator, dtype=F64)
    y = 0.5 + x @ torch.tensor([1.0, -2.0, 3.0], dtype=F64)
    model = FuzzyLogicModel(3, [1, 1, 1], x_min=[-1.0, -1.0, -1.0], x_max=[1.0, 1.0, 1.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fit_least_squares(model, x, y, ridge=0.0)
    # on z = (x + 1) / 2: y = 0.5 + sum_r c_r (2 z_r - 1)
    expected = torch.tensor([[0.5 - 1.0 + 2.0 - 3.0, 2.0, -4.0, 6.0]], dtype=F64)
    assert torch.allclose(model.coefficients, expected, atol=1e-10)


def test_constant_target_has_no_r2():
    model = FuzzyLogicModel(1, [2])
    x = torch.rand(20, 1, dtype=F64)
    result = fit_least_squares(model, x, torch.full((20,), 2.5, dtype=F64))
    assert "r2_train" not in result.history[0]
    assert torch.allclose(model(x), torch.full((20,), 2.5, dtype=F64))


def test_bad_input_raises():
    model = FuzzyLogicModel(2, [2, 2], input_names=["a", "b"])
    x = torch.rand(20, 2, dtype=F64)
    y = torch.rand(20, dtype=F64)
    with pytest.raises(ValueError, match=r"y must have shape \(20,\)"):
        fit_least_squares(model, x, y[:, None])
    bad = y.clone()
    bad[4] = float("nan")
    with pytest.raises(ValueError, match="first at row 4"):
        fit_least_squares(model, x, bad)
    with pytest.raises(ValueError, match="ridge"):
        fit_least_squares(model, x, y, ridge=-1.0)
    with pytest.raises(ValueError, match="chunk_size"):
        fit_least_squares(model, x, y, chunk_size=0)
    with pytest.raises(TypeError, match="FuzzyLogicModel"):
        fit_least_squares(torch.nn.Linear(2, 1), x, y)
    with pytest.raises(ValueError, match="no samples"):
        fit_least_squares(model, x[:0], y[:0])


def test_too_many_active_inputs_raise_before_allocating():
    model = FuzzyLogicModel(13, [2] * 13)  # 8192 active cells per sample
    x = torch.rand(10, 13, dtype=F64)
    with pytest.raises(ValueError, match="13 inputs with more than one.*8192 cells"):
        fit_least_squares(model, x, x.sum(dim=1))


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
def test_cuda_matches_cpu():
    truth, x, y = _known_tsk([3, 2, 2], 2000)
    cpu = _fresh(truth)
    fit_least_squares(cpu, x, y)
    gpu = _fresh(truth).to("cuda")
    fit_least_squares(gpu, x.cuda(), y.cuda())
    assert torch.allclose(gpu.coefficients.cpu(), cpu.coefficients, atol=1e-8)


def _mackey_glass(name):
    table = torch.tensor(np.loadtxt(MACKEY_GLASS / f"jang-example4-data.{name}"), dtype=F64)
    return table[:, :4], table[:, 4]  # x(t-18), x(t-12), x(t-6), x(t) -> x(t+6)


@pytest.mark.parametrize(("mf_counts", "low", "high"),
                         [([2, 2, 2, 2], 0.0050, 0.0060), ([3, 3, 3, 3], 0.0010, 0.0016)])
def test_mackey_glass_grids_generalise(mf_counts, low, high):
    # README of the data: a 2-MF triangular grid with one solve gives checking RMSE 0.0055; with
    # shoulders and a partition of unity a 3-MF grid improves on it instead of overfitting
    # (13 of its 81 cells see no training sample; 12 checking rows lie outside the training range)
    x, y = _mackey_glass("trn")
    x_chk, y_chk = _mackey_glass("chk")
    model = FuzzyLogicModel(4, mf_counts, x_min=x.min(dim=0).values, x_max=x.max(dim=0).values)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FitWarning)
        fit_least_squares(model, x, y)
    with torch.no_grad():
        rmse = float(((model(x_chk) - y_chk) ** 2).mean().sqrt())
    assert low < rmse < high


_MILLION_SAMPLE_FIT = """
import resource, torch
from neurofuzzy.flm import FuzzyLogicModel
from neurofuzzy.least_squares import fit_least_squares
generator = torch.Generator().manual_seed(0)
counts = [4, 3, 2, 2] + [1] * 9
truth = FuzzyLogicModel(13, counts)
with torch.no_grad():
    truth.coefficients.copy_(torch.randn(truth.coefficients.shape, generator=generator,
                                         dtype=torch.float64))
x = torch.rand(1_000_000, 13, generator=generator, dtype=torch.float64)
with torch.no_grad():
    y = truth(x)
result = fit_least_squares(FuzzyLogicModel(13, counts), x, y)
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, result.history[0]["r2_train"])
"""


@pytest.mark.slow
def test_million_samples_thirteen_inputs_fit_within_4_gib():
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    done = subprocess.run([sys.executable, "-c", _MILLION_SAMPLE_FIT], capture_output=True,
                          text=True, env=env, timeout=600, check=True)
    max_rss_kib, r2 = done.stdout.split()
    assert int(max_rss_kib) < 4 * 1024 * 1024
    assert float(r2) == pytest.approx(1.0, abs=1e-9)
