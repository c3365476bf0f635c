"""Contiguous-block cross-validation of the least-squares FLM fit (Eq. 5) in closed form.

For a table of ``m`` rows the held-out predictions of every fold come from one factorisation of
the ``(m, m)`` kernel system of the fit on all rows (``least_squares`` module docstring), not
from one fit per fold. With ``H = A A^T + lambda I`` and ``G = H^{-1}``, the ridge fit on the
rows outside a removed set ``R`` predicts the rows of ``R`` with residuals

    t_R - mu_R = G_RR^{-1} (G t)_R                      (partitioned inverse of H)

for any target vector ``t`` (the off-diagonal blocks of ``H`` are those of ``A A^T``). The
fold's fit is that of ``fit_least_squares`` on its kept rows: its global linear fit ``p_lin``
is refitted on the kept rows (from the ``(k + 1)``-square Gram matrix less the removed rows'
part) and ``t = y - X p_lin``; the prediction is then ``mu_R = y_R - G_RR^{-1} (G t)_R``. The
one difference from separate fits: every fold uses the ``lambda`` of the whole table,
``ridge * tr(A A^T) / P``, where a separate fit would use its own rows' trace (smaller by the
removed fraction). ``R`` is a held-out block plus ``gap`` rows on each side, which are left out
of the fold's fit but not scored (autocorrelated neighbours of the block would otherwise leak
into its fit).

Cost per structure: the kernel (elementwise products of cached per-input ``(m, m)`` kernels),
a Cholesky factor and the inverse from it (``m^3`` flops; 4-7 ms at ``m = 500`` on the
project's machine), then one small solve per fold (an eigendecomposition, which would serve
every ridge at once, costs more than five Cholesky factors at these sizes). A structure of
``P < m / 2`` parameters goes through the ``(P, P)`` normal matrix instead (``~3 P^2 m``), with
the residual operator ``I - A (A^T A + lambda I)^{-1} A^T``, which equals ``lambda G``; its
fold solves are ``(P, P)`` by the Woodbury identity where ``P`` is below a fold's width.
Used by the structure search for tables of up to a few thousand rows.
"""

from __future__ import annotations

import math

import torch

from neurofuzzy.least_squares import _linear_fit
from neurofuzzy.membership import TriangularPartition

__all__: list[str] = []


class BlockCV:
    """Out-of-fold predictions of the FLM least-squares fit on ``z (m, k)`` (scaled), ``y (m,)``.

    Args:
        z: ``(m, k)`` inputs scaled to the training range, in time order.
        y: ``(m,)`` float64 targets.
        folds: ``(lo, hi)`` row ranges of the held-out blocks, covering every row the same number
            of times (once per partition); R^2 is that of all held-out predictions together.
        gap: rows on each side of a block also left out of that fold's fit.
    """

    def __init__(self, z: torch.Tensor, y: torch.Tensor, folds: list[tuple[int, int]], gap: int):
        self.z = z.to(torch.float64)
        self.y = y.to(torch.float64)
        m, k = z.shape
        self.m, self.k = m, k
        self.u = torch.cat([torch.ones_like(self.z[:, :1]), self.z], dim=1)  # (m, k + 1)
        self.removed = [(max(0, lo - gap), min(m, hi + gap)) for lo, hi in folds]
        self.folds = folds
        coverage = sum(hi - lo for lo, hi in folds) / m  # times each row is held out
        self.sst = coverage * float(((self.y - self.y.mean()) ** 2).sum())
        self._linear = self.u @ self.u.T  # (m, m) = X X^T
        self._grades: dict[tuple[int, int], torch.Tensor] = {}
        self._inputs: dict[tuple[int, int], torch.Tensor] = {}
        self._target_cache: dict[float, torch.Tensor] = {}
        # residual y - y_hat of the fit on all rows, per scored (counts, ridge)
        self.residuals: dict[tuple[tuple[int, ...], float], torch.Tensor] = {}
        # removed rows of every fold, padded to the longest: (F, width) indices and a mask
        width = max(b - a for a, b in self.removed)
        index = torch.zeros(len(folds), width, dtype=torch.long, device=z.device)
        valid = torch.zeros(len(folds), width, dtype=torch.bool, device=z.device)
        scored = torch.zeros(len(folds), width, dtype=torch.bool, device=z.device)
        for f, ((lo, hi), (a, b)) in enumerate(zip(folds, self.removed)):
            index[f, : b - a] = torch.arange(a, b, device=z.device)
            valid[f, : b - a] = True
            scored[f, lo - a : hi - a] = True
        self._index, self._valid, self._scored = index, valid, scored
        gram = self.u.T @ self.u  # (k + 1, k + 1)
        rhs = self.u.T @ self.y
        # Gram matrix and right-hand side of each fold's kept rows, for its linear fit
        self._fold_linear = []
        for a, b in self.removed:
            u_r, y_r = self.u[a:b], self.y[a:b]
            self._fold_linear.append((gram - u_r.T @ u_r, rhs - u_r.T @ y_r))

    def _input_grades(self, r: int, n_mfs: int) -> torch.Tensor:
        """``Phi_r`` ``(m, n_mfs)``: grades of ``n_mfs`` evenly spaced functions on input ``r``."""
        key = (r, n_mfs)
        if key not in self._grades:
            self._grades[key] = TriangularPartition(n_mfs)(self.z[:, r])
        return self._grades[key]

    def _input_kernel(self, r: int, n_mfs: int) -> torch.Tensor:
        """``Phi_r Phi_r^T`` ``(m, m)`` of ``n_mfs`` evenly spaced functions on input ``r``."""
        key = (r, n_mfs)
        if key not in self._inputs:
            phi = self._input_grades(r, n_mfs)  # (m, N)
            self._inputs[key] = phi @ phi.T
        return self._inputs[key]

    def kernel(self, counts: tuple[int, ...]) -> torch.Tensor:
        """``A A^T`` ``(m, m)`` = ``(X X^T) o prod_r Phi_r Phi_r^T`` of the structure ``counts``."""
        kernel = self._linear
        for r, n in enumerate(counts):
            if n > 1:
                kernel = kernel * self._input_kernel(r, n)
        return kernel

    def _targets(self, ridge: float) -> torch.Tensor:
        """``t`` of every fold, ``y - X p_lin`` with ``p_lin`` fitted on its kept rows, and of
        the fit on all rows last: ``(m, F + 1)``, the same for every structure (cached)."""
        if ridge not in self._target_cache:
            columns = []
            for gram, rhs in self._fold_linear:
                eye = torch.eye(gram.shape[0], dtype=gram.dtype, device=gram.device)
                p_lin = torch.linalg.solve(gram + ridge * gram.diagonal().mean() * eye, rhs)
                columns.append(self.y - self.u @ p_lin)
            columns.append(self.y - self.u @ _linear_fit(self.u, self.y, ridge))
            self._target_cache[ridge] = torch.stack(columns, dim=1)
        return self._target_cache[ridge]

    def design(self, counts: tuple[int, ...]) -> torch.Tensor:
        """Dense design matrix ``A (m, P)``: row j is ``w_j (x) (1, z_j)`` (Eq. 4's weights)."""
        w = torch.ones(self.m, 1, dtype=torch.float64, device=self.z.device)
        for r, n in enumerate(counts):
            if n > 1:
                grades = self._input_grades(r, n)  # (m, N_r)
                w = (w[:, :, None] * grades[:, None, :]).reshape(self.m, -1)  # row-major cells
        return (w[:, :, None] * self.u[:, None, :]).reshape(self.m, -1)  # (m, n_cells * (k + 1))

    def score(self, counts: tuple[int, ...], ridges: list[float]) -> list[tuple[float, float] | None]:
        """``(r2_val, r2_train)`` (Eq. 6) per ridge: of the pooled out-of-fold predictions, and of
        the fit on all rows; ``None`` where a factorisation fails.

        Solved through the kernel (``m x m``) or, when ``P < m / 2``, the normal matrix
        (``P x P``, then ``I - S = I - A H^{-1} A^T`` replaces ``lambda G``), by one Cholesky
        factor per ridge.
        """
        n_params = math.prod(counts) * (self.k + 1)
        primal = 2 * n_params < self.m
        if primal:
            design = self.design(counts)  # (m, P)
            matrix = design.T @ design  # (P, P)
        else:
            design, matrix = None, self.kernel(counts)  # (m, m)
        trace = float(matrix.diagonal().sum())
        operators = [self._cholesky(matrix, design, r * trace / n_params) for r in ridges]
        out = []
        for ridge, operator in zip(ridges, operators):
            out.append(None if operator is None else self._evaluate(counts, ridge, *operator))
        return out

    def _evaluate(self, counts, ridge: float, held, apply) -> tuple[float, float]:
        """R^2 of the pooled out-of-fold and of the full fit, given the residual operator
        ``M = I - S`` (``S`` the hat matrix of the fit on all rows): ``apply(t) = M t`` and
        ``held(b) = M_RR^{-1} b`` for the removed rows of every fold (``b (F, w)``, zero on the
        padding). Held out: ``t_R - mu_R = M_RR^{-1} (M t)_R``."""
        targets = self._targets(ridge)
        m_t = apply(targets)  # (m, F + 1)
        folds = torch.arange(len(self.folds), device=m_t.device)
        rhs = m_t[self._index, folds[:, None]].masked_fill(~self._valid, 0.0)  # (F, w)
        residual = held(rhs)  # (F, w)
        sse = float((residual[self._scored] ** 2).sum())
        self.residuals[(tuple(counts), ridge)] = m_t[:, -1]
        # Eq. 6: R^2 = 1 - SSE / SST; the full fit's residual is M t
        return 1.0 - sse / self.sst, 1.0 - float((m_t[:, -1] ** 2).sum()) / self.sst

    def _solve_blocks(self, blocks: torch.Tensor, rhs: torch.Tensor) -> torch.Tensor:
        """``blocks^{-1} rhs`` for the ``(F, w, w)`` blocks ``M_RR`` (symmetric positive definite
        for a positive ridge), the padding rows and columns replaced by the identity."""
        pad = ~self._valid
        blocks = blocks.masked_fill(pad[:, :, None] | pad[:, None, :], 0.0)
        blocks = blocks + torch.diag_embed(pad.to(blocks.dtype))
        return torch.linalg.solve(blocks, rhs[:, :, None])[:, :, 0]

    def _cholesky(self, matrix, design, lam: float):
        """``(held, apply)`` of ``_evaluate`` for the ridge ``lam``, or ``None`` where the factor
        of ``matrix + lam I`` fails."""
        h = matrix.clone()
        h.diagonal().add_(lam)
        factor, info = torch.linalg.cholesky_ex(h)
        if int(info) != 0:
            return None
        index = self._index
        if design is None:
            # M = lambda G, G = H^{-1} from the Cholesky factor (LAPACK potri)
            g = torch.cholesky_inverse(factor)  # (m, m)
            blocks = lam * g[index[:, :, None], index[:, None, :]]  # (F, w, w)
            return (lambda rhs: self._solve_blocks(blocks, rhs)), (lambda t: lam * (g @ t))
        # M = I - C^T C, C = L^{-1} A^T (P, m)
        c = torch.linalg.solve_triangular(factor, design.T, upper=False)
        n_params, width = c.shape[0], index.shape[1]
        c_r = c[:, index].permute(1, 0, 2).masked_fill(~self._valid[:, None, :], 0.0)  # (F, P, w)
        if n_params < width:
            # Woodbury: (I - C_R^T C_R)^{-1} b = b + C_R^T (I - C_R C_R^T)^{-1} C_R b, (P, P) solves
            eye = torch.eye(n_params, dtype=c.dtype, device=c.device)
            inner = eye - c_r @ c_r.transpose(1, 2)  # (F, P, P)

            def held(rhs):
                v = torch.linalg.solve(inner, (c_r @ rhs[:, :, None]))  # (F, P, 1)
                return rhs + (c_r.transpose(1, 2) @ v)[:, :, 0]
        else:
            eye = torch.eye(width, dtype=c.dtype, device=c.device)
            blocks = eye - c_r.transpose(1, 2) @ c_r  # (F, w, w)

            def held(rhs):
                return self._solve_blocks(blocks, rhs)

        return held, lambda t: t - c.T @ (c @ t)
