"""Seeded test cases for ``verify``: joint vectors by sign quadrant, hard cases, unreachable poses.

The course notes' methodology (docs/verify.md): represent every one of the 2^n
sign "quadrants" of the joint space that the limits allow, with the same number
of samples each, and add deliberate hard cases:

* special values: joints exactly at 0 and +-pi/2 where the limits allow (as
  OpenRAVE's IKFast self-test does; q5 = 0 puts a PUMA-like wrist exactly in
  its singularity);
* the wrist singularity (axes 4 and 6 aligned), exactly and 1e-9 / 1e-6 rad
  from it, with the singular q5 found from the geometry, not assumed to be 0;
* the shoulder singularity (wrist centre W on axis 1), exactly and 1e-9 m off,
  where the arm has one;
* the workspace boundary (arm stretched or folded: the arm's position
  Jacobian loses rank), exactly (``BOUNDARY_FACTOR`` times as many cases as the
  other groups) and 1e-6 rad from it;
* joints at their limits and 1e-6 inside;
* poses that no joint vector reaches even ignoring limits: W beyond the arm's
  reach, W on axis 1 where a shoulder offset keeps it off the axis, and
  orientations the arm cannot take (where it has such), each one confirmed by
  the reference solver, and kept only when every pose within
  ``UNREACHABLE_MARGIN`` of it is unreachable too (so that no rounding, and no
  tolerance of the tested IK, can place it inside).

Everything comes from one ``np.random.default_rng(seed)`` drawn in a fixed
order, and the searches for singular configurations are deterministic, so the
same seed gives the same cases bit for bit. The exact boundary cases beyond the
first ``samples`` come from a second stream, a child of the same seed
(``_extra_rng``), so that every other case is the one the seed gave before they
were added. Everything is SI (m, rad).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from ..model.angles import TWO_PI, lowest_turn, wrap_angle
from ..model.kinematics import chain_walk, fk, make_transform, quat_to_matrix
from ..model.products import det3, dot, lstsq2, vecmat
from ..solver.geometry import IkClass, robot_geometry, wrist_extremes
from ..solver.parallel import planar_measure, shoulder_offset

__all__ = [
    "Cases",
    "KINDS",
    "allowed_quadrants",
    "arm_singular_measure",
    "build_cases",
    "quadrant_signs",
    "sampling_ranges",
    "shoulder_distance",
    "wrist_fold_offset",
    "wrist_fold_q5",
    "wrist_singular_offset",
    "wrist_singular_q5",
]

#: Offsets (rad) from the singular q5 of the wrist cases: exact, then two that the
#: notes' methodology calls "near" (1e-9 is judged by family, 1e-6 is not).
WRIST_OFFSETS = (0.0, 1e-9, 1e-6)
#: Distance (m) of W from axis 1 in the near-shoulder cases.
SHOULDER_NEAR = 1e-9
#: Offset (rad, or m for a prismatic joint 3) from the stretched/folded arm in the
#: near-boundary cases. Twice this (the gap between the two elbow branches) stays
#: above the duplicate tolerance (1e-6), so a correct IK returns two distinct vectors.
BOUNDARY_NEAR = 1e-6
#: How far inside a limit (rad or m) the near-limit cases are.
LIMIT_NEAR = 1e-6
#: A configuration search has converged when W is this close (m, relative to the
#: robot's size) to axis 1, or the arm Jacobian measure is this close to 0.
SEARCH_TOL = 1e-12
#: Iterations of the (Gauss-)Newton searches; both converge in well under 30.
SEARCH_ITERATIONS = 60
#: A search row stops when its step (rad or m) is below this: Newton's last step is the
#: size of the error before it, so the root is then exact to rounding.
STEP_TOL = 1e-13
#: A shoulder search still this far from axis 1 (relative to the robot's size) after
#: STALL_ITERATIONS steps converges (slowly) to a distance that is not 0: an arm with a
#: shoulder offset, whose W never meets axis 1. Gauss-Newton from a start that does reach
#: the axis is well within 1e-3 by then.
STALL_ITERATIONS = 15
STALL_DISTANCE = 1e-3
#: A random orientation is tried this many times per wanted orientation-unreachable pose,
#: and at most MAX_ORIENTATION_TRIES times in all (an arm that cannot take some
#: orientations misses a sizeable share of random ones).
ORIENTATION_TRIES = 20
MAX_ORIENTATION_TRIES = 1000
#: An unreachable probe is kept only if it stays unreachable when W moves by this
#: (times the robot's size, m) along each world axis, or the TCP turns by this (rad)
#: about each: far beyond any tolerance, so answering it is a real defect.
UNREACHABLE_MARGIN = 1e-3
#: Starts of the shoulder-singularity and boundary searches (converged ones are reused
#: with repetition, the joints they do not fix drawn afresh for each case).
SHOULDER_STARTS = 64
BOUNDARY_STARTS = 32
#: The exact boundary cases are this many times ``samples``. There rounding decides whether
#: the pose is reached, and an IK that decides it branch by branch (each shoulder its own
#: reach test, from its own intermediate quantities: roboticstoolbox's ``ikine_a``) may
#: return one shoulder's merged elbow and not the other's, a failure (docs/verify.md), at
#: a few per cent of these cases (3-11 % for ``ikine_a``, mean 6.8 %). With p = 0.068 per
#: case, 100 cases miss it with probability 0.932^100 = 9e-4 (p = 0.085: 1.4e-4), 10 cases
#: with 0.49: the verdict must not depend on the seed. Each case is one call, and only
#: these cases can hide it: a wrist fold has one configuration on it, the other hard kinds
#: none.
BOUNDARY_FACTOR = 10

#: Case kinds, in the order the cases are built and reported.
KINDS = (
    "quadrant",
    "special values (0, +-pi/2)",
    "wrist singular",
    "wrist 1e-9 rad",
    "wrist 1e-6 rad",
    "shoulder singular",
    "shoulder 1e-9 m",
    "boundary",
    "boundary 1e-6",
    "at limits",
    "near limits",
    "wrist fold",
    "wrist fold 1e-6 rad",
    "beyond reach",
    "W on axis 1, unreachable",
    "orientation unreachable",
)


@dataclass(frozen=True)
class Cases:
    """The test cases of one verification run (N cases, n joints), SI.

    Attributes
    ----------
    T : array, shape (N, 4, 4)
        The pose handed to the tested IK.
    q : array, shape (N, n)
        The sampled joint vector whose FK is ``T``; NaN rows for pose-only
        (unreachable) cases.
    kind : array of str, shape (N,)
        One of ``KINDS``.
    reachable : array of bool, shape (N,)
        False for the poses no joint vector reaches (confirmed by the reference).
    signs : array of str, shape (N,)
        Sign quadrant of ``q`` (``"+-+--+"``), ``""`` for pose-only cases.
    wrist_offset : array, shape (N,)
        ``|q5 - q5_singular|`` (rad, modulo 2 pi; inf when the wrist has no
        singular q5 or the case has no joint vector).
    shoulder_distance : array, shape (N,)
        Distance of W from axis 1 (m; inf when joint 1 is prismatic).
    allowed, excluded : tuple of str
        The sign quadrants the limits allow, and those they exclude.
    """

    T: np.ndarray
    q: np.ndarray
    kind: np.ndarray
    reachable: np.ndarray
    signs: np.ndarray
    wrist_offset: np.ndarray
    shoulder_distance: np.ndarray
    allowed: tuple[str, ...]
    excluded: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.kind)


# ---------------------------------------------------------------- ranges and quadrants


def sampling_ranges(robot) -> tuple[np.ndarray, np.ndarray]:
    """Where each joint is sampled: its limits, else (-pi, pi] (revolute) or +-size m.

    Returns ``(lo, hi)``, each shape (n,), SI.
    """
    lo, hi = robot.lower.copy(), robot.upper.copy()
    free = np.where(robot.revolute, np.pi, robot.size)
    lo = np.where(np.isfinite(lo), lo, -free)
    hi = np.where(np.isfinite(hi), hi, free)
    return lo, hi


def quadrant_signs(q: np.ndarray) -> np.ndarray:
    """Sign pattern of joint vectors, joint 1 first, ``+`` for a value >= 0.

    ``q`` shape (N, n) -> array of str, shape (N,); ``""`` for a row with NaN.
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    codes = np.where(q >= 0, ord("+"), ord("-")).astype(np.uint8)
    out = np.ascontiguousarray(codes).view(f"S{q.shape[1]}")[:, 0].astype(str)
    out[np.isnan(q).any(axis=1)] = ""
    return out


def allowed_quadrants(robot) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(allowed, excluded) sign quadrants of the sampling ranges, in ``+`` before ``-`` order.

    ``+`` is allowed for a joint when its range holds a value >= 0, ``-`` when it
    holds a value < 0.
    """
    lo, hi = sampling_ranges(robot)
    ok = {"+": hi >= 0, "-": lo < 0}
    allowed, excluded = [], []
    for signs in itertools.product("+-", repeat=robot.n):
        fits = all(ok[s][i] for i, s in enumerate(signs))
        (allowed if fits else excluded).append("".join(signs))
    return tuple(allowed), tuple(excluded)


def _uniform(rng, lo: np.ndarray, hi: np.ndarray, count: int) -> np.ndarray:
    """``count`` joint vectors uniform in ``[lo, hi)`` per joint: shape (count, n)."""
    return lo + rng.random((count, lo.size)) * (hi - lo)


def _quadrant_samples(robot, allowed, samples: int, rng) -> np.ndarray:
    """``samples`` vectors in each allowed quadrant, quadrant by quadrant: (Q * samples, n)."""
    lo, hi = sampling_ranges(robot)
    plus = np.array([[c == "+" for c in s] for s in allowed], dtype=bool).reshape(-1, robot.n)
    qlo = np.where(plus, np.maximum(lo, 0.0), lo)  # '-': [lo, min(hi, 0)), '+': [max(lo, 0), hi]
    qhi = np.where(plus, hi, np.minimum(hi, 0.0))
    u = rng.random((len(allowed), samples, robot.n))
    q = qlo[:, None, :] + u * (qhi - qlo)[:, None, :]
    return q.reshape(-1, robot.n)


# ---------------------------------------------------------------- singular geometry


def wrist_singular_q5(robot) -> np.ndarray:
    """The q5 values (rad, in (-pi, pi]) at which axes 4 and 6 are aligned
    (``geometry.wrist_extremes``): shape (k,), k in {0, 1, 2} (empty for a wrist that never aligns).
    """
    return np.array([q5 for q5, aligned in wrist_extremes(robot) if aligned], dtype=float)


def wrist_fold_q5(robot) -> np.ndarray:
    """The q5 values (rad, in (-pi, pi]) of the wrist's folds (``geometry.wrist_extremes``: the
    angle between axes 4 and 6 extreme but not aligned): shape (k,), k in {0, 1, 2};
    empty for the usual wrist (twists of +-90 deg: both extremes align)."""
    return np.array([q5 for q5, aligned in wrist_extremes(robot) if not aligned], dtype=float)


def _offset_to(q5, values: np.ndarray) -> np.ndarray:
    """``|q5 - v|`` modulo 2 pi to the nearest of ``values`` (rad); inf if none."""
    q5 = np.asarray(q5, dtype=float)
    if values.size == 0:
        return np.full(q5.shape, np.inf)
    return np.abs(wrap_angle(q5[..., None] - values)).min(axis=-1)


def wrist_fold_offset(robot, q5) -> np.ndarray:
    """``|q5 - q5_fold|`` modulo 2 pi to the nearest fold (rad); inf if none. (N,) -> (N,)."""
    return _offset_to(q5, wrist_fold_q5(robot))


def wrist_singular_offset(robot, q5) -> np.ndarray:
    """``|q5 - q5_singular|`` modulo 2 pi to the nearest singular value (rad); inf if none.

    ``q5`` shape (N,) -> (N,).
    """
    return _offset_to(q5, wrist_singular_q5(robot))


def wrist_centre(robot, T) -> np.ndarray:
    """The centre point in the world frame for poses ``T`` (N, 4, 4): shape (N, 3) m.

    W for a spherical wrist (cookbook step 3), P (axes 5 and 6 meeting) for the UR family.
    """
    w = robot_geometry(robot).centre_tcp
    return np.einsum("nij,j->ni", T[:, :3, :3], w) + T[:, :3, 3]


def _axis1_offset(robot, W) -> np.ndarray:
    """Component of ``W - o_1`` perpendicular to axis 1: (N, 3) m."""
    B = robot.chain[0]
    r = W - B[:3, 3]
    z = B[:3, 2]
    return r - np.outer(dot(r, z), z)


def shoulder_distance(robot, T) -> np.ndarray:
    """Distance (m) of the wrist centre from axis 1, poses ``T`` (N, 4, 4) -> (N,).

    inf when joint 1 is prismatic (then there is no shoulder singularity). For the UR
    family: P's offset from the q1 double root (``parallel.shoulder_offset``). inf for a
    general 6R (no shoulder singularity is sampled).
    """
    geo = robot_geometry(robot)
    if geo.kind is IkClass.PARALLEL:
        return np.abs(shoulder_offset(robot, geo.parallel, T))
    if not robot.joints[0].revolute or geo.centre_tcp is None:
        return np.full(len(T), np.inf)
    return np.linalg.norm(_axis1_offset(robot, wrist_centre(robot, T)), axis=1)


def _arm(robot, q, w_arm=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Axes of joints 1..3 and the centre point, from the joints that move it.

    The centre (``geometry.RobotGeometry.centre_local``) is W, moved by q1..q3, for a
    spherical wrist, and P, moved by q1..q4, for the UR family. ``q`` (N, >= 4);
    ``w_arm`` (3,) the centre in its frame (``centre_local`` when None). Returns
    ``(z, o, W)``, shapes (N, 3, 3), (N, 3, 3), (N, 3): z[:, i] and o[:, i] are the
    direction and a point of joint i+1's axis, world frame, m; W the centre, m.
    """
    geo = robot_geometry(robot)
    k = geo.centre_joint
    q = np.asarray(q, dtype=float)
    z, o = np.empty((len(q), 3, 3)), np.empty((len(q), 3, 3))
    for i, M in enumerate(chain_walk(robot, q, k, last_link=False)):
        if i < 3:  # the frames where joints 1..3 act; the last one is F_{k-1} J_k
            z[:, i], o[:, i] = M[:, :3, 2], M[:, :3, 3]
    w = geo.centre_local if w_arm is None else w_arm
    W = np.einsum("nij,j->ni", M[:, :3, :3], w) + M[:, :3, 3]
    return z, o, W


def arm_singular_measure(robot, q, w_arm=None) -> np.ndarray:
    """Determinant of the arm's position Jacobian with the shoulder factor divided out.

    Columns of d W / d(q1, q2, q3): ``z_i x (W - o_i)`` (revolute) or ``z_i``
    (prismatic), column 1 scaled to unit length so that W on axis 1 (the
    shoulder singularity, handled separately) does not count. Zero where the
    arm is stretched or folded (workspace boundary). ``q`` (N, n) -> (N,), m^2.
    """
    geo = robot_geometry(robot)
    if geo.kind is IkClass.PARALLEL:
        return planar_measure(robot, np.asarray(q, dtype=float)[:, 2])
    return arm_columns(robot, *_arm(robot, q, w_arm))[0]


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` for vectors (M, 3): each component one difference of two products, as
    ``np.cross`` computes it (the same bits), without its per-call overhead."""
    out = np.empty((len(a), 3))
    for k in range(3):
        i, j = (k + 1) % 3, (k + 2) % 3
        np.multiply(a[:, i], b[:, j], out=out[:, k])
        out[:, k] -= a[:, j] * b[:, i]
    return out


def arm_columns(robot, z, o, W) -> tuple[np.ndarray, list[np.ndarray], np.ndarray]:
    """``arm_singular_measure`` from the arm's axes ``z``, ``o`` and centre ``W`` (``_arm``),
    with its columns: ``(det (N,), [c1, c2, c3] each (N, 3), |z1 x (W - o1)| (N,))``, c1
    the unit column (the last value: W's distance from axis 1; inf for a prismatic joint 1)."""
    cols = []
    r = np.full(len(W), np.inf)
    for i in range(3):
        c = z[:, i] if not robot.joints[i].revolute else _cross(z[:, i], W - o[:, i])
        if i == 0 and robot.joints[0].revolute:
            r = np.linalg.norm(c, axis=1, keepdims=True)
            c = c / np.maximum(r, 1e-300)
            r = r[:, 0]
        cols.append(c)
    return det3(np.stack(cols, axis=-1)), cols, r


def _central_steps(q: np.ndarray, joints, h: float) -> np.ndarray:
    """``q`` (M, n) stacked with ``q +- h`` in each of ``joints``, for central differences.

    Returns shape ((1 + 2 * len(joints)) * M, n): q, then q + h e_j, q - h e_j per joint.
    """
    out = [q]
    for j in joints:
        for sign in (1.0, -1.0):
            step = q.copy()
            step[:, j] += sign * h
            out.append(step)
    return np.concatenate(out)


def _newton_joint(
    robot, q: np.ndarray, j: np.ndarray, lo: np.ndarray, hi: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Newton on ``arm_singular_measure`` in joint ``j`` (per row: 1 or 2, q2 or q3), the
    others fixed; q (M, n) starts, ``j``, ``lo``, ``hi`` (M,).

    Returns ``(q_j (M,), converged (M,) bool)``; converged roots lie in [lo, hi].
    Rows stop iterating once their step is below ``STEP_TOL``; each row's iterates are
    its own (searches along different joints share the batch, not their values).
    """
    q = q.copy()
    rows = np.arange(len(q))
    scale = robot.size**2
    h = 1e-6  # central-difference step (rad or m): derivative to ~1e-12 relative
    w = robot_geometry(robot).centre_local
    active = np.ones(len(q), dtype=bool)
    for _ in range(SEARCH_ITERATIONS):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        plus, minus = q[idx], q[idx]
        plus[rows[: idx.size], j[idx]] += h
        minus[rows[: idx.size], j[idx]] -= h
        steps = np.concatenate([q[idx], plus, minus])  # as _central_steps, per row's joint
        g, gp, gm = np.split(arm_singular_measure(robot, steps, w), 3)
        dg = (gp - gm) / (2 * h)
        flat = np.abs(dg) < 1e-9 * scale
        step = np.clip(np.where(flat, 0.0, g / np.where(flat, 1.0, dg)), -0.5, 0.5)  # damped
        q[idx, j[idx]] -= step
        active[idx] = ~flat & (np.abs(step) > STEP_TOL)
    g = arm_singular_measure(robot, q, w)
    qj = q[rows, j]
    ok = (np.abs(g) < SEARCH_TOL * scale) & (qj >= lo) & (qj <= hi)
    return qj, ok


def _shoulder_search(robot, q: np.ndarray, lo, hi) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Newton on (q2, q3) bringing W onto axis 1; q (M, n) starts.

    Returns ``(q (M, n), converged (M,) bool)``: converged rows have W within
    ``SEARCH_TOL * size`` of axis 1 and q2, q3 inside ``[lo, hi]``. The minimum-norm
    step (pseudo-inverse) also handles arms whose solutions form a curve.
    """
    q = q.copy()
    h = 1e-7
    w = robot_geometry(robot).centre_local
    active = np.ones(len(q), dtype=bool)
    for it in range(SEARCH_ITERATIONS):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        if it == STALL_ITERATIONS:  # still far: heading for a minimum off the axis
            far = np.linalg.norm(_axis1_offset(robot, _arm(robot, q[idx], w)[2]), axis=1)
            active[idx[far > STALL_DISTANCE * robot.size]] = False
            idx = np.flatnonzero(active)
        qs = _central_steps(q[idx], (1, 2), h)
        r, r2p, r2m, r3p, r3m = np.split(_axis1_offset(robot, _arm(robot, qs, w)[2]), 5)
        J = np.stack([(r2p - r2m) / (2 * h), (r3p - r3m) / (2 * h)], axis=-1)
        step = np.clip(lstsq2(J, r), -0.5, 0.5)
        q[idx, 1:3] -= step
        active[idx] = np.abs(step).max(axis=1) > STEP_TOL
    dist = np.linalg.norm(_axis1_offset(robot, _arm(robot, q, w)[2]), axis=1)
    inside = ((q[:, 1:3] >= lo[1:3]) & (q[:, 1:3] <= hi[1:3])).all(axis=1)
    return q, (dist < SEARCH_TOL * robot.size) & inside


def _pick(rng, ok: np.ndarray, count: int) -> np.ndarray:
    """Indices of ``count`` rows drawn (with repetition if needed) among the ``ok`` ones."""
    idx = np.flatnonzero(ok)
    if idx.size == 0 or count == 0:
        return np.zeros(0, dtype=int)
    return idx[rng.integers(0, idx.size, count)]


def _alternate(count: int) -> np.ndarray:
    """+1, -1, +1, ... (count,): both sides of a singular value get cases."""
    return np.where(np.arange(count) % 2 == 0, 1.0, -1.0)


# ---------------------------------------------------------------- the case builders


def _special_cases(robot, samples: int, rng) -> np.ndarray:
    """The all-zero vector (where allowed) and 2*samples vectors mixing 0, +-pi/2 and random."""
    lo, hi = sampling_ranges(robot)
    n = robot.n
    values = np.array([0.0, np.pi / 2, -np.pi / 2])
    fits = (values[None, :] >= lo[:, None]) & (values[None, :] <= hi[:, None])
    fits[~robot.revolute, 1:] = False  # a prismatic joint: only 0 is special
    count = 2 * samples
    base = _uniform(rng, lo, hi, count + 1)
    use = rng.random((count + 1, n)) < 0.5
    use[0] = True  # the first one: every joint that allows it at 0
    choice = rng.random((count + 1, n))
    # A random allowed special value per joint: the k-th True of fits[j], k uniform.
    nfit = fits.sum(axis=1)
    k = np.floor(choice * np.maximum(nfit, 1)).astype(int)
    k[0] = 0
    order = np.argsort(~fits, axis=1, kind="stable")  # per joint: allowed values first
    pick = values[order[np.arange(n)[None, :], k]]
    use &= nfit[None, :] > 0
    return np.where(use, pick, base)


def _in_range_representatives(values: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """Every ``value + 2 pi k`` inside ``[lo, hi]``, for each of ``values`` (rad): shape (m,)."""
    reps = []
    for v in values:
        reps.extend(np.arange(lowest_turn(v, lo), hi + 1e-12, TWO_PI))
    return np.array([r for r in reps if lo <= r <= hi], dtype=float)


def _wrist_cases(
    robot, samples: int, rng, values=None, kinds=KINDS[2:5], offsets=WRIST_OFFSETS
) -> list[tuple[str, np.ndarray]]:
    """q5 at each in-limit singular value (or each of ``values``), exactly and at each of
    ``offsets`` from it (both sides); other joints random. One group per kind."""
    lo, hi = sampling_ranges(robot)
    values = wrist_singular_q5(robot) if values is None else values
    reps = _in_range_representatives(values, lo[4], hi[4])
    out = []
    for kind, offset in zip(kinds, offsets):
        q = _uniform(rng, lo, hi, samples)
        which = rng.integers(0, max(reps.size, 1), samples)
        if reps.size == 0:
            continue
        q5 = reps[which] + offset * _alternate(samples)
        q5 = np.where((q5 < lo[4]) | (q5 > hi[4]), 2 * reps[which] - q5, q5)  # other side
        q[:, 4] = q5
        out.append((kind, q))
    return out


def _shoulder_cases(robot, samples: int, rng) -> list[tuple[str, np.ndarray]]:
    lo, hi = sampling_ranges(robot)
    starts = _uniform(rng, lo, hi, min(4 * samples, SHOULDER_STARTS))
    fill = _uniform(rng, lo, hi, 2 * samples)
    geo = robot_geometry(robot)
    if geo.kind is IkClass.PARALLEL:
        return _double_root_cases(robot, samples, rng, starts, fill)
    if not robot.joints[0].revolute or samples == 0 or geo.centre_tcp is None:
        return []
    found, ok = _shoulder_search(robot, starts, lo, hi)
    idx = _pick(rng, ok, 2 * samples)
    if idx.size == 0:
        return []
    q = fill.copy()
    q[:, 1:3] = found[idx, 1:3]
    on_axis, near = q[:samples], q[samples:].copy()
    # Move W off the axis by SHOULDER_NEAR with joint 2 or 3, whichever moves it faster.
    h = 1e-7
    r0 = _axis1_offset(robot, _arm(robot, near)[2])
    rates = []
    for j in (1, 2):
        qp = near.copy()
        qp[:, j] += h
        rates.append(np.linalg.norm(_axis1_offset(robot, _arm(robot, qp)[2]) - r0, axis=1) / h)
    rates = np.stack(rates, axis=1)
    j = np.argmax(rates, axis=1)
    rows = np.arange(len(near))
    near[rows, j + 1] += SHOULDER_NEAR / np.maximum(rates[rows, j], 1e-300) * _alternate(len(near))
    near = near[((near >= lo) & (near <= hi)).all(axis=1)]
    return [(KINDS[5], on_axis), (KINDS[6], near)]


def _side_offset(robot, q: np.ndarray) -> np.ndarray:
    """UR family: P's signed offset across axis 2 from the q1 double root, ``(z1 x z2) .
    (P - O1)`` in the base frame, for joint vectors ``q`` (N, 6): (N,) m."""
    par = robot_geometry(robot).parallel
    B = robot.chain[0]
    P = _arm(robot, q)[2]
    P0 = vecmat(P - B[:3, 3], B[:3, :3])
    c, s = np.cos(q[:, 0]), np.sin(q[:, 0])
    n1x, n1y = c * par.u1[0] - s * par.u1[1], s * par.u1[0] + c * par.u1[1]
    return n1x * P0[:, 1] - n1y * P0[:, 0]


def _double_root_cases(robot, samples: int, rng, starts, fill) -> list[tuple[str, np.ndarray]]:
    """UR family: the q1 double root (P's offset across axis 2 zero, by Newton in q2),
    exactly and ``SHOULDER_NEAR`` m off it."""
    if samples == 0:
        return []
    lo, hi = sampling_ranges(robot)
    q = starts.copy()
    h = 1e-7  # central-difference step (rad)
    active = np.ones(len(q), dtype=bool)
    for _ in range(SEARCH_ITERATIONS):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        g, gp, gm = np.split(_side_offset(robot, _central_steps(q[idx], (1,), h)), 3)
        dg = (gp - gm) / (2 * h)
        flat = np.abs(dg) < 1e-9
        step = np.clip(np.where(flat, 0.0, g / np.where(flat, 1.0, dg)), -0.5, 0.5)
        q[idx, 1] -= step
        active[idx] = ~flat & (np.abs(step) > STEP_TOL)
    ok = (np.abs(_side_offset(robot, q)) < SEARCH_TOL * robot.size) & (
        (q[:, 1] >= lo[1]) & (q[:, 1] <= hi[1])
    )
    idx = _pick(rng, ok, 2 * samples)
    if idx.size == 0:
        return []
    out = fill.copy()
    out[:, :4] = q[idx, :4]  # q1..q4 place P; q5, q6 drawn afresh
    exact, near = out[:samples], out[samples:].copy()
    qp = near.copy()
    qp[:, 1] += h
    rate = np.abs(_side_offset(robot, qp) - _side_offset(robot, near)) / h
    near[:, 1] += SHOULDER_NEAR / np.maximum(rate, 1e-300) * _alternate(len(near))
    near = near[(near[:, 1] >= lo[1]) & (near[:, 1] <= hi[1])]
    return [(KINDS[5], exact), (KINDS[6], near)]


def _extra_rng(seed: int) -> np.random.Generator:
    """The second stream of a seed's cases (the exact boundary cases beyond the first
    ``samples``): a child of ``np.random.SeedSequence(seed)``, independent of the main one,
    which therefore draws what it drew before these cases were added."""
    return np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])


def _boundary_cases(robot, samples: int, rng, extra_rng) -> list[tuple[str, np.ndarray]]:
    """The arm stretched or folded, or W on the shoulder cylinder (q2, q3 from root searches
    along q3, then along q2: a Stanford arm's cylinder is at q2 = 0 whatever its slide),
    exactly (``BOUNDARY_FACTOR * samples`` cases) and ``samples`` 1e-6 off along the joint
    searched. ``rng`` draws the first ``samples`` exact cases and the near ones, as it did
    before the factor; ``extra_rng`` the further exact ones (their q2, q3 from the same
    roots, the other joints drawn afresh)."""
    lo, hi = sampling_ranges(robot)
    grid = 8  # starts per seed along the searched joint: finds stretched and folded alike
    seeds = _uniform(rng, lo, hi, min(2 * samples, BOUNDARY_STARTS))
    fill = _uniform(rng, lo, hi, 2 * samples)
    if robot_geometry(robot).centre_tcp is None:  # general 6R: no arm/wrist split
        return []
    blocks = []
    for j in (2, 1):  # both searches in one batch: along q3, then along q2
        starts = np.repeat(seeds, grid, axis=0)
        starts[:, j] = np.tile(lo[j] + (np.arange(grid) + 0.5) / grid * (hi[j] - lo[j]), len(seeds))
        blocks.append(starts)
    starts = np.concatenate(blocks)
    j = np.repeat([2, 1], len(blocks[0]))
    starts[np.arange(len(starts)), j], ok = _newton_joint(robot, starts, j, lo[j], hi[j])
    pool, joint = starts[ok], j[ok]
    idx = _pick(rng, np.ones(len(pool), dtype=bool), 2 * samples)
    if idx.size == 0:
        return []
    q = fill
    q[:, 1:3] = pool[idx, 1:3]  # the boundary depends on q2, q3 only
    exact, near, j = q[:samples], q[samples:], joint[idx[samples:]]
    rows = np.arange(len(near))
    near[rows, j] += BOUNDARY_NEAR * _alternate(len(near))
    near = near[(near[rows, j] >= lo[j]) & (near[rows, j] <= hi[j])]
    more = (BOUNDARY_FACTOR - 1) * samples
    extra = _uniform(extra_rng, lo, hi, more)
    extra[:, 1:3] = pool[_pick(extra_rng, np.ones(len(pool), dtype=bool), more), 1:3]
    return [(KINDS[7], np.concatenate([exact, extra])), (KINDS[8], near)]


def _limit_cases(robot, rng) -> list[tuple[str, np.ndarray]]:
    """Each limited joint at each of its limits (others random), then 1e-6 inside."""
    lo, hi = sampling_ranges(robot)
    limited = np.flatnonzero(np.isfinite(robot.lower) & np.isfinite(robot.upper))
    out = []
    for kind, inset in ((KINDS[9], 0.0), (KINDS[10], LIMIT_NEAR)):
        q = _uniform(rng, lo, hi, 2 * limited.size)
        rows = np.arange(2 * limited.size)
        joint = np.repeat(limited, 2)
        at_upper = rows % 2 == 1
        q[rows, joint] = np.where(at_upper, hi[joint] - inset, lo[joint] + inset)
        out.append((kind, q))
    return out


def _max_reach(robot) -> float:
    """An upper bound (m) on |W - o_1| over all joint values, limits ignored.

    inf when one of the first three joints is prismatic: ignoring its limits it slides
    without bound, so no position is beyond reach.
    """
    return robot_geometry(robot).reach


def _random_rotations(rng, count: int) -> np.ndarray:
    """Uniformly random rotations (normalized Gaussian quaternions): (count, 3, 3)."""
    return quat_to_matrix(rng.standard_normal((count, 4)))


def _clearly_unreachable(robot, groups: list[np.ndarray], solve) -> list[np.ndarray]:
    """Which poses of each of ``groups`` (each (M_i, 4, 4)) are unreachable, and stay so
    when moved by ``UNREACHABLE_MARGIN`` (W along each world axis, or a turn about each):
    a list of (M_i,) bool. Every group's poses are solved in one call, then the moved
    copies of the poses found unreachable in another (the reference solves each pose on
    its own: its answer does not depend on the others in the batch; two calls instead of
    two per group save the batch path's fixed costs)."""
    sizes = [len(T) for T in groups]
    T = np.concatenate(groups) if groups else np.zeros((0, 4, 4))
    if len(T) == 0:
        return [np.zeros(m, dtype=bool) for m in sizes]
    step = UNREACHABLE_MARGIN
    out = ~solve(robot, T).reachable
    idx = np.flatnonzero(out)
    if idx.size:
        P = T[idx]
        moved = []
        for axis in np.eye(3):
            for sign in (1.0, -1.0):  # the TCP turned about its own position
                shifted = P.copy()
                shifted[:, :3, 3] += sign * step * robot.size * axis
                turned = P.copy()
                half = sign * step / 2
                R = quat_to_matrix(np.concatenate([[np.cos(half)], np.sin(half) * axis]))
                turned[:, :3, :3] = np.einsum("ij,njk->nik", R, P[:, :3, :3])
                moved += [shifted, turned]
        reachable = solve(robot, np.concatenate(moved)).reachable
        out[idx] = ~reachable.reshape(len(moved), idx.size).any(axis=0)
    return np.split(out, np.cumsum(sizes)[:-1])


def _unreachable_cases(robot, samples: int, rng, solve) -> list[tuple[str, np.ndarray]]:
    """Poses no joint vector reaches (ignoring limits), each confirmed by ``solve`` with a
    margin (``_clearly_unreachable``)."""
    lo, hi = sampling_ranges(robot)
    w_tcp = robot_geometry(robot).centre_tcp
    if w_tcp is None:  # general 6R: no centre point to place (no unreachable cases yet)
        return []
    reach = _max_reach(robot)
    B = robot.chain[0]
    # Beyond reach: W at 1.5 times the bound, in a random direction, random orientation.
    d = rng.standard_normal((samples, 3))
    d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-300)
    R = _random_rotations(rng, samples)
    W = B[:3, 3] + (1.5 * reach + 0.1 if np.isfinite(reach) else 1.0) * d
    far = make_transform(R, W - np.einsum("nij,j->ni", R, w_tcp))
    # Orientations: a reachable W with a random orientation, kept when the arm can't take it.
    tries = min(ORIENTATION_TRIES * samples, MAX_ORIENTATION_TRIES)
    W2 = _arm(robot, _uniform(rng, lo, hi, tries))[2]
    R2 = _random_rotations(rng, tries)
    turned = make_transform(R2, W2 - np.einsum("nij,j->ni", R2, w_tcp))
    # W on axis 1, at heights within the reach, random orientations: unreachable when a
    # shoulder offset keeps W off the axis (a PUMA's d3, a Stanford arm's d2).
    height = (rng.random(samples) - 0.5) * 2 * (reach if np.isfinite(reach) else 1.0)
    R3 = _random_rotations(rng, samples)
    W3 = B[:3, 3] + np.outer(height, B[:3, 2])
    on_axis = make_transform(R3, W3 - np.einsum("nij,j->ni", R3, w_tcp))
    if not samples:
        return []
    probes = [(KINDS[15], turned)]  # in KINDS order below
    if robot.joints[0].revolute:
        probes.insert(0, (KINDS[14], on_axis))
    if np.isfinite(reach):
        probes.insert(0, (KINDS[13], far))
    kept = _clearly_unreachable(robot, [T for _, T in probes], solve)
    out = [(kind, T[keep]) for (kind, T), keep in zip(probes, kept)]
    out[-1] = (KINDS[15], out[-1][1][:samples])
    return out


def build_cases(robot, samples: int = 10, seed: int = 0, *, solve=None) -> Cases:
    """Every test case of a verification run.

    Parameters
    ----------
    robot : Robot
        A 6-joint arm with a spherical wrist (``spherical_wrist(robot).ok``).
    samples : int
        Joint vectors per allowed sign quadrant, and the size of each hard-case
        group (special values: 2 * samples + 1; the exact boundary:
        ``BOUNDARY_FACTOR * samples``; limits: 2 per limited joint).
    seed : int
        Seed of ``np.random.default_rng``; the same seed gives the same cases.
    solve : callable, optional
        ``solve(robot, T (M, 4, 4)) -> object with .reachable (M,) bool``, used
        to confirm the unreachable poses; defaults to ``reference.solve``.

    Returns
    -------
    Cases
        Quadrant cases first (quadrant by quadrant, ``+`` before ``-``), then
        the hard cases in the order of ``KINDS``.
    """
    if solve is None:
        from ..solver.reference import solve
    samples = int(samples)
    rng = np.random.default_rng(seed)
    allowed, excluded = allowed_quadrants(robot)
    groups: list[tuple[str, np.ndarray]] = [
        (KINDS[0], _quadrant_samples(robot, allowed, samples, rng))
    ]
    groups.append((KINDS[1], _special_cases(robot, samples, rng)))
    groups += _wrist_cases(robot, samples, rng)
    groups += _shoulder_cases(robot, samples, rng)
    groups += _boundary_cases(robot, samples, rng, _extra_rng(seed))
    groups += _limit_cases(robot, rng)
    groups += _wrist_cases(robot, samples, rng, wrist_fold_q5(robot), KINDS[11:13], (0.0, 1e-6))
    q = np.concatenate([g for _, g in groups], axis=0)
    kinds = np.concatenate([np.full(len(g), k, dtype=object) for k, g in groups])
    T = fk(robot, q) if len(q) else np.zeros((0, 4, 4))
    poses = _unreachable_cases(robot, samples, rng, solve)
    n_pose = sum(len(p) for _, p in poses)
    T = np.concatenate([T] + [p for _, p in poses], axis=0)
    q = np.concatenate([q, np.full((n_pose, robot.n), np.nan)], axis=0)
    kinds = np.concatenate([kinds] + [np.full(len(p), k, dtype=object) for k, p in poses])
    reachable = np.arange(len(T)) < len(T) - n_pose
    offset = np.where(reachable, wrist_singular_offset(robot, np.nan_to_num(q[:, 4])), np.inf)
    return Cases(
        T=T,
        q=q,
        kind=kinds.astype(str),
        reachable=reachable,
        signs=quadrant_signs(q),
        wrist_offset=offset,
        shoulder_distance=shoulder_distance(robot, T),
        allowed=allowed,
        excluded=excluded,
    )
