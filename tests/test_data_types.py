"""The data types of the API: Robot identity and caches, solve's per-pose view and enums,
the one definition of the verify/grade options, and the angle helpers (model/angles.py)."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

import ikcheck
from ikcheck.cli.common import SHARED_OPTIONS
from ikcheck.cli.grade import grade_command
from ikcheck.cli.verify import verify_command
from ikcheck.errors import IkcheckError
from ikcheck.grading.run import GradeOptions
from ikcheck.model.angles import highest_turn, lowest_turn, turn_range, wrap_angle
from ikcheck.model.robot import bundled_robots, load_robot
from ikcheck.solver.reference import _model
from ikcheck.solver.solutions import PoseSolutions, Singular, Unreachable
from ikcheck.verification.options import DEFAULTS, OPTIONS

# ---------------------------------------------------------------- Robot


def test_robot_equal_and_hash_by_defining_data_not_source(tmp_path):
    copy = tmp_path / "same.yaml"
    shutil.copy(bundled_robots()["puma560"], copy)
    a, b = load_robot("puma560"), load_robot(copy)
    assert a is not b and a.source != b.source
    assert a == b and hash(a) == hash(b) and len({a, b}) == 1
    assert a != load_robot("kuka_kr6") and a != "puma560"


def test_robot_is_immutable_and_derived_arrays_are_read_only():
    robot = load_robot("puma560")
    with pytest.raises(AttributeError):
        robot.name = "other"  # frozen dataclass
    for array in (robot.base, robot.tool, robot.lower, robot.upper, *robot.chain):
        with pytest.raises(ValueError):
            array.flat[0] = 1.0
    assert robot.chain is robot.chain  # computed once


def test_robot_size_is_the_largest_chain_translation_at_least_one_metre(puma_mm_path):
    assert load_robot("puma560").size == 1.0
    big = load_robot(puma_mm_path)  # base 0.3 m, links < 0.5 m
    assert big.size == 1.0
    B, L, _ = big.chain
    assert big.size >= np.abs(B[:3, 3]).max() and big.size >= np.abs(L[:, :3, 3]).max()


def test_bundled_robot_is_parsed_once_and_a_changed_file_again(tmp_path):
    assert load_robot("puma560") is load_robot("puma560")
    path = tmp_path / "r.yaml"
    path.write_text("name: one\njoints:\n  - {a: 1}\n")
    first = load_robot(path)
    assert load_robot(path) is first
    path.write_text("name: two\njoints:\n  - {a: 1}\n  - {a: 2}\n")
    assert load_robot(path).name == "two"


def test_equal_robots_share_the_solver_model():
    a = load_robot("puma560")
    b = ikcheck.Robot(
        a.name, a.convention, a.joints, a.base, a.tool, a.length_unit, a.angle_unit, "elsewhere"
    )
    assert _model(a) is _model(b)


# ---------------------------------------------------------------- Solutions


def test_solutions_per_pose_view_len_and_repr():
    robot = load_robot("puma560")
    T = ikcheck.fk(robot, np.array([[0.1, -0.5, 0.3, 0.2, 0.7, -0.4], [0.0] * 6]))
    far = T[0].copy()
    far[0, 3] = 10.0
    sol = ikcheck.solve(robot, np.concatenate([T, far[None]]))
    assert len(sol) == 3
    first = sol[0]
    assert isinstance(first, PoseSolutions) and len(first) == sol.valid[0].sum() == 8
    assert np.array_equal(first.q, sol.solutions(0))
    assert list(first.config) == list(sol.config[0][sol.valid[0]])
    assert first.reason is Unreachable.REACHABLE and first.singular == ()
    assert sol[1].singular == (Singular.WRIST,)
    last = sol[-1]
    assert not last.reachable and last.reason is Unreachable.OUT_OF_REACH and len(last) == 0
    assert repr(sol) == (
        "<Solutions: 3 poses, 6 joints (spherical wrist), solutions per pose 8/7/0>"
    )
    assert repr(last) == "<PoseSolutions: unreachable, out of reach>"
    assert repr(first).startswith("<PoseSolutions: 8 (") and "front up noflip" in repr(first)
    assert [len(p) for p in sol] == [8, 7, 0]
    with pytest.raises(IndexError):
        sol[3]


def test_enums_are_their_text_in_json_format_and_dicts():
    assert json.dumps([Unreachable.ORIENTATION, Singular.SHOULDER]) == (
        '["orientation not reachable by this arm", "shoulder"]'
    )
    assert f"{Unreachable.OUT_OF_REACH}" == str(Unreachable.OUT_OF_REACH) == "out of reach"
    assert {"wrist": 1}[Singular.WRIST] == 1 and Unreachable.REACHABLE == ""


# ---------------------------------------------------------------- options


def test_library_grade_and_cli_share_defaults_and_ranges(invoke):
    from ikcheck.verification.options import VerifyOptions

    assert VerifyOptions().memory_mb == DEFAULTS["memory_mb"]
    assert GradeOptions().memory_mb == DEFAULTS["memory_mb"]
    for command in (verify_command, grade_command):
        cli_defaults = {p.name: p.default for p in command.params}
        assert all(cli_defaults[name] == DEFAULTS[name] for name in SHARED_OPTIONS)
    low = OPTIONS["memory_mb"].minimum - 1
    with pytest.raises(IkcheckError, match="memory_mb must be a whole number >= 16"):
        ikcheck.verify("puma560", "nowhere.py:ik", memory_mb=low)
    with pytest.raises(IkcheckError, match="memory_mb"):
        GradeOptions(memory_mb=low)
    result = invoke("verify", "puma560", "--ik", "x.py", "--memory-mb", str(low))
    assert result.exit_code == 2 and "x>=16" in result.stderr


def test_cli_refuses_what_the_library_refuses(invoke):
    result = invoke("verify", "puma560", "--ik", "x.py", "--timeout", "inf")
    assert result.exit_code == 2
    assert "timeout must be a positive number, got inf" in result.stderr


# ---------------------------------------------------------------- angles


def test_wrap_angle_convention_and_turns_into_limits():
    x = np.array([np.pi, -np.pi, 3 * np.pi, 0.25, -7.0])
    w = wrap_angle(x)
    assert (w > -np.pi).all() and (w <= np.pi).all()
    assert w[0] == np.pi and w[1] == np.pi and w[3] == 0.25  # (-pi, pi], exact inside
    lo, hi = -1.0, 10.0
    up = lowest_turn(x, lo)
    down = highest_turn(x, hi)
    assert (up >= lo).all() and (up - 2 * np.pi < lo).all()
    assert (down <= hi).all() and (down + 2 * np.pi > hi).all()
    kmin, kmax = turn_range(x, lo, hi)
    assert np.allclose(x + 2 * np.pi * kmin, up) and np.allclose(x + 2 * np.pi * kmax, down)
