"""CPU time of starting the tested code's worker (issue 21: grade's cost per submission).

Each round starts ``--starts`` workers one after the other, as a grading worker does for
each submission (a ``TargetSession``, as verify's, of a trivial IK called on one pose,
confined as grade runs it unless ``--no-confine``), and reads the CPU seconds (user +
system) of the processes it reaped (``RUSAGE_CHILDREN``: the worker; its call process,
killed with it, is reaped by init and not counted): what one start costs, without the
tested code's own work. Prints the median over
``--rounds`` rounds and which ikcheck it measured (``measured.py``).

    python benchmarks/bench_worker_start.py [--starts 20] [--rounds 5] [--no-confine]
"""

from __future__ import annotations

import argparse
import resource
import statistics
import sys
import tempfile
from pathlib import Path

import measured
import numpy as np

import ikcheck
from ikcheck.sandbox.target import TargetSession

TRIVIAL = "import numpy as np\n\ndef ik(T):\n    return np.zeros((0, 6))\n"


def _children_cpu() -> float:
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return kids.ru_utime + kids.ru_stime


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--starts", type=int, default=20)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--no-confine", action="store_true")
    args = parser.parse_args()
    robot = ikcheck.load_robot("puma560")
    confine = not args.no_confine
    print(measured.describe())
    per_start = []
    with tempfile.TemporaryDirectory(prefix="bench-worker-") as tmp:
        target = Path(tmp) / "trivial.py"
        target.write_text(TRIVIAL)
        T = np.eye(4)[None]
        for _ in range(args.rounds):
            cpu = _children_cpu()
            for _ in range(args.starts):
                with TargetSession(
                    f"{target}:ik", robot, timeout=30.0, confine=confine, confine_context="grading"
                ) as session:
                    run = session.run(T)
                assert run.counts["ok"] == 1, run.counts
            per_start.append((_children_cpu() - cpu) / args.starts)
    shown = ", ".join(f"{s * 1000:.1f}" for s in per_start)
    kind = "confined" if confine else "unconfined"
    print(f"{kind} worker start, CPU ms per start by round: {shown}")
    print(f"median {statistics.median(per_start) * 1000:.1f} ms per start")
    return 0


if __name__ == "__main__":
    sys.exit(main())
