"""A seeded fleet of simulated landings to try fleet mode on: FDR files, truth and a manifest.

Every flight is a scenario of ``configs/scenarios`` varied by a seeded generator
(``numpy.random.default_rng([seed, index])``, so flight k is the same whatever N is):

- *normal* flights start from ``short_final.yaml`` (300-500 ft on the glide path, about 30-45 s
  of flight): a runway of four headings; a mean wind of 0-20 kt head wind and 5-25 kt crosswind
  from the left or the right, veering by up to +-30 deg and changing by up to +-6 kt between the
  start and the runway; 0-2 lateral 1-cos gusts of 3-6 kt and at most one vertical gust of 1-3 kt;
  Dryden turbulence of 5-20 kt at 20 ft;
- *microburst* flights (``max(1, N // 8)`` of them, at seeded places in the list) start from
  ``microburst_approach.yaml`` at 1000 ft (about 85 s): an Oseguera-Bowles microburst centred
  2.8-3.6 km before the threshold, 0-300 m off the centre line, radius 600-750 m, outflow
  24-30 kt at 60-90 m, under a light wind of 5-12 kt from a seeded direction; turbulence 5-12 kt.

The recorder of every flight has its own noise seed and constant biases: a_x, a_y +-0.005 g,
a_N +-0.006 g, alpha +-1 deg, heading +-2 deg (file units; ``recorder.channels.<name>.bias``).
No identification inputs (doublets) are added: the scenarios this starts from have none. The
JSBSim 737 is the only aircraft the simulator flies, so the fleet is of one type.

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
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from neurofuzzy.analysis.windshear import WindshearConfig, hazard_table
from neurofuzzy.flight.fdr import write_fdr
from neurofuzzy.flight.units import FOOT
from neurofuzzy.simulation.simulate import Scenario, landing_summary, load_scenario, simulate
from neurofuzzy.simulation.wind import GustConfig, MicroburstConfig, SchedulePoint, TurbulenceConfig

__all__ = ["FleetFlight", "fleet_scenarios", "simulate_fleet", "RUNWAY_HEADINGS_DEG"]

#: The runways of the simulated fleet [deg true].
RUNWAY_HEADINGS_DEG = (53.0, 71.0, 233.0, 251.0)
_NORMAL_BASE, _MICROBURST_BASE = "short_final", "microburst_approach"


@dataclass(frozen=True)
class FleetFlight:
    """One flight of the fleet: its name, the scenario it flies and the seeded ``story`` (plain
    numbers and strings: what was varied and how)."""

    flight: str
    scenario: Scenario
    story: dict


def _wind_point(at: float, heading: float, head_kt: float, cross_kt: float) -> SchedulePoint:
    """A schedule point from head-wind and crosswind components (crosswind from the right +)."""
    speed = math.hypot(head_kt, cross_kt)
    return SchedulePoint(at=at, from_deg=(heading + math.degrees(math.atan2(cross_kt, head_kt))) % 360.0,
                         speed_kt=speed)


def _recorder(rng: np.random.Generator, seed: int) -> tuple[dict, dict]:
    biases = {"a_x": rng.uniform(-0.005, 0.005), "a_y": rng.uniform(-0.005, 0.005),
              "a_N": rng.uniform(-0.006, 0.006), "alpha": rng.uniform(-1.0, 1.0), "psi": rng.uniform(-2.0, 2.0)}
    biases = {k: round(float(v), 4) for k, v in biases.items()}
    return {"seed": seed, "channels": {k: {"bias": v} for k, v in biases.items()}}, biases


def _normal(base: Scenario, rng: np.random.Generator, seed: int) -> tuple[Scenario, dict]:
    heading = float(rng.choice(RUNWAY_HEADINGS_DEG))
    start_ft = float(rng.uniform(300.0, 500.0))
    head, cross = float(rng.uniform(0.0, 20.0)), float(rng.uniform(5.0, 25.0)) * float(rng.choice([-1.0, 1.0]))
    veer, change = float(rng.uniform(-30.0, 30.0)), float(rng.uniform(-6.0, 6.0))
    # start distance (before the threshold): the glide path from the aim point, plus a margin
    x_start = -(start_ft * FOOT / math.tan(math.radians(base.approach.glide_path_deg)) - base.approach.aim_point_m)
    speed0 = math.hypot(head, cross)
    rel0 = math.atan2(cross, head)
    rel1, speed1 = rel0 + math.radians(veer), max(speed0 + change, 1.0)
    schedule = (
        _wind_point(x_start - 1000.0, heading, speed0 * math.cos(rel0), speed0 * math.sin(rel0)),
        _wind_point(1500.0, heading, speed1 * math.cos(rel1), speed1 * math.sin(rel1)),
    )
    gusts = []
    for _ in range(int(rng.integers(0, 3))):
        gusts.append(GustConfig(start_m=float(rng.uniform(x_start, -300.0)), length_m=float(rng.uniform(150.0, 300.0)),
                                amplitude_kt=float(rng.uniform(3.0, 6.0) * rng.choice([-1.0, 1.0])), axis="lateral"))
    if rng.random() < 0.5:
        gusts.append(GustConfig(start_m=float(rng.uniform(x_start, -300.0)), length_m=float(rng.uniform(200.0, 300.0)),
                                amplitude_kt=float(rng.uniform(1.0, 3.0)), axis="vertical"))
    turbulence = float(rng.uniform(5.0, 20.0))
    recorder, biases = _recorder(rng, seed)
    wind = dataclasses.replace(base.wind, schedule=schedule, gusts=tuple(gusts),
                               turbulence=TurbulenceConfig(wind_20ft_kt=turbulence), microbursts=())
    scenario = dataclasses.replace(
        base, seed=seed, runway=dataclasses.replace(base.runway, heading_deg=heading),
        approach=dataclasses.replace(base.approach, start_height_ft=start_ft), wind=wind, recorder=recorder)
    story = {"kind": "normal", "runway_heading_deg": heading, "start_height_ft": round(start_ft, 1),
             "headwind_kt": round(head, 2), "crosswind_kt": round(cross, 2), "veer_deg": round(veer, 2),
             "wind_change_kt": round(change, 2), "gusts": len(gusts), "turbulence_kt": round(turbulence, 2),
             **{f"bias_{k}": v for k, v in biases.items()}}
    return scenario, story


def _microburst(base: Scenario, rng: np.random.Generator, seed: int) -> tuple[Scenario, dict]:
    heading = float(rng.choice(RUNWAY_HEADINGS_DEG))
    burst = MicroburstConfig(center_x_m=float(rng.uniform(-3600.0, -2800.0)),
                             center_y_m=float(rng.uniform(-300.0, 300.0)), radius_m=float(rng.uniform(600.0, 750.0)),
                             outflow_height_m=float(rng.uniform(60.0, 90.0)),
                             outflow_max_kt=float(rng.uniform(24.0, 30.0)))
    wind_from, wind_kt = float(rng.uniform(0.0, 360.0)), float(rng.uniform(5.0, 12.0))
    turbulence = float(rng.uniform(5.0, 12.0))
    recorder, biases = _recorder(rng, seed)
    wind = dataclasses.replace(
        base.wind, schedule=(SchedulePoint(-9000.0, wind_from, wind_kt), SchedulePoint(1500.0, wind_from, wind_kt)),
        microbursts=(burst,), gusts=(), turbulence=TurbulenceConfig(wind_20ft_kt=turbulence))
    scenario = dataclasses.replace(
        base, seed=seed, runway=dataclasses.replace(base.runway, heading_deg=heading),
        approach=dataclasses.replace(base.approach, start_height_ft=1000.0, rollout_s=3.0), wind=wind,
        derivatives=dataclasses.replace(base.derivatives, interval_s=2.0), recorder=recorder)
    story = {"kind": "microburst", "runway_heading_deg": heading, "start_height_ft": 1000.0,
             "wind_from_deg": round(wind_from, 1), "wind_kt": round(wind_kt, 2),
             "microburst_x_m": round(burst.center_x_m, 1), "microburst_y_m": round(burst.center_y_m, 1),
             "microburst_radius_m": round(burst.radius_m, 1), "microburst_outflow_kt": round(burst.outflow_max_kt, 2),
             "microburst_height_m": round(burst.outflow_height_m, 1), "turbulence_kt": round(turbulence, 2),
             **{f"bias_{k}": v for k, v in biases.items()}}
    return scenario, story


def fleet_scenarios(n: int, seed: int = 0, *, microbursts: int | None = None) -> list[FleetFlight]:
    """The ``n`` flights of a fleet (module docstring); ``microbursts``: how many of them meet a
    microburst (default ``max(1, n // 8)``)."""
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"N must be a positive number of flights, got {n!r}")
    count = max(1, n // 8) if microbursts is None else microbursts
    if not 0 <= count <= n:
        raise ValueError(f"microbursts must be within 0..{n}, got {count!r}")
    chosen = set(np.random.default_rng([seed, n, count]).permutation(n)[:count].tolist())
    normal, burst = load_scenario(_NORMAL_BASE), load_scenario(_MICROBURST_BASE)
    flights = []
    for k in range(n):
        rng = np.random.default_rng([seed, k])
        flight_seed = int(rng.integers(0, 2**31 - 1))
        scenario, story = (_microburst if k in chosen else _normal)(burst if k in chosen else normal, rng, flight_seed)
        name = f"F{k + 1:03d}"
        flights.append(FleetFlight(name, dataclasses.replace(scenario, name=name,
                                                             description=f"fleet flight {name}: {story['kind']}"),
                                   {"flight": name, "seed": flight_seed, **story}))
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
                         "aircraft": "737", "runway_heading_deg": flight.scenario.runway.heading_deg,
                         "field_elevation_ft": flight.scenario.runway.elevation_ft})
        if on_flight is not None:
            on_flight(story)
    pd.DataFrame(stories).to_csv(out / "stories.csv", index=False)
    with open(out / "manifest.csv", "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(manifest[0]))
        writer.writeheader()
        writer.writerows(manifest)
    return out / "manifest.csv"
