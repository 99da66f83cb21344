"""The quartic path's element-wise finishing (``solver.quartic_fast``): general spherical-wrist
arms with an orthogonal wrist get the general path's solutions.

On random, singular, near-singular, on-axis-1, unreachable and workspace-boundary poses of
several arms (bundled, random D-H tables, one with a base and a tool): every count, flag,
name (``#2`` suffixes included), in-limit flag and reason equals the general path's, every
joint value agrees within rounding, and every FK error is at rounding level; the poses it
hands to the general path (``quartic_fallback``) get that path's result bit for bit; a
pose's result does not depend on its batch. Arms it does not cover (a wrist that is not
orthogonal, a sliding joint 3) keep the general path.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import EXACT_M, EXACT_RAD, wrap
from test_quartic import _random_arm
from test_small_batch import hard_poses

from ikcheck.model.kinematics import fk, pose_error
from ikcheck.model.robot import load_robot, robot_from_dict
from ikcheck.solver import reference as ref
from ikcheck.solver.arm import solve_arm
from ikcheck.verification.sampling import build_cases


def _framed_arm():
    """A random general arm with a base and a tool (rot(B), rot(L6) and w_tcp all general)
    and joint limits narrower than a turn (q4's across +-pi, q6's inside it)."""
    spec = {
        "name": "framed general arm",
        "units": {"length": "m", "angle": "deg"},
        "base": {"xyz": [0.1, -0.2, 0.3], "rpy": [10.0, -20.0, 30.0]},
        "tool": {"xyz": [0.02, 0.03, 0.15], "rpy": [5.0, 15.0, -25.0]},
        "joints": [
            {"a": 0.31, "alpha": -52.0, "d": 0.2, "limits": [-150, 160]},
            {"a": 0.48, "alpha": 33.0, "d": -0.07, "limits": [-170, 150]},
            {"a": 0.09, "alpha": 101.0, "d": 0.04, "limits": [-180, 180]},
            {"a": 0, "alpha": 90, "d": 0.41, "limits": [-200, 150]},
            {"a": 0, "alpha": -90, "d": 0, "limits": [-120, 120]},
            {"a": 0, "alpha": 0, "d": 0.08, "limits": [-170, 170]},
        ],
    }
    return robot_from_dict(spec)


COVERED = {
    "general6r": lambda: load_robot("general6r"),
    "random0": lambda: _random_arm(0),
    "random1": lambda: _random_arm(1),
    "framed": _framed_arm,
}


@pytest.fixture(scope="module", params=sorted(COVERED))
def robot(request):
    r = COVERED[request.param]()
    assert ref._model(r).quartic is not None
    return r


def _poses(robot) -> np.ndarray:
    """Random, singular, near-singular, on-axis-1 and unreachable poses (``hard_poses``),
    the verify sampler's families (boundary, shoulder, wrist, limits), and near-singular
    wrists with q4 or q6 on a limit (there each of q4, q6 carries ~1e-16 / sin(theta) of
    rounding, so being inside the limit is decided by rounding)."""
    T = hard_poses(robot, 4000, 3)
    cases = build_cases(robot, samples=40, seed=1).T
    rng = np.random.default_rng(4)
    lo, hi = np.clip(robot.lower, -np.pi, np.pi), np.clip(robot.upper, -np.pi, np.pi)
    q = lo + (hi - lo) * rng.random((2400, 6))
    q[:, 4] = np.repeat([1e-9, -1e-10, 1e-11, 3e-12], 600)
    q[:, 3] = np.where(np.arange(2400) % 4 == 0, robot.lower[3], q[:, 3])
    q[:, 3] = np.where(np.arange(2400) % 4 == 1, robot.upper[3], q[:, 3])
    q[:, 5] = np.where(np.arange(2400) % 4 == 2, robot.lower[5], q[:, 5])
    q[:, 5] = np.where(np.arange(2400) % 4 == 3, robot.upper[5], q[:, 5])
    return np.concatenate([T, cases, fk(robot, q)])


def _general(robot, T):
    """The general path's solutions of T (``reference._solve_general``), compacted."""
    return ref._compact(ref._solve_general_chunked(robot, ref._model(robot), T))


def _quartic(robot, T):
    model = ref._model(robot)
    return ref._compact(ref._solve_quartic_path(robot, model, model.quartic, T))


def _fallback(robot, T) -> np.ndarray:
    model = ref._model(robot)
    p = ref._wrist_centre(robot, model, T)
    arm = solve_arm(model.arm, p)
    res = ref.solve_quartic_finish(model.quartic, T, p, arm)
    valid = res["ok"] & (res["t_err"] <= ref.ACCEPT_TRANSLATION)
    valid &= res["r_err"] <= ref.ACCEPT_ROTATION
    return ref.quartic_fallback(robot, model, arm, res, np.repeat(res["sin_t"], 2, 1), valid)


DISCRETE = ("valid", "within_limits", "config", "reachable", "reason")
FLAGS = ("wrist_singular", "shoulder_singular", "boundary")


def _same_bits(a, b) -> None:
    for field in a.__dataclass_fields__:
        if field != "method":
            x, y = getattr(a, field), getattr(b, field)
            assert x.shape == y.shape, field
            if x.dtype == object:
                assert (x == y).all(), field
            else:
                assert np.ascontiguousarray(x).tobytes() == np.ascontiguousarray(y).tobytes(), field


def test_solve_takes_the_quartic_path(robot):
    T = _poses(robot)[:200]
    _same_bits(ref.solve(robot, T), _quartic(robot, T))


def test_the_general_paths_solutions(robot):
    T = _poses(robot)
    new, old = _quartic(robot, T), _general(robot, T)
    for field in DISCRETE + FLAGS:
        x, y = getattr(new, field), getattr(old, field)
        assert x.shape == y.shape and (x == y).all(), field
    v = old.valid
    assert v.sum() > 3 * len(T)
    # the same solutions in the same slots: joint values within rounding (the wrist's q4
    # and q6 carry ~1e-16 / sin(theta) near the wrist singularity, ~1e-9 at q5 = 1e-7)
    d = np.abs(wrap(new.q[v] - old.q[v]))
    sin5 = np.abs(np.sin(old.q[v][:, 4]))
    assert (d.max(1) <= 1e-13 + 1e-15 / np.maximum(sin5, 1e-300)).all()
    # every error at rounding level, and the reported errors are the FK's
    rows = np.nonzero(v)[0]
    err_t, err_r = pose_error(T[rows], fk(robot, new.q[v]))
    assert err_t.max() < EXACT_M and err_r.max() < EXACT_RAD
    assert new.translation_error[v].max() < EXACT_M and new.rotation_error[v].max() < EXACT_RAD
    assert np.isnan(new.q[~v]).all() and (new.config[~v] == "").all()


def test_handed_on_poses_get_the_general_paths_bits(robot):
    T = _poses(robot)
    fb = _fallback(robot, T)
    assert fb.any() and fb.mean() < 0.5  # the singular families are handed on, not the rest
    _same_bits(_quartic(robot, T[fb]), _general(robot, T[fb]))


def test_a_poses_result_does_not_depend_on_its_batch(robot):
    T = _poses(robot)[::37]
    batch = ref.solve(robot, T)
    for i in range(0, len(T), 11):
        one = ref.solve(robot, T[i])
        k = one.q.shape[1]
        assert one.q[0].tobytes() == batch.q[i, :k].tobytes()
        assert (one.config[0] == batch.config[i, :k]).all()
        assert one.translation_error[0].tobytes() == batch.translation_error[i, :k].tobytes()


@pytest.mark.parametrize(
    "make", [lambda: _random_arm(7, wrist=(60, -80)), lambda: _random_arm(11, prismatic3=True)]
)
def test_arms_it_does_not_cover_keep_the_general_path(make):
    robot = make()
    model = ref._model(robot)
    assert model.arm.case == "general" and model.quartic is None and model.fast is None
