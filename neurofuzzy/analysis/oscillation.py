"""Small-amplitude oscillation method: oscillatory derivatives from a model (paper, section VI.B, Eqs. 8-10).

A harmonic motion is imposed on the model about each given condition and the coefficient's
response over one cycle is split by Fourier integrals into a part in phase with the motion
(stiffness) and a part in quadrature (damping).

Pitching oscillation (longitudinal). The body pitches about the instantaneous condition on a
fixed flight path, so the pitch angle and the angle of attack move together::

    alpha = alpha_0 + A sin(w t),   alpha_dot = alpha_dot_0 + A w cos(w t),   q = q_0 + A w cos(w t)

with ``w`` from the reduced frequency ``k1`` (``k1 = w cbar / V`` as the paper prints, or
``k1 = w cbar / (2 V)``: the ``k1_convention`` setting; the model's own ``k1`` input is set to
the value ``k1``, so the setting must match the convention of the training table). With
``k = w cbar / (2 V)`` the non-dimensional frequency, ``C(t) = C_0 + A a sin(w t) + A k d cos(w t)``
to first order, where::

    a = (C_Na)osc = C_Na - k^2 C_Nqdot      (Eq. 8; (C_ma)osc likewise, Eq. 9)
    d = C_Nq + C_Nalpha_dot                  (damping, per q cbar/2V)

Yawing oscillation (lateral), about the body z axis at angle of attack ``alpha_0``::

    psi = psi_A sin(w t),   r = r_0 + psi_A w cos(w t),
    beta = beta_0 - psi_A cos(alpha_0) sin(w t),   beta_dot = beta_dot_0 - psi_A w cos(alpha_0) cos(w t)

with ``k2 = w b / (2 V)``; the quadrature part per ``psi_A k2`` is ``(C_nr)osc = C_nr -
C_nbeta_dot cos(alpha)`` (Eq. 10) and the in-phase part per ``-psi_A cos(alpha_0)`` is
``(C_nbeta)osc``. Inputs of the motion that a model does not take are not imposed on it (its
output does not depend on them); the model must take the primary input (``alpha``, ``r``).

The amplitude is 2.5 deg, reduced to 1 deg where the motion would leave the model's training
envelope in the primary angle or rate; where even 1 deg leaves it, an ``EnvelopeWarning`` is issued.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd
import torch

from neurofuzzy.analysis.derivatives import (
    AeroModel,
    _columns,
    _input_matrix,
    _require_input,
    reference_lengths,
)
from neurofuzzy.analysis.ensemble import ModelEnsemble
from neurofuzzy.errors import EnvelopeWarning
from neurofuzzy.flight.coefficients import K1_CONVENTIONS
from neurofuzzy.flight.units import RAD_PER_DEG

__all__ = [
    "OscillationConfig",
    "HarmonicResponse",
    "harmonic_response",
    "pitch_oscillation",
    "yaw_oscillation",
    "oscillatory_derivatives",
]



@dataclass(frozen=True)
class OscillationConfig:
    """Settings of the small-amplitude oscillation method.

    ``k1``: reduced frequency of the pitching motion, in ``k1_convention``, the same setting as
    the processed table's ``k1`` (:data:`neurofuzzy.flight.coefficients.K1_CONVENTIONS`:
    ``"chord"``: ``k1 = w cbar / V`` as the paper prints; ``"semichord"``: ``k1 = w cbar / (2 V)``). ``k2``: of the yawing
    motion, ``k2 = w b / (2 V)``. ``amplitude_deg`` and, near the envelope edge,
    ``reduced_amplitude_deg``. ``n_points``: quadrature points per cycle (the periodic trapezoid
    rule is exact for harmonics below ``n_points``).
    """

    k1: float = 0.05
    k1_convention: str = "chord"
    k2: float = 0.05
    amplitude_deg: float = 2.5
    reduced_amplitude_deg: float = 1.0
    n_points: int = 64

    def __post_init__(self) -> None:
        if self.k1_convention not in K1_CONVENTIONS:
            raise ValueError(
                f'OscillationConfig: invalid k1_convention "{self.k1_convention}". Must be one of {list(K1_CONVENTIONS)}'
            )
        for key in ("k1", "k2", "amplitude_deg", "reduced_amplitude_deg"):
            if not getattr(self, key) > 0:
                raise ValueError(f"OscillationConfig: {key} must be positive, got {getattr(self, key)!r}")
        if self.reduced_amplitude_deg > self.amplitude_deg:
            raise ValueError(
                f"OscillationConfig: reduced_amplitude_deg {self.reduced_amplitude_deg} exceeds amplitude_deg {self.amplitude_deg}"
            )
        if isinstance(self.n_points, bool) or not isinstance(self.n_points, int) or self.n_points < 8:
            raise ValueError(f"OscillationConfig: n_points must be an integer >= 8, got {self.n_points!r}")

    def pitch_omega(self, V: np.ndarray, cbar: float) -> np.ndarray:
        """Circular frequency ``w`` [rad/s] of the pitching motion, ``(B,)`` from ``V (B,)``."""
        # k1 = w L / V with L = cbar (chord) or cbar / 2 (semichord)
        length = K1_CONVENTIONS[self.k1_convention] * cbar
        return self.k1 * np.asarray(V, dtype=np.float64) / length


@dataclass
class HarmonicResponse:
    """A model's response over one cycle of an imposed harmonic motion, for B conditions.

    ``phase (N,)`` [rad], ``values (B, N)`` the coefficient at each phase, and its Fourier parts
    ``mean``, ``in_phase`` (coefficient of ``sin``) and ``out_of_phase`` (of ``cos``), each ``(B,)``.
    """

    phase: np.ndarray
    values: np.ndarray
    mean: np.ndarray
    in_phase: np.ndarray
    out_of_phase: np.ndarray


def harmonic_response(
    model: AeroModel,
    conditions: pd.DataFrame | Mapping[str, np.ndarray],
    motion: Mapping[str, tuple[np.ndarray, np.ndarray]],
    *,
    n_points: int = 64,
) -> HarmonicResponse:
    """Impose ``input = base + s sin(phi) + c cos(phi)`` for each ``input: (s, c)`` of ``motion``.

    ``s``, ``c`` are scalars or ``(B,)`` arrays; inputs the model does not take are skipped.
    The Fourier parts are the periodic trapezoid rule over ``n_points`` phases::

        mean = (1/2pi) int C dphi,  in_phase = (1/pi) int C sin(phi) dphi,  out_of_phase = (1/pi) int C cos(phi) dphi
    """
    columns = _columns(conditions)
    x = _input_matrix(model, columns, what="harmonic_response")  # (B, k)
    n_rows, k = x.shape
    phase = 2.0 * np.pi * np.arange(n_points) / n_points  # (N,)
    names = list(model.input_names)
    x = x.unsqueeze(1).repeat(1, n_points, 1)  # (B, N, k)
    sin = torch.as_tensor(np.sin(phase), dtype=x.dtype)  # (N,)
    cos = torch.as_tensor(np.cos(phase), dtype=x.dtype)
    for name, (s, c) in motion.items():
        if name not in names:
            continue
        j = names.index(name)
        s_b = torch.as_tensor(np.broadcast_to(np.asarray(s, dtype=np.float64), (n_rows,)).copy(), dtype=x.dtype)
        c_b = torch.as_tensor(np.broadcast_to(np.asarray(c, dtype=np.float64), (n_rows,)).copy(), dtype=x.dtype)
        x[:, :, j] = x[:, :, j] + s_b[:, None] * sin[None, :] + c_b[:, None] * cos[None, :]
    with torch.no_grad():
        y = model(x.reshape(n_rows * n_points, k))  # (B * N,)
    values = y.detach().to(torch.float64).cpu().numpy().reshape(n_rows, n_points)  # (B, N)
    return HarmonicResponse(
        phase=phase,
        values=values,
        mean=values.mean(axis=1),
        in_phase=2.0 / n_points * values @ np.sin(phase),
        out_of_phase=2.0 / n_points * values @ np.cos(phase),
    )


def _amplitude(
    model: AeroModel, columns: Mapping[str, np.ndarray], angle: str, rate_inputs: tuple[str, ...],
    omega: np.ndarray, scale: np.ndarray, config: OscillationConfig, *, what: str,
) -> np.ndarray:
    """Per-row amplitude [rad]: the full one unless ``angle`` or the rates would leave the envelope."""

    def inside(amplitude: float) -> np.ndarray:
        ok = np.ones(len(omega), dtype=bool)
        checks = [(angle, amplitude * scale)] + [(rate, amplitude * omega * np.abs(scale)) for rate in rate_inputs]
        for name, half_range in checks:
            if name in model.envelope and name in columns:
                low, high = model.envelope[name]
                ok &= (columns[name] - np.abs(half_range) >= low) & (columns[name] + np.abs(half_range) <= high)
        return ok

    full, reduced = config.amplitude_deg * RAD_PER_DEG, config.reduced_amplitude_deg * RAD_PER_DEG
    amplitude = np.where(inside(full), full, reduced)
    outside = ~inside(reduced) & (amplitude == reduced)
    if outside.any():
        warnings.warn(
            f"{what}: at {int(outside.sum())} of {len(outside)} conditions even the reduced amplitude "
            f"{config.reduced_amplitude_deg} deg leaves the training envelope of {angle!r} or "
            f"{list(rate_inputs)}; the model extrapolates there",
            EnvelopeWarning,
            stacklevel=3,
        )
    return amplitude


def _require_V(columns: Mapping[str, np.ndarray], what: str) -> np.ndarray:
    if "V" not in columns:
        raise ValueError(f"{what}: conditions need the airspeed column 'V' [m/s]")
    return columns["V"]


def pitch_oscillation(
    model: AeroModel,
    conditions: pd.DataFrame | Mapping[str, np.ndarray],
    *,
    aircraft: object | None = None,
    cbar: float | None = None,
    config: OscillationConfig | None = None,
) -> pd.DataFrame:
    """Pitching oscillation about each condition (Eqs. 8-9): DataFrame ``(B, 5)``.

    Columns: ``amplitude`` [rad], ``omega`` [rad/s], ``mean`` (cycle mean of the coefficient),
    ``stiffness`` ((C_a)osc, per rad) and ``damping`` (C_q + C_alpha_dot, per q cbar/2V).
    """
    config = config or OscillationConfig()
    if cbar is None:
        cbar = reference_lengths(aircraft).cbar
    columns = dict(_columns(conditions))
    _require_input(model, "alpha", what="pitch_oscillation")
    V = _require_V(columns, "pitch_oscillation")
    omega = config.pitch_omega(V, cbar)  # (B,)
    if "k1" in model.input_names:
        columns["k1"] = np.full(len(V), config.k1)
    amplitude = _amplitude(model, columns, "alpha", ("q", "alpha_dot"), omega, np.ones(len(V)), config,
                           what="pitch_oscillation")
    rate = amplitude * omega
    response = harmonic_response(
        model, columns, {"alpha": (amplitude, 0.0), "alpha_dot": (0.0, rate), "q": (0.0, rate)},
        n_points=config.n_points,
    )
    # non-dimensional frequency k = w cbar / (2 V)
    k_hat = omega * cbar / (2.0 * V)
    return pd.DataFrame({
        "amplitude": amplitude,
        "omega": omega,
        "mean": response.mean,
        # Eqs. 8-9: (C_a)osc = C_a - k^2 C_qdot, the in-phase part per unit amplitude
        "stiffness": response.in_phase / amplitude,
        "damping": response.out_of_phase / (amplitude * k_hat),
    }, index=getattr(conditions, "index", None))


def yaw_oscillation(
    model: AeroModel,
    conditions: pd.DataFrame | Mapping[str, np.ndarray],
    *,
    aircraft: object | None = None,
    b: float | None = None,
    config: OscillationConfig | None = None,
) -> pd.DataFrame:
    """Yawing oscillation about the body z axis at each condition (Eq. 10): DataFrame ``(B, 5)``.

    Columns: ``amplitude`` (psi_A) [rad], ``omega`` [rad/s], ``mean``, ``stiffness``
    ((C_beta)osc, per rad of sideslip) and ``damping`` ((C_r)osc = C_r - C_beta_dot cos(alpha),
    per r b/2V). Conditions need ``alpha`` and ``V``.
    """
    config = config or OscillationConfig()
    if b is None:
        b = reference_lengths(aircraft).b
    columns = dict(_columns(conditions))
    _require_input(model, "r", what="yaw_oscillation")
    V = _require_V(columns, "yaw_oscillation")
    if "alpha" not in columns:
        raise ValueError("yaw_oscillation: conditions need the angle of attack column 'alpha' [rad]")
    cos_alpha = np.cos(columns["alpha"])  # (B,)
    # k2 = w b / (2 V)
    omega = 2.0 * config.k2 * V / b
    if "k2" in model.input_names:
        columns["k2"] = np.full(len(V), config.k2)
    amplitude = np.minimum(
        _amplitude(model, columns, "beta", ("beta_dot",), omega, cos_alpha, config, what="yaw_oscillation"),
        _amplitude(model, columns, "r", (), omega, omega, config, what="yaw_oscillation"),
    )
    response = harmonic_response(
        model, columns,
        {"beta": (-amplitude * cos_alpha, 0.0), "beta_dot": (0.0, -amplitude * omega * cos_alpha),
         "r": (0.0, amplitude * omega)},
        n_points=config.n_points,
    )
    return pd.DataFrame({
        "amplitude": amplitude,
        "omega": omega,
        "mean": response.mean,
        "stiffness": response.in_phase / (-amplitude * cos_alpha),
        # Eq. 10: (C_r)osc = C_r - C_beta_dot cos(alpha), the quadrature part per psi_A k2
        "damping": response.out_of_phase / (amplitude * config.k2),
    }, index=getattr(conditions, "index", None))


#: Oscillatory derivative columns: name -> (coefficient, motion, part).
_OSCILLATORY = {
    "CNa_osc": ("CN", "pitch", "stiffness"), "CNq_osc": ("CN", "pitch", "damping"),
    "Cma_osc": ("Cm", "pitch", "stiffness"), "Cmq_osc": ("Cm", "pitch", "damping"),
    "CYb_osc": ("Cy", "yaw", "stiffness"), "CYr_osc": ("Cy", "yaw", "damping"),
    "Clb_osc": ("Cl", "yaw", "stiffness"), "Clr_osc": ("Cl", "yaw", "damping"),
    "Cnb_osc": ("Cn", "yaw", "stiffness"), "Cnr_osc": ("Cn", "yaw", "damping"),
}


def oscillatory_derivatives(
    models: Mapping[str, AeroModel | ModelEnsemble],
    conditions: pd.DataFrame,
    names: tuple[str, ...] = ("CNa_osc", "CNq_osc", "Cma_osc", "Cmq_osc", "Cnr_osc"),
    *,
    aircraft: object | None = None,
    b: float | None = None,
    cbar: float | None = None,
    config: OscillationConfig | None = None,
) -> pd.DataFrame:
    """Oscillatory derivatives about each condition (e.g. each instant of the path), DataFrame ``(B, ...)``.

    ``models`` maps coefficient -> model. ``names`` from: ``CNa_osc``, ``Cma_osc`` (Eqs. 8-9),
    ``CNq_osc``, ``Cmq_osc`` (damping ``C_q + C_alpha_dot``), ``Cnr_osc`` (Eq. 10), ``Cnb_osc``,
    and the ``CY``/``Cl`` analogues. Also ``t`` where the conditions have it, the amplitudes
    used (``pitch_amplitude``, ``yaw_amplitude`` [rad]) and, for a :class:`ModelEnsemble`, the
    band ``NAME_lower``, ``NAME_upper`` over its members (the estimate is the central model's).
    """
    unknown = [n for n in names if n not in _OSCILLATORY]
    if unknown:
        raise ValueError(f"Unknown oscillatory derivative(s) {unknown}. Must be among {sorted(_OSCILLATORY)}")
    need_cbar = any(_OSCILLATORY[n][1] == "pitch" for n in names)
    need_b = any(_OSCILLATORY[n][1] == "yaw" for n in names)
    if need_cbar and cbar is None:
        cbar = reference_lengths(aircraft).cbar
    if need_b and b is None:
        b = reference_lengths(aircraft).b
    out: dict[str, np.ndarray] = {}
    if "t" in conditions.columns:
        out["t"] = conditions["t"].to_numpy(dtype=np.float64)
    def oscillate(model: AeroModel, motion: str) -> pd.DataFrame:
        if motion == "pitch":
            return pitch_oscillation(model, conditions, cbar=cbar, config=config)
        return yaw_oscillation(model, conditions, b=b, config=config)

    done: dict[tuple[str, str], tuple[pd.DataFrame, list[pd.DataFrame]]] = {}
    for name in names:
        coefficient, motion, part = _OSCILLATORY[name]
        if coefficient not in models:
            raise ValueError(f"oscillatory_derivatives: {name} needs a model of {coefficient!r}; given {sorted(models)}")
        model = models[coefficient]
        if (coefficient, motion) not in done:
            members = model.members if isinstance(model, ModelEnsemble) else []
            done[coefficient, motion] = (oscillate(model, motion), [oscillate(m, motion) for m in members])
            out[f"{motion}_amplitude"] = done[coefficient, motion][0]["amplitude"].to_numpy()
        central, members = done[coefficient, motion]
        out[name] = central[part].to_numpy()
        if members:
            samples = np.stack([member[part].to_numpy() for member in members])  # (M, B)
            out[f"{name}_lower"], out[f"{name}_upper"] = model.band.interval(samples, centre=out[name])
    return pd.DataFrame(out, index=conditions.index)
