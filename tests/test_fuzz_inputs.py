"""A fuzz test over the command line and the config loaders (hypothesis): no input makes a traceback, and
no input exits 0 with a wrong (non-finite) answer. Every outcome is either a result or one line
``error: ...`` with exit code 2 (a ConfigError through the Python API).

Case counts: the ``max_examples`` of each test below (1,280 in all per run; the seed is fixed by
hypothesis' derandomised profile so CI runs the same cases every time)."""

from __future__ import annotations

import contextlib
import io
import json
import math
import tomllib

import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings, strategies as st  # noqa: E402

from discforce.cli import main  # noqa: E402
from discforce.errors import ConfigError  # noqa: E402

def fuzz(n: int):
    """n cases, derandomised (the same cases on every run), no time limit per case."""
    return settings(max_examples=n, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])

numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, 10**6),
                    st.sampled_from([0, -0.0, 1e-300, 1e300, 90, 90.0000001, 46, -20, 40]))
units = st.sampled_from(["", " mm", " m", " deg", " rad", " km/h", " m/s", " kPa", " rpm", " N m", " parsec",
                         "mm", " kg/m^3", " %"])
quantity_text = st.one_of(
    st.builds(lambda x, u: f"{x}{u}", numbers, units),
    st.text(alphabet=st.characters(codec="utf-8", exclude_categories=["Cs"]), max_size=12),
    st.sampled_from(["predict", "nan", "inf", "-inf", "1e999", "", " ", "--", "1,5"]),
)


def mostly(valid: list[str]):
    """Seven times in eight a valid value (so that whole commands succeed often), else anything."""
    ok = st.sampled_from(valid)
    return st.sampled_from([True] * 7 + [False]).flatmap(lambda good: ok if good else quantity_text)


SWEEPS = mostly(["6", "26", "45", "90", "0.5 rad", "12.5 deg", "89.9", "1"])
TILTS = mostly(["0", "20", "-20", "40", "10 deg", "0.1 rad"])
DEPTHS = mostly(["67 mm", "0.067", "30 mm", "10 cm", "0.2 m", "1 mm"])
SPEEDS = mostly(["2 km/h", "0.556", "10 km/h", "1 m/s", "0.01"])
PHIS = mostly(["35", "20", "45", "0.6 rad", "1"])
DELTAS = mostly(["0", "10", "26.57", "20 deg"])
RAKES = mostly(["90", "45", "120", "70 deg", "10"])


def run_cli(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def check_contract(code: int, out: str, err: str) -> None:
    assert "Traceback" not in out + err
    if code == 0:
        return
    assert code == 2, (code, err)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), err


@fuzz(400)
@given(sweep=SWEEPS, tilt=TILTS, depth=DEPTHS, speed=SPEEDS,
       rpm=st.one_of(st.none(), st.none(), mostly(["predict", "20", "20 rpm", "2 rad/s", "0"])),
       factors=st.sampled_from(["curved", "planar"] * 4 + ["Curved", "x"]),
       mode=st.sampled_from(["paper", "vector"] * 4 + ["PAPER", ""]))
def test_predict_never_tracebacks_and_answers_finite_numbers(sweep, tilt, depth, speed, rpm, factors, mode):
    argv = ["predict", "--sweep", sweep, "--tilt", tilt, "--depth", depth, "--speed", speed,
            "--factors", factors, "--mode", mode, "--json"]
    if rpm is not None:
        argv += ["--rpm", rpm]
    code, out, err = run_cli(argv)
    check_contract(code, out, err)
    if code == 0:
        d = json.loads(out)
        for k in ("draught_N", "vertical_N", "side_N", "rpm"):
            assert math.isfinite(d[k]), (argv, k, d[k])


@fuzz(300)
@given(phi=PHIS, delta=DELTAS, rake=RAKES,
       method=st.sampled_from(["curved", "planar"] * 3 + ["both"]),
       minimise=st.sampled_from(["N_gamma", "total"] * 3 + ["x"]))
def test_factors_never_traceback(phi, delta, rake, method, minimise):
    code, out, err = run_cli(["factors", "--phi", phi, "--delta", delta, "--rake", rake, "--method", method,
                              "--minimise", minimise, "--json"])
    check_contract(code, out, err)
    if code == 0:
        d = json.loads(out)
        assert all(math.isfinite(d[k]) for k in ("N_gamma", "N_c", "N_ca", "N_q", "N_a"))
        # N_gamma and N_q are positive for a passive wedge (N_c and N_ca may be negative at small rakes,
        # where the adhesion on the blade is inclined against the wedge: McKyes and Ali 1977)
        assert d["N_gamma"] > 0 and d["N_q"] > 0


toml_scalars = st.one_of(st.integers(-10**9, 10**9), st.floats(allow_nan=False, allow_infinity=True),
                         st.booleans(), quantity_text)
DISC_RUN_KEYS = ["sweep", "tilt", "depth", "speed", "travel", "log_interval", "snapshot_interval",
                 "time_step_factor", "threads", "start_x", "duration", "typo_key"]


@fuzz(300)
@given(top=st.dictionaries(st.sampled_from(DISC_RUN_KEYS), toml_scalars, max_size=6),
       disc=st.dictionaries(st.sampled_from(["diameter", "thickness", "bevel", "rim"]), toml_scalars, max_size=3),
       rotation=st.dictionaries(st.sampled_from(["mode", "rpm", "bearing_torque", "initial_rpm"]),
                                st.one_of(toml_scalars, st.sampled_from(["free", "prescribed"])), max_size=3),
       contact=st.dictionaries(st.sampled_from(["restitution", "friction", "rolling_friction",
                                                "cohesion_energy_density", "damping_factor", "energy_density"]),
                               toml_scalars, max_size=3))
def test_disc_run_config_loader_accepts_or_names_the_field(top, disc, rotation, contact):
    from discforce.config.dem import scenario_from_dict

    data = {"kind": "disc-run", **top}
    if disc:
        data["disc"] = disc
    if rotation:
        data["rotation"] = rotation
    if contact:
        data["contact"] = {"soil_soil": contact}
    try:
        cfg = scenario_from_dict(data)
    except ConfigError as exc:
        assert exc.field and str(exc).count("\n") == 0
        return
    assert math.isfinite(cfg.depth) and cfg.depth > 0 and 0 < cfg.sweep <= math.pi / 2 + 1e-12


SOIL_KEYS = ["bulk_density", "cohesion", "adhesion", "phi", "delta", "surcharge", "preset", "sources", "extra"]


@fuzz(250)
@given(values=st.dictionaries(st.sampled_from(SOIL_KEYS), st.one_of(toml_scalars, st.just("sandy-loam-ttt")),
                              max_size=8),
       nested=st.booleans())
def test_soil_file_loader_accepts_or_names_the_file_and_field(tmp_path_factory, values, nested):
    from discforce.analytical.presets import load_soil

    def toml_value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, float) and math.isinf(v):
            return "inf" if v > 0 else "-inf"
        if isinstance(v, (int, float)):
            return repr(v)
        return json.dumps(v)

    top = {k: v for k, v in values.items() if k == "preset"} if nested else values
    inner = {k: v for k, v in values.items() if k != "preset"} if nested else {}
    text = "".join(f"{k} = {toml_value(v)}\n" for k, v in top.items())
    if nested:
        text += "[values]\n" + "".join(f"{k} = {toml_value(v)}\n" for k, v in inner.items())
    try:
        tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        return  # not TOML at all (an invalid key/value pair the strategy can form)
    f = tmp_path_factory.mktemp("soil") / "soil.toml"
    f.write_text(text)
    try:
        soil, source = load_soil(str(f))
    except ConfigError as exc:
        assert str(f) in str(exc) or "soil" in exc.field
        return
    assert set(source) == {"bulk_density", "cohesion", "adhesion", "phi", "delta", "surcharge"}
    assert 0 < soil.phi < math.radians(50) and 0 <= soil.delta <= soil.phi


@fuzz(30)
@given(noise=mostly(["5", "0", "12.5", "100"]), seed=st.one_of(st.integers(-5, 2**64), quantity_text),
       points=st.one_of(st.integers(-3, 5), st.integers(0, 4), quantity_text))
def test_validate_options_never_traceback(tmp_path_factory, noise, seed, points):
    out_dir = tmp_path_factory.mktemp("v")
    code, out, err = run_cli(["validate", "--synthetic", "--noise", str(noise), "--seed", str(seed),
                              "--curve-points", str(points), "--out", str(out_dir), "--json"])
    check_contract(code, out, err)
