"""A Python function in ``worker.py`` (fresh interpreter) or in a fork: framed binary.

The frame formats are those of ``worker.py``: ikcheck sends ``M_INIT`` (JSON: what to
load, the robot, the limits) and then ``M_CHUNK``s of poses; the worker answers
``R_CONFINED`` and ``R_LOADED`` (or ``R_LOADERR``), then one ``R_OK``/``R_CRASH``/
``R_INVALID`` per pose. A worker that can fork (a zygote) runs the calls in a call process
of a numbered generation (``R_FORKED``: its pid, once it has imported the tested code;
``R_DIED``: its end): after a crash or a timeout the zygote forks the next generation,
which imports the tested code again (the zygote never runs it); the time of its calls
counts from its R_FORKED on; only answers of the current generation count.

Every frame comes from the tested code's side (it can write the result pipe): the pid of
an ``R_FORKED`` is used only once `proctree.CallProcess.check` has found it to be a live
descendant of the worker in the worker's session, and is then signalled only through that
check's pidfd; a frame naming any other process is garbage on the channel.
"""

from __future__ import annotations

import math
import os
import struct
import time
from collections.abc import Sequence

import numpy as np

from . import worker as _w
from .proctree import CallProcess
from .protocols import Limits, TargetLoadError, TargetProtocol, untrusted_object
from .results import CallOutcome
from .run_state import RunState
from .transport import (
    EXIT_WAIT,
    Transport,
    describe_exit,
    start_python_worker,
    worker_start,
)

#: Poses per chunk sent to the worker (256 x 128 B = 32 KiB).
CHUNK = 256
#: Chunks outstanding at most (sent, not all answered): enough that the worker never waits
#: for the parent, even while the parent does its own work between two reads (``run``'s
#: ``on_outcomes``: verify checks the answers in hand while the worker computes the next
#: ones). ikcheck's writes are non-blocking, so a full command pipe stalls nothing.
AHEAD_CHUNKS = 4
#: Seconds to wait for the zygote to report a call process it was told to kill; after
#: that the whole worker is restarted.
DEATH_REPORT_WAIT = 5.0


def _seconds(value: float) -> float:
    """A call time from the worker (untrusted): ``value`` if finite and >= 0, else 0."""
    return value if math.isfinite(value) and value >= 0 else 0.0


def _loaded_import_seconds(info: dict) -> float:
    """``import_seconds`` of an R_LOADED frame's object ``info`` (untrusted); 0 when
    missing or not a number."""
    value = info.get("import_seconds", 0.0)
    return _seconds(float(value)) if type(value) in (int, float) else 0.0


#: Answers taken at once from which ``_Answers`` decodes them together (below it, numpy's
#: fixed cost of the joint decoding outweighs the per-answer one it saves).
BATCH_DECODE = 8


class _Answers:
    """The R_OK answers of one ``take``, decoded together: their outcomes are resolved
    "ok" in order as the frames come (so ``_current`` sees each next index), and ``decode``
    then gives each its solutions (k, n), a view of one array built by one ``frombuffer``
    for all; an answer with a NaN or an inf (the worker leaves that check to ikcheck) is
    judged alone (``_one``). Per answer that saves numpy's per-call overhead (a few µs), the
    largest part of the parent's work per call; nothing reads the outcomes in between."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.outcomes: list = []
        self.payloads: list = []

    def add(self, outcome, body: bytes) -> None:
        """``outcome`` resolved "ok" for the R_OK frame ``body`` (its size checked)."""
        self.add_payload(outcome, memoryview(body)[_w.OK_HEAD.size :])

    def add_payload(self, outcome, payload) -> None:
        """``outcome`` resolved "ok" with the raw solutions ``payload`` (k * n float64)."""
        self.outcomes.append(outcome)
        self.payloads.append(payload)

    def decode(self) -> None:
        if len(self.outcomes) < BATCH_DECODE:
            for outcome, payload in zip(self.outcomes, self.payloads):
                self._one(outcome, np.frombuffer(payload, np.float64).reshape(-1, self.n).copy())
            self.outcomes, self.payloads = [], []
            return
        rows = np.array([len(p) // (8 * self.n) for p in self.payloads])
        sol = np.frombuffer(b"".join(self.payloads), np.float64).reshape(-1, self.n).copy()
        ends = np.cumsum(rows)
        starts = ends - rows
        bad_rows = np.concatenate([[0], np.cumsum(~np.isfinite(sol).all(axis=1))])
        bad = bad_rows[ends] > bad_rows[starts]
        for outcome, a, b, nonfinite in zip(
            self.outcomes, starts.tolist(), ends.tolist(), bad.tolist()
        ):
            if nonfinite:
                self._one(outcome, sol[a:b])
            else:
                outcome.solutions = sol[a:b]
        self.outcomes, self.payloads = [], []

    @staticmethod
    def _one(outcome, sol: np.ndarray) -> None:
        """Give ``outcome`` its solutions ``sol`` (k, n): all of them when finite, those
        left when only whole rows are NaN (empty slots, ``nan_rows``), else make it
        "invalid" (a NaN or an inf elsewhere)."""
        if np.isfinite(sol).all():
            outcome.solutions = sol
        elif (kept := _w.drop_empty_slots(np, sol)) is not None:
            outcome.solutions, outcome.nan_rows = kept
        else:
            outcome.status = "invalid"
            outcome.message = _w.nonfinite_message(np, sol)


def _chunk_frame(
    generation: int, first: int, poses: np.ndarray, starts: np.ndarray | None = None
) -> bytes:
    """The M_CHUNK of ``poses`` (count, 4, 4), the poses ``first ..`` of the run, for the
    call process of ``generation``; an M_CHUNK_Q0 with their ``starts`` (count, n) too."""
    body = _w.CHUNK_HEAD.pack(generation, first, len(poses)) + poses.tobytes()
    if starts is None:
        return _w.frame(_w.M_CHUNK, body)
    return _w.frame(_w.M_CHUNK_Q0, body + starts.tobytes())


class PythonProtocol(TargetProtocol):
    """A Python function run by ``worker.py``; ``load`` is the worker's load instructions
    (``kind`` file, module or fork; see ``target._spec_from_string``).

    Attributes: ``generation`` (the number of the current call process, from 1 at each
    load); ``call_pids`` (generation -> its call process, as reported and checked);
    ``has_zygote`` (the worker forks call processes, so restarts are fast);
    ``killed_generation`` (a call process killed after a timeout whose end the zygote has
    not reported yet, else None) and ``death_report_due`` (when it must have);
    ``reloading`` (the next call process is importing the tested code: no call time runs
    until its R_FORKED) and ``reload_due`` (when it must have loaded: the load timeout).
    """

    def __init__(
        self, load: dict, robot_dict: dict, n: int, limits: Limits, transport: Transport
    ) -> None:
        super().__init__(robot_dict, n, limits, transport)
        self.load = load
        self.generation = 1
        self.call_pids: dict[int, CallProcess] = {}
        self._scanned_generation = 0
        self.has_zygote = False
        self.killed_generation: int | None = None
        self.death_report_due = 0.0
        self.reloading = False
        self.reload_due = 0.0

    @staticmethod
    def code_paths(load: dict) -> list[str]:
        if load["kind"] == "file":  # its folder (siblings it imports) and the file itself
            return [os.path.dirname(load["path"]), load["path"]]
        return [p for p in load.get("sys_path", []) if os.path.isdir(p)]

    # -- starting ---------------------------------------------------------------------
    def start(self) -> None:
        load, limits = self.load, self.limits
        init = _w.init_body(load, self.robot_dict, self.n, limits.confinement)
        preloaded = load["func"] if load["kind"] == "fork" else None
        transport = self.transport
        start = worker_start(limits.confinement is not None, limits.no_network, limits.memory_mb)
        early = transport.take_prestarted(start, init) if preloaded is None else None
        if early is None:
            process = start_python_worker(transport.workdir, transport.env, start, preloaded)
            early = process, None
        process, sent_at = early
        transport.attach(process)
        # the load time counts from its INIT, for a worker started ahead (prestart.py) too:
        # the time it waited for it was ikcheck's, not its own
        if sent_at is not None:  # sent ahead (prestart.load_early): the same bytes
            self.load_deadline = sent_at + limits.load_timeout
            return
        self.load_deadline = time.monotonic() + limits.load_timeout
        transport.queue(_w.frame(_w.M_INIT, init))
        transport.write_pending()

    def await_loaded(self, state: RunState, first: bool) -> None:
        load = self.load
        try:
            self._await_once(load, state)
        except TargetLoadError:
            if not (first and "fallback" in load):
                raise
            # an importable-looking callable that a fresh interpreter cannot import
            self.load = {"kind": "fork", "func": load["fallback"], "label": load["label"]}
            self.start()
            self._await_once(self.load, state)

    def _await_once(self, load: dict, state: RunState) -> None:
        transport = self.transport
        until = self.load_deadline
        label = load["label"]
        confined = False
        while True:
            got = self._frame()
            if got is not None:
                kind, body = got
                if kind == _w.R_CONFINED and not confined and self.limits.confinement:
                    confined = True  # the first one only: the tested code runs after it
                    self.record_confinement(body)
                    continue
                if kind == _w.R_LOADED:
                    # the tested code may have sent one of its own first, of any shape
                    # (tests/hostile/forges_loaded.py): unreadable, it changes nothing
                    info = untrusted_object(body) or {}
                    self.has_zygote = info.get("zygote") is True
                    self.isolation.update(
                        network=info.get("network") is True, fast_restart=self.has_zygote
                    )
                    self.import_seconds = _loaded_import_seconds(info)
                    break
                transport.stop()
                if kind == _w.R_LOADERR:
                    reason = body.decode("utf-8", "replace").strip() or "unknown reason"
                    raise TargetLoadError(f"cannot load {label!r}: {reason}")
                raise TargetLoadError(
                    f"cannot load {label!r}: it wrote garbage to ikcheck's result channel"
                )
            now = time.monotonic()
            if transport.ended:
                code = transport.exit_code(EXIT_WAIT)
                transport.stop()
                raise TargetLoadError(
                    f"cannot load {label!r}: the process {describe_exit(code)} while loading"
                )
            if now >= until:
                transport.stop()
                raise TargetLoadError.load_timeout(
                    f"cannot load {label!r}: loading took more than "
                    f"{self.limits.load_timeout:g} s (load timeout)"
                )
            transport.write_pending()  # the rest of INIT, if the pipe took only part of it
            transport.pump(until - now)
        self.generation = 1
        self._forget_calls()
        self.killed_generation = None
        self.reloading = False
        state.resend_from_next(time.monotonic())

    # -- frames ---------------------------------------------------------------------------
    def _frame(self) -> tuple[int, bytes] | None:
        """The next complete frame from the result buffer, or None. A frame too large to
        be ours comes back as kind 0 (not a kind the worker sends)."""
        buf = self.transport.results
        if len(buf) < _w.FRAME_HEAD.size:
            return None
        size, kind = _w.FRAME_HEAD.unpack_from(buf)
        if size > _w.MAX_SOLUTIONS * self.n * 8 + 4 * _w.MAX_MESSAGE_CHARS + 64:
            return (0, b"")
        end = _w.FRAME_HEAD.size + size
        if len(buf) < end:
            return None
        body = bytes(buf[_w.FRAME_HEAD.size : end])
        del buf[:end]
        return kind, body

    def take(self, state: RunState) -> None:
        n = self.n
        transport = self.transport
        answers = _Answers(n)
        try:
            while transport.has_process:
                self._take_answers(state, answers)
                got = self._frame()
                if got is None:
                    return
                kind, body = got
                try:
                    self._handle(kind, body, n, state, answers)
                except (ValueError, UnicodeError, OverflowError, struct.error) as exc:
                    self._corrupt(str(exc), state)
        finally:
            answers.decode()

    def _take_answers(self, state: RunState, answers: _Answers) -> None:
        """Take the R_OK frames at the head of the result buffer that answer the poses
        awaited, in one pass (the common case, one per call: per frame it is what
        ``_frame`` and ``_handle`` do, without their per-frame copies and calls); stop at
        the first other frame, or one that is incomplete, malformed or not current, and
        leave it to them."""
        buf = self.transport.results
        end_all = len(buf)
        head_size, ok_size, row_bytes = _w.FRAME_HEAD.size, _w.OK_HEAD.size, 8 * self.n
        unpack = _w.OK_FRAME_HEAD.unpack_from
        if (
            end_all < _w.OK_FRAME_HEAD.size
            or self.killed_generation is not None
            or state.resolved >= state.sent
        ):
            return
        pos, resolved, sent, gen = 0, state.resolved, state.sent, self.generation
        outcomes, add = state.outcomes, answers.add_payload
        in_target = state.seconds_in_target
        isfinite = math.isfinite
        while pos + _w.OK_FRAME_HEAD.size <= end_all and resolved < sent:
            size, kind, g, idx, seconds, k = unpack(buf, pos)
            end = pos + head_size + size
            if (
                kind != _w.R_OK
                or k > _w.MAX_SOLUTIONS
                or size != ok_size + row_bytes * k
                or end > end_all
                or g != gen
                or idx != resolved
            ):
                break
            seconds = seconds if isfinite(seconds) and seconds >= 0 else 0.0  # _seconds
            outcome = CallOutcome("ok", None, "", seconds, 0)
            outcomes[resolved] = outcome
            in_target += seconds
            resolved += 1
            add(outcome, buf[pos + head_size + ok_size : end])
            pos = end
        if pos:
            del buf[:pos]
            state.seconds_in_target = in_target
            state.resolved = resolved
            state.last_resolved_at = time.monotonic()

    def _handle(self, kind: int, body: bytes, n: int, state: RunState, answers) -> None:
        if kind == _w.R_OK:
            gen, idx, seconds, k = _w.OK_HEAD.unpack_from(body)
            if len(body) != _w.OK_HEAD.size + 8 * k * n or k > _w.MAX_SOLUTIONS:
                raise ValueError("bad result frame")
            if not self._current(gen, idx, state):
                return
            state.resolve("ok", None, "", _seconds(seconds))
            answers.add(state.outcomes[state.resolved - 1], body)
        elif kind in (_w.R_CRASH, _w.R_INVALID):
            gen, idx, seconds = _w.MSG_HEAD.unpack_from(body)
            if self._current(gen, idx, state):
                text = _w.short(body[_w.MSG_HEAD.size :].decode("utf-8", "replace"))
                status = "crash" if kind == _w.R_CRASH else "invalid"
                state.resolve(status, None, text, _seconds(seconds))
        elif kind == _w.R_FORKED:
            gen, pid = _w.FORKED_BODY.unpack(body)
            if gen == self.generation:
                self._forked(gen, pid)
            if gen == self.generation and self.reloading:
                self.reloading = False  # it has loaded: the time of its calls starts now
                state.restart_clock(time.monotonic())
        elif kind == _w.R_DIED:
            gen, status = _w.DIED_BODY.unpack(body)
            if gen == self.generation:
                self._child_died(gen, status, state)
        else:
            raise ValueError(f"unknown frame type {kind}")

    def _forked(self, gen: int, pid: int) -> None:
        """The zygote reports call process ``gen`` as ``pid``: keep it if it is one.

        A pid that names no live process of the worker is ignored: forged, or a call
        process that already died (its R_DIED follows). Without a checked call process a
        timeout restarts the whole worker, which is slower, never wrong. Looking for the
        pid in pid namespaces costs a pass over /proc: once per generation at most.
        """
        process = self.transport.process
        if process is None:
            return
        scan = self._scanned_generation != gen
        self._scanned_generation = gen
        checked = CallProcess.check(process.pid, pid, scan=scan)
        if checked is None:
            return
        old = self.call_pids.pop(gen, None)
        if old is not None:
            old.close()
        self.call_pids[gen] = checked

    def _forget_calls(self) -> None:
        for checked in self.call_pids.values():
            checked.close()
        self.call_pids = {}

    def _current(self, gen: int, idx: int, state: RunState) -> bool:
        """An answer for the pose awaited, from the live call process."""
        return (
            gen == self.generation
            and self.killed_generation is None
            and idx == state.resolved
            and state.resolved < state.sent
        )

    def _corrupt(self, why: str, state: RunState) -> None:
        if not state.finished:
            state.resolve(
                "crash",
                None,
                "the implementation wrote garbage to ikcheck's result "
                f"channel ({_w.short(why, 100)})",
            )
        self.transport.stop(self.call_processes())

    # -- sending, deadlines, deaths ---------------------------------------------------------
    def send_more(self, state: RunState, now: float) -> None:
        if self.killed_generation is not None:
            return
        most_out = (AHEAD_CHUNKS - 1) * CHUNK  # poses out before another chunk is sent
        while state.sent < state.total and state.sent - state.resolved <= most_out:
            first, end = state.sent, min(state.total, state.sent + CHUNK)
            starts = None if state.starts is None else state.starts[first:end]
            self.transport.queue(
                _chunk_frame(self.generation, first, state.poses[first:end], starts)
            )
            state.record_sent(end, now)
        self.transport.write_pending()

    def call_deadline(self, state: RunState) -> float | None:
        if self.killed_generation is not None:
            return self.death_report_due
        if self.reloading:
            return self.reload_due
        if not state.calls_out:
            return None
        sent = state.next_sent_at(default=state.last_resolved_at)
        return self._call_due(max(sent, state.last_resolved_at), self.limits.timeout)

    def _answering_pid(self) -> int | None:
        call = self.call_pids.get(self.generation)
        return call.pid if self.has_zygote and call is not None else super()._answering_pid()

    def on_timeout(self, state: RunState, now: float) -> None:
        if self.reloading:  # the next call process did not load in time: restart all
            self.reloading = False
            self.transport.stop(self.call_processes())
            return
        if self.killed_generation is not None:  # the zygote did not report the kill: restart all
            self.transport.stop(self.call_processes())
            return
        timeout = self.limits.timeout
        state.resolve("timeout", None, self._timeout_text(now), timeout, now)
        call = self.call_pids.get(self.generation)
        if self.has_zygote and call is not None:
            call.kill()
            call.kill_group()
            self.killed_generation = self.generation
            self.death_report_due = now + DEATH_REPORT_WAIT
        else:
            self.transport.stop(self.call_processes())

    def _child_died(self, gen: int, status: int, state: RunState) -> None:
        """The zygote reports the end of call process ``gen`` (wait status, -1 unknown)."""
        call = self.call_pids.pop(gen, None)
        if call is not None:
            call.kill_group()  # whatever it left in its group
            call.close()
        if self.killed_generation != gen and not state.finished:
            code = os.waitstatus_to_exitcode(status) if status >= 0 else None
            state.resolve("crash", None, f"the implementation's process {describe_exit(code)}", 0.0)
        self.generation += 1
        self.killed_generation = None
        state.restarts += 1
        # the next call process imports the tested code again: no call time runs until
        # its R_FORKED says it has loaded (the poses wait in its pipe meanwhile)
        self.reloading = True
        self.reload_due = time.monotonic() + self.limits.load_timeout
        state.resend_from_next(time.monotonic())

    def on_death(self, state: RunState, now: float) -> None:
        code = self.last_answers(state)
        if not self.transport.has_process:
            return
        if self.killed_generation is None and not state.finished:
            state.resolve(
                "crash", None, f"the implementation's process {describe_exit(code)}", 0.0, now
            )
        self.transport.stop(self.call_processes())

    def busy(self, state: RunState) -> bool:
        return state.calls_out or self.killed_generation is not None or self.reloading

    def call_processes(self) -> Sequence[CallProcess]:
        return list(self.call_pids.values())
