"""verify on UR-family and general 6R IKs written independently of ikcheck (tests/independent_iks).

Three correct UR IKs in different styles (``ur_classic``: loops, unclamped reach;
``ur_vectorized``: the 8 configurations as arrays, clamped, NaN slots;
``ur_per_config``: one call per configuration's flags) must pass; each of their bug
variants must fail. The peers (EAIK on the UR5, ssik on general6r_16) run only where
installed. Every run uses few samples per quadrant (a fraction of a second each); the
sweeps over many seeds are ``tests/independent_iks/check_seeds.py`` (README there).
"""

from __future__ import annotations

import os
import sys
import textwrap
from pathlib import Path

import pytest

import ikcheck
from ikcheck.verification.checks import COUNTERS

ROOT = Path(__file__).resolve().parent.parent
IKS = ROOT / "tests" / "independent_iks"
sys.path.insert(0, str(IKS))

SAMPLES = 2
STYLES = ("ur_classic", "ur_vectorized", "ur_per_config")


def counters(report: dict) -> dict:
    return {k: v for k, v in report["totals"].items() if k in COUNTERS and v}


def bug_target(tmp_path, module: str, bug: str | None) -> str:
    """A target file whose ``ik`` is ``module.make_ik(bug)``."""
    path = tmp_path / f"{module}_{bug}.py"
    path.write_text(
        textwrap.dedent(f"""\
        import sys
        sys.path.insert(0, {str(IKS)!r})
        from {module} import make_ik
        ik = make_ik({bug!r})
        """),
        encoding="utf-8",
    )
    return f"{path}:ik"


@pytest.mark.parametrize("robot", ["ur5", "ur3e", "ur10e"])
@pytest.mark.parametrize("module", STYLES)
def test_an_independent_ur_ik_passes(module, robot):
    report = ikcheck.verify(robot, f"{IKS / module}.py:ik", samples=SAMPLES, seed=3)
    assert report["passed"], counters(report)


@pytest.mark.parametrize(
    "robot, seed, case, kind",
    [
        # the UR5's shoulder cylinder: P a few ulps from it, q1 a double root
        ("ur5", 0, 691, "shoulder singular"),
        ("ur5", 0, 701, "shoulder 1e-9 m"),
        # q = 0: both shoulders' planar arms stretched, the right one (wrist singular)
        # inside its reach to rounding, the left one outside
        ("ur5", 0, 640, "special values (0, +-pi/2)"),
        # q3 = -360 deg: the reference's copy of the original at q3 = 1.3e-7 rad
        ("ur3e", 0, 824, "at limits"),
    ],
)
def test_an_unclamped_ur_ik_is_right_where_rounding_decides(robot, seed, case, kind):
    """ur_classic returns no branch whose cosine or radicand is off [-1, 1] / negative by an
    ulp. Before the UR's shoulder cylinder was a fold, before a UR branch on its fold
    stopped showing another branch's, and before the original's configuration was on
    the fold with it, each of these cases failed (missing configurations): now they are
    notes, and strict counts them."""
    target = f"{IKS / 'ur_classic'}.py:ik"
    report = ikcheck.verify(robot, target, seed=seed, case=case)
    assert report["case"]["kind"] == kind
    assert report["passed"], report["failures"]
    assert {n["case"] for n in report["notes"]} == {case}
    strict = ikcheck.verify(robot, target, seed=seed, case=case, strict=True)
    assert not strict["passed"]


def test_the_rounding_cases_of_the_ur_are_notes_and_strict_counts_them():
    target = f"{IKS / 'ur_classic'}.py:ik"
    report = ikcheck.verify("ur5", target, samples=SAMPLES, seed=0)
    assert report["passed"], counters(report)
    noted = {n["case"] for n in report["notes"]}
    assert noted
    kinds = {k["kind"]: k for k in report["kinds"]}
    assert kinds["shoulder singular"]["cases"]
    strict = ikcheck.verify("ur5", target, samples=SAMPLES, seed=0, strict=True)
    assert {f["case"] for f in strict["failures"]} == noted


#: module -> bug -> the counters it must trip (at least one of them).
UR_BUGS = {
    "elbow_sign": {"wrong_solutions", "missing_configurations"},
    "missing_flip": {"missing_configurations"},
    "atan": {"wrong_solutions", "missing_configurations"},
    "unreachable": {"unreachable_with_solutions"},
    "duplicates": {"duplicates"},
    "inner_boundary": {"missing_configurations", "original_missing"},
    "q6_threshold": {"wrong_solutions", "original_missing"},
    "wrist_sign": {"wrong_solutions", "missing_configurations"},
}


@pytest.mark.parametrize("bug", sorted(UR_BUGS))
@pytest.mark.parametrize("module", STYLES)
def test_each_ur_bug_fails(tmp_path, module, bug):
    report = ikcheck.verify("ur5", bug_target(tmp_path, module, bug), samples=SAMPLES, seed=1)
    assert not report["passed"]
    assert UR_BUGS[bug] & set(counters(report)), counters(report)


def test_q5_from_an_unclamped_acos_fails(tmp_path):
    """acos((z1 . p - off) / d6) is NaN at q5 = 0 when rounding puts the cosine above 1: no
    solution at a pose that is no fold (every pose has its q5)."""
    report = ikcheck.verify("ur5", bug_target(tmp_path, "ur_classic", "q5_acos"), seed=1)
    assert not report["passed"]
    assert "missing_configurations" in counters(report)


def test_the_eaik_peer_fails_only_where_it_is_known_to(tmp_path):
    """EAIK flags as least squares (dropped) its rows at the wrist singularity, the shoulder
    cylinder and within ~1e-6 of the elbow's fold: failures there, none elsewhere."""
    pytest.importorskip("eaik")
    report = ikcheck.verify("ur5", f"{IKS / 'ur_eaik'}.py:ik", samples=SAMPLES, seed=0)
    assert report["totals"]["wrong_solutions"] == 0
    failing = {k["kind"] for k in report["kinds"] if k["failures"]}
    assert "quadrant" not in failing


@pytest.mark.skipif(os.environ.get("IKCHECK_SLOW_PEERS") != "1", reason="ssik prepares ~2 min")
def test_the_ssik_peer_passes_the_general_6r_16():
    """ssik's Raghavan-Roth solver (its preparation cached on disk after the first run)."""
    pytest.importorskip("ssik")
    report = ikcheck.verify(
        "general6r_16", f"{IKS / 'g6r_ssik'}.py:ik", samples=1, seed=0, load_timeout=300.0
    )
    assert report["passed"], counters(report)
