"""Closed-form IK of 6R arms whose axes 2, 3, 4 are parallel and axes 5, 6 meet (UR family).

Works on the canonical chain ``T = B J1 L1 ... J6 L6`` (``Robot.chain``), so any
such arm (UR3/5/10/16, e-Series, any base and tool, ``dh`` or ``mdh``) is covered;
the constants come from ``geometry.parallel_axes``. Frame S is the frame where
joint 2 acts (after ``L1``); joints 2-4 turn about its z axis ``u``, so z
coordinates in S and the angle of any direction with ``u`` depend on q1, q5 only.
P is the point where axes 5 and 6 meet: ``P0 = B^-1 T [p_tcp, 1]``.

1. **q1** (two roots): P's z coordinate in S is the constant ``h``:
   ``(Rz(q1) u1) . P0 - u1 . t(L1) = h``, i.e. ``A cos q1 + B sin q1 = C``,
   ``q1 = atan2(B, A) +- acos(C / hypot(A, B))``. A double root (P on the cylinder
   ``hypot(A, B) = |C|`` about axis 1) is the **shoulder** singularity.
2. **q5** (two roots): axis 6 makes the same angle with ``u`` in the pose and in the
   chain: ``(Rz(q1) u1) . z6 = s2 s3 (R(L4)^T e3) . Rz(q5) R(L5) e3``, again
   ``a cos q5 + b sin q5 = c``. A double root (axis 6 parallel to axes 2-4: q5 = 0
   or pi on a UR) is the **wrist** singularity.
3. **q6**: the direction ``u`` seen from the frame where joint 6 acts is fixed by the
   pose (``r = R(L6) R0^T Rz(q1) u1``) and by the chain
   (``h6 = s2 s3 R(L5)^T Rz(-q5) R(L4)^T e3``); ``Rz(-q6) h6 = r`` gives
   ``q6 = atan2(h6) - atan2(r)`` in the xy plane. At the wrist singularity
   ``|h6_xy| = 0`` and q6 is free: a family (see below).
4. **q2, q3** (two roots): with ``G = L4 Rz(q5) L5 Rz(q6)``, ``H = J2 L2 J3 L3 J4 =
   L1^-1 Rz(-q1) B^-1 T L6^-1 G^-1`` is known; its translation X is the planar 2R
   ``Rz(q2) (t2 + R2 Rz(q3) t3)`` (xy parts): ``|X|^2 - |t2|^2 - |t3|^2 =
   2 g . Rot(q3) t3`` with ``g = R2^T t2`` gives q3 (a double root: the arm
   stretched or folded, q3 = 0 or pi on a UR, the **elbow** boundary), then
   ``q2 = atan2(X) - atan2(t2 + R2 Rot(q3) t3)``.
5. **q4** from the rotation left: ``Rz(q4) = (Rz(q2) R2 Rz(q3) R3)^T rot(H)``.

That is 2 x 2 x 2 = 8 candidates per pose; each is checked by FK in the reference
(``reference._solve_parallel``), which also polishes, merges and names them.

Wrist family (``|h6_xy| < WRIST_FAMILY_TOL``): q6 is free, q2, q3, q4 follow it.
Representative per slot: the q6 closest to ``q6_pref`` (0, or the value nearest to 0
``FAMILY_LIMIT_MARGIN`` inside the q6 limits) for which the 2R reaches and every
joint is inside the limits; failing that, the closest for which the 2R reaches
(with a tool off axis 6 the point X moves with q6); candidates: ``q6_pref`` and
``WRIST_CANDIDATES`` evenly spaced values. A free q1 (P on axis 1 with ``C = 0``,
impossible on a UR, whose ``h`` is d4 != 0) is listed by q1 = 0 and flagged.

Configuration names (``config``), the same geometric meaning on every such arm:

* **left / right** (shoulder): left when P lies on the left of axis 2 seen from
  above: ``(z_up x z2) . (P - O1) >= 0``, with z2 axis 2's direction, O1 the base
  origin on axis 1 and ``z_up`` axis 1's direction oriented so that its world z
  component is >= 0. The two q1 roots put P on opposite sides.
* **elbow-up / elbow-down**: in the plane of the parallel axes, up when the point of
  axis 3 lies above the line from axis 2 to axis 4, "above" towards ``z_up``; when
  that line is along ``z_up``, up when the arm bends positively about axis 3.
* **wrist-up / wrist-down**: up when axis 6 is turned from axis 4 positively about
  axis 5, ``(z4 x z6) . z5 >= 0`` (also at the wrist singularity).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..model.products import dot, matmul, matmuls, matvec, vecmat
from .geometry import ParallelAxes
from .limits import representatives, shrunk, wrap_angle
from .wrist import WRIST_FAMILY_TOL

__all__ = ["CONFIG_NAMES", "candidates", "config_codes", "planar_measure", "shoulder_offset"]

#: A cosine off [-1, 1] by at most this is clamped (a double root, or rounding next to
#: it); farther off there is no root. The FK check in the reference decides the rest.
CLAMP_TOL = 1e-10
#: Evenly spaced q6 tried at the wrist singularity (besides the preferred one).
WRIST_CANDIDATES = 360
#: Score of a family candidate: TIER x (0: reaches, all inside; 1: reaches; 2: no) + distance.
TIER = 10.0

#: Configuration names by code 4 * right + 2 * down + wrist_down.
CONFIG_NAMES = np.array(
    [
        f"{s} elbow-{e} wrist-{w}"
        for s in ("left", "right")
        for e in ("up", "down")
        for w in ("up", "down")
    ],
    dtype=object,
)


def _roots(a, b, c):
    """Roots of ``a cos x + b sin x = c``: ``(x (..., 2), ok (...), slack (...))``.

    ``slack = hypot(a, b) - |c|`` (>= 0 when there are roots; 0 at a double root).
    """
    r = np.hypot(a, b)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = c / r
    ok = np.abs(ratio) <= 1 + CLAMP_TOL
    base = np.arctan2(b, a)
    # NaN -> 0, then clamped to [-1, 1] (what nan_to_num and clip give, in fewer calls)
    half = np.arccos(np.minimum(np.maximum(np.where(ratio == ratio, ratio, 0.0), -1.0), 1.0))
    return _pair(base + half, base - half), ok, r - np.abs(c)


def _pair(x, y):
    """``np.stack([x, y], -1)`` for two arrays of one shape (fewer calls)."""
    out = np.empty(x.shape + (2,))
    out[..., 0] = x
    out[..., 1] = y
    return out


def _q5_roots(cos_t, sin_t, sgn: float, k: _Constants):
    """Step 2: the q5 at which ``w . Rz(q5) v`` is ``cos theta`` (axis 6 vs ``sgn u``).

    ``w`` (3,) is ``u`` seen in the frame where J5 acts (polar angle b4 from its z),
    ``v`` (3,) axis 6 there (polar angle b5). With ``psi = q5 + phi_v - phi_w``:
    ``cos psi = (cos theta - cos b4 cos b5) / (sin b4 sin b5)``, solved in the
    half-angle form ``tan^2(psi0 / 2) = sin((theta + b4 - b5) / 2) sin((theta - b4 +
    b5) / 2) / (sin((b4 + b5 + theta) / 2) sin((b4 + b5 - theta) / 2))`` so that a q5
    near the wrist singularity (theta near 0 or pi) keeps its digits: theta itself is
    ``atan2(|u x z6|, u . z6)`` (``cos_t``, ``sin_t`` (...), unsigned). Returns
    ``(q5 (..., 2), ok (...))``; ``k`` has ``b4``, ``b5`` and ``shift`` (below) of the robot.
    """
    theta = np.arctan2(sin_t, sgn * cos_t)
    b4, b5 = k.b4, k.b5
    num = np.sin(0.5 * (theta + b4 - b5)) * np.sin(0.5 * (theta - b4 + b5))
    den = np.sin(0.5 * (b4 + b5 + theta)) * np.sin(0.5 * (b4 + b5 - theta))
    ok = (num >= -CLAMP_TOL) & (den >= -CLAMP_TOL) & ~((num <= 0) & (den <= 0))
    with np.errstate(divide="ignore", invalid="ignore"):
        psi0 = 2 * np.arctan(np.sqrt(np.maximum(num, 0.0) / np.maximum(den, 0.0)))
    psi0 = np.where(psi0 == psi0, psi0, 0.0)  # NaN -> 0 (psi0 <= pi is never infinite)
    return _pair(psi0 + k.shift, -psi0 + k.shift), ok


@dataclass(frozen=True)
class _Constants:
    """Per-robot numbers of ``candidates`` and ``_planar``, computed once per robot with
    the same numpy operations as they were per call (so the same doubles)."""

    scale: float  # max(1, largest translation of the chain's links), m
    pref: float  # the preferred q6 of a wrist family (0 moved inside the limits)
    w: np.ndarray  # u seen in the frame where J5 acts (3,)
    v: np.ndarray  # axis 6 there (3,)
    b4: np.floating  # polar angles of w and v, and the azimuth difference of _q5_roots
    b5: np.floating
    shift: np.floating
    g: np.ndarray  # _planar's R2^T t2 (2,) and the rest of its constants
    alpha: np.floating
    beta: np.floating
    t22: np.floating  # |t2 xy|^2, |t3 xy|^2
    t33: np.floating
    b2: np.floating
    b3: np.floating
    s2: np.floating
    s3: np.floating


@lru_cache(maxsize=32)
def _constants(robot) -> _Constants:
    _, L, _ = robot.chain
    w, v = L[3][2, :3], L[4][:3, 2]
    lo6, hi6 = shrunk(float(robot.lower[5]), float(robot.upper[5]))
    t2, R2, t3, R3 = L[1][:3, 3], L[1][:3, :3], L[2][:3, 3], L[2][:3, :3]
    g = matvec(R2[:2, :2].T, t2[:2])
    return _Constants(
        scale=max(1.0, float(np.abs(L[:, :3, 3]).max())),
        pref=float(np.clip(0.0, lo6, hi6)),
        w=w,
        v=v,
        b4=np.arctan2(np.hypot(w[0], w[1]), w[2]),
        b5=np.arctan2(np.hypot(v[0], v[1]), v[2]),
        shift=np.arctan2(w[1], w[0]) - np.arctan2(v[1], v[0]),
        g=g,
        alpha=dot(g, t3[:2]),
        beta=g[1] * t3[0] - g[0] * t3[1],
        t22=dot(t2[:2], t2[:2]),
        t33=dot(t3[:2], t3[:2]),
        b2=np.arctan2(R2[1, 0], R2[0, 0]),
        b3=np.arctan2(R3[1, 0], R3[0, 0]),
        s2=np.sign(R2[2, 2]),
        s3=np.sign(R3[2, 2]),
    )


def _cross(a, b):
    """``np.cross(a, b)`` of vectors (..., 3): the same products and differences (so the
    same doubles), without its axis handling."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def _rz_apply(c, s, v):
    """``Rz(q) v`` for cos/sin (...) and vectors v (..., 3) or one vector (3,)."""
    shape = c.shape if v.ndim == 1 else np.broadcast_shapes(c.shape, v.shape[:-1])
    out = np.empty(shape + (3,))
    out[..., 0] = c * v[..., 0] - s * v[..., 1]
    out[..., 1] = s * v[..., 0] + c * v[..., 1]
    out[..., 2] = v[..., 2]
    return out


def _rz(q):
    """Rz(q) (..., 3, 3)."""
    c, s = np.cos(q), np.sin(q)
    out = np.zeros(q.shape + (3, 3))
    out[..., 0, 0] = c
    out[..., 0, 1] = -s
    out[..., 1, 0] = s
    out[..., 1, 1] = c
    out[..., 2, 2] = 1.0
    return out


def _planar(robot, K_R, K_t, q5, q6):
    """Steps 4-5 for known ``K = L1^-1 Rz(-q1) B^-1 T L6^-1`` (rotation (..., 3, 3),
    translation (..., 3)), q5 and q6 (...). Returns ``(q2, q3, q4)`` each (..., 2) (two
    elbows), ``ok`` (...), ``slack`` (...) (m, 0 at the elbow boundary)."""
    _, L, _ = robot.chain
    k = _constants(robot)
    Rz5 = _rz(q5)
    G_R = matmuls(L[3][:3, :3], Rz5, L[4][:3, :3], _rz(q6))
    G_t = np.einsum("ij,...j->...i", L[3][:3, :3], matvec(Rz5, L[4][:3, 3])) + L[3][:3, 3]
    H_R = matmul(K_R, np.swapaxes(G_R, -1, -2))
    X = K_t - np.einsum("...ij,...j->...i", H_R, G_t)
    t2, R2, t3 = L[1][:3, 3], L[1][:3, :3], L[2][:3, 3]
    X2 = X[..., 0] ** 2 + X[..., 1] ** 2
    rhs = 0.5 * (X2 - k.t22 - k.t33)
    q3, ok, slack = _roots(np.full_like(rhs, k.alpha), np.full_like(rhs, k.beta), rhs)
    c3, s3 = np.cos(q3), np.sin(q3)
    V = t2[:2] + vecmat(_pair(c3 * t3[0] - s3 * t3[1], s3 * t3[0] + c3 * t3[1]), R2[:2, :2].T)
    q2 = np.arctan2(X[..., None, 1], X[..., None, 0]) - np.arctan2(V[..., 1], V[..., 0])
    # rot(H) = Rz(q2) R2 Rz(q3) R3 Rz(q4) with R_i = Rz(beta_i) (Rx(pi) when s_i = -1), and
    # Rx(pi) Rz(x) = Rz(-x) Rx(pi): rot(H) = Rz(q2 + b2 + s2 (q3 + b3) + s2 s3 q4) (Rx(pi))^k,
    # whose first column is that of the Rz, so the planar angle is atan2(H10, H00).
    phi = np.arctan2(H_R[..., 1, 0], H_R[..., 0, 0])[..., None]
    b2, b3, s2, s3 = k.b2, k.b3, k.s2, k.s3
    q4 = s2 * s3 * (phi - q2 - b2 - s2 * (q3 + b3))
    # slack of the 2R in metres: d(rhs)/d|X| = |X|
    return q2, q3, q4, ok, slack / np.maximum(np.sqrt(X2), 1e-300)


def _q1_equation(robot, par: ParallelAxes, T: np.ndarray):
    """Step 1's ``A cos q1 + B sin q1 = C`` for poses ``T`` (N, 4, 4): ``(P0 (N, 3), A, B,
    C (N,))``, P0 the point where axes 5 and 6 meet in the base frame (m)."""
    B, L, _ = robot.chain
    P0 = np.einsum("ji,nj->ni", B[:3, :3], matvec(T[:, :3, :3], par.p_tcp) + T[:, :3, 3] - B[:3, 3])
    u1, t1 = par.u1, L[0][:3, 3]
    A = u1[0] * P0[:, 0] + u1[1] * P0[:, 1]
    Bq = u1[0] * P0[:, 1] - u1[1] * P0[:, 0]
    C = par.h + dot(u1, t1) - u1[2] * P0[:, 2]
    return P0, A, Bq, C


def shoulder_offset(robot, par: ParallelAxes, T: np.ndarray) -> np.ndarray:
    """How far P is from the q1 double root, for poses ``T`` (N, 4, 4): (N,) m.

    ``sqrt(A^2 + B^2 - C^2)`` of step 1: the offset of P, across axis 2, from the plane
    through axis 1 where the two q1 roots meet (they are ``2 atan(offset / |C|)`` apart).
    Negative (minus the root of ``C^2 - A^2 - B^2``) when P is inside the cylinder (no q1).
    """
    _, A, Bq, C = _q1_equation(robot, par, T)
    return _offset(A, Bq, C)


def _offset(A, Bq, C):
    r = np.hypot(A, Bq)
    d = (r - np.abs(C)) * (r + np.abs(C))  # factored: keeps its digits near the double root
    return np.sign(d) * np.sqrt(np.abs(d))


def planar_measure(robot, q3: np.ndarray) -> np.ndarray:
    """The planar 2R's Jacobian determinant ``t2 x R2 Rz(q3) t3`` (xy parts), m^2, for
    ``q3`` (N,): zero where the arm is stretched or folded (the elbow boundary)."""
    _, L, _ = robot.chain
    t2, R2, t3 = L[1][:3, 3], L[1][:2, :2], L[2][:3, 3]
    c, s = np.cos(q3), np.sin(q3)
    V = vecmat(np.stack([c * t3[0] - s * t3[1], s * t3[0] + c * t3[1]], -1), R2.T)
    return t2[0] * V[..., 1] - t2[1] * V[..., 0]


def candidates(robot, par: ParallelAxes, T: np.ndarray) -> dict:
    """The 8 candidate solutions of each pose ``T`` (N, 4, 4) (module docstring).

    Returns a dict: ``q`` (N, 8, 6) rad, slot ``4 i1 + 2 i5 + i3`` (q1, q5, q3 root);
    ``ok`` (N, 8) the roots exist; ``sin_t`` (N, 8) |sin| of the angle between axis 6
    and axes 2-4; ``shoulder_offset`` (N, 8) m, ``elbow_slack`` (N, 8)
    distance (m) from the elbow boundary; ``q1_free`` (N,) P on axis 1 with a
    free q1; ``reason`` codes (N,) 0 reaches, 1 out of reach (q1 or 2R), 2 orientation.
    """
    B, L, _ = robot.chain
    N = T.shape[0]
    R0 = matmul(B[:3, :3].T, T[:, :3, :3])  # TCP rotation in the base frame
    P0, A, Bq, C = _q1_equation(robot, par, T)
    u1, t1 = par.u1, L[0][:3, 3]
    k = _constants(robot)
    scale = k.scale

    # Step 1: q1.
    q1, ok1, _ = _roots(A, Bq, C)  # (N, 2), (N,)
    slack1 = _offset(A, Bq, C)
    q1_free = (np.hypot(A, Bq) <= 1e-12 * scale) & (np.abs(C) <= 1e-12 * scale)
    q1 = np.where(q1_free[:, None], 0.0, q1)
    ok1 = ok1 | q1_free
    c1, s1 = np.cos(q1), np.sin(q1)
    n1 = _rz_apply(c1, s1, u1)  # axis 2 direction, base frame, (N, 2, 3)

    # Step 2: q5.
    z6 = matvec(R0, L[5][2, :3])  # axis 6 direction (R(L6)^T e3) in the base frame, (N, 3)
    sgn = par.s2 * par.s3
    w = k.w
    q5, ok5 = _q5_roots(
        np.einsum("nai,ni->na", n1, z6),
        np.linalg.norm(_cross(n1, z6[:, None]), axis=-1),
        sgn,
        k,
    )

    # Step 3: q6.
    R5, R6 = L[4][:3, :3], L[5][:3, :3]
    c5, s5 = np.cos(q5), np.sin(q5)
    h6 = sgn * np.einsum("ji,...j->...i", R5, _rz_apply(c5, -s5, w))
    r6 = np.einsum("ij,nkj,nak->nai", R6, R0, n1)  # R(L6) R0^T n1, (N, 2, 3)
    r6 = np.broadcast_to(r6[:, :, None], h6.shape)
    sin_t = np.hypot(h6[..., 0], h6[..., 1])
    q6 = np.arctan2(h6[..., 1], h6[..., 0]) - np.arctan2(r6[..., 1], r6[..., 0])
    family = sin_t < WRIST_FAMILY_TOL
    pref = k.pref
    q6 = np.where(family, pref, q6)

    # Steps 4-5: K = L1^-1 Rz(-q1) B^-1 T L6^-1, per q1 root.
    M_R = matmul(R0, R6.T)  # rotation of the frame after J6, base frame
    Tt = np.einsum("ji,nj->ni", B[:3, :3], T[:, :3, 3] - B[:3, 3])  # B^-1 T translation
    M_t = Tt - np.einsum("nij,j->ni", M_R, L[5][:3, 3])
    R1 = L[0][:3, :3]
    Rz1T = np.swapaxes(_rz(q1), -1, -2)  # (N, 2, 3, 3)
    K_R = matmuls(R1.T, Rz1T, M_R[:, None])
    K_t = np.einsum("ji,naj->nai", R1, np.einsum("naij,nj->nai", Rz1T, M_t) - t1)
    K_R5, K_t5 = K_R[:, :, None], K_t[:, :, None]  # broadcast over the q5 roots
    q2, q3, q4, ok23, slack3 = _planar(robot, K_R5, K_t5, q5, q6)  # (N,2,2,2), (N,2,2)

    fam_rows = np.nonzero(family.any((1, 2)) & ok1)[0]
    if fam_rows.size:
        f = _wrist_family(robot, K_R5[fam_rows], K_t5[fam_rows], q1[fam_rows], q5[fam_rows], pref)
        sel = family[fam_rows]  # (F, 2, 2)
        for name, arr in (("q6", q6), ("q2", q2), ("q3", q3), ("q4", q4), ("ok", ok23)):
            sub = arr[fam_rows]
            sub[sel] = f[name][sel]
            arr[fam_rows] = sub
        sub = slack3[fam_rows]
        sub[sel] = f["slack"][sel]
        slack3[fam_rows] = sub

    shape = (N, 2, 2, 2)
    q = np.empty(shape + (6,))
    q[..., 0] = q1[:, :, None, None]
    q[..., 1] = q2
    q[..., 2] = q3
    q[..., 3] = q4
    q[..., 4] = q5[..., None]
    q[..., 5] = q6[..., None]
    ok = np.broadcast_to(ok1[:, None, None, None] & ok5[:, :, None, None] & ok23[..., None], shape)
    reason = np.where(
        ok.any((1, 2, 3)), 0, np.where(~ok1 | (ok5[..., None] & ~ok23).any((1, 2)), 1, 2)
    )
    return {
        "q": np.nan_to_num(q).reshape(N, 8, 6),
        "ok": ok.reshape(N, 8) & np.isfinite(q).all(-1).reshape(N, 8),
        "sin_t": np.repeat(sin_t.reshape(N, 4), 2, axis=1),  # slot 4 i1 + 2 i5 + i3
        "shoulder_offset": np.repeat(slack1[:, None], 8, axis=1),
        "elbow_slack": np.repeat(slack3.reshape(N, 4), 2, axis=1),
        "q1_free": q1_free,
        "reason": reason,
        "P0": P0,
    }


def _wrist_family(robot, K_R, K_t, q1, q5, pref: float) -> dict:
    """Representatives of wrist families (module docstring) for F poses: ``K_R``
    (F, 2, 1, 3, 3), ``K_t`` (F, 2, 1, 3), ``q1`` (F, 2), ``q5`` (F, 2, 2). Returns arrays
    shaped like the non-family ones: q6 (F, 2, 2); q2, q3, q4 (F, 2, 2, 2); ok, slack (F, 2, 2).
    Each elbow root takes the same q6 (the one whose best elbow scores lowest)."""
    grid = -np.pi + 2 * np.pi * (np.arange(WRIST_CANDIDATES) + 0.5) / WRIST_CANDIDATES
    cand = np.concatenate([[pref], grid])  # (C,)
    C = cand.size
    F = q1.shape[0]
    q6c = np.broadcast_to(cand, (F, 2, 2, C))
    q2, q3, q4, ok, slack = _planar(
        robot, K_R[..., None, :, :], K_t[..., None, :], q5[..., None], q6c
    )
    # (F, 2, 2, C, 2) joints; score per candidate = best elbow
    full = np.stack(
        [
            np.broadcast_to(q1[:, :, None, None, None], q2.shape),
            q2,
            q3,
            q4,
            np.broadcast_to(q5[..., None, None], q2.shape),
            np.broadcast_to(q6c[..., None], q2.shape),
        ],
        -1,
    )
    _, within = representatives(robot, wrap_angle(full))
    tier = np.where(ok[..., None] & within, 0.0, np.where(ok[..., None], 1.0, 2.0)).min(-1)
    score = TIER * tier + np.abs(wrap_angle(q6c - pref))
    pick = np.argmin(score, axis=-1)[..., None]  # (F, 2, 2, 1)

    def take(a):
        if a.ndim == 5:
            return np.take_along_axis(a, pick[..., None], 3)[:, :, :, 0]
        return np.take_along_axis(a, pick, 3)[..., 0]

    return {
        "q6": take(q6c),
        "q2": take(q2),
        "q3": take(q3),
        "q4": take(q4),
        "ok": take(ok),
        "slack": take(slack),
    }


def config_codes(robot, par: ParallelAxes, P0: np.ndarray, q: np.ndarray, family) -> np.ndarray:
    """Name codes (N, K) ``4 right + 2 down + wrist_down`` (module docstring) of solutions
    ``q`` (N, K, 6) of poses whose P in the base frame is ``P0`` (N, 3)."""
    B, L, _ = robot.chain
    up_sign = 1.0 if B[2, 2] >= 0 else -1.0
    q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2]
    n1 = _rz_apply(np.cos(q1), np.sin(q1), par.u1)
    # (z_up x n1) . P0 with z_up = up_sign e3
    side = up_sign * (n1[..., 0] * P0[:, None, 1] - n1[..., 1] * P0[:, None, 0])
    right = side < 0
    # Elbow, in the xy plane of frame S: E = Rz(q2) t2, X = E + Rz(q2) R2 Rz(q3) t3.
    t2, R2, t3 = L[1][:3, 3], L[1][:3, :3], L[2][:3, 3]
    c2, s2 = np.cos(q2), np.sin(q2)
    E = _pair(c2 * t2[0] - s2 * t2[1], s2 * t2[0] + c2 * t2[1])
    c3, s3 = np.cos(q3), np.sin(q3)
    V = vecmat(_pair(c3 * t3[0] - s3 * t3[1], s3 * t3[0] + c3 * t3[1]), R2[:2, :2].T)
    F = _pair(c2 * V[..., 0] - s2 * V[..., 1], s2 * V[..., 0] + c2 * V[..., 1])
    X = E + F
    up = up_sign * L[0][2, :2]  # z_up in frame S (R1^T e3), xy part
    uhat = X / np.maximum(np.linalg.norm(X, axis=-1, keepdims=True), 1e-300)
    hgt = dot(E, up) - dot(uhat, up) * np.einsum("...i,...i->...", uhat, E)
    bend = par.s2 * (E[..., 0] * F[..., 1] - E[..., 1] * F[..., 0])
    scale = _constants(robot).scale
    tie = np.abs(hgt) <= 1e-9 * scale
    elbow_up = np.where(tie, bend > 0, hgt > 0)
    # Wrist: (e3 x z6) . z5 in the frame after J4.
    A, Bm = L[3][:3, :3], L[4][:3, :3]
    q5 = q[..., 4]
    z5 = A[:, 2]
    z6 = vecmat(_rz_apply(np.cos(q5), np.sin(q5), Bm[:, 2]), A.T)
    down = ((z5[1] * z6[..., 0] - z5[0] * z6[..., 1]) < 0) & ~family
    return (4 * right + 2 * ~elbow_up + down).astype(np.int8)
