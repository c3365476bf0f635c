"""Rauch-Tung-Striebel smoother over a stored forward Kalman-filter pass.

Shared by the compatibility check's EKF (:mod:`neurofuzzy.flight.compat`) and the thrust
smoother (:mod:`neurofuzzy.flight.axial_thrust`). With the filtered ``x_k|k, P_k|k``, the
predicted ``x_k+1|k, P_k+1|k`` and the transition ``Phi_k`` from step k to k+1 (Rauch, Tung &
Striebel, AIAA J. 3, 1965; Gelb, *Applied Optimal Estimation*, 1974, sec. 5.4):

    C_k = P_k|k Phi_k^T P_k+1|k^-1
    x_k|N = x_k|k + C_k (x_k+1|N - x_k+1|k)
    P_k|N = P_k|k + C_k (P_k+1|N - P_k+1|k) C_k^T

Memory. The backward pass needs, per step, two ``n x n`` covariances and the ``n x n``
transition: 46 kB per step for the compatibility check's 44 states in float64, 16 steps per
second of record (its multi-rate events), i.e. 0.75 MB per second, 5.4 GB for a 2-h record.
:class:`ForwardHistory` stores the forward pass in segments of ``segment_steps`` and keeps at
most ``max_bytes`` of them; each segment beyond that keeps only a checkpoint (the filter's state
before its first step) and is recomputed by the caller's ``replay`` when the backward pass
reaches it, the latest segments first, so at most one recomputed segment is held at a time.
The result is identical to the stored pass (the same operations in the same order); the price
is a second forward run over the segments that did not fit. :func:`rts_smooth` returns the
smoothed states at every step but the covariance only at the steps asked for, as its diagonal
and one block of states, not the full ``n x n`` per output row (another 15 kB per row).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Iterator

import numpy as np

__all__ = ["rts_smoother", "rts_smooth", "filtered_pass", "ForwardHistory", "ForwardSegment", "SmoothedPass"]


@dataclass
class ForwardSegment:
    """Steps ``start .. start + S - 1`` of a forward pass.

    Attributes:
        start: index of the first step.
        x_filt, P_filt: filtered states ``(S, n)`` and covariances ``(S, n, n)``.
        x_pred, P_pred: predicted states ``(S, n)`` and covariances ``(S, n, n)`` (row i: the
            prediction for step ``start + i``; at step 0 the initial state).
        into: ``(S, n, n)``, row i the transition from step ``start + i - 1`` to ``start + i``
            (row 0 of the first segment is unused).
    """

    start: int
    x_filt: np.ndarray
    P_filt: np.ndarray
    x_pred: np.ndarray
    P_pred: np.ndarray
    into: np.ndarray

    @classmethod
    def empty(cls, start: int, steps: int, n: int) -> "ForwardSegment":
        """Uninitialised arrays for ``steps`` steps of ``n`` states (filled by the forward pass)."""
        return cls(start, np.empty((steps, n)), np.empty((steps, n, n)), np.empty((steps, n)),
                   np.empty((steps, n, n)), np.empty((steps, n, n)))

    @property
    def steps(self) -> int:
        return self.x_filt.shape[0]

    @property
    def nbytes(self) -> int:
        return sum(a.nbytes for a in (self.x_filt, self.P_filt, self.x_pred, self.P_pred, self.into))


class ForwardHistory:
    """A forward pass stored by segments within a memory budget (module docstring, "Memory").

    Args:
        replay: ``replay(start, stop, checkpoint) -> ForwardSegment`` recomputes steps
            ``start .. stop - 1`` from the ``checkpoint`` given to :meth:`add` with that segment.
        max_bytes: memory for stored segments; the oldest go first. ``None``: no limit.

    The forward pass calls :meth:`add` once per segment, in step order.
    """

    def __init__(self, replay: Callable[[int, int, Any], ForwardSegment] | None = None,
                 max_bytes: float | None = None):
        self.replay = replay
        self.max_bytes = max_bytes
        self._segments: list[ForwardSegment | None] = []
        self._spans: list[tuple[int, int]] = []
        self._checkpoints: list[Any] = []
        self._stored = 0
        self.replayed_segments = 0

    @property
    def n_steps(self) -> int:
        return self._spans[-1][1] if self._spans else 0

    @property
    def stored_bytes(self) -> int:
        """Bytes of the segments held now."""
        return self._stored

    def add(self, segment: ForwardSegment, checkpoint: Any = None) -> None:
        """Store the next ``segment`` and the ``checkpoint`` it can be recomputed from; drop the
        oldest stored segments (keeping their checkpoints) while over ``max_bytes``."""
        start = self.n_steps
        if segment.start != start:
            raise ValueError(f"ForwardHistory.add: segment starts at step {segment.start}, expected {start}")
        self._segments.append(segment)
        self._spans.append((start, start + segment.steps))
        self._checkpoints.append(checkpoint)
        self._stored += segment.nbytes
        if self.max_bytes is None or self.replay is None:
            return
        for i in range(len(self._segments) - 1):
            if self._stored <= self.max_bytes:
                break
            if self._segments[i] is not None:
                self._stored -= self._segments[i].nbytes
                self._segments[i] = None

    def segment(self, i: int) -> ForwardSegment:
        """Segment ``i``, recomputed from its checkpoint when it was dropped."""
        stored = self._segments[i]
        if stored is not None:
            return stored
        start, stop = self._spans[i]
        self.replayed_segments += 1
        return self.replay(start, stop, self._checkpoints[i])

    def reversed(self) -> Iterator[ForwardSegment]:
        """The segments from the last to the first; a stored one is released once yielded."""
        for i in range(len(self._segments) - 1, -1, -1):
            segment = self.segment(i)
            if self._segments[i] is not None:
                self._stored -= self._segments[i].nbytes
                self._segments[i] = None
            yield segment

    def concatenated(self, name: str) -> np.ndarray:
        """One array (``x_filt``, ``P_filt``, ``x_pred``, ``P_pred`` or ``into``) over all steps,
        recomputing dropped segments (for inspection; it holds the whole pass)."""
        return np.concatenate([getattr(self.segment(i), name) for i in range(len(self._segments))])


@dataclass
class SmoothedPass:
    """Result of :func:`rts_smooth`.

    Attributes:
        x: smoothed states at every step ``(K, n)``.
        variance: diagonal of the smoothed covariance at the kept steps ``(M, n)``.
        covariance: the smoothed covariance block of the states ``block`` at the kept steps
            ``(M, b, b)``.
        block: the state indices of that block ``(b,)``.
    """

    x: np.ndarray
    variance: np.ndarray
    covariance: np.ndarray
    block: np.ndarray


def rts_smooth(history: ForwardHistory, keep, block=None) -> SmoothedPass:
    """RTS smoother over a :class:`ForwardHistory` (module docstring).

    Args:
        history: the forward pass, ``K`` steps of ``n`` states.
        keep: step indices ``(M,)`` whose smoothed covariance is returned.
        block: state indices ``(b,)`` whose covariance block is returned; ``None``: all ``n``.

    Returns:
        :class:`SmoothedPass`.

    Raises:
        numpy.linalg.LinAlgError: a singular predicted covariance.
    """
    keep = np.asarray(keep, dtype=int)
    slot = {int(k): i for i, k in enumerate(keep)}
    K = history.n_steps
    x_s = P = None
    x_next = P_pred_next = x_pred_next = into_next = None
    variance = covariance = None
    for seg in history.reversed():
        if x_s is None:
            n = seg.x_filt.shape[1]
            block = np.arange(n) if block is None else np.asarray(block, dtype=int)
            x_s = np.empty((K, n))
            variance = np.empty((len(keep), n))
            covariance = np.empty((len(keep), len(block), len(block)))
        for i in range(seg.steps - 1, -1, -1):
            k = seg.start + i
            if k == K - 1:
                x, P = seg.x_filt[i], seg.P_filt[i]
            else:
                # C_k^T = P_k+1|k^-1 Phi_k P_k|k
                Ct = np.linalg.solve(P_pred_next, into_next @ seg.P_filt[i])
                # x_k|N = x_k|k + C_k (x_k+1|N - x_k+1|k)
                x = seg.x_filt[i] + Ct.T @ (x_next - x_pred_next)
                # P_k|N = P_k|k + C_k (P_k+1|N - P_k+1|k) C_k^T
                P = seg.P_filt[i] + Ct.T @ (P - P_pred_next) @ Ct
            x_s[k] = x
            if k in slot:
                variance[slot[k]] = np.diagonal(P)
                covariance[slot[k]] = P[np.ix_(block, block)]
            x_next, x_pred_next, P_pred_next, into_next = x, seg.x_pred[i], seg.P_pred[i], seg.into[i]
        # carried into the previous segment: copies, so this segment's arrays can go
        x_pred_next, P_pred_next, into_next = x_pred_next.copy(), P_pred_next.copy(), into_next.copy()
    return SmoothedPass(x_s, variance, covariance, block)


def filtered_pass(history: ForwardHistory, keep, block=None) -> SmoothedPass:
    """The forward filter's own estimate in the form of :func:`rts_smooth`'s result (``x`` the
    filtered states, the covariances ``P_k|k``), for a run without the smoother."""
    keep = np.asarray(keep, dtype=int)
    slot = {int(k): i for i, k in enumerate(keep)}
    x = variance = covariance = None
    for seg in history.reversed():
        if x is None:
            n = seg.x_filt.shape[1]
            block = np.arange(n) if block is None else np.asarray(block, dtype=int)
            x = np.empty((history.n_steps, n))
            variance = np.empty((len(keep), n))
            covariance = np.empty((len(keep), len(block), len(block)))
        x[seg.start:seg.start + seg.steps] = seg.x_filt
        for i in range(seg.steps):
            if seg.start + i in slot:
                P = seg.P_filt[i]
                variance[slot[seg.start + i]] = np.diagonal(P)
                covariance[slot[seg.start + i]] = P[np.ix_(block, block)]
    return SmoothedPass(x, variance, covariance, block)


def rts_smoother(x_filt: np.ndarray, P_filt: np.ndarray, x_pred: np.ndarray, P_pred: np.ndarray,
                 transitions: np.ndarray, keep: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Smoothed states and the smoothed covariances at the steps ``keep``, all in memory.

    Args:
        x_filt, P_filt: filtered states ``(K, n)`` and covariances ``(K, n, n)``.
        x_pred, P_pred: predicted states ``(K, n)`` and covariances ``(K, n, n)`` (row k: the
            prediction for step k).
        transitions: ``(K - 1, n, n)``, row k the transition matrix from step k to k + 1.
        keep: step indices ``(M,)`` whose smoothed covariance is returned.

    Returns:
        ``(x_s (K, n), P_keep (M, n, n))``.
    """
    K, n = x_filt.shape
    into = np.empty((K, n, n))
    into[1:] = transitions
    into[:1] = np.eye(n)
    history = ForwardHistory()
    history.add(ForwardSegment(0, x_filt, P_filt, x_pred, P_pred, into))
    result = rts_smooth(history, keep)
    return result.x, result.covariance
