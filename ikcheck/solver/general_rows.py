"""The general 6R solver's work per candidate root, in one fixed order of operations.

``general.py`` treats each candidate root (4-8 per pose) in stages: the null vector of
the 12 x 12 polynomial at the root, the back substitution (q1 ... q6), and damped
Newton on the full forward kinematics. Between the transcendental functions (cos, sin,
arctan, arctan2: always numpy's, called by ``general.py`` on whole arrays, so that both
paths below get the same values), every stage is plain IEEE arithmetic (``+ - * /``,
sqrt, comparisons, numpy's rules for maximum / minimum / where) in an order fixed here:

* every sum is ``((0 + t_0) + t_1) + ...``, left to right, each product rounded;
* the 12 x 12 and 6 x 6 systems are solved by Gaussian elimination with partial
  pivoting (the first row of the largest ``|pivot|``) and back substitution, as
  ``model.products.solve`` (no BLAS or LAPACK, whose order depends on the kernel).

The functions of ``NUMPY`` are that arithmetic in numpy: the reference. ``_kernel.c``
has the same operations in C (``g6r_*``; built with ``-ffp-contract=off``, no FMA), so
``KERNEL`` gives the same bits, every row on its own (a row's result does not depend on
its batch), ~3-5x faster. ``stages()`` picks ``KERNEL`` when the compiled kernel is built
and enabled (``kernel.ENABLED``), else ``NUMPY``; ``tests/test_general6r_kernel.py``
compares the two, byte for byte.

Both also carry the companion matrices' eigenvalues (``eigvals``): LAPACK's in
``NUMPY``, the kernel's own routine in ``KERNEL`` (~2x faster; the same roots to rounding,
not the same bits, so the solver's last bits differ between the two, its counts do not).
``KERNEL`` also builds the polynomial (``pencil``: Householder QR of Q, the left null
space, the 12 x 12 coefficients) and the deflated companion matrices (``companion``:
Gauss-Jordan inverse and plain products) in C, several times faster than LAPACK's QR and
inverses and BLAS's products on these small matrices; ``NUMPY``'s are None
(``general._pencil``'s and ``general._companion``'s numpy code). Root finding as well: the same
roots to rounding, not the same bits.

Shapes: M candidates (rows), N poses of a block; ``n`` (M,) the pose of each row.
"""

from __future__ import annotations

from functools import lru_cache
from types import SimpleNamespace

import numpy as np

from ..model import products
from . import kernel

__all__ = ["BUILT", "KERNEL", "NUMPY", "stages"]


# ---------------------------------------------------------------- numpy (the reference)


def _sum(terms) -> np.ndarray:
    """``((0 + a_0 b_0) + a_1 b_1) + ...`` for (a, b) pairs (arrays that broadcast)."""
    acc = None
    for a, b in terms:
        acc = 0.0 + a * b if acc is None else acc + a * b
    return acc


def null_matrices(E: np.ndarray, n: np.ndarray, z: np.ndarray, flipped: np.ndarray) -> np.ndarray:
    """The 12 x 12 polynomials of rows ``n`` at roots ``z`` (M,), shifted: (M, 12, 12).

    ``E`` (3, N, 6, 12): the 6 equations' coefficients of x3^k (``general._pencil``; the
    polynomial is them and them times x4). ``z`` is x3, or 1/x3 where ``flipped`` (M,)
    (the reversed polynomial E2 + E1 z + E0 z^2: Horner from the other end). The
    diagonal gets ``1e-13 max|entry|``: a shift at rounding level that keeps the solve
    regular (some M(z) are exactly singular in floating point) without moving the null
    direction.
    """
    hi = np.where(flipped, 0, 2)
    top = E[hi, n] * z[:, None, None] + E[1, n]
    top *= z[:, None, None]
    top += E[2 - hi, n]
    m = len(z)
    Mz = np.zeros((m, 12, 12))
    Mz[:, :6] = top
    Mz[:, 6:, 3:] = top[..., :9]
    Mz.reshape(m, 144)[:, ::13] += 1e-13 * np.abs(top).max(axis=(1, 2), initial=0.0)[:, None]
    return Mz


#: Start of the inverse iteration: any vector with a component along every null
#: vector (a fixed, irregular one).
START_VECTOR = np.cos(np.arange(1, 13) * 1.7)


def _null_vectors(E, n, z, flipped) -> np.ndarray:
    """Unit null vectors (M, 12) of ``null_matrices``: one inverse-iteration solve from
    ``START_VECTOR`` (at a root known to rounding one solve lands on the null direction:
    the error is the ratio of M(z)'s two smallest singular values, ~1e-12 and less).
    A row whose elimination meets a zero pivot is not finite (the caller takes an SVD)."""
    Mz = null_matrices(E, n, z, flipped)
    with np.errstate(all="ignore"):
        x = products.solve(Mz, np.broadcast_to(START_VECTOR, (len(z), 12)))
        return x / np.sqrt(_sum((x[:, i], x[:, i]) for i in range(12)))[:, None]


def _ratios(v: np.ndarray) -> np.ndarray:
    """The least-squares ratios of the null vectors ``v`` (M, 12) = ``x4^i x5^j`` (4 x 3):
    (2, M, 2), ``[0]`` = (x4, x5) fitted as ``num / den``, ``[1]`` = the inverse fits
    ``den / num`` (``general._back_substitute`` takes the one at most 1 in size).

    x4 from rows 1-3 over rows 0-2 (all columns), x5 from columns 1-2 over 0-1 (all
    rows); each sum over the entries in row-major order.
    """
    out = np.empty((2, v.shape[0], 2))
    V = v.reshape(-1, 4, 3)
    for col, pairs in enumerate(
        [[(V[:, i + 1, j], V[:, i, j]) for i in range(3) for j in range(3)],
         [(V[:, i, j + 1], V[:, i, j]) for i in range(4) for j in range(2)]]
    ):  # fmt: skip
        cross = _sum(pairs)
        den = _sum((d, d) for _, d in pairs)
        num = _sum((a, a) for a, _ in pairs)
        out[0, :, col] = cross / np.maximum(den, 1e-300)
        out[1, :, col] = cross / np.maximum(num, 1e-300)
    return out


def _m12(c, s, P27, Q0, pinv, n) -> np.ndarray:
    """c2, s2, c1, s1 (M, 4): the least-squares ``m12`` of ``Q8 m12 = P(th3) m45 - Q0``.

    ``c``, ``s`` (M, 3): cos and sin of q3, q4, q5 (chain joints, offsets added);
    ``P27`` (27, 14) the robot's P; ``Q0`` (N, 14) Q's constant column, ``pinv``
    (N, 4, 14) the rows c2, s2, c1, s1 of the pseudo-inverse of Q's 8 other columns.
    """
    one = np.ones(c.shape[0])
    t = [(one, c[:, k], s[:, k]) for k in range(3)]
    m45 = [t[1][a] * t[2][b] for a in range(3) for b in range(3)]
    t3m45 = [t[0][a] * m for a in range(3) for m in m45]
    rhs = _sum((x[:, None], P27[k]) for k, x in enumerate(t3m45)) - Q0[n]  # (M, 14)
    P = pinv[n]
    return _sum((P[:, :, e], rhs[:, e, None]) for e in range(14))


def _th6_axis(c, s, ca, sa, h0, n) -> np.ndarray:
    """(2, M): the y and x components of Rz(th6)'s first column ``(A1 ... A5)^-1 H e1``.

    ``c``, ``s`` (M, 5): cos and sin of ``q_i + theta_i`` (chain joints 1-5), ``ca``,
    ``sa`` (5,) of the links' alpha, ``h0`` (N, 3) H's first column: R_i^T =
    Rx(alpha_i)^T Rz(th_i)^T applied in turn.
    """
    v0, v1, v2 = h0[n, 0], h0[n, 1], h0[n, 2]
    for i in range(5):
        v0, w1 = c[:, i] * v0 + s[:, i] * v1, c[:, i] * v1 - s[:, i] * v0
        v1, v2 = ca[i] * w1 + sa[i] * v2, ca[i] * v2 - sa[i] * w1
    return np.stack([v1, v0])


def frame_columns(program, c: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Joint axes, points on them and the TCP frame: (16, 3, m) from the joints' cos and
    sin ``c``, ``s`` (6, m), ``program`` the robot's compiled chain (every frame).

    Rows 0-5 the z axes of joints 1-6, rows 6-11 their frames' origins, rows 12-15 the
    TCP frame's columns (x, y, z axis, origin); coordinates by rows.
    """
    entries = program.columns(c, s, None)  # 7 frames x (R00 R01 R02 p0 R10 ...)
    G = np.empty((16, 3, c.shape[1]))
    for f in range(7):
        for r in range(3):
            if f < 6:
                G[f, r] = entries[12 * f + 4 * r + 2]
                G[6 + f, r] = entries[12 * f + 4 * r + 3]
            else:
                for k in range(4):
                    G[12 + k, r] = entries[12 * f + 4 * r + k]
    return G


def residual_parts(Tc: np.ndarray, Fc: np.ndarray) -> np.ndarray:
    """From the frames ``Fc`` to the poses ``Tc``, both (4, 3, m) (columns, coordinates,
    rows): (9, m) = the translation dp (3), w = sin(angle) axis of R_T R_F^T (3), its
    sine and cosine, and dt = |dp| (m)."""
    # dR = R_T R_F^T: dR_ij = sum_k T_ik F_jk, k the column
    dR = Tc[0, :, None] * Fc[0, None] + Tc[1, :, None] * Fc[1, None] + Tc[2, :, None] * Fc[2, None]
    out = np.empty((9, Fc.shape[-1]))
    w = out[3:6]
    w[0] = 0.5 * (dR[2, 1] - dR[1, 2])
    w[1] = 0.5 * (dR[0, 2] - dR[2, 0])
    w[2] = 0.5 * (dR[1, 0] - dR[0, 1])
    out[6] = np.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
    out[7] = 0.5 * (dR[0, 0] + dR[1, 1] + dR[2, 2] - 1.0)
    dp = out[:3]
    dp[...] = Tc[3] - Fc[3]
    out[8] = np.sqrt(dp[0] * dp[0] + dp[1] * dp[1] + dp[2] * dp[2])
    return out


def residual_vector(R: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """e (6, m): the translation and the rotation vector ``angle * axis`` from
    ``residual_parts`` ``R`` and ``angle = arctan2(sin, cos)`` (m,); angle / sin -> 1 for
    small angles (near pi the direction is rough, which only slows a far start)."""
    sin = R[6]
    factor = np.where(sin > 1e-12, angle / np.maximum(sin, 1e-300), 1.0)
    return np.concatenate([R[:3], R[3:6] * factor])


def _frames(program, c, s, Tc, rows):
    """``frame_columns`` and ``residual_parts`` to the poses ``Tc[..., rows]``: G (16, 3,
    m), R (9, m); ``Tc`` (4, 3, n) (columns, coordinates, poses), ``rows`` (m,)."""
    G = frame_columns(program, c, s)
    return G, residual_parts(Tc[..., rows], G[12:])


def jacobian_t(G: np.ndarray) -> np.ndarray:
    """``J^T`` (6, 6, m) from ``frame_columns``: row i is (z_i x (p - o_i), z_i)."""
    z = G[:6]  # (6, 3, m)
    r = G[15] - G[6:12]
    A = np.empty((6, 6, G.shape[-1]))
    A[:, 0] = z[:, 1] * r[:, 2] - z[:, 2] * r[:, 1]
    A[:, 1] = z[:, 2] * r[:, 0] - z[:, 0] * r[:, 2]
    A[:, 2] = z[:, 0] * r[:, 1] - z[:, 1] * r[:, 0]
    A[:, 3:] = z
    return A


def normal_equations(G, R, angle):
    """Damped Gauss-Newton's ``(J^T J + lam I, J^T e)``: (m, 6, 6), (m, 6), from
    ``frame_columns`` ``G``, ``residual_parts`` ``R`` and the angle (m,). The damping
    ``lam = min(0.1, |e|)^2 + 1e-15`` shrinks with the error: Newton steps near a
    solution (quadratic convergence), short damped ones far away."""
    e = residual_vector(R, angle)
    A = jacobian_t(G)
    m = G.shape[-1]
    JtJ = np.empty((m, 6, 6))
    for i in range(6):
        for j in range(6):
            JtJ[:, i, j] = _sum((A[i, k], A[j, k]) for k in range(6))
    lam = np.minimum(1e-1, np.sqrt(_sum((e[k], e[k]) for k in range(6))))
    lam = lam * lam + 1e-15
    for i in range(6):
        JtJ[:, i, i] += lam
    g = np.stack([_sum((A[i, k], e[k]) for k in range(6)) for i in range(6)], -1)
    return JtJ, g


def _newton_step(G, R, angle, rows) -> np.ndarray:
    """The damped Newton steps (k, 6) of ``normal_equations`` for the rows ``rows`` (k,)
    of ``G``, ``R``, ``angle``; a row whose elimination meets a zero pivot is not finite
    (the caller takes a least-squares step)."""
    with np.errstate(all="ignore"):
        return products.solve(*normal_equations(G[..., rows], R[:, rows], angle[rows]))


NUMPY = SimpleNamespace(
    eigvals=np.linalg.eigvals,  # LAPACK's dgeev
    null_vectors=_null_vectors,
    ratios=_ratios,
    m12=_m12,
    th6_axis=_th6_axis,
    frames=_frames,
    newton_step=_newton_step,
    companion=None,  # general._companion's own numpy code
    pencil=None,  # general._pencil's
)


# ---------------------------------------------------------------- C (_kernel.c)


def _c_eigvals(K: np.ndarray) -> np.ndarray:
    """Eigenvalues (N, n) complex of the matrices ``K`` (N, n, n), by ``_kernel.c``'s own
    routine (balancing, Hessenberg, Francis double-shift QR): ~2x faster than LAPACK's
    ``dgeev`` on 16 x 16, the same roots to rounding, not LAPACK's bits. A matrix that
    does not converge gets LAPACK's."""
    N, n = K.shape[:2]
    wr, wi, ok = np.empty((N, n)), np.empty((N, n)), np.empty(N, np.uint8)
    kernel._kernel.g6r_eigvals(np.ascontiguousarray(K, dtype=float), wr, wi, ok)
    vals = wr + 1j * wi
    bad = np.flatnonzero(ok == 0)
    if bad.size:
        vals[bad] = np.linalg.eigvals(K[bad])
    return vals



def _c_pencil(Q, PW, const):
    """``general._pencil`` from Q (N, 14, 9) on, by ``_kernel.c``: (C (3, N, 12, 12),
    E (3, N, 6, 12), rank ratio (N,), pinv (N, 4, 14))."""
    N = Q.shape[0]
    C, E = np.empty((3, N, 12, 12)), np.empty((3, N, 6, 12))
    rank, pinv = np.empty(N), np.empty((N, 4, 14))
    kernel._kernel.g6r_pencil(*_doubles(Q, PW, const), C, E, rank, pinv)
    return C, E, rank, pinv


def _c_companion(C, deflate, cond_pick):
    """``general._companion`` with the deflation, by ``_kernel.c``: (K (N, 16, 16),
    flipped (N,) bool, condition estimate (N,))."""
    N = C.shape[1]
    K, flipped, cond = np.empty((N, 16, 16)), np.empty(N, np.uint8), np.empty(N)
    pick = np.array([cond_pick], float)
    kernel._kernel.g6r_companion(*_doubles(C, deflate, pick), K, flipped, cond)
    return K, flipped.astype(bool), cond


def _c_null_vectors(E, n, z, flipped):
    out = np.empty((len(z), 12))
    kernel._kernel.g6r_null(
        np.ascontiguousarray(E), _rows(n), np.ascontiguousarray(z, float),
        np.ascontiguousarray(flipped, np.uint8), START_VECTOR, out,
    )  # fmt: skip
    return out


def _c_ratios(v):
    out = np.empty((2, v.shape[0], 2))
    kernel._kernel.g6r_ratios(np.ascontiguousarray(v), out)
    return out


def _c_m12(c, s, P27, Q0, pinv, n):
    out = np.empty((len(n), 4))
    kernel._kernel.g6r_m12(*_doubles(c, s, P27, Q0, pinv), _rows(n), out)
    return out


def _c_th6_axis(c, s, ca, sa, h0, n):
    out = np.empty((2, len(n)))
    kernel._kernel.g6r_th6(*_doubles(c, s, ca, sa, h0), _rows(n), out)
    return out


def _c_frames(program, c, s, Tc, rows):
    m = c.shape[1]
    G, R = np.empty((16, 3, m)), np.empty((9, m))
    kernel._kernel.g6r_frames(*chain_code(program), *_doubles(c, s, Tc), _rows(rows), G, R)
    return G, R


def _c_newton_step(G, R, angle, rows):
    out = np.empty((len(rows), 6))
    kernel._kernel.g6r_step(*_doubles(G, R, angle), _rows(rows), out)
    return out


def _doubles(*arrays):
    return [np.ascontiguousarray(a, dtype=float) for a in arrays]


def _rows(n):
    return np.ascontiguousarray(n, dtype=np.int64)


KERNEL = SimpleNamespace(
    eigvals=_c_eigvals,
    null_vectors=_c_null_vectors,
    ratios=_c_ratios,
    m12=_c_m12,
    th6_axis=_c_th6_axis,
    frames=_c_frames,
    newton_step=_c_newton_step,
    companion=_c_companion,
    pencil=_c_pencil,
)


@lru_cache(maxsize=64)
def chain_code(program) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``program`` (a revolute 6-joint ``ChainProgram``, every frame) as ``g6r_frames``
    reads it: (operations int32 (K, 4): destination, left, operator (0 +, 1 -, 2 *),
    right register; constants float64; outputs int32 (84, 2): register and sign of each
    frame entry). Registers: c0..c5, s0..s5, then t0..t(K-1), then the constants."""
    names = {f"{x}{k}": 6 * i + k for i, x in enumerate("cs") for k in range(6)}
    for i, (target, *_rest) in enumerate(program.ops):
        names[target] = 12 + i
    consts: dict[bytes, int] = {}  # by bits: 0.0 and -0.0 are two constants

    def reg(text_or_value) -> int:
        if isinstance(text_or_value, str) and text_or_value in names:
            return names[text_or_value]
        bits = np.float64(float(text_or_value)).tobytes()
        if bits not in consts:
            consts[bits] = 12 + len(program.ops) + len(consts)
        return consts[bits]

    code = [(reg(t), reg(a), "+-*".index(op), reg(b)) for t, a, op, b in program.ops]
    outs = [(reg(v), 1) if isinstance(v, float) else (reg(v[1]), v[0]) for v in program.outputs]
    if len(outs) != 84:
        raise ValueError("g6r_frames needs a 6-joint chain program with every frame")
    return (
        np.asarray(code, np.int32).reshape(-1, 4),
        np.frombuffer(b"".join(consts), float),
        np.asarray(outs, np.int32),
    )


#: Whether the built kernel has these stages (an extension built from an older
#: ``_kernel.c`` does not; the numpy stages then run).
BUILT = kernel.BUILT and hasattr(kernel._kernel, "g6r_pencil")


def stages() -> SimpleNamespace:
    """``KERNEL`` where the compiled kernel is built (with these stages) and enabled,
    else ``NUMPY``."""
    return KERNEL if kernel.ENABLED and BUILT else NUMPY
