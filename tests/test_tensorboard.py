"""The TensorBoard events of training runs, read back as TensorBoard reads them: EventAccumulator
for the tags, curves and images; TensorBoard's own hparams backend for the HParams table."""

from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from tensorboard import context
from tensorboard.backend.event_processing import data_provider, plugin_event_multiplexer
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
from tensorboard.plugins import base_plugin
from tensorboard.plugins.hparams import api_pb2, backend_context, get_experiment, list_session_groups, metadata

from neurofuzzy.trainer.runner import run
from neurofuzzy.trainer.tensorboard import HPARAMS, KEY_HPARAMS, METRICS


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Four runs in one logdir: an FLM by structure search (least squares), an FLM of a fixed
    structure fitted by hybrid steps and one by a least-squares solve, an FFNN by Adam."""
    rng = np.random.default_rng(7)
    n = 240
    t = np.arange(n) * 0.25
    a = np.sin(0.3 * t) + 0.05 * rng.standard_normal(n)
    b = np.cos(0.17 * t)
    table = pd.DataFrame({"t": t, "a": a, "b": b, "y": a**2 + 0.5 * b})
    logdir = tmp_path_factory.mktemp("runs")

    def one(name, **sections):
        config = {"name": name, "data": {"train": table, "inputs": ["a", "b"], "target": "y"},
                  "output": {"runs_dir": str(logdir), "figure": False}, **sections}
        return run(config)

    fixed = {"kind": "flm", "mf_counts": {"a": 3, "b": 2}}
    results = {
        "search": one("search"),
        "hybrid": one("hybrid", model=fixed, structure={"enabled": False},
                      fit={"method": "hybrid", "iterations": 5}),
        "lstsq": one("lstsq", model=fixed, structure={"enabled": False}, fit={"method": "lstsq"}),
        "ffnn": one("ffnn", seed=3, model={"kind": "ffnn", "hidden": [8]},
                    fit={"method": "adam", "iterations": 30, "lr": 0.01, "checkpoint_every": None}),
    }
    return SimpleNamespace(logdir=logdir, results=results)


def _events(run_dir):
    acc = EventAccumulator(str(run_dir), size_guidance={"scalars": 0, "images": 0, "tensors": 0})
    acc.Reload()
    return acc


def _steps(acc, tag):
    return [e.step for e in acc.Scalars(tag)]


def _values(acc, tag):
    return [e.value for e in acc.Scalars(tag)]


def test_each_run_writes_one_events_file_and_no_sub_run(runs):
    for result in runs.results.values():
        assert len(list(result.run_dir.glob("events.out.tfevents.*"))) == 1
        assert [p for p in result.run_dir.iterdir() if p.is_dir()] == []


def test_the_structure_search_is_a_curve_over_its_fits(runs):
    result = runs.results["search"]
    history = result.structure.history
    assert len(history) > 2  # the search fitted candidates beyond the start
    acc = _events(result.run_dir)
    tags = set(acc.Tags()["scalars"])
    curve_tags = {f"fit/structure/{tag}" for tag in ("r2_train", "r2_val", "n_cells", "n_parameters",
                                                      "candidate/r2_train", "candidate/r2_val")}
    curve_tags |= {"structure/mfs/a", "structure/mfs/b"}
    assert curve_tags <= tags
    for tag in curve_tags:
        assert _steps(acc, tag) == list(range(len(history))), tag
    # each candidate's own R^2, and the accepted structure's as a staircase ending at the result
    assert _values(acc, "fit/structure/candidate/r2_val") == pytest.approx(
        [row["r2_val"] for row in history], rel=1e-6)
    cells = _values(acc, "fit/structure/n_cells")
    assert cells[0] == 1 and cells[-1] == result.metrics["n_cells"]
    assert all(later >= earlier for earlier, later in zip(cells, cells[1:]))
    assert _values(acc, "fit/structure/r2_val")[-1] == pytest.approx(result.structure.r2_val, rel=1e-6)
    assert _values(acc, "structure/mfs/a")[-1] == result.metrics["mf_counts"]["a"]
    assert _values(acc, "fit/structure/n_parameters")[-1] == result.metrics["n_cells"] * 3
    accepted = [i for i, row in enumerate(history) if row["accepted"]]
    assert [e.step for e in acc.Tensors("fit/structure/mf_counts/text_summary")] == accepted


def test_hybrid_and_iterative_fits_log_every_iteration_and_a_solve_logs_one_point(runs):
    hybrid = runs.results["hybrid"]
    acc = _events(hybrid.run_dir)
    for tag in ("fit/loss", "fit/loss_val", "fit/r2_train", "fit/r2_val"):
        assert _steps(acc, tag) == [1, 2, 3, 4, 5], tag
    assert _values(acc, "fit/loss") == pytest.approx([row["loss"] for row in hybrid.fit.history], rel=1e-6)

    acc = _events(runs.results["ffnn"].run_dir)
    assert _steps(acc, "fit/loss") == list(range(1, 31))
    assert _steps(acc, "fit/loss_val") == list(range(1, 31))

    lstsq = runs.results["lstsq"]
    acc = _events(lstsq.run_dir)
    assert _steps(acc, "fit/loss") == [1]
    assert _values(acc, "fit/loss")[0] == pytest.approx(lstsq.metrics["mse"], rel=1e-6)


def test_every_run_has_its_prediction_figure_and_its_final_metrics(runs):
    for name, result in runs.results.items():
        acc = _events(result.run_dir)
        # the search is scored by cv on this table and then fitted on every row: no held-out rows
        rows = "in-sample" if result.metrics["validation"] == "cv" else "val"
        assert (name == "search") == (rows == "in-sample")
        assert acc.Tags()["images"] == [f"prediction/{rows}"]
        (image,) = acc.Images(f"prediction/{rows}")
        assert image.encoded_image_string.startswith(b"\x89PNG") and image.width == 500
        for key in ("r2_val", "r2_train", "seconds"):
            assert _values(acc, f"summary/{key}") == pytest.approx([result.metrics[key]], rel=1e-6)


def test_the_default_tab_opens_on_curves_not_on_single_points(runs):
    """Time Series groups the tags of all runs by their first part, sorted by name, and opens the
    first two groups: those must be the curves and the figures; the one-point metrics sort last."""
    points = {}  # tag -> most points in any run
    for result in runs.results.values():
        acc = _events(result.run_dir)
        for tag in acc.Tags()["scalars"]:
            points[tag] = max(points.get(tag, 0), len(acc.Scalars(tag)))
        for tag in acc.Tags()["images"]:
            points[tag] = 2
    groups = list(dict.fromkeys(tag.split("/", 1)[0] for tag in sorted(points)))
    assert groups == ["fit", "prediction", "structure", "summary"]
    assert all(count > 1 for tag, count in points.items() if tag.startswith("fit/"))
    assert all(count == 1 for tag, count in points.items() if tag.startswith("summary/"))


def test_hparams_columns_through_tensorboards_backend(runs):
    multiplexer = plugin_event_multiplexer.EventMultiplexer()
    multiplexer.AddRunsFromDirectory(str(runs.logdir))
    multiplexer.Reload()
    provider = data_provider.MultiplexerDataProvider(multiplexer, str(runs.logdir))
    backend = backend_context.Context(base_plugin.TBContext(
        logdir=str(runs.logdir), data_provider=provider, multiplexer=multiplexer))
    request = api_pb2.GetExperimentRequest(experiment_name="", include_metrics=True, hparams_limit=1000)
    experiment = get_experiment.Handler(context.RequestContext(), backend, "", request).run()
    names = [info.name for info in experiment.hparam_infos]
    # the five shown at first: those that tell runs apart
    assert names[:5] == sorted(KEY_HPARAMS) and {"model.kind", "fit.method", "mf_counts", "data.inputs"} <= set(names[:5])
    assert sorted(names) == sorted(HPARAMS)
    metric_tags = [info.name.tag for info in experiment.metric_infos]
    assert metric_tags[:3] == ["summary/r2_val", "summary/r2_train", "summary/seconds"]
    assert metric_tags == [f"summary/{key}" for key in METRICS]
    assert [info.display_name for info in experiment.metric_infos[:3]] == ["R^2 val", "R^2 train", "seconds"]

    request = api_pb2.ListSessionGroupsRequest(
        experiment_name="",
        allowed_statuses=[api_pb2.STATUS_SUCCESS],
        col_params=[api_pb2.ColParams(hparam=name) for name in names]
        + [api_pb2.ColParams(metric=info.name) for info in experiment.metric_infos],
        start_index=0,
        slice_size=10,
    )
    groups = list_session_groups.Handler(context.RequestContext(), backend, "", request).run().session_groups
    trials = {group.name: group for group in groups}
    assert sorted(trials) == sorted(runs.results)  # one trial per run folder, named by it
    expected = {"search": ("flm", "lstsq"), "hybrid": ("flm", "hybrid"), "lstsq": ("flm", "lstsq"),
                "ffnn": ("ffnn", "adam")}
    for name, (kind, method) in expected.items():
        hparams = trials[name].hparams
        assert hparams["model.kind"].string_value == kind and hparams["fit.method"].string_value == method
        assert hparams["data.inputs"].string_value == "a, b" and hparams["data.target"].string_value == "y"
        metrics = runs.results[name].metrics
        values = {m.name.tag: m.value for m in trials[name].metric_values}
        assert values["summary/r2_val"] == pytest.approx(metrics["r2_val"], rel=1e-6)
        assert values["summary/seconds"] == pytest.approx(metrics["seconds"], rel=1e-6)
    assert trials["hybrid"].hparams["mf_counts"].string_value == "a=3, b=2"
    counts = runs.results["search"].metrics["mf_counts"]
    grown = [f"{k}={v}" for k, v in counts.items() if v > 1]
    assert trials["search"].hparams["mf_counts"].string_value == ", ".join(
        grown + (["others 1"] if len(grown) < len(counts) else []))
    assert "mf_counts" not in trials["ffnn"].hparams and trials["ffnn"].hparams["model.hidden"].string_value == "8 tanh"


def test_hparams_in_the_event_file_as_event_accumulator_reads_them(runs):
    acc = _events(runs.results["ffnn"].run_dir)
    content = acc.PluginTagToContent(metadata.PLUGIN_NAME)
    experiment = metadata.parse_experiment_plugin_data(content[metadata.EXPERIMENT_TAG])
    start = metadata.parse_session_start_info_plugin_data(content[metadata.SESSION_START_INFO_TAG])
    assert {"model.kind", "fit.method", "mf_counts", "data.inputs"} <= {h.name for h in experiment.hparam_infos}
    assert {h.name for h in experiment.hparam_infos if h.differs} == set(KEY_HPARAMS)
    assert start.hparams["model.kind"].string_value == "ffnn"
    assert start.hparams["fit.method"].string_value == "adam"
    assert start.hparams["fit.lr"].number_value == 0.01
