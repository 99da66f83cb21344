"""UR-family IK, all 8 configurations at once as numpy arrays, clamped, fixed slots.

Written independently of samples/ and of ikcheck's reference solver (neither
was read); the family and the D-H reading are those of ``ur_classic.py``
(alpha = 90, 0, 0, 90, -90, alpha6 deg, a1 = a4 = a5 = a6 = 0), the formulas
another textbook's:

    t1 = atan2(p5y, p5x) + pi/2 +- acos(off / r)        (sin(t1 - phi) = off / r)
    t5 = +-acos((z1 . p - off) / d6)                    (z1 . p = off + d6 c5)
    t6 = atan2(-(y6' . z1) / s5, (x6' . z1) / s5)       (x6', y6' columns of R Rx(-alpha6))
    [x; y] = [[k1, -k2], [k2, k1]] [c2; s2],  k1 = a2 + a3 c3, k2 = a3 s3
    c3 = (x^2 + y^2 - a2^2 - a3^2) / (2 a2 a3),  t4 = t234 - t2 - t3.

Deliberate style: every configuration is a slot of an (8,) array, shoulder x
wrist x elbow; cosines clipped to [-1, 1] and a configuration refused only when
the unclipped cosine is beyond 1 + 1e-9; always 8 rows, a configuration that
does not exist is a row of NaN (docs/tested-ik.md, fixed slots).  t6 by atan2
of the signed numerators (no division by s5).  At the wrist singularity (|s5| <
1e-10 from the orientation: the acos of the position formula resolves q5 only to ~1e-7
there, and a test on it missed the singularity of ur10e seed 7004 case 666, where a t6
made of rounding put the elbow out of reach) q5 = 0 or pi and t6 is free for the flange but moves
frame 4 on a circle of radius d5: the t6 of a 48-value grid whose elbow cosine is
smallest, so the elbow reaches whenever some t6 does.
"""
import numpy as np

from ur_classic import flange_pose, ur_table

BUGS = (None, "elbow_sign", "missing_flip", "atan", "unreachable", "duplicates",
        "inner_boundary", "q6_threshold", "wrist_sign")
SLACK = 1e-9

# slot k: shoulder = SH[k], wrist = WR[k], elbow = EL[k]
SH = np.repeat([1.0, -1.0], 4)
WR = np.tile(np.repeat([1.0, -1.0], 2), 2)
EL = np.tile([1.0, -1.0], 4)


def _dh_batch(theta, d, a, alpha):
    """(K, 4, 4) standard D-H transforms for the angles theta (K,)."""
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    K = len(theta)
    A = np.zeros((K, 4, 4))
    A[:, 0, 0], A[:, 0, 1], A[:, 0, 2], A[:, 0, 3] = ct, -st * ca, st * sa, a * ct
    A[:, 1, 0], A[:, 1, 1], A[:, 1, 2], A[:, 1, 3] = st, ct * ca, -ct * sa, a * st
    A[:, 2, 1], A[:, 2, 2], A[:, 2, 3] = sa, ca, d
    A[:, 3, 3] = 1.0
    return A


def _inv_batch(A):
    out = np.zeros_like(A)
    Rt = np.swapaxes(A[:, :3, :3], 1, 2)
    out[:, :3, :3] = Rt
    out[:, :3, 3] = -np.einsum("kij,kj->ki", Rt, A[:, :3, 3])
    out[:, 3, 3] = 1.0
    return out


#: |sin q5| (from the orientation) below this: the wrist singularity.
SINGULAR = 1e-10
#: The t6 tried there.
GRID = np.linspace(-np.pi, np.pi, 48, endpoint=False)


def _planar(T06, t1, t5, t6, a, al, d):
    """Per slot (K,): T14 = A1^-1 T06 A6^-1 A5^-1, t234, the planar target x, y, the
    elbow cosine c3."""
    T14 = _inv_batch(_dh_batch(t1, d[0], a[0], al[0])) @ T06 \
        @ _inv_batch(_dh_batch(t6, d[5], a[5], al[5])) \
        @ _inv_batch(_dh_batch(t5, d[4], a[4], al[4]))
    x, y = T14[:, 0, 3], T14[:, 1, 3]
    c3 = (x * x + y * y - a[1] ** 2 - a[2] ** 2) / (2 * a[1] * a[2])
    return T14, np.arctan2(T14[:, 1, 0], T14[:, 0, 0]), x, y, c3


def make_ik(bug=None):
    if bug not in BUGS:
        raise ValueError(f"unknown bug {bug!r}")

    def ik(T, robot):
        a, al, d, th0 = ur_table(robot)
        T06 = flange_pose(T, robot)
        R, p = T06[:3, :3], T06[:3, 3]
        ca6, sa6 = np.cos(al[5]), np.sin(al[5])
        Rp = R @ np.array([[1.0, 0.0, 0.0], [0.0, ca6, sa6], [0.0, -sa6, ca6]])  # R Rx(-alpha6)
        p5 = p - d[5] * Rp[:, 2]
        off = d[1] + d[2] + d[3]
        r = np.hypot(p5[0], p5[1])
        ok = np.ones(8, dtype=bool)
        with np.errstate(divide="ignore", invalid="ignore"):
            c1 = off / r
        if not abs(c1) <= 1 + SLACK and bug != "unreachable":
            ok[:] = False
        phi = np.arctan(p5[1] / p5[0]) if bug == "atan" else np.arctan2(p5[1], p5[0])
        t1 = phi + np.pi / 2 - SH * np.arccos(np.clip(c1, -1.0, 1.0))
        z1 = np.stack([np.sin(t1), -np.cos(t1), np.zeros(8)], axis=1)  # (8, 3)
        c5 = (z1 @ p - off) / d[5]
        t5 = WR * np.arccos(np.clip(c5, -1.0, 1.0))
        s5 = np.sin(t5)
        xs, ys = z1 @ Rp[:, 0], z1 @ Rp[:, 1]
        sg = np.ones(8) if bug == "wrist_sign" else WR  # the sign of s5 (either at s5 = 0)
        t6 = np.arctan2(-sg * ys, sg * xs)
        if bug == "q6_threshold":
            t6 = np.where(np.abs(s5) < 1e-6, 0.0, t6)
        if bug != "q6_threshold":
            # singular wrist (q5 = 0 or pi): told by the orientation, |(x6' . z1, y6' . z1)|
            # = |s5| exact to rounding (the acos of the position formula fixes q5 only to
            # ~1e-7 there); q5 = 0 or pi exactly, and t6 free, but frame 4 moves with it,
            # so the t6 of GRID whose elbow is most inside reach
            sing = np.flatnonzero(np.hypot(xs, ys) < SINGULAR)
            t5[sing] = np.where(c5[sing] >= 0, 0.0, np.pi)
            if len(sing):
                k = len(GRID)
                cand = _planar(T06, np.repeat(t1[sing], k), np.repeat(t5[sing], k),
                               np.tile(GRID, len(sing)), a, al, d)[4].reshape(-1, k)
                t6[sing] = GRID[np.argmin(np.abs(cand), axis=1)]
        T14, t234, x, y, c3 = _planar(T06, t1, t5, t6, a, al, d)
        if bug != "unreachable":
            ok &= np.abs(c3) <= 1 + SLACK
        if bug == "inner_boundary":
            D = np.hypot(x, y)
            ok &= (D <= abs(a[1] + a[2]) - 1e-6) & (D >= abs(a[1] - a[2]) + 1e-6)
        t3 = EL * np.arccos(np.clip(c3, -1.0, 1.0))
        k1 = a[1] + a[2] * np.cos(t3)
        k2 = a[2] * np.sin(t3)
        if bug == "elbow_sign":  # the elbow-down slots' t2 from the other elbow's k2
            k2 = np.where(EL < 0, -k2, k2)
        t2 = np.arctan2(k1 * y - k2 * x, k1 * x + k2 * y)
        t4 = t234 - t2 - t3
        out = np.stack([t1, t2, t3, t4, t5, t6], axis=1) - np.asarray(th0)
        if bug == "missing_flip":
            ok &= WR > 0
        out[~ok] = np.nan
        if bug == "duplicates" and ok.any():
            out = np.vstack([out[ok][:1], out])
        return out

    return ik


ik = make_ik()
