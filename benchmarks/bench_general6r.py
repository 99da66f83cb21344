"""Benchmark: the general 6R solver against ssik and ik-geo's general solver (script).

Usage (one thread; the peers, ssik and ik-geo, are optional)::

    PYTHONPATH=$PWD python benchmarks/bench_general6r.py [--robot NAME_OR_FILE]

``PYTHONPATH=OTHER_TREE`` measures another checkout's ikcheck with the same script and
poses (before/after a change in one run). Per-pose CPU time (``time.process_time``:
the machine is shared; median of 5 runs) for batches of 1,000 and 10,000 random poses (FK of
random joint vectors) of one arm, and the solutions each solver found, counted as
distinct joint vectors that reach the pose within 1e-9 m / 1e-9 rad (ikcheck's own FK
judges every solver). ssik (pure Python) and ik-geo (one Rust call per pose) run on
the first 1,000 poses only, with fewer repeats (their per-pose time is ms).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one thread, before numpy loads its BLAS

import argparse  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from ikcheck.model.kinematics import fk, pose_error  # noqa: E402
from ikcheck.model.robot import load_robot  # noqa: E402
from ikcheck.solver.general import general_model, solve_general  # noqa: E402
from ikcheck.solver.limits import wrap_angle  # noqa: E402

TOL = 1e-9
ROOT = Path(__file__).resolve().parents[1]


def count_good(robot, T, sols) -> np.ndarray:
    """Distinct solutions within TOL of their pose: ``sols`` a list of (k, 6) per pose."""
    out = np.zeros(len(T), int)
    for i, s in enumerate(sols):
        s = np.asarray(s, float).reshape(-1, 6)
        s = s[np.isfinite(s).all(1)]
        if not len(s):
            continue
        dt, dr = pose_error(T[i], fk(robot, s))
        s = wrap_angle(s[(dt <= TOL) & (dr <= TOL)])
        kept: list[np.ndarray] = []
        for x in s:
            if not any(np.abs(wrap_angle(x - y)).max() < 1e-6 for y in kept):
                kept.append(x)
        out[i] = len(kept)
    return out


def timed(fn, repeats: int) -> tuple[float, object]:
    """Median CPU seconds of ``repeats`` calls of ``fn``, and its last result."""
    times, result = [], None
    for _ in range(repeats):
        t0 = time.process_time()
        result = fn()
        times.append(time.process_time() - t0)
    return statistics.median(times), result


def ssik_solver(robot):
    """ssik ``Manipulator.from_dh`` for a pure D-H arm (no base, tool or theta offsets)."""
    import ssik

    js = robot.joints
    if robot.convention != "dh" or any(j.theta for j in js):
        raise RuntimeError("ssik adapter: pure standard D-H arms only")
    if not (np.allclose(robot.base, np.eye(4)) and np.allclose(robot.tool, np.eye(4))):
        raise RuntimeError("ssik adapter: no base or tool frames")
    arm = ssik.Manipulator.from_dh([j.alpha for j in js], [j.a for j in js], [j.d for j in js])

    def solve(T):
        return [
            [s.q for s in arm.solve(t, respect_limits=False, enumerate_windings=False)] for t in T
        ]

    return solve, f"ssik {ssik.__version__}"


def ikgeo_solver(robot):
    """ik-geo ``gen_six_dof`` (its general 6R: a 2-D search) from the zero-pose axes."""
    from ik_geo import Robot as GeoRobot
    from peers import _hp, _version, zero_geometry

    geo = zero_geometry(robot)
    H, P = _hp(geo)
    model = GeoRobot.gen_six_dof(H.tolist(), P.tolist())
    R0 = geo.T0[:3, :3]

    def solve(T):
        R = T[:, :3, :3] @ R0.T
        Rt = np.ascontiguousarray(np.swapaxes(R, 1, 2))  # get_ik wants R.T (benchmarks/peers.py)
        p = np.ascontiguousarray(T[:, :3, 3])
        return [[s[0] for s in model.get_ik(Rt[i], p[i]) if not s[1]] for i in range(len(T))]

    return solve, f"ik-geo {_version('ik-geo')} gen_six_dof"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    # by path: an editable install's ikcheck.configs may point at another checkout
    ap.add_argument("--robot", default=str(ROOT / "configs" / "general6r_16.yaml"))
    ap.add_argument("--sizes", default="1000,10000")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--peer-poses", type=int, default=1000)
    ap.add_argument("--peer-repeats", type=int, default=3)
    args = ap.parse_args()
    robot = load_robot(args.robot)
    model = general_model(robot)
    import ikcheck

    print(
        f"robot {robot.name}: elimination"
        f" {'exact' if model.exact else 'perturbed (degenerate arm)'};"
        f" ikcheck from {Path(ikcheck.__file__).parent}"
    )
    rng = np.random.default_rng(0)
    sizes = [int(s) for s in args.sizes.split(",")]
    T_all = fk(robot, rng.uniform(-np.pi, np.pi, (max(sizes), 6)))
    solve_general(robot, T_all[:10])  # model built and cached, numpy warmed up
    print(f"{'solver':34s} {'poses':>6s} {'us/pose':>10s} {'solutions':>10s} {'per pose':>9s}")
    ours_counts = {}
    for n in sizes:
        T = T_all[:n]
        sec, (q, valid) = timed(lambda T=T: solve_general(robot, T), args.repeats)
        sols = [q[i, valid[i]] for i in range(n)]
        c = count_good(robot, T, sols) if n <= 1000 else valid.sum(1)
        ours_counts[n] = c
        print(
            f"{'ikcheck solve_general':34s} {n:6d} {sec / n * 1e6:10.1f}"
            f" {c.sum():10d} {c.mean():9.2f}"
        )
    T = T_all[: args.peer_poses]
    ours = solve_general(robot, T)[1].sum(1)
    for build in (ssik_solver, ikgeo_solver):
        try:
            fn, label = build(robot)
        except Exception as exc:  # a missing or refusing peer is a line, not a crash
            print(f"{build.__name__}: unavailable ({exc})")
            continue
        sec, sols = timed(lambda fn=fn: fn(T), args.peer_repeats)
        c = count_good(robot, T, sols)
        missed = int(np.maximum(ours - c, 0).sum())
        extra = int(np.maximum(c - ours, 0).sum())
        print(
            f"{label:34s} {len(T):6d} {sec / len(T) * 1e6:10.1f} {c.sum():10d} {c.mean():9.2f}"
            f"   (vs ikcheck: {missed} fewer, {extra} more)"
        )


if __name__ == "__main__":
    main()
