"""``python -m neurofuzzy report RUN_DIR``: rebuild report.md and report.html from a run folder's CSVs and PNGs."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from neurofuzzy.analysis.report import rebuild_report
from neurofuzzy.commands import COMMANDS
from neurofuzzy.commands._console import plain


def add_parser(subparsers) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "report",
        help=COMMANDS["report"],
        description=plain(__doc__),
    )
    parser.add_argument("run_dir", metavar="RUN_DIR", type=Path, help="run folder (e.g. runs/default)")
    parser.add_argument("--title", default=None, help="report title")
    parser.add_argument("--r2-target", type=float, default=0.95,
                        help="held-out R^2 a model must reach (default 0.95, the paper's)")
    return parser


def run(args: argparse.Namespace) -> int:
    options = {"r2_target": args.r2_target}
    if args.title is not None:
        options["title"] = args.title
    try:
        path = rebuild_report(args.run_dir, **options)
    except ValueError as exc:
        print(f"report: {exc}", file=sys.stderr)
        return 2
    print(f"report written: {path} and {path.with_suffix('.html')}")
    return 0
