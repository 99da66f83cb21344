"""Benchmark of ``verify``: wall time, and how it splits between ikcheck and the tested code.

Run: ``python benchmarks/bench_verify.py [--samples 100] [--robot puma560] [--repeat 5]
[--cache off,cold,warm]``

Verifies, on all 64 sign quadrants x SAMPLES samples (plus the hard cases):

* ``lookup``: a correct IK that costs almost nothing per call (its answers are the
  reference solver's, computed beforehand for exactly these cases and looked up by
  the bytes of T), so the run time is ikcheck's own work plus the per-call transport;
* ``50us``: the same answers, each call busy-waiting until 50 us have passed (the
  issue's target: ikcheck's own overhead below 10 % of the run);
* ``sample``: the closed-form student IK of ``samples/puma560_ik.py``, for scale.

A last line (``--no-hangs`` skips it) verifies an IK that hangs on every call with
verify's defaults (10 samples, 2 s per call): the wall time until verify gives up on it
(``stopped_early``; issue 17: well under a minute instead of ~25 min), once.

"ikcheck" is everything but the time measured inside the tested calls, split into:

* ``start``: until the first call: the worker's start (a fresh interpreter importing
  numpy and the tested code), with ikcheck's sampling, reference solutions and the
  judging of the cases (what the checks need whatever the answers) done meanwhile
  (``before``: their part of it; ``import``: the part the run waited while the
  worker imported the tested module itself, e.g. the lookup table of the targets here);
  a fixed cost per run;
* ``per call``: the rest of the calls' wall time beyond the time inside them (the
  worker's own work per call, the pipes, the parent's reading), in us per call;
* ``checks``: the three checks (the judging before the calls included), of which
  ``in run`` ran while the worker computed the
  next calls (``verify`` checks the answers in hand batch by batch), and ``after``: the
  checks of the last batch plus building the report, after the last call.

"share" is ikcheck's part of the wall time; "steady" the same after the start (per call
and after, over the wall time after the start). "tested" is measured in the worker, so
it also holds the time the tested code lost to other processes (ikcheck's own included:
on a machine without a free core, checking during the run slows the calls down); for
``50us`` the column "> N x 50us" gives ikcheck's share against the nominal N x 50 us
instead, which nothing inflates. "cpu" is the CPU time of ikcheck's own process during
the run (the worker not included). Each target runs ``--repeat`` times; the run of
median wall time is shown. The machine's load average (``os.getloadavg``) is printed:
the wall times of a 2-core machine shared with other work vary by tens of percent.

``--cache`` (default ``off``) names the case-cache modes, one row each per target, the
modes alternating within each repeat: ``off`` verifies without ``cache_dir`` (the API's
default); ``cold`` with ``cache_dir`` an empty folder (it samples, solves, judges and
writes the entry); ``warm`` with a folder filled beforehand (it reads the entry).

``--spare`` passes ``spare_worker=True`` (``verify``'s opt-in worker for the next call,
started while a run's calls go on): each run then takes the worker the run before it
started, as a loop of ``verify`` calls does (a checkout without it cannot take the option).
"""

from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time
from pathlib import Path

import numpy as np

import ikcheck
from ikcheck.solver.reference import solve
from ikcheck.verification.sampling import build_cases

ROOT = Path(__file__).resolve().parent.parent
#: Seconds each call of the ``50us`` target busy-waits.
SPIN = 50e-6

TARGET = """
import time
import numpy as np

_data = np.load({path!r})
_T = _data["T"]
_q, _valid = _data["q"], _data["valid"]
_table = {{_T[i].tobytes(): _q[i][_valid[i]] for i in range(len(_T))}}
SPIN = {spin!r}


def ik(T):
    start = time.perf_counter()
    q = _table.get(np.asarray(T, dtype=float).tobytes())
    if q is None:
        raise KeyError("pose not prepared")
    while time.perf_counter() - start < SPIN:
        pass
    return q
"""


def _write_targets(robot, samples: int, seed: int, folder: Path) -> dict[str, str]:
    cases = build_cases(robot, samples, seed)
    ref = solve(robot, cases.T)
    data = folder / "answers.npz"
    np.savez(data, T=cases.T, q=ref.q, valid=ref.valid)
    targets = {}
    for name, spin in (("lookup", 0.0), ("50us", SPIN)):
        path = folder / f"ik_{name}.py"
        path.write_text(TARGET.format(path=str(data), spin=spin))
        targets[name] = f"{path}:ik"
    return targets


HANGS = """
import time


def ik(T):
    time.sleep(1000)
"""


def _hangs_line(robot, folder: Path) -> str:
    """verify of an always-hanging IK at the defaults: wall time, calls made, why it stopped."""
    path = folder / "ik_hangs.py"
    path.write_text(HANGS)
    start = time.perf_counter()
    report = ikcheck.verify(robot, f"{path}:ik")
    wall = time.perf_counter() - start
    stopped = report.get("stopped_early") or {"calls_made": report["totals"]["cases"]}
    return (
        f"always hangs, verify defaults (samples 10, timeout 2 s): {wall:.1f} s wall,"
        f" {stopped['calls_made']} of {report['totals']['cases']} calls made,"
        f" {report['totals']['timeouts']} timeouts; {stopped.get('reason', 'not stopped')}"
    )


def _cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def _row(name: str, report: dict, wall: float, cpu: float, spin: float | None) -> str:
    t = report["timing"]
    calls = report["totals"]["cases"]
    tested, wait = t["tested_code_seconds"], t["load_wait_seconds"]
    judged = t.get("checks_before_calls_seconds", 0.0)  # the cases judged before the calls
    before = t["sampling_seconds"] + t["reference_seconds"] + judged
    start = before + wait
    own = wall - tested
    per_call = (t["target_seconds"] - tested - wait) / max(calls, 1) * 1e6
    after = t["checks_seconds"] - t["checks_during_calls_seconds"] - judged + t["report_seconds"]
    nominal = f"{1 - calls * spin / wall:10.1%}" if spin else f"{'-':>10s}"
    return (
        f"{name:11s} {calls:6d} {wall:6.3f} {tested:6.3f} {own:6.3f} {own / wall:6.1%}"
        f" {(own - start) / (wall - start):6.1%} {nominal} {start:6.3f} {before:6.3f}"
        f" {t['tested_import_seconds']:6.3f}"
        f" {per_call:8.1f} {t['checks_seconds']:6.3f} {t['checks_during_calls_seconds']:6.3f}"
        f" {after:6.3f} {cpu:5.2f} {report['passed']!s:>6}"
    )


HEADER = (
    f"{'target':11s} {'calls':>6s} {'wall':>6s} {'tested':>6s} {'ikchk':>6s} {'share':>6s}"
    f" {'steady':>6s} {'> N x 50us':>10s} {'start':>6s} {'before':>6s} {'import':>6s}"
    f" {'per call':>8s}"
    f" {'checks':>6s} {'in run':>6s} {'after':>6s} {'cpu':>5s} {'passed':>6s}"
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--robot", default="puma560")
    parser.add_argument("--no-sample", action="store_true", help="Skip samples/puma560_ik.py.")
    parser.add_argument("--repeat", type=int, default=5, help="Runs per target (median shown).")
    parser.add_argument("--no-hangs", action="store_true", help="Skip the always-hanging IK.")
    parser.add_argument("--cache", default="off", help="off, cold, warm (comma-separated)")
    parser.add_argument(
        "--spare", action="store_true", help="verify(..., spare_worker=True) in every run."
    )
    args = parser.parse_args()
    modes = [m.strip() for m in args.cache.split(",") if m.strip()]
    if not modes or set(modes) - {"off", "cold", "warm"}:
        parser.error("--cache takes off, cold and warm, comma-separated")
    robot = ikcheck.load_robot(args.robot)
    with tempfile.TemporaryDirectory() as tmp:
        targets = _write_targets(robot, args.samples, args.seed, Path(tmp))
        if not args.no_sample and args.robot == "puma560":
            targets["sample"] = str(ROOT / "samples" / "puma560_ik.py")
        print(f"{robot.name}: 64 quadrants x {args.samples} samples + hard cases, seed {args.seed}")
        print(
            f"times in s (per call: us); median of {args.repeat} runs;"
            f" load average {os.getloadavg()[0]:.2f}{'; spare_worker=True' if args.spare else ''}"
        )
        print(HEADER)
        options = {"samples": args.samples, "seed": args.seed}
        if args.spare:
            options["spare_worker"] = True
        if "warm" in modes:
            ikcheck.verify(robot, targets["lookup"], cache_dir=Path(tmp) / "warm", **options)
        for name, target in targets.items():
            runs: dict[str, list] = {m: [] for m in modes}
            for i in range(args.repeat):
                for mode in modes:
                    folder = {"off": None, "warm": Path(tmp) / "warm"}
                    cache_dir = folder.get(mode, Path(tmp) / f"cold-{name}-{i}")
                    start, cpu = time.perf_counter(), _cpu()
                    cache = {} if cache_dir is None else {"cache_dir": cache_dir}  # any checkout
                    report = ikcheck.verify(robot, target, **cache, **options)
                    runs[mode].append((time.perf_counter() - start, _cpu() - cpu, report))
            for mode, rows in runs.items():
                wall, cpu, report = sorted(rows, key=lambda r: r[0])[len(rows) // 2]
                label = name if modes == ["off"] else f"{name}/{mode}"
                print(_row(label, report, wall, cpu, SPIN if name == "50us" else None))
        if not args.no_hangs:
            print(_hangs_line(robot, Path(tmp)))
        print(f"load average afterwards {os.getloadavg()[0]:.2f}")

if __name__ == "__main__":
    main()
