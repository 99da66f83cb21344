"""``verify --gradescope FILE``: a verify report as Gradescope's autograder ``results.json``.

Gradescope runs ``/autograder/run_autograder`` on each submission and reads
``/autograder/results/results.json``: a top-level ``score`` (it overrides the sum of
the tests), ``output`` and ``visibility``, and ``tests``, each with ``name``, ``score``,
``max_score``, ``status``, ``output`` and ``visibility``. Here there is one test per part
of the score (``score.Score.parts``: each check of the rubric, the unreachable poses, the
penalty for failed calls), so the tests add up to the score and each says in words what
the IK got right and its first failing case. ``examples/gradescope/`` is an autograder
folder that writes this file.
"""

from __future__ import annotations

from . import VISIBILITIES
from .rubric import Rubric
from .score import COUNTS, group_counts, score_report

__all__ = ["VISIBILITIES", "error_results", "gradescope_results"]

#: Test names and the verify check whose first failing case the test shows.
_TESTS = {
    "configurations": ("Every in-limit configuration returned", "3. all in-limit configs"),
    "solved": ("Every reachable pose solved", "1. pose solved"),
    "original": ("The original joint vector among the solutions", "1. original found"),
    "rows": ("Every returned solution reaches its pose", "2. solutions reach pose"),
    "duplicates": ("No solution returned twice", "3. no duplicates"),
    "unreachable": ("No solution for unreachable poses", "2. unreachable: none"),
    "notes": ("Cases that rounding decides (counted by the rubric)", ""),
    "penalty": ("Crashes, timeouts and invalid outputs", "calls answered"),
}


def _sums(report: dict) -> dict[str, int]:
    """The per-kind counts of ``report`` over the reachable groups, and the unreachable
    poses' own counts from the unreachable group."""
    groups = group_counts(report.get("kinds", []))
    out = dict.fromkeys(COUNTS, 0)
    for g, k in groups.items():
        for key in COUNTS:
            if (g == "unreachable") == key.startswith("unreachable"):
                out[key] += k[key]
    return out


def _words(part: str, k: dict, totals: dict, reachable: float) -> str:
    """What the IK got right in one part, in a sentence a student reads."""
    if part == "configurations":
        return (
            f"{k['configurations_found']:,} of {k['configurations']:,} in-limit configurations"
            f" returned; {k['wrong_rows']:,} wrong solution(s), each costing more than a"
            " missing one."
        )
    if part == "solved":
        return (
            f"{k['poses_solved']:,} of {k['poses']:,} reachable poses got a solution that"
            " reaches them."
        )
    if part == "original":
        return (
            f"The sampled joint vector was among the solutions at {k['originals_found']:,}"
            f" of {k['originals']:,} poses."
        )
    if part == "rows":
        right = k["rows"] - k["wrong_rows"]
        return (
            f"{right:,} of {k['rows']:,} returned solutions reach their pose;"
            f" {k['poses_answered']:,} of {k['poses']:,} poses got any solution."
        )
    if part == "duplicates":
        return f"{k['duplicate_rows']:,} solution(s) repeated an earlier one of the same pose."
    if part == "unreachable":
        return (
            f"{k['unreachable'] - k['unreachable_answered']:,} of {k['unreachable']:,} poses that"
            " no joint vector reaches got no solution. This part counts at"
            f" {reachable:.0%}, the score of the reachable poses: 'no solution' is right here,"
            " but an IK that solves nothing says it everywhere."
        )
    if part == "penalty":
        return (
            ", ".join(
                f"{totals.get(c, 0):,} {c.replace('_', ' ')}"
                for c in ("crashes", "timeouts", "invalid_outputs")
            )
            + " (points off on top of the cases they lost)."
        )
    return "Cases where rounding alone decides the answer, counted by this course's rubric."


def _first_failure(report: dict, check: str) -> str:
    """The first listed failing case of ``check`` (or, failing that, of a call that failed:
    its case is lost in every check), in words; "" when none is listed."""
    for wanted in (check, "calls answered"):
        for f in report.get("failures", []):
            if wanted and wanted in f.get("checks", ()):
                where = ", ".join(x for x in (f["kind"], f.get("signs", "")) if x)
                q = f" Expected joint vector (rad, m): {f['q']}." if f.get("q") is not None else ""
                return (
                    f"\nFirst failing case: case {f['case']} ({where}): "
                    + "; ".join(f["problems"])
                    + f". Pose (m): {f['pose']}.{q}"
                )
    return ""


def _output(report: dict, score, rubric: Rubric, command: str) -> str:
    """The text of the whole result: verdict, score, rubric, how to reproduce."""
    t = report.get("totals", {})
    lines = [
        f"ikcheck verify on the {report['robot']}: {'PASSED' if report['passed'] else 'FAILED'},"
        f" {t.get('cases', 0):,} cases (seed {report.get('seed')}), score {score.score:.2f} / 100"
        f" (rubric {rubric.short()}).",
    ]
    if score.reason():
        lines.append("Where the points went: " + score.reason() + ".")
    stopped = report.get("stopped_early")
    if stopped:
        lines.append(f"{stopped['not_run']:,} calls not made: {stopped['reason']}.")
    if command:
        lines.append(f"The same checks on your machine: {command}")
    return "\n".join(lines)


def gradescope_results(
    report: dict,
    rubric: Rubric,
    *,
    visibility: str = "visible",
    max_score: float = 100.0,
    execution_time: float | None = None,
    command: str = "",
) -> dict:
    """Gradescope's ``results.json`` (a dict) of a verify report under ``rubric``.

    ``max_score``: the assignment's points, the 0-100 score scaled to it (tests too);
    ``visibility`` one of `VISIBILITIES`, of the result and every test;
    ``execution_time`` (s), when known; ``command`` the verify command line that gives the
    same report (shown to the student)."""
    s = score_report(report, rubric)
    k = _sums(report)
    totals = report.get("totals", {})
    f = max_score / 100.0
    tests = []
    for number, (part, (earned, available)) in enumerate(s.parts.items(), start=1):
        name, check = _TESTS[part]
        full = earned >= available - 1e-9
        tests.append(
            {
                "name": name,
                "number": str(number),
                "score": round(f * earned, 4),
                "max_score": round(f * available, 4),
                "status": "passed" if full and earned >= 0 else "failed",
                "output": _words(part, k, totals, s.reachable)
                + ("" if full else _first_failure(report, check)),
                "visibility": visibility,
            }
        )
    out = {
        "score": round(f * s.score, 4),
        "output": _output(report, s, rubric, command),
        "visibility": visibility,
        "stdout_visibility": "hidden",
        "tests": tests,
        "extra_data": {
            "ikcheck_version": report.get("ikcheck_version"),
            "rubric": s.rubric,
            "passed": bool(report["passed"]),
            "totals": totals,
        },
    }
    if execution_time is not None:
        out["execution_time"] = round(execution_time, 3)
    return out


def error_results(message: str, rubric: Rubric, visibility: str = "visible") -> dict:
    """``results.json`` for a submission that produced no report (cannot be loaded, ...):
    score 0 and the reason, so the student sees why."""
    return {
        "score": 0.0,
        "output": f"ikcheck could not verify this submission: {message}",
        "visibility": visibility,
        "stdout_visibility": "hidden",
        "tests": [],
        "extra_data": {"rubric": rubric.label(), "error": message},
    }
