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
uses -|S_h - eta|^2 w = sum_j (2 w eta_j) S_j + sum_j (-w) S_j^2 + (-4 w), w = 1/xi^2
(every |eta|^2 = 4). 32 exps per layer instead of 256.

Floating point (docs/controller.md, "Bit-identical evaluation"): every
operation here is an IEEE operation with one defined order, so that the native
C controller can repeat it bit for bit. The nine terms of a half exponent are
multiplied elementwise and summed in the order above by ``np.add.accumulate``
(a sequential sum by definition: partial sum t is the sum of terms 0..t);
the exponentials are ``ieee_math``'s exp, one vectorised call over all halves
(``bind_exp``), the same bits as its scalar form and as ``ftlm_exp`` in C on
every platform: neither the C library's ``exp`` (its last bit differs between C
libraries) nor ``np.exp`` (numpy's own SIMD exponential on AVX-512 machines). A
matrix product (``np.dot``) is not used either: it sums in the order and with the
fused multiply-adds of the BLAS kernel chosen at run time.
"""

from __future__ import annotations

import numpy as np

from .ieee_math import bind_exp, exp_array

__all__ = ["N_INPUTS", "N_NODES", "N_TERMS", "cube_centres", "gaussian_rbf", "GaussianRBFBank"]

N_INPUTS = 8
N_NODES = 2 ** N_INPUTS
N_TERMS = 9
"""Terms of one half exponent: 4 linear (2 w eta_j S_j), 4 square (-w S_j^2), 1 constant (-4 w)."""


def cube_centres(dim: int = N_INPUTS) -> np.ndarray:
    """The 2^dim corners of [-1, 1]^dim, shape (2^dim, dim), order as in the module doc."""
    k = np.arange(2 ** dim)[:, None]
    bits = (k >> np.arange(dim - 1, -1, -1)[None, :]) & 1
    return (2.0 * bits - 1.0).astype(np.float64)


def gaussian_rbf(S, xi: float, centres: np.ndarray | None = None) -> np.ndarray:
    """Reference (direct, allocating) evaluation of eq. 10: exp(-|S - eta_k|^2 / xi^2)."""
    c = cube_centres() if centres is None else centres
    d = np.asarray(S, dtype=float)[None, :] - c
    return exp_array(-np.sum(d * d, axis=1) / (xi * xi))


class GaussianRBFBank:
    """Evaluates several Gaussian layers at once, without allocation.

    Row r of the output is Z(inputs[r]) with width ``widths[r]``, as the Kronecker
    product Z = A (x) B of two 16-node half layers (module doc): A on inputs 0-3,
    B on inputs 4-7. Half h of row r is column 2 r + h of the half arrays; its
    exponent at corner a (``cube_centres(4)`` order) is the sequential sum over
    t = 0..8 of term_t * K[t, 2 r + h, a], with the terms

        t = 0..3: S_(4h+t),  t = 4..7: S_(4h+t-4)^2,  t = 8: 1,
        K[t] = 2 w eta_a,t (t < 4),  -w (4 <= t < 8),  -4 w (t = 8),  w = 1/xi_r^2,

    then A_a = exp(exponent) (``ieee_math.exp``, all halves in one vectorised call) and
    z_(16 a + b) = A_a * B_b.
    """

    def __init__(self, widths) -> None:
        w = np.asarray(widths, dtype=float).reshape(-1)
        if w.size == 0 or not np.all(np.isfinite(w)) or np.any(w <= 0):
            raise ValueError(f"RBF widths must be finite and > 0, got {widths!r}")
        self.rows = int(w.size)
        self.widths = tuple(float(x) for x in w)
        self.centres = cube_centres()
        self._inv_w2 = tuple(1.0 / (x * x) for x in self.widths)
        halves = 2 * self.rows
        eta = cube_centres(4)                                             # (16, 4)
        K = np.empty((N_TERMS, halves, 16))
        for r, iw in enumerate(self._inv_w2):
            for h in (0, 1):
                col = 2 * r + h
                for t in range(4):
                    K[t, col] = (2.0 * iw) * eta[:, t]                    # +-2w, exact
                K[4:8, col] = -iw
                K[8, col] = -4.0 * iw
        self._K = K
        self._products = np.empty_like(K)
        self._sums = np.empty_like(K)
        self._exponents = self._sums[N_TERMS - 1].reshape(-1)            # the full sums (view)
        self._halves = np.empty((halves, 16))
        h = self._halves.reshape(self.rows, 2, 16)
        self._h_lo = h[:, 0, :, None]
        self._h_hi = h[:, 1, None, :]

    @property
    def inverse_squared_widths(self) -> tuple:
        """w_r = 1 / xi_r^2 per row."""
        return self._inv_w2

    def term_index(self, rows_inputs, n_vars: int) -> tuple:
        """Where each term comes from when the inputs of every row are picked from one vector
        v of ``n_vars`` values (row r's input j is ``v[rows_inputs[r][j]]``): indices into
        x = [v (n_vars), v * v (n_vars), 1], in the (N_TERMS, 2 rows) order of the terms."""
        rows_inputs = [tuple(int(i) for i in r) for r in rows_inputs]
        if len(rows_inputs) != self.rows or any(len(r) != N_INPUTS or not all(0 <= i < n_vars for i in r)
                                                for r in rows_inputs):
            raise ValueError(f"rows_inputs must be {self.rows} rows of {N_INPUTS} indices < {n_vars}")
        index = []
        for t in range(N_TERMS):
            for r in range(self.rows):
                for h in (0, 1):
                    idx = rows_inputs[r][4 * h:4 * h + 4]
                    index.append(idx[t] if t < 4 else n_vars + idx[t - 4] if t < 8 else 2 * n_vars)
        return tuple(index)

    def bind(self, out: np.ndarray, terms: np.ndarray):
        """A function ``evaluate()`` writing Z into ``out`` from ``terms``.

        ``out``: float64 (rows, copies, 256) with contiguous last axis (may be a strided view):
        every copy c of row r receives Z(inputs[r]) (the caller keeps Z next to each weight row
        that uses it). ``terms``: float64 vector of N_TERMS * 2 rows values in the order of
        ``term_index``, filled by the caller before each call."""
        if (out.ndim != 3 or out.shape[0] != self.rows or out.shape[2] != N_NODES
                or out.strides[2] != out.itemsize or out.dtype != np.float64):
            raise ValueError(f"RBF output must be float64 ({self.rows}, copies, {N_NODES}) with a "
                             f"contiguous last axis, got {out.shape}")
        out4 = out.reshape(self.rows, out.shape[1], 16, 16)
        if not np.shares_memory(out4, out):
            raise ValueError("RBF output: cannot be viewed as (rows, copies, 16, 16)")
        if terms.shape != (N_TERMS * 2 * self.rows,) or terms.dtype != np.float64:
            raise ValueError(f"RBF terms must be a float64 vector of {N_TERMS * 2 * self.rows} values")
        terms3 = terms.reshape(N_TERMS, 2 * self.rows, 1)
        K, products, sums, exponents = self._K, self._products, self._sums, self._exponents
        exp_halves = bind_exp(exponents, self._halves.reshape(-1))
        h_lo, h_hi = self._h_lo[:, None], self._h_hi[:, None]            # (rows, 1, 16, 1), (rows, 1, 1, 16)
        multiply, accumulate = np.multiply, np.add.accumulate

        def evaluate():
            multiply(terms3, K, products)                  # each term of each half exponent
            accumulate(products, 0, None, sums)             # sequential sum over the 9 terms (axis 0)
            exp_halves()                                    # A, B: ieee_math's exp, elementwise
            multiply(h_lo, h_hi, out4)                     # Z = A (x) B, into every copy
            return out

        return evaluate

    def evaluate(self, inputs) -> np.ndarray:
        """Z of ``inputs`` ((rows, 8)), a new (rows, 256) array (same floats as the bound path)."""
        x = np.asarray(inputs, dtype=float).reshape(self.rows, N_INPUTS)
        v = x.reshape(-1).tolist()
        n = len(v)
        xv = v + [a * a for a in v] + [1.0]
        index = self.term_index([range(N_INPUTS * r, N_INPUTS * (r + 1)) for r in range(self.rows)], n)
        terms = np.array([xv[i] for i in index])
        out = np.empty((self.rows, 1, N_NODES))
        return self.bind(out, terms)()[:, 0]
