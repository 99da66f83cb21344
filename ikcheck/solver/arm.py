"""The arm position problem: joints 1..3 that carry the wrist centre W to a point.

Eq. (30) of the notes on the canonical chain (``Robot.chain``): with ``p`` the
wrist centre in the frame ``B`` (the frame in which joint 1 acts), solve

    p = J1(q1) L1 J2(q2) L2 J3(q3) [w, 1]            (w = ``w_arm``, constant)

for (q1, q2, q3). Write ``u(q3) = L2 J3(q3) w`` (W in the frame where joint 2
acts) and ``v(q2, q3) = L1 J2(q2) u(q3)`` (W in the frame after joint 1), so
that ``p = J1(q1) v``. For a revolute joint 1, ``Rz(q1)`` preserves the norm and
the z component, which gives two equations free of q1 (Pieper's invariants):

    E1:  |v|^2 = |p|^2        i.e.  2 a . Rz(q2) u = |p|^2 - |u|^2 - |t1|^2
    E2:  v_z   = p_z          i.e.      r . Rz(q2) u = p_z - t1_z

with ``L1 = [R1, t1]``, ``a = R1^T t1`` and ``r = R1^T e3``. Both are linear in
(cos q2, sin q2) with coefficients that depend on q3 only through ``u``.
Which structural case applies is decided once per robot (``arm_model``):

* ``q1-first``: axis 2 is perpendicular to axis 1 and the component of u along
  axis 2 does not depend on q3 (a revolute joint 3 parallel to joint 2, or a
  prismatic joint 3 perpendicular to it): PUMA, KUKA, ABB, Fanuc, Stanford.
  Then ``n . v`` is a constant ``kappa`` (n = axis 2 in the frame after joint 1),
  so ``(Rz(q1) n) . p = kappa`` gives q1 (2 roots: shoulder), then the norm
  equation ``|R1^T (Rz(q1)^T p - t1)| = |u(q3)|`` gives q3 (2 roots: elbow), then
  q2 by atan2 in the plane of joint 2.
* ``intersecting``: axes 1 and 2 meet (with the origin moved to the meeting
  point, ``a`` lies on axis 2): E1 does not involve q2 and gives q3 (2 roots),
  E2 then gives q2 (2 roots).
* ``parallel``: axes 1 and 2 are parallel (``r = +-e3``): E2 does not involve q2
  and gives q3, E1 then gives q2 (2 roots).
* ``general`` (Pieper): eliminating (cos q2, sin q2) between E1 and E2 gives

      f(q3) = |r'|^2 C1^2 - 4 (a'.r') C1 C2 + 4 |a'|^2 C2^2 - 4 (a' x r')^2 rho = 0

  (primes: x-y parts; ``C1``, ``C2`` the right-hand sides above, ``rho`` =
  ``u_x^2 + u_y^2``), a trigonometric polynomial of degree 2 in q3 whose
  coefficients are quadratic in ``(|p|^2, p_z)`` (``pieper_table``, once per
  robot). With ``q3 = phi + 2 atan(t)`` it is a real quartic in t, ``phi`` chosen
  per pose so that the leading coefficient is large (no root near t = inf, no
  special case at q3 = pi); its roots come from ``quartic.quartic_roots``
  (Ferrari, element-wise). Real roots are kept and Newton-polished. A pose near
  a double root (two roots within ``NEAR_DOUBLE``, or a complex pair that close to
  real: the workspace boundary, W on axis 1) takes the roots of
  ``z = exp(i q3)`` from the eigenvalues of the companion matrix instead, whose
  rounding decides there which of the two merging branches are listed.
  q2 from the 2x2 linear system, q1 by atan2. With W next to axis 1 (within
  ``AXIS_PAIR`` of the arm size, not on it) the two solutions either side of the
  axis are such a pair, too close in q2, q3 for their roots to tell them apart:
  ``_axis_pairs`` gives each member its own q1 from the pair's first-order geometry.
  Up to 4 solutions. A prismatic joint 3 makes f an ordinary quartic in q3 (fitted
  on 5 nodes), solved alike.

q1 always follows from ``Rz(q1) v_xy = p_xy`` by atan2. If W is on axis 1
(``p_xy = 0``) q1 is free: the atan2 of zeros (or of W's rounding-level offset)
gives a "natural" value, from which ``reference`` picks the representative
with the wrist and the limits; the pose is flagged ``shoulder``. Double roots
(two branches meeting: the arm stretched or folded, or W on the
shoulder-offset cylinder) are merged into one solution and flagged ``boundary``.

Supported joint types for joints 1-3: R-R-R and R-R-P (the Stanford arm);
other combinations are refused with an ``IkcheckError`` naming them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import IkcheckError
from ..model.products import dot, matmul, matvec, norm, solve, vecmat
from .limits import wrap_angle
from .quartic import quartic_roots

__all__ = [
    "ArmModel",
    "ArmSolutions",
    "arm_model",
    "foot_on_z",
    "rows_times",
    "solve_arm",
    "trig_roots",
]

#: Directions closer than this (sine of the angle) are parallel / perpendicular in
#: the structural-case decision. The chain's constants come from D-H tables whose
#: 90-degree twists leave ~6e-17 after cos(); 1e-12 separates that from any real twist.
STRUCTURE_TOL = 1e-12
#: An arm Jacobian whose smallest singular value is below this fraction of its largest
#: at every one of 8 random configurations is rank-deficient by construction (a
#: generic arm is far above it; exact degeneracy leaves ~1e-16).
RANK_TOL = 1e-9
#: Two roots of one equation closer than this (rad, or m for a prismatic joint) are
#: one double root: the two branches are within the ill-conditioning of the pose
#: (an error eps in the equation moves a double root by sqrt(eps) ~ 1e-8), so they
#: are merged and the pose is flagged ``boundary``.
ROOT_MERGE_TOL = 1e-7
#: A discriminant this far below zero (relative to the squared size of the
#: equation's terms) is rounding of a double root, not an unreachable pose; the
#: clamped root then misses the pose by ~1e-12 m, far inside the acceptance test.
DISCRIMINANT_TOL = 1e-12
#: Roots of the general quartic in z = exp(i q3) with | |z| - 1 | below this are
#: candidates for real solutions. The closed form returns simple real roots exactly on
#: the circle; an eigenvalue solver puts them within ~1e-12 of it, and splits a
#: double root (workspace boundary) into a pair ~sqrt(1e-16) = 1e-8 off it. Newton
#: polish and the final FK check decide; a generous bound only costs a few candidates
#: that the check rejects.
CIRCLE_TOL = 1e-5
#: A pose whose quartic has two roots closer than this (rad, or m / scale for a slide),
#: or a complex pair this close to real (``| log |exp(i q3)| |``), is near a double root
#: (workspace boundary, W on axis 1, and up to ~1e-9 m from them). There rounding decides
#: which branches are listed (two merging roots kept apart or merged, a pair within
#: CIRCLE_TOL or not), whatever the method; the eigenvalues of the companion matrix
#: (``_eig_roots``) decide it, so that these poses keep the solutions, flags and names
#: the eigenvalue solver gives them. Elsewhere the closed form's roots are clearly real
#: or clearly complex and the two methods list the same solutions. Two roots of a random
#: pose are this close for ~0.1% of poses (0.05-0.2% on the arms tried).
NEAR_DOUBLE = 1e-3
#: W closer to axis 1 than this (relative to the arm size) and farther than
#: ``ON_AXIS``: the two solutions on either side of the axis share q3 and q2 to ~d (their
#: roots are a pair closer than any root finder resolves, ~1e-8), and differ in q1 by up
#: to pi; ``_axis_pairs`` gives each member of such a pair its own side. 1e-6 is far above
#: the largest distance at which a pair was seen unresolved (1e-9) and far below the size
#: at which the pair's first-order geometry stops holding (~1e-3).
AXIS_PAIR = 1e-6
#: W this close to axis 1 (relative to the arm size) is on it: q1 is free there and
#: ``reference`` chooses it (its ``SHOULDER_FAMILY_TOL``); no side to give.
ON_AXIS = 1e-12
#: A closed-form factorization whose residual (on the scaled quartic, coefficients <= 1)
#: exceeds this also goes to the eigenvalues (never seen; a guard).
FACTOR_RESIDUAL = 1e-12
#: An arm solution must carry W to p within this (m) after the polish: the same bound
#: the reference promises for the TCP. Spurious roots (eigenvalues near the circle,
#: clamped discriminants just outside the workspace) miss by far more.
ARM_ACCEPT = 1e-9
#: Newton iterations of the arm polish (quadratic convergence: from the ~1e-12
#: of the closed forms or eigenvalues, two reach full double precision).
POLISH_ITERATIONS = 3
#: A root whose W is already this close to p (relative to the arm size) is at full
#: double precision (a few ulps of ~1 m) and takes no Newton step.
POLISH_DONE = 1e-15


@dataclass(frozen=True)
class ArmModel:
    """Constants of the arm problem for one robot (see module docstring).

    ``R1, t1`` and ``R2, t2``: rotation (3, 3) and translation (3,) of L1 and L2,
    t1 with the origin moved along axis 1 by ``h`` (``p_z`` is shifted alike).
    ``w`` (3,): W in the frame after J3. ``prismatic3``: joint 3 slides.
    ``scale``: size of the arm (m), for tolerances.
    """

    case: str
    R1: np.ndarray
    t1: np.ndarray
    R2: np.ndarray
    t2: np.ndarray
    w: np.ndarray
    h: float
    prismatic3: bool
    scale: float
    #: ``pieper_table(model)`` for the ``general`` case with a revolute joint 3, else None.
    pieper: tuple | None = None

    @property
    def U(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``u(q3) = U0 + U1 x1 + U2 x2`` with (x1, x2) = (cos q3, sin q3), or (q3, 0)."""
        R2, t2, w = self.R2, self.t2, self.w
        if self.prismatic3:
            return matvec(R2, w) + t2, R2[:, 2], np.zeros(3)
        return (
            R2[:, 2] * w[2] + t2,
            matvec(R2, np.array([w[0], w[1], 0.0])),
            matvec(R2, np.array([-w[1], w[0], 0.0])),
        )

    def u(self, q3: np.ndarray) -> np.ndarray:
        """W in the frame where joint 2 acts, shape (..., 3), for q3 (...)."""
        U0, U1, U2 = self.U
        if self.prismatic3:
            return U0 + q3[..., None] * U1
        return U0 + np.cos(q3)[..., None] * U1 + np.sin(q3)[..., None] * U2


@dataclass
class ArmSolutions:
    """Arm solutions for N points: ``q`` (N, 4, 3) (rad, m for a slide; NaN where not
    ok), ``ok`` (N, 4) the slot holds a root that carries W to p within
    ``ARM_ACCEPT``, ``boundary`` (N,) a double root was merged, ``axis1_distance``
    (N,) distance of W from axis 1 (m), ``near_double`` (N,) the general case's poses
    near a double root (``NEAR_DOUBLE``: their roots are the eigenvalues'), all false
    in the other cases. ``trig`` (N, 4, 3, 2): cos and sin of ``nan_to_num(q)``, for
    the general case with a revolute joint 3 (most of them come from the polish's last
    evaluation, free), else None."""

    q: np.ndarray
    ok: np.ndarray
    boundary: np.ndarray
    axis1_distance: np.ndarray
    near_double: np.ndarray
    trig: np.ndarray | None = None


def _unsupported(kinds: str) -> IkcheckError:
    return IkcheckError(
        f"arm joints {kinds} (joints 1-3, R revolute, P prismatic) are not supported by the "
        "reference solver; supported: R-R-R and R-R-P"
    )


def arm_model(robot, w_arm: np.ndarray) -> ArmModel:
    """Decide the structural case of ``robot``'s arm once (module docstring)."""
    _, L, prismatic = robot.chain
    kinds = "-".join("P" if p else "R" for p in prismatic[:3])
    if prismatic[0] or prismatic[1]:
        raise _unsupported(kinds)
    R1, t1 = L[0][:3, :3], L[0][:3, 3].copy()
    R2, t2 = L[1][:3, :3], L[1][:3, 3]
    w = np.asarray(w_arm, float)
    scale = max(robot.size, float(np.abs(w).max()))  # the wrist offset counts too
    p3 = bool(prismatic[2])
    model = ArmModel("", R1, t1, R2, t2, w, 0.0, p3, scale)
    U0, U1, U2 = model.U
    if norm(U1) + norm(U2) < STRUCTURE_TOL * scale:
        raise IkcheckError(
            "joint 3 does not move the wrist centre (its axis passes through W): "
            "the arm cannot position the wrist"
        )
    _check_rank(model)
    n = R1[:, 2]  # axis 2 in the frame after J1
    r = R1[2, :]  # e3 (axis 1) in the frame where joint 2 acts
    a_dir = matvec(R1.T, t1)
    if abs(n[2]) < STRUCTURE_TOL and max(abs(U1[2]), abs(U2[2])) < STRUCTURE_TOL * scale:
        return _replace(model, case="q1-first")
    if np.hypot(r[0], r[1]) < STRUCTURE_TOL:
        if np.hypot(a_dir[0], a_dir[1]) < STRUCTURE_TOL * scale:
            raise IkcheckError("axes 1 and 2 coincide: the arm cannot position the wrist")
        if max(abs(U1[2]), abs(U2[2])) < STRUCTURE_TOL * scale:
            raise IkcheckError(
                "axes 1 and 2 are parallel and joint 3 does not move the wrist centre along "
                "them: the arm reaches a single height and cannot position the wrist"
            )
        return _replace(model, case="parallel")
    # Axes 1 and 2 not parallel: the foot on axis 1 of their common normal, at height h.
    h, s = foot_on_z(t1, n)
    t1h = t1 - np.array([0.0, 0.0, h])
    gap = norm(t1h + s * n)
    if gap < STRUCTURE_TOL * scale:
        return _replace(model, case="intersecting", t1=t1h, h=h)
    general = _replace(model, case="general", t1=t1h, h=h)
    if p3:
        return general
    return _replace(general, pieper=pieper_table(general))


def _check_rank(model: ArmModel) -> None:
    """Refuse an arm whose joints 1-3 cannot move W in 3 independent directions.

    E.g. three revolute axes through one point (W then stays on a sphere) or a
    prismatic slide along the line to W: such an arm has a continuum of solutions
    or none. Checked on the arm Jacobian at a few fixed random configurations:
    a full-rank arm is singular only on a set of measure zero.
    """
    q = np.random.default_rng(12345).uniform(-np.pi, np.pi, (8, 3))
    W, z, o = arm_forward(model, q)
    J = np.cross(z, W[:, None, :] - o)
    if model.prismatic3:
        J[:, 2, :] = z[:, 2, :]
    sv = np.linalg.svd(J, compute_uv=False)
    if (sv[:, 2] <= RANK_TOL * sv[:, 0]).all():
        raise IkcheckError(
            "joints 1-3 cannot move the wrist centre in three independent directions "
            "(e.g. the three arm axes meet in one point): the arm cannot position the wrist"
        )


def foot_on_z(point: np.ndarray, direction: np.ndarray) -> tuple[float, float]:
    """Common normal of the z axis and the line ``point + s direction``.

    Returns ``(h, s)``: the feet ``(0, 0, h)`` and ``point + s direction``. For a
    line parallel to z, s = 0 and h = point_z.
    """
    dz = direction[2]
    denom = 1.0 - dz * dz
    if denom < 1e-12:
        return float(point[2]), 0.0
    s = -(float(dot(point, direction)) - dz * point[2]) / denom
    return float(point[2] + s * dz), float(s)


def _replace(model: ArmModel, **changes) -> ArmModel:
    fields = dict(model.__dict__)
    fields.update(changes)
    return ArmModel(**fields)


# ---------------------------------------------------------------- root helpers


def trig_roots(kc, ks, k0, size2):
    """Roots of ``kc cos x + ks sin x = k0`` (arrays broadcasting together).

    ``size2`` is the squared size of the equation's terms (scalar), for the
    rounding tolerance of the discriminant. Returns ``(x (..., 2), ok (...),
    double (...))``: the two roots ``atan2(ks, kc) +- delta`` with ``delta`` from
    ``atan2(sqrt(kc^2 + ks^2 - k0^2), k0)``; ``ok`` false where there is no real
    root; ``double`` where the roots were merged (within ``ROOT_MERGE_TOL``).
    Where ``kc = ks = k0 = 0`` the equation holds for every x: the roots are 0.
    """
    base = np.arctan2(ks, kc)
    disc = kc * kc + ks * ks - k0 * k0
    ok = disc >= -DISCRIMINANT_TOL * size2
    delta = np.arctan2(np.sqrt(np.maximum(disc, 0.0)), k0)
    low = delta < ROOT_MERGE_TOL
    high = delta > np.pi - ROOT_MERGE_TOL
    delta = np.where(low, 0.0, np.where(high, np.pi, delta))
    x = np.stack([base + delta, base - delta], axis=-1)
    return x, ok, ok & (low | high)


def _quadratic_roots(b, c, size2):
    """Real roots of ``x^2 + 2 b x + c = 0``: ``(x (..., 2), ok, double)``."""
    disc = b * b - c
    ok = disc >= -DISCRIMINANT_TOL * size2
    sq = np.sqrt(np.maximum(disc, 0.0))
    double = ok & (sq < ROOT_MERGE_TOL)
    sq = np.where(double, 0.0, sq)
    # Stable form: the larger-magnitude root first, the other by Vieta.
    big = -b - np.where(b >= 0, sq, -sq)
    small = np.divide(c, big, out=np.zeros_like(big), where=big != 0)
    x = np.stack([big, np.where(big != 0, small, big)], axis=-1)
    return x, ok, double


# ---------------------------------------------------------------- solver


def solve_arm(model: ArmModel, p: np.ndarray) -> ArmSolutions:
    """All (q1, q2, q3) with ``J1 L1 J2 L2 J3 w = p``; ``p`` (N, 3) in frame B (m)."""
    p = np.asarray(p, float)
    axis1 = np.hypot(p[:, 0], p[:, 1])
    ph = p - np.array([0.0, 0.0, model.h])
    final = None
    if model.case == "general":
        q, ok, boundary, near, trig = _solve_general(model, ph)
        q = np.where(ok[..., None], q, np.nan)
        q, residual, final = _polish_general(model, ph, q, ok, near, trig)
    else:
        solver = {
            "q1-first": _solve_q1_first,
            "intersecting": _solve_intersecting,
            "parallel": _solve_parallel,
        }[model.case]
        q, ok, boundary = solver(model, ph)
        q = np.where(ok[..., None], q, np.nan)
        q, residual = _polish(model, ph, q, ok)
        near = np.zeros(len(p), bool)
    ok = ok & (residual <= ARM_ACCEPT)
    polished = q.copy() if final is not None else None
    if not model.prismatic3:
        q[..., 2] = wrap_angle(q[..., 2])
    q[..., :2] = wrap_angle(q[..., :2])
    return ArmSolutions(
        q=q,
        ok=ok & np.isfinite(q).all(-1),
        boundary=boundary,
        axis1_distance=axis1,
        near_double=near,
        trig=None if final is None else _final_trig(q, polished, *final),
    )


def _final_trig(q, polished, trig, lean):
    """``ArmSolutions.trig`` from the lean polish's last cos and sin ``trig`` (N, 4, 3, 2),
    right at the slots ``lean`` (N, 4) for the values ``polished`` (N, 4, 3): the others,
    and the values the wrap to (-pi, pi] changed, are evaluated here (``q`` the final
    values, NaN read as 0 as the finishing reads them)."""
    # by the bits: the wrap turns -0.0 into +0.0, whose sine is another
    stale = ~lean[..., None] | (q.view(np.int64) != polished.view(np.int64)) | np.isnan(q)
    at = np.nonzero(stale)
    x = np.nan_to_num(q[at])
    trig[at + (0,)] = np.cos(x)
    trig[at + (1,)] = np.sin(x)
    return trig


def _q1_from(v: np.ndarray, p: np.ndarray) -> np.ndarray:
    """q1 with ``Rz(q1) v_xy = p_xy``: atan2 of cross and dot (0 when either is on axis 1)."""
    return np.arctan2(
        v[..., 0] * p[..., 1] - v[..., 1] * p[..., 0], v[..., 0] * p[..., 0] + v[..., 1] * p[..., 1]
    )


def _q2_in_plane(u: np.ndarray, y: np.ndarray) -> np.ndarray:
    """q2 with ``Rz(q2) u_xy = y_xy``."""
    return _q1_from(u, y)


def _norm_eq_q3(model: ArmModel, target2: np.ndarray, extra: np.ndarray | None = None):
    """Roots q3 of ``|u(q3)|^2 + 2 extra . u(q3) = target2`` (extra (3,) or None).

    ``|u|^2 = |w|^2 + |t2|^2 + 2 (R2^T t2) . J3 w`` is linear in (cos, sin) q3 for
    a revolute joint 3 and quadratic in q3 for a prismatic one.
    """
    U0, U1, U2 = model.U
    e = np.zeros(3) if extra is None else extra
    if model.prismatic3:  # |U0 + x U1|^2 + 2 e.(U0 + x U1) = target2, |U1| = 1
        b = dot(U0, U1) + dot(e, U1)
        c = dot(U0, U0) + dot(2 * e, U0) - target2
        # the discriminant b^2 - c is in m^2
        return _quadratic_roots(np.full_like(target2, b), c, model.scale**2)
    size2 = model.scale**4  # kc^2 + ks^2 - k0^2 is in m^4
    # |u|^2 = |U0|^2 + |U1|^2 (= |U2|^2) + 2 c U0.U1 + 2 s U0.U2 (U1 . U2 = 0)
    kc = 2 * (dot(U0, U1) + dot(e, U1))
    ks = 2 * (dot(U0, U2) + dot(e, U2))
    k0 = target2 - (dot(U0, U0) + dot(U1, U1) + dot(2 * e, U0))
    return trig_roots(kc, ks, k0, size2)


def _solve_q1_first(model: ArmModel, p: np.ndarray):
    N = p.shape[0]
    n = model.R1[:, 2].copy()
    n[2] = 0.0
    n /= np.sqrt(dot(n, n))
    U0 = model.U[0]
    # n . v = n . t1 + (R1^T n) . Rz(q2) u = n . t1 + u_z, as R1^T n = e3
    kappa = dot(model.R1[:, 2], model.t1) + U0[2]
    # (Rz(q1) n) . p = kappa: cos q1 (n . p_xy) + sin q1 (n x p_xy)_z = kappa
    kc = n[0] * p[:, 0] + n[1] * p[:, 1]
    ks = n[0] * p[:, 1] - n[1] * p[:, 0]
    q1, ok1, dbl1 = trig_roots(kc, ks, np.full(N, kappa), model.scale**2)  # (N, 2)
    # y = R1^T (Rz(q1)^T p - t1) = Rz(q2) u(q3)
    c1, s1 = np.cos(q1), np.sin(q1)
    px, py, pz = p[:, None, 0], p[:, None, 1], p[:, None, 2]
    local = np.stack([c1 * px + s1 * py, -s1 * px + c1 * py, np.broadcast_to(pz, c1.shape)], -1)
    y = vecmat(local - model.t1, model.R1)  # (N, 2, 3): R1^T x as x @ R1
    q3, ok3, dbl3 = _norm_eq_q3(model, np.einsum("...i,...i->...", y, y))  # (N, 2, 2)
    u = model.u(q3)  # (N, 2, 2, 3)
    q2 = _q2_in_plane(u, y[:, :, None, :])
    q = np.stack(np.broadcast_arrays(q1[:, :, None], q2, q3), -1).reshape(N, 4, 3)
    ok = np.broadcast_to(ok1[:, None, None] & ok3[:, :, None], (N, 2, 2)).reshape(N, 4)
    # A q1 double root with W on axis 1 is the shoulder family, not a boundary.
    on_axis = np.hypot(kc, ks) < ROOT_MERGE_TOL * model.scale
    boundary = dbl1 & ~on_axis | (dbl3 & ok3 & ok1[:, None]).any(-1)
    return q, ok, boundary


def _solve_intersecting(model: ArmModel, p: np.ndarray):
    N = p.shape[0]
    t1 = model.t1
    a = matvec(model.R1.T, t1)  # along axis 2: a = (0, 0, a_z)
    # E1: |u|^2 + 2 a_z u_z = |p|^2 - |t1|^2
    target = np.einsum("ij,ij->i", p, p) - dot(t1, t1)
    q3, ok3, dbl3 = _norm_eq_q3(model, target, extra=np.array([0.0, 0.0, a[2]]))  # (N, 2)
    u = model.u(q3)  # (N, 2, 3)
    r = model.R1[2, :]
    # E2: r . Rz(q2) u = p_z - t1_z
    kc = r[0] * u[..., 0] + r[1] * u[..., 1]
    ks = r[1] * u[..., 0] - r[0] * u[..., 1]
    k0 = p[:, None, 2] - t1[2] - r[2] * u[..., 2]
    q2, ok2, dbl2 = trig_roots(kc, ks, k0, model.scale**2)  # (N, 2, 2)
    q3b = np.broadcast_to(q3[:, :, None], q2.shape)
    v = _v(model, q2, q3b)
    q1 = _q1_from(v, p[:, None, None, :])
    q = np.stack([q1, q2, q3b], -1).reshape(N, 4, 3)
    ok = np.broadcast_to(ok3[:, None, None] & ok2[:, :, None], (N, 2, 2)).reshape(N, 4)
    boundary = dbl3 | (dbl2 & ok2 & ok3[:, None]).any(-1)
    return q, ok, boundary


def _solve_parallel(model: ArmModel, p: np.ndarray):
    N = p.shape[0]
    t1 = model.t1
    rz = model.R1[2, 2]  # +-1
    U0, U1, U2 = model.U
    # E2: rz u_z(q3) = p_z - t1_z
    k0 = (p[:, 2] - t1[2]) / rz - U0[2]
    if model.prismatic3:
        x = k0 / U1[2]
        q3 = np.stack([x, np.full(N, np.nan)], -1)
        ok3 = np.stack([np.ones(N, bool), np.zeros(N, bool)], -1)
        dbl3 = np.zeros(N, bool)
    else:
        q3, ok3, dbl3 = trig_roots(np.full(N, U1[2]), np.full(N, U2[2]), k0, model.scale**2)
        ok3 = np.stack([ok3, ok3], -1)
    u = model.u(np.nan_to_num(q3))
    a = matvec(model.R1.T, t1)
    # E1: 2 a . Rz(q2) u = |p|^2 - |u|^2 - |t1|^2
    kc = 2 * (a[0] * u[..., 0] + a[1] * u[..., 1])
    ks = 2 * (a[1] * u[..., 0] - a[0] * u[..., 1])
    k0 = (
        np.einsum("ij,ij->i", p, p)[:, None]
        - np.einsum("...i,...i->...", u, u)
        - dot(t1, t1)
        - 2 * a[2] * u[..., 2]
    )
    q2, ok2, dbl2 = trig_roots(kc, ks, k0, model.scale**4)
    q3b = np.broadcast_to(q3[:, :, None], q2.shape)
    v = _v(model, q2, np.nan_to_num(q3b))
    q1 = _q1_from(v, p[:, None, None, :])
    q = np.stack([q1, q2, q3b], -1).reshape(N, 4, 3)
    # ok3 (N, 2) per q3 root, ok2 (N, 2) per q3 root (both q2 roots share it)
    ok = np.repeat((ok3 & ok2)[:, :, None], 2, -1).reshape(N, 4)
    boundary = dbl3 | (dbl2 & ok2 & ok3).any(-1)
    return q, ok, boundary


def _v(model: ArmModel, q2: np.ndarray, q3: np.ndarray) -> np.ndarray:
    """W in the frame after J1: ``R1 Rz(q2) u(q3) + t1``, shape (..., 3)."""
    u = model.u(q3)
    c, s = np.cos(q2), np.sin(q2)
    ru = np.stack([c * u[..., 0] - s * u[..., 1], s * u[..., 0] + c * u[..., 1], u[..., 2]], -1)
    return vecmat(ru, model.R1.T) + model.t1


def _pieper_terms(model: ArmModel, p: np.ndarray, q3: np.ndarray):
    """Coefficients of E1, E2 at q3: ``(A1, B1, C1), (A2, B2, C2)`` and ``u``.

    ``p`` broadcasts against ``q3[..., None]``.
    """
    u = model.u(q3)
    t1 = model.t1
    a = matvec(model.R1.T, t1)
    r = model.R1[2, :]
    ux, uy, uz = u[..., 0], u[..., 1], u[..., 2]
    A1 = 2 * (a[0] * ux + a[1] * uy)
    B1 = 2 * (a[1] * ux - a[0] * uy)
    C1 = (
        np.einsum("...i,...i->...", p, p)
        - np.einsum("...i,...i->...", u, u)
        - dot(t1, t1)
        - 2 * a[2] * uz
    )
    A2 = r[0] * ux + r[1] * uy
    B2 = r[1] * ux - r[0] * uy
    C2 = p[..., 2] - t1[2] - r[2] * uz
    return (A1, B1, C1), (A2, B2, C2), u


def _pieper_f(model: ArmModel, p: np.ndarray, q3: np.ndarray) -> np.ndarray:
    """The eliminant f(q3) of the module docstring; ``p`` (..., 3), ``q3`` (...)."""
    (_, _, C1), (_, _, C2), u = _pieper_terms(model, p, q3)
    a = matvec(model.R1.T, model.t1)
    r = model.R1[2, :]
    aa, rr = a[0] ** 2 + a[1] ** 2, r[0] ** 2 + r[1] ** 2
    ar = a[0] * r[0] + a[1] * r[1]
    axr = a[0] * r[1] - a[1] * r[0]
    rho = u[..., 0] ** 2 + u[..., 1] ** 2
    return rr * C1 * C1 - 4 * ar * C1 * C2 + 4 * aa * C2 * C2 - 4 * axr * axr * rho


def _solve_general(model: ArmModel, p: np.ndarray):
    """The general case (module docstring) for points p (N, 3): ``(q (N, 4, 3), candidate
    (N, 4), boundary (N,) all false, near_double (N,), trig)``. q3 from the closed-form
    roots, or for the poses near a double root from the companion-matrix eigenvalues
    (``NEAR_DOUBLE``); q2 from the 2x2 system, q1 by atan2. ``trig``: ``(cos q2, sin q2,
    cos q3, sin q3)`` (N, 4) each (q3's None for a sliding joint 3), right for the poses
    not near a double root (the others' q may change after them: ``_axis_pairs``)."""
    N = p.shape[0]
    if model.prismatic3:
        coef = _poly_coefficients(model, p)
        re, im, residual = quartic_roots(*coef.T)  # leading coefficient r_x^2 + r_y^2 > 0
        cand = np.abs(im) < CIRCLE_TOL * (1 + np.abs(re))
        hard = _near_double(re / model.scale, re, im, None, residual)
        q3 = _newton_f(model, p, re)
        trig3 = None
    else:
        coef = _trig_coefficients(model, p)
        q3, cand, hard = _trig_roots4(coef)
        q3, *trig3 = _newton_trig(coef, q3)
    rows = np.nonzero(hard)[0]
    if rows.size:  # near a double root: the eigenvalues decide (NEAR_DOUBLE)
        q3[rows], cand[rows] = _eig_roots(model, p[rows])
    q, trig = _q21_from_q3(model, p, q3, trig3, hard if rows.size else None)
    axis = np.hypot(p[:, 0], p[:, 1])
    rows = np.nonzero(hard & (axis > ON_AXIS * model.scale) & (axis < AXIS_PAIR * model.scale))[0]
    if rows.size:  # W next to axis 1: each member of a close pair on its own side
        q[rows] = _axis_pairs(model, p[rows], q[rows], cand[rows])
    return q, cand, np.zeros(N, bool), hard, trig


def _q21_from_q3(model: ArmModel, p: np.ndarray, q3: np.ndarray, trig3=None, stale=None):
    """(q1, q2, q3) (N, 4, 3) for roots q3 (N, 4): q2 from the 2x2 system of E1, E2, q1
    by atan2; and ``(cos q2, sin q2, cos q3, sin q3)`` (q3's None for a sliding joint 3).
    ``trig3``: ``(cos q3, sin q3)`` when at hand (``_newton_trig``'s), right but for the
    poses ``stale`` (N,) (bool, or None: all right).

    Element-wise on (N, 4) arrays: the operations of ``_pieper_terms`` and ``_v`` on the
    stacked (N, 4, 3) vectors, in their order, so the same bits without the stacks.
    Their 3-term sums are spelt out: ``einsum``'s of ``|p|^2`` and ``|u|^2`` as
    ``(x0 x0 + x2 x2) + x1 x1`` (its two-lane order, checked bit for bit), ``vecmat``'s
    as ``((0 + x0 m0) + x1 m1) + x2 m2``.
    """
    U0, U1, U2 = model.U
    R1, t1 = model.R1, model.t1
    a = matvec(R1.T, t1)
    r = R1[2, :]
    if model.prismatic3:  # u = U0 + q3 U1 (``ArmModel.u``)
        ux, uy, uz = (U0[k] + q3 * U1[k] for k in range(3))
        c3 = s3 = None
    else:
        if trig3 is None:
            c3, s3 = np.cos(q3), np.sin(q3)
        else:
            c3, s3 = trig3
            if stale is not None:
                c3[stale], s3[stale] = np.cos(q3[stale]), np.sin(q3[stale])
        ux, uy, uz = ((U0[k] + c3 * U1[k]) + s3 * U2[k] for k in range(3))
    px, py, pz = (p[:, k, None] for k in range(3))
    pp = (px * px + pz * pz) + py * py
    uu = (ux * ux + uz * uz) + uy * uy
    # E1: A1 c2 + B1 s2 = C1, E2: A2 c2 + B2 s2 = C2 (``_pieper_terms``)
    A1 = 2 * (a[0] * ux + a[1] * uy)
    B1 = 2 * (a[1] * ux - a[0] * uy)
    C1 = pp - uu - dot(t1, t1) - 2 * a[2] * uz
    A2 = r[0] * ux + r[1] * uy
    B2 = r[1] * ux - r[0] * uy
    C2 = pz - t1[2] - r[2] * uz
    det = A1 * B2 - A2 * B1
    c2 = C1 * B2 - C2 * B1
    s2 = A1 * C2 - A2 * C1
    sgn = np.where(det < 0, -1.0, 1.0)
    q2 = np.arctan2(sgn * s2, sgn * c2)
    # v = R1 Rz(q2) u + t1 (``_v``), only its x and y: q1 = atan2 of cross and dot with p
    c, s = np.cos(q2), np.sin(q2)
    ru = (c * ux - s * uy, s * ux + c * uy, uz)
    vx, vy = (((ru[0] * R1[i, 0] + 0.0) + ru[1] * R1[i, 1]) + ru[2] * R1[i, 2] + t1[i] for i in range(2))
    q1 = np.arctan2(vx * py - vy * px, vx * px + vy * py)
    return np.stack([q1, q2, q3], -1), (c, s, c3, s3)


#: The three ways of splitting 4 root slots into 2 pairs.
_PAIRINGS = ((0, 1, 2, 3), (0, 2, 1, 3), (0, 3, 1, 2))


def _axis_pairs(model: ArmModel, p: np.ndarray, q: np.ndarray, cand: np.ndarray):
    """Both sides of axis 1 for the close root pairs of poses with W next to the axis.

    There the two solutions of a pair have (q2, q3) within ~d (W's distance from the
    axis) of each other and q1 far apart, so their q3 roots (a near-double root, found
    to ~1e-8 at best) cannot tell which q1 each has: both slots may land on one side. At
    a point ``c`` = (q2, q3) of the pair, ``v(c + D) = v(c) + L D`` to first order with
    ``L = dv/d(q2, q3)`` (v = W in the frame after J1), and ``Rz(q1) v = p`` needs
    ``n . (Rz(q1)^T p - v(c)) = 0`` with ``n`` the normal of L's columns: a trig
    equation in q1 whose two roots are the two sides. It does not depend on where in the
    pair c is, to first order (n is orthogonal to L), so the roots' error does not enter.
    Each side's D is then the least-squares solution of ``L D = Rz(q1)^T p - v(c)``; the
    arm polish finishes. ``p`` (M, 3), ``q`` (M, 4, 3), ``cand`` (M, 4); returns q,
    changed only in the slots of pairs (two candidates closer than NEAR_DOUBLE in q3)
    whose trig equation has real roots (the others keep their roots).
    """
    q = q.copy()
    d3 = np.abs(wrap_angle(q[:, :, None, 2] - q[:, None, :, 2]))  # (M, 4, 4)
    close = cand[:, :, None] & cand[:, None, :] & (d3 < NEAR_DOUBLE)
    pairs = np.array(_PAIRINGS)  # (3, 4): slots (i, j) and (k, m) of each pairing
    i, j, k, m = pairs.T
    # The pairing with the most close pairs, then the tightest (3 pairings per row).
    badness = 1e3 * (2 - close[:, i, j] - close[:, k, m]) + d3[:, i, j] + d3[:, k, m]
    chosen = pairs[np.argmin(badness, axis=-1)]  # (M, 4)
    for first, second in ((0, 1), (2, 3)):
        a, b = chosen[:, first], chosen[:, second]
        r = np.nonzero(close[np.arange(len(q)), a, b])[0]
        if r.size:
            a, b = a[r], b[r]
            qa, qb, ok = _two_sides(model, p[r], q[r, a])
            q[r[ok], a[ok]], q[r[ok], b[ok]] = qa[ok], qb[ok]
    return q


def _two_sides(model: ArmModel, p: np.ndarray, qc: np.ndarray):
    """The two solutions near the pair point qc (M, 3) (``_axis_pairs``): ``(qa, qb, ok)``,
    (M, 3) each and (M,): ok false where the trig equation in q1 has no real root."""
    v, J = _forward_lean(model, np.zeros(len(qc)), qc[:, 1], qc[:, 2])  # q1 = 0: W is v
    v = np.stack(v, -1)
    L = np.array([[J[r][c] for c in (1, 2)] for r in range(3)]).transpose(2, 0, 1)  # (M, 3, 2)
    n = np.cross(L[:, :, 0], L[:, :, 1])
    n = n / np.linalg.norm(n, axis=-1, keepdims=True)
    # n . Rz(q1)^T p = kc cos q1 + ks sin q1 + n_z p_z = n . v(c)
    kc = n[:, 0] * p[:, 0] + n[:, 1] * p[:, 1]
    ks = n[:, 0] * p[:, 1] - n[:, 1] * p[:, 0]
    k0 = np.einsum("ni,ni->n", n, v) - n[:, 2] * p[:, 2]
    # no real root (relative to the equation's own size, ~d): not two sides, keep the roots
    q1, ok, _ = trig_roots(kc, ks, k0, kc * kc + ks * ks)
    LtL = np.einsum("nki,nkj->nij", L, L)
    sides = []
    for side in range(2):
        c, s = np.cos(q1[:, side]), np.sin(q1[:, side])
        local = np.stack([c * p[:, 0] + s * p[:, 1], c * p[:, 1] - s * p[:, 0], p[:, 2]], -1)
        D = solve(LtL, np.einsum("nki,nk->ni", L, local - v))  # fixed order, no LAPACK
        sides.append(np.stack([q1[:, side], qc[:, 1] + D[:, 0], qc[:, 2] + D[:, 1]], -1))
    return sides[0], sides[1], ok


def _poly_coefficients(model: ArmModel, p: np.ndarray) -> np.ndarray:
    """f as an ordinary quartic in a sliding q3, (N, 5) highest first: fitted on 5
    Chebyshev nodes (exact for a quartic, to rounding)."""
    N = p.shape[0]
    nodes = model.scale * 2.0 * np.cos(np.pi * (np.arange(5) + 0.5) / 5)
    vals = _pieper_f(model, p[:, None, :], np.broadcast_to(nodes, (N, 5)))
    V = np.vander(nodes, 5)  # columns x^4 .. x^0
    return rows_times(vals, np.linalg.inv(V).T)


def _eig_roots(model: ArmModel, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Roots q3 (N, 4) of f and the candidates (N, 4) by the eigenvalues of the companion
    matrix, Newton-polished: for the poses near a double root (``NEAR_DOUBLE``)."""
    N = p.shape[0]
    if model.prismatic3:
        coef = _poly_coefficients(model, p)
        lead = coef[:, :1]
        comp = np.zeros((N, 4, 4))
        comp[:, 0, :] = -coef[:, 1:] / lead
        comp[:, 1:, :3] = np.eye(3)
        roots = np.linalg.eigvals(comp)
        cand = np.abs(roots.imag) < CIRCLE_TOL * (1 + np.abs(roots.real))
        q3 = roots.real
    else:
        # f(q3) = sum_{k=-2..2} c_k exp(i k q3): 5 samples give the c_k exactly (DFT).
        th = 2 * np.pi * np.arange(5) / 5
        vals = _pieper_f(model, p[:, None, :], np.broadcast_to(th, (N, 5)))
        ks = np.arange(-2, 3)
        c = rows_times(vals, np.exp(-1j * np.outer(th, ks)) / 5)  # (N, 5): c_{-2} .. c_2
        # z^2 f = c_2 z^4 + c_1 z^3 + c_0 z^2 + c_{-1} z + c_{-2}
        lead = c[:, 4:5]
        comp = np.zeros((N, 4, 4), complex)
        comp[:, 0, :] = -c[:, 3::-1] / lead
        comp[:, 1:, :3] = np.eye(3)
        roots = np.linalg.eigvals(comp)
        cand = np.abs(np.abs(roots) - 1) < CIRCLE_TOL
        q3 = np.angle(roots)
    return _newton_f(model, p, q3), cand


def _lin_times(x, y) -> np.ndarray:
    """The product of two forms ``x0 + x1 cos q + x2 sin q`` (3,) as the coefficients (5,)
    of ``1, cos q, sin q, cos 2q, sin 2q``."""
    return np.array(
        [
            x[0] * y[0] + 0.5 * (x[1] * y[1] + x[2] * y[2]),
            x[0] * y[1] + x[1] * y[0],
            x[0] * y[2] + x[2] * y[0],
            0.5 * (x[1] * y[1] - x[2] * y[2]),
            0.5 * (x[1] * y[2] + x[2] * y[1]),
        ]
    )


def pieper_table(model: ArmModel) -> tuple[np.ndarray, tuple[float, float, float]]:
    """The eliminant f of the module docstring as a function of the pose (revolute joint 3).

    With ``P2 = |p|^2`` and ``z = p_z - t1_z`` (the only ways p enters E1, E2):
    ``C1 = P2 - K1(q3)``, ``C2 = z - K2(q3)`` with K1, K2 of degree 1 in (cos, sin) q3,
    so ``f = F0 + P2 F1 + z F2 + rr P2^2 - 4 ar P2 z + 4 aa z^2``, F0 of degree 2. Returns
    ``(F (3, 5), (rr, ar, aa))``: rows F0, F1, F2 as coefficients of ``1, cos q3,
    sin q3, cos 2q3, sin 2q3``. The degree-2 coefficients do not depend on the pose.
    """
    U0, U1, U2 = model.U
    t1 = model.t1
    a = matvec(model.R1.T, t1)
    r = model.R1[2, :]
    rr, ar, aa = r[0] ** 2 + r[1] ** 2, a[0] * r[0] + a[1] * r[1], a[0] ** 2 + a[1] ** 2
    axr = a[0] * r[1] - a[1] * r[0]
    uz = np.array([U0[2], U1[2], U2[2]])
    # |u|^2 = |U0|^2 + |U1|^2 + 2 U0.U1 cos + 2 U0.U2 sin (|U1| = |U2|, U1 . U2 = 0)
    uu = np.array([dot(U0, U0) + dot(U1, U1), dot(2 * U0, U1), dot(2 * U0, U2)])
    K1 = uu + 2 * a[2] * uz + np.array([dot(t1, t1), 0.0, 0.0])
    K2 = r[2] * uz
    ux, uy = np.array([U0[0], U1[0], U2[0]]), np.array([U0[1], U1[1], U2[1]])
    rho = _lin_times(ux, ux) + _lin_times(uy, uy)  # u_x^2 + u_y^2
    F0 = (
        rr * _lin_times(K1, K1)
        - 4 * ar * _lin_times(K1, K2)
        + 4 * aa * _lin_times(K2, K2)
        - 4 * axr * axr * rho
    )
    F1 = np.concatenate([-2 * rr * K1 + 4 * ar * K2, [0.0, 0.0]])
    F2 = np.concatenate([4 * ar * K1 - 8 * aa * K2, [0.0, 0.0]])
    return np.stack([F0, F1, F2]), (float(rr), float(ar), float(aa))


def _trig_coefficients(model: ArmModel, p: np.ndarray) -> tuple:
    """f(q3) = A0 + A1 cos q3 + B1 sin q3 + A2 cos 2q3 + B2 sin 2q3 for points p (N, 3):
    ``(A0, A1, B1, A2, B2)``, each (N,) (A2, B2 do not depend on p)."""
    assert model.pieper is not None  # the general case with a revolute joint 3
    F, (rr, ar, aa) = model.pieper
    P2 = p[:, 0] * p[:, 0] + p[:, 1] * p[:, 1] + p[:, 2] * p[:, 2]
    z = p[:, 2] - model.t1[2]
    A0 = F[0, 0] + P2 * F[1, 0] + z * F[2, 0] + (rr * P2 - 4 * ar * z) * P2 + 4 * aa * z * z
    A1 = F[0, 1] + P2 * F[1, 1] + z * F[2, 1]
    B1 = F[0, 2] + P2 * F[1, 2] + z * F[2, 2]
    A2 = np.full_like(A0, F[0, 3])
    B2 = np.full_like(A0, F[0, 4])
    return A0, A1, B1, A2, B2


#: Sample angles of f (rad): the one where |f| is largest becomes t = tan(.../2) = inf.
_SAMPLES = 2 * np.pi * np.arange(5) / 5
_SAMPLE_TRIG = np.stack(
    [np.cos(_SAMPLES), np.sin(_SAMPLES), np.cos(2 * _SAMPLES), np.sin(2 * _SAMPLES)]
)


def _trig_roots4(coef: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The (near-)real roots q3 of the trigonometric quartic ``coef`` (``_trig_coefficients``).

    With ``q3 = phi + 2 atan(t)`` f is ``P(t) / (1 + t^2)^2`` for a real quartic P whose
    leading coefficient is ``f(phi + pi)``. ``phi + pi`` is the sample of ``_SAMPLES``
    where |f| is largest: by Parseval over the 5 samples that is at least the size of
    f's coefficients, so P keeps degree 4 and no root is near ``t = inf`` (q3 = pi is
    no special case). Returns ``(q3 (N, 4), candidate (N, 4))``: each root's real part
    and whether it is within ``CIRCLE_TOL`` of real (``| |exp(i q3)| - 1 |``, as for the
    roots in z = exp(i q3)), a double root as two candidates.
    """
    A0, A1, B1, A2, B2 = coef
    cs, sn, c2, s2 = _SAMPLE_TRIG
    vals = A0[:, None] + A1[:, None] * cs + B1[:, None] * sn + A2[:, None] * c2 + B2[:, None] * s2
    j = np.argmax(np.abs(vals), axis=1)
    cphi, sphi = -cs[j], -sn[j]  # phi = sample - pi
    c2phi, s2phi = c2[j], s2[j]
    A1r = A1 * cphi + B1 * sphi
    B1r = B1 * cphi - A1 * sphi
    A2r = A2 * c2phi + B2 * s2phi
    B2r = B2 * c2phi - A2 * s2phi
    lead = A0 - A1r + A2r
    good = lead != 0  # f identically 0: no isolated root
    re, im, residual = quartic_roots(
        np.where(good, lead, 1.0),
        2 * B1r - 4 * B2r,
        2 * A0 - 6 * A2r,
        2 * B1r + 4 * B2r,
        A0 + A1r + A2r,
    )
    # exp(i (q3 - phi)) = (1 + i t) / (1 - i t): its modulus and angle for t = re + i im
    mod = np.sqrt(((1 - im) ** 2 + re * re) / ((1 + im) ** 2 + re * re))
    cand = (np.abs(mod - 1) < CIRCLE_TOL) & good[:, None]
    phi = _SAMPLES[j] - np.pi
    q3 = phi[:, None] + np.arctan2(2 * re, 1 - re * re - im * im)
    return q3, cand, _near_double(q3, re, im, mod, residual)


def _near_double(x, re, im, mod, residual) -> np.ndarray:
    """(N,) the poses whose roots x (N, 4) have two closer than ``NEAR_DOUBLE`` or a
    complex pair (``mod`` = |exp(i x)|, or None for a real variable) within it of real."""
    if mod is None:
        off = np.abs(im) / (1 + np.abs(re))
    else:
        off = np.abs(np.log(mod))
    hard = ((im != 0) & (off < NEAR_DOUBLE)).any(-1) | ~(residual <= FACTOR_RESIDUAL)
    real = im == 0
    for i in range(4):  # the 6 pairs of 4 roots, not a loop over poses
        for j in range(i + 1, 4):
            d = x[:, j] - x[:, i] if mod is None else wrap_angle(x[:, j] - x[:, i])
            hard |= real[:, i] & real[:, j] & (np.abs(d) < NEAR_DOUBLE)
    return hard


def _newton_trig(coef: tuple, q3: np.ndarray) -> np.ndarray:
    """Two Newton steps on the trigonometric quartic ``coef`` for roots q3 (N, 4), each
    clipped to 0.1 rad and kept only where it does not increase |f|: at a double root
    (workspace boundary, shoulder singularity) both f and f' are rounding noise there,
    and their ratio is no step. Returns q3 and its cos and sin (computed on the way)."""
    A0, A1, B1, A2, B2 = (x[:, None] for x in coef)

    def f_and_df(q):
        c, s = np.cos(q), np.sin(q)
        c2, s2 = c * c - s * s, 2 * c * s
        f = A0 + A1 * c + B1 * s + A2 * c2 + B2 * s2
        return f, B1 * c - A1 * s + 2 * (B2 * c2 - A2 * s2), c, s

    f, df, c, s = f_and_df(q3)
    for _ in range(2):
        dq = np.divide(f, df, out=np.zeros_like(f), where=np.abs(df) > 0)
        q_new = q3 - np.clip(dq, -0.1, 0.1)
        f_new, df_new, c_new, s_new = f_and_df(q_new)
        better = np.abs(f_new) <= np.abs(f)
        q3 = np.where(better, q_new, q3)
        f, df = np.where(better, f_new, f), np.where(better, df_new, df)
        c, s = np.where(better, c_new, c), np.where(better, s_new, s)
    return q3, c, s


def rows_times(X: np.ndarray, C: np.ndarray) -> np.ndarray:
    """``X @ C`` for a batch of rows X (N, k) and a constant C (k, m), row by row.

    A sum over k in a fixed order: every row's result is independent of N. (One
    BLAS gemm of an (N, k) matrix is not: its kernels round a row differently
    depending on where it falls in the blocking, ~1e-15, enough to move a root
    across a threshold and change a pose's solutions with the rest of its batch.)
    """
    out = X[:, 0, None] * C[0]
    for j in range(1, C.shape[0]):  # a loop over the k terms of the sum, not over rows
        out = out + X[:, j, None] * C[j]
    return out


def _newton_f(model: ArmModel, p: np.ndarray, q3: np.ndarray) -> np.ndarray:
    """Polish roots of f by Newton steps with a central-difference derivative."""
    step = 1e-6
    for _ in range(2):
        f0 = _pieper_f(model, p[:, None, :], q3)
        df = (
            _pieper_f(model, p[:, None, :], q3 + step) - _pieper_f(model, p[:, None, :], q3 - step)
        ) / (2 * step)
        dq = np.divide(f0, df, out=np.zeros_like(f0), where=np.abs(df) > 0)
        q3 = q3 - np.clip(dq, -0.1, 0.1)
    return q3


def arm_forward(model: ArmModel, q: np.ndarray):
    """W and the joint frames of the arm: ``q`` (..., 3) -> ``(W (..., 3), z (..., 3, 3),
    o (..., 3, 3))``: W in frame B (with the axis-1 shift), axis directions and
    origins of joints 1..3 (z[..., i, :], o[..., i, :])."""
    q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2]
    c1, s1 = np.cos(q1), np.sin(q1)
    Rz1 = _rz(c1, s1)
    R_a = matmul(Rz1, model.R1)  # rotation of the frame where joint 2 acts
    o2 = np.einsum("...ij,j->...i", Rz1, model.t1)
    Rz2 = _rz(np.cos(q2), np.sin(q2))
    R_a2 = matmul(R_a, Rz2)
    R_b = matmul(R_a2, model.R2)  # frame where joint 3 acts
    o3 = o2 + np.einsum("...ij,j->...i", R_a2, model.t2)
    if model.prismatic3:
        wl = model.w + q3[..., None] * np.array([0.0, 0.0, 1.0])
    else:
        c3, s3 = np.cos(q3), np.sin(q3)
        w = model.w
        wl = np.stack([c3 * w[0] - s3 * w[1], s3 * w[0] + c3 * w[1], np.full_like(c3, w[2])], -1)
    W = o3 + np.einsum("...ij,...j->...i", R_b, wl)
    z = np.stack([np.broadcast_to([0.0, 0.0, 1.0], o2.shape), R_a[..., :, 2], R_b[..., :, 2]], -2)
    o = np.stack([np.zeros_like(o2), o2, o3], -2)
    return W, z, o


def _rz(c, s):
    R = np.zeros((*np.shape(c), 3, 3))
    R[..., 0, 0] = c
    R[..., 0, 1] = -s
    R[..., 1, 0] = s
    R[..., 1, 1] = c
    R[..., 2, 2] = 1.0
    return R


def _polish(
    model: ArmModel, p: np.ndarray, q: np.ndarray, ok: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Newton steps on ``W(q) = p`` (3 equations, 3 unknowns, least squares).

    Returns the polished q and the final distance |W(q) - p| (N, 4), inf where not ok.
    """
    q = q.copy()
    residual = np.full(ok.shape, np.inf)
    idx = np.nonzero(ok)
    if idx[0].size == 0:
        return q, residual
    qs = q[idx]
    target = p[idx[0]]
    W, z, o = arm_forward(model, qs)
    for _ in range(POLISH_ITERATIONS):
        # Only the roots not yet at full precision take a step.
        act = np.nonzero(np.linalg.norm(W - target, axis=-1) > POLISH_DONE * model.scale)[0]
        if act.size == 0:
            break
        Wa, za, oa = W[act], z[act], o[act]
        J = np.cross(za, Wa[..., None, :] - oa)  # (M, 3 joints, 3)
        if model.prismatic3:
            J[:, 2, :] = za[:, 2, :]
        J = np.swapaxes(J, -1, -2)  # (M, 3 eq, 3 joints)
        qs[act] = qs[act] + _lstsq3(J, target[act] - Wa)
        W[act], z[act], o[act] = arm_forward(model, qs[act])
    residual[idx] = np.linalg.norm(W - target, axis=-1)
    q[idx] = qs
    return q, residual


def _forward_lean(model: ArmModel, q1, q2, q3):
    """W and the arm Jacobian of joint values q1, q2, q3 (each (M,)), element-wise:
    ``(W, J)`` with W a list of 3 arrays (frame B, axis-1 shift) and ``J[i][j]`` = d W_i /
    d q_j: the quantities of ``arm_forward`` and ``_polish``'s cross products, computed in
    the frame after J1 on 1-D arrays (no stacks of 3x3 products), then turned by Rz(q1)."""
    W, parts = _wrist_lean(model, q1, q2, q3)
    return W, _jacobian_lean(model, W, *parts)


def _wrist_lean(model: ArmModel, q1, q2, q3, trig=None):
    """W of ``_forward_lean`` alone: ``(W, parts)``, parts = ``(c1, s1, c2, s2, c3, s3,
    v)`` the values ``_jacobian_lean`` takes besides W (cos and sin of the joints, c3 and
    s3 None for a slide; v = W in the frame after J1). ``trig``: ``(cos q2, sin q2,
    cos q3, sin q3)`` when at hand."""
    R2, t2, w = model.R2, model.t2, model.w
    if trig is None:
        c2, s2 = np.cos(q2), np.sin(q2)
        c3, s3 = (None, None) if model.prismatic3 else (np.cos(q3), np.sin(q3))
    else:
        c2, s2, c3, s3 = trig
    if model.prismatic3:
        wl = [w[0], w[1], w[2] + q3]
    else:
        wl = [c3 * w[0] - s3 * w[1], s3 * w[0] + c3 * w[1], w[2]]
    u = [R2[i, 0] * wl[0] + R2[i, 1] * wl[1] + R2[i, 2] * wl[2] + t2[i] for i in range(3)]
    v = _r1_rz2(model.R1, c2, s2, u, model.t1)  # W in the frame after J1
    c1, s1 = np.cos(q1), np.sin(q1)
    W = [c1 * v[0] - s1 * v[1], s1 * v[0] + c1 * v[1], v[2]]
    return W, (c1, s1, c2, s2, c3, s3, v)


def _r1_rz2(R1, c2, s2, x, shift):
    """``R1 Rz(q2) x + shift`` entry by entry (x, shift: 3 arrays or numbers)."""
    y = [c2 * x[0] - s2 * x[1], s2 * x[0] + c2 * x[1], x[2]]
    return [R1[i, 0] * y[0] + R1[i, 1] * y[1] + R1[i, 2] * y[2] + shift[i] for i in range(3)]


def _jacobian_lean(model: ArmModel, W, c1, s1, c2, s2, c3, s3, v):
    """The arm Jacobian ``J[i][j]`` of ``_forward_lean`` from ``_wrist_lean``'s values
    (c3, s3 not needed: they are in v)."""
    R1, t1, R2, t2 = model.R1, model.t1, model.R2, model.t2
    z3 = _r1_rz2(R1, c2, s2, R2[:, 2], (0.0, 0.0, 0.0))
    col2 = _cross(R1[:, 2], [v[i] - t1[i] for i in range(3)])  # axis 2 through t1
    if model.prismatic3:
        col3 = z3
    else:
        o3 = _r1_rz2(R1, c2, s2, t2, t1)
        col3 = _cross(z3, [v[i] - o3[i] for i in range(3)])
    cols = [
        [-W[1], W[0], 0.0],  # e3 x W
        [c1 * col2[0] - s1 * col2[1], s1 * col2[0] + c1 * col2[1], col2[2]],
        [c1 * col3[0] - s1 * col3[1], s1 * col3[0] + c1 * col3[1], col3[2]],
    ]
    return [[cols[j][i] for j in range(3)] for i in range(3)]


def _take(values, rows):
    """``values`` (a nested list or tuple of arrays and numbers) at ``rows``, numbers kept."""
    if isinstance(values, (list, tuple)):
        return type(values)(_take(x, rows) for x in values)
    return values[rows] if np.ndim(values) else values


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _solve3(J, r):
    """``J^-1 r`` for 3x3 systems given entry by entry (``J[i][j]``, ``r[i]`` arrays) by
    the adjugate; 0 where J is singular."""
    C = [
        [
            J[(i + 1) % 3][(j + 1) % 3] * J[(i + 2) % 3][(j + 2) % 3]
            - J[(i + 1) % 3][(j + 2) % 3] * J[(i + 2) % 3][(j + 1) % 3]
            for j in range(3)
        ]
        for i in range(3)
    ]  # cofactors
    det = J[0][0] * C[0][0] + J[0][1] * C[0][1] + J[0][2] * C[0][2]
    inv = np.divide(1.0, det, out=np.zeros_like(det), where=det != 0)
    return [(C[0][j] * r[0] + C[1][j] * r[1] + C[2][j] * r[2]) * inv for j in range(3)]


def _polish_general(model: ArmModel, p, q, ok, near, trig):
    """``_polish`` for the general case: the poses ``near`` (N,) a double root (their roots
    from the eigenvalues, ``NEAR_DOUBLE``) with ``arm_forward``, the others with
    ``_polish_lean`` (``trig``: ``_solve_general``'s). Returns the polished q, |W(q) - p|
    (N, 4) and ``(final, lean)``: ``_polish_lean``'s cos and sin and the slots they are
    right at (None for a slide)."""
    lean = ok & ~near[:, None]
    q, residual, final = _polish_lean(model, p, q, lean, trig)
    rows = np.nonzero(near)[0]
    if rows.size:
        q[rows], residual[rows] = _polish(model, p[rows], q[rows], ok[rows])
    return q, residual, None if final is None else (final, lean)


def _polish_lean(
    model: ArmModel, p: np.ndarray, q: np.ndarray, ok: np.ndarray, trig=None
) -> tuple[np.ndarray, np.ndarray]:
    """``_polish`` for arms whose roots are well separated (a regular arm Jacobian: the
    general case away from double roots), element-wise: Newton steps ``J^-1 (p - W)`` on
    the roots not yet at full precision. ``trig``: cos and sin of q2 and q3 (N, 4) when at
    hand (``_solve_general``'s; q3's None for a slide). Returns the polished q,
    |W(q) - p| (N, 4) (inf where not ok) and the cos and sin of the polished q1, q2, q3
    (N, 4, 3, 2), right where ok (None for a slide)."""
    q = q.copy()
    residual = np.full(ok.shape, np.inf)
    final = None if model.prismatic3 else np.zeros((*ok.shape, 3, 2))
    idx = np.nonzero(ok)
    if idx[0].size == 0:
        return q, residual, final
    qs = list(q[idx].T.copy())  # q1, q2, q3 of the roots (contiguous)
    target = p[idx[0]].T
    W, parts = _wrist_lean(model, *qs, trig=None if trig is None else _take(trig, idx))
    at = np.arange(idx[0].size)  # the roots that ``parts`` are of
    trig_now = list(parts[:6])  # cos and sin of qs, for every root
    for k in range(POLISH_ITERATIONS):
        d = [target[i] - W[i] for i in range(3)]
        dist = np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        # Every root takes the first step: from the closed form's few ulps it lands on
        # the rounding of W itself (cheap here, unlike a stacked forward).
        act = np.nonzero(dist > (0.0 if k == 0 else POLISH_DONE * model.scale))[0]
        if act.size == 0:
            break
        # Only the roots still active are stepped and evaluated again (a subset of the
        # last step's: a root that stopped keeps its W), with the Jacobian only when a
        # step follows: the same arithmetic for each root as stepping them all.
        if act.size == len(dist):  # all of them (the first step, as a rule)
            step = _solve3(_jacobian_lean(model, W, *parts), d)
            qs = [qs[j] + step[j] for j in range(3)]
            W, parts = _wrist_lean(model, *qs)
            trig_now = list(parts[:6])
        else:
            pa = parts if act.size == at.size else _take(parts, np.searchsorted(at, act))
            step = _solve3(_jacobian_lean(model, _take(W, act), *pa), _take(d, act))
            for j in range(3):
                qs[j][act] = qs[j][act] + step[j]
            Wn, parts = _wrist_lean(model, *_take(qs, act))
            for i in range(3):
                W[i][act] = Wn[i]
            for i in range(6 if final is not None else 4):
                trig_now[i][act] = parts[i]
        at = act
    d = [target[i] - W[i] for i in range(3)]
    residual[idx] = np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    q[idx] = np.stack(qs, -1)
    if final is not None:
        final[idx] = np.stack(trig_now, -1).reshape(-1, 3, 2)
    return q, residual, final


def _lstsq3(J: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Damped least squares ``(J^T J + lambda I)^-1 J^T b`` for (M, 3, 3) systems.

    The tiny damping (relative 1e-14) only matters at singular Jacobians (W on
    axis 1, double roots), where it keeps the step bounded.
    """
    JtJ = matmul(np.swapaxes(J, -1, -2), J)
    lam = 1e-14 * (np.trace(JtJ, axis1=-2, axis2=-1) + 1e-300)
    JtJ = JtJ + lam[:, None, None] * np.eye(3)
    return solve(JtJ, np.einsum("...ji,...j->...i", J, b))
