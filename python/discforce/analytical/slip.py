"""Exact kinematics of the soil's slip over the disc, and the active part that follows from it.

Frame as in :mod:`disc_geometry`: trace t, working-face normal n, up-slope u = t x n; a point of the
disc plane is X = l t - y u (l along the trace from the chord's midpoint, y below the centre). The disc
moves at V x and spins at Omega about +n (rolling forward, Omega > 0). With x = cos(beta) t +
sin(beta) cos(alpha_t) n - sin(beta) sin(alpha_t) u and n x X = -l u - y t, the disc point's velocity
is

    v_disc = V x + Omega n x X.

**Soil ahead of the face** moves with the failure wedge: in the vertical plane normal to the trace it
slides along its rupture surface, at rho above the horizontal, at the speed w that keeps it against
the face, w cos(rho - alpha_t) = V sin(beta) cos(alpha_t) (the velocity diagram of the wide-blade
wedge, McKyes 1985, ch. 4). Its velocity relative to the disc point, in the disc plane, is then

    v_t = Omega y - V cos(beta),      v_u = k + Omega l,      k = V sin(beta) sin(rho) / cos(rho - alpha_t),

(k: the soil's slide up the face of a disc that does not turn; at zero tilt k = V_n tan(rho)). At
beta = 90 deg and Omega = 0 this is the wide blade's upward slide, and nothing in it is singular
there: the friction direction is continuous across sweep 90 deg.

**Soil behind the disc** (the furrow wall, the back bevel) does not move: its velocity relative to the
disc is -v_disc, whose in-plane part is the same expression with k replaced by
V sin(beta) sin(alpha_t).

**Active part from the slip (the "slip" rule).** The wide-blade passive force with wall friction
delta (the N factors) assumes that the soil slides *up* the face, so that friction on the soil acts
downward and adds to the passive resistance. Over the chord, v_u = k + Omega l changes sign at
l* = -k/Omega: ahead of it the soil slides up the face and fails in front of it; behind it the
turning disc rises faster than the soil it meets, which it carries rather than fails. The active part
is therefore the chord ahead of l*,

    L_a = L/2 + min(L/2, k/Omega)          (Omega > 0),

the whole chord for a disc that does not turn, and L/2 in the limit of sweep 0 (k -> 0), which are the
limits the paper's Figure 3 and section 2.2.1 describe. It depends on the sweep, the tilt (through k
and rho) and the rotation, as the paper says the measured active part does.
"""

from __future__ import annotations

import numpy as np


def wedge_slide(speed, sweep, tilt, rupture_angle):
    """k = V sin(beta) sin(rho) / cos(rho - alpha_t): the soil's slide up the face of a disc that does not turn."""
    return speed * np.sin(sweep) * np.sin(rupture_angle) / np.cos(rupture_angle - tilt)


def slip(k_u, speed, sweep, omega, l, y):
    """(v_t, v_u): in-plane velocity of the soil relative to the disc at X = l t - y u.

    k_u: the soil's own in-plane slide along u relative to a disc that does not turn
    (:func:`wedge_slide` ahead of the face; V sin(beta) sin(alpha_t) behind it). Arrays broadcast.
    """
    return omega * y - speed * np.cos(sweep), k_u + omega * l


def disc_point_velocity(speed, sweep, tilt, omega, X_t, X_u):
    """(v_t, v_u, v_n): the velocity V x + Omega n x X of the disc point X = X_t t + X_u u relative to
    soil at rest (the furrow wall, the soil ahead of the rim), with x = (cos(beta), -sin(beta) sin(alpha_t),
    sin(beta) cos(alpha_t)) in (t, u, n) and n x X = X_u t - X_t u. Arrays broadcast."""
    return (speed * np.cos(sweep) + omega * X_u, -speed * np.sin(sweep) * np.sin(tilt) - omega * X_t,
            speed * np.sin(sweep) * np.cos(tilt) + 0.0 * X_t)


def rim_entry_arc(sweep, tilt, psi_s):
    """(psi_lo, psi_hi): the submerged rim, |psi| < psi_s, where the travel's in-plane part
    (cos(beta), -sin(beta) sin(alpha_t)) in (t, u) points out of the disc, along e_r = sin(psi) t - cos(psi) u:
    there x.e_r = A sin(psi + psi_0) > 0, psi_0 = atan2(sin(beta) sin(alpha_t), cos(beta)), so that rim
    point advances into the soil and the soil enters over it. Empty (psi_hi = psi_lo) where none does."""
    psi0 = np.arctan2(np.sin(sweep) * np.sin(tilt), np.cos(sweep))
    lo = np.maximum(-psi0, -psi_s)
    return lo, np.maximum(np.minimum(np.pi - psi0, psi_s), lo)


def slip_active_interval(k, omega, chord):
    """(l0, l1): the chord positions where k + Omega l > 0, within [-L/2, L/2] (the slip rule)."""
    half = 0.5 * chord
    k, omega = np.broadcast_arrays(np.asarray(k, float), np.asarray(omega, float))
    with np.errstate(divide="ignore", invalid="ignore"):
        cut = -k / omega
    l0 = np.where(omega > 0, np.maximum(-half, np.minimum(half, cut)), -half)
    l1 = np.where(omega < 0, np.minimum(half, np.maximum(-half, cut)), half)
    return l0, l1
