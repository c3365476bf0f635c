"""TensorBoard events of a run: per-iteration losses, structure-search steps, hparams, a figure.

Tags: ``fit/loss``, ``fit/r2_train``, ``fit/r2_val`` per iteration of an iterative fit;
``structure/r2_train``, ``structure/r2_val``, ``structure/n_cells``, ``structure/mfs/<input>``
and the text ``structure/mf_counts`` per accepted structure-search step; the hparams table with
the final metrics; the figure ``prediction/<rows>`` (predicted against measured target).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from torch.utils.tensorboard import SummaryWriter

__all__ = ["RunLogger", "prediction_figure", "flatten_hparams"]


def flatten_hparams(config: dict, prefix: str = "") -> dict:
    """Nested config mapping -> ``{"fit.lr": 0.01, ...}`` of TensorBoard-storable values.

    Lists, mappings at the leaves and ``None`` become strings (TensorBoard's hparams take only
    numbers, strings and booleans).
    """
    flat = {}
    for key, value in config.items():
        name = f"{prefix}{key}"
        # ``model.mf_counts`` is one value (a mapping input -> count), not a config section.
        if isinstance(value, dict) and not name.endswith("mf_counts"):
            flat.update(flatten_hparams(value, prefix=f"{name}."))
        elif isinstance(value, (bool, int, float, str)):
            flat[name] = value
        else:
            flat[name] = str(value)
    return flat


def prediction_figure(y: np.ndarray, y_hat: np.ndarray, *, target: str, rows: str) -> Figure:
    """Scatter of predicted ``y_hat (m,)`` against measured ``y (m,)`` with the identity line."""
    fig = Figure(figsize=(5.0, 5.0), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.scatter(y, y_hat, s=6, alpha=0.6, label=rows)
    low = float(min(y.min(), y_hat.min()))
    high = float(max(y.max(), y_hat.max()))
    ax.plot([low, high], [low, high], color="black", linewidth=0.8, label="y = y_hat")
    rmse = math.sqrt(float(np.mean((y_hat - y) ** 2)))
    ax.set_xlabel(f"measured {target}")
    ax.set_ylabel(f"predicted {target}")
    ax.set_title(f"{target}, {rows} rows: RMSE {rmse:.3g}")
    ax.legend(loc="upper left")
    fig.tight_layout()
    return fig


class RunLogger:
    """Writes the run's TensorBoard events into ``log_dir``.

    ``purge_step``: when resuming, events at and after this step left by the interrupted
    process are discarded so the curves do not double back.
    """

    def __init__(self, log_dir: Path, *, purge_step: int | None = None) -> None:
        self.log_dir = Path(log_dir)
        self.writer = SummaryWriter(log_dir=str(self.log_dir), purge_step=purge_step)

    def iteration(self, iteration: int, metrics: dict) -> None:
        """Log ``loss``, ``r2_train``, ``r2_val`` (where present) of one fit iteration."""
        for key in ("loss", "r2_train", "r2_val"):
            if metrics.get(key) is not None:
                self.writer.add_scalar(f"fit/{key}", float(metrics[key]), iteration)

    def structure_step(self, step: int, best: dict) -> None:
        """Log the accepted candidate (a ``StructureResult.history`` row) of one search step."""
        self.writer.add_scalar("structure/r2_train", best["r2_train"], step)
        if best["r2_val"] is not None:
            self.writer.add_scalar("structure/r2_val", best["r2_val"], step)
        self.writer.add_scalar("structure/n_cells", best["n_cells"], step)
        for name, count in best["mf_counts"].items():
            self.writer.add_scalar(f"structure/mfs/{name}", count, step)
        counts = ", ".join(f"{name}: {count}" for name, count in best["mf_counts"].items())
        self.writer.add_text("structure/mf_counts", counts, step)

    def figure(self, fig: Figure, *, rows: str, step: int = 0) -> None:
        self.writer.add_figure(f"prediction/{rows}", fig, global_step=step, close=False)

    def hparams(self, hparams: dict, metrics: dict) -> None:
        """The hparams table: flattened config beside the final (numeric) metrics."""
        numeric = {
            f"final/{k}": float(v)
            for k, v in metrics.items()
            if isinstance(v, (int, float)) and not isinstance(v, bool)
        }
        self.writer.add_hparams(hparams, numeric, run_name=".")

    def close(self) -> None:
        self.writer.close()
