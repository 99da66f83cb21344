"""General 6R IK by ssik (``pip install ssik``; tested with 8.2.0), from the D-H table.

``ssik.Manipulator.from_dh(alpha, a, d)`` dispatches an arm with no special
structure to its Raghavan-Roth elimination ("ikgeo.general_6r", tier 2): up to 16
solutions. Its one-time preparation (a symbolic derivation, ~2 min the first time on
this machine, then loaded from ssik's cache in ~3 s) is too slow for one call of a
verify run (2 s), so the model of configs/general6r_16.yaml is built when this module
is imported (verify's load timeout is 30 s); any other table is built on its first
call. Solutions with every joint value, limits ignored (``respect_limits=False``),
the table's theta offsets subtracted, base and tool undone.

What it misses: like every polynomial-elimination solver, at a fold of the solutions
(det J = 0) the merged root is found or not as rounding decides (verify's notes), and
it returns no singular families (a general 6R has none at generic geometry). Bugs are
emulated around the library.
"""
import math
import os

import numpy as np

from peer_dh import flange, model

BUGS = (None, "elbow_sign", "missing_flip", "atan", "duplicates")
HERE = os.path.dirname(os.path.abspath(__file__))


def _build(al, a, d):
    import ssik

    m = ssik.Manipulator.from_dh(al, a, d)
    m.prepare()
    return m


def _preload():
    """Build the model of configs/general6r_16.yaml now (its dict as verify makes it)."""
    import yaml

    path = os.path.join(HERE, "..", "..", "configs", "general6r_16.yaml")
    with open(path, encoding="utf-8") as f:
        y = yaml.safe_load(f)
    mm, deg = y["units"]["length"] == "mm", y["units"]["angle"] == "deg"
    joints = [{"type": "revolute",
               "a": j.get("a", 0) * 0.001 if mm else j.get("a", 0),
               "d": j.get("d", 0) * 0.001 if mm else j.get("d", 0),
               "alpha": math.radians(j.get("alpha", 0)) if deg else j.get("alpha", 0),
               "theta": 0.0} for j in y["joints"]]
    model("ssik", {"convention": "dh", "joints": joints}, _build)


def make_ik(bug=None):
    if bug not in BUGS:
        raise ValueError(f"unknown bug {bug!r}")

    def ik(T, robot):
        m, th = model("ssik", robot, _build)
        sols = m.solve(flange(T, robot), respect_limits=False)
        Q = np.array([s.q for s in sols], dtype=float).reshape(-1, 6) - th
        if bug == "elbow_sign":  # q3 of the rows with q3 < 0 off by 0.1 rad
            Q[Q[:, 2] < 0, 2] += 0.1
        if bug == "missing_flip" and len(Q):  # one solution (the last) not returned
            Q = Q[:-1]
        if bug == "atan":
            Q[:, 0] = np.arctan(np.tan(Q[:, 0]))
        if bug == "duplicates" and len(Q):
            Q = np.vstack([Q[:1], Q])
        return Q

    return ik


try:
    _preload()
except Exception:  # noqa: BLE001 - no ssik or no yaml: built on the first call
    pass
ik = make_ik()
