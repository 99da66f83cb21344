"""A fixed-slot PUMA 560 IK: always 8 rows, NaN in the slots whose configuration does not
exist (the way opw_kinematics and many controller libraries answer).

Test material for ikcheck (issue 19), written for these tests. Slot order: shoulder
(q1 = phi + asin, then the other) x elbow (+acos, -acos) x wrist (no flip, flip). An
unreachable pose gets 8 rows of NaN; at a double root both slots hold the merged root.

``make_ik(bug)``, one injected defect each:

``atan``         q1 from atan(Wy / Wx): wrong rows when Wx < 0.
``nan_flip``     the flip slots are always NaN: the flip configurations are missing.
``duplicate``    slot 8 repeats slot 1 at every reachable pose.
``partial_nan``  q6 of slot 8 is NaN: a row that mixes NaN and numbers (invalid).
``inf``          q6 of slot 8 is inf (invalid).
"""

from __future__ import annotations

import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from puma_special_cases import A2, BETA, D3, L, OVERSHOOT, _r03, _wrists  # noqa: E402

BUGS = ("atan", "nan_flip", "duplicate", "partial_nan", "inf")


def make_ik(bug: str | None = None):
    """``ik(T)`` -> (8, 6) with NaN rows for the configurations that do not exist."""
    if bug is not None and bug not in BUGS:
        raise ValueError(f"unknown bug {bug!r}")

    def ik(T):
        T = np.asarray(T, dtype=float)
        out = np.full((8, 6), np.nan)
        wx, wy, wz = T[:3, 3]
        radicand = wx * wx + wy * wy - D3 * D3
        if radicand < -OVERSHOOT * D3 * D3:
            return out
        x2 = math.sqrt(max(radicand, 0.0))
        D = (x2 * x2 + wz * wz - A2 * A2 - L * L) / (2 * A2 * L)
        if abs(D) > 1 + OVERSHOOT:
            return out
        gamma = math.acos(min(1.0, max(-1.0, D)))
        phi = math.atan(wy / wx) if bug == "atan" and wx != 0 else math.atan2(wy, wx)
        slot = 0
        for x in (x2, -x2):
            q1 = phi + math.atan2(D3, x)
            for g in (gamma, -gamma):
                q3 = g - BETA
                q2 = math.atan2(wz, x) - math.atan2(L * math.sin(g), A2 + L * math.cos(g))
                R36 = _r03(q1, q2, q3).T @ T[:3, :3]
                for q4, q5, q6, name in _wrists(R36, both_singular=True):
                    if not (bug == "nan_flip" and name == "flip"):
                        out[slot] = (q1, q2, q3, q4, q5, q6)
                    slot += 1
        if bug == "duplicate":
            out[7] = out[0]
        elif bug == "partial_nan":
            out[7, 5] = np.nan
        elif bug == "inf":
            out[7, 5] = np.inf
        return out

    return ik


ik = make_ik()
