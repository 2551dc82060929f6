import numpy as np
import pytest

import crplan.geometry.cache as cache
from crplan.geometry.section import SectionParameters


@pytest.fixture
def small_cached(monkeypatch):
    monkeypatch.setattr(cache, "MIN_CACHED_POINTS", 0)


def _same(a, b):
    assert type(a) is type(b)
    for name in a.array_fields():
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    for x, y in zip(a.adjacency, b.adjacency):
        assert np.array_equal(x, y)


def test_second_load_comes_from_the_cache(tmp_path, small_cached, monkeypatch):
    sec = SectionParameters(steps_per_move=35)
    first = cache.load_environment(1, sec, folder=tmp_path)
    path = cache.cache_path(1, sec, tmp_path)
    assert path.exists()
    calls = []
    monkeypatch.setattr(cache, "build_environment", lambda *a: calls.append(a))
    second = cache.load_environment(1, sec, folder=tmp_path)
    assert calls == []
    _same(first, second)


def test_cache_key_changes_with_parameters(tmp_path):
    keys = {cache.cache_path(k, SectionParameters(radius=r, steps_per_move=m), tmp_path)
            for k in (1, 2) for r in (140.0, 100.0) for m in (35, 70)}
    assert len(keys) == 8


def test_corrupted_cache_file_is_rebuilt_not_trusted(tmp_path, small_cached):
    sec = SectionParameters(steps_per_move=35)
    good = cache.load_environment(2, sec, folder=tmp_path)
    path = cache.cache_path(2, sec, tmp_path)
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF  # flip bits inside an array
    path.write_bytes(bytes(data))
    again = cache.load_environment(2, sec, folder=tmp_path)
    _same(good, again)
    path.write_bytes(b"garbage")
    _same(good, cache.load_environment(2, sec, folder=tmp_path))
    # and the file was rewritten with a valid copy
    assert cache._load(2, sec, path) is not None


def test_tampered_parameters_are_not_trusted(tmp_path, small_cached):
    sec = SectionParameters(steps_per_move=35)
    cache.load_environment(1, sec, folder=tmp_path)
    other = SectionParameters(steps_per_move=70)
    # a file for other parameters copied under this key is refused
    cache.cache_path(1, sec, tmp_path).rename(cache.cache_path(1, other, tmp_path))
    assert cache._load(1, other, cache.cache_path(1, other, tmp_path)) is None
