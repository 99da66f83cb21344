"""The optional compiled FK: a ``ChainProgram`` run in C (``_fk.c``), the same bits.

``kinematics._frames_columns`` runs a robot's compiled chain (``chain_program``) as numpy
operations on columns of a chunk of joint vectors; that is the reference. Here the same
operations, in the same order, run in one C loop over tiles of joint vectors (no numpy
call per operation, no temporary arrays) and write each frame straight into its row of
the (N, F, 4, 4) result: FK of 100,000 PUMA 560 vectors in about two thirds of the time.

Bit for bit the numpy program: ``+ - *`` are correctly rounded in C as in numpy and the
extension is built with ``-ffp-contract=off`` (no FMA). The cosines and sines are
numpy's bits either way: libm's ``cos`` and ``sin`` computed in C where they equal
numpy's float64 ``np.cos`` and ``np.sin`` (numpy calls libm there; ``libm_trig()``,
checked once on ``_probes()`` at the first FK, not at import: ~1 ms), else numpy's,
computed per chunk and handed to C. ``tests/test_fk_kernel.py`` compares every byte with
the numpy program on random, special and non-finite joint values, for every bundled
robot, in both modes.

Used when the extension is built and ``IKCHECK_KERNEL`` is not ``0`` (``ENABLED``, the
switch of ``solver/kernel.py`` too); without it the numpy program runs.
"""

from __future__ import annotations

import os

import numpy as np

try:
    from . import _fk  # type: ignore[attr-defined]
except ImportError:  # not built: the numpy program
    _fk = None

__all__ = ["BUILT", "ENABLED", "fill", "libm_trig"]

#: Whether the extension is importable.
BUILT = _fk is not None
#: Whether ``kinematics`` uses it (``IKCHECK_KERNEL=0`` switches it off; tests set this).
ENABLED = BUILT and os.environ.get("IKCHECK_KERNEL", "1") != "0"

#: Joint vectors per call when numpy computes the cosines and sines (its arrays in cache).
CHUNK = 4096


def _probes() -> np.ndarray:
    """Angles on which libm's cos and sin must equal numpy's: well spread ones over the
    ranges of libm's branches, multiples of pi / 8, tiny, huge and non-finite values."""
    spread = np.modf(np.arange(1, 2049) * 0.6180339887498949)[0]  # in [0, 1), no
    # numpy.random: its import alone would cost ~10 ms at the first FK
    parts = [
        spread * 14.0 - 7.0,
        spread[:256] * 2e3 - 1e3,
        np.arange(-64, 65) * (np.pi / 8),
        np.array([0.0, -0.0, 5e-324, 1e-300, 1e-8, 0.5, 0.855469, 2.426265, 105414350.0]),
        np.array([1e22, -1e300, np.inf, -np.inf, np.nan]),
    ]
    x = np.concatenate(parts)
    return np.concatenate([x, -x])


def _libm_is_numpy() -> bool:
    x = _probes()
    c, s = np.empty_like(x), np.empty_like(x)
    _fk.trig(x, c, s)
    with np.errstate(invalid="ignore"):
        nc, ns = np.cos(x), np.sin(x)
    return c.tobytes() == nc.tobytes() and s.tobytes() == ns.tobytes()


#: Whether the C loop computes the cosines and sines itself (libm's are numpy's bits):
#: None until ``libm_trig`` first checks (tests set it to run both ways).
LIBM_TRIG: bool | None = None


def libm_trig() -> bool:
    """``LIBM_TRIG``, checked on the first call."""
    global LIBM_TRIG
    if LIBM_TRIG is None:
        LIBM_TRIG = BUILT and _libm_is_numpy()
    return LIBM_TRIG


#: ``code``'s results by the program's id (the program held, so its id is not reused):
#: hashing a ``ChainProgram`` by value costs ~2.6 µs, half of a one-vector FK.
_CODES: dict[int, tuple] = {}


def code(program) -> tuple:
    """``program`` (a ``ChainProgram``) as ``_fk.frames`` reads it: (operations int32
    (K, 4): destination, left, operator, right: 0 +, 1 -, 2 * of two registers, 3 +,
    4 -, 5 * of a register and a constant's index; constants float64; outputs int32
    (12 F, 2): register (or register count + a constant's index) and sign of each frame
    entry; revolute uint8 (count,): whose cosine and sine the program reads; the
    register count). Registers: c0.., s0.., q0.. (``count`` each), then the operations'
    results, each register reused once its value is dead (so that a tile's registers
    stay in the first-level cache)."""
    hit = _CODES.get(id(program))
    if hit is not None and hit[0] is program:
        return hit[1]
    if len(_CODES) >= 256:  # bounded: programs of many robots
        _CODES.clear()
    _CODES[id(program)] = (program, _encoded(program))
    return _CODES[id(program)][1]


def _encoded(program) -> tuple:
    """``code`` without the cache."""
    n = program.count
    where = {f"{x}{k}": i * n + k for i, x in enumerate("csq") for k in range(n)}
    consts: dict[bytes, int] = {}  # by bits: 0.0 and -0.0 are two constants

    def const(text_or_value) -> int:
        bits = np.float64(float(text_or_value)).tobytes()
        return consts.setdefault(bits, len(consts))

    kept = {v[1] for v in program.outputs if not isinstance(v, float)}
    last: dict[str, int] = {}
    for i, (_, a, _, b) in enumerate(program.ops):
        last[a] = last[b] = i
    free: list[int] = []
    size = 3 * n
    ops = []
    for i, (target, a, op, b) in enumerate(program.ops):
        left = where[a]
        right = where[b] if b in where else const(b)
        kind = "+-*".index(op) + (0 if b in where else 3)
        for name in {a, b} & where.keys():  # dead after this operation: reusable
            if name[0] == "t" and last[name] == i and name not in kept:
                free.append(where[name])
        if free:
            where[target] = free.pop()
        else:
            where[target], size = size, size + 1
        ops.append((where[target], left, kind, right))
    outs = [
        (size + const(v), 1) if isinstance(v, float) else (where[v[1]], v[0])
        for v in program.outputs
    ]
    read = {a for _, a, _, b in program.ops} | {b for _, _, _, b in program.ops}
    read |= kept
    revolute = [f"c{k}" in read or f"s{k}" in read for k in range(n)]
    return (
        np.asarray(ops, np.int32).reshape(-1, 4),
        np.frombuffer(b"".join(consts), float),
        np.asarray(outs, np.int32),
        np.asarray(revolute, np.uint8),
        size,
    )


def fill(program, q: np.ndarray, out: np.ndarray) -> bool:
    """``kinematics._frames``' fill in C: the frames of ``program`` at ``q`` (N, k >=
    count) into ``out`` (N, F, 4, 4), every entry but the non-finite fix-up. Returns
    whether every joint value the program reads was finite."""
    ops, consts, outs, revolute, size = code(program)
    q = np.ascontiguousarray(q, dtype=float)
    if libm_trig():
        return _fk.frames(ops, consts, outs, revolute, q, out, None, None, size)
    finite = True
    with np.errstate(invalid="ignore"):  # as the numpy program: no warning
        for lo in range(0, len(q), CHUNK):
            part = q[lo : lo + CHUNK]
            qt = np.ascontiguousarray(part[:, : program.count].T)
            c, s, rows = np.cos(qt), np.sin(qt), out[lo : lo + CHUNK]
            finite &= _fk.frames(ops, consts, outs, revolute, part, rows, c, s, size)
    return finite
