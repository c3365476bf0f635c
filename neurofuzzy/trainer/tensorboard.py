"""TensorBoard events of a run: the fit's curves, the structure search, the figure, the hparams.

TensorBoard's default tab (Time Series) groups the tags by their part before the first ``/``,
sorts the groups by name and opens the first two: here ``fit`` (the curves), ``prediction`` (the
figures), then ``structure`` (the functions per input) and ``summary`` (the final metrics, one
point each).

- ``fit/loss``, ``fit/loss_val``, ``fit/r2_train``, ``fit/r2_val`` (Eqs. 6-7): one point per
  iteration of an iterative or hybrid fit (step = iteration, from 1); the least-squares solve of
  a fixed FLM structure is one point at step 1.
- ``fit/structure/...``: one point per fit of the structure search, step = the fit's index in
  ``StructureResult.history`` (0: the all-ones start), so a search that accepts one step still
  draws a curve over the candidates it tried. ``r2_train``, ``r2_val``, ``n_cells`` and
  ``n_parameters`` are those of the structure accepted by that fit (a staircase);
  ``candidate/r2_train`` and ``candidate/r2_val`` those of the fitted candidate itself; the
  text ``mf_counts`` at each accepted fit.
- ``prediction/<rows>``: predicted against measured target (:func:`prediction_figure`).
- ``structure/mfs/<input>``: the functions per input of the accepted structure, the same steps
  (a group of their own: one card per input).
- ``summary/<metric>``: the :data:`METRICS` of the run's ``metrics.json``.

The hparams table has one trial per run folder (its path under ``--logdir``); its columns are
:data:`HPARAMS` and :data:`METRICS`, the same for every run, since TensorBoard takes the column
list from one run. TensorBoard shows five hparams and five metrics at first, the hparams marked
as differing first: :data:`KEY_HPARAMS` are marked, the columns that tell one run from another.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator
from tensorboard.compat.proto.summary_pb2 import Summary
from tensorboard.plugins.hparams import api_pb2, metadata, plugin_data_pb2
from torch.utils.tensorboard import SummaryWriter

from neurofuzzy.trainer.config import RunConfig, config_to_dict

__all__ = ["RunLogger", "prediction_figure", "run_hparams", "HPARAMS", "KEY_HPARAMS", "METRICS"]

#: The hparams columns that tell runs apart, shown first.
KEY_HPARAMS = ("model.kind", "fit.method", "data.target", "data.inputs", "mf_counts")
#: Every hparams column, in the order of :func:`run_hparams`.
HPARAMS = KEY_HPARAMS + ("model.hidden", "validation", "fit.iterations", "fit.lr", "fit.ridge",
                         "seed", "name", "data.train")
#: The hparams of :data:`HPARAMS` that are numbers (the others are strings).
_NUMERIC_HPARAMS = frozenset({"fit.iterations", "fit.lr", "fit.ridge", "seed"})
#: The metric columns: key of the run's ``metrics.json`` -> column title; the first five are
#: shown at first.
METRICS = {"r2_val": "R^2 val", "r2_train": "R^2 train", "seconds": "seconds", "test_rmse": "RMSE test",
           "n_parameters": "parameters", "rmse": "RMSE train", "val_rmse": "RMSE val",
           "test_r2": "R^2 test", "test_ndei": "NDEI test", "n_cells": "cells", "iterations": "iterations"}


def run_hparams(cfg: RunConfig, metrics: dict) -> dict[str, str | float]:
    """The hparams of a finished run: :data:`HPARAMS` -> value, left out where they do not apply
    (``mf_counts`` and ``fit.ridge`` of an FFNN, ``model.hidden`` of an FLM, ``fit.iterations``
    of a least-squares fit, ``fit.lr`` left to the method's default, ``validation`` without
    held-out rows). ``mf_counts`` is the fitted structure in :func:`_structure_words`."""
    method = cfg.fit_method
    values: dict[str, str | float | None] = {
        "model.kind": cfg.model.kind,
        "fit.method": method,
        "data.target": cfg.data.target,
        "data.inputs": ", ".join(cfg.data.inputs),
        "mf_counts": None,
        "model.hidden": None,
        "validation": metrics.get("validation"),
        "fit.iterations": None if method == "lstsq" else float(cfg.fit.iterations),
        "fit.lr": cfg.fit.lr,
        "fit.ridge": None,
        "seed": float(cfg.seed),
        "name": cfg.name,
        "data.train": str(config_to_dict(cfg)["data"]["train"]),
    }
    if cfg.model.kind == "flm":
        values["mf_counts"] = _structure_words(metrics["mf_counts"])
        values["fit.ridge"] = cfg.fit.ridge
    else:
        values["model.hidden"] = "-".join(map(str, cfg.model.hidden)) + f" {cfg.model.activation}"
    return {key: values[key] for key in HPARAMS if values[key] is not None}


def _structure_words(mf_counts: dict[str, int]) -> str:
    """``{"alpha": 3, "q": 2, "de": 1}`` -> ``"alpha=3, q=2, others 1"``: the grown inputs first
    in a table cell that TensorBoard cuts after a few words (``"all 1"``: a linear model)."""
    grown = [f"{name}={count}" for name, count in mf_counts.items() if count > 1]
    if not grown:
        return "all 1"
    return ", ".join(grown + (["others 1"] if len(grown) < len(mf_counts) else []))


def prediction_figure(y: np.ndarray, y_hat: np.ndarray, *, target: str, rows: str, kind: str) -> Figure:
    """Scatter of predicted ``y_hat (m,)`` against measured ``y (m,)`` with the identity line;
    the title names the model ``kind`` (``"flm"``, ``"ffnn"``), the target and the rows."""
    fig = Figure(figsize=(5.0, 5.0), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.scatter(y, y_hat, s=6, alpha=0.6, label=f"{rows} rows")
    low = float(min(y.min(), y_hat.min()))
    high = float(max(y.max(), y_hat.max()))
    ax.plot([low, high], [low, high], color="black", linewidth=0.8, label="predicted = measured")
    rmse = math.sqrt(float(np.mean((y_hat - y) ** 2)))
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(MaxNLocator(nbins=5))
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(f"measured {target}")
    ax.set_ylabel(f"predicted {target}")
    ax.set_title(f"{kind.upper()} {target}, {rows} rows: RMSE {rmse:.3g}")
    ax.legend(loc="upper left")
    fig.tight_layout()
    return fig


class RunLogger:
    """Writes the run's TensorBoard events into ``log_dir`` (module docstring: the tags).

    ``purge_step``: when resuming, events at and after this step left by the interrupted
    process are discarded so the curves do not double back.
    """

    def __init__(self, log_dir: Path, *, purge_step: int | None = None) -> None:
        self.log_dir = Path(log_dir)
        self.writer = SummaryWriter(log_dir=str(self.log_dir), purge_step=purge_step)

    def iteration(self, iteration: int, metrics: dict) -> None:
        """Log ``loss``, ``loss_val``, ``r2_train``, ``r2_val`` (where present) of one fit iteration."""
        for key in ("loss", "loss_val", "r2_train", "r2_val"):
            if metrics.get(key) is not None:
                self.writer.add_scalar(f"fit/{key}", float(metrics[key]), iteration)

    def structure_search(self, history: list[dict]) -> None:
        """Log a finished search's ``StructureResult.history``, one step per fit (module docstring)."""
        accepted = None
        for step, row in enumerate(history):
            if row["accepted"]:
                accepted = row
                counts = ", ".join(f"{name}: {count}" for name, count in row["mf_counts"].items())
                self.writer.add_text("fit/structure/mf_counts", counts, step)
            for key in ("r2_train", "r2_val"):
                if row[key] is not None:
                    self.writer.add_scalar(f"fit/structure/candidate/{key}", row[key], step)
                if accepted[key] is not None:
                    self.writer.add_scalar(f"fit/structure/{key}", accepted[key], step)
            self.writer.add_scalar("fit/structure/n_cells", accepted["n_cells"], step)
            self.writer.add_scalar("fit/structure/n_parameters", accepted["n_parameters"], step)
            for name, count in accepted["mf_counts"].items():
                self.writer.add_scalar(f"structure/mfs/{name}", count, step)

    def figure(self, fig: Figure, *, rows: str, step: int = 0) -> None:
        self.writer.add_figure(f"prediction/{rows}", fig, global_step=step, close=False)

    def hparams(self, hparams: dict[str, str | float], metrics: dict) -> None:
        """The run's trial in the hparams table: ``hparams`` (from :func:`run_hparams`) beside
        the :data:`METRICS` of ``metrics``, which are logged as ``summary/<metric>``."""
        for key in METRICS:
            if isinstance(metrics.get(key), (int, float)) and not isinstance(metrics[key], bool):
                self.writer.add_scalar(f"summary/{key}", float(metrics[key]), 0)
        start = plugin_data_pb2.SessionStartInfo()
        for key, value in hparams.items():
            if isinstance(value, str):
                start.hparams[key].string_value = value
            else:
                start.hparams[key].number_value = float(value)
        experiment = api_pb2.Experiment(
            hparam_infos=[
                api_pb2.HParamInfo(
                    name=key,
                    type=api_pb2.DATA_TYPE_FLOAT64 if key in _NUMERIC_HPARAMS else api_pb2.DATA_TYPE_STRING,
                    differs=key in KEY_HPARAMS,
                )
                for key in HPARAMS
            ],
            metric_infos=[
                api_pb2.MetricInfo(name=api_pb2.MetricName(tag=f"summary/{key}"), display_name=title)
                for key, title in METRICS.items()
            ],
        )
        end = plugin_data_pb2.SessionEndInfo(status=api_pb2.STATUS_SUCCESS)
        for tag, data in (
            (metadata.EXPERIMENT_TAG, plugin_data_pb2.HParamsPluginData(experiment=experiment)),
            (metadata.SESSION_START_INFO_TAG, plugin_data_pb2.HParamsPluginData(session_start_info=start)),
            (metadata.SESSION_END_INFO_TAG, plugin_data_pb2.HParamsPluginData(session_end_info=end)),
        ):
            summary = Summary(value=[Summary.Value(
                tag=tag, metadata=metadata.create_summary_metadata(data), tensor=metadata.NULL_TENSOR
            )])
            self.writer.file_writer.add_summary(summary)

    def close(self) -> None:
        self.writer.close()
