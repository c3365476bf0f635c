"""True local stability and control derivatives of the JSBSim aircraft ("virtual wind tunnel").

No time integration: each condition is set through JSBSim's initial-condition properties, one
``run_ic()`` evaluates the model, and the aerodynamic forces and moments about the CG
(``forces/fb*-aero-lbs``, ``moments/*-aero-lbsft``) divided by qbar S (b, cbar) give the body-axis
coefficients. Central differences about the condition, one input at a time, give the
derivatives (notes/jsbsim-737.md, "How the true derivatives were obtained"):

    dC/dx = (C(x + delta) - C(x - delta)) / (2 delta)

with alpha +-0.5 deg, beta +-1 deg, body rates +-0.02 rad/s (non-dimensional p b/2V, q cbar/2V,
r b/2V) and surface commands +-0.05 of the normalised command, divided by the change in surface
position actually obtained. Two corrections keep the derivatives purely aerodynamic: the yaw
damper is bypassed and the unsteady terms are removed, since alpha-dot and beta-dot are not
zero right after ``run_ic()``:

- the tunnel loads a copy of the model's XML whose rudder actuator (the ``aerosurface_scale``
  with output ``fcs/rudder-pos-rad``) reads the rudder command itself, so the rudder sits
  exactly where the condition puts it whatever the body rate and sideslip: the yaw damper and
  the pilot command's limit before it (the 787-8 clips its command at a quarter of the
  surface's travel and adds the damper after it, so a flown deflection near that limit is
  reachable only with the damper's help, and cancelling the damper by a command correction
  cannot reach it) take no part; the surface's own travel (the actuator's range) is checked;

- a model with gate properties (the project's ``737-phenomena``: ``aero/alphadot-terms`` and
  ``aero/betadot-terms`` multiply all its alpha-dot and beta-dot terms, 1 in flight) is evaluated
  with the gates at 0; each rate derivative is then the change that opening its gate makes,
  divided by the rate JSBSim used in that evaluation, ``dC/d(alpha_dot cbar/2V) = (C_gate=1 -
  C_gate=0) / (alpha_dot cbar/2V)`` (likewise ``beta_dot b/2V``): exact for terms linear in the
  rate, in every axis (lift, side force and moments, with JSBSim's own transfer to the CG);
- any other model (the stock 737, the 787-8) has its alpha-dot pitching moment
  (``jsbsim_root.alpha_dot_moment``) subtracted, Cmadot from it, and no other rate derivative
  (NaN: its beta-dot and alpha-dot force terms, if any, are not separated).

:class:`TrueAerodynamics` puts the same evaluations behind the interface of the analysis's models
(``neurofuzzy.analysis.derivatives.AeroModel``): the true coefficient as a function of the model
inputs, so that an analysis can be run on the truth exactly as on the identified models.
"""

from __future__ import annotations

import math
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from neurofuzzy.flight.aircraft import Aircraft, load_aircraft
from neurofuzzy.flight.atmosphere import isa_temperature, speed_of_sound
from neurofuzzy.simulation.jsbsim_root import (ROOT, SURFACE_POSITIONS, alpha_dot_moment, flap_settings, open_fdm,
                                               surface_gearing)
from neurofuzzy.flight.units import FOOT

__all__ = [
    "true_derivatives",
    "true_coefficients",
    "TrueAerodynamics",
    "PerturbationSteps",
    "DERIVATIVES",
    "CONDITION_COLUMNS",
]

_SURFACE_COMMANDS = {"de": "fcs/elevator-cmd-norm", "da": "fcs/aileron-cmd-norm", "dr": "fcs/rudder-cmd-norm"}
_COEFFS = ("Cx", "Cy", "CN", "Cl", "Cm", "Cn")
_FLAP_ROUNDING = 1e-6  # rad
#: gate property of each unsteady rate (models that have them; 1 in flight)
_GATES = {"alpha_dot": "aero/alphadot-terms", "beta_dot": "aero/betadot-terms"}
#: the body rate offset where a gate's rate is zero after run_ic (w-dot = q u, v-dot = -r u)
_RATE_DRIVER = {"alpha_dot": "q", "beta_dot": "r"}

# (output name, coefficient, perturbed input); inputs: alpha, beta, p, q, r (non-dimensional
# rates), de, da, dr (surface positions), alpha_dot, beta_dot (the model's unsteady terms, not
# perturbed: see the module docstring)
_TABLE = (
    ("CNa", "CN", "alpha"), ("CLa", "CL", "alpha"), ("Cma", "Cm", "alpha"), ("Cxa", "Cx", "alpha"),
    ("CNq", "CN", "q"), ("Cmq", "Cm", "q"), ("Cmadot", "Cm", "alpha_dot"), ("CNadot", "CN", "alpha_dot"),
    ("CNde", "CN", "de"), ("Cmde", "Cm", "de"),
    ("CYb", "Cy", "beta"), ("Clb", "Cl", "beta"), ("Cnb", "Cn", "beta"),
    ("Clp", "Cl", "p"), ("Cnp", "Cn", "p"),
    ("Clr", "Cl", "r"), ("Cnr", "Cn", "r"),
    ("Clda", "Cl", "da"), ("Cnda", "Cn", "da"),
    ("CYdr", "Cy", "dr"), ("Cldr", "Cl", "dr"), ("Cndr", "Cn", "dr"),
    ("CYbdot", "Cy", "beta_dot"), ("Cnbdot", "Cn", "beta_dot"),
)
DERIVATIVES = tuple(name for name, _, _ in _TABLE)
# accepted condition columns (SI, radians); see true_derivatives
CONDITION_COLUMNS = ("t", "V", "mach", "alpha", "beta", "h", "h_b", "altitude",
                     "p", "q", "r", "de", "da", "dr", "df")


@dataclass(frozen=True)
class PerturbationSteps:
    """Half-steps of the central differences."""

    alpha_deg: float = 0.5
    beta_deg: float = 1.0
    rate: float = 0.02  # rad/s, body rates
    surface_norm: float = 0.05  # of the normalised surface command

    def __post_init__(self):
        for name in ("alpha_deg", "beta_deg", "rate", "surface_norm"):
            if not getattr(self, name) > 0:
                raise ValueError(f"PerturbationSteps.{name} must be positive, got {getattr(self, name)!r}")


def _write_tunnel_model(model: str, folder: Path) -> None:
    """Write ``folder/<model>/<model>.xml``: JSBSim's ``model`` with its rudder actuator reading
    the rudder command directly (yaw damper and command limit bypassed, module docstring).

    Raises ``ValueError`` when the model has no rudder ``aerosurface_scale`` or one with a
    ``domain`` (the command would then not be the position over the gearing)."""
    tree = ET.parse(ROOT / "aircraft" / model / f"{model}.xml")
    actuators = [comp for comp in tree.getroot().iter("aerosurface_scale")
                 if (comp.findtext("output") or "").strip() == SURFACE_POSITIONS["dr"]]
    if len(actuators) != 1 or actuators[0].find("domain") is not None or actuators[0].find("input") is None:
        raise ValueError(f"{model}.xml: the wind tunnel needs one aerosurface_scale with output "
                         f"{SURFACE_POSITIONS['dr']}, an input and no domain; found {len(actuators)}")
    actuators[0].find("input").text = _SURFACE_COMMANDS["dr"]
    (folder / model).mkdir(parents=True)
    tree.write(folder / model / f"{model}.xml")


class _Tunnel:
    """One JSBSim instance evaluating the aerodynamic coefficients at set conditions."""

    def __init__(self, aircraft: Aircraft):
        with tempfile.TemporaryDirectory(prefix="wind-tunnel-") as folder:
            _write_tunnel_model(aircraft.jsbsim_model, Path(folder))
            self.fdm = open_fdm(aircraft.jsbsim_model, 1.0 / 120.0, aircraft_path=Path(folder))
        self.gearing = surface_gearing(aircraft.jsbsim_model)
        self.aircraft, self.alpha_dot_moment = aircraft, alpha_dot_moment(aircraft.jsbsim_model)
        fdm = self.fdm
        for name, value in (("gear/gear-cmd-norm", 1.0), ("gear/gear-pos-norm", 1.0),
                            ("fcs/spoiler-cmd-norm", 0.0), ("fcs/speedbrake-cmd-norm", 0.0),
                            ("fcs/pitch-trim-cmd-norm", 0.0), ("fcs/roll-trim-cmd-norm", 0.0),
                            ("fcs/yaw-trim-cmd-norm", 0.0)):
            fdm[name] = value
        self.span, self.chord = fdm["metrics/bw-ft"] * FOOT, fdm["metrics/cbarw-ft"] * FOOT
        manager = fdm.get_property_manager()
        self.gated = all(manager.hasNode(gate) for gate in _GATES.values())

    def evaluate(self, c: dict) -> tuple[np.ndarray, dict]:
        """Coefficients ``(6,)`` (Cx, Cy, CN, Cl, Cm, Cn) at condition ``c`` (SI, rad; pitch
        attitude ``theta``; surfaces as normalised commands ``de_cmd``, ``da_cmd``, ``dr_cmd``;
        optional ``gates``: rate -> gate value, default 0) and the resulting state."""
        fdm = self.fdm
        if self.gated:
            for rate, gate in _GATES.items():
                fdm[gate] = c.get("gates", {}).get(rate, 0.0)
        for name, value in flap_settings(self.aircraft.jsbsim_model, self.aircraft.flap_table, c["df"]).items():
            fdm[name] = value
        fdm["ic/terrain-elevation-ft"] = (c["altitude"] - c["h"]) / FOOT
        fdm["ic/h-agl-ft"] = c["h"] / FOOT
        fdm["ic/vt-fps"] = c["V"] / FOOT
        fdm["ic/alpha-rad"] = c["alpha"]
        fdm["ic/beta-rad"] = c["beta"]
        fdm["ic/theta-rad"] = c["theta"]
        fdm["ic/phi-rad"] = 0.0
        fdm["ic/p-rad_sec"], fdm["ic/q-rad_sec"], fdm["ic/r-rad_sec"] = c["p"], c["q"], c["r"]
        fdm["fcs/elevator-cmd-norm"] = c["de_cmd"]
        fdm["fcs/aileron-cmd-norm"] = c["da_cmd"]
        fdm["fcs/rudder-cmd-norm"] = c["dr_cmd"]  # the rudder position over the gearing (no yaw damper)
        fdm.run_ic()
        qs = fdm["aero/qbar-psf"] * fdm["metrics/Sw-sqft"]
        b, cbar = fdm["metrics/bw-ft"], fdm["metrics/cbarw-ft"]
        # gated models: the gates removed the unsteady terms; others: subtract the alpha-dot moment
        m_adot = 0.0 if self.gated else fdm[self.alpha_dot_moment]
        m_aero = fdm["moments/m-aero-lbsft"] - m_adot
        coeffs = np.array([
            fdm["forces/fbx-aero-lbs"] / qs,
            fdm["forces/fby-aero-lbs"] / qs,
            -fdm["forces/fbz-aero-lbs"] / qs,
            fdm["moments/l-aero-lbsft"] / (qs * b),
            m_aero / (qs * cbar),
            fdm["moments/n-aero-lbsft"] / (qs * b),
        ])
        state = {
            "alpha": fdm["aero/alpha-rad"],
            "mach": fdm["velocities/mach"],
            "h_b": fdm["aero/h_b-mac-ft"],
            # the removed alpha-dot term and its non-dimensional rate alpha-dot cbar/2V
            "cm_adot": m_adot / (qs * cbar),
            "adot_hat": fdm["aero/alphadot-rad_sec"] * fdm["aero/ci2vel"],
            "bdot_hat": fdm["aero/betadot-rad_sec"] * fdm["aero/bi2vel"],
            **{k: fdm[v] for k, v in SURFACE_POSITIONS.items()},
        }
        return coeffs, state


def _prepare(conditions: pd.DataFrame, aircraft: Aircraft) -> pd.DataFrame:
    """Validate the condition columns and fill the defaults (see :func:`true_derivatives`)."""
    if not isinstance(conditions, pd.DataFrame):
        raise TypeError(f"conditions must be a pandas DataFrame, got {type(conditions).__name__}")
    cols = set(conditions.columns) & set(CONDITION_COLUMNS)
    missing = [c for c in ("alpha", "beta") if c not in cols]
    if not cols & {"V", "mach"}:
        missing.append("V or mach")
    if not cols & {"h", "h_b"}:
        missing.append("h or h_b")
    if missing:
        raise ValueError(f"conditions: missing columns {missing} (accepted: {list(CONDITION_COLUMNS)})")
    used = [c for c in CONDITION_COLUMNS if c in cols]
    try:
        out = conditions[used].astype(float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"conditions: columns {used} must be numeric ({exc})") from exc
    bad = [c for c in out.columns if not np.all(np.isfinite(out[c].to_numpy()))]
    if bad:
        raise ValueError(f"conditions: columns {bad} contain NaN or infinite values")
    if "altitude" not in out:
        out["altitude"] = out["h"] if "h" in out else out["h_b"] * aircraft.b
    if "h_b" in out and "h" in out:
        # h_b (ground effect) sets the height above the ground; h has given the altitude
        out = out.drop(columns="h")
    for name, default in (("p", 0.0), ("q", 0.0), ("r", 0.0), ("de", 0.0), ("da", 0.0), ("dr", 0.0),
                          ("df", math.radians(30.0))):
        if name not in out:
            out[name] = default
    a = speed_of_sound(isa_temperature(out["altitude"].to_numpy()))
    if "V" not in out:
        out["V"] = out["mach"] * a
    elif "mach" in out:
        mismatch = np.abs(out["V"].to_numpy() / a - out["mach"].to_numpy())
        if np.any(mismatch > 0.01):
            i = int(np.argmax(mismatch))
            raise ValueError(
                f"conditions: row {i}: V = {out['V'].iloc[i]:.2f} m/s is Mach {out['V'].iloc[i] / a[i]:.4f} "
                f"at altitude {out['altitude'].iloc[i]:.0f} m (ISA), but mach = {out['mach'].iloc[i]:.4f}"
            )
    if np.any(out["V"].to_numpy() <= 0):
        raise ValueError("conditions: V (or mach) must be positive")
    # a recorded detent at the table's end comes back through the normalised position and its
    # lookup within rounding (1e-6 rad) of the end: it is the end (farther out still raises)
    angles = np.asarray(aircraft.flap_table[1], dtype=float)
    df = out["df"].to_numpy()
    for end in (angles[0], angles[-1]):
        df = np.where(np.abs(df - end) <= _FLAP_ROUNDING, end, df)
    out["df"] = df
    return out


def true_derivatives(conditions: pd.DataFrame, *, aircraft: Aircraft | str | None = None,
                     steps: PerturbationSteps | None = None) -> pd.DataFrame:
    """True local derivatives of the JSBSim aircraft at each row of ``conditions``.

    Args:
        conditions: DataFrame of ``B`` rows (SI, radians). Required: ``alpha``, ``beta``; ``V``
            [m/s TAS] or ``mach`` (``V`` is used when both are given; they must agree within
            0.01 in Mach); ``h`` [m AGL of the CG] or ``h_b`` (JSBSim's ``aero/h_b-mac-ft``, the
            ground-effect input; when both are given, ``h_b`` sets the height above the ground
            and ``h`` the altitude). Optional: ``p``, ``q``, ``r`` [rad/s], ``de``, ``da``,
            ``dr`` [rad surface positions] (default 0), ``df`` [rad, flap detent angle, default
            30 deg], ``altitude`` [m above sea level of the CG, ISA; default ``h``, i.e. a
            sea-level runway], ``t`` (carried through). Other columns (labels, inputs the JSBSim
            model has no term for, such as ``alpha_dot``, ``phi``, ``ds``) are not used.
        aircraft: aircraft config (default the JSBSim 737).
        steps: perturbation half-steps (default :class:`PerturbationSteps`).

    Returns:
        DataFrame ``(B, ...)``: ``t`` (if given), the condition as evaluated (``V``, ``alpha``,
        ``beta``, ``mach``, ``h_b``) and the derivatives :data:`DERIVATIVES` (body axes about the
        CG, per rad; rate derivatives per p b/2V, q cbar/2V, r b/2V; Cmadot, CNadot per
        alpha-dot cbar/2V and CYbdot, Cnbdot per beta-dot b/2V from the model's own unsteady
        terms (module docstring: for a model without gates only Cmadot, NaN if alpha-dot is
        exactly zero in both alpha evaluations; the others NaN); CLa the wind-axis lift slope
        CL = CN cos(alpha) + Cx sin(alpha)).
    """
    aircraft = load_aircraft(aircraft)
    steps = steps or PerturbationSteps()
    table = _prepare(conditions, aircraft)
    tunnel = _Tunnel(aircraft)
    records = []
    for i, row in enumerate(table.to_dict("records")):
        base, _, s0 = _base_condition(tunnel, row, i)
        records.append({
            **({"t": row["t"]} if "t" in row else {}),
            "V": row["V"], "alpha": s0["alpha"], "beta": row["beta"], "mach": s0["mach"], "h_b": s0["h_b"],
            **_derivatives_at(tunnel, base, row, steps),
        })
    return pd.DataFrame.from_records(records, index=table.index)


def true_coefficients(conditions: pd.DataFrame, *, aircraft: Aircraft | str | None = None) -> pd.DataFrame:
    """The aircraft's aerodynamic coefficients at each row of ``conditions`` (columns as in
    :func:`true_derivatives`), without the alpha-dot term (``Cmadot``, which a condition
    without time history does not define).

    Returns:
        DataFrame ``(B, ...)``: ``t`` (if given), ``mach``, ``h_b`` and ``Cx``, ``Cy``, ``CN``,
        ``Cl``, ``Cm``, ``Cn`` (body axes about the CG, as in the truth table).
    """
    aircraft = load_aircraft(aircraft)
    table = _prepare(conditions, aircraft)
    tunnel = _Tunnel(aircraft)
    records = []
    for i, row in enumerate(table.to_dict("records")):
        _, c0, s0 = _base_condition(tunnel, row, i)
        records.append({
            **({"t": row["t"]} if "t" in row else {}),
            "mach": s0["mach"], "h_b": s0["h_b"], **dict(zip(_COEFFS, c0.tolist())),
        })
    return pd.DataFrame.from_records(records, index=table.index)


def _base_condition(tunnel: _Tunnel, row: dict, i: int) -> tuple[dict, np.ndarray, dict]:
    """The condition of row ``i`` as surface commands, its coefficients ``(6,)`` and state."""
    g = tunnel.gearing
    for key in ("de", "da", "dr"):
        if abs(row[key]) > g[key]:
            raise ValueError(f"conditions: row {i}: {key} = {row[key]:.4f} rad is outside the surface range "
                             f"+-{g[key]:.4f} rad")
    # pitch attitude = the condition's alpha (zero path angle), kept when alpha is perturbed, so
    # that the perturbations do not move the aero reference point's height (ground effect)
    base = {**row, "theta": row["alpha"],
            "de_cmd": row["de"] / g["de"], "da_cmd": row["da"] / g["da"], "dr_cmd": row["dr"] / g["dr"]}
    if "h" not in row:
        base["h"] = _height_for_h_b(tunnel, base, row["h_b"])
    c0, s0 = tunnel.evaluate(base)
    for key in ("de", "da", "dr"):
        if abs(s0[key] - row[key]) > 1e-6:
            raise ValueError(
                f"conditions: row {i}: {key} = {row[key]:.4f} rad is outside the surface range "
                f"+-{g[key]:.4f} rad (JSBSim gave {s0[key]:.4f})"
            )
    return base, c0, s0


def _height_for_h_b(tunnel: _Tunnel, base: dict, h_b: float) -> float:
    # h_b = (h + z_offset)/b: two evaluations fix the offset between the CG and JSBSim's reference
    h = h_b * tunnel.span
    for _ in range(2):
        _, state = tunnel.evaluate({**base, "h": h})
        h += (h_b - state["h_b"]) * tunnel.span
    return h


def _unsteady_slopes(tunnel: _Tunnel, base: dict, steps: PerturbationSteps) -> dict[str, np.ndarray]:
    """Rate derivatives ``(6,)`` per ``alpha_dot cbar/2V`` and ``beta_dot b/2V`` at ``base``
    (module docstring); NaN where the model's terms are not separated."""
    if not tunnel.gated:
        # Cm_adot / (alpha-dot cbar/2V): least squares over two alpha evaluations, whose alpha-dot
        # (from the unbalanced forces right after run_ic) differs from zero
        delta = math.radians(steps.alpha_deg)
        states = [tunnel.evaluate({**base, "alpha": base["alpha"] + d})[1] for d in (delta, -delta)]
        a = np.array([s["adot_hat"] for s in states])
        m = np.array([s["cm_adot"] for s in states])
        alpha_dot = np.full(len(_COEFFS), math.nan)
        alpha_dot[_COEFFS.index("Cm")] = float(a @ m / (a @ a)) if a @ a > 0 else math.nan
        return {"alpha_dot": alpha_dot, "beta_dot": np.full(len(_COEFFS), math.nan)}
    slopes = {}
    for rate, driver in _RATE_DRIVER.items():
        hat = f"{'a' if rate == 'alpha_dot' else 'b'}dot_hat"
        condition = base
        for _ in range(2):
            closed, _ = tunnel.evaluate(condition)
            opened, state = tunnel.evaluate({**condition, "gates": {rate: 1.0}})
            if abs(state[hat]) > 1e-9:
                break
            # the rate is zero at this condition: a body rate makes one (w-dot = q u, v-dot = -r u)
            condition = {**base, driver: base[driver] + steps.rate}
        # dC/d(rate_hat) = (C_gate=1 - C_gate=0) / rate_hat
        slopes[rate] = (opened - closed) / state[hat] if abs(state[hat]) > 1e-9 else np.full(len(_COEFFS), math.nan)
    return slopes


def _derivatives_at(tunnel: _Tunnel, base: dict, row: dict, steps: PerturbationSteps) -> dict:
    V = row["V"]
    half_span = tunnel.span / (2.0 * V)
    half_chord = tunnel.chord / (2.0 * V)
    slopes: dict[str, np.ndarray] = {}
    # angles: (C+ - C-)/(2 delta)
    for name, delta in (("alpha", math.radians(steps.alpha_deg)), ("beta", math.radians(steps.beta_deg))):
        c_plus, s_plus = tunnel.evaluate({**base, name: base[name] + delta})
        c_minus, s_minus = tunnel.evaluate({**base, name: base[name] - delta})
        slopes[name] = (c_plus - c_minus) / (2.0 * delta)
        if name == "alpha":
            # CL = CN cos(alpha) + Cx sin(alpha) at each perturbed alpha
            cl_plus = c_plus[2] * math.cos(s_plus["alpha"]) + c_plus[0] * math.sin(s_plus["alpha"])
            cl_minus = c_minus[2] * math.cos(s_minus["alpha"]) + c_minus[0] * math.sin(s_minus["alpha"])
            slopes["alpha_CL"] = np.array([(cl_plus - cl_minus) / (s_plus["alpha"] - s_minus["alpha"])])
    # body rates, non-dimensional: p b/2V, q cbar/2V, r b/2V
    for name, ref in (("p", half_span), ("q", half_chord), ("r", half_span)):
        c_plus, _ = tunnel.evaluate({**base, name: base[name] + steps.rate})
        c_minus, _ = tunnel.evaluate({**base, name: base[name] - steps.rate})
        slopes[name] = (c_plus - c_minus) / (2.0 * steps.rate * ref)
    # surfaces: divide by the change in position actually obtained
    for name in ("de", "da", "dr"):
        cmd = f"{name}_cmd"
        c_plus, s_plus = tunnel.evaluate({**base, cmd: base[cmd] + steps.surface_norm})
        c_minus, s_minus = tunnel.evaluate({**base, cmd: base[cmd] - steps.surface_norm})
        slopes[name] = (c_plus - c_minus) / (s_plus[name] - s_minus[name])
    slopes.update(_unsteady_slopes(tunnel, base, steps))
    out = {}
    for deriv, coeff, inp in _TABLE:
        if coeff == "CL":
            out[deriv] = float(slopes["alpha_CL"][0])
        else:
            out[deriv] = float(slopes[inp][_COEFFS.index(coeff)])
    return out


class TrueAerodynamics:
    """The true coefficient of the JSBSim aircraft as a model of named inputs: what the analysis
    takes of an identified model (``neurofuzzy.analysis.derivatives.AeroModel``), so that an
    analysis run on it gives the truth of what it measures.

    ``__call__(x: (B, k))`` with ``x`` in the order of ``input_names`` (SI, rad, rad/s: a
    processed-table row) returns ``(B,)``: the static coefficient at the row's ``alpha``,
    ``beta``, ``mach``, ``h_b``, body rates and surfaces (:func:`true_coefficients`) plus the
    unsteady terms at its ``alpha_dot`` and ``beta_dot``, ``dC/d(alpha_dot cbar/2V) alpha_dot
    cbar/2V + dC/d(beta_dot b/2V) beta_dot b/2V`` (for a model without gates only Cmadot is
    known; a NaN derivative of a rate the row holds makes the value NaN). Inputs JSBSim's model
    has no term for (``phi``, ``k1``, ``k2``, ``hdot``) are ignored; ``fixed`` gives condition
    columns that are not inputs (default flaps 30 deg). The altitude is ``h_b b`` above a
    sea-level runway. No autograd: the analysis's central differences are the way to
    differentiate it.

    Args:
        coefficient: ``"Cx"``, ``"Cy"``, ``"CN"``, ``"Cl"``, ``"Cm"`` or ``"Cn"``.
        input_names: the inputs, which must include ``alpha``, ``beta``, ``mach`` and ``h_b``.
        aircraft: aircraft config (default the JSBSim 737).
        envelope: name -> (min, max), reported as the training envelope (default: none).
        fixed: condition columns held at these values (SI).
        steps: half-steps of the rate derivatives' evaluations.
    """

    def __init__(self, coefficient: str, input_names, *, aircraft: Aircraft | str | None = None,
                 envelope: dict | None = None, fixed: dict | None = None, steps: PerturbationSteps | None = None):
        if coefficient not in _COEFFS:
            raise ValueError(f'TrueAerodynamics: invalid coefficient "{coefficient}". Must be one of {list(_COEFFS)}')
        self.coefficient = coefficient
        self.input_names = tuple(input_names)
        missing = [name for name in ("alpha", "beta", "mach", "h_b") if name not in self.input_names]
        if missing:
            raise ValueError(f"TrueAerodynamics: input_names lack {missing} (given {list(self.input_names)})")
        self.envelope = dict(envelope or {})
        self.fixed = dict(fixed or {})
        self.steps = steps or PerturbationSteps()
        self.aircraft = load_aircraft(aircraft)
        self._tunnel = _Tunnel(self.aircraft)

    def __call__(self, x):
        import torch

        if x.ndim != 2 or x.shape[1] != len(self.input_names):
            raise ValueError(f"TrueAerodynamics: x must be (B, {len(self.input_names)}), got {tuple(x.shape)}")
        values = x.detach().to(torch.float64).cpu().numpy()  # (B, k)
        frame = pd.DataFrame(values, columns=list(self.input_names)).assign(**self.fixed)
        table = _prepare(frame, self.aircraft)
        k = _COEFFS.index(self.coefficient)
        out = np.empty(len(table))
        for i, row in enumerate(table.to_dict("records")):
            base, c0, _ = _base_condition(self._tunnel, row, i)
            value = float(c0[k])
            rates = {"alpha_dot": frame["alpha_dot"].iloc[i] * self._tunnel.chord / (2.0 * row["V"])
                     if "alpha_dot" in frame else 0.0,
                     "beta_dot": frame["beta_dot"].iloc[i] * self._tunnel.span / (2.0 * row["V"])
                     if "beta_dot" in frame else 0.0}
            if any(rates.values()):
                slopes = _unsteady_slopes(self._tunnel, base, self.steps)
                value += sum(float(slopes[rate][k]) * hat for rate, hat in rates.items() if hat)
            out[i] = value
        return torch.as_tensor(out, dtype=x.dtype)
