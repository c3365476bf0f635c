"""``python -m neurofuzzy COMMAND ...``: analyse, pipeline, simulate, process, report, fleet,
simulate-fleet.

Only the chosen command's module is imported (the simulation, the filter and the models each
pull in heavy dependencies that the others do not need).
"""

import argparse
import importlib
import sys

from neurofuzzy._threads import passive_openmp_wait
from neurofuzzy.commands import COMMANDS, module_name
from neurofuzzy.commands._console import console

passive_openmp_wait()  # before any command imports torch


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = argparse.ArgumentParser(
        prog="python -m neurofuzzy",
        description="From an FDR file of a windshear landing to an aerodynamic explanation.",
    )
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    chosen = next((arg for arg in argv if not arg.startswith("-")), None)
    if chosen in COMMANDS:
        module = importlib.import_module(module_name(chosen))
        module.add_parser(subparsers)
    else:
        for name, summary in COMMANDS.items():
            subparsers.add_parser(name, help=summary)
    args = parser.parse_args(argv)
    return module.run(args)


if __name__ == "__main__":
    sys.exit(console("python -m neurofuzzy", main))
