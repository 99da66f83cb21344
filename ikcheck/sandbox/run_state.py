"""How far one run over N poses has got: what was sent, what was answered, restarts.

Calls are answered in pose order, so two counters say it all: ``outcomes[:resolved]`` are
final, poses ``resolved .. sent - 1`` are with the target, the rest are still to send.
Every protocol records each batch it sends (one pose for --ik-cmd, a chunk for a Python
worker) with the time it sent it, which is when the call of the batch's first pending
pose can have started at the earliest: the per-call time limit counts from there.
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from .results import CallOutcome


@dataclass(frozen=True)
class GiveUp:
    """When a run stops calling a target that only times out (a hopeless run).

    After ``in_row`` timeouts in a row, or ``of_first`` timeouts among the first ``first``
    calls (most of them), the calls still to make would very likely time out too, each
    costing the per-call limit and a restart: an IK that hangs on every call would take
    N x timeout (about 25 min at verify's defaults). The run counts them as timeouts
    without making them, and says so (``TargetRun.stopped_early``). With the defaults and
    verify's 2 s limit, an always-hanging IK is judged after 5 calls, ~10 s.
    """

    in_row: int = 5
    first: int = 20
    of_first: int = 11

    def reason(self, outcomes: list, resolved: int) -> str:
        """Why the run is hopeless after its first ``resolved`` outcomes, or "" if it is not."""
        last = outcomes[max(0, resolved - self.in_row) : resolved]
        if len(last) == self.in_row and all(o.status == "timeout" for o in last):
            return f"the IK timed out on {self.in_row} calls in a row"
        early = sum(o.status == "timeout" for o in outcomes[: min(resolved, self.first)])
        if early >= self.of_first:
            return f"the IK timed out on {early} of its first {min(resolved, self.first)} calls"
        return ""


@dataclass
class RunState:
    """The progress of one run; times are ``time.monotonic()`` seconds.

    Attributes
    ----------
    poses : ndarray of shape (N, 4, 4)
        The poses of the run, C-contiguous float64.
    starts : ndarray of shape (N, n) or None
        The start configuration of each pose (the ``q0`` of ``f(T, robot, q0)``), or None.
    started_at : float
        When the run began.
    run_deadline : float or None
        When the whole run must end (``total_timeout``), None for no limit.
    outcomes : list of CallOutcome or None, length N
        The outcome of each pose once resolved.
    resolved : int
        Poses resolved so far (the index of the next pose to resolve).
    sent : int
        Poses sent to the target so far (the index of the next pose to send).
    last_resolved_at : float
        When the last pose was resolved (or the target became ready to answer).
    restarts : int
        Restarts of the implementation after a crash or a timeout.
    seconds_in_target : float
        The summed ``CallOutcome.seconds``.
    batches : deque of (end index, time sent)
        The batches sent and not yet all resolved, oldest first.
    stopped_early : dict or None
        Set when the run resolved its last poses without calling the target
        (``stop_early``): ``reason``, ``calls_made``, ``not_run``.
    """

    poses: np.ndarray
    started_at: float
    run_deadline: float | None
    starts: np.ndarray | None = None
    outcomes: list[CallOutcome | None] = field(init=False)
    resolved: int = 0
    sent: int = 0
    last_resolved_at: float = field(init=False)
    restarts: int = 0
    seconds_in_target: float = 0.0
    batches: deque = field(default_factory=deque)
    stopped_early: dict | None = None

    def __post_init__(self) -> None:
        self.outcomes = [None] * len(self.poses)
        self.last_resolved_at = self.started_at

    @classmethod
    def begin(
        cls, poses: np.ndarray, total_timeout: float | None, starts: np.ndarray | None = None
    ) -> RunState:
        """A run over ``poses`` (N, 4, 4) (start configurations ``starts`` (N, n) or None)
        starting now, ``total_timeout`` s at most."""
        now = time.monotonic()
        deadline = None if total_timeout is None else now + float(total_timeout)
        return cls(poses, now, deadline, starts)

    @property
    def total(self) -> int:
        """N, the number of poses."""
        return len(self.outcomes)

    @property
    def finished(self) -> bool:
        """Every pose has its outcome."""
        return self.resolved >= self.total

    @property
    def calls_out(self) -> bool:
        """Some poses were sent and are not resolved yet."""
        return self.resolved < self.sent

    def resolve(
        self,
        status: str,
        solutions=None,
        message: str = "",
        seconds: float = 0.0,
        now: float | None = None,
        nan_rows: int = 0,
    ) -> None:
        """Record the outcome of the next pose; ``now`` defaults to the current time;
        ``nan_rows`` the empty (all-NaN) slots dropped from ``solutions``."""
        self.outcomes[self.resolved] = CallOutcome(status, solutions, message, seconds, nan_rows)
        self.seconds_in_target += seconds
        self.resolved += 1
        self.last_resolved_at = time.monotonic() if now is None else now

    def resolve_rest(self, status: str, message: str) -> None:
        """Give every pose not resolved yet the same outcome (not run)."""
        while self.resolved < self.total:
            self.resolve(status, None, message)

    def stop_early(self, reason: str) -> None:
        """Resolve every pose not resolved yet as a ``timeout`` that was not run, because
        ``reason`` (a clause: "the total time limit of 5 s was reached"), and record it."""
        made = self.resolved
        self.resolve_rest("timeout", f"not run: {reason}")
        self.stopped_early = {
            "reason": reason,
            "calls_made": made,
            "not_run": self.total - made,
        }

    def record_sent(self, end: int, now: float) -> None:
        """Poses ``sent .. end - 1`` were sent as one batch at ``now``."""
        self.batches.append((end, now))
        self.sent = end

    def next_sent_at(self, default: float) -> float:
        """When the batch holding the next pose to resolve was sent; ``default`` when that
        pose was not sent (since the last ``resend_from_next``)."""
        batches = self.batches
        while batches and batches[0][0] <= self.resolved:
            batches.popleft()
        return batches[0][1] if batches else default

    def restart_clock(self, now: float) -> None:
        """The target starts answering only ``now`` (a call process that has just loaded):
        the poses already sent to it count their time from ``now``."""
        self.batches = type(self.batches)((end, now) for end, _ in self.batches)
        self.last_resolved_at = now

    def resend_from_next(self, now: float) -> None:
        """A fresh target (a restart, a new call process) answers from the next pose on:
        what was sent to the previous one is sent again, and its time counts from ``now``."""
        self.batches.clear()
        self.sent = self.resolved
        self.last_resolved_at = now
