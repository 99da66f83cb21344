"""The counts and outputs the docs quote are those of a fresh run (benchmarks/doc_outputs.py).

A failure names the stale blocks: run ``python benchmarks/doc_outputs.py --write`` and
review the diff (a count that moved is a change of behaviour to explain, not only to copy).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _doc_outputs():
    spec = importlib.util.spec_from_file_location(
        "doc_outputs", ROOT / "benchmarks" / "doc_outputs.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_quoted_counts_match_a_fresh_run():
    doc_outputs = _doc_outputs()
    fresh = doc_outputs.fresh_blocks()
    assert doc_outputs.stale(fresh) == [], "run: python benchmarks/doc_outputs.py --write"


def test_normalize_masks_times_and_rounding_but_not_counts():
    normalize = _doc_outputs().normalize
    header = "┃ submission ┃ cases ┃ µs/call ┃  time ┃"
    run1 = f"{header}\n│ a          │   755 │     152 │ 2.0 s │\n 1. original  735  6.8e-16"
    run2 = f"{header}\n│ a          │   755 │      98 │ 0.4 s │\n 1. original  735  7.1e-16"
    assert normalize(run1) == normalize(run2)
    assert normalize(run1) != normalize(run1.replace("755", "745"))
    assert normalize(run1) != normalize(run1.replace(" 735 ", " 734 "))
