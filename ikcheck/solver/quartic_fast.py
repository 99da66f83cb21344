"""Element-wise finishing of the quartic path: wrist, names and FK check.

Applies to spherical-wrist arms whose q1..q3 come from Pieper's quartic (``arm``
case ``general``, a revolute joint 3: skew or non-orthogonal axes 1-3, e.g.
``general6r``) with an orthogonal wrist (beta4 = beta5 = 90 deg). The arm solutions
are ``arm.solve_arm``'s, bit for bit; what follows them is evaluated like the q1-first
fast path (``fast``), on 1-D arrays over a chunk of poses (the 4 arm solutions of each
pose at once), from the (cos, sin) of q1, q2, q3 (``ArmSolutions.trig``: most come from
the arm polish's last evaluation):

* the wrist target M (eq. (34)), the wrist q4..q6 in closed form and the
  reassociated FK check, by ``fast.wrist_slots`` (the TCP error from the arm's
  wrist-centre error dW = W(q1, q2, q3) - p, the rotation error from E = W456^T M);
* the configuration names by the reference's definitions (``reference`` module
  docstring) in the frame after J1, where axis 2 is the constant d2 = rot(L1) e3:
  front when ``Rz(q1)^T p . n >= 0``; up when ``h > 0``, h the height of the elbow
  point E above the line S-W in the plane normal to d2 (the in-plane components
  along ``ea``, the unit projection of e3, and ``eb = d2 x ea``:
  ``h = up |ea'| wb (ea_E wb - wa eb_E) / (wa^2 + wb^2)``, w = W - S, e = E - S,
  ``|ea'|`` the length of the projection of e3, E's components linear in
  (cos q2, sin q2)).

A pose whose listing the general path decides by a rule this path does not apply,
or where the two evaluations could round to different decisions, is marked
``fallback`` (``fallback_rows``), and ``reference`` solves it with the general path:
a double root of the quartic (``ArmSolutions.near_double``), W on axis 1, a tie of
a name (``FRONT_TIE``, ``ELBOW_TIE``), an FK error above ``POLISH_MARGIN`` times the
general path's polish trigger, a wrist at a family or singular-flag bound
(``SIN_T_GUARD``), a wrist joint within ``LIMIT_GUARD`` of a limit bound (q4 and q6
within ``SPLIT_GUARD / sin(theta)`` more: near the wrist singularity each carries the
rounding of M divided by sin(theta)).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.products import dot, norm
from .fast import (
    CHUNK,
    SlotBuffers,
    WristCheck,
    _cmul,
    _cmul_cols,
    _limit,
    _rz,
    _rzt,
    along,
    n0_columns,
    slot_outputs,
    snap,
    wrist_check_fields,
    wrist_slots,
    wrist_target,
)

__all__ = ["QuarticFastModel", "quartic_fast_model", "solve_quartic_finish"]

#: Poses per chunk of the finishing: its arrays hold the 4 arm solutions of each pose,
#: so a quarter of ``fast.CHUNK`` gives them the length (and cache footprint) of fast's.
FINISH_CHUNK = CHUNK // 4
#: |(W - O1) . n| below this (relative to the arm size) is a front/back tie: the two
#: evaluations of the name may round to different sides (they differ by ~1e-16).
FRONT_TIE = 1e-12
#: The elbow name's tie guard, relative to the general path's own tie bound (|h| at
#: most 1e-9 of the arm size decides by the bend about axis 3): twice it.
ELBOW_TIE_FACTOR = 2.0


@dataclass(frozen=True)
class QuarticFastModel(WristCheck):
    """Constants of the quartic path's finishing for one robot (``quartic_fast_model``).
    Frame after J1: ``R1``/``t1`` rot and translation of L1 (not shifted along axis 1)."""

    R1: np.ndarray
    R1t: np.ndarray
    t1: np.ndarray
    R2t: np.ndarray
    R2_identity: bool  # rot(L2) = I: q2 and q3 add
    R3t: np.ndarray  # rot(L3)^T
    U0: np.ndarray  # u(q3) = U0 + cos q3 U1 + sin q3 U2 (``ArmModel.U``)
    U1: np.ndarray
    U2: np.ndarray
    nsh: np.ndarray  # shoulder normal n, frame after J1
    ea: np.ndarray  # basis of the plane normal to axis 2, frame after J1
    eb: np.ndarray
    sa: float  # S . ea, S . eb (S the shoulder point)
    sb: float
    elbow_a: tuple  # (E - S) . ea = k0 + kc cos q2 + ks sin q2
    elbow_b: tuple
    up: float  # up sign times |projection of e3|: the up vector is up * ea
    front_tie: float  # m
    elbow_tie: float  # m


def quartic_fast_model(robot, ref_model) -> QuarticFastModel | None:
    """The constants, or None when ``robot`` is not covered (another arm case, a sliding
    joint 3, a wrist that is not orthogonal)."""
    arm, wrist = ref_model.arm, ref_model.wrist
    if arm.case != "general" or arm.prismatic3 or not wrist.always_reachable:
        return None
    _, L, _ = robot.chain
    names = ref_model.names
    d2 = L[0][:3, 2]
    ea = np.array([0.0, 0.0, 1.0]) - d2[2] * d2  # e3 projected on the plane normal to d2
    ea_len = float(norm(ea))  # > 0: axes 1 and 2 are not parallel (case general)
    ea = ea / ea_len
    eb = np.cross(d2, ea)
    S1, E2 = names["S1"], names["E2"]
    U0, U1, U2 = arm.U
    return QuarticFastModel(
        **wrist_check_fields(robot, ref_model),
        R1=snap(L[0][:3, :3]),
        R1t=snap(L[0][:3, :3].T),
        t1=L[0][:3, 3].copy(),
        R2t=snap(L[1][:3, :3].T),
        R2_identity=bool((snap(L[1][:3, :3]) == np.eye(3)).all()),
        R3t=snap(L[2][:3, :3].T),
        U0=U0,
        U1=U1,
        U2=U2,
        nsh=names["n"],
        ea=ea,
        eb=eb,
        sa=float(dot(S1, ea)),
        sb=float(dot(S1, eb)),
        elbow_a=along(L[0], E2, ea, dot(S1, ea)),
        elbow_b=along(L[0], E2, eb, dot(S1, eb)),
        up=names["up"] * ea_len,
        front_tie=FRONT_TIE * arm.scale,
        elbow_tie=ELBOW_TIE_FACTOR * 1e-9 * max(1.0, float(np.abs(L[:3, :3, 3]).max())),
    )


def solve_quartic_finish(fm: QuarticFastModel, T: np.ndarray, p: np.ndarray, arm) -> dict:
    """The wrist, names and FK check of arm solutions ``arm`` (``ArmSolutions``, N poses)
    for poses ``T`` (N, 4, 4) with wrist centres ``p`` (N, 3) in frame B. Returns a dict
    of arrays: ``q`` (N, 8, 6) in-limit representatives, ``ok``, ``t_err``, ``r_err``
    (m, rad, the reassociated check), ``code`` (name codes), ``within`` (N, 8), ``sin_t``
    (N, 4) per arm solution, ``tie`` (N,) a name decided within its tie guard."""
    N = T.shape[0]
    out = slot_outputs(N, sin_t=((4,), float), tie=((), bool))
    q_arm = np.nan_to_num(arm.q)
    bufs = SlotBuffers(min(N, FINISH_CHUNK), out)  # one set for all chunks: allocated once
    for start in range(0, N, FINISH_CHUNK):  # chunks for the cache, not a loop over poses
        rows = slice(start, start + FINISH_CHUNK)
        Tc = np.ascontiguousarray(T[rows, :3, :3].transpose(1, 2, 0))  # (3, 3, n)
        part = bufs.first(Tc.shape[-1])
        formulas(
            fm,
            part,
            [[Tc[i, j] for j in range(3)] for i in range(3)],
            list(np.ascontiguousarray(p[rows].T)),
            np.ascontiguousarray(q_arm[rows].transpose(1, 2, 0)),  # (4 slots, 3 joints, n)
            np.ascontiguousarray(arm.ok[rows].T),
            np.ascontiguousarray(arm.trig[rows].transpose(1, 2, 3, 0)),  # (4, 3, 2, n)
        )
        part.copy_to(out, rows)
    return out


class _ArmMajor:
    """``out`` for ``fast.wrist_slots`` run on the 4 arm solutions at once: its values are
    arrays of 4 n, arm solution by arm solution, and its slots 0 and 1 (``a`` = 0) stand
    for the slots ``2 a + k`` of every arm solution a (k = 0, 1)."""

    def __init__(self, out, n: int):
        self.out, self.n = out, n

    def __setitem__(self, key, value) -> None:
        name, slot, *rest = key
        buf = self.out.bufs[name]
        value = np.reshape(value, (4, self.n)) if np.ndim(value) else value
        if name == "sin_t":  # per arm solution, not per slot
            buf[...] = value
        else:
            buf[(slice(slot, None, 2), *rest)] = value


def formulas(fm: QuarticFastModel, out, R, p, q_arm, ok_arm, trig) -> None:
    """The finishing of one chunk: ``R`` the pose rotations as rows of 1-D arrays, ``p``
    the wrist centres (3 arrays), ``q_arm`` (4, 3, n) the arm solutions, ``ok_arm`` (4, n),
    ``trig`` (4, 3, 2, n) their cos and sin (``ArmSolutions.trig``); results put into
    ``out`` (``fast.SlotBuffers``) as in ``solve_quartic_finish``.
    Element-wise only, on the 4 arm solutions at once (arrays of 4 n: a quarter of the
    numpy calls, the same operations on each value)."""
    n = ok_arm.shape[-1]
    N0 = [[np.tile(x, 4) for x in col] for col in n0_columns(fm, R)]
    p = [np.tile(x, 4) for x in p]
    t1 = fm.t1
    q1, q2, q3 = (q_arm[:, j].reshape(-1) for j in range(3))
    ok_a = ok_arm.reshape(-1)
    c1, s1, c2, s2, c3, s3 = (trig[:, j, k].reshape(-1) for j in range(3) for k in range(2))
    inside = True
    reps = []
    for j, val in enumerate((q1, q2, q3)):
        val, inside = _limit(fm, j, val, inside)
        reps.append(val)
    lpt = _rzt(c1, s1, p)  # Rz(q1)^T p: W in the frame after J1
    # Shoulder: (W - O1) . n, n in the frame after J1.
    fdot = lpt[0] * fm.nsh[0] + lpt[1] * fm.nsh[1] + lpt[2] * fm.nsh[2]
    front = fdot >= 0
    # Wrist centre error in the frame after J1: R1 Rz(q2) u(q3) + t1 - Rz(q1)^T p.
    U0, U1, U2 = fm.U0, fm.U1, fm.U2
    u = [U0[k] + c3 * U1[k] + s3 * U2[k] for k in range(3)]
    ru = _cmul(fm.R1, _rz(c2, s2, u))
    dW = [ru[k] + t1[k] - lpt[k] for k in range(3)]
    dW_norm = np.sqrt(dW[0] * dW[0] + dW[1] * dW[1] + dW[2] * dW[2])
    dW = _rz(c1, s1, dW)  # in frame B
    # Elbow: E vs the line S-W in the plane normal to axis 2 (components along ea, eb).
    ea, eb = fm.ea, fm.eb
    wa = lpt[0] * ea[0] + lpt[1] * ea[1] + lpt[2] * ea[2] - fm.sa
    wb = lpt[0] * eb[0] + lpt[1] * eb[1] + lpt[2] * eb[2] - fm.sb
    xa = fm.elbow_a[0] + fm.elbow_a[1] * c2 + fm.elbow_a[2] * s2
    xb = fm.elbow_b[0] + fm.elbow_b[1] * c2 + fm.elbow_b[2] * s2
    wn2 = wa * wa + wb * wb
    h = fm.up * wb * (xa * wb - wa * xb) / np.where(wn2 > 0, wn2, 1.0)
    down = ~(h > 0)
    tie = ok_a & ((np.abs(h) <= fm.elbow_tie) | (np.abs(fdot) <= fm.front_tie))
    # M = rot(L3)^T Rz(q3)^T rot(L2)^T Rz(q2)^T R1^T Rz(q1)^T N0 (eq. (34)).
    Mq1 = _cmul_cols(fm.R1t, [_rzt(c1, s1, col) for col in N0])
    M = wrist_target(fm, Mq1, c2, s2, c3, s3)
    wrist_slots(fm, _ArmMajor(out, n), 0, M, N0, dW, dW_norm, reps, inside, ok_a, front, down)
    out["tie"] = tie.reshape(4, n).any(0)
