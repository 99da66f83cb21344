"""grade's score: a verify report and a `Rubric` give 0-100, and where every point went.

Pure arithmetic on the per-kind counts of the report (``kinds``, docs/json.md), so the
same report and rubric give the same score on any machine. The formula (docs/grade.md
has a worked example):

Each case kind belongs to a group (`GROUP_OF`): generic, degenerate or unreachable. In
a reachable group g every check c of the rubric is the fraction f_gc in [0, 1] of what
was asked that the IK got right, counted only where it gave something to check:

    configurations  in-limit configurations returned / asked
    original        sampled joint vectors among the rows / asked
    rows            (1 - wrong rows / rows) x (poses given any row / poses)
    duplicates      (1 - duplicate rows / rows) x (poses given any row / poses)
    solved          poses given a row that reaches them / poses   (--solutions one)

so returning nothing earns nothing, half the configurations earn about half, and a
wrong row costs more than a missing one (it is both a missing configuration and a row
off the pose). A check with nothing asked in g drops out of g. Then, with the rubric's
weights w_c and W_g (each normalised over what has cases):

    f_g   = sum_c w_c f_gc / sum_c w_c     (minus noted cases / cases if notes count)
    R     = sum_g W_g f_g / sum_g W_g      over the reachable groups
    f_u   = (1 - unreachable poses given rows / unreachable poses) x R
    score = 100 x (sum_g W_g f_g + W_u f_u) / (sum of W over groups with cases)
            - min(max, per_call x calls that crashed, timed out or answered garbage)

at least 0, rounded to 0.01. "No solution" to an unreachable pose is worth what the IK
shows elsewhere (R): a do-nothing IK gets nothing for it. Each point lost is booked to a
cause (`Deduction`), so the reason can say "-30.0: 1,622 missing configurations".
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..verification.sampling import KINDS
from .rubric import CHECKS_ALL, CHECKS_ONE, GROUPS, Rubric

__all__ = ["COUNTS", "GROUP_OF", "Deduction", "Score", "group_counts", "score_help", "score_report"]

#: The group of each case kind of ``verification.sampling.KINDS``.
GROUP_OF = {
    "quadrant": "generic",
    "at limits": "generic",
    "near limits": "generic",
    "special values (0, +-pi/2)": "degenerate",
    "wrist singular": "degenerate",
    "wrist 1e-9 rad": "degenerate",
    "wrist 1e-6 rad": "degenerate",
    "shoulder singular": "degenerate",
    "shoulder 1e-9 m": "degenerate",
    "boundary": "degenerate",
    "boundary 1e-6": "degenerate",
    "wrist fold": "degenerate",
    "wrist fold 1e-6 rad": "degenerate",
    "beyond reach": "unreachable",
    "W on axis 1, unreachable": "unreachable",
    "orientation unreachable": "unreachable",
}
assert set(GROUP_OF) == set(KINDS), "every case kind needs a group"
#: The per-kind counts of verify's report that the score reads (docs/json.md, ``kinds``).
COUNTS = (
    "cases",
    "configurations",
    "configurations_found",
    "configurations_failed",
    "originals",
    "originals_found",
    "originals_failed",
    "poses",
    "poses_answered",
    "poses_solved",
    "poses_failed",
    "rows",
    "wrong_rows",
    "duplicate_rows",
    "unreachable",
    "unreachable_answered",
    "unanswered",
    "notes",
)
#: Causes of lost points, in the order of ties in the reason; (one, many) words of each.
_CAUSES = {
    "calls": ("call failed", "calls failed"),
    "wrong": ("wrong solution", "wrong solutions"),
    "missing": ("missing configuration", "missing configurations"),
    "original": ("original joint vector not found", "original joint vectors not found"),
    "unsolved": ("unsolved pose", "unsolved poses"),
    "empty": ("pose without a solution", "poses without a solution"),
    "duplicates": ("duplicate", "duplicates"),
    "unreachable": ("unreachable pose with solutions", "unreachable poses with solutions"),
    "rejections": ("unreachable pose rejected", "unreachable poses rejected"),
    "notes": ("note (counted by the rubric)", "notes (counted by the rubric)"),
}
_CALL_WORDS = (
    ("crashes", "crash", "crashes"),
    ("timeouts", "timeout", "timeouts"),
    ("invalid_outputs", "invalid output", "invalid outputs"),
)
#: Deductions smaller than this (points) are left out of the reason (kept in the JSON).
SHOWN_POINTS = 0.05


@dataclass(frozen=True)
class Deduction:
    """Points lost to one cause: ``cause`` (a key of `_CAUSES`), ``count`` (what it counts,
    e.g. missing configurations), ``points`` (> 0) and ``text`` ("1,622 missing ...")."""

    cause: str
    count: int
    points: float
    text: str

    def as_dict(self) -> dict:
        return {"cause": self.cause, "count": self.count, "points": round(self.points, 4)}


@dataclass(frozen=True)
class Score:
    """``score`` 0-100 (0.01), ``groups`` {group: fraction earned 0-1, None if no cases},
    ``deductions`` largest first, ``penalty`` points, the ``rubric`` label, ``parts``
    {check: (points earned, points available)} (`_parts`), ``reachable`` the reachable
    score R (0-1) that the unreachable group is credited at."""

    score: float
    groups: dict
    deductions: tuple
    penalty: float
    rubric: dict
    parts: dict = field(default_factory=dict)
    reachable: float = 0.0

    def detail(self) -> dict:
        """The JSON ``score_detail`` of docs/json.md."""
        return {
            "groups": {g: (None if f is None else round(f, 6)) for g, f in self.groups.items()},
            "deductions": [d.as_dict() for d in self.deductions],
            "penalty": round(self.penalty, 4),
        }

    def reason(self) -> str:
        """The deductions in words: ``"-30.0: 1,622 missing configurations; ..."``."""
        return "; ".join(
            f"-{d.points:.1f}: {d.text}" for d in self.deductions if d.points >= SHOWN_POINTS
        )


def group_counts(kinds: list[dict]) -> dict[str, dict]:
    """The per-kind counts of the report added up per group (groups without cases left out)."""
    out: dict[str, dict] = {}
    for row in kinds:
        if not row.get("cases"):
            continue
        acc = out.setdefault(GROUP_OF[row["kind"]], dict.fromkeys(COUNTS, 0))
        for key in COUNTS:
            acc[key] += int(row[key])
    return out


def _row_check(k: dict, bad: dict) -> tuple[float, dict]:
    """A row-quality check of the group counts ``k``: (1 - bad rows / rows) x (poses given
    any row / poses), and its loss per cause (shares of the check, adding up to 1 - it).
    ``bad`` {cause: rows}; a row bad twice (a wrong duplicate) is one row of ``rows``."""
    poses, rows = k["poses"], k["rows"]
    answered = k["poses_answered"] / poses
    empty = poses - k["poses_answered"] - k["poses_failed"]  # answered with no row
    lost = {"calls": k["poses_failed"] / poses, "empty": empty / poses}
    total = sum(bad.values())
    wasted = min(total, rows)
    for cause, n in bad.items():
        lost[cause] = answered * (wasted / rows) * (n / total) if total else 0.0
    return answered * (1.0 - wasted / rows if rows else 0.0), lost


def _asked_check(asked: int, got: int, failed: int, cause: str, wrong: float = 0.0):
    """A share of what was asked: (got - wrong) / asked, at least 0 (``wrong``: the cost of
    the wrong rows, in things asked); lost to failed calls (``failed`` of what was asked),
    to the wrong rows and to ``cause`` (the rest)."""
    wrong = min(wrong, got)
    lost = {"calls": failed / asked, cause: (asked - got - failed) / asked, "wrong": wrong / asked}
    return (got - wrong) / asked, lost


def _checks(k: dict, one: bool, wrong_cost: float) -> dict[str, tuple[float, dict]]:
    """Per check with something asked in the group counts ``k``: (fraction right,
    {cause: share of the check lost}); a wrong row costs ``wrong_cost`` configurations
    (solved poses with ``one``)."""
    out = {}
    wrong = wrong_cost * k["wrong_rows"]
    if k["poses"]:
        out["rows"] = _row_check(k, {"wrong": k["wrong_rows"]})
        if not one:  # a wrong row repeats nothing worth keeping: it counts here too
            bad = {"wrong": k["wrong_rows"], "duplicates": k["duplicate_rows"]}
            out["duplicates"] = _row_check(k, bad)
        else:
            counts = (k["poses"], k["poses_solved"], k["poses_failed"])
            out["solved"] = _asked_check(*counts, "unsolved", wrong)
    if k["configurations"] and not one:
        counts = (k["configurations"], k["configurations_found"], k["configurations_failed"])
        out["configurations"] = _asked_check(*counts, "missing", wrong)
    if k["originals"]:
        counts = (k["originals"], k["originals_found"], k["originals_failed"])
        out["original"] = _asked_check(*counts, "original")
    return out


@dataclass(frozen=True)
class _Group:
    """A reachable group's result: ``fraction`` f_g, ``lost`` {cause: share of the group},
    ``checks`` {check: (normalised weight, fraction)}, ``notes`` the share notes cut."""

    fraction: float
    lost: dict
    checks: dict
    notes: float


def _group(k: dict, weights: dict, rubric: Rubric) -> _Group | None:
    """What a reachable group (counts ``k``) earned and lost; None when nothing with a
    weight was asked in it."""
    one = "solved" in weights
    checks = {c: v for c, v in _checks(k, one, rubric.wrong_row_cost).items() if weights[c] > 0}
    total = sum(weights[c] for c in checks)
    if not total:
        return None
    f, lost, shares = 0.0, {}, {}
    for c, (fraction, parts) in checks.items():
        w = weights[c] / total
        f += w * fraction
        shares[c] = (w, fraction)
        for cause, part in parts.items():
            lost[cause] = lost.get(cause, 0.0) + w * part
    cut = min(f, k["notes"] / k["cases"]) if rubric.notes_count and k["notes"] else 0.0
    if cut:
        lost["notes"] = cut
    return _Group(f - cut, lost, shares, cut)


def _counts(groups: dict, totals: dict) -> dict[str, int]:
    """What each cause counts, over the groups (sums of the per-kind counts)."""

    u = groups.get("unreachable", {})
    rejected = u.get("unreachable", 0) - u.get("unreachable_answered", 0) - u.get("unanswered", 0)

    def total(*keys, sign=(1,)):
        return sum(sum(s * k.get(key, 0) for key, s in zip(keys, sign)) for k in groups.values())

    return {
        "calls": sum(int(totals.get(key, 0)) for key, _, _ in _CALL_WORDS),
        "wrong": total("wrong_rows"),
        "missing": total(
            "configurations", "configurations_found", "configurations_failed", sign=(1, -1, -1)
        ),
        "original": total("originals", "originals_found", "originals_failed", sign=(1, -1, -1)),
        "unsolved": total("poses", "poses_solved", "poses_failed", sign=(1, -1, -1)),
        "empty": total("poses", "poses_answered", "poses_failed", sign=(1, -1, -1)),
        "duplicates": total("duplicate_rows"),
        "unreachable": total("unreachable_answered"),
        "rejections": rejected,
        "notes": total("notes"),
    }


def _text(cause: str, count: int, totals: dict, R: float) -> str:
    """A deduction in words."""
    if cause == "calls":
        parts = [
            f"{totals[key]:,} {(one, many)[totals[key] != 1]}"
            for key, one, many in _CALL_WORDS
            if totals.get(key)
        ]
        return ", ".join(parts) or "calls failed"
    one, many = _CAUSES[cause]
    text = f"{count:,} {(one, many)[count != 1]}"
    return f"{text}, credited at {R:.0%} (the reachable score)" if cause == "rejections" else text


def score_report(obj: dict, rubric: Rubric) -> Score:
    """The `Score` of a verify report (or grade object) ``obj`` under ``rubric``.

    ``obj`` needs ``kinds`` with the counts of docs/json.md and ``totals``; an object
    without them (a submission that produced no report) scores 0, all of it booked to
    "calls"."""
    kinds, totals = obj.get("kinds"), obj.get("totals") or {}
    if not kinds or "poses" not in kinds[0]:
        lost = (Deduction("calls", 0, 100.0, str(obj.get("error", "no report"))),)
        return Score(0.0, dict.fromkeys(GROUPS), lost, 0.0, rubric.label())
    one = obj.get("solutions") == "one"
    weights = rubric.checks_one if one else rubric.checks
    groups = group_counts(kinds)
    results = {
        g: _group(groups[g], weights, rubric)
        for g in GROUPS
        if g in groups and g != "unreachable" and rubric.groups[g] > 0
    }
    reach = {g: rubric.groups[g] for g, r in results.items() if r is not None}
    R = (
        sum(w * results[g].fraction for g, w in reach.items()) / sum(reach.values())
        if reach
        else 0.0
    )
    present = dict(reach)
    unreachable = groups.get("unreachable", {}).get("unreachable", 0)
    if unreachable and rubric.groups["unreachable"] > 0:
        k = groups["unreachable"]
        answered, failed = k["unreachable_answered"] / unreachable, k["unanswered"] / unreachable
        rejected = max(0.0, 1.0 - answered - failed)
        lost = {"calls": failed, "unreachable": answered, "rejections": rejected * (1.0 - R)}
        results["unreachable"] = _Group(rejected * R, lost, {}, 0.0)
        present["unreachable"] = rubric.groups["unreachable"]
    scale = 100.0 / sum(present.values()) if present else 0.0
    raw = sum(scale * w * results[g].fraction for g, w in present.items())
    book: dict[str, float] = {}
    for g, w in present.items():
        for cause, share in results[g].lost.items():
            book[cause] = book.get(cause, 0.0) + scale * w * share
    counts = _counts(groups, totals)
    penalty = min(rubric.max_penalty, rubric.per_call * counts["calls"], raw)  # stops at 0
    book["calls"] = book.get("calls", 0.0) + penalty
    deductions = sorted(
        (
            Deduction(c, counts[c], p, _text(c, counts[c], totals, R))
            for c, p in book.items()
            if p > 1e-9
        ),
        key=lambda d: (-round(d.points, 6), list(_CAUSES).index(d.cause)),
    )
    fractions = {g: (results[g].fraction if g in present else None) for g in GROUPS}
    parts = _parts({g: (scale * w, results[g]) for g, w in present.items()}, penalty)
    value = round(max(0.0, raw - penalty), 2)
    return Score(value, fractions, tuple(deductions), penalty, rubric.label(), parts, R)


def _parts(groups: dict, penalty: float) -> dict[str, tuple[float, float]]:
    """Points {part: (earned, available)} per check (over the reachable groups), for the
    unreachable group, the counted notes and the penalty; they add up to the score
    (before rounding). ``groups`` {group: (its points of 100, _Group)}."""
    out: dict[str, list[float]] = {}
    for g, (points, r) in groups.items():
        if g == "unreachable":
            out["unreachable"] = [points * r.fraction, points]
            continue
        for c, (w, fraction) in r.checks.items():
            part = out.setdefault(c, [0.0, 0.0])
            part[0] += points * w * fraction
            part[1] += points * w
        if r.notes:
            out.setdefault("notes", [0.0, 0.0])[0] -= points * r.notes
    if penalty:
        out["penalty"] = [-penalty, 0.0]
    order = [*CHECKS_ALL, *CHECKS_ONE, "unreachable", "notes", "penalty"]
    return {k: (out[k][0], out[k][1]) for k in dict.fromkeys(order) if k in out}


def score_help(rubric: Rubric | None = None) -> str:
    """The scoring rule with the weights of ``rubric`` (default: the default rubric), for
    ``grade --help`` and the class page (docs/grade.md has the worked example)."""
    from .rubric import default_rubric

    r = rubric or default_rubric()
    g, c = r.groups, r.checks
    total = sum(g.values())
    rows = "(1 - wrong rows / rows) x poses given any row / poses"
    return "\n".join(
        [
            "Score (0-100; docs/grade.md works an example through). Per reachable case",
            "group (generic, degenerate) each check is the fraction right of what was asked,",
            "credited only where the IK gave something to check:",
            f"  configurations {c['configurations']:g}: (in-limit configurations returned"
            f" - {r.wrong_row_cost:g} x wrong rows) / asked",
            f"  original       {c['original']:g}: sampled joint vectors among the rows / asked",
            f"  rows           {c['rows']:g}: {rows}",
            f"  duplicates     {c['duplicates']:g}: the same with wrong + duplicate rows",
            "f_g: the weighted mean of its checks; R: the weighted mean of f_generic and",
            "f_degenerate; f_unreachable = the share of unreachable poses rejected x R;",
            f"score = 100 x ({g['generic']:g} f_generic + {g['degenerate']:g} f_degenerate"
            f" + {g['unreachable']:g} f_unreachable) / {total:g}",
            f"        - {r.per_call:g} per crash, timeout or invalid output (at most"
            f" {r.max_penalty:g}).",
            "The reason column says where the points went ('-24.7: 1,574 missing",
            "configurations'). Weights: the rubric (--rubric FILE; --show-rubric).",
        ]
    )
