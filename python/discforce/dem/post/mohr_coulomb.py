"""Mohr-Coulomb failure line of a direct shear test: tau = c + sigma_n tan(phi), with confidence intervals.

The wide-blade model takes the soil's cohesion c and internal friction angle phi (and the soil-metal
adhesion c_a and friction angle delta, the same line for an interface). A direct shear test gives a
shear stress at failure for each normal stress sigma_n; the line through them is fitted by ordinary
least squares (:func:`scipy.stats.linregress`), and its intervals are Student-t intervals with n - 2
degrees of freedom: c +- t se(c) and phi = atan(tan(phi) +- t se(tan phi)). With three normal stresses
there is one degree of freedom (t = 12.7 at 95 %): the intervals are wide, as they are honestly;
replicates or more normal stresses narrow them.

A straight line is not the only envelope a granular soil gives: over a range of normal stresses its
envelope is often curved, concave, and passes through the origin, tau = A (sigma_n / sigma_ref)^b with
b < 1 (de Mello 1977, Geotechnique 27(3), 279-355, for rockfill and gravels). A line fitted to such points
has a positive intercept c although the soil has no strength at zero normal stress: the intercept is the
curvature, not cohesion. :func:`fit_curved_envelope` fits that power law (through the origin, two
parameters like the line) so the two can be compared on the same points: when the curved envelope fits
them within :data:`CURVATURE_TOLERANCE` of the line's residual scatter, the points cannot tell a
cohesion from a curved envelope, and only shear tests at lower normal stresses can.

A record of shear stress against displacement gives the **peak** (the largest value of the record
smoothed by a centred running mean of :data:`PEAK_SMOOTHING` records, so one noisy record does not make
the peak) and the **residual** (the mean over the last ``residual_fraction`` of the displacement, with
the standard error of batch means, :data:`RESIDUAL_BATCHES` batches, since successive records are
correlated).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["MohrCoulombFit", "fit_mohr_coulomb", "CurvedEnvelope", "fit_curved_envelope", "peak_and_residual",
           "PEAK_SMOOTHING", "RESIDUAL_BATCHES", "CURVATURE_TOLERANCE"]

PEAK_SMOOTHING = 3  # records in the running mean before taking the peak (choice)
RESIDUAL_BATCHES = 5  # batches for the residual's standard error (choice: at least 4 degrees of freedom)
CURVATURE_TOLERANCE = 1.1  # curved envelope's residual sd within this factor of the line's: no cohesion
                           # told from curvature (choice: two 2-parameter fits, not nested, so no F test)


@dataclass(frozen=True)
class MohrCoulombFit:
    """tau = c + sigma tan(phi): c (Pa), phi (rad), their intervals at ``confidence``, the fit's data."""

    cohesion: float
    phi: float
    cohesion_ci: tuple[float, float]
    phi_ci: tuple[float, float]
    cohesion_se: float
    slope_se: float
    confidence: float
    n: int
    residual_sd: float  # Pa, scatter of the points about the line

    @property
    def slope(self) -> float:
        return math.tan(self.phi)

    def to_dict(self, c_name: str = "cohesion", phi_name: str = "phi") -> dict[str, object]:
        return {f"{c_name}_Pa": self.cohesion, f"{phi_name}_deg": math.degrees(self.phi),
                f"{c_name}_ci_Pa": list(self.cohesion_ci), f"{phi_name}_ci_deg": [math.degrees(x) for x in self.phi_ci],
                f"{c_name}_se_Pa": self.cohesion_se,
                f"{phi_name}_se_deg": math.degrees(self.slope_se / (1.0 + self.slope ** 2)),
                "confidence": self.confidence, "n_points": self.n,
                "residual_sd_Pa": self.residual_sd}


def fit_mohr_coulomb(sigma: np.ndarray, tau: np.ndarray, confidence: float = 0.95) -> MohrCoulombFit:
    """Least-squares line through (sigma_n, tau) points (Pa) with Student-t intervals (module notes).

    At least three points with two distinct normal stresses; a negative fitted slope (tau falling with
    sigma_n: no friction line) is a ValueError."""
    from scipy import stats

    s = np.asarray(sigma, dtype=float)
    t = np.asarray(tau, dtype=float)
    if s.shape != t.shape or s.ndim != 1:
        raise ValueError("sigma and tau must be 1-D arrays of the same length")
    if s.size < 3 or np.unique(s).size < 2:
        raise ValueError(f"a Mohr-Coulomb fit with an interval needs at least 3 points at 2 or more normal "
                         f"stresses, got {s.size}")
    if not (0.0 < confidence < 1.0):
        raise ValueError(f"confidence = {confidence}: allowed range 0 < value < 1")
    res = stats.linregress(s, t)
    dof = s.size - 2
    resid = t - (res.intercept + res.slope * s)
    sd = float(np.sqrt(np.sum(resid ** 2) / dof)) if dof > 0 else 0.0
    q = float(stats.t.ppf(0.5 + 0.5 * confidence, dof))
    c, c_se, m, m_se = float(res.intercept), float(res.intercept_stderr), float(res.slope), float(res.stderr)
    if m <= 0.0:
        raise ValueError(f"the fitted slope tan(phi) = {m:.3g} is not positive: the points show no friction line")
    lo, hi = m - q * m_se, m + q * m_se
    phi_ci = (math.atan(max(lo, 0.0)), math.atan(hi))
    return MohrCoulombFit(cohesion=c, phi=math.atan(m), cohesion_ci=(c - q * c_se, c + q * c_se), phi_ci=phi_ci,
                          cohesion_se=c_se, slope_se=m_se, confidence=confidence, n=int(s.size), residual_sd=sd)


@dataclass(frozen=True)
class CurvedEnvelope:
    """tau = A (sigma_n / sigma_ref)^b through the origin (module notes): A (Pa) at the reference stress
    sigma_ref (the points' mean normal stress), the exponent b with its interval, the points' scatter about
    it (Pa), and whether it fits as well as the straight line (the line's intercept is then not a cohesion
    these points can show)."""

    a: float
    b: float
    b_ci: tuple[float, float]
    reference_stress: float
    residual_sd: float
    n: int
    fits_as_well_as_line: bool

    def to_dict(self) -> dict[str, object]:
        return {"A_Pa": self.a, "b": self.b, "b_ci": list(self.b_ci), "reference_stress_Pa": self.reference_stress,
                "residual_sd_Pa": self.residual_sd, "n_points": self.n,
                "fits_as_well_as_line": self.fits_as_well_as_line}


def fit_curved_envelope(sigma: np.ndarray, tau: np.ndarray, confidence: float = 0.95) -> CurvedEnvelope:
    """Least-squares power law tau = A (sigma / sigma_ref)^b through the points (Pa), by
    :func:`scipy.optimize.curve_fit`, with a Student-t interval on b (n - 2 degrees of freedom), compared
    with the straight line of :func:`fit_mohr_coulomb` on the same points (module notes). Needs positive
    normal and shear stresses."""
    from scipy import optimize, stats

    s = np.asarray(sigma, dtype=float)
    t = np.asarray(tau, dtype=float)
    line = fit_mohr_coulomb(s, t, confidence)
    if np.any(s <= 0.0) or np.any(t <= 0.0):
        raise ValueError("a power-law envelope needs positive normal and shear stresses")
    ref = float(s.mean())
    # start from the log-log line, then least squares in tau itself (the noise is in tau, not log tau)
    b0, loga0 = np.polyfit(np.log(s / ref), np.log(t), 1)
    (a, b), cov = optimize.curve_fit(lambda x, a, b: a * (x / ref) ** b, s, t, p0=(math.exp(loga0), b0))
    dof = s.size - 2
    resid = t - a * (s / ref) ** b
    sd = float(np.sqrt(np.sum(resid ** 2) / dof))
    q = float(stats.t.ppf(0.5 + 0.5 * confidence, dof))
    b_se = float(math.sqrt(cov[1, 1]))
    return CurvedEnvelope(float(a), float(b), (float(b) - q * b_se, float(b) + q * b_se), ref, sd, int(s.size),
                          bool(sd <= CURVATURE_TOLERANCE * line.residual_sd))


def peak_and_residual(displacement: np.ndarray, tau: np.ndarray, residual_fraction: float
                      ) -> tuple[float, float, float, float]:
    """(peak tau, displacement at the peak, residual tau, its standard error) of one record (module notes)."""
    x = np.asarray(displacement, dtype=float)
    y = np.asarray(tau, dtype=float)
    if x.size < PEAK_SMOOTHING or x.size != y.size:
        raise ValueError(f"a shear record needs at least {PEAK_SMOOTHING} points")
    k = PEAK_SMOOTHING
    smooth = np.convolve(y, np.ones(k) / k, mode="valid")
    i = int(np.argmax(smooth))
    peak, at = float(smooth[i]), float(x[i + k // 2])
    tail = y[x >= x[-1] - residual_fraction * (x[-1] - x[0])]
    if tail.size < RESIDUAL_BATCHES:
        return peak, at, float(tail.mean()), float("nan")
    batches = np.array([b.mean() for b in np.array_split(tail, RESIDUAL_BATCHES)])
    return peak, at, float(tail.mean()), float(batches.std(ddof=1) / math.sqrt(RESIDUAL_BATCHES))
