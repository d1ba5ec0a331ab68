"""Angle of repose of a DEM heap from its particles, by a straight-line fit to the surface profile.

The paper's calibration test (Khosravani et al. 2023, section 2.3): soil lifted out of a 100 mm pipe
onto a 200 mm tray forms a heap; its static angle was read with a digital level (29 deg measured) and
the simulated angles of Table 3 were used to choose e and mu_r. A simulated heap is rough on the scale
of a particle, so a single point or a single line is noisy; the measure here fits each azimuthal
sector's flank and reports the mean with its spread.

Method
------
1. Horizontal distance rho and azimuth phi of each particle centre from the tray axis. Particles
   beyond the tray radius R (spilt over the rim) are ignored.
2. **Surface profile.** The flank between ``r_min`` and ``r_max`` is cut into ``n_sectors`` equal
   azimuthal sectors and radial bins of width w (default one particle diameter, 2 x the median radius).
   In each (sector, bin) the particle whose top z_i + r_i is highest gives one profile point,
   (rho_i, z_i + r_i), taken at that particle's own rho (not the bin centre, so that where the top
   particle sits inside its bin does not tilt the profile).
3. **Fit.** Per sector, least squares z = a + b rho over its profile points (at least ``min_points``);
   the sector's angle is theta = atan(-b) (positive for a heap falling outward).
4. **Radial limits** (choice): ``r_min = 0.2 R`` leaves out the rounded top of the heap and
   ``r_max = 0.9 R`` the foot, where the surface rolls over the tray's rim; both are parameters.
5. **Report**: the mean over sectors and their standard deviation (ddof 1). Over several random fills
   :func:`repose_summary` gives the mean of the fills' means, the within-fill spread over sectors, the
   spread between fills and the standard error of the mean. A single heap moves by degrees with the
   fill and the fit window (DEM spec, scenario 3): compare calibration trials by their means and
   standard errors, not by one heap.

Angles are in radians inside; ``*_deg`` properties give degrees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from discforce.config.constants import DEFAULT_N_SECTORS, DEFAULT_R_MIN_FRACTION, DEFAULT_R_MAX_FRACTION, DEFAULT_MIN_POINTS  # noqa: F401  (re-exported)

__all__ = [
    "HeapAngle",
    "ReposeSummary",
    "surface_profile",
    "heap_angle",
    "repose_summary",
    "DEFAULT_N_SECTORS",
    "DEFAULT_R_MIN_FRACTION",
    "DEFAULT_R_MAX_FRACTION",
    "DEFAULT_MIN_POINTS",
]



@dataclass(frozen=True)
class HeapAngle:
    """Angle of repose of one heap: per-sector angles (rad, NaN where a sector had too few points),
    their mean and standard deviation, the fit limits and bin width (m), and each sector's rms residual
    of the fit (m)."""

    sector_angles: tuple[float, ...]
    mean: float
    sd: float
    r_min: float
    r_max: float
    bin_width: float
    residual_rms: tuple[float, ...]

    @property
    def mean_deg(self) -> float:
        return math.degrees(self.mean)

    @property
    def sd_deg(self) -> float:
        return math.degrees(self.sd)

    @property
    def sector_deg(self) -> tuple[float, ...]:
        return tuple(math.degrees(a) for a in self.sector_angles)

    @property
    def n_fitted(self) -> int:
        return sum(1 for a in self.sector_angles if math.isfinite(a))


@dataclass(frozen=True)
class ReposeSummary:
    """Several heaps (random fills) of one parameter set: mean angle (rad), spread over sectors within a
    fill (pooled sd), spread between the fills' means (sd, NaN for one fill), standard error of the mean
    (between-fill sd / sqrt(n); with one fill the sector sd / sqrt(sectors), which assumes independent
    sectors and is optimistic), number of fills."""

    mean: float
    sd_sectors: float
    sd_fills: float
    se: float
    n_fills: int

    @property
    def mean_deg(self) -> float:
        return math.degrees(self.mean)

    @property
    def sd_sectors_deg(self) -> float:
        return math.degrees(self.sd_sectors)

    @property
    def sd_fills_deg(self) -> float:
        return math.degrees(self.sd_fills)

    @property
    def se_deg(self) -> float:
        return math.degrees(self.se)


def _polar(positions: np.ndarray, centre: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    dx = positions[:, 0] - float(centre[0])
    dy = positions[:, 1] - float(centre[1])
    return np.hypot(dx, dy), np.mod(np.arctan2(dy, dx), 2.0 * math.pi)


def surface_profile(positions: np.ndarray, radius: np.ndarray | float, *, r_min: float, r_max: float,
                    bin_width: float, n_sectors: int = DEFAULT_N_SECTORS,
                    centre: Sequence[float] = (0.0, 0.0)) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per sector, the profile points (rho, z_top) between r_min and r_max (method steps 1-2),
    sorted by rho."""
    pos = np.asarray(positions, dtype=float)
    if pos.ndim != 2 or pos.shape[1] != 3:
        raise ValueError(f"positions must have shape (N, 3), got {pos.shape}")
    rad = np.broadcast_to(np.asarray(radius, dtype=float), (pos.shape[0],))
    if not (0.0 <= r_min < r_max and bin_width > 0.0 and n_sectors >= 1):
        raise ValueError(f"need 0 <= r_min < r_max, bin_width > 0, n_sectors >= 1 "
                         f"(got {r_min!r}, {r_max!r}, {bin_width!r}, {n_sectors!r})")
    rho, phi = _polar(pos, centre)
    top = pos[:, 2] + rad
    sel = (rho >= r_min) & (rho < r_max)
    rho, phi, top = rho[sel], phi[sel], top[sel]
    n_bins = int(math.ceil((r_max - r_min) / bin_width))
    sector = np.minimum((phi * (n_sectors / (2.0 * math.pi))).astype(np.int64), n_sectors - 1)
    rbin = np.minimum(((rho - r_min) / bin_width).astype(np.int64), n_bins - 1)
    key = sector * n_bins + rbin
    order = np.lexsort((top, key))  # by key, then by top: the last of each key is its highest particle
    key_sorted = key[order]
    last = np.flatnonzero(np.r_[key_sorted[1:] != key_sorted[:-1], True]) if key.size else np.array([], int)
    best = order[last]
    out: list[tuple[np.ndarray, np.ndarray]] = []
    for s in range(n_sectors):
        mine = best[sector[best] == s]
        mine = mine[np.argsort(rho[mine], kind="stable")]
        out.append((rho[mine], top[mine]))
    return out


def heap_angle(positions: np.ndarray, radius: np.ndarray | float, *, tray_radius: float = 0.1,
               centre: Sequence[float] = (0.0, 0.0), n_sectors: int = DEFAULT_N_SECTORS,
               r_min: float | None = None, r_max: float | None = None, bin_width: float | None = None,
               min_points: int = DEFAULT_MIN_POINTS) -> HeapAngle:
    """The angle of repose of a heap on a tray of radius R (m) centred at ``centre`` (x, y) (m).

    positions (N, 3) and radius (N,) or one value (m). Defaults: r_min = 0.2 R, r_max = 0.9 R, bin width
    one particle diameter (2 x median radius), 8 sectors. Raises ValueError when no sector can be fitted.
    """
    pos = np.asarray(positions, dtype=float)
    rad = np.broadcast_to(np.asarray(radius, dtype=float), (pos.shape[0],)) if pos.ndim == 2 else None
    if rad is None or pos.shape[0] == 0:
        raise ValueError("no particles: positions must be a non-empty (N, 3) array")
    r_lo = DEFAULT_R_MIN_FRACTION * tray_radius if r_min is None else float(r_min)
    r_hi = DEFAULT_R_MAX_FRACTION * tray_radius if r_max is None else float(r_max)
    if r_hi > tray_radius:
        raise ValueError(f"r_max = {r_hi!r} m lies beyond the tray radius {tray_radius!r} m")
    w = 2.0 * float(np.median(rad)) if bin_width is None else float(bin_width)
    profile = surface_profile(pos, rad, r_min=r_lo, r_max=r_hi, bin_width=w, n_sectors=n_sectors,
                              centre=centre)
    angles, resid = [], []
    for rho, z in profile:
        if rho.size < max(2, min_points):
            angles.append(math.nan)
            resid.append(math.nan)
            continue
        b, a = np.polyfit(rho, z, 1)
        angles.append(math.atan(-b))
        resid.append(float(np.sqrt(np.mean((z - (a + b * rho)) ** 2))))
    good = np.array([a for a in angles if math.isfinite(a)])
    if good.size == 0:
        raise ValueError(f"no sector has {min_points} profile points between {r_lo:g} and {r_hi:g} m: "
                         "is the heap on the tray, and are the limits and the tray radius right?")
    return HeapAngle(sector_angles=tuple(angles), mean=float(good.mean()),
                     sd=float(good.std(ddof=1)) if good.size > 1 else math.nan,
                     r_min=r_lo, r_max=r_hi, bin_width=w, residual_rms=tuple(resid))


def repose_summary(heaps: Sequence[HeapAngle]) -> ReposeSummary:
    """Combine several heaps (random fills) of one parameter set (method step 5)."""
    if not heaps:
        raise ValueError("no heaps to summarise")
    means = np.array([h.mean for h in heaps])
    sds = np.array([h.sd for h in heaps])
    sd_sectors = float(np.sqrt(np.nanmean(sds ** 2))) if np.any(np.isfinite(sds)) else math.nan
    n = len(heaps)
    if n > 1:
        sd_fills = float(means.std(ddof=1))
        se = sd_fills / math.sqrt(n)
    else:
        sd_fills = math.nan
        se = sd_sectors / math.sqrt(max(1, heaps[0].n_fitted))
    return ReposeSummary(mean=float(means.mean()), sd_sectors=sd_sectors, sd_fills=sd_fills, se=se,
                         n_fills=n)
