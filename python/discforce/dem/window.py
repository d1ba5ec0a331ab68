"""The window of computed particles that travels with the disc (DEM spec: computing only what moves).

Most of a soil bin is at rest: soil the disc has not reached, and soil it has long passed. The window
computes only a box around the disc; the rest of the bed is *frozen* (the engine's frozen particles:
not integrated, no frozen-frozen pair searched or computed, but each still pushes on the computed
particles and on the disc with its full contact law and contact history, so the frozen soil is the
window's rough, compliant wall).

The box
-------
The disc's *core* is its part below ``surface + depth`` (the footprint, plus the height up to which it
heaps soil in front of and beside it), from the same polar sampling of its faces as the footprint of
:func:`~discforce.dem.scenarios.disc_run.plan_run` (or an STL disc's vertices). The box spans, in x
relative to the disc centre, from the core's trailing edge less ``behind`` to its leading edge plus
``ahead``; in y, the core's extent plus ``sides`` on each side; in z, from the core's lowest point less
``below`` upward without limit. The margins' defaults come from the working depth and the particle
size (:class:`~discforce.config.dem.TravellingWindow`). The box moves with the disc's x (the disc is
towed along x at a constant y and depth).

Decisions
---------
At the start of the run stage every particle outside the box is frozen (the prepared bed is at rest:
its relaxation ended on the rest criterion). Then, every ``update_every`` force rows (the disc travel
``update_travel``, rounded to whole rows), from the state at that boundary alone:

* **wake**: every frozen particle whose centre is inside the box becomes active. The box's leading
  edge is ``ahead`` in front of the core, and it advances only ``update_travel`` between two updates,
  so soil wakes at least ``ahead - update_travel`` before the disc's core reaches it;
* **freeze**: an active particle whose centre is outside the box and whose speed has been below
  ``rest_speed`` at ``rest_updates`` consecutive updates (``rest_time``, rounded up to whole updates,
  at least one) is frozen; its count restarts whenever it is faster. Particles in the box never freeze.

The counts of the active particles outside the box (those not zero) are the window's only memory: they
are kept in the run state (by particle id) with every checkpoint, and the frozen flags in the engine's
checkpoint, so a resumed run takes the same decisions at the same steps. A box that holds the whole bin
at every update freezes nothing, and the run is then bitwise the run without a window.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any, Mapping

import numpy as np

__all__ = ["WindowBox", "WindowPlan", "plan_window", "window_decisions", "engine_has_frozen_particles"]


@dataclass(frozen=True)
class WindowBox:
    """x range relative to the disc centre's x, absolute y range and floor (m)."""

    x: tuple[float, float]
    y: tuple[float, float]
    z_min: float

    def inside(self, positions: np.ndarray, x_disc: float) -> np.ndarray:
        """Mask of the centres inside the box when the disc centre is at ``x_disc``."""
        p = np.asarray(positions, dtype=float)
        dx = p[:, 0] - x_disc
        return ((dx >= self.x[0]) & (dx <= self.x[1]) & (p[:, 1] >= self.y[0]) & (p[:, 1] <= self.y[1])
                & (p[:, 2] >= self.z_min))


@dataclass(frozen=True)
class WindowPlan:
    """The window of a run, fixed when the disc is placed (recomputed identically on resume)."""

    box: WindowBox
    margins: Mapping[str, float]  # ahead, behind, sides, below (m)
    update_every: int  # force rows between two updates
    rest_updates: int  # consecutive slow updates before a particle outside the box freezes
    rest_speed: float  # m/s

    def record(self) -> dict[str, Any]:
        """The window's settings for summary.json."""
        return {"mode": "auto", **{f"{k}_m": float(v) for k, v in self.margins.items()},
                "box_x_m": list(self.box.x), "box_y_m": list(self.box.y), "box_z_min_m": self.box.z_min,
                "update_every_rows": self.update_every, "rest_updates": self.rest_updates,
                "rest_speed_m_s": self.rest_speed}

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def plan_window(window, core_rel: np.ndarray, z_c: float, y_c: float, surface: float, depth: float,
                particle_diameter: float, speed: float, row_time: float) -> WindowPlan:
    """The box and the update cadence (module notes).

    ``window``: the :class:`~discforce.config.dem.TravellingWindow`; ``core_rel``: points of the disc
    relative to its centre, in the world's axes; ``z_c``, ``y_c``: the centre's height and y; ``row_time``:
    simulated time between two force rows (s)."""
    pts = np.asarray(core_rel, dtype=float)
    core = pts[z_c + pts[:, 2] < surface + depth]
    if core.size == 0:
        core = pts
    m = window.margins(depth, particle_diameter)
    box = WindowBox(x=(float(core[:, 0].min()) - m["behind"], float(core[:, 0].max()) + m["ahead"]),
                    y=(y_c + float(core[:, 1].min()) - m["sides"], y_c + float(core[:, 1].max()) + m["sides"]),
                    z_min=z_c + float(core[:, 2].min()) - m["below"])
    travel = window.update_travel if window.update_travel is not None else 0.25 * particle_diameter
    update_every = max(1, int(round(travel / (speed * row_time))))
    rest_updates = max(1, int(math.ceil(window.rest_time / (update_every * row_time) - 1e-9)))
    return WindowPlan(box, m, update_every, rest_updates, float(window.rest_speed))


def window_decisions(plan: WindowPlan, x_disc: float, ids: np.ndarray, positions: np.ndarray,
                     velocities: np.ndarray, frozen: np.ndarray, rest: Mapping[int, int]
                     ) -> tuple[np.ndarray, np.ndarray, dict[int, int]]:
    """One update (module notes): the indices (engine order) to wake and to freeze, and the new rest
    counts by particle id (only non-zero counts of active particles outside the box are kept)."""
    frozen = np.asarray(frozen, dtype=bool)
    inside = plan.box.inside(positions, x_disc)
    wake = np.flatnonzero(frozen & inside)
    candidates = np.flatnonzero(~frozen & ~inside)
    v = np.asarray(velocities, dtype=float)[candidates]
    slow = np.einsum("ij,ij->i", v, v) < plan.rest_speed * plan.rest_speed
    cand_ids = np.asarray(ids)[candidates]
    counts = np.array([rest.get(int(i), 0) for i in cand_ids], dtype=np.int64) + 1
    counts[~slow] = 0
    ready = counts >= plan.rest_updates
    freeze = candidates[ready]
    keep = ~ready & (counts > 0)
    new_rest = {int(i): int(c) for i, c in zip(cand_ids[keep], counts[keep])}
    return wake, freeze, new_rest


def engine_has_frozen_particles(world) -> bool:
    """Whether the compiled engine offers frozen particles (``set_frozen`` and ``frozen``)."""
    return hasattr(world, "set_frozen") and hasattr(world, "frozen")
