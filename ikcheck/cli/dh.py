"""``ikcheck dh ROBOT``: the D-H table (standard or modified) equivalent to any serial chain."""

from __future__ import annotations

import dataclasses
import sys

import click
from rich import box
from rich.markup import escape
from rich.measure import Measurement
from rich.table import Table

from ..errors import IkcheckError
from ..model.dh import dh_table, table_to_dict, table_to_yaml
from ..model.robot import load_chain
from .common import (
    UsageError,
    angle_unit_options,
    consoles,
    xacro_args_of_context,
    xacro_option,
)

DH_HELP = """The D-H table equivalent to ROBOT (a URDF, a .xacro, a robot file or a
bundled name), with the base and tool transforms it needs: FK of the table equals
FK of ROBOT for every joint vector, and q = 0 is ROBOT's zero pose (the theta / d
offsets say where that is).

\b
Frames follow the classic common-normal construction ("normal" in the frame
column); where it leaves a choice:
  kept        the source's own frame already obeys the D-H rules (a robot
              file that is D-H gets its own rows back);
  intersect   axes meet: x = z_prev x z_next (alpha in (0, 180) deg, a = 0);
  parallel    the common normal through the previous origin (d = 0);
  coincident  d = 0, a = 0, x from the source's frame.
Units: the source's (a URDF: m and rad, as ROS defines it; a robot file: its
own units), angles in deg / rad with --deg / --rad; the title says which.
--yaml writes the same units into the file's units: line.
"""


def _num(x: float) -> str:
    text = f"{x:.10g}"
    return "0" if text in ("-0", "0") else text


def _frame_text(value, length_unit: str, angle_unit: str) -> str:
    if value is None:
        return "identity"
    if isinstance(value, dict):
        xyz = " ".join(_num(v) for v in value["xyz"])
        rpy = " ".join(_num(v) for v in value["rpy"])
        return f"xyz [{length_unit}] ({xyz}), rpy [{angle_unit}] ({rpy})"
    return "matrix " + "; ".join(" ".join(_num(v) for v in row) for row in value)


def dh_renderable(table) -> Table:
    """The rich table of a ``DHTable`` (values as ``table_to_dict`` writes them)."""
    data = table_to_dict(table)
    lu, au = table.length_unit, table.angle_unit
    modified = table.convention == "mdh"
    kind = "modified (Craig) D-H" if modified else "standard D-H"
    out = Table(
        title=escape(f"{table.name}: {kind} table ({lu}, {au})"),
        box=box.SIMPLE_HEAD,
        caption=escape(
            f"base: {_frame_text(data.get('base'), lu, au)}\n"
            f"tool: {_frame_text(data.get('tool'), lu, au)}"
        ),
    )
    if modified:
        heads, keys = ("alpha(i-1)", "a(i-1)", "theta", "d"), ("alpha", "a", "theta", "d")
    else:
        heads, keys = ("a", "alpha", "d", "theta"), ("a", "alpha", "d", "theta")
    out.add_column("i", justify="right")
    for head in heads:
        out.add_column(head, justify="right")
    out.add_column("limits", justify="right")
    out.add_column("frame")
    out.add_column("joint")
    for i, (row, r) in enumerate(zip(data["joints"], table.rows), start=1):
        limits = row.get("limits")
        lim = f"{_num(limits[0])}..{_num(limits[1])}" if limits else "none"
        kind = "R" if r.type == "revolute" else "P"
        out.add_row(f"{i} {kind}", *(_num(row[k]) for k in keys), lim, r.frame, escape(r.name))
    return out


@click.command("dh", help=DH_HELP)
@click.argument("robot")
@click.option("--modified", is_flag=True, help="Modified (Craig) D-H instead of standard.")
@click.option(
    "--yaml",
    "as_yaml",
    is_flag=True,
    help="Print the table as a robot file (that ikcheck reads back) instead of a table.",
)
@angle_unit_options("Angles (alpha, theta, revolute limits, rpy)")
@xacro_option
def dh_command(robot: str, modified: bool, as_yaml: bool, angle_unit: str | None) -> None:
    try:
        table = dh_table(load_chain(robot, xacro_args_of_context()), modified=modified)
    except IkcheckError as exc:
        raise UsageError(str(exc)) from None
    if angle_unit is not None:
        table = dataclasses.replace(table, angle_unit=angle_unit)
    if as_yaml:
        sys.stdout.write(table_to_yaml(table))
        return
    out, _ = consoles(None)
    renderable = dh_renderable(table)
    # never squeezed to an 80-column default: a cut number is a wrong number
    width = Measurement.get(out, out.options.update(width=10_000), renderable).maximum
    out.width = max(out.width, width)
    out.print(renderable)
