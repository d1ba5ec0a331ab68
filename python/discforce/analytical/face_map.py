"""Where on the working face the soil pushes: full mode's face pressure over chord position and depth.

The face term (:mod:`face_reaction`) spreads each elementary blade's passive force over its depth as
p(l, z) = 2 A_1 z + A_2 + A_3 + A_4(l) + 2 A_5 z / d_i(l) per unit chord and vertical depth, over the
active part [l0, l1] of the chord; its normal part per area of the disc plane is p cos(delta)
cos(alpha_t) (:func:`full_model.face_pressure`). This module averages it over cells of chord position l
(along the trace from below the axle, + towards the leading end) and vertical depth z below the surface,
the same cells as the DEM's face map (:func:`discforce.dem.post.disc_parts.face_pressure`), so that the
two can be set side by side.
"""

from __future__ import annotations

import numpy as np

from discforce.analytical import full_model
from discforce.errors import ConfigError

CELL_L = 0.02  # m along the chord (about: the chord's cells divide the diameter evenly)
CELL_Z = 0.01  # m in depth


def default_edges(radius: float, depth: float) -> tuple[np.ndarray, np.ndarray]:
    """Cells of about 20 mm along the diameter and of 10 mm in depth, from 30 mm above the surface to
    just below the working depth (above the surface the DEM's soil may heap on the face; the model's
    pressure is 0 there)."""
    l_edges = np.linspace(-radius, radius, max(1, round(2 * radius / CELL_L)) + 1)
    return l_edges, np.arange(-0.03, depth + CELL_Z + 1e-4, CELL_Z)


def face_pressure_map(pred, index: int = 0, l_edges=None, depth_edges=None, sub: int = 12) -> dict:
    """The mean normal pressure (Pa) on the face in each cell, for setting ``index`` of a full-mode
    :class:`~discforce.analytical.vectorised.Predictions`, at its rpm.

    Each cell's mean is taken over sub x sub points at the centres of its sub-cells (the midpoint rule:
    a cell that the rim or the active part's end cuts gets the share of it that is face). Returns a dict
    with ``pressure`` (len(l_edges) - 1, len(depth_edges) - 1), the edges, and the setting's rpm, a_x and
    b_z."""
    s = pred.setup
    if s is None:
        raise ConfigError("mode", pred.mode, "full: the face's pressure map is a full-mode result")
    one = full_model.subset(s, np.array([index]))
    radius, depth = float(one.sec.radius[0]), float(one.sec.depth[0])
    if l_edges is None or depth_edges is None:
        l_edges, depth_edges = default_edges(radius, depth)
    l_edges, depth_edges = np.asarray(l_edges, float), np.asarray(depth_edges, float)
    f = (np.arange(sub) + 0.5) / sub
    lp = (l_edges[:-1, None] + np.diff(l_edges)[:, None] * f).ravel()  # (nl * sub,)
    zp = (depth_edges[:-1, None] + np.diff(depth_edges)[:, None] * f).ravel()  # (nz * sub,)
    L, Z = np.meshgrid(lp, zp, indexing="ij")
    omega = np.array([pred.rpm[index] * np.pi / 30.0])
    p = full_model.face_pressure(one, omega, L.reshape(1, -1), Z.reshape(1, -1)).reshape(L.shape)
    nl, nz = len(l_edges) - 1, len(depth_edges) - 1
    cells = p.reshape(nl, sub, nz, sub).mean(axis=(1, 3))
    return {"pressure": cells, "l_edges": l_edges, "depth_edges": depth_edges, "rpm": float(pred.rpm[index]),
            "a_x_m": float(pred.a_x_m[index]), "b_z_m": float(pred.b_z_m[index])}
