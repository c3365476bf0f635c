"""Issue 11: does the analysis find the paper's phenomena where they are, and none where they are not?

Flies configs/scenarios/phenomena_crosswind.yaml (the 737-phenomena: added terms of known size)
and phenomena_crosswind_737.yaml (the same flight with the linear JSBSim 737), runs the whole
``analyse`` chain on each FDR file with its Truth (as ``python -m neurofuzzy pipeline`` does), and
runs :func:`neurofuzzy.analysis.phenomena.detect_phenomena` on the FLM and FFNN ensembles and on
the true aerodynamics (``TrueAerodynamics``: the wind tunnel behind the same interface) over the
same path rows (the models' training rows).

Verdict per phenomenon on the phenomena aircraft: ``met`` when the FLM finds it (right sign,
band excluding zero), its size is within 25 % of the truth, and it is in the right part of the
path (static phenomena: the rows where the per-row effect is significant, |e| >= min_effect with
the expected sign, overlap the truth's with IoU >= 0.5; loops: the same direction as the truth's).
On the linear 737: ``met`` when the FLM finds none. Also: the share of the Table-4 derivatives
called identified that are within 15 % of the truth.

The 737.xml's one unsteady term is Cmadot (no beta-dot, no alpha-dot force terms), so its truth
is the static model: its TrueAerodynamics takes no rate inputs and its loops have no area.

Run: ``OMP_NUM_THREADS=1 .venv/bin/python bench/phenomena.py [--out DIR]`` (about 5-8 min).
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from neurofuzzy.analysis.phenomena import PHENOMENA, PhenomenaConfig, detect_phenomena
from neurofuzzy.commands.simulate import write_simulation
from neurofuzzy.pipeline import Truth, analyse, load_pipeline_config
from neurofuzzy.simulation.simulate import landing_summary, load_scenario, simulate
from neurofuzzy.simulation.wind_tunnel import TrueAerodynamics, true_derivatives

SCENARIOS = {"737-phenomena": "phenomena_crosswind", "737 (linear)": "phenomena_crosswind_737"}
_RATES = ("alpha_dot", "beta_dot")


def _flight(scenario_name: str, out: Path):
    scenario = load_scenario(scenario_name)
    fdr, truth_table = simulate(scenario)
    fdr_path = write_simulation(out / "flight", fdr, truth_table, scenario)
    aircraft = str(scenario.aircraft_path)
    truth = Truth(table=truth_table, path_derivatives=truth_table.attrs["derivatives"],
                  set_point_derivatives=lambda c: true_derivatives(c, aircraft=aircraft),
                  meta={"scenario": scenario.name, "touchdown_time": truth_table.attrs["touchdown_time"]})
    config = load_pipeline_config({"record": {"aircraft": aircraft}})
    started = time.perf_counter()
    result = analyse(fdr_path, config, run_dir=out / "run", truth=truth)
    return scenario, truth_table, result, time.perf_counter() - started


def _true_models(result, gated: bool) -> dict:
    aircraft = result.record.aircraft
    out = {}
    for coefficient, model in result.models.ensembles["FLM"].items():
        names = [n for n in model.input_names if gated or n not in _RATES]
        out[coefficient] = TrueAerodynamics(coefficient, names, aircraft=aircraft)
    return out


def _significant(history: pd.DataFrame, name: str, config: PhenomenaConfig) -> np.ndarray:
    sign = PHENOMENA[name][1]
    return (np.sign(history["effect"].to_numpy()) == sign) & (
        np.abs(history["effect"].to_numpy()) >= config.min_effect[name])


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    union = (a | b).sum()
    return float((a & b).sum() / union) if union else math.nan


def _verdicts(found: dict, config: PhenomenaConfig, linear: bool) -> pd.DataFrame:
    truth, flm, ffnn = found["truth"], found["FLM"], found["FFNN"]
    rows = []
    for name in truth.table["phenomenon"]:
        t = truth.table.set_index("phenomenon").loc[name]
        f = flm.table.set_index("phenomenon").loc[name]
        n = ffnn.table.set_index("phenomenon").loc[name]
        if name in truth.histories and name in flm.histories:
            place = _iou(_significant(truth.histories[name], name, config), _significant(flm.histories[name], name, config))
        else:
            place = 1.0 if f["direction"] == t["direction"] else 0.0
        error = (abs(f["estimate"] - t["estimate"]) / abs(t["estimate"]) if abs(t["estimate"]) > 1e-6
                 else math.nan)
        if linear:
            verdict = "met (none found)" if not f["found"] else "MISSED (false phenomenon)"
        else:
            checks = {"found": bool(f["found"]), "size": bool(error <= 0.25), "place": bool(place >= 0.5)}
            verdict = "met" if all(checks.values()) else "missed: " + ", ".join(k for k, v in checks.items() if not v)
        rows.append({
            "phenomenon": name,
            "truth": f"{t['estimate']:+.3f}" + (" found" if t["found"] else ""),
            "FLM": f"{f['estimate']:+.3f} [{f['lower']:+.3f}, {f['upper']:+.3f}]" + (" found" if f["found"] else ""),
            "FFNN": f"{n['estimate']:+.3f} [{n['lower']:+.3f}, {n['upper']:+.3f}]" + (" found" if n["found"] else ""),
            "FLM error": f"{100 * error:.0f} %" if math.isfinite(error) else "-",
            "place": f"{place:.2f}" if math.isfinite(place) else "-",
            "verdict": verdict,
        })
    return pd.DataFrame(rows)


def _identified_within(result, tolerance: float = 0.15) -> str:
    table = result.analysis.identifiability
    called = table[table["identifiable"].astype(bool) & table["truth"].notna()]
    if called.empty:
        return "none called identified"
    error = (called["estimate"] - called["truth"]).abs() / called["truth"].abs()
    inside = called[error <= tolerance]
    outside = called[error > tolerance]
    worst = ", ".join(f"{r.model} {r.derivative} {r.condition} {100 * e:.0f} %"
                      for r, e in zip(outside.itertuples(), error[error > tolerance]))
    return f"{len(inside)}/{len(called)} within {100 * tolerance:.0f} %" + (f" (outside: {worst})" if worst else "")


def _markdown(table: pd.DataFrame) -> str:
    """A pipe table of string cells (bench/README.md's format)."""
    lines = ["| " + " | ".join(table.columns) + " |", "|" + "---|" * len(table.columns)]
    lines += ["| " + " | ".join(str(v) for v in row) + " |" for row in table.itertuples(index=False)]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None, help="folder for the run folders (default a temporary one)")
    args = parser.parse_args()
    config = PhenomenaConfig()
    base = args.out or Path(tempfile.mkdtemp(prefix="phenomena-"))
    for label, scenario_name in SCENARIOS.items():
        scenario, truth_table, result, seconds = _flight(scenario_name, base / scenario_name)
        processed = result.coefficients.processed
        path = processed[processed[result.config.models.rows].astype(bool)]
        aircraft = result.record.aircraft
        found = {kind: detect_phenomena(result.models.ensembles[kind], path, aircraft=aircraft, config=config)
                 for kind in ("FLM", "FFNN")}
        gated = label == "737-phenomena"
        found["truth"] = detect_phenomena(_true_models(result, gated), path, aircraft=aircraft, config=config)
        landing = landing_summary(truth_table)
        print(f"\n## {label}: {scenario.source}")
        print(f"touchdown {landing['touchdown_time']:.1f} s, sink {landing['sink_rate']:.2f} m/s, "
              f"{landing['y']:+.1f} m off the centre line; {len(path)} model rows; analyse {seconds:.0f} s")
        print("MF counts: " + "; ".join(f"{k.split('_')[0]} {v.get('mf_counts')}"
                                        for k, v in result.models.diagnostics.items() if k.endswith("FLM")))
        print(_markdown(_verdicts(found, config, linear=not gated)))
        print(f"Table-4 derivatives called identified: {_identified_within(result)}")
        print(f"run folder: {result.run_dir}")


if __name__ == "__main__":
    main()
