"""``ikcheck verify ROBOT --ik TARGET | --ik-cmd COMMAND``: the full verification of an IK."""

from __future__ import annotations

import time

import click

from ..errors import IkcheckError
from ..grading import VISIBILITIES
from .common import (
    UsageError,
    check_options,
    consoles,
    json_option,
    progress_bar,
    reproduce_line,
    robot_argument,
    rubric_options,
    solution_options,
    spec_option,
    write_json,
    write_text,
    xacro_option,
)
from .json_text import dumps_indented

#: The options a reproduce line of the HTML page repeats, in its order.
REPRODUCED = (
    "samples",
    "seed",
    "timeout",
    "total_timeout",
    "load_timeout",
    "memory_mb",
    "tol_translation",
    "tol_rotation",
    "solutions",
    "start",
    "min_success",
)

VERIFY_HELP = """Verify an IK implementation of ROBOT (a robot file, a URDF or a bundled name).

The tested IK is a Python function (--ik path/to/file.py:function or
package.module:function; the function defaults to 'ik'), called as f(T) or
f(T, robot) with T the 4x4 TCP pose in metres, returning every solution as a
(k, n) array; or a program in any language (--ik-cmd "COMMAND") speaking the
JSON-lines protocol. It runs in a separate worker process with a time limit per
call and a memory limit; crashes, hangs and bad output are counted, not fatal.

Units: the tested IK gets T in metres and returns joint values in radians
(metres for prismatic joints), whatever ROBOT's file says. The tables show joint
values in the robot file's units (a URDF: rad) and pose errors in m and rad, the
failing cases say which; --tol-translation is in m, --tol-rotation and
--start near:RAD in rad (m for prismatic joints); the JSON is in m and rad.

\b
Checks (the course notes' methodology), on joint vectors sampled in every sign
quadrant the limits allow plus hard cases (joints at 0 and +-pi/2, wrist and
shoulder singularities, workspace boundary, joint limits, unreachable poses):
  1. joints -> FK -> tested IK: the original joint vector among the solutions
     (angles modulo 2 pi; at a singularity any member of its family);
  2. every returned solution FK-checked against the pose; unreachable poses
     must get no solution;
  3. every in-limit configuration of the reference solver returned, and no
     joint vector returned twice (a double root or singular family may come twice).

Where rounding alone decides the answer (a pose exactly on the workspace
boundary: arm stretched or folded, W on the shoulder cylinder), no solution and
the double root once or twice are all right: what the IK did there is reported
as a note, not a failure (--strict counts notes as failures).

With --solutions one (numerical or controller-style IKs that return one
configuration), every reachable in-limit pose must get a solution that reaches
it; the report gives the success rate per quadrant and kind and the
configurations the IK chose. An IK taking three positional arguments is called
as f(T, robot, q0) with a start configuration (--start).

A failing run ends its summary with a diagnosis: the most likely defect and its
evidence (which configurations are missing, how wrong rows differ from the
nearest correct one, signs the failures share). --case N reruns case N alone and
shows it next to the reference configurations.

For course platforms: --gradescope FILE writes Gradescope's autograder
results.json (the grade score of docs/grade.md under --rubric, one test per part
of it; examples/gradescope/ is an autograder to upload), --junit FILE writes
JUnit XML (one testcase per check, the first failing case in the message) that
GitHub Actions, GitLab and Jenkins show.

The same --seed gives the same report (the per-call times, in the tables, join
the JSON only with --timings). Exit status: 0 passed, 1 failed,
2 bad usage or input (robot, target that cannot be loaded).
"""


def _save_failures(path: str, robot, report) -> int:
    """Write every failing pose as a pose file that ``ikcheck solve --poses`` reads."""
    from ..model.poses import poses_to_yaml

    text = poses_to_yaml(robot, report.failing_poses, report.failing_notes)
    if not len(report.failing_poses):
        text += "# no failing case\n[]\n"
    try:
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text)
    except OSError as exc:
        raise UsageError(f"--save-failures {path}: cannot write: {exc.strerror or exc}") from None
    return len(report.failing_poses)


def _json_text(payload) -> str:
    return dumps_indented(payload) + "\n"


class _PlatformFiles:
    """--gradescope and --junit: what to write where (None: not asked)."""

    def __init__(self, gradescope: str | None, points: float, visibility: str, junit: str | None):
        self.gradescope, self.points, self.visibility, self.junit = (
            gradescope,
            points,
            visibility,
            junit,
        )

    def write(self, report, rubric, command: str, seconds: float) -> None:
        from ..grading.gradescope import gradescope_results
        from ..grading.junit import junit_xml

        if self.gradescope is not None:
            results = gradescope_results(
                report,
                rubric,
                visibility=self.visibility,
                max_score=self.points,
                execution_time=seconds,
                command=command,
            )
            write_text(self.gradescope, _json_text(results), "--gradescope")
        if self.junit is not None:
            write_text(self.junit, junit_xml(report), "--junit")

    def write_error(self, message: str, rubric) -> None:
        from ..grading.gradescope import error_results

        if self.gradescope is not None:
            results = error_results(message, rubric, self.visibility)
            write_text(self.gradescope, _json_text(results), "--gradescope")


@click.command("verify", help=VERIFY_HELP)
@click.argument("robot")
@xacro_option
@click.option(
    "--ik",
    "ik",
    default=None,
    metavar="TARGET",
    help="The IK to test: path/to/file.py:function or package.module:function.",
)
@click.option(
    "--ik-cmd",
    "ik_cmd",
    default=None,
    metavar="COMMAND",
    help="The IK to test as a program speaking the JSON-lines protocol.",
)
@check_options
@solution_options
@spec_option("total_timeout")
@json_option
@click.option(
    "--save-failures",
    "save_path",
    default=None,
    metavar="FILE",
    help="Write the pose of every failing case to FILE (YAML, robot file units; "
    "read by 'ikcheck solve ROBOT --poses FILE').",
)
@click.option(
    "--confine",
    is_flag=True,
    help="Run the tested code confined, as grade does (docs/sandbox.md); the JSON then has a"
    " 'confinement' object.",
)
@click.option(
    "--forbid",
    default="",
    metavar="MODULE,...",
    help="With --confine: top-level modules the tested code may not import (ikcheck never).",
)
@click.option(
    "--timings",
    is_flag=True,
    help="Add the 'timing' (seconds) and 'call_time_us' objects to the JSON; such JSON"
    " differs between runs.",
)
@click.option(
    "--cache-dir",
    "cache_dir",
    default=None,
    metavar="DIR",
    help="Keep the sampled cases and their reference solutions in DIR and reuse them when"
    " the same robot, samples, seed and options come again (the report is the same)."
    "  [default: $IKCHECK_CACHE_DIR, else $XDG_CACHE_HOME/ikcheck, else ~/.cache/ikcheck]",
)
@click.option("--no-cache", is_flag=True, help="Neither read nor write the case cache.")
@click.option(
    "--html",
    "html_path",
    default=None,
    metavar="FILE",
    help="Also write the report as one self-contained HTML page (the same seed gives the"
    " same bytes).",
)
@click.option(
    "--case",
    "case",
    type=click.IntRange(min=0),
    default=None,
    metavar="N",
    help="Rerun case N only (the failing cases are listed by their N) and show its pose, the"
    " original, the reference configurations and what the IK returned, side by side.",
)
@click.option(
    "--html-timing",
    is_flag=True,
    help="Show the wall times in the HTML page; such a page differs between runs.",
)
@click.option(
    "--gradescope",
    "gradescope_path",
    default=None,
    metavar="FILE",
    help="Also write Gradescope's autograder results.json to FILE (docs/grade.md); written"
    " with score 0 and the reason when the IK cannot be loaded.",
)
@click.option(
    "--gradescope-points",
    default=100.0,
    show_default=True,
    type=click.FloatRange(min=0, min_open=True),
    metavar="POINTS",
    help="The assignment's points on Gradescope: the 0-100 score is scaled to them.",
)
@click.option(
    "--gradescope-visibility",
    default="visible",
    show_default=True,
    type=click.Choice(VISIBILITIES),
    help="When students see the results (Gradescope's visibility).",
)
@click.option(
    "--junit",
    "junit_path",
    default=None,
    metavar="FILE",
    help="Also write JUnit XML to FILE: one testcase per check (docs/grade.md).",
)
@rubric_options
def verify_command(
    robot,
    ik,
    ik_cmd,
    json_path,
    save_path,
    confine,
    forbid,
    timings,
    cache_dir,
    no_cache,
    html_path,
    html_timing,
    case,
    gradescope_path,
    gradescope_points,
    gradescope_visibility,
    junit_path,
    rubric,
    **options,
) -> None:
    """``options``: the shared options and --total-timeout, as ``verify()`` names them."""
    if (ik is None) == (ik_cmd is None):
        raise UsageError(
            'give the IK to test with exactly one of --ik TARGET or --ik-cmd "COMMAND"'
        )
    model = robot_argument(robot)
    from ..sandbox import prestart

    names = {
        "confine": confine,
        "forbid": [m.strip() for m in forbid.split(",") if m.strip()],
        "confine_context": "run",
        "case": case,
        **options,
    }
    if ik is not None:  # the worker __main__ started, if any, loads the IK from here on
        prestart.load_early(model, ik, names)
    from ..sandbox.target import Command
    from ..verification.case_cache import default_dir
    from ..verification.report import deterministic
    from ..verification.run import verify
    from .verify_tables import case_renderables, verify_renderables

    target = Command(ik_cmd) if ik_cmd is not None else ik
    out, err = consoles(json_path)
    command = reproduce_line(
        ["ikcheck", "verify", robot, *(["--ik", ik] if ik is not None else ["--ik-cmd", ik_cmd])],
        **{name: options[name] for name in REPRODUCED},
    )
    platform = _PlatformFiles(gradescope_path, gradescope_points, gradescope_visibility, junit_path)
    started = time.monotonic()
    try:
        with progress_bar(err) as bar:
            task = bar.add_task("verifying", total=None)

            def advance(done: int, total: int) -> None:
                bar.update(task, completed=done, total=total)

            report = verify(
                model,
                target,
                progress=advance,
                prestarted=prestart.claim(),  # the worker __main__ started, if any
                cache_dir=None if no_cache else (cache_dir or default_dir()),
                **names,
            )
    except IkcheckError as exc:
        platform.write_error(str(exc), rubric)  # the student sees why on Gradescope
        raise UsageError(str(exc)) from None
    render = case_renderables if case is not None else verify_renderables
    out.print(render(report, model))
    if case is None:  # one rerun case is no grade
        platform.write(report, rubric, command, time.monotonic() - started)
    if confine:
        from .grade import confinement_lines

        for line in confinement_lines([{"submission": "", **report}]):
            from rich.text import Text

            err.print(Text(line))
    payload = dict(report) if timings else deterministic(report)
    write_json(json_path, payload)
    if html_path is not None:
        from ..pictures.html import verify_page

        page = verify_page(report, model, command=command, timing=html_timing)
        write_text(html_path, page, "--html")
        err.print(f"HTML report written to {html_path}")
    if save_path is not None:
        count = _save_failures(save_path, model, report)
        err.print(f"{count} failing pose(s) written to {save_path}")
    if not report["passed"]:
        raise SystemExit(1)
