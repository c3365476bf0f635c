"""Static and dynamic ground effect, with and without sideslip (paper, section VI.B; Figs. 8-10).

At a fixed angle of attack (3 deg) the normal-force and pitching-moment models are evaluated
against the relative height ``h/b`` for four cases:

- ``static``: sink rate ``hdot = 0``, no sideslip;
- ``dynamic``: ``hdot`` as flown at that height, no sideslip;
- ``static, sideslip`` and ``dynamic, sideslip``: the same with ``beta`` as flown at that height.

"As flown at that height" is a local straight-line fit, against ``h/b``, to the flight's airborne
rows within ``+-smoothing_h_b`` of the height (turbulence makes the raw values jagged; a straight
line keeps a linear trend exact), or linear interpolation where fewer than 3 rows lie there. At each
height the airspeed ``V`` and ``mach`` are also as flown there; the controls are at their flight
means, ``phi`` and the other dynamic inputs are zero. Outputs per height and case: ``CN``,
``Cm``, ``(CNa)osc``, ``(Cma)osc`` (small-amplitude oscillation, Eqs. 8-9) and ``Cmde``
(central difference). A model with input ``h`` gets ``h = (h/b) b``, one with ``h_b`` gets ``h/b``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from neurofuzzy.analysis.derivatives import (
    CONTROL_INPUTS,
    DYNAMIC_INPUTS,
    AeroModel,
    central_difference,
    evaluate,
    reference_lengths,
)
from neurofuzzy.analysis.ensemble import ModelEnsemble
from neurofuzzy.analysis.oscillation import OscillationConfig, pitch_oscillation
from neurofuzzy.flight.units import RAD_PER_DEG

__all__ = ["GroundEffectConfig", "GROUND_EFFECT_CASES", "ground_effect_conditions", "ground_effect"]


#: The four cases: label -> (dynamic sink rate, sideslip as flown).
GROUND_EFFECT_CASES: dict[str, tuple[bool, bool]] = {
    "static": (False, False),
    "dynamic": (True, False),
    "static, sideslip": (False, True),
    "dynamic, sideslip": (True, True),
}


@dataclass(frozen=True)
class GroundEffectConfig:
    """``alpha_deg``: the fixed angle of attack; ``h_b``: the heights (default ``n_points`` from the
    flight's lowest airborne ``h/b`` up to ``min(highest, h_b_max)``); ``smoothing_h_b``: half-width
    in ``h/b`` of the local fit of the flown values (0: plain interpolation); ``oscillation``:
    settings of the oscillatory derivatives."""

    alpha_deg: float = 3.0
    h_b: Sequence[float] | None = None
    n_points: int = 25
    h_b_max: float = 1.0
    smoothing_h_b: float = 0.1
    oscillation: OscillationConfig = field(default_factory=OscillationConfig)

    def __post_init__(self) -> None:
        if isinstance(self.n_points, bool) or not isinstance(self.n_points, int) or self.n_points < 2:
            raise ValueError(f"GroundEffectConfig: n_points must be an integer >= 2, got {self.n_points!r}")
        if not self.h_b_max > 0:
            raise ValueError(f"GroundEffectConfig: h_b_max must be positive, got {self.h_b_max!r}")
        if not self.smoothing_h_b >= 0:
            raise ValueError(f"GroundEffectConfig: smoothing_h_b must be >= 0, got {self.smoothing_h_b!r}")
        if self.h_b is not None and (len(self.h_b) < 1 or min(self.h_b) < 0):
            raise ValueError(f"GroundEffectConfig: h_b must be non-negative heights, got {self.h_b!r}")


def _airborne_by_height(flight: pd.DataFrame, b: float) -> pd.DataFrame:
    rows = flight
    if "airborne" in flight.columns:
        rows = flight[flight["airborne"].astype(bool)]
    if "h_b" in rows.columns:
        h_b = rows["h_b"].to_numpy(dtype=np.float64)
    elif "h" in rows.columns:
        h_b = rows["h"].to_numpy(dtype=np.float64) / b
    else:
        raise ValueError("ground_effect: the flight table has neither 'h_b' nor 'h' (height of the CG AGL)")
    for needed in ("V", "hdot", "beta"):
        if needed not in rows.columns:
            raise ValueError(f"ground_effect: the flight table has no {needed!r} column")
    if len(rows) < 2:
        raise ValueError(f"ground_effect: need at least 2 airborne rows in the flight table, got {len(rows)}")
    order = np.argsort(h_b, kind="stable")
    return rows.iloc[order].assign(h_b=h_b[order])


def _local_line(heights: np.ndarray, flown: np.ndarray, values: np.ndarray, half_width: float) -> np.ndarray:
    """Flown ``values (N,)`` at ``heights (H,)``: straight-line fit over ``|flown - h| <= half_width``."""
    out = np.interp(heights, flown, values)  # (H,), where the window holds too few rows
    for i, height in enumerate(heights):
        near = np.abs(flown - height) <= half_width
        if near.sum() >= 3 and np.ptp(flown[near]) > 0:
            # least-squares line v = c0 + c1 (h - height); its value at the height is c0
            design = np.stack([np.ones(near.sum()), flown[near] - height], axis=1)  # (n, 2)
            out[i] = np.linalg.lstsq(design, values[near], rcond=None)[0][0]
    return out


def ground_effect_conditions(
    flight: pd.DataFrame,
    *,
    aircraft: object | None = None,
    b: float | None = None,
    config: GroundEffectConfig | None = None,
) -> pd.DataFrame:
    """The model conditions of the four cases, long format: one row per (case, height).

    Columns: ``case``, ``h_b``, ``h`` [m], ``alpha`` (``config.alpha_deg``), ``beta``, ``hdot``,
    ``V``, ``mach`` (where flown), the controls present in ``flight`` at their means, and zeros
    for the other dynamic inputs and ``phi``.
    """
    config = config or GroundEffectConfig()
    span = b if b is not None else reference_lengths(aircraft).b
    rows = _airborne_by_height(flight, span)
    if config.h_b is not None:
        heights = np.asarray(config.h_b, dtype=np.float64)
    else:
        low, high = float(rows["h_b"].iloc[0]), min(float(rows["h_b"].iloc[-1]), config.h_b_max)
        if not high > low:
            raise ValueError(
                f"ground_effect: the flight's airborne h/b range [{low:.3g}, {rows['h_b'].iloc[-1]:.3g}] "
                f"does not reach below h_b_max={config.h_b_max}"
            )
        heights = np.linspace(low, high, config.n_points)  # (H,)
    flown = rows["h_b"].to_numpy()

    def as_flown(name: str) -> np.ndarray:
        return _local_line(heights, flown, rows[name].to_numpy(dtype=np.float64), config.smoothing_h_b)  # (H,)

    common: dict[str, np.ndarray | float] = {
        "h_b": heights, "h": heights * span, "alpha": config.alpha_deg * RAD_PER_DEG, "V": as_flown("V"),
    }
    if "mach" in rows.columns:
        common["mach"] = as_flown("mach")
    for name in CONTROL_INPUTS:
        if name in rows.columns:
            common[name] = float(rows[name].mean())
    for name in DYNAMIC_INPUTS + ("phi",):
        if name in rows.columns:
            common[name] = 0.0
    frames = []
    for case, (dynamic, sideslip) in GROUND_EFFECT_CASES.items():
        frames.append(pd.DataFrame({
            "case": case, **common,
            "hdot": as_flown("hdot") if dynamic else 0.0,
            "beta": as_flown("beta") if sideslip else 0.0,
        }))
    return pd.concat(frames, ignore_index=True)


def _require_height(model: AeroModel, coefficient: str) -> None:
    if "h" not in model.input_names and "h_b" not in model.input_names:
        raise ValueError(
            f"ground_effect: the {coefficient} model has no height input ('h' or 'h_b'); its inputs are "
            f"{list(model.input_names)}"
        )


def ground_effect(
    models: Mapping[str, AeroModel | ModelEnsemble],
    flight: pd.DataFrame,
    *,
    aircraft: object | None = None,
    b: float | None = None,
    cbar: float | None = None,
    config: GroundEffectConfig | None = None,
    deltas: Mapping[str, float] | None = None,
) -> pd.DataFrame:
    """C_N, C_m, (C_Na)osc, (C_ma)osc and C_mde against h/b for the four cases (Figs. 8-10).

    ``models`` needs ``"CN"`` and ``"Cm"`` (models or ensembles). Returns the frame of
    :func:`ground_effect_conditions` with columns ``CN``, ``Cm``, ``CNa_osc``, ``Cma_osc``, ``Cmde``
    added, ``(4 H, ...)``, and for an ensemble the band ``NAME_lower``, ``NAME_upper`` of each.
    """
    config = config or GroundEffectConfig()
    for coefficient in ("CN", "Cm"):
        if coefficient not in models:
            raise ValueError(f"ground_effect: needs a model of {coefficient!r}; given {sorted(models)}")
        _require_height(models[coefficient], coefficient)
    if b is None or cbar is None:
        lengths = reference_lengths(aircraft, b=b, cbar=cbar)
        b, cbar = lengths.b, lengths.cbar
    table = ground_effect_conditions(flight, b=b, config=config)
    inputs = table.drop(columns=["case"])
    out = table.copy()

    def quantities(coefficient: str, model: AeroModel) -> dict[str, np.ndarray]:
        values = {
            coefficient: evaluate(model, inputs),
            # Eqs. 8-9: (C_Na)osc, (C_ma)osc
            f"{coefficient}a_osc": pitch_oscillation(model, inputs, cbar=cbar, config=config.oscillation)[
                "stiffness"].to_numpy(),
        }
        if coefficient == "Cm":
            values["Cmde"] = central_difference(model, inputs, "de", delta=(deltas or {}).get("de"))
        return values

    for coefficient in ("CN", "Cm"):
        model = models[coefficient]
        for name, values in quantities(coefficient, model).items():
            out[name] = values
        if isinstance(model, ModelEnsemble):
            members = [quantities(coefficient, member) for member in model.members]
            for name in members[0]:
                samples = np.stack([member[name] for member in members])  # (M, 4 H)
                out[f"{name}_lower"], out[f"{name}_upper"] = model.band.interval(samples, centre=out[name])
    return out
