"""Calibrate contact parameters to a target angle of repose (Khosravani et al. 2023, section 2.3, Table 3).

The paper chose e and mu_r by trial and error (Table 3): e = 0.3 -> 0.1 at mu_r = 0.3 changed the angle
by 0.2 deg, mu_r from 0.24 to 0.32 by 6.2 deg. Rolling friction is the lever: the angle rises with it.
This module does the same search by rule, on a noisy response (each trial is a mean over random fills
with a standard error, :func:`discforce.dem.scenarios.repose.run_repose`):

Parameters
----------
A parameter is a dotted name of a number field of :class:`~discforce.config.dem.ReposeConfig`, e.g.
``contact.soil_soil.friction`` or ``contact.soil.yield_strength``; ``e`` and ``mu_r`` stand for
``contact.soil_soil.restitution`` and ``contact.soil_soil.rolling_friction`` (:data:`ALIASES`). Values
are in SI units (Pa, J/m^3, m). A name that is not such a field is a
:class:`~discforce.errors.ConfigError` naming it.

Search
------
- **Main lever** (one parameter: that one; several: ``mu_r`` if among them, else the first): a 1-D
  root search for angle(x) = target on a monotone, noisy response.
  1. Start at the config's value x0.
  2. Until the target is bracketed (one trial below it, one above): a secant step through the last two
     trials when their slope has the expected sign (the sign the trials show where it stands out of
     their noise, else :data:`DIRECTION`, else rising) and is larger than its noise; else a step of
     :data:`PRIOR_SLOPE` (deg per unit; first step) or a doubling step toward the target; at most :data:`MAX_STEP_GROWTH` times the previous step, inside
     the search bounds (:data:`BOUNDS`; otherwise x0 / 10 .. 10 x0).
  3. Bracketed: regula falsi between the nearest trials on either side, kept at least
     :data:`SAFEGUARD` of the bracket away from its ends (bisection-like when the secant stalls).
  4. Stop when |angle - target| <= the trial's standard error (or ``tolerance_deg`` when given or when
     the trial has no finite standard error), when the bracket is narrower than the value resolution
     (:func:`round_value`: 3 significant digits), when noise makes the trials non-monotone (a lower x
     with a higher angle across the target: the resolution the noise allows), at a bound, or after
     ``max_trials``.
- **Other parameters** take the values of a small grid, with a main-lever search at each point (the
  next starting from the last one's solution): one target angle fixes one combination, so two
  parameters give a curve of solutions, reported per grid point. Without ``grid`` the points are the
  config's own value and then :data:`DEFAULT_GRID` (e: 0.1 and 0.3, Table 3's two) or 2 x0; a given
  grid is taken in its order. The chosen parameters are the solution at the first grid point.

Trials are written one row at a time to a CSV (:class:`TrialLog`). A new search with the same file
replays the search and takes every trial it finds there (same parameters, same config) instead of
running it, so an interrupted calibration resumes where it stopped and a finished one returns at once.
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

from pydantic import BaseModel

from discforce.errors import ConfigError

__all__ = [
    "ALIASES", "DIRECTION", "BOUNDS", "DEFAULT_GRID", "PRIOR_SLOPE", "Measurement", "Trial", "GridSolution",
    "SearchResult", "TrialLog", "resolve_param", "resolve_params", "number_fields", "get_param",
    "set_params", "round_value", "search", "calibrate_repose", "config_fingerprint",
]

ALIASES = {"e": "contact.soil_soil.restitution", "mu_r": "contact.soil_soil.rolling_friction"}
SHORT = {v: k for k, v in ALIASES.items()}
# sign of d(angle)/dx where physics says it (choice); others are learnt from the trials
DIRECTION = {
    "contact.soil_soil.rolling_friction": +1,
    "contact.soil_soil.friction": +1,
    "contact.soil_soil.cohesion_energy_density": +1,
}
# search bounds (choice: the physically sensible part of each field's allowed range)
BOUNDS = {
    "contact.soil_soil.restitution": (0.01, 0.99),
    "contact.soil_steel.restitution": (0.01, 0.99),
    "contact.soil_soil.rolling_friction": (0.0, 1.0),
    "contact.soil_steel.rolling_friction": (0.0, 1.0),
    "contact.soil_soil.friction": (0.0, 2.0),
    "contact.soil_steel.friction": (0.0, 2.0),
}
# d(angle)/dx (deg per unit) for the first step (choice: Table 3, 6.2 deg over mu_r 0.24..0.32 is 77;
# taken lower so that the first step rather overshoots and brackets)
PRIOR_SLOPE = {"contact.soil_soil.rolling_friction": 50.0}
DEFAULT_GRID = {"contact.soil_soil.restitution": (0.1, 0.3)}  # Table 3's two restitutions
NOT_SEARCHED = ("target_angle",)  # what is calibrated to, not a parameter (and stored in rad)
SAFEGUARD = 0.1
MAX_STEP_GROWTH = 2.0
SIG_DIGITS = 3
FALLBACK_TOLERANCE_DEG = 0.5  # when a trial has no finite standard error and none is given (choice)


# ---------------------------------------------------------------- parameters


def number_fields(model: type[BaseModel] | BaseModel, prefix: str = "") -> list[str]:
    """Dotted names of the float fields (optional ones included) of a config model and its sections."""
    cls = model if isinstance(model, type) else type(model)
    out: list[str] = []
    for name, f in cls.model_fields.items():
        sub = f.default_factory if isinstance(f.default_factory, type) else None
        if sub is not None and issubclass(sub, BaseModel):
            out.extend(number_fields(sub, f"{prefix}{name}."))
        elif _is_float(f.annotation):
            out.append(f"{prefix}{name}")
    return out


def _is_float(ann: Any) -> bool:
    """float, Annotated[float, ...], or an optional of those."""
    if ann is float:
        return True
    args = typing.get_args(ann)
    if getattr(ann, "__metadata__", None) is not None:
        return bool(args) and args[0] is float
    return typing.get_origin(ann) in (typing.Union, types.UnionType) and any(_is_float(a) for a in args)


def _repose_fields() -> list[str]:
    from discforce.dem import ReposeConfig

    return [n for n in number_fields(ReposeConfig) if n not in NOT_SEARCHED]


def resolve_param(name: str, fields: Sequence[str] | None = None) -> str:
    """The dotted field name of a parameter name or alias; ConfigError naming it when unknown."""
    fields = list(fields) if fields is not None else _repose_fields()
    key = name.strip()
    full = ALIASES.get(key, key)
    if full in fields:
        return full
    import difflib

    close = difflib.get_close_matches(full, [*ALIASES, *fields], n=3)
    hint = f"; did you mean {', '.join(close)}?" if close else ""
    raise ConfigError("--params", name, "unknown parameter: give e, mu_r or the dotted name of a number field "
                      f"of the repose config, e.g. contact.soil_soil.friction, contact.soil.yield_strength{hint}")


def resolve_params(names: str | Iterable[str], fields: Sequence[str] | None = None) -> list[str]:
    """Resolve a comma list (or sequence) of names; duplicates are an error."""
    items = [n for n in (names.split(",") if isinstance(names, str) else names) if str(n).strip()]
    if not items:
        raise ConfigError("--params", names, "give at least one parameter, e.g. e,mu_r")
    out = [resolve_param(n, fields) for n in items]
    if len(set(out)) != len(out):
        raise ConfigError("--params", names, "a parameter is named twice")
    return out


def short_name(name: str) -> str:
    return SHORT.get(name, name)


def get_param(cfg: BaseModel, name: str) -> float:
    """The value (SI) of a dotted field."""
    obj: Any = cfg
    for part in name.split("."):
        obj = getattr(obj, part)
    return float(obj)


def set_params(cfg: BaseModel, values: Mapping[str, float]) -> Any:
    """A copy of ``cfg`` with dotted fields set to SI values, validated; a bad value is a ConfigError
    naming the dotted field."""
    for name, value in values.items():
        cfg = _set(cfg, name.split("."), float(value), name)
    return cfg


def _set(model: BaseModel, parts: list[str], value: float, full: str) -> BaseModel:
    from discforce.config.schema import SI

    head = parts[0]
    if head not in type(model).model_fields:
        raise ConfigError(full, value, "unknown parameter")
    new = value if len(parts) == 1 else _set(getattr(model, head), parts[1:], value, full)
    data = {k: (SI(v) if isinstance(v, float) else v) for k in type(model).model_fields
            for v in [getattr(model, k)]}
    data[head] = SI(new) if isinstance(new, float) else new
    try:
        return type(model).model_validate(data)
    except ConfigError as exc:  # name the dotted parameter, keep the allowed range
        raise ConfigError(full, value, exc.allowed) from None


def round_value(x: float, digits: int = SIG_DIGITS) -> float:
    """x to ``digits`` significant digits (the resolution of proposed values)."""
    if x == 0.0 or not math.isfinite(x):
        return x
    return float(f"{x:.{digits - 1}e}")


def config_fingerprint(cfg: BaseModel, params: Sequence[str]) -> str:
    """A short hash of the config with the searched parameters left out: trials of a CSV are reused
    only for the same config."""
    data = json.loads(cfg.model_dump_json())
    for name in params:
        obj = data
        parts = name.split(".")
        for p in parts[:-1]:
            obj = obj[p]
        obj.pop(parts[-1], None)
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:12]


# ---------------------------------------------------------------- trials


@dataclass(frozen=True)
class Measurement:
    """What one trial measures: angle (deg) with its standard error and spreads (deg)."""

    angle_deg: float
    se_deg: float
    sd_sectors_deg: float = math.nan
    sd_fills_deg: float = math.nan
    n_fills: int = 1
    particles: int = 0
    wall_s: float = 0.0


@dataclass(frozen=True)
class Trial:
    """One evaluated parameter set: values (SI, by dotted name), its measurement, and whether it was
    read back from the CSV instead of run."""

    index: int
    values: dict[str, float]
    m: Measurement
    reused: bool = False

    @property
    def angle_deg(self) -> float:
        return self.m.angle_deg

    def to_dict(self) -> dict[str, Any]:
        def num(x: float) -> float | None:
            return x if math.isfinite(x) else None

        return {"trial": self.index, **{short_name(k): v for k, v in self.values.items()},
                "angle_deg": self.m.angle_deg, "se_deg": num(self.m.se_deg),
                "sd_sectors_deg": num(self.m.sd_sectors_deg), "sd_fills_deg": num(self.m.sd_fills_deg),
                "n_fills": self.m.n_fills, "particles": self.m.particles, "wall_s": self.m.wall_s,
                "reused": self.reused}


@dataclass(frozen=True)
class GridSolution:
    """The main-lever search at one grid point of the other parameters."""

    fixed: dict[str, float]
    best: Trial | None
    converged: bool
    reason: str
    trials: tuple[Trial, ...]
    interpolated: float | None  # main-lever value where the bracketing trials' line meets the target


@dataclass(frozen=True)
class SearchResult:
    """All trials, the per-grid-point solutions and the chosen parameters (the first grid point's)."""

    target_deg: float
    params: tuple[str, ...]
    main: str
    trials: tuple[Trial, ...]
    solutions: tuple[GridSolution, ...]

    @property
    def chosen(self) -> Trial | None:
        return self.solutions[0].best if self.solutions else None

    @property
    def converged(self) -> bool:
        return bool(self.solutions) and self.solutions[0].converged

    def to_dict(self) -> dict[str, Any]:
        ch = self.chosen
        return {
            "target_deg": self.target_deg,
            "params": [short_name(p) for p in self.params],
            "main": short_name(self.main),
            "converged": self.converged,
            "chosen": None if ch is None else {**{short_name(k): v for k, v in ch.values.items()},
                                               "angle_deg": ch.m.angle_deg,
                                               "se_deg": ch.m.se_deg if math.isfinite(ch.m.se_deg) else None,
                                               "trial": ch.index},
            "solutions": [{"fixed": {short_name(k): v for k, v in s.fixed.items()}, "converged": s.converged,
                           "reason": s.reason, "best_trial": None if s.best is None else s.best.index,
                           "interpolated": s.interpolated} for s in self.solutions],
            "trials": [t.to_dict() for t in self.trials],
        }


class TrialLog:
    """Trials in a CSV, one row each, written as it finishes; rows of the same config are reused.

    Columns: trial, config, the parameters (dotted names), angle_deg, se_deg, sd_sectors_deg,
    sd_fills_deg, n_fills, particles, wall_s. Floats are written with repr, so that a replayed search
    proposes bit-identical values and finds its rows.
    """

    COLUMNS = ("angle_deg", "se_deg", "sd_sectors_deg", "sd_fills_deg", "n_fills", "particles", "wall_s")

    def __init__(self, path: str | Path, params: Sequence[str], fingerprint: str = ""):
        self.path = Path(path)
        self.params = list(params)
        self.fingerprint = fingerprint
        self.header = ["trial", "config", *self.params, *self.COLUMNS]
        self.rows: dict[tuple[float, ...], Measurement] = {}
        self.other_config = 0
        self.count = 0
        if self.path.exists() and self.path.stat().st_size > 0:
            self._read()

    def _read(self) -> None:
        with self.path.open(newline="") as fh:
            reader = csv.DictReader(fh)
            if reader.fieldnames != self.header:
                raise ConfigError("--csv", str(self.path), "holds trials of other parameters "
                                  f"({', '.join(reader.fieldnames or [])}); give another file or delete it")
            for row in reader:
                self.count += 1
                if row["config"] != self.fingerprint:
                    self.other_config += 1
                    continue
                try:
                    key = tuple(float(row[p]) for p in self.params)
                    m = Measurement(angle_deg=float(row["angle_deg"]), se_deg=float(row["se_deg"]),
                                    sd_sectors_deg=float(row["sd_sectors_deg"]),
                                    sd_fills_deg=float(row["sd_fills_deg"]), n_fills=int(row["n_fills"]),
                                    particles=int(row["particles"]), wall_s=float(row["wall_s"]))
                except (TypeError, ValueError):
                    continue  # a row cut short by an interruption: run that trial again
                self.rows[key] = m

    def lookup(self, values: Mapping[str, float]) -> Measurement | None:
        return self.rows.get(tuple(float(values[p]) for p in self.params))

    def append(self, values: Mapping[str, float], m: Measurement) -> None:
        new = not self.path.exists() or self.path.stat().st_size == 0
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if not new:
            with self.path.open("rb") as fh:  # a row cut short by an interruption: end its line
                fh.seek(-1, 2)
                cut = fh.read(1) not in (b"\n", b"\r")
        with self.path.open("a", newline="") as fh:
            w = csv.writer(fh)
            if new:
                w.writerow(self.header)
            elif cut:
                fh.write("\r\n")
            self.count += 1
            w.writerow([self.count, self.fingerprint, *(repr(float(values[p])) for p in self.params),
                        *(repr(float(getattr(m, c))) if isinstance(getattr(m, c), float) else getattr(m, c)
                          for c in self.COLUMNS)])
        self.rows[tuple(float(values[p]) for p in self.params)] = m


# ---------------------------------------------------------------- the search


@dataclass
class _State:
    evaluate: Callable[[dict[str, float]], Measurement]
    log: TrialLog | None
    on_trial: Callable[[Trial], None] | None
    max_trials: int
    trials: list[Trial] = field(default_factory=list)

    def run(self, values: dict[str, float]) -> Trial:
        for t in self.trials:  # the same point twice in one search: no new trial
            if t.values == values:
                return t
        m = self.log.lookup(values) if self.log is not None else None
        reused = m is not None
        if m is None:
            m = self.evaluate(dict(values))
            if self.log is not None:
                self.log.append(values, m)
        t = Trial(index=len(self.trials) + 1, values=dict(values), m=m, reused=reused)
        self.trials.append(t)
        if self.on_trial:
            self.on_trial(t)
        return t

    @property
    def left(self) -> int:
        return self.max_trials - len(self.trials)


def _tolerance(m: Measurement, tolerance_deg: float | None) -> float:
    if tolerance_deg is not None:
        return tolerance_deg
    return m.se_deg if math.isfinite(m.se_deg) and m.se_deg > 0 else FALLBACK_TOLERANCE_DEG


def _bounds(name: str, x0: float, bounds: Mapping[str, tuple[float, float]] | None) -> tuple[float, float]:
    if bounds and name in bounds:
        return bounds[name]
    if name in BOUNDS:
        return BOUNDS[name]
    return (x0 / 10.0, x0 * 10.0) if x0 > 0 else (x0 * 10.0, x0 / 10.0) if x0 < 0 else (0.0, 1.0)


def _search_1d(state: _State, main: str, fixed: dict[str, float], x0: float, target: float,
               lo: float, hi: float, tolerance_deg: float | None) -> GridSolution:
    mine: list[Trial] = []

    def at(x: float) -> Trial:
        t = state.run({**fixed, main: x})
        if t not in mine:
            mine.append(t)
        return t

    def best() -> Trial:
        return min(mine, key=lambda t: abs(t.angle_deg - target))

    def done(reason: str, ok: bool) -> GridSolution:
        return GridSolution(fixed=dict(fixed), best=best() if mine else None, converged=ok, reason=reason,
                            trials=tuple(mine), interpolated=_interpolate(mine, main, target))

    if state.left <= 0:
        return done("no trials left", False)
    x = round_value(min(max(x0, lo), hi))
    t = at(x)
    step = 0.0
    while True:
        if abs(t.angle_deg - target) <= _tolerance(t.m, tolerance_deg):
            return GridSolution(fixed=dict(fixed), best=t, converged=True,
                                reason=f"|angle - target| = {abs(t.angle_deg - target):.2f} deg within "
                                       f"{_tolerance(t.m, tolerance_deg):.2f} deg",
                                trials=tuple(mine), interpolated=_interpolate(mine, main, target))
        if state.left <= 0:
            return done(f"max trials ({state.max_trials}) reached", False)
        pts = sorted(mine, key=lambda q: q.values[main])
        below = [q for q in pts if q.angle_deg < target]
        above = [q for q in pts if q.angle_deg > target]
        sign = _learnt_sign(pts, main, tolerance_deg) or DIRECTION.get(main, 0)
        if below and above:
            # bracket: for a rising response the largest x below and the smallest x above the target
            xb = [q.values[main] for q in below]
            xa = [q.values[main] for q in above]
            if sign >= 0:
                lo_t = max(below, key=lambda q: q.values[main])
                hi_t = min(above, key=lambda q: q.values[main])
                consistent = lo_t.values[main] < hi_t.values[main]
            else:
                lo_t = max(above, key=lambda q: q.values[main])
                hi_t = min(below, key=lambda q: q.values[main])
                consistent = lo_t.values[main] < hi_t.values[main]
            if not consistent and sign != 0:
                return done("noise: the trials are not monotone across the target "
                            f"({main} {min(xb + xa):g}..{max(xb + xa):g}); the resolution the noise allows", False)
            a, b = lo_t.values[main], hi_t.values[main]
            fa, fb = lo_t.angle_deg - target, hi_t.angle_deg - target
            xn = a - fa * (b - a) / (fb - fa) if fb != fa else 0.5 * (a + b)
            guard = SAFEGUARD * (b - a)
            xn = round_value(min(max(xn, a + guard), b - guard))
            if not (a < xn < b):
                return done(f"bracket {a:g}..{b:g} at the value resolution ({SIG_DIGITS} significant digits)",
                            False)
        else:
            # not bracketed yet: move toward the target
            need_up = (t.angle_deg < target) == (sign >= 0)
            direction = 1.0 if need_up else -1.0
            prior = PRIOR_SLOPE.get(main)
            xn = None
            if len(pts) >= 2:
                q1, q2 = sorted(mine[-2:], key=lambda q: q.values[main])
                dx = q2.values[main] - q1.values[main]
                slope = (q2.angle_deg - q1.angle_deg) / dx if dx else 0.0
                noise = math.hypot(_tolerance(q1.m, tolerance_deg), _tolerance(q2.m, tolerance_deg))
                if dx and slope * (sign if sign else 1) > 0 and abs(slope * dx) > noise:
                    xn = t.values[main] + (target - t.angle_deg) / slope
            if xn is None:
                if step:
                    xn = t.values[main] + direction * abs(step) * MAX_STEP_GROWTH
                elif prior:
                    xn = t.values[main] + (target - t.angle_deg) / (prior * (sign or 1))
                else:
                    xn = t.values[main] + direction * max(0.25 * abs(t.values[main]), 1e-3 * (hi - lo))
            cur = t.values[main]
            if step:
                xn = cur + max(min(xn - cur, MAX_STEP_GROWTH * abs(step)), -MAX_STEP_GROWTH * abs(step))
            xn = round_value(min(max(xn, lo), hi))
            if xn == cur and xn in (round_value(lo), round_value(hi)):
                edge = "upper" if direction > 0 else "lower"
                return done(f"target not reached: {short_name(main)} at its {edge} search bound {xn:g} "
                            f"(angle {t.angle_deg:.2f} deg)", False)
            if any(q.values[main] == xn for q in mine):
                return done(f"no new value of {short_name(main)} to try at the value resolution "
                            f"({SIG_DIGITS} significant digits)", False)
        step = xn - t.values[main]
        t = at(xn)


def _learnt_sign(pts: Sequence[Trial], main: str, tolerance_deg: float | None) -> int:
    """Sign of d(angle)/dx that the trials show (least squares), 0 unless the fitted change over the
    trials' range exceeds twice the noise."""
    if len(pts) < 2:
        return 0
    x = [q.values[main] for q in pts]
    y = [q.angle_deg for q in pts]
    mx, my = sum(x) / len(x), sum(y) / len(y)
    sxx = sum((a - mx) ** 2 for a in x)
    if sxx == 0.0:
        return 0
    slope = sum((a - mx) * (b - my) for a, b in zip(x, y)) / sxx
    noise = max(_tolerance(q.m, tolerance_deg) for q in pts)
    if abs(slope) * (max(x) - min(x)) <= 2.0 * noise:
        return 0
    return 1 if slope > 0 else -1


def _interpolate(trials: Sequence[Trial], main: str, target: float) -> float | None:
    """Main-lever value where the straight line through the bracketing trials meets the target
    (None unless the trials bracket it)."""
    pts = sorted(trials, key=lambda q: q.values[main])
    for q1, q2 in zip(pts, pts[1:]):
        f1, f2 = q1.angle_deg - target, q2.angle_deg - target
        if f1 == 0.0:
            return q1.values[main]
        if f1 * f2 < 0:
            x1, x2 = q1.values[main], q2.values[main]
            return x1 - f1 * (x2 - x1) / (f2 - f1)
    return None


def search(evaluate: Callable[[dict[str, float]], Measurement], start: Mapping[str, float], target_deg: float, *,
           main: str | None = None, grid: Mapping[str, Sequence[float]] | None = None, max_trials: int = 12,
           tolerance_deg: float | None = None, bounds: Mapping[str, tuple[float, float]] | None = None,
           log: TrialLog | None = None, on_trial: Callable[[Trial], None] | None = None) -> SearchResult:
    """Search the parameters ``start`` (dotted name -> SI start value) for ``target_deg`` (module notes).

    ``evaluate(values)`` returns the :class:`Measurement` of one parameter set. ``grid``: values of the
    parameters other than the main lever (default :data:`DEFAULT_GRID`, else (x0, 2 x0) in bounds)."""
    if max_trials < 1:
        raise ConfigError("--max-trials", max_trials, "allowed range >= 1")
    names = list(start)
    if not names:
        raise ConfigError("--params", "", "give at least one parameter")
    main = main or ("contact.soil_soil.rolling_friction" if "contact.soil_soil.rolling_friction" in names
                    else names[0])
    if main not in names:
        raise ConfigError("main", main, f"must be one of the parameters ({', '.join(names)})")
    others = [n for n in names if n != main]
    grid = dict(grid or {})
    for name in grid:
        if name not in others:
            raise ConfigError("--grid", short_name(name), "only the parameters other than the main lever "
                              f"({short_name(main)}) take a grid")
    axes: list[list[float]] = []
    for name in others:
        x0 = round_value(float(start[name]))
        if name in grid:
            vals = [round_value(float(v)) for v in grid[name]]
        else:
            lo, hi = _bounds(name, x0, bounds)
            vals = [x0, *(round_value(float(v)) for v in DEFAULT_GRID.get(name, (min(max(2 * x0, lo), hi),)))]
        axes.append(list(dict.fromkeys(vals)))
    points: list[dict[str, float]] = [{}]
    for name, vals in zip(others, axes):
        points = [{**p, name: v} for p in points for v in vals]
    state = _State(evaluate=evaluate, log=log, on_trial=on_trial, max_trials=int(max_trials))
    lo, hi = _bounds(main, float(start[main]), bounds)
    solutions: list[GridSolution] = []
    x0 = float(start[main])
    for fixed in points:
        sol = _search_1d(state, main, fixed, x0, float(target_deg), lo, hi, tolerance_deg)
        solutions.append(sol)
        if sol.interpolated is not None:  # the next grid point starts from this one's solution
            x0 = sol.interpolated
        elif sol.best is not None:
            x0 = sol.best.values[main]
    return SearchResult(target_deg=float(target_deg), params=tuple(names), main=main, trials=tuple(state.trials),
                        solutions=tuple(solutions))


# ---------------------------------------------------------------- the DEM calibration


def repose_evaluator(cfg: Any, show: bool = True) -> Callable[[dict[str, float]], Measurement]:
    """evaluate(values) for :func:`search`: :func:`~discforce.dem.scenarios.repose.run_repose` on ``cfg`` with
    the values set."""
    from discforce.dem import run_repose

    def evaluate(values: dict[str, float]) -> Measurement:
        res = run_repose(set_params(cfg, values), show=show)
        return Measurement(angle_deg=res.angle_deg, se_deg=res.se_deg, sd_sectors_deg=res.sd_sectors_deg,
                           sd_fills_deg=res.sd_fills_deg, n_fills=res.n_fills, particles=res.particles,
                           wall_s=res.wall_s)

    return evaluate


def calibrate_repose(cfg: Any, params: str | Sequence[str] = ("e", "mu_r"), *, target_deg: float | None = None,
                     grid: Mapping[str, Sequence[float]] | None = None, max_trials: int = 12,
                     tolerance_deg: float | None = None, csv_path: str | Path | None = None, show: bool = True,
                     on_trial: Callable[[Trial], None] | None = None,
                     evaluate: Callable[[dict[str, float]], Measurement] | None = None) -> SearchResult:
    """Calibrate ``params`` of a :class:`~discforce.config.dem.ReposeConfig` to ``target_deg`` (default
    ``cfg.target_angle``) by :func:`search`, with trials logged to (and resumed from) ``csv_path``.
    ``grid`` keys may be aliases. ``evaluate`` replaces the DEM (for tests and studies)."""
    names = resolve_params(params)
    grid_full = {resolve_param(k): list(v) for k, v in (grid or {}).items()}
    for name, vals in grid_full.items():  # a bad grid value fails now, naming the field
        for v in vals:
            set_params(cfg, {name: v})
    start = {n: get_param(cfg, n) for n in names}
    target = math.degrees(cfg.target_angle) if target_deg is None else float(target_deg)
    if not 0.0 < target < 90.0:
        raise ConfigError("--target", target_deg, "allowed range 0 < value < 90 (deg)")
    log = TrialLog(csv_path, names, config_fingerprint(cfg, names)) if csv_path is not None else None
    ev = evaluate or repose_evaluator(cfg, show=show)
    return search(ev, start, target, grid=grid_full, max_trials=max_trials, tolerance_deg=tolerance_deg,
                  log=log, on_trial=on_trial)
