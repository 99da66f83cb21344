"""One-solution IKs of the PUMA 560 for tests/test_one_solution.py.

``one_config``: one configuration (controller flags shoulder, elbow, wrist = +1) of the
independent closed form tests/independent_iks/puma_per_config.py, falling back to the
other flags when that one does not exist: a correct one-solution IK. ``off_pose``: the
same row moved by 1e-3 rad in q1 (a row off its pose). ``nearest(T, robot, q0)``: the
configuration nearest to the start (a controller's choice). ``busy_50us``: an IK that
spends exactly 50 µs of busy-waiting (time.perf_counter) in each call, and returns nothing.
"""

import itertools
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "independent_iks"))
from puma_per_config import ik_one  # noqa: E402

FLAGS = list(itertools.product((1, -1), repeat=3))
NONE = np.zeros((0, 6))


def _flange(T, robot):
    B, tool = np.asarray(robot["base"], float), np.asarray(robot["tool"], float)
    return np.linalg.inv(B) @ np.asarray(T, float) @ np.linalg.inv(tool)


def _all(T, robot):
    rows = [ik_one(_flange(T, robot), *f) for f in FLAGS]
    return [q for q in rows if q is not None]


def one_config(T, robot):
    rows = _all(T, robot)
    return np.array(rows[:1]).reshape(-1, 6)


def off_pose(T, robot):
    q = one_config(T, robot)
    q[:, 0] += 1e-3
    return q


def nearest(T, robot, q0):
    rows = _all(T, robot)
    if not rows:
        return np.zeros((0, 6))
    gaps = [np.abs(np.angle(np.exp(1j * (q - q0)))).max() for q in rows]
    return np.array([rows[int(np.argmin(gaps))]])


def first_of_all(T, robot, q0):
    """Ignores q0: the first configuration, whatever the start."""
    return one_config(T, robot)


def busy_50us(T):
    """50 µs of busy-waiting and no solution (only the time matters)."""
    end = time.perf_counter() + 50e-6
    while time.perf_counter() < end:
        pass
    return NONE


def _fk(robot, q):
    """The TCP pose of joint vector ``q`` (6,) from the robot dict's standard D-H table."""
    T = np.asarray(robot["base"], float)
    for j, qj in zip(robot["joints"], q):
        ct, st = np.cos(j["theta"] + qj), np.sin(j["theta"] + qj)
        ca, sa = np.cos(j["alpha"]), np.sin(j["alpha"])
        T = T @ np.array(
            [[ct, -st * ca, st * sa, j["a"] * ct], [st, ct * ca, -ct * sa, j["a"] * st],
             [0, sa, ca, j["d"]], [0, 0, 0, 1]]
        )
    return T @ np.asarray(robot["tool"], float)


def _pose_error(A, B):
    """(6,) position difference and small-angle rotation difference of two poses."""
    dR = A[:3, :3] @ B[:3, :3].T
    w = 0.5 * np.array([dR[2, 1] - dR[1, 2], dR[0, 2] - dR[2, 0], dR[1, 0] - dR[0, 1]])
    return np.concatenate([A[:3, 3] - B[:3, 3], w])


#: How far ``fold_drift`` leaves q3 off the elbow's double root (rad): within sqrt of the
#: joint tolerance (1e-3), as a numerical solver stopping on a small pose error leaves it.
FOLD_DRIFT = 8e-4


def fold_drift(T, robot, q0):
    """A numerical solver's answer at the stretched or folded arm: the configuration nearest
    to the start, but with q3 ``FOLD_DRIFT`` along the fold and the other joints solved by
    Gauss-Newton for the rest of the pose. The position then misses by ~FOLD_DRIFT^2 x the
    arm's length (~3e-7 m, within the tolerance), the orientation not at all: the wrist
    makes up for the arm's turn, by ~FOLD_DRIFT / |sin q5| in q4 and q6. Elsewhere (both
    elbows apart) the closed-form row, as ``nearest``."""
    row = nearest(T, robot, q0)
    if not len(row):
        return row
    q = row[0].copy()
    flange = _flange(T, robot)
    shoulder = 1 if ik_one(flange, 1, 1, 1) is not None and np.allclose(
        ik_one(flange, 1, 1, 1)[0], q[0]) else -1
    up, down = ik_one(flange, shoulder, 1, 1), ik_one(flange, shoulder, -1, 1)
    if up is None or down is None or abs(up[2] - down[2]) > 1e-6:
        return row  # not at the fold
    q[2] += FOLD_DRIFT
    free = [0, 1, 3, 4, 5]
    T = np.asarray(T, float)
    for _ in range(8):
        e = _pose_error(_fk(robot, q), T)
        J = np.empty((6, 5))
        for k, j in enumerate(free):
            dq = q.copy()
            dq[j] += 1e-7
            J[:, k] = (_pose_error(_fk(robot, dq), T) - e) / 1e-7
        q[free] -= np.linalg.lstsq(J, e, rcond=None)[0]
    return q[None]
