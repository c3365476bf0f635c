"""Processing of recorded flight data: FDR files, compatibility check, coefficients.

The simulator that makes FDR files (JSBSim, pilot, wind fields, recorder emulation, the
wind-tunnel truth) is :mod:`neurofuzzy.simulation`; nothing here imports it.
"""

from neurofuzzy._lazy import lazy_names

#: Public name -> the module that defines it; each loads on first use.
_PUBLIC: dict[str, str] = {
    # FDR files
    "read_fdr": "neurofuzzy.flight.fdr",
    "write_fdr": "neurofuzzy.flight.fdr",
    "FDRRecord": "neurofuzzy.flight.fdr",
    "Channel": "neurofuzzy.flight.fdr",
    # aircraft, thrust, coefficients, reduced frequencies
    "Aircraft": "neurofuzzy.flight.aircraft",
    "load_aircraft": "neurofuzzy.flight.aircraft",
    "thrust": "neurofuzzy.flight.engine",
    "extract_coefficients": "neurofuzzy.flight.coefficients",
    "CoefficientOptions": "neurofuzzy.flight.coefficients",
    "reduced_frequency": "neurofuzzy.flight.reduced_frequency",
    # resampling and compatibility check
    "reconstruct": "neurofuzzy.flight.compat",
    "CompatOptions": "neurofuzzy.flight.compat",
    "wind_table": "neurofuzzy.flight.compat",
    "resample": "neurofuzzy.flight.resample",
    "trajectory_vs_gps": "neurofuzzy.flight.trajectory",
    # what a record's channels can hold: the Wiener bound of the angular accelerations
    "RecordedChannel": "neurofuzzy.flight.information",
    "acceleration_bound": "neurofuzzy.flight.information",
    "coherent_bound": "neurofuzzy.flight.information",
}

__all__ = list(_PUBLIC)
__getattr__, __dir__ = lazy_names(__name__, _PUBLIC, globals())
