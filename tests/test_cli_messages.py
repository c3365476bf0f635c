"""What the two command lines print: help without markup, one line for a Python that lacks the
project's packages, one warning format, and resume hints that name the folder and work."""

import io
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
import warnings

import numpy as np
import pandas as pd
import pytest
import yaml

from neurofuzzy.__main__ import main as neurofuzzy_main
from neurofuzzy.commands import COMMANDS
from neurofuzzy.commands._console import StepPrinter, report_warnings
from neurofuzzy.errors import FitWarning
from neurofuzzy.trainer import run
from train.__main__ import main as train_main

from conftest import REPO_ROOT

PROGRAMS = {"neurofuzzy": "python -m neurofuzzy", "train": "python -m train"}


def _python(*args, cwd=REPO_ROOT, timeout=120, python=sys.executable):
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    env.pop("PYTHONPATH", None)
    return subprocess.run([python, *args], cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)


def _lines(text: str) -> list[str]:
    """Console lines, tqdm's carriage-return redraws split apart."""
    return [line for line in text.replace("\r", "\n").splitlines() if line.strip()]


@pytest.fixture
def table_csv(tmp_path):
    rng = np.random.default_rng(7)
    n = 240
    t = np.arange(n) * 0.25
    a = np.sin(0.3 * t) + 0.05 * rng.standard_normal(n)
    b = np.cos(0.17 * t)
    path = tmp_path / "table.csv"
    pd.DataFrame({"t": t, "a": a, "b": b, "y": a**2 + 0.5 * b}).to_csv(path, index=False)
    return path


def _config(tmp_path, table_csv, name, **sections):
    config = {"name": name, "data": {"train": str(table_csv), "inputs": ["a", "b"], "target": "y"},
              "output": {"runs_dir": str(tmp_path / "runs"), "figure": False, "tensorboard": False},
              **sections}
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(config))
    return path


# --- help ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("argv", [["--help"]] + [[name, "--help"] for name in COMMANDS] + [["train", "--help"]],
                         ids=lambda argv: argv[0])
def test_help_texts_have_no_restructuredtext_markup(argv, capsys):
    main = train_main if argv[0] == "train" else neurofuzzy_main
    with pytest.raises(SystemExit) as done:
        main(argv[1:] if argv[0] == "train" else argv)
    assert done.value.code == 0
    text = capsys.readouterr().out
    assert text.startswith("usage: ")
    assert "`" not in text, [line for line in text.splitlines() if "`" in line]
    assert not re.search(r":(func|class|mod|meth|attr|data):", text)


# --- a Python without the packages ----------------------------------------------------------


def _missing_package_line(prog: str, python: str) -> str:
    return (rf"^{re.escape(prog)}: the package '\w+' is not installed for {re.escape(python)}; "
            rf"run `make venv` and then `\.venv/bin/{re.escape(prog)} \.\.\.`$")


@pytest.mark.parametrize("module, args", [("neurofuzzy", ["analyse", "flight.csv"]),
                                          ("neurofuzzy", ["simulate", "--help"]),
                                          ("train", ["configs/mackey_glass_flm.yaml"])])
def test_a_python_without_the_packages_gets_one_line_not_a_traceback(module, args):
    # -S: no site-packages, so numpy, pandas, yaml and torch are all missing
    done = _python("-S", "-m", module, *args)
    assert done.returncode == 2
    (line,) = done.stderr.strip().splitlines()
    assert re.match(_missing_package_line(PROGRAMS[module], sys.executable), line), line


def test_bare_commands_without_the_packages_print_their_usage_and_help():
    done = _python("-S", "-m", "neurofuzzy")
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "the following arguments are required: COMMAND" in done.stderr
    done = _python("-S", "-m", "train", "--help")  # the console parses before it imports the run
    assert done.returncode == 0 and done.stdout.startswith("usage: python -m train")


def _system_python_without_torch():
    for name in ("python3", "/usr/bin/python3"):
        python = shutil.which(name)
        if python and os.path.realpath(python) != os.path.realpath(sys.executable):
            if _python("-c", "import torch", python=python).returncode != 0:
                return python
    return None


def test_the_system_python_gets_the_same_line():
    python = _system_python_without_torch()
    if python is None:
        pytest.skip("no system python3 without torch on this machine")
    for module, args in (("neurofuzzy", ["analyse", "flight.csv"]), ("train", ["configs/mackey_glass_flm.yaml"])):
        done = _python("-m", module, *args, python=python)
        assert done.returncode == 2
        (line,) = done.stderr.strip().splitlines()
        interpreter = _python("-c", "import sys; print(sys.executable)", python=python).stdout.strip()
        assert re.match(_missing_package_line(PROGRAMS[module], interpreter), line), line


# --- one warning format ---------------------------------------------------------------------


def test_train_prints_warnings_in_the_format_of_the_pipeline(tmp_path, table_csv):
    # 8 x 8 functions on 190 training rows: unfired cells and fewer samples than consequents
    config = _config(tmp_path, table_csv, "w", model={"kind": "flm", "mf_counts": {"a": 8, "b": 8}},
                     structure={"enabled": False}, fit={"method": "lstsq"})
    done = _python("-m", "train", str(config))
    assert done.returncode == 0, done.stderr
    printed = [line for line in _lines(done.stderr) if "Warning" in line]
    assert len(printed) == 2, done.stderr
    assert all(line.startswith("warning: FitWarning: fit_least_squares: ") for line in printed), printed
    assert not re.search(r"\.py:\d+: ", done.stderr) and "warnings.warn(" not in done.stderr

    # the same fit by the library in this process, its warnings formatted by the helper the
    # pipeline prints with
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        run(str(config), overrides=["name=w-here"])
    shared = io.StringIO()
    report_warnings([w for w in caught if issubclass(w.category, FitWarning)], file=shared)
    assert shared.getvalue().splitlines() == printed

    # and the pipeline's steps print theirs so
    steps = io.StringIO()
    with StepPrinter(1, file=steps).stage("s", "a step"):
        warnings.warn(printed[0].removeprefix("warning: FitWarning: "), FitWarning)
    assert printed[0] in steps.getvalue().splitlines()


# --- resume ---------------------------------------------------------------------------------


def _readme_resume_example() -> tuple[str, str]:
    """The README's two train lines that stop a run at fit.stop_after and resume it."""
    readme = (REPO_ROOT / "README.md").read_text()
    lines = [line.split("#")[0].strip() for line in readme.splitlines() if "python -m train" in line]
    stop = next(line for line in lines if "fit.stop_after" in line and line.startswith(".venv"))
    resume = next(line for line in lines if "--resume runs/" in line and line.startswith(".venv"))
    return stop, resume


def test_the_readme_resume_example_works_and_a_finished_run_says_what_to_do(tmp_path, capsys):
    stop, resume = _readme_resume_example()
    runs = tmp_path / "runs"
    stop_args = stop.split()[1:] + ["--set", f"output.runs_dir={runs}"]
    resume_args = resume.replace("runs/", f"{runs}/").split()[1:]
    run_dir = runs / resume.split("runs/")[1].split()[0]

    done = _python(*stop_args)
    assert done.returncode == 3, done.stderr
    assert _lines(done.stderr)[-1] == f"stopped at fit.stop_after; continue with: python -m train --resume {run_dir}"
    assert (run_dir / "checkpoint.pt").is_file() and not (run_dir / "metrics.json").exists()

    done = _python(*resume_args)  # as the README gives it: no --set
    assert done.returncode == 0, done.stderr
    assert f"run folder: {run_dir}" in done.stdout
    stop_after = int(stop.split("fit.stop_after=")[1].split()[0])
    assert json.loads((run_dir / "metrics.json").read_text())["iterations"] > stop_after

    assert train_main(resume_args[2:]) == 2  # the same command again, in this process
    (line,) = _lines(capsys.readouterr().err)
    assert "the run has finished" in line
    assert line.endswith(f"start a new run with: python -m train {run_dir / 'config.yaml'} (it gets a new folder)")


def test_ctrl_c_prints_the_run_folder_to_resume(tmp_path, table_csv):
    config = _config(tmp_path, table_csv, "sigint", seed=3, model={"kind": "ffnn", "hidden": [8]},
                     fit={"method": "adam", "iterations": 1_000_000, "checkpoint_every": 5})
    run_dir = tmp_path / "runs" / "sigint"
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    process = subprocess.Popen(
        [sys.executable, "-m", "train", str(config)], cwd=REPO_ROOT, env=env, text=True,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        # a shell's background job ignores SIGINT; the console's own Ctrl-C is what is tested
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        deadline = time.monotonic() + 120
        while not (run_dir / "checkpoint.pt").is_file():
            assert process.poll() is None and time.monotonic() < deadline, "no checkpoint written"
            time.sleep(0.1)
        process.send_signal(signal.SIGINT)
        _, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 130
    assert _lines(err)[-1] == f"interrupted; continue with: python -m train --resume {run_dir}"
    assert "RUN_DIR" not in err
