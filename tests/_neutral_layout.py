"""Test support: a flight written in a neutral decoded layout, with the mapping written for it.

As a recorder file from another source would be: its own column names, one time column, each
column holding values only at its channel's own instants (GPS latitude at 0.75 + k s, longitude at
0.875 + k s), a magnetic heading, a normalised flap position (0..1, the 737's flap_table), no
first-line meta (the runway, field elevation and touchdown time come from the mapping), and
optionally no pressure altitude. Built from a truth table with the project's recorder emulation.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from neurofuzzy.flight.aircraft import load_aircraft
from neurofuzzy.flight.fdr import load_mapping
from neurofuzzy.simulation.recorder import RecorderConfig, record

# canonical channel -> (column, unit) of the neutral layout
NEUTRAL = {
    "a_x": ("LONG_ACC", "g"), "a_y": ("LAT_ACC", "g"), "a_N": ("VERT_ACC", "g"),
    "theta": ("PITCH_ATT", "deg"), "phi": ("ROLL_ATT", "deg"), "psi": ("HDG_MAG", "deg"),
    "V_G": ("GND_SPD", "kt"), "drift": ("DRIFT_ANG", "deg"), "hdot": ("VERT_SPD", "ft/min"),
    "alpha": ("AOA", "deg"), "V_a": ("CAS", "kt"), "de": ("ELEV", "deg"), "da": ("AIL", "deg"),
    "dr": ("RUD", "deg"), "ds": ("STAB", "deg"), "df": ("FLAP_POS", "-"), "N1_1": ("N1_L", "%"),
    "N1_2": ("N1_R", "%"), "N2_1": ("N2_L", "%"), "N2_2": ("N2_R", "%"),
    "wind_speed": ("WIND_SPD", "kt"), "wind_from": ("WIND_DIR", "deg"), "h_radio": ("RAD_ALT", "ft"),
    "lat": ("GPS_LAT", "deg"), "lon": ("GPS_LON", "deg"), "h_p": ("PRESS_ALT", "ft"),
    "T_s": ("SAT", "degC"), "wow": ("WOW", "-"),
}
MAGNETIC_VARIATION_DEG = -3.0  # 3 deg west: magnetic heading = true heading + 3 deg


def neutral_layout(truth: pd.DataFrame, *, field_elevation_ft: float, pressure_altitude: bool = True,
                   seed: int = 0) -> tuple[pd.DataFrame, dict]:
    """``(table, mapping)``: the truth recorded in the neutral layout, and its mapping as a dict
    (the form of a ``configs/fdr/*.yaml``). ``field_elevation_ft`` is the runway's elevation."""
    config = RecorderConfig.from_dict({"channels": {"lat": {"phase": 0.75}, "lon": {"phase": 0.875}}})
    own = record(truth, config, seed=seed)
    columns = {cm.columns[0]: name for name, cm in load_mapping("neurofuzzy").channels.items()}
    table = pd.DataFrame({"TIME": own["t_s"]})
    for column, name in columns.items():
        values = own[column].to_numpy(dtype=float)
        if name == "psi":
            values = np.mod(values - MAGNETIC_VARIATION_DEG, 360.0)  # magnetic = true - variation
        if name == "df":
            # the flap surface angle as the normalised position of the 737's flap table, 1/1024 LSB
            keys, angles = load_aircraft("737").flap_table
            values = np.round(np.interp(np.radians(values), angles, keys) * 1024.0) / 1024.0
        if name == "h_p" and not pressure_altitude:
            continue
        table[NEUTRAL[name][0]] = values
    mapping = {
        "name": "neutral",
        "description": "a simulated flight in a neutral decoded layout (tests/_neutral_layout.py)",
        "aircraft_type": "737",
        "time": {"column": "TIME", "unit": "s"},
        "magnetic_variation_deg": MAGNETIC_VARIATION_DEG,
        "runway": {"heading_deg": math.degrees(truth.attrs["runway_heading"]), "field_elevation_ft": field_elevation_ft},
        "touchdown_time_s": float(truth.attrs["touchdown_time"]),
        "channels": {},
    }
    for name, (column, unit) in NEUTRAL.items():
        if name == "h_p" and not pressure_altitude:
            continue
        entry = {"column": column, "unit": unit}
        if name == "psi":
            entry["heading"] = "magnetic"
        if name == "V_a":
            entry["airspeed"] = "cas"
        if name == "df":
            entry["lookup"] = "flap_table"
        mapping["channels"][name] = entry
    return table, mapping
