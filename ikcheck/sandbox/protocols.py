"""The interface between the run loop and one kind of target.

A ``TargetProtocol`` knows how to start its kind of target on a ``Transport``, how to
tell that it has loaded, how to encode requests and decode answers, and what a timeout or
a death means for the run. The run loop (``runner.py``) calls exactly the methods declared
here and nothing else. Two kinds exist: ``python_protocol.PythonProtocol`` (a Python
function in ``worker.py``, framed binary messages, a zygote that forks call processes) and
``command_protocol.CommandProtocol`` (an --ik-cmd program, JSON lines on stdin/stdout).
"""

from __future__ import annotations

import json
import time
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass

from . import confine as _confine
from . import worker as _w
from .call_clock import CallClock
from .proctree import CallProcess
from .run_state import RunState
from .specs import TargetLoadError  # noqa: F401  (the protocols' modules import it from here)
from .transport import Transport


@dataclass(frozen=True)
class Limits:
    """What bounds a target: ``timeout`` (s per call), ``load_timeout`` (s per start),
    ``memory_mb`` (RLIMIT_AS in MiB, or None), ``no_network`` (an empty network namespace
    where Linux allows it), ``confinement`` (the plan of ``confine.make_plan``, or None)."""

    timeout: float
    load_timeout: float
    memory_mb: float | None
    no_network: bool
    confinement: dict | None = None


def untrusted_object(body: bytes) -> dict | None:
    """The JSON object in ``body`` (bytes from the tested code's side), or None when it is
    not one: malformed, not UTF-8, nested too deeply for the parser (RecursionError), or
    another type."""
    try:
        got = json.loads(body)
    except (ValueError, UnicodeDecodeError, RecursionError):
        return None
    return got if isinstance(got, dict) else None


def checked_confinement(body: bytes) -> dict:
    """A worker's confinement report (JSON bytes) reduced to known keys and types."""
    got = untrusted_object(body)
    if got is None:
        return _confine.unconfined_report("unreadable confinement report")
    out = {k: got.get(k) is True for k in _confine.PROTECTIONS}
    for key in ("mechanisms", "notes"):
        items = got.get(key, [])
        if isinstance(items, list) and all(isinstance(m, str) for m in items):
            if items or key == "mechanisms":
                out[key] = [_w.short(m, 200) for m in items[:32]]
    return out


class TargetProtocol(ABC):
    """How the run loop talks to one kind of target through ``transport``.

    Attributes every protocol keeps: ``transport``; ``limits``; ``robot_dict`` (what the
    tested code gets) and ``n`` (its joint count); ``isolation`` (which protections were
    in force, as ``TargetRun.isolation``); ``import_seconds`` (importing the tested code
    at the last load, as the worker measured it; 0 where unknown); ``load_deadline``
    (monotonic time by which the process being started must have loaded); ``clock`` (the
    per-call limit net of the machine's run delay, ``call_clock.CallClock``).
    """

    #: Whether the run hands outcomes to ``on_outcomes`` during the run: only where the
    #: call times are measured by the worker, which a busy parent cannot inflate.
    streams: bool = True

    def __init__(self, robot_dict: dict, n: int, limits: Limits, transport: Transport) -> None:
        self.transport = transport
        self.limits = limits
        self.robot_dict = robot_dict
        self.n = n
        self.isolation: dict = {"memory_mb": limits.memory_mb}
        if limits.confinement is not None:
            self.isolation["confinement"] = _confine.unconfined_report("not reported")
        self.import_seconds = 0.0
        self.load_deadline = 0.0
        self.clock = CallClock()

    def _call_due(self, start: float, limit: float) -> float:
        """When the call that began at ``start`` is over ``limit`` seconds of its own time."""
        return self.clock.due(start, limit, time.monotonic(), self._answering_pid)

    def _answering_pid(self) -> int | None:
        """The process running the calls (ikcheck's pid numbering), None if unknown."""
        process = self.transport.process
        return None if process is None else process.pid

    def _timeout_text(self, now: float, hint: str = "") -> str:
        """What a call over its limit is told (``hint`` added); its wall time too when the
        machine's run delay was allowed for."""
        text = f"no answer within {self.limits.timeout:g} s (time limit per call{hint}"
        wall = self.clock.stretched_wall(now)
        if wall:
            text += f"; {wall:.3g} s of wall time, the rest waiting for a busy CPU"
        return text + ")"

    @staticmethod
    @abstractmethod
    def code_paths(load) -> list[str]:
        """Files and folders of the tested code ``load`` that it may read when confined."""

    @abstractmethod
    def start(self) -> None:
        """Start a process on the transport and send what it needs to load.

        Raises TargetLoadError when it cannot start."""

    @abstractmethod
    def await_loaded(self, state: RunState, first: bool) -> None:
        """Block until the started process has loaded the implementation (``first``: its
        first start in this session), and make ``state`` send from its next pose on.

        Raises TargetLoadError (the process stopped) when it cannot load."""

    @abstractmethod
    def send_more(self, state: RunState, now: float) -> None:
        """Queue and write the next requests, as many as the protocol keeps ahead."""

    @abstractmethod
    def call_deadline(self, state: RunState) -> float | None:
        """When the call of the next pose is over its time limit (monotonic s), or None
        when no call is out."""

    @abstractmethod
    def take(self, state: RunState) -> None:
        """Parse the answers in ``transport.results`` into outcomes; a garbled channel
        resolves the next pose and stops the process."""

    @abstractmethod
    def on_timeout(self, state: RunState, now: float) -> None:
        """``call_deadline`` has passed: resolve the call and stop what runs it."""

    @abstractmethod
    def on_death(self, state: RunState, now: float) -> None:
        """The transport saw the process end: take its last answers, resolve the call it
        died in, stop it."""

    @abstractmethod
    def busy(self, state: RunState) -> bool:
        """Some call is still running, so the process cannot serve another run."""

    @abstractmethod
    def call_processes(self) -> Sequence[CallProcess]:
        """Call processes to kill, with their process groups, with the process (each
        checked to be the worker's; never a bare pid from the untrusted side)."""

    def record_confinement(self, body: bytes) -> None:
        """Take the worker's confinement report (sent before the tested code ran)."""
        self.isolation["confinement"] = checked_confinement(body)

    def last_answers(self, state: RunState) -> int | None:
        """The exit code of a process seen ending (None: it closed its result channel yet
        runs on), after taking every answer it wrote before: those calls did finish."""
        code = self.transport.collect_last_output()
        self.take(state)
        return code
