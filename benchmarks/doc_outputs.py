"""Write, or check, the command outputs and counts that the docs quote, from a fresh run.

The docs hold generated blocks between two comments, ``<!-- doc_outputs: NAME -->`` and
``<!-- /doc_outputs -->``; this script runs the commands that give them (``BLOCKS``) and
writes their text there, so a quoted count is always that of the current code:

    python benchmarks/doc_outputs.py --write     # after a change that moves the numbers
    python benchmarks/doc_outputs.py --check     # exit 1 naming each stale block

``tests/test_docs.py`` runs ``--check``'s comparison. What differs between runs or
machines and says nothing about the result is masked before comparing (``normalize``): FK
errors at rounding level (``1.2e-16``), the per-call and run times, the confinement that
this kernel gives. Every count (cases, failures, scores) must match exactly. The number of
rows a tested IK returned is not quoted: at a double root a correct IK returns the merged
configuration once or twice as its own arithmetic rounds, which changes with the BLAS kernel
(samples/ur5/ur5_ik.py: 5249 rows under OpenBLAS's Prescott kernel, 5248 under Haswell).
The commands run from the repository root with ``COLUMNS=110`` and no colour, as shown.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: The files that hold generated blocks.
DOCS = (
    "README.md",
    "samples/README.md",
    "docs/json.md",
    "docs/robot-file.md",
    "docs/commands.md",
    "docs/grade.md",
)
#: Terminal of the runs: rich tables at a fixed width, no colour codes.
ENV = {**os.environ, "COLUMNS": "110", "NO_COLOR": "1", "TERM": "dumb"}
#: One generated block: ``<!-- doc_outputs: NAME -->``, its text, ``<!-- /doc_outputs -->``.
BLOCK = re.compile(r"(<!-- doc_outputs: ([\w-]+) -->\n)(.*?)(<!-- /doc_outputs -->)", re.S)

# The commands (run from ROOT; the grade caches go to a temporary folder).
VERIFY = ("verify", "puma560", "--ik", "samples/puma560_ik.py")
GRADE_PUMA = ("grade", "puma560", "samples", "--helper", "samples/puma560_ik.py")
GRADE_UR5 = ("grade", "ur5", "samples/ur5", "--helper", "samples/ur5/ur5_ik.py")
#: The README's example of each command that runs no tested code, shown whole.
EXAMPLES = {
    "robots-table": ("robots",),
    "readme-fk": ("fk", "puma560", "0", "-45", "-90", "0", "30", "0"),
    "readme-solve": ("solve", "puma560", "--xyz", "0.5", "0.2", "0.1", "--rpy", "180", "0", "0"),
    "readme-dh": ("dh", "tests/urdf/ur5.urdf", "--deg"),
}
#: The class of tests/test_score.py: the correct sample, every sample bug, and
#: tests/class_folder (do nothing, a constant answer, always hangs), in one folder.
GRADE_CLASS = ("grade", "puma560", "class", "--helper", "samples/puma560_ik.py", "--timeout", "0.5")
CLASS_FILES = ("samples/puma560_ik.py", "samples/buggy_*.py", "tests/class_folder/*.py")
#: The report shown as docs/json.md's example of verify's JSON.
JSON_EXAMPLE = "buggy_elbow_sign"


def ikcheck(*args: str) -> str:
    """stdout of ``python -m ikcheck ARGS`` (exit status 0 or 1: a failed verify is a result)."""
    done = subprocess.run(
        [sys.executable, "-m", "ikcheck", *args], cwd=ROOT, env=ENV, capture_output=True, text=True
    )
    if done.returncode not in (0, 1):
        raise SystemExit(f"ikcheck {' '.join(args)}: exit {done.returncode}\n{done.stderr}")
    return done.stdout


def console(command: tuple[str, ...], text: str) -> str:
    """A fenced block: ``$ ikcheck COMMAND`` and its output, without the lines of times."""
    lines = [ln.rstrip() for ln in text.splitlines() if not ln.startswith(("per call:", "time:"))]
    return "```\n$ ikcheck " + " ".join(command) + "\n" + "\n".join(lines) + "\n```\n"


def verify_excerpt(text: str) -> str:
    """verify's output up to its checks table, then ``...`` and the coverage line."""
    lines = text.splitlines()
    end = next(i for i, ln in enumerate(lines) if ln.strip() == "Cases by kind")
    coverage = next(ln for ln in lines if ln.startswith("Coverage:"))
    return "\n".join([*lines[:end], "...", coverage])


def counts_table(rows: list[dict]) -> str:
    """One Markdown row per graded submission: its verdict and counts."""
    out = [
        "| submission | passed | score | cases | what verify reports | quadrants with failures |",
        "|---|---|---:|---:|---|---:|",
    ]
    for r in rows:
        t = r["totals"]
        failing = sum(q["failures"] > 0 for q in r["quadrants"])
        out.append(
            f"| `{r['submission']}` | {'yes' if r['passed'] else 'no'} | {r['score']:.1f}"
            f" | {t['cases']} | {r['reason'] or 'all counters 0'}"
            f" | {failing}/{len(r['quadrants'])} |"
        )
    return "\n".join(out) + "\n"


def class_table(rows: list[dict]) -> str:
    """One Markdown row per submission of the class: verdict, score, its two largest
    deductions."""
    out = [
        "| submission | passed | score | where the points went (the largest deductions) |",
        "|---|---|---:|---|",
    ]
    for r in rows:
        reason = r["reason"]
        if "error" not in r and len(r["score_detail"]["deductions"]) > 2:
            reason = "; -".join(reason.split("; -")[:2]) + "; ..."
        out.append(
            f"| `{r['submission']}` | {'yes' if r['passed'] else 'no'} | {r['score']:.2f}"
            f" | {reason} |"
        )
    return "\n".join(out) + "\n"


def _class_folder(tmp: Path) -> Path:
    folder = tmp / "class"
    folder.mkdir()
    for pattern in CLASS_FILES:
        for path in sorted(ROOT.glob(pattern)):
            shutil.copy(path, folder / path.name)
    return folder


def json_example(report: dict) -> str:
    """docs/json.md's example: the keys every consumer may rely on, from a real report."""
    totals = list(report["totals"].items())
    pairs = [
        ", ".join(f'"{k}": {v}' for k, v in totals[i : i + 2]) for i in range(0, len(totals), 2)
    ]
    tol = report["tolerances"]
    return (
        "```json\n{\n"
        f'  "robot": {json.dumps(report["robot"])},\n'
        f'  "passed": {json.dumps(report["passed"])},\n'
        f'  "seed": {report["seed"]},\n'
        f'  "tolerances": {{"translation": {tol["translation"]}, "rotation": {tol["rotation"]}}},\n'
        '  "totals": {\n    ' + ",\n    ".join(pairs) + "\n  },\n"
        f'  "max_translation_error": {report["max_translation_error"]:.1e},\n'
        f'  "max_rotation_error": {report["max_rotation_error"]:.1e},\n'
        f'  "quadrants": [{json.dumps(report["quadrants"][0])}, ...]\n'
        "}\n```\n"
    )


def fresh_blocks() -> dict[str, str]:
    """Every generated block's text, from fresh runs of the commands above."""
    with tempfile.TemporaryDirectory() as tmp:
        grades = {}
        for name, command in (("puma560", GRADE_PUMA), ("ur5", GRADE_UR5)):
            path = Path(tmp) / f"{name}.json"
            cache = ("--cache-dir", str(Path(tmp) / f"cache_{name}"))
            table = ikcheck(*command, *cache, "--json", str(path))
            grades[name] = (table, json.loads(path.read_text(encoding="utf-8")))
        verify_text = ikcheck(*VERIFY)
        folder = _class_folder(Path(tmp))
        path = Path(tmp) / "class.json"
        ikcheck(*GRADE_CLASS[:2], str(folder), *GRADE_CLASS[3:], "--no-cache", "--json", str(path))
        klass = json.loads(path.read_text(encoding="utf-8"))
    puma_table, puma = grades["puma560"]
    example = next(r for r in puma if r["submission"] == JSON_EXAMPLE)
    return {
        **{name: console(command, ikcheck(*command)) for name, command in EXAMPLES.items()},
        "readme-verify": console(VERIFY, verify_excerpt(verify_text)),
        "commands-grade": console(GRADE_PUMA, puma_table),
        "samples-puma560": counts_table(puma),
        "samples-ur5": counts_table(grades["ur5"][1]),
        "json-verify": json_example(example),
        "grade-class": class_table(klass),
    }


def normalize(text: str) -> str:
    """``text`` without what differs between runs and machines (module docstring)."""
    text = re.sub(r"\d\.\de[-+]\d\d", "x.xe-xx", text)  # FK errors, rounding level
    lines = []
    timed: list[int] = []  # the columns of times in a rich table, from its header
    for line in text.splitlines():
        if line.startswith("confinement:"):
            continue
        if line.startswith("┃"):
            heads = [c.strip() for c in line.split("┃")]
            timed = [i for i, h in enumerate(heads) if h in ("µs/call", "time", "confined")]
        elif line.startswith("│") and timed:
            cells = line.split("│")
            line = "│".join("~" if i in timed and c.strip() else c for i, c in enumerate(cells))
        lines.append(line)
    return "\n".join(lines)


def doc_blocks() -> dict[str, tuple[str, str]]:
    """Every generated block in the docs: name -> (file, text)."""
    found = {}
    for doc in DOCS:
        for m in BLOCK.finditer((ROOT / doc).read_text(encoding="utf-8")):
            found[m.group(2)] = (doc, m.group(3))
    return found


def stale(fresh: dict[str, str]) -> list[str]:
    """``FILE: NAME`` of each block that differs from ``fresh`` (or is missing)."""
    docs = doc_blocks()
    out = [f"(no block): {name}" for name in fresh if name not in docs]
    for name, (doc, text) in docs.items():
        if name not in fresh or normalize(text) != normalize(fresh[name]):
            out.append(f"{doc}: {name}")
    return out


def write(fresh: dict[str, str]) -> None:
    """Replace every generated block's text in the docs by ``fresh``."""
    for doc in DOCS:
        path = ROOT / doc
        old = path.read_text(encoding="utf-8")
        new = BLOCK.sub(lambda m: m.group(1) + fresh[m.group(2)] + m.group(4), old)
        if new != old:
            path.write_text(new, encoding="utf-8")
            print(f"wrote {doc}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument("--write", action="store_true", help="update the blocks in the docs")
    mode.add_argument("--check", action="store_true", help="exit 1 if a block is stale")
    args = parser.parse_args()
    fresh = fresh_blocks()
    if args.write:
        write(fresh)
        return 0
    problems = stale(fresh)
    for p in problems:
        print(f"stale: {p}")
    return 1 if problems else 0


if __name__ == "__main__":
    raise SystemExit(main())
