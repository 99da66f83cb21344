"""``ikcheck compare ROBOT --ik A --ik B --ik-cmd "C" ...``: several IKs on the same cases."""

from __future__ import annotations

import click
from rich.markup import escape
from rich.table import Table
from rich.text import Text

from ..csvcells import csv_document
from ..errors import IkcheckError
from ..solver.geometry import unsupported_reason
from ..texts import printable
from .common import (
    UsageError,
    check_options,
    consoles,
    json_option,
    progress_bar,
    reproduce_line,
    robot_argument,
    solution_options,
    write_json,
    write_text,
)

COMPARE_HELP = """Verify several IK implementations of ROBOT on exactly the same cases.

Each --ik TARGET (path/to/file.py:function or package.module:function) and each
--ik-cmd "COMMAND" runs in its own worker process, as in verify, on the cases
that one sampling (--seed, --samples) gives. One row per IK: verdict, failure
counters, notes, success rate (--solutions one), max pose errors and the time
per call of the tested code (median and 95th percentile, µs, measured in the
worker; for --ik-cmd from request to answer line). The --ik rows come first,
then the --ik-cmd ones, each in the order given.

Units as in verify: each IK gets T in metres and returns radians (metres for
prismatic joints); pose errors in m and rad, times in µs; JSON and CSV in m and rad.

The table is the result: exit status 0 (2 for bad usage); an IK that cannot be
loaded gets a row saying why.
"""


#: Short names of the failure counters in the table (the JSON and CSV spell them out).
SHORT = {
    "wrong_solutions": "wrong",
    "missing_configurations": "missing",
    "original_missing": "orig. missing",
    "duplicates": "dup.",
    "unreachable_with_solutions": "unreach.",
    "crashes": "crash",
    "timeouts": "timeout",
    "invalid_outputs": "invalid",
    "unsolved": "unsolved",
}


def label_of(target: str) -> str:
    """A short label: ``dir/name.py:func`` -> ``name:func`` (``name`` for ``ik``)."""
    head, sep, func = target.rpartition(":")
    if not sep or "/" in func or func.endswith(".py"):
        head, func = target, "ik"
    stem = head.rsplit("/", 1)[-1].removesuffix(".py")
    return stem if func == "ik" else f"{stem}:{func}"


def _fmt(x, spec: str) -> str:
    return "-" if x is None else format(x, spec)


def _table(robot, rows: list[dict], options: dict) -> Table:
    mode = f", solutions {options['solutions']}" if options["solutions"] != "all" else ""
    table = Table(
        title=f"{robot.name}: {rows[0].get('cases', '?') if rows else 0} cases each,"
        f" seed {options['seed']}, {options['samples']} samples{mode}"
    )
    longest = max((len(r["label"]) for r in rows), default=8)
    table.add_column("IK", style="bold", overflow="fold", min_width=min(longest, 24))
    table.add_column("result", no_wrap=True)
    table.add_column("failures", overflow="fold", ratio=1)
    table.add_column("notes", justify="right", no_wrap=True)
    if options["solutions"] == "one":
        table.add_column("solved", justify="right", no_wrap=True)
    for name in ("max m", "max rad", "µs/call", "p95 µs"):
        table.add_column(name, justify="right", no_wrap=True)
    for r in rows:
        one = options["solutions"] == "one"
        if r.get("error"):
            label, error = Text(printable(r["label"])), Text(printable(r["error"]))
            table.add_row(label, "[red]error[/]", error, *["-"] * (5 + one))
            continue
        counters = ", ".join(f"{SHORT.get(k, k)} {v}" for k, v in r["counters"].items())
        call = r["call_time_us"]
        rate = r["success_rate"]
        table.add_row(
            Text(printable(r["label"])),
            "[green]pass[/]" if r["passed"] else "[red]FAIL[/]",
            Text(counters or "-"),
            str(r["notes"]),
            *(["-" if rate is None else f"{rate:.1f}%"] if one else []),
            _fmt(r["max_translation_error"], ".1e"),
            _fmt(r["max_rotation_error"], ".1e"),
            _fmt(call["median"], ".0f"),
            _fmt(call["p95"], ".0f"),
        )
    return table


def csv_rows(rows: list[dict]) -> str:
    """The comparison as CSV (``verification.compare.CSV_COLUMNS``), spreadsheet-safe
    (``csvcells``: IK names and messages come from other people)."""
    from ..verification.compare import CSV_COLUMNS

    lines = []
    for r in rows:
        call = r.get("call_time_us") or {}
        counters = r.get("counters") or {}
        values = {
            **r,
            "failures": ";".join(f"{k}={v}" for k, v in counters.items()),
            "call_us_median": call.get("median"),
            "call_us_p95": call.get("p95"),
            "call_us_max": call.get("max"),
        }
        lines.append([values.get(c) for c in CSV_COLUMNS])
    return csv_document(CSV_COLUMNS, lines)


@click.command("compare", help=COMPARE_HELP)
@click.argument("robot")
@click.option("--ik", "iks", multiple=True, metavar="TARGET", help="A Python IK (repeatable).")
@click.option(
    "--ik-cmd", "cmds", multiple=True, metavar="COMMAND", help="An IK program (repeatable)."
)
@check_options
@solution_options
@json_option
@click.option(
    "--csv", "csv_path", default=None, metavar="PATH", help="Also write CSV ('-': stdout)."
)
@click.option(
    "--html",
    "html_path",
    default=None,
    metavar="FILE",
    help="Also write one HTML page: the table and the quadrant maps side by side.",
)
def compare_command(
    robot,
    iks,
    cmds,
    samples,
    seed,
    timeout,
    load_timeout,
    memory_mb,
    tol_translation,
    tol_rotation,
    strict,
    solutions,
    start,
    min_success,
    json_path,
    csv_path,
    html_path,
) -> None:
    if not iks and not cmds:
        raise UsageError('give the IKs to compare with --ik TARGET and/or --ik-cmd "COMMAND"')
    if json_path == "-" and csv_path == "-":
        raise UsageError("--json - and --csv -: only one of them can go to standard output")
    model = robot_argument(robot)
    why = unsupported_reason(model)
    if why:
        raise UsageError(f"{model.name}: cannot verify IK for this robot: {why}")
    from ..sandbox.target import Command
    from ..verification.compare import compare

    labels = [label_of(t) for t in iks] + [c for c in cmds]
    if len(set(labels)) < len(labels):  # two files of one name: the targets as given
        labels = [*iks, *cmds]
    targets = list(zip(labels, [*iks, *(Command(c) for c in cmds)]))
    options = dict(
        timeout=timeout,
        load_timeout=load_timeout,
        memory_mb=memory_mb,
        tol_translation=tol_translation,
        tol_rotation=tol_rotation,
        strict=strict,
        solutions=solutions,
        start=start,
        min_success=min_success,
    )
    out, err = consoles("-" if "-" in (json_path, csv_path) else None)
    try:
        with progress_bar(err) as bar:
            task = bar.add_task("comparing", total=None)

            def advance(label: str, done: int, total: int) -> None:
                bar.update(task, completed=done, total=total, description=escape(label[-40:]))

            rows, reports = compare(
                model, targets, samples=samples, seed=seed, progress=advance, **options
            )
    except IkcheckError as exc:
        raise UsageError(str(exc)) from None
    out.print(_table(model, rows, {**options, "samples": samples, "seed": seed}))
    write_json(
        json_path,
        {
            "robot": model.name,
            "seed": seed,
            "samples": samples,
            "solutions": solutions,
            "start": start,
            "results": rows,
        },
    )
    if csv_path == "-":
        click.echo(csv_rows(rows), nl=False)
    elif csv_path is not None:
        write_text(csv_path, csv_rows(rows), "--csv")
    if html_path is not None:
        from ..pictures.compare_page import compare_page

        words = ["ikcheck", "compare", robot]
        for t in iks:
            words += ["--ik", t]
        for c in cmds:
            words += ["--ik-cmd", c]
        command = reproduce_line(
            words,
            samples=samples,
            seed=seed,
            **{k: v for k, v in options.items() if k != "strict"},
        )
        page = compare_page(rows, reports, model, command=command, title=f"{model.name}: compare")
        write_text(html_path, page, "--html")
        err.print(f"HTML page written to {html_path}")
