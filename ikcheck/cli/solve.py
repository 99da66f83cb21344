"""``ikcheck solve``: every IK solution of one pose, or of a file of poses (docs/commands.md)."""

from __future__ import annotations

import click
import numpy as np
from rich.console import Console
from rich.text import Text

from ..errors import IkcheckError
from ..model.kinematics import matrix_to_rpy
from ..model.poses import pose_from_options, poses_from_file
from ..model.robot import Robot
from ..solver.limits import outside
from ..solver.reference import solve
from .common import (
    UsageError,
    angle_unit_options,
    consoles,
    in_angle_unit,
    joint_units,
    joint_units_text,
    json_option,
    plot_check,
    plot_option,
    plot_write,
    robot_argument,
    write_json,
    xacro_option,
)

#: Configurations drawn by --plot (a file of poses may have thousands).
MAX_PLOT_PANELS = 32

#: Decimals shown for a joint value, by unit: about 1e-6 rad or 1e-6 m in every
#: unit (1e-4 deg = 1.7e-6 rad), the resolution of verify's default tolerances.
#: JSON always carries full precision.
DISPLAY_DECIMALS = {"rad": 6, "deg": 4, "m": 6, "mm": 3}

#: One line per singular flag of ``Solutions.singular_names``.
SINGULAR_NOTES = {
    "wrist": (
        "wrist singular (axes 4 and 6 aligned): a row with the wrist singular stands for"
        " a family in q4, q6"
    ),
    "shoulder": "shoulder singular (wrist centre on axis 1): each row stands for a family in q1",
    "boundary": "workspace boundary: configurations that coincide here are listed once",
}
#: The notes that differ for the UR family (``Solutions.method`` "three parallel axes").
PARALLEL_NOTES = {
    "wrist": (
        "wrist singular (axis 6 parallel to axes 2, 3, 4): a row with the wrist singular"
        " stands for a family in q2, q3, q4, q6"
    ),
    "shoulder": (
        "shoulder singular (q1 double root: axes 5 and 6 meet on the shoulder cylinder):"
        " configurations that coincide here are listed once"
    ),
    "boundary": "elbow stretched or folded: configurations that coincide here are listed once",
}


#: The single-pose options: (name, count, metavar, help). Numbers in the file's units.
POSE_OPTIONS = (
    (
        "--matrix",
        16,
        "M11 ... M44",
        "The pose as a 4x4 matrix, 16 numbers row-major (translation in the file's length unit).",
    ),
    ("--xyz", 3, "X Y Z", "The TCP position (file's length unit); needs --quat or --rpy."),
    (
        "--quat",
        4,
        "W X Y Z",
        "The orientation as a unit quaternion (normalized; norm within 1e-3 of 1).",
    ),
    (
        "--rpy",
        3,
        "R P Y",
        "The orientation as roll, pitch, yaw (file's angle unit), R = Rz(Y) Ry(P) Rx(R).",
    ),
)


def pose_options(command):
    """Add ``--matrix``, ``--xyz``, ``--quat``, ``--rpy`` (floats; negative numbers work)."""
    for name, count, metavar, text in reversed(POSE_OPTIONS):
        option = click.option(
            name, nargs=count, type=float, default=None, metavar=metavar, help=text
        )
        command = option(command)
    return command


@click.command("solve")
@click.argument("robot")
@xacro_option
@pose_options
@click.option(
    "--poses",
    "poses_path",
    default=None,
    metavar="FILE",
    help="A file of poses: YAML or JSON list of {matrix} / {xyz, quat} / {xyz, rpy}, "
    "or CSV with header x,y,z,qw,qx,qy,qz or x,y,z,roll,pitch,yaw.",
)
@click.option(
    "--all-turns",
    is_flag=True,
    help="Also list the other 2 pi shifts of each configuration that are inside the limits.",
)
@click.option(
    "--within-limits",
    is_flag=True,
    help="Show (and write to JSON) only the solutions inside the joint limits.",
)
@angle_unit_options("The pose's rpy (typed, in --poses files and shown) and the joint values")
@json_option
@plot_option
def solve_command(
    robot: str,
    matrix: tuple[float, ...] | None,
    xyz: tuple[float, ...] | None,
    quat: tuple[float, ...] | None,
    rpy: tuple[float, ...] | None,
    poses_path: str | None,
    all_turns: bool,
    within_limits: bool,
    angle_unit: str | None,
    json_path: str | None,
    plot_path: str | None,
) -> None:
    """Every inverse kinematics solution of ROBOT for a pose (or a file of poses).

    Give the pose as --matrix, as --xyz with --quat or --rpy, or --poses FILE.
    Each solution is shown with its configuration name, its joint values, whether
    it is inside the joint limits (or which joints are outside), and the FK error
    of the solution against the pose. An unreachable pose is a valid answer ("no
    solution", exit 0).

    Units: the pose and the joint values are in the robot file's units (a URDF:
    m and rad; a bundled robot: see ikcheck robots), angles in deg / rad with
    --deg / --rad; each block's header says which. FK errors are in m and rad,
    JSON in m and rad.

    \b
    Example:
      ikcheck solve puma560 --xyz 0.5 -0.2 0.3 --rpy 0 90 0
    """
    plot_check(plot_path)
    model = in_angle_unit(robot_argument(robot), angle_unit)
    try:
        T = _read_poses(model, matrix, xyz, quat, rpy, poses_path)
        sol = solve(model, T, all_turns=all_turns)
    except IkcheckError as exc:
        raise UsageError(str(exc)) from None
    shown = sol.valid & (sol.within_limits if within_limits else True)
    out, err = consoles(json_path)
    print_solutions(out, model, T, sol, shown)
    write_json(json_path, solutions_json(T, sol, shown))
    if plot_path is not None:
        panels = plot_panels(model, sol, shown)
        if len(panels) > MAX_PLOT_PANELS:
            err.print(f"--plot: drawing the first {MAX_PLOT_PANELS} of {len(panels)} panels")
            panels = panels[:MAX_PLOT_PANELS]
        plot_write(plot_path, model, panels, _plot_title(model, T), err)


def plot_panels(robot: Robot, sol, shown: np.ndarray) -> list:
    """One `Panel` per shown solution (name and limits status), or per pose without one."""
    from ..pictures.plots import Panel

    many = shown.shape[0] > 1
    panels = []
    for i in range(shown.shape[0]):
        head = f"pose {i + 1}: " if many else ""
        rows = np.flatnonzero(shown[i])
        if not rows.size:
            why = "unreachable" if not sol.reachable[i] else "no solution inside the limits"
            panels.append(Panel(f"{head}{why}", None, False))
        for k in rows:
            inside = bool(sol.within_limits[i, k])
            limits = "limits ok" if inside else "outside the limits"
            panels.append(Panel(f"{head}{sol.config[i, k]}\n{limits}", sol.q[i, k], inside))
    return panels


def _plot_title(robot: Robot, T: np.ndarray) -> str:
    if T.shape[0] > 1:
        return f"{robot.name}: {T.shape[0]} poses"
    xyz = T[0, :3, 3] / robot.length_scale
    rpy = matrix_to_rpy(T[0, :3, :3]) / robot.angle_scale
    return (
        f"{robot.name}: xyz {_numbers(xyz, robot.length_unit)} {robot.length_unit},"
        f" rpy {_numbers(rpy, robot.angle_unit)} {robot.angle_unit}"
    )


def _read_poses(robot: Robot, matrix, xyz, quat, rpy, poses_path: str | None) -> np.ndarray:
    """The poses of the command line, SI, shape (N, 4, 4)."""
    if poses_path is None:
        return pose_from_options(robot, matrix=matrix, xyz=xyz, quat=quat, rpy=rpy)
    others = [
        name
        for name, v in (("--matrix", matrix), ("--xyz", xyz), ("--quat", quat), ("--rpy", rpy))
        if v is not None
    ]
    if others:
        raise IkcheckError(f"give one pose form: --poses FILE or {others[0]}, not both")
    return poses_from_file(robot, poses_path)


# ---------------------------------------------------------------- JSON


def solutions_json(T: np.ndarray, sol, shown: np.ndarray) -> list[dict]:
    """The JSON of ``solve`` (docs/json.md): one object per pose, SI.

    ``T`` (N, 4, 4); ``sol`` the reference ``Solutions``; ``shown`` (N, K) bool,
    the slots to list. Each object: ``pose`` (4x4), ``reachable``, ``reason``
    ("" when reachable), ``singular`` (names), ``method`` (the solver that ran:
    "spherical wrist", "three parallel axes" or "general 6R"), ``solutions`` (``q``, ``config``,
    ``within_limits``, ``translation_error``, ``rotation_error``).
    """
    q = sol.q.tolist()
    config = sol.config.tolist()
    inside = sol.within_limits.tolist()
    et = sol.translation_error.tolist()
    er = sol.rotation_error.tolist()
    result = []
    for i in range(T.shape[0]):
        result.append(
            {
                "pose": T[i].tolist(),
                "reachable": bool(sol.reachable[i]),
                "reason": str(sol.reason[i]),
                "singular": list(sol.singular_names(i)),
                "method": sol.method,
                "solutions": [
                    {
                        "q": q[i][k],
                        "config": config[i][k],
                        "within_limits": bool(inside[i][k]),
                        "translation_error": et[i][k],
                        "rotation_error": er[i][k],
                    }
                    for k in np.flatnonzero(shown[i])
                ],
            }
        )
    return result


# ---------------------------------------------------------------- tables


def print_solutions(out: Console, robot: Robot, T: np.ndarray, sol, shown: np.ndarray) -> None:
    """One block per pose: the pose, then a table of its solutions or why there is none.

    Lines are never wrapped or cut by rich (``soft_wrap``): six joints with their
    errors need about 100 columns, more than the 80 rich assumes off a terminal,
    and a saved report must keep every digit.
    """
    n_poses = T.shape[0]
    rpy = matrix_to_rpy(T[:, :3, :3]) / robot.angle_scale
    xyz = T[:, :3, 3] / robot.length_scale
    for i in range(n_poses):
        label = f"pose {i + 1} of {n_poses}" if n_poses > 1 else "pose"
        block = Text.assemble(
            (f"{robot.name}, {label}", "bold"),
            f": xyz {_numbers(xyz[i], robot.length_unit)} {robot.length_unit},"
            f" rpy {_numbers(rpy[i], robot.angle_unit)} {robot.angle_unit}\n",
            (f"  method: {sol.method}\n", "dim"),
        )
        rows = np.flatnonzero(shown[i])
        if not sol.reachable[i]:
            block.append(f"  unreachable: {sol.reason[i]}; no solution\n", style="yellow")
        else:
            for name in sol.singular_names(i):
                notes = PARALLEL_NOTES if sol.method == "three parallel axes" else SINGULAR_NOTES
                note = notes.get(name, f"{name} singular")
                block.append(f"  {note}\n", style="yellow")
            if rows.size == 0:
                block.append(
                    f"  no solution inside the joint limits ({int(sol.valid[i].sum())} outside;"
                    " run without --within-limits to see them)\n",
                    style="yellow",
                )
            else:
                count = f"{rows.size} solution{'s' if rows.size != 1 else ''}"
                block.append(f"  {count}, {units_line(robot)}\n", style="dim")
                block.append_text(solution_table(robot, sol, i, rows))
        out.print(block, soft_wrap=True, end="")


def solution_table(robot: Robot, sol, i: int, rows: np.ndarray) -> Text:
    """The solutions ``rows`` (slot indices) of pose ``i`` as aligned columns, file units.

    A header line, then one line per solution: configuration, joint values,
    limits status (``ok``, or ``out:`` and the joints outside), FK translation and
    rotation error. Columns are separated by one space so that six joints fit about
    100 columns. Built as
    plain aligned text (rich's ``Table`` measures every cell: 10 ms a pose,
    minutes for a file of 10,000 poses).
    """
    units = joint_units(robot)
    q = robot.to_file_units(sol.q[i, rows])
    inside = sol.within_limits[i, rows]
    columns = [
        ["configuration", *(str(c) for c in sol.config[i, rows])],
        *[
            [f"q{j + 1}", *(_num(v, DISPLAY_DECIMALS[units[j]]) for v in q[:, j])]
            for j in range(robot.n)
        ],
        ["limits", *(limits_cell(robot, sol.q[i, k], sol.within_limits[i, k]) for k in rows)],
        ["err m", *(f"{e:.1e}" for e in sol.translation_error[i, rows])],
        ["err rad", *(f"{e:.1e}" for e in sol.rotation_error[i, rows])],
    ]
    widths = [max(len(c) for c in col) for col in columns]
    limits_col = robot.n + 1
    lines = []
    for r in range(rows.size + 1):
        cells = [col[r].rjust(w) for col, w in zip(columns, widths)]
        cells[0] = columns[0][r].ljust(widths[0])
        cells[limits_col] = columns[limits_col][r].ljust(widths[limits_col])
        lines.append(" ".join(cells))
    text = Text("\n".join(lines) + "\n")
    text.stylize("bold", 0, len(lines[0]))
    # The limits cell of each row: green ok, red out.
    at = sum(widths[:limits_col]) + limits_col
    for r in range(rows.size):
        start = (len(lines[0]) + 1) * (r + 1) + at
        text.stylize("green" if inside[r] else "red", start, start + widths[limits_col])
    return text


def limits_cell(robot: Robot, q: np.ndarray, within: bool) -> str:
    """``ok``, or ``out: q2 q5``: which joints of the solution ``q`` (n,), SI, are
    outside their limits."""
    if within:
        return "ok"
    return " ".join(["out:", *(f"q{j + 1}" for j in np.flatnonzero(outside(robot, q)))])


def units_line(robot: Robot) -> str:
    """``joint values in deg (q3 in mm); FK error of each solution in m and rad``."""
    return f"{joint_units_text(robot)}; FK error of each solution in m and rad"


def _num(x: float, decimals: int) -> str:
    """``x`` with ``decimals`` decimals, without a minus sign on a value that rounds to 0."""
    return f"{round(float(x), decimals) + 0.0:.{decimals}f}"


def _numbers(values: np.ndarray, unit: str) -> str:
    return "(" + ", ".join(_num(v, DISPLAY_DECIMALS[unit]) for v in values) + ")"
