"""The parent's event loop: one run over N poses, for any ``TargetProtocol``.

The loop sends requests ahead (``send_more``), waits on the transport until the next call
deadline (``call_deadline``) or the run's, parses what came (``take``), and turns a
process's end or a passed deadline into outcomes (``on_death``, ``on_timeout``); without a
process it restarts the implementation. It calls the protocol's declared methods only.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from .protocols import TargetLoadError, TargetProtocol
from .results import TargetRun
from .run_state import GiveUp, RunState
from .transport import Transport

#: Seconds between two calls of the progress callback.
PROGRESS_INTERVAL = 0.1
#: Once every pose is sent and at most this many answers are awaited, the loop waits for
#: each answer as it comes (``Transport.pump``'s ``eager``) instead of polling: the end
#: of the run is then not delayed by a poll's sleep. Only where the worker times the calls
#: (``TargetProtocol.streams``): where ikcheck's reading is the timing (--ik-cmd), reading
#: sooner would change the last calls' times.
EAGER_CALLS = 16


class Runner:
    """A target driven by ``protocol`` over ``transport``, for one or more runs.

    ``state`` is the current (or last) run's ``RunState``.
    """

    def __init__(self, protocol: TargetProtocol, transport: Transport) -> None:
        self.protocol = protocol
        self.transport = transport
        self.state = RunState.begin(np.empty((0, 4, 4)), None)

    @property
    def isolation(self) -> dict:
        """Which protections are in force (as ``TargetRun.isolation``)."""
        return self.protocol.isolation

    def start(self) -> None:
        """Start the implementation's process (loading goes on in the background)."""
        self.protocol.start()

    def wait_loaded(self) -> None:
        """Block until the implementation has loaded, starting it if needed; raise
        TargetLoadError if it cannot."""
        if not self.transport.ready:
            if not self.transport.has_process:
                self.protocol.start()
            self._load(first=True)

    def _load(self, first: bool) -> None:
        self.protocol.await_loaded(self.state, first)
        self.transport.mark_ready()

    def _restart(self) -> None:
        """Start the implementation again after a crash or a timeout; wait until ready."""
        self.protocol.start()
        self._load(first=False)
        self.state.restarts += 1

    def run(
        self,
        poses: np.ndarray,
        progress: Callable[[int, int], None] | None,
        total_timeout: float | None,
        on_outcomes: Callable[[int, list], None] | None = None,
        starts: np.ndarray | None = None,
        give_up: GiveUp | None = None,
    ) -> TargetRun:
        """One outcome per pose of ``poses`` (N, 4, 4) (start configurations ``starts``
        (N, n) or None); see ``TargetSession.run``."""
        protocol, transport = self.protocol, self.transport
        state = self.state = RunState.begin(poses, total_timeout, starts)
        seconds_load = 0.0
        handed = 0  # outcomes handed to on_outcomes so far
        last_progress = 0.0
        if not protocol.streams:
            on_outcomes = None

        def report_progress(now: float, final: bool = False) -> None:
            nonlocal last_progress
            if progress is not None and (final or now - last_progress >= PROGRESS_INTERVAL):
                last_progress = now
                progress(state.resolved, state.total)

        try:
            if not transport.ready:
                self.wait_loaded()
                seconds_load = time.monotonic() - state.started_at
            while not state.finished:
                now = time.monotonic()
                if state.run_deadline is not None and now >= state.run_deadline:
                    if protocol.busy(state):  # a call is running: the worker cannot be reused
                        transport.stop(protocol.call_processes())
                    limit = state.run_deadline - state.started_at
                    state.stop_early(f"the total time limit of {limit:g} s was reached")
                    break
                if not transport.has_process:
                    try:
                        self._restart()
                    except TargetLoadError as exc:
                        state.resolve_rest("crash", f"could not restart the implementation: {exc}")
                        break
                    continue
                protocol.send_more(state, now)
                due = protocol.call_deadline(state)
                wait = 1.0 if due is None else due - now
                if state.run_deadline is not None:
                    wait = min(wait, state.run_deadline - now)
                last_few = state.sent >= state.total and state.sent - state.resolved <= EAGER_CALLS
                transport.pump(wait, eager=last_few and protocol.streams)
                protocol.take(state)
                now = time.monotonic()
                if transport.has_process and transport.ended:
                    protocol.on_death(state, now)
                elif transport.has_process:
                    due = protocol.call_deadline(state)
                    if due is not None and now >= due:
                        protocol.on_timeout(state, now)
                        why = give_up.reason(state.outcomes, state.resolved) if give_up else ""
                        if why and not state.finished:
                            if protocol.busy(state):
                                transport.stop(protocol.call_processes())
                            state.stop_early(f"{why}; ikcheck stopped calling it")
                report_progress(now)
                if on_outcomes is not None and handed < state.resolved < state.total:
                    if transport.has_process:
                        protocol.send_more(state, now)  # work for the worker while on_outcomes runs
                    handed = state.resolved
                    on_outcomes(handed, state.outcomes)
            report_progress(time.monotonic(), final=True)
        finally:
            # calls still out (the total time limit, an exception): never reuse the worker
            if protocol.busy(state):
                transport.stop(protocol.call_processes())
        if transport.has_process:
            transport.drain_output()  # printed up to its last answer
        stdout, stderr = transport.take_output()
        import_seconds = protocol.import_seconds
        return TargetRun(
            outcomes=list(state.outcomes),
            stdout=stdout,
            stderr=stderr,
            restarts=state.restarts,
            seconds_in_target=state.seconds_in_target,
            seconds_total=time.monotonic() - state.started_at,
            seconds_load=seconds_load,
            isolation=dict(protocol.isolation),
            seconds_import=min(import_seconds, seconds_load) if seconds_load else 0.0,
            stopped_early=state.stopped_early,
        )

    def close(self) -> None:
        """Kill the worker and everything it started; remove its directory."""
        calls = self.protocol.call_processes()
        self.transport.close(calls)
        for call in calls:
            call.close()
