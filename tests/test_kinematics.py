"""Rotations, transforms, pose error and batch FK (kinematics.py): hypothesis property tests."""

from __future__ import annotations

import math
import warnings
from fractions import Fraction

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
    nearest_rotation,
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


# ---------------------------------------------------------------- FK without BLAS


def _exact_chain(robot, q: np.ndarray) -> list:
    """``B J_1 L_1 ... J_n L_n`` in exact rational arithmetic, from the chain's float
    constants and numpy's float cos and sin of ``q`` (n,): the value the float program
    rounds. Returns the 3x4 part as Fractions."""
    B, L, prismatic = robot.chain
    M = [[Fraction(v) for v in row] for row in B[:3].tolist()]
    for k, qk in enumerate(q.tolist()):
        if prismatic[k]:
            for i in range(3):
                M[i][3] += M[i][2] * Fraction(qk)
        else:
            c, s = Fraction(float(np.cos(qk))), Fraction(float(np.sin(qk)))
            for row in M:
                row[0], row[1] = c * row[0] + s * row[1], c * row[1] - s * row[0]
        C = [[Fraction(v) for v in row] for row in L[k].tolist()]
        M = [[sum(row[m] * C[m][j] for m in range(4)) for j in range(4)] for row in M]
    return M


#: Special joint values: exact zeros of both signs, quarter turns, half turns, the
#: smallest numbers, large angles (cos/sin of 1e6 rad are numpy's all the same).
SPECIAL_Q = [0.0, -0.0, math.pi / 2, -math.pi / 2, math.pi, -math.pi, 2 * math.pi, 1e-300,
             5e-324, 1e-9, 1e6, -3e5]  # fmt: skip

#: FK is within this many units of 2^-52 (relative to 1 for rotations, to the robot's
#: reach for positions) of the exact product of its rounded inputs: ~35 roundings
#: along the chain, each at most half a unit, mostly cancelling.
FK_ULPS = 8


@pytest.mark.parametrize("name", [*sorted(bundled_robots()), "urdf:ur5", "urdf:fanuc_lrmate200id"])
def test_fk_is_within_a_few_ulp_of_the_exact_product(name):
    from pathlib import Path

    if name.startswith("urdf:"):
        name = str(Path(__file__).parent / "urdf" / f"{name[5:]}.urdf")
    robot = load_robot(name)
    rng = np.random.default_rng(7)
    q = rng.uniform(-np.pi, np.pi, (40, robot.n))
    q = np.concatenate([q, rng.choice(SPECIAL_Q, (40, robot.n))])
    T = fk(robot, q)
    worst = 0.0
    for qi, Ti in zip(q, T):
        exact = _exact_chain(robot, qi)
        reach = robot.size + np.abs(qi[~robot.revolute]).sum()  # a slide of 1e6 m: 1e6 m
        for i in range(3):
            for j in range(4):
                scale = 1.0 if j < 3 else reach
                worst = max(worst, abs(float(Fraction(Ti[i, j]) - exact[i][j])) / scale)
    assert worst <= FK_ULPS * 2.0**-52, worst / 2.0**-52
    np.testing.assert_array_equal(T[:, 3], np.broadcast_to([0.0, 0.0, 0.0, 1.0], (len(q), 4)))
    assert not np.signbit(T[:, 3]).any()


def _dh_loop_fk(robot, q) -> np.ndarray:
    """An independent FK: the robot file's D-H matrices (Python floats, math.cos),
    multiplied one vector at a time, base and tool included."""

    def product(A, C):
        return [[sum(A[i][m] * C[m][j] for m in range(4)) for j in range(4)] for i in range(4)]

    T = robot.base.tolist()
    for j, qi in zip(robot.joints, q.tolist()):
        theta, d = (j.theta + qi, j.d) if j.revolute else (j.theta, j.d + qi)
        ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(j.alpha), math.sin(j.alpha)
        if robot.convention == "dh":
            A = [[ct, -st * ca, st * sa, j.a * ct], [st, ct * ca, -ct * sa, j.a * st],
                 [0, sa, ca, d], [0, 0, 0, 1.0]]  # fmt: skip
        else:
            A = [[ct, -st, 0, j.a], [st * ca, ct * ca, -sa, -sa * d],
                 [st * sa, ct * sa, ca, ca * d], [0, 0, 0, 1.0]]  # fmt: skip
        T = product(T, A)
    return np.array(product(T, robot.tool.tolist()))


@pytest.mark.parametrize("name", sorted(bundled_robots()))
def test_fk_agrees_with_a_plain_loop_of_dh_matrices(name):
    # other operations (theta + q rounded before its cosine, other products): the two
    # differ by rounding only, at most 2.5 units of 2^-52 x size on these robots
    robot = load_robot(name)
    q = np.random.default_rng(8).uniform(-np.pi, np.pi, (30, robot.n))
    T = fk(robot, q)
    tol = FK_ULPS * 2.0**-52 * robot.size
    for qi, Ti in zip(q, T):
        np.testing.assert_allclose(Ti, _dh_loop_fk(robot, qi), rtol=0, atol=tol)


def test_fk_of_one_vector_few_and_many_are_the_same_bits():
    # one vector and small batches run the program on floats, larger ones on columns
    from ikcheck.model.kinematics import FK_CHUNK, SMALL_FK, chain_end, chain_walk

    for name in ("puma560", "stanford", "general6r_16"):
        robot = load_robot(name)
        q = np.random.default_rng(9).uniform(-3, 3, (FK_CHUNK + 5, robot.n))
        T = fk(robot, q)
        F = fk_frames(robot, q)
        assert T.tobytes() == F[:, -1].tobytes()
        for rows in (slice(0, 1), slice(3, 3 + SMALL_FK), slice(FK_CHUNK - 2, FK_CHUNK + 5)):
            assert fk(robot, q[rows]).tobytes() == T[rows].tobytes()
            assert fk_frames(robot, q[rows]).tobytes() == F[rows].tobytes()
        assert fk(robot, q[5]).tobytes() == T[5].tobytes()
        assert chain_end(robot, q[:40], 3).tobytes() == F[:40, 3].tobytes()
        walked = list(chain_walk(robot, q[:30], 4, last_link=False))
        assert len(walked) == 5
        for i in range(4):
            assert walked[i].tobytes() == F[:30, i].tobytes()
        assert np.abs(walked[4] - F[:30, 4]).max() > 0  # F_3 J_4, not F_3 J_4 L_4


def test_fk_turns_and_slides_a_prismatic_joint():
    robot = load_robot("stanford")  # joint 3 slides
    q = np.array([0.3, -0.4, 0.25, 0.1, 0.2, 0.3])
    longer = q.copy()
    longer[2] += 0.5
    T, T2 = fk(robot, q), fk(robot, longer)
    # sliding moves the TCP 0.5 m along joint 3's axis, the frame's orientation unchanged
    axis = fk_frames(robot, q[None])[0, 2, :3, 2]
    np.testing.assert_allclose(T2[:3, 3] - T[:3, 3], 0.5 * axis, atol=1e-15)
    np.testing.assert_array_equal(T2[:3, :3], T[:3, :3])


@pytest.mark.parametrize("n", [1, 40])  # the floats path and the columns path
def test_fk_of_a_non_finite_joint_value_is_nan_from_that_joint_on(n):
    robot = load_robot("stanford")
    for bad in (np.nan, np.inf, -np.inf):
        for joint in range(robot.n):
            q = np.zeros((n, robot.n))
            q[0, joint] = bad
            with np.errstate(invalid="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # numpy's cos(inf)
                T, F = fk(robot, q), fk_frames(robot, q)
            assert np.isnan(T[0]).all()
            assert np.isnan(F[0, joint + 1 :]).all()
            assert np.isfinite(F[0, : joint + 1]).all()
            assert np.isfinite(T[1:]).all() and np.isfinite(F[1:]).all()


_FK_DIGEST = """
import hashlib, sys
import numpy as np, ikcheck
from ikcheck.model.kinematics import chain_end, chain_walk, fk, fk_frames
digest = hashlib.sha256()
rng = np.random.default_rng(0)
robots = [ikcheck.load_robot(name) for name in sorted(ikcheck.bundled_robots())]
for robot in [*robots, ikcheck.load_robot(sys.argv[1])]:
    q = rng.uniform(-3, 3, (5000, robot.n)) * rng.choice([1e-9, 1.0, 30.0], (5000, 1))
    for part in (fk(robot, q), fk(robot, q[:7]), fk(robot, q[0]), fk_frames(robot, q[:4200]),
                 chain_end(robot, q[:100], 3), *chain_walk(robot, q[:50], 4, last_link=False)):
        digest.update(np.ascontiguousarray(part).tobytes())
print(digest.hexdigest())
"""


def test_fk_bits_are_the_same_on_every_blas_kernel_and_thread_count():
    # FK multiplies without BLAS: the same bytes whichever OpenBLAS kernel (FMA or not)
    # and however many threads; a kernel the machine cannot run falls back to one it can.
    import os
    import subprocess
    import sys
    from pathlib import Path

    urdf = str(Path(__file__).parent / "urdf" / "kuka_kr6r900sixx.urdf")
    digests = {}
    for kernel in ("Haswell", "Sandybridge", "Prescott", "SkylakeX"):
        for threads in ("1", "2"):
            env = {**os.environ, "OPENBLAS_CORETYPE": kernel, "OPENBLAS_NUM_THREADS": threads}
            done = subprocess.run(
                [sys.executable, "-c", _FK_DIGEST, urdf], env=env, capture_output=True, text=True
            )
            assert done.returncode == 0, done.stderr[-2000:]
            digests[kernel, threads] = done.stdout.strip()
    assert len(set(digests.values())) == 1, digests


def _perturbed_rotations(n: int, amplitude: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(rotations, the same plus uniform noise of ``amplitude`` in every entry), (n, 3, 3)."""
    rng = np.random.default_rng(seed)
    R = quat_to_matrix(rng.normal(size=(n, 4)))
    return R, R + rng.uniform(-amplitude, amplitude, R.shape)


@pytest.mark.parametrize("amplitude", [0.0, 1e-13, 1e-9, 3e-7])
def test_nearest_rotation_is_the_polar_factor(amplitude):
    # 3e-7 per entry puts R R^T - I near the 1e-6 that pose inputs may have.
    _, M = _perturbed_rotations(4000, amplitude, seed=3)
    X = nearest_rotation(M)
    U, _, Vt = np.linalg.svd(M)
    assert np.abs(X - U @ Vt).max() < 2e-14  # the SVD's own rounding is ~3e-15
    gram = np.einsum("nij,nkj->nik", X, X) - np.eye(3)
    assert np.abs(gram).max() < 2e-15
    assert (np.linalg.det(X) > 0).all()


def test_nearest_rotation_moves_a_rotation_only_by_rounding_and_rows_are_their_own():
    R, M = _perturbed_rotations(3000, 1e-7, seed=4)
    assert np.abs(nearest_rotation(R) - R).max() <= 1e-15  # R: orthonormal to ~4e-16
    every = nearest_rotation(M)
    alone = np.concatenate([nearest_rotation(M[i : i + 1]) for i in range(0, 3000, 97)])
    assert every[::97].tobytes() == alone.tobytes()
