"""The shared typed-config builder: every key checked, errors naming the key path."""

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import pytest

from neurofuzzy.config import ConfigError, ConfigTypeError, from_mapping


@dataclass(frozen=True)
class Inner:
    gain: float = 1.0
    mode: Literal["a", "b"] = "a"
    steps: Sequence[float] = (1.0, 2.0)

    def __post_init__(self):
        if self.gain < 0:
            raise ValueError(f"gain must be >= 0, got {self.gain}")


@dataclass(frozen=True)
class Outer:
    name: str
    inner: Inner = field(default_factory=Inner)
    limit: int | None = None
    pair: tuple[float, int] = (0.0, 0)
    table: dict[str, float] = field(default_factory=dict)


def test_builds_nested_sections_with_conversions():
    cfg = from_mapping(Outer, {"name": "x", "inner": {"gain": 2, "mode": "b", "steps": [3, 4]},
                               "limit": None, "pair": [1, 2], "table": {"k": 1}}, "run")
    assert cfg == Outer("x", Inner(2.0, "b", (3.0, 4.0)), None, (1.0, 2), {"k": 1.0})
    assert isinstance(cfg.inner.gain, float) and isinstance(cfg.inner.steps, tuple)


@pytest.mark.parametrize("raw, error, message", [
    ({"name": "x", "inner": {"gian": 1}}, ConfigError, r"^run\.inner\.gian: unknown key; run\.inner takes"),
    ({}, ConfigError, r"^run\.name: required key is missing"),
    ({"name": "x", "inner": {"gain": "fast"}}, ConfigTypeError, r"^run\.inner\.gain: expected float, got 'fast'"),
    ({"name": "x", "inner": {"gain": True}}, ConfigTypeError, r"^run\.inner\.gain: expected float, got True"),
    ({"name": "x", "inner": {"mode": "c"}}, ConfigError, r"^run\.inner\.mode: expected one of \['a', 'b'\]"),
    ({"name": "x", "inner": {"steps": [1, "two"]}}, ConfigTypeError, r"^run\.inner\.steps\[1\]: expected float"),
    ({"name": "x", "limit": 2.5}, ConfigTypeError, r"^run\.limit: expected int or null, got 2\.5"),
    ({"name": "x", "pair": [1.0]}, ConfigError, r"^run\.pair: expected 2 items"),
    ({"name": "x", "table": {"k": "v"}}, ConfigTypeError, r"^run\.table\.k: expected float"),
    ({"name": "x", "inner": {"gain": -1.0}}, ConfigError, r"^run\.inner: gain must be >= 0, got -1\.0"),
    ({"name": "x", "inner": 3}, ConfigTypeError, r"^run\.inner: expected a mapping of Inner keys, got 3"),
])
def test_errors_name_the_key_path(raw, error, message):
    with pytest.raises(error, match=message):
        from_mapping(Outer, raw, "run")


def test_check_fields_checks_a_config_made_in_python_as_a_file_is_checked():
    """One mechanism: the annotation and a value rule, named by the field, whether the config
    was built in Python (check_fields in __post_init__) or from a file (from_mapping, where the
    error names the key path instead of the class)."""
    from neurofuzzy.config import check_fields, positive

    @dataclass(frozen=True)
    class Options:
        gain: float = 1.0
        window: int = 3
        pair: tuple[float, float] | None = None
        mode: Literal["x", "y"] = "x"

        def __post_init__(self):
            check_fields(self, {"mode": lambda v: None}, positive)

    Options(gain=2, window=5, pair=(1.0, 2.0))  # an int is a float, as in a file
    cases = [
        (dict(gain=-1.0), ConfigError, r"^Options\.gain: expected a positive number, got -1\.0$"),
        (dict(gain="a"), ConfigTypeError, r"^Options\.gain: expected float, got 'a'$"),
        (dict(window=2.5), ConfigTypeError, r"^Options\.window: expected int, got 2\.5$"),
        (dict(pair=(1.0, 0.0)), ConfigError, r"^Options\.pair: expected positive numbers"),
        (dict(mode="z"), ConfigError, r"^Options\.mode: expected one of \['x', 'y'\]"),
    ]
    for kwargs, error, message in cases:
        with pytest.raises(error, match=message):
            Options(**kwargs)
    with pytest.raises(ConfigError, match=r"^section\.gain: expected a positive number, got 0\.0$"):
        from_mapping(Options, {"gain": 0.0}, "section")
