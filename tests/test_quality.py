"""Spikes and stuck stretches (issue 12): found on mutants, none on valid records, left out of the
filter and of the model rows; a diverging filter is a ValueError naming what diverged."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from neurofuzzy.errors import DataWarning, FilterDivergenceError, NeurofuzzyWarning
from neurofuzzy.flight.coefficients import extract_coefficients
from neurofuzzy.flight.compat import reconstruct
from neurofuzzy.flight.fdr import Channel, FDRRecord, read_fdr
from neurofuzzy.flight.quality import QualityFlag, QualityOptions, QualityReport, screen_record
from neurofuzzy.flight.units import G0, KNOT, RAD_PER_DEG

import _mutants_record as mutants
from conftest import A330_CLIMB


def _read(table, mapping=None):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataWarning)
        return read_fdr(table, mapping)


def _quiet(function, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NeurofuzzyWarning)
        return function(*args, **kwargs)


@pytest.fixture(scope="module")
def short_final():
    from neurofuzzy.simulation.simulate import simulate

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate("short_final")


@pytest.fixture(scope="module")
def valid(short_final):
    """The valid record's state and processed table (default screening: nothing flagged)."""
    record = _read(short_final[0])
    state = _quiet(reconstruct, record)
    return record, state, _quiet(extract_coefficients, state, record)


def _w_z_rms_kt(state, truth):
    """W_z error [kt RMS] against the truth, airborne after a 3-s start-up."""
    rows = (state["t"] > state["t"].iloc[0] + 3.0) & (state["t"] < truth.attrs["touchdown_time"])
    reference = np.interp(state["t"][rows], truth["t"], truth["W_z"])
    return float(np.sqrt(np.mean((state["W_z"][rows] - reference) ** 2)) / KNOT)


# --- valid records: no false alarm ---------------------------------------------------------


def test_valid_simulated_record_has_no_flag(valid):
    record, state, processed = valid
    assert screen_record(record).flags == ()
    assert state.attrs["quality"] == []
    assert processed["quality_ok"].all()
    np.testing.assert_array_equal(processed["model_row"], processed["airborne"])


def test_valid_a330_record_has_no_flag():
    if not (A330_CLIMB / "a330_climb_fdr.csv").is_file():
        pytest.skip("A330 sample not found")
    assert screen_record(_read(mutants.a330_table(), "a330")).flags == ()


def test_synthetic_records_of_the_compat_tests_have_no_flag():
    from test_compat import _flight, _record

    for turns, seed in ((False, 3), (True, 4)):
        assert screen_record(_record(_flight(120.0, turns=turns, cy_beta=-1.19, seed=seed))).flags == ()


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["crosswind_landing", "calm_landing", "microburst_approach"])
def test_valid_scenarios_have_no_flag(scenario):
    from neurofuzzy.simulation.simulate import simulate

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fdr, _ = simulate(scenario)
    assert screen_record(_read(fdr)).flags == ()


# --- spikes --------------------------------------------------------------------------------


def test_normal_acceleration_spike_is_found(short_final):
    table = mutants.spike(short_final[0], "a_N_g", 15.0, 5.0, samples=3)
    record = _read(table)
    report = screen_record(record)
    assert len(report.flags) == 1
    flag = report.flags[0]
    spiked = record["a_N"].t[record["a_N"].values > 4.0 * G0]
    assert (flag.channel, flag.kind, flag.unit) == ("a_N", "spike", "m/s^2")
    assert (flag.t_start, flag.t_end) == (spiked[0], spiked[-1])
    assert flag.evidence["samples"] == 3 and flag.evidence["value"] == pytest.approx(5.0 * G0)
    assert flag.evidence["median"] == pytest.approx(G0, abs=0.2 * G0)
    assert flag.evidence["deviation_sigma"] > 8.0
    assert "a_N: spike of 3 sample(s)" in flag.describe()


def test_spike_is_left_out_of_the_filter_and_the_model_rows(short_final, valid):
    """Known answer: with the spike left out, the wind is that of the valid record; without the
    screening the 3 samples move W_z by several knots over the whole record."""
    fdr, truth = short_final
    record = _read(mutants.spike(fdr, "a_N_g", 15.0, 5.0, samples=3))
    with pytest.warns(DataWarning, match="a_N: spike of 3 sample"):
        state = reconstruct(record)
    unscreened = _quiet(reconstruct, record, quality=QualityReport())
    valid_error = _w_z_rms_kt(valid[1], truth)
    assert _w_z_rms_kt(state, truth) == pytest.approx(valid_error, abs=0.1)
    assert _w_z_rms_kt(unscreened, truth) > valid_error + 3.0
    assert [q["channel"] for q in state.attrs["quality"]] == ["a_N"]

    with pytest.warns(DataWarning) as caught:
        processed = extract_coefficients(state, record)
    assert any("touch samples flagged as spikes or stuck (a_N)" in str(w.message) for w in caught)
    flagged = ~processed["quality_ok"]
    spike = state.attrs["quality"][0]
    # the rows within one a_N sample period (0.125 s) of the spike, and only those
    near = (processed["t"] >= spike["t_start"] - 0.125) & (processed["t"] <= spike["t_end"] + 0.125)
    np.testing.assert_array_equal(flagged, near)
    assert processed.loc[flagged, "airborne"].all() and not processed.loc[flagged, "model_row"].any()
    assert processed.loc[flagged, "CN"].max() > 4.0  # the spike's rows keep their values
    assert processed.loc[processed["model_row"], "CN"].max() < 2.0  # no such value in the model rows
    np.testing.assert_array_equal(processed["model_row"], processed["airborne"] & processed["quality_ok"])


def test_theta_spike_is_screened_before_the_filter_gates_it():
    from test_compat import DEG, _flight, _record

    record = _record(_flight(60.0, turns=True, cy_beta=-1.19, seed=4))
    ch = record["theta"]
    values = ch.values.copy()
    values[len(values) // 2] += 5.0 * DEG  # 20 deg/s and back: no transport pitches so
    record.channels["theta"] = Channel("theta", ch.t, values, ch.unit, ch.rate_hz, ch.source)
    state = _quiet(reconstruct, record)
    assert [(q["channel"], q["kind"], q["t_start"]) for q in state.attrs["quality"]] == \
        [("theta", "spike", ch.t[len(values) // 2])]
    assert state.attrs["outliers"] == []  # nothing left for the innovation gate


def test_a_step_and_a_ramp_are_not_spikes():
    t = np.arange(0.0, 60.0, 0.125)
    step = np.where(t < 30.0, G0, 1.3 * G0) + 0.01 * np.sin(7.0 * t)
    ramp = G0 + 0.05 * G0 * t
    for values in (step, ramp):
        record = FDRRecord({"a_N": Channel("a_N", t, values, "m/s^2", 8.0, "test")})
        assert screen_record(record).flags == ()


def test_a_spike_below_the_minimum_deviation_passes():
    t = np.arange(0.0, 30.0, 0.125)
    values = np.full(t.shape, G0) + 0.001 * np.sin(3.0 * t)
    values[100] += 0.4 * G0  # 400 sigma, but 0.4 g: a jolt an aircraft can take
    record = FDRRecord({"a_N": Channel("a_N", t, values, "m/s^2", 8.0, "test")})
    assert screen_record(record).flags == ()
    options = QualityOptions(spike_min_deviation={"a_N": 0.3 * G0})
    assert [f.t_start for f in screen_record(record, options=options).flags] == [t[100]]


def test_touchdown_impact_is_not_a_spike():
    t = np.arange(0.0, 30.0, 0.125)
    values = G0 + 0.02 * G0 * np.random.default_rng(0).standard_normal(len(t))
    values[160] = 1.8 * G0  # the impact at the first wow sample
    wow_t = np.arange(0.0, 30.0, 0.25)
    wow = (wow_t >= 20.0).astype(float)
    record = FDRRecord({"a_N": Channel("a_N", t, values, "m/s^2", 8.0, "test"),
                        "wow": Channel("wow", wow_t, wow, "-", 4.0, "test")})
    assert screen_record(record).flags == ()
    del record.channels["wow"]
    assert [f.channel for f in screen_record(record).flags] == ["a_N"]


# --- stuck stretches -----------------------------------------------------------------------


def test_normal_acceleration_stuck_at_one_g(short_final):
    record = _read(mutants.stuck_tail(short_final[0], "a_N_g", 15.0, 1.0))
    (flag,) = screen_record(record).flags
    assert (flag.channel, flag.kind) == ("a_N", "stuck")
    assert flag.evidence["value"] == pytest.approx(G0)
    assert flag.evidence["duration_s"] == pytest.approx(15.0, abs=0.2)
    assert flag.evidence["normal_run_s"] < 0.5  # an 8-Hz accelerometer in turbulence
    assert flag.t_end == record["a_N"].t[-1]


def test_stuck_elevator_over_the_whole_record(short_final):
    record = _read(mutants.freeze(short_final[0], "de_deg"))
    (flag,) = screen_record(record).flags
    assert (flag.channel, flag.kind) == ("de", "stuck")
    assert math.isnan(flag.evidence["normal_run_s"])  # nothing else to compare with
    state = _quiet(reconstruct, record)
    assert state.attrs["moment_relation"] == ("roll", "yaw")  # no pitch relation on a frozen elevator
    processed = _quiet(extract_coefficients, state, record)
    assert not processed["quality_ok"].any() and not processed["model_row"].any()


def test_a_short_stuck_run_is_not_flagged(short_final):
    start = float(short_final[0]["t_s"].iloc[0]) + 10.0
    record = _read(mutants.freeze(short_final[0], "a_N_g", start, start + 5.0))
    assert screen_record(record).flags == ()


def test_stuck_pitch_attitude_on_the_a330():
    if not (A330_CLIMB / "a330_climb_fdr.csv").is_file():
        pytest.skip("A330 sample not found")
    record = _read(mutants.freeze(mutants.a330_table(), "PITCH", 100.0, 200.0), "a330")
    (flag,) = screen_record(record).flags
    assert (flag.channel, flag.kind) == ("theta", "stuck")
    # 100 s, and the neighbours that happen to read the same 0.35-deg step
    assert 100.0 <= flag.evidence["duration_s"] <= 102.0


@pytest.mark.slow
def test_issue_cases_on_the_crosswind_scenario():
    """The issue's cases on its record: the spike's wind error and the rows, a_N stuck for 100 s."""
    from neurofuzzy.flight.coefficients import coefficient_r2
    from neurofuzzy.simulation.simulate import simulate

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fdr, truth = simulate("crosswind_landing")
    record = _read(mutants.spike(fdr, "a_N_g", 80.0, 5.0, samples=3))
    state = _quiet(reconstruct, record)
    assert _w_z_rms_kt(state, truth) < 1.0
    processed = _quiet(extract_coefficients, state, record)
    rows = processed.assign(airborne=processed["model_row"])
    assert coefficient_r2(rows, truth)["CN"] > 0.95
    stuck = _read(mutants.stuck_tail(fdr, "a_N_g", 100.0, 1.0))
    (flag,) = screen_record(stuck).flags
    assert (flag.channel, flag.kind) == ("a_N", "stuck") and flag.evidence["duration_s"] > 99.0


# --- report, cleaning, options -------------------------------------------------------------


def test_cleaned_record_and_rows_touched():
    t = np.arange(0.0, 10.0, 0.5)
    record = FDRRecord({
        "theta": Channel("theta", t, np.zeros(len(t)), "rad", 2.0, "test"),
        "ds": Channel("ds", t[:3], np.zeros(3), "rad", 2.0, "test"),
    })
    report = QualityReport((QualityFlag("theta", 2.0, 3.0, "stuck", {}), QualityFlag("ds", 0.0, 0.5, "stuck", {})))
    cleaned = report.cleaned(record)
    np.testing.assert_array_equal(np.isnan(cleaned["theta"].values), (t >= 2.0) & (t <= 3.0))
    assert "ds" not in cleaned  # 1 sample left: dropped (not mandatory)
    assert np.isfinite(record["theta"].values).all()  # the record itself is unchanged
    rows = np.array([0.9, 1.4, 1.5, 2.2, 3.5, 3.6, 7.0])
    # one sample period (0.5 s at 2 Hz) either side: theta 1.5..3.5 s, ds -0.5..1.0 s
    np.testing.assert_array_equal(report.rows_touched(rows, record), [True, False, True, True, True, False, False])
    assert QualityReport().cleaned(record) is record


def test_bad_arguments():
    with pytest.raises(TypeError, match="FDRRecord"):
        screen_record({"a_N": np.ones(3)})
    with pytest.raises(ValueError, match="spike_threshold"):
        QualityOptions(spike_threshold=0.0)
    with pytest.raises(ValueError, match="stuck_min_runs"):
        QualityOptions(stuck_min_runs=1.5)
    with pytest.raises(ValueError, match="spike_min_deviation"):
        QualityOptions(spike_min_deviation={"a_N": -1.0})
    with pytest.raises(TypeError, match="QualityReport"):
        reconstruct(FDRRecord({}), quality=[])


# --- divergence ----------------------------------------------------------------------------


def test_diverging_filter_is_a_value_error_naming_what_and_when():
    from test_compat import _flight, _record

    record = _record(_flight(40.0, turns=True, cy_beta=-1.19, seed=4))
    ch = record["V_a"]
    values = ch.values.copy()
    values[10:14] = 1e200  # four in a row: past the Hampel window of a 1-Hz channel and the gate
    record.channels["V_a"] = Channel("V_a", ch.t, values, ch.unit, ch.rate_hz, ch.source)
    with pytest.raises(ValueError) as raised, warnings.catch_warnings():
        warnings.simplefilter("ignore", NeurofuzzyWarning)
        reconstruct(record)
    assert isinstance(raised.value, FilterDivergenceError)
    message = str(raised.value)
    # at the step after the fourth sample was accepted
    assert message.startswith(f"Kalman filter diverged at t={ch.t[13]:.1f}")
    assert "non-finite u, v, w" in message
    assert f"channel V_a at t={ch.t[13]:.3f} s, 1e+200 against predicted" in message


def test_minimum_deviations_are_physical():
    from neurofuzzy.flight.quality import SPIKE_MIN_DEVIATION

    assert SPIKE_MIN_DEVIATION["a_N"] == pytest.approx(0.5 * G0)
    assert SPIKE_MIN_DEVIATION["theta"] == pytest.approx(2.5 * RAD_PER_DEG)
