"""``python -m neurofuzzy pipeline``: the main job, end to end on one scenario.

1. simulate the scenario in JSBSim and write the FDR file with the truth beside it;
2. process the FDR file as an investigator would: read it, EKF + RTS compatibility check,
   coefficients from the 6-DOF equations, the Table 2 wind comparison;
3. train the 12 coefficient models (``configs/coefficients/*.yaml``: an FLM by structure search
   and an FFNN for each of Cx, CN, Cm on the inputs of Eq. 1 and Cy, Cl, Cn on those of Eq. 2),
   with bootstrap ensembles for the derivative bands;
4. windshear hazard along the path (F factor, Eqs. 11-12) from the estimated wind;
5. the section-VI analyses and the report (Tables 2-4, Figs. 1-3 and 5-12).

Everything lands in one run folder; the console shows progress and, at the end, where the
report and the TensorBoard logs are.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import time
import types
from pathlib import Path

import pandas as pd
import yaml

from neurofuzzy import trainer

from neurofuzzy._paths import CONFIG_DIR, new_run_dir
from neurofuzzy.analysis import figures
from neurofuzzy.analysis.derivatives import set_point_conditions, set_point_truth
from neurofuzzy.analysis.ensemble import bootstrap_flm, ffnn_ensemble
from neurofuzzy.analysis.report import AnalysisConfig, analysis_report
from neurofuzzy.analysis.windshear import WindshearConfig, exceedances, hazard_table
from neurofuzzy.commands import COMMANDS
from neurofuzzy.commands._console import printed_warnings
from neurofuzzy.commands.process import process_fdr
from neurofuzzy.commands.simulate import write_simulation
from neurofuzzy.export import load_model
from neurofuzzy.flight import load_aircraft
from neurofuzzy.simulation.simulate import load_scenario, simulate
from neurofuzzy.simulation.wind_tunnel import true_derivatives

DEFAULT_SCENARIO = CONFIG_DIR / "scenarios" / "crosswind_landing.yaml"
MODEL_CONFIGS = CONFIG_DIR / "coefficients"
COEFFICIENTS = ("Cx", "CN", "Cm", "Cy", "Cl", "Cn")
LABELS = {"flm": "FLM", "ffnn": "FFNN"}


def add_parser(subparsers) -> argparse.ArgumentParser:
    parser = subparsers.add_parser(
        "pipeline",
        help=COMMANDS["pipeline"],
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--scenario", type=Path, default=DEFAULT_SCENARIO,
                        help=f"scenario YAML (default {DEFAULT_SCENARIO.relative_to(CONFIG_DIR.parent)})")
    parser.add_argument("--aircraft", type=Path, default=None,
                        help="aircraft YAML (default: the scenario's, i.e. configs/aircraft/737.yaml)")
    parser.add_argument("--models", type=Path, default=MODEL_CONFIGS,
                        help="folder of the coefficient model run configs (default configs/coefficients)")
    parser.add_argument("--runs-dir", type=Path, default=Path("runs"), help="where the run folder goes")
    parser.add_argument("--name", default=None, help="run folder name (default: the scenario's file name)")
    parser.add_argument("--flm-members", type=int, default=20,
                        help="FLM bootstrap ensemble size for the derivative bands (default 20)")
    parser.add_argument("--ffnn-members", type=int, default=4,
                        help="FFNN seed ensemble size for the derivative bands (default 4)")
    return parser


class _Steps:
    """Numbered steps on the console, each with its wall time and its warnings (once each)."""

    def __init__(self, n_steps: int):
        self.n_steps, self.index, self.started = n_steps, 0, time.perf_counter()

    @contextlib.contextmanager
    def step(self, what: str):
        """``with steps.step("doing x") as done: ... done.summary = "..."``"""
        self.index += 1
        started = time.perf_counter()
        print(f"[{self.index}/{self.n_steps}] {what} ...", flush=True)
        outcome = types.SimpleNamespace(summary="")
        with printed_warnings(file=sys.stdout):
            yield outcome
        summary = f". {outcome.summary}" if outcome.summary else ""
        print(f"      done in {time.perf_counter() - started:.1f} s{summary}", flush=True)

    def total(self) -> float:
        return time.perf_counter() - self.started


def _model_configs(folder: Path) -> list[dict]:
    paths = sorted(folder.glob("*.yaml"))
    if not paths:
        raise ValueError(f"--models {folder}: no *.yaml run configs there")
    configs = []
    for path in paths:
        config = yaml.safe_load(path.read_text())
        if not isinstance(config, dict) or "data" not in config or "target" not in config["data"]:
            raise ValueError(f"{path}: not a training run config (needs data.target)")
        configs.append(config)
    return configs


def _train_models(configs: list[dict], processed: pd.DataFrame, models_dir: Path):
    """Train every config on ``processed``; returns (runs by label and coefficient, Table 3)."""
    runs: dict[str, dict[str, object]] = {}
    rows = []
    for config in configs:
        config = {**config, "data": {**config["data"], "train": processed},
                  "output": {**config.get("output", {}), "runs_dir": str(models_dir)}}
        kind = config.get("model", {}).get("kind", "flm")
        target = config["data"]["target"]
        result = trainer.run(config)
        metrics = result.metrics
        label = LABELS[kind]
        runs.setdefault(label, {})[target] = result
        rows.append({"coefficient": target, "model": label, "r2_train": metrics["r2_train"],
                     "r2_val": metrics["r2_val"], "iterations": metrics["iterations"],
                     "seconds": metrics["seconds"]})
        extra = f", MF counts {metrics['mf_counts']}" if kind == "flm" else ""
        print(f"      {target:>2} {label:<4} R^2 train {metrics['r2_train']:.4f}  val {metrics['r2_val']:.4f}"
              f"  ({metrics['iterations']} it, {metrics['seconds']:.2f} s{extra})", flush=True)
    rows.sort(key=lambda row: (COEFFICIENTS.index(row["coefficient"]), row["model"]))
    return runs, pd.DataFrame(rows)


def _ensembles(runs: dict[str, dict[str, object]], processed: pd.DataFrame, flm_members: int,
               ffnn_members: int) -> dict[str, dict[str, object]]:
    """Bootstrap ensembles (FLM) and seed ensembles (FFNN) of the trained models."""

    models: dict[str, dict[str, object]] = {}
    for label, by_target in runs.items():
        for target, result in by_target.items():
            loaded = load_model(result.run_dir / "model.pt")
            cfg = result.config
            dataset = trainer.build_dataset(result.config, processed)  # the run's own training rows
            x, y = dataset.train_tensors()
            if label == "FLM":
                ensemble = bootstrap_flm(loaded, x, y, n_members=flm_members, ridge=cfg.fit.ridge)
            else:
                x_val, y_val = dataset.val_tensors()
                ensemble = ffnn_ensemble(loaded, x, y, n_members=ffnn_members, method=cfg.fit_method,
                                         iterations=cfg.fit.iterations, lr=cfg.fit.lr,
                                         weight_decay=cfg.fit.weight_decay, x_val=x_val, y_val=y_val,
                                         patience=cfg.fit.patience)
            models.setdefault(label, {})[target] = ensemble
    return models


def run(args: argparse.Namespace) -> int:
    steps = _Steps(5)
    scenario = load_scenario(args.scenario)
    run_dir = new_run_dir(args.runs_dir, args.name or Path(args.scenario).stem)
    print(f"neurofuzzy pipeline: scenario {args.scenario} -> {run_dir}", flush=True)

    with steps.step("simulating the landing in JSBSim and emulating the flight data recorder") as done:
        fdr_table, truth = simulate(scenario)
        fdr_path = write_simulation(run_dir / "flight", fdr_table, truth, scenario)
        done.summary = (f"{truth['t'].iloc[-1]:.0f} s of flight, touchdown at t = "
                        f"{truth.attrs['touchdown_time']:.1f} s; FDR file {fdr_path}")

    with steps.step("processing the FDR file: EKF + RTS smoother, wind, coefficients") as done:
        aircraft = load_aircraft(args.aircraft if args.aircraft is not None else truth.attrs.get("aircraft"))
        processed_out = process_fdr(fdr_path, aircraft, run_dir / "process")
        state, processed = processed_out.state, processed_out.processed
        done.summary = f"{int(processed['airborne'].sum())} airborne rows"

    with steps.step("training the 12 coefficient models (FLM structure search and FFNN)"):
        runs, table3 = _train_models(_model_configs(args.models), processed, run_dir / "models")
        models = _ensembles(runs, processed, args.flm_members, args.ffnn_members)

    with steps.step("windshear hazard along the path (F factor, Eqs. 11-12)") as done:
        config = WindshearConfig()
        hazard = hazard_table(state, config)
        found = exceedances(hazard["t"], hazard["F_bar"], config.threshold)
        hazard.to_csv(run_dir / "data_windshear.csv", index=False)
        found.to_csv(run_dir / "report_table_windshear_exceedances.csv", index=False)
        windshear_png = figures.windshear_history(state, hazard, run_dir / "fig12_windshear.png",
                                                  truth=hazard_table(truth, config), threshold=config.threshold)
        done.summary = (f"max 1-km F-bar {hazard['F_bar'].max():.3f} (threshold {config.threshold}); "
                        f"{len(found)} exceedance(s)")

    with steps.step("analysing the models (derivatives, oscillation, ground effect, hysteresis), report"):
        analysis = AnalysisConfig()
        set_points = set_point_conditions(processed, overrides=analysis.set_point_overrides)
        truth_points = set_point_truth(set_points, true_derivatives(set_points, aircraft=aircraft))
        report = analysis_report(
            run_dir, processed, models, aircraft=aircraft, table2=processed_out.table2, table3=table3,
            truth=truth_points, path_truth=truth.attrs["derivatives"],
            meta={"scenario": str(args.scenario), "touchdown_time": truth.attrs["touchdown_time"]},
            extra_figures={**processed_out.figures, windshear_png: None},
            config=analysis,
        )
    (run_dir / "pipeline.json").write_text(json.dumps({
        "scenario": str(args.scenario), "seconds": steps.total(), "max_F_bar": float(hazard["F_bar"].max()),
    }, indent=2) + "\n")

    print(f"\nReport:      {report} (and {report.with_suffix('.html')})")
    print(f"TensorBoard: tensorboard --logdir {run_dir / 'models'}")
    print(f"Total {steps.total():.0f} s")
    return 0
