"""Aircraft configs: the built-in 737, 787-8 and A330 against their sources, the radio-height
point, the flap table, config errors naming the key; the CG height on a JSBSim flight (slow)."""

from __future__ import annotations

import math
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import yaml

from neurofuzzy.config import ConfigError, ConfigTypeError
from neurofuzzy.flight import kinematics as km
from neurofuzzy.flight.aircraft import AIRCRAFT_DIR, DEFAULT_AIRCRAFT, load_aircraft

IN = 0.0254
SLUG_FT2 = 14.593902937 * 0.3048**2  # kg m^2 per slug ft^2
LBF = 4.4482216152605


def _jsbsim_root(model: str) -> Path:
    import jsbsim

    from neurofuzzy.simulation.jsbsim_root import ROOT

    # the project's socket-free 737; the packaged 787-8 opens no sockets
    return ROOT if model == "737" else Path(jsbsim.get_default_root_dir())


def _fdm(model: str):
    import jsbsim

    jsbsim.FGJSBBase().debug_lvl = 0
    fdm = jsbsim.FGFDMExec(str(_jsbsim_root(model)))
    fdm.set_debug_level(0)
    assert fdm.load_model(model)
    fdm["propulsion/fuel_freeze"] = 1.0
    return fdm


def _xml(model: str) -> ET.Element:
    return ET.parse(_jsbsim_root(model) / "aircraft" / model / f"{model}.xml").getroot()


def _body(point_in, cg_in) -> np.ndarray:
    """Structural frame (x aft, y right, z up) [in] -> body axes from the CG [m]."""
    d = (np.asarray(point_in) - np.asarray(cg_in)) * IN
    return np.array([-d[0], d[1], -d[2]])


def _location(element) -> list[float]:
    return [float(element.find(a).text) for a in ("x", "y", "z")]


def test_builtin_configs_load_with_their_types():
    for name, kind, approximate in (("737", "737", False), ("737-phenomena", "737", False), ("787-8", "787-8", False),
                                    ("a330", "A330-300", True)):
        aircraft = load_aircraft(name)
        assert aircraft.type == kind and aircraft.approximate is approximate
        assert aircraft.thrust_model is not None and len(aircraft.engines) == 2
        assert aircraft.flap_table is not None and aircraft.side_force
    assert load_aircraft().source == str(DEFAULT_AIRCRAFT)
    with pytest.raises(FileNotFoundError, match=r"aircraft config 'b747' does not exist \(built-in: \['737', '737-phenomena', '787-8', 'a330'\]\)"):
        load_aircraft("b747")


def test_787_8_config_is_the_jsbsim_model():
    ac = load_aircraft("787-8")
    fdm = _fdm("787-8")
    fdm["ic/h-agl-ft"], fdm["ic/vc-kts"] = 1000.0, 150.0
    fdm.run_ic()
    assert ac.mass == pytest.approx(fdm["inertia/mass-slugs"] * 14.593902937, rel=1e-6)
    assert ac.Ixx == pytest.approx(fdm["inertia/ixx-slugs_ft2"] * SLUG_FT2, rel=1e-6)
    assert ac.Iyy == pytest.approx(fdm["inertia/iyy-slugs_ft2"] * SLUG_FT2, rel=1e-6)
    assert ac.Izz == pytest.approx(fdm["inertia/izz-slugs_ft2"] * SLUG_FT2, rel=1e-6)
    assert ac.Ixz == pytest.approx(-fdm["inertia/ixz-slugs_ft2"] * SLUG_FT2, rel=1e-5)  # JSBSim's +J13
    cg = [fdm["inertia/cg-x-in"], fdm["inertia/cg-y-in"], fdm["inertia/cg-z-in"]]
    np.testing.assert_allclose(ac.cg_structural, np.asarray(cg) * IN, atol=1e-5)
    assert ac.S == pytest.approx(fdm["metrics/Sw-sqft"] * 0.3048**2, rel=1e-6)
    assert ac.b == pytest.approx(fdm["metrics/bw-ft"] * 0.3048) and ac.cbar == pytest.approx(fdm["metrics/cbarw-ft"] * 0.3048)
    root = _xml("787-8")
    gear = {c.get("name"): _location(c.find("location")) for c in root.iter("contact")}
    main = 0.5 * (np.asarray(gear["LEFT_MAIN"]) + np.asarray(gear["RIGHT_MAIN"]))
    np.testing.assert_allclose(ac.radio_altimeter, _body(main, cg), atol=1e-5)
    assert ac.gear_height == pytest.approx(_body(main, cg)[2], abs=1e-5)
    arp = _location(root.find("metrics").find("location[@name='AERORP']"))
    np.testing.assert_allclose(ac.aero_reference_point, _body(arp, cg), atol=1e-5)
    thrusters = [_location(e.find("thruster").find("location")) for e in root.iter("engine")]
    for engine, position in zip(ac.engines, thrusters):
        np.testing.assert_allclose(engine.position, _body(position, cg), atol=1e-5)
    # the engine file's tables (rows: Mach, columns: density altitude [ft])
    engine = ET.parse(_jsbsim_root("787-8") / "engine" / "trent_1000.xml").getroot()
    assert ac.thrust_model.max_thrust == pytest.approx(float(engine.findtext("milthrust")) * LBF)
    for name, mach, table in (("IdleThrust", ac.thrust_model.idle_mach, ac.thrust_model.idle_table),
                              ("MilThrust", ac.thrust_model.mil_mach, ac.thrust_model.mil_table)):
        rows = [r.split() for r in engine.find(f"function[@name='{name}']").findtext("table/tableData").strip().splitlines()]
        np.testing.assert_allclose(np.asarray(rows[0], float) * 0.3048, ac.thrust_model.density_altitude)
        np.testing.assert_allclose([float(r[0]) for r in rows[1:]], mach)
        np.testing.assert_allclose([[float(v) for v in r[1:]] for r in rows[1:]], table)


def test_737_radio_altimeter_is_the_main_gear_of_the_model():
    ac = load_aircraft("737")
    gear = {c.get("name"): _location(c.find("location")) for c in _xml("737").iter("contact")}
    main = 0.5 * (np.asarray(gear["Left Main Gear"]) + np.asarray(gear["Right Main Gear"]))
    cg = np.asarray(ac.cg_structural) / IN
    np.testing.assert_allclose(ac.radio_altimeter, _body(main, cg), atol=2e-5)


@pytest.mark.parametrize("model", ["737", "787-8"])
def test_radio_height_is_jsbsims_main_gear_height(model):
    """h_radio = h_cg - (L_EB r)_down against JSBSim's gear AGL in a pitched, banked descent."""
    ac = load_aircraft(model)
    fdm = _fdm(model)
    fdm["ic/h-agl-ft"], fdm["ic/vc-kts"], fdm["ic/gamma-deg"] = 200.0, 150.0, -3.0
    fdm["ic/phi-deg"], fdm["gear/gear-cmd-norm"] = 10.0, 1.0
    fdm.run_ic()
    for _ in range(120):
        fdm.run()
    x = np.zeros(len(km.BASE_STATES))
    x[km.PHI], x[km.THE] = fdm["attitude/phi-rad"], fdm["attitude/theta-rad"]
    x[km.H] = fdm["position/h-agl-ft"] * 0.3048
    assert abs(x[km.PHI]) > math.radians(5.0) and abs(x[km.THE]) > math.radians(2.0)
    gear_agl = 0.5 * (fdm["gear/unit[1]/AGL-ft"] + fdm["gear/unit[2]/AGL-ft"]) * 0.3048
    predicted, _ = km.measurement("h_radio", x, np.array([*ac.radio_altimeter, 0.0]))
    assert predicted == pytest.approx(gear_agl, abs=1e-4)
    assert x[km.H] - gear_agl > 1.0  # the CG is well above the gear


def test_radio_height_gradient_matches_finite_differences(rng):
    x = rng.normal(0.0, 0.3, len(km.BASE_STATES))
    antenna = (-2.3, 0.4, 4.3)
    _, h = km.radio_height(x, antenna)
    eps = 1e-6
    fd = np.array([(km.radio_height(x + eps * e, antenna)[0] - km.radio_height(x - eps * e, antenna)[0]) / (2 * eps)
                   for e in np.eye(len(x))])
    np.testing.assert_allclose(h, fd, atol=1e-8)
    # level and wings level: the radio height is the CG height less the point's depth below it
    level = np.zeros(len(km.BASE_STATES))
    level[km.H] = 10.0
    assert km.radio_height(level, antenna)[0] == pytest.approx(10.0 - 4.3)


def test_flap_angle_through_the_table():
    ac = load_aircraft("737")
    np.testing.assert_allclose(np.degrees(ac.flap_angle([0.0, 0.1875, 0.9375, 1.0])), [0.0, 1.5, 35.0, 40.0])
    with pytest.raises(ValueError, match=r"1 flap value\(s\) outside the flap_table's range \[0, 1\], first -0.1"):
        ac.flap_angle([0.5, -0.1])
    import dataclasses

    with pytest.raises(ValueError, match="has no flap_table"):
        dataclasses.replace(ac, flap_table=None).flap_angle([0.5])


def _write(tmp_path, edit, source=DEFAULT_AIRCRAFT):
    raw = yaml.safe_load(Path(source).read_text())
    edit(raw)
    path = tmp_path / "aircraft.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


@pytest.mark.parametrize("edit, error, message", [
    (lambda r: r.update(mass="heavy"), ConfigTypeError, r"aircraft.yaml: mass: expected float, got 'heavy'"),
    (lambda r: r.update(wingspan=30.0), ConfigError, r"aircraft.yaml: wingspan: unknown key; _AircraftFile takes"),
    (lambda r: r.pop("reference"), ConfigError, r"aircraft.yaml: reference: required key is missing"),
    (lambda r: r["reference"].update(b=-1.0), ConfigError, r"aircraft.yaml: reference: b must be positive, got -1.0"),
    (lambda r: r["side_force"].update(CYx={"mean": 0, "std": 1}), ConfigError, r"side_force.CYx: unknown key; side_force takes \['CY0', 'CYb', 'CYdr'\]"),
    (lambda r: r["side_force"]["CYb"].update(std=0.0), ConfigError, r"side_force.CYb: a prior needs a finite mean and std > 0"),
    (lambda r: r["engines"][0].update(position=[1.0, 2.0]), ConfigError, r"engines\[0\].position: expected 3 items, got 2"),
    (lambda r: r.update(engines=[]), ConfigError, r"engines must be a non-empty list"),
    (lambda r: r.update(flap_table={0.0: 0.0}), ConfigError, r"flap_table needs >= 2 entries"),
    (lambda r: r.update(radio_altimeter=[0.0, 0.0, "low"]), ConfigTypeError, r"radio_altimeter\[2\]: expected float, got 'low'"),
])
def test_config_errors_name_the_file_and_key(tmp_path, edit, error, message):
    with pytest.raises(error, match=message):
        load_aircraft(_write(tmp_path, edit))


def test_radio_altimeter_defaults_to_gear_height_below_the_cg(tmp_path):
    ac = load_aircraft(_write(tmp_path, lambda r: r.pop("radio_altimeter")))
    assert ac.radio_altimeter == (0.0, 0.0, ac.gear_height)


def test_every_builtin_config_has_consistent_mass_properties():
    # the A330 estimate is a real body: each moment of inertia at most the sum of the other two
    # (JSBSim's 787-8, a YASim solver's numbers, is not: Izz 32.8e6 > Ixx + Iyy 22.3e6 kg m^2)
    a330 = load_aircraft("a330")
    assert a330.Izz <= a330.Ixx + a330.Iyy and a330.Iyy <= a330.Ixx + a330.Izz
    for path in sorted(AIRCRAFT_DIR.glob("*.yaml")):
        ac = load_aircraft(path)
        assert abs(ac.Ixz) < 0.1 * ac.Izz, path.name
        assert 0.5 < ac.gear_height < 8.0 and ac.radio_altimeter[2] == pytest.approx(ac.gear_height, abs=1e-3), path.name


@pytest.mark.slow
def test_state_h_is_the_cg_height_on_a_jsbsim_landing():
    """docs/interfaces.md: the state's h is the CG height above the runway (the radio height is
    the main gear's, 1.3 m lower at 5 deg pitch on the 737) and the processed h_b the truth's."""
    from neurofuzzy.errors import DataWarning, FilterWarning
    from neurofuzzy.flight.coefficients import extract_coefficients
    from neurofuzzy.flight.compat import reconstruct
    from neurofuzzy.flight.fdr import read_fdr
    from neurofuzzy.simulation.simulate import simulate

    fdr_table, truth = simulate("short_final")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", (DataWarning, FilterWarning))
        record = read_fdr(fdr_table)
        state = reconstruct(record)
        processed = extract_coefficients(state, record)
    air = state[(state["t"] > 3.0) & (state["t"] < truth.attrs["touchdown_time"])]
    error = air["h"] - np.interp(air["t"], truth["t"], truth["h"])
    assert abs(error.mean()) < 0.2 and np.sqrt(np.mean(error**2)) < 0.3  # 1.25 m low before
    rows = processed[processed["airborne"] & (processed["t"] > 3.0)]
    h_b_error = rows["h_b"] - np.interp(rows["t"], truth["t"], truth["h_b"])
    assert np.sqrt(np.mean(h_b_error**2)) < 0.01  # 0.043 before
