"""``python -m neurofuzzy simulate-fleet N --out DIR``: N seeded JSBSim landings as a fleet.

Varies the built-in scenarios by seed: runway, wind story (head wind, crosswind side and
strength, veering, gusts), turbulence and the recorder's biases; about one flight in eight (at
least one) meets a microburst. Writes DIR/manifest.csv (the input of ``fleet``), DIR/fdr/*.csv,
DIR/truth/*.csv and DIR/stories.csv (what was varied, and the truth's max 1-km F-bar). The same
N and --seed give the same fleet. Failures print one line with exit status 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from neurofuzzy.commands import COMMANDS
from neurofuzzy.commands._console import plain


def add_parser(subparsers) -> argparse.ArgumentParser:
    parser = subparsers.add_parser("simulate-fleet", help=COMMANDS["simulate-fleet"], description=plain(__doc__),
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("n", metavar="N", type=int, help="number of flights")
    parser.add_argument("--out", type=Path, required=True, help="output folder (new or empty)")
    parser.add_argument("--seed", type=int, default=0, help="fleet seed (default 0)")
    parser.add_argument("--microbursts", type=int, default=None, metavar="K",
                        help="how many flights meet a microburst (default max(1, N // 8))")
    return parser


def run(args: argparse.Namespace) -> int:
    from neurofuzzy.fleet.simulate import fleet_scenarios, simulate_fleet

    try:
        fleet_scenarios(args.n, args.seed, microbursts=args.microbursts)  # checks N and K before any flight
        if args.out.exists() and (not args.out.is_dir() or any(args.out.iterdir())):
            raise ValueError(f"--out {args.out}: exists and is not an empty folder; name a new one")
    except (ValueError, TypeError) as exc:
        print(f"simulate-fleet: {exc}", file=sys.stderr)
        return 2

    def written(story):
        print(f"{story['flight']}: {story['kind']}, touchdown at {story['touchdown_time_s']:.1f} s, "
              f"sink {story['sink_rate_fps']:.1f} ft/s, true max F-bar {story['truth_max_F_bar']:.3f}", flush=True)

    try:
        manifest = simulate_fleet(args.n, args.out, seed=args.seed, microbursts=args.microbursts, on_flight=written)
    except (ValueError, TypeError, FileNotFoundError, RuntimeError) as exc:
        print(f"simulate-fleet: {exc}", file=sys.stderr)
        return 2
    print(f"written: {manifest} (python -m neurofuzzy fleet {manifest})")
    return 0
