"""Run a tested IK implementation in a worker process that ikcheck controls.

``run_target(spec, robot, poses)`` calls the implementation once per pose and returns one
``CallOutcome`` per pose (INTERFACES section 2). The tested code never runs in ikcheck's
process:

- ``"file.py:func"``, ``"pkg.module:func"`` (``func`` defaults to ``ik``, may be dotted
  ``Class.method``) and importable Python callables run in a fresh interpreter
  (``ikcheck/sandbox/worker.py``) started with ``sys.executable``. A fresh interpreter (not a fork
  of ikcheck) inherits none of ikcheck's threads, locks, open files or memory; its imports
  are bounded by ``load_timeout``. A callable that a fresh interpreter cannot import (a
  lambda, a closure, a function of ``__main__``) is run in a forked child instead.
- ``Command("program args")`` runs a program speaking the JSON-lines protocol of
  INTERFACES section 2, through a small launcher that applies the same limits.

Every worker gets its own session (process group), its own temporary working directory
(removed afterwards), stdin on /dev/null (or the protocol, for a command), stdout and
stderr on pipes that ikcheck drains (a byte count and a short head are kept, so endless
output neither fills memory nor stalls anything), RLIMIT_AS = ``memory_mb``, no core
files, a cap on file size and on new processes, and, where Linux allows it, an empty
network namespace. The group is killed on a timeout and at the end; on Linux the worker is
also a child subreaper and ikcheck stops and kills its whole process tree, so whatever the
tested code starts dies with it, detached (setsid, double fork) or not, and the worker
dies with ikcheck (PR_SET_PDEATHSIG). This isolates mistakes, not malice: code that means
harm can still read the user's files and write wherever the user may, use the network
where no namespace could be made, have another service run something for it, or forge
answers on the result pipe (it runs in the process that writes them). RLIMIT_NPROC does
not bind root.

Speed: poses go to the worker in chunks; the worker calls the function per pose, times
each call itself and reports each result as soon as it has it, so the parent knows when
each call started and enforces the per-call timeout without a round trip per call. After
a crash or a timeout the worker forks a fresh call process from its loaded state
(milliseconds) instead of starting a new interpreter. ``TargetSession`` starts the worker
ahead of the run, so its start-up overlaps the caller's own work.

The parts (each module's docstring says more): ``transport.py`` (the worker process, its
pipes, non-blocking reads and writes), ``protocols.py`` (``TargetProtocol``, the interface
of a target kind), ``python_protocol.py`` (framed binary, ``worker.py``),
``command_protocol.py`` (JSON lines, --ik-cmd), ``run_state.py`` (``RunState``: what one
run has sent and been answered), ``runner.py`` (the event loop), ``results.py`` (the
outcome types). This module resolves what to run and holds the public entry points.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

import numpy as np

from ..errors import IkcheckError
from . import confine as _confine
from .command_protocol import CMD_WINDOW, MAX_LINE_BYTES, CommandProtocol
from .protocols import Limits, TargetLoadError, checked_confinement
from .python_protocol import AHEAD_CHUNKS, CHUNK, DEATH_REPORT_WAIT, PythonProtocol
from .results import STATUSES, CallOutcome, OutputSummary, TargetRun
from .run_state import GiveUp
from .runner import PROGRESS_INTERVAL, Runner
from .specs import Command, robot_dict_of, spec_from_callable, spec_from_string
from .transport import (
    EXIT_WAIT,
    HEAD_BYTES,
    IDLE_POLLS,
    PIPE_BYTES,
    POLL_SLEEP,
    READ_BYTES,
    REAP_WAIT,
    WORKER_ENV,
    WORKER_PY,
    Transport,
    describe_exit,
    worker_env,
)

__all__ = [
    "AHEAD_CHUNKS",
    "CHUNK",
    "CMD_WINDOW",
    "DEATH_REPORT_WAIT",
    "EXIT_WAIT",
    "HEAD_BYTES",
    "IDLE_POLLS",
    "MAX_LINE_BYTES",
    "PIPE_BYTES",
    "POLL_SLEEP",
    "PROGRESS_INTERVAL",
    "READ_BYTES",
    "REAP_WAIT",
    "STATUSES",
    "WORKER_ENV",
    "WORKER_PY",
    "CallOutcome",
    "Command",
    "GiveUp",
    "OutputSummary",
    "TargetLoadError",
    "TargetRun",
    "TargetSession",
    "checked_confinement",
    "describe_exit",
    "run_target",
    "worker_env",
]


def _as_poses(poses) -> np.ndarray:
    P = np.asarray(poses, dtype=np.float64)
    if P.shape == (4, 4):
        P = P[None]
    if P.ndim != 3 or P.shape[1:] != (4, 4):
        raise IkcheckError(f"poses must have shape (N, 4, 4), got {P.shape}")
    return np.ascontiguousarray(P)


def session_args(spec, robot, timeout: float, load_timeout: float):
    """(protocol class, load instructions, robot dict, n) of a ``TargetSession``; raises
    ``IkcheckError`` for bad timeouts, ``TargetLoadError`` for a spec naming nothing."""
    robot_dict, n = robot_dict_of(robot)
    if not (timeout > 0 and load_timeout > 0):
        raise IkcheckError(
            f"timeouts must be positive, got timeout={timeout}, load_timeout={load_timeout}"
        )
    if isinstance(spec, Command):
        return CommandProtocol, spec, robot_dict, n
    if isinstance(spec, str):
        return PythonProtocol, spec_from_string(spec), robot_dict, n
    if callable(spec):
        return PythonProtocol, spec_from_callable(spec), robot_dict, n
    raise TargetLoadError(
        f"cannot load {spec!r}: expected 'file.py:function', "
        "'package.module:function', a callable or a Command"
    )


class TargetSession:
    """A tested implementation loaded in its worker, for one or more runs.

    The worker starts loading at once, in the background, so the caller can do its own work
    (sampling, the reference solutions) while the implementation imports::

        with TargetSession("my_ik.py:ik", robot, timeout=2.0) as session:
            cases = ...                      # ikcheck's own work, in parallel
            run = session.run(poses)         # waits for the load if needed

    Parameters are those of ``run_target``, and ``prestarted``: a ``Transport`` on which a
    worker was started ahead (``prestart.py``; used when its settings are this session's,
    else discarded; closed with the session either way). Raises ``TargetLoadError`` at
    once for a spec that names no file or module or a command that cannot start, and from
    the first ``run`` (or ``wait_loaded``) for one that fails while loading. ``hide``:
    with ``confine``, paths the tested code may not read even inside a granted folder
    (verify's case cache; ``confine.make_plan``). Later runs
    reuse the loaded worker (restarted as needed). ``close`` kills it and removes its
    directory.
    """

    def __init__(
        self,
        spec,
        robot,
        *,
        timeout: float = 2.0,
        load_timeout: float = 30.0,
        memory_mb: float | None = 2048,
        no_network: bool = True,
        confine: bool = False,
        forbid: Sequence[str] = (),
        confine_context: str = "run",
        prestarted: Transport | None = None,
        hide: Sequence[str] = (),
    ):
        try:
            protocol_cls, load, robot_dict, n = session_args(spec, robot, timeout, load_timeout)
        except BaseException:
            if prestarted is not None:
                prestarted.close()
            raise
        if prestarted is not None and (
            protocol_cls is not PythonProtocol or prestarted.home != confine
        ):
            prestarted.close()  # not a worker this session can use
            prestarted = None
        transport = prestarted if prestarted is not None else Transport(home=confine)
        try:
            plan = (
                _confine.make_plan(
                    code_paths=protocol_cls.code_paths(load),
                    write_dir=transport.workdir,
                    forbid=list(forbid),
                    hide=hide,
                    network_off=no_network,
                    context=confine_context,
                    environ=transport.env,
                )
                if confine
                else None
            )
            limits = Limits(float(timeout), float(load_timeout), memory_mb, no_network, plan)
            self._runner = Runner(protocol_cls(load, robot_dict, n, limits, transport), transport)
            self._n = n
        except BaseException:
            transport.close()
            raise
        try:
            self._runner.start()
        except BaseException:
            self._runner.close()
            raise

    @property
    def run_started(self) -> float:
        """When the last run began (``time.monotonic()``; its poses checked, nothing sent)."""
        return self._runner.state.started_at

    def wait_loaded(self) -> None:
        """Block until the implementation has loaded; raise TargetLoadError if it cannot."""
        try:
            self._runner.wait_loaded()
        except TargetLoadError as exc:
            exc.confinement = self._runner.isolation.get("confinement")
            raise

    def run(
        self,
        poses,
        *,
        progress: Callable[[int, int], None] | None = None,
        total_timeout: float | None = None,
        on_outcomes: Callable[[int, list], None] | None = None,
        starts=None,
        give_up: GiveUp | None = None,
    ) -> TargetRun:
        """Call the implementation on every pose; see ``run_target``.

        ``give_up``: stop calling an implementation that only times out, and count the
        calls not made as timeouts (``GiveUp``; ``TargetRun.stopped_early`` says so);
        None calls it on every pose.

        ``starts`` (N, n), optional: the start configuration of each pose, the ``q0`` of an
        ``f(T, robot, q0)`` and the ``"q0"`` field of an --ik-cmd request line (None: an
        ``f(T, robot, q0)`` gets ``q0=None``, request lines have no ``"q0"``).

        ``on_outcomes(done, outcomes)``, when given, is called during the run each time more
        calls have finished (not after the last one): ``outcomes[:done]`` are final
        ``CallOutcome``s, in pose order (the list itself is the run's, to read only). It
        lets the caller work on the answers in hand while the worker computes the next
        ones; a slow ``on_outcomes`` delays the parent's reading, which only ever makes
        the per-call time limit more lenient, never a call a timeout. An exception in it
        ends the run (the worker is killed) and propagates. Not called for a ``Command``
        (ikcheck times its calls by its own reading, which a busy parent would inflate).
        """
        P = _as_poses(poses)
        if starts is not None:
            starts = np.ascontiguousarray(starts, dtype=np.float64)
            if starts.shape != (len(P), self._n):
                raise IkcheckError(
                    f"starts must have shape ({len(P)}, {self._n}), got {starts.shape}"
                )
        try:
            return self._runner.run(P, progress, total_timeout, on_outcomes, starts, give_up)
        except TargetLoadError as exc:
            exc.confinement = self._runner.isolation.get("confinement")
            raise

    def close(self) -> None:
        """Kill the worker and all it started, remove its working directory."""
        self._runner.close()

    def __enter__(self) -> TargetSession:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def run_target(
    spec,
    robot,
    poses,
    *,
    timeout: float = 2.0,
    load_timeout: float = 30.0,
    memory_mb: float | None = 2048,
    progress: Callable[[int, int], None] | None = None,
    total_timeout: float | None = None,
    no_network: bool = True,
    on_outcomes: Callable[[int, list], None] | None = None,
) -> TargetRun:
    """Call a tested IK on every pose, each call isolated and bounded.

    Parameters
    ----------
    spec : str, callable or Command
        ``"path/to/file.py:func"``, ``"pkg.module:func"`` (func defaults to ``ik``), a
        Python callable, or ``Command("program args")`` for the --ik-cmd protocol.
    robot : Robot or dict
        The robot; the tested code gets ``robot.to_dict()`` (a fresh copy every call).
    poses : array_like, shape (N, 4, 4) or (4, 4)
        TCP poses in the world frame, metres.
    timeout : float
        Seconds one call may take; a call over it is a ``timeout`` and the implementation is
        restarted for the next pose.
    load_timeout : float
        Seconds starting and importing the implementation may take (every start).
    memory_mb : float or None
        Address-space limit of the worker (RLIMIT_AS, MiB); None for no limit.
    progress : callable(done, total), optional
        Called at most every PROGRESS_INTERVAL s and once at the end.
    total_timeout : float, optional
        Seconds for the whole run, loading included; poses not run by then are ``timeout``
        outcomes saying so (a first load slower than that is still bounded by
        ``load_timeout``). Without it the run is bounded by about N x (timeout + restart)
        when every call hangs.
    no_network : bool
        Put the worker in an empty network namespace where Linux allows it.
    on_outcomes : callable(done, outcomes), optional
        Called during the run as calls finish; see ``TargetSession.run``.

    Returns
    -------
    TargetRun

    Raises
    ------
    TargetLoadError
        The implementation cannot be loaded or started (before any call). Nothing the
        tested code does during calls raises.
    """
    P = _as_poses(poses)
    t0 = time.monotonic()
    with TargetSession(
        spec,
        robot,
        timeout=timeout,
        load_timeout=load_timeout,
        memory_mb=memory_mb,
        no_network=no_network,
    ) as session:
        run = session.run(
            P, progress=progress, total_timeout=total_timeout, on_outcomes=on_outcomes
        )
        run.seconds_load += session.run_started - t0  # starting the worker, before the run
    run.seconds_total = time.monotonic() - t0  # all of it, the clean-up included
    return run
