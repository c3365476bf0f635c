"""Feed-forward neural network (multilayer perceptron): the paper's independent check on the FLM.

The FFNN takes the same physical inputs as the fuzzy-logic model and scales them inside with the
training range (buffers ``x_min``, ``x_max``) to [-1, 1]; it predicts the standardised target
and maps it back with the training mean and standard deviation (buffers ``y_mean``, ``y_std``),
so its weights see inputs and outputs of order one whatever the units. It is trained on the MSE
(Eq. 7) by ``neurofuzzy.training.fit_iterative``; its method ``"varpro"`` is this module's
``VariableProjection``, the default fit of an FFNN in the trainer.

``"varpro"`` is a full-batch quasi-Newton fit made for the FFNN: float64 throughout (the
weights are copied into the model, in its dtype, after every iteration), the linear output layer
solved by least squares at every evaluation (variable projection: L-BFGS moves the hidden
weights only; on Mackey-Glass it reaches a test RMSE of 0.003 in about 150 iterations instead of
1000), the gradient by a hand-written backward pass over the ``Linear``/activation layers (about
a third of the cost of autograd on these small nets), L-BFGS (Nocedal & Wright, *Numerical
Optimization*, 2nd ed., Alg. 7.4, the two-loop recursion) with a strong-Wolfe line search
(Alg. 3.5 and 3.6, cubic interpolation). The vector algebra of L-BFGS runs in numpy, the forward
and backward passes in torch, so the thread count is torch's, and it runs on the CPU only.
Measured on Mackey-Glass (16-16 tanh, the same 400 rows, ``bench/mackey_glass.py``): test RMSE
0.003 in less time than scikit-learn's ``MLPRegressor`` with L-BFGS takes to reach it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import torch
from torch import nn

from neurofuzzy.flm import _dtype_from
from neurofuzzy.metrics import mse, r2_score

__all__ = ["FFNN", "ACTIVATIONS", "VariableProjection"]

ACTIVATIONS: dict[str, type[nn.Module]] = {
    "tanh": nn.Tanh,
    "relu": nn.ReLU,
    "sigmoid": nn.Sigmoid,
    "gelu": nn.GELU,
    "silu": nn.SiLU,
    "elu": nn.ELU,
    "softplus": nn.Softplus,
}


class FFNN(nn.Module):
    """Multilayer perceptron ``x (B, k) -> y_hat (B,)`` with input and target scaling buffers.

    Args:
        n_inputs: number of inputs k.
        hidden: widths of the hidden layers (an empty sequence is a linear model).
        activation: name of the hidden-layer activation, one of ``ACTIVATIONS``.
        dropout: dropout probability after every hidden activation, in [0, 1).
        x_min, x_max: ``(k,)`` training range of the physical inputs (defaults 0 and 1),
            ``x_max > x_min`` elementwise; the inputs are mapped to [-1, 1] over it.
        y_mean, y_std: training mean and standard deviation (> 0) of the target.
        input_names: k names (default ``x0 .. x{k-1}``), used by the export.
        dtype: floating dtype of the weights (a ``torch.dtype`` or its name).
        device: where the parameters and buffers live.

    Attributes:
        layers: the ``nn.Sequential`` of linear layers, activations and dropout, on scaled inputs.
        hparams: JSON-serialisable constructor keywords: ``FFNN(**m.hparams)`` rebuilds the
            model, ``load_state_dict`` its weights.
    """

    def __init__(
        self,
        n_inputs: int,
        hidden: Sequence[int] = (32, 32),
        activation: str = "tanh",
        dropout: float = 0.0,
        *,
        x_min=None,
        x_max=None,
        y_mean: float = 0.0,
        y_std: float = 1.0,
        input_names: Sequence[str] | None = None,
        dtype: torch.dtype | str = torch.float32,
        device: torch.device | str | None = None,
    ) -> None:
        super().__init__()
        if isinstance(n_inputs, bool) or not isinstance(n_inputs, int) or n_inputs < 1:
            raise ValueError(f"n_inputs must be an integer >= 1, got {n_inputs!r}")
        widths = list(hidden)
        if any(isinstance(w, bool) or not isinstance(w, int) or w < 1 for w in widths):
            raise ValueError(f"hidden must be a sequence of positive integers, got {hidden!r}")
        if activation not in ACTIVATIONS:
            raise ValueError(
                f'Invalid activation "{activation}". Must be one of {list(ACTIVATIONS)}'
            )
        if not 0.0 <= dropout < 1.0:
            raise ValueError(f"dropout must be in [0, 1), got {dropout!r}")
        if not y_std > 0.0:
            raise ValueError(f"y_std must be positive, got {y_std!r}")
        names = [f"x{r}" for r in range(n_inputs)] if input_names is None else list(input_names)
        if len(names) != n_inputs or len(set(names)) != n_inputs:
            raise ValueError(f"input_names must be {n_inputs} unique names, got {input_names!r}")
        dtype = _dtype_from(dtype)
        factory = {"dtype": dtype, "device": device}

        lo = self._range(x_min, 0.0, "x_min", n_inputs, factory)
        hi = self._range(x_max, 1.0, "x_max", n_inputs, factory)
        empty = [
            f"{names[r]}: [{lo[r].item()!r}, {hi[r].item()!r}]"
            for r in range(n_inputs)
            if not hi[r] > lo[r]
        ]
        if empty:
            raise ValueError(f"x_max must exceed x_min for every input; got {', '.join(empty)}")
        self.register_buffer("x_min", lo)
        self.register_buffer("x_max", hi)
        self.register_buffer("y_mean", torch.tensor(float(y_mean), **factory))
        self.register_buffer("y_std", torch.tensor(float(y_std), **factory))

        modules: list[nn.Module] = []
        width_in = n_inputs
        for width in widths:
            modules += [nn.Linear(width_in, width, **factory), ACTIVATIONS[activation]()]
            if dropout > 0.0:
                modules.append(nn.Dropout(dropout))
            width_in = width
        modules.append(nn.Linear(width_in, 1, **factory))
        self.layers = nn.Sequential(*modules)

        self.n_inputs = n_inputs
        self.input_names = names
        self.hparams = {
            "n_inputs": n_inputs,
            "hidden": widths,
            "activation": activation,
            "dropout": float(dropout),
            "x_min": lo.tolist(),
            "x_max": hi.tolist(),
            "y_mean": float(y_mean),
            "y_std": float(y_std),
            "input_names": names,
            "dtype": str(dtype).removeprefix("torch."),
        }

    @staticmethod
    def _range(value, default: float, key: str, n_inputs: int, factory: dict) -> torch.Tensor:
        if value is None:
            return torch.full((n_inputs,), default, **factory)
        vec = torch.as_tensor(value).to(**factory).reshape(-1).clone()
        if vec.numel() != n_inputs:
            raise ValueError(f"{key} must have shape ({n_inputs},), got {vec.numel()} values")
        if not bool(torch.isfinite(vec).all()):
            raise ValueError(f"{key} must be finite, got {vec.tolist()}")
        return vec

    @classmethod
    def from_dataset(cls, dataset, **options) -> FFNN:
        """An FFNN with the inputs, training range and target statistics of a ``FlightDataset``.

        ``options`` are the other constructor keywords (``hidden``, ``activation``, ...).
        """
        return cls(
            dataset.n_inputs,
            x_min=dataset.x_min,
            x_max=dataset.x_max,
            y_mean=dataset.y_mean,
            y_std=dataset.y_std,
            input_names=dataset.inputs,
            **options,
        )

    @property
    def n_parameters(self) -> int:
        """Number of weights and biases."""
        return sum(p.numel() for p in self.parameters())

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Prediction ``y_hat (B,)`` in target units for physical inputs ``x (B, k)``."""
        if x.ndim != 2 or x.shape[1] != self.n_inputs:
            raise ValueError(f"x must have shape (B, {self.n_inputs}), got {tuple(x.shape)}")
        x = x.to(self.x_min.dtype)
        # inputs to [-1, 1] over the training range
        z = 2.0 * (x - self.x_min) / (self.x_max - self.x_min) - 1.0  # (B, k)
        out = self.layers(z).squeeze(-1)  # (B, 1) -> (B,)
        # standardised target back to its units
        return out * self.y_std + self.y_mean

    def extra_repr(self) -> str:
        return f"inputs={self.input_names}"


# Derivative of each activation from its input h and output a (the modules' default options).
_DERIVATIVES = {
    nn.Tanh: lambda h, a: 1.0 - a * a,
    nn.Sigmoid: lambda h, a: a * (1.0 - a),
    nn.ReLU: lambda h, a: (h > 0).to(h.dtype),
    nn.Softplus: lambda h, a: torch.sigmoid(h),
    nn.ELU: lambda h, a: torch.where(h > 0, torch.ones_like(h), a + 1.0),
    nn.SiLU: lambda h, a: torch.sigmoid(h) * (1.0 + h * (1.0 - torch.sigmoid(h))),
    # exact GELU h Phi(h): Phi(h) + h phi(h)
    nn.GELU: lambda h, a: 0.5 * (1.0 + torch.erf(h / math.sqrt(2.0)))
    + h * torch.exp(-0.5 * h * h) / math.sqrt(2.0 * math.pi),
}
# Strong-Wolfe constants (sufficient decrease, curvature) and evaluations per line search.
_WOLFE = (1e-4, 0.9)
_LINE_SEARCH_EVALUATIONS = 25
# Curvature pairs kept by the variable-projection L-BFGS, and its convergence tolerance.
_HISTORY_SIZE = 10
_TOLERANCE = 1e-10


class _Objective:
    """``L(theta) = mean((f(z) - t)^2) + wd / 2 |theta|^2`` of an FFNN on standardised targets,
    with the linear output layer solved for (variable projection).

    ``z`` are the inputs scaled to [-1, 1] and ``t = (y - y_mean) / y_std``, so ``L`` is the MSE
    (Eq. 7) over the training variance plus the weight decay, as in ``fit_iterative``. The
    output layer's weights and bias ``c`` enter ``L`` linearly through the last hidden layer's
    activations ``a (B, w)``: for given hidden weights ``theta`` they are the ridge solution
    ``([a 1]^T [a 1] + (B wd / 2 + eps) I) c = [a 1]^T t`` (``eps`` = 1e-10 of the mean diagonal),
    and ``L(theta) = min_c L(theta, c)`` is minimised over the hidden weights alone; its gradient
    is that of ``L`` at the solved ``c`` (Golub & Pereyra, SIAM J. Numer. Anal. 10, 1973).
    """

    def __init__(self, model: FFNN, x: torch.Tensor, y: torch.Tensor, weight_decay: float):
        self.linears = [m for m in model.layers if isinstance(m, nn.Linear)]
        self.activations = [type(m) for m in model.layers if type(m) in _DERIVATIVES]
        self.shapes = [(m.out_features, m.in_features) for m in self.linears[:-1]]
        self.weight_decay = weight_decay
        lo, hi = model.x_min.double(), model.x_max.double()
        self.scale = (lo, hi, float(model.y_mean), float(model.y_std))
        self.z, self.t = self.inputs(x), self.targets(y)
        # (theta, output layer c, training MSE without the weight decay) of the last evaluation
        self.last: tuple[np.ndarray, torch.Tensor, float] | None = None

    def inputs(self, x: torch.Tensor) -> torch.Tensor:
        lo, hi, _, _ = self.scale
        return 2.0 * (x.double() - lo) / (hi - lo) - 1.0  # (B, k) in [-1, 1] over the range

    def targets(self, y: torch.Tensor) -> torch.Tensor:
        _, _, mean, std = self.scale
        return (y.double() - mean) / std  # (B,)

    def theta(self) -> np.ndarray:
        """The hidden weights and biases as one float64 vector (``nn.Sequential`` order)."""
        pieces = [torch.cat([m.weight.detach().reshape(-1), m.bias.detach()]) for m in self.linears[:-1]]
        out = torch.cat(pieces) if pieces else torch.zeros(0)
        return out.double().numpy().copy()

    def _hidden(self, theta: np.ndarray, z: torch.Tensor):
        """Pre-activations and activations of every hidden layer: ``(layers, inputs, pre)``."""
        layers, i = [], 0
        vector = torch.from_numpy(theta)
        for rows, cols in self.shapes:
            weight = vector[i:i + rows * cols].view(rows, cols)
            i += rows * cols
            layers.append((weight, vector[i:i + rows]))
            i += rows
        inputs, pre = [z], []
        for (weight, bias), act in zip(layers, self.activations):
            h = torch.addmm(bias, inputs[-1], weight.T)  # (B, width)
            pre.append(h)
            inputs.append(_ACTIVATION_FUNCTIONS[act](h))
        return layers, inputs, pre

    def _output_layer(self, a: torch.Tensor) -> torch.Tensor:
        """Ridge solution ``c (w + 1,)`` of the output layer on the last activations ``a (B, w)``."""
        design = torch.cat([a, torch.ones_like(a[:, :1])], dim=1)  # (B, w + 1)
        gram = design.T @ design
        eye = torch.eye(gram.shape[0], dtype=gram.dtype)
        damping = 0.5 * design.shape[0] * self.weight_decay + 1e-10 * float(gram.diagonal().mean())
        return torch.linalg.solve(gram + damping * eye, design.T @ self.t)

    def output_layer(self, theta: np.ndarray) -> torch.Tensor:
        if self.last is not None and np.array_equal(self.last[0], theta):
            return self.last[1]
        _, inputs, _ = self._hidden(theta, self.z)
        return self._output_layer(inputs[-1])

    def predict(self, theta: np.ndarray, z: torch.Tensor) -> torch.Tensor:
        """Standardised prediction ``(B,)`` of the scaled inputs ``z (B, k)``."""
        c = self.output_layer(theta)
        _, inputs, _ = self._hidden(theta, z)
        return inputs[-1] @ c[:-1] + c[-1]

    def __call__(self, theta: np.ndarray) -> tuple[float, np.ndarray]:
        """``(L, dL/dtheta)`` by a forward pass, the output solve and a hand-written backward pass."""
        layers, inputs, pre = self._hidden(theta, self.z)
        c = self._output_layer(inputs[-1])
        weight_out = c[:-1]
        residual = inputs[-1] @ weight_out + c[-1] - self.t  # (B,)
        n = residual.shape[0]
        # dL/d(last activations) = 2 r c_w^T / n, then back through every hidden layer
        delta = (2.0 / n) * residual[:, None] * weight_out[None, :]  # (B, w)
        grads = []
        for i in range(len(layers) - 1, -1, -1):
            delta = delta * _DERIVATIVES[self.activations[i]](pre[i], inputs[i + 1])
            grads.append((delta.T @ inputs[i], delta.sum(dim=0)))  # dL/dW (out, in), dL/db (out,)
            if i > 0:
                delta = delta @ layers[i][0]  # (B, width of layer i - 1)
        grad = torch.cat([torch.cat([gw.reshape(-1), gb]) for gw, gb in reversed(grads)])
        loss = float(residual @ residual) / n
        self.last = (theta.copy(), c, loss)
        if self.weight_decay > 0.0:
            vector = torch.from_numpy(theta)
            loss += 0.5 * self.weight_decay * (float(vector @ vector) + float(c @ c))
            grad = grad + self.weight_decay * vector
        return loss, grad.numpy()

    def assign(self, model: FFNN, theta: np.ndarray) -> None:
        c = self.output_layer(theta)
        layers, _, _ = self._hidden(theta, self.z[:1])
        with torch.no_grad():
            for linear, (weight, bias) in zip(self.linears[:-1], layers):
                linear.weight.copy_(weight)
                linear.bias.copy_(bias)
            self.linears[-1].weight.copy_(c[:-1][None, :])
            self.linears[-1].bias.copy_(c[-1:])


_ACTIVATION_FUNCTIONS = {
    nn.Tanh: torch.tanh,
    nn.Sigmoid: torch.sigmoid,
    nn.ReLU: torch.relu,
    nn.Softplus: nn.functional.softplus,
    nn.ELU: nn.functional.elu,
    nn.SiLU: nn.functional.silu,
    nn.GELU: nn.functional.gelu,
}


def _cubic_minimum(a, fa, ga, b, fb, gb, low, high) -> float:
    """Minimiser of the cubic through ``(a, fa, ga)``, ``(b, fb, gb)``, clipped to ``[low, high]``
    (Nocedal & Wright eq. 3.59); the midpoint where the cubic has no minimum."""
    d1 = ga + gb - 3.0 * (fa - fb) / (a - b)
    square = d1 * d1 - ga * gb
    if square < 0.0:
        return 0.5 * (low + high)
    d2 = math.copysign(math.sqrt(square), b - a)
    t = b - (b - a) * (gb + d2 - d1) / (gb - ga + 2.0 * d2)
    return min(max(t, low), high) if math.isfinite(t) else 0.5 * (low + high)


def _strong_wolfe(objective, theta, f0, g0, direction, step):
    """Step ``t`` along ``direction`` with ``f(t) <= f0 + c1 t f'(0)`` and ``|f'(t)| <= c2
    |f'(0)|`` (Nocedal & Wright Alg. 3.5, zoom Alg. 3.6). Returns ``(t, f, g, evaluations)``;
    ``t = 0`` when no decrease was found."""
    c1, c2 = _WOLFE
    slope0 = float(g0 @ direction)
    previous = (0.0, f0, slope0)
    evaluations = 0
    bracket = None
    while evaluations < _LINE_SEARCH_EVALUATIONS:
        f, g = objective(theta + step * direction)
        evaluations += 1
        slope = float(g @ direction)
        if not math.isfinite(f) or f > f0 + c1 * step * slope0 or (evaluations > 1 and f >= previous[1]):
            bracket = (previous, (step, f, slope))
            break
        if abs(slope) <= -c2 * slope0:
            return step, f, g, evaluations
        if slope >= 0.0:
            bracket = ((step, f, slope), previous)
            break
        previous = (step, f, slope)
        step *= 2.0
    if bracket is None:
        return previous[0], *(objective(theta + previous[0] * direction) if previous[0] else (f0, g0)), evaluations
    (lo_t, lo_f, lo_s), (hi_t, hi_f, hi_s) = bracket
    best = (lo_t, lo_f, None)
    while evaluations < _LINE_SEARCH_EVALUATIONS:
        if not math.isfinite(hi_f):
            step = 0.5 * (lo_t + hi_t)
        else:
            low, high = sorted((lo_t, hi_t))
            margin = 0.1 * (high - low)
            step = _cubic_minimum(lo_t, lo_f, lo_s, hi_t, hi_f, hi_s, low + margin, high - margin)
        f, g = objective(theta + step * direction)
        evaluations += 1
        slope = float(g @ direction)
        if not math.isfinite(f) or f > f0 + c1 * step * slope0 or f >= lo_f:
            hi_t, hi_f, hi_s = step, f, slope
        else:
            if abs(slope) <= -c2 * slope0:
                return step, f, g, evaluations
            if slope * (hi_t - lo_t) >= 0.0:
                hi_t, hi_f, hi_s = lo_t, lo_f, lo_s
            lo_t, lo_f, lo_s = step, f, slope
            best = (step, f, g)
        if abs(hi_t - lo_t) < 1e-12 * max(1.0, abs(lo_t)):
            break
    step, f, g = best
    if step == 0.0:
        return 0.0, f0, g0, evaluations
    if g is None:
        f, g = objective(theta + step * direction)
    return step, f, g, evaluations


class VariableProjection:
    """Stepper of ``fit_iterative(method="varpro")`` for an ``FFNN``: one L-BFGS iteration on the
    hidden weights of ``_Objective`` (the output layer solved at every evaluation), then the
    weights are written into the model (float64 inside, the model's dtype outside).

    L-BFGS: Nocedal & Wright Alg. 7.4 (two-loop recursion, ``H_0 = gamma I``) with the
    strong-Wolfe line search ``_strong_wolfe`` starting at the step ``lr`` (the first iteration
    at ``lr / |g|_1`` when that is smaller). ``step()`` is ``False`` (converged) when the line
    search finds no decrease, the largest gradient component or the relative decrease of the
    objective falls below ``_TOLERANCE``.
    """

    def __init__(self, model, params, x, y, *, lr, weight_decay, batch_size, seed, scale):
        if not isinstance(model, FFNN):
            raise ValueError(f'method "varpro" fits an FFNN, got {type(model).__name__}')
        if {id(p) for p in params} != {id(p) for p in model.parameters()}:
            raise ValueError('method "varpro" fits every parameter of the FFNN; parameters= '
                             "cannot select some of them")
        unknown = [type(m).__name__ for m in model.layers
                   if not isinstance(m, (nn.Linear, nn.Dropout)) and type(m) not in _DERIVATIVES]
        if unknown:
            raise ValueError(f'method "varpro" has no derivative for the layer(s) {unknown}')
        if x.device.type != "cpu":
            raise ValueError(f'method "varpro" runs on the CPU (numpy L-BFGS); the data are on {x.device}')
        self.model, self.lr = model, lr
        self.objective = _Objective(model, x, y, weight_decay)
        self.theta = self.objective.theta()
        self.f, self.g = self.objective(self.theta) if self.theta.size else (0.0, self.theta)
        self.pairs: list[tuple[np.ndarray, np.ndarray, float]] = []  # (s, y, 1 / s^T y)
        self.variance = float(((y.double() - y.double().mean()) ** 2).mean())  # denominator of Eq. 6

    def _direction(self) -> np.ndarray:
        """``-H g`` by the two-loop recursion (Nocedal & Wright Alg. 7.4)."""
        q = self.g.copy()
        alphas = []
        for s_i, y_i, rho_i in reversed(self.pairs):
            alpha = rho_i * float(s_i @ q)
            q -= alpha * y_i
            alphas.append(alpha)
        if self.pairs:
            s_k, y_k, _ = self.pairs[-1]
            q *= float(s_k @ y_k) / float(y_k @ y_k)  # H_0 = gamma I
        for (s_i, y_i, rho_i), alpha in zip(self.pairs, reversed(alphas)):
            q += (alpha - rho_i * float(y_i @ q)) * s_i
        return -q

    def step(self) -> bool:
        if self.model.training:
            self.model.eval()
        if self.theta.size == 0:  # no hidden layer: the output solve is the whole fit
            self.objective.assign(self.model, self.theta)
            return False
        direction = self._direction()
        initial = self.lr if self.pairs else min(self.lr, self.lr / max(float(np.abs(self.g).sum()), 1e-300))
        step, f_new, g_new, _ = _strong_wolfe(self.objective, self.theta, self.f, self.g, direction, initial)
        if step == 0.0:
            self.objective.assign(self.model, self.theta)
            return False
        s_k, y_k = step * direction, g_new - self.g
        curvature = float(s_k @ y_k)
        if curvature > 1e-12 * float(y_k @ y_k):
            self.pairs.append((s_k, y_k, 1.0 / curvature))
            del self.pairs[:-_HISTORY_SIZE]
        decrease = self.f - f_new
        self.theta, self.f, self.g = self.theta + s_k, f_new, g_new
        self.objective.assign(self.model, self.theta)
        small = float(np.abs(self.g).max()) < _TOLERANCE or decrease <= _TOLERANCE * max(abs(self.f), 1e-300)
        return not small

    def row(self, iteration: int, x, y, x_val, y_val) -> dict:
        """The history row of ``fit_iterative`` (``_evaluate``'s keys: MSE, Eq. 7, and R^2,
        Eq. 6) from the float64 weights, without the ``nn.Module`` calls."""
        _, _, mean, std = self.objective.scale
        out = {"iteration": iteration}
        last = self.objective.last
        with torch.no_grad():
            if last is not None and np.array_equal(last[0], self.theta):
                # the line search's last evaluation: its MSE of the standardised target
                out["loss"] = last[2] * std**2
                out["r2_train"] = 1.0 - out["loss"] / self.variance
            else:
                y_hat = self.objective.predict(self.theta, self.objective.z) * std + mean
                out["loss"], out["r2_train"] = float(mse(y_hat, y.double())), float(r2_score(y_hat, y.double()))
            if x_val is not None:
                y_hat = self.objective.predict(self.theta, self.objective.inputs(x_val)) * std + mean
                out["loss_val"] = float(mse(y_hat, y_val.double()))
                out["r2_val"] = float(r2_score(y_hat, y_val.double()))
        return out

    def state_dict(self) -> dict:
        def stack(i):
            return torch.from_numpy(np.array([pair[i] for pair in self.pairs]))

        return {"theta": torch.from_numpy(self.theta.copy()), "f": self.f,
                "g": torch.from_numpy(self.g.copy()), "s": stack(0), "y": stack(1), "rho": stack(2)}

    def load_state_dict(self, state: dict) -> None:
        self.theta, self.f, self.g = state["theta"].numpy().copy(), float(state["f"]), state["g"].numpy().copy()
        self.pairs = [(s.numpy().copy(), y.numpy().copy(), float(rho))
                      for s, y, rho in zip(state["s"], state["y"], state["rho"])]
