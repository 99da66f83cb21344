"""The small-batch path of ``solve`` (``solver.small``) gives the batch path's results bit
for bit: the compiled closed forms on their own (every output of every slot), and
whole ``Solutions`` (every field) on random, singular, boundary, unreachable and
slightly non-rigid poses, alone or a few at a time. ``benchmarks/bench_single.py
--check`` runs the same comparison on 100,000 poses per robot.
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from helpers import PUMA_MM_DEG, quadrant_samples

from ikcheck.errors import IkcheckError
from ikcheck.model.kinematics import fk
from ikcheck.model.robot import load_robot, robot_from_dict
from ikcheck.solver import kernel, small
from ikcheck.solver.fast import solve_fast
from ikcheck.solver.parallel_fast import solve_parallel_fast
from ikcheck.solver.reference import _model, _parallel_fast_model, solve

FAST = ["puma560", "puma560_mdh", "kuka_kr6", "abb_irb120", "abb_irb2400", "stanford"]
PARALLEL = ["ur5", "ur3e", "ur10e"]
PUMA_TOOL = PUMA_MM_DEG + "tool: {xyz: [0, 30, 120], rpy: [10, 0, -20]}\n"
#: Poses per robot compared output by output (~20 µs each).
FORMULA_POSES = {"puma560": 100_000, "ur5": 100_000}
OTHER_FORMULA_POSES = 5_000


@pytest.fixture(autouse=True)
def _pure_python(monkeypatch):
    """These tests are of the pure-Python path (the reference); tests/test_kernel.py
    compares the compiled kernel with the batch path."""
    monkeypatch.setattr(kernel, "ENABLED", False)


def _robot(name):
    if name == "puma_mm_base_tool":
        return robot_from_dict(yaml.safe_load(PUMA_TOOL))
    return load_robot(name)


def hard_poses(robot, n: int, seed: int = 0, parallel: bool = False) -> np.ndarray:
    """``n`` random poses (all sign quadrants), then singular ones: q5 at the wrist
    singularity and near it, q3 at 0 and pi (stretched or folded elbow for most arms),
    the wrist centre on axis 1, and unreachable poses (moved 30 m away)."""
    per = max(1, n // 64)
    q = quadrant_samples(robot, per, seed=seed)[:n]
    special = []
    k = max(8, n // 40)
    for j, v in ((4, 0.0), (4, 1e-7), (4, -1e-9), (4, 1e-13), (2, 0.0), (2, np.pi)):
        s = q[:k].copy()
        s[:, j] = v
        special.append(s)
    T = fk(robot, np.concatenate([q, *special]))
    far = T[:k].copy()
    far[:, :3, 3] += 30.0
    return np.concatenate([T, far, _on_axis_1(robot, T[:k], parallel)])


def _on_axis_1(robot, T: np.ndarray, parallel: bool) -> np.ndarray:
    """Poses ``T`` moved so that their wrist centre (spherical wrist) or TCP (UR) lies on
    axis 1 (through the base origin along the base z axis)."""
    B = robot.chain[0]
    out = T.copy()
    if parallel:
        W = T[:, :3, 3]
    else:
        W = T[:, :3, :3] @ _model(robot).w_tcp + T[:, :3, 3]
    local = (W - B[:3, 3]) @ B[:3, :3]
    local[:, :2] = 0.0
    out[:, :3, 3] += local @ B[:3, :3].T + B[:3, 3] - W
    return out


def _batch_outputs(robot, name, T):
    if name in PARALLEL:
        return solve_parallel_fast(_parallel_fast_model(robot), T)
    return solve_fast(_model(robot).fast, T)


@pytest.mark.parametrize("name", FAST + PARALLEL + ["puma_mm_base_tool"])
def test_compiled_formulas_are_the_batch_arithmetic(name):
    robot = _robot(name)
    T = hard_poses(robot, FORMULA_POSES.get(name, OTHER_FORMULA_POSES), 3, name in PARALLEL)
    f, spans = small._compiled(robot, name in PARALLEL)
    ref = _batch_outputs(robot, name, T)
    got = {key: [] for key in spans}
    for p in T[:, :3].reshape(len(T), 12).tolist():
        out = f(*p)
        for key, s in spans.items():
            got[key].append(out[s])
    for key, values in got.items():
        expected = ref[key]
        a = np.array(values, dtype=expected.dtype).reshape(expected.shape)
        assert a.tobytes() == expected.tobytes(), key


def _same_solutions(a, b) -> None:
    for field in a.__dataclass_fields__:
        x, y = getattr(a, field), getattr(b, field)
        if field == "method":
            assert x == y
        elif x.dtype == object:
            assert x.shape == y.shape and (x == y).all(), field
        else:
            assert x.dtype == y.dtype and x.shape == y.shape, field
            assert np.ascontiguousarray(x).tobytes() == np.ascontiguousarray(y).tobytes(), field


def _rows(sol, n: int):
    """The first ``n`` poses of ``sol`` as a Solutions."""
    fields = [f for f in sol.__dataclass_fields__ if f != "method"]
    out = type(sol)(**{f: getattr(sol, f)[:n] for f in fields})
    out.method = sol.method
    return out


def _in_groups(robot, T, size: int):
    """``solve`` on consecutive groups of ``size`` poses (the small path), concatenated."""
    parts = [solve(robot, T[i : i + size]) for i in range(0, len(T), size)]
    fields = [f for f in parts[0].__dataclass_fields__ if f != "method"]
    out = type(parts[0])(**{f: np.concatenate([getattr(p, f) for p in parts]) for f in fields})
    out.method = parts[0].method
    return out


@pytest.mark.parametrize("name", FAST + PARALLEL + ["puma_mm_base_tool"])
def test_small_batches_give_the_batch_solutions(name):
    robot = _robot(name)
    T = hard_poses(robot, 640, 5, name in PARALLEL)
    assert len(T) > small.SMALL_BATCH
    batch = solve(robot, T)
    for size in (1, 7, small.SMALL_BATCH):
        _same_solutions(_in_groups(robot, T, size), batch)
    one = solve(robot, T[3])  # a (4, 4) pose is one pose
    _same_solutions(one, solve(robot, T[3:4]))
    _same_solutions(solve(robot, T[3].tolist()), one)


@pytest.mark.parametrize("name", ["puma560", "ur5"])
def test_nearly_rigid_and_odd_inputs_as_the_batch_path(name):
    robot = load_robot(name)
    T = hard_poses(robot, 64, 7, name == "ur5")[:40]
    off = T.copy()
    off[:, 0, :3] *= 1 + 1e-9  # not orthonormal beyond PROJECT_TOL: projected
    off[:, 3, :3] = -0.0
    wide = np.concatenate([off] * 2)  # more than SMALL_BATCH: the batch path
    assert len(wide) > small.SMALL_BATCH
    _same_solutions(solve(robot, off), _rows(solve(robot, wide), len(off)))
    assert small.solve_small(robot, name == "ur5", off) is None
    bad = T[:2].copy()
    bad[1, 0, 0] = np.nan
    with pytest.raises(IkcheckError, match="NaN"):
        solve(robot, bad)
    bad[1, 0, 0] = 2.0
    with pytest.raises(IkcheckError, match="pose 1: expected a rigid transform"):
        solve(robot, bad)
    with pytest.raises(IkcheckError, match="expected shape"):
        solve(robot, np.eye(3))
    with pytest.raises(IkcheckError, match="expected a 4x4 matrix"):
        solve(robot, "pose")


def test_small_path_is_taken_and_all_turns_uses_the_batch_path(monkeypatch):
    robot = load_robot("puma560")
    T = fk(robot, np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6]))
    calls = []
    real = small.solve_small
    monkeypatch.setattr(small, "solve_small", lambda *a: calls.append(1) or real(*a))
    solve(robot, T)
    assert calls == [1]
    turns = solve(robot, T, all_turns=True)
    assert calls == [1] and turns.q.shape[1] >= 8
