"""JSBSim landing simulation: scenario configs, truth table contract, landing quality,
determinism, truth coefficients against the aircraft model, the microburst's F factor."""

import dataclasses
import json
import math

import numpy as np
import pandas as pd
import pytest

from neurofuzzy.analysis.windshear import f_factor, f_factor_average
from neurofuzzy.simulation.simulate import SCENARIO_DIR, fly, landing_summary, load_scenario, simulate
from neurofuzzy.simulation.wind_tunnel import DERIVATIVES, true_coefficients

FT = 0.3048
TRUTH_COLUMNS = [
    "t", "alpha", "beta", "V", "p", "q", "r", "phi", "theta", "psi", "h", "h_b",
    "W_N", "W_E", "W_D", "W_x", "W_y", "W_z", "Cx", "Cy", "CN", "Cl", "Cm", "Cn",
    "mach", "qbar", "de", "da", "dr", "ds", "df", "thrust_1", "thrust_2",
    "N1_1", "N1_2", "N2_1", "N2_2", "wow", "u", "v", "w", "V_N", "V_E", "V_D", "x_N", "y_E",
    "lat", "lon", "h_radio", "a_x", "a_y", "a_N", "alpha_dot", "beta_dot", "p_dot", "q_dot", "r_dot",
    "rho", "T_s", "h_p", "mass",
]


def _landing_ok(truth, half_width=22.5):
    s = landing_summary(truth)
    assert abs(s["y"]) < half_width, s
    assert 0.0 < s["sink_rate"] < 10.0 * FT, s
    assert abs(s["bank"]) < math.radians(8.0), s
    assert abs(s["max_abs_bank_airborne"]) < math.radians(30.0), s
    # no tail strike: the 737 tail touches at about 11 deg of pitch with the main gear down
    assert s["pitch"] < math.radians(9.0), s
    assert s["x"] > 0.0, s  # on the runway, past the threshold
    return s


@pytest.fixture(scope="module")
def short():
    return simulate("short_final")


def test_truth_table_columns_units_and_attrs(short):
    fdr, truth = short
    assert list(truth.columns) == TRUTH_COLUMNS
    assert np.all(np.isfinite(truth.to_numpy()))
    dt = np.diff(truth["t"].to_numpy())
    np.testing.assert_allclose(dt, 1.0 / 120.0, rtol=1e-6)
    airborne = truth[truth["wow"] == 0]
    # SI and radians: ~145 kt is ~75 m/s; angles well below 1 rad; a_N about g; ISA sea level
    assert 65.0 < airborne["V"].median() < 85.0
    assert airborne["alpha"].abs().max() < 0.25 and airborne["theta"].abs().max() < 0.25
    assert 8.0 < airborne["a_N"].median() < 11.5
    assert truth["h"].iloc[0] == pytest.approx(300.0 * FT + 1.24, abs=0.5)
    assert truth["rho"].iloc[-1] == pytest.approx(1.225, rel=0.01)
    assert truth["T_s"].iloc[-1] == pytest.approx(288.15, abs=0.5)
    assert truth["mass"].iloc[0] == pytest.approx(48534.4, rel=1e-4)
    assert truth["df"].iloc[0] == pytest.approx(math.radians(30.0))
    # qbar = rho V^2 / 2
    np.testing.assert_allclose(truth["qbar"], 0.5 * truth["rho"] * truth["V"] ** 2, rtol=1e-6)
    attrs = truth.attrs
    assert attrs["scenario"] == "short_final" and attrs["seed"] == 2
    assert attrs["runway_heading"] == pytest.approx(math.radians(53.0))
    td = attrs["touchdown_time"]
    first = truth["t"][truth["wow"] == 1].iloc[0]
    assert td == first
    assert attrs["aircraft"].endswith("737.yaml")
    d = attrs["derivatives"]
    assert list(d.columns[:6]) == ["t", "V", "alpha", "beta", "mach", "h_b"]
    assert set(DERIVATIVES) <= set(d.columns)
    assert d["t"].max() < td and len(d) >= 10
    # the FDR table from the recorder, in file layout
    assert "t_s" in fdr.columns and fdr.attrs["touchdown_time"] == td


def test_wind_truth_is_consistent(short):
    _, truth = short
    # runway axes: head wind and crosswind from the NED wind
    c, s = math.cos(math.radians(53.0)), math.sin(math.radians(53.0))
    np.testing.assert_allclose(truth["W_x"], -(truth["W_N"] * c + truth["W_E"] * s), atol=1e-9)
    np.testing.assert_allclose(truth["W_y"], -truth["W_N"] * s + truth["W_E"] * c, atol=1e-9)
    # the scenario: wind from the left (crosswind positive) and a head wind on short final
    before = truth[truth["t"] < 10.0]
    assert before["W_y"].mean() > 8.0 and before["W_x"].mean() > 8.0
    # ground velocity = air velocity + wind: |V_ground - W| equals the airspeed (no sideslip error)
    air = np.stack([truth["V_N"] - truth["W_N"], truth["V_E"] - truth["W_E"], truth["V_D"] - truth["W_D"]])
    np.testing.assert_allclose(np.linalg.norm(air, axis=0), truth["V"], rtol=1e-6)


def test_short_final_lands_on_the_runway(short):
    _, truth = short
    _landing_ok(truth)


def test_simulation_is_deterministic_for_a_seed(short):
    fdr, truth = short
    fdr2, truth2 = simulate("short_final")
    pd.testing.assert_frame_equal(truth, truth2)
    pd.testing.assert_frame_equal(fdr, fdr2)
    scenario = dataclasses.replace(load_scenario("short_final"), seed=7,
                                   derivatives=dataclasses.replace(load_scenario("short_final").derivatives, enabled=False))
    other = fly(scenario)
    n = min(len(other), len(truth)) // 2
    assert not np.allclose(other["W_N"].to_numpy()[:n], truth["W_N"].to_numpy()[:n])


def test_truth_coefficients_are_the_aircraft_model_at_the_logged_state():
    # still air: the truth rows (JSBSim's aero forces / qbar S) equal the model evaluated by the
    # wind tunnel at the same logged condition, plus the alpha-dot term the tunnel leaves out
    raw = load_scenario("short_final")
    calm = dataclasses.replace(raw, wind=dataclasses.replace(raw.wind, turbulence=None, gusts=()),
                               derivatives=dataclasses.replace(raw.derivatives, enabled=False))
    truth = fly(calm)
    rows = truth[truth["wow"] == 0].iloc[::400]
    cond = rows[["t", "V", "alpha", "beta", "h_b", "p", "q", "r", "de", "da", "dr", "df"]].assign(altitude=rows["h"])
    model = true_coefficients(cond)
    cbar = 12.31 * FT
    # Cm_adot = -16 per alpha-dot cbar/2V (737.xml)
    cm = model["Cm"] - 16.0 * rows["alpha_dot"] * cbar / (2.0 * rows["V"])
    tol = {"Cx": 2e-4, "Cy": 1e-5, "CN": 2e-5, "Cl": 1e-5, "Cm": 1e-4, "Cn": 1e-5}
    for name, atol in tol.items():
        ref = cm if name == "Cm" else model[name]
        np.testing.assert_allclose(rows[name].to_numpy(), ref.to_numpy(), atol=atol, err_msg=name)


def test_command_writes_the_files(tmp_path, short):
    from neurofuzzy.commands.simulate import write_simulation

    fdr, truth = short
    path = write_simulation(tmp_path / "flight", fdr, truth, load_scenario("short_final"))
    out = path.parent
    assert sorted(p.name for p in out.iterdir()) == ["derivatives.csv", "fdr.csv", "meta.json", "truth.csv"]
    meta = json.loads((out / "meta.json").read_text())
    assert meta["runway_heading_deg"] == pytest.approx(53.0)
    assert meta["touchdown_time_s"] == truth.attrs["touchdown_time"] and meta["seed"] == 2
    assert meta["resolved_scenario"]["name"] == "short_final"
    back = pd.read_csv(out / "truth.csv")
    assert list(back.columns) == TRUTH_COLUMNS and len(back) == len(truth)


# --- scenario configs -----------------------------------------------------------------------

def test_builtin_scenarios_load():
    names = sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))
    assert {"crosswind_landing", "microburst_approach", "calm_landing", "short_final"} <= set(names)
    for name in names:
        s = load_scenario(name)
        assert s.name == name and s.source.endswith(f"{name}.yaml")
    default = load_scenario("crosswind_landing")
    assert default.runway.heading_deg == 53.0
    assert default.wind.turbulence is not None and default.pilot.excitation
    assert default.approach.start_height_ft == 1500.0


@pytest.mark.parametrize(
    "raw, error, match",
    [
        ({"name": "x", "approach": {"start_height": 1500}}, ValueError, r"approach\.start_height"),
        ({"name": "x", "wind": {"turbulence": {"wind_20ft_kt": "strong"}}}, TypeError, r"wind\.turbulence\.wind_20ft_kt"),
        ({"name": "x", "wind": {"schedule": [{"at": 0.0, "from_deg": 10.0}]}}, ValueError, r"wind\.schedule\[0\]"),
        ({"name": "x", "pilot": {"excitation": [{"surface": "flap", "start_height_ft": 500.0}]}}, ValueError, "excitation surface"),
        ({"name": "x", "seed": 1.5}, TypeError, "seed"),
        ({"name": "x", "approach": {"flaps_deg": 15.0}}, ValueError, "flaps_deg"),
        ({"name": "x", "recorder": [1, 2]}, TypeError, "recorder"),
        ({"name": "x", "runway": "053"}, TypeError, "runway"),
        ({"name": "x", "wind": {"gusts": {"start_m": 0.0}}}, TypeError, r"wind\.gusts"),
        ({"approach": {}}, ValueError, "name"),
        ({"name": "x", "source": "elsewhere.yaml"}, ValueError, "source: not a scenario key"),
    ],
)
def test_bad_scenarios_name_the_key(raw, error, match):
    with pytest.raises(error, match=match):
        load_scenario(raw)


def test_unknown_scenario_file_lists_the_builtins():
    with pytest.raises(FileNotFoundError, match="crosswind_landing"):
        load_scenario("no_such_scenario")


def test_scenario_file_errors_name_the_file(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("name: bad\nwind:\n  turbulance: {wind_20ft_kt: 10}\n")
    with pytest.raises(ValueError, match=r"bad\.yaml.*wind\.turbulance"):
        load_scenario(path)


# --- full-length flights ----------------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("name", ["crosswind_landing", "calm_landing", "microburst_approach"])
def test_full_scenarios_land(name):
    fdr, truth = simulate(name)
    _landing_ok(truth)
    assert truth.attrs["touchdown_time"] > 100.0
    assert truth["h"].iloc[0] == pytest.approx(1500.0 * FT + 1.24, abs=0.5)


@pytest.mark.slow
def test_microburst_f_factor_exceeds_the_threshold():
    truth = fly(dataclasses.replace(load_scenario("microburst_approach"),
                                    derivatives=dataclasses.replace(load_scenario("microburst_approach").derivatives,
                                                                    enabled=False)))
    air = truth[truth["wow"] == 0]
    F = f_factor(air["t"], air["W_x"], air["W_z"], air["V"])
    F_bar = f_factor_average(air["t"], F, np.hypot(air["V_N"], air["V_E"]))
    assert np.nanmax(F_bar) > 0.13
    # the calm reference stays far below it
    calm = fly(dataclasses.replace(load_scenario("calm_landing"),
                                   derivatives=dataclasses.replace(load_scenario("calm_landing").derivatives, enabled=False)))
    air = calm[calm["wow"] == 0]
    F = f_factor(air["t"], air["W_x"], air["W_z"], air["V"])
    assert np.nanmax(np.abs(f_factor_average(air["t"], F, np.hypot(air["V_N"], air["V_E"])))) < 0.01


@pytest.mark.slow
def test_default_scenario_follows_table_2_in_shape():
    truth = fly(dataclasses.replace(load_scenario("crosswind_landing"),
                                    derivatives=dataclasses.replace(load_scenario("crosswind_landing").derivatives,
                                                                    enabled=False)))
    td = truth.attrs["touchdown_time"]
    kt = 1852.0 / 3600.0

    def mean_wind(t0, t1):
        rows = truth[(truth["t"] >= td + t0) & (truth["t"] < td + t1)]
        return float(np.hypot(rows["W_N"], rows["W_E"]).mean()) / kt, float(rows["W_y"].mean()) / kt

    speed_60, _ = mean_wind(-62.0, -58.0)
    speed_4, cross_4 = mean_wind(-5.0, -3.0)
    speed_td, cross_td = mean_wind(0.5, 2.0)
    assert speed_60 == pytest.approx(55.0, abs=8.0)
    assert speed_4 == pytest.approx(27.0, abs=8.0)
    assert speed_td > speed_4 + 8.0 and cross_td > cross_4 + 8.0  # the crosswind jumps at touchdown


# --- no sockets, no console output, the command line ------------------------------------------

def test_project_aircraft_has_no_sockets_and_two_instances_run_at_once():
    import xml.etree.ElementTree as ET

    from neurofuzzy.simulation.jsbsim_root import ROOT, open_fdm

    root = ET.parse(ROOT / "aircraft" / "737" / "737.xml").getroot()
    assert root.findall("input") == [] and root.findall("output") == []
    a, b = open_fdm("737", 1.0 / 120.0), open_fdm("737", 1.0 / 120.0)
    for fdm, kts in ((a, 140.0), (b, 150.0)):
        fdm["ic/h-agl-ft"], fdm["ic/vc-kts"] = 1000.0, kts
        assert fdm.run_ic()
    a.run(), b.run()
    assert a["velocities/vc-kts"] != pytest.approx(b["velocities/vc-kts"], abs=1.0)


def test_simulation_prints_nothing(capfd):
    scenario = load_scenario("short_final")
    fly(dataclasses.replace(scenario, derivatives=dataclasses.replace(scenario.derivatives, interval_s=5.0)))
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_command_line(tmp_path, capsys):
    import argparse

    from neurofuzzy.commands import simulate as command

    parser = argparse.ArgumentParser()
    command.add_parser(parser.add_subparsers())
    args = parser.parse_args(["simulate", "short_final", "--out", str(tmp_path / "out"), "--seed", "4"])
    assert command.run(args) == 0
    meta = json.loads((tmp_path / "out" / "meta.json").read_text())
    assert meta["seed"] == 4 and meta["scenario"] == "short_final"
    assert "touchdown at t =" in capsys.readouterr().out
    bad = parser.parse_args(["simulate", "no_such_scenario", "--out", str(tmp_path / "bad")])
    assert command.run(bad) == 2
    assert "no_such_scenario" in capsys.readouterr().err


# --- the family of natural flights, the 787-8 -------------------------------------------------

def test_natural_flights_are_seeded_members_without_identification_inputs():
    from neurofuzzy.simulation.family import AIRCRAFT, STORIES, natural_family, natural_flight
    from neurofuzzy.simulation.recorder import RecorderConfig

    family = natural_family(range(40))
    assert [f.story for f in family[5:8]] == [f.story for f in natural_family([5, 6, 7])]  # each on its own seed
    assert {f.story["story"] for f in family} == set(STORIES)
    assert {f.story["aircraft"] for f in family} == set(AIRCRAFT)
    assert len({f.scenario.seed for f in family}) == 40
    for flight in family:
        scenario = flight.scenario
        assert scenario.pilot.excitation == ()
        assert bool(scenario.wind.microbursts) == (flight.story["story"] == "microburst")
        assert bool(scenario.wind.schedule) == (flight.story["story"] != "calm")
        config = RecorderConfig.from_dict(scenario.recorder)
        for name in ("a_x", "a_y", "a_N", "alpha", "psi"):
            assert config.channels[name].bias == flight.story[f"bias_{name}"]
        assert 0 < max(abs(config.channels[n].time_offset) for n in ("a_N", "theta", "alpha")) <= 0.05
    assert load_scenario("natural:12") == natural_flight(12).scenario
    with pytest.raises(ValueError, match="natural:<seed>"):
        load_scenario("natural:x")
    with pytest.raises(ValueError, match="non-negative integer"):
        natural_flight(-1)


def test_family_options_reject_what_is_not_in_the_family():
    from neurofuzzy.simulation.family import FamilyOptions

    with pytest.raises(ValueError, match=r"FamilyOptions\.stories.*'typhoon'"):
        FamilyOptions(stories=("calm", "typhoon"))
    with pytest.raises(ValueError, match=r"FamilyOptions\.aircraft"):
        FamilyOptions(aircraft=())


def test_787_8_files_have_no_sockets_and_their_flaps_and_alpha_dot_term_are_read_from_the_xml():
    import xml.etree.ElementTree as ET

    from neurofuzzy.flight.aircraft import load_aircraft
    from neurofuzzy.simulation.jsbsim_root import ROOT, alpha_dot_moment, flap_settings

    root = ET.parse(ROOT / "aircraft" / "787-8" / "787-8.xml").getroot()
    assert root.findall("input") == [] and root.findall("output") == []
    b787, b737 = load_aircraft("787-8"), load_aircraft("737")
    assert flap_settings("787-8", b787.flap_table, math.radians(30.0)) == pytest.approx(
        {"fcs/flap-cmd-norm": 30.0 / 35.0, "fcs/flap-pos-deg": 30.0, "fcs/flap-pos-norm": 30.0 / 35.0})
    assert flap_settings("737", b737.flap_table, math.radians(30.0)) == {"fcs/flap-cmd-norm": 0.875,
                                                                        "fcs/flap-pos-norm": 0.875}
    with pytest.raises(ValueError, match=r"flap angle 40 deg is outside 787-8's flap_table \[0, 35\]"):
        flap_settings("787-8", b787.flap_table, math.radians(40.0))
    assert alpha_dot_moment("737") == "aero/coefficient/Cmadot"
    assert alpha_dot_moment("787-8") == "aero/moment/Pitch_alphadot"


def test_a_787_8_short_final_lands_with_its_config_mass_and_flaps():
    from neurofuzzy.simulation.family import AIRCRAFT, FamilyOptions, natural_flight

    options = FamilyOptions(aircraft=("787-8",), stories=("crosswind",), turbulence=("light",),
                            start_height_ft=(300.0, 300.0), rollout_s=2.0)
    flight = natural_flight(3, options)
    truth = fly(dataclasses.replace(flight.scenario, derivatives=dataclasses.replace(flight.scenario.derivatives,
                                                                                      enabled=False)))
    assert flight.scenario.aircraft == AIRCRAFT["787-8"].config
    s = _landing_ok(truth, half_width=30.0)
    assert truth["mass"].iloc[0] == pytest.approx(190521.2, rel=1e-6)
    assert np.degrees(truth["df"]).to_numpy() == pytest.approx(30.0)
    assert s["airspeed"] > 160.0 * 0.5144  # Vref + additive of the 787-8 model
