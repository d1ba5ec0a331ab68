"""The curved (stress-characteristics) factors where the wall's discontinuity sits at the edge of its
range (rake + delta = 90 deg at phi = 35 deg): they used to fail with a root-finding error; they must
lie between their neighbours (the factors are smooth in the angles there)."""

import math

import pytest

from discforce.analytical.passive_failure import factors

D = math.radians


@pytest.mark.parametrize("delta, rake", [(10, 80), (20, 70), (30, 60)])
def test_factors_at_the_discontinuitys_edge_lie_between_their_neighbours(delta, rake):
    h = 0.01  # deg: a step small enough for the factors to be linear over it
    lo, mid, hi = (factors(D(35), D(delta), D(rake + s), method="curved") for s in (-h, 0.0, h))
    for name in ("N_gamma", "N_c", "N_ca", "N_q"):
        a, b, c = getattr(lo, name), getattr(mid, name), getattr(hi, name)
        assert min(a, c) <= b <= max(a, c), name
        # second difference of a smooth function over 0.01 deg: far below 1e-4 of the value
        assert abs(a - 2 * b + c) < 1e-4 * abs(b), name
