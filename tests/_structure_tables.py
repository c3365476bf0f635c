"""Synthetic tables whose structure is known, for the structure search (tests and bench)."""

import itertools
import math

import numpy as np
import pandas as pd

#: Inputs of ``known_structure`` that carry a nonlinear effect (and so need membership functions).
NONLINEAR = ("x2", "x6", "x11")
#: Inputs that enter only linearly, and pure-noise inputs (no effect at all).
LINEAR = ("x0", "x1", "x3", "x4")
NOISE = ("x5", "x7", "x8", "x9", "x10", "x12")


def known_structure(x: np.ndarray) -> np.ndarray:
    """``y (n,)`` of 13 inputs ``x (n, 13)`` in [0, 1]: linear in x0, x1, x3, x4; an odd effect
    of x2 (a tanh about the middle of its range, on which one more membership function gains
    nothing), an even one of x6 (a cosine period), an interaction of x11 (odd) with x2; nothing
    of x5, x7, x8, x9, x10, x12."""
    return (
        0.5 * x[:, 0] - 0.3 * x[:, 1] + 0.2 * x[:, 3] + 0.4 * x[:, 4]
        + np.tanh(6.0 * (x[:, 2] - 0.5))
        + 0.5 * np.cos(2.0 * math.pi * x[:, 6])
        + 0.8 * np.sin(2.0 * math.pi * x[:, 11]) * x[:, 2]
    )


def known_table(n: int, seed: int, noise: float = 0.01) -> pd.DataFrame:
    """``n`` rows of ``known_structure`` at independent uniform inputs, plus Gaussian noise."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(0.0, 1.0, size=(n, 13))
    frame = pd.DataFrame(x, columns=[f"x{r}" for r in range(13)])
    frame["y"] = known_structure(x) + noise * rng.standard_normal(n)
    return frame


def grids(inputs, n_cells: int, max_mfs: int, min_cells: int = 1):
    """Every count vector on ``inputs`` (others 1) with ``min_cells`` to ``n_cells`` cells."""
    for counts in itertools.product(range(1, max_mfs + 1), repeat=len(inputs)):
        if min_cells <= math.prod(counts) <= n_cells:
            yield dict(zip(inputs, counts))
