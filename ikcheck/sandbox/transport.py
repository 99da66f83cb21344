"""The worker process and its pipes: starting and killing it, reading and writing.

A ``Transport`` holds one worker process at a time (``attach``, ``stop``) in its own
temporary working directory, and moves bytes without ever blocking: what ikcheck writes to
the worker's input waits in a buffer until the pipe takes it (``queue``,
``write_pending``); what the worker sends on its result channel accumulates in
``results`` for the protocol to parse; what the tested code prints on stdout and stderr is
counted and its head kept (``take_output``), so endless output neither fills memory nor
stalls anything. ``pump`` waits, up to a deadline, for any of it or for the worker's end.

The pipe roles of a ``WorkerProcess``: ``cmd`` (ikcheck writes: commands or requests),
``res`` (the result channel: frames, or an --ik-cmd program's stdout), ``out`` and ``err``
(the tested code's stdout and stderr), ``status`` (the --ik-cmd launcher's start report).
"""

from __future__ import annotations

import json
import os
import select
import selectors
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import warnings
from collections.abc import Sequence

try:
    import fcntl
except ImportError:  # not POSIX
    fcntl = None  # type: ignore[assignment]

from . import worker as _w
from .proctree import CallProcess, freeze_tree
from .results import OutputSummary

#: Bytes of the tested code's stdout and stderr kept as the summary's head.
HEAD_BYTES = 2000
#: Bytes read from a pipe at once.
READ_BYTES = 1 << 16
#: While results stream in, ikcheck sleeps this long (s) between two reads of its pipes...
POLL_SLEEP = 0.002
#: ...until this many reads in a row found nothing; then it blocks in select() again.
IDLE_POLLS = 4
#: Reads of the result channel in one ``pump`` at most, while each fills READ_BYTES (a
#: worker far ahead of the parent: a fast IK); the rest is taken by the next pump, which
#: then does not sleep.
RESULT_READS = 8
#: Pipe buffer asked for (Linux F_SETPIPE_SZ): room for many results between two reads.
PIPE_BYTES = 1 << 20
#: Seconds to wait for the exit status of a worker whose result channel closed.
EXIT_WAIT = 0.5
#: Seconds a killed worker gets to be reaped before ikcheck stops waiting for it.
REAP_WAIT = 2.0
#: Environment of every worker: single-threaded numeric libraries (parallel grading and
#: forking need it), no .pyc files written into a student's folder.
WORKER_ENV = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "NUMEXPR_NUM_THREADS": "1",
    "VECLIB_MAXIMUM_THREADS": "1",
    "PYTHONDONTWRITEBYTECODE": "1",
    "PYTHONUNBUFFERED": "1",
}
WORKER_PY = os.path.abspath(_w.__file__)
#: What a confined worker keeps of ikcheck's environment: these names, and the names that
#: start with `CONFINED_ENV_PREFIXES` (the interpreter's, the numeric libraries' and the
#: locale's settings). Nothing else: a grader's environment holds its secrets (tokens,
#: keys, the paths of its files), and the tested code can read its own environment and
#: put it in its messages, which reach the results (docs/sandbox.md).
CONFINED_ENV_NAMES = ("PATH", "LANG", "LANGUAGE", "TZ", "LD_LIBRARY_PATH", "IKCHECK_SANDBOX_OFF")
CONFINED_ENV_PREFIXES = ("PYTHON", "LC_", "OMP_", "OPENBLAS_", "MKL_", "NUMEXPR_", "VECLIB_")


def worker_env(tmpdir: str, *, home: bool = False, base=None, confined: bool = False) -> dict:
    """The environment of a worker in ``tmpdir`` (also its TMPDIR, and HOME when ``home``):
    ``base`` (default os.environ) with `WORKER_ENV`; ``confined``: of ``base`` only what
    `CONFINED_ENV_NAMES` and `CONFINED_ENV_PREFIXES` name."""
    base = os.environ if base is None else base
    if confined:
        base = {
            k: v
            for k, v in base.items()
            if k in CONFINED_ENV_NAMES or k.startswith(CONFINED_ENV_PREFIXES)
        }
    env = {**base, **WORKER_ENV, "TMPDIR": tmpdir}
    if home:
        env["HOME"] = tmpdir
    return env


def describe_exit(code: int | None) -> str:
    """A process's end in words; ``code`` as Popen.returncode (-N: killed by signal N)."""
    if code is None:
        return "stopped answering"
    if code >= 0:
        return f"exited with status {code}"
    try:
        name = signal.Signals(-code).name
    except ValueError:
        name = f"signal {-code}"
    hint = {
        "SIGSEGV": ", a segmentation fault",
        "SIGKILL": " (out of memory?)",
        "SIGABRT": ", an abort",
        "SIGBUS": ", a bus error",
    }.get(name, "")
    return f"was killed by {name}{hint}"


def kill_process(pid: int, group: bool = False, process: bool = True) -> None:
    """SIGKILL process ``pid`` and/or the process group ``pid``, ignoring ones gone."""
    for kill, wanted in ((os.kill, process), (os.killpg, group)):
        if wanted:
            try:
                kill(pid, signal.SIGKILL)
            except OSError:
                pass


# ---- output ----------------------------------------------------------------------------
class _Sink:
    """Counts what a stream delivers and keeps its first HEAD_BYTES."""

    def __init__(self) -> None:
        self.total = 0
        self.head = bytearray()

    def feed(self, data: bytes) -> None:
        self.total += len(data)
        room = HEAD_BYTES - len(self.head)
        if room > 0:
            self.head += data[:room]

    def summary(self) -> OutputSummary:
        return OutputSummary(self.total, self.head.decode("utf-8", "replace"))


class _BufferSink:
    """Appends what a pipe delivers to a bytearray (the undecoded result channel)."""

    def __init__(self, buf: bytearray) -> None:
        self.feed = buf.extend


# ---- processes ---------------------------------------------------------------------------
class WorkerProcess:
    """A started worker: its pid (also its process group) and the parent's pipe ends
    (``fds``: role -> fd, see the module docstring)."""

    def __init__(self, pid: int, popen: subprocess.Popen | None, fds: dict[str, int]):
        self.pid = pid
        self.popen = popen
        self.fds = fds
        self.code: int | None = None
        self.pidfd = -1
        if hasattr(os, "pidfd_open"):
            try:
                self.pidfd = os.pidfd_open(pid)
            except OSError:
                self.pidfd = -1

    def poll(self) -> int | None:
        """Its exit code (Popen convention) once it has ended, else None.

        Where the system has ``waitid``, an ended worker is left a zombie until `reap`:
        meanwhile its pid, and so its process group id, cannot be given to another
        process, so `kill` never signals a stranger's group."""
        if self.code is None:
            if hasattr(os, "waitid"):
                try:
                    info = os.waitid(os.P_PID, self.pid, os.WEXITED | os.WNOHANG | os.WNOWAIT)
                except ChildProcessError:
                    return -signal.SIGKILL
                if info is not None:
                    exited = info.si_code == os.CLD_EXITED
                    self.code = info.si_status if exited else -info.si_status
            elif self.popen is not None:
                self.code = self.popen.poll()
            else:
                try:
                    pid, status = os.waitpid(self.pid, os.WNOHANG)
                except ChildProcessError:
                    return -signal.SIGKILL
                if pid:
                    self.code = os.waitstatus_to_exitcode(status)
        return self.code

    def reap(self) -> None:
        """Collect its exit status (it has ended): its pid is free again after this."""
        if self.popen is not None:
            self.popen.poll()
            return
        try:
            os.waitpid(self.pid, os.WNOHANG)
        except ChildProcessError:
            pass

    def wait(self, seconds: float) -> int | None:
        """Its exit code, waiting up to ``seconds`` for it to end; None if it still runs.

        With a pidfd it wakes when the process ends (a stop at the end of every run waits
        here for the killed worker), else it polls every millisecond."""
        end = time.monotonic() + seconds
        while self.poll() is None:
            left = end - time.monotonic()
            if left <= 0:
                break
            if self.pidfd < 0:
                time.sleep(min(left, 0.001))
            elif select.select([self.pidfd], [], [], left)[0] and self.poll() is None:
                time.sleep(min(left, 0.001))  # readable yet not seen ended: never spin
        return self.code

    def drain(self, sinks: dict) -> None:
        """Hand what is waiting in its pipes to ``sinks`` (role -> object with ``feed``),
        without blocking, and at most a few pipe-fulls (a survivor may write on)."""
        for role, sink in sinks.items():
            fd = self.fds.get(role, -1)
            for _ in range(4 * PIPE_BYTES // READ_BYTES if fd >= 0 else 0):
                try:
                    data = os.read(fd, READ_BYTES)
                except OSError:  # BlockingIOError: nothing more for now
                    break
                if not data:
                    break
                sink.feed(data)

    def kill(self, calls: Sequence[CallProcess] = (), sinks: dict | None = None) -> None:
        """SIGKILL its process group, its tree and the call processes ``calls`` with their
        groups, reap it, hand what is left in its output pipes to ``sinks`` (role ->
        _Sink), close every fd. Only pids ikcheck started or checked are signalled."""
        tree = freeze_tree(self.pid) if self.poll() is None else set()
        kill_process(self.pid, group=True, process=False)
        for call in calls:
            call.kill()
            call.kill_group()
        for pid in {self.pid, *tree}:  # self.pid: in case it had not made its group yet
            kill_process(pid)
        self.wait(REAP_WAIT)
        if self.code is not None:
            self.reap()
        self.drain(sinks or {})
        for fd in [*self.fds.values(), self.pidfd]:
            if fd >= 0:
                try:
                    os.close(fd)
                except OSError:
                    pass
        self.fds = {}
        self.pidfd = -1


class SpawnError(Exception):
    """The operating system refused to start a program (``args[0]``: its OSError)."""


def open_pipe() -> tuple[int, int]:
    """os.pipe() with a PIPE_BYTES buffer where Linux grants it."""
    r, w = os.pipe()
    if fcntl is not None and hasattr(fcntl, "F_SETPIPE_SZ"):
        try:
            fcntl.fcntl(w, fcntl.F_SETPIPE_SZ, PIPE_BYTES)
        except OSError:
            pass
    return r, w


def worker_start(confined: bool, no_network: bool, memory_mb) -> dict:
    """What a Python worker needs before its ``M_INIT`` (``worker.child_main``'s ``start``):
    whether INIT will carry a confinement plan, the network namespace, the memory limit."""
    return {"confined": bool(confined), "no_network": bool(no_network), "memory_mb": memory_mb}


def start_python_worker(workdir: str, env: dict, start: dict, preloaded=None) -> WorkerProcess:
    """Start ``worker.py`` in a fresh interpreter (or, with ``preloaded``, a function
    already in memory, in a fork) in ``workdir`` with ``env``, in its own session, stdin
    on /dev/null; ``start``: `worker_start`'s settings, applied at once."""
    cmd_r, cmd_w = open_pipe()
    res_r, res_w = open_pipe()
    out_r, out_w = open_pipe()
    err_r, err_w = open_pipe()
    child_ends = (cmd_r, res_w, out_w, err_w)
    try:
        if preloaded is not None:
            pid = _fork_worker(preloaded, cmd_r, res_w, out_w, err_w, workdir, start)
            popen = None
        else:
            args = [WORKER_PY, str(cmd_r), str(res_w), json.dumps(start)]
            popen = subprocess.Popen(
                [sys.executable, "-u", "-X", "faulthandler", "-c", _w.BOOT, *args],
                stdin=subprocess.DEVNULL,
                stdout=out_w,
                stderr=err_w,
                cwd=workdir,
                env=env,
                pass_fds=(cmd_r, res_w),
                start_new_session=True,
            )
            pid = popen.pid
    except BaseException:
        for fd in (cmd_w, res_r, out_r, err_r):
            os.close(fd)
        raise
    finally:
        for fd in child_ends:
            os.close(fd)
    return WorkerProcess(pid, popen, {"cmd": cmd_w, "res": res_r, "out": out_r, "err": err_r})


def start_launcher(argv: list[str], config: str, workdir: str, env: dict) -> WorkerProcess:
    """Start an --ik-cmd program ``argv`` through ``worker.py --exec`` (which applies the
    limits in ``config``, JSON, then execs it) in ``workdir`` with ``env``: its stdin is
    the ``cmd`` pipe, its stdout the ``res`` one. Raises SpawnError when it cannot start."""
    in_r, in_w = open_pipe()
    out_r, out_w = open_pipe()
    err_r, err_w = open_pipe()
    st_r, st_w = os.pipe()
    launcher = [sys.executable, "-S", "-c", _w.BOOT, WORKER_PY, "--exec", str(st_w), config]
    try:
        popen = subprocess.Popen(
            [*launcher, "--", *argv],
            stdin=in_r,
            stdout=out_w,
            stderr=err_w,
            cwd=workdir,
            env=env,
            pass_fds=(st_w,),
            start_new_session=True,
        )
    except OSError as exc:
        for fd in (in_w, out_r, err_r, st_r):
            os.close(fd)
        raise SpawnError(exc) from None
    finally:
        for fd in (in_r, out_w, err_w, st_w):
            os.close(fd)
    return WorkerProcess(
        popen.pid, popen, {"cmd": in_w, "res": out_r, "err": err_r, "status": st_r}
    )


def _fork_worker(
    func, cmd_r: int, res_w: int, out_w: int, err_w: int, cwd: str, start: dict
) -> int:
    """Fork a worker that runs ``func`` (already in memory); returns its pid.

    Used only for callables a fresh interpreter cannot import. The child gets its own
    session, cwd, stdin on /dev/null and stdout/stderr on the given pipes, closes every
    other descriptor, and never returns into ikcheck.
    """
    with warnings.catch_warnings():
        # Python >= 3.12 warns about fork() in a process with threads (a lock held by
        # another thread stays held in the child). The child touches none of ikcheck's
        # objects but the function; a child that deadlocks anyway is a load timeout.
        warnings.simplefilter("ignore", DeprecationWarning)
        pid = os.fork()
    if pid:
        return pid
    try:
        os.setsid()
        os.chdir(cwd)
        null = os.open(os.devnull, os.O_RDONLY)
        os.dup2(null, 0)
        os.dup2(out_w, 1)
        os.dup2(err_w, 2)
        keep = sorted({0, 1, 2, cmd_r, res_w})
        for lo, hi in zip(keep, [*keep[1:], 1 << 16]):
            os.closerange(lo + 1, hi)
        import faulthandler
        import io

        sys.stdin = io.TextIOWrapper(io.FileIO(0, "r", closefd=False))
        sys.stdout = io.TextIOWrapper(io.FileIO(1, "w", closefd=False), write_through=True)
        sys.stderr = io.TextIOWrapper(io.FileIO(2, "w", closefd=False), write_through=True)
        faulthandler.enable(sys.stderr)
        for name, value in WORKER_ENV.items():
            os.environ[name] = value
        os.environ["TMPDIR"] = cwd
        _w.child_main(cmd_r, res_w, start, preloaded=func)
    finally:
        os._exit(_w.EXIT_EOF)


def _read_until_eof(fd: int, until: float) -> bytes | None:
    """Everything ``fd`` delivers until end of file (then closes it); None when ``until``
    passes first."""
    data = bytearray()
    sel = selectors.DefaultSelector()
    sel.register(fd, selectors.EVENT_READ)
    try:
        while True:
            wait = until - time.monotonic()
            if wait <= 0:
                return None
            if sel.select(wait):
                part = os.read(fd, READ_BYTES)
                if not part:
                    return bytes(data)
                data += part
    finally:
        sel.close()
        os.close(fd)


# ---- the transport -------------------------------------------------------------------------
class Transport:
    """One worker process at a time, its pipes and buffers, in a private directory.

    ``workdir``: the worker's working directory (also its TMPDIR; its HOME when
    ``home``, which a confined run's transport has), removed by ``close``; ``env``: the
    worker's environment (`worker_env`; with ``home``, reduced as a confined one's).
    ``results``: bytes received on the result channel, not yet parsed (the protocol
    removes what it parses). ``ended``: the worker was seen ending, or closed its result
    channel. ``ready``: the worker has loaded the implementation (``mark_ready``; cleared
    by ``stop``).
    """

    def __init__(self, *, home: bool = False) -> None:
        self.workdir = tempfile.mkdtemp(prefix="ikcheck-target-")
        self.home = home
        self.env = worker_env(self.workdir, home=home, confined=home)
        self.process: WorkerProcess | None = None
        self._early: tuple[WorkerProcess, dict] | None = None  # see prestart
        self._early_init: tuple[bytes, float] | None = None  # see send_init
        self.ready = False
        self.ended = False
        self.results = bytearray()
        self._pending = bytearray()  # bytes for the worker's input not written yet
        self._selector = selectors.DefaultSelector()
        self._idle_polls = IDLE_POLLS  # empty polls in a row (see pump)
        self._results_left = False  # the last pump left bytes in the result pipe
        self._stdout, self._stderr = _Sink(), _Sink()

    def prestart(self, start: dict) -> None:
        """Start a Python worker with ``start`` (`worker_start`) now, to be attached by the
        first ``take_prestarted`` that asks for the same settings: its interpreter starts
        and imports numpy meanwhile, and waits for its M_INIT."""
        self._early = (start_python_worker(self.workdir, self.env, start), start)

    def prestarted_alive(self) -> bool:
        """A worker ``prestart`` started is waiting to be taken and has not ended."""
        return self._early is not None and self._early[0].poll() is None

    def send_init(self, start: dict, body: bytes) -> bool:
        """Send the worker ``prestart`` started its ``M_INIT`` ``body`` now, if it was
        started with ``start``: it loads the tested code from now on, before a run claims
        it (``take_prestarted``, which compares that run's INIT with this one). False when
        nothing was sent: no such worker, another ``start``, an INIT already sent, or one
        the empty pipe does not take at once, or a worker gone (then killed and forgotten,
        so the run starts a fresh one). Never blocks: the load timeout only starts with the
        run, so a worker that does not read must not hold ikcheck here."""
        if self._early is None or self._early[1] != start or self._early_init is not None:
            return False
        process = self._early[0]
        data = _w.frame(_w.M_INIT, body)
        sent_at = time.monotonic()  # its load time counts from here, as in a run's start
        try:
            os.set_blocking(process.fds["cmd"], False)
            done = os.write(process.fds["cmd"], data)
        except OSError:  # it died, or the pipe is full: a fresh worker for the run
            done = -1
        if done != len(data):  # (a part of an INIT: that worker is of no use)
            self._early = None
            process.kill()
            return False
        self._early_init = (body, sent_at)
        return True

    def take_prestarted(
        self, start: dict, init: bytes
    ) -> tuple[WorkerProcess, float | None] | None:
        """The worker ``prestart`` started, if it was started with ``start`` and was sent no
        INIT or this very ``init`` (``send_init``): (it, when that INIT was sent or None);
        else None, and a worker started or loading for something else is killed."""
        early, self._early = self._early, None
        sent, self._early_init = self._early_init, None
        if early is None:
            return None
        process, settings = early
        if settings != start or (sent is not None and sent[0] != init):
            process.kill()
            return None
        return process, None if sent is None else sent[1]

    @property
    def has_process(self) -> bool:
        """A worker is attached (it may have ended: see ``ended``)."""
        return self.process is not None

    def attach(self, process: WorkerProcess) -> None:
        """Watch ``process``, just started, with empty buffers."""
        self.process = process
        self.ended = False
        self._results_left = False
        self.results = bytearray()
        self._pending = bytearray()
        os.set_blocking(process.fds["cmd"], False)
        for role in ("res", "out", "err"):
            if role in process.fds:
                os.set_blocking(process.fds[role], False)
                self._selector.register(process.fds[role], selectors.EVENT_READ, role)
        if process.pidfd >= 0:
            self._selector.register(process.pidfd, selectors.EVENT_READ, "pid")

    def mark_ready(self) -> None:
        """The attached worker has loaded the implementation."""
        self.ready = True

    def stop(self, calls: Sequence[CallProcess] = ()) -> None:
        """Kill the worker (its process tree, and the call processes ``calls`` with their
        groups) and forget it, keeping what it printed; a fresh one is attached when needed."""
        if self.process is None:
            return
        for key in list(self._selector.get_map().values()):
            self._selector.unregister(key.fileobj)
        self.process.kill(calls, {"out": self._stdout, "err": self._stderr})
        self.process = None
        self.ready = False

    def queue(self, data: bytes) -> None:
        """Add ``data`` to what is to be written to the worker's input."""
        self._pending += data

    def write_pending(self) -> None:
        """Write what the worker's input pipe takes now (never blocks, so ikcheck keeps
        draining the worker's output and watching the clock even when the worker does not
        read); watch the pipe for room while bytes remain."""
        fd = self.process.fds["cmd"]
        if self._pending:
            try:
                done = os.write(fd, self._pending)
                del self._pending[:done]
            except BlockingIOError:
                pass
            except OSError:  # it closed its input or died: on_death tells which call
                self._pending.clear()
                self.ended = True
        watched = fd in self._selector.get_map()
        if self._pending and not watched:
            self._selector.register(fd, selectors.EVENT_WRITE, "in")
        elif watched and not self._pending:
            self._selector.unregister(fd)

    def pump(self, wait: float, eager: bool = False) -> None:
        """Wait up to ``wait`` s for output, results or the worker's end; take what came.

        While results stream in, ikcheck sleeps POLL_SLEEP and then takes everything that
        arrived instead of waking up for each result: waking a sleeping reader costs the
        writer (the worker) a few microseconds per write, more than ikcheck's own work.
        It does not sleep when the last pump left results in the pipe (its reads stop
        after RESULT_READS full ones: the worker is ahead, nothing to wait for), nor when
        ``eager`` (the caller awaits the run's last few answers: a sleep would only delay
        the end, and the few wake-ups cost the worker next to nothing).
        After IDLE_POLLS empty polls it waits in select() again, and right away while the
        tested code prints (a full output pipe would stall it until the next poll).
        """
        wait = max(0.0, wait)
        if self._results_left:
            wait = 0.0
        elif self._idle_polls < IDLE_POLLS and wait > 0 and not eager:
            time.sleep(min(wait, POLL_SLEEP))
            wait = 0.0
        got = printed = False
        for key, _ in self._selector.select(wait):
            role = key.data
            if role == "in":
                continue  # writable again: the protocol's next send writes
            if role == "pid":
                self._selector.unregister(key.fileobj)
                self.ended = True
                continue
            if role == "res":
                got = self._read_results(key.fileobj) or got
                continue
            try:
                data = os.read(key.fileobj, READ_BYTES)
            except BlockingIOError:
                continue
            except OSError:
                data = b""
            if not data:
                self._selector.unregister(key.fileobj)
                continue
            got = printed = True
            (self._stdout if role == "out" else self._stderr).feed(data)
        self._idle_polls = IDLE_POLLS if printed else 0 if got else self._idle_polls + 1
        if self.process is not None and self.process.pidfd < 0 and self.process.poll() is not None:
            self.ended = True

    def _read_results(self, fd: int) -> bool:
        """Read the result channel into ``results``: up to RESULT_READS reads while each
        fills READ_BYTES (``_results_left`` tells whether the last one did, so bytes
        remain); True when something came. End of file unregisters it and sets ``ended``."""
        got = False
        self._results_left = False
        for _ in range(RESULT_READS):
            try:
                data = os.read(fd, READ_BYTES)
            except BlockingIOError:
                return got
            except OSError:
                data = b""
            if not data:
                self._selector.unregister(fd)
                self.ended = True
                return got
            got = True
            self.results += data
            if len(data) < READ_BYTES:
                return got
        self._results_left = True
        return got

    def read_to_end(self, role: str, until: float) -> bytes | None:
        """Everything the worker's pipe ``role`` delivers until it closes (the pipe is then
        closed and forgotten); None when the monotonic time ``until`` passes first."""
        return _read_until_eof(self.process.fds.pop(role), until)

    def exit_code(self, wait: float) -> int | None:
        """The worker's exit code, waiting up to ``wait`` s for it; None if it runs on."""
        return self.process.wait(wait)

    def collect_last_output(self) -> int | None:
        """The exit code of a worker seen ending (None: it closed its result channel yet
        runs on, EXIT_WAIT s later), after taking every byte it wrote before into
        ``results`` and the output summaries."""
        code = self.process.wait(EXIT_WAIT)
        self.process.drain(
            {"res": _BufferSink(self.results), "out": self._stdout, "err": self._stderr}
        )
        return code

    def drain_output(self) -> None:
        """Take what the worker has printed so far (without waiting)."""
        self.process.drain({"out": self._stdout, "err": self._stderr})

    def take_output(self) -> tuple[OutputSummary, OutputSummary]:
        """Summaries of the stdout and stderr received since the last call."""
        stdout, stderr = self._stdout.summary(), self._stderr.summary()
        self._stdout, self._stderr = _Sink(), _Sink()
        return stdout, stderr

    def close(self, calls: Sequence[CallProcess] = ()) -> None:
        """Stop the worker (see ``stop``) and one started ahead and never taken, remove
        the working directory."""
        self.stop(calls)
        if self._early is not None:
            self._early[0].kill()
            self._early = self._early_init = None
        self._selector.close()
        shutil.rmtree(self.workdir, ignore_errors=True)
