"""Gaussian radial basis functions (paper eq. 10) on the corners of the +-1 cube.

Section 4.1: "256 nodes, the center parameters of NN are either -1 or 1". With
8-dimensional inputs S and S_tau (see ``fixed_time``), 256 = 2^8 centres with
entries +-1 are exactly the corners of the cube [-1, 1]^8.

Centre order (deterministic, part of the weight layout): row k of
``cube_centres()`` is the binary expansion of k over the 8 inputs, input 0 the
most significant bit, bit 0 -> -1 and bit 1 -> +1. Row 0 = all -1, row 255 =
all +1, row 1 = [-1, ..., -1, +1].

Node value (eq. 10): z_k(S) = exp(-|S - eta_k|^2 / xi^2). Because every
|eta_k|^2 = 8, |S - eta_k|^2 = |S|^2 + 8 - 2 eta_k . S, so a whole layer is one
256 x 8 matrix-vector product plus one exp.
"""

from __future__ import annotations

import numpy as np

__all__ = ["N_INPUTS", "N_NODES", "cube_centres", "gaussian_rbf", "GaussianRBFBank"]

N_INPUTS = 8
N_NODES = 2 ** N_INPUTS


def cube_centres(dim: int = N_INPUTS) -> np.ndarray:
    """The 2^dim corners of [-1, 1]^dim, shape (2^dim, dim), order as in the module doc."""
    k = np.arange(2 ** dim)[:, None]
    bits = (k >> np.arange(dim - 1, -1, -1)[None, :]) & 1
    return (2.0 * bits - 1.0).astype(np.float64)


def gaussian_rbf(S, xi: float, centres: np.ndarray | None = None) -> np.ndarray:
    """Reference (direct, allocating) evaluation of eq. 10: exp(-|S - eta_k|^2 / xi^2)."""
    c = cube_centres() if centres is None else centres
    d = np.asarray(S, dtype=float)[None, :] - c
    return np.exp(-np.sum(d * d, axis=1) / (xi * xi))


class GaussianRBFBank:
    """Evaluates several Gaussian layers at once, without allocation.

    Row r of the output is Z(inputs[r]) with width ``widths[r]``. The exponent
    -(|S|^2 + 8 - 2 eta.S)/xi^2 of all rows is one (rows x 9) @ (9 x 256) product
    against the centres augmented with a row of ones, followed by one in-place exp.
    """

    def __init__(self, widths) -> None:
        w = np.asarray(widths, dtype=float).reshape(-1)
        if w.size == 0 or not np.all(np.isfinite(w)) or np.any(w <= 0):
            raise ValueError(f"RBF widths must be finite and > 0, got {widths!r}")
        self.rows = int(w.size)
        self.widths = tuple(float(x) for x in w)
        self.centres = cube_centres()
        aug = np.ones((N_INPUTS + 1, N_NODES))
        aug[:N_INPUTS] = self.centres.T
        self._centres_aug = aug                                           # (9, 256)
        self._inv_w2 = tuple(1.0 / (x * x) for x in self.widths)
        self._coef = np.empty((self.rows, N_INPUTS + 1))
        self._coef_flat = self._coef.reshape(-1)

    def evaluate_lists(self, inputs, out: np.ndarray) -> np.ndarray:
        """Fast path: ``inputs`` = sequence of ``rows`` lists of 8 Python floats;
        ``out`` a C-contiguous (rows, 256) float64 array (may be a view)."""
        # unrolled for the 8 inputs; same operations in the same order as the loop form
        # (|S|^2 accumulated left to right from 0.0), so the result is bit-identical
        coef = []
        extend = coef.extend
        for S, iw in zip(inputs, self._inv_w2):
            a0, a1, a2, a3, a4, a5, a6, a7 = S
            ss = 0.0 + a0 * a0 + a1 * a1 + a2 * a2 + a3 * a3 + a4 * a4 + a5 * a5 + a6 * a6 + a7 * a7
            two = 2.0 * iw
            extend((two * a0, two * a1, two * a2, two * a3, two * a4, two * a5, two * a6, two * a7,
                    -(ss + N_INPUTS) * iw))
        self._coef_flat[:] = coef
        np.dot(self._coef, self._centres_aug, out=out)
        np.exp(out, out=out)
        return out

    def evaluate_into(self, inputs: np.ndarray, out: np.ndarray) -> np.ndarray:
        """``out[r] = exp(-|inputs[r] - eta|^2 / widths[r]^2)``; inputs (rows, 8), out (rows, 256)."""
        x = np.asarray(inputs, dtype=float).reshape(self.rows, N_INPUTS)
        return self.evaluate_lists(x.tolist(), out)

    def evaluate(self, inputs) -> np.ndarray:
        """Allocating convenience wrapper."""
        return self.evaluate_into(inputs, np.empty((self.rows, N_NODES)))
