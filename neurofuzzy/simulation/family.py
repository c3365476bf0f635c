"""The family of natural test flights: seeded landing scenarios with no identification inputs.

A real flight data recorder holds only what the pilot and the autopilot did: no doublets. Each
member of the family is a :class:`~neurofuzzy.simulation.simulate.Scenario` drawn from a seed by
``numpy.random.default_rng([FAMILY_SALT, seed])`` (the salt keeps the family's streams apart from
every seed a scenario file or option was chosen on), independently of the other members:

- **aircraft**: JSBSim's 737 (flaps 30 or 40) or 787-8 (flaps 30), at its config's load;
- **approach**: a runway heading of any direction, a start height of 800-1500 ft on a 3-degree
  glide path, the approach speed Vref + the wind additive (half the steady head wind + the
  turbulence gust, 5-20 kt; Vref 135 kt for the 737, 165 kt for the 787-8 model, whose wing
  needs CL 1.6 at 145 kt and stalled in a microburst at that speed);
- **wind story** (:data:`STORIES`), each with turbulence:
  ``calm`` (no mean wind), ``crosswind`` (steady, 8-25 kt from the left or the right, head
  component -5..15 kt), ``veering`` (the wind turning by 20-60 deg either way and dropping from
  15-35 kt at the start height to 5-15 kt at the ground: a ``height`` schedule),
  ``downdraft`` (1-3 vertical 1-cos gusts of 3-8 kt over 200-600 m of path under a light wind),
  ``microburst`` (an Oseguera-Bowles downburst of 12-24 kt outflow, radius 500-800 m, centred
  anywhere from 1.5 km after the start to 1.2 km before the threshold, up to 300 m off the
  centre line);
- **turbulence** (Dryden, wind at 20 ft): light 5-15 kt, moderate 15-30 kt, severe 30-40 kt
  (probabilities 0.45 / 0.4 / 0.15; light only in calm air);
- **recorder errors** on every channel that has them in service: biases of a_x +-0.005 g, a_y
  +-0.006 g, a_N +-0.010 g, the alpha vane +-1 deg and the heading +-1.5 deg, time skews of
  +-0.05 s on the accelerometers, attitudes, heading, vane, airspeed and surfaces, with the LSBs
  and noise of :mod:`neurofuzzy.simulation.recorder` (the A330 DAR frame: 0.35-deg attitudes);
- the record runs 10 s past the first main-gear touchdown, as the built-in scenarios do (a real
  record holds the whole rollout).

:func:`natural_flight` returns one member with its ``story`` (plain numbers: what was drawn);
``load_scenario("natural:17")`` is member 17. :class:`FamilyOptions` narrows what is drawn (the
fleet of :mod:`neurofuzzy.fleet.simulate` flies short finals of the 737 from it).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from neurofuzzy.flight.units import FOOT
from neurofuzzy.simulation.pilot import PilotConfig
from neurofuzzy.simulation.simulate import ApproachConfig, DerivativeSampling, RunwayConfig, Scenario
from neurofuzzy.simulation.wind import GustConfig, MicroburstConfig, SchedulePoint, TurbulenceConfig, WindConfig

__all__ = ["FamilyFlight", "FamilyOptions", "natural_flight", "natural_family", "STORIES", "AIRCRAFT",
           "TURBULENCE", "FAMILY_SALT", "NAME_PREFIX"]

FAMILY_SALT = 0x4E415455  # "NATU"
#: ``load_scenario`` reads ``natural:<seed>`` as a member of the family
NAME_PREFIX = "natural:"
STORIES = ("calm", "crosswind", "veering", "downdraft", "microburst")
#: turbulence level -> range of the wind at 20 ft [kt] and its probability
TURBULENCE = {"light": ((5.0, 15.0), 0.45), "moderate": ((15.0, 30.0), 0.40), "severe": ((30.0, 40.0), 0.15)}


@dataclass(frozen=True)
class _Type:
    """What the family flies of one aircraft: config, Vref [kt], landing flaps [deg], flare
    height [ft] and the factor on the pilot's roll-loop gains (roll, roll rate, roll integral)."""

    config: str
    vref_kt: float
    flaps_deg: tuple[float, ...]
    flare_height_ft: float
    roll_gain: float = 1.0

    def pilot(self) -> PilotConfig:
        loops = {}
        for name in ("coupled", "manual"):
            gains = getattr(PilotConfig(), name)
            loops[name] = dataclasses.replace(gains, roll=gains.roll * self.roll_gain,
                                              roll_rate=gains.roll_rate * self.roll_gain,
                                              roll_integral=gains.roll_integral * self.roll_gain)
        return PilotConfig(flare_height_ft=self.flare_height_ft, **loops)


#: aircraft of the family (name -> how it flies the approach). The 787-8 model rolls about a
#: third as fast per unit aileron as the 737 (Ixx 15x, roll power qSb 6x, gearing 0.25 against
#: 0.35 rad): with the 737's roll loop its bank oscillation (period about 3 s) grew to 50-70 deg
#: in light turbulence on 2 of 5 flights tried; three times the gains held it within 3 deg.
AIRCRAFT = {
    "737": _Type("aircraft/737.yaml", 135.0, (30.0, 40.0), 45.0),
    "787-8": _Type("aircraft/787-8.yaml", 165.0, (30.0,), 60.0, roll_gain=3.0),
}
# recorder channels with a time skew, and the biases (file units: g, deg)
_SKEWED = ("a_x", "a_y", "a_N", "theta", "phi", "psi", "alpha", "V_a", "de", "da", "dr")
_BIAS_RANGE = {"a_x": 0.005, "a_y": 0.006, "a_N": 0.010, "alpha": 1.0, "psi": 1.5}
_SKEW_S = 0.05


@dataclass(frozen=True)
class FamilyOptions:
    """What the generator draws from (defaults: the whole family of the module docstring)."""

    aircraft: tuple[str, ...] = tuple(AIRCRAFT)
    stories: tuple[str, ...] = STORIES
    turbulence: tuple[str, ...] = tuple(TURBULENCE)
    start_height_ft: tuple[float, float] = (800.0, 1500.0)
    microburst_outflow_kt: tuple[float, float] = (12.0, 24.0)
    rollout_s: float = 10.0
    derivative_interval_s: float = 2.0

    def __post_init__(self):
        for name, valid in (("aircraft", AIRCRAFT), ("stories", STORIES), ("turbulence", TURBULENCE)):
            chosen = getattr(self, name)
            bad = sorted(set(chosen) - set(valid))
            if not chosen or bad:
                raise ValueError(f"FamilyOptions.{name}: must be a non-empty subset of {list(valid)}, got {list(chosen)}")
        low, high = self.start_height_ft
        if not 100.0 <= low <= high:
            raise ValueError(f"FamilyOptions.start_height_ft must be (low, high) with 100 <= low <= high, got {self.start_height_ft}")


@dataclass(frozen=True)
class FamilyFlight:
    """One member: its seed, the scenario it flies and the ``story`` (plain numbers and strings)."""

    seed: int
    scenario: Scenario
    story: dict


def _point(at: float, heading_deg: float, head_kt: float, cross_kt: float) -> SchedulePoint:
    """A schedule point from head-wind and crosswind components (crosswind from the right +)."""
    return SchedulePoint(at=at, from_deg=(heading_deg + math.degrees(math.atan2(cross_kt, head_kt))) % 360.0,
                         speed_kt=math.hypot(head_kt, cross_kt))


def _wind(story: str, rng: np.random.Generator, heading: float, x_start: float, start_ft: float):
    """(schedule coordinate, schedule, gusts, microbursts, story numbers, steady head wind [kt])."""
    if story == "calm":
        return "distance", (), (), (), {}, 0.0
    if story == "crosswind":
        head, cross = float(rng.uniform(-5.0, 15.0)), float(rng.uniform(8.0, 25.0) * rng.choice([-1.0, 1.0]))
        return ("distance", (_point(x_start - 1000.0, heading, head, cross),), (), (),
                {"headwind_kt": head, "crosswind_kt": cross}, head)
    if story == "veering":
        top, ground = float(rng.uniform(15.0, 35.0)), float(rng.uniform(5.0, 15.0))
        from_top, veer = float(rng.uniform(0.0, 360.0)), float(rng.uniform(20.0, 60.0) * rng.choice([-1.0, 1.0]))
        schedule = (SchedulePoint(0.0, (from_top + veer) % 360.0, ground),
                    SchedulePoint(0.3 * start_ft * FOOT, (from_top + 0.6 * veer) % 360.0, 0.5 * (top + ground)),
                    SchedulePoint(start_ft * FOOT + 100.0, from_top, top))
        head = ground * math.cos(math.radians(from_top + veer - heading))
        return ("height", schedule, (), (),
                {"wind_top_kt": top, "wind_ground_kt": ground, "from_top_deg": from_top, "veer_deg": veer}, head)
    # light mean wind under the downdrafts and microbursts
    from_deg, speed = float(rng.uniform(0.0, 360.0)), float(rng.uniform(0.0, 12.0))
    schedule = (SchedulePoint(x_start - 1000.0, from_deg, speed),)
    head = speed * math.cos(math.radians(from_deg - heading))
    numbers = {"wind_from_deg": from_deg, "wind_kt": speed}
    if story == "downdraft":
        gusts = tuple(GustConfig(start_m=float(rng.uniform(x_start + 500.0, -800.0)),
                                 length_m=float(rng.uniform(200.0, 600.0)),
                                 amplitude_kt=float(rng.uniform(3.0, 8.0)), axis="vertical")
                      for _ in range(int(rng.integers(1, 4))))
        numbers.update(downdrafts=len(gusts), max_downdraft_kt=max(g.amplitude_kt for g in gusts))
        return "distance", schedule, gusts, (), numbers, head
    return "distance", schedule, (), None, numbers, head  # microburst: drawn by the caller


def natural_flight(seed: int, options: FamilyOptions | None = None) -> FamilyFlight:
    """Member ``seed`` of the family (module docstring), drawn from ``options`` (default all)."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"natural flight seed must be a non-negative integer, got {seed!r}")
    options = options or FamilyOptions()
    rng = np.random.default_rng([FAMILY_SALT, int(seed)])
    kind = str(rng.choice(options.aircraft))
    plane = AIRCRAFT[kind]
    story = str(rng.choice(options.stories))
    heading = float(rng.integers(0, 360))
    start_ft = float(rng.uniform(*options.start_height_ft))
    flaps = float(rng.choice(plane.flaps_deg))
    approach = ApproachConfig(start_height_ft=start_ft, flaps_deg=flaps, rollout_s=options.rollout_s)
    x_start = approach.aim_point_m - start_ft * FOOT / math.tan(math.radians(approach.glide_path_deg))
    coordinate, schedule, gusts, bursts, numbers, head = _wind(story, rng, heading, x_start, start_ft)
    if bursts is None:
        burst = MicroburstConfig(center_x_m=float(rng.uniform(x_start + 1500.0, -1200.0)),
                                 center_y_m=float(rng.uniform(-300.0, 300.0)), radius_m=float(rng.uniform(500.0, 800.0)),
                                 outflow_height_m=float(rng.uniform(50.0, 100.0)),
                                 outflow_max_kt=float(rng.uniform(*options.microburst_outflow_kt)))
        bursts = (burst,)
        numbers.update(microburst_x_m=burst.center_x_m, microburst_y_m=burst.center_y_m,
                       microburst_radius_m=burst.radius_m, microburst_outflow_kt=burst.outflow_max_kt,
                       microburst_height_m=burst.outflow_height_m)
    levels = ("light",) if story == "calm" else options.turbulence
    weights = np.array([TURBULENCE[level][1] for level in levels])
    level = str(rng.choice(levels, p=weights / weights.sum()))
    w20 = float(rng.uniform(*TURBULENCE[level][0]))
    # Boeing wind additive: half the steady head wind plus the gust, within 5..20 kt
    airspeed = plane.vref_kt + float(np.clip(0.5 * max(head, 0.0) + 0.15 * w20, 5.0, 20.0))
    biases = {name: round(float(rng.uniform(-limit, limit)), 4) for name, limit in _BIAS_RANGE.items()}
    skews = {name: round(float(rng.uniform(-_SKEW_S, _SKEW_S)), 3) for name in _SKEWED}
    flight_seed = int(rng.integers(0, 2**31 - 1))
    recorder = {"seed": flight_seed, "channels": {
        name: {**({"bias": biases[name]} if name in biases else {}), "time_offset": skews[name]}
        for name in sorted(set(biases) | set(skews))}}
    scenario = Scenario(
        name=f"{NAME_PREFIX}{seed}",
        description=f"natural flight {seed}: {kind}, {story}, {level} turbulence, no identification inputs",
        aircraft=plane.config, seed=flight_seed,
        runway=RunwayConfig(heading_deg=heading),
        approach=dataclasses.replace(approach, airspeed_kt=round(airspeed, 1)),
        wind=WindConfig(coordinate=coordinate, schedule=schedule, gusts=gusts, microbursts=bursts,
                        turbulence=TurbulenceConfig(wind_20ft_kt=w20)),
        pilot=plane.pilot(),
        derivatives=DerivativeSampling(interval_s=options.derivative_interval_s),
        recorder=recorder,
    )
    story_numbers = {"seed": int(seed), "aircraft": kind, "story": story, "turbulence": level,
                     "turbulence_kt": round(w20, 2), "runway_heading_deg": heading, "start_height_ft": round(start_ft, 1),
                     "airspeed_kt": round(airspeed, 1), "flaps_deg": flaps,
                     **{k: round(v, 2) if isinstance(v, float) else v for k, v in numbers.items()},
                     **{f"bias_{k}": v for k, v in biases.items()}}
    return FamilyFlight(int(seed), scenario, story_numbers)


def natural_family(seeds, options: FamilyOptions | None = None) -> list[FamilyFlight]:
    """The members ``seeds`` (an iterable of non-negative integers) of the family."""
    return [natural_flight(seed, options) for seed in seeds]
