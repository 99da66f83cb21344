"""``verify --timings`` of a thin EAIK wrapper: how much of the run is ikcheck's own time.

    python benchmarks/bench_verify_eaik.py [--robot puma560] [--samples 100] [--repeat 5]
        [--cache off,cold,warm]

The tested IK is EAIK's per-call IK (``eaik.IK_HP.HPRobot.IK``, the model built once
when the worker imports the target, as in ``peers.py``; the solutions EAIK flags as
least-squares dropped): ~20 µs a call, so nearly all of the run is ikcheck's sampling,
reference, checks, report and the worker's start. Each run is the CLI,
``python -m ikcheck verify ROBOT --ik FILE:ik --samples N --timings --json -``, in a
fresh interpreter (the interpreter's own start is not in ``timing``); printed per run:
``timing``'s total, tested code, ikcheck and ``ikcheck_fraction`` (wall times), the CPU
time of the whole command (``cpu``: ikcheck's interpreter with its imports, the worker
and the tested code; wall times on a shared machine vary by tens of percent, CPU much
less), and the split of ikcheck's part; then the medians. Without eaik installed it says
so and exits 0.

``--cache`` (default ``off``) names the case-cache modes to time, alternating within each
repeat: ``off`` runs with ``--no-cache``; ``cold`` with ``--cache-dir`` an empty folder
(it samples, solves and writes the entry); ``warm`` with a folder filled beforehand (it
reads the entry). Medians are given per mode. (A checkout without the case cache can only
run ``off``, which then passes no option.)

Set ``PYTHONPATH`` to another checkout to time that one (before/after in the same
minutes: alternate the two).
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent

TARGET = """
import sys
import numpy as np
sys.path.insert(0, {benchmarks!r})
import ikcheck
from peers import build_peer

_MODEL = build_peer("eaik", ikcheck.load_robot({robot!r}))._model


def ik(T):
    out = _MODEL.IK(np.ascontiguousarray(T, dtype=float))
    q = np.asarray(out.Q).reshape(-1, 6)
    return q[~np.asarray(out.is_LS, bool).reshape(-1)]
"""

SPLIT = (
    "sampling_seconds",
    "reference_seconds",
    "checks_before_calls_seconds",
    "load_wait_seconds",
    "checks_during_calls_seconds",
    "report_seconds",
)


def run_once(robot: str, target: str, samples: int, cache: list[str] | None = None) -> dict:
    """``timing`` of one ``verify --timings --json -`` run in a fresh interpreter;
    ``cache``: the case-cache options (none: the checkout's default)."""
    cmd = [sys.executable, "-m", "ikcheck", "verify", robot, "--ik", target]
    cmd += ["--samples", str(samples), "--timings", "--json", "-", *(cache or [])]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    done = subprocess.run(cmd, capture_output=True, text=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode not in (0, 1):
        raise SystemExit(f"verify failed:\n{done.stderr}")
    timing = json.loads(done.stdout)["timing"]
    timing["cpu"] = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
    return timing


def _has_case_cache() -> bool:
    """Whether the ikcheck that ``python -m ikcheck`` runs here has verify's case cache."""
    probe = "import ikcheck.verification.case_cache"
    return subprocess.run([sys.executable, "-c", probe], capture_output=True).returncode == 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="puma560")
    parser.add_argument("--samples", type=int, default=100)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--cache", default="off", help="off, cold, warm (comma-separated)")
    args = parser.parse_args()
    modes = [m.strip() for m in args.cache.split(",") if m.strip()]
    if not modes or set(modes) - {"off", "cold", "warm"}:
        parser.error("--cache takes off, cold and warm, comma-separated")
    try:
        import eaik  # noqa: F401
    except ImportError:
        print("eaik is not installed (pip install eaik): nothing to time")
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "eaik_thin.py"
        path.write_text(TARGET.format(benchmarks=str(HERE), robot=args.robot))
        warm = Path(tmp) / "warm-cache"
        off = ["--no-cache"] if _has_case_cache() else []  # (an older checkout has none)
        options = {"off": off, "warm": ["--cache-dir", str(warm)]}
        if "warm" in modes:
            run_once(args.robot, f"{path}:ik", args.samples, options["warm"])  # fills it
        print(f"{args.robot}, samples {args.samples}: verify --timings of EAIK's per-call IK")
        head = " ".join(f"{k.replace('_seconds', ''):>9.9s}" for k in SPLIT)
        print(
            f"{'cache':>5} {'total':>6} {'tested':>6} {'ikchk':>6} {'fraction':>8} {'cpu':>6}"
            f"  {head}"
        )
        runs: dict[str, list[dict]] = {m: [] for m in modes}
        for i in range(args.repeat):
            for mode in modes:
                cold = ["--cache-dir", str(Path(tmp) / f"cold-{i}")]
                t = run_once(args.robot, f"{path}:ik", args.samples, options.get(mode, cold))
                runs[mode].append(t)
                split = " ".join(f"{t.get(k, 0.0):9.3f}" for k in SPLIT)
                print(
                    f"{mode:>5} {t['total_seconds']:6.3f} {t['tested_code_seconds']:6.3f}"
                    f" {t['ikcheck_seconds']:6.3f} {t['ikcheck_fraction']:8.3f}"
                    f" {t['cpu']:6.3f}  {split}  {t.get('case_cache', '-')}"
                )
    for mode, rows in runs.items():
        numbers = [k for k, v in rows[0].items() if isinstance(v, (int, float))]
        med = {k: statistics.median(float(r.get(k, 0.0)) for r in rows) for k in numbers}
        print(
            f"median {mode}: total {med['total_seconds']:.3f} s,"
            f" tested {med['tested_code_seconds']:.3f} s,"
            f" ikcheck_fraction {med['ikcheck_fraction']:.3f}, cpu {med['cpu']:.3f} s"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
