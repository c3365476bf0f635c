"""FDR files: the project's own format (round trip), mapping configs, and every bad input."""

import math
import warnings

import numpy as np
import pandas as pd
import pytest

from neurofuzzy.errors import DataWarning
from neurofuzzy.flight import read_fdr, write_fdr
from neurofuzzy.simulation import record
from neurofuzzy.flight.fdr import (
    MANDATORY_CHANNELS,
    OPTIONAL_CHANNELS,
    Channel,
    FDRMapping,
    FDRRecord,
    ValidationConfig,
    load_mapping,
)
from test_recorder import synthetic_truth

KT = 1852.0 / 3600.0


@pytest.fixture(scope="module")
def table():
    return record(synthetic_truth(duration=40.0))


@pytest.fixture(scope="module")
def written(table, tmp_path_factory):
    return write_fdr(table, tmp_path_factory.mktemp("fdr") / "fdr.csv")


def _read(source, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("error", DataWarning)  # a clean recording reads without warnings
        return read_fdr(source, **kwargs)


def test_round_trip_file_equals_frame(table, written):
    from_file, from_frame = _read(written), _read(table)
    assert from_file.names == from_frame.names == list(load_mapping("neurofuzzy").channels)
    for name in from_frame.names:
        np.testing.assert_array_equal(from_file[name].t, from_frame[name].t)
        np.testing.assert_allclose(from_file[name].values, from_frame[name].values, rtol=1e-9, atol=1e-12)
    assert from_file.meta["runway_heading"] == pytest.approx(math.radians(53.0))
    assert from_file.meta["touchdown_time"] == pytest.approx(35.0)
    assert from_file.meta["biases_si"]["a_x"] == pytest.approx(0.003 * 9.80665)
    assert from_file.meta["mapping"] == "neurofuzzy" and from_file.meta["source"] == str(written)
    first = written.read_text().splitlines()[0]
    assert first.startswith("# neurofuzzy-fdr {")


def test_channels_in_si_at_their_own_times(table):
    rec = _read(table)
    theta = rec["theta"]
    rows = table["theta_deg"].notna()
    np.testing.assert_allclose(theta.t, table.loc[rows, "t_s"])
    np.testing.assert_allclose(theta.values, np.radians(table.loc[rows, "theta_deg"]))
    assert theta.unit == "rad" and theta.rate_hz == pytest.approx(4.0)
    assert rec["a_N"].unit == "m/s^2" and rec["hdot"].unit == "m/s" and rec["T_s"].unit == "K"
    np.testing.assert_allclose(rec["V_G"].values, table["V_G_kt"].dropna() * KT)
    assert "theta" in rec and "beta" not in rec and "q" not in rec
    with pytest.raises(KeyError, match="'p' is not in this record; present: a_x"):
        rec["p"]


def test_to_frame_restores_the_layout(table):
    frame = _read(table).to_frame()
    assert frame.shape == (len(table), 1 + 28)
    np.testing.assert_array_equal(frame["t"], table["t_s"])
    np.testing.assert_array_equal(frame["psi"].isna(), table["psi_deg"].isna())
    np.testing.assert_allclose(frame["a_N"].dropna(), table["a_N_g"].dropna() * 9.80665)


def test_record_from_channels_uses_the_union_of_times():
    rec = FDRRecord({
        "a": Channel("a", np.array([0.0, 1.0]), np.array([1.0, 2.0]), "rad", 1.0),
        "b": Channel("b", np.array([0.5]), np.array([3.0]), "rad", float("nan")),
    })
    frame = rec.to_frame()
    np.testing.assert_array_equal(frame["t"], [0.0, 0.5, 1.0])
    np.testing.assert_array_equal(frame["b"].isna(), [True, False, True])
    assert rec.rates["a"] == 1.0 and math.isnan(rec.rates["b"])  # one sample: no rate
    off = FDRRecord(rec.channels, time=np.array([0.0, 1.0]))
    with pytest.raises(ValueError, match="channel 'b': sample time 0.5 s is not on the record's time grid"):
        off.to_frame()


def test_unknown_format_needs_a_mapping(table):
    renamed = table.rename(columns=lambda c: "X" + c)
    renamed.attrs = {}
    with pytest.raises(ValueError, match=r"not in the project's own FDR format.*mapping=.*a330"):
        read_fdr(renamed)


def test_missing_mandatory_channels_lists_them_and_the_optional_ones(table):
    with pytest.raises(ValueError) as info:
        read_fdr(table.drop(columns=["theta_deg", "V_G_kt"]))
    msg = str(info.value)
    assert "missing mandatory channel(s): theta" in msg and "V_G (column(s) ['V_G_kt']" in msg
    assert "Optional: " + ", ".join(OPTIONAL_CHANNELS) in msg
    assert "Mandatory: " + ", ".join(MANDATORY_CHANNELS) in msg


def test_missing_optional_channel_warns(table):
    with pytest.warns(DataWarning, match=r"optional channel N2_2: column\(s\) \['N2_2_pct'\] not in the file"):
        rec = read_fdr(table.drop(columns=["N2_2_pct"]))
    assert "N2_2" not in rec


def test_empty_mandatory_channel_is_an_error(table):
    bad = table.copy()
    bad["alpha_deg"] = np.nan
    with pytest.raises(ValueError, match=r"alpha \(column 'alpha_deg' has no samples\)"):
        read_fdr(bad)


def test_non_monotonic_and_duplicated_times(table):
    bad = table.copy()
    bad.loc[10, "t_s"], bad.loc[11, "t_s"] = bad.loc[11, "t_s"], bad.loc[10, "t_s"]
    with pytest.raises(ValueError, match=r"non-monotonic \(decreasing\) at row 11: t = 1.375 then 1.25 s"):
        read_fdr(bad)
    dup = table.copy()
    dup.loc[5, "t_s"] = dup.loc[4, "t_s"]
    with pytest.raises(ValueError, match="duplicated at row 5: t = 0.5 then 0.5 s"):
        read_fdr(dup)
    gap = table.copy()
    gap.loc[7, "t_s"] = np.nan
    with pytest.raises(ValueError, match="time column 't_s' is empty at row 7"):
        read_fdr(gap)


def test_non_numeric_cell(table):
    bad = table.astype(object)
    bad.loc[8, "a_N_g"] = "1.0g"
    with pytest.raises(ValueError, match=r"column 'a_N_g' row 8 holds '1.0g', expected a number"):
        read_fdr(bad)


def test_out_of_range_value_error_and_warning(table):
    bad = table.copy()
    row = bad.index[bad["a_N_g"].notna()][40]
    bad.loc[row, "a_N_g"] = 20.0
    t = bad.loc[row, "t_s"]
    with pytest.raises(ValueError, match=rf"channel a_N .*outside its physical range \[-29.42, 58.8399\] m/s\^2; first at t = {t:.3f} s: 196.1"):
        read_fdr(bad)
    with pytest.warns(DataWarning, match="channel a_N"):
        rec = read_fdr(bad, validation=ValidationConfig(out_of_range="warn"))
    assert rec["a_N"].values.max() == pytest.approx(20.0 * 9.80665)  # kept, not clipped
    wow = table.copy()
    wow.loc[wow.index[wow["wow"].notna()][3], "wow"] = 0.5
    with pytest.raises(ValueError, match="channel wow .*range 0 or 1"):
        read_fdr(wow)


def test_flat_lined_channel_warns(table):
    bad = table.copy()
    bad.loc[bad["a_x_g"].notna(), "a_x_g"] = 0.0508
    with pytest.warns(DataWarning, match=r"channel a_x \(a_x_g \[g\]\) is flat-lined: all 160 samples from t = 0.125"):
        read_fdr(bad)


def test_gap_warns_with_start_and_end(table):
    bad = table.copy()
    bad.loc[(bad["t_s"] > 10.0) & (bad["t_s"] < 20.0), "theta_deg"] = np.nan
    with pytest.warns(DataWarning, match=r"channel theta .*1 gap\(s\) longer than 0.75 s .*: 10.000..20.000 s"):
        read_fdr(bad)
    # the 10-s gap is 40 periods of theta: a limit of 41 periods accepts it, and nothing else warns
    with warnings.catch_warnings():
        warnings.simplefilter("error", DataWarning)
        read_fdr(bad, validation=ValidationConfig(gap_periods=41.0))


def test_missing_file_and_not_a_csv(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        read_fdr(tmp_path / "nope.csv")
    binary = tmp_path / "raw.dat"
    binary.write_bytes(bytes(range(256)) * 8)
    with pytest.raises(ValueError, match="not a readable CSV"):
        read_fdr(binary)
    text = tmp_path / "notes.txt"
    text.write_text("this is a note\nnot a table\n")
    with pytest.raises(ValueError, match=r"not a CSV FDR table: found 1 column"):
        read_fdr(text)
    with pytest.raises(ValueError, match="is not a file"):
        read_fdr(tmp_path)


# ---------------------------------------------------------------------------------------------
# mapping configs on a small hand-made file
# ---------------------------------------------------------------------------------------------


def _tiny():
    """30 s at 1 Hz with every mandatory channel; varied values; a left/right pair L, R."""
    t = np.arange(30.0)
    wiggle = np.sin(0.3 * t)
    frame = pd.DataFrame({"time": t})
    for name in MANDATORY_CHANNELS:
        frame[name] = 1.0 + 0.1 * wiggle
    frame["L"] = 4.0 + wiggle
    frame["R"] = np.where(t % 2 == 1, 2.0 + wiggle, np.nan)  # 0.5 Hz, odd seconds
    frame["HDG"] = 359.0 - 0.1 * t
    return frame


_TINY_UNITS = {
    "a_x": "g", "a_y": "g", "a_N": "g", "theta": "deg", "phi": "deg", "psi": "deg", "V_G": "kt",
    "drift": "deg", "hdot": "ft/min", "alpha": "deg", "V_a": "kt", "de": "deg", "da": "deg", "dr": "deg",
}


def _mapping(**changes):
    channels = {n: {"column": n, "unit": _TINY_UNITS[n]} for n in MANDATORY_CHANNELS}
    channels.update(changes)
    return {"name": "tiny", "time": {"column": "time", "unit": "s"}, "channels": channels}


def test_mean_and_half_difference_of_a_pair():
    frame = _tiny()
    rec = read_fdr(frame, _mapping(
        alpha={"columns": ["R", "L"], "combine": "mean", "unit": "deg"},
        da={"columns": ["R", "L"], "combine": "half_difference", "unit": "deg"},
    ))
    t = np.arange(1.0, 30.0, 2.0)
    w = np.sin(0.3 * t)
    # at R's times: L is sampled there too, so mean = ((2 + w) + (4 + w))/2 = 3 + w; (R - L)/2 = -1
    np.testing.assert_allclose(rec["alpha"].t, t)
    np.testing.assert_allclose(rec["alpha"].values, np.radians(3.0 + w))
    np.testing.assert_allclose(rec["da"].values, np.radians(-1.0))
    assert rec.rates["alpha"] == pytest.approx(0.5)
    # L first: L at every second, R interpolated; L's samples outside R's span (t=0) not formed
    rec = read_fdr(frame, _mapping(alpha={"columns": ["L", "R"], "combine": "mean", "unit": "deg"}))
    np.testing.assert_allclose(rec["alpha"].t, np.arange(1.0, 30.0))
    assert "mean(L, R interpolated linearly)" in rec["alpha"].source


def test_magnetic_heading_scale_and_offset():
    rec = read_fdr(_tiny(), {**_mapping(psi={"column": "HDG", "unit": "deg", "heading": "magnetic"}), "magnetic_variation_deg": 2.0})
    # true = magnetic + variation, wrapped to [0, 360): 359 + 2 -> 1 deg
    np.testing.assert_allclose(rec["psi"].values[0], math.radians(1.0))
    np.testing.assert_allclose(rec["psi"].values[-1], math.radians(359.0 - 2.9 + 2.0))
    assert rec.meta["magnetic_variation"] == pytest.approx(math.radians(2.0))
    rec = read_fdr(_tiny(), _mapping(V_G={"column": "V_G", "unit": "kt", "scale": 2.0, "offset": 1.0}))
    np.testing.assert_allclose(rec["V_G"].values, (2.0 * _tiny()["V_G"] + 1.0) * KT)


def test_mapping_errors_name_the_key():
    with pytest.raises(ValueError, match="unknown unit 'furlong'.*known units: s, min"):
        FDRMapping.from_dict(_mapping(V_G={"column": "V_G", "unit": "furlong"}))
    with pytest.raises(ValueError, match=r"channels.alpha.unit 'kt' converts to m/s, expected a unit of rad"):
        FDRMapping.from_dict(_mapping(alpha={"column": "alpha", "unit": "kt"}))
    with pytest.raises(ValueError, match=r"unknown channel\(s\) \['beta'\]"):
        FDRMapping.from_dict(_mapping(beta={"column": "L", "unit": "deg"}))
    with pytest.raises(ValueError, match=r"mapping: channels.theta.colum: unknown key; channels.theta takes \['airspeed', 'column'"):
        FDRMapping.from_dict(_mapping(theta={"colum": "theta", "unit": "deg"}))
    with pytest.raises(ValueError, match=r"channels.alpha: 'columns' needs combine: one of"):
        FDRMapping.from_dict(_mapping(alpha={"columns": ["L", "R"], "unit": "deg"}))
    with pytest.raises(TypeError, match=r"channels.theta.scale: expected float, got '2'"):
        FDRMapping.from_dict(_mapping(theta={"column": "theta", "unit": "deg", "scale": "2"}))
    with pytest.raises(ValueError, match="'heading' applies to channel psi only"):
        FDRMapping.from_dict(_mapping(theta={"column": "theta", "unit": "deg", "heading": "magnetic"}))
    with pytest.raises(ValueError, match=r"channels.V_a: V_a from CAS needs channel\(s\) \['T_s', 'h_p \(or h_radio with a field elevation, or h_gps\)'\]"):
        FDRMapping.from_dict(_mapping(V_a={"column": "V_a", "unit": "kt", "airspeed": "cas"}))
    with pytest.raises(ValueError, match=r"^mapping: chanels: unknown key"):
        FDRMapping.from_dict({**_mapping(), "chanels": {}})
    with pytest.raises(ValueError, match="unknown FDR mapping 'b747'; built-in: .*'a330'.*'neurofuzzy'"):
        load_mapping("b747")
    with pytest.raises(ValueError, match="time.unit 'deg' is not a unit of time"):
        FDRMapping.from_dict({**_mapping(), "time": {"column": "time", "unit": "deg"}})


def test_mandatory_channel_absent_from_the_mapping():
    mapping = _mapping()
    del mapping["channels"]["dr"]
    with pytest.raises(ValueError, match=r"dr \(not in mapping tiny\)"):
        read_fdr(_tiny(), mapping)


def test_validation_config_errors():
    with pytest.raises(ValueError, match="out_of_range must be 'error' or 'warn'"):
        ValidationConfig(out_of_range="ignore")
    with pytest.raises(ValueError, match=r"ValidationConfig.gaps: unknown key"):
        ValidationConfig.from_dict({"gaps": 2})


def test_write_fdr_errors(table, tmp_path):
    with pytest.raises(TypeError, match="must be a pandas DataFrame"):
        write_fdr(table.to_dict(), tmp_path / "x.csv")
    with pytest.raises(FileNotFoundError, match="does not exist"):
        write_fdr(table, tmp_path / "no" / "x.csv")
    bad = table.copy()
    bad.attrs["derivatives"] = pd.DataFrame({"t": [0.0]})
    with pytest.raises(TypeError, match=r"attrs\['derivatives'\] = DataFrame is not JSON-serialisable"):
        write_fdr(bad, tmp_path / "x.csv")
