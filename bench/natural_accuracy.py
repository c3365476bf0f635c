"""Accuracy on the family of natural flights, end to end through a mapping (issue 10).

Each flight of the family (:mod:`neurofuzzy.simulation.family`: the JSBSim 737 and 787-8, no
identification inputs, wind stories, turbulence, recorder biases and time skews) is simulated,
its FDR table written as a CSV file in a neutral decoded layout with a mapping YAML beside it
(the columns of ``tests/_neutral_layout.py``: its own names, a magnetic heading, a normalised
flap position, the runway, field and touchdown in the mapping), and processed by ``analyse``
through that mapping as a recorded file would be. The truth is not handed to ``analyse``'s
report (only the wind tunnel at the set points, for Table 4); every measure below is taken here
against the truth table, on the airborne rows from 5 s after the start to touchdown, the truth
interpolated to the state times (the measures of ``bench/compat_accuracy.py``):

- RMS errors of W_x, W_y, W_z [kt], beta [deg], p, q, r [deg/s]; bias errors of a_x, a_y, a_N
  [g], the alpha vane and the heading [deg] against the injected biases;
- R^2 of the processed coefficients (Cx, Cy, CN, Cl, Cm, Cn) and of the smoothed angular
  accelerations against the truth, beside the model-free reference: a cubic smoothing spline
  through the 4-Hz attitudes (1-Hz heading), differentiated twice and turned into p_dot, q_dot,
  r_dot by the kinematic equations, its smoothing picked per axis from a grid AGAINST THE TRUTH
  (an oracle: no real record could choose it so);
- Table 3: held-out R^2 of every model; Table 4: of the derivatives at the set points that the
  tool calls identified, how many are outside 15 % of JSBSim's own, and how many of the targeted
  set points (CNa, Cma, Cmde, CYb, Cnb, Cndr) are identified.

Per measure the table gives the median over the flights and the value 90 % of them meet (the
90th percentile of an error, the 10th of an R^2).

Seeds. :data:`BENCH_SEEDS` are the flights this bench reports. :data:`TUNING_SEEDS` are a separate
set on which the methods of issue 10 (the vane bias from a_N, the heading bias from the track) were
chosen (``--tuning``); no option was chosen on the bench seeds.

Run: ``python bench/natural_accuracy.py [--workers 2] [--stages compat|all] [--tuning]
[--seeds 3 4 ...] [--set option=value ...] [--verdicts DIR]``; ``--verdicts DIR`` saves each
flight's identifiability table (with the truth) and its row there, and ``--rescore DIR
[--identifiability key=value ...]`` scores those tables under another ``IdentifiabilityConfig``
without flying again. ``--input-errors`` (with ``all``) adds, per flight, the errors-in-variables
measurement of :func:`input_error_refits` to the FLM rows of the saved tables and to the row, with
the smoother's RMS 1-sigma of alpha, beta, p, q, r over its RMS error against the truth
(``--rescore`` prints the totals). ``--reconstruction VARIANT ...`` (with ``all``) adds to the
saved tables the set-point derivatives of every model refitted on the record reprocessed under
each named variant of :data:`neurofuzzy.analysis.reconstruction_sensitivity.VARIANTS` (and on the
default reconstruction, ``refit``); ``--rescore DIR --reconstruction VARIANT ...
--identifiability max_reconstruction_change=X`` scores the reconstruction-sensitivity check
under any subset of them and limit (without ``--reconstruction``: the config's variants;
``--reconstruction`` alone: no check). ``--rescore DIR --reprocess`` adds the local-slope check
(:func:`local_slopes`) to verdicts saved without it: each flight flown again and processed
(no models, a few seconds), its rows checked to reproduce the saved support. A flight that fails is a row with its ``error``. ``--stages compat`` stops after the coefficients
(no models, no Table 3/4; a minute for 12 flights on 2 cores), ``all`` (default) runs the whole of
``analyse`` (about a minute per flight per core). One torch thread per worker process.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys
import tempfile
import time
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from _neutral_layout import MAGNETIC_VARIATION_DEG, NEUTRAL  # noqa: E402  (the neutral columns)
from compat_accuracy import ANGULAR_ACCELERATIONS, COEFFICIENTS, DEG, G, KT, _parse_value, _rms  # noqa: E402

BENCH_SEEDS = tuple(range(1000, 1024))
TUNING_SEEDS = tuple(range(2000, 2012))
TARGETED = ("CNa", "Cma", "CYb", "Cnb", "Cmde", "Cndr")
_SPLINE_LAMBDAS = tuple(10.0 ** k for k in np.arange(-6.0, 1.01, 0.5))


def _neutral(fdr: pd.DataFrame, truth: pd.DataFrame, aircraft) -> tuple[pd.DataFrame, dict]:
    """The recorded FDR table (project layout) rewritten in the neutral layout, and its mapping."""
    from neurofuzzy.flight.fdr import load_mapping

    columns = {cm.columns[0]: name for name, cm in load_mapping("neurofuzzy").channels.items()}
    table = pd.DataFrame({"TIME": fdr["t_s"]})
    keys, angles = aircraft.flap_table
    for column, name in columns.items():
        values = fdr[column].to_numpy(dtype=float)
        if name == "psi":
            values = np.mod(values - MAGNETIC_VARIATION_DEG, 360.0)
        if name == "df":
            values = np.round(np.interp(np.radians(values), angles, keys) * 1024.0) / 1024.0
        table[NEUTRAL[name][0]] = values
    channels = {}
    for name, (column, unit) in NEUTRAL.items():
        entry = {"column": column, "unit": unit}
        entry.update({"psi": {"heading": "magnetic"}, "V_a": {"airspeed": "cas"},
                      "df": {"lookup": "flap_table"}}.get(name, {}))
        channels[name] = entry
    mapping = {
        "name": "neutral", "description": "a natural flight of the family in a neutral decoded layout",
        "aircraft_type": aircraft.type, "time": {"column": "TIME", "unit": "s"},
        "magnetic_variation_deg": MAGNETIC_VARIATION_DEG,
        "runway": {"heading_deg": math.degrees(truth.attrs["runway_heading"]),
                   "field_elevation_ft": truth.attrs["field_elevation"] / 0.3048},
        "touchdown_time_s": float(truth.attrs["touchdown_time"]), "channels": channels,
    }
    return table, mapping


def _r2(estimate, reference) -> float:
    ok = np.isfinite(estimate) & np.isfinite(reference)
    e, r = estimate[ok], reference[ok]
    return float(1.0 - np.sum((e - r) ** 2) / np.sum((r - r.mean()) ** 2))


def _spline_reference(record, times: np.ndarray, truth: pd.DataFrame) -> dict[str, float]:
    """R^2 of p_dot, q_dot, r_dot from smoothing splines through the recorded attitudes at
    ``times``, each angle's smoothing chosen from a grid against its axis's truth (oracle)."""
    from scipy.interpolate import make_smoothing_spline

    truth_at = {c: np.interp(times, truth["t"], truth[c]) for c in ANGULAR_ACCELERATIONS}
    series = {}
    for name in ("phi", "theta", "psi"):
        ch = record.channels[name]
        t, y = np.asarray(ch.t, dtype=float), np.asarray(ch.values, dtype=float)
        ok = np.isfinite(y)
        series[name] = (t[ok], np.unwrap(y[ok]) if name == "psi" else y[ok])

    def derivatives(lams):
        out = {}
        for name, lam in lams.items():
            spline = make_smoothing_spline(*series[name], lam=lam)
            out[name] = [spline(times, nu) for nu in (0, 1, 2)]
        return out

    def accelerations(d):
        (ph, ph1, ph2), (th, th1, th2), (_, ps1, ps2) = d["phi"], d["theta"], d["psi"]
        sf, cf, st, ct = np.sin(ph), np.cos(ph), np.sin(th), np.cos(th)
        # time derivatives of p = phi' - psi' sin(theta), q = theta' cos(phi) + psi' cos(theta) sin(phi),
        # r = psi' cos(theta) cos(phi) - theta' sin(phi)
        return {
            "p_dot": ph2 - ps2 * st - ps1 * th1 * ct,
            "q_dot": th2 * cf - th1 * ph1 * sf + ps2 * ct * sf - ps1 * th1 * st * sf + ps1 * ph1 * ct * cf,
            "r_dot": ps2 * ct * cf - ps1 * th1 * st * cf - ps1 * ph1 * ct * sf - th2 * sf - th1 * ph1 * cf,
        }

    chosen = {"phi": 1e-3, "theta": 1e-3, "psi": 1e-1}
    for name, axis in (("theta", "q_dot"), ("phi", "p_dot"), ("psi", "r_dot")):
        scores = {lam: _r2(accelerations(derivatives({**chosen, name: lam}))[axis], truth_at[axis])
                  for lam in _SPLINE_LAMBDAS}
        chosen[name] = max(scores, key=scores.get)
    final = accelerations(derivatives(chosen))
    return {c: _r2(final[c], truth_at[c]) for c in ANGULAR_ACCELERATIONS}


def _flight(seed: int, stages: str, options: dict, keep: Path | None, verdicts: Path | None,
            input_errors: bool = False, reconstruction: tuple[str, ...] = (), grid: str = "flown") -> dict:
    """Every measure of one flight (a worker process); its files go under ``keep`` or a temporary
    folder removed afterwards; its Table-4 verdicts with the truth to ``verdicts/<seed>.csv``;
    ``grid``: the set points' (``analysis.set_points.grid``)."""
    try:
        if keep is not None:
            row = _measure(seed, stages, options, Path(keep), verdicts, input_errors, reconstruction, grid)
        else:
            with tempfile.TemporaryDirectory(prefix="natural-") as folder:
                row = _measure(seed, stages, options, Path(folder), verdicts, input_errors, reconstruction, grid)
    except Exception as exc:  # one flight's failure is a row of the table, not the end of the run
        row = {"seed": seed, "error": f"{type(exc).__name__}: {exc}"}
    if verdicts is not None:
        pd.DataFrame([row]).to_csv(Path(verdicts) / f"row-{seed}.csv", index=False)
    return row


def _score_verdicts(t4: pd.DataFrame) -> dict:
    """Identified set points, those outside 15 % of the truth, targeted ones identified; of the
    targeted, those at flown conditions (not called extrapolated: the issue's denominator)."""
    t4 = t4[np.isfinite(t4["truth"]) & (t4["truth"] != 0)]
    error = (t4["estimate"] - t4["truth"]).abs() / t4["truth"].abs()
    identified = t4["identifiable"].astype(bool)
    targeted = t4["derivative"].isin(TARGETED)
    flown = targeted & (t4["reason"] != "extrapolated")
    return {"identified": int(identified.sum()), "identified >15%": int((identified & (error > 0.15)).sum()),
            "targeted": int(targeted.sum()), "targeted identified": int((targeted & identified).sum()),
            "targeted flown": int(flown.sum())}


def local_slopes(seed: int, t4: pd.DataFrame, config) -> pd.DataFrame:
    """``t4`` (a saved verdict frame) with the local-slope check's ``local_slope`` and
    ``local_slope_difference`` (:func:`neurofuzzy.analysis.derivatives.local_slope`, ``config``'s
    ``local_slope_steps``) from flight ``seed`` flown again and processed (read, compat,
    coefficients; no wind tunnel, no models: a few seconds), on the rows and model inputs of the
    pipeline's defaults. The reprocessed rows must give the saved ``support`` of every set point
    whose derivative is about the swept angle (else the code that processes the flight changed
    since the verdicts were saved: an error)."""
    from neurofuzzy.analysis.derivatives import (DEFAULT_DELTAS, LONGITUDINAL, derivative_spec, local_slope,
                                                 local_slope_difference, reference_lengths)
    from neurofuzzy.errors import NeurofuzzyWarning
    from neurofuzzy.pipeline import PipelineConfig

    pipeline = PipelineConfig()
    with tempfile.TemporaryDirectory(prefix="natural-") as folder, warnings.catch_warnings():
        warnings.simplefilter("ignore", NeurofuzzyWarning)
        _, aircraft, _, record_config = record_flight(seed, Path(folder), derivatives=False)
        _, _, coefficients = process_recorded(Path(folder), record_config)
    processed = coefficients.processed
    rows = processed[processed[pipeline.models.rows].astype(bool)]
    conditions = pipeline.analysis.set_points.conditions(
        rows, overrides=pipeline.analysis.set_point_overrides).set_index("condition")
    lengths, slopes = reference_lengths(aircraft), []
    for r in t4.itertuples():
        spec = derivative_spec(r.derivative)
        sweep = "alpha" if spec.coefficient in LONGITUDINAL else "beta"
        point = conditions.loc[r.condition].drop("sweep")
        if spec.input == sweep:
            near = np.abs(rows[sweep] - point[sweep]) <= config.support_steps * DEFAULT_DELTAS[sweep]
            if int(near.sum()) != r.support:
                raise SystemExit(f"seed {seed}: {r.derivative} at {r.condition}: {int(near.sum())} reprocessed rows "
                                 f"near the set point, {r.support:g} when the verdicts were saved: the processing changed")
        inputs = pipeline.models.input_sets[pipeline.models.coefficients[spec.coefficient]]
        slopes.append(local_slope(rows, point.to_dict(), inputs, spec, sweep, steps=config.local_slope_steps,
                                  lengths=lengths))
    return t4.assign(local_slope=slopes, local_slope_difference=local_slope_difference(t4["estimate"], slopes))


def rescore(folder: Path, config, variants: tuple[str, ...] | None = None, reprocess: bool = False,
            by_derivative: list | None = None) -> pd.DataFrame:
    """The Table-4 scores of saved verdict frames (``--verdicts``) under another
    ``IdentifiabilityConfig`` (the rule of :func:`neurofuzzy.analysis.ensemble.identifiable` on
    the saved band, excitation, support, disagreement and variance inflation); ``variants``: the
    reconstruction variants whose saved refits (``--reconstruction``) give the reconstruction
    change (default ``config.reconstruction_variants``; none: no check). The local-slope check
    enters where the frame has ``local_slope_difference``, or with ``reprocess`` from
    :func:`local_slopes` (a frame saved before the check). ``by_derivative`` (a list) receives
    each flight's rescored frame."""
    from neurofuzzy.analysis.derivatives import identifiability_verdict
    from neurofuzzy.analysis.reconstruction_sensitivity import relative_change

    variants = config.reconstruction_variants if variants is None else tuple(variants)
    rows = []
    for path in sorted(folder.glob("[0-9]*.csv")):
        t4 = pd.read_csv(path, keep_default_na=False, na_values=[""])
        t4 = t4.drop(columns=["reconstruction_change", "reconstruction_variant"], errors="ignore")
        if variants:
            missing = [v for v in ("refit", *variants) if v not in t4.columns]
            if missing:
                raise SystemExit(f"{path}: no saved refits {missing}; fly with --reconstruction {' '.join(variants)}")
            t4 = relative_change(t4, list(variants))
        if reprocess and "local_slope_difference" not in t4.columns:
            t4 = local_slopes(int(path.stem), t4, config)
        t4 = identifiability_verdict(t4, config)
        if by_derivative is not None:
            by_derivative.append(t4.assign(seed=int(path.stem)))
        scores = _score_verdicts(t4)
        if set(INPUT_ERROR_VARIANTS) <= set(t4.columns):
            scores.update(_score_input_errors(t4))
        rows.append({"seed": int(path.stem), **scores})
    return pd.DataFrame(rows)


def _print_by_derivative(tables: list) -> None:
    """Per derivative: identified, of them within 15 % of the truth."""
    t4 = pd.concat(tables, ignore_index=True)
    t4 = t4[np.isfinite(t4["truth"]) & (t4["truth"] != 0)]
    identified = t4["identifiable"].astype(bool)
    within = identified & ((t4["estimate"] - t4["truth"]).abs() <= 0.15 * t4["truth"].abs())
    table = pd.DataFrame({"identified": identified, "within 15%": within}).groupby(t4["derivative"]).sum()
    print("\n" + table[table["identified"] > 0].T.to_string())


#: SIMEX (Cook & Stefanski 1994): added-noise multiples lambda, draws per lambda
SIMEX_LAMBDAS = (0.5, 1.0, 1.5, 2.0)
SIMEX_DRAWS = 5
#: the refits of :func:`input_error_refits`, each a column of the FLM rows
INPUT_ERROR_VARIANTS = ("true_inputs", "true_target", "true_both", "simex_smoother", "simex_oracle")


def input_error_refits(result, truth: pd.DataFrame, aircraft, seed: int) -> pd.DataFrame:
    """Is the low bias of the FLM's set-point derivatives an errors-in-variables attenuation?

    Every FLM is refitted on its own training rows with its structure (MF peaks) kept and its
    consequents by least squares (Eq. 5, the ensemble's refit), and Table 4 taken again:
    ``true_inputs``: the inputs that have a smoother uncertainty (a ``<name>_std`` state column:
    alpha, beta, phi, p, q, r) replaced by the truth at the training times, the processed
    coefficient kept; ``true_target``: the true coefficient, the processed inputs kept;
    ``true_both``: both. ``simex_*``: SIMEX on the processed rows, Gaussian noise of variance
    ``lambda sigma^2`` added to those inputs (:data:`SIMEX_LAMBDAS`, :data:`SIMEX_DRAWS` each),
    the mean estimate per lambda fitted by a quadratic in lambda (lambda = 0 the estimate) and
    extrapolated to lambda = -1; sigma the smoother's ``<name>_std`` at each row
    (``simex_smoother``), or the RMS of the input's actual error over the training rows
    (``simex_oracle``: the truth sizes it; no record could). Returns the FLM rows ``derivative``,
    ``condition``, ``model`` and a column per :data:`INPUT_ERROR_VARIANTS`.
    """
    import copy

    import torch

    from neurofuzzy.analysis.derivatives import reference_lengths, set_point_table
    from neurofuzzy.least_squares import fit_least_squares
    from neurofuzzy.pipeline.stages import consequent_ridge
    from neurofuzzy.trainer.runner import build_dataset

    state, processed = result.compat.state, result.coefficients.processed
    flm_rows = result.analysis.table4[result.analysis.table4["model"] == "FLM"]
    names, lengths = flm_rows["derivative"].unique().tolist(), reference_lengths(aircraft)

    def at(t: np.ndarray, table: pd.DataFrame, column: str) -> torch.Tensor:
        return torch.as_tensor(np.interp(t, table["t"], table[column]))

    fits = {}
    for coefficient, ensemble in result.models.ensembles["FLM"].items():
        run_config = result.models.runs["FLM"][coefficient].config
        dataset = build_dataset(run_config, processed)  # the rows the FLM and its ensemble were fitted on
        x, y = dataset.train_tensors()  # (N, k), (N,)
        t = dataset.time[dataset.train_index].numpy()
        x_true, sigma = x.clone(), torch.zeros_like(x)
        for j, name in enumerate(dataset.inputs):
            if f"{name}_std" in state.columns:
                x_true[:, j], sigma[:, j] = at(t, truth, name), at(t, state, f"{name}_std")
        fits[coefficient] = {"x": x, "y": y, "x_true": x_true, "y_true": at(t, truth, coefficient), "sigma": sigma,
                             "oracle": torch.sqrt(torch.mean((x - x_true) ** 2, dim=0)).expand_as(x),  # (N, k)
                             "central": ensemble.central,
                             "ridge": consequent_ridge(result.models.runs["FLM"][coefficient])}

    def refitted(x_key="x", y_key="y", noise=None, lam=0.0, generator=None) -> np.ndarray:
        """The FLM rows' estimates (B,) of every FLM refitted on these rows."""
        models = {}
        for coefficient, f in fits.items():
            x = f[x_key]
            if noise is not None:
                x = x + math.sqrt(lam) * f[noise] * torch.randn(x.shape, generator=generator, dtype=x.dtype)
            model = models[coefficient] = copy.deepcopy(f["central"])
            fit_least_squares(getattr(model, "module", model), x, f[y_key], ridge=f["ridge"])
        table = set_point_table({"FLM": models}, result.analysis.set_points, names, aircraft=lengths)
        return table["estimate"].to_numpy()

    out = flm_rows[["derivative", "condition", "model"]].reset_index(drop=True)
    out["true_inputs"], out["true_target"] = refitted("x_true"), refitted(y_key="y_true")
    out["true_both"] = refitted("x_true", "y_true")
    generator = torch.Generator().manual_seed(seed)
    lambdas = np.array((0.0,) + SIMEX_LAMBDAS)
    for noise, column in (("sigma", "simex_smoother"), ("oracle", "simex_oracle")):
        means = [np.mean([refitted(noise=noise, lam=lam, generator=generator) for _ in range(SIMEX_DRAWS)], axis=0)
                 for lam in SIMEX_LAMBDAS]
        a, b, c = np.polyfit(lambdas, np.vstack([flm_rows["estimate"].to_numpy(), *means]), 2)  # a lam^2 + b lam + c
        out[column] = a - b + c  # at lambda = -1
    return out


def _score_input_errors(t4: pd.DataFrame) -> dict:
    """Of the FLM's identified set points (truth known), how many each refit puts within 15 %,
    and how many a SIMEX verdict (corrected value within 15 % of the estimate) keeps and of them
    within 15 %."""
    known = np.isfinite(t4["truth"]) & (t4["truth"] != 0)
    flm = t4[(t4["model"] == "FLM") & known & t4["identifiable"].astype(bool)]
    within = {c: (flm[c] - flm["truth"]).abs() <= 0.15 * flm["truth"].abs()
              for c in ("estimate",) + INPUT_ERROR_VARIANTS}
    row = {"FLM identified": len(flm), **{f"FLM identified within 15% ({c})": int(w.sum()) for c, w in within.items()}}
    for c in ("simex_smoother", "simex_oracle"):
        kept = (flm[c] - flm["estimate"]).abs() <= 0.15 * flm["estimate"].abs()
        row[f"kept by {c} verdict"] = int(kept.sum())
        row[f"kept by {c} verdict, within 15%"] = int((kept & within["estimate"]).sum())
    return row


def record_flight(seed: int, folder: Path, options: dict | None = None, *, derivatives: bool = True):
    """Fly flight ``seed`` of the family and write it as a recorded file in a neutral layout,
    ``folder/fdr.csv`` with ``folder/mapping.yaml``. Returns ``(flight, aircraft, truth, config)``:
    ``config`` reads the file through the mapping, with the compat ``options`` beside the
    defaults. Without ``derivatives`` the wind tunnel along the path is not run (no Table 4)."""
    from neurofuzzy.errors import NeurofuzzyWarning
    from neurofuzzy.flight.aircraft import load_aircraft
    from neurofuzzy.flight.compat import CompatOptions
    from neurofuzzy.pipeline import PipelineConfig
    from neurofuzzy.pipeline.config import RecordConfig
    from neurofuzzy.simulation.family import natural_flight
    from neurofuzzy.simulation.simulate import simulate

    flight = natural_flight(seed)
    scenario = flight.scenario
    if not derivatives:
        scenario = dataclasses.replace(scenario, derivatives=dataclasses.replace(scenario.derivatives, enabled=False))
    aircraft = load_aircraft(scenario.aircraft_path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NeurofuzzyWarning)
        fdr, truth = simulate(scenario)
        table, mapping = _neutral(fdr, truth, aircraft)
    folder.mkdir(parents=True, exist_ok=True)
    table.to_csv(folder / "fdr.csv", index=False, na_rep="")
    (folder / "mapping.yaml").write_text(yaml.safe_dump(mapping, sort_keys=False))
    config = PipelineConfig(record=RecordConfig(mapping=str(folder / "mapping.yaml"), aircraft=str(scenario.aircraft_path)),
                            compat=CompatOptions(**(options or {})))
    return flight, aircraft, truth, config


def process_recorded(folder: Path, config):
    """``read``, ``compat`` and ``coefficients`` stages of ``analyse`` on ``folder/fdr.csv``."""
    from neurofuzzy.pipeline.stages import coefficients_stage, compat_stage, read_stage

    read = read_stage(folder / "fdr.csv", config.record)
    compat = compat_stage(read, config.compat)
    return read, compat, coefficients_stage(read, compat, config.coefficients)


def _measure(seed: int, stages: str, options: dict, keep: Path, verdicts: Path | None = None,
             input_errors: bool = False, reconstruction: tuple[str, ...] = (), grid: str = "flown") -> dict:
    import torch

    torch.set_num_threads(1)
    from neurofuzzy.errors import NeurofuzzyWarning
    from neurofuzzy.flight.coefficients import coefficient_r2
    from neurofuzzy.pipeline import Truth, analyse
    from neurofuzzy.pipeline.stages import sensitivity_stage
    from neurofuzzy.simulation.recorder import RecorderConfig
    from neurofuzzy.simulation.wind_tunnel import true_derivatives

    folder = keep / f"natural-{seed}"
    # with the compat stages only, no Table 4: the wind tunnel along the path is not needed
    flight, aircraft, truth, config = record_flight(seed, folder, options, derivatives=stages == "all")
    config = dataclasses.replace(config, analysis=dataclasses.replace(
        config.analysis, set_points=dataclasses.replace(config.analysis.set_points, grid=grid)))
    scenario = flight.scenario
    row = {k: flight.story[k] for k in ("seed", "aircraft", "story", "turbulence")}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NeurofuzzyWarning)
        started = time.perf_counter()
        if stages == "all":
            result = analyse(folder / "fdr.csv", config, run_dir=folder / "run", truth=Truth(
                path_derivatives=truth.attrs["derivatives"],
                set_point_derivatives=lambda c: true_derivatives(c, aircraft=aircraft)))
            read, compat, coefficients = result.record, result.compat, result.coefficients
        else:
            read, compat, coefficients = process_recorded(folder, config)
        row["seconds"] = time.perf_counter() - started
    state, td = compat.state, truth.attrs["touchdown_time"]
    airborne = state[(state["t"] > state["t"].iloc[0] + 5.0) & (state["t"] < td)]
    for column, scale, unit in (("W_x", KT, "kt"), ("W_y", KT, "kt"), ("W_z", KT, "kt"), ("beta", DEG, "deg"),
                                ("p", DEG, "deg/s"), ("q", DEG, "deg/s"), ("r", DEG, "deg/s")):
        row[f"{column} {unit}"] = _rms(airborne, truth, column, scale)
    biases = RecorderConfig.from_dict(scenario.recorder).biases_si()
    mid = airborne.iloc[len(airborne) // 2]
    for column, channel, scale, unit in (("b_ax", "a_x", G, "g"), ("b_ay", "a_y", G, "g"), ("b_aN", "a_N", G, "g"),
                                         ("b_alpha", "alpha", DEG, "deg"), ("b_psi", "psi", DEG, "deg")):
        row[f"d {column} {unit}"] = abs(mid[column] - biases[channel]) / scale
    rates = coefficient_r2(airborne.assign(airborne=True), truth, columns=ANGULAR_ACCELERATIONS)
    reference = _spline_reference(read.record, airborne["t"].to_numpy(), truth)
    for c in ANGULAR_ACCELERATIONS:
        row[f"R2 {c}"], row[f"R2 {c} spline"] = rates[c], reference[c]
    processed = coefficients.processed
    scores = coefficient_r2(processed[processed["t"] > processed["t"].iloc[0] + 5.0], truth)
    row.update({f"R2 {c}": scores[c] for c in COEFFICIENTS})
    if stages == "all":
        table3 = result.models.table3
        row.update({f"R2val {r.coefficient} {r.model}": float(r.r2_val) for r in table3.itertuples()})
        row["models R2val>=0.95"] = int((table3["r2_val"] >= 0.95).sum())
        row["models"] = len(table3)
        t4 = result.analysis.identifiability  # Table 4 (with the truth) and the verdicts
        if input_errors:
            for column in ("alpha", "beta", "p", "q", "r"):  # the smoother's 1-sigma against its actual error
                error = airborne[column] - np.interp(airborne["t"], truth["t"], truth[column])
                row[f"{column}_std / RMS error"] = float(np.sqrt(np.mean(airborne[f"{column}_std"] ** 2)
                                                                 / np.mean(error ** 2)))
            with warnings.catch_warnings():  # the refits repeat analyse's envelope warnings
                warnings.simplefilter("ignore", NeurofuzzyWarning)
                refits = input_error_refits(result, truth, aircraft, seed)
            t4 = t4.merge(refits, on=["derivative", "condition", "model"], how="left", validate="one_to_one")
            row.update(_score_input_errors(t4))
        if reconstruction:  # the refits on each reconstruction variant, for --rescore to choose from
            started = time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", NeurofuzzyWarning)
                sensitivity = sensitivity_stage(result.record, result.compat, result.coefficients, result.models,
                                                result.analysis, config, variants=reconstruction)
            row["sensitivity seconds"] = time.perf_counter() - started
            keys = ["derivative", "condition", "model"]
            t4 = t4.merge(sensitivity.table[keys + ["refit", *reconstruction]], on=keys, how="left",
                          validate="one_to_one")
        if verdicts is not None:
            t4.to_csv(Path(verdicts) / f"{seed}.csv", index=False)
        row.update(_score_verdicts(t4))
    return row


_HIGHER_IS_BETTER = ("R2",)


def summary(rows: pd.DataFrame) -> pd.DataFrame:
    """Median and the value 90 % of the flights meet, per measure."""
    out = []
    for column in rows.columns:
        if column in ("seed", "aircraft", "story", "turbulence", "error") or not np.issubdtype(rows[column].dtype, np.number):
            continue
        values = rows[column].to_numpy(dtype=float)
        higher = column.startswith(_HIGHER_IS_BETTER)
        out.append({"measure": column, "median": float(np.nanmedian(values)),
                    "90% of flights": float(np.nanpercentile(values, 10.0 if higher else 90.0)),
                    "worst": float(np.nanmin(values) if higher else np.nanmax(values))})
    return pd.DataFrame(out)


def _print_input_errors(total: pd.Series) -> None:
    """The totals of :func:`_score_input_errors` over the flights, where they were measured."""
    if "FLM identified" not in total:
        return
    n = int(total["FLM identified"])
    print(f"\nFLM identified set points (truth known): {n}; within 15 % of the truth")
    for c in ("estimate",) + INPUT_ERROR_VARIANTS:
        k = int(total[f"FLM identified within 15% ({c})"])
        print(f"  {c:15s} {k:4d} ({k / max(n, 1):.0%})")
    for c in ("simex_smoother", "simex_oracle"):
        kept, good = int(total[f"kept by {c} verdict"]), int(total[f"kept by {c} verdict, within 15%"])
        print(f"  a {c} verdict keeps {kept} / {n}, of them within 15 %: {good}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=None, help="flights of the family (default BENCH_SEEDS)")
    parser.add_argument("--tuning", action="store_true", help="the tuning seeds (TUNING_SEEDS) instead")
    parser.add_argument("--set-points", choices=("flown", "paper"), default="flown",
                        help="the grid of the Table-4 set points (analysis.set_points.grid; default flown)")
    parser.add_argument("--stages", choices=("compat", "all"), default="all")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--set", nargs="*", default=[], metavar="OPTION=VALUE", help="CompatOptions for every flight")
    parser.add_argument("--keep", type=Path, default=None, help="keep the FDR files and run folders here")
    parser.add_argument("--csv", type=Path, default=None, help="write the per-flight rows here")
    parser.add_argument("--verdicts", type=Path, default=None,
                        help="write each flight's Table-4 verdicts with the truth here (<seed>.csv)")
    parser.add_argument("--rescore", type=Path, default=None, metavar="FOLDER",
                        help="no flights: score the verdicts saved in FOLDER under --identifiability")
    parser.add_argument("--input-errors", action="store_true",
                        help="with --stages all: the FLM refits on true inputs/targets and SIMEX (input_error_refits)")
    parser.add_argument("--identifiability", nargs="*", default=[], metavar="KEY=VALUE",
                        help="IdentifiabilityConfig for --rescore (default the code's)")
    parser.add_argument("--reprocess", action="store_true",
                        help="with --rescore: fly and process each flight again (no models) for the local-slope "
                             "check of verdicts saved without it (local_slopes)")
    parser.add_argument("--by-derivative", action="store_true", help="with --rescore: the totals per derivative")
    parser.add_argument("--reconstruction", nargs="*", default=None, metavar="VARIANT",
                        help="with --stages all: save the refits on these reconstruction variants; with --rescore: "
                             "the variants of the reconstruction-sensitivity check (default the config's; "
                             "--reconstruction alone: no check)")
    args = parser.parse_args(argv)
    if args.rescore is not None:
        from neurofuzzy.analysis.ensemble import IdentifiabilityConfig

        config = IdentifiabilityConfig(**{k: float(v) for k, v in (item.split("=", 1) for item in args.identifiability)})
        tables = [] if args.by_derivative else None
        scores = rescore(args.rescore, config, None if args.reconstruction is None else tuple(args.reconstruction),
                         reprocess=args.reprocess, by_derivative=tables)
        print(scores.to_string(index=False))
        total = scores.sum()
        print(f"\n{config}, variants {config.reconstruction_variants if args.reconstruction is None else args.reconstruction}\nidentified {total['identified']}, of them outside 15 %: {total['identified >15%']} "
              f"({total['identified >15%'] / max(total['identified'], 1):.0%}); targeted identified "
              f"{total['targeted identified']} / {total['targeted']} ({total['targeted flown']} at flown conditions)")
        _print_input_errors(total)
        if tables is not None:
            _print_by_derivative(tables)
        return 0
    if args.input_errors and args.stages != "all":
        parser.error("--input-errors needs --stages all (the models)")
    if args.verdicts is not None:
        args.verdicts.mkdir(parents=True, exist_ok=True)
    seeds = args.seeds or (TUNING_SEEDS if args.tuning else BENCH_SEEDS)
    options = {k: _parse_value(v) for k, v in (item.split("=", 1) for item in args.set)}
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    started = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        rows = pd.DataFrame(list(pool.map(_flight, seeds, [args.stages] * len(seeds), [options] * len(seeds),
                                          [args.keep] * len(seeds), [args.verdicts] * len(seeds),
                                          [args.input_errors] * len(seeds),
                                          [tuple(args.reconstruction or ())] * len(seeds),
                                          [args.set_points] * len(seeds))))
    if args.csv is not None:
        rows.to_csv(args.csv, index=False)
    with pd.option_context("display.width", 250, "display.max_columns", 60, "display.float_format", "{:.3g}".format):
        print(rows.to_string(index=False))
        print()
        print(summary(rows).to_string(index=False))
    _print_input_errors(rows.sum(numeric_only=True))
    print(f"\n{len(seeds)} flights, {args.workers} workers, {time.perf_counter() - started:.0f} s wall")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
