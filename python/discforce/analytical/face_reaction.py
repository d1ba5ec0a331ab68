"""The soil's passive reaction on the working face, with friction along the local slip (full mode).

The face is cut into the paper's elementary blades (eq. 3) and each blade's force is spread over its
depth: per unit chord and unit vertical depth z below the surface,

    p(l, z) = 2 A_1 z + (A_2 + A_3 + A_4(l)) + 2 A_5 z / d_i(l),

which integrates to dP/dl = A_1 d_i^2 + (A_2 + A_3 + A_4 + A_5) d_i and puts the weight and speed parts
at 2 d_i / 3 and the cohesion, adhesion and surcharge parts at d_i / 2 (eq. 1), so that the centroid
of p is the paper's (b_z, a_x). A_4 may vary along the chord (the heap ahead, :mod:`accumulation`).

Where the paper gives the whole force one friction direction, from the velocity at its point of
action B (eqs. 9-18), here every point of the face carries its own: the traction on the disc is

    p [-cos(delta) n + sin(delta) e(X)] + (c_a / cos(alpha_t)) e(X)        (per dl dz),

e(X) the unit direction of the soil's slip relative to the disc at X (:func:`slip.slip`), and c_a the
adhesion per unit face area (dA = dl dz / cos(alpha_t)). With e = u everywhere (sweep 90 deg, no
spin) the sum is the wide blade's P [-cos(delta) n + sin(delta) u] + c_a A u. Quadrature: Gauss-Legendre
in l on each side of the chord's midpoint and in z on [0, d_i(l)].
"""

from __future__ import annotations

import numpy as np

from discforce.analytical.quadrature import nodes, split_nodes
from discforce.analytical.shear_mobilisation import mobilised_fraction, slip_displacement
from discforce.analytical.slip import slip

N_CHORD = 16  # Gauss points per half chord
N_DEPTH = 6  # Gauss points over an element's depth


def _unit(vt, vu):
    norm = np.sqrt(vt * vt + vu * vu)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / norm
    et, eu = vt * inv, vu * inv
    still = norm == 0
    if still.any():  # no slip at all: the soil rides up with the face (the wide blade's direction)
        et, eu = np.where(still, 0.0, et), np.where(still, 1.0, eu)
    return et, eu


def face_reaction(sec, l0, l1, A1, uniform, A5, delta, adhesion, frame, k, speed, sweep, omega, exact=True,
                  shear_K=0.0, n_chord=N_CHORD, n_depth=N_DEPTH, report=True):
    """Force (S, 3) and axle torque (S,) of the face reaction over chord positions [l0, l1].

    sec: :class:`disc_geometry.Sections`; A1, A5: (S,); uniform(l): A_2 + A_3 + A_4(l) at chord nodes
    l (S, n); frame: (t, n, u) each (S, 3); k: the wedge's slide (S,); exact: friction along the local
    slip (True) or along the slip at the centroid B for the whole face (False). shear_K: the shear
    deformation modulus K of :mod:`shear_mobilisation` (m); 0: friction at full strength everywhere.

    Returns a dict: F, torque, P (the paper's resultant magnitude), b_z, a_x; with ``report=False``
    (the torque balance's iterations) b_z and a_x are None where ``exact``.
    """
    t, n, u = frame
    l, wl = split_nodes(l0, l1, n_chord)  # (S, Nl)
    d = sec.depth_at(l)  # (S, Nl)
    xi, wx = nodes(np.zeros(1), np.ones(1), n_depth)  # on [0, 1]
    xi, wx = xi[0], wx[0]
    ct = np.cos(sec.tilt)[:, None, None]
    c = sec.centre_height[:, None, None]
    A1_, A5_ = A1[:, None, None], A5[:, None, None]
    Au = uniform(l)[..., None]
    dd = d[..., None]
    p = 2.0 * A1_ * dd * xi + Au + 2.0 * A5_ * xi  # per unit chord and vertical depth
    wgt = wl[..., None] * dd * wx  # dl dz
    z = dd * xi
    y = c + z / ct
    ll = l[..., None]
    wp = wgt * p
    P = np.sum(wp, axis=(1, 2))
    b_z = a_x = None
    if report or not exact:  # the point of action B: reported, and the one direction where not exact
        safeP = np.where(P > 0, P, 1.0)
        b_z = np.sum(wp * z, axis=(1, 2)) / safeP
        a_x = np.sum(np.sum(wp, axis=2) * l, axis=1) / safeP
    kk, V, b, om = (np.asarray(x, float)[:, None, None] for x in (k, speed, sweep, omega))
    if exact:
        vt, vu = slip(kk, V, b, om, ll, y)
    else:  # one direction, that of the slip at the centroid B
        yB = sec.centre_height + b_z / np.cos(sec.tilt)
        vt, vu = slip(k, speed, sweep, omega, a_x, yB)
        vt, vu = vt[:, None, None] + 0.0 * y, vu[:, None, None] + 0.0 * y
    et, eu = _unit(vt, vu)
    sd, cd = np.sin(delta)[:, None, None], np.cos(delta)[:, None, None]
    tang = sd * p + adhesion[:, None, None] / ct  # friction and adhesion per dl dz
    if shear_K > 0:
        sh = lambda a: np.asarray(a, float)[:, None, None]  # noqa: E731
        j = slip_displacement(ll, y, sh(sec.radius), c, sh(l0), sh(l1), kk, V, b, om)
        tang = tang * mobilised_fraction(j, shear_K)
    fn = -cd[:, 0, 0] * P
    wt = wgt * tang
    ft = np.sum(wt * et, axis=(1, 2))
    wu = np.sum(wt * eu, axis=2)  # (S, Nl): l is constant over an element's depth
    fu = np.sum(wu, axis=1)
    torque = -np.sum(wu * l, axis=1) - np.sum(wt * y * et, axis=(1, 2))
    F = fn[:, None] * n + ft[:, None] * t + fu[:, None] * u
    return {"F": F, "torque": torque, "P": P, "b_z": b_z, "a_x": a_x}
