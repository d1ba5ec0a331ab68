"""Shear mobilised by slip displacement over the face (full mode, Janosi and Hanamoto 1961).

Coulomb friction at full strength for any slip makes the face's friction switch direction wherever the
slip velocity changes sign, and a turning disc near free rolling has such a line across its face: there
the paper's forces swing with the rpm. Soil does not behave so: its shear stress on a tool or a wheel
grows with the slip *displacement* j and reaches its limit over a few millimetres to centimetres. The
rolling-contact models of terramechanics (Wong and Reece 1967; Wong, *Theory of Ground Vehicles*, 2008,
ch. 2) use Janosi and Hanamoto's law

    tau = tau_max (1 - exp(-j / K)),        tau_max = c_a + sigma tan(delta),

with K the shear deformation modulus, of the order of 10 mm for sandy soils. It is an option
(``Options.shear_deformation``), off by default: the wide-blade theory's factors assume friction at full
strength, and no value of K for the paper's soil is known.

Slip displacement. The soil in contact with the face entered the contact at its boundary (the rim,
where the failure surface starts, the soil surface, or the ends of the active part) and has since
moved relative to the disc with the slip velocity of :mod:`slip`, which over the disc plane is a rigid
rotation at Omega about the point X* = (l*, y*) = (-k/Omega, V cos(beta)/Omega) (l along the trace, y
below the centre). Its path is the circle about X* through X, so j = R (theta - theta_entry): R the
distance from X*, theta_entry the angle at which the circle, followed backwards, last crossed the
boundary of the contact region. For a disc that does not turn the paths are straight lines along the
(uniform) slip, and j is the distance back to the boundary.
"""

from __future__ import annotations

import numpy as np

TWO_PI = 2.0 * np.pi


def _region_ok(l, y, r, c, l0, l1, tol):
    return (y >= c - tol) & (l >= l0 - tol) & (l <= l1 + tol) & (l * l + y * y <= (r + tol) ** 2)


def slip_displacement(l, y, r, c, l0, l1, k, speed, sweep, omega):
    """j (m) at face points (l, y) of the contact region {y > c, l0 < l < l1, l^2 + y^2 < r^2}.

    Arrays broadcast; r, c, l0, l1, k, speed, sweep, omega per setting (already shaped to broadcast).
    """
    l, y, r, c, l0, l1, k, V, b, om = np.broadcast_arrays(*(np.asarray(a, float) for a in
                                                            (l, y, r, c, l0, l1, k, speed, sweep, omega)))
    tol = 1e-9 * r
    vt, vu = om * y - V * np.cos(b), k + om * l
    turning = np.abs(om) * r > 1e-3 * np.maximum(np.hypot(V * np.cos(b), k), 1e-12)
    j = np.full(l.shape, np.inf)

    # --- straight paths (no spin): back along the slip direction, in (l, y): (v_t, -v_u)
    wl, wy = vt, -vu
    wn = np.hypot(wl, wy)
    wl, wy = wl / np.where(wn > 0, wn, 1.0), wy / np.where(wn > 0, wn, 1.0)
    xw = l * wl + y * wy
    s_rim = xw + np.sqrt(np.maximum(xw * xw - (l * l + y * y) + r * r, 0.0))
    cands = [s_rim]
    with np.errstate(divide="ignore", invalid="ignore"):
        cands.append(np.where(wy > 0, (y - c) / wy, np.inf))  # back up to the surface y = c
        cands.append(np.where(wl > 0, (l - l0) / wl, np.inf))  # back to l = l0
        cands.append(np.where(wl < 0, (l - l1) / wl, np.inf))  # back to l = l1
    straight = np.min(np.stack([np.where(s >= 0, s, np.inf) for s in cands]), axis=0)
    j = np.where(~turning, straight, j)

    # --- circular paths about X* (spin): angle theta = atan2(l - l*, y - y*) grows at Omega
    with np.errstate(divide="ignore", invalid="ignore"):
        ls, ys = -k / om, V * np.cos(b) / om
    dl, dy = l - ls, y - ys
    R = np.hypot(dl, dy)
    theta = np.arctan2(dl, dy)
    back = []  # backward angular distances to each boundary crossing

    def add(th, ok):
        th_l, th_y = ls + R * np.sin(th), ys + R * np.cos(th)
        valid = ok & _region_ok(th_l, th_y, r, c, l0, l1, 1e-7 * r)
        d = np.where(om > 0, theta - th, th - theta) % TWO_PI
        back.append(np.where(valid & (d > 1e-12), d, np.inf))

    with np.errstate(divide="ignore", invalid="ignore"):
        # rim: l* sin(th) + y* cos(th) = (r^2 - R^2 - D^2) / (2 R) = D cos(th - th_c)
        D = np.hypot(ls, ys)
        kap = (r * r - R * R - D * D) / (2.0 * R * np.where(D > 0, D, 1.0))
        okr = np.abs(kap) <= 1.0
        th_c = np.arctan2(ls, ys)
        a = np.arccos(np.clip(kap, -1, 1))
        add(th_c + a, okr)
        add(th_c - a, okr)
        # surface y = c: y* + R cos(th) = c
        cs = (c - ys) / R
        oks = np.abs(cs) <= 1.0
        a = np.arccos(np.clip(cs, -1, 1))
        add(a, oks)
        add(-a, oks)
        # ends l = l0, l = l1: l* + R sin(th) = l_end
        for le in (l0, l1):
            sn = (le - ls) / R
            oke = np.abs(sn) <= 1.0
            a = np.arcsin(np.clip(sn, -1, 1))
            add(a, oke)
            add(np.pi - a, oke)
    circ = R * np.min(np.stack(back), axis=0)
    return np.where(turning, circ, j)


def mobilised_fraction(j, K):
    """1 - exp(-j / K) (Janosi and Hanamoto 1961); 1 where K = 0 (full Coulomb friction)."""
    if K <= 0:
        return np.ones_like(j)
    return 1.0 - np.exp(-np.asarray(j) / K)
