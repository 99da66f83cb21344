"""The HTML pages of ``grade``: a class page and one verify page per submission.

Submission names come from a folder of untrusted files: every name is escaped in the
pages and turned into a safe, unique file name (`page_names`) before it touches the
file system. The pages are pure functions of the grade objects (no times, no dates).
"""

from __future__ import annotations

import hashlib
import re
from pathlib import Path
from urllib.parse import quote

from ..grading.score import score_help
from ..verification.checks import COUNTERS
from . import svg
from .html import COUNTER_WORDS, command_html, document, verdict_html, verify_body
from .svg import esc

__all__ = ["INDEX", "grade_pages", "page_names", "write_pages"]

INDEX = "index.html"
#: Characters of a submission name kept in its page's file name.
MAX_NAME_CHARS = 60
#: Short column heads of the counters (the full word is the tooltip).
SHORT_HEADS = {
    "wrong_solutions": "wrong",
    "missing_configurations": "missing",
    "original_missing": "orig. missing",
    "duplicates": "dupl.",
    "unreachable_with_solutions": "unreach.",
    "crashes": "crash",
    "timeouts": "timeout",
    "invalid_outputs": "invalid",
}

#: Click a column head to sort by it (again: the other way). Cells carry ``data-sort``.
SORT_JS = """
document.querySelectorAll("table.sortable th").forEach(function (th, col) {
  th.addEventListener("click", function () {
    var body = th.closest("table").tBodies[0], num = th.dataset.type === "num";
    var dir = th.dataset.dir === "up" ? -1 : 1;
    th.parentNode.querySelectorAll("th").forEach(function (h) { delete h.dataset.dir; });
    th.dataset.dir = dir === 1 ? "up" : "down";
    Array.from(body.rows).sort(function (a, b) {
      var x = a.cells[col].dataset.sort, y = b.cells[col].dataset.sort;
      return dir * (num ? parseFloat(x) - parseFloat(y) : x.localeCompare(y));
    }).forEach(function (row) { body.appendChild(row); });
  });
});
"""

_UNSAFE = re.compile(r"[^A-Za-z0-9_-]+")


def page_names(names: list[str]) -> dict[str, str]:
    """A file name for each submission's page: ``sub-<safe>.html``, safe characters only.

    ``<safe>`` keeps letters, digits, ``_`` and ``-`` of the name (at most
    `MAX_NAME_CHARS`); a name that changed on the way, or that would collide with
    another (case-insensitive file systems included), gets 8 hex digits of its
    SHA-256 appended, so every name has its own file.
    """
    base = {n: _UNSAFE.sub("_", n)[:MAX_NAME_CHARS].strip("_") or "submission" for n in names}
    seen: dict[str, int] = {}
    for b in base.values():
        seen[b.lower()] = seen.get(b.lower(), 0) + 1
    out = {}
    for n, b in base.items():
        if b != n or seen[b.lower()] > 1:
            b += "-" + hashlib.sha256(n.encode("utf-8", "surrogatepass")).hexdigest()[:8]
        out[n] = f"sub-{b}.html"
    return out


def _score_chart(scores: list[float]) -> str:
    """Submissions per score decile (0-10, ..., 90-100; 100 in the last)."""
    counts = [0] * 10
    for s in scores:
        counts[min(int(s // 10), 9)] += 1
    tips = [
        f"score {10 * k} to {10 * k + 10}{'' if k == 9 else ' (excl.)'}: {c} submission(s)"
        for k, c in enumerate(counts)
    ]
    colours = [svg.score_colour(10 * k + 5) for k in range(10)]
    return svg.bar_chart(
        counts,
        label="submissions per score",
        ticks=[(k, str(10 * k)) for k in range(11)],
        colours=colours,
        tips=tips,
        x_title="score",
        width=520,
        height=200,
    )


def _cell(value, sort=None, cls: str = "") -> str:
    key = value if sort is None else sort
    c = f' class="{cls}"' if cls else ""
    return f'<td{c} data-sort="{esc(key)}">{esc(value)}</td>'


def _row(obj: dict, href: str) -> str:
    totals = obj.get("totals", {})
    result = "error" if "error" in obj else ("pass" if obj["passed"] else "FAIL")
    cells = [
        f'<td class="l" data-sort="{esc(obj["submission"])}"><a href="{esc(quote(href))}">'
        f"{esc(obj['submission'])}</a></td>",
        _cell(result, cls="l " + ("ok" if obj["passed"] else "bad")),
        _cell(f"{obj['score']:.2f}", sort=obj["score"]),
        _cell(totals.get("cases", "-"), sort=totals.get("cases", -1)),
    ]
    for c in COUNTERS:
        v = totals.get(c)
        shown, key = ("-", -1) if v is None else (v, v)
        cells.append(_cell(shown, sort=key, cls="bad" if v else ""))
    notes = totals.get("notes")
    cells.append(_cell("-" if notes is None else notes, sort=-1 if notes is None else notes))
    cells.append(_cell(obj["reason"], cls="l wrap"))
    name = esc(obj["submission"])
    return f'<tr class="submission" data-submission="{name}">{"".join(cells)}</tr>'


def class_page(objects: list[dict], robot, files: dict[str, str], *, command: str) -> str:
    """The class page: summary, score histogram, sortable table linking to each page."""
    passed = sum(o["passed"] for o in objects)
    first = objects[0] if objects else {}
    heads = [
        ('class="l"', "submission", "submission"),
        ('class="l"', "result", "result"),
        ('data-type="num"', "score", "score (0-100)"),
        ('data-type="num"', "cases", "cases"),
        *(('data-type="num"', SHORT_HEADS[c], COUNTER_WORDS[c]) for c in COUNTERS),
        ('data-type="num"', "notes", "cases that rounding decides: shown, not failures"),
        ('class="l"', "reason", "why it failed"),
    ]
    th = "".join(f'<th {a} title="{esc(t)}">{esc(h)}</th>' for a, h, t in heads)
    rows = "".join(_row(o, files[o["submission"]]) for o in objects)
    title = f"ikcheck grade: {robot.name}"
    bits = [f"{len(objects)} submissions, {passed} passed"]
    if first:
        bits.append(f"seed {first['seed']}")
        tol = first["tolerances"]
        bits.append(f"tolerances {tol['translation']:g} m, {tol['rotation']:g} rad")
        rubric = first.get("rubric")
        if rubric:
            bits.append(f"rubric {rubric['name']} (sha256 {rubric['sha256']})")
    body = (
        f'<h1>{esc(title)}</h1><p class="summary">{esc("; ".join(bits))}</p>'
        '<h2 id="scores">Scores</h2><div class="charts"><figure>'
        + _score_chart([o["score"] for o in objects])
        + f'</figure><pre class="note">{esc(score_help())}</pre></div>'
        '<h2 id="submissions">Submissions</h2><p class="note">Click a column head to sort;'
        " click a name for its verify report.</p>"
        f'<table id="grade-table" class="sortable"><thead><tr>{th}</tr></thead>'
        f"<tbody>{rows}</tbody></table>" + command_html(command)
    )
    return document(title, body, script=SORT_JS)


def _rubric_words(obj: dict) -> str:
    """`` (rubric NAME, sha256 1a2b...)`` for a scored object, "" otherwise (escaped)."""
    rubric = obj.get("rubric")
    return f" (rubric {esc(rubric['name'])}, sha256 {esc(rubric['sha256'][:12])})" if rubric else ""


def submission_page(obj: dict, robot, *, command: str) -> str:
    """One submission: its score and reason, then the verify report (or its error)."""
    name = obj["submission"]
    title = f"ikcheck grade: {name}"
    head = (
        f'<nav><a href="{INDEX}">&larr; all submissions</a></nav>'
        f"<h1>{esc(title)}</h1>{verdict_html(obj)}"
        f'<p class="summary">{esc(robot.name)}; score <b id="score">{obj["score"]:.2f}</b>'
        f"{_rubric_words(obj)}{'; ' + esc(obj['reason']) if obj['reason'] else ''}</p>"
    )
    if "error" in obj:
        body = f'<h2>No report</h2><pre id="error">{esc(obj["error"])}</pre>' + command_html(
            command
        )
    else:
        body = verify_body(obj, robot, command=command)
    return document(title, head + "\n" + body)


def grade_pages(objects: list[dict], robot, *, command: str, commands: dict[str, str]) -> dict:
    """``{file name: HTML}``: `INDEX` and one page per submission object.

    ``command`` reproduces the whole grade run; ``commands[name]`` one submission's
    verify run.
    """
    files = page_names([o["submission"] for o in objects])
    pages = {INDEX: class_page(objects, robot, files, command=command)}
    for o in objects:
        name = o["submission"]
        pages[files[name]] = submission_page(o, robot, command=commands.get(name, ""))
    return pages


def write_pages(folder, pages: dict[str, str]) -> None:
    """Write ``pages`` into ``folder`` (created if needed); raises ``OSError``."""
    root = Path(folder)
    root.mkdir(parents=True, exist_ok=True)
    for name, text in pages.items():
        (root / name).write_text(text, encoding="utf-8")
