"""``python -m neurofuzzy process``: FDR file -> state.csv, processed.csv, table2_wind.csv, Figs. 1-3."""

import argparse
import warnings

import numpy as np
import pandas as pd
import pytest

from neurofuzzy._paths import CONFIG_DIR
from neurofuzzy.commands import process
from neurofuzzy.flight.coefficients import PROCESSED_COLUMNS, coefficient_r2
from neurofuzzy.flight.compat import STATE_COLUMNS
from neurofuzzy.flight.fdr import write_fdr
from neurofuzzy.simulation.simulate import simulate

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _parse(argv):
    parser = argparse.ArgumentParser(prog="python -m neurofuzzy")
    process.add_parser(parser.add_subparsers(dest="command"))
    return parser.parse_args(argv)


@pytest.fixture(scope="module")
def short_final(tmp_path_factory):
    folder = tmp_path_factory.mktemp("short_final")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fdr, truth = simulate("short_final")
    return write_fdr(fdr, folder / "short_final.csv"), truth


@pytest.fixture(scope="module")
def processed_run(short_final, tmp_path_factory):
    path, truth = short_final
    out = tmp_path_factory.mktemp("out")
    args = _parse(["process", str(path), "--aircraft", str(CONFIG_DIR / "aircraft" / "737.yaml"), "--out", str(out)])
    return process.run(args), out, truth


def test_process_writes_the_tables_and_figures(processed_run, capsys):
    rc, out, _ = processed_run
    assert rc == 0
    state = pd.read_csv(out / "state.csv")
    processed = pd.read_csv(out / "processed.csv")
    assert list(processed.columns) == list(PROCESSED_COLUMNS)
    assert set(STATE_COLUMNS) <= set(state.columns)
    # one row per accelerometer sample inside the state's span, 4 Hz; the state at 8 Hz
    assert state["t"].iloc[0] <= processed["t"].iloc[0] and processed["t"].iloc[-1] <= state["t"].iloc[-1]
    np.testing.assert_allclose(np.diff(processed["t"]), 0.25)
    np.testing.assert_allclose(np.diff(state["t"]), 0.125)
    assert 2 * len(processed) <= len(state) + 2
    assert processed[["Cx", "Cy", "CN", "Cl", "Cm", "Cn"]].iloc[[0, -1]].notna().all().all()
    assert processed["airborne"].dtype == bool and 0 < processed["airborne"].sum() < len(processed)
    table2 = pd.read_csv(out / "table2_wind.csv")
    assert {"t_rel", "WS_est_kt", "WD_est_deg", "Wx_est_kt", "Wy_est_kt"} <= set(table2.columns)
    assert table2["t_rel"].max() >= 0.0 >= table2["t_rel"].min()
    for name in ("fig1_flight_data.png", "fig2_trajectory.png", "fig3_heading.png"):
        data = (out / name).read_bytes()
        assert data.startswith(PNG_SIGNATURE) and len(data) > 20_000, name


def test_processed_coefficients_follow_the_truth(processed_run):
    """Short final (30 s at 4/8/1 Hz): the well-determined coefficients track the truth."""
    _, out, truth = processed_run
    processed = pd.read_csv(out / "processed.csv")
    scores = coefficient_r2(processed, truth)
    assert scores["CN"] > 0.8 and scores["Cy"] > 0.8, scores
    assert scores["n_rows"] > 100


def test_missing_file_reports_and_fails(tmp_path, capsys):
    rc = process.run(_parse(["process", str(tmp_path / "nothing.csv"), "--out", str(tmp_path / "o")]))
    assert rc == 2
    assert "nothing.csv" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_bad_option_is_rejected(short_final, tmp_path, capsys):
    path, _ = short_final
    rc = process.run(_parse(["process", str(path), "--out", str(tmp_path), "--harmonic-window", "0"]))
    assert rc == 2
    assert "HarmonicFit.window must be positive" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        _parse(["process", str(path), "--out", str(tmp_path), "--k1-convention", "half"])
