"""``python -m neurofuzzy analyse FDR``: a recorded flight through every stage to the report.

Reads the FDR file through its mapping, runs the compatibility check (EKF + RTS smoother: wind,
sideslip, body rates, biases), extracts the six coefficients, trains the 12 models (an FLM by
structure search and an FFNN for each of Cx, CN, Cm on the inputs of Eq. 1 and Cy, Cl, Cn on
those of Eq. 2) with their ensembles, computes the F factor (Eqs. 11-12) and the section-VI
analyses, and writes the report with Tables 2-4.

Everything the run used is in the run folder: config.yaml (the resolved pipeline config:
``analyse FDR --config RUN/config.yaml`` reproduces the run), diagnostics.json (filter options,
NIS, outliers, gaps, observability, warnings per stage), the tables, figures and models.
Failures print one line naming the file, key or column, with exit status 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from neurofuzzy._paths import mark_failed
from neurofuzzy.commands import COMMANDS
from neurofuzzy.commands._console import USER_ERRORS, StepPrinter, error_line, plain
from neurofuzzy.commands._options import add_config_arguments, add_record_arguments, output_folder, resolve_config

N_STAGES = 8  # read, compat, coefficients, models, windshear, analysis, sensitivity, report


def add_parser(subparsers) -> argparse.ArgumentParser:
    parser = subparsers.add_parser("analyse", help=COMMANDS["analyse"], description=plain(__doc__),
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("fdr", metavar="FDR", type=Path, help="FDR file (decoded CSV)")
    add_record_arguments(parser)
    add_config_arguments(parser)
    parser.add_argument("--out", type=Path, default=None,
                        help="run folder (new or empty); default runs/<FDR file name>")
    parser.add_argument("--runs-dir", type=Path, default=Path("runs"),
                        help="where the default run folder goes (default runs/)")
    return parser


def print_closing(result, steps: StepPrinter) -> None:
    """Where the report, the diagnostics and the TensorBoard logs are."""
    run_dir = result.run_dir
    print(f"\nReport:      {result.report} (and {result.report.with_suffix('.html')})")
    print(f"Diagnostics: {run_dir / 'diagnostics.json'}; resolved config: {run_dir / 'config.yaml'}")
    print(f"TensorBoard: tensorboard --logdir {run_dir / 'models'}")
    print(f"Total {steps.total():.0f} s")


def failed(run_dir: Path, line: str) -> int:
    """Mark the run folder failed (a ``FAILED`` file with the error) and print the error line."""
    mark_failed(run_dir, line)
    print(line, file=sys.stderr)
    print(f"(run folder {run_dir} marked FAILED; it holds what was written before the failure)", file=sys.stderr)
    return 2


def run(args: argparse.Namespace) -> int:
    from neurofuzzy.pipeline import analyse

    try:
        config = resolve_config(args)
        if not args.fdr.is_file():
            raise FileNotFoundError(f"FDR file {args.fdr} does not exist")
        run_dir = output_folder(args.out, args.runs_dir, args.fdr.stem)
    except USER_ERRORS as exc:
        print(error_line("analyse", exc), file=sys.stderr)
        return 2
    print(f"neurofuzzy analyse: {args.fdr} -> {run_dir}", flush=True)
    steps = StepPrinter(N_STAGES)
    try:
        result = analyse(args.fdr, config, run_dir=run_dir, observer=steps, progress=True)
    except USER_ERRORS as exc:
        return failed(run_dir, error_line("analyse", exc))
    print_closing(result, steps)
    return 0
