"""Mutants for the tests of bad input on the model side (issue 12).

Model files: ``model_file_mutants(path)`` makes, from one valid file written by ``save_model``,
the broken and foreign files a careful tester would try, each with the message ``load_model``
must give; ``truncations`` and ``byte_flips`` sweep cuts and single-byte flips through a file.

Training runs: ``table_mutants(table)`` makes, from one valid training table, the tables and
config changes a careful tester would try, each with the config key the error must start with.
"""

from __future__ import annotations

import io
import pickle
import zipfile
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import torch


@dataclass
class Mutant:
    """``name``: what was done; ``data``: the file's bytes; ``match``: a regex of the error."""

    name: str
    data: bytes
    match: str


def _saved(obj) -> bytes:
    buffer = io.BytesIO()
    torch.save(obj, buffer)
    return buffer.getvalue()


class _Code:
    """A pickle that runs ``marker.touch()`` when unpickled by a loader that runs code."""

    def __init__(self, marker: Path):
        self.marker = marker

    def __reduce__(self):
        return (Path.touch, (self.marker,))


def model_file_mutants(path: Path, marker: Path) -> list[Mutant]:
    """Broken and foreign files made from the valid model file ``path``.

    ``marker``: a file that the pickle-with-code mutant would create if it were run. Content
    mutants drop the file's ``digest`` (as a file written by another tool would have none), so
    the check that they exercise is the one behind the digest; ``stale digest`` keeps it.
    """
    data = path.read_bytes()
    content = torch.load(path, weights_only=True)
    bare = {k: v for k, v in content.items() if k != "digest"}
    state = dict(content["state_dict"])
    weight = next(k for k in state if k.endswith("weight"))
    unreadable = r"not a readable model file, truncated or corrupt"
    refused = r"not a neurofuzzy model file: torch\.load\(weights_only=True\) refuses it"
    foreign = r"not a neurofuzzy model file \(no format 'neurofuzzy-model'\)"
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        archive.writestr("notes.txt", "not a model")
    return [
        Mutant("empty file", b"", unreadable + r" \(EOFError\)"),
        Mutant("truncated to half", data[: len(data) // 2], unreadable),
        Mutant("truncated by one byte", data[:-1], unreadable),
        Mutant("random bytes", np.random.default_rng(0).bytes(4096), f"{refused}|{unreadable}"),
        Mutant("a YAML file", b"name: run\nseed: 0\n", refused),
        Mutant("a zip archive that is not torch's", buffer.getvalue(), unreadable),
        Mutant("pickle with code", pickle.dumps(_Code(marker)), refused),
        Mutant("a foreign torch dict", _saved({"weights": torch.zeros(2)}), foreign),
        Mutant("a bare state_dict", _saved(state), foreign),
        Mutant("a list", _saved([1, 2, 3]), foreign),
        Mutant("no hparams", _saved({k: v for k, v in bare.items() if k != "hparams"}),
               r"lacks the key\(s\) \['hparams'\]; it is damaged or not ours"),
        Mutant("no state_dict", _saved({k: v for k, v in bare.items() if k != "state_dict"}),
               r"lacks the key\(s\) \['state_dict'\]"),
        Mutant("no envelope", _saved({k: v for k, v in bare.items() if k != "envelope"}),
               r"lacks the key\(s\) \['envelope'\]"),
        Mutant("hparams a list", _saved({**bare, "hparams": [1, 2]}),
               r"key 'hparams' holds a list, expected dict"),
        Mutant("a state_dict entry not a tensor", _saved({**bare, "state_dict": {**state, weight: [1.0]}}),
               rf"state_dict entries \['{weight}'\] are not tensors"),
        Mutant("hparams with a bad value", _saved({**bare, "hparams": {**bare["hparams"], "hidden": [-1]}}),
               r"hparams do not build a FFNN: hidden must be a sequence of positive integers"),
        Mutant("hparams with an unknown keyword",
               _saved({**bare, "hparams": {**bare["hparams"], "colour": "red"}}),
               r"hparams do not build a FFNN: .*unexpected keyword argument 'colour'"),
        Mutant("state_dict missing a tensor",
               _saved({**bare, "state_dict": {k: v for k, v in state.items() if k != weight}}),
               rf"state_dict does not fit the FFNN of its hparams: Missing key\(s\) .*{weight}"),
        Mutant("state_dict with an extra tensor",
               _saved({**bare, "state_dict": {**state, "extra": torch.zeros(1)}}),
               r"state_dict does not fit the FFNN of its hparams: Unexpected key\(s\) .*extra"),
        Mutant("state_dict with a wrong shape",
               _saved({**bare, "state_dict": {**state, weight: torch.zeros(3, 3)}}),
               rf"state_dict does not fit .*size mismatch for {weight}"),
        Mutant("NaN weights", _saved({**bare, "state_dict": {**state, weight: state[weight] * np.nan}}),
               rf"tensors \['{weight}'\] hold NaN or infinite values \(a diverged fit\)"),
        Mutant("input_names not the model's", _saved({**bare, "input_names": ["b", "a"]}),
               r"input_names \['b', 'a'\] differ from the model's \['a', 'b'\]"),
        Mutant("envelope of other inputs", _saved({**bare, "envelope": {"a": [0.0, 1.0]}}),
               r"envelope names \['a'\], expected the inputs \['a', 'b'\]"),
        Mutant("envelope bounds reversed", _saved({**bare, "envelope": {"a": [1.0, 0.0], "b": [0.0, 1.0]}}),
               r"envelope\['a'\] must be finite \[min, max\], got \[1\.0, 0\.0\]"),
        Mutant("stale digest (weights changed after writing)",
               _saved({**content, "state_dict": {**state, weight: state[weight] + 1.0}}),
               r"the model file is corrupt: its content does not match the digest"),
        Mutant("format version 99", _saved({**content, "format_version": 99}),
               r"format version 99 is not supported; this library reads versions \[1\]"),
        Mutant("unknown kind", _saved({**bare, "kind": "anfis"}),
               r"unknown model kind 'anfis'; must be one of \['flm', 'ffnn'\]"),
    ]


def legacy_bytes(path: Path) -> bytes:
    """The model file ``path`` rewritten in torch's legacy (non-zip) serialisation, whose
    corruptions surface as other exceptions (EOFError, IndexError, KeyError, struct.error)."""
    buffer = io.BytesIO()
    torch.save(torch.load(path, weights_only=True), buffer, _use_new_zipfile_serialization=False)
    return buffer.getvalue()


def truncations(data: bytes, stride: int) -> Iterator[tuple[int, bytes]]:
    """``(length, data[:length])`` for every ``stride``-th length below ``len(data)``."""
    for length in range(0, len(data), stride):
        yield length, data[:length]


def byte_flips(data: bytes, stride: int) -> Iterator[tuple[int, bytes]]:
    """``(i, data with byte i inverted)`` for every ``stride``-th position."""
    for i in range(0, len(data), stride):
        flipped = bytearray(data)
        flipped[i] ^= 0xFF
        yield i, bytes(flipped)


# --- training runs ------------------------------------------------------------------------


def valid_table(n: int = 240, seed: int = 1) -> pd.DataFrame:
    """A table ``t, a, b, y, airborne`` that a run with inputs ``a, b`` and target ``y`` fits."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.25
    a = np.sin(0.3 * t) + 0.05 * rng.standard_normal(n)
    b = np.cos(0.17 * t)
    return pd.DataFrame({"t": t, "a": a, "b": b, "y": a**2 + 0.5 * b, "airborne": t < 50.0})


@dataclass
class RunMutant:
    """A broken training table or config: ``table`` (``None``: the valid one) or ``text`` (the
    CSV file's text), ``config`` (changes to the sections of the run config), ``key``, the key
    path the one-line error must start with, and ``match``, a regex of the rest."""

    name: str
    key: str
    match: str
    table: pd.DataFrame | None = None
    config: dict = field(default_factory=dict)
    text: str | None = None


def table_mutants(table: pd.DataFrame) -> list[RunMutant]:
    """Tables and configs made from the valid ``table`` (``valid_table``)."""
    nan = table.copy()
    nan.loc[17, "a"] = np.nan
    late = table.copy()
    late.loc[30, "t"] = 0.0
    return [
        RunMutant("missing target column", "data.target", r"missing column\(s\) \['Cz'\]",
                  config={"data": {"target": "Cz"}}),
        RunMutant("missing input column", r"data.inputs[1]", r"missing column\(s\) \['c'\]",
                  config={"data": {"inputs": ["a", "c"]}}),
        RunMutant("NaN in an input", r"data.inputs[0]", r"column 'a' has 1 NaN/inf value\(s\), first at rows \[17\]",
                  table=nan),
        RunMutant("a constant input", r"data.inputs[1]", r"input\(s\) constant .*\{'b': 1\.0\}",
                  table=table.assign(b=1.0)),
        RunMutant("rows column of 0/1", "data.rows", r"column 'airborne' must be boolean \(True/False\), got dtype int64",
                  table=table.assign(airborne=table["airborne"].astype(int)), config={"data": {"rows": "airborne"}}),
        RunMutant("rows column missing", "data.rows", r"rows='on_ground' is not a column",
                  config={"data": {"rows": "on_ground"}}),
        RunMutant("time not increasing", "data.time_column", r"time column 't' does not increase strictly: row 30",
                  table=late),
        RunMutant("a duplicated input column", r"data.inputs[0]", r"column 'a' appears 2 times in the header",
                  table=table.rename(columns={"b": "a"}), config={"data": {"inputs": ["a"]}}),
        RunMutant("an empty file", "data.train", r"not a readable table", text=""),
        RunMutant("a truncated last line", r"data.target", r"column 'y' has 1 NaN/inf value\(s\), first at rows \[239\]",
                  text=table.to_csv(index=False).rstrip("\n").rsplit(",", 2)[0] + "\n"),
    ]
