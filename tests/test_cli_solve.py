"""``ikcheck solve``: every pose form, unreachable and singular poses, refusals, JSON, turns."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from rich.console import Console

from ikcheck import fk, load_robot, pose_error
from ikcheck.cli.solve import solution_table
from ikcheck.model.kinematics import matrix_to_quat, matrix_to_rpy
from ikcheck.solver.reference import solve

SAMPLES = Path(__file__).resolve().parent.parent / "samples" / "poses"
#: Every reference solution reaches its pose to this (issue 3: exactness 1e-9 m, 1e-9 rad).
EXACT = 1e-9
#: A generic PUMA 560 joint vector (file units, degrees) inside the limits.
Q_GENERIC_DEG = [20.0, -30.0, 40.0, 50.0, -60.0, 70.0]
#: The zero pose of PUMA 560 (every joint 0: q5 = 0, wrist singular), file units.
ZERO_POSE = ["--xyz", "0.4521", "-0.15005", "0.4318", "--quat", "1", "0", "0", "0"]
FAR_POSE = ["--xyz", "2", "0", "0", "--rpy", "0", "0", "0"]


def _refuse_constant(name):
    raise AssertionError(f"JSON is not strict: {name}")


def solve_json(invoke, *args: str) -> list[dict]:
    """Run ``ikcheck solve ARGS --json -`` and return the parsed (strict) JSON."""
    result = invoke("solve", *args, "--json", "-", catch_exceptions=False)
    assert result.exit_code == 0, result.stderr
    return json.loads(result.stdout, parse_constant=_refuse_constant)


def pose_args(robot, T: np.ndarray, form: str) -> list[str]:
    """Command-line options for pose ``T`` (SI, (4, 4)) in the robot file's units."""
    xyz = T[:3, 3] / robot.length_scale
    if form == "matrix":
        M = T.copy()
        M[:3, 3] = xyz
        return ["--matrix", *map(repr, M.ravel().tolist())]
    if form == "quat":
        return [
            "--xyz",
            *map(repr, xyz.tolist()),
            "--quat",
            *map(repr, matrix_to_quat(T[:3, :3]).tolist()),
        ]
    rpy = matrix_to_rpy(T[:3, :3]) / robot.angle_scale
    return ["--xyz", *map(repr, xyz.tolist()), "--rpy", *map(repr, rpy.tolist())]


def check_entry(robot, entry: dict) -> np.ndarray:
    """Each solution of one JSON entry reaches its pose; returns q, shape (k, n), SI."""
    T = np.array(entry["pose"])
    assert set(entry) >= {"pose", "reachable", "singular", "solutions"}
    q = np.array([s["q"] for s in entry["solutions"]]).reshape(-1, robot.n)
    if len(q):
        dt, dr = pose_error(T, fk(robot, q))
        assert dt.max() < EXACT and dr.max() < EXACT
        reported = np.array(
            [[s["translation_error"], s["rotation_error"]] for s in entry["solutions"]]
        )
        assert np.all(reported < EXACT)
        inside = np.all((q >= robot.lower - 1e-12) & (q <= robot.upper + 1e-12), axis=1)
        assert [s["within_limits"] for s in entry["solutions"]] == inside.tolist()
        assert all(isinstance(s["config"], str) and s["config"] for s in entry["solutions"])
    return q


def contains_mod_2pi(q: np.ndarray, q0: np.ndarray, revolute: np.ndarray) -> bool:
    d = q - q0
    d = np.where(revolute, (d + np.pi) % (2 * np.pi) - np.pi, d)
    return bool(np.any(np.abs(d).max(axis=1) < 1e-9))


# ---------------------------------------------------------------- pose forms


@pytest.mark.parametrize("robot_spec", ["puma560", "mm"])
@pytest.mark.parametrize("form", ["matrix", "quat", "rpy"])
def test_every_option_form_finds_the_original_joint_vector(invoke, puma_mm_path, robot_spec, form):
    spec = str(puma_mm_path) if robot_spec == "mm" else robot_spec
    robot = load_robot(spec)
    q0 = robot.from_file_units(np.array(Q_GENERIC_DEG))
    T = fk(robot, q0)
    (entry,) = solve_json(invoke, spec, *pose_args(robot, T, form))
    assert np.abs(np.array(entry["pose"]) - T).max() < 1e-12  # SI in the JSON
    assert entry["reachable"] is True and entry["singular"] == []
    q = check_entry(robot, entry)
    assert len(q) == 8  # a generic PUMA 560 pose
    assert len({s["config"] for s in entry["solutions"]}) == 8
    assert contains_mod_2pi(q, q0, robot.revolute)


def test_negative_numbers_after_options(invoke):
    (entry,) = solve_json(
        invoke, "puma560", "--xyz", "0.4", "-0.3", "0.2", "--rpy", "-30", "45", "-60"
    )
    assert np.allclose(np.array(entry["pose"])[:3, 3], [0.4, -0.3, 0.2], atol=1e-15)
    assert np.allclose(matrix_to_rpy(np.array(entry["pose"])[:3, :3]), np.radians([-30, 45, -60]))
    check_entry(load_robot("puma560"), entry)


@pytest.mark.parametrize("ext", ["yaml", "json", "csv"])
def test_sample_pose_files(invoke, ext):
    robot = load_robot("puma560")
    entries = solve_json(invoke, "puma560", "--poses", str(SAMPLES / f"puma560.{ext}"))
    assert len(entries) == 4
    for entry in entries:
        check_entry(robot, entry)
    generic, generic2, zero, far = entries
    assert len(generic["solutions"]) == 8 and generic["singular"] == []
    assert len(generic2["solutions"]) == 8
    assert zero["singular"] == ["wrist"]
    assert contains_mod_2pi(check_entry(robot, zero), np.zeros(6), robot.revolute)
    assert far["reachable"] is False and far["solutions"] == [] and far["reason"] == "out of reach"


def test_sample_files_agree(invoke):
    runs = [
        solve_json(invoke, "puma560", "--poses", str(SAMPLES / f"puma560.{e}"))
        for e in ("yaml", "json", "csv")
    ]
    for other in runs[1:]:
        for a, b in zip(runs[0], other):
            assert np.abs(np.array(a["pose"]) - np.array(b["pose"])).max() < 1e-12
            assert [s["config"] for s in a["solutions"]] == [s["config"] for s in b["solutions"]]


def test_pose_file_in_mm_and_degrees(invoke, puma_mm_path, tmp_path):
    robot = load_robot(puma_mm_path)
    q0 = robot.from_file_units(np.array(Q_GENERIC_DEG))
    T = fk(robot, q0)
    xyz, rpy = T[:3, 3] * 1000, np.degrees(matrix_to_rpy(T[:3, :3]))
    (tmp_path / "p.csv").write_text(
        "x,y,z,roll,pitch,yaw\n" + ",".join(repr(float(v)) for v in [*xyz, *rpy]) + "\n"
    )
    (entry,) = solve_json(invoke, str(puma_mm_path), "--poses", str(tmp_path / "p.csv"))
    assert np.abs(np.array(entry["pose"]) - T).max() < 1e-12
    assert contains_mod_2pi(check_entry(robot, entry), q0, robot.revolute)


# ---------------------------------------------------------------- special poses


def test_unreachable_pose_is_a_success_with_no_solution(invoke):
    result = invoke("solve", "puma560", *FAR_POSE, catch_exceptions=False)
    assert result.exit_code == 0
    assert "unreachable: out of reach; no solution" in result.stdout
    (entry,) = solve_json(invoke, "puma560", *FAR_POSE)
    assert entry["reachable"] is False and entry["solutions"] == []


def test_orientation_the_wrist_cannot_reach_is_unreachable_with_that_reason(invoke, robot_file):
    # Wrist twists of 30 deg: axis 6 stays within 60 deg of axis 4.
    path = robot_file(
        """\
        name: narrow wrist
        units: {length: m, angle: deg}
        joints:
          - {a: 0, alpha: 90}
          - {a: 0.4318}
          - {a: 0.0203, alpha: -90, d: 0.15005}
          - {alpha: 30, d: 0.4318}
          - {alpha: -30}
          - {}
        """
    )
    args = [str(path), "--xyz", "0.5", "0.2", "0.1", "--rpy", "90", "0", "0"]
    (entry,) = solve_json(invoke, *args)
    assert entry["reachable"] is False and entry["solutions"] == []
    assert entry["reason"] == "orientation not reachable by this arm"
    out = invoke("solve", *args, catch_exceptions=False).stdout
    assert "unreachable: orientation not reachable by this arm; no solution" in out


def test_wrist_singular_pose_is_flagged(invoke):
    result = invoke("solve", "puma560", *ZERO_POSE, catch_exceptions=False)
    assert result.exit_code == 0
    assert (
        "wrist singular (axes 4 and 6 aligned): a row with the wrist singular stands for a family"
        in result.stdout
    )
    (entry,) = solve_json(invoke, "puma560", *ZERO_POSE)
    assert entry["singular"] == ["wrist"]
    robot = load_robot("puma560")
    assert contains_mod_2pi(check_entry(robot, entry), np.zeros(6), robot.revolute)


#: ABB IRB 2400 with its wrist centre on axis 1 (to 1e-16 m; q2 found by bisection).
Q_IRB2400_SHOULDER = [0.0, -0.8208128725281594, 0.0, 0.0, 1.0, 0.0]


def test_shoulder_singular_pose_is_flagged(invoke):
    robot = load_robot("abb_irb2400")
    T = fk(robot, np.array(Q_IRB2400_SHOULDER))
    args = ["abb_irb2400", *pose_args(robot, T, "matrix")]
    (entry,) = solve_json(invoke, *args)
    assert "shoulder" in entry["singular"]
    assert len(check_entry(robot, entry)) >= 4  # one per family: elbow x wrist
    result = invoke("solve", *args, catch_exceptions=False)
    assert (
        "shoulder singular (wrist centre on axis 1): each row stands for a family" in result.stdout
    )


def test_prismatic_joint_values_in_the_length_unit(invoke):
    robot = load_robot("stanford")
    q0 = np.array([0.3, -0.5, 0.8, 0.7, 0.9, -0.2])  # q3 is a slide, metres
    T = fk(robot, q0)
    args = ["stanford", *pose_args(robot, T, "rpy")]
    (entry,) = solve_json(invoke, *args)
    assert contains_mod_2pi(check_entry(robot, entry), q0, robot.revolute)
    out = invoke("solve", *args, catch_exceptions=False).stdout
    assert "joint values in deg (q3 in m)" in out
    assert re.search(r"\s0\.800000\s", out)  # the slide in metres, 6 decimals


def test_limits_status_is_coloured_on_a_terminal():
    puma = load_robot("puma560")
    sol = solve(puma, fk(puma, puma.from_file_units(np.array(Q_GENERIC_DEG))))
    rows = np.flatnonzero(sol.valid[0])
    console = Console(force_terminal=True, color_system="standard", width=200)
    with console.capture() as capture:
        console.print(solution_table(puma, sol, 0, rows), end="")
    text = capture.get()
    assert text.count("\x1b[32mok     \x1b[0m") == int(sol.within_limits[0].sum())
    outside = int((~sol.within_limits[0] & sol.valid[0]).sum())
    assert text.count("\x1b[31mout: q") == outside > 0


def test_within_limits_shows_only_in_limit_solutions(invoke):
    robot = load_robot("puma560")
    T = fk(robot, robot.from_file_units(np.array(Q_GENERIC_DEG)))
    args = ["puma560", *pose_args(robot, T, "matrix")]
    (full,) = solve_json(invoke, *args)
    (inside,) = solve_json(invoke, *args, "--within-limits")
    expected = [s for s in full["solutions"] if s["within_limits"]]
    assert 0 < len(expected) < len(full["solutions"])  # the test pose has both kinds
    assert inside["solutions"] == expected


def test_within_limits_says_so_when_every_solution_is_outside(invoke):
    args = ["puma560", "--xyz", "-0.0915", "-0.5405", "0.6797", "--rpy", "118", "59.09", "152.11"]
    (full,) = solve_json(invoke, *args)
    assert len(full["solutions"]) == 8 and not any(s["within_limits"] for s in full["solutions"])
    (entry,) = solve_json(invoke, *args, "--within-limits")
    assert entry["reachable"] is True and entry["solutions"] == []
    out = invoke("solve", *args, "--within-limits", catch_exceptions=False).stdout
    assert "no solution inside the joint limits (8 outside; run without --within-limits" in out


def test_all_turns_adds_the_in_limit_2pi_shifts_of_joints_4_and_6(invoke):
    robot = load_robot("puma560")
    T = fk(robot, robot.from_file_units(np.array(Q_GENERIC_DEG)))
    args = ["puma560", *pose_args(robot, T, "matrix"), "--within-limits"]
    (base,) = solve_json(invoke, *args)
    (turns,) = solve_json(invoke, *args, "--all-turns")
    check_entry(robot, turns)
    # Independent count: joints 4 and 6 (limits +-266 deg) have every shift by 2 pi k
    # inside the limits; joints 1-3 and 5 (ranges under 360 deg) have none.
    lo, hi = robot.lower, robot.upper
    expected = set()
    for s in base["solutions"]:
        q = np.array(s["q"])
        shifts = [
            [q[j] + 2 * np.pi * k for k in range(-2, 3) if lo[j] <= q[j] + 2 * np.pi * k <= hi[j]]
            if j in (3, 5)
            else [q[j]]
            for j in range(6)
        ]
        for q4 in shifts[3]:
            for q6 in shifts[5]:
                expected.add((s["config"], *np.round([*q[:3], q4, q[4], q6], 9)))
    got = {(s["config"], *np.round(s["q"], 9)) for s in turns["solutions"]}
    assert got == expected
    assert len(got) > len(base["solutions"])


# ---------------------------------------------------------------- output channels


def test_json_dash_gives_pure_json_on_stdout_and_tables_on_stderr(invoke):
    result = invoke("solve", "puma560", *ZERO_POSE, "--json", "-", catch_exceptions=False)
    assert result.exit_code == 0
    json.loads(result.stdout)  # nothing but JSON
    assert result.stdout.lstrip().startswith("[")
    assert "configuration" in result.stderr and "wrist singular" in result.stderr


def test_json_path_writes_file_and_keeps_tables_on_stdout(invoke, tmp_path):
    out = tmp_path / "solve.json"
    result = invoke("solve", "puma560", *FAR_POSE, "--json", str(out), catch_exceptions=False)
    assert result.exit_code == 0
    assert "unreachable" in result.stdout
    (entry,) = json.loads(out.read_text(), parse_constant=_refuse_constant)
    assert entry["reachable"] is False


# ---------------------------------------------------------------- refusals


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["puma560"], "Error: no pose given: use --matrix M11 ... M44"),
        (["puma560", "--xyz", "1", "2", "3"], "Error: a pose by position needs both --xyz"),
        (
            ["puma560", *ZERO_POSE, "--rpy", "0", "0", "0"],
            "Error: give one orientation: --quat or --rpy, not both",
        ),
        (
            ["puma560", "--matrix", *"1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1".split(), *FAR_POSE[:4]],
            "Error: --matrix is a whole pose: give it alone, not with --xyz",
        ),
        (
            ["puma560", *FAR_POSE, "--poses", "x.yaml"],
            "Error: give one pose form: --poses FILE or --xyz, not both",
        ),
        (
            ["puma560", "--xyz", "0", "0", "0", "--quat", "1", "0", "0", "0.1"],
            "Error: --quat: expected a unit quaternion (w, x, y, z), norm within 0.001 of 1,"
            " found norm 1.00499",
        ),
        (
            ["puma560", "--matrix", *"1 0 0 0 0 1 0 0 0 0 1.0001 0 0 0 0 1".split()],
            "Error: --matrix: expected a rotation part orthonormal to 1e-06 with determinant +1, "
            "found R R^T off identity by 0.0002",
        ),
        (
            ["puma560", "--xyz", "nan", "0", "0", "--rpy", "0", "0", "0"],
            "Error: --xyz: expected finite numbers",
        ),
        (
            ["puma560", "--poses", "no/such/file.yaml"],
            "Error: no/such/file.yaml: cannot read: No such file",
        ),
        (["nosuchrobot", *ZERO_POSE], "Error: nosuchrobot: no such robot file"),
        (
            ["puma560", "--xyz", "1", "a", "2", "--rpy", "0", "0", "0"],
            "Error: Invalid value for '--xyz'",
        ),
        (["puma560", "--xyz", "1", "2"], "Error: Option '--xyz' requires 3 arguments."),
    ],
)
def test_bad_usage_exits_2_with_one_error_line(invoke, args, message):
    result = invoke("solve", *args)
    assert result.exit_code == 2
    assert message in result.stderr
    assert "Traceback" not in result.stderr and result.stdout == ""
    error_lines = [ln for ln in result.stderr.splitlines() if ln.startswith("Error:")]
    assert len(error_lines) == 1


def test_unsupported_robot_is_refused_saying_why(invoke, robot_file):
    path = robot_file(FIVE_JOINTS)
    result = invoke("solve", str(path), "--matrix", *"1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1".split())
    assert result.exit_code == 2
    (line,) = [ln for ln in result.stderr.splitlines() if ln.startswith("Error:")]
    assert "5 joints, not 6" in line and "supported" in line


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


def test_bad_pose_file_names_file_and_entry(invoke, tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("- {xyz: [0, 0, 0], rpy: [0, 0, 0]}\n- {xyz: [0, 0, 0], quat: [0, 0, 0]}\n")
    result = invoke("solve", "puma560", "--poses", str(path))
    assert result.exit_code == 2
    assert (
        f"Error: {path}: poses[1].quat: expected a list of 4 numbers, found a list of 3"
        in result.stderr
    )


# ---------------------------------------------------------------- golden table


def test_table_golden_text(invoke):
    """The table of the first sample pose, off a terminal (natural width, no colour).

    FK errors (rounding noise, machine-dependent in the last digit) are masked.
    """
    result = invoke(
        "solve",
        "puma560",
        "--xyz",
        "0.5",
        "0.2",
        "0.1",
        "--rpy",
        "180",
        "0",
        "0",
        env={"COLUMNS": "100", "NO_COLOR": "1", "TERM": "dumb"},
        catch_exceptions=False,
    )
    assert result.exit_code == 0
    text = re.sub(r"\d\.\de[-+]\d\d", "x.xe-xx", result.stdout)
    assert text == GOLDEN_TABLE


GOLDEN_TABLE = """\
PUMA 560, pose: xyz (0.500000, 0.200000, 0.100000) m, rpy (180.0000, 0.0000, 0.0000) deg
  method: spherical wrist
  8 solutions, joint values in deg; FK error of each solution in m and rad
configuration            q1       q2        q3       q4        q5        q6 limits          err m err rad
back up noflip    -174.3774 116.5785   17.5659   0.0000   45.8556    5.6226 out: q1       x.xe-xx x.xe-xx
back up flip      -174.3774 116.5785   17.5659 180.0000  -45.8556 -174.3774 out: q1 q4    x.xe-xx x.xe-xx
back down noflip  -174.3774 221.5350 -192.1827   0.0000  150.6477    5.6226 out: q1 q5    x.xe-xx x.xe-xx
back down flip    -174.3774 221.5350 -192.1827 180.0000 -150.6477 -174.3774 out: q1 q4 q5 x.xe-xx x.xe-xx
front down noflip   37.9802 -41.5350   17.5659 180.0000  156.0309   37.9802 out: q4 q5    x.xe-xx x.xe-xx
front down flip     37.9802 -41.5350   17.5659   0.0000 -156.0309 -142.0198 out: q5       x.xe-xx x.xe-xx
front up noflip     37.9802  63.4215 -192.1827 180.0000   51.2389   37.9802 out: q4       x.xe-xx x.xe-xx
front up flip       37.9802  63.4215 -192.1827   0.0000  -51.2389 -142.0198 ok            x.xe-xx x.xe-xx
"""  # noqa: E501 (the table is wider than the code)


# ---------------------------------------------------------------- batches (issue 20)


def plain_objects(T: np.ndarray, sol, shown: np.ndarray) -> list[dict]:
    """The JSON of solve (docs/json.md) built the plain way, to compare the fast writer with."""
    return [
        {
            "pose": T[i].tolist(),
            "reachable": bool(sol.reachable[i]),
            "reason": str(sol.reason[i]),
            "singular": [str(s) for s in sol.singular_names(i)],
            "method": sol.method,
            "solutions": [
                {
                    "q": sol.q[i, k].tolist(),
                    "config": str(sol.config[i, k]),
                    "within_limits": bool(sol.within_limits[i, k]),
                    "translation_error": float(sol.translation_error[i, k]),
                    "rotation_error": float(sol.rotation_error[i, k]),
                }
                for k in np.flatnonzero(shown[i])
            ],
        }
        for i in range(len(T))
    ]


def batch_file(robot, tmp_path, q: np.ndarray, far: int = 1) -> tuple[Path, np.ndarray]:
    """A YAML pose file of FK(q) plus ``far`` unreachable poses; returns (path, T as read)."""
    from ikcheck.model.poses import poses_from_file, poses_to_yaml

    T = fk(robot, q)
    T_far = np.repeat(np.eye(4)[None], far, axis=0)
    T_far[:, 0, 3] = 10.0
    path = tmp_path / "batch.yaml"
    path.write_text(poses_to_yaml(robot, np.concatenate([T, T_far])), encoding="utf-8")
    return path, poses_from_file(robot, path)


@pytest.mark.parametrize(
    ("robot_name", "options"),
    [
        ("puma560", []),
        ("puma560", ["--within-limits"]),
        ("puma560", ["--all-turns"]),
        ("ur5", []),
        ("stanford", []),
    ],
)
def test_batch_json_holds_every_value_of_the_solutions(
    invoke, tmp_path, monkeypatch, robot_name, options
):
    """The fast JSON writer, its pieces joined across poses, gives exactly (every float to
    the last bit) the objects built from the arrays: generic, singular, unreachable poses."""
    from ikcheck.cli import solve as solve_module

    monkeypatch.setattr(solve_module, "JSON_CHUNK_POSES", 3)  # pieces end mid-batch
    robot = load_robot(robot_name)
    rng = np.random.default_rng(7)
    q = rng.uniform(robot.lower, robot.upper, size=(6, robot.n))
    q[1, 4] = 0.0  # wrist singular (PUMA, Stanford: q5 = 0)
    path, T = batch_file(robot, tmp_path, q)
    entries = solve_json(invoke, robot_name, "--poses", str(path), *options)
    sol = solve(robot, T, all_turns="--all-turns" in options)
    shown = sol.valid & (sol.within_limits if "--within-limits" in options else True)
    assert entries == plain_objects(T, sol, shown)
    # Stanford's slide reaches any distance when the limits are ignored.
    assert entries[-1]["reachable"] is (robot_name == "stanford")


def test_batch_json_layout_one_line_per_pose_and_per_solution(invoke, tmp_path):
    """docs/json.md: ``[``, then one line per pose and one per solution, then ``]``."""
    robot = load_robot("puma560")
    path, _ = batch_file(robot, tmp_path, np.radians([Q_GENERIC_DEG]), far=1)
    result = invoke("solve", "puma560", "--poses", str(path), "--json", "-")
    lines = result.stdout.splitlines()
    assert lines[0] == "[" and lines[-1] == "]"
    assert lines[1].startswith('{"pose": [[') and lines[1].endswith('"solutions": [')
    assert all(ln.startswith(' {"q": [') for ln in lines[2:10])
    assert lines[10] == "]},"
    assert lines[11].startswith('{"pose": [[') and lines[11].endswith('"solutions": []}')
    assert len(lines) == 13


def test_json_writer_refuses_a_nan():
    from ikcheck.cli.solve import solutions_json_chunks

    robot = load_robot("puma560")
    T = fk(robot, np.radians([Q_GENERIC_DEG]))
    sol = solve(robot, T)
    sol.translation_error[0, 0] = np.nan
    with pytest.raises(ValueError, match="non-finite translation_error"):
        "".join(solutions_json_chunks(T, sol, sol.valid))


def test_long_batch_gets_a_summary_and_table_prints_every_table(invoke, tmp_path, monkeypatch):
    from ikcheck.cli import solve as solve_module

    monkeypatch.setattr(solve_module, "MAX_TABLE_POSES", 3)
    robot = load_robot("puma560")
    q = np.radians([Q_GENERIC_DEG, [10, -20, 30, 40, 0, 60], [5, 5, 5, 5, 5, 5]])
    path, _ = batch_file(robot, tmp_path, q, far=1)
    out = invoke("solve", "puma560", "--poses", str(path), catch_exceptions=False).stdout
    sol = solve(robot, fk(robot, q))
    inside = sol.valid & sol.within_limits
    none_inside = int((~inside.any(axis=1)).sum())
    assert out.splitlines() == [
        "PUMA 560, 4 poses",
        "  method: spherical wrist",
        "  reachable: 3, unreachable: 1 (out of reach 1)",
        f"  solutions: {int(sol.valid.sum())}, inside the joint limits: {int(inside.sum())};"
        f" poses with none inside the limits: {none_inside}",
        "  singular poses: wrist 1, shoulder 0, boundary 0",
        "  no table per pose past 3 poses: --table prints them; --json PATH writes every solution",
    ]
    tables = invoke("solve", "puma560", "--poses", str(path), "--table").stdout
    assert tables.count("PUMA 560, pose ") == 4 and "pose 4 of 4" in tables
