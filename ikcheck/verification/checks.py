"""``verify``: the course notes' test methodology applied to someone else's IK (docs/verify.md).

The three checks, all batched over cases (N poses) and returned solutions (M):

1. **Joints -> pose -> joints.** Each sampled joint vector (``sampling``) goes
   through the reference FK; the tested IK must return it among its solutions,
   revolute joints compared modulo 2 pi (``joint_diff``). A case within
   ``SINGULAR_FAMILY_TOL`` of a singularity is judged by family: at the wrist
   singularity (``|q5 - q5_singular| <= 1e-7``) any solution with the same q1..q3,
   q5 near the singular value and any q4/q6 that reaches the pose counts; at the
   shoulder singularity (W within 1e-7 m of axis 1), any with the same q2, q3
   that reaches the pose; at the workspace boundary (q3 within 1e-7 of the
   stretched/folded arm, where the elbow branches are a double root), any within
   ``sqrt`` of the joint tolerance that reaches the pose (a spherical wrist's joints
   also within the arm's turn they make up for: ``_widen_wrist_at_the_fold``). Near
   (within 1e-2 of) the wrist singularity q4 and q6 are matched within what the pose
   tolerance allows along the family (``WRIST_NEAR_BAND``), again only if the pose is
   reached.
2. **Pose -> joints -> pose.** Every returned solution goes through the reference
   FK and must reach its pose within the tolerances (else a wrong solution);
   the poses that no joint vector reaches must get no solution.
3. **Completeness.** Every configuration of the reference solver with an in-limit
   representative (modulo 2 pi) must be among the tested solutions (same
   matching, same families); out-of-limit tested solutions are neither wrong
   nor missing. A joint vector returned twice (every joint within
   ``DUPLICATE_TOL``, no wrapping) is a duplicate, except where the reference
   has one configuration for both rows: at a double root (a configuration within
   ``DOUBLE_ROOT_BAND`` of the boundary, where the two branches are closer than
   ``DUPLICATE_TOL``) or in a singular family, each vector may come twice per
   such family (``_allowed_copies``).

**No verdict from rounding** (``Notes``). A joint vector within
``SINGULAR_FAMILY_TOL`` of the workspace boundary (``_boundary_offset``: the arm
stretched or folded, or W on the shoulder cylinder) has a pose whose distance to
the boundary is a few ulps: rounding alone decides whether it is inside. There,
no solution, or the double root once or twice, are all right: what the tested IK
did is a *note* (``NOTE_*``), not a failure, unless ``strict``. Likewise a pose
the reference finds unreachable whose every returned row reaches it within the
tolerances lies within the tolerances of the workspace: a note. Everything else
(rows off the pose, a pose measurably inside that gets nothing, real duplicates,
missing branches) fails as before.

A call that crashes, times out or returns an invalid output counts once, under
its counter, and in no other check. A case fails when any check fails on it; the
run passes when every failure counter is 0.

**One solution** (``solutions="one"``, for numerical and controller-style IKs that
return one configuration). Every pose with an in-limit joint vector must get at least
one row that reaches it (else ``unsolved``), every row must reach its pose, and
unreachable poses must get none. Missing configurations, the original's absence and
duplicates are information (``Checks.absent``, ``original_absent``, ``duplicates``),
not failures. The original is required only with a start near it (``near_radius`` R >
0), and only where that is unambiguous: no other reference configuration within 2 R of
it (per joint), so the start is nearer to the original than to any other. At a case
that rounding decides (the boundary notes), no solution is right here too. ``chosen``
names the reference configuration the first reaching row matches.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, fields, is_dataclass, replace
from types import SimpleNamespace

import numpy as np

from ..model import products
from ..model.angles import TWO_PI, lowest_turn, wrap_angle
from ..model.kinematics import fk, fk_frames, pose_error
from ..solver.geometry import IkClass, robot_geometry
from ..solver.limits import LIMIT_TOL
from ..tolerances import DUPLICATE_TOL, SINGULAR_FAMILY_TOL
from .sampling import (
    Cases,
    _arm,
    _central_steps,
    arm_columns,
    arm_singular_measure,
    wrist_fold_offset,
)

__all__ = [
    "CHECKS",
    "COUNTERS",
    "ONE_COUNTERS",
    "SOLVED_CHECK",
    "Checks",
    "NOTE_HINTS",
    "joint_diff",
    "joint_tolerance",
    "run_checks",
]

COUNTERS = (
    "wrong_solutions",
    "missing_configurations",
    "original_missing",
    "duplicates",
    "unreachable_with_solutions",
    "crashes",
    "timeouts",
    "invalid_outputs",
)
#: The failure counters with ``solutions="one"``: a reachable pose without a reaching row.
ONE_COUNTERS = (*COUNTERS, "unsolved")
#: The row of the ``checks`` table with ``solutions="one"``: poses that got a reaching row.
SOLVED_CHECK = "1. pose solved"
#: Names of the rows of the ``checks`` table, in order (grade's score reads them by name).
CHECKS = (
    "calls answered",
    "1. original found",
    "2. solutions reach pose",
    "2. unreachable: none",
    "3. all in-limit configs",
    "3. no duplicates",
)
_STATUS_COUNTER = {"crash": "crashes", "timeout": "timeouts", "invalid": "invalid_outputs"}
#: Work arrays of the pairwise comparisons are kept below this many floats (memory bound
#: when an implementation returns very many solutions per pose).
CHUNK_FLOATS = 4_000_000
#: Cases with at most this many solutions are compared in one padded batch; a case with
#: more (only a broken or hostile IK: a 6-DOF arm has at most 16 configurations, a few
#: more with extra turns) is compared on its own, so one such answer cannot blow up the
#: batch's memory (the worker accepts up to 4096 solutions a call).
PAD_SOLUTIONS = 64
#: A configuration (or sampled vector) whose only in-limit value is within this (rad or m)
#: of a limit is inside or outside by rounding alone: a tested IK that returns only in-limit
#: solutions may leave it out. The reference's own in-limit slack (``LIMIT_TOL``).
AT_LIMIT_TOL = LIMIT_TOL
#: The joint matching tolerance never goes below this (rad or m), however tight the pose
#: tolerances: matching only tells configurations apart (the pose check enforces the pose
#: tolerances), and at the sampled cases 1e-6 from a singularity a pose exact to rounding
#: fixes the joints only to ~1e-7 (4e-7 seen near the boundary of general6r), while the
#: distinct branches there are 2e-6 apart. The default pose tolerances give exactly this.
JOINT_TOL_FLOOR = 1e-6
#: Cases with q5 within this (rad) of a singular value, but not in the family band, have
#: q4 and q6 ill-conditioned along the family: q4 + e with q6 -+ e turns the TCP by only
#: ~e |sin(q5 - q5s)|. There q4, q6 are matched within ``jtol / |sin(q5 - q5s)|`` (what a
#: pose within the tolerances allows), capped at WRIST_FLIP_GAP, and only solutions that
#: reach the pose count. Below 1e-2 the widening is over 100-fold.
WRIST_NEAR_BAND = 1e-2
#: The other wrist branch is about pi away in q4 and q6: a q4/q6 tolerance below pi/2
#: never takes it for the original.
WRIST_FLIP_GAP = np.pi / 2
#: A configuration this close (rad or m, ``_boundary_offset``) to the workspace boundary has
#: its two merging branches closer than ``DUPLICATE_TOL`` (they are ~2x this apart): the
#: reference has one configuration for both, and a tested IK may list it twice.
DOUBLE_ROOT_BAND = DUPLICATE_TOL / 2

#: With ``solutions="one"`` the original (and the chosen configuration) is matched within
#: this many joint tolerances, by rows that reach the pose: a numerical solver converged to
#: 1e-7 m can be 4e-6 rad off in its joints (roboticstoolbox ikine_LM at tol 1e-14), while
#: distinct configurations are 2e-3 rad apart or more even 1e-6 from the boundary.
ONE_ORIGINAL_FACTOR = 100.0

#: Note codes (bits of ``Checks.notes``): what a tested IK did at a case that rounding
#: decides, each with a hint a student can act on (``NOTE_HINTS``).
NOTE_NO_SOLUTION = 1  # no solution at a pose on the workspace boundary (to rounding)
NOTE_ORIGINAL = 2  # some solutions, but not the original, which is on the boundary
NOTE_DOUBLE_ROOT = 4  # configurations on the boundary (double roots) not returned
NOTE_BARELY_UNREACHABLE = 8  # an unreachable pose answered with rows within the tolerances
NOTE_HINTS = {
    NOTE_NO_SOLUTION: (
        "no solution: the pose is on the workspace boundary to rounding",
        "right either way; clamp the cosine to [-1, 1] (radicands to >= 0) to return the"
        " double root",
    ),
    NOTE_ORIGINAL: (
        "original (a double root on the boundary) not returned",
        "right either way; clamping the cosine to [-1, 1] returns it",
    ),
    NOTE_DOUBLE_ROOT: (
        "configuration(s) on the boundary (double roots) not returned",
        "right either way; clamping the cosine to [-1, 1] returns them",
    ),
    NOTE_BARELY_UNREACHABLE: (
        "solutions for a pose unreachable by less than the tolerances",
        "right either way: every row reaches the pose within the tolerances",
    ),
}

#: Family names by ``wrist + 2 * shoulder + 4 * boundary``.
_FAMILY_NAMES = np.array(
    [
        "",
        "wrist",
        "shoulder",
        "wrist+shoulder",
        "boundary",
        "wrist+boundary",
        "shoulder+boundary",
        "wrist+shoulder+boundary",
    ]
)


# ---------------------------------------------------------------- joint comparisons


def _wrap(q: np.ndarray, revolute: np.ndarray) -> np.ndarray:
    """Revolute values wrapped to (-pi, pi] (``wrap_angle``), prismatic ones unchanged."""
    q = np.asarray(q, dtype=float)
    return np.where(revolute, wrap_angle(q), q)


def _wrapped_diff(a_w: np.ndarray, b_w: np.ndarray, revolute: np.ndarray) -> np.ndarray:
    """``joint_diff`` of inputs already wrapped by ``_wrap`` (the cheap pairwise part)."""
    d = np.abs(a_w - b_w)
    if np.ndim(revolute) == 0:  # one joint (the matching's joint by joint): one branch
        return np.minimum(d, TWO_PI - d) if revolute else d
    return np.where(revolute, np.minimum(d, TWO_PI - d), d)


def joint_diff(a: np.ndarray, b: np.ndarray, revolute: np.ndarray) -> np.ndarray:
    """``|a - b|`` per joint, revolute joints modulo 2 pi (in [0, pi]), prismatic plainly.

    ``a``, ``b`` broadcast, last axis n (rad or m); ``revolute`` shape (n,) bool.
    NaN where either input is NaN. The one helper for every joint comparison of verify.
    """
    return _wrapped_diff(_wrap(a, revolute), _wrap(b, revolute), revolute)


def joint_tolerance(robot, tol_translation: float, tol_rotation: float) -> np.ndarray:
    """How far (per joint, rad or m) a returned joint value may be from the expected one.

    Scaled from the pose tolerances: an error ``e`` in a revolute joint turns the
    TCP by ``e`` and moves it by up to ``e * L`` (``L`` the robot's size, >= 1 m),
    an error ``e`` in a prismatic joint moves it by ``e``. So a solution that
    reaches the pose within the tolerances in a well-conditioned configuration
    is within ``max(tol_rotation, tol_translation / L)`` (revolute) or
    ``tol_translation`` (prismatic) of the expected joints, and two distinct
    configurations are much farther apart. Near singularities, where joints are
    ill-conditioned, the family rules apply instead. Never below ``JOINT_TOL_FLOOR``.
    Returns shape (n,).
    """
    rev = max(tol_rotation, tol_translation / robot.size, JOINT_TOL_FLOOR)
    return np.where(robot.revolute, rev, max(tol_translation, JOINT_TOL_FLOOR))


def _family_tolerances(robot, jtol, wrist, shoulder, boundary) -> np.ndarray:
    """Per case and joint, the tolerance of the comparison with an expected vector.

    ``wrist``, ``shoulder``, ``boundary`` (N,) bool: the case is judged by that family.
    Free joints of a family get inf. Wrist family: q4, q6 free, q5 within
    ``2 * SINGULAR_FAMILY_TOL + jtol`` (both wrist branches are that close to the
    singular q5 there). Shoulder family: q1 and the wrist free. Boundary family (the
    elbow branches a double root): every joint within ``sqrt(jtol)``, since there a
    joint error e moves the pose by only ~e^2. Returns (N, n).
    """
    tol = np.broadcast_to(jtol, (len(wrist), robot.n)).copy()
    tol[boundary] = np.sqrt(jtol)
    free, double_root_shoulder = family_joints(robot)
    for j in free:
        tol[wrist, j] = np.inf
    tol[wrist, 4] = 2 * SINGULAR_FAMILY_TOL + jtol[4]
    if double_root_shoulder:  # the q1 roots merge: judged like the boundary double root
        tol[shoulder] = np.maximum(tol[shoulder], np.sqrt(jtol))
    else:
        tol[shoulder, 0] = np.inf
        tol[shoulder, 3:] = np.inf
    return tol


def _widen_wrist_at_the_fold(robot, jtol, tol, boundary, wrist, wrist_offset) -> None:
    """Widen, in place, the wrist joints' tolerance ``tol`` (N, n) of the boundary family.

    At the fold the arm's joints are fixed only to ``s = sqrt(jtol)`` (a numerical solver
    stops anywhere in that band: the pose moves by ~s^2 along it), and a solution that
    reaches the pose makes up for the arm's turn with its wrist. The arm's revolute joints
    turn frame 3 by ``w <= sum of their s``; a spherical wrist takes that up with q5 by up
    to ``w`` and with q4, q6 by up to ``w / |sin(q5 - q5s)|`` (the inverse of its Jacobian,
    ``wrist_offset`` = |q5 - q5s|), capped at ``WRIST_FLIP_GAP`` so that the other wrist
    branch is never taken for the original. ``boundary``, ``wrist`` (N,) bool: the case is
    judged by that family (in the wrist family q4, q6 are free already, q5 gets the
    margin too). Only for spherical wrists (the UR family's wrist joints are
    parallel to the arm's, so its turn moves q4 one for one, within ``s``)."""
    if robot_geometry(robot).kind is not IkClass.SPHERICAL_WRIST:
        return
    arm = np.flatnonzero(np.asarray(robot.revolute[:3], bool))
    turn = float(np.sqrt(jtol[arm]).sum())
    s = np.sqrt(jtol)
    tol[boundary, 4] = np.maximum(tol[boundary, 4], s[4] + turn)
    lean = boundary & ~wrist
    # a wrist without a singularity (a skew wrist's offset is inf): as at q5 - q5s = pi/2
    offset = np.minimum(np.asarray(wrist_offset)[lean], np.pi / 2)
    with np.errstate(divide="ignore"):
        widened = np.minimum(s[3] + turn / np.sin(offset), WRIST_FLIP_GAP)
    for j in (3, 5):
        tol[lean, j] = np.maximum(tol[lean, j], widened)


def family_joints(robot) -> tuple[tuple[int, ...], bool]:
    """Per class of arm (``geometry.robot_geometry``): the joints (0-based) a wrist-singular
    family leaves free (q4, q6 for a spherical wrist; q2, q3, q4, q6 for the UR family,
    whose axis 6 then is parallel to axes 2-4), and whether the shoulder singularity is a
    double root of q1 (UR family) rather than a free q1 (W on axis 1)."""
    geo = robot_geometry(robot)
    return geo.wrist_free or (3, 5), geo.kind is IkClass.PARALLEL


def _clear_of_limits(robot, q: np.ndarray) -> np.ndarray:
    """Whether each joint vector has a value (modulo 2 pi for revolute joints) inside every
    limit by more than ``AT_LIMIT_TOL``. ``q`` (..., n) -> (...) bool; NaN rows give False."""
    lo, hi = robot.lower + AT_LIMIT_TOL, robot.upper - AT_LIMIT_TOL
    with np.errstate(invalid="ignore"):
        rep = np.where(robot.revolute, lowest_turn(q, lo), q)
        return ((rep >= lo) & (rep <= hi)).all(axis=-1)


#: Step (rad or m) of the central differences of ``_boundary_offset``, as the boundary
#: search of sampling.
FOLD_STEP = 1e-6


def _boundary_offset(robot, q: np.ndarray) -> np.ndarray:
    """How far (rad or m, in joints 2 and 3) each joint vector is from the workspace
    boundary, to first order: ``|g| / |grad g|`` over q2, q3, with g
    ``sampling.arm_singular_measure`` (zero where the arm is stretched or folded, or W is on
    the shoulder cylinder). Near the boundary this is half the gap between the two merging
    branches, so its square measures the pose's distance to the boundary (a fold).
    ``q`` (..., n) -> (...); inf where it cannot tell, NaN rows inf."""
    shape = q.shape[:-1]
    q = np.asarray(q, dtype=float).reshape(-1, robot.n)
    if robot_geometry(robot).kind is IkClass.GENERAL:
        return _jacobian_offset(robot, q).reshape(shape)
    h = FOLD_STEP
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        steps = _central_steps(np.nan_to_num(q), (1, 2), h)
        g, g2p, g2m, g3p, g3m = np.split(arm_singular_measure(robot, steps), 5)
        offset = np.abs(g) / np.hypot((g2p - g2m) / (2 * h), (g3p - g3m) / (2 * h))
    offset = np.where(np.isnan(q).any(axis=1) | np.isnan(offset), np.inf, offset)
    return offset.reshape(shape)


#: Joint vectors whose Jacobians ``_jacobian_offset`` builds at once (each needs 1 + 2n).
JACOBIAN_CHUNK = 2048


def _jacobian_offset(robot, q: np.ndarray) -> np.ndarray:
    """For an arm with no special structure (general 6R): how far (rad) each joint vector
    is from a singular configuration, to first order: ``|det J| / |grad det J|`` over all
    joints, J the 6 x 6 geometric Jacobian. Its singular configurations are where two IK
    branches merge (folds), like the boundary of a decoupled arm. q (N, 6) -> (N,); inf
    where it cannot tell (NaN rows too)."""
    out = np.full(len(q), np.inf)
    h = FOLD_STEP
    n = robot.n
    for start in range(0, len(q), JACOBIAN_CHUNK):
        part = np.nan_to_num(q[start : start + JACOBIAN_CHUNK])
        det = _jacobian(robot, _central_steps(part, range(n), h))[0]
        det = det.reshape(1 + 2 * n, len(part))
        grad = (det[1::2] - det[2::2]) / (2 * h)
        with np.errstate(invalid="ignore", divide="ignore"):
            out[start : start + len(part)] = np.abs(det[0]) / np.linalg.norm(grad, axis=0)
    return np.where(np.isnan(q).any(axis=1) | np.isnan(out), np.inf, out)


def _jacobian(robot, q: np.ndarray) -> tuple[np.ndarray, ...]:
    """The 6 x n geometric Jacobian of joint vectors ``q`` (M, n) and its determinant, row
    by row (``fk_frames`` and the products do not depend on the batch): ``(det (M,),
    linear (M, n, 3), z (M, n, 3), o (M, n, 3), p (M, 3))``, column i of J the joint's
    ``(z_i x (p - o_i), z_i)`` (revolute) or ``(z_i, 0)`` (prismatic), z_i and o_i its
    axis and a point of it, p the TCP (world frame, m)."""
    n, revolute = robot.n, robot.revolute
    F = fk_frames(robot, q)
    z, o, p = F[:, :n, :3, 2], F[:, :n, :3, 3], F[:, n, :3, 3]
    linear = np.where(revolute[:, None], np.cross(z, p[:, None] - o), z)
    angular = np.where(revolute[:, None], z, 0.0)
    J = np.concatenate([linear, angular], axis=2).transpose(0, 2, 1)  # (M, 6, n)
    return products.det(J), linear, z, o, p


#: Joint vectors per pass of ``_fold_offsets``: the stacked frames of a pass (5 central
#: steps each) stay in cache.
FOLD_CHUNK = 512
#: Joint vectors per pass of ``_off_fold`` (one evaluation each): fewer, larger passes
#: (~25 % less time than 512 a pass on a run's 60,000 vectors).
FOLD_BOUND_CHUNK = 2048
#: ``_fold_offsets`` computes the offset only where it may be below this (rad or m): 4x
#: the widest band that reads it (``DOUBLE_ROOT_BAND``; ``SINGULAR_FAMILY_TOL`` is narrower).
FOLD_CERTAIN = 4 * max(DOUBLE_ROOT_BAND, SINGULAR_FAMILY_TOL)
#: Padding (times the row's length scale, m) of every length in ``_off_fold``'s bound: far
#: more than any length changes over the central steps (``FOLD_STEP`` times that scale).
FOLD_PAD = 1e-3
#: Rounding error (times the row's length scale squared) allowed in each computed
#: ``arm_singular_measure``: ~1e-11 at most (W to ~1e-15 relative, the unit column to
#: ~1e-12 when W is farther than ``2 * FOLD_PAD`` times the scale from axis 1).
FOLD_ROUNDING = 1e-9


#: The joints each class's fold offset reads (``_boundary_offset``): a spherical wrist's
#: arm measure moves W with q1..q3, the UR family's planar one reads q3 (``parallel.
#: planar_measure``); a general 6R's Jacobian reads every joint (None).
_OFFSET_JOINTS = {IkClass.SPHERICAL_WRIST: [0, 1, 2], IkClass.PARALLEL: [2]}


def _fold_offsets(robot, q: np.ndarray, use: np.ndarray) -> np.ndarray:
    """How far (rad or m) each joint vector ``q`` (N, S, n) where ``use`` (N, S) holds is
    from a fold of its pose's solutions, where two branches merge and rounding decides
    whether the pose is reached: the arm's (``_boundary_offset``) or, for a skew wrist, q5
    at a fold of the wrist (``sampling.wrist_fold_offset``). (N, S); inf where ``use`` is
    False, for NaN rows, and where the arm's offset is certainly above ``FOLD_CERTAIN``
    (``_off_fold``: the bands that read it are narrower, so only the bands' verdicts
    count, and those are the same as with the offset computed).

    The offsets computed are ``_boundary_offset``'s to the bit: every step is row by row
    (the FK kernel's bits do not depend on the batch, ``model/kinematics.py``), so a
    vector gets the same offset wherever it is judged. The offset reads only some joints
    (``_OFFSET_JOINTS``: q1..q3 for a spherical wrist, which the two wrists of a reference
    configuration share, listed one after the other; q3 for the UR family): a vector with
    the same values of those joints (the same bits) as the one before it in its case takes
    that one's offset instead of being judged again."""
    N, S, n = q.shape
    kind = robot_geometry(robot).kind
    reads = _OFFSET_JOINTS.get(kind)
    first = None
    if reads is not None:
        bits = np.ascontiguousarray(q[..., reads]).view(np.int64)
        same = use[:, 1:] & use[:, :-1] & (bits[:, 1:] == bits[:, :-1]).all(axis=2)
        first = np.tile(np.arange(S), (N, 1))  # the used vector judged for each
        for k in range(1, S):
            first[:, k] = np.where(same[:, k - 1], first[:, k - 1], k)
        rows = np.flatnonzero(use & (first == np.arange(S)))
        arms = np.zeros((len(rows), n))
        arms[:, reads] = q.reshape(N * S, n)[rows][:, reads]  # the other joints are not read
    else:
        rows = np.flatnonzero(use)
        arms = q.reshape(N * S, n)[rows]
    offset = np.full(len(rows), np.inf)
    near = np.ones(len(rows), dtype=bool)
    for start in range(0, len(rows), FOLD_BOUND_CHUNK):
        part = slice(start, start + FOLD_BOUND_CHUNK)
        near[part] = ~_off_fold(robot, arms[part])
    near = np.flatnonzero(near)
    for start in range(0, len(near), FOLD_CHUNK):
        part = near[start : start + FOLD_CHUNK]
        offset[part] = _boundary_offset(robot, arms[part])
    out = np.full((N, S), np.inf)
    out.reshape(-1)[rows] = offset
    if first is not None:
        out = np.take_along_axis(out, first, axis=1)
    if kind is IkClass.SPHERICAL_WRIST:
        out = np.minimum(out, wrist_fold_offset(robot, np.where(use, q[..., 4], 0.0)))
    return np.where(use, out, np.inf)


def _off_fold(robot, q: np.ndarray) -> np.ndarray:
    """Which joint vectors ``q`` (M, n) certainly have a ``_boundary_offset`` above
    ``FOLD_CERTAIN``, from one evaluation of its measure g instead of the 1 + 2k of the
    offset (k the joints it differentiates along). (M,) bool.

    The offset is ``|g(q)| / |D|``, D the central differences of g over ``q +-
    FOLD_STEP``: each at most the largest derivative on that segment plus the rounding of
    the two values over the step. ``_measure_slope`` bounds ``|D|`` by the class's
    derivation (Hadamard's inequality on g's determinant); False where the bound does not
    hold or does not show the offset above ``FOLD_CERTAIN``."""
    g, slope, valid = _measure_slope(robot, q)
    with np.errstate(invalid="ignore"):
        return valid & (np.abs(g) > FOLD_CERTAIN * slope)


def _measure_slope(robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``_off_fold``'s parts for ``q`` (M, n), by the robot's class: the measure g (M,)
    as ``_boundary_offset`` computes it, a bound (M,) on the length of its central
    differences, and where the bound holds (M,) bool (none for an unsupported arm)."""
    kind = robot_geometry(robot).kind
    if kind is IkClass.SPHERICAL_WRIST:
        return _arm_slope(robot, q)
    if kind is IkClass.PARALLEL:
        return _planar_slope(robot, q)
    if kind is IkClass.GENERAL:
        return _jacobian_slope(robot, q)
    return np.zeros(len(q)), np.zeros(len(q)), np.zeros(len(q), dtype=bool)


def _planar_slope(robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``_measure_slope`` for the UR family: g = ``parallel.planar_measure`` of q3, the
    2-D cross product of t2 with ``R2 Rz(q3) t3`` (``R2`` the 2 x 2 block of a rotation,
    so of norm <= 1). Its derivative along q3 is at most ``|t2| |t3|`` (along q2 it is 0:
    the central difference there is exactly 0), every length padded by ``FOLD_PAD``
    times the robot's size, doubled, plus ``FOLD_ROUNDING`` of the product over the step."""
    from ..solver.parallel import planar_measure

    _, L, _ = robot.chain
    pad = FOLD_PAD * robot.size
    size = (products.norm(L[1][:3, 3]) + pad) * (products.norm(L[2][:3, 3]) + pad)
    g = planar_measure(robot, np.asarray(q, dtype=float)[:, 2])
    slope = np.full(len(q), 2 * size + FOLD_ROUNDING * size / FOLD_STEP)
    return g, slope, np.isfinite(g)


def _jacobian_slope(robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``_measure_slope`` for a general 6R (every joint revolute): g = det J
    (``_jacobian_offset``'s, to the bit) and a bound on the length of its central
    differences along all joints.

    Hadamard's inequality on the columns (``_jacobian``): ``|d det / dqk| <= sum_i
    |dci/dqk| prod_{j != i} |cj|`` (``_column_rates``). Every length is padded by
    ``FOLD_PAD`` times the row's scale (the robot's size plus the TCP's distances from
    the axes), the bound doubled, and the determinant's rounding (``FOLD_ROUNDING`` of
    the largest column times the sum of the products of the others) over the step added."""
    q = np.asarray(q, dtype=float)
    det, linear, _, o, p = _jacobian(robot, np.nan_to_num(q))
    with np.errstate(invalid="ignore", over="ignore"):
        length, rates = _column_rates(robot, linear, o, p)
        others = np.empty_like(length)  # prod_{j != i} |cj|, without a division
        for i in range(robot.n):
            others[:, i] = np.prod(np.delete(length, i, axis=1), axis=1)
        rounding = FOLD_ROUNDING * length.max(axis=1) * others.sum(axis=1) / FOLD_STEP
        bound = (rates * others[:, None, :]).sum(axis=2)  # (M, n): per joint k
        slope = np.sqrt(((2 * bound + rounding[:, None]) ** 2).sum(axis=1))
        valid = np.isfinite(q).all(axis=1) & np.isfinite(det) & np.isfinite(slope)
    return det, slope, valid


def _column_rates(robot, linear, o, p) -> tuple[np.ndarray, np.ndarray]:
    """For a general 6R, from ``_jacobian``'s ``linear``, ``o``, ``p``: the padded lengths
    ``|ci|`` (M, n) of the Jacobian's columns and bounds (M, n, n) on ``|dci / dqk|`` at
    [:, k, i]. Moving joint k turns everything after it about axis k: a column i > k
    turns with it (``|dci| <= |ci|``), and the TCP moves at ``|z_k x (p - o_k)|``
    (column k's linear part), which moves a column i <= k by at most as much
    (``z_i x dp``; its axis stays)."""
    d = np.sqrt(((p[:, None] - o) ** 2).sum(axis=2))  # (M, n) |p - o_k|
    pad = FOLD_PAD * (robot.size + d.sum(axis=1, keepdims=True))
    speed = np.sqrt((linear**2).sum(axis=2))  # (M, n) the TCP's speed along each joint
    length = np.sqrt(speed**2 + 1.0) + pad
    after = np.arange(robot.n)[None, :] > np.arange(robot.n)[:, None]  # [k, i]: i > k
    rates = np.where(after, length[:, None, :], speed[:, :, None] + pad[:, :, None])
    return length, rates


def _length(v: np.ndarray) -> np.ndarray:
    """Lengths (M,) of vectors v (M, 3)."""
    return np.sqrt(v[:, 0] ** 2 + v[:, 1] ** 2 + v[:, 2] ** 2)


def _arm_slope(robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``_measure_slope`` for a spherical wrist: g (M,) as ``arm_singular_measure``
    computes it, the bound (M,) on ``|(D2, D3)|``, and where the bound holds (M,) bool.

    g is a determinant of three columns (c1 of unit length, c2, c3), so ``|dg/dqj| <=
    sum_i |dci/dqj| prod_{k != i} |ck|`` (Hadamard). Moving joint j (revolute: W turns
    about axis j, ``|dW| <= |W - o_j|``; prismatic: ``|dW| = 1``): a column of a joint up to
    j (its axis fixed) changes by at most ``|dW|`` (the unit c1 by ``|dW| / r``, r W's
    distance from axis 1), a column of a joint after j turns with W (``|dci| <= |ci|``;
    prismatic j: it does not change). Every length is padded by ``FOLD_PAD`` times the
    row's scale (the robot's size plus W's distances from the three axes), r reduced by
    it, the bound doubled, and ``FOLD_ROUNDING`` of the scale squared over the step
    added. Not valid where W is near axis 1 (r below twice the pad) or a value is not
    finite."""
    z, o, W = _arm(robot, q)
    g, cols, r = arm_columns(robot, z, o, W)
    rev = robot.revolute[:3]
    d = [_length(W - o[:, k]) for k in range(3)]
    scale = robot.size + d[0] + d[1] + d[2]
    pad = FOLD_PAD * scale
    m = [1.0] + [_length(cols[i]) + pad if rev[i] else 1.0 for i in (1, 2)]
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        inv_r = 1.0 / (r - pad) if rev[0] else 0.0
        slopes = []
        for j in (1, 2):
            rate = d[j] + pad if rev[j] else 1.0  # |dW / dqj|
            dc = [rate * inv_r if rev[0] else 0.0]
            for i in (1, 2):
                if i <= j:
                    dc.append(rate if rev[i] else 0.0)
                else:
                    dc.append(m[i] if rev[j] else 0.0)
            bound = dc[0] * m[1] * m[2] + dc[1] * m[2] + dc[2] * m[1]
            slopes.append(2 * bound + FOLD_ROUNDING * scale**2 / FOLD_STEP)
        slope = np.hypot(*slopes)
        return g, slope, (r > 2 * pad) & np.isfinite(g) & np.isfinite(slope)


def _chunks(n_cases: int, per_case: int):
    """Slices over cases so that each chunk holds at most ``CHUNK_FLOATS`` floats."""
    step = max(1, CHUNK_FLOATS // max(per_case, 1))
    for start in range(0, n_cases, step):
        yield slice(start, min(start + step, n_cases))


def _matches(expected, rows, tested, tol, reach, family, revolute):
    """Which expected vectors have a tested vector of their case within ``tol``.

    expected (R, n), each of case ``rows`` (R,); tested (N, K, n) NaN-padded, tol (N, n),
    reach (N, K) bool (a tested vector reaches its pose), family (N,) bool (the case
    is judged by family: only vectors that reach count). Returns (matched (R,) bool,
    index (R,) of the first matching tested vector).

    Joint 1 is compared for every pair; each further joint only for the pairs still
    close (few: distinct configurations differ early), which keeps the work near R * K.
    """
    R, n = expected.shape
    K = tested.shape[1]
    matched = np.zeros(R, dtype=bool)
    first = np.zeros(R, dtype=int)
    if K == 0 or R == 0:
        return matched, first
    expected, tested = _wrap(expected, revolute), _wrap(tested, revolute)
    for s in _chunks(R, K * n):
        e, cases = expected[s], rows[s]
        d = _wrapped_diff(e[:, None, 0], tested[cases, :, 0], revolute[0])
        r, k = np.nonzero(d <= tol[cases, None, 0])  # NaN compares False
        for j in range(1, n):
            c = cases[r]
            keep = _wrapped_diff(e[r, j], tested[c, k, j], revolute[j]) <= tol[c, j]
            r, k = r[keep], k[keep]
        keep = reach[cases[r], k] | ~family[cases[r]]
        r, k = r[keep], k[keep]  # still in row-major order: the first k of each r comes first
        hit, at = np.unique(r, return_index=True)
        matched[s.start + hit] = True
        first[s.start + hit] = k[at]
    return matched, first


def _duplicates(tested: np.ndarray, copies: np.ndarray) -> np.ndarray:
    """Per case, how many returned vectors repeat an earlier one (every joint within
    ``DUPLICATE_TOL``, no wrapping) beyond the ``copies`` (N,) int allowed per vector.
    tested (N, K, n) NaN-padded -> (N,) int: a vector counts when at least ``copies``
    earlier ones equal it.

    Joint 1 is compared for every pair, further joints only for pairs still equal."""
    N, K, n = tested.shape
    out = np.zeros(N, dtype=int)
    if K < 2:
        return out
    earlier = np.tril(np.ones((K, K), dtype=bool), -1)  # [j, i]: i < j
    for s in _chunks(N, K * K):
        t = tested[s]
        c, a, b = np.nonzero(
            (np.abs(t[:, :, None, 0] - t[:, None, :, 0]) <= DUPLICATE_TOL) & earlier
        )
        for j in range(1, n):
            keep = np.abs(t[c, a, j] - t[c, b, j]) <= DUPLICATE_TOL
            c, a, b = c[keep], a[keep], b[keep]
        later, equal = np.unique(c * K + a, return_counts=True)  # earlier equals per vector
        repeated = later[equal >= copies[s][later // K]]
        out[s] = np.bincount(repeated // K, minlength=len(t))
    return out


# ---------------------------------------------------------------- the checks


@dataclass
class Checks:
    """Results of the three checks, per case (N), per solution (M) and per reference slot (N, K).

    ``solutions`` (M, n) every returned solution of an ``ok`` call, ``owner`` (M,)
    its case, ``translation_error``/``rotation_error`` (M,) its FK error (m, rad),
    ``wrong`` (M,) beyond a tolerance (for reachable cases). Per case:
    ``status`` (N,) str, ``count`` returned solutions, ``wrong_count``,
    ``original_missing`` (bool; False where not applicable), ``original_error``
    (N, 2) the pose error of the solution matching the original (NaN if none),
    ``missing`` (N, K) reference slots not returned, ``duplicates``,
    ``unreachable_with_solutions`` (bool), ``failed`` (bool), ``family`` (N,)
    str ("", "wrist", "shoulder", "boundary" or a ``+`` of them), ``notes`` (N,) int
    (``NOTE_*`` bits: what happened at a case that rounding decides, not counted as a
    failure unless strict) and ``noted_missing`` (N, K) the reference slots not returned
    that are boundary double roots (a note; also in ``missing`` when strict).

    Solutions one and all: ``solved`` (N,) bool (a returned row reaches the pose),
    ``required`` (N,) bool (a solution is required: an in-limit joint vector reaches the
    pose and rounding does not decide it; the success rate's cases), ``unsolved`` (N,)
    bool (required, answered, not solved: a failure only with ``solutions="one"``),
    ``chosen`` (N,) int (the reference slot the first reaching row matches, -1 none).
    With ``solutions="one"`` only: ``absent`` (N, K) the in-limit reference slots not
    returned and ``original_absent`` (N,) (information; ``missing`` and
    ``original_missing`` are then all False but where the original is required).
    ``nan_rows`` (N,) int: rows of the answer entirely NaN (empty slots of a fixed-slot
    IK), dropped before the checks; information (an invalid output when strict).
    ``required_slots`` (N, K) bool: the reference slots required at the answered cases
    with a joint vector (found or ``missing``; for the diagnosis).

    What was asked, whatever the call did (grade's score counts the credit of a crashed
    call as lost): ``expected`` (N, K) the reference slots that must be returned (in-limit
    configurations of the reachable cases) and ``original_expected`` (N,) the cases whose
    original must be among the rows (clear of the limits; with ``solutions="one"`` only
    where the start makes it unambiguous).
    """

    status: np.ndarray
    solutions: np.ndarray
    owner: np.ndarray
    translation_error: np.ndarray
    rotation_error: np.ndarray
    wrong: np.ndarray
    count: np.ndarray
    wrong_count: np.ndarray
    original_missing: np.ndarray
    original_error: np.ndarray
    missing: np.ndarray
    duplicates: np.ndarray
    unreachable_with_solutions: np.ndarray
    failed: np.ndarray
    family: np.ndarray
    notes: np.ndarray
    noted_missing: np.ndarray
    solved: np.ndarray
    required: np.ndarray
    unsolved: np.ndarray
    chosen: np.ndarray
    absent: np.ndarray
    original_absent: np.ndarray
    nan_rows: np.ndarray
    required_slots: np.ndarray
    expected: np.ndarray
    original_expected: np.ndarray

    def totals(self, cases: Cases, solutions: str = "all") -> dict:
        """The ``totals`` object of docs/json.md (ints); ``solutions="one"`` adds
        ``unsolved`` (before ``notes``); ``nan_rows`` (information) comes last."""
        reach = cases.reachable[self.owner] if len(self.owner) else np.zeros(0, bool)
        t = {
            "cases": int(len(self.status)),
            "solutions": int(len(self.owner)),
            "wrong_solutions": int(np.count_nonzero(self.wrong & reach)),
            "missing_configurations": int(self.missing.sum()),
            "original_missing": int(self.original_missing.sum()),
            "duplicates": int(self.duplicates.sum()) * (solutions != "one"),
            "unreachable_with_solutions": int(self.unreachable_with_solutions.sum()),
        }
        for status, counter in _STATUS_COUNTER.items():
            t[counter] = int(np.count_nonzero(self.status == status))
        if solutions == "one":
            t["unsolved"] = int(np.count_nonzero(self.unsolved))
        t["notes"] = int(np.count_nonzero(self.notes))
        t["nan_rows"] = int(self.nan_rows.sum())
        return t

    def information(self) -> dict:
        """With ``solutions="one"``: what is not a failure there (ints)."""
        return {
            "missing_configurations": int(self.absent.sum()),
            "original_missing": int(self.original_absent.sum()),
            "duplicates": int(self.duplicates.sum()),
        }


def _padded(sel, starts, count, *arrays):
    """Gather the solutions of cases ``sel`` (G,) into padded per-case blocks.

    ``starts``, ``count`` (N,): where each case's solutions begin in the flat arrays and
    how many there are. Each of ``arrays`` (M, ...) becomes (G, K, ...), K the largest
    count in ``sel``; empty slots are NaN (float) or False (bool). Returns the list,
    and the index (G, K) of each slot's solution in the flat arrays (-1 when empty).
    """
    c = count[sel]
    K = int(c.max()) if len(sel) else 0
    g = np.repeat(np.arange(len(sel)), c)
    within = np.arange(len(g)) - np.repeat(np.cumsum(c) - c, c)
    src = np.repeat(starts[sel], c) + within
    index = np.full((len(sel), K), -1)
    index[g, within] = src
    out = []
    for a in arrays:
        fill = False if a.dtype == bool else np.nan
        block = np.full((len(sel), K, *a.shape[1:]), fill, dtype=a.dtype)
        block[g, within] = a[src]
        out.append(block)
    return out, index


def _duplicates_sorted(t: np.ndarray, copies: int) -> int:
    """``_duplicates`` of one case with many solutions, t (K, n): sorted on joint 1, each
    vector compared only with those whose joint 1 is within the tolerance."""
    order = np.argsort(t[:, 0], kind="stable")
    s = t[order]
    equal = np.zeros(len(t), dtype=int)  # earlier vectors (in t's order) equal to each
    for m in range(1, len(t)):
        close = np.abs(s[m:, 0] - s[:-m, 0]) <= DUPLICATE_TOL
        if not close.any():
            break  # sorted: a larger offset is at least as far apart
        a = np.flatnonzero(close)
        same = (np.abs(s[a + m] - s[a]) <= DUPLICATE_TOL).all(axis=1)
        np.add.at(equal, np.maximum(order[a[same]], order[a[same] + m]), 1)
    return int(np.count_nonzero(equal >= copies))


def _case_checks(
    sel, starts, count, S, reaches, q0, ref_q, required, tol, family, copies, revolute, loose
):
    """Checks 1 and 3 for the cases ``sel`` (G,), every one with a joint vector.

    ``loose`` (N, n) or None: the original is matched within it, by reaching rows only
    (``solutions="one"``, see ``ONE_ORIGINAL_FACTOR``).

    Returns (original found (G,) bool, index of the matching solution in S (G,), reference
    slot found (G, K_ref) bool (True where not required), duplicates (G,) int).
    """
    (P, R), index = _padded(sel, starts, count, S, reaches)
    G = len(sel)
    local = np.arange(G)
    if loose is None:
        orig, first = _matches(q0[sel], local, P, tol[sel], R, family[sel], revolute)
    else:
        orig, first = _matches(q0[sel], local, P, loose[sel], R, np.ones(G, bool), revolute)
    where = index[local, first] if P.shape[1] else np.full(G, -1)
    case, slot = np.nonzero(required[sel])
    hit, _ = _matches(ref_q[sel][case, slot], case, P, tol[sel], R, family[sel], revolute)
    found = np.ones(required[sel].shape, dtype=bool)
    found[case, slot] = hit
    if P.shape[1] > PAD_SOLUTIONS:
        dups = np.array(
            [_duplicates_sorted(P[g, : count[i]], copies[i]) for g, i in enumerate(sel)], int
        )
    else:
        dups = _duplicates(P, copies[sel])
    return orig, where, found, dups


def _rounding_decides(
    robot,
    has_q,
    on_boundary,
    shoulder_fold,
    ref_valid,
    original_on_boundary,
    starts,
    count,
    S,
    reaches,
    q0,
    ref_q,
    tol,
    jtol,
) -> tuple[np.ndarray, np.ndarray]:
    """Which configurations on a fold (``on_boundary`` (N, K), the arm's; every valid one
    (``ref_valid`` (N, K)) where ``shoulder_fold`` (N,), the UR family's shoulder
    cylinder) have an existence that rounding alone decides, and per case (N,) whether
    the original's does (``original_on_boundary`` (N,): it is on the arm's fold).

    At a fold the pose is a few ulps from the boundary, so whether its merging branches
    exist is rounding's call; but only theirs. A configuration whose arm solution (q1..q3
    within the double-root tolerance ``sqrt(jtol)``) the IK returned exists (a wrist flip
    of a returned arm solution, or the other wrist of a wrong row), and so does every
    configuration on the boundary of a pose the IK showed reachable there (a row reaching
    the pose that matches one of them: the fold's root exists, e.g. the merged q1 at the
    shoulder cylinder, so the elbow branches on it do too). Neither is rounding's call:
    its absence is a failure. True where rounding decides (and for the cases that are
    not checked here: no row, or no configuration on the boundary).

    The UR family: each (shoulder, wrist) branch has its own planar arm and so its own
    elbow fold, so a returned branch shows nothing of another's: a configuration on the
    arm's fold exists only when its own arm solution was returned. The q1 double root
    at the shoulder cylinder is every branch's: any row with that q1 shows it.
    """
    parallel = robot_geometry(robot).kind is IkClass.PARALLEL
    folds = on_boundary | (shoulder_fold[:, None] & ref_valid)
    decided = folds.copy()
    original = np.ones(len(has_q), dtype=bool)
    sel = np.flatnonzero(has_q & folds.any(axis=1) & (count > 0))
    if not len(sel):
        return decided, original
    (P, R), _ = _padded(sel, starts, count, S, reaches)
    G, local = len(sel), np.arange(len(sel))
    loose = np.maximum(tol[sel], np.sqrt(jtol))  # a double root is fixed only to sqrt(jtol)
    arm = loose.copy()
    arm[:, 3:] = np.inf
    anyrow, reaching = np.zeros(G, dtype=bool), np.ones(G, dtype=bool)
    case, slot = np.nonzero(folds[sel])
    expected = ref_q[sel][case, slot]
    arm_hit, _ = _matches(expected, case, P, arm, R, anyrow, robot.revolute)
    reached, _ = _matches(expected, case, P, loose, R, reaching, robot.revolute)
    shown = np.bincount(case, weights=reached, minlength=G) > 0
    part = decided[sel]
    original_arm, _ = _matches(q0[sel], local, P, arm, R, anyrow, robot.revolute)
    if parallel:  # an arm's fold is shown only by its own branch (docstring)
        first = np.full_like(loose, np.inf)
        first[:, 0] = loose[:, 0]  # any row with the merged q1 shows the q1 root
        q1_hit, _ = _matches(expected, case, P, first, R, anyrow, robot.revolute)
        original_q1, _ = _matches(q0[sel], local, P, first, R, anyrow, robot.revolute)
        part[case, slot] = ~arm_hit & (on_boundary[sel][case, slot] | ~q1_hit)
        original[sel] = ~original_arm & (original_on_boundary[sel] | ~original_q1)
    else:
        part[case, slot] = ~arm_hit & ~shown[case]
        original[sel] = ~original_arm & ~shown
    decided[sel] = part
    return decided, original


def _allowed_copies(wrist, shoulder, double_root) -> np.ndarray:
    """How many times (N,) int a tested vector may be listed: once, doubled for each of a
    wrist family, a shoulder family and a double root at the boundary the case has (both
    rows of such a pair are the reference's one configuration)."""
    return (1 + wrist.astype(int)) * (1 + shoulder.astype(int)) * (1 + double_root.astype(int))


def _statuses(outcomes, N: int, strict: bool) -> tuple[np.ndarray, np.ndarray]:
    """Per case (N,): the call's status (str) and its empty slots (int: rows entirely NaN,
    dropped by the sandbox). With ``strict`` an answer with empty slots is an invalid output."""
    status = np.array([o.status for o in outcomes], dtype="<U8").reshape(N)
    nan_rows = np.array([getattr(o, "nan_rows", 0) for o in outcomes], dtype=int).reshape(N)
    if strict:
        status[(status == "ok") & (nan_rows > 0)] = "invalid"
    return status, nan_rows


def run_checks(
    robot,
    cases: Cases,
    ref,
    outcomes,
    tol_translation: float,
    tol_rotation: float,
    strict: bool = False,
    solutions: str = "all",
    near_radius: float = 0.0,
    judging=None,
) -> Checks:
    """The three checks of docs/verify.md on one run.

    Parameters
    ----------
    robot : Robot
    cases : Cases
        N cases.
    ref : reference Solutions of ``cases.T``
        Uses ``q`` (N, K, n), ``valid``, ``within_limits`` (N, K), ``wrist_singular``,
        ``shoulder_singular`` (N,).
    outcomes : sequence of N objects with ``status`` ("ok" | "crash" | "timeout" |
        "invalid") and ``solutions`` (array (k, n) when ok), in case order.
    tol_translation, tol_rotation : float
        m and rad.
    strict : bool
        Count what happens at the cases rounding decides (the notes) as failures under
        their counters, as at any other case.
    solutions : "all" or "one"
        Every in-limit configuration required (docs/verify.md), or one reaching row per
        reachable pose (module docstring).
    near_radius : float
        With ``solutions="one"``: the starts were the originals moved by up to this (rad or
        m per joint); where that makes the original the unambiguous nearest configuration,
        it must be among the rows. 0: the original is information.
    judging : SimpleNamespace, optional
        ``_judging`` of these cases with the same options, when the caller has it
        (``_StreamingChecks`` computes it once for every batch of a run).
    """
    jtol = joint_tolerance(robot, tol_translation, tol_rotation)
    f = judging
    if f is None:
        f = _judging(robot, cases, ref, jtol, solutions, near_radius)
    a = _answers(robot, cases, outcomes, tol_translation, tol_rotation, strict)
    c = _completeness(robot, cases, ref, a, f)
    notes, noted_missing = _notes(robot, cases, ref, a, f, c, jtol, strict)
    one = _solved(robot, cases, ref, a, f, c, notes, strict, solutions, near_radius)
    failed = (
        ~a.ok
        | c.unreachable_with
        | (a.wrong_count > 0)
        | c.original_missing
        | c.missing.any(axis=1)
        | ((c.duplicates > 0) & (solutions != "one"))
        | (one.unsolved & (solutions == "one"))
    )
    return Checks(
        status=a.status,
        solutions=a.S,
        owner=a.owner,
        translation_error=a.e_t,
        rotation_error=a.e_r,
        wrong=a.wrong,
        count=a.count,
        wrong_count=a.wrong_count,
        original_missing=c.original_missing,
        original_error=c.original_error,
        missing=c.missing,
        duplicates=c.duplicates,
        unreachable_with_solutions=c.unreachable_with,
        failed=failed,
        family=f.family,
        notes=notes,
        noted_missing=noted_missing,
        solved=one.solved,
        required=one.required_pose,
        unsolved=one.unsolved,
        chosen=one.chosen,
        absent=one.absent,
        original_absent=one.original_absent,
        nan_rows=a.nan_rows,
        required_slots=f.required & a.has_q[:, None],
        expected=f.required & cases.reachable[:, None],
        original_expected=one.original_expected,
    )


def _stacked(answers: list, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The rows of ``answers`` (each (k, n), or anything ``np.asarray(.., float)`` makes k
    rows of), stacked: (M, n) float, and each one's k. The sandbox's answers are float (k, n)
    arrays already, stacked at once; anything else is converted answer by answer."""
    if answers and all(type(a) is np.ndarray and a.ndim == 2 and a.shape[1] == n for a in answers):
        counts = np.fromiter(map(len, answers), int, len(answers))
        return np.concatenate(answers, axis=0).astype(float, copy=False), counts
    blocks = [np.asarray(a, dtype=float).reshape(-1, n) for a in answers]
    counts = np.array([len(b) for b in blocks], dtype=int)
    return np.concatenate(blocks or [np.zeros((0, n))], axis=0), counts


def _answers(robot, cases, outcomes, tol_translation, tol_rotation, strict) -> SimpleNamespace:
    """The answers as flat arrays, and check 2 on them: every solution through the
    reference FK, in one batch. Per solution (M): ``S`` (M, n), ``owner`` its case,
    ``e_t``/``e_r`` its pose error (m, rad), ``reaches``, ``wrong``; per case (N):
    ``status``, ``nan_rows``, ``ok``, ``has_q`` (answered, with a joint vector),
    ``count``, ``starts`` (first solution), ``wrong_count`` (0 for unreachable poses)."""
    N, n = len(cases), robot.n
    status, nan_rows = _statuses(outcomes, N, strict)
    ok = status == "ok"
    ok_idx = np.flatnonzero(ok)
    S, counts = _stacked([outcomes[i].solutions for i in ok_idx.tolist()], n)
    owner = np.repeat(ok_idx, counts).astype(int)
    with np.errstate(invalid="ignore", over="ignore"):
        e_t, e_r = (
            pose_error(cases.T[owner], fk(robot, S)) if len(S) else (np.zeros(0), np.zeros(0))
        )
    reaches = (e_t <= tol_translation) & (e_r <= tol_rotation)  # NaN: does not reach
    count = np.bincount(owner, minlength=N) if len(owner) else np.zeros(N, dtype=int)
    wrong_count = _per_case(owner, ~reaches, N).astype(int)
    wrong_count[~cases.reachable] = 0  # counted as unreachable_with_solutions instead
    return SimpleNamespace(
        status=status,
        nan_rows=nan_rows,
        ok=ok,
        has_q=ok & cases.reachable,
        S=S,
        owner=owner,
        e_t=e_t,
        e_r=e_r,
        reaches=reaches,
        wrong=~reaches,
        count=count,
        starts=np.cumsum(count) - count,
        wrong_count=wrong_count,
    )


def _per_case(owner: np.ndarray, values: np.ndarray, N: int) -> np.ndarray:
    """Sum of ``values`` (M,) per case (N,) float (0 for a case without solutions)."""
    return np.bincount(owner, weights=values, minlength=N) if len(owner) else np.zeros(N)


def _judging(robot, cases, ref, jtol, solutions: str, near_radius: float) -> SimpleNamespace:
    """How each case is judged, whatever its answer: computed once for all the cases of a
    run, before the calls (every field per case, first axis N; cut into the batches of
    the checks by ``_cases_slice``).

    From the sampled geometry and the reference's flags: ``wrist``, ``shoulder``,
    ``boundary`` families, ``is_family``, ``double_root``, ``family`` (its name), ``tol``
    (N, n) the joint matching tolerance, per reference slot ``on_boundary`` (N, K): on a
    fold of the arm (the elbow's), rounding decides whether it exists, and ``fold`` (N,):
    the case is on a fold (the arm's, or the UR family's shoulder cylinder: then every
    slot is on it, ``_shoulder_fold``), so that rounding may leave it without a
    solution. For completeness: ``required`` (N, K) the in-limit
    reference slots clear of the limits, ``copies`` (N,) how often a vector may be listed,
    ``clear`` (N,) the original clear of the limits, ``loose`` (N, n) the matching
    tolerance of "one" (None for "all"), ``unambiguous`` (N,) with "one": the start makes
    the original the nearest configuration (``_unambiguous``; None for "all")."""
    ref_q, ref_valid = np.asarray(ref.q, float), np.asarray(ref.valid, bool)
    wrist = (cases.wrist_offset <= SINGULAR_FAMILY_TOL) | np.asarray(ref.wrist_singular, bool)
    shoulder = (cases.shoulder_distance <= SINGULAR_FAMILY_TOL) | np.asarray(
        ref.shoulder_singular, bool
    )
    # the fold offsets of the originals and of the valid reference slots, in one pass
    both = np.concatenate([cases.q[:, None], ref_q], axis=1)
    use = np.concatenate([~np.isnan(cases.q).any(axis=1)[:, None], ref_valid], axis=1)
    offsets = _fold_offsets(robot, both, use)
    boundary = offsets[:, 0] <= SINGULAR_FAMILY_TOL
    ref_offset = offsets[:, 1:]
    near_wrist = ~wrist & (cases.wrist_offset <= WRIST_NEAR_BAND)
    tol = _family_tolerances(robot, jtol, wrist, shoulder, boundary)
    with np.errstate(divide="ignore"):
        widened = np.minimum(jtol[3] / np.sin(cases.wrist_offset[near_wrist]), WRIST_FLIP_GAP)
    for j in family_joints(robot)[0]:
        tol[near_wrist, j] = np.maximum(tol[near_wrist, j], widened)
    _widen_wrist_at_the_fold(robot, jtol, tol, boundary, wrist, cases.wrist_offset)
    double_root = boundary | (ref_offset <= DOUBLE_ROOT_BAND).any(axis=1)
    on_boundary = ref_offset <= SINGULAR_FAMILY_TOL
    # the reference's copy of an original on the fold is on it too, whatever rounding made
    # of its double root: the acos of a cosine 8e-15 from 1 is 1.3e-7 (seen on the UR3e)
    on_boundary |= boundary[:, None] & _same_configuration(robot, ref_q, cases.q, tol)
    # the UR family's q1 double root (P on the shoulder cylinder) is a fold of every branch
    fold = boundary | (shoulder & _shoulder_fold(robot))
    required = ref_valid & np.asarray(ref.within_limits, bool)
    required &= _clear_of_limits(robot, ref_q)  # at a limit: optional
    # "one" asks which configuration a (numerical) solver converged to: a row that reaches
    # the pose within the tolerances is that configuration's within ONE_ORIGINAL_FACTOR x
    # jtol (its joints are only as exact as its pose), still far below the gap between
    # distinct configurations
    one = solutions == "one"
    return SimpleNamespace(
        wrist=wrist,
        shoulder=shoulder,
        boundary=boundary,
        on_boundary=on_boundary,
        fold=fold,
        double_root=double_root,
        is_family=wrist | shoulder | boundary | near_wrist,
        tol=tol,
        family=_FAMILY_NAMES[wrist.astype(int) + 2 * shoulder + 4 * boundary],
        required=required,
        copies=_allowed_copies(wrist, shoulder, double_root),
        clear=_clear_of_limits(robot, cases.q),
        loose=np.maximum(tol, ONE_ORIGINAL_FACTOR * jtol) if one else None,
        unambiguous=(
            _unambiguous(robot, cases.q, ref_q, ref_valid, tol, near_radius, cases.wrist_offset)
            if one
            else None
        ),
    )


def _same_configuration(robot, ref_q, q0, tol) -> np.ndarray:
    """Which reference slots ``ref_q`` (N, K, n) are the original ``q0`` (N, n)'s
    configuration: every joint within ``tol`` (N, n). (N, K) bool, False for NaN slots."""
    with np.errstate(invalid="ignore"):
        d = joint_diff(ref_q, q0[:, None, :], robot.revolute)
        return (d <= tol[:, None, :]).all(axis=2)


def _shoulder_fold(robot) -> bool:
    """Whether the shoulder singularity is a fold of every configuration: the UR family's
    q1 double root, P on the cylinder about axis 1 inside which no pose is reached (its
    offset, ``cases.shoulder_distance``, a few ulps: rounding decides whether q1 exists).
    A spherical wrist's W on axis 1 leaves q1 free instead (a family, not a fold)."""
    return robot_geometry(robot).kind is IkClass.PARALLEL


def _completeness(robot, cases, ref, a, f) -> SimpleNamespace:
    """Checks 1 and 3 for the cases with a joint vector: vectorized over the cases with at
    most PAD_SOLUTIONS solutions, case by case for the (hostile) ones with more (``f`` the
    cases' ``_judging``). Returns ``missing`` (N, K), ``duplicates``, ``original_missing``,
    ``original_error`` (N, 2) and ``unreachable_with`` (N,)."""
    N = len(cases)
    ref_q = np.asarray(ref.q, float)
    required = f.required
    found = np.ones(required.shape, dtype=bool)
    orig = np.ones(N, dtype=bool)
    where = np.full(N, -1)
    duplicates = np.zeros(N, dtype=int)
    has_q, count = a.has_q, a.count
    small = np.flatnonzero(has_q & (count <= PAD_SOLUTIONS))
    groups = [small] + [np.array([i]) for i in np.flatnonzero(has_q & (count > PAD_SOLUTIONS))]
    for sel in groups:
        orig[sel], where[sel], found[sel], duplicates[sel] = _case_checks(
            sel,
            a.starts,
            count,
            a.S,
            a.reaches,
            cases.q,
            ref_q,
            required,
            f.tol,
            f.is_family,
            f.copies,
            robot.revolute,
            f.loose,
        )
    original_error = np.full((N, 2), np.nan)
    hit = has_q & orig
    original_error[hit] = np.stack([a.e_t[where[hit]], a.e_r[where[hit]]], axis=1)
    return SimpleNamespace(
        missing=required & ~found & has_q[:, None],
        duplicates=duplicates,
        original_missing=has_q & ~orig & f.clear,
        original_error=original_error,
        unreachable_with=a.ok & ~cases.reachable & (count > 0),
    )


def _notes(robot, cases, ref, a, f, c, jtol, strict) -> tuple[np.ndarray, np.ndarray]:
    """What rounding decides: notes (``NOTE_*`` bits, (N,) int) and the noted missing
    slots (N, K); not failures unless ``strict`` (then ``c``'s counters keep them; else
    they are taken out of ``c`` here). Only a configuration whose existence rounding
    decides: not one whose arm solution the IK returned, nor one of a pose the IK showed
    reachable on the boundary (``_rounding_decides``)."""
    N = len(cases)
    decided, original_decided = _rounding_decides(
        robot,
        a.has_q,
        f.on_boundary,
        f.shoulder & _shoulder_fold(robot),
        np.asarray(ref.valid, bool),
        f.boundary,
        a.starts,
        a.count,
        a.S,
        a.reaches,
        cases.q,
        np.asarray(ref.q, float),
        f.tol,
        jtol,
    )
    notes = np.zeros(N, dtype=int)
    noted_missing = c.missing & decided
    empty = a.has_q & (a.count == 0) & f.fold
    notes[empty] |= NOTE_NO_SOLUTION
    original_noted = c.original_missing & f.fold & original_decided
    notes[original_noted & ~empty] |= NOTE_ORIGINAL
    notes[noted_missing.any(axis=1) & ~empty] |= NOTE_DOUBLE_ROOT
    barely = c.unreachable_with & (_per_case(a.owner, ~a.reaches, N) == 0)
    notes[barely] |= NOTE_BARELY_UNREACHABLE
    if not strict:
        c.original_missing = c.original_missing & ~original_noted
        c.missing = c.missing & ~noted_missing
        c.unreachable_with = c.unreachable_with & ~barely
    return notes, noted_missing


def _solved(robot, cases, ref, a, f, c, notes, strict, solutions, near_radius):
    """One reaching row per pose: what every mode reports, what "one" requires. Returns
    ``solved``, ``required_pose``, ``unsolved``, ``chosen`` (N,), and with "one" moves
    completeness to information (``absent`` (N, K), ``original_absent`` (N,); ``c`` and
    ``notes`` changed in place), the original required only with a start near it."""
    N = len(cases)
    ref_q, ref_valid = np.asarray(ref.q, float), np.asarray(ref.valid, bool)
    solved = _per_case(a.owner, a.reaches, N) > 0
    required_pose = cases.reachable & (f.required.any(axis=1) | f.clear)
    if not strict:
        required_pose &= solved | ~f.fold  # on the boundary to rounding: none is right too
    out = SimpleNamespace(
        solved=solved,
        required_pose=required_pose,
        unsolved=required_pose & a.ok & ~solved,
        chosen=_chosen_slots(
            solved, a.owner, a.reaches, a.S, ref_q, ref_valid,
            f.tol if f.loose is None else f.loose, robot,
        ),
        absent=np.zeros_like(c.missing),
        original_absent=np.zeros(N, dtype=bool),
        original_expected=cases.reachable & f.clear,
    )
    if solutions == "one":  # completeness is information; the original only with a start
        out.absent, c.missing = c.missing, np.zeros_like(c.missing)
        notes &= ~NOTE_DOUBLE_ROOT
        wanted = f.unambiguous
        if not near_radius:
            notes &= ~NOTE_ORIGINAL
        out.original_absent = c.original_missing & ~wanted
        out.original_expected = out.original_expected & wanted
        c.original_missing = c.original_missing & wanted
    return out


def _unambiguous(robot, q0, ref_q, ref_valid, tol, radius: float, wrist_offset) -> np.ndarray:
    """Per case (N,) bool: no reference configuration other than the original (farther
    than ``tol`` (N, n) in some joint) lies within ``2 * radius`` of it in every joint, so a
    start within ``radius`` of the original is nearer to it than to any other. Where the
    wrist singularity is within ``2 * radius`` of q5 (``wrist_offset`` (N,)), q4 and q6
    are not compared: a start across the singularity may pick either wrist branch, and
    near it q4, q6 of neighbouring configurations are far apart however close the rest.
    All False for ``radius`` 0."""
    if not radius:
        return np.zeros(len(q0), dtype=bool)
    with np.errstate(invalid="ignore"):
        d = joint_diff(ref_q, q0[:, None, :], robot.revolute)  # (N, K, n)
        same = (d <= tol[:, None, :]).all(axis=2)
        reach = np.where(
            (np.asarray(wrist_offset) <= 2 * radius)[:, None, None]
            & np.isin(np.arange(robot.n), (3, 5)),
            0.0,
            d,
        )
        close = (reach <= 2 * radius).all(axis=2)
    return ~(ref_valid & ~same & close).any(axis=1)


def _chosen_slots(solved, owner, reaches, S, ref_q, ref_valid, tol, robot) -> np.ndarray:
    """Per case (N,) int, the reference slot that the first reaching row of the case matches
    (same joint matching and families as the checks; -1 when none reaches or none matches).
    ``ref_q`` (N, K, n), ``ref_valid`` (N, K); the others as in ``run_checks``."""
    N = len(solved)
    chosen = np.full(N, -1)
    if not solved.any() or ref_q.shape[1] == 0:
        return chosen
    cases = np.flatnonzero(solved)
    first_row = np.full(N, -1)
    hit = np.flatnonzero(reaches)
    owners, at = np.unique(owner[hit], return_index=True)  # owner ascends: earliest row
    first_row[owners] = hit[at]
    padded = np.where(ref_valid[cases][..., None], ref_q[cases], np.nan)
    local = np.arange(len(cases))
    matched, slot = _matches(
        S[first_row[cases]],
        local,
        padded,
        tol[cases],
        ref_valid[cases],
        np.ones(len(cases), dtype=bool),  # the reference slots all reach
        robot.revolute,
    )
    chosen[cases[matched]] = slot[matched]
    return chosen


# ---------------------------------------------------------------- checking during the run

#: Calls answered before verify checks them as a batch, while the worker computes the
#: next ones (``_StreamingChecks``; ~8 ms a batch, ~1 ms of it numpy's per-batch overhead).
#: Towards the end the batches shrink to the calls still to come, so that little is left
#: to check after the last call.
CHECK_BATCH = 512


def _cases_slice(obj, s: slice, n_cases: int):
    """A copy of ``obj`` (``Cases``, reference ``Solutions``: a dataclass or a namespace)
    with every per-case array attribute (first axis ``n_cases``) cut to the cases ``s``."""
    names = [f.name for f in fields(obj)] if is_dataclass(obj) else list(vars(obj))
    cut = {}
    for name in names:
        v = getattr(obj, name)
        if isinstance(v, np.ndarray) and v.ndim and len(v) == n_cases:
            cut[name] = v[s]
    return replace(obj, **cut) if is_dataclass(obj) else SimpleNamespace(**{**vars(obj), **cut})


#: Rows per case ``_JoinedChecks`` reserves at most before they come (a 6-DOF arm has at
#: most 16 configurations).
ROOM_PER_CASE = 16


class _JoinedChecks:
    """The ``Checks`` of consecutive case ranges, joined as each range's comes in: every
    field is per case or per solution, so the whole is each field's concatenation, with
    ``owner`` (a case index) shifted by the range's first case.

    Each field goes into a buffer as its part comes (during the run, batch by batch)
    instead of one concatenation after the last call: a run's fields are ~8 MB, and the
    first touch of that much fresh memory (its page faults) cost 2-5 ms at the end of
    every run. The result is what ``np.concatenate`` of the parts gives: the same values
    and shapes, the dtype promoted as it promotes (a longer string dtype of a later part
    included). ``checks`` gives views of the filled rows.
    """

    def __init__(self, n_cases: int) -> None:
        self.n_cases = n_cases
        self.buffers: dict[str, np.ndarray] = {}
        self.rows: dict[str, int] = {}
        self.parts = 0

    def add(self, first: int, part: Checks) -> None:
        """Append ``part``, the ``Checks`` of the cases ``first ..`` (the next range)."""
        cases = len(part.status)
        for f in fields(Checks):
            a = getattr(part, f.name)
            self._append(f.name, a + first if f.name == "owner" else a, cases)
        self.parts += 1

    def _append(self, name: str, a: np.ndarray, cases: int) -> None:
        buf, used = self.buffers.get(name), self.rows.get(name, 0)
        need = used + len(a)
        if buf is None:
            # room for every case at this part's rows per case (exact for per-case fields),
            # at most ROOM_PER_CASE a case ahead (an IK answering thousands of rows in its
            # first batch must not reserve GB: the buffers grow as needed)
            per_case = min(-(-len(a) // max(cases, 1)), ROOM_PER_CASE)
            room = max(need, per_case * self.n_cases)
            buf = np.empty((room, *a.shape[1:]), a.dtype)
        elif need > len(buf) or np.result_type(buf, a) != buf.dtype:
            room = len(buf) if need <= len(buf) else need + need // 2  # (copies: O(rows))
            bigger = np.empty((room, *buf.shape[1:]), np.result_type(buf, a))
            bigger[:used] = buf[:used]
            buf = bigger
        buf[used:need] = a
        self.buffers[name], self.rows[name] = buf, need

    def checks(self) -> Checks:
        """Every part added so far as one ``Checks``."""
        return Checks(**{f.name: self.buffers[f.name][: self.rows[f.name]] for f in fields(Checks)})


class _StreamingChecks:
    """``run_checks`` on the calls answered so far, batch by batch, during the run.

    Every check is per case, so checking consecutive ranges of cases and concatenating
    gives exactly the ``Checks`` of one ``run_checks`` over all the cases (the report is
    the same to the last digit). ``update`` is ``TargetSession.run``'s ``on_outcomes``;
    ``finish`` checks what is left and joins.
    """

    def __init__(
        self,
        robot,
        cases: Cases,
        ref,
        tol_translation: float,
        tol_rotation: float,
        strict: bool = False,
        solutions: str = "all",
        near_radius: float = 0.0,
        judging: SimpleNamespace | None = None,
    ):
        self.args = (robot, cases, ref, tol_translation, tol_rotation)
        self.strict = strict
        self.mode = (solutions, near_radius)
        if judging is None:  # (``judging``: these arguments' ``_judging``, from the case cache)
            jtol = joint_tolerance(robot, tol_translation, tol_rotation)
            judging = _judging(robot, cases, ref, jtol, solutions, near_radius)
        self.judging = judging
        self.joined = _JoinedChecks(len(cases))
        self.done = 0  # cases checked
        self.seconds = 0.0  # spent checking during the run

    def _check(self, end: int, outcomes) -> None:
        robot, cases, ref, tol_t, tol_r = self.args
        s, N = slice(self.done, end), len(cases)
        part = run_checks(
            robot,
            _cases_slice(cases, s, N),
            _cases_slice(ref, s, N),
            outcomes[s],
            tol_t,
            tol_r,
            self.strict,
            *self.mode,
            judging=_cases_slice(self.judging, s, N),
        )
        self.joined.add(self.done, part)
        self.done = end

    def update(self, done: int, outcomes) -> None:
        """Check the answered cases up to ``done`` once a batch of them is unchecked (a
        smaller one when fewer calls remain)."""
        if done - self.done >= min(CHECK_BATCH, len(outcomes) - done):
            t0 = time.perf_counter()
            self._check(done, outcomes)
            self.seconds += time.perf_counter() - t0

    def finish(self, outcomes) -> Checks:
        """The ``Checks`` of every case, ``outcomes`` (N,) the run's."""
        if self.done < len(outcomes) or not self.joined.parts:
            self._check(len(outcomes), outcomes)
        return self.joined.checks()
