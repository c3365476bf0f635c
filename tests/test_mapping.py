"""Mapping features of read_fdr: channels at their own instants, the flap table, the facts about
the flight (runway, field elevation, magnetic variation, touchdown, aircraft type), an optional
pressure altitude; and the bad files of issue 12 (truncated last line, duplicated column, times
past 1000 s)."""

import math
import warnings

import numpy as np
import pandas as pd
import pytest
import yaml

from conftest import A330_CLIMB
from neurofuzzy.config import ConfigError
from neurofuzzy.errors import DataWarning
from neurofuzzy.flight import read_fdr, write_fdr
from neurofuzzy.flight.aircraft import check_aircraft_type, types_match
from neurofuzzy.flight.fdr import MANDATORY_CHANNELS, FDRMapping
from neurofuzzy.flight.trajectory import gps_positions
from neurofuzzy.simulation.recorder import record
from _neutral_layout import MAGNETIC_VARIATION_DEG, neutral_layout
from test_recorder import synthetic_truth

FT = 0.3048
KT = 1852.0 / 3600.0
FIELD_FT = 30.0 / FT  # synthetic_truth: h_radio = h_p - 30 m, the field is 30 m up


@pytest.fixture(scope="module")
def truth():
    return synthetic_truth(duration=40.0)


@pytest.fixture(scope="module")
def neutral(truth, tmp_path_factory):
    """The neutral layout written as a plain CSV (no meta line) and its mapping as a YAML file."""
    folder = tmp_path_factory.mktemp("neutral")
    table, mapping = neutral_layout(truth, field_elevation_ft=FIELD_FT)
    table.to_csv(folder / "flight.csv", index=False, na_rep="NaN")
    (folder / "mapping.yaml").write_text(yaml.safe_dump(mapping, sort_keys=False))
    return folder / "flight.csv", folder / "mapping.yaml", table, mapping


def _quiet(function, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("error", DataWarning)  # a clean recording reads without warnings
        return function(*args, **kwargs)


# ---------------------------------------------------------------------------------------------
# a neutral decoded layout
# ---------------------------------------------------------------------------------------------


def test_neutral_layout_reads_through_its_mapping(neutral, truth):
    path, mapping_path, table, _ = neutral
    rec = _quiet(read_fdr, path, mapping_path, aircraft="737")
    assert set(MANDATORY_CHANNELS) <= set(rec.names)
    # facts from the mapping, in SI, and where each came from
    assert rec.meta["runway_heading"] == pytest.approx(truth.attrs["runway_heading"])
    assert rec.meta["field_elevation"] == pytest.approx(30.0)
    assert rec.meta["touchdown_time"] == pytest.approx(35.0)
    assert rec.meta["magnetic_variation"] == pytest.approx(math.radians(MAGNETIC_VARIATION_DEG))
    assert rec.meta["aircraft_type"] == "737" and rec.meta["aircraft_check"] == "match"
    assert set(rec.meta["provenance"].values()) == {"mapping"}
    # the magnetic heading + variation is the true heading: the recorder's 0.35-deg LSB and noise
    psi_true = np.interp(rec["psi"].t, truth["t"], truth["psi"])
    assert np.max(np.abs(np.angle(np.exp(1j * (rec["psi"].values - psi_true))))) < math.radians(0.5)
    # the normalised flap through the 737's table: 30 deg is 0.875 exactly
    np.testing.assert_allclose(rec["df"].values, math.radians(30.0))
    assert "through the flap_table of JSBSim Boeing 737" in rec["df"].source


def test_gps_fixes_at_different_instants_are_paired(neutral):
    path, mapping_path, table, _ = neutral
    rec = _quiet(read_fdr, path, mapping_path, aircraft="737")
    lat_t = table.loc[table["GPS_LAT"].notna(), "TIME"].to_numpy()
    lon_t = table.loc[table["GPS_LON"].notna(), "TIME"].to_numpy()
    np.testing.assert_allclose(lat_t[:3], [0.75, 1.75, 2.75])
    np.testing.assert_allclose(lon_t[:3], [0.875, 1.875, 2.875])
    # lat at its own instants inside lon's span; lon linearly interpolated there
    np.testing.assert_array_equal(rec["lat"].t, rec["lon"].t)
    np.testing.assert_array_equal(rec["lat"].t, lat_t[(lat_t >= lon_t[0]) & (lat_t <= lon_t[-1])])
    expected = np.interp(rec["lon"].t, lon_t, np.radians(table["GPS_LON"].dropna().to_numpy()))
    np.testing.assert_allclose(rec["lon"].values, expected, rtol=1e-12)
    t, x_n, _ = gps_positions(rec)  # was "record: lat and lon have no common finite sample"
    assert len(t) == len(rec["lat"]) and np.all(np.isfinite(x_n))


def test_longitude_interpolation_is_exact_for_a_linear_track_across_the_date_line():
    t = np.arange(0.0, 20.0, 0.125)
    frame = _tiny_frame(t)
    on_lat = np.isclose(np.mod(t - 0.75, 1.0), 0.0)
    on_lon = np.isclose(np.mod(t - 0.875, 1.0), 0.0)
    frame["LAT"] = np.where(on_lat, 10.0 + 0.001 * t, np.nan)
    frame["LON"] = np.where(on_lon, np.angle(np.exp(1j * np.radians(179.99 + 0.002 * t)), deg=True), np.nan)
    rec = read_fdr(frame, _tiny_mapping(lat={"column": "LAT", "unit": "deg"}, lon={"column": "LON", "unit": "deg"}))
    np.testing.assert_allclose(rec["lon"].t, np.arange(1.75, 20.0, 1.0))  # lat 0.75 precedes lon 0.875
    exact = np.angle(np.exp(1j * np.radians(179.99 + 0.002 * rec["lon"].t)))
    np.testing.assert_allclose(rec["lon"].values, exact, atol=1e-12)
    assert "interpolated linearly to the lat instants" in rec["lon"].source


def test_a_pair_is_not_formed_across_a_gap_of_its_second_column():
    t = np.arange(0.0, 30.0, 0.5)
    frame = _tiny_frame(t)
    frame["L"] = np.where(t % 1 == 0, 2.0, np.nan)
    frame["R"] = np.where((t % 1 == 0.5) & ((t < 10) | (t > 20)), 4.0, np.nan)  # R missing 10..20 s
    with pytest.warns(DataWarning, match=r"channel alpha .*gap"):
        rec = read_fdr(frame, _tiny_mapping(alpha={"columns": ["L", "R"], "combine": "mean", "unit": "deg"}))
    inside = (rec["alpha"].t > 10.0) & (rec["alpha"].t < 20.0)
    assert not inside.any()  # no interpolation over the 10-s hole in R
    np.testing.assert_allclose(rec["alpha"].values, math.radians(3.0))


# ---------------------------------------------------------------------------------------------
# the flap table
# ---------------------------------------------------------------------------------------------


def test_normalised_and_detent_flap_through_the_flap_table():
    t = np.arange(0.0, 6.0)
    frame = _tiny_frame(t)
    frame["FLAP"] = [0.0, 0.125, 0.8125, 0.875, 1.0, 0.5]
    flap = {"df": {"column": "FLAP", "unit": "-", "lookup": "flap_table"}}
    rec = read_fdr(frame, _tiny_mapping(**flap), aircraft="737")
    np.testing.assert_allclose(np.degrees(rec["df"].values), [0.0, 1.0, 27.5, 30.0, 40.0, 10.0])
    # the A330's lever detents CONF 0, 1, 1+F, 2, 3, FULL
    frame["FLAP"] = [0, 1, 2, 3, 4, 5]
    rec = read_fdr(frame, _tiny_mapping(**flap), aircraft="a330", allow_aircraft_mismatch=True)
    np.testing.assert_allclose(np.degrees(rec["df"].values), [0.0, 0.0, 8.0, 14.0, 22.0, 32.0])
    with pytest.raises(ValueError, match=r"channel df .*flap_table's range \[0, 5\], first 6"):
        frame["FLAP"] = [0, 1, 2, 3, 4, 6]
        read_fdr(frame, _tiny_mapping(**flap), aircraft="a330", allow_aircraft_mismatch=True)
    with pytest.raises(ValueError, match="read through the aircraft's flap_table: pass aircraft="):
        read_fdr(frame, _tiny_mapping(**flap))
    with pytest.raises(ConfigError, match=r"channels.df.unit '-' converts to -, expected a unit of rad "
                                          r"\(a normalised or detent flap: add 'lookup: flap_table'"):
        FDRMapping.from_dict(_tiny_mapping(df={"column": "FLAP", "unit": "-"}))
    with pytest.raises(ConfigError, match="channels.theta.lookup: 'lookup: flap_table' applies to channel df only"):
        FDRMapping.from_dict(_tiny_mapping(theta={"column": "theta", "unit": "-", "lookup": "flap_table"}))


# ---------------------------------------------------------------------------------------------
# facts about the flight: argument > mapping > the file's own meta
# ---------------------------------------------------------------------------------------------


def test_facts_come_from_the_argument_then_the_mapping_then_the_file(truth, tmp_path):
    own = record(truth)
    path = write_fdr(own, tmp_path / "own.csv")  # first line: runway heading 53 deg, touchdown 35 s
    rec = _quiet(read_fdr, path)
    assert rec.meta["runway_heading"] == pytest.approx(math.radians(53.0))
    assert rec.meta["provenance"] == {"runway_heading": "file", "touchdown_time": "file", "magnetic_variation": "mapping"}
    mapping = yaml.safe_load(_builtin("neurofuzzy").read_text())
    mapping["runway"] = {"heading_deg": 56.0, "heading_reference": "magnetic", "field_elevation_ft": 100.0}
    mapping["magnetic_variation_deg"] = -3.0
    mapping["touchdown_time_s"] = 30.0
    rec = _quiet(read_fdr, path, mapping)
    assert rec.meta["runway_heading"] == pytest.approx(math.radians(53.0))  # 56 magnetic - 3
    assert rec.meta["field_elevation"] == pytest.approx(100.0 * FT)
    assert rec.meta["touchdown_time"] == 30.0 and rec.meta["provenance"]["touchdown_time"] == "mapping"
    rec = _quiet(read_fdr, path, mapping, runway_heading_deg=233.0, field_elevation_ft=-50.0, touchdown_time_s=31.5,
                 magnetic_variation_deg=2.0)
    assert rec.meta["runway_heading"] == pytest.approx(math.radians(233.0))
    assert rec.meta["field_elevation"] == pytest.approx(-50.0 * FT)
    assert rec.meta["touchdown_time"] == 31.5 and rec.meta["magnetic_variation"] == pytest.approx(math.radians(2.0))
    assert set(rec.meta["provenance"].values()) == {"argument"}


def test_bad_facts_are_errors_naming_them(truth, tmp_path):
    own = record(truth)
    with pytest.raises(ValueError, match=r"touchdown time 500 s \(argument\) is outside the record's time span 0..40 s"):
        read_fdr(own, touchdown_time_s=500.0)
    with pytest.raises(TypeError, match="runway_heading_deg must be a finite number or None, got '53'"):
        read_fdr(own, runway_heading_deg="53")
    with pytest.raises(ValueError, match=r"field_elevation_ft = 40000.0 is outside \[-2000, 16000\]"):
        read_fdr(own, field_elevation_ft=40000.0)
    bad = _tiny_mapping()
    bad["runway"] = {"heading": 53.0}
    with pytest.raises(ConfigError, match=r"^mapping: runway.heading: unknown key; runway takes \['field_elevation_ft', 'heading_deg'"):
        FDRMapping.from_dict(bad)
    bad["runway"] = {"field_elevation_ft": "600 ft"}
    with pytest.raises(ConfigError, match="runway.field_elevation_ft: expected float or null, got '600 ft'"):
        FDRMapping.from_dict(bad)
    bad["runway"] = {"heading_deg": 53.0, "heading_reference": "magnetic"}
    with pytest.raises(ConfigError, match="heading_reference 'magnetic' needs magnetic_variation_deg"):
        FDRMapping.from_dict(bad)
    frame = _tiny_frame(np.arange(10.0))
    frame["HDG"] = 10.0
    with pytest.raises(ValueError, match="channel psi is a magnetic heading .* the magnetic variation is unknown"):
        read_fdr(frame, _tiny_mapping(psi={"column": "HDG", "unit": "deg", "heading": "magnetic"}))


def test_mapping_file_errors_name_the_file(tmp_path):
    broken = tmp_path / "broken.yaml"
    broken.write_text("name: x\nchannels: [a, b\n")
    with pytest.raises(ConfigError, match=r"FDR mapping '.*broken.yaml' is not valid YAML"):
        read_fdr(_tiny_frame(np.arange(5.0)), broken)
    typo = tmp_path / "typo.yaml"
    typo.write_text(yaml.safe_dump({**_tiny_mapping(), "touchdown_time": 3.0}))
    with pytest.raises(ConfigError, match=r"typo.yaml: touchdown_time: unknown key; _MappingFile takes \['aircraft_type', 'channels'"):
        read_fdr(_tiny_frame(np.arange(5.0)), typo)


# ---------------------------------------------------------------------------------------------
# an optional pressure altitude
# ---------------------------------------------------------------------------------------------


def test_pressure_altitude_from_radio_height_and_field_elevation(truth):
    table, mapping = neutral_layout(truth, field_elevation_ft=FIELD_FT)
    full = _quiet(read_fdr, table, mapping, aircraft="737")
    table, mapping = neutral_layout(truth, field_elevation_ft=FIELD_FT, pressure_altitude=False)
    with pytest.warns(DataWarning, match=r"no pressure altitude h_p recorded: h_p = field elevation 98 ft \+ radio height"):
        rec = read_fdr(table, mapping, aircraft="737")
    assert rec["h_p"].source.startswith("derived: field elevation 98 ft + radio height")
    # synthetic_truth's radio height is h_p - 30 m: the derived h_p is the recorded one within the
    # channels' LSBs (1 ft radio, 4 ft pressure altitude) and noise
    recorded = np.interp(rec["h_p"].t, full["h_p"].t, full["h_p"].values)
    assert np.sqrt(np.mean((rec["h_p"].values - recorded) ** 2)) < 1.5
    # TAS from CAS with it: within 0.02 m/s of the TAS with the recorded pressure altitude
    np.testing.assert_array_equal(rec["V_a"].t, full["V_a"].t)
    assert np.max(np.abs(rec["V_a"].values - full["V_a"].values)) < 0.02
    # the field elevation as an argument does the same; without any, no h_p and no TAS from CAS
    del mapping["runway"]["field_elevation_ft"]
    with pytest.warns(DataWarning, match="no pressure altitude h_p recorded"):
        again = read_fdr(table, mapping, aircraft="737", field_elevation_ft=FIELD_FT)
    np.testing.assert_allclose(again["h_p"].values, rec["h_p"].values)
    assert again.meta["provenance"]["field_elevation"] == "argument"
    with pytest.warns(DataWarning, match="no pressure altitude h_p and no field elevation"):
        with pytest.raises(ValueError, match=r"V_a from CAS needs channel\(s\) \['h_p'\], which the record lacks"):
            read_fdr(table, mapping, aircraft="737")


def test_pressure_altitude_from_gps_height(truth):
    table, mapping = neutral_layout(truth, field_elevation_ft=FIELD_FT, pressure_altitude=False)
    del mapping["runway"]["field_elevation_ft"]
    del mapping["channels"]["h_radio"]
    gps = table["RAD_ALT"] + 30.0 / FT  # a GPS height: the radio height + the field
    table = table.drop(columns=["RAD_ALT"]).assign(GPS_ALT=gps)
    mapping["channels"]["h_gps"] = {"column": "GPS_ALT", "unit": "ft"}
    with pytest.warns(DataWarning, match=r"h_p = GPS height \(40 samples\)"):
        rec = read_fdr(table, mapping, aircraft="737")
    np.testing.assert_allclose(rec["h_p"].values, gps.dropna().to_numpy() * FT)


# ---------------------------------------------------------------------------------------------
# the aircraft type
# ---------------------------------------------------------------------------------------------


def test_type_names_match_by_family_and_variant():
    assert types_match("A330", "A330-300") and types_match("a330-300", "A330-300")
    assert types_match("A330-300", "A330") and types_match(" 787-8 ", "787-8")
    assert not types_match("A330-200", "A330-300") and not types_match("737", "787-8")
    assert not types_match("A33", "A330-300")


@pytest.mark.skipif(not (A330_CLIMB / "a330_climb_fdr.csv").is_file(), reason="shared A330 sample not available")
def test_a330_record_with_the_737_config_is_an_error():
    csv = A330_CLIMB / "a330_climb_fdr.csv"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataWarning)  # the radio height wraps (documented)
        with pytest.raises(ValueError, match=r"of aircraft type 'A330' \(mapping 'a330'\), but the aircraft config "
                                             r".*737.yaml is of type '737' .*--allow-aircraft-mismatch"):
            read_fdr(csv, "a330", aircraft="737")
        rec = read_fdr(csv, "a330", aircraft="a330")
        assert rec.meta["aircraft_check"] == "match"
        with pytest.warns(DataWarning, match="processing anyway"):
            assert read_fdr(csv, "a330", aircraft="737", allow_aircraft_mismatch=True).meta["aircraft_check"] == "mismatch allowed"
    # the same check as a function, for a record read without an aircraft
    with pytest.raises(ValueError, match="is of type '787-8'"):
        check_aircraft_type(rec, "787-8")
    assert check_aircraft_type(rec, "a330") == "match"
    rec.meta.pop("aircraft_type")
    assert check_aircraft_type(rec, "787-8") is None  # nothing to check


def test_a_simulated_record_carries_its_aircraft_type_and_field(truth, tmp_path):
    simulated = truth.copy()
    simulated.attrs.update(aircraft_type="737", field_elevation=30.0)  # as simulate() sets them
    path = write_fdr(record(simulated), tmp_path / "sim.csv")
    rec = _quiet(read_fdr, path, aircraft="737")
    assert rec.meta["aircraft_type"] == "737" and rec.meta["field_elevation"] == 30.0
    assert rec.meta["provenance"]["aircraft_type"] == "file" and rec.meta["aircraft_check"] == "match"
    with pytest.raises(ValueError, match="of aircraft type '737' .* is of type '787-8'"):
        read_fdr(path, aircraft="787-8")


# ---------------------------------------------------------------------------------------------
# issue 12: truncated and malformed files, times past 1000 s
# ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def own_file(truth, tmp_path_factory):
    return write_fdr(record(truth), tmp_path_factory.mktemp("own") / "own.csv")


def test_truncated_last_line_is_left_out_with_a_warning(own_file, tmp_path):
    lines = own_file.read_text().splitlines()
    full = _quiet(read_fdr, own_file)
    cut = tmp_path / "cut.csv"
    fields = lines[-1].split(",")
    fields[3] = "0."  # the a_N column (a_N_g), cut in the middle of its number
    cut.write_text("\n".join(lines[:-1] + [",".join(fields[:4])]))  # no trailing newline either
    with pytest.warns(DataWarning, match=rf"FDR file .*cut.csv: line {len(lines)} \(the last\) has 4 of the header's "
                                         rf"29 fields: a truncated file; that row is left out"):
        rec = read_fdr(cut)
    assert len(rec.time) == len(full.time) - 1 and rec.time[-1] == full.time[-2]
    assert rec["a_N"].values.min() > 5.0  # the 0 g of the cut line is not a sample
    middle = tmp_path / "middle.csv"
    middle.write_text("\n".join(lines[:10] + [",".join(lines[10].split(",")[:7])] + lines[11:]) + "\n")
    with pytest.raises(ValueError, match=r"middle.csv: 1 row\(s\) with fewer fields than the header's 29: line 11 \(7 fields\)"):
        read_fdr(middle)


def test_duplicated_column_name_is_an_error(own_file, tmp_path, truth):
    text = own_file.read_text().split("\n")
    text[1] = text[1].replace("a_y_g", "a_x_g")
    dup = tmp_path / "dup.csv"
    dup.write_text("\n".join(text))
    with pytest.raises(ValueError, match=r"dup.csv: column name 'a_x_g' appears twice \(columns 2 and 3 of the header\)"):
        read_fdr(dup)
    frame = record(truth).rename(columns={"a_y_g": "a_x_g"})
    with pytest.raises(ValueError, match="<DataFrame>: column name 'a_x_g' appears twice"):
        read_fdr(frame)


@pytest.fixture(scope="module")
def late_truth():
    """The synthetic flight 980 s and one 120-Hz step later in the record's clock: its times pass
    1000 s, where 10 significant digits lose one decimal (the old writer's steps jump by 0.3 us)."""
    truth = synthetic_truth(duration=40.0)
    truth["t"] = truth["t"] + 980.0 + 1.0 / 120.0
    truth.attrs["touchdown_time"] += 980.0 + 1.0 / 120.0
    return truth


def test_write_fdr_writes_times_exactly_on_their_grid(late_truth, tmp_path):
    table = record(late_truth)
    path = write_fdr(table, tmp_path / "late.csv")
    rec = _quiet(read_fdr, path)
    np.testing.assert_array_equal(rec.time, table["t_s"].to_numpy())
    np.testing.assert_array_equal(rec["a_x"].t, table.loc[table["a_x_g"].notna(), "t_s"].to_numpy())
    # what %.10g made of them (the old writer): off the grid by up to 0.3 us
    ten_digits = np.array([float(f"{t:.10g}") for t in table["t_s"]])
    assert np.max(np.abs(ten_digits - table["t_s"].to_numpy())) > 1e-7


def _processed(source):
    from neurofuzzy.errors import FilterWarning, ObservabilityWarning
    from neurofuzzy.flight.coefficients import extract_coefficients
    from neurofuzzy.flight.compat import reconstruct

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", (DataWarning, FilterWarning, ObservabilityWarning))
        rec = read_fdr(source)
        return extract_coefficients(reconstruct(rec), rec)


@pytest.mark.parametrize("writer", ["write_fdr", "ten digits"])
def test_records_past_1000_s_give_the_coefficients_of_the_same_flight_earlier(late_truth, tmp_path, writer):
    table = record(late_truth)
    path = write_fdr(table, tmp_path / "late.csv")
    if writer == "ten digits":  # the old writer: every column with %.10g, first-line meta as before
        meta = path.read_text().splitlines()[0]
        path.write_text(meta + "\n" + table.to_csv(index=False, na_rep="NaN", float_format="%.10g"))
    late = _processed(path)  # was "row_times 'a_x': its samples inside the state's span are not uniform"
    early_truth = late_truth.copy()  # the same flight 980 s earlier (the same phase to the 8-Hz grid)
    early_truth["t"] = late_truth["t"] - 980.0
    early_truth.attrs["touchdown_time"] -= 980.0
    early = _processed(record(early_truth))
    assert len(late) == len(early) > 100
    np.testing.assert_allclose(late["t"] - early["t"], 980.0, atol=1e-6)
    for column in ("Cx", "Cy", "CN", "Cl", "Cm", "Cn"):
        np.testing.assert_allclose(late[column], early[column], atol=1e-4, err_msg=column)


# ---------------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------------


def _builtin(name):
    from neurofuzzy.flight.fdr import MAPPING_DIR

    return MAPPING_DIR / f"{name}.yaml"


def _tiny_frame(t):
    frame = pd.DataFrame({"time": t})
    wiggle = np.sin(0.3 * t)
    for name in MANDATORY_CHANNELS:
        frame[name] = 1.0 + 0.1 * wiggle
    return frame


_TINY_UNITS = {
    "a_x": "g", "a_y": "g", "a_N": "g", "theta": "deg", "phi": "deg", "psi": "deg", "V_G": "kt",
    "drift": "deg", "hdot": "ft/min", "alpha": "deg", "V_a": "kt", "de": "deg", "da": "deg", "dr": "deg",
}


def _tiny_mapping(**changes):
    channels = {n: {"column": n, "unit": _TINY_UNITS[n]} for n in MANDATORY_CHANNELS}
    channels.update(changes)
    return {"name": "tiny", "time": {"column": "time", "unit": "s"}, "channels": channels}
