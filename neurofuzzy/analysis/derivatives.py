"""Stability and control derivatives of exported models (paper, section V and VI.A; Table 4, Figs. 6-7).

A derivative is the change of one aerodynamic coefficient with one model input about a given
(instantaneous, not trimmed) condition, the other inputs held: by central differences
``(C+ - C-) / (2 delta)`` (delta 1 deg by default) or exactly by automatic differentiation.
Derivatives are per radian; rate derivatives are non-dimensional, per ``q cbar/2V``,
``alpha_dot cbar/2V``, ``p b/2V``, ``r b/2V``, ``beta_dot b/2V``, with the row's airspeed ``V``.

A *model* here is anything with ``input_names`` (sequence of processed-table column names),
``envelope`` (dict name -> (min, max), the training range) and ``__call__(x: Tensor (B, k)) ->
Tensor (B,)`` on physical (SI, rad) inputs: an exported :class:`neurofuzzy.LoadedModel`, or a
:class:`neurofuzzy.analysis.ModelEnsemble` of such models, which adds an uncertainty band.
*Conditions* are a DataFrame (or a mapping of equal-length arrays) with one column per model
input, plus ``V`` [m/s] where rate derivatives are asked for.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Literal, Protocol, runtime_checkable

import numpy as np
import pandas as pd
import torch

from neurofuzzy.analysis.ensemble import BandConfig, IdentifiabilityConfig, ModelEnsemble, identifiable
from neurofuzzy.errors import EnvelopeWarning
from neurofuzzy.flight.units import RAD_PER_DEG

__all__ = [
    "AeroModel",
    "DerivativeSpec",
    "DERIVATIVES",
    "DEFAULT_DELTAS",
    "ReferenceLengths",
    "derivative_spec",
    "reference_lengths",
    "evaluate",
    "central_difference",
    "autograd_gradient",
    "derivative",
    "derivatives_along_path",
    "SetPointConfig",
    "set_point_conditions",
    "set_point_table",
    "set_point_truth",
    "excitation",
    "outside_envelope",
    "common_envelope",
    "identifiability",
    "identifiability_verdict",
    "local_slope",
    "local_slope_difference",
    "TABLE4_COLUMNS",
]


#: Columns of the Table-4 long format, in order.
TABLE4_COLUMNS = ("derivative", "condition", "model", "estimate", "lower", "upper", "truth")


@runtime_checkable
class AeroModel(Protocol):
    """What the analysis needs of a model: named physical inputs, a training envelope, a forward map.

    ``__call__(x)`` takes ``x: (B, k)`` in the order of ``input_names`` (SI, rad, rad/s) and
    returns ``(B,)``; it must be differentiable in ``x`` for :func:`autograd_gradient`.
    """

    input_names: Sequence[str]
    envelope: Mapping[str, tuple[float, float]]

    def __call__(self, x: torch.Tensor) -> torch.Tensor: ...


@dataclass(frozen=True)
class DerivativeSpec:
    """One derivative: d(coefficient)/d(input), non-dimensionalised by ``reference``.

    ``reference`` is ``"none"`` (per radian, or per the input's own unit), ``"cbar"`` (per
    ``input * cbar / (2 V)``) or ``"b"`` (per ``input * b / (2 V)``).
    """

    name: str
    coefficient: str
    input: str
    reference: str = "none"

    def __post_init__(self) -> None:
        if self.reference not in _REFERENCES:
            raise ValueError(
                f"DerivativeSpec {self.name!r}: reference {self.reference!r} is not one of "
                f"{sorted(_REFERENCES)}"
            )


_REFERENCES = {"none", "cbar", "b"}


def _specs() -> dict[str, DerivativeSpec]:
    # (coefficient, prefix used in derivative names)
    longitudinal = {"Cx": "Cx", "CN": "CN", "Cm": "Cm"}
    lateral = {"Cy": "CY", "Cl": "Cl", "Cn": "Cn"}
    longitudinal_inputs = {
        "a": ("alpha", "none"), "de": ("de", "none"), "ds": ("ds", "none"), "df": ("df", "none"),
        "q": ("q", "cbar"), "adot": ("alpha_dot", "cbar"), "M": ("mach", "none"),
        "hdot": ("hdot", "none"), "b": ("beta", "none"),
    }
    lateral_inputs = {
        "b": ("beta", "none"), "p": ("p", "b"), "r": ("r", "b"), "bdot": ("beta_dot", "b"),
        "da": ("da", "none"), "dr": ("dr", "none"), "phi": ("phi", "none"), "a": ("alpha", "none"),
    }
    specs = {}
    for groups, inputs in ((longitudinal, longitudinal_inputs), (lateral, lateral_inputs)):
        for coefficient, prefix in groups.items():
            for suffix, (column, reference) in inputs.items():
                name = prefix + suffix
                specs[name] = DerivativeSpec(name, coefficient, column, reference)
    return specs


#: Derivative registry: name -> spec. CNa, Cma, Cmde, Cmq, CYb, Cnb, Cnr, Cndr, Clb, Clp, ...
DERIVATIVES: dict[str, DerivativeSpec] = _specs()

#: Default central-difference step per input (SI): 1 deg for angles, 1 deg/s for rates.
DEFAULT_DELTAS: dict[str, float] = {
    **{name: 1.0 * RAD_PER_DEG for name in ("alpha", "beta", "phi", "de", "da", "dr", "ds", "df",
                                      "p", "q", "r", "alpha_dot", "beta_dot")},
    "mach": 0.01,
    "h": 1.0,
    "h_b": 0.01,
    "hdot": 0.1,
    "k1": 0.005,
    "k2": 0.005,
}


def derivative_spec(name: str | DerivativeSpec) -> DerivativeSpec:
    """The spec of a derivative name (e.g. ``"Cma"``), or ``name`` itself if already a spec."""
    if isinstance(name, DerivativeSpec):
        return name
    if name not in DERIVATIVES:
        raise ValueError(f'Unknown derivative "{name}". Must be one of {sorted(DERIVATIVES)}')
    return DERIVATIVES[name]


@dataclass(frozen=True)
class ReferenceLengths:
    """Wing span ``b`` and mean aerodynamic chord ``cbar`` [m]."""

    b: float
    cbar: float

    def __post_init__(self) -> None:
        for key in ("b", "cbar"):
            value = getattr(self, key)
            if not (isinstance(value, (int, float)) and value > 0):
                raise ValueError(f"ReferenceLengths: {key} must be a positive length in m, got {value!r}")


def reference_lengths(
    aircraft: object | None = None, *, b: float | None = None, cbar: float | None = None
) -> ReferenceLengths:
    """``b`` and ``cbar`` from an ``Aircraft`` (or anything with ``.b`` and ``.cbar``) or explicit numbers.

    Explicit ``b``/``cbar`` override the aircraft's. With neither, raises ``ValueError``.
    """
    if isinstance(aircraft, ReferenceLengths) and b is None and cbar is None:
        return aircraft
    span = b if b is not None else getattr(aircraft, "b", None)
    chord = cbar if cbar is not None else getattr(aircraft, "cbar", None)
    if span is None or chord is None:
        raise ValueError(
            "reference lengths: pass an Aircraft (with .b and .cbar in m) or both b= and cbar=; "
            f"got aircraft={aircraft!r}, b={b!r}, cbar={cbar!r}"
        )
    return ReferenceLengths(float(span), float(chord))


def _columns(conditions: pd.DataFrame | Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Conditions as name -> float64 array ``(B,)``; all columns the same length."""
    if isinstance(conditions, pd.DataFrame):
        columns = {str(c): conditions[c].to_numpy(dtype=np.float64) for c in conditions.columns
                   if pd.api.types.is_numeric_dtype(conditions[c])}
    elif isinstance(conditions, Mapping):
        columns = {str(k): np.atleast_1d(np.asarray(v, dtype=np.float64)) for k, v in conditions.items()}
    else:
        raise TypeError(
            f"conditions must be a pandas DataFrame or a mapping name -> array, got {type(conditions).__name__}"
        )
    lengths = {name: len(values) for name, values in columns.items()}
    if len(set(lengths.values())) > 1:
        raise ValueError(f"conditions: columns have different lengths {lengths}")
    return columns


def _model_dtype(model: AeroModel) -> torch.dtype:
    module = getattr(model, "module", model)
    if isinstance(module, torch.nn.Module):
        for parameter in module.parameters():
            return parameter.dtype
        for buffer in module.buffers():
            if buffer.is_floating_point():
                return buffer.dtype
    return torch.float64


def _input_matrix(model: AeroModel, columns: Mapping[str, np.ndarray], *, what: str) -> torch.Tensor:
    """The model's inputs from the conditions, ``(B, k)`` in ``model.input_names`` order."""
    missing = [name for name in model.input_names if name not in columns]
    if missing:
        raise ValueError(
            f"{what}: conditions lack the model input column(s) {missing}; the model takes "
            f"{list(model.input_names)}, the conditions have {sorted(columns)}"
        )
    x = np.stack([columns[name] for name in model.input_names], axis=1)  # (B, k)
    if not np.all(np.isfinite(x)):
        bad = [name for name in model.input_names if not np.all(np.isfinite(columns[name]))]
        raise ValueError(f"{what}: non-finite values in condition column(s) {bad}")
    return torch.as_tensor(x, dtype=_model_dtype(model))


def evaluate(model: AeroModel, conditions: pd.DataFrame | Mapping[str, np.ndarray]) -> np.ndarray:
    """The model's coefficient at each condition, ``(B,)`` float64."""
    columns = _columns(conditions)
    with torch.no_grad():
        y = model(_input_matrix(model, columns, what="evaluate"))
    return y.detach().to(torch.float64).cpu().numpy().reshape(-1)


def _require_input(model: AeroModel, name: str, *, what: str) -> int:
    names = list(model.input_names)
    if name not in names:
        raise ValueError(f"{what}: the model has no input {name!r} (its inputs are {names})")
    return names.index(name)


def central_difference(
    model: AeroModel,
    conditions: pd.DataFrame | Mapping[str, np.ndarray],
    input_name: str,
    *,
    delta: float | None = None,
) -> np.ndarray:
    """``(C(x + delta e) - C(x - delta e)) / (2 delta)`` per unit of ``input_name``, ``(B,)``.

    ``delta`` defaults to :data:`DEFAULT_DELTAS` (1 deg for angles).
    """
    columns = _columns(conditions)
    j = _require_input(model, input_name, what="central_difference")
    step = _delta(input_name, delta)
    x = _input_matrix(model, columns, what="central_difference")  # (B, k)
    offset = torch.zeros_like(x)
    offset[:, j] = step
    with torch.no_grad():
        # section V: C_X = (C+ - C-) / (2 delta)
        slope = (model(x + offset) - model(x - offset)) / (2.0 * step)
    return slope.detach().to(torch.float64).cpu().numpy().reshape(-1)


def _delta(input_name: str, delta: float | None) -> float:
    if delta is None:
        if input_name not in DEFAULT_DELTAS:
            raise ValueError(
                f"no default perturbation for input {input_name!r}; pass delta= (defaults exist "
                f"for {sorted(DEFAULT_DELTAS)})"
            )
        return DEFAULT_DELTAS[input_name]
    if not (isinstance(delta, (int, float)) and delta > 0 and math.isfinite(delta)):
        raise ValueError(f"delta for input {input_name!r} must be a positive number, got {delta!r}")
    return float(delta)


def autograd_gradient(model: AeroModel, conditions: pd.DataFrame | Mapping[str, np.ndarray]) -> pd.DataFrame:
    """Exact gradient of the model output by automatic differentiation, per unit of each input.

    Returns a DataFrame ``(B, k)`` with one column per model input.
    """
    columns = _columns(conditions)
    x = _input_matrix(model, columns, what="autograd_gradient").requires_grad_(True)  # (B, k)
    y = model(x)  # (B,)
    # rows are independent, so d(sum y)/dx row b = dy_b/dx_b
    (gradient,) = torch.autograd.grad(y.sum(), x)
    return pd.DataFrame(gradient.detach().to(torch.float64).cpu().numpy(), columns=list(model.input_names))


def _single_derivative(
    model: AeroModel,
    columns: Mapping[str, np.ndarray],
    spec: DerivativeSpec,
    *,
    method: str,
    delta: float | None,
    lengths: ReferenceLengths | None,
) -> np.ndarray:
    """``(B,)`` derivative of one model, non-dimensionalised per ``spec.reference``."""
    if method == "central":
        slope = central_difference(model, columns, spec.input, delta=delta)
    elif method == "autograd":
        _require_input(model, spec.input, what=f"derivative {spec.name}")
        slope = autograd_gradient(model, columns)[spec.input].to_numpy()
    else:
        raise ValueError(f'Invalid method "{method}". Must be one of ["central", "autograd"]')
    if spec.reference == "none":
        return slope
    if lengths is None:
        raise ValueError(
            f"derivative {spec.name} is per {spec.input} {spec.reference}/2V: pass aircraft= or b= and cbar="
        )
    if "V" not in columns:
        raise ValueError(f"derivative {spec.name}: conditions need the airspeed column 'V' [m/s]")
    length = lengths.cbar if spec.reference == "cbar" else lengths.b
    # dC/d(x l / 2V) = dC/dx * 2V / l
    return slope * 2.0 * columns["V"] / length


def derivative(
    model: AeroModel | ModelEnsemble,
    conditions: pd.DataFrame | Mapping[str, np.ndarray],
    name: str | DerivativeSpec,
    *,
    method: str = "central",
    delta: float | None = None,
    aircraft: object | None = None,
    b: float | None = None,
    cbar: float | None = None,
    band: BandConfig | None = None,
) -> pd.DataFrame:
    """One derivative at each condition: DataFrame ``(B, 3)`` with ``estimate``, ``lower``, ``upper``.

    For a :class:`ModelEnsemble` the band is ``band`` (default 5-95 %) over its members, widened
    to contain the estimate, the central model's value; for a single model ``lower``/``upper`` are NaN
    (no ensemble, no band). ``method`` is ``"central"`` or ``"autograd"``.
    """
    spec = derivative_spec(name)
    columns = _columns(conditions)
    lengths = _lengths_if_given(aircraft, b, cbar)
    if isinstance(model, ModelEnsemble):
        estimate = _single_derivative(model.central, columns, spec, method=method, delta=delta, lengths=lengths)
        samples = np.stack(
            [_single_derivative(m, columns, spec, method=method, delta=delta, lengths=lengths)
             for m in model.members]
        )  # (M, B)
        lower, upper = (band or model.band).interval(samples, centre=estimate)
    else:
        estimate = _single_derivative(model, columns, spec, method=method, delta=delta, lengths=lengths)
        lower = upper = np.full_like(estimate, np.nan)
    return pd.DataFrame({"estimate": estimate, "lower": lower, "upper": upper})


def _lengths_if_given(aircraft: object | None, b: float | None, cbar: float | None) -> ReferenceLengths | None:
    if aircraft is None and b is None and cbar is None:
        return None
    return reference_lengths(aircraft, b=b, cbar=cbar)


def _model_for(models: Mapping[str, AeroModel | ModelEnsemble], spec: DerivativeSpec, *, what: str):
    if spec.coefficient not in models:
        raise ValueError(
            f"{what}: derivative {spec.name} needs a model of {spec.coefficient!r}; models given "
            f"for {sorted(models)}"
        )
    return models[spec.coefficient]


def derivatives_along_path(
    models: Mapping[str, AeroModel | ModelEnsemble],
    conditions: pd.DataFrame,
    names: Sequence[str | DerivativeSpec] = ("CNa", "Cma", "Cmde", "CYb", "Cnb", "Cnr", "Cndr"),
    *,
    method: str = "central",
    deltas: Mapping[str, float] | None = None,
    aircraft: object | None = None,
    b: float | None = None,
    cbar: float | None = None,
    band: BandConfig | None = None,
) -> pd.DataFrame:
    """Time histories of derivatives about the instantaneous flight condition (Figs. 6-7).

    ``models`` maps coefficient (``"CN"``, ``"Cm"``, ``"Cy"``, ``"Cn"``, ...) to a model or an
    ensemble; ``conditions`` is the processed table (one row per instant). Returns a DataFrame
    ``(B, ...)``: ``t`` (where the conditions have it), then per derivative ``NAME`` and, for
    ensembles, ``NAME_lower`` and ``NAME_upper``.
    """
    if not isinstance(conditions, pd.DataFrame):
        raise TypeError(f"conditions must be a DataFrame (the processed table), got {type(conditions).__name__}")
    out = {}
    if "t" in conditions.columns:
        out["t"] = conditions["t"].to_numpy(dtype=np.float64)
    for item in names:
        spec = derivative_spec(item)
        model = _model_for(models, spec, what="derivatives_along_path")
        result = derivative(
            model, conditions, spec, method=method, delta=(deltas or {}).get(spec.input),
            aircraft=aircraft, b=b, cbar=cbar, band=band,
        )
        out[spec.name] = result["estimate"].to_numpy()
        if isinstance(model, ModelEnsemble):
            out[f"{spec.name}_lower"] = result["lower"].to_numpy()
            out[f"{spec.name}_upper"] = result["upper"].to_numpy()
    return pd.DataFrame(out, index=conditions.index)


#: Inputs set to zero at a set point (the paper's "dynamic parameters", Table 4).
DYNAMIC_INPUTS = ("alpha_dot", "beta_dot", "q", "k1", "k2", "p", "r", "hdot")
#: Inputs held at their flight average at a set point.
CONTROL_INPUTS = ("de", "da", "dr", "ds", "df")
_MEAN_INPUTS = ("mach", "V", "h", "h_b")


@dataclass(frozen=True)
class SetPointConfig:
    """The angles of the Table-4 set points (``analysis.set_points`` of a pipeline config).

    ``grid="flown"`` (the default): alpha and beta at the ``quantiles`` of the rows the models were
    trained on (the flight's model rows), rounded to ``resolution_deg`` (a value repeated by the
    rounding once): the conditions the aircraft flew. A natural approach flies alpha 2-6 deg and
    beta within a few degrees of zero, so the paper's set points at alpha 0 and 10 deg and beta -5
    and -10 deg lie outside its data and could only be the models' extrapolation. ``grid="paper"``:
    alpha at ``alpha_deg`` and beta at ``beta_deg`` (the paper's Table 4: 0/5/10 and 0/-5/-10 deg),
    whether flown or not, for a comparison with the paper or across flights at the same conditions.
    """

    grid: Literal["flown", "paper"] = "flown"
    alpha_deg: tuple[float, ...] = (0.0, 5.0, 10.0)
    beta_deg: tuple[float, ...] = (0.0, -5.0, -10.0)
    quantiles: tuple[float, ...] = (0.1, 0.5, 0.9)
    resolution_deg: float = 0.1

    def __post_init__(self) -> None:
        if not self.quantiles or not all(0.0 <= q <= 1.0 for q in self.quantiles):
            raise ValueError(f"SetPointConfig: quantiles must be one or more numbers in [0, 1], got {self.quantiles!r}")
        if not (math.isfinite(self.resolution_deg) and self.resolution_deg > 0):
            raise ValueError(f"SetPointConfig: resolution_deg must be a positive number of degrees, "
                             f"got {self.resolution_deg!r}")
        for key in ("alpha_deg", "beta_deg"):
            if not all(math.isfinite(v) and abs(v) < 90.0 for v in getattr(self, key)):
                raise ValueError(f"SetPointConfig: {key} must be angles in deg within +-90, got {getattr(self, key)!r}")

    def angles(self, flight: pd.DataFrame) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """``(alpha_deg, beta_deg)`` of the set points of ``flight`` (the rows the models were
        trained on; ``alpha``/``beta`` columns in rad) under this grid."""
        if self.grid == "paper":
            return self.alpha_deg, self.beta_deg
        return tuple(self._flown(flight, name) for name in ("alpha", "beta"))

    def conditions(self, flight: pd.DataFrame, *, overrides: Mapping[str, float] | None = None,
                   envelope: Mapping[str, tuple[float, float]] | None = None) -> pd.DataFrame:
        """:func:`set_point_conditions` of ``flight`` (the rows the models were trained on) at this
        grid's :meth:`angles`."""
        alpha_deg, beta_deg = self.angles(flight)
        return set_point_conditions(flight, alpha_deg=alpha_deg, beta_deg=beta_deg, overrides=overrides,
                                    envelope=envelope)

    def _flown(self, flight: pd.DataFrame, name: str) -> tuple[float, ...]:
        if name not in flight.columns:
            raise ValueError(f"SetPointConfig: the flight table has no {name!r} column for the flown set points")
        values = flight[name].to_numpy(dtype=float)
        if len(values) == 0 or not np.isfinite(values).all():
            raise ValueError(f"SetPointConfig: the flown set points need finite {name!r} rows, "
                             f"got {len(values)} rows, {int((~np.isfinite(values)).sum())} not finite")
        flown = np.quantile(values / RAD_PER_DEG, self.quantiles)
        rounded = np.round(flown / self.resolution_deg) * self.resolution_deg
        return tuple(dict.fromkeys(round(float(v), 6) + 0.0 for v in rounded))


def set_point_conditions(
    flight: pd.DataFrame,
    *,
    alpha_deg: Sequence[float] = (0.0, 5.0, 10.0),
    beta_deg: Sequence[float] = (0.0, -5.0, -10.0),
    overrides: Mapping[str, float] | None = None,
    envelope: Mapping[str, tuple[float, float]] | None = None,
) -> pd.DataFrame:
    """Set-point conditions in the form of Table 4, from the flight's processed table.

    Rows: one per ``alpha_deg`` value (``sweep == "alpha"``) and one per ``beta_deg`` value
    (``sweep == "beta"``, alpha at its flight mean); :meth:`SetPointConfig.angles` gives the angles
    of a grid. In every row the dynamic inputs (:data:`DYNAMIC_INPUTS`) and ``phi``, and ``beta`` on the
    alpha sweep, are zero, as in the paper, where zero lies inside their range over the flight;
    where it does not (an approach never has ``hdot = 0``, a harmonic fit rarely gives ``k1 = 0``, a
    crabbed flight may never fly zero sideslip) they take the flown value nearest to zero, so that a
    set point does not extrapolate the model in an input it is not about. Controls
    (:data:`CONTROL_INPUTS`), ``mach``, ``V``, ``h``, ``h_b`` are at their flight means (over the
    ``airborne`` rows where the table has that column). ``envelope`` (name -> (min, max), optional:
    the models' common training envelope) narrows the range in which the value nearest to zero is
    taken, so that it lies inside every model's envelope where the models were fitted on part of the
    rows (a validation split). ``overrides`` (name -> SI value) replace any of these in every row,
    e.g. ``{"da": 0.0, "dr": 0.0}`` as in the paper. Only columns present in ``flight`` appear.
    Returns a DataFrame with ``condition`` (label, e.g. ``"alpha=5 deg"``), ``sweep`` and the input
    columns.
    """
    if not isinstance(flight, pd.DataFrame):
        raise TypeError(f"flight must be a DataFrame (the processed table), got {type(flight).__name__}")
    for needed in ("alpha", "beta"):
        if needed not in flight.columns:
            raise ValueError(f"set_point_conditions: the flight table has no {needed!r} column")
    rows = flight
    if "airborne" in flight.columns:
        rows = flight[flight["airborne"].astype(bool)]
        if rows.empty:
            raise ValueError("set_point_conditions: the flight table has no airborne rows")
    base: dict[str, float] = {}
    for name in DYNAMIC_INPUTS + ("phi", "beta"):
        if name in flight.columns:
            # zero, or the flown value nearest to it (inside the models' envelope where given)
            low, high = float(rows[name].min()), float(rows[name].max())
            if envelope is not None and name in envelope:
                low, high = max(low, envelope[name][0]), min(high, envelope[name][1])
            base[name] = float(np.clip(0.0, low, high))
    for name in CONTROL_INPUTS + _MEAN_INPUTS:
        if name in flight.columns:
            base[name] = float(rows[name].mean())
    mean_alpha = float(rows["alpha"].mean())
    for key, value in (overrides or {}).items():
        if key not in flight.columns:
            raise ValueError(f"set_point_conditions: override {key!r} is not a column of the flight table")
        base[key] = float(value)
    records = []
    for value in alpha_deg:
        records.append({"condition": f"alpha={value:g} deg", "sweep": "alpha", **base,
                        "alpha": value * RAD_PER_DEG, "beta": base["beta"]})
    for value in beta_deg:
        records.append({"condition": f"beta={value:g} deg", "sweep": "beta", **base,
                        "alpha": base.get("alpha", mean_alpha), "beta": value * RAD_PER_DEG})
    return pd.DataFrame.from_records(records)


#: Coefficients whose derivatives are evaluated on the alpha sweep; the others use the beta sweep.
LONGITUDINAL = ("Cx", "CN", "Cm")


def set_point_table(
    models: Mapping[str, Mapping[str, AeroModel | ModelEnsemble]],
    conditions: pd.DataFrame,
    names: Sequence[str | DerivativeSpec] = ("CNa", "Cma", "Cmde", "CYb", "Cnb", "Cndr", "Cnr", "Clb", "Clp"),
    *,
    method: str = "central",
    deltas: Mapping[str, float] | None = None,
    aircraft: object | None = None,
    b: float | None = None,
    cbar: float | None = None,
    band: BandConfig | None = None,
    truth: pd.DataFrame | None = None,
) -> pd.DataFrame:
    """Table 4: set-point derivatives of several model kinds side by side, long format.

    ``models`` maps a model label (``"FLM"``, ``"FFNN"``) to coefficient -> model or ensemble;
    ``conditions`` come from :func:`set_point_conditions`. Derivatives of ``Cx``, ``CN``, ``Cm``
    are evaluated on the alpha sweep, the others on the beta sweep. ``truth`` (optional) has
    columns ``derivative``, ``condition``, ``truth``. Returns a DataFrame with
    :data:`TABLE4_COLUMNS`; ``lower``/``upper`` are NaN for models given without an ensemble,
    ``truth`` is NaN where no truth was given.
    """
    for needed in ("condition", "sweep"):
        if needed not in conditions.columns:
            raise ValueError(
                f"set_point_table: conditions lack the column {needed!r}; build them with set_point_conditions"
            )
    records = []
    warned: set[tuple[str, str, str]] = set()
    for label, by_coefficient in models.items():
        for item in names:
            spec = derivative_spec(item)
            model = _model_for(by_coefficient, spec, what=f"set_point_table ({label})")
            sweep = "alpha" if spec.coefficient in LONGITUDINAL else "beta"
            rows = conditions[conditions["sweep"] == sweep]
            if rows.empty:
                raise ValueError(f"set_point_table: no {sweep}-sweep rows in the conditions for {spec.name}")
            if (label, spec.coefficient, sweep) not in warned:
                warned.add((label, spec.coefficient, sweep))
                _warn_outside(model, _columns(rows.drop(columns=["condition", "sweep"])),
                              f"set_point_table ({label} {spec.coefficient}, {sweep} sweep)")
            result = derivative(
                model, rows.drop(columns=["condition", "sweep"]), spec, method=method,
                delta=(deltas or {}).get(spec.input), aircraft=aircraft, b=b, cbar=cbar, band=band,
            )
            for condition, (_, values) in zip(rows["condition"], result.iterrows()):
                records.append({"derivative": spec.name, "condition": condition, "model": label,
                                "estimate": values["estimate"], "lower": values["lower"],
                                "upper": values["upper"]})
    table = pd.DataFrame.from_records(records, columns=TABLE4_COLUMNS[:-1])
    if truth is None:
        table["truth"] = np.nan
        return table
    missing = {"derivative", "condition", "truth"} - set(truth.columns)
    if missing:
        raise ValueError(f"set_point_table: truth lacks the column(s) {sorted(missing)}")
    duplicated = truth.duplicated(["derivative", "condition"])
    if duplicated.any():
        raise ValueError(
            "set_point_table: truth has several rows for "
            f"{truth.loc[duplicated, ['derivative', 'condition']].to_records(index=False).tolist()}"
        )
    return table.merge(truth[["derivative", "condition", "truth"]], on=["derivative", "condition"], how="left")


def set_point_truth(conditions: pd.DataFrame, true: pd.DataFrame) -> pd.DataFrame:
    """True derivatives at the set points in the long form :func:`set_point_table` takes.

    ``conditions`` from :func:`set_point_conditions`; ``true`` has one row per condition row (same
    order, e.g. from :func:`neurofuzzy.simulation.true_derivatives` on those conditions) and one column
    per derivative name of :data:`DERIVATIVES`. Each derivative is kept on the sweep where
    :func:`set_point_table` evaluates it (alpha sweep for Cx, CN, Cm). Returns a DataFrame with
    ``derivative``, ``condition``, ``truth``.
    """
    if len(true) != len(conditions):
        raise ValueError(f"set_point_truth: {len(true)} truth rows for {len(conditions)} set-point conditions")
    records = []
    for name in (c for c in true.columns if c in DERIVATIVES):
        sweep = "alpha" if DERIVATIVES[name].coefficient in LONGITUDINAL else "beta"
        for condition, row_sweep, value in zip(conditions["condition"], conditions["sweep"], true[name]):
            if row_sweep == sweep:
                records.append({"derivative": name, "condition": condition, "truth": float(value)})
    return pd.DataFrame.from_records(records, columns=["derivative", "condition", "truth"])


def outside_envelope(
    model: AeroModel | ModelEnsemble, conditions: pd.DataFrame | Mapping[str, np.ndarray]
) -> list[list[str]]:
    """Per condition, the model inputs whose value lies outside the model's training envelope.

    Returns a list ``(B,)`` of lists of input names (empty where the condition is inside).
    """
    columns = _columns(conditions)
    _input_matrix(model, columns, what="outside_envelope")
    n_rows = len(next(iter(columns.values()))) if columns else 0
    out: list[list[str]] = [[] for _ in range(n_rows)]
    for name in model.input_names:
        if name in model.envelope:
            low, high = model.envelope[name]
            for i in np.flatnonzero((columns[name] < low) | (columns[name] > high)):
                out[i].append(name)
    return out


def common_envelope(models: Iterable[AeroModel | ModelEnsemble]) -> dict[str, tuple[float, float]]:
    """The intersection of the models' training envelopes, per input (an input some models lack
    takes the range of those that have it). An empty intersection (models fitted on disjoint
    ranges) is a ``ValueError`` naming the input."""
    common: dict[str, tuple[float, float]] = {}
    for model in models:
        for name, (low, high) in model.envelope.items():
            lo, hi = common.get(name, (-math.inf, math.inf))
            common[name] = (max(lo, float(low)), min(hi, float(high)))
    empty = sorted(name for name, (low, high) in common.items() if low > high)
    if empty:
        raise ValueError(f"common_envelope: the models' training envelopes do not overlap in {empty}")
    return common


def _warn_outside(model: AeroModel | ModelEnsemble, columns: Mapping[str, np.ndarray], what: str) -> None:
    names = sorted({name for row in outside_envelope(model, columns) for name in row})
    if names:
        warnings.warn(
            f"{what}: conditions outside the model's training envelope in {names}; the model extrapolates there",
            EnvelopeWarning,
            stacklevel=3,
        )


def excitation(model: AeroModel | ModelEnsemble, input_name: str, *, delta: float | None = None) -> float:
    """How well the training data excited an input: its envelope range over the perturbation step.

    ``(max - min) / delta`` from ``model.envelope[input_name]`` (the training rows' range).
    """
    if input_name not in model.envelope:
        raise ValueError(
            f"excitation: the model's envelope has no input {input_name!r} (it has {sorted(model.envelope)})"
        )
    low, high = model.envelope[input_name]
    return float(high - low) / _delta(input_name, delta)


def _support(
    training: pd.DataFrame, point: Mapping[str, float], names: tuple[str, ...],
    deltas: Mapping[str, float] | None, config: IdentifiabilityConfig,
) -> float:
    """Training rows within ``config.support_steps`` perturbation steps of ``point`` in each of ``names``."""
    near = np.ones(len(training), dtype=bool)
    for name in dict.fromkeys(names):
        if name not in training.columns:
            raise ValueError(f"identifiability: the training rows have no column {name!r}")
        step = _delta(name, (deltas or {}).get(name))
        near &= np.abs(training[name].to_numpy(dtype=np.float64) - point[name]) <= config.support_steps * step
    return float(near.sum())


def _near_in_sweep(training: pd.DataFrame, point: Mapping[str, float], columns: Sequence[str], sweep: str,
                   steps: float, deltas: Mapping[str, float] | None) -> np.ndarray:
    """``columns`` of the training rows within ``steps`` perturbation steps of ``point`` in the
    swept angle, ``(n, len(columns))``."""
    missing = [name for name in columns if name not in training.columns]
    if missing:
        raise ValueError(f"identifiability: the training rows have no column(s) {missing}")
    step = _delta(sweep, (deltas or {}).get(sweep))
    near = np.abs(training[sweep].to_numpy(dtype=np.float64) - point[sweep]) <= steps * step
    return training.loc[near, list(columns)].to_numpy(dtype=np.float64)


def _variance_inflation(
    training: pd.DataFrame, point: Mapping[str, float], input_names: Sequence[str], perturbed: str, sweep: str,
    deltas: Mapping[str, float] | None, config: IdentifiabilityConfig,
) -> float:
    """Variance inflation of ``perturbed`` among the model's other inputs in the training rows near
    the condition (within ``config.support_steps`` perturbation steps in the swept angle):

        VIF = 1 / (1 - R^2),  R^2 of the least-squares fit x_j ~ 1 + x_others over those rows

    (inf where the others reproduce it, or the rows are too few to tell: no more than the
    regressors). Inputs constant over the rows are left out (the intercept holds them)."""
    local = _near_in_sweep(training, point, input_names, sweep, config.support_steps, deltas)  # (n, k)
    if len(local) <= local.shape[1]:
        return math.inf
    j = list(input_names).index(perturbed)
    x = local[:, j] - local[:, j].mean()  # (n,)
    others = np.delete(local, j, axis=1)
    others = others[:, others.std(axis=0) > 0]  # (n, k')
    z = np.column_stack([np.ones(len(local)), others - others.mean(axis=0)])  # (n, 1 + k')
    if not np.any(x):
        return math.inf
    residual = x - z @ np.linalg.lstsq(z, x, rcond=None)[0]
    # VIF = var(x) / var(residual) = 1 / (1 - R^2)
    return float(x @ x / (residual @ residual)) if np.any(residual) else math.inf


def local_slope(
    training: pd.DataFrame, point: Mapping[str, float], input_names: Sequence[str], name: str | DerivativeSpec,
    sweep: str, *, steps: float = 1.0, deltas: Mapping[str, float] | None = None,
    lengths: ReferenceLengths | None = None,
) -> float:
    """The derivative ``name`` from the training rows alone, near the condition ``point``: the
    least-squares fit of the coefficient on the model's inputs over the rows within ``steps``
    perturbation steps of the condition in the swept angle,

        C = c_0 + sum_j c_j (x_j - mean x_j),   derivative = c_input (times 2 V / l for a rate
        derivative, V the condition's airspeed, l = cbar or b: per q cbar/2V, p b/2V ...),

    the model's inputs constant over those rows left out (the intercept holds them). ``NaN`` where
    the rows are no more than the regressors or the derivative's input does not vary over them.
    With one step (the default: the span of the central difference of :func:`derivative`) it
    asks whether the data near the condition show the slope the model gives there, or the model
    carries it in from rows farther off (a linear cell across a curvature)."""
    spec = derivative_spec(name)
    names = list(input_names)
    if spec.input not in names:
        raise ValueError(f"local_slope: derivative {spec.name} is about {spec.input!r}, not an input of {names}")
    rows = _near_in_sweep(training, point, names + [spec.coefficient], sweep, steps, deltas)  # (n, k + 1)
    x, y = rows[:, :-1], rows[:, -1]
    j = names.index(spec.input)
    varying = (x.std(axis=0) > 0) if len(y) else np.zeros(len(names), dtype=bool)  # (k,)
    if not varying[j] or len(y) <= 1 + int(varying.sum()):
        return math.nan
    x = x[:, varying]
    design = np.column_stack([np.ones(len(y)), x - x.mean(axis=0)])  # (n, 1 + k')
    slope = float(np.linalg.lstsq(design, y, rcond=None)[0][1 + int(varying[:j].sum())])
    if spec.reference == "none":
        return slope
    if lengths is None:
        raise ValueError(f"local_slope: derivative {spec.name} is per {spec.input} {spec.reference}/2V: "
                         "pass lengths= (b and cbar)")
    if "V" not in point:
        raise ValueError(f"local_slope: derivative {spec.name}: the condition needs the airspeed 'V' [m/s]")
    return slope * 2.0 * float(point["V"]) / (lengths.cbar if spec.reference == "cbar" else lengths.b)


def local_slope_difference(estimate: np.ndarray, local: np.ndarray) -> np.ndarray:
    """``|estimate - local| / |estimate|`` per row ``(B,)``; inf where the local fit could not
    be taken (``NaN``: too few rows near the condition to confirm the model's slope)."""
    estimate, local = np.asarray(estimate, dtype=np.float64), np.asarray(local, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(np.isnan(local), math.inf, np.abs(estimate - local) / np.abs(estimate))


def identifiability(
    table: pd.DataFrame,
    models: Mapping[str, Mapping[str, AeroModel | ModelEnsemble]],
    *,
    conditions: pd.DataFrame | None = None,
    training: pd.DataFrame | None = None,
    deltas: Mapping[str, float] | None = None,
    config: IdentifiabilityConfig | None = None,
    aircraft: object | None = None,
    b: float | None = None,
    cbar: float | None = None,
) -> pd.DataFrame:
    """The identifiability verdict for each row of a Table-4 frame (see :mod:`.ensemble`).

    ``table`` has :data:`TABLE4_COLUMNS` (from :func:`set_point_table`), ``models`` the same
    label -> coefficient -> model mapping, ``conditions`` (optional) the set points of
    :func:`set_point_conditions`: then rows whose condition lies outside the model's training
    envelope are ``"extrapolated"``; ``training`` (optional, with ``conditions``) the training rows:
    then ``support`` counts those near the condition (within ``config.support_steps`` steps in the
    perturbed input and in the swept angle) and too few make ``"sparse data"``. Where the table has
    several model labels for a derivative and condition (FLM and FFNN), their relative spread
    ``disagreement`` = (max - min) / mean |estimate| above ``config.max_model_disagreement`` makes
    ``"models disagree"`` (:mod:`.ensemble`). With ``training`` the rows also give each set point's
    :func:`local_slope` (the training rows' coefficient column needed; ``aircraft`` or ``b`` and
    ``cbar`` for the rate derivatives), and a model slope more than
    ``config.max_local_slope_difference`` from it makes ``"local fit disagrees"``. Returns
    ``table`` with ``excitation`` (input range over the step), ``relative_width`` ((upper - lower)
    / |estimate|), ``outside`` (the inputs outside the envelope, ``;``-separated, empty if none or
    no conditions given), ``support``, ``variance_inflation``, ``local_slope`` and
    ``local_slope_difference`` (NaN without ``training``), ``disagreement`` (NaN with one label),
    ``identifiable`` (bool), ``reason``.
    """
    config = config or IdentifiabilityConfig()
    if training is not None and conditions is None:
        raise ValueError("identifiability: training rows need the set-point conditions (conditions=)")
    missing = set(TABLE4_COLUMNS[:-1]) - set(table.columns)
    if missing:
        raise ValueError(f"identifiability: the table lacks the column(s) {sorted(missing)}")
    by_label = {}
    if conditions is not None:
        if "condition" not in conditions.columns:
            raise ValueError("identifiability: conditions lack the column 'condition'; use set_point_conditions")
        by_label = {label: row for label, (_, row) in zip(conditions["condition"], conditions.iterrows())}
    lengths = _lengths_if_given(aircraft, b, cbar)
    ratios, outside, support, inflation, slopes = [], [], [], [], []
    for _, row in table.iterrows():
        if row["model"] not in models:
            raise ValueError(f"identifiability: no models for label {row['model']!r} (given {sorted(models)})")
        spec = derivative_spec(row["derivative"])
        model = _model_for(models[row["model"]], spec, what="identifiability")
        ratios.append(excitation(model, spec.input, delta=(deltas or {}).get(spec.input)))
        if conditions is None:
            outside.append("")
        elif row["condition"] not in by_label:
            raise ValueError(f"identifiability: condition {row['condition']!r} is not among the conditions given")
        else:
            point = by_label[row["condition"]].drop(["condition", "sweep"]).to_dict()
            outside.append(";".join(outside_envelope(model, {k: [v] for k, v in point.items()})[0]))
        if training is None:
            support.append(np.nan)
            inflation.append(np.nan)
            slopes.append(np.nan)
        else:
            sweep = by_label[row["condition"]]["sweep"]
            support.append(_support(training, point, (spec.input, sweep), deltas, config))
            inflation.append(_variance_inflation(training, point, model.input_names, spec.input, sweep, deltas, config))
            slopes.append(local_slope(training, point, model.input_names, spec, sweep, steps=config.local_slope_steps,
                                      deltas=deltas, lengths=lengths))
    out = table.copy()
    out["excitation"] = np.asarray(ratios, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        out["relative_width"] = (out["upper"] - out["lower"]) / out["estimate"].abs()
    out["outside"] = outside
    out["support"] = np.asarray(support, dtype=np.float64)
    out["variance_inflation"] = np.asarray(inflation, dtype=np.float64)
    out["local_slope"] = np.asarray(slopes, dtype=np.float64)
    out["local_slope_difference"] = (np.nan if training is None
                                     else local_slope_difference(out["estimate"], out["local_slope"]))
    # spread of the model kinds' estimates at the same derivative and condition
    estimates = out.groupby(["derivative", "condition"])["estimate"]
    spread = estimates.transform("max") - estimates.transform("min")
    scale = out["estimate"].abs().groupby([out["derivative"], out["condition"]]).transform("mean")
    with np.errstate(divide="ignore", invalid="ignore"):
        out["disagreement"] = np.where(estimates.transform("size") > 1, spread / scale, np.nan)
    return identifiability_verdict(out, config)


def identifiability_verdict(table: pd.DataFrame, config: IdentifiabilityConfig | None = None) -> pd.DataFrame:
    """The verdict of :func:`~neurofuzzy.analysis.ensemble.identifiable` on the columns of an
    identifiability table (:func:`identifiability`'s, or one read back from its CSV), under
    ``config``: ``table`` with ``identifiable`` and ``reason`` (re)set. ``support``,
    ``variance_inflation``, ``reconstruction_change`` and ``local_slope_difference`` enter where the
    table has them (NaN: not checked, as without training rows)."""
    missing = {"estimate", "lower", "upper", "excitation", "outside", "disagreement"} - set(table.columns)
    if missing:
        raise ValueError(f"identifiability_verdict: the table lacks the column(s) {sorted(missing)}")
    out = table.copy()

    def column(name: str, fill: float) -> np.ndarray | None:
        if name not in out.columns:
            return None
        values = out[name].to_numpy(dtype=np.float64)
        return np.where(np.isnan(values), fill, values)

    outside = out["outside"].fillna("").astype(str).str.len().to_numpy() > 0
    flag, reason = identifiable(out["estimate"], out["lower"], out["upper"], out["excitation"], config,
                                extrapolated=outside, support=column("support", math.inf),
                                disagreement=out["disagreement"].to_numpy(dtype=np.float64),
                                variance_inflation=column("variance_inflation", 0.0),
                                reconstruction_change=column("reconstruction_change", 0.0),
                                local_slope_difference=column("local_slope_difference", 0.0))
    out["identifiable"] = flag
    out["reason"] = reason
    return out
