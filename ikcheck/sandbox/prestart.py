"""The worker of ``ikcheck verify --ik``, started before ikcheck has even parsed the command.

A fresh worker (an interpreter importing numpy, then the tested code) takes 0.15-0.3 s to
start, and the command's own imports take longer still. ``start`` starts one first thing
(``ikcheck/__main__.py``), with the settings the command has by default; ``verify`` then
hands it to its ``TargetSession`` (``claim``), which uses it only if the run has the same
settings (``transport.worker_start``: confinement, network, memory), else kills it and
starts its own.

It is the worker a ``TargetSession`` starts, only earlier: the same fresh interpreter
(``worker.py``), which takes the same steps in the same order (dies with ikcheck, becomes
a subreaper, isolates itself, sets its limits, imports numpy) and then waits for its
``M_INIT``; everything else (the confinement plan, the import guard, loading the tested
code) comes after, as always. Its load timeout counts from its M_INIT, as for any worker
(the time it waited for ikcheck is not its own). One never claimed is killed, and its
folder removed, at exit (and it dies with ikcheck anyway).
"""

from __future__ import annotations

import atexit

from .transport import Transport, worker_start

_pending: Transport | None = None


def start(*, confine: bool, no_network: bool, memory_mb) -> None:
    """Start a worker with these settings now, for the next ``claim``."""
    global _pending
    discard()
    transport = Transport(home=confine)
    try:
        transport.prestart(worker_start(confine, no_network, memory_mb))
    except BaseException:
        transport.close()
        raise
    _pending = transport
    atexit.register(discard)


def claim() -> Transport | None:
    """The ``Transport`` with the worker ``start`` started (the caller closes it), or None."""
    global _pending
    transport, _pending = _pending, None
    return transport


def discard() -> None:
    """Kill a worker started and never claimed; remove its folder."""
    transport = claim()
    if transport is not None:
        transport.close()
