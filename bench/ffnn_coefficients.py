"""The FFNN fits against scikit-learn's ``MLPRegressor`` on the aircraft coefficient tables.

    .venv/bin/python bench/ffnn_coefficients.py TABLE [--repeats R] [--threads N]

``TABLE`` is a processed table (``python -m neurofuzzy pipeline --out DIR`` writes
``DIR/process/processed.csv``). For each of the six coefficients of the pipeline's models stage
(``neurofuzzy.pipeline.config.ModelsConfig``: its inputs, its rows column, its block split and
seed) every method fits a 16-16 tanh network on the same training rows and is scored on the same
held-out blocks (R^2, Eq. 6), the inputs scaled to [-1, 1] over the training range and the target
standardised, as ``FFNN`` does:

- ``varpro``: ``fit_iterative(method="varpro")``, the trainer's FFNN default;
- ``lbfgs``: ``fit_iterative(method="lbfgs")`` (torch's L-BFGS on every weight), the pipeline's
  FFNN template (300 iterations, early stopping after 30, weight decay 1e-5); varpro runs with the
  same options;
- ``MLPRegressor`` 16-16 tanh ``solver="lbfgs"`` (``bench/.venv-peers``, ``--setup`` in
  ``bench/mackey_glass.py``), at 300 and at 1000 iterations, ``alpha`` = 1e-5 (its L2 term).

Each fit is timed once cold and ``R`` times warm (median); CPU seconds beside the wall seconds.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PEER_PYTHON = REPO / "bench" / ".venv-peers" / "bin" / "python"
MLP_BUDGETS = (300, 1000)


def _timed(fit, repeats: int):
    """``(result of the last fit, cold wall s, warm wall median, warm CPU median)``."""
    walls, cpus = [], []
    for _ in range(repeats + 1):
        wall, cpu = time.perf_counter(), time.process_time()
        out = fit()
        walls.append(time.perf_counter() - wall)
        cpus.append(time.process_time() - cpu)
    return out, walls[0], statistics.median(walls[1:]), statistics.median(cpus[1:])


def _peer(npz: str, budget: int, repeats: int) -> dict:
    import numpy as np
    from sklearn.neural_network import MLPRegressor

    d = np.load(npz)
    x, y, x_val, y_val = d["x"], d["y"], d["x_val"], d["y_val"]
    lo, hi = x.min(axis=0), x.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    mean, std = y.mean(), y.std()

    def fit():
        return MLPRegressor(hidden_layer_sizes=(16, 16), activation="tanh", solver="lbfgs", alpha=1e-5,
                            max_iter=budget, max_fun=3 * budget, tol=0.0, random_state=0).fit(
            2.0 * (x - lo) / span - 1.0, (y - mean) / std)

    model, cold, warm, cpu = _timed(fit, repeats)
    y_hat = model.predict(2.0 * (x_val - lo) / span - 1.0) * std + mean
    r2 = 1.0 - float(((y_hat - y_val) ** 2).sum()) / float(((y_val - y_val.mean()) ** 2).sum())
    return {"r2_val": r2, "cold": cold, "warm": warm, "cpu": cpu}


def _ours(table: str, repeats: int):
    import numpy as np
    import torch

    import neurofuzzy as nf
    from neurofuzzy.pipeline.config import ModelsConfig

    config = ModelsConfig()
    fit_options = config.ffnn.fit
    lines = []
    head = f"{'coefficient':<12}{'method':<34}{'val R^2':>10}{'iters':>7}{'cold s':>8}{'warm s':>8}{'cpu s':>8}"
    lines += [head, "-" * len(head)]
    totals: dict[str, float] = {}
    for coefficient, input_set in config.coefficients.items():
        inputs = config.input_sets[input_set]
        dataset = nf.FlightDataset(table, inputs, coefficient, rows=config.rows, split="blocks",
                                   val_fraction=config.ffnn.val_fraction, n_blocks=config.ffnn.n_blocks,
                                   seed=config.ffnn.seed)
        x, y = dataset.train_tensors()
        x_val, y_val = dataset.val_tensors()
        results = []
        for method in ("varpro", "lbfgs"):
            def fit(method=method):
                torch.manual_seed(config.ffnn.seed)
                model = nf.FFNN.from_dataset(dataset, hidden=(16, 16), dtype=torch.float64)
                result = nf.fit_iterative(model, x, y, x_val=x_val, y_val=y_val, method=method,
                                          iterations=fit_options.iterations, lr=fit_options.lr,
                                          patience=fit_options.patience,
                                          weight_decay=fit_options.weight_decay)
                return model, result

            (model, result), cold, warm, cpu = _timed(fit, repeats)
            with torch.no_grad():
                r2 = float(nf.r2_score(model(x_val), y_val))
            results.append((f"FFNN {method} (pipeline options)", r2, result.iterations, cold, warm, cpu))
        with tempfile.TemporaryDirectory() as folder:
            npz = os.path.join(folder, "rows.npz")
            np.savez(npz, x=x.numpy(), y=y.numpy(), x_val=x_val.numpy(), y_val=y_val.numpy())
            for budget in MLP_BUDGETS if PEER_PYTHON.exists() else ():
                done = subprocess.run([str(PEER_PYTHON), __file__, "--peer", npz, "--budget", str(budget),
                                       "--repeats", str(repeats)], capture_output=True, text=True,
                                      check=True, env={**os.environ, "OMP_NUM_THREADS": "1",
                                                       "OPENBLAS_NUM_THREADS": "1"})
                r = json.loads(done.stdout.strip().splitlines()[-1])
                results.append((f"MLPRegressor lbfgs max_iter={budget}", r["r2_val"], budget, r["cold"],
                                r["warm"], r["cpu"]))
        for name, r2, iterations, cold, warm, cpu in results:
            totals[name] = totals.get(name, 0.0) + warm
            lines.append(f"{coefficient:<12}{name:<34}{r2:>10.5f}{iterations:>7}{cold:>8.3f}{warm:>8.3f}{cpu:>8.3f}")
        lines.append("")
    lines.append("warm seconds over the six coefficients: "
                 + ", ".join(f"{name} {seconds:.2f} s" for name, seconds in totals.items()))
    if not PEER_PYTHON.exists():
        lines.append(f"(no MLPRegressor rows: {PEER_PYTHON.relative_to(REPO)} is missing; "
                     "bench/mackey_glass.py --setup prints how to create it)")
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("table", nargs="?", help="processed table (CSV)")
    parser.add_argument("--peer", help=argparse.SUPPRESS)
    parser.add_argument("--budget", type=int, help=argparse.SUPPRESS)
    parser.add_argument("--repeats", type=int, default=3, help="warm fits per method (default 3)")
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads (default 1)")
    args = parser.parse_args()
    if args.peer:
        print(json.dumps(_peer(args.peer, args.budget, args.repeats)))
        return 0
    if args.table is None:
        parser.error("give a processed table: python -m neurofuzzy pipeline --out DIR writes "
                     "DIR/process/processed.csv")
    import torch

    torch.set_num_threads(args.threads)
    print(_ours(args.table, args.repeats))
    print(f"(table {args.table}; threads {args.threads}; repeats {args.repeats}; load average at the "
          f"end: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
