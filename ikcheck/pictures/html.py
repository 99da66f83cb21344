"""Self-contained HTML pages of a ``verify`` report (standard library only).

``verify_page(report, robot, command=...)`` turns the report dict of
``ikcheck.verification.run.verify`` (docs/json.md; a grade object works too) into one
HTML file that opens offline: inline CSS, inline SVG drawn by `svg` (no script, no
external resource). Every text from the report is escaped (``html.escape``): the
tested code's messages and output are untrusted. The page is a pure function of its
arguments: the same report gives the same bytes (wall times only with ``timing``).
"""

from __future__ import annotations

import math

import numpy as np

from ..verification.checks import COUNTERS
from . import svg
from .sticks import stick, view_of
from .svg import esc

__all__ = ["COUNTER_WORDS", "document", "verify_body", "verify_page"]

#: Failing cases drawn (each has about a dozen drawings; all listed cases get tables).
MAX_DRAWN_CASES = 20
#: Drawings per failing case beyond the expected one (the report lists up to 16 solutions).
MAX_DRAWN_SOLUTIONS = 8
#: Characters shown of a message or of the tested code's output head.
MAX_TEXT_CHARS = 2000
#: Configurations listed in the diagnosis table (the JSON has all of them).
CONFIGS_SHOWN = 16

#: Labels of the totals, in the report's order.
COUNTER_WORDS = {
    "cases": "cases",
    "solutions": "solutions",
    "wrong_solutions": "wrong solutions",
    "missing_configurations": "missing configurations",
    "original_missing": "original not found",
    "duplicates": "duplicates",
    "unreachable_with_solutions": "unreachable with solutions",
    "crashes": "crashes",
    "timeouts": "timeouts",
    "invalid_outputs": "invalid outputs",
    "notes": "notes",
    "nan_rows": "NaN rows (empty slots)",
}

CSS = """
body{font-family:"DejaVu Sans",Verdana,sans-serif;font-size:14px;color:#222;margin:0;
background:#fff}
main{max-width:1180px;margin:0 auto;padding:16px 24px 48px}
h1{font-size:22px;margin:8px 0}h2{font-size:18px;margin:28px 0 8px;border-bottom:1px solid #ddd;
padding-bottom:4px}h3{font-size:15px;margin:0 0 6px}
a{color:#1f5fbf}nav{font-size:13px;margin:4px 0 12px}nav a{margin-right:12px}
.verdict{display:inline-block;font-weight:bold;font-size:20px;padding:4px 14px;border-radius:4px;
color:#fff;margin:4px 12px 4px 0}.verdict.passed{background:#2e7d32}
.verdict.failed{background:#c62828}.verdict.error{background:#6d4c41}
.summary{display:inline-block;color:#444}
dl.counters{display:flex;flex-wrap:wrap;gap:8px;margin:12px 0}
dl.counters div{border:1px solid #ddd;border-radius:4px;padding:6px 10px;min-width:92px}
dl.counters dt{font-size:11px;color:#666}dl.counters dd{margin:0;font-size:20px;font-weight:bold}
dl.counters div.bad{border-color:#e5a0a0;background:#fdf0f0}dl.counters div.bad dd{color:#c62828}
table{border-collapse:collapse;margin:6px 0}th,td{padding:3px 8px;border-bottom:1px solid #eee;
text-align:right;white-space:nowrap}th{background:#f4f4f4;font-size:12px}
td.l,th.l{text-align:left}td.bad{color:#c62828;font-weight:bold}td.ok{color:#2e7d32}
th[data-dir=up]::after{content:" \\25B2"}th[data-dir=down]::after{content:" \\25BC"}
table.sortable th{cursor:pointer}td.wrap{white-space:normal}
.mono,pre,code{font-family:"DejaVu Sans Mono",Menlo,monospace;font-size:12px}
pre{background:#f6f6f6;border:1px solid #e2e2e2;padding:8px;overflow-x:auto;white-space:pre-wrap;
word-break:break-all}
figure{margin:8px 0}figcaption{font-size:12px;color:#555;max-width:760px}
.charts figure{max-width:560px}
.charts{display:flex;flex-wrap:wrap;gap:16px 40px;align-items:flex-start}
section.case{border:1px solid #ddd;border-radius:4px;padding:10px 12px;margin:12px 0}
ul.problems{margin:4px 0 8px;padding-left:20px;color:#a02020}
.drawings{display:flex;flex-wrap:wrap;gap:10px;margin-top:8px}
.note{color:#555;font-size:13px}.nw{white-space:nowrap}
"""


def _short(text: str, limit: int = MAX_TEXT_CHARS) -> str:
    return text if len(text) <= limit else text[:limit] + f" ... ({len(text) - limit} more chars)"


def document(title: str, body: str, *, script: str = "") -> str:
    """A whole HTML5 page: ``title`` plain text, ``body`` HTML, ``script`` inline JS."""
    tail = f"<script>{script}</script>\n" if script else ""
    return (
        "<!DOCTYPE html>\n"
        '<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        f"<title>{esc(title)}</title>\n<style>{CSS}{svg.DRAWING_CSS}</style>\n</head>\n"
        f"<body>\n<main>\n{body}\n</main>\n{tail}</body>\n</html>\n"
    )


def _err(x) -> str:
    return "-" if x is None else f"{x:.1e}"


def _fmt(x, digits: int = 6) -> str:
    if x is None or not math.isfinite(x):
        return "nan"
    return f"{round(float(x), digits) + 0.0:.{digits}f}"


def _joint_units(robot) -> list[str]:
    return [robot.angle_unit if j.revolute else robot.length_unit for j in robot.joints]


def _in_file_units(robot, q) -> list:
    """Joint values SI (None for non-finite) -> file units, None kept."""
    scale = np.where(robot.revolute, robot.angle_scale, robot.length_scale)
    return [None if v is None else float(v) / s for v, s in zip(q, scale)]


def _finite_q(q) -> np.ndarray | None:
    if q is None or any(v is None for v in q):
        return None
    arr = np.array(q, dtype=float)
    return arr if np.isfinite(arr).all() else None


# ---------------------------------------------------------------- sections


def verdict_html(obj: dict) -> str:
    """The verdict badge: PASSED, FAILED, or ERROR for an object with a non-empty
    ``error`` (a grade row or a compare row without a report; compare's other rows carry
    ``error: ""``)."""
    if obj.get("error"):
        word, cls = "ERROR", "error"
    else:
        word, cls = ("PASSED", "passed") if obj["passed"] else ("FAILED", "failed")
    return f'<p id="verdict" class="verdict {cls}" data-passed="{int(obj["passed"])}">{word}</p>'


def counters_html(totals: dict) -> str:
    """Every total as a tile ``data-counter=KEY``; failure counters above 0 are marked."""
    tiles = []
    for key, value in totals.items():
        bad = key in COUNTERS and value
        tiles.append(
            f'<div class="{"bad" if bad else "ok"}" data-counter="{esc(key)}">'
            f"<dt>{esc(COUNTER_WORDS.get(key, key.replace('_', ' ')))}</dt>"
            f"<dd>{esc(value)}</dd></div>"
        )
    return '<dl id="counters" class="counters">' + "".join(tiles) + "</dl>"


def _count_cell(count: int) -> str:
    """A table cell with a failure count, red when above 0."""
    return f'<td class="bad">{count}</td>' if count else f"<td>{count}</td>"


def _summary(report: dict) -> str:
    tol = report["tolerances"]
    cov = report.get("coverage", {})
    bits = [f"seed {report['seed']}"]
    if "samples_per_quadrant" in cov:
        bits.append(f"{cov['samples_per_quadrant']} samples per quadrant")
    bits.append(f"tolerances {tol['translation']:g} m, {tol['rotation']:g} rad")
    if "ikcheck_version" in report:
        bits.append(f"ikcheck {report['ikcheck_version']}")
    return f'<p class="summary">{esc("; ".join(bits))}</p>'


def _checks_table(report: dict) -> str:
    head = "".join(
        f"<th>{h}</th>" for h in ("cases", "failures", "max m", "med. m", "max rad", "med. rad")
    )
    rows = []
    for row in report["checks"]:
        fails = row["failures"]
        rows.append(
            f'<tr data-check="{esc(row["check"])}"><td class="l">{esc(row["check"])}</td>'
            f"<td>{row['cases']}</td>{_count_cell(fails)}"
            + "".join(
                f"<td>{_err(row[k])}</td>"
                for k in (
                    "max_translation_error",
                    "median_translation_error",
                    "max_rotation_error",
                    "median_rotation_error",
                )
            )
            + "</tr>"
        )
    return (
        '<div><h2 id="checks">Checks</h2><table id="checks-table"><thead><tr>'
        '<th class="l">check</th>'
        f"{head}</tr></thead><tbody>{''.join(rows)}</tbody></table>"
        '<p class="note">Pose errors of the solutions: translation in m, rotation in rad.</p></div>'
    )


def _kinds_table(report: dict) -> str:
    rows = "".join(
        f'<tr><td class="l">{esc(k["kind"])}</td><td>{k["cases"] or "none for this robot"}</td>'
        f"{_count_cell(k['failures'])}</tr>"
        for k in report.get("kinds", [])
    )
    return (
        '<div><h2 id="kinds">Cases by kind</h2><table><thead><tr><th class="l">kind</th>'
        "<th>cases</th>"
        f"<th>failures</th></tr></thead><tbody>{rows}</tbody></table></div>"
    )


def _quadrant_section(report: dict, robot) -> str:
    cov = report.get("coverage", {})
    quads = report["quadrants"]
    failing = [q for q in quads if q["failures"]]
    excluded = cov.get("excluded", [])
    caption = (
        f"Each cell is one sign quadrant (+ for q &ge; 0); colour = failure rate, green = no"
        f" failure; the label is failing cases / cases (hover for details)."
        f" {len(quads)} of {2**robot.n} quadrants allowed by the joint limits,"
        f" {cov.get('covered', len(quads))} covered, {len(failing)} with failures"
    )
    if excluded:
        caption += f", {len(excluded)} excluded"
    caption += "."
    if failing:
        worst = sorted(failing, key=lambda q: (-q["failures"] / q["cases"], q["signs"]))[:8]
        caption += " Worst: " + ", ".join(
            f"{esc(q['signs'])} {q['failures']}/{q['cases']}" for q in worst
        )
        caption += "."
    return (
        '<h2 id="quadrants">Quadrant map</h2><figure>'
        + svg.quadrant_map(quads, excluded, robot.n)
        + f"<figcaption>{caption}</figcaption></figure>"
    )


def _error_chart(hist: dict, name: str, unit: str, tol: float) -> str:
    edges = hist["log10_edges"]
    counts = hist[name]
    step = edges[1] - edges[0]
    total = sum(counts)
    # Bar 0 holds errors below edges[0] (exact zeros too), the last bar those >= edges[-1].
    tips = [f"below 1e{edges[0]:g} {unit}: {counts[0]} of {total}"]
    for k in range(1, len(edges)):
        tips.append(f"1e{edges[k - 1]:g} to 1e{edges[k]:g} {unit}: {counts[k]} of {total}")
    tips.append(f"1e{edges[-1]:g} {unit} or more: {counts[-1]} of {total}")
    log_tol = math.log10(tol)
    colours = [
        "#8aa6c8" if k == 0 or edges[k - 1] < log_tol else "#c0392b" for k in range(len(counts))
    ]
    ticks = [(0.5, f"< 1e{edges[0]:g}")]
    ticks += [
        (1 + (e - edges[0]) / step, f"1e{e:g}") for e in edges if e % 2 == 0 and e != edges[0]
    ]
    pos = 1 + (min(max(log_tol, edges[0]), edges[-1]) - edges[0]) / step
    bad = hist.get(f"{name}_not_finite", 0)
    chart = svg.bar_chart(
        counts,
        label=f"{name} errors of the solutions ({unit}), log scale",
        ticks=ticks,
        colours=colours,
        tips=tips,
        log_y=True,
        marker=(pos, f"tolerance {tol:g} {unit}"),
        x_title=f"{name} error ({unit}, log scale); bar height log(1 + count)",
        width=540,
    )
    note = f"; {bad} not finite" if bad else ""
    return (
        f'<figure class="errors" data-error="{name}">{chart}<figcaption>{esc(name.title())}'
        f" error of each returned solution of a reachable pose: {total} solutions{note}."
        " Red bars are beyond the tolerance.</figcaption></figure>"
    )


def _errors_section(report: dict) -> str:
    hist = report.get("error_histogram")
    if not hist:
        return '<h2 id="errors">Error distributions</h2><p class="note">not in this report</p>'
    tol = report["tolerances"]
    return (
        '<h2 id="errors">Error distributions</h2><div class="charts">'
        + _error_chart(hist, "translation", "m", tol["translation"])
        + _error_chart(hist, "rotation", "rad", tol["rotation"])
        + "</div>"
    )


def _vector_cells(robot, q) -> str:
    return "".join(f"<td>{_fmt(v)}</td>" for v in _in_file_units(robot, q))


def _joint_rows(f: dict, robot) -> str:
    """Rows: the sampled (expected) joint vector, the missing configurations, the returned."""
    rows = []
    if f["q"] is not None:
        rows.append(
            '<tr class="expected"><td class="l">expected (sampled)</td>'
            + _vector_cells(robot, f["q"])
            + "<td></td><td></td><td></td></tr>"
        )
    for m in f["missing"]:
        rows.append(
            f'<tr class="missing"><td class="l">missing: {esc(m["config"])}</td>'
            f"{_vector_cells(robot, m['q'])}<td></td><td></td><td></td></tr>"
        )
    for k, (q, et, er, wrong) in enumerate(
        zip(f["solutions"], f["translation_errors"], f["rotation_errors"], f["wrong"])
    ):
        mark = '<td class="bad">wrong</td>' if wrong else "<td>ok</td>"
        rows.append(
            f'<tr class="returned"><td class="l">returned {k + 1}</td>{_vector_cells(robot, q)}'
            f"<td>{_err(et)}</td><td>{_err(er)}</td>{mark}</tr>"
        )
    units = _joint_units(robot)
    head = "".join(f"<th>q{j + 1} [{esc(u)}]</th>" for j, u in enumerate(units))
    return (
        f'<table class="joints"><thead><tr><th class="l"></th>{head}<th>err m</th><th>err rad</th>'
        f"<th></th></tr></thead><tbody>{''.join(rows)}</tbody></table>"
    )


def _pose_table(f: dict, robot) -> str:
    rows = []
    for i, row in enumerate(f["pose"]):
        vals = [None if v is None else float(v) for v in row]
        if i < 3 and vals[3] is not None:
            vals[3] /= robot.length_scale
        rows.append("<tr>" + "".join(f"<td>{_fmt(v)}</td>" for v in vals) + "</tr>")
    return (
        f'<table class="pose mono"><caption class="note">pose (translation in'
        f" {esc(robot.length_unit)})</caption><tbody>{''.join(rows)}</tbody></table>"
    )


def _drawings(f: dict, robot) -> str:
    """The expected configuration, the missing ones and the returned ones, one scale."""
    items = []  # (joint values or None, title, role)
    if f["q"] is not None:
        items.append((_finite_q(f["q"]), "expected", "expected"))
    for m in f["missing"][:MAX_DRAWN_SOLUTIONS]:
        items.append((_finite_q(m["q"]), f"missing: {m['config']}", "missing"))
    for k, (qr, wrong) in enumerate(zip(f["solutions"][:MAX_DRAWN_SOLUTIONS], f["wrong"])):
        title = f"returned {k + 1}" + (" (wrong)" if wrong else "")
        items.append((_finite_q(qr), title, "wrong" if wrong else "returned"))
    if not items:
        return ""
    sticks = [None if q is None else stick(robot, q) for q, _, _ in items]
    view = view_of(robot, [s for s in sticks if s is not None])
    pose = np.array([[np.nan if v is None else v for v in row] for row in f["pose"]], float)
    target = pose[:3, 3] if np.isfinite(pose[:3, 3]).all() else None
    panels = [svg.stick_views(s, view, t, r, target) for s, (_, t, r) in zip(sticks, items)]
    more = len(f["solutions"]) - MAX_DRAWN_SOLUTIONS
    extra = f'<p class="note">{more} more returned solution(s) not drawn.</p>' if more > 0 else ""
    return f'<div class="drawings">{"".join(panels)}</div>{extra}'


def _failure(f: dict, robot, drawn: bool) -> str:
    where = ", ".join(
        w
        for w in (
            f["kind"] if f["kind"] != "quadrant" else "",
            f["signs"] and f"quadrant {f['signs']}",
        )
        if w
    )
    if f.get("family"):
        where += f", {f['family']} family"
    problems = "".join(f"<li>{esc(_short(p))}</li>" for p in f["problems"])
    returned = (
        f"{f['returned']} solution(s) returned"
        + (f", first {len(f['solutions'])} listed" if f["returned"] > len(f["solutions"]) else "")
        if f["status"] == "ok"
        else f"call {f['status']}"
    )
    return (
        f'<section class="case" id="case-{int(f["case"])}" data-case="{int(f["case"])}">'
        f"<h3>case {int(f['case'])}: {esc(where)}"
        f' <span class="note">(--case {int(f["case"])} reruns it)</span></h3>'
        f'<ul class="problems">{problems}</ul><p class="note">{esc(returned)}</p>'
        + _pose_table(f, robot)
        + _joint_rows(f, robot)
        + (_drawings(f, robot) if drawn else "")
        + "</section>"
    )


def _failures_section(report: dict, robot) -> str:
    fails = report["failures"]
    total = report["failing_cases"]
    if not total:
        return '<h2 id="failures">Failing cases</h2><p class="note">none</p>'
    shown = f"all {total}" if len(fails) == total else f"the first {len(fails)} of {total}"
    legend = (
        "Drawings: front (x, z) and top (x, y) views, world frame at the origin (pale), joint"
        " axes in black, TCP frame x red, y green, z blue, the pose's position circled in red;"
        ' <span style="color:#1f5fbf">expected</span>,'
        ' <span style="color:#d97a00">missing</span>,'
        ' <span style="color:#555">returned</span>,'
        ' <span style="color:#c0392b">returned and wrong</span>.'
        f" Drawn: the first {min(len(fails), MAX_DRAWN_CASES)} cases."
        " Joint values in the robot file's units."
    )
    return (
        f'<h2 id="failures">Failing cases</h2><p class="note">{shown} failing cases'
        f' (--save-failures writes every failing pose).</p><p class="note">{legend}</p>'
        + "".join(_failure(f, robot, k < MAX_DRAWN_CASES) for k, f in enumerate(fails))
    )


def _notes_section(report: dict) -> str:
    notes = report.get("notes")
    if not notes:
        return ""
    shown = {int(f["case"]) for f in report["failures"]}
    rows = []
    for n in notes:
        case = n.get("case")
        cell = esc(case)
        if isinstance(case, int) and case in shown:
            cell = f'<a href="#case-{case}">{case}</a>'
        kind = ", ".join(x for x in (n.get("kind", ""), n.get("signs", "")) if x)
        what = str(n.get("what", ""))
        if n.get("configs"):
            what += " (" + ", ".join(map(str, n["configs"])) + ")"
        if "returned" in n:
            what += f"; {n['returned']} solution(s) returned"
        rows.append(
            f'<tr class="note-row"><td>{cell}</td><td class="l">{esc(kind)}</td>'
            f'<td class="l wrap">{esc(_short(what))}</td>'
            f'<td class="l wrap">{esc(_short(str(n.get("hint", ""))))}</td></tr>'
        )
    return (
        f'<h2 id="notes">Notes</h2><p class="note">{len(notes)} case(s) that floating point'
        " cannot decide: run, reported, not counted as failures.</p>"
        '<table id="notes-table"><thead><tr><th>case</th><th class="l">kind</th>'
        f'<th class="l">what</th><th class="l">hint</th></tr></thead><tbody>{"".join(rows)}'
        "</tbody></table>"
    )


def _diagnosis_section(report: dict) -> str:
    """The diagnosis (``report["diagnosis"]``): the headline paragraph and the failures by
    configuration name; "" for a run without a failure."""
    d = report.get("diagnosis") or {}
    if not d.get("headline"):
        return ""
    rows = "".join(
        f'<tr><td class="l">{esc(c["config"])}</td><td>{c["required"]}</td>'
        f'{_count_cell(c["missing"])}{_count_cell(c["wrong"])}</tr>'
        for c in d.get("configurations", [])[:CONFIGS_SHOWN]
    )
    table = (
        '<table id="diagnosis-configs"><thead><tr><th class="l">configuration</th>'
        "<th>required</th><th>missing</th><th>nearest to a wrong row</th></tr></thead>"
        f"<tbody>{rows}</tbody></table>"
        if rows
        else ""
    )
    joints = "".join(
        f'<li>{esc(j["joint"])}: differs in {j["percent"]:g} % of the wrong rows, most often'
        f' by {esc(j["by"])} ({j["by_percent"]:g} %)</li>'
        for j in d.get("wrong_rows", {}).get("joints", [])
    )
    return (
        f'<h2 id="diagnosis">Diagnosis</h2><p id="diagnosis-headline">{esc(d["headline"])}</p>'
        + (f'<ul class="note">{joints}</ul>' if joints else "")
        + table
    )


def _output_section(report: dict) -> str:
    out = report.get("tested_output")
    if not out:
        return ""
    parts = []
    for stream in ("stdout", "stderr"):
        head = out[stream].get("head", "")
        if head:
            parts.append(f"<h3>tested code {stream} (start)</h3><pre>{esc(_short(head))}</pre>")
    if out.get("restarts"):
        parts.append(f'<p class="note">tested code restarted {out["restarts"]} time(s)</p>')
    return '<h2 id="output">Output of the tested code</h2>' + "".join(parts) if parts else ""


def _timing_value(v) -> str:
    """Seconds to 3 decimals; a flag or a word (``cases_cached``, ``case_cache``) as it is."""
    if isinstance(v, float):
        return f"{v:.3f}"
    return esc(str(v).lower() if isinstance(v, bool) else str(v))


def _timing_section(report: dict) -> str:
    t = report.get("timing")
    if not t:
        return ""
    rows = "".join(
        f'<tr><td class="l">{esc(k)}</td><td>{_timing_value(v)}</td></tr>' for k, v in t.items()
    )
    return (
        '<h2 id="timing">Timing</h2><p class="note">Wall times of this run (differ between'
        f" runs).</p><table><tbody>{rows}</tbody></table>"
    )


def command_html(command: str) -> str:
    return (
        f'<h2 id="command">Reproduce</h2><pre id="command-line"><code>{esc(command)}</code></pre>'
    )


def verify_body(report: dict, robot, *, command: str, timing: bool = False) -> str:
    """Every section of a verify report page below its heading (HTML)."""
    nav = "".join(
        f'<a href="#{a}">{t}</a>'
        for a, t in (
            *((("diagnosis", "diagnosis"),) if (report.get("diagnosis") or {}).get("headline")
              else ()),
            ("checks", "checks"),
            ("quadrants", "quadrant map"),
            ("errors", "errors"),
            ("failures", "failing cases"),
            *((("notes", "notes"),) if report.get("notes") else ()),
            ("command", "reproduce"),
        )
    )
    parts = [
        f"<nav>{nav}</nav>",
        counters_html(report["totals"]),
        _diagnosis_section(report),
        '<div class="charts">' + _checks_table(report) + _kinds_table(report) + "</div>",
        _quadrant_section(report, robot),
        _errors_section(report),
        _failures_section(report, robot),
        _notes_section(report),
        _output_section(report),
        _timing_section(report) if timing else "",
        command_html(command),
    ]
    return "\n".join(p for p in parts if p)


def verify_page(report: dict, robot, *, command: str, timing: bool = False) -> str:
    """The HTML page of one ``verify`` report.

    Parameters
    ----------
    report : dict
        What ``verify`` returns (its JSON); ``timing`` in it is shown only with ``timing``.
    robot : Robot
        The verified robot: units of the tables, the chain of the drawings.
    command : str
        The command line that reproduces the run (shown as text).
    """
    title = f"ikcheck verify: {report['robot']}"
    head = f"<h1>{esc(title)}</h1>{verdict_html(report)}{_summary(report)}"
    return document(title, head + "\n" + verify_body(report, robot, command=command, timing=timing))
