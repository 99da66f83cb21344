"""The ``verify`` report as data: the dict of docs/json.md (strict JSON) built from ``Checks``."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..tolerances import DUPLICATE_TOL, SINGULAR_FAMILY_TOL
from .checks import (
    CHECKS,
    COUNTERS,
    NOTE_DOUBLE_ROOT,
    NOTE_HINTS,
    NOTE_NO_SOLUTION,
    NOTE_ORIGINAL,
    SOLVED_CHECK,
    Checks,
    joint_tolerance,
)
from .diagnosis import diagnose, joint_pattern, nearest_configurations
from .sampling import KINDS, Cases, wrist_singular_q5

__all__ = [
    "MAX_FAILURES_LISTED",
    "RUN_DEPENDENT_KEYS",
    "VerifyReport",
    "build_report",
    "call_time_us",
    "deterministic",
]

#: Failing cases spelled out in the report's ``failures`` (all of them go to ``failing_poses``).
MAX_FAILURES_LISTED = 100
#: Solutions listed per failing case (a hostile IK may return thousands).
MAX_SOLUTIONS_LISTED = 16
#: Bin edges (log10 of m or rad) of ``error_histogram``: rounding (1e-16) to 10, half
#: decades; an error below the first edge (0 too) or at/above the last has a bin of its own.
ERROR_BIN_EDGES_LOG10 = tuple(x / 2 for x in range(-32, 3))
#: The edges are the halves of these integers (``_bins`` counts on it).
_EDGE_HALVES = range(-32, 3)

#: Keys of the report that differ between two runs of the same command (wall times, the
#: per-call times): verify's JSON has them only with --timings, grade's never.
RUN_DEPENDENT_KEYS = ("timing", "call_time_us")


def deterministic(report: dict) -> dict:
    """The report without its run-dependent keys (``RUN_DEPENDENT_KEYS``): the same seed
    and options give the same dict."""
    return {k: v for k, v in report.items() if k not in RUN_DEPENDENT_KEYS}


# ---------------------------------------------------------------- the report


class VerifyReport(dict):
    """The report dict (JSON-ready), plus every failing pose for ``--save-failures``.

    ``failing_poses`` (F, 4, 4) SI and ``failing_notes`` (F,) str cover all failing
    cases, while the dict's ``failures`` lists the first ``MAX_FAILURES_LISTED``. The
    notes are written when first read (only ``--save-failures`` reads them: a failing
    run can have thousands).
    """

    failing_poses: np.ndarray
    _notes_of: Callable[[], list[str]]
    _notes: list[str] | None = None

    @property
    def failing_notes(self) -> list[str]:
        if self._notes is None:
            self._notes = self._notes_of()
        return self._notes


def _num(x) -> float | None:
    """A JSON number: None for NaN/inf (strict JSON)."""
    x = float(x)
    return x if math.isfinite(x) else None


def _vec(a) -> list:
    """A nested list of JSON numbers (None for NaN/inf): ``tolist`` (the same Python
    floats) where every value is finite, else element by element."""
    a = np.asarray(a, dtype=float)
    if a.ndim == 0:
        return _num(a)
    if np.isfinite(a).all():
        return a.tolist()
    return [_vec(x) for x in a]


def _median(a: np.ndarray) -> float:
    """``np.median`` of a non-empty 1-D float array, the same value: the middle one or two
    order statistics and their mean; NaN when one is NaN. Without ``np.median``'s NaN
    check, whose first call imports ``numpy.ma`` (~20 ms of every verify run's report);
    and by one partition at the upper middle (the lower one is then the largest value
    before it), as numpy's partition at several indices at once costs ten times as much
    on a report's 60,000 errors."""
    if np.isnan(a).any():
        return math.nan
    n = a.size
    part = np.partition(a, n // 2)
    upper = part[n // 2]
    if n % 2:
        return float(upper)
    return float(np.mean(np.array([part[: n // 2].max(), upper])))


def _median_of_sorted(s: np.ndarray) -> float:
    """``_median`` of ``s`` (n,), already sorted (NaN last, as ``np.sort`` puts it)."""
    n = s.size
    if np.isnan(s[-1]):
        return math.nan
    return float(np.mean(s[n // 2 - 1 : n // 2 + 1] if n % 2 == 0 else s[n // 2 : n // 2 + 1]))


def _percentile(a: np.ndarray, q: float) -> float:
    """``np.percentile(a, q)`` (its default, linear method) of a non-empty 1-D float array
    without NaN, the same value: the two neighbours of the virtual index ``(n - 1) q / 100``
    in the sorted values, blended as numpy's ``_lerp`` does (from the upper one when the
    weight is 0.5 or more). Without ``np.percentile``, whose first call imports
    ``numpy.ma`` (~15 ms of a verify run's report)."""
    return _percentile_of_sorted(np.sort(a), q)


def _percentile_of_sorted(s: np.ndarray, q: float) -> float:
    """``_percentile`` of ``s`` (n,), already sorted."""
    virtual = (s.size - 1) * (q / 100)
    below = math.floor(virtual)
    lo, hi = float(s[below]), float(s[min(below + 1, s.size - 1)])
    weight = virtual - below
    diff = hi - lo
    return hi - diff * (1 - weight) if weight >= 0.5 else lo + diff * weight


def _stats(e_t: np.ndarray, e_r: np.ndarray) -> dict:
    """max/median of translation (m) and rotation (rad) errors; None when empty or not finite."""
    out = {}
    for name, e in (("translation", e_t), ("rotation", e_r)):
        e = np.asarray(e, dtype=float)
        finite = _finite(e)
        bad = e.size == 0 or finite.size < e.size
        out[f"max_{name}_error"] = None if bad else float(e.max())
        out[f"median_{name}_error"] = _median(finite) if finite.size else None
    return out


def _finite(e: np.ndarray) -> np.ndarray:
    """The finite values of ``e`` (M,): ``e`` itself when all are (no copy: a report's
    60,000 errors are half a MB of fresh memory a copy, and the end of the run waits for
    its page faults)."""
    keep = np.isfinite(e)
    return e if keep.all() else e[keep]


def _where(sel: np.ndarray, a: np.ndarray) -> np.ndarray:
    """``a[sel]`` for ``sel`` (M,) bool, ``a`` itself when ``sel`` is all True (no copy)."""
    return a if sel.all() else a[sel]


def _histogram(e_t: np.ndarray, e_r: np.ndarray) -> dict:
    """Counts of the solutions' pose errors in the bins of `ERROR_BIN_EDGES_LOG10`.

    ``translation``/``rotation``: ``len(edges) + 1`` counts, the first below ``edges[0]``,
    the last at or above ``edges[-1]``; non-finite errors are counted apart.
    """
    edges = np.array(ERROR_BIN_EDGES_LOG10)
    out: dict = {"log10_edges": list(ERROR_BIN_EDGES_LOG10)}
    for name, e in (("translation", e_t), ("rotation", e_r)):
        e = np.asarray(e, dtype=float)
        finite = _finite(e)
        x = np.abs(finite)
        with np.errstate(divide="ignore"):  # an exact 0 goes to the first bin
            idx = _bins(np.log10(x, out=x))
        out[name] = np.bincount(idx, minlength=edges.size + 1).astype(int).tolist()
        out[f"{name}_not_finite"] = int(e.size - finite.size)
    return out


def _bins(x: np.ndarray) -> np.ndarray:
    """The bin of each ``x`` (M,) (log10 of an error, -inf for 0): how many edges of
    `ERROR_BIN_EDGES_LOG10` are <= it, as ``np.searchsorted(edges, x, side="right")``.

    The edges are h / 2 for the integers h of `_EDGE_HALVES`, so h / 2 <= x is
    h <= floor(2 x): the count is floor(2 x) - first h + 1, clipped to 0 .. len. Exact
    (2 x and its floor are), and a tenth of a binary search per value."""
    h = _EDGE_HALVES
    count = 2.0 * x  # (one scratch array, worked in place: fresh memory is slow to touch)
    np.floor(count, out=count)
    count += 1 - h.start
    return np.clip(count, 0, len(h), out=count).astype(np.intp)


def _kind_counts(cases: Cases, c: Checks) -> dict:
    """What grade's score weighs (docs/grade.md), per case (N,) int, summed per kind: counts
    of what was asked (whatever the call did) and of what the tested IK got right.

    ``configurations``/``configurations_found`` in-limit reference configurations to return
    and returned (those that rounding decides, a note, are left out of both); ``originals``/
    ``originals_found`` likewise for the sampled joint vector; ``poses``/``poses_answered``/
    ``poses_solved`` reachable poses that need a solution, got any row, got a row that
    reaches them; ``rows``, ``wrong_rows`` (reachable poses), ``duplicate_rows``;
    ``unreachable``/``unreachable_answered`` poses no joint vector reaches, and those given
    rows; ``unanswered`` calls that crashed, timed out or answered garbage, and
    ``configurations_failed``, ``originals_failed``, ``poses_failed`` what was asked of
    them; ``notes`` cases that rounding decides.
    """
    ok = c.status == "ok"
    okq = ok[:, None]
    # what rounding decides (a note, unless strict made it a failure) is neither asked nor
    # found: no credit for leaving it out, no loss either
    asked = c.expected & ~(c.noted_missing & ~c.missing)
    noted_original = (c.notes & (NOTE_ORIGINAL | NOTE_NO_SOLUTION)) != 0
    original = c.original_expected & ~(noted_original & ~c.original_missing)
    lost = c.missing | c.absent
    poses = c.required
    unreachable = ~cases.reachable
    per_case = {
        "configurations": asked.sum(axis=1),
        "configurations_found": (asked & okq & ~lost).sum(axis=1),
        "configurations_failed": (asked & ~okq).sum(axis=1),
        "originals": original,
        "originals_found": original & ok & ~c.original_missing & ~c.original_absent,
        "originals_failed": original & ~ok,
        "poses": poses,
        "poses_answered": poses & ok & (c.count > 0),
        "poses_solved": poses & c.solved,
        "poses_failed": poses & ~ok,
        "rows": np.where(ok, c.count, 0),
        "wrong_rows": c.wrong_count,
        "duplicate_rows": c.duplicates,
        "unreachable": unreachable,
        "unreachable_answered": unreachable & c.unreachable_with_solutions,
        "unanswered": ~ok,
        "notes": c.notes != 0,
    }
    return {k: np.asarray(v).astype(np.int64) for k, v in per_case.items()}


def _index_of(values: np.ndarray, names) -> np.ndarray:
    """The index in ``names`` of each of ``values`` (N,) str, -1 for none of them: (N,) int
    (a binary search of each case among the names, not a comparison per name)."""
    where = {name: i for i, name in enumerate(names)}  # (a name twice: its last index)
    values = np.asarray(values)
    if not where or not len(values):
        return np.full(len(values), -1)
    keys = np.array(sorted(where))  # by code point, as numpy compares str
    at = np.searchsorted(keys, values).clip(0, len(keys) - 1)  # (one binary search a case)
    index = np.array([where[k] for k in keys.tolist()])
    return np.where(keys[at] == values, index[at], -1)


def _per_index(index: np.ndarray, values, count: int) -> np.ndarray:
    """How many cases (``values`` None), or the sum of ``values`` (N,) bool or int, per
    ``index`` (N,) in 0..count-1 (``_index_of``; -1 counts nowhere): (count,) int."""
    weights = None if values is None else np.asarray(values, dtype=np.float64)  # exact ints
    return np.bincount(index + 1, weights=weights, minlength=count + 1)[1:].astype(np.int64)


def _check_rows(
    cases: Cases, c: Checks, one: bool = False, stats: dict | None = None
) -> list[dict]:
    """Rows of the checks table: cases, failures, error statistics. ``one``
    (``solutions="one"``): a ``SOLVED_CHECK`` row after the first, duplicates are not
    failures, and the rows of what is information there carry ``information`` counts.
    ``stats``: the ``_stats`` of the reachable cases' solutions (check 2's), when the
    caller has them."""
    ok = c.status == "ok"
    joint = ok & cases.reachable
    sol_reach = cases.reachable[c.owner] if len(c.owner) else np.zeros(0, bool)
    if stats is None:
        stats = _stats(c.translation_error[sol_reach], c.rotation_error[sol_reach])
    none = _stats(np.zeros(0), np.zeros(0))
    rows = [
        (CHECKS[0], len(ok), int((~ok).sum()), none),
        (
            CHECKS[1],
            int(joint.sum()),
            int(c.original_missing.sum()),
            _stats(
                c.original_error[joint & ~c.original_missing, 0],
                c.original_error[joint & ~c.original_missing, 1],
            ),
        ),
        (
            CHECKS[2],
            int(joint.sum()),
            int((c.wrong_count > 0).sum()),
            stats,
        ),
        (
            CHECKS[3],
            int((ok & ~cases.reachable).sum()),
            int(c.unreachable_with_solutions.sum()),
            none,
        ),
        (CHECKS[4], int(joint.sum()), int(c.missing.any(axis=1).sum()), none),
        (CHECKS[5], int(joint.sum()), int((c.duplicates > 0).sum()) * (not one), none),
    ]
    out = [{"check": name, "cases": int(k), "failures": int(f), **s} for name, k, f, s in rows]
    if one:
        row = {"check": SOLVED_CHECK, "cases": int((c.required & ok).sum())}
        out.insert(1, {**row, "failures": int(c.unsolved.sum()), **none})
        info = {
            CHECKS[1]: int(c.original_absent.sum()),
            CHECKS[4]: int(c.absent.any(axis=1).sum()),
            CHECKS[5]: int((c.duplicates > 0).sum()),
        }
        for r in out:
            if r["check"] in info:
                r["information"] = info[r["check"]]
    return out


def _problems(i: int, cases: Cases, c: Checks, ref, message: str) -> list[str]:
    """What went wrong on case i, in words."""
    if c.status[i] != "ok":
        if not message and c.nan_rows[i]:
            message = f"{c.nan_rows[i]} row(s) entirely NaN (empty slots; invalid with --strict)"
        return [f"{c.status[i]}: {message}" if message else c.status[i]]
    out = []
    if c.unreachable_with_solutions[i]:
        out.append(f"{c.count[i]} solution(s) for a pose no joint vector reaches")
    if c.original_missing[i]:
        how = f" (judged by {c.family[i]} family)" if c.family[i] else ""
        out.append("original joint vector not among the solutions" + how)
    if c.unsolved[i] and not c.count[i]:
        out.append("no solution for a pose an in-limit joint vector reaches")
    if c.wrong_count[i]:
        out.append(f"{c.wrong_count[i]} wrong solution(s) (FK off the pose beyond the tolerances)")
    for k in np.flatnonzero(c.missing[i]):
        name = str(ref.config[i][k]) if getattr(ref, "config", None) is not None else ""
        out.append(f"missing configuration {name}".rstrip())
    if c.duplicates[i]:
        out.append(f"{c.duplicates[i]} duplicate solution(s)")
    return out


def _failed_checks(i: int, c: Checks, one: bool) -> list[str]:
    """The rows of the checks table (``CHECKS``, ``SOLVED_CHECK``) that case i fails."""
    if c.status[i] != "ok":
        return [CHECKS[0]]
    failed = [
        (SOLVED_CHECK, one and c.unsolved[i]),
        (CHECKS[1], c.original_missing[i]),
        (CHECKS[2], c.wrong_count[i] > 0),
        (CHECKS[3], c.unreachable_with_solutions[i]),
        (CHECKS[4], c.missing[i].any()),
        (CHECKS[5], not one and c.duplicates[i] > 0),
    ]
    return [name for name, bad in failed if bad]


def _failure(
    i: int, cases: Cases, c: Checks, ref, outcome, starts: np.ndarray, q0, one: bool
) -> dict:
    m = slice(starts[i], starts[i] + c.count[i]) if c.status[i] == "ok" else slice(0, 0)
    shown = min(c.count[i], MAX_SOLUTIONS_LISTED) if c.status[i] == "ok" else 0
    sols = c.solutions[m][:shown]
    missing = [
        {"config": str(ref.config[i][k]), "q": _vec(ref.q[i][k])}
        for k in np.flatnonzero(c.missing[i])
    ]
    return {
        "case": int(i),
        "kind": str(cases.kind[i]),
        "signs": str(cases.signs[i]),
        "family": str(c.family[i]),
        "pose": _vec(cases.T[i]),
        "q": _vec(cases.q[i]) if cases.reachable[i] else None,
        **({"start": _vec(q0[i])} if q0 is not None else {}),
        "status": str(c.status[i]),
        "message": str(getattr(outcome, "message", "") or ""),
        "problems": _problems(i, cases, c, ref, str(getattr(outcome, "message", "") or "")),
        "checks": _failed_checks(i, c, one),
        "returned": int(c.count[i]),
        "solutions": _vec(sols),
        "translation_errors": _vec(c.translation_error[m][:shown]),
        "rotation_errors": _vec(c.rotation_error[m][:shown]),
        "wrong": [bool(w) for w in c.wrong[m][:shown]],
        "missing": missing,
    }


def _notes(cases: Cases, c: Checks, ref) -> list[dict]:
    """The cases that rounding decides and what the tested IK did there (``Checks.notes``),
    one entry per case and note, the first ``MAX_FAILURES_LISTED`` cases."""
    out = []
    for i in np.flatnonzero(c.notes)[:MAX_FAILURES_LISTED]:
        for bit, (what, hint) in NOTE_HINTS.items():
            if not c.notes[i] & bit:
                continue
            entry = {
                "case": int(i),
                "kind": str(cases.kind[i]),
                "signs": str(cases.signs[i]),
                "what": what,
                "hint": hint,
                "returned": int(c.count[i]),
            }
            if bit == NOTE_DOUBLE_ROOT:
                slots = np.flatnonzero(c.noted_missing[i])
                entry["configs"] = [str(ref.config[i][k]) for k in slots]
            out.append(entry)
    return out


def case_view(number: int, cases: Cases, c: Checks, ref, robot) -> dict:
    """The one case of a ``case`` run (``verify(..., case=N)``), side by side: its pose and
    original, every reference configuration (``returned``: the index of the row that
    matches it, -1 none) and every returned row with its nearest reference configuration
    and how each joint differs from it (``diagnosis.joint_pattern``)."""
    n_ref = np.flatnonzero(np.asarray(ref.valid[0], bool))
    rows = c.solutions[c.owner == 0] if len(c.owner) else np.zeros((0, robot.n))
    errors = np.flatnonzero(c.owner == 0) if len(c.owner) else np.zeros(0, int)
    ref_q = np.asarray(ref.q[0], float)
    nearest = nearest_configurations(
        rows, np.broadcast_to(ref_q, (len(rows), *ref_q.shape)),
        np.broadcast_to(np.asarray(ref.valid[0], bool), (len(rows), ref_q.shape[0])),
        robot.revolute,
    )
    returned = []
    match = {}
    for r, (q, k) in enumerate(zip(rows, nearest)):
        pattern = joint_pattern(q, ref_q[k], robot.revolute) if k >= 0 else []
        if k >= 0 and set(pattern) == {"same"}:
            match.setdefault(int(k), r)
        m = errors[r]
        returned.append(
            {
                "q": _vec(q),
                "translation_error": _num(c.translation_error[m]),
                "rotation_error": _num(c.rotation_error[m]),
                "wrong": bool(c.wrong[m]),
                "nearest": str(ref.config[0][k]) if k >= 0 else "",
                "pattern": pattern,
            }
        )
    reference = [
        {
            "config": str(ref.config[0][k]),
            "q": _vec(ref_q[k]),
            "within_limits": bool(ref.within_limits[0][k]),
            "missing": bool(c.missing[0][k]),
            "returned": match.get(int(k), -1),
        }
        for k in n_ref
    ]
    return {
        "case": int(number),
        "kind": str(cases.kind[0]),
        "signs": str(cases.signs[0]),
        "pose": _vec(cases.T[0]),
        "q": _vec(cases.q[0]) if cases.reachable[0] else None,
        "status": str(c.status[0]),
        "failed": bool(c.failed[0]),
        "reference": reference,
        "returned": returned,
    }


def call_time_us(outcomes) -> dict:
    """Per-call time of the tested code over the answered calls (status ok), in µs:
    ``calls``, ``median``, ``p95``, ``max`` (None when no call answered). Run-dependent:
    never part of the deterministic report (``grading.results.RUN_DEPENDENT``)."""
    us = np.array([o.seconds for o in outcomes if o.status == "ok"], dtype=float) * 1e6
    if not us.size:
        return {"calls": 0, "median": None, "p95": None, "max": None}
    s = np.sort(us)  # (the median and the p95 of one sort)
    return {
        "calls": int(us.size),
        "median": _median_of_sorted(s),
        "p95": _percentile_of_sorted(s, 95),
        "max": float(us.max()),
    }


def _rate(solved: int, required: int) -> float | None:
    """Percent (0-100), None when nothing was required."""
    return 100.0 * solved / required if required else None


def _success(c: Checks, sel: np.ndarray) -> dict:
    """``required``, ``solved`` and ``success_rate`` (percent) of the cases ``sel`` (N,)."""
    req = sel & c.required
    solved = int((req & c.solved).sum())
    return {
        "required": int(req.sum()),
        "solved": solved,
        "success_rate": _rate(solved, int(req.sum())),
    }


def _chosen(c: Checks, ref) -> dict:
    """How often the IK chose each configuration (the reference's name of the slot its first
    reaching row matches; "unmatched" for a reaching row matching none), sorted by name."""
    names = {}
    for i in np.flatnonzero(c.solved):
        k = int(c.chosen[i])
        name = str(ref.config[i][k]) if k >= 0 else "unmatched"
        names[name] = names.get(name, 0) + 1
    return dict(sorted(names.items()))


def _output_summary(summary) -> dict:
    return {"bytes": int(getattr(summary, "bytes", 0)), "head": str(getattr(summary, "head", ""))}


def build_report(
    robot,
    cases: Cases,
    ref,
    run,
    checks: Checks,
    *,
    samples,
    seed,
    tol_translation,
    tol_rotation,
    timing: dict,
    strict: bool = False,
    solutions: str = "all",
    start=None,
    starts: np.ndarray | None = None,
    min_success: float = 100.0,
    call_time: dict | None = None,
    case: int | None = None,
) -> VerifyReport:
    """The report dict of docs/json.md with ikcheck's extensions (strict-JSON values only).

    ``solutions`` "all" | "one" (``checks.run_checks``); ``start`` the ``starts.Start``
    and ``starts`` (N, n) the start configurations given to the IK; ``min_success``
    (percent) the success rate a "one" run needs to pass; ``call_time`` the
    ``call_time_us`` dict (run-dependent); ``case`` the number N of a run of case N alone
    (the report's ``case`` object, ``case_view``; failures keep their number N).
    """
    from .. import __version__

    c = checks
    one = solutions == "one"
    totals = c.totals(cases, solutions)
    sol_reach = cases.reachable[c.owner] if len(c.owner) else np.zeros(0, bool)
    e_t, e_r = _where(sol_reach, c.translation_error), _where(sol_reach, c.rotation_error)
    stats = _stats(e_t, e_r)
    quadrant = np.where(cases.reachable, _index_of(cases.signs, cases.allowed), -1)
    counts = _per_index(quadrant, None, len(cases.allowed))
    failed = _per_index(quadrant, c.failed, len(cases.allowed))
    quadrants = []
    for i, signs in enumerate(cases.allowed):
        quadrants.append({"signs": signs, "cases": int(counts[i]), "failures": int(failed[i])})
        if one:
            quadrants[-1].update(_success(c, quadrant == i))
    kind = _index_of(cases.kind, KINDS)
    sums = {
        "cases": _per_index(kind, None, len(KINDS)),
        "failures": _per_index(kind, c.failed, len(KINDS)),
        **{k: _per_index(kind, v, len(KINDS)) for k, v in _kind_counts(cases, c).items()},
    }
    kinds = []
    for i, name in enumerate(KINDS):
        kinds.append({"kind": name, **{k: int(v[i]) for k, v in sums.items()}})
        if one:
            kinds[-1].update(_success(c, kind == i))
    starts_at = np.concatenate([[0], np.cumsum(c.count)[:-1]]).astype(int)
    failing = np.flatnonzero(c.failed)
    outcomes = run.outcomes
    failures = [
        _failure(int(i), cases, c, ref, outcomes[i], starts_at, starts, one)
        for i in failing[:MAX_FAILURES_LISTED]
    ]
    jtol = joint_tolerance(robot, tol_translation, tol_rotation)
    passed = all(totals[k] == 0 for k in COUNTERS)
    extra: dict = {}
    if one:
        success = _success(c, np.ones(len(cases), dtype=bool))
        rate = success["success_rate"]
        success.update(
            min_success=float(min_success),
            passed=rate is None or rate >= min_success,
        )
        passed = passed and success["passed"]
        extra = {
            "success": success,
            "information": c.information(),
            "chosen_configurations": _chosen(c, ref),
        }
    report = VerifyReport(
        robot=robot.name,
        passed=passed,
        strict=bool(strict),
        solutions=solutions,
        start=start.as_dict() if start is not None else None,
        **extra,
        seed=int(seed),
        tolerances={
            "translation": float(tol_translation),
            "rotation": float(tol_rotation),
            "joint": _vec(jtol),
            "duplicate": DUPLICATE_TOL,
            "singular_family": SINGULAR_FAMILY_TOL,
        },
        totals=totals,
        **(
            {"stopped_early": dict(run.stopped_early)}
            if getattr(run, "stopped_early", None)
            else {}
        ),
        max_translation_error=stats["max_translation_error"],
        max_rotation_error=stats["max_rotation_error"],
        median_translation_error=stats["median_translation_error"],
        median_rotation_error=stats["median_rotation_error"],
        error_histogram=_histogram(e_t, e_r),
        quadrants=quadrants,
        coverage={
            "quadrants": 2**robot.n,
            "allowed": len(cases.allowed),
            "covered": sum(q["cases"] > 0 for q in quadrants),
            "excluded": list(cases.excluded),
            "samples_per_quadrant": int(samples),
        },
        kinds=kinds,
        checks=_check_rows(cases, c, one, stats),
        wrist_singular_q5=_vec(wrist_singular_q5(robot)),
        failing_cases=int(failing.size),
        failures=failures,
        diagnosis=diagnose(robot, cases, ref, c, outcomes),
        notes=_notes(cases, c, ref),
        tested_output={
            "stdout": _output_summary(run.stdout),
            "stderr": _output_summary(run.stderr),
            "restarts": int(getattr(run, "restarts", 0)),
        },
        ikcheck_version=__version__,
        timing=timing,
        call_time_us=call_time if call_time is not None else call_time_us(outcomes),
    )
    if case is not None:
        report["case"] = case_view(case, cases, c, ref, robot)
        for f in report["failures"]:
            f["case"] = int(case)
        for n in report["notes"]:
            n["case"] = int(case)
    report.failing_poses = cases.T[failing]
    report._notes_of = lambda: _failing_notes(robot, cases, c, ref, outcomes, failing, case)
    return report


def _failing_notes(robot, cases: Cases, c: Checks, ref, outcomes, failing, case) -> list[str]:
    """``VerifyReport.failing_notes``: one line per failing case (``failing`` (F,) int),
    what went wrong and its original joint vector in the robot file's units."""
    return [
        f"case {i if case is None else case}"
        f" ({cases.kind[i]}{', ' + cases.signs[i] if cases.signs[i] else ''}): "
        + "; ".join(
            _problems(int(i), cases, c, ref, str(getattr(outcomes[i], "message", "") or ""))
        )
        + (
            f"\nexpected q [{robot.angle_unit}] = "
            + ", ".join(repr(float(v)) for v in robot.to_file_units(cases.q[i]))
            if cases.reachable[i]
            else ""
        )
        for i in failing
    ]
