"""Fast path of the UR-family closed form (``parallel``), element by element over poses.

Applies when, after snapping (``fast.snap``), ``rot(L2) = rot(L3) = I`` (the planar
joints 2-4 add: ``s2 = s3 = 1``) and axes 4-5 and 5-6 are perpendicular (``w_z =
v_z = 0`` in ``parallel._q5_roots``: the UR3/5/10/16 and e-Series, any base and
tool). The equations are those of ``parallel.candidates`` (same roots, same slot
order ``4 i1 + 2 i5 + i3``, same names), evaluated differently for speed:

* Every root ``x = base +- delta`` of ``a cos x + b sin x = c`` is carried as its
  (cos, sin) pair from the coefficients (``sin delta = sqrt((r - |c|)(r + |c|)) / r``);
  the orthogonal wrist gives ``cos psi0 = cos theta``, ``sin psi0 = sin theta``
  exactly; ``atan2`` is called only to output an angle.
* Constant rotations are applied entry by entry, skipping zeros and +-1 factors.
* The FK check is the chain reassociated around the planar joints: with ``H =
  L1^-1 Rz(-q1) B^-1 T L6^-1 G^-1`` (the solver's own target of joints 2-4, ``G =
  L4 Rz(q5) L5 Rz(q6)``) and ``Mid = J2 L2 J3 L3 J4`` the chain of the solution,
  ``T = B J1 L1 H G L6`` and ``fk = B J1 L1 Mid G L6``; the rotation error is the
  angle of ``rot(H) rot(Mid)^T`` and the TCP error ``|(H - Mid) s|`` with ``s`` the
  origin of ``G L6`` (the TCP in the frame after J4): algebraically the FK error of
  the whole chain, in a frame that does not change its norm. ``q4 = phi - q2 - q3``
  (``phi`` the angle of ``rot(H)``'s first column) makes ``rot(Mid) = Rz(phi)`` for
  every elbow, so the rotation error is computed once per (q1, q5) root: it measures
  how far ``rot(H)`` is from a turn about z, i.e. q1, q5 and q6.
* Poses are processed in cache-sized chunks of 1-D arrays (no loop over poses); every
  operation is element-wise, so a pose's result never depends on its batch.

Poses that need more than the closed forms are marked ``fallback`` and redone by
``reference._solve_parallel``: any slot near a double root (``SEPARATION``: two slots
could merge, or a singular flag could be raised) or a wrist family, q1 free, an FK
error above ``POLISH_TRIGGER``, an elbow-name tie, a repeated name, no solution.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.products import dot
from .fast import SlotBuffers, _angle, _cmul, off_by_more, slot_outputs, snap
from .geometry import ParallelAxes
from .limits import limit_kinds, representative
from .parallel import CLAMP_TOL

__all__ = ["ParallelFastModel", "parallel_fast_model", "solve_parallel_fast"]

#: A pose whose roots of one step are closer than this (sine of the half separation), or
#: within this (m, rad) of a double root or of the wrist singularity, goes to the general
#: path, whose dedupe and flags handle it: 100 times the duplicate tolerance (1e-6) and
#: the singular-flag tolerance (1e-7), so no pose kept here has either.
SEPARATION = 1e-5
#: Poses per chunk (cache-sized: ~150 live arrays of CHUNK doubles).
CHUNK = 4096
#: |h| of the elbow-name definition below this (relative to the arm size) is a tie.
ELBOW_TIE = 1e-9


@dataclass(frozen=True)
class ParallelFastModel:
    """Constants of the UR fast path for one robot (see ``parallel_fast_model``)."""

    RBt: np.ndarray | None  # rot(B)^T, None when B is the identity
    tB: np.ndarray
    p_tcp: np.ndarray
    u1: np.ndarray
    c_q1: float  # h + u1 . t(L1)
    l6z: np.ndarray  # R(L6)^T e3
    R6: np.ndarray
    t6: np.ndarray
    R1t: np.ndarray
    t1: np.ndarray
    w: np.ndarray  # u in the frame where J5 acts (row 2 of rot(L4))
    cshift: float
    sshift: float
    R4: np.ndarray
    t4: np.ndarray
    R5: np.ndarray
    R5t: np.ndarray
    t5: np.ndarray
    t2: np.ndarray
    t3: np.ndarray
    z23: float  # z of Mid's translation
    c0: float  # |t2_xy|^2 + |t3_xy|^2
    r3: float
    cb3: float
    sb3: float
    up_sign: float
    up: np.ndarray  # z_up in frame S, xy
    z5: np.ndarray  # axis 5 in the frame after J4
    b6: np.ndarray  # axis 6 in the frame where J5 acts (rot(L5) e3)
    scale: float
    lower: np.ndarray
    upper: np.ndarray
    limit_kind: tuple


def parallel_fast_model(robot, par: ParallelAxes) -> ParallelFastModel | None:
    """The fast-path constants, or None when the robot's geometry is not covered."""
    B, L, prismatic = robot.chain
    if prismatic.any() or par.s2 != 1 or par.s3 != 1:
        return None
    R2, R3 = snap(L[1][:3, :3]), snap(L[2][:3, :3])
    R4, R5 = snap(L[3][:3, :3]), snap(L[4][:3, :3])
    w, v = R4[2, :], R5[:, 2]
    if not ((R2 == np.eye(3)).all() and (R3 == np.eye(3)).all() and w[2] == 0 and v[2] == 0):
        return None
    shift = np.arctan2(w[1], w[0]) - np.arctan2(v[1], v[0])
    ident = np.allclose(B[:3, :3], np.eye(3), atol=0, rtol=0)
    t2, t3 = L[1][:3, 3], L[2][:3, 3]
    g = t2[:2]  # R2 = I: g = R2^T t2
    alpha, beta = dot(g, t3[:2]), g[1] * t3[0] - g[0] * t3[1]
    r3 = float(np.hypot(alpha, beta))
    up_sign = 1.0 if B[2, 2] >= 0 else -1.0
    return ParallelFastModel(
        RBt=None if ident else snap(B[:3, :3].T),
        tB=B[:3, 3].copy(),
        p_tcp=par.p_tcp.copy(),
        u1=par.u1.copy(),
        c_q1=float(par.h + dot(par.u1, L[0][:3, 3])),
        l6z=L[5][2, :3].copy(),
        R6=snap(L[5][:3, :3]),
        t6=L[5][:3, 3].copy(),
        R1t=snap(L[0][:3, :3].T),
        t1=L[0][:3, 3].copy(),
        w=w.copy(),
        cshift=float(np.cos(shift)),
        sshift=float(np.sin(shift)),
        R4=R4,
        t4=L[3][:3, 3].copy(),
        R5=R5,
        R5t=R5.T.copy(),
        t5=L[4][:3, 3].copy(),
        t2=t2.copy(),
        t3=t3.copy(),
        z23=float(t2[2] + t3[2]),
        c0=float(dot(t2[:2], t2[:2]) + dot(t3[:2], t3[:2])),
        r3=r3,
        cb3=float(alpha / r3) if r3 > 0 else 1.0,
        sb3=float(beta / r3) if r3 > 0 else 0.0,
        up_sign=up_sign,
        up=up_sign * L[0][2, :2],
        z5=R4[:, 2].copy(),
        b6=v.copy(),
        scale=max(1.0, float(np.abs(L[:, :3, 3]).max())),
        lower=robot.lower,
        upper=robot.upper,
        limit_kind=tuple(limit_kinds(robot)),
    )


def solve_parallel_fast(fm: ParallelFastModel, T: np.ndarray) -> dict:
    """Solve poses ``T`` (N, 4, 4): a dict of ``q`` (N, 8, 6) rad, ``ok``, ``t_err`` (m),
    ``r_err`` (rad), ``code`` (``parallel.config_codes``), ``within`` (N, 8) and
    ``fallback`` (N,) (module docstring)."""
    N = T.shape[0]
    out = slot_outputs(N, fallback=((), bool))
    bufs = SlotBuffers(min(N, CHUNK), out)  # one set for all chunks: allocated once
    for start in range(0, N, CHUNK):  # chunks of poses for the cache, not a loop over poses
        _solve_chunk(fm, T[start : start + CHUNK], out, slice(start, start + CHUNK), bufs)
    return out


def _roots_cs(a, b, c, r):
    """Both roots of ``a cos x + b sin x = c`` (``r = hypot(a, b)``) as (cos, sin) pairs:
    ``([(c0, s0), (c1, s1)], ok, sin_delta, slack)``, ``slack = r - |c|``. ``r = 0``
    (no root, or q1 free) gives finite placeholders with ``ok`` False."""
    if not isinstance(r, (float, np.floating)):  # an array (or traced) r
        zero = r == 0
        inv = 1.0 / np.where(zero, 1.0, r)
    else:  # a constant r > 0 (the planar 2R)
        zero, inv = np.False_, 1.0 / r
    ratio = c * inv
    ok = (np.abs(ratio) <= 1 + CLAMP_TOL) & ~zero
    ac = np.abs(c)
    slack = r - ac
    cd = np.clip(ratio, -1.0, 1.0)
    sd = np.sqrt(np.maximum(slack * (r + ac), 0.0)) * inv
    ca, sa = a * inv, b * inv
    x = ca * cd
    y = sa * sd
    z = sa * cd
    t = ca * sd
    return [(x - y, z + t), (x + y, z - t)], ok, sd, slack


def _limit(fm, j: int, val, inside):
    return representative(fm.limit_kind[j], fm.lower[j], fm.upper[j], val, inside)


def _solve_chunk(fm: ParallelFastModel, T: np.ndarray, out: dict, rows: slice, bufs) -> None:
    Tc = np.ascontiguousarray(T[:, :3].transpose(1, 2, 0))  # (3, 4, C): entries as 1-D arrays
    part = bufs.first(T.shape[0])
    formulas(fm, part, *(Tc[i, j] for i in range(3) for j in range(4)))
    part.copy_to(out, rows)


def formulas(fm: ParallelFastModel, out, *entries) -> None:
    """The closed forms for poses given by their entries (``fast.POSE_ENTRIES``, each a
    1-D array over poses, or one ``trace.Sym``), put into ``out`` (``fast.SlotBuffers``):
    ``q`` (slot, joint), ``ok``, ``t_err``, ``r_err``, ``code``, ``within`` (8 slots
    each) and ``fallback``. Element-wise only: no branch on a value."""
    Tc = [entries[4 * i : 4 * i + 4] for i in range(3)]
    cols = [[Tc[i][j] for i in range(3)] for j in range(3)]  # cols[j][i] = R_ij
    tt = [Tc[i][3] - fm.tB[i] for i in range(3)]
    if fm.RBt is not None:  # R0 = rot(B)^T rot(T), Tt = B^-1 translation
        cols = [_cmul(fm.RBt, col) for col in cols]
        tt = _cmul(fm.RBt, tt)
    R0 = [[cols[j][i] for j in range(3)] for i in range(3)]  # rows
    pt = fm.p_tcp
    P0 = [sum(R0[i][j] * pt[j] for j in range(3) if pt[j] != 0) + tt[i] for i in range(3)]
    u1 = fm.u1
    # Step 1, q1: A cos q1 + B sin q1 = C.
    A = u1[0] * P0[0] + u1[1] * P0[1]
    Bq = u1[0] * P0[1] - u1[1] * P0[0]
    Cq = fm.c_q1 - u1[2] * P0[2]
    r1 = np.sqrt(A * A + Bq * Bq)
    q1cs, ok1, sd1, slack1 = _roots_cs(A, Bq, Cq, r1)
    tiny = 1e-12 * fm.scale
    q1_free = (r1 <= tiny) & (np.abs(Cq) <= tiny)
    offset = np.sqrt(np.abs(slack1 * (r1 + np.abs(Cq))))
    fallback = q1_free | ~ok1 | (sd1 < SEPARATION) | (offset <= SEPARATION)
    z6 = [sum(R0[i][j] * fm.l6z[j] for j in range(3) if fm.l6z[j] != 0) for i in range(3)]
    # M = B^-1 T L6^-1: rotation R0 R6^T (rows), translation Tt - rot(M) t6.
    MR = [_cmul(fm.R6, R0[i]) for i in range(3)]  # row i of R0 R6^T = R6 (row i of R0)
    t6 = fm.t6
    Mt = [tt[i] - sum(MR[i][k] * t6[k] for k in range(3) if t6[k] != 0) for i in range(3)]
    w = fm.w
    bad = False  # an FK error above POLISH_TRIGGER, or a joint not finite
    for i1 in range(2):  # the two q1 roots
        c1, s1 = q1cs[i1]
        q1, in1 = _limit(fm, 0, _angle(s1, c1), True)
        n1 = [c1 * u1[0] - s1 * u1[1], s1 * u1[0] + c1 * u1[1], u1[2]]
        side = fm.up_sign * (n1[0] * P0[1] - n1[1] * P0[0])
        right = side < 0
        # Step 2, q5 (orthogonal wrist: psi0 is the angle theta between n1 and axis 6).
        cos_t = n1[0] * z6[0] + n1[1] * z6[1] + n1[2] * z6[2]
        cx = n1[1] * z6[2] - n1[2] * z6[1]
        cy = n1[2] * z6[0] - n1[0] * z6[2]
        cz = n1[0] * z6[1] - n1[1] * z6[0]
        sin_t = np.sqrt(cx * cx + cy * cy + cz * cz)
        inv = 1.0 / np.sqrt(cos_t * cos_t + sin_t * sin_t)
        cpsi, spsi = cos_t * inv, sin_t * inv
        fallback |= sin_t < SEPARATION
        # r6 = R(L6) R0^T n1 (u in the frame where J6 acts, from the pose).
        rb = [R0[0][j] * n1[0] + R0[1][j] * n1[1] + R0[2][j] * n1[2] for j in range(3)]
        r6 = _cmul(fm.R6, rb)
        # K = L1^-1 Rz(-q1) M, rows of its rotation and its translation.
        KR_cols = _cmul_rows_t(fm.R1t, c1, s1, MR)
        KR = [[KR_cols[j][i] for j in range(3)] for i in range(3)]
        Kt = _cmul(
            fm.R1t,
            [
                c1 * Mt[0] + s1 * Mt[1] - fm.t1[0],
                c1 * Mt[1] - s1 * Mt[0] - fm.t1[1],
                Mt[2] - fm.t1[2],
            ],
        )
        for i5 in range(2):
            sk = spsi if i5 == 0 else -spsi
            c5 = cpsi * fm.cshift - sk * fm.sshift
            s5 = sk * fm.cshift + cpsi * fm.sshift
            q5, in5 = _limit(fm, 4, _angle(s5, c5), in1)
            # Step 3, q6: h6 = R5^T Rz(-q5) w against r6, in the xy plane.
            h6 = _cmul(fm.R5t, [c5 * w[0] + s5 * w[1], c5 * w[1] - s5 * w[0], 0.0])
            hx, hy = h6[0], h6[1]
            sin6 = np.sqrt(hx * hx + hy * hy)
            rn = np.sqrt(r6[0] * r6[0] + r6[1] * r6[1]) * sin6
            fallback |= sin6 < SEPARATION
            # unit to rounding except in fallback rows (finite there: |numerators| <= rn)
            inv6 = 1.0 / np.maximum(rn, 1e-300)
            c6 = (hx * r6[0] + hy * r6[1]) * inv6
            s6 = (hy * r6[0] - hx * r6[1]) * inv6
            q6, in6 = _limit(fm, 5, _angle(s6, c6), in5)
            # G = L4 Rz(q5) L5 Rz(q6): H = K G^-1, row i of rot(H) = rot(G) (row i of rot(K)).
            HR = [_g_apply(fm, c5, s5, c6, s6, KR[i]) for i in range(3)]
            Gt = [a + b for a, b in zip(_cmul(fm.R4, _rz(c5, s5, fm.t5)), fm.t4)]
            Ht = [
                Kt[i] - (HR[i][0] * Gt[0] + HR[i][1] * Gt[1] + HR[i][2] * Gt[2]) for i in range(3)
            ]
            # s: origin of G L6 (the TCP seen after J4), and H s.
            St = [a + b for a, b in zip(_g_apply(fm, c5, s5, c6, s6, fm.t6), Gt)]
            HS = [HR[i][0] * St[0] + HR[i][1] * St[1] + HR[i][2] * St[2] + Ht[i] for i in range(3)]
            # Step 4, the planar 2R: |X|^2 - |t2|^2 - |t3|^2 = 2 g . Rot(q3) t3.
            Xx, Xy = Ht[0], Ht[1]
            X2 = Xx * Xx + Xy * Xy
            rhs = 0.5 * (X2 - fm.c0)
            q3cs, ok3, sd3, slack3 = _roots_cs(fm.cb3 * fm.r3, fm.sb3 * fm.r3, rhs, fm.r3)
            fallback |= (
                ok1 & ok3 & ((sd3 < SEPARATION) | (np.abs(slack3) <= SEPARATION * np.sqrt(X2)))
            )
            # rot(H) = Rz(phi): its first column.
            pn = np.sqrt(HR[0][0] * HR[0][0] + HR[1][0] * HR[1][0])
            inv = 1.0 / np.maximum(pn, 1e-300)
            cphi, sphi = HR[0][0] * inv, HR[1][0] * inv
            # wrist name: (z5 x z6) . e3 with z6 = A Rz(q5) b6 (frame after J4)
            z6w = _cmul(fm.R4, _rz(c5, s5, fm.b6))
            down_w = (fm.z5[1] * z6w[0] - fm.z5[0] * z6w[1]) < 0
            # q4 = phi - q2 - q3 makes rot(Mid) = Rz(q2 + q3 + q4) = Rz(phi) (to the rounding
            # of the angle sum): the rotation error is the angle of D = rot(H) Rz(phi)^T, one
            # per (q1, q5) root, and the TCP error |H s - Rz(phi) s - Mid_t| (Mid_t = the 2R's
            # point, per slot).
            D = [
                [HR[i][0] * cphi - HR[i][1] * sphi, HR[i][0] * sphi + HR[i][1] * cphi, HR[i][2]]
                for i in range(3)
            ]
            vx = D[2][1] - D[1][2]
            vy = D[0][2] - D[2][0]
            vz = D[1][0] - D[0][1]
            tr = D[0][0] + D[1][1] + D[2][2]
            rot_err = np.arctan2(np.sqrt(vx * vx + vy * vy + vz * vz), tr - 1.0)
            Wx = HS[0] - (cphi * St[0] - sphi * St[1])
            Wy = HS[1] - (sphi * St[0] + cphi * St[1])
            ez = HS[2] - (St[2] + fm.z23)
            ez2 = ez * ez
            ok = ok1 & ok3
            code_w = 4 * right + down_w
            t2, t3, up = fm.t2, fm.t3, fm.up
            for i3 in range(2):
                slot = 4 * i1 + 2 * i5 + i3
                c3, s3 = q3cs[i3]
                Vx = t2[0] + c3 * t3[0] - s3 * t3[1]
                Vy = t2[1] + s3 * t3[0] + c3 * t3[1]
                # q2 = angle(X) - angle(V)
                dn = np.sqrt(X2 * (Vx * Vx + Vy * Vy))
                inv = 1.0 / np.maximum(dn, 1e-300)
                c2 = (Xx * Vx + Xy * Vy) * inv
                s2 = (Xy * Vx - Xx * Vy) * inv
                # q4 = phi - q2 - q3
                c23 = c2 * c3 - s2 * s3
                s23 = s2 * c3 + c2 * s3
                c4 = cphi * c23 + sphi * s23
                s4 = sphi * c23 - cphi * s23
                # Mid's translation: G = E + F = Rz(q2) t2 + Rz(q23) t3 (xy; z is z23).
                Ex = c2 * t2[0] - s2 * t2[1]
                Ey = s2 * t2[0] + c2 * t2[1]
                Gx = Ex + c23 * t3[0] - s23 * t3[1]
                Gy = Ey + s23 * t3[0] + c23 * t3[1]
                ex = Wx - Gx
                ey = Wy - Gy
                t_e = np.sqrt(ex * ex + ey * ey + ez2)
                out["t_err", slot] = t_e
                out["r_err", slot] = rot_err
                # elbow name, in the xy plane of frame S: the height of E above the line
                # from axis 2 to G, times |G|^2 (> 0: same sign, tie scaled)
                G2 = Gx * Gx + Gy * Gy
                hgt = (Ex * up[0] + Ey * up[1]) * G2 - (Gx * up[0] + Gy * up[1]) * (
                    Gx * Ex + Gy * Ey
                )
                fallback |= ok & (np.abs(hgt) <= ELBOW_TIE * fm.scale * G2)
                q2, ins = _limit(fm, 1, _angle(s2, c2), in6)
                q3, ins = _limit(fm, 2, _angle(s3, c3), ins)
                q4, ins = _limit(fm, 3, _angle(s4, c4), ins)
                for jj, val in enumerate((q1, q2, q3, q4, q5, q6)):
                    out["q", slot, jj] = val
                out["within", slot] = ins
                out["ok", slot] = ok
                out["code", slot] = code_w + 2 * (hgt <= 0)
                bad = bad | off_by_more(ok, t_e, rot_err)
                # a sum of joint values (each within a few turns) is finite iff all are
                bad = bad | ~np.isfinite(q1 + q2 + q3 + q4 + q5 + q6)
    out["fallback"] = fallback | bad


def _rz(c, s, v):
    """``Rz(q) v`` from (cos, sin), v a list or array of 3."""
    return [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]]


def _cmul_rows_t(R1t, c1, s1, MR):
    """Columns of ``R1^T Rz(-q1) rot(M)`` from the rows of rot(M)."""
    cols = []
    for j in range(3):
        m = [MR[0][j], MR[1][j], MR[2][j]]
        cols.append(_cmul(R1t, [c1 * m[0] + s1 * m[1], c1 * m[1] - s1 * m[0], m[2]]))
    return cols


def _g_apply(fm, c5, s5, c6, s6, x):
    """``rot(L4) Rz(q5) rot(L5) Rz(q6) x`` for x a list of 3."""
    return _cmul(fm.R4, _rz(c5, s5, _cmul(fm.R5, _rz(c6, s6, x))))
