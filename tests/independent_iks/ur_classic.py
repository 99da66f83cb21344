"""UR-family IK, the classic closed form, unclamped reach radicands.

Written independently of samples/ and of ikcheck's reference solver (neither
was read): derived from the standard D-H table of docs/robot-file.md,
``A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``, for the family of
configs/ur5.yaml, ur3e.yaml, ur10e.yaml, read from ``robot["joints"]``:

    alpha = (90, 0, 0, 90, -90, alpha6) deg, a1 = a4 = a5 = a6 = 0,
    a2, a3, d1, d2, d3, d4, d5, d6, theta offsets any.

Derivation.  T06 = base^-1 T tool^-1, R = R06, p its origin.  Axis 6 in the
base is z5 = R (0, sin alpha6, cos alpha6); the origin of frame 5 is
p5 = p - d6 z5.  Axes 2, 3, 4 are z1 = (sin t1, -cos t1, 0); frames 1, 2, 3
lie in the plane z1 . x = 0 and frame 4 and 5 at z1 . x = off = d2 + d3 + d4
(z4 is normal to z1).  So z1 . p5 = off: with (x, y) = p5's, r = hypot(x, y),
    t1 = atan2(y, x) + atan2(off, +-sqrt(r^2 - off^2))       (shoulder left/right).
With alpha4 = 90 deg, y4 = z1, and z5 = -s5 x4 + c5 y4, so c5 = z1 . z5; in
frame 6, v = Rx(alpha6) R^T z1 = (s5 c6, -s5 s6, c5):
    t5 = atan2(+-hypot(vx, vy), vz),  t6 = atan2(-vy / s5, vx / s5)  (wrist up/down),
t6 free when s5 = 0 (the wrist singularity: any t6 turns the flange alike, t2 + t3 +
t4 makes up), but frame 4 moves on a circle of radius d5 with it, so the elbow reaches
for some t6 only: there the t6 of a 10-deg grid whose elbow cosine is smallest.
Then T14 = A1^-1 T06 A6^-1 A5^-1 = A2 A3 A4 = Rz(t234) Rx(90) with origin
(a2 c2 + a3 c23, a2 s2 + a3 s23, off): a planar 2-link for t2, t3 (elbow
+-acos), t4 = t234 - t2 - t3.  Joint values q_i = t_i - theta_i.

Deliberate style: plain loops over the 2 x 2 x 2 branches; a negative shoulder
radicand returns nothing at once and an elbow cosine beyond +-1 drops that
(shoulder, wrist) branch, with no tolerance and no clamp; both roots always
returned, even when equal.  q5 by atan2 (a unit vector's components), so it
needs no clamp.
"""
import math

import numpy as np

BUGS = (None, "elbow_sign", "missing_flip", "atan", "unreachable", "duplicates",
        "inner_boundary", "q5_acos", "q6_threshold", "wrist_sign")


def dh(theta, d, a, alpha):
    """Standard D-H link transform (4, 4)."""
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct],
                     [st, ct * ca, -ct * sa, a * st],
                     [0.0, sa, ca, d],
                     [0.0, 0.0, 0.0, 1.0]])


def rigid_inv(A):
    """Inverse of a rigid transform (4, 4)."""
    out = np.eye(4)
    out[:3, :3] = A[:3, :3].T
    out[:3, 3] = -A[:3, :3].T @ A[:3, 3]
    return out


def ur_table(robot):
    """(a, alpha, d, theta) lists of a UR-family robot dict; refuses any other arm."""
    J = robot["joints"]
    if robot.get("convention", "dh") != "dh" or len(J) != 6 or \
            any(j["type"] != "revolute" for j in J):
        raise ValueError("a 6R arm in standard D-H only")
    a = [float(j["a"]) for j in J]
    al = [float(j["alpha"]) for j in J]
    d = [float(j["d"]) for j in J]
    th = [float(j["theta"]) for j in J]
    want = (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2)
    if any(abs(x - w) > 1e-12 for x, w in zip(al, want)) or a[0] or a[3] or a[4] or a[5]:
        raise ValueError("not an arm of the UR family (alpha 90, 0, 0, 90, -90)")
    return a, al, d, th


def flange_pose(T, robot):
    """base^-1 T tool^-1 (4, 4)."""
    base = np.asarray(robot["base"], float)
    tool = np.asarray(robot["tool"], float)
    return rigid_inv(base) @ np.asarray(T, float) @ rigid_inv(tool)


#: |sin q5| below this is the wrist singularity (q5 = 0 or pi to rounding): t6 is free
SINGULAR = 1e-10
#: The t6 tried there (10 deg apart).
GRID = [math.radians(k) for k in range(-180, 180, 10)]


def _planar(T06, t1, t5, t6, a, al, d):
    """T14 = A1^-1 T06 A6^-1 A5^-1, t234, the planar target (x, y) and the elbow cosine."""
    T14 = rigid_inv(dh(t1, d[0], a[0], al[0])) @ T06 \
        @ rigid_inv(dh(t6, d[5], a[5], al[5])) @ rigid_inv(dh(t5, d[4], a[4], al[4]))
    x, y = T14[0, 3], T14[1, 3]
    c3 = (x * x + y * y - a[1] ** 2 - a[2] ** 2) / (2 * a[1] * a[2])
    return T14, math.atan2(T14[1, 0], T14[0, 0]), x, y, c3


def make_ik(bug=None):
    if bug not in BUGS:
        raise ValueError(f"unknown bug {bug!r}")

    def ik(T, robot):
        a, al, d, th0 = ur_table(robot)
        T06 = flange_pose(T, robot)
        R, p = T06[:3, :3], T06[:3, 3]
        z5 = R @ np.array([0.0, math.sin(al[5]), math.cos(al[5])])
        p5 = p - d[5] * z5
        off = d[1] + d[2] + d[3]
        rad = p5[0] ** 2 + p5[1] ** 2 - off ** 2
        if rad < 0.0:
            if bug != "unreachable":
                return np.zeros((0, 6))
            rad = 0.0
        rows = []
        for sh in (1.0, -1.0):
            if bug == "atan":
                phi = math.atan(p5[1] / p5[0])
            else:
                phi = math.atan2(p5[1], p5[0])
            t1 = phi + math.atan2(off, sh * math.sqrt(rad))
            z1 = np.array([math.sin(t1), -math.cos(t1), 0.0])
            ca6, sa6 = math.cos(al[5]), math.sin(al[5])
            u = R.T @ z1
            v = (u[0], ca6 * u[1] - sa6 * u[2], sa6 * u[1] + ca6 * u[2])
            s5abs = math.hypot(v[0], v[1])
            for wr in (1.0, -1.0):
                if bug == "missing_flip" and wr < 0:
                    continue
                if bug == "q5_acos":
                    # textbook: c5 = (z1 . p - off) / d6, acos unclamped
                    c5 = (float(z1 @ p) - off) / d[5]
                    if abs(c5) > 1.0:
                        continue
                    t5 = wr * math.acos(c5)
                else:
                    t5 = math.atan2(wr * s5abs, v[2])
                if bug == "wrist_sign":
                    t6 = math.atan2(-v[1], v[0])
                elif bug == "q6_threshold" and s5abs < 1e-6:
                    t6 = 0.0
                else:
                    t6 = math.atan2(-wr * v[1], wr * v[0])
                if s5abs < SINGULAR and bug != "q6_threshold":
                    # any t6 turns the flange the same, but moves frame 4 on a circle of
                    # radius d5: take the one whose elbow is the most inside its reach
                    t6 = min(GRID, key=lambda t: abs(_planar(T06, t1, t5, t, a, al, d)[4]))
                T14, t234, x, y, c3 = _planar(T06, t1, t5, t6, a, al, d)
                if bug == "inner_boundary":
                    r2 = math.hypot(x, y)
                    if r2 > abs(a[1] + a[2]) - 1e-6 or r2 < abs(a[1] - a[2]) + 1e-6:
                        continue
                if abs(c3) > 1.0:
                    if bug != "unreachable":
                        continue
                    c3 = max(-1.0, min(1.0, c3))
                for el in (1.0, -1.0):
                    t3 = el * math.acos(c3)
                    t2 = math.atan2(y, x) - math.atan2(a[2] * math.sin(t3),
                                                       a[1] + a[2] * math.cos(t3))
                    if bug == "elbow_sign" and el < 0:
                        t2 = math.atan2(y, x) + math.atan2(a[2] * math.sin(t3),
                                                           a[1] + a[2] * math.cos(t3))
                    t4 = t234 - t2 - t3
                    rows.append([t1 - th0[0], t2 - th0[1], t3 - th0[2], t4 - th0[3],
                                 t5 - th0[4], t6 - th0[5]])
        out = np.array(rows, dtype=float).reshape(-1, 6)
        if bug == "duplicates" and len(out):
            out = np.vstack([out[:1], out])
        return out

    return ik


ik = make_ik()
