"""Subcommands of ``python -m neurofuzzy``: one module each, with ``add_parser`` and ``run``.

Each module ``neurofuzzy.commands.<name>`` (``-`` in a command name is ``_`` in its module's)
defines ``add_parser(subparsers) -> ArgumentParser``
and ``run(args) -> int`` (the exit status).
"""

#: Command name (= module name, ``-`` as ``_``) -> one line for ``python -m neurofuzzy --help``.
COMMANDS = {
    "simulate": "fly a JSBSim scenario and write fdr.csv, truth.csv, derivatives.csv, meta.json",
    "process": "FDR file -> EKF + RTS smoother -> state, coefficients, Table 2, Figs. 1-3",
    "report": "rebuild report.md/html from the tables and figures of a run folder",
    "analyse": "the main job on a recorded flight: FDR file -> wind, coefficients, 12 models, analyses, report",
    "pipeline": "simulate a scenario, then the same analyse, with the truth beside every estimate",
    "fleet": "many FDR files on Dask: screen (wind, F factor, filter health) or analyse, fleet table and envelope",
    "simulate-fleet": "N seeded JSBSim landings (wind stories, recorder errors, a few microbursts) and a manifest",
}


def module_name(command: str) -> str:
    """The module of a command: ``neurofuzzy.commands.<command with '-' as '_'>``."""
    return f"neurofuzzy.commands.{command.replace('-', '_')}"

