"""Subcommands of ``python -m neurofuzzy``: one module each, with ``add_parser`` and ``run``.

Each module ``neurofuzzy.commands.<name>`` defines ``add_parser(subparsers) -> ArgumentParser``
and ``run(args) -> int`` (the exit status).
"""

#: Command name (= module name) -> one line for ``python -m neurofuzzy --help``.
COMMANDS = {
    "simulate": "fly a JSBSim scenario and write fdr.csv, truth.csv, derivatives.csv, meta.json",
    "process": "FDR file -> EKF + RTS smoother -> state, coefficients, Table 2, Figs. 1-3",
    "report": "rebuild report.md/html from the tables and figures of a run folder",
    "analyse": "the main job on a recorded flight: FDR file -> wind, coefficients, 12 models, analyses, report",
    "pipeline": "simulate a scenario, then the same analyse, with the truth beside every estimate",
}
