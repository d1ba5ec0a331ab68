"""Soil heaped ahead of the face, as a surcharge on the failure zone (full mode).

The paper puts its draught error at 90 deg sweep down to "the high amount of soil accumulated in front
of the disc" (section 3). Here the heap follows from the disc's motion and the soil's angle of repose
phi_r (29 deg measured, section 2.3), with no parameter of its own:

* **Supply.** The face advances at V sin(beta) cos(alpha_t) along its normal, so per unit chord it lifts
  V sin(beta) d_i(l) of soil per unit time (d_i / cos(alpha_t) of in-plane depth).
* **Transport.** The heap is pushed along the face's normal but not dragged along the trace: relative
  to the disc it moves along -t at V cos(beta) and leaves past the trailing end. In steady state its
  cross-section at l carries what the active face ahead of l has lifted:
  A_h(l) = tan(beta) * integral from l to l_1 of d_i dl'.
* **Shape.** A heap at its angle of repose against a face leaning back by alpha_t has the section
  H^2 (cot(phi_r) - tan(alpha_t)) / 2 for a height H up the face; its height at the line where the face
  meets the ground is H_0 = H (1 - tan(alpha_t) tan(phi_r)), and its surface falls at phi_r ahead.
* **Spill.** Soil cannot stand higher than the repose slopes from the ends of the chord allow:
  H_0 <= (L/2 - |l|) tan(phi_r). At sweep 90 deg (no transport) the heap is at this bound.

The surcharge on element l is the heap's weight per unit area averaged over its failure zone, of
forward extent f = m d_i: q(l) = gamma * mean of max(0, H_0 - e tan(phi_r)) over 0 <= e <= f (the heap is
taken at the bulk unit weight gamma, an upper estimate for loosened soil). It enters the element's
force as q N_q d_i (eq. 3), acting at d_i / 2.
"""

from __future__ import annotations

import numpy as np


def heap_height(A_h, chord, l, tilt, repose):
    """H_0(l): the heap's height at the face's ground line, from its section A_h and the spill bound."""
    tr = np.tan(repose)
    ta = np.tan(tilt)
    spread = np.maximum(1.0 / tr - ta, 1e-9)
    H = np.sqrt(2.0 * np.maximum(A_h, 0.0) / spread)
    H0 = H * np.maximum(1.0 - ta * tr, 0.0)
    cap = np.maximum(0.5 * chord - np.abs(l), 0.0) * tr
    return np.minimum(H0, cap)


def mean_heap_over_zone(H0, f, repose):
    """Mean of max(0, H_0 - e tan(phi_r)) over 0 <= e <= f."""
    tr = np.tan(repose)
    reach = H0 / tr  # where the heap's surface meets the ground
    full = H0 - 0.5 * f * tr
    with np.errstate(divide="ignore", invalid="ignore"):
        partial = np.where(f > 0, H0 * H0 / (2.0 * tr * np.where(f > 0, f, 1.0)), H0)
    return np.where(f <= reach, full, partial)


def heap_surcharge(sec, l, l1, sweep, unit_weight, repose, m):
    """q(l) (Pa) at chord nodes l (S, N) for the active part ending at l1 (S,).

    sec: :class:`disc_geometry.Sections`; m: the rupture ratio f/d per setting (S,).
    """
    ct = np.cos(sec.tilt)[:, None]
    # integral of d_i from l to l1 = cos(alpha_t) * in-plane area between them
    lifted = ct * sec.area_between(l, np.broadcast_to(l1[:, None], l.shape))
    with np.errstate(over="ignore"):
        A_h = np.tan(sweep)[:, None] * lifted
    H0 = heap_height(A_h, sec.chord[:, None], l, sec.tilt[:, None], repose[:, None])
    f = m[:, None] * sec.depth_at(l)
    return unit_weight[:, None] * mean_heap_over_zone(H0, f, repose[:, None])
