"""Fast path of the reference IK for the common industrial geometry.

Applies when the arm is of the ``q1-first`` kind (``arm_ik``: axis 2
perpendicular to axis 1, and a revolute joint 3 parallel to joint 2 (PUMA,
KUKA, ABB, Fanuc...) or a prismatic one perpendicular to it (Stanford)) and
the wrist is orthogonal (beta4 = beta5 = 90 deg, ``wrist_ik``). The equations
are exactly those of ``arm_ik`` / ``wrist_ik`` (same roots, same slot order,
same names and flags), evaluated differently for speed:

* No trigonometric function of an unknown angle is ever evaluated: every root
  ``x = base +- delta`` of ``kc cos x + ks sin x = k0`` is carried as its
  (cos, sin) pair from the coefficients (``cos base = kc / r``,
  ``cos delta = k0 / r``, ``sin delta = sqrt(r^2 - k0^2) / r``), and ``atan2``
  is called only to output the angle. For the orthogonal wrist
  ``cos psi0 = m_z``, ``sin psi0 = |m_xy|`` exactly (full accuracy near the
  wrist singularity).
* Constant rotations are applied entry by entry, skipping zero entries and
  multiplications by +-1 (a D-H twist of 90 deg leaves cos = 6e-17, snapped to
  0: a change of the model below 1e-16 m).
* The FK check is the chain reassociated around the wrist centre: with
  ``E = W456^T M`` (identity for an exact solution; ``M`` the wrist target of
  eq. (34), ``W456 = Rz(q4) A Rz(q5) Bm Rz(q6)``) the rotation error is the
  angle of E, and the TCP error is ``|dW - N0 (E^T - I) c|`` (dW the wrist
  centre error of the arm, ``N0 = rot(B)^T rot(T) rot(L6)^T``,
  ``c = rot(L6) w_tcp``), algebraically the FK error of the whole chain.
* Poses are processed in chunks that fit the CPU cache; all arrays are 1-D
  over the chunk's poses (no Python loop over poses).

Poses that need more than the closed forms (an FK error above
``POLISH_TRIGGER`` in some slot, a tie in the elbow name, a repeated name) are
marked ``fallback``; ``reference.solve`` redoes them with the general path.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.products import dot, matvec
from .arm import DISCRIMINANT_TOL, ROOT_MERGE_TOL
from .limits import limit_kinds, representative
from .wrist import WRIST_FAMILY_TOL

__all__ = ["FastModel", "fast_model", "snap", "solve_fast"]

#: Poses per chunk: large enough that numpy's per-call overhead is small, small enough
#: that the live arrays (~100 of CHUNK doubles) mostly stay in cache (measured best).
CHUNK = 8192
#: Entries of constant rotations within this of 0 or +-1 are snapped (rounding of cos(90 deg)).
SNAP = 1e-15
#: A slot whose FK error exceeds this (m, rad) sends its pose to the general path
#: (Newton polish); the closed forms leave ~1e-15.
POLISH_TRIGGER = 1e-13
#: |h| of the elbow definition below this (relative to the arm size) is a tie: the
#: general path resolves it.
ELBOW_TIE = 1e-9


def snap(C: np.ndarray) -> np.ndarray:
    """A copy of C with entries within SNAP of 0 or +-1 set to exactly that."""
    C = np.array(C, float)
    C[np.abs(C) < SNAP] = 0.0
    C[np.abs(C - 1) < SNAP] = 1.0
    C[np.abs(C + 1) < SNAP] = -1.0
    return C


def _cmul(C: np.ndarray, v):
    """``C @ v`` for a constant (3, 3) C and v a list of 3 arrays or numbers."""
    out = []
    for i in range(3):
        acc = None
        for j in range(3):
            c = C[i, j]
            if c == 0.0:
                continue
            term = v[j] if c == 1.0 else (-v[j] if c == -1.0 else c * v[j])
            acc = term if acc is None else acc + term
        out.append(0.0 if acc is None else acc)
    return out


def _cmul_cols(C: np.ndarray, cols):
    """``C @ X`` for X given as a list of 3 columns (each a list of 3 arrays)."""
    return [_cmul(C, col) for col in cols]


def _rzt(c, s, v):
    """``Rz(q)^T v`` from (cos, sin) for v a list of 3."""
    return [c * v[0] + s * v[1], c * v[1] - s * v[0], v[2]]


def _rz(c, s, v):
    """``Rz(q) v``."""
    return [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]]


def _unit(x, y):
    """(x, y) / |(x, y)|, with (1, 0) where both are 0."""
    r2 = x * x + y * y
    zero = r2 == 0.0
    inv = 1.0 / np.sqrt(np.where(zero, 1.0, r2))
    return np.where(zero, 1.0, x * inv), y * inv


def _angle(s, c):
    """atan2 in (-pi, pi]: adding +0.0 turns a sine of -0.0 into +0.0 (no -pi)."""
    return np.arctan2(s + 0.0, c)


def _unit_nonzero(x, y):
    """(x, y) / |(x, y)| where (x, y) cannot be (0, 0) (a column of a rotation)."""
    inv = 1.0 / np.sqrt(x * x + y * y)
    return x * inv, y * inv


def _limit(fm, j: int, val, inside):
    """Joint j's in-limit representative of ``val`` and ``inside & within``."""
    return representative(fm.limit_kind[j], fm.lower[j], fm.upper[j], val, inside)


@dataclass(frozen=True)
class WristCheck:
    """Constants of the orthogonal wrist's closed form and of the reassociated FK check
    (``n0_columns``, ``wrist_slots``) for one robot, shared by the fast paths of
    spherical-wrist arms (``wrist_check_fields``)."""

    RBt: np.ndarray | None  # rot(B)^T, None when B is the identity
    tB: np.ndarray
    R6t: np.ndarray  # rot(L6)^T
    w_tcp: np.ndarray
    c_tool: np.ndarray  # rot(L6) w_tcp
    A: np.ndarray
    At: np.ndarray
    Bmt: np.ndarray
    b: np.ndarray  # Bm e3
    cphi: float
    sphi: float
    flip0: bool  # wrist slot 0 (psi = +psi0) is "flip"
    lower: np.ndarray
    upper: np.ndarray
    limit_kind: tuple  # per joint: "none" | "check" | "general"


def wrist_check_fields(robot, ref_model) -> dict:
    """The ``WristCheck`` fields of ``robot`` (orthogonal wrist), as keyword arguments."""
    B, L, _ = robot.chain
    wrist = ref_model.wrist
    ident = np.allclose(B[:3, :3], np.eye(3), atol=0, rtol=0)
    A = snap(wrist.A)
    Bm = snap(wrist.Bm)
    b = Bm[:, 2]
    phi = wrist.phi_a - wrist.phi_b
    # Flip of wrist slot 0: (z4 x z6) . z5 at psi = +pi/2, q4 = 0 (its sign is that of sin psi).
    c5, s5 = np.cos(np.pi / 2 + phi), np.sin(np.pi / 2 + phi)
    z6 = matvec(A, np.array([c5 * b[0] - s5 * b[1], s5 * b[0] + c5 * b[1], b[2]]))
    z5 = A[:, 2]
    return dict(
        RBt=None if ident else B[:3, :3].T.copy(),
        tB=B[:3, 3].copy(),
        R6t=L[5][:3, :3].T.copy(),
        w_tcp=ref_model.w_tcp,
        c_tool=matvec(L[5][:3, :3], ref_model.w_tcp),
        A=A,
        At=A.T.copy(),
        Bmt=Bm.T.copy(),
        b=b,
        cphi=float(np.cos(phi)),
        sphi=float(np.sin(phi)),
        flip0=bool((z5[1] * z6[0] - z5[0] * z6[1]) < 0),
        lower=robot.lower,
        upper=robot.upper,
        limit_kind=tuple(limit_kinds(robot)),
    )


@dataclass(frozen=True)
class FastModel(WristCheck):
    """Constants of the fast path for one robot (see ``fast_model``)."""

    n: np.ndarray  # axis 2 in the frame after J1 (n_z = 0)
    kappa: float
    R1t: np.ndarray
    R1: np.ndarray
    t1: np.ndarray
    R2t: np.ndarray
    R2_identity: bool  # rot(L2) = I (twist 2 and its offsets zero): q2 and q3 add
    R3t: np.ndarray  # rot(L3)^T
    U0: np.ndarray
    U1: np.ndarray
    U2: np.ndarray
    prismatic3: bool  # joint 3 slides (Stanford arm)
    b3: float  # U0 . U1 (prismatic joint 3)
    slide_up: float  # "up" when q3 >= this (prismatic joint 3, see reference names)
    c0: float  # |U0|^2 + |U1|^2 (revolute joint 3), |U0|^2 (prismatic)
    r3: float  # |(2 U0.U1, 2 U0.U2)|
    cb3: float
    sb3: float
    nsh: np.ndarray  # shoulder normal, frame after J1
    S1: np.ndarray
    mvec: np.ndarray
    ez: tuple
    em: tuple
    up: float
    scale: float


def fast_model(robot, ref_model) -> FastModel | None:
    """The fast-path constants, or None when the robot's geometry is not covered."""
    arm, wrist = ref_model.arm, ref_model.wrist
    if arm.case != "q1-first" or not wrist.always_reachable:
        return None
    _, L, _ = robot.chain
    n = arm.R1[:, 2].copy()
    n[2] = 0.0
    n /= np.sqrt(dot(n, n))
    U0, U1, U2 = arm.U
    kc3, ks3 = dot(2 * U0, U1), dot(2 * U0, U2)
    r3 = float(np.hypot(kc3, ks3)) if not arm.prismatic3 else 1.0
    names = ref_model.names
    mvec = np.cross(n, [0.0, 0.0, 1.0])
    E2 = names["E2"]
    S1 = names["S1"]
    return FastModel(
        **wrist_check_fields(robot, ref_model),
        n=n,
        kappa=float(dot(arm.R1[:, 2], arm.t1) + U0[2]),
        R1t=snap(arm.R1.T),
        R1=snap(arm.R1),
        t1=arm.t1.copy(),
        R2t=snap(arm.R2.T),
        R2_identity=bool((snap(arm.R2) == np.eye(3)).all()),
        R3t=snap(L[2][:3, :3].T),
        U0=U0,
        U1=U1,
        U2=U2,
        prismatic3=arm.prismatic3,
        b3=float(dot(U0, U1)),
        slide_up=float(dot(E2, U1) - dot(U0, U1)),
        c0=float(dot(U0, U0) if arm.prismatic3 else dot(U0, U0) + dot(U1, U1)),
        r3=r3,
        cb3=float(kc3 / r3),
        sb3=float(ks3 / r3),
        nsh=names["n"],
        S1=S1,
        mvec=mvec,
        ez=along(L[0], E2, np.array([0.0, 0.0, 1.0]), S1[2]),
        em=along(L[0], E2, mvec, dot(S1, mvec)),
        up=names["up"],
        scale=arm.scale,
    )


def along(L1: np.ndarray, E2: np.ndarray, g: np.ndarray, shift: float) -> tuple:
    """``g . (R1 Rz(q2) E2 + t1) - shift = k0 + kc c2 + ks s2``: ``(k0, kc, ks)`` for a
    direction g (3,) in the frame after J1, ``L1`` (4, 4) = [R1, t1] and E2 (3,) a point
    in the frame where joint 2 acts (the elbow point of the names)."""
    R1, t1 = L1[:3, :3], L1[:3, 3]
    gl = matvec(R1.T, g)
    return (
        gl[2] * E2[2] + dot(g, t1) - shift,
        gl[0] * E2[0] + gl[1] * E2[1],
        gl[1] * E2[0] - gl[0] * E2[1],
    )


def solve_fast(fm: FastModel, T: np.ndarray):
    """Solve poses ``T`` (N, 4, 4). Returns a dict of arrays (see ``_solve_chunk``)."""
    N = T.shape[0]
    out = slot_outputs(
        N, sin_t=((4,), float), boundary=((), bool), axis1=((), float), fallback=((), bool)
    )
    bufs = SlotBuffers(min(N, CHUNK), out)  # one set for all chunks: allocated once
    for start in range(0, N, CHUNK):  # chunks of poses for the cache, not a loop over poses
        _solve_chunk(fm, T[start : start + CHUNK], out, slice(start, start + CHUNK), bufs)
    return out


def slot_outputs(N: int, **extra) -> dict:
    """A fast path's result arrays for N poses: ``q`` (N, 8, 6), ``ok``, ``t_err``,
    ``r_err``, ``code``, ``within`` (N, 8), and ``extra`` given as name=(shape after N,
    dtype)."""
    out = {
        "q": np.empty((N, 8, 6)),
        "ok": np.empty((N, 8), bool),
        "t_err": np.empty((N, 8)),
        "r_err": np.empty((N, 8)),
        "code": np.empty((N, 8), np.int8),
        "within": np.empty((N, 8), bool),
    }
    for name, (shape, dtype) in extra.items():
        out[name] = np.empty((N, *shape), dtype)
    return out


#: Names of the pose entries ``formulas`` takes: rows 0-2 of T, row-major.
POSE_ENTRIES = [f"T{i}{j}" for i in range(3) for j in range(4)]


def _solve_chunk(fm: FastModel, T: np.ndarray, out: dict, rows: slice, bufs) -> None:
    Tc = np.ascontiguousarray(T[:, :3].transpose(1, 2, 0))  # (3, 4, n): entries as 1-D arrays
    part = bufs.first(T.shape[0])
    formulas(fm, part, *(Tc[i, j] for i in range(3) for j in range(4)))
    part.copy_to(out, rows)


class SlotBuffers:
    """Where a fast path's ``formulas`` put their results for a chunk of C poses:
    ``bufs[name, slot] = value`` (or ``name, slot, joint``, or just ``name``), written
    at once into slot-major buffers (contiguous rows, and the chunk's temporaries are
    freed and reused while in cache), transposed into the output (``like``: arrays
    (N, ...) by name) at the end. Allocated once per call: fresh buffers for every chunk
    would be fresh pages for every chunk (~2,000 page faults each)."""

    def __init__(self, C: int, like: dict):
        self.bufs = {k: np.empty((*a.shape[1:], C), a.dtype) for k, a in like.items()}

    def first(self, C: int) -> SlotBuffers:
        """The same buffers for the first C poses (a shorter last chunk)."""
        if all(buf.shape[-1] == C for buf in self.bufs.values()):
            return self
        part = object.__new__(SlotBuffers)
        part.bufs = {k: buf[..., :C] for k, buf in self.bufs.items()}
        return part

    def __setitem__(self, key, value) -> None:
        if isinstance(key, tuple):
            self.bufs[key[0]][key[1:]] = value
        else:
            self.bufs[key][...] = value

    def copy_to(self, out: dict, rows: slice) -> None:
        for k, buf in self.bufs.items():
            out[k][rows] = np.moveaxis(buf, -1, 0)


def traced_results(formulas, model, *entries) -> dict:
    """``formulas(model, put, *entries)`` with the results it puts collected as nested
    lists ([slot][joint]), for ``trace.compile_formulas``."""
    got: dict = {}

    class Put:
        def __setitem__(self, key, value):
            got[key] = value

    formulas(model, Put(), *entries)
    cells: dict = {}
    for key, value in got.items():
        name, idx = (key[0], key[1:]) if isinstance(key, tuple) else (key, ())
        cells.setdefault(name, {})[idx] = value
    out: dict = {}
    for name, c in cells.items():
        if () in c:
            out[name] = c[()]
        elif len(next(iter(c))) == 1:
            out[name] = [c[(i,)] for i in range(len(c))]
        else:
            n0, n1 = (1 + max(i[d] for i in c) for d in (0, 1))
            out[name] = [[c[(i, j)] for j in range(n1)] for i in range(n0)]
    return out


def formulas(fm: FastModel, out, *entries) -> None:
    """The closed forms for poses given by their entries (``POSE_ENTRIES``, each a 1-D
    array over poses, or one ``trace.Sym``), put into ``out`` (``SlotBuffers``): ``q``
    (slot, joint), ``ok``, ``t_err``, ``r_err``, ``code``, ``within`` (8 slots each),
    ``sin_t`` (4), ``boundary``, ``axis1``, ``fallback``. Element-wise only: no branch
    on a value."""
    Tc = [entries[4 * i : 4 * i + 4] for i in range(3)]
    R = [[Tc[i][j] for j in range(3)] for i in range(3)]
    w = fm.w_tcp
    # Steps 1-3: W = T [w_tcp, 1]; p = B^-1 W (eq. (28)-(29)).
    Wv = [R[i][0] * w[0] + R[i][1] * w[1] + R[i][2] * w[2] + Tc[i][3] for i in range(3)]
    if fm.RBt is None:
        p = [Wv[i] - fm.tB[i] for i in range(3)]
    else:
        p = _cmul(fm.RBt, [Wv[i] - fm.tB[i] for i in range(3)])
    N0 = n0_columns(fm, R)
    nx, ny = fm.n[0], fm.n[1]
    kc = nx * p[0] + ny * p[1]
    ks = nx * p[1] - ny * p[0]
    rho2 = kc * kc + ks * ks
    axis1 = np.sqrt(rho2)
    kap = fm.kappa
    size2 = fm.scale**2
    # Step 4, q1: (Rz(q1) n) . p = kappa, roots base +- delta.
    disc1 = rho2 - kap * kap
    ok1 = disc1 >= -DISCRIMINANT_TOL * size2
    sd1 = np.sqrt(np.maximum(disc1, 0.0))
    merge1 = sd1 < ROOT_MERGE_TOL * axis1
    sd1 = np.where(merge1, 0.0, sd1)
    on_axis = axis1 < ROOT_MERGE_TOL * fm.scale
    boundary = ok1 & merge1 & ~on_axis
    q1s, c1s, s1s = [], [], []
    for sgn in (1.0, -1.0):
        c1, s1 = _unit(kc * kap - sgn * ks * sd1, ks * kap + sgn * kc * sd1)
        c1s.append(c1)
        s1s.append(s1)
        q1s.append(_angle(s1, c1))
    inside1 = []
    for i in range(2):
        q1s[i], ins = _limit(fm, 0, q1s[i], True)
        inside1.append(ins)
    t1 = fm.t1
    tie_any = bad = False
    for i in range(2):
        c1, s1 = c1s[i], s1s[i]
        ok_i = ok1 & ~(merge1 & (i == 1))  # a merged q1 root is listed once
        inside_i = inside1[i]
        lpt = _rzt(c1, s1, p)  # Rz(q1)^T p
        front = lpt[0] * fm.nsh[0] + lpt[1] * fm.nsh[1] + lpt[2] * fm.nsh[2] >= 0
        y = _cmul(fm.R1t, [lpt[0] - t1[0], lpt[1] - t1[1], lpt[2] - t1[2]])
        yy = y[0] * y[0] + y[1] * y[1] + y[2] * y[2]
        if fm.prismatic3:
            # slide q3 from |U0 + q3 U1|^2 = |y|^2 (|U1| = 1): q3 = -b +- sqrt(b^2 - c).
            disc3 = fm.b3 * fm.b3 - (fm.c0 - yy)
            ok3 = disc3 >= -DISCRIMINANT_TOL * size2
            sd3 = np.sqrt(np.maximum(disc3, 0.0))
            merge3 = sd3 < ROOT_MERGE_TOL
        else:
            # q3 from |u(q3)|^2 = |y|^2: kc3 cos + ks3 sin = k0.
            k0 = yy - fm.c0
            disc3 = fm.r3 * fm.r3 - k0 * k0
            ok3 = disc3 >= -DISCRIMINANT_TOL * size2 * size2
            sd3 = np.sqrt(np.maximum(disc3, 0.0))
            merge3 = sd3 < ROOT_MERGE_TOL * fm.r3
        sd3 = np.where(merge3, 0.0, sd3)
        boundary |= ok_i & ok3 & merge3
        # Rz(q1)^T N0 then R1^T: shared by both elbow roots.
        Mq1 = _cmul_cols(fm.R1t, [_rzt(c1, s1, col) for col in N0])
        wz = lpt[2] - fm.S1[2]
        wm = lpt[0] * fm.mvec[0] + lpt[1] * fm.mvec[1] - dot(fm.S1, fm.mvec)
        for j in range(2):
            a = 2 * i + j
            ok_a = ok_i & ok3 & ~(merge3 & (j == 1))
            sg = 1.0 if j == 0 else -1.0
            U0, U1, U2 = fm.U0, fm.U1, fm.U2
            if fm.prismatic3:
                x3 = -fm.b3 + sg * sd3
                ux = U0[0] + x3 * U1[0]
                uy = U0[1] + x3 * U1[1]
            else:
                c3, s3 = _unit(
                    fm.cb3 * k0 - sg * fm.sb3 * sd3, fm.sb3 * k0 + sg * fm.cb3 * sd3
                )  # cos/sin(base3 +- delta3), times r3
                ux = U0[0] + c3 * U1[0] + s3 * U2[0]
                uy = U0[1] + c3 * U1[1] + s3 * U2[1]
            # q2 with Rz(q2) u_xy = y_xy.
            X = ux * y[0] + uy * y[1]
            Y = ux * y[1] - uy * y[0]
            c2, s2 = _unit(X, Y)
            q2, inside_a = _limit(fm, 1, _angle(s2, c2), inside_i)
            q3, inside_a = _limit(fm, 2, x3 if fm.prismatic3 else _angle(s3, c3), inside_a)
            # Wrist centre error in the frame after J1: R1 Rz(q2) u + t1 - Rz(q1)^T p.
            ru = _cmul(fm.R1, _rz(c2, s2, [ux, uy, U0[2]]))
            dW = [ru[k] + t1[k] - lpt[k] for k in range(3)]
            dW_norm = np.sqrt(dW[0] * dW[0] + dW[1] * dW[1] + dW[2] * dW[2])
            dW = _rz(c1, s1, dW)  # in frame B
            # Elbow: E in the plane normal to axis 2 (frame after J1), vs the line S-W.
            ez = fm.ez[0] + fm.ez[1] * c2 + fm.ez[2] * s2
            em = fm.em[0] + fm.em[1] * c2 + fm.em[2] * s2
            hnum = fm.up * wm * (ez * wm - wz * em)
            wn2 = wz * wz + wm * wm
            h = hnum / np.where(wn2 > 0, wn2, 1.0)
            if not fm.prismatic3:
                tie_any |= ok_a & (np.abs(h) <= ELBOW_TIE * fm.scale)
            if fm.prismatic3:  # (W - E) . z3 = q3 + U0.U1 - E2.U1 (frame after J2)
                down = x3 < fm.slide_up
            else:
                down = ~(h > 0)
            # M = rot(L3)^T Rz(q3)^T rot(L2)^T Rz(q2)^T R1^T Rz(q1)^T N0 (eq. (34)).
            if fm.prismatic3:  # J3 = Tz(q3) does not turn
                M = _cmul_cols(fm.R3t, _cmul_cols(fm.R2t, [_rzt(c2, s2, col) for col in Mq1]))
            else:
                M = wrist_target(fm, Mq1, c2, s2, c3, s3)
            bad = bad | wrist_slots(
                fm, out, a, M, N0, dW, dW_norm, (q1s[i], q2, q3), inside_a, ok_a, front, down
            )
    out["boundary"] = boundary
    out["axis1"] = axis1
    out["fallback"] = bad | tie_any


def n0_columns(fm, R):
    """``N0 = rot(B)^T rot(T) rot(L6)^T`` as 3 columns (lists of 3) for the pose rotation
    ``R`` given as rows (``R[i][j]`` arrays or ``trace.Sym``)."""
    RT_cols = [[R[0][j], R[1][j], R[2][j]] for j in range(3)]
    if fm.RBt is not None:
        RT_cols = _cmul_cols(fm.RBt, RT_cols)
    return [
        [sum(RT_cols[k][i] * fm.R6t[k, j] for k in range(3) if fm.R6t[k, j] != 0) for i in range(3)]
        for j in range(3)
    ]


def wrist_target(fm, Mq1, c2, s2, c3, s3):
    """The wrist target ``M = rot(L3)^T Rz(q3)^T rot(L2)^T Rz(q2)^T Mq1`` (eq. (34)) of a
    revolute joint 3, ``Mq1 = R1^T Rz(q1)^T N0``, as 3 columns; ``fm`` has ``R2t``,
    ``R3t`` and ``R2_identity``."""
    if fm.R2_identity:  # Rz(q3)^T Rz(q2)^T = Rz(q2 + q3)^T: one rotation
        c23, s23 = c2 * c3 - s2 * s3, s2 * c3 + c2 * s3
        return _cmul_cols(fm.R3t, [_rzt(c23, s23, col) for col in Mq1])
    M2 = _cmul_cols(fm.R2t, [_rzt(c2, s2, col) for col in Mq1])
    return _cmul_cols(fm.R3t, [_rzt(c3, s3, col) for col in M2])


def wrist_slots(fm, out, a, M, N0, dW, dW_norm, q123, inside_a, ok_a, front, down):
    """The orthogonal wrist's two solutions of arm solution ``a`` and their FK check
    (module docstring), put into ``out`` as slots ``2a``, ``2a + 1`` (``q``, ``within``,
    ``ok``, ``t_err``, ``r_err``, ``code``, and ``sin_t`` of ``a``).

    ``fm``: a ``WristCheck``; ``M`` the wrist target (eq. (34)) and ``N0`` as 3 columns;
    ``dW`` the arm's wrist-centre error in frame B (3) and ``dW_norm`` its length;
    ``q123`` the arm joints (in-limit representatives), ``inside_a`` whether they are
    inside their limits, ``ok_a`` whether the arm solution exists, ``front`` / ``down``
    its shoulder and elbow names. Returns whether some computed slot is off by more than
    ``POLISH_TRIGGER``. Element-wise only."""
    bad = False
    m = M[2]
    sin_t = np.sqrt(m[0] * m[0] + m[1] * m[1])
    out["sin_t", a] = sin_t
    cos_t = m[2]
    family = sin_t < WRIST_FAMILY_TOL
    for k in range(2):
        slot = 2 * a + k
        ok_s = ok_a & ~(family & (k == 1))
        sk = 1.0 if k == 0 else -1.0
        # q5 = +-psi0 + phi, psi0 = theta (orthogonal wrist).
        c5 = cos_t * fm.cphi - sk * sin_t * fm.sphi
        s5 = sk * sin_t * fm.cphi + cos_t * fm.sphi
        # (c5, s5) is unit to rounding: (m_z, |m_xy|) is the unit vector m.
        b = fm.b
        rb = [c5 * b[0] - s5 * b[1], s5 * b[0] + c5 * b[1], b[2]]
        g = _cmul(fm.A, rb)
        X4 = g[0] * m[0] + g[1] * m[1]
        Y4 = g[0] * m[1] - g[1] * m[0]
        X4 = np.where(family, 1.0, X4)
        Y4 = np.where(family, 0.0, Y4)
        c4, s4 = _unit_nonzero(X4, Y4)  # |(X4, Y4)| = |g_xy| |m_xy| > 0 or (1, 0)
        # X = Bm^T Rz(q5)^T A^T Rz(q4)^T M, column by column.
        Xc = [_cmul(fm.Bmt, _rzt(c5, s5, _cmul(fm.At, _rzt(c4, s4, col)))) for col in M]
        c6, s6 = _unit_nonzero(Xc[0][0], Xc[0][1])
        # E = Rz(q6)^T X: its angle is the rotation error.
        E = [_rzt(c6, s6, col) for col in Xc]  # E[col][row]
        vx = E[1][2] - E[2][1]
        vy = E[2][0] - E[0][2]
        vz = E[0][1] - E[1][0]
        tr = E[0][0] + E[1][1] + E[2][2]
        # atan2(|vee| / 2, (tr - 1) / 2), the common factor 1/2 dropped
        r_e = np.arctan2(np.sqrt(vx * vx + vy * vy + vz * vz), tr - 1.0)
        # TCP error: dW - N0 (E^T - I) c (just |dW| when W is the TCP, c = 0).
        c = fm.c_tool
        if np.any(c != 0):
            d = [E[r][0] * c[0] + E[r][1] * c[1] + E[r][2] * c[2] - c[r] for r in range(3)]
            e = [dW[r] - (N0[0][r] * d[0] + N0[1][r] * d[1] + N0[2][r] * d[2]) for r in range(3)]
            t_e = np.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
        else:
            t_e = dW_norm
        inside = inside_a
        for jj, val in ((3, _angle(s4, c4)), (4, _angle(s5, c5)), (5, _angle(s6, c6))):
            val, inside = _limit(fm, jj, val, inside)
            out["q", slot, jj] = val
        for jj, val in enumerate(q123):
            out["q", slot, jj] = val
        out["within", slot] = inside
        out["ok", slot] = ok_s
        out["t_err", slot] = t_e
        out["r_err", slot] = r_e
        bad = bad | off_by_more(ok_s, t_e, r_e)
        flip = (fm.flip0 if k == 0 else not fm.flip0) & ~family & (sin_t > 0)
        out["code", slot] = 4 * ~front + 2 * down + flip
    return bad


def off_by_more(ok, t_err, r_err):
    """Whether a computed slot's FK error exceeds ``POLISH_TRIGGER`` (element-wise)."""
    return ok & ((t_err > POLISH_TRIGGER) | (r_err > POLISH_TRIGGER))
