"""PNG figures in the manner of the paper's Figs. 1 and 5-12 (matplotlib, Agg canvas, no pyplot state).

Each function draws one figure from plain tables, writes it to ``path`` and returns the path.
Angles are shown in degrees, times in seconds; derivatives per radian, rate derivatives per
``q cbar/2V``, ``p b/2V``, ``r b/2V`` (the analysis' units). The report's default file names and
captions are :data:`neurofuzzy.analysis.report.FIGURE_CAPTIONS`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from neurofuzzy.analysis.derivatives import derivative_spec
from neurofuzzy.analysis.ground_effect import GROUND_EFFECT_CASES
from neurofuzzy.analysis.hysteresis import HysteresisLoop
from neurofuzzy.flight.units import DEG_PER_RAD

__all__ = [
    "flight_overview",
    "coefficient_histories",
    "derivative_histories",
    "ground_effect_curves",
    "hysteresis_loops",
    "windshear_history",
]


_COEFFICIENT_LABELS = {"Cx": "$C_x$", "Cy": "$C_y$", "CN": "$C_N$", "Cl": "$C_l$", "Cm": "$C_m$", "Cn": "$C_n$"}
_DERIVATIVE_PREFIX = {"Cy": "CY"}
_MODEL_STYLES = {"FLM": {"color": "tab:red", "linestyle": "--"}, "FFNN": {"color": "tab:green", "linestyle": ":"}}
_CASE_STYLES = {
    "static": {"color": "tab:blue", "linestyle": "-"},
    "dynamic": {"color": "tab:red", "linestyle": "--"},
    "static, sideslip": {"color": "tab:green", "linestyle": "-."},
    "dynamic, sideslip": {"color": "tab:purple", "linestyle": ":"},
}


def _save(figure: Figure, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(figure)
    figure.savefig(path, dpi=110)
    return path


def _require(frame: pd.DataFrame, columns: Sequence[str], what: str) -> None:
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise ValueError(f"{what}: the table lacks the column(s) {missing} (it has {list(frame.columns)})")


def flight_overview(processed: pd.DataFrame, path: str | Path) -> Path:
    """Fig. 1-like overview: ``h``, ``V``, ``alpha``/``beta``, controls ``de``/``da``/``dr`` vs ``t``."""
    _require(processed, ["t", "h", "V", "alpha", "beta"], "flight_overview")
    t = processed["t"].to_numpy()
    figure = Figure(figsize=(8.0, 8.0), layout="constrained")
    axes = figure.subplots(4, 1, sharex=True)
    axes[0].plot(t, processed["h"], color="k")
    axes[0].set_ylabel("h above ground [m]")
    axes[1].plot(t, processed["V"], color="k")
    axes[1].set_ylabel("V (TAS) [m/s]")
    axes[2].plot(t, processed["alpha"] * DEG_PER_RAD, label="alpha")
    axes[2].plot(t, processed["beta"] * DEG_PER_RAD, label="beta")
    axes[2].set_ylabel("angle [deg]")
    for name in ("de", "da", "dr", "ds", "df"):
        if name in processed.columns:
            axes[3].plot(t, processed[name] * DEG_PER_RAD, label=name)
    axes[3].set_ylabel("deflection [deg]")
    axes[3].set_xlabel("t [s]")
    if "airborne" in processed.columns and not processed["airborne"].astype(bool).all():
        touchdown = t[np.argmax(~processed["airborne"].astype(bool).to_numpy())]
        for ax in axes:
            ax.axvline(touchdown, color="k", linestyle="--", linewidth=0.8)
        axes[0].annotate("touchdown", (touchdown, processed["h"].max()), fontsize=8, ha="right", va="top")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    for ax in axes[2:]:
        ax.legend(loc="upper right", framealpha=0.8, fontsize=8)
    figure.suptitle("Flight overview")
    return _save(figure, path)


def coefficient_histories(
    processed: pd.DataFrame,
    predictions: Mapping[str, Mapping[str, np.ndarray]],
    path: str | Path,
    coefficients: Sequence[str] = ("Cx", "CN", "Cm", "Cy", "Cl", "Cn"),
) -> Path:
    """Fig. 5: measured coefficients against time with each model's estimate.

    ``predictions`` maps model label (``"FLM"``, ``"FFNN"``) to coefficient -> array ``(T,)``
    aligned with the rows of ``processed``; coefficients a label lacks are not drawn for it.
    """
    _require(processed, ["t", *coefficients], "coefficient_histories")
    t = processed["t"].to_numpy()
    for label, by_coefficient in predictions.items():
        for coefficient, values in by_coefficient.items():
            if len(values) != len(t):
                raise ValueError(
                    f"coefficient_histories: {label} {coefficient} has {len(values)} values, the table {len(t)} rows"
                )
    n_rows = math.ceil(len(coefficients) / 2)
    figure = Figure(figsize=(10.0, 2.4 * n_rows + 0.6), layout="constrained")
    axes = np.atleast_1d(figure.subplots(n_rows, 2, sharex=True)).reshape(-1)
    for ax, coefficient in zip(axes, coefficients):
        ax.plot(t, processed[coefficient], color="k", linewidth=1.0, label="measured")
        for label, by_coefficient in predictions.items():
            if coefficient in by_coefficient:
                style = _MODEL_STYLES.get(label, {})
                ax.plot(t, by_coefficient[coefficient], linewidth=1.2, label=label, **style)
        ax.set_ylabel(_COEFFICIENT_LABELS.get(coefficient, coefficient) + " [-]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", framealpha=0.8, fontsize=8)
    for ax in axes[len(coefficients):]:
        ax.set_visible(False)
    # the lowest visible panel of each column carries the time axis
    for column in (0, 1):
        in_column = range(column, len(coefficients), 2)
        if len(in_column):
            axes[in_column[-1]].set_xlabel("t [s]")
            axes[in_column[-1]].xaxis.set_tick_params(labelbottom=True)
    figure.suptitle("Aerodynamic coefficients: flight data and models")
    return _save(figure, path)


def _derivative_unit(name: str) -> str:
    # an oscillatory derivative (e.g. Cnr_osc) has the unit of its static counterpart
    spec = derivative_spec(name.removesuffix("_osc"))
    if spec.reference == "none":
        return "[1/rad]" if spec.input not in ("mach", "hdot", "h", "h_b", "k1", "k2") else f"[per {spec.input}]"
    length = "cbar" if spec.reference == "cbar" else "b"
    return f"[per {spec.input} {length}/2V]"


def derivative_histories(
    histories: pd.DataFrame,
    names: Sequence[str],
    path: str | Path,
    *,
    title: str = "Derivatives along the flight path",
    label: str = "FLM",
    truth: pd.DataFrame | None = None,
    touchdown: float | None = None,
) -> Path:
    """Figs. 6-7: derivative time histories from :func:`derivatives_along_path`, with bands.

    ``histories`` has ``t`` and per name ``NAME`` (and ``NAME_lower``/``NAME_upper`` where an
    ensemble gave a band); ``label`` names the model. ``truth`` (optional) has ``t`` and some of
    the names: drawn as points. ``touchdown`` [s], if given, is marked by a vertical line.
    """
    _require(histories, ["t", *names], "derivative_histories")
    t = histories["t"].to_numpy()
    figure = Figure(figsize=(8.0, 1.9 * len(names) + 0.8), layout="constrained")
    axes = np.atleast_1d(figure.subplots(len(names), 1, sharex=True))
    for ax, name in zip(axes, names):
        if f"{name}_lower" in histories.columns and f"{name}_upper" in histories.columns:
            ax.fill_between(t, histories[f"{name}_lower"], histories[f"{name}_upper"], color="tab:blue",
                            alpha=0.25, linewidth=0, label="ensemble band")
        ax.plot(t, histories[name], color="tab:blue", linewidth=1.2, label=label)
        if truth is not None and name in truth.columns:
            ax.plot(truth["t"], truth[name], "k.", markersize=4, label="truth")
        ax.axhline(0.0, color="0.5", linewidth=0.6)
        if touchdown is not None:
            ax.axvline(touchdown, color="k", linestyle="--", linewidth=0.8, label="touchdown")
        ax.set_ylabel(f"{name}\n{_derivative_unit(name)}", fontsize=9)
        ax.grid(True, alpha=0.3)
    handles: dict[str, object] = {}
    for ax in axes:
        for handle, text in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(text, handle)
    axes[0].legend(list(handles.values()), list(handles), loc="upper left", framealpha=0.8, fontsize=8)
    axes[-1].set_xlabel("t [s]")
    figure.suptitle(title)
    return _save(figure, path)


def ground_effect_curves(
    table: pd.DataFrame,
    quantities: Sequence[str],
    path: str | Path,
    *,
    title: str = "Ground effect at alpha = 3 deg",
) -> Path:
    """Figs. 8-10: each quantity (e.g. ``"CN"``, ``"CNa_osc"``) against ``h_b`` for the four cases.

    ``table`` is the output of :func:`neurofuzzy.analysis.ground_effect` (``case``, ``h_b``, ...);
    ``NAME_lower``/``NAME_upper`` columns, where present, are drawn as shaded bands.
    """
    _require(table, ["case", "h_b", *quantities], "ground_effect_curves")
    figure = Figure(figsize=(5.0 * len(quantities), 4.0), layout="constrained")
    axes = np.atleast_1d(figure.subplots(1, len(quantities)))
    units = {"CN": "[-]", "Cm": "[-]", "CNa_osc": "[1/rad]", "Cma_osc": "[1/rad]", "Cmde": "[1/rad]"}
    for ax, quantity in zip(axes, quantities):
        for case in GROUND_EFFECT_CASES:
            rows = table[table["case"] == case]
            if not rows.empty:
                ax.plot(rows["h_b"], rows[quantity], label=case, **_CASE_STYLES[case])
                if f"{quantity}_lower" in rows.columns and f"{quantity}_upper" in rows.columns:
                    ax.fill_between(rows["h_b"], rows[f"{quantity}_lower"], rows[f"{quantity}_upper"],
                                    color=_CASE_STYLES[case]["color"], alpha=0.15, linewidth=0)
        ax.set_xlabel("h/b [-]")
        ax.set_ylabel(f"{quantity} {units.get(quantity, '')}")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    figure.suptitle(title)
    return _save(figure, path)


def hysteresis_loops(loops: Sequence[HysteresisLoop], path: str | Path) -> Path:
    """Fig. 11: coefficient against sideslip [deg] for each loop; one panel per coefficient.

    Arrows mark the direction of travel; the legend gives k2, the direction and C_beta_dot.
    """
    if not loops:
        raise ValueError("hysteresis_loops: no loops to draw")
    coefficients = list(dict.fromkeys(loop.coefficient for loop in loops))
    figure = Figure(figsize=(6.0 * len(coefficients), 4.8), layout="constrained")
    axes = np.atleast_1d(figure.subplots(1, len(coefficients)))
    k2_values = sorted({loop.k2 for loop in loops})
    colors = {k2: f"C{i}" for i, k2 in enumerate(k2_values)}
    for ax, coefficient in zip(axes, coefficients):
        for loop in (lp for lp in loops if lp.coefficient == coefficient):
            beta = np.append(loop.beta, loop.beta[0]) * DEG_PER_RAD
            value = np.append(loop.value, loop.value[0])
            label = (f"mean {loop.beta_mean * DEG_PER_RAD:+.0f} deg, k2={loop.k2:g}: {loop.direction}, "
                     f"{_DERIVATIVE_PREFIX.get(coefficient, coefficient)}bdot={loop.damping:+.3g}")
            ax.plot(beta, value, color=colors[loop.k2], linewidth=1.2, label=label)
            i = len(loop.beta) // 8
            ax.annotate("", xy=(beta[i + 1], value[i + 1]), xytext=(beta[i], value[i]),
                        arrowprops={"arrowstyle": "->", "color": colors[loop.k2]})
        ax.set_xlabel("beta [deg]")
        ax.set_ylabel(f"{_COEFFICIENT_LABELS.get(coefficient, coefficient)} [-]")
        ax.set_title(f"{coefficient} in pure sideslip")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=7)
    figure.suptitle("Hysteresis loops, beta = beta_mean + beta_A sin(wt)")
    return _save(figure, path)


def windshear_history(
    state: pd.DataFrame,
    hazard: pd.DataFrame,
    path: str | Path,
    *,
    truth: pd.DataFrame | None = None,
    threshold: float = 0.13,
) -> Path:
    """Fig. 12: head wind and crosswind, downdraft, and the F factor with its 1-km average.

    ``state``: ``t``, ``W_x`` (head wind), ``W_y`` (crosswind), ``W_z`` (downdraft) [m/s];
    ``hazard``: ``t``, ``F``, ``F_bar`` (from :func:`neurofuzzy.analysis.hazard_table`);
    ``truth`` (optional): the hazard table of the true wind, its ``F_bar`` drawn dashed;
    ``threshold``: the F-factor threshold line (paper: 0.13).
    """
    _require(state, ["t", "W_x", "W_y", "W_z"], "windshear_history")
    _require(hazard, ["t", "F", "F_bar"], "windshear_history")
    if truth is not None:
        _require(truth, ["t", "F_bar"], "windshear_history (truth)")
    figure = Figure(figsize=(8.0, 7.0), layout="constrained")
    axes = figure.subplots(3, 1, sharex=True)
    axes[0].plot(state["t"], state["W_x"], label="head wind W_x")
    axes[0].plot(state["t"], state["W_y"], label="crosswind W_y")
    axes[0].set_ylabel("wind [m/s]")
    axes[1].plot(state["t"], state["W_z"], color="tab:purple", label="downdraft W_z")
    axes[1].set_ylabel("W_z [m/s]")
    axes[2].plot(hazard["t"], hazard["F"], color="0.6", linewidth=0.8, label="F (Eq. 11)")
    axes[2].plot(hazard["t"], hazard["F_bar"], color="tab:red", label="1-km average F (Eq. 12)")
    if truth is not None:
        axes[2].plot(truth["t"], truth["F_bar"], "k--", linewidth=1.0, label="1-km average F, true wind")
    axes[2].axhline(threshold, color="k", linestyle=":", label=f"threshold {threshold:g}")
    axes[2].set_ylabel("F [-]")
    axes[2].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", framealpha=0.8, fontsize=8)
    figure.suptitle("Wind along the flight path and windshear hazard")
    return _save(figure, path)
