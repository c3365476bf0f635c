"""Iterative fitting of any model (Adam, L-BFGS, Levenberg-Marquardt) with early stopping.

``fit_iterative`` minimises the training MSE (Eq. 7) divided by the variance of the training
target, plus ``weight_decay / 2 * |theta|^2`` on the trained parameters (the normalisation makes
``weight_decay``, ``lr`` and the stopping tests independent of the target's units), for any ``nn.Module`` mapping ``x (B, k) -> (B,)``: the fuzzy-logic model
(the paper's gradient training, learnable peaks) and the FFNN. Methods:

- ``"adam"``: Adam, full batch (one step per iteration) or mini-batch (``batch_size``; one
  iteration is one pass over the shuffled training rows). Dropout acts only here.
- ``"lbfgs"``: L-BFGS with a strong-Wolfe line search, full batch, one update per iteration.
- ``"lm"``: Levenberg-Marquardt / Gauss-Newton, the paper's "Newton gradient-descent": the
  Jacobian of the residuals with respect to the flattened parameters, damped normal equations and
  Nielsen's adaptive damping (Madsen, Nielsen & Tingleff, *Methods for Non-Linear Least Squares
  Problems*, 2004, sec. 3.2). One iteration is one accepted step. For models of up to a few
  thousand parameters (the normal matrix is ``P x P``).
- ``"varpro"`` (FFNN only, CPU): L-BFGS on the hidden weights with the linear output layer solved
  by least squares at every evaluation (variable projection, ``neurofuzzy.ffnn``); one update per
  iteration. The fastest of the four on the FFNNs measured (``bench/README.md``, issue 15).

One history row per iteration describes the weights after it: ``iteration``, ``loss`` (training
MSE), ``r2_train``, and ``loss_val``, ``r2_val`` with validation data. With ``patience`` the fit
stops when the validation MSE has not improved for ``patience`` iterations and the model gets the
best weights back. ``checkpoint(state)`` receives a snapshot of plain tensors and containers
(``torch.save``-able, loadable with ``weights_only=True``); ``resume=state`` continues it so that
the resumed fit reaches the same weights as an uninterrupted one (the global torch RNG, which
dropout draws from, is part of the state and is restored).

A fit that diverges raises ``FitDivergedError`` (a ``ValueError``) at the iteration it happens,
before that iteration's checkpoint, and gives the model its starting weights back: a NaN or
infinite training loss or parameter, or a training loss above ``1e4`` times the larger of its value
before the first step and the target's variance (the loss of predicting the mean). Measured on
a 2-input FFNN (8 tanh units) and a 3 x 3 FLM with learnable peaks, 100 full-batch Adam
iterations: lr <= 0.1 never rose above the start; lr 1 and 10 peaked at 10 to 1800 times the
start and recovered; lr >= 100 peaked at 2e5 to 1e15 times and ended with R^2 from -0.2 to
-2e13. A fit that ends with a negative training R^2 (worse than the mean) warns ``FitWarning``.
"""

from __future__ import annotations

import copy
import math
import time
import warnings
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

import torch
from torch import nn
from torch.func import functional_call, jacrev, vmap

from neurofuzzy.errors import FitWarning
from neurofuzzy.ffnn import VariableProjection
from neurofuzzy.metrics import mse, r2_score

__all__ = ["FitResult", "FitDivergedError", "fit_iterative", "CHECKPOINT_VERSION"]

CHECKPOINT_VERSION = 1

# Largest Jacobian block (rows x parameters) the Levenberg-Marquardt step forms at once.
_JACOBIAN_BLOCK_ELEMENTS = 2**22
# Most rows per Jacobian block (bounds the block-wise reverse mode, quadratic in the rows).
_JACOBIAN_BLOCK_ROWS = 256
# Loss evaluations the L-BFGS strong-Wolfe line search may spend in one iteration.
_LBFGS_LINE_SEARCH_EVALUATIONS = 25
# Damping increases tried in one Levenberg-Marquardt iteration before it is declared converged.
_LM_MAX_TRIALS = 30
# A training loss this many times max(loss before the first step, var(y)) is a divergence.
_DIVERGENCE_FACTOR = 1e4


class FitDivergedError(ValueError):
    """An iterative fit diverged: non-finite loss or parameters, or a loss blown far above its start.

    ``method``, ``iteration``, ``lr`` (the step size used), ``reason`` (what was seen),
    ``suggested_lr`` (a smaller step size to try: the method's default, or a tenth of ``lr``
    when that is already at most the default).
    """

    def __init__(self, method: str, iteration: int, lr: float, reason: str, suggested_lr: float):
        self.method, self.iteration, self.lr = method, iteration, lr
        self.reason, self.suggested_lr = reason, suggested_lr
        super().__init__(
            f"the {method} fit diverged at iteration {iteration}: {reason} (lr={lr:g}); the "
            f"model has its starting weights back; use a smaller lr, e.g. {suggested_lr:g}"
        )


@dataclass
class FitResult:
    """What a fit did: iterations run, wall seconds, and one history row per iteration.

    A resumed fit counts the iterations, seconds and history rows from before the resume too.

    ``history`` rows are dicts with at least ``iteration`` and ``loss`` (training MSE, Eq. 7),
    plus ``r2_train`` and ``r2_val`` (Eq. 6) where they were computed.
    ``best_iteration`` is the iteration of the lowest validation MSE (training MSE without
    validation data). ``stop_reason``: ``"iterations"`` (all run), ``"patience"`` (early stop;
    then ``stopped_early``) or ``"converged"`` (the method could not decrease the loss further).
    """

    iterations: int
    seconds: float
    history: list[dict] = field(default_factory=list)
    best_iteration: int | None = None
    stopped_early: bool = False
    stop_reason: str = "iterations"


def _penalty(params: list[nn.Parameter], weight_decay: float) -> torch.Tensor | float:
    """Weight-decay term ``weight_decay / 2 * sum |theta|^2`` of the objective."""
    if weight_decay == 0.0:
        return 0.0
    return 0.5 * weight_decay * sum((p**2).sum() for p in params)


class _Adam:
    """Adam steps; full batch or shuffled mini-batches (one epoch per iteration)."""

    def __init__(self, model, params, x, y, *, lr, weight_decay, batch_size, seed, scale):
        self.model, self.x, self.y, self.batch_size, self.scale = model, x, y, batch_size, scale
        self.optimizer = torch.optim.Adam(params, lr=lr, weight_decay=weight_decay)
        self.generator = torch.Generator().manual_seed(seed)

    def step(self) -> bool:
        self.model.train()
        n = self.x.shape[0]
        if self.batch_size is None:
            batches = [slice(None)]
        else:
            order = torch.randperm(n, generator=self.generator).to(self.x.device)
            batches = torch.split(order, self.batch_size)
        for batch in batches:
            self.optimizer.zero_grad()
            # Eq. 7 on the batch over var(y); Adam adds weight_decay * theta to the gradient
            (mse(self.model(self.x[batch]), self.y[batch]) / self.scale).backward()
            self.optimizer.step()
        return True

    def state_dict(self) -> dict:
        return {"optimizer": self.optimizer.state_dict(), "generator": self.generator.get_state()}

    def load_state_dict(self, state: dict) -> None:
        self.optimizer.load_state_dict(state["optimizer"])
        self.generator.set_state(state["generator"])


class _LBFGS:
    """One L-BFGS update with a strong-Wolfe line search per iteration, full batch."""

    def __init__(self, model, params, x, y, *, lr, weight_decay, batch_size, seed, scale):
        self.model, self.params, self.x, self.y, self.scale = model, params, x, y, scale
        self.weight_decay = weight_decay
        self.optimizer = torch.optim.LBFGS(
            params,
            lr=lr,
            max_iter=1,
            max_eval=_LBFGS_LINE_SEARCH_EVALUATIONS + 1,
            tolerance_grad=1e-12,
            tolerance_change=1e-16,
            history_size=20,
            line_search_fn="strong_wolfe",
        )

    def _closure(self) -> torch.Tensor:
        self.optimizer.zero_grad()
        # Eq. 7 over var(y), plus the weight-decay term
        loss = mse(self.model(self.x), self.y) / self.scale + _penalty(self.params, self.weight_decay)
        loss.backward()
        return loss

    def step(self) -> bool:
        self.model.eval()
        before = [p.detach().clone() for p in self.params]
        self.optimizer.step(self._closure)
        # torch's L-BFGS returns without a move when the gradient or the directional derivative
        # is below its tolerance: converged
        return any(not torch.equal(p, b) for p, b in zip(self.params, before))

    def state_dict(self) -> dict:
        return {"optimizer": self.optimizer.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        self.optimizer.load_state_dict(state["optimizer"])


class _LevenbergMarquardt:
    """Levenberg-Marquardt steps on the flattened parameters, adaptive damping (Nielsen).

    The objective is ``L(theta) = mean(r^2) / s + wd / 2 |theta|^2`` with residuals
    ``r = model(x) - y`` ``(N,)``, Jacobian ``J = dr / dtheta`` ``(N, P)`` and ``s = var(y)``.
    """

    def __init__(self, model, params, x, y, *, lr, weight_decay, batch_size, seed, scale):
        self.model, self.params, self.x, self.y, self.scale = model, params, x, y, scale
        self.weight_decay = weight_decay
        self.tau = lr
        names = {id(p): name for name, p in model.named_parameters()}
        self.names = [names[id(p)] for p in params]
        self.shapes = [p.shape for p in params]
        self.sizes = [p.numel() for p in params]
        self.mu: float | None = None
        self.nu = 2.0
        self.per_row = True

    def _flat(self) -> torch.Tensor:
        return torch.cat([p.detach().reshape(-1) for p in self.params])  # (P,)

    def _unflatten(self, theta: torch.Tensor) -> dict[str, torch.Tensor]:
        pieces = torch.split(theta, self.sizes)
        return {n: t.view(s) for n, t, s in zip(self.names, pieces, self.shapes)}

    def _assign(self, theta: torch.Tensor) -> None:
        with torch.no_grad():
            for p, piece in zip(self.params, torch.split(theta, self.sizes)):
                p.copy_(piece.view_as(p))

    def _objective(self, theta: torch.Tensor) -> float:
        with torch.no_grad():
            y_hat = functional_call(self.model, self._unflatten(theta.to(self.x.dtype)), (self.x,))
            penalty = 0.5 * self.weight_decay * float((theta**2).sum())
            return float(mse(y_hat.double(), self.y.double())) / self.scale + penalty

    def _jacobian(self, theta: torch.Tensor, x_block: torch.Tensor) -> torch.Tensor:
        """Jacobian ``d model(x_block) / d theta`` ``(b, P)`` of a block of rows ``(b, k)``.

        Per-row reverse mode vectorised over the rows (cost linear in ``b``) where the model
        supports ``vmap``; models with data-dependent control flow in ``forward`` (input checks)
        get reverse mode over the block, vectorised over the ``b`` outputs instead.
        """

        def block_output(flat: torch.Tensor) -> torch.Tensor:
            return functional_call(self.model, self._unflatten(flat), (x_block,))  # (b,)

        def row_output(flat: torch.Tensor, x_row: torch.Tensor) -> torch.Tensor:
            row = x_row.unsqueeze(0)  # (1, k)
            return functional_call(self.model, self._unflatten(flat), (row,)).squeeze(0)  # ()

        if self.per_row:
            try:
                return vmap(jacrev(row_output), in_dims=(None, 0))(theta, x_block)
            except RuntimeError:
                self.per_row = False
        return jacrev(block_output)(theta)

    def _normal_equations(self, theta: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``A = 2/(N s) J'J + wd I`` ``(P, P)`` and gradient ``g = 2/(N s) J'r + wd theta`` ``(P,)``."""
        n, p = self.x.shape[0], theta.numel()
        theta_model = theta.to(self.x.dtype)
        a = torch.zeros(p, p, dtype=torch.float64, device=theta.device)
        g = torch.zeros(p, dtype=torch.float64, device=theta.device)
        rows = max(1, min(_JACOBIAN_BLOCK_ROWS, _JACOBIAN_BLOCK_ELEMENTS // p))
        for start in range(0, n, rows):
            x_block = self.x[start : start + rows]  # (b, k)
            jacobian = self._jacobian(theta_model, x_block).double()  # (b, P)
            with torch.no_grad():
                y_hat = functional_call(self.model, self._unflatten(theta_model), (x_block,))
            residual = (y_hat - self.y[start : start + rows]).double()  # (b,)
            a += jacobian.T @ jacobian
            g += jacobian.T @ residual
        eye = torch.eye(p, dtype=torch.float64, device=theta.device)
        # Hessian of L in the Gauss-Newton approximation and gradient of L
        a = (2.0 / (n * self.scale)) * a + self.weight_decay * eye
        g = (2.0 / (n * self.scale)) * g + self.weight_decay * theta
        return a, g

    def step(self) -> bool:
        self.model.eval()
        theta = self._flat().double()  # (P,)
        a, g = self._normal_equations(theta)
        loss = self._objective(theta)
        if self.mu is None:
            # Madsen et al. (3.14): mu_0 = tau * max_i A_ii (positive even where A = 0)
            largest = max(float(a.diagonal().max()), torch.finfo(torch.float64).tiny)
            self.mu = self.tau * largest
        eye = torch.eye(theta.numel(), dtype=torch.float64, device=theta.device)
        for _ in range(_LM_MAX_TRIALS):
            # (A + mu I) h = -g
            factor, info = torch.linalg.cholesky_ex(a + self.mu * eye)
            if int(info) == 0:
                h = torch.cholesky_solve(-g.unsqueeze(1), factor).squeeze(1)  # (P,)
                new_loss = self._objective(theta + h)
                # predicted decrease L(0) - L_lin(h) = h'(mu h - g) / 2
                predicted = 0.5 * float(h @ (self.mu * h - g))
                gain = (loss - new_loss) / predicted if predicted > 0.0 else -1.0
                if math.isfinite(new_loss) and gain > 0.0:
                    self._assign(theta + h)
                    # Madsen et al. (3.15): mu *= max(1/3, 1 - (2 rho - 1)^3)
                    self.mu *= max(1.0 / 3.0, 1.0 - (2.0 * gain - 1.0) ** 3)
                    self.nu = 2.0
                    return True
            self.mu *= self.nu
            self.nu *= 2.0
        return False

    def state_dict(self) -> dict:
        return {"mu": self.mu, "nu": self.nu}

    def load_state_dict(self, state: dict) -> None:
        self.mu, self.nu = state["mu"], state["nu"]


_METHODS = {"adam": _Adam, "lbfgs": _LBFGS, "lm": _LevenbergMarquardt, "varpro": VariableProjection}
_DEFAULT_LR = {"adam": 1e-2, "lbfgs": 1.0, "lm": 1e-3, "varpro": 1.0}


def _check_data(x, y, x_name: str, y_name: str) -> None:
    if not isinstance(x, torch.Tensor) or not isinstance(y, torch.Tensor):
        raise TypeError(
            f"{x_name} and {y_name} must be torch.Tensor, got {type(x).__name__} and "
            f"{type(y).__name__}"
        )
    if x.ndim != 2 or y.ndim != 1 or x.shape[0] != y.shape[0]:
        raise ValueError(
            f"{x_name} must be (N, k) and {y_name} (N,), got {tuple(x.shape)} and {tuple(y.shape)}"
        )
    if x.shape[0] == 0:
        raise ValueError(f"{x_name} has no rows")
    for name, tensor in ((x_name, x), (y_name, y)):
        if not bool(torch.isfinite(tensor).all()):
            raise ValueError(f"{name} contains NaN or infinite values")


def _positive_int(value, name: str) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")


def _trained_parameters(model: nn.Module, parameters) -> list[nn.Parameter]:
    own = {id(p) for p in model.parameters()}
    if parameters is None:
        params = [p for p in model.parameters() if p.requires_grad]
    else:
        params = list(parameters)
        foreign = [i for i, p in enumerate(params) if id(p) not in own]
        if foreign:
            raise ValueError(f"parameters at positions {foreign} are not parameters of the model")
    if not params:
        raise ValueError("the model has no trainable parameters to fit")
    return params


def _evaluate(model, iteration, x, y, x_val, y_val) -> dict:
    """History row of the current weights: training and validation MSE (Eq. 7) and R^2 (Eq. 6)."""
    if model.training:
        model.eval()
    with torch.no_grad():
        y_hat = model(x)
        row = {
            "iteration": iteration,
            "loss": float(mse(y_hat, y)),
            "r2_train": float(r2_score(y_hat, y)),
        }
        if x_val is not None:
            y_hat_val = model(x_val)
            row["loss_val"] = float(mse(y_hat_val, y_val))
            row["r2_val"] = float(r2_score(y_hat_val, y_val))
    return row


def _snapshot(state: dict) -> dict:
    """A deep copy of a state dict, detached from the live tensors."""
    return copy.deepcopy(state)


def _weights(model: nn.Module) -> dict[str, torch.Tensor]:
    """A copy of the model's state dict (its tensors cloned; a tenth of ``_snapshot``'s cost)."""
    return {name: value.detach().clone() for name, value in model.state_dict().items()}


def _checkpoint_state(method, model, stepper, history, best, since_best, seconds) -> dict:
    """Snapshot of a fit after its last history row, for ``resume``: plain tensors and numbers."""
    device = next(model.parameters()).device
    state = {
        "version": CHECKPOINT_VERSION,
        "method": method,
        "iteration": len(history),
        "seconds": seconds,
        "model": _snapshot(model.state_dict()),
        "optimizer": _snapshot(stepper.state_dict()),
        "history": [dict(row) for row in history],
        "best": _snapshot(best),
        "since_best": since_best,
        "rng": torch.get_rng_state(),
    }
    if device.type == "cuda":
        state["cuda_rng"] = torch.cuda.get_rng_state(device)
    return state


def fit_iterative(
    model: nn.Module,
    x: torch.Tensor,
    y: torch.Tensor,
    *,
    x_val: torch.Tensor | None = None,
    y_val: torch.Tensor | None = None,
    method: str = "adam",
    iterations: int = 1000,
    lr: float | None = None,
    weight_decay: float = 0.0,
    batch_size: int | None = None,
    patience: int | None = None,
    parameters: Iterable[nn.Parameter] | None = None,
    seed: int = 0,
    callback: Callable[[int, dict], None] | None = None,
    checkpoint: Callable[[dict], None] | None = None,
    checkpoint_every: int | None = None,
    resume: dict | None = None,
    progress=None,
) -> FitResult:
    """Fit ``model`` to ``(x, y)`` by minimising the MSE (Eq. 7) iteratively.

    Args:
        model: any module mapping ``x (B, k) -> (B,)``; fitted in place.
        x, y: training data ``(N, k)``, ``(N,)``; moved to the device and dtype of the parameters.
        x_val, y_val: validation data ``(M, k)``, ``(M,)``, both or neither.
        method: ``"adam"``, ``"lbfgs"``, ``"lm"`` or ``"varpro"`` (see the module docstring).
        iterations: total number of iterations (a resumed fit counts those already run).
        lr: Adam step size (default 1e-2); L-BFGS and ``"varpro"`` initial step (default 1.0); for ``"lm"`` the
            initial damping relative to the largest diagonal element of the normal matrix
            (default 1e-3).
        weight_decay: ``wd`` of the term ``wd / 2 * |theta|^2`` added to the objective.
        batch_size: mini-batch rows for Adam; ``None`` is full batch (the only mode of the others).
        patience: stop when the validation MSE has not improved for this many iterations and
            restore the weights of the best iteration; needs validation data. ``None`` runs all
            iterations and keeps the last weights.
        parameters: the parameters to fit (default all that require grad); others stay fixed.
        seed: seed of the mini-batch shuffling.
        callback: ``callback(iteration, row)`` after every iteration with the history row.
        checkpoint: ``checkpoint(state)`` every ``checkpoint_every`` iterations.
        resume: a state given to ``checkpoint`` by an earlier call with the same arguments.
        progress: a tqdm-like object; ``update(1)`` per iteration and, if it has one,
            ``set_postfix(row_without_iteration, refresh=False)``.

    Returns:
        ``FitResult``; the model holds the fitted (or, with ``patience``, the best) weights.

    Raises:
        FitDivergedError: the fit diverged (see the module docstring); the model has the weights
            it started with.
    """
    if not isinstance(model, nn.Module):
        raise TypeError(f"model must be a torch.nn.Module, got {type(model).__name__}")
    if method not in _METHODS:
        raise ValueError(f'Invalid method "{method}". Must be one of {list(_METHODS)}')
    _check_data(x, y, "x", "y")
    if (x_val is None) != (y_val is None):
        raise ValueError("give both x_val and y_val, or neither")
    if x_val is not None:
        _check_data(x_val, y_val, "x_val", "y_val")
        if x_val.shape[1] != x.shape[1]:
            raise ValueError(f"x_val has {x_val.shape[1]} columns, x has {x.shape[1]}")
    _positive_int(iterations, "iterations")
    lr = _DEFAULT_LR[method] if lr is None else lr
    if not (lr > 0.0 and math.isfinite(lr)):
        raise ValueError(f"lr must be a positive finite number, got {lr!r}")
    if not (weight_decay >= 0.0 and math.isfinite(weight_decay)):
        raise ValueError(f"weight_decay must be a finite number >= 0, got {weight_decay!r}")
    if batch_size is not None:
        _positive_int(batch_size, "batch_size")
        if method != "adam":
            raise ValueError(f'batch_size is only for method "adam"; "{method}" is full batch')
    if patience is not None:
        _positive_int(patience, "patience")
        if x_val is None:
            raise ValueError("patience (early stopping) needs validation data x_val, y_val")
    if (checkpoint is None) != (checkpoint_every is None):
        raise ValueError("give both checkpoint and checkpoint_every, or neither")
    if checkpoint_every is not None:
        _positive_int(checkpoint_every, "checkpoint_every")

    params = _trained_parameters(model, parameters)
    device, dtype = params[0].device, params[0].dtype
    x, y = x.to(device=device, dtype=dtype), y.to(device=device, dtype=dtype)
    if x_val is not None:
        x_val = x_val.to(device=device, dtype=dtype)
        y_val = y_val.to(device=device, dtype=dtype)
    # The objective is the MSE over the variance of the training target (1 - R^2 on the
    # training rows) plus the weight-decay term: weight_decay, lr and the stopping tests then mean
    # the same whatever the target's units (C_l ~ 1e-3 or C_N ~ 1).
    variance = float(y.double().var()) if y.numel() > 1 else 0.0
    scale = variance if variance > 0.0 else 1.0
    stepper = _METHODS[method](
        model, params, x, y, lr=lr, weight_decay=weight_decay, batch_size=batch_size, seed=seed, scale=scale
    )
    was_training = model.training

    history: list[dict] = []
    best = {"iteration": None, "loss": math.inf, "state": None}
    since_best, done, seconds_before, start_loss = 0, 0, 0.0, None
    if resume is not None:
        if resume.get("version") != CHECKPOINT_VERSION or resume.get("method") != method:
            raise ValueError(
                f"resume state is version {resume.get('version')!r} of method "
                f"{resume.get('method')!r}; expected version {CHECKPOINT_VERSION} of {method!r}"
            )
        model.load_state_dict(resume["model"])
        stepper.load_state_dict(_snapshot(resume["optimizer"]))
        history = [dict(row) for row in resume["history"]]
        best = _snapshot(resume["best"])
        since_best, done = resume["since_best"], resume["iteration"]
        seconds_before = resume["seconds"]
        torch.set_rng_state(resume["rng"])
        if device.type == "cuda":
            torch.cuda.set_rng_state(resume["cuda_rng"], device)
        start_loss = resume.get("start_loss")
    if start_loss is None:
        start_loss = _evaluate(model, 0, x, y, None, None)["loss"]
    start_state = _weights(model)

    def diverged(iteration: int, loss: float) -> FitDivergedError | None:
        """The error of a diverged iteration, or ``None``."""
        reference = max(start_loss, variance)
        if not math.isfinite(loss):
            reason = f"the training loss (MSE) is {loss}"
        elif not bool(torch.isfinite(torch.cat([p.detach().reshape(-1) for p in params])).all()):
            reason = "the parameters are not finite"
        elif loss > _DIVERGENCE_FACTOR * reference:
            reason = (
                f"the training loss (MSE) {loss:.3g} is {loss / reference:.2g} times its start "
                f"{start_loss:.3g} (or var(y) {variance:.3g})"
            )
        else:
            return None
        suggested = _DEFAULT_LR[method] if lr > _DEFAULT_LR[method] else lr / 10.0
        return FitDivergedError(method, iteration, lr, reason, suggested)

    started = time.perf_counter()
    stop_reason = "iterations"
    for iteration in range(done + 1, iterations + 1):
        progressed = stepper.step()
        # a stepper that evaluates the model itself reports the row from its own forward pass
        row = (stepper.row(iteration, x, y, x_val, y_val) if hasattr(stepper, "row")
               else _evaluate(model, iteration, x, y, x_val, y_val))
        error = diverged(iteration, row["loss"])
        if error is not None:
            model.load_state_dict(start_state)
            model.train(was_training)
            raise error
        history.append(row)
        score = row["loss_val"] if x_val is not None else row["loss"]
        if score < best["loss"]:
            best_state = _weights(model) if patience is not None else None
            best = {"iteration": iteration, "loss": score, "state": best_state}
            since_best = 0
        else:
            since_best += 1
        if checkpoint is not None and iteration % checkpoint_every == 0:
            seconds = seconds_before + time.perf_counter() - started
            state = _checkpoint_state(method, model, stepper, history, best, since_best, seconds)
            checkpoint({**state, "start_loss": start_loss})
        if callback is not None:
            callback(iteration, dict(row))
        if progress is not None:
            progress.update(1)
            if hasattr(progress, "set_postfix"):
                values = {k: v for k, v in row.items() if k != "iteration"}
                progress.set_postfix(values, refresh=False)
        if patience is not None and since_best >= patience:
            stop_reason = "patience"
            break
        if not progressed:
            stop_reason = "converged"
            break

    if patience is not None and best["state"] is not None:
        model.load_state_dict(best["state"])
    model.train(was_training)
    if variance > 0.0:
        r2_train = _evaluate(model, len(history), x, y, None, None)["r2_train"]
        if r2_train < 0.0:
            warnings.warn(
                f"the {method} fit ended with training R^2 = {r2_train:.3g} < 0, worse than "
                f"predicting the target's mean; try another lr (now {lr:g}) or more iterations",
                FitWarning,
                stacklevel=2,
            )
    return FitResult(
        iterations=len(history),
        seconds=seconds_before + time.perf_counter() - started,
        history=history,
        best_iteration=best["iteration"],
        stopped_early=stop_reason == "patience",
        stop_reason=stop_reason,
    )
