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
  per-row 4x4 (or 3x3) products or an elementwise expression. The one gemm over N
  rows, ``times_constant`` ((4N, 4) x (4, 4): inner dimension 4, so every entry is one
  4-term dot product), gives each row the bits of its own 4x4 product on every
  OpenBLAS kernel (tested); a longer inner dimension or a gemm with the batch on the
  inner side would round a row differently depending on where it falls in the
  kernel's blocking, ~1e-16, enough to move a root across a threshold downstream.
  The bits of a 4x4 product do depend on the kernel (FMA or not), as every BLAS
  product's do.
* ``chain_walk`` is the one FK kernel: ``fk``, ``fk_frames`` and the solver's and
  sampling's partial chains all walk the chain through it, so they agree bit
  for bit. (The solver's lean FK error check, ``solver.reference.fk_errors``,
  is the one other evaluation: entry by entry with snapped constants, for speed.)
"""

from __future__ import annotations

import numpy as np

from ..errors import IkcheckError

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
    "pose_error",
    "quat_to_matrix",
    "rot_x",
    "rot_z",
    "rigid_defects",
    "rotation_angle",
    "rpy_to_matrix",
    "transform_inverse",
    "times_constant",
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
    return make_transform(Rt, -np.einsum("...ij,...j->...i", Rt, T[..., :3, 3]))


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


# ---------------------------------------------------------------- forward kinematics


def _apply_joint(M: np.ndarray, q: np.ndarray, prismatic: bool) -> np.ndarray:
    """``M @ J(q)`` for a batch: ``M`` (N, 4, 4), ``q`` (N,). Returns a new array."""
    out = np.empty((len(q), 4, 4))
    if prismatic:  # M @ Tz(q): the origin moves along the frame's z column
        out[:, :, :3] = M[:, :, :3]
        np.multiply(M[:, :, 2], q[:, None], out=out[:, :, 3])
        out[:, :, 3] += M[:, :, 3]
    else:  # M @ Rz(q): columns x and y turn (in place: the same roundings, no temporaries)
        c, s = np.cos(q)[:, None], np.sin(q)[:, None]
        out[:, :, 2:] = M[:, :, 2:]
        x, y = out[:, :, 0], out[:, :, 1]
        np.multiply(c, M[:, :, 0], out=x)
        x += s * M[:, :, 1]
        np.multiply(c, M[:, :, 1], out=y)
        y -= s * M[:, :, 0]
    return out


def times_constant(M: np.ndarray, C: np.ndarray) -> np.ndarray:
    """``M @ C`` for a stack ``M`` (N, 4, 4) and a constant ``C`` (4, 4), as one
    (4N, 4) x (4, 4) product instead of N small ones (~10x faster). Every entry is one
    dot product of 4 terms, computed as the stacked product computes it: the bits are
    the same row by row, whatever N and the row's place (``tests/test_kinematics.py``
    checks it on every OpenBLAS kernel it can select)."""
    M = np.ascontiguousarray(M)
    out = np.empty_like(M)
    flat, dest = M.reshape(-1, 4), out.reshape(-1, 4)
    for start in range(0, len(flat), _GEMM_ROWS):  # chunks, not a loop over poses
        rows = slice(start, start + _GEMM_ROWS)
        np.matmul(flat[rows], C, out=dest[rows])
    return out


#: Rows per gemm of ``times_constant``: small enough to stay in cache and below
#: OpenBLAS's threading threshold (a multi-threaded gemm this thin only adds overhead).
_GEMM_ROWS = 4 * 4096


def _as_batch(robot, q) -> tuple[np.ndarray, bool]:
    """``q`` (n,) or (N, n) -> ((N, n) float array, whether it was one vector)."""
    q = np.asarray(q, dtype=float)
    single = q.ndim == 1
    q2 = q.reshape(1, -1) if single else q
    if q2.ndim != 2 or q2.shape[1] != robot.n:
        raise IkcheckError(f"q must have shape ({robot.n},) or (N, {robot.n}), got {q.shape}")
    return q2, single


def chain_walk(robot, q, count: int | None = None, *, last_link: bool = True):
    """The FK kernel: the frames along the canonical chain, one joint at a time.

    ``q`` shape (N, k), k >= ``count`` (default ``robot.n``) joint values (rad, m).
    Yields ``count + 1`` arrays of shape (N, 4, 4): ``F_0 = B``, then
    ``F_i = F_{i-1} J_i(q_i) L_i`` for i = 1..count. ``F_{i-1}`` is the frame in
    which joint i acts (its z axis is the joint's axis); ``F_n`` is the TCP pose.
    With ``last_link=False`` the last one stops after the joint: ``F_{count-1} J_count``.
    """
    B, links, prismatic = robot.chain
    count = robot.n if count is None else count
    M = np.broadcast_to(B, (q.shape[0], 4, 4))
    yield M
    for i in range(count):
        M = _apply_joint(M, q[:, i], bool(prismatic[i]))
        if last_link or i + 1 < count:
            M = times_constant(M, links[i])
        yield M


def chain_end(robot, q, count: int | None = None) -> np.ndarray:
    """The last frame of ``chain_walk``: ``F_count`` (N, 4, 4)."""
    for M in chain_walk(robot, q, count):  # noqa: B007 - only the last one is kept
        pass
    return M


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
    M = np.empty((len(q2), 4, 4))
    for start in range(0, len(q2), FK_CHUNK):  # cache-sized chunks, not a loop over poses
        rows = slice(start, start + FK_CHUNK)
        M[rows] = chain_end(robot, q2[rows])
    return M[0] if single else M


def fk_frames(robot, q) -> np.ndarray:
    """Frames in which each joint acts, and the TCP frame.

    ``q`` shape (N, n). Returns shape (N, n + 1, 4, 4): entry i < n is the frame
    ``B J_1 L_1 ... L_{i-1}`` whose z axis is joint i+1's axis (through its origin);
    entry n is the TCP pose.
    """
    q2, _ = _as_batch(robot, q)
    out = np.empty((q2.shape[0], robot.n + 1, 4, 4))
    for start in range(0, len(q2), FK_CHUNK):  # cache-sized chunks, not a loop over poses
        rows = slice(start, start + FK_CHUNK)
        for i, M in enumerate(chain_walk(robot, q2[rows])):
            out[rows, i] = M
    return out


#: Joint vectors per pass of ``fk`` / ``fk_frames``: the (N, 4, 4) frames of a chunk
#: stay in cache while the chain is walked.
FK_CHUNK = 2048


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
    dt = np.linalg.norm(T_ref[..., :3, 3] - T_test[..., :3, 3], axis=-1)
    dR = T_ref[..., :3, :3] @ np.swapaxes(T_test[..., :3, :3], -1, -2)
    return dt, rotation_angle(dR)
