"""Bad training runs (issue 12): every data-level error is one line naming the key, exit 2 and
no run folder; a diverged fit is an error naming fit.lr and saves no model; run folders stay
inside runs_dir, are checked writable before the fit, and are marked FAILED after a failure;
--resume says what to do with a finished or failed run; Ctrl-C names the folder to resume."""

import json
import re

import pytest
import torch
import yaml

import neurofuzzy as nf
import neurofuzzy.trainer.runner as runner
from _mutants_model import table_mutants, valid_table
from neurofuzzy._paths import new_run_dir
from neurofuzzy.trainer.config import ConfigError
from neurofuzzy.trainer.runner import RunAborted, run
from train.__main__ import main


def _config(tmp_path, **sections):
    csv = tmp_path / "table.csv"
    if not csv.exists():
        valid_table().to_csv(csv, index=False)
    config = {
        "name": "r",
        "data": {"train": str(csv), "inputs": ["a", "b"], "target": "y"},
        "output": {"runs_dir": str(tmp_path / "runs"), "figure": False, "tensorboard": False},
    }
    for key, value in sections.items():
        config[key] = {**config.get(key, {}), **value} if isinstance(value, dict) else value
    return config


def _ffnn(tmp_path, **fit):
    return _config(
        tmp_path,
        model={"kind": "ffnn", "hidden": [8], "dtype": "float64"},
        fit={"method": "adam", "iterations": 30, "checkpoint_every": 5, **fit},
    )


def _cli(tmp_path, config, *sets, capsys):
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(config))
    args = [str(path)]
    for text in sets:
        args += ["--set", text]
    status = main(args)
    return status, capsys.readouterr().err


def _error_lines(err: str) -> list[str]:
    return [line for line in err.splitlines() if line.startswith("error:")]


def _folders(tmp_path):
    runs = tmp_path / "runs"
    return sorted(p.name for p in runs.iterdir()) if runs.exists() else []


# --- the data: one line naming the key, exit 2, no folder -----------------------------------


@pytest.mark.parametrize("mutant", table_mutants(valid_table()), ids=lambda m: m.name)
def test_a_bad_table_is_one_line_naming_the_key_and_leaves_no_folder(tmp_path, capsys, mutant):
    csv = tmp_path / "mutant.csv"
    if mutant.text is not None:
        csv.write_text(mutant.text)
    else:
        (mutant.table if mutant.table is not None else valid_table()).to_csv(csv, index=False)
    config = _config(tmp_path, **mutant.config)
    config["data"]["train"] = str(csv)
    status, err = _cli(tmp_path, config, capsys=capsys)
    assert status == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"error: {mutant.key}: {csv}: "), lines[0]
    assert re.search(mutant.match, lines[0]), lines[0]
    assert _folders(tmp_path) == []


def test_a_bad_test_table_names_data_test(tmp_path):
    bad = tmp_path / "test.csv"
    valid_table().drop(columns="b").to_csv(bad, index=False)
    with pytest.raises(ConfigError, match=rf"^data\.inputs\[1\]: {bad}: missing column\(s\) \['b'\]"):
        run(_config(tmp_path, data={"test": str(bad)}))
    nan = valid_table()
    nan.loc[3, "y"] = float("nan")
    nan.to_csv(bad, index=False)
    with pytest.raises(ConfigError, match=r"^data\.target: .*column 'y' has 1 NaN"):
        run(_config(tmp_path, data={"test": str(bad)}))
    assert _folders(tmp_path) == []


def test_a_missing_data_file_names_the_key(tmp_path, capsys):
    status, err = _cli(tmp_path, _config(tmp_path, data={"train": str(tmp_path / "none.csv")}), capsys=capsys)
    assert status == 2
    assert err.strip() == f"error: data.train: data file '{tmp_path / 'none.csv'}' does not exist"


@pytest.mark.parametrize(
    ("sets", "message"),
    [
        (["fit.lr=.nan"], "error: fit.lr: expected a finite number, got nan"),
        (["model.dropout=1.5"], "error: model.dropout: expected a probability in [0, 1), got 1.5"),
        (["seed=-1"], "error: seed: expected an integer >= 0, got -1"),
        (["model.activation=tahn"], "error: model.activation: expected one of"),
    ],
)
def test_bad_model_options_are_one_line_with_the_key_path(tmp_path, capsys, sets, message):
    status, err = _cli(tmp_path, _ffnn(tmp_path), *sets, capsys=capsys)
    assert status == 2 and err.strip().startswith(message) and len(err.strip().splitlines()) == 1
    assert _folders(tmp_path) == []


# --- the fit: a divergence is an error naming fit.lr, no model saved --------------------------


def test_adam_at_lr_1e6_is_an_error_naming_fit_lr_and_saves_no_model(tmp_path, capsys):
    status, err = _cli(tmp_path, _ffnn(tmp_path), "fit.lr=1e6", capsys=capsys)
    assert status == 2
    (line,) = _error_lines(err)
    assert line.startswith("error: fit.lr: the adam fit diverged at iteration 1 (the training loss (MSE) ")
    assert "with fit.lr = 1e+06; set a smaller one, e.g. --set fit.lr=0.01; no model was saved" in line
    run_dir = tmp_path / "runs" / "r"
    assert not (run_dir / "model.pt").exists() and not (run_dir / "metrics.json").exists()
    assert (run_dir / "FAILED").read_text() == "ConfigError: " + line.removeprefix("error: ") + "\n"
    # and --resume refuses the failed folder, saying why and what to do
    assert main(["--resume", str(run_dir)]) == 2
    (line,) = _error_lines(capsys.readouterr().err)
    assert "the run failed (ConfigError: fit.lr: the adam fit diverged" in line
    assert f"start a new run with: python -m train {run_dir / 'config.yaml'}" in line


def test_the_default_lr_that_diverges_is_named_as_the_default(tmp_path, monkeypatch):
    def diverge(*args, **kwargs):
        raise nf.training.FitDivergedError("adam", 4, 0.01, "the training loss (MSE) is nan", 0.001)

    monkeypatch.setattr(nf, "fit_iterative", diverge)
    with pytest.raises(ConfigError, match=r"^fit\.lr: .* at iteration 4 .* with fit\.lr = 0\.01 \(the "
                       r"method's default\); set a smaller one, e\.g\. --set fit\.lr=0\.001"):
        run(_ffnn(tmp_path))


def test_a_hybrid_fit_that_leaves_nan_is_an_error_and_saves_nothing(tmp_path, monkeypatch):
    def nan_fit(model, *args, **kwargs):
        with torch.no_grad():
            next(model.parameters()).fill_(float("nan"))

    monkeypatch.setattr(nf, "fit_hybrid", nan_fit)
    config = _config(tmp_path, model={"mf_counts": 3}, structure={"enabled": False},
                     fit={"method": "hybrid", "iterations": 3, "lr": 0.5})
    with pytest.raises(ConfigError, match=r"^fit\.lr: the hybrid fit left NaN or infinite parameters "
                       r"\[.*\] with fit\.lr = 0\.5; set a smaller fit\.lr; no model was saved"):
        run(config)
    (run_dir,) = (tmp_path / "runs").iterdir()
    assert (run_dir / "FAILED").is_file() and not (run_dir / "model.pt").exists()


# --- run folders -----------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["../escape", "..", ".", "a/b", "a\\b", "/abs", ""])
def test_new_run_dir_cannot_leave_runs_dir(tmp_path, name):
    with pytest.raises(ValueError, match=r"a run name must be (one|a non-empty) folder name"):
        new_run_dir(tmp_path / "runs", name)
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # not even runs_dir was made


def test_name_escape_writes_nothing_outside_runs_dir(tmp_path, capsys):
    status, err = _cli(tmp_path, _config(tmp_path, name="../escape"), capsys=capsys)
    assert status == 2 and err.startswith("error: name: expected one folder name")
    assert not (tmp_path / "escape").exists() and _folders(tmp_path) == []


def test_an_unwritable_runs_dir_fails_before_the_fit(tmp_path, monkeypatch, capsys):
    def no_fit(*args, **kwargs):
        raise AssertionError("the fit started")

    monkeypatch.setattr(runner, "_train", no_fit)
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    status, err = _cli(tmp_path, _config(tmp_path, output={"runs_dir": str(blocker / "runs")}), capsys=capsys)
    assert status == 2
    assert err.strip().startswith(f"error: output.runs_dir: cannot create the run folder '{blocker / 'runs' / 'r'}' (")
    assert "choose a folder that can be written" in err


def test_a_failure_after_the_folder_exists_marks_it_failed(tmp_path, monkeypatch):
    def broken(*args, **kwargs):
        raise ValueError("structure search: something went wrong\nover two lines")

    monkeypatch.setattr(runner, "_train", broken)
    with pytest.raises(ValueError, match="something went wrong"):
        run(_config(tmp_path))
    run_dir = tmp_path / "runs" / "r"
    assert (run_dir / "FAILED").read_text() == "ValueError: structure search: something went wrong over two lines\n"
    assert (run_dir / "config.yaml").is_file()


def test_resume_of_a_finished_run_says_how_to_start_a_new_one_and_that_works(tmp_path, capsys):
    status, _ = _cli(tmp_path, _ffnn(tmp_path, iterations=5), capsys=capsys)
    assert status == 0
    run_dir = tmp_path / "runs" / "r"
    assert main(["--resume", str(run_dir)]) == 2
    (line,) = _error_lines(capsys.readouterr().err)
    hint = f"python -m train {run_dir / 'config.yaml'}"
    assert "the run has finished (metrics.json and model.pt are written); nothing to resume: " in line
    assert line.endswith(f"start a new run with: {hint} (it gets a new folder)")
    assert main([str(run_dir / "config.yaml")]) == 0  # the hint, followed
    assert _folders(tmp_path) == ["r", "r-2"]


def test_resume_with_a_corrupt_checkpoint_or_another_model(tmp_path, capsys):
    status, _ = _cli(tmp_path, _ffnn(tmp_path, stop_after=10), capsys=capsys)
    assert status == 3
    run_dir = tmp_path / "runs" / "r"
    good = (run_dir / "checkpoint.pt").read_bytes()
    assert main(["--resume", str(run_dir), "--set", "model.hidden=[4]", "--set", "fit.stop_after=null"]) == 2
    assert "the checkpoint's weights" in capsys.readouterr().err
    assert main(["--resume", str(run_dir), "--set", "fit.method=lbfgs"]) == 2
    assert "fit.method: the checkpoint of" in capsys.readouterr().err
    (run_dir / "checkpoint.pt").write_bytes(good[: len(good) // 2])
    assert main(["--resume", str(run_dir)]) == 2
    (line,) = _error_lines(capsys.readouterr().err)
    # torch: OSError [Errno 22] for this cut (the issue's), RuntimeError for others
    assert re.search(r"checkpoint\.pt is not readable, truncated or corrupt \((OSError|RuntimeError): ", line)
    assert "start a new run with" in line
    (run_dir / "checkpoint.pt").write_bytes(good)  # the failed attempts left the folder resumable
    assert main(["--resume", str(run_dir), "--set", "fit.stop_after=null"]) == 0
    assert json.loads((run_dir / "metrics.json").read_text())["iterations"] == 30


# --- Ctrl-C ------------------------------------------------------------------------------------


def _interrupt_at(monkeypatch, iteration):
    def iteration_logged(self, i, metrics):
        if i == iteration:
            raise KeyboardInterrupt

    monkeypatch.setattr(runner.RunLogger, "iteration", iteration_logged)


def test_ctrl_c_after_a_checkpoint_prints_the_run_folder_to_resume(tmp_path, monkeypatch, capsys):
    _interrupt_at(monkeypatch, 12)
    config = _ffnn(tmp_path)
    config["output"]["tensorboard"] = True
    config["name"] = "ctrl-c"
    status, err = _cli(tmp_path, config, capsys=capsys)
    run_dir = tmp_path / "runs" / "ctrl-c"
    assert status == 130
    assert err.strip().splitlines()[-1] == f"interrupted; continue with: python -m train --resume {run_dir}"
    assert not (run_dir / "FAILED").exists()
    monkeypatch.undo()
    assert main(["--resume", str(run_dir)]) == 0


def test_ctrl_c_before_any_checkpoint_says_there_is_nothing_to_resume(tmp_path, monkeypatch, capsys):
    _interrupt_at(monkeypatch, 3)
    config = _ffnn(tmp_path)
    config["output"]["tensorboard"] = True
    status, err = _cli(tmp_path, config, capsys=capsys)
    run_dir = tmp_path / "runs" / "r"
    assert status == 130
    last = err.strip().splitlines()[-1]
    assert last.startswith(f"interrupted before the first checkpoint; nothing to resume ({run_dir} is marked FAILED)")
    assert "interrupted (Ctrl-C) before the first checkpoint" in (run_dir / "FAILED").read_text()
    with pytest.raises(RunAborted) as caught:
        run(config)
    assert isinstance(caught.value, KeyboardInterrupt) and not caught.value.resumable
    assert caught.value.run_dir == tmp_path / "runs" / "r-2"
