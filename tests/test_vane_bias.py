"""The sideslip offset and the vane bias of the compatibility check, on flights of known truth.

The kinematics fix beta only up to a constant offset, which trades with a steady crosswind; the
side-force relation a_y = qbar S / m (CY0 + CYb beta + CYdr dr) fixes it only as well as CY0 is
known. With the aircraft configs' CY0 prior (``side_force_offset_std=None``: 1-sigma 0.02, about
1 deg of beta) the offset is left to that prior and to whatever the wind's random walk cannot
follow; by default the prior's 1-sigma is 0.01 (compat.py, "Observability").
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from neurofuzzy.errors import NeurofuzzyWarning
from neurofuzzy.flight.compat import reconstruct
from neurofuzzy.simulation.recorder import RecorderConfig
from _family import reconstructed_member
from test_compat import DEG, _flight, _record

KT = 1852.0 / 3600.0


def _error(state, truth, column, rows):
    """The state's error against the truth at ``rows`` ``(m,)`` (truth interpolated to its times)."""
    return (state[column] - np.interp(state["t"], truth["t"], truth[column]))[rows].to_numpy()


@pytest.fixture(scope="module")
def straight_states():
    """A straight synthetic approach in a steady crosswind (truth CY0 = 0), reconstructed with the
    default CY0 prior (0 +- 0.01) and the config's (0 +- 0.02); rows before the end (the
    smoother's edge left out)."""
    truth = _flight(120.0, turns=False, cy_beta=-1.19, seed=3)
    record = _record(truth)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NeurofuzzyWarning)
        default, config = reconstruct(record), reconstruct(record, side_force_offset_std=None)
    return truth, default, config, default["t"].to_numpy() < 90.0


def test_cy0_prior_is_the_option_in_place_of_the_config(straight_states):
    _, default, config, _ = straight_states
    assert default["CY0_std"].iloc[0] == pytest.approx(0.01, rel=0.05)
    assert config["CY0_std"].iloc[0] == pytest.approx(0.02, rel=0.05)  # the 737 config's


def test_the_cy0_prior_bounds_the_sideslip_offset(straight_states):
    # the smoothed beta 1-sigma: the kinematics leave the offset to the CY0 prior (1.13 -> 0.78 deg)
    _, default, config, rows = straight_states
    assert default["beta_std"][rows].median() < 0.8 * config["beta_std"][rows].median()


def test_the_default_prior_gives_the_sideslip_without_offset(straight_states):
    # known answer: the truth's side force has no CY0; with the config's prior the estimate
    # drifts to 0.006 and beta to 0.24 deg off (0.02 deg with the default)
    truth, default, config, rows = straight_states
    assert abs(_error(default, truth, "beta", rows).mean()) < 0.1 * DEG
    assert abs(_error(config, truth, "beta", rows).mean()) > 0.15 * DEG


@pytest.mark.slow
def test_787_crosswind_sideslip_wind_and_vane_bias():
    """Family member 2005 (a tuning seed of bench/natural_accuracy.py): the 787-8 in an 18-kt
    crosswind, moderate turbulence, vane bias +0.675 deg. With the config's CY0 prior the gusts
    near the ground pulled CY0 to 0.017 and the whole approach carried a 0.8-deg sideslip offset
    (beta 0.88 deg, W_y 2.6 kt RMS); with the default 0.36 deg, 1.09 kt; the vane bias within
    0.13 deg either way."""
    flight, truth, state = reconstructed_member(2005)
    scenario = flight.scenario
    t = state["t"]
    rows = ((t > t.iloc[0] + 5.0) & (t < truth.attrs["touchdown_time"])).to_numpy()
    assert math.sqrt(np.mean(_error(state, truth, "beta", rows) ** 2)) < 0.5 * DEG
    assert math.sqrt(np.mean(_error(state, truth, "W_y", rows) ** 2)) < 1.5 * KT
    mid = state[rows].iloc[rows.sum() // 2]
    assert abs(mid["b_alpha"] - RecorderConfig.from_dict(scenario.recorder).biases_si()["alpha"]) < 0.2 * DEG
