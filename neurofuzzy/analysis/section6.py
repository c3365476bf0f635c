"""The paper's section VI on one flight's models: set-point derivatives (Table 4) and their
identifiability, derivatives and oscillatory derivatives along the path (Figs. 6-7), ground effect
(Figs. 8-10) and sideslip hysteresis (Fig. 11).

:func:`analyse_models` computes them all into a :class:`ModelAnalysis`; the report
(:func:`neurofuzzy.analysis.report.render_analysis`) draws and writes them.
"""

from __future__ import annotations

import contextlib
import math
import warnings
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from neurofuzzy._tables import first_ground_time
from neurofuzzy.analysis.derivatives import (
    SetPointConfig,
    common_envelope,
    derivatives_along_path,
    identifiability,
    reference_lengths,
    set_point_table,
    set_point_truth,
)
from neurofuzzy.analysis.ensemble import IdentifiabilityConfig
from neurofuzzy.analysis.ground_effect import GroundEffectConfig, ground_effect
from neurofuzzy.analysis.hysteresis import HysteresisConfig, loop_table, sideslip_loops
from neurofuzzy.analysis.oscillation import oscillatory_derivatives
from neurofuzzy.config import from_mapping
from neurofuzzy.errors import EnvelopeWarning

__all__ = ["AnalysisConfig", "ModelAnalysis", "analyse_models", "identifiability_columns", "IDENTIFIABILITY_COLUMNS",
           "IDENTIFIABILITY_CHECK_COLUMNS", "EXTRAPOLATION_COLUMNS"]

#: Columns of the identifiability table the report writes, in order; the checks' own numbers
#: (:data:`IDENTIFIABILITY_CHECK_COLUMNS`) go before the verdict where the table has them.
IDENTIFIABILITY_COLUMNS = ("derivative", "condition", "model", "excitation", "relative_width", "outside",
                           "support", "disagreement", "identifiable", "reason")
#: The numbers behind "inputs confounded", "local fit disagrees" and "reconstruction-sensitive".
IDENTIFIABILITY_CHECK_COLUMNS = ("variance_inflation", "local_slope", "local_slope_difference",
                                 "reconstruction_change", "reconstruction_variant")


def identifiability_columns(table: pd.DataFrame) -> list[str]:
    """The columns of ``table`` (an identifiability table) the report writes, in order."""
    checks = [c for c in IDENTIFIABILITY_CHECK_COLUMNS if c in table.columns]
    return [*IDENTIFIABILITY_COLUMNS[:-2], *checks, *IDENTIFIABILITY_COLUMNS[-2:]]
#: Columns of :attr:`ModelAnalysis.extrapolation`: where an analysis drove a model outside its envelope.
EXTRAPOLATION_COLUMNS = ("model", "analysis", "message")


@dataclass(frozen=True)
class AnalysisConfig:
    """What :func:`analyse_models` computes.

    ``path_model``: the model label whose derivatives are drawn along the path (Figs. 6-7) and
    analysed for ground effect and hysteresis (the paper uses the FLM); the derivatives along the
    path are drawn for every model kind. ``set_points``: the angles of the Table-4 set points (the
    flown conditions, or the paper's); ``set_point_overrides``: inputs fixed at the set points
    besides the defaults (e.g. ``{"da": 0.0, "dr": 0.0}``). ``title``: the report's title;
    empty: from the flight (aircraft, landing or climb, windshear found or not).
    """

    set_point_derivatives: tuple[str, ...] = ("CNa", "Cma", "Cmde", "CYb", "Cnb", "Cndr", "Cnr", "Clb", "Clp")
    longitudinal_path: tuple[str, ...] = ("CNa", "Cma", "Cmde")
    lateral_path: tuple[str, ...] = ("CYb", "Cnb", "Cnr", "Cndr", "Clb", "Clp")
    oscillatory_path: tuple[str, ...] = ("CNa_osc", "Cma_osc", "Cmq_osc", "Cnr_osc")
    path_model: str = "FLM"
    set_points: SetPointConfig = field(default_factory=SetPointConfig)
    set_point_overrides: Mapping[str, float] = field(default_factory=dict)
    ground_effect: GroundEffectConfig = field(default_factory=GroundEffectConfig)
    hysteresis: HysteresisConfig = field(default_factory=HysteresisConfig)
    identifiability: IdentifiabilityConfig = field(default_factory=IdentifiabilityConfig)
    title: str = ""
    r2_target: float = 0.95

    @classmethod
    def from_dict(cls, data: Mapping[str, object]) -> AnalysisConfig:
        """Build from plain data (e.g. a YAML section); nested sections become their dataclasses.

        Unknown keys and wrong types raise :class:`~neurofuzzy.config.ConfigError` naming the
        key path; lists become tuples.
        """
        return from_mapping(cls, data, "analysis")


@dataclass
class ModelAnalysis:
    """What :func:`analyse_models` found. Tables are SI, derivatives per radian.

    ``set_points``: the Table-4 conditions; ``table4``: the set-point derivatives
    (``TABLE4_COLUMNS``); ``identifiability``: the verdict per derivative, condition and model;
    ``histories``/``oscillatory``: the path model's derivatives along the airborne path (``t`` and
    names), ``model_histories``: every model kind's (label -> frame, the path model's first);
    ``ground_effect``: the curves against h/b (None where the flight never flew in ground effect);
    ``loops``/``loop_table``: the sideslip loops and their summary (with ``model`` and
    ``mean_value``, the coefficient averaged over the loop); ``touchdown``: the first ground row's
    time [s] (None when all rows are airborne); ``not_applicable``: analysis -> why this flight
    holds nothing for it; ``extrapolation``: each place an analysis drove a model outside its
    training envelope (:data:`EXTRAPOLATION_COLUMNS`; one :class:`EnvelopeWarning` per model
    sums them up).
    """

    set_points: pd.DataFrame
    table4: pd.DataFrame
    identifiability: pd.DataFrame
    histories: pd.DataFrame
    oscillatory: pd.DataFrame
    ground_effect: pd.DataFrame | None
    loops: object
    loop_table: pd.DataFrame
    touchdown: float | None = None
    not_applicable: dict[str, str] = field(default_factory=dict)
    rows: str = "airborne"
    model_histories: dict[str, pd.DataFrame] = field(default_factory=dict)
    extrapolation: pd.DataFrame = field(default_factory=lambda: pd.DataFrame(columns=EXTRAPOLATION_COLUMNS))

    def airborne(self, processed: pd.DataFrame) -> pd.DataFrame:
        """The rows of ``processed`` the models were trained on (column ``rows``, where it has one)."""
        if self.rows not in processed.columns:
            return processed
        return processed[processed[self.rows].astype(bool)]


def analyse_models(
    processed: pd.DataFrame,
    models: Mapping[str, Mapping[str, object]],
    *,
    aircraft: object,
    truth: pd.DataFrame | None = None,
    true_derivatives: Callable[[pd.DataFrame], pd.DataFrame] | None = None,
    config: AnalysisConfig | None = None,
    rows: str = "airborne",
) -> ModelAnalysis:
    """Run the section-VI analyses on the models of one flight.

    ``processed``: the processed table of the flight. ``models``: label (``"FLM"``, ``"FFNN"``)
    -> coefficient (``"Cx"`` ... ``"Cn"``) -> model or :class:`ModelEnsemble`. ``aircraft``:
    anything with ``b`` and ``cbar``. ``truth``: true set-point derivatives (``derivative``,
    ``condition``, ``truth``; see :func:`set_point_truth`), or ``true_derivatives``: a function
    taking the set-point conditions (processed-table columns, SI) and returning one row per
    condition with a column per derivative name (e.g. the JSBSim virtual wind tunnel).
    ``rows``: the boolean column of the rows the models were trained on (their support and
    envelope; ``model_row`` leaves out the samples the quality screening flagged).
    """
    config = config or AnalysisConfig()
    if config.path_model not in models:
        raise ValueError(f"analyse_models: no models labelled {config.path_model!r} (given {sorted(models)})")
    if truth is not None and true_derivatives is not None:
        raise ValueError("analyse_models: give truth or true_derivatives, not both")
    lengths = reference_lengths(aircraft)
    touchdown = first_ground_time(processed)
    airborne = processed[processed[rows].astype(bool)] if rows in processed.columns else processed
    path_models = models[config.path_model]
    labels = [config.path_model, *(label for label in models if label != config.path_model)]
    extrapolation: list[tuple[str, str, str]] = []

    @contextlib.contextmanager
    def envelope(label: str, analysis: str) -> Iterator[None]:
        # the EnvelopeWarnings of one analysis of one model kind, kept for the report and summed up below
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            yield
        for w in caught:
            if issubclass(w.category, EnvelopeWarning):
                # an ensemble's members repeat their central model's warning: each place once
                if (label, analysis, str(w.message)) not in extrapolation:
                    extrapolation.append((label, analysis, str(w.message)))
            else:
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)

    # an input held at its flown value nearest zero (k1, hdot) is taken inside every model's
    # envelope: the models were fitted on the training split of these rows
    set_points = config.set_points.conditions(
        airborne, overrides=config.set_point_overrides,
        envelope=common_envelope(m for kind in models.values() for m in kind.values()))
    if true_derivatives is not None:
        truth = set_point_truth(set_points, true_derivatives(set_points.drop(columns=["condition", "sweep"])))
    parts = []
    for label in models:
        with envelope(label, "set points (Table 4)"):
            parts.append(set_point_table({label: models[label]}, set_points, config.set_point_derivatives,
                                         aircraft=lengths, truth=truth))
    table4 = pd.concat(parts, ignore_index=True)
    # the models were trained on the flight's airborne rows: their density is the support
    verdict = identifiability(table4, models, conditions=set_points, training=airborne,
                              config=config.identifiability, aircraft=lengths)
    model_histories = {}
    for label in labels:
        with envelope(label, "derivatives along the path (Figs. 6-7)"):
            model_histories[label] = derivatives_along_path(
                models[label], airborne, config.longitudinal_path + config.lateral_path, aircraft=lengths)
    with envelope(config.path_model, "oscillatory derivatives"):
        oscillatory = oscillatory_derivatives(path_models, airborne, config.oscillatory_path, aircraft=lengths,
                                              config=config.ground_effect.oscillation)
    not_applicable: dict[str, str] = {}
    ground = None
    low = float(airborne["h_b"].min()) if "h_b" in airborne.columns and len(airborne) else math.nan
    if config.ground_effect.h_b is None and not low < config.ground_effect.h_b_max:
        # a flight that never comes near the ground (a climb, a cruise) holds no ground effect
        not_applicable["ground effect (Figs. 8-10)"] = (
            f"the flight's lowest airborne h/b is {low:.3g}, above h_b_max {config.ground_effect.h_b_max:g}: "
            "it never flew in ground effect")
    else:
        with envelope(config.path_model, "ground effect (Figs. 8-10)"):
            ground = ground_effect(path_models, processed, aircraft=lengths, config=config.ground_effect)
    # hysteresis about the beta-sweep set point closest to zero sideslip (its mean is set per loop)
    lateral = set_points[set_points["sweep"] == "beta"]
    base = lateral.iloc[int(np.argmin(np.abs(lateral["beta"].to_numpy())))].drop(["condition", "sweep"])
    with envelope(config.path_model, "hysteresis loops (Fig. 11)"):
        loops = sideslip_loops(path_models, base, aircraft=lengths, config=config.hysteresis)
    loops_summary = loop_table(loops)
    loops_summary.insert(0, "model", config.path_model)
    loops_summary["mean_value"] = [float(np.mean(loop.value)) for loop in loops]
    extrapolated = pd.DataFrame(extrapolation, columns=list(EXTRAPOLATION_COLUMNS))
    for label, rows_of in extrapolated.groupby("model", sort=False):
        warnings.warn(
            f"{label}: {len(rows_of)} evaluation(s) outside the training envelope, where the model "
            f"extrapolates ({'; '.join(f'{n} in {a}' for a, n in rows_of['analysis'].value_counts(sort=False).items())}); "
            "the report lists them", EnvelopeWarning, stacklevel=2)
    return ModelAnalysis(set_points=set_points, table4=table4, identifiability=verdict,
                         histories=model_histories[config.path_model], oscillatory=oscillatory,
                         ground_effect=ground, loops=loops, loop_table=loops_summary, touchdown=touchdown,
                         not_applicable=not_applicable, rows=rows, model_histories=model_histories,
                         extrapolation=extrapolated)
