"""Units cannot be confused: every command says which it reads and prints, a URDF is
metres and radians everywhere, values implausible for their declared unit are refused
with a message that names the other unit, joint values outside the limits are named."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from ikcheck.cli import main
from ikcheck.model.kinematics import fk
from ikcheck.model.robot import bundled_robots, load_robot

pytest.importorskip("urdf_parser_py")

HERE = Path(__file__).parent
UR5_URDF = str(HERE / "urdf" / "ur5.urdf")
PUMA_URDF = HERE / "urdf" / "puma560.urdf"


def _refused(result, path, *words):
    """Exit 2 and exactly one line, ``Error: PATH: ...`` holding every one of ``words``."""
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"Error: {path}: "), result.stderr
    for word in words:
        assert word in lines[0], lines[0]
    return lines[0]


# ---------------------------------------------------------------- a URDF is m and rad


def test_dh_of_a_urdf_prints_radians_like_fk_and_solve_read(invoke):
    table = invoke("dh", UR5_URDF, catch_exceptions=False)
    assert table.exit_code == 0
    assert "standard D-H table (m, rad)" in table.stdout
    assert "rpy [rad] (0 0 3.141592654)" in table.stdout
    assert "1.570796327" in table.stdout and "-6.283185307..6.283185307" in table.stdout
    deg = invoke("dh", UR5_URDF, "--deg", catch_exceptions=False)
    assert "(m, deg)" in deg.stdout and "rpy [deg] (0 0 180)" in deg.stdout
    assert "-360..360" in deg.stdout


def test_dh_yaml_of_a_urdf_is_radians_and_reads_back(invoke, tmp_path):
    result = invoke("dh", UR5_URDF, "--yaml", catch_exceptions=False)
    assert "units: {length: m, angle: rad}" in result.stdout
    (tmp_path / "ur5.yaml").write_text(result.stdout)
    back, urdf = load_robot(tmp_path / "ur5.yaml"), load_robot(UR5_URDF)
    q = np.random.default_rng(0).uniform(-np.pi, np.pi, (20, 6))
    assert np.abs(fk(back, q) - fk(urdf, q)).max() < 1e-9


def test_fk_of_a_urdf_takes_radians_and_says_so_when_degrees_were_meant(invoke):
    typed = ["0", "-90", "0", "-90", "0", "0"]
    rad = invoke("fk", UR5_URDF, *typed, "--json", "-")
    assert rad.exit_code == 0
    assert "ur5: TCP pose for joint values in rad" in rad.stderr  # the table, with --json -
    warnings = [ln for ln in rad.stderr.splitlines() if ln.startswith("warning:")]
    assert warnings == [
        "warning: q2 = -90 rad is outside [-6.28319, 6.28319] (degrees? add --deg)",
        "warning: q4 = -90 rad is outside [-6.28319, 6.28319] (degrees? add --deg)",
    ]
    deg = invoke("fk", UR5_URDF, *typed, "--deg", "--json", "-")
    assert deg.exit_code == 0 and "warning" not in deg.stderr
    assert "joint values in deg" in deg.stderr and "rpy [deg]" in deg.stderr
    q = np.radians([0.0, -90, 0, -90, 0, 0])
    expected = fk(load_robot(UR5_URDF), q[None])[0]
    np.testing.assert_allclose(json.loads(deg.stdout)["matrix"], expected, atol=1e-15)
    assert json.loads(rad.stdout)["matrix"] != json.loads(deg.stdout)["matrix"]


def _urdf_with(tmp_path, old: str, new: str) -> Path:
    text = PUMA_URDF.read_text()
    assert old in text
    path = tmp_path / "robot.urdf"
    path.write_text(text.replace(old, new, 1))
    return path


@pytest.mark.parametrize(
    ("old", "new", "words"),
    [
        (  # joint 4's 0.4318 m written in mm
            'xyz="0.0203 0 0.15005"',
            'xyz="20.3 0 150.05"',
            ("150.05 is beyond 100 m", "a URDF gives metres (ROS REP 103)", "millimetres?"),
        ),
        (  # a limit written in degrees
            'lower="-2.792526803190927" upper="2.792526803190927"',
            'lower="-160" upper="160"',
            ("-160 is beyond 4 pi rad", "a URDF gives radians", "degrees?"),
        ),
        (
            'rpy="1.5707963267948966 0 0"',
            'rpy="90 0 0"',
            ("origin rpy: 90 is beyond 2 pi rad", "degrees?"),
        ),
    ],
)
def test_a_urdf_in_mm_or_degrees_is_refused(invoke, tmp_path, old, new, words):
    path = _urdf_with(tmp_path, old, new)
    for command in (["fk", str(path), *"000000"], ["dh", str(path)]):
        _refused(invoke(*command), path, *words)


# ---------------------------------------------------------------- robot files


@pytest.mark.parametrize(
    ("text", "words"),
    [
        (  # the case: degrees in a file that says rad
            "units: {angle: rad}\njoints:\n  - {a: 0, alpha: 90, limits: [-160, 160]}\n",
            ("joints[0].alpha: 90 rad is beyond 2 pi rad", "units: {angle: deg}"),
        ),
        (  # no units: line means m and rad
            "joints:\n  - {a: 0.1, alpha: 0, limits: [-160, 160]}\n",
            ("joints[0].limits[0]: -160 rad is beyond 4 pi rad", "units: {angle: deg}"),
        ),
        (
            "joints:\n  - {a: 0.1, theta: -90}\n",
            ("joints[0].theta: -90 rad", "units: {angle: deg}"),
        ),
        (
            "base: {xyz: [0, 0, 0], rpy: [0, 0, 180]}\njoints:\n  - {a: 0.1}\n",
            ("base.rpy[2]: 180 rad", "units: {angle: deg}"),
        ),
        (  # millimetres in a file in metres
            "units: {length: m, angle: deg}\njoints:\n  - {a: 431.8, alpha: 90}\n",
            ("joints[0].a: 431.8 m is beyond 100 m", "units: {length: mm}"),
        ),
        (
            "tool: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 250], [0, 0, 0, 1]]\njoints:\n"
            "  - {a: 0.1}\n",
            ("tool[2][3]: 250 m", "units: {length: mm}"),
        ),
        (
            "joints:\n  - {type: prismatic, limits: [0, 500]}\n",
            ("joints[0].limits[1]: 500 m", "units: {length: mm}"),
        ),
        (  # too large in its declared unit, and the other unit would not help
            "units: {angle: deg}\njoints:\n  - {a: 0.1, alpha: 400}\n",
            ("joints[0].alpha: 400 deg is beyond 360 deg: not a plausible value",),
        ),
        (
            "units: {length: mm}\njoints:\n  - {a: 200000}\n",
            ("joints[0].a: 200000 mm is beyond 100000 mm: not a plausible value",),
        ),
    ],
)
def test_a_value_implausible_for_its_unit_is_refused_naming_the_other(
    invoke, robot_file, text, words
):
    path = robot_file("name: arm\n" + text)
    _refused(invoke("fk", str(path), "0"), path, *words)


def test_limits_up_to_two_turns_and_a_turn_written_to_12_digits_load(robot_file):
    path = robot_file(
        "name: arm\njoints:\n"
        "  - {a: 0.1, alpha: 6.28318530718, limits: [-12.566, 12.566]}\n"  # 2 pi, +-720 deg
    )
    robot = load_robot(path)
    assert robot.upper[0] == 12.566


def test_every_bundled_robot_and_fixture_still_loads():
    paths = [*bundled_robots().values(), *HERE.glob("**/*.yaml"), *HERE.glob("urdf/*.urdf")]
    robot_files = [p for p in paths if "joints:" in p.read_text() or p.suffix == ".urdf"]
    assert len(robot_files) >= 15
    for path in robot_files:
        load_robot(path)


# ---------------------------------------------------------------- joint values vs limits


def test_fk_names_each_joint_value_outside_the_limits(invoke):
    result = invoke("fk", "puma560", "0", "0", "0", "0", "300", "0")
    assert result.exit_code == 0
    assert result.stderr.splitlines() == ["warning: q5 = 300 deg is outside [-100, 100]"]
    inside = invoke("fk", "puma560", "0", "0", "0", "0", "100", "0")  # on the limit: inside
    assert inside.exit_code == 0 and inside.stderr == ""
    rad = invoke("fk", "puma560", *"00005", "0", "--rad")  # 5 rad = 286 deg
    assert rad.stderr.splitlines() == ["warning: q5 = 5 rad is outside [-1.74533, 1.74533]"]


def test_solve_names_the_joints_outside_the_limits(invoke):
    result = invoke("solve", "puma560", "--xyz", "0.5", "-0.2", "0.3", "--rpy", "0", "90", "0")
    assert result.exit_code == 0
    rows = {
        ln.split()[0] + " " + ln.split()[1] + " " + ln.split()[2]: ln
        for ln in result.stdout.splitlines()
        if ln.startswith(("back", "front"))
    }
    assert "out: q4" in rows["back down flip"] and "out: q4" in rows["front down noflip"]
    assert rows["back up noflip"].split()[9] == "ok"


def test_solve_reads_and_prints_in_the_unit_asked_for(invoke):
    deg = invoke(
        "solve", "puma560", "--xyz", "0.5", "-0.2", "0.3", "--rpy", "0", "90", "0", "--json", "-"
    )
    rad = invoke(
        "solve",
        "puma560",
        "--xyz",
        "0.5",
        "-0.2",
        "0.3",
        "--rpy",
        "0",
        str(np.pi / 2),
        "0",
        "--rad",
        "--json",
        "-",
    )
    assert deg.exit_code == rad.exit_code == 0
    assert "joint values in deg" in deg.stderr and "joint values in rad" in rad.stderr
    assert "rpy (0.000000, 1.570796, 0.000000) rad" in rad.stderr
    q_deg = [s["q"] for s in json.loads(deg.stdout)[0]["solutions"]]
    q_rad = [s["q"] for s in json.loads(rad.stdout)[0]["solutions"]]
    np.testing.assert_allclose(q_rad, q_deg, atol=1e-12)


# ---------------------------------------------------------------- every command says


@pytest.mark.parametrize("command", ["fk", "solve", "verify", "grade", "compare", "dh"])
def test_every_command_help_states_its_units(runner, command):
    text = " ".join(runner.invoke(main, [command, "--help"]).output.split())
    assert "Units" in text and ("radians" in text or "rad" in text)
    if command in ("fk", "solve", "dh"):
        assert "--deg" in text and "--rad" in text
    if command in ("verify", "grade", "compare"):
        assert "metres" in text
