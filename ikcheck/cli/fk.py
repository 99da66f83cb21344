"""``ikcheck robots`` and ``ikcheck fk``."""

from __future__ import annotations

import click
import numpy as np
from rich.markup import escape
from rich.table import Table

from ..errors import IkcheckError
from ..model.kinematics import fk, matrix_to_quat, matrix_to_rpy
from ..model.robot import bundled_robots, load_robot
from ..solver.geometry import IkClass, robot_geometry
from .common import (
    UsageError,
    angle_unit_options,
    consoles,
    in_angle_unit,
    joint_units_text,
    json_option,
    outside_limits,
    plot_check,
    plot_option,
    plot_write,
    robot_argument,
    write_json,
    xacro_option,
)


@click.command("robots")
def robots_command() -> None:
    """List the bundled robots (use the NAME wherever a ROBOT is asked for)."""
    out, _ = consoles(None)
    table = Table(title="Bundled robots")
    for col in ("name", "robot", "joints", "convention", "units", "reference IK"):
        table.add_column(col)
    for name, path in bundled_robots().items():
        try:
            robot = load_robot(path)
        except IkcheckError as exc:  # a broken bundled file is shown, not fatal
            table.add_row(escape(name), f"[red]unusable: {escape(str(exc))}[/red]", "", "", "", "")
            continue
        kinds = "".join("R" if j.revolute else "P" for j in robot.joints)
        geo = robot_geometry(robot)
        table.add_row(
            escape(name),
            escape(robot.name),
            f"{robot.n} ({kinds})",
            robot.convention,
            f"{robot.length_unit}, {robot.angle_unit}",
            geo.kind.value if geo.kind is not IkClass.UNSUPPORTED else f"none: {geo.reason}",
        )
    out.print(table)


def parse_numbers(values: tuple[str, ...], what: str) -> np.ndarray:
    """Command-line numbers -> float array; a non-number is a usage error."""
    try:
        arr = np.array([float(v) for v in values])
    except ValueError:
        bad = next(v for v in values if not _is_float(v))
        raise UsageError(f"{what}: '{bad}' is not a number") from None
    if not np.all(np.isfinite(arr)):
        raise UsageError(f"{what}: values must be finite numbers")
    return arr


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def pose_json(T: np.ndarray) -> dict:
    """``{"matrix", "xyz", "quat", "rpy"}`` of a pose, SI (docs/json.md)."""
    return {
        "matrix": T.tolist(),
        "xyz": T[:3, 3].tolist(),
        "quat": matrix_to_quat(T[:3, :3]).tolist(),
        "rpy": matrix_to_rpy(T[:3, :3]).tolist(),
    }


def _num(x: float) -> str:
    """Six decimals, without a minus sign on a value that rounds to zero."""
    text = f"{x:.6f}"
    return text[1:] if text == "-0.000000" else text


def pose_table(robot, T: np.ndarray, title: str) -> Table:
    """A pose in the robot file's units: matrix, position, quaternion, rpy.

    ``T`` shape (4, 4), SI; ``title`` is plain text (not rich markup).
    """
    ls, as_ = robot.length_scale, robot.angle_scale
    table = Table(title=escape(title), show_header=False)
    table.add_column("what", style="bold")
    for _ in range(4):
        table.add_column(justify="right")
    for i in range(4):
        row = [_num(T[i, j]) for j in range(3)] + [_num(T[i, 3] / (ls if i < 3 else 1))]
        table.add_row("matrix" if i == 0 else "", *row)
    table.add_row(escape(f"xyz [{robot.length_unit}]"), *[_num(v / ls) for v in T[:3, 3]], "")
    table.add_row("quat (w x y z)", *[_num(v) for v in matrix_to_quat(T[:3, :3])])
    rpy = matrix_to_rpy(T[:3, :3]) / as_
    table.add_row(escape(f"rpy [{robot.angle_unit}]"), *[_num(v) for v in rpy], "")
    return table


@click.command("fk", context_settings={"ignore_unknown_options": True})
@click.argument("robot")
@xacro_option
@click.argument("q", nargs=-1, required=True)
@angle_unit_options("Joint values and the pose's rpy")
@json_option
@plot_option
def fk_command(
    robot: str,
    q: tuple[str, ...],
    angle_unit: str | None,
    json_path: str | None,
    plot_path: str | None,
) -> None:
    """The TCP pose of ROBOT for joint values Q1 ... Qn.

    Units: Q in the robot file's units (a URDF: rad, prismatic joints m; a bundled
    robot: see ikcheck robots), or in deg / rad with --deg / --rad; the pose is
    printed in the file's length unit and the same angle unit (the title says
    which), its JSON in m and rad. A joint value outside the limits is named in a
    warning on stderr.
    """
    plot_check(plot_path)
    model = in_angle_unit(robot_argument(robot), angle_unit)
    values = parse_numbers(q, "joint values")
    if values.size != model.n:
        raise UsageError(f"{model.name} has {model.n} joints, got {values.size} joint values")
    si = model.from_file_units(values)
    T = fk(model, si)
    out, err = consoles(json_path)
    for warning in outside_limits(model, si):
        err.print(f"warning: {warning}", highlight=False)
    title = f"{model.name}: TCP pose for {joint_units_text(model)}"
    out.print(pose_table(model, T, title))
    write_json(json_path, pose_json(T))
    if plot_path is not None:
        from ..pictures.plots import Panel

        inside = bool(np.all((si >= model.lower) & (si <= model.upper)))
        label = "q = (" + ", ".join(f"{v:g}" for v in values) + ")"
        panel = Panel(f"{label}\nlimits {'ok' if inside else 'out'}", si, inside)
        plot_write(plot_path, model, [panel], model.name, err)
