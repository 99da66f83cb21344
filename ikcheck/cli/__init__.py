"""The ``ikcheck`` command: a thin click group; each command lives in its own module.

A command's module is imported only when that command runs (or a listing such as
``ikcheck --help`` needs its help): ``ikcheck verify`` does not pay for the imports of
``grade``, ``solve`` or ``compare`` (tenths of a second where no bytecode is cached).
"""

from __future__ import annotations

import importlib

import click

from .. import __version__

#: Each command's name -> "module:attribute" of its click command, in this package.
COMMANDS = {
    "robots": "fk:robots_command",
    "fk": "fk:fk_command",
    "solve": "solve:solve_command",
    "verify": "verify:verify_command",
    "grade": "grade:grade_command",
    "compare": "compare:compare_command",
    "dh": "dh:dh_command",
}


class _Commands(click.Group):
    """A group whose commands are imported on first use (``COMMANDS``)."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(COMMANDS)

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        where = COMMANDS.get(cmd_name)
        if where is None:
            return None
        module, _, attr = where.partition(":")
        return getattr(importlib.import_module(f".{module}", __name__), attr)


@click.group(cls=_Commands, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="ikcheck")
def main() -> None:
    """Inverse kinematics of 6-joint arms: every solution, and checks of other IKs.

    The reference IK covers arms with a spherical wrist, the UR family (three
    parallel axes) and general 6R arms; `ikcheck robots` shows each bundled
    robot's class. verify tests an IK (a Python function or a program), compare
    runs several on the same cases, grade verifies a folder of submissions, each
    confined; fk and dh give the pose and the D-H table of any serial robot.

    ROBOT is a robot file (YAML D-H table), a URDF or .xacro (extra ikcheck[urdf];
    robot.urdf:TIP_LINK names the tip), or a bundled robot's name (ikcheck robots).
    Numbers on the command line are in the robot file's units (a URDF: metres and
    radians, as ROS defines it; --deg / --rad choose the angle unit where joint
    values or angles are typed); each command's help and output header say which.
    JSON is always in metres and radians; a tested IK gets and returns them too.
    Exit status: 0 success, 1 verification failed, 2 bad usage or input.
    """
