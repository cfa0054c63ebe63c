"""Gaussian RBF basis (eq. 10) on the 2^8 cube corners."""
import itertools
import math

import numpy as np

from ftlm_controller import GaussianRBFBank, cube_centres, gaussian_rbf
from ftlm_controller.ieee_math import exp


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


# ---- the floating-point contract the native controller repeats (docs/controller.md,
# "Bit-identical evaluation"): written here with Python scalars only

def _pairwise(a):
    """numpy's pairwise summation (loops_utils.h.src) of a sequence of floats."""
    n = len(a)
    if n < 8:
        res = -0.0
        for x in a:
            res += x
        return res
    if n <= 128:
        r = list(a[:8])
        i = 8
        while i < n - n % 8:
            for j in range(8):
                r[j] += a[i + j]
            i += 8
        res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
        for x in a[i:]:
            res += x
        return res
    n2 = n // 2
    n2 -= n2 % 8
    return _pairwise(a[:n2]) + _pairwise(a[n2:])


def _scalar_layer(S, xi):
    """Z(S) as rbf.py documents it: per half, the 9 terms summed in order, ieee_math's scalar
    exp, A (x) B."""
    iw = 1.0 / (xi * xi)
    halves = []
    for h in (0, 1):
        s = S[4 * h:4 * h + 4]
        half = []
        for a in range(16):
            eta = [1.0 if a >> (3 - t) & 1 else -1.0 for t in range(4)]
            terms = [s[t] * ((2.0 * iw) * eta[t]) for t in range(4)] + [(x * x) * -iw for x in s] + [-4.0 * iw]
            e = terms[0]
            for term in terms[1:]:
                e = e + term
            half.append(exp(e))
        halves.append(half)
    return [halves[0][k >> 4] * halves[1][k & 15] for k in range(256)]


def test_bank_is_the_documented_scalar_evaluation_bit_for_bit():
    rng = np.random.default_rng(3)
    bank = GaussianRBFBank([4.0, 2.0, 3.0])
    for _ in range(20):
        X = rng.normal(scale=2.0, size=(3, 8))
        out = bank.evaluate(X)
        for r, xi in enumerate((4.0, 2.0, 3.0)):
            assert out[r].tolist() == _scalar_layer(X[r].tolist(), xi)


def test_node_sums_are_numpys_pairwise_summation():
    """The controller sums psi.Z and |Z|^2 with np.add.reduce over rows of 256; the native
    controller repeats numpy's pairwise algorithm. If a numpy release changes it, this fails."""
    rng = np.random.default_rng(4)
    for shape in ((2, 3, 256), (4, 2, 256)):
        x = rng.normal(size=shape) * np.exp(rng.normal(scale=8.0, size=shape))
        out = np.empty(shape[:2])
        np.add.reduce(x, axis=2, out=out)
        expected = [[0.0 + _pairwise(row.tolist()) for row in block] for block in x]
        assert out.tolist() == expected


def test_controller_psi_dot_z_is_the_pairwise_sum_of_the_products():
    from ftlm_controller import FixedTimeController

    rng = np.random.default_rng(5)
    c = FixedTimeController()
    for k in range(30):
        c.compute(rng.uniform(-0.3, 0.3, 2), rng.uniform(-1, 1, 2), [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
        c.advance(1e-3)
    c.compute([0.1, -0.05], [0.3, 0.2], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
    st = c.get_state()
    W = np.vstack([st["psi"], st["psi_tau"]])
    assert np.abs(W).max() > 0
    Z = st["held_Z"]
    for k in range(4):
        z = Z[k // 2].tolist()
        nn = 0.0 + _pairwise([w * zi for w, zi in zip(W[k].tolist(), z)])
        assert nn == (c.nn_dynamics + c.nn_deadzone)[k]
        assert st["held_zz"][k] == 0.0 + _pairwise([zi * zi for zi in z])
