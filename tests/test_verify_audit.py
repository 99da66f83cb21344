"""Audit of ``verify``: does it judge implementations its authors did not write correctly?

Three kinds of tested IK, on bundled robots and on robot files written here:

* adversarial but correct ones (``tests/audit_targets/correct.py``): other 2 pi
  representatives, every in-limit turn, only in-limit solutions, another order,
  dtype or container, another member of a singular family. They must pass.
* wrong ones (``tests/audit_targets/wrong.py``), each with one mistake: they must
  fail, under the counters of that mistake and no others.
* real peer libraries (``examples/peer_targets/``), only where they are installed.

Every verify run uses SAMPLES per quadrant (well under a second each).
"""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import ikcheck
from ikcheck.model.kinematics import pose_error
from ikcheck.model.robot import load_robot
from ikcheck.solver.reference import solve
from ikcheck.verification.checks import COUNTERS
from ikcheck.verification.sampling import build_cases

ROOT = Path(__file__).resolve().parent.parent
AUDIT = ROOT / "tests" / "audit_targets"
PEERS = ROOT / "examples" / "peer_targets"
sys.path.insert(0, str(AUDIT))

import correct  # noqa: E402
import wrong  # noqa: E402
from helpers import SKEW_WRIST  # noqa: E402

SAMPLES = wrong.SAMPLES  # 2 per quadrant; wrong.sampled rebuilds the same cases
#: Case kinds at which a correct IK meets a singularity or the workspace boundary.
SINGULAR_KINDS = {
    "special values (0, +-pi/2)",
    "wrist singular",
    "wrist 1e-9 rad",
    "wrist 1e-6 rad",
    "shoulder singular",
    "shoulder 1e-9 m",
    "boundary",
    "boundary 1e-6",
}


def run(robot, target: str, **options) -> dict:
    """verify with SAMPLES per quadrant; ``target`` is ``FILE:FUNC`` under tests/audit_targets."""
    robot = robot if not isinstance(robot, str | Path) else load_robot(robot)
    spec = target if "/" in target else str(AUDIT / target)
    # 30 s a call: a peer target builds its model on its first call (0.4 s CPU for
    # py-opw-kinematics), which a loaded machine stretches many times; no target here hangs.
    return ikcheck.verify(robot, spec, samples=SAMPLES, timeout=30.0, **options)


def counters(report: dict) -> dict:
    """The failure counters that are not 0."""
    return {k: v for k, v in report["totals"].items() if k in COUNTERS and v}


def failing_kinds(report: dict) -> set:
    return {k["kind"] for k in report["kinds"] if k["failures"]}


# ---------------------------------------------------------------- robots written here


def write_robot(tmp_path, text: str, name: str = "robot.yaml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


#: The PUMA 560 in mm and degrees, base turned and moved, a tool offset and turned,
#: joint 5 zero offset 30 deg (singular q5 = -30 deg) and a flange distance d6.
PUMA_MM = """\
name: PUMA mm tool
units: {length: mm, angle: deg}
base: {xyz: [100, -200, 650], rpy: [10, -20, 120]}
tool: {xyz: [30, -20, 150], rpy: [25, 40, -60]}
joints:
  - {a: 0,     alpha: 90,  d: 0,      limits: [-160, 160]}
  - {a: 431.8, alpha: 0,   d: 0,      limits: [-45, 225]}
  - {a: 20.3,  alpha: -90, d: 150.05, limits: [-225, 45]}
  - {a: 0,     alpha: 90,  d: 431.8,  limits: [-110, 170]}
  - {a: 0,     alpha: -90, d: 0,      theta: 30, limits: [-100, 100]}
  - {a: 0,     alpha: 0,   d: 56.5,   limits: [-266, 266]}
"""
#: Negative twists where the PUMA has positive ones, offsets on joints 2, 5 and 6.
MIRRORED = """\
name: mirrored negative twists
units: {length: m, angle: deg}
joints:
  - {a: 0.05, alpha: -90, d: 0.4,  limits: [-170, 170]}
  - {a: 0.5,  alpha: 0,   d: -0.1, theta: 20, limits: [-150, 150]}
  - {a: 0.03, alpha: 90,  d: 0,    limits: [-170, 170]}
  - {a: 0,    alpha: -90, d: 0.45, limits: [-190, 190]}
  - {a: 0,    alpha: 90,  d: 0,    theta: -30, limits: [-120, 120]}
  - {a: 0,    alpha: 0,   d: 0.08, theta: 45, limits: [-360, 360]}
"""
#: Modified D-H with a base, a tool turned 90 deg, a shoulder offset on axis 1 and
#: joint 5's zero 30 deg off.
MDH = """\
name: mdh tool
convention: mdh
units: {length: m, angle: deg}
base: {xyz: [0.3, 0.2, 0.1], rpy: [0, 0, 45]}
tool: {xyz: [0, 0.05, 0.12], rpy: [0, 90, 0]}
joints:
  - {alpha: 0,   a: 0,    d: 0.3,  limits: [-160, 160]}
  - {alpha: -90, a: 0.1,  d: 0,    theta: -90, limits: [-120, 120]}
  - {alpha: 0,   a: 0.6,  d: 0,    limits: [-150, 150]}
  - {alpha: -90, a: 0.12, d: 0.55, limits: [-200, 200]}
  - {alpha: 90,  a: 0,    d: 0,    theta: 30, limits: [-120, 120]}
  - {alpha: -90, a: 0,    d: 0.09, limits: [-300, 300]}
"""
#: A wrist whose axes 4-5 and 5-6 make 60 and 80 deg (not 90): some orientations are out
#: of reach, and at the shoulder singularity (W on axis 1) only some q1 admit a wrist.
WRITTEN = {"puma_mm": PUMA_MM, "mirrored": MIRRORED, "mdh": MDH, "skew": SKEW_WRIST}


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """name -> loaded Robot of each robot file above."""
    folder = tmp_path_factory.mktemp("audit_robots")
    return {
        name: load_robot(write_robot(folder, text, f"{name}.yaml"))
        for name, text in WRITTEN.items()
    }


def robot_named(name: str, written: dict):
    return written[name] if name in written else load_robot(name)


# ---------------------------------------------------------------- correct: must pass

MUST_PASS = [
    ("puma560", "correct.py:zero_to_two_pi"),
    ("puma560", "correct.py:all_turns"),
    ("puma560", "correct.py:in_limits_only"),
    ("puma560", "correct.py:in_limits_every_turn"),
    ("puma560", "correct.py:shuffled"),
    ("puma560", "correct.py:as_float32"),
    ("puma560", "correct.py:as_lists"),
    ("puma560", "correct.py:as_tuple"),
    ("puma560", "correct.py:empty_list_when_unreachable"),
    ("puma560", "correct.py:extra_out_of_limit_turns"),
    ("puma560", "correct.py:wrist_split"),
    # q4/q6 1e-4 off along the family at 1e-6 from the wrist singularity: the pose is
    # within 1e-10, yet verify said "original missing" (fixed: conditioning-aware q4/q6).
    ("puma560", "correct.py:wrist_split_near"),
    ("general6r", "correct.py:wrist_split_near"),
    ("puma560", "correct.py:same_list_mutated"),
    ("puma560", "correct.py:puma_sample"),
    # The sample's in-limit variant filters strictly: a value 1 ulp past a limit is
    # dropped. verify counted that as missing at the "at limits" cases (fixed).
    ("puma560", "correct.py:puma_sample_in_limits"),
    ("abb_irb2400", "correct.py:shoulder_turned"),
    ("abb_irb2400", "correct.py:wrist_split"),
    ("abb_irb2400", "correct.py:in_limits_every_turn"),
    ("kuka_kr6", "correct.py:shoulder_turned"),
    ("kuka_kr6", "correct.py:all_turns"),
    ("general6r", "correct.py:shoulder_turned"),
    ("general6r", "correct.py:wrist_split"),
    ("stanford", "correct.py:ik"),
    ("stanford", "correct.py:all_turns"),
    ("stanford", "correct.py:wrist_split"),
    ("stanford", "correct.py:in_limits_only"),
    ("puma_mm", "correct.py:puma_sample"),
    ("puma_mm", "correct.py:puma_sample_in_limits"),
    ("puma_mm", "correct.py:wrist_split"),
    ("puma_mm", "correct.py:as_float32"),
    ("mirrored", "correct.py:ik"),
    ("mirrored", "correct.py:wrist_split"),
    ("mirrored", "correct.py:in_limits_every_turn"),
    ("mdh", "correct.py:ik"),
    ("mdh", "correct.py:shoulder_turned"),
    ("mdh", "correct.py:wrist_split"),
]


@pytest.mark.parametrize(("robot", "target"), MUST_PASS)
def test_a_correct_implementation_passes(robot, target, written):
    report = run(robot_named(robot, written), target)
    assert counters(report) == {}, report["failures"][:3]
    assert report["passed"]


def _singular_case(robot, kind: str):
    """The first case of ``kind`` (pose (4, 4), sampled q (n,))."""
    cases = build_cases(robot, SAMPLES, 0)
    i = int(np.flatnonzero(cases.kind == kind)[0])
    return cases.T[i], cases.q[i]


@pytest.mark.parametrize("robot", ["puma560", "puma_mm", "mdh", "stanford"])
def test_the_wrist_split_target_returns_another_family_member(robot, written):
    """At the wrist singularity wrist_split's q4 differs from the reference's by 0.3 rad and
    the pose is exact: the must-pass run above tests a real alternative split."""
    r = robot_named(robot, written)
    T, _ = _singular_case(r, "wrist singular")
    ref = correct.reference(T, r.to_dict())
    got = correct.wrist_split(T, r.to_dict())
    moved = np.abs(np.angle(np.exp(1j * (got[:, 3] - ref[:, 3])))) > 0.29
    assert moved.any()
    e_t, e_r = pose_error(np.broadcast_to(T, (len(got), 4, 4)), ikcheck.fk(r, got))
    assert e_t.max() < 1e-9 and e_r.max() < 1e-9


@pytest.mark.parametrize("robot", ["puma560", "general6r"])
def test_the_near_wrist_target_is_off_in_joints_but_not_in_pose(robot):
    """At 1e-6 rad from the wrist singularity wrist_split_near's q4 is 1e-4 off the
    reference's while its pose is within 1e-9 rad and m."""
    r = load_robot(robot)
    T, _ = _singular_case(r, "wrist 1e-6 rad")
    ref = correct.reference(T, r.to_dict())
    got = correct.wrist_split_near(T, r.to_dict())
    assert np.abs(np.angle(np.exp(1j * (got[:, 3] - ref[:, 3])))).max() > 0.9e-4
    e_t, e_r = pose_error(np.broadcast_to(T, (len(got), 4, 4)), ikcheck.fk(r, got))
    assert e_t.max() < 1e-9 and e_r.max() < 1e-9


@pytest.mark.parametrize("robot", ["abb_irb2400", "kuka_kr6", "general6r", "mdh"])
def test_the_shoulder_target_returns_another_q1(robot, written):
    """At the shoulder singularity shoulder_turned's q1 is not the reference's, pose exact."""
    r = robot_named(robot, written)
    T, _ = _singular_case(r, "shoulder singular")
    assert solve(r, T).shoulder_singular[0]
    ref = correct.reference(T, r.to_dict())
    got = correct.shoulder_turned(T, r.to_dict())
    # No returned joint vector is one of the reference's (the reference picks q1 per
    # slot with the limits, so a turned q1 may meet another slot's q1, not its vector).
    d = np.abs(np.angle(np.exp(1j * (got[:, None, :] - ref[None, :, :])))).max(-1)
    assert d.min() > 0.1
    e_t, e_r = pose_error(np.broadcast_to(T, (len(got), 4, 4)), ikcheck.fk(r, got))
    assert e_t.max() < 1e-9 and e_r.max() < 1e-9


def test_out_of_limit_solutions_were_really_left_out_and_turns_added(written):
    """in_limits_only and all_turns do change the answer on the PUMA (limits and +-266 deg)."""
    r = load_robot("puma560")
    cases = build_cases(r, SAMPLES, 0)
    T = cases.T[0]
    full = correct.ik(T, r.to_dict())
    assert 0 < len(correct.in_limits_only(T, r.to_dict())) < len(full)
    assert len(correct.all_turns(T, r.to_dict())) > len(full)


def test_returning_both_coincident_boundary_branches_is_right():
    """At the boundary the two elbow branches are one configuration of the reference (a
    double root): returning it once or twice is right (docs/verify.md, point 3)."""
    report = run("puma560", "correct.py:both_boundary_branches")
    assert counters(report) == {} and report["passed"]


def test_in_limit_filter_at_the_shoulder_singularity_of_the_irb120():
    """The reference picks its shoulder-family q1 inside the limits when a member is (was:
    the natural q1 outside them, so an in-limit-only IK lost the family)."""
    report = run("abb_irb120", "correct.py:in_limits_only")
    assert counters(report) == {}


def test_the_reference_at_the_shoulder_singularity_of_a_skew_wrist(written):
    """At W on axis 1 the reference picks a q1 for which the skew wrist has a solution (was:
    one q1, no wrist for it, "orientation not reachable")."""
    report = run(written["skew"], "correct.py:ik")
    assert counters(report) == {}


def test_at_a_limit_a_configuration_is_optional_1e6_inside_it_is_not():
    """verify._clear_of_limits: a value at a limit is in or out by rounding; 1e-6 inside is
    inside; a joint whose limits span more than 2 pi has another turn inside."""
    from ikcheck.verification.checks import _clear_of_limits

    r = load_robot("puma560")  # q1 in +-160 deg, q6 in +-266 deg
    q = np.zeros((4, 6))
    q[0, 0] = r.upper[0]
    q[1, 0] = r.upper[0] - 1e-6
    q[2, 5] = r.upper[5]  # = -94 deg + 2 pi: -94 deg is well inside
    q[3, 0] = r.upper[0] + 1e-12  # 1 ulp-ish past the limit, as a strict filter sees it
    assert _clear_of_limits(r, q).tolist() == [False, True, True, False]


def test_the_reference_passes_at_the_exact_boundary_of_a_general_arm():
    """At the stretched/folded arm the elbow branches are a double root: a pose exact to
    rounding fixes q2, q3 only to ~sqrt(1e-16) (3e-6 rad seen on general6r, seed 1), so the
    exact-boundary cases are judged by family (verify fix): before, ikcheck's own reference
    failed there with missing configurations."""
    report = ikcheck.verify(
        load_robot("general6r"), str(AUDIT / "correct.py:ik"), samples=10, seed=1
    )
    assert counters(report) == {}
    assert any(f == "boundary" for f in _families(report, "general6r", 10, 1))


def _families(report, robot, samples, seed):
    """The family names verify gave the boundary cases (from a rerun of the checks)."""
    from ikcheck.verification.checks import run_checks

    r = load_robot(robot)
    cases = build_cases(r, samples, seed)
    ref = solve(r, cases.T)
    outcomes = [
        type("Outcome", (), {"status": "ok", "solutions": ref.q[i][ref.valid[i]]})
        for i in range(len(cases))
    ]
    checks = run_checks(r, cases, ref, outcomes, 1e-6, 1e-6)
    return set(checks.family[cases.kind == "boundary"])


@pytest.mark.parametrize("target", ["correct.py:ik", "correct.py:puma_sample"])
def test_tight_pose_tolerances_do_not_fail_a_correct_implementation(target):
    """--tol 1e-9: solutions exact to 1e-15 m must pass. At 1e-6 rad from a singularity a
    pose exact to rounding fixes the joints only to ~1e-8 rad, so the joint matching
    tolerance must not shrink with the pose tolerances (the pose check enforces those)."""
    report = run("puma560", target, tol_translation=1e-9, tol_rotation=1e-9)
    assert counters(report) == {}
    assert report["max_translation_error"] < 1e-14


def test_tight_pose_tolerances_still_catch_a_small_joint_error():
    report = run("puma560", "wrong.py:joint_off", tol_translation=1e-9, tol_rotation=1e-9)
    assert "wrong_solutions" in counters(report)


# ---------------------------------------------------------------- wrong: must fail

#: target -> (counters that must be > 0, counters that may also be > 0)
MUST_FAIL = {
    "joint_off": ({"wrong_solutions", "missing_configurations"}, {"original_missing"}),
    "translation_off": (
        {"wrong_solutions", "missing_configurations", "original_missing"},
        set(),
    ),
    "other_pose": ({"wrong_solutions", "missing_configurations", "original_missing"}, set()),
    "drops_one_in_limit": ({"missing_configurations", "original_missing"}, set()),
    "q6_sign_at_negative_q5": ({"wrong_solutions"}, {"missing_configurations", "original_missing"}),
    "q4_q6_swapped": ({"wrong_solutions", "missing_configurations", "original_missing"}, set()),
    "original_only": ({"missing_configurations"}, set()),
    "drops_one_quadrant": ({"missing_configurations", "original_missing"}, set()),
    # The widened q4/q6 tolerance near the wrist singularity must not take the flip for
    # the original.
    "one_wrist_branch_near_singular": ({"missing_configurations", "original_missing"}, set()),
}


@pytest.mark.parametrize("name", sorted(MUST_FAIL))
def test_a_wrong_implementation_fails_on_its_counters(name):
    must, may = MUST_FAIL[name]
    report = run("puma560", f"wrong.py:{name}")
    assert not report["passed"]
    assert must <= set(counters(report)) <= must | may, counters(report)


def test_one_joint_off_by_1e5_fails_in_one_configuration_only():
    """Exactly one wrong solution per reachable pose answered (the first configuration)."""
    report = run("puma560", "wrong.py:joint_off")
    answered = sum(
        k["cases"]
        for k in report["kinds"]
        if k["kind"] not in ("beyond reach", "W on axis 1, unreachable", "orientation unreachable")
    )
    assert report["totals"]["wrong_solutions"] == answered


def test_dropping_the_original_in_one_quadrant_fails_there_only():
    report = run("puma560", "wrong.py:drops_one_quadrant")
    bad = [q["signs"] for q in report["quadrants"] if q["failures"]]
    assert bad == [wrong.DROPPED_QUADRANT]
    assert report["totals"]["original_missing"] == next(
        q["cases"] for q in report["quadrants"] if q["signs"] == wrong.DROPPED_QUADRANT
    )


def test_the_original_alone_is_found_but_the_rest_is_missing():
    report = run("puma560", "wrong.py:original_only")
    assert report["totals"]["original_missing"] == 0
    assert report["totals"]["missing_configurations"] > report["totals"]["cases"]


@pytest.mark.parametrize("robot", ["puma_mm", "stanford", "mdh"])
def test_two_micrometres_is_wrong_in_any_length_unit(robot, written):
    """2e-6 m off fails on a robot file in mm too (tolerances are metres) and with a
    prismatic joint."""
    report = run(robot_named(robot, written), "wrong.py:translation_off")
    assert {"wrong_solutions", "original_missing"} <= set(counters(report))
    assert 1.5e-6 < report["max_translation_error"] < 3e-6


# ---------------------------------------------------------------- peers, where installed

#: Peer target -> bundled spherical-wrist 6R robots it models (benchmarks/peers.py).
PEER_ROBOTS = {
    "opw_ik.py": ("py_opw_kinematics", ["abb_irb2400", "abb_irb120", "kuka_kr6", "puma560"]),
    "eaik_ik.py": ("eaik", ["abb_irb2400", "abb_irb120", "kuka_kr6", "puma560"]),
    "ikgeo_ik.py": ("ik_geo", ["abb_irb2400", "abb_irb120", "kuka_kr6", "puma560", "general6r"]),
}


@pytest.mark.parametrize(
    ("target", "robot"), [(t, r) for t, (_, robots) in PEER_ROBOTS.items() for r in robots]
)
def test_a_peer_library_fails_only_at_singularities_and_the_boundary(target, robot):
    """Real IK libraries are correct on generic poses: verify must not fail them there.

    Their failures (see the audit report) are their own: EAIK and IK-Geo do not solve
    the wrist singularity, py-opw-kinematics drops the singular branch and returns
    coinciding boundary branches twice.
    """
    pytest.importorskip(PEER_ROBOTS[target][0])
    report = run(robot, str(PEERS / target))
    assert failing_kinds(report) <= SINGULAR_KINDS, failing_kinds(report)
    assert report["totals"]["crashes"] == report["totals"]["invalid_outputs"] == 0


def test_opw_passes_the_irb2400():
    pytest.importorskip("py_opw_kinematics")
    assert counters(run("abb_irb2400", str(PEERS / "opw_ik.py"))) == {}
