"""Steady-state window of a disc run's force record, found automatically.

A disc run's force rises while the disc enters the bed, fluctuates about a steady level while it is
fully engaged, and falls as it leaves. The paper measured "over the steady state section of the
force vs. displacement graphs" (Khosravani et al. 2023, section 2.3) without saying how it was chosen;
the criterion here is ours and deterministic (no random numbers, no tuning per run).

Criterion
---------
1. **Engagement** (optional): with the disc centre's position x(t) and the bed's extent
   [x_in, x_out] along the travel direction, keep the samples where the whole footprint is inside the
   bed, ``x_in + h + margin <= x <= x_out - h - margin``, with h the footprint's half length along x
   (:func:`footprint_half_length`).
2. **Blocks.** The kept record is cut into ``n_blocks`` consecutive blocks of equal sample count
   (default 40); m_k is the mean of block k at the block's mean time c_k. The noise of a block mean,
   sigma_b, is estimated from the second differences d_k = m_(k+1) - 2 m_k + m_(k-1), whose variance is
   6 sigma_b^2 for independent block means: a linear ramp cancels out of them exactly. The estimate is
   the rms of the d_k / sqrt 6 after dropping those beyond 3 times a median-based scale (the corners
   where a ramp meets the plateau), and it has about nu = (number of d_k kept) / 2 degrees of freedom.
   Blocks should be longer than the force's correlation time (40 blocks over the engaged 3.5 m of the
   paper's 4 m bin at 2 km/h last about 0.16 s, 90 mm of travel, each); shorter blocks correlate, which
   makes sigma_b too small and the test stricter, never laxer.
3. **Steady window.** A run of K consecutive blocks (mean mu) is steady when both hold:

   * *band*: every block mean is within ``max(k sigma_b, rel_tol |mu|)`` of mu, with
     ``k = t_nu^-1(1 - alpha / (2K))`` (a two-sided test at level alpha over all K blocks, Bonferroni;
     Student's t because sigma_b is itself estimated);
   * *no trend*: the least-squares slope b of m_k on c_k is not significant,
     ``|b| <= z se_b`` with ``z = t_nu^-1(1 - alpha / 2)`` and ``se_b = sigma_b / sqrt(sum (c_k - c)^2)``,
     or the drift over the window ``|b| (c_last - c_first)`` is below ``rel_tol |mu|``.

   The longest steady run with ``K >= max(min_blocks, min_fraction n_blocks)`` is taken; among equally
   long ones the one with the smallest ``|b| / se_b``, then the earliest.
4. **Edges.** An end block of that run is dropped while it departs from mu by more than z sigma_b and
   the block outside it departs further on the same side (the run still holds the tail of a ramp);
   then ``guard_blocks`` blocks (default 1) are dropped at each end: a ramp whose departure from the
   plateau is below the noise cannot be told from it, and the guard removes such a tail whenever the
   ramp crosses that band within one block.

Limits, stated rather than hidden: a trend or a ramp tail smaller than the noise of a block mean cannot
be detected by any test; the shortest window (``min_fraction``, default 0.4 of the engaged record) is
long enough that a drift of a few sigma_b over it is significant, so a record that only ramps yields no
window instead of a short, falsely "steady" piece of the ramp. With strongly correlated noise the window
may reach about k sigma_b / |ramp slope| into a ramp; the mean it reports is then biased by less than
its band, well within the scatter.

The window's mean and standard deviation are those of the raw samples in it; ``se`` is the standard
error of the mean, sigma_b / sqrt(K). No steady window (a pure ramp, a record too short) gives ``None``.

Standard error from the autocorrelation
---------------------------------------
Force samples a millisecond apart are strongly correlated, so sd / sqrt(n) understates the error of
their mean. :func:`autocorrelated_standard_error` gives se = sqrt(s^2 tau / n), with s^2 the sample
variance and tau the integrated autocorrelation time in samples, tau = 1 + 2 sum_{k=1..M} rho_k, where
rho_k is the sample autocorrelation at lag k (computed by FFT) and M the smallest lag with
M >= c tau(M), c = 5 (the automatic window of Sokal, "Monte Carlo methods in statistical mechanics",
1997, section 3): past M the estimates of rho_k are mostly noise, and a window of 5 tau keeps the bias
below exp(-5) for an exponential decay. For AR(1) noise of lag-1 correlation phi, tau = (1 + phi) /
(1 - phi) exactly (tests/test_dem_steady_state.py checks the estimate against it). Written here because
neither numpy nor scipy has it (statsmodels' acf would still need the window).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Mapping, Sequence

import numpy as np
from scipy.stats import t as student_t
from discforce.config.constants import DEFAULT_N_BLOCKS, DEFAULT_MIN_FRACTION, DEFAULT_MIN_BLOCKS, DEFAULT_ALPHA, DEFAULT_REL_TOL, DEFAULT_GUARD_BLOCKS  # noqa: F401  (re-exported)

__all__ = [
    "SteadyWindow",
    "find_steady_window",
    "steady_state",
    "engaged_mask",
    "footprint_half_length",
    "integrated_autocorrelation_time",
    "autocorrelated_standard_error",
    "SOKAL_C",
    "DEFAULT_N_BLOCKS",
    "DEFAULT_MIN_FRACTION",
    "DEFAULT_MIN_BLOCKS",
    "DEFAULT_ALPHA",
    "DEFAULT_REL_TOL",
    "DEFAULT_GUARD_BLOCKS",
]


_MEDIAN_ABS_NORMAL = 0.6744897501960817  # median of |N(0, 1)|
_TRIM = 3.0  # second differences beyond this many robust scales are dropped from the noise estimate


@dataclass(frozen=True)
class SteadyWindow:
    """The steady part of one column: [t_start, t_end] (s), mean and sd of its samples, their count n,
    the standard error of the mean se, and the fitted slope (column unit per s)."""

    name: str
    t_start: float
    t_end: float
    mean: float
    sd: float
    n: int
    se: float
    slope: float

    def as_dict(self) -> dict[str, float | int | str]:
        return asdict(self)


SOKAL_C = 5.0  # window constant of the integrated autocorrelation time (Sokal 1997; module notes)


def integrated_autocorrelation_time(y: Sequence[float], c: float = SOKAL_C) -> float:
    """tau = 1 + 2 sum_{k=1..M} rho_k (in samples) with Sokal's window M >= c tau(M) (module notes).

    A constant series gives 1. A series shorter than its own window (no M < n with M >= c tau(M)) is
    too short to resolve its correlation; it gives the largest tau(M) over all M, which errs high (not
    tau(n - 1): the sample autocorrelations of a series less its mean sum to zero over all lags, so
    tau(n - 1) is about 0)."""
    y = np.asarray(y, dtype=float)
    n = y.size
    if n < 2:
        return 1.0
    d = y - y.mean()
    var = float(d @ d)
    if var == 0.0:
        return 1.0
    size = 1 << (2 * n - 1).bit_length()
    f = np.fft.rfft(d, size)
    acf = np.fft.irfft(f * np.conj(f), size)[:n] / var
    taus = 2.0 * np.cumsum(acf) - 1.0  # tau(M) = 1 + 2 sum_{k=1..M} rho_k, rho_0 = 1
    ok = np.arange(n) >= c * taus
    tau = float(taus[int(np.argmax(ok))]) if ok.any() else float(taus.max())
    return max(tau, 1.0 / n)


def autocorrelated_standard_error(y: Sequence[float], c: float = SOKAL_C) -> float:
    """Standard error of the mean of a correlated series: sqrt(s^2 tau / n) (module notes)."""
    y = np.asarray(y, dtype=float)
    if y.size < 2:
        return 0.0
    return math.sqrt(float(y.var(ddof=1)) * integrated_autocorrelation_time(y, c) / y.size)


def footprint_half_length(diameter: float, depth: float, sweep: float, thickness: float = 0.0) -> float:
    """Half the extent along x of a flat disc's part below the surface (m), tilt ignored.

    The chord at the surface is c = 2 sqrt(r^2 - (r - d)^2) in the disc's plane, which makes the angle
    sweep beta (rad) with the travel direction; the x extent is c |cos beta| + t |sin beta|. Add a
    ``margin`` in :func:`engaged_mask` to cover tilt and the soil disturbed ahead of the disc.
    """
    r = 0.5 * diameter
    if not 0.0 < depth <= r:
        raise ValueError(f"depth {depth!r} m must lie in (0, r = {r!r} m]")
    chord = 2.0 * math.sqrt(r * r - (r - depth) ** 2)
    return 0.5 * (chord * abs(math.cos(sweep)) + thickness * abs(math.sin(sweep)))


def engaged_mask(x: np.ndarray, bed_x: tuple[float, float], half_length: float = 0.0,
                 margin: float = 0.0) -> np.ndarray:
    """True where a tool centred at x with footprint half length h is inside [x_in, x_out] with margin."""
    x = np.asarray(x, dtype=float)
    lo, hi = float(min(bed_x)), float(max(bed_x))
    return (x >= lo + half_length + margin) & (x <= hi - half_length - margin)


def _check_series(t: np.ndarray, y: np.ndarray, name: str) -> None:
    if t.ndim != 1 or y.shape != t.shape:
        raise ValueError(f"{name}: time and values must be 1-D of equal length, got {t.shape} and {y.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
        raise ValueError(f"{name}: non-finite values in the record")
    if t.size > 1 and np.any(np.diff(t) <= 0.0):
        raise ValueError(f"{name}: time must increase strictly")


def _block_noise(m: np.ndarray) -> tuple[float, float]:
    """sigma_b of the block means from their trimmed second differences, and its degrees of freedom."""
    d = np.diff(m, n=2)
    scale = float(np.median(np.abs(d))) / _MEDIAN_ABS_NORMAL  # robust sd of d
    kept = d[np.abs(d) <= _TRIM * scale] if scale > 0.0 else d
    sigma = math.sqrt(float(np.mean(kept * kept)) / 6.0)
    return sigma, max(1.0, 0.5 * kept.size)


def find_steady_window(t: Sequence[float], y: Sequence[float], *, name: str = "y",
                       n_blocks: int = DEFAULT_N_BLOCKS, min_fraction: float = DEFAULT_MIN_FRACTION,
                       min_blocks: int = DEFAULT_MIN_BLOCKS, alpha: float = DEFAULT_ALPHA,
                       rel_tol: float = DEFAULT_REL_TOL,
                       guard_blocks: int = DEFAULT_GUARD_BLOCKS) -> SteadyWindow | None:
    """The steady window of one record y(t) by the module's criterion (steps 2-4), or None."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    _check_series(t, y, name)
    if not (0.0 < alpha < 1.0 and 0.0 <= min_fraction <= 1.0 and rel_tol >= 0.0 and guard_blocks >= 0):
        raise ValueError("need 0 < alpha < 1, 0 <= min_fraction <= 1, rel_tol >= 0, guard_blocks >= 0")
    m_blocks = min(int(n_blocks), t.size // 2)  # at least two samples per block
    if m_blocks < 3:
        return None
    k_min = max(int(min_blocks), math.ceil(min_fraction * m_blocks), 2 * guard_blocks + 2)
    if m_blocks < k_min:
        return None

    blocks = np.array_split(np.arange(t.size), m_blocks)
    m = np.array([y[b].mean() for b in blocks])
    c = np.array([t[b].mean() for b in blocks])
    sigma_b, nu = _block_noise(m)
    eps = 1e-12 * max(1.0, float(np.max(np.abs(m))))  # a constant record is steady
    z = float(student_t.ppf(1.0 - 0.5 * alpha, nu))

    best: tuple[int, int, float] | None = None  # (start block, K, |b|/se)
    for k in range(m_blocks, k_min - 1, -1):
        k_band = float(student_t.ppf(1.0 - alpha / (2.0 * k), nu))
        for a in range(0, m_blocks - k + 1):
            mk, ck = m[a:a + k], c[a:a + k]
            mu = float(mk.mean())
            band = max(k_band * sigma_b, rel_tol * abs(mu), eps)
            if float(np.max(np.abs(mk - mu))) > band:
                continue
            dc = ck - ck.mean()
            sxx = float(dc @ dc)
            slope = float(dc @ (mk - mu)) / sxx
            se_b = sigma_b / math.sqrt(sxx)
            drift = abs(slope) * (ck[-1] - ck[0])
            if abs(slope) > z * se_b + eps and drift > max(rel_tol * abs(mu), eps):
                continue
            tstat = abs(slope) / se_b if se_b > 0 else 0.0
            if best is None or tstat < best[2]:
                best = (a, k, tstat)
        if best is not None:
            break
    if best is None:
        return None

    a, k, _ = best
    first, last = a, a + k - 1
    mu = float(m[first:last + 1].mean())
    ramp = z * sigma_b

    def leads_out(edge: int, outside: int) -> bool:
        d_in, d_out = m[edge] - mu, m[outside] - mu
        return abs(d_in) > ramp and d_in * d_out > 0.0 and abs(d_out) > abs(d_in)

    while last - first + 1 > k_min and first > 0 and leads_out(first, first - 1):
        first += 1
    while last - first + 1 > k_min and last < m_blocks - 1 and leads_out(last, last + 1):
        last -= 1
    first, last = first + guard_blocks, last - guard_blocks
    idx = np.concatenate(blocks[first:last + 1])
    ts, ys = t[idx], y[idx]
    k_kept = last - first + 1
    dc = c[first:last + 1] - c[first:last + 1].mean()
    slope = float(dc @ (m[first:last + 1] - m[first:last + 1].mean())) / float(dc @ dc)
    return SteadyWindow(name=name, t_start=float(ts[0]), t_end=float(ts[-1]), mean=float(ys.mean()),
                        sd=float(ys.std(ddof=1)) if ys.size > 1 else 0.0, n=int(ys.size),
                        se=sigma_b / math.sqrt(k_kept), slope=slope)


def steady_state(t: Sequence[float], columns: Mapping[str, Sequence[float]], *,
                 x: Sequence[float] | None = None, bed_x: tuple[float, float] | None = None,
                 half_length: float = 0.0, margin: float = 0.0, common: bool = False,
                 **criteria) -> dict[str, SteadyWindow | None]:
    """Steady windows of several columns of one record (e.g. draught_N, vertical_N, side_N, torque_Nm, rpm).

    With ``x`` (disc centre, m) and ``bed_x`` = (x_in, x_out) the record is first restricted to the
    fully engaged part (step 1); ``criteria`` are :func:`find_steady_window`'s keywords. Each column gets
    its own window (None where it has none). With ``common=True`` every column is summarised over one
    window, the intersection of the columns' windows (all None when some column has none or they do not
    overlap), so that the forces are averaged over the same stretch of travel.
    """
    t = np.asarray(t, dtype=float)
    keep = np.ones(t.shape, dtype=bool)
    if (x is None) != (bed_x is None):
        raise ValueError("give both x and bed_x to restrict to the engaged part, or neither")
    if x is not None:
        xa = np.asarray(x, dtype=float)
        if xa.shape != t.shape:
            raise ValueError(f"x has shape {xa.shape}, time {t.shape}")
        keep = engaged_mask(xa, bed_x, half_length, margin)
        if keep.any():  # the longest contiguous engaged stretch
            edges = np.flatnonzero(np.diff(np.concatenate(([0], keep.astype(np.int8), [0]))))
            runs = edges.reshape(-1, 2)
            s, e = runs[np.argmax(runs[:, 1] - runs[:, 0])]
            keep = np.zeros_like(keep)
            keep[s:e] = True
    out: dict[str, SteadyWindow | None] = {}
    for name, values in columns.items():
        y = np.asarray(values, dtype=float)
        if y.shape != t.shape:
            raise ValueError(f"{name}: {y.shape} values for {t.shape} times")
        out[name] = find_steady_window(t[keep], y[keep], name=name, **criteria) if keep.any() else None
    if not common:
        return out
    if any(w is None for w in out.values()) or not out:
        return {name: None for name in out}
    t0 = max(w.t_start for w in out.values())
    t1 = min(w.t_end for w in out.values())
    sel = keep & (t >= t0) & (t <= t1)
    if sel.sum() < 2:
        return {name: None for name in out}
    res: dict[str, SteadyWindow | None] = {}
    for name, values in columns.items():
        y = np.asarray(values, dtype=float)[sel]
        ts = t[sel]
        w = out[name]
        slope = float(np.polyfit(ts - ts.mean(), y, 1)[0])
        res[name] = SteadyWindow(name=name, t_start=float(ts[0]), t_end=float(ts[-1]), mean=float(y.mean()),
                                 sd=float(y.std(ddof=1)), n=int(y.size),
                                 se=w.se * math.sqrt(w.n / y.size), slope=slope)
    return res
