"""The simulator: JSBSim landings in scripted winds, and the FDR files they would leave.

JSBSim scenarios (``configs/scenarios/``), the pilot and autothrottle, identification inputs,
wind fields and turbulence, the recorder emulation and the wind-tunnel truth
(:func:`true_derivatives`). It uses the processing code's frames, units, atmosphere and FDR
writer; the processing code (:mod:`neurofuzzy.flight`) never imports it.
"""

from neurofuzzy.simulation.recorder import RecorderConfig, record
from neurofuzzy.simulation.simulate import load_scenario, simulate
from neurofuzzy.simulation.wind_tunnel import true_derivatives

__all__ = [
    "simulate",
    "load_scenario",
    "record",
    "RecorderConfig",
    "true_derivatives",
]
