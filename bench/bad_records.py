"""Trials of bad recordings (issue 12, the recorded-data side): each mutant of a valid record, what
the processing made of it without the checks ("before": the filter and the coefficients run on it,
``quality=QualityReport()``, no plausibility check) and with them ("after": check_plausibility +
enforce_plausibility, then reconstruct and extract_coefficients with their default screening).

Records: the crosswind scenario (simulated here, seed 2, 163 s) and the A330 climb
(``../shared/data/a330-climb``). Wind errors are RMS against the simulator's truth over the
airborne rows after a 5-s start-up [kt]; R^2 of the coefficients against the truth: before, on the
``airborne`` rows (what the models were fitted on), after, on the ``model_row`` rows. Prints a
markdown table (bench/README.md holds one run).

    .venv/bin/python bench/bad_records.py        # about 5 minutes on a shared 2-core machine
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))  # the mutants of the test suite

import _mutants_record as mutants  # noqa: E402

from neurofuzzy.errors import DataWarning, NeurofuzzyWarning  # noqa: E402
from neurofuzzy.flight.coefficients import coefficient_r2, extract_coefficients  # noqa: E402
from neurofuzzy.flight.compat import reconstruct  # noqa: E402
from neurofuzzy.flight.fdr import Channel, read_fdr  # noqa: E402
from neurofuzzy.flight.plausibility import check_plausibility, enforce_plausibility  # noqa: E402
from neurofuzzy.flight.quality import QualityReport  # noqa: E402
from neurofuzzy.flight.units import FOOT, KNOT  # noqa: E402

COEFFICIENTS = ("Cx", "CN", "Cm")


def _rms_kt(state, truth, column):
    rows = (state["t"] > state["t"].iloc[0] + 5.0) & (state["t"] < truth.attrs["touchdown_time"])
    reference = np.interp(state["t"][rows], truth["t"], truth[column])
    return float(np.sqrt(np.mean((state[column][rows] - reference) ** 2)) / KNOT)


def _run(record, truth, quality, rows_column, aircraft=None):
    """Filter + coefficients: a short summary string and the state table."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", NeurofuzzyWarning)
        state = reconstruct(record, aircraft, quality=quality)
        processed = extract_coefficients(state, record, aircraft, quality=quality)
    data = [w for w in caught if issubclass(w.category, DataWarning) and "flagged" in str(w.message)]
    parts = []
    if truth is not None:
        parts.append(f"W_x {_rms_kt(state, truth, 'W_x'):.2f}, W_z {_rms_kt(state, truth, 'W_z'):.2f} kt")
        use = processed[processed["t"] > processed["t"].iloc[0] + 5.0]
        use = use.assign(airborne=use[rows_column])
        if use["airborne"].any():
            r2 = coefficient_r2(use, truth)
            parts.append("R^2 " + ", ".join(f"{c} {r2[c]:.2f}" for c in COEFFICIENTS))
        else:
            parts.append("no model rows")
    else:
        parts.append(f"wind speed median {state['wind_speed'].median() / KNOT:.0f} kt")
    n_model, n_air = int(processed["model_row"].sum()), int(processed["airborne"].sum())
    if rows_column == "model_row":
        parts.append(f"model rows {n_model}/{n_air}")
    else:
        big = int((processed["airborne"] & (processed["CN"].abs() > 3.0)).sum())
        if big:
            parts.append(f"{big} airborne row(s) with |CN| > 3 (max {processed['CN'].max():.2f})")
    if data:
        parts.append("DataWarning: " + str(data[0].message)[:90] + "...")
    elif rows_column == "airborne":
        parts.append("no warning")
    return "; ".join(parts), state


def _after(record, truth, aircraft=None):
    """check_plausibility + enforce_plausibility, then the screened processing."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", DataWarning)
            enforce_plausibility(check_plausibility(record, aircraft))
    except ValueError as exc:
        return f"ValueError: {str(exc)[:230]}..."
    except DataWarning as warning:
        return f"DataWarning: {str(warning)[:200]}..."
    try:
        return _run(record, truth, None, "model_row", aircraft)[0]
    except ValueError as exc:
        return f"{type(exc).__name__}: {str(exc)[:200]}..."


def _before(record, truth, aircraft=None):
    try:
        return _run(record, truth, QualityReport(), "airborne", aircraft)[0]
    except (ValueError, FloatingPointError) as exc:
        return f"{type(exc).__name__}: {str(exc)[:120]}..."


def main() -> int:
    from neurofuzzy.simulation.simulate import simulate

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fdr, truth = simulate("crosswind_landing")

    def read(table, mapping=None):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DataWarning)
            return read_fdr(table, mapping)

    cases = [
        ("crosswind scenario, valid", read(fdr), truth),
        ("CAS in m/s, mapping says kt", read(mutants.cas_in_mps(fdr)), truth),
        ("theta in rad, mapping says deg", read(mutants.rad_for_deg(fdr, "theta_deg")), truth),
        ("alpha in rad, mapping says deg", read(mutants.rad_for_deg(fdr, "alpha_deg")), truth),
        ("hdot in m/s, mapping says ft/min", read(mutants.scaled(fdr, "hdot_fpm", FOOT / 60.0)), truth),
        ("h_radio in m, mapping says ft", read(mutants.scaled(fdr, "h_radio_ft", FOOT)), truth),
        ("phi in rad, mapping says deg (straight approach)", read(mutants.rad_for_deg(fdr, "phi_deg")), truth),
        ("a_N spike, 3 samples of 5 g at t = 80 s", read(mutants.spike(fdr, "a_N_g", 80.0, 5.0)), truth),
        ("a_N stuck at 1.000 g, last 100 s", read(mutants.stuck_tail(fdr, "a_N_g", 100.0, 1.0)), truth),
        ("elevator frozen, whole record", read(mutants.freeze(fdr, "de_deg")), truth),
    ]
    diverging = read(fdr)
    ch = diverging["V_a"]
    values = ch.values.copy()
    values[60:64] = 1e200  # four absurd airspeeds in a row (past the 1-Hz Hampel window and the gate)
    diverging.channels["V_a"] = Channel("V_a", ch.t, values, ch.unit, ch.rate_hz, ch.source)
    cases.append(("V_a: four samples of 1e200 m/s in a row", diverging, truth))
    a330 = mutants.a330_table() if mutants.A330_CSV.is_file() else None
    if a330 is not None:
        cases += [
            ("A330 climb, valid", read(a330, "a330"), None),
            ("A330 IAS mapped as m/s", read(a330, mutants.mapping_with_unit("a330", "V_a", "m/s")), None),
            ("A330 roll in rad, mapping says deg", read(mutants.rad_for_deg(a330, "ROLL"), "a330"), None),
        ]
    rows = []
    for label, record, reference in cases:
        aircraft = "a330" if label.startswith("A330") else None
        print(f"... {label}", file=sys.stderr, flush=True)
        rows.append({"case": label, "before": _before(record, reference, aircraft),
                     "after": _after(record, reference, aircraft)})
    print("| case | before (no checks) | after |")
    print("|---|---|---|")
    for row in rows:
        print(f"| {row['case']} | {row['before'].replace('|', '/')} | {row['after'].replace('|', '/')} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
