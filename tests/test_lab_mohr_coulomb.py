"""Mohr-Coulomb line of direct shear points: recovery of known c and phi, interval coverage, peak and residual."""

import math

import numpy as np
import pytest

from discforce.dem.post.mohr_coulomb import fit_mohr_coulomb, peak_and_residual

C_TRUE, PHI_TRUE = 5000.0, math.radians(30.0)
SIGMA = np.array([10e3, 20e3, 40e3, 10e3, 20e3, 40e3])  # three normal stresses, two replicates


def _points(rng, noise_sd):
    return SIGMA, C_TRUE + SIGMA * math.tan(PHI_TRUE) + rng.normal(0.0, noise_sd, SIGMA.size)


def test_exact_points_give_the_line_and_a_zero_width_interval():
    s, t = SIGMA, C_TRUE + SIGMA * math.tan(PHI_TRUE)
    f = fit_mohr_coulomb(s, t)
    assert f.cohesion == pytest.approx(C_TRUE, rel=1e-9) and f.phi == pytest.approx(PHI_TRUE, rel=1e-12)
    assert f.cohesion_ci[1] - f.cohesion_ci[0] == pytest.approx(0.0, abs=1e-6)  # round-off only


def test_noisy_points_recover_c_and_phi_within_their_intervals():
    f = fit_mohr_coulomb(*_points(np.random.default_rng(7), 500.0))
    assert f.cohesion_ci[0] <= C_TRUE <= f.cohesion_ci[1]
    assert f.phi_ci[0] <= PHI_TRUE <= f.phi_ci[1]
    # 500 Pa of noise on six points: the standard error of c is about 500 / sqrt(6) x 1.6 (leverage)
    assert abs(f.cohesion - C_TRUE) < 3 * f.cohesion_se and f.cohesion_se < 1000.0


def test_the_95_percent_intervals_cover_the_truth_95_percent_of_the_time():
    rng = np.random.default_rng(11)
    n = 400
    cover_c = cover_phi = 0
    for _ in range(n):
        f = fit_mohr_coulomb(*_points(rng, 800.0))
        cover_c += f.cohesion_ci[0] <= C_TRUE <= f.cohesion_ci[1]
        cover_phi += f.phi_ci[0] <= PHI_TRUE <= f.phi_ci[1]
    # binomial(400, 0.95): sd 1.1 %; 0.92..0.98 is about 3 sd either side
    assert 0.92 <= cover_c / n <= 0.98
    assert 0.92 <= cover_phi / n <= 0.98


def test_fewer_than_three_points_or_one_normal_stress_is_refused():
    with pytest.raises(ValueError, match="at least 3 points"):
        fit_mohr_coulomb([1e4, 2e4], [1e4, 2e4])
    with pytest.raises(ValueError, match="at least 3 points"):
        fit_mohr_coulomb([1e4, 1e4, 1e4], [1e4, 1.1e4, 0.9e4])
    with pytest.raises(ValueError, match="not positive"):
        fit_mohr_coulomb([1e4, 2e4, 3e4], [3e4, 2e4, 1e4])


def test_peak_and_residual_of_a_record_with_a_peak():
    x = np.linspace(0.0, 0.03, 61)
    tau = np.where(x < 0.005, 2e6 * x, 10e3 - 1e6 * (x - 0.005))  # peak 10 kPa at 5 mm, then softening
    tau = np.maximum(tau, 7e3)  # residual plateau 7 kPa
    peak, at, res, se = peak_and_residual(x, tau, 0.3)
    # records every 0.5 mm: 9000, 10000, 9500, 9000 Pa around the peak; the largest 3-record mean is
    # 9500 Pa, first reached centred at 5 mm
    assert peak == pytest.approx(9500.0, rel=1e-9)
    assert at == pytest.approx(0.005, abs=1e-12)
    assert res == pytest.approx(7e3, rel=1e-12) and se == pytest.approx(0.0, abs=1e-9)


def _noisy(rng, sigma, f, sd):
    return f(sigma) + sd * rng.standard_normal(sigma.size)


def test_a_curved_cohesionless_envelope_gives_a_line_with_an_intercept():
    """Points of tau = A (sigma / 25 kPa)^0.75 (no strength at zero stress), 20 of them between 10 and
    40 kPa with 1.2 kPa of noise (the quick-scale shear test's stresses and scatter): the straight line
    has an intercept c whose interval excludes 0, yet the power law through the origin fits as well and
    recovers b; on a straight line with c = 20 kPa the power law fits clearly worse."""
    from discforce.dem.post.mohr_coulomb import fit_curved_envelope

    rng = np.random.default_rng(11)
    sigma = np.repeat([10e3, 15e3, 20e3, 30e3, 40e3], 4)
    curved = _noisy(rng, sigma, lambda s: 19e3 * (s / 25e3) ** 0.75, 1.2e3)
    line = fit_mohr_coulomb(sigma, curved)
    assert line.cohesion_ci[0] > 0  # a "cohesion" the soil does not have
    env = fit_curved_envelope(sigma, curved)
    assert env.fits_as_well_as_line and env.b_ci[0] < 0.75 < env.b_ci[1]
    straight = _noisy(rng, sigma, lambda s: 20e3 + s * np.tan(np.radians(30.0)), 0.3e3)
    env2 = fit_curved_envelope(sigma, straight)
    assert not env2.fits_as_well_as_line and env2.residual_sd > 1.1 * fit_mohr_coulomb(sigma, straight).residual_sd
