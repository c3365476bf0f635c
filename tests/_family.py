"""A member of the natural family flown and reconstructed with the default options (shared by the
slow tests of the compatibility check on the family)."""

from __future__ import annotations

import dataclasses
import warnings

from neurofuzzy.errors import NeurofuzzyWarning
from neurofuzzy.flight.compat import reconstruct
from neurofuzzy.flight.fdr import read_fdr
from neurofuzzy.simulation.family import natural_flight
from neurofuzzy.simulation.simulate import simulate


def reconstructed_member(seed: int):
    """``(flight, truth, state)``: family member ``seed`` (no wind tunnel), its truth table and
    the default reconstruction of its recorded file."""
    flight = natural_flight(seed)
    scenario = dataclasses.replace(flight.scenario,
                                   derivatives=dataclasses.replace(flight.scenario.derivatives, enabled=False))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NeurofuzzyWarning)
        fdr, truth = simulate(scenario)
        state = reconstruct(read_fdr(fdr), scenario.aircraft_path)
    return flight, truth, state
