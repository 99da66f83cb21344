"""The end of a verify run, after its last answer: CPU, wall and page faults of each step.

    python benchmarks/bench_verify_end.py [--target 50us|lookup|atan] [--runs 5]

Verifies ``bench_verify.py``'s target (64 quadrants x 100 samples + the hard cases; ``atan``:
``samples/buggy_atan.py``, a failing report) ``--runs`` times in this process and prints,
for each step that follows the last call, the median of its CPU time (``time.thread_time``:
user and system time of this thread, so the kernel's work for page faults counts), its
wall time and its minor page faults:

* ``close``: ``TargetSession.close``, the worker's stop (its tree frozen and killed, the
  folder removed);
* ``finish``: ``_StreamingChecks.finish``, the last batch's checks and the join of all;
* ``report``: ``build_report``.

CPU time is the figure to compare on a shared machine (wall times follow the load). Set
``PYTHONPATH`` to another checkout (run from outside both) to time that one, alternating.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path

import ikcheck
from ikcheck.sandbox import target as target_module
from ikcheck.verification import checks, run

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_verify  # noqa: E402  (its targets)

ROOT = Path(__file__).resolve().parent.parent


def _timed(obj, attr: str, name: str, log: dict) -> None:
    """Wrap ``obj.attr`` so that each call adds (CPU s, wall s, page faults) to ``log[name]``."""
    func = getattr(obj, attr)

    def timed(*args, **kwargs):
        cpu, wall = time.thread_time(), time.perf_counter()
        faults = resource.getrusage(resource.RUSAGE_THREAD).ru_minflt
        try:
            return func(*args, **kwargs)
        finally:
            log.setdefault(name, []).append(
                (
                    time.thread_time() - cpu,
                    time.perf_counter() - wall,
                    resource.getrusage(resource.RUSAGE_THREAD).ru_minflt - faults,
                )
            )

    setattr(obj, attr, timed)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--target", default="50us", choices=["50us", "lookup", "atan"])
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    log: dict = {}
    _timed(target_module.TargetSession, "close", "close", log)
    _timed(checks._StreamingChecks, "finish", "finish", log)
    _timed(run, "build_report", "report", log)
    robot = ikcheck.load_robot("puma560")
    with tempfile.TemporaryDirectory() as tmp:
        targets = bench_verify._write_targets(robot, 100, 0, Path(tmp))
        targets["atan"] = str(ROOT / "samples" / "buggy_atan.py")
        for _ in range(args.runs):
            ikcheck.verify(robot, targets[args.target], samples=100, seed=0)
    print(f"{ikcheck.__file__}; {args.target}, median of {args.runs} runs; load average "
          f"{os.getloadavg()[0]:.2f}")  # fmt: skip
    for name, rows in log.items():
        cpu, wall, faults = (statistics.median(r[i] for r in rows) for i in range(3))
        ms = f"CPU {cpu * 1e3:8.2f} ms  wall {wall * 1e3:8.2f} ms"
        print(f"  {name:7s} {ms}  page faults {faults:.0f}")


if __name__ == "__main__":
    main()
