"""Inline SVG images for the HTML pages, drawn here (no plotting library).

Every function returns one ``<svg>`` element as text: deterministic (fixed ids,
coordinates rounded to 0.1 px, no dates), every string escaped, the numbers a
reader may want in ``<title>`` tooltips and ``data-*`` attributes.
"""

from __future__ import annotations

import math
from html import escape

import numpy as np

from ..texts import printable
from .sticks import Stick, View

__all__ = ["DRAWING_CSS", "bar_chart", "esc", "quadrant_map", "score_colour", "stick_views"]

FONT = "DejaVu Sans, Verdana, sans-serif"
#: Sign patterns line up in a fixed-width font.
MONO = ' font-family="DejaVu Sans Mono, Menlo, monospace"'
#: Colours of a drawn configuration by its role in a failing case.
ROLE_COLOURS = {
    "expected": "#1f5fbf",
    "missing": "#d97a00",
    "returned": "#555555",
    "wrong": "#c0392b",
    "solution": "#1f5fbf",
}
#: x, y, z axes of a frame.
AXIS_COLOURS = ("#d62728", "#2ca02c", "#1f77b4")


def esc(value) -> str:
    """Text for HTML/SVG content or a quoted attribute value; characters that do not
    print (control characters, undecodable bytes of a file name) shown as escapes."""
    return escape(printable(str(value), newlines=True), quote=True)


def _n(x: float) -> str:
    """A coordinate: 0.1 px, no ``-0``."""
    return f"{round(float(x), 1) + 0.0:g}"


def _svg(width: float, height: float, body: list[str], cls: str, label: str) -> str:
    return (
        f'<svg class="{esc(cls)}" xmlns="http://www.w3.org/2000/svg" width="{_n(width)}"'
        f' height="{_n(height)}" viewBox="0 0 {_n(width)} {_n(height)}" role="img"'
        f' aria-label="{esc(label)}" font-family="{FONT}">' + "".join(body) + "</svg>"
    )


def _text(x, y, text, size=11, anchor="middle", fill="#222", extra="") -> str:
    return (
        f'<text x="{_n(x)}" y="{_n(y)}" font-size="{size}" text-anchor="{anchor}"'
        f' fill="{fill}"{extra}>{esc(text)}</text>'
    )


# ---------------------------------------------------------------- bar charts


def bar_chart(
    counts,
    *,
    label: str,
    ticks: list[tuple[float, str]],
    colours: list[str],
    tips: list[str],
    log_y: bool = False,
    marker: tuple[float, str] | None = None,
    x_title: str = "",
    width: int = 600,
    height: int = 230,
) -> str:
    """Bars of equal width, one per count.

    ``ticks`` and ``marker`` are ``(position, text)`` with positions in bins (0 is the
    left edge of bar 0); ``colours`` and ``tips`` (tooltip text) one per bar. ``log_y``
    scales bar heights by log10(1 + count), so one count still shows beside thousands.
    """
    counts = [int(c) for c in counts]
    left, right, top, bottom = 48, 12, 14, 40
    pw, ph = width - left - right, height - top - bottom
    bw = pw / max(len(counts), 1)

    def scale(c: float) -> float:
        return math.log10(1 + c) if log_y else float(c)

    top_value = max(scale(max(counts, default=0)), scale(1))
    body = [f'<rect x="{left}" y="{top}" width="{_n(pw)}" height="{_n(ph)}" fill="#fafafa"/>']
    # y ticks: decades for a log axis, about 4 whole steps otherwise.
    if log_y:
        y_ticks = [10**k for k in range(int(math.log10(max(max(counts, default=1), 1))) + 1)]
    else:
        step = max(1, math.ceil(max(counts, default=1) / 4))
        y_ticks = list(range(0, max(counts, default=1) + 1, step))
    for v in y_ticks:
        y = top + ph - ph * scale(v) / top_value
        body.append(
            f'<line x1="{left}" x2="{_n(left + pw)}" y1="{_n(y)}" y2="{_n(y)}" stroke="#e3e3e3"/>'
        )
        body.append(_text(left - 4, y + 4, f"{v:g}", 10, "end", "#555"))
    for i, c in enumerate(counts):
        h = ph * scale(c) / top_value
        x = left + i * bw
        body.append(
            f'<rect class="bar" data-count="{c}" x="{_n(x + 0.5)}" y="{_n(top + ph - h)}"'
            f' width="{_n(max(bw - 1, 0.5))}" height="{_n(h)}" fill="{colours[i]}">'
            f"<title>{esc(tips[i])}</title></rect>"
        )
    axis_y = top + ph
    body.append(
        f'<line x1="{left}" x2="{_n(left + pw)}" y1="{_n(axis_y)}" y2="{_n(axis_y)}"'
        ' stroke="#333"/>'
    )
    for pos, text in ticks:
        x = left + pos * bw
        body.append(
            f'<line x1="{_n(x)}" x2="{_n(x)}" y1="{_n(axis_y)}" y2="{_n(axis_y + 4)}"'
            ' stroke="#333"/>'
        )
        body.append(_text(x, axis_y + 15, text, 10))
    if x_title:
        body.append(_text(left + pw / 2, height - 6, x_title, 11))
    if marker is not None:
        pos, text = marker
        x = left + pos * bw
        body.append(
            f'<line class="marker" x1="{_n(x)}" x2="{_n(x)}" y1="{top}" y2="{_n(axis_y)}"'
            ' stroke="#c0392b" stroke-width="1.5" stroke-dasharray="5 3"/>'
        )
        anchor = "end" if x > left + pw * 0.7 else "start"
        dx = -4 if anchor == "end" else 4
        body.append(_text(x + dx, top + 12, text, 11, anchor, "#c0392b"))
    return _svg(width, height, body, "chart", label)


# ---------------------------------------------------------------- quadrant map


def score_colour(score: float) -> str:
    """A bar colour for a score 0-100: red at 0, amber at 50, green at 100."""
    stops = np.array([[192, 57, 43], [230, 160, 40], [46, 125, 50]], dtype=float)
    t = min(max(score / 100, 0.0), 1.0) * 2
    k = min(int(t), 1)
    rgb = np.round(stops[k] + (stops[k + 1] - stops[k]) * (t - k)).astype(int)
    return "#" + "".join(f"{v:02x}" for v in rgb)


def _rate_colour(cases: int, failures: int) -> tuple[str, str]:
    """(fill, text colour) of a quadrant cell: green when clean, orange to dark red by rate."""
    if cases == 0:
        return "#eeeeee", "#777777"
    if failures == 0:
        return "#d5efcf", "#2d5a27"
    r = failures / cases
    lo, hi = np.array([253, 212, 158]), np.array([160, 0, 0])
    rgb = np.round(lo + (hi - lo) * r).astype(int)
    return "#" + "".join(f"{v:02x}" for v in rgb), ("#ffffff" if r > 0.45 else "#222222")


def quadrant_map(quadrants: list[dict], excluded: list[str], n: int) -> str:
    """The 2^n sign quadrants as a grid: rows the signs of the first ceil(n/2) joints,
    columns those of the others; each cell a ``<g class="cell">`` with ``data-signs``,
    ``data-cases``, ``data-failures``, a ``failures/cases`` label and a tooltip."""
    by_signs = {q["signs"]: q for q in quadrants}
    gone = set(excluded)
    nr = (n + 1) // 2
    nc = n - nr
    rows, cols = _patterns(nr), _patterns(nc)
    cell, left, top = 46, 24 + 8 * nr, 28
    width, height = left + cell * len(cols) + 4, top + cell * len(rows) + 4
    body = [
        _text(left + cell * len(cols) / 2, 11, f"signs of q{nr + 1}..q{n}", 11),
        _text(
            10,
            top + cell * len(rows) / 2,
            f"signs of q1..q{nr}",
            11,
            extra=f' transform="rotate(-90 10 {_n(top + cell * len(rows) / 2)})"',
        ),
    ]
    for c, col in enumerate(cols):
        body.append(_text(left + c * cell + cell / 2, top - 4, col, 11, fill="#444", extra=MONO))
    for r, row in enumerate(rows):
        body.append(_text(left - 3, top + r * cell + cell / 2 + 4, row, 11, "end", "#444", MONO))
        for c, col in enumerate(cols):
            signs = row + col
            q = by_signs.get(signs)
            cases, failures = (q["cases"], q["failures"]) if q else (0, 0)
            fill, ink = _rate_colour(cases, failures)
            if q is None:
                tip = f"{signs}: excluded by the joint limits" if signs in gone else f"{signs}: -"
                label = "excl." if signs in gone else ""
            else:
                tip = f"{signs}: {failures} of {cases} cases fail"
                label = f"{failures}/{cases}"
            x, y = left + c * cell, top + r * cell
            body.append(
                f'<g class="cell" data-signs="{esc(signs)}" data-cases="{cases}"'
                f' data-failures="{failures}" data-allowed="{int(q is not None)}">'
                f"<title>{esc(tip)}</title>"
                f'<rect x="{x}" y="{y}" width="{cell - 2}" height="{cell - 2}" fill="{fill}"/>'
                + _text(x + (cell - 2) / 2, y + cell / 2 + 2, label, 11, fill=ink)
                + "</g>"
            )
    return _svg(width, height, body, "quadrants", f"failure rate in each of the {2**n} quadrants")


def _patterns(k: int) -> list[str]:
    """The 2^k sign patterns of k joints, ``+`` first (the report's order)."""
    if k == 0:
        return [""]
    return [a + b for a in "+-" for b in _patterns(k - 1)]


# ---------------------------------------------------------------- stick figures

#: (name, world axes (u, v) of the drawing): the two orthographic views.
VIEWS = (("front (x, z)", 0, 2), ("top (x, y)", 0, 1))
#: Styles of the drawings' classes: the pages carry them once (a drawing has hundreds
#: of strokes; attributes on each would make a report of many cases megabytes).
DRAWING_CSS = (
    "svg.drawing path{fill:none;stroke-linecap:round;stroke-linejoin:round}"
    "svg.drawing .bg{fill:#fbfbfb;stroke:#ddd}"
    "svg.drawing .link{stroke-width:2.5}"
    "svg.drawing .jx{stroke:#111;stroke-width:1.6}"
    "svg.drawing .jp{stroke:#7a3db8;stroke-width:1.6}"
    "svg.drawing .jd{stroke:#111;stroke-width:4}"
    "svg.drawing .fx{stroke:#d62728;stroke-width:1.4}"
    "svg.drawing .fy{stroke:#2ca02c;stroke-width:1.4}"
    "svg.drawing .fz{stroke:#1f77b4;stroke-width:1.4}"
    "svg.drawing .world path{stroke-width:1;opacity:.45}"
    "svg.drawing .tg{stroke:#c0392b;stroke-width:1.2;fill:none}"
    "svg.drawing text{font-size:9px;fill:#777;text-anchor:middle}"
    "svg.drawing text.t{font-size:11px;font-weight:bold;text-anchor:start}"
)


def _view(s: Stick, view: View, u: int, v: int, x0: float, colour: str, box: float, target) -> str:
    """One orthographic view of ``s`` in a ``box`` x ``box`` square at x = ``x0``."""
    half = box / 2
    k = half / view.half
    cu, cv, size = view.centre[u], view.centre[v], view.size

    def pt(p) -> str:
        return f"{_n(x0 + half + k * (p[u] - cu))},{_n(half - k * (p[v] - cv))}"

    def segs(pairs) -> str:
        return "".join(f"M{pt(a)}L{pt(b)}" for a, b in pairs)

    frame = 0.18 * size * np.eye(3)
    world = "".join(
        f'<path class="{c}" d="{segs([(np.zeros(3), frame[j])])}"/>'
        for j, c in enumerate(("fx", "fy", "fz"))
    )
    axis = 0.09 * size
    revolute = [
        (o - axis * a, o + axis * a) for o, a, p in zip(s.joints, s.axes, s.prismatic) if not p
    ]
    prismatic = [
        (o - axis * a, o + axis * a) for o, a, p in zip(s.joints, s.axes, s.prismatic) if p
    ]
    o = s.tcp[:3, 3]
    out = [
        f'<rect class="bg" x="{_n(x0)}" y="0" width="{box}" height="{box}"/>',
        f'<g class="world">{world}</g>',
        f'<path class="link" stroke="{colour}" d="M{"L".join(pt(p) for p in s.links)}"/>',
        f'<path class="jx" d="{segs(revolute)}"/>' if revolute else "",
        f'<path class="jp" d="{segs(prismatic)}"/>' if prismatic else "",
        f'<path class="jd" d="{"".join(f"M{pt(p)}h0" for p in s.joints)}"/>',
    ]
    for j, c in enumerate(("fx", "fy", "fz")):  # the TCP frame
        out.append(f'<path class="{c}" d="{segs([(o, o + 0.15 * size * s.tcp[:3, j])])}"/>')
    if target is not None:  # where the TCP should be
        cx, cy = pt(target).split(",")
        out.append(f'<circle class="tg" cx="{cx}" cy="{cy}" r="5"/>')
    return "".join(out)


def stick_views(
    s: Stick | None, view: View, title: str, role: str, target=None, box: int = 130
) -> str:
    """A configuration in two orthographic views (front x-z, top x-y) of the cube
    ``view`` (shared by the drawings to compare), ``target`` (3,) m, if given, circled
    (the pose's position); ``role`` picks
    the colour (`ROLE_COLOURS`). ``s`` None draws an empty panel (non-finite joints).
    Styled by `DRAWING_CSS`, which the page must carry."""
    colour = ROLE_COLOURS.get(role, "#555555")
    gap, head = 6, 30
    width, height = 2 * box + gap, box + head
    body = [f'<text class="t" x="0" y="12" style="fill:{colour}">{esc(title)}</text>']
    for k, (name, _, _) in enumerate(VIEWS):
        body.append(f'<text x="{_n(k * (box + gap) + box / 2)}" y="26">{esc(name)}</text>')
    inner = []
    for k, (_, u, v) in enumerate(VIEWS):
        x0 = k * (box + gap)
        if s is None:
            inner.append(f'<rect class="bg" x="{x0}" y="0" width="{box}" height="{box}"/>')
            inner.append(f'<text x="{_n(x0 + box / 2)}" y="{_n(box / 2)}">not finite</text>')
        else:
            inner.append(_view(s, view, u, v, x0, colour, box, target))
    body.append(f'<g transform="translate(0 {head})">' + "".join(inner) + "</g>")
    return _svg(width, height, body, "drawing", title)
