"""FK's accuracy and the solver's closed loop in two ikcheck trees, for a change of FK's last bits.

    python benchmarks/fk_rebaseline.py BEFORE_TREE [AFTER_TREE] [--n 100000]

Each tree runs in a fresh interpreter (``PYTHONPATH``) on the same seeded joint vectors:

* **FK against a reference**: ``fk`` of ``--n`` random vectors per robot, plus vectors of
  special angles (0, -0, +-pi/2, pi, 1e-300, 1e6, ...), against the same chain multiplied
  in ``np.longdouble`` (64-bit mantissa, cosine and sine in long double): per vector the
  largest error of a rotation entry and of a position entry (m); max and p99.
* **Closed loop**: poses ``T = fk(q)`` (random, and the singular families: q5 = 0, 1e-7,
  -1e-9, 1e-13, q3 = 0 and pi), ``solve(T)``, and ``pose_error(T, fk(solution))`` of every
  solution: max and p99 of translation (m) and rotation (rad), the number of solutions
  of each pose (compared pose by pose between the trees).

The conditions for a new FK (docs/benchmarks.md): accuracy no worse, the same number of
solutions for every pose.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np
from before_after import run_probe

#: (robot, poses solved relative to --n; FK is checked on --n vectors for each robot):
#: the general 6R solvers are slow.
ROBOTS = (("puma560", 1.0), ("ur5", 1.0), ("kuka_kr6", 0.2), ("stanford", 0.2),
          ("general6r", 0.1), ("general6r_16", 0.05))  # fmt: skip
SPECIAL = (0.0, -0.0, np.pi / 2, -np.pi / 2, np.pi, -np.pi, 2 * np.pi, 1e-300, 1e-9, 1e6)

_PROBE = r"""
import sys, json
import numpy as np
sys.path.insert(0, sys.argv[1])
import ikcheck
from ikcheck.model.kinematics import fk, pose_error
n, out = int(sys.argv[2]), sys.argv[3]
ROBOTS, SPECIAL = json.loads(sys.argv[4]), json.loads(sys.argv[5])

def reference(robot, q):
    B, L, prismatic = (np.asarray(a, np.longdouble) for a in robot.chain)
    M = np.broadcast_to(B, (len(q), 4, 4)).copy()
    ql = q.astype(np.longdouble)
    for k in range(robot.n):
        J = np.broadcast_to(np.eye(4, dtype=np.longdouble), M.shape).copy()
        if prismatic[k]:
            J[:, 2, 3] = ql[:, k]
        else:
            c, s = np.cos(ql[:, k]), np.sin(ql[:, k])
            J[:, 0, 0], J[:, 0, 1], J[:, 1, 0], J[:, 1, 1] = c, -s, s, c
        M = M @ J @ L[k]
    return M

def stats(e):
    e = np.asarray(e, float)
    e = e[np.isfinite(e)]
    return [float(e.max()), float(np.percentile(e, 99))] if e.size else [0.0, 0.0]

result, counts = {}, {}
for name, share in ROBOTS:
    robot = ikcheck.load_robot(name)
    rng = np.random.default_rng(0)
    q = rng.uniform(-np.pi, np.pi, (n, robot.n))
    sq = rng.choice(SPECIAL, (n // 10 + 50, robot.n))
    sq[:, ~robot.revolute] = np.clip(sq[:, ~robot.revolute], -1, 1)
    for label, qs in (("random", q), ("special angles", sq)):
        d = np.abs(fk(robot, qs) - reference(robot, qs))
        result[f"{name} fk {label}"] = {
            "rotation": stats(d[:, :3, :3].max(axis=(1, 2))),
            "position": stats(d[:, :3, 3].max(axis=1)),
        }
    q = q[: max(200, int(n * share))]
    fam = []
    k = max(20, len(q) // 40)
    for j, v in ((4, 0.0), (4, 1e-7), (4, -1e-9), (4, 1e-13), (2, 0.0), (2, np.pi)):
        s = q[:k].copy()
        s[:, j] = v
        fam.append(s)
    for label, qs in (("random", q), ("singular", np.concatenate(fam))):
        T = fk(robot, qs)
        sol = ikcheck.solve(robot, T)
        idx = np.nonzero(sol.valid)
        dt, dr = pose_error(T[idx[0]], fk(robot, sol.q[idx]))
        result[f"{name} loop {label}"] = {"translation": stats(dt), "rotation": stats(dr),
                                          "solutions": int(sol.valid.sum()), "poses": len(T)}
        counts[f"{name} loop {label}"] = sol.valid.sum(axis=1)
np.savez(out, **counts)
print(json.dumps(result))
"""


def measure(tree: Path, n: int, out: str) -> dict:
    return run_probe(
        tree, _PROBE, str(n), out, json.dumps(ROBOTS), json.dumps(SPECIAL),
        env={"OPENBLAS_NUM_THREADS": "1"},
    )  # fmt: skip


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("before", type=Path)
    p.add_argument("after", type=Path, nargs="?", default=Path(__file__).resolve().parent.parent)
    p.add_argument("--n", type=int, default=100_000)
    a = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        res = {}
        cnt = {}
        for label, tree in (("before", a.before), ("after", a.after)):
            res[label] = measure(tree.resolve(), a.n, f"{tmp}/{label}.npz")
            cnt[label] = dict(np.load(f"{tmp}/{label}.npz"))
    worse = 0
    print(f"{'measure':34} {'quantity':12} {'before max':>11} {'after max':>11} "
          f"{'before p99':>11} {'after p99':>11}")  # fmt: skip
    for key, before in res["before"].items():
        after = res["after"][key]
        for q in ("rotation", "position", "translation"):
            if q in before:
                (bm, bp), (am, ap) = before[q], after[q]
                flag = "  WORSE" if am > bm or ap > bp else ""
                worse += bool(flag)
                print(f"{key:34} {q:12} {bm:11.2e} {am:11.2e} {bp:11.2e} {ap:11.2e}{flag}")
        if key in cnt["before"]:
            b, c = cnt["before"][key], cnt["after"][key]
            moved = int(np.count_nonzero(b != c))
            print(f"{key:34} {'solutions':12} {int(b.sum()):11d} {int(c.sum()):11d}   "
                  f"poses with another count: {moved} of {len(b)}")  # fmt: skip
            worse += bool(moved)
    print("no measure worse, every pose the same number of solutions" if not worse
          else f"{worse} lines marked")  # fmt: skip
    return 1 if worse else 0


if __name__ == "__main__":
    sys.exit(main())
