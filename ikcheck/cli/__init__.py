"""The ``ikcheck`` command: a thin click group; each command lives in its own module."""

from __future__ import annotations

import click

from .. import __version__
from .compare import compare_command
from .dh import dh_command
from .fk import fk_command, robots_command
from .grade import grade_command
from .solve import solve_command
from .verify import verify_command


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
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


main.add_command(robots_command)
main.add_command(fk_command)
main.add_command(solve_command)
main.add_command(verify_command)
main.add_command(grade_command)
main.add_command(compare_command)
main.add_command(dh_command)
