"""Exact SSE minimum (Eq. 5) of the FLM consequents by one regularised linear least-squares solve.

With the membership functions fixed, Eq. 4 is linear in the coefficients: sample j contributes
the design row ``a_j = [W_j^i / sum_i W_j^i * (1, z_j)]_i`` over the cells i, and Eq. 5 is
``|A p - y|^2``. Only the 2^d active cells of a sample have non-zero entries, and all samples with
the same lower-corner cell share the same active set, so the normal matrix ``A^T A`` is the sum of
one dense local Gram block ``R_g^T R_g`` per group g of samples (``R_g`` their local rows, width
``2^d (k + 1)``), scattered into the global matrix. Samples are processed in chunks, so memory is
bounded by the chunk and the local blocks, never by ``samples x cells``.

The ridge shrinks the consequents towards the global linear fit ``p_lin`` (the least-squares
plane of all samples, the model with one cell), not towards zero: the solve is
``(A^T A + lambda I) p = A^T y + lambda T p_lin`` (``T`` repeats ``p_lin`` for every cell) in
float64, with ``lambda = ridge * tr(A^T A) / P`` (``P`` consequent parameters), so ``ridge`` is
relative to the mean diagonal. Because the weights of a sample sum to 1, ``T p_lin`` is exactly
the linear model, so where the data do not determine a cell the model falls back to that plane:
a cell no sample fires (a zero row of ``A^T A``, named in a ``FitWarning``) gets ``p_lin``, and a
sample that fires it partly near the edge of the data is not pulled towards 0. Inside [0, 1] the
consequents are not unique (for an input r with N_r > 1 the direction ``p_r = 1``,
``p_0 = -peak of the cell's MF of r`` leaves Eq. 4 unchanged, because the triangles interpolate
``z_r`` exactly); the ridge picks the solution closest to ``p_lin``, which also sets how the
shoulders extrapolate.

How the system is solved (all on the data's device except SuperLU):

- fewer samples than parameters (``m < P``, ``m <= _DUAL_MAX_SAMPLES``): the equivalent
  ``(m, m)`` kernel system. With ``v = y - X p_lin`` (``X = [1, z]``) the solution is
  ``p = T p_lin + A^T alpha``, ``(A A^T + lambda I) alpha = v``; ``A A^T`` is formed without
  ``A``, because a design row is the Kronecker product of the per-input grade vectors and
  ``(1, z)``: ``A A^T = (X X^T) o prod_r (Phi_r Phi_r^T)`` (``o`` elementwise, ``Phi_r (m, N_r)``
  the grades of input r). Cost ``m^3 / 3`` instead of ``P^3 / 3``.
- otherwise the normal equations. Two cells share a sample only when their membership indices
  differ by at most one on every input, so after renumbering the cells with the input of most
  functions varying slowest the normal matrix is banded, half-bandwidth
  ``b = (sum_r s_r + 1)(k + 1) - 1`` (``s_r`` the renumbered strides of the inputs with
  ``N_r > 1``). Where ``b`` is below ``_BANDED_MAX_FRACTION`` of ``P`` it is factored as a
  block-tridiagonal matrix with ``(b + 1)``-square blocks (cost ``~2.3 P b^2``; measured 5x
  faster than the dense factor at 13 inputs, 6 x 5 x 6 functions, ``P = 2520``); else a dense
  Cholesky factor up to ``_DENSE_MAX_PARAMETERS`` parameters, and above that SuperLU on the CPU.
"""

from __future__ import annotations

import math
import time
import warnings

import numpy as np
import scipy.sparse
import scipy.sparse.linalg
import torch

from neurofuzzy.errors import FitWarning
from neurofuzzy.flm import FuzzyLogicModel
from neurofuzzy.training import FitResult

__all__ = ["fit_least_squares"]

# Largest consequent count P whose dense P x P normal matrix is formed (128 MiB in float64).
_DENSE_MAX_PARAMETERS = 4096
# Largest sample count whose (m, m) kernel system replaces the normal equations when m < P.
_DUAL_MAX_SAMPLES = 4096
# The banded factor is used where the block size b + 1 is at most this fraction of P (below it
# ~2.3 P b^2 flops of the block-tridiagonal factor beat P^3 / 3 of the dense one) and P is at
# least _BANDED_MIN_PARAMETERS (below it the dense factor is fast anyway) ...
_BANDED_MAX_FRACTION = 0.35
_BANDED_MIN_PARAMETERS = 256
# ... and its two block arrays, 2 P (b + 1) elements, stay within this count (256 MiB).
_BANDED_MAX_ELEMENTS = 1 << 25
# Largest local Gram block (2^d (k + 1))^2 accepted (1 GiB in float64).
_MAX_LOCAL_BLOCK_ELEMENTS = 1 << 27
# Unfired cells listed by name in the warning.
_LISTED_CELLS = 10


def fit_least_squares(
    model: FuzzyLogicModel,
    x: torch.Tensor,
    y: torch.Tensor,
    *,
    ridge: float = 1e-8,
    chunk_size: int | None = None,
) -> FitResult:
    """Set ``model.coefficients`` to the regularised SSE minimum (Eq. 5) for its current peaks.

    Args:
        model: a ``FuzzyLogicModel`` (its peaks are used as they are and not changed).
        x: ``(m, k)`` physical inputs, on the model's device.
        y: ``(m,)`` targets, same device.
        ridge: relative Tikhonov weight >= 0 towards the global linear fit,
            ``lambda = ridge * tr(A^T A) / P``.
        chunk_size: samples per chunk (default ``model.default_chunk_size``: local design rows
            of about 4 M elements).

    Returns:
        ``FitResult`` with ``iterations=1``, ``seconds`` of the whole fit and one history row
        ``{"iteration": 1, "loss": MSE (Eq. 7), "r2_train": R^2 (Eq. 6), "ridge": lambda}``
        (``r2_train`` absent when ``y`` is constant).

    Raises:
        ``ValueError`` for bad ``x``, ``y``, ``ridge`` or ``chunk_size``, and for a structure
        whose ``2^d (k + 1)`` local block exceeds ``_MAX_LOCAL_BLOCK_ELEMENTS``.

    Warns:
        ``FitWarning`` naming the cells no sample fires (by membership index per input; they get
        the global linear fit), when there are fewer samples than consequent parameters, and
        when the normal matrix is singular (``ridge=0``) and the minimum-norm correction to the
        global linear fit is used instead.
    """
    start = time.perf_counter()
    if not isinstance(model, FuzzyLogicModel):
        raise TypeError(f"model must be a FuzzyLogicModel, got {type(model).__name__}")
    z = model.scale(x)  # (m, k), validated
    y = _check_target(x, y)
    ridge = _check_ridge(ridge)
    n_coef = model.n_inputs + 1
    n_params = model.n_cells * n_coef
    local_width = (1 << len(model.active_inputs)) * n_coef
    if local_width**2 > _MAX_LOCAL_BLOCK_ELEMENTS:
        raise ValueError(
            f"fit_least_squares: {len(model.active_inputs)} inputs with more than one membership "
            f"function make every sample fire {1 << len(model.active_inputs)} cells, a local "
            f"normal block of {local_width} x {local_width} parameters (limit "
            f"{math.isqrt(_MAX_LOCAL_BLOCK_ELEMENTS)}); give fewer inputs more than one MF"
        )
    if chunk_size is None:
        chunk_size = model.default_chunk_size
    elif isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
        raise ValueError(f"chunk_size must be a positive integer or None, got {chunk_size!r}")
    if x.shape[0] < n_params:
        warnings.warn(
            f"fit_least_squares: {x.shape[0]} samples for {n_params} consequent parameters "
            f"({model.n_cells} cells x {n_coef}); where the data do not determine them the ridge "
            "keeps the consequents at the global linear fit",
            FitWarning,
            stacklevel=2,
        )

    with torch.no_grad():
        ((theta, lam, sse),) = _coefficients(model, z, y, [ridge], chunk_size)
        model.coefficients.copy_(theta.reshape(model.n_cells, n_coef))  # (n_cells, k + 1)
    row = {"iteration": 1, "loss": sse / y.shape[0], "ridge": lam}
    if bool((y != y[0]).any()):
        # Eq. 6: R^2 = 1 - SSE / SST
        row["r2_train"] = 1.0 - sse / float(((y - y.mean()) ** 2).sum())
    return FitResult(iterations=1, seconds=time.perf_counter() - start, history=[row],
                     best_iteration=1)


def _coefficients(model: FuzzyLogicModel, z: torch.Tensor, y: torch.Tensor, ridges, chunk_size: int):
    """The regularised SSE minimum (Eq. 5) for each relative ridge: ``[(theta (P,), lambda,
    SSE)]``, the SSE of the fit on these samples (Eq. 5, without the ridge term).

    ``z (m, k)`` scaled inputs, ``y (m,)`` float64 targets. The normal blocks (or the kernel) are
    formed once for all ridges; warns about unfired cells once. The SSE comes from the solve:
    ``|lambda alpha|^2`` for the kernel system (its residual ``v - K alpha = lambda alpha``),
    ``y'y - 2 theta' A'y + theta' A'A theta`` from the normal blocks.
    """
    n_coef = model.n_inputs + 1
    n_params = model.n_cells * n_coef
    if z.shape[0] < n_params and z.shape[0] <= _DUAL_MAX_SAMPLES:
        out = []
        for ridge in ridges:
            theta, lam, fired, residual = _solve_dual(model, z, y, ridge)
            out.append((theta, lam, float((residual**2).sum())))
        _warn_unfired(model, fired)
        return out
    blocks, fired = _accumulate(model, z, y, chunk_size)
    _warn_unfired(model, fired)
    band = _band_order(model)
    out = []
    for ridge in ridges:
        theta, lam = _solve(blocks, n_params, n_coef, ridge, z.device, band)
        out.append((theta, lam, max(_sse(blocks, theta, n_coef, y), 0.0)))
    return out


def _sse(blocks, theta: torch.Tensor, n_coef: int, y: torch.Tensor) -> float:
    """``|A theta - y|^2 = y'y - 2 theta' A'y + theta' A'A theta`` from the local blocks."""
    cells = torch.stack([c for c, _, _ in blocks.values()])  # (G, S)
    flat = (cells[:, :, None] * n_coef + torch.arange(n_coef, device=theta.device)).reshape(
        cells.shape[0], -1)  # (G, L)
    local = theta[flat]  # (G, L)
    grams = torch.stack([g for _, g, _ in blocks.values()])  # (G, L, L)
    rhs = torch.stack([r for _, _, r in blocks.values()])  # (G, L)
    quadratic = float((local[:, None, :] @ grams @ local[:, :, None]).sum())
    return float(y @ y) - 2.0 * float((local * rhs).sum()) + quadratic


def _check_target(x: torch.Tensor, y) -> torch.Tensor:
    """Validate ``y (m,)`` against ``x (m, k)`` (``x`` itself is validated by ``model.scale``)."""
    if not isinstance(y, torch.Tensor):
        raise TypeError(
            f"y must be a torch.Tensor of shape ({x.shape[0]},), got {type(y).__name__}"
        )
    if y.shape != (x.shape[0],):
        raise ValueError(
            f"y must have shape ({x.shape[0]},) to match x {tuple(x.shape)}, got {tuple(y.shape)}"
        )
    if x.shape[0] == 0:
        raise ValueError("x and y have no samples; least squares needs at least one")
    if y.device != x.device:
        raise ValueError(f"y is on {y.device}, x on {x.device}; put them on the same device")
    y = y.to(torch.float64)
    finite = torch.isfinite(y)
    if not finite.all():
        first = int(torch.nonzero(~finite)[0])
        raise ValueError(
            f"y has {int((~finite).sum())} non-finite values, first at row {first}: "
            f"{y[first].item()!r}"
        )
    return y


def _check_ridge(ridge) -> float:
    number = isinstance(ridge, (int, float)) and not isinstance(ridge, bool)
    if not number or not math.isfinite(ridge) or ridge < 0:
        raise ValueError(f"ridge must be a finite number >= 0, got {ridge!r}")
    return float(ridge)


def _accumulate(model: FuzzyLogicModel, z_all: torch.Tensor, y: torch.Tensor, chunk_size: int):
    """Local normal-equation blocks per lower-corner group, and which cells fire.

    ``z_all (m, k)`` are the scaled inputs, ``y (m,)`` float64 targets.

    Returns ``blocks``: dict lower-corner cell -> ``(cells (2^d,) long, G (L, L), r (L,))`` with
    ``L = 2^d (k + 1)``, ``G = R_g^T R_g`` and ``r = R_g^T y_g`` summed over the group's samples;
    and ``fired``: ``(n_cells,)`` bool.
    """
    blocks: dict[int, list] = {}
    fired = torch.zeros(model.n_cells, dtype=torch.bool, device=z_all.device)
    for z, y_part in zip(torch.split(z_all, chunk_size), torch.split(y, chunk_size)):
        idx, w = model._active_scaled(z)  # (c, C), (c, C)
        z, w = z.to(torch.float64), w.to(torch.float64)
        fired[idx[w > 0]] = True
        # Eq. 4: the normalised weight W_i / sum_i W_i multiplies the cell's (1, z) of Eq. 3
        w = w / w.sum(dim=1, keepdim=True)
        order = torch.argsort(idx[:, 0], stable=True)
        idx, w, z, y_part = idx[order], w[order], z[order], y_part[order]
        u = torch.cat([torch.ones_like(z[:, :1]), z], dim=1)  # (c, k + 1)
        rows = (w[:, :, None] * u[:, None, :]).reshape(z.shape[0], -1)  # (c, C * (k + 1))
        corners, counts = torch.unique_consecutive(idx[:, 0], return_counts=True)
        begin = 0
        for corner, count in zip(corners.tolist(), counts.tolist()):
            r_g = rows[begin:begin + count]  # (count, L)
            gram = r_g.T @ r_g  # (L, L)
            rhs = r_g.T @ y_part[begin:begin + count]  # (L,)
            if corner in blocks:
                blocks[corner][1] += gram
                blocks[corner][2] += rhs
            else:
                blocks[corner] = [idx[begin], gram, rhs]
            begin += count
    return blocks, fired


def _solve(blocks, n_params: int, n_coef: int, ridge: float, device, band=None):
    """Scatter the local blocks and solve the regularised normal equations -> ``(P,)``, lambda.

    ``band``: ``(new cell number (n_cells,) long, s)`` of the renumbering that makes the normal
    matrix banded, cells that share a sample at most ``s`` apart (``_band_order``), or ``None``.
    """
    n_cells = n_params // n_coef
    cells = torch.stack([c for c, _, _ in blocks.values()])  # (G, S) cells of each group, S = 2^d
    grams = torch.stack([g for _, g, _ in blocks.values()])  # (G, L, L), L = S (k + 1)
    n_groups, n_slots = cells.shape
    # the (k + 1)-square tile of every pair of a group's cells: (G, S, S, k + 1, k + 1)
    tiles = grams.reshape(n_groups, n_slots, n_coef, n_slots, n_coef).permute(0, 1, 3, 2, 4)
    flat = (cells[:, :, None] * n_coef + torch.arange(n_coef, device=device)).reshape(-1)  # (G L,)
    b = torch.zeros(n_params, dtype=torch.float64, device=device)
    b.index_add_(0, flat, torch.stack([r for _, _, r in blocks.values()]).reshape(-1))
    # local diagonals land on the global diagonal: tr(A^T A) = sum of the local traces
    trace = float(grams.diagonal(dim1=1, dim2=2).sum())
    lam = ridge * trace / n_params
    anchor = _global_linear_fit(blocks, n_coef, ridge).repeat(n_cells)  # (P,) = T p_lin
    # p = T p_lin + delta, (A^T A + lambda I) delta = A^T y - A^T A T p_lin
    normal_anchor = torch.zeros(n_params, dtype=torch.float64, device=device)
    local = anchor[flat].reshape(n_groups, -1, 1)  # (G, L, 1)
    normal_anchor.index_add_(0, flat, torch.bmm(grams, local).reshape(-1))
    residual = b - normal_anchor
    if band is not None and lam > 0.0:
        new_cell, reach = band
        size = (reach + 1) * n_coef  # block rows
        banded = (
            n_params >= _BANDED_MIN_PARAMETERS
            and size <= _BANDED_MAX_FRACTION * n_params
            and 2 * n_params * size <= _BANDED_MAX_ELEMENTS
        )
        if banded:
            delta = _solve_banded(cells, tiles, new_cell, residual, lam, reach + 1, n_coef)
            if delta is not None:
                return anchor + delta, lam
    if n_params <= _DENSE_MAX_PARAMETERS:
        storage = torch.zeros(n_cells * n_cells, n_coef, n_coef, dtype=torch.float64, device=device)
        pair = (cells[:, :, None] * n_cells + cells[:, None, :]).reshape(-1)  # (G S S,) cell pairs
        storage.index_add_(0, pair, tiles.reshape(-1, n_coef, n_coef))
        # (cell, cell, coef, coef) -> (P, P)
        normal = storage.reshape(n_cells, n_cells, n_coef, n_coef).permute(0, 2, 1, 3)
        normal = normal.reshape(n_params, n_params)
        normal.diagonal().add_(lam)
        return anchor + _solve_dense(normal, residual, ridge), lam
    flats = [(c[:, None] * n_coef + torch.arange(n_coef, device=device)).reshape(-1)
             for c, _, _ in blocks.values()]
    rows = np.concatenate([np.repeat(f.cpu().numpy().astype(np.int32), f.numel()) for f in flats])
    cols = np.concatenate([np.tile(f.cpu().numpy().astype(np.int32), f.numel()) for f in flats])
    values = np.concatenate([gram.reshape(-1).cpu().numpy() for _, gram, _ in blocks.values()])
    normal = scipy.sparse.coo_matrix((values, (rows, cols)), shape=(n_params, n_params)).tocsc()
    normal = normal + lam * scipy.sparse.identity(n_params, format="csc")
    delta = _solve_sparse(normal, residual.cpu().numpy(), ridge)
    return anchor + torch.as_tensor(delta, dtype=torch.float64, device=device), lam


def _band_order(model: FuzzyLogicModel):
    """Renumbering of the cells that makes the normal matrix banded, and its half-bandwidth.

    The inputs with more than one function are ordered by decreasing count (the first varies
    slowest); a cell's new number is ``sum_r m_r s_r`` over those strides. Returns
    ``(new cell number (n_cells,) long, sum_r s_r)``: two cells that share a sample differ by at
    most one function per input, so their new numbers by at most ``sum_r s_r``.
    """
    active = sorted(model.active_inputs, key=lambda r: -model.mf_counts[r])
    strides, stride = {}, 1
    for r in reversed(active):
        strides[r] = stride
        stride *= model.mf_counts[r]
    device = model.strides.device
    weights = torch.zeros(model.n_inputs, dtype=torch.long, device=device)
    for r, s in strides.items():
        weights[r] = s
    cells = torch.arange(model.n_cells, device=device)
    new_cell = model.cell_mf_indices(cells) @ weights  # (n_cells,)
    return new_cell, sum(strides.values())


def _solve_banded(cells, tiles, new_cell, rhs, lam: float, block_cells: int, n_coef: int):
    """``(A^T A + lambda I)^{-1} rhs`` ``(P,)`` by a block-tridiagonal Cholesky factor.

    ``cells (G, S)`` and ``tiles (G, S, S, k + 1, k + 1)``: the cells of each group of samples
    and the normal-matrix tile of each pair of them. Cell ``c`` is renumbered ``new_cell[c]``;
    two cells that share a sample are then at most ``block_cells - 1`` apart, so with blocks of
    ``block_cells`` cells (padded with identity rows) the matrix is block tridiagonal, blocks
    ``D_i`` on the diagonal and ``S_i`` below it. Returns ``None`` when a pivot block is not
    positive definite (the caller falls back to the dense or sparse solve).
    """
    device = rhs.device
    n_cells = new_cell.shape[0]
    n_blocks = -(-n_cells // block_cells)
    tile_count = block_cells * block_cells
    n_diag, n_sub = n_blocks * tile_count, max(n_blocks - 1, 1) * tile_count
    renumbered = new_cell[cells]  # (G, S)
    block, offset = renumbered // block_cells, renumbered % block_cells
    row_block, col_block = block[:, :, None], block[:, None, :]  # tile (a, b): rows of a, columns of b
    within = offset[:, :, None] * block_cells + offset[:, None, :]  # (G, S, S)
    # D_i tile (a, c) at i * bc^2 + a * bc + c, then S_i = block (i + 1, i); tiles above the
    # block diagonal go to a dropped slot at the end
    slot = torch.where(row_block == col_block, row_block * tile_count + within,
                       n_diag + col_block * tile_count + within)
    slot = torch.where(row_block >= col_block, slot, n_diag + n_sub)
    storage = torch.zeros(n_diag + n_sub + 1, n_coef, n_coef, dtype=torch.float64, device=device)
    storage.index_add_(0, slot.reshape(-1), tiles.reshape(-1, n_coef, n_coef))
    size = block_cells * n_coef

    def blocks_of(part, count):
        # (count, bc, bc, k + 1, k + 1) tiles -> (count, size, size)
        part = part.reshape(count, block_cells, block_cells, n_coef, n_coef)
        return part.permute(0, 1, 3, 2, 4).reshape(count, size, size)

    diag = blocks_of(storage[:n_diag], n_blocks)
    sub = blocks_of(storage[n_diag:n_diag + n_sub], max(n_blocks - 1, 1))
    eye = torch.eye(size, dtype=torch.float64, device=device)
    diag = diag + lam * eye
    pad = (n_blocks * block_cells - n_cells) * n_coef
    if pad:
        diag[-1, size - pad:, size - pad:] = eye[:pad, :pad]
    # D_i - L_{i,i-1} L_{i,i-1}^T = L_ii L_ii^T,  L_{i+1,i} = S_i L_ii^{-T}
    factors, links = [], []
    for i in range(n_blocks):
        pivot = diag[i] if i == 0 else diag[i] - links[-1] @ links[-1].T
        factor, info = torch.linalg.cholesky_ex(pivot)
        if int(info) != 0:
            return None
        factors.append(factor)
        if i < n_blocks - 1:
            links.append(torch.linalg.solve_triangular(factor.T, sub[i], upper=True, left=False))
    b = torch.zeros(n_blocks * block_cells, n_coef, dtype=torch.float64, device=device)
    b[new_cell] = rhs.reshape(n_cells, n_coef)
    b = b.reshape(n_blocks, size, 1)
    # forward L y = b, then backward L^T x = y
    ys = []
    for i in range(n_blocks):
        t = b[i] if i == 0 else b[i] - links[i - 1] @ ys[-1]
        ys.append(torch.linalg.solve_triangular(factors[i], t, upper=False))
    xs = [None] * n_blocks
    for i in range(n_blocks - 1, -1, -1):
        t = ys[i] if i == n_blocks - 1 else ys[i] - links[i].T @ xs[i + 1]
        xs[i] = torch.linalg.solve_triangular(factors[i].T, t, upper=True)
    return torch.cat(xs).reshape(n_blocks * block_cells, n_coef)[new_cell].reshape(-1)


def _design_kernel(model: FuzzyLogicModel, z: torch.Tensor) -> torch.Tensor:
    """``A A^T`` ``(m, m)`` of the scaled inputs ``z (m, k)`` without forming ``A``.

    Row j of ``A`` is ``w_j (x) u_j``, the Kronecker product of the cell weights (themselves the
    product of the per-input grade vectors ``phi_r(z_jr)``) and ``u_j = (1, z_j)``, so
    ``(A A^T)_jl = (u_j . u_l) prod_r (phi_r(z_jr) . phi_r(z_lr))``.
    """
    u = torch.cat([torch.ones_like(z[:, :1]), z], dim=1).to(torch.float64)  # (m, k + 1)
    kernel = u @ u.T  # (m, m)
    for r in model.active_inputs:
        phi = model.partitions[r](z[:, r]).to(torch.float64)  # (m, N_r)
        kernel = kernel * (phi @ phi.T)
    return kernel


def _linear_fit(u: torch.Tensor, y: torch.Tensor, ridge: float) -> torch.Tensor:
    """``p_lin (k + 1,)``: least-squares plane of ``y (m,)`` on ``u = (1, z)`` ``(m, k + 1)``,
    with the ridge relative to the mean diagonal (as ``_global_linear_fit``)."""
    gram = u.T @ u  # (k + 1, k + 1)
    eye = torch.eye(gram.shape[0], dtype=gram.dtype, device=gram.device)
    return _pseudo_solve(gram + ridge * gram.diagonal().mean() * eye, u.T @ y)


def _scatter_dual(model: FuzzyLogicModel, z: torch.Tensor, alpha: torch.Tensor) -> torch.Tensor:
    """``A^T alpha`` as ``(n_cells, k + 1)``: sample j adds ``w_ji alpha_j u_j`` to cell i."""
    idx, w = model._active_scaled(z)  # (m, C), (m, C)
    w = w.to(torch.float64)
    w = w / w.sum(dim=1, keepdim=True)
    u = torch.cat([torch.ones_like(z[:, :1]), z], dim=1).to(torch.float64)  # (m, k + 1)
    pieces = (w * alpha[:, None])[:, :, None] * u[:, None, :]  # (m, C, k + 1)
    out = torch.zeros(model.n_cells, u.shape[1], dtype=torch.float64, device=z.device)
    out.index_add_(0, idx.reshape(-1), pieces.reshape(-1, u.shape[1]))
    return out, (idx, w)


def _solve_dual(model: FuzzyLogicModel, z: torch.Tensor, y: torch.Tensor, ridge: float):
    """The regularised SSE minimum through the ``(m, m)`` kernel system (module docstring).

    Returns ``(theta (P,), lambda, fired (n_cells,) bool, residual y - y_hat (m,))``.
    """
    n_coef = model.n_inputs + 1
    n_params = model.n_cells * n_coef
    u = torch.cat([torch.ones_like(z[:, :1]), z], dim=1).to(torch.float64)  # (m, k + 1)
    kernel = _design_kernel(model, z)  # (m, m)
    lam = ridge * float(kernel.diagonal().sum()) / n_params
    p_lin = _linear_fit(u, y, ridge)  # (k + 1,)
    # (A A^T + lambda I) alpha = y - X p_lin
    v = y - u @ p_lin
    kernel.diagonal().add_(lam)
    factor, info = torch.linalg.cholesky_ex(kernel)
    if int(info) == 0:
        alpha = torch.cholesky_solve(v[:, None], factor)[:, 0]
    else:
        warnings.warn(
            f"fit_least_squares: the kernel matrix is singular at ridge={ridge!r}; using the "
            "minimum-norm correction to the global linear fit (eigenvalues below 1e-12 of the "
            "largest dropped)",
            FitWarning,
            stacklevel=4,
        )
        alpha = _pseudo_solve(kernel, v)
    # p = T p_lin + A^T alpha
    delta, (idx, w) = _scatter_dual(model, z, alpha)
    fired = torch.zeros(model.n_cells, dtype=torch.bool, device=z.device)
    fired[idx[w > 0]] = True
    # residual of the fit: v - A A^T alpha = lambda alpha
    return (delta + p_lin[None, :]).reshape(-1), lam, fired, lam * alpha


def _global_linear_fit(blocks, n_coef: int, ridge: float) -> torch.Tensor:
    """``p_lin (k + 1,)``: least-squares plane of all samples on the scaled inputs.

    Its normal matrix is ``T^T A^T A T``, the local blocks summed over their corner pairs.
    """
    gram = sum(g.reshape(-1, n_coef, g.shape[0] // n_coef, n_coef).sum(dim=(0, 2))
               for _, g, _ in blocks.values())  # (k + 1, k + 1)
    rhs = sum(r.reshape(-1, n_coef).sum(dim=0) for _, _, r in blocks.values())  # (k + 1,)
    # (G_lin + lambda_lin I) p_lin = b_lin, lambda_lin relative to the mean diagonal of G_lin
    eye = torch.eye(n_coef, dtype=gram.dtype, device=gram.device)
    gram = gram + ridge * gram.diagonal().mean() * eye
    return _pseudo_solve(gram, rhs)


def _pseudo_solve(matrix: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Minimum-norm solution of a symmetric positive semi-definite system ``(n, n) p = (n,)``."""
    eigenvalues, vectors = torch.linalg.eigh(matrix)
    keep = eigenvalues > 1e-12 * eigenvalues.max()
    # p = V diag(1 / e) V^T b over the eigenpairs above the cut
    return vectors[:, keep] @ ((vectors[:, keep].T @ b) / eigenvalues[keep])


def _solve_dense(normal: torch.Tensor, b: torch.Tensor, ridge: float) -> torch.Tensor:
    factor, info = torch.linalg.cholesky_ex(normal)
    if int(info) == 0:
        return torch.cholesky_solve(b[:, None], factor)[:, 0]
    warnings.warn(
        f"fit_least_squares: the normal matrix is singular at ridge={ridge!r}; using the "
        "minimum-norm correction to the global linear fit (eigenvalues below 1e-12 of the "
        "largest dropped)",
        FitWarning,
        stacklevel=5,
    )
    return _pseudo_solve(normal, b)


def _solve_sparse(normal, b: np.ndarray, ridge: float) -> np.ndarray:
    try:
        # symmetric mode with a minimum-degree ordering of A + A^T: the matrix is SPD, so no
        # pivoting is needed and the factor keeps the symmetric sparsity
        factor = scipy.sparse.linalg.splu(
            normal, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
            options={"SymmetricMode": True},
        )
        return factor.solve(b)
    except RuntimeError:
        warnings.warn(
            f"fit_least_squares: the sparse normal matrix is singular at ridge={ridge!r}; using "
            "the least-squares correction to the global linear fit from LSMR",
            FitWarning,
            stacklevel=5,
        )
        return scipy.sparse.linalg.lsmr(normal, b, atol=1e-14, btol=1e-14)[0]


def _warn_unfired(model: FuzzyLogicModel, fired: torch.Tensor) -> None:
    unfired = torch.nonzero(~fired).flatten()
    if unfired.numel() == 0:
        return
    mfs = model.cell_mf_indices(unfired[:_LISTED_CELLS]).tolist()
    names = [
        "(" + ", ".join(f"{n}={m}" for n, m in zip(model.input_names, row)) + ")" for row in mfs
    ]
    more = unfired.numel() - len(names)
    listing = ", ".join(names) + (f" and {more} more" if more > 0 else "")
    warnings.warn(
        f"fit_least_squares: {unfired.numel()} of {model.n_cells} fuzzy cells are fired by no "
        f"sample (membership index per input): {listing}; their coefficients are the global "
        "linear fit",
        FitWarning,
        stacklevel=4,
    )
