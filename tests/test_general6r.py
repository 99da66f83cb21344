"""The general 6R solver (``solver/general.py``): all solutions, FK-checked, batched.

Completeness is judged against the independent many-start solver of
``tests/numeric_ik.py`` (and the exact spherical-wrist reference for the PUMA); the
full 1,000-pose runs are ``benchmarks/general6r_completeness.py``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from ikcheck.errors import IkcheckError
from ikcheck.model.kinematics import fk, pose_error
from ikcheck.model.robot import load_robot, robot_from_dict
from ikcheck.solver import general, general_rows
from ikcheck.solver.general import solve_general
from ikcheck.solver.limits import wrap_angle
from ikcheck.solver.reference import solve

sys.path.insert(0, str(Path(__file__).parent))
from numeric_ik import numeric_solutions  # noqa: E402

#: The bundled 16-solution arm's pose (configs/general6r_16.yaml): one of its 16
#: solutions, found with the arm (see the file's comment).
Q16 = np.radians([152.0, -45.0, 42.0, -135.0, -105.0, 117.0])


#: By path: the dev venv's editable install maps ``ikcheck.configs`` to /work/main.
ROBOT16 = str(Path(__file__).resolve().parents[1] / "configs" / "general6r_16.yaml")


def _load(name: str):
    if name.startswith("random"):
        return _random_robot(int(name[-1]))
    return load_robot(ROBOT16 if name == "general6r_16" else name)


def _check_solutions(robot, T, q, valid, q_orig=None):
    """Every valid slot reaches its pose within 1e-9, slots are distinct, and q_orig is in."""
    assert q.shape == (len(T), 16, 6) and valid.shape == (len(T), 16)
    assert np.all(q > -np.pi) and np.all(q <= np.pi)
    rows, cols = np.nonzero(valid)
    dt, dr = pose_error(T[rows], fk(robot, q[rows, cols]))
    assert dt.max(initial=0) <= 1e-9 and dr.max(initial=0) <= 1e-9
    for i in range(len(T)):
        s = q[i, valid[i]]
        d = np.abs(wrap_angle(s[:, None] - s[None])).max(-1)
        assert (d + np.eye(len(s)) * 10 > 1e-6).all(), "repeated solution"
    if q_orig is not None:
        d = np.abs(wrap_angle(q - q_orig[:, None])).max(-1)
        assert ((d < 1e-6) & valid).any(1).all(), "the original joint vector is missing"


def _assert_counts_match_numeric(robot, T, valid, starts=256):
    """Same number of solutions as the many-start solver, each one matched."""
    ours = valid.sum(1)
    theirs = np.array([len(s) for s in numeric_solutions(robot, T, starts=starts)])
    np.testing.assert_array_equal(ours, theirs)


def _random_robot(seed: int):
    """A random arm: any a, d, alpha, theta, a base and a tool (no special structure)."""
    rng = np.random.default_rng(seed)
    joints = [
        {
            "a": float(rng.uniform(-0.6, 0.6)),
            "alpha": float(rng.uniform(-180, 180)),
            "d": float(rng.uniform(-0.6, 0.6)),
            "theta": float(rng.uniform(-180, 180)),
        }
        for _ in range(6)
    ]
    data = {
        "name": f"random {seed}",
        "convention": "mdh" if seed % 2 else "dh",
        "units": {"length": "m", "angle": "deg"},
        "base": {"xyz": rng.uniform(-1, 1, 3).tolist(), "rpy": rng.uniform(-90, 90, 3).tolist()},
        "tool": {"xyz": rng.uniform(-1, 1, 3).tolist(), "rpy": rng.uniform(-90, 90, 3).tolist()},
        "joints": joints,
    }
    return robot_from_dict(data, "random")


def test_sixteen_real_solutions():
    robot = _load("general6r_16")
    T = fk(robot, Q16[None])
    q, valid = solve_general(robot, T)
    assert valid.sum() == 16
    _check_solutions(robot, T, q, valid, Q16[None])
    _assert_counts_match_numeric(robot, T, valid, starts=1024)


@pytest.mark.parametrize("name", ["general6r_16", "random0", "random1"])
def test_random_poses_general_arms(name):
    robot = _load(name)
    assert general.general_model(robot).exact
    q0 = np.random.default_rng(5).uniform(-np.pi, np.pi, (25, 6))
    T = fk(robot, q0)
    q, valid = solve_general(robot, T)
    _check_solutions(robot, T, q, valid, q0)
    _assert_counts_match_numeric(robot, T, valid)


@pytest.mark.parametrize("name", ["general6r_16", "random0", "random1"])
def test_deflation_keeps_the_16_roots(name):
    """The 16 x 16 deflated companion has exactly the eigenvalues of the 24 x 24 one
    other than the 8 spurious x3 = +-i (for the polynomial and its reverse)."""
    robot = _load(name)
    el = general.general_model(robot).main
    assert el.deflate is not None
    q0 = np.random.default_rng(12).uniform(-np.pi, np.pi, (40, 6))
    T = fk(robot, q0)
    H = general._chain_h(el, general.transform_inverse(T) if el.reverse else T)
    C = general._pencil(el, H)[0]
    K24, flipped, _ = general._companion(C, None)
    K16, flipped16, _ = general._companion(C, el.deflate)
    np.testing.assert_array_equal(flipped, flipped16)
    assert flipped.any() and not flipped.all()  # both bases are exercised
    for a, b in zip(np.linalg.eigvals(K24), np.linalg.eigvals(K16), strict=True):
        spurious = np.abs(a * a + 1) < 1e-6
        assert spurious.sum() == 8
        a = a[~spurious]
        d = np.abs(a[:, None] - b[None])
        tol = 1e-7 * (1 + np.abs(a))
        assert (d.min(1) < tol).all() and (d.min(0) < tol[d.argmin(0)]).all()


@pytest.mark.parametrize("name", ["ur5", "puma560", "general6r"])
def test_degenerate_arms(name):
    """Three parallel axes, spherical wrists: perturbed eliminations seed Newton."""
    robot = load_robot(name)
    assert not general.general_model(robot).exact
    q0 = np.random.default_rng(6).uniform(-np.pi, np.pi, (6, 6))
    T = fk(robot, q0)
    q, valid = solve_general(robot, T)
    _check_solutions(robot, T, q, valid, q0)
    _assert_counts_match_numeric(robot, T, valid)
    if name != "ur5":  # the spherical-wrist reference is exact: same count
        ref = solve(robot, T)
        np.testing.assert_array_equal(valid.sum(1), ref.valid.sum(1))


def _pose_near(robot, q_base, joint, values):
    q0 = np.repeat(q_base[None], len(values), 0)
    q0[:, joint] = values
    return q0, fk(robot, q0)


@pytest.mark.parametrize("name", ["general6r_16", "random0"])
def test_half_angle_blind_spots_and_q5_zero(name):
    """q3 = pi (the tangent's blind spot in the robot's own joint and in the offset
    variable the elimination uses), q5 = 0, and values a hair away."""
    robot = _load(name)
    model = general.general_model(robot)
    rng = np.random.default_rng(8)
    base = rng.uniform(-np.pi, np.pi, 6)
    j3 = 3 if model.main.reverse else 2  # robot joint of the chain's eigen-variable
    blind = np.pi + general.OFFSETS[0]
    blind = -blind if model.main.reverse else blind
    tiny = np.array([0.0, 1e-12, -1e-9, 1e-6])
    cases = [
        _pose_near(robot, base, 2, np.pi + tiny),
        _pose_near(robot, base, j3, wrap_angle(blind + tiny)),
        _pose_near(robot, base, 4, tiny),
    ]
    for q0, T in cases:
        q, valid = solve_general(robot, T)
        _check_solutions(robot, T, q, valid, q0)
        _assert_counts_match_numeric(robot, T, valid)


#: Distances s along the Jacobian's null vector k from a fold point q* (rad): the
#: original q* + s k and its twin q* - s k + O(s^2) are 2 s |k|_max (>= 1.3 s) apart.
APART = (1e-3, 1e-4, 1e-5)  # twins >= 13 x DUPLICATE_TOL apart: two solutions
MERGED = (1e-7, 0.0)  # twins within DUPLICATE_TOL (1e-6): a double root


def _fold_point(robot, seed=9):
    """A joint vector with det J = 0 (walk along the gradient of det J) and the unit
    null vector ``k`` of J there, shape (6,) each."""
    q = np.random.default_rng(seed).uniform(-np.pi, np.pi, 6)
    for _ in range(60):
        d0 = np.linalg.det(_jacobian(robot, q))
        grad = np.array(
            [(np.linalg.det(_jacobian(robot, q + 1e-7 * e)) - d0) / 1e-7 for e in np.eye(6)]
        )
        q = q - d0 * grad / (grad @ grad)
    _, sv, Vt = np.linalg.svd(_jacobian(robot, q))
    assert sv[-1] < 1e-12 * sv[0]
    return q, Vt[-1]


def test_near_workspace_boundary():
    """Poses near a fold (two solutions about to merge), with counts known analytically.

    Near a fold point q* (J singular, null vector k) the pose of q* + s k has the twin
    solution q* - s k + O(s^2) (the kinematics is even in s to second order along k).
    The count is: the solutions away from q* (the many-start search finds those; they are
    not near a fold) plus exactly the two twins, each where the expansion puts it. The
    search decides no count near q*: 256 starts miss a twin basin even at s = 1e-3 (seed
    22 of ``_fold_point``) and cannot tell twins below its SAME (1e-5) apart.
    Within DUPLICATE_TOL of the fold (s = 1e-7: twins 2e-7 apart, which rounding may
    or may not resolve) the double root is found, but its count is not asserted; at the
    exact fold (s = 0) it is one solution (test_exact_fold_double_root_once).
    """
    robot = _load("general6r_16")
    q_fold, k = _fold_point(robot)
    s = np.array([*APART, *MERGED])
    q0 = q_fold + s[:, None] * k
    T = fk(robot, q0)
    qs, valid = solve_general(robot, T)
    _check_solutions(robot, T, qs, valid)
    apart = slice(0, len(APART))
    _check_solutions(robot, T[apart], qs[apart], valid[apart], q0[apart])
    theirs = numeric_solutions(robot, T)
    for si, q_row, v_row, all_theirs in zip(s, qs, valid, theirs, strict=True):
        ours = q_row[v_row]
        near = np.abs(wrap_angle(ours - q_fold)).max(-1) < 1e-3
        # the solutions away from the fold: the search resolves them, the same set
        far = all_theirs[np.abs(wrap_angle(all_theirs - q_fold)).max(-1) >= 1e-3]
        assert len(ours[~near]) == len(far)
        d = np.abs(wrap_angle(ours[~near][:, None] - far[None])).max(-1)
        assert (d < 1e-6).sum(1).tolist() == [1] * len(far)
        if si in APART:  # both twins, each where the expansion puts it (O(s^2) <= s / 1e3)
            assert near.sum() == 2
            for twin in (q_fold + si * k, q_fold - si * k):
                assert np.abs(wrap_angle(ours[near] - twin)).max(-1).min() < si / 100
        else:  # the double root is found; its count is not asserted (see the docstring)
            assert near.any()
            assert np.abs(wrap_angle(ours[near] - q_fold)).max() < 1e-4


@pytest.mark.parametrize("name", ["general6r_16", "random0"])
def test_exact_fold_double_root_once(name):
    """At an exact fold (the pose of a point q* where J is singular: a double root) the
    double root is one solution, for every fold point: before, the many-start search's
    linearly converging copies (up to ~3e-5 rad from q*, each within the 1e-9 acceptance)
    gave 1 to 4 of it depending on the starts and rounding (seeds 1, 4, 5, 8 of
    general6r_16). The other solutions are the many-start search's, each once."""
    robot = _load(name)
    folds = [_fold_point(robot, seed) for seed in range(1, 13)]
    q_fold = np.array([f[0] for f in folds])
    T = fk(robot, q_fold)
    qs, valid = solve_general(robot, T)
    _check_solutions(robot, T, qs, valid, q_fold)
    theirs = numeric_solutions(robot, T)
    for qf, q_row, v_row, all_theirs in zip(q_fold, qs, valid, theirs, strict=True):
        ours = q_row[v_row]
        near = np.abs(wrap_angle(ours - qf)).max(-1) < 1e-3
        assert near.sum() == 1
        assert np.abs(wrap_angle(ours[near] - qf)).max() < 1e-6
        far = all_theirs[np.abs(wrap_angle(all_theirs - qf)).max(-1) >= 1e-3]
        d = np.abs(wrap_angle(ours[~near][:, None] - far[None])).max(-1)
        assert len(ours[~near]) == len(far)
        assert (d < 1e-6).sum(1).tolist() == [1] * len(far)


def _jacobian(robot, q):
    from ikcheck.model.kinematics import fk_frames

    F = fk_frames(robot, q[None])[0]
    z, o, p = F[:-1, :3, 2], F[:-1, :3, 3], F[-1, :3, 3]
    return np.concatenate([np.cross(z, p - o), z], -1).T


@pytest.mark.parametrize("name", ["random0", "general6r_16"])
def test_batch_independent_and_one_pose(name):
    """A pose's answer is bit-identical alone and in a batch (docs/general6r.md): every
    product is stacked per row, none spans rows (a BLAS kernel may sum a large one in
    another order)."""
    robot = _load(name)
    q0 = np.random.default_rng(10).uniform(-np.pi, np.pi, (40, 6))
    T = fk(robot, q0)
    q, valid = solve_general(robot, T)
    for i in range(len(T)):
        qi, vi = solve_general(robot, T[i : i + 1])
        np.testing.assert_array_equal(vi[0], valid[i])
        np.testing.assert_array_equal(qi[0], q[i])


def test_unreachable_pose_has_no_solution():
    robot = _load("general6r_16")
    T = np.eye(4)[None].copy()
    T[0, :3, 3] = 100.0
    q, valid = solve_general(robot, T)
    assert not valid.any()


def test_no_poses_no_solutions():
    # on main, solve_general (and ikcheck.solve of a general 6R) raised ValueError here
    import ikcheck

    robot = _load("general6r_16")
    q, valid = solve_general(robot, np.zeros((0, 4, 4)))
    assert q.shape == (0, 16, 6) and valid.shape == (0, 16) and valid.dtype == bool
    sol = ikcheck.solve(robot, np.zeros((0, 4, 4)))
    assert sol.q.shape[0] == 0 and sol.valid.shape[0] == 0


def test_refuses_prismatic_and_wrong_dof():
    with pytest.raises(IkcheckError, match="prismatic"):
        solve_general(load_robot("stanford"), np.eye(4)[None])
    five = robot_from_dict(
        {"name": "five", "joints": [{"a": 0.1, "alpha": 1.0, "d": 0.2}] * 5}, "five"
    )
    with pytest.raises(IkcheckError, match="exactly 6 joints"):
        solve_general(five, np.eye(4)[None])


def test_fk_products_are_fk_and_blas_free():
    """The solver's own FK (``_chain_frames``: Newton's residual, Jacobian and the
    acceptance check) gives ``fk``'s TCP to the bit, and its axes and origins are
    ``fk_frames``' (no BLAS in either)."""
    from ikcheck.model.kinematics import fk_frames

    for name in ("general6r_16", "random0", "puma560"):
        robot = _load(name)
        q = np.random.default_rng(5).uniform(-np.pi, np.pi, (300, 6))
        G = general._chain_frames(general.general_model(robot).program, q)
        F = fk_frames(robot, q)  # (M, 7, 4, 4): base, joint frames, TCP
        np.testing.assert_array_equal(G[12:].transpose(2, 1, 0), fk(robot, q)[:, :3])
        np.testing.assert_array_equal(G[:6].transpose(2, 0, 1), F[:, :6, :3, 2])
        np.testing.assert_array_equal(G[6:12].transpose(2, 0, 1), F[:, :6, :3, 3])


_FK_DIGEST = """
import hashlib, sys
import numpy as np
from ikcheck.model.robot import load_robot
from ikcheck.solver import general, general_rows
robot = load_robot(sys.argv[1])
q = np.random.default_rng(0).uniform(-3, 3, (3000, 6))
G = general._chain_frames(general.general_model(robot).program, q)
print(hashlib.sha256(np.ascontiguousarray(G).tobytes()).hexdigest())
"""


def test_fk_products_same_bits_on_every_blas_kernel():
    # the solver's FK multiplies without BLAS: the same bytes whichever OpenBLAS kernel
    # (FMA or not); a kernel the machine cannot run falls back to one it can
    import os
    import subprocess

    digests = {}
    for kernel in ("Haswell", "Sandybridge", "Prescott", "SkylakeX"):
        env = {**os.environ, "OPENBLAS_CORETYPE": kernel, "OPENBLAS_NUM_THREADS": "1"}
        done = subprocess.run(
            [sys.executable, "-c", _FK_DIGEST, ROBOT16], env=env, capture_output=True, text=True
        )
        assert done.returncode == 0, done.stderr[-2000:]
        digests[kernel] = done.stdout.strip()
    assert len(set(digests.values())) == 1, digests


def test_singular_newton_matrix_is_not_a_crash():
    """A many-start row converging to a singular solution: J^T J + 1e-15 I rounds to an
    exactly singular matrix (its LU meets a zero pivot). On main this pose of a random
    arm (``benchmarks/general6r_completeness.random_arm(1)``, found in 40,000 random
    poses) raised LinAlgError out of solve_general; now that row takes the
    least-squares step and every other row the same LU solve as before."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    from general6r_completeness import random_arm

    robot = random_arm(1)
    q0 = np.array([1.18833180004094, -1.989715163279901, -0.2943940942794412,
                   -1.2266115122869985, -2.3800344005950675, 1.4653182382145538])
    T = fk(robot, q0[None])
    q, valid = solve_general(robot, T)
    _check_solutions(robot, T, q, valid)
    assert valid.any()
    # the step itself: an exactly singular J^T J + lam I among regular ones (two equal
    # joint axes, the error 0, lengths x 10: lam = 1e-15 vanishes in the diagonal), on
    # both paths
    program = general.general_model(robot).program
    q = np.random.default_rng(3).uniform(-np.pi, np.pi, (5, 6))
    G = general._chain_frames(program, q)
    G[6:12] *= 10.0
    G[15] *= 10.0
    G[1, :, 2], G[7, :, 2] = G[0, :, 2], G[6, :, 2]
    R = general_rows.residual_parts(general._columns(fk(robot, q)), G[12:])
    R[:6, 2] = 0.0
    angle = np.arctan2(R[6], R[7])
    for stages in _stage_sets():
        step = general._newton_steps(stages, G, R, angle, np.arange(5))
        JtJ, g = general_rows.normal_equations(G, R, angle)
        np.testing.assert_allclose(step[2], np.linalg.pinv(JtJ[2]) @ g[2], rtol=1e-12, atol=1e-15)
        regular = np.array([0, 1, 3, 4])
        np.testing.assert_array_equal(step[regular], stages.newton_step(G, R, angle, regular))
        assert not np.isfinite(stages.newton_step(G, R, angle, np.array([2]))).all()


def _stage_sets():
    """general_rows' numpy arithmetic, and the C kernel's where it is built."""
    from ikcheck.solver import kernel

    return [general_rows.NUMPY] + ([general_rows.KERNEL] if kernel.BUILT else [])


#: Joint vectors of Kinova's Jaco 2 (tests/urdf/kinova_j2n6s300.urdf) near a fold:
#: the pose's solutions (count from an independent multi-start least-squares solver)
#: include a twin pair that the perturbed arms made complex; both were lost before.
JACO_NEAR_FOLD = [
    ([1.2952204273683936, 2.084435573863458, 1.4122555244311876, 1.8772002131820873,
      -0.1425388465280406, -1.498135100020782], 8),
    ([-0.7582571637611784, 1.993829761512219, 2.897180865648579, 0.987992645506095,
      -2.5063691041943796, -0.7503080594267657], 6),
    ([-0.8689638832314728, 2.359147798917544, 2.8778360543440495, 1.5947635332868373,
      -2.6162166427624958, 2.678890584936963], 4),
    ([2.146483874289366, 2.4132794853534643, 0.9597308638463083, 3.0865439966960304,
      -2.943673243268285, -1.4351259475822988], 10),
]


def test_twins_of_a_degenerate_arm_near_a_fold_are_found():
    pytest.importorskip("urdf_parser_py")
    robot = load_robot(Path(__file__).parent / "urdf" / "kinova_j2n6s300.urdf")
    assert not general.general_model(robot).exact  # the perturbed-arm path
    q0 = np.array([q for q, _ in JACO_NEAR_FOLD])
    T = fk(robot, q0)
    qs, valid = solve_general(robot, T)
    _check_solutions(robot, T, qs, valid, q0)
    assert valid.sum(1).tolist() == [count for _, count in JACO_NEAR_FOLD]
