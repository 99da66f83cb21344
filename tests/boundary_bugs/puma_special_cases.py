"""A PUMA 560 IK with special cases at its double roots, each of which can be made wrong.

Test material for ikcheck (issue 19), written for these tests: it is not a copy of
``samples/`` nor of ``tests/independent_iks/``. It solves the bundled PUMA 560
(configs/puma560.yaml, frame 0 at the shoulder, no tool) the way a student who handles
"the degenerate cases" does: the two square roots of the arm (the shoulder's
``rho^2 - d3^2``, the elbow's ``1 - D^2``) are clamped, and where one of them is zero
the IK takes a special branch that returns the merged root once.

``make_ik(bug)`` returns the IK with one defect that shows **only** at the exact double
root (nowhere else does the special branch run):

``flip_at_stretch``     arm stretched or folded (elbow double root): only the no-flip wrist.
``elbow_at_cylinder``   W on the shoulder cylinder (shoulder double root): only elbow "up".
``shoulder_at_stretch`` arm stretched or folded: only the first shoulder (q1 = phi + asin).

``make_ik(None)`` is correct: verify passes it.
"""

from __future__ import annotations

import math

import numpy as np

A2, A3, D3, D4 = 0.4318, 0.0203, 0.15005, 0.4318
L = math.hypot(A3, D4)  # elbow to wrist centre
BETA = math.atan2(D4, A3)
#: How far a cosine or a normalised radicand may overshoot by rounding before the pose is
#: out of reach; and below which a root is taken as double (the special branch).
OVERSHOOT = 1e-9
DOUBLE = 1e-15
BUGS = ("flip_at_stretch", "elbow_at_cylinder", "shoulder_at_stretch")


def _r03(q1: float, q2: float, q3: float) -> np.ndarray:
    """Rotation of frame 3 in frame 0 for alpha = (90, 0, -90) degrees."""
    c1, s1 = math.cos(q1), math.sin(q1)
    c23, s23 = math.cos(q2 + q3), math.sin(q2 + q3)
    # Rz(q1) Rx(90) Rz(q2 + q3) Rx(-90), multiplied out by hand.
    return np.array(
        [
            [c1 * c23, -s1, -c1 * s23],
            [s1 * c23, c1, -s1 * s23],
            [s23, 0.0, c23],
        ]
    )


def _wrists(R36: np.ndarray, both_singular: bool = False) -> list:
    """(q4, q5, q6, name) of R36 = Rz(q4) Ry(-q5) Rz(q6): both wrists; at q5 = 0 one (q4 = 0),
    or with ``both_singular`` also q4 = pi (a fixed-slot IK fills both slots)."""
    s5 = math.hypot(R36[0, 2], R36[1, 2])
    c5 = R36[2, 2]
    if s5 < 1e-12:  # q5 = 0: only q4 + q6 counts
        q6 = math.atan2(R36[1, 0], R36[0, 0])
        one = [(0.0, 0.0, q6, "noflip")]
        return one + [(math.pi, 0.0, q6 - math.pi, "flip")] if both_singular else one
    out = []
    for sign, name in ((1.0, "noflip"), (-1.0, "flip")):
        q5 = math.atan2(sign * s5, c5)
        q4 = math.atan2(-sign * R36[1, 2], -sign * R36[0, 2])
        q6 = math.atan2(-sign * R36[2, 1], sign * R36[2, 0])
        out.append((q4, q5, q6, name))
    return out


def make_ik(bug: str | None = None):
    """The IK function ``ik(T)`` -> (k, 6), with the defect ``bug`` (one of BUGS) or none."""
    if bug is not None and bug not in BUGS:
        raise ValueError(f"unknown bug {bug!r}")

    def ik(T):
        T = np.asarray(T, dtype=float)
        wx, wy, wz = T[:3, 3]  # no tool, d6 = 0: the TCP is the wrist centre
        rho2 = wx * wx + wy * wy
        radicand = rho2 - D3 * D3
        if radicand < -OVERSHOOT * D3 * D3:
            return np.zeros((0, 6))
        on_cylinder = radicand <= DOUBLE * D3 * D3
        phi = math.atan2(wy, wx)
        x2 = math.sqrt(max(radicand, 0.0))
        shoulders = [(phi + math.atan2(D3, x2), x2)]
        if not on_cylinder:
            shoulders.append((phi + math.atan2(D3, -x2), -x2))
        D = (x2 * x2 + wz * wz - A2 * A2 - L * L) / (2 * A2 * L)
        if abs(D) > 1 + OVERSHOOT:
            return np.zeros((0, 6))
        stretched = abs(D) >= 1 - DOUBLE
        D = min(1.0, max(-1.0, D))
        if stretched and bug == "shoulder_at_stretch":
            shoulders = shoulders[:1]
        rows = []
        for q1, x in shoulders:
            gamma = math.acos(D)
            elbows = [gamma] if stretched else [gamma, -gamma]
            if on_cylinder and bug == "elbow_at_cylinder":
                elbows = elbows[:1]
            for g in elbows:
                q3 = g - BETA
                q2 = math.atan2(wz, x) - math.atan2(L * math.sin(g), A2 + L * math.cos(g))
                R36 = _r03(q1, q2, q3).T @ T[:3, :3]
                for q4, q5, q6, name in _wrists(R36):
                    if stretched and bug == "flip_at_stretch" and name == "flip":
                        continue
                    rows.append((q1, q2, q3, q4, q5, q6))
        return np.array(rows, dtype=float).reshape(-1, 6)

    return ik


ik = make_ik()
