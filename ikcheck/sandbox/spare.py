"""A worker started when one ``verify(..., spare_worker=True)`` ends, for the next one.

Starting a worker (a fresh interpreter importing numpy) is the largest fixed cost of an
API ``verify`` of a fast IK: ~0.12-0.2 s, on the critical path, since the run cannot call
the IK before it. ``start`` starts one as ``prestart`` does for the command line (the same
``worker.py``, the same steps, waiting for its ``M_INIT``), and the next ``verify`` in this
process takes it (``take``); its ``TargetSession`` then uses it only when its settings are
the run's, else kills it and starts its own (``Transport.take_prestarted``), so reports
are the same with a spare or without.

It is opt-in, because a library should not leave processes behind by surprise: the spare
is an idle interpreter (tens of MB) living until it is taken, replaced by the next
``start``, or the process exits (killed at exit, ``discard``; it dies with this process
anyway, and with the thread that started it, PR_SET_PDEATHSIG). It is taken only by the
thread and the process that started it (a fork's child, or another thread, starts its own
worker), and only while it is alive and the environment and resource limits a fresh worker
would get are still those it got; anything else kills it and the run starts afresh.
"""

from __future__ import annotations

import atexit
import os
import threading

from .transport import Transport, worker_env

_lock = threading.Lock()
#: (the spare's transport, (pid, thread) that started it, what it inherited), or None.
_spare: tuple[Transport, tuple[int, int], tuple] | None = None
_exit_hook = False


def _inherited() -> tuple:
    """What a worker inherits from this process beyond its environment (``worker_env``):
    the resource limits (soft and hard) of every ``RLIMIT_*`` the system has."""
    try:
        import resource
    except ImportError:  # not POSIX
        return ()
    names = sorted(n for n in dir(resource) if n.startswith("RLIMIT_"))
    return tuple((n, resource.getrlimit(getattr(resource, n))) for n in names)


def _owner() -> tuple[int, int]:
    return os.getpid(), threading.get_ident()


def start(start_settings: dict) -> bool:
    """Start a worker with ``start_settings`` (``transport.worker_start``; unconfined) for
    the next ``take``; a spare already waiting is killed. False (no spare) where the system
    refuses a new process or folder: the next run starts its own, as without a spare."""
    global _spare, _exit_hook
    try:
        transport = Transport(home=False)
    except OSError:
        return False
    try:
        transport.prestart(start_settings)
    except OSError:
        transport.close()
        return False
    except BaseException:
        transport.close()
        raise
    with _lock:
        old, _spare = _spare, (transport, _owner(), _inherited())
        if not _exit_hook:
            atexit.register(discard)
            _exit_hook = True
    if old is not None and old[1][0] == os.getpid():  # (not a fork's copy of another's)
        old[0].close()
    return True


def take() -> Transport | None:
    """The spare ``start`` started (the caller closes it), or None: none waits, another
    process or thread started it, it has died, or what it inherited has changed since."""
    global _spare
    with _lock:
        spare = _spare
        if spare is None or spare[1] != _owner():
            return None  # (a fork's copy of another process's spare is left alone)
        _spare = None
    transport, _, inherited = spare
    same = transport.env == worker_env(transport.workdir) and inherited == _inherited()
    if same and transport.prestarted_alive():
        return transport
    transport.close()
    return None


def discard() -> None:
    """Kill the spare, if this process started it, and remove its folder."""
    global _spare
    with _lock:
        spare = _spare
        if spare is None or spare[1][0] != os.getpid():
            return
        _spare = None
    spare[0].close()
