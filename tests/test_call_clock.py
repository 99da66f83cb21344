"""The per-call time limit counts the call's own time, not a busy machine's run delay.

The unit tests drive ``CallClock`` with made-up run delays; the others make a real busy
CPU: the tested IK (tests/busy/pinned_ik.py) and three spinning processes pinned to one
CPU, so the call waits for it about three quarters of its wall time, whatever else the
machine does. The verdicts asserted (ok, timeout) have a margin of a third of the limit
or more in the call's own time; nothing asserts a wall time.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import ikcheck
from ikcheck.sandbox import call_clock
from ikcheck.sandbox.call_clock import MAX_STRETCH, CallClock
from ikcheck.sandbox.target import run_target

PINNED = Path(__file__).parent / "busy" / "pinned_ik.py"


@pytest.fixture
def fake_delays(monkeypatch):
    """``table[now]``: the run delay (ns) the answering process has at a look at ``now``."""
    table: dict[float, int] = {}
    now = {"t": 0.0}
    monkeypatch.setattr(call_clock, "run_delay", lambda pid: table.get(now["t"], 0))
    return table, now


def look(clock: CallClock, now: float, clocknow: dict) -> float:
    clocknow["t"] = now
    return clock.due(0.0, 1.0, now, lambda: 4242)


def test_a_call_never_delayed_is_over_at_its_limit(fake_delays):
    _, now = fake_delays
    clock = CallClock(enabled=True)
    assert look(clock, 0.0, now) == pytest.approx(0.25)  # fast calls are never looked at
    assert look(clock, 0.25, now) == pytest.approx(1.0)
    assert look(clock, 1.0, now) == pytest.approx(1.0)  # <= now: over
    assert look(clock, 1.5, now) == pytest.approx(1.0)  # and stays over
    assert clock.stretched_wall(1.0) == 0.0


def test_the_delay_after_the_first_look_moves_the_limit(fake_delays):
    table, now = fake_delays
    table.update({0.25: 0, 1.0: int(0.6e9), 1.6: int(1.0e9), 2.0: int(1.0e9)})
    clock = CallClock(enabled=True)
    look(clock, 0.25, now)
    assert look(clock, 1.0, now) == pytest.approx(1.6)  # 0.4 s of its own time so far
    assert look(clock, 1.6, now) == pytest.approx(2.0)  # 0.6 s
    assert look(clock, 2.0, now) == pytest.approx(2.0)  # 1.0 s: over
    assert clock.stretched_wall(2.0) == pytest.approx(2.0)


def test_a_call_always_delayed_is_over_at_the_stretch_limit(fake_delays):
    table, now = fake_delays
    clock = CallClock(enabled=True)
    t, due = 0.25, look(clock, 0.25, now)
    while due > t:
        t = due
        table[t] = int((t - 0.25) * 1e9)  # waited for the CPU all the time since
        due = look(clock, t, now)
    assert due == pytest.approx(MAX_STRETCH)


def test_without_schedstat_the_limit_is_wall_time():
    clock = CallClock(enabled=False)
    assert clock.due(0.0, 1.0, 0.5, lambda: 1) == 1.0
    assert clock.due(0.0, 1.0, 1.0, lambda: 1) == 1.0


def test_a_vanished_process_counts_no_delay(monkeypatch):
    assert call_clock.run_delay(2**22 + 12345) is None
    assert call_clock.run_delay(os.getpid()) is not None or not call_clock.HAVE_SCHEDSTAT
    delays = iter([0, None])
    monkeypatch.setattr(call_clock, "run_delay", lambda pid: next(delays))
    clock = CallClock(enabled=True)
    clock.due(0.0, 1.0, 0.25, lambda: 4242)
    assert clock.due(0.0, 1.0, 1.0, lambda: 4242) == 1.0  # no reading: wall time


SLEEPER_WITH_SPINNERS = """
import os, sys, threading, time
os.sched_setaffinity(0, {int(sys.argv[1])})
def spin():
    while True:
        pass
for _ in range(4):
    threading.Thread(target=spin, daemon=True).start()
print("ready", flush=True)
time.sleep(60)
"""


def _thread_state(pid: int, tid: int) -> str:
    with open(f"/proc/{pid}/task/{tid}/stat") as fh:
        return fh.read().rsplit(")", 1)[1].split()[0]


def test_threads_of_the_tested_code_lend_the_call_no_delay(busy_cpu):
    """Only the calling (main) thread's delay is read: a process asleep in its main thread
    while four threads of its own spin on a busy CPU shows no delay, though each of those
    threads waits for the CPU most of the time."""
    proc = subprocess.Popen(
        [sys.executable, "-c", SLEEPER_WITH_SPINNERS, str(busy_cpu)], stdout=subprocess.PIPE
    )
    try:
        assert proc.stdout.readline() == b"ready\n"
        while _thread_state(proc.pid, proc.pid) != "S":  # asleep (after the print)
            time.sleep(0.01)
        others = [int(t) for t in os.listdir(f"/proc/{proc.pid}/task") if int(t) != proc.pid]
        before = call_clock.run_delay(proc.pid)
        spinner_before = call_clock.run_delay_of(proc.pid, others[0])
        time.sleep(1.0)
        assert call_clock.run_delay(proc.pid) == before  # asleep: never waiting for a CPU
        assert call_clock.run_delay_of(proc.pid, others[0]) - spinner_before > 0.1e9
    finally:
        proc.kill()
        proc.wait()
        proc.stdout.close()


@pytest.fixture
def busy_cpu():
    """Three spinning processes pinned to one CPU; yields that CPU's number.

    Each spinner has a session of its own: Linux's autogroups share a CPU between
    sessions first, so spinners of one session would leave the IK half the CPU.
    """
    if not call_clock.HAVE_SCHEDSTAT or not hasattr(os, "sched_setaffinity"):
        pytest.skip("needs Linux's /proc/PID/schedstat and sched_setaffinity")
    cpu = min(os.sched_getaffinity(0))
    spin = f"import os; os.sched_setaffinity(0, {{{cpu}}})\nwhile True: pass"
    spinners = [
        subprocess.Popen([sys.executable, "-c", spin], start_new_session=True) for _ in range(3)
    ]
    try:
        yield cpu
    finally:
        for p in spinners:
            p.kill()
            p.wait()


def run_pinned(cpu: int, call: str, monkeypatch, timeout: float = 1.0):
    monkeypatch.setenv("IKCHECK_TEST_CPU", str(cpu))
    monkeypatch.setenv("IKCHECK_TEST_CALL", call)
    poses = np.tile(np.eye(4), (2, 1, 1))
    return run_target(f"{PINNED}:ik", ikcheck.load_robot("puma560"), poses, timeout=timeout)


def test_a_call_within_its_limit_passes_on_a_busy_cpu(busy_cpu, monkeypatch):
    """0.45 s of CPU takes ~1.8 s of wall time on the shared CPU: within the 1 s limit."""
    run = run_pinned(busy_cpu, "work:0.45", monkeypatch)
    assert [o.status for o in run.outcomes] == ["ok", "ok"], run.outcomes


def test_a_call_over_its_limit_times_out_on_a_busy_cpu(busy_cpu, monkeypatch):
    run = run_pinned(busy_cpu, "work:1.6", monkeypatch)
    assert run.outcomes[0].status == "timeout"
    assert "no answer within 1 s (time limit per call" in run.outcomes[0].message


def test_a_sleeping_call_is_not_stretched_by_busy_neighbours(busy_cpu, monkeypatch):
    run = run_pinned(busy_cpu, "sleep:30", monkeypatch)
    assert run.outcomes[0].status == "timeout"  # within the 5 x cap, long before 30 s
