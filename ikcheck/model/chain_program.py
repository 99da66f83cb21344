"""The canonical chain compiled once per robot into a straight-line program: FK without BLAS.

``T = B J_1(q_1) L_1 ... J_n(q_n) L_n`` (``kinematics``) is walked once with symbolic
joint values: every entry of the running frame's 3x4 part (rotation R, origin p) is a
known float or a named column, and each joint and link adds the element-wise operations
it needs. The result is a Python function of the joints' cosines, sines and values that
runs unchanged on 1-D arrays of a chunk of joint vectors (each name one contiguous
column) and on the floats of one vector: the same IEEE operations (``+ - *``, each
correctly rounded, never fused) in the same order, so the same bits on every BLAS
kernel, thread count and batch size, and in the one-vector path.

The operations, in this fixed order:

* revolute joint, ``F Rz(q)``: ``x' = c x + s y``, ``y' = c y - s x`` on the columns
  x, y of R (z and p unchanged);
* prismatic joint, ``F Tz(q)``: ``p' = p + z q``;
* constant link ``L`` (rotation ``Lr``, translation ``Lt``), ``F L``:
  ``R'_ij = R_i0 Lr_0j + R_i1 Lr_1j + R_i2 Lr_2j`` and
  ``p'_i = (R_i0 Lt_0 + R_i1 Lt_1 + R_i2 Lt_2) + p_i``, summed left to right.

Exact rewrites only: products of two known floats are folded (Python floats, IEEE);
``x * 1 = x``, ``x * -1 = -x``, ``a + (-b) = a - b``, ``-a * b = -(a * b)`` (negation is
exact and commutes with rounding); a term with a factor that is exactly 0 is left out of
its sum. That last one is exact for finite values, up to the sign of a zero sum
(``-0.0 + 0.0`` is ``+0.0``); it is not for inf and NaN (``inf * 0`` is NaN), so the
callers set every frame after a non-finite joint value to NaN, as the matrix products
did. A repeated operation on the same operands is computed once.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Union

__all__ = ["ChainProgram", "chain_program"]

#: A symbolic value: a known float, or ``(sign, name)``: +-1 times a named column.
Value = Union[float, tuple[int, str]]  # noqa: UP007 - evaluated at run time (Python 3.9)


@dataclass(frozen=True)
class ChainProgram:
    """A compiled walk of (part of) a robot's canonical chain.

    ``columns(c, s, q)`` takes, per joint k < ``count``, ``c[k] = cos q_k``,
    ``s[k] = sin q_k`` and ``q[k]`` (1-D arrays of one chunk, or floats of one
    vector; only the revolute joints' c, s and the prismatic joints' q are read) and
    returns the 12 entries ``(R_00, R_01, R_02, p_0, R_10, ..., p_2)`` of each frame
    of ``frames``, frame after frame: arrays, or floats where the entry is a known
    constant. ``frames`` lists which frames: i is ``F_i = B J_1 L_1 ... J_i L_i``
    (``F_0 = B``); without ``last_link`` the last one ends after its joint.
    ``columns_floats`` is the same function without the statements that free
    dead arrays early (for one vector). ``source`` is the generated code; ``ops``
    its operations ``(target, left, operator, right)`` in order (``left`` a name,
    ``right`` a name or a float's ``repr``) and ``outputs`` the entries it returns
    (floats, or ``(sign, name)``), for other interpreters of the same program
    (``solver/general_rows.py``'s C kernel).
    """

    count: int
    frames: tuple[int, ...]
    columns: Callable
    columns_floats: Callable
    source: str
    operations: int
    ops: tuple[tuple[str, str, str, str], ...] = ()
    outputs: tuple[Value, ...] = ()


def chain_program(robot, count: int | None = None, *, last_link=True, every_frame=False):
    """The compiled program of ``robot``'s chain up to joint ``count`` (default all).

    ``every_frame``: the frames ``F_0 .. F_count``, else the last one only. Compiled
    once per robot and options (a ``Robot`` is hashed by value)."""
    return _cached(robot, robot.n if count is None else count, last_link, every_frame)


@lru_cache(maxsize=64)
def _cached(robot, count: int, last_link: bool, every_frame: bool) -> ChainProgram:
    B, links, prismatic = robot.chain
    return _compile(B, links, prismatic, count, last_link, every_frame)


class _Builder:
    """Records the operations of a symbolic walk, folding the exact rewrites."""

    def __init__(self) -> None:
        self.ops: list[tuple[str, str, str, str]] = []  # (target, left, operator, right)
        self._seen: dict[tuple[str, str, str], str] = {}

    def _emit(self, left: str, op: str, right: str) -> str:
        key = (left, op, right)
        if key not in self._seen:
            self._seen[key] = f"t{len(self.ops)}"
            self.ops.append((self._seen[key], left, op, right))
        return self._seen[key]

    def mul(self, a: Value, b: Value) -> Value:
        if isinstance(a, float) and isinstance(b, float):
            return a * b
        if isinstance(a, float):
            a, b = b, a
        sa, va = a  # type: ignore[misc]
        if isinstance(b, float):
            if b == 0.0:
                return 0.0
            sign = sa if b > 0 else -sa
            return (sign, va) if abs(b) == 1.0 else (sign, self._emit(va, "*", repr(abs(b))))
        sb, vb = b
        return (sa * sb, self._emit(va, "*", vb))

    def add(self, a: Value, b: Value) -> Value:
        if isinstance(a, float) and isinstance(b, float):
            return a + b
        if isinstance(a, float):
            a, b = b, a  # one IEEE addition commutes
        sa, va = a  # type: ignore[misc]
        if isinstance(b, float):
            if b == 0.0:
                return a
            k = sa * b  # sa (va + sa b)
            return (sa, self._emit(va, "+", repr(k)) if k > 0 else self._emit(va, "-", repr(-k)))
        sb, vb = b
        if sa == sb:
            return (sa, self._emit(va, "+", vb))
        return (1, self._emit(va, "-", vb)) if sa > 0 else (1, self._emit(vb, "-", va))

    @staticmethod
    def neg(a: Value) -> Value:
        return -a if isinstance(a, float) else (-a[0], a[1])

    def dot(self, terms: list[tuple[Value, Value]]) -> Value:
        acc: Value = 0.0
        for x, y in terms:
            acc = self.add(acc, self.mul(x, y))
        return acc


def _walk(b: _Builder, B, links, prismatic, count, last_link, every_frame):
    """The symbolic walk; returns the frames' entries (lists of 12 values)."""
    R: list[list[Value]] = [row[:3] for row in B[:3].tolist()]
    p: list[Value] = [row[3] for row in B[:3].tolist()]
    frames = []
    for k in range(count + 1):
        if k:
            if prismatic[k - 1]:
                qk = (1, f"q{k - 1}")
                p = [b.add(p[i], b.mul(R[i][2], qk)) for i in range(3)]
            else:
                c, s = (1, f"c{k - 1}"), (1, f"s{k - 1}")
                x = [b.add(b.mul(c, R[i][0]), b.mul(s, R[i][1])) for i in range(3)]
                y = [b.add(b.mul(c, R[i][1]), b.neg(b.mul(s, R[i][0]))) for i in range(3)]
                R = [[x[i], y[i], R[i][2]] for i in range(3)]
            if last_link or k < count:
                L = links[k - 1][:3].tolist()
                p = [b.add(b.dot([(R[i][m], L[m][3]) for m in range(3)]), p[i]) for i in range(3)]
                R = [
                    [b.dot([(R[i][m], L[m][j]) for m in range(3)]) for j in range(3)]
                    for i in range(3)
                ]
        if every_frame or k == count:
            frames.append([R[i][j] if j < 3 else p[i] for i in range(3) for j in range(4)])
    return frames


def _compile(B, links, prismatic, count, last_link, every_frame) -> ChainProgram:
    b = _Builder()
    frames = _walk(b, B, links, prismatic, count, last_link, every_frame)
    outputs = [v for frame in frames for v in frame]
    last_use: dict[str, int] = {}
    for i, (_, left, _, right) in enumerate(b.ops):
        last_use[left] = last_use[right] = i
    kept = {v[1] for v in outputs if not isinstance(v, float)}

    def expr(v: Value) -> str:
        return repr(v) if isinstance(v, float) else v[1] if v[0] > 0 else f"-{v[1]}"

    inputs = [f"q{k}" if prismatic[k] else f"{x}{k}" for k in range(count) for x in "cs"]
    inputs = list(dict.fromkeys(inputs))  # a prismatic joint's q once
    head = ["def columns(c, s, q):"]
    if inputs:
        head.append(f"    {', '.join(inputs)}, = {', '.join(f'{v[0]}[{v[1:]}]' for v in inputs)},")
    body, body_arrays = [], []
    for i, (target, left, op, right) in enumerate(b.ops):
        line = f"    {target} = {left} {op} {right}"
        body.append(line)
        body_arrays.append(line)
        dead = {v for v in (left, right) if v[0] == "t" and last_use[v] == i and v not in kept}
        if dead:  # free a chunk's dead temporaries at once: the live ones stay in cache
            body_arrays.append(f"    del {', '.join(sorted(dead))}")
    tail = [f"    return ({', '.join(expr(v) for v in outputs)},)"]
    source = "\n".join([*head, *body_arrays, *tail]) + "\n"
    source_floats = "\n".join([*head, *body, *tail]) + "\n"
    return ChainProgram(
        count=count,
        frames=tuple(range(count + 1)) if every_frame else (count,),
        columns=_function(source),
        columns_floats=_function(source_floats),
        source=source,
        operations=len(b.ops),
        ops=tuple(b.ops),
        outputs=tuple(outputs),
    )


def _function(source: str) -> Callable:
    namespace: dict = {}
    exec(compile(source, "<ikcheck chain program>", "exec"), namespace)  # noqa: S102 - our own code
    return namespace["columns"]
