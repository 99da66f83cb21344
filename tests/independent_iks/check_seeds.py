#!/usr/bin/env python3
"""Run ikcheck verify on every independent IK of this folder, over many seeds.

    python tests/independent_iks/check_seeds.py [--seeds N] [--first-seed S] [--bugs]
                                                [--only NAME ...] [--strict] [--boundary-bugs]

Python targets go through the public API ``ikcheck.verify(robot, "file.py:ik",
seed=s)``; the --ik-cmd program and the roboticstoolbox wrapper (which needs
another interpreter, /work/rtb-venv) go through the CLI ``verify --json -``.
Prints one row per IK: the seeds passed, and for each failing kind the number
of seeds at which it failed. The IKs of ``BRANCHWISE`` decide the reach branch by
branch (at a pose exactly on the workspace boundary one shoulder may find its
merged elbow and the other not, which no pose's solution set is): they must FAIL
at every seed, and are marked so.  --bugs also runs every bug variant (make_ik(bug))
at seed 0 and prints which counters it trips and which kinds fail. --strict also runs
every IK with strict=True and checks that its strict failures are exactly its noted
cases (the notes counted, nothing else; a call with NaN slots is an invalid output
under strict, and such cases are left out of the comparison). --boundary-bugs also runs the defects of
tests/boundary_bugs/puma_special_cases.py (one wrong only at a double root) over the
seeds: each must fail at every seed.
"""
import argparse
import importlib.util
import json
import os
import subprocess
import sys
import tempfile
from concurrent.futures import ProcessPoolExecutor

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
RTB_PYTHON = os.environ.get("RTB_PYTHON", "/work/rtb-venv/bin/python")
BUGS = ["elbow_sign", "missing_flip", "atan", "unreachable", "duplicates", "inner_boundary"]
COUNTERS = ["wrong_solutions", "missing_configurations", "original_missing", "duplicates",
            "unreachable_with_solutions", "crashes", "timeouts", "invalid_outputs"]

# name: (robot, kind, what): kind "py" -> module file; "cmd" -> program; "rtb" -> module
# file run by the roboticstoolbox interpreter through the CLI
IKS = {
    "puma_unclamped": ("puma560", "py", "puma_unclamped.py"),
    "puma_clamped": ("puma560", "py", "puma_clamped.py"),
    "puma_distinct": ("puma560", "py", "puma_distinct.py"),
    "puma_per_config": ("puma560", "py", "puma_per_config.py"),
    "kuka_kr6": ("kuka_kr6", "py", "kuka_kr6.py"),
    "stanford": ("stanford", "py", "stanford.py"),
    "puma_cmd": ("puma560", "cmd", "puma_cmd.py"),
    "rtb_puma_ikine_a": ("puma560", "rtb", "rtb_puma_ikine_a.py"),
    "puma_per_shoulder": ("puma560", "py", "puma_per_shoulder.py"),
    "ur5_classic": ("ur5", "py", "ur_classic.py"),
    "ur3e_classic": ("ur3e", "py", "ur_classic.py"),
    "ur10e_classic": ("ur10e", "py", "ur_classic.py"),
    "ur5_vectorized": ("ur5", "py", "ur_vectorized.py"),
    "ur3e_vectorized": ("ur3e", "py", "ur_vectorized.py"),
    "ur10e_vectorized": ("ur10e", "py", "ur_vectorized.py"),
    "ur5_per_config": ("ur5", "py", "ur_per_config.py"),
    "ur3e_per_config": ("ur3e", "py", "ur_per_config.py"),
    "ur10e_per_config": ("ur10e", "py", "ur_per_config.py"),
    "ur5_eaik": ("ur5", "py", "ur_eaik.py"),
    "g16_ssik": ("general6r_16", "py", "g6r_ssik.py"),
}
#: The IKs above that must fail at every seed (see the docstring); the others must pass.
BRANCHWISE = {"rtb_puma_ikine_a", "puma_per_shoulder"}
#: The IKs above without make_ik(bug).
NO_BUGS = {"puma_per_shoulder"}
#: The IKs above whose bugs are not BUGS (their module's BUGS, None left out).
_UR_BUGS = BUGS + ["q6_threshold", "wrist_sign"]
IK_BUGS = {
    **{f"{r}_{s}": _UR_BUGS + (["q5_acos"] if s == "classic" else [])
       for r in ("ur5", "ur3e", "ur10e") for s in ("classic", "vectorized", "per_config")},
    "ur5_eaik": ["elbow_sign", "missing_flip", "atan", "unreachable", "duplicates"],
    "g16_ssik": ["elbow_sign", "missing_flip", "atan", "duplicates"],
}
#: Peer wrappers that are not correct IKs (they fail at singularities: README), run for
#: their figures; neither "must pass" nor "must fail".
PEERS = {"ur5_eaik"}
#: The IKs above that need an optional package (skipped without it).
NEEDS = {"ur5_eaik": "eaik", "g16_ssik": "ssik"}


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = ROOT + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    return env


def _cli(python, robot, args, seed):
    cmd = [python, "-m", "ikcheck", "verify", robot, *args, "--seed", str(seed), "--json", "-"]
    p = subprocess.run(cmd, capture_output=True, text=True, env=_env(), cwd=ROOT)
    if p.returncode not in (0, 1):
        raise RuntimeError(f"{' '.join(cmd)}: exit {p.returncode}: {p.stderr[-2000:]}")
    return json.loads(p.stdout)


BOUNDARY = os.path.join(ROOT, "tests", "boundary_bugs")
BOUNDARY_BUGS = ["flip_at_stretch", "elbow_at_cylinder", "shoulder_at_stretch"]


def run_boundary(job):
    """("boundary", seed, bug) -> summary dict for a defect of puma_special_cases."""
    _, seed, bug = job
    sys.path.insert(0, BOUNDARY)
    import ikcheck
    import puma_special_cases

    rep = ikcheck.verify("puma560", puma_special_cases.make_ik(bug), seed=seed)
    return {"name": "boundary", "seed": seed, "bug": bug, "passed": bool(rep["passed"]),
            "totals": {c: rep["totals"].get(c, 0) for c in COUNTERS}, "failed_kinds": []}


def run_strict(job):
    """(name, seed) -> whether verify(strict=True) fails exactly the noted cases."""
    name, seed = job
    import ikcheck

    robot, kind, what = IKS[name]
    rep = ikcheck.verify(robot, os.path.join(HERE, what) + ":ik", seed=seed, strict=True)
    noted = {n["case"] for n in rep["notes"]}
    failing = {f["case"] for f in rep["failures"]}
    # strict also makes a call with empty (NaN) slots an invalid output (docs/tested-ik.md):
    # such a case is judged on nothing else
    slots = {f["case"] for f in rep["failures"] if f["status"] == "invalid"
             and any("entirely NaN" in p for p in f["problems"])}
    return {"name": name, "seed": seed, "noted": len(noted), "slots": len(slots),
            "same": noted - slots == failing - slots}


def run_one(job):
    """(name, seed, bug) -> summary dict."""
    name, seed, bug = job
    if name == "boundary":
        return run_boundary(job)
    robot, kind, what = IKS[name]
    path = os.path.join(HERE, what)
    if kind == "cmd":
        args = ["--ik-cmd", f"{sys.executable} {path}" + (f" --bug {bug}" if bug else "")]
        rep = _cli(sys.executable, robot, args, seed)
    else:
        target = path
        if bug:
            fd, target = tempfile.mkstemp(suffix=".py", prefix=f"{name}_{bug}_")
            with os.fdopen(fd, "w") as f:
                f.write(f"import sys\nsys.path.insert(0, {HERE!r})\n"
                        f"from {what[:-3]} import make_ik\nik = make_ik({bug!r})\n")
        try:
            if kind == "rtb":
                rep = _cli(RTB_PYTHON, robot, ["--ik", f"{target}:ik"], seed)
            else:
                import ikcheck
                rep = ikcheck.verify(robot, f"{target}:ik", seed=seed)
        finally:
            if bug:
                os.unlink(target)
    kinds = rep["kinds"]
    items = kinds.items() if isinstance(kinds, dict) else [(k.get("kind"), k) for k in kinds]
    failed = sorted(k for k, v in items if isinstance(v, dict) and v.get("failures"))
    return {"name": name, "seed": seed, "bug": bug, "passed": bool(rep["passed"]),
            "totals": {c: rep["totals"].get(c, 0) for c in COUNTERS}, "failed_kinds": failed,
            "failing_cases": {k: v["failures"] for k, v in items
                              if isinstance(v, dict) and v.get("failures")}}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=50, help="how many seeds (default 50)")
    ap.add_argument("--first-seed", type=int, default=0, help="the first seed (default 0)")
    ap.add_argument("--bugs", action="store_true", help="also run every bug variant at seed 0")
    ap.add_argument("--bugs-every-seed", action="store_true",
                    help="run the bug variants at every seed (with --bugs), not seed 0 only")
    ap.add_argument("--only", nargs="*", help="IK names to run (default all)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--json", help="write every result to this file")
    ap.add_argument("--strict", action="store_true",
                    help="also check that strict=True fails exactly the noted cases")
    ap.add_argument("--boundary-bugs", action="store_true",
                    help="also run the boundary defects of tests/boundary_bugs at every seed")
    a = ap.parse_args()
    names = a.only or list(IKS)
    if not os.path.exists(RTB_PYTHON) and "rtb_puma_ikine_a" in names and not a.only:
        print(f"(skipping rtb_puma_ikine_a: no {RTB_PYTHON})")
        names.remove("rtb_puma_ikine_a")
    seeds = range(a.first_seed, a.first_seed + a.seeds)
    jobs = [(n, s, None) for n in names for s in seeds]
    for n in [n for n in names if n in NEEDS]:
        if importlib.util.find_spec(NEEDS[n]) is None:
            print(f"(skipping {n}: no {NEEDS[n]})")
            names.remove(n)
    if a.bugs:
        bug_seeds = seeds if a.bugs_every_seed else [0]
        jobs += [(n, s, b) for n in names if n not in NO_BUGS for b in IK_BUGS.get(n, BUGS)
                 for s in bug_seeds]
    if a.boundary_bugs:
        jobs += [("boundary", s, b) for b in BOUNDARY_BUGS for s in seeds]
    strict_jobs = [(n, s) for n in names
                   if IKS[n][1] == "py" and n not in BRANCHWISE and n not in PEERS
                   for s in seeds]
    with ProcessPoolExecutor(a.jobs) as ex:
        results = list(ex.map(run_one, jobs))
        stricts = list(ex.map(run_strict, strict_jobs)) if a.strict else []
    if a.json:
        with open(a.json, "w") as f:
            json.dump(results, f, indent=1)

    print(f"{'IK':<18} {'robot':<12} passed  failing kinds (seeds failing of {a.seeds}, "
          f"seeds {seeds.start}..{seeds.stop - 1})")
    for n in names:
        rs = [r for r in results if r["name"] == n and r["bug"] is None]
        ok = sum(r["passed"] for r in rs)
        kinds = {}
        for r in rs:
            for k in r["failed_kinds"]:
                kinds[k] = kinds.get(k, 0) + 1
        desc = ", ".join(f"{k}: {v}" for k, v in sorted(kinds.items())) or "-"
        must = ("  (must fail at every seed)" if n in BRANCHWISE else
                "  (peer: fails at singularities)" if n in PEERS else "")
        print(f"{n:<18} {IKS[n][0]:<12} {ok:>3}/{len(rs):<3} {desc}{must}")
    print()
    print(f"per seed (P pass, F fail; seed {seeds.start} first):")
    for n in names:
        rs = sorted((r for r in results if r["name"] == n and r["bug"] is None),
                    key=lambda r: r["seed"])
        print(f"  {n:<18} " + "".join("P" if r["passed"] else "F" for r in rs))
    if a.boundary_bugs:
        print()
        print("boundary defects (tests/boundary_bugs/puma_special_cases.py), per seed:")
        for b in BOUNDARY_BUGS:
            rs = sorted((r for r in results if r["name"] == "boundary" and r["bug"] == b),
                        key=lambda r: r["seed"])
            print(f"  {b:<20} " + "".join("P" if r["passed"] else "F" for r in rs))
    if a.strict:
        print()
        print("strict=True fails exactly the noted cases (S yes, X no), per seed:")
        for n in sorted({r["name"] for r in stricts}, key=names.index):
            rs = sorted((r for r in stricts if r["name"] == n), key=lambda r: r["seed"])
            noted = sum(r["noted"] for r in rs)
            slots = sum(r["slots"] for r in rs)
            print(f"  {n:<18} " + "".join("S" if r["same"] else "X" for r in rs)
                  + f"  ({noted} noted cases in all"
                  + (f"; {slots} invalid for their NaN slots" if slots else "") + ")")
    if a.bugs and a.bugs_every_seed:
        print()
        print(f"bug variants, per seed (P pass = a defect hidden, F fail; seed {seeds.start} "
              "first), and the counters at the first seed:")
        for n in names:
            for b in IK_BUGS.get(n, BUGS) if n not in NO_BUGS else []:
                rs = sorted((r for r in results if r["name"] == n and r["bug"] == b),
                            key=lambda r: r["seed"])
                cnt = ", ".join(f"{c} {v}" for c, v in rs[0]["totals"].items() if v)
                print(f"  {n:<18} {b:<15} " + "".join("P" if r["passed"] else "F" for r in rs)
                      + f"  {cnt or '-'}")
    elif a.bugs:
        print()
        print("bug variants, seed 0 (non-zero counters; failing kinds):")
        for n in names:
            for r in (r for r in results if r["name"] == n and r["bug"]):
                cnt = ", ".join(f"{c} {v}" for c, v in r["totals"].items() if v)
                print(f"  {n:<18} {r['bug']:<15} {'PASSED' if r['passed'] else 'FAILED'}  "
                      f"{cnt or '-'}; kinds: {', '.join(r['failed_kinds']) or '-'}")


if __name__ == "__main__":
    main()
