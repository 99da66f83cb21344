"""Any serial chain -> an equivalent D-H table (standard or modified) with base and tool.

The classic construction, on the joint axes at the chain's zero pose, so that the
chain's q = 0 is the table's q = 0 (the ``theta`` / ``d`` offsets say where the
chain's zero is) and every joint keeps its sense (frame z along the chain's axis
direction):

* Standard (``A_k = Rz(theta) Tz(d) Tx(a) Rx(alpha)``): frame k has z on axis k+1;
  its x lies on the common normal of axes k and k+1, pointing from axis k to axis
  k+1, and its origin is where that normal meets axis k+1. Frame 0 has z on axis
  1; frame n is placed with the flange's z line standing in for an axis n+1.
* Modified (``A_k = Rx(alpha) Tx(a) Rz(theta) Tz(d)``): frame k has z on axis k,
  x on the common normal of axes k and k+1 (from k to k+1), origin where it meets
  axis k; frame 0 is any frame whose x meets axis 1 at a right angle; frame n's x
  points to the flange's z line.

Where the rules leave a choice, it is made deterministically, in this order:

The rule used is recorded per row (``DHRow.frame``): "normal" where the common
normal is unique, else the name of the rule below.

1. **Kept**: where the chain's own frame (the frame joint k+1 acts in (standard;
   joint k for modified); the flange for the last frame; the anchor (the frame
   joint 1 is mounted on) for frame 0) already obeys the rules, it is the frame.
   A robot file that is already a D-H table therefore gets its own rows back, and
   so does a URDF written from one.
2. **Intersect** (axes meet) (no common normal length): x = z_prev x z_next, so alpha
   is in (0, pi) and a = 0.
3. **Parallel** axes (the common normal slides along them): the normal through the
   previous frame's origin (standard) / through the point where the previous x
   meets the axis (modified), i.e. d = 0 on that row; x points to the next axis.
4. **Coincident** axes: origin as in 3 (d = 0, a = 0), x = the chain's own frame's
   x (or, if that is along the axis, its y) made perpendicular to the axis.
5. Frame 0 when the anchor does not fit: z on axis 1, origin the point of axis 1
   nearest the anchor's origin, x the anchor's x (or y) made perpendicular.

The base is frame 0 in the world, the tool takes frame n to the TCP. Each frame
is rebuilt from its row's four numbers before the next one is placed, so the
rounding of one row never accumulates into the next.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np

from ..errors import IkcheckError
from .chain import SerialChain, joint_frames
from .kinematics import matrix_to_rpy, rot_x, rot_z, rpy_to_matrix, trans, transform_inverse

__all__ = ["DHRow", "DHTable", "dh_table", "table_to_dict", "table_to_yaml"]

#: Lines whose directions differ by less than this (rad) are parallel: the common
#: normal of nearly parallel lines lies ~1/angle away and is numerical noise.
PARALLEL_TOL = 1e-9
#: Lines closer than this (times the chain's size, >= 1 m) intersect.
INTERSECT_TOL = 1e-9
#: The chain's own frame is kept when it obeys the D-H rules to this (relative):
#: exact tables (degree conversions included) are off by ~1e-16; a looser value
#: would keep a frame whose error then shows in the table's FK.
KEEP_TOL = 1e-12
#: Numbers within this of zero (file units) are written as 0 in tables and files.
ZERO_TOL = 1e-12
#: Significant digits written: the rounding moves FK by up to ~2e-14 (m, rad: 15 digits
#: of pi are 3e-15 off, and the rows add up), below 1e-12.
DIGITS = 15


@dataclass(frozen=True)
class DHRow:
    """One row, SI. Modified D-H rows hold alpha_{k-1}, a_{k-1}, theta_k, d_k."""

    type: str
    a: float
    alpha: float
    d: float
    theta: float
    limits: tuple[float, float] | None
    name: str
    #: How the row's frame was chosen: "kept", "normal", "intersect", "parallel" or
    #: "coincident" (module docstring, rules 1-4; "normal": the unique common normal).
    frame: str


@dataclass(frozen=True)
class DHTable:
    """A D-H table equivalent to a chain: ``T = base A_1 ... A_n tool``, SI."""

    name: str
    convention: str  # "dh" | "mdh"
    rows: tuple[DHRow, ...]
    base: np.ndarray
    tool: np.ndarray
    source: str
    length_unit: str
    angle_unit: str


# ---------------------------------------------------------------- geometry helpers


def _unit_perp(v: np.ndarray, z: np.ndarray) -> np.ndarray | None:
    """``v`` made perpendicular to unit ``z`` and normalized; None if ``v`` is along z."""
    w = v - (v @ z) * z
    norm = np.linalg.norm(w)
    return w / norm if norm > 1e-6 else None


def _frame(origin: np.ndarray, x: np.ndarray, z: np.ndarray) -> np.ndarray:
    """The right-handed frame (4, 4) with unit ``z``, x = ``x`` made perpendicular."""
    x = _unit_perp(x, z)
    F = np.eye(4)
    F[:3, 0], F[:3, 1], F[:3, 2], F[:3, 3] = x, np.cross(z, x), z, origin
    return F


def _perp_from(hint: np.ndarray, z: np.ndarray) -> np.ndarray:
    """The hint frame's x (else y) made perpendicular to ``z`` (rules 4 and 5)."""
    x = _unit_perp(hint[:3, 0], z)
    return x if x is not None else _unit_perp(hint[:3, 1], z)


def _foot(p: np.ndarray, u: np.ndarray, point: np.ndarray) -> np.ndarray:
    """The point of the line (``p``, unit ``u``) nearest ``point``."""
    return p + ((point - p) @ u) * u


def _meets(o: np.ndarray, z: np.ndarray, h: np.ndarray, x: np.ndarray, tol: float) -> bool:
    """Does the line (h, x) cross the line (o, z) at a right angle, to ``tol``?"""
    if abs(x @ z) > KEEP_TOL:
        return False
    n = np.cross(z, x)
    return abs((h - o) @ n) / max(np.linalg.norm(n), 1e-300) <= tol


def _normal(
    o: np.ndarray, z: np.ndarray, p: np.ndarray, u: np.ndarray, scale: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, str]:
    """Common normal of lines (o, z) and (p, u), both unit directions.

    Returns ``(c1 on line 1, c2 on line 2, x from line 1 to line 2 or None, rule)``;
    for parallel lines c1 = o (rule 3); x is None for coincident lines (rule 4).
    """
    w = np.cross(z, u)
    s = np.linalg.norm(w)
    if s > PARALLEL_TOL:
        r, b = p - o, z @ u
        t1 = (r @ z - b * (r @ u)) / (s * s)
        t2 = (b * (r @ z) - r @ u) / (s * s)
        c1, c2 = o + t1 * z, p + t2 * u
        # The normal's direction is +-(z x u): exact, where (c2 - c1) / gap would lose
        # digits to cancellation when the gap is short.
        n = w / s
        gap = r @ n
        if abs(gap) > INTERSECT_TOL * scale:
            return c1, c2, n if gap > 0 else -n, "normal"
        return c1, c2, n, "intersect"
    c2 = _foot(p, u, o)
    v = c2 - o
    v = v - (v @ z) * z
    gap = np.linalg.norm(v)
    if gap > INTERSECT_TOL * scale:
        return o, c2, v / gap, "parallel"
    return o, c2, None, "coincident"


# ---------------------------------------------------------------- rows


def _angle(x: float) -> float:
    """``x`` (an atan2 result) in (-pi, pi]: a half turn that rounding made -pi is +pi."""
    return math.pi if x <= -math.pi + 1e-12 else x


def _dh_row(prev: np.ndarray, F: np.ndarray) -> tuple[float, float, float, float]:
    """(a, alpha, d, theta) with ``prev^-1 F = Rz(theta) Tz(d) Tx(a) Rx(alpha)``."""
    D = transform_inverse(prev) @ F
    theta = _angle(math.atan2(D[1, 0], D[0, 0]))
    alpha = _angle(math.atan2(D[2, 1], D[2, 2]))
    a = D[0, 3] * math.cos(theta) + D[1, 3] * math.sin(theta)
    return a, alpha, D[2, 3], theta


def _dh_matrix(a: float, alpha: float, d: float, theta: float) -> np.ndarray:
    return rot_z(theta) @ trans(0, 0, d) @ trans(a, 0, 0) @ rot_x(alpha)


def _mdh_row(prev: np.ndarray, F: np.ndarray) -> tuple[float, float, float, float]:
    """(a, alpha, d, theta) with ``prev^-1 F = Rx(alpha) Tx(a) Rz(theta) Tz(d)``."""
    D = transform_inverse(prev) @ F
    alpha = _angle(math.atan2(-D[1, 2], D[2, 2]))
    theta = _angle(math.atan2(-D[0, 1], D[0, 0]))
    d = -math.sin(alpha) * D[1, 3] + math.cos(alpha) * D[2, 3]
    return D[0, 3], alpha, d, theta


def _mdh_matrix(a: float, alpha: float, d: float, theta: float) -> np.ndarray:
    return rot_x(alpha) @ trans(a, 0, 0) @ rot_z(theta) @ trans(0, 0, d)


# ---------------------------------------------------------------- frames


def _first_frame(anchor: np.ndarray, p: np.ndarray, u: np.ndarray, modified: bool, scale: float):
    """Frame 0 (rules 1 and 5): z on axis 1 (standard) / x meeting axis 1 (modified)."""
    tol = KEEP_TOL * scale
    h = anchor[:3, 3]
    on_line = np.linalg.norm(np.cross(h - p, u)) <= tol
    if modified:
        kept = _meets(p, u, h, anchor[:3, 0], tol)
    else:
        kept = np.linalg.norm(anchor[:3, 2] - u) <= KEEP_TOL and on_line
    if kept:
        return anchor.copy(), "kept"
    return _frame(_foot(p, u, h), _perp_from(anchor, u), u), "nearest the anchor"


def _next_frame(prev, line, hint, x_hint, modified: bool, scale: float, next_line=None):
    """Frame k from the realized frame k-1; ``hint`` may be kept (rule 1), ``x_hint``
    gives x for coincident axes (rule 4).

    Standard: z on ``line`` (axis k+1), placed against prev's z line (axis k).
    Modified: z on ``line`` (axis k), x toward ``next_line`` (axis k+1, or the
    flange's z line), origin on ``line``.
    """
    tol = KEEP_TOL * scale
    o, z_prev = prev[:3, 3], prev[:3, 2]
    p, u = line
    hz, hx, h = hint[:3, 2], hint[:3, 0], hint[:3, 3]
    if not modified:
        on_line = np.linalg.norm(np.cross(h - p, u)) <= tol
        if np.linalg.norm(hz - u) <= KEEP_TOL and on_line and _meets(o, z_prev, h, hx, tol):
            return hint.copy(), "kept"
        _, origin, x, rule = _normal(o, z_prev, p, u, scale)
        if x is None:
            x = _perp_from(x_hint, u)
        return _frame(origin, x, u), rule
    p2, u2 = next_line
    on_line = np.linalg.norm(np.cross(h - p, u)) <= tol
    if np.linalg.norm(hz - u) <= KEEP_TOL and on_line and _meets(p2, u2, h, hx, tol):
        return hint.copy(), "kept"
    # Where prev's x line meets this axis: the origin when the normal is free (rule 3).
    c_prev, _, _, _ = _normal(p, u, o, prev[:3, 0], scale)
    origin, _, x, rule = _normal(c_prev, u, p2, u2, scale)
    if x is None:
        x = _perp_from(x_hint, u)
    return _frame(origin, x, u), rule


def _far() -> float:
    """A row length (m) no D-H table of an arm has: what a robot file refuses."""
    from .robot import MAX_LENGTH_M

    return MAX_LENGTH_M


def _refuse_far(chain: SerialChain, k: int, z1, z2, length: float) -> None:
    """Row ``k`` reaches ``length`` m out: axis k+1 (direction ``z1``) and the next
    line (axis k+2 or the flange's z; ``z2``) are nearly, not exactly, parallel, so
    their common normal, which every D-H table must use, lies ~length / angle away.
    Refused, saying why (FK through such a row loses ~1e-16 of its length, and the
    robot file it makes is refused); the usual cause is an angle written rounded."""
    angle = math.asin(min(1.0, float(np.linalg.norm(np.cross(z1, z2)))))
    names = [repr(name) for name in chain.joint_names] + ["the flange's z axis"]
    raise IkcheckError(
        f"{chain.source or chain.name}: the axes of joint {names[k]} and {names[k + 1]}"
        f" are {angle:.2g} rad from parallel, so their common normal is {length:.3g} m"
        " away: no D-H table of this chain is accurate (is an angle rounded, e.g. rpy"
        " 3.1416 for pi? write it to 15 digits)"
    )


def dh_table(chain: SerialChain, modified: bool = False) -> DHTable:
    """The D-H table of ``chain`` (standard, or modified with ``modified=True``).

    FK of the table equals FK of the chain for every q (to rounding, ~1e-15 m; axes
    within ``PARALLEL_TOL`` of parallel are taken as parallel, which moves FK by up
    to that angle times the arm's length); the frames are chosen as the module
    docstring says. Raises ``IkcheckError`` where a row would reach beyond 100 m
    (``_refuse_far``: two axes nearly, not exactly, parallel).
    """
    J, flange = joint_frames(chain)
    n = chain.n
    lines = [(J[k][:3, 3], J[k][:3, :3] @ chain.axes[k]) for k in range(n)]
    flange_line = (flange[:3, 3], flange[:3, 2])
    points = np.concatenate([J[:, :3, 3], flange[None, :3, 3], chain.anchor[None, :3, 3]])
    scale = max(1.0, float(np.abs(points).max()))
    row_of, matrix = (_mdh_row, _mdh_matrix) if modified else (_dh_row, _dh_matrix)

    frame0, _ = _first_frame(chain.anchor, *lines[0], modified, scale)
    prev = frame0
    rows = []
    for k in range(n):
        last = k + 1 == n
        if modified:
            nxt = flange_line if last else lines[k + 1]
            F, rule = _next_frame(prev, lines[k], J[k], flange if last else J[k], True, scale, nxt)
        else:
            hint = flange if last else J[k + 1]
            F, rule = _next_frame(
                prev, flange_line if last else lines[k + 1], hint, hint, False, scale
            )
        a, alpha, d, theta = row_of(prev, F)
        if max(abs(a), abs(d)) > _far():
            z_next = (flange_line if last else lines[k + 1])[1]
            _refuse_far(chain, k, lines[k][1], z_next, max(abs(a), abs(d)))
        prev = prev @ matrix(a, alpha, d, theta)  # realized: rounding stays in this row
        rows.append(
            DHRow(
                type="prismatic" if chain.prismatic[k] else "revolute",
                a=a,
                alpha=alpha,
                d=d,
                theta=theta,
                limits=chain.limits[k],
                name=chain.joint_names[k],
                frame=rule,
            )
        )
    return DHTable(
        name=chain.name,
        convention="mdh" if modified else "dh",
        rows=tuple(rows),
        base=frame0,
        tool=transform_inverse(prev) @ flange @ chain.tool,
        source=chain.source,
        length_unit=chain.length_unit,
        angle_unit=chain.angle_unit,
    )


# ---------------------------------------------------------------- output


def clean(x: float) -> float:
    """``x`` to ``DIGITS`` significant digits, and 0 within ``ZERO_TOL`` (file units)."""
    x = float(f"{x:.{DIGITS}g}")
    return 0.0 if abs(x) < ZERO_TOL else x


def number_text(x: float) -> str:
    """A cleaned number as YAML that every reader takes for a float or an integer."""
    x = clean(x)
    if x == int(x) and abs(x) < 1e15:
        return str(int(x))
    text = repr(x)
    mantissa, e, exponent = text.partition("e")
    if e and "." not in mantissa:  # YAML 1.1 readers need the dot to see a float
        text = f"{mantissa}.0e{exponent}"
    return text


def _scales(table: DHTable) -> tuple[float, float]:
    from .robot import ANGLE_UNITS, LENGTH_UNITS

    return LENGTH_UNITS[table.length_unit], ANGLE_UNITS[table.angle_unit]


def _frame_value(T: np.ndarray, ls: float, as_: float):
    """base/tool in file units: None (identity), {xyz, rpy}, or a 4x4 matrix (near lock)."""
    if np.abs(T - np.eye(4)).max() <= ZERO_TOL:
        return None
    rpy = matrix_to_rpy(T[:3, :3])
    if np.abs(rpy_to_matrix(rpy) - T[:3, :3]).max() > 1e-14:
        M = T.copy()
        M[:3, 3] /= ls
        return [[clean(v) for v in row] for row in M]
    return {"xyz": [clean(v / ls) for v in T[:3, 3]], "rpy": [clean(v / as_) for v in rpy]}


def table_to_dict(table: DHTable, exact: bool = False) -> dict:
    """The table as a robot-file dict (docs/robot-file.md).

    Default: in the table's units, numbers cleaned (``clean``) for people to read.
    ``exact``: in m and rad, every number as computed (what ``load_robot`` builds a
    URDF's Robot from, so its limits are the URDF's to the last bit).
    """
    if exact:
        ls, as_, units = 1.0, 1.0, {"length": "m", "angle": "rad"}

        def num(x: float) -> float:
            return float(x)
    else:
        ls, as_ = _scales(table)
        units = {"length": table.length_unit, "angle": table.angle_unit}
        num = clean
    joints = []
    for r in table.rows:
        row = {
            "type": r.type,
            "a": num(r.a / ls),
            "alpha": num(r.alpha / as_),
            "d": num(r.d / ls),
            "theta": num(r.theta / as_),
        }
        if r.limits is not None:
            unit = as_ if r.type == "revolute" else ls
            row["limits"] = [num(r.limits[0] / unit), num(r.limits[1] / unit)]
        joints.append(row)
    data = {"name": table.name, "convention": table.convention, "units": units}
    for key, T in (("base", table.base), ("tool", table.tool)):
        if exact:
            data[key] = T.tolist()
            continue
        value = _frame_value(T, ls, as_)
        if value is not None:
            data[key] = value
    data["joints"] = joints
    return data


def _flow(value) -> str:
    if isinstance(value, list):
        return "[" + ", ".join(_flow(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {_flow(v)}" for k, v in value.items()) + "}"
    if isinstance(value, float):
        return number_text(value)
    return str(value)


def table_to_yaml(table: DHTable) -> str:
    """The table as a robot file that ``ikcheck`` reads back (comments say where from)."""
    data = table_to_dict(table)
    kind = "modified (Craig)" if table.convention == "mdh" else "standard"
    lines = [
        f"# {kind} D-H table of {table.source or table.name}, written by `ikcheck dh`.",
        "# Joint values mean what they mean in the source (q = 0 is its zero pose).",
        f"name: {json.dumps(data['name'])}",
        f"convention: {data['convention']}",
        f"units: {_flow(data['units'])}",
    ]
    for key in ("base", "tool"):
        value = data.get(key)
        if isinstance(value, dict):
            lines += [f"{key}:", f"  xyz: {_flow(value['xyz'])}", f"  rpy: {_flow(value['rpy'])}"]
        elif value is not None:
            lines += [f"{key}:"] + [f"  - {_flow(row)}" for row in value]
    lines.append("joints:")
    for row, r in zip(data["joints"], table.rows):
        lines.append(f"  - {_flow(row)}  # {r.name}: {r.frame}")
    return "\n".join(lines) + "\n"
