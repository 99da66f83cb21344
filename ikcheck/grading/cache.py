"""The grade cache: one JSON file per (submission files, robot, options, ikcheck code).

A teacher re-grading after one late submission should not wait for all: the result of a
submission is stored under a key that changes whenever anything that could change that
result changes (the submission's files, the robot, every grading option, the ikcheck
version and the ikcheck source itself), and reused while the key is the same.

Entries are written atomically (temporary file + ``os.replace``) as each submission
finishes, so an interrupted run keeps everything that had finished.

Entries are authenticated: each carries an HMAC-SHA256 of its key and result under a
secret kept outside the graded folder (`key_file`, mode 0600, created on first use). A
confined submission can neither write the cache nor read the secret (docs/sandbox.md);
an entry someone edited, or copied from another machine or user, fails the check and is
graded again. A secret that others may read, that another user owns, or that is too
short is refused (no cache at all): with it anyone could forge a "pass 100".

Entries live in the graded folder, where students' files land: one is read only when it
is a regular file (no link followed, no FIFO opened) of at most `MAX_ENTRY_BYTES`.
"""

from __future__ import annotations

import errno
import hashlib
import hmac
import json
import os
import secrets
import stat
import tempfile
from pathlib import Path

from .. import __version__
from ..atomic_files import atomic_write as _write_bytes

__all__ = [
    "GradeCache",
    "atomic_write",
    "code_fingerprint",
    "grade_key",
    "key_file",
    "load_secret",
]

#: Bump when the layout of a cache entry changes: old entries then stop matching.
CACHE_FORMAT = 2
#: Environment variable naming the file of the cache secret (default: `key_file`).
KEY_FILE_ENV = "IKCHECK_CACHE_KEY_FILE"
#: Read files in blocks of this many bytes while hashing (keeps memory flat).
_BLOCK = 1 << 20
#: Largest cache entry read (bytes): a report with every failure drawn is far smaller.
MAX_ENTRY_BYTES = 64 << 20
#: Bytes of secret at least (as written: 64 hex digits).
SECRET_BYTES = 32
_PACKAGE_DIR = Path(__file__).resolve().parents[1]


def _file_sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        while block := fh.read(_BLOCK):
            h.update(block)
    return h.hexdigest()


def code_fingerprint() -> str:
    """sha256 over ikcheck's own ``*.py`` files as they are on disk now (the grading
    workers import them afresh): a changed checker never reuses old results."""
    rows = [
        [p.relative_to(_PACKAGE_DIR).as_posix(), _file_sha256(p)]
        for p in sorted(_PACKAGE_DIR.rglob("*.py"))
    ]
    return hashlib.sha256(json.dumps(rows).encode()).hexdigest()


def grade_key(submission: dict, robot: dict, options: dict, code: str | None = None) -> str:
    """The cache key (hex sha256) of one submission graded on one robot with ``options``.

    Parameters
    ----------
    submission : dict
        JSON-ready description: name, entry file, ``files_digest`` rows.
    robot : dict
        ``Robot.to_dict()`` (SI, every default filled in).
    options : dict
        Every option that can change the result (samples, seed, limits, tolerances...).
    code : str, optional
        `code_fingerprint()`, when the caller computed it once for many keys.
    """
    payload = {
        "format": CACHE_FORMAT,
        "ikcheck": __version__,
        "code": code or code_fingerprint(),
        "robot": robot,
        "options": options,
        "submission": submission,
    }
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def key_file() -> Path:
    """Where the cache secret lives: ``$IKCHECK_CACHE_KEY_FILE``, else
    ``$XDG_CONFIG_HOME/ikcheck/cache-key`` (``~/.config`` by default)."""
    named = os.environ.get(KEY_FILE_ENV)
    if named:
        return Path(named)
    config = os.environ.get("XDG_CONFIG_HOME") or os.path.join(os.path.expanduser("~"), ".config")
    return Path(config) / "ikcheck" / "cache-key"


def load_secret(path: Path | None = None) -> bytes:
    """The cache secret (32 random bytes as hex), created (mode 0600) if missing.

    Raises OSError when it can neither be read nor created, or when it is not a secret:
    readable by others, owned by another user, or shorter than `SECRET_BYTES`.
    """
    path = Path(path) if path is not None else key_file()
    try:
        return _read_secret(path)
    except FileNotFoundError:
        pass
    path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".cache-key.")  # mode 0600
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(secrets.token_hex(32) + "\n")
        os.link(tmp, path)  # never replaces a secret another process just created
    except FileExistsError:
        pass
    finally:
        os.unlink(tmp)
    return _read_secret(path)


def _read_secret(path: Path) -> bytes:
    """The secret in ``path`` if it is one (see `load_secret`); raises OSError."""
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    with os.fdopen(fd, "rb") as fh:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise OSError(errno.EINVAL, "not a regular file", str(path))
        if hasattr(os, "geteuid") and info.st_uid != os.geteuid():
            raise OSError(errno.EPERM, "owned by another user", str(path))
        if info.st_mode & 0o077:
            raise OSError(errno.EPERM, "readable or writable by others (chmod 600 it)", str(path))
        secret = fh.read(4096).strip()
    if len(secret) < SECRET_BYTES:
        raise OSError(errno.EINVAL, f"shorter than {SECRET_BYTES} bytes", str(path))
    return secret


def _mac(secret: bytes, key: str, result_text: str) -> str:
    return hmac.new(secret, f"{key}\n{result_text}".encode(), hashlib.sha256).hexdigest()


class GradeCache:
    """Results by key in a folder, ``KEY.json`` each, authenticated with ``secret``
    (default `load_secret`, which may raise OSError). A broken, edited or foreign entry
    is a miss, never an error."""

    def __init__(self, folder: Path, secret: bytes | None = None):
        self.folder = Path(folder)
        self.secret = secret if secret is not None else load_secret()

    def _path(self, key: str) -> Path:
        return self.folder / f"{key}.json"

    def get(self, key: str) -> dict | None:
        """The stored result of ``key``, or None when there is none (or it is unreadable)."""
        try:
            entry = json.loads(_read_entry(self._path(key)))
        except (OSError, ValueError):
            return None
        if not isinstance(entry, dict) or entry.get("key") != key or "result" not in entry:
            return None
        mac = entry.get("mac")
        text = _canonical(entry["result"])
        if text is None or not isinstance(mac, str):
            return None
        if not hmac.compare_digest(mac, _mac(self.secret, key, text)):
            return None
        return entry["result"]

    def put(self, key: str, result: dict) -> None:
        """Store ``result`` (JSON-ready) under ``key`` atomically. Raises OSError."""
        self.folder.mkdir(parents=True, exist_ok=True)
        mac = _mac(self.secret, key, _canonical(result))
        text = json.dumps({"key": key, "result": result, "mac": mac}, allow_nan=False)
        atomic_write(self._path(key), text)


def _read_entry(path: Path) -> bytes:
    """The bytes of the cache entry ``path``: a regular file (no link followed, a FIFO
    never waited on) of at most `MAX_ENTRY_BYTES`. Raises OSError."""
    flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
    with os.fdopen(os.open(path, flags | getattr(os, "O_CLOEXEC", 0)), "rb") as fh:
        info = os.fstat(fh.fileno())
        if not stat.S_ISREG(info.st_mode) or info.st_size > MAX_ENTRY_BYTES:
            raise OSError(errno.EINVAL, "not a cache entry", str(path))
        return fh.read(MAX_ENTRY_BYTES + 1)


def _canonical(result) -> str | None:
    """The text the MAC covers: ``result`` as sorted, compact JSON (None if not JSON)."""
    try:
        return json.dumps(result, sort_keys=True, separators=(",", ":"), allow_nan=False)
    except (TypeError, ValueError):
        return None


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` so that readers see the old file or the new one,
    never half."""
    _write_bytes(path, text.encode("utf-8"), prefix=f".{path.name}.", suffix=".tmp")
