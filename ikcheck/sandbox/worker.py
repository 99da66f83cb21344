"""The child side of ``ikcheck.target``: the process that runs a tested IK implementation.

ikcheck never runs the tested code in its own process. ``target.run_target`` starts this
file as a fresh interpreter (``python -u -X faulthandler -c BOOT worker.py CMD_FD RES_FD
START_JSON``; `BOOT` runs this file as a script) in its own session and temporary working
directory, with stdin on ``/dev/null`` and stdout/stderr on pipes that the parent drains
and summarises. Two further pipes carry the protocol, so nothing the tested code prints
can stall or corrupt it. Before loading the tested code it arranges to die with ikcheck
(PR_SET_PDEATHSIG), adopts orphans (PR_SET_CHILD_SUBREAPER, so ikcheck can find and kill
detached children), moves into an empty network namespace where Linux allows, and sets
resource limits (``set_limits``): all of it, and importing numpy, as soon as it starts,
with what START_JSON says (``child_main``); the rest waits for ``M_INIT``.

Protocol (all integers little-endian). Every message is a frame ``<I body length> <B type>
body``.

parent -> worker (trusted):
    ``M_INIT``  JSON: what to load, the robot dict, the confinement plan.
    ``M_CHUNK`` ``<III generation first count>`` then ``count`` poses as raw float64, shape
                (count, 4, 4), row-major.
    ``M_CHUNK_Q0`` the same, followed by ``count`` start configurations as raw float64,
                shape (count, n): the ``q0`` of ``f(T, robot, q0)``.

worker -> parent (untrusted: the tested code can write to these fds; the parent checks
every frame and never unpickles anything):
    ``R_CONFINED`` JSON: what ``confine.apply_plan`` put in force; sent before the tested
                  code loads (so it cannot forge it: the parent takes the first one only)
    ``R_LOADED``  JSON ``{"nargs": 1|2|3, "zygote": bool, "network": bool, "seconds": s,
                  "import_seconds": s}`` (the last: importing the tested code itself)
    ``R_LOADERR`` UTF-8 one-line reason
    ``R_OK``      ``<IIdI generation index seconds k>`` then k*n float64 (shape (k, n))
    ``R_CRASH``   ``<IId generation index seconds>`` then a UTF-8 message
    ``R_INVALID`` same layout as ``R_CRASH``
    ``R_FORKED``  ``<II generation pid>``: a fresh call process has loaded the tested
                  code and serves from now on (it imports it again: the parent sends it
                  poses, and counts their time, only from this frame on)
    ``R_DIED``    ``<Ii generation wait_status>``: that call process is gone

After loading, the worker becomes a *zygote* when it is single-threaded: it forks one call
process at a time (generation 1, 2, ...) that serves the calls; when a call process dies
(``os._exit``, a segfault, the memory limit, a kill after a timeout) the zygote reports it
and forks the next one from the freshly loaded state, which costs milliseconds instead of a
new interpreter and new imports. A call process skips chunks that carry another
generation's number, so poses sent to a dead one are never run twice.

Each call gets a fresh writable float64 T of shape (4, 4), for ``f(T, robot)`` a fresh copy
of the robot dict, and for ``f(T, robot, q0)`` also a fresh float64 start configuration of
shape (n,) (None when the run gives none). The worker times each call itself
(``time.perf_counter``) and converts the result to a float64 (k, n) array with strict
checks before sending raw numbers (all but finiteness, which the parent checks on every
result it receives).

``worker.py --exec STATUS_FD CONFIG_JSON -- PROGRAM ARGS...`` is the launcher for
``--ik-cmd``: it applies the same limits, then ``execvp``s the program (see ``exec_main``).

This module imports only the standard library at the top; numpy is imported after the
process is isolated (unsharing a network namespace needs a single-threaded process).
"""

from __future__ import annotations

import json
import os
import struct
import sys
import time

if (
    __name__ == "__main__"
    and sys.path
    and os.path.abspath(sys.path[0]) == os.path.dirname(os.path.abspath(__file__))
):
    # Run as a script, Python put ikcheck/ itself first on sys.path: the tested code must
    # not import ikcheck's internals (robot.py, ...) as top-level modules by accident.
    del sys.path[0]

#: How ikcheck starts this file: ``python [flags] -c BOOT /path/worker.py ARGS...``. A
#: file run as a script is compiled at every start (~6 ms of CPU); run through its loader
#: it comes from its ``__pycache__`` where one is there (an installed package). It runs in
#: ``__main__`` as a script would: the same ``sys.argv`` (the file, then ARGS), ``__file__``,
#: and ``sys.path`` (without the ``''`` that ``-c`` puts first: the working folder).
BOOT = (
    "import sys\n"
    "from importlib.machinery import SourceFileLoader as L\n"
    "if sys.path and sys.path[0] == '': del sys.path[0]\n"
    "sys.argv = sys.argv[1:]; __file__ = sys.argv[0]\n"
    "exec(L('__main__', __file__).get_code('__main__'))"
)

# ---- framing -------------------------------------------------------------------------
FRAME_HEAD = struct.Struct("<IB")
CHUNK_HEAD = struct.Struct("<III")
OK_HEAD = struct.Struct("<IIdI")
#: FRAME_HEAD and OK_HEAD in one (the worker packs an R_OK frame's heads at once).
OK_FRAME_HEAD = struct.Struct("<IBIIdI")
MSG_HEAD = struct.Struct("<IId")
FORKED_BODY = struct.Struct("<II")
DIED_BODY = struct.Struct("<Ii")

M_INIT, M_CHUNK, M_CHUNK_Q0 = 1, 2, 3
R_LOADED, R_LOADERR, R_OK, R_CRASH, R_INVALID, R_FORKED, R_DIED = 11, 12, 13, 14, 15, 16, 17
R_CONFINED = 18

#: Bytes of one pose on the wire: 16 float64.
POSE_BYTES = 16 * 8
#: At most this many solutions per call; more is an invalid output. A 6-DOF arm has at
#: most 16 configurations; even every in-limit 2 pi turn of each stays far below this.
MAX_SOLUTIONS = 4096
#: Messages (crash text, reasons) are cut to this many characters.
MAX_MESSAGE_CHARS = 1200
#: Frames of the tested code's traceback kept in a crash message.
TRACE_FRAMES = 4
#: A call process exits with this status when the parent closed the command pipe.
EXIT_EOF = 86
#: A call process exits with this status when the tested code failed to load.
EXIT_LOADERR = 88
#: Exit status of the --exec launcher when the program cannot be started.
EXIT_EXEC_FAILED = 127
#: RLIMIT_FSIZE of the worker: no single file written larger than this (bytes). An IK has
#: no reason to write big files; this stops one from filling the disk.
FSIZE_LIMIT = 64 * 2**20
#: RLIMIT_NPROC headroom: processes the worker's user may start beyond those running.
NPROC_HEADROOM = 64

_CLONE_NEWUSER = 0x10000000
_CLONE_NEWNET = 0x40000000
_PR_SET_PDEATHSIG = 1
_PR_SET_CHILD_SUBREAPER = 36


def frame(kind: int, body: bytes) -> bytes:
    """One protocol frame: length, type, body."""
    return FRAME_HEAD.pack(len(body), kind) + body


def init_body(load: dict, robot_dict: dict, n: int, confinement: dict | None) -> bytes:
    """The body of the M_INIT of a worker loading ``load`` (``specs.spec_from_string``'s
    instructions; what only the parent holds is left out) for a robot of ``n`` joints given
    to the tested code as ``robot_dict``, with the confinement plan ``confinement`` (None:
    unconfined): JSON bytes."""
    init = {k: v for k, v in load.items() if k not in ("func", "fallback")}
    init.update(robot=robot_dict, n=n, confine=confinement)
    return json.dumps(init).encode()


def write_all(fd: int, data: bytes) -> None:
    """Write every byte of ``data`` to ``fd`` (blocking)."""
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view) :]


def _read_exact(fd: int, size: int) -> bytes | None:
    parts = []
    while size:
        part = os.read(fd, size)
        if not part:
            return None
        parts.append(part)
        size -= len(part)
    return b"".join(parts)


def read_frame(fd: int) -> tuple[int, bytes] | None:
    """The next frame from ``fd`` as (type, body); None at end of file."""
    head = _read_exact(fd, FRAME_HEAD.size)
    if head is None:
        return None
    size, kind = FRAME_HEAD.unpack(head)
    body = _read_exact(fd, size) if size else b""
    return None if body is None else (kind, body)


def short(text: str, limit: int = MAX_MESSAGE_CHARS) -> str:
    """``text`` cut to ``limit`` characters, with an ellipsis when cut."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


# ---- isolation -----------------------------------------------------------------------
def isolate_network() -> bool:
    """Move this process into a new, empty network namespace; True when that worked.

    Linux only. Root can unshare the network namespace directly; another user first
    unshares a user namespace mapping its own uid and gid. Must run while the process is
    single-threaded (before numpy starts any thread). Fails quietly (returns False) where
    the kernel or the container does not allow it. (The grading worker's own isolation;
    a confined target worker uses `isolate`.)
    """
    if not sys.platform.startswith("linux") or _switched_off("userns"):
        return False
    try:
        if os.geteuid() == 0:
            return _unshare(_CLONE_NEWNET)
        return _own_user_namespace(_CLONE_NEWNET)
    except Exception:
        return False


def isolate(network_off: bool) -> dict:
    """A confined worker's namespaces: a user namespace of its own, root or not (so that
    dropping every capability in it leaves none of the host's), with an empty network
    namespace when ``network_off``. {"userns": made, "network": empty network namespace}.

    Where no user namespace can be made, root still gets the network namespace alone
    (the capabilities are then dropped in the host's namespace). Linux only; must run
    single-threaded; never raises."""
    done = {"userns": False, "network": False}
    if not sys.platform.startswith("linux") or _switched_off("userns"):
        return done
    net = _CLONE_NEWNET if network_off else 0
    try:
        if _own_user_namespace(net):
            return {"userns": True, "network": bool(net)}
        if net and os.geteuid() == 0:
            done["network"] = _unshare(net)
    except Exception:
        pass
    return done


def _switched_off(name: str) -> bool:
    off = os.environ.get("IKCHECK_SANDBOX_OFF", "")  # confine.OFF_ENV (forced fallbacks)
    return name in (part.strip() for part in off.split(","))


def _unshare(flags: int) -> bool:
    import ctypes

    return ctypes.CDLL(None, use_errno=True).unshare(flags) == 0


def _own_user_namespace(extra: int) -> bool:
    """unshare a user namespace (and ``extra`` namespaces) mapping this uid and gid to
    themselves; False when the kernel refuses."""
    uid, gid = os.geteuid(), os.getegid()
    if not _unshare(_CLONE_NEWUSER | extra):
        return False
    for name, text in (
        ("setgroups", "deny"),
        ("uid_map", f"{uid} {uid} 1"),
        ("gid_map", f"{gid} {gid} 1"),
    ):
        try:
            with open(f"/proc/self/{name}", "w") as f:
                f.write(text)
        except OSError:
            pass
    return True


def die_with_parent() -> None:
    """Linux: be SIGKILLed when the parent ends (prctl PR_SET_PDEATHSIG), so a worker
    never outlives an ikcheck that was itself killed. Kept across execve (--ik-cmd)."""
    if not sys.platform.startswith("linux"):
        return
    parent = os.getppid()
    try:
        import ctypes
        import signal

        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    except Exception:
        return
    if os.getppid() != parent:  # it ended before the prctl took effect
        os._exit(EXIT_EOF)


def become_subreaper() -> None:
    """Linux: adopt orphaned descendants (prctl PR_SET_CHILD_SUBREAPER), so children the
    tested code detached (setsid, double fork) stay in this process's tree, where ikcheck
    finds and kills them."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0)
        except Exception:
            pass


def _user_tasks() -> int:
    """Tasks (processes and threads) of this real uid, from /proc; 0 when unknown."""
    uid = str(os.getuid())
    count = 0
    try:
        names = os.listdir("/proc")
    except OSError:
        return 0
    for name in names:
        if not name.isdigit():
            continue
        try:
            with open(f"/proc/{name}/status") as f:
                status = f.read()
        except OSError:
            continue
        fields = dict(line.split(":", 1) for line in status.splitlines() if ":" in line)
        if fields.get("Uid", "").split()[:1] == [uid]:
            count += int(fields.get("Threads", "1").strip() or 1)
    return count


def set_limits(memory_mb: float | None) -> None:
    """Resource limits for this process and its children (POSIX; ignored elsewhere).

    No core files; no file larger than ``FSIZE_LIMIT``; a cap on new processes
    (``NPROC_HEADROOM`` beyond the user's current count: a fork bomb fails instead of
    exhausting the machine; not enforced for root by the kernel); and the address space
    (``memory_mb`` MiB, RLIMIT_AS) when given.
    """
    try:
        import resource
    except ImportError:
        return
    cap_limit(resource.RLIMIT_CORE, 0)
    cap_limit(resource.RLIMIT_FSIZE, FSIZE_LIMIT)
    if hasattr(resource, "RLIMIT_NPROC"):
        tasks = _user_tasks()
        if tasks:
            cap_limit(resource.RLIMIT_NPROC, tasks + NPROC_HEADROOM)
    if memory_mb:
        cap_limit(resource.RLIMIT_AS, int(memory_mb * 2**20))


def cap_limit(which: int, value: int) -> None:
    """Lower the soft limit ``which`` (a ``resource.RLIMIT_*``) to ``value``, never above the
    hard limit; quietly nothing where the system refuses."""
    import resource

    try:
        soft, hard = resource.getrlimit(which)
        if hard != resource.RLIM_INFINITY:
            value = min(value, hard)
        resource.setrlimit(which, (value, hard))
    except (ValueError, OSError):
        pass


#: An fd on /proc/self/task opened before confinement (Landlock grants no /proc folder).
_TASK_DIR_FD = -1


def thread_count() -> int:
    """Threads of this process (Linux /proc; 1 where unknown)."""
    try:
        return len(os.listdir(_TASK_DIR_FD if _TASK_DIR_FD >= 0 else "/proc/self/task"))
    except OSError:
        return 1


def _load_confine():
    """ikcheck/sandbox/confine.py as a private module (ikcheck itself stays unimportable)."""
    import importlib.util

    if "_ikcheck_confine" in sys.modules:
        return sys.modules["_ikcheck_confine"]
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "confine.py")
    spec = importlib.util.spec_from_file_location("_ikcheck_confine", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    sys.modules["_ikcheck_confine"] = module
    return module


def confine(plan: dict | None, spaces: dict, fork_kind: bool, memory_mb=None, program=False):
    """Apply the parent's confinement plan (None: report that there is none); returns
    (report dict, import guard or None). ``spaces``: what `isolate` made."""
    global _TASK_DIR_FD
    try:
        _TASK_DIR_FD = os.open("/proc/self/task", os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
    except (OSError, AttributeError):
        _TASK_DIR_FD = -1
    if plan is None:
        return None, None
    module = _load_confine()
    try:
        return module.apply_plan(
            plan,
            network_namespace=spaces.get("network", False),
            user_namespace=spaces.get("userns", False),
            threads=thread_count(),
            fork_kind=fork_kind,
            program=program,
            memory_mb=memory_mb,
        )
    except Exception as exc:  # never lose the run: report it unconfined
        return module.unconfined_report(f"confinement failed: {exc}"), None


def forbid_processes(report: dict | None) -> None:
    """In the process about to run the tested code: no fork, no exec from now on (every
    thread), where the confinement has seccomp. Raises LoadError when that fails, so the
    tested code never runs with less than the report says."""
    if not report or "seccomp-allow-list" not in report.get("mechanisms", []):
        return
    try:
        _load_confine().forbid_processes()
    except Exception as exc:
        raise LoadError(f"confinement failed: {exc}") from None


# ---- loading the tested function --------------------------------------------------------
#: The seed of the random generators with a global state the tested code may use: the
#: standard library's ``random`` and numpy's legacy ``numpy.random`` (``np.random.rand``,
#: ``np.random.uniform``: random restarts of a numerical IK). Each call process starts them
#: from it (`seed_random_modules`), so a grade of such code is the same at every run.
RANDOM_SEED = 0
#: The modules `seed_random_modules` seeds, each through its ``seed`` function.
SEEDED_MODULES = ("random", "numpy.random")


class _SeededImports:
    """A ``sys.meta_path`` finder adding one step to the import of `SEEDED_MODULES`: their
    ``seed(RANDOM_SEED)`` right after their own code ran (each would otherwise seed itself
    from the operating system). The other finders find them and their own loaders load
    them; the module keeps its own loader."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname not in SEEDED_MODULES:
            return None
        for finder in sys.meta_path:
            find = getattr(finder, "find_spec", None) if finder is not self else None
            spec = find(fullname, path, target) if find is not None else None
            if spec is not None:
                if spec.loader is not None:
                    spec.loader = _SeedAfterLoading(spec.loader)
                return spec
        return None


class _SeedAfterLoading:
    """The loader of a `SEEDED_MODULES` module with the seeding added (see `_SeededImports`)."""

    def __init__(self, loader) -> None:
        self.loader = loader

    def create_module(self, spec):
        create = getattr(self.loader, "create_module", None)
        return create(spec) if create is not None else None

    def exec_module(self, module) -> None:
        module.__loader__ = self.loader
        if module.__spec__ is not None:
            module.__spec__.loader = self.loader
        self.loader.exec_module(module)
        module.seed(RANDOM_SEED)


def seed_random_modules() -> None:
    """Seed `SEEDED_MODULES` with `RANDOM_SEED`: those already imported now, the others when
    the tested code imports them. Randomness drawn from the operating system (numpy's
    ``default_rng()`` without a seed, ``os.urandom``, ``secrets``) stays its own."""
    for name in SEEDED_MODULES:
        module = sys.modules.get(name)
        if module is not None and callable(getattr(module, "seed", None)):
            module.seed(RANDOM_SEED)
    sys.meta_path.insert(0, _SeededImports())


class LoadError(Exception):
    """The tested implementation cannot be loaded; the text is a one-line reason."""


def _tested_frames(tb, skip_file: str) -> list[str]:
    import traceback

    frames = [f for f in traceback.extract_tb(tb) if f.filename != skip_file]
    importlib_noise = ("<frozen importlib", "importlib/__init__")
    frames = [f for f in frames if not any(s in f.filename for s in importlib_noise)]
    return [f"{os.path.basename(f.filename)}:{f.lineno} in {f.name}" for f in frames]


def describe_exception(exc: BaseException) -> str:
    """``Type: text`` and the last frames of the tested code's traceback, one per line."""
    try:
        try:
            text = str(exc)
        except Exception:
            text = "<unprintable>"
        lines = [f"{type(exc).__name__}: {short(text, 400)}" if text else type(exc).__name__]
        frames = _tested_frames(exc.__traceback__, __file__)
        lines += ["  at " + f for f in frames[-TRACE_FRAMES:]]
        return short("\n".join(lines))
    except MemoryError:
        return "MemoryError"


def _load_exception(exc: BaseException, what: str) -> LoadError:
    if isinstance(exc, SyntaxError):
        where = os.path.basename(exc.filename or what)
        return LoadError(f"syntax error in {where} line {exc.lineno}: {exc.msg}")
    if isinstance(exc, SystemExit):
        return LoadError(f"{what} called sys.exit({exc.code!r}) while loading")
    lines = describe_exception(exc).split("\n")
    at = f" ({lines[-1].strip()})" if len(lines) > 1 else ""
    return LoadError(f"{what} failed to import: {lines[0]}{at}")


def _module_name(path: str) -> str:
    stem = os.path.splitext(os.path.basename(path))[0]
    taken = stem in sys.modules or stem in getattr(sys, "stdlib_module_names", ())
    if stem.isidentifier() and not taken:
        return stem
    return "_ikcheck_target_" + "".join(c if c.isalnum() else "_" for c in stem)


def load_function(init: dict, guard=None):
    """The tested callable named by ``init`` (kind file|module), or raise LoadError.

    ``guard``: the import guard; a load that failed on a forbidden import says so."""
    try:
        return _load_function(init)
    except LoadError as exc:
        hidden = (init.get("confine") or {}).get("hidden", {})
        name = guard.blamed(exc.__context__, hidden) if guard is not None else None
        if name is None:
            raise
        what = os.path.basename(init.get("path", "")) or init.get("module", "the code")
        raise LoadError(f"{what} {guard.message(name)}") from None


def _load_function(init: dict):
    import importlib
    import importlib.util

    for entry in reversed(init.get("sys_path", [])):
        if entry not in sys.path:
            sys.path.insert(0, entry)
    attr = init["attr"]
    if init["kind"] == "file":
        path = init["path"]
        what = os.path.basename(path)
        name = _module_name(path)
        spec = importlib.util.spec_from_file_location(name, path)
        if spec is None or spec.loader is None:
            raise LoadError(f"{what} is not a Python file")
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        try:
            spec.loader.exec_module(module)
        except BaseException as exc:  # the tested code may raise anything, even SystemExit
            raise _load_exception(exc, what) from None
    else:
        what = init["module"]
        try:
            module = importlib.import_module(what)
        except ModuleNotFoundError as exc:
            if exc.name and (what == exc.name or what.startswith(exc.name + ".")):
                raise LoadError(f"no module named {exc.name!r}") from None
            raise _load_exception(exc, what) from None
        except BaseException as exc:
            raise _load_exception(exc, what) from None
    obj = module
    for part in attr.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            names = sorted(
                k
                for k, v in vars(module).items()
                if callable(v)
                and not k.startswith("_")
                and getattr(v, "__module__", None) == module.__name__
            )
            hint = f" (it defines: {', '.join(names[:8])})" if names else ""
            raise LoadError(f"{what} has no function {attr!r}{hint}") from None
        except BaseException as exc:
            raise _load_exception(exc, what) from None
    if not callable(obj):
        raise LoadError(f"{attr!r} in {what} is not callable (it is a {type(obj).__name__})")
    return obj


def positional_arity(func) -> int:
    """How to call ``func``: 3 for ``f(T, robot, q0)``, 2 for ``f(T, robot)``, 1 for ``f(T)``.

    3 when it has a third positional parameter that is required or named ``q0`` (so an
    existing ``ik(T, robot, tol=1e-9)`` keeps being called with two); 2 when it accepts
    two positional arguments (two parameters or ``*args``); else 1. Raises LoadError when
    it cannot take even one positional argument, or requires more than three.
    """
    import inspect

    try:
        sig = inspect.signature(func)
    except (TypeError, ValueError):
        return 1  # no signature (some builtins): call f(T)
    params = list(sig.parameters.values())
    positional = [p for p in params if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    required = [p for p in positional if p.default is p.empty]
    if not positional and not any(p.kind is p.VAR_POSITIONAL for p in params):
        raise LoadError(
            "the function takes no positional argument; expected f(T), f(T, robot) or"
            " f(T, robot, q0)"
        )
    if len(required) > 3:
        raise LoadError(
            f"the function requires {len(required)} positional arguments; "
            "expected f(T), f(T, robot) or f(T, robot, q0)"
        )
    if len(positional) >= 3 and (len(required) == 3 or positional[2].name == "q0"):
        return 3
    if any(p.kind is p.VAR_POSITIONAL for p in params):
        return 2
    return 2 if len(positional) >= 2 else 1


# ---- checking one result -----------------------------------------------------------------
def check_solutions(np, result, n: int, finite: bool = True):
    """``result`` as a float64 array of shape (k, n), or a string saying what is wrong.

    Accepts numpy arrays, objects numpy converts through ``__array__`` (torch, jax, pandas)
    and (nested) lists/tuples of real numbers; k = 0 may be an empty list or an array of
    shape (0,) or (0, n). Rejects None, strings, other objects, booleans, complex numbers,
    ragged lists, any other shape, and (``finite``) NaN and inf. ``serve`` passes
    ``finite=False``: the parent checks every result it receives anyway (the result pipe
    is untrusted), with the same message (``nonfinite_message``), so the worker, whose
    time per call is on the critical path of a run, does not check twice.
    """
    if isinstance(result, np.ndarray):
        a = result
    elif hasattr(type(result), "__array__"):
        a = np.asarray(result)
    elif isinstance(result, (list, tuple)):
        if len(result) == 0:
            return np.empty((0, n))
        try:
            a = np.asarray(result)
        except Exception as exc:
            return f"a ragged or non-numeric list ({short(str(exc), 200)}); expected shape (k, {n})"
    else:
        return f"returned a {type(result).__name__}, expected an array of shape (k, {n})"
    if a.dtype.kind not in "iuf":
        kind = {
            "U": "strings",
            "S": "bytes",
            "O": "Python objects (ragged or non-numeric)",
            "b": "booleans",
            "c": "complex numbers",
        }.get(a.dtype.kind, f"dtype {a.dtype}")
        return f"an array of {kind}, expected real numbers of shape (k, {n})"
    if a.ndim == 1 and a.shape[0] == 0:
        return np.empty((0, n))
    if a.ndim != 2 or a.shape[1] != n:
        return f"shape {tuple(a.shape)}, expected (k, {n})"
    if a.shape[0] > MAX_SOLUTIONS:
        return f"{a.shape[0]} solutions, more than the {MAX_SOLUTIONS} accepted"
    if a.dtype != np.float64:
        a = a.astype(np.float64)
    if finite and not np.isfinite(a).all():  # (never raises nor warns, whatever np.seterr says)
        return nonfinite_message(np, a)
    return a  # only read (its bytes are sent); may be the tested code's own array


def nonfinite_message(np, a) -> str:
    """What is wrong with solutions ``a`` (k, n) that hold a NaN or an inf."""
    finite = np.isfinite(a).all(axis=1)
    return f"NaN or inf in solution {int(np.argmin(finite))} of {a.shape[0]}"


def drop_empty_slots(np, a):
    """Solutions ``a`` (k, n) holding a NaN or an inf, without their empty slots: a fixed-slot
    IK (8 rows for a PUMA or a UR arm, as opw_kinematics) fills the slot of a configuration
    that does not exist with NaN. Returns (the other rows (k', n), how many rows were
    entirely NaN), or None when a NaN or an inf is anywhere else (an invalid output)."""
    empty = np.isnan(a).all(axis=1)
    rest = a[~empty]
    if not np.isfinite(rest).all():
        return None
    return rest, int(empty.sum())


# ---- serving calls --------------------------------------------------------------------
def fresh_copier(template):
    """A function returning a fresh deep copy of ``template`` (JSON-like: dicts with str
    keys, lists, immutable scalars) at each call.

    The copy is one generated expression that rebuilds every dict and list and shares the
    immutable leaves, e.g. ``{**R, 'base': [R['base'][0][:], ...], ...}``: about twice as
    fast as ``marshal.loads`` and five times ``copy.deepcopy``, which matters at one copy
    per call. The expression is built from the worker's own robot dict (keys by ``repr``),
    never from anything the tested code produced.
    """
    mutable = (dict, list)

    def expr(x, name: str) -> str:
        if type(x) is dict:
            parts = [
                f", {k!r}: {expr(v, f'{name}[{k!r}]')}" for k, v in x.items() if type(v) in mutable
            ]
            return "{**" + name + "".join(parts) + "}"
        if type(x) is list:
            if all(type(v) not in mutable for v in x):
                return f"{name}[:]"
            return "[" + ", ".join(expr(v, f"{name}[{i}]") for i, v in enumerate(x)) + "]"
        return name

    build = eval("lambda R: " + expr(template, "R"))  # noqa: S307 - see the docstring
    return lambda: build(template)


def serve(np, func, nargs: int, robot: dict, n: int, cmd_fd: int, res_fd: int, gen: int) -> None:
    """Run calls for generation ``gen`` until the command pipe closes."""
    fresh_robot = fresh_copier(robot)
    perf = time.perf_counter
    write = os.write
    ok_head = OK_FRAME_HEAD.pack
    ok_size = OK_HEAD.size
    ndarray, float64 = np.ndarray, np.dtype(np.float64)
    out_flush = sys.stdout.flush
    while True:
        msg = read_frame(cmd_fd)
        if msg is None:
            os._exit(EXIT_EOF)
        kind, body = msg
        if kind != M_CHUNK and kind != M_CHUNK_Q0:
            continue
        g, first, count = CHUNK_HEAD.unpack_from(body)
        if g != gen:
            continue  # sent to a call process that died: the parent resends
        poses = np.frombuffer(body, np.float64, count * 16, CHUNK_HEAD.size).reshape(count, 4, 4)
        starts = None
        if kind == M_CHUNK_Q0:
            offset = CHUNK_HEAD.size + count * POSE_BYTES
            starts = np.frombuffer(body, np.float64, count * n, offset).reshape(count, n)
        # One loop per call form, so a call pays for no test of the form (the calls are
        # ikcheck's critical path: every step here is per call).
        for i in range(first, first + count):
            T = poses[i - first].copy()
            if nargs == 1:
                t0 = perf()
                try:
                    result = func(T)
                    seconds = perf() - t0
                except BaseException as exc:  # the tested code may raise anything
                    seconds = perf() - t0
                    text = describe_exception(exc)
                    del exc
                    _send_message(res_fd, R_CRASH, gen, i, seconds, text)
                    continue
            else:
                given = fresh_robot()
                q0 = None if nargs == 2 or starts is None else starts[i - first].copy()
                t0 = perf()
                try:
                    result = func(T, given) if nargs == 2 else func(T, given, q0)
                    seconds = perf() - t0
                except BaseException as exc:
                    seconds = perf() - t0
                    text = describe_exception(exc)
                    del exc
                    _send_message(res_fd, R_CRASH, gen, i, seconds, text)
                    continue
            if (
                type(result) is ndarray
                and result.dtype is float64
                and result.ndim == 2
                and result.shape[1] == n
                and result.shape[0] <= MAX_SOLUTIONS
            ):
                checked = result  # the common case, as check_solutions would pass it
            else:
                try:
                    checked = check_solutions(np, result, n, finite=False)
                except BaseException as exc:  # a hostile __array__, __len__, ...
                    why = describe_exception(exc).split("\n")[0]
                    checked = "could not read the output: " + why
                if isinstance(checked, str):
                    del result
                    _send_message(res_fd, R_INVALID, gen, i, seconds, short(checked))
                    continue
            del result
            raw = checked.tobytes()
            data = ok_head(ok_size + len(raw), R_OK, gen, i, seconds, checked.shape[0]) + raw
            done = write(res_fd, data)
            if done != len(data):
                write_all(res_fd, data[done:])
        try:
            out_flush()
        except Exception:
            pass


def _send_message(res_fd: int, kind: int, gen: int, index: int, seconds: float, text: str) -> None:
    """Send an R_CRASH or R_INVALID frame: call ``index`` of generation ``gen``, its time,
    why (``text``)."""
    payload = MSG_HEAD.pack(gen, index, seconds) + text.encode("utf-8", "replace")
    write_all(res_fd, FRAME_HEAD.pack(len(payload), kind) + payload)


def _ready(init: dict, preloaded, guard, report, res_fd: int, gen: int, info: dict):
    """In the process that serves the calls: forbid new processes, load the tested
    function (generation 1 reports R_LOADED or R_LOADERR); (func, nargs). A load that
    fails ends the process with EXIT_LOADERR."""
    try:
        forbid_processes(report)
        seed_random_modules()
        t_import = time.perf_counter()
        func = preloaded if preloaded is not None else load_function(init, guard)
        t_import = time.perf_counter() - t_import
        nargs = positional_arity(func)
    except LoadError as exc:
        text = str(exc)
    except BaseException as exc:
        text = "loading failed: " + describe_exception(exc).split("\n")[0]
    else:
        if gen == 1:
            done = {**info, "nargs": nargs, "seconds": time.perf_counter() - info["seconds"]}
            done["import_seconds"] = t_import
            write_all(res_fd, frame(R_LOADED, json.dumps(done).encode()))
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        except Exception:
            pass
        return func, nargs
    if gen == 1:
        write_all(res_fd, frame(R_LOADERR, short(text).encode("utf-8", "replace")))
    os._exit(EXIT_LOADERR)


def zygote(ready, robot, n, cmd_fd, res_fd, np, loaded) -> None:
    """Fork call processes one after the other; report each one's pid and its end.

    The zygote itself never runs the tested code: each call process loads it afresh
    (``ready``, after forbidding itself new processes), so what the tested code does at
    import or in a call cannot fork. A call process that ends before it has loaded in
    generation 1 ends the zygote the same way (its status is the load's). ``loaded``: a
    pipe (read, write) on which a call process says it has loaded."""
    import importlib.util  # noqa: F401  (what each call process loads with: imported once)
    import inspect  # noqa: F401
    import select
    import traceback  # noqa: F401

    parent = os.getppid()
    loaded_r, loaded_w = loaded
    gen = 0
    while os.getppid() == parent:
        gen += 1
        pid = os.fork()
        if pid == 0:
            try:
                os.close(loaded_r)
                os.setpgid(0, 0)
                die_with_parent()
                func, nargs = ready(gen)
                os.write(loaded_w, b"+")
                os.close(loaded_w)
                # loaded: the parent sends this generation's poses from now on
                write_all(res_fd, frame(R_FORKED, FORKED_BODY.pack(gen, os.getpid())))
                serve(np, func, nargs, robot, n, cmd_fd, res_fd, gen)
            finally:
                os._exit(EXIT_EOF)
        try:
            os.setpgid(pid, pid)
        except OSError:
            pass  # the child did it first, or already died
        while True:  # also reaps orphans (this is their subreaper)
            done, status = os.waitpid(-1, 0)
            if done == pid:
                break
        if gen == 1 and not _poll_byte(select, loaded_r):
            _end_like(status)
        if os.WIFEXITED(status) and os.WEXITSTATUS(status) in (EXIT_EOF, EXIT_LOADERR):
            break
        write_all(res_fd, frame(R_DIED, DIED_BODY.pack(gen, status)))
    os._exit(0)


def _poll_byte(select, fd: int) -> bool:
    """Whether ``fd`` has a byte to read now (without blocking); ``select``: the module."""
    return bool(select.select([fd], [], [], 0)[0]) and os.read(fd, 1) == b"+"


def _end_like(status: int) -> None:
    """End this process as the wait ``status`` of a child says: the same exit code, or
    killed by the same signal."""
    if os.WIFSIGNALED(status):
        import signal

        sig = os.WTERMSIG(status)
        signal.signal(sig, signal.SIG_DFL)
        os.kill(os.getpid(), sig)
    os._exit(os.WEXITSTATUS(status) if os.WIFEXITED(status) else 1)


def child_main(cmd_fd: int, res_fd: int, start: dict, preloaded=None) -> None:
    """The worker's life: isolate and limit itself, import numpy, read INIT, confine,
    report, load, serve. Never returns.

    ``start`` (the command line's START_JSON): ``confined`` (INIT will carry a
    confinement plan), ``no_network``, ``memory_mb``: what the steps before INIT need, so
    that they run as soon as the interpreter is up, whenever INIT comes (a worker started
    ahead of its run, ``prestart.py``, waits for it with numpy imported)."""
    for fd in (cmd_fd, res_fd):
        os.set_inheritable(fd, False)  # programs the tested code starts do not get them
    t0 = time.perf_counter()
    die_with_parent()
    become_subreaper()
    confined, memory_mb = bool(start.get("confined")), start.get("memory_mb")
    if confined:
        spaces = isolate(bool(start.get("no_network")))
    else:
        spaces = {"network": isolate_network() if start.get("no_network") else False}
    set_limits(memory_mb)
    try:
        import numpy as np
    except MemoryError:
        text = f"numpy cannot even be imported within the memory limit ({memory_mb} MB)"
        write_all(res_fd, frame(R_LOADERR, text.encode()))
        read_frame(cmd_fd)  # INIT: the parent's write of it never meets a closed pipe
        os._exit(0)
    msg = read_frame(cmd_fd)
    if msg is None or msg[0] != M_INIT:
        os._exit(EXIT_EOF)
    init = json.loads(msg[1])
    plan = init.get("confine")
    if (plan is not None) != confined:  # never run with other protections than planned
        text = "ikcheck's worker was started for another confinement than its run's"
        write_all(res_fd, frame(R_LOADERR, text.encode()))
        os._exit(0)
    loaded = os.pipe()  # made before the confinement, which allows no new pipe
    report, guard = confine(plan, spaces, preloaded is not None, memory_mb)
    if report is not None:
        write_all(res_fd, frame(R_CONFINED, json.dumps(report).encode()))
    n = int(init["n"])
    use_zygote = bool(init.get("zygote", True)) and hasattr(os, "fork") and thread_count() == 1
    info = {"zygote": use_zygote, "network": spaces["network"], "seconds": t0}

    def ready(gen: int):
        return _ready(init, preloaded, guard, report, res_fd, gen, info)

    if use_zygote:
        zygote(ready, init["robot"], n, cmd_fd, res_fd, np, loaded)
    for fd in loaded:
        os.close(fd)
    func, nargs = _ready(init, preloaded, guard, report, res_fd, 1, info)
    serve(np, func, nargs, init["robot"], n, cmd_fd, res_fd, 1)
    os._exit(EXIT_EOF)


def exec_main(status_fd: int, config: dict, argv: list[str]) -> None:
    """The --ik-cmd launcher: isolate, limit, exec the program.

    Writes ``+`` (empty network namespace) or ``-`` (network as ikcheck's) to STATUS_FD,
    then the confinement report (one JSON line) when confined, then, only if the exec
    fails, why; a successful exec closes STATUS_FD (close-on-exec).
    """
    die_with_parent()
    become_subreaper()  # both kept across execve
    plan, memory_mb = config.get("confine"), config.get("memory_mb")
    if plan is not None:
        spaces = isolate(bool(config.get("no_network")))
    else:
        spaces = {"network": bool(config.get("no_network")) and isolate_network()}
    network = spaces["network"]
    set_limits(memory_mb)
    report, _ = confine(plan, spaces, False, memory_mb, program=True)
    write_all(status_fd, b"+" if network else b"-")
    if report is not None:
        write_all(status_fd, json.dumps(report).encode() + b"\n")
    os.set_inheritable(status_fd, False)
    try:
        os.execvp(argv[0], argv)
    except OSError as exc:
        write_all(status_fd, short(f"{argv[0]}: {exc.strerror or exc}").encode("utf-8", "replace"))
    os._exit(EXIT_EXEC_FAILED)


def main(argv: list[str]) -> None:
    """Entry point of ``python worker.py``; see the module docstring for the arguments."""
    if len(argv) >= 4 and argv[1] == "--exec":
        split = argv.index("--")
        exec_main(int(argv[2]), json.loads(argv[3]), argv[split + 1 :])
    child_main(int(argv[1]), int(argv[2]), json.loads(argv[3]))


if __name__ == "__main__":
    main(sys.argv)
