"""An --ik-cmd program: JSON lines on its stdin and stdout.

ikcheck starts the program through ``worker.py --exec`` (the launcher applies the limits,
then execs it; on its status pipe it writes ``+`` or ``-``, network isolated or not, after
an optional confinement report line, and closes the pipe by the exec). ikcheck writes the
robot line ``{"robot": {...}}`` and then up to CMD_WINDOW request lines
``{"id": i, "T": [[...]]}`` ahead; the program answers ``{"id": i, "solutions": [[...]]}``
in order. There is no "ready" line, so ikcheck times each call itself, from the request
(or the previous answer) to the answer line.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import time
from collections.abc import Sequence

import numpy as np

from . import worker as _w
from .proctree import CallProcess
from .protocols import Limits, TargetLoadError, TargetProtocol
from .run_state import RunState
from .transport import SpawnError, Transport, describe_exit, start_launcher

#: Requests written ahead to an --ik-cmd program (pipelining; each line is ~400 B).
CMD_WINDOW = 32
#: Longest answer line accepted from an --ik-cmd program (MAX_SOLUTIONS rows of ~6 numbers).
MAX_LINE_BYTES = 4 << 20


def _request_line(i: int, T: np.ndarray, q0: np.ndarray | None = None) -> bytes:
    """One --ik-cmd request, with the start configuration ``q0`` (n,) when given; floats by
    repr, so the program reads T exactly."""
    start = "" if q0 is None else f', "q0": {json.dumps(q0.tolist())}'
    return f'{{"id": {i}, "T": {json.dumps(T.tolist())}{start}}}\n'.encode()


def _constant(name: str):
    """JSON's non-standard constants: NaN (what Python's json writes for nan) is read, for
    the empty slots of a fixed-slot IK; Infinity is refused."""
    if name == "NaN":
        return math.nan
    raise ValueError(f"{name} is not a number (Infinity is not allowed)")


def _parse_answer(line: bytes, expected_id: int, n: int):
    """(status, solutions (k, n) or None, message, empty slots) for one answer line of
    --ik-cmd. A row of NaN or null only is an empty slot: dropped, and counted."""
    shown = _w.short(line.decode("utf-8", "replace"), 120)
    try:
        msg = json.loads(line, parse_constant=_constant)
    except (ValueError, UnicodeDecodeError, RecursionError) as exc:
        return _invalid(f"not a JSON answer line ({_w.short(str(exc), 100)}): {shown}")
    if not isinstance(msg, dict) or "id" not in msg or "solutions" not in msg:
        return _invalid(f'not an answer {{"id": ..., "solutions": [...]}}: {shown}')
    got = msg["id"]
    if type(got) is not int or got != expected_id:
        return _invalid(f"answer with id {got!r}, expected {expected_id}")
    sols = msg["solutions"]
    if not isinstance(sols, list) or not all(
        isinstance(row, list) and len(row) == n and all(type(x) in _CELL_TYPES for x in row)
        for row in sols
    ):
        return _invalid(f"solutions must be a list of lists of {n} numbers: {shown}")
    if len(sols) > _w.MAX_SOLUTIONS:
        return _invalid(f"{len(sols)} solutions, more than the {_w.MAX_SOLUTIONS} accepted")
    a = np.array(sols, dtype=np.float64).reshape(len(sols), n)  # null -> NaN
    if np.isfinite(a).all():
        return "ok", a, "", 0
    kept = _w.drop_empty_slots(np, a)
    if kept is None:
        return _invalid(
            "a solution holds NaN or null in a row that is not entirely so (an empty slot),"
            " or a number out of the float range"
        )
    return "ok", kept[0], "", kept[1]


#: What a cell of an answer row may be: a number, or null (NaN) in an empty slot.
_CELL_TYPES = (int, float, type(None))


def _invalid(message: str):
    return "invalid", None, message, 0


def absolute_args(argv: list[str]) -> list[str]:
    """Relative paths of existing files made absolute: the program runs in a temporary
    directory, but ``--ik-cmd "python3 my_ik.py"`` names files relative to the caller."""
    out = []
    for i, arg in enumerate(argv):
        if (
            not os.path.isabs(arg)
            and not arg.startswith("-")
            and os.path.exists(arg)
            and (i > 0 or os.sep in arg)
        ):
            arg = os.path.abspath(arg)
        out.append(arg)
    return out


class CommandProtocol(TargetProtocol):
    """An --ik-cmd program; ``command`` is a ``target.Command``.

    Attributes: ``program_started_at`` (when the current program was ready to be sent
    the robot line, monotonic s); ``first_answer_allowance`` (extra seconds for the first
    answer after a start, the program's own start-up: there is no "ready" line in the
    protocol; ``load_timeout`` at the first start, then twice the start-up the program
    showed, or nothing if it never answered); ``has_answered`` (it answered once).
    """

    streams = False  # ikcheck times each call from its own reading of the answer

    def __init__(
        self, command, robot_dict: dict, n: int, limits: Limits, transport: Transport
    ) -> None:
        super().__init__(robot_dict, n, limits, transport)
        self.command = command
        self.program_started_at = 0.0
        self.robot_line = (json.dumps({"robot": robot_dict}) + "\n").encode()
        self.first_answer_allowance = limits.load_timeout
        self.has_answered = False

    @staticmethod
    def code_paths(command) -> list[str]:
        # the program and the files named on its command line (with their folders)
        argv = absolute_args(command.argv)
        found = shutil.which(argv[0]) if argv else None
        paths = [found] if found else []
        paths += [a for a in argv[1:] if os.path.isabs(a) and os.path.exists(a)]
        return [q for p in paths for q in (os.path.dirname(p), p)]

    def start(self) -> None:
        argv = self.command.argv
        if not argv:
            raise TargetLoadError("empty --ik-cmd command")
        argv = absolute_args(argv)
        if shutil.which(argv[0]) is None:
            raise TargetLoadError(
                f"cannot start {str(self.command)!r}: {argv[0]}: command not found"
            )
        limits = self.limits
        config = json.dumps(
            {
                "memory_mb": limits.memory_mb,
                "no_network": limits.no_network,
                "confine": limits.confinement,
            }
        )
        transport = self.transport
        try:
            process = start_launcher(argv, config, transport.workdir, transport.env)
        except SpawnError as exc:
            raise TargetLoadError(f"cannot start {str(self.command)!r}: {exc.args[0]}") from None
        transport.attach(process)
        self.load_deadline = time.monotonic() + limits.load_timeout

    def await_loaded(self, state: RunState, first: bool) -> None:
        # the launcher writes + or - (network isolated or not), then closes its status pipe
        # by a successful exec, or writes why the exec failed
        status = self.transport.read_to_end("status", self.load_deadline)
        if status is not None and status[1:2] == b"{":  # the confinement report, one line
            report, _, rest = status[1:].partition(b"\n")
            self.record_confinement(report)
            status = status[:1] + rest
        if status is None or status[:1] not in (b"+", b"-") or status[1:]:
            self.transport.stop()
            if status is None:
                raise TargetLoadError.load_timeout(
                    f"cannot start {str(self.command)!r}: "
                    f"not started within {self.limits.load_timeout:g} s"
                )
            why = status[1:].decode("utf-8", "replace") or "the launcher failed"
            raise TargetLoadError(f"cannot start {str(self.command)!r}: {why}")
        if not first and not self.has_answered:
            self.first_answer_allowance = 0.0
        self.transport.queue(self.robot_line)
        now = time.monotonic()
        state.resend_from_next(now)
        self.program_started_at = now
        self.isolation.update(network=status == b"+", fast_restart=False)

    def send_more(self, state: RunState, now: float) -> None:
        while state.sent < state.total and state.sent - state.resolved < CMD_WINDOW:
            q0 = None if state.starts is None else state.starts[state.sent]
            self.transport.queue(_request_line(state.sent, state.poses[state.sent], q0))
            state.record_sent(state.sent + 1, now)
        self.transport.write_pending()

    def call_deadline(self, state: RunState) -> float | None:
        if not state.calls_out:
            return None
        started = self.program_started_at
        start = max(state.next_sent_at(default=started), state.last_resolved_at)
        extra = self.first_answer_allowance if state.last_resolved_at <= started else 0.0
        return self._call_due(start, self.limits.timeout + extra)

    def take(self, state: RunState) -> None:
        transport = self.transport
        while transport.has_process:
            buf = transport.results
            cut = buf.find(b"\n")
            if cut < 0:
                if len(buf) > MAX_LINE_BYTES:
                    self._resolve_line(
                        state, "invalid", None, f"an answer line longer than {MAX_LINE_BYTES} bytes"
                    )
                    transport.stop()
                return
            line = bytes(buf[:cut])
            del buf[: cut + 1]
            if not line.strip():
                continue
            if not state.calls_out:
                continue  # an answer nobody asked for
            status, sol, message, nan_rows = _parse_answer(line, state.resolved, self.n)
            self._resolve_line(state, status, sol, message, nan_rows)

    def _resolve_line(self, state: RunState, status, sol, message, nan_rows: int = 0) -> None:
        """Resolve the next pose by an answer line read now (or a line too long)."""
        now = time.monotonic()
        if not self.has_answered:
            self.has_answered = True
            self.first_answer_allowance = min(
                self.limits.load_timeout, 2 * (now - self.program_started_at)
            )
        asked = max(state.next_sent_at(default=self.program_started_at), state.last_resolved_at)
        state.resolve(status, sol, message, now - asked, now, nan_rows)

    def on_timeout(self, state: RunState, now: float) -> None:
        hint = "; does the program flush its output after each answer line?"
        state.resolve("timeout", None, self._timeout_text(now, hint), self.limits.timeout, now)
        self.transport.stop()

    def on_death(self, state: RunState, now: float) -> None:
        code = self.last_answers(state)
        if not self.transport.has_process:
            return
        if not state.finished:
            state.resolve("crash", None, f"the program {describe_exit(code)}", 0.0, now)
        self.transport.stop()

    def busy(self, state: RunState) -> bool:
        return state.calls_out

    def call_processes(self) -> Sequence[CallProcess]:
        return ()
