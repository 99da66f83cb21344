"""The small-batch path of ``reference.solve``: a few poses, one at a time, on floats.

For one pose the batch fast paths pay ~1,000 numpy calls (~2 ms) for ~1,700
operations; here the same closed forms run as a function compiled from them
(``trace.compile_formulas``, ~15 µs), and the steps after them (acceptance, singular
flags, the poses handed to the general path, slot order, names) are written on the
few values of one pose. The result is the batch path's, bit for bit
(``tests/test_small_batch.py``, ``benchmarks/bench_single.py --check``): the same
operations on the same doubles, and every pose the fast path hands back (a singular
family, a tie or repeat in the names, an FK error above ``POLISH_TRIGGER``, an
arithmetic exception) is solved by the batch path itself.

``reference.solve`` takes this path for at most ``SMALL_BATCH`` poses on robots
with a fast path (``fast`` or ``parallel_fast``), without ``all_turns``.
"""

from __future__ import annotations

import math
from functools import lru_cache
from itertools import chain

import numpy as np

from . import fast, kernel, parallel_fast, trace
from .geometry import IkClass, robot_geometry
from .reference import (
    ACCEPT_ROTATION,
    ACCEPT_TRANSLATION,
    CONFIG_NAMES,
    PARALLEL_NAMES,
    PROJECT_TOL,
    SHOULDER_FAMILY_TOL,
    SINGULAR_FLAG_TOL,
    Solutions,
    _chunked,
    _compact,
    _has_fast_path,
    _model,
    _parallel_fast_model,
    _solve_fast_path,
    _solve_general,
    _solve_parallel,
    _solve_parallel_fast_path,
)
from .solutions import Unreachable
from .wrist import WRIST_FAMILY_TOL

__all__ = ["SMALL_BATCH", "pose_program", "solve_small"]

#: Poses up to which ``solve`` takes this path: ~15-25 µs a pose here against the
#: batch path's ~2 ms fixed cost plus ~3 µs a pose (``benchmarks/bench_single.py``).
SMALL_BATCH = 64

_NAN8 = [math.nan] * 8
_EMPTY_Q = [math.nan] * 6


@lru_cache(maxsize=32)
def _traced(robot, parallel: bool) -> trace.Compiled:
    """The fast path's formulas traced and compiled for ``robot``."""
    if parallel:
        pfm = _parallel_fast_model(robot)
        assert pfm is not None  # solve() checked
        c = trace.compile_formulas(
            lambda *e: fast.traced_results(parallel_fast.formulas, pfm, *e), fast.POSE_ENTRIES
        )
    else:
        fm = _model(robot).fast
        assert fm is not None
        c = trace.compile_formulas(
            lambda *e: fast.traced_results(fast.formulas, fm, *e), fast.POSE_ENTRIES
        )
    return c


@lru_cache(maxsize=32)
def _compiled(robot, parallel: bool):
    """The fast path's formulas compiled for ``robot``, and where each result is in the
    flat tuple the compiled function returns (``_span``)."""
    c = _traced(robot, parallel)
    assert isinstance(c.layout, dict)
    return c.function, {name: _span(idx) for name, idx in c.layout.items()}


@lru_cache(maxsize=32)
def pose_program(robot):
    """The compiled kernel's program for one pose of ``robot`` (``kernel.Program.solve``:
    ``solve_small`` of one (4, 4) float64 pose, or None for the Python path), or None
    when the robot has no fast path or the kernel is not built."""
    if not kernel.BUILT:
        return None
    geo = robot_geometry(robot)
    if not _has_fast_path(robot, geo):
        return None
    parallel = geo.kind is IkClass.PARALLEL
    _, spans = _compiled(robot, parallel)
    finish = {
        "parallel": parallel,
        "names": _PARALLEL_NAMES if parallel else _NAMES,
        "method": geo.kind.value,
        "accept_t": ACCEPT_TRANSLATION,
        "accept_r": ACCEPT_ROTATION,
        "project_tol": PROJECT_TOL,
        # the same product as _finish_spherical's
        "shoulder_tol": 0.0 if parallel else SHOULDER_FAMILY_TOL * _model(robot).arm.scale,
        "wrist_tol": WRIST_FAMILY_TOL,
        "flag_tol": SINGULAR_FLAG_TOL,
    }
    return kernel.program(_traced(robot, parallel), spans, finish)


def _span(idx):
    """A result's place in the flat tuple: its index, or the slice of its leaves (which
    are consecutive)."""
    if isinstance(idx, int):
        return idx
    leaves = []
    stack = [idx]
    while stack:
        x = stack.pop()
        if isinstance(x, list):
            stack += reversed(x)
        else:
            leaves.append(x)
    return slice(leaves[0], leaves[-1] + 1)


def _clean_pose(rows: list) -> bool:
    """Whether a pose (4 rows of 4 floats) needs nothing of ``reference._as_poses``: finite,
    last row exactly 0 0 0 1, rotation orthonormal to ``PROJECT_TOL``, determinant > 0.
    The same expressions as ``kinematics.rigid_defects``; any other pose goes to it."""
    r0, r1, r2, last = rows
    if not math.isfinite(sum(r0) + sum(r1) + sum(r2)) or last != [0.0, 0.0, 0.0, 1.0]:
        return False
    r = (r0, r1, r2)
    for i in range(3):
        a = r[i]
        for j in range(i, 3):
            b = r[j]
            dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
            if not abs(dot - (i == j)) <= PROJECT_TOL:
                return False
    (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = r0[:3], r1[:3], r2[:3]
    return a0 * (b1 * c2 - b2 * c1) - a1 * (b0 * c2 - b2 * c0) + a2 * (b0 * c1 - b1 * c0) > 0


def solve_small(robot, geo_parallel: bool, T) -> Solutions | None:
    """``reference.solve`` for a few poses ``T`` (4, 4) or (N, 4, 4) of a robot with a
    fast path (``geo_parallel``: the UR one), or None when a pose needs the batch
    path's checks (not finite, not rigid to ``PROJECT_TOL``: it raises or projects)."""
    try:
        T = np.asarray(T, dtype=float)
    except (TypeError, ValueError):  # the batch path words the error
        return None
    if T.ndim == 2:
        T = T[None]
    if T.ndim != 3 or T.shape[1:] != (4, 4):
        return None
    poses = T.tolist()
    if not all(_clean_pose(p) for p in poses):
        return None
    f, spans = _compiled(robot, geo_parallel)
    # the compiled kernel's program when it is built: the same outputs, ~10x sooner
    program = pose_program(robot) if kernel.ENABLED else None
    scale = 0.0 if geo_parallel else _model(robot).arm.scale
    finish = _finish_parallel if geo_parallel else _finish_spherical
    rows, handed, batch = [], [], []
    for i, p in enumerate(poses):  # a few poses, one at a time
        try:
            # the kernel's None: a division by zero or the sqrt of a negative number
            out = f(*p[0], *p[1], *p[2]) if program is None else program.run(T[i])
            row = None if out is None else finish(out, spans, scale)
        except (ArithmeticError, ValueError):  # where numpy would have warned
            out = row = None
        if out is None:  # the whole batch path
            batch.append(i)
            row = _PLACEHOLDER
        elif row is None:  # the fast path hands the pose to the slower solver
            handed.append(i)
            row = _PLACEHOLDER
        rows.append(row)
    if len(handed) == len(poses):  # e.g. the one pose of the call: the slower solver's rows
        return _compact(_slower(robot, geo_parallel, T))
    sol = _assemble(rows)
    # Those poses' rows as the batch path makes them (a pose's rows do not depend on
    # the others): the slower solver for the handed ones, the whole batch path otherwise.
    for idx, solver in ((handed, _slower), (batch, _batch_path)):
        if idx:
            sub = solver(robot, geo_parallel, T[idx])
            for name in Solutions.__dataclass_fields__.keys() - {"method"}:
                getattr(sol, name)[idx] = getattr(sub, name)
    return _compact(sol) if handed or batch else sol


def _slower(robot, parallel: bool, T: np.ndarray) -> Solutions:
    """What the batch fast path puts in the rows it hands over (``reference._fast_solutions``
    with ``slow``): the candidate path (UR) or the general path, not compacted."""
    if parallel:
        return _chunked(lambda rows: _solve_parallel(robot, robot_geometry(robot), rows), T)
    return _solve_general(robot, _model(robot), T)


def _batch_path(robot, parallel: bool, T: np.ndarray) -> Solutions:
    """The batch fast path (and its fallbacks) on poses ``T`` (M, 4, 4), not compacted."""
    if parallel:
        pfm = _parallel_fast_model(robot)
        assert pfm is not None
        return _solve_parallel_fast_path(robot, robot_geometry(robot), pfm, T)
    model = _model(robot)
    assert model.fast is not None
    return _solve_fast_path(robot, model, model.fast, T)


def _accepted(out: tuple, s: dict) -> list[bool]:
    """``valid`` of one pose: computed and within ``ACCEPT_*`` of the pose."""
    return [
        bool(o) and t <= ACCEPT_TRANSLATION and r <= ACCEPT_ROTATION
        for o, t, r in zip(out[s["ok"]], out[s["t_err"]], out[s["r_err"]])
    ]


def _row(out: tuple, s: dict, valid: list, names, flags: tuple) -> tuple:
    """One pose's row of ``_assemble``: valid slots first (in order), empty ones after."""
    q, t_err, r_err, within = out[s["q"]], out[s["t_err"]], out[s["r_err"]], out[s["within"]]
    if all(valid):  # the common case: nothing moves
        return (q, valid, [bool(w) for w in within], names, t_err, r_err, True) + flags
    keep = [k for k in range(8) if valid[k]]
    pad = 8 - len(keep)
    return (
        [x for k in keep for x in q[6 * k : 6 * k + 6]] + _EMPTY_Q * pad,
        [True] * len(keep) + [False] * pad,
        [bool(within[k]) for k in keep] + [False] * pad,
        [names[k] for k in keep] + [""] * pad,
        [t_err[k] for k in keep] + [math.nan] * pad,
        [r_err[k] for k in keep] + [math.nan] * pad,
        bool(keep),
    ) + flags


def _finish_spherical(out: tuple, s: dict, scale: float):
    """``reference._solve_fast_path`` on one pose's results: its row, or None when the
    pose goes to the general path."""
    valid = _accepted(out, s)
    code, within, sin_t, axis1 = out[s["code"]], out[s["within"]], out[s["sin_t"]], out[s["axis1"]]
    codes = [c for c, v in zip(code, valid) if v]
    if out[s["fallback"]] or len(set(codes)) < len(codes) or axis1 <= SHOULDER_FAMILY_TOL * scale:
        return None
    if min(sin_t) < WRIST_FAMILY_TOL and any(
        valid[k] and not within[k] and sin_t[k // 2] < WRIST_FAMILY_TOL for k in range(8)
    ):
        return None
    reachable = bool(codes)
    wrist = min(sin_t) <= SINGULAR_FLAG_TOL and any(
        valid[k] and sin_t[k // 2] <= SINGULAR_FLAG_TOL for k in range(8)
    )
    flags = (
        wrist,
        axis1 <= SINGULAR_FLAG_TOL and reachable,
        bool(out[s["boundary"]]) and reachable,
    )
    return _row(out, s, valid, [_NAMES[c] for c in code], flags)


def _finish_parallel(out: tuple, s: dict, scale: float):
    """``reference._solve_parallel_fast_path`` on one pose's results (None: the pose goes
    to the candidate path)."""
    valid = _accepted(out, s)
    codes = [c for c, v in zip(out[s["code"]], valid) if v]
    if out[s["fallback"]] or not codes or len(set(codes)) < len(codes):
        return None
    return _row(out, s, valid, [_PARALLEL_NAMES[c] for c in out[s["code"]]], (False,) * 3)


_NAMES = CONFIG_NAMES.tolist()
_PARALLEL_NAMES = PARALLEL_NAMES.tolist()


#: A row for a pose the batch path solves (overwritten).
_PLACEHOLDER = (_EMPTY_Q * 8, [False] * 8, [False] * 8, [""] * 8, _NAN8, _NAN8, False) + (
    False,
) * 3


def _assemble(rows: list) -> Solutions:
    """``Solutions`` of N poses from their rows (q 48, valid 8, within 8, config 8,
    t_err 8, r_err 8, reachable, wrist, shoulder, boundary): one float and one bool
    array, each field a view of its part (fewer, flat conversions: ~3 µs a call)."""
    N = len(rows)
    floats = np.fromiter(chain.from_iterable(r[0] + r[4] + r[5] for r in rows), float, 64 * N)
    floats = floats.reshape(N, 64)
    flags = bytearray(chain.from_iterable(r[1] + r[2] + list(r[6:]) for r in rows))
    bools = np.frombuffer(flags, bool).reshape(N, 20)  # writable: a bytearray's memory
    return Solutions(
        q=floats[:, :48].reshape(N, 8, 6),
        valid=bools[:, :8],
        within_limits=bools[:, 8:16],
        config=np.array(list(chain.from_iterable(r[3] for r in rows)), dtype=object).reshape(N, 8),
        translation_error=floats[:, 48:56],
        rotation_error=floats[:, 56:],
        reachable=bools[:, 16],
        reason=np.array([_REASONS[r[6]] for r in rows], dtype=object),
        wrist_singular=bools[:, 17],
        shoulder_singular=bools[:, 18],
        boundary=bools[:, 19],
    )


_REASONS = {True: Unreachable.REACHABLE, False: Unreachable.OUT_OF_REACH}
