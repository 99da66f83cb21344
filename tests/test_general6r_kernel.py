"""The general 6R solver's per-candidate arithmetic in C (``_kernel.c``'s ``g6r_*``) gives
the numpy reference's bits (``solver/general_rows.py``): stage by stage on random and
degenerate inputs (zero pivots, NaN, signed zeros), and whole ``solve_general`` results,
every byte, on thousands of poses of the 16-solution arm, random arms, fold, singular
and half-angle-blind-spot poses and the perturbed path of degenerate arms. The kernel's
own eigenvalue routine gives LAPACK's eigenvalues to rounding, and with it
``solve_general`` gives the same count on every pose as with LAPACK's.

Skipped when the extension is not built (no compiler at install time), unless
``IKCHECK_REQUIRE_KERNEL=1`` (``.ci/run`` sets it where a compiler exists).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from types import SimpleNamespace

import numpy as np
import pytest
from test_general6r import ROBOT16, _fold_point, _random_robot

from ikcheck.model.kinematics import fk
from ikcheck.model.robot import load_robot
from ikcheck.solver import general, general_rows, kernel
from ikcheck.solver.limits import wrap_angle

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from general6r_completeness import random_arm  # noqa: E402

REQUIRED = os.environ.get("IKCHECK_REQUIRE_KERNEL") == "1"
pytestmark = pytest.mark.skipif(
    not general_rows.BUILT and not REQUIRED,
    reason="the compiled kernel (ikcheck/solver/_kernel.c) is not built: no C compiler or "
    "Python headers at install time (pip install -e . builds it in place)",
)
C, PY = general_rows.KERNEL, general_rows.NUMPY


def _same(a, b):
    """The same bits: equal values, NaN where NaN, the same sign of every zero."""
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape and a.dtype == b.dtype
    nan = np.isnan(a)
    np.testing.assert_array_equal(nan, np.isnan(b))
    np.testing.assert_array_equal(a[~nan], b[~nan])
    np.testing.assert_array_equal(np.signbit(a[~nan]), np.signbit(b[~nan]))


def test_the_stages_are_built_where_required():
    assert general_rows.BUILT


def test_null_vectors_and_ratios():
    rng = np.random.default_rng(1)
    N, M = 40, 600
    E = rng.normal(size=(3, N, 6, 12))
    E[:, 3] = 0.0  # M(z) = 0, no shift: the elimination's zero pivot (NaN)
    E[1, 4, 2, 5] = np.nan
    E[:, 5, :, 7] = 0.0  # a zero column: a zero pivot at step 7 or later
    E[:, 6, 2] = E[:, 6, 1]  # two equal rows
    n = rng.integers(0, N, M)
    n[:5] = [3, 4, 5, 6, 3]
    z = rng.normal(size=M) * 10.0 ** rng.integers(-3, 3, M)
    z[5:8] = [0.0, -0.0, 1e-300]
    flipped = rng.random(M) < 0.3
    v = C.null_vectors(E, n, z, flipped)
    _same(v, PY.null_vectors(E, n, z, flipped))
    finite = np.isfinite(v).all(1)
    assert not finite[np.isin(n, [3, 4])].any() and finite[~np.isin(n, [3, 4, 5, 6])].all()
    v[:3] = 0.0
    v[3, 1:] = 0.0
    v[4] = -0.0
    _same(C.ratios(v), PY.ratios(v))


def test_back_substitution_stages():
    rng = np.random.default_rng(2)
    N, M = 30, 500
    n = rng.integers(0, N, M)
    q = rng.uniform(-4, 4, (M, 5))
    c, s = np.cos(q), np.sin(q)
    c[:3], s[3:6] = 0.0, -0.0
    P27, Q0, pinv = rng.normal(size=(27, 14)), rng.normal(size=(N, 14)), rng.normal(size=(N, 4, 14))
    _same(C.m12(c[:, :3], s[:, :3], P27, Q0, pinv, n), PY.m12(c[:, :3], s[:, :3], P27, Q0, pinv, n))
    ca, sa, h0 = rng.normal(size=5), rng.normal(size=5), rng.normal(size=(N, 3))
    ca[2], sa[1] = 0.0, -0.0
    _same(C.th6_axis(c, s, ca, sa, h0, n), PY.th6_axis(c, s, ca, sa, h0, n))


@pytest.mark.parametrize("name", ["general6r_16", "puma560", "ur5", "kuka_kr6", "random"])
def test_frames_and_newton_steps(name):
    robot = _random_robot(3) if name == "random" else load_robot(ROBOT16 if name == "general6r_16" else name)
    program = general.general_model(robot).program
    rng = np.random.default_rng(3)
    m, n = 700, 300
    q = rng.uniform(-np.pi, np.pi, (m, 6))
    q[:50] = np.round(q[:50] * 2 / np.pi) * np.pi / 2  # exact zeros of cos or sin (near)
    Tc = general._columns(fk(robot, rng.uniform(-np.pi, np.pi, (n, 6))))
    rows = rng.integers(0, n, m)
    qt = np.ascontiguousarray(q.T)
    c, s = np.cos(qt), np.sin(qt)
    G, R = C.frames(program, c, s, Tc, rows)
    Gp, Rp = PY.frames(program, c, s, Tc, rows)
    _same(G, Gp)
    _same(R, Rp)
    angle = np.arctan2(R[6], R[7])
    R[:, :20] = 0.0  # at the pose: the damping 1e-15 only
    R[:6, 20:25] = 1e-200
    some = np.flatnonzero(rng.random(m) < 0.7)
    _same(C.newton_step(G, R, angle, some), PY.newton_step(G, R, angle, some))


def test_stages_refuse_bad_shapes_and_indices():
    rng = np.random.default_rng(4)
    E = rng.normal(size=(3, 5, 6, 12))
    with pytest.raises(ValueError, match="out of range"):
        C.null_vectors(E, np.array([0, 5]), np.ones(2), np.zeros(2, bool))
    with pytest.raises(ValueError, match="out of range"):
        C.null_vectors(E, np.array([-1]), np.ones(1), np.zeros(1, bool))
    with pytest.raises(ValueError, match="shapes"):
        C.null_vectors(E[:, :, :5], np.array([0]), np.ones(1), np.zeros(1, bool))
    with pytest.raises(ValueError, match="out of range"):
        C.m12(np.ones((1, 3)), np.ones((1, 3)), np.ones((27, 14)), np.ones((2, 14)),
              np.ones((2, 4, 14)), np.array([2]))  # fmt: skip
    program = general.general_model(load_robot("puma560")).program
    c = np.ones((6, 3))
    with pytest.raises(ValueError, match="out of range"):
        C.frames(program, c, c, np.ones((4, 3, 2)), np.array([0, 1, 2]))
    G, R = C.frames(program, c, c, np.ones((4, 3, 3)), np.array([0, 1, 2]))
    with pytest.raises(ValueError, match="out of range"):
        C.newton_step(G, R, np.ones(3), np.array([3]))
    with pytest.raises(ValueError, match="shapes"):
        C.newton_step(G, R, np.ones(2), np.array([0]))
    with pytest.raises(ValueError, match="kind"):
        kernel._kernel.g6r_ratios(np.ones((2, 12), np.float32), np.empty((2, 2, 2)))


def _solved(robot, T, stages):
    """solve_general's (q, valid) with ``stages`` for general_rows' arithmetic."""
    chosen = general_rows.stages
    general_rows.stages = lambda: stages
    try:
        return general.solve_general(robot, T)
    finally:
        general_rows.stages = chosen


#: The numpy stages with the kernel's root finding (its polynomial, companion matrices and
#: eigenvalues): the C stages' bits.
PY_C_EIGVALS = SimpleNamespace(
    **{**vars(PY), "eigvals": C.eigvals, "companion": C.companion, "pencil": C.pencil}
)


def _pose_sets():
    r16 = load_robot(ROBOT16)
    rng = np.random.default_rng(11)
    special = rng.uniform(-np.pi, np.pi, (100, 6))
    special[:50, 2] = np.pi
    special[50:, 4] = 0.0
    folds = []
    for seed in (1, 2, 3):
        qf, k = _fold_point(r16, seed)
        folds += [qf + s * k for s in (0.0, 1e-9, 1e-7, 1e-5, 1e-3, -1e-5)]
    return [
        ("general6r_16", r16, np.concatenate([rng.uniform(-np.pi, np.pi, (2000, 6)), special, folds])),
        ("random_arm0", random_arm(0), rng.uniform(-np.pi, np.pi, (800, 6))),
        ("random_arm1", random_arm(1), np.concatenate([
            rng.uniform(-np.pi, np.pi, (800, 6)),
            # the singular Newton matrix of test_general6r (the least-squares step)
            [[1.18833180004094, -1.989715163279901, -0.2943940942794412, -1.2266115122869985,
              -2.3800344005950675, 1.4653182382145538]],
        ])),  # fmt: skip
        ("random_robot0", _random_robot(0), rng.uniform(-np.pi, np.pi, (800, 6))),
        ("puma560", load_robot("puma560"), rng.uniform(-np.pi, np.pi, (60, 6))),
        ("ur5", load_robot("ur5"), rng.uniform(-np.pi, np.pi, (60, 6))),
    ]


@pytest.mark.parametrize("case", _pose_sets(), ids=lambda c: c[0])
def test_solve_general_same_bytes_with_and_without_the_kernel(case):
    """The C stages give the numpy stages' bytes; with LAPACK's eigenvalues instead of the
    kernel's (the path without the kernel) the same count on every pose, each solution
    within 1e-9 rad of one of the other path's (near-singular solutions differ by up to
    ~4e-11, as LAPACK's own under another BLAS kernel; fold twins by up to ~3e-7)."""
    _, robot, q0 = case
    T = fk(robot, q0)
    q_c, valid_c = _solved(robot, T, C)
    q_py, valid_py = _solved(robot, T, PY_C_EIGVALS)
    assert valid_c.any(1).mean() > 0.9
    assert q_c.tobytes() == q_py.tobytes()
    assert valid_c.tobytes() == valid_py.tobytes()
    q_l, valid_l = _solved(robot, T, PY)
    np.testing.assert_array_equal(valid_c.sum(1), valid_l.sum(1))
    for i in np.flatnonzero(valid_c.any(1)):  # as sets: equal q1 may come in either order
        a, b = q_c[i][valid_c[i]], q_l[i][valid_l[i]]
        d = np.abs(wrap_angle(a[:, None] - b[None])).max(-1)
        assert d.min(1).max() < (1e-6 if case[0] == "general6r_16" and i >= 2100 else 1e-9)


def _matched(a, b):
    """The largest distance from an eigenvalue of a row of ``a`` to the nearest of ``b``'s
    row, relative to 1 + |value|: (N,)."""
    return (np.abs(a[:, :, None] - b[:, None, :]).min(-1) / (1 + np.abs(a))).max(-1)


def test_the_polynomial_is_numpys_to_rounding():
    """The kernel's pencil (Householder QR, R^-1, the left null space, E and C, the
    pseudo-inverse rows) against general._pencil's numpy code (LAPACK's QR and inverse):
    the same matrices to rounding, on random poses of both eliminations, a Q whose
    non-constant columns are rank-deficient (rank ratio 0, as numpy's) and one whose
    first column is already reduced (a reflector of zero length)."""
    robot = load_robot(ROBOT16)
    model = general.general_model(robot)
    T = fk(robot, np.random.default_rng(16).uniform(-np.pi, np.pi, (400, 6)))
    for el in (model.main, model.retry):
        H = general._chain_h(el, T)
        Q = general._rhs_coefficients(el.nodes, H)
        Q[0, :, 4] = 0.0  # rank 7
        Q[1, 1:, 1] = 0.0  # column 1 below its first entry already zero
        ours = C.pencil(Q, el.PW, el.const)
        with np.errstate(divide="ignore", invalid="ignore"):
            theirs = general._pencil_of(el, Q)
        assert ours[2][0] < 1e-15 and theirs[2][0] < 1e-15
        rows = np.arange(1, 400)
        np.testing.assert_allclose(ours[2][rows], theirs[2][rows], rtol=1e-9)
        # the null space's basis is LAPACK's up to rounding: E, C and pinv entry by entry
        for got, want in ((ours[0], theirs[0]), (ours[1], theirs[1]), (ours[3], theirs[3][0])):
            got, want = got[..., rows, :, :], want[..., rows, :, :]
            assert np.abs(got - want).max() < 1e-12 * np.abs(want).max()


def test_companion_matrices_are_numpys_to_rounding():
    """The kernel's deflated companion (Gauss-Jordan inverse, plain products) against
    general._companion's numpy code (LAPACK's inverse, BLAS's products): the same choice
    of C2 or C0 on every pose, the condition estimates and entries to rounding, exactly
    singular leading coefficients as inf."""
    robot = load_robot(ROBOT16)
    model = general.general_model(robot)
    T = fk(robot, np.random.default_rng(14).uniform(-np.pi, np.pi, (600, 6)))
    for el in (model.main, model.retry):
        C3, *_ = general._pencil(el, general._chain_h(el, T))
        C3[:, :3, :, 0] = 0.0  # pose 0: C2 and C0 singular; 1: only C2; 2: C2 ill-conditioned
        C3[0, 1:3, :, 0] = 1.0
        C3[2, 2, :, 0] = 1e-9
        ours = C.companion(C3, el.deflate, general.COND_PICK)
        theirs = _numpy_companion(C3, el.deflate)
        np.testing.assert_array_equal(ours[1], theirs[1])
        assert theirs[1].sum() >= 3 and ours[1][1] and ours[1][2]
        assert np.isinf(ours[2][0]) and np.isinf(theirs[2][0])
        good = np.isfinite(theirs[2])
        np.testing.assert_array_equal(np.isfinite(ours[2]), good)
        assert np.abs(ours[2][good] / theirs[2][good] - 1).max() < 1e-12
        scale = np.abs(theirs[0][good]).max((1, 2))[:, None, None]
        assert (np.abs(ours[0][good] - theirs[0][good]) / scale).max() < 1e-12


def _numpy_companion(C3, deflate):
    chosen = general_rows.stages
    general_rows.stages = lambda: PY
    try:
        with np.errstate(invalid="ignore"):  # inf * 0 in the singular rows' products
            return general._companion(C3, deflate)
    finally:
        general_rows.stages = chosen


def test_eigenvalues_are_lapacks_to_rounding():
    robot = load_robot(ROBOT16)
    model = general.general_model(robot)
    T = fk(robot, np.random.default_rng(12).uniform(-np.pi, np.pi, (300, 6)))
    for el in (model.main, model.retry):
        C3, *_ = general._pencil(el, general._chain_h(el, T))
        K = general._companion(C3, el.deflate)[0]
        ours, lapack = C.eigvals(K), np.linalg.eigvals(K)
        assert _matched(ours, lapack).max() < 1e-11 and _matched(lapack, ours).max() < 1e-11
        np.testing.assert_array_equal((ours.imag == 0).sum(1), (lapack.imag == 0).sum(1))
    rng = np.random.default_rng(13)
    A = rng.normal(size=(400, 16, 16))
    A[:100] *= 10.0 ** rng.integers(-6, 7, (100, 16, 1))  # badly scaled rows: balancing
    A[100:150] = np.triu(A[100:150])  # already triangular: real, the diagonal
    A[150] = 0.0
    A[151] = np.diag(np.arange(16.0))[::-1]  # a permutation-like (anti-diagonal) matrix
    A[152:160, :, :8] = 0.0  # a zero block: a zero eigenvalue of multiplicity 8
    ours, lapack = C.eigvals(A), np.linalg.eigvals(A)
    assert _matched(ours, lapack).max() < 1e-9 and _matched(lapack, ours).max() < 1e-9
    np.testing.assert_array_equal(np.sort(ours[100:150].real), np.sort(np.diagonal(A[100:150], 0, 1, 2)))
    assert (ours[150] == 0).all()
    for n in (24, 5, 2, 1):  # other sizes (24: the companion without the deflation)
        B = rng.normal(size=(20, n, n))
        assert _matched(C.eigvals(B), np.linalg.eigvals(B)).max() < 1e-10
    # a matrix it cannot finish is reported (the caller then takes LAPACK's)
    B = rng.normal(size=(3, 16, 16))
    B[1, 3, 4] = np.nan
    wr, wi, ok = np.empty((3, 16)), np.empty((3, 16)), np.empty(3, np.uint8)
    kernel._kernel.g6r_eigvals(B, wr, wi, ok)
    assert ok.tolist() == [1, 0, 1]
