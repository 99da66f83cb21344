"""What ``verify`` checks before the tested code may run: its options and the robot.

``verify()`` makes these checks before its worker loads the tested code, and
``sandbox.prestart.load_early`` (the command line's early load) makes the same ones, by
this one function, before it lets a worker load it ahead of the run: a command that fails
them never runs the tested module.
"""

from __future__ import annotations

from ..errors import IkcheckError
from ..solver.geometry import unsupported_reason
from .options import VerifyOptions
from .starts import Start, parse_start

__all__ = ["check_verifiable", "checked_options"]


def check_verifiable(robot, verb: str = "verify") -> None:
    """Refuse a robot the reference solver does not cover (the one place of this check):
    ``IkcheckError`` "NAME: cannot VERB IK for this robot: why; what is supported"."""
    why = unsupported_reason(robot)
    if why:
        raise IkcheckError(f"{robot.name}: cannot {verb} IK for this robot: {why}")


def checked_options(
    robot, options: VerifyOptions | None = None, **names
) -> tuple[VerifyOptions, Start]:
    """``verify``'s options (``options`` with ``names`` replacing its fields), checked, and
    their start configuration mode; raises ``IkcheckError`` for a bad option or a robot
    without a reference IK."""
    opts = VerifyOptions.of(options, **names)
    opts.check()
    start = parse_start(opts.start)
    check_verifiable(robot)
    return opts, start
