"""Rauch-Tung-Striebel smoother over a stored forward Kalman-filter pass.

Shared by the compatibility check's EKF (:mod:`neurofuzzy.flight.compat`) and the thrust
smoother (:mod:`neurofuzzy.flight.axial_thrust`). With the filtered ``x_k|k, P_k|k``, the
predicted ``x_k+1|k, P_k+1|k`` and the transition ``Phi_k`` from step k to k+1 (Rauch, Tung &
Striebel, AIAA J. 3, 1965; Gelb, *Applied Optimal Estimation*, 1974, sec. 5.4):

    C_k = P_k|k Phi_k^T P_k+1|k^-1
    x_k|N = x_k|k + C_k (x_k+1|N - x_k+1|k)
    P_k|N = P_k|k + C_k (P_k+1|N - P_k+1|k) C_k^T
"""

from __future__ import annotations

import numpy as np

__all__ = ["rts_smoother"]


def rts_smoother(x_filt: np.ndarray, P_filt: np.ndarray, x_pred: np.ndarray, P_pred: np.ndarray,
                 transitions: np.ndarray, keep: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Smoothed states and the smoothed covariances at the steps ``keep``.

    Args:
        x_filt, P_filt: filtered states ``(K, n)`` and covariances ``(K, n, n)``.
        x_pred, P_pred: predicted states ``(K, n)`` and covariances ``(K, n, n)`` (row k: the
            prediction for step k).
        transitions: ``(K - 1, n, n)``, row k the transition matrix from step k to k + 1.
        keep: step indices ``(M,)`` whose smoothed covariance is returned.

    Returns:
        ``(x_s (K, n), P_keep (M, n, n))``.
    """
    K = x_filt.shape[0]
    x_s = x_filt.copy()
    P_keep = np.empty((len(keep), *P_filt.shape[1:]))
    slot = {int(k): i for i, k in enumerate(keep)}
    P = P_filt[-1]
    if K - 1 in slot:
        P_keep[slot[K - 1]] = P
    for k in range(K - 2, -1, -1):
        # C_k^T = P_k+1|k^-1 Phi_k P_k|k
        Ct = np.linalg.solve(P_pred[k + 1], transitions[k] @ P_filt[k])
        x_s[k] = x_filt[k] + Ct.T @ (x_s[k + 1] - x_pred[k + 1])
        P = P_filt[k] + Ct.T @ (P - P_pred[k + 1]) @ Ct
        if k in slot:
            P_keep[slot[k]] = P
    return x_s, P_keep
