"""Pieces every command shares: errors -> exit 2, robot argument, consoles, JSON output."""

from __future__ import annotations

import dataclasses
import math
import shlex
import sys
import time
from collections.abc import Iterable
from typing import TYPE_CHECKING

import click
import numpy as np

from ..errors import IkcheckError
from ..model.robot import Robot, load_robot
from ..texts import printable
from ..verification.options import SHARED
from .json_text import dumps_indented

if TYPE_CHECKING:
    from rich.console import Console


class UsageError(click.ClickException):
    """Bad usage or input: ``Error: ...`` on stderr, exit status 2, no traceback. The
    message may quote untrusted text (a file name, a tested IK's exception): characters
    that do not print are shown as escapes."""

    exit_code = 2

    def __init__(self, message: str) -> None:
        super().__init__(printable(message))


def robot_argument(value: str) -> Robot:
    """Load ROBOT (a robot file, a URDF or a bundled name), turning every problem into exit 2.

    ``--xacro-arg`` values (``xacro_option``) are taken from the click context.
    """
    try:
        return load_robot(value, xacro_args_of_context())
    except IkcheckError as exc:
        raise UsageError(str(exc)) from None


def xacro_args_of_context() -> dict[str, str]:
    """The ``--xacro-arg`` values of the running command, ``{}`` outside click."""
    ctx = click.get_current_context(silent=True)
    return dict(ctx.meta.get("ikcheck.xacro_args", {})) if ctx is not None else {}


def _store_xacro_args(ctx: click.Context, _param, values: tuple[str, ...]) -> None:
    args = {}
    for text in values:
        name, sep, value = text.partition(":=")
        if not sep or not name.strip():
            raise UsageError(f"--xacro-arg {text!r}: expected NAME:=VALUE")
        args[name.strip()] = value
    ctx.meta["ikcheck.xacro_args"] = args


xacro_option = click.option(
    "--xacro-arg",
    "xacro_args",
    metavar="NAME:=VALUE",
    multiple=True,
    expose_value=False,
    callback=_store_xacro_args,
    help="An argument of a ROBOT.xacro, as on xacro's command line (repeatable).",
)


def angle_unit_options(what: str):
    """``--deg`` / ``--rad``: the angle unit of ``what`` (the numbers typed and shown),
    instead of the robot file's (a URDF's: rad). The command's ``angle_unit`` is
    "deg", "rad" or None (the file's); `in_angle_unit` applies it."""

    def add(func):
        for unit, word in (("rad", "radians"), ("deg", "degrees")):
            func = click.option(
                f"--{unit}",
                "angle_unit",
                flag_value=unit,
                default=None,
                help=f"{what} in {word}, whatever the robot file's angle unit.",
            )(func)
        return func

    return add


def in_angle_unit(robot: Robot, unit: str | None) -> Robot:
    """``robot`` with its command-line numbers read and shown in angle ``unit`` (None:
    the file's). Only the display unit changes: the robot's SI data are the same."""
    if unit is None or unit == robot.angle_unit:
        return robot
    return dataclasses.replace(robot, angle_unit=unit)


def joint_units(robot: Robot) -> list[str]:
    """The unit of each joint's value on the command line: angle or length unit."""
    return [robot.angle_unit if j.revolute else robot.length_unit for j in robot.joints]


def joint_units_text(robot: Robot) -> str:
    """``joint values in deg (q3 in mm)``: the units of joint values typed or shown."""
    units = joint_units(robot)
    odd = [f"q{j + 1}" for j, u in enumerate(units) if u != robot.angle_unit]
    tail = f" ({', '.join(odd)} in {robot.length_unit})" if odd else ""
    return f"joint values in {robot.angle_unit}{tail}"


def outside_limits(robot: Robot, q: np.ndarray) -> list[str]:
    """``q5 = 300 deg is outside [-100, 100]`` for each joint of ``q`` (n,), SI, outside
    the robot's limits; values and limits in the command line's units. A value beyond
    a turn in radians asks whether degrees were meant."""
    from ..solver.limits import outside

    shown = robot.to_file_units(q)
    lower, upper = robot.to_file_units(robot.lower), robot.to_file_units(robot.upper)
    out = []
    for j in np.flatnonzero(outside(robot, q)):
        unit = joint_units(robot)[j]
        text = f"q{j + 1} = {shown[j]:g} {unit} is outside [{lower[j]:g}, {upper[j]:g}]"
        if unit == "rad" and abs(q[j]) > 2 * math.pi:
            text += " (degrees? add --deg)"
        out.append(text)
    return out


def consoles(json_path: str | None) -> tuple[Console, Console]:
    """(tables, messages). With ``--json -`` the tables go to stderr, stdout is JSON only."""
    from rich.console import Console  # (here: ``verify`` loads its IK before rich imports)

    err = Console(stderr=True)
    out = err if json_path == "-" else Console()
    return out, err


def write_json(json_path: str | None, payload) -> None:
    """Write ``payload`` as strict JSON to ``json_path`` ('-' is stdout); no-op for None."""
    if json_path is not None:
        write_json_text(json_path, [dumps_indented(payload) + "\n"])


def write_json_text(json_path: str | None, chunks: Iterable[str]) -> None:
    """Write JSON text given in pieces to ``json_path`` ('-' is stdout) as they come.

    The pieces are written one by one, so a long output is never held whole in
    memory; a file that cannot be written is a usage error (exit 2). No-op for None.
    """
    if json_path is None:
        return
    if json_path == "-":
        sys.stdout.writelines(chunks)
        sys.stdout.flush()
        return
    try:
        with open(json_path, "w", encoding="utf-8") as fh:
            fh.writelines(chunks)
    except OSError as exc:
        raise UsageError(f"--json {json_path}: cannot write: {exc.strerror or exc}") from None


json_option = click.option(
    "--json",
    "json_path",
    metavar="PATH|-",
    default=None,
    help="Also write the result as JSON (metres, radians) to PATH; '-' writes only JSON to stdout.",
)


POSITIVE = click.FloatRange(min=0, min_open=True)


def spec_option(name: str):
    """The click option of ``verification.options.OPTIONS[name]``: its default, range,
    metavar and help from there, checked by the library's own ``Option.check``."""
    from ..verification.options import OPTIONS

    spec = OPTIONS[name]
    flag = "--" + name.replace("_", "-")
    if spec.flag:
        return click.option(flag, is_flag=True, default=spec.default, help=spec.help)

    def check(ctx, param, value):
        if value is None and spec.default is None:
            return value
        try:
            return spec.check(value)
        except IkcheckError as exc:
            raise click.BadParameter(str(exc), ctx, param) from None

    return click.option(
        flag,
        default=spec.default,
        show_default=spec.default is not None,
        type=click.IntRange(min=spec.minimum) if spec.whole else POSITIVE,
        metavar=spec.unit or None,
        callback=check,
        help=spec.help,
    )


#: The options verify and grade share (``verification.options.SHARED``).
SHARED_OPTIONS = SHARED


def check_options(func):
    """The options verify and grade share, each with its default shown."""
    for name in reversed(SHARED_OPTIONS):
        func = spec_option(name)(func)
    return func


#: The defaults of `solution_options` (omitted from reproduce lines too).
SOLUTION_DEFAULTS = {"solutions": "all", "start": "random", "min_success": 100.0}


def _start_value(ctx, param, value: str) -> str:
    """``--start``: refuse a bad value with exit 2 (click's usage error)."""
    from ..verification.starts import parse_start

    try:
        return str(parse_start(value))
    except IkcheckError as exc:
        raise click.BadParameter(str(exc).removeprefix("start ")) from None


def solution_options(func):
    """``--solutions``, ``--start``, ``--min-success`` (verify, grade, compare)."""
    options = [
        click.option(
            "--solutions",
            type=click.Choice(["all", "one"]),
            default="all",
            show_default=True,
            help="all: every in-limit configuration must be returned. one: every reachable"
            " in-limit pose must get at least one solution that reaches it (numerical and"
            " controller-style IKs); missing configurations are then information.",
        ),
        click.option(
            "--start",
            default="random",
            show_default=True,
            metavar="random|near:RAD",
            callback=_start_value,
            help="Start configuration q0 for an IK called as f(T, robot, q0) (and the 'q0'"
            " field of --ik-cmd requests): uniform in the limits from the seed, or the"
            " original moved by up to RAD (rad or m) per joint; with --solutions one,"
            " near:RAD requires the original back.",
        ),
        click.option(
            "--min-success",
            default=100.0,
            show_default=True,
            type=click.FloatRange(0, 100),
            metavar="PCT",
            help="With --solutions one: the percentage of reachable poses that must be"
            " solved to pass.",
        ),
    ]
    for option in reversed(options):
        func = option(func)
    return func


def _load_rubric(ctx: click.Context, _param, value: str | None):
    """``--rubric FILE`` as a `Rubric` (the default when not given); a bad file is exit 2."""
    from ..grading.rubric import default_rubric, load_rubric

    try:
        return load_rubric(value) if value is not None else default_rubric()
    except IkcheckError as exc:
        raise UsageError(f"--rubric: {exc}") from None


def _show_rubric(ctx: click.Context, _param, value: bool) -> None:
    """``--show-rubric``: where the default rubric is, its name and hash; then exit 0."""
    if not value or ctx.resilient_parsing:
        return
    from ..grading.rubric import DEFAULT_RUBRIC, default_rubric

    click.echo(f"{DEFAULT_RUBRIC}\n{default_rubric().short()}")
    click.echo("Copy it, edit the copy and pass it with --rubric FILE (docs/grade.md).")
    ctx.exit(0)


def rubric_options(func):
    """``--rubric FILE`` (the parsed `Rubric` as the ``rubric`` argument) and the eager
    ``--show-rubric`` that prints where the default rubric file is."""
    func = click.option(
        "--show-rubric",
        is_flag=True,
        expose_value=False,
        is_eager=True,
        callback=_show_rubric,
        help="Print where the default rubric file is (its name and sha256) and exit.",
    )(func)
    return click.option(
        "--rubric",
        default=None,
        metavar="FILE",
        callback=_load_rubric,
        help="Score with this rubric (YAML: weights per check and case group, penalties,"
        " pass mark; docs/grade.md)  [default: the packaged one, see --show-rubric]",
    )(func)


def reproduce_line(words: list[str], **options) -> str:
    """A shell command line: ``words`` then ``--option value`` for each given option.

    ``samples`` and ``seed`` always appear; the other options of `check_options` only
    when they differ from their defaults; None values never.
    """
    from ..verification.options import DEFAULTS

    shaping = ("timeout", "load_timeout", "memory_mb", "tol_translation", "tol_rotation")
    defaults = {**{name: DEFAULTS[name] for name in shaping}, **SOLUTION_DEFAULTS}
    out = list(words)
    for name, value in options.items():
        if value is None or (name in defaults and value == defaults[name]):
            continue
        out += [
            "--" + name.replace("_", "-"),
            f"{value:g}" if isinstance(value, float) else str(value),
        ]
    return shlex.join(out)


def write_text(path: str, text: str, option: str) -> None:
    """Write ``text`` to ``path`` (UTF-8); a failure is a usage error naming ``option``."""
    try:
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text)
    except OSError as exc:
        raise UsageError(f"{option} {path}: cannot write: {exc.strerror or exc}") from None


#: Seconds between two progress lines on a stderr that is not a terminal (a CI log, a
#: file): a slow run shows it is alive, a fast one (under this) prints none.
PROGRESS_LINE_SECONDS = 5.0


class LineProgress:
    """``progress_bar``'s interface (a context manager with ``add_task`` and ``update``)
    for a stderr that is not a terminal: one plain line, ``verifying: 120 of 755 (16%),
    12 s``, every ``PROGRESS_LINE_SECONDS`` at most, instead of a live bar."""

    def __init__(self, err: Console, clock=time.monotonic):
        self.err = err
        self.clock = clock
        self.started = self.last = clock()
        self.tasks: list[dict] = []

    def __enter__(self) -> LineProgress:
        return self

    def __exit__(self, *exc) -> None:
        return None

    def add_task(self, description: str, total: int | None = None) -> int:
        self.tasks.append({"description": description, "total": total, "completed": 0})
        return len(self.tasks) - 1

    def update(self, task: int, **fields) -> None:
        """Record ``completed``, ``total``, ``description`` (rich markup); print a line
        when the last one is ``PROGRESS_LINE_SECONDS`` old."""
        state = self.tasks[task]
        state.update({k: v for k, v in fields.items() if v is not None})
        now = self.clock()
        if now - self.last < PROGRESS_LINE_SECONDS:
            return
        self.last = now
        done, total = state["completed"], state["total"]
        count = f"{done} of {total} ({100 * done / total:.0f}%)" if total else f"{done}"
        from rich.text import Text

        what = Text.from_markup(state["description"]).plain
        self.err.print(Text(f"{what}: {count}, {now - self.started:.0f} s"), soft_wrap=True)


def progress_bar(err: Console, transient: bool = True):
    """A rich progress bar on the stderr console; on a stderr that is not a terminal, a
    ``LineProgress`` (a line every few seconds)."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    if not err.is_terminal:
        return LineProgress(err)
    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
    )
    return Progress(*columns, console=err, transient=transient)


plot_option = click.option(
    "--plot",
    "plot_path",
    default=None,
    metavar="FILE.png|FILE.svg",
    help="Also draw the configuration(s) as 3D stick figures to FILE (PNG or SVG; needs"
    " matplotlib: pip install 'ikcheck[plots]').",
)


def plot_check(plot_path: str | None) -> None:
    """Refuse ``--plot`` early (exit 2) for a bad extension or a missing matplotlib."""
    if plot_path is None:
        return
    from ..pictures.plots import require

    try:
        require(plot_path)
    except IkcheckError as exc:
        raise UsageError(str(exc)) from None


def plot_write(plot_path: str | None, robot, panels, title: str, err) -> None:
    """Draw ``panels`` (`pictures.plots.Panel`) to ``plot_path``; no-op for None."""
    if plot_path is None:
        return
    from ..pictures.plots import plot_configurations

    try:
        plot_configurations(robot, panels, plot_path, title)
    except OSError as exc:
        raise UsageError(f"--plot {plot_path}: cannot write: {exc.strerror or exc}") from None
    err.print(f"plot written to {plot_path}")
