"""Two snapshot records that may differ only in the last bits of floats: check it.

    python benchmarks/snapshot_values.py BEFORE_DIR AFTER_DIR

For a change allowed to move floats' last bits (FK without BLAS; see docs/benchmarks.md),
``snapshot_outputs.py --compare`` reports files that differ; this says how. Both
directories are ``snapshot_outputs.py --write`` records. Per file: identical bytes, or
the same JSON apart from floats, with the largest float difference (absolute, and
relative to the larger magnitude), or every other difference (a verdict, a count, a
name, a string, a key, a length), which fails the check. Exit status 1 on any
difference other than floats.

One kind of count is floats in disguise: verify's ``error_histogram`` counts the
solutions' pose errors in half-decade bins from 1e-16, so errors at the rounding level
(~1e-16 x size) move between its lowest bins with any last bit. Moves among the bins
below ``ROUNDING_BINS_TOP`` (the same total) are listed apart and do not fail.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

#: An ``error_histogram`` count may move between bins whose upper edge is at most 1e-14
#: (m or rad): bin 0 is below 1e-16, bin i ends at 10^(-16 + i/2).
ROUNDING_BINS_TOP = 4


def histogram_moves(a, b, path: str = "") -> list[str]:
    """Paths of ``error_histogram`` lists whose counts moved only among the rounding bins
    (same length, same total, same counts from ``ROUNDING_BINS_TOP`` on)."""
    found = []
    if isinstance(a, dict) and isinstance(b, dict):
        for k in a.keys() & b.keys():
            if k == "error_histogram" and isinstance(a[k], dict) and isinstance(b[k], dict):
                for name in ("translation", "rotation"):
                    x, y = a[k].get(name), b[k].get(name)
                    if not (isinstance(x, list) and isinstance(y, list) and x != y):
                        continue
                    top = ROUNDING_BINS_TOP + 1
                    if len(x) == len(y) and sum(x) == sum(y) and x[top:] == y[top:]:
                        found.append(f"{path}.{k}.{name}")
            else:
                found += histogram_moves(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list) and isinstance(b, list):
        for i, (x, y) in enumerate(zip(a, b)):
            found += histogram_moves(x, y, f"{path}[{i}]")
    return found


def differences(a, b, path: str = "") -> tuple[list[str], float, float]:
    """``(other differences, largest absolute float difference, largest relative one)``."""
    if isinstance(a, float) and isinstance(b, float):
        if a == b or (a != a and b != b):
            return [], 0.0, 0.0
        d = abs(a - b)
        return [], d, d / max(abs(a), abs(b))
    if type(a) is not type(b):
        return [f"{path}: {a!r} -> {b!r}"], 0.0, 0.0
    if isinstance(a, dict):
        if a.keys() != b.keys():
            return [f"{path}: keys {sorted(a.keys() ^ b.keys())}"], 0.0, 0.0
        parts = [differences(a[k], b[k], f"{path}.{k}") for k in a]
    elif isinstance(a, list):
        if len(a) != len(b):
            return [f"{path}: length {len(a)} -> {len(b)}"], 0.0, 0.0
        parts = [differences(x, y, f"{path}[{i}]") for i, (x, y) in enumerate(zip(a, b))]
    else:
        return ([] if a == b else [f"{path}: {a!r} -> {b!r}"]), 0.0, 0.0
    other = [line for p in parts for line in p[0]]
    return other, max((p[1] for p in parts), default=0.0), max((p[2] for p in parts), default=0.0)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("before", type=Path)
    p.add_argument("after", type=Path)
    a = p.parse_args()
    names = sorted(f.name for f in a.before.glob("*.json"))
    if names != sorted(f.name for f in a.after.glob("*.json")):
        print("the two records hold different files")
        return 1
    failed = False
    for name in names:
        x, y = (a.before / name).read_text(), (a.after / name).read_text()
        if x == y:
            print(f"{name:32} identical")
            continue
        before, after = json.loads(x), json.loads(y)
        other, d_abs, d_rel = differences(before, after)
        moved = histogram_moves(before, after)
        other = [line for line in other if not line.startswith(tuple(f"{m}[" for m in moved))]
        note = f"; rounding-level error_histogram bins moved: {', '.join(moved)}" if moved else ""
        if other:
            failed = True
            print(f"{name:32} DIFFERS beyond floats ({len(other)}):")
            for line in other[:20]:
                print(f"    {line}")
        else:
            print(f"{name:32} floats only: max abs {d_abs:.1e}, max rel {d_rel:.1e}{note}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
