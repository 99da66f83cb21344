"""Vectorized FK of many joint vectors vs a plain Python loop over the same vectors.

    python benchmarks/bench_fk.py [--robot puma560] [--n 100000] [--runs 5]

Three ways to get the TCP poses of the same N joint vectors (seeded, inside the
limits):

* ``ikcheck.fk(robot, q)`` on the whole (N, n) batch;
* a plain Python loop over the vectors, each pose the product
  ``base A_1(q_1) ... A_n(q_n) tool`` of per-joint 4x4 numpy matrices built from
  the D-H formula (what a straightforward implementation does);
* ``ikcheck.fk`` called once per vector in a Python loop.

Reports the median over ``--runs`` of the time per vector, the ratio to the
vectorized time, and the largest difference between the loop poses and the
batch poses (they must agree to rounding).

``--small``: instead, the CPU time of one ``ikcheck.fk`` call on 1, 2, 4, 8, ... 64
vectors (the solver's acceptance, verify's last batches and ``ikcheck.testing`` call FK on
a few rows; up to ``kinematics.SMALL_FK`` vectors run on floats, more on columns), median
over ``--runs`` of the best of 3 loops.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one thread, as the other benchmarks (set before numpy)

import argparse  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

import ikcheck  # noqa: E402
from ikcheck.model.kinematics import fk  # noqa: E402


def dh_matrix(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    """Standard D-H ``Rz(theta) Tz(d) Tx(a) Rx(alpha)``, shape (4, 4)."""
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0, sa, ca, d],
            [0, 0, 0, 1.0],
        ]
    )


def mdh_matrix(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    """Modified D-H ``Rx(alpha) Tx(a) Rz(theta) Tz(d)``, shape (4, 4)."""
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array(
        [
            [ct, -st, 0, a],
            [st * ca, ct * ca, -sa, -sa * d],
            [st * sa, ct * sa, ca, ca * d],
            [0, 0, 0, 1.0],
        ]
    )


def loop_fk(robot, qs: np.ndarray) -> np.ndarray:
    """Poses (N, 4, 4) by a Python loop over vectors and joints."""
    make = mdh_matrix if robot.convention == "mdh" else dh_matrix
    out = np.empty((len(qs), 4, 4))
    for k, q in enumerate(qs):
        T = robot.base
        for j, qi in zip(robot.joints, q):
            theta, d = (j.theta + qi, j.d) if j.revolute else (j.theta, j.d + qi)
            T = T @ make(theta, d, j.a, j.alpha)
        out[k] = T @ robot.tool
    return out


def single_calls(robot, qs: np.ndarray) -> np.ndarray:
    return np.array([fk(robot, q) for q in qs])


def median_seconds(func, runs: int) -> tuple[float, np.ndarray]:
    times, result = [], None
    for _ in range(runs):
        start = time.perf_counter()
        result = func()
        times.append(time.perf_counter() - start)
    return statistics.median(times), result


def small_batches(robot, qs: np.ndarray, runs: int) -> None:
    """CPU µs per ``fk`` call on a few vectors."""
    print(f"{robot.name}: CPU time of one fk call, median of {runs} runs of the best of 3")
    print(f"{'vectors':>8} {'per call':>12} {'per vector':>12}")
    for n in (1, 2, 4, 8, 16, 32, 64):
        q, loops = qs[:n], max(1, 4000 // n)
        fk(robot, q)

        def loop(q=q, loops=loops) -> float:
            start = time.process_time()
            for _ in range(loops):
                fk(robot, q)
            return (time.process_time() - start) / loops

        t = statistics.median(min(loop() for _ in range(3)) for _ in range(runs)) * 1e6
        print(f"{n:8d} {t:9.1f} us {t / n:9.2f} us")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="puma560")
    parser.add_argument("--n", type=int, default=100_000)
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--small", action="store_true", help="time calls on 1 to 64 vectors")
    args = parser.parse_args()

    robot = ikcheck.load_robot(args.robot)
    lower = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    upper = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    qs = np.random.default_rng(args.seed).uniform(lower, upper, (args.n, robot.n))
    if args.small:
        small_batches(robot, qs, args.runs)
        return

    t_vec, T_vec = median_seconds(lambda: fk(robot, qs), args.runs)
    rows = [("vectorized ikcheck.fk, one (N, n) call", t_vec, T_vec)]
    t, T = median_seconds(lambda: loop_fk(robot, qs), args.runs)
    rows.append(("Python loop, per-joint numpy 4x4 products", t, T))
    t, T = median_seconds(lambda: single_calls(robot, qs), args.runs)
    rows.append(("Python loop of ikcheck.fk(robot, q)", t, T))

    print(f"{robot.name}: FK of {args.n} joint vectors, median of {args.runs} runs")
    print(f"{'method':44} {'per vector':>12} {'total':>10} {'ratio':>8} {'max diff':>10}")
    for label, seconds, T in rows:
        diff = np.abs(T - T_vec).max()
        per = seconds / args.n * 1e6
        print(f"{label:44} {per:9.3f} us {seconds:8.3f} s {seconds / t_vec:7.1f}x {diff:10.1e}")


if __name__ == "__main__":
    main()
