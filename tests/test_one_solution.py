"""verify --solutions one, start configurations (f(T, robot, q0), --start), per-call times."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import ikcheck
from ikcheck.cli import main
from ikcheck.verification.starts import parse_start, start_configurations

HERE = Path(__file__).resolve().parent
TARGETS = HERE / "one_solution" / "targets.py"
SAMPLE = HERE.parent / "samples" / "puma560_ik.py"
FAST = {"samples": 2}


def _verify(function: str, **options):
    return ikcheck.verify("puma560", f"{TARGETS}:{function}", **{**FAST, **options})


def test_a_correct_one_configuration_ik_passes_with_one_and_fails_with_all():
    one = _verify("one_config", solutions="one")
    assert one["passed"], one["totals"]
    assert one["success"]["success_rate"] == 100.0 and one["totals"]["unsolved"] == 0
    assert one["information"]["missing_configurations"] > 0  # information, not a failure
    assert sum(one["chosen_configurations"].values()) >= one["success"]["required"]
    assert all("success_rate" in q for q in one["quadrants"] + one["kinds"])
    every = _verify("one_config")
    assert not every["passed"] and every["totals"]["missing_configurations"] > 0
    assert "unsolved" not in every["totals"] and "success" not in every


def test_a_row_off_the_pose_fails_with_wrong_solutions():
    r = _verify("off_pose", solutions="one")
    assert not r["passed"]
    assert r["totals"]["wrong_solutions"] > 0 and r["totals"]["unsolved"] > 0
    assert r["success"]["success_rate"] < 10


def test_min_success_lets_a_solver_fail_sometimes(tmp_path):
    # no solution for one pose in five (by the pose's bits): a numeric solver's misses
    f = tmp_path / "sometimes.py"
    f.write_text(
        f"import sys\nsys.path.insert(0, {str(TARGETS.parent)!r})\n"
        "import numpy as np\nfrom targets import one_config\n"
        "def ik(T, robot):\n"
        "    if int(abs(T[0, 3]) * 1e6) % 5 == 0:\n"
        "        return np.zeros((0, 6))\n"
        "    return one_config(T, robot)\n"
    )
    strict = ikcheck.verify("puma560", str(f), solutions="one", **FAST)
    rate = strict["success"]["success_rate"]
    assert not strict["passed"] and 60 < rate < 95, rate
    assert strict["totals"]["unsolved"] > 0
    lenient = ikcheck.verify("puma560", str(f), solutions="one", min_success=rate - 1, **FAST)
    assert lenient["passed"] and lenient["totals"]["unsolved"] == strict["totals"]["unsolved"]


def test_a_boundary_case_without_solution_is_a_note_not_an_unsolved_pose():
    r = ikcheck.verify(
        "puma560", str(HERE / "independent_iks" / "puma_unclamped.py"), solutions="one", samples=3
    )
    assert r["passed"] and r["totals"]["unsolved"] == 0
    boundary = [n for n in r["notes"] if n["kind"] == "boundary"]
    assert boundary, "seed 0 has boundary cases where the unclamped IK returns nothing"
    strict = ikcheck.verify(
        "puma560",
        str(HERE / "independent_iks" / "puma_unclamped.py"),
        solutions="one",
        samples=3,
        strict=True,
    )
    assert not strict["passed"] and strict["totals"]["unsolved"] > 0


def test_start_near_requires_the_original_back():
    near = _verify("nearest", solutions="one", start="near:0.05")
    assert near["passed"], near["totals"]
    assert near["start"] == {"mode": "near", "radius": 0.05}
    ignores = _verify("first_of_all", solutions="one", start="near:0.05")
    assert not ignores["passed"] and ignores["totals"]["original_missing"] > 0
    assert ignores["totals"]["unsolved"] == 0  # every pose solved, just not by the original
    failing = ignores["failures"][0]
    assert failing["start"] is not None and len(failing["start"]) == 6
    random = _verify("first_of_all", solutions="one")
    assert random["passed"] and random["information"]["original_missing"] > 0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_solver_stopping_along_the_fold_has_the_original_back(seed):
    """At the stretched arm a numerical solver stops anywhere within sqrt(jtol) along the
    fold, its wrist making up for the arm's turn by up to ~turn / |sin q5| in q4 and q6:
    still the original's configuration (on main before the fix, 1-6 boundary cases of each
    seed failed with original_missing)."""
    report = ikcheck.verify(
        "puma560", f"{TARGETS}:fold_drift", solutions="one", start="near:0.1", seed=seed
    )
    boundary = [f for f in report["failures"] if f["kind"] == "boundary"]
    assert boundary == [], [(f["case"], f["problems"]) for f in boundary]
    assert report["totals"]["wrong_solutions"] == 0
    # the target did stop along the fold: its rows there miss the pose by ~FOLD_DRIFT^2
    assert 1e-8 < report["max_translation_error"] < 1e-6


def test_starts_are_in_the_limits_reproducible_and_do_not_change_the_cases():
    robot = ikcheck.load_robot("puma560")
    q = np.zeros((50, 6))
    q[::7] = np.nan
    a = start_configurations(robot, q, parse_start("random"), 3)
    assert np.array_equal(a, start_configurations(robot, q, parse_start("random"), 3))
    assert ((a >= robot.lower) & (a <= robot.upper)).all()
    near = start_configurations(robot, q, parse_start("near:0.1"), 3)
    has = ~np.isnan(q).any(axis=1)
    assert (np.abs(near[has]) <= 0.1 + 1e-12).all() and np.isfinite(near).all()
    with pytest.raises(ikcheck.IkcheckError, match="near:RAD"):
        parse_start("near:-1")
    one = ikcheck.verify("puma560", str(SAMPLE), samples=1, start="near:0.1")
    two = ikcheck.verify("puma560", str(SAMPLE), samples=1)
    assert one["failures"] == two["failures"] == [] and one["totals"] == two["totals"]


def test_an_ik_cmd_program_gets_the_q0_field(tmp_path):
    prog = tmp_path / "echo_q0.py"
    prog.write_text(
        "import json, sys\n"
        "for line in sys.stdin:\n"
        "    m = json.loads(line)\n"
        "    if 'T' in m:\n"
        "        print(json.dumps({'id': m['id'], 'solutions': [m['q0']]}), flush=True)\n"
    )
    from ikcheck.sandbox.target import Command, TargetSession

    robot = ikcheck.load_robot("puma560")
    starts = np.arange(18.0).reshape(3, 6) / 10
    with TargetSession(Command(f"python3 {prog}"), robot) as session:
        run = session.run(np.stack([np.eye(4)] * 3), starts=starts)
    assert [o.status for o in run.outcomes] == ["ok"] * 3
    assert np.array_equal(np.vstack([o.solutions for o in run.outcomes]), starts)


def test_three_argument_dispatch():
    from ikcheck.sandbox.worker import positional_arity

    def f3(T, robot, q0): ...
    def f3_default(T, robot, q0=None): ...
    def f2_option(T, robot, tol=1e-9): ...
    def f_args(*args): ...

    assert [positional_arity(f) for f in (f3, f3_default, f2_option, f_args)] == [3, 3, 2, 2]


def test_the_per_call_time_of_a_50_us_ik_holds_the_call():
    # the IK busy-waits 50 µs by time.perf_counter and returns a constant: every call's
    # time, measured in the worker around the call, is at least that, whatever the load.
    # How close above it lies is the machine's business (benchmarks/, not a test).
    r = _verify("busy_50us", solutions="one")
    t = r["call_time_us"]
    assert t["calls"] == r["totals"]["cases"] and t["measured_by"] == "worker"
    assert 50.0 <= t["median"] <= t["p95"] <= t["max"], t


def test_cli_solutions_one_and_call_time_only_with_timings(tmp_path):
    args = ["verify", "puma560", "--ik", f"{TARGETS}:one_config", "--samples", "1"]
    result = CliRunner().invoke(main, [*args, "--solutions", "one", "--json", str(tmp_path / "a")])
    assert result.exit_code == 0, result.output
    assert "solutions one: 100.0%" in result.output and "per call: median" in result.output
    report = json.loads((tmp_path / "a").read_text())
    assert report["solutions"] == "one" and "call_time_us" not in report
    result = CliRunner().invoke(main, [*args, "--timings", "--json", str(tmp_path / "b")])
    assert result.exit_code == 1
    assert "call_time_us" in json.loads((tmp_path / "b").read_text())
    bad = CliRunner().invoke(main, [*args, "--start", "close"])
    assert bad.exit_code == 2 and "near:RAD" in bad.output


def test_grade_scores_a_one_solution_report_by_what_one_requires():
    from ikcheck.grading.results import report_object

    good = report_object("good", _verify("one_config", solutions="one"))
    assert good["score"] == 100.0 and good["reason"] == ""
    assert "call_time_us" not in good  # run-dependent: never in grade's JSON
    bad = report_object("bad", _verify("off_pose", solutions="one"))
    assert bad["score"] < 50 and "unsolved poses" in bad["reason"]
    assert "success rate" in bad["reason"]
