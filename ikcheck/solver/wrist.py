"""The wrist orientation problem: q4, q5, q6 of a spherical wrist, eq. (34) of the notes.

On the canonical chain the wrist's rotation is

    Rz(q4) A Rz(q5) Bm Rz(q6) = M,     M = rot(F3)^T rot(T) rot(L6)^T

with ``A = rot(L4)``, ``Bm = rot(L5)`` and ``F3 = B J1 L1 J2 L2 J3 L3`` the frame in
which joint 4 acts. Any twists are allowed (not only +-90 degrees).

* q5: axis 6 is ``m = M e3`` and also ``Rz(q4) A Rz(q5) b`` (b = Bm e3); Rz(q4)
  keeps z components, so ``(A^T e3) . Rz(q5) b = m_z``. With beta4 the angle
  between axes 4 and 5, beta5 that between axes 5 and 6, and theta the angle
  between axes 4 and 6 (``atan2(|m_xy|, m_z)``), this is the spherical law of
  cosines ``cos psi = (cos theta - cos beta4 cos beta5) / (sin beta4 sin beta5)``
  with ``psi = q5 + phi_b - phi_a``; its two roots ``psi = +-psi0`` are the wrist
  flip/no-flip pair. ``psi0`` is computed from the half-angle form

      tan^2(psi0 / 2) = sin((theta + b4 - b5)/2) sin((theta - b4 + b5)/2)
                        / (sin((b4 + b5 + theta)/2) sin((b4 + b5 - theta)/2))

  which keeps full accuracy near the wrist singularity, where ``arccos`` would
  lose half the digits. Outside the range ``|b4 - b5| <= theta <= b4 + b5`` the
  orientation is not reachable (only possible when beta4, beta5 are not both 90).
* q4 turns ``g = A Rz(q5) b`` onto m about axis 4 (atan2 of cross and dot of
  their x-y parts).
* q6 from the remaining rotation ``Rz(q6) = (Rz(q4) A Rz(q5) Bm)^T M``.

Wrist singularity: axes 4 and 6 aligned (theta = 0 or pi, possible when
beta4 = beta5 or beta4 + beta5 = pi). Then only q4 + c q6 is fixed (c = +1 when
axis 6 points along axis 4, m_z > 0, else -1): a one-parameter family. Below
``WRIST_FAMILY_TOL`` it is listed once, by a representative chosen with the joint
limits (``family_split``): with q6_0 the q6 that makes the pose exact at q4 = 0,
the members are ``(q4, q6_0 - c q4)``; the representative is the q4 closest to 0
such that q4 and q6 (modulo 2 pi) are both inside their limits, at least
``joint_limits.FAMILY_LIMIT_MARGIN`` inside any limit it had to be moved to; if
no member has both inside, the q4 closest to 0 inside q4's limits (q4 = 0 when
they contain 0, the representative of old).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.angles import TWO_PI, lowest_turn
from ..model.products import vecmat
from .limits import LIMIT_TOL, shrunk, wrap_angle

__all__ = ["WristModel", "family_split", "solve_wrist", "wrist_model"]

#: sin(theta) (axes 4 and 6) below which the wrist is treated as exactly singular
#: (q4 = 0 representative). Rotation input carries ~1e-16 of rounding; at
#: sin(theta) = 1e-12 the q4/q6 split is already only good to ~1e-4 rad while the
#: pose stays exact, so the two branches are indistinguishable members of the family.
WRIST_FAMILY_TOL = 1e-12
#: A negative half-angle product above -this is rounding at the orientation
#: boundary of a non-orthogonal wrist (products of sines, dimensionless).
WRIST_DISC_TOL = 1e-14


@dataclass(frozen=True)
class WristModel:
    """Constants of the wrist problem: rotations A = rot(L4), Bm = rot(L5) (3, 3)
    and the angles beta4, beta5, phi_a, phi_b of the module docstring (rad);
    ``limits4``, ``limits6``: (lower, upper) of joints 4 and 6 (rad), for the
    representative of the singular family."""

    A: np.ndarray
    Bm: np.ndarray
    beta4: float
    beta5: float
    phi_a: float
    phi_b: float
    limits4: tuple[float, float] = (-np.inf, np.inf)
    limits6: tuple[float, float] = (-np.inf, np.inf)

    @property
    def can_be_singular(self) -> bool:
        """Axes 4 and 6 can align (beta4 = beta5 or beta4 + beta5 = pi)."""
        return abs(self.beta4 - self.beta5) < 1e-9 or abs(self.beta4 + self.beta5 - np.pi) < 1e-9

    @property
    def always_reachable(self) -> bool:
        """Every orientation is reachable (beta4 = beta5 = pi/2)."""
        return abs(self.beta4 - np.pi / 2) < 1e-12 and abs(self.beta5 - np.pi / 2) < 1e-12


def wrist_model(robot) -> WristModel:
    """The wrist constants of ``robot`` (joints 4-6 revolute, a spherical wrist)."""
    _, L, _ = robot.chain
    A = L[3][:3, :3].copy()
    Bm = L[4][:3, :3].copy()
    ar = A[2, :]  # axis 4 seen from the frame where joint 5 acts
    b = Bm[:, 2]  # axis 6 in the frame where joint 5 acts (before Rz(q5))
    return WristModel(
        A=A,
        Bm=Bm,
        beta4=float(np.arctan2(np.hypot(ar[0], ar[1]), ar[2])),
        beta5=float(np.arctan2(np.hypot(b[0], b[1]), b[2])),
        phi_a=float(np.arctan2(ar[1], ar[0])),
        phi_b=float(np.arctan2(b[1], b[0])),
        limits4=(float(robot.lower[3]), float(robot.upper[3])),
        limits6=(float(robot.lower[5]), float(robot.upper[5])),
    )


def family_split(model: WristModel, q6_0: np.ndarray, c: np.ndarray):
    """The representative (q4, q6) of singular wrist families (module docstring).

    ``q6_0`` (...): q6 of the member with q4 = 0 (rad); ``c`` (...): +-1, the
    family is ``q6 = q6_0 - c q4``. Returns ``(q4, q6)``, each (...), rad.
    """
    lo4, hi4 = shrunk(*model.limits4)
    lo6, hi6 = shrunk(*model.limits6)
    # The q4 closest to 0 inside q4's limits: 0 itself when they allow it (LIMIT_TOL, as
    # joint_limits judges "inside"), else the nearest limit, the margin inside it.
    l4, u4 = model.limits4[0] - LIMIT_TOL, model.limits4[1] + LIMIT_TOL
    target = np.full_like(q6_0, 0.0 if l4 <= 0.0 <= u4 else np.clip(0.0, lo4, hi4))
    q6 = q6_0 - c * target
    l6, u6 = model.limits6[0] - LIMIT_TOL, model.limits6[1] + LIMIT_TOL
    fits = lowest_turn(q6, l6) <= u6  # an in-limit turn of q6
    if hi6 - lo6 >= TWO_PI or fits.all():  # q6 does not constrain q4 here
        return target, q6
    # q6_0 - c q4 + 2 pi k in [lo6, hi6]  <=>  q4 in [min(e1, e2), max(e1, e2)],
    # e = c (q6_0 + 2 pi k - lo6 / hi6); try the turns k whose interval is near target.
    mid6 = 0.5 * (lo6 + hi6)
    k0 = np.round((c * target - q6_0 + mid6) / TWO_PI)
    best = np.full_like(q6_0, np.nan)
    for dk in (-1.0, 0.0, 1.0):  # the 3 intervals around target: a loop over turns
        k = k0 + dk
        e1 = c * (q6_0 + TWO_PI * k - lo6)
        e2 = c * (q6_0 + TWO_PI * k - hi6)
        a = np.maximum(np.minimum(e1, e2), lo4)
        b = np.minimum(np.maximum(e1, e2), hi4)
        x = np.clip(target, a, b)
        x = np.where(a <= b, x, np.nan)
        closer = np.isnan(best) | (np.abs(x - target) < np.abs(best - target))
        best = np.where(np.isfinite(x) & closer, x, best)
    q4 = np.where(fits | np.isnan(best), target, best)
    return q4, q6_0 - c * q4


def solve_wrist(model: WristModel, M: np.ndarray):
    """Both wrist solutions of ``M`` (..., 3, 3).

    Returns ``(q (..., 2, 3), ok (..., 2), sin_theta (...))``: slot 0 is
    ``psi = +psi0``, slot 1 ``psi = -psi0``; ``ok`` false where the orientation
    is not reachable; ``sin_theta`` = |m_xy| measures the distance from the
    wrist singularity.
    """
    m = M[..., :, 2]
    sin_t = np.hypot(m[..., 0], m[..., 1])
    theta = np.arctan2(sin_t, m[..., 2])
    b4, b5 = model.beta4, model.beta5
    num = np.sin((theta + b4 - b5) / 2) * np.sin((theta - b4 + b5) / 2)
    den = np.sin((b4 + b5 + theta) / 2) * np.sin((b4 + b5 - theta) / 2)
    ok = (num >= -WRIST_DISC_TOL) & (den >= -WRIST_DISC_TOL)
    psi0 = 2 * np.arctan2(np.sqrt(np.maximum(num, 0.0)), np.sqrt(np.maximum(den, 0.0)))
    q5 = np.stack([psi0, -psi0], -1) - model.phi_b + model.phi_a  # (..., 2)
    # g = A Rz(q5) b, then q4 turns g_xy onto m_xy.
    b = model.Bm[:, 2]
    c5, s5 = np.cos(q5), np.sin(q5)
    rb = np.stack(
        [c5 * b[0] - s5 * b[1], s5 * b[0] + c5 * b[1], np.broadcast_to(b[2], c5.shape)], -1
    )
    g = vecmat(rb, model.A.T)
    mx, my = m[..., None, 0], m[..., None, 1]
    q4 = np.arctan2(g[..., 0] * my - g[..., 1] * mx, g[..., 0] * mx + g[..., 1] * my)
    family = sin_t < WRIST_FAMILY_TOL
    q4 = np.where(family[..., None], 0.0, q4)  # the member with q4 = 0 first
    # Rz(q6) e1 = Bm^T Rz(q5)^T A^T Rz(q4)^T (M e1)
    x = M[..., None, :, 0]  # (..., 1, 3)
    c4, s4 = np.cos(q4), np.sin(q4)
    x = np.stack(
        [
            c4 * x[..., 0] + s4 * x[..., 1],
            -s4 * x[..., 0] + c4 * x[..., 1],
            np.broadcast_to(x[..., 2], c4.shape),
        ],
        -1,
    )
    x = vecmat(x, model.A)  # A^T x
    x = np.stack([c5 * x[..., 0] + s5 * x[..., 1], -s5 * x[..., 0] + c5 * x[..., 1], x[..., 2]], -1)
    x = vecmat(x, model.Bm)  # Bm^T x
    q6 = np.arctan2(x[..., 1], x[..., 0])
    if family.any():  # the representative inside the limits (rare: exact singularity)
        f = np.nonzero(family)
        sign = np.where(m[f][..., 2] >= 0, 1.0, -1.0)[..., None]
        q4[f], q6[f] = family_split(model, q6[f], np.broadcast_to(sign, q6[f].shape))
        q4[f], q6[f] = wrap_angle(q4[f]), wrap_angle(q6[f])
    q = np.stack([q4, wrap_angle(q5), q6], -1)
    return q, np.broadcast_to(ok[..., None], q5.shape), sin_t
