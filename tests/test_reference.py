"""The reference IK (ikcheck.solver.reference.solve): exact, complete, flagged, on every
bundled robot.

Poses come from the FK of joint vectors that cover all 2^6 sign quadrants the
limits allow; completeness is checked against an independent numerical solver
(tests/numeric_ik.py). Every solution must FK back within 1e-9 m and 1e-9 rad.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from helpers import SPHERICAL, check_exact, quadrant_samples, wrap
from numeric_ik import numeric_solutions

import ikcheck
from ikcheck.errors import IkcheckError
from ikcheck.model.kinematics import fk, pose_error
from ikcheck.model.robot import bundled_robots, load_robot, robot_from_dict
from ikcheck.solver.reference import _model, solve

#: The original joint vector is "among the solutions" when every joint matches to this
#: (angles modulo 2 pi); distinct configurations of generic poses are >> 1e-6 apart.
MATCH = 1e-6
PER_QUADRANT = 160  # 10,240 poses per 6R robot (64 quadrants), as the issue asks
NUMERIC_POSES = 5


def _match(robot, sols: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(N, K, n) vs (N, n): which slots equal q (angles modulo 2 pi), NaN slots never."""
    d = sols - q[:, None, :]
    d = np.where(robot.revolute, wrap(d), d)
    return (np.abs(np.nan_to_num(d, nan=np.inf)) <= MATCH).all(-1)


def _check_names(sol):
    for i in range(sol.valid.shape[0]):
        names = list(sol.config[i][sol.valid[i]])
        assert len(set(names)) == len(names), names
        assert all(names)


@pytest.fixture(scope="module", params=SPHERICAL)
def robot_case(request):
    robot = load_robot(request.param)
    q = quadrant_samples(robot, PER_QUADRANT)
    T = fk(robot, q)
    return robot, q, T, solve(robot, T)


def test_every_solution_is_exact(robot_case):
    robot, q, T, sol = robot_case
    check_exact(robot, T, sol)
    assert sol.valid.any(-1).all() and sol.reachable.all()


def test_original_is_among_the_solutions_within_limits(robot_case):
    robot, q, T, sol = robot_case
    hit = _match(robot, sol.q, q) & sol.valid
    assert hit.any(-1).all(), np.nonzero(~hit.any(-1))[0][:5]
    # The original is inside the limits, so its representative must be marked so.
    assert (hit & sol.within_limits).any(-1).all()


def test_limits_representatives(robot_case):
    robot, q, T, sol = robot_case
    lo, hi = robot.lower - 1e-9, robot.upper + 1e-9
    inside = ((sol.q >= lo) & (sol.q <= hi)).all(-1)
    assert np.array_equal(sol.within_limits, inside & sol.valid)
    # An out-of-limit solution has no in-limit 2 pi shift on the joints it violates.
    out = sol.valid & ~sol.within_limits
    for k in (-2, -1, 1, 2):
        shifted = sol.q + 2 * np.pi * k * robot.revolute
        joint_ok = ((shifted >= lo) & (shifted <= hi)) | ((sol.q >= lo) & (sol.q <= hi))
        assert not (out & joint_ok.all(-1)).any()


def test_names_distinct_and_flags(robot_case):
    robot, q, T, sol = robot_case
    _check_names(sol)
    if _model(robot).fast is not None:  # industrial geometry: 8 names, no suffix needed
        assert not any("#" in c for c in sol.config[sol.valid])
    assert sol.q.shape[:2] == sol.valid.shape == sol.config.shape
    assert (sol.reason == "").all()


def test_counts_match_numerical_solver(robot_case):
    robot, q, T, sol = robot_case
    pick = np.linspace(0, len(q) - 1, NUMERIC_POSES).astype(int)
    numeric = numeric_solutions(robot, T[pick])
    for i, found in zip(pick, numeric):
        ours = sol.solutions(i)
        assert len(found) == len(ours), (robot.name, i, len(found), len(ours))
        # ... and the same joint vectors.
        assert _match(robot, np.broadcast_to(ours, (len(found), *ours.shape)), found).any(-1).all()


def test_generic_puma_poses_have_8():
    robot = load_robot("puma560")
    q = quadrant_samples(robot, 4, seed=3)
    sol = solve(robot, fk(robot, q))
    assert (sol.valid.sum(1) == 8).all()
    # noflip is q5 >= 0 on the PUMA 560 (the geometric definition's value there).
    v = sol.valid
    assert np.array_equal(
        np.char.endswith(sol.config[v].astype(str), "noflip"), sol.q[v][:, 4] >= 0
    )
    for part in ("front", "back", "up", "down"):
        count = np.char.count(sol.config[v].astype(str), part).reshape(-1, 8).sum(1)
        assert (count == 4).all(), part


# ---------------------------------------------------------------- singular and special poses


def _singular_q5(robot) -> float:
    """The q5 at which axes 4 and 6 align (the wrist singularity)."""
    w = _model(robot).wrist
    assert w.can_be_singular
    return (
        float(w.phi_a - w.phi_b)
        if abs(w.beta4 - w.beta5) < 1e-9
        else float(w.phi_a - w.phi_b + np.pi)
    )


@pytest.mark.parametrize("name", SPHERICAL)
@pytest.mark.parametrize("offset", [0.0, 1e-9, 1e-7, -1e-7])
def test_wrist_singular_and_near_singular(name, offset):
    robot = load_robot(name)
    q = quadrant_samples(robot, 1, seed=5)
    q[:, 4] = _singular_q5(robot) + offset
    T = fk(robot, q)
    sol = solve(robot, T)
    check_exact(robot, T, sol)
    _check_names(sol)
    assert sol.wrist_singular.all()
    assert all("wrist" in sol.singular_names(i) for i in range(len(q)))
    same_arm = (np.abs(wrap(sol.q[..., [0, 1, 2, 4]] - q[:, None, [0, 1, 2, 4]])) <= MATCH).all(-1)
    if robot.revolute[:3].all():
        assert (same_arm & sol.valid).any(-1).all()
    if offset != 0:
        # Near the singularity the set is complete: the original's family (arm, q5 and
        # q4 + q6: their split is ill-conditioned, an error eps in the arm joints moves
        # it by eps / |offset|, as verify's family rule allows), and as many
        # configurations as at a generic q5 with the same arm pose.
        qs = sol.q[..., 3] + sol.q[..., 5]
        family = same_arm & (np.abs(wrap(qs - (q[:, None, 3] + q[:, None, 5]))) <= MATCH)
        assert (family & sol.valid).any(-1).all()
        q_generic = q.copy()
        q_generic[:, 4] += 0.3
        generic = solve(robot, fk(robot, q_generic))
        assert np.array_equal(sol.valid.sum(1), generic.valid.sum(1))


def test_puma_wrist_singularity_from_the_issue():
    robot = load_robot("puma560")
    q = np.array([0.3, 0.5, -0.4, 0.7, 0.0, -0.2])
    T = fk(robot, q)
    sol = solve(robot, T)
    check_exact(robot, T[None], sol)
    assert sol.singular_names(0) == ["wrist"]
    assert sol.valid.sum() == 7  # one family representative + 6 ordinary solutions
    same_arm = (np.abs(wrap(sol.q[0, :, :3] - q[:3])) <= MATCH).all(-1)
    rep = sol.q[0][same_arm & (np.abs(sol.q[0, :, 4]) < 1e-9)]
    assert len(rep) == 1
    assert abs(wrap(rep[0, 3] + rep[0, 5] - (q[3] + q[5]))) < 1e-12  # q4 + q6 fixed
    assert rep[0, 3] == 0.0  # the representative of the family


def _irb2400():
    path = bundled_robots().get("abb_irb2400")
    if path is not None:
        return load_robot(path)
    return robot_from_dict(
        {
            "name": "IRB 2400",
            "units": {"angle": "deg"},
            "joints": [
                {"a": 0.1, "alpha": -90, "d": 0.615},
                {"a": 0.705, "theta": -90},
                {"a": 0.135, "alpha": -90},
                {"alpha": 90, "d": 0.755},
                {"alpha": -90},
                {"d": 0.085, "theta": 180},
            ],
        }
    )


def _w_world(robot, T):
    return T[..., :3, :3] @ _model(robot).w_tcp + T[..., :3, 3]


@pytest.mark.parametrize("distance", [None, 1e-9])
def test_shoulder_near_singular_irb2400(distance):
    # The issue's pose puts W ~1e-6 m from axis 1 (q2 rounded to 6 digits); then W is
    # moved to exactly 1e-9 m from it. Both have 8 solutions, all exact.
    robot = _irb2400()
    q = np.array([0.0, -0.820813, 0.0, 0.0, 1.0, 0.0])
    T = fk(robot, q)
    W = _w_world(robot, T)
    assert np.hypot(W[0], W[1]) < 2e-6
    if distance is not None:
        T[:2, 3] += distance * np.array([1.0, 0.0]) - W[:2]
        assert abs(np.hypot(*_w_world(robot, T)[:2]) - distance) < 1e-15
    sol = solve(robot, T)
    check_exact(robot, T[None], sol)
    assert sol.valid.sum() == 8
    _check_names(sol)
    if distance is None:
        assert (_match(robot, sol.q, q[None]) & sol.valid).any()
    else:
        assert sol.shoulder_singular[0] and "shoulder" in sol.singular_names(0)
        # front and back: q1 differs by pi
        q1 = np.unique(np.round(wrap(sol.q[0, :, 0]), 6))
        assert len(q1) == 2 and abs(abs(wrap(q1[1] - q1[0])) - np.pi) < 1e-6


def test_shoulder_exactly_singular():
    robot = _irb2400()
    q = np.array([0.0, -0.820813, 0.0, 0.0, 1.0, 0.0])
    T = fk(robot, q)
    W = T[:3, :3] @ _model(robot).w_tcp + T[:3, 3]
    T[:2, 3] -= W[:2]  # move W (by ~1e-7 m) exactly onto axis 1
    sol = solve(robot, T)
    check_exact(robot, T[None], sol)
    assert sol.shoulder_singular[0]
    assert sol.valid.sum() >= 4


def test_workspace_boundary_arm_stretched():
    robot = load_robot("puma560")
    arm = _model(robot).arm
    U0, U1, U2 = arm.U
    q3_straight = np.arctan2(U0 @ U2, U0 @ U1)  # max of |u(q3)|: the elbow stretched
    q = np.array([0.2, 0.3, q3_straight, 0.4, 0.5, 0.6])
    T = fk(robot, q)
    sol = solve(robot, T)
    check_exact(robot, T[None], sol)
    assert sol.boundary[0] and "boundary" in sol.singular_names(0)
    assert sol.valid.sum() == 4  # elbow up and down merged
    assert (_match(robot, sol.q, q[None]) & sol.valid).any()
    # 1 micrometre further out: unreachable.
    W = T[:3, :3] @ _model(robot).w_tcp + T[:3, 3]
    T_out = T.copy()
    T_out[:3, 3] += 1e-6 * W / np.linalg.norm(W)
    out = solve(robot, T_out)
    assert not out.reachable[0] and out.reason[0] == "out of reach" and not out.valid.any()


def test_general6r_near_double_root():
    # A random sample (seed 1, index 622) whose arm Jacobian is singular to 8e-9:
    # two arm roots 1e-8 apart, merged; the numerical solver also finds 6.
    robot = load_robot("general6r")
    q = np.random.default_rng(1).uniform(robot.lower, robot.upper, (3000, 6))[622]
    T = fk(robot, q)
    sol = solve(robot, T)
    check_exact(robot, T[None], sol)
    assert sol.valid.sum() == 6 and sol.boundary[0]
    assert (_match(robot, sol.q, q[None]) & sol.valid).any()


@pytest.mark.parametrize("name", SPHERICAL)
def test_unreachable_far_away(name):
    robot = load_robot(name)
    T = np.tile(np.eye(4), (3, 1, 1))
    T[:, :3, 3] = [[20.0, 0, 0], [0, -20.0, 5], [0, 0, 30.0]]
    sol = solve(robot, T)
    if robot.revolute.all():
        assert not sol.valid.any() and not sol.reachable.any()
        assert list(sol.reason) == ["out of reach"] * 3
        assert np.isnan(sol.q).all() and (sol.config == "").all()
    else:  # a prismatic joint reaches far when limits are ignored, but not within them
        check_exact(robot, T, sol)
        assert not sol.within_limits.any()


def test_orientation_not_reachable_by_a_non_orthogonal_wrist():
    robot = robot_from_dict(
        {
            "name": "PUMA with a 50-degree wrist",
            "units": {"angle": "deg"},
            "joints": [
                {"alpha": 90},
                {"a": 0.4318},
                {"a": 0.0203, "alpha": -90, "d": 0.15005},
                {"alpha": 50, "d": 0.4318},
                {"alpha": -50},
                {"d": 0.05},
            ],
        }
    )
    rng = np.random.default_rng(2)
    q = rng.uniform(-np.pi, np.pi, (200, 6))
    T = fk(robot, q)
    # Keep each W but give the tool random orientations: many are out of the wrist's cone.
    R = np.linalg.qr(rng.normal(size=(200, 3, 3)))[0]
    R *= np.sign(np.linalg.det(R))[:, None, None]
    w_tcp = _model(robot).w_tcp
    W = np.einsum("nij,j->ni", T[:, :3, :3], w_tcp) + T[:, :3, 3]
    T2 = T.copy()
    T2[:, :3, :3] = R
    T2[:, :3, 3] = W - R @ w_tcp
    sol = solve(robot, T2)
    check_exact(robot, T2, sol)
    bad = np.nonzero(~sol.reachable)[0]
    assert len(bad) > 5
    assert (sol.reason[bad] == "orientation not reachable by this arm").all()
    numeric = numeric_solutions(robot, T2[bad[:3]])
    assert [len(x) for x in numeric] == [0, 0, 0]
    # Reachable ones agree in number with the numerical solver too.
    good = np.nonzero(sol.reachable)[0][:3]
    assert [len(x) for x in numeric_solutions(robot, T2[good])] == list(sol.valid[good].sum(1))


def test_general6r_has_four_arm_solutions():
    robot = load_robot("general6r")
    assert _model(robot).arm.case == "general"
    q = quadrant_samples(robot, 2, seed=7)
    sol = solve(robot, fk(robot, q))
    arm = np.round(wrap(sol.q[..., :3]), 6)
    counts = [len({tuple(a) for a, v in zip(arm[i], sol.valid[i]) if v}) for i in range(len(q))]
    assert max(counts) == 4 and min(counts) >= 1


def test_stanford_prismatic():
    robot = load_robot("stanford")
    assert _model(robot).arm.case == "q1-first" and _model(robot).fast is not None
    q = np.array([0.4, -0.7, 0.6, 0.3, 0.5, -0.2])
    T = fk(robot, q)
    sol = solve(robot, T)
    check_exact(robot, T[None], sol)
    assert sol.valid.sum() == 8
    names = list(sol.config[0][sol.valid[0]])
    assert len(set(names)) == 8 and not any("#" in c for c in names)  # were repeated (bug)
    d3 = sol.q[0][sol.valid[0]][:, 2]
    assert ((d3 > 0) == np.char.count(np.array(names, str), " up ").astype(bool)).all()
    # Two extensions: the original (inside the limits) and the reach through the shoulder.
    assert np.isclose(np.sort(np.unique(np.round(np.abs(d3), 9)))[-1], 0.6) or (d3 < 0).any()
    assert (
        sol.within_limits[0] == (sol.q[0][:, 2] > 0) & sol.valid[0] & sol.within_limits[0]
    ).all()


def test_a_seven_joint_arm_is_refused_for_its_joint_count_alone():
    """A 7-joint arm (KUKA iiwa, Franka, Kinova Gen3) may have a spherical wrist: the
    one reason is the count, and the robot is named as verify names it."""
    seven = load_robot("puma560").to_dict()
    seven["name"] = "seven"
    seven["joints"] = seven["joints"] + [{"d": 0.1}]
    with pytest.raises(IkcheckError) as info:
        solve(robot_from_dict(seven), np.eye(4))
    assert str(info.value).startswith(
        "seven: cannot solve IK for this robot: 7 joints, not 6; supported: 6 joints"
    )
    assert "no spherical wrist" not in str(info.value)


def test_refused_robots():
    five = load_robot("puma560").to_dict()
    five["joints"] = five["joints"][:5]
    with pytest.raises(IkcheckError, match=r"5 joints, not 6.*supported"):
        solve(robot_from_dict(five), np.eye(4))
    rpr = robot_from_dict(
        {
            "name": "R-P-R arm",
            "joints": [
                {"alpha": 1.5707963267948966},
                {"type": "prismatic", "alpha": 1.5707963267948966},
                {"a": 0.3},
                {"alpha": 1.5707963267948966, "d": 0.4},
                {"alpha": -1.5707963267948966},
                {},
            ],
        }
    )
    with pytest.raises(IkcheckError, match="R-P-R"):
        solve(rpr, np.eye(4))
    # Found by fuzzing: all three arm axes through one point (W stays on a sphere).
    concurrent = robot_from_dict(
        {
            "name": "spherical shoulder",
            "units": {"angle": "deg"},
            "joints": [
                {"alpha": 90, "d": 0.19},
                {"alpha": 90},
                {"alpha": 90, "theta": -57},
                {"alpha": 96, "d": 0.3},
                {"alpha": 90},
                {"d": 0.15, "theta": 71},
            ],
        }
    )
    with pytest.raises(IkcheckError, match="three independent directions"):
        solve(concurrent, np.eye(4))


def test_bad_pose_shapes():
    robot = load_robot("puma560")
    with pytest.raises(IkcheckError, match="shape"):
        solve(robot, np.eye(3))
    with pytest.raises(IkcheckError, match="NaN"):
        solve(robot, np.full((4, 4), np.nan))
    T = fk(robot, np.full(6, 0.3))
    with pytest.raises(IkcheckError, match="rigid transform"):
        solve(robot, T + np.diag([1e-5, 0, 0, 0]))
    with pytest.raises(IkcheckError, match="determinant"):
        solve(robot, T @ np.diag([1.0, 1.0, -1.0, 1.0]))
    # Within 1e-6 of a rotation: solved as its nearest rotation, exactly.
    near = T + np.diag([1e-8, 0, 0, 0])
    sol = solve(robot, near)
    assert sol.valid.sum() == 8 and np.nanmax(sol.rotation_error) < 1e-9
    assert pose_error(near, fk(robot, sol.q[0][sol.valid[0]]))[1].max() < 2e-8
    one = solve(robot, fk(robot, np.full(6, 0.3)))
    assert one.q.shape == (1, 8, 6) and one.valid.shape == (1, 8)
    assert ikcheck.solve("puma560", fk(robot, np.full(6, 0.3))).valid.sum() == 8


def test_all_turns():
    robot = load_robot("puma560")  # q4, q6 limits +-266 deg: two turns in part of the range
    q = quadrant_samples(robot, 2, seed=11)
    T = fk(robot, q)
    base = solve(robot, T)
    turns = solve(robot, T, all_turns=True)
    check_exact(robot, T, turns)
    assert (turns.valid.sum(1) > base.valid.sum(1)).any()
    assert (turns.within_limits | ~turns.valid).all() or (
        turns.valid & ~turns.within_limits
    ).sum() == (base.valid & ~base.within_limits).sum()
    for i in range(len(q)):
        b = {n for n in base.config[i][base.within_limits[i]]}
        t = list(turns.config[i][turns.within_limits[i]])
        assert set(t) == b  # the extra slots are turns of listed configurations
        qs = turns.q[i][turns.valid[i]]
        for a, bq in itertools.combinations(qs, 2):
            assert np.abs(a - bq).max() > 1e-6  # no slot twice


# ---------------------------------------------------------------- every structural case

_WRIST = [{"alpha": 90, "d": 0.45}, {"alpha": -90}, {"d": 0.08}]
SYNTHETIC = {
    # axes 1 and 2 meet at 60 degrees: E1 gives q3, E2 gives q2
    "intersecting": [{"alpha": 60, "d": 0.3}, {"a": 0.5, "d": 0.1}, {"a": 0.05, "alpha": -90}],
    # axes 1 and 2 parallel (a SCARA-like shoulder): E2 gives q3, E1 gives q2
    "parallel": [
        {"a": 0.3, "d": 0.2},
        {"a": 0.4, "alpha": 70},
        {"a": 0.1, "alpha": -90, "d": 0.05},
    ],
    # R-R-P with a general shoulder: a real quartic in the slide
    "general-RRP": [
        {"a": 0.12, "alpha": 60, "d": 0.3},
        {"a": 0.05, "alpha": 80, "d": 0.1},
        {"type": "prismatic", "alpha": 10, "a": 0.02, "limits": [0.2, 1.2]},
    ],
    "intersecting-RRP": [
        {"alpha": 50, "d": 0.3},
        {"alpha": 90, "d": 0.1},
        {"type": "prismatic", "a": 0.03, "limits": [0.2, 1.2]},
    ],
    "parallel-RRP": [
        {"a": 0.25, "d": 0.2},
        {"a": 0.3, "alpha": 60},
        {"type": "prismatic", "limits": [0.2, 1.2]},
    ],
}


def _synthetic(arm, wrist=None, **top):
    return robot_from_dict(
        {"name": "synthetic", "units": {"angle": "deg"}, "joints": arm + (wrist or _WRIST), **top}
    )


CASES = [pytest.param(_synthetic(arm), case, id=case) for case, arm in SYNTHETIC.items()]
CASES += [
    # mdh rows (twist before the joint): axes 1, 2 meet at 60 degrees; a non-orthogonal
    # wrist (50 and 65 degrees) with joint offsets; base and tool transforms.
    pytest.param(
        robot_from_dict(
            {
                "name": "mdh skew wrist",
                "convention": "mdh",
                "units": {"angle": "deg"},
                "base": {"xyz": [0.1, 0.2, 0.3], "rpy": [10, -20, 30]},
                "tool": {"xyz": [0.0, 0.02, 0.1], "rpy": [5, 0, 0]},
                "joints": [
                    {"d": 0.3},
                    {"alpha": 60, "d": 0.1},
                    {"a": 0.5},
                    {"alpha": -90, "a": 0.05, "d": 0.45},
                    {"alpha": 50, "theta": 20},
                    {"alpha": -65, "theta": 35, "d": 0.1},
                ],
            }
        ),
        "intersecting",
        id="mdh-skew-wrist",
    )
]


@pytest.mark.parametrize(("robot", "case"), CASES)
def test_structural_cases(robot, case):
    assert _model(robot).arm.case == case.split("-")[0]
    q = quadrant_samples(robot, 2, seed=13)
    T = fk(robot, q)
    sol = solve(robot, T)
    check_exact(robot, T, sol)
    for i in range(len(q)):
        names = list(sol.config[i][sol.valid[i]])
        assert len(set(names)) == len(names)
    assert (_match(robot, sol.q, q) & sol.valid).any(-1).all()
    pick = [0, len(q) // 3, 2 * len(q) // 3]
    for i, found in zip(pick, numeric_solutions(robot, T[pick], starts=384)):
        assert len(found) == sol.valid[i].sum(), (i, len(found), sol.valid[i].sum())


def _random_robot(rng):
    """A random D-H arm with a spherical wrist (R-R-R or R-R-P, any twists and offsets)."""

    def pick(*options):
        return options[rng.integers(len(options))]

    joints = []
    for j in range(3):
        joints.append(
            {
                "type": "prismatic" if j == 2 and rng.random() < 0.3 else "revolute",
                "a": float(pick(0.0, 0.0, rng.uniform(-0.5, 0.5))),
                "alpha": float(pick(0.0, 90.0, -90.0, rng.uniform(-180, 180))),
                "d": float(pick(0.0, rng.uniform(-0.5, 0.5))),
                "theta": float(pick(0.0, 0.0, rng.uniform(-180, 180))),
            }
        )
    b4 = float(pick(90.0, -90.0, rng.uniform(20, 160)))
    joints += [
        {"alpha": b4, "d": float(rng.uniform(0.2, 0.6))},
        {"alpha": float(pick(90.0, -b4, rng.uniform(20, 160))), "theta": float(rng.uniform(-9, 9))},
        {"d": float(rng.uniform(0, 0.2))},
    ]

    def frame():
        return {
            "xyz": rng.uniform(-0.3, 0.3, 3).tolist(),
            "rpy": rng.uniform(-180, 180, 3).tolist(),
        }

    return robot_from_dict(
        {
            "name": "random",
            "units": {"angle": "deg"},
            "joints": joints,
            "base": frame(),
            "tool": frame(),
        }
    )


# Seeds whose draws cover every case: intersecting (R, skew wrist), general (R; P skew),
# parallel (P; R), q1-first (P fast path; R with a non-orthogonal wrist), intersecting P.
RANDOM_SEEDS = [100, 101, 105, 111, 114, 134, 148, 119]


@pytest.mark.parametrize("seed", RANDOM_SEEDS)
def test_random_robots_against_numerical_solver(seed):
    # The fuzzing that found the rank-deficient arms, kept as a seeded regression test.
    rng = np.random.default_rng(seed)
    robot = _random_robot(rng)
    try:
        _model(robot)
    except IkcheckError as exc:  # degenerate draws are refused with a reason
        assert "cannot" in str(exc) or "not supported" in str(exc)
        return
    q = rng.uniform(-np.pi, np.pi, (40, 6))
    if not robot.revolute[2]:
        q[:, 2] = rng.uniform(-1, 1, 40)
    T = fk(robot, q)
    sol = solve(robot, T)
    check_exact(robot, T, sol)
    assert (_match(robot, sol.q, q) & sol.valid).any(-1).all()
    for i, found in zip((0, 1), numeric_solutions(robot, T[:2], starts=384)):
        assert len(found) == sol.valid[i].sum()


@pytest.mark.parametrize("name", sorted(bundled_robots()))
@pytest.mark.parametrize("all_turns", [False, True])
def test_no_poses_give_no_solutions_of_the_robots_shape(name, all_turns):
    # The quartic path's chunks and all_turns' reshape failed on an empty batch.
    robot = load_robot(name)
    sol = ikcheck.solve(robot, np.zeros((0, 4, 4)), all_turns=all_turns)
    assert len(sol) == 0 and sol.q.shape[0] == 0 and sol.q.shape[2] == robot.n
    assert sol.valid.shape == sol.config.shape == sol.translation_error.shape == sol.q.shape[:2]
