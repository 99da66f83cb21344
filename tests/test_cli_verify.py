"""``ikcheck verify``: exit status, tables vs JSON streams, --save-failures, --ik-cmd, errors."""

from __future__ import annotations

import io
import json
import sys
from pathlib import Path

import pytest

from ikcheck.model.poses import poses_from_file
from ikcheck.model.robot import load_robot
from ikcheck.solver.geometry import robot_geometry

TARGETS = Path(__file__).resolve().parent / "targets"
REF = TARGETS / "ref_ik.py"
CMD = TARGETS / "ref_ik_cmd.py"
FAST = ("--samples", "1")


def test_a_correct_ik_passes_with_exit_0_and_json_alone_on_stdout(invoke):
    result = invoke(
        "verify", "puma560", "--ik", f"{REF}:ik", *FAST, "--json", "-", catch_exceptions=False
    )
    assert result.exit_code == 0, result.stderr
    report = json.loads(result.stdout)  # nothing but the JSON on stdout
    assert report["passed"] and report["robot"] == "PUMA 560"
    assert "timing" not in report  # run-dependent: only with --timings
    assert "PASSED" in result.stderr and "Checks" in result.stderr
    assert "Coverage: 64/64 sign quadrants" in result.stderr


def test_a_failing_ik_exits_1_and_shows_its_failing_quadrants_and_cases(invoke, tmp_path):
    saved = tmp_path / "failures.yaml"
    out = tmp_path / "report.json"
    result = invoke(
        "verify",
        "puma560",
        "--ik",
        f"{REF}:elbow_sign_error",
        *FAST,
        "--json",
        str(out),
        "--save-failures",
        str(saved),
        "--timings",
    )
    assert result.exit_code == 1, result.stderr
    text = result.stdout
    assert "FAILED" in text and "Failing quadrants" in text and "Failing case" in text
    assert "joints in deg, pose in m" in text and "expected q" in text and "wrong" in text
    report = json.loads(out.read_text())
    assert report["totals"]["wrong_solutions"] > 0 and "timing" in report
    # Every failing pose, read back by the pose reader that `ikcheck solve --poses` uses.
    poses = poses_from_file(load_robot("puma560"), saved)
    assert len(poses) == report["failing_cases"]
    first = report["failures"][0]
    assert abs(poses[0] - first["pose"]).max() < 1e-12


def test_save_failures_with_no_failure_writes_an_empty_list(invoke, tmp_path):
    saved = tmp_path / "none.yaml"
    result = invoke(
        "verify", "puma560", "--ik", f"{REF}:shifted_turns", *FAST, "--save-failures", str(saved)
    )
    assert result.exit_code == 0, result.stderr
    assert "0 failing pose(s) written" in result.stderr
    import yaml

    assert yaml.safe_load(saved.read_text()) == []


def test_ik_cmd_program_and_malformed_answers(invoke):
    good = invoke("verify", "puma560", "--ik-cmd", f"{sys.executable} {CMD}", *FAST, "--json", "-")
    assert good.exit_code == 0, good.stderr
    bad = invoke(
        "verify", "puma560", "--ik-cmd", f"{sys.executable} {CMD} garbage", *FAST, "--json", "-"
    )
    assert bad.exit_code == 1
    totals = json.loads(bad.stdout)["totals"]
    assert totals["invalid_outputs"] > 0
    assert totals["missing_configurations"] == totals["original_missing"] == 0  # counted once


def test_same_seed_same_json_other_seed_other_cases(invoke):
    args = ("verify", "puma560", "--ik", f"{REF}:one_configuration", *FAST, "--json", "-")
    a, b = invoke(*args, "--seed", "7"), invoke(*args, "--seed", "7")
    c = invoke(*args, "--seed", "8")
    assert a.exit_code == b.exit_code == c.exit_code == 1
    assert a.stdout == b.stdout
    assert json.loads(a.stdout)["failures"] != json.loads(c.stdout)["failures"]


def test_help_states_the_defaults(invoke):
    result = invoke("verify", "--help")
    assert result.exit_code == 0
    for text in (
        "--tol-translation",
        "--tol-rotation",
        "1e-06",
        "--samples",
        "default: 10",
        "--seed",
        "--timeout",
        "default: 2.0",
        "--load-timeout",
        "--memory-mb",
        "--save-failures",
        "--ik-cmd",
    ):
        assert text in result.stdout


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((), 'Error: give the IK to test with exactly one of --ik TARGET or --ik-cmd "COMMAND"'),
        (
            ("--ik", "a.py", "--ik-cmd", "prog"),
            'Error: give the IK to test with exactly one of --ik TARGET or --ik-cmd "COMMAND"',
        ),
    ],
)
def test_usage_errors_exit_2(invoke, args, message):
    result = invoke("verify", "puma560", *args)
    assert result.exit_code == 2
    assert result.stderr.strip().splitlines()[-1] == message


def test_a_robot_without_a_reference_ik_is_refused(invoke, robot_file):
    path = robot_file(FIVE_JOINTS)
    result = invoke("verify", str(path), "--ik", f"{REF}:ik")
    assert result.exit_code == 2
    reason = robot_geometry(load_robot(path)).message
    assert result.stderr.strip() == f"Error: Five joints: cannot verify IK for this robot: {reason}"


#: A robot no reference IK covers (5 joints).
FIVE_JOINTS = """name: Five joints
units: {length: m, angle: deg}
joints:
  - {a: 0, alpha: 90, d: 0.3}
  - {a: 0.4}
  - {a: 0.3}
  - {alpha: 90}
  - {d: 0.1}
"""


def test_a_target_that_cannot_be_loaded_exits_2(invoke, tmp_path):
    missing = invoke("verify", "puma560", "--ik", str(tmp_path / "nope.py"), *FAST)
    assert missing.exit_code == 2
    line = missing.stderr.strip()
    assert line.startswith("Error: ") and "nope.py" in line and "Traceback" not in missing.stderr
    broken = tmp_path / "broken.py"
    broken.write_text("def ik(T:\n")
    syntax = invoke("verify", "puma560", "--ik", str(broken), *FAST)
    assert syntax.exit_code == 2 and syntax.stderr.startswith("Error: ")
    nofunc = invoke("verify", "puma560", "--ik", f"{REF}:not_there", *FAST)
    assert nofunc.exit_code == 2 and "not_there" in nofunc.stderr


def test_unknown_robot_and_bad_options_exit_2(invoke):
    assert invoke("verify", "no-such-robot", "--ik", f"{REF}:ik").exit_code == 2
    assert invoke("verify", "puma560", "--ik", f"{REF}:ik", "--samples", "0").exit_code == 2
    assert invoke("verify", "puma560", "--ik", f"{REF}:ik", "--tol-rotation", "-1").exit_code == 2


HOSTILE = TARGETS / "hostile_ik.py"


@pytest.mark.parametrize(
    ("name", "counter"),
    [
        ("raises", "crashes"),
        ("sleeps", "timeouts"),
        ("allocates", "crashes"),  # or a timeout, when filling memory outlasts --timeout
        ("returns_nan", "invalid_outputs"),
        ("returns_string", "invalid_outputs"),
        ("prints", None),
        ("mutates", None),
        ("calls_sys_exit", "crashes"),
        ("calls_os_exit", "crashes"),
    ],
)
def test_hostile_implementations_are_counted_and_verification_goes_on(invoke, name, counter):
    # a short call limit only where calls hang (1000 s each): elsewhere a loaded machine's
    # slow call must not count as a timeout
    timeout = "0.5" if name == "sleeps" else "30"
    result = invoke(
        "verify",
        "puma560",
        "--ik",
        f"{HOSTILE}:{name}",
        *FAST,
        "--timeout",
        timeout,
        "--memory-mb",
        "400",
        "--json",
        "-",
    )
    report = json.loads(result.stdout)  # ikcheck's stdout is its JSON alone, intact
    failing = {k: v for k, v in report["totals"].items() if k not in ("cases", "solutions") and v}
    if counter is None:
        assert result.exit_code == 0 and failing == {}
    else:
        assert result.exit_code == 1
        if name == "allocates":  # a crash, or a timeout when filling memory outlasts --timeout
            assert failing and set(failing) <= {"crashes", "timeouts"}
        else:
            assert set(failing) == {counter}
        assert sum(failing.values()) < report["totals"]["cases"] / 4  # only the bad poses
    assert "Traceback" not in result.stderr
    if name == "prints":
        assert report["tested_output"]["stdout"]["bytes"] > 2**21
        assert report["tested_output"]["stderr"]["bytes"] > 2**21


def test_total_timeout_bounds_a_run_where_every_call_hangs(invoke):
    """Every call sleeps 1000 s: the run ends (97 cases x 0.2 s would be 19 s; the total
    limit cuts it at 1 s), every case a timeout, most of them cut by the total limit."""
    result = invoke(
        "verify",
        "puma560",
        "--ik",
        f"{HOSTILE}:hangs",
        *FAST,
        "--timeout",
        "0.2",
        "--total-timeout",
        "1",
        "--json",
        "-",
    )
    assert result.exit_code == 1
    report = json.loads(result.stdout)
    totals = report["totals"]
    assert totals["timeouts"] == totals["cases"] and totals["solutions"] == 0
    assert "total time limit of 1 s" in json.dumps(report["failures"])


def test_an_ik_that_always_hangs_is_given_up_and_the_report_says_so(invoke, monkeypatch):
    """Five timeouts in a row end the calls; every case counts as a timeout; the JSON's
    ``stopped_early`` and the table say why; progress lines reach a stderr that is not a
    terminal (the CliRunner's), at the rate of ``PROGRESS_LINE_SECONDS`` (0 here)."""
    monkeypatch.setattr("ikcheck.cli.common.PROGRESS_LINE_SECONDS", 0.0)
    result = invoke("verify", "puma560", "--ik", f"{HOSTILE}:hangs", *FAST, "--timeout", "0.2",
                    "--json", "-")
    assert result.exit_code == 1
    report = json.loads(result.stdout)
    totals = report["totals"]
    assert totals["timeouts"] == totals["cases"] and totals["solutions"] == 0
    assert report["stopped_early"] == {
        "reason": "the IK timed out on 5 calls in a row; ikcheck stopped calling it",
        "calls_made": 5,
        "not_run": totals["cases"] - 5,
    }
    assert report["tested_output"]["restarts"] == 4
    text = " ".join(result.stderr.split())  # the table (on stderr with --json -), unwrapped
    assert f"stopped early: {report['stopped_early']['reason']}; the {totals['cases'] - 5}" in text
    lines = [ln for ln in result.stderr.splitlines() if ln.startswith("verifying: ")]
    assert lines and all(f" of {totals['cases']} (" in ln for ln in lines)


def test_reports_without_stopping_early_have_no_such_key(invoke):
    result = invoke("verify", "puma560", "--ik", f"{REF}:ik", *FAST, "--json", "-")
    assert result.exit_code == 0 and "stopped_early" not in json.loads(result.stdout)


def test_an_ik_cmd_that_cannot_start_exits_2(invoke):
    result = invoke("verify", "puma560", "--ik-cmd", "no-such-program-ikcheck --flag", *FAST)
    assert result.exit_code == 2
    assert result.stderr.strip().startswith("Error: cannot start 'no-such-program-ikcheck --flag'")


def test_line_progress_prints_a_line_every_few_seconds_only():
    """On a stderr that is not a terminal: one line per ``PROGRESS_LINE_SECONDS`` (5 s),
    none for a run shorter than that; descriptions are rich markup, printed plain."""
    from rich.console import Console

    from ikcheck.cli.common import PROGRESS_LINE_SECONDS, LineProgress

    now = [100.0]
    console = Console(file=io.StringIO(), width=200)
    bar = LineProgress(console, clock=lambda: now[0])
    task = bar.add_task("verifying", total=None)
    for done in range(1, 21):  # a call every 0.5 s: 10 s in all
        now[0] += 0.5
        bar.update(task, completed=done, total=20)
    other = bar.add_task("graded \\[x]", total=4)  # rich markup: an escaped bracket
    bar.update(other, completed=1)  # less than 5 s after the last line: none
    now[0] += 5
    bar.update(other, completed=2)
    lines = console.file.getvalue().splitlines()
    assert PROGRESS_LINE_SECONDS == 5.0
    assert lines == [
        "verifying: 10 of 20 (50%), 5 s",
        "verifying: 20 of 20 (100%), 10 s",
        "graded [x]: 2 of 4 (50%), 15 s",
    ]
