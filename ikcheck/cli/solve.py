"""``ikcheck solve``: every IK solution of one pose, or of a file of poses (docs/commands.md)."""

from __future__ import annotations

import functools
import json
from collections import Counter
from collections.abc import Iterator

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
    write_json_text,
    xacro_option,
)

#: Configurations drawn by --plot (a file of poses may have thousands).
MAX_PLOT_PANELS = 32

#: A file of more poses than this gets a summary instead of one table per pose
#: (``--table`` prints them all): 100 tables are about 1,500 lines.
MAX_TABLE_POSES = 100

#: Poses per piece of the streamed JSON of solve (about 2.5 MB of text): the whole
#: output of a long batch is never held in memory at once.
JSON_CHUNK_POSES = 1000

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
@click.option(
    "--table",
    "all_tables",
    is_flag=True,
    help=f"Print the table of every pose even for a file of more than {MAX_TABLE_POSES} poses"
    " (which otherwise gets a summary: use --json to keep every solution).",
)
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
    all_tables: bool,
    json_path: str | None,
    plot_path: str | None,
) -> None:
    """Every inverse kinematics solution of ROBOT for a pose (or a file of poses).

    Give the pose as --matrix, as --xyz with --quat or --rpy, or --poses FILE.
    Each solution is shown with its configuration name, its joint values, whether
    it is inside the joint limits (or which joints are outside), and the FK error
    of the solution against the pose. An unreachable pose is a valid answer ("no
    solution", exit 0). A file of more than 100 poses gets a summary of the batch
    instead of its tables (--table prints them).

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
    if all_tables or T.shape[0] <= MAX_TABLE_POSES:
        print_solutions(out, model, T, sol, shown)
    else:
        print_summary(out, model, sol, shown, json_path)
    write_json_text(json_path, solutions_json_chunks(T, sol, shown))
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


def solutions_json_chunks(T: np.ndarray, sol, shown: np.ndarray) -> Iterator[str]:
    """The JSON text of ``solve`` (docs/json.md) in pieces of ``JSON_CHUNK_POSES`` poses, SI.

    ``T`` (N, 4, 4); ``sol`` the reference ``Solutions``; ``shown`` (N, K) bool,
    the slots to list. One object per pose: ``pose`` (4x4), ``reachable``,
    ``reason`` ("" when reachable), ``singular`` (names), ``method`` (the solver
    that ran: "spherical wrist", "three parallel axes" or "general 6R"),
    ``solutions`` (``q``, ``config``, ``within_limits``, ``translation_error``,
    ``rotation_error``). Laid out one line per pose and one per solution.

    Numbers are written by ``repr`` of the Python float, which is what ``json``
    writes (the shortest text that reads back to the same float), without the
    generic encoder's walk over every element: 10,000 poses take 0.4 s, not 3 s.
    Strict JSON: a NaN or infinity among the written numbers raises ``ValueError``.
    """
    _check_finite(T, sol, shown)
    yield "["
    for start in range(0, T.shape[0], JSON_CHUNK_POSES):
        part = slice(start, start + JSON_CHUNK_POSES)
        lists = (
            T[part].tolist(),
            sol.q[part].tolist(),
            sol.config[part].tolist(),
            sol.within_limits[part].tolist(),
            sol.translation_error[part].tolist(),
            sol.rotation_error[part].tolist(),
            shown[part].tolist(),
        )
        objects = [_pose_json(sol, start + i, *values) for i, values in enumerate(zip(*lists))]
        yield ("," if start else "") + ",".join(objects)
    yield "\n]\n"


def _pose_json(sol, i: int, pose, q, config, inside, et, er, keep) -> str:
    """The JSON object of pose ``i``: its values as Python lists of one pose's slots."""
    singular = ", ".join(_json_string(str(s)) for s in sol.singular_names(i))
    head = (
        f'\n{{"pose": {_json_floats(pose)},'
        f' "reachable": {_JSON_BOOL[bool(sol.reachable[i])]},'
        f' "reason": {_json_string(str(sol.reason[i]))}, "singular": [{singular}],'
        f' "method": {_json_string(sol.method)}, "solutions": ['
    )
    rows = [
        f'\n {{"q": {_json_floats(q[k])}, "config": {_json_string(config[k])},'
        f' "within_limits": {_JSON_BOOL[inside[k]]},'
        f' "translation_error": {et[k]!r}, "rotation_error": {er[k]!r}}}'
        for k, listed in enumerate(keep)
        if listed
    ]
    return head + ",".join(rows) + ("\n]}" if rows else "]}")


_JSON_BOOL = {True: "true", False: "false"}


@functools.cache
def _json_string(text: str) -> str:
    """``text`` as a JSON string (cached: a batch repeats a few names and reasons)."""
    return json.dumps(text)


def _json_floats(values: list) -> str:
    """A (nested) list of finite Python floats as JSON text."""
    if values and isinstance(values[0], list):
        return "[" + ", ".join(_json_floats(v) for v in values) + "]"
    return "[" + ", ".join(map(repr, values)) + "]"


def _check_finite(T: np.ndarray, sol, shown: np.ndarray) -> None:
    """Refuse to write NaN or infinity (docs/json.md: strict JSON), checked once per array."""
    arrays = {
        "pose": T,
        "q": sol.q[shown],
        "translation_error": sol.translation_error[shown],
        "rotation_error": sol.rotation_error[shown],
    }
    for name, values in arrays.items():
        if not np.isfinite(values).all():
            raise ValueError(f"non-finite {name} in the JSON of solve (strict JSON has no NaN)")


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


def print_summary(out: Console, robot: Robot, sol, shown: np.ndarray, json_path) -> None:
    """The counts of a batch too long for one table per pose (``MAX_TABLE_POSES``).

    Poses reachable and not (by reason), solutions shown and inside the limits,
    poses with a singular flag (by flag), and where the solutions themselves are.
    """
    n_poses = len(sol)
    valid = sol.valid.sum(axis=1)
    inside = (sol.valid & sol.within_limits).sum(axis=1)
    reasons = Counter(str(r) for r in sol.reason[~sol.reachable])
    why = ", ".join(f"{reason} {count}" for reason, count in sorted(reasons.items()))
    flags = {
        "wrist": sol.wrist_singular,
        "shoulder": sol.shoulder_singular,
        "boundary": sol.boundary,
    }
    where = (
        "every solution is in the JSON"
        if json_path is not None
        else "--json PATH writes every solution"
    )
    block = Text.assemble(
        (f"{robot.name}, {n_poses} poses", "bold"),
        (f"\n  method: {sol.method}\n", "dim"),
        f"  reachable: {int(sol.reachable.sum())}, unreachable: {int((~sol.reachable).sum())}"
        + (f" ({why})" if why else "")
        + "\n",
        f"  solutions: {int(valid.sum())}, inside the joint limits: {int(inside.sum())}"
        + (" (only these listed: --within-limits)" if shown.sum() < valid.sum() else "")
        + f"; poses with none inside the limits: {int(((valid > 0) & (inside == 0)).sum())}\n",
        "  singular poses: "
        + ", ".join(f"{name} {int(f.sum())}" for name, f in flags.items())
        + "\n",
        (
            f"  no table per pose past {MAX_TABLE_POSES} poses: --table prints them; {where}\n",
            "dim",
        ),
    )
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
