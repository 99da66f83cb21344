"""The compiled kernel of the small-batch path (``solver.kernel``, ``_kernel.c``) gives the
batch path's results bit for bit: its program's outputs (every output of every slot)
and whole ``Solutions`` (every field) on 100,000 random, singular, near-singular and
unreachable poses per robot (PUMA 560, UR5; fewer for the other fast-path robots); it
declines exactly the poses the pure-Python path hands on (a singular family, a repeated
name, an arithmetic exception); ``solve`` uses it unless it is switched off.

Skipped when the extension is not built (no compiler at install time), unless
``IKCHECK_REQUIRE_KERNEL=1`` (``.ci/run`` sets it where a compiler exists).
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from test_small_batch import (
    FAST,
    FORMULA_POSES,
    OTHER_FORMULA_POSES,
    PARALLEL,
    _batch_outputs,
    _in_groups,
    _robot,
    _same_solutions,
    hard_poses,
)

from ikcheck.model.kinematics import fk
from ikcheck.model.robot import load_robot
from ikcheck.solver import kernel, small, trace
from ikcheck.solver.reference import solve

REQUIRED = os.environ.get("IKCHECK_REQUIRE_KERNEL") == "1"
needs_kernel = pytest.mark.skipif(
    not kernel.BUILT and not REQUIRED,
    reason="the compiled kernel (ikcheck/solver/_kernel.c) is not built: no C compiler or "
    "Python headers at install time (pip install -e . builds it in place)",
)
ROBOTS = FAST + PARALLEL + ["puma_mm_base_tool"]


def test_the_kernel_is_built_where_required():
    if not REQUIRED:
        pytest.skip("IKCHECK_REQUIRE_KERNEL is not 1")
    assert kernel.BUILT, "IKCHECK_REQUIRE_KERNEL=1 but ikcheck.solver._kernel does not import"


@pytest.fixture
def with_kernel(monkeypatch):
    monkeypatch.setattr(kernel, "ENABLED", True)


@needs_kernel
@pytest.mark.parametrize("name", ROBOTS)
def test_kernel_outputs_are_the_batch_arithmetic(name):
    robot = _robot(name)
    T = hard_poses(robot, FORMULA_POSES.get(name, OTHER_FORMULA_POSES), 3, name in PARALLEL)
    program = small.pose_program(robot)
    _, spans = small._compiled(robot, name in PARALLEL)
    outs = [program.run(t) for t in T]
    assert not any(o is None for o in outs)  # no arithmetic exception on these poses
    ref = _batch_outputs(robot, name, T)
    for key, s in spans.items():
        expected = ref[key]
        got = np.array([o[s] for o in outs], dtype=expected.dtype).reshape(expected.shape)
        assert got.tobytes() == expected.tobytes(), key


def _stacked(parts: list, template):
    fields = [f for f in template.__dataclass_fields__ if f != "method"]
    out = type(template)(**{f: np.concatenate([getattr(p, f) for p in parts]) for f in fields})
    out.method = parts[0].method
    return out


def _rows(sol, idx):
    fields = [f for f in sol.__dataclass_fields__ if f != "method"]
    out = type(sol)(**{f: getattr(sol, f)[idx] for f in fields})
    out.method = sol.method
    return out


@needs_kernel
@pytest.mark.parametrize("name", ROBOTS)
def test_kernel_solutions_are_the_batch_solutions(name, with_kernel):
    robot = _robot(name)
    T = hard_poses(robot, FORMULA_POSES.get(name, OTHER_FORMULA_POSES), 5, name in PARALLEL)
    program = small.pose_program(robot)
    alone = [program.solve(t) for t in T]
    taken = [i for i, s in enumerate(alone) if s is not None]
    assert len(taken) > 0.75 * len(T)  # the singular families are handed on
    # a pose's rows do not depend on the other poses of the batch: the batch of the taken
    # ones (the others' slower solver is tested by test_small_batch.py)
    batch = solve(robot, T[taken])
    _same_solutions(_stacked([alone[i] for i in taken], batch), batch)
    # solve() takes the kernel for a (4, 4) pose, the Python path for the others
    i = next(i for i, s in enumerate(alone) if s is None)
    _same_solutions(solve(robot, T[i]), solve(robot, T[i : i + 1]))
    _same_solutions(solve(robot, T[taken[0]]), _rows(batch, [0]))


@needs_kernel
@pytest.mark.parametrize("name", ["puma560", "ur5", "stanford"])
def test_small_batches_through_the_kernel_give_the_batch_solutions(name, with_kernel):
    robot = _robot(name)
    T = hard_poses(robot, 640, 5, name in PARALLEL)
    batch = solve(robot, T)
    for size in (7, small.SMALL_BATCH):  # solve_small: the kernel's program, Python's finish
        _same_solutions(_in_groups(robot, T, size), batch)


@needs_kernel
@pytest.mark.parametrize("name", ROBOTS)
def test_kernel_declines_the_poses_the_python_path_hands_on(name):
    robot = _robot(name)
    parallel = name in PARALLEL
    T = hard_poses(robot, 2000, 9, parallel)
    program = small.pose_program(robot)
    f, spans = small._compiled(robot, parallel)
    finish = small._finish_parallel if parallel else small._finish_spherical
    scale = 0.0 if parallel else small._model(robot).arm.scale
    declined = 0
    for t in T:
        try:
            out = f(*t[:3].reshape(12).tolist())
            handed = not small._clean_pose(t.tolist()) or finish(out, spans, scale) is None
        except (ArithmeticError, ValueError):
            handed = True
        assert (program.solve(t) is None) == handed
        declined += handed
    assert 0 < declined < len(T) / 4


@needs_kernel
def test_arithmetic_exceptions_decline_as_the_python_trace_raises():
    def formulas(*e):
        return {"ratio": e[0] / e[1], "root": np.sqrt(e[2]), "sum": e[3] + e[4]}

    c = trace.compile_formulas(formulas, [f"x{i}" for i in range(12)])
    program = kernel.program(c, c.layout)
    T = np.eye(4)
    T[0, :] = [3.0, 4.0, 2.0, 0.1]
    T[1, 0] = 0.2
    assert program.run(T) == c.function(*T[:3].reshape(12).tolist())
    for i, j, error in ((0, 1, ZeroDivisionError), (0, 2, ValueError)):
        bad = T.copy()
        bad[i, j] = 0.0 if error is ZeroDivisionError else -1.0
        with pytest.raises(error):
            c.function(*bad[:3].reshape(12).tolist())
        assert program.run(bad) is None
    bad[0, 2] = -0.0  # sqrt(-0.0) is -0.0 in both
    assert program.run(bad)[1] == c.function(*bad[:3].reshape(12).tolist())[1]


@needs_kernel
def test_solve_uses_the_kernel_unless_switched_off(monkeypatch):
    robot = load_robot("puma560")
    T = fk(robot, np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6]))
    calls = []
    real = small.pose_program
    monkeypatch.setattr(small, "pose_program", lambda r: calls.append(1) or real(r))
    monkeypatch.setattr(kernel, "ENABLED", True)
    fast = solve(robot, T)
    assert calls == [1]
    monkeypatch.setattr(kernel, "ENABLED", False)
    pure = solve(robot, T)
    assert calls == [1]
    _same_solutions(fast, pure)


@needs_kernel
@pytest.mark.parametrize("name", ["puma560", "ur5"])
def test_other_inputs_give_the_python_paths_result(name, with_kernel):
    robot = load_robot(name)
    T = hard_poses(robot, 64, 7, name == "ur5")[5]
    expected = solve(robot, T[None])  # (1, 4, 4): the Python path
    for other in (T.tolist(), np.asfortranarray(T), T.astype(">f8"), T[::-1].copy()[::-1]):
        _same_solutions(solve(robot, other), expected)
    off = T.copy()
    off[0, :3] *= 1 + 1e-9  # projected by the batch path's checks
    _same_solutions(solve(robot, off), solve(robot, off[None]))
    assert small.pose_program(robot).solve(off) is None


@needs_kernel
def test_bad_programs_are_refused():
    c = trace.compile_formulas(lambda *e: {"x": e[0] * e[1]}, [f"x{i}" for i in range(12)])
    ops, regs, groups, leaves, kinds = kernel.assemble(c)
    bad = np.frombuffer(ops, np.int32).copy()
    bad[2] = 10**6  # an operand register out of range
    with pytest.raises(ValueError, match="operand"):
        kernel._kernel.Program(bad.tobytes(), regs, groups, np.arctan2, leaves, kinds, None)
    program = kernel._kernel.Program(ops, regs, groups, np.arctan2, leaves, kinds, None)
    with pytest.raises(TypeError, match="no finish"):
        program.solve(np.eye(4))
