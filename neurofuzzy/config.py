"""Typed configs: dataclasses built from plain mappings (YAML sections), checked key by key.

:func:`from_mapping` walks a dataclass's annotations and checks every value of a mapping against
them: nested dataclasses, ``X | None``, ``Literal[...]``, ``list[T]``, ``tuple[T, ...]``,
``dict[K, V]``, ``Sequence[T]`` (made a tuple), ``float`` (ints accepted), ``int``, ``bool``, ``str``, ``Path`` and any other class
by ``isinstance``. Unknown keys, missing required keys and wrong types raise
:class:`ConfigError` / :class:`ConfigTypeError` naming the full key path
(``fit.lr: expected float, got 'abc'``); errors raised by a dataclass's own ``__post_init__``
come back prefixed with the section's path.

Every YAML file of the project (run, pipeline, mapping, aircraft, scenario configs) is read by
:func:`read_yaml`; ``--set KEY.SUB=VALUE`` overrides go through :func:`apply_overrides`.
"""

from __future__ import annotations

import dataclasses
import math
import re
import types
import typing
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, Literal, Union

import yaml

__all__ = [
    "ConfigError",
    "ConfigTypeError",
    "from_mapping",
    "check_fields",
    "positive",
    "to_plain",
    "onto_defaults",
    "read_yaml",
    "parse_yaml",
    "parse_override",
    "apply_overrides",
]


class ConfigError(ValueError):
    """A config (file, mapping, ``--set``) that does not match its schema; names the key."""


class ConfigTypeError(ConfigError, TypeError):
    """A config value of the wrong type (``fit.lr: expected float, got 'abc'``)."""


def _type_name(tp) -> str:
    origin = typing.get_origin(tp)
    if origin is Literal:
        return "one of " + repr(sorted(typing.get_args(tp), key=str))
    if origin in (Union, types.UnionType):
        return " or ".join(_type_name(a) for a in typing.get_args(tp))
    if origin in (list, dict, tuple):
        return repr(tp).replace("typing.", "")
    if tp is type(None):
        return "null"
    return getattr(tp, "__name__", repr(tp))


def _convert(value, tp, key: str):
    """Check ``value`` against the annotation ``tp``; return it (dataclasses built, tuples made)."""
    origin = typing.get_origin(tp)
    if tp is Any:
        return value
    if dataclasses.is_dataclass(tp):
        if isinstance(value, tp):
            return value
        return from_mapping(tp, value, key)
    if origin in (Union, types.UnionType):
        sections = [o for o in typing.get_args(tp) if dataclasses.is_dataclass(o)]
        if isinstance(value, Mapping) and len(sections) == 1:
            # a mapping can only be that section (``Section | None``): its own error says more
            return _convert(value, sections[0], key)
        errors = []
        for option in typing.get_args(tp):
            try:
                return _convert(value, option, key)
            except (TypeError, ValueError) as exc:
                errors.append(exc)
        # An option that failed below this key (a bad list item, a bad mapping value) says more.
        deeper = [e for e in errors if not str(e).startswith(f"{key}: ")]
        if deeper:
            raise deeper[0]
        raise ConfigTypeError(f"{key}: expected {_type_name(tp)}, got {value!r}")
    if origin is Literal:
        choices = typing.get_args(tp)
        if value not in choices:
            raise ConfigError(f"{key}: expected one of {sorted(choices, key=str)!r}, got {value!r}")
        return value
    if origin in (list, tuple, Sequence):
        if not isinstance(value, (list, tuple)):
            raise ConfigTypeError(f"{key}: expected a list, got {value!r}")
        args = typing.get_args(tp)
        if origin is Sequence:  # an immutable sequence of one item type
            args = (args[0], Ellipsis)
        if origin is list or (len(args) == 2 and args[1] is Ellipsis):
            items = [_convert(v, args[0], f"{key}[{i}]") for i, v in enumerate(value)]
            return items if origin is list else tuple(items)
        if len(value) != len(args):
            raise ConfigError(f"{key}: expected {len(args)} items, got {len(value)} ({value!r})")
        return tuple(_convert(v, a, f"{key}[{i}]") for i, (v, a) in enumerate(zip(value, args)))
    if origin in (dict, Mapping) or tp in (dict, Mapping):
        if not isinstance(value, Mapping):
            raise ConfigTypeError(f"{key}: expected a mapping, got {value!r}")
        if not typing.get_args(tp):
            return dict(value)
        key_type, value_type = typing.get_args(tp)
        return {
            _convert(k, key_type, f"{key} key"): _convert(v, value_type, f"{key}.{k}")
            for k, v in value.items()
        }
    if tp is type(None):
        if value is not None:
            raise ConfigTypeError(f"{key}: expected null, got {value!r}")
        return None
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigTypeError(f"{key}: expected float, got {value!r}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigTypeError(f"{key}: expected int, got {value!r}")
        return value
    if not isinstance(value, tp):
        raise ConfigTypeError(f"{key}: expected {_type_name(tp)}, got {value!r}")
    return value


def from_mapping(cls, raw, where: str = ""):
    """Build the dataclass ``cls`` from the mapping ``raw``; ``where`` is its key path (or name)."""
    name = where or cls.__name__
    if not isinstance(raw, Mapping):
        raise ConfigTypeError(f"{name}: expected a mapping of {cls.__name__} keys, got {raw!r}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(raw) - set(fields), key=str)
    if unknown:
        key = f"{where}.{unknown[0]}" if where else str(unknown[0])
        raise ConfigError(f"{key}: unknown key; {name} takes {sorted(fields)!r}")
    kwargs = {}
    for field_name, f in fields.items():
        path = f"{where}.{field_name}" if where else field_name
        if field_name in raw:
            kwargs[field_name] = _convert(raw[field_name], hints[field_name], path)
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise ConfigError(f"{path}: required key is missing")
    try:
        return cls(**kwargs)
    except ConfigError as exc:
        # a check_fields error names the class; in a file the section's key path says more
        own = f"{cls.__name__}."
        if where and str(exc).startswith(own):
            raise type(exc)(f"{where}.{str(exc)[len(own):]}") from exc
        raise
    except (TypeError, ValueError) as exc:
        error = ConfigTypeError if isinstance(exc, TypeError) else ConfigError
        raise error(f"{name}: {exc}") from exc


def positive(value) -> str | None:
    """Rule of :func:`check_fields`: every number in ``value`` (a number, or a tuple of them) is
    finite and > 0; ``None`` and non-numbers pass (their type is checked by annotation)."""
    items = value if isinstance(value, (tuple, list)) else (value,)
    numbers = [v for v in items if isinstance(v, (int, float)) and not isinstance(v, bool)]
    if any(not (math.isfinite(v) and v > 0) for v in numbers):
        return "positive numbers" if isinstance(value, (tuple, list)) else "a positive number"
    return None


def check_fields(instance, rules: Mapping[str, Callable[[Any], str | None]] | None = None,
                 default_rule: Callable[[Any], str | None] | None = None, *,
                 where: str | None = None) -> None:
    """Check a dataclass instance made in Python as :func:`from_mapping` checks a file: each
    field against its annotation, then against its rule (``rules[name]``, else ``default_rule``).

    A rule takes the value and returns ``None`` when it is fine, else what was expected
    (``"a positive number"``). Call it from ``__post_init__``; the error names ``where.field``
    (``where`` defaults to the class name), so a config's own checks and a YAML file's read the
    same.

    Raises:
        ConfigTypeError: a value of the wrong type. ConfigError: a value its rule rejects.
    """
    cls = type(instance)
    where = cls.__name__ if where is None else where
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(instance):
        value = getattr(instance, f.name)
        _convert(value, hints[f.name], f"{where}.{f.name}")
        rule = (rules or {}).get(f.name, default_rule)
        problem = None if rule is None else rule(value)
        if problem:
            raise ConfigError(f"{where}.{f.name}: expected {problem}, got {value!r}")


def onto_defaults(defaults, raw: Mapping) -> dict:
    """``raw`` laid over the plain form of the dataclass instance ``defaults``, section by section.

    A key whose default is a dataclass (a section) and whose value is a mapping is merged key by
    key, so ``--set models.ffnn.fit.iterations=20`` keeps the rest of the FFNN template; any other
    value (a list, a dict-valued option) replaces the default whole. Unknown keys are kept for
    :func:`from_mapping` to reject.
    """
    merged = to_plain(defaults)
    names = {f.name for f in dataclasses.fields(defaults)}
    for key, value in raw.items():
        default = getattr(defaults, key) if key in names else None
        if dataclasses.is_dataclass(default) and isinstance(value, Mapping):
            merged[key] = onto_defaults(default, value)
        else:
            merged[key] = value
    return merged


def to_plain(value, leaf: Callable[[Any], Any] | None = None):
    """A config (dataclasses, paths, tuples) as plain YAML-ready data: dicts, lists, strings, numbers.

    ``leaf``: applied to every value that is not a dataclass, path, sequence or mapping (e.g. to
    describe a DataFrame instead of writing it out).
    """
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: to_plain(getattr(value, f.name), leaf) for f in dataclasses.fields(value)}
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, (list, tuple)):
        return [to_plain(v, leaf) for v in value]
    if isinstance(value, Mapping):
        return {k: to_plain(v, leaf) for k, v in value.items()}
    return value if leaf is None else leaf(value)


class _Loader(yaml.SafeLoader):
    """YAML 1.1 loader that also reads ``1e-3`` (no dot) as a float, as YAML 1.2 does."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def parse_override(text: str) -> tuple[list[str], object]:
    """``"fit.lr=0.01"`` -> ``(["fit", "lr"], 0.01)``; the value is read as a YAML scalar."""
    key, sep, value = text.partition("=")
    key = key.strip()
    if not sep or not key or any(not part for part in key.split(".")):
        raise ConfigError(f"--set {text!r}: expected KEY.SUB=VALUE, e.g. fit.lr=0.01")
    if not value.strip():
        raise ConfigError(f"--set {text!r}: no value after '='; write null to mean no value")
    return key.split("."), parse_yaml(value, f"--set {text!r}: value {value!r}")


def apply_overrides(raw: dict, overrides: list[str]) -> dict:
    """Return a copy of the raw config mapping with each ``KEY.SUB=VALUE`` of ``overrides`` set.

    Sections are created where missing, so the typed check that follows names an unknown key.
    """
    result = _deep_copy(raw)
    for text in overrides:
        parts, value = parse_override(text)
        node = result
        for depth, part in enumerate(parts[:-1]):
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                where = ".".join(parts[: depth + 1])
                raise ConfigError(f"--set {text!r}: {where} is a value ({child!r}), not a section")
            node = child
        node[parts[-1]] = value
    return result


def _deep_copy(raw):
    if isinstance(raw, dict):
        return {k: _deep_copy(v) for k, v in raw.items()}
    if isinstance(raw, list):
        return [_deep_copy(v) for v in raw]
    return raw


def read_yaml(path, what: str = "config file") -> dict:
    """Read a YAML file whose top level is a mapping (every config of the project goes through here).

    ``what`` names the file in errors (``"mapping"``, ``"aircraft config"``, ...).

    Raises:
        FileNotFoundError: no such file. ConfigError: not valid YAML, or not a mapping at the top.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{what} {str(path)!r} does not exist")
    try:
        raw = yaml.load(path.read_text(), Loader=_Loader)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{what} {str(path)!r} is not valid YAML: {exc}") from exc
    if not isinstance(raw, dict):
        raise ConfigTypeError(f"{what} {str(path)!r}: expected a mapping at the top, got {raw!r}")
    return raw


def parse_yaml(text: str, where: str):
    """A YAML document or scalar read with the project's loader (``1e-3`` is a float)."""
    try:
        return yaml.load(text, Loader=_Loader)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{where} is not valid YAML ({exc})") from exc
