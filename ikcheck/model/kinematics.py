"""Forward kinematics, rotation helpers and the pose error, in pure numpy.

Conventions, stated once for the whole package:

* Everything inside ikcheck is SI: metres and radians. Units become SI only in
  ``robot.py``; they are converted back only for display.
* ``dh`` (standard Denavit-Hartenberg, the course notes):
  ``A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``.
  ``mdh`` (modified, Craig): ``A_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)``.
  A revolute joint turns ``theta_i = theta + q_i``, a prismatic one slides
  ``d_i = d + q_i``.
* A pose is the TCP frame in the world frame: ``T = base A_1 ... A_n tool``.
* Both conventions are reduced to one canonical chain (see ``Robot.chain``)::

      T = B  J_1(q_1) L_1  J_2(q_2) L_2  ...  J_n(q_n) L_n

  where ``J_i`` is ``Rz(q_i)`` (revolute) or ``Tz(q_i)`` (prismatic) and ``B``,
  ``L_i`` are constant rigid transforms (base and tool folded in). Joint i
  moves about/along the z axis of the frame ``B J_1 L_1 ... L_{i-1}``.
* ``rpy = (roll, pitch, yaw)`` about fixed axes: ``R = Rz(yaw) Ry(pitch) Rx(roll)``.
* Quaternions are unit, ordered ``(w, x, y, z)``, returned with ``w >= 0``.
* Arrays are batch-first: a leading ``...`` or ``N`` axis, no Python loop over samples.
* Batch independence: a row's result never depends on the batch it is in (its
  size, its other rows, where the row falls). Every product here is a stack of
  per-row 4x4 (or 3x3) products or an elementwise expression.
* FK uses no BLAS: ``chain_program`` compiles the chain once per robot into
  element-wise ``+ - *`` on contiguous columns (and the same program on one vector's
  floats), in a fixed order, so its bits are the same on every BLAS kernel (FMA or
  not), thread count and batch size (tested). ``pose_error`` and ``transform_inverse``
  are element-wise in a fixed order too (``products``): nothing here calls BLAS.
* The FK kernel is the compiled chain walk: ``fk``, ``fk_frames``, ``chain_walk`` and
  ``chain_end`` (the solver's and sampling's partial chains) run the same operations,
  so they agree bit for bit. (The solver's lean FK error check,
  ``solver.fk_check.fk_errors``, is the one other evaluation: entry by entry with
  snapped constants, for speed.)
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import IkcheckError
from . import fk_kernel
from .chain_program import chain_program
from .products import matvec

__all__ = [
    "axis_angle_to_matrix",
    "chain_end",
    "chain_walk",
    "fk",
    "fk_frames",
    "make_transform",
    "matrix_to_axis_angle",
    "matrix_to_quat",
    "matrix_to_rpy",
    "nearest_rotation",
    "pose_error",
    "quat_to_matrix",
    "rot_x",
    "rot_z",
    "rigid_defects",
    "rotation_angle",
    "rotation_error",
    "rpy_to_matrix",
    "transform_inverse",
    "trans",
]


# ---------------------------------------------------------------- elementary transforms


def rot_x(angle: float) -> np.ndarray:
    """Homogeneous rotation about x by ``angle`` rad, shape (4, 4)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def rot_z(angle: float) -> np.ndarray:
    """Homogeneous rotation about z by ``angle`` rad, shape (4, 4)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def trans(x: float, y: float, z: float) -> np.ndarray:
    """Homogeneous translation by (x, y, z) m, shape (4, 4)."""
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def make_transform(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Rigid transform from rotation ``R`` (..., 3, 3) and translation ``p`` (..., 3) m.

    Returns shape (..., 4, 4).
    """
    R = np.asarray(R, dtype=float)
    p = np.asarray(p, dtype=float)
    shape = np.broadcast_shapes(R.shape[:-2], p.shape[:-1])
    T = np.zeros((*shape, 4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = p
    T[..., 3, 3] = 1.0
    return T


def transform_inverse(T: np.ndarray) -> np.ndarray:
    """Inverse of rigid transforms by eq. (6) of the notes: ``[R^T, -R^T t]``.

    ``T`` shape (..., 4, 4); returns the same shape.
    """
    T = np.asarray(T, dtype=float)
    Rt = np.swapaxes(T[..., :3, :3], -1, -2)
    return make_transform(Rt, -matvec(Rt, T[..., :3, 3]))


#: Rows per chunk of ``rigid_defects``: 16 contiguous 1-D arrays of this many doubles stay
#: in cache.
_RIGID_CHUNK = 8192


def rigid_defects(T: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """How far 4x4 matrices are from rigid transforms: the one check of every pose input.

    ``T`` shape (N, 4, 4), finite (callers check: NaN would compare as "fine").
    Returns ``(dev, last, det)``, each shape (N,): ``max |R R^T - I|`` over the
    entries of the rotation part R, ``max |last row - (0, 0, 0, 1)|``, and
    ``det R``. Computed entry by entry on contiguous 1-D arrays of cache-sized
    chunks: fast, and each row's values independent of the batch. Callers decide
    the tolerance and word the message (robot file, pose file, ``solve``).
    """
    N = T.shape[0]
    dev, last, det = np.empty(N), np.empty(N), np.empty(N)
    for start in range(0, N, _RIGID_CHUNK):  # cache-sized chunks, not a loop over poses
        rows = slice(start, start + _RIGID_CHUNK)
        e = np.ascontiguousarray(T[rows].reshape(-1, 16).T)
        r = [[e[4 * i + j] for j in range(3)] for i in range(3)]
        d = np.zeros(e.shape[1])
        for i in range(3):  # |R R^T - I|, entry by entry
            for j in range(i, 3):
                dot = r[i][0] * r[j][0] + r[i][1] * r[j][1] + r[i][2] * r[j][2]
                d = np.maximum(d, np.abs(dot - (i == j)))
        dev[rows] = d
        last[rows] = np.maximum(
            np.maximum(np.abs(e[12]), np.abs(e[13])), np.maximum(np.abs(e[14]), np.abs(e[15] - 1))
        )
        (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = r
        det[rows] = a0 * (b1 * c2 - b2 * c1) - a1 * (b0 * c2 - b2 * c0) + a2 * (b0 * c1 - b1 * c0)
    return dev, last, det


#: Newton steps of ``nearest_rotation``: each squares the distance to the polar factor, so
#: from the 1e-6 that pose inputs are allowed (``POSE_ORTHONORMAL_TOL``) two reach rounding
#: and the third settles it; a fixed count keeps every row's result its own.
POLAR_STEPS = 3


def nearest_rotation(R: np.ndarray) -> np.ndarray:
    """The rotation nearest to each nearly orthonormal 3x3 matrix (its polar factor).

    ``R`` shape (N, 3, 3), finite, each within ~1e-6 of a rotation (``rigid_defects``'
    ``dev``) with determinant > 0; returns a new (N, 3, 3) array. Newton's iteration for
    the polar factor, ``X <- (X + X^-T) / 2``, with ``X^-T`` as the rows' cross products
    over the determinant: element-wise arithmetic in one fixed order, so the bits do not
    depend on the BLAS kernel (an SVD's do); a rotation orthonormal to rounding moves by
    ~1e-15 at most. Orthonormal to ~5e-16, within ~1e-14 of the SVD's ``U V^T``
    (``tests/test_kinematics.py``).
    """
    X = np.array(R, dtype=float)
    for _ in range(POLAR_STEPS):
        (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = (
            (X[:, i, 0], X[:, i, 1], X[:, i, 2]) for i in range(3)
        )
        cof = (
            (b1 * c2 - b2 * c1, b2 * c0 - b0 * c2, b0 * c1 - b1 * c0),  # b x c
            (c1 * a2 - c2 * a1, c2 * a0 - c0 * a2, c0 * a1 - c1 * a0),  # c x a
            (a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0),  # a x b
        )
        det = a0 * cof[0][0] + a1 * cof[0][1] + a2 * cof[0][2]
        Y = np.empty_like(X)
        for i in range(3):
            for j in range(3):
                Y[:, i, j] = (X[:, i, j] + cof[i][j] / det) * 0.5
        X = Y
    return X


# ---------------------------------------------------------------- forward kinematics


def _as_batch(robot, q) -> tuple[np.ndarray, bool]:
    """``q`` (n,) or (N, n) -> ((N, n) float array, whether it was one vector)."""
    q = np.asarray(q, dtype=float)
    single = q.ndim == 1
    q2 = q.reshape(1, -1) if single else q
    if q2.ndim != 2 or q2.shape[1] != robot.n:
        raise IkcheckError(f"q must have shape ({robot.n},) or (N, {robot.n}), got {q.shape}")
    return q2, single


def _frames(program, q: np.ndarray) -> np.ndarray:
    """The frames of a ``ChainProgram``: ``q`` (N, k >= count) -> (N, F, 4, 4).

    A frame after a non-finite joint value is NaN in all 16 entries (the matrix
    products spread the NaN through ``x * 0``, which the program leaves out)."""
    out = np.empty((len(q), len(program.frames), 4, 4))
    if fk_kernel.ENABLED:  # the same program in C, the same bits
        done = fk_kernel.fill(program, q, out)
    else:
        q = q[:, : program.count]
        done = (_frames_floats if len(q) <= SMALL_FK else _frames_columns)(program, q, out)
    if not done:
        finite = np.isfinite(q)
        for f, i in enumerate(program.frames):
            out[~finite[:, :i].all(axis=1), f] = np.nan
    return out


def _frames_columns(program, q: np.ndarray, out: np.ndarray) -> bool:
    """``_frames`` on cache-sized chunks, each entry one contiguous column. Returns
    whether every joint value was finite."""
    F = len(program.frames)
    out[:, :, 3] = (0.0, 0.0, 0.0, 1.0)
    flat = out.reshape(len(q), 16 * F)
    entries = [16 * f + k for f in range(F) for k in range(12)]  # frame f's entry (i < 3, j)
    finite = True
    with np.errstate(invalid="ignore", over="ignore"):  # as one vector's floats: no warning
        for start in range(0, len(q), FK_CHUNK):  # cache-sized chunks, not a loop over poses
            qc = np.ascontiguousarray(q[start : start + FK_CHUNK].T)
            part = flat[start : start + qc.shape[1]]
            for k, value in zip(entries, program.columns(np.cos(qc), np.sin(qc), qc)):
                part[:, k] = value
            finite = finite and bool(np.isfinite(qc).all())
    return finite


def _frames_floats(program, q: np.ndarray, out: np.ndarray) -> bool:
    """``_frames`` for a few vectors: the program on each vector's floats (no array
    set-up; numpy's cos and sin, as in the chunks). Returns whether every joint value
    was finite."""
    last_row = (0.0, 0.0, 0.0, 1.0)
    entries: list[float] = []
    finite = True
    for c, s, qv in zip(np.cos(q).tolist(), np.sin(q).tolist(), q.tolist()):
        values = program.columns_floats(c, s, qv)
        for f in range(0, len(values), 12):
            entries += values[f : f + 12]
            entries += last_row
        finite = finite and all(map(math.isfinite, qv))
    out.reshape(-1)[:] = entries
    return finite


def chain_walk(robot, q, count: int | None = None, *, last_link: bool = True):
    """The frames along the canonical chain, one joint at a time.

    ``q`` shape (N, k), k >= ``count`` (default ``robot.n``) joint values (rad, m).
    Yields ``count + 1`` arrays of shape (N, 4, 4): ``F_0 = B``, then
    ``F_i = F_{i-1} J_i(q_i) L_i`` for i = 1..count. ``F_{i-1}`` is the frame in
    which joint i acts (its z axis is the joint's axis); ``F_n`` is the TCP pose.
    With ``last_link=False`` the last one stops after the joint: ``F_{count-1} J_count``.
    """
    program = chain_program(robot, count, last_link=last_link, every_frame=True)
    frames = _frames(program, np.asarray(q, dtype=float))
    for i in range(frames.shape[1]):
        yield frames[:, i]


def chain_end(robot, q, count: int | None = None) -> np.ndarray:
    """The last frame of ``chain_walk``: ``F_count`` (N, 4, 4)."""
    return _frames(chain_program(robot, count), np.asarray(q, dtype=float))[:, 0]


def fk(robot, q) -> np.ndarray:
    """TCP pose in the world frame.

    Parameters
    ----------
    robot : Robot
    q : array, shape (n,) or (N, n)
        Joint values: rad for revolute joints, m for prismatic ones.

    Returns
    -------
    T : array, shape (4, 4) or (N, 4, 4)

    Example: ``fk(load_robot("puma560"), np.zeros(6))`` is the zero pose.
    """
    q2, single = _as_batch(robot, q)
    T = chain_end(robot, q2)
    return T[0] if single else T


def fk_frames(robot, q) -> np.ndarray:
    """Frames in which each joint acts, and the TCP frame.

    ``q`` shape (N, n). Returns shape (N, n + 1, 4, 4): entry i < n is the frame
    ``B J_1 L_1 ... L_{i-1}`` whose z axis is joint i+1's axis (through its origin);
    entry n is the TCP pose.
    """
    q2, _ = _as_batch(robot, q)
    return _frames(chain_program(robot, every_frame=True), q2)


#: Joint vectors per chunk of the columns: the program's live columns (~20 arrays of
#: this many doubles) stay in cache.
FK_CHUNK = 4096
#: Up to this many joint vectors, the program runs on each vector's floats: cheaper than
#: the chunk's array set-up (``benchmarks/bench_fk.py --small``).
SMALL_FK = 16


# ---------------------------------------------------------------- rotations


def rpy_to_matrix(rpy) -> np.ndarray:
    """``R = Rz(yaw) Ry(pitch) Rx(roll)``; ``rpy`` (..., 3) rad -> (..., 3, 3)."""
    rpy = np.asarray(rpy, dtype=float)
    cr, cp, cy = np.cos(rpy[..., 0]), np.cos(rpy[..., 1]), np.cos(rpy[..., 2])
    sr, sp, sy = np.sin(rpy[..., 0]), np.sin(rpy[..., 1]), np.sin(rpy[..., 2])
    R = np.empty((*rpy.shape[:-1], 3, 3))
    R[..., 0, 0] = cy * cp
    R[..., 0, 1] = cy * sp * sr - sy * cr
    R[..., 0, 2] = cy * sp * cr + sy * sr
    R[..., 1, 0] = sy * cp
    R[..., 1, 1] = sy * sp * sr + cy * cr
    R[..., 1, 2] = sy * sp * cr - cy * sr
    R[..., 2, 0] = -sp
    R[..., 2, 1] = cp * sr
    R[..., 2, 2] = cp * cr
    return R


def matrix_to_rpy(R) -> np.ndarray:
    """Inverse of ``rpy_to_matrix``: (..., 3, 3) -> (..., 3) rad, pitch in [-pi/2, pi/2].

    Yaw comes from the first column; roll from ``Rz(yaw)^T R = Ry(pitch) Rx(roll)``,
    whose second row is ``(0, cos roll, -sin roll)``. Taking roll after yaw keeps the
    pair consistent near gimbal lock, where each alone is ill-conditioned (roll from
    ``R[2, 1:]`` alone would be off by ~1e-8 at cos(pitch) ~ 1e-8). At gimbal lock
    (pitch = +-pi/2) yaw is set to 0 and roll carries the rotation.
    """
    R = np.asarray(R, dtype=float)
    cp = np.hypot(R[..., 0, 0], R[..., 1, 0])
    pitch = np.arctan2(-R[..., 2, 0], cp)
    # Below 1e-12 of cos(pitch) the first column's direction is rounding noise.
    locked = cp < 1e-12
    yaw = np.where(locked, 0.0, np.arctan2(R[..., 1, 0], R[..., 0, 0]))
    cy, sy = np.cos(yaw), np.sin(yaw)
    roll = np.arctan2(
        sy * R[..., 0, 2] - cy * R[..., 1, 2],
        cy * R[..., 1, 1] - sy * R[..., 0, 1],
    )
    return np.stack([roll, pitch, yaw], axis=-1)


def quat_to_matrix(quat) -> np.ndarray:
    """Unit quaternion ``(w, x, y, z)`` (..., 4) -> rotation (..., 3, 3). Normalizes first."""
    qv = np.asarray(quat, dtype=float)
    qv = qv / np.linalg.norm(qv, axis=-1, keepdims=True)
    w, x, y, z = qv[..., 0], qv[..., 1], qv[..., 2], qv[..., 3]
    R = np.empty((*qv.shape[:-1], 3, 3))
    R[..., 0, 0] = 1 - 2 * (y * y + z * z)
    R[..., 0, 1] = 2 * (x * y - w * z)
    R[..., 0, 2] = 2 * (x * z + w * y)
    R[..., 1, 0] = 2 * (x * y + w * z)
    R[..., 1, 1] = 1 - 2 * (x * x + z * z)
    R[..., 1, 2] = 2 * (y * z - w * x)
    R[..., 2, 0] = 2 * (x * z - w * y)
    R[..., 2, 1] = 2 * (y * z + w * x)
    R[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return R


def matrix_to_quat(R) -> np.ndarray:
    """Rotation (..., 3, 3) -> unit quaternion ``(w, x, y, z)`` (..., 4) with ``w >= 0``.

    Shepperd's method: the component with the largest magnitude is computed from
    the diagonal, the others from off-diagonal sums, so it is accurate everywhere.
    """
    R = np.asarray(R, dtype=float)
    m00, m11, m22 = R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]
    cand = np.stack(
        [1 + m00 + m11 + m22, 1 + m00 - m11 - m22, 1 - m00 + m11 - m22, 1 - m00 - m11 + m22],
        axis=-1,
    )
    k = np.argmax(cand, axis=-1)
    r = np.sqrt(np.maximum(np.take_along_axis(cand, k[..., None], -1)[..., 0], 0.0))
    d21, d02, d10 = (
        R[..., 2, 1] - R[..., 1, 2],
        R[..., 0, 2] - R[..., 2, 0],
        R[..., 1, 0] - R[..., 0, 1],
    )
    s01, s02, s12 = (
        R[..., 0, 1] + R[..., 1, 0],
        R[..., 0, 2] + R[..., 2, 0],
        R[..., 1, 2] + R[..., 2, 1],
    )
    rows = [
        np.stack([r * r, d21, d02, d10], -1),
        np.stack([d21, r * r, s01, s02], -1),
        np.stack([d02, s01, r * r, s12], -1),
        np.stack([d10, s02, s12, r * r], -1),
    ]
    qs = np.choose(k[..., None], rows) / (2 * r[..., None])
    qs = qs / np.linalg.norm(qs, axis=-1, keepdims=True)
    return np.where(qs[..., :1] < 0, -qs, qs)


def _vee_antisym(R: np.ndarray) -> np.ndarray:
    """``vee((R - R^T) / 2)``, which is ``sin(angle) * axis``; (..., 3, 3) -> (..., 3)."""
    return 0.5 * np.stack(
        [R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]],
        axis=-1,
    )


def rotation_angle(R) -> np.ndarray:
    """Angle in [0, pi] of the axis-angle form of rotations ``R`` (..., 3, 3).

    ``atan2(sin, cos)`` with ``sin`` from the antisymmetric part and ``cos`` from
    the trace: unlike ``arccos`` of the trace alone this keeps full absolute
    accuracy (~1e-16 rad) near 0 and near pi.
    """
    R = np.asarray(R, dtype=float)
    s = np.linalg.norm(_vee_antisym(R), axis=-1)
    c = 0.5 * (R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2] - 1.0)
    return np.arctan2(s, c)


def axis_angle_to_matrix(axis, angle) -> np.ndarray:
    """Rodrigues: ``axis`` (..., 3) (normalized here), ``angle`` (...) rad -> (..., 3, 3)."""
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis, axis=-1, keepdims=True)
    angle = np.asarray(angle, dtype=float)
    x, y, z = axis[..., 0], axis[..., 1], axis[..., 2]
    c, s = np.cos(angle), np.sin(angle)
    v = 1 - c
    R = np.empty((*np.broadcast_shapes(axis.shape[:-1], angle.shape), 3, 3))
    R[..., 0, 0] = c + x * x * v
    R[..., 0, 1] = x * y * v - z * s
    R[..., 0, 2] = x * z * v + y * s
    R[..., 1, 0] = y * x * v + z * s
    R[..., 1, 1] = c + y * y * v
    R[..., 1, 2] = y * z * v - x * s
    R[..., 2, 0] = z * x * v - y * s
    R[..., 2, 1] = z * y * v + x * s
    R[..., 2, 2] = c + z * z * v
    return R


def matrix_to_axis_angle(R) -> tuple[np.ndarray, np.ndarray]:
    """Rotation (..., 3, 3) -> (unit axis (..., 3), angle (...) in [0, pi]).

    Away from pi the axis comes from the antisymmetric part; within 1e-3 rad of
    pi (where that part vanishes) from the symmetric part ``(1 - cos) n n^T``,
    its sign fixed by the antisymmetric part. At angle 0 the axis is (1, 0, 0).
    """
    R = np.asarray(R, dtype=float)
    angle = rotation_angle(R)
    v = _vee_antisym(R)
    nv = np.linalg.norm(v, axis=-1, keepdims=True)
    axis_small = np.divide(v, nv, out=np.tile([1.0, 0.0, 0.0], (*v.shape[:-1], 1)), where=nv > 0)
    c = np.cos(angle)[..., None, None]
    B = 0.5 * (R + np.swapaxes(R, -1, -2)) - c * np.eye(3)
    diag = np.diagonal(B, axis1=-2, axis2=-1)
    k = np.argmax(diag, axis=-1)
    col = np.take_along_axis(B, k[..., None, None], axis=-1)[..., 0]
    axis_pi = col / np.maximum(np.linalg.norm(col, axis=-1, keepdims=True), 1e-300)
    sign = np.where(np.sum(axis_pi * v, axis=-1, keepdims=True) < 0, -1.0, 1.0)
    near_pi = (angle > np.pi - 1e-3)[..., None]
    return np.where(near_pi, sign * axis_pi, axis_small), angle


# ---------------------------------------------------------------- pose error


def pose_error(T_ref, T_test) -> tuple[np.ndarray, np.ndarray]:
    """The pose error of the notes, broadcasting over leading axes.

    ``T_ref``, ``T_test`` shape (..., 4, 4). Returns ``(translation, rotation)``:
    the Euclidean distance of the origins (m) and the angle (rad, [0, pi]) of the
    axis-angle form of ``R_ref R_test^T``.
    """
    T_ref = np.asarray(T_ref, dtype=float)
    T_test = np.asarray(T_test, dtype=float)
    d = T_ref[..., :3, 3] - T_test[..., :3, 3]
    dt = np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2])
    return dt, rotation_error(T_ref[..., :3, :3], T_test[..., :3, :3])


def rotation_error(A, B) -> np.ndarray:
    """Angle (rad, [0, pi]) of ``A B^T`` for rotations ``A``, ``B`` (..., 3, 3), no BLAS.

    ``atan2(sin, cos)``, as ``rotation_angle``, with both parts taken from A and B
    directly, element-wise in a fixed order, so the bits do not depend on the BLAS
    kernel. ``cos = (tr(A B^T) - 1) / 2`` with ``tr(A B^T) = sum_ik A_ik B_ik``, and
    ``sin * axis = vee(A B^T - B A^T) / 2``. Below 90 degrees that skew part is taken
    as ``vee(A E^T - E A^T) / 2`` with ``E = B - A`` (the same number: the ``A A^T``
    terms cancel exactly). Near angle 0 the entries of ``A B^T`` are 1 or nearly 0
    and their skew part would lose its leading digits; ``E`` is instead the small
    difference of two close numbers (exact where they are within a factor 2), so the
    angle keeps its relative accuracy (a few ulp) however small it is. From 90 degrees
    on (near pi included) ``A B^T``'s own skew part is the more accurate: about 1 ulp
    of the angle (``benchmarks/rotation_error_accuracy.py``; docs/verify.md).
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    a = [[A[..., i, k] for k in range(3)] for i in range(3)]
    b = [[B[..., i, k] for k in range(3)] for i in range(3)]
    tr = [_sum_of_terms(a[i][k] * b[i][k] for k in range(3)) for i in range(3)]
    c = 0.5 * (tr[0] + tr[1] + tr[2] - 1.0)
    near = c >= 0.0
    x = [[np.where(near, b[i][k] - a[i][k], b[i][k]) for k in range(3)] for i in range(3)]

    def skew(i, j):  # (A X^T - X A^T)_ij = sum_k a_ik x_jk - x_ik a_jk, X = E or B
        return _sum_of_terms(a[i][k] * x[j][k] - x[i][k] * a[j][k] for k in range(3))

    vx, vy, vz = skew(2, 1), skew(0, 2), skew(1, 0)
    return np.arctan2(0.5 * np.sqrt(vx * vx + vy * vy + vz * vz), c)


def _sum_of_terms(terms) -> np.ndarray:
    """``(0 + t_0) + t_1 + ...`` of already computed terms, left to right."""
    terms = iter(terms)
    acc = next(terms) + 0.0
    for t in terms:
        acc = acc + t
    return acc
