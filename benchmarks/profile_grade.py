"""Where grade's CPU time goes, per process: the grader, each grading worker, the tested
code's worker (the zygote) and its call processes.

Usage::

    python benchmarks/profile_grade.py [--copies 10] [--samples 10] [--jobs 1]

Grades copies of the correct sample (no cache) while a thread of this process reads
``/proc/PID/stat`` of every descendant every few milliseconds, keeping each process's last
user + system time and its kind (by its command line and parent). The last few
milliseconds of a process that ends between two reads are missed, so the figures are a
little low; the grader's own time is exact (``resource.getrusage``). Linux only.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

from ikcheck import load_robot
from ikcheck.grading.run import GradeOptions, grade
from ikcheck.sandbox.proctree import descendants

SAMPLE = Path(__file__).resolve().parent.parent / "samples" / "puma560_ik.py"
TICK = os.sysconf("SC_CLK_TCK")


def _cpu_of(pid: int) -> tuple[float, int] | None:
    """(user + system seconds, start time in ticks) of ``pid`` (from /proc), None when gone."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            fields = f.read().rsplit(b")", 1)[-1].split()
        return (int(fields[11]) + int(fields[12])) / TICK, int(fields[19])
    except (OSError, IndexError, ValueError):
        return None


def _kind(pid: int, kinds: dict) -> str:
    """What process ``pid`` is (``kinds``: pid -> kind of the processes seen so far)."""
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            cmd = f.read().replace(b"\0", b" ").decode("utf-8", "replace")
        with open(f"/proc/{pid}/stat", "rb") as f:
            ppid = int(f.read().rsplit(b")", 1)[-1].split()[1])
    except (OSError, IndexError, ValueError):
        return "?"
    if not cmd:  # a zombie: it stays what it was
        return "?"
    if "worker.py" in cmd:
        return "call process" if kinds.get(ppid) == "target worker" else "target worker"
    if "grading" in cmd:  # a fresh grading worker, the template, or a fork of it
        return "template" if "template" in cmd and ppid == os.getpid() else "grading worker"
    return "other: " + cmd[:60]


def sample(stop: threading.Event, seen: dict, own: list) -> None:
    """Until ``stop``: (pid, start time) -> (kind, last CPU seconds) of every descendant
    (a pid used again is another process); ``own``: the thread's own CPU time (taken off
    the grader's)."""
    me = os.getpid()
    kinds: dict[int, str] = {}  # pid -> kind of its current process (for its children)
    while not stop.is_set():
        own[:] = [time.thread_time()]
        for pid in descendants(me):
            got = _cpu_of(pid)
            if got is None:
                continue
            # each time: a child is its parent until its exec; a call process stays one
            # when it is moved to the grading worker (its zygote killed first)
            kind = _kind(pid, kinds) if kinds.get(pid) != "call process" else "?"
            kinds[pid] = kinds.get(pid, "?") if kind == "?" else kind
            seen[(pid, got[1])] = (kinds[pid], got[0])
        time.sleep(0.003)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--copies", type=int, default=10)
    parser.add_argument("--samples", type=int, default=10)
    parser.add_argument("--jobs", type=int, default=1)
    args = parser.parse_args()
    robot = load_robot("puma560")
    with tempfile.TemporaryDirectory(prefix="profile-grade-") as tmp:
        for i in range(args.copies):
            shutil.copy(SAMPLE, Path(tmp) / f"student_{i:02d}.py")
        seen: dict[int, tuple[str, float]] = {}
        stop = threading.Event()
        own = [0.0]
        thread = threading.Thread(target=sample, args=(stop, seen, own), daemon=True)
        grade(robot, tmp, options=GradeOptions(samples=1), jobs=1, use_cache=False)  # warm
        me0 = resource.getrusage(resource.RUSAGE_SELF)
        thread.start()
        t0 = time.perf_counter()
        results = grade(
            robot, tmp, options=GradeOptions(samples=args.samples), jobs=args.jobs, use_cache=False
        )
        wall = time.perf_counter() - t0
        stop.set()
        thread.join()
        me1 = resource.getrusage(resource.RUSAGE_SELF)
    grader = me1.ru_utime + me1.ru_stime - me0.ru_utime - me0.ru_stime - own[0]
    by_kind: dict[str, list[float]] = {}
    for kind, cpu in seen.values():
        by_kind.setdefault(kind, []).append(cpu)
    n = len(results)
    print(f"{n} copies of {SAMPLE.name}, --samples {args.samples}, --jobs {args.jobs}")
    print(
        f"wall {wall:.2f} s; CPU seconds by kind of process (all, median of one, per submission):"
    )
    print(f"grader (less the sampler thread): {grader:.2f} s, per submission {grader / n:.3f} s")
    total = grader
    for kind, cpus in sorted(by_kind.items()):
        total += sum(cpus)
        print(
            f"{kind}: {len(cpus)} processes, {sum(cpus):.2f} s, per process median "
            f"{statistics.median(cpus):.3f} s, per submission {sum(cpus) / n:.3f} s"
        )
    in_code = [  # calls x median call time: about the time spent in the tested code
        r.call_time_us["calls"] * r.call_time_us["median"] / 1e6
        for r in results
        if r.call_time_us and r.call_time_us.get("median")
    ]
    print(f"all: {total:.2f} s, {total / n:.3f} s per submission")
    if in_code:
        med = statistics.median(in_code)
        print(f"in the tested code per submission (calls x median call time): {med:.3f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
