"""A submission's files read as data: no link followed, nothing but regular files opened.

A submission is untrusted input inside the graded folder. The grader reads it twice, to
hash it (the cache key) and to copy it (the tested code's private copy), and runs
unconfined while doing so: whatever it reads ends up where the tested code can see it.
So reading must never leave the submission nor block:

- `scan` walks a submission folder without following links and sorts what it finds
  into regular files and *refused* entries (`Refused`: a symbolic link, a FIFO, a
  socket, a device), with a bound on their number and total size;
- `open_regular` opens one file of it component by component with ``O_NOFOLLOW`` (a
  link swapped in after the scan is refused too) and ``O_NONBLOCK`` (a FIFO never
  blocks), and checks on the open descriptor that it is a regular file;
- `files_digest` and `copy_into` read only through `open_regular`.

A symbolic link is refused even when it points inside the submission: it is a new kind
of entry, refused until someone decides it is safe (docs/sandbox.md, "The trusted side").
"""

from __future__ import annotations

import hashlib
import os
import stat
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from ..texts import from_file_name

__all__ = [
    "MAX_SUBMISSION_BYTES",
    "MAX_SUBMISSION_ENTRIES",
    "NOT_GRADED",
    "Refused",
    "copy_into",
    "entry_kind",
    "files_digest",
    "ignored",
    "never_run",
    "open_regular",
    "refusal_message",
    "scan",
]

#: Bytes a submission's files may hold in all: a real one is a few kB; a huge (or sparse)
#: file would take the grader minutes to hash and fill the temporary folder when copied.
MAX_SUBMISSION_BYTES = 64 << 20
#: Entries (files and folders) a submission may hold.
MAX_SUBMISSION_ENTRIES = 10_000
#: How the error of a submission that was never run begins (`never_run`).
NOT_GRADED = "not graded: "
#: Read files in blocks of this many bytes (keeps memory flat).
_BLOCK = 1 << 20
_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_DIR_FLAGS = os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) | _NOFOLLOW | getattr(os, "O_CLOEXEC", 0)
_FILE_FLAGS = (
    os.O_RDONLY
    | _NOFOLLOW
    | getattr(os, "O_NONBLOCK", 0)
    | getattr(os, "O_NOCTTY", 0)
    | getattr(os, "O_CLOEXEC", 0)
)


@dataclass(frozen=True)
class Refused:
    """An entry of a submission that is not read: ``path`` relative to the submission
    (POSIX form; "." for the submission itself), ``kind`` in words."""

    path: str
    kind: str


def entry_kind(mode: int) -> str | None:
    """None for a regular file or a folder, else what the entry is, in words (from an
    ``lstat`` mode: a link is a link, wherever it points)."""
    if stat.S_ISREG(mode) or stat.S_ISDIR(mode):
        return None
    if stat.S_ISLNK(mode):
        return "symbolic link"
    if stat.S_ISFIFO(mode):
        return "FIFO"
    if stat.S_ISSOCK(mode):
        return "socket"
    if stat.S_ISCHR(mode):
        return "character device"
    if stat.S_ISBLK(mode):
        return "block device"
    return "special file"


def ignored(name: str) -> bool:
    """Names that are not part of a submission: hidden files, bytecode caches."""
    return name.startswith(".") or name == "__pycache__" or name.endswith((".pyc", ".pyo"))


def scan(folder: Path) -> tuple[list[Path], list[Refused], str]:
    """The regular files under ``folder`` (sorted), the entries refused, and a problem
    ("" if none: too many entries, too many bytes, a folder that cannot be listed).

    Nothing is followed: a link (to a file, a folder, or nowhere) is refused as a link.
    `ignored` names are left out without a look at what they are.
    """
    files: list[Path] = []
    refused: list[Refused] = []
    total = entries = 0
    todo = [folder]
    while todo:
        current = todo.pop()
        try:
            with os.scandir(current) as it:
                found = sorted(it, key=lambda e: e.name)
        except OSError as exc:
            return [], refused, f"cannot list {_rel(folder, current)}: {exc.strerror or exc}"
        for entry in found:
            if ignored(entry.name):
                continue
            entries += 1
            if entries > MAX_SUBMISSION_ENTRIES:
                return [], refused, f"more than {MAX_SUBMISSION_ENTRIES} files and folders"
            try:
                info = entry.stat(follow_symlinks=False)
            except OSError as exc:
                refused.append(Refused(_rel(folder, entry.path), exc.strerror or "unreadable"))
                continue
            kind = entry_kind(info.st_mode)
            if kind is not None:
                refused.append(Refused(_rel(folder, entry.path), kind))
            elif stat.S_ISDIR(info.st_mode):
                todo.append(Path(entry.path))
            else:
                total += info.st_size
                if total > MAX_SUBMISSION_BYTES:
                    return [], refused, f"its files hold more than {MAX_SUBMISSION_BYTES >> 20} MB"
                files.append(Path(entry.path))
    return sorted(files), sorted(refused, key=lambda r: r.path), ""


def _rel(folder: Path, path) -> str:
    """``path`` relative to ``folder``, POSIX form, as text that any output can hold."""
    rel = os.path.relpath(path, folder)
    return from_file_name(PurePosixPath(*Path(rel).parts).as_posix())


def refusal_message(refused: list[Refused], problem: str = "") -> str:
    """The error of a submission that is not graded because of ``refused`` entries
    (each named with its kind) or a ``problem``."""
    if problem:
        return f"{NOT_GRADED}{problem}"
    shown = "; ".join(f"{r.path}: {r.kind}" for r in refused[:20])
    more = f"; and {len(refused) - 20} more" if len(refused) > 20 else ""
    return (
        f"{NOT_GRADED}it holds entries that are not regular files or folders ({shown}{more});"
        " links, FIFOs, sockets and devices are refused"
    )


def never_run(obj: dict) -> bool:
    """Whether the grade object ``obj`` is of a submission that was never run (refused,
    or its files could not be read): it has no confinement report to show."""
    return str(obj.get("error", "")).startswith(NOT_GRADED)


def open_regular(root: Path, rel: PurePosixPath | str) -> int:
    """A read-only descriptor of the regular file ``root/rel``, following no link on the
    way below ``root`` (``root`` itself is the caller's), never blocking on a FIFO.

    Raises OSError (ELOOP for a link, ENOTDIR, or EINVAL "not a regular file").
    """
    parts = PurePosixPath(rel).parts
    if not parts or any(p in ("..", "/") for p in parts):
        raise OSError(22, "not a path inside the submission", str(rel))
    fd = os.open(root, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) | getattr(os, "O_CLOEXEC", 0))
    try:
        for part in parts[:-1]:
            inner = os.open(part, _DIR_FLAGS, dir_fd=fd)
            os.close(fd)
            fd = inner
        out = os.open(parts[-1], _FILE_FLAGS, dir_fd=fd)
    finally:
        os.close(fd)
    if not stat.S_ISREG(os.fstat(out).st_mode):
        os.close(out)
        raise OSError(22, "not a regular file", str(rel))
    os.set_blocking(out, True)
    return out


def _sha256(root: Path, rel: PurePosixPath) -> str:
    h = hashlib.sha256()
    with os.fdopen(open_regular(root, rel), "rb") as fh:
        while block := fh.read(_BLOCK):
            h.update(block)
    return h.hexdigest()


def files_digest(root: Path, files: list[Path]) -> list[list[str]]:
    """``[[relative path, sha256], ...]`` of ``files`` (under ``root``), sorted by path,
    each read through `open_regular`. Raises OSError."""
    rows = []
    for path in files:
        rel = PurePosixPath(*path.relative_to(root).parts)
        rows.append([rel.as_posix(), _sha256(root, rel)])
    return sorted(rows)


def copy_into(root: Path, rel: PurePosixPath | str, dest: Path) -> str:
    """Copy the regular file ``root/rel`` (read through `open_regular`) to the new file
    ``dest`` (its folder is created); the sha256 (hex) of what was copied. Raises OSError."""
    dest.parent.mkdir(parents=True, exist_ok=True)
    h = hashlib.sha256()
    with os.fdopen(open_regular(root, rel), "rb") as src, open(dest, "xb") as out:
        while block := src.read(_BLOCK):
            h.update(block)
            out.write(block)
    return h.hexdigest()
