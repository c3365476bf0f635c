"""The one style of the project's figures (flight/figures.py, analysis/figures.py).

- time from touchdown on every time axis where the touchdown is known (``time_axis``), the
  touchdown marked by a dashed vertical line at 0 (``mark_touchdown``);
- legends outside the data: above a panel (``legend_above``) or below the whole figure
  (``figure_legend``), each label once;
- the model kind in every title that shows a model (the callers' titles);
- the truth, where a simulated flight gives one, in black (``TRUTH_STYLE``);
- a matplotlib ``Figure`` on the Agg canvas (no pyplot state), written at :data:`DPI` by ``save``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["DPI", "TRUTH_STYLE", "MODEL_STYLES", "time_axis", "mark_touchdown", "legend_above",
           "figure_legend", "save"]

DPI = 110
#: The simulator's truth: black.
TRUTH_STYLE = {"color": "k", "linestyle": "none", "marker": ".", "markersize": 3}
#: Each model kind in its own colour, in every figure.
MODEL_STYLES = {"FLM": {"color": "tab:blue", "linestyle": "-"}, "FFNN": {"color": "tab:orange", "linestyle": "--"}}
_LEGEND_FONT = 8


def time_axis(t, touchdown: float | None) -> tuple[np.ndarray, str]:
    """``(t - touchdown, label)``: time from touchdown [s] where it is known, else the time [s]."""
    t = np.asarray(t, dtype=np.float64)
    if touchdown is not None and np.isfinite(touchdown):
        return t - touchdown, "time from touchdown [s]"
    return t, "time [s]"


def mark_touchdown(ax: Axes, touchdown: float | None, *, label: bool = True) -> None:
    """A dashed vertical line at touchdown (time 0 of :func:`time_axis`), where it is known."""
    if touchdown is not None and np.isfinite(touchdown):
        ax.axvline(0.0, color="k", linestyle="--", linewidth=0.8, label="touchdown" if label else None)


def _unique(axes) -> tuple[list, list[str]]:
    handles: dict[str, object] = {}
    for ax in np.atleast_1d(axes).ravel():
        for handle, text in zip(*ax.get_legend_handles_labels()):
            if not text.startswith("_"):
                handles.setdefault(text, handle)
    return list(handles.values()), list(handles)


def legend_above(ax: Axes, *, ncol: int = 4) -> None:
    """The panel's legend in a row above it, outside the data."""
    handles, labels = _unique(ax)
    if handles:
        ax.legend(handles, labels, loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=ncol,
                  fontsize=_LEGEND_FONT, frameon=False, borderaxespad=0.2, handlelength=2.0)


def figure_legend(figure: Figure, axes, *, ncol: int = 4) -> None:
    """One legend for all ``axes`` below the figure (each label once), outside the data."""
    handles, labels = _unique(axes)
    if handles:
        figure.legend(handles, labels, loc="outside lower center", ncol=min(ncol, len(handles)),
                      fontsize=_LEGEND_FONT, frameon=False)


def save(figure: Figure, path: str | Path) -> Path:
    """Write ``figure`` as a PNG to ``path`` (its folder created); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(figure)
    figure.savefig(path, dpi=DPI)
    return path
