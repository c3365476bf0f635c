"""``python -m train CONFIG [--set KEY.SUB=VALUE ...]`` or ``python -m train --resume RUN_DIR``.

Trains what the YAML config says and writes ``<output.runs_dir>/<name>/`` (see
``neurofuzzy.trainer.runner``). ``--set`` values are read as YAML scalars and checked like the file
(``--set fit.lr=1e-3 --set model.kind=ffnn``). Relative data paths resolve against the current
working directory. ``--resume RUN_DIR`` continues the interrupted iterative fit of that run
(Ctrl-C, or ``fit.stop_after``) from its ``checkpoint.pt``, with the run's own ``config.yaml``
(``--set`` changes it; a ``fit.stop_after`` there has done its job and is dropped). A finished run
is not resumed: train it again with ``python -m train RUN_DIR/config.yaml`` (a new folder).

Every failure a user can fix is one line on stderr naming the key, column or file (``error:
data.inputs[1]: table.csv: missing column(s) ['c']; ...``). The config and the data are checked
and the run folder is created before any fitting; a run that fails after that leaves its folder
marked ``FAILED`` (the error line in it), which ``--resume`` refuses.

Exit status: 0 done, 2 bad command line, config, data, run folder or a diverged fit, 3 stopped at
``fit.stop_after``, 130 interrupted by Ctrl-C (the message says which folder ``--resume`` takes).
"""

from __future__ import annotations

import argparse
import sys

from neurofuzzy._threads import passive_openmp_wait
from neurofuzzy.commands._console import USER_ERRORS, console, plain, printed_warnings

passive_openmp_wait()  # before the trainer imports torch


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


def _error_line(exc: BaseException) -> str:
    """``error: message`` on one line (KeyError's quotes removed)."""
    message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
    return "error: " + " ".join(line.strip() for line in str(message).splitlines() if line.strip())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m train", description=plain(__doc__),
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("config", nargs="?", help="YAML run config (omit with --resume)")
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY.SUB=VALUE",
        help="override one config value (repeatable), e.g. --set fit.lr=0.01",
    )
    parser.add_argument("--resume", metavar="RUN_DIR",
                        help="continue the interrupted run in that folder from its checkpoint.pt")
    args = parser.parse_args(argv)
    if (args.config is None) == (args.resume is None):
        parser.error("give either CONFIG or --resume RUN_DIR")
    # imported here: a Python without torch or pandas gets one line from console(), not a traceback
    from neurofuzzy.trainer.runner import RunAborted, run

    try:
        with printed_warnings():
            result = run(args.config, overrides=args.overrides, resume=args.resume, progress=True)
    except USER_ERRORS as exc:
        print(_error_line(exc), file=sys.stderr)
        return 2
    except RunAborted as exc:
        if exc.resumable:
            print(f"interrupted; continue with: python -m train --resume {exc.run_dir}", file=sys.stderr)
        else:
            print(
                f"interrupted before the first checkpoint; nothing to resume ({exc.run_dir} is "
                "marked FAILED); start again with: python -m train "
                + (args.config or f"{exc.run_dir / 'config.yaml'}"),
                file=sys.stderr,
            )
        return 130
    except KeyboardInterrupt:
        print("interrupted before the run folder was made; nothing to resume", file=sys.stderr)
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
    sys.exit(console("python -m train", main))
