"""No verdict from rounding (docs/verify.md, points 3 and 4): correct IKs pass at every seed.

The IKs of ``tests/independent_iks/`` are correct and were written independently of
``samples/`` and of the reference solver, each in another style: unclamped radicands
with an early "no solution" and always both roots, clamped ``acos``/``sqrt`` with 8
rows always, distinct rows only (in millimetres, plain ``math``), one call per
configuration, a KUKA KR 6 (shoulder offset) and a Stanford arm read from the robot
dict, and an ``--ik-cmd`` program. Each passes at several seeds (the full 50-seed run
is ``tests/independent_iks/check_seeds.py``), scores 100 in ``grade``, and fails with
the counter of each classic bug injected into it (``make_ik(bug)``).
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import pytest
from helpers import INDEPENDENT_DIR, INDEPENDENT_IKS, SKEW_WRIST

import ikcheck
from ikcheck.sandbox.target import Command
from ikcheck.verification.checks import COUNTERS

HERE = INDEPENDENT_DIR
SEEDS = (0, 1, 2)
SAMPLES = 3  # per quadrant and per hard-case group: every hard kind at every seed
IKS = INDEPENDENT_IKS
#: Each classic bug and the counter it must trip (others may trip too).
BUGS = {
    "elbow_sign": "wrong_solutions",
    "missing_flip": "missing_configurations",
    "atan": "wrong_solutions",
    "unreachable": "unreachable_with_solutions",
    "duplicates": "duplicates",
    "inner_boundary": "original_missing",
}


def _failing(report: dict) -> dict:
    """The failure counters of a report that are not 0."""
    return {k: v for k, v in report["totals"].items() if k in COUNTERS and v}


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name", sorted(IKS))
def test_a_correct_ik_passes_at_every_seed(name, seed):
    report = ikcheck.verify(IKS[name], f"{HERE / name}.py:ik", seed=seed, samples=SAMPLES)
    failing = _failing(report)
    assert report["passed"] and failing == {}, (name, seed, failing, report["failures"][:1])


@pytest.mark.parametrize("seed", SEEDS[:2])
def test_the_ik_cmd_program_passes(seed):
    command = Command(f"{sys.executable} {HERE / 'puma_cmd.py'}")
    report = ikcheck.verify("puma560", command, seed=seed, samples=SAMPLES)
    assert report["passed"], report["failures"][:1]


def _bug_target(tmp_path: Path, name: str, bug: str) -> str:
    path = tmp_path / f"{name}_{bug}.py"
    path.write_text(
        f"import sys\nsys.path.insert(0, {str(HERE)!r})\n"
        f"from {name} import make_ik\nik = make_ik({bug!r})\n"
    )
    return f"{path}:ik"


@pytest.mark.parametrize("bug", sorted(BUGS))
@pytest.mark.parametrize("name", sorted(IKS))
def test_each_classic_bug_fails_with_its_counter(tmp_path, name, bug):
    report = ikcheck.verify(IKS[name], _bug_target(tmp_path, name, bug), seed=0, samples=1)
    failing = _failing(report)
    assert not report["passed"] and failing.get(BUGS[bug], 0) > 0, (name, bug, failing)


def test_strict_fails_the_unclamped_ik_with_notes_naming_its_boundary_cases():
    target = f"{HERE / 'puma_unclamped'}.py:ik"
    lenient = ikcheck.verify("puma560", target, seed=0)
    strict = ikcheck.verify("puma560", target, seed=0, strict=True)
    assert lenient["passed"] and not strict["passed"] and strict["strict"]
    notes = strict["notes"]
    assert notes and strict["totals"]["notes"] == lenient["totals"]["notes"] > 0
    assert {n["kind"] for n in notes} == {"boundary"}
    assert all("boundary" in n["what"] and "clamp" in n["hint"] for n in notes)
    noted = {n["case"] for n in notes}
    failing = {f["case"] for f in strict["failures"]}
    assert noted <= failing  # --strict: each noted case is a failing case
    assert strict["totals"]["original_missing"] + strict["totals"]["missing_configurations"] > 0


@pytest.mark.parametrize("seed", (0, 1, 7001))
def test_a_reach_test_per_shoulder_fails_at_every_seed(seed):
    """An IK whose shoulders each test the reach from their own rounding (``puma_per_shoulder``,
    roboticstoolbox's ``ikine_a`` style) returns, at a few per cent of the exact boundary
    cases, one shoulder's merged elbow and not the other's: no pose's solution set, a
    failure; the exact boundary cases are ``BOUNDARY_FACTOR`` times ``samples`` so that the
    default run finds it at every seed. Nothing else fails."""
    report = ikcheck.verify("puma560", f"{HERE / 'puma_per_shoulder'}.py:ik", seed=seed)
    assert not report["passed"]
    assert set(_failing(report)) <= {"missing_configurations", "original_missing"}
    assert {f["kind"] for f in report["failures"]} == {"boundary"}
    for failure in report["failures"]:  # one shoulder's rows: the other found no elbow
        assert failure["solutions"] and len({s[0] for s in failure["solutions"]}) == 1


def test_notes_never_hide_a_real_failure(tmp_path):
    """The buggy inner-boundary IK answers nothing 1e-6 m inside the boundary: measurably
    inside, so those cases fail, they are not notes."""
    buggy = ikcheck.verify("puma560", _bug_target(tmp_path, "puma_clamped", "inner_boundary"))
    assert not buggy["passed"]
    kinds = {f["kind"] for f in buggy["failures"]}
    assert "boundary 1e-6" in kinds


def test_every_correct_ik_scores_100_in_grade(tmp_path):
    from ikcheck.grading.run import GradeOptions, grade

    folder = tmp_path / "class"
    folder.mkdir()
    for name in ("puma_unclamped", "puma_clamped", "puma_distinct", "puma_per_config"):
        shutil.copy(HERE / f"{name}.py", folder / f"{name}.py")
    robot = ikcheck.load_robot("puma560")
    results = grade(robot, folder, options=GradeOptions(samples=2), use_cache=False)
    objects = [r.obj for r in results]
    assert [o["submission"] for o in objects] == sorted(
        ["puma_unclamped", "puma_clamped", "puma_distinct", "puma_per_config"]
    )
    for obj in objects:
        assert obj["passed"] and obj["score"] == 100.0, json.dumps(obj.get("totals"))


def _answers(ref, drop):
    """The reference's solutions as a tested IK's answers, without the slots ``drop`` (N, K)."""
    from types import SimpleNamespace

    return [
        SimpleNamespace(status="ok", solutions=ref.q[i][ref.valid[i] & ~drop[i]])
        for i in range(len(ref.valid))
    ]


def test_a_skew_wrist_fold_is_decided_by_rounding_1e6_from_it_is_not(tmp_path):
    """A wrist whose axes 4 and 6 never align has folds instead (q5 where the angle between
    them is extreme): there the two q5 roots merge and rounding decides whether the pose is
    reached. No solution there is a note; 1e-6 rad from the fold it is a failure."""
    import numpy as np

    from ikcheck.solver.reference import solve
    from ikcheck.verification.checks import run_checks
    from ikcheck.verification.sampling import build_cases, wrist_fold_q5

    path = tmp_path / "skew.yaml"
    path.write_text(SKEW_WRIST)
    robot = ikcheck.load_robot(path)
    assert wrist_fold_q5(robot).size == 2
    cases = build_cases(robot, 3, seed=1)
    ref = solve(robot, cases.T)
    fold, near = cases.kind == "wrist fold", cases.kind == "wrist fold 1e-6 rad"
    assert fold.sum() > 0 and near.sum() > 0
    # An unclamped IK loses the branch whose wrist is at (or, wrongly, near) the fold.
    offset = np.abs(np.angle(np.exp(1j * (ref.q[:, :, 4, None] - wrist_fold_q5(robot)))))
    at_fold = ref.valid & (offset.min(axis=-1) <= 1e-7) & fold[:, None]
    near_fold = ref.valid & (offset.min(axis=-1) <= 1e-5) & near[:, None]
    assert at_fold.any(axis=1)[fold].all() and near_fold.any(axis=1)[near].all()
    c = run_checks(robot, cases, ref, _answers(ref, at_fold), 1e-6, 1e-6)
    assert not c.failed.any() and (c.notes[fold] != 0).all()
    c = run_checks(robot, cases, ref, _answers(ref, near_fold), 1e-6, 1e-6)
    assert (c.failed == near).all() and c.original_missing[near].all()
    c = run_checks(robot, cases, ref, _answers(ref, at_fold), 1e-6, 1e-6, strict=True)
    assert (c.failed == fold).all()
