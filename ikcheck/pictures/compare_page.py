"""The HTML page of ``ikcheck compare``: one table, and the quadrant maps side by side."""

from __future__ import annotations

from . import svg
from .html import COUNTER_WORDS, command_html, document, verdict_html
from .svg import esc

__all__ = ["compare_page"]

EXTRA_CSS = (
    ".maps{display:flex;flex-wrap:wrap;gap:18px}.maps figure{margin:0}"
    ".maps figcaption{font-weight:bold;margin-bottom:4px}"
    "table.compare td,table.compare th{padding:3px 8px;border-bottom:1px solid #eee}"
    ".scroll{overflow-x:auto;max-width:100%}"
    "td.label{white-space:normal;overflow-wrap:anywhere;min-width:10em;max-width:22em}"
)


def _num(x, fmt: str) -> str:
    return "-" if x is None else format(x, fmt)


def _verdict(r: dict) -> str:
    """The row's verdict badge, as in the terminal table (one per row: no page-wide id)."""
    return verdict_html(r).replace('id="verdict" ', "")


def _row(r: dict) -> str:
    if r.get("error"):
        return (
            f'<tr><td class="l label">{esc(r["label"])}</td><td>{_verdict(r)}</td>'
            f'<td class="l wrap" colspan="5">{esc(r["error"])}</td></tr>'
        )
    counters = ", ".join(f"{COUNTER_WORDS.get(k, k)} {v}" for k, v in r["counters"].items())
    call = r["call_time_us"]
    cells = [
        ("l label", esc(r["label"])),  # long labels (--ik-cmd lines) wrap
        ("", _verdict(r)),
        ("l", esc(counters or "-")),
        ("", str(r["notes"])),
        ("", _num(r["success_rate"], ".1f")),
        ("", f"{_num(r['max_translation_error'], '.1e')} / {_num(r['max_rotation_error'], '.1e')}"),
        ("", f"{_num(call['median'], '.0f')} / {_num(call['p95'], '.0f')}"),
    ]
    return (
        "<tr>"
        + "".join(f'<td class="{c}">{v}</td>' if c else f"<td>{v}</td>" for c, v in cells)
        + "</tr>"
    )


def compare_page(rows: list[dict], reports: list, robot, *, command: str, title: str) -> str:
    """The page: ``rows`` (``verification.compare.summary_row``), ``reports`` (verify
    reports or None), the robot (its joint count), the command line that made it."""
    head = "".join(
        f'<th class="l">{h}</th>' if h in ("IK", "failure counters") else f"<th>{h}</th>"
        for h in (
            "IK",
            "verdict",
            "failure counters",
            "notes",
            "success %",
            "max error m / rad",
            "µs/call median / p95",
        )
    )
    # a wide table (many counters, long labels) scrolls sideways inside its box instead of
    # being cut off at the page's width
    table = (
        f'<div class="scroll" id="results"><table class="compare"><thead><tr>{head}</tr>'
        "</thead><tbody>" + "".join(_row(r) for r in rows) + "</tbody></table></div>"
    )
    maps = []
    for r, rep in zip(rows, reports):
        if rep is None:
            continue
        grid = svg.quadrant_map(rep["quadrants"], rep["coverage"]["excluded"], robot.n)
        maps.append(f"<figure><figcaption>{esc(r['label'])}</figcaption>{grid}</figure>")
    body = (
        f"<h1>{esc(title)}</h1>{command_html(command)}"
        f"<h2>Results</h2>{table}"
        f'<h2>Failures by sign quadrant</h2><div class="maps">{"".join(maps)}</div>'
    )
    return document(title, body).replace("</style>", EXTRA_CSS + "</style>", 1)
