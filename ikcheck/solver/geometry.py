"""Is the robot a 6-DOF arm with a spherical wrist, and where is its wrist centre W?

Geometric test on the canonical chain ``T = B J1 L1 ... J6 L6`` (see kinematics),
valid for any joint values and for both ``dh`` and ``mdh`` files: joint 4 and 5
axes are both fixed in link 4, joint 5 and 6 axes both in link 5, so the three
axes meet in one point for every q exactly when axes 4/5 intersect, axes 5/6
intersect, and the two intersection points coincide (both lie on axis 5, which
joint 5's motion leaves fixed).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..model.angles import wrap_angle
from ..model.kinematics import transform_inverse
from ..model.products import dot, matvec, norm

#: Lines closer than this (relative to the robot's size, >= 1 m) intersect. Real
#: wrists meet exactly (zero in the D-H table); 1e-9 only absorbs rounding of
#: degree-to-radian conversions, far below any physical offset.
INTERSECT_TOL = 1e-9
#: Axes whose directions differ by less than this angle (rad) are parallel: such a
#: "wrist" cannot orient the tool.
PARALLEL_TOL = 1e-9

SUPPORTED = (
    "supported: 6 joints whose last three are revolute with axes meeting in one point "
    "(a spherical wrist); the first three may be revolute or prismatic"
)


@dataclass(frozen=True)
class SphericalWrist:
    """Outcome of the check. Points are homogeneous-free (3,) vectors, metres.

    ``w_arm``: W in the frame after ``J3`` (before ``L3``): the constant point the
    arm's first three joints must carry to W. ``w_tcp``: W in the TCP frame,
    so ``W_world = T @ [w_tcp, 1]`` (cookbook step 3).
    """

    ok: bool
    reason: str = ""  # short, e.g. "axes 4 and 5 do not meet (0.1 m apart)"
    w_arm: np.ndarray | None = None
    w_tcp: np.ndarray | None = None

    @property
    def message(self) -> str:
        """Why the robot is refused and what is supported, for error messages."""
        return f"{self.reason}; {SUPPORTED}"


def _axis_meets_z(L: np.ndarray, scale: float) -> tuple[float | None, str]:
    """The z-coordinate where the line (origin L[:3,3], direction L[:3,2]) meets the z axis."""
    p, d = L[:3, 3], L[:3, 2]
    cross = np.cross([0.0, 0.0, 1.0], d)
    sin = float(norm(cross))
    if sin < PARALLEL_TOL:
        return None, "parallel"
    if abs(dot(p, cross)) / sin > INTERSECT_TOL * scale:
        return None, f"{abs(dot(p, cross)) / sin:.3g} m apart"
    # p + t d = (0, 0, z): solve the x, y components in least squares.
    t = -dot(p[:2], d[:2]) / dot(d[:2], d[:2])
    return float(p[2] + t * d[2]), ""


def spherical_wrist(robot) -> SphericalWrist:
    """Check applicability of the decoupled solver and locate W (see module docstring)."""
    if robot.n != 6:
        return SphericalWrist(False, f"{robot.n} joints, not 6")
    bad = [i + 4 for i in range(3) if not robot.joints[3 + i].revolute]
    if bad:
        return SphericalWrist(False, f"joint {bad[0]} is prismatic")
    _, L, _ = robot.chain
    scale = robot.size
    z45, why = _axis_meets_z(L[3], scale)
    if z45 is None:
        return SphericalWrist(False, f"axes 4 and 5 do not meet ({why})")
    z56, why = _axis_meets_z(L[4], scale)
    if z56 is None:
        return SphericalWrist(False, f"axes 5 and 6 do not meet ({why})")
    # The 4/5 intersection expressed in the frame after J5 (J5 fixes its own axis).
    p45 = matvec(transform_inverse(L[3]), np.array([0.0, 0.0, z45, 1.0]))
    gap = norm(p45[:3] - [0.0, 0.0, z56])
    if gap > INTERSECT_TOL * scale:
        return SphericalWrist(
            False, f"axes 4, 5, 6 meet pairwise but not in one point ({gap:.3g} m apart)"
        )
    w5 = np.array([0.0, 0.0, z56, 1.0])
    w_tcp = matvec(transform_inverse(L[5]), w5)[:3]
    w_arm = matvec(L[2], np.array([0.0, 0.0, z45, 1.0]))[:3]  # W on axis 4 (z of frame after L3)
    return SphericalWrist(True, "", w_arm=w_arm, w_tcp=w_tcp)


# ---------------------------------------------------------------- classes of 6R arms


class IkClass(enum.Enum):
    """Which reference IK applies to a robot (``robot_geometry(robot).kind``).

    The value is the name shown to users (``solve --json`` ``"method"``, the rich header).
    """

    SPHERICAL_WRIST = "spherical wrist"
    PARALLEL = "three parallel axes"
    GENERAL = "general 6R"
    UNSUPPORTED = "unsupported"


@dataclass(frozen=True)
class ParallelAxes:
    """Constants of an arm whose axes 2, 3, 4 are parallel and axes 5, 6 meet (UR family).

    Frames: ``S`` is the frame where joint 2 acts (after ``L1``, axis 2 = its z).
    All vectors (3,) in metres or unit vectors.

    ``p_tcp``: P, the point where axes 5 and 6 meet, in the TCP frame.
    ``p_4``: P in the frame after J4 (fixed there: P lies on axis 5).
    ``h``: the z coordinate of P in frame S (constant: joints 2-4 turn about z).
    ``s2``, ``s3``: +1 or -1, whether ``L2`` and ``L3`` keep z or turn it over.
    ``u1``: axis 2's direction in the frame after J1 (``R(L1) e3``).
    """

    p_tcp: np.ndarray
    p_4: np.ndarray
    h: float
    s2: float
    s3: float
    u1: np.ndarray


@dataclass(frozen=True)
class RobotGeometry:
    """Everything derived once from a robot's chain (``robot_geometry``), SI units.

    Attributes
    ----------
    kind : IkClass
    reason : str
        Why the robot is not of a more special class ("" for a spherical wrist).
    wrist : SphericalWrist
        The spherical-wrist check (``wrist.ok`` for ``SPHERICAL_WRIST``).
    parallel : ParallelAxes or None
        The constants of the three-parallel-axes closed form (``PARALLEL`` only).
    centre_joint : int
        The centre point (W for a spherical wrist, P for the UR family) is fixed in
        the frame after joint ``centre_joint`` (3 or 4; 0 when there is none).
    centre_local : (3,) array or None
        The centre point in that frame (m).
    centre_tcp : (3,) array or None
        The centre point in the TCP frame (m): ``centre_world = T [centre_tcp, 1]``.
    size : float
        A length scale (m, >= 1): the largest translation of the canonical chain.
    reach : float
        An upper bound (m) on the centre point's distance from the base origin over
        all joint values, limits ignored (inf: a prismatic arm joint, or no centre).
    singular_q5 : (k,) array
        The q5 values (rad, (-pi, pi]) at which axes 4 and 6 align (k <= 2). For the UR
        family this is axis 6 parallel to axes 2-4.
    wrist_free : tuple of int
        The joints (0-based) a wrist-singular family leaves free.
    """

    kind: IkClass
    reason: str
    wrist: SphericalWrist
    parallel: ParallelAxes | None
    centre_joint: int
    centre_local: np.ndarray | None
    centre_tcp: np.ndarray | None
    size: float
    reach: float
    singular_q5: np.ndarray
    wrist_free: tuple[int, ...]

    @property
    def message(self) -> str:
        """Why no reference IK applies, for error messages."""
        return f"{self.reason}; supported: {SUPPORTED_CLASSES}"


SUPPORTED_CLASSES = (
    "6 joints with a spherical wrist (axes 4, 5, 6 meeting in one point; joints 1-3 "
    "revolute or prismatic), or 6 revolute joints (axes 2, 3, 4 parallel with axes 5 and 6 "
    "meeting: the UR family; or a general 6R)"
)
#: Two cosines within this of +-1 mean axes 4 and 6 can align exactly: real wrists
#: have twists of exactly +-90 deg, so only degree-to-radian rounding (~1e-16) is absorbed.
ALIGN_TOL = 1e-12


@lru_cache(maxsize=32)
def robot_geometry(robot) -> RobotGeometry:
    """The derived facts of ``robot``, computed once per robot (a Robot is immutable and
    hashed by value, so equal robots share them)."""
    return _derive(robot)


def wrist_extremes(robot) -> list[tuple[float, bool]]:
    """The q5 values (rad, in (-pi, pi]) where the angle between axes 4 and 6 is extreme,
    each with whether the axes are aligned there (a singularity) or not (a fold).

    In the frame after J4, axis 4 is z and axis 6 is ``R(L4) Rz(q5) R(L5) e3``,
    so with ``v = R(L4)^T e3`` and ``u = R(L5) e3`` the cosine between them is
    ``v . Rz(q5) u = A cos(q5 - phi) + v_z u_z``: extreme at ``phi`` and
    ``phi + pi``. An extreme that reaches +-1 aligns the axes (a family of wrist
    solutions); one that does not is a fold: the two q5 roots of a pose merge there,
    and orientations beyond it are out of the wrist's reach. None when q5 does not
    change the angle (A = 0).
    """
    if robot.n != 6:
        return []
    _, L, _ = robot.chain
    v = L[3, 2, :3]
    u = L[4, :3, 2]
    P = v[0] * u[0] + v[1] * u[1]
    Qs = v[1] * u[0] - v[0] * u[1]
    A, phi, C = np.hypot(P, Qs), np.arctan2(Qs, P), v[2] * u[2]
    if A < ALIGN_TOL:
        return []
    out = [
        (float(wrap_angle(phi + shift)), abs(abs(extreme) - 1.0) < ALIGN_TOL)
        for shift, extreme in ((0.0, C + A), (np.pi, C - A))
    ]
    return out


def _singular_q5(robot) -> np.ndarray:
    """The q5 values (rad, in (-pi, pi]) at which axes 4 and 6 are aligned
    (``wrist_extremes``): shape (k,), k in {0, 1, 2} (empty for a wrist that never aligns)."""
    return np.array([q5 for q5, aligned in wrist_extremes(robot) if aligned], dtype=float)


def _keeps_z(R: np.ndarray) -> float:
    """+1 / -1 when the rotation R (3, 3) maps z to +z / -z (to PARALLEL_TOL), else 0."""
    if abs(abs(R[2, 2]) - 1.0) > PARALLEL_TOL**2 / 2:  # 1 - cos(angle) ~ angle^2 / 2
        return 0.0
    return float(np.sign(R[2, 2]))


def parallel_axes(robot) -> tuple[ParallelAxes | None, str]:
    """The UR-family constants (``ParallelAxes``), or None and why the robot is not one.

    Needs 6 revolute joints, axes 2, 3, 4 parallel (``L2``, ``L3`` keep z up to sign),
    axes 5 and 6 meeting in a point P, axis 2 not parallel to axis 1 and axis 5 not
    parallel to axis 4, and non-zero links between axes 2-3 and 3-4 in their plane (a
    real planar 2R).
    """
    if robot.n != 6:
        return None, f"{robot.n} joints, not 6"
    if not all(j.revolute for j in robot.joints):
        return None, "a prismatic joint"
    _, L, _ = robot.chain
    s2, s3 = _keeps_z(L[1][:3, :3]), _keeps_z(L[2][:3, :3])
    if not (s2 and s3):
        return None, "axes 2, 3, 4 are not parallel"
    scale = robot.size
    if _keeps_z(L[0][:3, :3]) or _keeps_z(L[3][:3, :3]):
        return None, "axis 2 parallel to axis 1 or axis 5 parallel to axis 4"
    if min(np.hypot(*L[1][:2, 3]), np.hypot(*L[2][:2, 3])) < INTERSECT_TOL * scale:
        return None, "axes 2, 3, 4 parallel but two of them coincide"
    z56, why = _axis_meets_z(L[4], scale)
    if z56 is None:
        return None, f"axes 2, 3, 4 parallel but axes 5 and 6 do not meet ({why})"
    x0 = np.array([0.0, 0.0, z56, 1.0])  # on axis 5, frame after J5 (Rz(q5) keeps it)
    p6 = matvec(transform_inverse(L[4]), x0)  # on axis 6, frame where J6 acts (Rz(q6) keeps it)
    p_tcp = matvec(transform_inverse(L[5]), p6)[:3]
    p_4 = matvec(L[3], x0)[:3]
    h = float(L[1][2, 3] + s2 * (L[2][2, 3] + s3 * p_4[2]))
    return ParallelAxes(p_tcp=p_tcp, p_4=p_4, h=h, s2=s2, s3=s3, u1=L[0][:3, 2].copy()), ""


def _derive(robot) -> RobotGeometry:
    size = robot.size
    wrist = spherical_wrist(robot)
    q5s = _singular_q5(robot)
    _, L, prismatic = robot.chain
    common = {"wrist": wrist, "size": size, "singular_q5": q5s}
    if wrist.ok:
        reach = (
            np.inf
            if prismatic[:3].any()
            else float(norm(L[0, :3, 3]) + norm(L[1, :3, 3]) + norm(wrist.w_arm))
        )
        return RobotGeometry(
            kind=IkClass.SPHERICAL_WRIST,
            reason="",
            parallel=None,
            centre_joint=3,
            centre_local=wrist.w_arm,
            centre_tcp=wrist.w_tcp,
            reach=reach,
            wrist_free=(3, 5),
            **common,
        )
    par, why = parallel_axes(robot)
    if par is not None:
        # |P - o1| <= |t(L1)| + |t(L2)| + |t(L3)| + |P in the frame after J4|.
        reach = float(sum(norm(L[i, :3, 3]) for i in range(3)) + norm(par.p_4))
        return RobotGeometry(
            kind=IkClass.PARALLEL,
            reason=f"no spherical wrist ({wrist.reason})",
            parallel=par,
            centre_joint=4,
            centre_local=par.p_4,
            centre_tcp=par.p_tcp,
            reach=reach,
            wrist_free=(1, 2, 3, 5),
            **common,
        )
    general = robot.n == 6 and not prismatic.any()
    # Not 6 joints is the one reason (a 7-joint arm may well have a spherical wrist).
    reason = why if robot.n != 6 else f"no spherical wrist ({wrist.reason}), no three parallel axes ({why})"
    return RobotGeometry(
        kind=IkClass.GENERAL if general else IkClass.UNSUPPORTED,
        reason=reason,
        parallel=None,
        centre_joint=0,
        centre_local=None,
        centre_tcp=None,
        reach=np.inf,
        wrist_free=(),
        **common,
    )


def unsupported_reason(robot) -> str:
    """ "" when ``solve`` has a reference IK for ``robot``, else why not (one line)."""
    geo = robot_geometry(robot)
    if geo.kind is IkClass.UNSUPPORTED:
        return geo.message
    if geo.kind is IkClass.GENERAL:
        try:
            from . import general  # noqa: F401  (the general 6R solver, when installed)
        except ImportError:
            return "general 6R solver not available"
    return ""
