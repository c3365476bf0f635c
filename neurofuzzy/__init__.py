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

from neurofuzzy import errors
from neurofuzzy._lazy import lazy_names

#: Public name -> the module that defines it (the name itself where it is a subpackage).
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
    **{name: f"neurofuzzy.{name}" for name in ("flight", "simulation", "analysis", "trainer", "pipeline")},
}

__all__ = ["errors", *_PUBLIC]
__getattr__, __dir__ = lazy_names(__name__, _PUBLIC, globals())
