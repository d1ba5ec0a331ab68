"""Calibration of DEM parameters to several measured targets at once: a designed experiment, then a
sequence of response-surface steps, every trial kept in a table.

Why this method (and not another library's search)
--------------------------------------------------
Each trial is a set of DEM laboratory tests (minutes at the quick scale, hours at the paper's) and its
results are noisy (a heap angle has a standard error of a degree). With a budget of ten to fifty trials
the methods that suit are those of designed experiments and response surfaces, which DEM calibration
practice uses (El Salem et al. 2025 calibrated this contact law to bulk density by designed
experiments; the DEM spec, 'Calibration beyond the angle of repose'). Bayesian optimisation would also
do; scikit-optimize, its usual Python home, is no longer maintained, and Optuna's Gaussian-process
sampler needs PyTorch (its default tree-structured sampler is made for hundreds of cheap trials). So
the search is built from SciPy's parts, none written by hand:

1. **Design**: ``initial`` points of a scrambled Sobol sequence (:class:`scipy.stats.qmc.Sobol`, seeded)
   over the parameters' box (a parameter with ``log = true`` is sampled in log space).
2. **Response surfaces**: for each target, a quadratic in the scaled parameters (u in [0, 1]) fitted to
   all trials by weighted least squares (:func:`numpy.linalg.lstsq`, weights 1 / (u_meas^2 + se^2));
   with fewer trials than a full quadratic has terms, the cross terms are left out, then the squares.
   A positive quantity (every trial's value and the target above zero) is fitted as its logarithm
   (weights y / sqrt(u_meas^2 + se^2)): a stress that grows in proportion to Y is then linear in
   log Y, where a quadratic in the stress itself would bend the wrong way between trials an order of
   magnitude apart.
3. **Step**: the next trial minimises the surfaces' chi^2 = sum ((y_k(u) - m_k) / s_k)^2 over the box
   (:func:`scipy.optimize.minimize`, L-BFGS-B, started from the best trial and from the design's
   points). A step that lands within :data:`MIN_DISTANCE` of the best trial ends the search (converged:
   the surfaces have nothing new to try); one that lands on another trial is replaced by the next point
   of the Sobol sequence (exploration).
4. **Result**: the trial with the smallest measured chi^2 (the surfaces only propose; values come from
   runs), each target's residual in units of its uncertainty, and identifiability (below). A trial whose
   test measures nothing (a ValueError, e.g. a heap too flat to fit) is kept in the table with no values
   and an infinite chi^2, and left out of the surfaces.

**Identifiability.** The surfaces' Jacobian at the result, J_kj = (d y_k / d u_j) / s_k (targets in
units of their uncertainty per unit of a parameter's range), gives the linearised posterior
covariance (J^T J + I)^-1 under a prior as wide as the range (the identity). A parameter whose posterior
standard deviation exceeds :data:`UNIDENTIFIED_SD` of its range is reported unidentified: the targets
do not pin it (no target depends on it, or it trades off with another along a valley).

**Table and resume.** Every finished trial is one row of a CSV (its parameters, each target's simulated
value and standard error, chi^2, wall time). The search is deterministic: each proposal depends only on
the trials before it and the seed, so a rerun with the same table replays the proposals, finds each
finished trial's row (same parameters, same fingerprint of the targets file) and runs only the rest.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from discforce.errors import ConfigError

__all__ = ["Parameter", "Target", "Trial", "CalibrationResult", "TrialTable", "search", "MIN_DISTANCE",
           "UNIDENTIFIED_SD"]

MIN_DISTANCE = 0.02  # in scaled units: a proposal this close to a trial explores instead (choice)
UNIDENTIFIED_SD = 0.25  # posterior sd over the range above which a parameter is unidentified (choice)


@dataclass(frozen=True)
class Parameter:
    """A free parameter: a dotted config name, its search range (SI) and whether it is searched in log."""

    name: str
    low: float
    high: float
    log: bool = False

    def value(self, u: float) -> float:
        if self.log:
            return float(math.exp(math.log(self.low) + u * (math.log(self.high) - math.log(self.low))))
        return float(self.low + u * (self.high - self.low))

    def scaled(self, x: float) -> float:
        if self.log:
            return (math.log(x) - math.log(self.low)) / (math.log(self.high) - math.log(self.low))
        return (x - self.low) / (self.high - self.low)


@dataclass(frozen=True)
class Target:
    """A measured value with its uncertainty (one standard deviation), in the quantity's unit."""

    name: str
    value: float
    uncertainty: float


@dataclass
class Trial:
    index: int
    phase: str  # "design" or "surface"
    values: dict[str, float]
    simulated: dict[str, float]
    se: dict[str, float]
    chi2: float
    wall_s: float
    reused: bool = False


@dataclass
class CalibrationResult:
    trials: list[Trial]
    best: Trial
    residuals: dict[str, float]  # (simulated - measured) / combined uncertainty, at the best trial
    posterior_sd: dict[str, float]  # fraction of the range
    unidentified: list[str]
    table: str = ""
    converged: bool = False  # the search stopped before its budget (module notes, step 3)
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {"fitted": dict(self.best.values), "best_trial": self.best.index, "chi2": self.best.chi2,
                "simulated": dict(self.best.simulated), "simulated_se": dict(self.best.se),
                "residuals_sigma": dict(self.residuals), "posterior_sd_of_range": dict(self.posterior_sd),
                "unidentified": list(self.unidentified), "table": self.table, "n_trials": len(self.trials),
                "converged": self.converged,
                **self.extra,
                "trials": [{"trial": t.index, "phase": t.phase, **t.values, **{f"{k}": v for k, v in t.simulated.items()},
                            "chi2": t.chi2, "wall_s": t.wall_s, "reused": t.reused} for t in self.trials]}


def chi2(targets: Sequence[Target], sim: Mapping[str, float], se: Mapping[str, float]) -> float:
    total = 0.0
    for t in targets:
        y = sim.get(t.name, float("nan"))
        if not math.isfinite(y):
            return float("inf")
        s2 = t.uncertainty ** 2 + (se.get(t.name, 0.0) if math.isfinite(se.get(t.name, 0.0)) else 0.0) ** 2
        total += (y - t.value) ** 2 / s2
    return total


class TrialTable:
    """The trials' CSV (module notes). Floats are written with repr so a replay finds its rows bit for bit."""

    def __init__(self, path: str | Path, params: Sequence[Parameter], targets: Sequence[Target], fingerprint: str):
        self.path = Path(path)
        self.params, self.targets, self.fingerprint = list(params), list(targets), fingerprint
        self.header = (["trial", "phase", "fingerprint", *(p.name for p in self.params)]
                       + [f"{t.name}" for t in self.targets] + [f"{t.name}_se" for t in self.targets]
                       + ["chi2", "wall_s"])
        self.rows: dict[int, dict[str, str]] = {}
        if self.path.is_file() and self.path.stat().st_size > 0:
            with self.path.open(newline="") as fh:
                reader = csv.DictReader(fh)
                if reader.fieldnames != self.header:
                    raise ConfigError("table", str(self.path), "holds trials of other parameters or targets; "
                                      "give another table or delete it")
                for row in reader:
                    if row["fingerprint"] == fingerprint:
                        self.rows[int(row["trial"])] = row

    def find(self, index: int, values: Mapping[str, float]) -> Trial | None:
        row = self.rows.get(index)
        if row is None or any(float(row[p.name]) != values[p.name] for p in self.params):
            return None
        sim = {t.name: float(row[t.name]) for t in self.targets}
        se = {t.name: float(row[f"{t.name}_se"]) for t in self.targets}
        return Trial(index, row["phase"], dict(values), sim, se, float(row["chi2"]), float(row["wall_s"]), True)

    def add(self, trial: Trial) -> None:
        new = not self.path.is_file() or self.path.stat().st_size == 0
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with self.path.open("a", newline="") as fh:
            w = csv.writer(fh)
            if new:
                w.writerow(self.header)
            w.writerow([trial.index, trial.phase, self.fingerprint, *(repr(trial.values[p.name]) for p in self.params),
                        *(repr(trial.simulated[t.name]) for t in self.targets),
                        *(repr(trial.se[t.name]) for t in self.targets), repr(trial.chi2), repr(trial.wall_s)])


def _features(u: np.ndarray, kind: str) -> np.ndarray:
    """Columns of the response surface: 1, u_j, (u_j^2), (u_i u_j)."""
    cols = [np.ones(len(u)), *u.T]
    if kind in ("squares", "full"):
        cols += [x * x for x in u.T]
    if kind == "full":
        d = u.shape[1]
        cols += [u[:, i] * u[:, j] for i in range(d) for j in range(i + 1, d)]
    return np.column_stack(cols)


def _surface_kind(n: int, d: int) -> str:
    full = 1 + 2 * d + d * (d - 1) // 2
    if n >= full + 1:
        return "full"
    if n >= 1 + 2 * d + 1:
        return "squares"
    return "linear"


def fit_surfaces(u: np.ndarray, trials: Sequence[Trial], targets: Sequence[Target]) -> Callable[[np.ndarray], np.ndarray]:
    """y(u) for every target (rows of u -> (n, n_targets)), weighted least squares (module notes)."""
    kind = _surface_kind(len(u), u.shape[1])
    X = _features(u, kind)
    coefs, logs = [], []
    for t in targets:
        y = np.array([tr.simulated[t.name] for tr in trials])
        s2 = np.array([t.uncertainty ** 2 + (tr.se[t.name] if math.isfinite(tr.se[t.name]) else 0.0) ** 2
                       for tr in trials])
        ok = np.isfinite(y)
        log = t.value > 0.0 and bool(np.all(y[ok] > 0.0))  # a positive quantity: its logarithm (notes)
        w = (y[ok] if log else 1.0) / np.sqrt(s2[ok])
        rhs = np.log(y[ok]) if log else y[ok]
        coefs.append(np.linalg.lstsq(X[ok] * w[:, None], rhs * w, rcond=None)[0])
        logs.append(log)
    C = np.array(coefs).T
    logs = np.array(logs)

    def predict(v: np.ndarray) -> np.ndarray:
        f = _features(np.atleast_2d(v), kind) @ C
        return np.where(logs, np.exp(np.clip(f, -700.0, 700.0)), f)

    return predict


def search(params: Sequence[Parameter], targets: Sequence[Target],
           evaluate: Callable[[int, dict[str, float]], tuple[dict[str, float], dict[str, float]]],
           table: TrialTable, *, trials: int, initial: int, seed: int = 1,
           on_trial: Callable[[Trial], None] | None = None) -> CalibrationResult:
    """Run (or resume from ``table``) the calibration of the module notes. ``evaluate(index, values)``
    runs one trial and returns (simulated, standard errors) per target name."""
    import time

    from scipy import optimize
    from scipy.stats import qmc

    d = len(params)
    if d == 0 or not targets:
        raise ConfigError("parameters", d, "give at least one parameter and one target")
    if initial < 2 or trials < initial:
        raise ConfigError("search.initial", initial, f"allowed range 2 <= initial <= trials = {trials}")
    import warnings

    sobol = qmc.Sobol(d, scramble=True, seed=seed)
    with warnings.catch_warnings():  # balance needs 2^m points; a budget of trials rarely is one
        warnings.simplefilter("ignore", UserWarning)
        design = list(sobol.random(initial))
        spare = list(sobol.random(max(trials, 8)))
    done: list[Trial] = []
    us: list[np.ndarray] = []

    def run(index: int, u: np.ndarray, phase: str) -> None:
        values = {p.name: p.value(float(x)) for p, x in zip(params, u)}
        trial = table.find(index, values)
        if trial is None:
            t0 = time.perf_counter()
            try:
                sim, se = evaluate(index, values)
            except ValueError as exc:  # a test that measures nothing here (a heap too flat to fit): no value
                sim, se, phase = {}, {}, f"failed: {' '.join(str(exc).split())[:120]}"
            sim = {t.name: float(sim.get(t.name, float("nan"))) for t in targets}
            se = {t.name: float(se.get(t.name, 0.0)) for t in targets}
            trial = Trial(index, phase, values, sim, se, chi2(targets, sim, se), time.perf_counter() - t0)
            table.add(trial)
        done.append(trial)
        us.append(np.array([p.scaled(trial.values[p.name]) for p in params]))
        if on_trial:
            on_trial(trial)

    for k, u in enumerate(design):
        run(k, u, "design")
    converged = False
    for k in range(initial, trials):
        U = np.array(us)
        ok = [i for i, t in enumerate(done) if math.isfinite(t.chi2)]
        predict = fit_surfaces(U[ok], [done[i] for i in ok], targets)
        m = np.array([t.value for t in targets])
        s = np.array([t.uncertainty for t in targets])

        def objective(v):
            return float(np.sum(((predict(v)[0] - m) / s) ** 2))

        starts = [U[int(np.argmin([t.chi2 for t in done]))]] + list(np.array(design))
        best_u, best_f = None, float("inf")
        for x0 in starts:
            res = optimize.minimize(objective, x0, method="L-BFGS-B", bounds=[(0.0, 1.0)] * d)
            if res.fun < best_f - 1e-12:
                best_u, best_f = np.clip(res.x, 0.0, 1.0), float(res.fun)
        dist = np.linalg.norm(U - best_u, axis=1) if best_u is not None else None
        if dist is not None and dist.min() < MIN_DISTANCE and int(np.argmin(dist)) == int(np.argmin(
                [t.chi2 for t in done])):
            converged = True  # the surfaces point back at the best trial: nothing new to learn there
            break
        if dist is None or dist.min() < MIN_DISTANCE:
            best_u = spare.pop(0)
            phase = "explore"
        else:
            phase = "surface"
        run(k, np.array([round(float(x), 12) for x in best_u]), phase)

    if not any(math.isfinite(t.chi2) for t in done):
        raise ConfigError("targets", "(all trials)", "no trial measured every target: widen or move the "
                          "parameters' ranges (see the table's phase column)")
    best = min(done, key=lambda t: t.chi2)
    resid = {}
    for t in targets:
        se = best.se[t.name] if math.isfinite(best.se[t.name]) else 0.0
        resid[t.name] = (best.simulated[t.name] - t.value) / math.sqrt(t.uncertainty ** 2 + se ** 2)
    post = _posterior_sd(np.array(us), done, params, targets, best)
    unidentified = [p for p, v in post.items() if not v <= UNIDENTIFIED_SD]
    return CalibrationResult(trials=done, best=best, residuals=resid, posterior_sd=post, unidentified=unidentified,
                             table=str(table.path), converged=converged)


def _posterior_sd(U: np.ndarray, done: Sequence[Trial], params: Sequence[Parameter], targets: Sequence[Target],
                  best: Trial) -> dict[str, float]:
    """sqrt(diag((J^T J + I)^-1)) at the best trial (module notes), J by central differences of the surfaces."""
    ok = [i for i, t in enumerate(done) if math.isfinite(t.chi2)]
    if len(ok) < 2:
        return {p.name: float("nan") for p in params}
    predict = fit_surfaces(U[ok], [done[i] for i in ok], targets)
    u0 = np.array([p.scaled(best.values[p.name]) for p in params])
    s = np.array([t.uncertainty for t in targets])
    h = 0.05
    J = np.empty((len(targets), len(params)))
    for j in range(len(params)):
        up, dn = u0.copy(), u0.copy()
        up[j] = min(u0[j] + h, 1.0)
        dn[j] = max(u0[j] - h, 0.0)
        J[:, j] = (predict(up)[0] - predict(dn)[0]) / (up[j] - dn[j]) / s
    cov = np.linalg.inv(J.T @ J + np.eye(len(params)))
    return {p.name: float(math.sqrt(cov[j, j])) for j, p in enumerate(params)}
