"""Fleet mode: many recorded flights through the stages of ``analyse``, one Dask task per flight.

::

    manifest   a folder of FDR files or a manifest CSV          -> [FlightSpec]
    tasks      one flight: screen (read, compat, coefficients,  -> FlightResult (a fleet-table row,
               windshear) or the whole analyse                     derivatives along the path)
    run        Dask distributed (local cluster or a scheduler), -> FleetRun; out/results/*.json
               results stored as each flight finishes, resume
    table      the fleet table, Parquet + CSV, one fixed schema
    envelope   per aircraft type, derivative and condition bin: -> FleetEnvelope
               median and band over the normal flights, deviations
    report     the fleet report in Markdown
    simulate   a seeded fleet of JSBSim flights (the only module that imports the simulator)

The simulator (:mod:`neurofuzzy.fleet.simulate`) is not among the names below: processing a
fleet never imports it.
"""

from neurofuzzy._lazy import lazy_names

#: Public name -> the module that defines it; each loads on first use.
_PUBLIC: dict[str, str] = {
    "FlightSpec": "neurofuzzy.fleet.manifest",
    "load_flights": "neurofuzzy.fleet.manifest",
    "run_flight": "neurofuzzy.fleet.tasks",
    "FlightResult": "neurofuzzy.fleet.tasks",
    "run_fleet": "neurofuzzy.fleet.run",
    "FleetRun": "neurofuzzy.fleet.run",
    "fleet_table": "neurofuzzy.fleet.table",
    "read_table": "neurofuzzy.fleet.table",
    "fleet_envelope": "neurofuzzy.fleet.envelope",
    "EnvelopeConfig": "neurofuzzy.fleet.envelope",
    "FleetEnvelope": "neurofuzzy.fleet.envelope",
    "fleet_report": "neurofuzzy.fleet.report",
}

__all__ = list(_PUBLIC)
__getattr__, __dir__ = lazy_names(__name__, _PUBLIC, globals())
