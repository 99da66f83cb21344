"""``compare``: several IK implementations verified on exactly the same cases.

The cases are sampled once (``sampling.build_cases``); each implementation then runs in
its own worker, as in ``verify``, and gets its own report. ``summary_row`` cuts a report
to what the comparison table shows.
"""

from __future__ import annotations

from ..errors import IkcheckError
from .run import verify
from .sampling import build_cases

__all__ = ["CSV_COLUMNS", "compare", "summary_row"]

#: Columns of the comparison's CSV, one row per implementation.
CSV_COLUMNS = (
    "label",
    "passed",
    "cases",
    "failures",
    "failing_cases",
    "notes",
    "success_rate",
    "max_translation_error",
    "max_rotation_error",
    "call_us_median",
    "call_us_p95",
    "call_us_max",
    "error",
)


def summary_row(label: str, report: dict | None, error: str = "") -> dict:
    """One implementation's row: verdict, non-zero failure counters, notes, success rate
    (percent, None unless ``solutions="one"``), max errors (m, rad), per-call time (µs)."""
    if report is None:
        return {"label": label, "passed": False, "error": error}
    from .checks import ONE_COUNTERS

    t = report["totals"]
    call = report.get("call_time_us") or {}
    success = report.get("success")
    return {
        "label": label,
        "passed": bool(report["passed"]),
        "cases": t["cases"],
        "counters": {k: t[k] for k in ONE_COUNTERS if t.get(k)},
        "failing_cases": report["failing_cases"],
        "notes": t.get("notes", 0),
        "success_rate": success["success_rate"] if success else None,
        "max_translation_error": report["max_translation_error"],
        "max_rotation_error": report["max_rotation_error"],
        "call_time_us": {k: call.get(k) for k in ("median", "p95", "max")},
        "error": "",
    }


def compare(robot, targets, *, samples: int = 10, seed: int = 0, progress=None, **options):
    """Verify each of ``targets`` (a list of (label, target), target as for ``verify``) on
    the same cases of ``robot``.

    ``options``: those of ``verify`` (``solutions``, ``start``, tolerances, limits, ...).
    ``progress(label, done, total)`` is called per call. Returns (rows, reports): one
    ``summary_row`` and one report (None when the target cannot be loaded) per target,
    in order. Raises ``IkcheckError`` for bad options (the first target's).
    """
    from ..sandbox.target import TargetLoadError
    from ..solver.reference import solve

    if not targets:
        raise IkcheckError("compare needs at least one IK (--ik or --ik-cmd)")
    cases = build_cases(robot, int(samples), int(seed), solve=solve)
    reference = solve(robot, cases.T)  # the same for every IK
    rows, reports = [], []
    for label, target in targets:
        tick = (
            None if progress is None else (lambda done, total, lb=label: progress(lb, done, total))
        )
        try:
            report = verify(
                robot,
                target,
                samples=samples,
                seed=seed,
                cases=cases,
                reference=reference,
                progress=tick,
                **options,
            )
        except TargetLoadError as exc:  # this one's row says why; the others run
            rows.append(summary_row(label, None, str(exc)))
            reports.append(None)
            continue
        rows.append(summary_row(label, report))
        reports.append(report)
    return rows, reports
