"""``python -m neurofuzzy pipeline``: simulate a windshear landing, then analyse its FDR file.

1. simulate the scenario in JSBSim and write the FDR file with the truth beside it
   (``flight/``: fdr.csv, truth.csv, derivatives.csv, meta.json);
2. the same chain as ``python -m neurofuzzy analyse`` on that FDR file, as an investigator would
   run it, with the truth passed along so the tables and figures show it beside each estimate.

``make run`` runs it on the default scenario, ``natural:0``: member 0 of the family of natural
flights (``neurofuzzy.simulation.family``: the JSBSim 737 through a microburst on a coupled
approach, turbulence, a biased recorder, no identification inputs). A flight-test scenario with
doublets is ``--scenario crosswind_landing``. Everything lands in one run folder; the console
shows each stage and, at the end, where the report and the TensorBoard logs are.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from neurofuzzy.commands import COMMANDS
from neurofuzzy.commands._console import USER_ERRORS, StepPrinter, error_line, plain
from neurofuzzy.commands._options import add_config_arguments, output_folder, resolve_config
from neurofuzzy.commands.analyse import N_STAGES, failed, print_closing

DEFAULT_SCENARIO = "natural:0"


def add_parser(subparsers) -> argparse.ArgumentParser:
    parser = subparsers.add_parser("pipeline", help=COMMANDS["pipeline"], description=plain(__doc__),
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenario", default=DEFAULT_SCENARIO,
                        help=f"scenario YAML, built-in name or natural flight natural:SEED (default {DEFAULT_SCENARIO})")
    parser.add_argument("--aircraft", default=None,
                        help="aircraft config the FDR file is analysed with (default: the scenario's)")
    add_config_arguments(parser)
    parser.add_argument("--runs-dir", type=Path, default=Path("runs"), help="where the run folder goes")
    parser.add_argument("--name", default=None, help="run folder name (default: the scenario's file name)")
    parser.add_argument("--out", type=Path, default=None, help="run folder (new or empty), instead of --runs-dir/--name")
    parser.add_argument("--flm-members", type=int, default=None,
                        help="FLM bootstrap ensemble size (ensembles.flm_members; default 20)")
    parser.add_argument("--ffnn-members", type=int, default=None,
                        help="FFNN seed ensemble size (ensembles.ffnn_members; default 4)")
    return parser


def _truth(truth_table, aircraft, scenario):
    """What the simulation knows, for the tables and figures: the truth table, the derivatives
    along the path, and the virtual wind tunnel at the set points."""
    from neurofuzzy.pipeline import Truth
    from neurofuzzy.simulation.wind_tunnel import true_derivatives

    return Truth(
        table=truth_table,
        path_derivatives=truth_table.attrs["derivatives"],
        set_point_derivatives=lambda conditions: true_derivatives(conditions, aircraft=aircraft),
        meta={"scenario": scenario.name, "touchdown_time": truth_table.attrs["touchdown_time"]},
    )


def run(args: argparse.Namespace) -> int:
    from neurofuzzy.commands.simulate import write_simulation
    from neurofuzzy.pipeline import analyse
    from neurofuzzy.simulation.simulate import load_scenario, simulate

    for flag, key in (("flm_members", "ensembles.flm_members"), ("ffnn_members", "ensembles.ffnn_members")):
        if getattr(args, flag) is not None:
            args.overrides = [f"{key}={getattr(args, flag)}", *args.overrides]
    try:
        scenario = load_scenario(args.scenario)
        config = resolve_config(args, aircraft=str(scenario.aircraft_path))
        run_dir = output_folder(args.out, args.runs_dir, args.name or Path(args.scenario.replace(":", "-")).stem)
    except USER_ERRORS as exc:
        print(error_line("pipeline", exc), file=sys.stderr)
        return 2
    print(f"neurofuzzy pipeline: scenario {args.scenario} -> {run_dir}", flush=True)
    steps = StepPrinter(N_STAGES + 1)
    try:
        with steps.stage("simulate", "simulating the landing in JSBSim and emulating the flight data recorder") as done:
            fdr_table, truth_table = simulate(scenario)
            fdr_path = write_simulation(run_dir / "flight", fdr_table, truth_table, scenario)
            done["summary"] = (f"{truth_table['t'].iloc[-1]:.0f} s of flight, touchdown at t = "
                               f"{truth_table.attrs['touchdown_time']:.1f} s; FDR file {fdr_path}")
        truth = _truth(truth_table, config.record.aircraft, scenario)
        result = analyse(fdr_path, config, run_dir=run_dir, truth=truth, observer=steps, progress=True)
    except USER_ERRORS as exc:
        return failed(run_dir, error_line("pipeline", exc))
    (run_dir / "pipeline.json").write_text(json.dumps({
        "scenario": str(args.scenario), "seconds": steps.total(), "stage_seconds": result.seconds,
        "max_F_bar": result.windshear.diagnostics["max_F_bar"],
    }, indent=2) + "\n")
    print_closing(result, steps)
    return 0
