"""Test support: broken FDR records made by mutation of valid ones (issue 12).

Every mutant starts from a valid table in file layout (the simulator's FDR table, or the A330
CSV as read by pandas) and changes one thing, as a bad recording or a bad mapping would: a column
recorded in another unit than the mapping says, a spike inside the physical range, a channel
frozen at one value. Tables are copied (``attrs`` kept, so ``read_fdr`` still finds the metadata);
nothing is changed in place. Mapping mutants return a mapping dict for ``read_fdr``.

Columns are file columns (``a_N_g``, ``V_cas_kt``, ``theta_deg``, ...; the A330's ``IAS``,
``PITCH``, ...); times are the file's time column ``t_s``.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pandas as pd

from neurofuzzy.config import read_yaml
from neurofuzzy.flight.units import KNOT, RAD_PER_DEG

REPO_ROOT = Path(__file__).resolve().parents[1]
A330_CSV = REPO_ROOT.parent / "shared" / "data" / "a330-climb" / "a330_climb_fdr.csv"
TIME = "t_s"


def _copy(table: pd.DataFrame) -> pd.DataFrame:
    out = table.copy()
    out.attrs = copy.deepcopy(table.attrs)
    return out


def _sample_rows(table: pd.DataFrame, column: str) -> np.ndarray:
    """Row labels where ``column`` has a sample (the file is NaN between a channel's samples)."""
    if column not in table.columns:
        raise KeyError(f"mutant: column {column!r} is not in the table; columns: {list(table.columns)}")
    return table.index[table[column].notna()].to_numpy()


def scaled(table: pd.DataFrame, column: str, factor: float) -> pd.DataFrame:
    """``column`` multiplied by ``factor``: the channel recorded in another unit than the
    mapping's (``factor = KNOT``: CAS in m/s in a column the mapping reads as kt)."""
    out = _copy(table)
    out[column] = out[column] * factor
    return out


def cas_in_mps(table: pd.DataFrame, column: str = "V_cas_kt") -> pd.DataFrame:
    """Computed airspeed recorded in m/s where the mapping says kt (the issue's 71-kt phantom wind)."""
    return scaled(table, column, KNOT)


def rad_for_deg(table: pd.DataFrame, column: str) -> pd.DataFrame:
    """An angle recorded in rad where the mapping says deg (values 57.3 times too small)."""
    return scaled(table, column, RAD_PER_DEG)


def spike(table: pd.DataFrame, column: str, at: float, value: float, samples: int = 3) -> pd.DataFrame:
    """``samples`` consecutive samples of ``column`` from the first at or after time ``at`` set to
    ``value`` (file unit; e.g. ``a_N_g`` 5.0 for the issue's 5-g spike)."""
    out = _copy(table)
    rows = _sample_rows(out, column)
    first = int(np.searchsorted(out.loc[rows, TIME].to_numpy(), at))
    if first + samples > len(rows):
        raise ValueError(f"mutant spike: {column} has fewer than {samples} samples after t={at}")
    out.loc[rows[first:first + samples], column] = value
    return out


def freeze(table: pd.DataFrame, column: str, start: float | None = None, stop: float | None = None,
           value: float | None = None) -> pd.DataFrame:
    """Every sample of ``column`` with ``start <= t <= stop`` (default the whole record) held at
    ``value`` (default the first such sample): a stuck sensor or surface synchro."""
    out = _copy(table)
    rows = _sample_rows(out, column)
    t = out.loc[rows, TIME].to_numpy()
    inside = rows[(t >= (-math.inf if start is None else start)) & (t <= (math.inf if stop is None else stop))]
    if not len(inside):
        raise ValueError(f"mutant freeze: {column} has no sample between {start} and {stop}")
    out.loc[inside, column] = out.loc[inside[0], column] if value is None else value
    return out


def stuck_tail(table: pd.DataFrame, column: str, seconds: float, value: float) -> pd.DataFrame:
    """The last ``seconds`` of ``column`` stuck at ``value`` (``a_N_g``, 100 s, 1.000 g)."""
    end = float(table[TIME].iloc[-1])
    return freeze(table, column, end - seconds, None, value)


def a330_table() -> pd.DataFrame:
    """The A330 climb CSV as a table (file layout), for mutation."""
    return pd.read_csv(A330_CSV)


def mapping_with_unit(mapping: str, channel: str, unit: str) -> dict:
    """The built-in mapping ``mapping`` (``"a330"``, ``"neurofuzzy"``) as a dict, with
    ``channel``'s unit replaced (``("a330", "V_a", "m/s")``: IAS mapped as m/s)."""
    data = read_yaml(REPO_ROOT / "configs" / "fdr" / f"{mapping}.yaml")
    data["channels"][channel] = {**data["channels"][channel], "unit": unit}
    return data
