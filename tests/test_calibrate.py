"""The repose calibration search on a synthetic monotone noisy response (no DEM).

Response: angle = 18 + 40 mu_r + 2 e + noise (sd 0.3 deg, fixed per parameter set, so a repeated point
returns the same value, as a rerun of the same DEM trial would); each trial reports se = 0.3 deg. The
target 29 deg is met at mu_r = 0.27 for e = 0.1 and at 0.26 for e = 0.3.
"""

import csv
import hashlib
import math

import numpy as np
import pytest

from discforce.calibrate.repose_search import (
    Measurement,
    TrialLog,
    calibrate_repose,
    config_fingerprint,
    get_param,
    resolve_param,
    resolve_params,
    round_value,
    search,
    set_params,
)
from discforce.config.dem import ReposeConfig
from discforce.errors import ConfigError

MU = "contact.soil_soil.rolling_friction"
E = "contact.soil_soil.restitution"


class Synthetic:
    def __init__(self, noise=0.3, slope=40.0, base=18.0, e_effect=2.0):
        self.noise, self.slope, self.base, self.e_effect = noise, slope, base, e_effect
        self.calls = []

    def truth(self, mu_r, e=0.1):
        return self.base + self.slope * mu_r + self.e_effect * e

    def __call__(self, values):
        self.calls.append(dict(values))
        mu, e = values[MU], values.get(E, 0.1)
        key = hashlib.sha256(repr((mu, e)).encode()).digest()
        rng = np.random.default_rng(int.from_bytes(key[:8], "little"))
        return Measurement(angle_deg=self.truth(mu, e) + rng.normal(0.0, self.noise), se_deg=self.noise,
                           sd_sectors_deg=1.0, sd_fills_deg=0.6, n_fills=4, particles=100, wall_s=1.0)


def test_finds_mu_r_for_target_within_tolerance():
    f = Synthetic()
    for start in (0.05, 0.28, 0.6):
        res = search(f, {MU: start}, 29.0, max_trials=12)
        assert res.converged, res.solutions[0].reason
        ch = res.chosen
        assert abs(ch.angle_deg - 29.0) <= 0.3  # stopped within the measured standard error
        assert abs(ch.values[MU] - (29.0 - 18.0 - 0.2) / 40.0) < 0.03  # the true root is 0.27
        assert len(res.trials) <= 6


def test_direction_learnt_from_trials():
    """The direction table says friction raises the angle; this response falls with it, and the
    search follows the trials once they show it."""
    def ev(values):
        x = values["contact.soil_soil.friction"]
        return Measurement(angle_deg=40.0 - 20.0 * x, se_deg=0.2)

    res = search(ev, {"contact.soil_soil.friction": 0.7}, 29.0, max_trials=12)
    assert res.converged, res.solutions[0].reason
    assert abs(res.chosen.values["contact.soil_soil.friction"] - 0.55) < 0.02


def test_two_parameters_grid_gives_solution_per_restitution():
    f = Synthetic()
    res = search(f, {E: 0.1, MU: 0.05}, 29.0, max_trials=20)
    assert [s.fixed[E] for s in res.solutions] == [0.1, 0.3]  # the config's e first, then Table 3's other
    for s in res.solutions:
        assert s.converged, s.reason
        root = (29.0 - 18.0 - 2.0 * s.fixed[E]) / 40.0
        assert abs(s.best.values[MU] - root) < 0.03
    assert res.chosen.values[E] == 0.1


def test_unreachable_target_stops_at_bound():
    f = Synthetic(slope=5.0)
    res = search(f, {MU: 0.28}, 60.0, max_trials=10)
    assert not res.converged
    assert "upper search bound" in res.solutions[0].reason
    assert res.chosen.values[MU] == 1.0


def test_max_trials():
    f = Synthetic(noise=0.3)
    res = search(f, {MU: 0.05}, 29.0, max_trials=2, tolerance_deg=0.01)
    assert len(res.trials) == 2 and not res.converged
    assert "max trials" in res.solutions[0].reason


def test_trials_recorded_and_resumed_from_csv(tmp_path):
    path = tmp_path / "trials.csv"
    f1 = Synthetic()
    log = TrialLog(path, [MU], fingerprint="cfgA")
    first = search(f1, {MU: 0.05}, 29.0, max_trials=2, tolerance_deg=0.05, log=log)
    assert len(f1.calls) == 2
    rows = list(csv.DictReader(path.open()))
    assert [float(r[MU]) for r in rows] == [t.values[MU] for t in first.trials]
    assert float(rows[1]["angle_deg"]) == first.trials[1].angle_deg  # repr round trip: exact

    # an interrupted row (cut short) is run again, not trusted
    with path.open("a") as fh:
        fh.write("3,cfgA,0.3")
    f2 = Synthetic()
    second = search(f2, {MU: 0.05}, 29.0, max_trials=8, tolerance_deg=0.05, log=TrialLog(path, [MU], "cfgA"))
    assert [t.reused for t in second.trials[:2]] == [True, True]
    assert f2.calls == [t.values for t in second.trials[2:]]  # only the new trials were run
    assert [t.values for t in second.trials[:2]] == [t.values for t in first.trials]

    # a third run replays everything from the file
    f3 = Synthetic()
    third = search(f3, {MU: 0.05}, 29.0, max_trials=8, tolerance_deg=0.05, log=TrialLog(path, [MU], "cfgA"))
    assert f3.calls == [] and [t.values for t in third.trials] == [t.values for t in second.trials]

    # rows of another config are not reused
    f4 = Synthetic()
    search(f4, {MU: 0.05}, 29.0, max_trials=1, log=TrialLog(path, [MU], "cfgB"))
    assert len(f4.calls) == 1


def test_csv_of_other_parameters_is_refused(tmp_path):
    path = tmp_path / "trials.csv"
    search(Synthetic(), {MU: 0.05}, 29.0, max_trials=1, log=TrialLog(path, [MU]))
    with pytest.raises(ConfigError, match="other parameters"):
        TrialLog(path, [E, MU])


def test_bad_parameter_names_are_named():
    with pytest.raises(ConfigError) as exc:
        resolve_params("e,mu_rr")
    assert "mu_rr" in str(exc.value) and "did you mean" in str(exc.value)
    with pytest.raises(ConfigError, match="contact.soil_soil.frction"):
        resolve_param("contact.soil_soil.frction")
    with pytest.raises(ConfigError, match="n_fills"):  # an integer field is not a parameter
        resolve_param("n_fills")
    with pytest.raises(ConfigError, match="twice"):
        resolve_params("mu_r,contact.soil_soil.rolling_friction")
    with pytest.raises(ConfigError) as exc:
        calibrate_repose(ReposeConfig(), "e,bogus", evaluate=Synthetic())
    assert "bogus" in str(exc.value)


def test_aliases_and_dotted_values():
    assert resolve_params("e, mu_r") == [E, MU]
    assert resolve_param("contact.soil.yield_strength") == "contact.soil.yield_strength"
    cfg = set_params(ReposeConfig(), {MU: 0.2, "contact.soil.yield_strength": 1e6})
    assert get_param(cfg, MU) == 0.2 and cfg.contact.soil.yield_strength == 1e6
    assert cfg.target_angle == ReposeConfig().target_angle  # other values kept as stored (SI)
    assert config_fingerprint(cfg, [MU, "contact.soil.yield_strength"]) == \
        config_fingerprint(ReposeConfig(), [MU, "contact.soil.yield_strength"])
    with pytest.raises(ConfigError, match="contact.soil_soil.restitution"):
        set_params(ReposeConfig(), {E: 1.5})  # out of range: the dotted name in the message


def test_calibrate_repose_with_synthetic_evaluator(tmp_path):
    path = tmp_path / "cal.csv"
    cfg = ReposeConfig()
    f = Synthetic()
    rows = []
    res = calibrate_repose(cfg, "mu_r", target_deg=29.0, csv_path=path, evaluate=f, on_trial=rows.append)
    assert res.converged and len(rows) == len(res.trials)
    d = res.to_dict()
    assert d["chosen"]["mu_r"] == res.chosen.values[MU] and d["params"] == ["mu_r"]
    assert {"trial", "mu_r", "angle_deg", "se_deg", "reused"} <= set(d["trials"][0])
    assert math.isclose(res.chosen.values[MU], 0.27, abs_tol=0.03)


def test_round_value():
    assert round_value(0.123456) == 0.123 and round_value(1234.5) == 1230.0 and round_value(0.0) == 0.0
