"""``python -m neurofuzzy simulate SCENARIO --out DIR``: fly a JSBSim landing scenario and write
``fdr.csv`` (the emulated recorder, FDR-file layout), ``truth.csv`` (truth table, SI),
``derivatives.csv`` (true local derivatives at sampled instants) and ``meta.json`` (scenario,
seed, runway heading, touchdown time and figures, pilot phases)."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from neurofuzzy.commands import COMMANDS
from neurofuzzy.commands._console import plain
from neurofuzzy.flight.fdr import write_fdr
from neurofuzzy.simulation.simulate import SCENARIO_DIR, Scenario, landing_summary, load_scenario, simulate
from neurofuzzy.flight.units import FOOT


def add_parser(subparsers) -> argparse.ArgumentParser:
    builtin = ", ".join(sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml")))
    parser = subparsers.add_parser(
        "simulate",
        help=COMMANDS["simulate"],
        description=plain(__doc__),
    )
    parser.add_argument("scenario", metavar="SCENARIO",
                        help=f"scenario YAML file, built-in name ({builtin}) or a natural flight natural:SEED")
    parser.add_argument("--out", type=Path, required=True, help="output folder (created if missing)")
    parser.add_argument("--seed", type=int, default=None, help="override the scenario's turbulence seed")
    return parser


def _write_csv(frame: pd.DataFrame, path: Path) -> None:
    # numeric table, 10 significant digits; numpy's writer is ~4x faster than DataFrame.to_csv
    np.savetxt(path, frame.to_numpy(dtype=float), fmt="%.10g", delimiter=",",
               header=",".join(frame.columns), comments="")


def write_simulation(out: Path, fdr: pd.DataFrame, truth: pd.DataFrame, scenario: Scenario | None = None) -> Path:
    """Write ``fdr.csv``, ``truth.csv``, ``derivatives.csv`` and ``meta.json`` into ``out``
    (created if missing); ``scenario`` adds the resolved scenario to ``meta.json``.
    Returns the path of ``fdr.csv``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    fdr_path = write_fdr(fdr, out / "fdr.csv")
    _write_csv(truth, out / "truth.csv")
    _write_csv(truth.attrs["derivatives"], out / "derivatives.csv")
    meta = {
        "scenario": truth.attrs["scenario"],
        "scenario_file": scenario.source if scenario is not None else None,
        "seed": truth.attrs["seed"],
        "aircraft": truth.attrs["aircraft"],
        "runway_heading_rad": truth.attrs["runway_heading"],
        "runway_heading_deg": math.degrees(truth.attrs["runway_heading"]),
        "touchdown_time_s": truth.attrs["touchdown_time"],
        "touchdown": landing_summary(truth),
        "phases_s": {k: float(v) for k, v in truth.attrs["phases"].items()},
        "truth_units": "SI and radians (docs/interfaces.md, Truth table)",
        "resolved_scenario": dataclasses.asdict(scenario) if scenario is not None else None,
    }
    (out / "meta.json").write_text(json.dumps(meta, indent=2, default=float) + "\n")
    return fdr_path


def run(args: argparse.Namespace) -> int:
    try:
        scenario = load_scenario(args.scenario)
        if args.seed is not None:
            scenario = dataclasses.replace(scenario, seed=args.seed)
        fdr, truth = simulate(scenario)
    except (ValueError, TypeError, FileNotFoundError, RuntimeError) as exc:
        print(f"simulate: {exc}", file=sys.stderr)
        return 2
    fdr_path = write_simulation(args.out, fdr, truth, scenario)
    s = landing_summary(truth)
    print(f"{scenario.name}: touchdown at t = {s['touchdown_time']:.2f} s, {s['x']:.0f} m past the threshold, "
          f"{s['y']:+.1f} m off the centre line, sink {s['sink_rate'] / FOOT:.1f} ft/s, "
          f"bank {math.degrees(s['bank']):+.1f} deg")
    for name in ("fdr.csv", "truth.csv", "derivatives.csv", "meta.json"):
        print(f"written: {fdr_path.parent / name}")
    return 0
