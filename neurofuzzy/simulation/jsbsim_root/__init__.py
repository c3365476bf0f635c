"""The project's own JSBSim root folder: the packaged transports without network sockets.

``aircraft/737/737.xml`` is JSBSim 1.3.3's ``aircraft/737/737.xml`` (GPL, Dave Culp / Aeromatic)
with one change: the ``<input port="5137"/>`` telnet socket and the ``<input port="5139">``
UDP socket at the end of the file are removed, so that several simulations can run at once
(the packaged file makes a second instance fail to bind). ``aircraft/787-8/787-8.xml`` is
JSBSim 1.3.3's Boeing 787-8 (FlightGear's FDM), unchanged: it opens no sockets.
``engine/CFM56.xml``, ``engine/trent_1000.xml`` and ``engine/direct.xml`` are the packaged
engine and thruster files they reference, unchanged. Regenerate after a JSBSim upgrade by
copying those files from ``jsbsim.get_default_root_dir()`` and deleting any ``<input ...>``
socket elements.

What differs between the models is read from their XML here, never hard-coded per type: the
surface gearing (``aerosurface_scale`` ranges), the flap kinematic (which property it drives:
``fcs/flap-pos-norm`` on the 737, ``fcs/flap-pos-deg`` on the 787-8) and the name of the
alpha-dot pitching moment. The flap angle of a normalised position is the aircraft config's
``flap_table`` (``configs/aircraft/*.yaml``).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from functools import lru_cache
from pathlib import Path

import jsbsim
import numpy as np

__all__ = ["ROOT", "open_fdm", "surface_gearing", "flap_settings", "alpha_dot_moment", "SURFACE_POSITIONS",
           "FLAP_COMMAND", "FLAP_POSITION"]

ROOT = Path(__file__).resolve().parent
#: surface-position properties of the elevator, (left) aileron and rudder
SURFACE_POSITIONS = {"de": "fcs/elevator-pos-rad", "da": "fcs/left-aileron-pos-rad", "dr": "fcs/rudder-pos-rad"}
#: the flap command and the normalised flap position (the flap_table's keys) of every model here
FLAP_COMMAND = "fcs/flap-cmd-norm"
FLAP_POSITION = "fcs/flap-pos-norm"
_ALPHA_DOT = "aero/alphadot-rad_sec"


def _xml(model: str) -> ET.Element:
    path = ROOT / "aircraft" / model / f"{model}.xml"
    if not path.is_file():
        available = sorted(p.name for p in (ROOT / "aircraft").iterdir() if p.is_dir())
        raise ValueError(f"JSBSim model {model!r} is not in {ROOT / 'aircraft'}; available: {available}")
    return ET.parse(path).getroot()


@lru_cache(maxsize=None)
def surface_gearing(model: str) -> dict[str, float]:
    """Surface deflection per unit normalised command [rad], ``{"de", "da", "dr"}``, read from
    the ``aerosurface_scale`` ranges of ``aircraft/<model>/<model>.xml`` in :data:`ROOT`."""
    gearing = {}
    for comp in _xml(model).iter("aerosurface_scale"):
        out = (comp.findtext("output") or "").strip()
        for key, name in SURFACE_POSITIONS.items():
            if out == name:
                gearing[key] = float(comp.find("range").findtext("max"))
    missing = sorted(set(SURFACE_POSITIONS) - set(gearing))
    if missing:
        raise ValueError(f"{model}.xml: no aerosurface_scale with output for {missing}")
    return gearing


@lru_cache(maxsize=None)
def _flap_kinematic(model: str) -> tuple[str, float]:
    """(output property, largest traverse position) of the kinematic driven by the flap command."""
    for comp in _xml(model).iter("kinematic"):
        if (comp.findtext("input") or "").strip() == FLAP_COMMAND:
            positions = [float(s.findtext("position")) for s in comp.iter("setting")]
            return (comp.findtext("output") or "").strip(), max(positions)
    raise ValueError(f"{model}.xml: no kinematic with input {FLAP_COMMAND}")


def flap_settings(model: str, flap_table, angle: float) -> dict[str, float]:
    """Properties that put the flaps of ``model`` at ``angle`` [rad] at once: the command and the
    flap kinematic's output (so that no flap travel follows ``run_ic``), plus
    ``fcs/flap-pos-norm`` where the kinematic drives another property.

    ``flap_table`` is the aircraft config's ``(keys, angles [rad])``: normalised position ->
    angle. In both models here the normalised position is the traverse fraction, which is also
    the command. Raises ``ValueError`` for an angle outside the table.
    """
    keys, angles = (np.asarray(a, dtype=float) for a in flap_table)
    if not angles[0] <= angle <= angles[-1]:
        raise ValueError(f"flap angle {np.degrees(angle):g} deg is outside {model}'s flap_table "
                         f"[{np.degrees(angles[0]):g}, {np.degrees(angles[-1]):g}] deg")
    norm = float(np.interp(angle, angles, keys))
    output, top = _flap_kinematic(model)
    return {FLAP_COMMAND: norm, output: norm * top, FLAP_POSITION: norm}


@lru_cache(maxsize=None)
def alpha_dot_moment(model: str) -> str:
    """The property of the pitching moment due to alpha-dot [lbf ft] (the function of the PITCH
    axis that multiplies ``aero/alphadot-rad_sec``): ``aero/coefficient/Cmadot`` on the 737,
    ``aero/moment/Pitch_alphadot`` on the 787-8."""
    for axis in _xml(model).iter("axis"):
        if axis.get("name") != "PITCH":
            continue
        for function in axis.iter("function"):
            if any((p.text or "").strip() == _ALPHA_DOT for p in function.iter("property")):
                return function.get("name")
    raise ValueError(f"{model}.xml: no PITCH-axis function of {_ALPHA_DOT}")


def open_fdm(model: str, dt: float, *, aircraft_path: Path | None = None) -> jsbsim.FGFDMExec:
    """A quiet ``FGFDMExec`` on :data:`ROOT` with ``model`` loaded, time step ``dt`` [s], the
    fuel frozen (constant mass and CG) and JSBSim's own turbulence off. ``aircraft_path``: a
    folder holding ``<model>/<model>.xml`` to load instead of :data:`ROOT`'s (a derived copy,
    such as the wind tunnel's; engines still from :data:`ROOT`).

    Raises ``ValueError`` naming the model and the folder when ``aircraft/<model>/<model>.xml``
    is not there.
    """
    _xml(model)
    # JSBSim's banner and load messages go to stdout unless its static debug level is 0
    jsbsim.FGJSBBase().debug_lvl = 0
    fdm = jsbsim.FGFDMExec(str(ROOT))
    fdm.set_debug_level(0)
    fdm.disable_output()
    if aircraft_path is None:
        loaded = fdm.load_model(model)
    else:
        loaded = fdm.load_model_with_paths(model, str(aircraft_path), str(ROOT / "engine"), str(ROOT / "systems"))
    if not loaded:
        raise ValueError(f"JSBSim could not load model {model!r} from {aircraft_path or ROOT}")
    fdm.set_dt(dt)
    # constant mass, CG and inertia (the values of the aircraft config): no fuel burn over a
    # landing of a few minutes, so the aircraft constants and the true derivatives about the CG
    # hold for the whole flight
    fdm["propulsion/fuel_freeze"] = 1.0
    # no built-in turbulence (its MIL-spec model adds rotational p, q, r turbulence, pitfall 5 of
    # notes/jsbsim-737.md); the wind field feeds translational gusts into atmosphere/gust-*
    fdm["atmosphere/turb-type"] = 0.0
    return fdm
