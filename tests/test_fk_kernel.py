"""The compiled FK (``model.fk_kernel``, ``_fk.c``) gives the numpy program's bytes.

Every FK entry point (``fk`` of many, a few and one vector, ``fk_frames``, ``chain_end``,
``chain_walk`` without the last link) on every bundled robot, a URDF arm and prismatic
arms, at random, special (0, -0.0, multiples of pi / 2, tiny, large) and non-finite joint
values: byte for byte the numpy program (``ENABLED`` False), with libm's cosines and sines
computed in C and with numpy's handed to C. Its switch, its checks of malformed programs,
and that it is built where ``IKCHECK_REQUIRE_KERNEL=1``.
"""

from __future__ import annotations

import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from ikcheck.model import fk_kernel
from ikcheck.model.chain_program import chain_program
from ikcheck.model.kinematics import chain_end, chain_walk, fk, fk_frames
from ikcheck.model.robot import bundled_robots, load_robot

REQUIRED = os.environ.get("IKCHECK_REQUIRE_KERNEL") == "1"
needs_fk = pytest.mark.skipif(
    not fk_kernel.BUILT and not REQUIRED,
    reason="the compiled FK (ikcheck/model/_fk.c) is not built: no C compiler or Python "
    "headers at install time (pip install -e . builds it in place)",
)
URDF = str(Path(__file__).parent / "urdf" / "kuka_kr6r900sixx.urdf")
ROBOTS = [*bundled_robots(), URDF]


def test_the_fk_kernel_is_built_where_required():
    if not REQUIRED:
        pytest.skip("IKCHECK_REQUIRE_KERNEL is not 1")
    assert fk_kernel.BUILT, "IKCHECK_REQUIRE_KERNEL=1 but ikcheck.model._fk does not import"


def _joint_values(n: int, seed: int) -> np.ndarray:
    """(6,000, n): random in [-7, 7], scaled rows (1e-9, 30), special values, NaN and inf."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-7.0, 7.0, (6000, n)) * rng.choice([1e-9, 1.0, 1.0, 30.0], (6000, 1))
    special = np.array([0.0, -0.0, np.pi / 2, -np.pi, np.pi, 5e-324, 1e-300, 1e5, 1e22])
    q[:1000] = rng.choice(special, (1000, n))
    q[1000:1100, rng.integers(n)] = np.nan
    q[1100:1150, n - 1] = np.inf
    q[1150:1200, 0] = -np.inf
    return q


def _every_entry_point(robot, q) -> list[bytes]:
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # numpy's cos(inf)
        parts = [
            fk(robot, q),
            fk(robot, q[995:1012]),  # a few: the numpy floats path, C's one tile
            fk(robot, q[1000]),
            fk(robot, q[3]),
            fk_frames(robot, q[:4500]),
            chain_end(robot, q[:300], min(3, robot.n)),
            *chain_walk(robot, q[900:1300], min(4, robot.n), last_link=False),
            fk(robot, q[:0]),
        ]
    return [np.ascontiguousarray(p).tobytes() for p in parts]


@needs_fk
@pytest.mark.parametrize("name", ROBOTS, ids=lambda n: Path(n).stem)
def test_the_compiled_fk_is_the_numpy_program_to_the_bit(name, monkeypatch):
    robot = load_robot(name)
    q = _joint_values(robot.n, seed=len(name))
    monkeypatch.setattr(fk_kernel, "ENABLED", False)
    reference = _every_entry_point(robot, q)
    monkeypatch.setattr(fk_kernel, "ENABLED", True)
    for libm in (True, False) if fk_kernel.libm_trig() else (False,):
        monkeypatch.setattr(fk_kernel, "LIBM_TRIG", libm)
        got = _every_entry_point(robot, q)
        assert [g == r for g, r in zip(got, reference)] == [True] * len(reference), libm


@needs_fk
@pytest.mark.parametrize("joints", ["RRPRRR", "PRRRRR", "RRRRRP", "PPP"])
def test_prismatic_joints_give_the_numpy_program_to_the_bit(joints, monkeypatch):
    from ikcheck.model.robot import robot_from_dict

    rng = np.random.default_rng(len(joints))
    spec = {
        "name": "sliding",
        "convention": "dh",
        "joints": [
            {
                "type": "prismatic" if kind == "P" else "revolute",
                "a": float(rng.uniform(0, 0.5)),
                "d": float(rng.uniform(0, 0.5)),
                "alpha": float(rng.choice([0.0, np.pi / 2, -np.pi / 2, 0.3])),
                "theta": float(rng.choice([0.0, 0.4])),
            }
            for kind in joints
        ],
    }
    robot = robot_from_dict(spec)
    q = _joint_values(robot.n, seed=7)
    monkeypatch.setattr(fk_kernel, "ENABLED", False)
    reference = _every_entry_point(robot, q)
    monkeypatch.setattr(fk_kernel, "ENABLED", True)
    assert _every_entry_point(robot, q) == reference
    assert fk_kernel.code(chain_program(robot))[3].tolist() == [k == "R" for k in joints]


@needs_fk
def test_the_registers_are_reused_and_the_libm_check_is_of_numpy():
    program = chain_program(load_robot("puma560"), every_frame=True)
    ops, _, outs, _, size = fk_kernel.code(program)
    assert size < 3 * program.count + len(ops) // 2  # dead values' registers reused
    x = fk_kernel._probes()
    c, s = np.empty_like(x), np.empty_like(x)
    fk_kernel._fk.trig(x, c, s)
    with np.errstate(invalid="ignore"):
        same = c.tobytes() == np.cos(x).tobytes() and s.tobytes() == np.sin(x).tobytes()
    assert fk_kernel.libm_trig() == same


@needs_fk
def test_malformed_programs_and_buffers_are_refused():
    program = chain_program(load_robot("puma560"))
    ops, consts, outs, revolute, size = fk_kernel.code(program)
    q, out = np.zeros((5, 6)), np.empty((5, 1, 4, 4))
    frames = fk_kernel._fk.frames
    assert frames(ops, consts, outs, revolute, q, out, None, None, size) is True
    bad_dest, bad_read, bad_out = ops.copy(), ops.copy(), outs.copy()
    bad_dest[0, 0] = size
    bad_read[3, 1] = -1
    bad_out[0, 0] = size + len(consts)
    for args in (
        (bad_dest, consts, outs, revolute, q, out, None, None, size),
        (bad_read, consts, outs, revolute, q, out, None, None, size),
        (ops, consts, bad_out, revolute, q, out, None, None, size),
        (ops, consts, outs, revolute, q[:, :5].copy(), out, None, None, size),
        (ops, consts, outs, revolute, q, out[:4], None, None, size),
        (ops, consts, outs, revolute, q, out, np.zeros((6, 4)), np.zeros((6, 4)), size),
        (ops, consts, outs, revolute, q, out, None, None, 3),
    ):
        with pytest.raises(ValueError):
            frames(*args)
    with pytest.raises(ValueError):
        frames(ops.astype(np.int64), consts, outs, revolute, q, out, None, None, size)
    with pytest.raises(TypeError):
        frames(ops, consts, outs, revolute, q, out, None, None, size, 1)


def test_ikcheck_kernel_0_switches_it_off():
    code = "from ikcheck.model import fk_kernel; print(fk_kernel.ENABLED)"
    env = {**os.environ, "IKCHECK_KERNEL": "0"}
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert done.stdout.strip() == "False", done.stderr
