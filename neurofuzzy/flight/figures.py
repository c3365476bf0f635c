"""PNG figures of a processed FDR record in the manner of the paper's Figs. 1-3.

- :func:`flight_data_figure` (Fig. 1): time histories of the flight data, measured against
  estimated, the estimated biases, body rates, controls, engine speeds and k1/k2;
- :func:`trajectory_figure` (Fig. 2): the trajectory integrated from the corrected data against
  GPS, with the horizontal and vertical wind along it;
- :func:`heading_figure` (Fig. 3): heading, track angle and rudder.

Each function draws on a matplotlib ``Figure`` with the Agg canvas (no pyplot state), writes the
PNG to ``path`` and returns the path. Times are shown relative to touchdown where it is known
(``record.meta["touchdown_time"]``); angles in degrees, speeds in knots, heights in feet, as in
the paper (the report's units; the tables stay SI). The style is the project's one
(``neurofuzzy._plotting``): legends above their panels, outside the data, touchdown dashed at 0.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from neurofuzzy._plotting import legend_above, mark_touchdown, save, time_axis
from neurofuzzy.flight.atmosphere import G0
from neurofuzzy.flight.frames import body_to_ned
from neurofuzzy.flight.trajectory import trajectory_vs_gps
from neurofuzzy.flight.units import DEG_PER_RAD, FOOT, KNOT

__all__ = ["flight_data_figure", "trajectory_figure", "heading_figure"]

_KT = 1.0 / KNOT  # (m/s) -> kt


def _time_axis(record, t):
    """``(t - t0, label)``: time from touchdown where the record knows it, else the record time."""
    return time_axis(t, record.meta.get("touchdown_time"))


def _channel(record, name, scale=1.0):
    """``(t, values * scale)`` of a recorded channel, or None when it is not recorded."""
    if name not in record:
        return None
    ch = record[name]
    return ch.t, ch.values * scale


def _measured(ax, record, name, scale, shift, label, **style):
    data = _channel(record, name, scale)
    if data is not None:
        ax.plot(data[0] - shift, data[1], linestyle="none", marker=".", markersize=3, label=label, **style)


def flight_data_figure(state: pd.DataFrame, processed: pd.DataFrame, record, path) -> Path:
    """Fig. 1: time histories of the flight data (8 panels).

    Args:
        state: the state table of ``reconstruct`` (``N`` rows).
        processed: the processed table of ``extract_coefficients`` (its own rows and times).
        record: the FDR record (measured channels, dots at their own samples).
        path: PNG file to write.
    """
    t, xlabel = _time_axis(record, state["t"])
    shift = state["t"].iloc[0] - t[0]
    tp = processed["t"].to_numpy() - shift  # the processed rows (the accelerometer's samples by default)
    fig = Figure(figsize=(12, 12), layout="constrained")
    axes = fig.subplots(4, 2, sharex=True).ravel()

    ax = axes[0]
    _measured(ax, record, "alpha", DEG_PER_RAD, shift, r"$\alpha$ vane (measured)", color="tab:blue")
    ax.plot(t, state["alpha"] * DEG_PER_RAD, color="tab:blue", label=r"$\alpha$ estimated")
    ax.plot(t, state["beta"] * DEG_PER_RAD, color="tab:red", label=r"$\beta$ estimated")
    ax.set_ylabel("angle of attack, sideslip [deg]")

    ax = axes[1]
    for name, color in (("theta", "tab:blue"), ("phi", "tab:green")):
        symbol = rf"$\{name}$"
        _measured(ax, record, name, DEG_PER_RAD, shift, f"{symbol} measured", color=color)
        ax.plot(t, state[name] * DEG_PER_RAD, color=color, label=f"{symbol} estimated")
    ax.set_ylabel("pitch, roll angle [deg]")

    ax = axes[2]
    for name, color in (("p", "tab:blue"), ("q", "tab:green"), ("r", "tab:red")):
        ax.plot(t, state[name] * DEG_PER_RAD, color=color, label=f"${name}$ estimated")
    ax.set_ylabel("body rates [deg/s]")

    ax = axes[3]
    for name, color in (("b_ax", "tab:blue"), ("b_ay", "tab:green"), ("b_aN", "tab:red")):
        value = state[name] / G0 * 1000.0
        ax.plot(t, value, color=color, label=f"{name} (mean {value.mean():+.2f})")
    ax.set_ylabel("accelerometer biases [milli-g]")
    ax.axhline(0.0, color="k", linewidth=0.5)
    angles = ", ".join(
        f"{label} {state[name].mean() * DEG_PER_RAD:+.2f} deg" for name, label in (("b_alpha", r"$b_\alpha$"), ("b_psi", r"$b_\psi$"))
    )
    # the angle biases as a line of the legend, not a box over the data
    ax.plot([], [], linestyle="none", label=f"vane, heading biases: {angles}")
    ax.margins(y=0.3)

    ax = axes[4]
    colors = {"de": "tab:blue", "da": "tab:green", "dr": "tab:red", "ds": "tab:purple", "df": "tab:brown"}
    for name, color in colors.items():
        ax.plot(tp, processed[name] * DEG_PER_RAD, color=color, label=rf"$\delta_{name[1]}$")
    ax.set_ylabel("control deflections [deg]")

    ax = axes[5]
    for i, color in ((1, "tab:blue"), (2, "tab:red")):
        for spool, marker in (("N1", "o"), ("N2", "s")):
            data = _channel(record, f"{spool}_{i}")
            if data is not None:
                ax.plot(data[0] - shift, data[1], marker=marker, markersize=3, color=color,
                        linestyle="-" if spool == "N2" else ":", label=f"{spool} engine {i}")
    ax.set_ylabel("engine speeds [%]")

    ax = axes[6]
    ax.plot(tp, processed["k1"], color="tab:blue", label=r"$k_1$")
    ax.plot(tp, processed["k2"], color="tab:red", label=r"$k_2$")
    ax.set_ylabel("reduced frequency [-]")

    ax = axes[7]
    _measured(ax, record, "V_a", _KT, shift, "$V_a$ recorded (CAS)", color="tab:blue")
    ax.plot(t, state["V"] * _KT, color="tab:blue", label="$V$ estimated (TAS)")
    ax.set_ylabel("airspeed [kt]")
    twin = ax.twinx()
    twin.plot(t, state["h"] * (1.0 / FOOT), color="tab:gray", label="$h$ estimated")
    twin.set_ylabel("height above ground [ft]")
    ax.plot([], [], color="tab:gray", label="$h$ estimated (right axis)")

    ground = ~processed["airborne"].to_numpy(dtype=bool)
    for ax in axes:
        if ground.any():
            ax.axvspan(tp[ground][0], tp[-1], color="0.9", zorder=0)
        mark_touchdown(ax, record.meta.get("touchdown_time"), label=False)
        ax.grid(True, alpha=0.3)
        # the bias panel's long last entry goes on a line of its own
        legend_above(ax, ncol=2 if ax is axes[3] else 3)
    for ax in axes[-2:]:
        ax.set_xlabel(xlabel)
    fig.suptitle("Time histories of flight data (shaded: on the ground; touchdown dashed)")
    return save(fig, path)


def trajectory_figure(state: pd.DataFrame, record, path) -> Path:
    """Fig. 2: integrated trajectory against GPS, height, and the wind along the path.

    Args: ``state`` (``reconstruct`` output), ``record`` (``lat``/``lon`` used where recorded),
    ``path`` of the PNG.
    """
    t, xlabel = _time_axis(record, state["t"])
    fig = Figure(figsize=(11, 11), layout="constrained")
    ax_track, ax_height, ax_wind = fig.subplots(3, 1)

    if "lat" in record and "lon" in record:
        table, rms = trajectory_vs_gps(state, record)
        ax_track.plot(table["y_E"], table["x_N"], color="tab:blue", label="integrated (corrected FDR data)")
        ax_track.plot(table["y_E_gps"], table["x_N_gps"], linestyle="none", marker=".", markersize=3,
                      color="tab:orange", label=f"GPS (RMS difference {rms:.1f} m)")
        x0 = np.interp(table["t"].iloc[0], state["t"], state["x_N"])
        y0 = np.interp(table["t"].iloc[0], state["t"], state["y_E"])
    else:
        ax_track.plot(state["y_E"], state["x_N"], color="tab:blue", label="integrated (no GPS recorded)")
        x0 = y0 = 0.0
    # horizontal wind along the path (the velocity the air moves with), one arrow every ~10 s
    step = max(1, int(round(10.0 / float(np.median(np.diff(state["t"]))))))
    rows = slice(0, None, step)
    arrows = ax_track.quiver(
        state["y_E"].to_numpy()[rows] - y0, state["x_N"].to_numpy()[rows] - x0,
        state["W_E"].to_numpy()[rows] * _KT, state["W_N"].to_numpy()[rows] * _KT,
        color="tab:green", angles="uv", scale_units="inches", scale=40.0, width=0.003,
    )
    ax_track.quiverkey(arrows, 0.9, 0.08, 20.0, "wind 20 kt", labelpos="N")
    # where the record starts and where the aircraft touches down
    xs, ys = state["x_N"].to_numpy() - x0, state["y_E"].to_numpy() - y0
    ax_track.plot(ys[0], xs[0], marker="o", color="k", linestyle="none", label=f"start ({xlabel.split(' [')[0]} {t[0]:.0f} s)")
    touchdown = record.meta.get("touchdown_time")
    if touchdown is not None and np.isfinite(touchdown):
        ax_track.plot(np.interp(touchdown, state["t"], ys), np.interp(touchdown, state["t"], xs), marker="v",
                      color="tab:red", markersize=8, linestyle="none", label="touchdown")
    else:
        ax_track.plot(ys[-1], xs[-1], marker="s", color="k", linestyle="none", label="end of the record")
    ax_track.set_xlabel("east [m]")
    ax_track.set_ylabel("north [m]")
    ax_track.set_aspect("equal", adjustable="datalim")

    ax_height.plot(t, state["h"] * (1.0 / FOOT), color="tab:blue", label="integrated height of the CG")
    _measured(ax_height, record, "h_radio", (1.0 / FOOT), state["t"].iloc[0] - t[0], "radio altitude (recorded)",
              color="tab:orange")
    ax_height.set_ylabel("height above ground [ft]")
    ax_height.set_xlabel(xlabel)

    ax_wind.plot(t, state["W_x"] * _KT, color="tab:blue", label="$W_x$ head wind")
    ax_wind.plot(t, state["W_y"] * _KT, color="tab:red", label="$W_y$ crosswind from the left")
    ax_wind.plot(t, state["W_z"] * _KT, color="tab:green", label="$W_z$ downdraft")
    ax_wind.set_ylabel("wind, runway axes [kt]")
    ax_wind.set_xlabel(xlabel)
    for ax in (ax_height, ax_wind):
        mark_touchdown(ax, record.meta.get("touchdown_time"))
    for ax in (ax_track, ax_height, ax_wind):
        ax.grid(True, alpha=0.3)
        legend_above(ax, ncol=4)
    fig.suptitle("Flight trajectory with horizontal and vertical wind profiles")
    return save(fig, path)


def heading_figure(state: pd.DataFrame, record, path) -> Path:
    """Fig. 3: heading, track angle and rudder position.

    Args: ``state`` (``reconstruct`` output; ``attrs["runway_heading"]`` drawn where present),
    ``record`` (``psi``, ``drift``, ``dr``), ``path`` of the PNG.
    """
    t, xlabel = _time_axis(record, state["t"])
    shift = state["t"].iloc[0] - t[0]
    fig = Figure(figsize=(11, 7), layout="constrained")
    ax_angle, ax_rudder = fig.subplots(2, 1, sharex=True)

    psi = np.unwrap(state["psi"].to_numpy())
    v_ned = np.einsum(
        "nij,nj->ni", body_to_ned(state["phi"], state["theta"], state["psi"]),
        state[["u", "v", "w"]].to_numpy(),
    )  # (N, 3)
    track = psi + np.angle(np.exp(1j * (np.arctan2(v_ned[:, 1], v_ned[:, 0]) - psi)))
    heading_psi, heading_drift = _channel(record, "psi"), _channel(record, "drift")
    if heading_psi is not None:
        ax_angle.plot(heading_psi[0] - shift, np.degrees(np.unwrap(heading_psi[1])), linestyle="none",
                      marker="o", markersize=3, color="tab:blue", label=r"heading $\psi$ (recorded)")
        if heading_drift is not None:
            recorded_track = np.interp(heading_drift[0], heading_psi[0], np.unwrap(heading_psi[1])) + heading_drift[1]
            ax_angle.plot(heading_drift[0] - shift, np.degrees(recorded_track), linestyle="none", marker="s",
                          markersize=3, color="tab:red", label="track angle (recorded heading + drift)")
    ax_angle.plot(t, psi * DEG_PER_RAD, color="tab:blue", label=r"heading $\psi$ estimated")
    ax_angle.plot(t, track * DEG_PER_RAD, color="tab:red", label="track angle estimated")
    runway = state.attrs.get("runway_heading")
    if runway is not None:
        ax_angle.axhline(np.degrees(runway) % 360.0, color="k", linestyle="--", label="runway heading")
    ax_angle.set_ylabel("heading, track angle [deg true]")

    rudder = _channel(record, "dr", DEG_PER_RAD)
    if rudder is not None:
        ax_rudder.plot(rudder[0] - shift, rudder[1], marker=".", markersize=3, color="tab:purple",
                       label=r"rudder $\delta_r$ (recorded)")
    ax_rudder.set_ylabel("rudder deflection [deg]")
    ax_rudder.set_xlabel(xlabel)
    for ax in (ax_angle, ax_rudder):
        mark_touchdown(ax, record.meta.get("touchdown_time"))
        ax.grid(True, alpha=0.3)
        legend_above(ax, ncol=3)
    fig.suptitle("Time histories of heading, tracking angles and rudder position")
    return save(fig, path)
