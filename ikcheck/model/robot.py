"""Robot files (docs/robot-file.md): loading, checking, and the ``Robot`` model.

This is the only module where the file's units become metres and radians.
Every check failure raises ``IkcheckError`` with one line naming the file, the
key path (``joints[2].alpha``) and what was expected.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from importlib import resources
from pathlib import Path

import numpy as np
import yaml

from ..errors import IkcheckError
from ..tolerances import RIGID_FILE_TOL
from .kinematics import (
    make_transform,
    quat_to_matrix,
    rigid_defects,
    rot_x,
    rot_z,
    rpy_to_matrix,
    trans,
)
from .products import matmul, matmuls

__all__ = ["Joint", "Robot", "bundled_robots", "load_chain", "load_robot", "robot_from_dict"]

#: A robot file larger than this is refused before parsing (real ones are < 10 kB).
MAX_FILE_BYTES = 1_000_000
LENGTH_UNITS = {"m": 1.0, "mm": 1e-3}
ANGLE_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}
TOP_KEYS = ("name", "convention", "units", "base", "tool", "joints")
JOINT_KEYS = ("type", "a", "alpha", "d", "theta", "limits")
#: What a missing required key should hold, for the message.
REQUIRED_EXPECTED = {"name": "a one-line text", "joints": "a list of at least one joint"}
#: Longest robot name: it is a title in tables and messages, not a document.
MAX_NAME_CHARS = 200
#: Plausible magnitudes (SI), beyond which a value was written in the other unit (90
#: meant as degrees in a file in radians, 431.8 meant as mm in a file in metres): a
#: twist, offset or rpy angle is at most one turn; a joint limit at most two turns each
#: way (ABB's IRB 120 turns axis 6 through +-400 deg); a length at most 100 m.
MAX_ANGLE_RAD = 2 * math.pi
MAX_LIMIT_RAD = 4 * math.pi
MAX_LENGTH_M = 100.0
#: The other unit a too-large value suggests, by declared unit.
OTHER_UNIT = {"rad": ("deg", "degrees"), "m": ("mm", "millimetres")}


@dataclass(frozen=True)
class Joint:
    """One joint row, in SI. ``limits`` is ``(lower, upper)`` or ``None``."""

    type: str  # "revolute" | "prismatic"
    a: float
    alpha: float
    d: float
    theta: float
    limits: tuple[float, float] | None = None

    @property
    def revolute(self) -> bool:
        return self.type == "revolute"


@dataclass(frozen=True, eq=False)
class Robot:
    """A serial robot, SI inside. Immutable, compared and hashed by value.

    ``length_unit`` / ``angle_unit`` are the file's units, kept for display and
    for reading command-line numbers; ``length_scale`` and ``angle_scale`` are
    the factors that turn file units into SI.

    Identity: two robots are equal (and hash alike) when their defining data are
    equal: name, convention, joints, base, tool and units. ``source`` (where the
    robot was read from) is not part of it. ``base`` and ``tool`` are read-only
    copies, and what is derived from the defining data (``chain``, ``lower``,
    ``size``, ...) is computed once per Robot (read-only arrays), so a Robot can
    key a cache of anything derived from it (``solver.reference`` does).
    """

    name: str
    convention: str  # "dh" | "mdh"
    joints: tuple[Joint, ...]
    base: np.ndarray = field(repr=False)  # (4, 4)
    tool: np.ndarray = field(repr=False)  # (4, 4)
    length_unit: str = "m"
    angle_unit: str = "rad"
    source: str = field(default="", compare=False)

    def __post_init__(self):
        # The one place a Robot sets its own fields: frozen copies of the two matrices.
        for name in ("base", "tool"):
            object.__setattr__(self, name, _frozen(np.array(getattr(self, name), dtype=float)))
        object.__setattr__(self, "joints", tuple(self.joints))

    @cached_property
    def _identity(self) -> tuple:
        return (
            self.name,
            self.convention,
            self.joints,
            tuple(self.base.ravel().tolist()),
            tuple(self.tool.ravel().tolist()),
            self.length_unit,
            self.angle_unit,
        )

    def __eq__(self, other) -> bool:
        if not isinstance(other, Robot):
            return NotImplemented
        return self is other or self._identity == other._identity

    @cached_property
    def _hash(self) -> int:  # computed once: each solve looks its robot up in caches
        return hash(self._identity)

    def __hash__(self) -> int:
        return self._hash

    @property
    def n(self) -> int:
        return len(self.joints)

    @property
    def length_scale(self) -> float:
        return LENGTH_UNITS[self.length_unit]

    @property
    def angle_scale(self) -> float:
        return ANGLE_UNITS[self.angle_unit]

    @cached_property
    def revolute(self) -> np.ndarray:
        """Bool mask, shape (n,), read-only: which joints are revolute."""
        return _frozen(np.array([j.revolute for j in self.joints]))

    @cached_property
    def lower(self) -> np.ndarray:
        """Lower joint limits, shape (n,), read-only, ``-inf`` where the file has none."""
        return _frozen(np.array([j.limits[0] if j.limits else -np.inf for j in self.joints]))

    @cached_property
    def upper(self) -> np.ndarray:
        """Upper joint limits, shape (n,), read-only, ``+inf`` where the file has none."""
        return _frozen(np.array([j.limits[1] if j.limits else np.inf for j in self.joints]))

    @cached_property
    def chain(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The canonical chain ``T = B J_1(q_1) L_1 ... J_n(q_n) L_n`` (see kinematics).

        Returns ``(B (4, 4), L (n, 4, 4), prismatic (n,) bool)``, read-only; base
        and tool are folded into ``B`` and ``L_n``, joint offsets into the ``L_i``.
        """
        return tuple(_frozen(a) for a in _canonical_chain(self))

    @cached_property
    def size(self) -> float:
        """The robot's length scale (m, >= 1): the largest translation of the canonical
        chain (base, links, tool). Relative tolerances of the solver and of verify use it."""
        B, L, _ = self.chain
        return max(1.0, float(np.abs(B[:3, 3]).max()), float(np.abs(L[:, :3, 3]).max()))

    def to_file_units(self, q: np.ndarray) -> np.ndarray:
        """Joint values SI -> file units (revolute: angle unit, prismatic: length unit)."""
        return np.asarray(q, float) / np.where(self.revolute, self.angle_scale, self.length_scale)

    def from_file_units(self, q: np.ndarray) -> np.ndarray:
        """Joint values in file units -> SI."""
        return np.asarray(q, float) * np.where(self.revolute, self.angle_scale, self.length_scale)

    def to_dict(self) -> dict:
        """The plain dict handed to a tested IK (docs/tested-ik.md), SI, defaults filled."""
        return {
            "name": self.name,
            "convention": self.convention,
            "units": {"length": "m", "angle": "rad"},
            "base": self.base.tolist(),
            "tool": self.tool.tolist(),
            "joints": [
                {
                    "type": j.type,
                    "a": j.a,
                    "alpha": j.alpha,
                    "d": j.d,
                    "theta": j.theta,
                    "limits": list(j.limits) if j.limits else None,
                }
                for j in self.joints
            ],
        }


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def _canonical_chain(robot: Robot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    n = robot.n
    js = robot.joints
    links = np.empty((n, 4, 4))
    if robot.convention == "dh":
        # A_i = Rz(theta+q) Tz(d) Tx(a) Rx(alpha) = J(q) [Rz(theta) Tz(d) Tx(a) Rx(alpha)]
        B = robot.base.copy()
        for i, j in enumerate(js):
            links[i] = matmuls(rot_z(j.theta), trans(0, 0, j.d), trans(j.a, 0, 0), rot_x(j.alpha))
    else:
        # A_i = Rx(alpha_{i-1}) Tx(a_{i-1}) J(q) [Rz(theta_i) Tz(d_i)]: the leading
        # Rx Tx of row i+1 closes link i; row 1's goes into B.
        B = matmuls(robot.base, rot_x(js[0].alpha), trans(js[0].a, 0, 0))
        for i, j in enumerate(js):
            links[i] = matmul(rot_z(j.theta), trans(0, 0, j.d))
            if i + 1 < n:
                links[i] = matmuls(links[i], rot_x(js[i + 1].alpha), trans(js[i + 1].a, 0, 0))
    links[n - 1] = matmul(links[n - 1], robot.tool)
    prismatic = np.array([not j.revolute for j in js])
    return B, links, prismatic


# ---------------------------------------------------------------- bundled robots


def _configs_dir() -> Path:
    """``configs/``: package data when installed, the source tree's folder otherwise."""
    try:
        return Path(str(resources.files("ikcheck.configs")))
    except ModuleNotFoundError:
        return Path(__file__).resolve().parents[2] / "configs"


def bundled_robots() -> dict[str, Path]:
    """Bundled robot files by name (file stem), sorted."""
    return {p.stem: p for p in sorted(_configs_dir().glob("*.yaml"))}


def load_robot(spec, xacro_args: dict[str, str] | None = None) -> Robot:
    """A ``Robot`` from a robot file, a URDF, the name of a bundled robot, or a Robot.

    A URDF (``.urdf``, ``.xacro``, or any file starting with ``<``) is read as the
    chain from its root to its only movable leaf link, or to ``TIP`` in
    ``path/robot.urdf:TIP``; a ``.xacro`` is expanded first with ``xacro_args``
    (``{name: value}``, as ``name:=value`` on xacro's command line). The Robot is
    built from the chain's equivalent standard D-H table (``model.dh``, m and rad,
    numbers as computed), so its ``to_dict()`` is that table and its q = 0 is the
    URDF's zero pose.

    Raises ``IkcheckError`` (one line: file, key path or joint/link, what was
    expected) for a file that does not exist or is not a valid robot file.
    """
    if isinstance(spec, Robot):
        if xacro_args:
            raise IkcheckError("xacro arguments given, but the robot is not a .xacro file")
        return spec
    path, tip, is_urdf = _resolve(str(spec), xacro_args)
    if is_urdf:
        from .dh import dh_table, table_to_dict

        table = dh_table(_urdf_chain(path, tip, xacro_args))
        return robot_from_dict(table_to_dict(table, exact=True), str(path))
    return _load_cached(path)


def load_chain(spec, xacro_args: dict[str, str] | None = None):
    """The ``SerialChain`` of ROBOT as ``load_robot`` takes it: a URDF's own chain (its
    joint frames, for ``dh_table``), or a robot file's table as a chain."""
    from .chain import chain_from_robot

    if isinstance(spec, Robot):
        return chain_from_robot(load_robot(spec, xacro_args))
    path, tip, is_urdf = _resolve(str(spec), xacro_args)
    if is_urdf:
        return _urdf_chain(path, tip, xacro_args)
    return chain_from_robot(_load_file(path))


def _urdf_chain(path: Path, tip: str | None, xacro_args):
    from .urdf import load_urdf_chain

    return load_urdf_chain(path, tip, xacro_args)


def _resolve(text: str, xacro_args) -> tuple[Path, str | None, bool]:
    """ROBOT text -> (file, tip link or None, is it a URDF); refusals as IkcheckError."""
    from .urdf import looks_like_urdf

    text, tip = _split_tip(text)
    path = Path(text)
    if xacro_args and not path.name.lower().endswith(".xacro"):
        raise IkcheckError(f"{_short(text)}: xacro arguments given, but this is not a .xacro file")
    try:
        is_file, exists = path.is_file(), path.exists()
    except (OSError, ValueError) as exc:  # name too long, embedded NUL byte, ...
        raise IkcheckError(f"{_short(text)!r}: not a usable file name ({exc})") from None
    if not is_file:
        bundled = bundled_robots()
        if text in bundled and tip is None:
            return bundled[text], None, False
        if exists:
            what = "a directory" if path.is_dir() else "not a regular file"
            raise IkcheckError(
                f"{_short(text)}: {what}: expected a robot file (YAML or URDF) or a bundled"
                " robot name"
            )
        names = ", ".join(bundled)
        raise IkcheckError(
            f"{_short(text)}: no such robot file, and no bundled robot of that name"
            f" (bundled: {names})"
        )
    return path, tip, tip is not None or looks_like_urdf(path)


def _split_tip(text: str) -> tuple[str, str | None]:
    """``robot.urdf:TIP`` -> (``robot.urdf``, ``TIP``) unless the whole text is a file."""
    from .urdf import split_tip

    path, tip = split_tip(text)
    if tip is None:
        return text, None
    try:
        whole_is_file = Path(text).exists()
    except (OSError, ValueError):
        whole_is_file = False
    return (text, None) if whole_is_file else (path, tip)


def _load_cached(path: Path) -> Robot:
    """``_load_file`` once per file version: a Robot is immutable, so the same object
    serves every call until the file changes (modification time or size)."""
    try:
        st = path.stat()
    except OSError:
        return _load_file(path)  # _load_file says what is wrong with it
    return _load_version(path, path.resolve(), st.st_mtime_ns, st.st_size)


@lru_cache(maxsize=64)
def _load_version(path: Path, resolved: Path, mtime_ns: int, size: int) -> Robot:
    """The cache key is the file (as given and resolved) and its version."""
    return _load_file(path)


def _short(text: str, limit: int = 120) -> str:
    """``text`` cut to ``limit`` characters for a one-line message."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _load_file(path: Path) -> Robot:
    where = str(path)
    try:
        with path.open("rb") as fh:  # read at most one byte past the limit: bounded memory
            raw = fh.read(MAX_FILE_BYTES + 1)
        if len(raw) > MAX_FILE_BYTES:
            raise IkcheckError(f"{where}: file is over {MAX_FILE_BYTES} bytes: not a robot file")
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise IkcheckError(f"{where}: not a text file (expected UTF-8 YAML)") from None
    except OSError as exc:
        raise IkcheckError(f"{where}: cannot read: {exc.strerror or exc}") from None
    data = parse_yaml(text, where, _RobotLoader)
    if data is None:
        raise IkcheckError(f"{where}: empty file: expected a mapping with keys name and joints")
    return robot_from_dict(data, where)


def parse_yaml(text: str, where: str, loader: type):
    """``yaml.load(text, loader)`` with every failure as one IkcheckError line naming ``where``.

    ``loader`` is a ``_SafeNoAliasLoader`` subclass (no aliases, bounded depth); its
    ``file_kind`` ("a robot file", "a pose file") ends the messages.
    """
    kind = loader.file_kind
    try:
        return yaml.load(text, Loader=loader)
    except NestingTooDeep as exc:
        at = f"line {exc.mark.line + 1}, column {exc.mark.column + 1}"
        raise IkcheckError(
            f"{where}: nesting too deep at {at} (more than {exc.max_depth} levels): not {kind}"
        ) from None
    except RecursionError:  # a second guard behind _SafeNoAliasLoader.max_depth
        raise IkcheckError(f"{where}: nesting too deep: not {kind}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise IkcheckError(f"{where}: not valid YAML{at}: {problem}") from None
    except (ValueError, OverflowError):  # an integer of thousands of digits
        raise IkcheckError(f"{where}: not valid YAML: a number too large to read") from None


class NestingTooDeep(RecursionError):
    """YAML nested deeper than the loader's ``max_depth``.

    A ``RecursionError`` so that code guarding against the parser's own
    recursion limit handles both the same way.
    """

    def __init__(self, max_depth: int, mark):
        super().__init__(f"nesting deeper than {max_depth} levels")
        self.max_depth = max_depth
        self.mark = mark


class _SafeNoAliasLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that refuses aliases, duplicate keys and absurd nesting.

    A robot file has no use for aliases (``*name``), and refusing them rules out
    alias bombs ("billion laughs") whatever later code walks the data. Nesting
    deeper than ``max_depth`` and more than ``max_nodes`` values (when set) are
    refused as soon as the parser reaches them, so a hostile file costs neither
    time nor memory. A key given twice is refused instead of silently keeping
    the last value.
    """

    #: What the file is, for the message (subclasses for other file kinds override it).
    file_kind = "a robot file"
    #: Deepest nesting of lists/mappings accepted. A robot file needs 4
    #: (top, tool, matrix, row); pose files as many.
    max_depth = 32
    #: Most values (YAML nodes) accepted, ``None`` for no limit.
    max_nodes: int | None = None

    def _refuse(self, problem: str, mark) -> yaml.YAMLError:
        return yaml.composer.ComposerError(None, None, f"{problem} in {self.file_kind}", mark)

    def compose_node(self, parent, index):  # noqa: D102 - PyYAML hook
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent):
            raise self._refuse("aliases (*name) are not allowed", event.start_mark)
        depth = self.__dict__.get("_depth", 0) + 1
        nodes = self.__dict__.get("_nodes", 0) + 1
        if depth > self.max_depth:
            raise NestingTooDeep(self.max_depth, event.start_mark)
        if self.max_nodes is not None and nodes > self.max_nodes:
            raise self._refuse(f"more than {self.max_nodes} values", event.start_mark)
        self._depth, self._nodes = depth, nodes
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):  # noqa: D102 - PyYAML hook
        seen = set()
        for key_node, _ in node.value:
            if isinstance(key_node, yaml.ScalarNode):
                key = (key_node.tag, key_node.value)
                if key in seen:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"duplicate key {key_node.value!r}", key_node.start_mark
                    )
                seen.add(key)
        return super().construct_mapping(node, deep=deep)


# YAML 1.1 (PyYAML) reads floats only with a dot (``1.0e-3``); a file written by hand
# or by another tool often has ``1e-3``, which would otherwise become the text "1e-3".
_SafeNoAliasLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


class _RobotLoader(_SafeNoAliasLoader):
    """The loader of robot files: also bounds the number of values."""

    #: A 6-joint robot file has about 100 values; 5,000 allows robots of
    #: hundreds of joints and keeps the pure-Python parser near 0.1 s.
    max_nodes = 5_000


# ---------------------------------------------------------------- checking


def _kind(value) -> str:
    """A short description of a found value that never expands a big structure."""
    if isinstance(value, bool):
        return f"boolean {value}"
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if value is None:
        return "nothing (null)"
    if isinstance(value, int) and abs(value) > 10**40:
        return "an integer of more than 40 digits"
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


class _Checker:
    def __init__(self, where: str):
        self.where = where
        self.length_unit, self.angle_unit = "m", "rad"

    def length(self, value, key: str, bound: float = MAX_LENGTH_M) -> float:
        """A length in the file's unit -> m, refused beyond ``bound`` m (`plausible`)."""
        return self.plausible(value, key, self.length_unit, "units.length", bound)

    def angle(self, value, key: str, bound: float = MAX_ANGLE_RAD) -> float:
        """An angle in the file's unit -> rad, refused beyond ``bound`` rad (`plausible`)."""
        return self.plausible(value, key, self.angle_unit, "units.angle", bound)

    def plausible(self, value, key: str, unit: str, unit_key: str, bound: float) -> float:
        """``value`` (file unit ``unit``) in SI; beyond ``bound`` (SI) it was written in
        the other unit: refused with a message that suggests it."""
        scale = LENGTH_UNITS.get(unit) or ANGLE_UNITS[unit]
        x = self.number(value, key, scale)
        if abs(x) <= bound * (1 + 1e-9):  # 2 pi written to 12 digits is a turn
            return x
        limit = f"{bound / math.pi:g} pi rad" if unit == "rad" else f"{bound / scale:g} {unit}"
        found = f"{self.where}: {key}: {value:g} {unit} is beyond {limit}"
        if unit not in OTHER_UNIT:
            raise IkcheckError(f"{found}: not a plausible value")
        other, words = OTHER_UNIT[unit]
        field = unit_key.split(".")[1]
        hint = f"if the file gives {words}, say so: units: {{{field}: {other}}}"
        raise IkcheckError(f"{found}; {hint}")

    def fail(self, key: str, expected: str, found=None, found_given: bool = True) -> IkcheckError:
        tail = f", found {_kind(found)}" if found_given else ""
        return IkcheckError(f"{self.where}: {key}: expected {expected}{tail}")

    def mapping(self, value, key: str, allowed: tuple[str, ...], required: tuple[str, ...] = ()):
        if not isinstance(value, dict):
            raise self.fail(key or "top level", "a mapping", value)
        for k in value:
            if not isinstance(k, str) or k not in allowed:
                options = ", ".join(allowed)
                raise IkcheckError(
                    f"{self.where}: {_join(key, str(k))}: unknown key (expected one of {options})"
                )
        for k in required:
            if k not in value:
                what = REQUIRED_EXPECTED.get(k, "a value")
                raise IkcheckError(
                    f"{self.where}: {_join(key, k)}: missing required key (expected {what})"
                )
        return value

    def number(self, value, key: str, scale: float = 1.0) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(key, "a number", value)
        try:
            x = float(value)
        except OverflowError:
            x = math.inf
        if not math.isfinite(x):
            raise self.fail(key, "a finite number", value)
        return x * scale

    def vector(self, value, key: str, size: int, scale: float = 1.0) -> list[float]:
        if not isinstance(value, list) or len(value) != size:
            raise self.fail(key, f"a list of {size} numbers", value)
        return [self.number(v, f"{key}[{i}]", scale) for i, v in enumerate(value)]

    def choice(self, value, key: str, options) -> str:
        if not isinstance(value, str) or value not in options:
            raise self.fail(key, "one of " + ", ".join(options), value)
        return value


def _join(prefix: str, key: str) -> str:
    return f"{prefix}.{key}" if prefix else key


def robot_from_dict(data, where: str = "<robot>") -> Robot:
    """Check a parsed robot file (a dict, file units) and build the SI ``Robot``."""
    ck = _Checker(where)
    ck.mapping(data, "", TOP_KEYS, ("name", "joints"))
    name = data["name"]
    if isinstance(name, bool) or not isinstance(name, (str, int, float)):
        raise ck.fail("name", "a one-line text", name)
    name = str(name).strip()
    if not name or len(name) > MAX_NAME_CHARS or not name.isprintable():
        expected = f"a one-line text of 1 to {MAX_NAME_CHARS} printable characters"
        raise ck.fail("name", expected, name)
    convention = ck.choice(data.get("convention", "dh"), "convention", ("dh", "mdh"))

    units = data.get("units", {})
    ck.mapping(units, "units", ("length", "angle"))
    length_unit = ck.choice(units.get("length", "m"), "units.length", tuple(LENGTH_UNITS))
    angle_unit = ck.choice(units.get("angle", "rad"), "units.angle", tuple(ANGLE_UNITS))
    ls, as_ = LENGTH_UNITS[length_unit], ANGLE_UNITS[angle_unit]
    ck.length_unit, ck.angle_unit = length_unit, angle_unit

    base = _frame(ck, data.get("base"), "base", ls, as_)
    tool = _frame(ck, data.get("tool"), "tool", ls, as_)

    rows = data["joints"]
    if not isinstance(rows, list):
        raise ck.fail("joints", "a list of joints", rows)
    if not rows:
        raise ck.fail("joints", "at least one joint", found_given=False)
    joints = tuple(_joint(ck, row, f"joints[{i}]", ls, as_) for i, row in enumerate(rows))
    return Robot(
        name=name,
        convention=convention,
        joints=joints,
        base=base,
        tool=tool,
        length_unit=length_unit,
        angle_unit=angle_unit,
        source=where,
    )


def _joint(ck: _Checker, row, key: str, ls: float, as_: float) -> Joint:
    ck.mapping(row, key, JOINT_KEYS)
    jtype = ck.choice(row.get("type", "revolute"), f"{key}.type", ("revolute", "prismatic"))
    values = {
        "a": ck.length(row.get("a", 0), f"{key}.a"),
        "alpha": ck.angle(row.get("alpha", 0), f"{key}.alpha"),
        "d": ck.length(row.get("d", 0), f"{key}.d"),
        "theta": ck.angle(row.get("theta", 0), f"{key}.theta"),
    }
    limits = row.get("limits")
    if limits is not None:
        if not isinstance(limits, list) or len(limits) != 2:
            raise ck.fail(f"{key}.limits", "a list of 2 numbers", limits)
        read = ck.angle if jtype == "revolute" else ck.length
        bound = MAX_LIMIT_RAD if jtype == "revolute" else MAX_LENGTH_M
        lo, hi = (read(v, f"{key}.limits[{i}]", bound) for i, v in enumerate(limits))
        if lo > hi:
            found = f"[{limits[0]}, {limits[1]}]"
            raise IkcheckError(f"{ck.where}: {key}.limits: expected lower <= upper, found {found}")
        limits = (lo, hi)
    return Joint(type=jtype, limits=limits, **values)


def _frame(ck: _Checker, value, key: str, ls: float, as_: float) -> np.ndarray:
    """``base``/``tool``: absent, ``{xyz, rpy}``, ``{xyz, quat}`` or a 4x4 matrix. SI (4, 4)."""
    if value is None:
        return np.eye(4)
    if isinstance(value, list):
        if len(value) != 4 or not all(isinstance(r, list) and len(r) == 4 for r in value):
            raise ck.fail(key, "{xyz, rpy} or a 4x4 matrix (4 lists of 4 numbers)", value)
        M = np.array(
            [
                [ck.number(x, f"{key}[{i}][{j}]") for j, x in enumerate(row)]
                for i, row in enumerate(value)
            ]
        )
        (dev,), (last,), (det,) = rigid_defects(M[None])
        if last > RIGID_FILE_TOL:
            raise ck.fail(key, "a rigid transform with last row 0 0 0 1", found_given=False)
        if dev > RIGID_FILE_TOL or det < 0:
            expected = "a rigid transform (rotation part orthonormal with determinant +1)"
            raise ck.fail(key, expected, found_given=False)
        M[:3, 3] = [ck.length(value[i][3], f"{key}[{i}][3]") for i in range(3)]
        M[3] = (0, 0, 0, 1)
        return M
    if not isinstance(value, dict):
        raise ck.fail(key, "{xyz, rpy}, {xyz, quat} or a 4x4 matrix", value)
    ck.mapping(value, key, ("xyz", "rpy", "quat"))
    if "rpy" in value and "quat" in value:
        raise IkcheckError(f"{ck.where}: {key}: give either rpy or quat, not both")
    xyz = _triple(ck, value.get("xyz", [0, 0, 0]), f"{key}.xyz", ck.length)
    if "quat" in value:
        quat = np.array(ck.vector(value["quat"], f"{key}.quat", 4))
        if abs(np.linalg.norm(quat) - 1) > 1e-3:
            raise ck.fail(f"{key}.quat", "a unit quaternion (w, x, y, z)", value["quat"])
        R = quat_to_matrix(quat)
    else:
        R = rpy_to_matrix(_triple(ck, value.get("rpy", [0, 0, 0]), f"{key}.rpy", ck.angle))
    return make_transform(R, np.array(xyz))


def _triple(ck: _Checker, value, key: str, read) -> list[float]:
    """Three lengths or angles (``read`` is ``ck.length`` or ``ck.angle``), SI."""
    if not isinstance(value, list) or len(value) != 3:
        raise ck.fail(key, "a list of 3 numbers", value)
    return [read(v, f"{key}[{i}]") for i, v in enumerate(value)]
