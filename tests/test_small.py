"""``motionforce._small.inv_small`` against LAPACK (``numpy.linalg.inv``) and the definition
``M M^-1 = I``, on seeded random matrices of every size the control step inverts."""

from __future__ import annotations

import numpy as np
import pytest

from motionforce._small import inv_small


def _well_conditioned(rng: np.random.Generator, n: int) -> np.ndarray:
    """A random n x n matrix with singular values in [0.1, 10] (condition <= 100)."""
    U = np.linalg.qr(rng.standard_normal((n, n)))[0]
    V = np.linalg.qr(rng.standard_normal((n, n)))[0]
    return (U * 10.0 ** rng.uniform(-1.0, 1.0, n)) @ V.T


def _inverses(n: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """500 seeded ``(M, inv_small(M))`` pairs of well-conditioned n x n matrices."""
    rng = np.random.default_rng(seed)
    pairs = []
    for _ in range(500):
        M = _well_conditioned(rng, n)
        inv = inv_small(M)
        assert inv is not None
        pairs.append((M, inv))
    return pairs


@pytest.mark.parametrize("n", [1, 2, 3, 4, 6])
def test_inverse_matches_lapack(n: int) -> None:
    for M, inv in _inverses(n, 20261224 + n):
        # cond <= 100: both inverses are within ~100 eps of the true one, relative
        np.testing.assert_allclose(inv, np.linalg.inv(M), rtol=0, atol=1e-12 * np.abs(inv).max())


@pytest.mark.parametrize("n", [1, 2, 3])
def test_inverse_is_a_right_inverse(n: int) -> None:
    for M, inv in _inverses(n, 7 + n):
        np.testing.assert_allclose(M @ inv, np.eye(n), rtol=0, atol=1e-12)


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_singular_matrix_gives_none(n: int) -> None:
    M = np.zeros((n, n))
    assert inv_small(M) is None
    if 1 < n <= 3:  # two equal rows: the closed form's determinant is exactly zero
        rng = np.random.default_rng(n)
        R = rng.integers(-3, 4, size=(n, n)).astype(float)
        R[1] = R[0]
        assert inv_small(R) is None


@pytest.mark.parametrize("n", [1, 2, 3])
def test_non_finite_matrix_gives_none(n: int) -> None:
    M = np.eye(n)
    M[0, 0] = np.nan
    assert inv_small(M) is None
