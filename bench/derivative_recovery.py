"""Derivative recovery against the JSBSim truth, and the microburst F-factor timing.

    python bench/derivative_recovery.py [--run-dir RUNS/crosswind_landing] [--skip-microburst]

Part 1 (the doublet flight-test scenario). ``python -m neurofuzzy pipeline --scenario
crosswind_landing`` is run into a temporary folder (or an existing run folder is read), and its
Table 4 is printed for CNa, Cma, Cmde, CYb, Cnb, Cndr, Cnr, Clb, Clp: the truth (JSBSim's own
derivative at the set point, the virtual wind tunnel), the FLM and FFNN estimates with their
ensemble bands, the relative error and the tool's identifiability verdict. Target: within 15 %
for the well-excited stiffness and control derivatives CNa, Cma, CYb, Cnb, Cmde, Cndr; an honest
"not identifiable" elsewhere.

Beside it, the same FLM structure search on the simulator's exact states (4 Hz rows of the
truth table, no recorder, no filter): the column ``FLM(truth data)`` separates what the
modelling loses from what the flight-path reconstruction loses.

Part 2 (microburst scenario). simulate -> read the FDR file -> EKF + RTS -> 1-km F factor
(Eq. 12) from the estimated wind, against the same from the true wind: first exceedance of the
0.13 threshold. Target: within 2 s.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from neurofuzzy._paths import CONFIG_DIR

NAMES = ("CNa", "Cma", "Cmde", "CYb", "Cnb", "Cndr", "Cnr", "Clb", "Clp")
TARGETED = ("CNa", "Cma", "CYb", "Cnb", "Cmde", "Cndr")
TOLERANCE = 0.15


def _pipeline(runs_dir: Path) -> Path:
    from neurofuzzy.__main__ import main

    status = main(["pipeline", "--scenario", "crosswind_landing", "--runs-dir", str(runs_dir), "--name",
                   "crosswind_landing"])
    if status != 0:
        raise SystemExit(f"pipeline failed with status {status}")
    return runs_dir / "crosswind_landing"


def _truth_data_flm(run_dir: Path) -> pd.DataFrame:
    """FLMs (the pipeline's run template, inputs and rows rule) fitted on the exact 4 Hz truth
    states; set-point estimates."""
    from dataclasses import replace

    from neurofuzzy.analysis.derivatives import set_point_table
    from neurofuzzy.flight import load_aircraft
    from neurofuzzy.pipeline import PipelineConfig
    from neurofuzzy.pipeline.config import EnsemblesConfig, ModelsConfig
    from neurofuzzy.pipeline.stages import models_stage

    truth = pd.read_csv(run_dir / "flight" / "truth.csv")
    processed = pd.read_csv(run_dir / "process" / "processed.csv")
    step = int(round(0.25 / float(np.median(np.diff(truth["t"])))))
    exact = truth.iloc[::step].reset_index(drop=True)
    exact["hdot"] = -exact["V_D"]
    # k1, k2 are properties of the motion, taken from the processed table at the same times
    for name in ("k1", "k2"):
        exact[name] = np.interp(exact["t"], processed["t"], processed[name])
    exact["airborne"] = exact["wow"] < 0.5
    exact = exact[exact["t"] <= processed.loc[processed["airborne"].astype(bool), "t"].max()]
    # the truth has no quality screening: every airborne row is a model row
    config = replace(ModelsConfig(), kinds=("flm",), rows="airborne")
    with tempfile.TemporaryDirectory() as tmp:
        stage = models_stage(exact, config, EnsemblesConfig(flm_members=2), runs_dir=tmp)
    # the run's own set points: its grid on the rows its models were trained on
    pipeline = PipelineConfig()
    conditions = pipeline.analysis.set_points.conditions(processed[processed[pipeline.models.rows].astype(bool)])
    return set_point_table({"FLM(truth data)": stage.ensembles["FLM"]}, conditions, NAMES, aircraft=load_aircraft())


def derivative_table(run_dir: Path) -> pd.DataFrame:
    table4 = pd.read_csv(run_dir / "table4_derivatives.csv")
    verdicts = pd.read_csv(run_dir / "report_table_identifiability.csv")
    table = table4.merge(verdicts[["derivative", "condition", "model", "identifiable", "reason"]],
                         on=["derivative", "condition", "model"], how="left")
    table = table[table["derivative"].isin(NAMES)]
    wide = table.pivot_table(index=["derivative", "condition"], columns="model",
                             values=["estimate", "lower", "upper"], aggfunc="first")
    out = table.drop_duplicates(["derivative", "condition"])[["derivative", "condition", "truth"]].copy()
    out = out.set_index(["derivative", "condition"])
    for model in ("FLM", "FFNN"):
        rows = table[table["model"] == model].set_index(["derivative", "condition"])
        out[model] = wide[("estimate", model)]
        out[f"{model} error %"] = 100.0 * (out[model] - out["truth"]) / out["truth"].abs()
        out[f"{model} verdict"] = rows["reason"]
    return out.reset_index()


def _microburst() -> dict:
    from neurofuzzy.analysis.windshear import WindshearConfig, exceedances, hazard_table
    from neurofuzzy.commands.process import process_fdr
    from neurofuzzy.simulation.simulate import simulate

    fdr, truth = simulate(CONFIG_DIR / "scenarios" / "microburst_approach.yaml")
    state = process_fdr(fdr).state
    config = WindshearConfig()
    rows = {}
    for label, table in (("estimated wind", state), ("true wind", truth)):
        hazard = hazard_table(table, config)
        found = exceedances(hazard["t"], hazard["F_bar"], config.threshold)
        rows[label] = {"max F_bar": float(np.nanmax(hazard["F_bar"])),
                       "first exceedance [s]": float(found["start"].iloc[0]) if len(found) else float("nan")}
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--run-dir", type=Path, help="an existing pipeline run folder (default: run it now)")
    parser.add_argument("--skip-microburst", action="store_true")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    pd.set_option("display.width", 200)
    pd.set_option("display.max_columns", 20)

    with tempfile.TemporaryDirectory() as tmp:
        run_dir = args.run_dir or _pipeline(Path(tmp))
        table = derivative_table(run_dir)
        exact = _truth_data_flm(run_dir).set_index(["derivative", "condition"])["estimate"]
        table["FLM(truth data)"] = table.set_index(["derivative", "condition"]).index.map(exact)
        table["FLM(truth data) error %"] = 100.0 * (table["FLM(truth data)"] - table["truth"]) / table["truth"].abs()
    print("\nDerivatives at the Table-4 set points (per rad; rate derivatives per p b/2V, r b/2V)\n")
    print(table.round(4).to_string(index=False))

    print(f"\nTarget: |error| <= {100 * TOLERANCE:.0f} % for {', '.join(TARGETED)} where identified")
    summary = []
    for name in TARGETED:
        rows = table[table["derivative"] == name]
        for model in ("FLM", "FFNN"):
            identified = rows[rows[f"{model} verdict"] == "identified"]
            within = (identified[f"{model} error %"].abs() <= 100 * TOLERANCE).sum()
            summary.append({"derivative": name, "model": model, "identified set points": len(identified),
                            "within 15 %": int(within),
                            "worst |error| % (identified)": identified[f"{model} error %"].abs().max()})
    print(pd.DataFrame(summary).round(1).to_string(index=False))

    if not args.skip_microburst:
        print("\nMicroburst scenario: 1-km averaged F factor (Eq. 12), threshold 0.13\n")
        rows = _microburst()
        frame = pd.DataFrame(rows).T
        print(frame.round(3).to_string())
        delta = rows["estimated wind"]["first exceedance [s]"] - rows["true wind"]["first exceedance [s]"]
        print(f"\nfirst exceedance, estimated - true: {delta:+.2f} s (target within 2 s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
