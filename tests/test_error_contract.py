"""One error contract for every command: a user mistake is one line ``error: ...`` with exit 2, never a
traceback; through the Python API it is a ConfigError (a ValueError) with the same text."""

from __future__ import annotations

import json
import re

import pytest

from discforce.cli import app, main
from discforce.errors import ConfigError


def one_error_line(capsys) -> str:
    captured = capsys.readouterr()
    err = [ln for ln in captured.err.splitlines() if ln.strip()]
    assert len(err) == 1 and err[0].startswith("error: "), err
    assert "Traceback" not in captured.err + captured.out
    return err[0]


def test_version(capsys):
    assert main(["--version"]) == 0
    assert re.match(r"discforce \d+\.\d+\.\d+ \(engine \d+\.\d+\.\d+\)", capsys.readouterr().out)


@pytest.mark.parametrize("argv, names", [
    (["predict", "--sweep"], "--sweep"),                        # an option without its value
    (["predict", "--swep", "26"], "--swep"),                    # an option that does not exist
    (["validate", "--noise", "abc"], "--noise"),                # a number that is none
    (["validate", "--seed", "1.5"], "--seed"),
    (["dem", "run"], "config"),                                 # a missing argument
    (["dem", "bed", "x.toml", "--threads", "two"], "--threads"),
    (["factors"], "--phi"),                                     # a missing required option
    (["nonsense"], "nonsense"),                                 # no such command
])
def test_usage_errors_are_one_line(argv, names, capsys):
    assert main(argv) == 2
    assert names in one_error_line(capsys)


@pytest.mark.parametrize("argv, field", [
    (["predict", "--rpm", "20 m/s"], "rpm"),                    # a unit of the wrong dimension
    (["predict", "--bearing-torque", "-1 N m"], "bearing_torque"),
    (["predict", "--depth", "67 parsecs"], "depth"),
    (["validate", "--synthetic", "--noise", "-5"], "--noise"),
    (["validate", "--synthetic", "--seed", "-1"], "--seed"),
    (["dem", "run", "examples/tiny.toml", "--threads", "0"], "--threads"),
    (["dem", "repose", "--fills", "0"], "--fills"),
    (["dem", "run", "no-such.toml"], "no such file"),
])
def test_bad_values_are_one_line(argv, field, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(__import__("pathlib").Path(__file__).resolve().parents[1])
    if "validate" in argv:
        argv = argv + ["--out", str(tmp_path / "o")]
    assert main(argv) == 2
    assert field in one_error_line(capsys)


def test_units_on_quantity_options(capsys):
    """--rpm "20 rpm" and --bearing-torque "1 N m" mean what the bare numbers mean."""
    def forces(*extra):
        assert main(["predict", "--sweep", "30", "--json", *extra]) == 0
        return json.loads(capsys.readouterr().out)
    assert forces("--rpm", "20 rpm") == forces("--rpm", "20")
    a = forces("--rpm", "predict", "--bearing-torque", "1 N m")
    b = forces("--rpm", "predict", "--bearing-torque", "1")
    assert a == b and a["rpm_source"] == b["rpm_source"]
    assert forces("--rpm", f"{20 * 2 * 3.141592653589793 / 60!r} rad/s")["draught_N"] == pytest.approx(
        forces("--rpm", "20")["draught_N"], rel=1e-12)


def _commands(group, path=()):
    import typer.main

    cmd = typer.main.get_command(group) if not hasattr(group, "commands") else group
    for name, sub in getattr(cmd, "commands", {}).items():
        if hasattr(sub, "commands"):
            yield from _commands(sub, (*path, name))
        else:
            yield (*path, name), sub


def test_every_help_shows_the_defaults_and_every_dem_command_takes_threads(capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "400")  # no wrapping inside '[default: ...]'
    checked = 0
    for path, cmd in _commands(app):
        assert main([*path, "--help"]) == 0
        text = capsys.readouterr().out
        for p in cmd.params:
            if getattr(p, "is_flag", False) or p.default is None or p.required or p.param_type_name != "option":
                continue
            assert f"[default: {p.default}" in text or "[default:" in text.split(p.opts[0], 1)[1].split("--", 1)[0], \
                f"discforce {' '.join(path)} --help does not show the default of {p.opts[0]}"
            checked += 1
        if path[0] == "dem":
            assert "--threads" in text, f"discforce {' '.join(path)} has no --threads"
    assert checked > 20


def test_the_python_api_raises_config_errors_not_pydantic_errors():
    from discforce.analytical import Operation, Options
    from discforce.dem import DiscRunConfig, load_scenario

    with pytest.raises(ConfigError, match=r"sweep = 95: allowed range 0 deg < value <= 90 deg"):
        Operation(sweep=95)
    with pytest.raises(ValueError, match="mode"):
        Options(mode="sideways")
    with pytest.raises(ConfigError, match=r"^contact\.soil_soil\.friction"):
        DiscRunConfig.model_validate({"contact": {"soil_soil": {"friction": -1}}})
    with pytest.raises(ConfigError, match="no such file"):
        load_scenario("no-such.toml")
