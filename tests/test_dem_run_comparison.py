"""Comparing two runs over their common engaged travel: the means, their autocorrelated standard errors
and the difference in combined standard errors, on synthetic records with known answers."""

import numpy as np
import pytest

from discforce.dem.post.run_comparison import compare_records


def _record(rng, x, means, noise):
    return {k: m + noise * rng.standard_normal(x.size) for k, m in zip(("draught_N", "vertical_N", "side_N"), means)}


def test_common_stretch_and_known_difference():
    rng = np.random.default_rng(5)
    xa, xb = np.linspace(0.0, 1.0, 4001), np.linspace(0.0, 1.5, 6001)
    a = _record(rng, xa, (1000.0, 400.0, 300.0), 20.0)
    b = _record(rng, xb, (1100.0, 400.0, 300.0), 20.0)
    ea, eb = (xa > 0.2) & (xa < 0.9), (xb > 0.3) & (xb < 1.4)
    c = compare_records(xa, a, ea, xb, b, eb)
    assert c.x_range_m[0] == pytest.approx(0.3, abs=1e-3) and c.x_range_m[1] == pytest.approx(0.9, abs=1e-3)
    d = c.components["draught_N"]
    # white noise of sd 20 N over about 2,400 rows: se about 0.41 N each; the 100 N step is 170 se
    assert d.difference == pytest.approx(100.0, abs=5 * d.combined_se)
    assert d.difference_in_se > 50 and d.relative_difference == pytest.approx(0.1, abs=0.005)
    for key in ("vertical_N", "side_N"):  # equal means: within 3 combined se (99.7 % of draws)
        assert abs(c.components[key].difference_in_se) < 3


def test_disjoint_stretches_are_refused():
    x = np.linspace(0.0, 1.0, 100)
    rec = {k: np.ones(100) for k in ("draught_N", "vertical_N", "side_N")}
    with pytest.raises(ValueError, match="do not overlap"):
        compare_records(x, rec, x < 0.3, x, rec, x > 0.6)
