"""UR-family IK in controller style: ``ik_one(T, robot, shoulder, wrist, elbow)``.

Written independently of samples/ and of ikcheck's reference solver (neither
was read); the family and the D-H reading are those of ``ur_classic.py``.  A
robot controller asks for one configuration, named by three +-1 flags, and
gets one joint vector or None; ``ik`` collects the 8 calls.  Each call
recomputes everything from the pose.  Every angle with two roots comes from one
helper, ``trig_solve(a, b, c, flag)``: the root of a cos t + b sin t = c with
t = atan2(b, a) + flag acos(c / hypot(a, b)), the cosine accepted within 1e-10
of +-1 and clamped.

    shoulder:  -p5y cos t1 + p5x sin t1 = off
    wrist:     cos t5 = z1 . z6',  t5 = atan2(flag |z1 x z6'|, z1 . z6')
    elbow:     2 a2 a3 cos t3 = x^2 + y^2 - a2^2 - a3^2
    t2 from (x, y) = Rz(t2) (a2 + a3 c3, a3 s3).  When |s5| < 1e-12 (the wrist
    singularity; 1e-12 turns the TCP by at most pi 1e-12) any t6 turns the flange
    alike, but frame 4 moves on a circle of radius d5 with it: t6 = 0 if its elbow
    cosine is within 0.99, else the first 5-deg step that is, else the most inside.

Joint values are reduced to (-pi, pi] and the vectors with a value beyond the
robot's limits (in every 2 pi turn) are left out, as a controller does.
"""
import math

import numpy as np

from ur_classic import dh, flange_pose, rigid_inv, ur_table

BUGS = (None, "elbow_sign", "missing_flip", "atan", "unreachable", "duplicates",
        "inner_boundary", "q6_threshold", "wrist_sign")
SLACK = 1e-10


def trig_solve(a, b, c, flag, always_clamp=False):
    """The root t of a cos t + b sin t = c picked by flag (+-1); None if none."""
    h = math.hypot(a, b)
    if h == 0.0:
        return None
    k = c / h
    if abs(k) > 1 + SLACK and not always_clamp:
        return None
    return math.atan2(b, a) + flag * math.acos(max(-1.0, min(1.0, k)))


def _wrap(t):
    return math.atan2(math.sin(t), math.cos(t)) if abs(t) > math.pi else t


def _in_limits(q, robot):
    for qi, j in zip(q, robot["joints"]):
        lim = j["limits"]
        if lim is None:
            continue
        lo, hi = lim
        # some turn qi + 2 pi k inside [lo, hi]
        k = math.ceil((lo - qi) / (2 * math.pi) - 1e-12)
        if qi + 2 * math.pi * k > hi + 1e-12:
            return False
    return True


def _t14(T06, t1, t5, t6, a, al, d):
    """T14 = A1^-1 T06 A6^-1 A5^-1 (4, 4)."""
    return rigid_inv(dh(t1, d[0], a[0], al[0])) @ T06 \
        @ rigid_inv(dh(t6, d[5], a[5], al[5])) @ rigid_inv(dh(t5, d[4], a[4], al[4]))


def _elbow(T14, a):
    """The elbow cosine of the planar target of T14."""
    x, y = T14[0, 3], T14[1, 3]
    return (x * x + y * y - a[1] ** 2 - a[2] ** 2) / (2 * a[1] * a[2])


def make_ik(bug=None):
    if bug not in BUGS:
        raise ValueError(f"unknown bug {bug!r}")
    clamp_all = bug == "unreachable"

    def ik_one(T, robot, shoulder, wrist, elbow):
        a, al, d, th0 = ur_table(robot)
        T06 = flange_pose(T, robot)
        R, p = T06[:3, :3], T06[:3, 3]
        z6 = R @ np.array([0.0, math.sin(al[5]), math.cos(al[5])])
        p5 = p - d[5] * z6
        off = d[1] + d[2] + d[3]
        t1 = trig_solve(-p5[1], p5[0], off, shoulder, always_clamp=clamp_all)
        if t1 is None:
            return None
        if bug == "atan":
            # the same equation with atan: atan(b / a) is off by pi when a < 0
            h = math.hypot(p5[0], p5[1])
            t1 = math.atan(-p5[0] / p5[1]) + shoulder * math.acos(max(-1.0, min(1.0, off / h)))
        z1 = np.array([math.sin(t1), -math.cos(t1), 0.0])
        c5 = float(z1 @ z6)
        s5 = float(np.linalg.norm(np.cross(z1, z6)))
        t5 = math.atan2(wrist * s5, c5)
        # z1 in frame 6 (Rx(alpha6) R^T z1) = (s5 c6, -s5 s6, c5)
        u = R.T @ z1
        ca6, sa6 = math.cos(al[5]), math.sin(al[5])
        vx, vy = u[0], ca6 * u[1] - sa6 * u[2]
        sw = 1.0 if bug == "wrist_sign" else wrist
        lim6 = 1e-6 if bug == "q6_threshold" else 1e-12
        if s5 >= lim6:
            t6 = math.atan2(-sw * vy, sw * vx)
        else:  # singular: t6 = 0, unless its elbow is not well inside the reach
            tries = [0.0] if bug == "q6_threshold" else [0.0] + [math.radians(k) for k in
                                                                range(5, 360, 5)]
            best = None
            for t6 in tries:
                c3 = _elbow(_t14(T06, t1, t5, t6, a, al, d), a)
                if abs(c3) <= 0.99:
                    break
                if best is None or abs(c3) < best[0]:
                    best = (abs(c3), t6)
            else:
                t6 = best[1]
        T14 = _t14(T06, t1, t5, t6, a, al, d)
        t234 = math.atan2(T14[1, 0], T14[0, 0])
        x, y = T14[0, 3], T14[1, 3]
        if bug == "inner_boundary":
            D = math.hypot(x, y)
            if D > abs(a[1] + a[2]) - 1e-6 or D < abs(a[1] - a[2]) + 1e-6:
                return None
        # 2 a2 a3 cos t3 + 0 sin t3 = x^2 + y^2 - a2^2 - a3^2
        t3 = trig_solve(2 * a[1] * a[2], 0.0, x * x + y * y - a[1] ** 2 - a[2] ** 2, elbow,
                        always_clamp=clamp_all)
        if t3 is None:
            return None
        k1, k2 = a[1] + a[2] * math.cos(t3), a[2] * math.sin(t3)
        if bug == "elbow_sign" and elbow < 0:
            k2 = -k2
        t2 = math.atan2(y, x) - math.atan2(k2, k1)
        t4 = t234 - t2 - t3
        th = (t1, t2, t3, t4, t5, t6)
        return [_wrap(t - o) for t, o in zip(th, th0)]

    def ik(T, robot):
        rows = []
        for shoulder in (1, -1):
            for wrist in (1, -1):
                if bug == "missing_flip" and wrist < 0:
                    continue
                for elbow in (1, -1):
                    q = ik_one(T, robot, shoulder, wrist, elbow)
                    if q is not None and _in_limits(q, robot):
                        rows.append(q)
        if bug == "duplicates" and rows:
            rows.insert(0, list(rows[0]))
        return np.array(rows, dtype=float).reshape(-1, 6)

    ik.ik_one = ik_one
    return ik


ik = make_ik()
