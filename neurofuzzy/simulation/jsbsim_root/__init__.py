"""The project's own JSBSim root folder: the packaged Boeing 737 without its network sockets.

``aircraft/737/737.xml`` is JSBSim 1.3.3's ``aircraft/737/737.xml`` (GPL, Dave Culp / Aeromatic)
with one change: the ``<input port="5137"/>`` telnet socket and the ``<input port="5139">``
UDP socket at the end of the file are removed, so that several simulations can run at once
(the packaged file makes a second instance fail to bind). ``engine/CFM56.xml`` and
``engine/direct.xml`` are the packaged engine and thruster files it references, unchanged.
Regenerate after a JSBSim upgrade by copying those three files from
``jsbsim.get_default_root_dir()`` and deleting the ``<input ...>`` elements.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from functools import lru_cache
from pathlib import Path

import jsbsim
import numpy as np

__all__ = ["ROOT", "open_fdm", "surface_gearing", "flap_norm", "flap_angle", "SURFACE_POSITIONS"]

ROOT = Path(__file__).resolve().parent
# Boeing 737 flap detents [deg] against JSBSim's fcs/flap-pos-norm (the 8 equal steps of the
# 737.xml flap traverse; fcs/flap-pos-deg stays 0 in this model)
_FLAP_NORM = (0.0, 0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875, 1.0)
_FLAP_DEG = (0.0, 1.0, 2.0, 5.0, 10.0, 15.0, 25.0, 30.0, 40.0)
#: surface-position properties of the elevator, (left) aileron and rudder
SURFACE_POSITIONS = {"de": "fcs/elevator-pos-rad", "da": "fcs/left-aileron-pos-rad", "dr": "fcs/rudder-pos-rad"}


def flap_norm(angle):
    """``fcs/flap-pos-norm`` of a flap angle [rad] (float or array), by the 737 detent table."""
    return np.interp(np.degrees(angle), _FLAP_DEG, _FLAP_NORM)


def flap_angle(norm):
    """Flap angle [rad] of ``fcs/flap-pos-norm`` (float or array), by the 737 detent table."""
    return np.radians(np.interp(norm, _FLAP_NORM, _FLAP_DEG))


@lru_cache(maxsize=None)
def surface_gearing(model: str) -> dict[str, float]:
    """Surface deflection per unit normalised command [rad], ``{"de", "da", "dr"}``, read from
    the ``aerosurface_scale`` ranges of ``aircraft/<model>/<model>.xml`` in :data:`ROOT`."""
    tree = ET.parse(ROOT / "aircraft" / model / f"{model}.xml")
    gearing = {}
    for comp in tree.iter("aerosurface_scale"):
        out = (comp.findtext("output") or "").strip()
        for key, name in SURFACE_POSITIONS.items():
            if out == name:
                gearing[key] = float(comp.find("range").findtext("max"))
    missing = sorted(set(SURFACE_POSITIONS) - set(gearing))
    if missing:
        raise ValueError(f"{model}.xml: no aerosurface_scale with output for {missing}")
    return gearing


def open_fdm(model: str, dt: float) -> jsbsim.FGFDMExec:
    """A quiet ``FGFDMExec`` on :data:`ROOT` with ``model`` loaded, time step ``dt`` [s], the
    fuel frozen (constant mass and CG) and JSBSim's own turbulence off.

    Raises ``ValueError`` naming the model and the folder when ``aircraft/<model>/<model>.xml``
    is not there.
    """
    if not (ROOT / "aircraft" / model / f"{model}.xml").is_file():
        available = sorted(p.name for p in (ROOT / "aircraft").iterdir() if p.is_dir())
        raise ValueError(f"JSBSim model {model!r} is not in {ROOT / 'aircraft'}; available: {available}")
    # JSBSim's banner and load messages go to stdout unless its static debug level is 0
    jsbsim.FGJSBBase().debug_lvl = 0
    fdm = jsbsim.FGFDMExec(str(ROOT))
    fdm.set_debug_level(0)
    fdm.disable_output()
    if not fdm.load_model(model):
        raise ValueError(f"JSBSim could not load model {model!r} from {ROOT}")
    fdm.set_dt(dt)
    # constant mass, CG and inertia (the values of configs/aircraft/737.yaml): no fuel burn over
    # a landing of a few minutes, so the aircraft constants and the true derivatives about the
    # CG hold for the whole flight
    fdm["propulsion/fuel_freeze"] = 1.0
    # no built-in turbulence (its MIL-spec model adds rotational p, q, r turbulence, pitfall 5 of
    # notes/jsbsim-737.md); the wind field feeds translational gusts into atmosphere/gust-*
    fdm["atmosphere/turb-type"] = 0.0
    return fdm
