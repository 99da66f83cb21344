"""Benchmark of ``ikcheck grade``: 20 copies of the correct sample, --jobs 1 against --jobs 2.

Usage::

    python benchmarks/bench_grade.py [--copies 20] [--samples 10] [--robot puma560] [--repeat 1]

Prints the wall time of each run, the sum of the per-submission wall times, the
ratio jobs-1 / jobs-2, and the CPU time of the runs (the grader, its workers and the
tested code: what a loaded machine inflates far less than wall time). On an idle 2-core
machine the ratio is at most 2 / u, u the cores one submission keeps busy at --jobs 1
(verify overlaps its own work with the tested code's; ``profile_grade.py`` prints u); on
a loaded one it mostly measures the run's share of the cores against the other jobs (two
jobs are more processes asking for a core), and it can pass 2.
The cache is not used, so every run grades every copy; all runs must give the same
JSON. With ``--repeat N`` the two settings alternate N times (a shared machine's load
then hits both alike) and the medians are compared.

The second line says which ikcheck runs (``measured.py``): an installed package reads its
``.pyc`` files at every interpreter start; a source checkout on a machine that sets
``PYTHONDONTWRITEBYTECODE=1`` (this one) compiles ikcheck's modules at every start, about
0.1 s of CPU per interpreter. Users run an installed package; to measure that::

    python -m venv /tmp/v && /tmp/v/bin/pip install . && /tmp/v/bin/python benchmarks/bench_grade.py

``--confinement``: instead, confined (the default) against ``--no-confine`` grading,
both at --jobs 2, alternating ``--repeat`` times; prints the median ratios of wall time
and of CPU time (user + system of the grader and every process the run started: on a loaded machine
the wall time mostly measures the other jobs; issue 18: the confined run within 15 % of
the unconfined one). The JSON must agree but for each row's ``confinement`` field.
"""

from __future__ import annotations

import argparse
import json
import resource
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import measured

from ikcheck import load_robot
from ikcheck.grading.run import GradeOptions, grade

SAMPLE = Path(__file__).resolve().parent.parent / "samples" / "puma560_ik.py"


def _cpu() -> float:
    """CPU seconds of this process and of every finished descendant reaped under it: the
    grading workers (reaped by the template, which the grader reaps at the run's end),
    their tested-code workers and those workers' call processes (killed with the zygote
    that forked them, they are reaped by the grading worker at its end, ``run_request``).
    Trees killed from outside (a submission over its time bound) are reaped by init and
    missed, as are, with an ikcheck older than that reaping, every call process:
    ``profile_grade.py`` reads each process from /proc instead."""
    me, kids = (resource.getrusage(w) for w in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def run(
    robot, folder: Path, jobs: int, samples: int, confine: bool = True
) -> tuple[float, float, list[dict]]:
    """(wall time, sum of per-submission times, JSON objects) of one uncached grade run;
    the CPU seconds it took are added to ``CPU[jobs]``."""
    start, cpu = time.perf_counter(), _cpu()
    options = GradeOptions(samples=samples, confine=confine)
    results = grade(robot, folder, options=options, jobs=jobs, use_cache=False)
    wall = time.perf_counter() - start
    CPU.setdefault(jobs, []).append(_cpu() - cpu)
    return wall, sum(r.seconds for r in results), [r.obj for r in results]


#: CPU seconds of each run, by --jobs (``run``).
CPU: dict[int, list[float]] = {}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--copies", type=int, default=20)
    parser.add_argument("--samples", type=int, default=10)
    parser.add_argument("--robot", default="puma560")
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--confinement", action="store_true")
    args = parser.parse_args()
    robot = load_robot(args.robot)
    if args.confinement:
        return confinement(robot, args)
    walls: dict[int, list[float]] = {1: [], 2: []}
    outputs = []
    with tempfile.TemporaryDirectory(prefix="bench-grade-") as tmp:
        folder = Path(tmp)
        for i in range(args.copies):
            shutil.copy(SAMPLE, folder / f"student_{i:02d}.py")
        print(
            f"{args.copies} copies of {SAMPLE.name}, robot {robot.name}, --samples {args.samples}"
        )
        print(measured.describe())
        for _ in range(args.repeat):
            for jobs in (1, 2):
                wall, total, objs = run(robot, folder, jobs, args.samples)
                walls[jobs].append(wall)
                outputs.append(json.dumps(objs))
                print(
                    f"--jobs {jobs}: wall {wall:.2f} s (sum of submissions {total:.2f} s, "
                    f"sum/{jobs} = {total / jobs:.2f} s)"
                )
    objs = json.loads(outputs[0])
    passed = sum(o["passed"] for o in objs)
    print(f"cases per submission: {objs[0]['totals']['cases']}; passed: {passed}/{args.copies}")
    w1, w2 = statistics.median(walls[1]), statistics.median(walls[2])
    print(f"median wall: --jobs 1 {w1:.2f} s, --jobs 2 {w2:.2f} s; ratio jobs1/jobs2 {w1 / w2:.2f}")
    c1, c2 = statistics.median(CPU[1]), statistics.median(CPU[2])
    print(
        f"median CPU (grader, template, grading workers, tested code's workers and call "
        f"processes): --jobs 1 {c1:.2f} s"
        f" ({c1 / args.copies:.2f} s per submission), --jobs 2 {c2:.2f} s"
    )
    same = len(set(outputs)) == 1
    print(f"JSON identical across all runs and --jobs: {same}")
    return 0 if same and passed == args.copies else 1


def confinement(robot, args) -> int:
    """Confined against unconfined grading of the same folder, alternating, --jobs 2."""
    walls: dict[bool, list[float]] = {True: [], False: []}
    cpus: dict[bool, list[float]] = {True: [], False: []}
    outputs = set()
    with tempfile.TemporaryDirectory(prefix="bench-grade-") as tmp:
        folder = Path(tmp)
        for i in range(args.copies):
            shutil.copy(SAMPLE, folder / f"student_{i:02d}.py")
        print(f"{args.copies} copies of {SAMPLE.name}, --samples {args.samples}, --jobs 2")
        for _ in range(args.repeat):
            for confine in (True, False):
                cpu = _cpu()
                wall, _, objs = run(robot, folder, 2, args.samples, confine)
                cpus[confine].append(_cpu() - cpu)
                walls[confine].append(wall)
                passed = sum(o["passed"] for o in objs)
                rows = [{k: v for k, v in o.items() if k != "confinement"} for o in objs]
                outputs.add(json.dumps(rows))
                label = "confined  " if confine else "unconfined"
                print(
                    f"{label}: wall {wall:.2f} s, cpu {cpus[confine][-1]:.2f} s, "
                    f"passed {passed}/{args.copies}"
                )
    on, off = statistics.median(walls[True]), statistics.median(walls[False])
    print(f"median wall: confined {on:.2f} s, unconfined {off:.2f} s; ratio {on / off:.3f}")
    on, off = statistics.median(cpus[True]), statistics.median(cpus[False])
    print(f"median cpu: confined {on:.2f} s, unconfined {off:.2f} s; ratio {on / off:.3f}")
    print(f"JSON identical but for 'confinement': {len(outputs) == 1}")
    return 0 if len(outputs) == 1 else 1


if __name__ == "__main__":
    sys.exit(main())
