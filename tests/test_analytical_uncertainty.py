"""Soil uncertainty: ranges files, sampling, bands, and the command line's --uncertainty."""

import json
import math

import numpy as np
import pytest

from discforce.analytical import Options, predict_many
from discforce.analytical.presets import soil_preset
from discforce.analytical.uncertainty import load_ranges, predict_bands
from discforce.cli import main
from discforce.errors import ConfigError


def write(tmp_path, text):
    f = tmp_path / "r.toml"
    f.write_text(text)
    return f


def test_samples_follow_their_marginals_and_repeat_for_the_seed(tmp_path):
    f = write(tmp_path, 'samples = 200\nseed = 3\n[ranges]\ncohesion = { low = "6 kPa", high = "12 kPa" }\n'
                        'phi = { low = "31 deg", mode = "35 deg", high = "39 deg" }\n'
                        'bulk_density = { mean = "1860 kg/m^3", sd = "40 kg/m^3" }\n')
    r = load_ranges(f)
    soils = r.sample()
    c = np.array([s.cohesion for s in soils])
    phi = np.degrees([s.phi for s in soils])
    rho = np.array([s.bulk_density for s in soils])
    # a Latin hypercube puts one sample in each of 200 strata: the sample's range nearly fills the
    # interval (within one stratum, 1/200 of it) and its mean is the interval's middle to 1 %
    assert 6000 <= c.min() < 6000 + 6000 / 200 + 1e-9 and 12000 - 6000 / 200 - 1e-9 < c.max() <= 12000
    assert c.mean() == pytest.approx(9000, rel=0.01)
    assert 31 <= phi.min() and phi.max() <= 39 and np.median(phi) == pytest.approx(35, abs=0.3)
    assert np.all(np.abs(rho - 1860) <= 120 + 1e-9) and rho.std() == pytest.approx(40, rel=0.1)
    # fixed fields keep the base soil's values
    base = soil_preset("sandy-loam-ttt")
    assert all(s.adhesion == base.adhesion and s.delta == base.delta for s in soils)
    again = [s.cohesion for s in load_ranges(f).sample()]
    assert again == list(c)


@pytest.mark.parametrize("text,key", [
    ('[ranges]\ncohesoin = { low = 1, high = 2 }\n', "cohesoin"),
    ('[ranges]\ncohesion = { low = "12 kPa", high = "6 kPa" }\n', "cohesion"),
    ('[ranges]\ncohesion = { low = "6 kPa" }\n', "cohesion"),
    ('[ranges]\nphi = { low = "30 deg", high = "60 deg" }\n', "phi"),
    ('[ranges]\ndelta = { low = "20 deg", high = "40 deg" }\n', "delta"),
    ('samples = 1\n[ranges]\ncohesion = { low = 1, high = 2 }\n', "samples"),
    ('sample = 10\n[ranges]\ncohesion = { low = 1, high = 2 }\n', "sample"),
])
def test_bad_ranges_name_the_key(tmp_path, text, key):
    with pytest.raises(ConfigError, match=key):
        load_ranges(write(tmp_path, text))


def test_bands_bracket_the_median_and_match_single_soil_runs(tmp_path):
    f = write(tmp_path, 'samples = 16\n[ranges]\ncohesion = { low = "6 kPa", high = "12 kPa" }\n')
    r = load_ranges(f)
    b = predict_bands(r, [26.0, 45.0], 0.0, rpm=20.0)
    assert b["samples"] == 16
    for k in ("draught_N", "vertical_N", "side_N"):
        assert np.all(b[k][0] <= b[k][1]) and np.all(b[k][1] <= b[k][2])
    # the quantiles are those of the 16 one-soil predictions
    each = np.array([predict_many([26.0, 45.0], 0.0, rpm=20.0, soil=s).draught_N for s in r.sample()])
    assert b["draught_N"] == pytest.approx(np.percentile(each, [5, 50, 95], axis=0), rel=1e-9)
    # cohesion only adds resistance: the draught band is wide and ordered with c
    assert b["draught_N"][2, 0] > 1.2 * b["draught_N"][0, 0]


def test_predict_and_paper_take_uncertainty(tmp_path, capsys):
    f = write(tmp_path, 'samples = 8\n[ranges]\ncohesion = { low = "6 kPa", high = "12 kPa" }\n')
    assert main(["predict", "--sweep", "45", "--tilt", "20", "--mode", "full", "--uncertainty", str(f), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    u = d["uncertainty"]
    assert u["samples"] == 8 and u["draught_N"]["p5"] <= u["draught_N"]["median"] <= u["draught_N"]["p95"]
    assert set(d["terms"]) == {"face", "edge", "back_face", "land"}
    out = tmp_path / "paper"
    assert main(["paper", "--out", str(out), "--mode", "full", "--uncertainty", str(f)]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["bands"]["samples"] == 8 and len(s["bands"]["settings"]) == 8
    assert (out / "forces_vs_sweep.png").stat().st_size > 0
    assert s["options"]["mode"] == "full"
    verdicts = {e["effect"]: e["verdict"] for e in s["stated_effects"] + s["rpm_trend"]}
    assert verdicts["tilt 0->20 deg lowers side at sweep 90 deg"] == "not comparable"


def test_bad_uncertainty_file_is_one_line_exit_2(tmp_path, capsys):
    f = write(tmp_path, '[ranges]\nphi = { low = "30 deg", high = "60 deg" }\n')
    assert main(["predict", "--uncertainty", str(f)]) == 2
    err = [l for l in capsys.readouterr().err.splitlines() if l.strip()]
    assert len(err) == 1 and err[0].startswith("error: ") and "phi" in err[0]
