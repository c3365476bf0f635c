"""PNG figures in the manner of the paper's Figs. 1 and 5-12, in the project's one style (``_plotting``).

Each function draws one figure from plain tables, writes it to ``path`` and returns the path.
Times are from touchdown where it is known (``touchdown`` [s] on the tables' clock), angles in
degrees, speeds in knots; derivatives per radian, rate derivatives per ``q cbar/2V``, ``p b/2V``,
``r b/2V`` (the analysis' units). Every title names the model kind (FLM, FFNN) a panel shows;
legends sit outside the data; the truth of a simulated flight is drawn in black where given. The
report's default file names and captions are :data:`neurofuzzy.analysis.report.FIGURE_CAPTIONS`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from neurofuzzy._plotting import (
    MODEL_STYLES,
    TRUTH_STYLE,
    figure_legend,
    legend_above,
    mark_touchdown,
    save,
    time_axis,
)
from neurofuzzy._tables import first_ground_time
from neurofuzzy.analysis.derivatives import derivative_spec
from neurofuzzy.analysis.ground_effect import GROUND_EFFECT_CASES
from neurofuzzy.analysis.hysteresis import HysteresisLoop
from neurofuzzy.flight.units import DEG_PER_RAD, FOOT, KNOT

__all__ = [
    "flight_overview",
    "coefficient_histories",
    "derivative_histories",
    "ground_effect_curves",
    "hysteresis_loops",
    "windshear_history",
    "derivative_label",
]

_KT_PER_MPS = 1.0 / KNOT
_COEFFICIENT_LABELS = {"Cx": "$C_x$", "Cy": "$C_y$", "CN": "$C_N$", "Cl": "$C_l$", "Cm": "$C_m$", "Cn": "$C_n$"}
_DERIVATIVE_PREFIX = {"Cy": "CY"}
#: How an oscillatory derivative is written (Eqs. 8-10).
_OSCILLATORY_LABELS = {"CNa_osc": "(CNa)osc", "Cma_osc": "(Cma)osc", "Cmq_osc": "Cmq + Cmadot",
                       "Cnr_osc": "(Cnr)osc", "CNq_osc": "CNq + CNadot"}
_CASE_STYLES = {
    "static": {"color": "tab:blue", "linestyle": "-"},
    "dynamic": {"color": "tab:red", "linestyle": "--"},
    "static, sideslip": {"color": "tab:green", "linestyle": "-."},
    "dynamic, sideslip": {"color": "tab:purple", "linestyle": ":"},
}
_GROUND_UNITS = {"CN": "[-]", "Cm": "[-]", "CNa_osc": "[1/rad]", "Cma_osc": "[1/rad]", "Cmde": "[1/rad]"}
#: A curve over h/b whose range is below this fraction of its band's width is called flat.
_FLAT_FRACTION = 0.1


def _require(frame: pd.DataFrame, columns: Sequence[str], what: str) -> None:
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise ValueError(f"{what}: the table lacks the column(s) {missing} (it has {list(frame.columns)})")


def derivative_label(name: str) -> str:
    """``"Cmq_osc"`` -> ``"Cmq + Cmadot [per q cbar/2V]"``: the name as the report writes it, and its unit."""
    return f"{_OSCILLATORY_LABELS.get(name, name)} {_derivative_unit(name)}"


def _derivative_unit(name: str) -> str:
    # an oscillatory derivative (e.g. Cnr_osc) has the unit of its static counterpart
    spec = derivative_spec(name.removesuffix("_osc"))
    if spec.reference == "none":
        return "[1/rad]" if spec.input not in ("mach", "hdot", "h", "h_b", "k1", "k2") else f"[per {spec.input}]"
    length = "cbar" if spec.reference == "cbar" else "b"
    return f"[per {spec.input} {length}/2V]"


def flight_overview(processed: pd.DataFrame, path: str | Path, *, touchdown: float | None = None) -> Path:
    """Fig. 1-like overview: ``h``, ``V``, ``alpha``/``beta``, controls ``de``/``da``/``dr`` vs time
    from ``touchdown`` [s] (the first ground row of ``airborne`` where not given)."""
    _require(processed, ["t", "h", "V", "alpha", "beta"], "flight_overview")
    if touchdown is None:
        touchdown = first_ground_time(processed)
    t, xlabel = time_axis(processed["t"], touchdown)
    figure = Figure(figsize=(8.0, 8.5), layout="constrained")
    axes = figure.subplots(4, 1, sharex=True)
    axes[0].plot(t, processed["h"] / FOOT, color="k", label="height of the CG above ground")
    axes[0].set_ylabel("height [ft]")
    axes[1].plot(t, processed["V"] * _KT_PER_MPS, color="k", label="true airspeed")
    axes[1].set_ylabel("airspeed [kt]")
    axes[2].plot(t, processed["alpha"] * DEG_PER_RAD, label="angle of attack alpha")
    axes[2].plot(t, processed["beta"] * DEG_PER_RAD, label="sideslip beta")
    axes[2].set_ylabel("angle [deg]")
    names = {"de": "elevator", "da": "aileron", "dr": "rudder", "ds": "stabilizer", "df": "flap"}
    for name, text in names.items():
        if name in processed.columns:
            axes[3].plot(t, processed[name] * DEG_PER_RAD, label=text)
    axes[3].set_ylabel("deflection [deg]")
    axes[3].set_xlabel(xlabel)
    for ax in axes:
        mark_touchdown(ax, touchdown)
        ax.grid(True, alpha=0.3)
        legend_above(ax, ncol=6)
    figure.suptitle("The flight: height, airspeed, angles and controls")
    return save(figure, path)


def coefficient_histories(
    processed: pd.DataFrame,
    predictions: Mapping[str, Mapping[str, np.ndarray]],
    path: str | Path,
    coefficients: Sequence[str] = ("Cx", "CN", "Cm", "Cy", "Cl", "Cn"),
    *,
    touchdown: float | None = None,
) -> Path:
    """Fig. 5: measured coefficients against time from ``touchdown`` with each model's estimate.

    ``predictions`` maps model label (``"FLM"``, ``"FFNN"``) to coefficient -> array ``(T,)``
    aligned with the rows of ``processed``; coefficients a label lacks are not drawn for it.
    """
    _require(processed, ["t", *coefficients], "coefficient_histories")
    t, xlabel = time_axis(processed["t"], touchdown)
    for label, by_coefficient in predictions.items():
        for coefficient, values in by_coefficient.items():
            if len(values) != len(t):
                raise ValueError(
                    f"coefficient_histories: {label} {coefficient} has {len(values)} values, the table {len(t)} rows"
                )
    n_rows = math.ceil(len(coefficients) / 2)
    figure = Figure(figsize=(10.0, 2.4 * n_rows + 1.0), layout="constrained")
    axes = np.atleast_1d(figure.subplots(n_rows, 2, sharex=True)).reshape(-1)
    for ax, coefficient in zip(axes, coefficients):
        ax.plot(t, processed[coefficient], color="k", linewidth=1.0, label="from the flight data")
        for label, by_coefficient in predictions.items():
            if coefficient in by_coefficient:
                ax.plot(t, by_coefficient[coefficient], linewidth=1.2, label=label, **MODEL_STYLES.get(label, {}))
        ax.set_ylabel(_COEFFICIENT_LABELS.get(coefficient, coefficient) + " [-]")
        ax.grid(True, alpha=0.3)
    for ax in axes[len(coefficients):]:
        ax.set_visible(False)
    # the lowest visible panel of each column carries the time axis
    for column in (0, 1):
        in_column = range(column, len(coefficients), 2)
        if len(in_column):
            axes[in_column[-1]].set_xlabel(xlabel)
            axes[in_column[-1]].xaxis.set_tick_params(labelbottom=True)
    figure_legend(figure, axes[:len(coefficients)])
    figure.suptitle(f"Aerodynamic coefficients: flight data and the {' and '.join(predictions) or 'no'} models")
    return save(figure, path)


def derivative_histories(
    histories: Mapping[str, pd.DataFrame],
    names: Sequence[str],
    path: str | Path,
    *,
    title: str = "Derivatives along the flight path",
    truth: pd.DataFrame | None = None,
    touchdown: float | None = None,
) -> Path:
    """Figs. 6-7: derivative time histories of each model kind, with bands and the truth.

    ``histories`` maps a model label (``"FLM"``, ``"FFNN"``) to a frame with ``t`` and per name
    ``NAME`` (and ``NAME_lower``/``NAME_upper`` where an ensemble gave a band); the first label's
    band is shaded, the others' drawn as thin edges. ``truth`` (optional) has ``t`` and some of
    the names: black points. Times are shown from ``touchdown`` [s] where given; the title ends
    with the model kinds.
    """
    if not histories:
        raise ValueError("derivative_histories: no model's histories given")
    for label, frame in histories.items():
        _require(frame, ["t", *names], f"derivative_histories ({label})")
    figure = Figure(figsize=(8.0, 1.8 * len(names) + 1.2), layout="constrained")
    axes = np.atleast_1d(figure.subplots(len(names), 1, sharex=True))
    xlabel = time_axis([], touchdown)[1]
    for ax, name in zip(axes, names):
        for i, (label, frame) in enumerate(histories.items()):
            t = time_axis(frame["t"], touchdown)[0]
            style = MODEL_STYLES.get(label, {})
            if f"{name}_lower" in frame.columns and f"{name}_upper" in frame.columns:
                lower, upper = frame[f"{name}_lower"], frame[f"{name}_upper"]
                if i == 0:
                    ax.fill_between(t, lower, upper, color=style.get("color"), alpha=0.2, linewidth=0,
                                    label=f"{label} 5-95 % band")
                else:
                    for edge in (lower, upper):
                        ax.plot(t, edge, color=style.get("color"), linewidth=0.6, alpha=0.8,
                                label=f"{label} 5-95 % band")
            ax.plot(t, frame[name], linewidth=1.3, label=label, **style)
        if truth is not None and name in truth.columns:
            ax.plot(time_axis(truth["t"], touchdown)[0], truth[name], label="truth (simulator)", **TRUTH_STYLE)
        mark_touchdown(ax, touchdown)
        ax.set_ylabel(derivative_label(name).replace(" [", "\n["), fontsize=9)
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel(xlabel)
    figure_legend(figure, axes)
    figure.suptitle(f"{title} ({', '.join(histories)})")
    return save(figure, path)


def _flat(rows: pd.DataFrame, quantity: str) -> str | None:
    """A note where the static curve of ``quantity`` does not change over h/b against its band."""
    values = rows[quantity].to_numpy()
    spread = float(np.ptp(values))
    if f"{quantity}_lower" in rows.columns:
        width = float(np.nanmedian(rows[f"{quantity}_upper"] - rows[f"{quantity}_lower"]))
    else:
        width = math.nan
    if not (math.isfinite(width) and width > 0 and spread < _FLAT_FRACTION * width):
        return None
    return (f"no h/b dependence resolved: range {spread:.2g} over h/b,\n"
            f"band {width:.2g} wide (the model is flat in h/b here)")


def ground_effect_curves(
    table: pd.DataFrame,
    quantities: Sequence[str],
    path: str | Path,
    *,
    title: str = "Ground effect at alpha = 3 deg",
    model: str = "FLM",
) -> Path:
    """Figs. 8-10: each quantity (e.g. ``"CN"``, ``"CNa_osc"``) against ``h_b`` for the four cases.

    ``table`` is the output of :func:`neurofuzzy.analysis.ground_effect` (``case``, ``h_b``, ...);
    ``NAME_lower``/``NAME_upper`` columns, where present, give the static case's shaded band (the
    other cases' bands are in the table, not drawn: four overlapping bands hide each other). A
    panel whose static curve varies by less than a tenth of its band's width says so in its
    title. ``model`` names the model kind in the title.
    """
    _require(table, ["case", "h_b", *quantities], "ground_effect_curves")
    figure = Figure(figsize=(5.2 * len(quantities), 4.4), layout="constrained")
    axes = np.atleast_1d(figure.subplots(1, len(quantities)))
    for ax, quantity in zip(axes, quantities):
        for case in GROUND_EFFECT_CASES:
            rows = table[table["case"] == case]
            if rows.empty:
                continue
            ax.plot(rows["h_b"], rows[quantity], label=case, **_CASE_STYLES[case])
            if case == "static" and f"{quantity}_lower" in rows.columns:
                ax.fill_between(rows["h_b"], rows[f"{quantity}_lower"], rows[f"{quantity}_upper"],
                                color=_CASE_STYLES[case]["color"], alpha=0.15, linewidth=0,
                                label="static: 5-95 % band")
            if case == "static":
                note = _flat(rows, quantity)
                if note:
                    ax.set_title(note, fontsize=8)
        ax.set_xlabel("height of the CG over span, h/b [-]")
        ax.set_ylabel(derivative_label(quantity) if quantity.endswith("_osc") or quantity == "Cmde"
                      else f"{quantity} {_GROUND_UNITS.get(quantity, '')}")
        ax.grid(True, alpha=0.3)
    figure_legend(figure, axes, ncol=5)
    figure.suptitle(f"{title} ({model})")
    return save(figure, path)


def _loop_colour(means: Sequence[float], k2_values: Sequence[float], mean: float, k2: float):
    """One colour family per mean sideslip (blues, reds, greens ...), darker with higher k2."""
    from matplotlib import colormaps

    family = ("Blues", "Reds", "Greens", "Purples", "Oranges")[list(means).index(mean) % 5]
    shade = 0.45 + 0.5 * (list(k2_values).index(k2) + 1) / len(k2_values)
    return colormaps[family](shade)


def hysteresis_loops(loops: Sequence[HysteresisLoop], path: str | Path, *, model: str = "FLM") -> Path:
    """Fig. 11: coefficient against sideslip [deg] for each loop; one panel per coefficient.

    A colour family per mean sideslip, darker with higher k2; arrows mark the direction of
    travel; the legend (below) gives the mean, k2, the direction and C_beta_dot. ``model`` names
    the model kind in the title.
    """
    if not loops:
        raise ValueError("hysteresis_loops: no loops to draw")
    coefficients = list(dict.fromkeys(loop.coefficient for loop in loops))
    figure = Figure(figsize=(6.0 * len(coefficients), 6.4), layout="constrained")
    axes = np.atleast_1d(figure.subplots(1, len(coefficients)))
    means = sorted({loop.beta_mean for loop in loops})
    k2_values = sorted({loop.k2 for loop in loops})
    for ax, coefficient in zip(axes, coefficients):
        for loop in (lp for lp in loops if lp.coefficient == coefficient):
            beta = np.append(loop.beta, loop.beta[0]) * DEG_PER_RAD
            value = np.append(loop.value, loop.value[0])
            colour = _loop_colour(means, k2_values, loop.beta_mean, loop.k2)
            label = (f"mean {loop.beta_mean * DEG_PER_RAD:+.0f} deg, k2 = {loop.k2:g}: {loop.direction}, "
                     f"{_DERIVATIVE_PREFIX.get(coefficient, coefficient)}bdot = {loop.damping:+.3g}")
            ax.plot(beta, value, color=colour, linewidth=1.2, label=label)
            i = len(loop.beta) // 8
            ax.annotate("", xy=(beta[i + 1], value[i + 1]), xytext=(beta[i], value[i]),
                        arrowprops={"arrowstyle": "->", "color": colour})
        ax.set_xlabel("sideslip beta [deg]")
        ax.set_ylabel(f"{_COEFFICIENT_LABELS.get(coefficient, coefficient)} [-]")
        ax.set_title(f"{coefficient} in pure sideslip")
        ax.grid(True, alpha=0.3)
        handles, labels = ax.get_legend_handles_labels()
        ax.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.14), fontsize=7, ncol=1,
                  frameon=False)
    figure.suptitle(f"Hysteresis loops in pure sideslip, beta = beta_mean + beta_A sin(wt) ({model})")
    return save(figure, path)


def windshear_history(
    state: pd.DataFrame,
    hazard: pd.DataFrame,
    path: str | Path,
    *,
    truth: pd.DataFrame | None = None,
    truth_hazard: pd.DataFrame | None = None,
    threshold: float = 0.13,
    touchdown: float | None = None,
) -> Path:
    """Fig. 12: head wind and crosswind, downdraft [kt], and the F factor with its 1-km average.

    ``state``: ``t``, ``W_x`` (head wind), ``W_y`` (crosswind), ``W_z`` (downdraft) [m/s];
    ``hazard``: ``t``, ``F``, ``F_bar`` (from :func:`neurofuzzy.analysis.hazard_table`);
    ``truth`` (optional): the true wind (``t``, ``W_x``, ``W_y``, ``W_z`` [m/s]), drawn in black;
    ``truth_hazard`` (optional): the hazard table of the true wind, its ``F_bar`` dashed black;
    ``threshold``: the F-factor threshold line (paper: 0.13); ``touchdown`` [s]: time origin.
    """
    _require(state, ["t", "W_x", "W_y", "W_z"], "windshear_history")
    _require(hazard, ["t", "F", "F_bar"], "windshear_history")
    if truth is not None:
        _require(truth, ["t", "W_x", "W_y", "W_z"], "windshear_history (truth)")
    if truth_hazard is not None:
        _require(truth_hazard, ["t", "F_bar"], "windshear_history (truth hazard)")
    figure = Figure(figsize=(8.0, 8.0), layout="constrained")
    axes = figure.subplots(3, 1, sharex=True)
    t, xlabel = time_axis(state["t"], touchdown)
    axes[0].plot(t, state["W_x"] * _KT_PER_MPS, color="tab:blue", label="head wind W_x, estimated")
    axes[0].plot(t, state["W_y"] * _KT_PER_MPS, color="tab:orange", label="crosswind W_y, estimated")
    axes[0].set_ylabel("wind, runway axes [kt]")
    axes[1].plot(t, state["W_z"] * _KT_PER_MPS, color="tab:purple", label="downdraft W_z, estimated")
    axes[1].set_ylabel("downdraft [kt]")
    if truth is not None:
        tt = time_axis(truth["t"], touchdown)[0]
        axes[0].plot(tt, truth["W_x"] * _KT_PER_MPS, color="k", linewidth=0.8, label="head wind, true")
        axes[0].plot(tt, truth["W_y"] * _KT_PER_MPS, color="k", linewidth=0.8, linestyle=":",
                     label="crosswind, true")
        axes[1].plot(tt, truth["W_z"] * _KT_PER_MPS, color="k", linewidth=0.8, label="downdraft, true")
    th = time_axis(hazard["t"], touchdown)[0]
    axes[2].plot(th, hazard["F"], color="0.65", linewidth=0.8, label="F (Eq. 11)")
    axes[2].plot(th, hazard["F_bar"], color="tab:red", label="1-km average F-bar (Eq. 12)")
    if truth_hazard is not None:
        axes[2].plot(time_axis(truth_hazard["t"], touchdown)[0], truth_hazard["F_bar"], "k--", linewidth=1.0,
                     label="F-bar of the true wind")
    axes[2].axhline(threshold, color="k", linestyle=":", label=f"threshold {threshold:g}")
    axes[2].set_ylabel("F factor [-]")
    axes[2].set_xlabel(xlabel)
    for ax in axes:
        mark_touchdown(ax, touchdown)
        ax.grid(True, alpha=0.3)
        legend_above(ax, ncol=3)
    figure.suptitle("Wind along the flight path and the windshear hazard")
    return save(figure, path)
