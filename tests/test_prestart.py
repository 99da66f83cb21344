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


# ---- the load sent ahead (prestart.load_early) ----------------------------------------
def init_of(spec: str, robot) -> bytes:
    """The INIT a session of ``spec`` on ``robot`` sends (unconfined)."""
    from ikcheck.sandbox import worker
    from ikcheck.sandbox.specs import robot_dict_of, spec_from_string

    return worker.init_body(spec_from_string(spec), *robot_dict_of(robot), None)


def test_an_early_init_loads_the_worker_the_run_then_uses():
    from test_target import indexed_poses

    robot = ikcheck.load_robot("puma560")
    poses = indexed_poses(4)
    transport = early()
    process = transport._early[0]
    before = time.monotonic()
    assert transport.send_init(DEFAULT, init_of(SAMPLE, robot))
    after = time.monotonic()
    assert not transport.send_init(DEFAULT, init_of(SAMPLE, robot))  # once only
    with TargetSession(SAMPLE, robot, prestarted=transport, load_timeout=7.0) as session:
        assert session._runner.transport.process is process
        # its load time counts from the INIT sent ahead, not from the session's start
        assert before + 7.0 <= session._runner.protocol.load_deadline <= after + 7.0
        run = session.run(poses)
    got = [(o.status, o.solutions.tobytes()) for o in run.outcomes]
    assert got == [(s, q) for s, _, q in outcomes_of(SAMPLE, poses)]
    assert process.poll() is not None


@pytest.mark.parametrize("other", ["target", "robot"])
def test_an_early_loaded_worker_is_killed_when_the_run_wants_another_init(other):
    """A worker loading something else than its run's INIT is never used: a fresh one runs
    (the same outcomes as without any early worker)."""
    from test_target import indexed_poses

    puma = ikcheck.load_robot("puma560")
    spec = f"{HOSTILE / 'raises'}.py:ik"
    transport = early()
    process = transport._early[0]
    sent = init_of(SAMPLE, puma) if other == "target" else init_of(spec, ikcheck.load_robot("ur5"))
    assert transport.send_init(DEFAULT, sent)
    poses = indexed_poses(4)
    with TargetSession(spec, puma, prestarted=transport) as session:
        assert session._runner.transport.process is not process
        assert process.poll() is not None
        run = session.run(poses)
    got = [(o.status, o.message) for o in run.outcomes]
    assert got == [(s, m) for s, m, _ in outcomes_of(spec, poses)]


def test_no_early_init_for_a_worker_started_with_other_settings():
    transport = early(worker_start(False, True, 1024))
    assert not transport.send_init(DEFAULT, init_of(SAMPLE, ikcheck.load_robot("puma560")))
    transport.close()


def test_an_init_the_pipe_cannot_take_at_once_is_not_sent_early():
    """``send_init`` never blocks (the load timeout is not running yet): an INIT larger than
    the pipe takes kills that worker, and the run starts its own."""
    transport = early()
    process = transport._early[0]
    assert not transport.send_init(DEFAULT, b"x" * (8 << 20))
    assert process.poll() is not None and transport._early is None
    with TargetSession(SAMPLE, ikcheck.load_robot("puma560"), prestarted=transport) as session:
        session.wait_loaded()


def test_a_load_timeout_is_the_same_with_an_early_init(tmp_path):
    robot = ikcheck.load_robot("puma560")
    (tmp_path / "slow.py").write_text("import time\ntime.sleep(30)\n")
    spec = f"{tmp_path / 'slow'}.py:ik"
    messages = []
    for ahead in (False, True):
        transport = early()
        if ahead:
            assert transport.send_init(DEFAULT, init_of(spec, robot))
        with TargetSession(spec, robot, prestarted=transport, load_timeout=1.0) as session:
            with pytest.raises(TargetLoadError) as info:
                session.wait_loaded()
        assert info.value.timed_out
        messages.append(str(info.value))
    assert messages[0] == messages[1]


@pytest.fixture
def pending_worker():
    """A worker pending in ``prestart`` (as ``python -m ikcheck verify --ik`` starts it)."""
    prestart.start(confine=False, no_network=True, memory_mb=2048)
    yield prestart._pending
    prestart.discard()


@pytest.mark.parametrize(
    "names, spec",
    [
        ({"confine": True}, SAMPLE),  # a confined worker gets its plan with its INIT
        ({"samples": 0}, SAMPLE),  # an option out of range
        ({}, "no_such_file.py:ik"),  # a target naming nothing
    ],
)
def test_load_early_sends_nothing_unless_the_run_is_sure_to_use_it(pending_worker, names, spec):
    assert not prestart.load_early(ikcheck.load_robot("puma560"), spec, names)
    assert pending_worker._early_init is None


def test_load_early_sends_nothing_for_a_robot_without_a_reference_ik(pending_worker, robot_file):
    from test_cli_verify import FIVE_JOINTS

    robot = ikcheck.load_robot(robot_file(FIVE_JOINTS))
    assert not prestart.load_early(robot, SAMPLE, {})
    assert pending_worker._early_init is None


def test_the_command_line_sends_the_load_after_its_checks_and_before_verify(
    invoke, monkeypatch, pending_worker
):
    """Order of events in ``ikcheck verify --ik``: the robot loaded, the worker sent its INIT,
    then ``verify`` runs and its session takes that very worker."""
    import ikcheck.cli.common as common
    import ikcheck.verification.run as run

    events = []

    def wrap(owner, name, event):
        original = getattr(owner, name)

        def wrapper(*args, **kwargs):
            result = original(*args, **kwargs)
            events.append(event(result) if callable(event) else event)
            return result

        monkeypatch.setattr(owner, name, wrapper)

    wrap(common, "load_robot", "robot loaded")
    wrap(Transport, "send_init", lambda sent: f"INIT sent: {sent}")
    wrap(Transport, "take_prestarted", lambda got: f"early worker used: {got is not None}")
    original_verify = run.verify
    monkeypatch.setattr(
        run, "verify", lambda *a, **k: events.append("verify") or original_verify(*a, **k)
    )
    result = invoke("verify", "puma560", "--ik", SAMPLE, "--samples", "1", "--no-cache")
    assert result.exit_code == 0, result.output
    assert events == ["robot loaded", "INIT sent: True", "verify", "early worker used: True"]


MARKER = """
import pathlib

pathlib.Path({path!r}).write_text("imported")


def ik(T):
    return []
"""


@pytest.mark.parametrize("case", ["passes", "no robot", "no reference IK", "help"])
def test_a_command_failing_its_checks_never_runs_the_tested_module(tmp_path, robot_file, case):
    """``python -m ikcheck verify --ik`` loads the IK ahead only once the command has passed
    its checks: a command refused (exit 2) or asking for --help never imports it."""
    from test_cli_verify import FIVE_JOINTS

    marker = tmp_path / "imported"
    target = tmp_path / "marker_ik.py"
    target.write_text(MARKER.format(path=str(marker)))
    robot = {
        "passes": "puma560",
        "no robot": "no_such_robot",
        "no reference IK": str(robot_file(FIVE_JOINTS)),
        "help": "puma560",
    }[case]
    args = ["verify", robot, "--ik", f"{target}:ik", "--samples", "1", "--no-cache"]
    done = _command([*args, "--help"] if case == "help" else args, tmp_path)
    assert done.returncode == {"passes": 1, "help": 0}.get(case, 2), done.stderr
    assert marker.exists() == (case == "passes")
    assert not list(tmp_path.glob("ikcheck-target-*"))
