"""Parameter spaces: grid order and size, Latin-hypercube strata, seeded samples."""

import itertools

import numpy as np
import pytest

from motionforce.errors import StudyError
from motionforce.sweep import ParameterSpace, Range, latin_hypercube


def test_grid_is_the_cartesian_product_in_order():
    space = ParameterSpace(grid={"a": [1, 2, 3], "b": ["x", "y"]}, fixed={"c": 0.5})
    got = [(p.params["a"], p.params["b"], p.params["c"]) for p in space.points()]
    assert got == [(a, b, 0.5) for a, b in itertools.product([1, 2, 3], ["x", "y"])]
    assert len(space) == 6 and [p.index for p in space.points()] == list(range(6))


def test_latin_hypercube_has_one_point_per_stratum_in_every_column():
    n, d = 37, 4
    u = latin_hypercube(n, d, np.random.default_rng(5))
    assert u.shape == (n, d)
    for j in range(d):
        assert sorted(np.floor(u[:, j] * n).astype(int)) == list(range(n))


def test_lhs_samples_lie_in_their_ranges_one_per_stratum():
    space = ParameterSpace(
        sample={"m": Range(0.8, 1.2), "k": Range(0.1, 10.0, log=True)}, n=10, method="lhs"
    )
    pts = space.points()
    m = np.array([p.params["m"] for p in pts])
    k = np.array([p.params["k"] for p in pts])
    assert sorted(np.floor((m - 0.8) / 0.4 * 10).astype(int)) == list(range(10))
    # the log range is stratified in log(k)
    strata = np.floor((np.log(k) - np.log(0.1)) / (np.log(10.0) - np.log(0.1)) * 10)
    assert sorted(strata.astype(int)) == list(range(10))


def test_samples_are_reproducible_by_seed_and_change_with_it():
    def draw(seed, method):
        s = ParameterSpace(sample={"m": Range(0.0, 1.0)}, n=5, method=method, seed=seed)
        return [p.params["m"] for p in s.points()], [p.seed for p in s.points()]

    for method in ("random", "lhs"):
        assert draw(1, method) == draw(1, method)
        assert draw(1, method)[0] != draw(2, method)[0]


def test_grid_times_sample_times_replicates_with_distinct_seeds():
    space = ParameterSpace(
        grid={"kf": [0.0, 1.0]}, sample={"m": Range(0.9, 1.1)}, n=3, replicates=2, seed=7
    )
    pts = space.points()
    assert len(pts) == len(space) == 12
    # the same sample points under every grid value, each point twice
    ms = [p.params["m"] for p in pts]
    assert ms[:6] == ms[6:] and ms[0] == ms[1] and ms[0] != ms[2]
    assert len({p.seed for p in pts}) == 12


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"grid": {"a": []}}, "'a'"),
        ({"grid": {"a": [1]}, "fixed": {"a": 2}}, "both [grid] and [fixed]"),
        ({"sample": {"m": Range(0, 1)}, "n": 0}, "n >= 1"),
        ({"method": "sobol"}, "sobol"),
        ({"replicates": 0}, "replicates"),
    ],
)
def test_bad_spaces_are_named(kwargs, needle):
    with pytest.raises(StudyError, match=None) as info:
        ParameterSpace(**kwargs)
    assert needle in str(info.value)


def test_bad_range_is_rejected():
    with pytest.raises(StudyError, match="low < high"):
        Range(1.0, 1.0)
    with pytest.raises(StudyError, match="low > 0"):
        Range(0.0, 1.0, log=True)
