"""Record, or compare with a record, the JSON that ikcheck's commands write.

A refactoring must not change results: run ``--write DIR`` before it and
``--compare DIR`` after; every file must be byte-identical. ``timing`` (wall
clock) is dropped from verify reports, and ``--no-cache`` keeps grade honest.
``confinement`` (which protections this machine put in force, added by issue 14 to
grade rows) is dropped too: it is the only field that run added.

    python benchmarks/snapshot_outputs.py --write /tmp/before
    python benchmarks/snapshot_outputs.py --compare /tmp/before
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
ROBOTS = sorted(p.stem for p in (ROOT / "configs").glob("*.yaml"))
IK_RUNS = [
    ("sample", ["--ik", "samples/puma560_ik.py:ik"]),
    ("buggy_atan", ["--ik", "samples/buggy_atan.py:ik"]),
    ("cmd", ["--ik-cmd", f"{sys.executable} samples/puma560_ik_cmd.py"]),
]


def _ikcheck(args: list[str]) -> str:
    """stdout of ``python -m ikcheck ARGS`` run from the repository root."""
    done = subprocess.run(
        [sys.executable, "-m", "ikcheck", *args], cwd=ROOT, capture_output=True, text=True
    )
    if done.returncode not in (0, 1):
        raise SystemExit(f"ikcheck {' '.join(args)} failed:\n{done.stderr}")
    return done.stdout


def _without_timing(text: str) -> str:
    """A verify/grade JSON document with every ``timing`` and ``confinement`` object
    removed, re-serialized."""

    def strip(obj):
        if isinstance(obj, dict):
            return {k: strip(v) for k, v in obj.items() if k not in ("timing", "confinement")}
        if isinstance(obj, list):
            return [strip(v) for v in obj]
        return obj

    return _dump(strip(json.loads(text)))


def _dump(obj) -> str:
    """One layout for every record, so that records compare content, not layout (solve's
    changed in issue 20 from one number per line to one line per solution)."""
    return json.dumps(obj, indent=1, sort_keys=True) + "\n"


def outputs() -> dict[str, str]:
    """Every recorded output, by file name."""
    out: dict[str, str] = {}
    for robot in ROBOTS:
        out[f"fk_{robot}.json"] = _ikcheck(["fk", robot, "--json", "-", *["10"] * 6])
    for robot in ("puma560", "puma560_mdh", "kuka_kr6", "abb_irb120", "abb_irb2400",
                  "stanford", "general6r"):
        text = _ikcheck(["solve", robot, "--poses", "samples/poses/puma560.yaml", "--json", "-"])
        out[f"solve_{robot}.json"] = _dump(json.loads(text))
    for name, ik in IK_RUNS:
        for seed in (0, 1, 2):
            text = _ikcheck(["verify", "puma560", *ik, "--seed", str(seed), "--json", "-"])
            out[f"verify_{name}_{seed}.json"] = _without_timing(text)
    with tempfile.TemporaryDirectory() as cache:
        text = _ikcheck(
            ["grade", "puma560", "samples", "--helper", "samples/puma560_ik.py",
             "--cache-dir", cache, "--json", "-"]
        )
    out["grade_samples.json"] = _without_timing(text)
    return out


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--write", type=Path, metavar="DIR")
    g.add_argument("--compare", type=Path, metavar="DIR")
    a = p.parse_args()
    got = outputs()
    if a.write:
        a.write.mkdir(parents=True, exist_ok=True)
        for name, text in got.items():
            (a.write / name).write_text(text)
        print(f"wrote {len(got)} files to {a.write}")
        return 0
    differ = [n for n, t in got.items() if (a.compare / n).read_text() != t]
    for n in differ:
        print(f"DIFFERS: {n}")
    print(f"{len(got) - len(differ)} of {len(got)} files byte-identical")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
