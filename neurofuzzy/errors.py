"""Warning categories of the project, and the error of a diverging filter.

Hard problems (bad input) raise ``ValueError``/``TypeError`` at the boundary where the data
enter. Soft problems warn with one of these categories, so a caller can filter or escalate them
(``warnings.simplefilter("error", nf.errors.FitWarning)``).
"""

__all__ = [
    "NeurofuzzyWarning",
    "DataWarning",
    "FitWarning",
    "EnvelopeWarning",
    "FilterWarning",
    "ObservabilityWarning",
    "FilterDivergenceError",
]


class NeurofuzzyWarning(UserWarning):
    """Base class of every warning the library issues."""


class DataWarning(NeurofuzzyWarning):
    """Questionable input data: flat-lined channel, gap, constant column, value at a limit."""


class FitWarning(NeurofuzzyWarning):
    """A fit that ran but is weak: rank deficiency, fuzzy cells no sample fires, no convergence."""


class EnvelopeWarning(NeurofuzzyWarning):
    """A model is evaluated outside the envelope of its training data (extrapolation)."""


class FilterWarning(NeurofuzzyWarning):
    """Kalman filter: innovation outliers gated, divergence suspected."""


class ObservabilityWarning(NeurofuzzyWarning):
    """A state (e.g. sideslip against crosswind) is not separable from the data of a record."""


class FilterDivergenceError(ValueError):
    """The Kalman filter or smoother of the compatibility check diverged (non-finite state or
    covariance, a singular predicted covariance): the message names what diverged, where and
    the channel updated last. A ``ValueError``: the data (or the noise options) do not fit the
    model, as for other bad input."""
