"""The optional compiled kernel of the small-batch path: a traced fast path run in C.

``trace.compile_formulas`` records a fast path's closed forms once per robot as a
straight-line program; ``solver.small`` runs it as Python (~20-60 µs a pose). Here the
same recorded operations become data for ``_kernel.Program`` (``_kernel.c``, an
optional C extension): one operation per node (opcode, destination and operand
registers) over a register file of doubles holding the inputs, the constants and every
intermediate value, executed by one C loop (~2-3 µs a pose). The kernel is the same
for every robot; a robot only changes the program.

Bit for bit the Python trace, hence the batch path, by construction: the same IEEE
operations on the same doubles in an order that respects every dependency (each value is
computed once; ``+ - * /`` and ``sqrt`` are correctly rounded in C as in numpy and Python,
and the extension is built with ``-ffp-contract=off``, no FMA), numpy's rules for
maximum / minimum / where (the same conditionals as the Python trace), and the
``arctan2`` of each depth by a call of numpy's own ``np.arctan2`` between two parts of
the program, as the Python trace does. A division by zero or the square root of a
negative number anywhere in the program (where the Python trace raises) makes the
kernel decline the pose, and so does every pose the fast path hands over: the Python
path (``small.solve_small``) then solves it as before.

The kernel also does the rest of ``small.solve_small`` for one clean pose (acceptance,
singular flags, valid slots first, names) and builds the ``Solutions``
(``Program.solve``). ``tests/test_kernel.py`` compares it with the batch path, every
byte, on 100,000 poses per robot.

Used when the extension is built and ``IKCHECK_KERNEL`` is not ``0`` (``ENABLED``);
without it (no compiler at install time, or switched off) the pure-Python path runs,
with the same results.
"""

from __future__ import annotations

import math
import os
from array import array

import numpy as np

from . import trace
from .solutions import Solutions, Unreachable

try:
    from . import _kernel  # type: ignore[attr-defined]
except ImportError:  # not built: the pure-Python path
    _kernel = None

__all__ = ["BUILT", "ENABLED", "program"]

#: Whether the extension is importable.
BUILT = _kernel is not None
#: Whether ``solve`` uses it (``IKCHECK_KERNEL=0`` in the environment switches it off;
#: tests set this to run both paths).
ENABLED = BUILT and os.environ.get("IKCHECK_KERNEL", "1") != "0"

# Opcodes of _kernel.c, in its order.
(ADD, SUB, MUL, DIV, LT, LE, GT, GE, EQ, NE, AND, OR, BAND, BOR, MAX, MIN, NEG, ABS, SQRT,
 ISFINITE, CEIL, FLOOR, NOT, WHERE, ATAN2) = range(25)  # fmt: skip

_BY_NAME = {
    "add": ADD, "subtract": SUB, "multiply": MUL, "true_divide": DIV, "divide": DIV,
    "less": LT, "less_equal": LE, "greater": GT, "greater_equal": GE, "equal": EQ,
    "not_equal": NE, "bitwise_and": BAND, "bitwise_or": BOR, "maximum": MAX, "minimum": MIN,
}  # fmt: skip
_UNARY_BY_NAME = {
    "negative": NEG, "absolute": ABS, "sqrt": SQRT, "isfinite": ISFINITE, "ceil": CEIL,
    "floor": FLOOR, "invert": NOT, "logical_not": NOT,
}  # fmt: skip
#: trace's Python templates -> opcodes (the templates identify the operations).
OPCODES = {trace._BINARY[n][0]: op for n, op in _BY_NAME.items()}
OPCODES.update({trace._LOGICAL["bitwise_and"]: AND, trace._LOGICAL["bitwise_or"]: OR})
OPCODES.update({trace._UNARY[n]: op for n, op in _UNARY_BY_NAME.items()})
_WHERE = "({0} if {1} else {2})"

#: The outputs ``Program.solve`` reads, in ``_kernel.c``'s order (FLD_OK ...).
FIELDS = ("ok", "t_err", "r_err", "q", "within", "code", "sin_t", "axis1", "boundary",
          "fallback")  # fmt: skip

#: ``finish``'s tolerances, in the order ``_kernel.Program`` takes them.
_TOLERANCES = ("accept_t", "accept_r", "project_tol", "shoulder_tol", "wrist_tol", "flag_tol")


def _constant(text: str) -> float:
    """The value of a constant operand from its trace literal (``repr`` round-trips)."""
    value = eval(text, {"__builtins__": {}, "_nan": math.nan, "_inf": math.inf})  # noqa: S307
    return float(value)


def assemble(compiled: trace.Compiled) -> tuple:
    """The program of ``compiled``: (code int32 bytes: runs of one opcode, see
    ``_kernel.c``; registers float64 bytes; arctan2 groups; leaf registers int32 bytes;
    leaf kinds bytes), ``_kernel.Program``'s first arguments but numpy's ``arctan2``.
    Registers: node i of the tape in register i (the inputs first), then the constants."""
    tape, leaves = compiled.tape, compiled.leaves
    nodes = tape.nodes
    _, seen = trace.needed(tape, leaves)
    consts: dict[str, int] = {}
    values: list[float] = []

    def reg(key) -> int:
        if isinstance(key, trace.Sym):
            return key.index
        text = key[1] if isinstance(key, tuple) else trace._literal(key)
        if text not in consts:
            consts[text] = len(nodes) + len(values)
            values.append(_constant(text))
        return consts[text]

    code: list[int] = []
    groups = []
    by_depth: dict[int, tuple[list, list]] = {}
    for i in sorted(seen):
        template, keys, depth = nodes[i]
        if template != "input":
            atans, body = by_depth.setdefault(depth, ([], []))
            (atans if template == "atan2" else body).append(i)
    for depth in sorted(by_depth):
        atans, body = by_depth[depth]
        if atans:  # one np.arctan2 per depth, before the operations of that depth
            ys = [reg(nodes[i][1][0]) for i in atans]
            xs = [reg(nodes[i][1][1]) for i in atans]
            n = len(atans)
            groups.append((_ints(ys), _ints(xs), _ints(atans), *(np.zeros(n) for _ in "yxo")))
            code += [ATAN2, len(groups) - 1]
        # Runs: the operations of one dependency level (none needs another of its level)
        # grouped by opcode, so that one dispatch in C serves each run.
        level: dict[int, int] = {}
        runs: dict[tuple[int, int], list[int]] = {}
        for i in body:
            template, keys, _ = nodes[i]
            if template == _WHERE:  # keys (if true, condition, if false)
                op, regs = WHERE, [reg(keys[1]), reg(keys[0]), reg(keys[2])]
            else:
                op = OPCODES[template]  # KeyError: an operation the kernel lacks
                regs = [reg(k) for k in keys]
                regs = [regs[0], regs[-1], 0]  # unary: b = a (read, unused)
            level[i] = 1 + max(
                (level.get(k.index, 0) for k in keys if isinstance(k, trace.Sym)), default=0
            )
            runs.setdefault((level[i], op), []).extend([i, *regs])
        for (_, op), operands in sorted(runs.items()):
            code += [op, len(operands) // 4, *operands]
    leaf_regs = [reg(x) for x in leaves]
    kinds = "".join(x.kind if isinstance(x, trace.Sym) else trace._kind(x) for x in leaves)
    registers = array("d", [0.0] * len(nodes) + values)
    return _ints(code), registers.tobytes(), tuple(groups), _ints(leaf_regs), kinds.encode()


def _ints(values) -> bytes:
    return np.asarray(values, dtype=np.int32).tobytes()


def program(compiled: trace.Compiled, spans: dict, finish: dict | None = None):
    """A ``_kernel.Program`` of ``compiled`` (``spans``: each result's index or slice in
    the flat results). ``finish``: None (only ``run``), or the pose's finish:
    ``parallel`` (bool), ``shoulder_tol`` (absolute), ``names`` (tuple of str),
    ``method`` (str), and the tolerances ``accept_t``, ``accept_r``, ``project_tol``,
    ``wrist_tol``, ``flag_tol``."""
    assert _kernel is not None
    ops, regs, groups, leaves, kinds = assemble(compiled)
    spec = None
    if finish is not None:
        regs_of = np.frombuffer(leaves, np.int32)
        fields = []
        for name in FIELDS:
            s = spans.get(name)
            idx = [] if s is None else np.atleast_1d(regs_of[s]).tolist()
            fields.append(_ints(idx))
        tols = tuple(float(finish[k]) for k in _TOLERANCES) + (math.nan,)
        shapes = (
            ((1, 8, 6), float), ((1, 8), float), ((1, 8), bool), ((1,), bool), ((1, 8), object),
        )  # fmt: skip
        spec = (
            bool(finish["parallel"]),
            tuple(fields),
            tols,
            tuple(finish["names"]),
            (Unreachable.REACHABLE, Unreachable.OUT_OF_REACH),
            Solutions,
            finish["method"],
            np.empty,
            shapes,
            ((1,), object),
        )
    return _kernel.Program(ops, regs, groups, np.arctan2, leaves, kinds, spec)
