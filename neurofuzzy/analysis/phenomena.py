"""The paper's section-VI findings as phenomena detected from a flight's models (section VI; Figs. 7-11).

Each phenomenon is a quantity computed from the coefficient models along the flight path, so
that the same function run on the identified models and on the true aerodynamics (the
simulator's ``TrueAerodynamics``) gives the estimate and the truth of the same thing. Rows: the
path's airborne rows (the models' training rows); *crosswind rows* are those with ``|beta| >=
beta_large_deg``; *in ground effect* ``h_b <= h_b_ground``; *out of it* ``h_b >= h_b_free``.
Derivatives are the central differences of :mod:`.derivatives` (1 deg), about each row.

Static phenomena, a per-row effect ``e`` averaged over the rows where it applies:

- ``Cnb_sideslip``, directional stability falling with ``|beta|`` (crosswind rows out of ground
  effect): ``e = Cnb(row) - Cnb(row, beta = 0)``; expected negative;
- ``Cnb_ground``, directional stability falling near the ground in crosswind (crosswind rows in
  ground effect): ``e = Cnb(row) - Cnb(row, h_b = h_b_free)``; expected negative;
- ``Cndr_ground``, rudder effectiveness lost near the ground at large ``|beta|`` (the same rows):
  ``e = Cndr(row) - Cndr(row, h_b = h_b_free)``; expected positive (Cndr < 0 shrinking);
- ``Cm_crosswind_ground``, the crosswind-induced pitching moment in ground effect (the same
  rows): ``e = [Cm(row) - Cm(row, beta = 0)] - [Cm(row, h_b = h_b_free) - Cm(row, beta = 0,
  h_b = h_b_free)]``; expected negative (nose down);
- ``Cnr_unstable``, yaw damping turning unstable: ``e = Cnr(row)`` on all rows; its rows are
  those where ``Cnr > 0`` (and the band's lower bound too, for an ensemble); expected positive.

Unsteady phenomena, from hysteresis loops imposed on the model about the crosswind rows' mean
condition (all rows where there are too few): a harmonic motion of one angle and its rate,
``x = x_0 + A sin(w t)``, ``x_dot = A w cos(w t)`` (body rates zero), with ``k = w l / (2 V)``.
The response ``C = C_0 + a sin + c cos`` gives the rate derivative ``C_xdot = c / (A k)`` (per
``x_dot l/2V``) and the loop's direction: clockwise (signed area ``-pi A c < 0``) for
``C_xdot > 0``, counterclockwise for ``C_xdot < 0`` (:mod:`.hysteresis`, the paper's sign rule):

- ``Cn_beta_loop`` (Cnbdot; the paper: counterclockwise, unstable damping), ``Cy_beta_loop``
  (CYbdot), sideslip loops about the crosswind rows' mean sideslip, ``l = b``;
- ``CN_alpha_loop`` (CNadot), an angle-of-attack loop, ``l = cbar``.

A phenomenon is *found* when its estimate has the expected sign, is at least ``min_effect`` in
size, holds on at least ``min_rows`` rows (static ones), and, for an ensemble, its band (over the
members, widened to hold the central model's value) excludes zero. For a model without members the band is NaN and only the size counts.

The band holds the models' spread on one reconstruction of the record, not the reconstruction's
own systematic error, so more rules make a phenomenon *identifiable* (``found`` needs all):

- *Band width.* For an ensemble, the band at most ``max_relative_width`` times ``|estimate|`` wide
  (the derivatives' rule, :class:`~neurofuzzy.analysis.ensemble.IdentifiabilityConfig`), or times
  ``min_effect`` where the estimate is smaller (a band that resolves "smaller than called found"
  identifies that): a band excluding zero but many times wider than the value does not measure it. Measured on the linear
  737 (seed 23): the FLM's Cnr turned "unstable" +0.029 [+0.028, +1.09] over the last 2.5 s
  before touchdown, in its second hdot cell, where the members reach +1.3.
- *Provenance.* A loop of a coefficient against an angle that the compatibility check read from
  that coefficient's own relation is not identifiable from the record (``reconstructed``, from
  :func:`reconstructed_angles`): the filter has no sideslip vane, so with its side-force relation
  a_y = qbar S / m (CY0 + CYb beta + CYdr dr) (:mod:`neurofuzzy.flight.compat`) the processed beta
  is largely a function of the processed Cy, and the phase between them is the filter's blend of
  that relation with the kinematics, whatever the aircraft does. Measured on the crosswind decrab
  (bench/README.md, issue 11, fourth pass): the Cy-beta loop of a linear fit is +0.18..+0.77 on
  the linear 737 (true 0) and +0.19..+0.60 on the 737-phenomena (true +1.0) over three seeds; the
  737-phenomena's less the linear 737's is -0.93..+0.07 over the seeds and the filter settings
  tried, never near the +1.0 by which the truths differ; and it scales with the relation's weight
  (a_y noise 0.02 / 0.05 / 0.2 m/s^2: +0.14 / +0.44 / +3.0 on the linear 737, seed 5).
- *Reconstruction variants.* Where ``variants`` are given (the same coefficient models fitted on
  the record reprocessed under other defensible settings of the reconstruction), a loop whose
  central estimate changes sign under any of them is not identifiable; ``variant_min`` /
  ``variant_max`` are the variants' estimates. A variant is compared only on the coefficients it
  models. (The static phenomena are not compared: their estimates on a model without the effect
  are zero to rounding, whose sign means nothing.)
- *Out of ground effect.* Where ``free_air`` models are given (the same coefficient models fitted
  on the path's rows out of ground effect only, ``h_b >= h_b_free``), a loop that they do not also
  find (sign, size, band) is not identifiable: near the ground the flare's slow alpha_dot comes
  with the ground effect, which a rate term can stand in for. Measured on the linear 737 (seed 5):
  the FFNN's CN-alpha loop +13.4 [+10.9, +13.3] on all rows, +2.2 [-12.5, +1.3] out of ground
  effect.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from neurofuzzy._tables import require_columns
from neurofuzzy.analysis.derivatives import AeroModel, ReferenceLengths, derivative, evaluate, reference_lengths
from neurofuzzy.analysis.ensemble import BandConfig, IdentifiabilityConfig, ModelEnsemble
from neurofuzzy.analysis.oscillation import harmonic_response
from neurofuzzy.flight.units import RAD_PER_DEG

__all__ = ["PhenomenaConfig", "PHENOMENA", "PHENOMENA_COLUMNS", "Phenomena", "detect_phenomena",
           "reconstructed_angles"]

#: name -> (coefficient, expected sign, what it is)
PHENOMENA: dict[str, tuple[str, int, str]] = {
    "Cnb_sideslip": ("Cn", -1, "directional stability falling with |beta|"),
    "Cnb_ground": ("Cn", -1, "directional stability falling near the ground in crosswind"),
    "Cndr_ground": ("Cn", +1, "rudder effectiveness lost near the ground at large |beta|"),
    "Cm_crosswind_ground": ("Cm", -1, "crosswind-induced nose-down Cm in ground effect"),
    "Cnr_unstable": ("Cn", +1, "yaw damping turning unstable (Cnr > 0)"),
    "Cn_beta_loop": ("Cn", -1, "Cn-beta hysteresis loop (Cnbdot; counterclockwise if negative)"),
    "Cy_beta_loop": ("Cy", +1, "Cy-beta hysteresis loop (CYbdot; clockwise if positive)"),
    "CN_alpha_loop": ("CN", +1, "CN-alpha hysteresis loop (CNadot; clockwise if positive)"),
}
#: Columns of :attr:`Phenomena.table`, in order.
PHENOMENA_COLUMNS = ("phenomenon", "coefficient", "expected_sign", "estimate", "lower", "upper", "rows",
                     "t_first", "t_last", "direction", "found", "identifiable", "reason", "variant_min",
                     "variant_max", "free_air", "description")

_LOOPS = {"Cn_beta_loop": ("beta", "beta_dot", "b"), "Cy_beta_loop": ("beta", "beta_dot", "b"),
          "CN_alpha_loop": ("alpha", "alpha_dot", "cbar")}


def _default_min_effect() -> dict[str, float]:
    # about 10 % of the linear 737's derivative for the stiffness changes; loops per unit rate
    return {"Cnb_sideslip": 0.025, "Cnb_ground": 0.025, "Cndr_ground": 0.02, "Cm_crosswind_ground": 0.005,
            "Cnr_unstable": 0.02, "Cn_beta_loop": 0.1, "Cy_beta_loop": 0.2, "CN_alpha_loop": 1.0}


@dataclass(frozen=True)
class PhenomenaConfig:
    """Where each phenomenon is looked for and how large it must be to be called found.

    ``beta_large_deg``: |beta| of the crosswind rows; ``h_b_ground``/``h_b_free``: in and out of
    ground effect; ``min_rows``: rows a static phenomenon needs; ``min_effect``: name -> smallest
    |estimate| called found (per rad, or per unit non-dimensional rate); ``loop_amplitude_deg``,
    ``loop_k``, ``n_points``: the hysteresis motions; ``band``: the ensemble band (default 5-95 %);
    ``max_relative_width``: the widest band, as a fraction of ``max(|estimate|, min_effect)``, of an
    identifiable phenomenon (default the derivatives' ``IdentifiabilityConfig.max_relative_width``).
    """

    beta_large_deg: float = 3.0
    h_b_ground: float = 0.3
    h_b_free: float = 0.7
    min_rows: int = 4
    min_effect: Mapping[str, float] = field(default_factory=_default_min_effect)
    loop_amplitude_deg: float = 2.0
    loop_k: float = 0.1
    n_points: int = 32
    band: BandConfig | None = None
    max_relative_width: float = field(default_factory=lambda: IdentifiabilityConfig().max_relative_width)

    def __post_init__(self) -> None:
        if not 0 < self.h_b_ground < self.h_b_free:
            raise ValueError(f"PhenomenaConfig: need 0 < h_b_ground < h_b_free, got {self.h_b_ground!r}, "
                             f"{self.h_b_free!r}")
        if (not self.beta_large_deg > 0 or not self.loop_amplitude_deg > 0 or not self.loop_k > 0
                or not self.max_relative_width > 0):
            raise ValueError("PhenomenaConfig: beta_large_deg, loop_amplitude_deg, loop_k and max_relative_width "
                             f"must be positive, got {self.beta_large_deg!r}, {self.loop_amplitude_deg!r}, "
                             f"{self.loop_k!r}, {self.max_relative_width!r}")
        unknown = sorted(set(self.min_effect) - set(PHENOMENA))
        if unknown:
            raise ValueError(f"PhenomenaConfig: min_effect names {unknown} are not phenomena {sorted(PHENOMENA)}")


@dataclass
class Phenomena:
    """What :func:`detect_phenomena` found: ``table`` (one row per phenomenon,
    :data:`PHENOMENA_COLUMNS`) and ``histories`` (name -> DataFrame ``t``, ``effect``, ``lower``,
    ``upper`` over the rows where a static phenomenon applies)."""

    table: pd.DataFrame
    histories: dict[str, pd.DataFrame]


def reconstructed_angles(compat_diagnostics: Mapping) -> dict[str, str]:
    """Angle -> the coefficient whose relation the compatibility check read it from, given the
    check's diagnostics (``analyse``'s ``compat`` stage; ``reconstruct``'s attrs): ``{"beta": "Cy"}``
    where its side-force relation ran (``side_force``), since the filter has no sideslip vane;
    ``{}`` otherwise. The angle of attack has a vane (its normal-force relation only fills in
    between the vane's samples), so it is never listed.

    Raises ``ValueError`` when the diagnostics do not say whether the side-force relation ran."""
    if "side_force" not in compat_diagnostics:
        raise ValueError("reconstructed_angles: the compat diagnostics have no 'side_force' entry "
                         f"(keys {sorted(compat_diagnostics)}); pass the compat stage's diagnostics")
    return {"beta": "Cy"} if compat_diagnostics["side_force"] else {}


def _check_reconstructed(reconstructed: Mapping[str, str]) -> None:
    angles = {angle for angle, _, _ in _LOOPS.values()}
    coefficients = {c for c, _, _ in PHENOMENA.values()}
    for angle, coefficient in reconstructed.items():
        if angle not in angles or coefficient not in coefficients:
            raise ValueError(f"detect_phenomena: reconstructed maps an angle of {sorted(angles)} to a coefficient "
                             f"of {sorted(coefficients)}; got {angle!r}: {coefficient!r}")


def _members(model: AeroModel | ModelEnsemble) -> tuple[AeroModel, list[AeroModel]]:
    if isinstance(model, ModelEnsemble):
        return model.central, list(model.members)
    return model, []


def _derivative(model: AeroModel, rows: pd.DataFrame, name: str, lengths: ReferenceLengths) -> np.ndarray:
    """Cnb, Cndr (per rad) or Cnr (per r b/2V) of one model at each row, ``(n,)``."""
    return derivative(model, rows, name, b=lengths.b, cbar=lengths.cbar)["estimate"].to_numpy()


def _static_effect(name: str, model: AeroModel, rows: pd.DataFrame, free: float,
                   lengths: ReferenceLengths) -> np.ndarray:
    """The per-row effect ``e`` of static phenomenon ``name`` (module docstring), ``(n,)``."""
    if name == "Cnr_unstable":
        return _derivative(model, rows, "Cnr", lengths)
    level = rows.assign(h_b=free)
    if name == "Cnb_sideslip":
        return _derivative(model, rows, "Cnb", lengths) - _derivative(model, rows.assign(beta=0.0), "Cnb", lengths)
    if name == "Cnb_ground":
        return _derivative(model, rows, "Cnb", lengths) - _derivative(model, level, "Cnb", lengths)
    if name == "Cndr_ground":
        return _derivative(model, rows, "Cndr", lengths) - _derivative(model, level, "Cndr", lengths)
    # Cm_crosswind_ground: the sideslip increment in ground effect less the one out of it
    return ((evaluate(model, rows) - evaluate(model, rows.assign(beta=0.0)))
            - (evaluate(model, level) - evaluate(model, level.assign(beta=0.0))))


def _rows_for(name: str, path: pd.DataFrame, config: PhenomenaConfig) -> pd.DataFrame:
    crosswind = np.abs(path["beta"].to_numpy()) >= config.beta_large_deg * RAD_PER_DEG
    h_b = path["h_b"].to_numpy()
    if name == "Cnr_unstable":
        return path
    if name == "Cnb_sideslip":
        return path[crosswind & (h_b >= config.h_b_free)]
    return path[crosswind & (h_b <= config.h_b_ground)]


def _loop_damping(model: AeroModel, base: pd.DataFrame, name: str, config: PhenomenaConfig,
                  lengths) -> float:
    """``C_xdot = c / (A k)`` of the loop of phenomenon ``name`` about ``base`` (one row)."""
    angle, rate, length_name = _LOOPS[name]
    length = getattr(lengths, length_name)
    amplitude = config.loop_amplitude_deg * RAD_PER_DEG
    # k = w l / (2 V)
    omega = 2.0 * config.loop_k * float(base["V"].iloc[0]) / length
    motion = {angle: (amplitude, 0.0), rate: (0.0, amplitude * omega)}
    condition = base.assign(**{rate: 0.0, "p": 0.0, "q": 0.0, "r": 0.0}, **({"k2": config.loop_k} if angle == "beta" else {}))
    response = harmonic_response(model, condition, motion, n_points=config.n_points)
    return float(response.out_of_phase[0]) / (amplitude * config.loop_k)


def _loop(model: AeroModel | ModelEnsemble, base: pd.DataFrame, name: str, config: PhenomenaConfig,
          lengths: ReferenceLengths, band: BandConfig) -> tuple[float, float, float, bool]:
    """The loop of phenomenon ``name`` of a model or ensemble: ``(estimate, lower, upper,
    significant)``, significant = expected sign, at least ``min_effect``, band excluding zero."""
    central, members = _members(model)
    estimate = _loop_damping(central, base, name, config, lengths)
    samples = np.array([_loop_damping(m, base, name, config, lengths) for m in members])  # (M,)
    lower, upper = ((float(v[0]) for v in band.interval(samples[:, None], np.array([estimate]))) if len(samples)
                    else (math.nan, math.nan))
    excludes_zero = not len(samples) or lower * upper > 0
    significant = bool(np.sign(estimate) == PHENOMENA[name][1] and abs(estimate) >= config.min_effect.get(name, 0.0)
                       and excludes_zero)
    return estimate, lower, upper, significant


def _identifiability(name: str, coefficient: str, interval: tuple[float, float, float],
                     variant_estimates: Mapping[str, float], reconstructed: Mapping[str, str],
                     free_air: tuple | None, config: PhenomenaConfig) -> tuple[bool, str]:
    """Whether phenomenon ``name`` is identifiable (module docstring: band width, provenance,
    reconstruction variants, out of ground effect) and why not; ``interval`` its ``(estimate,
    lower, upper)``, ``free_air`` the loop of the free-air models."""
    estimate, lower, upper = interval
    if name in _LOOPS and reconstructed.get(_LOOPS[name][0]) == coefficient:
        angle = _LOOPS[name][0]
        return False, f"{angle} reconstructed from the {coefficient} relation (no vane)"
    # (upper - lower) <= max_relative_width max(|estimate|, min_effect)
    scale = max(abs(estimate), config.min_effect.get(name, 0.0))
    if np.isfinite(lower) and np.isfinite(upper) and upper - lower > config.max_relative_width * scale:
        return False, f"band too wide ({upper - lower:.3g} against {scale:.3g})"
    flipped = [v for v, e in variant_estimates.items() if not np.sign(e) == np.sign(estimate)]
    if flipped:
        return False, "sign changes under reconstruction variant(s) " + ", ".join(flipped)
    if free_air is not None and not free_air[3]:
        return False, (f"not found out of ground effect ({free_air[0]:+.3g} [{free_air[1]:+.3g}, "
                       f"{free_air[2]:+.3g}])")
    return True, ""


def detect_phenomena(
    models: Mapping[str, AeroModel | ModelEnsemble],
    path: pd.DataFrame,
    *,
    aircraft: object | None = None,
    b: float | None = None,
    cbar: float | None = None,
    config: PhenomenaConfig | None = None,
    reconstructed: Mapping[str, str] | None = None,
    variants: Mapping[str, Mapping[str, AeroModel | ModelEnsemble]] | None = None,
    free_air: Mapping[str, AeroModel | ModelEnsemble] | None = None,
) -> Phenomena:
    """Look for each phenomenon of :data:`PHENOMENA` in the models of one flight.

    Args:
        models: coefficient (``"Cn"``, ``"Cy"``, ``"Cm"``, ``"CN"``) -> model or ensemble; a
            phenomenon whose coefficient has no model is left out.
        path: the flight's airborne rows (processed-table columns: the models' inputs, ``V``,
            ``beta``, ``h_b`` and ``t``).
        aircraft: anything with ``b`` and ``cbar`` [m], or ``b=`` and ``cbar=``.
        config: where and how large (default :class:`PhenomenaConfig`).
        reconstructed: angle -> coefficient whose relation the compatibility check read the
            angle from (:func:`reconstructed_angles`); that coefficient's loops against that angle
            are not identifiable. Default: none.
        variants: variant name -> coefficient -> model or ensemble (its central model is used):
            the models fitted on the record reprocessed under that variant of the
            reconstruction, evaluated on the same ``path`` rows; a loop whose estimate changes
            sign under one is not identifiable. Default: none.
        free_air: coefficient -> the same model or ensemble fitted on the rows out of ground
            effect only; a loop of a coefficient here that it does not also find is not
            identifiable. Default: none.

    Returns:
        :class:`Phenomena`; ``found`` is False where ``identifiable`` is, ``reason`` says why.
        Raises ``ValueError`` when ``path`` lacks ``t``, ``V``, ``beta`` or ``h_b`` or has no
        rows, or ``reconstructed`` names an angle without a loop or an unknown coefficient.
    """
    config = config or PhenomenaConfig()
    reconstructed = dict(reconstructed or {})
    _check_reconstructed(reconstructed)
    variants = {name: {c: _members(m)[0] for c, m in by_coefficient.items()}
                for name, by_coefficient in (variants or {}).items()}
    lengths = reference_lengths(aircraft, b=b, cbar=cbar)
    require_columns(path, ("t", "V", "beta", "h_b"), "detect_phenomena: the path")
    if path.empty:
        raise ValueError("detect_phenomena: the path has no rows")
    band = config.band or BandConfig()
    crosswind = path[np.abs(path["beta"].to_numpy()) >= config.beta_large_deg * RAD_PER_DEG]
    loop_rows = crosswind if len(crosswind) >= config.min_rows else path
    base = loop_rows.select_dtypes("number").mean().to_frame().T  # (1, columns)
    records, histories = [], {}
    for name, (coefficient, sign, description) in PHENOMENA.items():
        if coefficient not in models:
            continue
        central, members = _members(models[coefficient])
        minimum = config.min_effect.get(name, 0.0)
        record = {"phenomenon": name, "coefficient": coefficient, "expected_sign": sign, "description": description,
                  "rows": 0, "t_first": math.nan, "t_last": math.nan, "direction": "", "variant_min": math.nan,
                  "variant_max": math.nan, "free_air": math.nan}
        free = None
        if name in _LOOPS:
            estimate, lower, upper, significant = _loop(models[coefficient], base, name, config, lengths, band)
            variant_estimates = {v: _loop_damping(by_coefficient[coefficient], base, name, config, lengths)
                                 for v, by_coefficient in variants.items() if coefficient in by_coefficient}
            if free_air and coefficient in free_air:
                free = _loop(free_air[coefficient], base, name, config, lengths, band)
                record["free_air"] = free[0]
            record.update(estimate=estimate, lower=lower, upper=upper, rows=len(loop_rows),
                          direction="none" if estimate == 0 else ("clockwise" if estimate > 0 else "counterclockwise"))
        else:
            rows = _rows_for(name, path, config)
            if rows.empty:
                records.append({**record, "estimate": math.nan, "lower": math.nan, "upper": math.nan, "found": False,
                                "identifiable": False, "reason": "no rows where it applies"})
                continue
            effect = _static_effect(name, central, rows, config.h_b_free, lengths)  # (n,)
            samples = (np.stack([_static_effect(name, m, rows, config.h_b_free, lengths) for m in members])
                       if members else np.empty((0, len(rows))))  # (M, n)
            row_lower, row_upper = band.interval(samples, effect) if members else (np.full(len(rows), np.nan),) * 2
            histories[name] = pd.DataFrame({"t": rows["t"].to_numpy(), "effect": effect, "lower": row_lower,
                                            "upper": row_upper})
            if name == "Cnr_unstable":
                # its rows are where the damping is unstable (lower bound above zero for an ensemble)
                unstable = (effect > 0) & (~np.isfinite(row_lower) | (row_lower > 0))
                effect, samples, rows = effect[unstable], samples[:, unstable], rows[unstable]
                if not unstable.any():
                    records.append({**record, "estimate": math.nan, "lower": math.nan, "upper": math.nan,
                                    "found": False, "identifiable": True, "reason": ""})
                    continue
            estimate = float(effect.mean())
            if len(samples):
                lower, upper = (float(v[0]) for v in band.interval(samples.mean(axis=1)[:, None], np.array([estimate])))
            else:
                lower = upper = math.nan
            variant_estimates = {}
            excludes_zero = not len(samples) or lower * upper > 0
            record.update(estimate=estimate, lower=lower, upper=upper, rows=len(rows),
                          t_first=float(rows["t"].min()), t_last=float(rows["t"].max()))
            significant = bool(np.sign(estimate) == sign and abs(estimate) >= minimum and excludes_zero
                               and len(rows) >= config.min_rows)
        identifiable, reason = _identifiability(name, coefficient, (estimate, lower, upper), variant_estimates,
                                                reconstructed, free, config)
        if variant_estimates:
            record.update(variant_min=min(variant_estimates.values()), variant_max=max(variant_estimates.values()))
        record.update(found=significant and identifiable, identifiable=identifiable, reason=reason)
        records.append(record)
    return Phenomena(pd.DataFrame.from_records(records, columns=PHENOMENA_COLUMNS), histories)
