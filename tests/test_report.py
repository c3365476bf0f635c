"""Report writer, figures and the ``report`` command on small synthetic tables."""

import argparse
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from neurofuzzy.analysis import figures
from neurofuzzy.analysis.derivatives import TABLE4_COLUMNS
from neurofuzzy.analysis.hysteresis import HysteresisConfig, sideslip_loops
from neurofuzzy.analysis.report import TABLE3_COLUMNS, flight_summary, rebuild_report, write_report
from neurofuzzy.commands import COMMANDS
from neurofuzzy.commands import report as report_cli

from _analytic import Analytic

DEG = math.pi / 180


def processed(n=80):
    t = np.arange(n) * 0.25
    return pd.DataFrame({
        "t": t, "V": 70 - 0.05 * t, "h": np.maximum(60 - 3 * t, 2.0), "alpha": 0.05 + 0.01 * np.sin(t),
        "beta": 0.03 * np.sin(0.5 * t), "phi": 0.02 * np.cos(t), "de": -0.05 + 0.0 * t, "da": 0.01 * np.sin(t),
        "dr": 0.02 * np.cos(0.3 * t), "Cm": 0.01 * np.sin(t), "CN": 0.5 + 0.05 * np.sin(t),
        "airborne": t < 18.0,
    })


def table3():
    return pd.DataFrame({"coefficient": ["Cm", "Cm"], "model": ["FLM", "FFNN"], "r2_train": [0.99, 0.97],
                         "r2_val": [0.97, 0.93], "iterations": [1, 500], "seconds": [0.2, 8.0]})


def table4():
    return pd.DataFrame({"derivative": ["Cma", "Cma"], "condition": ["alpha=0 deg"] * 2, "model": ["FLM", "FFNN"],
                         "estimate": [-1.1, -1.3], "lower": [-1.2, np.nan], "upper": [-1.0, np.nan],
                         "truth": [-1.0, -1.0]})


def test_flight_summary_rows():
    summary = flight_summary(processed(), {"scenario": "crosswind"})
    assert list(summary.columns) == ["quantity", "value", "unit"]
    values = dict(zip(summary["quantity"], summary["value"]))
    assert values["scenario (simulated)"] == "crosswind"
    assert values["touchdown"] == "18.00" and values["phase"] == "landing"
    assert values["duration"] == "19.75"
    assert values["height of the CG above ground, first / last"] == f"{60 / 0.3048:.0f} / {2 / 0.3048:.0f}"  # ft
    # the record's touchdown, where given, is the one shown
    assert dict(zip(*flight_summary(processed(), {"touchdown_time": 17.9}).iloc[:, :2].T.values))["touchdown"] == "17.90"
    with pytest.raises(ValueError, match=r"lacks the column\(s\) \['beta'\]"):
        flight_summary(processed().drop(columns="beta"))


def test_write_report_tables_figures_and_rebuild(tmp_path):
    png = figures.flight_overview(processed(), tmp_path / "fig01_flight.png")
    assert png.is_file() and png.stat().st_size > 10_000
    extra = figures.coefficient_histories(processed(), {"FLM": {"Cm": processed()["Cm"] * 1.01}},
                                          tmp_path / "figs" / "coefficients.png", coefficients=("Cm", "CN"))
    wind = pd.DataFrame({"t": [0.0, 1.0], "W_x": [5.0, 4.0]})
    verdicts = table4().assign(identifiable=[True, False], reason=["identified", "models disagree"])
    path = write_report(tmp_path, flight=flight_summary(processed()), table2=wind, table3=table3(), table4=table4(),
                        figures={png: "The flight."}, extra_tables={"identifiability": verdicts})
    assert path == tmp_path / "report.md"
    assert tuple(pd.read_csv(tmp_path / "table3_models.csv").columns) == TABLE3_COLUMNS
    assert tuple(pd.read_csv(tmp_path / "table4_derivatives.csv").columns) == TABLE4_COLUMNS
    assert pd.read_csv(tmp_path / "table2_wind.csv")["W_x"].tolist() == [5.0, 4.0]
    text = path.read_text()
    headings = [line for line in text.splitlines() if line.startswith("## ")]
    assert headings[0] == "## Findings"  # the findings come first
    for heading in ("## The flight", "## Table 2", "## Table 3", "## Table 4", "## Identifiability", "## Figures"):
        assert any(h.startswith(heading) for h in headings), heading
    assert "1 of 2 models reach R^2 >= 0.95" in text and "Cm FFNN (0.93)" in text
    assert "| samples | 80 |  |" in text  # empty unit stays empty
    assert "![Figure 1. The flight.](fig01_flight.png)" in text
    assert "(figs/coefficients.png)" in text  # found although not listed
    # truth beside the estimates, the signed error %, the verdict, and the 30 % miss flagged
    assert ("| Cma | alpha=0 deg | 1/rad | -1 | -1.1 | [-1.2, -1] | -10 | yes | -1.3 | n/a | -30 | models disagree "
            "| FFNN -30 % off the truth |") in text
    assert "**Cma** [1/rad]: FLM -1.1 [-1.2, -1] at alpha=0 deg (truth -1)" in text  # identified, in the findings
    assert "1 of 2 set-point estimates" in text and "1 models disagree" in text
    # no facts say how the set points were chosen: the table's own angles, nothing more
    assert "paper's Table 4: alpha at 0 deg for the longitudinal derivatives, controls at" in text
    html = (tmp_path / "report.html").read_text()
    assert '<img src="data:image/png;base64,' in html and '<img src="fig01' not in html  # self-contained
    assert "<th>R^2 held-out blocks</th>" in html and "r2_val" not in html
    assert extra.is_file()
    # rebuilding from the folder alone gives the same report
    (tmp_path / "report.md").unlink()
    rebuild_report(tmp_path)
    assert (tmp_path / "report.md").read_text() == text


def test_write_report_in_a_run_folder_named_relative_to_the_current_directory(tmp_path, monkeypatch):
    """``runs/x`` as the run folder (as ``make run`` gives it): figures written there are listed
    by their names inside it, and the report rebuilds from the folder."""
    monkeypatch.chdir(tmp_path)
    run_dir = Path("runs") / "x"
    run_dir.mkdir(parents=True)
    png = figures.flight_overview(processed(), run_dir / "fig01_flight.png")
    assert not png.is_absolute()
    path = write_report(run_dir, flight=flight_summary(processed()), table3=table3(), figures={png: "The flight."})
    assert "![Figure 1. The flight.](fig01_flight.png)" in path.read_text()
    assert pd.read_csv(run_dir / "report_figures.csv")["file"].tolist() == ["fig01_flight.png"]
    rebuild_report(run_dir)


def report_command(argv):
    # the subcommand on its own parser, so that other subcommands' modules do not matter here
    parser = argparse.ArgumentParser()
    report_cli.add_parser(parser.add_subparsers(dest="command"))
    return report_cli.run(parser.parse_args(argv))


def test_report_command(tmp_path, capsys):
    write_report(tmp_path, table3=table3())
    (tmp_path / "report.md").unlink()
    assert report_command(["report", str(tmp_path), "--r2-target", "0.9"]) == 0
    assert "All 2 models reach R^2 >= 0.9 " in (tmp_path / "report.md").read_text()
    assert "report written" in capsys.readouterr().out
    assert report_command(["report", str(tmp_path / "missing")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert "report" in COMMANDS  # registered for python -m neurofuzzy


def test_write_report_rejects_bad_input(tmp_path):
    with pytest.raises(ValueError, match="table3 must have the columns"):
        write_report(tmp_path, table3=table3().rename(columns={"r2_val": "r2"}))
    with pytest.raises(ValueError, match="table4 must have the columns"):
        write_report(tmp_path, table4=table4()[list(reversed(TABLE4_COLUMNS))])
    outside = tmp_path.parent / "elsewhere.png"
    with pytest.raises(ValueError, match="is not inside the run folder"):
        write_report(tmp_path, figures=[outside])
    with pytest.raises(ValueError, match="does not exist"):
        write_report(tmp_path / "nope")


def test_figures_write_pngs(tmp_path):
    t = np.linspace(0, 20, 81)
    histories = pd.DataFrame({"t": t, "Cma": -1 + 0.1 * np.sin(t), "Cma_lower": -1.2 + 0.1 * np.sin(t),
                              "Cma_upper": -0.8 + 0.1 * np.sin(t), "Cnr": -0.2 + 0 * t})
    assert figures.derivative_histories({"FLM": histories, "FFNN": histories}, ["Cma", "Cnr"], tmp_path / "d.png",
                                        truth=pd.DataFrame({"t": [5.0], "Cma": [-1.0]}), touchdown=18.0).is_file()
    assert figures.derivative_label("Cmq_osc") == "Cmq + Cmadot [per q cbar/2V]"
    ge = pd.DataFrame({"case": ["static"] * 3 + ["dynamic"] * 3, "h_b": [0.1, 0.5, 1.0] * 2,
                       "CN": [0.6, 0.5, 0.45, 0.62, 0.52, 0.46]})
    assert figures.ground_effect_curves(ge, ["CN"], tmp_path / "g.png").is_file()
    model = Analytic(["beta", "beta_dot"], lambda c: 0.1 * c["beta"] + 0.2 * c["beta_dot"])
    loops = sideslip_loops({"Cn": model}, {"V": 70.0}, b=34.0, config=HysteresisConfig(coefficients=("Cn",)))
    assert figures.hysteresis_loops(loops, tmp_path / "h.png").is_file()
    with pytest.raises(ValueError, match=r"lacks the column\(s\) \['Cnb'\]"):
        figures.derivative_histories({"FLM": histories}, ["Cnb"], tmp_path / "x.png")
    with pytest.raises(ValueError, match="no loops"):
        figures.hysteresis_loops([], tmp_path / "x.png")


@pytest.mark.slow
def test_analysis_report_end_to_end_on_analytic_models(tmp_path):
    import torch

    from neurofuzzy.analysis.ensemble import ModelEnsemble
    from neurofuzzy.analysis.report import analysis_report

    class Plane:
        b, cbar = 34.3, 3.41

    flight = processed(120)
    flight["h_b"] = flight["h"] / Plane.b
    flight["hdot"] = -3.0
    for name in ("q", "p", "r", "alpha_dot", "beta_dot"):
        flight[name] = 0.01 * np.sin(flight["t"])
    lon = ["alpha", "q", "de", "h_b", "hdot", "beta"]
    lat = ["beta", "p", "r", "dr", "da", "beta_dot", "h_b"]

    def lon_model(scale):
        return Analytic(lon, lambda c: scale * (0.2 + 5 * c["alpha"] - c["de"] + 0.3 * torch.exp(-c["h_b"])
                                                * c["alpha"] + 0.01 * c["hdot"] + c["beta"] ** 2 + 2 * c["q"]))

    def lat_model(scale):
        return Analytic(lat, lambda c: scale * (-0.8 * c["beta"] - 0.1 * c["dr"] + 0.05 * c["r"] - 0.3 * c["p"]
                                                + 0.2 * c["beta_dot"] + 0.01 * c["da"]))

    flm = {c: ModelEnsemble([lon_model(0.95), lon_model(1.05)], central=lon_model(1.0)) for c in ("CN", "Cm")}
    flm |= {c: lat_model(1.0) for c in ("Cy", "Cl", "Cn")}
    ffnn = {c: lon_model(1.02) for c in ("CN", "Cm")} | {c: lat_model(0.98) for c in ("Cy", "Cl", "Cn")}
    flight["Cy"] = 0.0
    flight["Cl"] = 0.0
    flight["Cn"] = 0.0
    def wind_tunnel(conditions):
        # a stand-in truth: Cmde = -1 everywhere, CNa depends on the set-point alpha
        return pd.DataFrame({"Cmde": -1.0, "CNa": 5.0 + conditions["alpha"].to_numpy()})

    path = analysis_report(tmp_path, flight, {"FLM": flm, "FFNN": ffnn}, aircraft=Plane(), table3=table3(),
                           meta={"scenario": "synthetic"}, true_derivatives=wind_tunnel)
    for name in ("fig01_flight.png", "fig05_coefficients.png", "fig06_longitudinal_derivatives.png",
                 "fig07_lateral_derivatives.png", "fig07b_oscillatory_derivatives.png",
                 "fig08_ground_effect_CN.png", "fig09_ground_effect_Cm.png",
                 "fig10_ground_effect_Cmde.png", "fig11_hysteresis.png", "table4_derivatives.csv",
                 "report_table_identifiability.csv", "report_table_hysteresis.csv", "data_derivatives_path.csv",
                 "data_ground_effect.csv", "report.html"):
        assert (tmp_path / name).is_file(), name
    table4 = pd.read_csv(tmp_path / "table4_derivatives.csv")
    cmde = table4[(table4.derivative == "Cmde") & (table4.model == "FLM")]
    np.testing.assert_allclose(cmde["estimate"], -1.0, rtol=1e-9)
    assert (cmde["lower"] < -1.0).all() and (cmde["upper"] > -1.0).all()
    assert table4[table4.model == "FFNN"]["lower"].isna().all()
    np.testing.assert_allclose(cmde["truth"], -1.0)
    cna = table4[(table4.derivative == "CNa") & (table4.model == "FLM")]
    # the truth at the very set points the models are evaluated at: the flown alpha (10/50/90 %
    # quantiles of the airborne rows, to 0.1 deg)
    alphas = np.round(np.quantile(np.degrees(flight.loc[flight["airborne"], "alpha"]), (0.1, 0.5, 0.9)), 1)
    assert list(cna["condition"]) == [f"alpha={a:g} deg" for a in alphas]
    np.testing.assert_allclose(cna["truth"], 5.0 + alphas * DEG)
    assert table4[table4.derivative == "Cnb"]["truth"].isna().all()
    text = path.read_text()
    assert "Data files" in text and "data_ground_effect.csv" in text
    assert text.count("![Figure") == 9


def test_analysis_config_from_plain_data():
    from neurofuzzy.analysis.report import AnalysisConfig

    config = AnalysisConfig.from_dict({"path_model": "FFNN", "lateral_path": ["CYb", "Cnb"],
                                       "ground_effect": {"alpha_deg": 4.0, "oscillation": {"k1": 0.1}},
                                       "hysteresis": {"k2": [0.1]}})
    assert config.path_model == "FFNN" and config.lateral_path == ("CYb", "Cnb")
    assert config.ground_effect.alpha_deg == 4.0 and config.ground_effect.oscillation.k1 == 0.1
    assert config.hysteresis.k2 == (0.1,)
    with pytest.raises(ValueError, match=r"^analysis\.ground_effect\.oscillation\.k3: unknown key"):
        AnalysisConfig.from_dict({"ground_effect": {"oscillation": {"k3": 1}}})
    with pytest.raises(ValueError, match="analysis.hysteresis: HysteresisConfig: k2 must be positive"):
        AnalysisConfig.from_dict({"hysteresis": {"k2": [-1.0]}})


def test_windshear_figure(tmp_path):
    t = np.linspace(0, 60, 241)
    state = pd.DataFrame({"t": t, "W_x": 10 - 0.1 * t, "W_y": 5 + 0 * t, "W_z": 0.5 * np.sin(t / 10)})
    hazard = pd.DataFrame({"t": t, "F": 0.05 + 0.1 * np.sin(t / 5), "F_bar": 0.05 + 0.02 * np.sin(t / 10)})
    png = figures.windshear_history(state, hazard, tmp_path / "fig12_windshear.png", truth=state, truth_hazard=hazard,
                                    threshold=0.13, touchdown=50.0)
    assert png.is_file()
    with pytest.raises(ValueError, match=r"lacks the column\(s\) \['W_y'\]"):
        figures.windshear_history(state.drop(columns="W_y"), hazard, tmp_path / "x.png")


def test_the_paper_comparison_claims_an_adverse_sign_only_where_its_band_excludes_zero():
    """Cnr crossing zero inside its band is 'not resolved'; Cnr whose band lies above zero is the
    paper's unstable yaw damping; Cnb positive throughout is 'not seen'."""
    from neurofuzzy.analysis.report import _paper_items

    t = np.linspace(0.0, 30.0, 31)
    cnr = np.where(t > 25.0, 0.1, -0.3)
    path = pd.DataFrame({"t": t, "Cnb": 0.15, "Cnb_lower": 0.1, "Cnb_upper": 0.2,
                         "Cnr": cnr, "Cnr_lower": cnr - 0.2, "Cnr_upper": cnr + 0.2})
    facts = {"path_model": "FLM", "touchdown_s": "30.0"}
    directional, damping = _paper_items(facts, path, None, None)
    assert "not seen" in directional
    assert "not resolved, no finding" in damping and "unstable yaw damping as in the paper" not in damping
    path["Cnr_lower"] = cnr - 0.05
    damping = _paper_items(facts, path, None, None)[1]
    assert "unstable yaw damping as in the paper (band wholly positive in 5 rows)" in damping


def test_the_paper_comparison_says_when_its_derivative_is_identified_at_no_set_point():
    """A sign read off a derivative the verdict calls identified nowhere is the model's reading,
    not a finding; one identified somewhere is stated plainly."""
    from neurofuzzy.analysis.report import _paper_items

    t = np.linspace(0.0, 30.0, 31)
    path = pd.DataFrame({"t": t, "Cnb": 0.15, "Cnb_lower": 0.1, "Cnb_upper": 0.2})
    facts = {"path_model": "FLM", "touchdown_s": "30.0"}
    verdicts = {("Cnb", "beta=0 deg", "FLM"): "input not excited", ("Cnb", "beta=-5 deg", "FLM"): "extrapolated",
                ("Cnb", "beta=0 deg", "FFNN"): "yes"}
    (directional,) = _paper_items(facts, path, None, None, verdicts)
    assert "not seen (but Cnb is identified at no set point of Table 4: input not excited, extrapolated" in directional
    verdicts[("Cnb", "beta=0 deg", "FLM")] = "yes"
    (directional,) = _paper_items(facts, path, None, None, verdicts)
    assert "not seen." in directional and "identified at no set point" not in directional


def test_the_hysteresis_table_says_which_loops_the_record_cannot_hold():
    # with no sideslip vane the filter reads beta from the Cy side-force relation: the Cy loop's
    # phase is the filter's blend (a loop on an aircraft without one), the Cn loop's is not flagged
    from neurofuzzy.analysis.hysteresis import loop_table
    from neurofuzzy.analysis.report import _hysteresis_display, _loop_provenance

    names = ["beta", "beta_dot"]
    models = {c: Analytic(names, lambda x, s=s: s * x["beta"] + 0.1 * x["beta_dot"]) for c, s in (("Cy", -0.8), ("Cn", 0.2))}
    loops = loop_table(sideslip_loops(models, {"V": 70.0}, b=34.0, config=HysteresisConfig(coefficients=("Cy", "Cn"))))
    flagged = _loop_provenance(loops, {"beta": "Cy"})
    assert "damping_from_record" not in loops.columns  # a copy
    by = dict(zip(flagged["coefficient"], flagged["damping_from_record"]))
    assert by["Cy"].startswith("no: beta was read from the Cy side-force relation") and by["Cn"] == "yes"
    shown, note = _hysteresis_display(flagged)
    assert "damping held by the record" in shown.columns
    assert "The damping and direction of the Cy loops are not findings" in note
    shown, note = _hysteresis_display(_loop_provenance(loops, {}))
    assert set(shown["damping held by the record"]) == {"yes"} and "not findings" not in note


@pytest.mark.parametrize("grid, says", [
    ("flown", "alpha at 2.4/5.6 deg for the longitudinal derivatives, beta at -1 deg for the lateral derivatives "
              "(the 0.1/0.9 quantiles of the rows the models were trained on: the flown conditions)"),
    ("paper", "alpha at 2.4/5.6 deg for the longitudinal derivatives, beta at -1 deg for the lateral derivatives "
              "(the paper's fixed angles, flown or not)"),
])
def test_the_report_says_where_the_set_points_lie(tmp_path, grid, says):
    t4 = pd.DataFrame({"derivative": ["CNa", "CNa", "CYb"],
                       "condition": ["alpha=2.4 deg", "alpha=5.6 deg", "beta=-1 deg"],
                       "model": ["FLM"] * 3, "estimate": [4.5, 4.4, -1.0], "lower": np.nan, "upper": np.nan,
                       "truth": np.nan})
    path = write_report(tmp_path, table4=t4, facts={"set_point_grid": grid, "set_point_quantiles": "0.1/0.9"})
    assert says in path.read_text()


def test_the_findings_write_one_estimate_at_several_set_points_once(tmp_path):
    """A model linear in beta gives the same CYb at every beta set point: written once with the
    conditions together; an estimate that differs stays apart."""
    t4 = pd.DataFrame({"derivative": ["CYb"] * 4,
                       "condition": ["beta=-0.4 deg", "beta=0 deg", "beta=0.4 deg", "beta=0 deg"],
                       "model": ["FLM", "FLM", "FLM", "FFNN"], "estimate": [-1.08, -1.08, -1.08, -1.06],
                       "lower": [-1.15] * 4, "upper": [-1.07] * 4, "truth": [-1.19] * 4})
    verdicts = t4[["derivative", "condition", "model"]].assign(identifiable=True, reason="identified")
    text = write_report(tmp_path, table4=t4, extra_tables={"identifiability": verdicts}).read_text()
    assert ("**CYb** [1/rad]: FLM -1.08 [-1.15, -1.07] at beta=-0.4/0/0.4 deg (truth -1.19); "
            "FFNN -1.06 [-1.15, -1.07] at beta=0 deg (truth -1.19)") in text
