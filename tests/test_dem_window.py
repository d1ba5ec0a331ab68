"""The travelling window (discforce.dem.window): its box, its decisions and its config.

The decisions are checked on hand-made particle sets whose answer is known: which particles wake (frozen,
inside the box), which freeze (active, outside, slow at rest_updates consecutive updates) and which
rest counts are kept. The runs with the engine's frozen particles are in tests/test_dem_window_run.py.
"""

import math

import numpy as np
import pytest

from discforce.config.dem import TravellingWindow, scenario_from_dict
from discforce.dem.window import WindowBox, plan_window, window_decisions
from discforce.errors import ConfigError


def test_default_margins_follow_depth_and_particle_size():
    """Defaults (TravellingWindow's docstring): ahead 6 d + 4 d_p, behind d + 4 d_p, sides 1.5 d + 4 d_p,
    below d / 2 + 3 d_p; at the paper's resolution (d 67 mm, d_p 19 mm) the window of the widest
    footprint (330 mm) is 0.683 m wide."""
    m = TravellingWindow().margins(0.067, 0.019)
    assert m == pytest.approx({"ahead": 0.478, "behind": 0.143, "sides": 0.1765, "below": 0.0905}, rel=1e-12)
    assert 0.330 + 2 * m["sides"] == pytest.approx(0.683, rel=1e-12)
    given = TravellingWindow(ahead="100 mm", scale=1.5).margins(0.067, 0.019)
    assert given["ahead"] == pytest.approx(0.150, rel=1e-12)
    assert given["behind"] == pytest.approx(1.5 * 0.143, rel=1e-12)


def test_window_config_refuses_bad_values():
    for bad, field in (({"mode": "on"}, "window.mode"), ({"ahead": "-1 mm"}, "window.ahead"),
                       ({"scale": 0.0}, "window.scale"), ({"rest_time": "-1 s"}, "window.rest_time"),
                       ({"margin": 1.0}, "window")):
        with pytest.raises(ConfigError) as err:
            scenario_from_dict({"kind": "disc-run", "window": bad})
        assert field in str(err.value), (bad, str(err.value))


def _plan(rest_updates=2, rest_speed=0.005):
    core = np.array([[-0.1, -0.05, -0.2], [0.1, 0.05, 0.0]])  # relative to the centre
    win = TravellingWindow(ahead="0.2 m", behind="0.1 m", sides="0.05 m", below="0.02 m",
                           rest_speed=rest_speed, rest_time=rest_updates * 0.01, update_travel="5 mm")
    # centre at z = 0.15, y = 0.5; surface 0, depth 0.05: the core is the points below z = 0.05
    return plan_window(win, core, 0.15, 0.5, 0.0, 0.05, 0.02, 0.5, 0.001)


def test_box_from_the_core_and_the_margins():
    """The core's point at z_c - 0.2 = -0.05 is below surface + depth, the one at z_c + 0 = 0.15 is not:
    the box is that one point's extent plus the margins; the cadence is 5 mm / (0.5 m/s x 1 ms) = 10
    rows, rest_time 0.02 s is two updates."""
    p = _plan()
    assert p.box.x == pytest.approx((-0.1 - 0.1, -0.1 + 0.2))
    assert p.box.y == pytest.approx((0.5 - 0.05 - 0.05, 0.5 - 0.05 + 0.05))
    assert p.box.z_min == pytest.approx(0.15 - 0.2 - 0.02)
    assert (p.update_every, p.rest_updates) == (10, 2)
    pts = np.array([[1.0, 0.45, 0.0], [1.0 + 0.09, 0.45, -0.069], [1.0 + 0.11, 0.45, 0.0], [1.0, 0.39, 0.0]])
    assert p.box.inside(pts, 1.0).tolist() == [True, True, False, False]


def test_decisions_wake_freeze_and_rest_counts():
    p = _plan(rest_updates=2)
    x = 1.0
    pos = np.array([
        [1.0, 0.45, 0.0],    # 0 inside, frozen -> wakes
        [1.0, 0.45, 0.0],    # 1 inside, active, slow -> stays active, no count
        [0.5, 0.45, 0.0],    # 2 behind, active, slow, count 1 -> freezes (2 updates)
        [0.5, 0.45, 0.0],    # 3 behind, active, slow, no count -> count 1
        [0.5, 0.45, 0.0],    # 4 behind, active, fast, count 1 -> count reset (dropped)
        [2.0, 0.45, 0.0],    # 5 far ahead, frozen -> stays frozen
    ])
    vel = np.zeros((6, 3))
    vel[4] = (0.0, 0.0, 0.006)  # above the 5 mm/s rest speed
    vel[1] = (0.0, 0.0, 0.001)
    frozen = np.array([True, False, False, False, False, True])
    ids = np.array([10, 11, 12, 13, 14, 15])
    wake, freeze, rest = window_decisions(p, x, ids, pos, vel, frozen, {12: 1, 14: 1, 99: 3})
    assert wake.tolist() == [0]
    assert freeze.tolist() == [2]
    assert rest == {13: 1}  # 99 is gone (no longer an active particle outside), 14 was fast


def test_a_box_holding_everything_decides_nothing():
    """The whole-bin check: with every centre inside the box nothing ever freezes or wakes."""
    win = TravellingWindow(ahead="50 m", behind="50 m", sides="50 m", below="50 m")
    p = plan_window(win, np.zeros((1, 3)), 0.0, 0.0, 0.0, 0.05, 0.02, 0.5, 0.001)
    rng = np.random.default_rng(1)
    pos = rng.random((500, 3))
    wake, freeze, rest = window_decisions(p, 0.3, np.arange(500), pos, np.zeros((500, 3)),
                                          np.zeros(500, dtype=bool), {})
    assert wake.size == 0 and freeze.size == 0 and rest == {}


def test_rest_updates_round_up_to_whole_updates():
    """rest_time 25 ms with updates every 10 ms (10 rows of 1 ms): 3 updates, never fewer than needed."""
    win = TravellingWindow(rest_time="25 ms", update_travel="5 mm")
    p = plan_window(win, np.zeros((1, 3)), 0.0, 0.0, 0.0, 0.05, 0.02, 0.5, 0.001)
    assert p.update_every == 10 and p.rest_updates == math.ceil(0.025 / 0.010)
