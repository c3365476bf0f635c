"""Structure search: robustness to its options, known structure at 13 x 20,000, thread pool.

    .venv/bin/python bench/structure_search.py [--threads N] [--skip-synthetic] [--skip-pool] [--skip-val-lattice]

Prints three tables, every number measured in this run (wall and CPU seconds of this process;
on a shared machine the wall time also measures the other jobs):

1. Mackey-Glass (``jang-example4-data.trn`` to fit, ``.chk`` to test): the default
   ``StructureSearch()`` beside one option changed at a time (score, folds, ridge, gain tests,
   budgets, look-ahead) and the search that ``configs/mackey_glass_flm.yaml`` configured before
   its defaults needed no tuning (cv, 5 folds, ridge 1e-8, min_gain 1e-6; the file now takes the
   defaults); test RMSE, structure, stop reason, seconds; the median and worst test RMSE over the
   grid.
2. The 13-input table of ``tests/_structure_tables.py`` (20,000 rows; nonlinear in x2 (odd),
   x6 (even), x11 (odd, times x2); linear in four inputs; six pure-noise inputs): the inputs the
   default search grows, its R^2 on an independent 20,000-row test table, and the best test
   R^2 of every grid on the three nonlinear inputs within the search's cell budget.
3. The thread pool: two candidate fits one after the other against two threads, at growing fit
   sizes (estimated flops, ``_FitScorer.cost``), the measurement behind
   ``structure._PARALLEL_MIN_FLOPS``; and the whole search with ``n_jobs=1`` and 2.
4. ``score="val"`` on Mackey-Glass against every grid it could reach: all grids of 16 to 300
   cells fitted on the 400 training rows at the val search's ridge, ranked by their R^2 on the
   validation blocks (what the val search sees), with their test RMSE: whether the val search's
   choice is limited by its 400 rows or by its greedy path.
"""

from __future__ import annotations

import argparse
import itertools
import math
import os
import statistics
import sys
import time
import warnings
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import torch

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))

import neurofuzzy as nf  # noqa: E402
from neurofuzzy import structure  # noqa: E402
from neurofuzzy.errors import FitWarning  # noqa: E402

DATA = REPO.parent / "shared" / "data" / "mackey-glass"
COLUMNS = ["x_tm18", "x_tm12", "x_tm6", "x_t", "x_tp6"]
# section 4: the cell counts of the grids fitted for the val search's lattice
VAL_LATTICE_CELLS = (16, 300)
CONFIGURED = dict(score="cv", n_folds=5, min_gain=1e-6, max_cells=1024, max_mfs=8, ridge=1e-8)
SETTINGS = [
    {},
    {"score": "val"},
    {"score": "cv", "n_folds": 3},
    {"score": "cv", "n_folds": 5},
    {"score": "cv", "n_folds": 20},
    {"gap": 0},
    {"ridge": 1e-10},
    {"ridge": 1e-8},
    {"ridge": 1e-6},
    {"ridge": 1e-4},
    {"min_gain": 1e-6},
    {"min_gain": 1e-5},
    {"min_rel_gain": 0.001},
    {"min_rel_gain": 0.05},
    {"max_cells": 256},
    {"max_mfs": 5},
    {"look_ahead": 1},
    {"look_ahead": 3},
    {"n_folds": 5, "ridge": 1e-8},
    {"n_folds": 3, "ridge": 1e-6, "min_gain": 1e-5},
    CONFIGURED,
]


def _timed(run):
    wall, cpu = time.perf_counter(), time.process_time()
    out = run()
    return out, time.perf_counter() - wall, time.process_time() - cpu


def _mackey_glass() -> str:
    train = nf.FlightDataset(DATA / "jang-example4-data.trn", COLUMNS[:4], COLUMNS[4], columns=COLUMNS)
    test = nf.FlightDataset(DATA / "jang-example4-data.chk", COLUMNS[:4], COLUMNS[4], columns=COLUMNS,
                            split=None)
    nf.StructureSearch().run(train)  # first call: kernels and imports warm
    head = f"{'options (beside the defaults)':<58}{'structure':>11}{'test RMSE':>11}{'stop':>10}{'wall s':>9}{'cpu s':>8}"
    lines = ["1. Mackey-Glass: the default search and one option changed at a time", head, "-" * len(head)]
    rmses = []
    for options in SETTINGS:
        result, wall, cpu = _timed(lambda options=options: nf.StructureSearch(**options).run(train))
        with torch.no_grad():
            rmse = float(((result.model(test.x) - test.y) ** 2).mean().sqrt())
        rmses.append(rmse)
        name = "defaults" if not options else ("former configs/mackey_glass_flm.yaml" if options is CONFIGURED
                                               else ", ".join(f"{k}={v}" for k, v in options.items()))
        counts = "x".join(str(n) for n in result.mf_counts.values())
        lines.append(f"{name[:57]:<58}{counts:>11}{rmse:>11.5f}{result.stop_reason:>10}{wall:>9.3f}{cpu:>8.3f}")
    lines.append(f"over the {len(rmses)} settings: median test RMSE {statistics.median(rmses):.5f}, "
                 f"worst {max(rmses):.5f} ({SETTINGS[int(np.argmax(rmses))] or 'defaults'})")
    return "\n".join(lines)


def _val_lattice() -> str:
    """Every grid the ``score="val"`` search could reach on Mackey-Glass, fitted on the 400
    training rows at the val search's ridge and scored on the validation blocks: where the val
    search's choice ranks among them by its own score, and the test RMSE of the best of them."""
    train = nf.FlightDataset(DATA / "jang-example4-data.trn", COLUMNS[:4], COLUMNS[4], columns=COLUMNS)
    test = nf.FlightDataset(DATA / "jang-example4-data.chk", COLUMNS[:4], COLUMNS[4], columns=COLUMNS,
                            split=None)
    result = nf.StructureSearch(score="val").run(train)
    x, y = train.train_tensors()
    x_val, y_val = train.val_tensors()
    chosen = tuple(result.mf_counts.values())
    scored = []  # (1 - R^2 on the validation blocks, test RMSE, counts)
    for counts in itertools.product(range(1, 9), repeat=4):
        if not VAL_LATTICE_CELLS[0] <= math.prod(counts) <= VAL_LATTICE_CELLS[1]:
            continue
        model = nf.FuzzyLogicModel(4, list(counts), x_min=train.x_min, x_max=train.x_max)
        nf.fit_least_squares(model, x, y, ridge=result.ridge)
        with torch.no_grad():
            val = 1.0 - nf.r2_score(model(x_val), y_val).item()
            rmse = float(((model(test.x) - test.y) ** 2).mean().sqrt())
        scored.append((val, rmse, counts))
    scored.sort()
    rank = next(i for i, (_, _, counts) in enumerate(scored) if counts == chosen) + 1
    logs = np.log(np.array([(val, rmse) for val, rmse, _ in scored]))
    by_test = min(scored, key=lambda item: item[1])
    head = f"{'grid':<18}{'1 - val R^2':>13}{'test RMSE':>11}"
    lines = [f"4. score=val on Mackey-Glass: the {len(scored)} grids of {VAL_LATTICE_CELLS[0]} to "
             f"{VAL_LATTICE_CELLS[1]} cells fitted on the 400 training rows (ridge {result.ridge:g}, the "
             "val search's), ranked by the validation blocks' score", head, "-" * len(head)]
    for val, rmse, counts in scored[:5] + [next(item for item in scored if item[2] == chosen)]:
        name = "x".join(map(str, counts)) + (" (search)" if counts == chosen else "")
        lines.append(f"{name:<18}{val:>13.3e}{rmse:>11.5f}")
    lines += [f"the val search's {'x'.join(map(str, chosen))} ranks {rank} of {len(scored)} by the "
              f"validation score; the best grid by test RMSE is {'x'.join(map(str, by_test[2]))} "
              f"({by_test[1]:.5f}); correlation of log(1 - val R^2) and log test RMSE "
              f"{np.corrcoef(logs[:, 0], logs[:, 1])[0, 1]:.3f}"]
    return "\n".join(lines)


def _synthetic() -> str:
    from _structure_tables import NONLINEAR, grids, known_table

    inputs = [f"x{r}" for r in range(13)]
    train = nf.FlightDataset(known_table(20000, seed=0), inputs, "y")
    test = nf.FlightDataset(known_table(20000, seed=1), inputs, "y", split=None)
    result, wall, cpu = _timed(lambda: nf.StructureSearch().run(train))

    def r2(model):
        with torch.no_grad():
            return nf.r2_score(model(test.x), test.y).item()

    x, y = train.train_tensors()
    best, best_counts = -math.inf, None
    for grid in grids(NONLINEAR, result.n_cells, 8, min_cells=result.n_cells // 4):
        counts = [grid.get(name, 1) for name in inputs]
        model = nf.FuzzyLogicModel(13, counts, x_min=result.model.x_min, x_max=result.model.x_max)
        nf.fit_least_squares(model, x, y, ridge=result.ridge)
        if r2(model) > best:
            best, best_counts = r2(model), grid
    grown = {name: n for name, n in result.mf_counts.items() if n > 1}
    return "\n".join([
        "2. 13 inputs x 20,000 rows, nonlinear in x2, x6, x11 (tests/_structure_tables.py)",
        f"default search: grows {grown} ({result.n_cells} cells, score={result.score}, "
        f"ridge={result.ridge:g}, stop {result.stop_reason}, {len(result.history)} fits)",
        f"  {wall:.2f} s wall, {cpu:.2f} s CPU; test R^2 {r2(result.model):.6f}, held-out {result.r2_val:.6f}",
        f"best grid of at most {result.n_cells} cells on x2, x6, x11: {best_counts}, test R^2 {best:.6f} "
        f"(search - best = {r2(result.model) - best:+.6f}; target >= -0.002)",
    ])


def _pool() -> str:
    from _structure_tables import known_table

    inputs = [f"x{r}" for r in range(13)]
    lines = ["3. Thread pool: two fits serially against two threads (torch intra-op threads: "
             f"{torch.get_num_threads()})",
             f"{'rows':>7}{'structure on x2, x6, x11':>26}{'est. flops':>12}{'serial s':>10}{'2 threads s':>13}{'speed-up':>10}",
             "-" * 78]
    for rows, counts in [(500, (2, 2, 1)), (2000, (3, 3, 2)), (20000, (2, 2, 2)), (20000, (4, 4, 3)),
                         (20000, (6, 5, 6))]:
        ds = nf.FlightDataset(known_table(rows, seed=0), inputs, "y")
        search = nf.StructureSearch(score="val", ridge=1e-8)
        _, data, folds, gap = search._data(ds)
        scorer = structure._FitScorer(search, data, [], 0)
        full = [1] * 13
        full[2], full[6], full[11] = counts
        candidates = [tuple(full), tuple(full[:6] + [full[6] + 1] + full[7:])]

        def one(c):
            return scorer.evaluate(c, [1e-8])[0]

        one(candidates[0])
        serial, pooled = [], []
        for _ in range(3):
            start = time.perf_counter()
            for c in candidates:
                one(c)
            serial.append(time.perf_counter() - start)
            with ThreadPoolExecutor(2) as pool:
                start = time.perf_counter()
                list(pool.map(one, candidates))
                pooled.append(time.perf_counter() - start)
        s, p = statistics.median(serial), statistics.median(pooled)
        lines.append(f"{rows:>7}{str(counts):>26}{scorer.cost(candidates[0]):>12.1e}{s:>10.4f}{p:>13.4f}{s / p:>10.2f}")
    train = nf.FlightDataset(DATA / "jang-example4-data.trn", COLUMNS[:4], COLUMNS[4], columns=COLUMNS)
    big = nf.FlightDataset(known_table(20000, seed=0), inputs, "y")
    for name, ds in (("Mackey-Glass", train), ("13 x 20,000", big)):
        for n_jobs in (1, 2):
            _, wall, cpu = _timed(lambda ds=ds, n_jobs=n_jobs: nf.StructureSearch(n_jobs=n_jobs).run(ds))
            lines.append(f"whole search on {name}, n_jobs={n_jobs}: {wall:.3f} s wall, {cpu:.3f} s CPU")
    lines.append(f"(threads are used for fits of at least {structure._PARALLEL_MIN_FLOPS:.0e} estimated flops)")
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads (default 1)")
    parser.add_argument("--skip-synthetic", action="store_true")
    parser.add_argument("--skip-pool", action="store_true")
    parser.add_argument("--skip-val-lattice", action="store_true")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    warnings.simplefilter("ignore", FitWarning)
    print(_mackey_glass())
    if not args.skip_synthetic:
        print()
        print(_synthetic())
    if not args.skip_pool:
        print()
        print(_pool())
    if not args.skip_val_lattice:
        print()
        print(_val_lattice())
    print(f"(load average at the end: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
