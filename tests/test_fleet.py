"""Fleet mode (issue 14): manifests, the fleet table, the envelope, the Dask run with resume.

The default suite screens copies of one short flight (the short_final scenario, about 34 s) on a
one-worker local cluster; the generated JSBSim fleet (6 flights, one microburst), the 1-vs-2
worker comparison and the analyse stage are slow tests, on a fleet simulated once per module.
"""

from __future__ import annotations

import os
import warnings

import numpy as np
import pandas as pd
import pytest

from neurofuzzy.__main__ import main
from neurofuzzy.fleet.envelope import EnvelopeConfig, fleet_envelope
from neurofuzzy.fleet.manifest import load_flights
from neurofuzzy.fleet.run import result_path, run_fleet
from neurofuzzy.fleet.table import COLUMNS, RUN_COLUMNS, fleet_table, read_table
from neurofuzzy.pipeline.config import load_pipeline_config

# ----------------------------------------------------------------------------------------------
# manifests
# ----------------------------------------------------------------------------------------------


def _write(path, text):
    path.write_text(text)
    return path


def test_a_folder_is_one_flight_per_csv_file_named_by_its_stem(tmp_path):
    for name in ("b.csv", "a.csv", "notes.txt"):
        (tmp_path / name).write_text("x")
    flights = load_flights(tmp_path)
    assert [f.flight for f in flights] == ["a", "b"]
    assert flights[0].path == tmp_path / "a.csv" and flights[0].mapping is None


def test_a_manifest_gives_each_flight_its_facts_relative_to_its_folder(tmp_path):
    manifest = _write(tmp_path / "m.csv", "# fleet\nflight,path,mapping,aircraft,runway_heading_deg,field_elevation_ft\n"
                                          "X1,fdr/one.csv,neurofuzzy,737,53,12.5\n"
                                          "X2,/abs/two.csv,,,,\n")
    one, two = load_flights(manifest)
    assert (one.flight, one.path, one.mapping, one.aircraft) == ("X1", tmp_path / "fdr" / "one.csv", "neurofuzzy", "737")
    assert (one.runway_heading_deg, one.field_elevation_ft) == (53.0, 12.5)
    assert (two.path, two.mapping, two.runway_heading_deg) == (tmp_path.joinpath("/abs/two.csv"), None, None)
    # a folder holding a manifest.csv is that manifest
    (tmp_path / "manifest.csv").write_text(manifest.read_text())
    assert [f.flight for f in load_flights(tmp_path)] == ["X1", "X2"]


@pytest.mark.parametrize("text, message", [
    ("path,tail\na.csv,N1\n", r"m.csv line 1: unknown column\(s\) \['tail'\]"),
    ("flight,mapping\nA,neurofuzzy\n", r"m.csv line 1: no column path"),
    ("path,runway_heading_deg\na.csv,53\nb.csv,east\n", r"m.csv line 3: column runway_heading_deg: expected a number, got 'east'"),
    ("path,runway_heading_deg\na.csv,360\n", r"m.csv line 2: column runway_heading_deg: 360 deg is outside \[0, 360\)"),
    ("path,field_elevation_ft\na.csv,nan\n", r"m.csv line 2: column field_elevation_ft: nan ft is outside"),
    ("flight,path\nA,a.csv\nA,b.csv\n", r"m.csv line 3: column flight: 'A' is already the flight of .*m.csv line 2"),
    ("path\na.csv\n\nsub/a.csv\n", r"m.csv line 4: column flight: 'a' is already the flight"),
    ("flight,path\nA/1,a.csv\n", r"m.csv line 2: column flight: 'A/1' is not a flight name"),
    ("path,mapping\na.csv\n", r"m.csv line 2: 1 field\(s\), expected 2"),
    ("path\n,\n", r"m.csv line 2: 2 field\(s\), expected 1"),
    ("path,aircraft\na.csv,b747\n", r"m.csv line 2: column aircraft: aircraft config 'b747' does not exist"),
    ("path,mapping\na.csv,nomapping\n", r"m.csv line 2: column mapping: "),
    ("path\n", r"m.csv: the manifest lists no flight"),
])
def test_a_bad_manifest_is_one_error_naming_file_line_and_column(tmp_path, text, message):
    with pytest.raises(ValueError, match=message):
        load_flights(_write(tmp_path / "m.csv", text))


def test_a_missing_source_or_an_empty_folder_is_an_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="fleet source .*nothere does not exist"):
        load_flights(tmp_path / "nothere")
    with pytest.raises(ValueError, match=r"no FDR files \(\*.csv\) in this folder"):
        load_flights(tmp_path)


# ----------------------------------------------------------------------------------------------
# the envelope
# ----------------------------------------------------------------------------------------------


def _synthetic_derivatives(n_flights=8, outlier=None, rows=400, seed=0):
    """Derivatives along a path of known value: CNa = 5 + 0.1 alpha[deg] (+ a flight offset of
    0.1 sigma and noise), Cma = -1.2; flight ``outlier`` has CNa 1.5 times larger."""
    rng = np.random.default_rng(seed)
    tables = {}
    for i in range(n_flights):
        alpha = np.radians(rng.uniform(1.0, 7.0, rows))
        cna = 5.0 + 0.1 * np.degrees(alpha) + rng.normal(0.0, 0.1) + rng.normal(0.0, 0.05, rows)
        if i == outlier:
            cna = 1.5 * cna
        tables[f"F{i}"] = pd.DataFrame({
            "t": 0.25 * np.arange(rows), "alpha": alpha, "beta": np.radians(rng.uniform(-5.0, 5.0, rows)),
            "h_b": rng.uniform(0.1, 1.5, rows), "CNa": cna, "Cma": -1.2 + rng.normal(0.0, 0.05, rows)})
    return tables


def test_the_envelope_finds_a_planted_outlier_flight():
    tables = _synthetic_derivatives(outlier=5)
    found = fleet_envelope(tables, {f: "737" for f in tables})
    by_flight = found.flights.set_index("flight")
    # the planted flight: nearly every CNa bin outside, far outside; no other flight comes close
    mine = found.deviations[(found.deviations["flight"] == "F5") & (found.deviations["derivative"] == "CNa")]
    assert mine["outside"].mean() > 0.9 and (mine["z"] > 10).all()
    others = found.deviations[found.deviations["flight"] != "F5"]
    assert others["outside"].mean() < 0.02
    assert by_flight["max_abs_z"].idxmax() == "F5" and by_flight.loc["F5", "worst"].startswith("CNa at alpha")
    # its Cma is normal
    cma = found.deviations[(found.deviations["flight"] == "F5") & (found.deviations["derivative"] == "Cma")]
    assert not cma["outside"].any()
    # the envelope's median is the fleet's, not pulled to the outlier: CNa at 4..6 deg is 5.5 +- 0.1
    bin_ = found.envelope[(found.envelope["derivative"] == "CNa") & (found.envelope["alpha_lo_deg"] == 4.0)]
    assert np.allclose(bin_["median"], 5.5, atol=0.15)


def test_the_envelope_of_the_normal_flights_only_and_per_aircraft_type():
    tables = _synthetic_derivatives(n_flights=6, outlier=0)
    aircraft = {f: ("737" if i < 3 else "787-8") for i, f in enumerate(sorted(tables))}
    # with F0 not normal, the 737 envelope has only 2 flights: no envelope at min_flights 3
    found = fleet_envelope(tables, aircraft, normal=[f for f in tables if f != "F0"])
    assert set(found.envelope["aircraft"]) == {"787-8"}
    assert found.flights.set_index("flight").loc["F0", "compared"] == 0
    loose = fleet_envelope(tables, aircraft, normal=[f for f in tables if f != "F0"],
                           config=EnvelopeConfig(min_flights=2))
    f0 = loose.deviations[(loose.deviations["flight"] == "F0") & (loose.deviations["derivative"] == "CNa")]
    assert len(f0) and f0["outside"].all()


def test_envelope_config_and_input_errors():
    with pytest.raises(ValueError, match=r"EnvelopeConfig.alpha_bins_deg: expected at least 2 increasing edges"):
        EnvelopeConfig(alpha_bins_deg=(0.0, 0.0))
    with pytest.raises(ValueError, match=r"EnvelopeConfig.k_sigma"):
        EnvelopeConfig(k_sigma=0.0)
    tables = _synthetic_derivatives(n_flights=2)
    with pytest.raises(ValueError, match=r"no aircraft type for flight\(s\) \['F1'\]"):
        fleet_envelope(tables, {"F0": "737"})
    with pytest.raises(ValueError, match=r"flight F0: derivative table has no column\(s\) \['h_b'\]"):
        fleet_envelope({"F0": tables["F0"].drop(columns="h_b")}, {"F0": "737"})


# ----------------------------------------------------------------------------------------------
# the fleet table
# ----------------------------------------------------------------------------------------------


def test_the_config_digest_follows_the_contents_of_the_mapping_and_aircraft_files(tmp_path):
    """A resumed fleet redoes a flight when the mapping or aircraft file its config names is
    edited, though the config (which holds only their paths) is the same."""
    from dataclasses import replace

    from neurofuzzy.fleet.tasks import config_digest
    from neurofuzzy.flight.aircraft import AIRCRAFT_DIR
    from neurofuzzy.flight.fdr import MAPPING_DIR

    aircraft, mapping = tmp_path / "type.yaml", tmp_path / "layout.yaml"
    aircraft.write_text((AIRCRAFT_DIR / "737.yaml").read_text())
    mapping.write_text((MAPPING_DIR / "a330.yaml").read_text())
    config = load_pipeline_config(None)
    config = config.replace(record=replace(config.record, aircraft=str(aircraft), mapping=str(mapping)))
    digests = [config_digest(config, "screen")]
    assert config_digest(config, "screen") == digests[0]
    for path in (aircraft, mapping):
        path.write_text(path.read_text() + "\n# edited\n")
        digests.append(config_digest(config, "screen"))
    assert len(set(digests)) == 3


def test_the_fleet_table_has_one_schema_through_parquet(tmp_path):
    from neurofuzzy.fleet.table import write_table

    table = fleet_table([{"flight": "B", "status": "failed", "error": "bad"},
                         {"flight": "A", "status": "ok", "max_F_bar": 0.2, "n_exceedances": 1, "separable": True}])
    assert list(table.columns) == list(COLUMNS) and list(table["flight"]) == ["A", "B"]
    paths = write_table(table, tmp_path, "screen")
    back = read_table(paths["parquet"])
    pd.testing.assert_frame_equal(back, table)
    assert pd.read_csv(paths["csv"])["flight"].tolist() == ["A", "B"]
    with pytest.raises(ValueError, match=r"unknown column\(s\) \['tail'\]"):
        fleet_table([{"flight": "A", "tail": "N1"}])


# ----------------------------------------------------------------------------------------------
# the run: one short flight, copied
# ----------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def short_flight():
    from neurofuzzy.simulation import simulate

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fdr, _ = simulate("short_final")
    return fdr


@pytest.fixture(scope="module")
def scheduler():
    """One single-worker cluster for the module's runs (``run_fleet(scheduler=...)``, as
    ``--scheduler`` does): its worker starts once and keeps its imports."""
    from distributed import LocalCluster

    from neurofuzzy.fleet.run import WORKER_ENV

    with LocalCluster(n_workers=1, threads_per_worker=1, env=dict(WORKER_ENV), dashboard_address=None) as cluster:
        yield cluster.scheduler_address


def _folder(root, fdr, names):
    from neurofuzzy.flight.fdr import write_fdr

    root.mkdir(parents=True, exist_ok=True)
    for name in names:
        write_fdr(fdr, root / f"{name}.csv")
    return root


def _comparable(table):
    return table.drop(columns=list(RUN_COLUMNS))


def test_a_corrupt_file_is_reported_and_the_rest_complete_and_a_rerun_resumes(tmp_path, short_flight, scheduler):
    """One folder: two good copies of a flight and a truncated file. Interrupted after the
    first stored result, the rerun runs only the flights not stored; a third run runs nothing;
    a changed file, then a changed config, are redone."""
    source = _folder(tmp_path / "src", short_flight, ["A", "B"])
    (source / "C.csv").write_text((source / "A.csv").read_text()[:2500])
    flights = load_flights(source)
    out = tmp_path / "out"
    seen = []

    def interrupt(row):
        seen.append(row["flight"])
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_fleet(flights, out=out, scheduler=scheduler, on_result=interrupt)
    assert len(seen) == 1
    first = result_path(out, seen[0], "screen")
    stamp = first.stat().st_mtime_ns
    # the tables were written for what finished
    assert read_table(out / "fleet_screen.parquet")["flight"].tolist() == seen
    assert "not run yet" in (out / "report_screen.md").read_text()

    again = run_fleet(flights, out=out, scheduler=scheduler)
    assert again.skipped == seen and sorted(again.ran) == sorted({"A", "B", "C"} - set(seen))
    assert first.stat().st_mtime_ns == stamp
    table = again.table.set_index("flight")
    assert list(table["status"]) == ["ok", "ok", "failed"]
    assert table.loc["C", "failed_stage"] == "read" and "C.csv" in table.loc["C", "error"]
    assert table.loc["A", "n_exceedances"] == 0 and 0.0 < table.loc["A", "max_F_bar"] < 0.13
    assert table.loc["A", "aircraft"] == "737" and table.loc["A", "runway_heading_deg"] == pytest.approx(53.0)
    assert abs(table.loc["A", "crosswind_td_kt"]) > 10  # the short final's crosswind jump at touchdown
    pd.testing.assert_series_equal(_comparable(again.table).iloc[0].drop(["flight", "path"]),
                                   _comparable(again.table).iloc[1].drop(["flight", "path"]), check_names=False)
    report = (out / "report_screen.md").read_text()
    assert "## Failed flights" in report and "| C |" in report and "not run yet" not in report

    assert run_fleet(flights, out=out, scheduler=scheduler).ran == []
    # a changed file is redone, and so is every flight under a changed config (but the failed
    # flight only with retry_failed)
    fdr = short_flight.copy()
    fdr.attrs = {**short_flight.attrs, "note": "re-decoded"}
    _folder(source, fdr, ["B"])
    assert run_fleet(flights, out=out, scheduler=scheduler).ran == ["B"]
    config = load_pipeline_config(None, ["windshear.threshold=0.05"])
    changed = run_fleet(flights, config, out=out, scheduler=scheduler)
    assert sorted(changed.ran) == ["A", "B", "C"]
    assert (changed.table.set_index("flight").loc[["A", "B"], "F_bar_threshold"] == 0.05).all()


def test_the_fleet_command_prints_the_dashboard_and_errors_in_one_line(tmp_path, short_flight, capsys):
    source = _folder(tmp_path / "src", short_flight, ["A"])
    out = tmp_path / "out"
    assert main(["fleet", str(source), "--out", str(out), "--workers", "1"]) == 0
    printed = capsys.readouterr().out
    assert "Dask dashboard: http" in printed and "1 ok, 0 failed; 0 with an F-bar exceedance" in printed
    assert (out / "fleet_screen.parquet").is_file() and (out / "fleet_screen.csv").is_file()
    assert main(["fleet", str(source), "--out", str(out)]) == 0
    assert "0 to run, 1 finished before (skipped)" in capsys.readouterr().out
    bad = _write(tmp_path / "m.csv", "path,runway_heading_deg\nA.csv,north\n")
    assert main(["fleet", str(bad), "--out", str(tmp_path / "o2")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"fleet: {bad} line 2: column runway_heading_deg: expected a number, got 'north'"]
    assert main(["fleet", str(source), "--flights", "Z", "--out", str(out)]) == 2
    assert "--flights: ['Z'] not in the source" in capsys.readouterr().err
    assert main(["simulate-fleet", "0", "--out", str(tmp_path / "sim")]) == 2
    assert capsys.readouterr().err.strip() == "simulate-fleet: N must be a positive number of flights, got 0"


def test_the_fleet_scenarios_are_seeded_with_a_few_microbursts():
    from neurofuzzy.fleet.simulate import fleet_scenarios

    fleet = fleet_scenarios(16, seed=3)
    kinds = [f.story["kind"] for f in fleet]
    assert kinds.count("microburst") == 2
    # a mix of aircraft types among the normal flights (each type gets its own envelope)
    assert {f.story["aircraft"] for f in fleet if f.story["kind"] == "normal"} == {"737", "787-8"}
    assert [f.story for f in fleet] == [f.story for f in fleet_scenarios(16, seed=3)]
    # flight k does not depend on the fleet size
    assert fleet_scenarios(6, seed=3)[0].story["seed"] == fleet[0].story["seed"]
    for flight in fleet:
        assert bool(flight.scenario.wind.microbursts) == (flight.story["kind"] == "microburst")
        assert not flight.scenario.pilot.excitation  # no doublets added
        assert flight.scenario.recorder["seed"] == flight.story["seed"]


# ----------------------------------------------------------------------------------------------
# slow: a generated JSBSim fleet
# ----------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def fleet(tmp_path_factory):
    from neurofuzzy.fleet.simulate import simulate_fleet

    out = tmp_path_factory.mktemp("fleet")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        manifest = simulate_fleet(6, out, seed=0)
    return manifest, pd.read_csv(out / "stories.csv")


@pytest.fixture(scope="module")
def screened(fleet, tmp_path_factory):
    manifest, _ = fleet
    out = tmp_path_factory.mktemp("screen")
    return run_fleet(load_flights(manifest), out=out, n_workers=2, dashboard_address=None)


@pytest.mark.slow
def test_the_screen_flags_exactly_the_microburst_flight(fleet, screened):
    _, stories = fleet
    assert len(stories) == 6 and (stories["kind"] == "microburst").sum() == 1
    assert (stories["sink_rate_fps"] < 10.0).all(), stories[["flight", "sink_rate_fps"]]  # every flight lands
    burst = stories.loc[stories["kind"] == "microburst", "flight"].item()
    # the answer key agrees: only the microburst's true wind exceeds the threshold
    assert stories.loc[stories["truth_exceeds"], "flight"].tolist() == [burst]
    table = screened.table
    assert (table["status"] == "ok").all(), table[["flight", "error"]]
    assert table.loc[table["n_exceedances"] > 0, "flight"].tolist() == [burst]
    row = table.set_index("flight").loc[burst]
    truth = stories.set_index("flight").loc[burst, "truth_max_F_bar"]
    assert row["max_F_bar"] == pytest.approx(truth, abs=0.05)
    assert 200.0 < row["height_max_F_bar_ft"] < 1000.0 and row["before_touchdown_max_F_bar_s"] > 10.0
    assert burst in (screened.out / "report_screen.md").read_text().split("## Distributions")[0]


@pytest.mark.slow
def test_one_and_two_workers_give_the_same_tables(fleet, screened, tmp_path):
    manifest, _ = fleet
    one = run_fleet(load_flights(manifest), out=tmp_path / "one", n_workers=1, dashboard_address=None)
    assert sorted(one.ran) == sorted(screened.ran)
    assert screened.n_workers == 2 and one.n_workers == 1
    assert screened.table["worker"].nunique() == 2  # both workers did work
    pd.testing.assert_frame_equal(_comparable(one.table), _comparable(screened.table))


@pytest.mark.slow
def test_the_analyse_stage_runs_the_whole_analyse_and_builds_the_envelope(fleet, tmp_path):
    manifest, stories = fleet
    flights = [f for f in load_flights(manifest) if f.flight in set(stories["flight"][:3])]
    config = load_pipeline_config(None, ["ensembles.flm_members=2", "ensembles.ffnn_members=2",
                                         "models.ffnn.fit.iterations=20"])
    run = run_fleet(flights, config, stage="analyse", out=tmp_path, n_workers=2, dashboard_address=None,
                    envelope=EnvelopeConfig(min_flights=2, min_rows=3))
    table = run.table
    assert (table["status"] == "ok").all(), table[["flight", "failed_stage", "error"]]
    for row in table.itertuples():
        assert os.path.isfile(row.report) and row.derivative_rows > 0
        derivatives = pd.read_parquet(tmp_path / "derivatives" / f"{row.flight}.parquet")
        assert {"t", "alpha", "beta", "h_b", "CNa", "Cma", "CYb", "Cnb"} <= set(derivatives.columns)
        assert len(list((tmp_path / "flights" / row.flight / "models").glob("*/model.pt"))) == 12
    assert len(run.envelope.envelope) > 0 and (tmp_path / "envelope.parquet").is_file()
    assert set(run.envelope.flights["flight"]) == set(table["flight"])
    assert "## Fleet envelope" in (tmp_path / "report_analyse.md").read_text()
