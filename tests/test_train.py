"""The config-driven runner: schema errors, run folders, TensorBoard events, resume."""

import json
import math
import os
import subprocess
import sys
import warnings

import numpy as np
import pandas as pd
import pytest
import torch
import yaml
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from neurofuzzy.errors import EnvelopeWarning
from neurofuzzy.export import load_model
from train.__main__ import main
from neurofuzzy.trainer.config import ConfigError, RunConfig, config_to_dict, load_config
from neurofuzzy.trainer.runner import run

from conftest import MACKEY_GLASS, REPO_ROOT

MG_COLUMNS = ["x_tm18", "x_tm12", "x_tm6", "x_t", "x_tp6"]


def _minimal(**sections):
    raw = {"data": {"inputs": ["a", "b"], "target": "y", "train": "table.csv"}}
    raw.update(sections)
    return raw


@pytest.fixture
def table(rng):
    n = 240
    t = np.arange(n) * 0.25
    a = np.sin(0.3 * t) + 0.05 * rng.standard_normal(n)
    b = np.cos(0.17 * t)
    return pd.DataFrame({"t": t, "a": a, "b": b, "y": a**2 + 0.5 * b})


def _scalars(run_dir, tag):
    acc = EventAccumulator(str(run_dir))
    acc.Reload()
    return [(e.step, e.value) for e in acc.Scalars(tag)]


def _without_seconds(metrics):
    return {k: v for k, v in metrics.items() if k != "seconds"}


# --- schema -------------------------------------------------------------------------------


def test_defaults_fill_a_minimal_config():
    cfg = load_config(_minimal())
    assert isinstance(cfg, RunConfig)
    assert cfg.model.kind == "flm" and cfg.fit_method == "lstsq"
    assert cfg.structure.enabled and cfg.structure.score == "auto" and cfg.structure.ridge is None
    assert load_config(_minimal(model={"kind": "ffnn"})).fit_method == "varpro"


@pytest.mark.parametrize(
    ("raw", "overrides", "error", "message"),
    [
        (_minimal(fit={"lrr": 0.1}), [], ConfigError, r"^fit\.lrr: unknown key; fit takes \["),
        (_minimal(colour="red"), [], ConfigError, r"^colour: unknown key"),
        (_minimal(fit={"lr": "abc"}), [], TypeError, r"^fit\.lr: expected float or null, got 'abc'$"),
        (_minimal(fit={"iterations": 2.5}), [], TypeError, r"^fit\.iterations: expected int, got 2\.5"),
        (_minimal(structure={"enabled": "yes"}), [], TypeError, r"^structure\.enabled: expected bool"),
        (_minimal(model={"hidden": [8, "x"]}), [], TypeError, r"^model\.hidden\[1\]: expected int"),
        (_minimal(model={"mf_counts": {"a": "two"}}), [], TypeError, r"^model\.mf_counts\.a: expected int"),
        (
            _minimal(model={"kind": "svm"}),
            [],
            ConfigError,
            r"^model\.kind: expected one of \['ffnn', 'flm'\], got 'svm'$",
        ),
        ({"data": {"inputs": ["a"], "train": "x.csv"}}, [], ConfigError, r"^data\.target: required"),
        (_minimal(), ["fit.lr"], ConfigError, r"--set 'fit\.lr': expected KEY\.SUB=VALUE"),
        (_minimal(), ["=3"], ConfigError, r"--set '=3': expected KEY\.SUB=VALUE"),
        (_minimal(), ["fit.lr=abc"], TypeError, r"^fit\.lr: expected float or null, got 'abc'$"),
        (_minimal(), ["fit.nope=1"], ConfigError, r"^fit\.nope: unknown key"),
        (_minimal(seed=1), ["seed.x=1"], ConfigError, r"--set 'seed\.x=1': seed is a value"),
        (_minimal(), ["fit.lr=[1"], ConfigError, r"--set 'fit\.lr=\[1': value '\[1' is not valid YAML"),
        (
            _minimal(model={"kind": "ffnn"}, fit={"method": "lstsq"}),
            [],
            ConfigError,
            r"^fit\.method: 'lstsq' does not fit model\.kind 'ffnn'; expected one of \['varpro'",
        ),
        (
            _minimal(model={"mf_counts": {"a": 2, "c": 2}}),
            [],
            ConfigError,
            r"^model\.mf_counts: keys must be the inputs \['a', 'b'\]; unknown \['c'\], missing \['b'\]",
        ),
        (_minimal(data={"inputs": ["a"], "target": "y", "train": "t", "val_fraction": 1.5}), [],
         ConfigError, r"^data\.val_fraction: expected a value in \(0, 1\)"),
        (_minimal(fit={"iterations": 0}), [], ConfigError, r"^fit\.iterations: expected a positive"),
        # issue 12: values that used to fail late, or not at all
        (_minimal(), ["fit.lr=.inf"], ConfigError, r"^fit\.lr: expected a finite number, got inf$"),
        (_minimal(), ["fit.lr=.nan"], ConfigError, r"^fit\.lr: expected a finite number, got nan$"),
        (_minimal(), ["fit.weight_decay=-.inf"], ConfigError, r"^fit\.weight_decay: expected a finite"),
        (_minimal(), ["fit.weight_decay=-1"], ConfigError, r"^fit\.weight_decay: expected a number >= 0"),
        (_minimal(), ["data.val_fraction=.nan"], ConfigError, r"^data\.val_fraction: expected a finite"),
        (_minimal(model={"dropout": 1.5}), [], ConfigError,
         r"^model\.dropout: expected a probability in \[0, 1\), got 1\.5$"),
        (_minimal(seed=-1), [], ConfigError, r"^seed: expected an integer >= 0, got -1$"),
        (_minimal(model={"activation": "tahn"}), [], ConfigError,
         r"^model\.activation: expected one of \[.*'relu'.*'tanh'\], got 'tahn'$"),
        (_minimal(model={"hidden": [8, 0]}), [], ConfigError, r"^model\.hidden\[1\]: expected a positive"),
        (_minimal(model={"mf_counts": 0}), [], ConfigError, r"^model\.mf_counts: expected a positive"),
        (_minimal(model={"mf_counts": {"a": 2, "b": 0}}), [], ConfigError, r"^model\.mf_counts\.b: expected"),
        (_minimal(name="../escape"), [], ConfigError,
         r"^name: expected one folder name \(no '/', '\\', '\.' or '\.\.'\), got '\.\./escape'; .*output\.runs_dir"),
        (_minimal(name="/tmp/abs"), [], ConfigError, r"^name: expected one folder name"),
        (_minimal(name="a/b"), [], ConfigError, r"^name: expected one folder name"),
        (_minimal(name="a\\b"), [], ConfigError, r"^name: expected one folder name"),
        (_minimal(name=".."), [], ConfigError, r"^name: expected one folder name"),
        (_minimal(name=""), [], ConfigError, r"^name: expected one folder name"),
    ],
)
def test_config_errors_name_the_key(raw, overrides, error, message):
    with pytest.raises(error, match=message):
        load_config(raw, overrides)


def test_set_values_are_yaml_scalars_checked_like_the_file():
    cfg = load_config(
        _minimal(),
        ["fit.lr=1e-3", "model.kind=ffnn", "model.hidden=[8, 4]", "structure.target_r2=null",
         "data.columns=[t, a, b, y]", "name=other"],
    )
    assert cfg.fit.lr == 1e-3 and isinstance(cfg.fit.lr, float)  # YAML 1.1 alone reads a string
    assert cfg.model.kind == "ffnn" and cfg.model.hidden == [8, 4]
    assert cfg.structure.target_r2 is None and cfg.data.columns == ["t", "a", "b", "y"]
    assert cfg.name == "other"


def test_yaml_file_round_trip_and_name_from_stem(tmp_path):
    path = tmp_path / "my_run.yaml"
    path.write_text(yaml.safe_dump(_minimal(fit={"lr": 0.5})))
    cfg = load_config(path)
    assert cfg.name == "my_run" and cfg.fit.lr == 0.5
    again = tmp_path / "resolved.yaml"
    again.write_text(yaml.safe_dump(config_to_dict(cfg)))
    assert load_config(again) == cfg


def test_cli_reports_config_errors_with_status_2(tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(_minimal(model={"kind": "svm"})))
    assert main([str(path)]) == 2
    err = capsys.readouterr().err
    assert "model.kind: expected one of ['ffnn', 'flm'], got 'svm'" in err
    assert main([str(tmp_path / "missing.yaml")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main([str(path), "--set", "nonsense"]) == 2
    assert "expected KEY.SUB=VALUE" in capsys.readouterr().err


# --- runs ---------------------------------------------------------------------------------


def test_mackey_glass_cli_end_to_end_and_the_loaded_model_reproduces_the_test_metrics(tmp_path):
    config = REPO_ROOT / "configs" / "mackey_glass_flm.yaml"
    done = subprocess.run(
        [sys.executable, "-m", "train", str(config), "--set", f"output.runs_dir={tmp_path}"],
        cwd=REPO_ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    run_dir = tmp_path / "mackey_glass_flm"
    assert f"run folder: {run_dir}" in done.stdout
    for name in ("config.yaml", "metrics.json", "model.pt", "prediction.png"):
        assert (run_dir / name).is_file()
    assert list(run_dir.glob("events.out.tfevents.*"))

    resolved = load_config(run_dir / "config.yaml")
    assert resolved == load_config(config, [f"output.runs_dir={tmp_path}"])
    metrics = json.loads((run_dir / "metrics.json").read_text())
    for key in ("sse", "mse", "r2_train", "r2_val", "test_rmse", "test_ndei", "iterations",
                "seconds", "mf_counts", "n_parameters"):
        assert key in metrics
    assert metrics["validation"] == "cv"
    assert set(metrics["mf_counts"]) == set(MG_COLUMNS[:4])
    assert metrics["test_rmse"] <= 0.0015  # Jang's ANFIS: 0.0015

    loaded = load_model(run_dir / "model.pt")
    assert loaded.kind == "flm" and loaded.target == "x_tp6"
    assert loaded.metadata["metrics"] == metrics
    assert load_config(loaded.metadata["config"]) == resolved
    chk = pd.read_csv(MACKEY_GLASS / "jang-example4-data.chk", sep=r"\s+", header=None, names=MG_COLUMNS)
    with warnings.catch_warnings():
        # A few .chk rows lie just outside the .trn range: the model extrapolates, as measured.
        warnings.simplefilter("ignore", EnvelopeWarning)
        y_hat = loaded.predict(chk)
    rmse = math.sqrt(float(np.mean((y_hat - chk["x_tp6"].to_numpy()) ** 2)))
    assert rmse == pytest.approx(metrics["test_rmse"], rel=1e-9)

    steps = _scalars(run_dir, "fit/structure/n_cells")
    assert steps[0] == (0, 1.0) and steps[-1][1] == metrics["n_cells"]


def test_run_from_python_with_a_dataframe_and_a_suffix_for_a_taken_name(tmp_path, table):
    raw = {
        "name": "frame",
        "data": {"train": table, "inputs": ["a", "b"], "target": "y"},
        "output": {"runs_dir": str(tmp_path)},
    }
    first = run(raw)
    second = run(raw)
    assert first.run_dir == tmp_path / "frame" and second.run_dir == tmp_path / "frame-2"
    assert _without_seconds(first.metrics) == _without_seconds(second.metrics)
    assert first.metrics["r2_val"] > 0.99 and first.metrics["mf_counts"]["a"] > 1
    written = yaml.safe_load((first.run_dir / "config.yaml").read_text())
    assert written["data"]["train"] == "<DataFrame 240 rows x 4 columns>"
    assert first.structure is not None and first.structure.mf_counts == first.metrics["mf_counts"]


def _ffnn_config(tmp_path, table, **fit):
    return {
        "name": "ffnn",
        "seed": 3,
        "model": {"kind": "ffnn", "hidden": [8], "dtype": "float64"},
        "data": {"train": table, "inputs": ["a", "b"], "target": "y"},
        "fit": {"method": "adam", "iterations": 30, "lr": 0.01, "checkpoint_every": 5, **fit},
        "output": {"runs_dir": str(tmp_path), "figure": False},
    }


def test_resume_reaches_the_same_weights_as_an_uninterrupted_run(tmp_path, table):
    whole = run(_ffnn_config(tmp_path / "whole", table))
    assert not whole.interrupted and whole.metrics["iterations"] == 30

    cut = run(_ffnn_config(tmp_path / "cut", table, stop_after=12))
    assert cut.interrupted and cut.model is None
    assert (cut.run_dir / "checkpoint.pt").is_file() and not (cut.run_dir / "metrics.json").exists()
    with pytest.raises(ConfigError, match=r"data\.train: the run .* was given a DataFrame"):
        run(resume=cut.run_dir)  # its config.yaml cannot hold the frame
    resumed = run(_ffnn_config(tmp_path / "cut", table), resume=cut.run_dir)
    assert resumed.run_dir == cut.run_dir and not resumed.interrupted
    for key, value in whole.model.state_dict().items():
        assert torch.equal(resumed.model.state_dict()[key], value), key
    assert resumed.metrics["r2_train"] == whole.metrics["r2_train"]

    # One loss value per iteration in the events, none twice after the resume.
    steps = [step for step, _ in _scalars(cut.run_dir, "fit/loss")]
    assert steps == list(range(1, 31))
    with pytest.raises(ConfigError, match="the run has finished"):
        run(_ffnn_config(tmp_path / "cut", table), resume=cut.run_dir)


def test_cli_resume_from_the_run_folder(tmp_path, table, capsys):
    csv = tmp_path / "table.csv"
    table.to_csv(csv, index=False)
    config = _ffnn_config(tmp_path / "runs", table, stop_after=7)
    config["data"]["train"] = str(csv)
    path = tmp_path / "ffnn.yaml"
    path.write_text(yaml.safe_dump(config))
    assert main([str(path)]) == 3
    assert "--resume" in capsys.readouterr().err
    run_dir = tmp_path / "runs" / "ffnn"
    assert main(["--resume", str(run_dir), "--set", "fit.stop_after=null"]) == 0
    assert json.loads((run_dir / "metrics.json").read_text())["iterations"] == 30
    assert main(["--resume", str(tmp_path / "nowhere")]) == 2
    assert "nowhere': no such run folder" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    assert main(["--resume", str(tmp_path / "empty")]) == 2
    assert "no checkpoint.pt there" in capsys.readouterr().err


def test_fixed_structure_flm_with_an_iterative_fit_logs_every_iteration(tmp_path, table):
    result = run(
        {
            "name": "lm",
            "data": {"train": table, "inputs": ["a", "b"], "target": "y"},
            "model": {"kind": "flm", "mf_counts": {"a": 3, "b": 2}},
            "structure": {"enabled": False},
            "fit": {"method": "lm", "iterations": 5, "checkpoint_every": None},
            "output": {"runs_dir": str(tmp_path), "figure": False},
        }
    )
    assert result.structure is None
    assert result.metrics["mf_counts"] == {"a": 3, "b": 2} and result.metrics["n_cells"] == 6
    losses = _scalars(result.run_dir, "fit/loss")
    assert [s for s, _ in losses] == list(range(1, result.metrics["iterations"] + 1))
    assert losses[-1][1] == pytest.approx(result.metrics["mse"], rel=1e-6)


def test_device_is_checked():
    """``device`` names where the run happens; an unknown one or CUDA without a GPU is a
    config error naming the key."""
    import torch

    with pytest.raises(ConfigError, match=r"^device: expected 'cpu', 'cuda' or 'cuda:N', got 'gpu0'"):
        load_config(_minimal(device="gpu0"))
    if not torch.cuda.is_available():
        with pytest.raises(ConfigError, match=r"^device: 'cuda' asked for, but torch sees no CUDA device"):
            load_config(_minimal(device="cuda"))
    assert load_config(_minimal(device="cpu")).device == "cpu"


@pytest.mark.parametrize("module", ["train", "neurofuzzy"])
def test_entry_points_make_openmp_wait_passively_unless_the_user_chose(module):
    # set before torch loads: spinning OpenMP workers beside other jobs slow a fit many times
    probe = ("import importlib, os, sys; importlib.import_module(sys.argv[1] + '.__main__'); "
             "print(os.environ.get('OMP_WAIT_POLICY'), 'torch' in sys.modules)")
    env = {k: v for k, v in os.environ.items() if k != "OMP_WAIT_POLICY"}
    out = subprocess.run([sys.executable, "-c", probe, module], env=env, cwd=REPO_ROOT,
                         capture_output=True, text=True, check=True).stdout.split()
    assert out == ["PASSIVE", "False"]
    env["OMP_WAIT_POLICY"] = "ACTIVE"
    out = subprocess.run([sys.executable, "-c", probe, module], env=env, cwd=REPO_ROOT,
                         capture_output=True, text=True, check=True).stdout.split()
    assert out[0] == "ACTIVE"


def test_the_prediction_figure_of_a_cross_validated_fit_is_labelled_in_sample():
    # after a cv-scored search the model is fitted on every row, the validation blocks included
    from neurofuzzy.dataset import FlightDataset
    from neurofuzzy.trainer.runner import _figure_rows

    table = pd.DataFrame({"x": np.linspace(0.0, 1.0, 50), "y": np.linspace(1.0, 2.0, 50)})
    dataset = FlightDataset(table, inputs=["x"], target="y", split="blocks", val_fraction=0.2, n_blocks=2)
    rows, (x, y) = _figure_rows(dataset, None, all_rows=True)
    assert rows == "in-sample" and x.shape == (50, 1) and y.shape == (50,)
    rows, (x, _) = _figure_rows(dataset, None, all_rows=False)
    assert rows == "val" and x.shape == (dataset.n_val, 1) and 0 < dataset.n_val < 50


def test_refits_of_a_searched_flm_use_the_ridge_its_consequents_were_solved_with(tmp_path, table):
    """The search solved the consequents with structure.ridge (here 1.0), not fit.ridge (1e-8): a
    refit on the model's own rows with that ridge is the model, with fit.ridge it is another."""
    import copy

    from neurofuzzy.least_squares import fit_least_squares
    from neurofuzzy.pipeline.stages import consequent_ridge
    from neurofuzzy.trainer.runner import build_dataset

    result = run({"name": "ridge", "data": {"train": table, "inputs": ["a", "b"], "target": "y"},
                  "structure": {"score": "val", "ridge": 1.0}, "fit": {"method": "lstsq", "ridge": 1e-8},
                  "output": {"runs_dir": str(tmp_path), "figure": False}})
    assert consequent_ridge(result) == 1.0
    x, y = build_dataset(result.config, table).train_tensors()
    x = x.to(torch.float64)
    with torch.no_grad():
        fitted = result.model(x)
    for ridge, same in ((consequent_ridge(result), True), (result.config.fit.ridge, False)):
        refit = copy.deepcopy(result.model)
        fit_least_squares(refit, x, y.to(torch.float64), ridge=ridge)
        with torch.no_grad():
            assert torch.allclose(refit(x), fitted, rtol=1e-6, atol=1e-8) is same, ridge
