"""Notes only where rounding truly decides, and fixed-slot answers with NaN slots judged.

``tests/boundary_bugs/`` holds IKs written for these tests (not copies of ``samples/``):
``puma_special_cases.py``, a PUMA 560 IK whose special branch at a double root can drop
a wrist flip, an elbow branch or the other shoulder (a defect that shows nowhere else),
and ``puma_slots.py``, a fixed-slot IK (8 rows, NaN where a configuration does not exist)
with injected defects.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from helpers import INDEPENDENT_DIR, INDEPENDENT_IKS

import ikcheck
from ikcheck.sandbox.target import Command
from ikcheck.solver.reference import solve
from ikcheck.verification.checks import COUNTERS, run_checks
from ikcheck.verification.sampling import build_cases

HERE = Path(__file__).resolve().parent / "boundary_bugs"
sys.path.insert(0, str(HERE))
import puma_slots  # noqa: E402
import puma_special_cases  # noqa: E402

#: The seeds at which each boundary defect must fail (default samples: every run has
#: stretched-arm and shoulder-cylinder cases).
SEEDS = range(20)


def _failing(report: dict) -> dict:
    return {k: v for k, v in report["totals"].items() if k in COUNTERS and v}


def test_the_special_case_ik_without_a_defect_passes():
    for seed in range(3):
        report = ikcheck.verify("puma560", puma_special_cases.make_ik(), seed=seed)
        assert report["passed"], (seed, _failing(report), report["failures"][:1])


@pytest.mark.parametrize("bug", puma_special_cases.BUGS)
def test_a_defect_only_at_the_double_root_fails_at_every_seed(bug):
    """Before issue 19 each of these passed at every seed, its missing configurations
    reported as notes ("right either way; clamping the cosine returns them")."""
    target = puma_special_cases.make_ik(bug)
    for seed in SEEDS:
        report = ikcheck.verify("puma560", target, seed=seed)
        failing = _failing(report)
        assert not report["passed"] and failing.get("missing_configurations"), (seed, failing)
        assert {f["kind"] for f in report["failures"]} == {"boundary"}, seed


def _noted_with_their_arm_returned(robot_name: str, ik, seed: int = 0) -> list:
    """Run ``ik`` in-process on verify's cases and return every noted (rounding-decided)
    missing configuration whose q1..q3 some returned row has (within 1e-3 rad)."""
    robot = ikcheck.load_robot(robot_name)
    cases = build_cases(robot, 3, seed=seed, solve=solve)
    ref = solve(robot, cases.T)
    outcomes = []
    with np.errstate(all="ignore"):
        for T in cases.T:
            rows = np.asarray(ik(T.copy()), dtype=float).reshape(-1, 6)
            rows = rows[~np.isnan(rows).all(axis=1)]
            status = "ok" if np.isfinite(rows).all() else "invalid"
            outcomes.append(SimpleNamespace(status=status, solutions=rows))
    c = run_checks(robot, cases, ref, outcomes, 1e-6, 1e-6)
    bad = []
    for i, k in zip(*np.nonzero(c.noted_missing)):
        rows = c.solutions[c.owner == i]
        d = np.abs(np.angle(np.exp(1j * (rows[:, :3] - ref.q[i, k, :3]))))
        if len(rows) and (d <= 1e-3).all(axis=1).any():
            bad.append((int(i), str(ref.config[i][k])))
    return bad, int(np.count_nonzero(c.notes))


def _sample(name: str):
    import importlib.util

    root = Path(__file__).resolve().parents[1] / "samples"
    path = next(root.rglob(f"{name}.py"))
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.path.insert(0, str(path.parent))
    spec.loader.exec_module(module)
    robot = ikcheck.load_robot("ur5" if "ur5" in name else "puma560").to_dict()
    return lambda T: module.ik(T, robot)


@pytest.mark.parametrize(
    "name, robot, make",
    [
        *[(f"special {b}", "puma560", (lambda b=b: puma_special_cases.make_ik(b))) for b in
          puma_special_cases.BUGS],
        ("buggy_missing_flip", "puma560", lambda: _sample("buggy_missing_flip")),
        ("buggy_elbow_sign", "puma560", lambda: _sample("buggy_elbow_sign")),
        ("buggy_atan", "puma560", lambda: _sample("buggy_atan")),
        ("buggy_ur5_wrist_sign", "ur5", lambda: _sample("buggy_ur5_wrist_sign")),
    ],
)
def test_no_note_blames_rounding_for_a_configuration_whose_arm_was_returned(name, robot, make):
    bad, _ = _noted_with_their_arm_returned(robot, make())
    assert bad == [], (name, bad[:5])


# ---------------------------------------------------------------- fixed-slot answers


def _slots(bug=None, **options):
    return ikcheck.verify("puma560", puma_slots.make_ik(bug), seed=0, samples=2, **options)


def test_a_fixed_slot_ik_with_nan_slots_passes_and_its_nan_rows_are_counted():
    report = _slots()
    t = report["totals"]
    assert report["passed"] and t["invalid_outputs"] == 0, _failing(report)
    # the unreachable poses get 8 NaN rows: answered with nothing, and counted
    unreachable = sum(k["cases"] for k in report["kinds"] if "unreachable" in k["kind"]
                      or k["kind"] == "beyond reach")
    assert t["nan_rows"] == 8 * unreachable > 0
    assert report["checks"][3]["failures"] == 0  # "2. unreachable: none"


def test_strict_makes_nan_slots_invalid_outputs():
    report = _slots(strict=True)
    t = report["totals"]
    assert not report["passed"] and t["invalid_outputs"] == t["nan_rows"] // 8 > 0
    assert any("entirely NaN" in p for f in report["failures"] for p in f["problems"])


@pytest.mark.parametrize(
    "bug, counter",
    [("atan", "wrong_solutions"), ("nan_flip", "missing_configurations"),
     ("duplicate", "duplicates")],
)
def test_the_defects_of_a_fixed_slot_ik_show_under_their_counters(bug, counter):
    report = _slots(bug)
    t = report["totals"]
    assert not report["passed"] and t[counter] > 0 and t["invalid_outputs"] == 0, t


@pytest.mark.parametrize("bug", ["partial_nan", "inf"])
def test_a_row_mixing_nan_and_numbers_or_an_inf_is_still_invalid(bug):
    report = _slots(bug)
    t = report["totals"]
    reachable = sum(k["cases"] for k in report["kinds"]) - t["nan_rows"] // 8
    assert t["invalid_outputs"] == reachable > 0 and t["wrong_solutions"] == 0, t


PROGRAM = """\
import json, math, sys
sys.path.insert(0, {here!r})
import numpy as np
import puma_slots
ik = puma_slots.make_ik({bug!r})
sys.stdin.readline()
for line in sys.stdin:
    req = json.loads(line)
    rows = ik(np.array(req["T"])).tolist()
    # NaN as Python's json writes it, or null
    rows = [[None if {null} and math.isnan(x) else x for x in r] for r in rows]
    print(json.dumps({{"id": req["id"], "solutions": rows}}), flush=True)
"""


@pytest.mark.parametrize("null", [False, True])
def test_an_ik_cmd_program_may_answer_nan_or_null_slots(tmp_path, null):
    prog = tmp_path / "slots.py"
    prog.write_text(PROGRAM.format(here=str(HERE), bug=None, null=null))
    report = ikcheck.verify("puma560", Command(f"{sys.executable} {prog}"), seed=0, samples=1)
    assert report["passed"] and report["totals"]["nan_rows"] > 0, _failing(report)
    prog.write_text(PROGRAM.format(here=str(HERE), bug="partial_nan", null=null))
    report = ikcheck.verify("puma560", Command(f"{sys.executable} {prog}"), seed=0, samples=1)
    assert report["totals"]["invalid_outputs"] > 0
    assert json.dumps(report)  # strict JSON still


# ---------------------------------------------------------------- the correct IKs


@pytest.mark.parametrize("name", sorted(INDEPENDENT_IKS))
def test_strict_fails_a_correct_ik_exactly_at_its_noted_cases(name):
    """The in-suite part of ``check_seeds.py --seeds 50 --strict``: the stricter notes
    leave every correct IK passing, and --strict still counts exactly the notes."""
    target = f"{INDEPENDENT_DIR / name}.py:ik"
    lenient = ikcheck.verify(INDEPENDENT_IKS[name], target, seed=1, samples=3)
    strict = ikcheck.verify(INDEPENDENT_IKS[name], target, seed=1, samples=3, strict=True)
    assert lenient["passed"], _failing(lenient)
    noted = {n["case"] for n in strict["notes"]}
    assert noted == {n["case"] for n in lenient["notes"]}
    assert {f["case"] for f in strict["failures"]} == noted
    assert strict["passed"] == (not noted)
