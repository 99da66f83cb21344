"""ikcheck.sandbox.target: the tested IK runs in an isolated worker; whatever it does is an outcome.

The implementations here test the plumbing, not IK: they answer with numbers derived from
the pose (``T[0, 3]`` carries the pose's index), so a test sees which pose each answer
belongs to. Hostile ones live in ``tests/hostile/`` (see its README), --ik-cmd programs in
``tests/ikcmd/``.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import ikcheck
from ikcheck.sandbox import call_clock, python_protocol, transport
from ikcheck.sandbox.command_protocol import CommandProtocol
from ikcheck.sandbox.target import (
    HEAD_BYTES,
    Command,
    GiveUp,
    TargetLoadError,
    TargetSession,
    run_target,
)
from ikcheck.sandbox.worker import fresh_copier

HERE = Path(__file__).parent
HOSTILE = HERE / "hostile"
PROTOCOL = HERE / "ikcmd" / "protocol.py"
#: Per-call limit used throughout: short, so hangs cost little, yet far above a call.
TIMEOUT = 0.5
#: Per-call limit where no call hangs: far above any call on a loaded machine, so a
#: verdict there never depends on the load.
CALL_LIMIT = 30.0
#: A run that must end (every hang cut by a limit) ends within this (s): ten times what
#: the slowest of them needs on a 2-core machine with two busy processes per core. The
#: tests assert what the limits did (counts, messages); this bound only catches a hang.
NO_HANG = 60.0


@pytest.fixture(scope="module")
def robot():
    return ikcheck.load_robot("puma560")


def indexed_poses(count: int) -> np.ndarray:
    """Poses, shape (count, 4, 4): a rotation about z, and x = the pose's index."""
    angles = np.linspace(0.1, 2.0, count)
    P = np.tile(np.eye(4), (count, 1, 1))
    P[:, 0, 0] = P[:, 1, 1] = np.cos(angles)
    P[:, 1, 0] = np.sin(angles)
    P[:, 0, 1] = -P[:, 1, 0]
    P[:, 0, 3] = np.arange(count)
    P[:, 1, 3] = 0.1 * np.arange(count) + 1.0 / 3.0  # not exactly representable: bits matter
    return P


def echo_ik(T):
    """A well-behaved implementation: the first two rows of T, as two 'solutions'."""
    return np.array([[*T[0, :3], *T[1, :3]], [*T[0, 1:4], *T[1, 1:4]]])


def pid_ik(T, robot):
    """Answers its own process id, the joint count and the pose index."""
    return [[os.getpid(), len(robot["joints"]), T[0, 3], 0, 0, 0]]


def exits_on_some(T):
    """Ends its process on poses 1, 300 and 599 (in the middle of chunks), else answers."""
    i = round(T[0, 3])
    if i in (1, 300, 599):
        os._exit(9)
    return [[i, 0, 0, 0, 0, 0]]


def run_file(name, robot, count=6, **options):
    options.setdefault("timeout", TIMEOUT)
    t0 = time.monotonic()
    run = run_target(f"{HOSTILE / name}.py:ik", robot, indexed_poses(count), **options)
    return run, time.monotonic() - t0


def assert_good_rows(run, bad=lambda i: i % 3 == 1):
    """Poses where the hostile behaves answered [[i, 0, 0, 0, 0, 0]], in order."""
    for i, o in enumerate(run.outcomes):
        if not bad(i):
            assert o.status == "ok", (i, o)
            np.testing.assert_array_equal(o.solutions, [[i, 0, 0, 0, 0, 0]])


# ---- a correct implementation, every way of naming it --------------------------------
def test_file_target_gets_exact_poses_and_answers_in_order(robot, tmp_path, capfd):
    target = tmp_path / "student.py"
    target.write_text(textwrap.dedent("""
        import numpy as np

        def solve(T):
            return np.array([T[0, :3].tolist() + T[1, :3].tolist(),
                             T[0, 1:4].tolist() + T[1, 1:4].tolist()])
    """))
    P = indexed_poses(300)
    run = run_target(f"{target}:solve", robot, P, timeout=CALL_LIMIT)
    assert run.counts == {"ok": 300, "crash": 0, "timeout": 0, "invalid": 0}
    for T, o in zip(P, run.outcomes):
        np.testing.assert_array_equal(o.solutions, echo_ik(T))  # bit for bit
        assert o.solutions.dtype == np.float64 and o.solutions.flags.writeable
        assert 0 <= o.seconds < CALL_LIMIT
    assert run.restarts == 0 and run.stdout.bytes == 0 and run.stderr.bytes == 0
    assert 0 < run.seconds_in_target < run.seconds_total
    assert capfd.readouterr() == ("", "")


def test_module_target_and_default_function_name(robot, tmp_path, monkeypatch):
    pkg = tmp_path / "studentpkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "solver.py").write_text("def ik(T, robot):\n    return [[len(robot['joints'])] * 6]\n")
    monkeypatch.chdir(tmp_path)  # pkg.module names resolve from the caller's directory
    run = run_target("studentpkg.solver", robot, indexed_poses(3), timeout=CALL_LIMIT)
    assert run.counts["ok"] == 3
    np.testing.assert_array_equal(run.outcomes[0].solutions, [[6] * 6])


def test_importable_callable_runs_in_another_process(robot):
    run = run_target(pid_ik, robot, indexed_poses(4), timeout=CALL_LIMIT)
    pids = {o.solutions[0, 0] for o in run.outcomes}
    assert len(pids) == 1 and os.getpid() not in pids
    assert [o.solutions[0, 2] for o in run.outcomes] == [0, 1, 2, 3]


def test_lambda_and_closure_run_in_a_fork(robot):
    seen = []

    def closure(T):
        seen.append(T[0, 3])  # appends in the worker's copy of this list, not ours
        return [[os.getpid(), len(seen), 0, 0, 0, 0]]

    run = run_target(closure, robot, indexed_poses(3), timeout=CALL_LIMIT)
    assert run.counts["ok"] == 3 and seen == []
    assert {o.solutions[0, 0] for o in run.outcomes} != {os.getpid()}
    run = run_target(lambda T: np.zeros((1, 6)), robot, indexed_poses(2), timeout=CALL_LIMIT)
    assert run.counts["ok"] == 2


def test_two_positional_arguments_get_the_robot(robot):
    def star(*args):
        return [[len(args)] * 6]

    def one(T, scale=2.0, *, robot=None):  # two positional parameters: gets the robot
        return [[1 if isinstance(scale, dict) else 0] * 6]

    def single(T):
        return [[1] * 6]

    for func, expected in ((star, 2), (one, 1), (single, 1)):
        run = run_target(func, robot, indexed_poses(1), timeout=CALL_LIMIT)
        assert run.outcomes[0].solutions[0, 0] == expected, func


def test_the_robot_dict_is_the_contract_one(robot):
    def dump(T, robot):
        keys = {"type", "a", "alpha", "d", "theta", "limits"}
        return [[robot["units"]["angle"] == "rad", len(robot["base"]), len(robot["tool"][0]),
                 all(set(j) == keys for j in robot["joints"]),
                 robot["joints"][1]["a"], robot["joints"][0]["limits"][1]]]

    run = run_target(dump, robot, indexed_poses(1), timeout=CALL_LIMIT)
    d = robot.to_dict()
    np.testing.assert_array_equal(run.outcomes[0].solutions,
                                  [[1, 4, 4, 1, d["joints"][1]["a"], d["joints"][0]["limits"][1]]])


def test_no_solution_is_a_valid_answer(robot):
    answers = [[], np.empty((0, 6)), np.empty(0), ()]
    run = run_target(lambda T: answers[round(T[0, 3])], robot, indexed_poses(4), timeout=CALL_LIMIT)
    assert run.counts["ok"] == 4
    assert all(o.solutions.shape == (0, 6) for o in run.outcomes)


class ArrayLike:
    """Not a list nor an ndarray, but numpy can convert it (as torch or pandas objects)."""

    def __array__(self, dtype=None, copy=None):
        return np.full((2, 6), 0.25)


def test_integer_list_and_array_like_outputs_become_float_arrays(robot):
    answers = [[(1, 2, 3, 4, 5, 6), np.arange(6)], ArrayLike()]
    run = run_target(lambda T: answers[round(T[0, 3])], robot, indexed_poses(2))
    first, second = (o.solutions for o in run.outcomes)
    assert first.dtype == np.float64
    np.testing.assert_array_equal(first, [[1, 2, 3, 4, 5, 6], [0, 1, 2, 3, 4, 5]])
    np.testing.assert_array_equal(second, np.full((2, 6), 0.25))


def chatty_ik(T):
    """Prints 10 kB, then answers the pose index."""
    print("z" * 10_000)
    return [[T[0, 3], 0, 0, 0, 0, 0]]


def test_small_pipe_buffers_neither_block_nor_lose_anything(robot, monkeypatch):
    """With 4 KiB pipes (what Linux gives a user over its pipe quota) the INIT message, the
    32 KiB chunks and the output all take many writes and reads."""
    monkeypatch.setattr(transport, "PIPE_BYTES", 4096)  # where pipes are made
    monkeypatch.setattr(sys, "path", [*sys.path, *(f"/nonexistent/{i:04d}" * 4 for i in range(60))])
    run = run_target(chatty_ik, robot, indexed_poses(300), timeout=CALL_LIMIT)
    assert run.counts["ok"] == 300
    assert [o.solutions[0, 0] for o in run.outcomes] == list(range(300))
    assert run.stdout.bytes == 300 * 10_001


def test_progress_is_reported_up_to_the_end(robot):
    calls = []
    run_target(echo_ik, robot, indexed_poses(50), progress=lambda d, t: calls.append((d, t)))
    assert calls[-1] == (50, 50)
    assert all(t == 50 for _, t in calls) and [d for d, _ in calls] == sorted(d for d, _ in calls)


def test_outcomes_are_handed_over_during_the_run(robot):
    """on_outcomes(done, outcomes): called while calls remain, done increasing, the first
    done outcomes final (the same objects the run returns); never for a Command."""
    seen = []

    def on_outcomes(done, outcomes):
        seen.append((done, list(outcomes[:done])))
        time.sleep(0.01)  # ikcheck's own work meanwhile: it must not turn calls into timeouts

    run = run_target(echo_ik, robot, indexed_poses(2000), timeout=TIMEOUT,
                     on_outcomes=on_outcomes)
    assert run.counts["ok"] == 2000
    dones = [d for d, _ in seen]
    assert len(dones) > 1 and dones == sorted(set(dones)) and dones[-1] < 2000
    for done, head in seen:
        assert all(a is b for a, b in zip(head, run.outcomes[:done]))
    called = []
    run = run_cmd("good", robot, count=50, timeout=5.0, on_outcomes=lambda d, o: called.append(d))
    assert run.counts["ok"] == 50 and called == []


def test_many_calls_are_cheap(robot, monkeypatch):
    """Chunked protocol: thousands of calls sent in chunks of CHUNK poses, not one
    message (a process round trip) per call."""
    sent = []
    chunk_frame = python_protocol._chunk_frame
    def counted(generation, first, poses, *rest):
        sent.append(len(poses))
        return chunk_frame(generation, first, poses, *rest)

    monkeypatch.setattr(python_protocol, "_chunk_frame", counted)
    run = run_target(echo_ik, robot, indexed_poses(3000), timeout=CALL_LIMIT)
    assert run.counts["ok"] == 3000
    assert sent == [python_protocol.CHUNK] * 11 + [3000 - 11 * python_protocol.CHUNK]


def test_the_load_wait_says_how_much_of_it_imported_the_tested_code(robot, tmp_path):
    """The import's share of the load wait holds the tested module's own run time (a
    0.3 s sleep: a lower bound, whatever the load) and is a part of the wait, not all of
    it (the worker starts before it imports)."""
    slow = tmp_path / "slow_import.py"
    slow.write_text("import time\ntime.sleep(0.3)\n\ndef ik(T):\n    return []\n")
    run = run_target(f"{slow}:ik", robot, indexed_poses(3), timeout=CALL_LIMIT)
    assert run.counts["ok"] == 3
    assert 0.3 <= run.seconds_import < run.seconds_load
    quick = tmp_path / "quick_import.py"
    quick.write_text("def ik(T):\n    return []\n")
    run = run_target(f"{quick}:ik", robot, indexed_poses(3), timeout=CALL_LIMIT)
    assert 0 < run.seconds_import < run.seconds_load


def test_the_worker_runs_as_a_script_would(robot, tmp_path):
    """``worker.BOOT`` runs worker.py (from its .pyc where there is one) as ``python
    worker.py ARGS`` would: the tested code sees the same ``sys.argv`` and ``__main__``, and
    neither the working folder (``-c`` puts ``''`` first) nor ikcheck's own folder on
    ``sys.path``."""
    out = tmp_path / "seen.json"
    probe = tmp_path / "probe.py"
    probe.write_text(
        "import json, os, sys, __main__\n"
        f"json.dump({{'argv': sys.argv, 'path': sys.path, 'cwd': os.getcwd(),\n"
        "           'main': getattr(__main__, '__file__', None)},\n"
        f"          open({str(out)!r}, 'w'))\n"
        "def ik(T):\n    return []\n"
    )
    run = run_target(f"{probe}:ik", robot, indexed_poses(1), timeout=CALL_LIMIT)
    assert run.counts["ok"] == 1
    seen = json.loads(out.read_text())
    assert seen["main"] == seen["argv"][0] == transport.WORKER_PY
    assert [a.isdigit() for a in seen["argv"][1:3]] == [True, True]
    assert "" not in seen["path"] and seen["cwd"] not in seen["path"]
    assert os.path.dirname(transport.WORKER_PY) not in seen["path"]


def test_fresh_copier_shares_no_container(robot):
    template = robot.to_dict()
    template["extra"] = [{"x": [1.0, [2.0]]}, None, "s"]
    copy = fresh_copier(template)()
    assert copy == template

    def containers(x, found):
        if isinstance(x, (dict, list)):
            found.append(x)
            for v in (x.values() if isinstance(x, dict) else x):
                containers(v, found)
        return found

    ours = {id(c) for c in containers(template, [])}
    assert not ours & {id(c) for c in containers(copy, [])}


def test_a_session_loads_in_the_background_and_serves_several_runs(robot):
    with TargetSession(pid_ik, robot, timeout=CALL_LIMIT) as session:
        first = session.run(indexed_poses(3))
        second = session.run(indexed_poses(5))
    assert first.counts["ok"] == 3 and second.counts["ok"] == 5
    assert first.outcomes[0].solutions[0, 0] == second.outcomes[0].solutions[0, 0]  # same worker
    assert [o.solutions[0, 2] for o in second.outcomes] == [0, 1, 2, 3, 4]
    assert second.seconds_load == 0.0


def test_a_session_reports_load_errors_when_waited_for(robot, tmp_path):
    (tmp_path / "bad.py").write_text("def ik(T):\n    return [\n")
    session = TargetSession(f"{tmp_path}/bad.py", robot)  # starts, does not wait
    try:
        with pytest.raises(TargetLoadError, match="syntax error in bad.py line"):
            session.wait_loaded()
    finally:
        session.close()


def test_a_run_cut_short_leaves_no_stale_answers(robot):
    with TargetSession(f"{HOSTILE}/sleeps.py:ik", robot, timeout=5.0) as session:
        # loaded first: the total limit counts from the run's start, loading included, and
        # must leave pose 0 (an answer in ms) its time on a loaded machine
        session.wait_loaded()
        cut = session.run(indexed_poses(6), total_timeout=2.0)  # hangs on pose 1
        assert [o.status for o in cut.outcomes] == ["ok"] + ["timeout"] * 5
        again = session.run(indexed_poses(6)[[0, 2, 3]])
    assert again.counts["ok"] == 3
    np.testing.assert_array_equal([o.solutions[0, 0] for o in again.outcomes], [0, 2, 3])


# ---- hostile implementations ------------------------------------------------------------
HOSTILES = {
    # name: (status counted on poses 1 and 4, words in its message, extra options)
    "raises": ("crash", ["ValueError: hostile raise on pose 1", "raises.py:5 in _helper"], {}),
    "sleeps": ("timeout", ["no answer within 0.5 s"], {}),
    "leaves_group_and_hangs": ("timeout", ["no answer within 0.5 s"], {}),
    "allocates": ("crash", ["MemoryError"], {"memory_mb": 300, "timeout": 5.0}),
    "returns_nan": ("invalid", ["NaN or inf"], {}),
    "returns_string": ("invalid", ["returned a str"], {}),
    "calls_sys_exit": ("crash", ["SystemExit: 3", "calls_sys_exit.py:8"], {}),
    "calls_os_exit": ("crash", ["exited with status 7"], {}),
    "segfaults": ("crash", ["SIGSEGV"], {}),
    "corrupts_channel": ("crash", ["wrote garbage to ikcheck's result channel"], {}),
    "forges_short_frame": ("crash", ["wrote garbage to ikcheck's result channel"], {}),
    "fills_disk": ("crash", ["OSError: [Errno 27] File too large"], {"timeout": 5.0}),
}


@pytest.mark.parametrize("name", sorted(HOSTILES))
def test_hostile_is_counted_and_the_run_goes_on(name, robot, capfd):
    status, words, options = HOSTILES[name]
    run, seconds = run_file(name, robot, **options)
    assert run.counts[status] == 2 and run.counts["ok"] == 4, run.outcomes
    for i in (1, 4):
        o = run.outcomes[i]
        assert o.status == status and o.solutions is None
        for word in words:
            assert word.replace("pose 1", f"pose {i}") in o.message
    assert_good_rows(run)
    assert seconds < NO_HANG
    assert capfd.readouterr() == ("", "")  # nothing reached ikcheck's own stdout or stderr


def test_process_deaths_restart_the_worker(robot):
    for name, words in (("calls_os_exit", "status 7"), ("segfaults", "SIGSEGV")):
        run, _ = run_file(name, robot, count=9)
        assert run.restarts == 3 and run.counts["crash"] == 3, name
        assert all(words in run.outcomes[i].message for i in (1, 4, 7))
        assert_good_rows(run)
    run, _ = run_file("segfaults", robot)
    assert "Segmentation fault" in run.stderr.head  # faulthandler's report, captured


def test_poses_sent_ahead_to_a_dead_process_run_exactly_once(robot):
    run = run_target(exits_on_some, robot, indexed_poses(700), timeout=CALL_LIMIT)
    assert run.isolation["fast_restart"] and run.restarts == 3
    assert [i for i, o in enumerate(run.outcomes) if o.status != "ok"] == [1, 300, 599]
    assert_good_rows(run, bad=lambda i: i in (1, 300, 599))


def test_a_threaded_implementation_is_restarted_from_scratch(robot, tmp_path):
    """A thread started at import lives in the call process only (the zygote never imports
    the tested code), so restarts still fork a fresh call process that imports it again.

    Pose 3 answers 4000 solutions (192 KB, more than one read of the pipe) just before
    pose 4 ends the process: that answer must still count, and the crash go to pose 4.
    """
    (tmp_path / "threaded.py").write_text(textwrap.dedent("""
        import os, threading, time
        import numpy as np
        threading.Thread(target=time.sleep, args=(1000,), daemon=True).start()

        def ik(T):
            i = round(T[0, 3])
            if i % 3 == 1:
                os._exit(2)
            return np.full((4000, 6), 0.5) if i == 3 else [[i, 0, 0, 0, 0, 0]]
    """))
    run = run_target(f"{tmp_path}/threaded.py", robot, indexed_poses(6), timeout=CALL_LIMIT)
    assert run.isolation["fast_restart"] is True
    assert run.counts["crash"] == 2 and run.restarts == 2
    assert [o.status for o in run.outcomes] == ["ok", "crash", "ok", "ok", "crash", "ok"]
    np.testing.assert_array_equal(run.outcomes[3].solutions, np.full((4000, 6), 0.5))
    assert_good_rows(run, bad=lambda i: i % 3 == 1 or i == 3)


def test_timeouts_restart_and_every_hang_is_bounded(robot):
    run, seconds = run_file("sleeps", robot, count=3, timeout=0.3)
    assert run.counts == {"ok": 2, "crash": 0, "timeout": 1, "invalid": 0}
    assert run.restarts == 1 and seconds < NO_HANG
    always = run_target(f"{HOSTILE}/sleeps.py:ik", robot, indexed_poses(4)[[1, 1, 1, 1]],
                        timeout=0.2)
    assert always.counts["timeout"] == 4 and always.seconds_total < NO_HANG
    assert all("no answer within 0.2 s" in o.message for o in always.outcomes)


def test_total_timeout_stops_a_run_of_hangs(robot):
    """30 hangs of 0.3 s each under a 1 s total: at most ceil(1 / 0.3) = 4 wait out their
    own limit (each takes 0.3 s or more, so a loaded machine fits fewer), the rest are
    cut by the total limit at once."""
    t0 = time.monotonic()
    run = run_target(f"{HOSTILE}/sleeps.py:ik", robot, indexed_poses(4)[[1] * 30], timeout=0.3,
                     total_timeout=1.0)
    assert time.monotonic() - t0 < NO_HANG
    assert run.counts["timeout"] == 30
    per_call = [o for o in run.outcomes if "no answer within 0.3 s" in o.message]
    assert len(per_call) <= 4
    assert all("total time limit of 1 s" in o.message for o in run.outcomes[len(per_call) :])


def test_give_up_stops_calling_an_ik_that_only_times_out(robot):
    """Five timeouts in a row: the other calls are not made, they count as timeouts, and
    the run says why; without ``give_up`` every call is made."""
    poses = indexed_poses(4)[[1] * 40]  # sleeps.py hangs on pose 1
    with TargetSession(f"{HOSTILE}/sleeps.py:ik", robot, timeout=TIMEOUT) as session:
        run = session.run(poses, give_up=GiveUp())
    assert run.counts["timeout"] == 40 and run.restarts == 4  # none after the fifth
    assert run.stopped_early == {
        "reason": "the IK timed out on 5 calls in a row; ikcheck stopped calling it",
        "calls_made": 5,
        "not_run": 35,
    }
    assert run.outcomes[4].message.startswith(f"no answer within {TIMEOUT:g} s")
    assert run.outcomes[5].message == f"not run: {run.stopped_early['reason']}"
    every = run_target(f"{HOSTILE}/sleeps.py:ik", robot, poses[:7], timeout=TIMEOUT)
    assert every.counts["timeout"] == 7 and every.stopped_early is None


def test_give_up_on_most_of_the_first_calls_not_on_some(robot):
    """Eleven timeouts in the first 20 calls, never five in a row: given up after the
    eleventh; an IK that hangs on one call in three is called on every pose."""
    with TargetSession(f"{HOSTILE}/hangs_mostly.py:ik", robot, timeout=TIMEOUT) as session:
        run = session.run(indexed_poses(30), give_up=GiveUp())
    made = run.stopped_early["calls_made"]
    assert made == 17  # calls 0..16: answers at 0, 3, ..., 15, the 11th timeout at 16
    assert run.stopped_early["reason"].startswith("the IK timed out on 11 of its first 17 calls")
    assert [o.status for o in run.outcomes[:made]] == [
        "ok" if i % 3 == 0 else "timeout" for i in range(made)
    ]
    assert run.counts["timeout"] == 30 - 6
    with TargetSession(f"{HOSTILE}/sleeps.py:ik", robot, timeout=TIMEOUT) as session:
        some = session.run(indexed_poses(24), give_up=GiveUp())
    assert some.stopped_early is None and some.counts == {
        "ok": 16, "crash": 0, "timeout": 8, "invalid": 0
    }


def test_output_is_counted_bounded_and_kept_apart(robot, capfd):
    run, _ = run_file("prints", robot)
    assert run.counts["ok"] == 6
    megabytes = 2 * 4 * 2**20  # poses 1 and 4, three prints and one os.write each
    assert run.stdout.bytes == megabytes and run.stderr.bytes == megabytes
    assert run.stdout.head == "x" * HEAD_BYTES and len(run.stderr.head) == HEAD_BYTES
    assert capfd.readouterr() == ("", "")


def test_endless_output_is_a_timeout_with_bounded_memory(robot, capfd):
    run, seconds = run_file("prints_forever", robot)
    assert run.counts == {"ok": 4, "crash": 0, "timeout": 2, "invalid": 0}
    assert run.stdout.bytes > 2**20 and run.stdout.head == ("y" * 999 + "\n") * 2
    assert seconds < NO_HANG
    assert capfd.readouterr() == ("", "")


def test_mutated_inputs_are_fresh_for_every_call(robot):
    before = robot.to_dict()
    P = indexed_poses(5)
    P_copy = P.copy()
    run = run_target(f"{HOSTILE}/mutates.py:ik", robot, P, timeout=CALL_LIMIT)
    d = robot.to_dict()
    for i, o in enumerate(run.outcomes):
        assert o.status == "ok"
        np.testing.assert_array_equal(
            o.solutions, [[i, P[i].sum(), 6, d["joints"][0]["a"], d["tool"][2][3], 0.0]])
    assert d == before
    np.testing.assert_array_equal(P, P_copy)


def running(pid: int) -> bool:
    stat = Path(f"/proc/{pid}/stat")
    try:
        return stat.read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except (FileNotFoundError, ProcessLookupError):
        return False


@pytest.mark.parametrize("name", ["spawns_child", "daemonizes", "command daemon"])
def test_children_of_the_tested_code_are_killed(name, robot, tmp_path, monkeypatch):
    if not Path("/proc/self/stat").exists():
        pytest.skip("needs Linux /proc to look for the children")
    pid_file = tmp_path / "pids"
    monkeypatch.setenv("IKCHECK_HOSTILE_PIDS", str(pid_file))
    if name.startswith("command"):
        run, expected = run_cmd("daemon", robot), 1
    else:
        (run, _), expected = run_file(name, robot), 2
    assert run.counts["ok"] == 6
    pids = [int(p) for p in pid_file.read_text().split()]
    assert len(pids) == expected
    deadline = time.monotonic() + NO_HANG
    while any(running(pid) for pid in pids) and time.monotonic() < deadline:
        time.sleep(0.02)
    assert not any(running(pid) for pid in pids)


def test_tested_code_cannot_read_ikcheck_stdin_nor_write_its_stdout():
    """In a real process whose stdin holds data and whose stdout is a pipe we read."""
    script = textwrap.dedent(f"""
        import json, numpy as np, ikcheck
        from ikcheck.sandbox.target import run_target
        robot = ikcheck.load_robot("puma560")
        P = np.tile(np.eye(4), (6, 1, 1)); P[:, 0, 3] = np.arange(6)
        got = run_target({str(HOSTILE / 'reads_stdin.py')!r}, robot, P, timeout=2.0)
        printed = run_target({str(HOSTILE / 'prints.py')!r}, robot, P, timeout=2.0)
        print(json.dumps([[o.solutions[0, 1] for o in got.outcomes], printed.stdout.bytes]))
    """)
    done = subprocess.run([sys.executable, "-c", script], input=b"secret\n" * 1000,
                          capture_output=True, timeout=60)
    assert done.returncode == 0, done.stderr
    read, printed = json.loads(done.stdout)
    assert read == [0] * 6 and printed == 8 * 2**20
    assert done.stdout.count(b"\n") == 1 and done.stderr == b""


def test_files_go_to_a_private_directory_that_is_removed(robot, tmp_path, monkeypatch):
    work = tmp_path / "work"
    mine = tmp_path / "mine"
    work.mkdir()
    mine.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(work))
    monkeypatch.chdir(mine)
    run, _ = run_file("writes_files", robot, count=3)
    assert run.counts["ok"] == 3
    assert list(mine.iterdir()) == [] and list(work.iterdir()) == []


def test_garbage_outputs_are_invalid_and_say_why(robot):
    run, _ = run_file("returns_garbage", robot, count=10)
    assert run.counts["invalid"] == 10
    expected = ["shape (6,)", "shape (2, 5)", "ragged", "strings", "objects", "NoneType",
                "complex", "booleans", "shape (2, 3, 6)", "Opaque"]
    for word, o in zip(expected, run.outcomes):
        assert word in o.message, (word, o.message)


@pytest.mark.parametrize("function", ["ik", "ik_robot"])
def test_odd_outputs_are_each_judged_as_the_contract_says(robot, function):
    """Every kind of output the worker's result checks meet (tests/hostile/
    returns_odd_outputs.py): dtypes, shapes, layouts, subclasses, odd __array__ / __len__ /
    __iter__, nested lists, NaN slots, inf, too many rows; as f(T) and as f(T, robot)."""
    sys.path.insert(0, str(HOSTILE))
    try:
        from returns_odd_outputs import CASES
    finally:
        sys.path.remove(str(HOSTILE))
    spec = f"{HOSTILE / 'returns_odd_outputs'}.py:{function}"
    run = run_target(spec, robot, indexed_poses(len(CASES)), timeout=CALL_LIMIT)
    for i, (o, (output, status, expected)) in enumerate(zip(run.outcomes, CASES)):
        assert o.status == status, (i, o)
        if status == "ok":
            assert o.solutions.dtype == np.float64 and o.solutions.shape == expected, (i, o)
            if isinstance(output, np.ndarray) and o.nan_rows == 0:
                want = np.asarray(output, float).reshape(expected)
                np.testing.assert_array_equal(o.solutions, want)
        elif expected is not None:
            assert expected in o.message, (i, o.message)
    nan_rows = [o.nan_rows for o in run.outcomes if o.nan_rows]
    assert nan_rows == [1, 2, 1]  # the NaN slot, the all-NaN answer, the NaN row of lists


@pytest.mark.parametrize("kind", ["python", "command"])
def test_no_network_where_linux_allows(kind, robot, monkeypatch):
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(4)
    monkeypatch.setenv("IKCHECK_HOSTILE_PORT", str(server.getsockname()[1]))

    def connected(**options):
        if kind == "python":
            run, _ = run_file("uses_network", robot, count=1, **options)
            return run, run.outcomes[0].solutions[0, 1]
        run = run_cmd("net", robot, count=1, **options)
        return run, run.outcomes[0].solutions[0, 2]

    try:
        isolated, got = connected()
        _, open_net = connected(no_network=False)
    finally:
        server.close()
    assert open_net == 1  # the test itself can tell
    if not isolated.isolation.get("network"):
        pytest.skip("this kernel or container does not allow an unshared network namespace")
    assert got == 0


def test_no_descriptor_nor_directory_is_left_behind(robot, tmp_path, monkeypatch):
    if not Path("/proc/self/fd").exists():
        pytest.skip("needs Linux /proc to count descriptors")
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    before = sorted(os.listdir("/proc/self/fd"))
    for name in ("calls_os_exit", "sleeps", "segfaults"):
        run_file(name, robot, count=3, timeout=0.3)
    run_cmd("exits", robot, count=3)
    with pytest.raises(TargetLoadError):
        run_target(f"{HOSTILE}/raises.py:no_such_function", robot, indexed_poses(1))
    assert sorted(os.listdir("/proc/self/fd")) == before
    assert list(tmp_path.iterdir()) == []


# ---- implementations that cannot be loaded -----------------------------------------------
LOAD_ERRORS = {
    "syntax": ("def ik(T):\n    return [[0] * 6\n", "syntax error in bad.py line"),
    "import": ("import no_such_module_anywhere\n", "No module named 'no_such_module_anywhere'"),
    "function": ("def solve(T):\n    return []\n",
                 "bad.py has no function 'ik' (it defines: solve)"),
    "not_callable": ("ik = 42\n", "'ik' in bad.py is not callable (it is a int)"),
    "no_argument": ("def ik():\n    return []\n", "takes no positional argument"),
    "raises": ("raise RuntimeError('broken at import')\n", "RuntimeError: broken at import"),
    "exits": ("import sys\nsys.exit(4)\n", "called sys.exit(4) while loading"),
    "os_exit": ("import os\nos._exit(4)\n", "exited with status 4 while loading"),
    "hangs": ("import time\ntime.sleep(1000)\n", "loading took more than 0.5 s"),
}


@pytest.mark.parametrize("kind", sorted(LOAD_ERRORS))
def test_load_errors_are_one_line_messages(kind, robot, tmp_path, capfd):
    source, words = LOAD_ERRORS[kind]
    (tmp_path / "bad.py").write_text(source)
    # a short load limit only where the import hangs: elsewhere a loaded machine's slow
    # start must not turn the load error into a load timeout
    load_timeout = 0.5 if kind == "hangs" else NO_HANG / 2
    t0 = time.monotonic()
    with pytest.raises(TargetLoadError) as info:
        run_target(f"{tmp_path}/bad.py", robot, indexed_poses(2), load_timeout=load_timeout)
    assert words in str(info.value) and "\n" not in str(info.value)
    assert isinstance(info.value, ikcheck.IkcheckError)
    assert time.monotonic() - t0 < NO_HANG
    assert capfd.readouterr() == ("", "")


@pytest.mark.parametrize("spec, words", [
    ("no/such/file.py:ik", "no/such/file.py: no such file"),
    ("my-ik:solve", "not a .py file nor a module name"),
    ("no_such_package_xyz.mod:ik", "no module named 'no_such_package_xyz'"),
    ("   ", "empty IK target"),
])
def test_bad_specs(spec, words, robot):
    with pytest.raises(TargetLoadError, match=words):
        run_target(spec, robot, indexed_poses(1))


def test_a_directory_is_not_a_target(robot, tmp_path):
    (tmp_path / "d.py").mkdir()
    with pytest.raises(TargetLoadError, match="is not a file"):
        run_target(f"{tmp_path}/d.py:ik", robot, indexed_poses(1))


# ---- --ik-cmd programs ------------------------------------------------------------------
def run_cmd(mode, robot, count=6, **options):
    options.setdefault("timeout", TIMEOUT)
    return run_target(Command([sys.executable, str(PROTOCOL), mode]), robot,
                      indexed_poses(count), **options)


def assert_cmd_rows(run, bad=lambda i: i % 3 == 1):
    for i, o in enumerate(run.outcomes):
        if not bad(i):
            assert o.status == "ok", (i, o)
            np.testing.assert_array_equal(o.solutions, [[i, 6, 0, 0, 0, 0]])


def test_command_speaks_the_protocol(robot, capfd):
    run = run_cmd("good", robot, count=200)
    assert run.counts["ok"] == 200 and run.restarts == 0
    assert_cmd_rows(run, bad=lambda i: False)
    assert run.stderr.head == "robot PUMA 560 with 6 joints\n"
    assert capfd.readouterr() == ("", "")


def test_command_gets_exact_poses(robot):
    P = indexed_poses(40)
    run = run_target(Command([sys.executable, str(PROTOCOL), "echo"]), robot, P)
    for T, o in zip(P, run.outcomes):
        np.testing.assert_array_equal(o.solutions, echo_ik(T))


def test_command_given_as_a_string_with_a_relative_script(robot, monkeypatch):
    monkeypatch.chdir(HERE)
    run = run_target(Command(f"{sys.executable} ikcmd/protocol.py none"), robot,
                     indexed_poses(3))
    assert run.counts["ok"] == 3 and all(o.solutions.shape == (0, 6) for o in run.outcomes)


@pytest.mark.parametrize("mode, status, words", [
    ("malformed", "invalid", "not a JSON answer line"),
    ("wrong_id", "invalid", "answer with id 101, expected 1"),
    ("nan", "invalid", "holds NaN"),
    ("exits", "crash", "the program exited with status 5"),
    ("hangs", "timeout", "no answer within 0.5 s"),
])
def test_command_misbehaviour_is_counted(mode, status, words, robot):
    run = run_cmd(mode, robot)
    assert run.counts[status] == 2 and run.counts["ok"] == 4, run.outcomes
    assert words in run.outcomes[1].message
    assert_cmd_rows(run)
    if status in ("crash", "timeout"):  # restarted twice, and got the robot line each time
        assert run.restarts == 2
        assert run.stderr.head == "robot PUMA 560 with 6 joints\n" * 3


def test_command_that_never_flushes_times_out_with_a_hint(robot, monkeypatch):
    """The start-up allowance (load_timeout) is given once, to the first call, not again
    at each restart of a program that never answered (the deadlines set, as what was
    done, instead of the run's duration)."""
    allowed = {}  # pose index -> seconds it was given, from when it was asked
    deadline_of = CommandProtocol.call_deadline

    def spy(self, state):
        deadline = deadline_of(self, state)
        if deadline is not None:
            asked = max(state.next_sent_at(default=self.program_started_at),
                        state.last_resolved_at)
            allowed[state.resolved] = deadline - asked
        return deadline

    monkeypatch.setattr(CommandProtocol, "call_deadline", spy)
    monkeypatch.setattr(call_clock, "HAVE_SCHEDSTAT", False)  # the deadlines as set, no delay
    run = run_cmd("buffered", robot, count=3, timeout=0.3, load_timeout=3.0)
    assert run.counts["timeout"] == 3
    assert sorted(allowed) == [0, 1, 2]
    assert allowed[0] == pytest.approx(3.3) and allowed[1] == allowed[2] == pytest.approx(0.3)
    assert "does the program flush its output" in run.outcomes[0].message


def test_command_that_cannot_start(robot, tmp_path):
    with pytest.raises(TargetLoadError, match="command not found"):
        run_target(Command("no-such-program-ikcheck --flag"), robot, indexed_poses(1))
    script = tmp_path / "not_executable.sh"
    script.write_text("#!/bin/sh\n")
    with pytest.raises(TargetLoadError, match="cannot start"):
        run_target(Command([str(script)]), robot, indexed_poses(1))


def test_a_forged_load_report_is_garbage_not_an_error_of_ikcheck(robot):
    """An R_LOADED of the tested code's own, ahead of the worker's, nested too deeply for
    json (it raised RecursionError out of ``run_target``: in grade, an "internal error in
    ikcheck" row the submission chose): the worker's own R_LOADED then comes as garbage
    on the channel, a crash of the call awaited, and the restarted worker answers."""
    run, _ = run_file("forges_loaded", robot)
    assert [o.status for o in run.outcomes] == ["crash"] + ["ok"] * 5, run.outcomes
    assert "wrote garbage to ikcheck's result channel" in run.outcomes[0].message
    assert_good_rows(run, bad=lambda i: i == 0)


def test_the_global_random_generators_start_from_the_same_seed_every_run(robot, tmp_path):
    """``random`` and numpy's legacy global state (random restarts of a numerical IK) are
    seeded in every call process, also after a restart (pose 2 ends the process): two runs
    give the same answers, so the same score. (Before, each import seeded them from the
    operating system: two runs differed.)"""
    marker = tmp_path / "crashed"
    (tmp_path / "draws.py").write_text(f"MARKER = {str(marker)!r}\n" + textwrap.dedent("""
        import os
        import random
        import numpy as np

        def ik(T):
            if round(T[0, 3]) == 2 and not os.path.exists(MARKER):
                open(MARKER, "w").close()
                os._exit(3)
            return [[random.random(), np.random.uniform(), 0, 0, 0, 0]]
    """))
    runs = []
    for _ in range(2):
        run = run_target(f"{tmp_path}/draws.py", robot, indexed_poses(5), timeout=CALL_LIMIT)
        marker.unlink()
        assert [o.status for o in run.outcomes] == ["ok", "ok", "crash", "ok", "ok"]
        runs.append([o.solutions.tolist() for o in run.outcomes if o.status == "ok"])
    assert runs[0] == runs[1]
