"""``python -m neurofuzzy fleet SOURCE``: many flights through the analyse stages, on Dask.

SOURCE is a folder of FDR files (each *.csv one flight, named by its stem; a folder holding a
manifest.csv is read as that manifest) or a manifest CSV: flight, path, mapping, aircraft,
runway_heading_deg, field_elevation_ft per flight (only path is required; empty cells take
--mapping/--aircraft, then the pipeline config's values, then the file's own).

--stage screen (the default, cheap): read, compatibility check, coefficients and the F factor of
every flight; a fleet table (Parquet and CSV, one row per flight: aircraft, runway, touchdown,
max 1-km F-bar and where, the exceedances, the wind at touchdown, filter health, data-quality
and plausibility flags) and a fleet report. --stage analyse: the whole analyse of each flight
(models, derivatives, report in OUT/flights/<flight>/), then the fleet envelope of the
derivatives per aircraft type by alpha, beta and h/b bins over the normal flights, and each
flight's deviations from it.

Runs on a local Dask cluster of one single-threaded worker per core (--workers to change), or on
an existing scheduler (--scheduler tcp://host:port; its workers must see the files at the same
paths). Each flight's result is written as it finishes: rerunning the same command resumes,
skipping finished flights and redoing those whose file or resolved config changed. A flight that
fails is listed with its error and the others go on. Configuration errors print one line with
exit status 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from neurofuzzy.commands import COMMANDS
from neurofuzzy.commands._console import USER_ERRORS, error_line, plain
from neurofuzzy.commands._options import add_config_arguments, resolve_config


def add_parser(subparsers) -> argparse.ArgumentParser:
    parser = subparsers.add_parser("fleet", help=COMMANDS["fleet"], description=plain(__doc__),
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("source", metavar="SOURCE", type=Path, help="folder of FDR files, or a manifest CSV")
    parser.add_argument("--mapping", default=None,
                        help="FDR mapping of the flights whose manifest row names none (built-in name or YAML)")
    parser.add_argument("--aircraft", default=None,
                        help="aircraft config of the flights whose manifest row names none (built-in name or YAML)")
    add_config_arguments(parser)
    parser.add_argument("--stage", choices=("screen", "analyse"), default="screen",
                        help="screen (read, compat, coefficients, F factor) or analyse (everything); default screen")
    parser.add_argument("--flights", default=None, metavar="NAME[,NAME...]",
                        help="only these flights of SOURCE (e.g. the exceedances of a screen, for analyse)")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="an existing Dask scheduler (tcp://host:port); default: a local cluster")
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help="local cluster workers, one thread each (default: the machine's cores)")
    parser.add_argument("--retry-failed", action="store_true", help="run the flights that failed before again")
    parser.add_argument("--out", type=Path, default=None,
                        help="output folder, reused by a rerun (default runs/fleet-<SOURCE name>)")
    return parser


def _selected(flights, names: str | None):
    if names is None:
        return flights
    wanted = [n.strip() for n in names.split(",") if n.strip()]
    known = {f.flight for f in flights}
    unknown = [n for n in wanted if n not in known]
    if unknown:
        raise ValueError(f"--flights: {unknown} not in the source (its flights: {sorted(known)})")
    return [f for f in flights if f.flight in set(wanted)]


def run(args: argparse.Namespace) -> int:
    from neurofuzzy.fleet.manifest import load_flights
    from neurofuzzy.fleet.run import run_fleet

    try:
        config = resolve_config(args)
        flights = _selected(load_flights(args.source), args.flights)
        if args.workers is not None and args.workers < 1:
            raise ValueError(f"--workers: expected a positive number, got {args.workers}")
        if args.workers is not None and args.scheduler is not None:
            raise ValueError("--workers sizes the local cluster; an existing --scheduler has its own workers")
        out = args.out or Path("runs") / f"fleet-{args.source.stem}"
        if out.exists() and not out.is_dir():
            raise NotADirectoryError(f"--out {out}: exists and is not a folder")
    except USER_ERRORS as exc:
        print(error_line("fleet", exc), file=sys.stderr)
        return 2

    def started(dashboard, workers, todo, skipped):
        where = args.scheduler or "local cluster"
        print(f"neurofuzzy fleet {args.stage}: {len(flights)} flight(s) from {args.source} -> {out}", flush=True)
        print(f"{todo} to run, {skipped} finished before (skipped)"
              + (f"; {workers} worker(s) on {where}" if todo else ""), flush=True)
        if dashboard:
            print(f"Dask dashboard: {dashboard}", flush=True)

    try:
        result = run_fleet(flights, config, stage=args.stage, out=out, scheduler=args.scheduler,
                           n_workers=args.workers, retry_failed=args.retry_failed, progress=True, on_start=started)
    except KeyboardInterrupt:
        print(f"\ninterrupted: the flights finished so far are stored in {out}; rerun the same command to resume",
              file=sys.stderr)
        return 130
    except (OSError, ValueError, TypeError) as exc:
        print(error_line("fleet", exc), file=sys.stderr)
        return 2
    table = result.table
    failed = table[table["status"] == "failed"]
    above = table[(table["status"] == "ok") & (table["n_exceedances"].fillna(0) > 0)]
    print(f"{len(table) - len(failed)} ok, {len(failed)} failed; {len(above)} with an F-bar exceedance"
          + (f": {', '.join(above['flight'])}" if len(above) else ""))
    for row in failed.itertuples():
        print(f"failed: {row.flight}: {row.error}", file=sys.stderr)
    if result.envelope is not None:
        flagged = result.envelope.flights[result.envelope.flights["outside"] > 0]
        print(f"fleet envelope: {len(result.envelope.envelope)} bin(s); outside it: "
              + (", ".join(f"{r.flight} ({r.outside} of {r.compared})" for r in flagged.itertuples()) or "none"))
    print(f"Fleet table: {result.files['parquet']} (and {result.files['csv'].name})")
    print(f"Report:      {result.files['report']}")
    return 0
