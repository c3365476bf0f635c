"""Thrust model: JSBSim's turbine formula from N2 (and N1) against JSBSim's own thrust-lbs."""

import warnings

import numpy as np
import pytest

from neurofuzzy.errors import DataWarning
from neurofuzzy.flight.aircraft import load_aircraft
from neurofuzzy.flight.atmosphere import RHO0, density, isa_pressure, isa_temperature
from neurofuzzy.flight.engine import density_altitude, thrust

from _coefficients_jsbsim import aircraft_root, fly

LBF = 4.4482216152605  # N
SLUG_FT3 = 515.378818  # kg/m^3


@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    return fly(aircraft_root(tmp_path_factory.mktemp("jsbsim")))


@pytest.fixture(scope="module")
def model():
    return load_aircraft().thrust_model


def test_density_altitude_inverts_isa():
    # In the ISA troposphere, the density altitude of the ISA density at 1000 m geopotential
    # altitude is that altitude, converted to geometric: 1000 r0 / (r0 - 1000).
    h = np.array([0.0, 1000.0, 5000.0])
    rho = density(isa_pressure(h), isa_temperature(h))
    expected = 6356766.0 * h / (6356766.0 - h)
    np.testing.assert_allclose(density_altitude(rho), expected, rtol=0, atol=1e-6)
    assert density_altitude(RHO0) == pytest.approx(0.0, abs=1e-9)


def test_thrust_from_n2_reproduces_jsbsim(flight, model):
    for i in range(2):
        computed = thrust(
            flight[f"propulsion/engine[{i}]/n2"],
            flight["velocities/mach"],
            flight["atmosphere/rho-slugs_ft3"] * SLUG_FT3,
            model,
        )
        jsbsim_thrust = flight[f"propulsion/engine[{i}]/thrust-lbs"] * LBF
        # 1e-5: our ISA density altitude is ~0.1 m below JSBSim's atmosphere/density-altitude
        np.testing.assert_allclose(computed, jsbsim_thrust, rtol=1e-5)


def test_thrust_from_n1_lags_in_a_retard_but_agrees_in_steady_state(flight, model):
    """Engine 0 is retarded at t = 1 s: N1 spools down slower than N2; engine 1 stays steady."""
    rho = flight["atmosphere/rho-slugs_ft3"] * SLUG_FT3
    mach = flight["velocities/mach"]
    error = {}
    for i in range(2):
        from_n1 = thrust(flight[f"propulsion/engine[{i}]/n1"], mach, rho, model, spool="N1")
        error[i] = np.abs(from_n1 - flight[f"propulsion/engine[{i}]/thrust-lbs"] * LBF)
    steady = flight["t"] > 0.5
    assert np.max(error[1][steady]) < 1e-5 * np.max(flight["propulsion/engine[1]/thrust-lbs"] * LBF)
    # the notes: up to ~600 lbf per engine during a fast retard
    assert np.max(error[0]) > 100.0 * LBF


def test_hand_computed_thrust_at_table_node(model):
    # At M = 0.2, density altitude 0 (sea-level ISA density): Idle 0.0501, Mil 0.934.
    # N2 = 80 %: N2n = 0.5, T = 0.96 * 20000 lbf * (0.0501 + 0.9499 * 0.934 * 0.25).
    expected = 0.96 * 20000.0 * LBF * (0.0501 + (1 - 0.0501) * 0.934 * 0.25)
    assert thrust([80.0], [0.2], [RHO0], model)[0] == pytest.approx(expected, rel=1e-9)


def test_outside_the_tables_warns_and_holds_the_edge(model):
    with pytest.warns(DataWarning, match="outside Mach"):
        beyond = thrust([90.0], [0.2], [RHO0 * 2.0], model)  # density altitude below -3048 m
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        edge = thrust([90.0], [0.2], [density_edge(model)], model)
    assert beyond[0] == pytest.approx(edge[0])


def density_edge(model):
    h = np.array(model.density_altitude[0])
    # ISA density at the table's lowest geometric altitude (geopotential h r0 / (r0 + h))
    h_geopotential = h * 6356766.0 / (6356766.0 + h)
    return float(density(isa_pressure(h_geopotential + 1e-6), isa_temperature(h_geopotential + 1e-6)))


def test_bad_input_raises(model):
    with pytest.raises(ValueError, match='Invalid spool "N3"'):
        thrust([80.0], [0.2], [RHO0], model, spool="N3")
    with pytest.raises(TypeError, match="TurbineThrustModel"):
        thrust([80.0], [0.2], [RHO0], {"type": "jsbsim_turbine"})
    with pytest.raises(ValueError, match="finite"):
        thrust([np.nan], [0.2], [RHO0], model)
    with pytest.raises(ValueError, match="density must be positive"):
        thrust([80.0], [0.2], [0.0], model)


def _write_aircraft(tmp_path, edit):
    import yaml

    from neurofuzzy.flight.aircraft import DEFAULT_AIRCRAFT

    raw = yaml.safe_load(DEFAULT_AIRCRAFT.read_text())
    edit(raw)
    path = tmp_path / "aircraft.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


def test_thrust_model_config_errors_name_the_key(tmp_path):
    def bad_type(raw):
        raw["thrust_model"]["type"] = "rocket"

    def short_row(raw):
        raw["thrust_model"]["idle_thrust"]["table"][2] = [0.0, 0.1]

    def unknown_key(raw):
        raw["thrust_model"]["milthrust"] = 20000

    def decreasing_axis(raw):
        raw["thrust_model"]["mil_thrust"]["mach"][1] = -0.2

    def idle_above_max(raw):
        raw["thrust_model"]["idle_n2"] = 120.0

    cases = [
        (bad_type, r"thrust_model.type: expected one of \['jsbsim_turbine'\], got 'rocket'"),
        (short_row, r"thrust_model: idle_thrust.table must be 6 rows .* of 8 numbers"),
        (unknown_key, r"thrust_model.milthrust: unknown key"),
        (decreasing_axis, r"thrust_model.mil_thrust: mach must be strictly increasing"),
        (idle_above_max, r"max_n2 > idle_n2"),
    ]
    for edit, message in cases:
        with pytest.raises(ValueError, match=message):
            load_aircraft(_write_aircraft(tmp_path, edit))


def test_aircraft_without_thrust_model_loads(tmp_path):
    aircraft = load_aircraft(_write_aircraft(tmp_path, lambda raw: raw.pop("thrust_model")))
    assert aircraft.thrust_model is None


def _jsbsim_turbine(aircraft_name):
    """The <turbine_engine> of the engine file that JSBSim's aircraft XML ``aircraft_name`` names."""
    import xml.etree.ElementTree as ET
    from pathlib import Path

    import neurofuzzy.simulation

    root = Path(neurofuzzy.simulation.__file__).parent / "jsbsim_root"
    files = {e.get("file") for e in ET.parse(root / "aircraft" / aircraft_name / f"{aircraft_name}.xml").iter("engine")}
    assert len(files) == 1, f"{aircraft_name}: engines of different files {files}"
    return ET.parse(root / "engine" / f"{files.pop()}.xml").getroot()


def _xml_table(engine, name):
    """(mach (n,), density altitude [ft] (m,), table (n, m)) of the engine's function ``name``."""
    lines = [line.split() for line in engine.find(f"function[@name='{name}']/table/tableData").text.splitlines()]
    lines = [line for line in lines if line]
    values = np.array([[float(v) for v in line] for line in lines[1:]])
    return values[:, 0], np.array([float(v) for v in lines[0]]), values[:, 1:]


@pytest.mark.parametrize("name", ["737", "787-8"])
def test_thrust_model_config_is_the_jsbsim_engine_file(name):
    """Every number of the config's thrust_model is JSBSim's own (the engine file its aircraft
    XML names: CFM56 for the 737, trent_1000 for the 787-8): milthrust [lbf], bleed, idle and max
    N1/N2, and the IdleThrust and MilThrust tables over Mach and density altitude [ft]."""
    engine, model = _jsbsim_turbine(name), load_aircraft(name).thrust_model
    # the configs give the newtons to the millinewton
    assert model.max_thrust == pytest.approx(float(engine.findtext("milthrust")) * LBF, abs=1e-3)
    for key in ("bleed", "idle_n1", "idle_n2", "max_n1", "max_n2"):
        assert getattr(model, key) == pytest.approx(float(engine.findtext(key.replace("_", ""))), rel=1e-12), key
    for function, mach, table in (("IdleThrust", model.idle_mach, model.idle_table),
                                  ("MilThrust", model.mil_mach, model.mil_table)):
        xml_mach, xml_altitude, xml_table = _xml_table(engine, function)
        np.testing.assert_allclose(mach, xml_mach, rtol=0, atol=1e-12, err_msg=function)
        np.testing.assert_allclose(model.density_altitude, xml_altitude * 0.3048, rtol=0, atol=1e-6, err_msg=function)
        np.testing.assert_allclose(np.asarray(table), xml_table, rtol=0, atol=1e-12, err_msg=function)
