"""From the checks of one run, the most likely defect of the tested IK, with its evidence.

The counters say what went wrong (``wrong_solutions 672``); the diagnosis says where to
look. From ``Checks`` and the reference solutions it derives:

- **configurations**: per reference configuration name (``front up flip``, or the UR's
  ``right elbow-up wrist-down``), how often it was required, missing, and the nearest
  configuration of a wrong row;
- **wrong rows**: each wrong row's nearest reference configuration (the most joints equal
  within ``SAME_TOL``, then the smallest distance), and how each joint differs from it:
  ``same``, ``pi`` (off by pi), ``sign`` (the negated value) or ``other``; summarised per
  joint over the run ("in 98 % of wrong rows q1 differs by pi");
- **missing words**: the words of the missing configurations' names they share ("flip");
- **signs**: a joint whose sign the failures share while the rest of the run does not
  ("all wrong rows have q5 < 0", "all cases missing the original have q3 < 0");
- **kinds**: a case kind the failures concentrate on ("wrist singular");
- **calls**: for crashes, timeouts and invalid outputs, the most common message (the
  exception with its innermost file:line) and its count;

and a one-paragraph ``headline`` naming the most likely defect with that evidence, plus
``summary``, its gist in a few words (grade's reason carries it). Everything is plain
JSON and depends on the seed only, like the rest of the report.
"""

from __future__ import annotations

import re
from collections import Counter

import numpy as np

from ..model.angles import wrap_angle

__all__ = ["diagnose", "joint_pattern", "joint_patterns", "nearest_configurations"]

#: Two joint values (rad or m) this close are the same for the diagnosis: a formula error
#: moves a joint by far more, while joints recomputed from a right value stay within
#: rounding (1e-12) of the reference's.
SAME_TOL = 1e-4
#: A share of the failures (fraction) at or above which they "concentrate" on a sign, a
#: word of a configuration name or a case kind ...
CONCENTRATED = 0.95
#: ... when the same share over the run (the rows returned, the configurations required,
#: the cases) stays below this: else it is the run's own make-up, not the defect's.
BACKGROUND = 0.8
#: Entries kept in the lists of the diagnosis (messages, patterns).
LISTED = 5
#: Wrong rows diagnosed at once (the nearest configuration's arrays are rows x K x n).
DIAGNOSED_AT_ONCE = 1 << 14
#: A sign pattern must be unlikely by chance: the background share to the power of the
#: number of failures sharing the sign at most this (8 of 8 at a background of 1/2; 3 at
#: q5 = 0 exactly, which few cases have).
CHANCE = 0.01

#: What each per-joint difference suggests, in the headline.
_CAUSE = {
    ("q1", "pi"): "q1 is off by pi: atan(y / x) where atan2(y, x) belongs, or a shoulder"
    " branch shifted by pi",
    "pi": "{joint} is off by pi: a quadrant lost (atan instead of atan2, or arccos where the"
    " sign matters)",
    "sign": "{joint} has the wrong sign: a lost minus sign, or arccos/arcsin where a signed"
    " angle belongs",
}
#: How a per-joint difference reads after the joint's name.
_BY_WORDS = {"pi": "differs by pi", "sign": "has its sign flipped", "other": "differs"}
#: The sign classes of a joint value (rad or m), 0 within ``SAME_TOL`` (q5 = 0 exactly).
_SIGNS = (
    ("< 0", lambda x: x < -SAME_TOL),
    ("= 0", lambda x: np.abs(x) <= SAME_TOL),
    ("> 0", lambda x: x > SAME_TOL),
)


def _names(robot) -> list[str]:
    return [f"q{j + 1}" for j in range(robot.n)]


def _pct(part, whole) -> float:
    """``part`` of ``whole`` in percent, one decimal; 0 when ``whole`` is 0."""
    return round(100.0 * part / whole, 1) if whole else 0.0


def _signed_diff(a, b, revolute: np.ndarray) -> np.ndarray:
    """``a - b`` per joint, revolute joints wrapped to (-pi, pi]; broadcasts, last axis n."""
    d = np.asarray(a, float) - np.asarray(b, float)
    return np.where(revolute, wrap_angle(d), d)


#: The classes of `joint_pattern`, by their codes in `joint_patterns`.
PATTERN_WORDS = ("same", "pi", "sign", "other")


def joint_pattern(row, ref, revolute: np.ndarray) -> list[str]:
    """How each joint of ``row`` (n,) differs from ``ref`` (n,): ``same``, ``pi``, ``sign``
    or ``other`` (rad or m; revolute compared modulo 2 pi). ``sign``: the negated value
    (not where the reference's value is ~0 or ~pi, which negating leaves as it is)."""
    codes = joint_patterns(np.asarray(row, float)[None], np.asarray(ref, float)[None], revolute)
    return [PATTERN_WORDS[k] for k in codes[0].tolist()]


def joint_patterns(rows, refs, revolute: np.ndarray) -> np.ndarray:
    """`joint_pattern` of each of ``rows`` (M, n) against its ``refs`` (M, n): codes (M, n)
    int into `PATTERN_WORDS`, the first class that holds in that order. Element-wise
    arithmetic only, so a row's codes do not depend on the rows beside it."""
    refs = np.asarray(refs, float)
    d = np.abs(_signed_diff(rows, refs, revolute))
    negated = np.abs(_signed_diff(rows, -refs, revolute))
    trivial = np.abs(_signed_diff(refs, -refs, revolute)) <= SAME_TOL
    same = d <= SAME_TOL
    pi = np.asarray(revolute, bool) & (np.abs(d - np.pi) <= SAME_TOL)
    sign = (negated <= SAME_TOL) & ~trivial
    return np.select([same, pi, sign], [0, 1, 2], 3)


def nearest_configurations(rows, ref_q, ref_valid, revolute) -> np.ndarray:
    """For each row (M, n), the reference slot (M,) int it is nearest to, -1 without one.

    ``ref_q`` (M, K, n) the reference configurations of each row's pose (in limits or
    not: a wrong row may stand for an out-of-limit one), ``ref_valid`` (M, K) bool.
    Nearest: the most joints equal within ``SAME_TOL``, then the smallest sum of joint
    differences (rad or m)."""
    rows = np.asarray(rows, float)
    if not len(rows) or ref_q.shape[1] == 0:
        return np.full(len(rows), -1)
    with np.errstate(invalid="ignore"):
        d = np.abs(_signed_diff(rows[:, None, :], ref_q, revolute))  # (M, K, n)
        equal = (d <= SAME_TOL).sum(axis=2)
        cost = np.where(ref_valid, -1e3 * equal + np.nan_to_num(d, nan=1e3).sum(axis=2), np.inf)
    best = np.argmin(cost, axis=1)
    return np.where(np.isfinite(cost[np.arange(len(rows)), best]), best, -1)


# ---------------------------------------------------------------- the parts


def _wrong_rows(robot, cases, ref, c):
    """The wrong rows of reachable poses: (summary dict, their indices in ``c.solutions``,
    the nearest reference slot of each)."""
    reach = cases.reachable[c.owner] if len(c.owner) else np.zeros(0, bool)
    idx = np.flatnonzero(c.wrong & reach)
    out: dict = {"count": int(len(idx)), "joints": [], "patterns": []}
    if not len(idx):
        return out, idx, np.zeros(0, int)
    owner = c.owner[idx]
    ref_q, ref_valid = np.asarray(ref.q, float), np.asarray(ref.valid, bool)
    slot, codes = np.empty(len(idx), int), []
    # by parts: an IK answering thousands of wrong rows a pose would need (rows, K, n)
    # arrays at once (GBs); each row's slot and codes depend on that row alone
    for start in range(0, len(idx), DIAGNOSED_AT_ONCE):
        part = slice(start, start + DIAGNOSED_AT_ONCE)
        rows, own = c.solutions[idx[part]], owner[part]
        got = slot[part] = nearest_configurations(rows, ref_q[own], ref_valid[own], robot.revolute)
        near = got >= 0
        codes.append(
            joint_patterns(rows[near], ref_q[own[near], got[near]], robot.revolute).astype(np.int8)
        )
    codes = np.concatenate(codes)
    names = _names(robot)
    near = np.flatnonzero(slot >= 0)
    patterns = _pattern_counts(codes, names)
    matched = len(near)
    for j in range(len(names)):
        counts = dict(zip(PATTERN_WORDS, np.bincount(codes[:, j], minlength=4).tolist()))
        differs = matched - counts["same"]
        if not differs:
            continue
        by = max(("pi", "sign", "other"), key=lambda w: counts[w])
        out["joints"].append(
            {
                "joint": names[j],
                "differs": int(differs),
                "percent": _pct(differs, matched),
                "by": by,
                "by_percent": _pct(counts[by], matched),
            }
        )
    out["patterns"] = [
        {"pattern": p or "none beyond 1e-4", "rows": int(n), "percent": _pct(n, matched)}
        for p, n in patterns.most_common(LISTED)
    ]
    return out, idx, slot


def _pattern_counts(codes: np.ndarray, names: list[str]) -> Counter:
    """Rows of ``codes`` (M, n) (`joint_patterns`) per pattern: "q1 pi, q4 sign" (the
    joints that are not ``same``), counted in the order of first appearance (which
    ``most_common`` keeps among equal counts), as counting row by row would."""
    keys = codes @ (4 ** np.arange(codes.shape[1]))  # one integer per distinct row
    _, first, count = np.unique(keys, return_index=True, return_counts=True)
    patterns: Counter = Counter()
    for k in np.argsort(first, kind="stable"):
        row = codes[first[k]].tolist()
        text = ", ".join(f"{names[j]} {PATTERN_WORDS[w]}" for j, w in enumerate(row) if w)
        patterns[text] = int(count[k])
    return patterns


def _config_names(a: np.ndarray) -> list[str]:
    """The configuration names ``a`` (K,) as a list of str (``tolist`` alone for a str
    array, a tenth of a verify report's time with ``str`` per name)."""
    return a.tolist() if a.dtype.kind == "U" else list(map(str, a.tolist()))


def _configurations(c, config, wrong_idx, wrong_slot) -> list[dict]:
    """Per configuration name with a failure: required, missing, and how many wrong rows it
    is the nearest configuration of; most failures first."""
    config = np.asarray(config)
    missing = Counter(_config_names(config[np.asarray(c.missing, bool)]))
    wrong_idx, wrong_slot = np.asarray(wrong_idx, int), np.asarray(wrong_slot, int)
    near = wrong_slot >= 0
    wrong = Counter(_config_names(config[c.owner[wrong_idx[near]], wrong_slot[near]]))
    if not missing and not wrong:
        return []
    required = Counter(_config_names(config[np.asarray(c.required_slots, bool)]))
    names = sorted(set(missing) | set(wrong), key=lambda n: (-(missing[n] + wrong[n]), n))
    return [
        {
            "config": n,
            "required": int(required[n]),
            "missing": int(missing[n]),
            "wrong": int(wrong[n]),
        }
        for n in names
    ]


def _shared_words(names: list[str], background: list[str]) -> list[dict]:
    """Words at one position of the names (split on spaces) that nearly all ``names``
    share while ``background`` (every required configuration's name) does not."""
    if not names:
        return []
    # A run has few distinct names among tens of thousands of rows: each distinct name is
    # split once and weighed by its count (the same counts, ties in the same first-seen
    # order as counting row by row).
    split = [(n.split(), k) for n, k in Counter(names).items()]
    back = [(b.split(), k) for b, k in Counter(background).items()]
    out = []
    for pos in range(min(len(s) for s, _ in split)):
        words: Counter = Counter()
        for s, k in split:
            words[s[pos]] += k
        word, count = words.most_common(1)[0]
        base = sum(k for b, k in back if len(b) > pos)
        same = sum(k for b, k in back if len(b) > pos and b[pos] == word)
        base_share = same / base if base else 1.0
        if count / len(names) >= CONCENTRATED and base_share < BACKGROUND:
            out.append({"word": word, "percent": _pct(count, len(names))})
    return out


def _sign_shares(robot, values, pick) -> tuple[int, np.ndarray]:
    """(rows, shares (n, 3)): how many rows ``values[pick]`` has ((M, n), ``pick`` an index
    array or bool mask), and per joint the share of them in each class of `_SIGNS`,
    revolute values wrapped to (-pi, pi] first. Counted by parts, so that the rows are
    never copied whole (an IK may answer millions)."""
    idx = np.flatnonzero(pick) if np.asarray(pick).dtype == bool else np.asarray(pick, int)
    hits = np.zeros((robot.n, len(_SIGNS)))
    for start in range(0, len(idx), DIAGNOSED_AT_ONCE):
        part = values[idx[start : start + DIAGNOSED_AT_ONCE]]
        v = np.where(robot.revolute, wrap_angle(part), part)
        for k, (_, test) in enumerate(_SIGNS):
            hits[:, k] += test(v).sum(axis=0)
    return len(idx), hits / len(idx) if len(idx) else hits


def _sign_patterns(robot, values, pick, background, back_pick, what: str) -> list[dict]:
    """Joints whose sign nearly all of the rows ``values[pick]`` (M, n) share while the
    rows ``background[back_pick]`` (B, n) do not: ``{"joint", "sign": "< 0" | "= 0" | "> 0",
    "percent", "of", "what"}`` (see `_sign_shares`); a pattern that chance gives too often
    (``CHANCE``) is none."""
    count, shares = _sign_shares(robot, values, pick)
    if count < 3:
        return []
    base_count, bases = _sign_shares(robot, background, back_pick)
    out = []
    for j, name in enumerate(_names(robot)):
        for k, (sign, _) in enumerate(_SIGNS):
            share = float(shares[j, k])
            base = float(bases[j, k]) if base_count else 1.0
            likely = base ** (share * count) > CHANCE
            if share >= CONCENTRATED and base < BACKGROUND and not likely:
                out.append(
                    {
                        "joint": name,
                        "sign": sign,
                        "percent": _pct(share, 1.0),
                        "of": count,
                        "what": what,
                    }
                )
    return out


def _kind_concentration(cases, sel: np.ndarray, what: str) -> list[dict]:
    """The case kind nearly all of the cases ``sel`` (N,) bool share while the run's cases
    do not: ``[{"kind", "percent", "of", "what"}]`` or []."""
    n = int(sel.sum())
    if n < 2:
        return []
    kind, count = Counter(cases.kind[sel].tolist()).most_common(1)[0]
    if count / n >= CONCENTRATED and float(np.mean(cases.kind == kind)) < BACKGROUND:
        return [{"kind": str(kind), "percent": _pct(count, n), "of": n, "what": what}]
    return []


#: A frame line of a crash message: ``  at file.py:12 in function``.
_FRAME = re.compile(r"^\s*at (\S+:\d+)(?: in (\S+))?\s*$")


def _call_messages(c, outcomes) -> dict:
    """Per failed status (crash, timeout, invalid): the most common messages, as
    ``{"message", "where", "count"}``: the first line with its numbers made generic, and
    for a crash the innermost ``file:line in function`` of the tested code's traceback."""
    out = {}
    for status in ("crash", "timeout", "invalid"):
        sel = np.flatnonzero(c.status == status)
        if not len(sel):
            continue
        counts: Counter = Counter()
        for i in sel:
            text = str(getattr(outcomes[i], "message", "") or status)
            lines = text.strip().splitlines() or [status]
            frames = [m for m in map(_FRAME.match, lines[1:]) if m]
            where = ""
            if frames:
                last = frames[-1]
                where = last.group(1) + (f" in {last.group(2)}" if last.group(2) else "")
            counts[(re.sub(r"\d+(\.\d+)?", "N", lines[0].strip())[:200], where)] += 1
        out[status] = [
            {"message": m, "where": w, "count": int(n)} for (m, w), n in counts.most_common(LISTED)
        ]
    return out


# ---------------------------------------------------------------- the headline


def _call_findings(c, calls, signs, kinds) -> list:
    N = len(c.status)
    found = []
    for status, label in (
        ("crash", "crashed"),
        ("timeout", "timed out"),
        ("invalid", "returned an invalid output"),
    ):
        top = calls.get(status)
        if not top:
            continue
        n = int(np.count_nonzero(c.status == status))
        m = top[0]
        where = f" at {m['where']}" if m["where"] else ""
        text = f"{n} of {N} calls {label}; most often `{m['message']}`{where} ({m['count']} times)."
        evidence = _evidence(signs, kinds, ("failing cases",)) if n < N else ""
        at = [f"{s['joint']} {s['sign']}" for s in signs if s["what"] == "failing cases"]
        summary = f"{m['message']}{where}" + (f", failing where {at[0]}" if at and n < N else "")
        found.append((n, 0, text + evidence, summary))
    return found


def _missing_finding(c, missing_words, signs, kinds, configs, has_wrong):
    only = (c.missing.any(axis=1) | c.original_missing) & ~has_wrong & (c.status == "ok")
    if not only.any():
        return []
    n_missing = int(c.missing.sum())
    if missing_words:
        words = " ".join(w["word"] for w in missing_words)
        share = min(w["percent"] for w in missing_words)
        text = (
            f"{n_missing} configurations missing, {share:g} % of them '{words}': that branch"
            " is never (or rarely) returned."
        )
        summary = f"the '{words}' configurations are not returned ({share:g} % of the missing)"
    elif n_missing:
        top = ", ".join(f"{k['config']} {k['missing']}" for k in configs[:3] if k["missing"])
        text = f"{n_missing} configurations missing (most: {top})."
        summary = f"{n_missing} configurations missing"
    else:
        summary = f"{int(c.original_missing.sum())} originals not among the solutions"
        text = summary + "."
    evidence = _evidence(signs, kinds, ("cases missing the original", "failing cases"))
    return [(int(only.sum()), 2, text + evidence, summary)]


def _findings(cases, c, calls, wrong, missing_words, signs, kinds, configs) -> list:
    """Candidate findings ``(failing cases explained, priority, text, summary)``, the most
    failing cases explained first."""
    found = _call_findings(c, calls, signs, kinds)
    has_wrong = c.wrong_count > 0
    if wrong["count"]:
        text, summary = _wrong_text(wrong, signs)
        evidence = _evidence(signs, kinds, ("wrong rows", "failing cases"))
        found.append((int(has_wrong.sum()), 1, text + evidence, summary))
    found += _missing_finding(c, missing_words, signs, kinds, configs, has_wrong)
    if c.unreachable_with_solutions.any():
        n = int(c.unreachable_with_solutions.sum())
        kinds_u = Counter(cases.kind[c.unreachable_with_solutions].tolist())
        where = ", ".join(f"{k} {v}" for k, v in kinds_u.most_common())
        text = (
            f"{n} poses that no joint vector reaches got solutions ({where}): the reach test"
            " is missing, e.g. a cosine clamped to [-1, 1] instead of tested."
        )
        found.append((n, 3, text, "no reach test (a clamped cosine?)"))
    dup = c.duplicates > 0
    if dup.any():
        n = int(c.duplicates.sum())
        share = _pct(int(dup.sum()), int(np.count_nonzero(c.status == "ok")))
        text = (
            f"{n} duplicate rows in {int(dup.sum())} cases ({share:g} % of the answered"
            " ones): the same joint vector is returned twice, e.g. a branch added twice."
        )
        found.append((int(dup.sum()), 4, text, "rows returned twice"))
    return sorted(found, key=lambda f: (-f[0], f[1]))


def _wrong_text(wrong: dict, signs: list[dict]) -> tuple[str, str]:
    """The headline and summary of the wrong rows: the joint whose difference from the
    nearest reference configuration is the most consistent (off by pi, sign flipped),
    else the joint whose negative (or zero) values the failing cases share."""
    n = wrong["count"]
    joints = wrong["joints"]
    structured = [j for j in joints if j["by"] in ("pi", "sign") and j["by_percent"] >= 50]
    case_signs = [s for s in signs if s["what"] == "failing cases" and s["sign"] != "> 0"]
    # q1 before later joints on ties: their values follow from it
    best = max(structured, key=lambda j: (j["by_percent"], -int(j["joint"][1:])), default=None)
    if best is not None and (best["by_percent"] >= 90 or not case_signs):
        j = best
        cause = _CAUSE.get((j["joint"], j["by"])) or _CAUSE[j["by"]].format(joint=j["joint"])
        words = _BY_WORDS[j["by"]]
        text = (
            f"{n} wrong solutions: in {j['by_percent']:g} % of them {j['joint']} {words}"
            f" (against the nearest reference configuration). Likely: {cause}."
        )
        return text, f"{j['joint']} {words} in {j['by_percent']:g} % of wrong rows"
    if case_signs:
        s = case_signs[0]
        seen = [j for j in joints if j["joint"] == s["joint"] and j["by"] in ("pi", "sign")]
        also = (
            f" ({s['joint']} {_BY_WORDS[seen[0]['by']]} in {seen[0]['by_percent']:g} % of them)"
            if seen
            else ""
        )
        text = (
            f"{n} wrong solutions, only where {s['joint']} {s['sign']}{also}. Likely: the"
            f" formula of {s['joint']} loses its sign there (arccos or atan where a signed"
            " atan2 belongs), and the joints computed from it follow."
        )
        return text, f"wrong rows only where {s['joint']} {s['sign']}"
    if joints:
        j = max(joints, key=lambda j: (j["percent"], -int(j["joint"][1:])))
        text = (
            f"{n} wrong solutions: {j['joint']} differs in {j['percent']:g} % of them"
            " (against the nearest reference configuration)."
        )
        return text, f"{j['joint']} differs in {j['percent']:g} % of wrong rows"
    return f"{n} wrong solutions (FK off the pose).", f"{n} wrong solutions"


def _evidence(signs, kinds, whats) -> str:
    """" Evidence: ..." from the sign and kind concentrations of the groups ``whats``."""
    parts = []
    for s in signs:
        if s["what"] in whats:
            whole = s["percent"] >= 100
            share = f"all {s['of']}" if whole else f"{s['percent']:g} % of the {s['of']}"
            parts.append(f"{share} {s['what']} have {s['joint']} {s['sign']}")
    for k in kinds:
        if k["what"] in whats:
            parts.append(f"{k['percent']:g} % of the {k['of']} {k['what']} are '{k['kind']}'")
    return (" Evidence: " + "; ".join(parts) + ".") if parts else ""


# ---------------------------------------------------------------- the entry point


def diagnose(robot, cases, ref, c, outcomes) -> dict:
    """The ``diagnosis`` object of the report (docs/json.md).

    ``cases`` (N), ``ref`` the reference ``Solutions`` of ``cases.T`` (``q``, ``valid``,
    ``config``), ``c`` the run's ``Checks``, ``outcomes`` (N) the calls' outcomes (for
    their messages). A run without a failure gets ``headline`` and ``summary`` "" and
    empty lists.
    """
    K = np.asarray(ref.valid).shape[1]
    config = getattr(ref, "config", None)
    if config is None:
        config = np.full((len(cases), K), "")
    wrong, wrong_idx, wrong_slot = _wrong_rows(robot, cases, ref, c)
    configs = _configurations(c, config, wrong_idx, wrong_slot)
    missing_words = []
    if c.missing.any():
        config = np.asarray(config)
        names = list(map(str, config[np.asarray(c.missing, bool)].tolist()))
        background = list(map(str, config[np.asarray(c.required_slots, bool)].tolist()))
        missing_words = _shared_words(names, background)
    reachable = cases.reachable
    answered = (c.status == "ok") & reachable

    # the rows of reachable poses, as a mask over c.solutions (never copied whole)
    reachable_rows = reachable[c.owner] if len(c.owner) else np.zeros(0, bool)
    signs = [
        *_sign_patterns(robot, c.solutions, wrong_idx, c.solutions, reachable_rows, "wrong rows"),
        *_sign_patterns(
            robot, cases.q, c.original_missing, cases.q, answered, "cases missing the original"
        ),
        *_sign_patterns(robot, cases.q, c.failed & reachable, cases.q, reachable, "failing cases"),
    ]
    kinds = [
        *_kind_concentration(cases, c.failed, "failing cases"),
        *_kind_concentration(cases, c.wrong_count > 0, "wrong rows"),
        *_kind_concentration(cases, c.original_missing, "cases missing the original"),
    ]
    calls = _call_messages(c, outcomes)
    found = _findings(cases, c, calls, wrong, missing_words, signs, kinds, configs)
    headline = summary = ""
    if found:
        headline, summary = found[0][2], found[0][3]
        if len(found) > 1:
            headline += " Also: " + "; ".join(f[3] for f in found[1:3]) + "."
    return {
        "headline": headline,
        "summary": summary,
        "configurations": configs,
        "wrong_rows": wrong,
        "missing_words": missing_words,
        "signs": signs,
        "kinds": kinds,
        "calls": calls,
    }
