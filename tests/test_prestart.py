"""A worker started ahead of its run (``sandbox.prestart``; ``ikcheck verify --ik`` starts
it before ikcheck's own imports): the same worker, the same outcomes, the same reports,
and one that does not fit its run, or is never claimed, is killed."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

import ikcheck
from ikcheck.__main__ import wants_worker
from ikcheck.sandbox import prestart
from ikcheck.sandbox.target import TargetLoadError, TargetSession
from ikcheck.sandbox.transport import Transport, worker_start
from ikcheck.verification.report import deterministic

HERE = Path(__file__).parent
ROOT = HERE.parent
SAMPLE = str(ROOT / "samples" / "puma560_ik.py")
HOSTILE = HERE / "hostile"
DEFAULT = worker_start(False, True, 2048)


def early(start=DEFAULT, *, home: bool = False) -> Transport:
    transport = Transport(home=home)
    transport.prestart(start)
    return transport


def outcomes_of(spec, poses, prestarted=None, **options):
    robot = ikcheck.load_robot("puma560")
    with TargetSession(spec, robot, prestarted=prestarted, **options) as session:
        run = session.run(poses)
    return [(o.status, o.message, None if o.solutions is None else o.solutions.tobytes())
            for o in run.outcomes]  # fmt: skip


@pytest.mark.parametrize(
    "argv, wanted",
    [
        (["verify", "puma560", "--ik", "ik.py"], True),
        (["verify", "puma560", "--ik=ik.py", "--samples", "3", "--json", "-"], True),
        (["verify", "puma560", "--ik", "ik.py", "--confine"], False),
        (["verify", "puma560", "--ik", "ik.py", "--memory-mb=512"], False),
        (["verify", "puma560", "--ik-cmd", "prog"], False),
        (["verify", "puma560", "--ik", "ik.py", "--help"], False),
        (["verify", "puma560"], False),
        (["grade", "puma560", "folder"], False),
        ([], False),
    ],
)
def test_which_command_lines_start_the_worker_first(argv, wanted):
    assert wants_worker(argv) is wanted


def test_the_cli_defaults_are_the_settings_it_starts_with():
    from ikcheck.verification.options import VerifyOptions

    o = VerifyOptions()
    assert worker_start(o.confine, o.no_network, o.memory_mb) == DEFAULT


def test_a_prestarted_worker_serves_the_run_and_its_load_time_counts_from_its_init():
    transport = early()
    process = transport._early[0]
    robot = ikcheck.load_robot("puma560")
    asked = time.monotonic()  # the time it waited for ikcheck is not its load time
    with TargetSession(SAMPLE, robot, prestarted=transport, load_timeout=7.0) as session:
        assert session._runner.transport.process is process
        assert session._runner.protocol.load_deadline >= asked + 7.0
        session.wait_loaded()
    assert process.poll() is not None  # killed with the session
    assert not os.path.exists(transport.workdir)


@pytest.mark.parametrize(
    "start", [worker_start(False, True, 1024), worker_start(False, False, 2048)]
)
def test_a_prestarted_worker_with_other_settings_is_killed_and_a_fresh_one_runs(start):
    transport = early(start)
    process = transport._early[0]
    robot = ikcheck.load_robot("puma560")
    with TargetSession(SAMPLE, robot, prestarted=transport) as session:
        assert session._runner.transport.process is not process
        assert process.poll() is not None
        session.wait_loaded()


def test_a_prestarted_worker_for_another_home_or_a_command_is_not_used():
    robot = ikcheck.load_robot("puma560")
    confined = early(worker_start(True, True, 2048), home=True)
    with TargetSession(SAMPLE, robot, prestarted=confined) as session:
        assert session._runner.transport is not confined
    assert not os.path.exists(confined.workdir)
    from ikcheck.sandbox.target import Command

    other = early()
    with TargetSession(Command(f"{sys.executable} samples/puma560_ik_cmd.py"), robot,
                       prestarted=other) as session:  # fmt: skip
        assert session._runner.transport is not other
    assert not os.path.exists(other.workdir)


def test_a_spec_naming_nothing_closes_the_prestarted_worker():
    transport = early()
    process = transport._early[0]
    with pytest.raises(TargetLoadError, match="no such file"):
        TargetSession("no_such_file.py:ik", ikcheck.load_robot("puma560"), prestarted=transport)
    assert process.poll() is not None and not os.path.exists(transport.workdir)


@pytest.mark.parametrize("name", ["raises", "calls_os_exit", "segfaults", "returns_string"])
def test_hostile_calls_give_the_same_outcomes_prestarted(name):
    from test_target import indexed_poses

    poses = indexed_poses(6)
    spec = f"{HOSTILE / name}.py:ik"
    assert outcomes_of(spec, poses, early()) == outcomes_of(spec, poses)


def test_a_hang_is_the_same_timeout_prestarted():
    from test_target import indexed_poses

    poses = indexed_poses(3)
    spec = f"{HOSTILE / 'sleeps'}.py:ik"
    fresh = outcomes_of(spec, poses, timeout=0.5)
    assert outcomes_of(spec, poses, early(), timeout=0.5) == fresh
    assert [s for s, _, _ in fresh] == ["ok", "timeout", "ok"]


def test_load_errors_are_the_same_prestarted(tmp_path):
    robot = ikcheck.load_robot("puma560")
    (tmp_path / "broken.py").write_text("def ik(T):\n    return [\n")
    (tmp_path / "exits.py").write_text("import os\nos._exit(3)\n")
    (tmp_path / "slow.py").write_text("import time\ntime.sleep(30)\n")
    for name, options in (("broken", {}), ("exits", {}), ("slow", {"load_timeout": 1.0})):
        messages = []
        for prestarted in (None, early()):
            with TargetSession(f"{tmp_path / name}.py:ik", robot, prestarted=prestarted,
                               **options) as session:  # fmt: skip
                with pytest.raises(TargetLoadError) as info:
                    session.wait_loaded()
            messages.append(str(info.value))
        assert messages[0] == messages[1], name


def test_the_report_is_the_same_prestarted():
    robot = ikcheck.load_robot("puma560")
    fresh = ikcheck.verify(robot, SAMPLE, samples=1)
    again = ikcheck.verify(robot, SAMPLE, samples=1, prestarted=early())
    assert json.dumps(deterministic(again)) == json.dumps(deterministic(fresh))


def test_verify_closes_a_prestarted_worker_on_bad_options():
    transport = early()
    with pytest.raises(ikcheck.IkcheckError):
        ikcheck.verify("puma560", SAMPLE, samples=0, prestarted=transport)
    assert not os.path.exists(transport.workdir)


def test_prestart_claim_and_discard():
    prestart.start(confine=False, no_network=True, memory_mb=2048)
    first = prestart.claim()
    assert first is not None and prestart.claim() is None
    first.close()
    prestart.start(confine=False, no_network=True, memory_mb=2048)
    pending = prestart._pending
    prestart.discard()
    assert prestart.claim() is None and not os.path.exists(pending.workdir)


def _command(args, tmp_path):
    env = {**os.environ, "TMPDIR": str(tmp_path)}
    return subprocess.run([sys.executable, "-m", "ikcheck", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=300)  # fmt: skip


def test_the_command_line_report_is_the_same_with_its_early_worker(invoke, tmp_path):
    args = ["verify", "puma560", "--ik", SAMPLE, "--samples", "1", "--json", "-"]
    done = _command(args, tmp_path)  # python -m ikcheck: the worker starts first
    inside = invoke(*args)  # click in this process: no early worker
    assert done.returncode == inside.exit_code == 0, done.stderr
    assert json.loads(done.stdout) == json.loads(inside.stdout)
    assert not list(tmp_path.glob("ikcheck-target-*"))  # its folder removed


def test_an_early_worker_never_claimed_is_gone_at_exit(tmp_path):
    done = _command(["verify", "no_such_robot", "--ik", SAMPLE], tmp_path)
    assert done.returncode == 2 and done.stderr.startswith("Error:")
    assert "Traceback" not in done.stderr
    assert not list(tmp_path.glob("ikcheck-target-*"))
