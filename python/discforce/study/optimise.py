"""The best setting under constraints: from a study's table, or directly over the analytical model.

* **From the table** (:func:`best_in_table`): the finished rows (status ok) that meet every constraint,
  and among them the one with the least (or greatest) objective. The trade-off figure
  (:func:`pareto_figure`) shows every row of the objective against a second force, the feasible ones
  marked, the Pareto front of the feasible rows (none of them is better in both) and the chosen point.
* **Over the model** (:func:`optimise_analytical`): the sweep, tilt and depth axes of the study that
  vary become continuous variables within the study's bounds (the others stay at the table's best
  setting). The grid has done the global search; scipy's SLSQP (constraints as inequalities, bounds
  scaled to [0, 1], finite-difference gradients) refines from each of the table's few best feasible
  settings, and the best feasible end point is kept (the start itself if no step improves on it). A
  deterministic search: the same table gives the same answer.

A constraint is ``"COLUMN OP VALUE"`` with OP one of ``>= <= > <``, e.g. ``"vertical_N >= -200"``;
a column is named as in the table (``draught_N``), and ``draught``, ``vertical``, ``side`` are read as
those forces in N.
"""

from __future__ import annotations

import math
import operator
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from discforce.errors import ConfigError

__all__ = ["Constraint", "parse_constraint", "column_name", "best_in_table", "best_rows", "pareto_front", "pareto_figure",
           "optimise_analytical", "TableChoice", "ModelChoice"]

_OPS: dict[str, Callable[[Any, Any], Any]] = {">=": operator.ge, "<=": operator.le, ">": operator.gt,
                                               "<": operator.lt}
FORCES = ("draught_N", "vertical_N", "side_N", "resultant_N", "torque_Nm", "rpm")
INPUTS = ("sweep_deg", "tilt_deg", "depth_m", "speed_m_s")


def column_name(name: str) -> str:
    n = name.strip()
    return f"{n}_N" if n in ("draught", "vertical", "side", "resultant") else n


@dataclass(frozen=True)
class Constraint:
    column: str
    op: str
    value: float

    def holds(self, x: np.ndarray) -> np.ndarray:
        return _OPS[self.op](x, self.value)

    def margin(self, x: float) -> float:
        """>= 0 when the constraint holds (for scipy's NonlinearConstraint)."""
        return x - self.value if self.op in (">=", ">") else self.value - x

    def __str__(self) -> str:
        return f"{self.column} {self.op} {self.value:g}"


def parse_constraint(text: str) -> Constraint:
    m = re.fullmatch(r"\s*([A-Za-z_][A-Za-z0-9_]*)\s*(>=|<=|>|<)\s*([-+0-9.eE]+)\s*", text)
    if not m:
        raise ConfigError("--subject-to", text, 'expected "COLUMN OP VALUE", e.g. "vertical_N >= -200" '
                          "(OP one of >= <= > <)")
    try:
        value = float(m.group(3))
    except ValueError:
        raise ConfigError("--subject-to", text, f"{m.group(3)!r} is not a number") from None
    return Constraint(column_name(m.group(1)), m.group(2), value)


@dataclass(frozen=True)
class TableChoice:
    row: dict[str, Any]
    feasible: int
    total: int


def _columns(table) -> dict[str, np.ndarray]:
    return {n: np.asarray(table.column(n).to_pylist(), dtype=object) for n in table.column_names}


def _numeric(col: np.ndarray, name: str) -> np.ndarray:
    try:
        return np.array([np.nan if v is None else float(v) for v in col], dtype=float)
    except (TypeError, ValueError):
        raise ConfigError("column", name, "is not numeric") from None


def best_in_table(table, objective: str, constraints: Sequence[Constraint], maximise: bool = False) -> TableChoice:
    """The best finished row under the constraints (module notes)."""
    cols = _columns(table)
    objective = column_name(objective)
    for name in [objective] + [c.column for c in constraints]:
        if name not in cols:
            raise ConfigError("column", name, f"not in the table (columns: {', '.join(sorted(cols))})")
    ok = cols["status"] == "ok"
    y = _numeric(cols[objective], objective)
    feasible = ok & np.isfinite(y)
    for c in constraints:
        x = _numeric(cols[c.column], c.column)
        feasible &= np.isfinite(x) & c.holds(np.nan_to_num(x, nan=0.0))
    if not feasible.any():
        raise ConfigError("--subject-to", ", ".join(map(str, constraints)) or "(none)",
                          f"no finished setting of the {int(ok.sum())} meets every constraint")
    idx = np.flatnonzero(feasible)
    k = idx[np.argmax(y[idx])] if maximise else idx[np.argmin(y[idx])]
    row = {n: cols[n][k] for n in cols}
    return TableChoice(row, int(feasible.sum()), int(ok.sum()))


def best_rows(table, objective: str, constraints: Sequence[Constraint], n: int,
              maximise: bool = False) -> list[dict[str, Any]]:
    """The ``n`` best feasible rows, best first."""
    cols = _columns(table)
    y = _numeric(cols[column_name(objective)], objective)
    feasible = (cols["status"] == "ok") & np.isfinite(y)
    for c in constraints:
        x = _numeric(cols[c.column], c.column)
        feasible &= np.isfinite(x) & c.holds(np.nan_to_num(x, nan=0.0))
    idx = np.flatnonzero(feasible)
    idx = idx[np.argsort(-y[idx] if maximise else y[idx], kind="stable")][:n]
    return [{k: cols[k][i] for k in cols} for i in idx]


def pareto_front(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Indices of the points not dominated when both a and b are minimised, sorted by a."""
    order = np.lexsort((b, a))
    front = []
    best_b = math.inf
    for k in order:
        if b[k] < best_b:
            front.append(k)
            best_b = b[k]
    return np.asarray(front, dtype=int)


def pareto_figure(table, objective: str, against: str, constraints: Sequence[Constraint], chosen: dict[str, Any],
                  path: str | Path, *, against_sense: str = "min") -> Path:
    """Objective against a second column: every row, the feasible ones, their Pareto front and the choice.

    ``against_sense``: "min" (less is better), "max", or "abs" (nearer zero is better, e.g. side force)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = _columns(table)
    objective, against = column_name(objective), column_name(against)
    if against not in cols:
        raise ConfigError("--against", against, "not a column of the table")
    ok = cols["status"] == "ok"
    y = _numeric(cols[objective], objective)
    x = _numeric(cols[against], against)
    feasible = ok & np.isfinite(x) & np.isfinite(y)
    for c in constraints:
        v = _numeric(cols[c.column], c.column)
        feasible &= np.isfinite(v) & c.holds(np.nan_to_num(v, nan=0.0))
    sense = {"min": lambda v: v, "max": lambda v: -v, "abs": np.abs}
    if against_sense not in sense:
        raise ConfigError("--against-sense", against_sense, "min, max or abs")
    idx = np.flatnonzero(feasible)
    front = idx[pareto_front(y[idx], sense[against_sense](x[idx]))] if idx.size else idx
    front = front[np.argsort(x[front])]
    fig, ax = plt.subplots(figsize=(7.0, 5.0))
    fig.subplots_adjust(left=0.12, right=0.97, top=0.9, bottom=0.11)
    rest = ok & ~feasible
    ax.scatter(x[rest], y[rest], s=4, color="0.8", label=f"infeasible ({int(rest.sum())})", rasterized=True)
    ax.scatter(x[feasible], y[feasible], s=4, color="tab:blue", alpha=0.5,
               label=f"feasible ({int(feasible.sum())})", rasterized=True)
    ax.plot(x[front], y[front], "-o", color="tab:orange", ms=3, lw=1.2, label=f"Pareto front ({front.size})")
    ax.plot([float(chosen[against])], [float(chosen[objective])], "*", color="tab:red", ms=16,
            label="chosen", zorder=5)
    ax.set_xlabel(against)
    ax.set_ylabel(objective)
    where = ", ".join(map(str, constraints)) or "no constraint"
    ax.set_title(f"least {objective} subject to {where}", fontsize=10)
    ax.legend(loc="best", fontsize=8)
    path = Path(path)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


# ---------------------------------------------------------------- directly over the analytical model


@dataclass(frozen=True)
class ModelChoice:
    variables: dict[str, float]  # sweep_deg, tilt_deg, depth_m (those searched)
    fixed: dict[str, Any]
    outputs: dict[str, float]
    success: bool
    message: str
    evaluations: int


def _predict_one(values: dict[str, Any], options: dict[str, Any]) -> dict[str, float]:
    from discforce.study.plan import Setting
    from discforce.study.tasks import predict_settings

    s = Setting("x", float(values["sweep_deg"]), float(values["tilt_deg"]), float(values["depth_m"]),
                float(values["speed_m_s"]), str(values["soil"]), str(values["rpm_rule"]))
    r = predict_settings([s], options)[0]
    if isinstance(r, Exception):
        raise r
    return r


def optimise_analytical(bounds: dict[str, tuple[float, float]], starts: Sequence[dict[str, float]],
                        fixed: dict[str, Any], options: dict[str, Any], objective: str,
                        constraints: Sequence[Constraint], *, maximise: bool = False) -> ModelChoice:
    """The best continuous setting of the analytical model near the table's best (module notes).

    ``bounds``: {"sweep_deg" | "tilt_deg" | "depth_m": (lo, hi)}; ``starts``: start points (the table's best
    feasible settings); ``fixed``: the other inputs of a Setting."""
    from scipy.optimize import minimize

    names = list(bounds)
    if not names:
        raise ConfigError("grid", None, "the study has no sweep, tilt or depth range to optimise over")
    objective = column_name(objective)
    for name in [objective] + [c.column for c in constraints]:
        if name not in FORCES + INPUTS:
            raise ConfigError("column", name, f"the analytical model gives {', '.join(FORCES)} "
                              f"of the inputs {', '.join(INPUTS)}")
    sign = -1.0 if maximise else 1.0
    lo = np.array([bounds[n][0] for n in names], dtype=float)
    span = np.array([bounds[n][1] - bounds[n][0] for n in names], dtype=float)
    cache: dict[tuple, dict[str, float]] = {}

    def outputs(u) -> dict[str, float]:
        z = lo + np.clip(np.asarray(u, dtype=float), 0.0, 1.0) * span
        key = tuple(float(v) for v in z)
        if key not in cache:
            inputs = {**fixed, **dict(zip(names, key))}
            try:
                cache[key] = {**inputs, **_predict_one(inputs, options)}
            except Exception:
                cache[key] = {**inputs, **{k: math.nan for k in FORCES}}
        return cache[key]

    big = 1e12

    def f(u):
        v = outputs(u)[objective]
        return sign * v if math.isfinite(v) else big

    def g(u):
        o = outputs(u)
        return np.array([c.margin(o[c.column]) if math.isfinite(o[c.column]) else -big for c in constraints])

    def feasible(u) -> bool:
        return not constraints or bool(np.all(g(u) >= -1e-6))

    best_u, best_f, message = None, math.inf, "no start point"
    for st in starts:
        u0 = (np.array([float(st[n]) for n in names]) - lo) / np.where(span > 0, span, 1.0)
        if feasible(u0) and f(u0) < best_f:
            best_u, best_f, message = u0, f(u0), "start point (the table's best)"
        # SLSQP works in units of order one: objective and constraint margins scaled by their size at the start
        o0 = outputs(u0)
        fs = max(abs(f(u0)), 1.0)
        gs = np.array([max(abs(o0[c.column]) if math.isfinite(o0[c.column]) else 0.0, abs(c.value), 1.0)
                       for c in constraints])
        cons = [{"type": "ineq", "fun": lambda u: g(u) / gs}] if constraints else []
        res = minimize(lambda u: f(u) / fs, u0, method="SLSQP", bounds=[(0.0, 1.0)] * len(names),
                       constraints=cons, options={"maxiter": 100, "ftol": 1e-10, "eps": 1e-6})
        if feasible(res.x) and f(res.x) < best_f:
            best_u, best_f, message = np.asarray(res.x, dtype=float), f(res.x), str(res.message)
    if best_u is None:
        raise ConfigError("--subject-to", ", ".join(map(str, constraints)), "no feasible point found")
    z = lo + np.clip(best_u, 0.0, 1.0) * span
    out = {k: v for k, v in outputs(best_u).items() if k in FORCES}
    return ModelChoice(dict(zip(names, (float(v) for v in z))), dict(fixed), out,
                       bool(math.isfinite(out[objective])), message, len(cache))
