"""One config-driven training run: dataset -> model -> fit -> run folder.

``run(config)`` builds the ``FlightDataset``, runs the structure search (FLM) and the fit the
config asks for, and writes ``<output.runs_dir>/<name>/`` (a numeric suffix ``-2``, ``-3`` ...
when that folder exists):

- ``config.yaml``: the resolved config (every default filled in);
- ``metrics.json``: see :func:`_metrics`;
- ``model.pt``: the model via ``neurofuzzy.save_model``, with the resolved config and the
  metrics in its metadata;
- ``checkpoint.pt``: the state of an iterative fit every ``fit.checkpoint_every`` iterations;
- TensorBoard events (``neurofuzzy.trainer.tensorboard``) and ``prediction.png``.

``run(..., resume=RUN_DIR)`` continues an interrupted iterative fit from ``checkpoint.pt``.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
import yaml
from torch import nn
from tqdm.auto import tqdm

import neurofuzzy as nf
from neurofuzzy._paths import new_run_dir
from neurofuzzy.export import save_model
from neurofuzzy.structure import StructureResult, StructureSearch
from neurofuzzy.trainer.config import ConfigError, RunConfig, config_to_dict, load_config
from neurofuzzy.trainer.tensorboard import RunLogger, flatten_hparams, prediction_figure

__all__ = ["run", "RunResult", "RunInterrupted"]

CHECKPOINT = "checkpoint.pt"
ITERATIVE = ("adam", "lbfgs", "lm")


class RunInterrupted(Exception):
    """Raised inside the fit's callback when ``fit.stop_after`` iterations are done."""


@dataclass
class RunResult:
    """What :func:`run` produced. ``metrics`` is empty and ``interrupted`` true when the fit
    stopped at ``fit.stop_after`` (resume it with ``run(..., resume=run_dir)``)."""

    run_dir: Path
    config: RunConfig
    model: nn.Module | None
    metrics: dict = field(default_factory=dict)
    structure: StructureResult | None = None
    fit: nf.FitResult | None = None
    interrupted: bool = False


def run(config=None, *, overrides: list[str] | None = None, resume=None, progress: bool = False) -> RunResult:
    """Train what ``config`` says; return the model, its metrics and the run folder.

    Args:
        config: a YAML path, a mapping, or a ``RunConfig``; ``data.train``/``data.test`` may be
            DataFrames in the latter two. With ``resume`` it may be ``None``: the run folder's
            ``config.yaml`` is used (give the config again when the data were DataFrames).
        overrides: ``KEY.SUB=VALUE`` strings, as ``--set`` on the command line.
        resume: a run folder whose iterative fit was interrupted; continues from its checkpoint.
        progress: show a tqdm progress bar with ETA for iterative fits (the CLI sets it).
    """
    if resume is not None:
        run_dir = Path(resume)
        if (run_dir / "metrics.json").exists():
            raise ConfigError(f"--resume {str(run_dir)!r}: the run has finished (metrics.json exists)")
        checkpoint = run_dir / CHECKPOINT
        if not checkpoint.is_file():
            raise ConfigError(
                f"--resume {str(run_dir)!r}: no {CHECKPOINT} there; only an interrupted "
                "iterative fit with fit.checkpoint_every set can be resumed"
            )
        cfg = load_config(config if config is not None else run_dir / "config.yaml", overrides)
        for key in ("train", "test"):
            value = getattr(cfg.data, key)
            if isinstance(value, str) and value.startswith("<DataFrame"):
                raise ConfigError(
                    f"data.{key}: the run {str(run_dir)!r} was given a DataFrame ({value}); "
                    "resume it from Python with the same config: run(config, resume=run_dir)"
                )
        state = torch.load(checkpoint, weights_only=True)
    else:
        cfg = load_config(config, overrides)
        run_dir = new_run_dir(Path(cfg.output.runs_dir), cfg.name)
        state = None
    (run_dir / "config.yaml").write_text(yaml.safe_dump(config_to_dict(cfg), sort_keys=False))

    torch.manual_seed(cfg.seed)
    dataset = build_dataset(cfg, cfg.data.train)
    test = None if cfg.data.test is None else build_dataset(cfg, cfg.data.test, split=None)

    logger = None
    if cfg.output.tensorboard:
        purge = None if state is None else int(state["iteration"]) + 1
        logger = RunLogger(run_dir, purge_step=purge)
    try:
        try:
            model, structure, fit = _train(cfg, dataset, run_dir, logger, state, progress)
        except RunInterrupted:
            return RunResult(run_dir, cfg, model=None, interrupted=True)
        metrics = _metrics(model, dataset, test, structure, fit)
        (run_dir / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
        save_model(
            model,
            run_dir / "model.pt",
            {
                "target": dataset.target,
                "units": {k: v for k, v in dataset.units.items() if k in dataset.inputs + [dataset.target]},
                # The rows the model was fitted on: the training rows, or all rows after a
                # cross-validated structure search; both are the model's scaling range.
                "envelope": {
                    name: (lo, hi)
                    for name, lo, hi in zip(dataset.inputs, model.x_min.tolist(), model.x_max.tolist())
                },
                "config": config_to_dict(cfg),
                "metrics": metrics,
            },
        )
        if cfg.output.figure or logger is not None:
            rows, (x_fig, y_fig) = _figure_rows(dataset, test)
            fig = prediction_figure(
                y_fig.cpu().numpy(), _predict(model, x_fig).cpu().numpy(), target=dataset.target, rows=rows
            )
        if cfg.output.figure:
            fig.savefig(run_dir / "prediction.png")
        if logger is not None:
            logger.figure(fig, rows=rows)
            logger.hparams(flatten_hparams(config_to_dict(cfg)), metrics)
    finally:
        if logger is not None:
            logger.close()
    return RunResult(run_dir, cfg, model, metrics, structure, fit)


_CONFIG_SPLIT = object()


def build_dataset(cfg: RunConfig, table, *, split=_CONFIG_SPLIT):
    """The ``FlightDataset`` a run of ``cfg`` fits on: ``table`` (a path or a DataFrame) with the
    config's inputs, target, rows, block split (``split`` overrides it; ``None``: all rows, as for
    a test table), seed and device. Shared by the runner and by callers that refit a run's model
    (ensembles), so both see the same training rows."""
    data = cfg.data
    split = data.split if split is _CONFIG_SPLIT else split
    return nf.FlightDataset(
        table,
        data.inputs,
        data.target,
        columns=data.columns,
        split=split,
        val_fraction=data.val_fraction,
        n_blocks=data.n_blocks,
        seed=cfg.seed,
        time_column=data.time_column,
        rows=data.rows,
        device=cfg.device,
    )


def _train(cfg: RunConfig, dataset, run_dir: Path, logger, state, progress: bool):
    """Build and fit the model; return ``(model, structure_result_or_None, fit_result_or_None)``."""
    method = cfg.fit_method
    structure = None
    fit = None
    if cfg.model.kind == "flm":
        learnable = cfg.model.learnable_peaks or method == "hybrid"
        if cfg.structure.enabled:
            s = cfg.structure
            search = StructureSearch(
                target_r2=s.target_r2,
                min_gain=s.min_gain,
                max_cells=s.max_cells,
                max_mfs=s.max_mfs,
                score=s.score,
                n_folds=s.n_folds,
                ridge=s.ridge,
                n_jobs=s.n_jobs,
                learnable_peaks=learnable,
            )
            structure = search.run(dataset, callback=None if logger is None else logger.structure_step)
            model = structure.model
        else:
            counts = cfg.model.mf_counts
            if isinstance(counts, int):
                counts = [counts] * dataset.n_inputs
            model = nf.FuzzyLogicModel(
                dataset.n_inputs,
                counts,
                x_min=dataset.x_min,
                x_max=dataset.x_max,
                learnable_peaks=learnable,
                input_names=dataset.inputs,
                dtype=cfg.model.dtype or torch.float64,
                device=cfg.device,
            )
            if method == "lstsq":
                fit = nf.fit_least_squares(model, *dataset.train_tensors(), ridge=cfg.fit.ridge)
    else:
        model = nf.FFNN(
            dataset.n_inputs,
            hidden=tuple(cfg.model.hidden),
            activation=cfg.model.activation,
            dropout=cfg.model.dropout,
            x_min=dataset.x_min,
            x_max=dataset.x_max,
            y_mean=dataset.y_mean,
            y_std=dataset.y_std,
            input_names=dataset.inputs,
            dtype=getattr(torch, cfg.model.dtype or "float32"),
            device=cfg.device,
        )
    if method in ITERATIVE or method == "hybrid":
        fit = _fit_iteratively(cfg, model, dataset, run_dir, logger, state, progress)
    return model, structure, fit


def _fit_iteratively(cfg: RunConfig, model, dataset, run_dir: Path, logger, state, progress: bool):
    """``fit_iterative`` (or ``fit_hybrid``) with TensorBoard logging, checkpoints and resume."""
    f = cfg.fit
    dtype = next(model.parameters()).dtype
    cross_validated = cfg.model.kind == "flm" and cfg.structure.enabled and cfg.structure.score == "cv"
    x, y, x_val, y_val = _fit_rows(dataset, cross_validated)
    x, y = x.to(dtype), y.to(dtype)
    if x_val is not None:
        x_val, y_val = x_val.to(dtype), y_val.to(dtype)

    def callback(iteration: int, metrics: dict) -> None:
        if logger is not None:
            logger.iteration(iteration, metrics)
        if f.stop_after is not None and iteration >= f.stop_after:
            raise RunInterrupted(f"fit.stop_after = {f.stop_after} reached")

    def checkpoint(state: dict) -> None:
        # Write then rename, so a kill during the write leaves the previous checkpoint intact.
        partial = run_dir / (CHECKPOINT + ".partial")
        torch.save(state, partial)
        os.replace(partial, run_dir / CHECKPOINT)

    start = 0 if state is None else int(state["iteration"])
    bar = tqdm(total=f.iterations, initial=start, desc=cfg.name, unit="it", disable=not progress)
    try:
        if cfg.fit_method == "hybrid":
            # fit_hybrid takes no progress object and writes no checkpoints.
            def hybrid_callback(iteration: int, metrics: dict) -> None:
                bar.update(1)
                callback(iteration, metrics)

            kwargs = {} if f.lr is None else {"lr": f.lr}
            return nf.fit_hybrid(
                model,
                x,
                y,
                iterations=f.iterations,
                ridge=f.ridge,
                x_val=x_val,
                y_val=y_val,
                callback=hybrid_callback,
                **kwargs,
            )
        return nf.fit_iterative(
            model,
            x,
            y,
            x_val=x_val,
            y_val=y_val,
            method=cfg.fit_method,
            iterations=f.iterations,
            lr=f.lr,
            weight_decay=f.weight_decay,
            batch_size=f.batch_size,
            patience=f.patience,
            seed=cfg.seed,
            callback=callback,
            checkpoint=checkpoint if f.checkpoint_every is not None else None,
            checkpoint_every=f.checkpoint_every,
            resume=state,
            progress=bar,
        )
    finally:
        bar.close()


def _fit_rows(dataset, all_rows: bool):
    """``(x, y, x_val, y_val)`` of a fit: the training and validation rows, or all rows and no
    validation after a cross-validated structure search (``x_val``, ``y_val`` ``None`` then,
    and when the dataset has no validation rows). Shapes ``(N, k)``, ``(N,)``."""
    if all_rows:
        return dataset.x, dataset.y, None, None
    x, y = dataset.train_tensors()
    x_val, y_val = dataset.val_tensors()
    if x_val.shape[0] == 0:
        return x, y, None, None
    return x, y, x_val, y_val


def _predict(model: nn.Module, x: torch.Tensor) -> torch.Tensor:
    """Model output ``(B,)`` in float64 for inputs ``x (B, k)`` of any float dtype."""
    dtype = next(model.parameters()).dtype
    with torch.no_grad():
        return model(x.to(dtype)).to(torch.float64)


def _figure_rows(dataset, test):
    """The rows shown in the prediction figure: the test set, else validation, else training."""
    if test is not None:
        return "test", (test.x, test.y)
    if dataset.n_val > 0:
        return "val", dataset.val_tensors()
    return "train", dataset.train_tensors()


def _metrics(model: nn.Module, dataset, test, structure: StructureResult | None, fit) -> dict:
    """Metrics of the fitted model (Eqs. 5-7).

    ``sse``, ``mse``, ``rmse``, ``r2_train`` on the rows the model was fitted on (the training
    rows; all rows after a structure search with ``score="cv"``); ``r2_val`` on the held-out
    rows: the validation blocks (with ``val_mse``, ``val_rmse``), or the pooled out-of-fold
    R^2 of the cross-validated search; ``validation`` says which (``"blocks"``/``"cv"``);
    ``test_sse``, ``test_mse``, ``test_rmse``, ``test_r2``, ``test_ndei`` (RMSE / population
    standard deviation of the test target) on the test table; ``iterations`` (gradient
    iterations, or least-squares solves where the fit was least squares: one per candidate fit
    of a structure search); ``seconds`` (structure search plus fit); ``n_parameters``; for the
    FLM ``mf_counts`` and ``n_cells``.
    """
    cross_validated = structure is not None and structure.score == "cv"
    x, y, _, _ = _fit_rows(dataset, cross_validated)
    y_hat = _predict(model, x)
    metrics = {
        "sse": nf.sse(y_hat, y).item(),
        "mse": nf.mse(y_hat, y).item(),
        "rmse": math.sqrt(nf.mse(y_hat, y).item()),
        "r2_train": nf.r2_score(y_hat, y).item(),
    }
    if cross_validated:
        metrics["r2_val"] = structure.r2_val
        metrics["validation"] = "cv"
    elif dataset.n_val > 0:
        _, _, x_val, y_val = _fit_rows(dataset, cross_validated)
        y_hat = _predict(model, x_val)
        metrics["val_mse"] = nf.mse(y_hat, y_val).item()
        metrics["val_rmse"] = math.sqrt(metrics["val_mse"])
        metrics["r2_val"] = nf.r2_score(y_hat, y_val).item()
        metrics["validation"] = "blocks"
    if test is not None:
        y_hat = _predict(model, test.x)
        metrics["test_sse"] = nf.sse(y_hat, test.y).item()
        metrics["test_mse"] = nf.mse(y_hat, test.y).item()
        metrics["test_rmse"] = math.sqrt(metrics["test_mse"])
        metrics["test_r2"] = nf.r2_score(y_hat, test.y).item()
        metrics["test_ndei"] = metrics["test_rmse"] / float(np.std(test.y.cpu().numpy()))
    solves = 0 if structure is None else len(structure.history)
    metrics["iterations"] = fit.iterations if fit is not None else solves
    metrics["seconds"] = (0.0 if fit is None else fit.seconds) + (
        0.0 if structure is None else structure.seconds
    )
    metrics["n_parameters"] = sum(p.numel() for p in model.parameters())
    if isinstance(model, nf.FuzzyLogicModel):
        metrics["mf_counts"] = dict(zip(model.input_names, model.mf_counts))
        metrics["n_cells"] = model.n_cells
    return metrics
