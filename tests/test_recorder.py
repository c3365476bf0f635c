"""Recorder emulation: channels, rates, layout, errors, the air-data wind, determinism."""

import math

import numpy as np
import pandas as pd
import pytest

from neurofuzzy.errors import DataWarning
from neurofuzzy.flight import units
from neurofuzzy.flight.atmosphere import cas_from_tas, isa_temperature
from neurofuzzy.flight.fdr import load_mapping, read_fdr
from neurofuzzy.flight.frames import body_to_ned, runway_components
from neurofuzzy.simulation.recorder import TRUTH_COLUMNS, RecorderConfig, record

RUNWAY = math.radians(53.0)
WIND_FROM = math.radians(8.0)
WIND_SPEED = 20.0 * 1852 / 3600  # 20 kt
KT = 1852.0 / 3600.0


def synthetic_truth(duration=60.0, rate=50.0, beta_deg=0.0, turn=True):
    """A 3-deg descent at 70 m/s TAS, alpha 4 +- 1 deg, in a constant wind (from 008 deg, 20 kt), with a 15-deg bank
    turn of 20 deg heading change in the middle when ``turn``. Kinematically consistent ground
    velocity (air velocity + wind); the truth's own W_N/W_E columns are deliberately zero so a
    recorder that copied them would be caught."""
    t = np.arange(0.0, duration + 1e-9, 1.0 / rate)
    n = len(t)
    V = np.full(n, 70.0)
    alpha = math.radians(4.0) + math.radians(1.0) * np.sin(0.1 * t)
    beta = np.full(n, math.radians(beta_deg))
    theta = alpha + math.radians(-3.0)
    ramp = np.clip((t - 20.0) / 20.0, 0.0, 1.0) if turn else np.zeros(n)
    psi = math.radians(41.0) + math.radians(20.0) * ramp
    phi = np.where((ramp > 0) & (ramp < 1), math.radians(15.0), 0.0)
    v_body = np.stack([V * np.cos(alpha) * np.cos(beta), V * np.sin(beta), V * np.sin(alpha) * np.cos(beta)], -1)
    v_air = np.einsum("nij,nj->ni", body_to_ned(phi, theta, psi), v_body)
    w_n = -WIND_SPEED * math.cos(WIND_FROM)
    w_e = -WIND_SPEED * math.sin(WIND_FROM)
    V_N, V_E, V_D = v_air[:, 0] + w_n, v_air[:, 1] + w_e, v_air[:, 2]
    h_p = 450.0 - np.concatenate([[0.0], np.cumsum(V_D[1:]) / rate])
    cols = {c: np.zeros(n) for c in TRUTH_COLUMNS}
    cols.update(
        t=t, V=V, alpha=alpha, beta=beta, theta=theta, phi=phi, psi=psi, V_N=V_N, V_E=V_E, V_D=V_D,
        a_x=0.5 + 0.1 * np.sin(0.5 * t), a_y=0.2 * np.sin(0.3 * t), a_N=np.full(n, 9.80665) + 0.3 * np.sin(t),
        de=np.full(n, math.radians(-2.0)), da=math.radians(3.0) * np.sin(0.2 * t), dr=np.full(n, math.radians(1.0)),
        ds=np.full(n, math.radians(1.0)), df=np.full(n, math.radians(30.0)),
        N1_1=np.full(n, 55.0), N1_2=np.full(n, 56.0), N2_1=np.full(n, 80.0), N2_2=np.full(n, 81.0),
        h_radio=h_p - 30.0, lat=np.full(n, math.radians(25.08)) + 1e-6 * t, lon=np.full(n, math.radians(121.23)),
        h_p=h_p, T_s=isa_temperature(h_p) + 10.0, wow=(t > duration - 5.0).astype(float),
    )
    truth = pd.DataFrame(cols)
    truth["W_N"] = 0.0  # not the wind: the recorder must not read it
    truth["W_E"] = 0.0
    truth.attrs.update(scenario="synthetic", runway_heading=RUNWAY, touchdown_time=duration - 5.0, seed=0)
    return truth


PAPER_RATES = {
    "a_x": 4, "a_y": 4, "a_N": 8, "theta": 4, "phi": 4, "psi": 1, "V_G": 1, "drift": 1, "hdot": 1,
    "alpha": 1, "V_a": 1, "da": 4, "dr": 4, "de": 4, "ds": 1, "df": 1, "N1_1": 0.25, "N1_2": 0.25,
    "N2_1": 0.25, "N2_2": 0.25, "wind_speed": 0.25, "wind_from": 0.25, "h_radio": 1, "lat": 1,
    "lon": 1, "h_p": 1, "T_s": 1, "wow": 4,
}


@pytest.fixture(scope="module")
def truth():
    return synthetic_truth()


@pytest.fixture(scope="module")
def fdr_table(truth):
    return record(truth, RecorderConfig())


def test_layout_grid_and_columns(fdr_table, truth):
    mapping = load_mapping("neurofuzzy")
    expected = [mapping.time_column] + [cm.columns[0] for cm in mapping.channels.values()]
    assert list(fdr_table.columns) == expected
    t = fdr_table["t_s"].to_numpy()
    np.testing.assert_allclose(np.diff(t), 0.125)
    assert t[0] == truth["t"].iloc[0] and t[-1] == pytest.approx(60.0)
    # no body rates or sideslip anywhere
    lowered = [c.lower() for c in fdr_table.columns]
    assert not any(c.split("_")[0] in ("p", "q", "r", "beta") for c in lowered)


def test_rates_as_in_the_paper(fdr_table):
    rec = read_fdr(fdr_table)
    assert set(rec.rates) == set(PAPER_RATES)
    for name, rate in PAPER_RATES.items():
        assert rec.rates[name] == pytest.approx(rate), name
    # a 1-Hz channel over 60 s: 60 samples (phase < 1 s), NaN elsewhere
    psi = fdr_table["psi_deg"]
    assert psi.notna().sum() == 60 and psi.isna().sum() == len(psi) - 60
    assert fdr_table["N1_1_pct"].notna().sum() == 16  # every 4 s over 0..60 s


def test_phase_places_samples_in_the_frame():
    cfg = RecorderConfig.from_dict({"channels": {"psi": {"phase": 0.375}, "N1_1": {"phase": 2.5}}})
    table = record(synthetic_truth(duration=12.0), cfg)
    t_psi = table.loc[table["psi_deg"].notna(), "t_s"].to_numpy()
    np.testing.assert_allclose(t_psi, 0.375 + np.arange(12))
    t_n1 = table.loc[table["N1_1_pct"].notna(), "t_s"].to_numpy()
    np.testing.assert_allclose(t_n1, [2.5, 6.5, 10.5])


def test_phase_off_the_grid_is_truncated_to_the_row_before():
    cfg = RecorderConfig.from_dict({"channels": {"theta": {"phase": 0.2, "noise": 0.0, "lsb": None}}})
    truth = synthetic_truth(duration=4.0)
    truth["theta"] = 0.01 * truth["t"]  # value = 0.01 rad/s * t
    table = record(truth, cfg)
    rows = table["theta_deg"].notna()
    np.testing.assert_allclose(table.loc[rows, "t_s"], 0.125 + 0.25 * np.arange(16))
    # the value is that of the exact sample time (0.2 + k/4 s), not of the grid row
    np.testing.assert_allclose(np.radians(table.loc[rows, "theta_deg"]), 0.01 * (0.2 + 0.25 * np.arange(16)))


def test_units_and_values_without_errors(truth):
    quiet = {n: {"noise": 0.0, "bias": 0.0, "lsb": None} for n in RecorderConfig().channels}
    table = record(truth, RecorderConfig.from_dict({"channels": quiet}))
    t = truth["t"].to_numpy()
    rows = table["a_N_g"].notna()
    np.testing.assert_allclose(
        table.loc[rows, "a_N_g"] * 9.80665, np.interp(table.loc[rows, "t_s"], t, truth["a_N"]), rtol=1e-12
    )
    rows = table["V_cas_kt"].notna()
    cas = cas_from_tas(truth["V"], truth["h_p"], truth["T_s"])
    np.testing.assert_allclose(table.loc[rows, "V_cas_kt"] * KT, np.interp(table.loc[rows, "t_s"], t, cas), rtol=1e-9)
    rows = table["hdot_fpm"].notna()
    np.testing.assert_allclose(table.loc[rows, "hdot_fpm"], -np.interp(table.loc[rows, "t_s"], t, truth["V_D"]) / 0.00508)
    rows = table["T_s_degC"].notna()
    np.testing.assert_allclose(table.loc[rows, "T_s_degC"] + 273.15, np.interp(table.loc[rows, "t_s"], t, truth["T_s"]))
    # ground speed, drift = track - heading
    rows = table["drift_deg"].notna()
    ts = table.loc[rows, "t_s"]
    track = np.arctan2(np.interp(ts, t, truth["V_E"]), np.interp(ts, t, truth["V_N"]))
    np.testing.assert_allclose(np.radians(table.loc[rows, "drift_deg"]), track - np.interp(ts, t, truth["psi"]), atol=1e-6)
    # read back: TAS from the recorded CAS equals the truth TAS
    rec = read_fdr(table)
    np.testing.assert_allclose(rec["V_a"].values, 70.0, rtol=1e-5)  # h_p, T_s interpolated
    assert set(table["wow"].dropna().unique()) == {0.0, 1.0}


def test_quantisation_to_the_lsb(fdr_table):
    a_n = fdr_table["a_N_g"].dropna().to_numpy()
    np.testing.assert_allclose(a_n / 0.00390625, np.round(a_n / 0.00390625), atol=1e-9)
    theta = fdr_table["theta_deg"].dropna().to_numpy()
    np.testing.assert_allclose(theta / (180 / 512), np.round(theta / (180 / 512)), atol=1e-9)
    assert (fdr_table["psi_deg"].dropna().between(0.0, 360.0, inclusive="left")).all()


def test_configured_bias_scale_noise_appear(truth):
    cfg = RecorderConfig.from_dict(
        {"channels": {"a_x": {"bias": 0.01, "noise": 0.004, "lsb": None}, "a_N": {"scale": 0.02, "noise": 0.0, "lsb": None, "bias": 0.0}}}
    )
    table = record(truth, cfg, seed=7)
    t = truth["t"].to_numpy()
    rows = table["a_x_g"].notna()
    err = table.loc[rows, "a_x_g"] - np.interp(table.loc[rows, "t_s"], t, truth["a_x"]) / 9.80665
    assert err.mean() == pytest.approx(0.01, abs=3 * 0.004 / math.sqrt(rows.sum()))
    assert err.std() == pytest.approx(0.004, rel=0.15)
    rows = table["a_N_g"].notna()
    ratio = table.loc[rows, "a_N_g"] / (np.interp(table.loc[rows, "t_s"], t, truth["a_N"]) / 9.80665)
    np.testing.assert_allclose(ratio, 1.02, rtol=1e-12)
    # the injected biases are recoverable from the config and carried in attrs
    assert cfg.biases_si()["a_x"] == pytest.approx(0.01 * 9.80665)
    assert table.attrs["biases_si"]["a_x"] == pytest.approx(0.01 * 9.80665)
    assert RecorderConfig.from_dict(table.attrs["recorder"]) == RecorderConfig.from_dict({**cfg.to_dict(), "seed": 7})


def test_default_biases_are_a_few_milli_g():
    b = RecorderConfig().biases_si()
    for name in ("a_x", "a_y", "a_N"):
        assert 0.001 * 9.80665 <= abs(b[name]) <= 0.01 * 9.80665


def test_time_offset_delays_the_signal(truth):
    cfg = RecorderConfig.from_dict({"channels": {"da": {"time_offset": 0.5, "noise": 0.0, "lsb": None}}})
    table = record(truth, cfg)
    rows = table["da_deg"].notna()
    ts = table.loc[rows, "t_s"].to_numpy()
    np.testing.assert_allclose(np.radians(table.loc[rows, "da_deg"]), math.radians(3.0) * np.sin(0.2 * (ts - 0.5)), atol=1e-6)
    assert ts[0] >= 0.5  # no sample before the truth covers t - offset


def test_deterministic_for_a_seed(truth):
    a = record(truth, seed=3)
    b = record(truth, seed=3)
    c = record(truth, seed=4)
    pd.testing.assert_frame_equal(a, b)
    assert not a["a_x_g"].equals(c["a_x_g"])


def test_adc_wind_from_ground_and_air_velocity_not_truth_wind(truth):
    cfg = RecorderConfig.from_dict({"channels": {"wind_speed": {"lsb": None}, "wind_from": {"lsb": None}}})
    table = record(truth, cfg)
    speed = table["wind_speed_kt"].dropna().to_numpy() * KT
    direction = np.radians(table["wind_from_deg"].dropna().to_numpy())
    # beta = 0: the air-data wind is exact, through the turn, though truth W_N = W_E = 0
    np.testing.assert_allclose(speed, WIND_SPEED, rtol=1e-9)
    np.testing.assert_allclose(direction, WIND_FROM, atol=1e-9)


def test_adc_wind_error_from_ignored_sideslip():
    beta = 2.0
    truth = synthetic_truth(beta_deg=beta, turn=False)
    cfg = RecorderConfig.from_dict({"channels": {"wind_speed": {"lsb": None}, "wind_from": {"lsb": None}}})
    table = record(truth, cfg)
    speed = table["wind_speed_kt"].dropna().to_numpy() * KT
    direction = np.radians(table["wind_from_deg"].dropna().to_numpy())
    w_n, w_e = -speed * np.cos(direction), -speed * np.sin(direction)
    true_n, true_e = -WIND_SPEED * math.cos(WIND_FROM), -WIND_SPEED * math.sin(WIND_FROM)
    err = np.hypot(w_n - true_n, w_e - true_e)
    # the ignored air velocity component V sin(beta), rotated into NED, appears as wind error
    np.testing.assert_allclose(err, 70.0 * math.sin(math.radians(beta)), rtol=1e-3)


def test_adc_wind_is_smoothed_over_the_window():
    truth = synthetic_truth(duration=40.0, turn=False)
    step = (truth["t"] >= 20.0).to_numpy()
    truth.loc[step, "V_N"] += 8.0  # a wind step of 8 m/s north at t = 20 s
    cfg = RecorderConfig.from_dict(
        {"wind_window": 8.0, "channels": {n: {"lsb": None, "phase": 0.0} for n in ("wind_speed", "wind_from")}}
    )
    table = record(truth, cfg)
    rows = table["wind_speed_kt"].notna()
    t = table.loc[rows, "t_s"].to_numpy()
    speed = table.loc[rows, "wind_speed_kt"].to_numpy() * KT
    direction = np.radians(table.loc[rows, "wind_from_deg"].to_numpy())
    w_n = -speed * np.cos(direction)
    base = -WIND_SPEED * math.cos(WIND_FROM)
    # trailing 8-s mean: 4 s after the step, half of it; 8 s after, all of it
    np.testing.assert_allclose(w_n[t == 24.0], base + 4.0, atol=0.02)
    np.testing.assert_allclose(w_n[t == 28.0], base + 8.0, atol=1e-6)
    np.testing.assert_allclose(w_n[t == 16.0], base, atol=1e-6)


def test_recorded_crosswind_matches_runway_components(truth):
    rec = read_fdr(record(truth))
    w_n = -rec["wind_speed"].values * np.cos(rec["wind_from"].values)
    w_e = -rec["wind_speed"].values * np.sin(rec["wind_from"].values)
    head, cross, _ = runway_components(w_n, w_e, 0.0, rec.meta["runway_heading"])
    # from 008 deg at 20 kt on runway 053: head 20 cos 45, from the left 20 sin 45 (1-kt LSB)
    np.testing.assert_allclose(head / KT, 20 * math.cos(math.radians(45)), atol=0.8)
    np.testing.assert_allclose(cross / KT, 20 * math.sin(math.radians(45)), atol=0.8)


def test_config_errors_name_the_key():
    with pytest.raises(ValueError, match="unknown key.*'nosie'"):
        RecorderConfig.from_dict({"channels": {"a_x": {"nosie": 0.1}}})
    with pytest.raises(ValueError, match="unknown channel 'p'"):
        RecorderConfig.from_dict({"channels": {"p": {"noise": 0.1}}})
    with pytest.raises(TypeError, match=r"channels\.a_x\.bias"):
        RecorderConfig.from_dict({"channels": {"a_x": {"bias": "0.1"}}})
    with pytest.raises(ValueError, match=r"unknown key.*'rate'"):
        RecorderConfig.from_dict({"rate": 4})
    with pytest.raises(TypeError, match="seed"):
        RecorderConfig.from_dict({"seed": 1.5})
    with pytest.raises(ValueError, match=r"channels\.psi\.phase"):
        RecorderConfig.from_dict({"channels": {"psi": {"phase": 1.0}}})
    with pytest.raises(ValueError, match=r"channels\.a_N\.lsb"):
        RecorderConfig.from_dict({"channels": {"a_N": {"lsb": -1.0}}})


def test_truth_errors():
    truth = synthetic_truth(duration=5.0)
    with pytest.raises(ValueError, match=r"missing column\(s\) \['V_D'\]"):
        record(truth.drop(columns=["V_D"]))
    bad = truth.copy()
    bad.loc[3, "alpha"] = np.nan
    with pytest.raises(ValueError, match=r"column 'alpha' has 1 NaN/inf value\(s\), first at row 3"):
        record(bad)
    with pytest.raises(TypeError, match="DataFrame"):
        record(truth.to_dict())


def test_units_registry():
    assert units.to_si(1.0, "kt") == pytest.approx(0.514444, rel=1e-5)
    assert units.to_si(0.0, "degC") == pytest.approx(273.15)
    assert units.from_si(units.to_si(12.3, "ft/min"), "ft/min") == pytest.approx(12.3)
    assert units.to_si(1.0, "g") == pytest.approx(9.80665)
    assert units.to_si(1.0, "lb") == pytest.approx(0.45359237)
    assert units.si_unit("kt/100ft") == "1/s"
    with pytest.raises(ValueError, match="unknown unit 'furlong'.*known units: s, min"):
        units.to_si(1.0, "furlong")


def test_no_drift_sample_below_the_minimum_ground_speed():
    truth = synthetic_truth(duration=30.0, turn=False)
    stopped = (truth["t"] >= 20.0).to_numpy()
    for c in ("V_N", "V_E"):
        truth.loc[stopped, c] = 0.5  # 0.7 m/s: stopped on the runway
    table = record(truth)
    t_drift = table.loc[table["drift_deg"].notna(), "t_s"].to_numpy()
    assert t_drift.max() < 20.0 and len(t_drift) == 20
    with pytest.warns(DataWarning, match=r"channel drift .*gap.*19.375..30.000 s"):
        read_fdr(table)


def test_discrete_channel_takes_no_errors():
    with pytest.raises(ValueError, match=r"channels.wow is a discrete \(0/1\)"):
        RecorderConfig.from_dict({"channels": {"wow": {"noise": 0.1}}})
    table = record(synthetic_truth(duration=20.0), {"channels": {"wow": {"time_offset": 0.25}}})
    wow = table.loc[table["wow"].notna()]
    # touchdown at 15 s in the truth; with a 0.25-s lag the 15.0-s sample still reads 0
    assert wow.loc[wow["t_s"] == 15.0, "wow"].item() == 0.0
    assert wow.loc[wow["t_s"] == 15.5, "wow"].item() == 1.0


@pytest.mark.slow
def test_default_scenario_recording_reads_clean_with_its_biases(tmp_path):
    import warnings

    from neurofuzzy.flight import write_fdr
    from neurofuzzy.simulation import simulate
    from neurofuzzy.flight.frames import wind_from_direction

    fdr, truth = simulate("crosswind_landing")
    path = write_fdr(fdr, tmp_path / "fdr.csv")
    with warnings.catch_warnings():
        warnings.simplefilter("error", DataWarning)
        rec = read_fdr(path)
    for name, rate in PAPER_RATES.items():
        assert rec.rates[name] == pytest.approx(rate), name
    t = truth["t"].to_numpy()
    bias = RecorderConfig.from_dict(fdr.attrs["recorder"]).biases_si()
    for name in ("a_x", "a_y", "a_N"):
        err = rec[name].values - np.interp(rec[name].t, t, truth[name])
        # noise 0.002-0.003 g and the 0.0039-g LSB average out over hundreds of samples
        assert err.mean() == pytest.approx(bias[name], abs=0.0005 * 9.80665), name
    # the air-data wind against the truth wind, airborne: turbulence, sideslip and the 4-s window
    ts = rec["wind_speed"].t
    airborne = np.interp(ts, t, truth["wow"]) == 0.0
    speed, _ = wind_from_direction(np.interp(ts, t, truth["W_N"]), np.interp(ts, t, truth["W_E"]))
    d = (rec["wind_speed"].values - speed)[airborne] / KT
    assert abs(d.mean()) < 2.0 and d.std() < 6.0
