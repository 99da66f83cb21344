"""Rotations, transforms, pose error and batch FK (kinematics.py): hypothesis property tests."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from ikcheck import load_robot
from ikcheck.errors import IkcheckError
from ikcheck.model.kinematics import (
    axis_angle_to_matrix,
    fk,
    fk_frames,
    make_transform,
    matrix_to_axis_angle,
    matrix_to_quat,
    matrix_to_rpy,
    pose_error,
    quat_to_matrix,
    rotation_angle,
    rpy_to_matrix,
    transform_inverse,
)
from ikcheck.model.robot import bundled_robots

#: Products of a few 3x3 rotations with entries <= 1 are exact to a few ulp.
ROUND_TOL = 1e-12
#: The rotation angle is computed with atan2(|sin|, cos) from matrix entries that
#: are exact to ~1e-16, so it is exact to a few 1e-16 everywhere, also next to 0
#: and pi (plain arccos of the trace would be off by ~1e-8 there).
ANGLE_TOL = 1e-14
#: rpy are recovered accurately away from gimbal lock (|pitch| < pi/2 - 1e-3).
RPY_TOL = 1e-9
#: Axis recovered from a rotation of at least 1e-3 rad (sin >= 1e-3): error ~1e-16 / 1e-3.
AXIS_TOL = 1e-10

#: No deadline: the shared 2-core machine makes timings noisy; examples kept few for speed.
#: Derandomized under CI and random locally: the profile conftest.py loads decides.
PROPERTY = settings(max_examples=150)

finite = st.floats(-10.0, 10.0, allow_nan=False)
unit_vectors = arrays(float, 3, elements=st.floats(-1, 1)).filter(lambda v: np.linalg.norm(v) > 0.1)
quats = arrays(float, 4, elements=st.floats(-1, 1)).filter(lambda v: np.linalg.norm(v) > 0.1)
angles = st.floats(0.0, math.pi)


def _wrap(x):
    return (np.asarray(x) + np.pi) % (2 * np.pi) - np.pi


def _rotation(quat) -> np.ndarray:
    return quat_to_matrix(quat)


@PROPERTY
@given(quats)
def test_quaternion_round_trip(q):
    q = q / np.linalg.norm(q)
    R = quat_to_matrix(q)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=ROUND_TOL)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=ROUND_TOL)
    back = matrix_to_quat(R)
    assert back[0] >= 0
    sign = 1.0 if q[0] >= 0 else -1.0
    if abs(q[0]) < 1e-12:  # w = 0: q and -q both have w >= 0
        sign = np.sign(back @ q)
    np.testing.assert_allclose(back, sign * q, atol=ROUND_TOL)
    np.testing.assert_allclose(quat_to_matrix(back), R, atol=ROUND_TOL)


@PROPERTY
@given(
    st.floats(-math.pi, math.pi),
    st.floats(-math.pi / 2 + 1e-3, math.pi / 2 - 1e-3),
    st.floats(-math.pi, math.pi),
)
def test_rpy_round_trip_away_from_gimbal_lock(roll, pitch, yaw):
    R = rpy_to_matrix([roll, pitch, yaw])
    back = matrix_to_rpy(R)
    np.testing.assert_allclose(_wrap(back - [roll, pitch, yaw]), 0, atol=RPY_TOL)


@PROPERTY
@given(quats)
def test_matrix_rpy_matrix_round_trip_everywhere(q):
    R = _rotation(q)
    np.testing.assert_allclose(rpy_to_matrix(matrix_to_rpy(R)), R, atol=ROUND_TOL)


@pytest.mark.parametrize("pitch", [math.pi / 2, -math.pi / 2])
def test_rpy_at_gimbal_lock_still_gives_the_rotation(pitch):
    R = rpy_to_matrix([0.3, pitch, -0.4])
    rpy = matrix_to_rpy(R)
    assert rpy[2] == 0.0
    np.testing.assert_allclose(rpy_to_matrix(rpy), R, atol=ROUND_TOL)


def test_rpy_is_rz_ry_rx_about_fixed_axes():
    r, p, y = 0.1, 0.2, 0.3
    Rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    Ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    Rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    np.testing.assert_allclose(rpy_to_matrix([r, p, y]), Rz @ Ry @ Rx, atol=1e-15)


@PROPERTY
@given(unit_vectors, st.floats(1e-3, math.pi - 1e-3))
def test_axis_angle_round_trip(axis, angle):
    axis = axis / np.linalg.norm(axis)
    R = axis_angle_to_matrix(axis, angle)
    n, theta = matrix_to_axis_angle(R)
    assert theta == pytest.approx(angle, abs=ANGLE_TOL)
    np.testing.assert_allclose(n, axis, atol=AXIS_TOL)


@PROPERTY
@given(quats)
def test_matrix_axis_angle_matrix_round_trip_everywhere(q):
    R = _rotation(q)
    n, theta = matrix_to_axis_angle(R)
    np.testing.assert_allclose(axis_angle_to_matrix(n, theta), R, atol=ROUND_TOL)


@PROPERTY
@given(unit_vectors, st.sampled_from([0.0, 1e-12, 1e-9, 1e-8, 3e-8]), st.booleans())
def test_axis_angle_within_1e8_of_0_and_pi(axis, eps, near_pi):
    angle = math.pi - eps if near_pi else eps
    R = axis_angle_to_matrix(axis, angle)
    n, theta = matrix_to_axis_angle(R)
    np.testing.assert_allclose(axis_angle_to_matrix(n, theta), R, atol=ROUND_TOL)
    if near_pi:  # the axis is well defined (up to sign at exactly pi)
        u = axis / np.linalg.norm(axis)
        assert abs(abs(n @ u) - 1) < AXIS_TOL


def _pose(q, p) -> np.ndarray:
    return make_transform(_rotation(q), p)


@PROPERTY
@given(quats, arrays(float, 3, elements=finite))
def test_transform_inverse_is_the_inverse(q, p):
    T = _pose(q, p)
    Ti = transform_inverse(T)
    np.testing.assert_allclose(Ti @ T, np.eye(4), atol=ROUND_TOL * 10)
    np.testing.assert_allclose(T @ Ti, np.eye(4), atol=ROUND_TOL * 10)
    np.testing.assert_allclose(Ti, np.linalg.inv(T), atol=ROUND_TOL * 10)


def test_transform_inverse_is_batched():
    rng = np.random.default_rng(0)
    T = make_transform(quat_to_matrix(rng.normal(size=(5, 7, 4))), rng.normal(size=(5, 7, 3)))
    Ti = transform_inverse(T)
    assert Ti.shape == (5, 7, 4, 4)
    np.testing.assert_allclose(Ti @ T, np.broadcast_to(np.eye(4), T.shape), atol=1e-12)


@PROPERTY
@given(quats, arrays(float, 3, elements=finite))
def test_pose_error_of_equal_poses_is_zero(q, p):
    T = _pose(q, p)
    dt, dr = pose_error(T, T.copy())
    assert dt == 0.0
    assert dr <= ANGLE_TOL


@PROPERTY
@given(quats, arrays(float, 3, elements=finite), quats, arrays(float, 3, elements=finite))
def test_pose_error_is_symmetric(q1, p1, q2, p2):
    T1, T2 = _pose(q1, p1), _pose(q2, p2)
    a, b = pose_error(T1, T2), pose_error(T2, T1)
    assert a[0] == pytest.approx(b[0], abs=1e-12)
    assert a[1] == pytest.approx(b[1], abs=ANGLE_TOL * 10)
    assert a[0] == pytest.approx(np.linalg.norm(p1 - p2), abs=1e-12)


@PROPERTY
@given(
    quats,
    unit_vectors,
    angles,
    arrays(float, 3, elements=finite),
    arrays(float, 3, elements=finite),
)
def test_pose_error_is_the_known_angle_and_distance(q, axis, angle, p, shift):
    """R_test = Rot(axis, -angle) R_ref, so R_ref R_test^T = Rot(axis, angle)."""
    R_ref = _rotation(q)
    R_test = axis_angle_to_matrix(axis, -angle) @ R_ref
    dt, dr = pose_error(make_transform(R_ref, p), make_transform(R_test, p + shift))
    assert dr == pytest.approx(angle, abs=ANGLE_TOL * 10)
    assert dt == pytest.approx(np.linalg.norm(shift), rel=1e-12, abs=1e-15)


@PROPERTY
@given(unit_vectors, st.sampled_from([1e-15, 1e-12, 1e-10, 1e-9, 5e-9, 1e-8]), st.booleans())
def test_pose_error_within_1e8_of_0_and_pi_is_exact(axis, eps, near_pi):
    angle = math.pi - eps if near_pi else eps
    T1 = np.eye(4)
    T2 = make_transform(axis_angle_to_matrix(axis, angle).T, np.zeros(3))
    _, dr = pose_error(T1, T2)
    assert abs(dr - angle) <= ANGLE_TOL
    assert abs(rotation_angle(axis_angle_to_matrix(axis, angle)) - angle) <= ANGLE_TOL


def test_rotation_angle_of_a_half_turn_and_of_identity():
    assert rotation_angle(np.eye(3)) == 0.0
    for axis in np.eye(3):
        assert rotation_angle(axis_angle_to_matrix(axis, math.pi)) == pytest.approx(
            math.pi, abs=1e-15
        )


def test_pose_error_broadcasts():
    rng = np.random.default_rng(3)
    T = make_transform(quat_to_matrix(rng.normal(size=(10, 4))), rng.normal(size=(10, 3)))
    dt, dr = pose_error(T, T[0])
    assert dt.shape == dr.shape == (10,)
    assert dt[0] == 0 and dr[0] <= ANGLE_TOL


# ---------------------------------------------------------------- FK


@pytest.mark.parametrize("name", sorted(bundled_robots()))
def test_fk_batch_equals_a_loop_of_single_calls(name):
    robot = load_robot(name)
    q = np.random.default_rng(4).uniform(robot.lower, robot.upper, (25, robot.n))
    batch = fk(robot, q)
    assert batch.shape == (25, 4, 4)
    singles = np.array([fk(robot, qi) for qi in q])
    assert singles.shape == (25, 4, 4)
    np.testing.assert_array_equal(batch, singles)
    np.testing.assert_allclose(batch[:, 3], np.broadcast_to([0, 0, 0, 1.0], (25, 4)))
    frames = fk_frames(robot, q)
    assert frames.shape == (25, robot.n + 1, 4, 4)
    np.testing.assert_allclose(frames[:, -1], batch, atol=1e-15)


def test_fk_refuses_a_joint_vector_of_the_wrong_length():
    robot = load_robot("puma560")
    with pytest.raises(IkcheckError, match=r"q must have shape \(6,\) or \(N, 6\), got \(5,\)"):
        fk(robot, np.zeros(5))
    with pytest.raises(IkcheckError):
        fk(robot, np.zeros((2, 3, 6)))


def test_fk_of_an_empty_batch():
    assert fk(load_robot("puma560"), np.zeros((0, 6))).shape == (0, 4, 4)


def test_rpy_round_trip_near_gimbal_lock_regression():
    # Found by hypothesis in CI: cos(pitch) ~ 1.4e-8; roll taken from R[2, 1:] alone was
    # inconsistent with yaw and rebuilt the matrix 1.8e-8 off.
    R = _rotation(np.array([1.39828354e-08, 1.0, 0.0, 1.0]))
    np.testing.assert_allclose(rpy_to_matrix(matrix_to_rpy(R)), R, atol=ROUND_TOL)


_STACKED_VS_ONE_GEMM = """
import numpy as np, ikcheck
from ikcheck.model.kinematics import fk, fk_frames, times_constant
rng = np.random.default_rng(0)
links = [rng.normal(size=(4, 4))] + [L for n in ikcheck.bundled_robots()
                                      for L in ikcheck.load_robot(n).chain[1]]
for N in [*range(1, 20), 127, 4097]:
    M = rng.normal(size=(N, 4, 4)) * rng.choice([1e-3, 1.0, 1e3], size=(N, 1, 1))
    for L in links:
        assert (M @ L).tobytes() == times_constant(M, L).tobytes(), N
robot = ikcheck.load_robot("general6r_16")
q = rng.uniform(-3, 3, (2100, 6))
F = fk_frames(robot, q)
assert F[:, -1].tobytes() == fk(robot, q).tobytes()
assert (F[:, :, 3] == (0.0, 0.0, 0.0, 1.0)).all() and not np.signbit(F[:, :, 3]).any()
print("ok")
"""


@pytest.mark.parametrize("kernel", ["Haswell", "SkylakeX", "Sandybridge", "Prescott"])
def test_one_gemm_of_the_stack_has_the_bits_of_the_stacked_products(kernel):
    # times_constant multiplies (4N, 4) x (4, 4) at once: each row must get the bits
    # of its own 4x4 product, on every OpenBLAS kernel (FMA or not), and one or two
    # threads; a kernel the machine cannot run falls back to one it can.
    import os
    import subprocess
    import sys

    for threads in ("1", "2"):
        env = {**os.environ, "OPENBLAS_CORETYPE": kernel, "OPENBLAS_NUM_THREADS": threads}
        done = subprocess.run(
            [sys.executable, "-c", _STACKED_VS_ONE_GEMM], env=env, capture_output=True, text=True
        )
        assert done.stdout.strip() == "ok", done.stderr[-2000:]
