"""Console helpers shared by ``python -m neurofuzzy`` and ``python -m train``: the library warns
and raises, the commands print.

One warning format (``warning: Category: message``, each distinct one once), numbered steps with
their wall time, one error line with exit status 2 for every failure a user can fix, and one
line for a Python that lacks the project's packages (:func:`console`). Only the standard library
is imported here, so that line can be printed by such a Python.
"""

from __future__ import annotations

import contextlib
import re
import sys
import time
import warnings
from collections.abc import Callable

#: The failures a command reports as one line with exit 2: bad files, configs (``ConfigError``
#: is a ``ValueError``), values, records.
USER_ERRORS = (ValueError, TypeError, FileNotFoundError, KeyError, PermissionError,
               IsADirectoryError, NotADirectoryError, FloatingPointError)


def console(prog: str, main: Callable[[], int]) -> int:
    """``main()`` as the console runs it: a missing third-party package (a Python without the
    project's environment) is one line naming the package, the Python and what to do, exit 2."""
    try:
        return main()
    except ModuleNotFoundError as exc:
        if (exc.name or "").split(".")[0] in ("neurofuzzy", "train"):
            raise
        print(f"{prog}: the package {exc.name!r} is not installed for {sys.executable}; "
              f"run `make venv` and then `.venv/bin/{prog} ...`", file=sys.stderr)
        return 2


def report_warnings(caught, file=None) -> None:
    """Print each distinct warning once, as ``warning: Category: message`` (to stderr by default)."""
    file = sys.stderr if file is None else file
    seen = set()
    for w in caught:
        text = f"{w.category.__name__}: {w.message}"
        if text not in seen:
            seen.add(text)
            print(f"warning: {text}", file=file)


@contextlib.contextmanager
def printed_warnings(file=None):
    """Collect the warnings of a block and print each distinct one once when it ends."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            yield caught
        finally:
            report_warnings(caught, file=file)


def plain(doc: str | None) -> str:
    """A module docstring as help text: reStructuredText markup (````x````, ``:func:`x```) taken out."""
    text = re.sub(r":[a-z]+:`~?([^`]+)`", r"\1", doc or "")
    return text.replace("``", "")


def error_line(command: str, exc: BaseException) -> str:
    """The one line a failed command prints: ``command: message`` (KeyError's quotes removed)."""
    message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
    return f"{command}: {message}"


class StepPrinter:
    """Numbered stages on the console, each with its wall time, summary and warnings; the
    observer that :func:`neurofuzzy.pipeline.analyse` reports its stages to."""

    def __init__(self, n_steps: int, file=None):
        self.n_steps, self.index, self._file = n_steps, 0, file
        self.started = time.perf_counter()

    @contextlib.contextmanager
    def stage(self, name: str, what: str):
        self.index += 1
        started = time.perf_counter()
        print(f"[{self.index}/{self.n_steps}] {what} ...", file=self.file, flush=True)
        outcome: dict = {}
        with printed_warnings(file=self.file):
            yield outcome
        summary = f". {outcome['summary']}" if outcome.get("summary") else ""
        print(f"      done in {time.perf_counter() - started:.1f} s{summary}", file=self.file, flush=True)

    @property
    def file(self):
        return sys.stdout if self._file is None else self._file

    def total(self) -> float:
        return time.perf_counter() - self.started
