"""The worker of ``ikcheck verify --ik``, started before ikcheck has even parsed the command.

A fresh worker (an interpreter importing numpy, then the tested code) takes 0.15-0.3 s to
start, and the command's own imports take longer still. ``start`` starts one first thing
(``ikcheck/__main__.py``), with the settings the command has by default; ``verify`` then
hands it to its ``TargetSession`` (``claim``), which uses it only if the run has the same
settings (``transport.worker_start``: confinement, network, memory), else kills it and
starts its own.

Once the command is parsed and has passed every check ``verify`` makes before its worker
loads (``load_early``), the worker is sent its load instructions at once, so the tested
module imports while ikcheck imports the rest of itself and reads its cases; the run's
session compares the INIT it would send with the one sent and uses the worker only if
they are the same bytes (``Transport.take_prestarted``), else kills it and starts its own.
A command that fails a check, or asks for ``--help``, never gets that far: the tested
module does not run. Only for an unconfined run of a file or module: a confined worker's
plan comes from the parent with its INIT, as always.

It is the worker a ``TargetSession`` starts, only earlier: the same fresh interpreter
(``worker.py``), which takes the same steps in the same order (dies with ikcheck, becomes
a subreaper, isolates itself, sets its limits, imports numpy) and then waits for its
``M_INIT``; everything else (the confinement plan, the import guard, loading the tested
code) comes after, as always. Its load timeout counts from its M_INIT, sent early or not,
as for any worker (the time it waited for ikcheck is not its own). One never claimed is
killed, and its folder removed, at exit (and it dies with ikcheck anyway).
"""

from __future__ import annotations

import atexit

from . import worker as _w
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


def load_early(robot, target, names: dict) -> bool:
    """Let the pending worker load ``target`` (a TARGET string) for ``robot`` now, when the
    run ``verify(robot, target, **names)`` is sure to want exactly that: its options and
    robot pass ``verification.preflight.checked_options`` (the checks ``verify`` makes
    before loading), ``target`` names a file or module that exists (``specs``, as
    ``TargetSession`` resolves it), and the run is unconfined. True when the INIT was sent.
    Imports only what those checks need: the rest of ikcheck imports while it loads."""
    transport = _pending
    if transport is None or not isinstance(target, str):
        return False
    from ..errors import IkcheckError
    from ..verification.preflight import checked_options
    from .specs import robot_dict_of, spec_from_string

    try:
        opts, _ = checked_options(robot, None, **names)
        load = spec_from_string(target)
    except IkcheckError:  # verify() raises it, in its own order; nothing has loaded
        return False
    if opts.confine:
        return False
    start = worker_start(False, opts.no_network, opts.memory_mb)
    return transport.send_init(start, _w.init_body(load, *robot_dict_of(robot), None))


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
