"""``python -m neurofuzzy``: the command registry, the dispatcher and the main job."""

import importlib
from pathlib import Path

import pandas as pd
import pytest

from neurofuzzy.__main__ import main
from neurofuzzy.commands import COMMANDS, module_name
from neurofuzzy.analysis.report import TABLE3_COLUMNS
from neurofuzzy.analysis.derivatives import TABLE4_COLUMNS


def test_every_command_module_has_a_parser_and_a_runner():
    for name in COMMANDS:
        module = importlib.import_module(module_name(name))
        assert callable(module.add_parser) and callable(module.run), name


def test_help_lists_every_command(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--help"])
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    assert all(name in out for name in COMMANDS)


def test_unknown_command_is_an_error_listing_the_valid_ones(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["bogus"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "invalid choice: 'bogus'" in err and "pipeline" in err


@pytest.mark.slow
def test_pipeline_end_to_end_on_the_short_final(tmp_path, capsys, monkeypatch):
    """The main job on the last ~30 s of the default scenario, into ``runs/`` relative to the
    current directory as ``make run`` does: every stage runs and writes the report with Tables
    2-4 in their documented columns."""
    from neurofuzzy._paths import CONFIG_DIR

    monkeypatch.chdir(tmp_path)
    status = main(["pipeline", "--scenario", str(CONFIG_DIR / "scenarios" / "short_final.yaml"),
                   "--flm-members", "4", "--ffnn-members", "2"])
    assert status == 0
    run_dir = Path("runs") / "short_final"
    out = capsys.readouterr().out
    assert str(run_dir / "report.md") in out and "tensorboard --logdir" in out
    table3 = pd.read_csv(run_dir / "table3_models.csv")
    assert tuple(table3.columns) == TABLE3_COLUMNS
    assert sorted(zip(table3["coefficient"], table3["model"])) == sorted(
        (c, m) for c in ("Cx", "CN", "Cm", "Cy", "Cl", "Cn") for m in ("FLM", "FFNN"))
    table4 = pd.read_csv(run_dir / "table4_derivatives.csv")
    assert tuple(table4.columns) == TABLE4_COLUMNS
    assert table4["truth"].notna().all()
    assert (run_dir / "table2_wind.csv").is_file()
    assert (run_dir / "report.html").is_file() and (run_dir / "fig12_windshear.png").is_file()
    assert len(list((run_dir / "models").glob("*/model.pt"))) == 12


TARGETED = ("CNa", "Cma", "CYb", "Cnb", "Cmde", "Cndr")


def test_the_default_job_flies_a_natural_flight():
    """``make run``'s scenario is a member of the family of natural flights: no identification
    inputs, a biased recorder; the flight-test scenario with doublets stays loadable."""
    from neurofuzzy.commands.pipeline import DEFAULT_SCENARIO
    from neurofuzzy.simulation.simulate import load_scenario

    default = load_scenario(DEFAULT_SCENARIO)
    assert DEFAULT_SCENARIO.startswith("natural:") and default.pilot.excitation == ()
    assert default.recorder["channels"]["alpha"]["bias"] != 0.0
    assert load_scenario("crosswind_landing").pilot.excitation


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    """``make run``'s job on the default scenario: its run folder."""
    run_dir = tmp_path_factory.mktemp("runs") / "default"
    assert main(["pipeline", "--out", str(run_dir)]) == 0
    return run_dir


@pytest.fixture(scope="module")
def default_main_job(default_run):
    """Table 3 of the default job and the identified targeted set points of Table 4 with their
    relative error against JSBSim's own derivative."""
    run_dir = default_run
    table3 = pd.read_csv(run_dir / "table3_models.csv")
    table4 = pd.read_csv(run_dir / "table4_derivatives.csv")
    verdicts = pd.read_csv(run_dir / "report_table_identifiability.csv")
    rows = table4.merge(verdicts[["derivative", "condition", "model", "identifiable"]],
                        on=["derivative", "condition", "model"])
    rows = rows[rows["derivative"].isin(TARGETED) & rows["identifiable"]]
    return table3, rows.assign(error=(rows["estimate"] - rows["truth"]).abs() / rows["truth"].abs())


@pytest.mark.slow
def test_default_main_job_finds_the_microburst_and_fits_the_force_coefficients(default_run):
    """What holds on the natural flight: the microburst's F-bar exceedance is found where the true
    wind has it (peak within 0.01 and 1 s), and the force coefficients' models reach the paper's
    held-out R^2 0.95 (measured 2026-12-22: F-bar 0.153 against 0.155; Cx, CN, Cy >= 0.97)."""
    hazard = pd.read_csv(default_run / "data_windshear.csv")
    truth = pd.read_csv(default_run / "data_windshear_truth.csv")
    peak, true_peak = hazard["F_bar"].idxmax(), truth["F_bar"].idxmax()
    assert hazard.loc[peak, "F_bar"] > 0.13 and truth.loc[true_peak, "F_bar"] > 0.13
    assert hazard.loc[peak, "F_bar"] == pytest.approx(truth.loc[true_peak, "F_bar"], abs=0.01)
    assert hazard.loc[peak, "t"] == pytest.approx(truth.loc[true_peak, "t"], abs=1.0)
    table3 = pd.read_csv(default_run / "table3_models.csv")
    forces = table3[table3["coefficient"].isin(["Cx", "CN", "Cy"])]
    assert (forces["r2_val"] >= 0.95).all(), forces


@pytest.mark.slow
@pytest.mark.xfail(strict=False, reason=(
    "known miss, measured on natural:0 (the 737 through a microburst, no identification inputs) on "
    "2026-12-22: held-out R^2 of 9 of 12 models >= 0.95; Cm FFNN 0.936, Cn FLM 0.932, Cn FFNN 0.909, "
    "Cl FFNN 0.943 (Cm FLM 0.962 since the pitch relation runs at the 8-Hz accelerometer's samples; the "
    "moment coefficients from 4-Hz attitudes without rate gyros or control inputs that excite them; over "
    "the natural family 1 of 24 flights has all 12: bench/README.md, Issue 10)"))
def test_default_main_job_models_reach_the_table3_target(default_main_job):
    """Issue 5's Table 3 target on the default (natural) flight: every model R^2 >= 0.95 on its
    held-out blocks."""
    table3, _ = default_main_job
    assert (table3["r2_val"] >= 0.95).all(), table3


@pytest.mark.slow
@pytest.mark.xfail(strict=False, reason=(
    "known miss, measured on natural:0 on 2026-12-22 (with the reconstruction-sensitivity check, Table 4 at "
    "the flown conditions): of the targeted derivatives only CYb (both models) and CNa (FFNN) have an "
    "identified set point; the moment "
    "derivatives (Cma, Cmde, Cnb, Cndr) are excited only by the autopilot and turbulence on a natural "
    "flight, and where they were called identified they moved with the filter's moment relations"))
def test_default_main_job_identifies_every_targeted_derivative(default_main_job):
    _, rows = default_main_job
    assert set(zip(rows["derivative"], rows["model"])) == {(d, m) for d in TARGETED for m in ("FLM", "FFNN")}


@pytest.mark.slow
@pytest.mark.parametrize("model", [
    # measured on natural:0 on 2026-12-22 with Table 4 at the flown conditions (alpha 2.4/3.8/5.6 deg,
    # beta -0.4/0/0.4 deg): the FLM's identified targeted set points are CYb, 9.3 % off (its CNa, 16 %
    # off, is not called identified: the local fit disagrees); the FFNN's CYb at beta = 0, 13.1 % off,
    # and CNa at alpha = 3.8 deg, 11.5 % (the FFNN's CYb is close to the limit: 15.3 % at beta = 0.4
    # deg with the pitch relation at the elevator's samples, 14.5 % with CY0's wider prior before)
    "FLM",
    "FFNN",
])
def test_default_main_job_identified_derivatives_within_15_percent(default_main_job, model):
    """The identifiability verdict stays honest on the natural flight: every targeted set point
    that the tool calls identified for a model is within 15 % of JSBSim's own derivative."""
    _, rows = default_main_job
    called = rows[rows["model"] == model]
    assert len(called), f"the {model} has no identified targeted set point: nothing to check"
    assert (called["error"] <= 0.15).all(), called
