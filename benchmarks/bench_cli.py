"""Benchmark: ``ikcheck solve --poses FILE`` against the library on the same file, same run.

Run: ``python benchmarks/bench_cli.py [--poses 10000 100000] [--runs 3] [--robot puma560]``

For each batch size N, a CSV of N random poses (in-limit joint vectors through FK, seed 0,
the robot file's units) is written to a temporary folder, then these are timed, interleaved,
``--runs`` times each, and their medians printed (seconds):

* ``API solve``: ``ikcheck.solve(robot, T)`` on the poses already in memory;
* ``API read+solve``: ``poses_from_file`` then ``ikcheck.solve``, what the CLI computes;
* ``write JSON``: the library user's way to the same JSON file: the same objects as
  ``solve --json`` (docs/json.md) built from the ``Solutions`` arrays, encoded by
  ``json.dumps`` (its C encoder: no indent; ``json.dump`` to a file takes the pure-Python
  encoder, 5-10x slower) and written;
* ``CLI``: ``python -m ikcheck solve ROBOT --poses FILE`` as a fresh process (its
  interpreter start and imports included, ``start`` below), stdout to /dev/null (a summary
  past ``MAX_TABLE_POSES`` poses);
* ``CLI --json``: the same writing ``--json FILE``;
* ``start``: ``python -m ikcheck --version``, the fixed cost of a fresh process.

Ratios: ``CLI / API read+solve`` and ``CLI --json / (API read+solve + write JSON)`` (the goal of
issue 20: within 3x), the latter also without the fixed ``start``. On the smallest N, the
CLI's JSON is read back and compared with the library's objects (same content, to the last
bit of every float). The load average is
printed: on a shared 2-core machine the times vary by tens of percent; ratios within one run
are what counts.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import ikcheck
from ikcheck.model.kinematics import matrix_to_quat
from ikcheck.model.poses import poses_from_file

SAME = {True: "yes", False: "NO", None: "not read"}


def write_pose_csv(robot, n: int, path: Path) -> None:
    """N random reachable poses (in-limit q through FK, seed 0) as CSV x,y,z,qw,qx,qy,qz."""
    rng = np.random.default_rng(0)
    T = ikcheck.fk(robot, rng.uniform(robot.lower, robot.upper, size=(n, robot.n)))
    rows = np.hstack([T[:, :3, 3] / robot.length_scale, matrix_to_quat(T[:, :3, :3])])
    lines = [",".join(map(repr, row)) for row in rows.tolist()]
    path.write_text("x,y,z,qw,qx,qy,qz\n" + "\n".join(lines) + "\n", encoding="utf-8")


def library_objects(T: np.ndarray, sol) -> list[dict]:
    """The objects of ``solve --json`` (docs/json.md) from a ``Solutions``, written plainly."""
    q, config = sol.q.tolist(), sol.config.tolist()
    inside = sol.within_limits.tolist()
    et, er = sol.translation_error.tolist(), sol.rotation_error.tolist()
    return [
        {
            "pose": T[i].tolist(),
            "reachable": bool(sol.reachable[i]),
            "reason": str(sol.reason[i]),
            "singular": [str(s) for s in sol.singular_names(i)],
            "method": sol.method,
            "solutions": [
                {
                    "q": q[i][k],
                    "config": config[i][k],
                    "within_limits": inside[i][k],
                    "translation_error": et[i][k],
                    "rotation_error": er[i][k],
                }
                for k in np.flatnonzero(sol.valid[i])
            ],
        }
        for i in range(len(sol))
    ]


def timed(func) -> float:
    start = time.perf_counter()
    func()
    return time.perf_counter() - start


def run_cli(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "ikcheck", *args], check=True, stdout=subprocess.DEVNULL)


def measure(robot_name: str, n: int, runs: int, folder: Path, compare: bool) -> dict:
    """Median seconds of each timed step for a batch of ``n`` poses (module docstring);
    with ``compare``, whether the CLI's JSON holds the library's objects."""
    robot = ikcheck.load_robot(robot_name)
    poses, out = folder / f"poses_{n}.csv", folder / f"solve_{n}.json"
    write_pose_csv(robot, n, poses)
    T = poses_from_file(robot, poses)
    sol = ikcheck.solve(robot, T)

    def write_library_json() -> None:
        with open(folder / "library.json", "w", encoding="utf-8") as fh:
            fh.write(json.dumps(library_objects(T, sol), allow_nan=False))

    cli = ("solve", robot_name, "--poses", str(poses))
    steps = {
        "API solve": lambda: ikcheck.solve(robot, T),
        "API read+solve": lambda: ikcheck.solve(robot, poses_from_file(robot, poses)),
        "write JSON": write_library_json,
        "CLI": lambda: run_cli(*cli),
        "CLI --json": lambda: run_cli(
            "solve", robot_name, "--poses", str(poses), "--json", str(out)
        ),
        "start": lambda: run_cli("--version"),
    }
    times: dict[str, list[float]] = {name: [] for name in steps}
    for _ in range(runs):
        for name, step in steps.items():
            times[name].append(timed(step))
    medians = {name: statistics.median(t) for name, t in times.items()}
    medians["JSON MB"] = out.stat().st_size / 1e6
    medians["same content"] = (
        json.loads(out.read_text()) == library_objects(T, sol) if compare else None
    )
    return medians


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, nargs="+", default=[10_000, 100_000])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--robot", default="puma560")
    args = parser.parse_args()
    print(f"load average before: {os.getloadavg()[0]:.2f}; {args.runs} runs, medians (s)\n")
    print(
        "| poses | API solve | API read+solve | write JSON | CLI | CLI --json | start"
        " | CLI / API | CLI --json / (API + write) | the same without start | JSON MB"
        " | same content |"
    )
    print("|---:" * 12 + "|")
    with tempfile.TemporaryDirectory() as tmp:
        for n in sorted(args.poses):
            m = measure(args.robot, n, args.runs, Path(tmp), n == min(args.poses))
            api, write = m["API read+solve"], m["write JSON"]
            print(
                f"| {n:,} | {m['API solve']:.3f} | {api:.3f} | {write:.3f} | {m['CLI']:.3f}"
                f" | {m['CLI --json']:.3f} | {m['start']:.3f} | {m['CLI'] / api:.2f}"
                f" | {m['CLI --json'] / (api + write):.2f}"
                f" | {(m['CLI --json'] - m['start']) / (api + write):.2f} | {m['JSON MB']:.1f}"
                f" | {SAME[m['same content']]} |",
                flush=True,
            )
    print(f"\nload average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
