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
On the linear 737: ``met`` when neither the FLM nor the FFNN finds one. Also: the share of the
Table-4 derivatives called identified that are within 15 % of the truth.

A phenomenon is found only where it is identifiable (:mod:`neurofuzzy.analysis.phenomena`): its
band at most half as wide as the effect; for the loops, not against an angle the compatibility
check read from the loop's own coefficient (beta from the Cy relation: no Cy-beta loop), no sign
change when the loop models are refitted on the record reprocessed under :data:`VARIANTS`, and
found also by the loop models fitted on the rows out of ground effect only. The truth column is
the aircraft's own, without those rules.

The 737.xml's one unsteady term is Cmadot (no beta-dot, no alpha-dot force terms), so its truth
is the static model: its TrueAerodynamics takes no rate inputs and its loops have no area.

Run: ``OMP_NUM_THREADS=1 .venv/bin/python bench/phenomena.py [--out DIR] [--seed N] [--aircraft
737-phenomena|linear]`` (1.5-2 min a flight on the shared 2-core machine); ``--seed`` flies
copies of the scenarios with that turbulence seed (written under the run folder).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from neurofuzzy.analysis.phenomena import PHENOMENA, PhenomenaConfig, detect_phenomena, reconstructed_angles
from neurofuzzy.commands.simulate import write_simulation
from neurofuzzy.pipeline import Truth, analyse, load_pipeline_config
from neurofuzzy.pipeline.stages import coefficients_stage, compat_stage, models_stage
from neurofuzzy.simulation.simulate import SCENARIO_DIR, landing_summary, load_scenario, simulate
from neurofuzzy.simulation.wind_tunnel import TrueAerodynamics, true_derivatives

SCENARIOS = {"737-phenomena": "phenomena_crosswind", "737 (linear)": "phenomena_crosswind_737"}
_RATES = ("alpha_dot", "beta_dot")
#: The coefficients with a loop (:mod:`neurofuzzy.analysis.phenomena`).
_LOOP_COEFFICIENTS = ("Cy", "Cn", "CN")
#: Reconstruction variants for the loops: the processing choices that shape the rates the loops
#: are taken against (name -> description, compat options, coefficient options).
VARIANTS = {
    "rows_4hz": ("state rows at 4 Hz (interpolated between the accelerometer samples)", {"output_rate": 4.0}, {}),
    "rate_window_1.75s": ("alpha_dot, beta_dot from a 1.75-s Savitzky-Golay window (2.75 s)", {},
                          {"derivative_window": 1.75}),
    "rate_window_3.75s": ("the same from a 3.75-s window", {}, {"derivative_window": 3.75}),
}


def _scenario(scenario_name: str, seed: int | None, out: Path):
    """The scenario, or a copy of its YAML with the turbulence seed ``seed`` under ``out``."""
    if seed is None:
        return load_scenario(scenario_name)
    raw = yaml.safe_load((SCENARIO_DIR / f"{scenario_name}.yaml").read_text())
    raw["seed"] = seed
    out.mkdir(parents=True, exist_ok=True)
    copy = out / f"{scenario_name}_seed{seed}.yaml"
    copy.write_text(yaml.safe_dump(raw, sort_keys=False))
    return load_scenario(copy)


def _flight(scenario_name: str, seed: int | None, out: Path):
    scenario = _scenario(scenario_name, seed, out)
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


def _loop_models(result, table: pd.DataFrame, rows: str, runs_dir: Path):
    """The loop coefficients' models (both kinds, ensembles as in ``analyse``) fitted on the rows
    ``rows`` of the processed table ``table``."""
    models = dataclasses.replace(result.config.models, rows=rows, coefficients={
        c: result.config.models.coefficients[c] for c in _LOOP_COEFFICIENTS})
    return models_stage(table, models, result.config.ensembles, runs_dir=runs_dir).ensembles


def _loop_checks(result, out: Path, h_b_free: float) -> tuple[dict, dict]:
    """``(variants, free_air)``: kind -> variant -> loop models on the record reprocessed under
    each of :data:`VARIANTS`; kind -> the loop models fitted on the rows out of ground effect."""
    variants = {}
    for name, (_, compat_options, coefficient_options) in VARIANTS.items():
        compat = compat_stage(result.record, dataclasses.replace(result.config.compat, **compat_options))
        table = coefficients_stage(result.record, compat,
                                   dataclasses.replace(result.config.coefficients, **coefficient_options)).processed
        for kind, models in _loop_models(result, table, result.config.models.rows, out / name).items():
            variants.setdefault(kind, {})[name] = models
    processed = result.coefficients.processed
    free_rows = processed[result.config.models.rows].astype(bool) & (processed["h_b"] >= h_b_free)
    free_air = _loop_models(result, processed.assign(free_air_row=free_rows), "free_air_row", out / "free_air")
    return variants, free_air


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


def _cell(row: pd.Series) -> str:
    text = f"{row['estimate']:+.3f} [{row['lower']:+.3f}, {row['upper']:+.3f}]"
    return text + (" found" if row["found"] else "" if row["identifiable"] else " n/i")


def _verdicts(found: dict, config: PhenomenaConfig, linear: bool) -> pd.DataFrame:
    truth, flm, ffnn = (found[k].table.set_index("phenomenon") for k in ("truth", "FLM", "FFNN"))
    rows = []
    for name in truth.index:
        t, f, n = truth.loc[name], flm.loc[name], ffnn.loc[name]
        if name in found["truth"].histories and name in found["FLM"].histories:
            place = _iou(_significant(found["truth"].histories[name], name, config),
                         _significant(found["FLM"].histories[name], name, config))
        else:
            place = 1.0 if f["direction"] == t["direction"] else 0.0
        error = (abs(f["estimate"] - t["estimate"]) / abs(t["estimate"]) if abs(t["estimate"]) > 1e-6
                 else math.nan)
        false = [k for k, r in (("FLM", f), ("FFNN", n)) if r["found"]]
        if linear:
            verdict = f"MISSED (false phenomenon: {', '.join(false)})" if false else "met (none found)"
        elif not f["identifiable"]:
            verdict = f"not identifiable: {f['reason']}"
        else:
            checks = {"found": bool(f["found"]), "size": bool(error <= 0.25), "place": bool(place >= 0.5)}
            verdict = "met" if all(checks.values()) else "missed: " + ", ".join(k for k, v in checks.items() if not v)
        static = name in found["FLM"].histories
        rows.append({
            "phenomenon": name,
            "truth": f"{t['estimate']:+.3f}" + (" found" if t["found"] else ""),
            "FLM": _cell(f),
            "FFNN": _cell(n),
            "FLM / FFNN variants": ("-" if static or not math.isfinite(f["variant_min"]) else
                                    f"{f['variant_min']:+.2f}..{f['variant_max']:+.2f} / "
                                    f"{n['variant_min']:+.2f}..{n['variant_max']:+.2f}"),
            "FLM / FFNN out of GE": ("-" if not math.isfinite(f["free_air"]) else
                                     f"{f['free_air']:+.2f} / {n['free_air']:+.2f}"),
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
    parser.add_argument("--seed", type=int, default=None, help="turbulence seed (default the scenarios' own)")
    parser.add_argument("--aircraft", choices=("737-phenomena", "linear"), default=None,
                        help="fly only this aircraft's scenario (default both)")
    args = parser.parse_args()
    config = PhenomenaConfig()
    base = args.out or Path(tempfile.mkdtemp(prefix="phenomena-"))
    for label, scenario_name in SCENARIOS.items():
        if args.aircraft and (args.aircraft == "linear") != (label == "737 (linear)"):
            continue
        out = base / f"{scenario_name}_seed{args.seed}" if args.seed is not None else base / scenario_name
        scenario, truth_table, result, seconds = _flight(scenario_name, args.seed, out)
        started, cpu = time.perf_counter(), time.process_time()
        variants, free_air = _loop_checks(result, out / "loop_checks", config.h_b_free)
        processed = result.coefficients.processed
        path = processed[processed[result.config.models.rows].astype(bool)]
        aircraft = result.record.aircraft
        reconstructed = reconstructed_angles(result.compat.diagnostics)
        found = {kind: detect_phenomena(result.models.ensembles[kind], path, aircraft=aircraft, config=config,
                                        reconstructed=reconstructed, variants=variants[kind], free_air=free_air[kind])
                 for kind in ("FLM", "FFNN")}
        gated = label == "737-phenomena"
        found["truth"] = detect_phenomena(_true_models(result, gated), path, aircraft=aircraft, config=config)
        landing = landing_summary(truth_table)
        print(f"\n## {label}: {scenario.source}")
        print(f"touchdown {landing['touchdown_time']:.1f} s, sink {landing['sink_rate']:.2f} m/s, "
              f"{landing['y']:+.1f} m off the centre line; {len(path)} model rows; analyse {seconds:.0f} s, "
              f"loop checks {time.perf_counter() - started:.0f} s ({time.process_time() - cpu:.0f} s CPU)")
        print("MF counts: " + "; ".join(f"{k.split('_')[0]} {v.get('mf_counts')}"
                                        for k, v in result.models.diagnostics.items() if k.endswith("FLM")))
        print(f"reconstructed from a coefficient's relation: {reconstructed or 'none'}; variants: "
              + "; ".join(f"{k} ({v[0]})" for k, v in VARIANTS.items()))
        print(_markdown(_verdicts(found, config, linear=not gated)))
        for kind in ("FLM", "FFNN"):
            table = found[kind].table
            why = table[~table["identifiable"].astype(bool)]
            print(f"{kind} not identifiable: " + ("; ".join(f"{r.phenomenon}: {r.reason}" for r in why.itertuples())
                                                  or "none"))
        print(f"Table-4 derivatives called identified: {_identified_within(result)}")
        print(f"run folder: {result.run_dir}")


if __name__ == "__main__":
    main()
