"""Plausibility cross-checks (issue 12): valid records pass, unit mutants are named with their cause."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from neurofuzzy.errors import DataWarning
from neurofuzzy.flight.fdr import read_fdr
from neurofuzzy.flight.plausibility import (
    CHECKS,
    PlausibilityReport,
    check_plausibility,
    enforce_plausibility,
    wind_bound,
)
from neurofuzzy.flight.units import FOOT, KNOT

import _mutants_record as mutants
from conftest import A330_CLIMB


def _read(table, mapping=None):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataWarning)  # gaps, RALT wrap: not what is tested here
        return read_fdr(table, mapping)


@pytest.fixture(scope="module")
def short_final():
    from neurofuzzy.simulation.simulate import simulate

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fdr, _ = simulate("short_final")
    return fdr


@pytest.fixture(scope="module")
def a330():
    if not (A330_CLIMB / "a330_climb_fdr.csv").is_file():
        pytest.skip("A330 sample not found")
    return mutants.a330_table()


def _only(report: PlausibilityReport, severity="certain"):
    assert len(report.findings) == 1, [f.message() for f in report.findings]
    finding = report.findings[0]
    assert finding.severity == severity, finding.message()
    return finding


# --- valid records: no false alarm ---------------------------------------------------------


def test_valid_simulated_record_has_no_finding(short_final):
    report = check_plausibility(_read(short_final))
    assert report.findings == ()
    assert set(report.checks) == set(CHECKS)
    ran = [c for c, outcome in report.checks.items() if outcome == "ok"]
    # the project's own record has everything but a Mach channel
    assert set(ran) == set(CHECKS) - {"mach_vs_airspeed"}
    assert report.statistics["airspeed_vs_flight_path"]["best_unit_misfit_deg"] > \
        1.4 * report.statistics["airspeed_vs_flight_path"]["misfit_deg"]
    assert report.statistics["airspeed_vs_ground_speed"]["fitted_scale"] == pytest.approx(1.0, abs=0.02)
    enforce_plausibility(report)  # neither raises nor warns
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        enforce_plausibility(report)


def test_valid_a330_record_has_no_finding(a330):
    report = check_plausibility(_read(a330, "a330"))
    assert report.findings == ()
    assert report.checks["mach_vs_airspeed"] == "ok"
    assert report.statistics["mach_vs_airspeed"]["mach_over_mach_from_V_a"] == pytest.approx(1.0, abs=0.02)
    assert report.statistics["attitude_vs_flight_path"]["turn_bank_over_phi"] == pytest.approx(1.0, abs=0.1)
    # the radio height wraps at 4096 ft: no sample below 750 m to compare
    assert report.checks["radio_height_vs_glide_path"].startswith("skipped")


def test_synthetic_records_of_the_compat_tests_have_no_finding():
    from test_compat import _flight, _record

    for turns, seed in ((False, 3), (True, 4)):
        report = check_plausibility(_record(_flight(120.0, turns=turns, cy_beta=-1.19, seed=seed)))
        assert report.findings == (), [f.message() for f in report.findings]
        assert report.checks["ground_speed_vs_position"].startswith("skipped")  # no GPS there


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["crosswind_landing", "calm_landing", "microburst_approach"])
def test_valid_scenarios_have_no_finding(scenario):
    from neurofuzzy.simulation.simulate import simulate

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fdr, _ = simulate(scenario)
    report = check_plausibility(_read(fdr))
    assert report.findings == (), [f.message() for f in report.findings]


# --- airspeed and Mach ---------------------------------------------------------------------


def test_cas_in_mps_mapped_as_kt_is_certain(short_final):
    report = check_plausibility(_read(mutants.cas_in_mps(short_final)))
    assert [(f.channel, f.check, f.severity) for f in report.findings] == [
        ("V_a", "airspeed_vs_ground_speed", "certain"), ("V_a", "airspeed_vs_flight_path", "certain")]
    finding, path = report.findings
    assert finding.cause == path.cause == "CAS looks like m/s mapped as kt: x1.944"
    assert finding.evidence["fitted_scale"] == pytest.approx(1.0 / KNOT, rel=0.05)
    # the recorded wind is missed by about the airspeed's error (150 kt CAS - 77 kt)
    assert 60.0 < finding.evidence["misfit_recorded_wind_kt"] < 90.0
    assert finding.evidence["misfit_at_fitted_scale_kt"] < 8.0
    assert path.evidence["flight_path_misfit_deg_scaled"] < 1.0
    assert path.evidence["flight_path_misfit_deg_as_recorded"] > 3.0 * path.evidence["flight_path_misfit_deg_scaled"]
    with pytest.raises(ValueError, match=r"V_a: airspeed_vs_ground_speed \(.*\); likely cause: CAS looks like "
                                         r"m/s mapped as kt: x1\.944"):
        enforce_plausibility(report)


def test_cas_in_mps_without_a_recorded_wind(short_final):
    """No recorded wind: the 40-kt wind the wrong CAS implies is under the bound, but the descent
    along the attitudes' flight path wants twice the airspeed."""
    record = _read(mutants.cas_in_mps(short_final))
    del record.channels["wind_speed"], record.channels["wind_from"]
    report = check_plausibility(record)
    assert [(f.check, f.severity, f.cause) for f in report.findings] == [
        ("airspeed_vs_flight_path", "certain", "CAS looks like m/s mapped as kt: x1.944")]
    assert report.statistics["airspeed_vs_ground_speed"]["median_wind_m_s"] < wind_bound(0.0)


def test_a330_ias_as_mps_without_a_recorded_wind_exceeds_the_wind_bound(a330):
    record = _read(a330, mutants.mapping_with_unit("a330", "V_a", "m/s"))
    del record.channels["wind_speed"], record.channels["wind_from"]
    wind = [f for f in check_plausibility(record).findings if f.check == "airspeed_vs_ground_speed"]
    assert len(wind) == 1 and wind[0].severity == "certain"
    assert wind[0].cause == "CAS looks like kt mapped as m/s: x0.5144"
    assert wind[0].evidence["median_wind_kt"] > 1.5 * wind[0].evidence["wind_bound_kt"]


def test_a330_ias_mapped_as_mps_is_certain_from_wind_and_mach(a330):
    report = check_plausibility(_read(a330, mutants.mapping_with_unit("a330", "V_a", "m/s")))
    assert [(f.channel, f.check, f.severity) for f in report.findings] == [
        ("V_a", "airspeed_vs_ground_speed", "certain"), ("V_a", "mach_vs_airspeed", "certain"),
        ("V_a", "airspeed_vs_flight_path", "certain")]
    wind, mach, path = report.findings
    assert wind.cause == mach.cause == path.cause == "CAS looks like kt mapped as m/s: x0.5144"
    # the numbers: a 258-kt wind, Mach 0.84 from the airspeed against the file's 0.44
    assert 240.0 < wind.evidence["median_wind_kt"] < 280.0
    assert mach.evidence["median_mach_from_V_a"] == pytest.approx(0.84, abs=0.03)
    assert mach.evidence["median_mach_recorded"] == pytest.approx(0.44, abs=0.03)
    with pytest.raises(ValueError) as raised:
        enforce_plausibility(report, source="a330_climb_fdr.csv")
    message = str(raised.value)
    assert message.startswith("a330_climb_fdr.csv: ")
    assert "mach_vs_airspeed" in message and "airspeed_vs_ground_speed" in message


def test_mach_channel_scale_is_blamed_on_mach(a330):
    report = check_plausibility(_read(mutants.scaled(a330, "MACHR", 0.5), "a330"))
    finding = _only(report)
    assert (finding.channel, finding.check) == ("mach", "mach_vs_airspeed")
    assert finding.evidence["ratio"] == pytest.approx(0.5, abs=0.02)


def test_ground_speed_in_mps_mapped_as_kt(short_final):
    report = check_plausibility(_read(mutants.scaled(short_final, "V_G_kt", KNOT)))
    ground = [f for f in report.findings if f.check == "ground_speed_vs_position"]
    assert len(ground) == 1 and ground[0].severity == "certain"
    assert ground[0].cause == "V_G looks like m/s mapped as kt: x1.944"


# --- vertical channels ---------------------------------------------------------------------


@pytest.mark.parametrize("factor, cause", [
    (FOOT / 60.0, "hdot looks like m/s mapped as ft/min: x196.9"),
    (1.0 / 60.0, "hdot looks like ft/s mapped as ft/min: x60"),
    (-1.0, "hdot sign inverted (recorded positive down?)"),
])
def test_vertical_speed_against_altitude_rate(short_final, factor, cause):
    finding = _only(check_plausibility(_read(mutants.scaled(short_final, "hdot_fpm", factor))))
    assert (finding.channel, finding.check, finding.cause) == ("hdot", "hdot_vs_altitude_rate", cause)
    assert finding.evidence["slope_hdot_vs_dh_p_dt"] == pytest.approx(factor, rel=0.1)  # read = factor x true


def test_pressure_altitude_in_m_is_told_apart_by_the_radio_height(short_final):
    finding = _only(check_plausibility(_read(mutants.scaled(short_final, "h_p_ft", FOOT))))
    assert (finding.channel, finding.cause) == ("h_p", "h_p looks like m mapped as ft: x3.281")
    assert finding.evidence["slope_hdot_vs_dh_radio_dt"] == pytest.approx(1.0, abs=0.05)


def test_pressure_altitude_in_m_without_radio_height_is_suspect(a330):
    report = check_plausibility(_read(mutants.scaled(a330, "ALT_STD", FOOT), "a330"))
    vertical = [f for f in report.findings if f.check == "hdot_vs_altitude_rate"]
    assert len(vertical) == 1 and vertical[0].severity == "suspect"
    assert "h_p looks like m mapped as ft: x3.281" in vertical[0].cause
    assert not report.certain
    with pytest.warns(DataWarning, match="hdot_vs_altitude_rate"):
        enforce_plausibility(report)  # warns, does not raise


def test_radio_height_in_m_mapped_as_ft(short_final):
    finding = _only(check_plausibility(_read(mutants.scaled(short_final, "h_radio_ft", FOOT))))
    assert (finding.channel, finding.check) == ("h_radio", "radio_height_vs_glide_path")
    assert finding.cause == "h_radio looks like m mapped as ft: x3.281"
    assert finding.evidence["slope_h_radio_vs_integrated_hdot"] == pytest.approx(FOOT, rel=0.05)


# --- attitudes -----------------------------------------------------------------------------


@pytest.mark.parametrize("column, channel", [("theta_deg", "theta"), ("alpha_deg", "alpha")])
def test_pitch_and_vane_in_rad_mapped_as_deg(short_final, column, channel):
    finding = _only(check_plausibility(_read(mutants.rad_for_deg(short_final, column))))
    assert (finding.channel, finding.check) == (channel, "attitude_vs_flight_path")
    assert finding.cause == f"{channel} looks like rad mapped as deg: x57.3"
    assert finding.evidence["max_abs_deg_as_recorded"] < 0.3
    assert finding.evidence[f"flight_path_misfit_deg_{channel}_x57"] < 1.0


@pytest.mark.parametrize("column, channel", [("PITCH", "theta"), ("ROLL", "phi")])
def test_a330_attitudes_in_rad_mapped_as_deg(a330, column, channel):
    finding = _only(check_plausibility(_read(mutants.rad_for_deg(a330, column), "a330")))
    assert (finding.channel, finding.cause) == (channel, f"{channel} looks like rad mapped as deg: x57.3")


def test_a_straight_flight_does_not_test_the_roll_attitude(short_final):
    report = check_plausibility(_read(mutants.rad_for_deg(short_final, "phi_deg")))
    assert report.findings == ()  # documented limit: no turn, nothing to compare the bank with


# --- API -----------------------------------------------------------------------------------


def test_checks_without_their_channels_are_skipped(short_final):
    record = _read(short_final)
    for name in ("h_p", "h_radio", "lat", "lon"):
        del record.channels[name]
    report = check_plausibility(record)
    assert report.checks["hdot_vs_altitude_rate"] == "skipped: needs hdot and h_p or h_radio"
    assert report.checks["ground_speed_vs_position"] == "skipped: needs V_G, lat, lon"
    assert report.findings == ()


def test_bad_arguments():
    with pytest.raises(TypeError, match="FDRRecord"):
        check_plausibility({"V_a": np.ones(3)})
    with pytest.raises(TypeError, match="PlausibilityReport"):
        enforce_plausibility([])


def test_wind_bound():
    np.testing.assert_allclose(wind_bound([0.0, 1000.0, 5500.0, 10000.0, 12000.0]), [40.0, 40.0, 85.0, 130.0, 130.0])
