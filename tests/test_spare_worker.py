"""``verify(..., spare_worker=True)`` (``sandbox.spare``): a worker started for the next
``verify`` call, used only by the thread and process that started it, while alive and while
what it inherited is unchanged; the reports are the same with it or without; none is left
without asking, nor after exit."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
from pathlib import Path

import pytest

import ikcheck
from ikcheck.sandbox import spare
from ikcheck.sandbox.transport import worker_start
from ikcheck.verification.report import deterministic

ROOT = Path(__file__).parent.parent
SAMPLE = str(ROOT / "samples" / "puma560_ik.py")
DEFAULT = worker_start(False, True, 2048)


@pytest.fixture(autouse=True)
def no_spare_left():
    spare.discard()
    yield
    spare.discard()


def report_text(**options) -> str:
    report = ikcheck.verify("puma560", SAMPLE, samples=1, **options)
    return json.dumps(deterministic(report))


def waiting():
    """The spare waiting now (its transport), or None."""
    return None if spare._spare is None else spare._spare[0]


def test_no_spare_unless_asked():
    report_text()
    assert waiting() is None


def test_the_next_verify_takes_the_spare_and_reports_the_same():
    fresh = report_text()
    assert report_text(spare_worker=True) == fresh
    first = waiting()
    assert first is not None and first.prestarted_alive()
    process = first._early[0]
    assert report_text() == fresh  # taken (and closed with its run) by the next call
    assert waiting() is None
    assert process.poll() is not None and not os.path.exists(first.workdir)


def test_a_spare_of_other_settings_is_killed_and_the_run_starts_its_own():
    fresh = report_text()
    assert spare.start(worker_start(False, True, 1024))
    process = waiting()._early[0]
    assert report_text() == fresh  # memory_mb 2048: not the spare's
    assert process.poll() is not None


def test_a_spare_is_not_taken_by_another_thread():
    assert spare.start(DEFAULT)
    got = []
    thread = threading.Thread(target=lambda: got.append(spare.take()))
    thread.start()
    thread.join()
    assert got == [None] and waiting() is not None
    taken = spare.take()  # its own thread takes it
    assert taken is not None
    taken.close()


def test_a_spare_is_not_taken_once_its_environment_changed(monkeypatch):
    assert spare.start(DEFAULT)
    transport = waiting()
    monkeypatch.setenv("IKCHECK_TEST_SPARE", "changed")
    assert spare.take() is None
    assert not os.path.exists(transport.workdir)


def test_a_spare_that_died_is_not_taken():
    assert spare.start(DEFAULT)
    transport = waiting()
    transport._early[0].kill()
    assert spare.take() is None


def test_a_spare_is_killed_at_exit(tmp_path):
    code = (
        "import ikcheck, sys\n"
        "from ikcheck.sandbox import spare\n"
        f"ikcheck.verify('puma560', {SAMPLE!r}, samples=1, spare_worker=True)\n"
        "print(spare._spare[0]._early[0].pid)\n"
    )
    env = {**os.environ, "TMPDIR": str(tmp_path)}
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                          text=True, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr
    pid = int(done.stdout.split()[-1])
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)
    assert not list(tmp_path.glob("ikcheck-target-*"))


def test_a_call_refused_by_its_checks_leaves_the_spare_to_the_next():
    assert spare.start(DEFAULT)
    transport = waiting()
    with pytest.raises(ikcheck.IkcheckError):
        ikcheck.verify("puma560", SAMPLE, samples=0)
    assert waiting() is transport and transport.prestarted_alive()
