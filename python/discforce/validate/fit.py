"""Fit the soil's continuum parameters to measured forces.

The semi-analytical model needs cohesion c, adhesion c_a, internal friction phi and soil-metal
friction delta, which Khosravani et al. (2023) do not state (``analytical-model.md``, Inputs). This
module estimates any subset of them from a table of measured draught, vertical and side forces by
bounded nonlinear least squares:

    minimise  sum_i r_i(p)^2,   r_i = (F_pred,i(p) - F_meas,i) / sigma_i

over every measured value i (rows x components, missing ones skipped), with sigma_i = 1 N
(``weights="none"``, the default) or the replicates' standard deviation (``weights="sd"``).
Solver: :func:`scipy.optimize.least_squares` (trust-region reflective) on x = (p - lo)/(hi - lo), the
parameters scaled to [0, 1] by their bounds, with a finite-difference Jacobian.

Uncertainty (linearised, e.g. Bates and Watts 1988, Nonlinear Regression Analysis, ch. 2):
covariance C = s^2 (J^T J)^-1 with J = dr/dp at the solution and s^2 = sum r_i^2 / (n - k) (n values,
k parameters); 95 % interval p +/- t_{0.975, n-k} sqrt(C_jj). Intervals are meaningful when the
parameters are identifiable (J of full rank, reported by ``condition``) and the solution is not on a
bound.

Hold-out score: ``holdout=K`` fits on all rows but K chosen with a fixed seed and reports R^2 (1:1 line,
pooled over components) on the K left out; ``folds=K`` does K-fold cross-validation with the same
seeded shuffle and scores the pooled out-of-fold predictions.

delta <= phi is required by :class:`discforce.analytical.inputs.Soil`; while fitting, a trial delta
above phi is evaluated at delta = phi.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
from scipy import optimize, stats

from discforce.errors import ConfigError
from discforce.config.units import parse_quantity
from discforce.validate.measured import COMPONENTS, Measured
from discforce.validate.metrics import Metrics, compare
from discforce.validate.predictions import default_soil, evaluate, get_predict

ALIASES = {"c": "cohesion", "cohesion": "cohesion", "c_a": "adhesion", "ca": "adhesion", "adhesion": "adhesion",
           "phi": "phi", "delta": "delta"}
PARAMS = ("cohesion", "adhesion", "phi", "delta")
SYMBOL = {"cohesion": "c", "adhesion": "c_a", "phi": "phi", "delta": "delta"}
# unit shown at the edge and its SI factor
EDGE_UNIT = {"cohesion": ("kPa", 1e3), "adhesion": ("kPa", 1e3),
             "phi": ("deg", math.pi / 180.0), "delta": ("deg", math.pi / 180.0)}
DIMENSION = {"cohesion": "pressure", "adhesion": "pressure", "phi": "angle", "delta": "angle"}
# default search bounds (SI): wide enough for dry to moist agricultural soils (choice)
DEFAULT_BOUNDS = {"cohesion": (0.0, 50e3), "adhesion": (0.0, 30e3),
                  "phi": (math.radians(15.0), math.radians(48.0)), "delta": (math.radians(2.0), math.radians(45.0))}
# ranges the Soil model accepts (SI)
_SOIL_RANGE = {"cohesion": (0.0, 1e6), "adhesion": (0.0, 1e6), "phi": (0.0, math.radians(50.0)),
               "delta": (0.0, math.radians(50.0))}


def canonical_params(params) -> tuple[str, ...]:
    """Parameter names with aliases resolved (c, c_a/ca, phi, delta); a comma string is accepted."""
    if isinstance(params, str):
        params = [p for p in params.replace(" ", "").split(",") if p]
    out: list[str] = []
    for p in params:
        key = ALIASES.get(str(p).strip().lower())
        if key is None:
            raise ConfigError("fit.params", p, "allowed: " + ", ".join(["c", "c_a", "phi", "delta"]) +
                              " (or cohesion, adhesion)")
        if key in out:
            raise ConfigError("fit.params", p, "parameter given twice")
        out.append(key)
    if not out:
        raise ConfigError("fit.params", params, "give at least one parameter")
    return tuple(out)


def _bound_value(name: str, raw: Any) -> float:
    dim = DIMENSION[name]
    if dim == "angle" and isinstance(raw, (int, float)) and not isinstance(raw, bool):
        raw = f"{raw} deg"
    try:
        return parse_quantity(raw, dim)
    except ValueError as exc:
        raise ConfigError(f"fit.bounds.{name}", raw, str(exc)) from None


def resolve_bounds(params: tuple[str, ...], bounds: dict | None) -> dict[str, tuple[float, float]]:
    """SI bounds per parameter: the defaults, overridden by ``bounds`` ({name or alias: (lo, hi)};
    pressures bare Pa or "9 kPa", angles bare degrees or "0.6 rad")."""
    out = {p: DEFAULT_BOUNDS[p] for p in params}
    for key, pair in (bounds or {}).items():
        name = canonical_params([key])[0]
        if name not in params:
            raise ConfigError(f"fit.bounds.{key}", pair, "bounds for a parameter that is not fitted")
        try:
            lo_raw, hi_raw = pair
        except (TypeError, ValueError):
            raise ConfigError(f"fit.bounds.{key}", pair, "expected a pair (low, high)") from None
        out[name] = (_bound_value(name, lo_raw), _bound_value(name, hi_raw))
    for name, (lo, hi) in out.items():
        rlo, rhi = _SOIL_RANGE[name]
        u, f = EDGE_UNIT[name]
        if not lo < hi:
            raise ConfigError(f"fit.bounds.{name}", (lo / f, hi / f), f"need low < high ({u})")
        if lo < rlo or hi > rhi or (name == "phi" and (lo <= 0 or hi >= rhi)) or (name == "delta" and hi >= rhi):
            raise ConfigError(f"fit.bounds.{name}", (lo / f, hi / f),
                              f"allowed range {rlo / f:g} .. {rhi / f:g} {u} (the Soil model's range)")
    return out


@dataclass(frozen=True)
class ParamEstimate:
    """One fitted parameter, SI: value, standard error, 95 % interval [ci_low, ci_high]; unit/scale for display."""

    name: str
    value: float
    stderr: float
    ci_low: float
    ci_high: float
    at_bound: bool

    @property
    def symbol(self) -> str:
        return SYMBOL[self.name]

    @property
    def unit(self) -> str:
        return EDGE_UNIT[self.name][0]

    def edge(self, x: float) -> float:
        """An SI value of this parameter in its display unit (kPa or deg)."""
        return x / EDGE_UNIT[self.name][1]

    def to_dict(self) -> dict:
        def f(x):
            return None if not math.isfinite(x) else self.edge(x)

        return {"name": self.name, "symbol": self.symbol, "unit": self.unit, "value": f(self.value),
                "stderr": f(self.stderr), "ci95": [f(self.ci_low), f(self.ci_high)], "at_bound": self.at_bound}


@dataclass
class HoldoutScore:
    """Score on rows not used in the fit: R^2 (1:1 line) and RMSE pooled over components."""

    kind: str  # "holdout" or "kfold"
    k: int
    rows: list[int]  # file line numbers of the held-out rows ("holdout") or of all rows ("kfold")
    r2: float
    r2_pearson: float
    rmse_N: float
    n: int
    folds: list[dict] = field(default_factory=list)

    def to_dict(self) -> dict:
        def f(x):
            return None if isinstance(x, float) and not math.isfinite(x) else x

        return {"kind": self.kind, "k": self.k, "rows": self.rows, "r2": f(self.r2), "r2_pearson": f(self.r2_pearson),
                "rmse_N": f(self.rmse_N), "n": self.n, "folds": self.folds}


@dataclass
class SoilFit:
    """Result of :func:`fit_soil`: estimates with 95 % intervals, the fitted Soil and the fit's scores."""

    params: list[ParamEstimate]
    soil: Any
    metrics: dict[str, Metrics]  # per component and "pooled", fitted model vs all rows used
    n_values: int
    dof: int
    cost: float  # 0.5 sum r_i^2 at the solution
    condition: float  # condition number of J^T J (scaled); large: parameters not identifiable
    success: bool
    message: str
    nfev: int
    weights: str
    holdout: HoldoutScore | None = None
    warnings: list[str] = field(default_factory=list)

    @property
    def r2(self) -> float:
        return self.metrics["pooled"].r2

    def estimate(self, name: str) -> ParamEstimate:
        key = canonical_params([name])[0]
        return next(p for p in self.params if p.name == key)

    def to_dict(self) -> dict:
        return {"params": [p.to_dict() for p in self.params],
                "r2": self.metrics["pooled"].to_dict()["r2"],
                "metrics": {k: v.to_dict() for k, v in self.metrics.items()},
                "n_values": self.n_values, "dof": self.dof, "cost": self.cost,
                "condition": self.condition if math.isfinite(self.condition) else None,
                "success": self.success, "message": self.message, "nfev": self.nfev, "weights": self.weights,
                "holdout": None if self.holdout is None else self.holdout.to_dict(), "warnings": self.warnings}


def _soil_with(base, names: tuple[str, ...], values: np.ndarray):
    """A copy of ``base`` with the parameters set (SI values inside the Soil model's ranges, checked by
    :func:`resolve_bounds`), delta capped at phi. A copy, not a re-validation: re-reading stored
    radians through the edge validators would take them for degrees."""
    update = {n: float(v) for n, v in zip(names, values)}
    phi = update.get("phi", base.phi)
    if update.get("delta", base.delta) > phi:
        update["delta"] = phi
    return base.model_copy(update=update)


def _targets(measured: Measured, weights: str):
    """Measured values stacked component-major, their sigmas, and the mask of rows x components."""
    mask = {c: np.isfinite(measured.forces[c]) for c in COMPONENTS}
    y = np.concatenate([measured.forces[c][mask[c]] for c in COMPONENTS])
    if weights == "sd":
        sd = np.concatenate([measured.sd[c][mask[c]] for c in COMPONENTS])
        good = np.isfinite(sd) & (sd > 0)
        fill = float(np.median(sd[good])) if good.any() else 1.0
        sigma = np.where(good, sd, fill)
    elif weights == "none":
        sigma = np.ones_like(y)
    else:
        raise ConfigError("fit.weights", weights, "allowed: none, sd")
    return y, sigma, mask


def _fit_core(measured: Measured, names, lo, hi, model, base_soil, disc, options, weights, starts, seed):
    ops = measured.operations()
    y, sigma, mask = _targets(measured, weights)
    span = hi - lo

    def predict_stack(p: np.ndarray) -> np.ndarray:
        soil = _soil_with(base_soil, names, p)
        ev = evaluate(model, ops, soil, disc, options)
        return np.concatenate([ev[c][mask[c]] for c in COMPONENTS])

    def residuals(x: np.ndarray) -> np.ndarray:
        f = predict_stack(lo + x * span)
        r = (f - y) / sigma
        bad = ~np.isfinite(r)
        if bad.any():  # a model failure is a large residual, not a crash of the solver
            r[bad] = 1e3 * (np.abs(y[bad]) / sigma[bad] + 1.0)
        return r

    base_vals = np.array([getattr(base_soil, n) for n in names], dtype=float)
    x_starts = [np.clip((base_vals - lo) / span, 0.05, 0.95)]
    rng = np.random.default_rng(seed)
    for _ in range(max(0, starts - 1)):
        x_starts.append(rng.uniform(0.1, 0.9, size=len(names)))
    best = None
    nfev = 0
    for x0 in x_starts:
        res = optimize.least_squares(residuals, x0, bounds=(np.zeros(len(names)), np.ones(len(names))),
                                     method="trf", x_scale=1.0, diff_step=1e-4, xtol=1e-10, ftol=1e-10,
                                     gtol=1e-10, max_nfev=200 * (len(names) + 1))
        nfev += res.nfev
        if best is None or res.cost < best.cost:
            best = res
    return best, nfev, y, sigma, mask, predict_stack


def _score(measured: Measured, pred: dict[str, np.ndarray]) -> Metrics:
    return compare({c: pred[c] for c in COMPONENTS}, measured.forces)["pooled"]


def fit_soil(measured: Measured, params=PARAMS, bounds: dict | None = None, holdout: int | None = None,
             model: Callable | None = None, base_soil=None, disc=None, options=None, weights: str = "none",
             folds: int | None = None, seed: int = 0, starts: int = 1) -> SoilFit:
    """Estimate soil parameters from measured forces (method in the module docstring).

    measured: the table (:func:`discforce.validate.measured.load_measured`). params: names or aliases
    (c, c_a, phi, delta), or a comma string. bounds: {name: (lo, hi)}, pressures in Pa or "9 kPa",
    angles in degrees or "0.6 rad" (defaults :data:`DEFAULT_BOUNDS`). holdout: K rows left out of the
    fit and scored (seeded choice). folds: K-fold cross-validation instead. model: the force model
    (default :func:`discforce.analytical.predict`). base_soil: the soil whose other parameters are
    kept, and the start of the search (default the TTT preset). starts: number of starting points
    (the first is base_soil, the others seeded random) -- the lowest cost wins.
    """
    if model is None:
        model = get_predict()
        if model is None:
            raise ConfigError("fit.model", "analytical", "the semi-analytical model is not installed")
    names = canonical_params(params)
    b = resolve_bounds(names, bounds)
    lo = np.array([b[n][0] for n in names])
    hi = np.array([b[n][1] for n in names])
    base_soil = default_soil() if base_soil is None else base_soil
    k = len(names)
    n_values = measured.n_values
    if n_values <= k:
        raise ConfigError("measured", f"{n_values} force values",
                          f"too few to fit {k} parameters with an uncertainty: need more than {k}")
    if holdout is not None and folds is not None:
        raise ConfigError("fit.holdout", holdout, "give either a hold-out count or a number of folds, not both")

    res, nfev, y, sigma, mask, predict_stack = _fit_core(measured, names, lo, hi, model, base_soil, disc, options,
                                                         weights, starts, seed)
    p_hat = lo + res.x * (hi - lo)
    dof = n_values - k
    r = res.fun
    s2 = float(np.sum(r**2)) / dof
    span = hi - lo
    JtJ = res.jac.T @ res.jac  # in the scaled x; d r/d p = J_x / span, so C_p = span C_x span
    warnings: list[str] = []
    # identifiability from the singular values of the scaled Jacobian (columns O(1) by the bound scaling)
    _, sv, vt = np.linalg.svd(res.jac, full_matrices=False)
    cond = float((sv[0] / sv[-1]) ** 2) if sv[-1] > 0 else math.inf
    unidentified = np.zeros(k, dtype=bool)
    if not math.isfinite(cond) or cond > 1e12:
        null = vt[sv <= sv[0] * 1e-6] if sv[0] > 0 else vt
        unidentified = np.any(np.abs(null) > 1e-3, axis=0)
        warnings.append("J^T J is (nearly) singular: " + ", ".join(n for n, u in zip(names, unidentified) if u) +
                        " not identifiable from these data (infinite intervals)")
        cov_x = s2 * np.linalg.pinv(JtJ)
    else:
        cov_x = s2 * np.linalg.inv(JtJ)
    cov = cov_x * np.outer(span, span)
    se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    se[unidentified] = math.inf
    t = float(stats.t.ppf(0.975, dof))
    ests = []
    for i, n in enumerate(names):
        at_bound = bool(res.x[i] < 1e-6 or res.x[i] > 1 - 1e-6 or res.active_mask[i] != 0)
        if at_bound:
            warnings.append(f"{n} ended on its bound {('low' if res.x[i] < 0.5 else 'high')}: "
                            "its interval is not a valid 95 % interval; widen the bounds")
        ests.append(ParamEstimate(name=n, value=float(p_hat[i]), stderr=float(se[i]),
                                  ci_low=float(p_hat[i] - t * se[i]), ci_high=float(p_hat[i] + t * se[i]),
                                  at_bound=at_bound))
    if "delta" in names and "phi" in names:
        d, ph = p_hat[names.index("delta")], p_hat[names.index("phi")]
        if d >= ph - 1e-9:
            warnings.append("delta reached phi (the soil model requires delta <= phi)")
    soil = _soil_with(base_soil, names, p_hat)
    ev = evaluate(model, measured.operations(), soil, disc, options)
    met = compare({c: ev[c] for c in COMPONENTS}, measured.forces)

    fit = SoilFit(params=ests, soil=soil, metrics=met, n_values=n_values, dof=dof, cost=float(res.cost),
                  condition=cond, success=bool(res.success), message=str(res.message), nfev=nfev, weights=weights,
                  warnings=warnings)
    if holdout is not None:
        fit.holdout = _holdout(measured, int(holdout), names, lo, hi, model, base_soil, disc, options, weights,
                               starts, seed)
    elif folds is not None:
        fit.holdout = _kfold(measured, int(folds), names, lo, hi, model, base_soil, disc, options, weights,
                             starts, seed)
    return fit


def _fit_subset(train: Measured, names, lo, hi, model, base_soil, disc, options, weights, starts, seed):
    if train.n_values <= len(names):
        raise ConfigError("fit.holdout", f"{len(train)} rows left to fit",
                          f"too few force values ({train.n_values}) to fit {len(names)} parameters")
    res, *_ = _fit_core(train, names, lo, hi, model, base_soil, disc, options, weights, starts, seed)
    return _soil_with(base_soil, names, lo + res.x * (hi - lo))


def _holdout(measured, K, names, lo, hi, model, base_soil, disc, options, weights, starts, seed) -> HoldoutScore:
    n = len(measured)
    if not 1 <= K < n:
        raise ConfigError("fit.holdout", K, f"allowed range 1 <= K < {n} (the number of rows)")
    perm = np.random.default_rng(seed).permutation(n)
    test = np.sort(perm[:K])
    train = np.sort(perm[K:])
    soil = _fit_subset(measured.subset(train), names, lo, hi, model, base_soil, disc, options, weights, starts, seed)
    held = measured.subset(test)
    m = _score(held, evaluate(model, held.operations(), soil, disc, options))
    return HoldoutScore(kind="holdout", k=K, rows=[int(x) for x in held.rows], r2=m.r2, r2_pearson=m.r2_pearson,
                        rmse_N=m.rmse_N, n=m.n)


def _kfold(measured, K, names, lo, hi, model, base_soil, disc, options, weights, starts, seed) -> HoldoutScore:
    n = len(measured)
    if not 2 <= K <= n:
        raise ConfigError("fit.folds", K, f"allowed range 2 <= K <= {n} (the number of rows)")
    perm = np.random.default_rng(seed).permutation(n)
    pred = {c: np.full(n, np.nan) for c in COMPONENTS}
    folds = []
    for f, test in enumerate(np.array_split(perm, K)):
        test = np.sort(test)
        train = np.setdiff1d(np.arange(n), test)
        soil = _fit_subset(measured.subset(train), names, lo, hi, model, base_soil, disc, options, weights,
                           starts, seed)
        held = measured.subset(test)
        ev = evaluate(model, held.operations(), soil, disc, options)
        for c in COMPONENTS:
            pred[c][test] = ev[c]
        fm = _score(held, ev)
        folds.append({"fold": f, "rows": [int(x) for x in held.rows], "rmse_N": fm.rmse_N, "n": fm.n})
    m = _score(measured, pred)
    return HoldoutScore(kind="kfold", k=K, rows=[int(x) for x in measured.rows], r2=m.r2, r2_pearson=m.r2_pearson,
                        rmse_N=m.rmse_N, n=m.n, folds=folds)
