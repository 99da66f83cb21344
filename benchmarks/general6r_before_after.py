"""CPU time of ``solve_general`` in two ikcheck trees, alternated call by call in one process.

    python benchmarks/general6r_before_after.py BEFORE_TREE AFTER_TREE [--poses 1000] [--rounds 15]

Separate processes on a loaded machine swing by 30% from one to the next; here both
trees' ``ikcheck`` packages are copied into a temporary folder as ``ikcheck_before`` and
``ikcheck_after`` (their absolute ``ikcheck.`` imports renamed), and the same poses of
``configs/general6r_16.yaml`` are solved by one and then the other, ``--rounds`` times.
Prints the median and minimum CPU µs per pose of each, and their ratios. One BLAS thread.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one thread, before numpy loads its BLAS

import argparse  # noqa: E402
import importlib  # noqa: E402
import re  # noqa: E402
import shutil  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _renamed_copy(tree: Path, name: str, into: Path) -> None:
    """``tree/ikcheck`` copied to ``into/name`` with its absolute imports renamed."""
    shutil.copytree(tree / "ikcheck", into / name, ignore=shutil.ignore_patterns("__pycache__"))
    for path in (into / name).rglob("*.py"):
        text = path.read_text()
        text = re.sub(r"\b(from|import) ikcheck\b", rf"\1 {name}", text)
        path.write_text(text)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("before", type=Path)
    ap.add_argument("after", type=Path)
    ap.add_argument("--poses", type=int, default=1000)
    ap.add_argument("--rounds", type=int, default=15)
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp())
    try:
        solvers = {}
        for name, tree in (("before", args.before), ("after", args.after)):
            _renamed_copy(tree.resolve(), f"ikcheck_{name}", tmp)
        sys.path.insert(0, str(tmp))
        for name in ("before", "after"):
            general = importlib.import_module(f"ikcheck_{name}.solver.general")
            robot_mod = importlib.import_module(f"ikcheck_{name}.model.robot")
            robot = robot_mod.load_robot(str(ROOT / "configs" / "general6r_16.yaml"))
            solvers[name] = (general.solve_general, robot)
        fk = importlib.import_module("ikcheck_after.model.kinematics").fk
        robot = solvers["after"][1]
        T = fk(robot, np.random.default_rng(0).uniform(-np.pi, np.pi, (args.poses, 6)))
        for solve, rob in solvers.values():
            solve(rob, T[:10])  # models built, numpy warmed up
        times: dict[str, list[float]] = {name: [] for name in solvers}
        for _ in range(args.rounds):
            for name, (solve, rob) in solvers.items():
                t0 = time.process_time()
                solve(rob, T)
                times[name].append((time.process_time() - t0) / args.poses * 1e6)
    finally:
        shutil.rmtree(tmp)
    for name, v in times.items():
        print(
            f"{name:7s} {args.poses} poses: median {statistics.median(v):7.1f}"
            f"  min {min(v):7.1f} µs/pose (CPU, {len(v)} runs)"
        )
    med = statistics.median(times["after"]) / statistics.median(times["before"])
    low = min(times["after"]) / min(times["before"])
    print(f"after / before: {med:.2f} (medians), {low:.2f} (minima)")


if __name__ == "__main__":
    main()
