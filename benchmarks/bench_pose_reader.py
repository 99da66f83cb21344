"""Benchmark: reading a CSV pose file, in bulk (``poses_from_file``) against cell by cell.

Run: ``python benchmarks/bench_pose_reader.py [--poses 100000] [--rounds 5]``

A CSV of N random PUMA 560 poses (``bench_cli.write_pose_csv``: x,y,z,qw,qx,qy,qz, every
number by ``repr``) is read ``--rounds`` times each way, interleaved, into SI poses
(``_Batch.transforms`` included): ``bulk`` is ``poses_from_file``'s path for such a file
(``poses._csv_plain``), ``cells`` the csv module's cell-by-cell reader (``poses._csv_cells``,
what every file took before, and what a file with a fault or an unusual layout still takes).
Medians of CPU time (``process_time``: the machine is shared), and whether the two give the
same bytes.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from bench_cli import write_pose_csv

import ikcheck
from ikcheck.model import poses


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", type=int, default=100_000)
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    robot = ikcheck.load_robot("puma560")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "poses.csv"
        write_pose_csv(robot, args.poses, path)
        text = path.read_text(encoding="utf-8")
    readers = {"bulk": poses._csv_batch, "cells": poses._csv_cells}
    times: dict[str, list[float]] = {name: [] for name in readers}
    out = {}
    for _ in range(args.rounds):
        for name, read in readers.items():
            t0 = time.process_time()
            out[name] = read(text, "poses.csv").transforms(robot)
            times[name].append(time.process_time() - t0)
    med = {name: statistics.median(t) for name, t in times.items()}
    print(f"{args.poses} poses, medians of {args.rounds} (CPU s):")
    for name, t in med.items():
        print(f"  {name:5s} {t:.3f} s  ({1e6 * t / args.poses:.2f} µs a line)")
    print(
        f"  cells / bulk {med['cells'] / med['bulk']:.2f}x;"
        f" same bytes: {out['bulk'].tobytes() == out['cells'].tobytes()}"
    )


if __name__ == "__main__":
    main()
