"""The working face's pressure over chord position and depth as a picture (PNG) and a table (CSV).

One drawing for both models: the analytical face (:func:`discforce.analytical.face_map.face_pressure_map`)
and the DEM's (``examples/disc_parts.py --map``), apart or one above the other on one colour scale
(:func:`draw_pair`), and the few numbers that say where the push sits (:func:`summary`). Cells are given
by their edges along the trace (m, from below the axle, + towards the leading end) and in vertical depth
below the surface (m).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

DEEP = 0.04  # m: "deep" in :func:`summary`, the lower 27 mm of the paper's 67 mm working depth


def cell_area(l_edges, depth_edges, u_z: float) -> np.ndarray:
    """Each cell's area in the disc plane (m^2): dl dz / u_z, u_z = cos(tilt) the vertical part of the
    plane's up-slope direction (a cell's depth range is a longer stretch of the tilted plane)."""
    return np.diff(np.asarray(l_edges, float))[:, None] * np.diff(np.asarray(depth_edges, float))[None, :] / u_z


def summary(pressure, l_edges, depth_edges, u_z: float, deep: float = DEEP) -> dict:
    """Where the face's push sits, from a map of mean pressures (Pa) per cell.

    A cell's force is its pressure times its area in the disc plane (:func:`cell_area`). Returns
    ``force_N`` (their sum), ``peak_kPa`` and the centre of its cell (``peak_l_m``, ``peak_depth_m``),
    and the shares of the force (0..1) in the cells whose centre lies deeper than ``deep``
    (``deep_share``), behind the axle (l < 0, ``behind_share``) and above the surface (``above_share``).
    A map without push gives NaN shares."""
    p = np.asarray(pressure, float)
    l_edges, depth_edges = np.asarray(l_edges, float), np.asarray(depth_edges, float)
    if p.shape != (len(l_edges) - 1, len(depth_edges) - 1):
        raise ValueError(f"pressure has shape {p.shape}, the edges give {(len(l_edges) - 1, len(depth_edges) - 1)}")
    lc, dc = 0.5 * (l_edges[1:] + l_edges[:-1]), 0.5 * (depth_edges[1:] + depth_edges[:-1])
    f = p * cell_area(l_edges, depth_edges, u_z)
    total = float(f.sum())
    i, j = np.unravel_index(int(np.argmax(p)), p.shape)

    def share(mask):
        return float(f[mask].sum() / total) if total > 0 else float("nan")

    L, D = np.meshgrid(lc, dc, indexing="ij")
    return {"force_N": total, "peak_kPa": float(p[i, j] / 1e3), "peak_l_m": float(lc[i]),
            "peak_depth_m": float(dc[j]), "deep_share": share(D > deep), "behind_share": share(L < 0),
            "above_share": share(D < 0), "deep_m": deep}


def summary_text(s: dict) -> str:
    """One line of :func:`summary`'s numbers."""
    return (f"peak {s['peak_kPa']:.0f} kPa at {round(1e3 * s['peak_l_m']):+d} mm, "
            f"{1e3 * s['peak_depth_m']:.0f} mm deep; "
            f"of its {s['force_N']:.0f} N: {100 * s['deep_share']:.0f} % deeper than {1e3 * s['deep_m']:.0f} mm, "
            f"{100 * s['behind_share']:.0f} % behind the axle, {100 * s['above_share']:.0f} % above the surface")


def write_csv(path: Path, pressure, l_edges, depth_edges) -> None:
    """Rows l_mm, depth_mm (the cell's centre), pressure_kPa."""
    lc, dc = 0.5 * (l_edges[1:] + l_edges[:-1]), 0.5 * (depth_edges[1:] + depth_edges[:-1])
    rows = [f"{1e3 * a:.1f},{1e3 * b:.1f},{1e-3 * pressure[i, j]:.4g}" for i, a in enumerate(lc)
            for j, b in enumerate(dc)]
    Path(path).write_text("l_mm,depth_mm,pressure_kPa\n" + "\n".join(rows) + "\n")


def save(path: Path, pressure, l_edges, depth_edges, title: str, radius: float, depth: float, u_z: float,
         point: tuple[float, float] | None = None) -> Path:
    """:func:`draw` into ``path`` and :func:`write_csv` beside it (same name, .csv); returns the CSV's path."""
    path = Path(path)
    draw(path, pressure, l_edges, depth_edges, title, radius, depth, u_z, point)
    csv = path.with_suffix(".csv")
    write_csv(csv, pressure, l_edges, depth_edges)
    return csv


def _panel(ax, pressure, l_edges, depth_edges, title, radius, depth, u_z, point, vmax=None):
    mesh = ax.pcolormesh(1e3 * l_edges, 1e3 * depth_edges, 1e-3 * np.asarray(pressure).T, cmap="viridis",
                         shading="flat", vmin=0.0 if vmax is not None else None, vmax=vmax)
    l = np.linspace(-radius, radius, 200)
    ax.plot(1e3 * l, 1e3 * (depth - (radius - np.sqrt(radius**2 - l**2)) * u_z), "w-", lw=1, label="rim")
    ax.axhline(0.0, color="w", ls="--", lw=0.8, label="bed surface")
    ax.axvline(0.0, color="w", ls=":", lw=0.8, label="below the axle")
    if point is not None:
        ax.plot(1e3 * point[0], 1e3 * point[1], "r+", ms=12, mew=2, label="point of action (a_x, b_z)")
    ax.set_ylim(1e3 * depth_edges[-1], 1e3 * depth_edges[0])
    ax.set_xlabel("along the trace from below the axle (mm, + towards the leading end)")
    ax.set_ylabel("depth (mm)")
    ax.set_title(title, fontsize=10)
    ax.legend(loc="lower left", fontsize=7, framealpha=0.5)
    return mesh


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def draw(path: Path, pressure, l_edges, depth_edges, title: str, radius: float, depth: float, u_z: float,
         point: tuple[float, float] | None = None) -> None:
    """pressure (Pa) per cell, with the rim (its lowest point at ``depth``; u_z, the vertical part of the
    disc plane's up-slope direction, cos(tilt), turns the rim's rise in the plane into depth), the
    surface, the axle's plane and the point of action (a_x, b_z), if given, all in m."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 3.6))
    mesh = _panel(ax, pressure, l_edges, depth_edges, title, radius, depth, u_z, point)
    fig.colorbar(mesh, ax=ax, label="pressure on the face (kPa)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def draw_pair(path: Path, maps, titles, l_edges, depth_edges, radius: float, depth: float, u_z: float,
              points=(None, None)) -> None:
    """Two maps of the same cells one above the other on one colour scale (0 to the larger peak), e.g.
    the DEM's and the model's at the same setting and spin; otherwise as :func:`draw`."""
    plt = _pyplot()
    vmax = max(1e-3 * float(np.max(m)) for m in maps) or 1.0
    fig, axes = plt.subplots(2, 1, figsize=(8, 6.6), sharex=True)
    for ax, m, title, point in zip(axes, maps, titles, points):
        mesh = _panel(ax, m, l_edges, depth_edges, title, radius, depth, u_z, point, vmax=vmax)
    axes[0].set_xlabel("")
    fig.colorbar(mesh, ax=list(axes), label="pressure on the face (kPa)")
    fig.savefig(path, dpi=110)
    plt.close(fig)
