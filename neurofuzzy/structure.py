"""Structure search: the number of membership functions per input that maximises R^2 (Eq. 6).

The paper's first process (section V): start from one membership function on every input (the
FLM is then one linear function), try one more function on each input, fit the consequents of
every candidate by least squares (Eq. 5), keep the candidate with the best R^2, and repeat. This
module adds what that greedy rule misses and the choices a user would otherwise have to tune:

- **Look-ahead.** On an input whose effect is odd about the middle of its range (a tanh, a sine
  over the range) a second function adds only an even, quadratic term and gains nothing, while a
  third, peaked in the middle, captures it. When no single extra function passes the gain test,
  the search tries two more (``look_ahead`` more at most) on every input before it stops.
- **Lazy evaluation.** The candidates of a step are fitted in decreasing order of their gain
  at the last step they were fitted; once the best fresh gain beats every remaining stale gain
  the step is decided. Inputs that gained nothing (pure noise) are refitted only when the search
  stalls, and then an input still at one function is fitted in full only where a residual proxy
  (an FLM of that input alone fitted to the current model's residuals, scored held out) explains
  at least ``_PROXY_SHARE * min_rel_gain`` of the held-out residual variance. Each step so costs
  about one fit per input that carries structure.
- **Gain test.** A candidate is accepted when it gains at least ``min_gain`` (absolute R^2) and
  removes at least ``min_rel_gain`` of the unexplained held-out variance ``1 - R^2``: the growth
  is bounded by held-out R^2 and does not chase the sampling noise of the score on noise inputs.
- **Held-out score by rule** (``score="auto"``): tables of up to ``_CV_MAX_ROWS`` rows are
  scored by contiguous-block cross-validation over all rows (``"cv"``, in closed form from one
  factorisation per structure: ``neurofuzzy._heldout``), larger ones on the dataset's
  validation blocks (``"val"``), which is then accurate enough and several times cheaper.
  ``n_folds=None`` gives 10 blocks (fewer on tables under ``10 * _MIN_BLOCK_ROWS`` rows, at
  least 3): each fold's fit then sees 90 % of the rows, close to the final fit. The closed form
  also holds out a second partition, shifted by half a block, and scores all held-out
  predictions together (each row is held out twice); on Mackey-Glass this narrows the test RMSE
  of the chosen structure over ``n_folds`` 3 to 10 from 0.00116-0.00157 to 0.00120-0.00148.
  Against autocorrelation ``gap=None`` leaves one correlation length of rows (the first lag at
  which the autocorrelation of the linear model's residuals falls below 1/e; at most half a
  block) out of a fold's fit on each side of its block, so that the block's correlated
  neighbours do not leak into its fit.
- **Ridge by held-out score** (``ridge=None``, held-out scores only): the relative ridge of the
  least-squares solves is chosen on a log grid of decades from 1e-10 to 1e-2, the current ridge
  against the points two decades below and above it, by the held-out score of the accepted
  structure, each time the cell count has grown ``_RIDGE_EVERY``-fold and at the end. Larger
  structures extrapolate into the held-out blocks better with a larger ridge (it shrinks poorly
  determined cells towards the global linear fit), so the best ridge grows with the structure.
- **Backward pass** (``score="val"`` on up to ``_CV_MAX_ROWS`` training rows): there the
  forward path is decided on a few hundred validation rows and commits early to the inputs it
  grows first; it can end far from the grids that score best on them. After it, the search
  also starts from the other end, the largest grid with the same count on every input that the
  budgets allow, and removes one function at a time (from the input whose removal scores best)
  while the larger grid fails the gain test against the smaller; of the two passes' results
  the better held-out score is kept. Where that grid has one function per input (many inputs
  for the cell budget: ``2^k > max_cells``) there is no backward pass. On Mackey-Glass the
  forward val search ends at 6x5x6x1 (validation 1 - R^2 1.25e-4, test RMSE 0.00202), the
  backward pass from 4^4 at 3x3x4x3 (1.04e-4, 0.00192), for 17 more fits. The row limit bounds
  its cost: its grids have more consequents than rows, solved in the ``(m, m)`` kernel form,
  and on larger tables they are what a search should not fit (8^4 functions on 16,000 rows:
  48 s for one fit; 3 inputs x 2,000 rows: 0.97 s against 0.11 s, the same result). With
  ``score="cv"`` it was measured to end at the forward's own 3x3x2x4 for 21 fits, so it does
  not run there (``bench/README.md``).

R^2 modes (``score``): ``"val"`` fits on the dataset's training rows and scores its validation
blocks; ``"cv"`` scores the pooled out-of-fold predictions of contiguous-block cross-validation
over all rows and fits the chosen model on all rows; ``"train"`` is the paper's mode, R^2 on the
training rows (it flatters larger models, so only the budgets and the gain test stop it).

Candidates are fitted in a thread pool only where one fit is larger than ``_PARALLEL_MIN_FLOPS``
(below it two threads were measured no faster than a serial loop on the 2-core machine,
``bench/structure_search.py``), with at most ``n_jobs`` threads (default:
``torch.get_num_threads()``, so a caller's ``torch.set_num_threads`` limits the search too).
"""

from __future__ import annotations

import contextlib
import math
import threading
import time
import warnings
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Callable, Literal

import torch

from neurofuzzy._heldout import BlockCV
from neurofuzzy.errors import FitWarning
from neurofuzzy.flm import FuzzyLogicModel
from neurofuzzy.least_squares import _coefficients, _linear_fit, fit_least_squares
from neurofuzzy.metrics import r2_score

__all__ = ["StructureSearch", "StructureResult"]

_SCORES = ("auto", "val", "cv", "train")
# Ridge grid of ridge=None, and the ridge the search starts from; a choice tries the two grid
# points _RIDGE_STEP decades below and above the current ridge.
_RIDGES = tuple(10.0**e for e in range(-10, -1))
_START_RIDGE = 1e-8
_RIDGE_STEP = 2
# ridge=None: the ridge is chosen again once the cell count has grown by this factor.
_RIDGE_EVERY = 4
# score="auto": closed-form cross-validation up to this many rows (its cost grows as m^3); and
# score="val": the backward pass up to this many training rows.
_CV_MAX_ROWS = 1000
# n_folds=None: blocks of at least this many rows, 3 to 10 folds.
_MIN_BLOCK_ROWS = 20
_FOLDS_RANGE = (3, 10)
# Candidates are fitted in threads only when one fit costs at least this many flops. Measured on
# the 2-core machine (bench/structure_search.py, torch with one intra-op thread): two threads
# fitted two candidates 0.8-1.03 times as fast as one after the other, from 1e6 to 3e8 flops
# per fit (13 inputs x 20,000 rows, 6 x 5 x 6 functions), and the whole 13 x 20,000 search took
# 7.3 s against 5.4 s; so no size measured pays, and the pool starts above them.
_PARALLEL_MIN_FLOPS = 1e9
# Fewest rows to fit per consequent parameter: a held-out score detects an overfitted
# candidate (the ridge keeps an under-determined one near the global linear fit), the training
# score does not.
_ROWS_PER_PARAMETER = {"train": 1.0, "val": 0.2, "cv": 0.2}
# Growing an input from one function is fitted in full in a stalled step only where the residual
# proxy (``_FitScorer.proxy``) explains at least this share of min_rel_gain.
_PROXY_SHARE = 0.5


# Per-thread list that collects the FitWarnings of the candidate fit running in that thread.
_sink = threading.local()


@contextlib.contextmanager
def _candidate_warnings():
    """Route each ``FitWarning`` raised by a candidate fit to that candidate (thread-safe).

    ``warnings.catch_warnings(record=True)`` is process-global and cannot tell concurrent
    candidates apart; instead ``showwarning`` is replaced, for the search, by a router that
    appends the message to the list of the warning thread's current candidate. Other warnings
    are shown as before. The messages are kept in the history and re-issued for the chosen model.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("always", FitWarning)
        outer = warnings.showwarning

        def route(message, category, filename, lineno, file=None, line=None):
            messages = getattr(_sink, "messages", None)
            if messages is not None and issubclass(category, FitWarning):
                messages.append(str(message))
            else:
                outer(message, category, filename, lineno, file, line)

        warnings.showwarning = route
        yield


@dataclass
class StructureResult:
    """Outcome of :meth:`StructureSearch.run`.

    Attributes:
        mf_counts: input name -> number of membership functions of the chosen structure.
        model: the chosen ``FuzzyLogicModel``, consequents fitted (with ``ridge``) on the
            training rows (on all rows with ``score="cv"``).
        r2_train, r2_val: R^2 (Eq. 6) of ``model`` on the rows it was fitted on, and on the
            held-out rows (the validation blocks, or the pooled out-of-fold predictions of
            ``score="cv"``; ``None`` with ``score="train"`` on a dataset without validation rows).
        history: one dict per fit, in order: ``step`` (0 is the all-ones start), ``move``
            (``"start"``, ``"+1"``, ``"+2"``, ... functions on ``input``, ``"ridge"``: the
            accepted structure refitted with the ridge chosen on the grid; the backward pass's
            ``"grid"``, its uniform start, and ``"-1"``, one function fewer on ``input``, of
            which only the row of its result is accepted, and only where that scores better
            than the forward result), ``input`` (name of the grown or shrunk input, ``None``
            for the others), ``mf_counts`` (dict), ``n_cells``,
            ``n_parameters``, ``ridge``, ``r2_train``, ``r2_val``, ``accepted`` (bool),
            ``warnings`` (messages of the ``FitWarning``s of its fits; those of the chosen
            model's own fit are issued again at the end of the search).
        seconds: wall time of the search.
        score: how the candidates were judged, ``"val"``, ``"cv"`` or ``"train"`` (``"auto"``
            resolved).
        stop_reason: ``"target_r2"``, ``"min_gain"``, ``"max_mfs"``, ``"max_cells"``, or
            ``"n_samples"`` (every larger candidate has more consequents than rows to fit with
            ``score="train"``, more than five times as many with a held-out score).
        ridge: relative ridge of the chosen model's solve.
        n_folds, gap: folds and gap rows of ``score="cv"`` (``None`` otherwise).
    """

    mf_counts: dict[str, int]
    model: FuzzyLogicModel
    r2_train: float
    r2_val: float | None
    history: list[dict] = field(default_factory=list)
    seconds: float = 0.0
    score: str = "val"
    stop_reason: str = ""
    ridge: float = _START_RIDGE
    n_folds: int | None = None
    gap: int | None = None

    @property
    def n_cells(self) -> int:
        """Number of fuzzy cells of the chosen structure, N_1 x ... x N_k."""
        return math.prod(self.mf_counts.values())


@dataclass
class _Candidate:
    counts: tuple[int, ...]
    ridge: float
    r2_train: float
    r2_val: float | None
    model: FuzzyLogicModel | None = None
    warnings: list[str] = field(default_factory=list)


def _ridge_neighbours(current: float) -> list[float]:
    """The points of ``_RIDGES`` ``_RIDGE_STEP`` decades below and above ``current``."""
    i = min(range(len(_RIDGES)), key=lambda j: abs(math.log(_RIDGES[j] / current)))
    return [_RIDGES[j] for j in (i - _RIDGE_STEP, i + _RIDGE_STEP) if 0 <= j < len(_RIDGES)]


def _constant_target(y: torch.Tensor) -> None:
    """R^2 (Eq. 6) is undefined for a constant target: refuse it before any fit."""
    if bool((y == y[0]).all()):
        raise ValueError(
            f"StructureSearch: the target is constant ({y[0].item()!r}) on the "
            f"{y.shape[0]} rows to fit; R^2 (Eq. 6) is undefined and there is no "
            "structure to search"
        )


def _correlation_length(x: torch.Tensor, y: torch.Tensor) -> int:
    """Rows after which the residuals of the least-squares plane of ``y (m,)`` on ``x (m, k)``
    (rows in time order) decorrelate: the first lag whose autocorrelation is below 1/e (at most
    ``m // 4``)."""
    z = (x - x.min(dim=0).values) / (x.max(dim=0).values - x.min(dim=0).values).clamp_min(1e-300)
    u = torch.cat([torch.ones_like(z[:, :1]), z], dim=1).to(torch.float64)
    y = y.to(torch.float64)
    e = y - u @ _linear_fit(u, y, 1e-8)
    e = e - e.mean()
    m = e.shape[0]
    spectrum = torch.fft.rfft(e, n=2 * m)
    acf = torch.fft.irfft(spectrum * spectrum.conj(), n=2 * m)[:m]  # (m,) lags 0 .. m-1
    if not acf[0] > 0:
        return 1
    below = torch.nonzero(acf[1 : m // 4 + 1] / acf[0] < math.exp(-1.0)).flatten()
    return int(below[0]) + 1 if below.numel() else max(1, m // 4)


class _KernelScorer:
    """``score="cv"`` on a small table: every fold from one factorisation (``BlockCV``)."""

    ridges = staticmethod(lambda current: _ridge_neighbours(current))

    def __init__(self, data: dict, folds, gap: int):
        self.data = data
        z = (data["x"] - data["x_min"]) / (data["x_max"] - data["x_min"])
        # a second partition, shifted by half a block: every row is held out twice
        m = z.shape[0]
        shift = (folds[0][1] - folds[0][0]) // 2
        shifted = [(0, shift)] + [(lo + shift, min(m, hi + shift)) for lo, hi in folds]
        self.cv = BlockCV(z, data["y"], folds + [(lo, hi) for lo, hi in shifted if hi > lo], gap)
        self.gap = gap
        self._proxy_of, self._proxy_cv = None, None
        self.min_rows = data["x"].shape[0] - max(b - a for a, b in self.cv.removed)

    def cost(self, counts) -> float:
        n_params = math.prod(counts) * (len(counts) + 1)
        m = self.cv.m
        return 2.0 * n_params**2 * m if 2 * n_params < m else 2.0 * m**3 / 3.0

    def evaluate(self, counts, ridges) -> list[_Candidate]:
        if len(self.cv.residuals) > 64:  # keep the residuals of recent fits only
            self.cv.residuals.clear()
        out = []
        for ridge, scores in zip(ridges, self.cv.score(counts, list(ridges))):
            r2_val, r2_train = (-math.inf, -math.inf) if scores is None else scores
            out.append(_Candidate(counts, ridge, r2_train, r2_val))
        return out

    def proxy(self, best: _Candidate, r: int, n_mfs: int) -> float:
        """Cross-validated R^2 (Eq. 6) of an FLM of input ``r`` alone (``n_mfs`` functions,
        consequents linear in every input) on the residuals of ``best``'s fit on all rows: an
        estimate of the relative gain of growing input ``r`` from one function."""
        key = (best.counts, best.ridge)
        if key not in self.cv.residuals:
            return math.inf
        if self._proxy_of != key:
            residual = self.cv.residuals[key]
            self._proxy_of, self._proxy_cv = key, BlockCV(self.cv.z, residual, self.cv.folds,
                                                          self.gap)
        counts = tuple(n_mfs if i == r else 1 for i in range(len(best.counts)))
        (scores,) = self._proxy_cv.score(counts, [best.ridge])
        return -math.inf if scores is None else scores[0]

    def final(self, search, candidate: _Candidate) -> _Candidate:
        x, y = self.data["x"], self.data["y"]
        model, r2_train, messages = search._least_squares(candidate.counts, self.data, x, y,
                                                          candidate.ridge)
        return _Candidate(candidate.counts, candidate.ridge, r2_train, candidate.r2_val, model,
                          messages)


class _FitScorer:
    """``score="val"``/``"train"``, and ``"cv"`` on a large table: one least-squares fit per
    candidate (and per fold)."""

    ridges = staticmethod(lambda current: _ridge_neighbours(current))

    def __init__(self, search, data: dict, folds, gap: int):
        self.search, self.data, self.folds, self.gap = search, data, folds, gap
        self._residual_of, self._residuals = None, None
        m = data["x"].shape[0]
        self.min_rows = m - max((min(m, b + gap) - max(0, a - gap) for a, b in folds), default=0)

    def cost(self, counts) -> float:
        k = len(counts)
        active = sum(n > 1 for n in counts)
        local = (1 << active) * (k + 1)
        n_params = math.prod(counts) * (k + 1)
        fits = len(self.folds) + 1
        return fits * (self.data["x"].shape[0] * local**2 + min(n_params**3 / 3.0,
                                                                   2.3 * n_params * local**2))

    def evaluate(self, counts, ridges) -> list[_Candidate]:
        if len(ridges) == 1 or self.folds:
            return [self._one(counts, ridge) for ridge in ridges]
        # one accumulation of the normal blocks, one solve per ridge
        data = self.data
        out = []
        for model, r2_train, messages in self.search._least_squares_many(counts, data, data["x"],
                                                                         data["y"], ridges):
            r2_val = None
            if data["x_val"] is not None:
                with torch.no_grad():
                    r2_val = float(r2_score(model(data["x_val"]), data["y_val"]))
            out.append(_Candidate(counts, model.ridge_, r2_train, r2_val, model, messages))
        return out

    def proxy(self, best: _Candidate, r: int, n_mfs: int) -> float:
        """Share of ``best``'s held-out residual variance that an FLM of input ``r`` alone
        (``n_mfs`` functions, consequents linear in every input) fitted to its training
        residuals explains: an estimate of the relative gain of growing input ``r`` from one
        function, at the cost of a ``n_mfs (k + 1)``-parameter fit."""
        data = self.data
        if best.model is None:
            return math.inf
        if self._residual_of is not best:
            with torch.no_grad():
                fit = data["y"] - best.model(data["x"])
                held = None if data["x_val"] is None else data["y_val"] - best.model(data["x_val"])
            self._residual_of, self._residuals = best, (fit, held)
        fit, held = self._residuals
        counts = tuple(n_mfs if i == r else 1 for i in range(len(best.counts)))
        model, r2_train, _ = self.search._least_squares(counts, data, data["x"], fit, best.ridge)
        if held is None:
            return r2_train
        with torch.no_grad():
            sse = float(((held - model(data["x_val"])) ** 2).sum())
        return 1.0 - sse / float((held**2).sum())

    def _one(self, counts, ridge) -> _Candidate:
        data, search = self.data, self.search
        model, r2_train, messages = search._least_squares(counts, data, data["x"], data["y"], ridge)
        r2_val = None
        with torch.no_grad():
            if data["x_val"] is not None:
                # Eq. 6 on the held-out blocks
                r2_val = float(r2_score(model(data["x_val"]), data["y_val"]))
        if self.folds:
            x, y = data["x"], data["y"]
            m = x.shape[0]
            pooled = torch.empty_like(y)  # (N,) out-of-fold predictions
            for lo, hi in self.folds:
                keep = torch.ones(m, dtype=torch.bool, device=y.device)
                keep[max(0, lo - self.gap):min(m, hi + self.gap)] = False
                fold_model, _, fold_messages = search._least_squares(counts, data, x[keep], y[keep],
                                                                     ridge)
                messages += [f"fold rows {lo}..{hi - 1} held out: {m_}" for m_ in fold_messages]
                with torch.no_grad():
                    pooled[lo:hi] = fold_model(x[lo:hi])
            # Eq. 6 on the pooled out-of-fold predictions
            r2_val = float(r2_score(pooled, y))
        return _Candidate(counts, ridge, r2_train, r2_val, model, messages)

    def final(self, search, candidate: _Candidate) -> _Candidate:
        return candidate


class StructureSearch:
    """Greedy growth of the membership-function counts of a ``FuzzyLogicModel`` (Eq. 6).

    Args:
        target_r2: stop once the score reaches this R^2 (``None``: no target).
        min_gain: smallest absolute gain of R^2 that accepts a candidate (the default is
            above the rounding of R^2 on an exactly representable target).
        min_rel_gain: smallest fraction of the unexplained variance ``1 - R^2`` a candidate must
            remove to be accepted (both tests must pass).
        max_cells: cell budget; candidates with more cells than this are not tried.
        max_mfs: most membership functions on one input.
        score: ``"auto"`` (by table size, module docstring), ``"val"``, ``"cv"`` or ``"train"``.
        n_folds: contiguous blocks of ``score="cv"``; ``None``: from the autocorrelation.
        gap: rows on each side of a held-out block also left out of its fold's fit
            (``score="cv"``); ``None``: one correlation length.
        ridge: relative ridge of every least-squares solve (see ``fit_least_squares``);
            ``None``: chosen by held-out score on the grid ``_RIDGES``.
        look_ahead: most functions added to one input in one step (1: the paper's rule).
        n_jobs: most threads that fit the candidates of one step concurrently; ``None``:
            ``torch.get_num_threads()``. Threads are used only for fits above
            ``_PARALLEL_MIN_FLOPS``.
        learnable_peaks: build the models with learnable peaks (for a hybrid fit afterwards;
            the search itself fits only the consequents).
    """

    def __init__(
        self,
        *,
        target_r2: float | None = None,
        min_gain: float = 1e-8,
        min_rel_gain: float = 0.01,
        max_cells: int = 4096,
        max_mfs: int = 8,
        score: Literal["auto", "val", "cv", "train"] = "auto",
        n_folds: int | None = None,
        gap: int | None = None,
        ridge: float | None = None,
        look_ahead: int = 2,
        n_jobs: int | None = None,
        learnable_peaks: bool = False,
    ) -> None:
        if score not in _SCORES:
            raise ValueError(f'Invalid score "{score}". Must be one of {list(_SCORES)}')
        if target_r2 is not None and not target_r2 <= 1.0:
            raise ValueError(f"target_r2 must be <= 1 (an R^2), got {target_r2!r}")
        if not min_gain >= 0.0:
            raise ValueError(f"min_gain must be >= 0, got {min_gain!r}")
        if not 0.0 <= min_rel_gain < 1.0:
            raise ValueError(f"min_rel_gain must be in [0, 1), got {min_rel_gain!r}")
        for name, value in (("max_cells", max_cells), ("max_mfs", max_mfs), ("look_ahead", look_ahead)):
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
        for name, value, low in (("n_folds", n_folds, 1), ("n_jobs", n_jobs, 1), ("gap", gap, 0)):
            if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < low):
                raise ValueError(f"{name} must be None or an integer >= {low}, got {value!r}")
        if ridge is not None:
            number = isinstance(ridge, (int, float)) and not isinstance(ridge, bool)
            if not number or not math.isfinite(ridge) or ridge < 0:
                raise ValueError(f"ridge must be None or a finite number >= 0, got {ridge!r}")
        self.target_r2 = target_r2
        self.min_gain = float(min_gain)
        self.min_rel_gain = float(min_rel_gain)
        self.max_cells = max_cells
        self.max_mfs = max_mfs
        self.score = score
        self.n_folds = n_folds
        self.gap = gap
        self.ridge = None if ridge is None else float(ridge)
        self.look_ahead = look_ahead
        self.n_jobs = n_jobs
        self.learnable_peaks = bool(learnable_peaks)

    def run(self, dataset, *, callback: Callable[[int, dict], None] | None = None) -> StructureResult:
        """Search the structure on ``dataset`` (a ``FlightDataset``).

        ``callback(step, best)`` is called after the start (step 0) and after every accepted
        step, ``best`` being the accepted candidate's history row.
        """
        start = time.perf_counter()
        score, data, folds, gap = self._data(dataset)
        if score == "cv" and data["x"].shape[0] <= _CV_MAX_ROWS:
            scorer = _KernelScorer(data, folds, gap)
        else:
            scorer = _FitScorer(self, data, folds if score == "cv" else [], gap)
        workers = max(1, self.n_jobs if self.n_jobs is not None else torch.get_num_threads())
        with _candidate_warnings(), ThreadPoolExecutor(max_workers=workers) as pool:
            search = _Search(self, score, data, scorer, pool if workers > 1 else None,
                             workers, callback)
            best, history, stop = search.run()
            best = scorer.final(self, best)
        for message in best.warnings:
            warnings.warn(message, FitWarning, stacklevel=2)
        return StructureResult(
            mf_counts=dict(zip(data["names"], best.counts)),
            model=best.model,
            r2_train=best.r2_train,
            r2_val=best.r2_val,
            history=history,
            seconds=time.perf_counter() - start,
            score=score,
            stop_reason=stop,
            ridge=best.ridge,
            n_folds=len(folds) if score == "cv" else None,
            gap=gap if score == "cv" else None,
        )

    def _data(self, dataset):
        """``(score, rows, folds, gap)``: the resolved mode, the rows to fit and to score (a dict
        of ``names``, ``x``, ``y``, ``x_val``, ``y_val``, ``x_min``, ``x_max``), the contiguous
        ``(lo, hi)`` folds of ``score="cv"`` and its gap rows."""
        names = list(dataset.inputs)
        score = self.score
        if score == "auto":
            small = len(dataset) <= _CV_MAX_ROWS
            score = "cv" if small or dataset.n_val == 0 else "val"
        if score == "cv":
            x, y = dataset.x, dataset.y  # (N, k), (N,)
            n = x.shape[0]
            n_folds, gap = self.n_folds, self.gap
            if n_folds is None:
                low, high = _FOLDS_RANGE
                n_folds = max(low, min(high, n // _MIN_BLOCK_ROWS))
            if gap is None:
                gap = min(_correlation_length(x, y), n // (2 * n_folds))
            if n < 2 * n_folds:
                raise ValueError(
                    f"StructureSearch(score='cv', n_folds={n_folds}): the dataset has {n} "
                    f"rows; at least {2 * n_folds} are needed"
                )
            bounds = [round(f * n / n_folds) for f in range(n_folds + 1)]
            folds = list(zip(bounds[:-1], bounds[1:]))
            # a gap may not leave a fold without rows to fit
            gap = min(gap, max(0, (n - max(b - a for a, b in folds)) // 4))
            rows = {"names": names, "x": x, "y": y, "x_val": None, "y_val": None,
                    "x_min": x.min(dim=0).values, "x_max": x.max(dim=0).values}
            _constant_target(y)
            return score, rows, folds, gap
        x_train, y_train = dataset.train_tensors()  # (N_train, k), (N_train,)
        x_val, y_val = dataset.val_tensors()  # (N_val, k), (N_val,)
        if x_val.shape[0] == 0:
            if score == "val":
                raise ValueError(
                    "StructureSearch(score='val'): the dataset has no validation rows; give it a "
                    "val_fraction > 0, or use score='cv' or score='train'"
                )
            x_val = y_val = None
        rows = {"names": names, "x": x_train, "y": y_train, "x_val": x_val, "y_val": y_val,
                "x_min": dataset.x_min, "x_max": dataset.x_max}
        _constant_target(y_train)
        return score, rows, [], 0

    def _least_squares_many(self, counts: tuple[int, ...], data: dict, x, y, ridges):
        """``_least_squares`` for several ridges from one accumulation of the normal blocks;
        each model carries its ridge as ``ridge_``."""
        template = self._model(counts, data, x)
        previous = getattr(_sink, "messages", None)
        _sink.messages = []
        try:
            with torch.no_grad():
                z = template.scale(x)
                y64 = y.to(torch.float64)
                solved = _coefficients(template, z, y64, list(ridges), template.default_chunk_size)
            out = []
            sst = float(((y64 - y64.mean()) ** 2).sum())
            for ridge, (theta, _, sse) in zip(ridges, solved):
                model = self._model(counts, data, x)
                with torch.no_grad():
                    model.coefficients.copy_(theta.reshape(model.coefficients.shape))
                r2_train = 1.0 - sse / sst  # Eq. 6
                model.ridge_ = ridge
                out.append((model, r2_train, list(_sink.messages)))
            return out
        finally:
            _sink.messages = previous

    def _model(self, counts, data: dict, x) -> FuzzyLogicModel:
        return FuzzyLogicModel(
            len(counts),
            list(counts),
            x_min=data["x_min"],
            x_max=data["x_max"],
            learnable_peaks=self.learnable_peaks,
            input_names=data["names"],
            dtype=x.dtype,
            device=x.device,
        )

    def _least_squares(self, counts: tuple[int, ...], data: dict, x, y, ridge: float):
        """An FLM of ``counts`` with consequents fitted to ``x (m, k)``, ``y (m,)`` (Eq. 5);
        returns it, its training R^2 (Eq. 6, from the fit's history row) and the messages of the
        fit's ``FitWarning``s."""
        model = self._model(counts, data, x)
        previous = getattr(_sink, "messages", None)
        _sink.messages = []
        try:
            fit = fit_least_squares(model, x, y, ridge=ridge)
            return model, fit.history[-1]["r2_train"], _sink.messages
        finally:
            _sink.messages = previous


class _Search:
    """One run of the greedy loop (module docstring); ``run()`` returns
    ``(best candidate, history rows, stop reason)``."""

    def __init__(self, options: StructureSearch, score: str, data: dict, scorer, pool, workers,
                 callback):
        self.o, self.score_mode, self.data, self.scorer = options, score, data, scorer
        self.pool, self.workers, self.callback = pool, workers, callback
        self.names = data["names"]
        self.k = len(self.names)
        self.history: list[dict] = []
        self.ridge = _START_RIDGE if options.ridge is None else options.ridge

    def _score(self, candidate: _Candidate) -> float:
        return candidate.r2_train if self.score_mode == "train" or candidate.r2_val is None \
            else candidate.r2_val

    def _evaluate(self, all_counts: list[tuple[int, ...]]) -> list[_Candidate]:
        """Fit and score the candidates at the current ridge, in threads where they are large."""
        if self.pool is not None and min(map(self.scorer.cost, all_counts), default=0) >= _PARALLEL_MIN_FLOPS:
            done = self.pool.map(lambda c: self.scorer.evaluate(c, [self.ridge])[0], all_counts)
            return list(done)
        return [self.scorer.evaluate(c, [self.ridge])[0] for c in all_counts]

    def _row(self, step, move, grown, cand: _Candidate, *, accepted: bool) -> dict:
        n_cells = math.prod(cand.counts)
        row = {
            "step": step,
            "move": move,
            "input": grown,
            "mf_counts": dict(zip(self.names, cand.counts)),
            "n_cells": n_cells,
            "n_parameters": n_cells * (self.k + 1),
            "ridge": cand.ridge,
            "r2_train": cand.r2_train,
            "r2_val": cand.r2_val,
            "accepted": accepted,
            "warnings": list(cand.warnings),
        }
        self.history.append(row)
        return row

    def _passes(self, candidate: _Candidate, best: _Candidate) -> bool:
        gain = self._score(candidate) - self._score(best)
        unexplained = max(1.0 - self._score(best), 0.0)
        return gain > 0.0 and gain >= self.o.min_gain and gain >= self.o.min_rel_gain * unexplained

    def _fits(self, counts: tuple[int, ...]) -> str | None:
        """Why ``counts`` is not a candidate (``"max_mfs"``, ``"max_cells"``, ``"n_samples"``)."""
        if max(counts) > self.o.max_mfs:
            return "max_mfs"
        if math.prod(counts) > self.o.max_cells:
            return "max_cells"
        # rows to fit per consequent parameter (_ROWS_PER_PARAMETER)
        rows = _ROWS_PER_PARAMETER[self.score_mode]
        if math.prod(counts) * rows * (self.k + 1) > self.scorer.min_rows:
            return "n_samples"
        return None

    def _screen(self, moves, counts, best: _Candidate):
        """The moves worth a full fit: growing an input that has one function (while others
        have more) only where the scorer's residual proxy explains at least
        ``_PROXY_SHARE * min_rel_gain`` of the held-out residual variance."""
        proxy = getattr(self.scorer, "proxy", None)
        if proxy is None or max(counts) == 1:
            return list(moves)
        bar = _PROXY_SHARE * self.o.min_rel_gain
        return [(r, jump) for r, jump in moves
                if counts[r] > 1 or proxy(best, r, 1 + jump) >= bar]

    def _choose_ridge(self, best: _Candidate, step: int) -> _Candidate:
        """Refit the accepted structure on the ridge grid; keep the best held-out score."""
        scored = self.scorer.evaluate(best.counts, self.scorer.ridges(best.ridge))
        chosen = max(scored, key=self._score)
        if self._score(chosen) <= self._score(best):
            return best
        self.ridge = chosen.ridge
        self._row(step, "ridge", None, chosen, accepted=True)
        return chosen

    def run(self):
        k = self.k
        counts = (1,) * k
        best = self._evaluate([counts])[0]
        self._row(0, "start", None, best, accepted=True)
        if self.callback is not None:
            self.callback(0, self.history[-1])
        # training R^2 always prefers the smallest ridge: no choice with score="train"
        auto_ridge = self.o.ridge is None and self.score_mode != "train"
        ridge_cells = 1
        stale = {(r, 1): math.inf for r in range(k)}  # last gain of +1 on input r
        step = 0
        while True:
            if self.o.target_r2 is not None and self._score(best) >= self.o.target_r2:
                stop = "target_r2"
                break
            grow = {}
            reasons = []
            for r in range(k):
                for jump in range(1, self.o.look_ahead + 1):
                    c = counts[:r] + (counts[r] + jump,) + counts[r + 1 :]
                    why = self._fits(c)
                    if why is None:
                        grow[(r, jump)] = c
                    elif jump == 1:
                        reasons.append(why)
            if not any(jump == 1 for _, jump in grow):
                # the first budget that leaves no candidate, in the order max_mfs, max_cells, n_samples
                stop = ("max_mfs" if set(reasons) == {"max_mfs"}
                        else "n_samples" if "n_samples" in reasons else "max_cells")
                break
            step += 1
            fresh: dict[tuple[int, int], _Candidate] = {}

            def fit(moves):
                for move, cand in zip(moves, self._evaluate([grow[m] for m in moves])):
                    fresh[move] = cand
                    if move[1] == 1:
                        stale[move] = self._score(cand) - self._score(best)

            def winner():
                return max(fresh.items(), key=lambda item: self._score(item[1]), default=(None, None))

            # lazy greedy over one more function per input
            order = sorted((m for m in grow if m[1] == 1), key=lambda m: -stale.get(m, math.inf))
            while order:
                _, top = winner()
                if top is not None and self._score(top) - self._score(best) >= stale.get(order[0], math.inf):
                    break
                parallel = self.pool is not None and self.scorer.cost(grow[order[0]]) >= _PARALLEL_MIN_FLOPS
                batch = self.workers if parallel else 1
                fit(order[:batch])
                order = order[batch:]
            move, top = winner()
            if not self._passes(top, best):
                # the search stalls: every +1, then +2 .. +look_ahead on every input
                fit(self._screen(order, counts, best))
                for jump in range(2, self.o.look_ahead + 1):
                    move, top = winner()
                    if self._passes(top, best):
                        break
                    fit(self._screen([m for m in grow if m[1] == jump], counts, best))
                move, top = winner()
            accept = self._passes(top, best)
            for m, cand in fresh.items():
                self._row(step, f"+{m[1]}", self.names[m[0]], cand, accepted=accept and m == move)
            if not accept:
                stop = "min_gain"
                break
            accepted_row = next(row for row in reversed(self.history) if row["accepted"])
            best, counts = top, top.counts
            stale[(move[0], 1)] = math.inf  # the grown input's next gain is unknown
            if self.callback is not None:
                self.callback(step, accepted_row)
            if auto_ridge and math.prod(counts) >= _RIDGE_EVERY * ridge_cells:
                ridge_cells = math.prod(counts)
                best = self._choose_ridge(best, step)
        if auto_ridge and math.prod(counts) > ridge_cells:
            best = self._choose_ridge(best, step)
        if self.score_mode == "val" and self.data["x"].shape[0] <= _CV_MAX_ROWS:
            best = self._backward(best, step, auto_ridge)
        return best, self.history, stop

    def _backward(self, forward: _Candidate, step: int, auto_ridge: bool) -> _Candidate:
        """The backward pass (module docstring): from the largest uniform grid the budgets allow,
        remove one function at a time while the larger grid fails the gain test against the
        smaller; return its result where it scores better than ``forward``, else ``forward``."""
        n = 1
        while self._fits((n + 1,) * self.k) is None:
            n += 1
        if n == 1 or forward.counts == (n,) * self.k:
            return forward
        step += 1
        (best,) = self._evaluate([(n,) * self.k])
        best_row = self._row(step, "grid", None, best, accepted=False)
        while True:
            shrinkable = [r for r in range(self.k) if best.counts[r] > 1]
            if not shrinkable:
                break
            step += 1
            shrunk = self._evaluate([best.counts[:r] + (best.counts[r] - 1,) + best.counts[r + 1:]
                                     for r in shrinkable])
            rows = [self._row(step, "-1", self.names[r], cand, accepted=False)
                    for r, cand in zip(shrinkable, shrunk)]
            i = max(range(len(shrunk)), key=lambda j: self._score(shrunk[j]))
            # the larger grid keeps its function only where it passes the gain test
            if self._passes(best, shrunk[i]):
                break
            best, best_row = shrunk[i], rows[i]
        if self._score(best) <= self._score(forward):
            return forward
        best_row["accepted"] = True
        if self.callback is not None:
            self.callback(best_row["step"], best_row)
        return self._choose_ridge(best, step) if auto_ridge else best
