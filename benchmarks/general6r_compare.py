"""Completeness and accuracy of ``solve_general`` in two trees, pose by pose (script).

    python benchmarks/general6r_compare.py run TREE OUT.npz [--scale 1.0]
    python benchmarks/general6r_compare.py compare BEFORE.npz AFTER.npz [--scale 1.0]

``run`` solves fixed pose sets with TREE's ikcheck (put first on ``sys.path``) and saves
every (q, valid); ``compare`` prints per set: poses with fewer / more solutions after,
poses where a solution of before has none of after within 1e-6 ("unmatched"), roots
lost / new at 1e-4 (a cluster of copies of one double root counts once), and the FK
error of every returned solution (max and p99, before -> after). Sets (sizes times
``--scale``): general6r_16 5,000 random poses; 4 random arms with base and tool frames
(``general6r_completeness.random_arm``) and 2 of ``tests/test_general6r._random_robot``,
2,000 each; 20 fold points of each of general6r_16 and a random arm at s = 0, +-1e-9,
+-1e-7, 1e-6 ... 1e-3 along J's null vector; 200 general6r_16 poses at q3 = pi / q5 = 0;
UR5, PUMA 560, general6r 300 each (the perturbed path).
"""

from __future__ import annotations

import os

os.environ["OPENBLAS_NUM_THREADS"] = "1"

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent


def pose_sets(tree: Path, scale: float):
    """[(name, robot, q0 (n, 6))] of the sets, built with ``tree``'s ikcheck."""
    from general6r_completeness import random_arm
    from test_general6r import _fold_point, _random_robot

    from ikcheck.model.robot import load_robot

    r16 = load_robot(str(tree / "configs" / "general6r_16.yaml"))
    out = [("g16", r16, np.random.default_rng(1).uniform(-np.pi, np.pi, (int(5000 * scale), 6)))]
    for seed in range(4):
        q0 = np.random.default_rng(2 + seed).uniform(-np.pi, np.pi, (int(2000 * scale), 6))
        out.append((f"rand{seed}", random_arm(seed), q0))
    for seed in range(2):
        q0 = np.random.default_rng(9 + seed).uniform(-np.pi, np.pi, (int(2000 * scale), 6))
        out.append((f"trand{seed}", _random_robot(seed), q0))
    for name, rob in (("g16", r16), ("trand0", _random_robot(0))):
        qs = []
        for seed in range(1, 21):
            qf, k = _fold_point(rob, seed)
            qs += [qf + s * k for s in (0.0, 1e-9, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3, -1e-5, -1e-7)]
        out.append((f"fold_{name}", rob, np.array(qs)))
    special = np.random.default_rng(3).uniform(-np.pi, np.pi, (200, 6))
    special[:100, 2] = np.pi
    special[100:, 4] = 0.0
    out.append(("special_g16", r16, special))
    for name in ("ur5", "puma560", "general6r"):
        q0 = np.random.default_rng(4).uniform(-np.pi, np.pi, (int(300 * scale), 6))
        out.append((name, load_robot(name), q0))
    return out


def run(tree: Path, out: Path, scale: float) -> None:
    from ikcheck.model.kinematics import fk
    from ikcheck.solver.general import solve_general

    res = {}
    for name, rob, q0 in pose_sets(tree, scale):
        T = fk(rob, q0)
        t0 = time.process_time()
        q, valid = solve_general(rob, T)
        sec = time.process_time() - t0
        res[name + "_q"], res[name + "_valid"] = q, valid
        print(
            f"{name:12s} {len(T):6d} poses {valid.sum():7d} solutions {sec / len(T) * 1e6:8.1f} µs"
        )
    np.savez(out, **res)


def compare(tree: Path, a_path: Path, b_path: Path, scale: float) -> None:
    from ikcheck.model.kinematics import fk, pose_error
    from ikcheck.solver.limits import wrap_angle

    a, b = np.load(a_path), np.load(b_path)

    def nearest(A, B):  # each row of A: distance to the nearest row of B (inf: none)
        if not len(B):
            return np.full(len(A), np.inf)
        return np.abs(wrap_angle(A[:, None] - B[None])).max(-1).min(1)

    for name, rob, q0 in pose_sets(tree, scale):
        T = fk(rob, q0)
        va, vb, qa, qb = a[name + "_valid"], b[name + "_valid"], a[name + "_q"], b[name + "_q"]
        ca, cb = va.sum(1), vb.sum(1)
        unmatched = lost = new = 0
        for i in range(len(T)):
            A, B = qa[i, va[i]], qb[i, vb[i]]
            unmatched += int(len(A) > 0 and (nearest(A, B) > 1e-6).any())
            lost += int((nearest(A, B) > 1e-4).sum())
            new += int((nearest(B, A) > 1e-4).sum())
        errs = []
        for q, v in ((qa, va), (qb, vb)):
            r, c = np.nonzero(v)
            errs.append(pose_error(T[r], fk(rob, q[r, c])))

        def stat(x, y):
            p99 = [np.percentile(e, 99) if len(e) else 0.0 for e in (x, y)]
            return (
                f"max {x.max(initial=0):.1e}->{y.max(initial=0):.1e} p99 {p99[0]:.1e}->{p99[1]:.1e}"
            )

        print(
            f"{name:12s} poses {len(T):5d} fewer {int((cb < ca).sum()):3d} more"
            f" {int((cb > ca).sum()):3d} unmatched {unmatched:3d} roots lost {lost} new {new}"
            f"  m {stat(errs[0][0], errs[1][0])}  rad {stat(errs[0][1], errs[1][1])}"
        )
        for label, rows in (("fewer", cb < ca), ("more", cb > ca)):
            if rows.any():
                idx = np.flatnonzero(rows)[:20]
                print(f"   {label} at {idx.tolist()}: {ca[idx].tolist()} -> {cb[idx].tolist()}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("tree", type=Path)
    r.add_argument("out", type=Path)
    c = sub.add_parser("compare")
    c.add_argument("before", type=Path)
    c.add_argument("after", type=Path)
    for p in (r, c):
        p.add_argument("--scale", type=float, default=1.0)
    args = ap.parse_args()
    tree = args.tree.resolve() if args.cmd == "run" else HERE.parent
    sys.path[:0] = [str(tree), str(tree / "tests"), str(HERE)]
    if args.cmd == "run":
        run(tree, args.out, args.scale)
    else:
        compare(tree, args.before, args.after, args.scale)


if __name__ == "__main__":
    main()
