"""Grade results as data: the JSON object of a submission, its score, its reason, CSV rows.

Everything here is a pure function of verify's report, so the same submission graded
with the same options gives byte-identical JSON and CSV on any run, with any ``--jobs``.
"""

from __future__ import annotations

import csv
import io
import re
from typing import Any

from ..verification.checks import COUNTERS, ONE_COUNTERS, SOLVED_CHECK

__all__ = [
    "COUNTERS",
    "CSV_COLUMNS",
    "SCORE_WEIGHTS",
    "csv_text",
    "error_object",
    "reason",
    "report_object",
    "score",
    "score_help",
    "scrub_text",
]

TOTALS = ("cases", "solutions", *COUNTERS, "notes")
#: Columns of ``csv_text(..., timings=True)``: verify's ``call_time_us`` (run-dependent).
CALL_TIME_COLUMNS = ("call_us_median", "call_us_p95", "call_us_max")
#: How each counter reads in a sentence: (one, many).
_WORDS = {
    "wrong_solutions": ("wrong solution", "wrong solutions"),
    "missing_configurations": ("missing configuration", "missing configurations"),
    "original_missing": ("original joint vector not found", "original joint vectors not found"),
    "duplicates": ("duplicate", "duplicates"),
    "unreachable_with_solutions": (
        "unreachable pose with solutions",
        "unreachable poses with solutions",
    ),
    "crashes": ("crash", "crashes"),
    "timeouts": ("timeout", "timeouts"),
    "invalid_outputs": ("invalid output", "invalid outputs"),
    "unsolved": ("unsolved pose", "unsolved poses"),
}

#: The score (0-100) of a submission, from the rows of verify's ``checks`` table:
#:     100 x answered x sum_c weight_c x (1 - failures_c / cases_c) / 100
#: where ``answered`` is the fraction of calls that returned a valid answer in time (row
#: ``ANSWERED_CHECK``) and each check c counts the answered cases it applies to
#: (``cases_c``) and those that fail it; a check with no cases counts as passed. A call
#: that crashed, timed out or answered garbage thus costs its case in every check.
#: Rounded to 0.01. Weights sum to 100.
SCORE_WEIGHTS = {
    "1. original found": (30, "the original joint vector is among the solutions"),
    "2. solutions reach pose": (30, "every returned solution reaches the pose"),
    "3. all in-limit configs": (25, "every in-limit configuration is returned"),
    "2. unreachable: none": (10, "an unreachable pose gets no solution"),
    "3. no duplicates": (5, "no joint vector is returned twice"),
}
ANSWERED_CHECK = "calls answered"
#: With ``--solutions one`` (the report has ``SOLVED_CHECK``): completeness and duplicates
#: are information there, so the weights are those of what "one" requires.
SCORE_WEIGHTS_ONE = {
    SOLVED_CHECK: (55, "every reachable in-limit pose gets a solution that reaches it"),
    "1. original found": (5, "the original is returned (required only with --start near)"),
    "2. solutions reach pose": (30, "every returned solution reaches the pose"),
    "2. unreachable: none": (10, "an unreachable pose gets no solution"),
}

#: Run-dependent values of verify's report, left out of grade results: wall times, and
#: how many bytes the tested code printed (for a runaway printer that depends on when its
#: calls were stopped; the ``head`` of each stream is kept).
RUN_DEPENDENT = (
    ("timing",),
    ("call_time_us",),
    ("tested_output", "stdout", "bytes"),
    ("tested_output", "stderr", "bytes"),
)
#: Object addresses in messages (``<function f at 0x7f...>``) change with every run (ASLR).
_ADDRESS = re.compile(r"\b0x[0-9a-fA-F]{6,}\b")

CSV_COLUMNS = (
    "submission",
    "passed",
    "score",
    *TOTALS,
    "max_translation_error",
    "max_rotation_error",
    "reason",
)


def score_help() -> str:
    """The scoring rule in words, for ``--help`` and the README (one check a line)."""
    lines = [
        "Score (0-100) = (fraction of calls answered: no crash, timeout or invalid output)",
        "x the weighted fraction of answered cases that pass each check:",
    ]
    lines += [f"  {w:3d}  {what}" for w, what in SCORE_WEIGHTS.values()]
    lines.append("With --solutions one:")
    lines += [f"  {w:3d}  {what}" for w, what in SCORE_WEIGHTS_ONE.values()]
    lines.append("A submission that cannot be loaded or graded scores 0.")
    return "\n".join(lines)


def scrub_text(text: str, scrub=()) -> str:
    """``text`` with each ``(old, new)`` of ``scrub`` replaced and object addresses hidden."""
    for old, new in scrub:
        text = text.replace(old, new)
    return _ADDRESS.sub("0x?", text)


def _clean(value, scrub):
    """A JSON-ready copy with this run's paths and object addresses replaced (``scrub``)."""
    if isinstance(value, dict):
        return {k: _clean(v, scrub) for k, v in value.items()}
    if isinstance(value, list):
        return [_clean(v, scrub) for v in value]
    if isinstance(value, str):
        return scrub_text(value, scrub)
    return value


def _drop_run_dependent(obj: dict) -> dict:
    for path in RUN_DEPENDENT:
        node: Any = obj
        for key in path[:-1]:
            node = node.get(key) if isinstance(node, dict) else None
        if isinstance(node, dict):
            node.pop(path[-1], None)
    return obj


def score(obj: dict) -> float:
    """The 0-100 score of a submission object (see `SCORE_WEIGHTS`); 0 when it has no report."""
    rows = {row["check"]: row for row in obj.get("checks", [])}
    if ANSWERED_CHECK not in rows:
        return 0.0

    def passed(row: dict) -> float:
        return 1.0 - row["failures"] / row["cases"] if row["cases"] > 0 else 1.0

    weights = SCORE_WEIGHTS_ONE if SOLVED_CHECK in rows else SCORE_WEIGHTS
    weighted = sum(w * passed(rows[check]) for check, (w, _) in weights.items())
    return round(passed(rows[ANSWERED_CHECK]) * weighted, 2)


def reason(obj: dict) -> str:
    """Why a submission failed, in words (``"12 wrong solutions, 3 crashes"``), and its notes
    (cases that rounding decides: they never lower the score); "" if it passed without."""
    if "error" in obj:
        return obj["error"]
    t = obj["totals"]
    parts = [f"{t[c]} {_WORDS[c][t[c] != 1]}" for c in ONE_COUNTERS if t.get(c)]
    success = obj.get("success")
    if success and not success["passed"]:
        parts.append(f"success rate {success['success_rate']:.1f}% < {success['min_success']:g}%")
    likely = (obj.get("diagnosis") or {}).get("summary")
    if likely and parts:
        parts[-1] += f" (likely: {likely})"
    notes = t.get("notes", 0)
    if notes:
        strict = " (counted: --strict)" if obj.get("strict") else ""
        parts.append(f"{notes} note{'s' if notes != 1 else ''}{strict}")
    return ", ".join(parts)


def report_object(name: str, report: dict, scrub=()) -> dict:
    """verify's report as a grade object: ``submission`` first, run-dependent values out
    (`RUN_DEPENDENT`; ``scrub``: ``(old, new)`` text replacements), ``score`` and
    ``reason`` added."""
    obj = _drop_run_dependent({"submission": name, **_clean(report, scrub)})
    obj["score"] = score(obj)
    obj["reason"] = reason(obj)
    return obj


def error_object(name: str, robot, options, message: str) -> dict:
    """The object of a submission that produced no report (cannot load, timed out, ...)."""
    return {
        "submission": name,
        "robot": robot.name,
        "passed": False,
        "seed": options.seed,
        "tolerances": {"translation": options.tol_translation, "rotation": options.tol_rotation},
        "error": message,
        "score": 0.0,
        "reason": message,
    }


def _cell(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return ""
    return repr(value) if isinstance(value, float) else str(value)


def csv_text(objects: list[dict], call_times: list[dict | None] | None = None) -> str:
    """One CSV row per submission object, columns `CSV_COLUMNS`; counters empty for errors.

    ``call_times`` (one verify ``call_time_us`` or None per object; grade --timings) adds
    the `CALL_TIME_COLUMNS` (µs), empty where unknown (cached, error)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(CSV_COLUMNS + (CALL_TIME_COLUMNS if call_times is not None else ()))
    for i, obj in enumerate(objects):
        totals = obj.get("totals", {})
        row = [obj.get(c, totals.get(c)) for c in CSV_COLUMNS]
        if call_times is not None:
            c = call_times[i] or {}
            row += [c.get("median"), c.get("p95"), c.get("max")]
        writer.writerow([_cell(v) for v in row])
    return buf.getvalue()
