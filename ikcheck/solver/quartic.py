"""All four roots of a batch of real quartics, element-wise (no eigenproblem, no loop over rows).

``a4 x^4 + a3 x^3 + a2 x^2 + a1 x + a0 = 0`` with real coefficients, ``a4 != 0``. The
method is Ferrari's, made robust for double and clustered roots:

1. Divide by ``a4`` and scale ``x = s y`` so that every coefficient of the monic
   quartic in ``y`` is at most 1 in size and one of them is 1 (``s`` the Fujiwara-type
   bound of the roots): every root then has ``|y| < 2`` and the thresholds below are
   relative to 1.
2. The largest real root ``m`` of the resolvent cubic
   ``m^3 - c m^2 + (b d - 4 e) m - (b^2 e - 4 c e + d^2) = 0``
   splits ``y^4 + b y^3 + c y^2 + d y + e`` into two real quadratics
   ``(y^2 + alpha1 y + beta1)(y^2 + alpha2 y + beta2)`` (``m = beta1 + beta2``; the
   largest ``m`` always gives real factors). It is found in closed form (Cardano with
   the cancellation-free choice of cube root, or the trigonometric form for three real
   roots) and polished by Newton steps on the cubic.
3. The factorization is polished by Newton steps on its four equations
   (``alpha1 + alpha2 = b``, ``beta1 + beta2 + alpha1 alpha2 = c``, ...), each step kept
   only where it lowers the residual: near a double root split between the factors the
   Jacobian is singular and the closed form is already as good as the data allow.
4. Each quadratic gives two real roots (larger one first, the other by Vieta: no
   cancellation) or a complex-conjugate pair.

Accuracy: a simple root to a few ulps of the backward error (~1e-16 relative), a
double root to ~sqrt(1e-16) = 1e-8 (it is that ill-conditioned in the coefficients
themselves; a companion-matrix eigensolver splits it by as much). A double real root
comes out as two real roots or a conjugate pair with an imaginary part of that size,
never lost: callers accept near-real pairs by a tolerance and polish.
"""

from __future__ import annotations

import numpy as np

__all__ = ["quartic_roots"]

#: Newton steps on the resolvent cubic's root and on the factorization (quadratic
#: convergence from the closed forms' ~1e-15; the second step is a guard).
CUBIC_STEPS = 2
FACTOR_STEPS = 2


def quartic_roots(a4, a3, a2, a1, a0):
    """Roots of ``a4 x^4 + a3 x^3 + a2 x^2 + a1 x + a0`` (module docstring).

    Parameters
    ----------
    a4, a3, a2, a1, a0 : arrays, shape (N,)
        Real coefficients; ``a4`` must be non-zero (callers arrange it).

    Returns
    -------
    re, im : arrays, shape (N, 4)
        Real and imaginary parts of the roots: slots 0, 1 from the first quadratic
        factor, 2, 3 from the second; a complex pair has ``im`` of opposite signs
        and ``im = 0`` exactly for real roots.
    residual : array, shape (N,)
        Sum of the sizes of the factorization's four equations on the scaled monic
        quartic (its coefficients at most 1): the backward error, ~1e-16.
    """
    b, c, d, e = a3 / a4, a2 / a4, a1 / a4, a0 / a4
    # Scale: y = x / s with every coefficient of the monic quartic in y at most 1.
    s = np.maximum.reduce(
        [np.abs(b), np.sqrt(np.abs(c)), np.cbrt(np.abs(d)), np.sqrt(np.sqrt(np.abs(e)))]
    )
    s = np.where(s > 0, s, 1.0)  # y^4 = 0: the roots are 0, any scale will do
    b, c, d, e = b / s, c / (s * s), d / (s * s * s), e / (s * s * s * s)
    m = _resolvent_root(b, c, d, e)
    f1, f2 = _factor(b, c, d, e, m)
    f1, f2, residual = _polish_factors(b, c, d, e, f1, f2)
    re1, im1 = _quadratic(*f1)
    re2, im2 = _quadratic(*f2)
    re = np.stack([re1[0], re1[1], re2[0], re2[1]], -1) * s[:, None]
    im = np.stack([im1[0], im1[1], im2[0], im2[1]], -1) * s[:, None]
    return re, im, residual


def _resolvent_root(b, c, d, e):
    """Largest real root of ``m^3 + A m^2 + B m + C`` (A = -c, B = bd - 4e, C = 4ce - b^2 e
    - d^2), closed form then Newton; (N,)."""
    A = -c
    B = b * d - 4.0 * e
    C = 4.0 * c * e - b * b * e - d * d
    # m = y - A / 3: y^3 + P y + Q = 0
    P = B - A * A / 3.0
    Q = (2.0 * A * A * A - 9.0 * A * B) / 27.0 + C
    disc = 0.25 * Q * Q + P * P * P / 27.0
    one = disc > 0
    # One real root (Cardano): the cube root of the larger-magnitude term, the other
    # term from their product -P/3 (no cancellation).
    big = -0.5 * Q - np.where(Q >= 0, 1.0, -1.0) * np.sqrt(np.where(one, disc, 0.0))
    u = np.cbrt(big)
    safe_u = np.where(u != 0, u, 1.0)
    y1 = np.where(u != 0, u - P / (3.0 * safe_u), 0.0)
    # Three real roots (P <= 0): the largest of 2 sqrt(-P/3) cos(theta/3 - 2 pi k/3).
    r = np.sqrt(np.maximum(-P / 3.0, 0.0))
    safe_r = np.where(r > 0, r, 1.0)
    cos3 = np.clip(-Q / (2.0 * safe_r * safe_r * safe_r), -1.0, 1.0)
    y3 = np.where(r > 0, 2.0 * r * np.cos(np.arccos(cos3) / 3.0), 0.0)
    m = np.where(one, y1, y3) - A / 3.0
    for _ in range(CUBIC_STEPS):
        g = ((m + A) * m + B) * m + C
        dg = (3.0 * m + 2.0 * A) * m + B
        step = np.divide(g, dg, out=np.zeros_like(g), where=dg != 0)
        m_new = m - step
        g_new = ((m_new + A) * m_new + B) * m_new + C
        m = np.where(np.abs(g_new) < np.abs(g), m_new, m)
    return m


def _factor(b, c, d, e, m):
    """The two real quadratic factors ``(alpha, beta)`` of the monic quartic from the
    resolvent root m: ``y^4 + ... = (y^2 + b y / 2 + m / 2)^2 - (sE y + g)^2``."""
    E = np.maximum(0.25 * b * b - c + m, 0.0)  # >= 0 up to rounding for the largest m
    sE = np.sqrt(E)
    G = 0.5 * b * m - d  # = 2 sE g
    H = 0.25 * m * m - e  # = g^2
    # g from whichever relation is better conditioned: G / (2 sE) when sE is not small
    # against |g| (E^2 >= |H| means sE >= |g|), else sqrt(H) with the sign of G.
    by_div = E * E >= np.abs(H)
    safe = np.where(sE > 0, sE, 1.0)
    g = np.where(
        by_div & (sE > 0),
        G / (2.0 * safe),
        np.where(G >= 0, 1.0, -1.0) * np.sqrt(np.maximum(H, 0.0)),
    )
    half_b, half_m = 0.5 * b, 0.5 * m
    return (half_b - sE, half_m - g), (half_b + sE, half_m + g)


def _residual(b, c, d, e, a1, b1, a2, b2):
    """The four equations of the factorization, and the sum of their sizes."""
    r1 = a1 + a2 - b
    r2 = b1 + b2 + a1 * a2 - c
    r3 = a1 * b2 + a2 * b1 - d
    r4 = b1 * b2 - e
    return (r1, r2, r3, r4), np.abs(r1) + np.abs(r2) + np.abs(r3) + np.abs(r4)


def _polish_factors(b, c, d, e, f1, f2):
    """Newton steps on the factorization equations, each kept where it lowers the residual.

    With ``da2 = -r1 - da1`` the step solves the 3x3 system in (da1, db1, db2):
    ``(a2 - a1) da1 + db1 + db2 = R2``, ``(b2 - b1) da1 + a2 db1 + a1 db2 = R3``,
    ``b2 db1 + b1 db2 = R4`` (Cramer's rule, element-wise).
    """
    (a1, b1), (a2, b2) = f1, f2
    r, size = _residual(b, c, d, e, a1, b1, a2, b2)
    for _ in range(FACTOR_STEPS):
        r1, r2, r3, r4 = r
        R2 = -r2 + a1 * r1
        R3 = -r3 + b1 * r1
        R4 = -r4
        # rows: [p, 1, 1], [q, a2, a1], [0, b2, b1]
        p, q = a2 - a1, b2 - b1
        det = p * (a2 * b1 - a1 * b2) + q * q
        ok = det != 0
        inv = 1.0 / np.where(ok, det, 1.0)
        d_a1 = (R2 * (a2 * b1 - a1 * b2) - (R3 * b1 - a1 * R4) + (R3 * b2 - a2 * R4)) * inv
        d_b1 = (p * (R3 * b1 - a1 * R4) - R2 * (q * b1) + (q * R4)) * inv
        d_b2 = (p * (a2 * R4 - R3 * b2) - (q * R4) + R2 * (q * b2)) * inv
        d_a2 = -r1 - d_a1
        n1, m1, n2, m2 = a1 + d_a1, b1 + d_b1, a2 + d_a2, b2 + d_b2
        r_new, size_new = _residual(b, c, d, e, n1, m1, n2, m2)
        keep = ok & (size_new < size)
        a1, b1 = np.where(keep, n1, a1), np.where(keep, m1, b1)
        a2, b2 = np.where(keep, n2, a2), np.where(keep, m2, b2)
        r = tuple(np.where(keep, x, y) for x, y in zip(r_new, r))
        size = np.where(keep, size_new, size)
    return (a1, b1), (a2, b2), size


def _quadratic(alpha, beta):
    """Roots of ``y^2 + alpha y + beta``: ``((re0, re1), (im0, im1))``, each (N,)."""
    half = -0.5 * alpha
    D = half * half - beta
    real = D >= 0
    sq = np.sqrt(np.abs(D))
    big = half + np.where(half >= 0, sq, -sq)  # no cancellation
    safe = np.where(big != 0, big, 1.0)
    other = np.where(big != 0, beta / safe, 0.0)
    re0 = np.where(real, big, half)
    re1 = np.where(real, other, half)
    im0 = np.where(real, 0.0, sq)
    return (re0, re1), (im0, -im0)
