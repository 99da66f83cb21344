"""Small matrix products in one fixed order of operations, without BLAS.

numpy's ``@``, ``dot`` and ``linalg`` hand float64 work to OpenBLAS, whose kernel is
chosen per CPU (with FMA or without, each with its own order of additions), so the
same product can differ in its last bits from one machine (or ``OPENBLAS_CORETYPE``)
to another. The products here are element-wise numpy arithmetic instead: every entry
is ``((0 + a_0 b_0) + a_1 b_1) + ...``, each product rounded, the sum taken left to
right from +0. That is also the order of OpenBLAS's kernels without FMA, so on such a
kernel (``OPENBLAS_CORETYPE=Sandybridge``) these are numpy's bits exactly, signed
zeros included (``tests/test_products.py``).

Shapes broadcast like ``@``: ``matmul`` (..., m, k) x (..., k, n) -> (..., m, n);
``matvec`` (..., m, k) x (..., k) -> (..., m); ``vecmat`` (..., k) x (..., k, n) ->
(..., n); ``dot`` (..., k) x (..., k) -> (...). Meant for k = 2..4 (one numpy
operation per term); the result is a new float64 array.
"""

from __future__ import annotations

import numpy as np

__all__ = ["det", "det3", "dot", "lstsq2", "matmul", "matmuls", "matvec", "norm", "solve", "vecmat"]


def _sum_of_products(terms) -> np.ndarray:
    """``((0 + t_0) + t_1) + ...`` for an iterable of (a, b) pairs, products rounded."""
    terms = iter(terms)
    a, b = next(terms)
    acc = np.multiply(a, b, dtype=float)
    acc += 0.0  # -0 -> +0, as a sum started from 0 has it
    for a, b in terms:
        acc += a * b
    return acc


def matmul(A, B) -> np.ndarray:
    """``A @ B``: (..., m, k) x (..., k, n) -> (..., m, n), summed over k in order."""
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    return _sum_of_products((A[..., :, j, None], B[..., None, j, :]) for j in range(A.shape[-1]))


def matmuls(*matrices) -> np.ndarray:
    """``M_1 @ M_2 @ ... @ M_k``, multiplied left to right as ``@`` chains."""
    out = np.asarray(matrices[0], dtype=float)
    for M in matrices[1:]:
        out = matmul(out, M)
    return out


def matvec(A, x) -> np.ndarray:
    """``A @ x`` for vectors x: (..., m, k) x (..., k) -> (..., m)."""
    A = np.asarray(A, dtype=float)
    x = np.asarray(x, dtype=float)
    return _sum_of_products((A[..., :, j], x[..., j, None]) for j in range(A.shape[-1]))


def vecmat(x, A) -> np.ndarray:
    """``x @ A`` for row vectors x: (..., k) x (..., k, n) -> (..., n)."""
    A = np.asarray(A, dtype=float)
    x = np.asarray(x, dtype=float)
    return _sum_of_products((x[..., j, None], A[..., j, :]) for j in range(A.shape[-2]))


def dot(a, b) -> np.ndarray:
    """``sum(a * b)`` over the last axis, in order: (..., k) x (..., k) -> (...)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return _sum_of_products((a[..., j], b[..., j]) for j in range(a.shape[-1]))


def norm(v) -> np.ndarray:
    """Euclidean norm over the last axis, ``sqrt(dot(v, v))``: (..., k) -> (...)."""
    return np.sqrt(dot(v, v))


def det3(M) -> np.ndarray:
    """Determinant of 3x3 matrices (..., 3, 3) -> (...), by the first row's cofactors:
    ``m00 (m11 m22 - m12 m21) - m01 (m10 m22 - m12 m20) + m02 (m10 m21 - m11 m20)``."""
    M = np.asarray(M, dtype=float)
    m = [[M[..., i, j] for j in range(3)] for i in range(3)]
    return (
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    )


def solve(A, b) -> np.ndarray:
    """``x`` with ``A x = b`` for a stack of small systems: A (M, n, n), b (M, n) -> (M, n).

    Gaussian elimination with partial pivoting (the row of the largest ``|pivot|``,
    the first on a tie), then back substitution, each in a fixed order (LAPACK's
    ``gesv`` blocks and orders its sums by the BLAS kernel). A zero pivot gives inf
    or NaN in that row, as a singular system has no answer; callers damp A.
    """
    A = np.array(A, dtype=float)
    x = np.array(b, dtype=float)
    M, n = x.shape
    rows = np.arange(M)
    for k in range(n):
        p = k + np.argmax(np.abs(A[:, k:, k]), axis=1)
        A[rows, k], A[rows, p] = A[rows, p], A[rows, k].copy()
        x[rows, k], x[rows, p] = x[rows, p], x[rows, k].copy()
        f = A[:, k + 1 :, k] / A[:, k, None, k]  # (M, n - k - 1)
        A[:, k + 1 :, k:] -= f[:, :, None] * A[:, None, k, k:]
        x[:, k + 1 :] -= f * x[:, None, k]
    for k in range(n - 1, -1, -1):
        acc = x[:, k].copy()
        for j in range(k + 1, n):
            acc -= A[:, k, j] * x[:, j]
        x[:, k] = acc / A[:, k, k]
    return x


def det(A) -> np.ndarray:
    """Determinants of a stack of small matrices, (M, n, n) -> (M,): the product of the
    pivots of Gaussian elimination with partial pivoting (as ``solve``), in a fixed
    order; numpy's ``det`` takes LAPACK's ``getrf`` and then ``exp(sum(log|pivot|))``."""
    A = np.array(A, dtype=float)
    M, n = A.shape[0], A.shape[-1]
    rows = np.arange(M)
    out = np.ones(M)
    for k in range(n):
        p = k + np.argmax(np.abs(A[:, k:, k]), axis=1)
        swapped = p != k
        A[rows, k], A[rows, p] = A[rows, p], A[rows, k].copy()
        out = np.where(swapped, -out, out) * A[:, k, k]
        with np.errstate(invalid="ignore", divide="ignore"):
            f = A[:, k + 1 :, k] / A[:, k, None, k]
        f = np.where(A[:, k, None, k] == 0.0, 0.0, f)  # a zero column: det 0 already
        A[:, k + 1 :, k:] -= f[:, :, None] * A[:, None, k, k:]
    return out


def lstsq2(J, r) -> np.ndarray:
    """The minimum-norm least-squares ``x`` of ``J x = r`` for two unknowns, as
    ``pinv(J) @ r``: J (M, k, 2), r (M, k) -> (M, 2).

    Modified Gram-Schmidt with the longer column first (``J = Q R``, R upper 2x2),
    ``Q^T r`` taken by the same projections, each in a fixed order. Where the second
    column's remainder is below ``k eps`` times the first column's length (rank 1, as
    ``pinv``'s default cutoff ``max(k, 2) eps`` on the singular values), the
    minimum-norm answer ``(r11, r12) (q1 . r) / (r11^2 + r12^2)`` of the rank-1 part;
    0 where both columns are 0.
    """
    J = np.asarray(J, dtype=float)
    r = np.asarray(r, dtype=float)
    n0, n1 = norm(J[..., 0]), norm(J[..., 1])
    first = np.where(n1 > n0, 1, 0)  # (M,) the column taken first
    a = np.where((first == 0)[:, None], J[..., 0], J[..., 1])
    b = np.where((first == 0)[:, None], J[..., 1], J[..., 0])
    r11 = np.maximum(n0, n1)
    with np.errstate(invalid="ignore", divide="ignore"):
        q1 = a / r11[:, None]
        r12 = dot(q1, b)
        v = b - r12[:, None] * q1
        r22 = norm(v)
        q2 = v / r22[:, None]
        y1 = dot(q1, r)
        y2 = dot(q2, r - y1[:, None] * q1)
        x2 = y2 / r22
        full = (y1 - r12 * x2) / r11
        rank1 = y1 / (r11 * r11 + r12 * r12)
    rank2 = r22 > max(J.shape[-2], 2) * np.finfo(float).eps * r11
    xa = np.where(rank2, full, rank1 * r11)
    xb = np.where(rank2, x2, rank1 * r12)
    xa = np.where(r11 > 0, xa, 0.0)
    xb = np.where(r11 > 0, xb, 0.0)
    return np.where((first == 0)[:, None], np.stack([xa, xb], -1), np.stack([xb, xa], -1))
