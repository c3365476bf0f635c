"""Processing of recorded flight data: FDR files, compatibility check, coefficients.

The simulator that makes FDR files (JSBSim, pilot, wind fields, recorder emulation, the
wind-tunnel truth) is :mod:`neurofuzzy.simulation`; nothing here imports it.
"""

# --- FDR files ---
from neurofuzzy.flight.fdr import Channel, FDRRecord, read_fdr, write_fdr

# --- aircraft, thrust, coefficients, reduced frequencies (issue 4) ---
from neurofuzzy.flight.aircraft import Aircraft, load_aircraft
from neurofuzzy.flight.coefficients import CoefficientOptions, extract_coefficients
from neurofuzzy.flight.engine import thrust
from neurofuzzy.flight.reduced_frequency import reduced_frequency

# --- resampling and compatibility check (issue 4) ---
from neurofuzzy.flight.compat import CompatOptions, reconstruct, wind_table
from neurofuzzy.flight.resample import resample
from neurofuzzy.flight.trajectory import trajectory_vs_gps

__all__: list[str] = [
    # --- FDR files ---
    "read_fdr",
    "write_fdr",
    "FDRRecord",
    "Channel",
    # --- aircraft, thrust, coefficients, reduced frequencies (issue 4) ---
    "Aircraft",
    "load_aircraft",
    "thrust",
    "extract_coefficients",
    "CoefficientOptions",
    "reduced_frequency",
    # --- resampling and compatibility check (issue 4) ---
    "reconstruct",
    "CompatOptions",
    "wind_table",
    "resample",
    "trajectory_vs_gps",
]
