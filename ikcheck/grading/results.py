"""Grade results as data: the JSON object of a submission, its score, its reason, CSV rows.

Everything here is a pure function of verify's report, so the same submission graded
with the same options gives byte-identical JSON and CSV on any run, with any ``--jobs``.
"""

from __future__ import annotations

import re
from typing import Any

from ..csvcells import csv_document
from ..verification.checks import COUNTERS
from .rubric import Rubric, default_rubric
from .score import Score, score_report

__all__ = [
    "COUNTERS",
    "CSV_COLUMNS",
    "csv_text",
    "error_object",
    "reason",
    "report_object",
    "score",
    "scored",
    "scrub_text",
]

#: The counts of ``totals`` in the CSV.
TOTALS = ("cases", "solutions", *COUNTERS, "notes")
#: Columns of ``csv_text(..., timings=True)``: verify's ``call_time_us`` (run-dependent).
CALL_TIME_COLUMNS = ("call_us_median", "call_us_p95", "call_us_max")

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

#: grade --csv: one row per submission; every column but the names and the reason is a
#: number (counts from ``totals``, empty for a submission that produced no report).
CSV_COLUMNS = (
    "submission",
    "passed",
    "score",
    *TOTALS,
    "max_translation_error",
    "max_rotation_error",
    "rubric",
    "rubric_sha256",
    "reason",
)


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


def score(obj: dict, rubric: Rubric | None = None) -> float:
    """The 0-100 score of a submission object under ``rubric`` (default: the default
    rubric; ``score.score_report``); 0 when it has no report."""
    return score_report(obj, rubric or default_rubric()).score


def scored(obj: dict, rubric: Rubric | None = None) -> dict:
    """``obj`` with ``score``, ``score_detail``, ``rubric`` and ``reason`` of ``rubric``
    (default: the default rubric), and with a pass mark, ``passed`` as the rubric says
    (verify's verdict kept in ``checks_passed``). A new dict; ``obj`` is unchanged."""
    rubric = rubric or default_rubric()
    out = dict(obj)
    if "checks_passed" in out:  # scored before with a pass mark: verify's verdict back
        out["passed"] = out.pop("checks_passed")
    s = score_report(out, rubric)
    out["score"] = s.score
    out["score_detail"] = s.detail()
    out["rubric"] = s.rubric
    if rubric.pass_mark is not None:
        out["checks_passed"] = out["passed"]
        out["passed"] = "error" not in obj and s.score >= rubric.pass_mark
    out["reason"] = reason(out, s)
    return out


def reason(obj: dict, s: Score | None = None) -> str:
    """Where a submission's points went, in words (``"-30.0: 1,622 missing configurations;
    -2.5: 18 invalid outputs"``, ``s`` its `Score`, default: under the default rubric), then
    a "one" run's failed success rate and the notes (cases that rounding decides: they cost
    nothing unless the rubric counts them); "" for a full score without notes."""
    if "error" in obj:
        return obj["error"]
    s = s or score_report(obj, default_rubric())
    parts = [f"-{d.points:.1f}: {d.text}" for d in s.deductions]
    success = obj.get("success")
    if success and not success["passed"]:
        parts.append(f"success rate {success['success_rate']:.1f}% < {success['min_success']:g}%")
    likely = (obj.get("diagnosis") or {}).get("summary")
    if likely and parts:
        parts.append(f"likely: {likely}")
    notes = obj["totals"].get("notes", 0)
    if notes and not any(d.cause == "notes" for d in s.deductions):
        strict = " (counted: --strict)" if obj.get("strict") else ""
        parts.append(f"{notes} note{'s' if notes != 1 else ''}{strict}")
    return "; ".join(parts)


def report_object(name: str, report: dict, scrub=()) -> dict:
    """verify's report as a grade object: ``submission`` first, run-dependent values out
    (`RUN_DEPENDENT`; ``scrub``: ``(old, new)`` text replacements), ``score`` and
    ``reason`` added (`scored`, default rubric: ``grade`` scores again with its own)."""
    return scored(_drop_run_dependent({"submission": name, **_clean(report, scrub)}))


def error_object(name: str, robot, options, message: str) -> dict:
    """The object of a submission that produced no report (cannot load, timed out, ...)."""
    obj = {
        "submission": name,
        "robot": robot.name,
        "passed": False,
        "seed": options.seed,
        "tolerances": {"translation": options.tol_translation, "rotation": options.tol_rotation},
        "error": message,
    }
    return scored(obj)


def csv_text(objects: list[dict], call_times: list[dict | None] | None = None) -> str:
    """One CSV row per submission object, columns `CSV_COLUMNS`; counters empty for errors.
    Cells are spreadsheet-safe (``csvcells``).

    ``call_times`` (one verify ``call_time_us`` or None per object; grade --timings) adds
    the `CALL_TIME_COLUMNS` (µs), empty where unknown (cached, error)."""
    rows = []
    for i, obj in enumerate(objects):
        totals = obj.get("totals", {})
        rubric = obj.get("rubric") or {}
        row = [obj["submission"], obj["passed"], obj["score"]]
        row += [totals.get(c) for c in TOTALS]
        row += [obj.get("max_translation_error"), obj.get("max_rotation_error")]
        row += [rubric.get("name"), rubric.get("sha256"), obj["reason"]]
        if call_times is not None:
            c = call_times[i] or {}
            row += [c.get("median"), c.get("p95"), c.get("max")]
        rows.append(row)
    return csv_document(CSV_COLUMNS + (CALL_TIME_COLUMNS if call_times is not None else ()), rows)
