"""The pitch relation at the accelerometer's 8-Hz samples on 787-8 flights of the natural family (slow).

Gusts drive the 787-8's q_dot through alpha faster than the 4-Hz attitudes resolve (37-55 % of its
variance above 0.5 Hz on the tuning seeds of bench/natural_accuracy.py, against 6-11 % on the
737); only the 8-Hz a_N sees that part. With the pitch relation at the 4-Hz elevator samples (CN_m
a 3-sample mean) the smoothed q_dot of these members (seeds 3003 and 3004: neither the bench's nor
the tuning seeds) reached R^2 0.62 and 0.59 against the truth; at the a_N samples 0.80 and 0.69.
"""

from __future__ import annotations

import numpy as np
import pytest

from _family import reconstructed_member


@pytest.mark.slow
@pytest.mark.parametrize("seed", (3003, 3004))
def test_pitch_relation_follows_the_gusts_of_the_787(seed):
    flight, truth, state = reconstructed_member(seed)
    assert flight.story["aircraft"] == "787-8"
    airborne = state[(state["t"] > state["t"].iloc[0] + 5.0) & (state["t"] < truth.attrs["touchdown_time"])]
    reference = np.interp(airborne["t"], truth["t"], truth["q_dot"])
    r2 = 1.0 - np.mean((airborne["q_dot"] - reference) ** 2) / np.var(reference)
    assert r2 > 0.65, (r2, flight.story)
