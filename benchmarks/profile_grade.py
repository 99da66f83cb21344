"""Where grade's CPU time goes, per process: the grader, each grading worker, the tested
code's worker (the zygote) and its call processes; and when a core waits.

Usage::

    python benchmarks/profile_grade.py [--copies 10] [--samples 10] [--jobs 1] [--timeline]

Grades copies of the correct sample (no cache) while a sampler process (its own: reading
/proc in a thread would take the grader's GIL) reads ``/proc/PID/stat`` of every
descendant every few milliseconds, keeping each process's last user + system time and its
kind (by its command line and parent). The last few milliseconds of a process that ends
between two reads are missed, so the figures are a little low; the grader's own time is
exact (``resource.getrusage``). Linux only.

The same reads count the run's processes that want a core (state ``R``: running or
waiting for one, about what the run would keep busy on an idle machine, whatever else
loads this one): their mean at ``--jobs 1`` is how many cores one submission keeps busy
(``u``, at most the CPUs), which bounds the ``--jobs 1`` / ``--jobs 2`` wall-time ratio at
``2 / u``; the core-seconds with fewer than ``--jobs`` of them are where a core of the run
waits (a serial part, or a process waiting on another). ``--timeline`` also prints when
each submission's grading worker was started and collected (seconds from the call of
``grade``) and the phases before the first worker and after the last.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import measured

from ikcheck import load_robot
from ikcheck.grading import run as grading
from ikcheck.grading.run import GradeOptions, grade
from ikcheck.sandbox.proctree import descendants

SAMPLE = Path(__file__).resolve().parent.parent / "samples" / "puma560_ik.py"
TICK = os.sysconf("SC_CLK_TCK")
#: Seconds between two reads of /proc.
PERIOD = 0.003


def _stat_of(pid: int, task: str = "") -> tuple[float, int, bytes, int] | None:
    """(user + system seconds, start time in ticks, state letter, parent pid) of ``pid``
    (or of its thread ``task``) from /proc, None when gone."""
    path = f"/proc/{pid}/task/{task}/stat" if task else f"/proc/{pid}/stat"
    try:
        with open(path, "rb") as f:
            fields = f.read().rsplit(b")", 1)[-1].split()
        cpu = (int(fields[11]) + int(fields[12])) / TICK
        return cpu, int(fields[19]), fields[0], int(fields[1])
    except (OSError, IndexError, ValueError):
        return None


def _kind(pid: int, kinds: dict, grader: int) -> str:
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
        return "template" if "template" in cmd and ppid == grader else "grading worker"
    return "other: " + cmd[:60]


def sample_main(grader: int) -> None:
    """The sampler process (``--sample-for GRADER``): reads /proc every `PERIOD` s until
    its stdin closes, then prints JSON: ``seen`` [pid, start time, kind, last CPU seconds]
    of every descendant of ``grader`` but itself (a pid used again is another process),
    and ``runnable`` [time.perf_counter, count of the run's processes in state R, their
    kinds] at each read (the grader's main thread included). A process of its own, so
    that reading /proc takes nothing from the grader (a thread would hold its GIL)."""
    import json
    import select

    me = os.getpid()
    kinds: dict[int, str] = {}  # pid -> kind of its current process (for its children)
    seen: dict[tuple[int, int], tuple[str, float]] = {}
    runnable = []
    lives: dict[int, list[float]] = {}  # grading worker pid -> [first seen, last seen alive]
    print("ready", flush=True)
    while not select.select([0], [], [], PERIOD)[0]:
        got = _stat_of(grader, str(grader))
        wanting = ["grader"] if got is not None and got[2] == b"R" else []
        for pid in descendants(grader):
            got = None if pid == me else _stat_of(pid)
            if got is None:
                continue
            # each time: a child is its parent until its exec; a call process stays one
            # when it is moved to the grading worker (its zygote killed first)
            kind = _kind(pid, kinds, grader) if kinds.get(pid) != "call process" else "?"
            kinds[pid] = kinds.get(pid, "?") if kind == "?" else kind
            seen[(pid, got[1])] = (kinds[pid], got[0])
            worker = kinds[pid] == "grading worker" and kinds.get(got[3]) in ("template", None)
            if worker and got[2] != b"Z":  # (not a child of a grading worker)
                now = time.perf_counter()
                lives.setdefault(pid, [now, now])[1] = now
            if got[2] == b"R":
                wanting.append(kinds[pid])
        runnable.append((time.perf_counter(), len(wanting), " + ".join(sorted(wanting))))
    out = {"seen": [[*k, *v] for k, v in seen.items()], "runnable": runnable}
    out["lives"] = sorted(lives.values())
    print(json.dumps(out), flush=True)


class Sampler:
    """The grader's handle on the sampler process (`sample_main`): `start`, then `stop`
    fills ``seen`` ((pid, start time) -> (kind, CPU seconds)), ``runnable`` (time,
    count wanting a core, their kinds) and ``lives``."""

    def __init__(self) -> None:
        self.seen: dict[tuple[int, int], tuple[str, float]] = {}
        self.runnable: list[tuple[float, int, str]] = []
        self.lives: list[list[float]] = []  # [first seen, last seen alive] of each worker
        self.proc = None

    def start(self) -> None:
        cmd = [sys.executable, __file__, "--sample-for", str(os.getpid())]
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE)
        assert self.proc.stdout.readline() == b"ready\n"

    def stop(self) -> None:
        import json

        self.proc.stdin.close()
        got = json.loads(self.proc.stdout.read())
        self.proc.wait()
        self.seen = {(pid, start): (kind, cpu) for pid, start, kind, cpu in got["seen"]}
        self.runnable = [tuple(x) for x in got["runnable"]]
        self.lives = got["lives"]


class Events:
    """Grader-side timestamps (``time.perf_counter``), recorded by wrapping the grader's
    own functions: when each submission's worker was started and collected, and when the
    shared cases were ready."""

    def __init__(self) -> None:
        self.log: list[tuple[float, str, str]] = []
        originals = {n: getattr(grading, n) for n in ("_start", "_collect", "shared_cases")}

        def start(sub, *args, **kw):
            job = originals["_start"](sub, *args, **kw)
            self.log.append((time.perf_counter(), "started", sub.name))
            return job

        def collect(job, *args, **kw):
            self.log.append((time.perf_counter(), "collected", job.sub.name))
            return originals["_collect"](job, *args, **kw)

        def cases(*args, **kw):
            out = originals["shared_cases"](*args, **kw)
            self.log.append((time.perf_counter(), "cases", ""))
            return out

        self.originals = originals
        grading._start, grading._collect, grading.shared_cases = start, collect, cases

    def restore(self) -> None:
        for name, func in self.originals.items():
            setattr(grading, name, func)


def waiting_share(runnable: list[tuple[float, int, str]], jobs: int, t0: float, t1: float) -> dict:
    """Of the wall time ``t0..t1``: the share with each count of processes wanting a core
    (0, 1, ..., up to the CPUs of the machine), the mean of that count capped at the CPUs
    (the cores the run would keep busy on an idle machine), the core-seconds idle
    (``jobs`` less that count, at least 0), and the share of each set of kinds of
    processes wanting a core together."""
    cpus = os.cpu_count() or 1
    shares: dict[int, float] = {}
    idle = busy = 0.0
    prev = t0
    together: dict[str, float] = {}
    for t, count, kinds in runnable:
        if t < t0 or t > t1:
            continue
        together[kinds] = together.get(kinds, 0.0) + (t - prev)
        shares[min(count, cpus)] = shares.get(min(count, cpus), 0.0) + (t - prev)
        idle += max(0, jobs - count) * (t - prev)
        busy += min(count, cpus) * (t - prev)
        prev = t
    wall = max(t1 - t0, 1e-9)
    return {
        "shares": {k: v / wall for k, v in sorted(shares.items())},
        "idle": idle,
        "cores": busy / wall,
        "together": {k: v / wall for k, v in sorted(together.items(), key=lambda kv: -kv[1])},
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--copies", type=int, default=10)
    parser.add_argument("--samples", type=int, default=10)
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--timeline", action="store_true")
    parser.add_argument("--sample-for", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.sample_for:
        sample_main(args.sample_for)
        return 0
    robot = load_robot("puma560")
    with tempfile.TemporaryDirectory(prefix="profile-grade-") as tmp:
        for i in range(args.copies):
            shutil.copy(SAMPLE, Path(tmp) / f"student_{i:02d}.py")
        sampler = Sampler()
        grade(robot, tmp, options=GradeOptions(samples=1), jobs=1, use_cache=False)  # warm
        events = Events()
        sampler.start()
        me0 = resource.getrusage(resource.RUSAGE_SELF)
        t0 = time.perf_counter()
        try:
            results = grade(
                robot,
                tmp,
                options=GradeOptions(samples=args.samples),
                jobs=args.jobs,
                use_cache=False,
            )
        finally:
            events.restore()
        t1 = time.perf_counter()
        me1 = resource.getrusage(resource.RUSAGE_SELF)
        sampler.stop()
    wall = t1 - t0
    grader = me1.ru_utime + me1.ru_stime - me0.ru_utime - me0.ru_stime
    by_kind: dict[str, list[float]] = {}
    for kind, cpu in sampler.seen.values():
        by_kind.setdefault(kind, []).append(cpu)
    n = len(results)
    print(f"{n} copies of {SAMPLE.name}, --samples {args.samples}, --jobs {args.jobs}")
    print(measured.describe())
    print(
        f"wall {wall:.2f} s; CPU seconds by kind of process (all, median of one, per submission):"
    )
    print(f"grader: {grader:.2f} s, per submission {grader / n:.3f} s")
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
    starts = [t for t, what, _ in events.log if what == "started"]
    ends = [t for t, what, _ in events.log if what == "collected"]
    whole = waiting_share(sampler.runnable, args.jobs, t0, t1)
    shares = ", ".join(f"{k}: {v:.0%}" for k, v in whole["shares"].items())
    print(
        f"processes of the run wanting a core (at most {os.cpu_count()}), share of the wall "
        f"time: {shares}; mean {whole['cores']:.2f}; idle core-seconds (below --jobs "
        f"{args.jobs}) {whole['idle']:.2f} of {args.jobs * wall:.2f}"
    )
    if starts and ends:
        head = min(starts) - t0
        tail = t1 - max(ends)
        steady = waiting_share(sampler.runnable, args.jobs, min(starts), max(ends))
        print(
            f"before the first worker {head:.3f} s, after the last {tail:.3f} s; between: "
            f"mean {steady['cores']:.2f} wanting a core, idle core-seconds "
            f"{steady['idle']:.2f} ({steady['idle'] / n:.3f} per submission)"
        )
    if args.jobs == 1 and len(sampler.lives) > 1:
        # a worker last seen alive to the next one first seen: the slot's dead time (+-
        # a read of /proc)
        lives = sampler.lives
        gaps = [b[0] - a[1] for a, b in zip(lives, lives[1:])]
        print(
            f"a worker's end to the next one's start: median {statistics.median(gaps) * 1e3:.1f}"
            f" ms, max {max(gaps) * 1e3:.1f} ms ({len(gaps)} gaps)"
        )
    if args.timeline:
        print("kinds of process wanting a core together, share of the wall time:")
        for kinds, share in list(whole["together"].items())[:8]:
            print(f"  {share:5.1%} {kinds or '(none)'}")
        for t, what, name in events.log:
            print(f"  {t - t0:7.3f} s {what} {name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
