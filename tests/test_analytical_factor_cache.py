"""The curved-factor file cache gives back exactly what the solver computed, and nothing else."""

import json
import math
from dataclasses import asdict

import pytest

from discforce.analytical import factor_cache
from discforce.analytical.stress_characteristics import _curved_factors, curved_factors

KEY = (math.radians(33.0), math.radians(21.0), math.radians(81.0))


@pytest.fixture()
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("DISCFORCE_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("DISCFORCE_FACTOR_CACHE", raising=False)
    factor_cache.clear_memory()
    yield tmp_path
    factor_cache.clear_memory()


def test_cached_factors_are_bitwise_the_solved_ones(cache):
    solved = asdict(_curved_factors(*KEY))
    first = curved_factors(*KEY)
    assert asdict(first) == solved
    assert factor_cache.path().is_file() and factor_cache.path().parent == cache
    factor_cache.clear_memory()
    assert factor_cache.get(KEY) == solved  # read back from the file: the same floats
    assert asdict(curved_factors(*KEY)) == solved


def test_a_broken_file_is_ignored_and_a_switched_off_cache_is_not_read(cache, monkeypatch):
    factor_cache.path().parent.mkdir(parents=True, exist_ok=True)
    factor_cache.path().write_text("{not json")
    assert factor_cache.get(KEY) is None
    assert asdict(curved_factors(*KEY)) == asdict(_curved_factors(*KEY))
    factor_cache.clear_memory()
    assert factor_cache.get(KEY) is not None  # rewritten with the solved value
    monkeypatch.setenv("DISCFORCE_FACTOR_CACHE", "0")
    assert factor_cache.get(KEY) is None


def test_the_version_follows_the_solver_source(cache):
    """The file name carries a hash of the solver's source, so an edited solver starts afresh."""
    v = factor_cache.version()
    assert len(v) == 16 and factor_cache.path().name == f"curved-factors-{v}.json"
    # a value stored by hand under another version's file is not seen
    other = cache / "curved-factors-0000000000000000.json"
    other.write_text(json.dumps({factor_cache._key(KEY): {"N_gamma": -1.0}}))
    factor_cache.clear_memory()
    assert factor_cache.get(KEY) is None
