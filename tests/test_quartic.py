"""The quartic path of the reference IK (general spherical-wrist arms, ``arm._solve_general``).

* ``quartic.quartic_roots`` finds every root of quartics with known roots: simple, complex
  pairs, double (the workspace boundary), spread over six orders of magnitude.
* The trigonometric quartic: its coefficients equal the eliminant f evaluated directly,
  and roots at q3 = pi or at a sample angle (where t = tan(...) is infinite) are found.
* The closed form and the companion-matrix eigenvalues list the same candidates on
  random wrist centres of several arms (bundled and random D-H tables, R-R-R and R-R-P).
* Whole solutions against an independent numerical IK and, where installed, EAIK and
  ik-geo, on random and near-singular poses of those arms.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import EXACT_M, EXACT_RAD, PEER_MODULES, peer_adapter, peer_exact, wrap
from numeric_ik import numeric_solutions

from ikcheck.model.kinematics import fk, pose_error
from ikcheck.model.robot import load_robot, robot_from_dict
from ikcheck.solver import arm
from ikcheck.solver.quartic import quartic_roots
from ikcheck.solver.reference import _model, solve
from ikcheck.verification.sampling import build_cases


def _random_arm(seed: int, prismatic3: bool = False, wrist=(90, -90)):
    """A general spherical-wrist arm from a random D-H table (skew, non-orthogonal axes)."""
    rng = np.random.default_rng(1000 + seed)
    joints = []
    for k in range(3):
        a = float(np.round(rng.uniform(0.05, 0.6), 3))
        alpha = float(np.round(rng.uniform(-170, 170), 1))
        d = float(np.round(rng.uniform(-0.3, 0.5), 3))
        if k == 2 and prismatic3:
            theta = float(np.round(rng.uniform(-90, 90), 1))
            joints.append(
                {
                    "type": "prismatic",
                    "a": a,
                    "alpha": alpha,
                    "theta": theta,
                    "d": 0,
                    "limits": [0.2, 1.0],
                }
            )
        else:
            joints.append({"a": a, "alpha": alpha, "d": d, "limits": [-180, 180]})
    joints += [
        {
            "a": 0,
            "alpha": wrist[0],
            "d": float(np.round(rng.uniform(0.2, 0.6), 3)),
            "limits": [-270, 270],
        },
        {"a": 0, "alpha": wrist[1], "d": 0, "limits": [-125, 125]},
        {"a": 0, "alpha": 0, "d": 0.1, "limits": [-270, 270]},
    ]
    units = {"length": "m", "angle": "deg"}
    return robot_from_dict({"name": f"random {seed}", "units": units, "joints": joints})


ARMS = {
    "general6r": lambda: load_robot("general6r"),
    "random0": lambda: _random_arm(0),
    "random1": lambda: _random_arm(1),
    "skew_wrist": lambda: _random_arm(7, wrist=(60, -80)),
    "slide": lambda: _random_arm(11, prismatic3=True),
}


@pytest.fixture(scope="module", params=sorted(ARMS))
def robot(request):
    r = ARMS[request.param]()
    assert _model(r).arm.case == "general" and _model(r).fast is None
    return r


# ---------------------------------------------------------------- quartic_roots


def _coefficients(roots: np.ndarray, rng) -> np.ndarray:
    """Real coefficients (N, 5), highest first, of quartics with these roots (N, 4),
    times a random factor."""
    coef = np.array([np.real(np.poly(r)) for r in roots])
    return coef * rng.uniform(0.1, 10.0, (len(roots), 1))


def _worst_miss(roots: np.ndarray, coef: np.ndarray) -> np.ndarray:
    """(N,) the largest distance of a true root from the nearest root found."""
    re, im, residual = quartic_roots(*coef.T)
    assert (residual < 1e-13).all()
    found = re + 1j * im
    return np.abs(found[:, :, None] - roots[:, None, :]).min(1).max(1)


def test_quartic_roots_simple_and_complex():
    rng = np.random.default_rng(0)
    N = 4000
    real = rng.normal(size=(N, 4))
    pair = rng.normal(size=(N, 1)) + 1j * rng.uniform(0.1, 2, (N, 1))
    pairs = rng.normal(size=(N, 2)) + 1j * rng.uniform(0.1, 2, (N, 2))
    spread = np.concatenate([rng.normal(size=(N, 1)) * 1e3, rng.normal(size=(N, 3)) * 1e-3], 1)
    cases = {
        "four real": real + 0j,
        "pair and two real": np.concatenate([pair, pair.conj(), rng.normal(size=(N, 2))], 1),
        "two pairs": np.concatenate([pairs, pairs.conj()], 1),
    }
    for name, roots in cases.items():
        # well separated: keep the rows whose roots are 1e-2 apart (relative)
        gap = np.abs(roots[:, :, None] - roots[:, None, :]) + np.eye(4) * 1e9
        size = np.abs(roots).max(1)
        ok = gap.min((1, 2)) > 1e-2 * size
        miss = _worst_miss(roots[ok], _coefficients(roots[ok], rng))
        assert (miss <= 1e-9 * size[ok]).all(), name
    # one root 1e3, three 1e-3: the small ones still to ~1e-12 relative to the large one
    assert (_worst_miss(spread + 0j, _coefficients(spread + 0j, rng)) <= 1e-8).all()
    # real roots come out exactly real
    re, im, _ = quartic_roots(*_coefficients(real + 0j, rng).T)
    gap = np.abs(real[:, :, None] - real[:, None, :]) + np.eye(4)
    assert (im[gap.min((1, 2)) > 1e-3] == 0).all()


def test_quartic_roots_double_root_is_never_lost():
    """A double root (two branches meeting: the workspace boundary) comes out as two
    roots within sqrt-of-rounding of it, real or a near-real pair, whether it is the
    smallest, a middle or the largest root."""
    rng = np.random.default_rng(1)
    s = np.sort(rng.normal(size=(6000, 3)), 1)
    s = s[np.diff(s, axis=1).min(1) > 0.1]  # the double root isolated from the others
    for k in range(3):
        roots = s[:, [0, 0, 1, 2] if k == 0 else [0, 1, 1, 2] if k == 1 else [0, 1, 2, 2]]
        re, im, _ = quartic_roots(*_coefficients(roots + 0j, rng).T)
        double = s[:, k, None]
        near = np.abs(re + 1j * im - double) < 1e-6 * (1 + np.abs(double))
        assert (near.sum(1) == 2).all(), k


def test_quartic_roots_zero_and_scaled():
    """x^4 = 0 (every coefficient but the first zero) and huge / tiny coefficients."""
    re, im, _ = quartic_roots(np.array([2.0]), *np.zeros((4, 1)))
    assert (re == 0).all() and (im == 0).all()
    rng = np.random.default_rng(2)
    roots = rng.normal(size=(200, 4)) + 0j
    for factor in (1e-150, 1e150):
        coef = _coefficients(roots, rng) * factor
        assert (_worst_miss(roots, coef) < 1e-6).all()


# ---------------------------------------------------------------- the trigonometric quartic


def _wrist_points(robot, n: int, seed: int = 0) -> np.ndarray:
    """W (n, 3) in the solver's frame (B, axis-1 shift) for random joint vectors."""
    rng = np.random.default_rng(seed)
    lo, hi = np.clip(robot.lower, -np.pi, np.pi), np.clip(robot.upper, -np.pi, np.pi)
    T = fk(robot, lo + (hi - lo) * rng.random((n, robot.n)))
    m = _model(robot)
    B = robot.chain[0]
    W = T[:, :3, :3] @ m.w_tcp + T[:, :3, 3]
    return (W - B[:3, 3]) @ B[:3, :3] - np.array([0.0, 0.0, m.arm.h])


def test_trig_coefficients_are_the_eliminant(robot):
    m = _model(robot).arm
    if m.prismatic3:
        pytest.skip("a sliding joint 3: f is fitted as an ordinary quartic")
    rng = np.random.default_rng(3)
    p = _wrist_points(robot, 500) + rng.normal(scale=0.5, size=(500, 3))
    q3 = rng.uniform(-np.pi, np.pi, 500)
    A0, A1, B1, A2, B2 = arm._trig_coefficients(m, p)
    f = A0 + A1 * np.cos(q3) + B1 * np.sin(q3) + A2 * np.cos(2 * q3) + B2 * np.sin(2 * q3)
    direct = arm._pieper_f(m, p, q3)
    assert np.abs(f - direct).max() <= 1e-12 * np.abs(direct).max()


def _trig_from_roots(x: np.ndarray) -> tuple:
    """Coefficients (A0, A1, B1, A2, B2) of prod_k sin((q - x_k) / 2), x (N, 4) rad."""
    th = 2 * np.pi * np.arange(5) / 5
    vals = np.prod(np.sin((th[None, :, None] - x[:, None, :]) / 2), axis=-1)  # (N, 5)
    c = vals @ np.exp(-1j * np.outer(th, np.arange(3))) / 5  # c_0, c_1, c_2
    return c[:, 0].real, 2 * c[:, 1].real, -2 * c[:, 1].imag, 2 * c[:, 2].real, -2 * c[:, 2].imag


def test_trig_roots_at_pi_and_at_the_sample_angles():
    """Roots where t = tan((q3 - phi) / 2) would be infinite for a fixed phi: q3 = pi and
    every sample angle, alone and as a double root; a root-free f; f identically 0."""
    samples = 2 * np.pi * np.arange(5) / 5
    special = np.concatenate([[np.pi, -np.pi], samples, samples - np.pi])
    rng = np.random.default_rng(4)
    rows = []
    for s in special:
        rows.append([s, 0.3, -1.1, 2.0])
        rows.append([s, s, -1.1, 2.0])  # double
        rows.append(np.concatenate([[s], rng.uniform(-np.pi, np.pi, 3)]))
    x = np.array(rows)
    coef = _trig_from_roots(x)
    q3, cand, near_double = arm._trig_roots4(coef)
    q3, _, _ = arm._newton_trig(coef, q3)
    for i in range(len(x)):
        for root in x[i]:
            d = np.abs(wrap(q3[i] - root))
            tol = 1e-6 if near_double[i] else 1e-9  # the arm polish takes it from there
            assert (cand[i] & (d < tol)).any(), (x[i], q3[i], cand[i])
    # no real root: f = 2 + cos 2q > 0
    one = np.ones(1)
    _, cand, _ = arm._trig_roots4((2 * one, 0 * one, 0 * one, one, 0 * one))
    assert not cand.any()
    # f identically 0 (no isolated root): no candidate, no error
    _, cand, _ = arm._trig_roots4(tuple(np.zeros(1) for _ in range(5)))
    assert not cand.any()


def test_closed_form_and_eigenvalues_list_the_same_roots(robot):
    """On random wrist centres, in and out of reach: the same candidate roots (after the
    polish), and the near-double poses that go to the eigenvalues are rare."""
    m = _model(robot).arm
    rng = np.random.default_rng(5)
    p = _wrist_points(robot, 20000)
    p[10000:] *= rng.uniform(0.5, 1.5, (10000, 1))  # some out of reach, some closer in
    q, cand, _, _, _ = arm._solve_general(m, p)
    q3_eig, cand_eig = arm._eig_roots(m, p)
    assert (cand.sum(1) == cand_eig.sum(1)).all()
    d = np.abs(wrap(q[:, :, 2][:, :, None] - q3_eig[:, None, :]))
    if m.prismatic3:
        d = np.abs(q[:, :, 2][:, :, None] - q3_eig[:, None, :])
    match = (d < 1e-7) & cand[:, :, None] & cand_eig[:, None, :]
    assert (match.any(2) == cand).all()
    if m.prismatic3:
        trig_hard = arm._near_double(
            *(lambda r: (r[0] / m.scale, r[0], r[1], None, r[2]))(
                arm.quartic_roots(*arm._poly_coefficients(m, p).T)
            )
        )
    else:
        trig_hard = arm._trig_roots4(arm._trig_coefficients(m, p))[2]
    assert trig_hard.mean() < 0.01


# ---------------------------------------------------------------- whole solutions


def _exact(robot, T, sol):
    dt, dr = pose_error(
        np.repeat(T, sol.q.shape[1], 0), fk(robot, np.nan_to_num(sol.q).reshape(-1, robot.n))
    )
    dt, dr = dt.reshape(sol.valid.shape), dr.reshape(sol.valid.shape)
    return (dt[sol.valid] <= EXACT_M).all() and (dr[sol.valid] <= EXACT_RAD).all()


def _contains(sol_q, valid, others, tol) -> np.ndarray:
    """(k,) each joint vector of ``others`` (k, n) is within ``tol`` of a valid one."""
    if len(others) == 0:
        return np.zeros(0, bool)
    d = np.abs(wrap(others[:, None, :] - sol_q[None, valid, :])).max(-1)
    return (d <= tol).any(1)


def _poses(robot, random: int, seed: int) -> np.ndarray:
    """Random poses, then the verify sampler's near-boundary ones (the arm 1e-6 rad off
    stretched / folded: two close, distinct solutions), whose solutions a numerical IK
    can pin down too (near the wrist or shoulder singularity it cannot: there q4 - q6 or
    q1 moves 1e-4 rad for 1e-10 of pose error)."""
    rng = np.random.default_rng(seed)
    lo, hi = np.clip(robot.lower, -np.pi, np.pi), np.clip(robot.upper, -np.pi, np.pi)
    T = fk(robot, lo + (hi - lo) * rng.random((random, robot.n)))
    cases = build_cases(robot, samples=3, seed=seed)
    near = cases.T[(cases.kind == "boundary 1e-6") & cases.reachable]
    return np.concatenate([T, near])


def test_solutions_against_a_numerical_ik(robot):
    """Every solution a damped-Newton IK from 256 random starts converges to is among
    ikcheck's, and every ikcheck solution is exact."""
    T = _poses(robot, random=6, seed=6)
    sol = solve(robot, T)
    assert _exact(robot, T, sol)
    found = numeric_solutions(robot, T, starts=256, iterations=60, seed=6)
    for i, qs in enumerate(found):
        inside = _contains(sol.q[i], sol.valid[i], qs, 1e-5)
        assert inside.all(), (i, qs[~inside])


@pytest.mark.parametrize("peer", sorted(PEER_MODULES))
def test_solutions_against_the_peers(robot, peer):
    """EAIK and ik-geo (where installed) on random and near-singular poses: their exact
    solutions are ikcheck's, and ikcheck lists no more than they do on random poses."""
    adapter = peer_adapter(peer, robot)
    random = 400
    T = _poses(robot, random=random, seed=7)
    sol = solve(robot, T)
    assert _exact(robot, T, sol)
    found = peer_exact(robot, adapter, T, 1e-6)
    for i, theirs in enumerate(found):
        assert _contains(sol.q[i], sol.valid[i], theirs, 1e-5).all(), i
        if i < random:  # generic poses: the same number of distinct solutions
            distinct = [
                q
                for k, q in enumerate(theirs)
                if not _contains(theirs[:k], np.ones(k, bool), q[None], 1e-5).any()
            ]
            assert len(distinct) == sol.valid[i].sum(), i
