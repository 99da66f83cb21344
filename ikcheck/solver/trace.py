"""Compile a fast path's element-wise formulas into a function of one pose's floats.

The fast paths (``fast``, ``parallel_fast``) write their closed forms once, as
element-wise expressions over 1-D arrays of a chunk of poses. For one pose those
~1,700 operations cost ~1,000 numpy calls (~2 ms). ``compile_formulas`` runs the
same formulas once per robot with symbolic inputs (``Sym``), records every
operation, and emits a straight-line Python function on floats (~15 µs a pose).

Bit for bit the batch result, by construction:

* the operations are the batch's own, in its order (the same Python source ran), on
  IEEE doubles: ``+ - * /`` and ``sqrt`` are correctly rounded in numpy and in Python;
* only exact rewrites are made: ``x * 1.0 = x``, ``x * -1.0 = -x``, ``x - 0.0 = x``,
  ``a + (-b) = a - b``, ``a - (-b) = a + b``, ``-(-x) = x``, and a repeated
  operation on the same operands is computed once;
* ``np.maximum`` / ``np.minimum`` / ``np.clip`` keep numpy's choices for NaN and
  signed zeros (the second operand on ties), ``np.where`` is a conditional;
* ``arctan2`` is numpy's (its SIMD kernel rounds differently from ``math.atan2``):
  the calls of one depth are collected into one ``np.arctan2`` over a short list.

An operation with no Python counterpart raises ``TypeError`` while tracing, and a
formula that branches on a traced value (``if x > 0``) does too: the formulas must be
pure element-wise expressions. At run time, an arithmetic exception that numpy would
have turned into inf or NaN with a warning (a division by zero, ``sqrt`` of a
negative number) raises ``ArithmeticError`` or ``ValueError``; callers then use the
batch path for that pose.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["Compiled", "Sym", "compile_formulas", "unflatten"]

# Operations by numpy ufunc name: Python template, result kind ("f" float, "b" bool,
# "i" int: codes from booleans), whether the operands commute (exactly, in IEEE).
_BINARY = {
    "add": ("{0} + {1}", True),
    "subtract": ("{0} - {1}", False),
    "multiply": ("{0} * {1}", True),
    "true_divide": ("{0} / {1}", False),
    "divide": ("{0} / {1}", False),
    "less": ("{0} < {1}", False),
    "less_equal": ("{0} <= {1}", False),
    "greater": ("{0} > {1}", False),
    "greater_equal": ("{0} >= {1}", False),
    "equal": ("{0} == {1}", True),
    "not_equal": ("{0} != {1}", True),
    "bitwise_and": ("{0} & {1}", True),
    "bitwise_or": ("{0} | {1}", True),
    # numpy: NaN propagates, and on a tie (0.0 vs -0.0) the second operand is returned
    "maximum": ("({0} if {0} > {1} or {0} != {0} else {1})", False),
    "minimum": ("({0} if {0} < {1} or {0} != {0} else {1})", False),
}
_LOGICAL = {"bitwise_and": "{0} and {1}", "bitwise_or": "{0} or {1}"}
_UNARY = {
    "negative": "-{0}",
    "absolute": "abs({0})",
    "sqrt": "_sqrt({0})",
    "isfinite": "_isfinite({0})",
    # exact for finite doubles, signed zeros included; inf and NaN pass unchanged
    "ceil": "(-((-{0}) // 1.0) if -_inf < {0} < _inf else {0})",
    "floor": "({0} // 1.0 if -_inf < {0} < _inf else {0})",
    "invert": "(not {0})",  # only on booleans (checked)
    "logical_not": "(not {0})",
}
_BOOL_RESULT = {
    "less", "less_equal", "greater", "greater_equal", "equal", "not_equal", "isfinite",
    "invert", "logical_not",
}  # fmt: skip


def _binary(name: str, reflected: bool = False) -> Callable:
    """The operator method of ``Sym`` for numpy ufunc ``name`` (``reflected``: x op self)."""
    if reflected:
        return lambda self, other: self.tape.op(name, (other, self))
    return lambda self, other: self.tape.op(name, (self, other))


class Sym:
    """A traced value: one node of the tape that is recording (``_Tape``)."""

    __slots__ = ("tape", "index", "kind", "depth")
    __hash__ = object.__hash__

    def __init__(self, tape: _Tape, index: int, kind: str, depth: int):
        self.tape, self.index, self.kind, self.depth = tape, index, kind, depth

    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        if method != "__call__" or kwargs:
            raise TypeError(f"trace: {ufunc.__name__}.{method} with {kwargs} is not supported")
        return self.tape.op(ufunc.__name__, inputs)

    def __array_function__(self, func, types, args, kwargs):
        if func is np.where and len(args) == 3 and not kwargs:
            return self.tape.where(*args)
        if func is np.clip and len(args) == 3 and not kwargs:  # numpy: min(max(a, lo), hi)
            a, lo, hi = args
            return self.tape.op("minimum", (self.tape.op("maximum", (a, lo)), hi))
        raise TypeError(f"trace: np.{func.__name__} is not supported")

    def __bool__(self):
        raise TypeError("trace: a formula branches on a traced value (use np.where)")

    __add__, __radd__ = _binary("add"), _binary("add", True)
    __sub__, __rsub__ = _binary("subtract"), _binary("subtract", True)
    __mul__, __rmul__ = _binary("multiply"), _binary("multiply", True)
    __truediv__, __rtruediv__ = _binary("true_divide"), _binary("true_divide", True)
    __and__, __rand__ = _binary("bitwise_and"), _binary("bitwise_and", True)
    __or__, __ror__ = _binary("bitwise_or"), _binary("bitwise_or", True)
    __lt__, __le__ = _binary("less"), _binary("less_equal")
    __gt__, __ge__ = _binary("greater"), _binary("greater_equal")
    __eq__, __ne__ = _binary("equal"), _binary("not_equal")  # type: ignore[assignment]

    def __neg__(self):
        return self.tape.op("negative", (self,))

    def __abs__(self):
        return self.tape.op("absolute", (self,))

    def __invert__(self):
        return self.tape.op("invert", (self,))


def _literal(x) -> str:
    """Python source of a constant operand (exact: ``repr`` of a double round-trips)."""
    if isinstance(x, (bool, np.bool_)):
        return "True" if x else "False"
    if isinstance(x, (int, np.integer)):
        return repr(int(x))
    if isinstance(x, (float, np.floating)):
        x = float(x)
        if math.isnan(x):
            return "_nan"
        if math.isinf(x):
            return "_inf" if x > 0 else "(-_inf)"
        return f"({x!r})" if math.copysign(1.0, x) < 0 else repr(x)
    raise TypeError(f"trace: constant of type {type(x).__name__} is not supported")


def _kind(x) -> str:
    if isinstance(x, Sym):
        return x.kind
    if isinstance(x, (bool, np.bool_)):
        return "b"
    if isinstance(x, (int, np.integer)):
        return "i"
    return "f"


def _order(key) -> tuple:
    """Sort key of an operand key: traced values by index, then constants by text."""
    return (1, 0, key[1]) if isinstance(key, tuple) else (0, key.index, "")


class _Tape:
    """The operations recorded while the formulas run on ``Sym`` inputs."""

    def __init__(self) -> None:
        self.nodes: list[tuple] = []  # (template, operand keys, depth)
        self.seen: dict = {}  # (template, operand keys) -> Sym: each operation once
        self.negations: dict[int, Sym] = {}  # index of -x -> x

    def new(self, node: tuple, kind: str, depth: int) -> Sym:
        key = node[:2]
        if key in self.seen:
            return self.seen[key]
        sym = Sym(self, len(self.nodes), kind, depth)
        self.nodes.append(node + (depth,))
        self.seen[key] = sym
        return sym

    def input(self, name: str) -> Sym:
        return self.new(("input", (name,)), "f", 0)

    @staticmethod
    def _key(x):
        return x if isinstance(x, Sym) else ("const", _literal(x))

    def op(self, name: str, args: tuple):
        if name == "arctan2":
            depth = 1 + max(a.depth for a in args if isinstance(a, Sym))
            return self.new(("atan2", tuple(self._key(a) for a in args)), "f", depth)
        if len(args) == 1:
            return self._unary(name, args[0])
        if name not in _BINARY:
            raise TypeError(f"trace: np.{name} is not supported")
        a, b = args
        simpler = self._exact_rewrite(name, a, b)
        if simpler is not None:
            return simpler
        template, commutes = _BINARY[name]
        if name in _LOGICAL and _kind(a) == _kind(b) == "b":
            template = _LOGICAL[name]  # on two booleans: the same result, no int arithmetic
        keys = (self._key(a), self._key(b))
        if commutes:  # one node for a op b and b op a
            keys = tuple(sorted(keys, key=_order))
        ka, kb = _kind(a), _kind(b)
        if name in _BOOL_RESULT:
            kind = "b"
        elif name in ("bitwise_and", "bitwise_or"):
            kind = "b" if ka == kb == "b" else "i"
        elif "f" in (ka, kb) or name in ("true_divide", "divide"):
            kind = "f"
        else:
            kind = "i"
        depth = max(x.depth for x in (a, b) if isinstance(x, Sym))
        return self.new((template, keys), kind, depth)

    def _unary(self, name: str, a):
        if name not in _UNARY:
            raise TypeError(f"trace: np.{name} is not supported")
        if name in ("invert", "logical_not") and a.kind != "b":
            raise TypeError("trace: ~ of a non-boolean value")
        if name == "negative" and a.index in self.negations:
            return self.negations[a.index]  # -(-x) = x
        kind = "b" if name in _BOOL_RESULT else a.kind
        out = self.new((_UNARY[name], (a,)), kind, a.depth)
        if name == "negative":
            self.negations[out.index] = a
        return out

    def _exact_rewrite(self, name: str, a, b):
        """An operand or a cheaper exact equivalent, else None."""
        neg = self.negations
        const = [not isinstance(x, Sym) for x in (a, b)]
        if name == "multiply":
            for c, x, is_c in ((a, b, const[0]), (b, a, const[1])):
                if is_c and isinstance(c, (float, np.floating)) and _kind(x) == "f":
                    if c == 1.0:
                        return x
                    if c == -1.0:
                        return self._unary("negative", x)
        if name == "subtract" and const[1] and _kind(a) == "f":
            if isinstance(b, (float, np.floating)) and b == 0.0:  # x - 0.0 = x (also -0.0)
                return a
        if name in ("add", "subtract") and not const[1] and b.index in neg:
            return self.op("subtract" if name == "add" else "add", (a, neg[b.index]))
        if name == "add" and not const[0] and a.index in neg:
            return self.op("subtract", (b, neg[a.index]))
        if name in ("bitwise_and", "bitwise_or"):
            for c, x, is_c in ((a, b, const[0]), (b, a, const[1])):
                if is_c and isinstance(c, (bool, np.bool_)) and _kind(x) == "b":
                    identity = name == "bitwise_and"  # x & True = x, x | False = x
                    return x if bool(c) == identity else np.bool_(not identity)
        return None

    def where(self, cond, a, b):
        if not isinstance(cond, Sym):
            return a if cond else b
        kind = "f" if "f" in (_kind(a), _kind(b)) else _kind(a)
        keys = (self._key(a), self._key(cond), self._key(b))
        depth = max(x.depth for x in (a, cond, b) if isinstance(x, Sym))
        return self.new(("({0} if {1} else {2})", keys), kind, depth)


def _atan2(y: list, x: list) -> list:
    return np.arctan2(y, x).tolist()


_RUNTIME = {
    "_sqrt": math.sqrt,
    "_isfinite": math.isfinite,
    "_atan2": _atan2,
    "_nan": math.nan,
    "_inf": math.inf,
}


def _flatten(value, out: list) -> object:
    """The leaves of nested lists/tuples/dicts into ``out``; returns the layout."""
    if isinstance(value, dict):
        return {k: _flatten(v, out) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_flatten(v, out) for v in value]
    out.append(value)
    return len(out) - 1


@dataclass(frozen=True)
class Compiled:
    """``function(*floats)`` returns the flat tuple of the results (floats, bools, ints) of
    one pose; ``layout`` is the formulas' returned structure with each leaf replaced by
    its index in that tuple (``unflatten`` rebuilds it); ``source`` its Python text;
    ``tape`` the recorded operations and ``leaves`` the flat results (``Sym`` or constants),
    from which ``solver.kernel`` builds its program."""

    function: Callable
    layout: object
    source: str
    tape: _Tape
    leaves: list


def compile_formulas(formulas: Callable, inputs: list[str]) -> Compiled:
    """Trace ``formulas(*syms)`` (one ``Sym`` per name of ``inputs``; it returns nested
    dicts / lists of results) and compile it for one pose's floats."""
    tape = _Tape()
    syms = [tape.input(name) for name in inputs]
    leaves: list = []
    layout = _flatten(formulas(*syms), leaves)
    source = _emit(tape, inputs, leaves)
    namespace: dict[str, Any] = dict(_RUNTIME)
    exec(compile(source, "<ikcheck.solver.trace>", "exec"), namespace)  # noqa: S102
    return Compiled(namespace["formulas"], layout, source, tape, leaves)


#: Single-use operations are written inside their one consumer's expression (fewer
#: stores and loads), up to this nesting depth (the compiler's limit is far above).
INLINE_DEPTH = 6


def needed(tape: _Tape, leaves: list) -> tuple[list[int], set[int]]:
    """The uses of each node in the Python text (operands, returned) and the set of the
    nodes the results need."""
    nodes = tape.nodes
    uses = [0] * len(nodes)
    stack = [x.index for x in leaves if isinstance(x, Sym)]
    for i in stack:
        uses[i] += 1  # returned
    seen = set()
    while stack:
        i = stack.pop()
        if i in seen:
            continue
        seen.add(i)
        template, keys, _ = nodes[i]
        for n, k in enumerate(keys):
            if isinstance(k, Sym):
                uses[k.index] += template.count(f"{{{n}}}") if template != "atan2" else 1
                stack.append(k.index)
    return uses, seen


def _emit(tape: _Tape, inputs: list[str], leaves: list) -> str:
    """Python source of the straight-line function: only the nodes the results need,
    in recording order, single-use ones inlined, the ``atan2`` of each depth as one
    numpy call."""
    nodes = tape.nodes
    uses, seen = needed(tape, leaves)
    text: dict[int, str] = {}
    nest: dict[int, int] = {}
    inline: set[int] = set()

    def ref(k) -> str:
        if isinstance(k, tuple):
            return k[1]
        return f"({text[k.index]})" if k.index in inline else f"v{k.index}"

    body: dict[int, list[str]] = {}
    atans: dict[int, list[int]] = {}
    for i in sorted(seen):
        template, keys, depth = nodes[i]
        if template == "input":
            continue
        if template == "atan2":
            atans.setdefault(depth, []).append(i)
            continue
        text[i] = template.format(*map(ref, keys))
        nest[i] = 1 + max(
            [nest[k.index] for k in keys if isinstance(k, Sym) and k.index in inline], default=0
        )
        if uses[i] == 1 and nest[i] < INLINE_DEPTH:
            inline.add(i)
        else:
            body.setdefault(depth, []).append(f"    v{i} = {text[i]}")
    lines = ["def formulas(" + ", ".join(f"v{s.index}" for s in map(tape.input, inputs)) + "):"]
    for depth in range(max([*body, *atans], default=0) + 1):
        if depth in atans:
            idx = atans[depth]
            ys = ", ".join(ref(nodes[i][1][0]) for i in idx)
            xs = ", ".join(ref(nodes[i][1][1]) for i in idx)
            names = ", ".join(f"v{i}" for i in idx)
            lines.append(f"    {names}, = _atan2([{ys}], [{xs}])")
        lines += body.get(depth, [])
    lines.append("    return (" + ", ".join(ref(_Tape._key(x)) for x in leaves) + ",)")
    return "\n".join(lines) + "\n"


def unflatten(layout, flat):
    """The structure of ``layout`` with each index replaced by ``flat[index]``."""
    if isinstance(layout, dict):
        return {k: unflatten(v, flat) for k, v in layout.items()}
    if isinstance(layout, list):
        return [unflatten(v, flat) for v in layout]
    return flat[layout]
