"""Rich tables of a ``verify`` report, for people (the JSON is the report dict itself).

Everything here reads the report dict of ``verify.verify`` (SI) and shows lengths
and joint values in the robot file's units; error columns keep m and rad, the
units of the tolerances.
"""

from __future__ import annotations

import numpy as np
from rich import box
from rich.console import Group
from rich.table import Table
from rich.text import Text

from ..texts import printable

__all__ = ["FAILURES_SHOWN", "case_renderables", "verify_renderables"]

#: Failing cases spelled out in the tables (all of them go to --save-failures / JSON).
FAILURES_SHOWN = 3
#: Notes spelled out in the tables (all of them, up to 100 cases, are in the JSON).
NOTES_SHOWN = 5
#: Failing quadrants listed (the rest are counted in a last line).
QUADRANTS_SHOWN = 16
#: Configurations listed in the diagnosis's table (all of them are in the JSON).
CONFIGS_SHOWN = 8


def _err(x) -> str:
    return "-" if x is None else f"{x:.1e}"


def _fmt(values, scale, digits: int = 6) -> str:
    """A vector as text, divided by ``scale`` (per element or scalar); None shows as nan."""
    arr = np.array([np.nan if v is None else v for v in values], dtype=float) / scale
    return "[" + ", ".join(f"{v:.{digits}f}" for v in arr) + "]"


def _joint_scale(robot) -> np.ndarray:
    return np.where(robot.revolute, robot.angle_scale, robot.length_scale)


def _summary(report: dict, robot) -> Text:
    t = report["totals"]
    verdict = (
        Text("PASSED", style="bold green") if report["passed"] else Text("FAILED", style="bold red")
    )
    tol = report["tolerances"]
    line = Text.assemble(
        f"{report['robot']}: ",
        verdict,
        f"  {t['cases']} cases, {t['solutions']} solutions; seed {report['seed']},"
        f" {report['coverage']['samples_per_quadrant']} samples per quadrant;"
        f" tolerances {tol['translation']:g} m, {tol['rotation']:g} rad",
    )
    skip = ("cases", "solutions", "notes", "nan_rows")
    counters = [f"{k} {v}" for k, v in t.items() if k not in skip and v]
    if counters:
        line.append("\n" + ", ".join(counters), style="red")
    stopped = report.get("stopped_early")
    if stopped:
        line.append("\n" + stopped_text(stopped), style="red")
    success = report.get("success")
    if success is not None:
        line.append("\n" + success_text(report), style="green" if success["passed"] else "red")
        info = [f"{k} {v}" for k, v in report.get("information", {}).items() if v]
        if info:
            line.append("\ninformation (not failures here): " + ", ".join(info), style="dim")
        chosen = report.get("chosen_configurations") or {}
        if chosen:
            shown = ", ".join(f"{name} {count}" for name, count in chosen.items())
            line.append(f"\nconfigurations chosen: {shown}", style="dim")
    if t.get("nan_rows"):
        how = "invalid outputs (--strict)" if report.get("strict") else "dropped, not failures"
        line.append(f"\n{t['nan_rows']} row(s) entirely NaN (empty slots): {how}", style="dim")
    call = call_time_text(report)
    if call:
        line.append("\n" + call, style="dim")
    if t.get("notes"):
        how = "counted as failures (--strict)" if report.get("strict") else "not failures"
        line.append(
            f"\n{t['notes']} note(s): cases that rounding decides, {how} (see Notes)",
            style="yellow",
        )
    return line


def stopped_text(stopped: dict) -> str:
    """The report's ``stopped_early`` in words: why, and how many calls were not made."""
    return (
        f"stopped early: {stopped['reason']}; the {stopped['not_run']} calls not made"
        f" (of {stopped['calls_made'] + stopped['not_run']}) count as timeouts"
    )


def _pct(rate) -> str:
    return "-" if rate is None else f"{rate:.1f}%"


def success_text(report: dict) -> str:
    """``solutions one: 98.5% of 200 poses solved (min 100%)`` and the start, or ""."""
    s = report.get("success")
    if s is None:
        return ""
    start = report.get("start") or {}
    near = (
        f", start near the original by {start['radius']:g}" if start.get("mode") == "near" else ""
    )
    return (
        f"solutions one: {_pct(s['success_rate'])} of {s['required']} poses solved"
        f" (min {s['min_success']:g}%){near}"
    )


def call_time_text(report: dict) -> str:
    """``per call: median 52 µs, p95 60 µs, max 130 µs (1200 calls, worker)`` or ""."""
    c = report.get("call_time_us")
    if not c or c.get("median") is None:
        return ""
    return (
        f"per call: median {c['median']:.0f} µs, p95 {c['p95']:.0f} µs, max {c['max']:.0f} µs"
        f" ({c['calls']} calls, measured by the {c.get('measured_by', 'worker')})"
    )


def _notes_table(report: dict, shown: int) -> Table | None:
    """The first ``shown`` notes: case, kind, what the IK did, and a hint."""
    notes = report.get("notes") or []
    if not notes:
        return None
    more = report["totals"].get("notes", len(notes)) - len({n["case"] for n in notes[:shown]})
    table = Table(
        title="Notes (rounding decides these cases: right either way)",
        caption=f"... and {more} more noted case(s) in the JSON" if more > 0 else None,
        box=box.SIMPLE_HEAD,
    )
    table.add_column("case", justify="right")
    table.add_column("kind")
    table.add_column("what happened", ratio=2)
    table.add_column("hint", ratio=3)
    for n in notes[:shown]:
        table.add_row(str(n["case"]), n["kind"], n["what"], n["hint"])
    return table


def _diagnosis(report: dict, shown: int = CONFIGS_SHOWN) -> Group | None:
    """The diagnosis: its headline paragraph and the failures by configuration name."""
    d = report.get("diagnosis") or {}
    if not d.get("headline"):
        return None
    # the headline may quote the tested code's exception: no markup, no terminal controls
    parts: list = [Text("Diagnosis: ", style="bold").append(printable(d["headline"]))]
    configs = d.get("configurations") or []
    if configs:
        table = Table(title="Failures by configuration", box=box.SIMPLE_HEAD)
        table.add_column("configuration")
        for col in ("required", "missing", "nearest to a wrong row"):
            table.add_column(col, justify="right")
        for c in configs[:shown]:
            counts = (str(c[k]) for k in ("required", "missing", "wrong"))
            table.add_row(c["config"] or "-", *counts)
        if len(configs) > shown:
            table.add_row(f"... {len(configs) - shown} more", "", "", "")
        parts.append(table)
    return Group(*parts)


def _checks_table(report: dict) -> Table:
    table = Table(
        title="Checks (pose errors: translation m, rotation rad)",
        box=box.SIMPLE_HEAD,
        collapse_padding=True,
        show_edge=False,
    )
    table.add_column("check", no_wrap=True)
    for col in ("cases", "failures", "max m", "med. m", "max rad", "med. rad"):
        table.add_column(col, justify="right", no_wrap=True)
    for row in report["checks"]:
        fails = str(row["failures"])
        table.add_row(
            row["check"],
            str(row["cases"]),
            f"[red]{fails}[/]" if row["failures"] else fails,
            _err(row["max_translation_error"]),
            _err(row["median_translation_error"]),
            _err(row["max_rotation_error"]),
            _err(row["median_rotation_error"]),
        )
    return table


def _kinds_table(report: dict) -> Table:
    one = report.get("success") is not None
    table = Table(title="Cases by kind")
    table.add_column("kind")
    table.add_column("cases", justify="right")
    table.add_column("failures", justify="right")
    if one:
        table.add_column("solved", justify="right")
    for row in report["kinds"]:
        cases = str(row["cases"]) if row["cases"] else "none for this robot"
        fails = str(row["failures"])
        cells = [row["kind"], cases, f"[red]{fails}[/]" if row["failures"] else fails]
        if one:
            cells.append(_pct(row.get("success_rate")))
        table.add_row(*cells)
    return table


def _coverage(report: dict) -> Text:
    cov = report["coverage"]
    text = f"Coverage: {cov['covered']}/{cov['quadrants']} sign quadrants"
    if cov["excluded"]:
        shown = ", ".join(cov["excluded"][:8]) + (", ..." if len(cov["excluded"]) > 8 else "")
        text += f" ({len(cov['excluded'])} excluded by the joint limits: {shown})"
    failing = sum(q["failures"] > 0 for q in report["quadrants"])
    text += f"; {failing} with failures"
    return Text(text)


def _quadrants_table(report: dict) -> Table | None:
    bad = [q for q in report["quadrants"] if q["failures"]]
    if not bad:
        return None
    one = report.get("success") is not None
    table = Table(title="Failing quadrants (signs of q1..qn, + for >= 0)")
    table.add_column("signs", style="bold")
    table.add_column("cases", justify="right")
    table.add_column("failures", justify="right")
    if one:
        table.add_column("solved", justify="right")
    for q in bad[:QUADRANTS_SHOWN]:
        cells = [q["signs"], str(q["cases"]), str(q["failures"])]
        table.add_row(*cells, *([_pct(q.get("success_rate"))] if one else []))
    if len(bad) > QUADRANTS_SHOWN:
        table.add_row(f"... {len(bad) - QUADRANTS_SHOWN} more", "", "")
    return table


def _failure_table(f: dict, robot) -> Table:
    ls, js = robot.length_scale, _joint_scale(robot)
    where = f["kind"] if f["kind"] != "quadrant" else ""
    if f["signs"]:
        where = f"{where}, quadrant {f['signs']}" if where else f"quadrant {f['signs']}"
    units = f"joints in {robot.angle_unit}" + (
        f"/{robot.length_unit}" if not robot.revolute.all() else ""
    )
    title = (
        f"Failing case {f['case']}: {where} ({units}, pose in {robot.length_unit};"
        f" --case {f['case']} reruns it)"
    )
    table = Table(title=title, show_header=False, title_justify="left")
    table.add_column("what", style="bold", no_wrap=True)
    table.add_column("value", overflow="fold")
    pose = np.array([[np.nan if v is None else v for v in row] for row in f["pose"]], dtype=float)
    pose[:3, 3] /= ls
    for i, row in enumerate(pose):
        table.add_row("pose" if i == 0 else "", _fmt(row, 1.0))
    if f["q"] is not None:
        table.add_row("expected q", _fmt(f["q"], js))
    if f.get("start") is not None:
        table.add_row("start q0", _fmt(f["start"], js))
    # the tested code's own messages (an exception's text): no markup, no terminal controls
    table.add_row("problems", Text("\n".join(printable(p) for p in f["problems"])))
    if f["status"] == "ok":
        table.add_row(
            "returned", f"{f['returned']} solution(s)" if f["returned"] else "no solution"
        )
        for q, et, er, wrong in zip(
            f["solutions"], f["translation_errors"], f["rotation_errors"], f["wrong"]
        ):
            mark = "[red]wrong[/]" if wrong else "ok"
            table.add_row("", f"{_fmt(q, js)}  error {_err(et)} m, {_err(er)} rad  {mark}")
        if f["returned"] > len(f["solutions"]):
            table.add_row("", f"... {f['returned'] - len(f['solutions'])} more")
    for m in f["missing"]:
        table.add_row("missing", f"{m['config']}: {_fmt(m['q'], js)}")
    return table


def _output_lines(report: dict) -> Text | None:
    out = report["tested_output"]
    parts = []
    for stream in ("stdout", "stderr"):
        s = out[stream]
        if s["bytes"]:
            head = s["head"].strip().splitlines()
            first = head[0][:100] if head else ""
            parts.append(f"tested code {stream}: {s['bytes']} bytes (first line: {first!r})")
    if out["restarts"]:
        parts.append(f"tested code restarted {out['restarts']} time(s)")
    return Text("\n".join(parts), style="dim") if parts else None


def _timing_line(report: dict) -> Text | None:
    t = report.get("timing")
    if not t or "total_seconds" not in t:
        return None
    return Text(
        f"time: {t['total_seconds']:.2f} s total,"
        f" {t['tested_code_seconds']:.2f} s in the tested code,"
        f" {t['ikcheck_seconds']:.2f} s ikcheck (sampling {t['sampling_seconds']:.2f},"
        f" reference {t['reference_seconds']:.2f}, checks {t['checks_seconds']:.2f}"
        + (
            f", {t['checks_during_calls_seconds']:.2f} of them during the calls)"
            if "checks_during_calls_seconds" in t
            else ")"
        ),
        style="dim",
    )


def verify_renderables(report: dict, robot, failures_shown: int = FAILURES_SHOWN) -> Group:
    """Everything ``ikcheck verify`` prints, as one rich renderable.

    Parameters
    ----------
    report : dict
        The report of ``verify.verify``.
    robot : Robot
        For the units of the spelled-out cases (the robot file's).
    failures_shown : int
        Failing cases spelled out.
    """
    parts: list = [_summary(report, robot)]
    diagnosis = _diagnosis(report)
    if diagnosis is not None:
        parts.append(diagnosis)
    parts += [
        _checks_table(report),
        _kinds_table(report),
        _coverage(report),
    ]
    quadrants = _quadrants_table(report)
    if quadrants is not None:
        parts.append(quadrants)
    for f in report["failures"][:failures_shown]:
        parts.append(_failure_table(f, robot))
    if report["failing_cases"] > failures_shown:
        parts.append(
            Text(
                f"... {report['failing_cases'] - failures_shown} more failing cases"
                " (--json for the first ones, --save-failures for all their poses,"
                " --case N reruns case N)"
            )
        )
    for extra in (_notes_table(report, NOTES_SHOWN), _output_lines(report), _timing_line(report)):
        if extra is not None:
            parts.append(extra)
    return Group(*parts)


def _row_error(row: dict) -> str:
    return f"error {_err(row['translation_error'])} m, {_err(row['rotation_error'])} rad"


def case_renderables(report: dict, robot) -> Group:
    """What ``ikcheck verify ... --case N`` prints: the verdict of that case, its pose and
    original, then the reference configurations and the returned rows side by side (each
    row by its nearest configuration and how its joints differ from it)."""
    v = report["case"]
    js = _joint_scale(robot)
    verdict = Text.from_markup("[bold red]FAILED[/]" if v["failed"] else "[bold green]PASSED[/]")
    where = ", ".join(x for x in (v["kind"], v["signs"] and f"quadrant {v['signs']}") if x)
    head = Text.assemble(f"case {v['case']} ({where}): ", verdict, f"  status {v['status']}")
    pose = np.array([[np.nan if x is None else x for x in r] for r in v["pose"]], dtype=float)
    pose[:3, 3] /= robot.length_scale
    info = Table(show_header=False, box=box.SIMPLE, title_justify="left")
    info.add_column("what", style="bold")
    info.add_column("value")
    for i, row in enumerate(pose):
        info.add_row(f"pose [{robot.length_unit}]" if i == 0 else "", _fmt(row, 1.0))
    if v["q"] is not None:
        info.add_row(f"original [{robot.angle_unit}]", _fmt(v["q"], js))
    side = Table(
        title=f"Reference configurations (ref) and the IK's rows (IK), {robot.angle_unit}",
        box=box.SIMPLE_HEAD,
        show_header=False,
    )
    side.add_column("configuration", max_width=20)
    side.add_column("joints", no_wrap=True)
    used = set()
    for r in v["reference"]:
        k = r["returned"]
        name = r["config"] + ("" if r["within_limits"] else " (out of limits)")
        side.add_row(name, "ref " + _fmt(r["q"], js, 3))
        if k >= 0:
            used.add(k)
            side.add_row("", "IK  " + _fmt(v["returned"][k]["q"], js, 3))
            side.add_row("", "    " + _row_error(v["returned"][k]), end_section=True)
        else:
            got = "[red]missing[/]" if r["missing"] else "-"
            side.add_row("", "IK  " + got, end_section=True)
    for k, row in enumerate(v["returned"]):
        if k in used:
            continue
        differs = ", ".join(f"q{j + 1} {w}" for j, w in enumerate(row["pattern"]) if w != "same")
        mark = "[red]wrong[/]: " if row["wrong"] else ""
        label = f"{mark}near {row['nearest']}" if row["nearest"] else mark + "no reference"
        side.add_row(label, "IK  " + _fmt(row["q"], js, 3))
        side.add_row(differs, "    " + _row_error(row), end_section=True)
    parts: list = [head, info, side]
    for f in report["failures"]:
        parts.append(Text("problems: " + "; ".join(map(printable, f["problems"])), style="red"))
    return Group(*parts)
