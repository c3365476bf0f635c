"""``python -m train CONFIG [--set KEY.SUB=VALUE ...]`` or ``python -m train --resume RUN_DIR``.

Trains what the YAML config says and writes ``<output.runs_dir>/<name>/`` (see
``neurofuzzy.trainer.runner``). ``--set`` values are read as YAML scalars and checked like the file
(``--set fit.lr=1e-3 --set model.kind=ffnn``). Relative data paths resolve against the current
working directory. ``--resume RUN_DIR`` continues the interrupted iterative fit of that run
from its ``checkpoint.pt``, with the run's own ``config.yaml``.

Exit status: 0 done, 2 bad command line or config, 3 stopped at ``fit.stop_after``,
130 interrupted by Ctrl-C (resume with ``--resume``).
"""

from __future__ import annotations

import argparse
import sys

from neurofuzzy.trainer.config import ConfigError
from neurofuzzy.trainer.runner import run


def _summary(result) -> str:
    m = result.metrics
    lines = [f"run folder: {result.run_dir}"]
    if "mf_counts" in m:
        counts = ", ".join(f"{k}={v}" for k, v in m["mf_counts"].items())
        lines.append(f"structure: {counts} ({m['n_cells']} cells, {m['n_parameters']} parameters)")
    else:
        lines.append(f"parameters: {m['n_parameters']}")
    fit = f"R^2 train {m['r2_train']:.6f}"
    if "r2_val" in m:
        fit += f", val {m['r2_val']:.6f}"
    lines.append(fit + f"; RMSE train {m['rmse']:.4g}")
    if "test_rmse" in m:
        lines.append(
            f"test: RMSE {m['test_rmse']:.4g}, NDEI {m['test_ndei']:.4g}, R^2 {m['test_r2']:.6f}"
        )
    lines.append(f"{m['iterations']} iterations, {m['seconds']:.3f} s")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m train", description=__doc__.split("\n\n")[0])
    parser.add_argument("config", nargs="?", help="YAML run config (omit with --resume)")
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY.SUB=VALUE",
        help="override one config value (repeatable), e.g. --set fit.lr=0.01",
    )
    parser.add_argument("--resume", metavar="RUN_DIR", help="continue an interrupted run")
    args = parser.parse_args(argv)
    if (args.config is None) == (args.resume is None):
        parser.error("give either CONFIG or --resume RUN_DIR")
    try:
        result = run(args.config, overrides=args.overrides, resume=args.resume, progress=True)
    except (ConfigError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted; continue with: python -m train --resume RUN_DIR", file=sys.stderr)
        return 130
    if result.interrupted:
        print(
            f"stopped at fit.stop_after; continue with: python -m train --resume {result.run_dir}",
            file=sys.stderr,
        )
        return 3
    print(_summary(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
