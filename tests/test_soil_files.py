"""Soil files: every field given, or a preset named to start from; nothing unknown; errors name the file."""

import json

import pytest

from discforce.analytical.presets import load_soil, soil_preset
from discforce.cli import main
from discforce.errors import ConfigError


def _one_error(capsys) -> str:
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and err[0].startswith("error: "), err
    return err[0]


def test_an_empty_soil_file_is_refused_not_read_as_zeros(tmp_path, capsys):
    """It gave a draught of 32 N instead of 681 N, exit 0: every missing field silently took 0."""
    f = tmp_path / "empty.toml"
    f.write_text("")
    assert main(["predict", "--sweep", "26", "--soil", str(f)]) == 2
    line = _one_error(capsys)
    assert str(f) in line and "bulk_density" in line and "preset" in line


def test_a_partial_file_without_a_preset_names_the_first_missing_field(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('[values]\nbulk_density = "1800 kg/m^3"\ncohesion = "5 kPa"\n')
    with pytest.raises(ConfigError, match=r"adhesion.*required"):
        load_soil(str(f))


@pytest.mark.parametrize("text, key", [
    ('preset = "sandy-loam-ttt"\n[extra]\nx = 1\n', "extra"),
    ('[values]\ncohesion = "5 kPa"\n[valeus]\nphi = 30\n', "valeus"),
    ('preset = "sandy-loam-ttt"\ncohesoin = "5 kPa"\n', "cohesoin"),
    ('preset = "sandy-loam-ttt"\n[values]\ncohesoin = "5 kPa"\n', "cohesoin"),
])
def test_unknown_keys_and_tables_are_refused(tmp_path, text, key):
    """An unknown table used to be ignored although the README says unknown keys are rejected."""
    f = tmp_path / "s.toml"
    f.write_text(text)
    with pytest.raises(ConfigError, match=key) as e:
        load_soil(str(f))
    assert str(f) in str(e.value)


def test_a_preset_fills_the_rest_and_the_output_says_which(tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text('preset = "sandy-loam-ttt"\n[values]\ncohesion = "5 kPa"\n')
    soil, source = load_soil(str(f))
    base = soil_preset("sandy-loam-ttt")
    assert soil.cohesion == 5000.0 and soil.phi == base.phi and soil.bulk_density == base.bulk_density
    assert source["cohesion"] == str(f) and source["phi"] == "preset sandy-loam-ttt"
    assert main(["predict", "--sweep", "26", "--soil", str(f), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["soil_sources"]["adhesion"] == "preset sandy-loam-ttt" and out["soil_sources"]["cohesion"] == str(f)
    assert main(["predict", "--sweep", "26", "--soil", str(f)]) == 0
    assert "from preset sandy-loam-ttt" in capsys.readouterr().out


def test_a_complete_file_gives_the_same_forces_as_the_preset_it_copies(tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text('[values]\nbulk_density = "1860 kg/m^3"\ncohesion = "9 kPa"\nadhesion = "3.7 kPa"\nphi = "35 deg"\n'
                 'delta = "26.57 deg"\nsurcharge = "0 Pa"\n')
    assert main(["predict", "--sweep", "26", "--soil", str(f), "--json"]) == 0
    mine = json.loads(capsys.readouterr().out)["draught_N"]
    assert main(["predict", "--sweep", "26", "--json"]) == 0
    assert mine == json.loads(capsys.readouterr().out)["draught_N"]


def test_a_missing_soil_file_and_a_toml_syntax_error_name_the_file(tmp_path, capsys):
    assert main(["predict", "--soil", str(tmp_path / "nope.toml")]) == 2
    assert "no such file" in _one_error(capsys)
    f = tmp_path / "bad.toml"
    f.write_text("cohesion = = 3\n")
    assert main(["predict", "--soil", str(f)]) == 2
    line = _one_error(capsys)
    assert str(f) in line and "line 1" in line
