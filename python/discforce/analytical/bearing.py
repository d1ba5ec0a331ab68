"""Friction of the hub bearing, which the soil's torque must overcome to turn the disc (full mode).

SKF's estimate for rolling bearings at moderate load and speed takes the friction moment proportional to
the load: M = mu P d_m / 2, with P the bearing load, d_m the bearing's mean diameter and mu a constant
coefficient (0.0015 for deep-groove ball bearings; SKF, *Rolling bearings* general catalogue, section on
friction, "estimating the frictional moment"). The bearing carries the whole soil force on the disc, so
P = |F|. A fixed ``bearing_torque`` (seals, a measured drag) adds to it.
"""

from __future__ import annotations

import numpy as np


def bearing_moment(force, mu, mean_diameter, extra=0.0):
    """M = mu |F| d_m / 2 + extra (N m), opposing the spin; force (S, 3)."""
    return mu * np.linalg.norm(force, axis=-1) * 0.5 * mean_diameter + extra
