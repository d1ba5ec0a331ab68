"""A bed's packing along the bin: solid fraction and coordination number in slabs across x or y.

A slab is the part of the bed between two planes normal to the axis, from the floor z = -D to the
surface h_s (the bed report's). Its **solid fraction** is the volume of the spheres inside it over its
volume: each sphere counts with the part of it that the two planes cut out, the volume of a spherical
segment, pi (r^2 t - t^3 / 3) between the cut heights t (exact, so that a slab's figure does not jump as
centres cross its faces; along a periodic axis a sphere across the seam counts in both end slabs). The
bulk density is rho_s times it. Its **coordination number** is 2 N_c / N over the particles whose centres
lie in the slab, N_c their particle-particle contacts (each contact counted once for each of its
particles inside the slab, so a contact across a slab face counts half in each).

:func:`seam_flatness` compares the slabs that straddle the seams of a tiled bed with the bed's mean.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["SlabProfile", "slab_profile", "seam_flatness"]


@dataclass(frozen=True)
class SlabProfile:
    """Slab edges [m] along ``axis`` (0: x, 1: y), solid fraction and coordination number per slab."""

    axis: int
    edges: np.ndarray
    solid_fraction: np.ndarray
    coordination: np.ndarray

    @property
    def centres(self) -> np.ndarray:
        return 0.5 * (self.edges[:-1] + self.edges[1:])


def _segment_volume(r: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Volume of the part of spheres of radius r between heights lo < hi measured from their centres."""
    a, b = np.clip(lo, -r, r), np.clip(hi, -r, r)
    F = lambda t: r * r * t - t ** 3 / 3.0  # noqa: E731  (antiderivative of r^2 - t^2)
    return np.pi * np.maximum(F(b) - F(a), 0.0)


def slab_profile(positions: np.ndarray, radii: np.ndarray, contact_a: np.ndarray, contact_b: np.ndarray,
                 ids: np.ndarray, axis: int, edges: np.ndarray, cross_width: float, depth: float,
                 surface: float, period: float | None = None) -> SlabProfile:
    """The slabs' solid fraction and coordination number (module notes).

    ``contact_a``, ``contact_b``: the particle ids of each particle-particle contact; ``cross_width``: the
    bed's extent across the axis (its width for slabs along x); ``period``: the axis' period for a
    periodic bed (images one period either side are counted).
    """
    p = np.asarray(positions, dtype=float)
    r = np.asarray(radii, dtype=float)
    edges = np.asarray(edges, dtype=float)
    c = p[:, axis]
    shifts = (0.0,) if period is None else (-period, 0.0, period)
    volume = np.zeros(edges.size - 1)
    for k in range(edges.size - 1):
        for s in shifts:
            volume[k] += _segment_volume(r, edges[k] - (c + s), edges[k + 1] - (c + s)).sum()
    slab_volume = np.diff(edges) * cross_width * (surface + depth)
    # coordination: contacts per particle of the slab, by the slab of each centre
    if period is not None:  # slabs may start below 0: a centre counts in the slab of its image
        c = np.where(c >= edges[-1], c - period, np.where(c < edges[0], c + period, c))
    inside = np.searchsorted(edges, c, side="right") - 1
    n_slab = np.bincount(inside[(inside >= 0) & (inside < edges.size - 1)], minlength=edges.size - 1)
    slab_of = dict(zip(np.asarray(ids).tolist(), inside.tolist()))
    ends = np.array([slab_of[int(i)] for i in np.concatenate([contact_a, contact_b])], dtype=np.int64)
    ends = ends[(ends >= 0) & (ends < edges.size - 1)]
    n_c = np.bincount(ends, minlength=edges.size - 1)
    coord = np.where(n_slab > 0, n_c / np.maximum(n_slab, 1), np.nan)
    return SlabProfile(axis, edges, volume / slab_volume, coord)


def seam_flatness(profile: SlabProfile, seams: np.ndarray) -> dict[str, float]:
    """Largest relative deviation from the bed's mean of the slabs that contain a seam, for the solid
    fraction and the coordination number, and the same over all slabs (the packing's own scatter)."""
    seams = np.asarray(seams, dtype=float)
    k = np.unique(np.clip(np.searchsorted(profile.edges, seams, side="right") - 1, 0,
                          profile.solid_fraction.size - 1))
    out: dict[str, float] = {}
    for name, v in (("solid_fraction", profile.solid_fraction), ("coordination", profile.coordination)):
        mean = float(np.nanmean(v))
        dev = np.abs(v / mean - 1.0)
        out[f"{name}_mean"] = mean
        out[f"{name}_seam_max_dev"] = float(np.nanmax(dev[k]))
        out[f"{name}_all_max_dev"] = float(np.nanmax(dev))
    return out
