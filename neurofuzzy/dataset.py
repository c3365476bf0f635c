"""A table of samples -> tensors for model fitting: input/target columns, training range, split.

``FlightDataset`` is the one dataset class of the project, the same for the fuzzy-logic model and
the FFNN. It reads a DataFrame or a file (a CSV with a header, or a headerless whitespace- or
comma-separated file such as the Mackey-Glass ones with ``columns=``), validates the columns it
needs, splits the rows into training and validation sets and stores the training range of every
input (``x_min``, ``x_max``), which the models use to scale their inputs.

Flight data are autocorrelated, so the default split holds out contiguous time blocks spread
through the record (DESIGN.md, structure search): the record is cut into ``n_blocks`` equal
segments and one contiguous validation block, ``val_fraction`` of the segment long, is placed at a
seeded position inside each segment. ``split="random"`` draws a random subset instead (it flatters
a model on autocorrelated data); ``split=None`` keeps every row for training (a test file).

Validation (``ValueError`` unless noted; an error about one column is a ``ColumnError`` whose
``column`` names it, so that a caller can name the setting behind that column):

- a file that is not a readable table (empty, binary): the error names the file;
- missing columns: the error lists them and the available ones;
- a needed column whose name appears twice in the header (pandas would read the second as
  ``name.1``) or in a DataFrame;
- NaN or infinite values in an input, the target or the time column: the error names the column
  and the first offending rows (and times); rows are never dropped silently. Select rows
  explicitly with ``rows=`` (a boolean mask, or the name of a boolean column such as ``airborne``);
- an input that is constant on the training rows is an error (its scaling range would be empty
  and it carries no information): remove it from ``inputs``;
- a time column that does not increase strictly (blocks would not be contiguous in time);
- too few training samples for a parameter count: ``check_sample_count(n_parameters)``.
"""

from __future__ import annotations

import csv
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd
import torch
from torch.utils.data import Dataset

__all__ = ["FlightDataset", "ColumnError", "ColumnTypeError", "KNOWN_UNITS"]


class ColumnError(ValueError):
    """A problem with one column of a table (missing, non-numeric, NaN, constant, out of order);
    ``column`` is its name."""

    def __init__(self, message: str, column: str):
        super().__init__(message)
        self.column = column


class ColumnTypeError(ColumnError, TypeError):
    """A column of the wrong kind (a ``rows`` column that is not boolean)."""

# Units of the processed-table columns (docs/interfaces.md, "Processed table"), SI and radians.
KNOWN_UNITS: dict[str, str] = {
    "t": "s",
    "Cx": "-",
    "Cy": "-",
    "CN": "-",
    "Cl": "-",
    "Cm": "-",
    "Cn": "-",
    "mach": "-",
    "qbar": "Pa",
    "V": "m/s",
    "h": "m",
    "h_b": "-",
    "hdot": "m/s",
    "alpha": "rad",
    "alpha_dot": "rad/s",
    "beta": "rad",
    "beta_dot": "rad/s",
    "phi": "rad",
    "p": "rad/s",
    "q": "rad/s",
    "r": "rad/s",
    "de": "rad",
    "da": "rad",
    "dr": "rad",
    "ds": "rad",
    "df": "rad",
    "k1": "-",
    "k2": "-",
}

_SPLITS = ("blocks", "random", None)
_SHOWN_ROWS = 5


def _read_table(table, columns: Sequence[str] | None) -> tuple[pd.DataFrame, str]:
    """Return the table as a DataFrame and a name for error messages (the path or "table")."""
    if isinstance(table, pd.DataFrame):
        if columns is None:
            return table, "table"
        if len(columns) != table.shape[1]:
            raise ValueError(
                f"columns has {len(columns)} names {list(columns)} but the table has "
                f"{table.shape[1]} columns"
            )
        return table.set_axis(list(columns), axis=1), "table"
    if not isinstance(table, (str, Path)):
        raise TypeError(
            f"table must be a pandas DataFrame or a file path, got {type(table).__name__}"
        )
    path = Path(table)
    if not path.is_file():
        raise FileNotFoundError(f"data file {str(path)!r} does not exist")
    try:
        if columns is None:
            return pd.read_csv(path), str(path)
        with path.open() as handle:
            first_line = handle.readline()
        separator = "," if "," in first_line else r"\s+"
        frame = pd.read_csv(path, sep=separator, header=None)
    except ValueError as exc:  # pandas' EmptyDataError and ParserError, UnicodeDecodeError
        raise ValueError(f"{path}: not a readable table ({type(exc).__name__}: {exc})") from exc
    if frame.shape[1] != len(columns):
        raise ValueError(
            f"{path}: the file has {frame.shape[1]} columns but columns= gives "
            f"{len(columns)} names {list(columns)}"
        )
    return frame.set_axis(list(columns), axis=1), str(path)


def _header_names(table, columns: Sequence[str] | None) -> list[str] | None:
    """The column names as written in a CSV file's header, before pandas renames duplicates;
    ``None`` for a DataFrame or a headerless file."""
    if isinstance(table, pd.DataFrame) or columns is not None:
        return None
    with Path(table).open(newline="") as handle:
        return next(csv.reader(handle), [])


def _check_unique(frame: pd.DataFrame, header: list[str] | None, needed, source: str) -> None:
    """Raise naming the first needed column whose name the header or DataFrame holds twice."""
    names = [str(name) for name in (frame.columns if header is None else header)]
    for name in needed:
        if names.count(name) > 1:
            raise ColumnError(
                f"{source}: column {name!r} appears {names.count(name)} times in the "
                f"{'header' if header is not None else 'table'}; which one is meant is "
                "ambiguous: rename or remove the others",
                name,
            )


def _select_rows(frame: pd.DataFrame, rows, source: str) -> pd.DataFrame:
    """Apply ``rows`` (None, a boolean mask of length N, or a boolean column name)."""
    if rows is None:
        return frame
    if isinstance(rows, str):
        if rows not in frame.columns:
            raise ColumnError(
                f"{source}: rows={rows!r} is not a column; available columns: "
                f"{list(frame.columns)}",
                rows,
            )
        mask = frame[rows].to_numpy()
        what = f"column {rows!r}"
    else:
        mask = np.asarray(rows)
        what = "rows mask"
    if mask.dtype != np.bool_:
        values = sorted({str(v) for v in np.unique(mask.astype(str))[:4]}) if mask.size else []
        message = (
            f"{source}: {what} must be boolean (True/False), got dtype {mask.dtype} with values "
            f"such as {values}"
        )
        if isinstance(rows, str):
            raise ColumnTypeError(message, rows)
        raise TypeError(message)
    if mask.shape != (len(frame),):
        raise ValueError(
            f"{source}: {what} has shape {mask.shape}, expected ({len(frame)},) (one per row)"
        )
    return frame.loc[mask]


def _numeric(frame: pd.DataFrame, name: str, source: str) -> np.ndarray:
    """Column ``name`` as float64, ``(N,)``; non-numeric values are an error naming the column."""
    try:
        return frame[name].to_numpy(dtype=np.float64, copy=True)
    except (TypeError, ValueError) as exc:
        raise ColumnError(f"{source}: column {name!r} is not numeric ({exc})", name) from exc


def _check_finite(values: np.ndarray, name: str, frame: pd.DataFrame, times, source: str):
    """Raise naming ``name`` and its first non-finite rows (index labels and times)."""
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size == 0:
        return
    shown = bad[:_SHOWN_ROWS]
    labels = [frame.index[i] for i in shown]
    where = f"rows {labels}"
    if times is not None:
        where += f" (t = {[float(times[i]) for i in shown]})"
    raise ColumnError(
        f"{source}: column {name!r} has {bad.size} NaN/inf value(s), first at {where}; "
        "rows are not dropped silently: clean the data or select rows with rows= "
        "(a boolean mask or column such as 'airborne')",
        name,
    )


def _block_split(n: int, val_fraction: float, n_blocks: int, rng: np.random.Generator):
    """Training and validation row indices of a contiguous-block split of ``n`` ordered rows.

    The rows are cut into ``n_blocks`` near-equal segments; each segment holds one contiguous
    validation block of ``round(val_fraction * segment length)`` rows at a random offset.
    Returns ``(train (n - n_val,), val (n_val,))`` sorted int64 arrays.
    """
    is_val = np.zeros(n, dtype=bool)
    for segment in np.array_split(np.arange(n), n_blocks):
        length = int(round(val_fraction * segment.size))
        if length == 0 or length == segment.size:
            raise ValueError(
                f"split='blocks': a segment of {segment.size} rows (n={n} rows in "
                f"n_blocks={n_blocks}) cannot hold a validation block of val_fraction="
                f"{val_fraction} with training rows left; use fewer blocks or another fraction"
            )
        start = int(rng.integers(0, segment.size - length + 1))
        is_val[segment[start : start + length]] = True
    return np.flatnonzero(~is_val), np.flatnonzero(is_val)


def _random_split(n: int, val_fraction: float, rng: np.random.Generator):
    """Training and validation row indices of a random split; sorted int64 arrays."""
    n_val = int(round(val_fraction * n))
    if n_val == 0 or n_val == n:
        raise ValueError(
            f"split='random': val_fraction={val_fraction} of {n} rows leaves an empty "
            "training or validation set"
        )
    permutation = rng.permutation(n)
    return np.sort(permutation[n_val:]), np.sort(permutation[:n_val])


class FlightDataset(Dataset):
    """Input/target samples of one table, with a train/validation split and the training range.

    Args:
        table: a DataFrame, or the path of a CSV file with a header (or, with ``columns``, of a
            headerless whitespace- or comma-separated file).
        inputs: names of the ``k`` input columns, in the order of the model inputs.
        target: name of the target column.
        columns: names of all columns of a headerless file (or new names for a DataFrame's columns).
        split: ``"blocks"`` (contiguous time blocks), ``"random"``, or ``None`` (all training).
        val_fraction: fraction of the rows held out for validation, in (0, 1).
        n_blocks: number of validation blocks of ``split="blocks"``.
        seed: seed of the block offsets or of the random split.
        units: units of columns (name -> unit); overrides ``KNOWN_UNITS``; others are ``None``.
        time_column: the time column, used (where present) in error messages and to check that
            the rows are in time order; a table without it is taken to be in time order.
        rows: rows to use: a boolean mask ``(N,)`` or the name of a boolean column.
        dtype: dtype of the tensors.
        device: device of ``x``, ``y`` and the ranges (CPU by default; e.g. ``"cuda"``), so the
            fits that read them run there.

    Attributes:
        x: ``(N, k)`` inputs; y: ``(N,)`` target (raw, physical units).
        time: ``(N,)`` times, or ``None`` when the table has no time column.
        row_labels: index labels ``(N,)`` of the used rows in the original table.
        train_index, val_index: ``(N_train,)``, ``(N_val,)`` sorted int64 row indices into ``x``.
        x_min, x_max: ``(k,)`` range of each input over the training rows.
        y_mean, y_std: mean and standard deviation of the target over the training rows (floats).
        units: dict name -> unit (or ``None`` when unknown) of the inputs, target and time.
    """

    def __init__(
        self,
        table,
        inputs: Sequence[str],
        target: str,
        *,
        columns: Sequence[str] | None = None,
        split: str | None = "blocks",
        val_fraction: float = 0.2,
        n_blocks: int = 5,
        seed: int = 0,
        units: Mapping[str, str] | None = None,
        time_column: str | None = "t",
        rows=None,
        dtype: torch.dtype = torch.float64,
        device: torch.device | str | None = None,
    ):
        if isinstance(inputs, str) or not isinstance(inputs, Sequence) or len(inputs) == 0:
            raise TypeError(f"inputs must be a non-empty list of column names, got {inputs!r}")
        inputs = list(inputs)
        duplicated = sorted({name for name in inputs if inputs.count(name) > 1})
        if duplicated:
            raise ValueError(f"inputs names columns more than once: {duplicated}")
        if not isinstance(target, str):
            raise TypeError(f"target must be a column name (str), got {target!r}")
        if target in inputs:
            raise ValueError(f"target {target!r} is also among the inputs {inputs}")
        if split not in _SPLITS:
            raise ValueError(f"Invalid split {split!r}. Must be one of {list(_SPLITS)}")
        if split is not None and not 0.0 < val_fraction < 1.0:
            raise ValueError(f"val_fraction must be in (0, 1), got {val_fraction!r}")
        if split == "blocks" and (not isinstance(n_blocks, int) or n_blocks < 1):
            raise ValueError(f"n_blocks must be a positive integer, got {n_blocks!r}")

        frame, source = _read_table(table, columns)
        needed = inputs + [target]
        missing = [name for name in needed if name not in frame.columns]
        if missing:
            raise ColumnError(
                f"{source}: missing column(s) {missing}; available columns: {list(frame.columns)}",
                missing[0],
            )
        used = needed + [c for c in (rows, time_column) if isinstance(c, str) and c in frame]
        _check_unique(frame, _header_names(table, columns), used, source)
        frame = _select_rows(frame, rows, source)
        if len(frame) == 0:
            raise ValueError(f"{source}: no rows selected")

        times = None
        if time_column is not None and time_column in frame.columns:
            times = _numeric(frame, time_column, source)
            _check_finite(times, time_column, frame, None, source)
            steps = np.diff(times)
            if np.any(steps <= 0):
                first = int(np.flatnonzero(steps <= 0)[0]) + 1
                raise ColumnError(
                    f"{source}: time column {time_column!r} does not increase strictly: row "
                    f"{frame.index[first]} has t = {times[first]} after t = {times[first - 1]}; "
                    "sort the table by time (blocks must be contiguous in time)",
                    time_column,
                )
        values = {}
        for name in needed:
            values[name] = _numeric(frame, name, source)
            _check_finite(values[name], name, frame, times, source)

        n = len(frame)
        rng = np.random.default_rng(seed)
        if split == "blocks":
            train, val = _block_split(n, val_fraction, n_blocks, rng)
        elif split == "random":
            train, val = _random_split(n, val_fraction, rng)
        else:
            train, val = np.arange(n), np.arange(0)

        x = np.stack([values[name] for name in inputs], axis=1)  # (N, k)
        x_train = x[train]  # (N_train, k)
        x_min, x_max = x_train.min(axis=0), x_train.max(axis=0)
        constant = [name for name, lo, hi in zip(inputs, x_min, x_max) if lo == hi]
        if constant:
            shown = {name: float(x_min[inputs.index(name)]) for name in constant}
            raise ColumnError(
                f"{source}: input(s) constant on the {train.size} training rows: {shown}; a "
                "constant input carries no information and has an empty scaling range: remove "
                "it from inputs",
                constant[0],
            )

        self.source = source
        self.inputs = inputs
        self.target = target
        self.time_column = time_column if times is not None else None
        self.split = split
        self.x = torch.as_tensor(x, dtype=dtype, device=device)
        self.y = torch.as_tensor(values[target], dtype=dtype, device=device)
        self.time = None if times is None else torch.as_tensor(times, dtype=dtype)
        self.row_labels = frame.index.to_numpy()
        self.train_index = torch.as_tensor(train, dtype=torch.int64, device=device)
        self.val_index = torch.as_tensor(val, dtype=torch.int64, device=device)
        self.x_min = torch.as_tensor(x_min, dtype=dtype, device=device)
        self.x_max = torch.as_tensor(x_max, dtype=dtype, device=device)
        y_train = values[target][train]
        self.y_mean = float(y_train.mean())
        self.y_std = float(y_train.std())

        given = dict(units or {})
        unknown = [name for name in given if name not in frame.columns]
        if unknown:
            raise ValueError(
                f"{source}: units given for column(s) {unknown} not in the table; "
                f"available columns: {list(frame.columns)}"
            )
        described = needed + ([self.time_column] if self.time_column else [])
        self.units = {name: given.get(name, KNOWN_UNITS.get(name)) for name in described}

    @property
    def n_inputs(self) -> int:
        """Number of inputs ``k``."""
        return len(self.inputs)

    @property
    def n_train(self) -> int:
        """Number of training rows."""
        return int(self.train_index.numel())

    @property
    def n_val(self) -> int:
        """Number of validation rows (0 with ``split=None``)."""
        return int(self.val_index.numel())

    @property
    def envelope(self) -> dict[str, tuple[float, float]]:
        """Training envelope: input name -> ``(min, max)`` over the training rows."""
        return {
            name: (float(lo), float(hi))
            for name, lo, hi in zip(self.inputs, self.x_min.tolist(), self.x_max.tolist())
        }

    def train_tensors(self) -> tuple[torch.Tensor, torch.Tensor]:
        """Training samples ``(x (N_train, k), y (N_train,))``."""
        return self.x[self.train_index], self.y[self.train_index]

    def val_tensors(self) -> tuple[torch.Tensor, torch.Tensor]:
        """Validation samples ``(x (N_val, k), y (N_val,))``; empty with ``split=None``."""
        return self.x[self.val_index], self.y[self.val_index]

    def check_sample_count(self, n_parameters: int) -> None:
        """Raise ``ValueError`` when the training rows are fewer than ``n_parameters``.

        A model with more free parameters than training samples is under-determined: its fit
        interpolates the data and its parameters are not identified.
        """
        if not isinstance(n_parameters, int) or n_parameters < 0:
            raise ValueError(f"n_parameters must be a non-negative integer, got {n_parameters!r}")
        if self.n_train < n_parameters:
            raise ValueError(
                f"{self.source}: {self.n_train} training samples for a model of {n_parameters} "
                f"parameters; at least {n_parameters} are needed (use fewer membership functions "
                "or hidden units, more data, or a smaller val_fraction)"
            )

    def __len__(self) -> int:
        return self.x.shape[0]

    def __getitem__(self, i: int) -> tuple[torch.Tensor, torch.Tensor]:
        """Sample ``i``: ``(x_i (k,), y_i ())``."""
        return self.x[i], self.y[i]

    def __repr__(self) -> str:
        return (
            f"FlightDataset({self.source!r}, inputs={self.inputs}, target={self.target!r}, "
            f"n={len(self)}, n_train={self.n_train}, n_val={self.n_val}, split={self.split!r})"
        )
