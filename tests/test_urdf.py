"""URDF / xacro robots (model/urdf.py) and ``ikcheck dh``: needs the extra ``ikcheck[urdf]``."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

import ikcheck
from ikcheck.errors import IkcheckError
from ikcheck.model.chain import chain_fk
from ikcheck.model.kinematics import fk
from ikcheck.model.robot import load_chain, load_robot, robot_from_dict
from ikcheck.solver.geometry import spherical_wrist

ROOT = Path(__file__).resolve().parents[1]
URDF = ROOT / "tests" / "urdf"
TOL = 1e-12


def _ur5_dh():
    """configs/ur5.yaml (UR's D-H table) on the URDF's base_link: base_link_inertia is
    base_link turned 180 deg about z, and tool0 is UR's D-H frame 6."""
    data = yaml.safe_load((ROOT / "configs" / "ur5.yaml").read_text())
    data["base"] = {"xyz": [0, 0, 0], "rpy": [0, 0, 180]}
    return robot_from_dict(data, "ur5.yaml on base_link")


#: Fixture -> its D-H twin. All zero poses agree (no offsets needed beyond the files').
TWINS = {
    "ur5.urdf": _ur5_dh,
    "kuka_kr6r900sixx.urdf": lambda: load_robot("kuka_kr6"),
    "abb_irb2400.urdf": lambda: load_robot("abb_irb2400"),
    "fanuc_lrmate200id.urdf": lambda: load_robot(URDF / "fanuc_lrmate200id_dh.yaml"),
    "puma560.urdf": lambda: load_robot("puma560"),
}


@pytest.fixture(autouse=True)
def _needs_the_extra():
    pytest.importorskip("urdf_parser_py")


def random_q(n: int, seed: int = 0, count: int = 1000) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-2 * np.pi, 2 * np.pi, (count, n))


@pytest.mark.parametrize("fixture", sorted(TWINS))
def test_urdf_fk_equals_fk_of_the_dh_file_of_the_same_robot(fixture):
    chain = load_chain(URDF / fixture)
    twin = TWINS[fixture]()
    robot = load_robot(URDF / fixture)
    q = random_q(chain.n)
    assert np.abs(chain_fk(chain, q) - fk(twin, q)).max() < TOL
    assert np.abs(fk(robot, q) - chain_fk(chain, q)).max() < TOL  # the Robot ikcheck uses
    assert np.abs(fk(robot, np.zeros(6)) - fk(twin, np.zeros(6))).max() < TOL  # zero = zero
    assert spherical_wrist(robot).ok == spherical_wrist(twin).ok


@pytest.mark.parametrize("fixture", sorted(TWINS))
@pytest.mark.parametrize("modified", [[], ["--modified"]])
def test_dh_yaml_of_each_fixture_reads_back_with_the_same_fk(invoke, tmp_path, fixture, modified):
    result = invoke("dh", str(URDF / fixture), "--yaml", *modified, catch_exceptions=False)
    assert result.exit_code == 0, result.stderr
    out = tmp_path / "table.yaml"
    out.write_text(result.stdout)
    back = load_robot(out)
    assert back.convention == ("mdh" if modified else "dh")
    chain = load_chain(URDF / fixture)
    q = random_q(chain.n, seed=1)
    assert np.abs(fk(back, q) - chain_fk(chain, q)).max() < TOL


def test_urdf_limits_become_joint_limits_and_continuous_has_none(robot_file):
    robot = load_robot(URDF / "kuka_kr6r900sixx.urdf")
    assert np.allclose(np.degrees(robot.lower), [-170, -190, -120, -185, -120, -350])
    assert np.allclose(np.degrees(robot.upper), [170, 45, 156, 185, 120, 350])
    path = robot_file(ARM.format(j2_type="continuous", extra=""), "arm.urdf")
    robot = load_robot(path)
    assert robot.joints[0].limits == (-1.0, 2.0) and robot.joints[1].limits is None


def test_the_derived_puma_table_is_the_bundled_one():
    derived, bundled = load_robot(URDF / "puma560.urdf"), load_robot("puma560")
    for j, k in zip(derived.joints, bundled.joints):
        assert np.allclose([j.a, j.alpha, j.d, j.theta], [k.a, k.alpha, k.d, k.theta], atol=TOL)
        assert np.allclose(j.limits, k.limits, atol=TOL)


#: Per-call limit (s) of these verdict comparisons: a peer target builds its model on its
#: first call (0.4 s CPU for py-opw-kinematics), which at load 14 outlasted the default 2 s
#: and made one verdict a timeout. What is compared here is the robot, not the speed.
CALL_TIMEOUT = 30.0


def _verify(robot, target: str, samples: int = 3) -> dict:
    return ikcheck.verify(robot, target, samples=samples, seed=0, timeout=CALL_TIMEOUT)


def test_verify_of_the_puma_sample_on_the_urdf_matches_the_bundled_robot():
    target = str(ROOT / "samples" / "puma560_ik.py")
    on_urdf = _verify(str(URDF / "puma560.urdf"), target)
    on_dh = _verify("puma560", target)
    assert on_urdf["passed"] and on_dh["passed"]
    assert on_urdf["totals"] == on_dh["totals"]


@pytest.mark.parametrize(
    ("fixture", "twin"),
    [("kuka_kr6r900sixx.urdf", "kuka_kr6"), ("abb_irb2400.urdf", "abb_irb2400")],
)
def test_verify_on_a_vendor_urdf_matches_its_dh_file(fixture, twin):
    """Same verdict, cases and counts of every kind of failure.

    The number of solutions returned may differ by a few: cases sampled exactly at a
    joint limit have solutions that are in or out of limits by rounding (1e-16), and the
    two tables (other frames, other limits: the ABB macro rounds them to 4 decimals in
    rad) round differently.
    """
    target = str(ROOT / "tests" / "audit_targets" / "correct.py") + ":ik"
    on_urdf = _verify(str(URDF / fixture), target)
    on_dh = _verify(twin, target)
    assert on_urdf["passed"] and on_dh["passed"]
    del on_urdf["totals"]["solutions"], on_dh["totals"]["solutions"]
    assert on_urdf["totals"] == on_dh["totals"]


def test_verify_of_a_real_ik_library_on_a_vendor_urdf_has_the_dh_verdict():
    pytest.importorskip("py_opw_kinematics")
    target = str(ROOT / "examples" / "peer_targets" / "opw_ik.py")
    on_urdf = _verify(str(URDF / "abb_irb2400.urdf"), target, samples=2)
    on_dh = _verify("abb_irb2400", target, samples=2)
    assert on_urdf["passed"] == on_dh["passed"]
    assert on_urdf["totals"]["cases"] == on_dh["totals"]["cases"]


def test_cli_commands_take_a_urdf(invoke):
    result = invoke("fk", str(URDF / "abb_irb2400.urdf"), *["0"] * 6, "--json", "-")
    assert result.exit_code == 0, result.stderr
    T = np.array(json.loads(result.stdout)["matrix"])
    assert np.abs(T - fk(load_robot("abb_irb2400"), np.zeros(6))).max() < TOL
    result = invoke(
        "solve",
        str(URDF / "kuka_kr6r900sixx.urdf"),
        "--xyz",
        "0.5",
        "0.1",
        "0.6",
        "--rpy",
        "0",
        "1.5",
        "0",
    )
    assert result.exit_code == 0, result.stderr


def test_dh_table_of_the_ur5_fixture(invoke):
    result = invoke("dh", str(URDF / "ur5.urdf"), catch_exceptions=False)
    assert result.exit_code == 0
    for text in ("standard D-H", "0.089159", "-0.425", "-0.39225", "0.09465", "0.0823", "kept"):
        assert text in result.stdout
    assert "rpy [rad] (0 0 3.141592654)" in result.stdout  # a URDF is m and rad


def test_tip_link_is_named_after_a_colon(invoke):
    chain = load_chain(f"{URDF / 'ur5.urdf'}:flange")
    T_flange = chain_fk(chain, np.zeros(6))
    T_tool0 = chain_fk(load_chain(URDF / "ur5.urdf"), np.zeros(6))
    assert np.abs(T_flange[:3, 3] - T_tool0[:3, 3]).max() < TOL  # same point, other axes
    assert np.abs(T_flange[:3, :3] - T_tool0[:3, :3]).max() > 0.5
    result = invoke("fk", f"{URDF / 'ur5.urdf'}:wrist_3_link", *["0"] * 6)
    assert result.exit_code == 0, result.stderr


# ---------------------------------------------------------------- xacro


def test_xacro_is_expanded_with_arguments(invoke):
    pytest.importorskip("xacro")
    path = str(URDF / "planar3.urdf.xacro")
    default = ikcheck.fk(path, [0, 0, 0.1])
    longer = ikcheck.fk(ikcheck.load_robot(path, xacro_args={"l2": "0.5"}), [0, 0, 0.1])
    assert abs(default[0, 3] - (0.4 + 0.3 + 0.1 + 0.05)) < TOL
    assert abs(longer[0, 3] - default[0, 3] - 0.2) < TOL
    result = invoke("fk", path, "--xacro-arg", "l2:=0.5", "0", "0", "0.1", "--json", "-")
    assert result.exit_code == 0, result.stderr
    assert abs(json.loads(result.stdout)["xyz"][0] - longer[0, 3]) < TOL
    robot = load_robot(path)
    assert robot.joints[2].type == "prismatic" and robot.joints[2].limits == (0.0, 0.2)


def test_xacro_errors_are_one_line(invoke, robot_file):
    pytest.importorskip("xacro")
    path = robot_file(
        '<robot xmlns:xacro="http://wiki.ros.org/xacro" name="x">${nope}</robot>', "x.xacro"
    )
    result = invoke("fk", str(path), "0")
    assert result.exit_code == 2
    assert result.stderr.startswith(f"Error: {path}: xacro expansion failed:")
    assert result.stderr.count("\n") == 1


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--xacro-arg", "l2=0.5"], "--xacro-arg 'l2=0.5': expected NAME:=VALUE"),
        (["--xacro-arg", "l2:=0.5"], "xacro arguments given, but this is not a .xacro file"),
    ],
)
def test_bad_xacro_arguments(invoke, args, message):
    result = invoke("fk", str(URDF / "ur5.urdf"), *args, *["0"] * 6)
    assert result.exit_code == 2
    assert message in result.stderr and "Traceback" not in result.stderr


# ---------------------------------------------------------------- bad URDF input

ARM = """<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/><link name="l1"/><link name="l2"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="2" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="{j2_type}">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>{extra}
  </joint>
</robot>
"""


def arm(j2_type: str = "revolute", extra: str = "") -> str:
    return ARM.format(j2_type=j2_type, extra=extra)


TWO_TIPS = arm(extra="").replace(
    "</robot>",
    '<link name="l3"/><joint name="j3" type="revolute"><parent link="l1"/><child link="l3"/>'
    '<axis xyz="0 0 1"/></joint></robot>',
)
BAD_URDFS = {
    "not XML": ("<robot name='x'><link name='a'></robot>", "not XML (mismatched tag"),
    "not a robot": ("<model/>", "top element is <model>: expected <robot>"),
    "two parents": (
        arm().replace(
            "</robot>",
            '<joint name="j9" type="fixed"><parent link="base"/><child link="l2"/></joint></robot>',
        ),
        "link 'l2' is the child of joints 'j2' and 'j9': expected a tree (no loops)",
    ),
    "loop": (
        arm().replace(
            "</robot>",
            '<link name="a"/><link name="b"/>'
            '<joint name="ja" type="fixed"><parent link="a"/><child link="b"/></joint>'
            '<joint name="jb" type="fixed"><parent link="b"/><child link="a"/></joint>'
            "</robot>",
        ),
        "links a, b do not hang from root 'base': the joints form a loop",
    ),
    "no movable joint": (
        arm("fixed").replace('type="revolute"', 'type="fixed"'),
        "no movable joint",
    ),
    "missing parent": (
        arm().replace('<parent link="l1"/>', '<parent link="l7"/>'),
        "joint 'j2': parent link 'l7' does not exist",
    ),
    "nan origin": (
        arm().replace('xyz="0.5 0 0"', 'xyz="nan 0 0"'),
        "joint 'j2' origin xyz: expected 3 finite numbers, found nan 0 0",
    ),
    "zero axis": (
        arm().replace('<axis xyz="0 1 0"/>', '<axis xyz="0 0 0"/>'),
        "joint 'j2' axis is zero: expected a direction",
    ),
    "mimic": (
        arm(extra='<mimic joint="j1" multiplier="1"/>'),
        "joint 'j2' mimics joint 'j1': mimic joints are not supported",
    ),
    "several leaves": (TWO_TIPS, "several leaf links (l2, l3): name the tip as"),
    "floating": (arm("floating"), "joint 'j2' is floating: expected revolute, continuous"),
    "limits reversed": (
        arm().replace('lower="-1" upper="1"', 'lower="1" upper="-1"'),
        "joint 'j2' limit: expected lower <= upper, found 1 > -1",
    ),
    "bad number": (arm().replace('xyz="0.5 0 0"', 'xyz="0.5 zero 0"'), "not a valid URDF:"),
}


@pytest.mark.parametrize("case", sorted(BAD_URDFS))
def test_bad_urdf_is_one_line_naming_the_file_and_exit_2(invoke, robot_file, case):
    text, message = BAD_URDFS[case]
    path = robot_file(text, "bad.urdf")
    for command in (["fk", str(path), "0", "0"], ["dh", str(path)]):
        result = invoke(*command)
        assert result.exit_code == 2, (case, result.stdout)
        assert result.stderr.startswith(f"Error: {path}: "), result.stderr
        assert message in result.stderr, result.stderr
        assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr
    with pytest.raises(IkcheckError, match="^" + str(path)):
        load_robot(path)


def test_unknown_tip_lists_the_leaves(invoke, robot_file):
    path = robot_file(TWO_TIPS, "two.urdf")
    result = invoke("fk", f"{path}:l9", "0", "0")
    assert result.exit_code == 2
    assert result.stderr == f"Error: {path}: tip link 'l9' does not exist (leaf links: l2, l3)\n"
    assert load_robot(f"{path}:l3").n == 2  # naming a tip resolves the ambiguity


def test_a_file_starting_with_an_angle_bracket_is_read_as_urdf(robot_file):
    path = robot_file(arm(), "arm.xml")
    assert load_robot(path).n == 2


def test_axis_in_any_direction_and_not_unit(robot_file):
    path = robot_file(arm().replace('<axis xyz="0 1 0"/>', '<axis xyz="0 3 4"/>'), "arm.urdf")
    chain, robot = load_chain(path), load_robot(path)
    assert np.allclose(chain.axes[1], [0, 0.6, 0.8])
    q = random_q(2, count=200)
    assert np.abs(fk(robot, q) - chain_fk(chain, q)).max() < TOL


#: Kinova's Gen3 lite as its vendor writes it (pi as 3.1416): axes 2 and 3 7.3e-6 rad
#: from parallel, so their common normal, which any D-H table must use, is 38 km away.
KINOVA = URDF / "refused" / "kinova_gen3_lite.urdf"  # refused: not with the loadable fixtures
NEAR_PARALLEL = (
    "the axes of joint 'joint_2' and 'joint_3' are 7.3e-06 rad from parallel, so their"
    " common normal is 3.81e+04 m away: no D-H table of this chain is accurate (is an"
    " angle rounded, e.g. rpy 3.1416 for pi? write it to 15 digits)"
)


def test_nearly_parallel_axes_are_refused_saying_why(invoke):
    """Not as a robot file in millimetres (the D-H row's 38 km offset), and not by
    ``dh`` alone printing that table: the same one line everywhere."""
    with pytest.raises(IkcheckError) as info:
        load_robot(f"{KINOVA}:tool_frame")
    assert str(info.value) == f"{KINOVA}: {NEAR_PARALLEL}"
    pose = ["--xyz", "0.3", "0", "0.4", "--rpy", "0", "0", "0"]
    for command in (["fk", "0", "0", "0", "0", "0", "0"], ["solve", *pose], ["dh"], ["dh", "--modified"]):
        result = invoke(command[0], str(KINOVA), *command[1:])
        assert result.exit_code == 2, (command, result.stdout)
        assert result.stderr == f"Error: {KINOVA}: {NEAR_PARALLEL}\n"


def test_nearly_parallel_axes_written_to_15_digits_load_and_solve(robot_file):
    """The refusal's advice works: pi and pi/2 to 15 digits give Kinova's own D-H
    table (a2 = 0.28 m, parallel axes 2 and 3), FK equal to the URDF's, and
    solutions that reach their poses."""
    exact = {"1.5708": "1.5707963267949", "3.1416": "3.14159265358979"}
    text = re.sub(
        r'rpy="([^"]*)"',
        lambda m: 'rpy="' + re.sub(r"[0-9.]+", lambda v: exact.get(v[0], v[0]), m[1]) + '"',
        KINOVA.read_text(),
    )
    assert text.count("3.14159265358979") == 1 and text.count("1.5707963267949") == 4
    path = robot_file(text, "gen3_lite.urdf")
    robot, chain = load_robot(path), load_chain(path)
    assert [round(j.a, 12) for j in robot.joints][1] == 0.28
    q = np.random.default_rng(3).uniform(robot.lower, robot.upper, (200, 6))
    assert np.abs(fk(robot, q) - chain_fk(chain, q)).max() < TOL
    sol = ikcheck.solve(robot, chain_fk(chain, q[:20]))
    assert sol.reachable.all()
    assert max(sol.translation_error[sol.valid].max(), sol.rotation_error[sol.valid].max()) < 1e-9


def test_leaves_behind_mimic_joints_are_not_candidate_tips(invoke):
    """ABB's IRB 6640 (and 6600, Fanuc's M-900iB) hang a balancer from links 1 and 2 on
    mimic joints: its piston is a leaf, but never a tip, so the arm needs none."""
    path = URDF / "abb_irb6640.urdf"
    robot = load_robot(path)
    assert robot.n == 6 and robot == load_robot(f"{path}:tool0")
    result = invoke("solve", str(path), "--xyz", "1.5", "0.2", "1.8", "--rpy", "0", "1.2", "0")
    assert result.exit_code == 0 and "8 solutions" in result.stdout, result.stdout
    # named anyway, the piston is refused for its mimic joint
    with pytest.raises(IkcheckError, match="joint 'joint_piston' mimics joint 'joint_2'"):
        load_robot(f"{path}:link_piston")
