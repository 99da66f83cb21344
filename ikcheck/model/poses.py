"""Pose inputs of docs/commands.md: command-line forms and pose files, and a writer.

A pose is the TCP frame in the world frame. Users give it in the robot file's
units; everything returned here is SI, shape (N, 4, 4):

* ``--matrix M11 ... M44``: 16 numbers, row-major; the translation column in the
  file's length unit.
* ``--xyz X Y Z`` (length unit) with ``--quat W X Y Z`` (unit quaternion) or
  ``--rpy R P Y`` (angle unit, ``R = Rz(yaw) Ry(pitch) Rx(roll)``).
* ``--poses FILE``: a YAML or JSON list of ``{matrix: [[...4 rows...]]}``,
  ``{xyz: [...], quat: [...]}`` or ``{xyz: [...], rpy: [...]}``; or a CSV file
  whose header is ``x,y,z,qw,qx,qy,qz`` or ``x,y,z,roll,pitch,yaw``.

Checks: a quaternion is normalized, but one whose norm is off 1 by more than
``QUAT_NORM_TOL`` is refused; a matrix's rotation part must be orthonormal to
``POSE_ORTHONORMAL_TOL`` with determinant +1 (it is then projected onto the
nearest rotation, so the solver sees an exact rigid transform) and its last row
must be 0 0 0 1. Every failure is an ``IkcheckError`` naming the file (or
option), the entry (``poses[3].quat``, ``line 5``) and what was expected.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from ..errors import IkcheckError
from ..texts import printable
from ..tolerances import POSE_ORTHONORMAL_TOL, QUAT_NORM_TOL
from .kinematics import nearest_rotation, quat_to_matrix, rigid_defects, rpy_to_matrix
from .robot import Robot, _Checker, _SafeNoAliasLoader, parse_yaml

__all__ = ["MAX_POSE_FILE_BYTES", "pose_from_options", "poses_from_file", "poses_to_yaml"]

#: A pose file larger than this is refused before parsing: 20 MB holds about
#: 65,000 poses in the matrix form of ``poses_to_yaml``, more than any test set
#: needs. It bounds memory and time: JSON and CSV of that size read in about a
#: second, YAML (pure-Python parser, ~2.5 s/MB) in under a minute.
MAX_POSE_FILE_BYTES = 20_000_000

#: The two CSV layouts: column names -> the orientation form they carry.
CSV_HEADERS = {
    ("x", "y", "z", "qw", "qx", "qy", "qz"): "quat",
    ("x", "y", "z", "roll", "pitch", "yaw"): "rpy",
}
POSE_KEYS = ("matrix", "xyz", "quat", "rpy")
#: The pose forms, for the "no pose given" message.
POSE_FORMS_HELP = (
    "--matrix M11 ... M44, --xyz X Y Z with --quat W X Y Z or --rpy R P Y, or --poses FILE"
)
_FORMS = (
    "{matrix: [[4 rows of 4]]}, {xyz: [x, y, z], quat: [w, x, y, z]}"
    " or {xyz: [x, y, z], rpy: [r, p, y]}"
)
_LAYOUTS = " or ".join(",".join(h) for h in CSV_HEADERS)
_ORIENTATION_SIZE = {"quat": 4, "rpy": 3}


class _PoseLoader(_SafeNoAliasLoader):
    """Safe YAML: no aliases, bounded depth, ``1e-3`` read as a number (robot.py)."""

    file_kind = "a pose file"


# ---------------------------------------------------------------- assembling poses


class _Batch:
    """Poses of one input, collected entry by entry (file units), converted in one go.

    Each entry is a matrix (16 numbers, row-major), or a position (3) followed by
    a quaternion (4) or rpy (3). ``place(label, part)`` names a part of an entry
    in messages: ``poses[3].quat``, ``line 5 (quat)``, ``--quat``.
    """

    def __init__(self, where: str, place: Callable[[str, str], str]):
        self.where = where
        self.place = place
        self.labels: list[str] = []
        self.kinds: list[str] = []  # "matrix" | "quat" | "rpy"
        self.values: list[list[float]] | np.ndarray = []  # or (N, size) for one kind

    def add(self, label: str, kind: str, values: list[float]) -> None:
        self.labels.append(label)
        self.kinds.append(kind)
        self.values.append(values)

    def fail(self, i: int, part: str, expected: str) -> IkcheckError:
        prefix = f"{self.where}: " if self.where else ""
        return IkcheckError(f"{prefix}{self.place(self.labels[i], part)}: expected {expected}")

    def transforms(self, robot: Robot) -> np.ndarray:
        """The SI poses, shape (N, 4, 4), N >= 1."""
        n = len(self.kinds)
        if n == 0:
            raise IkcheckError(f"{self.where}: no poses: expected at least one pose")
        kinds = np.array(self.kinds)
        T = np.zeros((n, 4, 4))
        T[:, 3, 3] = 1.0
        for kind, size in (("matrix", 16), ("quat", 7), ("rpy", 6)):
            idx = np.flatnonzero(kinds == kind)
            if idx.size == 0:
                continue
            if isinstance(self.values, np.ndarray):  # one form, read in bulk (CSV)
                v = self.values[idx]
            else:
                v = np.array([self.values[i] for i in idx], dtype=float).reshape(idx.size, size)
            parts = [(kind, slice(None))]
            if kind != "matrix":
                parts = [("xyz", slice(0, 3)), (kind, slice(3, None))]
            for part, cols in parts:
                bad = ~np.isfinite(v[:, cols]).all(axis=1)
                if bad.any():
                    raise self.fail(int(idx[np.argmax(bad)]), part, "finite numbers")
            if kind == "matrix":
                R, p = self._matrix_rotations(idx, v.reshape(-1, 4, 4))
            elif kind == "quat":
                R, p = self._quat_rotations(idx, v[:, 3:]), v[:, :3]
            else:
                R, p = rpy_to_matrix(v[:, 3:] * robot.angle_scale), v[:, :3]
            T[idx, :3, :3] = R
            T[idx, :3, 3] = p * robot.length_scale
        return T

    def _quat_rotations(self, idx: np.ndarray, quat: np.ndarray) -> np.ndarray:
        norm = np.linalg.norm(quat, axis=1)
        off = np.abs(norm - 1.0)
        if (off > QUAT_NORM_TOL).any():
            k = int(np.argmax(off))
            raise self.fail(
                int(idx[k]),
                "quat",
                f"a unit quaternion (w, x, y, z), norm within {QUAT_NORM_TOL:g} of 1,"
                f" found norm {norm[k]:.6g}",
            )
        return quat_to_matrix(quat)

    def _matrix_rotations(self, idx: np.ndarray, M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        dev, last, det = rigid_defects(M)
        if (last > POSE_ORTHONORMAL_TOL).any():
            k = int(np.argmax(last))
            row = " ".join(f"{x:g}" for x in M[k, 3])
            raise self.fail(int(idx[k]), "matrix", f"last row 0 0 0 1, found {row}")
        R = M[:, :3, :3]
        bad = (dev > POSE_ORTHONORMAL_TOL) | (det <= 0)
        if bad.any():
            k = int(np.argmax(bad))
            found = f"R R^T off identity by {dev[k]:.3g}"
            if det[k] <= 0:
                found = f"determinant {det[k]:.6g}"
            raise self.fail(
                int(idx[k]),
                "matrix",
                f"a rotation part orthonormal to {POSE_ORTHONORMAL_TOL:g} with determinant +1,"
                f" found {found}",
            )
        # Within the tolerance above the input is a rotation up to rounding, and the
        # solver and the FK error need an exact one.
        return nearest_rotation(R), M[:, :3, 3]


# ---------------------------------------------------------------- command-line forms


def pose_from_options(
    robot: Robot,
    *,
    matrix: Sequence[float] | None = None,
    xyz: Sequence[float] | None = None,
    quat: Sequence[float] | None = None,
    rpy: Sequence[float] | None = None,
) -> np.ndarray:
    """The pose given on the command line, in the robot file's units -> SI.

    Parameters
    ----------
    robot : Robot
        Gives the units (``length_scale``, ``angle_scale``).
    matrix : 16 numbers, row-major (translation in the length unit), or None
    xyz : 3 numbers (length unit), with exactly one of
    quat : 4 numbers ``(w, x, y, z)``, normalized (norm within 1e-3 of 1), or
    rpy : 3 numbers (angle unit), ``R = Rz(yaw) Ry(pitch) Rx(roll)``

    Returns
    -------
    T : array, shape (1, 4, 4), SI

    Raises ``IkcheckError`` (message starting with the option, ``--quat: ...``)
    for no pose, two forms at once, wrong counts, non-finite numbers, a
    non-unit quaternion or a non-rigid matrix.
    """
    options = (("--matrix", matrix), ("--xyz", xyz), ("--quat", quat), ("--rpy", rpy))
    given = [name for name, v in options if v is not None]
    if not given:
        raise IkcheckError(f"no pose given: use {POSE_FORMS_HELP}")
    batch = _Batch("", lambda _label, part: f"--{part}")
    if matrix is not None:
        if len(given) > 1:
            raise IkcheckError(f"--matrix is a whole pose: give it alone, not with {given[1]}")
        batch.add("", "matrix", _count(matrix, 16, "--matrix"))
    elif quat is not None and rpy is not None:
        raise IkcheckError("give one orientation: --quat or --rpy, not both")
    elif xyz is None or (quat is None and rpy is None):
        raise IkcheckError(
            "a pose by position needs both --xyz X Y Z and --quat W X Y Z or --rpy R P Y"
        )
    else:
        kind, orient = ("quat", quat) if quat is not None else ("rpy", rpy)
        values = _count(xyz, 3, "--xyz") + _count(orient, _ORIENTATION_SIZE[kind], f"--{kind}")
        batch.add("", kind, values)
    return batch.transforms(robot)


def _count(values: Sequence[float], size: int, option: str) -> list[float]:
    values = [float(v) for v in values]
    if len(values) != size:
        raise IkcheckError(f"{option}: expected {size} numbers, found {len(values)}")
    return values


# ---------------------------------------------------------------- files


def poses_from_file(robot: Robot, path: str | Path) -> np.ndarray:
    """Every pose of a pose file, in the robot file's units -> SI.

    The format follows the extension: ``.json`` JSON, ``.csv`` CSV, anything
    else YAML (which also reads JSON); a file with another extension whose
    first line is a CSV header is read as CSV.

    Parameters
    ----------
    robot : Robot
        Gives the units.
    path : str or Path

    Returns
    -------
    T : array, shape (N, 4, 4), SI, N >= 1

    Raises ``IkcheckError`` naming the file, the entry and what was expected.
    """
    where = str(path)
    text = _read_text(Path(path), where)
    suffix = Path(path).suffix.lower()
    if text.strip() == "":
        raise IkcheckError(f"{where}: empty file: expected a list of poses")
    if suffix == ".csv" or (suffix not in (".json", ".yaml", ".yml") and _looks_like_csv(text)):
        return _csv_batch(text, where).transforms(robot)
    data = _parse_json(text, where) if suffix == ".json" else _parse_yaml(text, where)
    return _entries_batch(data, where).transforms(robot)


def _read_text(path: Path, where: str) -> str:
    try:
        with path.open("rb") as fh:  # at most one byte past the limit: bounded memory
            raw = fh.read(MAX_POSE_FILE_BYTES + 1)
        if len(raw) > MAX_POSE_FILE_BYTES:
            raise IkcheckError(
                f"{where}: file is over {MAX_POSE_FILE_BYTES} bytes: not a pose file"
            )
        # utf-8-sig: spreadsheet programs often start a CSV with a byte-order mark.
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise IkcheckError(f"{where}: not a text file (expected UTF-8 YAML, JSON or CSV)") from None
    except OSError as exc:
        raise IkcheckError(f"{where}: cannot read: {exc.strerror or exc}") from None


def _looks_like_csv(text: str) -> bool:
    lines = (ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#"))
    first = next(lines, "")
    return tuple(c.strip().lower() for c in first.split(",")) in CSV_HEADERS


def _parse_yaml(text: str, where: str):
    return parse_yaml(text, where, _PoseLoader)


def _parse_json(text: str, where: str):
    try:
        # NaN/Infinity parse to floats here and are refused, with their key path, below.
        return json.loads(text)
    except RecursionError:
        raise IkcheckError(f"{where}: nesting too deep: not a pose file") from None
    except json.JSONDecodeError as exc:
        at = f"line {exc.lineno}, column {exc.colno}"
        raise IkcheckError(f"{where}: not valid JSON at {at}: {exc.msg}") from None
    except ValueError:  # an integer of thousands of digits
        raise IkcheckError(f"{where}: not valid JSON: a number too large to read") from None


def _entries_batch(data, where: str) -> _Batch:
    """A parsed YAML/JSON pose list -> a ``_Batch``; checks keys, types and counts."""
    ck = _Checker(where)
    if not isinstance(data, list):
        raise ck.fail("top level", f"a list of poses, each {_FORMS}", data)
    batch = _Batch(where, lambda label, part: f"{label}.{part}")
    for i, entry in enumerate(data):
        key = f"poses[{i}]"
        ck.mapping(entry, key, POSE_KEYS)
        if "matrix" in entry:
            extra = [k for k in ("xyz", "quat", "rpy") if k in entry]
            if extra:
                raise IkcheckError(
                    f"{where}: {key}: give either matrix or xyz with quat/rpy,"
                    f" not matrix and {extra[0]}"
                )
            rows = entry["matrix"]
            if not isinstance(rows, list) or len(rows) != 4:
                raise ck.fail(f"{key}.matrix", "a 4x4 matrix (a list of 4 rows of 4 numbers)", rows)
            values = []
            for r, row in enumerate(rows):
                values += ck.vector(row, f"{key}.matrix[{r}]", 4)
            batch.add(key, "matrix", values)
            continue
        orient = [k for k in ("quat", "rpy") if k in entry]
        if "xyz" not in entry or len(orient) != 1:
            problem = "quat and rpy together" if len(orient) == 2 else "incomplete"
            raise IkcheckError(f"{where}: {key}: expected one of {_FORMS}, found {problem}")
        kind = orient[0]
        values = ck.vector(entry["xyz"], f"{key}.xyz", 3) + ck.vector(
            entry[kind], f"{key}.{kind}", _ORIENTATION_SIZE[kind]
        )
        batch.add(key, kind, values)
    return batch


def _csv_batch(text: str, where: str) -> _Batch:
    """A CSV pose file -> a ``_Batch``. Blank lines and ``#`` comment lines are skipped.

    The header names the columns (either layout of ``CSV_HEADERS``, any order,
    case and spaces ignored); each further line is one pose. The common file is read in
    bulk (``_csv_plain``); anything else, and every file that has a fault, cell by cell
    (``_csv_cells``), which names the fault.
    """
    batch = _csv_plain(text, where)
    return batch if batch is not None else _csv_cells(text, where)


def _csv_skipped(cells: list[str]) -> bool:
    """A blank line (every cell empty or spaces) or a ``#`` comment line."""
    return all(c.strip() == "" for c in cells) or cells[0].lstrip().startswith("#")


def _csv_layout(cells: list[str]) -> tuple[tuple[str, ...], str, list[int]] | None:
    """The header's layout, its pose form and the file column of each canonical column."""
    names = [c.strip().lower() for c in cells]
    for layout, form in CSV_HEADERS.items():
        if sorted(names) == sorted(layout):
            return layout, form, [names.index(c) for c in layout]
    return None


def _csv_plain(text: str, where: str) -> _Batch | None:
    """The common CSV file, read in bulk: no quotes, lines ending in ``\n`` or ``\r\n``, a
    header (after blank or comment lines, if any), then only lines of as many finite numbers
    as the header has names (a last line end allowed). None for any other file.

    The same ``_Batch`` as ``_csv_cells`` gives for such a file, labels included
    (``tests/test_poses.py`` compares the two on generated files); about twice as fast:
    what is left is one ``float`` per cell.
    """
    if '"' in text or "\0" in text:
        return None
    if "\r" in text:
        text = text.replace("\r\n", "\n")
        if "\r" in text:  # csv would end a line there too
            return None
    top = text.split("\n", 64)[:64]  # the header is near the top, or cell by cell
    first = next((i for i, line in enumerate(top) if not _csv_skipped(line.split(","))), None)
    if first is None:
        return None
    found = _csv_layout(top[first].split(","))
    body = text[sum(len(line) + 1 for line in top[: first + 1]) :].removesuffix("\n")
    if found is None or not body or "#" in body or "\n\n" in body:
        return None  # a comment or blank line among the poses: cell by cell
    layout, kind, order = found
    raw = np.frombuffer(body.encode(), dtype=np.uint8)  # "," and "\n" are never in a UTF-8 tail
    ends = np.flatnonzero(raw == ord("\n"))
    count = ends.size + 1
    before = np.searchsorted(np.flatnonzero(raw == ord(",")), ends)  # commas before each end
    if (np.diff(before, prepend=0, append=body.count(",")) != len(layout) - 1).any():
        return None
    try:
        values = np.array(list(map(float, body.replace("\n", ",").split(","))), dtype=float)
    except ValueError:
        return None
    values = values.reshape(count, len(layout))
    if not np.isfinite(values).all():
        return None
    batch = _Batch(where, lambda label, part: f"{label} ({part})")
    batch.labels = [f"line {n}" for n in range(first + 2, first + 2 + count)]
    batch.kinds = [kind] * count
    batch.values = values[:, order]
    return batch


def _csv_cells(text: str, where: str) -> _Batch:
    """``_csv_batch`` through the csv module, cell by cell: any file, every fault named."""
    batch = _Batch(where, lambda label, part: f"{label} ({part})")
    header: tuple[str, ...] | None = None
    order: list[int] = []  # file column of each canonical column
    kind = ""
    # newline="": lines end at \n, \r\n or a lone \r, as csv expects of a file
    reader = csv.reader(io.StringIO(text, newline=""))
    for cells in _csv_rows(reader, where):
        line = reader.line_num
        if _csv_skipped(cells):
            continue
        if header is None:
            found = _csv_layout(cells)
            if found is None:
                shown = ",".join(cells)
                shown = printable(shown if len(shown) <= 60 else shown[:57] + "...")
                raise IkcheckError(
                    f"{where}: line {line}: expected the header {_LAYOUTS}, found '{shown}'"
                )
            header, kind, order = found
            continue
        if len(cells) != len(header):
            raise IkcheckError(
                f"{where}: line {line}: expected {len(header)} values ({','.join(header)}),"
                f" found {len(cells)}"
            )
        try:  # the common case in one pass; a bad cell is then named by _csv_number
            values = [float(cells[col]) for col in order]
            plain = all(map(math.isfinite, values))
        except ValueError:
            plain = False
        if not plain:
            values = [_csv_number(cells[c], where, line, name) for name, c in zip(header, order)]
        batch.add(f"line {line}", kind, values)
    if header is None:
        raise IkcheckError(f"{where}: no header: expected a line {_LAYOUTS}")
    return batch


def _csv_rows(reader, where: str):
    """The rows of ``reader``, a fault of the csv module worded with its line."""
    while True:
        try:
            yield next(reader)
        except StopIteration:
            return
        except csv.Error as exc:  # e.g. a cell over csv's field size limit
            raise IkcheckError(f"{where}: line {reader.line_num}: not CSV: {exc}") from None


def _csv_number(cell: str, where: str, line: int, column: str) -> float:
    text = cell.strip()
    shown = printable(text if len(text) <= 30 else text[:27] + "...")
    try:
        x = float(text)
    except ValueError:
        x = None
    if x is None or not np.isfinite(x):
        expected = "a number" if x is None else "a finite number"
        raise IkcheckError(
            f"{where}: line {line}, column {column}: expected {expected}, found '{shown}'"
        )
    return x


# ---------------------------------------------------------------- writer


def poses_to_yaml(robot: Robot, T: np.ndarray, comments: Sequence[str] | None = None) -> str:
    """A pose file (YAML, matrix form, the robot file's units) that ``poses_from_file`` reads back.

    Parameters
    ----------
    robot : Robot
        Gives the units: the translation column is written in its length unit.
    T : array, shape (N, 4, 4) or (4, 4), SI
        Must be finite.
    comments : sequence of N str, optional
        A comment written above each pose (``# ...``; may span lines), e.g. why
        it failed. Empty strings write no comment.

    Returns
    -------
    text : str
        Numbers written with ``repr`` (shortest round-trip form), so the poses
        read back to rounding (~1e-16; the reader re-projects the rotation).
    """
    T = np.asarray(T, dtype=float).reshape(-1, 4, 4)
    if not np.isfinite(T).all():
        raise IkcheckError("poses_to_yaml: poses must be finite")
    if comments is not None and len(comments) != len(T):
        raise IkcheckError(f"poses_to_yaml: {len(comments)} comments for {len(T)} poses")
    M = T.copy()
    M[:, :3, 3] /= robot.length_scale
    out = [f"# ikcheck pose file for {robot.name}: matrix form, translation in {robot.length_unit}"]
    for i, pose in enumerate(M):
        note = comments[i] if comments is not None else ""
        out.extend(f"# {ln}".rstrip() for ln in str(note).splitlines())
        rows = ["[" + ", ".join(repr(float(x)) for x in row) + "]" for row in pose]
        out.append(f"- matrix:\n    - {rows[0]}\n    - {rows[1]}\n    - {rows[2]}\n    - {rows[3]}")
    return "\n".join(out) + "\n"
