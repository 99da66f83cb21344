"""CPU time of the quartic path (general spherical-wrist arms) in two ikcheck trees, with peers.

    python benchmarks/bench_quartic.py BEFORE_TREE [AFTER_TREE] [--rounds 3]

The quartic path is the reference solver's general arm case (``arm._solve_general``:
robots without the PUMA/UR closed forms, e.g. ``general6r``, skew or non-orthogonal
arms). Like ``before_after.py``: fresh interpreters alternating between the two trees
(a ``git archive`` of main before a change, and the working tree), one BLAS thread,
process CPU time (the machine is shared), and in each interpreter the peers' own IK
calls on the same poses (EAIK ``IK_batched`` on one thread, ik-geo one call per pose,
from the ``bench`` extra), so that every ratio is of one run. Batches of 100,000 and
5,000 random poses (joint limits) of ``general6r`` and of a random D-H arm.

Prints, per robot and batch, the median over ``--rounds`` of µs per pose for each tree
and peer, and each tree's ratio to EAIK: the median of the rounds' ratios, each of one
interpreter in which ikcheck and EAIK were timed in turn (so a change of load between
interpreters does not enter a ratio).
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

from before_after import run_probe

HERE = Path(__file__).resolve().parent

#: The random D-H arm of the benchmark: skew, non-orthogonal axes 1-3 (no closed form).
RANDOM_ARM = {
    "name": "random general arm",
    "units": {"length": "m", "angle": "deg"},
    "joints": [
        {"a": 0.22, "alpha": 47.0, "d": 0.31, "limits": [-180, 180]},
        {"a": 0.55, "alpha": -23.5, "d": 0.08, "limits": [-180, 180]},
        {"a": 0.12, "alpha": 71.0, "d": -0.05, "limits": [-180, 180]},
        {"a": 0, "alpha": 90, "d": 0.48, "limits": [-270, 270]},
        {"a": 0, "alpha": -90, "d": 0, "limits": [-125, 125]},
        {"a": 0, "alpha": 0, "d": 0.1, "limits": [-270, 270]},
    ],
}

_PROBE = r"""
import os, sys, json, time
for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[v] = "1"
sys.path.insert(0, sys.argv[1])
import numpy as np
import ikcheck
from ikcheck.model.robot import robot_from_dict
sys.path.insert(0, sys.argv[2])
peers_ok = True
try:
    import peers
except Exception:
    peers_ok = False

def cpu(fn):
    t = time.process_time(); fn(); return time.process_time() - t

robots = {"general6r": ikcheck.load_robot("general6r"),
          "random arm": robot_from_dict(json.loads(sys.argv[3]))}
out = {}
for name, robot in robots.items():
    rng = np.random.default_rng(0)
    lo, hi = np.clip(robot.lower, -np.pi, np.pi), np.clip(robot.upper, -np.pi, np.pi)
    T_all = ikcheck.fk(robot, lo + (hi - lo) * rng.random((100_000, 6)))
    ikcheck.solve(robot, T_all[:100])
    calls = {}
    if peers_ok:
        try:
            e = peers.build_peer("eaik", robot)._model
            calls["EAIK"] = lambda P, e=e: e.IK_batched(P, num_worker_threads=1)
        except Exception:
            pass
        try:
            g = peers.build_peer("ik-geo", robot)
            get_ik, R0 = g._model.get_ik, g._R0
            def ikgeo(T, get_ik=get_ik, R0=R0):
                R = np.ascontiguousarray(np.swapaxes(T[:, :3, :3] @ R0.T, 1, 2))
                p = np.ascontiguousarray(T[:, :3, 3])
                t = time.process_time()
                [get_ik(R[i], p[i]) for i in range(len(T))]
                return time.process_time() - t
            calls["ik-geo"] = ikgeo
        except Exception:
            pass
    for n, k in ((100_000, 2), (5_000, 5)):
        T = T_all[:n]
        key = f"{name} {n // 1000}k"
        P = [np.ascontiguousarray(t) for t in T]
        own, eaik = [], []
        for _ in range(k):  # interleaved, so that a change of load hits ikcheck and EAIK alike
            own.append(cpu(lambda: ikcheck.solve(robot, T)))
            if "EAIK" in calls:
                eaik.append(cpu(lambda: calls["EAIK"](P)))
        out[key] = min(own) / n * 1e6
        if eaik:
            out[key + " EAIK"] = min(eaik) / n * 1e6
        if "ik-geo" in calls and n == 5_000:  # one call per pose: the 5k batch is enough
            out[key + " ik-geo"] = min(calls["ik-geo"](T) for _ in range(k)) / n * 1e6
print(json.dumps(out))
"""

def measure(tree: Path) -> dict:
    """One round in ``tree`` (before_after.run_probe: fixed malloc thresholds for both trees)."""
    return run_probe(tree, _PROBE, str(HERE), json.dumps(RANDOM_ARM))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("before", type=Path)
    p.add_argument("after", type=Path, nargs="?", default=HERE.parent)
    p.add_argument("--rounds", type=int, default=3)
    a = p.parse_args()
    runs: dict[str, list[dict]] = {"before": [], "after": []}
    for _ in range(a.rounds):  # alternated, so that a change of load hits both trees
        runs["before"].append(measure(a.before))
        runs["after"].append(measure(a.after))
    med = {
        tree: {k: statistics.median(r[k] for r in rs) for k in rs[0]} for tree, rs in runs.items()
    }
    print(f"CPU µs per pose, median of {a.rounds} alternated rounds (one BLAS thread)\n")
    print("| batch | before | after | EAIK | ik-geo | before / EAIK | after / EAIK |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for key in (k for k in med["after"] if not k.endswith(("EAIK", "ik-geo"))):
        b, f = med["before"][key], med["after"][key]
        e = statistics.median([med[t].get(key + " EAIK", float("nan")) for t in med])
        g = statistics.median([med[t].get(key + " ik-geo", float("nan")) for t in med])
        rb, rf = (_ratio_to_eaik(runs[t], key) for t in ("before", "after"))
        print(f"| {key} | {b:.2f} | {f:.2f} | {e:.2f} | {g:.2f} | {rb:.2f} | {rf:.2f} |")


def _ratio_to_eaik(rounds: list[dict], key: str) -> float:
    """Median over rounds of ikcheck's time over EAIK's, each ratio of one interpreter."""
    return statistics.median(r[key] / r.get(key + " EAIK", float("nan")) for r in rounds)


if __name__ == "__main__":
    main()
