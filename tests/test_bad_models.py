"""Corrupt, truncated and foreign model files: ``load_model`` raises ValueError naming the file.

Every mutant is made from one valid file written by ``save_model`` (``_mutants_model``).
"""

import math
import re

import pytest
import torch

from _mutants_model import byte_flips, legacy_bytes, model_file_mutants, truncations
from neurofuzzy.export import load_model, save_model
from neurofuzzy.ffnn import FFNN
from neurofuzzy.flm import FuzzyLogicModel

# torch warns about the pickle protocol of the hand-made pickles before refusing them
pytestmark = pytest.mark.filterwarnings("ignore:Detected pickle protocol")


_ORIGINALS = {}


def _original(good):
    if good not in _ORIGINALS:
        _ORIGINALS[good] = load_model(good)
    return _ORIGINALS[good]


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    torch.manual_seed(0)
    model = FFNN(2, hidden=(6,), x_min=[0.0, -1.0], x_max=[1.0, 1.0], input_names=["a", "b"])
    return save_model(model, tmp_path_factory.mktemp("good") / "model.pt", {"target": "y"})


def _loads_as_the_original(path, good) -> bool:
    """The file loads and gives the original's weights, names and envelope."""
    loaded, original = load_model(path), _original(good)
    same_weights = all(
        torch.equal(value, original.module.state_dict()[key])
        for key, value in loaded.module.state_dict().items()
    )
    return (
        same_weights
        and loaded.input_names == original.input_names
        and loaded.envelope == original.envelope
        and loaded.target == original.target
    )


def test_the_valid_file_loads(good):
    assert load_model(good).input_names == ["a", "b"]


def test_each_mutant_is_a_value_error_naming_the_file(good, tmp_path):
    marker = tmp_path / "code-ran"
    mutants = model_file_mutants(good, marker)
    assert len(mutants) >= 25
    path = tmp_path / "mutant.pt"
    wrong = []
    for mutant in mutants:
        path.write_bytes(mutant.data)
        try:
            load_model(path)
        except ValueError as exc:
            message = str(exc)
            if not (message.startswith(f"{path}: ") and "\n" not in message
                    and re.search(mutant.match, message)):
                wrong.append(f"{mutant.name}: {message}")
        except Exception as exc:  # noqa: BLE001 - any other exception is the defect tested for
            wrong.append(f"{mutant.name}: {type(exc).__name__}: {exc}")
        else:
            wrong.append(f"{mutant.name}: loaded")
    assert wrong == []
    assert not marker.exists()  # the pickle's code never ran


def test_truncation_anywhere_is_a_value_error(good, tmp_path):
    path = tmp_path / "cut.pt"
    data = good.read_bytes()
    for length, cut in truncations(data, stride=37):
        path.write_bytes(cut)
        with pytest.raises(ValueError, match=rf"^{path}: ") as caught:
            load_model(path)
        assert "\n" not in str(caught.value), length


def test_a_changed_byte_is_an_error_or_changes_nothing(good, tmp_path):
    """Every single-byte flip either raises ValueError naming the file or (where it falls in
    zip bookkeeping the reader does not use) loads the original model exactly."""
    path = tmp_path / "flip.pt"
    data = good.read_bytes()
    outcomes = {"error": 0, "same": 0}
    for i, flipped in byte_flips(data, stride=11):
        path.write_bytes(flipped)
        try:
            same = _loads_as_the_original(path, good)
        except ValueError as exc:
            assert str(exc).startswith(f"{path}: "), (i, exc)
            outcomes["error"] += 1
            continue
        assert same, f"a flip at byte {i} loaded a different model"
        outcomes["same"] += 1
    assert outcomes["error"] > 0.3 * len(data) / 11  # the sweep reaches the content


def test_the_legacy_format_too_and_its_exceptions_are_translated(good, tmp_path):
    """torch's legacy serialisation fails on corrupt bytes with EOFError, IndexError, KeyError
    or struct.error (the issue's EOFError with no message, IndexError, ...): each is a
    ValueError naming the file, with torch's exception as its cause."""
    legacy = tmp_path / "legacy.pt"
    legacy.write_bytes(legacy_bytes(good))
    assert _loads_as_the_original(legacy, good)
    data = legacy.read_bytes()
    path = tmp_path / "mutant.pt"
    causes = set()
    mutants = list(truncations(data, stride=13)) + list(byte_flips(data, stride=5))
    for i, mutant in mutants:
        path.write_bytes(mutant)
        try:
            same = _loads_as_the_original(path, good)
        except ValueError as exc:
            assert str(exc).startswith(f"{path}: "), (i, exc)
            if exc.__cause__ is not None:
                causes.add(type(exc.__cause__).__name__)
            continue
        assert same, f"mutant {i} loaded a different model"
    assert {"EOFError", "IndexError", "KeyError", "UnpicklingError"} <= causes, causes


def test_a_missing_file_and_a_folder(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"model file '.*nowhere\.pt' does not exist"):
        load_model(tmp_path / "nowhere.pt")
    with pytest.raises(ValueError, match=rf"^{tmp_path}: is a folder, not a model file"):
        load_model(tmp_path)


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_a_model_with_non_finite_weights_is_not_saved(tmp_path, bad):
    model = FuzzyLogicModel(1, [2], x_min=[0.0], x_max=[1.0])
    with torch.no_grad():
        model.coefficients[0, 0] = bad
    with pytest.raises(ValueError, match=r"tensors \['coefficients'\] hold NaN or infinite values"):
        save_model(model, tmp_path / "m.pt")
    assert not (tmp_path / "m.pt").exists()


def test_the_digest_covers_metadata_and_a_file_without_one_still_loads(good, tmp_path):
    content = torch.load(good, weights_only=True)
    changed = tmp_path / "changed.pt"
    torch.save({**content, "metrics": {"r2_val": 0.999}}, changed)  # digest kept: stale
    with pytest.raises(ValueError, match="does not match the digest"):
        load_model(changed)
    unsigned = tmp_path / "unsigned.pt"
    torch.save({k: v for k, v in content.items() if k != "digest"}, unsigned)
    assert _loads_as_the_original(unsigned, good)
