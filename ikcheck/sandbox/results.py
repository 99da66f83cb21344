"""What a run of a tested IK gives: one ``CallOutcome`` per pose, in a ``TargetRun``."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: Every status a call can end with.
STATUSES = ("ok", "crash", "timeout", "invalid")


@dataclass
class CallOutcome:
    """What one call of the tested IK gave.

    Attributes
    ----------
    status : str
        ``ok``, ``crash``, ``timeout`` or ``invalid``.
    solutions : ndarray of shape (k, n) or None
        The returned joint vectors (float64, finite, SI), only when ``status == "ok"``.
    message : str
        Why, when not ok: the exception and the tested code's traceback, the exit status or
        signal, the time limit, or what was wrong with the output.
    seconds : float
        Time of the call as measured in the worker (for --ik-cmd: by ikcheck, from the
        request to the answer line); the time limit for a timeout.
    nan_rows : int
        Rows of the answer that were entirely NaN (a fixed-slot IK's empty slots), dropped
        from ``solutions``; verify reports them (``--strict``: an invalid output).
    """

    status: str
    solutions: np.ndarray | None = None
    message: str = ""
    seconds: float = 0.0
    nan_rows: int = 0


@dataclass(frozen=True)
class OutputSummary:
    """What the tested code wrote to one stream: total byte count, and its first bytes."""

    bytes: int = 0
    head: str = ""


@dataclass
class TargetRun:
    """Everything one run learned.

    ``outcomes`` has one ``CallOutcome`` per pose, in order. ``stdout``/``stderr`` summarise
    what the implementation wrote during the run (its loading included, for the first run
    of a session; for --ik-cmd, stdout is the protocol and stays empty here).
    ``restarts`` counts restarts of the implementation after a crash or a timeout.
    ``seconds_in_target`` is the summed call time (``CallOutcome.seconds``);
    ``seconds_total`` the wall time of the run; ``seconds_load`` the part of it spent
    waiting for the implementation to start and load (0 when a ``TargetSession`` had
    loaded it already). ``isolation`` says which protections were in force (``network``:
    an empty network namespace; ``memory_mb``; ``fast_restart``: restarts fork from the
    loaded state instead of starting a new interpreter). ``seconds_import``: of
    ``seconds_load``, the part spent importing the tested code itself (the last step of
    the load; as measured by the worker, so only an indication), the rest being the
    worker's own start (interpreter, numpy, isolation); 0 for a ``Command``.
    ``stopped_early``: None, or, when the last poses were counted as timeouts without
    being run (the total time limit, or a hopeless run: ``run_state.GiveUp``), a dict
    ``reason`` (a clause), ``calls_made``, ``not_run``.
    """

    outcomes: list[CallOutcome]
    stdout: OutputSummary
    stderr: OutputSummary
    restarts: int
    seconds_in_target: float
    seconds_total: float
    seconds_load: float = 0.0
    isolation: dict = field(default_factory=dict)
    seconds_import: float = 0.0
    stopped_early: dict | None = None

    @property
    def counts(self) -> dict[str, int]:
        """Number of outcomes of each status (every status present, possibly 0)."""
        counts = dict.fromkeys(STATUSES, 0)
        for o in self.outcomes:
            counts[o.status] += 1
        return counts
