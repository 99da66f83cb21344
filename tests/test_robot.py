"""Robot files (docs/robot-file.md): bad files refused in one line, units, joints, frames,
to_dict."""

from __future__ import annotations

import json
import math
import time
import tracemalloc

import numpy as np
import pytest

from ikcheck import fk, load_robot
from ikcheck.errors import IkcheckError
from ikcheck.model.kinematics import rpy_to_matrix
from ikcheck.model.robot import MAX_FILE_BYTES, bundled_robots, robot_from_dict

#: FK of the same robot written two ways agrees to rounding of unit conversions.
SAME_POSE_TOL = 1e-12
#: A hostile file must be refused within this many seconds: a bound that only catches a
#: hang (an expanded bomb takes minutes), ten times what the slowest case needs on a
#: loaded 2-core machine (0.33 s idle, under 3 s with two busy processes per core)...
HOSTILE_SECONDS = 30.0
#: ... and with at most this much Python memory allocated while parsing.
HOSTILE_PEAK_BYTES = 50_000_000

GOOD = """\
name: Two links
joints:
  - {a: 1, alpha: 0}
  - {a: 1}
"""
ONE = "name: X\njoints:\n  - {a: 1}\n"


def joints(*rows: str) -> str:
    return "name: X\njoints:\n" + "".join(f"  - {r}\n" for r in rows)


def _deep_block(levels: int) -> str:
    return "name: X\njoints:\n" + "".join(" " * (i + 1) + "- \n" for i in range(levels))


# (file text, text the message must contain after "Error: <file>: ")
BAD_FILES = {
    "missing name": (
        "joints:\n  - {a: 1}\n",
        "name: missing required key (expected a one-line text)",
    ),
    "missing joints": (
        "name: X\n",
        "joints: missing required key (expected a list of at least one joint)",
    ),
    "unknown top key": (ONE + "colour: red\n", "colour: unknown key (expected one of name,"),
    "unknown joint key": (joints("{a: 1}", "{alfa: 1}"), "joints[1].alfa: unknown key"),
    "unknown base key": (ONE + "base: {xyz: [0, 0, 0], ypr: [0, 0, 0]}\n", "base.ypr: unknown key"),
    "unknown units key": (ONE + "units: {time: s}\n", "units.time: unknown key"),
    "joints not a list": (
        "name: X\njoints: {a: 1}\n",
        "joints: expected a list of joints, found a mapping",
    ),
    "joint not a mapping": (joints("[1, 2]"), "joints[0]: expected a mapping, found a list of 2"),
    "boolean number": (
        joints("{a: 1}", "{alpha: true}"),
        "joints[1].alpha: expected a number, found boolean True",
    ),
    "boolean in limits": (
        joints("{limits: [0, yes]}"),
        "joints[0].limits[1]: expected a number, found boolean True",
    ),
    "text number": (joints("{d: abc}"), "joints[0].d: expected a number, found 'abc'"),
    "quoted number": (joints("{d: '0.5'}"), "joints[0].d: expected a number, found '0.5'"),
    "null number": (
        joints("{theta: null}"),
        "joints[0].theta: expected a number, found nothing (null)",
    ),
    "date number": (
        joints("{a: 2001-02-03}"),
        "joints[0].a: expected a number, found datetime.date",
    ),
    "infinite": (joints("{a: .inf}"), "joints[0].a: expected a finite number, found inf"),
    "nan": (joints("{a: 1}", "{d: .nan}"), "joints[1].d: expected a finite number, found nan"),
    "huge integer": (joints("{a: " + "9" * 400 + "}"), "joints[0].a: expected a finite number"),
    "integer too long to read": (
        joints("{a: " + "9" * 5000 + "}"),
        "not valid YAML: a number too large",
    ),
    "no joints": ("name: X\njoints: []\n", "joints: expected at least one joint"),
    "limits reversed": (
        joints("{limits: [10, -10]}"),
        "joints[0].limits: expected lower <= upper, found [10, -10]",
    ),
    "limits size": (
        joints("{limits: [1, 2, 3]}"),
        "joints[0].limits: expected a list of 2 numbers",
    ),
    "unknown length unit": (
        ONE + "units: {length: cm}\n",
        "units.length: expected one of m, mm, found 'cm'",
    ),
    "unknown angle unit": (
        ONE + "units: {angle: grad}\n",
        "units.angle: expected one of rad, deg, found 'grad'",
    ),
    "units not a mapping": (ONE + "units: mm\n", "units: expected a mapping, found 'mm'"),
    "unknown convention": (
        ONE + "convention: craig\n",
        "convention: expected one of dh, mdh, found 'craig'",
    ),
    "unknown joint type": (
        joints("{type: helical}"),
        "joints[0].type: expected one of revolute, prismatic",
    ),
    "matrix scaled": (
        ONE + "base: [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n",
        "base: expected a rigid transform (rotation part orthonormal with determinant +1)",
    ),
    "matrix reflection": (
        ONE + "tool: [[-1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n",
        "tool: expected a rigid transform (rotation part orthonormal with determinant +1)",
    ),
    "matrix last row": (
        ONE + "tool: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1]]\n",
        "tool: expected a rigid transform with last row 0 0 0 1",
    ),
    "matrix 3x4": (
        ONE + "base: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]\n",
        "base: expected {xyz, rpy} or a 4x4 matrix",
    ),
    "matrix entry": (
        ONE + "base: [[1, 0, 0, 0], [0, 1, 0, x], [0, 0, 1, 0], [0, 0, 0, 1]]\n",
        "base[1][3]: expected a number, found 'x'",
    ),
    "frame a number": (
        ONE + "tool: 0.1\n",
        "tool: expected {xyz, rpy}, {xyz, quat} or a 4x4 matrix, found 0.1",
    ),
    "xyz size": (
        ONE + "base: {xyz: [0, 0]}\n",
        "base.xyz: expected a list of 3 numbers, found a list of 2",
    ),
    "rpy entry": (
        ONE + "tool: {rpy: [0, no, 0]}\n",
        "tool.rpy[1]: expected a number, found boolean False",
    ),
    "rpy and quat": (
        ONE + "tool: {rpy: [0, 0, 0], quat: [1, 0, 0, 0]}\n",
        "tool: give either rpy or quat",
    ),
    "quat not unit": (
        ONE + "tool: {quat: [2, 0, 0, 0]}\n",
        "tool.quat: expected a unit quaternion",
    ),
    "name empty": ("name: ''\njoints:\n  - {a: 1}\n", "name: expected a one-line text of 1 to 200"),
    "name two lines": ('name: "a\\nb"\njoints:\n  - {a: 1}\n', "name: expected a one-line text"),
    "name a list": (
        "name: [a]\njoints:\n  - {a: 1}\n",
        "name: expected a one-line text, found a list of 1",
    ),
    "top level list": ("- name: X\n", "top level: expected a mapping, found a list of 1"),
    "top level text": ("just words\n", "top level: expected a mapping, found 'just words'"),
    "empty file": ("", "empty file: expected a mapping with keys name and joints"),
    "only comments": ("# nothing here\n", "empty file"),
    "not YAML": ("name: [unclosed\n", "not valid YAML at line 2, column 1"),
    "tab indentation": ("name: X\njoints:\n\t- {a: 1}\n", "not valid YAML at line 3"),
    "two documents": (
        ONE + "---\n" + ONE,
        "not valid YAML at line 4, column 1: but found another document",
    ),
    "python tag": (joints("!!python/object/apply:os.system [ls]"), "not valid YAML at line 3"),
    "duplicate key": (
        ONE + "name: Y\n",
        "not valid YAML at line 4, column 1: duplicate key 'name'",
    ),
    "duplicate joint key": (
        joints("{a: 1, a: 2}"),
        "not valid YAML at line 3, column 12: duplicate key 'a'",
    ),
    "alias": (
        "base: &b {xyz: [0, 0, 0]}\ntool: *b\n" + ONE,
        "aliases (*name) are not allowed in a robot file",
    ),
    "NUL character": ("name: X\x00\njoints: []\n", "not valid YAML: unacceptable character #x0000"),
}

# Files built to cost time or memory: refused quickly, in bounded memory.
HOSTILE_FILES = {
    "alias bomb": (
        "a: &a [x, x, x, x, x, x, x, x, x]\n"
        + "".join(
            f"{c}: &{c} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}]\n"
            for p, c in zip("abcdefgh", "bcdefghi")
        )
        + ONE,
        "aliases (*name) are not allowed",
    ),
    "flow nesting 20000 deep": (
        "name: X\njoints: " + "[" * 20_000 + "]" * 20_000 + "\n",
        "nesting too deep",
    ),
    "mapping nesting 50000 deep": (
        "name: X\njoints: " + "{a: " * 50_000 + "1" + "}" * 50_000,
        "nesting too deep",
    ),
    "block nesting 1300 deep": (_deep_block(1300), "nesting too deep at line 34"),
    "too many values": (
        "name: X\njoints: [" + ", ".join(["{a: 1}"] * 100_000) + "]\n",
        "more than 5000 values",
    ),
    "huge file": (
        "name: X\n" + "#" * (MAX_FILE_BYTES + 10) + "\n",
        f"file is over {MAX_FILE_BYTES} bytes",
    ),
}


def _assert_refused(result, path, expected: str) -> None:
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    message = result.stderr.strip()
    assert "\n" not in message, "the message is one line"
    assert message.startswith(f"Error: {path}: "), message
    assert expected in message, message


@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_bad_file_is_refused_by_the_cli_naming_file_key_and_expectation(case, invoke, robot_file):
    text, expected = BAD_FILES[case]
    path = robot_file(text)
    _assert_refused(invoke("fk", str(path), "0", "0"), path, expected)


@pytest.mark.parametrize("case", sorted(HOSTILE_FILES))
def test_hostile_file_is_refused_quickly_in_bounded_memory(case, invoke, robot_file):
    text, expected = HOSTILE_FILES[case]
    path = robot_file(text)
    _assert_refused(invoke("fk", str(path), "0"), path, expected)
    tracemalloc.start()
    start = time.perf_counter()
    with pytest.raises(IkcheckError):
        load_robot(path)
    seconds = time.perf_counter() - start
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert seconds < HOSTILE_SECONDS
    assert peak < HOSTILE_PEAK_BYTES, f"{peak} bytes"


def test_binary_file_is_refused(invoke, robot_file):
    path = robot_file(bytes(range(256)) * 20, name="robot.bin")
    _assert_refused(invoke("fk", str(path), "0"), path, "not a text file (expected UTF-8 YAML)")


def test_directory_as_robot_is_refused(invoke, tmp_path):
    _assert_refused(
        invoke("fk", str(tmp_path), "0"), tmp_path, "a directory: expected a robot file"
    )


@pytest.mark.parametrize("spec", ["no/such/file.yaml", "nosuchrobot"])
def test_missing_file_or_unknown_name_is_refused_listing_the_bundled_robots(invoke, spec):
    result = invoke("fk", spec, "0")
    _assert_refused(result, spec, "no such robot file, and no bundled robot of that name")
    assert "puma560" in result.stderr


def test_a_file_name_the_system_refuses_is_a_one_line_error():
    with pytest.raises(IkcheckError, match="not a usable file name"):
        load_robot("x" * 5000)


# ---------------------------------------------------------------- units, joints, frames


def test_units_mm_deg_and_m_rad_describe_the_same_robot(robot_file):
    si = load_robot(
        robot_file(
            f"""\
        name: SI
        base: {{xyz: [0.1, 0.2, 0.3], rpy: [0.1, 0.2, 0.3]}}
        tool: {{xyz: [0, 0, 0.05]}}
        joints:
          - {{a: 0.1, alpha: {math.pi / 2}, d: 0.4, limits: [{-math.pi / 2}, {math.pi / 2}]}}
          - {{a: 0.5, theta: {math.pi / 6}}}
          - {{type: prismatic, d: 0.02, limits: [0, 0.3]}}
        """,
            "si.yaml",
        )
    )
    mm = load_robot(
        robot_file(
            f"""\
        name: mm
        units: {{length: mm, angle: deg}}
        base: {{xyz: [100, 200, 300], rpy: {np.degrees([0.1, 0.2, 0.3]).tolist()}}}
        tool: {{xyz: [0, 0, 50]}}
        joints:
          - {{a: 100, alpha: 90, d: 400, limits: [-90, 90]}}
          - {{a: 500, theta: 30}}
          - {{type: prismatic, d: 20, limits: [0, 300]}}
        """,
            "mm.yaml",
        )
    )
    assert (mm.length_unit, mm.angle_unit) == ("mm", "deg")
    a, b = si.to_dict(), mm.to_dict()
    for ja, jb in zip(a["joints"], b["joints"]):
        for key in ("a", "alpha", "d", "theta"):
            assert jb[key] == pytest.approx(ja[key], abs=SAME_POSE_TOL)
        assert (ja["limits"] is None) == (jb["limits"] is None)
        if ja["limits"]:
            assert jb["limits"] == pytest.approx(ja["limits"], abs=SAME_POSE_TOL)
    assert mm.joints[2].limits == pytest.approx((0.0, 0.3))  # a prismatic limit is a length
    q = np.random.default_rng(0).uniform(-1, 1, (50, 3))
    np.testing.assert_allclose(fk(mm, q), fk(si, q), atol=SAME_POSE_TOL)
    # command-line numbers are in the file's units
    np.testing.assert_allclose(mm.from_file_units([90, 30, 100]), [math.pi / 2, math.pi / 6, 0.1])
    np.testing.assert_allclose(mm.to_file_units([math.pi / 2, math.pi / 6, 0.1]), [90, 30, 100])


def test_prismatic_joint_slides_along_z_from_its_offset(robot_file):
    robot = load_robot(
        robot_file(joints("{type: prismatic, d: 0.5, theta: 90, a: 0.2}") + "units: {angle: deg}\n")
    )
    assert not robot.joints[0].revolute
    for q in (0.0, 0.3, -0.1):
        T = fk(robot, [q])
        # A = Rz(90) Tz(0.5 + q) Tx(0.2): x axis along world y
        np.testing.assert_allclose(T[:3, 3], [0, 0.2, 0.5 + q], atol=1e-15)
        np.testing.assert_allclose(T[:3, 0], [0, 1, 0], atol=1e-15)


def test_revolute_joint_turns_from_its_theta_offset(robot_file):
    robot = load_robot(robot_file(joints("{a: 1, theta: 0.25, d: 0.1}")))
    T = fk(robot, [0.5])
    np.testing.assert_allclose(T[:3, 3], [math.cos(0.75), math.sin(0.75), 0.1], atol=1e-15)


def test_mdh_row_transform_is_rx_tx_rz_tz(robot_file):
    robot = load_robot(
        robot_file("convention: mdh\n" + joints("{alpha: 0.3, a: 0.2, theta: 0.1, d: 0.4}"))
    )
    q = 0.7
    c, s = math.cos(0.3), math.sin(0.3)
    # Rx(alpha) Tx(a) Rz(theta + q) Tz(d): the origin is at Rx(alpha) (a, 0, d)
    np.testing.assert_allclose(fk(robot, [q])[:3, 3], [0.2, -s * 0.4, c * 0.4], atol=1e-15)
    np.testing.assert_allclose(fk(robot, [q])[:3, 2], [0, -s, c], atol=1e-15)


def _frame_robot(robot_file, base: str, tool: str, name: str):
    return load_robot(robot_file(GOOD + f"base: {base}\ntool: {tool}\n", name))


def test_base_and_tool_as_xyz_rpy_quat_and_matrix_agree(robot_file):
    rpy_b, rpy_t = np.array([0.3, -0.2, 1.1]), np.array([-0.5, 0.4, 0.2])
    Rb, Rt = rpy_to_matrix(rpy_b), rpy_to_matrix(rpy_t)
    Mb = np.eye(4)
    Mb[:3, :3], Mb[:3, 3] = Rb, [0.1, -0.2, 0.3]
    Mt = np.eye(4)
    Mt[:3, :3], Mt[:3, 3] = Rt, [0.0, 0.05, 0.1]
    as_rpy = _frame_robot(
        robot_file,
        f"{{xyz: [0.1, -0.2, 0.3], rpy: {rpy_b.tolist()}}}",
        f"{{xyz: [0, 0.05, 0.1], rpy: {rpy_t.tolist()}}}",
        "rpy.yaml",
    )
    as_matrix = _frame_robot(robot_file, json.dumps(Mb.tolist()), json.dumps(Mt.tolist()), "m.yaml")
    half = 0.5 * 0.7
    as_quat = _frame_robot(
        robot_file,
        "{quat: [" + f"{math.cos(half)}, 0, 0, {math.sin(half)}" + "]}",
        "{xyz: [0, 0, 0.1]}",
        "q.yaml",
    )
    np.testing.assert_allclose(as_rpy.base, Mb, atol=1e-15)
    np.testing.assert_allclose(as_rpy.tool, Mt, atol=1e-15)
    q = np.random.default_rng(1).uniform(-3, 3, (20, 2))
    np.testing.assert_allclose(fk(as_rpy, q), fk(as_matrix, q), atol=SAME_POSE_TOL)
    # T = base A1 A2 tool: a quaternion base about z by 0.7 rad turns the whole arm by 0.7
    T0 = fk(as_quat, [0.0, 0.0])
    np.testing.assert_allclose(T0[:3, 3], [2 * math.cos(0.7), 2 * math.sin(0.7), 0.1], atol=1e-14)


def test_rpy_in_a_robot_file_is_fixed_axis_roll_pitch_yaw(robot_file):
    robot = load_robot(robot_file(GOOD + "units: {angle: deg}\ntool: {rpy: [0, 0, 90]}\n"))
    # yaw 90 deg about the flange z: the TCP x axis is the flange y axis
    T = fk(robot, [0, 0])
    np.testing.assert_allclose(T[:3, 0], [0, 1, 0], atol=1e-15)


# ---------------------------------------------------------------- to_dict (docs/tested-ik.md)


def test_to_dict_is_si_with_every_default_filled(robot_file):
    robot = load_robot(
        robot_file(
            """\
        name: Defaults
        units: {length: mm, angle: deg}
        tool: {xyz: [0, 0, 100]}
        joints:
          - {a: 100, limits: [-90, 90]}
          - {type: prismatic}
        """
        )
    )
    d = robot.to_dict()
    assert set(d) == {"name", "convention", "units", "base", "tool", "joints"}
    assert d["name"] == "Defaults"
    assert d["convention"] == "dh"
    assert d["units"] == {"length": "m", "angle": "rad"}
    assert d["base"] == np.eye(4).tolist()
    assert d["tool"] == [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.1], [0, 0, 0, 1]]
    j0, j1 = d["joints"]
    assert set(j0) == set(j1) == {"type", "a", "alpha", "d", "theta", "limits"}
    assert j0["type"] == "revolute" and j1["type"] == "prismatic"
    assert j0["a"] == pytest.approx(0.1) and j0["alpha"] == j0["d"] == j0["theta"] == 0
    assert j0["limits"] == pytest.approx([-math.pi / 2, math.pi / 2])
    assert j1["limits"] is None
    assert json.loads(json.dumps(d, allow_nan=False)) == d  # plain JSON types only
    for row in d["base"] + d["tool"]:
        assert all(type(x) is float for x in row)


def test_to_dict_is_fresh_and_reads_back_as_the_same_robot():
    robot = load_robot("kuka_kr6")
    d = robot.to_dict()
    d["joints"][0]["a"] = 99.0
    d["tool"][0][3] = 99.0
    assert robot.to_dict()["joints"][0]["a"] != 99.0
    again = robot_from_dict(robot.to_dict(), "<dict>")
    q = np.random.default_rng(2).uniform(-2, 2, (20, 6))
    np.testing.assert_allclose(fk(again, q), fk(robot, q), atol=SAME_POSE_TOL)


@pytest.mark.parametrize("name", sorted(bundled_robots()))
def test_every_bundled_robot_loads_with_real_limits(name):
    robot = load_robot(name)
    assert robot.n >= 1
    assert np.all(np.isfinite(robot.lower)) and np.all(np.isfinite(robot.upper))
    assert np.all(robot.lower < robot.upper)


def test_any_dh_table_and_its_shifted_mdh_table_give_the_same_poses():
    """Row i of the mdh twin holds (alpha_{i-1}, a_{i-1}) of dh row i-1; the last
    dh row's Tx(a_n) Rx(alpha_n) becomes the mdh tool. Revolute and prismatic joints."""
    rng = np.random.default_rng(7)
    for _ in range(20):
        n = int(rng.integers(1, 8))
        kinds = rng.choice(["revolute", "prismatic"], n)
        a, alpha, d, theta = rng.uniform(-1, 1, (4, n))
        dh = [
            {"type": str(k), "a": a[i], "alpha": alpha[i], "d": d[i], "theta": theta[i]}
            for i, k in enumerate(kinds)
        ]
        mdh = [
            {
                "type": str(k),
                "a": a[i - 1] if i else 0.0,
                "alpha": alpha[i - 1] if i else 0.0,
                "d": d[i],
                "theta": theta[i],
            }
            for i, k in enumerate(kinds)
        ]
        ca, sa = math.cos(alpha[-1]), math.sin(alpha[-1])
        tool = [[1, 0, 0, a[-1]], [0, ca, -sa, 0], [0, sa, ca, 0], [0, 0, 0, 1]]
        r_dh = robot_from_dict({"name": "dh", "joints": dh})
        r_mdh = robot_from_dict({"name": "mdh", "convention": "mdh", "joints": mdh, "tool": tool})
        q = rng.uniform(-3, 3, (10, n))
        np.testing.assert_allclose(fk(r_mdh, q), fk(r_dh, q), atol=SAME_POSE_TOL)


def test_exponent_without_a_dot_is_a_number(robot_file):
    # PyYAML alone reads "1e-1" as text; robot files written by other tools often have it.
    path = robot_file("name: tiny\njoints:\n  - {a: 1e-1, alpha: 0, d: 2E-2}\n")
    robot = load_robot(path)
    assert robot.joints[0].a == 0.1 and robot.joints[0].d == 0.02
