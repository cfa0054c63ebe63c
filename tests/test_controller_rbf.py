"""Gaussian RBF basis (eq. 10) on the 2^8 cube corners."""
import itertools

import numpy as np

from ftlm_controller import GaussianRBFBank, cube_centres, gaussian_rbf


def test_centres_are_exactly_the_cube_corners():
    c = cube_centres()
    assert c.shape == (256, 8)
    assert set(np.unique(c)) == {-1.0, 1.0}
    assert len({tuple(r) for r in c}) == 256
    assert {tuple(r) for r in c} == set(itertools.product((-1.0, 1.0), repeat=8))
    # documented order: row k = binary of k, input 0 most significant, bit 1 -> +1
    assert np.all(c[0] == -1) and np.all(c[255] == 1)
    assert list(c[1]) == [-1.0] * 7 + [1.0] and list(c[128]) == [1.0] + [-1.0] * 7


def test_fast_bank_equals_direct_formula():
    rng = np.random.default_rng(0)
    bank = GaussianRBFBank([4.0, 2.0, 3.0])
    for _ in range(20):
        X = rng.normal(scale=2.0, size=(3, 8))
        out = bank.evaluate(X)
        for r, xi in enumerate((4.0, 2.0, 3.0)):
            direct = np.exp(-np.sum((X[r][None, :] - cube_centres()) ** 2, axis=1) / xi ** 2)
            np.testing.assert_allclose(out[r], direct, rtol=1e-12, atol=1e-300)
            np.testing.assert_allclose(gaussian_rbf(X[r], xi), direct, rtol=1e-14)
    # at a corner, that node is exactly 1
    assert bank.evaluate(np.tile(cube_centres()[77], (3, 1)))[:, 77] == __import__("pytest").approx(1.0)
