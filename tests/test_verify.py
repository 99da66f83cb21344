"""verify: the three checks on synthetic answers, and end to end on test targets."""

from __future__ import annotations

import io
import json
from dataclasses import fields, replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import ikcheck
from ikcheck.errors import IkcheckError
from ikcheck.model.robot import load_robot, robot_from_dict
from ikcheck.solver.geometry import IkClass, robot_geometry
from ikcheck.solver.reference import solve
from ikcheck.verification.checks import (
    COUNTERS,
    Checks,
    _boundary_offset,
    _clear_of_limits,
    joint_diff,
    joint_tolerance,
    run_checks,
)
from ikcheck.verification.report import deterministic
from ikcheck.verification.sampling import build_cases

ROOT = Path(__file__).resolve().parent.parent
TARGETS = ROOT / "tests" / "targets" / "ref_ik.py"
SAMPLE = ROOT / "samples" / "puma560_ik.py"
SAMPLES = 2  # per quadrant: 64 x 2 quadrant cases plus the hard cases, about 1 s a run


@pytest.fixture(scope="module")
def puma():
    return load_robot("puma560")


# ---------------------------------------------------------------- joint comparison


def test_joint_diff_wraps_revolute_joints_only():
    revolute = np.array([True, True, False])
    a = np.array([np.pi - 1e-3, 3 * np.pi, 2 * np.pi])
    b = np.array([-np.pi + 1e-3, np.pi, 0.0])
    d = joint_diff(a, b, revolute)
    assert np.allclose(d, [2e-3, 0.0, 2 * np.pi])
    assert np.isnan(joint_diff(np.array([np.nan, 0, 0]), b, revolute)[0])


def test_joint_tolerance_scales_with_the_pose_tolerances(puma):
    tol = joint_tolerance(puma, 1e-6, 1e-6)
    assert np.allclose(tol, 1e-6)
    assert np.allclose(joint_tolerance(puma, 1e-4, 1e-9), 1e-4)  # 1e-4 m over the 1 m size


# ---------------------------------------------------------------- checks on synthetic answers


def _flip(q):
    """The PUMA's other wrist configuration of the same pose (q4 + pi, -q5, q6 + pi)."""
    f = np.array(q, dtype=float)
    f[..., 3] += np.pi
    f[..., 4] *= -1
    f[..., 5] += np.pi
    return np.angle(np.exp(1j * f))


@pytest.fixture(scope="module")
def synthetic(puma):
    """Cases, a two-configuration 'reference' (original and wrist flip) and a correct answer."""
    cases = build_cases(puma, 1, seed=5)
    N = len(cases)
    q = np.stack([cases.q, _flip(cases.q)], axis=1)
    valid = np.repeat(cases.reachable[:, None], 2, axis=1)
    ref = SimpleNamespace(
        q=q,
        valid=valid,
        within_limits=valid.copy(),
        wrist_singular=np.zeros(N, bool),
        shoulder_singular=np.zeros(N, bool),
        config=np.where(valid, np.array(["noflip", "flip"]), ""),
    )
    answers = [q[i][valid[i]] for i in range(N)]
    return cases, ref, answers


def _ok(answers):
    return [
        SimpleNamespace(status="ok", solutions=np.asarray(a, float).reshape(-1, 6)) for a in answers
    ]


def _totals(puma, synthetic, answers, ref=None):
    cases, ref0, _ = synthetic
    checks = run_checks(puma, cases, ref or ref0, _ok(answers), 1e-6, 1e-6)
    t = checks.totals(cases)
    return {k: v for k, v in t.items() if k in COUNTERS and v}, checks


def test_a_correct_answer_passes(puma, synthetic):
    _, _, answers = synthetic
    failures, checks = _totals(puma, synthetic, answers)
    assert failures == {} and not checks.failed.any()


def test_angles_shifted_by_whole_turns_pass(puma, synthetic):
    _, _, answers = synthetic
    shifted = [a + np.array([2, -2, 4, 2, -6, 2]) * np.pi for a in answers]
    assert _totals(puma, synthetic, shifted)[0] == {}


def test_dropping_a_configuration_is_missing(puma, synthetic):
    cases, _, answers = synthetic
    failures, checks = _totals(puma, synthetic, [a[1:] for a in answers])
    # Judged by wrist family (q5 within 1e-7 of 0), the flip is a member of the original's family.
    family = cases.wrist_offset <= 1e-7
    # A vector at a joint limit (to 1e-9) is in or out by rounding: it need not be returned.
    # One on the workspace boundary (a double root) is not a note here: its arm solution
    # was returned (the flip), so it exists whatever the rounding.
    clear = _clear_of_limits(puma, cases.q)
    on_boundary = _boundary_offset(puma, cases.q) <= 1e-7
    judged = cases.reachable & ~family & clear
    expected = int(judged.sum())
    assert family.sum() > 0 and expected > 0 and not clear[cases.reachable].all()
    assert (judged & on_boundary).sum() > 0
    assert failures == {"missing_configurations": expected, "original_missing": expected}
    assert (checks.failed == judged).all() and not checks.notes.any()


def test_an_out_of_limit_configuration_need_not_be_returned(puma, synthetic):
    cases, ref, answers = synthetic
    within = ref.within_limits.copy()
    within[:, 1] = False  # say the flip is outside the limits
    failures, _ = _totals(
        puma, synthetic, [a[:1] for a in answers], replace_ns(ref, within_limits=within)
    )
    assert failures == {}


def replace_ns(ns, **changes):
    return SimpleNamespace(**{**vars(ns), **changes})


def test_a_wrong_solution_is_counted_and_does_not_hide_the_others(puma, synthetic):
    cases, _, answers = synthetic
    bad = [np.concatenate([a, a[:1] + [0, 0.1, 0, 0, 0, 0]]) for a in answers]
    failures, checks = _totals(puma, synthetic, bad)
    assert failures == {"wrong_solutions": int(cases.reachable.sum())}
    assert (checks.wrong_count[cases.reachable] == 1).all()


def test_a_solution_off_by_a_tenth_of_the_tolerance_is_right(puma, synthetic):
    _, _, answers = synthetic
    close = [a + 1e-7 for a in answers]
    assert _totals(puma, synthetic, close)[0] == {}


def test_checking_batch_by_batch_during_the_run_gives_the_same_checks(puma, synthetic, monkeypatch):
    """verify checks the answers in hand while the worker computes the next ones
    (_StreamingChecks): batch by batch, in ranges of any size, the Checks must be exactly
    those of one run_checks over all the cases, failures of every kind included."""
    from ikcheck.verification import checks as verify_module

    cases, ref, answers = synthetic
    N = len(cases)
    mixed = []
    for i, a in enumerate(answers):
        kind = i % 5
        if kind == 1:
            a = a[1:]  # a missing configuration
        elif kind == 2:
            a = np.concatenate([a, a[:1] + [0, 0.1, 0, 0, 0, 0]])  # a wrong solution
        elif kind == 3:
            a = np.concatenate([a, a])  # duplicates
        mixed.append(a)
    outcomes = _ok(mixed)
    outcomes[4] = SimpleNamespace(status="crash", solutions=None)
    outcomes[9] = SimpleNamespace(status="timeout", solutions=None)
    outcomes[N - 1] = SimpleNamespace(status="invalid", solutions=None)
    whole = run_checks(puma, cases, ref, outcomes, 1e-6, 1e-6)
    assert whole.failed.sum() > N // 2 and whole.wrong.any() and whole.missing.any()
    monkeypatch.setattr(verify_module, "CHECK_BATCH", 7)
    streaming = verify_module._StreamingChecks(puma, cases, ref, 1e-6, 1e-6)
    for done in (3, 5, 13, 14, N // 2, N - 3):  # as on_outcomes would hand them
        streaming.update(done, outcomes)
    assert streaming.joined.parts == 3  # 13 (7 unchecked), N // 2, N - 3 (>= 3 to come) did
    parts = streaming.finish(outcomes)
    for f in fields(Checks):
        a, b = getattr(whole, f.name), getattr(parts, f.name)
        assert a.shape == b.shape and a.dtype == b.dtype, f.name
        assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), f.name


def test_joined_checks_are_the_concatenation_of_their_parts(puma, synthetic):
    """``_JoinedChecks`` fills buffers part by part: the same arrays as concatenating the
    parts, when a later part has more rows per case than the first (the buffers grow)
    and a longer string dtype (they are promoted, as ``np.concatenate`` promotes)."""
    cases, ref, answers = synthetic
    few = [a[:1] if i < 5 else np.concatenate([a, a]) for i, a in enumerate(answers)]
    many = [np.concatenate([a] * 3) if i < 5 else a for i, a in enumerate(answers)]
    for rows in (few, many):  # more rows later / more than ROOM_PER_CASE a case first
        _check_joined(puma, cases, ref, run_checks(puma, cases, ref, _ok(rows), 1e-6, 1e-6))


def _check_joined(puma, cases, ref, whole):
    from ikcheck.verification.checks import _JoinedChecks

    N = len(cases)
    per_solution = {"solutions", "owner", "translation_error", "rotation_error", "wrong"}

    def part(a: int, b: int) -> Checks:
        rows = (whole.owner >= a) & (whole.owner < b)
        cut = {}
        for f in fields(Checks):
            v = getattr(whole, f.name)
            cut[f.name] = v[rows] if f.name in per_solution else v[a:b]
        cut["owner"] = cut["owner"] - a
        if b < N:  # the str width of its own names (the last part keeps the run's width)
            cut["family"] = np.array([*cut["family"].tolist(), ""])[: b - a]
        return Checks(**cut)

    for bounds in ([0, 5, N], [0, 1, 2, 40, N], [0, N]):
        joined = _JoinedChecks(N)
        parts = [(a, part(a, b)) for a, b in zip(bounds[:-1], bounds[1:])]
        for a, p in parts:
            joined.add(a, p)
        got = joined.checks()
        for f in fields(Checks):
            want = np.concatenate([getattr(p, f.name) for _, p in parts])
            if f.name == "owner":
                want = np.concatenate([p.owner + a for a, p in parts])
            b = getattr(got, f.name)
            assert b.shape == want.shape and b.dtype == want.dtype, (bounds, f.name)
            assert np.array_equal(b, want, equal_nan=b.dtype.kind == "f"), (bounds, f.name)
        assert parts[0][1].family.dtype.itemsize < whole.family.dtype.itemsize or len(parts) == 1


#: Bundled arms of every class ``_off_fold`` bounds: spherical wrists (revolute and
#: prismatic joints, shoulder offsets or none, W reaching axis 1 or never), the UR family
#: (its planar measure), general 6R (the Jacobian's determinant).
FOLD_ROBOTS = (
    "puma560", "kuka_kr6", "stanford", "abb_irb120", "abb_irb2400", "ur5", "ur10e",
    "general6r_16",
)  # fmt: skip


def _fold_rows(robot):
    """Joint vectors where the fold offsets matter: sampled cases of every kind (boundary,
    1e-6 off it, shoulder ones) and the reference's configurations of their poses, plus
    random vectors past a turn. (M, n)."""
    cases = build_cases(robot, 4, 3)
    ref = solve(robot, cases.T)
    rng = np.random.default_rng(5)
    random = rng.uniform(-7, 7, (3000, robot.n))
    rows = [cases.q[cases.reachable], ref.q[ref.valid], random]
    if robot_geometry(robot).kind is IkClass.GENERAL:  # no boundary cases: Newton to det J = 0
        rows.append(_singular_rows(robot, random[:300]))
    return np.concatenate(rows)


def _singular_rows(robot, q):
    """Joint vectors (M, n) where the Jacobian of a general arm is singular (Newton on det J
    along q3 from ``q``), and 1e-7 and 1e-9 off that along q3 (3M, n)."""
    from ikcheck.verification import checks

    q = q.copy()
    h = 1e-6
    for _ in range(30):
        steps = np.concatenate([q, q + h * np.eye(robot.n)[2], q - h * np.eye(robot.n)[2]])
        g, gp, gm = np.split(checks._jacobian(robot, steps)[0], 3)
        slope = (gp - gm) / (2 * h)
        q[:, 2] -= np.clip(g / np.where(slope == 0, 1.0, slope), -0.3, 0.3)
    return np.concatenate([q, q + 1e-7 * np.eye(robot.n)[2], q - 1e-9 * np.eye(robot.n)[2]])


@pytest.mark.parametrize("name", FOLD_ROBOTS)
def test_the_fold_offset_slope_bound_holds(name):
    """_off_fold skips the evaluations of the boundary offset where one bounds it from
    below: its slope bound must exceed the slope the offset computes, at every vector
    where it claims to hold (by a factor: the bound is doubled, so a wrong derivation
    shows well before the factor 1)."""
    from ikcheck.verification import checks
    from ikcheck.verification.sampling import _central_steps, arm_singular_measure

    robot = load_robot(name)
    q = _fold_rows(robot)
    g, slope, valid = checks._measure_slope(robot, q)
    assert valid.mean() > 0.9
    h = checks.FOLD_STEP
    if robot_geometry(robot).kind is IkClass.GENERAL:  # the Jacobian's, along every joint
        det = checks._jacobian(robot, _central_steps(q, range(robot.n), h))[0]
        g0, *steps = np.split(det, 1 + 2 * robot.n)
    else:
        g0, *steps = np.split(arm_singular_measure(robot, _central_steps(q, (1, 2), h)), 5)
    assert np.array_equal(g0, g)  # the same measure, to the bit
    computed = np.linalg.norm([(p - m) / (2 * h) for p, m in zip(steps[::2], steps[1::2])], axis=0)
    assert (computed[valid] < 0.75 * slope[valid]).all()
    far = np.abs(g) > 1e-3 * computed  # offset above 1e-3: the bound decides nearly all
    assert checks._off_fold(robot, q)[far].mean() > 0.9


@pytest.mark.parametrize("name", ["general6r_16", "general6r"])
def test_the_jacobian_column_rates_bound_each_column(name):
    """Each piece of the general arm's slope bound (_column_rates: how fast column i of the
    Jacobian moves with joint k) holds on its own, column by column: a wrong or missing
    case of the derivation fails here even where Hadamard's product hides it."""
    from ikcheck.verification import checks
    from ikcheck.verification.sampling import _central_steps

    robot = load_robot(name)
    q = _fold_rows(robot)[-1500:]
    h = checks.FOLD_STEP
    _, linear, z, o, p = checks._jacobian(robot, q)
    length, rates = checks._column_rates(robot, linear, o, p)
    _, lin, zs, _, _ = checks._jacobian(robot, _central_steps(q, range(robot.n), h))
    cols = np.concatenate([lin, np.where(robot.revolute[:, None], zs, 0.0)], axis=2)
    cols = cols.reshape(1 + 2 * robot.n, len(q), robot.n, 6)
    for k in range(robot.n):
        moved = np.linalg.norm(cols[1 + 2 * k] - cols[2 + 2 * k], axis=2) / (2 * h)  # (M, n)
        assert (moved <= rates[:, k]).all(), k
        moving = moved.max(axis=0) > 0
        assert (moved > 0.3 * rates[:, k]).any(axis=0)[moving].all(), k  # not far too loose
    assert (np.linalg.norm(cols[0], axis=2) < length).all()


@pytest.mark.parametrize("name", FOLD_ROBOTS)
def test_fold_offsets_computed_only_near_a_band_give_the_same_verdicts(name):
    """Judging the cases (_fold_offsets: each distinct value of the joints the offset reads
    once, the offset computed only where _off_fold cannot show it is above the bands) gives
    every band's verdict of the offset computed at every vector (_boundary_offset), and
    its exact value in the bands."""
    from ikcheck.verification import checks
    from ikcheck.verification.sampling import wrist_fold_offset

    robot = load_robot(name)
    q = _fold_rows(robot)
    every = _boundary_offset(robot, q)
    if robot_geometry(robot).kind is IkClass.SPHERICAL_WRIST:
        every = np.minimum(every, wrist_fold_offset(robot, q[:, 4]))
    pairs = np.stack([q, q[::-1]], axis=1)  # two vectors a case, the same arms too
    use = np.ones(pairs.shape[:2], dtype=bool)
    use[::7, 1] = False
    got = checks._fold_offsets(robot, pairs, use)
    want = np.stack([every, every[::-1]], axis=1)
    assert np.isinf(got[~use]).all()
    for band in (checks.SINGULAR_FAMILY_TOL, checks.DOUBLE_ROOT_BAND, checks.FOLD_CERTAIN):
        assert np.array_equal(got[use] <= band, want[use] <= band)
    near = use & (want <= checks.FOLD_CERTAIN)
    assert near.sum() > 10 and np.array_equal(got[near], want[near])
    assert (np.isinf(got[use]) | (got[use] == want[use])).all()


def test_duplicates_are_counted_without_wrapping(puma, synthetic):
    cases, _, answers = synthetic
    twice = [np.concatenate([a, a + 1e-8]) for a in answers]
    failures, _ = _totals(puma, synthetic, twice)
    # In a singular family or at a double root (the workspace boundary), the reference has
    # one configuration for both rows: a vector may come twice there, not three times.
    family = (
        (cases.wrist_offset <= 1e-7)
        | (cases.shoulder_distance <= 1e-7)
        | (_boundary_offset(puma, cases.q) <= 5e-7)
    )
    assert family[cases.reachable].sum() > 0
    assert failures == {"duplicates": 2 * int((cases.reachable & ~family).sum())}
    thrice = [np.concatenate([a, a + 1e-8, a - 1e-8]) for a in answers]
    failures, _ = _totals(puma, synthetic, thrice)
    ordinary = cases.reachable & ~family
    assert failures == {
        "duplicates": int(4 * ordinary.sum() + 2 * (cases.reachable & family).sum())
    }
    turned = [np.concatenate([a, a + 2 * np.pi]) for a in answers]  # another turn: not a duplicate
    assert _totals(puma, synthetic, turned)[0] == {}


def test_solutions_for_an_unreachable_pose(puma, synthetic):
    cases, _, answers = synthetic
    garbage = [a if len(a) else np.zeros((2, 6)) for a in answers]
    failures, checks = _totals(puma, synthetic, garbage)
    assert failures == {"unreachable_with_solutions": int((~cases.reachable).sum())}
    assert checks.failed[~cases.reachable].all()


def test_a_crash_counts_once_and_not_as_missing(puma, synthetic):
    cases, ref, answers = synthetic
    outcomes = _ok(answers)
    outcomes[0] = SimpleNamespace(status="crash", solutions=None)
    outcomes[1] = SimpleNamespace(status="timeout", solutions=None)
    outcomes[2] = SimpleNamespace(status="invalid", solutions=None)
    checks = run_checks(puma, cases, ref, outcomes, 1e-6, 1e-6)
    t = checks.totals(cases)
    assert {k: t[k] for k in COUNTERS if t[k]} == {
        "crashes": 1,
        "timeouts": 1,
        "invalid_outputs": 1,
    }
    assert checks.failed[:3].all() and not checks.failed[3:].any()


def test_at_the_wrist_singularity_any_member_of_the_family_counts(puma):
    q = np.array([[0.3, 0.5, -0.4, 0.7, 0.0, -0.2], [0.3, 0.5, -0.4, 0.7, 1e-9, -0.2]])
    cases = build_cases(puma, 1, seed=0)
    sub = replace(
        cases,
        T=ikcheck.fk(puma, q),
        q=q,
        kind=np.array(["wrist singular"] * 2),
        reachable=np.ones(2, bool),
        signs=np.array(["++-+++"] * 2),
        wrist_offset=np.abs(q[:, 4]),
        shoulder_distance=np.ones(2),
    )
    ref = solve(puma, sub.T)
    other = q.copy()
    other[:, 3] += 1.0  # q4 + 1, q6 - 1: the same pose at q5 = 0, off by 1e-9 rad at q5 = 1e-9
    other[:, 5] -= 1.0
    answer = []
    for i in range(2):  # the original replaced by another member of its family
        sols = ref.q[i][ref.valid[i]]
        d = joint_diff(sols, q[i], puma.revolute).max(axis=1)
        answer.append(np.concatenate([sols[d > 1e-3], other[i : i + 1]]))
    checks = run_checks(puma, sub, ref, _ok(answer), 1e-6, 1e-6)
    assert not checks.original_missing.any() and not checks.failed.any()
    # Away from the family tolerance the same answer is a missing original.
    far = replace(sub, wrist_offset=np.full(2, 1e-3))
    checks = run_checks(
        puma, far, replace_ns(ref, wrist_singular=np.zeros(2, bool)), _ok(answer), 1e-6, 1e-6
    )
    assert checks.original_missing[1]


# ---------------------------------------------------------------- end to end


@pytest.fixture(scope="module")
def reports(puma):
    """One verify run per test target, shared by the tests below."""
    names = (
        "ik",
        "elbow_sign_error",
        "one_configuration",
        "twice",
        "answers_unreachable",
        "shifted_turns",
        "raises",
    )
    return {name: ikcheck.verify(puma, f"{TARGETS}:{name}", samples=SAMPLES) for name in names}


def _failing(report):
    return {k: v for k, v in report["totals"].items() if k in COUNTERS and v}


def test_the_reference_as_a_target_passes(reports):
    r = reports["ik"]
    assert r["passed"] and _failing(r) == {}
    assert r["totals"]["solutions"] > 8 * 64 * SAMPLES
    assert r["max_translation_error"] < 1e-12 and r["max_rotation_error"] < 1e-12
    assert r["coverage"]["covered"] == 64


def test_the_correct_sample_passes(puma):
    r = ikcheck.verify(puma, str(SAMPLE), samples=SAMPLES)
    assert r["passed"], _failing(r)


def test_an_elbow_sign_error_for_q3_below_zero_fails_only_those_quadrants(reports):
    r = reports["elbow_sign_error"]
    assert not r["passed"] and r["totals"]["wrong_solutions"] > 0
    failing = [q["signs"] for q in r["quadrants"] if q["failures"]]
    assert failing and all(s[2] == "-" for s in failing)
    assert all(q["failures"] == 0 for q in r["quadrants"] if q["signs"][2] == "+")


@pytest.mark.parametrize(
    ("name", "counter"),
    [
        ("one_configuration", "missing_configurations"),
        ("twice", "duplicates"),
        ("answers_unreachable", "unreachable_with_solutions"),
        ("raises", "crashes"),
    ],
)
def test_each_mistake_shows_under_its_counter(reports, name, counter):
    r = reports[name]
    assert not r["passed"] and r["totals"][counter] > 0
    if name in ("twice", "answers_unreachable", "raises"):
        assert set(_failing(r)) == {counter}
    assert r["failures"] and r["failing_cases"] == len(r.failing_poses)


def test_a_crash_is_not_also_missing(reports):
    r = reports["raises"]
    assert r["totals"]["crashes"] == r["totals"]["cases"]
    assert r["failures"][0]["problems"][0].startswith("crash: ValueError: not implemented")


def test_angles_outside_minus_pi_pi_pass(reports):
    assert reports["shifted_turns"]["passed"]


def test_the_report_has_every_interfaces_key_and_is_strict_json(reports):
    for r in reports.values():
        text = json.dumps(r, allow_nan=False)
        back = json.loads(text)
        assert {
            "robot",
            "passed",
            "seed",
            "tolerances",
            "totals",
            "max_translation_error",
            "max_rotation_error",
            "quadrants",
        } <= set(back)
        assert back["robot"] == "PUMA 560" and back["seed"] == 0
        assert back["tolerances"]["translation"] == 1e-6 and back["tolerances"]["rotation"] == 1e-6
        assert set(back["totals"]) == {"cases", "solutions", "notes", "nan_rows", *COUNTERS}
        assert all(isinstance(v, int) for v in back["totals"].values())
        assert all(set(q) == {"signs", "cases", "failures"} for q in back["quadrants"])
        assert back["passed"] == all(back["totals"][k] == 0 for k in COUNTERS)


def test_two_runs_with_the_same_seed_give_the_same_json(puma, reports):
    again = ikcheck.verify(puma, f"{TARGETS}:elbow_sign_error", samples=SAMPLES)
    first = deterministic(reports["elbow_sign_error"])
    second = deterministic(again)
    assert json.dumps(first, sort_keys=True) == json.dumps(second, sort_keys=True)


def test_timing_splits_ikcheck_and_the_tested_code(reports):
    t = reports["ik"]["timing"]
    assert 0 < t["tested_code_seconds"] < t["total_seconds"]
    assert t["ikcheck_seconds"] == pytest.approx(t["total_seconds"] - t["tested_code_seconds"])


def test_bad_input_raises_ikcheck_error(puma):
    five = puma.to_dict()
    five["joints"] = five["joints"][:5]
    with pytest.raises(IkcheckError, match="5 joints, not 6"):
        ikcheck.verify(robot_from_dict(five), f"{TARGETS}:ik")
    with pytest.raises(IkcheckError, match="samples"):
        ikcheck.verify(puma, f"{TARGETS}:ik", samples=0)
    with pytest.raises(IkcheckError, match="no_such"):
        ikcheck.verify(puma, f"{TARGETS}:no_such", samples=1)


def test_prismatic_joints_are_compared_without_wrapping():
    from test_sampling import STANFORD_ROWS, _robot

    robot = _robot(STANFORD_ROWS, "Stanford-like")
    assert ikcheck.verify(robot, f"{TARGETS}:ik", samples=1)["passed"]
    shifted = ikcheck.verify(robot, f"{TARGETS}:shifted_turns", samples=1)  # 2 pi m on the slide
    assert shifted["totals"]["wrong_solutions"] > 0 and shifted["totals"]["original_missing"] > 0


# ---------------------------------------------------------------- tables


def _golden_report() -> dict:
    """A small hand-made report: one failing case, every section of the tables present."""
    q = [0.5, -0.25, 1.0, 0.0, 0.75, -1.5]
    pose = [[1.0, 0.0, 0.0, 0.5], [0.0, 1.0, 0.0, -0.25], [0.0, 0.0, 1.0, 0.125], [0, 0, 0, 1.0]]
    stats = {
        "max_translation_error": 1.5e-16,
        "median_translation_error": 5e-17,
        "max_rotation_error": 2.5e-16,
        "median_rotation_error": 1e-16,
    }
    none = dict.fromkeys(stats)
    counters = dict.fromkeys(COUNTERS, 0)
    counters.update(wrong_solutions=1, original_missing=1, missing_configurations=1)
    return {
        "robot": "PUMA 560",
        "passed": False,
        "seed": 0,
        "tolerances": {"translation": 1e-6, "rotation": 1e-6},
        "totals": {"cases": 3, "solutions": 2, **counters},
        "coverage": {
            "quadrants": 64,
            "allowed": 2,
            "covered": 2,
            "samples_per_quadrant": 1,
            "excluded": ["-+++++"],
        },
        "quadrants": [
            {"signs": "+-+++-", "cases": 1, "failures": 1},
            {"signs": "++++++", "cases": 1, "failures": 0},
        ],
        "kinds": [
            {"kind": "quadrant", "cases": 2, "failures": 1},
            {"kind": "shoulder singular", "cases": 0, "failures": 0},
            {"kind": "beyond reach", "cases": 1, "failures": 0},
        ],
        "checks": [
            {"check": "calls answered", "cases": 3, "failures": 0, **none},
            {"check": "1. original found", "cases": 2, "failures": 1, **stats},
            {
                "check": "2. solutions reach pose",
                "cases": 2,
                "failures": 1,
                **{**stats, "max_translation_error": 0.3},
            },
        ],
        "failing_cases": 1,
        "failures": [
            {
                "case": 0,
                "kind": "quadrant",
                "signs": "+-+++-",
                "family": "",
                "pose": pose,
                "q": q,
                "status": "ok",
                "message": "",
                "returned": 1,
                "problems": [
                    "original joint vector not among the solutions",
                    "1 wrong solution(s) (FK off the pose beyond the tolerances)",
                    "missing configuration front up noflip",
                ],
                "solutions": [[0.5, 0.25, 1.0, 0.0, 0.75, -1.5]],
                "translation_errors": [0.3],
                "rotation_errors": [0.5],
                "wrong": [True],
                "missing": [{"config": "front up noflip", "q": q}],
            }
        ],
        "diagnosis": {
            "headline": "1 wrong solutions: in 100 % of them q1 differs by pi (against the"
            " nearest reference configuration).",
            "summary": "q1 differs by pi in 100 % of wrong rows",
            "configurations": [
                {"config": "front up noflip", "required": 2, "missing": 1, "wrong": 1}
            ],
        },
        "tested_output": {
            "stdout": {"bytes": 12, "head": "hello world\n"},
            "stderr": {"bytes": 0, "head": ""},
            "restarts": 0,
        },
    }


def test_tables_on_a_fixed_width_console_match_the_golden_text(puma):
    from rich.console import Console

    from ikcheck.cli.verify_tables import verify_renderables

    console = Console(width=100, color_system=None, record=True, file=io.StringIO())
    console.print(verify_renderables(_golden_report(), puma))
    golden = (ROOT / "tests" / "golden" / "verify_tables.txt").read_text(encoding="utf-8")
    assert console.export_text() == golden


def test_a_flood_of_solutions_is_checked_without_a_huge_batch(puma, synthetic):
    cases, ref, answers = synthetic
    flood = list(answers)
    i = int(np.flatnonzero(cases.reachable)[0])
    flood[i] = np.repeat(answers[i], 2000, axis=0)  # 2 configurations x 2000 copies
    failures, checks = _totals(puma, synthetic, flood)
    assert failures == {"duplicates": 2 * 2000 - 2}
    assert checks.failed[i] and checks.failed.sum() == 1


def test_the_python_api_takes_a_function(puma):
    import importlib.util

    spec = importlib.util.spec_from_file_location("ref_ik_api_test", TARGETS)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    report = ikcheck.verify("puma560", module.twice, samples=1)
    assert report["totals"]["duplicates"] > 0 and report["robot"] == "PUMA 560"


def test_check_rows_are_named_by_the_checks_constant(reports):
    from ikcheck.verification.checks import CHECKS

    assert [row["check"] for row in reports["ik"]["checks"]] == list(CHECKS)


@pytest.mark.parametrize(
    ("name", "counters"),
    [
        ("buggy_elbow_sign", {"wrong_solutions", "missing_configurations", "original_missing"}),
        ("buggy_missing_flip", {"missing_configurations", "original_missing"}),
        ("buggy_atan", {"wrong_solutions", "missing_configurations", "original_missing"}),
        ("buggy_unreachable", {"unreachable_with_solutions"}),
        ("buggy_singularity", {"invalid_outputs"}),
        ("buggy_duplicates", {"duplicates"}),
    ],
)
def test_each_buggy_sample_fails_under_the_counters_of_its_mistake(puma, name, counters):
    report = ikcheck.verify(puma, str(ROOT / "samples" / f"{name}.py"), samples=SAMPLES)
    assert not report["passed"] and set(_failing(report)) == counters
    if name == "buggy_elbow_sign":
        failing = [q["signs"] for q in report["quadrants"] if q["failures"]]
        assert failing and all(s[2] == "-" for s in failing)


def test_the_reports_percentile_is_numpys():
    """``call_time_us``'s p95 without ``np.percentile`` (whose first call imports numpy.ma):
    the same float on every size, ties, a constant array and spread values."""
    from ikcheck.verification.report import _percentile

    rng = np.random.default_rng(7)
    for n in [*range(1, 120), 7325]:
        for values in (rng.exponential(10.0, n), np.round(rng.exponential(10.0, n)),
                       np.full(n, 3.25), rng.exponential(1e-3, n)):  # fmt: skip
            for q in (5, 50, 95, 99):
                assert _percentile(values, q) == float(np.percentile(values, q)), (n, q)


def test_the_reports_median_is_numpys():
    """``_median`` (one partition, no ``np.median``) and ``_median_of_sorted``: the same
    float as ``np.median`` on every size, ties, a constant array, spread values, NaN."""
    from ikcheck.verification.report import _median, _median_of_sorted

    rng = np.random.default_rng(8)
    for n in [*range(1, 120), 7325, 60064]:
        for values in (rng.exponential(10.0, n), np.round(rng.exponential(3.0, n)),
                       np.full(n, 3.25), rng.exponential(1e-15, n)):  # fmt: skip
            want = float(np.median(values))
            assert _median(values) == want and _median_of_sorted(np.sort(values)) == want, n
        with_nan = rng.exponential(1.0, n)
        with_nan[rng.integers(n)] = np.nan
        assert np.isnan(_median(with_nan)) and np.isnan(_median_of_sorted(np.sort(with_nan)))


def test_the_error_histograms_bins_are_a_binary_searchs():
    """``_bins`` (floor of 2 x) puts every value where ``np.searchsorted`` over the edges
    puts it: on each edge, one ulp on either side, far outside, -inf (an error of 0)."""
    from ikcheck.verification.report import ERROR_BIN_EDGES_LOG10, _bins

    edges = np.array(ERROR_BIN_EDGES_LOG10)
    rng = np.random.default_rng(9)
    x = np.concatenate([
        edges, np.nextafter(edges, -np.inf), np.nextafter(edges, np.inf),
        rng.uniform(-20.0, 5.0, 100_000), [-np.inf, -1e300, -17.0, 1e300, 2.0, 400.0],
        np.log10(rng.exponential(1e-12, 10_000)),
    ])  # fmt: skip
    assert np.array_equal(_bins(x), np.searchsorted(edges, x, side="right"))


def test_the_reports_index_of_a_name_is_a_dictionarys():
    """``_index_of`` (a binary search among the names) gives each value the index of its
    name as a dictionary would (the last of a repeated name), -1 for none."""
    from ikcheck.verification.report import _index_of

    rng = np.random.default_rng(10)
    names = ["quadrant", "+-+", "", "b", "+-+", "ab", "a"]
    pool = np.array([*names, "zz", "-", "a ", "quadrant2", "A"])
    for values in (pool[rng.integers(len(pool), size=5000)], pool[:0], np.array(["+-+"])):
        where = {name: i for i, name in enumerate(names)}
        want = np.array([where.get(v, -1) for v in values.tolist()], dtype=int)
        assert np.array_equal(_index_of(values, names), want)
    assert np.array_equal(_index_of(pool, []), np.full(len(pool), -1))
