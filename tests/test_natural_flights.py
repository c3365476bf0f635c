"""Issue 10's targets on a few flights of the family of natural flights (slow).

Four members (seeds 3000-3003: neither the bench's nor the tuning seeds of
bench/natural_accuracy.py), each simulated, read and reconstructed with the default options.
Asserted on every flight, the targets of issue 10 that the bench's distributions meet at their
90th percentile (bench/README.md, "Issue 10"): accelerometer biases within 0.002 g, the heading
bias within 0.15 deg (GPS track against heading + drift) and p, q, r within 0.3 deg/s RMS. The
vane bias and W_z, whose targets the family does not meet, are asserted at about the bench's worst
flight (0.8 deg and 2.5 kt), so that a regression shows. beta (0.5 deg at the 90th percentile) is
met by the bench's distribution since CY0's prior was narrowed (0.26 / 0.45 deg on the bench seeds,
2026-12-22), not on every flight: seeds 3000 and 3001 give 0.25 and 0.85 deg (1.07 and 1.25 before),
so it is not asserted per flight.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from neurofuzzy.simulation.recorder import RecorderConfig
from _family import reconstructed_member

SEEDS = (3000, 3001, 3002, 3003)
G = 9.80665
KT = 1852.0 / 3600.0


def _rms(state, truth, column) -> float:
    return float(np.sqrt(np.mean((state[column] - np.interp(state["t"], truth["t"], truth[column])) ** 2)))


@pytest.mark.slow
@pytest.mark.parametrize("seed", SEEDS)
def test_natural_flight_meets_the_bias_and_rate_targets(seed):
    flight, truth, state = reconstructed_member(seed)
    scenario = flight.scenario
    airborne = state[(state["t"] > state["t"].iloc[0] + 5.0) & (state["t"] < truth.attrs["touchdown_time"])]
    mid = airborne.iloc[len(airborne) // 2]
    biases = RecorderConfig.from_dict(scenario.recorder).biases_si()
    story = flight.story
    for column, channel in (("b_ax", "a_x"), ("b_ay", "a_y"), ("b_aN", "a_N")):
        assert abs(mid[column] - biases[channel]) / G < 0.002, (column, story)
    assert abs(mid["b_psi"] - biases["psi"]) < math.radians(0.15), story
    for column in ("p", "q", "r"):
        assert _rms(airborne, truth, column) < math.radians(0.3), (column, story)
    assert abs(mid["b_alpha"] - biases["alpha"]) < math.radians(0.8), story
    assert _rms(airborne, truth, "W_z") < 2.5 * KT, story
