"""The FK check of candidate solutions: ``fk_errors``, the pose error of many (pose,
joints) pairs, computed lean.

The chain ``B J1 L1 ... Jn Ln`` is multiplied entry by entry, skipping zero entries of
the constant transforms (90-degree twists snapped, ``fast.snap``), instead of batched
4x4 matmuls (``_chain_terms``). Many rows run it on 1-D arrays of a cache-sized chunk;
a few rows (``SMALL_ROWS``, e.g. the 8 candidates of one pose) run the same Python
source compiled once per robot by ``trace.compile_formulas`` on each row's floats: the
same operations on the same doubles (``+ - *`` and ``sqrt`` are correctly rounded in
numpy and in Python; cos, sin and arctan2 are numpy's own calls on arrays laid out as
in the chunked path), so both give the same bits (``tests/test_fk_check.py``).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from . import trace
from .fast import CHUNK, snap

__all__ = ["SMALL_ROWS", "fk_errors", "sum_terms"]

#: Rows up to which ``fk_errors`` runs the compiled function row by row (~3 µs a row)
#: rather than ~350 numpy calls on short arrays (~250 µs whatever their length).
SMALL_ROWS = 32


def fk_errors(robot, T: np.ndarray, q: np.ndarray):
    """``pose_error(T, fk(robot, q))`` for T (M, 4, 4), q (M, n).

    Returns ``(translation (M,), rotation (M,))`` in m and rad.
    """
    k = _constants(robot)
    if len(q) <= SMALL_ROWS:
        out = _few_rows(robot, k, T, q)
        if out is not None:
            return out
    dt = np.empty(len(q))
    dr = np.empty(len(q))
    for start in range(0, len(q), CHUNK):  # cache-sized chunks, not a loop over poses
        rows = slice(start, start + CHUNK)
        Tc = T[rows]
        dt[rows], y, x = _chain_terms(
            k, _trig(k, q[rows].T), [[Tc[:, i, j] for j in range(4)] for i in range(3)]
        )
        dr[rows] = np.arctan2(y, x)
    return dt, dr


def _trig(k, qc) -> list:
    """Per joint of ``qc`` (n, M): ``(cos, sin)`` (revolute) or the value (prismatic)."""
    return [qc[j] if pris else (np.cos(qc[j]), np.sin(qc[j])) for j, pris in enumerate(k[3])]


def _few_rows(robot, k, T: np.ndarray, q: np.ndarray):
    """``fk_errors`` of a few rows through the compiled chain, or None on an arithmetic
    exception (the chunked path then computes it as numpy does)."""
    f = _compiled(robot)
    cols = []
    for g in _trig(k, q.T):  # numpy's cos and sin, called as in the chunked path
        cols += [g.tolist()] if isinstance(g, np.ndarray) else [g[0].tolist(), g[1].tolist()]
    poses = T[:, :3].reshape(len(T), 12).tolist()
    dt, ys, xs = [], [], []
    try:
        for m, pose in enumerate(poses):  # a few rows
            t, y, x = f(*[c[m] for c in cols], *pose)
            dt.append(t)
            ys.append(y)
            xs.append(x)
    except (ArithmeticError, ValueError):  # where numpy would give NaN or inf
        return None
    return np.array(dt, float), np.arctan2(np.array(ys, float), np.array(xs, float))


@lru_cache(maxsize=32)
def _compiled(robot):
    """``_chain_terms`` of ``robot`` as a function of one row's floats: the trig inputs
    of ``_trig`` in order (c0, s0, c1, ... or the value of a prismatic joint), then the
    pose's rows 0-2 (12 floats); returns ``(translation error, y, x)``."""
    k = _constants(robot)
    names = []
    for j, prismatic in enumerate(k[3]):
        names += [f"q{j}"] if prismatic else [f"c{j}", f"s{j}"]
    n_trig = len(names)
    names += [f"T{i}{j}" for i in range(3) for j in range(4)]

    def formulas(*e):
        trig, pos = [], 0
        for prismatic in k[3]:
            trig.append(e[pos] if prismatic else (e[pos], e[pos + 1]))
            pos += 1 if prismatic else 2
        pose = [list(e[n_trig + 4 * i : n_trig + 4 * i + 4]) for i in range(3)]
        return list(_chain_terms(k, trig, pose))

    return trace.compile_formulas(formulas, names).function


def _chain_terms(k, trig: list, pose: list):
    """The arithmetic of ``fk_errors`` on arrays of a chunk of rows or on one row's
    floats (or traced values): ``k`` the robot's ``_constants``, ``trig`` per joint
    ``(cos, sin)`` or the prismatic value, ``pose[i][j]`` entry (i, j) of the poses
    (i < 3). Returns ``(translation error, y, x)`` with the rotation error
    ``arctan2(y, x)``."""
    cols, p, consts, prismatic = k  # cols[j][i] = R_ij
    for j, (Lr_cols, Lt) in enumerate(consts):
        if prismatic[j]:
            p = [p[i] + cols[2][i] * trig[j] for i in range(3)]
        else:
            c, s = trig[j]
            cols = [
                [c * x + s * y for x, y in zip(cols[0], cols[1])],
                [c * y - s * x for x, y in zip(cols[0], cols[1])],
                cols[2],
            ]
        rows_of = [[cols[jj][i] for jj in range(3)] for i in range(3)]  # R row i
        p = [p[i] + sum_terms(rows_of[i], Lt) for i in range(3)]
        cols = [[sum_terms(rows_of[i], Lr_cols[jj]) for i in range(3)] for jj in range(3)]
    d = [pose[i][3] - p[i] for i in range(3)]
    dt = np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    # D = R_T R^T: D_ij = row i of R_T . row j of R.
    D = [[sum(pose[i][m] * cols[m][j] for m in range(3)) for j in range(3)] for i in range(3)]
    vx, vy, vz = D[2][1] - D[1][2], D[0][2] - D[2][0], D[1][0] - D[0][1]
    return dt, 0.5 * np.sqrt(vx * vx + vy * vy + vz * vz), 0.5 * (D[0][0] + D[1][1] + D[2][2] - 1.0)


@lru_cache(maxsize=32)
def _constants(robot):
    """``fk_errors``' constants of ``robot`` as Python floats (the same doubles, read once
    per robot): the columns of the snapped ``rot(B)`` (``cols[j][i] = R_ij``), ``t(B)``,
    per joint (the columns of the snapped ``rot(L_k)``, ``t(L_k)``), and which joints are
    prismatic (tuple of bool)."""
    B, L, prismatic = robot.chain
    consts = tuple((snap(Li[:3, :3]).T.tolist(), Li[:3, 3].tolist()) for Li in L)
    return snap(B[:3, :3]).T.tolist(), B[:3, 3].tolist(), consts, tuple(map(bool, prismatic))


def sum_terms(values, coeffs):
    """``sum(v * c)`` over pairs, skipping c = 0 and multiplications by +-1."""
    acc = 0.0
    for v, c in zip(values, coeffs):
        if c == 0.0:
            continue
        acc = acc + (v if c == 1.0 else -v if c == -1.0 else c * v)
    return acc
