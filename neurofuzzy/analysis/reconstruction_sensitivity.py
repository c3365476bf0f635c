"""Reconstruction sensitivity of the set-point derivatives: do they move when the filter's own
modelling choices do?

The processed coefficients and the reconstructed angles and rates the models are fitted on are
estimates of the compatibility check (:mod:`neurofuzzy.flight.compat`), shaped partly by the data
and partly by the filter's model: the moment relations on the angular accelerations and their
random walk (``moment_relation``, ``q_angular_acceleration``), the side-force relation with the
aircraft config's CY priors, the normal-force relation with its CNa prior. Where the data pin a
derivative down it should not move when those choices change within reason; where the relation
or a prior shapes it, it moves. The check reruns the reconstruction (compat + coefficients) under
a small fixed set of alternative, equally defensible settings (:data:`VARIANTS`), refits every
model's consequents on the alternative rows with its structure kept (:func:`refit_consequents`:
Eq. 5 for the FLM, the output layer for the FFNN, as the FLM ensemble refits), takes the
derivatives at the same set points, and reports per derivative, condition and model the largest
relative change over the variants (:func:`reconstruction_sensitivity`); the identifiability rule
(:func:`neurofuzzy.analysis.ensemble.identifiable`) calls a derivative that moves by more than
``max_reconstruction_change`` "reconstruction-sensitive".

The pipeline's default (``configs/pipeline.yaml``) is the one variant ``no_moment_relation`` with
a 10 % limit, chosen on the tuning flights of ``bench/natural_accuracy.py`` among the variants
here, alone and combined, and limits from 3 to 30 % (bench/README.md, Issue 10 fourth pass): the
side-force prior variants move CYb with its prior (its estimate follows the prior's mean nearly
in proportion) and flag the right CYb with the wrong, and the normal-force ones move nothing that
is called identified. It costs one more compat and coefficients pass and one least-squares refit
per model.

The change is taken against the same refit on the default reconstruction's rows (for an FLM that
is its central model; for an FFNN trained by L-BFGS its output layer refitted by least squares),
so it measures the reconstruction, not the refit. The check cannot see an error every variant
shares: a bias of the data themselves is not a modelling choice of the filter.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
import torch

from neurofuzzy.errors import EnvelopeWarning

__all__ = [
    "ReconstructionVariant",
    "VARIANTS",
    "variant_setup",
    "TrainingRows",
    "refit_consequents",
    "reconstruction_sensitivity",
    "relative_change",
]


@dataclass(frozen=True)
class ReconstructionVariant:
    """One alternative setting of the compatibility check: ``apply(options, aircraft, moment_axes)``
    returns the ``(CompatOptions, Aircraft)`` to reconstruct with, or ``None`` where the variant
    leaves this record's reconstruction as it is (no moment relation to switch off, no CNa prior
    to vary); ``moment_axes`` are the axes the default reconstruction gave a moment relation (its
    diagnostics' ``moment_relation``)."""

    description: str
    apply: Callable[[object, object, tuple[str, ...]], tuple[object, object] | None]


#: Random walk of p_dot, q_dot, r_dot that the 4x-looser variant multiplies where the options
#: leave it at None: the filter's defaults on axes with a moment relation (0.10 / 0.02 / 0.10),
#: and without one (0.05 / 0.03 / 0.05), roll / pitch / yaw [rad/s^2/sqrt(s)].
_DEFAULT_ANGULAR_ACCELERATION = {"roll": (0.05, 0.10), "pitch": (0.03, 0.02), "yaw": (0.05, 0.10)}
_AXES = ("roll", "pitch", "yaw")


def _looser_angular_acceleration(factor: float):
    def apply(options, aircraft, moment_axes):
        if options.q_angular_acceleration is not None:
            base = np.broadcast_to(np.asarray(options.q_angular_acceleration, dtype=float), (3,))
        else:
            base = np.array([_DEFAULT_ANGULAR_ACCELERATION[axis][axis in moment_axes] for axis in _AXES])
        return dataclasses.replace(options, q_angular_acceleration=tuple(float(factor * v) for v in base)), aircraft
    return apply


def _no_moment_relation(options, aircraft, moment_axes):
    return (dataclasses.replace(options, moment_relation=()), aircraft) if moment_axes else None


def _side_force_priors(mean_factor: float, std_factor: float):
    """The aircraft's CY priors with CYb's mean times ``mean_factor`` and every std times ``std_factor``."""
    def apply(options, aircraft, moment_axes):
        priors = {key: dataclasses.replace(prior, mean=prior.mean * (mean_factor if key == "CYb" else 1.0),
                                           std=prior.std * std_factor)
                  for key, prior in aircraft.side_force.items()}
        return options, dataclasses.replace(aircraft, side_force=priors)
    return apply


def _normal_force_prior(mean_factor: float, std_factor: float):
    """The CNa prior (the options', else the aircraft config's) with its mean and std scaled."""
    def apply(options, aircraft, moment_axes):
        if options.normal_force_prior is not None:
            mean, std = options.normal_force_prior
        elif "CNa" in aircraft.normal_force:
            mean, std = aircraft.normal_force["CNa"].mean, aircraft.normal_force["CNa"].std
        else:  # no normal-force relation to vary
            return None
        return dataclasses.replace(options, normal_force_prior=(mean * mean_factor, std * std_factor)), aircraft
    return apply


#: The alternative settings, by name (``analysis.identifiability.reconstruction_variants``).
VARIANTS: dict[str, ReconstructionVariant] = {
    "no_moment_relation": ReconstructionVariant(
        "no moment relations on the angular accelerations (moment_relation: [])", _no_moment_relation),
    "angular_acceleration_4x": ReconstructionVariant(
        "the angular accelerations' random walk 4 times looser (q_angular_acceleration)",
        _looser_angular_acceleration(4.0)),
    "side_force_prior_wide": ReconstructionVariant(
        "the side-force relation's CY priors 3 times wider", _side_force_priors(1.0, 3.0)),
    "side_force_prior_low": ReconstructionVariant(
        "the CYb prior's mean 0.8 times the aircraft config's", _side_force_priors(0.8, 1.0)),
    "side_force_prior_high": ReconstructionVariant(
        "the CYb prior's mean 1.2 times the aircraft config's", _side_force_priors(1.2, 1.0)),
    "normal_force_prior_wide": ReconstructionVariant(
        "the CNa prior 3 times wider", _normal_force_prior(1.0, 3.0)),
    "normal_force_prior_low": ReconstructionVariant(
        "the CNa prior's mean 0.85 times", _normal_force_prior(0.85, 1.0)),
    "normal_force_prior_high": ReconstructionVariant(
        "the CNa prior's mean 1.15 times", _normal_force_prior(1.15, 1.0)),
}


def variant_setup(name: str, options, aircraft, moment_axes: Sequence[str]) -> tuple[object, object] | None:
    """The ``(CompatOptions, Aircraft)`` of variant ``name`` around the default reconstruction's,
    ``None`` where it would reconstruct this record as the default does."""
    if name not in VARIANTS:
        raise ValueError(f'reconstruction variant "{name}" is unknown. Must be one of {sorted(VARIANTS)}')
    return VARIANTS[name].apply(options, aircraft, tuple(moment_axes))


@dataclass(frozen=True)
class TrainingRows:
    """The training rows of one model: their times ``(N,)`` in the processed table's ``t``, the
    target column and the ridge of its least-squares fit."""

    times: np.ndarray
    target: str
    ridge: float = 1e-8


def _output_layer_fit(module: torch.nn.Module, x: torch.Tensor, y: torch.Tensor, ridge: float) -> None:
    """The FFNN's output layer by least squares on its last hidden features, the hidden layers kept:

        [h, 1] w = (y - y_mean) / y_std,   h = layers[:-1](2 (x - x_min) / (x_max - x_min) - 1)

    with ``ridge * tr(G) / P`` on the diagonal of the normal matrix ``G`` (as the FLM's Eq. 5 solve)."""
    last = module.layers[-1]
    with torch.no_grad():
        z = 2.0 * (x.to(module.x_min.dtype) - module.x_min) / (module.x_max - module.x_min) - 1.0  # (N, k)
        h = module.layers[:-1](z)  # (N, H)
        design = torch.cat([h, torch.ones_like(h[:, :1])], dim=1).double()  # (N, H + 1)
        target = ((y - module.y_mean) / module.y_std).double()  # (N,)
        gram = design.T @ design  # (H + 1, H + 1)
        lam = ridge * torch.trace(gram) / gram.shape[0]
        w = torch.linalg.solve(gram + lam * torch.eye(gram.shape[0], dtype=gram.dtype), design.T @ target)
        last.weight.copy_(w[:-1].reshape(last.weight.shape).to(last.weight.dtype))
        last.bias.copy_(w[-1:].to(last.bias.dtype))


def refit_consequents(model, x: torch.Tensor, y: torch.Tensor, *, ridge: float = 1e-8):
    """A copy of ``model`` (a loaded model, an ensemble's central model or a module) with its
    consequents refitted on ``x (N, k)``, ``y (N,)``, its structure kept: an FLM's by least squares
    (Eq. 5, :func:`neurofuzzy.least_squares.fit_least_squares`), an FFNN's output layer by least
    squares on its hidden features."""
    from neurofuzzy.ffnn import FFNN
    from neurofuzzy.flm import FuzzyLogicModel
    from neurofuzzy.least_squares import fit_least_squares

    if x.ndim != 2 or y.ndim != 1 or x.shape[0] != y.shape[0]:
        raise ValueError(f"refit_consequents: need x (N, k) and y (N,), got {tuple(x.shape)} and {tuple(y.shape)}")
    refitted = copy.deepcopy(getattr(model, "central", model))
    module = getattr(refitted, "module", refitted)
    if isinstance(module, FuzzyLogicModel):
        fit_least_squares(module, x, y, ridge=ridge)
    elif isinstance(module, FFNN):
        _output_layer_fit(module, x, y, ridge)
    else:
        raise TypeError(f"refit_consequents: expected an FLM or FFNN model, got {type(module).__name__}")
    return refitted


def _rows(table: pd.DataFrame, times: np.ndarray, columns: Sequence[str], what: str) -> np.ndarray:
    """``table``'s ``columns`` at ``times`` (N,) -> (N, len(columns)); every time must be a row."""
    t = table["t"].to_numpy(dtype=np.float64)
    at = np.searchsorted(t, times)
    ok = (at < len(t)) & (np.abs(t[np.minimum(at, len(t) - 1)] - times) <= 1e-9 * np.maximum(1.0, np.abs(times)))
    if not ok.all():
        raise ValueError(f"reconstruction_sensitivity: the {what} processed table has no row at t = "
                         f"{times[~ok][:3].tolist()} s of the models' training rows")
    missing = [c for c in columns if c not in table.columns]
    if missing:
        raise ValueError(f"reconstruction_sensitivity: the {what} processed table has no column(s) {missing}")
    return table[list(columns)].to_numpy(dtype=np.float64)[at]


def reconstruction_sensitivity(
    models: Mapping[str, Mapping[str, object]],
    training: Mapping[str, Mapping[str, TrainingRows]],
    baseline: pd.DataFrame,
    variants: Mapping[str, pd.DataFrame],
    set_points: pd.DataFrame,
    names: Sequence[str],
    *,
    aircraft: object,
) -> pd.DataFrame:
    """The set-point derivatives of every model refitted on each reconstruction variant's rows.

    ``models``: label -> coefficient -> model or ensemble (its central model is refitted);
    ``training``: the same keys -> :class:`TrainingRows`; ``baseline``: the processed table the
    models were fitted on; ``variants``: variant name -> its processed table (same row times);
    ``set_points``: :func:`~neurofuzzy.analysis.derivatives.set_point_conditions`; ``names``: the
    derivatives; ``aircraft``: reference lengths (``b``, ``cbar``). Every model is refitted
    (:func:`refit_consequents`) on its training rows read from ``baseline`` (``refit``) and from
    each variant (a column per variant name), only rows finite in all of them. Returns the frame
    ``derivative``, ``condition``, ``model``, ``refit``, one column per variant, with
    :func:`relative_change` columns ``reconstruction_change``, ``reconstruction_variant``.
    """
    from neurofuzzy.analysis.derivatives import set_point_table

    tables = {"refit": baseline, **variants}
    if "refit" in variants:
        raise ValueError('reconstruction_sensitivity: "refit" is the baseline\'s column, not a variant name')
    estimates: dict[str, pd.DataFrame] = {}
    refitted: dict[str, dict[str, dict[str, object]]] = {name: {} for name in tables}
    for label, by_coefficient in models.items():
        for coefficient, model in by_coefficient.items():
            rows = training[label][coefficient]
            inputs = list(model.input_names)
            times = np.asarray(rows.times, dtype=np.float64)
            data = {name: _rows(table, times, inputs + [rows.target], name) for name, table in tables.items()}
            finite = np.logical_and.reduce([np.isfinite(d).all(axis=1) for d in data.values()])  # (N,)
            for name, d in data.items():
                x = torch.as_tensor(d[finite, :-1])  # (N', k)
                y = torch.as_tensor(d[finite, -1])  # (N',)
                refitted[name].setdefault(label, {})[coefficient] = refit_consequents(model, x, y, ridge=rows.ridge)
    with warnings.catch_warnings():  # the set points' envelope warnings were given for the models themselves
        warnings.simplefilter("ignore", EnvelopeWarning)
        for name, by_label in refitted.items():
            estimates[name] = set_point_table(by_label, set_points, names, aircraft=aircraft)
    keys = ["derivative", "condition", "model"]
    out = estimates["refit"][keys + ["estimate"]].rename(columns={"estimate": "refit"})
    for name in variants:
        out[name] = estimates[name]["estimate"].to_numpy()
    return relative_change(out, list(variants))


def relative_change(table: pd.DataFrame, variants: Sequence[str]) -> pd.DataFrame:
    """``table`` with ``reconstruction_change``: the largest ``|d_v - refit| / |refit|`` over the
    ``variants`` columns (NaN variants left out; NaN where none is finite or no variant is given;
    inf where ``refit`` is 0 and a variant is not), and ``reconstruction_variant``, the variant
    that gives it (empty where the change is NaN)."""
    out = table.copy()
    if not variants:
        out["reconstruction_change"], out["reconstruction_variant"] = np.nan, ""
        return out
    base = out["refit"].to_numpy(dtype=np.float64)[:, None]  # (B, 1)
    values = out[list(variants)].to_numpy(dtype=np.float64)  # (B, V)
    diff = np.abs(values - base)  # (B, V)
    with np.errstate(divide="ignore", invalid="ignore"):
        change = np.where((base == 0) & (diff == 0), 0.0, diff / np.abs(base))  # (B, V); inf: from 0 to not 0
    ranked = np.where(np.isnan(change), -math.inf, change)  # (B, V)
    checked = ~np.isnan(change).all(axis=1)  # (B,)
    out["reconstruction_change"] = np.where(checked, ranked.max(axis=1), math.nan)
    out["reconstruction_variant"] = np.where(checked, np.asarray(variants, dtype=object)[ranked.argmax(axis=1)], "")
    return out
