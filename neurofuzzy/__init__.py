"""neurofuzzy: aerodynamic models of a jet transport in a windshear landing from its FDR file.

Fuzzy-logic models (FLM) and feed-forward neural nets (FFNN) of the six aerodynamic
coefficients, from flight data reconstructed by an extended Kalman filter and smoother.
See ``README.md`` and ``docs/interfaces.md``.

Layout (the data flow): :mod:`neurofuzzy.flight` processes recorded data (FDR files, the
compatibility check, coefficients); the models (:class:`FuzzyLogicModel`, :class:`FFNN`,
:class:`StructureSearch`, ...) live at the top level; :mod:`neurofuzzy.trainer` runs one
config-driven training; :mod:`neurofuzzy.analysis` takes the models apart (section VI);
:mod:`neurofuzzy.pipeline` chains the stages; :mod:`neurofuzzy.simulation` makes FDR files
with JSBSim. Every name here loads on first use, so ``import neurofuzzy`` costs no torch,
JSBSim or matplotlib import until one is needed.
"""

from __future__ import annotations

import importlib

from neurofuzzy import errors

#: Public name -> the module that defines it (a subpackage where the name is the module itself).
_PUBLIC: dict[str, str] = {
    "sse": "neurofuzzy.metrics",
    "mse": "neurofuzzy.metrics",
    "r2_score": "neurofuzzy.metrics",
    "TriangularPartition": "neurofuzzy.membership",
    "FuzzyLogicModel": "neurofuzzy.flm",
    "StructureSearch": "neurofuzzy.structure",
    "StructureResult": "neurofuzzy.structure",
    "fit_least_squares": "neurofuzzy.least_squares",
    "fit_hybrid": "neurofuzzy.hybrid",
    "FlightDataset": "neurofuzzy.dataset",
    "fit_iterative": "neurofuzzy.training",
    "FitResult": "neurofuzzy.training",
    "FFNN": "neurofuzzy.ffnn",
    "save_model": "neurofuzzy.export",
    "load_model": "neurofuzzy.export",
    "LoadedModel": "neurofuzzy.export",
}
_SUBPACKAGES = ("flight", "simulation", "analysis", "trainer", "pipeline")

__all__ = ["errors", *_PUBLIC, *_SUBPACKAGES]


def __getattr__(name: str):
    if name in _SUBPACKAGES:
        module = importlib.import_module(f"neurofuzzy.{name}")
    elif name in _PUBLIC:
        module = getattr(importlib.import_module(_PUBLIC[name]), name)
    else:
        raise AttributeError(f"module 'neurofuzzy' has no attribute {name!r}")
    globals()[name] = module
    return module


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
