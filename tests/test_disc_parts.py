"""The disc's contact forces split by part: which part a point belongs to, torques about the axle, and
the parts adding up to the engine's force and torque on the disc."""

import math
from pathlib import Path

import numpy as np
import pytest

from discforce.dem.engine import disc_frame
from discforce.dem.post.disc_parts import FACE, PARTS, classify, face_pressure, merge, split
from discforce.dem.scenarios import disc_run as R

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "examples" / "tiny.toml"
T, RAD, BEVEL = 0.006, 0.23, math.radians(16.0)
R_B = RAD - T / math.tan(BEVEL)  # 0.2091 m: where the bevel starts on the back face


def _points(frame, centre, local):
    """World points of disc-frame points (l along t, y below the centre, z along n)."""
    t, n = frame[:, 0], frame[:, 2]
    u = np.cross(t, n)
    return np.array([centre + l * t - y * u + z * n for l, y, z in local])


@pytest.mark.parametrize("sweep, tilt", [(6.0, 0.0), (26.0, 20.0), (90.0, 20.0)])
def test_points_go_to_their_part(sweep, tilt):
    frame = disc_frame(math.radians(sweep), math.radians(tilt))
    centre = np.array([0.3, 0.2, 0.163])
    surface = 0.0  # the centre is 163 mm above it
    local = [
        (0.05, 0.20, T / 2),        # working face, ahead of the axle, 37 mm deep (in the plane)
        (-0.05, 0.20, T / 2),       # working face, behind
        (0.0, 0.10, T / 2),         # working face above the surface
        (0.0, RAD, T / 2),          # the rim's corner on the working face
        (0.0, RAD, 0.0),            # the rim (a sharp edge: the corner itself) mid-thickness
        (0.0, 0.5 * (R_B + RAD), -T / 4),  # on the bevel
        (0.02, 0.20, -T / 2),       # back face, inside R_b
    ]
    want = ["face_front", "face_rear", "face_above", "rim", "rim", "rim", "back_face"]
    # the face_rear and face_above points must really be below / above the surface in this frame
    P = _points(frame, centre, local)
    assert P[0, 2] < surface and P[1, 2] < surface and P[2, 2] > surface
    got = [PARTS[k] for k in classify(P, centre, frame, T, RAD, BEVEL, surface)]
    assert got == want


def test_torque_about_the_axle_has_the_rolling_sign():
    """At the lowest point a backward force (soil dragging the rim back) drives a disc rolling forward:
    torque +r |F| (sweep 0, tilt 0: t = x, n = y, the spin about +n rolls the bottom backward)."""
    frame = disc_frame(0.0, 0.0)
    centre = np.zeros(3)
    bottom = np.array([[0.0, T / 2, -0.2]])  # on the working face (n = +y), straight below the axle
    out = split(bottom, np.array([[-10.0, 0.0, 0.0]]), centre, frame, T, RAD, BEVEL, surface=0.1)
    assert [k for k, v in out.items() if v["contacts"]] == ["face_rear"]
    assert out["face_rear"]["torque"] == pytest.approx(0.2 * 10.0, rel=1e-12)
    # a radial force (along the rim's normal) has no torque about the axle
    out = split(bottom, np.array([[0.0, 0.0, 50.0]]), centre, frame, T, RAD, BEVEL, surface=0.1)
    assert out["face_rear"]["torque"] == pytest.approx(0.0, abs=1e-12)


def test_parts_partition_the_contacts():
    """Random points and forces: each contact lands in exactly one part, so counts, forces and torques
    of the parts add up to the whole (to round-off of a five-term sum)."""
    rng = np.random.default_rng(3)
    frame = disc_frame(math.radians(26.0), math.radians(20.0))
    centre = np.array([0.1, -0.2, 0.16])
    n = 400
    local = np.column_stack([rng.uniform(-RAD, RAD, n), rng.uniform(-RAD, RAD, n),
                             rng.choice([T / 2, -T / 2, 0.0], n)])
    P = _points(frame, centre, local)
    F = rng.normal(0.0, 20.0, (n, 3))
    out = split(P, F, centre, frame, T, RAD, BEVEL, surface=0.0)
    assert sum(v["contacts"] for v in out.values()) == n
    assert all(v["contacts"] > 0 for v in out.values())
    total = sum(v["F"] for v in out.values())
    np.testing.assert_allclose(total, F.sum(axis=0), rtol=0, atol=1e-12 * np.abs(F).sum())
    torque = np.cross(P - centre, F) @ frame[:, 2]
    assert sum(v["torque"] for v in out.values()) == pytest.approx(torque.sum(), abs=1e-12 * np.abs(torque).sum())


def test_where_the_load_sits_is_the_load_weighted_mean_position():
    """Two contacts on the face ahead of the axle, at l = 0.05 and 0.15 m and 10 and 30 mm below the
    surface, with forces of 30 and 10 N: a_x = (30 * 0.05 + 10 * 0.15) / 40 = 0.075 m and b_z =
    (30 * 0.010 + 10 * 0.030) / 40 = 0.015 m, whichever way the forces point; a part without contacts
    has none. merge() of the face's parts is the same mean over all their contacts."""
    frame = disc_frame(math.radians(26.0), math.radians(20.0))
    centre = np.array([0.0, 0.0, 0.12])
    surface = 0.0
    t, n = frame[:, 0], frame[:, 2]
    u = np.cross(t, n)
    y_at = lambda depth: (centre[2] + T / 2 * n[2] - surface + depth) / u[2]  # noqa: E731 - y at that depth
    P = _points(frame, centre, [(0.05, y_at(0.010), T / 2), (0.15, y_at(0.030), T / 2)])
    np.testing.assert_allclose(surface - P[:, 2], [0.010, 0.030], atol=1e-15)
    F = np.array([30.0 * np.array([0.6, 0.0, 0.8]), 10.0 * np.array([0.0, -1.0, 0.0])])
    out = split(P, F, centre, frame, T, RAD, BEVEL, surface)
    front = out["face_front"]
    assert front["contacts"] == 2 and front["load"] == pytest.approx(40.0, rel=1e-14)
    assert front["a_x"] == pytest.approx(0.075, rel=1e-12) and front["b_z"] == pytest.approx(0.015, rel=1e-12)
    assert math.isnan(out["rim"]["a_x"]) and math.isnan(out["rim"]["b_z"]) and out["rim"]["load"] == 0

    rng = np.random.default_rng(5)
    local = np.column_stack([rng.uniform(-0.1, 0.1, 60), rng.uniform(0.05, 0.2, 60), np.full(60, T / 2)])
    P = _points(frame, centre, local)
    F = rng.normal(0.0, 20.0, (60, 3))
    parts = split(P, F, centre, frame, T, RAD, BEVEL, surface=0.02)
    assert all(parts[k]["contacts"] for k in FACE)  # all three face parts are in the sample
    face = merge(parts)
    w = np.linalg.norm(F, axis=1)
    assert face["contacts"] == 60 and face["load"] == pytest.approx(w.sum(), rel=1e-12)
    assert face["a_x"] == pytest.approx(w @ local[:, 0] / w.sum(), rel=1e-12)
    assert face["b_z"] == pytest.approx(w @ (0.02 - P[:, 2]) / w.sum(), rel=1e-12)
    np.testing.assert_allclose(face["F"], F.sum(axis=0), atol=1e-12 * np.abs(F).sum())


def test_face_pressure_bins_the_push_against_the_face():
    """A contact on the face at l = 0.06 m, 25 mm deep, whose force on the disc is 12 N against the face
    (-n) plus 5 N along it, adds 12 N to the bin holding (0.06, 0.025) and nothing elsewhere; a rim
    contact adds nothing. Over random face contacts the grid holds the sum of their pushes."""
    frame = disc_frame(math.radians(26.0), math.radians(20.0))
    centre = np.array([0.0, 0.0, 0.12])
    t, n = frame[:, 0], frame[:, 2]
    u = np.cross(t, n)
    y = (centre[2] + T / 2 * n[2] + 0.025) / u[2]
    P = _points(frame, centre, [(0.06, y, T / 2), (0.0, RAD + 0.002, 0.0)])
    F = np.array([-12.0 * n + 5.0 * t, -30.0 * n])
    l_edges, d_edges = np.linspace(-RAD, RAD, 24), np.arange(-0.03, 0.0801, 0.01)
    grid = face_pressure(P, F, centre, frame, T, RAD, BEVEL, 0.0, l_edges, d_edges)
    i, j = np.searchsorted(l_edges, 0.06) - 1, np.searchsorted(d_edges, 0.025) - 1
    assert grid[i, j] == pytest.approx(12.0, rel=1e-12) and grid.sum() == pytest.approx(12.0, rel=1e-12)

    rng = np.random.default_rng(7)
    local = np.column_stack([rng.uniform(-0.1, 0.1, 80), rng.uniform(0.05, 0.2, 80), np.full(80, T / 2)])
    P = _points(frame, centre, local)
    F = rng.normal(0.0, 20.0, (80, 3))
    grid = face_pressure(P, F, centre, frame, T, RAD, BEVEL, 0.02, l_edges, np.arange(-0.2, 0.2001, 0.01))
    assert grid.sum() == pytest.approx(-(F @ n).sum(), rel=1e-12)


@pytest.mark.slow
def test_the_observer_sees_every_logged_row(tmp_path):
    """start_run(observe=...) calls the observer once per row of forces.csv (the parts' sums against the
    engine's force and torque on the disc are checked in test_dem_run's Newton's-third-law test)."""
    calls = []
    R.start_run(TINY, tmp_path / "run", show=False, observe=lambda world, t: calls.append(t))
    rows = (tmp_path / "run" / "forces.csv").read_text().count("\n") - 1
    assert len(calls) == rows > 0
    assert calls == sorted(calls)


def _example():
    """examples/disc_parts.py as a module."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("disc_parts_example", ROOT / "examples" / "disc_parts.py")
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    return example


@pytest.mark.slow
def test_the_example_script_adds_up_to_the_runs_forces(capsys, tmp_path):
    """examples/disc_parts.py on the tiny scenario with a sample at every row: the parts' mean forces add
    up to the run's own means over its window. Not exactly: contacts() gives the forces of the step after
    each logged one, one of the many steps between rows; 0.5 % covers that (0.02 % seen)."""
    import json

    example = _example()
    assert example.main([str(TINY), "--json", "--every", "1", "--map", str(tmp_path)]) == 0
    (r,) = json.loads(capsys.readouterr().out)
    assert r["samples"] > 50 and set(r["parts"]) == set(PARTS)
    for k in ("draught_N", "vertical_N", "side_N"):
        assert sum(p[k] for p in r["parts"].values()) == pytest.approx(r["total"][k], rel=5e-3), k
        assert sum(r["parts"][f][k] for f in FACE) == pytest.approx(r["face"][k], rel=1e-12), k
    # the face's load sits on the chord and under the surface (tiny.toml: 30 mm deep)
    assert abs(r["face"]["a_x_m"]) < 0.2 and 0 < r["face"]["b_z_m"] < 0.030
    assert r["face_map"] == str(tmp_path / "tiny-face.png") and (tmp_path / "tiny-face.png").stat().st_size > 0
    # the map's cells (tilt 0: a bin's area is dl x dz) add up to the face's mean push against it, which
    # is at most its load (sum of |F|) and, with contact friction below 1, over 1/sqrt(2) of it
    import csv

    cells = list(csv.DictReader((tmp_path / "tiny-face.csv").open()))
    l_mm = sorted({float(c["l_mm"]) for c in cells})
    d_mm = sorted({float(c["depth_mm"]) for c in cells})
    assert len(cells) == len(l_mm) * len(d_mm) and len(d_mm) == 7  # 10 mm from -30 to +40 mm (30 mm deep)
    assert l_mm[1] - l_mm[0] == pytest.approx(20.0, rel=0.15)  # bins of about 20 mm along the chord
    push = sum(float(c["pressure_kPa"]) for c in cells) * 1e3 * (l_mm[1] - l_mm[0]) * (d_mm[1] - d_mm[0]) * 1e-6
    assert 0.5 ** 0.5 * r["face"]["load_N"] < push <= r["face"]["load_N"]
    # the summary adds up the same cells (the CSV keeps 4 digits); the model's map beside it, at the
    # run's spin, has its push under the surface and on the same cells
    where = r["map_summary"]
    assert where["dem"]["force_N"] == pytest.approx(push, rel=1e-3)
    assert where["model"]["force_N"] > 0 and where["model"]["above_share"] == 0.0
    assert r["pair_map"] == str(tmp_path / "tiny-vs-model.png") and (tmp_path / "tiny-vs-model.png").stat().st_size > 0


def test_the_example_refuses_an_unknown_soil_before_running(capsys, tmp_path):
    """--soil is checked before the first run (a run takes minutes), naming the field."""
    example = _example()
    with pytest.raises(SystemExit) as e:
        example.main([str(TINY), "--map", str(tmp_path / "maps"), "--soil", "no-such-soil"])
    assert e.value.code == 2 and "soil = 'no-such-soil'" in capsys.readouterr().err
    assert not (tmp_path / "maps").exists()
