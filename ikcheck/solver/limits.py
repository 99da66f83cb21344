"""Joint limits and 2 pi turns of revolute joints, shared by the reference IK's paths.

A revolute solution is one configuration for every value modulo 2 pi; the
reference lists it by its representative inside the limits when it has one (the
2 pi shift closest to the value wrapped to (-pi, pi]), else by the wrapped value.
"""

from __future__ import annotations

import numpy as np

from ..model.angles import TWO_PI, turn_range, wrap_angle

__all__ = [
    "FAMILY_LIMIT_MARGIN",
    "LIMIT_TOL",
    "limit_kinds",
    "outside",
    "representative",
    "representatives",
    "shrunk",
    "wrap_angle",
]

#: A joint value this far outside its limit still counts as inside: rounding of
#: the IK (~1e-15) must not turn a sampled value at the limit into an outside one.
LIMIT_TOL = 1e-9
#: A singular family's representative that has to be moved to get inside the limits is
#: put this far (rad) inside them, not on a limit: a value on a limit is inside or out by
#: rounding (verify treats such a configuration as optional), 1e-6 inside is clearly in.
FAMILY_LIMIT_MARGIN = 1e-6


def shrunk(lo: float, hi: float) -> tuple[float, float]:
    """Limits (rad or m) moved FAMILY_LIMIT_MARGIN inwards (unchanged if that empties them)."""
    if hi - lo <= 2 * FAMILY_LIMIT_MARGIN:
        return lo, hi
    return lo + FAMILY_LIMIT_MARGIN, hi - FAMILY_LIMIT_MARGIN


def limit_kinds(robot) -> tuple[str, ...]:
    """Per joint, how in-limit representatives of values in (-pi, pi] are found.

    ``none``: every value is inside; ``check``: no 2 pi shift can be inside, only
    compare (also prismatic joints); ``general``: find the shift.
    """
    lo, hi = robot.lower, robot.upper
    kinds = []
    for j in range(robot.n):
        if not robot.revolute[j]:
            kinds.append("check")
        elif lo[j] <= -np.pi and hi[j] >= np.pi:
            kinds.append("none")
        elif lo[j] > -np.pi + LIMIT_TOL and hi[j] < np.pi - LIMIT_TOL:
            kinds.append("check")
        else:
            kinds.append("general")
    return tuple(kinds)


def representative(kind: str, lo: float, hi: float, val, inside):
    """One joint: the in-limit representative of ``val`` (revolute values in (-pi, pi])
    and ``inside & (within [lo, hi])``, for a joint of ``limit_kinds`` kind ``kind``."""
    if kind == "none":
        return val, inside
    lo, hi = lo - LIMIT_TOL, hi + LIMIT_TOL
    if kind == "general":
        kmin, kmax = turn_range(val, lo, hi)
        k = np.where(kmin <= kmax, np.clip(0.0, kmin, kmax), 0.0)
        val = val + TWO_PI * np.where(np.isfinite(k), k, 0.0)
    return val, inside & (val >= lo) & (val <= hi)


def outside(robot, q: np.ndarray) -> np.ndarray:
    """Which joint values of ``q`` (..., n), SI, are outside their limits (beyond
    ``LIMIT_TOL``), as they are: no 2 pi shift. Shape (..., n) bool."""
    q = np.asarray(q, float)
    return (q < robot.lower - LIMIT_TOL) | (q > robot.upper + LIMIT_TOL)


def representatives(robot, q: np.ndarray):
    """All joints: ``q`` (..., n) -> ``(q, within (...))`` (see ``representative``)."""
    q = q.copy()
    within = np.ones(q.shape[:-1], bool)
    for j, kind in enumerate(limit_kinds(robot)):
        q[..., j], within = representative(kind, robot.lower[j], robot.upper[j], q[..., j], within)
    return q, within
