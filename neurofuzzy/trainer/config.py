"""Typed schema of a training run config (YAML file, dict, or dataclass).

A config has the sections ``model``, ``data``, ``structure``, ``fit`` and ``output`` beside
``name`` and ``seed``. Every section is a dataclass; :func:`load_config` checks each key and
value against it and raises ``ValueError``/``TypeError`` that name the full key path
(``fit.lr: expected float, got 'abc'``). Unknown keys are errors, not ignored.

Units: the config holds no physical quantity of its own; column units come from the data.
Relative paths in ``data.train``/``data.test`` resolve against the current working directory
of the process (not against the config file), so a config under ``configs/`` names data as
seen from the repository root.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal, Union

import pandas as pd
import torch

from neurofuzzy._paths import check_run_name
from neurofuzzy.config import (ConfigError, ConfigTypeError, apply_overrides, from_mapping, parse_override,
                               read_yaml, to_plain)
from neurofuzzy.ffnn import ACTIVATIONS

__all__ = [
    "ConfigError",
    "ConfigTypeError",
    "ModelConfig",
    "DataConfig",
    "StructureConfig",
    "FitConfig",
    "OutputConfig",
    "RunConfig",
    "load_config",
    "config_to_dict",
    "apply_overrides",
    "parse_override",
]

ModelKind = Literal["flm", "ffnn"]
FitMethod = Literal["lstsq", "hybrid", "adam", "lbfgs", "lm", "varpro"]
#: Fit methods each model kind accepts (the first is its default).
METHODS_BY_KIND: dict[str, tuple[str, ...]] = {
    "flm": ("lstsq", "hybrid", "adam", "lbfgs", "lm"),
    "ffnn": ("varpro", "adam", "lbfgs", "lm"),
}


@dataclass
class ModelConfig:
    """Which model and its constructor options.

    ``mf_counts`` (FLM, used when ``structure.enabled`` is false): one count for every input,
    or a mapping input name -> count, each at least 1. ``hidden`` (positive widths),
    ``activation`` (a name of ``neurofuzzy.ffnn.ACTIVATIONS``), ``dropout`` (in [0, 1)): FFNN.
    ``dtype``: of the model's parameters; ``None`` takes the model's default (float64 for the
    FLM, float32 for the FFNN).
    """

    kind: ModelKind = "flm"
    mf_counts: Union[int, dict[str, int]] = 2
    learnable_peaks: bool = False
    hidden: list[int] = field(default_factory=lambda: [32, 32])
    activation: str = "tanh"
    dropout: float = 0.0
    dtype: Union[Literal["float32", "float64"], None] = None


@dataclass
class DataConfig:
    """Where the table comes from and how it becomes a ``FlightDataset``.

    ``train``/``test``: a CSV or whitespace file (relative paths resolve against the current
    working directory), or a ``pandas.DataFrame`` when the runner is called from Python.
    ``columns``: names for a headerless file. ``rows``: name of a boolean column that selects
    the rows to model (e.g. ``airborne``), applied to train and test tables alike.
    """

    inputs: list[str]
    target: str
    train: Union[str, Path, pd.DataFrame]
    test: Union[str, Path, pd.DataFrame, None] = None
    columns: Union[list[str], None] = None
    rows: Union[str, None] = None
    split: Literal["blocks", "random"] = "blocks"
    val_fraction: float = 0.2
    n_blocks: int = 5
    time_column: str = "t"


@dataclass
class StructureConfig:
    """Options of ``neurofuzzy.StructureSearch`` (FLM only), with its defaults; ``enabled: false``
    fixes ``model.mf_counts`` instead.

    ``score: auto`` picks the held-out score by the table's size (cross-validation up to 1000
    rows, the validation blocks above), ``n_folds``/``gap: null`` take the folds and the gap
    rows from the table's size and autocorrelation, ``ridge: null`` chooses the ridge by
    held-out score: the defaults need no tuning (``neurofuzzy.structure`` docstring). After a
    search the run fits and reports with what the search resolved (``RunResult.structure``:
    its ``score``, ``ridge``, ``n_folds`` and ``gap``): all rows after ``cv``.
    """

    enabled: bool = True
    target_r2: Union[float, None] = None
    min_gain: float = 1e-8
    min_rel_gain: float = 0.01
    max_cells: int = 4096
    max_mfs: int = 8
    score: Literal["auto", "val", "cv", "train"] = "auto"
    n_folds: Union[int, None] = None
    gap: Union[int, None] = None
    ridge: Union[float, None] = None
    look_ahead: int = 2
    n_jobs: Union[int, None] = None


@dataclass
class FitConfig:
    """How the parameters are fitted.

    ``lstsq``: one least-squares solve of the FLM consequents (Eq. 5). ``hybrid``: least
    squares alternating with gradient steps on learnable peaks. ``adam``, ``lbfgs``, ``lm``
    (Levenberg-Marquardt): iterative, for either model. ``varpro`` (the FFNN's default, CPU):
    L-BFGS on the hidden weights with the output layer solved by least squares at every step
    (``neurofuzzy.ffnn``), the fastest FFNN fit measured (``bench/README.md``, issue 15).
    ``checkpoint_every`` writes ``checkpoint.pt`` into the run folder for ``--resume``
    (iterative methods; ``hybrid`` has no checkpoints). ``ridge``: of the least-squares solves
    of a fixed structure (after a structure search, ``lstsq`` keeps the search's fit and
    ``hybrid`` takes the search's ridge). ``lr``: ``None`` takes the method's default.
    ``stop_after`` interrupts the fit after that many iterations as if the process had been
    killed (for testing resume).
    """

    method: Union[FitMethod, None] = None
    iterations: int = 1000
    lr: Union[float, None] = None
    ridge: float = 1e-8
    patience: Union[int, None] = None
    weight_decay: float = 0.0
    batch_size: Union[int, None] = None
    checkpoint_every: Union[int, None] = 100
    stop_after: Union[int, None] = None


@dataclass
class OutputConfig:
    """Where run folders go (relative to the current working directory) and what they hold."""

    runs_dir: str = "runs"
    tensorboard: bool = True
    figure: bool = True


@dataclass
class RunConfig:
    """A whole run: ``name`` names the folder ``<output.runs_dir>/<name>`` (one folder name: no
    path separator, ``.`` or ``..``); ``seed`` (>= 0) seeds torch, the split and the mini-batches;
    ``device`` where the data and the model live and the fit runs (``"cpu"``, ``"cuda"``,
    ``"cuda:1"``, ...)."""

    data: DataConfig
    name: str = "run"
    seed: int = 0
    device: str = "cpu"
    model: ModelConfig = field(default_factory=ModelConfig)
    structure: StructureConfig = field(default_factory=StructureConfig)
    fit: FitConfig = field(default_factory=FitConfig)
    output: OutputConfig = field(default_factory=OutputConfig)

    @property
    def fit_method(self) -> str:
        """``fit.method``, or the model kind's default when the config leaves it out."""
        return self.fit.method or METHODS_BY_KIND[self.model.kind][0]


def _non_finite_floats(value, where: str):
    """``(key path, value)`` of every NaN or infinite float of a config dataclass."""
    for f in dataclasses.fields(value):
        item, path = getattr(value, f.name), f"{where}.{f.name}" if where else f.name
        if dataclasses.is_dataclass(item):
            yield from _non_finite_floats(item, path)
        elif isinstance(item, float) and not math.isfinite(item):
            yield path, item


def _check_model(model: ModelConfig) -> None:
    """The model options' ranges, named by key path (the constructors would not name them)."""
    if model.activation not in ACTIVATIONS:
        raise ConfigError(
            f"model.activation: expected one of {sorted(ACTIVATIONS)!r}, got {model.activation!r}"
        )
    if not 0.0 <= model.dropout < 1.0:
        raise ConfigError(f"model.dropout: expected a probability in [0, 1), got {model.dropout!r}")
    for i, width in enumerate(model.hidden):
        if width < 1:
            raise ConfigError(f"model.hidden[{i}]: expected a positive layer width, got {width!r}")
    counts = model.mf_counts if isinstance(model.mf_counts, dict) else {"": model.mf_counts}
    for name, count in counts.items():
        if count < 1:
            key = f"model.mf_counts.{name}" if name else "model.mf_counts"
            raise ConfigError(f"{key}: expected a positive number of membership functions, got {count!r}")


def _check(config: RunConfig) -> RunConfig:
    """Cross-field rules the types alone do not express."""
    for key, value in _non_finite_floats(config, ""):
        raise ConfigError(f"{key}: expected a finite number, got {value!r}")
    try:
        check_run_name(config.name)
    except ValueError as exc:
        raise ConfigError(
            f"name: expected one folder name (no '/', '\\', '.' or '..'), got {config.name!r}; "
            "the run folder is <output.runs_dir>/<name>: set output.runs_dir to put it elsewhere"
        ) from exc
    if config.seed < 0:
        raise ConfigError(f"seed: expected an integer >= 0, got {config.seed!r}")
    _check_model(config.model)
    methods = METHODS_BY_KIND[config.model.kind]
    if config.fit_method not in methods:
        raise ConfigError(
            f"fit.method: {config.fit_method!r} does not fit model.kind {config.model.kind!r}; "
            f"expected one of {list(methods)!r}"
        )
    if not config.data.inputs:
        raise ConfigError("data.inputs: expected at least one input column, got []")
    if isinstance(config.model.mf_counts, dict):
        unknown = sorted(set(config.model.mf_counts) - set(config.data.inputs))
        missing = [n for n in config.data.inputs if n not in config.model.mf_counts]
        if unknown or missing:
            raise ConfigError(
                f"model.mf_counts: keys must be the inputs {config.data.inputs!r}; "
                f"unknown {unknown!r}, missing {missing!r}"
            )
    positive = {
        "fit.iterations": config.fit.iterations,
        "structure.max_cells": config.structure.max_cells,
        "structure.max_mfs": config.structure.max_mfs,
        "structure.look_ahead": config.structure.look_ahead,
        "data.n_blocks": config.data.n_blocks,
    }
    for key in ("checkpoint_every", "stop_after", "patience", "batch_size"):
        if getattr(config.fit, key) is not None:
            positive[f"fit.{key}"] = getattr(config.fit, key)
    for key in ("n_folds", "n_jobs"):
        if getattr(config.structure, key) is not None:
            positive[f"structure.{key}"] = getattr(config.structure, key)
    for key, value in positive.items():
        if value < 1:
            raise ConfigError(f"{key}: expected a positive integer, got {value!r}")
    if not 0.0 < config.data.val_fraction < 1.0:
        raise ConfigError(f"data.val_fraction: expected a value in (0, 1), got {config.data.val_fraction!r}")
    try:
        device = torch.device(config.device)
    except RuntimeError as exc:
        raise ConfigError(f"device: expected 'cpu', 'cuda' or 'cuda:N', got {config.device!r}") from exc
    if device.type == "cuda" and not torch.cuda.is_available():
        raise ConfigError(f"device: {config.device!r} asked for, but torch sees no CUDA device here")
    if device.type not in ("cpu", "cuda"):
        raise ConfigError(f"device: expected 'cpu', 'cuda' or 'cuda:N', got {config.device!r}")
    if config.fit.lr is not None and config.fit.lr <= 0.0:
        raise ConfigError(f"fit.lr: expected a positive float, got {config.fit.lr!r}")
    for key in ("fit.weight_decay", "fit.ridge", "structure.ridge", "structure.min_gain",
                "structure.gap"):
        section, name = key.split(".")
        value = getattr(getattr(config, section), name)
        if value is not None and value < 0:
            raise ConfigError(f"{key}: expected a number >= 0, got {value!r}")
    if config.structure.target_r2 is not None and not config.structure.target_r2 <= 1.0:
        raise ConfigError(
            f"structure.target_r2: expected an R^2 <= 1 or null, got {config.structure.target_r2!r}"
        )
    if not 0.0 <= config.structure.min_rel_gain < 1.0:
        raise ConfigError(
            f"structure.min_rel_gain: expected a fraction in [0, 1), got {config.structure.min_rel_gain!r}"
        )
    return config


def load_config(source, overrides: list[str] | None = None) -> RunConfig:
    """Resolve ``source`` (a YAML path, a mapping, or a ``RunConfig``) into a checked ``RunConfig``.

    ``overrides``: ``KEY.SUB=VALUE`` strings (as given to ``--set``), applied before the check.
    A YAML file without ``name`` takes the file's stem as the run name.
    """
    if isinstance(source, RunConfig):
        raw = config_to_dict(source, keep_frames=True)
    elif isinstance(source, dict):
        raw = source
    elif isinstance(source, (str, Path)):
        path = Path(source)
        raw = read_yaml(path, "config file")
        raw.setdefault("name", path.stem)
    else:
        raise ConfigTypeError(
            f"config: expected a YAML path, a mapping or a RunConfig, got {type(source).__name__}"
        )
    raw = apply_overrides(raw, overrides or [])
    return _check(from_mapping(RunConfig, raw, ""))


def config_to_dict(config: RunConfig, *, keep_frames: bool = False) -> dict:
    """The config as plain YAML-ready data. A DataFrame in ``data`` becomes a description
    string (``"<DataFrame 500 rows x 5 columns>"``) unless ``keep_frames``; paths become strings."""

    def frame(value):
        if isinstance(value, pd.DataFrame) and not keep_frames:
            return f"<DataFrame {value.shape[0]} rows x {value.shape[1]} columns>"
        return value

    return to_plain(config, frame)
