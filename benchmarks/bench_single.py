"""One pose per call: ``ikcheck.solve(robot, T)`` in a loop against EAIK's per-call IK.

    python benchmarks/bench_single.py [--robots puma560 ur5] [--poses 2000] [--runs 5]
    python benchmarks/bench_single.py --parts [--poses 2000] [--runs 5]
    python benchmarks/bench_single.py --check [--poses 100000]

The commonest use of a library: one pose at a time. For each robot, ``--poses``
random poses inside the limits (seeded); each solver is called once per pose in a
Python loop, the loops interleaved (ikcheck, EAIK, ikcheck, ...) ``--runs`` times on
one thread; reported: the median time per call (wall and process CPU time, the
latter less sensitive to other load on a shared machine) and the ratio to EAIK
in the same run. EAIK is ``eaik.IK_HP.HPRobot.IK`` (the pose as a 4x4 array), built
as in ``peers.py``; without eaik installed only ikcheck is timed.

``--parts``: where a call's time goes (CPU): the compiled kernel's program alone
(``Program.run``: the formulas, their outputs as a tuple), the kernel's whole pose
(``Program.solve``: pose checks, formulas, acceptance, flags, the ``Solutions``),
``reference.solve`` (dispatch), ``ikcheck.solve`` (robot argument), the pure-Python path
(``IKCHECK_KERNEL=0``'s), and EAIK, on the same poses, interleaved.

``--check``: instead of timing, ``solve`` of each pose alone (the small-batch path,
``solver.small``) against ``solve`` of all poses at once (the batch path), every
field of ``Solutions`` compared bit for bit, on ``--poses`` random poses plus
singular (q5 = 0, q3 = 0 or pi, W on axis 1) and unreachable ones.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests"))

import ikcheck  # noqa: E402
from ikcheck.model.kinematics import fk  # noqa: E402


def random_poses(robot, n: int, seed: int) -> np.ndarray:
    lo = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    return fk(robot, np.random.default_rng(seed).uniform(lo, hi, (n, robot.n)))


def loop_seconds(call, poses: list) -> tuple[float, float]:
    """(wall, CPU) seconds of ``call(T)`` for every pose in turn."""
    w0, c0 = time.perf_counter(), time.process_time()
    for T in poses:
        call(T)
    return time.perf_counter() - w0, time.process_time() - c0


def eaik_call(robot):
    """EAIK's per-call IK for ``robot`` (None when eaik is missing or refuses it): the
    model of ``peers.py`` for spherical wrists, of ``bench_ur.py`` for the UR family."""
    try:
        import peers

        return peers.build_peer("eaik", robot)._model.IK
    except Exception:  # not installed, or not a spherical wrist
        pass
    try:
        import bench_ur

        return bench_ur.Eaik(robot).model.IK
    except Exception:  # not installed, or no decomposition: ikcheck alone
        return None


def bench(name: str, n: int, runs: int, seed: int) -> None:
    robot = ikcheck.load_robot(name)
    poses = list(random_poses(robot, n, seed))
    solvers = {"ikcheck.solve": lambda T: ikcheck.solve(robot, T)}
    eaik = eaik_call(robot)
    if eaik is not None:
        solvers["EAIK IK"] = eaik
    for call in solvers.values():  # warm-up: caches, compiled formulas
        loop_seconds(call, poses[:50])
    times: dict[str, list] = {k: [] for k in solvers}
    for _ in range(runs):
        for label, call in solvers.items():
            times[label].append(loop_seconds(call, poses))
    print(f"\n{robot.name}: {n} poses, one per call, median of {runs} runs")
    print(f"{'solver':16} {'wall µs/call':>13} {'CPU µs/call':>12} {'vs EAIK (CPU)':>14}")
    cpu = {k: statistics.median(c for _, c in v) / n * 1e6 for k, v in times.items()}
    for label, v in times.items():
        wall = statistics.median(w for w, _ in v) / n * 1e6
        ratio = f"{cpu[label] / cpu['EAIK IK']:.1f}x" if "EAIK IK" in cpu else "-"
        print(f"{label:16} {wall:13.1f} {cpu[label]:12.1f} {ratio:>14}")


def parts(name: str, n: int, runs: int, seed: int) -> None:
    from ikcheck.solver import kernel, reference, small

    robot = ikcheck.load_robot(name)
    poses = list(random_poses(robot, n, seed))
    program = small.pose_program(robot)
    if program is None or not kernel.ENABLED:
        raise SystemExit("the compiled kernel is not built or is switched off")
    declined = sum(program.solve(T) is None for T in poses)

    def pure(T):
        kernel.ENABLED = False
        try:
            return reference.solve(robot, T)
        finally:
            kernel.ENABLED = True

    solvers = {
        "Program.run": program.run,
        "Program.solve": program.solve,
        "reference.solve": lambda T: reference.solve(robot, T),
        "ikcheck.solve": lambda T: ikcheck.solve(robot, T),
        "pure Python": pure,
    }
    eaik = eaik_call(robot)
    if eaik is not None:
        solvers["EAIK IK"] = eaik
    for call in solvers.values():
        loop_seconds(call, poses[:50])
    cpu: dict[str, list] = {k: [] for k in solvers}
    for _ in range(runs):
        for label, call in solvers.items():
            cpu[label].append(loop_seconds(call, poses)[1] / n * 1e6)
    print(f"\n{robot.name}: {n} poses ({declined} declined by the kernel: the Python path)")
    print(f"{'part':16} {'CPU µs/call':>12}")
    for label, v in cpu.items():
        print(f"{label:16} {statistics.median(v):12.2f}")


def check(name: str, n: int, seed: int) -> bool:
    from test_small_batch import PARALLEL, _same_solutions, hard_poses

    from ikcheck.solver.reference import solve

    robot = ikcheck.load_robot(name)
    T = hard_poses(robot, n, seed, name in PARALLEL)
    t0 = time.perf_counter()
    batch = solve(robot, T)
    t1 = time.perf_counter()
    ok = True
    for start in range(0, len(T), 1000):  # compare in blocks (memory), one pose per call
        block = [solve(robot, t) for t in T[start : start + 1000]]
        fields = [f for f in batch.__dataclass_fields__ if f != "method"]
        alone = type(batch)(**{f: np.concatenate([getattr(s, f) for s in block]) for f in fields})
        alone.method = block[0].method
        part = type(batch)(**{f: getattr(batch, f)[start : start + 1000] for f in fields})
        part.method = batch.method
        try:
            _same_solutions(alone, part)
        except AssertionError as exc:
            print(f"{name}: poses {start}-{start + 999} differ: {exc}")
            ok = False
    t2 = time.perf_counter()
    print(
        f"{name}: {len(T)} poses ({n} random + singular + unreachable), one per call vs one "
        f"batch: {'every field bit for bit identical' if ok else 'DIFFERENT'} "
        f"(batch {t1 - t0:.2f} s, one per call {t2 - t1:.2f} s)"
    )
    return ok


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robots", nargs="+", default=["puma560", "ur5"])
    p.add_argument("--poses", type=int, default=None, help="default 2000 (timing), 100000 (check)")
    p.add_argument("--runs", type=int, default=5)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--check", action="store_true", help="compare with the batch path instead")
    p.add_argument("--parts", action="store_true", help="time each part of a call")
    a = p.parse_args()
    if a.parts:
        for name in a.robots:
            parts(name, a.poses or 2000, a.runs, a.seed)
        return 0
    if a.check:
        results = [check(name, a.poses or 100_000, a.seed) for name in a.robots]
        return 0 if all(results) else 1
    print(f"numpy {np.__version__}, ikcheck from {Path(ikcheck.__file__).parent}")
    for name in a.robots:
        bench(name, a.poses or 2000, a.runs, a.seed)
    return 0


if __name__ == "__main__":
    sys.exit(main())
