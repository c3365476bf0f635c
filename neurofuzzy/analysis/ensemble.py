"""Uncertainty of derivatives from an ensemble of refitted models, and the identifiability rule.

An ensemble is a central model (the one fitted on all training rows) and members refitted on
block-bootstrap resamples of the training rows (contiguous time blocks, because flight data
are autocorrelated) or refitted from other random initialisations (FFNN seeds). The spread
of a derivative over the members, widened where needed to contain the central model's own value
(:meth:`BandConfig.interval` with ``centre``), is its band. A derivative is called *identifiable* only if the
band is narrow relative to the value and the input it is taken with was actually excited in the
training data (its range over the training rows, the model's envelope, spans several
perturbation steps). A model given without an ensemble has no band and is never called
identifiable.

The band measures how much the refits vary, not the model form: an FLM and an FFNN fitted to
the same rows can each be stable under refitting and still disagree, where the data confound
inputs or leave a curvature unresolved. Where both kinds estimate a derivative at a condition,
as the paper does (the FFNN verifies the FLM), the two must also agree within
``max_model_disagreement`` (default 10 %). On the default JSBSim scenario
(bench/derivative_recovery.py) it flags 6 of the 18 set points inside the envelope: Cma and
Cmde at alpha = 5 deg and CYb and Cnb at beta = -5 deg, where the FFNN (and for Cma the FLM
too) is 18-35 % off the simulator's derivative, and CNa at alpha = 0 and Cnr at beta = 0, where
the FFNN is 13-14 % off and the FLM within 2 %. It cannot catch an error both kinds share or
one smaller than the tolerance: the FFNN's Cmde at alpha = 0 (20 % off, 8 % from the FLM) and Clb
(both 14-19 % low) stay "identified". Agreement is necessary, not sufficient.

On natural flights (no identification inputs; bench/natural_accuracy.py, 24 flights) only 54 % of
the derivatives called identified are within 15 % of the truth: the FLM and FFNN agree, with
narrow bands, on slopes that are mostly too low (Clb, Cma, Cmde), an error of the processed data
they share. The variance inflation of the perturbed input near the set point
(``max_variance_inflation``, off by default) does not separate those (the wrong Cma have 1.2-1.9).
Nor is it an errors-in-variables attenuation that SIMEX could correct or flag: refitted on the
true inputs the FLM's slopes fall further (56 % -> 41 % within 15 %), only with the true
coefficients as well do they recover (93 %), and the smoother's sigmas are 1-4 times the actual
errors (bench/README.md, Issue 10 third pass).

What the rule adds for that shared error is the reconstruction-sensitivity check
(:mod:`.reconstruction_sensitivity`, ``reconstruction_variants``, ``max_reconstruction_change``):
the record reprocessed under an alternative setting of the filter (default: the moment relations
off), every model's consequents refitted on it, and a derivative that moves by more than 10 % is
"reconstruction-sensitive". Chosen on the tuning flights of bench/natural_accuracy.py, where it
takes the identified set points from 87 to 39 and those within 15 % of the truth from 59 % to
72 %; it removes the rate and lateral moment derivatives nearly wholesale (Clb, Clp, Cnb, Cndr,
Cnr: the relation shapes them, right or wrong) and cannot see the CNa, Cma, Cmde errors no
variant moves (bench/README.md, Issue 10 fourth pass).

The local-slope check (``max_local_slope_difference``, ``local_slope_steps``) asks the training
rows themselves: the coefficient fitted by least squares on the model's inputs over the rows within
one step of the set point in the swept angle (:func:`neurofuzzy.analysis.derivatives.local_slope`),
and a model derivative more than 6 % from that local slope is "local fit disagrees": the model
carries its slope there in from data farther off. Chosen on the same tuning flights (39 -> 25
identified, 72 -> 80 % within 15 %; bench flights 75 -> 51, 69 -> 78 %); it cannot see an error
the processed data hold near the set point too (the 787-8's CNa step, which the reconstruction
blurs; CYb, which follows its prior), and on the doublet scenario it removes 6 of the 9 right set
points (bench/README.md, Issue 10 fifth pass): a flight test may want it off (``.inf``).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import torch

from neurofuzzy.analysis.reconstruction_sensitivity import VARIANTS
from neurofuzzy.least_squares import fit_least_squares
from neurofuzzy.training import fit_iterative

__all__ = [
    "BandConfig",
    "IdentifiabilityConfig",
    "ModelEnsemble",
    "block_bootstrap",
    "refit_ensemble",
    "bootstrap_flm",
    "ffnn_ensemble",
    "identifiable",
]


@dataclass(frozen=True)
class BandConfig:
    """How a band is taken over ensemble samples.

    ``kind="quantile"``: the ``lower_quantile``-``upper_quantile`` interval (default 5-95 %);
    ``kind="sigma"``: mean +- ``n_sigma`` standard deviations. Given the primary model's value
    (``centre``), the band is built around it: the interval over the refits, widened to reach the
    primary value where it lies outside (a primary model at the edge of its refits, as a FFNN
    trained once is beside its seed ensemble, must still lie inside its own band).
    """

    kind: str = "quantile"
    lower_quantile: float = 0.05
    upper_quantile: float = 0.95
    n_sigma: float = 2.0

    def __post_init__(self) -> None:
        if self.kind not in ("quantile", "sigma"):
            raise ValueError(f'BandConfig: invalid kind "{self.kind}". Must be one of ["quantile", "sigma"]')
        if not 0.0 <= self.lower_quantile < self.upper_quantile <= 1.0:
            raise ValueError(
                "BandConfig: need 0 <= lower_quantile < upper_quantile <= 1, got "
                f"{self.lower_quantile!r}, {self.upper_quantile!r}"
            )
        if not self.n_sigma > 0:
            raise ValueError(f"BandConfig: n_sigma must be positive, got {self.n_sigma!r}")

    def interval(self, samples: np.ndarray, centre: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``samples: (M, B)`` (M refits), ``centre: (B,)`` (the primary model, optional) ->
        ``(lower (B,), upper (B,))``, with ``lower <= centre <= upper`` where a centre is given."""
        samples = np.asarray(samples, dtype=np.float64)
        if samples.ndim != 2 or samples.shape[0] < 2:
            raise ValueError(f"BandConfig.interval: need samples of shape (M >= 2, B), got {samples.shape}")
        if self.kind == "quantile":
            lower, upper = np.quantile(samples, [self.lower_quantile, self.upper_quantile], axis=0)
        else:
            mean = samples.mean(axis=0)
            spread = self.n_sigma * samples.std(axis=0, ddof=1)
            lower, upper = mean - spread, mean + spread
        if centre is None:
            return lower, upper
        centre = np.asarray(centre, dtype=np.float64)
        if centre.shape != lower.shape:
            raise ValueError(f"BandConfig.interval: centre has shape {centre.shape}, the samples' band {lower.shape}")
        # the band around the primary model: [min(lower, centre), max(upper, centre)]
        return np.fmin(lower, centre), np.fmax(upper, centre)


@dataclass(frozen=True)
class IdentifiabilityConfig:
    """When a derivative counts as identified.

    ``max_relative_width``: band width ``upper - lower`` at most this fraction of ``|estimate|``.
    ``min_excitation``: the input's training range at least this many perturbation steps.
    ``min_support``: at least this many training rows near the condition, "near" meaning within
    ``support_steps`` perturbation steps in the perturbed input and in the swept angle.
    ``max_model_disagreement``: where several model kinds estimate the derivative at the
    condition, their spread ``max - min`` at most this fraction of the mean ``|estimate|``.
    ``max_variance_inflation``: the variance inflation of the perturbed input among the model's
    other inputs, over the training rows near the condition in the swept angle, at most this.
    ``reconstruction_variants``: the alternative settings of the compatibility check under which
    the reconstruction-sensitivity check refits the models
    (:data:`neurofuzzy.analysis.reconstruction_sensitivity.VARIANTS`; empty: no check);
    ``max_reconstruction_change``: the largest relative change of the derivative over them.
    ``max_local_slope_difference``: the model's derivative at most this fraction of its value from
    the local fit of the training rows near the condition
    (:func:`neurofuzzy.analysis.derivatives.local_slope`, over the rows within
    ``local_slope_steps`` perturbation steps in the swept angle); ``.inf``: no check.
    """

    max_relative_width: float = 0.5
    min_excitation: float = 3.0
    min_support: int = 10
    support_steps: float = 2.0
    max_model_disagreement: float = 0.1
    max_variance_inflation: float = math.inf
    reconstruction_variants: tuple[str, ...] = ("no_moment_relation",)
    max_reconstruction_change: float = 0.1
    max_local_slope_difference: float = 0.06
    local_slope_steps: float = 1.0

    def __post_init__(self) -> None:
        for key in ("max_relative_width", "min_excitation", "min_support", "support_steps",
                    "max_model_disagreement", "max_variance_inflation", "max_reconstruction_change",
                    "max_local_slope_difference", "local_slope_steps"):
            if not getattr(self, key) > 0:
                raise ValueError(f"IdentifiabilityConfig: {key} must be positive, got {getattr(self, key)!r}")
        unknown = [name for name in self.reconstruction_variants if name not in VARIANTS]
        if unknown or len(set(self.reconstruction_variants)) != len(self.reconstruction_variants):
            raise ValueError(f"IdentifiabilityConfig: reconstruction_variants must be distinct names among "
                             f"{sorted(VARIANTS)}, got {list(self.reconstruction_variants)!r}")


def identifiable(
    estimate: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    excitation: float | np.ndarray,
    config: IdentifiabilityConfig | None = None,
    *,
    extrapolated: np.ndarray | None = None,
    support: np.ndarray | None = None,
    disagreement: np.ndarray | None = None,
    variance_inflation: np.ndarray | None = None,
    reconstruction_change: np.ndarray | None = None,
    local_slope_difference: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The identifiability rule, element-wise over ``(B,)`` arrays.

    ``extrapolated`` (bool ``(B,)``, optional) marks conditions outside the training envelope;
    ``support`` (``(B,)``, optional) counts the training rows near each condition;
    ``disagreement`` (``(B,)``, optional) is the relative spread of the model kinds' estimates
    (NaN: a single kind, no check); ``variance_inflation`` (``(B,)``, optional) that of the
    perturbed input near the condition; ``reconstruction_change`` (``(B,)``, optional) the
    largest relative change of the derivative over the reconstruction variants (NaN: not
    checked; :mod:`.reconstruction_sensitivity`); ``local_slope_difference`` (``(B,)``, optional)
    the relative distance of the derivative from the local fit of the training rows near the
    condition (inf: too few rows to take it). Returns ``(flag (B,) bool, reason (B,) str)``
    with reasons, in this order of precedence, ``"no ensemble"`` (NaN band), ``"extrapolated"``,
    ``"sparse data"``, ``"input not excited"``, ``"inputs confounded"``, ``"band too wide"``,
    ``"models disagree"``, ``"reconstruction-sensitive"``, ``"local fit disagrees"`` and
    ``"identified"``.
    """
    config = config or IdentifiabilityConfig()
    estimate, lower, upper = (np.asarray(a, dtype=np.float64) for a in (estimate, lower, upper))
    excitation = np.broadcast_to(np.asarray(excitation, dtype=np.float64), estimate.shape)
    outside = np.zeros(estimate.shape, dtype=bool) if extrapolated is None else np.asarray(extrapolated, dtype=bool)
    sparse = (np.zeros(estimate.shape, dtype=bool) if support is None
              else np.asarray(support, dtype=np.float64) < config.min_support)
    no_band = ~(np.isfinite(lower) & np.isfinite(upper))
    not_excited = excitation < config.min_excitation
    with np.errstate(invalid="ignore"):
        too_wide = ~((upper - lower) <= config.max_relative_width * np.abs(estimate))
        disagree = (np.zeros(estimate.shape, dtype=bool) if disagreement is None
                    else np.asarray(disagreement, dtype=np.float64) > config.max_model_disagreement)
        confounded = (np.zeros(estimate.shape, dtype=bool) if variance_inflation is None
                      else ~(np.asarray(variance_inflation, dtype=np.float64) <= config.max_variance_inflation))
        sensitive = (np.zeros(estimate.shape, dtype=bool) if reconstruction_change is None
                     else np.asarray(reconstruction_change, dtype=np.float64) > config.max_reconstruction_change)
        local = (np.zeros(estimate.shape, dtype=bool) if local_slope_difference is None
                 else np.asarray(local_slope_difference, dtype=np.float64) > config.max_local_slope_difference)
    reason = np.select(
        [no_band, outside, sparse, not_excited, confounded, too_wide, disagree, sensitive, local],
        ["no ensemble", "extrapolated", "sparse data", "input not excited", "inputs confounded", "band too wide",
         "models disagree", "reconstruction-sensitive", "local fit disagrees"],
        default="identified",
    )
    return reason == "identified", reason


class ModelEnsemble:
    """A central model and refitted members; behaves as the central model for evaluation.

    ``members`` (at least 2) and ``central`` satisfy :class:`neurofuzzy.analysis.AeroModel`
    (``input_names``, ``envelope``, ``__call__(x: (B, k)) -> (B,)``) with the same inputs.
    """

    def __init__(self, members: Sequence, central=None, *, band: BandConfig | None = None):
        members = list(members)
        if len(members) < 2:
            raise ValueError(f"ModelEnsemble: need at least 2 members for a band, got {len(members)}")
        self.central = central if central is not None else members[0]
        names = list(self.central.input_names)
        for i, member in enumerate(members):
            if list(member.input_names) != names:
                raise ValueError(
                    f"ModelEnsemble: member {i} has inputs {list(member.input_names)}, the central model {names}"
                )
        self.members = members
        self.band = band or BandConfig()

    @property
    def input_names(self) -> list[str]:
        return list(self.central.input_names)

    @property
    def envelope(self) -> Mapping[str, tuple[float, float]]:
        return self.central.envelope

    @property
    def module(self):
        """The central model's torch module (for dtype), or the central model itself."""
        return getattr(self.central, "module", self.central)

    def __call__(self, x: torch.Tensor) -> torch.Tensor:
        """Central model output: ``x (B, k) -> (B,)``."""
        return self.central(x)

    def __len__(self) -> int:
        return len(self.members)


def block_bootstrap(
    n_rows: int, *, n_replicates: int, block_length: int, seed: int = 0
) -> list[np.ndarray]:
    """Non-overlapping block bootstrap (Carlstein 1986): ``n_replicates`` index arrays of about ``n_rows``.

    The rows are cut into ``ceil(n_rows / block_length)`` contiguous blocks of (nearly) equal
    length; a replicate draws that many blocks with replacement and concatenates them (time order
    inside a block kept). Every row is equally likely to be drawn, also near the ends of the
    flight, which a moving-block bootstrap under-samples.
    """
    for key, value in (("n_rows", n_rows), ("n_replicates", n_replicates), ("block_length", block_length)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
            raise ValueError(f"block_bootstrap: {key} must be a positive integer, got {value!r}")
    if block_length > n_rows:
        raise ValueError(f"block_bootstrap: block_length {block_length} exceeds n_rows {n_rows}")
    rng = np.random.default_rng(seed)
    blocks = np.array_split(np.arange(n_rows), -(-n_rows // block_length))
    replicates = []
    for _ in range(n_replicates):
        drawn = rng.integers(0, len(blocks), size=len(blocks))  # (n_blocks,)
        replicates.append(np.concatenate([blocks[j] for j in drawn]))
    return replicates


def refit_ensemble(
    model,
    x: torch.Tensor,
    y: torch.Tensor,
    fit: Callable[[torch.nn.Module, torch.Tensor, torch.Tensor], object],
    *,
    n_members: int = 20,
    block_length: int | None = None,
    seed: int = 0,
    reinitialise: bool = False,
    band: BandConfig | None = None,
) -> ModelEnsemble:
    """An ensemble of copies of ``model`` refitted by ``fit(module, x_b, y_b)`` on block resamples.

    ``x: (N, k)``, ``y: (N,)`` are the training rows in time order (physical inputs).
    ``block_length`` defaults to ``N // 10``; ``block_length=0`` means no resampling (every member
    sees all rows, useful with ``reinitialise=True`` for a seed ensemble). With ``reinitialise``
    the copy's weights are redrawn (``reset_parameters`` of its submodules, seed ``seed + i``)
    before the fit: the FFNN ensemble. For the FLM, ``fit`` is a least-squares refit of the
    consequents (fast). ``model`` is a loaded model (its ``.module`` is refitted) or a module.
    """
    if x.ndim != 2 or y.ndim != 1 or x.shape[0] != y.shape[0]:
        raise ValueError(f"refit_ensemble: need x (N, k) and y (N,), got {tuple(x.shape)} and {tuple(y.shape)}")
    n_rows = x.shape[0]
    if block_length is None:
        block_length = max(1, n_rows // 10)
    if block_length == 0:
        indices = [np.arange(n_rows)] * n_members
    else:
        indices = block_bootstrap(n_rows, n_replicates=n_members, block_length=block_length, seed=seed)
    members = []
    for i, index in enumerate(indices):
        member = copy.deepcopy(model)
        module = getattr(member, "module", member)
        if reinitialise:
            with torch.random.fork_rng(devices=[]):
                torch.manual_seed(seed + i)
                for submodule in module.modules():
                    if hasattr(submodule, "reset_parameters"):
                        submodule.reset_parameters()
        rows = torch.as_tensor(index, dtype=torch.long)
        fit(module, x[rows], y[rows])
        members.append(member)
    return ModelEnsemble(members, central=model, band=band)


def bootstrap_flm(
    model,
    x: torch.Tensor,
    y: torch.Tensor,
    *,
    n_members: int = 20,
    block_length: int | None = None,
    seed: int = 0,
    ridge: float = 1e-8,
    band: BandConfig | None = None,
) -> ModelEnsemble:
    """FLM ensemble: the fitted structure (MF counts, peaks) kept, the consequents refitted by
    least squares (Eq. 5) on block-bootstrap resamples of the training rows ``x (N, k)``, ``y (N,)``."""

    def fit(module: torch.nn.Module, x_b: torch.Tensor, y_b: torch.Tensor) -> None:
        fit_least_squares(module, x_b, y_b, ridge=ridge)

    return refit_ensemble(model, x, y, fit, n_members=n_members, block_length=block_length, seed=seed, band=band)


def ffnn_ensemble(
    model,
    x: torch.Tensor,
    y: torch.Tensor,
    *,
    n_members: int = 5,
    block_length: int | None = 0,
    seed: int = 0,
    band: BandConfig | None = None,
    **fit_options,
) -> ModelEnsemble:
    """FFNN ensemble: fresh initialisations (seed ``seed + i``) trained by
    :func:`neurofuzzy.fit_iterative` with ``fit_options`` (``method``, ``iterations``, ``lr``,
    ``x_val``/``y_val``/``patience`` ...), on all rows (``block_length=0``, the default) or on
    block resamples."""
    member_seed = iter(range(seed, seed + n_members))

    def fit(module: torch.nn.Module, x_b: torch.Tensor, y_b: torch.Tensor) -> None:
        fit_iterative(module, x_b, y_b, seed=next(member_seed), **fit_options)

    return refit_ensemble(model, x, y, fit, n_members=n_members, block_length=block_length, seed=seed,
                          reinitialise=True, band=band)
