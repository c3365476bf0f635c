"""A seeded fleet of simulated landings to try fleet mode on: FDR files, truth and a manifest.

Every flight is a member of the family of natural flights (:mod:`neurofuzzy.simulation.family`),
narrowed to what a quick fleet needs; flight k draws its family seed from
``numpy.random.default_rng([seed, k])``, so flight k is the same whatever N is:

- *normal* flights (:data:`NORMAL`): the JSBSim 737 or 787-8 on a short final from 300-500 ft
  (about 30-45 s of flight) in calm air, a steady crosswind or a wind veering with height, with
  light or moderate turbulence;
- *microburst* flights (:data:`MICROBURST`; ``max(1, N // 8)`` of them, at seeded places in the
  list): the 737 from 1000 ft (about 85 s) through an Oseguera-Bowles microburst of 18-24 kt
  outflow under a light wind, light turbulence (stronger outflows, 24-30 kt, drive the
  project's pilot into the ground at over 100 ft/s: no landing to screen).

Each flight carries the family's recorder errors (biases, time skews, its own noise seed) and no
identification inputs.

Written into ``out``::

    manifest.csv              flight, path, mapping, aircraft, runway_heading_deg, field_elevation_ft
    fdr/<flight>.csv          the FDR file (neurofuzzy.flight.fdr.write_fdr)
    truth/<flight>.csv        the truth table (SI, docs/interfaces.md), and <flight>.derivatives.csv
    stories.csv               the seeded choices of every flight, its touchdown, and the truth's
                              max 1-km F-bar and whether it exceeds the threshold (the answer key)

This module imports the simulator; the rest of :mod:`neurofuzzy.fleet` never does.
"""

from __future__ import annotations

import csv
import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from neurofuzzy.analysis.windshear import WindshearConfig, hazard_table
from neurofuzzy.flight.fdr import write_fdr
from neurofuzzy.flight.units import FOOT
from neurofuzzy.simulation.family import FamilyOptions, natural_flight
from neurofuzzy.simulation.simulate import Scenario, landing_summary, simulate

__all__ = ["FleetFlight", "fleet_scenarios", "simulate_fleet", "NORMAL", "MICROBURST"]

#: what the fleet's normal and microburst flights draw from the family
NORMAL = FamilyOptions(aircraft=("737", "787-8"), stories=("calm", "crosswind", "veering"), turbulence=("light", "moderate"),
                       start_height_ft=(300.0, 500.0), rollout_s=3.0)
MICROBURST = FamilyOptions(aircraft=("737",), stories=("microburst",), turbulence=("light",),
                           start_height_ft=(1000.0, 1000.0), microburst_outflow_kt=(18.0, 24.0), rollout_s=3.0)


@dataclass(frozen=True)
class FleetFlight:
    """One flight of the fleet: its name, the scenario it flies and the seeded ``story`` (plain
    numbers and strings: what was varied and how)."""

    flight: str
    scenario: Scenario
    story: dict


def fleet_scenarios(n: int, seed: int = 0, *, microbursts: int | None = None) -> list[FleetFlight]:
    """The ``n`` flights of a fleet (module docstring); ``microbursts``: how many of them meet a
    microburst (default ``max(1, n // 8)``)."""
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"N must be a positive number of flights, got {n!r}")
    count = max(1, n // 8) if microbursts is None else microbursts
    if not 0 <= count <= n:
        raise ValueError(f"microbursts must be within 0..{n}, got {count!r}")
    chosen = set(np.random.default_rng([seed, n, count]).permutation(n)[:count].tolist())
    flights = []
    for k in range(n):
        member = int(np.random.default_rng([seed, k]).integers(0, 2**31 - 1))
        burst = k in chosen
        natural = natural_flight(member, MICROBURST if burst else NORMAL)
        name = f"F{k + 1:03d}"
        kind = "microburst" if burst else "normal"
        scenario = dataclasses.replace(natural.scenario, name=name, description=f"fleet flight {name}: {kind}")
        flights.append(FleetFlight(name, scenario, {"flight": name, "kind": kind, "family_seed": member,
                                                    **natural.story, "seed": scenario.seed}))
    return flights


def _write_csv(frame: pd.DataFrame, path: Path) -> None:
    np.savetxt(path, frame.to_numpy(dtype=float), fmt="%.10g", delimiter=",", header=",".join(frame.columns),
               comments="")


def simulate_fleet(n: int, out: str | Path, *, seed: int = 0, microbursts: int | None = None,
                   on_flight: Callable[[dict], None] | None = None) -> Path:
    """Simulate the fleet of :func:`fleet_scenarios` into ``out`` (module docstring); returns the
    manifest's path. ``on_flight`` is called with each flight's story (touchdown and truth
    F-bar added) as it is written."""
    out = Path(out)
    flights = fleet_scenarios(n, seed, microbursts=microbursts)
    for folder in ("fdr", "truth"):
        (out / folder).mkdir(parents=True, exist_ok=True)
    threshold = WindshearConfig().threshold
    stories, manifest = [], []
    for flight in flights:
        fdr, truth = simulate(flight.scenario)
        write_fdr(fdr, out / "fdr" / f"{flight.flight}.csv")
        _write_csv(truth, out / "truth" / f"{flight.flight}.csv")
        _write_csv(truth.attrs["derivatives"], out / "truth" / f"{flight.flight}.derivatives.csv")
        landing = landing_summary(truth)
        truth_f = float(np.nanmax(hazard_table(truth, WindshearConfig())["F_bar"].to_numpy()))
        story = {**flight.story, "touchdown_time_s": round(landing["touchdown_time"], 3),
                 "sink_rate_fps": round(landing["sink_rate"] / FOOT, 2), "truth_max_F_bar": round(truth_f, 4),
                 "truth_exceeds": truth_f > threshold}
        stories.append(story)
        manifest.append({"flight": flight.flight, "path": f"fdr/{flight.flight}.csv", "mapping": "neurofuzzy",
                         "aircraft": flight.story["aircraft"], "runway_heading_deg": flight.scenario.runway.heading_deg,
                         "field_elevation_ft": flight.scenario.runway.elevation_ft})
        if on_flight is not None:
            on_flight(story)
    pd.DataFrame(stories).to_csv(out / "stories.csv", index=False)
    with open(out / "manifest.csv", "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(manifest[0]))
        writer.writeheader()
        writer.writerows(manifest)
    return out / "manifest.csv"
