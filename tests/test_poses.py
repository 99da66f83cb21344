"""Pose inputs (docs/commands.md): every form, in the robot file's units, and every refusal."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ikcheck import IkcheckError, fk, load_robot
from ikcheck.model import poses as poses_mod
from ikcheck.model.kinematics import matrix_to_quat, matrix_to_rpy, rotation_angle
from ikcheck.model.poses import pose_from_options, poses_from_file, poses_to_yaml

#: Poses built from file-unit numbers agree with FK to rounding of a few operations.
EXACT = 1e-12


@pytest.fixture(scope="module")
def puma():
    return load_robot("puma560")


@pytest.fixture(scope="module")
def puma_mm(puma_mm_path):
    return load_robot(puma_mm_path)


@pytest.fixture(scope="module")
def poses_si(puma):
    """Three PUMA poses (SI, shape (3, 4, 4)) from seeded joint vectors."""
    q = np.random.default_rng(7).uniform(-1.5, 1.5, (3, 6))
    return fk(puma, q)


def file_units(robot, T):
    """xyz (N, 3) in the file's length unit, quat (N, 4), rpy (N, 3) in its angle unit."""
    return (
        T[:, :3, 3] / robot.length_scale,
        matrix_to_quat(T[:, :3, :3]),
        matrix_to_rpy(T[:, :3, :3]) / robot.angle_scale,
    )


def assert_same_poses(A, B):
    assert A.shape == B.shape
    assert np.abs(A[:, :3, 3] - B[:, :3, 3]).max() < EXACT
    assert rotation_angle(A[:, :3, :3] @ np.swapaxes(B[:, :3, :3], 1, 2)).max() < EXACT


# ---------------------------------------------------------------- command-line forms


@pytest.mark.parametrize("robot_name", ["puma", "puma_mm"])
def test_every_option_form_gives_the_same_si_pose(request, robot_name, poses_si):
    robot = request.getfixturevalue(robot_name)
    T = poses_si[:1]
    xyz, quat, rpy = (a[0].tolist() for a in file_units(robot, T))
    M = T[0].copy()
    M[:3, 3] /= robot.length_scale
    for got in (
        pose_from_options(robot, matrix=M.ravel().tolist()),
        pose_from_options(robot, xyz=xyz, quat=quat),
        pose_from_options(robot, xyz=xyz, rpy=rpy),
    ):
        assert got.shape == (1, 4, 4)
        assert_same_poses(got, T)


def test_units_are_the_robot_files(puma_mm):
    T = pose_from_options(puma_mm, xyz=[500, -200, 300], rpy=[90, 0, 0])
    assert np.allclose(T[0, :3, 3], [0.5, -0.2, 0.3], atol=1e-15)
    assert np.allclose(T[0, :3, :3], [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=1e-15)


def test_quaternion_is_normalized_within_tolerance(puma):
    T = pose_from_options(puma, xyz=[0, 0, 0], quat=[1.0005, 0, 0, 0])
    assert np.array_equal(T[0], np.eye(4))
    with pytest.raises(IkcheckError, match=r"^--quat: expected a unit quaternion .* norm 1\.002$"):
        pose_from_options(puma, xyz=[0, 0, 0], quat=[1.002, 0, 0, 0])


def test_nearly_orthonormal_matrix_is_projected_onto_a_rotation(puma):
    M = np.eye(4)
    M[0, 1] = 5e-7  # R R^T off identity by 5e-7: inside the 1e-6 of docs/commands.md
    T = pose_from_options(puma, matrix=M.ravel().tolist())[0]
    R = T[:3, :3]
    assert np.abs(R @ R.T - np.eye(3)).max() < 1e-15
    assert np.abs(R - M[:3, :3]).max() < 1e-6


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({}, "no pose given: use --matrix M11 ... M44"),
        ({"xyz": [1, 2, 3]}, "a pose by position needs both --xyz"),
        ({"quat": [1, 0, 0, 0]}, "a pose by position needs both --xyz"),
        (
            {"matrix": np.eye(4).ravel(), "rpy": [0, 0, 0]},
            "--matrix is a whole pose: give it alone, not with --rpy",
        ),
        ({"matrix": np.eye(4).ravel(), "xyz": [0, 0, 0]}, "not with --xyz"),
        ({"xyz": [0, 0, 0], "quat": [1, 0, 0, 0], "rpy": [0, 0, 0]}, "give one orientation"),
        ({"matrix": [1.0] * 15}, "--matrix: expected 16 numbers, found 15"),
        ({"xyz": [0, 0], "rpy": [0, 0, 0]}, "--xyz: expected 3 numbers, found 2"),
        ({"xyz": [0, 0, math.nan], "rpy": [0, 0, 0]}, "--xyz: expected finite numbers"),
        ({"xyz": [0, 0, 0], "rpy": [0, math.inf, 0]}, "--rpy: expected finite numbers"),
        ({"matrix": [*np.eye(4).ravel()[:15], 2.0]}, "--matrix: expected last row 0 0 0 1"),
        ({"matrix": np.diag([1, 1, -1, 1.0]).ravel()}, "with determinant +1, found determinant -1"),
        ({"matrix": np.diag([1, 1, 1.00001, 1.0]).ravel()}, "found R R^T off identity by 2e-05"),
        ({"matrix": np.zeros(16)}, "last row 0 0 0 1"),
    ],
)
def test_option_refusals(puma, options, message):
    with pytest.raises(IkcheckError) as exc:
        pose_from_options(puma, **options)
    assert message in str(exc.value)
    assert "\n" not in str(exc.value)


# ---------------------------------------------------------------- files


def yaml_list(robot, T) -> str:
    """The three poses as matrix, xyz+quat and xyz+rpy entries (file units)."""
    xyz, quat, rpy = file_units(robot, T)
    M = T[0].copy()
    M[:3, 3] /= robot.length_scale
    rows = ", ".join("[" + ", ".join(repr(x) for x in r) + "]" for r in M.tolist())
    return (
        f"- matrix: [{rows}]\n"
        f"- {{xyz: {xyz[1].tolist()}, quat: {quat[1].tolist()}}}\n"
        f"- xyz: {xyz[2].tolist()}\n  rpy: {rpy[2].tolist()}\n"
    )


@pytest.mark.parametrize("robot_name", ["puma", "puma_mm"])
def test_yaml_and_json_files(request, robot_name, poses_si, tmp_path):
    robot = request.getfixturevalue(robot_name)
    (tmp_path / "p.yaml").write_text(yaml_list(robot, poses_si))
    assert_same_poses(poses_from_file(robot, tmp_path / "p.yaml"), poses_si)
    xyz, quat, rpy = file_units(robot, poses_si)
    M = poses_si[0].copy()
    M[:3, 3] /= robot.length_scale
    entries = [
        {"matrix": M.tolist()},
        {"xyz": xyz[1].tolist(), "quat": quat[1].tolist()},
        {"rpy": rpy[2].tolist(), "xyz": xyz[2].tolist()},
    ]
    (tmp_path / "p.json").write_text(json.dumps(entries))
    assert_same_poses(poses_from_file(robot, tmp_path / "p.json"), poses_si)


@pytest.mark.parametrize("robot_name", ["puma", "puma_mm"])
@pytest.mark.parametrize("layout", ["quat", "rpy"])
def test_csv_files_both_headers(request, robot_name, layout, poses_si, tmp_path):
    robot = request.getfixturevalue(robot_name)
    xyz, quat, rpy = file_units(robot, poses_si)
    orient, names = (quat, "qw,qx,qy,qz") if layout == "quat" else (rpy, "roll,pitch,yaw")
    rows = [",".join(repr(float(v)) for v in (*p, *o)) for p, o in zip(xyz, orient)]
    lines = [f"x,y,z,{names}", *rows]
    (tmp_path / "p.csv").write_text("\n".join(lines) + "\n")
    assert_same_poses(poses_from_file(robot, tmp_path / "p.csv"), poses_si)


def test_csv_header_order_case_comments_blank_lines_and_bom(puma, tmp_path):
    text = "\ufeff# poses for the README\n Roll , Pitch,Yaw,X,Y,Z\n\n90,0,0,0.5,-0.2,0.3\n# done\n"
    (tmp_path / "p.csv").write_text(text, encoding="utf-8")
    T = poses_from_file(puma, tmp_path / "p.csv")
    assert T.shape == (1, 4, 4)
    assert np.allclose(T[0, :3, 3], [0.5, -0.2, 0.3], atol=1e-15)
    assert np.allclose(T[0, :3, :3], [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=1e-15)


_CSV_CELLS = st.one_of(
    st.floats(-9.0, 9.0).map(repr),
    st.floats(-9.0, 9.0).map(lambda x: f" {x:.3g} "),
    st.sampled_from(
        ["0", "+1.5", "-2e-3", "1_0", "1.", ".5", "\u0661", "abc", "", " ", "inf", "nan"]
    ),
)


@st.composite
def _csv_texts(draw):
    """CSV pose files, mostly well formed, with every kind of fault now and then."""
    layout = draw(st.sampled_from(list(poses_mod.CSV_HEADERS)))
    names = draw(st.permutations(layout))
    header = ",".join(f" {n.upper()}" if draw(st.booleans()) else n for n in names)
    lines = draw(st.lists(st.sampled_from(["# a note", "", " ,, ", "x"]), max_size=2))
    lines.append(header)
    for _ in range(draw(st.integers(1, 6))):
        line = draw(st.sampled_from(["pose", "pose", "pose", "# c,d", "", "short", "quoted"]))
        if line == "pose" and "qw" in layout:  # a unit quaternion, sometimes not unit
            xyz = [repr(draw(st.floats(-2, 2))) for _ in range(3)]
            quat = np.array([draw(st.floats(-1, 1)) for _ in range(4)]) + 1e-3
            quat /= np.linalg.norm(quat) * draw(st.sampled_from([1.0, 1.0, 0.5]))
            values = dict(zip(layout, xyz + [repr(float(v)) for v in quat]))
            line = ",".join(values[n] for n in names)
        elif line in ("pose", "short"):
            cells = [draw(_CSV_CELLS) for _ in range(len(layout) - (line == "short"))]
            line = ",".join(cells)
        elif line == "quoted":
            line = ",".join(['"1"'] + ["0"] * (len(layout) - 1))
        lines.append(line)
    end = draw(st.sampled_from(["\n", "\r\n", "\r"]))
    return end.join(lines) + draw(st.sampled_from(["", end]))


def _csv_outcome(reader, robot, text):
    try:
        batch = reader(text, "p.csv")
        return batch.transforms(robot).tobytes(), list(batch.labels)
    except IkcheckError as exc:
        return str(exc)


@settings(max_examples=300)
@given(_csv_texts())
def test_csv_bulk_reading_gives_what_cell_by_cell_reading_gives(puma, text):
    assert _csv_outcome(poses_mod._csv_batch, puma, text) == _csv_outcome(
        poses_mod._csv_cells, puma, text
    )


def test_csv_bulk_reading_takes_the_common_file_and_leaves_the_rest(puma):
    plain = "# poses\nx,y,z,roll,pitch,yaw\n0,1,2,3,4,5\r\n6,7,8,9,10,11\n"
    batch = poses_mod._csv_plain(plain.replace("\r\n", "\n"), "p.csv")
    assert batch is not None and batch.labels == ["line 3", "line 4"]
    assert poses_mod._csv_plain(plain, "p.csv") is not None
    for other in ("\n# a comment among the poses\n", "\n\n", '\n"1",2,3,4,5,6\n', "\r"):
        assert poses_mod._csv_plain(plain + other + "1,2,3,4,5,6\n", "p.csv") is None


_PIECES = ["x,y,z,qw,qx,qy,qz", "x,y,z,roll,pitch,yaw", "\n", "\r", ",", '"', "1", "-", "e"]
_PIECES += ["nan", "#", " ", "\0", "[", "]", "{", "}", ":", "- ", "matrix", "xyz", "quat", "rpy"]
_PIECES += ["!!python/object", "&a", "*a", "\\", "\x85", "\u2028", "1e999", "9" * 30]


@settings(max_examples=400)
@given(
    st.lists(st.sampled_from(_PIECES), min_size=1, max_size=40).map("".join),
    st.sampled_from([".csv", ".yaml", ".json", ".txt"]),
)
def test_any_text_is_read_or_refused_in_one_line(puma, tmp_path_factory, text, suffix):
    path = tmp_path_factory.mktemp("fuzz") / f"p{suffix}"
    path.write_bytes(text.encode())
    try:
        poses_from_file(puma, path)
    except IkcheckError as exc:
        assert "\n" not in str(exc) and "\r" not in str(exc)


def test_csv_lines_may_end_in_a_lone_carriage_return(puma, tmp_path):
    (tmp_path / "p.csv").write_bytes(b"x,y,z,roll,pitch,yaw\r0.1,0.2,0.3,0,0,0\r")
    assert np.allclose(poses_from_file(puma, tmp_path / "p.csv")[0, :3, 3], [0.1, 0.2, 0.3])


def test_format_follows_extension_else_csv_header_is_sniffed(puma, tmp_path):
    (tmp_path / "poses.txt").write_text("x,y,z,qw,qx,qy,qz\n0.1,0.2,0.3,1,0,0,0\n")
    assert np.allclose(poses_from_file(puma, tmp_path / "poses.txt")[0, :3, 3], [0.1, 0.2, 0.3])
    (tmp_path / "poses.yml").write_text('[{"xyz": [0.1, 0.2, 0.3], "quat": [1, 0, 0, 0]}]')
    assert np.allclose(poses_from_file(puma, tmp_path / "poses.yml")[0, :3, 3], [0.1, 0.2, 0.3])


def test_yaml_exponent_without_dot_is_a_number(puma, tmp_path):
    # PyYAML (YAML 1.1) would read 1e-3 as text; a pose file means the number.
    (tmp_path / "p.yaml").write_text("- {xyz: [1e-3, -2E2, 3.5e+1], rpy: [0, 0, 0]}\n")
    assert np.allclose(poses_from_file(puma, tmp_path / "p.yaml")[0, :3, 3], [1e-3, -200, 35])


BAD_FILES = [
    ("p.yaml", "", "p.yaml: empty file: expected a list of poses"),
    ("p.yaml", "  \n", "p.yaml: empty file"),
    ("p.yaml", "[]\n", "p.yaml: no poses: expected at least one pose"),
    ("p.yaml", "xyz: [0, 0, 0]\nrpy: [0, 0, 0]\n", "p.yaml: top level: expected a list of poses"),
    ("p.yaml", "- [1, 2]\n", "p.yaml: poses[0]: expected a mapping, found a list of 2"),
    (
        "p.yaml",
        "- {xyz: [0, 0, 0], rpy: [0, 0, 0], speed: 3}\n",
        "p.yaml: poses[0].speed: unknown key",
    ),
    ("p.yaml", "- {xyz: [0, 0, 0]}\n", "p.yaml: poses[0]: expected one of {matrix"),
    ("p.yaml", "- {rpy: [0, 0, 0]}\n", "poses[0]: expected one of"),
    ("p.yaml", "- {xyz: [0,0,0], rpy: [0,0,0], quat: [1,0,0,0]}\n", "poses[0]: expected one of"),
    (
        "p.yaml",
        "- {matrix: [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]], xyz: [0,0,0]}\n",
        "poses[0]: give either matrix or xyz with quat/rpy, not matrix and xyz",
    ),
    (
        "p.yaml",
        "- {xyz: [0, 0, 0], rpy: [0, 0, 0]}\n- {xyz: [0, 0], rpy: [0, 0, 0]}\n",
        "p.yaml: poses[1].xyz: expected a list of 3 numbers, found a list of 2",
    ),
    (
        "p.yaml",
        "- {xyz: [0, 0, 0], rpy: [0, 0, 0]}\n" * 3 + "- {xyz: [0, 0, 0], quat: [2, 0, 0, 0]}\n",
        "p.yaml: poses[3].quat: expected a unit quaternion (w, x, y, z), norm within 0.001 of 1, "
        "found norm 2",
    ),
    (
        "p.yaml",
        "- {xyz: [0, 0, x], rpy: [0, 0, 0]}\n",
        "p.yaml: poses[0].xyz[2]: expected a number, found 'x'",
    ),
    (
        "p.yaml",
        "- {xyz: [0, 0, true], rpy: [0, 0, 0]}\n",
        "poses[0].xyz[2]: expected a number, found boolean True",
    ),
    (
        "p.yaml",
        "- {xyz: [0, 0, .nan], rpy: [0, 0, 0]}\n",
        "poses[0].xyz[2]: expected a finite number",
    ),
    (
        "p.yaml",
        "- {matrix: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]}\n",
        "poses[0].matrix: expected a 4x4 matrix (a list of 4 rows of 4 numbers), found a list of 3",
    ),
    (
        "p.yaml",
        "- {matrix: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1]]}\n",
        "poses[0].matrix[3]: expected a list of 4 numbers",
    ),
    (
        "p.yaml",
        "- {matrix: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0.5, 1]]}\n",
        "poses[0].matrix: expected last row 0 0 0 1, found 0 0 0.5 1",
    ),
    (
        "p.yaml",
        "- {matrix: [[0, 1, 0, 0], [1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}\n",
        "poses[0].matrix: expected a rotation part orthonormal to 1e-06 with determinant +1, "
        "found determinant -1",
    ),
    (
        "p.yaml",
        "- &a {xyz: [0, 0, 0], rpy: [0, 0, 0]}\n- *a\n",
        "aliases (*name) are not allowed in a pose file",
    ),
    ("p.yaml", "- {xyz: [0, 0, 0]\n", "p.yaml: not valid YAML at line 2"),
    ("p.yaml", "[" * 5000 + "]" * 5000, "nesting"),
    (
        "p.json",
        '[{"xyz": [0, 0, NaN], "rpy": [0, 0, 0]}]',
        "p.json: poses[0].xyz[2]: expected a finite number",
    ),
    (
        "p.json",
        '[{"xyz": [0, 0, 0], "rpy": [0, 0, 0]},]',
        "p.json: not valid JSON at line 1, column 39",
    ),
    ("p.json", "[" * 100000 + "]" * 100000, "p.json: nesting too deep"),
    ("p.json", "[" + "9" * 5000 + "]", "p.json: not valid JSON: a number too large to read"),
    ("p.yaml", "- {xyz: [0, 0, " + "9" * 5000 + "], rpy: [0, 0, 0]}", "not valid YAML: a number"),
    ("p.yaml", "- {xyz: [0, 0, " + "9" * 400 + "], rpy: [0, 0, 0]}", "xyz[2]: expected a finite"),
    ("p.yaml", "- {xyz: [0, 0, 0], xyz: [1, 1, 1], rpy: [0, 0, 0]}", "duplicate key 'xyz'"),
    (
        "p.csv",
        "a,b,c\n1,2,3\n",
        "p.csv: line 1: expected the header x,y,z,qw,qx,qy,qz or x,y,z,roll,pitch,yaw, found "
        "'a,b,c'",
    ),
    ("p.csv", "x,y,z,qw,qx,qy\n", "p.csv: line 1: expected the header"),
    ("p.csv", "x,y,z,roll,pitch,yaw,roll\n", "p.csv: line 1: expected the header"),
    (
        "p.csv",
        "# only a comment\n",
        "p.csv: no header: expected a line x,y,z,qw,qx,qy,qz or x,y,z,roll,pitch,yaw",
    ),
    (
        "p.csv",
        "x,y,z,roll,pitch,yaw\n" + "0,0,0,0,0,0\n" * 3 + "0,0,0,0,0\n",
        "p.csv: line 5: expected 6 values (x,y,z,roll,pitch,yaw), found 5",
    ),
    (
        "p.csv",
        "x,y,z,roll,pitch,yaw\n0,0,0,0,abc,0\n",
        "p.csv: line 2, column pitch: expected a number, found 'abc'",
    ),
    (
        "p.csv",
        "x,y,z,roll,pitch,yaw\n0,0,0,0,,0\n",
        "p.csv: line 2, column pitch: expected a number, found ''",
    ),
    (
        "p.csv",
        "x,y,z,roll,pitch,yaw\n0,inf,0,0,0,0\n",
        "line 2, column y: expected a finite number, found 'inf'",
    ),
    (
        "p.csv",
        "x,y,z,qw,qx,qy,qz\n0,0,0,1,0,0,0\n0,0,0,0.5,0,0,0\n",
        "p.csv: line 3 (quat): expected a unit quaternion (w, x, y, z), norm within 0.001 of 1, "
        "found norm 0.5",
    ),
    ("p.csv", '"a\nb\x1b",c\n', "p.csv: line 2: expected the header"),
    (
        "p.csv",
        'x,y,z,roll,pitch,yaw\n"' + "1" * 200_000 + '",0,0,0,0,0\n',
        "p.csv: line 2: not CSV: field larger than field limit",
    ),
]


@pytest.mark.parametrize(
    ("name", "content", "message"),
    BAD_FILES,
    ids=[f"{name}-{i}" for i, (name, _, _) in enumerate(BAD_FILES)],
)
def test_bad_files_are_refused_naming_file_entry_and_expectation(
    puma, tmp_path, name, content, message
):
    path = tmp_path / name
    path.write_text(content)
    with pytest.raises(IkcheckError) as exc:
        poses_from_file(puma, path)
    text = str(exc.value)
    assert text.startswith(str(path) + ": ")
    assert message in text
    assert "\n" not in text


def test_unreadable_files(puma, tmp_path, monkeypatch):
    with pytest.raises(IkcheckError, match="nothere.yaml: cannot read: No such file or directory"):
        poses_from_file(puma, tmp_path / "nothere.yaml")
    (tmp_path / "bin.yaml").write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(IkcheckError, match="bin.yaml: not a text file"):
        poses_from_file(puma, tmp_path / "bin.yaml")
    (tmp_path / "big.yaml").write_text("- {xyz: [0, 0, 0], rpy: [0, 0, 0]}\n" * 10)
    monkeypatch.setattr(poses_mod, "MAX_POSE_FILE_BYTES", 100)
    with pytest.raises(IkcheckError, match=r"big.yaml: file is over 100 bytes: not a pose file"):
        poses_from_file(puma, tmp_path / "big.yaml")


# ---------------------------------------------------------------- writer


@pytest.mark.parametrize("robot_name", ["puma", "puma_mm"])
def test_writer_round_trips_in_file_units(request, robot_name, tmp_path):
    robot = request.getfixturevalue(robot_name)
    q = np.random.default_rng(3).uniform(-2, 2, (5, 6))
    T = fk(robot, q)
    notes = ["wrong solution\nq = (1, 2, 3)", "", "missing: back down flip", "", "x"]
    text = poses_to_yaml(robot, T, notes)
    assert f"translation in {robot.length_unit}" in text.splitlines()[0]
    assert "# wrong solution\n# q = (1, 2, 3)\n- matrix:" in text
    (tmp_path / "failures.yaml").write_text(text)
    back = poses_from_file(robot, tmp_path / "failures.yaml")
    assert back.shape == (5, 4, 4)
    assert np.abs(back - T).max() < 1e-15
    # The file really is in the robot's units: the translation column as written.
    first = poses_from_file(load_robot("puma560"), tmp_path / "failures.yaml")[0]
    assert np.allclose(first[:3, 3], T[0, :3, 3] / robot.length_scale, rtol=1e-15)


def test_writer_single_pose_and_refusals(puma):
    text = poses_to_yaml(puma, np.eye(4))
    assert text.count("- matrix:") == 1
    with pytest.raises(IkcheckError, match="poses must be finite"):
        poses_to_yaml(puma, np.full((4, 4), np.nan))
    with pytest.raises(IkcheckError, match="2 comments for 1 poses"):
        poses_to_yaml(puma, np.eye(4), ["a", "b"])
