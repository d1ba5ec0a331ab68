"""The report files, the facts table, the D497 baseline and the command line."""

import importlib.util
import json
import math
from pathlib import Path

import pytest

from discforce.analytical.inputs import Soil
from discforce.validate.asabe import d497_draught
from discforce.validate.facts import check_facts, model_table
from discforce.validate.predictions import analytical_predictions
from discforce.validate.report import _facts_table, write_report
from discforce.validate.synthetic import synthetic_measured

_spec = importlib.util.spec_from_file_location("_validate_fit", Path(__file__).with_name("test_validate_fit.py"))
_fit_tests = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_fit_tests)
standin = _fit_tests.standin  # the stand-in force model

KEYS = {"r2", "rmse_N", "bias_N", "n"}


def test_d497_baseline_is_the_recalled_no_till_drill_row():
    b = d497_draught(2.0 / 3.6)
    assert b.implement_id == "no-till-grain-drill-coulter" and b.texture == "coarse"
    assert b.D_N == pytest.approx(0.79 * 720.0)
    assert (b.low_N, b.high_N) == (pytest.approx(0.65 * b.D_N), pytest.approx(1.35 * b.D_N))
    assert "unverified against the standard" in b.status and "D497.7" in b.source


def test_facts_compare_computed_with_stated():
    # a cohesive soil: the stand-in's draught at sweep 6 deg is then well above the noise floor
    soil = Soil(cohesion=5000.0, adhesion=2000.0)
    table = model_table(standin, soil=soil)
    facts = check_facts({"standin": table}, {"standin": model_table(standin, soil=soil, predict_rotation=True)})
    by_id = {f.id: f for f in facts}
    tilt = by_id["tilt-draught-6"]
    assert tilt.stated == 19.0
    f0, f20 = table[(6.0, 0.0)]["draught_N"], table[(6.0, 20.0)]["draught_N"]
    assert min(abs(f0), abs(f20)) > 5.0
    assert tilt.computed["standin"] == pytest.approx(100 * (f0 - f20) / f0)
    assert by_id["trend-side-max_at"].verdict["standin"] in ("holds", "does not hold")
    assert by_id["rpm-6-0"].stated == 24.22 and by_id["rpm-6-0"].computed["standin"] == pytest.approx(
        20.0 * math.cos(math.radians(6.0)))
    t1 = [f for f in facts if f.id.startswith("table1")]
    assert len(t1) == 8 and all(not f.computed and "stated only" in f.note for f in t1)


def test_a_tilt_effect_of_round_off_is_no_number():
    """The paper mode's side force at sweep 90 deg is zero by symmetry (round-off, about 1e-13 N, at
    both tilts): its "reduction" is a ratio of round-off and must appear nowhere as a number, neither
    in the fact's value nor in the report; a force above the noise floor keeps its percentage."""
    from discforce.analytical import predict
    from discforce.analytical.presets import soil_preset
    from discforce.config.constants import FORCE_NOISE_FLOOR_N

    table = model_table(predict, soil=soil_preset("sandy-loam-ttt"))
    assert abs(table[(90.0, 0.0)]["side_N"]) < 1e-9 and abs(table[(90.0, 20.0)]["side_N"]) < 1e-9
    by_id = {f.id: f for f in check_facts({"analytical": table})}
    side90 = by_id["tilt-side-90"]
    assert math.isnan(side90.computed["analytical"])
    assert side90.verdict["analytical"].startswith("not comparable") and "noise floor" in side90.verdict["analytical"]
    assert side90.to_dict()["computed"]["analytical"] is None  # JSON null, not a number
    # the other effects are of forces of hundreds of newtons: computed as before
    d6 = by_id["tilt-draught-6"]
    f0, f20 = table[(6.0, 0.0)]["draught_N"], table[(6.0, 20.0)]["draught_N"]
    assert min(abs(f0), abs(f20)) > FORCE_NOISE_FLOOR_N
    assert d6.computed["analytical"] == pytest.approx(100 * (f0 - f20) / f0, rel=1e-12)
    html_text = _facts_table(list(by_id.values()), ["analytical"])  # the report's table of facts
    row = html_text.split("side force at 90 deg sweep by", 1)[1].split("</tr>", 1)[0]
    cells = [c.split("</td>")[0] for c in row.split("<td>")[1:]]
    assert cells[1] == "–" and cells[2].startswith("not comparable"), cells


def test_report_files_and_metrics_keys(tmp_path):
    soil = Soil(cohesion=5000.0, adhesion=2000.0)
    data = synthetic_measured(standin, soil, seed=3, model_name="stand-in")
    pred = analytical_predictions(data, standin, soil, curve_points=5, name="analytical", label="stand-in model")
    facts = check_facts({"analytical": pred.paper})
    res = write_report(tmp_path / "out", data, [pred], facts, d497_draught(0.556))
    assert res.html.is_file() and res.metrics_json.is_file()
    assert {"parity.png", "sweep_tilt0.png", "sweep_tilt20.png"} <= set(res.figures)
    metrics = json.loads(res.metrics_json.read_text())
    assert set(metrics) == {"analytical", "asabe_d497"}
    for comp in ("draught", "vertical", "side", "pooled"):
        assert KEYS <= set(metrics["analytical"][comp])
    assert metrics["analytical"]["pooled"]["n"] == 24
    assert set(metrics["asabe_d497"]) == {"draught", "pooled"}
    text = res.html.read_text()
    assert "data:image/png;base64," in text and "SYNTHETIC DATA" in text and "ASABE D497" in text
    assert "Table 1" in text and "unverified against the standard" in text


def test_report_without_measurements_says_so(tmp_path):
    pred = analytical_predictions(None, standin, Soil(), name="analytical")
    res = write_report(tmp_path, None, [pred], check_facts({"analytical": pred.paper}), d497_draught(0.556))
    assert "not available as numbers" in res.html.read_text()
    assert json.loads(res.metrics_json.read_text())["analytical"]["pooled"]["n"] == 0


@pytest.fixture
def cli_main(monkeypatch):
    """discforce.cli.main, which maps ConfigError to exit code 2 (only this module's commands if the
    analytical commands are not installed)."""
    import discforce.cli as cli

    if importlib.util.find_spec("discforce.cli.analytical") is None:
        monkeypatch.setattr(cli, "_register", lambda: __import__("discforce.cli.validate"))
    return cli.main


def test_cli_bad_csv_exits_2_with_one_line(tmp_path, cli_main, capsys):
    bad = tmp_path / "measured.csv"
    bad.write_text("sweep_deg,tilt_deg,depth_m,speed_m_s,draught_N\n6,0,-0.067,0.556,300\n")
    assert cli_main(["validate", "--measured", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [err[0]] and "measured.csv row 2, column depth_m" in err[0]
    assert cli_main(["fit-soil", "--measured", str(bad)]) == 2
    assert cli_main(["fit-soil", "--measured", str(tmp_path / "missing.csv")]) == 2


def test_cli_dem_without_runs_is_skipped_with_a_hint(tmp_path, cli_main, capsys, monkeypatch):
    import discforce.validate.predictions as vp

    monkeypatch.setattr(vp, "get_predict", lambda: standin)
    out = tmp_path / "o"
    assert cli_main(["validate", "--models", "analytical,dem", "--out", str(out), "--curve-points", "0"]) == 0
    err = capsys.readouterr().err
    assert "DEM predictions need DEM run folders" in err and "discforce dem run CONFIG --out DIR" in err
    assert "not available as numbers" in err
    assert (out / "report.html").is_file() and (out / "metrics.json").is_file()


def test_cli_dem_run_folders_are_matched(tmp_path, cli_main, capsys, monkeypatch):
    import discforce.validate.predictions as vp

    monkeypatch.setattr(vp, "get_predict", lambda: standin)
    csv = tmp_path / "m.csv"
    csv.write_text("# SYNTHETIC test table\nsweep_deg,tilt_deg,depth_m,speed_m_s,draught_N,vertical_N,side_N\n"
                   "26,0,0.067,0.5556,300,-100,250\n45,20,0.067,0.5556,350,-50,200\n")
    runs = tmp_path / "runs"
    for i, (b, t) in enumerate(((26, 0), (45, 20))):
        d = runs / f"r{i}"
        d.mkdir(parents=True)
        write_fake_summary(d, sweep_deg=b, tilt_deg=t, draught_N=310.0 + i, vertical_N=-90.0, side_N=240.0)
    out = tmp_path / "o"
    assert cli_main(["validate", "--measured", str(csv), "--dem-runs", str(runs), "--out", str(out),
                     "--curve-points", "0", "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    dem = printed["metrics"]["dem"]
    assert dem["pooled"]["n"] == 6 and dem["draught"]["bias_N"] == pytest.approx((10.0 - 39.0) / 2)


def write_fake_summary(folder, *, sweep_deg, tilt_deg, depth_m=0.067, speed_m_s=2 / 3.6, diameter_m=0.46,
                       draught_N=300.0, vertical_N=-90.0, side_N=240.0):
    """A summary.json of the shape a disc run writes (the typed summary), with the given setting."""
    from discforce.dem.summary import DiscRunSummary, RunSetting, write_summary

    folder.mkdir(parents=True, exist_ok=True)
    setting = RunSetting(sweep_deg=sweep_deg, tilt_deg=tilt_deg, depth_m=depth_m, speed_m_s=speed_m_s,
                         rotation="prescribed", rpm_prescribed=20.0, diameter_m=diameter_m)
    s = DiscRunSummary(draught_N=draught_N, draught_sd_N=1.0, vertical_N=vertical_N, vertical_sd_N=1.0, side_N=side_N,
                       side_sd_N=1.0, torque_Nm=0.0, torque_sd_Nm=0.0, rpm=20.0, rpm_sd=0.0, window_s=[0.0, 1.0],
                       window_x_m=[0.0, 0.5], window_samples=10, steady=True, window_source="test", windows_s={},
                       particles=1, bulk_density=1860.0, setting=setting, bed={}, furrow={}, throw={},
                       time_step_s=1e-5, steps=1, duration_s=1.0)
    write_summary(s, folder / "summary.json")


def test_paper_report_skips_dem_runs_of_another_disc_or_depth(tmp_path, cli_main, capsys):
    """A run of a 160 mm disc at 30 mm depth must not stand for the paper's 460 mm disc at 67 mm; the
    console says which run was skipped and why (it was plotted as the paper's before)."""
    runs = tmp_path / "runs"
    write_fake_summary(runs / "small", sweep_deg=45, tilt_deg=0, depth_m=0.030, diameter_m=0.160)
    write_fake_summary(runs / "paper", sweep_deg=26, tilt_deg=0, draught_N=777.0)
    from discforce.validate.predictions import dem_predictions

    p = dem_predictions(None, [runs])
    assert list(p.paper) == [(26.0, 0.0)] and p.paper[(26.0, 0.0)]["draught_N"] == 777.0
    assert any("small" in n and "depth 30 mm, not 67 mm" in n for n in p.notes)
    assert cli_main(["paper", "--out", str(tmp_path / "o"), "--dem-runs", str(runs)]) == 0
    err = capsys.readouterr().err
    assert "small" in err and "left out of the paper's settings" in err


def test_measured_rows_match_dem_runs_on_every_setting(tmp_path):
    """A run at another speed or of another diameter matches no measured row, however close its angles."""
    from discforce.validate.measured import from_arrays
    from discforce.validate.predictions import dem_predictions
    import numpy as np

    runs = tmp_path / "runs"
    write_fake_summary(runs / "fast", sweep_deg=26, tilt_deg=0, speed_m_s=2.0)
    write_fake_summary(runs / "wide", sweep_deg=26, tilt_deg=0, diameter_m=0.6)
    m = from_arrays(sweep_deg=np.array([26.0]), tilt_deg=np.array([0.0]), depth_m=np.array([0.067]),
                    speed_m_s=np.array([2 / 3.6]), draught_N=np.array([300.0]))
    p = dem_predictions(m, [runs])
    assert np.isnan(p.forces["draught"][0])
    assert sum("matches no measured row" in n for n in p.notes) == 2


def write_fake_bed(run_folder, *, yield_strength, xi, mu_r, bulk_density=1850.0):
    """The run's bed record (bed/bed.json, as every disc run writes it) with the given contact parameters."""
    from discforce import dem

    cfg = dem.BedConfig.model_validate({"contact": {"soil": {"yield_strength": yield_strength},
                                                    "soil_soil": {"cohesion_energy_density": xi,
                                                                  "rolling_friction": mu_r}}})
    (run_folder / "bed").mkdir(parents=True, exist_ok=True)
    (run_folder / "bed" / "bed.json").write_text(json.dumps(
        {"format": 1, "config": cfg.model_dump(mode="json"), "layout": {},
         "report": {"bulk_density_kg_m3": bulk_density}}))


def test_paper_shows_each_soil_and_the_dem_runs_by_source(tmp_path, cli_main, capsys):
    """`paper --soil FILE --dem-runs A --dem-runs B`: a column per source at the eight settings, each
    named: the preset's column is the preset's model table whatever the file says, the file's column
    follows the file's cohesion, each DEM column holds its runs' forces and its bed's Y, xi, mu_r."""
    from discforce.analytical import predict
    from discforce.analytical.presets import soil_preset
    from discforce.validate.facts import paper_settings

    soil_file = tmp_path / "bridged.toml"
    soil_file.write_text('preset = "sandy-loam-ttt"\n[values]\ncohesion = "2 kPa"\n')
    runs_a, runs_b = tmp_path / "runs-a", tmp_path / "runs-b"
    write_fake_summary(runs_a / "s45", sweep_deg=45, tilt_deg=0, draught_N=777.0, vertical_N=111.0, side_N=222.0)
    write_fake_bed(runs_a / "s45", yield_strength=1.16e6, xi=4000.0, mu_r=0.31)
    write_fake_summary(runs_a / "s6", sweep_deg=6, tilt_deg=20, draught_N=333.0)
    write_fake_bed(runs_a / "s6", yield_strength=1.16e6, xi=4000.0, mu_r=0.31)
    write_fake_summary(runs_b / "s26", sweep_deg=26, tilt_deg=0, draught_N=555.0)  # no bed record
    out = tmp_path / "o"
    assert cli_main(["paper", "--out", str(out), "--soil", str(soil_file), "--dem-runs", str(runs_a),
                     "--dem-runs", str(runs_b)]) == 0
    printed = capsys.readouterr().out
    doc = json.loads((out / "metrics.json").read_text())["by_source"]
    cols = {c["key"]: c for c in doc["columns"]}
    assert list(cols) == ["analytical", "analytical_soil", "dem", "dem_2"]
    pre, mine, a, b = cols["analytical"], cols["analytical_soil"], cols["dem"], cols["dem_2"]
    # the preset's column is the model on the preset, computed here on its own
    ref = {(s["sweep_deg"], s["tilt_deg"]): s for s in pre["settings"]}
    expect = model_table(predict, soil=soil_preset("sandy-loam-ttt"))
    for key in paper_settings():
        for f in ("draught_N", "vertical_N", "side_N"):
            assert ref[key][f] == pytest.approx(expect[key][f], rel=1e-12, abs=1e-9)  # same code, same inputs
    # less cohesion in the file: less draught at every setting (cohesion adds to the passive force)
    for p, m in zip(pre["settings"], mine["settings"]):
        assert m["draught_N"] < p["draught_N"] - 5.0, (p, m)  # 5 N: the report's noise floor
    assert pre["source"] == "preset sandy-loam-ttt" and pre["parameters"]["cohesion_Pa"] == pytest.approx(9000.0)
    assert mine["source"] == f"soil file {soil_file}" and mine["parameters"]["cohesion_Pa"] == pytest.approx(2000.0)
    assert "c = 2 kPa" in mine["heading"] and "c = 9 kPa" in pre["heading"]
    assert any(str(soil_file) in n and "c from" in n for n in mine["notes"])
    # DEM columns: their runs' forces where they have one, the run folder and the bed named
    at = {(s["sweep_deg"], s["tilt_deg"]): s for s in a["settings"]}
    assert at[(45.0, 0.0)]["draught_N"] == 777.0 and at[(45.0, 0.0)]["run"] == str(runs_a / "s45")
    assert at[(6.0, 20.0)]["draught_N"] == 333.0 and at[(26.0, 0.0)]["draught_N"] is None
    assert a["source"] == f"run folder {runs_a}"
    assert a["parameters"] == {"yield_strength_Pa": pytest.approx(1.16e6), "cohesion_energy_density_J_m3": 4000.0,
                               "rolling_friction": 0.31, "bulk_density_kg_m3": 1850.0}
    assert "xi = 4000 J/m^3" in a["heading"] and "mu_r = 0.31" in a["heading"]
    assert b["parameters"]["yield_strength_Pa"] is None and any("unknown" in n for n in b["notes"])
    html_text = (out / "report.html").read_text()
    assert "The paper's settings by source" in html_text and str(soil_file) in html_text
    assert "777 / 111 / 222" in html_text and str(runs_a / "s45") in html_text
    assert "by source" in printed and "analytical_soil" in printed


def test_dem_column_says_when_the_runs_beds_differ(tmp_path):
    from discforce.validate.sources import dem_column

    runs = tmp_path / "runs"
    for name, b, y in (("a", 6, 1e6), ("b", 26, 1e7)):
        write_fake_summary(runs / name, sweep_deg=b, tilt_deg=0)
        write_fake_bed(runs / name, yield_strength=y, xi=9000.0, mu_r=0.28)
    col = dem_column(runs)
    assert col.parameters["yield_strength_Pa"] is None and col.parameters["cohesion_energy_density_J_m3"] == 9000.0
    assert any("differ in Y" in n and "1e+06" in n and "1e+07" in n for n in col.notes)
    assert "Y = unknown" in col.heading
