"""ikcheck from a student's own pytest suite.

::

    from ikcheck.testing import assert_ik, check_ik

    def ik(T, robot):          # or imported from the student's module
        ...

    def test_my_ik():
        assert_ik("puma560", ik)             # AssertionError with a readable message

    def test_one_solution_is_enough():
        report = check_ik("puma560", ik, solutions="one")
        assert report["success"]["success_rate"] >= 99

The function may be defined in the test file itself: pytest imports test modules under a
name a fresh interpreter can import too (rootdir on ``sys.path``), and what it cannot
import runs in a fork of the test process (``sandbox.target``). Options are those of
``ikcheck.verify`` (``samples``, ``seed``, ``solutions``, ``start``, ``strict``, ...).
"""

from __future__ import annotations

__all__ = ["FAILURES_IN_MESSAGE", "assert_ik", "check_ik", "failure_message"]

#: Failing cases spelled out in the message of ``assert_ik``.
FAILURES_IN_MESSAGE = 3
#: Returned rows shown per failing case.
ROWS_IN_MESSAGE = 2


def check_ik(robot, function, **options) -> dict:
    """The verify report (a dict, docs/json.md) of ``function`` on ``robot`` (a Robot, a
    robot file or a bundled name). ``function``: a callable or a TARGET string."""
    import ikcheck

    return ikcheck.verify(robot, function, **options)


def _row(values, digits: int = 4) -> str:
    return "[" + ", ".join("nan" if v is None else f"{v:.{digits}f}" for v in values) + "]"


def _problems(problems: list[str]) -> str:
    """The problems of a case, the missing configurations counted in one item."""
    missing = [p for p in problems if p.startswith("missing configuration")]
    rest = [p for p in problems if p not in missing]
    if missing:
        rest.append(f"{len(missing)} missing configuration(s)")
    return "; ".join(rest)


def _case_lines(f: dict, with_start: bool) -> list[str]:
    """A failing case in a few lines: where, what went wrong, pose, expected, returned."""
    where = f["kind"] + (f" {f['signs']}" if f["signs"] else "")
    lines = [f"case {f['case']} ({where}): {_problems(f['problems'])}"]
    lines.append(f"  pose xyz [m] {_row([row[3] for row in f['pose'][:3]])}")
    if f["q"] is not None:
        lines.append(f"  expected q [rad] {_row(f['q'])}")
    if with_start and f.get("start") is not None:
        lines.append(f"  start q0 [rad] {_row(f['start'])}")
    if f["status"] != "ok":
        why = f["message"].splitlines()[0] if f["message"] else ""
        lines.append(f"  returned: {f['status']}" + (f" ({why})" if why else ""))
    elif not f["returned"]:
        lines.append("  returned: no solution")
    else:
        rows = list(zip(f["solutions"], f["translation_errors"], f["wrong"]))
        for q, et, wrong in rows[:ROWS_IN_MESSAGE]:
            mark = f"  off by {et:.2g} m" if wrong and et is not None else ""
            lines.append(f"  returned {_row(q)}{mark}")
        if f["returned"] > ROWS_IN_MESSAGE:
            lines.append(f"  ... {f['returned'] - ROWS_IN_MESSAGE} more returned")
    return lines


def failure_message(report: dict, shown: int = FAILURES_IN_MESSAGE) -> str:
    """The verdict, the non-zero counters and the first ``shown`` failing cases (pose,
    expected, returned), short enough to read in pytest's output without scrolling."""
    t = report["totals"]
    verdict = "PASSED" if report["passed"] else "FAILED"
    lines = [
        f"ikcheck verify {verdict} on {report['robot']}: {t['cases']} cases, seed "
        f"{report['seed']}, solutions {report.get('solutions', 'all')}"
    ]
    information = ("cases", "solutions", "notes", "nan_rows")
    counters = [f"{k} {v}" for k, v in t.items() if k not in information and v]
    if counters:
        lines.append("failures: " + ", ".join(counters))
    success = report.get("success")
    if success is not None:
        rate = success["success_rate"]
        lines.append(
            f"success rate {'-' if rate is None else f'{rate:.1f}%'} of {success['required']}"
            f" poses (min {success['min_success']:g}%)"
        )
    start = report.get("start") or {}
    with_start = report.get("solutions") == "one" or start.get("mode") == "near"
    for f in report["failures"][:shown]:
        lines += _case_lines(f, with_start)
    more = report["failing_cases"] - min(shown, len(report["failures"]))
    if more > 0:
        lines.append(f"... and {more} more failing case(s): run ikcheck verify for all")
    return "\n".join(lines)


def assert_ik(robot, function, **options) -> dict:
    """``check_ik``, raising ``AssertionError(failure_message(report))`` unless it passed.
    Returns the report when it passed."""
    __tracebackhide__ = True  # pytest shows the caller's line, not this one
    report = check_ik(robot, function, **options)
    if not report["passed"]:
        raise AssertionError(failure_message(report))
    return report
