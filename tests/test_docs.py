"""The docs say what the program does: quoted counts, commands, modules, robot classes.

The counts and outputs the docs quote are those of a fresh run (benchmarks/doc_outputs.py):
a failure names the stale blocks; run ``python benchmarks/doc_outputs.py --write`` and review
the diff (a count that moved is a change of behaviour to explain, not only to copy).
"""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest
from click.testing import CliRunner

from ikcheck.cli import main
from ikcheck.solver.geometry import IkClass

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


def test_every_command_is_in_the_commands_table():
    text = (ROOT / "docs" / "commands.md").read_text(encoding="utf-8")
    table = text[: text.index("\n\n", text.index("| command |"))]
    listed = set(re.findall(r"^\| `ikcheck (\w+)", table, re.M))
    assert listed == set(main.list_commands(None))


@pytest.mark.parametrize("kind", [k for k in IkClass if k is not IkClass.UNSUPPORTED])
def test_help_names_every_robot_class(kind):
    """``ikcheck --help`` and docs/robot-file.md name each class the reference IK covers."""
    help_text = " ".join(CliRunner().invoke(main, ["--help"]).output.split())
    robot_file = " ".join((ROOT / "docs" / "robot-file.md").read_text(encoding="utf-8").split())
    name = {"three parallel axes": "UR family"}.get(kind.value, kind.value)
    assert name in help_text
    assert name in robot_file


def test_architecture_names_every_module():
    """docs/architecture.md's table names each module of each package (add a new one there)."""
    text = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    rows = {
        m.group(1): m.group(2) for m in re.finditer(r"^\| `?([\w ]+?)/?`? \| (.*) \|$", text, re.M)
    }
    package = ROOT / "ikcheck"
    missing = []
    for path in sorted(package.rglob("*.py")):
        if path.name == "__init__.py":
            continue
        folder = path.parent.name if path.parent != package else "top level"
        if f"`{path.name}`" not in rows.get(folder, ""):
            missing.append(str(path.relative_to(ROOT)))
    assert missing == []
