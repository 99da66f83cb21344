"""ikcheck: inverse kinematics of 6-joint arms (spherical wrist, UR family, general 6R),
and checks of other people's IK.

Python API (docs/api.md), SI units throughout::

    robot = ikcheck.load_robot("puma560")      # a path or a bundled name
    T = ikcheck.fk(robot, q)                    # q (n,) -> (4, 4); (N, n) -> (N, 4, 4)
    sol = ikcheck.solve(robot, T)               # sol.q (N, K, n), sol.valid (N, K)
    report = ikcheck.verify(robot, "my_ik.py:ik")
"""

from __future__ import annotations

import functools

from .errors import IkcheckError
from .model.kinematics import fk as _fk
from .model.kinematics import pose_error
from .model.robot import Robot, bundled_robots, load_robot
from .solver.solutions import PoseSolutions, Singular, Solutions, Unreachable

__version__ = "0.1.0"
__all__ = [
    "IkcheckError",
    "PoseSolutions",
    "Robot",
    "Singular",
    "Solutions",
    "Unreachable",
    "bundled_robots",
    "fk",
    "load_robot",
    "pose_error",
    "solve",
    "verify",
]


def fk(robot, q):
    """TCP pose(s) of ``robot`` (a Robot, path or bundled name) for ``q`` (n,) or (N, n)."""
    return _fk(load_robot(robot), q)


def solve(robot, T, **options):
    """Every IK solution of pose(s) ``T`` (4, 4) or (N, 4, 4): a ``Solutions``
    (``solver.reference.solve``)."""
    return _reference().solve(load_robot(robot), T, **options)


@functools.cache
def _reference():
    """``solver.reference``, imported on first use (``import ikcheck`` stays light); cached,
    as an import statement costs ~1 µs a call, a sixth of solving one pose."""
    from .solver import reference

    return reference


def verify(robot, target, **options):
    """Verify an IK implementation (a TARGET string or a function); returns the report dict."""
    from .verification.run import verify as _verify

    return _verify(load_robot(robot), target, **options)
