"""verify's case cache: the cases, their reference solutions and their judging, on disk.

Before its first call, ``verify`` samples the cases (``sampling.build_cases``), solves
them with the reference (``solver.reference.solve``) and judges each (``checks._judging``:
families, tolerances, what rounding decides). None of it depends on the tested IK, so a
repeated verify of the same robot, samples, seed and options finds all three here instead
of computing them again (about half of a fast IK's run). A hit gives the same arrays, so
the report is the same bytes as without the cache (``tests/test_case_cache.py``).

**The key** (`case_key`) is a sha256 over everything the arrays depend on: `FORMAT`, the
content of ikcheck's own package (every ``.py`` file and the compiled kernel: an edited
checkout never reads an entry of other code), the interpreter, numpy's version, build and
enabled CPU features, the C library, the CPU (model and flags: numpy's and the C library's
SIMD functions round differently on different CPUs), the environment variables that
choose such code paths, the robot (``Robot.to_dict()``, as grade keys it), samples, seed,
the tolerances and the solutions mode (with the "near" start's radius, which the judging
of ``--solutions one`` reads).

**An entry** is ``KEY.cases``: a JSON header and the raw bytes of plain arrays (float64,
bool, integers, unicode; no pickle, no object arrays), so a cache file is data and a
tampered one cannot run code. It is read only when it is a regular file (no link
followed) of this user, not writable by others and at most `MAX_ENTRY_BYTES`; its header
must name its key and the sha256 of its arrays' bytes, and its arrays must have the
dtypes and shapes of `CASES`, `REFERENCE` and `JUDGING`. Anything else (missing,
truncated, corrupt, the wrong shapes) is a miss: verify computes the arrays again and
writes a new entry. Entries are written to a
temporary file (mode 0600) and renamed into place, so concurrent verifies of one key each
write a whole entry and readers see one whole entry; past `MAX_ENTRIES` entries or
`MAX_TOTAL_BYTES` the least recently used go first.

**The folder** (`default_dir`): ``$IKCHECK_CACHE_DIR``, else ``$XDG_CACHE_HOME/ikcheck``,
else ``~/.cache/ikcheck``; created mode 0700. A folder of another user, or one that others
may write, is not used (no cache, no error); nor is one that cannot be created or written.

**Trust.** The entries decide verdicts, so they are as trusted as the folder. Confined
tested code (``verify --confine``, grade) can neither write nor read it: it may write only
its own temporary folder, and the cache folder is hidden from its read grants even inside
a granted folder (``sandbox.confine.make_plan``'s ``hide``). Unconfined tested code runs
as the user (docs/isolation.md) and can change the cache as it can change any of the
user's files.
"""

from __future__ import annotations

import errno
import functools
import hashlib
import json
import os
import platform
import stat
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from .. import __version__
from ..atomic_files import atomic_write
from ..solver.solutions import Solutions, Unreachable
from .sampling import Cases

__all__ = [
    "ENV",
    "FORMAT",
    "CaseCache",
    "Entry",
    "case_key",
    "default_dir",
]

#: Bump when an entry's layout or meaning changes: old entries then stop matching.
FORMAT = 2
#: Environment variable naming the cache folder.
ENV = "IKCHECK_CACHE_DIR"
#: Largest entry read or written (bytes); samples 100 (7,325 cases) is about 6 MB.
MAX_ENTRY_BYTES = 128 << 20
#: At most this many entries, and this many bytes in all; the least recently used go first.
MAX_ENTRIES = 64
MAX_TOTAL_BYTES = 512 << 20
#: A temporary file older than this (s) is a dead writer's: pruned.
STALE_SECONDS = 3600.0
#: Environment variables that choose numpy's, the C library's or BLAS's code paths, or
#: ikcheck's kernel: their values are part of the key.
KEY_ENVIRONMENT = (
    "NPY_DISABLE_CPU_FEATURES",
    "NPY_ENABLE_CPU_FEATURES",
    "GLIBC_TUNABLES",
    "LD_PRELOAD",
    "OPENBLAS_CORETYPE",
    "OPENBLAS_NUM_THREADS",
    "OMP_NUM_THREADS",
    "MKL_CBWR",
    "MKL_ENABLE_INSTRUCTIONS",
    "IKCHECK_KERNEL",
)
_PACKAGE = Path(__file__).resolve().parents[1]
_SUFFIX = ".cases"
_TEMP_PREFIX = ".tmp-"

# ---------------------------------------------------------------- the layout of an entry
# Each array: (dtype kind, shape) with N the cases, n the joints, K the reference slots,
# None any length; "i" any integer kind. A name with "?" exists only with --solutions one.
CASES = {
    "T": ("f", ("N", 4, 4)),
    "q": ("f", ("N", "n")),
    "kind": ("U", ("N",)),
    "reachable": ("b", ("N",)),
    "signs": ("U", ("N",)),
    "wrist_offset": ("f", ("N",)),
    "shoulder_distance": ("f", ("N",)),
    "allowed": ("U", (None,)),  # tuples of str
    "excluded": ("U", (None,)),
}
REFERENCE = {
    "q": ("f", ("N", "K", "n")),
    "valid": ("b", ("N", "K")),
    "within_limits": ("b", ("N", "K")),
    "config": ("U", ("N", "K")),  # object arrays of str
    "translation_error": ("f", ("N", "K")),
    "rotation_error": ("f", ("N", "K")),
    "reachable": ("b", ("N",)),
    "reason": ("U", ("N",)),  # Unreachable members
    "wrist_singular": ("b", ("N",)),
    "shoulder_singular": ("b", ("N",)),
    "boundary": ("b", ("N",)),
    "method": ("U", ()),
}
#: ``checks._judging``'s fields, in its order (``tests/test_case_cache.py`` keeps them equal).
JUDGING = {
    "wrist": ("b", ("N",)),
    "shoulder": ("b", ("N",)),
    "boundary": ("b", ("N",)),
    "on_boundary": ("b", ("N", "K")),
    "fold": ("b", ("N",)),
    "double_root": ("b", ("N",)),
    "is_family": ("b", ("N",)),
    "tol": ("f", ("N", "n")),
    "family": ("U", ("N",)),
    "required": ("b", ("N", "K")),
    "copies": ("i", ("N",)),
    "clear": ("b", ("N",)),
    "loose?": ("f", ("N", "n")),
    "unambiguous?": ("b", ("N",)),
}
_GROUPS = (("cases", CASES), ("ref", REFERENCE), ("judging", JUDGING))
_REASONS = {m.value: m for m in Unreachable}


@dataclass(frozen=True)
class Entry:
    """What one entry holds: the ``Cases``, their reference ``Solutions`` and the
    judging namespace of ``checks._StreamingChecks``."""

    cases: Cases
    reference: Solutions
    judging: SimpleNamespace


# ---------------------------------------------------------------- the key


def default_dir() -> Path:
    """``$IKCHECK_CACHE_DIR``, else ``$XDG_CACHE_HOME/ikcheck``, else ``~/.cache/ikcheck``."""
    named = os.environ.get(ENV)
    if named:
        return Path(named).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "ikcheck"


@functools.cache
def package_digest() -> str:
    """sha256 over ikcheck's ``.py`` files and compiled extensions as they are on disk
    (names and contents), once per process: about 3 ms of CPU for its 86 files, 1.1 MB
    (``os.walk``; ``Path.rglob`` alone took 10 ms)."""
    h = hashlib.sha256()
    for root, dirs, names in os.walk(_PACKAGE):
        dirs.sort()
        for name in sorted(n for n in names if n.endswith((".py", ".so", ".pyd"))):
            path = os.path.join(root, name)
            with open(path, "rb") as fh:
                data = fh.read()
            rel = os.path.relpath(path, _PACKAGE).replace(os.sep, "/").encode()
            h.update(b"%d:%s%d:" % (len(rel), rel, len(data)))
            h.update(data)
    return h.hexdigest()


@functools.cache
def machine() -> dict:
    """What makes this machine's floats differ from another's, JSON-ready: interpreter,
    numpy (version, BLAS, CPU features it enabled), C library and the CPU."""
    try:
        from numpy._core import _multiarray_umath as umath
    except ImportError:  # numpy < 2
        from numpy.core import _multiarray_umath as umath  # type: ignore[no-redef]
    config = getattr(np, "__config__", None)
    blas = getattr(config, "CONFIG", {}).get("Build Dependencies", {}).get("blas", {})
    return {
        "python": sys.version,
        "implementation": sys.implementation.name,
        "machine": platform.machine(),
        "libc": list(platform.libc_ver()),
        "numpy": np.__version__,
        "numpy_file": np.__file__,
        "blas": {k: str(v) for k, v in sorted(blas.items())},
        "features": sorted(k for k, on in umath.__cpu_features__.items() if on),
        "baseline": list(getattr(umath, "__cpu_baseline__", [])),
        "dispatch": list(getattr(umath, "__cpu_dispatch__", [])),
        "cpu": _cpu(),
    }


def _cpu() -> list[str]:
    """The first processor's identity lines of /proc/cpuinfo (model, flags); elsewhere
    ``platform.processor()``."""
    wanted = {
        "vendor_id", "cpu family", "model", "model name", "stepping", "flags", "Features",
        "CPU implementer", "CPU architecture", "CPU variant", "CPU part", "isa", "cpu",
    }  # fmt: skip
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as fh:
            text = fh.read(1 << 16)
    except OSError:
        return [platform.processor()]
    lines = []
    for line in text.split("\n\n", 1)[0].splitlines():
        name, _, value = line.partition(":")
        if name.strip() in wanted:
            lines.append(f"{name.strip()}:{value.strip()}")
    return lines


def case_key(
    robot, samples: int, seed: int, tol_translation: float, tol_rotation: float,
    solutions: str, near_radius: float,
) -> str:  # fmt: skip
    """The key (hex sha256) of the entry for these arguments on this machine and code."""
    payload = {
        "format": FORMAT,
        "ikcheck": __version__,
        "package": package_digest(),
        "machine": machine(),
        "environment": {k: os.environ.get(k) for k in KEY_ENVIRONMENT},
        "robot": robot.to_dict(),
        "samples": int(samples),
        "seed": int(seed),
        "tolerances": [float(tol_translation).hex(), float(tol_rotation).hex()],
        "solutions": str(solutions),
        "near_radius": float(near_radius).hex(),
    }
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


# ---------------------------------------------------------------- the folder


class CaseCache:
    """Entries by key in ``folder`` (created on first write). ``get`` and ``put`` never
    raise on what is on disk: a problem is a miss or no write, said in ``status``."""

    def __init__(self, folder):
        self.folder = Path(folder).expanduser()
        self.looked = "off"  # what the last get found
        self.status = "off"  # what the last get and the put after it did, for --timings

    def _path(self, key: str) -> Path:
        return self.folder / f"{key}{_SUFFIX}"

    def get(self, key: str, robot) -> Entry | None:
        """The entry of ``key`` for ``robot`` (n joints), or None."""
        entry = None
        try:
            _check_folder(self.folder)
            data = _read_entry(self._path(key))
            entry = _decode(data, key, robot.n)
            self.looked = "hit"
        except FileNotFoundError:
            self.looked = "miss"
        except Exception as exc:  # whatever a broken or foreign file raises: a miss
            self.looked = f"miss: {_why(exc)}"
        self.status = self.looked
        if entry is not None:
            try:
                os.utime(self._path(key))  # most recently used: pruned last
            except OSError:
                pass
        return entry

    def put(self, key: str, entry: Entry) -> None:
        """Store ``entry`` under ``key`` (atomically), then prune; never raises."""
        try:
            data = _encode(entry, key)
            if len(data) > MAX_ENTRY_BYTES:
                raise OSError(errno.EFBIG, "entry too large")
            self.folder.mkdir(mode=0o700, parents=True, exist_ok=True)
            _check_folder(self.folder)
            atomic_write(self._path(key), data, prefix=_TEMP_PREFIX, suffix=_SUFFIX)
        except Exception as exc:
            self.status = f"{self.looked}, not stored: {_why(exc)}"
            return
        self.status = f"{self.looked}, stored"
        _prune(self.folder, keep=self._path(key))


def _why(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    return f"{type(exc).__name__}: {exc}"[:200]


def _check_folder(folder: Path) -> None:
    """OSError unless ``folder`` is a folder of this user that nobody else may write."""
    info = os.stat(folder)
    if not stat.S_ISDIR(info.st_mode):
        raise OSError(errno.ENOTDIR, "not a folder", str(folder))
    if hasattr(os, "geteuid") and info.st_uid != os.geteuid():
        raise OSError(errno.EPERM, "folder owned by another user", str(folder))
    if info.st_mode & 0o022:
        raise OSError(errno.EPERM, "folder writable by others", str(folder))


def _read_entry(path: Path) -> bytearray:
    """The bytes of ``path``: a regular file of this user, not writable by others (no link
    followed, a FIFO never waited on), at most `MAX_ENTRY_BYTES`. Raises OSError.
    (A bytearray, read once: the entry's arrays are views of it.)"""
    flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
    with os.fdopen(os.open(path, flags | getattr(os, "O_CLOEXEC", 0)), "rb") as fh:
        info = os.fstat(fh.fileno())
        if not stat.S_ISREG(info.st_mode) or info.st_size > MAX_ENTRY_BYTES:
            raise OSError(errno.EINVAL, "not a cache entry", str(path))
        if (hasattr(os, "geteuid") and info.st_uid != os.geteuid()) or info.st_mode & 0o022:
            raise OSError(errno.EPERM, "entry of another user or writable by others", str(path))
        data = bytearray(info.st_size)
        if fh.readinto(data) != info.st_size or fh.read(1):
            raise OSError(errno.EIO, "entry changed while read", str(path))
        return data


def _prune(folder: Path, keep: Path) -> None:
    """Remove the least recently used entries past `MAX_ENTRIES` or `MAX_TOTAL_BYTES`, and
    temporary files older than `STALE_SECONDS`; ``keep`` (just written) stays."""
    now = time.time()
    entries = []
    try:
        with os.scandir(folder) as it:
            for e in it:
                info = e.stat(follow_symlinks=False)
                if not stat.S_ISREG(info.st_mode):
                    continue
                if e.name.startswith(_TEMP_PREFIX):
                    if now - info.st_mtime > STALE_SECONDS:
                        _unlink(Path(e.path))
                elif e.name.endswith(_SUFFIX) and e.path != str(keep):
                    entries.append((info.st_mtime, info.st_size, e.path))
    except OSError:
        return
    entries.sort()
    total = sum(size for _, size, _ in entries) + _size(keep)
    count = len(entries) + 1
    for _, size, name in entries:
        if count <= MAX_ENTRIES and total <= MAX_TOTAL_BYTES:
            break
        _unlink(Path(name))
        count, total = count - 1, total - size


def _size(path: Path) -> int:
    try:
        return os.stat(path).st_size
    except OSError:
        return 0


def _unlink(path: Path) -> None:
    try:
        path.unlink()
    except OSError:  # another verify pruned it first
        pass


# ---------------------------------------------------------------- arrays in, arrays out
# An entry's bytes: `_MAGIC`, the header's length (8 bytes, little-endian), the header (JSON:
# key, sha256 of the payload, and per array its name, dtype, shape and offset), the payload
# (each array's bytes, at offsets aligned to 64). Strings per case or slot are stored as
# int32 codes into an array of the distinct values ("NAME" and "NAME.values"): a third of
# the bytes of fixed-width unicode per slot.

_MAGIC = b"ikcheck case cache\n"
_ALIGN = 64
_MAX_HEADER = 1 << 20
_DTYPES = {np.dtype(t).str for t in (np.float64, np.bool_, np.int64, np.int32)}
_UNICODE = np.dtype("U1").str[:2]  # "<U" (native order)


def _arrays_of(entry: Entry) -> dict[str, np.ndarray]:
    """The plain arrays that stand for ``entry``, by name (``GROUP.FIELD``)."""
    arrays = {}
    for group, layout in _GROUPS:
        obj = getattr(entry, "reference" if group == "ref" else group)
        for field, (kind, shape) in layout.items():
            name, value = f"{group}.{field.rstrip('?')}", getattr(obj, field.rstrip("?"))
            if value is None:
                continue
            if kind != "U":
                arrays[name] = np.ascontiguousarray(value)
            elif "N" in shape:  # per case: codes into the distinct values
                values, codes = np.unique(np.asarray(value, dtype=str), return_inverse=True)
                arrays[name] = codes.astype(np.int32).reshape(np.shape(value))
                arrays[name + ".values"] = values
            else:
                arrays[name] = np.array(value, dtype=str)
    return arrays


def _encode(entry: Entry, key: str) -> bytes:
    """``entry`` as an entry's bytes (see above)."""
    items, parts, offset = [], [], 0
    for name, a in _arrays_of(entry).items():
        pad = -offset % _ALIGN
        parts += [b"\0" * pad, a.tobytes()]
        offset += pad
        items.append([name, a.dtype.str, list(a.shape), offset])
        offset += a.nbytes
    payload = b"".join(parts)
    header = {"key": key, "sha256": hashlib.sha256(payload).hexdigest(), "arrays": items}
    text = json.dumps(header, separators=(",", ":")).encode()
    return _MAGIC + len(text).to_bytes(8, "little") + text + payload


def _decode(data: bytearray, key: str, n: int) -> Entry:
    """The ``Entry`` in ``data`` made for ``key`` (robot of ``n`` joints), its arrays views
    of ``data``; ValueError if it is anything else: another key, a changed byte, other
    arrays or shapes."""
    view = memoryview(data)
    if view[: len(_MAGIC)] != _MAGIC:
        raise ValueError("not a case cache entry")
    start = len(_MAGIC) + 8
    size = int.from_bytes(view[len(_MAGIC) : start], "little")
    if size > _MAX_HEADER:
        raise ValueError("header too long")
    header = json.loads(bytes(view[start : start + size]))
    if not isinstance(header, dict) or header.get("key") != key:
        raise ValueError("entry of another key")
    base = start + size
    if hashlib.sha256(view[base:]).hexdigest() != header.get("sha256"):
        raise ValueError("truncated or changed")
    arrays = {}
    for name, dtype, shape, offset in header["arrays"]:
        if dtype not in _DTYPES and not (dtype[:2] == _UNICODE and dtype[2:].isdigit()):
            raise ValueError(f"{name}: dtype {dtype}")
        if not all(isinstance(d, int) and d >= 0 for d in [*shape, offset]):
            raise ValueError(f"{name}: shape {shape}")
        count = int(np.prod(shape, dtype=np.int64))
        a = np.frombuffer(data, dtype=np.dtype(dtype), count=count, offset=base + offset)
        arrays[str(name)] = a.reshape(shape)
    return _build(_checked(arrays, n))


def _checked(arrays: dict, n: int) -> dict[str, np.ndarray]:
    """``arrays`` with the per-case strings decoded, once each has the dtype and shape of
    the layout (N the cases, n = ``n``, K the slots); ValueError if one has not."""
    one = "judging.loose" in arrays
    dims = {"n": n}
    out = {}
    for group, layout in _GROUPS:
        for field, (kind, shape) in layout.items():
            name = f"{group}.{field.rstrip('?')}"
            if field.endswith("?") and not one:
                continue
            if name not in arrays:
                raise ValueError(f"{name}: missing")
            a = arrays.pop(name)
            if kind == "U" and "N" in shape:
                values = arrays.pop(name + ".values", None)
                _check_array(name, a, "i", shape, dims)
                _check_array(name + ".values", values, "U", (None,), {})
                if a.size and not (a.min() >= 0 and a.max() < len(values)):
                    raise ValueError(f"{name}: codes out of range")
                a = _STRINGS.get(name, _same)(values)[a]
            else:
                _check_array(name, a, kind, shape, dims)
            out[name] = a
    if arrays:
        raise ValueError(f"unknown arrays {sorted(arrays)[:3]}")
    return out


def _check_array(name: str, a, kind: str, shape: tuple, dims: dict) -> None:
    """ValueError unless ``a`` is an array of the dtype ``kind`` ("f": float64) and the
    ``shape`` (a letter is bound in ``dims`` on first use, None is any size)."""
    if not isinstance(a, np.ndarray):
        raise ValueError(f"{name}: missing")
    ok = a.dtype == np.float64 if kind == "f" else a.dtype.kind == kind
    if not ok or a.ndim != len(shape):
        raise ValueError(f"{name}: dtype {a.dtype}, shape {a.shape}")
    for size, want in zip(a.shape, shape):
        if isinstance(want, str):
            want = dims.setdefault(want, size)
        if want is not None and size != want:
            raise ValueError(f"{name}: shape {a.shape}")


def _same(values: np.ndarray) -> np.ndarray:
    return values


def _reasons(values: np.ndarray) -> np.ndarray:
    """The ``Unreachable`` members named by ``values`` (KeyError for another text)."""
    out = np.empty(len(values), dtype=object)
    out[:] = [_REASONS[str(v)] for v in values]
    return out


#: How the distinct values of a per-case string field become what verify holds: the
#: reference's names an object array of str, its reasons of ``Unreachable`` members.
_STRINGS = {"ref.config": lambda values: values.astype(object), "ref.reason": _reasons}


def _build(arrays: dict[str, np.ndarray]) -> Entry:
    """The objects verify uses, from checked arrays."""
    c = {k[6:]: v for k, v in arrays.items() if k.startswith("cases.")}
    c["allowed"], c["excluded"] = (tuple(str(s) for s in c[k]) for k in ("allowed", "excluded"))
    r = {k[4:]: v for k, v in arrays.items() if k.startswith("ref.")}
    r["method"] = str(r["method"])
    j = {f.rstrip("?"): arrays.get(f"judging.{f.rstrip('?')}") for f in JUDGING}
    return Entry(Cases(**c), Solutions(**r), SimpleNamespace(**j))
