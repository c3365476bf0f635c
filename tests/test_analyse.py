"""``python -m neurofuzzy analyse``: the pipeline config, the stages, the run folder, the layout."""

import json
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from conftest import A330_CLIMB

import _mutants_record as _mutants

from neurofuzzy.__main__ import main
from neurofuzzy.config import ConfigError
from neurofuzzy.pipeline.config import DEFAULT_CONFIG, PipelineConfig, config_to_dict, load_pipeline_config

# small ensembles and short FFNN fits: the chain, not the accuracy, is under test here
FAST = ["--set", "ensembles.flm_members=2", "--set", "ensembles.ffnn_members=2",
        "--set", "models.ffnn.fit.iterations=20"]


def test_the_documented_config_file_is_the_defaults():
    """configs/pipeline.yaml writes every default out: it loads to the default config, and the
    resolved config reads back to an equal one."""
    assert load_pipeline_config(DEFAULT_CONFIG) == PipelineConfig()
    raw = yaml.safe_load(yaml.safe_dump(config_to_dict(PipelineConfig())))
    assert load_pipeline_config(raw) == PipelineConfig()
    # the 1e-6 of a YAML file or a --set is a float in every section, as in a run config
    ridge = load_pipeline_config(None, ["models.flm.fit.ridge=1e-6"]).models.flm.fit.ridge
    assert isinstance(ridge, float) and ridge == 1e-6


@pytest.mark.parametrize("raw, overrides, message", [
    ({"compat": {"gate_sigma": "x"}}, [], r"^compat\.gate_sigma: expected float, got 'x'"),
    ({"record": {"runway_heading": 90}}, [], r"^record\.runway_heading: unknown key"),
    ({}, ["models.flm.structure.max_mfs=many"], r"^models\.flm\.structure\.max_mfs: expected int"),
    ({}, ["analysis.hysteresis.k2=[-1]"], r"^analysis\.hysteresis"),
    ({"models": {"coefficients": {"Cq": "eq1"}}}, [], r"unknown coefficient\(s\) \['Cq'\]"),
    ({"models": {"coefficients": {"Cm": "eq3"}}}, [], r"coefficients\.Cm: input set 'eq3'"),
    ({"ensembles": {"flm_members": 1}}, [], r"^ensembles: flm_members: expected at least 2"),
    ({}, ["compat.gate_sigma="], r"no value after '='"),
    ({"threads": 0}, [], r"threads"),
    ({}, ["analysis.set_points.grid=flwn"], r"^analysis\.set_points\.grid: expected one of \['flown', 'paper'\]"),
    ({}, ["analysis.set_points.quantiles=[0.1, 1.5]"], r"^analysis\.set_points: .*quantiles must be .* in \[0, 1\]"),
])
def test_config_errors_name_their_key(raw, overrides, message):
    with pytest.raises(ConfigError, match=message):
        load_pipeline_config(raw, overrides)


def test_a_config_error_stops_analyse_before_any_stage(tmp_path, capsys):
    """A bad key is one line naming it, exit 2, and no run folder is made."""
    fdr = tmp_path / "flight.csv"
    fdr.write_text("t,x\n0,1\n")
    status = main(["analyse", str(fdr), "--set", "compat.gate_sigma=x", "--runs-dir", str(tmp_path / "runs")])
    assert status == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["analyse: compat.gate_sigma: expected float, got 'x'"]
    assert not (tmp_path / "runs").exists()
    status = main(["analyse", str(tmp_path / "absent.csv"), "--runs-dir", str(tmp_path / "runs")])
    assert status == 2 and "absent.csv does not exist" in capsys.readouterr().err
    taken = tmp_path / "taken"
    taken.mkdir()
    (taken / "x").write_text("")
    assert main(["analyse", str(fdr), "--out", str(taken)]) == 2
    assert "is not an empty folder" in capsys.readouterr().err


def test_a_bad_record_marks_the_run_folder_failed(tmp_path, capsys):
    fdr = tmp_path / "flight.csv"
    fdr.write_text("t,x\n0,1\n1,2\n")
    out = tmp_path / "run"
    assert main(["analyse", str(fdr), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("analyse: ") and "FAILED" in err
    assert (out / "FAILED").read_text().startswith("analyse: ")


def test_the_layout_keeps_the_layers_apart():
    """``import neurofuzzy`` loads no heavy dependency; the processing code never imports the
    simulator; the library (the pipeline included) never imports ``train``."""
    code = (
        "import sys, neurofuzzy\n"
        "assert 'torch' not in sys.modules and 'pandas' not in sys.modules, 'import neurofuzzy is not lazy'\n"
        "import neurofuzzy.flight.compat, neurofuzzy.flight.coefficients, neurofuzzy.flight.fdr\n"
        "assert not [m for m in sys.modules if m.startswith('neurofuzzy.simulation')], 'flight imports simulation'\n"
        "import neurofuzzy.pipeline, neurofuzzy.analysis, neurofuzzy.trainer\n"
        "assert 'train' not in sys.modules, 'the library imports train'\n"
        "assert not [m for m in sys.modules if m.startswith('neurofuzzy.simulation')], 'pipeline imports simulation'\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


@pytest.fixture(scope="module")
def short_final(tmp_path_factory):
    """The short final's FDR table (file layout) and the file written from it."""
    from neurofuzzy.flight.fdr import write_fdr
    from neurofuzzy.simulation import simulate

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fdr, truth = simulate("short_final")
    return fdr, write_fdr(fdr, tmp_path_factory.mktemp("flight") / "short_final.csv")


@pytest.fixture(scope="module")
def short_final_file(short_final):
    return short_final[1]


@pytest.fixture(scope="module")
def analysed(short_final_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "short_final"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        status = main(["analyse", str(short_final_file), "--out", str(out), *FAST])
    return status, out


@pytest.mark.parametrize("mutate, channel", [
    (lambda table: _mutants.cas_in_mps(table), "V_a"),
    (lambda table: _mutants.rad_for_deg(table, "theta_deg"), "theta"),
])
def test_a_unit_slip_stops_analyse_at_the_record_naming_the_channel(short_final, tmp_path, capsys, mutate,
                                                                   channel):
    """CAS recorded in m/s where the mapping says kt, theta in rad where it says deg: the
    cross-checks of the record stop analyse before the filter, with one line naming the
    channel and the likely unit slip (not a phantom wind with exit 0)."""
    from neurofuzzy.flight.fdr import write_fdr

    bad = write_fdr(mutate(short_final[0]), tmp_path / "bad.csv")
    out = tmp_path / "run"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(["analyse", str(bad), "--out", str(out), *FAST]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith("analyse: ") and f"{channel}:" in err[0] and "likely cause" in err[0], err
    assert (out / "FAILED").is_file() and not (out / "process" / "state.csv").exists()


def test_a_dropout_in_every_channel_runs_through_the_command_line_on_the_state_rows(short_final, tmp_path,
                                                                                     capsys):
    """A 6-s dropout of the whole recorder: rows at the accelerometer's samples cannot be uniform,
    and the error says how to go on; with the state's rows (the documented choice) the record is
    processed, the gap's rows have NaN coefficients and are no model rows."""
    from neurofuzzy.flight.fdr import write_fdr

    table = short_final[0].copy()
    table.attrs = dict(short_final[0].attrs)
    gap = (table["t_s"] > 10.0) & (table["t_s"] < 16.0)
    table.loc[gap, [c for c in table.columns if c != "t_s"]] = np.nan
    path = write_fdr(table, tmp_path / "dropout.csv")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(["process", str(path), "--out", str(tmp_path / "a")]) == 2
        err = capsys.readouterr().err
        assert "gap at t = 9.883..16.133 s" in err and "--set coefficients.row_times=state" in err, err
        assert main(["process", str(path), "--out", str(tmp_path / "b"), "--set", "coefficients.row_times=state"]) == 0
    processed = pd.read_csv(tmp_path / "b" / "processed.csv")
    inside = processed[(processed["t"] > 10.5) & (processed["t"] < 15.5)]
    assert len(inside) > 30 and inside["Cm"].isna().all() and not inside["model_row"].any()
    outside = processed[(processed["t"] < 9.0) & processed["airborne"]]
    assert outside["model_row"].all() and outside["Cm"].notna().all()


def test_analyse_writes_the_whole_run_folder(analysed):
    status, out = analysed
    assert status == 0
    for name in ("config.yaml", "diagnostics.json", "report.md", "report.html", "table2_wind.csv",
                 "table3_models.csv", "table4_derivatives.csv", "fig12_windshear.png",
                 "process/state.csv", "process/processed.csv", "process/fig2_trajectory.png"):
        assert (out / name).is_file(), name
    assert len(list((out / "models").glob("*/model.pt"))) == 12
    table3 = pd.read_csv(out / "table3_models.csv")
    assert sorted(zip(table3["coefficient"], table3["model"])) == sorted(
        (c, m) for c in ("Cx", "CN", "Cm", "Cy", "Cl", "Cn") for m in ("FLM", "FFNN"))
    diagnostics = json.loads((out / "diagnostics.json").read_text())
    assert set(diagnostics) >= {"seconds", "warnings", "record", "compat", "coefficients", "models", "windshear"}
    # the short final's analyses extrapolate beyond the flown envelope, and say so
    assert any(w.startswith("EnvelopeWarning: ") for w in diagnostics["warnings"]["analysis"])
    assert set(diagnostics["seconds"]) == {"read", "compat", "coefficients", "models", "windshear", "analysis",
                                           "sensitivity", "report"}
    # the command line's [i/n] counter counts the stages analyse runs
    from neurofuzzy.commands.analyse import N_STAGES
    assert len(diagnostics["seconds"]) == N_STAGES
    # the reconstruction-sensitivity check (default: the moment relations off) refitted every model
    sensitivity = pd.read_csv(out / "data_reconstruction_sensitivity.csv")
    assert diagnostics["sensitivity"]["variants"] == ["no_moment_relation"]
    assert set(sensitivity["model"]) == {"FLM", "FFNN"} and sensitivity["no_moment_relation"].notna().all()
    table4 = pd.read_csv(out / "table4_derivatives.csv")
    assert len(sensitivity) == len(table4)
    # Table 4 at the flown conditions: alpha at the 10/50/90 % quantiles of the model rows, 0.1 deg
    processed = pd.read_csv(out / "process" / "processed.csv")
    flown = np.degrees(processed.loc[processed["model_row"].astype(bool), "alpha"])
    expected = {f"alpha={a:g} deg" for a in np.round(np.quantile(flown, (0.1, 0.5, 0.9)), 1) + 0.0}
    assert set(table4.loc[table4["derivative"] == "CNa", "condition"]) == expected
    assert "quantiles of the rows the models were trained on: the flown conditions" in (out / "report.md").read_text()
    # the verdicts' CSV carries the numbers behind them: a "local fit disagrees" is a difference over the limit
    verdicts = pd.read_csv(out / "report_table_identifiability.csv")
    assert {"variance_inflation", "local_slope", "local_slope_difference", "reconstruction_change"} <= set(verdicts)
    limits = PipelineConfig().analysis.identifiability
    local = verdicts[verdicts["reason"] == "local fit disagrees"]
    assert (local["local_slope_difference"] > limits.max_local_slope_difference).all()
    sensitive = verdicts[verdicts["reason"] == "reconstruction-sensitive"]
    assert (sensitive["reconstruction_change"] > limits.max_reconstruction_change).all()
    # an FLM refitted on its own rows is the FLM: the change is the reconstruction's alone
    keys = ["derivative", "condition", "model"]
    flm = sensitivity[sensitivity["model"] == "FLM"].merge(table4, on=keys)
    np.testing.assert_allclose(flm["refit"], flm["estimate"], rtol=1e-6, atol=1e-9)
    # the record has no sideslip vane and its side-force relation ran: the Cy loops' damping is
    # the filter's, and the hysteresis table says so; the Cn loops' is not flagged
    assert diagnostics["compat"]["side_force"] is True
    loops = pd.read_csv(out / "report_table_hysteresis.csv")
    held = dict(zip(loops["coefficient"], loops["damping_from_record"]))
    assert held["Cy"].startswith("no: beta was read from the Cy side-force relation") and held["Cn"] == "yes"
    assert "The damping and direction of the Cy loops are not findings" in (out / "report.md").read_text()
    # what used to be lost in DataFrame.attrs: the filter's options, NIS, updates, observability
    compat = diagnostics["compat"]
    assert compat["options"]["gate_sigma"] == 5.0 and compat["updates"]["a_N"] > 100
    assert 0.0 <= compat["observability"]["median"] <= 1.0
    # each model's run config names the processed table, so python -m train retrains it alone
    model_config = yaml.safe_load((out / "models" / "Cm_flm" / "config.yaml").read_text())
    assert model_config["data"]["train"] == str(out / "process" / "processed.csv")
    assert model_config["data"]["inputs"] == PipelineConfig().models.input_sets["eq1"]


def test_the_resolved_config_reproduces_the_tables(analysed, short_final_file, tmp_path):
    status, out = analysed
    assert status == 0
    again = tmp_path / "again"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(["analyse", str(short_final_file), "--config", str(out / "config.yaml"), "--out", str(again)]) == 0
    assert (again / "config.yaml").read_text() == (out / "config.yaml").read_text()
    for name in ("process/processed.csv", "table2_wind.csv", "table4_derivatives.csv"):
        pd.testing.assert_frame_equal(pd.read_csv(again / name), pd.read_csv(out / name), check_exact=True)
    first, second = (pd.read_csv(d / "table3_models.csv").drop(columns="seconds") for d in (out, again))
    pd.testing.assert_frame_equal(first, second)


def test_no_config_file_of_a_model_copies_the_input_sets():
    """The inputs of Eqs. 1 and 2 are named once, in the pipeline config."""
    configs = Path(DEFAULT_CONFIG).parent
    assert not (configs / "coefficients").exists()


# ---------------------------------------------------------------------------------------------
# end to end through a mapping: a recorded flight and a simulated one in a neutral layout
# ---------------------------------------------------------------------------------------------

KT = 1852.0 / 3600.0


def _rms(a, b):
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)))


@pytest.mark.slow
def test_analyse_the_a330_record_through_its_mapping(tmp_path):
    """The shared A330 climb, as an investigator runs it: its mapping and its aircraft config.
    The wind agrees with the recorder's own (3 kt RMS where it exceeds 15 kt), there is no
    phantom downdraft (the 737 config gave a steady 10-27 kt), no Table 2 without a touchdown,
    and the report says why there is no ground-effect analysis for a climb."""
    path = A330_CLIMB / "a330_climb_fdr.csv"
    if not path.is_file():
        pytest.skip(f"A330 sample not found at {path}")
    out = tmp_path / "a330"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        status = main(["analyse", str(path), "--mapping", "a330", "--aircraft", "a330", "--out", str(out), *FAST])
    assert status == 0
    from neurofuzzy.flight.fdr import read_fdr

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        record = read_fdr(path, "a330")
    state = pd.read_csv(out / "process" / "state.csv")
    speed = record["wind_speed"]
    strong = speed.values > 15.0 * KT
    assert strong.sum() > 100
    assert _rms(np.interp(speed.t, state["t"], state["wind_speed"])[strong], speed.values[strong]) < 3.0 * KT
    assert abs(state["W_z"].mean()) < 3.0 * KT
    assert not (out / "table2_wind.csv").exists()
    assert len(list((out / "models").glob("*/model.pt"))) == 12
    report = (out / "report.md").read_text()
    assert "never flew in ground effect" in report
    assert json.loads((out / "diagnostics.json").read_text())["record"]["aircraft"].startswith("Airbus A330")


@pytest.mark.slow
def test_analyse_a_simulated_flight_in_a_neutral_layout(tmp_path):
    """A JSBSim approach written as another source would write it (its own column names, each
    channel only at its own instants, GPS lat and lon at different instants, a magnetic heading,
    a normalised flap, no pressure altitude; runway, field and touchdown in the mapping),
    analysed through the mapping written for it: the wind and the coefficients follow the truth."""
    from _neutral_layout import neutral_layout
    from neurofuzzy.flight.coefficients import coefficient_r2
    from neurofuzzy.simulation import load_scenario, simulate

    scenario = load_scenario("short_final")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, truth = simulate(scenario)
    table, mapping = neutral_layout(truth, field_elevation_ft=scenario.runway.elevation_ft, pressure_altitude=False)
    table.to_csv(tmp_path / "approach.csv", index=False, na_rep="")
    (tmp_path / "approach.yaml").write_text(yaml.safe_dump(mapping, sort_keys=False))
    out = tmp_path / "run"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        status = main(["analyse", str(tmp_path / "approach.csv"), "--mapping", str(tmp_path / "approach.yaml"),
                       "--aircraft", "737", "--out", str(out), *FAST])
    assert status == 0
    state = pd.read_csv(out / "process" / "state.csv")
    airborne = state["t"] < truth.attrs["touchdown_time"]
    for column in ("W_x", "W_y", "W_z"):
        true = np.interp(state["t"][airborne], truth["t"], truth[column])
        assert _rms(state[column][airborne], true) < 2.0 * KT, column
    scores = coefficient_r2(pd.read_csv(out / "process" / "processed.csv"), truth)
    assert scores["CN"] > 0.8 and scores["Cy"] > 0.8, scores
    assert (out / "table2_wind.csv").is_file()  # the touchdown time came from the mapping
    assert (out / "table4_derivatives.csv").is_file()
