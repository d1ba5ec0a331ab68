"""Calibration to several targets: the search finds a known optimum, keeps every trial in its table, a killed
calibration resumes with its finished trials, and a parameter no target depends on is reported unidentified."""

import math

import pytest

from discforce.calibrate.response_surface import Parameter, Target, TrialTable, search
from discforce.errors import ConfigError

# A noise-free stand-in for the laboratory tests: the angle of repose rises with mu_r (Table 3's lever),
# the density at the roller's pressure falls with log Y; the third parameter acts on nothing.
PARAMS = [Parameter("mu_r", 0.05, 0.6), Parameter("Y", 3e4, 3e6, log=True), Parameter("xi", 0.0, 2e4)]
TRUE = {"mu_r": 0.28, "Y": 2.5e5}
TARGETS = [Target("angle", 29.0, 1.0), Target("density", 1860.0, 20.0)]


def response(values):
    angle = 20.0 + 32.0 * values["mu_r"] + 5.0 * (values["mu_r"] - 0.3) ** 2
    density = 1860.0 - 180.0 * math.log10(values["Y"] / TRUE["Y"])
    return {"angle": angle, "density": density}, {"angle": 0.0, "density": 0.0}


class Counting:
    def __init__(self, fail_at=None):
        self.calls, self.fail_at = [], fail_at

    def __call__(self, index, values):
        if index == self.fail_at:
            raise KeyboardInterrupt  # the calibration is killed while this trial runs
        self.calls.append(index)
        return response(values)


def _search(path, evaluate, trials=12):
    table = TrialTable(path, PARAMS, TARGETS, "fp")
    return search(PARAMS, TARGETS, evaluate, table, trials=trials, initial=6, seed=3)


def test_search_reaches_the_known_parameters_and_flags_the_idle_one(tmp_path):
    res = _search(tmp_path / "t.csv", Counting())
    assert res.converged and len(res.trials) < 12  # a smooth response: the surfaces point back at the best
    # the targets' uncertainties: 1 deg is 1/32 in mu_r, 20 kg/m^3 is a factor 10^(20/180) in Y; the
    # search must end within one of each
    assert abs(res.best.values["mu_r"] - TRUE["mu_r"]) < 1.0 / 32.0
    assert abs(math.log10(res.best.values["Y"] / TRUE["Y"])) < 20.0 / 180.0
    assert all(abs(r) < 1.0 for r in res.residuals.values())
    assert res.unidentified == ["xi"]


def test_every_trial_is_a_row_of_the_table(tmp_path):
    path = tmp_path / "t.csv"
    res = _search(path, Counting(), trials=8)
    rows = path.read_text().strip().splitlines()
    assert len(res.trials) >= 7  # six design points and at least one response-surface step
    assert len(rows) == 1 + len(res.trials) and rows[0].startswith("trial,phase,fingerprint,mu_r,Y,xi,angle,density")
    assert [t.index for t in res.trials] == list(range(len(res.trials)))


def test_a_killed_calibration_resumes_with_its_finished_trials(tmp_path):
    path = tmp_path / "t.csv"
    straight = _search(tmp_path / "straight.csv", Counting())
    n = len(straight.trials)
    with pytest.raises(KeyboardInterrupt):
        _search(path, Counting(fail_at=n - 1))  # killed in its last trial, a response-surface step
    first = Counting()
    resumed = _search(path, first)
    assert first.calls == [n - 1]  # trials 0..n-2 came from the table, not from new runs
    assert [t.reused for t in resumed.trials] == [True] * (n - 1) + [False]
    assert [t.values for t in resumed.trials] == [t.values for t in straight.trials]  # same proposals, bitwise
    again = Counting()
    _search(path, again)
    assert again.calls == []  # a finished calibration returns from its table


def test_a_table_of_other_parameters_is_refused(tmp_path):
    path = tmp_path / "t.csv"
    _search(path, Counting(), trials=6)
    with pytest.raises(ConfigError, match="other parameters"):
        TrialTable(path, PARAMS[:2], TARGETS, "fp")


def test_targets_file_errors_name_the_field(tmp_path):
    from discforce.calibrate.lab_targets import load_targets

    f = tmp_path / "t.toml"
    f.write_text('[[targets]]\nquantity = "angle_of_reposee"\nvalue = 29\nuncertainty = 1\n'
                 '[[parameters]]\nname = "contact.soil.yield_strength"\nlow = 1\nhigh = 2\n')
    with pytest.raises(ConfigError, match=r"targets\[0\].quantity"):
        load_targets(f)


def test_the_paper_targets_file_states_the_roller_pressure_and_its_source():
    from pathlib import Path

    from discforce.calibrate.lab_targets import load_targets

    tf = load_targets(Path(__file__).resolve().parents[1] / "examples" / "calibration" / "paper.toml")
    meta = {m["quantity"]: (t, m) for t, m in tf.targets}
    t, m = meta["stress_at_density"]
    assert t.value == 80e3 and m["density_kg_m3"] == 1860.0 and "2 t roller" in m["pressure_source"]
    assert meta["angle_of_repose"][0].value == pytest.approx(29.0) and meta["angle_of_repose"][0].uncertainty == 1.0
    assert (tf.soil["sand_pct"], tf.soil["silt_pct"], tf.soil["clay_pct"], tf.soil["moisture_pct"]) == (85, 3, 12, 7)


def test_a_trial_that_measures_nothing_is_kept_and_skipped(tmp_path):
    def flaky(index, values):
        if values["mu_r"] < 0.15:
            raise ValueError("no sector has 4 profile points")  # as a heap too flat to fit
        return response(values)

    res = _search(tmp_path / "t.csv", flaky)
    failed = [t for t in res.trials if t.phase.startswith("failed")]
    assert failed and all(math.isinf(t.chi2) for t in failed)
    assert math.isfinite(res.best.chi2) and abs(res.best.values["mu_r"] - TRUE["mu_r"]) < 1.0 / 32.0
    again = Counting()
    _search(tmp_path / "t.csv", again)
    assert again.calls == []  # failed trials are rows of the table too: not run again
