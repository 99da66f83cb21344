"""PUMA 560 IK that decides the reach branch by branch, unclamped (roboticstoolbox's style).

Written independently of samples/, ikcheck's reference solver and the other IKs of this
folder. Each shoulder branch works only from its own quantities, as Paul and Zhang's
per-configuration solution does (roboticstoolbox's ``ikine_a``): q1 from the shoulder
offset, then the wrist centre's coordinates in that shoulder's arm plane, computed from
cos q1 and sin q1 (``x``), then the elbow's cosine from ``x^2 + z^2``, tested against
+-1 without clamping. In exact arithmetic both shoulders have the same ``x^2 + z^2`` (the
elbow equation is shared); in floating point they differ by a few ulps, so at a pose
exactly on the workspace boundary one shoulder may find its (merged) elbow and the other
not. That answer is no pose's solution set (docs/verify.md), and verify fails it;
anywhere a measurable distance from the boundary the IK is correct.

Geometry (standard D-H of configs/puma560.yaml, metres): W = p (d6 = 0). Frame 1: x1 =
c1 Wx + s1 Wy, y1 = Wz, z1 = s1 Wx - c1 Wy = d3. In frame 2 the wrist centre is (u, v, d3)
with u = a3 c3 - d4 s3, v = a3 s3 + d4 c3, so (x1, y1) = Rot(q2) (a2 + u, v) and
x1^2 + y1^2 = a2^2 + L^2 + 2 a2 u (L^2 = a3^2 + d4^2), u = L cos(q3 + atan2(d4, a3)).
The wrist: R36 = R03^T R = Rz(q4) Ry(-q5) Rz(q6).
"""
import numpy as np

A2, A3, D3, D4 = 0.4318, 0.0203, 0.15005, 0.4318
L = np.hypot(A3, D4)
PHI = np.arctan2(D4, A3)


def _rot_dh(theta, alpha):
    """The rotation of one D-H step (3, 3)."""
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([[ct, -st * ca, st * sa], [st, ct * ca, -ct * sa], [0.0, sa, ca]])


def _shoulders(wx, wy):
    """Both q1 (rad) with s1 Wx - c1 Wy = d3, or none when W is inside the offset."""
    rho = np.hypot(wx, wy)
    if rho < D3:
        return []
    beta, gamma = np.arctan2(wy, wx), np.arcsin(D3 / rho)
    return [beta + gamma, beta + np.pi - gamma]


def _wrists(R36):
    """(q4, q5, q6) for both wrist flips of R36 = Rz(q4) Ry(-q5) Rz(q6)."""
    out = []
    s5 = np.hypot(R36[0, 2], R36[1, 2])
    for sign in (1.0, -1.0):
        q5 = np.arctan2(sign * s5, R36[2, 2])
        q4 = np.arctan2(-sign * R36[1, 2], -sign * R36[0, 2])
        # second row of Rz(q4)^T R36 = Ry(-q5) Rz(q6) is (s6, c6, 0): q6 whatever q4 is
        c4, s4 = np.cos(q4), np.sin(q4)
        q6 = np.arctan2(c4 * R36[1, 0] - s4 * R36[0, 0], c4 * R36[1, 1] - s4 * R36[0, 1])
        out.append((q4, q5, q6))
    return out


def ik(T, robot=None):
    """Every solution of the pose T (4, 4) of configs/puma560.yaml: (M, 6) rad, M <= 8."""
    T = np.asarray(T, dtype=float)
    if robot is not None:
        T = np.linalg.solve(np.asarray(robot["base"], float), T) @ np.linalg.inv(
            np.asarray(robot["tool"], float))
    R, (wx, wy, wz) = T[:3, :3], T[:3, 3]
    rows = []
    for q1 in _shoulders(wx, wy):
        c1, s1 = np.cos(q1), np.sin(q1)
        x1 = c1 * wx + s1 * wy  # this shoulder's own reach, from its own cos and sin
        ratio = ((x1 * x1 + wz * wz) - A2 * A2 - L * L) / (2.0 * A2 * L)
        if abs(ratio) > 1.0:  # no clamp: this shoulder reaches, or not, as it rounds
            continue
        for elbow in (1.0, -1.0):
            q3 = elbow * np.arccos(ratio) - PHI
            u = A3 * np.cos(q3) - D4 * np.sin(q3)
            v = A3 * np.sin(q3) + D4 * np.cos(q3)
            q2 = np.arctan2(wz, x1) - np.arctan2(v, A2 + u)
            R03 = _rot_dh(q1, np.pi / 2) @ _rot_dh(q2, 0.0) @ _rot_dh(q3, -np.pi / 2)
            for q4, q5, q6 in _wrists(R03.T @ R):
                rows.append([q1, q2, q3, q4, q5, q6])
    return np.array(rows, dtype=float).reshape(-1, 6)
