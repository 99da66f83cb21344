"""The outputs course platforms read: Gradescope's results.json (and the example
autograder, run on a fake /autograder tree) and JUnit XML."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from click.testing import CliRunner

from ikcheck.cli import main

ROOT = Path(__file__).parent.parent
SAMPLES = ROOT / "samples"
EXAMPLE = ROOT / "examples" / "gradescope"
IKCHECK = shutil.which("ikcheck", path=os.path.dirname(sys.executable)) or shutil.which("ikcheck")
#: The fields of results.json that Gradescope documents (autograder specifications).
TOP_FIELDS = {
    "score",
    "execution_time",
    "output",
    "output_format",
    "test_output_format",
    "test_name_format",
    "visibility",
    "stdout_visibility",
    "extra_data",
    "tests",
    "leaderboard",
}
TEST_FIELDS = {
    "score",
    "max_score",
    "status",
    "name",
    "name_format",
    "number",
    "output",
    "output_format",
    "tags",
    "visibility",
    "extra_data",
}
VISIBILITY = {"hidden", "after_due_date", "after_published", "visible"}
#: Small runs: 1 sample per quadrant (about 100 cases).
FAST = ["--samples", "1"]


def validate_gradescope(results: dict) -> None:
    """``results`` has only fields Gradescope documents, each of the documented type."""
    assert set(results) <= TOP_FIELDS, set(results) - TOP_FIELDS
    assert isinstance(results["score"], (int, float)) and not isinstance(results["score"], bool)
    assert results.get("visibility", "visible") in VISIBILITY
    assert results.get("stdout_visibility", "hidden") in VISIBILITY
    assert isinstance(results.get("output", ""), str)
    assert isinstance(results.get("extra_data", {}), dict)
    if "execution_time" in results:
        assert results["execution_time"] >= 0
    for test in results["tests"]:
        assert set(test) <= TEST_FIELDS, set(test) - TEST_FIELDS
        assert isinstance(test["name"], str) and test["name"]
        for key in ("score", "max_score"):
            assert isinstance(test[key], (int, float)) and not isinstance(test[key], bool)
        assert test.get("status", "passed") in ("passed", "failed")
        assert test.get("visibility", "visible") in VISIBILITY
        assert isinstance(test.get("output", ""), str)
    json.dumps(results, allow_nan=False)  # strict JSON


def _verify(tmp_path: Path, sample: str, *args: str) -> tuple[int, Path, Path]:
    gs, junit = tmp_path / "results.json", tmp_path / "report.xml"
    result = CliRunner().invoke(
        main,
        [
            "verify",
            "puma560",
            "--ik",
            str(SAMPLES / sample),
            *FAST,
            "--gradescope",
            str(gs),
            "--junit",
            str(junit),
            *args,
        ],
        catch_exceptions=False,
    )
    return result.exit_code, gs, junit


def test_gradescope_results_of_a_correct_and_a_buggy_ik(tmp_path):
    code, gs, _ = _verify(tmp_path, "puma560_ik.py")
    assert code == 0
    good = json.loads(gs.read_text())
    validate_gradescope(good)
    assert good["score"] == 100.0 and all(t["status"] == "passed" for t in good["tests"])
    assert sum(t["max_score"] for t in good["tests"]) == pytest.approx(100.0)
    assert good["extra_data"]["rubric"]["name"] == "ikcheck default"
    code, gs, _ = _verify(tmp_path, "buggy_missing_flip.py", "--gradescope-points", "10")
    assert code == 1
    bad = json.loads(gs.read_text())
    validate_gradescope(bad)
    assert 0 < bad["score"] < 10
    assert sum(t["score"] for t in bad["tests"]) == pytest.approx(bad["score"], abs=1e-3)
    assert sum(t["max_score"] for t in bad["tests"]) == pytest.approx(10.0)
    failed = {t["name"]: t["output"] for t in bad["tests"] if t["status"] == "failed"}
    # the unreachable poses are all answered right: that part counts at the reachable score
    assert "counts at" in failed.pop("No solution for unreachable poses")
    assert failed and all("First failing case: case " in text for text in failed.values())
    assert "ikcheck verify puma560 --ik" in bad["output"]  # how to reproduce it


def test_gradescope_results_when_the_ik_cannot_be_loaded(tmp_path):
    gs = tmp_path / "results.json"
    result = CliRunner().invoke(
        main, ["verify", "puma560", "--ik", str(tmp_path / "none.py"), "--gradescope", str(gs)]
    )
    assert result.exit_code == 2 and "Error: " in result.output
    results = json.loads(gs.read_text())
    validate_gradescope(results)
    assert results["score"] == 0.0 and "none.py" in results["output"]


def test_junit_one_testcase_per_check_first_failing_case_in_the_message(tmp_path):
    code, gs, junit = _verify(tmp_path, "buggy_elbow_sign.py")
    assert code == 1
    root = ET.parse(junit).getroot()
    report = CliRunner().invoke(
        main,
        ["verify", "puma560", "--ik", str(SAMPLES / "buggy_elbow_sign.py"), *FAST, "--json", "-"],
    )
    checks = json.loads(report.stdout)["checks"]
    cases = root.findall(".//testcase")
    assert [c.get("name") for c in cases] == [row["check"] for row in checks]
    for case, row in zip(cases, checks):
        failure = case.find("failure")
        assert (failure is not None) == (row["failures"] > 0), row
        if failure is not None:
            message = failure.get("message")
            assert message.startswith(f"{row['failures']} of {row['cases']} cases fail; first: ")
            assert "case " in message and failure.text
    suite = root.find("testsuite")
    assert suite.get("tests") == str(len(checks))
    assert suite.get("failures") == str(sum(r["failures"] > 0 for r in checks))


def test_junit_of_a_passing_ik_has_no_failure(tmp_path):
    code, _, junit = _verify(tmp_path, "puma560_ik.py")
    assert code == 0
    root = ET.parse(junit).getroot()
    assert root.findall(".//testcase") and not root.findall(".//failure")


# ------------------------------------------------------------------ the example autograder


def _fake_autograder(tmp_path: Path, submission: Path | None) -> Path:
    """A /autograder tree: source/ = examples/gradescope (as a teacher zips it), and the
    student's submission/ik.py (with the correct sample beside it, which the buggy
    samples import)."""
    root = tmp_path / "autograder"
    shutil.copytree(EXAMPLE, root / "source")
    config = root / "source" / "config.sh"
    config.write_text(config.read_text().replace('OPTIONS=""', 'OPTIONS="--samples 1"'))
    (root / "submission").mkdir(parents=True)
    if submission is not None:
        shutil.copy(submission, root / "submission" / "ik.py")
        shutil.copy(SAMPLES / "puma560_ik.py", root / "submission")
    return root


def _run_autograder(root: Path) -> dict:
    env = {**os.environ, "AUTOGRADER_ROOT": str(root), "IKCHECK": IKCHECK or ""}
    subprocess.run(
        [str(root / "source" / "run_autograder")],
        cwd=root,
        env=env,
        check=True,
        capture_output=True,
        timeout=600,
    )
    results = json.loads((root / "results" / "results.json").read_text())
    validate_gradescope(results)
    return results


@pytest.mark.skipif(IKCHECK is None, reason="the ikcheck console script is not installed")
def test_example_autograder_on_a_fake_autograder_tree(tmp_path):
    assert os.access(EXAMPLE / "run_autograder", os.X_OK)
    assert os.access(EXAMPLE / "setup.sh", os.X_OK)
    good = _run_autograder(_fake_autograder(tmp_path / "a", SAMPLES / "puma560_ik.py"))
    assert good["score"] == 100.0 and good["tests"]
    bad = _run_autograder(_fake_autograder(tmp_path / "b", SAMPLES / "buggy_unreachable.py"))
    assert 0 < bad["score"] < 100
    (failed,) = [t for t in bad["tests"] if t["status"] == "failed"]
    assert failed["name"] == "No solution for unreachable poses"
    missing = _run_autograder(_fake_autograder(tmp_path / "c", None))
    assert missing["score"] == 0.0 and "No ik.py in your submission" in missing["output"]
    broken = tmp_path / "d" / "broken.py"
    broken.parent.mkdir()
    broken.write_text("def ik(T, robot):\n    return (\n")
    not_loaded = _run_autograder(_fake_autograder(tmp_path / "d", broken))
    assert not_loaded["score"] == 0.0 and "could not verify" in not_loaded["output"]
