"""Hysteresis loops of C_y and C_n in a pure sideslipping motion (paper, section VI.C; Fig. 11).

The motion, imposed on the models about a base condition (the other inputs as given there, yaw
rate ``r`` zero)::

    beta = beta_mean + beta_A sin(w t),   beta_dot = beta_A w cos(w t),   k2 = w b / (2 V)

The coefficient traces a loop against beta. Its slope is the stiffness ``C_beta``; its enclosed
area the ``beta_dot`` damping. Writing the response as ``C = C_0 + beta_A a sin(w t) + c cos(w t) +
...`` with ``c = beta_A k2 C_beta_dot`` (``C_beta_dot`` per ``beta_dot b/2V``), the signed area
(counterclockwise positive, ``A = oint beta dC = -oint C dbeta`` around the loop) is::

    A = -int_0^2pi C(wt) beta_A cos(wt) d(wt) = -pi beta_A c = -pi beta_A^2 k2 C_beta_dot

so a clockwise loop (``A < 0``) means ``C_beta_dot > 0`` and a counterclockwise loop ``C_beta_dot
< 0`` (the paper's sign rule for Fig. 11), and ``C_beta_dot = -A / (pi beta_A^2 k2)``. The
integral is the periodic trapezoid rule over ``n_points`` phases (exact for harmonics below it).

Limits: a loop is the model's, not necessarily the aircraft's. Where the compatibility check read
beta from the side-force relation (no sideslip vane), the processed beta is largely a function of
the processed C_y, and the C_y loop's area is the filter's blend of that relation with the
kinematics: on the crosswind decrab it is the same on the linear 737 (no beta-dot term) as on the
737-phenomena (CYbdot +1.0). :func:`neurofuzzy.analysis.phenomena.detect_phenomena` calls such a
loop not identifiable (:func:`~neurofuzzy.analysis.phenomena.reconstructed_angles`).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from neurofuzzy.analysis.derivatives import AeroModel, _require_input, reference_lengths
from neurofuzzy.analysis.oscillation import harmonic_response
from neurofuzzy.errors import EnvelopeWarning
from neurofuzzy.flight.units import RAD_PER_DEG

__all__ = ["HysteresisConfig", "HysteresisLoop", "sideslip_loops", "loop_table"]



@dataclass(frozen=True)
class HysteresisConfig:
    """Pure-sideslip motions: every combination of ``beta_means_deg`` and ``k2`` at amplitude
    ``amplitude_deg``, for each of ``coefficients``, with ``n_points`` phases per cycle."""

    beta_means_deg: Sequence[float] = (-5.0, 5.0)
    amplitude_deg: float = 5.0
    k2: Sequence[float] = (0.05, 0.1, 0.2)
    coefficients: Sequence[str] = ("Cy", "Cn")
    n_points: int = 72

    def __post_init__(self) -> None:
        if not self.amplitude_deg > 0:
            raise ValueError(f"HysteresisConfig: amplitude_deg must be positive, got {self.amplitude_deg!r}")
        if len(self.k2) == 0 or min(self.k2) <= 0:
            raise ValueError(f"HysteresisConfig: k2 must be positive reduced frequencies, got {self.k2!r}")
        if len(self.beta_means_deg) == 0:
            raise ValueError("HysteresisConfig: beta_means_deg is empty")
        if isinstance(self.n_points, bool) or not isinstance(self.n_points, int) or self.n_points < 8:
            raise ValueError(f"HysteresisConfig: n_points must be an integer >= 8, got {self.n_points!r}")


@dataclass
class HysteresisLoop:
    """One loop: ``beta (N,)`` [rad] and ``value (N,)`` over a cycle, and what it tells.

    ``signed_area`` [rad] (counterclockwise positive), ``direction`` (``"clockwise"``,
    ``"counterclockwise"`` or ``"none"``), ``damping`` (C_beta_dot per beta_dot b/2V),
    ``stiffness`` (C_beta per rad, the in-phase slope).
    """

    coefficient: str
    beta_mean: float
    amplitude: float
    k2: float
    beta: np.ndarray
    value: np.ndarray
    signed_area: float
    direction: str
    damping: float
    stiffness: float


def _direction(area: float, amplitude: float, values: np.ndarray) -> str:
    scale = math.pi * amplitude * (float(np.ptp(values)) + float(np.abs(values).max()))
    if abs(area) <= 1e-10 * scale:
        return "none"
    return "clockwise" if area < 0 else "counterclockwise"


def _warn_outside(model: AeroModel, name: str, low: float, high: float, coefficient: str) -> None:
    if name in model.envelope:
        env_low, env_high = model.envelope[name]
        if low < env_low or high > env_high:
            warnings.warn(
                f"sideslip_loops: the {coefficient} model is driven over {name} in [{low:.4g}, {high:.4g}], "
                f"outside its training envelope [{env_low:.4g}, {env_high:.4g}]; it extrapolates there",
                EnvelopeWarning,
                stacklevel=3,
            )


def sideslip_loops(
    models: Mapping[str, AeroModel],
    base: Mapping[str, float] | pd.Series,
    *,
    aircraft: object | None = None,
    b: float | None = None,
    config: HysteresisConfig | None = None,
) -> list[HysteresisLoop]:
    """Hysteresis loops of the pure-sideslip motions of ``config`` about the condition ``base``.

    ``models`` maps coefficient (``"Cy"``, ``"Cn"``, ...) to a model with a ``beta`` input;
    ``base`` (name -> SI value) holds the model's other inputs and ``V`` [m/s]. Returns one loop
    per (coefficient, beta_mean, k2), in that order.
    """
    config = config or HysteresisConfig()
    span = b if b is not None else reference_lengths(aircraft).b
    base = {str(k): float(v) for k, v in dict(base).items()}
    if "V" not in base:
        raise ValueError("sideslip_loops: the base condition needs the airspeed 'V' [m/s]")
    amplitude = config.amplitude_deg * RAD_PER_DEG
    loops = []
    for coefficient in config.coefficients:
        if coefficient not in models:
            raise ValueError(f"sideslip_loops: no model of {coefficient!r}; given {sorted(models)}")
        model = models[coefficient]
        _require_input(model, "beta", what=f"sideslip_loops ({coefficient})")
        for beta_mean in config.beta_means_deg:
            for k2 in config.k2:
                # k2 = w b / (2 V)
                omega = 2.0 * k2 * base["V"] / span
                condition = {**base, "beta": beta_mean * RAD_PER_DEG, "beta_dot": 0.0, "r": 0.0, "k2": k2}
                _warn_outside(model, "beta", beta_mean * RAD_PER_DEG - amplitude, beta_mean * RAD_PER_DEG + amplitude, coefficient)
                _warn_outside(model, "beta_dot", -amplitude * omega, amplitude * omega, coefficient)
                response = harmonic_response(
                    model, {k: [v] for k, v in condition.items()},
                    {"beta": (amplitude, 0.0), "beta_dot": (0.0, amplitude * omega)},
                    n_points=config.n_points,
                )
                c = float(response.out_of_phase[0])
                # A = -pi beta_A c  (counterclockwise positive)
                area = -math.pi * amplitude * c
                values = response.values[0]  # (N,)
                loops.append(HysteresisLoop(
                    coefficient=coefficient,
                    beta_mean=beta_mean * RAD_PER_DEG,
                    amplitude=amplitude,
                    k2=float(k2),
                    beta=beta_mean * RAD_PER_DEG + amplitude * np.sin(response.phase),
                    value=values,
                    signed_area=area,
                    direction=_direction(area, amplitude, values),
                    # C_beta_dot = -A / (pi beta_A^2 k2)
                    damping=-area / (math.pi * amplitude ** 2 * k2),
                    stiffness=float(response.in_phase[0]) / amplitude,
                ))
    return loops


def loop_table(loops: Sequence[HysteresisLoop]) -> pd.DataFrame:
    """One row per loop: ``coefficient``, ``beta_mean_deg``, ``amplitude_deg``, ``k2``,
    ``direction``, ``signed_area`` [rad], ``stiffness`` [per rad], ``damping`` [per beta_dot b/2V]."""
    return pd.DataFrame.from_records([
        {"coefficient": loop.coefficient, "beta_mean_deg": loop.beta_mean / RAD_PER_DEG,
         "amplitude_deg": loop.amplitude / RAD_PER_DEG, "k2": loop.k2, "direction": loop.direction,
         "signed_area": loop.signed_area, "stiffness": loop.stiffness, "damping": loop.damping}
        for loop in loops
    ], columns=["coefficient", "beta_mean_deg", "amplitude_deg", "k2", "direction", "signed_area",
                "stiffness", "damping"])
