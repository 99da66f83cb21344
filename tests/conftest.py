"""Fixtures shared by the test modules. Append new fixtures; keep each one small."""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile
import textwrap
from pathlib import Path

import pytest
from click.testing import CliRunner
from helpers import PUMA_MM_DEG

from ikcheck.cli import main

#: verify's case cache (``IKCHECK_CACHE_DIR``) during the tests: a folder of this session,
#: for every test and every process a test starts, never the user's ~/.cache/ikcheck
#: (``tests/test_case_cache.py`` checks it).
TEST_CACHE_DIR = tempfile.mkdtemp(prefix="ikcheck-test-cache-")
os.environ["IKCHECK_CACHE_DIR"] = TEST_CACHE_DIR
atexit.register(shutil.rmtree, TEST_CACHE_DIR, ignore_errors=True)

try:
    from hypothesis import settings
except ImportError:  # hypothesis is a test extra; the modules that need it skip without it
    settings = None
if settings is not None:
    # "ci" (the default, as the README's test command and .ci/run run it): derandomized,
    # the same examples every run, so a landing never fails on an example no earlier run
    # tried; "dev" (HYPOTHESIS_PROFILE=dev): random examples, which keep finding new ones.
    # No deadline: a loaded 2-core machine is slow.
    settings.register_profile("ci", derandomize=True, deadline=None, print_blob=True)
    settings.register_profile("dev", deadline=None)
    settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture
def runner() -> CliRunner:
    """A click runner keeping stdout and stderr apart (``result.stdout``, ``result.stderr``)."""
    try:
        return CliRunner(mix_stderr=False)  # click < 8.2
    except TypeError:
        return CliRunner()  # click >= 8.2 always keeps them apart


@pytest.fixture
def invoke(runner):
    """``invoke("fk", "puma560", "0", ...)`` runs ``ikcheck`` and returns the click Result."""

    def run(*args: str, **kwargs):
        return runner.invoke(main, list(args), **kwargs)

    return run


@pytest.fixture
def robot_file(tmp_path):
    """``robot_file(text, name="robot.yaml")`` writes a robot file (dedented), returns its path."""

    def write(text: str | bytes, name: str = "robot.yaml") -> Path:
        path = tmp_path / name
        if isinstance(text, bytes):
            path.write_bytes(text)
        else:
            path.write_text(textwrap.dedent(text), encoding="utf-8")
        return path

    return write


@pytest.fixture(scope="session")
def puma_mm_path(tmp_path_factory) -> Path:
    """The PUMA 560 geometry in mm and degrees, with a base offset (units scaled in two places)."""
    path = tmp_path_factory.mktemp("robots") / "puma_mm.yaml"
    path.write_text(PUMA_MM_DEG, encoding="utf-8")
    return path
