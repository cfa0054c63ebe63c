"""Gaussian radial basis functions (paper eq. 10) on the corners of the +-1 cube.

Section 4.1: "256 nodes, the center parameters of NN are either -1 or 1". With
8-dimensional inputs S and S_tau (see ``fixed_time``), 256 = 2^8 centres with
entries +-1 are exactly the corners of the cube [-1, 1]^8.

Centre order (deterministic, part of the weight layout): row k of
``cube_centres()`` is the binary expansion of k over the 8 inputs, input 0 the
most significant bit, bit 0 -> -1 and bit 1 -> +1. Row 0 = all -1, row 255 =
all +1, row 1 = [-1, ..., -1, +1].

Node value (eq. 10): z_k(S) = exp(-|S - eta_k|^2 / xi^2). The Gaussian is
separable and the centres are the product set {-1, 1}^4 x {-1, 1}^4, so with
centre k = 16 a + b (a = the corner of inputs 0-3, b of inputs 4-7)

    z_k(S) = A_a B_b,  A_a = exp(-|S_0:4 - eta_a|^2 / xi^2),  B_b = exp(-|S_4:8 - eta_b|^2 / xi^2),

i.e. Z = A (x) B, a Kronecker (outer) product of two 16-node layers; each half
uses |S_h - eta|^2 = |S_h|^2 + 4 - 2 eta . S_h (every |eta|^2 = 4). 32 exps per
layer instead of 256. Deterministic (fixed operation order); it differs from
the single exponent exp(-|S - eta_k|^2 / xi^2) by a few ulps (the product of two
rounded exps; see docs/controller.md for the effect on the closed loop).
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

    Row r of the output is Z(inputs[r]) with width ``widths[r]``, as the Kronecker
    product Z = A (x) B of two 16-node half layers (module doc): A on inputs 0-3,
    B on inputs 4-7, each A_a = exp(-|S_0:4 - eta_a|^2 / xi^2) on the 16 corners of
    [-1, 1]^4. Per call, for all rows together: the 5 coefficients per half
    (2 S_j / xi^2 and -(|S_h|^2 + 4) / xi^2) into one buffer, one (2 rows x 5) @ (5 x 16)
    product and one exp of the 32 rows x 16 half exponents, then one broadcast
    multiplication A (x) B -> (rows, 256). Four numpy calls and 16 exps per half
    instead of 256 exps per layer.
    """

    def __init__(self, widths) -> None:
        w = np.asarray(widths, dtype=float).reshape(-1)
        if w.size == 0 or not np.all(np.isfinite(w)) or np.any(w <= 0):
            raise ValueError(f"RBF widths must be finite and > 0, got {widths!r}")
        self.rows = int(w.size)
        self.widths = tuple(float(x) for x in w)
        self.centres = cube_centres()
        r = self.rows
        aug = np.ones((5, 16))
        aug[:4] = cube_centres(4).T
        self._aug = aug                                                   # (5, 16)
        self._inv_w2 = tuple(1.0 / (x * x) for x in self.widths)
        self._coef = np.empty((2 * r, 5))
        self._coef_flat = self._coef.reshape(-1)
        self._halves = np.empty((2 * r, 16))
        h = self._halves.reshape(r, 2, 16)
        self._h_lo = h[:, 0, :, None]
        self._h_hi = h[:, 1, None, :]
        self._bound = {}

    @property
    def inverse_squared_widths(self) -> tuple:
        """1 / xi_r^2 per row (the factor of the coefficients, see ``bind_coefficients``)."""
        return self._inv_w2

    def _coefficients(self, inputs) -> list:
        # 2 halves per row: [2w S_j (4), -(|S_h|^2 + 4) w], |S_h|^2 = (S_0^2 + S_1^2) + (S_2^2 + S_3^2)
        coef = []
        extend = coef.extend
        for S, iw in zip(inputs, self._inv_w2):
            a0, a1, a2, a3, a4, a5, a6, a7 = S
            two = 2.0 * iw
            extend((two * a0, two * a1, two * a2, two * a3,
                    -((a0 * a0 + a1 * a1) + (a2 * a2 + a3 * a3) + 4.0) * iw,
                    two * a4, two * a5, two * a6, two * a7,
                    -((a4 * a4 + a5 * a5) + (a6 * a6 + a7 * a7) + 4.0) * iw))
        return coef

    def bind_coefficients(self, out: np.ndarray):
        """A function ``evaluate(coefficients)`` writing Z into ``out`` (C-contiguous
        (rows, 256), may be a view) from the 10 coefficients per row computed by the caller,
        exactly as ``_coefficients`` lays them out: for half h = inputs 0-3, then 4-7,
        ``2 w S_j`` (4 values) and ``-((S_a^2 + S_b^2) + (S_c^2 + S_d^2) + 4) w``, w = 1/xi_r^2."""
        if out.shape != (self.rows, N_NODES) or not out.flags.c_contiguous:
            raise ValueError(f"RBF output must be C-contiguous {(self.rows, N_NODES)}, got {out.shape}")
        out3 = out.reshape(self.rows, 16, 16)
        coef_flat, coef, aug, halves, h_lo, h_hi = (self._coef_flat, self._coef, self._aug,
                                                    self._halves, self._h_lo, self._h_hi)
        dot, exp, multiply = np.dot, np.exp, np.multiply

        def evaluate(coefficients):
            coef_flat[:] = coefficients
            dot(coef, aug, out=halves)           # half exponents, (2 rows, 16)
            exp(halves, out=halves)
            multiply(h_lo, h_hi, out=out3)       # Z = A (x) B
            return out

        return evaluate

    def bind_indexed(self, out: np.ndarray, rows_inputs, n_vars: int):
        """A function ``evaluate(x)`` writing Z into ``out`` (C-contiguous (rows, 256)) when the
        inputs of every row are picked from one vector of ``n_vars`` values v: row r's input j is
        ``v[rows_inputs[r][j]]``. ``x`` is the float64 array [v (n_vars), v * v (n_vars), 1].

        All half exponents -(|S_h|^2 + 4 - 2 eta . S_h) w are one product x @ K with a
        precomputed (2 n_vars + 1, rows * 32) matrix K (entries 2 w eta, -w and -4 w), so the
        caller computes only the squares; then one exp and one broadcast multiplication."""
        if out.shape != (self.rows, N_NODES) or not out.flags.c_contiguous:
            raise ValueError(f"RBF output must be C-contiguous {(self.rows, N_NODES)}, got {out.shape}")
        rows_inputs = [tuple(int(i) for i in r) for r in rows_inputs]
        if len(rows_inputs) != self.rows or any(len(r) != N_INPUTS or not all(0 <= i < n_vars for i in r)
                                                for r in rows_inputs):
            raise ValueError(f"rows_inputs must be {self.rows} rows of {N_INPUTS} indices < {n_vars}")
        eta = cube_centres(4)                                            # (16, 4)
        K = np.zeros((2 * n_vars + 1, 2 * self.rows, 16))
        for r, (idx, iw) in enumerate(zip(rows_inputs, self._inv_w2)):
            for h in (0, 1):
                for j, v in enumerate(idx[4 * h:4 * h + 4]):
                    K[v, 2 * r + h] += 2.0 * iw * eta[:, j]
                    K[n_vars + v, 2 * r + h] -= iw
                K[2 * n_vars, 2 * r + h] = -4.0 * iw
        K = K.reshape(2 * n_vars + 1, -1)
        out3 = out.reshape(self.rows, 16, 16)
        halves_flat, h_lo, h_hi = self._halves.reshape(-1), self._h_lo, self._h_hi
        dot, exp, multiply = np.dot, np.exp, np.multiply

        def evaluate(x):
            dot(x, K, out=halves_flat)           # all half exponents
            exp(halves_flat, out=halves_flat)
            multiply(h_lo, h_hi, out=out3)       # Z = A (x) B
            return out

        return evaluate

    def bind(self, out: np.ndarray):
        """A function ``evaluate(inputs)`` writing Z into ``out`` (C-contiguous (rows, 256),
        may be a view), with its views prepared once."""
        if out.shape != (self.rows, N_NODES) or not out.flags.c_contiguous:
            raise ValueError(f"RBF output must be C-contiguous {(self.rows, N_NODES)}, got {out.shape}")
        from_coefficients = self.bind_coefficients(out)
        coefficients = self._coefficients

        def evaluate(inputs):
            return from_coefficients(coefficients(inputs))

        return evaluate

    def evaluate_lists(self, inputs, out: np.ndarray) -> np.ndarray:
        """``inputs`` = sequence of ``rows`` sequences of 8 floats; ``out`` a C-contiguous
        (rows, 256) float64 array (may be a view)."""
        key = (out.__array_interface__["data"][0], out.shape, out.strides)
        fn = self._bound.get(key)
        if fn is None:
            if len(self._bound) >= 8:
                self._bound.clear()
            fn = self._bound[key] = self.bind(out)
        return fn(inputs)

    def evaluate_into(self, inputs: np.ndarray, out: np.ndarray) -> np.ndarray:
        """``out[r] = exp(-|inputs[r] - eta|^2 / widths[r]^2)``; inputs (rows, 8), out (rows, 256)."""
        x = np.asarray(inputs, dtype=float).reshape(self.rows, N_INPUTS)
        return self.evaluate_lists(x.tolist(), out)

    def evaluate(self, inputs) -> np.ndarray:
        """Allocating convenience wrapper."""
        out = np.empty((self.rows, N_NODES))
        return self.bind(out)(np.asarray(inputs, dtype=float).reshape(self.rows, N_INPUTS).tolist())
