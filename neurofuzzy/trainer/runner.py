"""One config-driven training run: dataset -> model -> fit -> run folder.

``run(config)`` builds the ``FlightDataset``, runs the structure search (FLM) and the fit the
config asks for, and writes ``<output.runs_dir>/<name>/`` (a numeric suffix ``-2``, ``-3`` ...
when that folder exists):

- ``config.yaml``: the resolved config (every default filled in);
- ``metrics.json``: see :func:`_metrics`;
- ``model.pt``: the model via ``neurofuzzy.save_model``, with the resolved config and the
  metrics in its metadata;
- ``checkpoint.pt``: the state of an iterative fit every ``fit.checkpoint_every`` iterations;
- TensorBoard events (``neurofuzzy.trainer.tensorboard``) and ``prediction.png``;
- ``FAILED``: only after a failure, one line with the error; the folder keeps what was written
  before it (``config.yaml``, the events, checkpoints) and cannot be resumed. A failed
  ``--resume`` marks nothing: the folder is left as it was (its ``config.yaml`` restored), so a
  resume with a wrong ``--set`` can be retried.

Errors come before the folder where they can: the config is checked (``load_config``) and the
training and test tables are read (:func:`build_dataset`) first, each error a ``ConfigError``
naming the key (``data.inputs[1]: ...``, ``data.target: ...``); then the folder is created and
``config.yaml`` written, so a runs folder that cannot be written fails before any fitting
(``output.runs_dir: ...``). A fit that diverges (``neurofuzzy.training.FitDivergedError``) or
leaves non-finite parameters is a ``ConfigError`` naming ``fit.lr``, and no model is saved.

``run(..., resume=RUN_DIR)`` continues an interrupted iterative fit from ``checkpoint.pt``, with
the folder's ``config.yaml`` (less its ``fit.stop_after``, which stopped the earlier process) or
the config given.
Ctrl-C raises :class:`RunAborted`, which says whether the folder can be resumed.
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
from neurofuzzy._paths import FAILED, mark_failed, new_run_dir
from neurofuzzy.config import ConfigTypeError
from neurofuzzy.dataset import ColumnError
from neurofuzzy.export import save_model
from neurofuzzy.structure import StructureResult, StructureSearch
from neurofuzzy.trainer.config import ConfigError, RunConfig, config_to_dict, load_config
from neurofuzzy.trainer.tensorboard import RunLogger, prediction_figure, run_hparams
from neurofuzzy.training import FitDivergedError

__all__ = ["run", "RunResult", "RunInterrupted", "RunAborted", "build_dataset"]

CHECKPOINT = "checkpoint.pt"
ITERATIVE = ("adam", "lbfgs", "lm", "varpro")


class RunInterrupted(Exception):
    """Raised inside the fit's callback when ``fit.stop_after`` iterations are done."""


class RunAborted(KeyboardInterrupt):
    """Ctrl-C during :func:`run`. ``run_dir``: the run folder; ``resumable``: it holds a
    checkpoint to continue from (``run(..., resume=run_dir)``); otherwise it was marked
    ``FAILED`` (interrupted before the first checkpoint) and the run must start again."""

    def __init__(self, run_dir: Path, resumable: bool):
        super().__init__(f"run {run_dir} interrupted" + ("" if resumable else " before a checkpoint"))
        self.run_dir, self.resumable = run_dir, resumable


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

    Raises:
        ConfigError: naming the key, for the config, the data, the runs folder and a diverged
            fit (see the module docstring); ``FileNotFoundError`` for a missing data file.
        RunAborted: Ctrl-C (a ``KeyboardInterrupt``).
    """
    if resume is not None:
        run_dir = Path(resume)
        cfg, state = _resumable(run_dir, config, overrides)
    else:
        cfg, state = load_config(config, overrides), None

    torch.manual_seed(cfg.seed)
    dataset = build_dataset(cfg, cfg.data.train, key="data.train")
    test = None if cfg.data.test is None else build_dataset(cfg, cfg.data.test, split=None, key="data.test")
    run_dir = _claim_run_dir(cfg) if resume is None else run_dir
    written = run_dir / "config.yaml"
    previous = written.read_text() if resume is not None and written.is_file() else None
    try:
        written.write_text(yaml.safe_dump(config_to_dict(cfg), sort_keys=False))
    except OSError as exc:
        raise ConfigError(f"output.runs_dir: cannot write {written} ({exc})") from exc
    try:
        return _run_in(run_dir, cfg, dataset, test, state, progress)
    except KeyboardInterrupt as exc:
        resumable = (run_dir / CHECKPOINT).is_file()
        if not resumable:
            mark_failed(run_dir, "interrupted (Ctrl-C) before the first checkpoint; nothing to resume")
        raise RunAborted(run_dir, resumable) from exc
    except Exception as exc:
        if resume is None:
            mark_failed(run_dir, _one_line(exc))
        elif previous is not None:
            written.write_text(previous)  # a failed resume leaves the folder as it found it
        raise


def _one_line(exc: BaseException) -> str:
    """``Type: message`` on one line."""
    return f"{type(exc).__name__}: " + " ".join(line.strip() for line in str(exc).splitlines())


def _claim_run_dir(cfg: RunConfig) -> Path:
    """A new run folder ``<output.runs_dir>/<name>[-N]``; ``ConfigError`` naming
    ``output.runs_dir`` where it cannot be created."""
    runs_dir = Path(cfg.output.runs_dir)
    try:
        return new_run_dir(runs_dir, cfg.name)
    except OSError as exc:
        raise ConfigError(
            f"output.runs_dir: cannot create the run folder {str(runs_dir / cfg.name)!r} "
            f"({exc.strerror or exc}); choose a folder that can be written"
        ) from exc


def _resumable(run_dir: Path, config, overrides) -> tuple[RunConfig, dict]:
    """The config and checkpoint state of an interrupted run folder, or a ``ConfigError`` that
    says why it cannot be resumed and what to do instead."""
    where = f"--resume {str(run_dir)!r}"
    new_run = f"start a new run with: python -m train {run_dir / 'config.yaml'}"
    if not run_dir.is_dir():
        raise ConfigError(f"{where}: no such run folder")
    if (run_dir / FAILED).is_file():
        reason = (run_dir / FAILED).read_text().strip()
        raise ConfigError(
            f"{where}: the run failed ({reason}); fix the cause and {new_run}, or delete "
            f"{FAILED} to resume it anyway"
        )
    if (run_dir / "metrics.json").exists():
        raise ConfigError(
            f"{where}: the run has finished (metrics.json and model.pt are written); nothing to "
            f"resume: {new_run} (it gets a new folder)"
        )
    checkpoint = run_dir / CHECKPOINT
    if not checkpoint.is_file():
        raise ConfigError(
            f"{where}: no {CHECKPOINT} there; only an interrupted "
            "iterative fit with fit.checkpoint_every set can be resumed"
        )
    if config is None:
        # the folder's fit.stop_after stopped the process it was given to; the resume runs to
        # the end unless --set gives one again
        cfg = load_config(run_dir / "config.yaml", ["fit.stop_after=null", *(overrides or [])])
    else:
        cfg = load_config(config, overrides)
    for key in ("train", "test"):
        value = getattr(cfg.data, key)
        if isinstance(value, str) and value.startswith("<DataFrame"):
            raise ConfigError(
                f"data.{key}: the run {str(run_dir)!r} was given a DataFrame ({value}); "
                "resume it from Python with the same config: run(config, resume=run_dir)"
            )
    try:
        state = torch.load(checkpoint, weights_only=True)
    except Exception as exc:  # torch raises RuntimeError, OSError, EOFError, UnpicklingError, ...
        raise ConfigError(
            f"{where}: {checkpoint} is not readable, truncated or corrupt ({_one_line(exc)}); {new_run}"
        ) from exc
    if not isinstance(state, dict) or "iteration" not in state or "model" not in state:
        raise ConfigError(f"{where}: {checkpoint} is not a checkpoint of an iterative fit; {new_run}")
    if state.get("method") != cfg.fit_method:
        raise ConfigError(
            f"fit.method: the checkpoint of {str(run_dir)!r} is of method {state.get('method')!r}, "
            f"the config asks for {cfg.fit_method!r}; resume with the run's own method"
        )
    return cfg, state


def _run_in(run_dir: Path, cfg: RunConfig, dataset, test, state, progress: bool) -> RunResult:
    """Train and write the run folder's files (the part of :func:`run` after the folder exists)."""
    logger = None
    if cfg.output.tensorboard:
        purge = None if state is None else int(state["iteration"]) + 1
        logger = RunLogger(run_dir, purge_step=purge)
    try:
        try:
            model, structure, fit = _train(cfg, dataset, run_dir, logger, state, progress)
        except RunInterrupted:
            return RunResult(run_dir, cfg, model=None, interrupted=True)
        _check_fitted(cfg, model)
        metrics = _metrics(model, dataset, test, structure, fit)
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
        # Last of the model's files: its presence says the run has finished.
        (run_dir / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
        if cfg.output.figure or logger is not None:
            rows, (x_fig, y_fig) = _figure_rows(dataset, test, _cross_validated(structure))
            fig = prediction_figure(
                y_fig.cpu().numpy(), _predict(model, x_fig).cpu().numpy(), target=dataset.target, rows=rows,
                kind=cfg.model.kind,
            )
        if cfg.output.figure:
            fig.savefig(run_dir / "prediction.png")
        if logger is not None:
            logger.figure(fig, rows=rows)
            logger.hparams(run_hparams(cfg, metrics), metrics)
    finally:
        if logger is not None:
            logger.close()
    return RunResult(run_dir, cfg, model, metrics, structure, fit)


def _lr_words(cfg: RunConfig, lr: float) -> str:
    return f"fit.lr = {lr:g}" + (" (the method's default)" if cfg.fit.lr is None else "")


def _check_fitted(cfg: RunConfig, model: nn.Module) -> None:
    """``ConfigError`` naming ``fit.lr`` for a fitted model with NaN or infinite parameters
    (``fit_hybrid`` and least squares have no divergence check of their own)."""
    bad = [name for name, p in model.named_parameters() if not bool(torch.isfinite(p).all())]
    if not bad:
        return
    method = cfg.fit_method
    if method == "lstsq":
        raise ConfigError(
            f"fit.ridge: the least-squares fit left non-finite parameters {bad} (an ill-conditioned "
            "solve: a larger fit.ridge or fewer membership functions); no model was saved"
        )
    lr = "the method's default fit.lr" if cfg.fit.lr is None else f"fit.lr = {cfg.fit.lr:g}"
    raise ConfigError(
        f"fit.lr: the {method} fit left NaN or infinite parameters {bad} with {lr}; set a "
        "smaller fit.lr; no model was saved"
    )


_CONFIG_SPLIT = object()


def build_dataset(cfg: RunConfig, table, *, split=_CONFIG_SPLIT, key: str | None = None):
    """The ``FlightDataset`` a run of ``cfg`` fits on: ``table`` (a path or a DataFrame) with the
    config's inputs, target, rows, block split (``split`` overrides it; ``None``: all rows, as for
    a test table), seed and device. Shared by the runner and by callers that refit a run's model
    (ensembles), so both see the same training rows.

    Errors name the config key: a ``ConfigError`` (``ConfigTypeError`` for a non-boolean rows
    column) starting with the key of the column at fault (``data.inputs[1]``, ``data.target``,
    ``data.rows``, ``data.time_column``) or else the table's key ``key`` (default
    ``"data.train"``, or ``"data.test"`` where ``table`` is the config's test table); a
    ``FileNotFoundError`` for a missing file, with the key too.
    """
    data = cfg.data
    split = data.split if split is _CONFIG_SPLIT else split
    if key is None:
        key = "data.test" if table is data.test and table is not data.train else "data.train"
    try:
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
    except FileNotFoundError as exc:
        raise FileNotFoundError(f"{key}: {exc}") from exc
    except (ValueError, TypeError) as exc:
        where = _column_key(data, exc.column, key) if isinstance(exc, ColumnError) else key
        error = ConfigTypeError if isinstance(exc, TypeError) else ConfigError
        raise error(f"{where}: {exc}") from exc


def _column_key(data, column: str, table_key: str) -> str:
    """The config key that names ``column``: ``data.inputs[i]``, ``data.target``, ``data.rows``,
    ``data.time_column``; ``table_key`` for a column the config does not name."""
    if column in data.inputs:
        return f"data.inputs[{data.inputs.index(column)}]"
    for key in ("target", "rows", "time_column"):
        if getattr(data, key) == column:
            return f"data.{key}"
    return table_key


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
                min_rel_gain=s.min_rel_gain,
                max_cells=s.max_cells,
                max_mfs=s.max_mfs,
                score=s.score,
                n_folds=s.n_folds,
                gap=s.gap,
                ridge=s.ridge,
                look_ahead=s.look_ahead,
                n_jobs=s.n_jobs,
                learnable_peaks=learnable,
            )
            structure = search.run(dataset)
            if logger is not None:
                logger.structure_search(structure.history)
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
                if logger is not None:
                    logger.iteration(1, fit.history[0])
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
        fit = _fit_iteratively(cfg, model, dataset, run_dir, logger, state, progress, structure)
    return model, structure, fit


def _fit_iteratively(cfg: RunConfig, model, dataset, run_dir: Path, logger, state, progress: bool,
                     structure: StructureResult | None):
    """``fit_iterative`` (or ``fit_hybrid``) with TensorBoard logging, checkpoints and resume; a
    diverged fit is a ``ConfigError`` naming ``fit.lr``. After a structure search the fit takes
    the rows and (``hybrid``) the ridge the search resolved."""
    f = cfg.fit
    dtype = next(model.parameters()).dtype
    cross_validated = _cross_validated(structure)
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

    if state is not None:
        expected = {k: tuple(v.shape) for k, v in model.state_dict().items()}
        saved = {k: tuple(v.shape) for k, v in state["model"].items()}
        differ = [k for k in sorted(set(saved) | set(expected)) if saved.get(k) != expected.get(k)]
        if differ:
            shown = ", ".join(f"{k} {saved.get(k)} -> {expected.get(k)}" for k in differ[:4])
            raise ConfigError(
                f"--resume {str(run_dir)!r}: the checkpoint's weights do not fit the model the "
                f"config builds ({shown}{', ...' if len(differ) > 4 else ''}: checkpoint -> "
                "config); resume with the run's own model settings"
            )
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
                ridge=f.ridge if structure is None else structure.ridge,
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
    except FitDivergedError as exc:
        raise ConfigError(
            f"fit.lr: the {exc.method} fit diverged at iteration {exc.iteration} ({exc.reason}) "
            f"with {_lr_words(cfg, exc.lr)}; set a smaller one, e.g. --set "
            f"fit.lr={exc.suggested_lr:g}; no model was saved"
        ) from exc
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


def _cross_validated(structure: StructureResult | None) -> bool:
    """Whether the model was fitted on all rows (a structure search scored by ``cv``)."""
    return structure is not None and structure.score == "cv"


def _figure_rows(dataset, test, all_rows: bool):
    """The rows shown in the prediction figure and their label: the test set, else the
    validation blocks, else the rows the model was fitted on (``"in-sample"``, all rows, when ``all_rows``:
    after a cross-validated search the validation blocks are in-sample too)."""
    if test is not None:
        return "test", (test.x, test.y)
    if all_rows:
        return "in-sample", (dataset.x, dataset.y)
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
    cross_validated = _cross_validated(structure)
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
