"""UR-family IK by EAIK (``pip install eaik``; tested with 1.2.2), from the D-H table.

``eaik.IK_DH.DhRobot(alpha, a, d)`` classifies the UR as "6R-THREE_INNER_PARALLEL"
and solves it in closed form (subproblems). The wrapper undoes base and tool, keeps
the solutions EAIK does not flag as least squares (``is_LS``), and subtracts the
table's theta offsets. Works for any arm EAIK solves exactly (the spherical-wrist
ones too), not for a general 6R ("6R-Unknown Kinematic Class").

What it misses: EAIK returns one member of a singular family (q5 = 0), and at an
exact fold it returns the double root, or a least-squares row that is dropped here,
as rounding decides (verify's notes). Bugs are emulated around the library.
"""
import numpy as np

from peer_dh import flange, model

BUGS = (None, "elbow_sign", "missing_flip", "atan", "unreachable", "duplicates")


def _build(al, a, d):
    from eaik.IK_DH import DhRobot

    return DhRobot(al, a, d)


def make_ik(bug=None):
    if bug not in BUGS:
        raise ValueError(f"unknown bug {bug!r}")

    def ik(T, robot):
        bot, th = model("eaik", robot, _build)
        sol = bot.IK(flange(T, robot))
        Q = np.asarray(sol.Q, dtype=float).reshape(-1, 6)
        ls = np.asarray(sol.is_LS, dtype=bool).reshape(-1)
        if bug != "unreachable":  # the bug keeps EAIK's least-squares rows too
            Q = Q[~ls]
        Q = Q - th
        if bug == "elbow_sign":  # q2 of the rows with q3 < 0 computed as for q3 > 0
            Q[Q[:, 2] < 0, 1] += 0.1
        if bug == "missing_flip":  # wrist-down (sin q5 < 0) rows not returned
            Q = Q[np.sin(Q[:, 4]) >= 0]
        if bug == "atan":
            Q[:, 0] = np.arctan(np.tan(Q[:, 0]))
        if bug == "duplicates" and len(Q):
            Q = np.vstack([Q[:1], Q])
        return Q

    return ik


ik = make_ik()
