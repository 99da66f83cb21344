"""Every inverse-kinematics solution of a general 6R arm, batched: an eigenvalue method.

The method is Raghavan and Roth's elimination (Raghavan & Roth, "Inverse kinematics of
the general 6R manipulator and related linkages", ASME J. Mech. Des. 115, 1993) in the
eigenvalue form of Manocha and Canny ("Efficient inverse kinematics for general 6R
manipulators", IEEE T-RA 10(5), 1994), written from the papers' description:

1. The canonical chain ``T = B Rz(q1) L1 ... Rz(q6) L6`` is rewritten as a D-H chain
   ``H = A1 ... A5 Rz(th6)`` with ``A_i = Rz(th_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``,
   ``th_i = q_i + theta_i`` (``_dh_chain``), ``H = B^-1 T tool^-1``.
2. ``A3 A4 A5 = A2^-1 A1^-1 H Rz(-th6)``: the third and fourth columns (``l``, ``p``) of
   both sides do not depend on th6. With ``p.p``, ``p.l``, ``p x l`` and
   ``(p.p) l - 2 (p.l) p`` they give 14 scalar equations, each side keeping its
   multilinear form: ``P(th3) m45 = Q m12``, ``m45`` the 9 products of (1, c4, s4) and
   (1, c5, s5), ``m12`` those of (1, c1, s1) and (1, c2, s2). ``P`` depends on the robot
   only (fitted once, exactly: ``_lhs_coefficients``), ``Q`` on the pose (interpolated
   at 9 nodes, exactly: ``_rhs_coefficients``).
3. The 8 non-constant ``m12`` are eliminated with the left null space of ``Q`` (14 x 8,
   rank 8 for a general arm): 6 equations in th3, th4, th5. Half-angle tangents
   ``x_i = tan((th_i - phi_i) / 2)`` (``phi_i`` fixed offsets that move the blind spot
   of the tangent away from th = pi) make them polynomial; the 6 equations and the same
   times ``x4`` are 12 linear equations in the 12 monomials ``x4^i x5^j`` (i <= 3,
   j <= 2): ``(C2 x3^2 + C1 x3 + C0) v = 0``, a 12 x 12 quadratic matrix polynomial.
4. The polynomial has degree 24 in x3, of which 8 roots are the spurious ``x3 = +-i``
   (at most 16 real solutions). Their eigenvectors in the 24 x 24 companion matrix span
   a subspace that depends on the robot only (``_deflation``), so the companion is
   projected once per pose onto its complement: a 16 x 16 matrix whose eigenvalues are
   the other 16 roots (``_companion``; ``np.linalg.eigvals``, stacked over the poses,
   in blocks of ``BLOCK``, or the compiled kernel's routine: ``general_rows``). The null vector of the 12 x 12 polynomial at a root (one
   inverse-iteration solve) gives ``v``, hence th4 and th5; the ``m12`` least-squares
   solution gives th1 and th2, and ``A1 ... A5`` gives th6.
5. Every candidate gets damped Newton steps on the full forward kinematics
   (``_polish``) and is kept when it reaches the pose within ``ACCEPT_TRANSLATION`` /
   ``ACCEPT_ROTATION``; one that is still moving or above rounding level is settled
   first (``_settle``: a double root's linearly converging copies end at the root);
   candidates equal within ``DUPLICATE_TOL`` (modulo 2 pi) are one.

Every product over the poses is stacked (one small product per row): a pose's result
does not depend on its batch, to the bit.

Both the chain and its reverse (``T^-1``, joints 6 ... 1) are tried for each robot, and
the better conditioned elimination is used (``general_model``). Rows whose elimination
is not trusted (``_eliminate``: ``Q`` near rank-deficient, the inverted companion
coefficient ill-conditioned, a conjugate pair at rounding distance from the real axis;
``solve_general``: a clearly real root that does not polish to a solution, two real
roots closer than ``ROOT_GAP`` whose seeds merged into one solution, an odd count) get
a second elimination with other
half-angle offsets and a many-start Levenberg-Marquardt search (``_many_start``), and
keep the union of the three.

Degenerate arms. For some arms the elimination degenerates for every pose (``Q`` of
rank < 8, or the 12 x 12 polynomial singular for all x3): spherical wrists (PUMA,
configs/general6r.yaml) and three parallel axes (UR) among them. There
(``GeneralModel.exact`` False) two eliminations run on copies of the arm whose D-H
parameters are moved by ``PERTURBATION``; each isolated solution of the arm is the
limit of a real solution of the perturbed arm, close enough to be a Newton seed, and
the union of both copies' polished solutions is returned. Near a fold the perturbation
can make two real twins a complex pair instead: a pair within ``TWIN_TOL`` of the real
axis seeds both (at re +- im). Poses where the copies
disagree, or none is found, get the many-start search. A solution family (e.g. the
UR's or the PUMA's wrist singularity q5 = 0, where only q4 + q6 is fixed) is not
isolated: it yields whichever members the seeds converge to (merged to within
``DUPLICATE_TOL``), without a flag; the closed-form solvers are the reference there.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..errors import IkcheckError
from ..model import products
from ..model.angles import TWO_PI
from ..model.chain_program import ChainProgram, chain_program
from ..model.kinematics import (
    rot_x,
    rot_z,
    trans,
    transform_inverse,
)
from ..tolerances import DUPLICATE_TOL
from . import general_rows
from .limits import wrap_angle

__all__ = ["GeneralModel", "general_model", "solve_general"]

#: Every returned solution reaches the pose within these (m, rad).
ACCEPT_TRANSLATION = 1e-9
ACCEPT_ROTATION = 1e-9
#: Slots per pose: a 6R arm has at most 16 isolated solutions.
SLOTS = 16
#: An eigenvalue is a candidate when |imag| <= this * (1 + |value|): rounding turns a
#: near-double real root into a complex pair with imaginary parts ~ sqrt(eps) ~ 1e-8,
#: and Newton decides; clearly complex roots (most are >> 1e-3 off) are dropped here.
IMAG_TOL = 1e-3
#: On a perturbed copy of a degenerate arm (``GeneralModel.exact`` False), a conjugate
#: pair with |imag| <= this * (1 + |value|) also seeds two candidates (``_roots``):
#: the perturbation (``PERTURBATION``) turns real twins of a pose near a fold into such
#: pairs (Kinova's Jaco j2n6s300: both twins lost on 0.25-0.4 % of random poses before;
#: 0.5 and no bound at all find the same). Seeds that are no solution are dropped by
#: the polish.
TWIN_TOL = 0.5
#: A root this clearly real (|imag| <= ...) must polish to a solution; if not, the
#: row is suspect (its back-substitution or eigenvector was not accurate).
REAL_SURE = 1e-7
#: Two real roots closer than this (rad, in th3) may have mixed null vectors: the row
#: is suspect unless their seeds still end as distinct solutions.
ROOT_GAP = 1e-5
#: The matrix inverted for the companion form: above this condition estimate the row
#: is suspect (its eigenvalues lose more than ~6 digits).
COND_MAX = 1e10
#: The inverse of the Frobenius condition estimate of Q's 8 non-constant columns (at
#: most the 8th singular value relative to the largest, at least 1/8 of it): below
#: this, Q has rank < 8.
RANK_TOL = 1e-9
#: Newton iterations on every candidate (the eigen roots are ~1e-10 accurate or better;
#: quadratic convergence needs 2-3) and on the many-start search.
POLISH_ITERATIONS = 5
#: ... and on the seeds from a perturbed arm (~1e-4 off: a few damped steps first).
SEED_ITERATIONS = 10
SEARCH_ITERATIONS = 60
#: Starts of the many-start search for one pose (a grid-free random set, seeded).
SEARCH_STARTS = 512
#: Fixed half-angle offsets (rad) of th3, th4, th5 (irrational-looking: no robot
#: designer puts a joint's typical value there), and the second set for suspect rows.
OFFSETS = (0.7316, -1.2913, 2.0417)
OFFSETS_RETRY = (-2.3571, 0.4139, -0.8767)


@dataclass(frozen=True)
class _Elimination:
    """Robot-only data of one elimination (one chain direction, one set of offsets)."""

    dh: np.ndarray  # (5, 4): theta, d, a, alpha of links 1..5, rad and m
    B: np.ndarray  # (4, 4): frame of joint 1
    tool: np.ndarray  # (4, 4): frame of joint 6 -> TCP
    P: np.ndarray  # (3, 14, 9): coefficients of (1, c3, s3) x m45 in the 14 equations
    W3: np.ndarray  # (3, 3): (1, c3, s3) * (1 + x3^2) -> (1, x3, x3^2), offset phi3
    W45: np.ndarray  # (9, 12): m45 * (1 + x4^2)(1 + x5^2) -> x4^i x5^j (i <= 2)
    offsets: tuple[float, float, float]
    reverse: bool  # the chain is the robot's reversed (T^-1, joints 6..1)
    # (2, 24, 16) or None: orthonormal complements of the spurious roots' invariant
    # subspace in the companion of the polynomial ([0]) and of the reversed one ([1])
    deflate: np.ndarray | None
    PW: np.ndarray  # (3, 14, 12): P, W3 and W45 in one map: equation e -> x3^k x4^i x5^j
    const: np.ndarray  # (3, 12): where Q's constant column goes (coefficient of 1 * 1 * 1)
    P27: np.ndarray  # (27, 14): P with (1, c3, s3) x m45 flattened, for the back substitution
    nodes: np.ndarray  # (27, 4): ``_node_frames``, for ``_rhs_coefficients``
    link_cos: np.ndarray  # (5,): cos of the links' alpha (back substitution of th6)
    link_sin: np.ndarray  # (5,): sin of the links' alpha
    perturbed: bool = False  # of a perturbed copy of the arm (``GeneralModel.exact`` False)


@dataclass(frozen=True)
class GeneralModel:
    """What ``solve_general`` needs from the robot, computed once (``general_model``)."""

    B: np.ndarray  # (4, 4)
    L: np.ndarray  # (6, 4, 4)
    exact: bool  # False: the elimination degenerates; it runs on perturbed arms
    main: _Elimination
    retry: _Elimination  # other offsets (exact) or another perturbation
    scale: float  # m: a length of the arm's size (search bounds, tolerances)
    program: ChainProgram  # the chain compiled (every frame): FK without BLAS


# ---------------------------------------------------------------- chains


def _dh_params(M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``M = Rz(theta) Tz(d) Tx(a) Rx(alpha) Rz(gamma) Tz(e)`` for a rigid ``M`` (4, 4).

    ``M`` maps the frame of joint i (z = axis i) to the frame of joint i+1. Returns
    ``((theta, d, a, alpha), Rz(gamma) Tz(e))``: the rest moves along and about axis
    i+1, so it commutes with joint i+1 and goes into the next link.
    """
    z2, p2 = M[:3, 2], M[:3, 3]
    n = np.cross([0.0, 0.0, 1.0], z2)
    if np.linalg.norm(n) > 1e-12:  # skew or intersecting axes: the common normal
        x = n / np.linalg.norm(n)
        # foot on axis i of the common normal: solve p2 + t z2 - s ez  orthogonal to both
        A = np.array([[1.0, -z2[2]], [z2[2], -1.0]])
        s, t = np.linalg.solve(A, [p2[2], p2 @ z2])
        d = s
        a = float((p2 + t * z2 - [0, 0, s]) @ x)
    else:  # parallel axes: the normal at d = 0 (any foot is one)
        r = np.array([p2[0], p2[1], 0.0])
        a = float(np.linalg.norm(r))
        x = r / a if a > 1e-12 else M[:3, 0] - M[2, 0] * np.array([0, 0, 1.0])
        x = x / np.linalg.norm(x)
        d = 0.0
    theta = float(np.arctan2(x[1], x[0]))
    y = np.cross([0.0, 0.0, 1.0], x)
    alpha = float(np.arctan2(-(z2 @ y), z2[2]))
    A = rot_z(theta) @ trans(0, 0, d) @ trans(a, 0, 0) @ rot_x(alpha)
    rest = transform_inverse(A) @ M
    return np.array([theta, d, a, alpha]), rest


def _dh_chain(B: np.ndarray, L: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Canonical chain -> (dh (5, 4), B (4, 4), tool (4, 4)): ``T = B A1..A5 Rz(th6) tool``."""
    L = L.copy()
    dh = np.empty((5, 4))
    for i in range(5):
        dh[i], rest = _dh_params(L[i])
        screw = abs(rest[2, :2]).max() + abs(rest[:2, 2]).max() + abs(rest[:2, 3]).max()
        if screw > 1e-6:
            raise AssertionError("D-H residual is not a screw about z")  # internal check
        L[i + 1] = rest @ L[i + 1]
    return dh, B.copy(), L[5]


def _reversed_chain(B: np.ndarray, L: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``T^-1 = L6^-1 Rz(-q6) L5^-1 ... L1^-1 Rz(-q1) B^-1`` as a canonical chain."""
    inv = transform_inverse(L)
    Lr = np.concatenate([inv[4::-1], transform_inverse(B)[None]])
    return inv[5], Lr


def _dh_links(dh: np.ndarray, th: np.ndarray) -> np.ndarray:
    """``A_i(th_i)`` for ``dh`` (k, 4) and ``th`` (..., k): shape (..., k, 4, 4)."""
    t = th + dh[:, 0]
    ct, st = np.cos(t), np.sin(t)
    ca, sa = np.cos(dh[:, 3]), np.sin(dh[:, 3])
    A = np.zeros((*th.shape, 4, 4))
    A[..., 0, 0], A[..., 0, 1], A[..., 0, 2] = ct, -st * ca, st * sa
    A[..., 1, 0], A[..., 1, 1], A[..., 1, 2] = st, ct * ca, -ct * sa
    A[..., 2, 1], A[..., 2, 2] = sa, ca
    A[..., 0, 3], A[..., 1, 3], A[..., 2, 3] = dh[:, 2] * ct, dh[:, 2] * st, dh[:, 1]
    A[..., 3, 3] = 1.0
    return A


def _fourteen(lz: np.ndarray, p: np.ndarray) -> np.ndarray:
    """The 14 Raghavan-Roth quantities of ``l``, ``p`` (..., 3): shape (..., 14).

    ``l`` (here ``lz``) is the z axis, ``p`` the origin of a frame: l, p, p.p, p.l,
    p x l, (p.p) l - 2 (p.l) p.
    """
    pp = np.einsum("...i,...i->...", p, p)[..., None]
    pl = np.einsum("...i,...i->...", p, lz)[..., None]
    return np.concatenate([lz, p, pp, pl, np.cross(p, lz), pp * lz - 2 * pl * p], -1)


def _trig3(th: np.ndarray) -> np.ndarray:
    """(1, cos, sin) of ``th`` (...): shape (..., 3)."""
    return np.stack([np.ones_like(th), np.cos(th), np.sin(th)], -1)


def _lhs(dh: np.ndarray, th3: np.ndarray, th4: np.ndarray, th5: np.ndarray) -> np.ndarray:
    """The 14 quantities of ``A3 A4 A5`` (columns 3 and 4), shape (..., 14)."""
    A = _dh_links(dh[2:5], np.stack([th3, th4, th5], -1))
    M = A[..., 0, :, :] @ A[..., 1, :, :] @ A[..., 2, :, :]
    return _fourteen(M[..., :3, 2], M[..., :3, 3])


def _lhs_coefficients(dh: np.ndarray) -> np.ndarray:
    """``P`` (3, 14, 9): ``lhs = sum_a trig3(th3)_a P[a] m45`` exactly (fitted, checked)."""
    rng = np.random.default_rng(12345)
    th = rng.uniform(-np.pi, np.pi, (200, 3))
    basis = np.einsum("ka,kb,kc->kabc", _trig3(th[:, 0]), _trig3(th[:, 1]), _trig3(th[:, 2]))
    basis = basis.reshape(200, 27)
    F = _lhs(dh, th[:, 0], th[:, 1], th[:, 2])
    coef, *_ = np.linalg.lstsq(basis, F, rcond=None)
    size = 1.0 + np.abs(F).max()
    if np.abs(basis @ coef - F).max() > 1e-10 * size:
        raise AssertionError("Raghavan-Roth equations are not multilinear")  # internal check
    return coef.T.reshape(14, 3, 9).transpose(1, 0, 2)


#: Interpolation nodes for (th1, th2): 3 x 3 angles, and the inverse of their basis.
_NODES = np.array([0.0, 2 * np.pi / 3, 4 * np.pi / 3])
_NODE_TH = np.stack(np.meshgrid(_NODES, _NODES, indexing="ij"), -1).reshape(9, 2)
_NODE_BASIS = np.einsum("ka,kb->kab", _trig3(_NODE_TH[:, 0]), _trig3(_NODE_TH[:, 1])).reshape(9, 9)
_NODE_INV = np.linalg.inv(_NODE_BASIS)


def _node_frames(dh: np.ndarray) -> np.ndarray:
    """Rows 0-2 of ``A2^-1 A1^-1`` at the 9 interpolation nodes, stacked: (27, 4)."""
    A = _dh_links(dh[:2], _NODE_TH)  # (9, 2, 4, 4)
    Ainv = transform_inverse(A[:, 1]) @ transform_inverse(A[:, 0])  # (9, 4, 4)
    return np.ascontiguousarray(Ainv[:, :3, :].reshape(27, 4))


def _rhs_coefficients(nodes: np.ndarray, H: np.ndarray) -> np.ndarray:
    """``Q`` (N, 14, 9): ``rhs(th1, th2) = Q m12`` for the poses ``H`` (N, 4, 4);
    ``nodes`` is ``_node_frames`` of the arm."""
    G = (nodes @ H[:, :, 2:]).reshape(-1, 9, 3, 2)  # one small product per pose
    F = _fourteen(G[..., 0], G[..., 1])  # columns 3 and 4 of A2^-1 A1^-1 H
    return np.swapaxes(F, 1, 2) @ _NODE_INV.T


def _half_angle(phi: float) -> np.ndarray:
    """(1, c, s) of ``th = psi + phi`` times (1 + x^2), x = tan(psi/2), -> (1, x, x^2): (3, 3)."""
    c, s = np.cos(phi), np.sin(phi)
    R = np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])  # (1, c_th, s_th) = R (1, c_psi, s_psi)
    T1 = np.array([[1.0, 0, 1], [1, 0, -1], [0, 2, 0]])  # (1, c, s)(1 + x^2) in (1, x, x^2)
    return R @ T1


def _elimination(B, L, reverse, offsets, rng=None) -> _Elimination:
    """The elimination of the canonical chain ``(B, L)`` (reversed if ``reverse``).

    With ``rng``, of a copy whose D-H parameters are moved by ~``PERTURBATION`` (rad,
    and times the arm's size in m): in D-H terms, so that a parallel pair becomes a
    slightly skew one with its common normal where it was (a well-scaled chain).
    """
    dh, B0, tool = _dh_chain(*(_reversed_chain(B, L) if reverse else (B, L)))
    if rng is not None:
        scale = 1.0 + float(np.abs(dh[:, 1:3]).sum())
        dh = dh + rng.normal(0.0, PERTURBATION, dh.shape) * [1.0, scale, scale, 1.0]
    W4, W5 = _half_angle(offsets[1]), _half_angle(offsets[2])
    W45 = np.einsum("ai,bj->abij", W4, W5).reshape(9, 3, 3)
    W45 = np.concatenate([W45, np.zeros((9, 1, 3))], 1).reshape(9, 12)
    P = _lhs_coefficients(dh)
    W3 = _half_angle(offsets[0])
    # E_k = null^T (sum_a W3[a, k] P[a]) W45: one (14, 3 x 12) map for all poses
    PW = np.einsum("ak,aej,jm->kem", W3, P, W45)
    const = W3[0][:, None] * W45[0][None, :]
    P27 = P.transpose(0, 2, 1).reshape(27, 14)
    return _Elimination(
        dh, B0, tool, P, W3, W45, offsets, reverse, _deflation(P, W3, W45), PW, const, P27,
        _node_frames(dh), np.cos(dh[:, 3]), np.sin(dh[:, 3]), rng is not None,
    )


def _deflation(P: np.ndarray, W3: np.ndarray, W45: np.ndarray) -> np.ndarray | None:
    """Bases (2, 24, 16) of what is left of the companion space without the roots x3 = +-i.

    At x3 = i the factor 1 + x3^2 of the constant column vanishes, so ``M(i) v = 0``
    depends on the robot only: ``S v = 0`` and ``S (x4 v) = 0`` with ``S`` the 14
    equations' coefficient of e^{i th3} (before the left null space of Q, which only
    combines rows). For a general arm this has a 4-dimensional null space ``N`` (12, 4):
    the 8 spurious roots are semisimple, with eigenvectors ``[n; i n]`` of the
    companion (``[n; -i n]`` of the reversed polynomial's), whose real and imaginary
    parts span an invariant subspace ``Z`` (24, 8) for every pose. In an orthonormal
    basis ``[Z, Zp]`` the companion is block triangular, so ``Zp^T K Zp`` (16, 16) has
    exactly the 16 other eigenvalues. None when the null space is not clearly 4-dimensional.
    """
    w = W3 @ np.array([1.0, 1j, -1.0])  # (1, c3, s3)(1 + x3^2) at x3 = i
    S = np.einsum("a,aej->ej", w, P) @ W45  # (14, 12)
    shifted = np.zeros_like(S)
    shifted[:, 3:] = S[:, :9]  # the equations times x4
    _, sv, Vh = np.linalg.svd(np.concatenate([S, shifted]))
    if sv[8] > SPURIOUS_NULL * sv[0] or sv[7] < SPURIOUS_GAP * sv[0]:
        return None
    N = Vh[8:].conj().T  # (12, 4)
    out = []
    for sign in (1.0, -1.0):  # eigenvectors [n; sign i n]
        Z = np.block([[N.real, N.imag], [-sign * N.imag, sign * N.real]])  # (24, 8)
        out.append(np.linalg.qr(Z, mode="complete")[0][:, 8:])
    return np.array(out)


#: The spurious null space: singular values below this (relative) are zero, and the
#: 8th must be above ``SPURIOUS_GAP`` (a clear rank 8), else no deflation.
SPURIOUS_NULL = 1e-11
SPURIOUS_GAP = 1e-6


# ---------------------------------------------------------------- the model


def _columns(T: np.ndarray) -> np.ndarray:
    """The top 3 rows of poses ``T`` (M, 4, 4) as columns, coordinates, poses: (4, 3, M)."""
    return np.ascontiguousarray(T[:, :3, :].transpose(2, 1, 0))


def _chain_frames(program: ChainProgram, q: np.ndarray) -> np.ndarray:
    """Joint axes, points on them and the TCP frame at joint vectors ``q`` (M, 6).

    Shape (16, 3, M), coordinates by rows, the joint vectors last: rows 0-5 the z axes
    of joints 1-6, rows 6-11 their frames' origins, rows 12-15 the TCP frame's columns
    (x, y, z axis, origin). ``program`` is the robot's compiled chain
    (``model.chain_program``, every frame): element-wise operations, no BLAS, so the
    same bits on every kernel, thread count and batch, and the TCP is ``fk``'s to the
    bit (Newton then converges in the arithmetic that judges the solutions).
    """
    qt = np.ascontiguousarray(q.T)
    return general_rows.frame_columns(program, np.cos(qt), np.sin(qt))


def _residual(Tc: np.ndarray, Fc: np.ndarray):
    """Residual from the frames ``Fc`` to the poses ``Tc``, both (4, 3, M) (``_columns``).

    Returns ``(e (6, M): translation and rotation vector taking Fc to Tc, dt (M,): the
    distance of the origins (m), dr (M,): the angle of R_T R_F^T (rad))``; ``dt``, ``dr``
    are the pose error of the notes (``kinematics.pose_error``), element-wise.
    """
    R = general_rows.residual_parts(Tc, Fc)
    angle = np.arctan2(R[6], R[7])
    return general_rows.residual_vector(R, angle), R[8], angle


def _pose_errors(program, T, q):
    """(dt, dr), both (M,): the pose error of ``q`` (M, 6) at ``T`` (M, 4, 4)."""
    return _residual(_columns(T), _chain_frames(program, q)[12:])[1:]


def _polish(program, T, q, iterations):
    """Damped Newton (Levenberg-Marquardt) on the full FK: ``q`` (M, 6) -> (M, 6), which
    rows converged (M,) bool, and the pose error (dt, dr) (M,) each of the returned rows.

    ``T`` (M, 4, 4). The damping shrinks with the error (``general_rows.normal_equations``);
    steps are capped at 0.5 rad. A row stops (converged) after a step of at most
    ``POLISHED`` rad on every joint (see there), so most rows take 1-2 of the
    ``iterations``; the FK after a row's last step gives its pose error. The arithmetic
    between numpy's cos, sin and arctan2 is ``general_rows``' (numpy or C, the same bits).
    """
    stages = general_rows.stages()
    q = np.array(q, dtype=float)
    Tc = _columns(T)
    n = q.shape[0]
    dt, dr = np.empty(n), np.empty(n)
    converged = np.zeros(n, bool)
    active = np.arange(n)  # rows whose FK is evaluated in this round
    for it in range(iterations + 1):
        if not active.size:
            break
        qt = np.ascontiguousarray(q[active].T)
        G, R = stages.frames(program, np.cos(qt), np.sin(qt), Tc, active)
        angle = np.arctan2(R[6], R[7])
        dt[active], dr[active] = R[8], angle
        moving = np.flatnonzero(~converged[active])
        if it == iterations or not moving.size:
            break
        step = _newton_steps(stages, G, R, angle, moving)
        active = active[moving]
        big = np.abs(step).max(-1, keepdims=True)
        q[active] += step * np.minimum(1.0, 0.5 / np.maximum(big, 1e-300))
        converged[active[big[:, 0] <= POLISHED]] = True
    return q, converged, dt, dr


def _newton_steps(stages, G, R, angle, rows) -> np.ndarray:
    """``stages.newton_step`` of the rows ``rows`` (k,), (k, 6): at a singular solution
    with the error at rounding level the damping (1e-15) is lost in J^T J's diagonal
    and the elimination can meet an exact zero pivot; that row takes the least-squares
    step instead."""
    step = stages.newton_step(G, R, angle, rows)
    bad = np.flatnonzero(~np.isfinite(step).all(-1))
    if bad.size:
        at = rows[bad]
        JtJ, g = general_rows.normal_equations(G[..., at], R[:, at], angle[at])
        step[bad] = _least_squares(JtJ, g[..., None])[..., 0]
    return step


def _least_squares(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The minimum-norm least-squares solution ``pinv(A) b``, (M, k, k) and (M, k, 1)."""
    return np.linalg.pinv(A) @ b


def _settle(program, T, q):
    """Gauss-Newton with J's pseudo-inverse for candidates ``q`` (M, 6) near a double
    root, ``T`` (M, 4, 4): returns (M, 6), each row's residual no larger than before.

    At a (nearly) singular solution the damped step of ``_polish`` stalls once
    sigma_min(J)^2 is below its damping floor, leaving points ~1e-6 rad apart that all
    reach the pose within the acceptance. The undamped pseudo-inverse step (singular
    values below ``SETTLE_RCOND`` of the largest dropped) halves the distance to a
    double root per step. A step is taken only where it lowers the residual (halved up
    to ``SETTLE_HALVINGS`` times, else the row stops): near a singular solution the
    full step can overshoot along the near-null direction, and at rounding level it is
    noise over sigma_min. ``SETTLE_ITERATIONS`` at most; a row also stops after a step
    below ``POLISHED``.
    """
    q = np.array(q, dtype=float)
    Tc = _columns(T)
    active = np.arange(q.shape[0])
    F = _chain_frames(program, q)
    e = _residual(Tc, F[12:])[0]
    err = np.sqrt((e * e).sum(0))
    for _ in range(SETTLE_ITERATIONS):
        if not active.size:
            break
        J = general_rows.jacobian_t(F).transpose(2, 1, 0)  # (m, 6, 6)
        step = (np.linalg.pinv(J, rcond=SETTLE_RCOND) @ e.T[..., None])[..., 0]
        big = np.abs(step).max(-1)
        step *= np.minimum(1.0, 0.5 / np.maximum(big, 1e-300))[:, None]
        moved = np.zeros(active.size, bool)
        for _ in range(SETTLE_HALVINGS + 1):
            rest = np.flatnonzero(~moved)
            if not rest.size:
                break
            trial = q[active[rest]] + step[rest]
            Ft = _chain_frames(program, trial)
            et = _residual(Tc[..., active[rest]], Ft[12:])[0]
            errt = np.sqrt((et * et).sum(0))
            down = errt < err[rest]
            take = rest[down]
            q[active[take]] = trial[down]
            F[..., take], e[:, take], err[take] = Ft[..., down], et[:, down], errt[down]
            moved[take] = True
            step[rest[~down]] *= 0.5
        keep = moved & (big > POLISHED)
        active, F, e, err = active[keep], F[..., keep], e[:, keep], err[keep]
    return q


#: Singular values of J below this (relative to the largest) are dropped in ``_settle``;
#: a step that does not lower the residual is halved at most this many times.
SETTLE_RCOND = 1e-12
SETTLE_HALVINGS = 4


#: A Newton step this small (rad, every joint) ends the polishing of a row: at a
#: regular solution the step lands at ~1e-16 (quadratic convergence), near a double
#: root (linear convergence) within ~1e-8 rad, well inside the duplicate merge (1e-6).
#: Not a test on the FK error: near a double root a point within 1e-9 of the pose can
#: still be ~1e-5 rad from the solution, too far for the merge.
POLISHED = 1e-8


def _probe(el: _Elimination) -> float:
    """How far from degenerate the elimination is on random poses (0: degenerate).

    The smaller of Q's rank ratio (~ 8th / 1st singular value) and the 12 x 12
    polynomial's smallest relative singular value at random x3, over 8 poses.
    """
    rng = np.random.default_rng(7)
    q = rng.uniform(-np.pi, np.pi, (8, 6))
    A = _dh_links(el.dh, q[:, :5])
    H = (
        A[:, 0]
        @ A[:, 1]
        @ A[:, 2]
        @ A[:, 3]
        @ A[:, 4]
        @ _dh_links(np.zeros((1, 4)), q[:, 5:])[:, 0]
    )
    C, _, rank_ratio, _ = _pencil(el, H, kernel=False)  # the model: the same with or without it
    x = rng.uniform(-2, 2, 8)
    Mx = C[0] + C[1] * x[:, None, None] + C[2] * (x**2)[:, None, None]
    s = np.linalg.svd(Mx, compute_uv=False)
    return float(min(rank_ratio.min(), (s[:, -1] / s[:, 0]).min()))


def general_model(robot) -> GeneralModel:
    """The elimination data of a 6R ``robot``, chosen between the chain and its reverse.

    Raises ``IkcheckError`` for an arm that is not six revolute joints.
    """
    B, L, prismatic = robot.chain
    if robot.n != 6:
        raise IkcheckError(
            f"{robot.name}: the general 6R solver needs exactly 6 joints, the robot has {robot.n}"
        )
    if prismatic.any():
        which = ", ".join(str(i + 1) for i in np.flatnonzero(prismatic))
        raise IkcheckError(
            f"{robot.name}: the general 6R solver needs revolute joints only"
            f" (joint {which} is prismatic)"
        )
    scale = 1.0 + float(np.abs(L[:, :3, 3]).sum())
    program = chain_program(robot, every_frame=True)
    quality, main = _best_direction(B, L, OFFSETS)
    if quality > PROBE_MIN:
        retry = _elimination(B, L, main.reverse, OFFSETS_RETRY)
        return GeneralModel(B, L, True, main, retry, scale, program)
    # Degenerate: eliminate on two slightly perturbed copies of the arm. Each isolated
    # solution of the arm is the limit of a real solution of the perturbed arm (implicit
    # function theorem), within ~PERTURBATION x its sensitivity: a Newton seed.
    pair = [
        _best_direction(B, L, offsets, np.random.default_rng(seed))[1]
        for seed, offsets in ((99, OFFSETS), (98, OFFSETS_RETRY))
    ]
    return GeneralModel(B, L, False, pair[0], pair[1], scale, program)


def _best_direction(B, L, offsets, rng=None) -> tuple[float, _Elimination]:
    """The better conditioned of the chain's and its reverse's eliminations."""
    best = None
    for reverse in (False, True):
        el = _elimination(B, L, reverse, offsets, rng)
        quality = _probe(el)
        if best is None or quality > best[0]:
            best = (quality, el)
    return best


#: Below this probe value the elimination is degenerate for the arm (exact degeneracy
#: gives ~1e-16; a general arm's worst of 8 random poses is ~1e-3 or more).
PROBE_MIN = 1e-8
#: Size of the perturbation of a degenerate arm (rad, and relative to its size): large
#: enough that the perturbed elimination is well posed, small enough that its roots
#: are within Newton's reach of the arm's.
PERTURBATION = 1e-4


# ---------------------------------------------------------------- the elimination


def _chain_h(el: _Elimination, T: np.ndarray) -> np.ndarray:
    """``H = B^-1 T tool^-1`` (N, 4, 4) for chain poses ``T`` (N, 4, 4)."""
    return transform_inverse(el.B) @ T @ transform_inverse(el.tool)


def _pencil(el: _Elimination, H: np.ndarray, kernel: bool = True):
    """The 12 x 12 polynomial ``C0 + C1 x3 + C2 x3^2`` for poses ``H`` (N, 4, 4).

    Returns ``(C (3, N, 12, 12), E (3, N, 6, 12): its first 6 rows (C's last 6 are
    them times x4), rank ratio of Q (N,), (pinv, Q0) for the back substitution)``:
    ``Q[:, :, 1:] = U[:, :, :8] R``, ``pinv`` (N, 4, 14) rows c2, s2, c1, s1 of
    ``R^-1 U[:, :, :8]^T`` (the pseudo-inverse of Q's 8 non-constant columns), ``Q0``
    (N, 14) Q's constant column. With the compiled kernel (and ``kernel``), all but Q in C
    (``general_rows``: the same matrices to rounding).
    """
    Q = _rhs_coefficients(el.nodes, H)  # (N, 14, 9)
    pencil = general_rows.stages().pencil if kernel else None
    if pencil is not None:
        C, E, rank_ratio, pinv = pencil(Q, el.PW, el.const)
        return C, E, rank_ratio, (pinv, Q[:, :, 0])
    return _pencil_of(el, Q)


def _pencil_of(el: _Elimination, Q: np.ndarray):
    """``_pencil``'s numpy code from Q (N, 14, 9) on."""
    N = Q.shape[0]
    # complete QR, not SVD (3.5x cheaper): the last 6 columns of U span the left null
    # space; R's Frobenius condition stands in for the singular value ratio
    U, R = np.linalg.qr(Q[:, :, 1:], mode="complete")  # U (N, 14, 14), R (N, 14, 8)
    R = R[:, :8]
    Rinv = _safe_inv(R)
    null_t = np.ascontiguousarray(np.swapaxes(U[:, :, 8:], 1, 2))  # (N, 6, 14): left null space
    # the 6 equations null^T (P(th3) m45 - Q m12) = 0 in (x3^k, x4^i x5^j), one product
    # per k; the constant of the right side joins the left (coefficient of 1 * 1 * 1)
    c0 = null_t @ Q[:, :, 0, None]  # (N, 6, 1)
    E = np.empty((3, N, 6, 12))
    for k in range(3):
        E[k] = null_t @ el.PW[k] - c0 * el.const[k]
    C = np.zeros((3, N, 12, 12))
    C[:, :, :6] = E
    C[:, :, 6:, 3:] = E[..., :9]  # times x4: x4^i x5^j -> x4^(i+1) x5^j
    # th1, th2 (general._eliminate): least squares of Q8 m12 = P(th3) m45 - q_const; only
    # c2, s2, c1, s1 (m12 entries 0, 1, 2, 5) are needed: rows of the pseudo-inverse
    pinv = Rinv[:, [0, 1, 2, 5], :] @ np.swapaxes(U[:, :, :8], 1, 2)  # (N, 4, 14)
    return C, E, 1.0 / _cond(R, Rinv), (pinv, Q[:, :, 0])


def _companion(C: np.ndarray, deflate: np.ndarray | None):
    """Companion matrices (N, 24, 24) of the polynomials ``C`` (3, N, 12, 12), or their
    deflation (N, 16, 16) without the spurious roots (``deflate``, see ``_deflation``).

    The leading coefficient C2 is inverted where its condition is at most
    ``COND_PICK``; elsewhere the better conditioned of C2 and C0 (C0: the reversed
    polynomial, in y = 1/x3). Returns ``(K, flipped (N,) bool, condition estimate
    (N,))``.
    """
    companion = general_rows.stages().companion
    if deflate is not None and companion is not None:  # the same in C
        return companion(C, deflate, COND_PICK)
    N = C.shape[1]
    lead_inv = _safe_inv(C[2])
    cond = _cond(C[2], lead_inv)
    flipped = np.zeros(N, bool)
    low = C[0].copy()
    rows = np.flatnonzero(cond > COND_PICK)  # ~10% of the poses: C0 only for them
    if rows.size:
        inv0 = _safe_inv(C[0][rows])
        cond0 = _cond(C[0][rows], inv0)
        better = cond0 < cond[rows]
        flip = rows[better]
        flipped[flip] = True
        cond[flip] = cond0[better]
        lead_inv[flip] = inv0[better]
        low[flip] = C[2][flip]
    if deflate is None:
        K = np.zeros((N, 24, 24))
        K[:, :12, 12:] = np.eye(12)
        K[:, 12:] = -lead_inv @ np.concatenate([low, C[1]], -1)
        return K, flipped, cond
    # K = [[0, I], [-L^-1 low, -L^-1 C1]] and Zp = [Za; Zb] (deflate[flipped]):
    # Zp^T K Zp = Za^T Zb - Zb^T L^-1 (low Za + C1 Zb)
    LC = np.concatenate([low, C[1]], -1)  # (N, 12, 24)
    K = np.empty((N, 16, 16))
    for side, rows in enumerate((~flipped, flipped)):
        if rows.any():
            Zp = deflate[side]
            G = LC[rows] @ Zp  # (n, 12, 16)
            K[rows] = Zp[:12].T @ Zp[12:] - Zp[12:].T @ (lead_inv[rows] @ G)
    return K, flipped, cond


#: Up to this condition estimate C2 is inverted without looking at C0 (the roots lose
#: at most ~3 digits to it; Newton restores them).
COND_PICK = 1e3


def _safe_inv(A: np.ndarray) -> np.ndarray:
    """Inverses of (N, k, k); exactly singular rows give inf (their condition is inf)."""
    out = np.full(A.shape, np.inf)
    try:
        return np.linalg.inv(A)
    except np.linalg.LinAlgError:
        for i in range(A.shape[0]):  # rare: one exactly singular matrix in the batch
            try:
                out[i] = np.linalg.inv(A[i])
            except np.linalg.LinAlgError:
                pass
        return out


def _cond(A, Ainv):
    """Frobenius condition estimate ``|A| |A^-1|`` (N,), inf for non-finite inverses."""
    c = np.linalg.norm(A, axis=(-2, -1)) * np.linalg.norm(Ainv, axis=(-2, -1))
    return np.where(np.isfinite(c), c, np.inf)


def _null_vectors(stages, E: np.ndarray, n: np.ndarray, z: np.ndarray, flipped: np.ndarray):
    """Unit null vectors (M, 12) of the polynomials of rows ``n`` at roots ``z``.

    ``E`` (3, N, 6, 12): the 6 equations' coefficients of x3^k (``_pencil``: the
    12 x 12 polynomial is them and them times x4). ``z`` is x3, or 1/x3 where
    ``flipped``. One solve of inverse iteration at the root (``general_rows``):
    cheaper than the companion's eigenvectors, and as accurate. Where the
    elimination meets an exact zero pivot (M(z) singular in floating point), the
    SVD's null vector (the limit of the solve, up to scale).
    """
    v = stages.null_vectors(E, n, z, flipped)
    bad = np.flatnonzero(~np.isfinite(v).all(-1))
    if bad.size:
        x = np.linalg.svd(general_rows.null_matrices(E, n[bad], z[bad], flipped[bad]))[2][:, -1]
        v[bad] = x / products.norm(x)[:, None]
    return v


def _half_angles(stages, v: np.ndarray) -> np.ndarray:
    """psi4, psi5 (M, 2) from the null vectors ``v`` (M, 12): ``tan(psi / 2)`` is the
    least-squares ratio of ``general_rows``' ``ratios``, or its inverse where that is at
    most 1 in size, so that psi = pi is exact."""
    x, r = stages.ratios(v)
    return np.where(np.abs(x) <= 1.0, 2 * np.arctan(x), 2 * np.arctan2(1.0, r))


def _roots(el: _Elimination, H: np.ndarray):
    """The roots in x3 of one block of poses ``H`` (N, 4, 4), and what the back
    substitution needs: ``(psi3 (N, R): th3 - phi3 of every root, candidate (N, R)
    bool, sure (N, R) bool: clearly real roots, suspect (N,) bool, close (N,) bool: two
    clearly real roots closer than ROOT_GAP, v (M, 12): the null vectors of the M
    candidates (``np.nonzero`` order), pinv (N, 4, 14): rows c2, s2, c1, s1 of the
    pseudo-inverse of Q's 8 non-constant columns, Q0 (N, 14): Q's constant column, h0
    (N, 3): H's first column)``.
    """
    C, E, rank_ratio, (pinv, Q0) = _pencil(el, H)
    K, flipped, cond = _companion(C, el.deflate)
    finite = np.isfinite(K).all(axis=(1, 2))
    K[~finite] = 0.0
    stages = general_rows.stages()
    vals = stages.eigvals(K)  # (N, R); null vectors for the candidates only
    R = vals.shape[1]  # 16 roots (deflated), or 24 with the spurious +-i
    mag = 1.0 + np.abs(vals)
    cand = np.abs(vals.imag) <= IMAG_TOL * mag
    sure = np.abs(vals.imag) <= REAL_SURE * mag
    cand &= finite[:, None] & (vals.imag >= 0)  # one seed per near-real conjugate pair
    z = vals.real
    if el.perturbed:
        # Two real solutions of the arm close to each other (a pose near a fold) can be
        # a complex pair of the perturbed arm: the perturbation moved the fold past the
        # pose. Each member seeds one twin, at re +- im (where a double root split
        # along the real axis would put them); Newton on the arm itself decides.
        twin = finite[:, None] & (np.abs(vals.imag) > IMAG_TOL * mag)
        twin &= np.abs(vals.imag) <= TWIN_TOL * mag
        z = np.where(twin, vals.real + vals.imag, z)
        cand |= twin
    # th3: x3 = z, or x3 = 1/z for the reversed polynomial
    psi3 = np.where(flipped[:, None], 2 * np.arctan2(1.0, z), 2 * np.arctan(z))
    # near-equal real roots: their eigenvectors mix (the back substitution is unsure);
    # a pair whose imaginary parts are at rounding level may be two close real roots
    zs = np.sort(np.where(sure, psi3, 10.0 + np.arange(R)), -1)
    gaps = np.diff(zs, axis=-1)
    close = (gaps < ROOT_GAP).any(-1)
    suspect = (rank_ratio < RANK_TOL) | (cond > COND_MAX) | ~finite
    suspect |= (sure & (vals.imag != 0)).any(-1)
    # null vectors for the candidates only (typically 4-8 of the 16), in the order of
    # np.nonzero(cand); here, where the block's pencil is still in cache
    n, k = np.nonzero(cand)
    v = _null_vectors(stages, E, n, z[n, k], flipped[n])
    return psi3, cand, sure, suspect, close, v, pinv, Q0, H[:, :3, 0]


def _eliminate(el: _Elimination, H: np.ndarray):
    """Candidate chain joint vectors from the eigenvalues.

    ``H`` (N, 4, 4). Returns ``(q (N, R, 6), candidate (N, R) bool, sure (N, R)
    bool: clearly real roots, suspect (N,) bool, close (N,) bool: two clearly real
    roots closer than ROOT_GAP)``, R = 16 (24 without the deflation). A ``close`` row
    is suspect only if its roots do not end as that many distinct solutions
    (``solve_general``). The eigenproblems and null vectors are solved in blocks of
    ``BLOCK`` poses (their stacks stay in cache), the rest of the back substitution for
    all candidates at once (its many small operations cost per call, not per row).
    """
    N = H.shape[0]
    parts = [_roots(el, H[lo : lo + BLOCK]) for lo in range(0, N, BLOCK)]
    psi3, cand, sure, suspect, close, v, pinv, Q0, h0 = (np.concatenate(x) for x in zip(*parts))
    R = cand.shape[1]
    # back substitution for the candidates (flat, in the order of their null vectors);
    # the arithmetic between numpy's cos, sin and arctan is general_rows'
    stages = general_rows.stages()
    n, k = np.nonzero(cand)
    psi = _half_angles(stages, v)
    q345 = np.stack([psi3[n, k], psi[:, 0], psi[:, 1]], -1) + el.offsets  # (M, 3)
    # m12 from P(th3) m45 - q_const: the robot's P, and Q's constant column
    m12 = stages.m12(np.cos(q345), np.sin(q345), el.P27, Q0, pinv, n)
    q12 = np.arctan2(m12[:, [3, 1]], m12[:, [2, 0]])  # q1, q2
    # Rz(th6) = (A1 ... A5)^-1 H: its first column is R5^T ... R1^T times H's
    t = np.concatenate([q12, q345], -1) + el.dh[:, 0]
    v1, v0 = stages.th6_axis(np.cos(t), np.sin(t), el.link_cos, el.link_sin, h0, n)
    q6 = np.arctan2(v1, v0)
    q = np.zeros((N, R, 6))
    q[n, k] = np.concatenate([q12, q345, q6[:, None]], -1)
    return q, cand, sure, suspect, close


# ---------------------------------------------------------------- solve


def _judged(model: GeneralModel, dt: np.ndarray, dr: np.ndarray):
    """Which of the candidates with pose errors ``dt``, ``dr`` (M,) reach their pose within
    the acceptance tolerances, which of those are still above rounding level
    (``SETTLED``), both (M,) bool, and the error (M,): the larger of translation / arm
    size and rotation (rad)."""
    ok = (dt <= ACCEPT_TRANSLATION) & (dr <= ACCEPT_ROTATION)
    err = np.maximum(dt / model.scale, dr)
    return ok, ok & (err > SETTLED), err


def _refine(model: GeneralModel, T: np.ndarray, q: np.ndarray, mask: np.ndarray, iterations: int):
    """Polish the masked candidates of ``q`` (N, K, 6) towards ``T`` (N, 4, 4), in place.

    Returns the error (N, K) of ``_judged`` for the accepted candidates, inf for the
    others (``np.isfinite`` is the accepted mask). A candidate that reaches the pose but has not
    converged, or whose error is still above rounding level, is settled (``_settle``):
    near a double root (a fold) Newton converges linearly and its damped step stalls,
    and points up to ~sqrt(ACCEPT_TRANSLATION) ~ 3e-5 rad away reach the pose within
    the acceptance; unsettled, one double root would be returned as several copies,
    their number decided by the starts and by rounding. Settled, the copies are within
    ~1e-7 of the root and merge (DUPLICATE_TOL) into one solution. A regular solution
    is at ~1e-16 after its Newton step and is not touched.
    """
    rows, cols = np.nonzero(mask)
    out = np.full(mask.shape, np.inf)
    if rows.size:
        qq, converged, dt, dr = _polish(model.program, T[rows], q[rows, cols], iterations)
        accepted, rough, err = _judged(model, dt, dr)
        settle = np.flatnonzero(rough | (accepted & ~converged))
        if settle.size:  # a settled point that no longer passes keeps its place before
            Ts = T[rows[settle]]
            settled = _settle(model.program, Ts, qq[settle])
            better, _, err_settled = _judged(model, *_pose_errors(model.program, Ts, settled))
            qq[settle[better]] = settled[better]
            err[settle[better]] = err_settled[better]
        q[rows, cols] = qq
        out[rows, cols] = np.where(accepted, err, np.inf)
    return out


#: Pose error (m per m of arm size, and rad) above which an accepted candidate is not
#: at a root to rounding: a regular root after one Newton step is at ~1e-16 (the
#: random poses' worst is 3e-15).
SETTLED = 1e-13
#: Steps of ``_settle`` at most: halving from ~3e-5 rad to ~1e-8 takes ~12.
SETTLE_ITERATIONS = 30


def _from_elimination(model: GeneralModel, el: _Elimination, T: np.ndarray):
    """Solutions from one elimination.

    Returns (q (N, R, 6), err (N, R): ``_refine``'s, inf where not a solution,
    suspect (N,), close (N,): two real roots closer than ``ROOT_GAP``, sure (N, R):
    the candidates from clearly real roots); R = 16 (24 without the deflation).
    """
    Tc = transform_inverse(T) if el.reverse else T
    # the polish of all candidates at once: its rounds cost ~90 µs each however few
    # rows they have, and a few rows take all the rounds
    q, cand, sure, suspect, close = _eliminate(el, _chain_h(el, Tc))
    if el.reverse:  # chain joint k is robot joint 7 - k, turned the other way
        q = -q[..., ::-1]
    q = np.ascontiguousarray(q)
    err = _refine(model, T, q, cand, POLISH_ITERATIONS if model.exact else SEED_ITERATIONS)
    suspect = suspect | (sure & ~np.isfinite(err)).any(-1)
    return q, err, suspect, close, sure & cand


def _many_start(model: GeneralModel, T: np.ndarray, seeds: np.ndarray, seeded: np.ndarray):
    """Levenberg-Marquardt from ``SEARCH_STARTS`` random starts plus ``seeds`` (N, K, 6).

    ``seeded`` (N, K) marks the seeds to use. Returns (q (N, S + K, 6), err (N, S + K):
    ``_refine``'s).
    """
    N = T.shape[0]
    rng = np.random.default_rng(20240610)  # fixed: a pose's result does not vary by run
    starts = rng.uniform(-np.pi, np.pi, (SEARCH_STARTS, 6))
    q = np.concatenate([np.broadcast_to(starts, (N, SEARCH_STARTS, 6)), seeds], 1).copy()
    mask = np.concatenate([np.ones((N, SEARCH_STARTS), bool), seeded], 1)
    err = np.full(mask.shape, np.inf)
    chunk = max(1, 16384 // q.shape[1])
    for lo in range(0, N, chunk):  # bounded memory
        sl = slice(lo, lo + chunk)
        sub_q = q[sl]
        err[sl] = _refine(model, T[sl], sub_q, mask[sl], SEARCH_ITERATIONS)
        q[sl] = sub_q
    return q, err


def _merge(q: np.ndarray, err: np.ndarray):
    """Distinct accepted solutions in ``SLOTS`` slots, sorted by q1 (then as found).

    ``q`` (N, K, 6), ``err`` (N, K): ``_refine``'s (inf: not a solution). Returns
    (q (N, 16, 6) wrapped to (-pi, pi], valid (N, 16), count (N,) of distinct solutions
    before the cut to 16). Candidates are taken by increasing error, each dropped when
    it equals (``DUPLICATE_TOL``) one taken before: near a fold the least-squares point
    between two close twins can reach the pose within the acceptance too, and taken
    first it would stand for both twins.
    """
    ok = np.isfinite(err)
    # accepted candidates first, by error, the rest cut: pairwise work on the few that count
    first = np.argsort(err, axis=1, kind="stable")[:, : max(1, int(ok.sum(1).max(initial=0)))]
    q = wrap_angle(np.take_along_axis(q, first[..., None], 1))
    ok = np.take_along_axis(ok, first, 1)
    N, K, _ = q.shape
    # pairs (a, b), b < a, both accepted and equal on q1, then on the other joints in
    # turn (few pairs are left after q1); both in (-pi, pi]: the difference modulo
    # 2 pi is |d| or 2 pi - |d|
    d = np.abs(q[:, :, None, 0] - q[:, None, :, 0])
    same = ~((d > DUPLICATE_TOL) & (d < TWO_PI - DUPLICATE_TOL))
    same &= ok[:, :, None] & ok[:, None, :] & np.tri(K, K, -1, bool)
    n, a, b = np.nonzero(same)
    for j in range(1, 6):
        d = np.abs(q[n, a, j] - q[n, b, j])
        equal = ~((d > DUPLICATE_TOL) & (d < TWO_PI - DUPLICATE_TOL))
        n, a, b = n[equal], a[equal], b[equal]
    earlier = np.zeros((N, K), bool)  # (n, a): some accepted b < a equals a
    earlier[n, a] = True
    keep = ok & ~earlier
    key = np.where(keep, q[..., 0], np.inf)
    order = np.argsort(key, axis=1, kind="stable")[:, :SLOTS]
    qs = np.take_along_axis(q, order[..., None], 1)
    valid = np.take_along_axis(keep, order, 1)
    if qs.shape[1] < SLOTS:
        pad = SLOTS - qs.shape[1]
        qs = np.concatenate([qs, np.zeros((N, pad, 6))], 1)
        valid = np.concatenate([valid, np.zeros((N, pad), bool)], 1)
    qs = np.where(valid[..., None], qs, 0.0)
    return qs, valid, keep.sum(-1)


@lru_cache(maxsize=32)
def _model_of(robot) -> GeneralModel:
    """``general_model(robot)``, once per robot (a Robot is immutable and hashed by value)."""
    return general_model(robot)


def solve_general(robot, T) -> tuple[np.ndarray, np.ndarray]:
    """Every inverse-kinematics solution of a 6R arm, for a batch of poses.

    Parameters
    ----------
    robot : Robot
        Six revolute joints (any geometry).
    T : array, shape (N, 4, 4)
        TCP poses in the world frame (m); rigid transforms (not checked here:
        ``reference.solve`` validates poses).

    Returns
    -------
    q : array, shape (N, 16, 6)
        Joint values (rad) wrapped to (-pi, pi], the valid slots first, sorted by q1;
        invalid slots hold zeros.
    valid : array, shape (N, 16), bool
        Each valid slot reaches its pose within 1e-9 m and 1e-9 rad; no two valid
        slots of a pose agree within ``DUPLICATE_TOL`` on every joint (mod 2 pi).

    Raises ``IkcheckError`` for an arm with a prismatic joint or other than 6 joints.

    Behaviour at degenerate arms and poses:

    * General arm (``general_model(robot).exact``): every isolated solution; a double
      root (a pose on the workspace boundary, two solutions merged) is one slot.
    * Arm whose elimination degenerates (spherical wrist, three parallel axes: ``exact``
      False): solved from perturbed eliminations plus the many-start search where they
      disagree (see the module docstring); isolated solutions as above. At a singular
      pose with a solution family (e.g. q5 = 0 on a UR or PUMA wrist) the family's
      members that the seeds reach are returned, up to 16 slots, without a flag.
    * Unreachable pose: no valid slot. More than 16 distinct solutions (families only):
      the 16 with the smallest q1.
    """
    model = _model_of(robot)
    T = np.asarray(T, dtype=float)
    if T.ndim != 3 or T.shape[1:] != (4, 4):
        raise IkcheckError(f"poses must have shape (N, 4, 4), got {T.shape}")
    if T.shape[0] == 0:  # no block to solve (the blocks' results are concatenated)
        return np.zeros((0, SLOTS, 6)), np.zeros((0, SLOTS), bool)
    if T.shape[0] <= CHUNK:
        return _solve_block(model, T)
    # every step is row by row, so chunks give the same answers; chunks bound the
    # memory of the polish (~16 candidates' frames per pose)
    parts = [_solve_block(model, T[lo : lo + CHUNK]) for lo in range(0, T.shape[0], CHUNK)]
    return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])


#: Poses whose eigenproblems are solved together (memory locality only: results do not
#: depend on it; 10,000 poses at once ran at 1.7x the per-pose time of 1,000).
BLOCK = 128
#: Poses whose candidates are polished and merged together (each round of the polish
#: has a fixed cost; the results do not depend on it).
CHUNK = 2048


def _solve_block(model: GeneralModel, T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``solve_general`` for the poses ``T`` (N, 4, 4) of one block."""
    q, err, suspect, close, sure = _from_elimination(model, model.main, T)
    out = _merge(q, err)
    count = out[2]
    # close real roots may have mixed eigenvectors: harmless when every clearly real
    # root still ended as its own solution (no two of their seeds merged into one)
    rows = np.flatnonzero(close & ~suspect)
    if rows.size:
        distinct = _merge(q[rows], np.where(sure[rows], err[rows], np.inf))[2]
        suspect[rows] = distinct < sure[rows].sum(-1)
    if not model.exact:  # the two perturbed arms must agree; their union is the answer
        q2, err2 = _from_elimination(model, model.retry, T)[:2]
        _, _, count2 = _merge(q2, err2)
        q, err = np.concatenate([q, q2], 1), np.concatenate([err, err2], 1)
        _, _, union = _merge(q, err)
        suspect = (count != union) | (count2 != union) | (union == 0)
        count = union
    suspect |= count % 2 == 1  # complex roots pair up: an odd count hints at a loss
    out_q, out_valid = out[:2] if model.exact else _merge(q, err)[:2]
    rows = np.flatnonzero(suspect)
    if rows.size:
        parts_q, parts_err = [q[rows]], [err[rows]]
        if model.exact:
            q2, err2 = _from_elimination(model, model.retry, T[rows])[:2]
            parts_q.append(q2)
            parts_err.append(err2)
        seeds, seeds_err = np.concatenate(parts_q, 1), np.concatenate(parts_err, 1)
        q3, err3 = _many_start(model, T[rows], seeds, np.isfinite(seeds_err))
        parts_q.append(q3)
        parts_err.append(err3)
        out_q[rows], out_valid[rows], _ = _merge(
            np.concatenate(parts_q, 1), np.concatenate(parts_err, 1)
        )
    return out_q, out_valid
