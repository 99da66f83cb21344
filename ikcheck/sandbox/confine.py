"""Confinement of the tested code with unprivileged Linux mechanisms (see docs/sandbox.md).

The policy (what may be read, written, called) is data in ``policy.py``; this module
applies it. Two sides, both standard library only (``worker.py`` loads this file, and it
loads ``policy.py`` and ``syscall_numbers.py``, by path, before the tested code runs and
without making ``ikcheck`` importable):

- the parent (``target.py``, trusted) builds a *plan* with `make_plan`: the resolved paths
  the tested code may read (split around ikcheck's folders and the forbidden modules'),
  the one folder it may write (its temporary folder), the forbidden top-level module
  names, whether that folder is memory (tmpfs), which mechanisms are switched off;
- the worker applies it to itself with `apply_plan` before loading the tested code, and
  reports what was in force (`report`), per protection (`PROTECTIONS`).

Mechanisms: a user namespace of its own in which every capability is dropped
(``drop_capabilities``; the worker makes the namespace, ``worker.isolate``), Landlock
(filesystem; TCP since ABI 4; signal and abstract-unix-socket scoping since ABI 6) via its
three system calls, a seccomp allow-list (``seccomp_program``), ``PR_SET_NO_NEW_PRIVS``,
an import guard on ``sys.meta_path``. Everything degrades: a missing mechanism is
reported ``False``, never assumed.
"""

from __future__ import annotations

import os
import sys


def _sibling(name: str):
    """``name``.py next to this file as a private module (no ``ikcheck`` import needed)."""
    import importlib.util

    key = "_ikcheck_" + name
    if key not in sys.modules:
        path = os.path.join(os.path.dirname(os.path.abspath(__file__)), name + ".py")
        spec = importlib.util.spec_from_file_location(key, path)
        assert spec is not None and spec.loader is not None  # a .py file next to this one
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        sys.modules[key] = module
    return sys.modules[key]


policy = _sibling("policy")
_numbers = _sibling("syscall_numbers")

#: The protections reported for each run, in this order (docs/sandbox.md, "What it
#: protects against", says what each one means and which attack test shows it).
PROTECTIONS = (
    "filesystem",
    "signals",
    "ptrace",
    "processes",
    "network",
    "local_sockets",
    "capabilities",
    "memory",
    "reference_hidden",
)
#: Comma-separated mechanisms to switch off (tests force the fallbacks with it):
#: ``landlock`` (all of it), ``landlock-net``, ``landlock-scope``, ``seccomp``, ``userns``
#: (the user + network namespace), ``caps`` (dropping capabilities), ``import-guard``;
#: and ``landlock-abi-N`` (N = 1 to 9): use Landlock as a kernel of that ABI has it.
OFF_ENV = "IKCHECK_SANDBOX_OFF"
MECHANISMS = (
    "landlock",
    "landlock-net",
    "landlock-scope",
    "seccomp",
    "userns",
    "caps",
    "import-guard",
)
ALWAYS_FORBIDDEN = policy.ALWAYS_FORBIDDEN
SYSTEM_READ, SYSTEM_FILES, DEVICES = policy.SYSTEM_READ, policy.SYSTEM_FILES, policy.DEVICES

# Landlock system calls (the generic numbers, the same on x86_64 and aarch64).
_SYS_CREATE_RULESET, _SYS_ADD_RULE, _SYS_RESTRICT_SELF = 444, 445, 446
_CREATE_RULESET_VERSION = 1
_RULE_PATH_BENEATH, _RULE_NET_PORT = 1, 2
_PR_SET_NO_NEW_PRIVS = 38
_PR_SET_DUMPABLE = 4
_PR_CAPBSET_DROP, _PR_CAP_AMBIENT, _PR_CAP_AMBIENT_CLEAR_ALL = 24, 47, 4
_PR_SET_SECUREBITS = 28
#: NOROOT, NO_SETUID_FIXUP, KEEP_CAPS and NO_CAP_AMBIENT_RAISE, each set and locked.
_SECUREBITS_LOCKED = 0x03 | 0x0C | 0x20 | 0xC0  # KEEP_CAPS itself off, but locked
_SECCOMP_SET_MODE_FILTER, _SECCOMP_FILTER_FLAG_TSYNC = 1, 1
#: statfs f_type of file systems whose files are memory.
_MEMORY_FS = (0x01021994, 0x858458F6)  # TMPFS_MAGIC, RAMFS_MAGIC

# Filesystem access rights by the ABI that introduced them.
FS_EXECUTE, FS_WRITE_FILE, FS_READ_FILE, FS_READ_DIR = 1 << 0, 1 << 1, 1 << 2, 1 << 3
_FS_ABI1 = (1 << 13) - 1  # EXECUTE .. MAKE_SYM
FS_REFER, FS_TRUNCATE, FS_IOCTL_DEV = 1 << 13, 1 << 14, 1 << 15
_NET_BIND_TCP, _NET_CONNECT_TCP = 1, 2
_SCOPE_ABSTRACT_UNIX, _SCOPE_SIGNAL = 1, 2
#: Rights a rule on a regular file (not a folder) may carry.
_FILE_RIGHTS = FS_EXECUTE | FS_WRITE_FILE | FS_READ_FILE | FS_TRUNCATE | FS_IOCTL_DEV
READ = FS_EXECUTE | FS_READ_FILE | FS_READ_DIR


def _libc():
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    libc.syscall.restype = ctypes.c_long
    return libc


def landlock_abi() -> int:
    """The Landlock ABI version of this kernel; 0 where there is none (not Linux, too old,
    disabled at boot)."""
    if not sys.platform.startswith("linux"):
        return 0
    try:
        abi = _libc().syscall(_SYS_CREATE_RULESET, None, 0, _CREATE_RULESET_VERSION)
    except (OSError, AttributeError):
        return 0
    return max(0, int(abi))


def switched_off(environ=None) -> list[str]:
    """The mechanisms named in `OFF_ENV` (unknown names are ignored)."""
    text = (environ if environ is not None else os.environ).get(OFF_ENV, "")
    names = {part.strip() for part in text.split(",")}
    caps = sorted(n for n in names if n[:-1] == "landlock-abi-" and n[-1] in "123456789")
    return [m for m in MECHANISMS if m in names] + caps[:1]


def _abi_in_use(off) -> int:
    """This kernel's Landlock ABI, or a lower one that ``off`` names (``landlock-abi-N``)."""
    abi = landlock_abi()
    for name in off:
        if name.startswith("landlock-abi-"):
            abi = min(abi, int(name.rpartition("-")[2]))
    return abi


# ---------------------------------------------------------------- the parent's plan
def _is_within(path: str, folder: str) -> bool:
    return path == folder or path.startswith(folder.rstrip(os.sep) + os.sep)


def _names_forbidden(entry: str, forbidden) -> bool:
    """Whether a site-packages entry belongs to a forbidden module: its name, split at
    every non-alphanumeric character, holds one (``numpy-2.1.dist-info``, ``numpy.libs``,
    ``__editable___ikcheck_0_1_0_finder.py``, ``_yaml``)."""
    words = "".join(c if c.isalnum() else " " for c in entry.lower()).split()
    return any(f.lower() in words for f in forbidden)


#: Where system installs put packages (``pip install --prefix``, ``--target``, a distribution's
#: python3-*): searched for copies of the forbidden modules that the running interpreter
#: would not import, so that none is granted. ``{root}``: /usr, /usr/local, each folder of
#: /opt one or two levels down, and the interpreter's prefixes.
_SITE_GLOBS = ("{root}/lib*/python3*/*-packages/{name}", "{root}/lib/python3/dist-packages/{name}")
_TARGET_GLOBS = ("/opt/*/{name}", "/opt/*/*/{name}")
_INSTALL_ROOTS = ("/usr", "/usr/local", "/opt/*", "/opt/*/*")


def hidden_paths(forbidden) -> dict[str, str]:
    """Where the forbidden top-level modules live, resolved: {folder or file: name}.

    The copy this interpreter imports, any other on ``sys.path``, and copies in the
    usual system-install places (`_SITE_GLOBS`, `_TARGET_GLOBS`): a copy the grader does
    not use is still a copy the tested code could import by its path. A copy elsewhere
    in a granted folder (deeper in /opt, in a prefix's own folders) is not searched."""
    import glob
    import importlib.util

    roots = {sys.prefix, sys.base_prefix, sys.exec_prefix, sys.base_exec_prefix}
    for pattern in _INSTALL_ROOTS:
        roots.update(glob.glob(pattern))
    found = {}
    for name in forbidden:
        try:
            spec = importlib.util.find_spec(name)
        except (ImportError, ValueError):
            spec = None
        locations: list[str] = []
        if spec is not None:
            locations = list(spec.submodule_search_locations or []) or [spec.origin or ""]
        for entry in sys.path:
            if isinstance(entry, str) and entry:
                locations += [os.path.join(entry, name), os.path.join(entry, name + ".py")]
        for pattern in _SITE_GLOBS:
            for root in sorted({os.path.realpath(r) for r in roots if os.path.isdir(r)}):
                locations += glob.glob(pattern.format(root=root, name=name))
        for pattern in _TARGET_GLOBS:
            locations += glob.glob(pattern.format(name=name))
        for loc in locations:
            if loc and os.path.exists(loc):
                found[os.path.realpath(loc)] = name
    return dict(sorted(found.items()))


def _site_dirs() -> list[str]:
    import site
    import sysconfig

    dirs = [sysconfig.get_paths().get(k) for k in ("purelib", "platlib")]
    try:
        dirs += site.getsitepackages()
    except AttributeError:  # some embedded interpreters
        pass
    if site.ENABLE_USER_SITE and site.USER_SITE:
        dirs.append(site.USER_SITE)
    return sorted({os.path.realpath(d) for d in dirs if d and os.path.isdir(d)})


def grants(paths, avoid) -> list[str]:
    """The resolved paths to grant for ``paths`` without granting anything in ``avoid``
    (resolved folders or files).

    Each path is resolved first (a venv's ``lib64 -> lib`` link names ``lib``, with its
    site-packages); a path inside ``avoid`` is dropped; a folder holding part of
    ``avoid`` is granted as its other entries, recursively (Landlock grants allow-lists
    only: a folder minus a part is its other parts)."""
    out: list[str] = []
    for path in paths:
        real = os.path.realpath(path)
        if not os.path.exists(real) or any(_is_within(real, a) for a in avoid):
            continue
        if any(_is_within(a, real) for a in avoid):
            if os.path.isdir(real):
                try:
                    entries = sorted(os.listdir(real))
                except OSError:
                    continue
                out += grants([os.path.join(real, e) for e in entries], avoid)
        else:
            out.append(real)
    return sorted(set(out))


def on_memory_fs(path: str) -> bool:
    """Whether ``path`` is on tmpfs or ramfs (its files would be memory no limit counts);
    False where unknown."""
    if not sys.platform.startswith("linux"):
        return False
    import ctypes

    buf = ctypes.create_string_buffer(256)  # struct statfs; f_type (a long) comes first
    if _libc().statfs(os.fsencode(path), buf) != 0:
        return False
    return ctypes.c_long.from_buffer(buf).value & 0xFFFFFFFF in _MEMORY_FS


def make_plan(
    *,
    code_paths,
    write_dir: str,
    forbid=(),
    network_off: bool,
    context: str = "grading",
    environ=None,
    hide=(),
) -> dict:
    """What a confined worker may do, as JSON-ready data for ``worker.apply_plan``.

    ``code_paths``: the tested code's own files or folders (read only; a folder holding a
    hidden module is granted as its other entries); ``write_dir``: its temporary folder
    (read, write, create, remove); ``forbid``: top-level module names it may not import,
    on top of `ALWAYS_FORBIDDEN`; ``network_off``: also deny TCP with Landlock;
    ``context``: the word in the refusal ("imports X, which this grading forbids");
    ``hide``: more paths granted to no read, like a hidden module's (verify's case cache,
    which holds reference solutions). Every granted path is resolved, and none holds a
    hidden module or a ``hide`` path.
    """
    import sysconfig

    forbidden = sorted({*ALWAYS_FORBIDDEN, *(f for f in forbid if f)})
    hidden_map = hidden_paths(forbidden)
    hidden = list(hidden_map) + [os.path.realpath(p) for p in hide]
    sites = _site_dirs()
    prefixes = {sys.base_prefix, sys.prefix, sys.exec_prefix, sys.base_exec_prefix}
    for key in ("stdlib", "platstdlib"):
        prefixes.add(sysconfig.get_paths().get(key) or "")
    prefixes.add(os.path.dirname(os.path.realpath(sys.executable)))
    # site-packages itself is only listed; its entries are granted one by one.
    read = grants([*policy.SYSTEM_READ, *(p for p in prefixes if p)], hidden + sites)
    for site_dir in sites:
        entries = sorted(os.listdir(site_dir))
        wanted = [os.path.join(site_dir, e) for e in entries if not _names_forbidden(e, forbidden)]
        read += grants(wanted, hidden)
    read += grants(code_paths, hidden)
    write = os.path.realpath(write_dir)
    return {
        "read": sorted(set(read) - set(sites)),
        "list": sites,  # names only (importlib re-lists a folder whose mtime changed)
        "files": grants(policy.SYSTEM_FILES, hidden),
        "devices": [d for d in policy.DEVICES if os.path.exists(d)],
        "write": [write],
        "write_on_memory_fs": on_memory_fs(write),
        "forbid": forbidden,
        "hidden": hidden_map,
        "network_off": bool(network_off),
        "off": switched_off(environ),
        "context": context,
    }


# ---------------------------------------------------------------- the worker's side
class ForbiddenImport(ModuleNotFoundError):
    """Raised by `ImportGuard` for a forbidden module."""


class ImportGuard:
    """A ``sys.meta_path`` finder refusing forbidden top-level names.

    Bypassable on its own (the tested code can remove it); Landlock not granting the
    modules' files is what makes the refusal hold. ``attempts`` records what was tried,
    so a load that fails because of it says so in words.
    """

    def __init__(self, forbidden, context: str):
        self.forbidden = frozenset(forbidden)
        self.context = context
        self.attempts: list[str] = []

    def message(self, name: str) -> str:
        return f"imports {name}, which this {self.context} forbids"

    def blamed(self, exc: BaseException | None, hidden: dict) -> str | None:
        """The forbidden module a failed load tried to reach: through this guard, or by
        opening a file of it (``hidden``: {path: name}) after removing the guard."""
        if self.attempts:
            return self.attempts[0]
        while exc is not None:
            name = getattr(exc, "filename", None)
            if isinstance(name, str):
                for path, module in hidden.items():
                    if _is_within(os.path.realpath(name), path):
                        return module
            exc = exc.__context__
        return None

    def find_spec(self, fullname, path=None, target=None):
        top = fullname.partition(".")[0]
        if top in self.forbidden:
            self.attempts.append(top)
            raise ForbiddenImport(self.message(top), name=fullname)
        return None


def _landlock(plan: dict, abi: int, off: list[str]) -> list[str]:
    """Restrict this thread and its future children with Landlock; the mechanisms applied.

    Raises OSError when the kernel refuses a step (then nothing was applied).
    """
    import ctypes

    libc = _libc()
    fs = _FS_ABI1 | (FS_REFER if abi >= 2 else 0) | (FS_TRUNCATE if abi >= 3 else 0)
    fs |= FS_IOCTL_DEV if abi >= 5 else 0
    net = _NET_BIND_TCP | _NET_CONNECT_TCP if abi >= 4 and plan["network_off"] else 0
    net = 0 if "landlock-net" in off else net
    scoped = _SCOPE_ABSTRACT_UNIX | _SCOPE_SIGNAL if abi >= 6 else 0
    scoped = 0 if "landlock-scope" in off else scoped
    attr = (ctypes.c_uint64 * 3)(fs, net, scoped)
    size = 24 if abi >= 6 else 16 if abi >= 4 else 8
    ruleset = libc.syscall(_SYS_CREATE_RULESET, ctypes.byref(attr), size, 0)
    if ruleset < 0:
        raise OSError(ctypes.get_errno(), "landlock_create_ruleset")

    class PathBeneath(ctypes.Structure):
        _pack_ = 1
        _fields_ = [("allowed_access", ctypes.c_uint64), ("parent_fd", ctypes.c_int32)]

    def allow(path: str, rights: int) -> None:
        try:
            fd = os.open(path, os.O_PATH | os.O_CLOEXEC)
        except OSError:
            return  # gone meanwhile: nothing to grant
        try:
            if not os.path.isdir(path):
                rights &= _FILE_RIGHTS
            rule = PathBeneath(rights & fs, fd)
            if libc.syscall(_SYS_ADD_RULE, ruleset, _RULE_PATH_BENEATH, ctypes.byref(rule), 0):
                raise OSError(ctypes.get_errno(), f"landlock_add_rule {path}")
        finally:
            os.close(fd)

    try:
        for path in plan["read"] + plan["files"]:
            allow(path, READ)
        for path in plan.get("list", []):
            allow(path, FS_READ_DIR)
        for path in plan["devices"]:
            allow(path, FS_READ_FILE | FS_WRITE_FILE | FS_TRUNCATE | FS_IOCTL_DEV)
        for path in plan["write"]:
            allow(path, fs)
        if libc.prctl(_PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0):
            raise OSError(ctypes.get_errno(), "prctl(PR_SET_NO_NEW_PRIVS)")
        if libc.syscall(_SYS_RESTRICT_SELF, ruleset, 0):
            raise OSError(ctypes.get_errno(), "landlock_restrict_self")
    finally:
        os.close(ruleset)
    applied = [f"landlock-abi-{abi}", "landlock-fs"]
    applied += ["landlock-net-tcp"] if net else []
    applied += ["landlock-scope-signal", "landlock-scope-abstract-unix"] if scoped else []
    return applied


# ---------------------------------------------------------------- seccomp
_LD, _JEQ, _JSET, _RET = 0x20, 0x15, 0x45, 0x06  # BPF_LD|W|ABS, JMP|JEQ|K, JMP|JSET|K, RET|K
_AND = 0x54  # BPF_ALU|BPF_AND|BPF_K
_ALLOW, _ERRNO = 0x7FFF0000, 0x00050000  # SECCOMP_RET_ALLOW, SECCOMP_RET_ERRNO
_NR, _ARCH, _ARGS = 0, 4, 16  # offsets in struct seccomp_data
_X32_BIT = 0x40000000


def _deny(errno: int) -> tuple:
    return (_RET, 0, 0, _ERRNO | errno)


def _args_equal(conditions, denied: tuple) -> list[tuple]:
    """Instructions allowing the call when every (argument, value) holds (all 64 bits)."""
    block: list[tuple] = []
    for index, value in conditions:
        for half, word in ((0, value & 0xFFFFFFFF), (4, value >> 32)):
            block += [(_LD, 0, 0, _ARGS + 8 * index + half), (_JEQ, 0, None, word)]
    block += [(_RET, 0, 0, _ALLOW), denied]
    deny_at = len(block) - 1
    return [
        (c, jt, deny_at - i - 1 if jf is None else jf, k) for i, (c, jt, jf, k) in enumerate(block)
    ]


def _flags_rule(index: int, denied: tuple) -> list[tuple]:
    """Instructions allowing the call unless argument ``index`` (its low word: open flags)
    masked with ``policy.OPEN_FLAGS_MASK`` is one of ``policy.OPEN_FLAGS_REFUSED``."""
    refused = policy.OPEN_FLAGS_REFUSED
    block = [(_LD, 0, 0, _ARGS + 8 * index), (_AND, 0, 0, policy.OPEN_FLAGS_MASK)]
    block += [(_JEQ, len(refused) - i, 0, value) for i, value in enumerate(refused)]
    return block + [(_RET, 0, 0, _ALLOW), denied]


def _clone_rule(processes: bool, denied: tuple) -> list[tuple]:
    """clone(2) (flags in argument 0, low word): never a namespace; a thread always; a
    process when ``processes``."""
    return [
        (_LD, 0, 0, _ARGS),
        (_JSET, 2, 0, policy.CLONE_NAMESPACES),
        (_JSET, 0, 1, policy.CLONE_THREAD),
        (_RET, 0, 0, _ALLOW),
        (_RET, 0, 0, _ALLOW) if processes else denied,
        denied,
    ]


def seccomp_program(machine: str, *, processes: bool, exec_: bool) -> list[tuple]:
    """The BPF program of the allow-list in ``policy`` for ``machine`` (platform.machine()),
    as (code, jt, jf, k) tuples.

    ``processes``: fork allowed (the zygote, an --ik-cmd program); ``exec_``: execve and
    pipes allowed (an --ik-cmd program). Another ABI (i386 ``int 0x80``, x32) is refused
    whole. Each allowed call is one ``jeq nr`` followed by its verdict, so no jump is long.
    Raises KeyError for an unknown architecture.
    """
    index, audit_arch = _numbers.ARCHES[machine]
    denied = _deny(policy.DEFAULT_ERRNO)
    numbers = {
        name: pair[index] for name, pair in _numbers.NUMBERS.items() if pair[index] is not None
    }
    prog = [(_LD, 0, 0, _ARCH), (_JEQ, 1, 0, audit_arch), denied, (_LD, 0, 0, _NR)]
    if machine == "x86_64":
        prog += [(_JSET, 0, 1, _X32_BIT), denied]
    allowed = list(policy.SYSCALLS_ALLOWED)
    allowed += list(policy.SYSCALLS_FORK) if processes else []
    allowed += list(policy.SYSCALLS_EXEC) if exec_ else []
    rules: list[tuple[str, list[tuple]]] = [(n, [(_RET, 0, 0, _ALLOW)]) for n in allowed]
    rules += [(n, [_deny(e)]) for n, e in policy.SYSCALLS_ERRNO.items()]
    rules += [(n, _args_equal(c, denied)) for n, c in policy.SYSCALLS_SELF_ONLY.items()]
    rules += [(n, _flags_rule(i, denied)) for n, i in policy.SYSCALLS_OPEN_FLAGS.items()]
    rules.append(("clone", _clone_rule(processes, denied)))
    for name, block in rules:
        if name in numbers:
            prog += [(_JEQ, 0, len(block), numbers[name]), *block]
    return prog + [denied]


def no_fork_program(machine: str) -> list[tuple]:
    """A second filter for the process that runs the tested code: no new process (fork,
    vfork, clone without CLONE_THREAD), no exec; threads stay allowed."""
    index, audit_arch = _numbers.ARCHES[machine]
    denied = _deny(policy.DEFAULT_ERRNO)
    prog = [(_LD, 0, 0, _ARCH), (_JEQ, 1, 0, audit_arch), denied, (_LD, 0, 0, _NR)]
    for name in (*policy.SYSCALLS_FORK, *policy.SYSCALLS_EXEC[:2]):
        nr = _numbers.NUMBERS[name][index]
        if nr is not None:
            prog += [(_JEQ, 0, 1, nr), denied]
    nr_clone = _numbers.NUMBERS["clone"][index]
    prog += [(_JEQ, 0, 3, nr_clone), (_LD, 0, 0, _ARGS), (_JSET, 1, 0, policy.CLONE_THREAD), denied]
    return prog + [(_RET, 0, 0, _ALLOW)]


def install_filter(prog: list[tuple], *, all_threads: bool = False) -> None:
    """Install the seccomp filter ``prog`` on this thread (``all_threads``: on every thread
    of the process, SECCOMP_FILTER_FLAG_TSYNC) after PR_SET_NO_NEW_PRIVS. Raises OSError
    when the kernel refuses."""
    import ctypes
    import platform

    class Filter(ctypes.Structure):
        _fields_ = [
            ("code", ctypes.c_uint16),
            ("jt", ctypes.c_uint8),
            ("jf", ctypes.c_uint8),
            ("k", ctypes.c_uint32),
        ]

    class Prog(ctypes.Structure):
        _fields_ = [("len", ctypes.c_ushort), ("filter", ctypes.POINTER(Filter))]

    filters = (Filter * len(prog))(*[Filter(*ins) for ins in prog])
    fprog = Prog(len(prog), filters)
    libc = _libc()
    if libc.prctl(_PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0):
        raise OSError(ctypes.get_errno(), "prctl(PR_SET_NO_NEW_PRIVS)")
    index = _numbers.ARCHES[platform.machine()][0]
    flags = _SECCOMP_FILTER_FLAG_TSYNC if all_threads else 0
    nr = _numbers.NUMBERS["seccomp"][index]
    if libc.syscall(nr, _SECCOMP_SET_MODE_FILTER, flags, ctypes.byref(fprog)) != 0:
        raise OSError(ctypes.get_errno(), "seccomp(SECCOMP_SET_MODE_FILTER)")


def forbid_processes() -> None:
    """Install `no_fork_program` on every thread of this process (raises OSError)."""
    import platform

    install_filter(no_fork_program(platform.machine()), all_threads=True)


# ---------------------------------------------------------------- capabilities
def _status_caps() -> dict[str, int]:
    """CapInh/CapPrm/CapEff/CapBnd/CapAmb of this process (from /proc; {} where unknown)."""
    try:
        with open("/proc/self/status") as f:
            lines = f.read().splitlines()
    except OSError:
        return {}
    return {
        k: int(v, 16) for k, _, v in (ln.partition(":\t") for ln in lines) if k.startswith("Cap")
    }


def drop_capabilities() -> bool:
    """Drop every capability of this process: bounding and ambient sets, securebits set and
    locked (uid 0 gains nothing back), then capset to nothing. True when /proc shows all
    five sets empty afterwards, or the effective, permitted and ambient ones empty where
    the bounding set cannot be dropped (a plain user without a user namespace: with
    PR_SET_NO_NEW_PRIVS an exec gains nothing either)."""
    import ctypes

    libc = _libc()
    for cap in range(policy.LAST_CAP_GUESS + 1):
        if libc.prctl(_PR_CAPBSET_DROP, cap, 0, 0, 0) != 0 and ctypes.get_errno() == 22:
            break  # EINVAL: past the last capability of this kernel
    libc.prctl(_PR_CAP_AMBIENT, _PR_CAP_AMBIENT_CLEAR_ALL, 0, 0, 0)
    libc.prctl(_PR_SET_SECUREBITS, _SECUREBITS_LOCKED, 0, 0, 0)
    header = (ctypes.c_uint32 * 2)(0x20080522, 0)  # _LINUX_CAPABILITY_VERSION_3, this process
    data = (ctypes.c_uint32 * 6)()  # effective, permitted, inheritable x 2 words: all zero
    libc.capset(header, data)
    caps = _status_caps()
    if not caps:
        return False
    held = (
        caps.get("CapEff", 1)
        | caps.get("CapPrm", 1)
        | caps.get("CapAmb", 0)
        | caps.get("CapInh", 0)
    )
    return held == 0


# ---------------------------------------------------------------- applying the plan


def apply_plan(
    plan: dict,
    *,
    network_namespace: bool,
    user_namespace: bool = False,
    threads: int,
    fork_kind: bool = False,
    program: bool = False,
    memory_mb: float | None = None,
) -> tuple[dict, ImportGuard | None]:
    """Confine this process as ``plan`` says; (report, the import guard or None).

    Call it single-threaded (``threads`` == 1: Landlock restricts the calling thread and
    what it starts, not other threads) and before the tested code runs.
    ``network_namespace``/``user_namespace``: whether ``worker.isolate`` made them.
    ``fork_kind``: the worker is a fork of ikcheck (the reference is in its memory);
    ``program``: an --ik-cmd launcher about to exec (no import guard survives the exec:
    the files are what is hidden; the program may fork and exec); ``memory_mb``: the
    RLIMIT_AS of every process of the sandbox (None: no memory bound).
    The tested code itself must then run in a process that called `forbid_processes`
    (the zygote's call processes do): the report counts on it.
    """
    import platform

    off = list(plan.get("off", []))
    mechanisms: list[str] = []
    notes: list[str] = []
    if user_namespace:
        mechanisms.append("user-namespace")
    if network_namespace:
        mechanisms.append("network-namespace")
    capless = False
    if "caps" in off:
        notes.append("capabilities not dropped (switched off)")
    elif sys.platform.startswith("linux"):
        capless = drop_capabilities()
        mechanisms += ["capabilities-dropped"] if capless else []
        notes += [] if capless else ["capabilities could not all be dropped"]
    guard = None
    if "import-guard" not in off and not program:
        guard = ImportGuard(plan["forbid"], plan.get("context", "grading"))
        sys.meta_path.insert(0, guard)
        mechanisms.append("import-guard")
    for name in list(sys.modules):
        if name.partition(".")[0] in plan["forbid"] and not fork_kind:
            del sys.modules[name]
    abi = _abi_in_use(off)
    landlock = False
    if "landlock" in off:
        notes.append("landlock switched off")
    elif abi == 0:
        notes.append("no landlock in this kernel")
    elif threads != 1:
        notes.append(f"not single-threaded ({threads} threads): landlock not applied")
    else:
        try:
            mechanisms += _landlock(plan, abi, off)
            landlock = True
        except OSError as exc:
            notes.append(f"landlock refused: {exc}")
    seccomp = False
    if "seccomp" in off:
        notes.append("seccomp switched off")
    elif platform.machine() not in _numbers.ARCHES:
        notes.append(f"no seccomp policy for {platform.machine()}")
    elif threads == 1 and sys.platform.startswith("linux"):
        try:
            prog = seccomp_program(platform.machine(), processes=True, exec_=program)
            install_filter(prog)
            seccomp = True
            mechanisms.append("seccomp-allow-list")
        except OSError as exc:
            notes.append(f"seccomp refused: {exc}")
    set_undumpable()  # its own memory: other processes of a user namespace cannot read it
    memory = bool(memory_mb) and seccomp and landlock and not program
    if plan.get("write_on_memory_fs"):
        memory = False
        notes.append(
            "the temporary folder is on tmpfs: files written there are memory no limit counts"
        )
    if program:
        notes.append("an --ik-cmd program may start processes, each with its own memory limit")
    # truncation, which Landlock checks from ABI 3 on, seccomp refuses anyway (policy)
    filesystem = landlock and (abi >= 3 or seccomp)
    if landlock and not filesystem:
        notes.append(f"Landlock ABI {abi} does not check truncation, and seccomp is off")
    report = {
        "filesystem": filesystem,
        "signals": landlock and "landlock-scope-signal" in mechanisms,
        "ptrace": landlock or seccomp,
        "processes": seccomp,
        "network": bool(network_namespace) or seccomp,
        "local_sockets": seccomp,
        "capabilities": capless and seccomp,
        "memory": memory,
        "reference_hidden": landlock and (guard is not None or program) and not fork_kind,
        "mechanisms": mechanisms,
    }
    if notes:
        report["notes"] = notes
    return report, guard


def set_undumpable() -> None:
    """prctl(PR_SET_DUMPABLE, 0) for this process (Linux; nothing elsewhere): a process in
    a user namespace cannot ptrace it even under the same uid, and it writes no core."""
    if sys.platform.startswith("linux"):
        try:
            _libc().prctl(_PR_SET_DUMPABLE, 0, 0, 0, 0)
        except (OSError, AttributeError):
            pass


def unconfined_report(why: str) -> dict:
    """The report of a worker that was not confined at all."""
    return {**dict.fromkeys(PROTECTIONS, False), "mechanisms": [], "notes": [why]}
