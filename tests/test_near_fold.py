"""Completeness next to the workspace boundary and next to axis 1, on every arm class.

The poses are built from joint vectors whose solutions are known, so no count here is
decided by a numerical search:

* **Fold twins.** ``q*`` is a plain fold of the FK (det J = 0 with corank 1, the pose
  offset along the left null vector growing as s^2 along the null vector k, found by a
  walk along grad det J from random starts). The pose of ``q* + s k``, ``delta`` = 1e-12
  to 1e-8 (m, along that normal) inside the boundary, has the twin solution near
  ``q* - s k``, which Newton on the FK finds from there to 1e-12 (its basin is ~s wide,
  the start is O(s^2) off). The twins are 2 s >= 2.5e-6 apart: both must be listed, each
  within s / 4 (a listed solution is exact to ~1e-16 / s, far below that).
* **Axis twins.** W on axis 1 (the verify sampler's shoulder search), then moved off it by
  d = 1e-11 to 1e-8 m along the direction of (q2, q3) that keeps W's height: the twin is
  the other side of the axis, q1 + pi with (q2, q3) mirrored through the on-axis point,
  refined by Newton on W; its wrist joints by Newton on the orientation from 12 starts.
  Near the axis q1 is pinned only to ~1e-16 / d (W moves by d per radian of q1), so
  solutions are matched on q1..q3 within 1e-3 rad (twins are pi apart in q1, the other
  arm solutions ~0.1 rad or more away) and the number of listed solutions on each arm
  solution must equal the number of wrist solutions found.

Both directions are checked: every listed solution is exact (1e-9 m, 1e-9 rad), and
every solution of the construction is listed. Where installed, EAIK and ik-geo (and
always the many-start numerical IK of ``tests/numeric_ik.py``) are asked the fold poses
1e-10 inside (twins ~1e-4 apart): each of their FK-exact solutions must be among
ikcheck's within s / 2 (their solutions are accurate to ~1e-10 / s ~ 2e-6 there).
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import EXACT_M, EXACT_RAD, PEER_MODULES, peer_adapter, peer_exact, wrap
from numeric_ik import numeric_solutions

from ikcheck.model.kinematics import fk, fk_frames, matrix_to_axis_angle, pose_error
from ikcheck.model.robot import bundled_robots, load_robot
from ikcheck.solver.reference import solve
from ikcheck.verification.sampling import _arm, _shoulder_search, sampling_ranges

BUNDLED = sorted(bundled_robots())
#: Distances inside the boundary (m along the normal of the pose space, rad for the
#: orientation part) of the fold-twin poses.
DELTAS = [1e-12, 1e-11, 1e-10, 1e-9, 1e-8]
#: Distances of W from axis 1 (m) of the axis-twin poses (below ~1e-12 m W is on the
#: axis for the solver: one family representative per slot, reference.SHOULDER_FAMILY_TOL).
AXIS_DISTANCES = [1e-11, 1e-10, 1e-9, 1e-8]


def _robot(name):
    if name in BUNDLED:
        return load_robot(name)
    import test_quartic

    return test_quartic.ARMS[name]()


def _jacobian(robot, q):
    """Geometric Jacobian (N, 6, n) of the TCP and the frames."""
    F = fk_frames(robot, q)
    z, o, p = F[:, :-1, :3, 2], F[:, :-1, :3, 3], F[:, -1, :3, 3]
    prismatic = robot.chain[2]
    Jv = np.where(prismatic[None, :, None], z, np.cross(z, p[:, None] - o))
    Jw = np.where(prismatic[None, :, None], 0.0, z)
    return np.concatenate([Jv, Jw], -1).swapaxes(-1, -2), F


def _pose_residual(T, F):
    axis, angle = matrix_to_axis_angle(T[:, :3, :3] @ np.swapaxes(F[:, :3, :3], -1, -2))
    return np.concatenate([T[:, :3, 3] - F[:, :3, 3], axis * angle[:, None]], -1)


def _diff(robot, a, b):
    d = a - b
    return np.where(robot.chain[2], d, wrap(d))


def _fold_points(robot, starts=96, seed=0):
    """Plain folds: ``(q* (M, n), k (M, n), nu (M, 6))``, q* with det J = 0, corank 1, no
    wrist alignment (axes 4 and 6, or 6 and 2 for the UR family, > 1e-3 apart: a family,
    not a fold), and an offset along nu that grows as s^2 along k (not a cusp)."""
    rng = np.random.default_rng(seed)
    lo, hi = np.clip(robot.lower, -np.pi, np.pi), np.clip(robot.upper, -np.pi, np.pi)
    q = lo + (hi - lo) * rng.random((starts, robot.n))
    for _ in range(50):
        d0 = np.linalg.det(_jacobian(robot, q)[0])
        grad = np.stack(
            [(np.linalg.det(_jacobian(robot, q + 1e-7 * e)[0]) - d0) / 1e-7 for e in np.eye(6)],
            -1,
        )
        q = q - (d0 / np.maximum((grad * grad).sum(-1), 1e-300))[:, None] * grad
    J, F = _jacobian(robot, q)
    U, sv, Vt = np.linalg.svd(J)
    z = F[:, :-1, :3, 2]
    ok = (sv[:, -1] < 1e-12 * sv[:, 0]) & (sv[:, -2] > 1e-3 * sv[:, 0])
    ok &= np.linalg.norm(np.cross(z[:, 3], z[:, 5]), axis=-1) > 1e-3
    ok &= np.linalg.norm(np.cross(z[:, 1], z[:, 5]), axis=-1) > 1e-3
    q, k, nu = q[ok], Vt[ok, -1], U[ok, :, -1]
    s0 = np.full(len(q), 1e-4)
    d0, d1 = _offset(robot, q, k, nu, s0), _offset(robot, q, k, nu, 2 * s0)
    plain = np.abs(d1 / d0 - 4) < 0.1
    return q[plain], k[plain], nu[plain], s0[plain] / np.sqrt(d0[plain])


def _offset(robot, q, k, nu, s):
    """|nu . (x(q + s k) - x(q))|, x the pose as translation and rotation vector."""
    A, B = fk(robot, q), fk(robot, q + s[:, None] * k)
    axis, angle = matrix_to_axis_angle(B[:, :3, :3] @ np.swapaxes(A[:, :3, :3], -1, -2))
    dx = np.concatenate([B[:, :3, 3] - A[:, :3, 3], axis * angle[:, None]], -1)
    return np.abs(np.einsum("ni,ni->n", dx, nu))


def _newton(robot, T, q, iterations=30):
    """Newton on the 6-vector pose error (pseudo-inverse); ``(q, error (N,))``."""
    for _ in range(iterations):
        J, F = _jacobian(robot, q)
        q = q + (np.linalg.pinv(J, rcond=1e-15) @ _pose_residual(T, F[:, -1])[..., None])[..., 0]
    return q, np.linalg.norm(_pose_residual(T, fk_frames(robot, q)[:, -1]), axis=-1)


def _fold_twins(robot, delta, seed=0):
    """Poses ``delta`` inside a fold and their two solutions there: ``(T, qa, qb, s)``,
    only the rows whose twin Newton found (error < 1e-12) and 2.5e-6 or more away."""
    q, k, _, rate = _fold_points(robot, seed=seed)
    s = rate * np.sqrt(delta)  # the offset grows as (s / rate)^2
    qa = q + s[:, None] * k
    T = fk(robot, qa)
    qb, err = _newton(robot, T, q - s[:, None] * k)
    apart = np.abs(_diff(robot, qb, qa)).max(-1)
    keep = (err < 1e-12) & (apart > 2.5e-6) & (s < 1e-3)
    return T[keep], qa[keep], qb[keep], s[keep]


def _exact(robot, T, sol):
    K = sol.q.shape[1]
    dt, dr = pose_error(np.repeat(T, K, 0), fk(robot, np.nan_to_num(sol.q).reshape(-1, robot.n)))
    dt, dr = dt.reshape(sol.valid.shape), dr.reshape(sol.valid.shape)
    return (dt[sol.valid] <= EXACT_M).all() and (dr[sol.valid] <= EXACT_RAD).all()


def _listed(robot, sol, x, tol):
    """(N,) each row's joint vector x (N, n) is within tol (N,) of a valid solution."""
    d = np.abs(_diff(robot, sol.q, x[:, None])).max(-1)
    return ((d <= tol[:, None]) & sol.valid).any(-1)


FOLD_ARMS = BUNDLED + ["random0", "skew_wrist", "slide"]


@pytest.mark.parametrize("name", FOLD_ARMS)
def test_both_fold_twins_are_listed(name):
    """delta = 1e-12..1e-8 inside a fold: the original and its twin are both listed, and
    every listed solution is exact (module docstring)."""
    robot = _robot(name)
    tested = 0
    for delta in DELTAS:
        T, qa, qb, s = _fold_twins(robot, delta)
        sol = solve(robot, T)
        # A pose the solver calls singular lists a family by representatives: other tests.
        plain = ~(sol.shoulder_singular | sol.wrist_singular)
        assert _exact(robot, T, sol)
        for twin in (qa, qb):
            found = _listed(robot, sol, twin, s / 4)
            assert found[plain].all(), (delta, np.nonzero(plain & ~found)[0])
        tested += int(plain.sum())
    assert tested >= 50, tested  # the walk finds ~20-75 plain folds per arm


#: The arms whose W reaches axis 1 (random0, skew_wrist, slide and the Stanford arm cannot).
AXIS_ARMS = [
    "general6r",
    "kuka_kr6",
    "abb_irb120",
    "abb_irb2400",
    "random1",  # a general (quartic-path) arm: main lost one side of the axis here
]


def _wrist_solutions(robot, q_arm, T, starts=12, seed=0):
    """Distinct q4..q6 reaching T with q1..q3 = q_arm[:, :3] fixed (Newton on the
    orientation from random starts): a list of (k, n) arrays."""
    rng = np.random.default_rng(seed)
    found = [np.zeros((0, robot.n)) for _ in range(len(T))]
    for _ in range(starts):
        q = q_arm.copy()
        q[:, 3:] = rng.uniform(-np.pi, np.pi, (len(T), 3))
        for _ in range(40):
            F = fk_frames(robot, q)
            res = _pose_residual(T, F[:, -1])[:, 3:]
            Jw = F[:, 3:6, :3, 2].swapaxes(-1, -2)
            q[:, 3:] += (np.linalg.pinv(Jw, rcond=1e-12) @ res[..., None])[..., 0]
        err = np.linalg.norm(_pose_residual(T, fk_frames(robot, q)[:, -1]), axis=-1)
        for i in np.nonzero(err < 1e-11)[0]:
            if not (np.abs(wrap(found[i] - q[i])).max(-1) < 1e-6).any():
                found[i] = np.concatenate([found[i], q[i : i + 1]])
    return found


def _in_frame_b(robot, W):
    B = robot.chain[0]
    return (W - B[:3, 3]) @ B[:3, :3]


@pytest.mark.parametrize("name", AXIS_ARMS)
def test_both_sides_of_axis_1_are_listed(name):
    """W 1e-11..1e-8 m from axis 1: the original and the twin across the axis, with every
    wrist solution of each, are listed (module docstring)."""
    robot = _robot(name)
    lo, hi = sampling_ranges(robot)
    rng = np.random.default_rng(0)
    q, ok = _shoulder_search(robot, lo + (hi - lo) * rng.random((120, robot.n)), lo, hi)
    z = fk_frames(robot, q)[:, :-1, :3, 2]
    q = q[ok & (np.linalg.norm(np.cross(z[:, 3], z[:, 5]), axis=-1) > 0.1)]
    assert len(q) >= 20, len(q)
    # L (N, 3, 2): dW/d(q2, q3) in frame B; m keeps W's height, W then moves off the axis.
    W = lambda x: _in_frame_b(robot, _arm(robot, x)[2])  # noqa: E731
    L = np.stack([(W(q + 1e-6 * e) - W(q - 1e-6 * e)) / 2e-6 for e in np.eye(robot.n)[1:3]], -1)
    m = np.stack([-L[:, 2, 1], L[:, 2, 0]], -1)
    m /= np.linalg.norm(m, axis=-1, keepdims=True)
    rate = np.linalg.norm(np.einsum("nij,nj->ni", L[:, :2], m), axis=-1)
    for d in AXIS_DISTANCES:
        qa = q.copy()
        qa[:, 1:3] += (d / rate)[:, None] * m
        T = fk(robot, qa)
        target = _arm(robot, qa)[2]
        qb = q.copy()
        qb[:, 0] += np.pi
        qb[:, 1:3] -= (d / rate)[:, None] * m
        for _ in range(8):  # Newton on W (3 x 3; the q1 column is ~d: a scaling, not a rank loss)
            zz, oo, Wb = _arm(robot, qb)
            J = np.cross(zz, Wb[:, None] - oo).swapaxes(-1, -2)
            qb[:, :3] += np.linalg.solve(J, (target - Wb)[..., None])[..., 0]
        assert (np.linalg.norm(_arm(robot, qb)[2] - target, axis=-1) < 1e-13).all()
        assert (np.abs(wrap(qb[:, 0] - qa[:, 0])) > 1.0).all()  # the other side of the axis
        sol = solve(robot, T)
        assert _exact(robot, T, sol)
        for arm_q in (qa, qb):
            wrists = _wrist_solutions(robot, arm_q, T)
            near = (np.abs(wrap(sol.q[..., :3] - arm_q[:, None, :3])).max(-1) < 1e-3) & sol.valid
            counts = [len(w) for w in wrists]
            assert near.sum(-1).tolist() == counts, d
            assert min(counts) >= 1  # the constructed solution itself, at least


@pytest.mark.parametrize("peer", ["numeric", *sorted(PEER_MODULES)])
@pytest.mark.parametrize("name", ["general6r", "puma560", "kuka_kr6", "ur5", "random0"])
def test_peer_solutions_near_a_fold_are_listed(name, peer):
    """1e-10 inside a fold (twins ~1e-4 apart): every FK-exact solution of the numerical IK
    (256 starts) and, where installed, of EAIK and ik-geo is among ikcheck's."""
    robot = _robot(name)
    adapter = None if peer == "numeric" else peer_adapter(peer, robot)
    T, qa, qb, s = _fold_twins(robot, 1e-10)
    T, s = T[:12], s[:12]
    sol = solve(robot, T)
    if adapter is None:
        theirs = numeric_solutions(robot, T, starts=256, iterations=60, seed=3)
    else:
        theirs = peer_exact(robot, adapter, T, 1e-10)
    checked = 0
    plain = ~(sol.shoulder_singular | sol.wrist_singular)
    for i in np.nonzero(plain)[0]:
        ours = sol.q[i][sol.valid[i]]
        for x in theirs[i]:
            assert np.abs(_diff(robot, ours, x)).max(-1).min() <= s[i] / 2, (i, x)
            checked += 1
    assert checked > 0
