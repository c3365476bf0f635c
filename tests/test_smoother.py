"""RTS smoother: the batch least-squares answer of a linear model, and a forward pass stored in a
memory budget (segments recomputed from checkpoints) gives the same result bitwise (issue 12)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from neurofuzzy.errors import NeurofuzzyWarning
from neurofuzzy.flight import compat
from neurofuzzy.flight.smoother import ForwardHistory, ForwardSegment, rts_smooth, rts_smoother

DT, R = 0.5, 0.3**2
QD = np.array([0.01, 0.1])  # discrete process-noise variances of position and velocity
PHI = np.array([[1.0, DT], [0.0, 1.0]])  # constant velocity: position, velocity
H = np.array([1.0, 0.0])  # position measured
X0, P0 = np.array([0.0, 1.0]), np.diag([4.0, 1.0])


def _measurements(K=40, seed=0):
    rng = np.random.default_rng(seed)
    return np.cumsum(np.full(K, DT)) + rng.normal(0.0, 0.3, K)


def _linear_filter(z, start=0, stop=None, x=None, P=None):
    """Kalman filter of the constant-velocity model over steps start..stop-1 as a segment."""
    stop = len(z) if stop is None else stop
    x, P = (X0.copy(), P0.copy()) if x is None else (x.copy(), P.copy())
    seg = ForwardSegment.empty(start, stop - start, 2)
    Qd = np.diag(QD)
    for k in range(start, stop):
        i = k - start
        if k:
            x, P = PHI @ x, PHI @ P @ PHI.T + Qd
        seg.into[i] = PHI if k else np.eye(2)
        seg.x_pred[i], seg.P_pred[i] = x, P
        S = H @ P @ H + R
        gain = P @ H / S
        x = x + gain * (z[k] - H @ x)
        P = P - np.outer(gain, H @ P)
        seg.x_filt[i], seg.P_filt[i] = x, P
    return seg, x, P


def test_rts_equals_the_batch_least_squares_solution():
    """The smoothed states of a linear Gaussian model are the minimiser of the stacked least squares
    (prior, process noise, measurements), their covariance the inverse of its normal matrix."""
    z = _measurements()
    K = len(z)
    seg, _, _ = _linear_filter(z)
    x_s, P_s = rts_smoother(seg.x_filt, seg.P_filt, seg.x_pred, seg.P_pred, seg.into[1:], np.arange(K))
    # weighted residuals: x_0 - X0 (P0); x_k+1 - Phi x_k (QD); z_k - H x_k (R)
    n = 2 * K
    rows, rhs, weights = [], [], []
    for i in range(2):
        row = np.zeros(n)
        row[i] = 1.0
        rows.append(row), rhs.append(X0[i]), weights.append(1.0 / P0[i, i])
    for k in range(K - 1):
        for i, var in enumerate(QD):
            row = np.zeros(n)
            row[2 * (k + 1):2 * (k + 2)] += np.eye(2)[i]
            row[2 * k:2 * k + 2] -= PHI[i]
            rows.append(row), rhs.append(0.0), weights.append(1.0 / var)
    for k in range(K):
        row = np.zeros(n)
        row[2 * k] = 1.0
        rows.append(row), rhs.append(z[k]), weights.append(1.0 / R)
    A, b, W = np.array(rows), np.array(rhs), np.diag(weights)
    normal = A.T @ W @ A
    batch = np.linalg.solve(normal, A.T @ W @ b).reshape(K, 2)
    covariance = np.linalg.inv(normal)
    np.testing.assert_allclose(x_s, batch, rtol=1e-10, atol=1e-10)
    for k in (0, K // 2, K - 1):
        np.testing.assert_allclose(P_s[k], covariance[2 * k:2 * k + 2, 2 * k:2 * k + 2], rtol=1e-9, atol=1e-12)


def test_history_within_a_budget_replays_and_gives_the_same_result():
    z = _measurements(K=100)
    segment_steps = 16
    one_segment = ForwardSegment.empty(0, segment_steps, 2).nbytes

    def replay(start, stop, checkpoint):
        return _linear_filter(z, start, stop, *checkpoint)[0] if checkpoint else _linear_filter(z, start, stop)[0]

    whole = ForwardHistory()
    whole.add(_linear_filter(z)[0])
    budget = ForwardHistory(replay, max_bytes=2.5 * one_segment)
    x, P = X0, P0
    for start in range(0, len(z), segment_steps):
        checkpoint = None if start == 0 else (x, P)
        seg, x, P = _linear_filter(z, start, min(start + segment_steps, len(z)), *(checkpoint or (None, None)))
        budget.add(seg, checkpoint)
        assert budget.stored_bytes <= 2.5 * one_segment + one_segment
    keep = np.array([0, 17, 50, 99])
    a, b = rts_smooth(whole, keep), rts_smooth(budget, keep)
    assert budget.replayed_segments == 4  # 7 segments; the last three (16 + 16 + 4 steps) fit
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.covariance, b.covariance)
    np.testing.assert_array_equal(a.variance, np.diagonal(a.covariance, axis1=1, axis2=2))


def test_history_rejects_a_segment_out_of_order():
    history = ForwardHistory()
    history.add(ForwardSegment.empty(0, 4, 2))
    with pytest.raises(ValueError, match="starts at step 2, expected 4"):
        history.add(ForwardSegment.empty(2, 4, 2))


def test_reconstruct_within_a_small_budget_equals_the_stored_pass(monkeypatch):
    """Known answer: the segments recomputed from checkpoints give the stored pass's state table
    bitwise (same operations in the same order)."""
    from test_compat import _flight, _record

    record = _record(_flight(40.0, turns=True, cy_beta=-1.19, seed=4))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NeurofuzzyWarning)
        stored = compat.reconstruct(record)
        histories = []
        forward = compat._forward

        def spy(*args, **kwargs):
            run = forward(*args, **kwargs)
            histories.append(run.history)
            return run

        monkeypatch.setattr(compat, "_forward", spy)
        monkeypatch.setattr(compat, "_SEGMENT_STEPS", 64)
        budget = compat.reconstruct(record, history_mb=2.0)
    assert histories[0].replayed_segments > 3
    numbers = stored.select_dtypes("number").columns
    np.testing.assert_array_equal(stored[numbers].to_numpy(), budget[numbers].to_numpy())
    assert stored.attrs["outliers"] == budget.attrs["outliers"]
