"""FlightDataset: reading, validation, splits, training range, units."""

import numpy as np
import pandas as pd
import pytest
import torch

from conftest import MACKEY_GLASS
from neurofuzzy.dataset import ColumnError, ColumnTypeError, FlightDataset

MG_COLUMNS = ["x_t-18", "x_t-12", "x_t-6", "x_t", "x_t+6"]


def _table(n=100):
    t = np.arange(n) * 0.25
    return pd.DataFrame(
        {
            "t": t,
            "alpha": np.sin(t),
            "q": np.cos(0.7 * t),
            "Cm": 0.1 * np.sin(t) - 0.02 * np.cos(0.7 * t),
            "airborne": t < 20.0,
        }
    )


def test_mackey_glass_file_loads_500_by_5():
    ds = FlightDataset(
        MACKEY_GLASS / "jang-example4-data.trn",
        MG_COLUMNS[:4],
        MG_COLUMNS[4],
        columns=MG_COLUMNS,
        split=None,
    )
    assert ds.x.shape == (500, 4) and ds.y.shape == (500,)
    assert ds.x.dtype == torch.float64
    # first row of the file, by hand
    np.testing.assert_allclose(
        ds.x[0].numpy(), [9.4786900e-01, 1.0659210e00, 1.1351670e00, 1.1392560e00]
    )
    assert float(ds.y[0]) == pytest.approx(1.0516550e00)
    assert ds.n_train == 500 and ds.n_val == 0
    assert ds.time is None
    assert ds.units == {name: None for name in MG_COLUMNS}


def test_block_split_contiguous_disjoint_and_spread():
    ds = FlightDataset(_table(100), ["alpha", "q"], "Cm", n_blocks=5, val_fraction=0.2, seed=3)
    train, val = set(ds.train_index.tolist()), set(ds.val_index.tolist())
    assert train.isdisjoint(val) and train | val == set(range(100))
    assert len(val) == 20
    val_sorted = ds.val_index.numpy()
    # exactly five runs of consecutive rows, one in each fifth of the record
    breaks = np.flatnonzero(np.diff(val_sorted) != 1)
    runs = np.split(val_sorted, breaks + 1)
    assert len(runs) == 5
    for i, run in enumerate(runs):
        assert run.size == 4
        assert 20 * i <= run[0] and run[-1] < 20 * (i + 1)


def test_block_split_depends_on_seed_and_is_reproducible():
    a = FlightDataset(_table(), ["alpha", "q"], "Cm", seed=1).val_index
    b = FlightDataset(_table(), ["alpha", "q"], "Cm", seed=1).val_index
    c = FlightDataset(_table(), ["alpha", "q"], "Cm", seed=2).val_index
    assert torch.equal(a, b)
    assert not torch.equal(a, c)


def test_random_split_sizes():
    ds = FlightDataset(_table(100), ["alpha", "q"], "Cm", split="random", val_fraction=0.3)
    assert ds.n_val == 30 and ds.n_train == 70
    assert set(ds.train_index.tolist()).isdisjoint(ds.val_index.tolist())


def test_ranges_from_training_rows_only():
    table = _table(100)
    # an extreme value inside a validation block must not widen the training range
    probe = FlightDataset(table, ["alpha", "q"], "Cm", seed=0)
    i = int(probe.val_index[0])
    table.loc[i, "alpha"] = 50.0
    ds = FlightDataset(table, ["alpha", "q"], "Cm", seed=0)
    x_train, _ = ds.train_tensors()
    assert torch.equal(ds.x_min, x_train.min(dim=0).values)
    assert torch.equal(ds.x_max, x_train.max(dim=0).values)
    assert float(ds.x_max[0]) < 1.0 + 1e-12
    assert ds.envelope["alpha"] == (float(ds.x_min[0]), float(ds.x_max[0]))
    assert ds.y_mean == pytest.approx(float(ds.train_tensors()[1].mean()))


def test_tensors_and_getitem():
    ds = FlightDataset(_table(50), ["q", "alpha"], "Cm", split=None, dtype=torch.float32)
    x, y = ds[7]
    assert x.shape == (2,) and y.shape == ()
    assert x.dtype == torch.float32
    assert float(x[0]) == pytest.approx(np.cos(0.7 * 7 * 0.25), rel=1e-6)
    xv, yv = ds.val_tensors()
    assert xv.shape == (0, 2) and yv.shape == (0,)
    assert len(ds) == 50


def test_units_known_and_given():
    ds = FlightDataset(_table(), ["alpha", "q"], "Cm", units={"Cm": "1"})
    assert ds.units == {"alpha": "rad", "q": "rad/s", "Cm": "1", "t": "s"}
    with pytest.raises(ValueError, match="'nope'"):
        FlightDataset(_table(), ["alpha", "q"], "Cm", units={"nope": "m"})


def test_missing_columns_listed_with_available():
    with pytest.raises(ValueError, match=r"\['beta', 'Cn'\].*available.*'alpha'"):
        FlightDataset(_table(), ["alpha", "beta"], "Cn")


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_nonfinite_rows_named_not_dropped(bad):
    table = _table()
    table.loc[[10, 12], "q"] = bad
    with pytest.raises(ValueError, match=r"'q' has 2 NaN/inf.*rows \[10, 12\].*t = \[2.5, 3.0\]"):
        FlightDataset(table, ["alpha", "q"], "Cm")


def test_nonfinite_target_named():
    table = _table()
    table.loc[3, "Cm"] = np.nan
    with pytest.raises(ValueError, match="'Cm'"):
        FlightDataset(table, ["alpha", "q"], "Cm")


def test_rows_mask_and_column_select_explicitly():
    table = _table(100)
    table.loc[90, "q"] = np.nan  # not airborne (t = 22.5 s): excluded by rows=
    ds = FlightDataset(table, ["alpha", "q"], "Cm", rows="airborne")
    assert len(ds) == 80
    assert ds.row_labels.tolist() == list(range(80))
    mask = np.zeros(100, dtype=bool)
    mask[:60] = True
    assert len(FlightDataset(table, ["alpha", "q"], "Cm", rows=mask)) == 60
    with pytest.raises(TypeError, match="boolean"):
        FlightDataset(table, ["alpha", "q"], "Cm", rows="t")
    with pytest.raises(ValueError, match=r"shape \(3,\)"):
        FlightDataset(table, ["alpha", "q"], "Cm", rows=np.ones(3, dtype=bool))


def test_constant_input_is_an_error():
    table = _table()
    table["df"] = 0.52
    with pytest.raises(ValueError, match=r"constant.*'df': 0.52.*remove"):
        FlightDataset(table, ["alpha", "df"], "Cm")


def test_check_sample_count():
    ds = FlightDataset(_table(100), ["alpha", "q"], "Cm", val_fraction=0.2)
    ds.check_sample_count(80)
    with pytest.raises(ValueError, match="80 training samples for a model of 81 parameters"):
        ds.check_sample_count(81)


def test_time_must_increase():
    table = _table()
    table.loc[5, "t"] = 0.0
    with pytest.raises(ValueError, match="does not increase strictly: row 5"):
        FlightDataset(table, ["alpha", "q"], "Cm")


def test_bad_arguments():
    with pytest.raises(ValueError, match="Must be one of"):
        FlightDataset(_table(), ["alpha"], "Cm", split="kfold")
    with pytest.raises(ValueError, match="val_fraction"):
        FlightDataset(_table(), ["alpha"], "Cm", val_fraction=1.5)
    with pytest.raises(ValueError, match="also among the inputs"):
        FlightDataset(_table(), ["alpha", "Cm"], "Cm")
    with pytest.raises(ValueError, match="cannot hold a validation block"):
        FlightDataset(_table(10), ["alpha"], "Cm", n_blocks=10, val_fraction=0.2)
    with pytest.raises(FileNotFoundError, match="nowhere.csv"):
        FlightDataset("nowhere.csv", ["alpha"], "Cm")


def test_csv_with_header_and_headerless(tmp_path):
    table = _table(40)
    path = tmp_path / "processed.csv"
    table.to_csv(path, index=False)
    ds = FlightDataset(path, ["alpha", "q"], "Cm")
    assert torch.allclose(ds.y, torch.tensor(table["Cm"].to_numpy()))
    headerless = tmp_path / "raw.csv"
    table[["alpha", "q", "Cm"]].to_csv(headerless, index=False, header=False)
    ds2 = FlightDataset(headerless, ["alpha", "q"], "Cm", columns=["alpha", "q", "Cm"])
    assert torch.allclose(ds2.x, ds.x)
    with pytest.raises(ValueError, match="3 columns but columns= gives 2"):
        FlightDataset(headerless, ["alpha"], "q", columns=["alpha", "q"])


def test_dataframe_columns_renamed_and_non_numeric_named():
    frame = pd.DataFrame(np.arange(30.0).reshape(10, 3))
    ds = FlightDataset(frame, ["a", "b"], "c", columns=["a", "b", "c"], split=None)
    assert ds.x.shape == (10, 2) and float(ds.y[1]) == 5.0
    with pytest.raises(ValueError, match="columns has 2 names"):
        FlightDataset(frame, ["a"], "b", columns=["a", "b"])
    text = pd.DataFrame({"a": ["x"] * 5, "b": np.arange(5.0)})
    with pytest.raises(ValueError, match="column 'a' is not numeric"):
        FlightDataset(text, ["a"], "b", split=None)


# --- errors that name the column (issue 12) ---------------------------------------------


def _column_of(call):
    with pytest.raises(ColumnError) as caught:
        call()
    return caught.value.column


def test_column_errors_name_the_column():
    table = _table()
    assert _column_of(lambda: FlightDataset(table, ["alpha", "beta"], "Cm")) == "beta"
    assert _column_of(lambda: FlightDataset(table, ["alpha", "q"], "Cz")) == "Cz"
    nan = table.copy()
    nan.loc[4, "q"] = np.nan
    assert _column_of(lambda: FlightDataset(nan, ["alpha", "q"], "Cm")) == "q"
    assert _column_of(lambda: FlightDataset(table.assign(q=1.0), ["alpha", "q"], "Cm")) == "q"
    assert _column_of(lambda: FlightDataset(table, ["alpha", "q"], "Cm", rows="ground")) == "ground"
    late = table.copy()
    late.loc[5, "t"] = 0.0
    assert _column_of(lambda: FlightDataset(late, ["alpha", "q"], "Cm")) == "t"


def test_a_rows_column_of_zeros_and_ones_is_a_type_error_naming_it():
    table = _table().assign(airborne=lambda f: f["airborne"].astype(int))
    with pytest.raises(ColumnTypeError, match=r"column 'airborne' must be boolean \(True/False\), "
                       r"got dtype int64 with values such as \['0', '1'\]") as caught:
        FlightDataset(table, ["alpha", "q"], "Cm", rows="airborne")
    assert isinstance(caught.value, TypeError) and caught.value.column == "airborne"


def test_a_duplicated_header_name_is_an_error_not_a_silent_rename(tmp_path):
    table = _table(40)
    path = tmp_path / "dup.csv"
    table.to_csv(path, index=False)
    header, *rows = path.read_text().splitlines()
    path.write_text("\n".join([header.replace("alpha", "q"), *rows]) + "\n")  # two 'q' columns
    with pytest.raises(ColumnError, match=r"dup\.csv: column 'q' appears 2 times in the header"):
        FlightDataset(path, ["q"], "Cm")
    # a duplicated column nobody asks for is left alone (pandas calls the second 'q.1')
    assert FlightDataset(path, ["t"], "Cm", time_column=None).n_inputs == 1
    frame = pd.concat([table, table[["q"]]], axis=1)
    with pytest.raises(ColumnError, match=r"column 'q' appears 2 times in the table"):
        FlightDataset(frame, ["alpha", "q"], "Cm")


@pytest.mark.parametrize("content", [b"", b"\x00\xff\xfe binary \x81\x00" * 20])
def test_an_unreadable_file_is_named(tmp_path, content):
    path = tmp_path / "bad.csv"
    path.write_bytes(content)
    with pytest.raises(ValueError, match=r"bad\.csv: not a readable table"):
        FlightDataset(path, ["alpha"], "Cm")
