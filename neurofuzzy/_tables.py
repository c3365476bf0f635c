"""Checks of the tables that enter a function (the columns it needs, present and finite), and
what several modules read off the processed table."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd


def require_columns(table: pd.DataFrame, columns: Sequence[str], what: str) -> None:
    """Raise ``ValueError`` naming the columns of ``columns`` that ``table`` lacks."""
    missing = [c for c in columns if c not in table.columns]
    if missing:
        raise ValueError(f"{what}: missing column(s) {missing}; needs {list(columns)}")


def require_finite(table: pd.DataFrame, columns: Sequence[str], what: str) -> None:
    """Raise ``ValueError`` naming the first column of ``columns`` with a NaN/inf, and its row."""
    for c in columns:
        values = table[c].to_numpy(dtype=float)
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise ValueError(f"{what}: column {c!r} has {bad.size} NaN/inf value(s), first at row {bad[0]} "
                             f"({values[bad[0]]!r}); rows are not dropped silently")


def first_ground_time(processed: pd.DataFrame) -> float | None:
    """The time [s] of the processed table's first row on the ground (``airborne`` false), or
    ``None`` where the table has no ``airborne`` column or every row is airborne."""
    if "airborne" not in processed.columns:
        return None
    on = processed["airborne"].astype(bool).to_numpy()
    return None if on.all() else float(processed["t"].iloc[int(np.argmax(~on))])
