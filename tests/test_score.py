"""grade's score and rubric (docs/grade.md), reasons, and the spreadsheet-safe CSV."""

from __future__ import annotations

import csv
import io
import json
import shutil
from pathlib import Path

import pytest
from helpers import INDEPENDENT_DIR, INDEPENDENT_IKS
from click.testing import CliRunner

from ikcheck import load_robot
from ikcheck.cli import main
from ikcheck.grading.results import (
    COUNTERS,
    CSV_COLUMNS,
    csv_text,
    error_object,
    report_object,
    scored,
)
from ikcheck.grading.rubric import DEFAULT_RUBRIC, GROUPS, default_rubric, load_rubric
from ikcheck.grading.run import GradeOptions
from ikcheck.grading.score import GROUP_OF, score_report
from ikcheck.verification.sampling import KINDS

PUMA = load_robot("puma560")
ROOT = Path(__file__).parent.parent
SAMPLES = ROOT / "samples"
CLASS = Path(__file__).parent / "class_folder"

# ------------------------------------------------------------------ synthetic reports

#: Per kind, what a right answer of 8 configurations per pose looks like.
_SIZES = {"quadrant": 80, "boundary": 10, "beyond reach": 10}


def _kind(kind: str, cases: int, **over) -> dict:
    """The counts of one kind (docs/json.md), every pose answered right unless told."""
    reach = GROUP_OF[kind] != "unreachable"
    n = cases if reach else 0
    row = {
        "kind": kind,
        "cases": cases,
        "failures": 0,
        "configurations": 8 * n,
        "configurations_found": 8 * n,
        "configurations_failed": 0,
        "originals": n,
        "originals_found": n,
        "originals_failed": 0,
        "poses": n,
        "poses_answered": n,
        "poses_solved": n,
        "poses_failed": 0,
        "rows": 8 * n,
        "wrong_rows": 0,
        "duplicate_rows": 0,
        "unreachable": cases - n,
        "unreachable_answered": 0,
        "unanswered": 0,
        "notes": 0,
    }
    row.update(over)
    return row


def _report(kinds: dict | None = None, **totals) -> dict:
    """A verify report of 100 cases: 80 generic, 10 degenerate, 10 unreachable."""
    rows = {k: _kind(k, c) for k, c in _SIZES.items()}
    for kind, over in (kinds or {}).items():
        rows[kind].update(over)
    t = {"cases": 100, "solutions": 720, **dict.fromkeys(COUNTERS, 0), "notes": 0, **totals}
    return {
        "robot": "PUMA 560",
        "passed": not any(t[c] for c in COUNTERS),
        "solutions": "all",
        "seed": 0,
        "totals": t,
        "kinds": list(rows.values()),
        "checks": [],
    }


def _score(kinds=None, rubric=None, **totals) -> float:
    return score_report(_report(kinds, **totals), rubric or default_rubric()).score


def test_every_kind_has_a_group_and_the_rubric_weighs_every_group():
    assert set(GROUP_OF) == set(KINDS)
    assert set(GROUP_OF.values()) == set(GROUPS) == set(default_rubric().groups)


def test_all_right_is_100_nothing_is_0():
    assert _score() == 100.0
    nothing = {
        k: {"configurations_found": 0, "originals_found": 0, "poses_answered": 0}
        | {"poses_solved": 0, "rows": 0}
        for k in ("quadrant", "boundary")
    }
    assert _score(nothing) == 0.0  # no credit for the unreachable poses it "rejected"


def test_half_the_configurations_is_middling_all_but_degenerate_is_high():
    half = {
        k: {"configurations_found": 4 * c, "originals_found": c // 2, "rows": 4 * c}
        for k, c in (("quadrant", 80), ("boundary", 10))
    }
    assert 45 <= _score(half) <= 70
    degenerate_lost = {
        "boundary": {"configurations_found": 0, "originals_found": 0, "poses_answered": 0}
        | {"rows": 0, "poses_solved": 0}
    }
    assert 75 <= _score(degenerate_lost) < 90  # 10 of 100 cases, but a group of its own


def test_a_wrong_row_costs_more_than_a_missing_one():
    # one pose of 80 short of one configuration, or with one wrong row in its place
    missing = {"quadrant": {"configurations_found": 639, "rows": 639}}
    wrong = {"quadrant": {"configurations_found": 639, "wrong_rows": 1}}
    assert _score(wrong) < _score(missing) < 100
    # and an extra wrong row costs more than a missing configuration
    extra = {"quadrant": {"rows": 641, "wrong_rows": 1}}
    assert _score(extra) < _score(missing)


def test_unreachable_answered_costs_a_visible_share():
    s = _score({"beyond reach": {"unreachable_answered": 10}})
    assert 80 <= s <= 95
    detail = score_report(_report({"beyond reach": {"unreachable_answered": 10}}), default_rubric())
    assert [d.cause for d in detail.deductions] == ["unreachable"]
    assert detail.reason().startswith(f"-{100 - s:.1f}: 10 unreachable poses with solutions")


def test_crashes_lose_their_cases_and_a_penalty():
    crashed = {
        "quadrant": {
            "configurations_found": 8 * 70,
            "configurations_failed": 80,
            "originals_found": 70,
            "originals_failed": 10,
            "poses_answered": 70,
            "poses_solved": 70,
            "poses_failed": 10,
            "rows": 8 * 70,
            "unanswered": 10,
        }
    }
    s = score_report(_report(crashed, crashes=10), default_rubric())
    assert [d.cause for d in s.deductions] == ["calls", "rejections"]
    assert s.deductions[0].text == "10 crashes"
    # 10 of 80 generic cases lost (weights 65, 20, 15), the unreachable share scaled by the
    # reachable score R, and 10 x 0.1 points of penalty
    R = (65 * 7 / 8 + 20) / 85
    assert s.score == pytest.approx(65 * 7 / 8 + 20 + 15 * R - 10 * 0.1, abs=0.01)
    assert s.penalty == pytest.approx(1.0)


def test_groups_without_cases_drop_out_and_notes_count_only_when_the_rubric_says(tmp_path):
    report = _report()
    report["kinds"] = [k for k in report["kinds"] if k["kind"] != "beyond reach"]
    assert score_report(report, default_rubric()).score == 100.0
    noted = {"boundary": {"notes": 5}}
    assert _score(noted) == 100.0
    text = DEFAULT_RUBRIC.read_text().replace("notes_count: false", "notes_count: true")
    (tmp_path / "r.yaml").write_text(text)
    counting = load_rubric(tmp_path / "r.yaml")
    s = score_report(_report(noted), counting)
    assert s.score < 100 and s.deductions[0].cause == "notes"


def test_reason_says_where_the_points_went():
    obj = report_object(
        "a",
        _report(
            {"quadrant": {"configurations_found": 600, "wrong_rows": 12, "rows": 612}},
            wrong_solutions=12,
            missing_configurations=40,
        ),
    )
    parts = obj["reason"].split("; ")
    assert parts[0].startswith("-") and parts[0].endswith("40 missing configurations"), parts
    assert any(p.endswith(": 12 wrong solutions") for p in parts), parts
    total = sum(d["points"] for d in obj["score_detail"]["deductions"])
    assert total == pytest.approx(100 - obj["score"], abs=0.01)
    assert obj["rubric"] == default_rubric().label()
    assert report_object("a", _report())["reason"] == ""
    err = error_object("b", PUMA, GradeOptions(), "cannot load")
    assert (err["score"], err["reason"]) == (0.0, "cannot load")


# ------------------------------------------------------------------ rubric files


def _rubric_text(**replace) -> str:
    text = DEFAULT_RUBRIC.read_text()
    for old, new in replace.items():
        assert old.replace("_", " ") in text or old in text
        text = text.replace(old, new)
    return text


BAD_RUBRICS = [
    ("name: [x", "not valid YAML"),
    ("- 1\n- 2\n", "expected a mapping with keys name, groups"),
    (_rubric_text(**{"pass_mark: null": "pass_mark: 120"}), "pass_mark: expected a number from 0"),
    (_rubric_text(**{"generic: 65": "generic: -1"}), "groups.generic: expected a number >= 0"),
    (_rubric_text(**{"generic: 65": "genric: 65"}), "groups: unknown key 'genric'"),
    (_rubric_text(**{"  rows: 15\n": ""}), "checks: missing key 'rows'"),
    (_rubric_text(**{"notes_count: false": "notes_count: maybe"}), "notes_count: expected true"),
    (_rubric_text(**{"wrong_row_cost: 1.5": "wrong_row_cost: .nan"}), "expected a number"),
    (_rubric_text(**{"notes_count: false": "notes_count: false\nextra: 1"}), "unknown key 'extra'"),
    (
        _rubric_text(**{"generic: 65": "generic: 0", "degenerate: 20": "degenerate: 0"}).replace(
            "unreachable: 15", "unreachable: 0"
        ),
        "groups: every weight is 0",
    ),
]


@pytest.mark.parametrize("text, message", BAD_RUBRICS)
def test_bad_rubric_is_one_error_line_exit_2(tmp_path, text, message):
    path = tmp_path / "rubric.yaml"
    path.write_text(text)
    result = CliRunner().invoke(main, ["grade", "puma560", str(tmp_path), "--rubric", str(path)])
    assert result.exit_code == 2, result.output
    (line,) = [x for x in result.output.splitlines() if x.startswith("Error:")]
    assert line.startswith(f"Error: --rubric: {path}: ") and message in line, line
    assert "Traceback" not in result.output


def test_missing_and_huge_rubric_files(tmp_path):
    for path, message in (
        (tmp_path / "nope.yaml", "cannot read"),
        (tmp_path / "big.yaml", "over 65536 bytes"),
    ):
        if path.name == "big.yaml":
            path.write_text("#" * 70000)
        result = CliRunner().invoke(main, ["grade", "puma560", ".", "--rubric", str(path)])
        assert result.exit_code == 2 and message in result.output, result.output


def test_show_rubric_prints_the_packaged_file():
    result = CliRunner().invoke(main, ["grade", "--show-rubric"])
    assert result.exit_code == 0, result.output
    path = Path(result.output.splitlines()[0])
    assert path == DEFAULT_RUBRIC and path.is_file()
    assert load_rubric(path).sha256 in result.output or default_rubric().short() in result.output
    help_text = CliRunner().invoke(main, ["grade", "--help"]).output
    assert "--rubric FILE" in help_text and "--show-rubric" in help_text


def test_a_rubric_changes_the_score_and_is_named_everywhere(tmp_path):
    text = _rubric_text(**{"name: ikcheck default": "name: strict course"})
    text = text.replace("pass_mark: null", "pass_mark: 95")
    (tmp_path / "r.yaml").write_text(text)
    rubric = load_rubric(tmp_path / "r.yaml")
    answered = {"beyond reach": {"unreachable_answered": 2}}
    obj = report_object("a", _report(answered, unreachable_with_solutions=2))
    assert obj["passed"] is False
    graded = scored(obj, rubric)
    assert graded["rubric"]["name"] == "strict course" and graded["passed"] is True
    assert graded["checks_passed"] is False  # verify's verdict, kept
    again = scored(graded)  # back to the default rubric: verify's verdict again
    assert again["passed"] is False and "checks_passed" not in again
    row = dict(zip(CSV_COLUMNS, list(csv.reader(io.StringIO(csv_text([graded]))))[1]))
    assert (row["rubric"], row["rubric_sha256"]) == ("strict course", rubric.sha256)


def test_a_pass_mark_decides_passed_and_the_exit_status(tmp_path):
    folder = tmp_path / "class"
    folder.mkdir()
    for name in ("puma560_ik.py", "buggy_missing_flip.py"):
        shutil.copy(SAMPLES / name, folder / name)
    text = _rubric_text(**{"pass_mark: null": "pass_mark: 50", "name: ikcheck default": "name: m"})
    (tmp_path / "r.yaml").write_text(text)
    args = ["grade", "puma560", str(folder), "--samples", "1", "--no-cache"]
    args += ["--helper", str(SAMPLES / "puma560_ik.py"), "--csv", str(tmp_path / "g.csv")]
    strict = CliRunner().invoke(main, args, catch_exceptions=False)
    assert strict.exit_code == 1  # verify's verdict: the bug fails
    marked = CliRunner().invoke(main, [*args, "--rubric", str(tmp_path / "r.yaml")])
    assert marked.exit_code == 0, marked.output
    rows = list(csv.DictReader(io.StringIO((tmp_path / "g.csv").read_text())))
    assert [(r["passed"], r["rubric"]) for r in rows] == [("true", "m"), ("true", "m")]
    assert "rubric: m (sha256 " in marked.output


# ------------------------------------------------------------------ CSV


def test_csv_counts_not_reprs_and_numeric_columns():
    objs = [
        report_object(
            "a",
            {**_report(duplicates=2, notes=3), "notes": [{"case": 1}] * 3},
        ),
        error_object("b", PUMA, GradeOptions(seed=4), "timed out after 3 s"),
    ]
    rows = list(csv.reader(io.StringIO(csv_text(objs))))
    assert tuple(rows[0]) == CSV_COLUMNS and len(rows) == 3
    a, b = (dict(zip(rows[0], r)) for r in rows[1:])
    assert a["notes"] == "3" and a["solutions"] == "720" and a["duplicates"] == "2"
    for column in ("score", "cases", "solutions", *COUNTERS, "notes"):
        float(a[column])
    assert a["rubric"] == "ikcheck default" and len(a["rubric_sha256"]) == 64
    assert b["passed"] == "false" and b["score"] == "0.0" and b["cases"] == ""
    assert b["reason"] == "timed out after 3 s"


@pytest.mark.parametrize(
    "name", ['=HYPERLINK("http://x","y")', "+1", "-2+3", "@SUM(A1)", "\tx", "\rx"]
)
def test_csv_cells_that_start_a_formula_are_text(name):
    obj = error_object(name, PUMA, GradeOptions(), "=cmd|' /C calc'!A0")
    rows = list(csv.reader(io.StringIO(csv_text([obj]))))
    cells = dict(zip(rows[0], rows[1]))
    assert cells["submission"].startswith("'") and cells["reason"].startswith("'")
    assert cells["submission"][1:2] == name[0] or cells["submission"][1:3] in ("\\t", "\\r")


def test_csv_control_characters_cannot_forge_a_row():
    obj = error_object("evil\r\nmallory,100,true\n", PUMA, GradeOptions(), "bad\x1b[2J\u2028x")
    text = csv_text([obj])
    assert text.count("\n") == 2 and "\r" not in text and "\x1b" not in text
    rows = list(csv.reader(io.StringIO(text)))
    assert len(rows) == 2
    assert rows[1][0] == "evil\\r\\nmallory,100,true\\n"
    assert rows[1][-1] == "bad\\x1b[2J\\u2028x"


# ------------------------------------------------------------------ a class, end to end


def _class_folder(folder: Path) -> Path:
    """The correct sample, every samples/buggy_*.py, and tests/class_folder's submissions."""
    folder.mkdir()
    for path in [SAMPLES / "puma560_ik.py", *sorted(SAMPLES.glob("buggy_*.py"))]:
        shutil.copy(path, folder / path.name)
    for path in CLASS.glob("*.py"):
        shutil.copy(path, folder / path.name)
    return folder


#: verify gives up on an IK that times out again and again (stopped_early): the hanging
#: submission is judged after five 2 s timeouts, every call of it a timeout. 2 s per call is
#: ten thousand times what a call of the correct sample needs, so a loaded machine cannot
#: turn its 100 into a timeout; nothing about time is asserted.
CLASS_OPTIONS = ["--timeout", "2", "--no-cache", "--jobs", "2"]
#: The sample bugs import the correct sample: a file given to every submission.
HELPER = ["--helper", str(SAMPLES / "puma560_ik.py")]


def test_class_scores_meet_the_targets_in_order(tmp_path):
    folder = _class_folder(tmp_path / "class")
    result = CliRunner().invoke(
        main,
        [
            "grade",
            "puma560",
            str(folder),
            *HELPER,
            *CLASS_OPTIONS,
            "--json",
            str(tmp_path / "c.json"),
        ],
        catch_exceptions=False,
    )
    assert result.exit_code == 1, result.output
    scores = {o["submission"]: o["score"] for o in json.loads((tmp_path / "c.json").read_text())}
    bugs = [n for n in scores if n.startswith("buggy_")]
    assert len(bugs) == len(list(SAMPLES.glob("buggy_*.py"))) >= 6
    assert scores["puma560_ik"] == 100.0
    for nothing in ("do_nothing", "constant", "always_hangs"):
        assert scores[nothing] <= 5, (nothing, scores)
    assert max(scores[b] for b in bugs) < scores["puma560_ik"]
    assert min(scores[b] for b in bugs) > max(scores[n] for n in ("do_nothing", "constant"))
    # wrong rows cost more than missing ones; the half-answering IK is middling
    assert scores["buggy_elbow_sign"] < scores["buggy_missing_flip"]
    assert scores["buggy_atan"] < scores["buggy_missing_flip"]
    assert 40 <= scores["buggy_missing_flip"] <= 75
    # one kind of mistake at few cases (degenerate or unreachable poses) still scores high
    for name in ("buggy_singularity", "buggy_unreachable", "buggy_duplicates"):
        assert 80 <= scores[name] < 100, (name, scores[name])
    assert "rubric: ikcheck default (sha256" in result.output


@pytest.mark.parametrize("name", sorted(INDEPENDENT_IKS))
def test_independent_correct_iks_score_100(name):
    robot, path = INDEPENDENT_IKS[name], INDEPENDENT_DIR / f"{name}.py"
    from ikcheck import verify

    report = verify(robot, f"{path}:ik")
    assert report["passed"]
    assert score_report(report, default_rubric()).score == 100.0
