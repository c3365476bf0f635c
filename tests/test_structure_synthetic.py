"""Structure search on 13-input tables whose structure is known (tests/_structure_tables.py):
it grows exactly the inputs with a nonlinear effect, and its model is within 0.002 of R^2 (on
an independent test table) of the best grid of the same cell budget (grids on the three
nonlinear inputs with a quarter of the budget or more; smaller ones test worse at these sizes)."""

import math
import time
import warnings

import pytest
import torch
from _structure_tables import LINEAR, NOISE, NONLINEAR, grids, known_table

import neurofuzzy as nf
from neurofuzzy.errors import FitWarning
from neurofuzzy.flm import FuzzyLogicModel
from neurofuzzy.least_squares import fit_least_squares
from neurofuzzy.structure import StructureSearch

INPUTS = [f"x{r}" for r in range(13)]


def _r2(model, table) -> float:
    with torch.no_grad():
        return nf.r2_score(model(table.x), table.y).item()


def _search_and_best_grid(n_rows: int, max_mfs: int):
    ds = nf.FlightDataset(known_table(n_rows, seed=0), INPUTS, "y")
    test = nf.FlightDataset(known_table(20000, seed=1), INPUTS, "y", split=None)
    # CPU seconds of this process: the wall time of a shared machine measures the other jobs
    start = time.process_time()
    result = StructureSearch().run(ds)
    seconds = time.process_time() - start
    x, y = (ds.x, ds.y) if result.score == "cv" else ds.train_tensors()
    best = -math.inf
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FitWarning)
        for grid in grids(NONLINEAR, result.n_cells, max_mfs, min_cells=result.n_cells // 4):
            counts = [grid.get(name, 1) for name in INPUTS]
            model = FuzzyLogicModel(13, counts, x_min=result.model.x_min, x_max=result.model.x_max)
            fit_least_squares(model, x, y, ridge=result.ridge)
            best = max(best, _r2(model, test))
    return result, _r2(result.model, test), best, seconds


def _check(result, r2_test, best):
    grown = {name for name, n in result.mf_counts.items() if n > 1}
    assert grown == set(NONLINEAR), result.mf_counts
    assert all(result.mf_counts[name] == 1 for name in LINEAR + NOISE)
    # the odd effects (x2, x11) need at least three functions
    assert result.mf_counts["x2"] >= 3 and result.mf_counts["x11"] >= 3
    assert r2_test >= best - 0.002, (result.mf_counts, r2_test, best)


def test_thirteen_inputs_two_thousand_rows():
    result, r2_test, best, _ = _search_and_best_grid(2000, max_mfs=6)
    _check(result, r2_test, best)
    assert r2_test > 0.99


@pytest.mark.slow
def test_thirteen_inputs_twenty_thousand_rows_in_under_ten_seconds():
    result, r2_test, best, seconds = _search_and_best_grid(20000, max_mfs=8)
    _check(result, r2_test, best)
    assert r2_test > 0.999
    assert seconds < 10.0
