"""CPU time of the solver's speed measures in two ikcheck trees, alternated, with EAIK.

    python benchmarks/before_after.py BEFORE_TREE [AFTER_TREE] [--rounds 3]

On a shared machine the wall-time benchmarks (``bench_ik.py``, ``bench_ur.py``,
``bench_fk.py``) swing with the other load; this runs the same measures as process
CPU time, in fresh interpreters that alternate between the two trees (e.g. a ``git
archive`` of main before a change, and the working tree), one BLAS thread, and times
EAIK's per-call and batched IK in each interpreter so that every ratio is of one run:

* one pose per call (``ikcheck.solve(robot, T)`` in a loop, 1,000 poses), PUMA 560, UR5;
* 100,000 poses in one call, PUMA 560, UR5;
* FK of 100,000 PUMA 560 joint vectors.

Prints, per measure, the median over ``--rounds`` of each tree (µs per pose or vector)
and its ratio to EAIK.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent

_PROBE = r"""
import os, sys, json, time
for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[v] = "1"
sys.path.insert(0, sys.argv[1])
import numpy as np
import ikcheck
sys.path.insert(0, sys.argv[2])
import bench_single

def cpu(fn):
    t = time.process_time(); fn(); return time.process_time() - t

def best(fn, k=3):
    return min(cpu(fn) for _ in range(k))

out = {}
for name in ("puma560", "ur5"):
    robot = ikcheck.load_robot(name)
    one = list(bench_single.random_poses(robot, 1000, 1))
    many = bench_single.random_poses(robot, 100_000, 2)
    eaik = bench_single.eaik_call(robot)
    for T in one[:50]:
        ikcheck.solve(robot, T)
    out[name + " one pose"] = best(lambda: [ikcheck.solve(robot, T) for T in one]) / 1e3 * 1e6
    out[name + " 100k"] = best(lambda: ikcheck.solve(robot, many), 2) / 1e5 * 1e6
    if eaik is not None:
        out[name + " one pose EAIK"] = best(lambda: [eaik(T) for T in one]) / 1e3 * 1e6
        model = eaik.__self__
        poses = [np.ascontiguousarray(t) for t in many]
        out[name + " 100k EAIK"] = best(
            lambda: model.IK_batched(poses, num_worker_threads=1), 2) / 1e5 * 1e6
robot = ikcheck.load_robot("puma560")
q = np.random.default_rng(0).uniform(-3, 3, (100_000, 6))
ikcheck.fk(robot, q[:10])
out["fk 100k"] = best(lambda: ikcheck.fk(robot, q)) / 1e5 * 1e6
print(json.dumps(out))
"""


#: glibc's malloc raises its mmap threshold after freeing a large block, so the time of a
#: 100,000-pose solve depends on what the interpreter allocated before it (the FK that
#: made the poses: 12.8 MB stacks before issue 21, cache-sized chunks after, 40% apart).
#: Fixed thresholds put both trees on the same footing.
MALLOC_ENV = {"MALLOC_MMAP_THRESHOLD_": str(32 << 20), "MALLOC_TRIM_THRESHOLD_": str(64 << 20)}


def run_probe(tree: Path, probe: str, *args: str, env: dict | None = None) -> dict:
    """The JSON that ``python -c PROBE TREE *ARGS`` prints, run from ``/`` with ``TREE``
    first on ``PYTHONPATH`` and ``env`` (default: the fixed malloc thresholds) added to
    this environment; a failing probe ends the benchmark with its stderr."""
    env = {**os.environ, **(MALLOC_ENV if env is None else env), "PYTHONPATH": str(tree)}
    done = subprocess.run(
        [sys.executable, "-c", probe, str(tree), *args],
        env=env,
        capture_output=True,
        text=True,
        cwd="/",
    )
    if done.returncode:
        raise SystemExit(done.stderr)
    return json.loads(done.stdout)


def measure(tree: Path) -> dict:
    return run_probe(tree, _PROBE, str(HERE))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("before", type=Path)
    p.add_argument("after", type=Path, nargs="?", default=HERE.parent)
    p.add_argument("--rounds", type=int, default=3)
    a = p.parse_args()
    runs: dict[str, list] = {"before": [], "after": []}
    for _ in range(a.rounds):
        for label, tree in (("before", a.before), ("after", a.after)):
            runs[label].append(measure(tree.resolve()))
    keys = [k for k in runs["after"][0] if not k.endswith("EAIK")]
    print(f"CPU µs per pose (vector), median of {a.rounds} alternated rounds, one thread")
    print(
        f"{'measure':18} {'before':>9} {'after':>9} {'after/before':>13} {'before/EAIK':>12} "
        f"{'after/EAIK':>11}"
    )
    for k in keys:
        med = {lab: statistics.median(r[k] for r in runs[lab]) for lab in runs}
        ratio = {}
        for lab in runs:
            e = [r[k + " EAIK"] for r in runs[lab] if k + " EAIK" in r]
            ratio[lab] = f"{med[lab] / statistics.median(e):.2f}" if e else "-"
        print(
            f"{k:18} {med['before']:9.2f} {med['after']:9.2f} "
            f"{med['after'] / med['before']:13.2f} {ratio['before']:>12} {ratio['after']:>11}"
        )


if __name__ == "__main__":
    main()
