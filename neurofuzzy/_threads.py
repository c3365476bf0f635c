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
from collections.abc import Iterator

__all__ = ["torch_threads"]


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
