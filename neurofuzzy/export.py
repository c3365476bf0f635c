"""Self-describing model files: save a fitted FLM or FFNN, load it, predict by input name.

One file (written with ``torch.save``) holds a dict of plain containers and tensors only, so
that ``torch.load(path, weights_only=True)`` reads it:

``format`` (``"neurofuzzy-model"``), ``format_version``, ``kind`` (a key of ``MODEL_KINDS``),
``hparams`` (constructor keywords), ``state_dict``, ``input_names``, ``target``, ``units``
(name -> unit or ``None``, inputs and target), ``scaling`` (``x_min``, ``x_max`` lists),
``envelope`` (input name -> ``[min, max]`` of the training data), ``metrics``, ``config``
(the resolved run configuration), ``metadata`` (any other plain-data keys given) and ``digest``
(SHA-256 of all the other keys, so that a changed byte anywhere in the content is found; a file
without it loads unchecked).

``load_model`` checks every key of the file, rebuilds the module and returns a ``LoadedModel``
(a corrupt, truncated or foreign file is a ``ValueError`` naming it): ``predict`` takes a DataFrame
or a dict of physical-unit inputs by name and warns (``EnvelopeWarning``) where they leave the
training envelope; calling it on a tensor ``x (B, k)`` is the differentiable module itself.
"""

from __future__ import annotations

import hashlib
import math
import pickle
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import torch
from torch import nn

from neurofuzzy.errors import EnvelopeWarning
from neurofuzzy.ffnn import FFNN
from neurofuzzy.flm import FuzzyLogicModel

__all__ = ["save_model", "load_model", "LoadedModel", "MODEL_KINDS", "FORMAT_VERSION"]

FORMAT = "neurofuzzy-model"
FORMAT_VERSION = 1
_READABLE_VERSIONS = (1,)

MODEL_KINDS: dict[str, type[nn.Module]] = {"flm": FuzzyLogicModel, "ffnn": FFNN}


def _kind_of(model: nn.Module) -> str:
    for kind, cls in MODEL_KINDS.items():
        if type(model) is cls:
            return kind
    raise TypeError(
        f"cannot export a {type(model).__name__}: model kinds are "
        f"{ {k: c.__name__ for k, c in MODEL_KINDS.items()} }"
    )


def _plain(value, where: str):
    """``value`` as plain containers (numpy values to Python); a ``TypeError`` names ``where``."""
    if isinstance(value, (np.generic, np.ndarray)):  # before float: np.float64 is a float
        return value.tolist()
    if value is None or isinstance(value, (bool, int, float, str, torch.Tensor)):
        return value
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, Mapping):
        out = {}
        for key, item in value.items():
            if not isinstance(key, str):
                raise TypeError(f"{where}: keys must be strings, got {key!r}")
            out[key] = _plain(item, f"{where}.{key}")
        return out
    if isinstance(value, (list, tuple)):
        return [_plain(item, f"{where}[{i}]") for i, item in enumerate(value)]
    raise TypeError(
        f"{where}: a {type(value).__name__} cannot be stored in a model file; use numbers, "
        "strings, lists, dicts or tensors"
    )


def _digest(content: Mapping) -> str:
    """SHA-256 (hex) of a model file's content without its ``digest``: keys sorted, tensors by
    dtype, shape and bytes, other values by type and ``repr``."""
    h = hashlib.sha256()

    def feed(value) -> None:
        if isinstance(value, torch.Tensor):
            flat = torch.empty(value.numel(), dtype=value.dtype)  # (n,), a fresh dense copy
            flat.copy_(value.detach().reshape(-1))
            h.update(f"T{value.dtype}{tuple(value.shape)}:".encode())
            h.update(flat.view(torch.uint8).numpy().tobytes())
        elif isinstance(value, Mapping):
            h.update(f"D{len(value)}:".encode())
            for key, item in sorted(value.items(), key=lambda kv: repr(kv[0])):
                feed(key)
                feed(item)
        elif isinstance(value, (list, tuple)):
            h.update(f"L{len(value)}:".encode())
            for item in value:
                feed(item)
        else:
            h.update(f"{type(value).__name__}:{value!r};".encode())

    feed({key: item for key, item in content.items() if key != "digest"})
    return h.hexdigest()


def save_model(model: nn.Module, path, metadata: Mapping | None = None, *, dataset=None) -> Path:
    """Write ``model`` and what is needed to use it to one file at ``path``.

    Args:
        model: a ``FuzzyLogicModel`` or ``FFNN`` (a kind of ``MODEL_KINDS``) with ``hparams``
            and ``input_names``.
        path: the file to write (parent folders are created).
        metadata: plain data; the keys ``target`` (str), ``units`` (name -> unit), ``envelope``
            (input name -> ``(min, max)``), ``metrics`` (dict) and ``config`` (dict, the resolved
            configuration) are stored as such, other keys under ``metadata``.
        dataset: a ``FlightDataset`` whose target, units and training envelope fill the keys
            ``metadata`` does not give. Without either, the envelope is the model's
            ``x_min``/``x_max`` (its training range).

    Returns: the path written.

    Raises ``ValueError`` for a model whose parameters or buffers hold NaN or infinite values.
    """
    kind = _kind_of(model)
    bad = _non_finite(model.state_dict())
    if bad:
        raise ValueError(
            f"the model's tensors {bad} hold NaN or infinite values (a diverged fit?); "
            "such a model is not saved"
        )
    given = dict(_plain(dict(metadata or {}), "metadata"))
    names = list(model.input_names)
    x_min, x_max = model.x_min.tolist(), model.x_max.tolist()
    target = given.pop("target", None if dataset is None else dataset.target)
    if target is not None and not isinstance(target, str):
        raise TypeError(f"metadata.target must be a column name (str), got {target!r}")

    envelope = given.pop("envelope", None)
    if envelope is None:
        envelope = dataset.envelope if dataset is not None else dict(zip(names, zip(x_min, x_max)))
    envelope = _plain(envelope, "metadata.envelope")
    if not isinstance(envelope, dict) or sorted(envelope) != sorted(names):
        raise ValueError(
            f"metadata.envelope must give (min, max) for exactly the inputs {names}, got "
            f"{envelope if not isinstance(envelope, dict) else list(envelope)}"
        )
    for name, bounds in envelope.items():
        if len(bounds) != 2 or not bounds[0] <= bounds[1]:
            raise ValueError(f"metadata.envelope[{name!r}] must be (min, max), got {bounds!r}")

    units = {name: None for name in names + ([target] if target is not None else [])}
    if dataset is not None:
        units.update({k: v for k, v in dataset.units.items() if k in units})
    extra_units = given.pop("units", {})
    unknown = [k for k in extra_units if k not in units]
    if unknown:
        raise ValueError(f"metadata.units names {unknown}, not inputs {names} or the target")
    units.update(extra_units)

    content = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "kind": kind,
        "hparams": _plain(model.hparams, "model.hparams"),
        "state_dict": {k: v.detach().cpu().clone() for k, v in model.state_dict().items()},
        "input_names": names,
        "target": target,
        "units": units,
        "scaling": {"x_min": x_min, "x_max": x_max},
        "envelope": {name: [float(lo), float(hi)] for name, (lo, hi) in envelope.items()},
        "metrics": given.pop("metrics", {}),
        "config": given.pop("config", {}),
        "metadata": given,
    }
    content["digest"] = _digest(content)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save(content, path)
    return path


@dataclass
class LoadedModel:
    """A model read by ``load_model``, with what it needs to be evaluated by input name.

    ``module`` is the rebuilt ``nn.Module`` (eval mode); ``envelope`` maps each input to the
    ``(min, max)`` of its training data; ``metadata`` holds ``metrics``, ``config``,
    ``format_version`` and the file's other metadata.
    """

    module: nn.Module
    kind: str
    input_names: list[str]
    target: str | None
    units: dict[str, str | None]
    envelope: dict[str, tuple[float, float]]
    metadata: dict = field(default_factory=dict)

    def __call__(self, x: torch.Tensor) -> torch.Tensor:
        """Differentiable output ``(B,)`` of physical inputs ``x (B, k)``, ``input_names`` order."""
        return self.module(x)

    def inputs_from(self, data) -> np.ndarray:
        """The ``(B, k)`` float64 input matrix of a DataFrame or dict of arrays/scalars by name.

        Raises ``ValueError`` listing missing inputs, for lengths that do not broadcast to one
        ``B`` and for non-finite values; warns ``EnvelopeWarning`` for each input outside its
        training envelope, with the number of samples and the largest distance.
        """
        if not isinstance(data, (pd.DataFrame, Mapping)):
            raise TypeError(
                f"data must be a DataFrame or a dict by input name, got {type(data).__name__}"
            )
        missing = [name for name in self.input_names if name not in data]
        if missing:
            raise ValueError(f"missing input(s) {missing}; the model needs {self.input_names}")
        columns = [
            np.atleast_1d(np.asarray(data[name], dtype=np.float64)) for name in self.input_names
        ]
        bad_rank = [n for n, c in zip(self.input_names, columns) if c.ndim != 1]
        if bad_rank:
            raise ValueError(f"inputs {bad_rank} must be scalars or 1-D, one value per sample")
        try:
            columns = np.broadcast_arrays(*columns)
        except ValueError as exc:
            lengths = {n: c.shape[0] for n, c in zip(self.input_names, columns)}
            raise ValueError(f"inputs have lengths {lengths} that do not broadcast to one") from exc
        x = np.stack(columns, axis=1)  # (B, k)
        for r, name in enumerate(self.input_names):
            finite = np.isfinite(x[:, r])
            if not finite.all():
                first = int(np.flatnonzero(~finite)[0])
                raise ValueError(f"input {name!r} has non-finite values, first at sample {first}")
            self._check_envelope(name, x[:, r])
        return x

    def _check_envelope(self, name: str, values: np.ndarray) -> None:
        lo, hi = self.envelope[name]
        distance = np.maximum(lo - values, values - hi)  # (B,) > 0 outside
        outside = distance > 0.0
        if outside.any():
            unit = self.units.get(name) or ""
            warnings.warn(
                f"input {name!r} is outside the training envelope [{lo:.6g}, {hi:.6g}] {unit} in "
                f"{int(outside.sum())} of {values.size} samples, by up to "
                f"{float(distance.max()):.6g} {unit} "
                f"({100.0 * float(distance.max()) / max(hi - lo, np.finfo(float).tiny):.3g}% of "
                "the range): the model extrapolates",
                EnvelopeWarning,
                stacklevel=3,
            )

    def predict(self, data) -> np.ndarray:
        """Model output ``(B,)`` (float64) for a DataFrame or dict of physical inputs by name.

        Scalars broadcast against arrays; a dict of scalars gives ``B = 1``. Columns that are not
        inputs are ignored. See ``inputs_from`` for the errors and warnings.
        """
        x = self.inputs_from(data)
        reference = self.module.x_min
        with torch.no_grad():
            y_hat = self.module(torch.as_tensor(x, dtype=reference.dtype, device=reference.device))
        return y_hat.cpu().numpy().astype(np.float64)


def _first_line(exc: BaseException, limit: int = 200) -> str:
    """The telling line of an exception's message, shortened (torch's run to paragraphs)."""
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    telling = [line for line in lines if "WeightsUnpickler error" in line]
    text = (telling or lines or [""])[0]
    text = f"{type(exc).__name__}: {text}" if text else type(exc).__name__
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _non_finite(state_dict: Mapping[str, torch.Tensor]) -> list[str]:
    """Names of the floating tensors of ``state_dict`` with a NaN or infinite value."""
    return [
        name
        for name, value in state_dict.items()
        if value.is_floating_point() and not bool(torch.isfinite(value).all())
    ]


# Keys of a model file and the types of their values (``scaling`` is informative only).
_CONTENT_TYPES: dict[str, tuple[type, ...]] = {
    "hparams": (dict,),
    "state_dict": (dict,),
    "input_names": (list,),
    "target": (str, type(None)),
    "units": (dict,),
    "envelope": (dict,),
    "metrics": (dict,),
    "config": (dict,),
    "metadata": (dict,),
}


def _read_content(path: Path) -> dict:
    """The checked dict of a model file; ``ValueError`` naming ``path`` for anything else."""
    try:
        # On the CPU: a failure here is then the file's, never the device's.
        content = torch.load(path, weights_only=True, map_location="cpu")
    except pickle.UnpicklingError as exc:
        raise ValueError(
            f"{path}: not a neurofuzzy model file: torch.load(weights_only=True) refuses it "
            f"({_first_line(exc)})"
        ) from exc
    except Exception as exc:  # torch raises RuntimeError, OSError, EOFError, IndexError, ...
        raise ValueError(
            f"{path}: not a readable model file, truncated or corrupt ({_first_line(exc)}); "
            "write it again with save_model"
        ) from exc
    if not isinstance(content, dict) or content.get("format") != FORMAT:
        raise ValueError(f"{path}: not a neurofuzzy model file (no format {FORMAT!r})")
    version = content.get("format_version")
    if version not in _READABLE_VERSIONS:
        raise ValueError(
            f"{path}: model file format version {version!r} is not supported; this library "
            f"reads versions {list(_READABLE_VERSIONS)}"
        )
    if "digest" in content and content["digest"] != _digest(content):
        raise ValueError(
            f"{path}: the model file is corrupt: its content does not match the digest written "
            "with it; write it again with save_model"
        )
    kind = content.get("kind")
    if kind not in MODEL_KINDS:
        raise ValueError(f"{path}: unknown model kind {kind!r}; must be one of {list(MODEL_KINDS)}")
    missing = [key for key in _CONTENT_TYPES if key not in content]
    if missing:
        raise ValueError(f"{path}: model file lacks the key(s) {missing}; it is damaged or not ours")
    for key, types in _CONTENT_TYPES.items():
        if not isinstance(content[key], types):
            expected = " or ".join("None" if t is type(None) else t.__name__ for t in types)
            raise ValueError(
                f"{path}: model file key {key!r} holds a {type(content[key]).__name__}, "
                f"expected {expected}"
            )
    not_tensors = [k for k, v in content["state_dict"].items() if not isinstance(v, torch.Tensor)]
    if not_tensors:
        raise ValueError(f"{path}: state_dict entries {not_tensors} are not tensors")
    bad = _non_finite(content["state_dict"])
    if bad:
        raise ValueError(
            f"{path}: the model's tensors {bad} hold NaN or infinite values (a diverged fit); "
            "the file cannot give predictions"
        )
    names = content["input_names"]
    if not all(isinstance(name, str) for name in names):
        raise ValueError(f"{path}: input_names must be strings, got {names!r}")
    envelope = content["envelope"]
    if sorted(envelope) != sorted(names):
        raise ValueError(
            f"{path}: envelope names {sorted(envelope)}, expected the inputs {names}"
        )
    for name, bounds in envelope.items():
        if (
            not isinstance(bounds, (list, tuple))
            or len(bounds) != 2
            or not all(isinstance(b, (int, float)) and math.isfinite(b) for b in bounds)
            or not bounds[0] <= bounds[1]
        ):
            raise ValueError(f"{path}: envelope[{name!r}] must be finite [min, max], got {bounds!r}")
    return content


def _rebuild(path: Path, content: dict) -> nn.Module:
    """The module of a checked file's ``kind``, ``hparams`` and ``state_dict`` (on the CPU)."""
    cls = MODEL_KINDS[content["kind"]]
    try:
        module = cls(**content["hparams"])
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{path}: hparams do not build a {cls.__name__}: {exc}") from exc
    try:
        module.load_state_dict(content["state_dict"])
    except RuntimeError as exc:
        details = "; ".join(line.strip() for line in str(exc).splitlines()[1:] if line.strip())
        raise ValueError(
            f"{path}: state_dict does not fit the {cls.__name__} of its hparams: "
            f"{details or _first_line(exc)}"
        ) from exc
    if list(module.input_names) != content["input_names"]:
        raise ValueError(
            f"{path}: input_names {content['input_names']} differ from the model's "
            f"{list(module.input_names)}"
        )
    return module


def load_model(path, *, device: torch.device | str = "cpu") -> LoadedModel:
    """Read a file written by ``save_model`` (``torch.load(weights_only=True)``) onto ``device``.

    Raises:
        FileNotFoundError: no file at ``path``.
        ValueError: naming ``path``, for every file that is not a whole model file of this
            library: truncated or corrupt bytes, a pickle with code (refused unread), another
            torch file, an unknown format version or model kind, missing or mistyped keys,
            ``hparams`` that build no model, a ``state_dict`` of other names or shapes, NaN or
            infinite weights, input names or an envelope that do not match the model.
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"model file {str(path)!r} does not exist")
    if not path.is_file():
        raise ValueError(f"{path}: is a folder, not a model file")
    content = _read_content(path)
    module = _rebuild(path, content).to(device).eval()
    metadata = dict(content["metadata"])
    metadata.update(
        metrics=content["metrics"], config=content["config"], format_version=content["format_version"]
    )
    return LoadedModel(
        module=module,
        kind=content["kind"],
        input_names=list(content["input_names"]),
        target=content["target"],
        units=dict(content["units"]),
        envelope={name: (lo, hi) for name, (lo, hi) in content["envelope"].items()},
        metadata=metadata,
    )
