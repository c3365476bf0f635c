"""``python -m neurofuzzy COMMAND ...``: analyse, pipeline, simulate, process, report, fleet,
simulate-fleet.

Only the chosen command's module is imported (the simulation, the filter and the models each
pull in heavy dependencies that the others do not need).
"""

import argparse
import importlib
import os
import sys

from neurofuzzy.commands import COMMANDS, module_name

# torch's OpenMP workers spin while they wait: beside other CPU-bound jobs that starves them (a fit
# 12 times slower); passive waiting costs little idle. Set before any command imports torch.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")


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


def _entry() -> int:
    """``main`` as the console runs it: a missing third-party package (a Python without the
    project's environment) is one line saying which Python and what to do, exit 2."""
    try:
        return main()
    except ModuleNotFoundError as exc:
        if (exc.name or "").split(".")[0] == "neurofuzzy":
            raise
        print(f"python -m neurofuzzy: the package {exc.name!r} is not installed for {sys.executable}; "
              "run `make venv` and then `.venv/bin/python -m neurofuzzy ...`", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(_entry())
