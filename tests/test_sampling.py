"""Sampling of verify's cases: quadrant balance, hard cases, unreachable poses, determinism."""

from __future__ import annotations

import collections

import numpy as np
import pytest

from ikcheck.model.kinematics import fk, fk_frames
from ikcheck.model.robot import load_robot, robot_from_dict
from ikcheck.solver.reference import solve
from ikcheck.verification import sampling
from ikcheck.verification.sampling import (
    BOUNDARY_FACTOR,
    BOUNDARY_NEAR,
    KINDS,
    LIMIT_NEAR,
    SHOULDER_NEAR,
    allowed_quadrants,
    arm_singular_measure,
    build_cases,
    quadrant_signs,
    sampling_ranges,
    shoulder_distance,
    wrist_singular_q5,
)

PUMA_ROWS = [
    {"a": 0, "alpha": 90, "d": 0},
    {"a": 0.4318, "alpha": 0, "d": 0},
    {"a": 0.0203, "alpha": -90, "d": 0.15005},
    {"a": 0, "alpha": 90, "d": 0.4318},
    {"a": 0, "alpha": -90, "d": 0},
    {"a": 0, "alpha": 0, "d": 0},
]


def _robot(rows, name="test arm"):
    return robot_from_dict({"name": name, "units": {"length": "m", "angle": "deg"}, "joints": rows})


@pytest.fixture(scope="module")
def puma():
    return load_robot("puma560")


@pytest.fixture(scope="module")
def puma_cases(puma):
    return build_cases(puma, 4, seed=3)


def test_every_quadrant_gets_the_same_number_of_samples(puma, puma_cases):
    c = puma_cases
    assert len(c.allowed) == 64 and c.excluded == ()
    quad = c.kind == "quadrant"
    counts = collections.Counter(c.signs[quad])
    assert set(counts) == set(c.allowed)
    assert set(counts.values()) == {4}
    assert (quadrant_signs(c.q[quad]) == c.signs[quad]).all()


def test_every_sampled_vector_is_inside_the_limits(puma, puma_cases):
    q = puma_cases.q[puma_cases.reachable]
    assert ((q >= puma.lower) & (q <= puma.upper)).all()


def test_a_quadrant_the_limits_exclude_is_reported_not_sampled():
    rows = [dict(r) for r in PUMA_ROWS]
    rows[1]["limits"] = [0, 120]  # joint 2 never negative
    rows[2]["limits"] = [-200, -10]  # joint 3 never >= 0
    robot = _robot(rows)
    allowed, excluded = allowed_quadrants(robot)
    assert len(allowed) == 16 and len(excluded) == 48
    assert all(s[1] == "+" and s[2] == "-" for s in allowed)
    c = build_cases(robot, 3, seed=0)
    assert set(c.signs[c.reachable]) <= set(allowed)
    assert c.excluded == excluded


def test_joints_without_limits_sample_in_minus_pi_pi(puma_cases):
    robot = _robot(PUMA_ROWS)
    lo, hi = sampling_ranges(robot)
    assert np.allclose(lo, -np.pi) and np.allclose(hi, np.pi)
    c = build_cases(robot, 2, seed=1)
    q = c.q[c.kind == "quadrant"]
    assert (np.abs(q) <= np.pi).all()


def test_same_seed_same_cases_bit_for_bit_and_another_seed_differs(puma, puma_cases):
    again = build_cases(puma, 4, seed=3)
    assert again.T.tobytes() == puma_cases.T.tobytes()
    assert np.array_equal(again.q, puma_cases.q, equal_nan=True)
    assert (again.kind == puma_cases.kind).all()
    other = build_cases(puma, 4, seed=4)
    assert not np.array_equal(other.T[: len(again)], again.T[: len(other)])


def test_special_values_are_zero_and_half_pi(puma, puma_cases):
    q = puma_cases.q[puma_cases.kind == KINDS[1]]
    assert (q[0] == 0).all()  # every PUMA joint allows 0
    special = np.isin(q, [0.0, np.pi / 2, -np.pi / 2])
    assert special.mean() > 0.3
    assert (q[special.any(axis=1)][:, 4] == 0).any()  # q5 = 0: exactly wrist-singular


def _axes_4_6_sine(robot, q):
    F = fk_frames(robot, q)
    return np.linalg.norm(np.cross(F[:, 3, :3, 2], F[:, 5, :3, 2]), axis=1)


def test_wrist_singular_q5_is_found_from_the_geometry_not_assumed_zero():
    rows = [dict(r) for r in PUMA_ROWS]
    rows[4]["theta"] = 30.0  # joint 5 zero offset: the singular q5 is -30 deg
    robot = _robot(rows)
    s = wrist_singular_q5(robot)
    assert np.isclose(s, np.deg2rad(-30)).any()
    q = np.zeros((len(s), 6))
    q[:, 4] = s
    assert (_axes_4_6_sine(robot, q) < 1e-12).all()
    c = build_cases(robot, 3, seed=0)
    exact = c.q[c.kind == "wrist singular"]
    assert len(exact) == 3 and (_axes_4_6_sine(robot, exact) < 1e-12).all()


def test_wrist_cases_exact_and_near(puma, puma_cases):
    c = puma_cases
    for kind, offset in (
        ("wrist singular", 0.0),
        ("wrist 1e-9 rad", 1e-9),
        ("wrist 1e-6 rad", 1e-6),
    ):
        sel = c.kind == kind
        assert sel.sum() == 4
        assert np.allclose(c.wrist_offset[sel], offset, rtol=1e-6, atol=1e-15)
    assert (_axes_4_6_sine(puma, c.q[c.kind == "wrist singular"]) < 1e-15).all()


def test_shoulder_cases_put_w_on_axis_1_and_1e_9_m_off():
    robot = load_robot("abb_irb2400")
    c = build_cases(robot, 3, seed=0)
    on = c.kind == "shoulder singular"
    near = c.kind == "shoulder 1e-9 m"
    assert on.sum() == 3 and near.sum() == 3
    assert (shoulder_distance(robot, c.T[on]) < 1e-12).all()
    assert np.allclose(shoulder_distance(robot, c.T[near]), SHOULDER_NEAR, rtol=0.01)


def test_an_arm_with_a_shoulder_offset_has_no_shoulder_cases(puma_cases):
    assert not (puma_cases.kind == "shoulder singular").any()
    joints = puma_cases.reachable  # the unreachable probes put W on axis 1 on purpose
    assert (puma_cases.shoulder_distance[joints] > 0.15).all()  # the PUMA's 0.15 m offset
    probes = puma_cases.kind == "W on axis 1, unreachable"
    assert probes.sum() > 0 and (puma_cases.shoulder_distance[probes] < 1e-12).all()


def test_boundary_cases_are_stretched_or_folded_arms(puma, puma_cases):
    c = puma_cases
    exact = c.q[c.kind == "boundary"]
    near = c.q[c.kind == "boundary 1e-6"]
    assert len(exact) == BOUNDARY_FACTOR * 4 and len(near) == 4
    assert (np.abs(arm_singular_measure(puma, exact)) < 1e-12).all()
    assert (np.abs(arm_singular_measure(puma, near)) > 1e-9).all()
    # Nudging q3 back by the offset lands on a boundary again.
    for sign in (1, -1):
        back = near.copy()
        back[:, 2] -= sign * BOUNDARY_NEAR
        assert (np.abs(arm_singular_measure(puma, back)) < 1e-12).any()
    # The reference merges the two elbow branches at the boundary: fewer configurations.
    sol = solve(puma, fk(puma, exact))
    assert sol.boundary.all()


@pytest.mark.parametrize("robot_name", ["puma560", "stanford", "ur5"])
def test_the_extra_boundary_cases_leave_every_other_case_as_it_was(robot_name, monkeypatch):
    """The exact boundary cases beyond the first ``samples`` come from a stream of their own:
    without them (a factor of 1) the seed gives the same cases, bit for bit, as with them
    less those cases; so only the boundary kind changed when the factor came in."""
    robot = load_robot(robot_name)
    full = build_cases(robot, 3, seed=11)
    monkeypatch.setattr(sampling, "BOUNDARY_FACTOR", 1)
    one = build_cases(robot, 3, seed=11)
    extra = np.flatnonzero(full.kind == "boundary")[3:]
    assert len(extra) == (BOUNDARY_FACTOR - 1) * 3
    keep = np.ones(len(full), dtype=bool)
    keep[extra] = False
    assert np.array_equal(full.T[keep], one.T) and (full.kind[keep] == one.kind).all()
    assert np.array_equal(full.q[keep], one.q, equal_nan=True)
    assert (np.abs(arm_singular_measure(robot, full.q[extra])) < 1e-12).all()


def test_limit_cases_are_at_and_just_inside_each_limit(puma, puma_cases):
    at = puma_cases.q[puma_cases.kind == "at limits"]
    near = puma_cases.q[puma_cases.kind == "near limits"]
    assert len(at) == 12 and len(near) == 12
    j = np.repeat(np.arange(6), 2)
    rows = np.arange(12)
    bound = np.where(rows % 2 == 1, puma.upper[j], puma.lower[j])
    assert np.array_equal(at[rows, j], bound)
    assert np.allclose(np.abs(near[rows, j] - bound), LIMIT_NEAR, rtol=1e-6)


def test_unreachable_poses_are_confirmed_by_the_reference(puma, puma_cases):
    c = puma_cases
    far = c.kind == "beyond reach"
    assert far.sum() == 4 and not c.reachable[far].any()
    assert np.isnan(c.q[far]).all() and (c.signs[far] == "").all()
    assert not solve(puma, c.T[far]).reachable.any()


def test_orientations_an_arm_cannot_take():
    rows = [dict(r) for r in PUMA_ROWS]
    rows[4]["alpha"] = -45  # a spherical wrist with a 45 deg twist cannot point everywhere
    robot = _robot(rows)
    c = build_cases(robot, 3, seed=0)
    turned = c.kind == "orientation unreachable"
    assert turned.sum() == 3
    assert not solve(robot, c.T[turned]).reachable.any()
    # Not beyond reach: their wrist centres lie inside the arm's reach bound.
    from ikcheck.verification.sampling import _max_reach, wrist_centre

    W = wrist_centre(robot, c.T[turned])
    assert (np.linalg.norm(W, axis=1) < _max_reach(robot)).all()


def test_every_reachable_case_pose_is_the_fk_of_its_joint_vector(puma, puma_cases):
    c = puma_cases
    assert np.array_equal(fk(puma, c.q[c.reachable]), c.T[c.reachable])


STANFORD_ROWS = [
    {"a": 0, "alpha": -90, "d": 0.412, "limits": [-170, 170]},
    {"a": 0, "alpha": 90, "d": 0.154, "limits": [-170, 170]},
    {"type": "prismatic", "theta": -90, "limits": [0.2, 0.9]},
    {"a": 0, "alpha": -90, "d": 0, "limits": [-170, 170]},
    {"a": 0, "alpha": 90, "d": 0, "limits": [-170, 170]},
    {"a": 0, "alpha": 0, "d": 0.263, "limits": [-170, 170]},
]


def test_a_prismatic_joint_is_signed_by_its_value_and_slides_without_bound():
    robot = _robot(STANFORD_ROWS, "Stanford-like")
    c = build_cases(robot, 2, seed=0)
    assert len(c.allowed) == 32 and all(s[2] == "+" for s in c.allowed)
    q3 = c.q[c.reachable, 2]
    assert (q3 >= 0.2).all() and (q3 <= 0.9).all()
    # Ignoring its limits the slide reaches any distance: no pose is beyond reach.
    assert not (c.kind == "beyond reach").any()


def test_the_samples_help_names_the_boundary_factor():
    from ikcheck.verification.options import OPTIONS

    assert f"gets {BOUNDARY_FACTOR} x as many" in OPTIONS["samples"].help
