"""``ikcheck grade ROBOT DIR``: verify every submission in a folder, one row each."""

from __future__ import annotations

from pathlib import Path

import click
from rich.markup import escape
from rich.table import Table
from rich.text import Text

from ..errors import IkcheckError
from ..grading.cache import atomic_write
from ..grading.files import never_run
from ..grading.results import csv_text
from ..grading.run import GradeOptions, GradeResult, discover, grade
from ..grading.score import score_help
from ..sandbox.confine import PROTECTIONS
from ..texts import printable
from ..verification.options import GRADE_PASSES
from ..verification.run import check_verifiable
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
    xacro_option,
)

GRADE_HELP = f"""Verify every submission in DIR against ROBOT, one row each.

A submission is every NAME.py directly in DIR and every folder NAME/ holding the
entry file (ik.py, see --file); names starting with '.' or '_' are skipped. Every
submission gets the same seed and samples. Each one runs in its own worker process
and temporary folder, within --timeout per call, --memory-mb, and --submission-timeout
in total; one that hangs, crashes or exits only loses its own row. A NAME.py gets no
other file of DIR (course helpers: --helper); a submission holding a symbolic link,
a FIFO, a socket or a device is not graded, and its row names those entries.

Units as in verify: the tested code gets T in metres and returns radians (metres
for prismatic joints); the tolerances are in m and rad; JSON and CSV in m and rad.

\b
{score_help()}

--rubric FILE scores with another rubric (YAML; --show-rubric prints where the
default one is, to copy); the table, JSON, CSV and HTML name the rubric used
(name and sha256), so a published grade can be reproduced. Cached results are
scored again under a new rubric without running anything.

The tested code runs confined (--no-confine to switch off): it reads only the
interpreter, the libraries and a private copy of its own files, writes only its
temporary folder, cannot import ikcheck (nor --forbid modules), start processes,
open sockets, signal, trace or act on other processes, use any capability, or hold
memory beyond --memory-mb. The confinement line under the table says which
protections this machine put in force, and a warning which it could not
(docs/sandbox.md).

Results are cached in DIR/.ikcheck-cache (see --cache-dir), keyed by the submission's
files, the robot, every option and the ikcheck version: re-running only grades what
changed (--fresh re-grades all). Exit status 1 when any submission fails.
"""


#: Below this console width (characters) the reasons leave the table for a list under it:
#: the other seven columns take about 80, and a reason folded into a dozen characters a
#: line is unreadable.
REASONS_INLINE_WIDTH = 110


def _print_results(out, robot, results: list[GradeResult], options: GradeOptions, rubric) -> None:
    """The table, with the reasons in it on a wide console and listed under it otherwise."""
    inline = out.width >= REASONS_INLINE_WIDTH
    out.print(_table(robot, results, options, rubric, reasons=inline))
    if inline:
        return
    for r in results:
        if r.obj["reason"]:
            line = Text(printable(r.obj["submission"]), style="bold")
            line.append(": " + printable(r.obj["reason"]))
            out.print(line)


def _table(
    robot, results: list[GradeResult], options: GradeOptions, rubric, reasons: bool = True
) -> Table:
    """One row per submission, sorted by name; 'reason' (unless ``reasons`` is False)
    says where the points went."""
    title = f"{robot.name}: {len(results)} submissions, seed {options.seed}"
    table = Table(
        title=f"{title}, {options.samples} samples",
        caption=Text(f"rubric: {rubric.short()}"),
    )
    longest = max((len(printable(r.obj["submission"])) for r in results), default=10)
    # whole names first: the reason column wraps instead
    table.add_column("submission", style="bold", overflow="fold", min_width=min(longest, 24))
    table.add_column("result")
    table.add_column("score", justify="right")
    table.add_column("cases", justify="right")
    if reasons:
        table.add_column("reason", overflow="fold", ratio=1)
    table.add_column("confined", no_wrap=True)
    table.add_column("µs/call", justify="right", no_wrap=True)
    table.add_column("time", justify="right", no_wrap=True)
    for r in results:
        obj = r.obj
        totals = obj.get("totals")
        verdict = (
            "[green]pass[/]"
            if obj["passed"]
            else ("[red]error[/]" if "error" in obj else "[red]FAIL[/]")
        )
        # Text: names and messages are not rich markup; printable: nor terminal controls
        cells = [
            Text(printable(obj["submission"])),
            verdict,
            f"{obj['score']:.1f}",
            str(totals["cases"]) if totals else "-",
        ]
        cells += [Text(printable(obj["reason"]))] if reasons else []
        cells += [
            _confinement(obj, options.confine)[0],
            _call_cell(r.call_time_us),
            "cached" if r.cached else f"{r.seconds:.1f} s",
        ]
        table.add_row(*cells)
    return table


def _call_cell(call_time: dict | None) -> str:
    """Median per-call time of the tested code (µs), "-" when unknown (cached, error)."""
    median = (call_time or {}).get("median")
    return "-" if median is None else f"{median:.0f}"


def confinement_words(conf, requested: bool = True) -> tuple[str, str]:
    """How a row's confinement reads: (short cell, sentence).

    ``conf`` the row's ``confinement`` report (None when the row has none); ``requested``
    False for ``--no-confine``. "confined": every protection of ``PROTECTIONS`` in force;
    "partly": some off (named, with the worker's notes); "no": none in force or not asked
    for; "unknown": confined was asked for but no report came back (the submission was
    stopped from outside before verify finished), which says nothing of a breach.
    """
    if not requested:
        return "no", "not confined (--no-confine)"
    if not isinstance(conf, dict):
        return "unknown", (
            "not reported (the submission was stopped from outside, e.g. at its time limit,"
            " before its report came back)"
        )
    off = [p for p in PROTECTIONS if not conf.get(p)]
    why = "; ".join(conf.get("notes") or [])
    if not off:
        return "confined", "confined (" + ", ".join(PROTECTIONS) + ")"
    if len(off) == len(PROTECTIONS):
        return "no", f"not confined ({why or 'no protection in force'})"
    return "partly", f"partly confined: {', '.join(off)} off" + (f" ({why})" if why else "")


def _confinement(obj: dict, requested: bool) -> tuple[str, str]:
    """`confinement_words` of a row; a row never run (its files refused) has none."""
    if never_run(obj):
        return "-", "none: never run (not graded)"
    return confinement_words(obj.get("confinement"), requested)


def confinement_lines(objects: list[dict], requested: bool = True) -> list[str]:
    """One line per distinct confinement of the rows (``confinement_words``), naming the
    rows when they differ."""
    groups: dict[str, list[str]] = {}
    for obj in objects:
        text = _confinement(obj, requested)[1]
        groups.setdefault(text, []).append(printable(obj["submission"]))
    lines = []
    for text, names in groups.items():
        which = "" if len(groups) == 1 else f" of {', '.join(names)}"
        lines.append(f"confinement{which}: {text}")
    return lines


def confinement_warning(objects: list[dict]) -> str | None:
    """One warning for the protections that some confined row went without, with the
    worker's reasons (docs/sandbox.md, "Where a mechanism is missing"); None when every
    confined row had them all (or nothing was confined)."""
    confs = [o["confinement"] for o in objects if isinstance(o.get("confinement"), dict)]
    missing = [p for p in PROTECTIONS if any(not c.get(p) for c in confs)]
    if not missing:
        return None
    why = sorted({n for c in confs for n in c.get("notes", [])})
    text = f"this machine did not give every protection: {', '.join(missing)} off"
    return text + (f" ({'; '.join(why)})" if why else "") + "; see docs/sandbox.md"


def _write_html(out_dir: str, model, objects: list[dict], subs, words: list[str], opts) -> str:
    """``--html DIR``: the class page and one page per submission; returns the class page's path.

    ``words`` the grade command line as given (robot, folder, --file, --function);
    ``opts`` the check options, for the reproduce lines.
    """
    from ..pictures.classpage import INDEX, grade_pages, write_pages

    robot_arg, folder, function = words[2], words[3], opts.pop("function")
    root = Path(folder)
    commands = {}
    for sub in subs:
        try:
            entry = root / sub.entry.relative_to(root.resolve())
        except ValueError:  # a path that leaves the folder (symbolic link): say it as found
            entry = sub.entry
        target = f"{entry}:{function}"
        commands[sub.name] = reproduce_line(
            ["ikcheck", "verify", robot_arg, "--ik", target], **opts
        )
    pages = grade_pages(objects, model, command=reproduce_line(words, **opts), commands=commands)
    try:
        write_pages(out_dir, pages)
    except OSError as exc:
        raise UsageError(f"--html {out_dir}: cannot write: {exc.strerror or exc}") from None
    return str(Path(out_dir) / INDEX)


def _write_csv(path: str | None, objects: list[dict], call_times=None) -> None:
    if path is None:
        return
    text = csv_text(objects, call_times)
    if path == "-":
        click.echo(text, nl=False)
        return
    try:
        atomic_write(Path(path).resolve(), text)
    except OSError as exc:
        raise UsageError(f"--csv {path}: cannot write: {exc.strerror or exc}") from None


@click.command("grade", help=GRADE_HELP)
@click.argument("robot")
@xacro_option
@click.argument("folder", metavar="DIR")
@click.option(
    "--file",
    "entry",
    default="ik.py",
    show_default=True,
    metavar="NAME.py",
    help="Entry file of a folder submission NAME/.",
)
@click.option(
    "--function", default="ik", show_default=True, metavar="NAME", help="Function to test."
)
@click.option(
    "--helper",
    "helpers",
    multiple=True,
    metavar="PATH",
    help="A course helper (NAME.py or a package folder) copied next to every submission's"
    " entry file, so that each may import it (repeatable). Otherwise a NAME.py submission"
    " gets no other file of DIR.",
)
@check_options
@solution_options
@spec_option("submission_timeout")
@click.option(
    "--jobs",
    "-j",
    default=None,
    type=click.IntRange(min=1),
    metavar="N",
    help="Submissions graded at once  [default: the number of CPUs]",
)
@rubric_options
@json_option
@click.option(
    "--csv",
    "csv_path",
    default=None,
    metavar="PATH",
    help="Also write one CSV row per submission to PATH ('-': standard output).",
)
@click.option(
    "--cache-dir", default=None, metavar="PATH", help="Cache folder  [default: DIR/.ikcheck-cache]"
)
@click.option("--no-cache", is_flag=True, help="Neither read nor write the cache.")
@click.option("--fresh", is_flag=True, help="Re-grade every submission (and refresh the cache).")
@click.option(
    "--allow-network",
    is_flag=True,
    help="Let submissions use the network (by default it is cut off where Linux allows).",
)
@click.option(
    "--no-confine",
    is_flag=True,
    help="Run the tested code unconfined (it can then read and write what you can).",
)
@click.option(
    "--forbid",
    default="",
    metavar="MODULE,...",
    help="Top-level modules the tested code may not import (ikcheck never), e.g. eaik,ik_geo.",
)
@click.option(
    "--timings",
    is_flag=True,
    help="Add a 'run' field (seconds, cached, call_time_us) to each JSON object and the"
    " per-call time columns to the CSV; such output differs between runs.",
)
@click.option(
    "--html",
    "html_dir",
    default=None,
    metavar="DIR",
    help="Also write HTML pages to DIR: index.html (scores, one sortable row per submission)"
    " and one verify report page per submission.",
)
def grade_command(
    robot,
    folder,
    entry,
    function,
    helpers,
    jobs,
    json_path,
    csv_path,
    cache_dir,
    no_cache,
    fresh,
    allow_network,
    no_confine,
    forbid,
    timings,
    html_dir,
    rubric,
    **verify_options,
) -> None:
    if json_path == "-" and csv_path == "-":
        raise UsageError("--json - and --csv -: only one of them can go to standard output")
    try:
        options = GradeOptions(
            function=function,
            allow_network=allow_network,
            confine=not no_confine,
            forbid=tuple(m.strip() for m in forbid.split(",") if m.strip()),
            helpers=tuple(helpers),
            **verify_options,
        )
    except IkcheckError as exc:
        raise UsageError(str(exc)) from None
    model = robot_argument(robot)
    try:
        check_verifiable(model, "grade")  # before looking at the folder
        subs, skipped = discover(folder, entry=entry)
    except IkcheckError as exc:
        raise UsageError(str(exc)) from None
    if not subs:
        raise UsageError(
            f"{folder}: no submissions (expected NAME.py files or NAME/{entry} folders)"
        )
    out, err = consoles("-" if "-" in (json_path, csv_path) else None)
    for name in skipped:
        err.print(f"[yellow]skipped[/] {escape(printable(name))}/: no {escape(entry)} in it")
    try:
        with progress_bar(err) as bar:
            task = bar.add_task("grading", total=len(subs))

            def advance(result: GradeResult, done: int, total: int) -> None:
                shown = escape(printable(f"graded {result.name}"))
                bar.update(task, completed=done, description=shown)

            results = grade(
                model,
                folder,
                entry=entry,
                options=options,
                jobs=jobs,
                cache_dir=cache_dir,
                use_cache=not no_cache,
                fresh=fresh,
                progress=advance,
                submissions=subs,
                rubric=rubric,
            )
    except KeyboardInterrupt:
        err.print("interrupted: finished submissions are kept in the cache; run again to resume")
        raise SystemExit(130) from None
    except IkcheckError as exc:
        raise UsageError(str(exc)) from None
    _print_results(out, model, results, options, rubric)
    for line in confinement_lines([r.obj for r in results], options.confine):
        err.print(Text(line))
    warning = confinement_warning([r.obj for r in results])
    if warning:
        err.print(Text("warning: " + warning, style="yellow"))
    notes = sorted({n for r in results for n in r.notes})
    for note in notes:
        err.print(f"[yellow]note[/]: {escape(printable(note))}")
    objects = [r.obj for r in results]
    if timings:
        objects = [
            {
                **r.obj,
                "run": {
                    "seconds": round(r.seconds, 3),
                    "cached": r.cached,
                    "call_time_us": r.call_time_us,
                },
            }
            for r in results
        ]
    write_json(json_path, objects)
    call_times = [r.call_time_us for r in results] if timings else None
    _write_csv(csv_path, [r.obj for r in results], call_times)
    if html_dir is not None:
        words = ["ikcheck", "grade", robot, folder]
        words += ["--file", entry] if entry != "ik.py" else []
        words += [w for h in helpers for w in ("--helper", h)]
        index = _write_html(
            html_dir,
            model,
            [r.obj for r in results],
            subs,
            words + (["--function", function] if function != "ik" else []),
            dict(
                function=function,
                **{name: verify_options[name] for name in GRADE_PASSES if name != "strict"},
            ),
        )
        err.print(f"HTML pages written: {escape(index)}")
    if not all(o["passed"] for o in objects):
        raise SystemExit(1)
