"""The installed package: console script, bundled robots found, every command has help."""

import subprocess
import sys

import pytest
from click.testing import CliRunner

from ikcheck.cli import main


def test_bundled_robots_found_outside_the_source_tree(tmp_path):
    # From another folder the import resolves to the installed package (editable or not).
    code = "import ikcheck; print(sorted(ikcheck.bundled_robots()))"
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=True
    ).stdout
    assert "puma560" in out


def test_default_rubric_found_outside_the_source_tree(tmp_path):
    # package data of ikcheck.grading: a non-editable install must carry it
    code = "from ikcheck.grading.rubric import default_rubric as d; print(d().short())"
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=True
    ).stdout
    assert out.startswith("ikcheck default (sha256 ")


def test_module_entry_point_runs():
    out = subprocess.run(
        [sys.executable, "-m", "ikcheck", "--version"], capture_output=True, text=True, check=True
    ).stdout
    assert out.startswith("ikcheck, version")


@pytest.mark.parametrize("command", sorted(main.commands))
def test_every_command_has_help(command):
    result = CliRunner().invoke(main, [command, "--help"], catch_exceptions=False)
    assert result.exit_code == 0
    assert "Usage:" in result.output
    assert len(main.commands[command].help or "") > 20
