"""CPU time of each part of ``verify``'s own work, without a worker: where ikcheck's time goes.

    python benchmarks/bench_verify_parts.py [--robot puma560] [--samples 100] [--repeat 5]
        [--answers reference|no-singular] [--cold]

The parts of one run, each timed with ``time.process_time`` (CPU of this process: a
shared machine inflates wall times by tens of percent, CPU times much less), median of
``--repeat`` runs, for answers equal to the reference's (a correct IK, as the ``lookup``
target of ``bench_verify.py``):

* ``sampling``: ``build_cases``; ``reference``: ``solve`` of every case;
* ``judging``: what the checks need whatever the answers (``_StreamingChecks``'s set-up:
  the cases' families, fold offsets, required slots; before the calls);
* ``batches``: the checks of the answers, batch by batch as during the calls
  (``CHECK_BATCH`` calls each); ``finish``: the last batch and joining them;
* ``report``: ``build_report`` (with the diagnosis).

``--answers no-singular`` answers only one configuration at the wrist-singular cases (a
failing run, as EAIK's: its report spells out and diagnoses the failures).
``--cold`` runs each repeat in a fresh interpreter without the warm-up, as ``ikcheck
verify`` does: each part then also pays what is done once per process (the solver's
formulas traced and compiled for the robot, numpy's lazily imported modules); the time
of ``import ikcheck`` and of loading the robot is printed apart (``imports``).

The sum is ikcheck's own CPU per run apart from the worker and the transport (those are
in ``bench_verify.py``'s ``per call``); per case it is what each call costs beyond the
tested code. Set ``PYTHONPATH`` to another checkout to time that one.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time

T_IMPORT = time.process_time()

import ikcheck
from ikcheck.sandbox.results import CallOutcome, OutputSummary, TargetRun
from ikcheck.solver.reference import solve
from ikcheck.verification import checks
from ikcheck.verification.report import build_report, call_time_us
from ikcheck.verification.sampling import build_cases
from ikcheck.verification.starts import parse_start

PARTS = ("sampling", "reference", "judging", "batches", "finish", "report")


def one_run(robot, samples: int, seed: int, answers: str = "reference") -> dict:
    """CPU seconds of each part of one run (``PARTS``). ``answers``: "reference" (every
    reference configuration: a passing run), or "no-singular" (only the first one at the
    cases the reference flags wrist-singular, as an IK that leaves the singularity out:
    a failing run, its failures spelled out and diagnosed)."""
    out = {}
    t = time.process_time()
    cases = build_cases(robot, samples, seed)
    out["sampling"] = time.process_time() - t
    t = time.process_time()
    ref = solve(robot, cases.T)
    out["reference"] = time.process_time() - t
    rows = [ref.q[i][ref.valid[i]] for i in range(len(cases))]
    if answers == "no-singular":
        rows = [r[:1] if ref.wrist_singular[i] else r for i, r in enumerate(rows)]
    outcomes = [CallOutcome("ok", r, seconds=1e-5) for r in rows]
    t = time.process_time()
    streaming = checks._StreamingChecks(robot, cases, ref, 1e-6, 1e-6)
    out["judging"] = time.process_time() - t
    t = time.process_time()
    for done in range(checks.CHECK_BATCH, len(cases), checks.CHECK_BATCH):
        streaming.update(done, outcomes)
    out["batches"] = time.process_time() - t
    t = time.process_time()
    c = streaming.finish(outcomes)
    out["finish"] = time.process_time() - t
    run = TargetRun(
        outcomes=outcomes,
        stdout=OutputSummary(),
        stderr=OutputSummary(),
        restarts=0,
        seconds_in_target=0.0,
        seconds_total=0.0,
        seconds_load=0.0,
        isolation={},
    )
    t = time.process_time()
    build_report(
        robot, cases, ref, run, c, samples=samples, seed=seed, tol_translation=1e-6,
        tol_rotation=1e-6, timing={}, strict=False, solutions="all",
        start=parse_start("random"), starts=None, min_success=1.0,
        call_time=call_time_us(outcomes), case=None,
    )  # fmt: skip
    out["report"] = time.process_time() - t
    out["cases"] = len(cases)
    return out


def cold_run(args) -> dict:
    """``one_run`` in a fresh interpreter (``--one-cold``): its parts and ``imports``."""
    cmd = [sys.executable, __file__, "--robot", args.robot, "--samples", str(args.samples)]
    cmd += ["--seed", str(args.seed), "--answers", args.answers, "--one-cold"]
    return json.loads(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="puma560")
    parser.add_argument("--samples", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--answers", choices=("reference", "no-singular"), default="reference")
    parser.add_argument("--cold", action="store_true", help="each run in a fresh interpreter")
    parser.add_argument("--one-cold", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one_cold:  # one cold run, for --cold: print its parts as JSON
        robot = ikcheck.load_robot(args.robot)
        imports = time.process_time() - T_IMPORT
        parts = one_run(robot, args.samples, args.seed, args.answers)
        print(json.dumps({**parts, "imports": imports}))
        return
    if args.cold:
        runs = [cold_run(args) for _ in range(args.repeat)]
        name = ikcheck.load_robot(args.robot).name
    else:
        robot = ikcheck.load_robot(args.robot)
        name = robot.name
        one_run(robot, 2, args.seed, args.answers)  # warm-up: imports, compiled formulas
        runs = [one_run(robot, args.samples, args.seed, args.answers) for _ in range(args.repeat)]
    med = {k: statistics.median(r[k] for r in runs) for k in PARTS}
    total = sum(med.values())
    N = runs[0]["cases"]
    how = "cold, each in a fresh interpreter" if args.cold else "warm"
    print(
        f"{name}: {N} cases (samples {args.samples}), answers {args.answers}; CPU s, median of"
        f" {args.repeat} ({how})"
    )
    if args.cold:
        print(f"imports (ikcheck and the robot, not in the total): {statistics.median(r['imports'] for r in runs):.4f} s")
    print(" ".join(f"{k:>9}" for k in (*PARTS, "total", "us/case")))
    print(" ".join(f"{med[k]:9.4f}" for k in PARTS) + f" {total:9.4f} {total / N * 1e6:9.1f}")


if __name__ == "__main__":
    main()
