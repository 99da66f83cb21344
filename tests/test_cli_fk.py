"""``ikcheck fk`` and ``ikcheck robots``: tables, strict SI JSON, usage errors (exit 2)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from ikcheck import fk, load_robot
from ikcheck.model.kinematics import quat_to_matrix, rpy_to_matrix
from ikcheck.model.robot import bundled_robots

#: JSON carries repr() floats: the pose read back is the computed one, bit for bit.
JSON_TOL = 0.0
#: quat/rpy -> matrix reproduces the rotation to rounding.
ROT_TOL = 1e-12
#: Fixed-width colourless console for golden text.
ENV = {"COLUMNS": "80", "NO_COLOR": "1", "TERM": "dumb"}

KUKA_HOME_TABLE = """\
        KUKA KR 6 R900 sixx: TCP pose for joint values in deg
┌────────────────┬────────────┬───────────┬────────────┬────────────┐
│ matrix         │   0.000000 │  0.000000 │   1.000000 │ 525.000000 │
│                │   0.000000 │  1.000000 │   0.000000 │   0.000000 │
│                │  -1.000000 │  0.000000 │   0.000000 │ 890.000000 │
│                │   0.000000 │  0.000000 │   0.000000 │   1.000000 │
│ xyz [mm]       │ 525.000000 │  0.000000 │ 890.000000 │            │
│ quat (w x y z) │   0.707107 │  0.000000 │   0.707107 │   0.000000 │
│ rpy [deg]      │   0.000000 │ 90.000000 │   0.000000 │            │
└────────────────┴────────────┴───────────┴────────────┴────────────┘
"""


def _lines(text: str) -> list[str]:
    return [line.rstrip() for line in text.strip("\n").splitlines()]


def test_fk_table_in_file_units_matches_golden_text(invoke):
    # KUKA home position: A2 = -90, A3 = 90 deg; flange 525 mm forward, 890 mm up, ABC (0, 90, 0)
    result = invoke(
        "fk", "kuka_kr6", "0", "-90", "90", "0", "0", "0", env=ENV, catch_exceptions=False
    )
    assert result.exit_code == 0, result.output
    assert _lines(result.stdout) == _lines(KUKA_HOME_TABLE)


def test_negative_joint_values_are_numbers_not_options(invoke):
    result = invoke(
        "fk",
        "puma560",
        "0",
        "-90",
        "90",
        "0",
        "-45.5",
        "-1e1",
        "--json",
        "-",
        catch_exceptions=False,
    )
    assert result.exit_code == 0, result.output
    T = np.array(json.loads(result.stdout)["matrix"])
    q = np.radians([0, -90, 90, 0, -45.5, -10])
    np.testing.assert_allclose(T, fk(load_robot("puma560"), q), rtol=0, atol=JSON_TOL)


def test_json_to_stdout_is_strict_si_with_the_tables_on_stderr(invoke):
    result = invoke(
        "fk",
        "kuka_kr6",
        "10",
        "-80",
        "100",
        "20",
        "30",
        "40",
        "--json",
        "-",
        catch_exceptions=False,
    )
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout, parse_constant=lambda c: pytest.fail(f"non-strict JSON {c}"))
    assert set(data) == {"matrix", "xyz", "quat", "rpy"}
    robot = load_robot("kuka_kr6")
    T = fk(robot, np.radians([10, -80, 100, 20, 30, 40]))
    np.testing.assert_allclose(np.array(data["matrix"]), T, rtol=0, atol=JSON_TOL)
    np.testing.assert_allclose(data["xyz"], T[:3, 3], rtol=0, atol=JSON_TOL)  # metres, not mm
    assert abs(data["xyz"][0]) < 2.0
    assert len(data["quat"]) == 4 and data["quat"][0] >= 0
    np.testing.assert_allclose(quat_to_matrix(data["quat"]), T[:3, :3], atol=ROT_TOL)
    np.testing.assert_allclose(rpy_to_matrix(data["rpy"]), T[:3, :3], atol=ROT_TOL)  # radians
    assert "TCP pose" in result.stderr and "xyz [mm]" in result.stderr


def test_json_to_a_file_keeps_the_table_on_stdout(invoke, tmp_path):
    out = tmp_path / "pose.json"
    result = invoke(
        "fk", "ur5", "0", "-90", "0", "-90", "0", "0", "--json", str(out), catch_exceptions=False
    )
    assert result.exit_code == 0, result.output
    assert "UR5: TCP pose" in result.stdout
    data = json.loads(out.read_text())
    T = fk(load_robot("ur5"), np.radians([0, -90, 0, -90, 0, 0]))
    np.testing.assert_allclose(np.array(data["matrix"]), T, rtol=0, atol=JSON_TOL)


def test_json_to_an_unwritable_path_is_a_usage_error(invoke, tmp_path):
    result = invoke(
        "fk", "puma560", *["0"] * 6, "--json", str(tmp_path / "no" / "such" / "dir.json")
    )
    assert result.exit_code == 2
    assert result.stderr.startswith("Error: --json ")
    assert "cannot write" in result.stderr


def test_prismatic_value_is_read_in_the_file_length_unit(invoke, robot_file):
    path = robot_file("name: Slide\nunits: {length: mm}\njoints:\n  - {type: prismatic, d: 100}\n")
    result = invoke("fk", str(path), "-25", "--json", "-", catch_exceptions=False)
    assert json.loads(result.stdout)["xyz"] == pytest.approx([0, 0, 0.075])


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("puma560", "0", "0", "0"), "Error: PUMA 560 has 6 joints, got 3 joint values"),
        (("puma560", *["0"] * 7), "Error: PUMA 560 has 6 joints, got 7 joint values"),
        (("puma560", "0", "a", "0", "0", "0", "0"), "Error: joint values: 'a' is not a number"),
        (("puma560", "0", "1,5", "0", "0", "0", "0"), "Error: joint values: '1,5' is not a number"),
        (
            ("puma560", "0", "nan", "0", "0", "0", "0"),
            "Error: joint values: values must be finite numbers",
        ),
        (
            ("puma560", "0", "-inf", "0", "0", "0", "0"),
            "Error: joint values: values must be finite numbers",
        ),
        (
            ("nosuchrobot", "0"),
            "Error: nosuchrobot: no such robot file, and no bundled robot of that name",
        ),
    ],
)
def test_bad_command_lines_exit_2_with_an_error_line(invoke, args, message):
    result = invoke("fk", *args)
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    assert result.stderr.startswith(message), result.stderr
    assert result.stdout == ""


def test_fk_without_joint_values_is_a_usage_error(invoke):
    result = invoke("fk", "puma560")
    assert result.exit_code == 2
    assert "Missing argument" in result.stderr


def test_robots_lists_every_bundled_robot(invoke):
    result = invoke("robots", env={"COLUMNS": "200"}, catch_exceptions=False)
    assert result.exit_code == 0, result.output
    rows = {
        line.split("│")[1].strip(): line
        for line in result.stdout.splitlines()
        if line.count("│") > 3
    }
    assert set(bundled_robots()) <= set(rows)
    assert "PUMA 560" in rows["puma560"] and "6 (RRRRRR)" in rows["puma560"]
    assert "mdh" in rows["puma560_mdh"]
    assert "mm, deg" in rows["kuka_kr6"]
    for name in ("puma560", "kuka_kr6", "abb_irb120", "abb_irb2400"):
        assert rows[name].rstrip("│ ").endswith("spherical wrist")
    assert rows["ur5"].rstrip("│ ").endswith("three parallel axes")


def test_robots_shows_a_broken_bundled_file_instead_of_failing(invoke, robot_file, monkeypatch):
    broken = robot_file("name: Broken\njoints: []\n", "broken.yaml")
    monkeypatch.setattr(
        "ikcheck.cli.fk.bundled_robots", lambda: {"broken": broken, **bundled_robots()}
    )
    result = invoke("robots", env={"COLUMNS": "300"}, catch_exceptions=False)
    assert result.exit_code == 0
    assert "unusable" in result.stdout and "joints: expected at least one joint" in result.stdout
    assert "PUMA 560" in result.stdout


def test_fk_accepts_a_robot_file_path_and_markup_in_its_name(invoke, robot_file):
    path = robot_file('name: "[/] [bold]arm"\nunits: {angle: deg}\njoints:\n  - {a: 2}\n')
    result = invoke("fk", str(path), "90", env=ENV, catch_exceptions=False)
    assert result.exit_code == 0, result.output
    assert "[/] [bold]arm: TCP pose" in result.stdout
    assert "rpy [deg]" in result.stdout
    assert math.isclose(float(result.stdout.split("xyz [m]")[1].split("│")[2]), 2.0)
