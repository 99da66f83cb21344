"""The reference IK: every solution of a 6-DOF arm with a spherical wrist.

Decoupling, as in the course notes (cookbook steps 1-5), on the canonical chain
``T = B J1 L1 ... J6 L6`` (``Robot.chain``):

1-3. The wrist centre W: ``W_world = T [w_tcp, 1]`` (``wrist.spherical_wrist``),
     ``p = B^-1 W`` (eq. (28)-(29)).
4.   The arm position problem, eq. (30): q1..q3 with ``J1 L1 J2 L2 J3 w_arm = p``
     (``arm_ik``: up to 4 solutions, any a, d, alpha, R-R-R or R-R-P).
5.   The wrist orientation problem, eq. (34): q4..q6 with
     ``Rz(q4) rot(L4) Rz(q5) rot(L5) Rz(q6) = rot(F3)^T rot(T) rot(L6)^T``
     (``wrist_ik``: 2 solutions for each arm solution).

Every candidate is pushed through the forward kinematics; those that miss the
pose by more than ``ACCEPT_TRANSLATION`` / ``ACCEPT_ROTATION`` after a Newton
polish are dropped (they are spurious roots), so every returned solution
reaches the pose to 1e-9 m and 1e-9 rad. Solutions that agree on every joint
within ``DUPLICATE_TOL`` (modulo 2 pi) are one.

Three evaluation paths give the same answer (``tests/test_reference_fast.py``,
``tests/test_quartic_fast.py``):
``fast_ik`` for the common industrial geometry (axis 2 perpendicular to axis 1,
axes 2 and 3 parallel, an orthogonal wrist: PUMA, KUKA, ABB...), closed forms in
cache-sized chunks; ``quartic_fast`` for general arms (Pieper's quartic) with an
orthogonal wrist, the same wrist, names and FK check after ``arm_ik``'s solutions;
and the general path here for every other supported arm (and for the few poses the
fast paths hand back: an FK error above 1e-13, a tie or repeat in the names, a
singular family, a double root).

Flags (per pose): ``wrist`` when, for some solution, axes 4 and 6 are within
``SINGULAR_FLAG_TOL`` of alignment; ``shoulder`` when W is within
``SINGULAR_FLAG_TOL`` m of axis 1; ``boundary`` when two branches of the arm
merged into one (a double root: arm stretched or folded, or W on the
shoulder-offset cylinder). Near-singular poses still get their complete, exact
solution sets.

Singular families, each listed by one representative chosen with the limits:

* **Wrist** (axes 4 and 6 aligned, below ``wrist_ik.WRIST_FAMILY_TOL``: only
  q4 + c q6 is fixed): the q4 closest to 0 for which q4 and q6 (modulo 2 pi)
  are both inside their limits, ``joint_limits.FAMILY_LIMIT_MARGIN`` inside a
  limit it had to be moved to; if no member has both inside, the q4 closest to
  0 inside q4's limits (q4 = 0 when they contain it). ``wrist_ik.family_split``.
* **Shoulder** (W within ``SHOULDER_FAMILY_TOL`` of axis 1: q1 is free, q2 and
  q3 do not depend on it, the wrist does): per slot (arm solution x wrist
  branch), the q1 closest (modulo 2 pi) to the arm solver's natural one (the
  atan2 of W's rounding-level offset from the axis) among candidates for which
  the wrist has a solution and every joint is inside the limits; if none has
  all inside, the closest for which the wrist has a solution (a wrist that is
  not orthogonal reaches an orientation only for some q1); else the natural
  q1. Candidates: the natural q1, its nearest value ``FAMILY_LIMIT_MARGIN``
  inside the q1 limits, and ``SHOULDER_CANDIDATES`` evenly spaced values.
  ``_shoulder_family``. Slots that land on one joint vector are merged.

A pose's solutions never depend on the other poses of its batch (no operation
whose rounding of one row depends on the number of rows, e.g. a BLAS gemm over
the poses: ``arm_ik.rows_times``).

Poses are checked: a rotation off orthonormal by more than 1e-6, a reflection,
a last row other than 0 0 0 1, NaN or a wrong shape raise ``IkcheckError``; a
rotation off by more than ``PROJECT_TOL`` is replaced by the nearest rotation.

Configuration names, the same geometric meaning on every robot (``config``,
e.g. ``"front up noflip"``):

* **front / back** (shoulder, lefty/righty): front when the wrist centre lies on
  the side of axis 1 that the unit vector ``n`` points to, ``(W - O1) . n >= 0``;
  ``n`` is the common normal of axes 1 and 2 pointing from axis 1 towards
  axis 2 (when they are skew or parallel, e.g. the shoulder offset of a KUKA or
  ABB arm: front = W on the shoulder's side), or ``z1 x z2`` when the axes
  intersect (PUMA). O1 is any point of axis 1.
* **up / down** (elbow): up when the elbow point E lies above the line from the
  shoulder point S to W, seen in the plane normal to axis 2 (in which joint 2
  swings the upper arm; all three points are projected onto it), "above"
  meaning towards ``z_up``: axis 1's direction, oriented so that its world z
  component is >= 0. S is the point of axis 2 nearest to axis 1, E the point of
  axis 3 nearest to axis 2 (if parallel, nearest to S). If the line S-W is
  along ``z_up`` (no above), up when the arm bends positively about axis 3:
  ``((E - S) x (W - E)) . z3 > 0``. For a prismatic joint 3 (Stanford) the two
  arm solutions of one shoulder are the slide reaching towards W and away from
  it (through the back): up when ``(W - E) . z3 >= 0``.
* **noflip / flip** (wrist): noflip when axis 6 is turned from axis 4 positively
  about axis 5, ``(z4 x z6) . z5 >= 0`` (on a PUMA 560: q5 >= 0).

If two solutions of one pose that are not 2 pi turns of each other would get the
same name (possible for general arms, whose 4 arm solutions need not be two
shoulder x two elbow), the later one gets a suffix ``#2``, ``#3``...
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from ..errors import IkcheckError
from ..model import products
from ..model.angles import TWO_PI, highest_turn, lowest_turn, turn_range
from ..model.kinematics import (
    chain_end,
    fk,
    fk_frames,
    matrix_to_axis_angle,
    nearest_rotation,
    pose_error,
    rigid_defects,
)
from ..model.products import dot, matmul, matmuls, matvec, norm, vecmat
from ..tolerances import DUPLICATE_TOL, POSE_ORTHONORMAL_TOL, SINGULAR_FAMILY_TOL
from .arm import ArmModel, ArmSolutions, arm_model, foot_on_z, rows_times, solve_arm
from .fast import CHUNK, FastModel, fast_model, solve_fast
from .fk_check import fk_errors
from .geometry import IkClass, robot_geometry, spherical_wrist
from .limits import (
    LIMIT_TOL,
    limit_kinds,
    representative,
    representatives,
    shrunk,
    wrap_angle,
)
from .parallel import CONFIG_NAMES as PARALLEL_NAMES
from .parallel import candidates as parallel_candidates
from .parallel import config_codes as parallel_codes
from .parallel_fast import ParallelFastModel, parallel_fast_model, solve_parallel_fast
from .quartic_fast import QuarticFastModel, quartic_fast_model, solve_quartic_finish
from .solutions import Solutions, reasons
from .wrist import WRIST_FAMILY_TOL, WristModel, solve_wrist, wrist_model

__all__ = ["Solutions", "solve"]

#: Every returned solution reaches the pose within these (m, rad). Real roots
#: polish to ~1e-15; spurious candidates (eigenvalues near but off the unit
#: circle, clamped discriminants outside the workspace) miss by far more.
ACCEPT_TRANSLATION = 1e-9
ACCEPT_ROTATION = 1e-9
#: Candidates with a larger FK error get full 6-joint Newton steps (the closed
#: forms leave ~1e-15; only near-double roots and near-singular poses need it).
POLISH_TRIGGER = 1e-13
#: Full-chain Newton iterations for those candidates.
FULL_POLISH_ITERATIONS = 3
#: A pose's W within this distance (m) of axis 1, or axes 4 and 6 within this
#: angle (rad) of alignment, is flagged singular: verify then judges by family
#: (docs/verify.md); the solutions returned are still complete and exact. The 1e-12
#: slack keeps a sampled |q5| of exactly 1e-7 flagged despite rounding.
SINGULAR_FLAG_TOL = SINGULAR_FAMILY_TOL + 1e-12
#: W within this distance of axis 1 (relative to the arm size, m) is on it: q1 is free
#: and chosen by ``_shoulder_family``. Any q1 then moves W by at most twice this
#: (2e-12 m on a 1 m arm), which the polish and the 1e-9 acceptance absorb; the
#: exactly singular sampled poses are within ~1e-13 m, the near-singular ones 1e-9 m.
SHOULDER_FAMILY_TOL = 1e-12
#: Evenly spaced q1 tried at the shoulder singularity (besides the natural q1 and its
#: nearest in-limit value), for the wrist's reachability and the other joints' limits.
SHOULDER_CANDIDATES = 360
#: Shoulder-singular poses searched at once (memory: ~100 kB of candidates per pose).
SHOULDER_CHUNK = 256

#: A pose rotation off orthonormal by more than this (but within POSE_ORTHONORMAL_TOL)
#: is replaced by the nearest rotation; below it the input is a rotation to rounding
#: (FK output is orthonormal to ~1e-16), and every solution reaches it within 1e-9.
PROJECT_TOL = 1e-12


@dataclass(frozen=True)
class _Model:
    w_tcp: np.ndarray
    arm: ArmModel
    wrist: WristModel
    names: dict
    fast: FastModel | None
    quartic: QuarticFastModel | None


@lru_cache(maxsize=32)
def _model(robot) -> _Model:
    """Per-robot constants, computed once per robot (a Robot is immutable and hashed by
    value, so equal robots share them)."""
    sw = spherical_wrist(robot)
    if not sw.ok or sw.w_arm is None or sw.w_tcp is None:
        raise IkcheckError(sw.message)
    arm = arm_model(robot, sw.w_arm)
    model = _Model(
        w_tcp=sw.w_tcp,
        arm=arm,
        wrist=wrist_model(robot),
        names=_name_constants(robot),
        fast=None,
        quartic=None,
    )
    return _Model(
        **{
            **model.__dict__,
            "fast": fast_model(robot, model),
            "quartic": quartic_fast_model(robot, model),
        }
    )


def _as_poses(T) -> np.ndarray:
    try:
        T = np.asarray(T, dtype=float)
    except (TypeError, ValueError):
        raise IkcheckError("pose: expected a 4x4 matrix or an array of shape (N, 4, 4)") from None
    if T.ndim == 2:
        T = T[None]
    if T.ndim != 3 or T.shape[1:] != (4, 4):
        raise IkcheckError(f"pose: expected shape (4, 4) or (N, 4, 4), got {T.shape}")
    if not np.isfinite(T).all():
        raise IkcheckError("pose: contains NaN or infinite values")
    dev, last, det = rigid_defects(T)
    bad = (last > POSE_ORTHONORMAL_TOL) | (dev > POSE_ORTHONORMAL_TOL)
    if bad.any():
        k = int(np.argmax(bad))
        raise IkcheckError(
            f"pose {k}: expected a rigid transform (rotation orthonormal to "
            f"{POSE_ORTHONORMAL_TOL:g}, last row 0 0 0 1), found R R^T off identity by "
            f"{dev[k]:.3g} and the last row off by {last[k]:.3g}"
        )
    fix = np.nonzero(dev > PROJECT_TOL)[0]
    if (det <= 0).any():
        k = int(np.argmax(det <= 0))
        raise IkcheckError(f"pose {k}: rotation has determinant {det[k]:.3g} (a reflection)")
    if fix.size or (last > 0).any():
        T = T.copy()
        T[:, 3] = (0.0, 0.0, 0.0, 1.0)
    if fix.size:  # nearest rotation (polar factor), so every solution can reach it exactly
        T[fix, :3, :3] = nearest_rotation(T[fix, :3, :3])
    return T


def solve(robot, T, *, all_turns: bool = False) -> Solutions:
    """Every IK solution of pose(s) ``T`` for ``robot`` (module docstring).

    Parameters
    ----------
    robot : Robot
        A 6-joint robot with a spherical wrist; others raise ``IkcheckError``.
    T : array, shape (4, 4) or (N, 4, 4)
        TCP poses in the world frame, metres. (4, 4) is N = 1.
    all_turns : bool
        Also list every other 2 pi shift of a revolute joint that stays inside
        the limits, as extra slots (same configuration name).

    Returns
    -------
    Solutions
    """
    # one pose in the compiled kernel (its program is built on the first one: a batch,
    # which the program declines, does not build it)
    if not all_turns and kernel.ENABLED and np.ndim(T) == 2:
        program = small.pose_program(robot)
        if program is not None:
            sol = program.solve(T)
            if sol is not None:
                return sol
    geo = robot_geometry(robot)
    if not all_turns and _has_fast_path(robot, geo):
        shape = np.shape(T)
        if len(shape) == 2 or (len(shape) == 3 and 0 < shape[0] <= small.SMALL_BATCH):
            sol = small.solve_small(robot, geo.kind is IkClass.PARALLEL, T)
            if sol is not None:
                sol.method = geo.kind.value
                return sol
    if geo.kind is IkClass.SPHERICAL_WRIST:
        model = _model(robot)
        T = _as_poses(T)
        if model.fast is not None:
            sol = _solve_fast_path(robot, model, model.fast, T)
        elif model.quartic is not None:
            sol = _solve_quartic_path(robot, model, model.quartic, T)
        else:
            sol = _solve_general_chunked(robot, model, T)
    elif geo.kind is IkClass.PARALLEL:
        T = _as_poses(T)
        pfm = _parallel_fast_model(robot)
        if pfm is not None:
            sol = _solve_parallel_fast_path(robot, geo, pfm, T)
        else:
            sol = _chunked(lambda rows: _solve_parallel(robot, geo, rows), T)
    elif geo.kind is IkClass.GENERAL:
        T = _as_poses(T)
        sol = _solve_general_6r(robot, T)
    else:  # named as verify names it (verification.run.check_verifiable)
        raise IkcheckError(f"{robot.name}: cannot solve IK for this robot: {geo.message}")
    if all_turns:
        sol = _add_turns(robot, sol)
    sol = _compact(sol)
    sol.method = geo.kind.value
    return sol


def _has_fast_path(robot, geo) -> bool:
    """Whether ``robot`` has closed forms in ``fast`` or ``parallel_fast`` (per robot)."""
    if geo.kind is IkClass.SPHERICAL_WRIST:
        return _model(robot).fast is not None
    return geo.kind is IkClass.PARALLEL and _parallel_fast_model(robot) is not None


#: Poses per call of the general path: its (N, 8, ...) temporaries then stay mostly in
#: cache (measured: ~20 % faster than one call on 40,000 poses).
GENERAL_CHUNK = 4096


def _solve_general_chunked(robot, model: _Model, T: np.ndarray) -> Solutions:
    """``_solve_general`` over cache-sized chunks of poses, concatenated."""
    return _chunked(lambda rows: _solve_general(robot, model, rows), T)


def _chunked(solver, T: np.ndarray) -> Solutions:
    """``solver(T_chunk) -> Solutions`` over cache-sized chunks of poses, concatenated."""
    if T.shape[0] <= GENERAL_CHUNK:
        return solver(T)
    parts = [
        solver(T[s : s + GENERAL_CHUNK])
        for s in range(0, T.shape[0], GENERAL_CHUNK)  # chunks for the cache, not poses
    ]
    return Solutions(
        **{
            name: np.concatenate([getattr(p, name) for p in parts])
            for name in Solutions.__dataclass_fields__
            if name != "method"
        }
    )


def _solve_general(
    robot, model: _Model, T: np.ndarray, arm: ArmSolutions | None = None
) -> Solutions:
    """The general path (any supported geometry): 8 slots per pose, not compacted.
    ``arm``: the poses' ``solve_arm`` when already at hand (it depends on each pose alone)."""
    N = T.shape[0]
    _, _, prismatic = robot.chain
    n = robot.n
    R_T = T[:, :3, :3]
    p = _wrist_centre(robot, model, T)
    if arm is None:
        arm = solve_arm(model.arm, p)
    q123 = np.nan_to_num(arm.q)  # (N, 4, 3)
    q, okw, sin_t = _arm_and_wrist(robot, model, R_T, q123)  # (N, 4, 2, n)
    shoulder = np.nonzero(arm.axis1_distance <= SHOULDER_FAMILY_TOL * model.arm.scale)[0]
    # W on axis 1: q1 chosen for the wrist and the limits (rare). Chunks bound the memory
    # of the candidate search (~100 kB per pose), they are not a loop over poses.
    for start in range(0, shoulder.size, SHOULDER_CHUNK):
        rows = shoulder[start : start + SHOULDER_CHUNK]
        q[rows], okw[rows], sin_t[rows] = _shoulder_family(
            robot, model, R_T[rows], q123[rows], arm.ok[rows]
        )
    q = q.reshape(N, 8, n)
    ok = (arm.ok[:, :, None] & okw).reshape(N, 8)
    sin_t = sin_t.reshape(N, 8)
    family = sin_t < WRIST_FAMILY_TOL  # (N, 8)

    q, t_err, r_err, valid = _polished(robot, T, q, ok)

    revolute = ~prismatic
    q = np.where(revolute, wrap_angle(q), q)
    valid, merged = _dedupe(q, valid, revolute)
    on_axis = arm.axis1_distance <= SINGULAR_FLAG_TOL
    # Merged duplicates are a boundary unless they are the wrist or shoulder family.
    boundary = arm.boundary | ((merged & ~family).any(-1) & ~on_axis)

    q, within = representatives(robot, q)
    code = _names(robot, model, p, q, family)
    config = np.where(valid, CONFIG_NAMES[code], "")
    repeat = np.nonzero(_names_repeat(code, valid))[0]
    if repeat.size:
        config[repeat] = _disambiguate(config[repeat], valid[repeat], code[repeat])

    reachable = valid.any(-1)
    arm_reaches = arm.ok.any(-1)
    reason = reasons(reachable, arm_reaches)
    wrist_sing = (valid & (sin_t <= SINGULAR_FLAG_TOL) & model.wrist.can_be_singular).any(-1)
    return Solutions(
        q=np.where(valid[..., None], q, np.nan),
        valid=valid,
        within_limits=within & valid,
        config=config,
        translation_error=np.where(valid, t_err, np.nan),
        rotation_error=np.where(valid, r_err, np.nan),
        reachable=reachable,
        reason=reason,
        wrist_singular=wrist_sing,
        shoulder_singular=on_axis & reachable,
        boundary=boundary & reachable,
    )


def _wrist_centre(robot, model: _Model, T: np.ndarray) -> np.ndarray:
    """p = B^-1 W (eq. (28)-(29)), (N, 3), for poses T (N, 4, 4): W = T [w_tcp, 1]."""
    B = robot.chain[0]
    W = matvec(T[:, :3, :3], model.w_tcp) + T[:, :3, 3]
    return rows_times(W - B[:3, 3], B[:3, :3])  # row by row (batch-independent)


def _solve_quartic_path(robot, model: _Model, qfm: QuarticFastModel, T: np.ndarray) -> Solutions:
    """The quartic path (``quartic_fast``) for the poses it covers, the general path for
    the rest (``quartic_fallback``)."""
    p = _wrist_centre(robot, model, T)
    # Chunks of CHUNK poses (the arm's temporaries are (n, 4): they stay in cache).
    arm = _concat_arms(
        [solve_arm(model.arm, p[s : s + CHUNK]) for s in range(0, max(len(p), 1), CHUNK)]
    )
    # as solve_arm gave it, for the poses handed on (_valid_first moves slots in place)
    given = replace(arm, q=arm.q.copy(), ok=arm.ok.copy(), trig=None)
    # The arm solutions that exist first (stable): the poses kept below then have their
    # valid slots first (each existing arm solution gives two valid slots there), so the
    # slot order is _compact's of the general path's, at the cost of (N, 4, 3) moves.
    moved = _valid_first(arm.ok, {"q": arm.q, "ok": arm.ok, "trig": arm.trig})
    arm.q, arm.ok, arm.trig = moved["q"], moved["ok"], moved["trig"]
    res = solve_quartic_finish(qfm, T, p, arm)
    valid = res["ok"] & (res["t_err"] <= ACCEPT_TRANSLATION) & (res["r_err"] <= ACCEPT_ROTATION)
    reachable = valid.any(-1)
    sin_t = res["sin_t"] = np.repeat(res["sin_t"], 2, axis=1)
    fallback = quartic_fallback(robot, model, arm, res, sin_t, valid)
    q, t_err, r_err, code = res["q"], res["t_err"], res["r_err"], res["code"]
    config = CONFIG_NAMES[code]
    repeat = np.nonzero(_names_repeat(code, valid) & ~fallback)[0]
    if repeat.size:  # distinct solutions with one name: #2, #3 (the general path's rule)
        near = _near_duplicates(q[repeat], valid[repeat], robot.revolute)
        fallback[repeat[near]] = True
        keep = repeat[~near]
        config[keep] = _disambiguate(config[keep], valid[keep], code[keep])
    wrist_sing = (valid & (sin_t <= SINGULAR_FLAG_TOL) & model.wrist.can_be_singular).any(-1)
    on_axis = arm.axis1_distance <= SINGULAR_FLAG_TOL
    flags = (wrist_sing, on_axis & reachable, arm.boundary & reachable)
    return _fast_solutions(
        T,
        q,
        valid,
        res["within"],
        config,
        t_err,
        r_err,
        flags,
        fallback,
        lambda rows: _chunked(
            lambda r: _solve_general(robot, model, T[r], _arm_rows(given, r)), rows
        ),
    )


def _arm_rows(arm: ArmSolutions, rows) -> ArmSolutions:
    """The poses ``rows`` (indices) of ``arm``, a new ``ArmSolutions``."""
    return ArmSolutions(
        **{k: _rows(getattr(arm, k), rows) for k in ArmSolutions.__dataclass_fields__}
    )


def _rows(a, rows):
    return None if a is None else a[rows]


#: The quartic path's fallback guards (``quartic_fast`` module docstring): an FK error
#: above this fraction of POLISH_TRIGGER (the general path polishes above POLISH_TRIGGER;
#: the two evaluations of the error differ by ~1e-16); sin(theta) of the wrist within
#: SIN_T_GUARD of the family bound or of the singular flag's; a wrist joint within
#: LIMIT_GUARD (rad) of a limit bound (LIMIT_TOL outside the limit), q4 and q6 within
#: LIMIT_GUARD + SPLIT_GUARD / sin(theta): near the wrist singularity only q4 + -q6 is
#: well defined, each of them carries the rounding of M's entries (~1e-16) / sin(theta)
#: (2e-4 rad at sin(theta) = 1e-12), and the two evaluations round M differently.
POLISH_MARGIN = 0.5
SIN_T_GUARD = 1e-14
LIMIT_GUARD = 1e-12
SPLIT_GUARD = 1e-13


def quartic_fallback(robot, model: _Model, arm, res: dict, sin_t, valid) -> np.ndarray:
    """(N,) the poses of ``solve_quartic_finish``'s result ``res`` that the general path
    solves: those whose listing it decides by a rule the finishing does not apply, or
    where the two evaluations could round to different decisions."""
    ok = res["ok"]
    trigger = POLISH_MARGIN * POLISH_TRIGGER
    off = ok & ((res["t_err"] > trigger) | (res["r_err"] > trigger))
    off |= ok & (sin_t < WRIST_FAMILY_TOL + SIN_T_GUARD)
    off |= ok & (np.abs(sin_t - SINGULAR_FLAG_TOL) <= SIN_T_GUARD)
    q = res["q"]
    for j, kind in enumerate(limit_kinds(robot)[3:], start=3):
        if kind != "none":
            split = SPLIT_GUARD / np.maximum(sin_t, WRIST_FAMILY_TOL)  # smaller: handed on
            guard = LIMIT_GUARD if j == 4 else LIMIT_GUARD + split
            for bound in (robot.lower[j] - LIMIT_TOL, robot.upper[j] + LIMIT_TOL):
                # modulo 2 pi: the in-limit turn of the joint changes there too
                off |= ok & (np.abs(wrap_angle(q[..., j] - bound)) <= guard)
    return (
        off.any(-1)
        | res["tie"]
        | arm.near_double
        | (arm.axis1_distance <= SHOULDER_FAMILY_TOL * model.arm.scale)
        | (arm.ok.any(-1) & ~valid.any(-1))
    )


def _near_duplicates(q: np.ndarray, valid: np.ndarray, revolute: np.ndarray) -> np.ndarray:
    """(R,) rows of ``q`` (R, K, n) with two valid slots within twice DUPLICATE_TOL (the
    general path's ``_dedupe`` would merge them, or decide by rounding). Prefiltered on
    joint 5 and all pairs of slots at once, as ``_dedupe``."""
    i, j = _slot_pairs(q.shape[1])
    near = valid[:, i] & valid[:, j]
    near &= np.abs(wrap_angle(q[:, i, 4] - q[:, j, 4])) <= 2 * DUPLICATE_TOL
    rows, pairs = np.nonzero(near)
    d = q[rows, i[pairs]] - q[rows, j[pairs]]
    d = np.where(revolute, wrap_angle(d), d)
    out = np.zeros(len(q), bool)
    out[rows[(np.abs(d) <= 2 * DUPLICATE_TOL).all(-1)]] = True
    return out


def _concat_arms(parts: list) -> ArmSolutions:
    """One ``ArmSolutions`` of chunks' (concatenated along the poses)."""
    if len(parts) == 1:
        return parts[0]
    fields = ArmSolutions.__dataclass_fields__
    return ArmSolutions(
        **{
            k: None
            if getattr(parts[0], k) is None
            else np.concatenate([getattr(a, k) for a in parts])
            for k in fields
        }
    )


@lru_cache(maxsize=32)
def _parallel_fast_model(robot) -> ParallelFastModel | None:
    """The UR fast path's constants (None when it does not cover the robot), per robot."""
    return parallel_fast_model(robot, robot_geometry(robot).parallel)


def _solve_parallel_fast_path(robot, geo, pfm: ParallelFastModel, T: np.ndarray) -> Solutions:
    """``parallel_fast`` for the poses it covers, ``_solve_parallel`` for the rest (the
    poses near a double root or a singularity, whose flags and merges it decides)."""
    res = solve_parallel_fast(pfm, T)
    valid = res["ok"] & (res["t_err"] <= ACCEPT_TRANSLATION) & (res["r_err"] <= ACCEPT_ROTATION)
    reachable = valid.any(-1)
    fallback = res["fallback"] | _names_repeat(res["code"], valid) | ~reachable
    # valid slots first here, on the numbers (cheaper than on the names in _compact)
    res["valid"] = valid
    res = _valid_first(
        valid, {k: res[k] for k in ("q", "t_err", "r_err", "code", "within", "valid")}
    )
    q, t_err, r_err, code = res["q"], res["t_err"], res["r_err"], res["code"]
    valid, within = res["valid"], res["within"]
    no = np.zeros(T.shape[0], bool)  # kept poses are away from every singularity
    flags = (no, no.copy(), no.copy())
    return _fast_solutions(
        T,
        q,
        valid,
        within,
        PARALLEL_NAMES[code],
        t_err,
        r_err,
        flags,
        fallback,
        lambda rows: _chunked(lambda r: _solve_parallel(robot, geo, r), T[rows]),
    )


def _fast_solutions(T, q, valid, within, config, t_err, r_err, flags, fallback, slow):
    """A fast path's ``Solutions``, the poses ``fallback`` (N,) bool replaced by
    ``slow(rows)``'s (rows: their indices). q (N, K, n), valid/within/t_err/r_err (N, K),
    config (N, K) names, flags the (wrist, shoulder, boundary) (N,) bool; empty slots set
    to NaN / "" in place."""
    empty = ~valid
    if empty.any():  # in place: most batches have no empty slot
        q[empty] = np.nan
        t_err[empty] = np.nan
        r_err[empty] = np.nan
        config[empty] = ""
        within &= valid
    reachable = valid.any(-1)
    sol = Solutions(
        q=q,
        valid=valid,
        within_limits=within,
        config=config,
        translation_error=t_err,
        rotation_error=r_err,
        reachable=reachable,
        reason=reasons(reachable),
        wrist_singular=flags[0],
        shoulder_singular=flags[1],
        boundary=flags[2],
    )
    if fallback.any():
        rows = np.nonzero(fallback)[0]
        sub = slow(rows)
        for name in sol.__dataclass_fields__.keys() - {"method"}:
            getattr(sol, name)[rows] = getattr(sub, name)
    return sol


def _polished(robot, T, q, ok):
    """Candidates ``q`` (N, K, n) of poses ``T`` (N, 4, 4), ``ok`` (N, K) the computed ones:
    each FK-checked, polished by Newton when off by more than ``POLISH_TRIGGER``, and kept
    (``valid``) within ``ACCEPT_*``. Returns ``(q, t_err, r_err, valid)`` (m, rad); ``q`` is
    updated in place."""
    t_err, r_err = _errors(robot, T, q, ok)
    need = ok & ((t_err > POLISH_TRIGGER) | (r_err > POLISH_TRIGGER))
    if need.any():
        idx = np.nonzero(need)
        q[idx] = _polish_full(robot, T[idx[0]], q[idx])
        t_err[idx], r_err[idx] = pose_error(T[idx[0]], fk(robot, q[idx]))
    valid = ok & (t_err <= ACCEPT_TRANSLATION) & (r_err <= ACCEPT_ROTATION)
    return q, t_err, r_err, valid


def _solve_parallel(robot, geo, T: np.ndarray) -> Solutions:
    """The UR-family closed form (``parallel``): 8 slots per pose, not compacted.

    Candidates are FK-checked, polished and merged as on the spherical-wrist path.
    Flags: ``wrist`` when axis 6 is within ``SINGULAR_FLAG_TOL`` (rad) of parallel to
    axes 2-4 for a solution; ``shoulder`` when P is within ``SINGULAR_FLAG_TOL`` m of
    the cylinder of the q1 double root (or q1 is free); ``boundary`` when the arm is
    within ``SINGULAR_FLAG_TOL`` m of stretched or folded (the q3 double root).
    """
    _, _, prismatic = robot.chain
    c = parallel_candidates(robot, geo.parallel, T)
    q, ok, sin_t = c["q"], c["ok"], c["sin_t"]
    family = sin_t < WRIST_FAMILY_TOL
    q, t_err, r_err, valid = _polished(robot, T, q, ok)
    revolute = ~prismatic
    q = wrap_angle(q)
    found = valid
    valid, _ = _dedupe(q, valid, revolute)
    q, within = representatives(robot, q)
    code = parallel_codes(robot, geo.parallel, c["P0"], q, family)
    config = np.where(valid, PARALLEL_NAMES[code], "")
    repeat = np.nonzero(_names_repeat(code, valid))[0]
    if repeat.size:
        config[repeat] = _disambiguate(config[repeat], valid[repeat])
    reachable = valid.any(-1)
    # reason codes of parallel.candidates: 1 out of reach, 2 orientation
    reason = reasons(reachable, arm_reaches=c["reason"] == 2)
    wrist = (found & (sin_t <= SINGULAR_FLAG_TOL)).any(-1)
    shoulder = (found & (np.abs(c["shoulder_offset"]) <= SINGULAR_FLAG_TOL)).any(-1) | c["q1_free"]
    boundary = (found & (np.abs(c["elbow_slack"]) <= SINGULAR_FLAG_TOL)).any(-1)
    return Solutions(
        q=np.where(valid[..., None], q, np.nan),
        valid=valid,
        within_limits=within & valid,
        config=config,
        translation_error=np.where(valid, t_err, np.nan),
        rotation_error=np.where(valid, r_err, np.nan),
        reachable=reachable,
        reason=reason,
        wrist_singular=wrist & reachable,
        shoulder_singular=shoulder & reachable,
        boundary=boundary & reachable,
    )


def _solve_general_6r(robot, T: np.ndarray) -> Solutions:
    """The general 6R path (``general.solve_general``): up to 16 slots per pose.

    Names are the slot index ``"#1"``, ``"#2"``... of the general solver's stable order;
    no singular family is flagged.
    """
    try:
        from .general import solve_general  # type: ignore[import-not-found]
    except ImportError:
        raise IkcheckError(f"{robot.name}: general 6R solver not available") from None
    q, valid = solve_general(robot, T)
    q = np.array(q, dtype=float)
    valid = np.array(valid, dtype=bool)
    N, K, _ = q.shape
    t_err, r_err = _errors(robot, T, np.nan_to_num(q), valid)
    q, within = representatives(robot, np.nan_to_num(q))
    names = np.array([f"#{k + 1}" for k in range(K)], dtype=object)
    reachable = valid.any(-1)
    return Solutions(
        q=np.where(valid[..., None], q, np.nan),
        valid=valid,
        within_limits=within & valid,
        config=np.where(valid, names[None, :], ""),
        translation_error=np.where(valid, t_err, np.nan),
        rotation_error=np.where(valid, r_err, np.nan),
        reachable=reachable,
        reason=reasons(reachable),
        wrist_singular=np.zeros(N, bool),
        shoulder_singular=np.zeros(N, bool),
        boundary=np.zeros(N, bool),
    )


def _arm_and_wrist(robot, model: _Model, R_T: np.ndarray, q123: np.ndarray):
    """The wrist solutions of arm solutions ``q123`` (N, ..., 3) for pose rotations
    ``R_T`` (N, 3, 3): ``(q (N, ..., 2, n), ok (N, ..., 2), sin_theta (N, ..., 2))``."""
    _, L, _ = robot.chain
    R3 = _arm_rotation(robot, q123)  # rot(F3), (N, ..., 3, 3)
    R_Tb = R_T.reshape(R_T.shape[:1] + (1,) * (q123.ndim - 2) + (3, 3))
    M = matmuls(np.swapaxes(R3, -1, -2), R_Tb, L[5][:3, :3].T)
    qw, okw, sin_t = solve_wrist(model.wrist, M)  # (N, ..., 2, 3)
    arm = np.broadcast_to(q123[..., None, :], qw.shape)
    sin2 = np.broadcast_to(sin_t[..., None], okw.shape)
    return np.concatenate([arm, qw], -1), okw.copy(), sin2.copy()


def _shoulder_family(robot, model: _Model, R_T, q123, arm_ok):
    """Wrist solutions at the shoulder singularity, q1 chosen per slot (module docstring).

    W on axis 1: q2, q3 do not depend on q1, the wrist does. For each arm slot's
    "natural" q1 (``q123[..., 0]``, from ``arm_ik``) and each wrist branch, the
    q1 kept is the candidate closest to it (modulo 2 pi) whose solution exists
    and lies inside every limit; failing that, the closest whose wrist exists;
    failing that, the natural q1. Candidates: the natural q1 and its nearest value
    ``FAMILY_LIMIT_MARGIN`` inside the q1 limits, then, only for the slots these
    leave without the best outcome they could have (a wrist; every joint inside
    unless q2 or q3 is out), ``SHOULDER_CANDIDATES`` evenly spaced q1.
    ``R_T`` (F, 3, 3), ``q123`` (F, 4, 3), ``arm_ok`` (F, 4); returns
    ``(q (F, 4, 2, n), ok (F, 4, 2), sin_theta (F, 4, 2))``.
    """
    natural = q123[..., 0]
    lo, hi = shrunk(float(robot.lower[0]), float(robot.upper[0]))
    # The in-limit value nearest the natural one: its 2 pi shift into the limits, or the
    # nearer (angularly) of the two limits.
    if np.isfinite(lo):
        turned = lowest_turn(natural, lo)
    elif np.isfinite(hi):
        turned = highest_turn(natural, hi)
    else:
        turned = natural
    with np.errstate(invalid="ignore"):  # an infinite limit is never the nearer one
        to_lo = np.nan_to_num(np.abs(wrap_angle(natural - lo)), nan=np.inf)
        to_hi = np.nan_to_num(np.abs(wrap_angle(natural - hi)), nan=np.inf)
    nearest = np.where(turned <= hi, turned, np.where(to_lo <= to_hi, lo, hi))
    first = _q1_candidates(robot, model, R_T, q123, np.stack([natural, nearest], -1))
    q, okw, sin_t = _pick(*first)
    # Slots that a q1 elsewhere might improve: no wrist yet, or no in-limit member yet
    # though q2 and q3 (fixed in the family) are inside their limits.
    kinds = limit_kinds(robot)
    arm_inside = np.ones(natural.shape, bool)
    for j in (1, 2):
        _, arm_inside = representative(
            kinds[j], robot.lower[j], robot.upper[j], q123[..., j], arm_inside
        )
    best = first[3].min(2)  # (F, 4, 2)
    improvable = ((best >= 2 * TIER) | ((best >= TIER) & arm_inside[..., None])) & arm_ok[..., None]
    more = np.nonzero(improvable.any((1, 2)))[0]
    if more.size:
        grid = -np.pi + TWO_PI * (np.arange(SHOULDER_CANDIDATES) + 0.5) / SHOULDER_CANDIDATES
        cand = np.broadcast_to(grid, (more.size, 4, grid.size))
        rest = _q1_candidates(robot, model, R_T[more], q123[more], cand)
        both = [np.concatenate([a[more], b], 2) for a, b in zip(first, rest)]
        q[more], okw[more], sin_t[more] = _pick(*both)  # first candidates win ties
    return q, okw & arm_ok[..., None], sin_t


#: Score of a shoulder candidate: TIER x (0: wrist and every joint inside the limits,
#: 1: wrist only, 2: no wrist) + its distance from the natural q1 (rad, at most pi).
TIER = 10.0


def _q1_candidates(robot, model: _Model, R_T, q123, cand):
    """The solutions of candidate q1 ``cand`` (F, 4, C) with the arm's q2, q3 and their
    scores: ``(q (F, 4, C, 2, n), ok, sin_theta, score)``, the last three (F, 4, C, 2)."""
    F, _, C = cand.shape
    q123c = np.broadcast_to(q123[:, :, None, :], (F, 4, C, 3)).copy()
    q123c[..., 0] = cand
    q, okw, sin_t = _arm_and_wrist(robot, model, R_T, q123c)
    _, within = representatives(robot, np.where(robot.revolute, wrap_angle(q), q))
    tier = np.where(okw & within, 0.0, np.where(okw, 1.0, 2.0))
    dist = np.abs(wrap_angle(cand - q123[:, :, None, 0]))[..., None]  # (F, 4, C, 1)
    return q, okw, sin_t, TIER * tier + dist


def _pick(q, okw, sin_t, score):
    """Per slot and wrist branch, the candidate of lowest score (the first on ties)."""
    pick = np.argmin(score, axis=2)[:, :, None, :]  # (F, 4, 1, 2)
    return (
        np.take_along_axis(q, pick[..., None], 2)[:, :, 0],
        np.take_along_axis(okw, pick, 2)[:, :, 0],
        np.take_along_axis(sin_t, pick, 2)[:, :, 0],
    )


def _solve_fast_path(robot, model: _Model, fast: FastModel, T: np.ndarray) -> Solutions:
    """``fast_ik`` for the poses it covers, the general path for the rest."""
    res = solve_fast(fast, T)
    ok, t_err, r_err, q = res["ok"], res["t_err"], res["r_err"], res["q"]
    valid = ok & (t_err <= ACCEPT_TRANSLATION) & (r_err <= ACCEPT_ROTATION)
    code = res["code"]
    within = res["within"]
    sin_t = res["sin_t"]
    # The singular families whose representative depends on the limits (W on axis 1; a
    # wrist family with a joint out of limits at q4 = 0) are the general path's (rare).
    fallback = (
        res["fallback"]
        | _names_repeat(code, valid)
        | (res["axis1"] <= SHOULDER_FAMILY_TOL * model.arm.scale)
    )
    wrist_family = sin_t < WRIST_FAMILY_TOL
    if wrist_family.any():
        fallback |= (valid & ~within & np.repeat(wrist_family, 2, axis=1)).any(-1)
    reachable = valid.any(-1)
    wrist_sing = (valid & np.repeat(sin_t <= SINGULAR_FLAG_TOL, 2, axis=1)).any(-1)
    on_axis = res["axis1"] <= SINGULAR_FLAG_TOL
    flags = (wrist_sing, on_axis & reachable, res["boundary"] & reachable)
    return _fast_solutions(
        T,
        q,
        valid,
        within,
        CONFIG_NAMES[code],
        t_err,
        r_err,
        flags,
        fallback,
        lambda rows: _solve_general(robot, model, T[rows]),
    )


#: Configuration names by code 4 * back + 2 * down + flip (fast path).
CONFIG_NAMES = np.array(
    [f"{s} {e} {w}" for s in ("front", "back") for e in ("up", "down") for w in ("noflip", "flip")],
    dtype=object,
)
_POPCOUNT = np.array([bin(i).count("1") for i in range(256)], np.int8)


def _names_repeat(code: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """(N,) whether two valid slots of a pose share a name code."""
    bits = np.where(valid, np.left_shift(1, code.astype(np.int16)), 0).astype(np.uint8)
    mask = np.bitwise_or.reduce(bits, axis=1)
    return _POPCOUNT[mask] < valid.sum(1)


# ---------------------------------------------------------------- pieces


def _arm_rotation(robot, q123: np.ndarray) -> np.ndarray:
    """rot(B J1 L1 J2 L2 J3 L3), shape (..., 3, 3), for arm joints (..., 3)."""
    F3 = chain_end(robot, q123.reshape(-1, 3), 3)
    return F3[:, :3, :3].reshape(*q123.shape[:-1], 3, 3)


def _errors(robot, T, q, ok):
    """FK errors of the candidates, (N, K) each, NaN where not ok."""
    N, K, n = q.shape
    t_err = np.full((N, K), np.nan)
    r_err = np.full((N, K), np.nan)
    idx = np.nonzero(ok)
    if idx[0].size:
        t_err[idx], r_err[idx] = fk_errors(robot, T[idx[0]], q[idx])
    return t_err, r_err


def _polish_full(robot, T: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Damped Newton steps on the full pose: ``T`` (M, 4, 4), ``q`` (M, n)."""
    _, _, prismatic = robot.chain
    for _ in range(FULL_POLISH_ITERATIONS):
        F = fk_frames(robot, q)  # (M, n+1, 4, 4)
        tcp = F[:, -1]
        z = F[:, :-1, :3, 2]
        o = F[:, :-1, :3, 3]
        Jv = np.where(prismatic[None, :, None], z, np.cross(z, tcp[:, None, :3, 3] - o))
        Jw = np.where(prismatic[None, :, None], 0.0, z)
        J = np.concatenate([Jv, Jw], -1).swapaxes(-1, -2)  # (M, 6, n)
        axis, angle = matrix_to_axis_angle(
            matmul(T[:, :3, :3], np.swapaxes(tcp[:, :3, :3], -1, -2))
        )
        res = np.concatenate([T[:, :3, 3] - tcp[:, :3, 3], axis * angle[:, None]], -1)
        JtJ = matmul(np.swapaxes(J, -1, -2), J)
        lam = 1e-14 * np.trace(JtJ, axis1=-2, axis2=-1) + 1e-300
        JtJ = JtJ + lam[:, None, None] * np.eye(q.shape[1])
        q = q + products.solve(JtJ, np.einsum("mji,mj->mi", J, res))
    return q


def _same(qa: np.ndarray, qb: np.ndarray, revolute: np.ndarray) -> np.ndarray:
    """Joint vectors equal within DUPLICATE_TOL, revolute joints modulo 2 pi; (..., n) -> (...)."""
    d = qa - qb
    d = np.where(revolute, wrap_angle(d), d)
    return (np.abs(d) <= DUPLICATE_TOL).all(-1)


def _dedupe(q, valid, revolute):
    """Drop later slots equal to an earlier valid one. Returns (valid, merged (N, K))."""
    valid = valid.copy()
    merged = np.zeros_like(valid)
    N, K = valid.shape
    i, j = _slot_pairs(K)  # (P,) each: every pair of slots i < j
    # Prefilter on joint 5 (distinct solutions almost always differ there), then
    # compare whole joint vectors only for the pairs that pass: all pairs at once.
    near = valid[:, i] & valid[:, j]
    near &= np.abs(wrap_angle(q[:, i, 4] - q[:, j, 4])) <= DUPLICATE_TOL
    rows, pairs = np.nonzero(near)
    if not rows.size:  # the common case: no two valid slots are close
        return valid, merged
    same = np.zeros((N, K, K), bool)  # same[:, i, j]: slots i < j are equal
    same[rows, i[pairs], j[pairs]] = _same(q[rows, i[pairs]], q[rows, j[pairs]], revolute)
    for jj in range(1, K):  # a loop over the 8 slots, not over poses: an earlier slot
        # only counts if it was not dropped itself
        dup = (valid[:, :jj] & same[:, :jj, jj]).any(1) & valid[:, jj]
        merged[:, jj] = dup
        valid[:, jj] &= ~dup
    return valid, merged


@lru_cache(maxsize=8)
def _slot_pairs(K: int):
    """The pairs of slots ``i < j`` among ``K``: two (P,) index arrays."""
    return np.triu_indices(K, 1)


def _add_turns(robot, sol: Solutions) -> Solutions:
    """Extra slots for the other in-limit 2 pi shifts of each solution."""
    lo, hi = robot.lower, robot.upper
    revolute = robot.revolute
    q = np.nan_to_num(sol.q)
    kmin, kmax = turn_range(q, lo - LIMIT_TOL, hi + LIMIT_TOL)
    kmin, kmax = np.where(revolute, kmin, 0.0), np.where(revolute, kmax, 0.0)
    kmin = np.where(np.isfinite(kmin), kmin, 0.0)
    kmax = np.where(np.isfinite(kmax), kmax, 0.0)
    kmax = np.maximum(kmax, kmin)  # out-of-limit joints keep their single value
    span = (kmax - kmin).astype(int)
    sel = sol.valid
    counts = span[sel].max(0) + 1 if sel.any() else np.ones(q.shape[-1], int)
    grids = np.meshgrid(*[np.arange(c) for c in counts], indexing="ij")
    offs = np.stack([g.ravel() for g in grids], -1)  # (G, n)
    G = offs.shape[0]
    k = kmin[:, :, None, :] + offs[None, None]  # (N, K, G, n)
    inside = (k <= kmax[:, :, None, :]).all(-1) & sel[:, :, None]
    # k counts turns from the representative q itself (k = 0 is q). An out-of-limit
    # solution is kept once, unchanged, in its slot g = 0.
    is_base = (offs == 0).all(-1)
    within = sol.within_limits[:, :, None]
    keep = np.where(within, inside, is_base & sel[:, :, None])
    qn = q[:, :, None, :] + TWO_PI * k * revolute
    qn = np.where(within[..., None], qn, q[:, :, None, :])
    N, K = sol.valid.shape

    def rep(a):
        return np.broadcast_to(a[:, :, None], (N, K, G)).reshape(N, K * G)

    return Solutions(
        q=np.where(keep[..., None], qn, np.nan).reshape(N, K * G, q.shape[-1]),
        valid=keep.reshape(N, K * G),
        within_limits=(keep & within).reshape(N, K * G),
        config=np.where(keep, np.broadcast_to(sol.config[:, :, None], (N, K, G)), "").reshape(
            N, K * G
        ),
        translation_error=np.where(
            keep, rep(sol.translation_error).reshape(N, K, G), np.nan
        ).reshape(N, K * G),
        rotation_error=np.where(keep, rep(sol.rotation_error).reshape(N, K, G), np.nan).reshape(
            N, K * G
        ),
        reachable=sol.reachable,
        reason=sol.reason,
        wrist_singular=sol.wrist_singular,
        shoulder_singular=sol.shoulder_singular,
        boundary=sol.boundary,
    )


def _compact(sol: Solutions) -> Solutions:
    """Valid slots first (stable order), trimmed to the largest count but kept at
    8 slots when there are 8 or more (K = 8 for every plain call). Only the rows
    with an empty slot before a full one are reordered."""
    valid = sol.valid
    K = valid.shape[1]
    keep = max(1, int(valid.sum(1).max(initial=0)))
    keep = min(K, max(keep, 8)) if K >= 8 else K
    fields = ("q", "valid", "within_limits", "config", "translation_error", "rotation_error")
    arrays = _valid_first(valid, {name: getattr(sol, name) for name in fields})
    arrays = {name: a[:, :keep] for name, a in arrays.items()}
    return Solutions(
        **arrays,
        reachable=sol.reachable,
        reason=sol.reason,
        wrist_singular=sol.wrist_singular,
        shoulder_singular=sol.shoulder_singular,
        boundary=sol.boundary,
    )


def _valid_first(valid: np.ndarray, arrays: dict) -> dict:
    """Reorder the slots of ``arrays`` (each (N, K, ...)) so that the ``valid`` (N, K) ones
    come first, in their order; in place where the arrays are contiguous. Only the rows
    with an empty slot before a full one move."""
    N, K = valid.shape
    rows = np.nonzero((~valid[:, :-1] & valid[:, 1:]).any(1))[0] if K > 1 else np.zeros(0, int)
    if not rows.size:
        return arrays
    order = np.argsort(~valid[rows], axis=1, kind="stable")
    # one gather of whole slots (a slot's joints move together) per array
    src = (rows[:, None] * K + order).ravel()
    dst = (rows[:, None] * K + np.arange(K)).ravel()
    out = {}
    for name, a in arrays.items():
        a = np.ascontiguousarray(a)  # so that the reshape below is a view
        flat = a.reshape(N * K, -1)
        flat[dst] = flat[src]
        out[name] = a
    return out


# ---------------------------------------------------------------- configuration names


def _name_constants(robot) -> dict:
    """Constant vectors of the name definitions (module docstring), per robot.

    Frames: ``f1`` = where joint 2 acts seen from after J1 (``L1``), ``f2`` the
    same for joint 3 (``L2``). n (3,) in the frame after J1; S (3,) in the frame
    after J1; E (3,) in the frame after J2.
    """
    B, L, _ = robot.chain
    R1, t1 = L[0][:3, :3], L[0][:3, 3]
    d2 = R1[:, 2]
    n = np.cross([0.0, 0.0, 1.0], d2)
    _, s = foot_on_z(t1, d2)
    S1 = t1 + s * d2  # shoulder point, frame after J1
    if norm(n) < 1e-12:  # axes 1, 2 parallel: from axis 1 towards axis 2
        n = np.array([t1[0], t1[1], 0.0])
    else:
        n = n / norm(n)
        gap = dot(S1[:2], n[:2])
        if abs(gap) > 1e-9:
            n = n * np.sign(gap)
    nn = norm(n)
    n = n / nn if nn > 0 else np.array([1.0, 0.0, 0.0])
    # S in the frame where joint 2 acts is (0, 0, s); axis 3 there (after Rz(q2)): t2 + l R2 e3.
    R2, t2 = L[1][:3, :3], L[1][:3, 3]
    d3 = R2[:, 2]
    if abs(d3[2]) > 1 - 1e-12:  # axis 3 parallel to axis 2: foot of the perpendicular from S
        lam = -dot(t2 - np.array([0.0, 0.0, s]), d3)
    else:
        _, lam = foot_on_z(t2, d3)
    E2 = t2 + lam * d3
    up_sign = 1.0 if B[2, 2] >= 0 else -1.0
    return {"n": n, "S1": S1, "E2": E2, "up": up_sign, "s": s}


def _names(robot, model: _Model, p, q, family) -> np.ndarray:
    """Configuration name codes (N, K) from the geometry of each solution:
    ``4 * back + 2 * down + flip``, indices of ``CONFIG_NAMES``."""
    B, L, prismatic = robot.chain
    c = model.names
    q1 = q[..., 0]
    c1, s1 = np.cos(q1), np.sin(q1)
    if prismatic[0]:
        c1, s1 = np.ones_like(q1), np.zeros_like(q1)
    P = p[:, None, :]  # W in frame B, (N, 1, 3)

    def rz(v, c_, s_):  # Rz applied to a constant or batched vector
        return np.stack(
            [
                c_ * v[..., 0] - s_ * v[..., 1],
                s_ * v[..., 0] + c_ * v[..., 1],
                np.broadcast_to(v[..., 2], c_.shape),
            ],
            -1,
        )

    n = rz(c["n"], c1, s1)
    front = np.einsum("...i,...i->...", P, n) >= 0
    S = rz(c["S1"], c1, s1)
    # E: frame after J1 = L1 Rz(q2) E2
    q2 = q[..., 1]
    E_local = vecmat(rz(c["E2"], np.cos(q2), np.sin(q2)), L[0][:3, :3].T) + L[0][:3, 3]
    E = rz(E_local, c1, s1)
    # Work in the plane in which joint 2 swings the upper arm (normal z2): there the
    # two elbow solutions of an arm whose axes 2, 3 are parallel are mirror images
    # across the line S-W, so exactly one is above it.
    z2 = rz(L[0][:3, 2], c1, s1)

    def planar(v):
        return v - np.einsum("...i,...i->...", v, z2)[..., None] * z2

    sw = planar(P - S)
    se = planar(E - S)
    up_vec = planar(np.broadcast_to([0.0, 0.0, c["up"]], z2.shape))
    u = sw / np.maximum(np.linalg.norm(sw, axis=-1, keepdims=True), 1e-300)
    dot = np.einsum
    h = dot("...i,...i->...", up_vec, se) - dot("...i,...i->...", u, up_vec) * dot(
        "...i,...i->...", u, se
    )
    # Tie: the bend about axis 3. z3 in frame B = Rz(q1) R1 Rz(q2) R2 e3.
    z3_local = vecmat(rz(L[1][:3, 2], np.cos(q2), np.sin(q2)), L[0][:3, :3].T)
    z3 = rz(z3_local, c1, s1)
    bend = np.einsum("...i,...i->...", np.cross(se, P - E), z3)
    tie = np.abs(h) <= 1e-9 * max(1.0, float(np.abs(L[:3, :3, 3]).max()))
    up = np.where(tie, bend > 0, h > 0)
    if prismatic[2]:  # a sliding joint 3: up when the slide extends towards W
        up = np.einsum("...i,...i->...", P - E, z3) >= 0
    # Wrist: (z4 x z6) . z5 in the frame where joint 4 acts.
    q4, q5 = q[..., 3], q[..., 4]
    A, Bm = model.wrist.A, model.wrist.Bm
    z5 = rz(A[:, 2], np.cos(q4), np.sin(q4))
    z6 = rz(vecmat(rz(Bm[:, 2], np.cos(q5), np.sin(q5)), A.T), np.cos(q4), np.sin(q4))
    # (e3 x z6) . z5; at the wrist singularity (axes 4, 6 aligned) it is 0: noflip.
    flip = ((z5[..., 1] * z6[..., 0] - z5[..., 0] * z6[..., 1]) < 0) & ~family
    return (4 * ~front + 2 * ~up + flip).astype(np.int8)


def _disambiguate(config: np.ndarray, valid: np.ndarray, keys=None) -> np.ndarray:
    """Suffix ``#2``, ``#3``... to later solutions of a pose that repeat a name.
    ``keys``: equal exactly where the names are (their codes: cheaper to compare than
    strings), or None for the names themselves."""
    orig = config if keys is None else keys
    config = config.copy()
    K = config.shape[1]
    for j in range(1, K):
        count = np.ones(config.shape[0], int)
        for i in range(j):
            count += valid[:, i] & valid[:, j] & (orig[:, i] == orig[:, j])
        rename = count > 1
        if rename.any():
            config[rename, j] = config[rename, j] + np.char.add(
                " #", count[rename].astype(str)
            ).astype(object)
    return config


# The small-batch path builds on this module (its models, solvers and constants).
from . import kernel, small  # noqa: E402
