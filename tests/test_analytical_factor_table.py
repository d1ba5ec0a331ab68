"""Factors for arrays of settings: exact where few distinct, Chebyshev-interpolated where many."""

import math

import numpy as np
import pytest

from discforce.analytical.factor_table import curved_factor_arrays, factor_arrays
from discforce.analytical.passive_failure import factors

PHI, DELTA = math.radians(35), math.radians(26.57)


def _rel(fa, i, f):
    got = (fa.N_gamma[i], fa.N_c[i], fa.N_ca[i], fa.N_q[i], fa.N_a[i], fa.m[i])
    want = (f.N_gamma, f.N_c, f.N_ca, f.N_q, f.N_a, f.m)
    return max(abs(a / b - 1) for a, b in zip(got, want))


def test_few_tilts_are_solved_exactly():
    rake = np.radians([90.0, 70.0, 90.0])
    fa = curved_factor_arrays(np.full(3, PHI), np.full(3, DELTA), rake)
    assert fa.how == "exact"
    for i in range(3):
        assert _rel(fa, i, factors(PHI, DELTA, rake[i])) == 0.0  # the same solve, equal weights


def test_many_tilts_are_interpolated_within_a_few_1e_4():
    rng = np.random.default_rng(3)
    rake = np.radians(np.concatenate([[50.0, 110.0], rng.uniform(50, 110, 30)]))
    n = len(rake)
    fa = curved_factor_arrays(np.full(n, PHI), np.full(n, DELTA), rake)
    assert fa.how == "interpolated"
    # 11 Chebyshev points over 60 deg of rake: 2.5e-4 worst seen (ends included); 1e-3 allowed
    for i in (0, 1, 5, 17, 29):
        assert _rel(fa, i, factors(PHI, DELTA, float(rake[i]))) < 1e-3


def test_planar_arrays_are_the_scalar_factors():
    rake = np.radians([90.0, 75.0])
    w = np.array([[1.0, 2.0, 0.5, 0.0, 0.1], [1.0, 0.0, 0.0, 0.0, 0.0]])
    fa = factor_arrays(np.full(2, PHI), np.full(2, DELTA), rake, method="planar", weights=w)
    for i in range(2):
        f = factors(PHI, DELTA, float(rake[i]), method="planar", weights=tuple(w[i]))
        assert fa.N_gamma[i] == f.N_gamma and fa.m[i] == f.m
