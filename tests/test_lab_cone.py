"""The penetrometer's cone: a closed mesh of the right size, and its config's checks."""

import math

import numpy as np
import pytest

from discforce.config.schema import validate
from discforce.dem import ConeConfig
from discforce.dem.scenarios.lab_cell import cone_mesh, random_positions_in_cylinder
from discforce.errors import ConfigError


def test_cone_mesh_is_closed_with_the_volume_of_a_cone_on_a_shaft():
    import trimesh

    d, apex, ds, L, n = 0.06, math.radians(30.0), 0.04, 0.1, 48
    v, t = cone_mesh(d, apex, ds, L, segments=n)
    m = trimesh.Trimesh(v, t, process=False)
    assert m.is_watertight
    h = 0.5 * d / math.tan(0.5 * apex)
    # polygon of n sides: area factor n sin(2 pi / n) / (2 pi) on both the cone's base and the shaft
    k = n * math.sin(2 * math.pi / n) / (2 * math.pi)
    expected = k * (math.pi * (0.5 * d) ** 2 * h / 3.0 + math.pi * (0.5 * ds) ** 2 * L)
    assert abs(m.volume) == pytest.approx(expected, rel=1e-9)
    assert v[:, 2].min() == 0.0 and v[:, 2].max() == pytest.approx(h + L)


def test_cylinder_fill_has_no_overlaps_and_stays_in_the_cell():
    rng = np.random.default_rng(2)
    r = np.full(200, 0.01)
    pos = random_positions_in_cylinder(r, 0.075, 0.0, 0.3, rng)
    assert np.all(np.hypot(pos[:, 0], pos[:, 1]) + r <= 0.075) and np.all(pos[:, 2] - r >= 0.0)
    d = np.linalg.norm(pos[:, None] - pos[None], axis=2)
    np.fill_diagonal(d, np.inf)
    assert d.min() > 0.02


def test_cone_config_refuses_a_cone_too_wide_for_its_cell():
    with pytest.raises(ConfigError, match="cone_diameter"):
        validate(ConeConfig, {"kind": "lab-cone", "psd": {"kind": "mono", "radius": "5 mm"},
                              "cell_diameter": "150 mm", "cone_diameter": "50 mm", "shaft_diameter": "20 mm"})
