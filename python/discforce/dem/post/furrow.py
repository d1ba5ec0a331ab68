"""The furrow a disc leaves and the soil it throws: surface profiles across its path, and the
displacement of the surface layer (definitions in :mod:`discforce.dem.scenarios.disc_run`'s notes)."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["furrow_profile", "throw_summary"]


def furrow_profile(positions: np.ndarray, radii: np.ndarray, x_line: float, layout) -> tuple[np.ndarray, np.ndarray]:
    """(y bin centres, surface height) on the line x = x_line (module notes); NaN where a bin is empty."""
    d = 2.0 * layout.r_max
    n = max(1, int(layout.width // d))
    edges = np.linspace(0.0, layout.width, n + 1)
    p = np.asarray(positions)
    sel = np.abs(p[:, 0] - x_line) <= d
    top = p[sel, 2] + np.asarray(radii)[sel]
    iy = np.clip(np.searchsorted(edges, p[sel, 1], side="right") - 1, 0, n - 1)
    z = np.full(n, -np.inf)
    np.maximum.at(z, iy, top)
    z[~np.isfinite(z)] = np.nan
    return 0.5 * (edges[:-1] + edges[1:]), z


def throw_summary(ids0, pos0, radii0, ids1, pos1, surface: float, layout) -> dict[str, Any]:
    """Displacement of the surface layer's particles that moved more than one mean diameter."""
    order0, order1 = np.argsort(ids0), np.argsort(ids1)
    if not np.array_equal(np.asarray(ids0)[order0], np.asarray(ids1)[order1]):
        raise ValueError("particle ids changed during the run")
    p0, p1, r0 = np.asarray(pos0)[order0], np.asarray(pos1)[order1], np.asarray(radii0)[order0]
    threshold = 2.0 * float(r0.mean())
    surface_layer = p0[:, 2] + r0 >= surface - 2.0 * layout.r_max
    dp = p1 - p0
    moved = surface_layer & (np.linalg.norm(dp, axis=1) > threshold)
    out: dict[str, Any] = {"threshold_m": threshold, "surface_particles": int(surface_layer.sum()),
                           "moved": int(moved.sum())}
    if moved.any():
        dy = dp[moved, 1]
        out.update(mean_dy_m=float(dy.mean()), max_abs_dy_m=float(np.abs(dy).max()),
                   mean_abs_dy_m=float(np.abs(dy).mean()), mean_dx_m=float(dp[moved, 0].mean()),
                   max_rise_m=float(dp[moved, 2].max()))
    else:
        out.update(mean_dy_m=0.0, max_abs_dy_m=0.0, mean_abs_dy_m=0.0, mean_dx_m=0.0, max_rise_m=0.0)
    return out
