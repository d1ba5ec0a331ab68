"""Steady-state window on synthetic disc-run records with a known plateau.

Record: 10 s sampled every 2.5 ms (4000 rows); the force ramps linearly from 0 to 100 N over 0-2 s,
holds 100 N over 2-8 s (the true plateau, 6 s), and ramps back to 0 over 8-10 s, plus AR(1) noise.
Numbers (default criterion, 40 blocks of 0.25 s, guard 1 block):

* moderate noise (sd 15 N, lag-1 correlation 0.5), 20 seeds: every window lies inside [2, 8] s and
  covers at least 95.8 % of it (asserted: 90 %); seed 7: 2.25-8.00 s, mean 100.23 N, sd 15.3 N,
  se 0.45 N;
* strongly correlated noise (sd 25 N, lag-1 correlation 0.9, so sigma_b is about 11 N): the window may
  reach up to about k sigma_b / slope = 1 s into a ramp (the documented resolution limit; 10 seeds:
  windows within 1.25-8.75 s), and the mean stays within 10 % of the plateau (10 seeds: 95.3-101.5 N).
"""

import math

import numpy as np
import pytest
from scipy.signal import lfilter

from discforce.dem.post.steady_state import (
    SteadyWindow,
    engaged_mask,
    find_steady_window,
    footprint_half_length,
    steady_state,
)

T, N, PLATEAU = 10.0, 4000, 100.0


def ar1(n, sd, rho, seed):
    e = np.random.default_rng(seed).normal(0.0, sd * math.sqrt(1.0 - rho * rho), n)
    return lfilter([1.0], [1.0, -rho], e)


def record(sd=15.0, rho=0.5, seed=7):
    t = np.linspace(0.0, T, N)
    f = np.clip(np.minimum(50.0 * t, 50.0 * (T - t)), 0.0, PLATEAU)
    return t, f + ar1(N, sd, rho, seed)


def test_window_inside_plateau_and_covers_most_of_it():
    t, y = record()
    w = find_steady_window(t, y, name="draught_N")
    assert isinstance(w, SteadyWindow) and w.name == "draught_N"
    assert 2.0 <= w.t_start < w.t_end <= 8.0
    assert (w.t_end - w.t_start) / 6.0 >= 0.9
    assert abs(w.mean - PLATEAU) < 3.0 * w.se
    assert w.sd == pytest.approx(15.0, rel=0.1)
    sel = (t >= w.t_start) & (t <= w.t_end)
    assert w.n == sel.sum() and w.mean == pytest.approx(y[sel].mean())


@pytest.mark.parametrize("seed", range(20))
def test_window_inside_plateau_over_seeds(seed):
    t, y = record(seed=seed)
    w = find_steady_window(t, y)
    assert 2.0 <= w.t_start and w.t_end <= 8.0
    assert (w.t_end - w.t_start) / 6.0 >= 0.9


def test_strongly_correlated_noise_stays_within_stated_limit():
    for seed in range(10):
        t, y = record(sd=25.0, rho=0.9, seed=seed)
        w = find_steady_window(t, y)
        assert w.t_start >= 2.0 - 1.0 and w.t_end <= 8.0 + 1.0
        assert min(w.t_end, 8.0) - max(w.t_start, 2.0) >= 0.85 * 6.0
        assert abs(w.mean - PLATEAU) < 0.1 * PLATEAU


def test_pure_ramp_has_no_steady_window():
    t = np.linspace(0.0, T, N)
    assert find_steady_window(t, 10.0 * t + ar1(N, 10.0, 0.5, 1)) is None
    assert find_steady_window(t, 2.0 * t + ar1(N, 10.0, 0.0, 2)) is None  # 20 N drift in 10 s noise
    assert find_steady_window(t[:10], np.ones(10)) is None  # too short for the minimum window


def test_constant_column_is_steady_and_deterministic():
    t, y = record()
    rpm = np.full(N, 24.22)
    w = find_steady_window(t, rpm)
    assert w.sd == pytest.approx(0.0, abs=1e-12) and w.mean == pytest.approx(24.22)
    assert find_steady_window(t, y) == find_steady_window(t.copy(), y.copy())


def test_engaged_restriction_and_common_window():
    # disc centre from x = -0.5 m to 5.0 m at 0.55 m/s over a bed [0, 4] m; force only when in the bed
    t = np.linspace(0.0, 10.0, N)
    x = -0.5 + 0.55 * t
    h = footprint_half_length(0.46, 0.067, math.radians(26.0), 0.006)
    inside = np.clip(np.minimum(x + h, 4.0) - np.maximum(x - h, 0.0), 0.0, None) / (2 * h)
    draught = 800.0 * inside + ar1(N, 80.0, 0.5, 3)
    vertical = -300.0 * inside + ar1(N, 40.0, 0.5, 4)
    rpm = np.full(N, 22.6)
    cols = {"draught_N": draught, "vertical_N": vertical, "rpm": rpm}
    res = steady_state(t, cols, x=x, bed_x=(0.0, 4.0), half_length=h, margin=0.05)
    t_in, t_out = (0.0 + h + 0.05 + 0.5) / 0.55, (4.0 - h - 0.05 + 0.5) / 0.55
    for w in res.values():
        assert t_in <= w.t_start < w.t_end <= t_out
    assert res["draught_N"].mean == pytest.approx(800.0, rel=0.02)
    assert res["vertical_N"].mean == pytest.approx(-300.0, rel=0.03)
    com = steady_state(t, cols, x=x, bed_x=(0.0, 4.0), half_length=h, margin=0.05, common=True)
    assert len({(w.t_start, w.t_end) for w in com.values()}) == 1
    assert com["rpm"].mean == pytest.approx(22.6)
    mask = engaged_mask(x, (0.0, 4.0), h, 0.05)
    assert mask.any() and not mask[0] and not mask[-1]


def test_footprint_closed_form_and_errors():
    r, d = 0.23, 0.067
    assert footprint_half_length(0.46, d, 0.0) == pytest.approx(math.sqrt(r * r - (r - d) ** 2))
    assert footprint_half_length(0.46, d, math.pi / 2, 0.006) == pytest.approx(0.003)
    with pytest.raises(ValueError, match="depth"):
        footprint_half_length(0.46, -0.01, 0.0)
    t = np.linspace(0.0, 1.0, 100)
    with pytest.raises(ValueError, match="equal length"):
        find_steady_window(t, np.ones(99))
    with pytest.raises(ValueError, match="increase"):
        find_steady_window(t[::-1], np.ones(100))
    with pytest.raises(ValueError, match="both x and bed_x"):
        steady_state(t, {"a": np.ones(100)}, x=t)


@pytest.mark.parametrize("phi", [0.0, 0.5, 0.9, 0.98])
def test_integrated_autocorrelation_time_of_ar1_is_its_closed_form(phi):
    """AR(1) with lag-1 correlation phi has tau = (1 + phi) / (1 - phi) exactly. Averaged over 8 series
    of 20,000 samples; tolerance 10 %: the windowed estimator's relative sd is about sqrt(2 (2M + 1) / n)
    per series (Sokal 1997, eq. 3.19), 4 % for phi = 0.98 (M about 5 tau = 500) over 8 series, plus the
    window's truncation bias, below exp(-5) of tau."""
    from discforce.dem.post.steady_state import integrated_autocorrelation_time

    exact = (1.0 + phi) / (1.0 - phi)
    est = np.mean([integrated_autocorrelation_time(ar1(20000, 1.0, phi, seed)) for seed in range(8)])
    assert est == pytest.approx(exact, rel=0.10)


def test_autocorrelated_standard_error_covers_the_true_mean():
    """Over 400 AR(1) series (phi 0.9, 4000 samples, true mean 0) the interval mean +- 2 se holds 0 in
    about 95 % of them (seeds 1000-1399: 95.8 %); sd / sqrt(n) would hold it in about 35 % (its se is
    sqrt(tau) = 4.4 times too small: P(|z| < 2 / 4.36) = 0.35; these seeds: 36 %). Bounds: 400 draws of a 0.95 proportion have a binomial sd of 1.1 %, so 0.90..0.99 is over
    four sd wide on each side; the naive se must fail (below 0.6)."""
    from discforce.dem.post.steady_state import autocorrelated_standard_error

    hit = naive = 0
    for seed in range(400):
        y = ar1(4000, 1.0, 0.9, 1000 + seed)
        hit += abs(y.mean()) <= 2.0 * autocorrelated_standard_error(y)
        naive += abs(y.mean()) <= 2.0 * y.std(ddof=1) / math.sqrt(y.size)
    assert 0.90 <= hit / 400 <= 0.99
    assert naive / 400 < 0.6


def test_autocorrelated_standard_error_of_independent_and_constant_series():
    """Independent samples: tau = 1 within the estimator's noise, so se is sd / sqrt(n) within 10 %
    (relative sd of tau about sqrt(2 (2M + 1) / n) = 4 % for M about 5, n 20,000). A constant series:
    se 0."""
    from discforce.dem.post.steady_state import autocorrelated_standard_error

    y = np.random.default_rng(3).normal(5.0, 2.0, 20000)
    assert autocorrelated_standard_error(y) == pytest.approx(y.std(ddof=1) / math.sqrt(y.size), rel=0.10)
    assert autocorrelated_standard_error(np.full(100, 7.0)) == 0.0


def test_a_series_shorter_than_its_correlation_errs_high():
    """AR(1) with phi 0.99 (tau 199 samples) over 300 samples: no window M >= 5 tau fits; the estimate
    must not collapse (the sample autocorrelations of a de-meaned series sum to zero, so the sum over all
    lags is about 0) and is the largest partial sum instead: above 10, far above 1/n."""
    from discforce.dem.post.steady_state import integrated_autocorrelation_time

    for seed in range(5):
        assert integrated_autocorrelation_time(ar1(300, 1.0, 0.99, seed)) > 10.0
