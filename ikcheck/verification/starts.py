"""Start configurations for IKs that take one (``f(T, robot, q0)``, the ``"q0"`` of --ik-cmd).

``--start random``: uniform in the joint limits (revolute joints without limits in
[-pi, pi), prismatic ones without limits within the robot's size), from the seed.
``--start near:RAD``: the case's original joint vector, each joint moved by a uniform
amount in [-RAD, RAD] (rad or m) and kept inside the limits; a pose without an original
(unreachable) gets a random start. Both come from their own random stream, so the cases
of a seed are the same with any start.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import IkcheckError

__all__ = ["Start", "parse_start", "start_configurations"]

#: Mixed into the seed: the starts' stream is independent of the sampling's.
_STREAM = 0x5174A7


@dataclass(frozen=True)
class Start:
    """``mode`` "random" or "near"; ``radius`` (rad or m) of "near"."""

    mode: str = "random"
    radius: float = 0.0

    def as_dict(self) -> dict:
        """JSON-ready: ``{"mode": "random"}`` or ``{"mode": "near", "radius": r}``."""
        return (
            {"mode": self.mode}
            if self.mode == "random"
            else {"mode": "near", "radius": self.radius}
        )

    def __str__(self) -> str:
        return "random" if self.mode == "random" else f"near:{self.radius:g}"


def parse_start(text) -> Start:
    """``"random"``, ``"near:RAD"`` (RAD > 0, rad or m) or a ``Start`` -> ``Start``.

    Raises ``IkcheckError`` naming what is expected."""
    if isinstance(text, Start):
        return text
    spec = str(text).strip()
    if spec == "random":
        return Start()
    head, sep, value = spec.partition(":")
    if head == "near" and sep:
        try:
            radius = float(value)
        except ValueError:
            radius = math.nan
        if math.isfinite(radius) and radius > 0:
            return Start("near", radius)
    raise IkcheckError(
        f"start must be 'random' or 'near:RAD' with RAD > 0 (rad or m), got {spec!r}"
    )


def _uniform(robot, rng, shape) -> np.ndarray:
    """Uniform joint vectors (shape + (n,)) where the sampling draws them (the limits)."""
    from .sampling import sampling_ranges  # (not at the top: parse_start is for preflight)

    lo, hi = sampling_ranges(robot)
    return lo + (hi - lo) * rng.random((*shape, robot.n))


def start_configurations(robot, q: np.ndarray, start: Start, seed: int) -> np.ndarray:
    """One start per case: ``q`` (N, n) the cases' original joint vectors (NaN rows for
    pose-only cases) -> (N, n) finite joint values (rad or m)."""
    rng = np.random.default_rng([int(seed), _STREAM])
    q = np.asarray(q, dtype=float)
    out = _uniform(robot, rng, (len(q),))
    if start.mode == "near":
        moved = q + rng.uniform(-start.radius, start.radius, q.shape)
        moved = np.clip(moved, robot.lower, robot.upper)
        has = np.isfinite(q).all(axis=1)
        out[has] = moved[has]
    return out
