"""A fork server for grading workers: one pre-imported template per ``grade`` run.

Starting a grading worker as a fresh interpreter costs about 0.3-0.4 s of CPU (Python,
numpy, ikcheck's modules), most of a correct submission's whole cost (docs/benchmarks.md,
"Grading in parallel"). The grader therefore starts one *template* process per run (a
fresh interpreter like a grading worker: same command, environment and limits) that
imports what a grading worker needs and then only forks: for each submission the grader
sends it the worker's two folders and environment, and the template forks a child that
becomes that submission's grading worker (milliseconds).

What the template never holds: anything of a submission. It reads no request, no
submission file, no result; its commands carry two folder names and an environment, and
it answers pids and exit statuses. So a child starts with the template's state, which is
that of a fresh grading worker after its imports, and nothing of the submissions graded
before it. The tested code is not run in the child either: the child, ikcheck's own
code, starts the target worker as a fresh interpreter (``sandbox/transport.py``), which
inherits across ``exec`` only what a fresh grading worker would have given it.

The child first makes itself what ``subprocess.Popen`` made a fresh worker
(`become_worker`): its own session; stdin and stdout on /dev/null, stderr on the control
folder's ``stderr.txt``; every other descriptor closed (the template's pipes to the
grader and its pidfds); the working directory and the environment given; the signal
dispositions and mask the template itself was started with (`FreshState`); ``sys.argv``
as a fresh worker's; Python's cached temporary folder forgotten; numpy's global random
state reseeded where it was created. It then runs the request like a fresh worker
(``run.run_request``): the limits, death with its parent (the template, which dies with
the grader), subreaping, undumpable, the network namespace are all set in the child.

Process tree: a child is the template's child, not the grader's. The template tells the
grader when one ends (``exit PID CODE``, found through a pidfd and ``waitid`` without
reaping) and reaps it only when the grader says ``reap PID``: until then the pid, and its
process group id, cannot be reused, so the grader's ``kill_tree`` never hits a stranger.
Where the template cannot start or dies, grading goes on with fresh workers.

Protocol (lines; the template's stdin and stdout):
    grader -> template: ``{"fork": [CONTROL, WORK], "env": {...}}`` (JSON), ``reap PID``
    template -> grader: ``ready``, ``forked PID``, ``failed TEXT``, ``exit PID CODE``
    (CODE as ``Popen.returncode``: -N for a signal)
"""

from __future__ import annotations

import json
import os
import selectors
import signal
import sys

#: Command line of the template (``python -c``); the name ``worker_main`` in it lets
#: tests/attacks find the grading worker by its command line, as for a fresh one.
CODE = "from ikcheck.grading.template import main; main()  # forks worker_main"
#: Bytes read at once from the grader's commands.
READ_BYTES = 1 << 16
#: Seconds the template gets to end by itself when the grader is done with it.
CLOSE_WAIT = 5.0


class FreshState:
    """What the template itself was started with and a child must have again: the
    disposition of every signal and the signal mask (recorded first thing in `main`)."""

    def __init__(self) -> None:
        self.handlers = {}
        for sig in signal.valid_signals():
            try:
                self.handlers[sig] = signal.getsignal(sig)
            except (OSError, ValueError):
                pass
        self.mask = signal.pthread_sigmask(signal.SIG_BLOCK, [])

    def restore(self) -> None:
        for sig, handler in self.handlers.items():
            if handler is None or sig in (signal.SIGKILL, signal.SIGSTOP):
                continue  # set outside Python: it was never changed from Python either
            try:
                signal.signal(sig, handler)
            except (OSError, ValueError):
                pass
        signal.pthread_sigmask(signal.SIG_SETMASK, self.mask)


def become_worker(control: str, work: str, env: dict, fresh: FreshState) -> None:
    """In a forked child: become what ``subprocess.Popen`` makes a fresh grading worker
    (see the module docstring). Raises OSError when a step fails (the child then exits)."""
    os.setsid()
    null = os.open(os.devnull, os.O_RDWR)
    err = os.open(os.path.join(control, "stderr.txt"), os.O_WRONLY | os.O_APPEND)
    os.dup2(null, 0)
    os.dup2(null, 1)
    os.dup2(err, 2)
    os.closerange(3, _max_fd())  # the template's pipes, pidfds, these two
    os.chdir(work)
    os.environ.clear()
    os.environ.update(env)
    fresh.restore()
    sys.argv = ["-c", control]
    import tempfile

    tempfile.tempdir = None  # computed again from TMPDIR when asked
    if "numpy.random" in sys.modules:  # a fresh worker's global state comes from the OS
        sys.modules["numpy.random"].seed()


def _max_fd() -> int:
    try:
        return max(os.sysconf("SC_OPEN_MAX"), 1 << 16)
    except (ValueError, OSError):
        return 1 << 16


def _write(line: str) -> None:
    data = (line + "\n").encode()
    while data:
        data = data[os.write(1, data) :]


def _returncode(info) -> int:
    return info.si_status if info.si_code == os.CLD_EXITED else -info.si_status


class _Server:
    """The template's loop: commands on fd 0, answers on fd 1, a pidfd per child."""

    def __init__(self, fresh: FreshState) -> None:
        self.fresh = fresh
        self.selector = selectors.DefaultSelector()
        self.selector.register(0, selectors.EVENT_READ, None)
        self.children: dict[int, int] = {}  # pid -> pidfd, until reported ended
        self.release: set[int] = set()  # to reap as soon as they end (no report)
        self.buffer = b""

    def serve(self) -> None:
        _write("ready")
        while True:
            for key, _ in self.selector.select():
                if key.data is None:
                    data = os.read(0, READ_BYTES)
                    if not data:  # the grader is done (or gone): so are the children
                        os._exit(0)
                    self.buffer += data
                    while b"\n" in self.buffer:
                        line, self.buffer = self.buffer.split(b"\n", 1)
                        self.command(line.decode())
                else:
                    self.ended(key.data)

    def command(self, line: str) -> None:
        if line.startswith("reap "):
            pid = int(line[5:])
            if pid in self.children:  # not ended yet: reaped when it does
                self.release.add(pid)
                return
            try:
                os.waitpid(pid, 0)
            except ChildProcessError:
                pass
            return
        request = json.loads(line)
        control, work = request["fork"]
        if len(os.listdir("/proc/self/task")) != 1:  # a fork would copy locks held
            _write("failed the template is not single-threaded")
            return
        try:
            pid = os.fork()
        except OSError as exc:
            _write(f"failed {exc.strerror or exc}")
            return
        if pid == 0:
            self._child(control, work, request["env"])
        try:
            pidfd = os.pidfd_open(pid)
        except OSError:  # it cannot be watched: it must not run unwatched
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            _write("failed cannot watch the forked worker")
            return
        self.children[pid] = pidfd
        self.selector.register(pidfd, selectors.EVENT_READ, pid)
        _write(f"forked {pid}")

    def _child(self, control: str, work: str, env: dict) -> None:
        try:
            self.children.clear()  # (their pidfds are closed by become_worker)
            self.release.clear()
            self.buffer = b""
            become_worker(control, work, env, self.fresh)
            from .run import run_request

            run_request(control)
        finally:
            os._exit(70)

    def ended(self, pid: int) -> None:
        """A child's pidfd is readable: it has ended. Report it, reap it later."""
        info = os.waitid(os.P_PID, pid, os.WEXITED | os.WNOHANG | os.WNOWAIT)
        if info is None:
            return
        pidfd = self.children.pop(pid)
        self.selector.unregister(pidfd)
        os.close(pidfd)
        if pid in self.release:
            self.release.discard(pid)
            os.waitpid(pid, 0)
            return
        _write(f"exit {pid} {_returncode(info)}")


def main() -> None:
    """Entry point of the template (``python -c CODE``, started by `Template`)."""
    fresh = FreshState()
    serve(fresh)


def warm() -> None:
    """Do once, before any fork, what every grading worker would otherwise do again on
    its own, from nothing of a submission (docs/benchmarks.md, "grade's CPU per
    submission"):

    - ``numpy.random`` imported (verify draws its start configurations from it; a child
      reseeds its global state from the OS, `become_worker`, as a fresh import would);
    - a confinement plan for the template's own folder, thrown away: its modules
      (``glob``, ``sysconfig``), the compiled ``fnmatch`` patterns and the interpreter's
      paths are then loaded in every child, which still makes its own plan from the
      file system as it is then (the same plan as without this);
    - ``gc.freeze()``: the objects of the imports are moved out of the collector's
      reach, so a child's collections neither walk them nor write their headers (each
      such write copies a page the child shares with the template).
    """
    import gc

    import numpy.random  # noqa: F401

    from ..sandbox.confine import make_plan

    try:
        make_plan(code_paths=[os.getcwd()], write_dir=os.getcwd(), network_off=True)
    except Exception:  # only a head start: each child makes (and reports) its own plan
        pass
    gc.collect()
    gc.freeze()


def serve(fresh: FreshState) -> None:
    """Import what a grading worker needs, then fork workers on command (never returns)."""
    from ..sandbox import target  # noqa: F401 - what each worker needs, imported once
    from ..sandbox.confine import set_undumpable
    from ..sandbox.worker import die_with_parent
    from ..solver import reference  # noqa: F401
    from ..verification.run import verify  # noqa: F401
    from . import run  # noqa: F401

    warm()
    die_with_parent()
    set_undumpable()
    try:
        _Server(fresh).serve()
    finally:
        os._exit(0)


# ------------------------------------------------------------------ the grader's side


class TemplateGone(Exception):
    """The template cannot fork (it failed to start, or died): use fresh workers."""


class Template:
    """The grader's handle on a running template (see the module docstring).

    ``start`` it with the environment of a fresh grading worker; `fork` a worker per
    submission (its `Forked` handle stands for a ``Popen``); `close` kills the template
    and every worker it forked. ``ready_timeout``: seconds its imports may take.
    """

    def __init__(self, tmp: str, env: dict, ready_timeout: float = 60.0) -> None:
        import subprocess

        self.tmp = tmp
        self.exits: dict[int, int] = {}  # pid -> return code, reported, not reaped
        self.forked: set[int] = set()  # pids forked and not reaped
        self.orphaned: set[int] = set()  # not reaped when the template died: not held
        self.alive = True
        self._buffer = b""
        self._stderr = open(os.path.join(tmp, "template-stderr.txt"), "wb")
        try:
            self.proc = subprocess.Popen(
                [sys.executable, "-c", CODE],
                cwd=tmp,
                env=env,
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                stderr=self._stderr,
                start_new_session=True,
                bufsize=0,
            )
        except OSError as exc:
            self._stderr.close()
            raise TemplateGone(f"cannot start the template: {exc}") from None
        os.set_blocking(self.proc.stdout.fileno(), False)
        self._ready_by = _now() + ready_timeout
        self._ready = False

    # -- lines from the template ----------------------------------------------------------
    def _lines(self, wait: float) -> list[str]:
        """The lines other than exit reports that came within ``wait`` s (0: now); exit
        reports go to ``exits``."""
        import select

        out = []
        fd = self.proc.stdout.fileno()
        if self.alive and select.select([fd], [], [], max(0.0, wait))[0]:
            data = os.read(fd, READ_BYTES)
            if not data:
                self._gone()
            self._buffer += data
            while b"\n" in self._buffer:
                line, self._buffer = self._buffer.split(b"\n", 1)
                out.append(line.decode())
        for line in out:
            if line.startswith("exit "):
                _, pid, code = line.split()
                self.exits[int(pid)] = int(code)
        return [ln for ln in out if not ln.startswith("exit ")]

    def _gone(self) -> None:
        """The template ended: every worker it forked died with it (PR_SET_PDEATHSIG)
        and init reaps them, so none of their pids may be signalled again."""
        self.alive = False
        for pid in self.forked:
            self.exits.setdefault(pid, -signal.SIGKILL)
        self.orphaned |= self.forked
        self.forked = set()

    def _answer(self, until: float) -> str:
        while self.alive:
            lines = self._lines(until - _now())
            if lines:
                return lines[0]
            if _now() >= until:
                break
        raise TemplateGone("the template did not answer")

    # -- forking ----------------------------------------------------------------------------
    def fork(self, control: str, work: str, env: dict) -> Forked:
        """A new grading worker for the request in ``control``, working in ``work`` with
        ``env``. Raises TemplateGone when the template cannot (fresh workers then)."""
        try:
            if not self._ready:
                if self._answer(self._ready_by) != "ready":
                    raise TemplateGone("the template did not start")
                self._ready = True
            command = json.dumps({"fork": [control, work], "env": env}) + "\n"
            self.proc.stdin.write(command.encode())
            answer = self._answer(_now() + 30.0)
        except (OSError, ValueError) as exc:
            self.close()
            raise TemplateGone(f"the template failed: {exc}") from None
        except TemplateGone:
            self.close()
            raise
        if not answer.startswith("forked "):
            raise TemplateGone(answer.partition(" ")[2] or answer)
        pid = int(answer.split()[1])
        self.forked.add(pid)
        return Forked(pid, self)

    def wait_report(self, seconds: float) -> None:
        """Wait up to ``seconds`` for the template's next report (a worker's end, see
        `returncode`), reading it; returns as soon as one comes."""
        if self.alive:
            self._lines(seconds)
        else:
            import time

            time.sleep(seconds)

    def returncode(self, pid: int) -> int | None:
        """The return code of worker ``pid`` once it has ended (not reaped yet), else None."""
        if pid not in self.exits:
            self._lines(0.0)
        return self.exits.get(pid)

    def reap(self, pid: int) -> None:
        """Let the template reap ``pid`` (ended): its pid is free again after this."""
        self.exits.pop(pid, None)
        if pid in self.forked:
            self.forked.discard(pid)
            try:
                self.proc.stdin.write(f"reap {pid}\n".encode())
            except (OSError, ValueError):  # gone, or closed
                self._gone()

    def close(self) -> None:
        """End the template: it reaps the workers it was told to and exits at the end of
        its commands (so their CPU time is counted as the grader's children's); killed,
        with every worker it forked, when it does not within `CLOSE_WAIT` s."""
        import subprocess

        from ..sandbox.proctree import kill_tree

        try:
            self.proc.stdin.close()
            self.proc.wait(CLOSE_WAIT)
        except (OSError, subprocess.TimeoutExpired):
            if self.proc.poll() is None:  # (not reaped: its pid is still its own)
                kill_tree(self.proc.pid)
            self.proc.wait()
        self._gone()
        for stream in (self.proc.stdout, self._stderr):
            try:
                stream.close()
            except OSError:
                pass
        import shutil

        shutil.rmtree(self.tmp, ignore_errors=True)


class Forked:
    """A grading worker forked by a `Template`: the part of ``Popen`` the grader uses
    (``pid``, ``returncode``, ``poll``, ``wait``)."""

    def __init__(self, pid: int, template: Template) -> None:
        self.pid = pid
        self.template = template
        self.returncode: int | None = None

    @property
    def held(self) -> bool:
        """Whether its pid is still its own (or its unreaped zombie's): False once the
        template died before reaping it, when init may have reaped it and the pid may
        name another process; it must not be signalled then."""
        return self.pid not in self.template.orphaned

    def ended(self) -> bool:
        """Whether it has ended (without letting its pid go)."""
        if self.returncode is None:
            self.returncode = self.template.returncode(self.pid)
        return self.returncode is not None

    def poll(self) -> int | None:
        return self.returncode if self.ended() else None

    def wait(self, timeout: float = 30.0) -> int:
        """Wait until it has ended (it was killed: moments), then let its pid go."""
        until = _now() + timeout
        while not self.ended() and _now() < until and self.template.alive:
            self.template._lines(min(0.05, until - _now()))
        if self.returncode is None:  # the template is gone, or it does not end
            self.returncode = self.template.exits.get(self.pid, -signal.SIGKILL)
        self.template.reap(self.pid)
        return self.returncode


def _now() -> float:
    import time

    return time.monotonic()
