"""Speed of the JSBSim landing simulation, stage by stage.

    .venv/bin/python bench/simulate_speed.py                       # the default scenario
    .venv/bin/python bench/simulate_speed.py --scenario calm_landing

Stages, each timed in wall and CPU seconds (on a shared machine wall time also measures the
neighbours; CPU time mostly this process):

- ``simulation``: :func:`neurofuzzy.simulation.simulate.fly` with the derivative sampling off
  (trim, pilot, wind field, 120-Hz JSBSim steps, truth table);
- ``true derivatives``: the virtual wind tunnel at the scenario's sampled instants;
- ``recorder``: :func:`neurofuzzy.simulation.record` on the truth table;
- ``CSV writing``: fdr.csv, truth.csv, derivatives.csv, meta.json into a temporary folder.

Peer measured in the same run: ``bare JSBSim`` steps the same aircraft for the same number of
steps with fixed controls and no logging, the floor that the Python side adds to.
Target (issue 3): a 150 s approach simulated and written in under 10 s on 2 cores.
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
from pathlib import Path

from neurofuzzy.commands.simulate import write_simulation
from neurofuzzy.simulation.jsbsim_root import open_fdm
from neurofuzzy.simulation.recorder import RecorderConfig, record
from neurofuzzy.simulation.simulate import sample_derivatives, fly, load_scenario
from neurofuzzy.flight.aircraft import load_aircraft


def _timed(fn):
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w0, time.process_time() - c0


def _bare(steps: int, dt: float) -> None:
    fdm = open_fdm("737", dt)
    fdm["ic/h-agl-ft"] = 1500.0
    fdm["ic/vc-kts"] = 140.0
    fdm["ic/gamma-deg"] = -3.0
    fdm["fcs/flap-cmd-norm"] = fdm["fcs/flap-pos-norm"] = 0.875
    fdm["gear/gear-cmd-norm"] = fdm["gear/gear-pos-norm"] = 1.0
    fdm.run_ic()
    fdm["propulsion/set-running"] = -1
    fdm.do_trim(0)
    for _ in range(steps):
        fdm.run()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="crosswind_landing")
    args = parser.parse_args()
    scenario = load_scenario(args.scenario)
    quiet = dataclasses.replace(scenario, derivatives=dataclasses.replace(scenario.derivatives, enabled=False))
    aircraft = load_aircraft(scenario.aircraft_path)

    truth, *sim = _timed(lambda: fly(quiet))
    deriv, *der = _timed(lambda: sample_derivatives(truth, scenario, aircraft))
    truth.attrs["derivatives"] = deriv
    fdr, *rec = _timed(lambda: record(truth, RecorderConfig.from_dict(scenario.recorder)))
    with tempfile.TemporaryDirectory() as tmp:
        _, *csv = _timed(lambda: write_simulation(Path(tmp), fdr, truth, scenario))
    steps = len(truth)
    dt = 1.0 / scenario.approach.rate_hz
    _, *bare = _timed(lambda: _bare(steps, dt))

    flight_s = float(truth["t"].iloc[-1] - truth["t"].iloc[0])
    rows = [("simulation", *sim), ("true derivatives", *der), ("recorder", *rec), ("CSV writing", *csv)]
    total_wall = sum(r[1] for r in rows)
    total_cpu = sum(r[2] for r in rows)
    print(f"scenario {scenario.name}: {flight_s:.1f} s of flight, {steps} steps at {scenario.approach.rate_hz:g} Hz, "
          f"{len(deriv)} derivative instants, truth {truth.shape}, FDR {fdr.shape}")
    print(f"{'stage':<18} {'wall s':>8} {'CPU s':>8} {'share':>7}")
    for name, wall, cpu in rows:
        print(f"{name:<18} {wall:8.2f} {cpu:8.2f} {wall / total_wall:7.1%}")
    print(f"{'total':<18} {total_wall:8.2f} {total_cpu:8.2f}")
    print(f"{'bare JSBSim (peer)':<18} {bare[0]:8.2f} {bare[1]:8.2f}   simulation / bare = {sim[0] / bare[0]:.1f}x")
    print(f"real-time factor (flight s per wall s): simulation {flight_s / sim[0]:.0f}x, total {flight_s / total_wall:.0f}x")
    per_150 = total_wall * 150.0 / flight_s
    print(f"scaled to a 150 s approach: {per_150:.2f} s wall (target < 10 s on 2 cores)")


if __name__ == "__main__":
    main()
