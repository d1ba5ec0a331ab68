"""The active part of the chord for arrays of settings: every rule of :func:`disc_geometry.active_length`
and the slip rule of :mod:`slip`, as chord intervals [l0, l1] (l from the chord's midpoint, + towards
the leading end).

* measured L_a/L: [L/2 - ratio L, L/2];
* shadow rule from a measured m = f/d: L_a = L - min(L/2, m d / tan(beta));
* sine rule: L_a/L = (1 + sin(beta)) / 2;
* slip rule: where the soil slides up the face, k + Omega l > 0 (derived in :mod:`slip`); it depends on
  the spin, so it is recomputed for every trial spin of the torque balance.
"""

from __future__ import annotations

import numpy as np

from discforce.analytical.slip import slip_active_interval


def rule_name(options) -> str:
    """The rule that ``options`` select (``auto``: measured if given, else sine in paper and vector
    mode, slip in full mode)."""
    if options.active_ratio is not None:
        return "measured L_a/L"
    if options.rupture_ratio_m is not None:
        return "shadow rule from m"
    rule = options.active_rule
    if rule == "auto":
        rule = "slip" if options.mode == "full" else "sine"
    return {"sine": "sine rule", "slip": "slip rule"}[rule]


def active_interval(rule: str, sec, sweep, k, omega, options):
    """(l0, l1), each (S,), for the rule named by :func:`rule_name`."""
    L = sec.chord
    half = 0.5 * L
    if rule == "slip rule":
        return slip_active_interval(k, omega, L)
    if rule == "measured L_a/L":
        La = options.active_ratio * L
    elif rule == "shadow rule from m":
        La = L - np.minimum(half, options.rupture_ratio_m * sec.depth / np.tan(sweep))
    else:
        La = 0.5 * (1.0 + np.sin(sweep)) * L
    return half - La, half
