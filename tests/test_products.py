"""Fixed-order products (model/products.py) and the rotation error's accuracy."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from ikcheck.model import products
from ikcheck.model.kinematics import (
    axis_angle_to_matrix,
    pose_error,
    quat_to_matrix,
    rotation_error,
    transform_inverse,
)


def _loop_sum(pairs) -> float:
    """``((0 + a_0 b_0) + a_1 b_1) + ...`` on Python floats: the order the module promises."""
    acc = 0.0
    for a, b in pairs:
        acc = acc + a * b
    return acc


def _bits(x) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=float).view(np.int64)


def test_products_sum_in_order_from_plus_zero():
    rng = np.random.default_rng(0)
    A = rng.standard_normal((50, 3, 4)) * rng.choice([1e-9, 1.0, 1e9], (50, 1, 1))
    B = rng.standard_normal((50, 4, 2))
    A[::5, 1] = -0.0  # an all-negative-zero sum is +0, as a sum started from 0 gives it
    x = rng.standard_normal((50, 4))
    got_mm, got_mv = products.matmul(A, B), products.matvec(A, x)
    got_vm, got_dot = products.vecmat(x, B), products.dot(A[:, 0], x)
    for n in range(50):
        for i in range(3):
            row = A[n, i].tolist()
            assert _bits(got_mv[n, i]) == _bits(_loop_sum(zip(row, x[n].tolist())))
            for j in range(2):
                assert _bits(got_mm[n, i, j]) == _bits(_loop_sum(zip(row, B[n, :, j].tolist())))
        for j in range(2):
            assert _bits(got_vm[n, j]) == _bits(_loop_sum(zip(x[n].tolist(), B[n, :, j].tolist())))
        assert _bits(got_dot[n]) == _bits(_loop_sum(zip(A[n, 0].tolist(), x[n].tolist())))
    assert not np.signbit(got_mm[::5, 1]).any()


def test_products_broadcast_like_matmul():
    rng = np.random.default_rng(1)
    C = rng.standard_normal((3, 3))
    X = rng.standard_normal((7, 2, 3))
    assert products.vecmat(X, C).shape == (7, 2, 3)
    assert products.matmul(X[:, None], C).shape == (7, 1, 2, 3)
    assert products.matvec(C, X).shape == (7, 2, 3)
    np.testing.assert_allclose(products.vecmat(X, C), X @ C, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(products.matvec(C, X), X @ C.T, rtol=1e-14, atol=1e-15)


def test_det3_is_the_determinant():
    rng = np.random.default_rng(2)
    M = rng.standard_normal((200, 3, 3))
    np.testing.assert_allclose(products.det3(M), np.linalg.det(M), rtol=1e-12, atol=1e-14)
    assert products.det3(np.eye(3)) == 1.0


def _exact_angle(A: np.ndarray, B: np.ndarray) -> float:
    """Angle of ``A B^T`` with the float matrices taken as exact: skew part and trace in
    rationals, then one square root and atan2 in floats (at most about 1 ulp off)."""
    a = [[Fraction(float(v)) for v in row] for row in A]
    b = [[Fraction(float(v)) for v in row] for row in B]
    R = [[sum(a[i][k] * b[j][k] for k in range(3)) for j in range(3)] for i in range(3)]
    v = (R[2][1] - R[1][2], R[0][2] - R[2][0], R[1][0] - R[0][1])
    s2 = (v[0] ** 2 + v[1] ** 2 + v[2] ** 2) / 4
    c = (R[0][0] + R[1][1] + R[2][2] - 1) / 2
    return math.atan2(math.sqrt(float(s2)), float(c))


@pytest.mark.parametrize("lo", [1e-16, 1e-12, 1e-8, 1e-4, 1e-1, 1.0, 2.5, 3.1])
def test_rotation_error_keeps_its_relative_accuracy(lo):
    # arccos of the trace loses everything below ~1e-8 rad, and the skew part of the
    # product R_ref R_test^T keeps only ~1e-16 rad absolute; taken from R_test - R_ref
    # the angle keeps a few ulp however small it is.
    rng = np.random.default_rng(3)
    angle = np.exp(rng.uniform(np.log(lo), np.log(min(10 * lo, np.pi)), 40))
    A = quat_to_matrix(rng.standard_normal((40, 4)))
    B = np.einsum("nij,njk->nik", axis_angle_to_matrix(rng.standard_normal((40, 3)), angle), A)
    got = rotation_error(A, B)
    exact = np.array([_exact_angle(A[i], B[i]) for i in range(40)])
    assert (np.abs(got - exact) <= 4 * np.spacing(exact)).all()
    _, dr = pose_error(np.broadcast_to(np.eye(4), (40, 4, 4)).copy(), np.eye(4))
    assert (dr == 0).all()


def test_pose_error_and_inverse_of_exact_cases():
    T = np.eye(4)
    T[:3, :3] = axis_angle_to_matrix([0.0, 0.0, 1.0], np.pi / 2)
    T[:3, 3] = [1.0, 2.0, 3.0]
    assert pose_error(T, T) == (0.0, 0.0)
    dt, dr = pose_error(np.eye(4), T)
    assert dt == math.sqrt(14.0) and abs(dr - np.pi / 2) < 1e-15
    np.testing.assert_allclose(transform_inverse(T) @ T, np.eye(4), atol=1e-15)
    np.testing.assert_allclose(transform_inverse(T)[:3, 3], [-2.0, 1.0, -3.0], atol=1e-15)
