"""Torch's intra-op threads, chosen from the problem and the cores that are actually free.

Torch's OpenMP workers spin while they wait for work. On a machine whose cores other processes
keep busy that spinning starves the workers and a fit runs many times slower than on one thread
(measured on ``python -m train configs/mackey_glass_ffnn.yaml`` beside two CPU-bound processes on
2 cores: 70.9 s with torch's default threads, 9.5 s on one, 5.9 s idle). The coefficient models
of one flight are small (thousands of rows), where a second thread gains little even when a core
is free; so the default is one thread unless the caller asks for more.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator

__all__ = ["passive_openmp_wait", "torch_threads"]


def passive_openmp_wait() -> None:
    """Make OpenMP workers wait passively unless the user chose otherwise (``OMP_WAIT_POLICY``).

    Spinning workers beside other CPU-bound jobs starve each other (above: a fit 12 times
    slower); passive waiting costs little on an idle machine. It takes effect only when called
    before torch is first imported, so the command-line entry points call it first.
    """
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")


@contextlib.contextmanager
def torch_threads(threads: int | None) -> Iterator[int]:
    """Run the block with ``threads`` intra-op threads (``None``: one), then restore the previous
    setting; yields the number used."""
    import torch

    before = torch.get_num_threads()
    chosen = 1 if threads is None else int(threads)
    if chosen < 1:
        raise ValueError(f"threads: expected a positive integer or None, got {threads!r}")
    torch.set_num_threads(chosen)
    try:
        yield chosen
    finally:
        torch.set_num_threads(before)
