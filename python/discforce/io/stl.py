"""STL import through trimesh (binary and ASCII), for bodies given as meshes."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from discforce.errors import ConfigError

__all__ = ["read_stl"]


def read_stl(path: str | Path, scale: float = 1.0, *, field: str = "stl") -> tuple[np.ndarray, np.ndarray]:
    """Vertices (M, 3) in m (the file's units times ``scale``) and triangles (K, 3) of an STL file, shared
    corners merged. ``field`` names the config field in the error of a missing or unreadable file."""
    import trimesh

    p = Path(path)
    if not p.is_file():
        raise ConfigError(field, str(p), "no such file")
    try:
        mesh = trimesh.load_mesh(p, file_type="stl", process=False)
    except Exception as exc:  # trimesh raises a variety of parser errors for a damaged file
        raise ConfigError(field, str(p), f"not a readable STL file ({type(exc).__name__})") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise ConfigError(field, str(p), "not a readable STL file (no triangles)")
    mesh.merge_vertices(digits_vertex=12)
    return np.asarray(mesh.vertices, dtype=float) * scale, np.asarray(mesh.faces, dtype=np.int64)
