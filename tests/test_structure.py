"""Structure search (Eq. 6): synthetic functions whose structure is known."""

import dataclasses
import math
import warnings

import numpy as np
import pandas as pd
import pytest
import torch

import neurofuzzy as nf
from conftest import MACKEY_GLASS
from neurofuzzy import structure
from neurofuzzy.errors import FitWarning
from neurofuzzy.flm import FuzzyLogicModel
from neurofuzzy.least_squares import fit_least_squares
from neurofuzzy.structure import StructureResult, StructureSearch


def _mackey_glass(name):
    table = torch.tensor(np.loadtxt(MACKEY_GLASS / f"jang-example4-data.{name}"), dtype=torch.float64)
    return table[:, :4], table[:, 4]  # x(t-18), x(t-12), x(t-6), x(t) -> x(t+6)


def _table(rng, n, k, f, noise=0.0):
    x = rng.uniform(0.0, 1.0, size=(n, k))
    frame = pd.DataFrame(x, columns=[f"x{r}" for r in range(k)])
    frame["y"] = f(x) + noise * rng.standard_normal(n)
    return frame


def _dataset(frame, **kwargs):
    inputs = [c for c in frame.columns if c != "y"]
    return nf.FlightDataset(frame, inputs, "y", **kwargs)


@pytest.fixture
def kink_frame():
    """y = |x0 - 0.5| + 0.3 x1 on a grid whose range is exactly [0, 1]: with 3 evenly spaced
    membership functions on x0 (peak at 0.5) and 1 on x1 the FLM represents it exactly."""
    g = np.linspace(0.0, 1.0, 21)
    x0, x1 = (a.ravel() for a in np.meshgrid(g, g, indexing="ij"))
    return pd.DataFrame({"x0": x0, "x1": x1, "y": np.abs(x0 - 0.5) + 0.3 * x1})


def test_thirteen_inputs_only_the_three_nonlinear_ones_get_more_functions(rng):
    # 13 inputs, all act linearly; x2, x6, x11 also nonlinearly (kink, square, sine bump).
    weights = np.linspace(-1.0, 1.0, 13)

    def f(x):
        return (
            x @ weights
            + 2.0 * np.abs(x[:, 2] - 0.4)
            + 1.5 * x[:, 6] ** 2
            + np.sin(math.pi * x[:, 11])
        )

    ds = _dataset(_table(rng, 3000, 13, f, noise=0.005), split="random", seed=1)
    result = StructureSearch().run(ds)
    grown = {name for name, n in result.mf_counts.items() if n > 1}
    assert grown == {"x2", "x6", "x11"}
    assert result.r2_val >= 0.99
    assert result.model.mf_counts == [result.mf_counts[f"x{r}"] for r in range(13)]


def test_no_arguments_works_and_the_kink_input_gets_three_functions(kink_frame):
    ds = _dataset(kink_frame, split=None)
    result = StructureSearch(score="train", target_r2=1.0 - 1e-10).run(ds)
    assert result.mf_counts == {"x0": 3, "x1": 1}
    assert result.stop_reason == "target_r2"
    x, y = ds.train_tensors()
    with torch.no_grad():
        assert (result.model(x) - y).abs().max().item() < 1e-6  # exact up to the ridge
    # Defaults: validation blocks.
    default = StructureSearch().run(_dataset(kink_frame))
    assert isinstance(default, StructureResult)
    assert default.mf_counts["x0"] >= 3 and default.mf_counts["x1"] == 1
    assert default.r2_val > 0.999


def test_history_rows_grow_the_accepted_structure(kink_frame):
    ds = _dataset(kink_frame, split=None)
    steps = []
    result = StructureSearch(score="train", min_gain=1e-6).run(
        ds, callback=lambda step, best: steps.append((step, dict(best["mf_counts"])))
    )
    history = result.history
    assert history[0]["step"] == 0 and history[0]["move"] == "start" and history[0]["accepted"]
    assert history[0]["input"] is None and history[0]["mf_counts"] == {"x0": 1, "x1": 1}
    n_steps = history[-1]["step"]
    accepted = [history[0]["mf_counts"]]
    for step in range(1, n_steps + 1):
        rows = [row for row in history if row["step"] == step]
        assert rows and all(row["move"] in ("+1", "+2") for row in rows)  # no ridge with "train"
        for row in rows:  # each grows the previous accepted structure on one input
            expected = dict(accepted[-1])
            expected[row["input"]] += int(row["move"])
            assert row["mf_counts"] == expected
            assert row["n_cells"] == math.prod(expected.values())
            assert row["n_parameters"] == row["n_cells"] * 3
        winners = [row for row in rows if row["accepted"]]
        assert len(winners) <= 1
        if winners:
            assert winners[0]["r2_train"] == max(row["r2_train"] for row in rows)
            accepted.append(winners[0]["mf_counts"])
    # The last step is the rejected one (no gain passes the test); the callback saw the rest.
    assert result.stop_reason == "min_gain"
    assert not any(row["accepted"] for row in history if row["step"] == n_steps)
    assert [counts for _, counts in steps] == accepted
    assert result.mf_counts == accepted[-1]
    assert result.seconds > 0.0


def test_budgets_stop_the_search(kink_frame):
    ds = _dataset(kink_frame, split=None)
    capped = StructureSearch(score="train", max_cells=2).run(ds)
    assert capped.n_cells <= 2 and capped.stop_reason == "max_cells"
    ones = StructureSearch(score="train", max_mfs=1).run(ds)
    assert ones.mf_counts == {"x0": 1, "x1": 1} and ones.stop_reason == "max_mfs"
    assert len(ones.history) == 1
    # 8 training rows and 3 consequents per cell: at most 2 cells with the training score.
    small = _dataset(kink_frame.iloc[::55].reset_index(drop=True), split=None)
    few = StructureSearch(score="train", min_gain=0.0).run(small)
    assert few.n_cells * 3 <= small.n_train and few.stop_reason == "n_samples"


def test_cv_scores_held_out_folds_and_fits_the_chosen_model_on_all_rows(rng):
    frame = _table(rng, 600, 3, lambda x: np.sin(3.0 * x[:, 0]) + x[:, 1], noise=0.01)
    ds = _dataset(frame)
    result = StructureSearch(score="cv", n_folds=4).run(ds)
    assert result.mf_counts["x0"] > 1 and result.mf_counts["x2"] == 1
    with torch.no_grad():
        r2_all = nf.r2_score(result.model(ds.x), ds.y).item()
    assert result.r2_train == pytest.approx(r2_all, abs=1e-12)
    assert result.r2_val < result.r2_train  # out-of-fold predictions fit worse


def test_threads_give_the_same_result_as_a_serial_loop(rng):
    frame = _table(rng, 300, 3, lambda x: np.abs(x[:, 0] - 0.3) + x[:, 1] * x[:, 2])
    ds = _dataset(frame)
    serial = StructureSearch(n_jobs=1).run(ds)
    threaded = StructureSearch(n_jobs=2).run(ds)
    assert serial.mf_counts == threaded.mf_counts
    # two threads fit the candidates of a step two at a time, so the history may hold more rows;
    # every row of the serial search is among them, with the same score
    threaded_rows = {(r["step"], r["move"], r["input"]): r["r2_val"] for r in threaded.history}
    assert all(threaded_rows[(r["step"], r["move"], r["input"])] == r["r2_val"] for r in serial.history)
    assert torch.equal(serial.model.coefficients, threaded.model.coefficients)


def test_candidate_fit_warnings_go_to_their_history_rows():
    # x1 takes only the two ends of its range: a middle function on it has grade 0 on every
    # sample, and fit_least_squares warns about the unfired cells of those candidates only.
    rng = np.random.default_rng(3)
    x0 = rng.uniform(0.0, 1.0, 400)
    x1 = np.where(rng.uniform(size=400) < 0.5, 0.0, 1.0)
    frame = pd.DataFrame({"x0": x0, "x1": x1, "y": np.sin(4 * x0) + x1})
    ds = _dataset(frame, split=None)
    # no relative-gain test, so that x1 (whose one function explains it) gets a second and a third
    result = StructureSearch(score="train", min_gain=1e-9, min_rel_gain=0.0, max_mfs=3).run(ds)
    warned = [row for row in result.history if row["warnings"]]
    assert warned and all(row["mf_counts"]["x1"] >= 3 for row in warned)
    assert all(not row["warnings"] for row in result.history if row["mf_counts"]["x1"] < 3)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"score": "bogus"}, r"Must be one of \['auto', 'val', 'cv', 'train'\]"),
        ({"max_cells": 0}, "max_cells must be an integer >= 1"),
        ({"max_mfs": 2.5}, "max_mfs must be an integer >= 1"),
        ({"n_jobs": 0}, "n_jobs must be None or an integer >= 1"),
        ({"min_gain": -1.0}, "min_gain must be >= 0"),
        ({"target_r2": 1.5}, "target_r2 must be <= 1"),
        ({"n_folds": 0}, "n_folds must be None or an integer >= 1"),
        ({"gap": -1}, "gap must be None or an integer >= 0"),
        ({"ridge": -1.0}, "ridge must be None or a finite number >= 0"),
        ({"min_rel_gain": 1.0}, r"min_rel_gain must be in \[0, 1\)"),
        ({"look_ahead": 0}, "look_ahead must be an integer >= 1"),
    ],
)
def test_bad_options_raise(kwargs, message):
    with pytest.raises(ValueError, match=message):
        StructureSearch(**kwargs)


def test_val_score_needs_validation_rows(kink_frame):
    with pytest.raises(ValueError, match="no validation rows"):
        StructureSearch(score="val").run(_dataset(kink_frame, split=None))


def test_constant_target_raises(kink_frame):
    frame = kink_frame.assign(y=2.0)
    with pytest.raises(ValueError, match=r"target is constant \(2\.0\).*R\^2 \(Eq\. 6\) is undefined"):
        StructureSearch(score="train").run(_dataset(frame, split=None))


def test_look_ahead_finds_an_odd_effect_that_one_more_function_misses(rng):
    # tanh about the middle of x0's range is odd: a second function adds only an even,
    # quadratic term (no gain), a third, peaked in the middle, captures it
    frame = _table(rng, 2000, 2, lambda x: np.tanh(6.0 * (x[:, 0] - 0.5)) + 0.5 * x[:, 1], 0.01)
    ds = _dataset(frame, split="random", seed=0)
    stalled = StructureSearch(score="val", look_ahead=1).run(ds)
    assert stalled.mf_counts == {"x0": 1, "x1": 1} and stalled.stop_reason == "min_gain"
    assert stalled.r2_val < 0.97
    found = StructureSearch(score="val").run(ds)
    assert found.mf_counts["x0"] >= 3 and found.mf_counts["x1"] == 1
    assert found.r2_val > 0.999
    assert any(row["move"] == "+2" and row["accepted"] for row in found.history)


def test_the_backward_pass_of_a_small_val_table_finds_what_the_forward_pass_missed(rng):
    # the odd tanh of the look-ahead test on 500 rows (400 to fit, at most _CV_MAX_ROWS): with
    # one function more per step the forward pass stalls at (1, 1); the backward pass, from the
    # uniform grid the budgets allow, keeps the functions x0 needs. (It may keep some on x1 too:
    # at R^2 0.9998 a hundred validation rows cannot tell them from none.)
    def f(x):
        return np.tanh(6.0 * (x[:, 0] - 0.5)) + 0.5 * x[:, 1]

    frame, test = _table(rng, 500, 2, f, 0.01), _dataset(_table(rng, 5000, 2, f, 0.01), split=None)
    result = StructureSearch(score="val", look_ahead=1).run(_dataset(frame))
    history = result.history
    forward = [row for row in history if row["move"] in ("start", "+1")]
    assert not any(row["accepted"] for row in forward[1:]) and forward[0]["r2_val"] < 0.97
    grid = next(row for row in history if row["move"] == "grid")
    assert grid["mf_counts"]["x0"] == grid["mf_counts"]["x1"] > 1 and not grid["accepted"]
    # each backward step removes one function from one input of the previous step's best
    backward = [row for row in history if row["move"] == "-1"]
    previous = grid["mf_counts"]
    for step in sorted({row["step"] for row in backward}):
        rows = [row for row in backward if row["step"] == step]
        assert all(sum(previous.values()) - sum(row["mf_counts"].values()) == 1 for row in rows)
        previous = max(rows, key=lambda row: row["r2_val"])["mf_counts"]
    # only the row of its result is accepted: the structure returned
    (chosen,) = [row for row in backward if row["accepted"]]
    assert chosen["mf_counts"] == result.mf_counts and chosen["r2_val"] > forward[0]["r2_val"]
    assert result.mf_counts["x0"] >= 3 and result.r2_val > 0.999
    with torch.no_grad():
        assert nf.r2_score(result.model(test.x), test.y).item() > 0.999


def test_closed_form_cross_validation_equals_one_fit_per_fold():
    from neurofuzzy._heldout import BlockCV
    from neurofuzzy.least_squares import _design_kernel

    x, y = _mackey_glass("trn")
    x_min, x_max = x.min(dim=0).values, x.max(dim=0).values
    z = (x - x_min) / (x_max - x_min)
    folds = [(round(f * 500 / 7), round((f + 1) * 500 / 7)) for f in range(7)]
    gap, ridge = 6, 1e-6
    cv = BlockCV(z, y, folds, gap)
    for counts in [(2, 2, 2, 2), (6, 5, 5, 2)]:  # through the normal matrix and the kernel
        model = FuzzyLogicModel(4, list(counts), x_min=x_min, x_max=x_max)
        n_params = model.n_cells * 5
        lam = ridge * float(_design_kernel(model, z).diagonal().sum()) / n_params
        pooled = torch.empty_like(y)
        for lo, hi in folds:
            keep = torch.ones(500, dtype=torch.bool)
            keep[max(0, lo - gap):hi + gap] = False
            fold = FuzzyLogicModel(**model.hparams)
            # the same lambda as the closed form, which uses the whole table's trace
            trace = float(_design_kernel(fold, z[keep]).diagonal().sum())
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", FitWarning)
                fit_least_squares(fold, x[keep], y[keep], ridge=lam * n_params / trace)
            with torch.no_grad():
                pooled[lo:hi] = fold(x[lo:hi])
        full = FuzzyLogicModel(**model.hparams)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FitWarning)
            fit_least_squares(full, x, y, ridge=ridge)
        with torch.no_grad():
            r2_train = nf.r2_score(full(x), y).item()
        r2_pooled = nf.r2_score(pooled, y).item()
        (cholesky,) = cv.score(counts, [ridge])
        eigen, _ = cv.score(counts, [ridge, 1e-8])
        for r2_val, r2_fit in (cholesky, eigen):
            # 1 - R^2 to 1e-6 relative (the fold fits' linear anchors use their own ridge)
            assert (1 - r2_val) == pytest.approx(1 - r2_pooled, rel=1e-6)
            assert (1 - r2_fit) == pytest.approx(1 - r2_train, rel=1e-6)


def test_ridge_none_is_chosen_on_the_grid_and_a_given_ridge_is_kept(rng):
    frame = _table(rng, 400, 2, lambda x: np.sin(5.0 * x[:, 0]) * x[:, 1], noise=0.01)
    ds = _dataset(frame)
    chosen = StructureSearch().run(ds)
    assert chosen.score == "cv" and chosen.ridge in structure._RIDGES
    grid_rows = [row for row in chosen.history if row["move"] == "ridge"]
    assert grid_rows and grid_rows[-1]["ridge"] == chosen.ridge
    kept = StructureSearch(ridge=1e-6).run(ds)
    assert kept.ridge == 1e-6 and {row["ridge"] for row in kept.history} == {1e-6}
    assert not any(row["move"] == "ridge" for row in kept.history)


def test_auto_score_cross_validates_small_tables_and_validates_large_ones(rng, monkeypatch):
    frame = _table(rng, 600, 2, lambda x: np.sin(3.0 * x[:, 0]) + x[:, 1], noise=0.01)
    ds = _dataset(frame)
    small = StructureSearch().run(ds)
    assert small.score == "cv" and small.n_folds == 10 and small.gap is not None
    with torch.no_grad():  # cross-validated: the model is fitted on all rows
        assert small.r2_train == pytest.approx(nf.r2_score(small.model(ds.x), ds.y).item(), abs=1e-9)
    monkeypatch.setattr(structure, "_CV_MAX_ROWS", 500)
    large = StructureSearch().run(ds)
    assert large.score == "val" and large.n_folds is None
    x_val, y_val = ds.val_tensors()
    with torch.no_grad():
        assert large.r2_val == pytest.approx(nf.r2_score(large.model(x_val), y_val).item(), abs=1e-12)


def test_threads_give_the_same_result_as_a_serial_loop_where_they_are_used(rng, monkeypatch):
    monkeypatch.setattr(structure, "_PARALLEL_MIN_FLOPS", 0.0)  # threads for every fit
    frame = _table(rng, 1500, 3, lambda x: np.abs(x[:, 0] - 0.3) + x[:, 1] * x[:, 2])
    ds = _dataset(frame)
    serial = StructureSearch(n_jobs=1).run(ds)
    threaded = StructureSearch(n_jobs=2).run(ds)
    assert serial.score == threaded.score == "val"
    assert serial.mf_counts == threaded.mf_counts
    # two threads fit the candidates of a step two at a time, so the history may hold more rows;
    # every row of the serial search is among them, with the same score
    threaded_rows = {(r["step"], r["move"], r["input"]): r["r2_val"] for r in threaded.history}
    assert all(threaded_rows[(r["step"], r["move"], r["input"])] == r["r2_val"] for r in serial.history)
    assert torch.equal(serial.model.coefficients, threaded.model.coefficients)


def test_correlation_length_of_autoregressive_residuals():
    # residuals AR(1) with coefficient 0.9: autocorrelation 0.9^l, below 1/e from lag 10
    generator = np.random.default_rng(0)
    n = 20000
    e = np.zeros(n)
    for i in range(1, n):
        e[i] = 0.9 * e[i - 1] + generator.standard_normal()
    x = torch.tensor(generator.uniform(size=(n, 2)))
    y = 2.0 * x[:, 0] - x[:, 1] + torch.tensor(e)
    assert 9 <= structure._correlation_length(x, y) <= 11
    assert structure._correlation_length(x, x[:, 0] + torch.randn(n, dtype=torch.float64)) == 1


def test_default_search_on_mackey_glass_reaches_the_configured_accuracy():
    # issue 15: the default search, no option set, test RMSE <= 0.0013 on the .chk file
    x, y = _mackey_glass("trn")
    frame = pd.DataFrame(np.column_stack([x.numpy(), y.numpy()]), columns=["a", "b", "c", "d", "y"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FitWarning)  # cells of the chosen grid that no row fires
        result = StructureSearch().run(_dataset(frame))
    x_chk, y_chk = _mackey_glass("chk")
    with torch.no_grad():
        rmse = float(((result.model(x_chk) - y_chk) ** 2).mean().sqrt())
    assert result.score == "cv" and result.n_folds == 10
    assert rmse <= 0.0013, (result.mf_counts, rmse)


def test_trainer_structure_section_has_the_search_defaults():
    import inspect

    from neurofuzzy.trainer.config import StructureConfig

    search = {name: p.default for name, p in inspect.signature(StructureSearch).parameters.items()}
    section = dataclasses.asdict(StructureConfig())
    section.pop("enabled")
    assert section == {name: search[name] for name in section}
    assert set(search) - set(section) == {"learnable_peaks"}  # set by the fit method


def test_trainer_refits_with_the_resolved_score_and_ridge(tmp_path, monkeypatch):
    # score "auto" resolves to "cv" on a small table: the model is fitted on all rows and the
    # held-out R^2 is the search's, and the hybrid fit takes the search's ridge
    from neurofuzzy.trainer.runner import run

    rng = np.random.default_rng(0)
    x = rng.uniform(-1.0, 1.0, size=(300, 2))
    table = pd.DataFrame({"a": x[:, 0], "b": x[:, 1], "y": np.tanh(2.0 * x[:, 0]) + 0.3 * x[:, 1]})
    raw = {"name": "auto", "data": {"train": table, "inputs": ["a", "b"], "target": "y"},
           "fit": {"method": "hybrid", "iterations": 3, "ridge": 0.5},  # not on the ridge grid
           "output": {"runs_dir": str(tmp_path), "tensorboard": False, "figure": False}}
    ridges = []
    hybrid = nf.fit_hybrid

    def spy(*args, **kwargs):
        ridges.append(kwargs["ridge"])
        return hybrid(*args, **kwargs)

    monkeypatch.setattr(nf, "fit_hybrid", spy)
    result = run(raw)
    assert result.structure.score == "cv" and result.structure.ridge in structure._RIDGES
    assert ridges == [result.structure.ridge]
    assert result.metrics["r2_val"] == result.structure.r2_val
    assert result.model.x_min.tolist() == pytest.approx(table[["a", "b"]].min().tolist())


@pytest.mark.parametrize(("structure_section", "message"), [
    ({"min_rel_gain": 1.0}, r"^structure\.min_rel_gain: expected a fraction in \[0, 1\), got 1\.0"),
    ({"look_ahead": 0}, r"^structure\.look_ahead: expected a positive integer, got 0"),
    ({"n_folds": 0}, r"^structure\.n_folds: expected a positive integer, got 0"),
    ({"gap": -1}, r"^structure\.gap: expected a number >= 0, got -1"),
    ({"target_r2": 1.5}, r"^structure\.target_r2: expected an R\^2 <= 1 or null, got 1\.5"),
    ({"score": "loo"}, r"^structure\.score: expected one of"),
])
def test_trainer_structure_section_errors_name_the_key(structure_section, message):
    from neurofuzzy.trainer.config import ConfigError, load_config

    raw = {"data": {"train": "x.csv", "inputs": ["a"], "target": "y"}, "structure": structure_section}
    with pytest.raises(ConfigError, match=message):
        load_config(raw)
