"""The per-call time limit, net of the time a busy machine kept the call off the CPU.

A call's wall time grows with the machine's load: on 2 cores shared with 4 busy
processes a call that needs 0.6 s of CPU takes 1.8 s, so a wall-time limit would fail a
correct IK on a loaded machine and pass it on an idle one. Linux counts, per thread, the
time it was ready to run and waiting for a CPU (the second field of
``/proc/PID/task/TID/schedstat``, "run delay"). A call's own time is its wall time less
the delay of the thread making it (the main thread of the process answering: other
threads the tested code starts cannot lend it theirs): time computing, sleeping or
blocked on anything but the CPU all count, so a call that sleeps or hangs still times out
after the limit.

Reading costs a file read, so a call is looked at only once it has run ``FIRST_LOOK`` of
its limit (fast calls never are). That first part counts in full
(its delay is unknown); after it, each look subtracts the delay since the last. The wall
time of a call stays below ``MAX_STRETCH`` times its limit whatever the delay, which
keeps a run bounded. Where there is no schedstat (another OS, a kernel without it) the
limit is wall time.
"""

from __future__ import annotations

import os
from collections.abc import Callable

#: The share of the limit a call runs before its run delay is first read.
FIRST_LOOK = 0.25
#: A call's wall time never exceeds this many times its limit.
MAX_STRETCH = 5.0

HAVE_SCHEDSTAT = os.path.exists("/proc/self/schedstat")


def run_delay(pid: int) -> int | None:
    """Run delay (ns) of the main thread of process ``pid``, None if it cannot be read."""
    return run_delay_of(pid, pid)


def run_delay_of(pid: int, tid: int) -> int | None:
    """Run delay (ns) of thread ``tid`` of process ``pid``, None if it cannot be read."""
    try:
        fd = os.open(f"/proc/{pid}/task/{tid}/schedstat", os.O_RDONLY)
    except OSError:
        return None
    try:
        fields = os.read(fd, 128).split()
    finally:
        os.close(fd)
    return int(fields[1]) if len(fields) >= 2 and fields[1].isdigit() else None


class CallClock:
    """When the current call runs out of time, with the machine's run delay allowed for.

    ``due(start, limit, now, pid)`` is the next time to look at the call that began at
    ``start`` (monotonic seconds) with ``limit`` seconds allowed, run by process
    ``pid()`` (a callable: the process may change, or be unknown, None); at or after
    that time, calling ``due`` again either moves it (the call was delayed) or returns
    a time <= now: the call is over its limit.
    """

    def __init__(self, enabled: bool | None = None) -> None:
        self.enabled = HAVE_SCHEDSTAT if enabled is None else enabled
        self._start: float | None = None
        self._waited = 0.0  # run delay allowed for so far, s
        self._next = 0.0
        self._seen: int | None = None  # the run delay (ns) at the last look
        self._looked = False
        self._seen_at = 0.0
        self._net = 0.0  # the call's own seconds up to _seen_at
        self._over = False

    def due(self, start: float, limit: float, now: float, pid: Callable[[], int | None]) -> float:
        if start != self._start:
            self._start, self._seen, self._net, self._waited = start, None, 0.0, 0.0
            self._looked = False
            self._over = not self.enabled
            self._next = start + (limit * FIRST_LOOK if self.enabled else limit)
        if now < self._next or self._over:
            return self._next
        process = pid()
        delay = run_delay(process) if process is not None else None
        if not self._looked:  # the first look: everything so far counts
            self._looked = True
            self._net = now - start
        else:
            waited = 0.0
            if delay is not None and self._seen is not None:
                waited = min(now - self._seen_at, max(0, delay - self._seen) / 1e9)
            self._net += (now - self._seen_at) - waited
            self._waited += waited
        self._seen, self._seen_at = delay, now
        self._next = min(now + max(0.0, limit - self._net), start + MAX_STRETCH * limit)
        self._over = self._next <= now  # fixed from now on: the call is over its limit
        return self._next

    def stretched_wall(self, now: float) -> float:
        """The current call's wall time if run delay of 10 ms or more was allowed for
        (the limit was stretched), else 0.0."""
        if self._start is None or self._waited < 0.01:
            return 0.0
        return now - self._start
