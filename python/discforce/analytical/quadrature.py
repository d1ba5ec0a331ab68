"""Gauss-Legendre nodes for arrays of intervals (numpy's ``leggauss``, mapped per setting)."""

from __future__ import annotations

from functools import lru_cache

import numpy as np


@lru_cache(maxsize=32)
def _legendre(n: int):
    return np.polynomial.legendre.leggauss(n)


def nodes(a, b, n: int):
    """Nodes and weights, shape a.shape + (n,), of an n-point rule on each [a, b] (empty where b <= a)."""
    x, w = _legendre(n)
    a = np.asarray(a, dtype=float)[..., None]
    b = np.asarray(b, dtype=float)[..., None]
    half = 0.5 * np.maximum(b - a, 0.0)
    return a + half * (x + 1.0), half * w


def split_nodes(a, b, n: int, at=0.0):
    """As :func:`nodes`, with [a, b] split at ``at`` where it lies inside (n points on each piece)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    m = np.clip(at, a, b)
    x0, w0 = nodes(a, m, n)
    x1, w1 = nodes(m, b, n)
    return np.concatenate([x0, x1], axis=-1), np.concatenate([w0, w1], axis=-1)
