"""URDF (and xacro) -> ``SerialChain``: the chain from the root link to the tip link.

Needs the optional extra ``ikcheck[urdf]`` (urdf-parser-py, the ROS project's own
parser, and xacro), imported only when a URDF is read.

* The tip is the only leaf link below a movable joint, or the link named as
  ``robot.urdf:TIP_LINK``. (Leaves reached through fixed joints only, such as
  ROS-Industrial's ``base`` frame, are not candidates, nor are leaves behind a
  mimic joint, such as a balancer's piston, while another leaf is.)
* Fixed joints fold into the neighbouring transforms; ``revolute``, ``continuous``
  and ``prismatic`` joints become the chain's joints with their origin and axis as
  the URDF has them (the axis through the joint frame's origin, normalized; absent:
  x, as the URDF spec says). ``continuous`` joints have no limits, the others
  keep the URDF's ``lower``/``upper``.
* Refused, each with one line naming the file and the joint or link: not XML, not
  a tree (a loop, a link with two parents, several roots), a joint whose parent or
  child link does not exist, no movable joint, several leaves and no tip, an
  unknown tip, and on the chain: a mimic, floating or planar joint, a non-finite
  number, a zero axis, limits with lower > upper.
* Units are ROS's (REP 103): metres and radians. A length beyond 100 m, an origin
  angle beyond 2 pi or a revolute limit beyond 4 pi (``robot.MAX_*``) was written in
  millimetres or degrees: refused, saying so.
"""

from __future__ import annotations

import contextlib
import io
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..errors import IkcheckError
from .chain import SerialChain
from .kinematics import make_transform, rpy_to_matrix
from .robot import MAX_ANGLE_RAD, MAX_LENGTH_M, MAX_LIMIT_RAD

__all__ = ["URDF_SUFFIXES", "load_urdf_chain", "looks_like_urdf", "split_tip"]

URDF_SUFFIXES = (".urdf", ".xacro")
#: Expanded URDFs of real robots are 10-500 kB (meshes are separate files).
MAX_URDF_BYTES = 20_000_000
MOVABLE = ("revolute", "continuous", "prismatic")
INSTALL_HINT = "pip install 'ikcheck[urdf]'"


def looks_like_urdf(path: Path) -> bool:
    """A ``.urdf`` / ``.xacro`` name, or a file whose first non-blank byte is ``<``."""
    if path.name.lower().endswith(URDF_SUFFIXES):
        return True
    try:
        with path.open("rb") as fh:
            head = fh.read(256).lstrip()
    except OSError:
        return False
    return head.startswith(b"<")


def split_tip(text: str) -> tuple[str, str | None]:
    """``"path/robot.urdf:TIP"`` -> ``("path/robot.urdf", "TIP")``; else ``(text, None)``."""
    path, sep, tip = text.rpartition(":")
    if sep and path.lower().endswith(URDF_SUFFIXES) and tip and "/" not in tip:
        return path, tip
    return text, None


def _urdf_module(where: str):
    try:
        from urdf_parser_py import urdf as urdf_module
        from urdf_parser_py.xml_reflection import core
    except ImportError:
        raise IkcheckError(
            f"{where}: reading a URDF needs the urdf extra: {INSTALL_HINT}"
        ) from None
    return urdf_module, core


def _read(path: Path, where: str) -> str:
    try:
        with path.open("rb") as fh:
            raw = fh.read(MAX_URDF_BYTES + 1)
    except OSError as exc:
        raise IkcheckError(f"{where}: cannot read: {exc.strerror or exc}") from None
    if len(raw) > MAX_URDF_BYTES:
        raise IkcheckError(f"{where}: file is over {MAX_URDF_BYTES} bytes: not a URDF")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        raise IkcheckError(f"{where}: not a text file (expected UTF-8 XML)") from None


def _expand_xacro(path: Path, where: str, args: dict[str, str]) -> str:
    """The URDF text a ``.xacro`` file expands to with ``name:=value`` ``args``."""
    try:
        import xacro
    except ImportError:
        raise IkcheckError(
            f"{where}: expanding xacro needs the urdf extra: {INSTALL_HINT}"
        ) from None
    # xacro prints its own diagnostics; the one-line message below says what failed.
    with contextlib.redirect_stderr(io.StringIO()), contextlib.redirect_stdout(io.StringIO()):
        try:
            doc = xacro.process_file(str(path), mappings=dict(args))
        except Exception as exc:  # xacro raises many kinds (XacroException, NameError, ...)
            msg = " ".join(str(exc).split()) or type(exc).__name__
            raise IkcheckError(f"{where}: xacro expansion failed: {msg}") from None
    return doc.toxml()


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _parse(text: str, where: str):
    """The urdf_parser_py ``URDF`` object of ``text``; every failure one IkcheckError."""
    urdf_module, core = _urdf_module(where)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise IkcheckError(f"{where}: not XML ({_one_line(exc)}): expected a URDF") from None
    if root.tag != "robot":
        raise IkcheckError(f"{where}: top element is <{root.tag}>: expected <robot> (a URDF)")
    # The parser reports unknown tags through a module-level hook that prints; those
    # are harmless for kinematics (sensors, gazebo, ros2_control), so they are dropped.
    saved = core.on_error
    core.on_error = lambda message: None
    try:
        return urdf_module.URDF.from_xml(root, core.Path("robot", tree=ET.ElementTree(root)))
    except Exception as exc:  # the parser's ParseError, ValueError from float(), ...
        raise IkcheckError(f"{where}: not a valid URDF: {_one_line(exc)}") from None
    finally:
        core.on_error = saved


def load_urdf_chain(
    path: Path, tip: str | None = None, xacro_args: dict[str, str] | None = None
) -> SerialChain:
    """The serial chain of the URDF (or xacro) file ``path`` up to ``tip`` (a link name).

    Raises ``IkcheckError`` (one line) for every refusal in the module docstring.
    """
    where = str(path)
    if path.name.lower().endswith(".xacro"):
        _urdf_module(where)  # the extra's message before xacro's
        text = _expand_xacro(path, where, xacro_args or {})
    else:
        text = _read(path, where)
    model = _parse(text, where)
    return _chain(model, where, tip)


# ---------------------------------------------------------------- the tree


def _tree(model, where: str):
    """(links, joint of each child link, joints of each parent link, root)."""
    links = set()
    for link in model.links:
        if link.name in links:
            raise IkcheckError(
                f"{where}: link {link.name!r} is defined twice: expected unique names"
            )
        links.add(link.name)
    if not links:
        raise IkcheckError(f"{where}: no <link>: expected a robot of links and joints")
    parent_joint: dict[str, object] = {}
    children: dict[str, list] = {name: [] for name in links}
    for joint in model.joints:
        for role in ("parent", "child"):
            name = getattr(joint, role)
            if name not in links:
                raise IkcheckError(
                    f"{where}: joint {joint.name!r}: {role} link {name!r} does not exist"
                    f" (expected one of the {len(links)} links)"
                )
        if joint.child in parent_joint:
            other = parent_joint[joint.child].name
            raise IkcheckError(
                f"{where}: link {joint.child!r} is the child of joints {other!r} and"
                f" {joint.name!r}: expected a tree (no loops)"
            )
        parent_joint[joint.child] = joint
        children[joint.parent].append(joint)
    roots = sorted(links - set(parent_joint))
    if not roots:
        raise IkcheckError(
            f"{where}: every link has a parent: the joints form a loop (expected a tree)"
        )
    if len(roots) > 1:
        raise IkcheckError(f"{where}: several root links ({', '.join(roots)}): expected one tree")
    seen, todo = {roots[0]}, [roots[0]]
    while todo:
        for joint in children[todo.pop()]:
            seen.add(joint.child)
            todo.append(joint.child)
    if seen != links:
        lost = ", ".join(sorted(links - seen))
        raise IkcheckError(
            f"{where}: links {lost} do not hang from root {roots[0]!r}: the joints form a loop"
            " (expected a tree)"
        )
    return links, parent_joint, children, roots[0]


def _path(parent_joint: dict, link: str) -> list:
    """Joints from the root to ``link``, root first."""
    path = []
    while link in parent_joint:
        path.append(parent_joint[link])
        link = path[-1].parent
    return path[::-1]


def _pick_tip(model, where: str, tip: str | None):
    links, parent_joint, children, root = _tree(model, where)

    def movable(link: str) -> bool:
        return any(j.type in MOVABLE for j in _path(parent_joint, link))

    if tip is not None:
        if tip not in links:
            leaves = ", ".join(sorted(n for n in links if not children[n])) or "none"
            raise IkcheckError(f"{where}: tip link {tip!r} does not exist (leaf links: {leaves})")
        if not movable(tip):
            raise IkcheckError(
                f"{where}: no movable joint between root {root!r} and tip {tip!r}:"
                " expected at least one revolute, continuous or prismatic joint"
            )
        return _path(parent_joint, tip), tip
    leaves = sorted(n for n in links if not children[n] and movable(n))
    # A leaf behind a mimic joint (a balancer's piston, a gripper's finger) can never be
    # the tip (the chain would be refused), so it does not make the choice ambiguous.
    independent = [n for n in leaves if not any(j.mimic for j in _path(parent_joint, n))]
    leaves = independent or leaves
    if not leaves:
        raise IkcheckError(
            f"{where}: no movable joint: expected at least one revolute, continuous or"
            " prismatic joint"
        )
    if len(leaves) > 1:
        raise IkcheckError(
            f"{where}: several leaf links ({', '.join(leaves)}): name the tip as {where}:TIP_LINK"
        )
    return _path(parent_joint, leaves[0]), leaves[0]


# ---------------------------------------------------------------- the chain


def _numbers(values, where: str, what: str, size: int) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.shape != (size,) or not np.all(np.isfinite(arr)):
        shown = " ".join(f"{v:g}" for v in arr.ravel())
        raise IkcheckError(f"{where}: {what}: expected {size} finite numbers, found {shown}")
    return arr


def _origin(joint, where: str) -> np.ndarray:
    """The joint's ``<origin>`` as (4, 4): ``T = Trans(xyz) Rz(y) Ry(p) Rx(r)``."""
    o = joint.origin
    xyz = [0.0, 0.0, 0.0] if o is None or o.xyz is None else o.xyz
    rpy = [0.0, 0.0, 0.0] if o is None or o.rpy is None else o.rpy
    at = f"joint {joint.name!r} origin"
    xyz = _plausible(_numbers(xyz, where, f"{at} xyz", 3), where, f"{at} xyz", "m")
    rpy = _plausible(_numbers(rpy, where, f"{at} rpy", 3), where, f"{at} rpy", "rad")
    return make_transform(rpy_to_matrix(rpy), xyz)


#: (bound, words of the SI unit, the other unit) of `_plausible`, by kind of value.
_PLAUSIBLE = {
    "m": (MAX_LENGTH_M, "100 m", "metres", "millimetres"),
    "rad": (MAX_ANGLE_RAD, "2 pi rad", "radians", "degrees"),
    "limit": (MAX_LIMIT_RAD, "4 pi rad", "radians", "degrees"),
}


def _plausible(values: np.ndarray, where: str, what: str, kind: str) -> np.ndarray:
    """``values`` unchanged, or refused when one is beyond what ``kind`` can be in ROS's
    units (a URDF written in mm or degrees)."""
    bound, text, unit, other = _PLAUSIBLE[kind]
    bad = np.abs(values) > bound * (1 + 1e-9)  # 2 pi written to 12 digits is a turn
    if bad.any():
        raise IkcheckError(
            f"{where}: {what}: {values[bad][0]:g} is beyond {text}: a URDF gives {unit}"
            f" (ROS REP 103); was it written in {other}?"
        )
    return values


def _axis(joint, where: str) -> np.ndarray:
    axis = _numbers(
        [1.0, 0.0, 0.0] if joint.axis is None else joint.axis,
        where,
        f"joint {joint.name!r} axis",
        3,
    )
    norm = float(np.linalg.norm(axis))
    if norm < 1e-9:
        raise IkcheckError(f"{where}: joint {joint.name!r} axis is zero: expected a direction")
    return axis / norm


def _limits(joint, where: str) -> tuple[float, float] | None:
    if joint.type == "continuous" or joint.limit is None:
        return None
    lo, hi = joint.limit.lower, joint.limit.upper
    lo = 0.0 if lo is None else lo
    hi = 0.0 if hi is None else hi
    what = f"joint {joint.name!r} limit lower/upper"
    kind = "m" if joint.type == "prismatic" else "limit"
    _plausible(_numbers([lo, hi], where, what, 2), where, what, kind)
    if lo > hi:
        raise IkcheckError(
            f"{where}: joint {joint.name!r} limit: expected lower <= upper, found {lo:g} > {hi:g}"
        )
    return (float(lo), float(hi))


def _chain(model, where: str, tip: str | None) -> SerialChain:
    path, tip = _pick_tip(model, where, tip)
    anchor, pending = np.eye(4), np.eye(4)
    origins, axes, prismatic, limits, names = [], [], [], [], []
    for joint in path:
        if joint.type == "fixed":
            if origins:
                pending = pending @ _origin(joint, where)
            else:
                anchor = anchor @ _origin(joint, where)
            continue
        if joint.type not in MOVABLE:
            raise IkcheckError(
                f"{where}: joint {joint.name!r} is {joint.type}: expected revolute,"
                " continuous, prismatic or fixed joints between root and tip"
            )
        if joint.mimic is not None:
            raise IkcheckError(
                f"{where}: joint {joint.name!r} mimics joint {joint.mimic.joint!r}:"
                " mimic joints are not supported (expected independent joints)"
            )
        origins.append(pending @ _origin(joint, where))
        pending = np.eye(4)
        axes.append(_axis(joint, where))
        prismatic.append(joint.type == "prismatic")
        limits.append(_limits(joint, where))
        names.append(joint.name)
    origins.append(pending)
    # The name titles tables: printable, one line, at most 200 characters (robot files').
    name = "".join(c for c in (model.name or "") if c.isprintable()).strip()
    return SerialChain(
        name=(name or Path(where).stem or "robot")[:200],
        anchor=anchor,
        origins=np.array(origins),
        axes=np.array(axes),
        prismatic=np.array(prismatic),
        limits=tuple(limits),
        joint_names=tuple(names),
        tool=np.eye(4),
        source=where,
        length_unit="m",
        angle_unit="rad",
    )
