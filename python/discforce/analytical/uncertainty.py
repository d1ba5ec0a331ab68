"""Soil uncertainty: soil parameters as distributions, forces as a median and a 5-95 % band.

The paper does not state the continuum soil parameters of its model (spec, Inputs), so a prediction
for its soil is only as good as a guess of them. A ranges file gives each uncertain parameter a
distribution; the others keep the values of a base soil:

.. code-block:: toml

    samples = 64            # Latin hypercube samples (default 64)
    seed = 0                # same seed, same samples, same numbers
    base = "sandy-loam-ttt" # soil preset name or TOML file (default sandy-loam-ttt)

    [ranges]
    cohesion = { low = "5 kPa", high = "13 kPa" }                  # uniform
    phi = { mode = "35 deg", low = "31 deg", high = "39 deg" }     # triangular
    bulk_density = { mean = "1860 kg/m^3", sd = "40 kg/m^3" }      # normal, cut at 3 sd

Keys are :class:`Soil` fields, values in any unit that field accepts. Samples are a Latin hypercube
(McKay, Beckman and Conover 1979; ``scipy.stats.qmc.LatinHypercube``) mapped through each marginal's
inverse distribution function, so the parameters are independent. A sample with delta > phi cannot be a
soil; a ranges file that allows one is rejected. The model runs once over all settings and samples
(:func:`predict_many`); its curved factors are interpolated over the sampled phi and delta
(:mod:`factor_table`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import stats
from scipy.stats import qmc

from discforce.analytical.inputs import Options, Soil
from discforce.errors import ConfigError
from discforce.config.schema import SI, load_toml, validate

QUANTILES = (5.0, 50.0, 95.0)
DEFAULT_SAMPLES = 64
ALLOWED_TOP = {"samples", "seed", "base", "ranges"}


@dataclass(frozen=True)
class Marginal:
    """One parameter's distribution, SI: uniform(low, high), triangular(low, mode, high) or
    normal(mean, sd) cut at mean +- 3 sd."""

    name: str
    kind: str
    a: float
    b: float
    c: float = math.nan

    @property
    def bounds(self) -> tuple[float, float]:
        if self.kind == "normal":
            return self.a - 3 * self.b, self.a + 3 * self.b
        if self.kind == "triangular":
            return self.a, self.c
        return self.a, self.b

    def ppf(self, u: np.ndarray) -> np.ndarray:
        if self.kind == "uniform":
            return self.a + u * (self.b - self.a)
        if self.kind == "triangular":
            lo, mode, hi = self.a, self.b, self.c
            return stats.triang(c=(mode - lo) / (hi - lo), loc=lo, scale=hi - lo).ppf(u)
        return stats.truncnorm(-3.0, 3.0, loc=self.a, scale=self.b).ppf(u)


@dataclass(frozen=True)
class SoilRanges:
    base: Soil
    base_name: str
    marginals: tuple[Marginal, ...]
    samples: int
    seed: int

    def sample(self) -> list[Soil]:
        """The sampled soils (deterministic for the seed)."""
        d = len(self.marginals)
        if d == 0:
            return [self.base]
        u = qmc.LatinHypercube(d=d, seed=self.seed).random(self.samples)
        cols = {m.name: m.ppf(u[:, i]) for i, m in enumerate(self.marginals)}
        base = self.base.model_dump()
        out = []
        for i in range(self.samples):
            vals = {k: SI(v) if isinstance(v, float) else v for k, v in base.items()}
            vals.update({k: SI(float(v[i])) for k, v in cols.items()})
            out.append(validate(Soil, vals, where="sampled soil"))
        return out


def _si(field: str, value, where: str) -> float:
    """A value in the units of Soil.<field>, as SI (checked against the field's range alone: delta is
    read with phi at its upper limit, phi with delta = 0; delta <= phi is checked over the ranges)."""
    extra = {"phi": "49.9 deg"} if field == "delta" else {"delta": "0 deg"} if field == "phi" else {}
    return float(getattr(validate(Soil, {**extra, field: value}, where=where), field))


def load_ranges(path: str | Path) -> SoilRanges:
    """Read a ranges file (see the module notes); bad input is a ConfigError naming the key."""
    from discforce.analytical.presets import soil_preset

    data = load_toml(path)
    where = str(path)
    extra = set(data) - ALLOWED_TOP
    if extra:
        raise ConfigError(f"{where}.{sorted(extra)[0]}", data[sorted(extra)[0]], "unknown key (allowed: "
                          + ", ".join(sorted(ALLOWED_TOP)) + ")")
    samples = data.get("samples", DEFAULT_SAMPLES)
    if not isinstance(samples, int) or isinstance(samples, bool) or not 2 <= samples <= 4096:
        raise ConfigError(f"{where}.samples", samples, "allowed range 2 <= value <= 4096 (an integer)")
    seed = data.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise ConfigError(f"{where}.seed", seed, "a non-negative integer")
    base_name = data.get("base", "sandy-loam-ttt")
    base = soil_preset(str(base_name))
    ranges = data.get("ranges", {})
    if not isinstance(ranges, dict) or not ranges:
        raise ConfigError(f"{where}.ranges", ranges, "a table of Soil fields, each {low, high}, "
                          "{low, mode, high} or {mean, sd}")
    marginals = []
    for name, spec in ranges.items():
        key = f"{where}.ranges.{name}"
        if name not in Soil.model_fields:
            raise ConfigError(key, spec, f"unknown soil field (allowed: {', '.join(Soil.model_fields)})")
        if not isinstance(spec, dict):
            raise ConfigError(key, spec, "a table {low, high}, {low, mode, high} or {mean, sd}")
        keys = set(spec)
        if keys == {"low", "high"}:
            lo, hi = (_si(name, spec[k], key) for k in ("low", "high"))
            m = Marginal(name, "uniform", lo, hi)
            ok = hi > lo
        elif keys == {"low", "mode", "high"}:
            lo, mode, hi = (_si(name, spec[k], key) for k in ("low", "mode", "high"))
            m = Marginal(name, "triangular", lo, mode, hi)
            ok = lo <= mode <= hi and hi > lo
        elif keys == {"mean", "sd"}:
            mean = _si(name, spec["mean"], key)
            sd = _si(name, spec["sd"], key)  # a spread in the same unit (a small value of the field)
            m = Marginal(name, "normal", mean, sd)
            ok = sd > 0
            if ok:
                for bound in m.bounds:  # the cut normal must stay in the field's range
                    _si(name, SI(bound), key)
        else:
            raise ConfigError(key, spec, "give {low, high} (uniform), {low, mode, high} (triangular) or "
                              "{mean, sd} (normal, cut at 3 sd)")
        if not ok:
            raise ConfigError(key, spec, "low < high (and low <= mode <= high; sd > 0)")
        marginals.append(m)
    by = {m.name: m for m in marginals}
    phi_lo = by["phi"].bounds[0] if "phi" in by else base.phi
    delta_hi = by["delta"].bounds[1] if "delta" in by else base.delta
    if delta_hi > phi_lo + 1e-12:
        raise ConfigError(f"{where}.ranges.delta", f"up to {math.degrees(delta_hi):g} deg",
                          f"the ranges allow delta > phi (phi from {math.degrees(phi_lo):g} deg); "
                          "keep delta's upper end at or below phi's lower end")
    return SoilRanges(base, str(base_name), tuple(marginals), samples, seed)


def soil_sample_arrays(soils: list[Soil]) -> dict:
    """Arrays (N,) of the predict_many soil keys for a list of soils."""
    return {"gamma": np.array([s.unit_weight for s in soils]), "c": np.array([s.cohesion for s in soils]),
            "c_a": np.array([s.adhesion for s in soils]), "phi": np.array([s.phi for s in soils]),
            "delta": np.array([s.delta for s in soils]), "q": np.array([s.surcharge for s in soils]),
            "repose": np.array([s.repose_angle for s in soils])}


def predict_bands(ranges: SoilRanges, sweep_deg, tilt_deg, depth=0.067, speed=2.0 / 3.6, rpm=None,
                  predict_rotation=False, disc=None, options: Options | None = None) -> dict:
    """Quantiles (5, 50, 95 %) over the soil samples of D, V, S (N) and rpm at each setting.

    Returns {"draught_N": (3, S) array, ...} with rows for the 5 %, 50 % (median) and 95 % quantiles,
    and "samples": the number of soils.
    """
    from discforce.analytical.vectorised import predict_many

    soils = ranges.sample()
    N = len(soils)
    b, t, d, v = (np.atleast_1d(np.asarray(x, float)) for x in (sweep_deg, tilt_deg, depth, speed))
    r = np.nan if rpm is None else rpm
    b, t, d, v, r = np.broadcast_arrays(b, t, d, v, np.atleast_1d(np.asarray(r, float)))
    S = b.shape[0]
    arr = soil_sample_arrays(soils)
    tile = lambda x: np.tile(np.asarray(x, float), N)  # noqa: E731  setting-major within each sample
    soil_rep = {k: np.repeat(val, S) for k, val in arr.items()}
    p = predict_many(tile(b), tile(t), tile(d), tile(v), rpm=None if rpm is None else tile(r),
                     predict_rotation=predict_rotation, soil=soil_rep, disc=disc, options=options)
    out = {"samples": N}
    for k in ("draught_N", "vertical_N", "side_N", "rpm"):
        vals = getattr(p, k).reshape(N, S)
        out[k] = np.percentile(vals, QUANTILES, axis=0)
    return out
