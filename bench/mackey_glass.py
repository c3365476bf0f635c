"""Mackey-Glass (Jang 1993, example 4): this project's FLM and FFNN against their peers.

    .venv/bin/python bench/mackey_glass.py [--threads N] [--repeats R] [--quick]

Every row is measured in this run on the same files: fit on ``jang-example4-data.trn`` (500
rows; the FFNNs on the 400 training rows of its block split, as ``configs/mackey_glass_ffnn.yaml``),
test RMSE on ``jang-example4-data.chk`` (used for nothing but the RMSE). Each method is run at
several budgets (iterations, epochs, structure; the structure search at its defaults and at the
cell budgets ``max_cells`` of ``SEARCH_CELL_BUDGETS``, where it stops earlier); every budget is
fitted once cold (the first call in its process, imports excluded, first-call costs such as
kernel warm-up included) and then ``R`` times warm (once when the cold fit took over 5 s); the
tables give the warm median and spread (min-max) of the fit seconds and, per RMSE level, the
fastest budget that reaches it ("time to level": the peer's own plateau and best settings are
among its budgets), once by wall and once by CPU seconds of the fitting process: on a shared
machine the wall time also measures the other jobs, and the load changes between the rows (the
peers run after this project's rows), so the CPU table is the fairer one. The verdict gives, per
level, the fastest peer against two readings of the FLM: the search, and the fixed 3^4 grid (the
81-rule structure of the peer anfis-toolbox's defaults, one least-squares solve, no search).

Peers run in ``bench/.venv-peers`` (``--setup`` prints the commands), one subprocess per budget:
scikit-learn ``MLPRegressor`` (16-16 tanh with L-BFGS, its documented choice for small data; and
its defaults, 100 relu units with Adam) and ``LinearRegression``; anfis-toolbox 0.2.2 (hybrid
learning, 16 rules of bell functions as Jang, from 1 to 500 epochs; its defaults, 81 rules); and
xanfis 1.1.0 (16 rules, full-batch hybrid). ``--threads N`` (default 1) sets the intra-op
threads of every process alike (torch's, and OMP/OpenBLAS/MKL through the environment, set before
numpy loads: with a second OpenBLAS thread spin-waiting on a busy 2-core machine, scipy's L-BFGS-B
runs 5 times slower).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path


def _threads_from_argv() -> int:
    for i, arg in enumerate(sys.argv):
        if arg == "--threads" and i + 1 < len(sys.argv):
            return int(sys.argv[i + 1])
        if arg.startswith("--threads="):
            return int(arg.split("=", 1)[1])
    return 1


THREADS = _threads_from_argv()
for _key in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_key] = str(THREADS)

import numpy as np  # noqa: E402  (after the thread environment)

REPO = Path(__file__).resolve().parents[1]
DATA = REPO.parent / "shared" / "data" / "mackey-glass"
TRN, CHK = DATA / "jang-example4-data.trn", DATA / "jang-example4-data.chk"
PEER_PYTHON = REPO / "bench" / ".venv-peers" / "bin" / "python"
PEER_SETUP = (
    "python3 -m venv bench/.venv-peers && bench/.venv-peers/bin/pip install torch==2.13.0 && "
    "bench/.venv-peers/bin/pip install scikit-learn anfis-toolbox==0.2.2 xanfis==1.1.0\n"
    "(or, to share the project's CPU torch, numpy and scipy instead of downloading torch again: "
    "python3 -m venv bench/.venv-peers && echo $PWD/.venv/lib/python3.11/site-packages > "
    "bench/.venv-peers/lib/python3.11/site-packages/project-venv.pth && "
    "bench/.venv-peers/bin/pip install scikit-learn anfis-toolbox==0.2.2 xanfis==1.1.0)"
)
LEVELS = (0.005, 0.003, 0.002, 0.0015, 0.0013)
FFNN_VARPRO = "FFNN 16-16 tanh varpro (L-BFGS, output solved)"
SEARCH = "FLM StructureSearch() defaults"
SEARCH_BUDGETED = "FLM StructureSearch(max_cells=N)"
FIXED_GRID = "FLM fixed grid, one least-squares solve"
# the peer anfis-toolbox's default structure: 3 functions on each of the 4 inputs, 81 rules
PEER_STRUCTURE = "3x3x3x3"
# cell budgets of the search's own budget rows (the default is 4096; it stops at 72 here)
SEARCH_CELL_BUDGETS = (16, 24, 36, 48, 81)
RMSE_TARGET, SECONDS_TARGET, SPEEDUP_TARGET = 0.0013, 0.5, 5.0
# a budget whose cold fit takes longer than this is repeated warm once only
_LONG_FIT = 5.0

# method -> budgets (the peers' own parameters); --quick keeps the first and last
PEER_BUDGETS = {
    "sklearn LinearRegression": [None],
    "sklearn MLPRegressor 16-16 tanh lbfgs": [100, 200, 500, 1000, 3000],
    "sklearn MLPRegressor defaults (100 relu adam)": [200, 1000],
    "anfis-toolbox hybrid 16 rules (bell)": [1, 5, 50, 500],
    "anfis-toolbox defaults (81 rules)": [1, 10, 100],
    "xanfis 16 rules full-batch hybrid": [50, 200],
}


def _load(path: Path):
    """``(x (500, 4), y (500,))`` of one Jang file: 5 whitespace columns, no header."""
    table = np.loadtxt(path)
    return table[:, :4], table[:, 4]


def _block_train_rows() -> np.ndarray:
    """Row indices of the training rows of ``configs/mackey_glass_ffnn.yaml``'s block split
    (5 blocks, val_fraction 0.2, seed 0; ``FlightDataset``'s rule, repeated here for the peers)."""
    rng = np.random.default_rng(0)
    is_val = np.zeros(500, dtype=bool)
    for segment in np.array_split(np.arange(500), 5):
        length = int(round(0.2 * segment.size))
        start = int(rng.integers(0, segment.size - length + 1))
        is_val[segment[start:start + length]] = True
    return np.flatnonzero(~is_val)


def _timed(fit, predict, repeats: int) -> dict:
    """Fit once cold and ``repeats`` times warm (once when the cold fit took over
    ``_LONG_FIT`` seconds); RMSE of the last fit on the .chk rows."""
    _, y_test = _load(CHK)
    walls, cpus = [], []
    runs = repeats + 1
    while len(walls) < runs:
        wall, cpu = time.perf_counter(), time.process_time()
        state = fit()
        walls.append(time.perf_counter() - wall)
        cpus.append(time.process_time() - cpu)
        if len(walls) == 1 and walls[0] > _LONG_FIT:
            runs = 2
    y_hat = np.asarray(predict(state), dtype=float).reshape(-1)
    rmse = math.sqrt(float(np.mean((y_hat - y_test) ** 2)))
    return {"rmse": rmse, "cold": walls[0], "walls": walls[1:], "cpus": cpus[1:]}


# --- peers (inside bench/.venv-peers) ----------------------------------------------------


def _peer(name: str, budget, repeats: int) -> dict:
    import logging
    import warnings

    logging.disable(logging.WARNING)
    warnings.simplefilter("ignore")
    x, y = _load(TRN)
    x_test, _ = _load(CHK)
    if name.startswith("sklearn"):
        from sklearn.linear_model import LinearRegression
        from sklearn.neural_network import MLPRegressor

        rows = _block_train_rows() if "MLP" in name else np.arange(500)
        x, y = x[rows], y[rows]
        lo, hi = x.min(axis=0), x.max(axis=0)
        scale = lambda a: 2.0 * (a - lo) / (hi - lo) - 1.0  # noqa: E731  (as the FFNN)
        mean, std = y.mean(), y.std()

        def make():
            if "Linear" in name:
                return LinearRegression()
            if "lbfgs" in name:
                return MLPRegressor(hidden_layer_sizes=(16, 16), activation="tanh", solver="lbfgs",
                                    max_iter=budget, max_fun=3 * budget, tol=0.0, random_state=0)
            return MLPRegressor(max_iter=budget, random_state=0)

        def fit():
            return make().fit(scale(x), (y - mean) / std)

        return _timed(fit, lambda m: m.predict(scale(x_test)) * std + mean, repeats)
    if name.startswith("anfis-toolbox"):
        from anfis_toolbox import ANFISRegressor

        def fit():
            if "hybrid" in name:
                model = ANFISRegressor(n_mfs=2, mf_type="bell", optimizer="hybrid", epochs=budget,
                                       random_state=0)
            else:
                model = ANFISRegressor(epochs=budget, random_state=0)
            return model.fit(x, y)

        return _timed(fit, lambda m: m.predict(x_test), repeats)
    if name.startswith("xanfis"):
        from xanfis import AnfisRegressor

        def fit():
            model = AnfisRegressor(num_rules=16, mf_class="GBell", epochs=budget, batch_size=x.shape[0],
                                   optim="Adam", early_stopping=False, seed=42, verbose=False)
            return model.fit(x, y)

        return _timed(fit, lambda m: m.predict(x_test), repeats)
    raise ValueError(f'Invalid peer "{name}". Must be one of {list(PEER_BUDGETS)}')


def _run_peers(repeats: int, quick: bool) -> tuple[list[dict], str | None]:
    if not PEER_PYTHON.exists():
        return [], (f"peer environment {PEER_PYTHON.relative_to(REPO)} is missing: no peer rows. "
                    f"Create it (from the repository root) with:\n  {PEER_SETUP}")
    rows = []
    for name, budgets in PEER_BUDGETS.items():
        for budget in (budgets[:1] + budgets[-1:] if quick and len(budgets) > 1 else budgets):
            done = subprocess.run(
                [str(PEER_PYTHON), __file__, "--peer", name, "--budget", json.dumps(budget),
                 "--repeats", str(repeats), "--threads", str(THREADS)],
                capture_output=True, text=True, check=False,
            )
            if done.returncode != 0:
                tail = (done.stderr.strip().splitlines() or ["no output"])[-1]
                rows.append({"method": name, "budget": budget, "error": tail, "peer": True})
                continue
            result = json.loads(done.stdout.strip().splitlines()[-1])
            rows.append({"method": name, "budget": budget, "peer": True, **result})
    return rows, None


# --- this project ----------------------------------------------------------------------------


def _ours(repeats: int, quick: bool) -> list[dict]:
    import warnings

    import torch

    torch.set_num_threads(THREADS)
    import neurofuzzy as nf
    from neurofuzzy.errors import FitWarning

    warnings.simplefilter("ignore", FitWarning)  # unfired cells of large grids, counted elsewhere
    columns = ["x_tm18", "x_tm12", "x_tm6", "x_t", "x_tp6"]
    train = nf.FlightDataset(TRN, columns[:4], columns[4], columns=columns)
    x_test = torch.as_tensor(_load(CHK)[0])
    x, y = train.x, train.y
    x_min, x_max = x.min(dim=0).values, x.max(dim=0).values

    def predict(model):
        with torch.no_grad():
            return model(x_test.to(next(model.parameters()).dtype)).double().numpy()

    def grid(counts):
        def fit():
            model = nf.FuzzyLogicModel(4, counts, x_min=x_min, x_max=x_max)
            nf.fit_least_squares(model, x, y)
            return model
        return fit

    rows = [{"method": "FLM one function per input (linear regression)", "budget": None,
             **_timed(grid([1, 1, 1, 1]), predict, repeats)}]
    for counts in ([2, 2, 2, 2], [3, 3, 3, 3]):
        rows.append({"method": FIXED_GRID, "budget": "x".join(map(str, counts)),
                     **_timed(grid(counts), predict, repeats)})
    for max_cells in (None, *(SEARCH_CELL_BUDGETS[:1] + SEARCH_CELL_BUDGETS[-1:] if quick
                              else SEARCH_CELL_BUDGETS)):
        found = {}

        def search(max_cells=max_cells):
            options = {} if max_cells is None else {"max_cells": max_cells}
            result = nf.StructureSearch(**options).run(train)
            found["counts"] = "x".join(str(n) for n in result.mf_counts.values())
            return result.model

        row = {"method": SEARCH if max_cells is None else SEARCH_BUDGETED, **_timed(search, predict, repeats)}
        # the structure found, after the cell budget where there is one
        row["budget"] = found["counts"] if max_cells is None else f"{max_cells}:{found['counts']}"
        rows.append(row)
    x_fit, y_fit = train.train_tensors()
    for method, label, budgets in (("varpro", FFNN_VARPRO, [100, 150, 200, 300, 500, 1000]),
                                   ("lbfgs", "FFNN 16-16 tanh torch L-BFGS (fit.method lbfgs)", [300, 1000])):
        for iterations in (budgets[:1] + budgets[-1:] if quick else budgets):
            def fit(iterations=iterations, method=method):
                torch.manual_seed(0)
                model = nf.FFNN.from_dataset(train, hidden=(16, 16), dtype=torch.float64)
                nf.fit_iterative(model, x_fit, y_fit, method=method, iterations=iterations)
                return model
            rows.append({"method": label, "budget": iterations, **_timed(fit, predict, repeats)})
    return rows


# --- tables ----------------------------------------------------------------------------------


def _median(values):
    return float(np.median(values))


def _fastest(rows: list[dict], method: str, level: float, clock: str = "walls"):
    """``(warm median, row)`` of the fastest budget of ``method`` (``clock``: ``"walls"`` or
    ``"cpus"``) whose RMSE reaches ``level``; ``None`` where none does."""
    reached = [(_median(r[clock]), i, r) for i, r in enumerate(rows)
               if r["method"] == method and "error" not in r and r["rmse"] <= level]
    return min(reached)[::2] if reached else None


def _time_to(rows: list[dict], method: str, level: float, clock: str = "walls"):
    """Fastest warm median among the budgets of ``method`` whose RMSE reaches ``level``."""
    fastest = _fastest(rows, method, level, clock)
    return None if fastest is None else fastest[0]


def _tables(rows: list[dict]) -> str:
    head = (f"{'method':<46}{'budget':>12}{'test RMSE':>11}{'cold s':>9}{'warm s median [min-max]':>27}"
            f"{'cpu s':>8}")
    lines = ["Every budget (warm: median over the repeats)", head, "-" * len(head)]
    for r in rows:
        budget = "-" if r["budget"] is None else str(r["budget"])
        if "error" in r:
            lines.append(f"{r['method'][:45]:<46}{budget:>12}  failed: {r['error']}")
            continue
        walls = r["walls"]
        spread = f"{_median(walls):.4f} [{min(walls):.4f}-{max(walls):.4f}]"
        lines.append(f"{r['method'][:45]:<46}{budget:>12}{r['rmse']:>11.5f}{r['cold']:>9.3f}{spread:>27}"
                     f"{_median(r['cpus']):>8.3f}")
    methods = list(dict.fromkeys(r["method"] for r in rows))
    for clock, words in (("walls", "wall"), ("cpus", "CPU")):
        lines += ["", f"Time to reach each test RMSE level (warm median {words} seconds of the fastest "
                  "budget that reaches it; '-': no budget does)"]
        head = f"{'method':<46}" + "".join(f"{'<= ' + str(level):>11}" for level in LEVELS)
        lines += [head, "-" * len(head)]
        for method in methods:
            cells = [_time_to(rows, method, level, clock) for level in LEVELS]
            lines.append(f"{method[:45]:<46}" + "".join(f"{'-' if c is None else f'{c:.4f}':>11}" for c in cells))
    return "\n".join(lines)


def _reading(rows: list[dict], label: str, method: str, level: float, clock: str, peer: tuple | None,
             budget=None) -> str:
    """``label time: ratio to the fastest peer (target verdict)`` for one of this project's rows;
    ``budget``: only the row of that budget."""
    if budget is not None:
        rows = [r for r in rows if r["method"] != method or r["budget"] == budget]
    fastest = _fastest(rows, method, level, clock)
    if fastest is None:
        return f"{label}: does not reach it"
    mine, row = fastest
    label = f"{label} ({row['budget']})"
    if peer is None:
        return f"{label} {mine:.4f} s"
    ratio = peer[0] / mine
    verdict = "met" if ratio >= SPEEDUP_TARGET else "NOT met"
    return f"{label} {mine:.4f} s = {ratio:.1f}x ({verdict})"


def _verdict(rows: list[dict]) -> str:
    """The issue's targets: the default search's RMSE and seconds; per RMSE level the time of the
    fastest peer against two readings of this project's FLM, the search (the default, and the
    fastest of its cell budgets that reaches the level) and the fixed grid at the peer's own
    81-rule structure (one least-squares solve, no search); the FFNN against MLPRegressor."""
    search = next(r for r in rows if r["method"] == SEARCH)
    warm = _median(search["walls"])
    lines = [
        f"default search: test RMSE {search['rmse']:.5f} (target <= {RMSE_TARGET}: "
        f"{'met' if search['rmse'] <= RMSE_TARGET else 'NOT met'}), {warm:.3f} s warm wall, "
        f"{_median(search['cpus']):.3f} s CPU, {search['cold']:.3f} s cold (target < {SECONDS_TARGET} s: "
        f"{'met' if warm < SECONDS_TARGET else 'NOT met'} on the wall median)",
        f"time to each RMSE level against the fastest peer at its best budget (target >= "
        f"{SPEEDUP_TARGET:.0f}x the peer's time):",
    ]
    peers = sorted({r["method"] for r in rows if r.get("peer")})
    mlp = "sklearn MLPRegressor 16-16 tanh lbfgs"
    for clock, words in (("walls", "wall"), ("cpus", "CPU")):
        lines.append(f"-- by warm median {words} seconds")
        for level in LEVELS:
            best = [(t, m) for m in peers if (t := _time_to(rows, m, level, clock)) is not None]
            peer = min(best) if best else None
            head = (f"RMSE <= {level}: fastest peer {peer[1]} {peer[0]:.3f} s" if peer
                    else f"RMSE <= {level}: no peer reaches it")
            readings = [
                _reading(rows, "the search, defaults", SEARCH, level, clock, peer),
                _reading(rows, "the search at its fastest cell budget max_cells:structure",
                         SEARCH_BUDGETED, level, clock, peer),
                _reading(rows, "the FLM at the peer's own 81-rule structure, one solve, no search",
                         FIXED_GRID, level, clock, peer, budget=PEER_STRUCTURE),
            ]
            lines += [head] + [f"    {reading}" for reading in readings]
        mine, theirs = _time_to(rows, FFNN_VARPRO, 0.003, clock), _time_to(rows, mlp, 0.003, clock)
        if mine is not None and theirs is not None:
            lines.append(f"FFNN RMSE <= 0.003: varpro {mine:.3f} s, MLPRegressor {theirs:.3f} s "
                         f"({'met' if mine <= theirs else 'NOT met'}: at most MLPRegressor's time)")
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--peer", help=argparse.SUPPRESS)
    parser.add_argument("--budget", help=argparse.SUPPRESS)
    parser.add_argument("--threads", type=int, default=1, help="intra-op threads of every process (default 1)")
    parser.add_argument("--repeats", type=int, default=3, help="warm fits per budget (default 3)")
    parser.add_argument("--quick", action="store_true", help="the first and last budget of each method only")
    parser.add_argument("--setup", action="store_true", help="print how to create the peer environment")
    args = parser.parse_args()
    if args.setup:
        print(PEER_SETUP)
        return 0
    if args.peer:
        print(json.dumps(_peer(args.peer, json.loads(args.budget), args.repeats)))
        return 0
    rows = _ours(args.repeats, args.quick)
    peers, missing = _run_peers(args.repeats, args.quick)
    rows += peers
    print(_tables(rows))
    print()
    print(_verdict(rows))
    print(f"(threads per process: {THREADS}; repeats: {args.repeats}; load average at the end: "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
    if missing:
        print()
        print(missing)
    return 0


if __name__ == "__main__":
    sys.exit(main())
