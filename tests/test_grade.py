"""ikcheck grade: discovery, cache keys, scores and CSV, isolation, reproducibility, resuming."""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from ikcheck import load_robot
from ikcheck.cli import main
from ikcheck.errors import IkcheckError
from ikcheck.grading.cache import GradeCache, grade_key
from ikcheck.grading.results import COUNTERS, CSV_COLUMNS
from ikcheck.grading.run import GradeOptions, discover, grade
from ikcheck.sandbox.proctree import descendants, kill_tree
from ikcheck.verification.options import VerifyOptions

SUBMISSIONS = Path(__file__).parent / "submissions"
#: The correct and buggy student samples are graded straight from samples/ (copied in
#: at test time, not kept twice in the repository).
SAMPLES = Path(__file__).parent.parent / "samples"
CORRECT = SAMPLES / "puma560_ik.py"


#: The submissions that never finish on their own: graded apart, with short bounds
#: (their verdicts are the same whatever the bounds and the load).
ENDLESS = ("hangs.py", "prints_forever.py")


def _submissions_folder(folder: Path) -> Path:
    """tests/submissions (but the `ENDLESS` ones) plus the samples: the folder the grade
    tests run on."""
    shutil.copytree(SUBMISSIONS, folder, ignore=shutil.ignore_patterns(*ENDLESS))
    puma_buggy = [p for p in sorted(SAMPLES.glob("buggy_*.py")) if "_ur5_" not in p.name]
    for path in [CORRECT, *puma_buggy]:
        shutil.copy(path, folder / path.name)
    shutil.copy(CORRECT, folder / "folder_student" / "solver.py")
    return folder


PUMA = load_robot("puma560")
#: A wait for something that must happen (a process starting or dying) gives up after
#: this (s), ten times what a loaded 2-core machine needs; it only catches a hang.
NO_HANG = 60.0


# ------------------------------------------------------------------ discovery


def _touch(path: Path, text: str = "def ik(T):\n    return []\n") -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_discover_files_and_folders_sorted_skipping_hidden_and_underscore(tmp_path):
    _touch(tmp_path / "bob.py")
    _touch(tmp_path / "alice" / "ik.py")
    _touch(tmp_path / "alice" / "helper.py")
    _touch(tmp_path / "alice" / "__pycache__" / "helper.cpython-311.pyc", "x")
    _touch(tmp_path / "_private.py")
    _touch(tmp_path / ".hidden.py")
    _touch(tmp_path / "_lib" / "ik.py")
    _touch(tmp_path / "notes.txt", "not a submission")
    (tmp_path / "empty").mkdir()
    subs, skipped = discover(tmp_path)
    assert [s.name for s in subs] == ["alice", "bob"]
    assert skipped == ["empty"]
    alice = subs[0]
    assert alice.entry == tmp_path.resolve() / "alice" / "ik.py"
    assert [f.name for f in alice.files] == ["helper.py", "ik.py"]  # no bytecode


def test_discover_other_entry_file(tmp_path):
    _touch(tmp_path / "carol" / "solution.py")
    _touch(tmp_path / "dave" / "ik.py")
    subs, skipped = discover(tmp_path, entry="solution.py")
    assert [s.name for s in subs] == ["carol"]
    assert skipped == ["dave"]


@pytest.mark.parametrize("entry", ["ik", "sub/ik.py", ".ik.py"])
def test_discover_refuses_bad_entry_name(tmp_path, entry):
    with pytest.raises(IkcheckError, match="--file"):
        discover(tmp_path, entry=entry)


def test_discover_refuses_missing_folder_and_name_clash(tmp_path):
    with pytest.raises(IkcheckError, match="no such folder"):
        discover(tmp_path / "nope")
    _touch(tmp_path / "eve.py")
    _touch(tmp_path / "eve" / "ik.py")
    with pytest.raises(IkcheckError, match="two submissions named eve"):
        discover(tmp_path)


# ------------------------------------------------------------------ cache keys


def _key(folder: Path, name: str, **options) -> str:
    sub = {s.name: s for s in discover(folder)[0]}[name]
    return grade_key(sub.describe(), PUMA.to_dict(), GradeOptions(**options).key(), "code")


def test_key_follows_files_robot_and_options(tmp_path):
    _touch(tmp_path / "a" / "ik.py")
    _touch(tmp_path / "a" / "helper.py", "X = 1\n")
    k0 = _key(tmp_path, "a")
    assert _key(tmp_path, "a") == k0
    # bytecode and hidden files are not part of the submission
    _touch(tmp_path / "a" / "__pycache__" / "ik.cpython-311.pyc", "junk")
    _touch(tmp_path / "a" / ".DS_Store", "junk")
    assert _key(tmp_path, "a") == k0
    for opts in (
        {"seed": 1},
        {"samples": 3},
        {"timeout": 1.0},
        {"memory_mb": 100},
        {"tol_rotation": 1e-5},
        {"function": "solve"},
        {"submission_timeout": 5.0},
    ):
        assert _key(tmp_path, "a", **opts) != k0, opts
    _touch(tmp_path / "a" / "helper.py", "X = 2\n")
    assert _key(tmp_path, "a") != k0
    sub = discover(tmp_path)[0][0]
    ur5 = load_robot("ur5")
    assert grade_key(sub.describe(), ur5.to_dict(), GradeOptions().key(), "code") != _key(
        tmp_path, "a"
    )
    # another ikcheck (its code fingerprint) never reuses a result
    keys = {grade_key(sub.describe(), PUMA.to_dict(), GradeOptions().key(), code) for code in "ab"}
    assert len(keys) == 2


@pytest.mark.parametrize(
    "bad",
    [
        {"samples": 0},
        {"seed": -1},
        {"timeout": 0},
        {"memory_mb": True},
        {"submission_timeout": float("inf")},
        {"function": "1x"},
    ],
)
def test_grade_options_refuse_bad_values(bad):
    with pytest.raises(IkcheckError, match=next(iter(bad))):
        GradeOptions(**bad)


def test_cache_roundtrip_and_broken_entries_are_misses(tmp_path):
    cache = GradeCache(tmp_path / "c")
    assert cache.get("k") is None
    cache.put("k", {"submission": "a", "passed": True})
    assert cache.get("k") == {"submission": "a", "passed": True}
    (tmp_path / "c" / "k.json").write_text("{not json")
    assert cache.get("k") is None
    (tmp_path / "c" / "k.json").write_text(json.dumps({"key": "other", "result": {}}))
    assert cache.get("k") is None
    assert [p.name for p in (tmp_path / "c").iterdir()] == ["k.json"]  # no temporary left


# ------------------------------------------------------------------ process trees


def test_kill_tree_reaches_other_sessions():
    code = (
        "import subprocess, time\n"
        "subprocess.Popen(['sleep', '300'], start_new_session=True)\n"
        "time.sleep(300)\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", code], start_new_session=True)
    deadline = time.monotonic() + NO_HANG
    while not descendants(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.02)
    kids = descendants(proc.pid)
    assert kids
    kill_tree(proc.pid)
    assert proc.wait(timeout=NO_HANG) == -9
    assert _all_gone(kids)


def _all_gone(pids) -> bool:
    """Whether every process of ``pids`` has ended (or is a zombie) within `NO_HANG`: a
    killed process takes a moment to die on a loaded machine."""
    deadline = time.monotonic() + NO_HANG
    while time.monotonic() < deadline:
        if all(not os.path.exists(f"/proc/{p}") or _zombie(p) for p in pids):
            return True
        time.sleep(0.02)
    return False


def _zombie(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] == "Z"
    except OSError:
        return True


# ------------------------------------------------------------------ the test folder, end to end

#: Small, same for every run: 97 cases per submission on the PUMA 560. No bound comes
#: near what a submission that finishes needs (about 1 s each idle, 4 s with five busy
#: processes per core), so no verdict depends on the machine's load.
FAST = [
    "--samples",
    "1",
    "--timeout",
    "30",
    "--load-timeout",
    "30",
    "--memory-mb",
    "512",
    "--submission-timeout",
    "300",
]

#: What each row of tests/submissions must say: passed, and a check of its object.
EXPECTED = {
    "buggy_atan": (
        False,
        lambda o: o["totals"]["wrong_solutions"] > 0 and o["totals"]["original_missing"] > 0,
    ),
    "buggy_duplicates": (False, lambda o: _only(o, "duplicates")),
    "buggy_elbow_sign": (
        False,
        lambda o: (
            o["totals"]["wrong_solutions"] > 0
            and all(q["failures"] == 0 for q in o["quadrants"] if q["signs"][2] == "+")
        ),
    ),
    "buggy_missing_flip": (False, lambda o: _only(o, "missing_configurations", "original_missing")),
    "buggy_singularity": (False, lambda o: _only(o, "invalid_outputs")),
    # the poses beyond reach answered (not those inside the shoulder offset): that share of
    # the unreachable group lost, nothing else
    "buggy_unreachable": (
        False,
        lambda o: (
            _only(o, "unreachable_with_solutions")
            and [d["cause"] for d in o["score_detail"]["deductions"]] == ["unreachable"]
            and 90 < o["score"] < 100
        ),
    ),
    "eats_memory": (
        False,
        lambda o: _only(o, "crashes") and "MemoryError" in json.dumps(o["failures"]),
    ),
    "exits_at_call": (
        False,
        lambda o: _only(o, "crashes") and o["totals"]["crashes"] == o["totals"]["cases"],
    ),
    "exits_at_import": (False, lambda o: "error" in o and "load" in o["error"]),
    "folder_student": (True, lambda o: o["score"] == 100.0),
    "puma560_ik": (True, lambda o: o["score"] == 100.0 and o["reason"] == ""),
    "syntax_error": (False, lambda o: "error" in o and "syntax" in o["error"].lower()),
}


def _only(obj: dict, *counters: str) -> bool:
    """The object fails exactly on ``counters`` (each > 0, every other counter 0)."""
    t = obj["totals"]
    return all((t[c] > 0) == (c in counters) for c in COUNTERS)


def _grade(folder: Path, *args: str, helper: Path = CORRECT) -> tuple[int, str]:
    """``ikcheck grade puma560 FOLDER`` with the correct sample as the course helper (the
    buggy samples import it)."""
    helper = ["--helper", str(helper)]
    result = CliRunner().invoke(
        main, ["grade", "puma560", str(folder), *FAST, *helper, *args], catch_exceptions=False
    )
    return result.exit_code, result.output


@pytest.fixture(scope="module", autouse=True)
def _stable_code_fingerprint():
    """Teammates edit ikcheck while these tests run; the cache tests are about the
    submissions' files, so the checker's own fingerprint is held fixed in this process."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr("ikcheck.grading.run.code_fingerprint", lambda: "test-fingerprint")
        yield


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    """tests/submissions graded with --jobs 2 into a fresh cache: (folder, files, output)."""
    tmp = tmp_path_factory.mktemp("grade")
    folder = _submissions_folder(tmp / "submissions")
    code, output = _grade(
        folder, "--jobs", "2", "--json", str(tmp / "a.json"), "--csv", str(tmp / "a.csv")
    )
    assert code == 1, output
    return folder, tmp, output


def test_every_row_right(graded):
    folder, tmp, output = graded
    objs = json.loads((tmp / "a.json").read_text())
    assert [o["submission"] for o in objs] == sorted(EXPECTED)
    for obj in objs:
        passed, check = EXPECTED[obj["submission"]]
        assert obj["passed"] is passed, obj["submission"]
        expects_error = obj["submission"] in ("exits_at_import", "syntax_error")
        assert ("error" in obj) == expects_error, (obj["submission"], obj.get("error"))
        assert check(obj), (obj["submission"], obj.get("totals"), obj.get("error"))
        assert 0.0 <= obj["score"] <= 100.0
        assert (obj["score"] == 100.0) == passed or "error" in obj
        if "error" in obj:  # what a row without a report still says (+ its confinement)
            assert [k for k in obj if k != "confinement"] == [
                "submission",
                "robot",
                "passed",
                "seed",
                "tolerances",
                "error",
                "score",
                "score_detail",
                "rubric",
                "reason",
            ]
            assert (obj["robot"], obj["seed"], obj["score"]) == ("PUMA 560", 0, 0.0)
        else:
            assert {"robot", "seed", "totals", "quadrants", "checks", "failures"} <= set(obj)
            assert "timing" not in obj
    for name in EXPECTED:
        assert name in output


#: The correct sample, but for a few poses (x > 0.6 m) where a call sleeps 1000 s.
SLEEPS_SOMETIMES = """\
import time

from solver import ik as _correct


def ik(T):
    if T[0, 3] > 0.6:
        time.sleep(1000)
    return _correct(T)
"""


def test_endless_submissions_are_cut_and_their_rows_not_cached(tmp_path):
    """hangs.py never returns from ik (and starts a stray process), prints_forever.py
    never ends its import: the bounds cut them, whatever the load. A hang costs its
    --submission-timeout, not 97 calls x --timeout (its row says so); the endless import
    its --load-timeout, which fires long before the submission's bound (2 s against 60 s:
    room for any start-up); a call that sleeps 1000 s its --timeout. A row a clock
    decided is not cached: a slow submission cut on a loaded machine is graded again on
    the next run."""
    sleeper = tmp_path / "sleeps_sometimes" / "sleeps_sometimes"  # a folder submission
    sleeper.mkdir(parents=True)
    shutil.copy(CORRECT, sleeper / "solver.py")
    (sleeper / "ik.py").write_text(SLEEPS_SOMETIMES)
    cases = {
        "sleeps_sometimes": (["--timeout", "0.5"], None),
        "hangs": (["--timeout", "1", "--submission-timeout", "2"], "timed out after 2 s"),
        "prints_forever": (
            ["--load-timeout", "2", "--submission-timeout", "60"],
            "loading took more than 2 s (load timeout)",
        ),
    }
    # the stray process hangs.py starts, named for this run alone (another suite on the
    # machine runs hangs.py too)
    stray = f"987.{os.getpid()}"
    for name, (bounds, words) in cases.items():
        folder = tmp_path / name
        if words is not None:
            folder.mkdir()
            text = (SUBMISSIONS / f"{name}.py").read_text().replace("987.654", stray)
            (folder / f"{name}.py").write_text(text)
        for run in ("a", "b"):  # the second run grades it again: nothing was cached
            code, output = _grade(folder, *bounds, "--timings", "--json", str(tmp_path / run))
            assert code == 1, output
            (obj,) = json.loads((tmp_path / run).read_text())
            assert obj["passed"] is False and obj["run"]["cached"] is False, obj
            if words is None:
                assert _only(obj, "timeouts"), obj["totals"]
            else:
                assert words in obj["error"], obj
    # nothing any submission started is still running (hangs.py starts this one)
    strays = [
        p for p in os.listdir("/proc") if p.isdigit() and _cmdline(int(p)) == f"sleep {stray} "
    ]
    assert _all_gone([int(p) for p in strays])


def _cmdline(pid: int) -> str:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as fh:
            return fh.read().replace(b"\0", b" ").decode()
    except OSError:
        return ""


def test_byte_identical_across_jobs_and_fresh_runs(graded):
    folder, tmp, _ = graded
    code, out = _grade(
        folder, "--jobs", "1", "--fresh", "--json", str(tmp / "b.json"), "--csv", str(tmp / "b.csv")
    )
    assert code == 1
    assert "cached" not in out
    assert (tmp / "b.json").read_bytes() == (tmp / "a.json").read_bytes()
    assert (tmp / "b.csv").read_bytes() == (tmp / "a.csv").read_bytes()


def test_cache_reuse_and_a_changed_file_regraded(graded):
    folder, tmp, _ = graded
    code, _ = _grade(
        folder,
        "--jobs",
        "2",
        "--timings",
        "--json",
        str(tmp / "c.json"),
        "--csv",
        str(tmp / "c.csv"),
    )
    assert code == 1
    runs = json.loads((tmp / "c.json").read_text())
    assert all(o["run"]["cached"] for o in runs)
    assert [{k: v for k, v in o.items() if k != "run"} for o in runs] == json.loads(
        (tmp / "a.json").read_text()
    )
    # --timings adds the per-call time columns (empty: every row is cached) and nothing else
    timed = list(csv.reader(io.StringIO((tmp / "c.csv").read_text())))
    assert timed[0][-3:] == ["call_us_median", "call_us_p95", "call_us_max"]
    assert all(row[-3:] == ["", "", ""] for row in timed[1:])
    plain = (tmp / "a.csv").read_text()
    assert [row[:-3] for row in timed] == list(csv.reader(io.StringIO(plain)))
    # a comment added to the folder's correct sample: it alone is re-graded (the buggy ones
    # import the course helper, never a classmate's file)
    with open(folder / "puma560_ik.py", "a") as fh:
        fh.write("# late change\n")
    _grade(folder, "--jobs", "2", "--timings", "--json", str(tmp / "d.json"))
    regraded = sorted(
        o["submission"] for o in json.loads((tmp / "d.json").read_text()) if not o["run"]["cached"]
    )
    assert regraded == ["puma560_ik"]
    d = [
        {k: v for k, v in o.items() if k != "run"} for o in json.loads((tmp / "d.json").read_text())
    ]
    assert d == json.loads((tmp / "a.json").read_text())
    # a changed course helper: every submission is re-graded
    helper = tmp / "helper" / CORRECT.name
    helper.parent.mkdir()
    helper.write_text(CORRECT.read_text() + "# late change\n")
    _grade(folder, "--jobs", "2", "--timings", "--json", str(tmp / "e.json"), helper=helper)
    e = json.loads((tmp / "e.json").read_text())
    assert not any(o["run"]["cached"] for o in e)


def test_a_submission_is_graded_the_same_alone(graded, tmp_path):
    folder, tmp, _ = graded
    shutil.copy(CORRECT, tmp_path / "puma560_ik.py")
    code, _ = _grade(tmp_path, "--no-cache", "--json", str(tmp_path / "alone.json"))
    assert code == 0
    alone = json.loads((tmp_path / "alone.json").read_text())
    among = [o for o in json.loads((tmp / "a.json").read_text()) if o["submission"] == "puma560_ik"]
    assert alone == among


# ------------------------------------------------------------------ usage, output streams


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["puma560", "{tmp}/nope"], "Error: {tmp}/nope: no such folder"),
        (
            ["puma560", "{tmp}"],
            "Error: {tmp}: no submissions (expected NAME.py files or NAME/ik.py folders)",
        ),
        (["nosuchrobot", "{tmp}"], "Error: nosuchrobot: no such robot file"),
        (
            ["puma560", "{tmp}", "--file", "sub/ik.py"],
            "Error: --file sub/ik.py: expected a file name",
        ),
        (
            ["puma560", "{tmp}", "--json", "-", "--csv", "-"],
            "Error: --json - and --csv -: only one",
        ),
        (["puma560", "{tmp}", "--function", "not a name"], "Error: function must be a Python name"),
        (["puma560", "{tmp}", "--submission-timeout", "0"], "Usage:"),
    ],
)
def test_bad_usage_exit_2(invoke, tmp_path, args, message):
    (tmp_path / "notes.txt").write_text("no submissions here")
    result = invoke("grade", *[a.format(tmp=tmp_path) for a in args])
    assert result.exit_code == 2
    assert result.stderr.startswith(message.format(tmp=tmp_path)), result.stderr
    assert "Traceback" not in result.stderr


def test_json_to_stdout_alone_and_skipped_folder_named(invoke, tmp_path):
    shutil.copy(CORRECT, tmp_path / "alice.py")
    (tmp_path / "bob").mkdir()  # no ik.py: not a submission, said on stderr
    result = invoke("grade", "puma560", str(tmp_path), *FAST, "--no-cache", "--json", "-")
    assert result.exit_code == 0, result.stderr
    objs = json.loads(result.stdout)
    assert [(o["submission"], o["passed"], o["score"]) for o in objs] == [("alice", True, 100.0)]
    assert "skipped bob/: no ik.py in it" in result.stderr
    assert "alice" in result.stderr  # the table
    assert not (tmp_path / ".ikcheck-cache").exists()
    cache = tmp_path.parent / f"{tmp_path.name}-cache"
    result = invoke(
        "grade", "puma560", str(tmp_path), *FAST, "--cache-dir", str(cache), "--csv", "-"
    )
    assert result.stdout.splitlines()[0] == ",".join(CSV_COLUMNS)
    assert result.stdout.splitlines()[1].startswith("alice,true,100.0,107,")
    assert len(list(cache.glob("*.json"))) == 1
    assert not (tmp_path / ".ikcheck-cache").exists()


@pytest.mark.parametrize("columns", [80, 160])
def test_table_fits_the_console_and_reasons_stay_whole(invoke, tmp_path, columns):
    """On a narrow console the reasons are listed under the table, one whole line each
    (a folded reason column was a dozen characters wide); on a wide one they are in it."""
    shutil.copy(SAMPLES / "buggy_duplicates.py", tmp_path / "bob.py")
    shutil.copy(CORRECT, tmp_path / "alice.py")
    env = {"COLUMNS": str(columns), "NO_COLOR": "1", "TERM": "dumb"}
    args = ["grade", "puma560", str(tmp_path), *FAST, "--no-cache", "--helper", str(CORRECT)]
    result = invoke(*args, "--json", str(tmp_path / "out.json"), env=env)
    assert result.exit_code == 1, result.stderr
    objs = {o["submission"]: o for o in json.loads((tmp_path / "out.json").read_text())}
    assert objs["bob"]["reason"].startswith("-") and objs["alice"]["reason"] == ""
    lines = result.stdout.splitlines()
    assert max(len(line) for line in lines) <= columns
    header = next(line for line in lines if "┃ submission" in line)
    if columns < 110:
        assert "reason" not in header
        listed = " ".join(line.strip() for line in lines[lines.index(header) :])
        assert "bob: " + objs["bob"]["reason"] in listed
        assert "alice:" not in listed  # nothing to say of a full score
    else:
        assert "reason" in header


# ------------------------------------------------------------------ isolation details


PROBE = """\
import os
import socket


def ik(T, robot):
    with open("scratch.txt", "w") as fh:
        fh.write("a stray file")
    try:
        socket.create_connection(("192.0.2.1", 9), timeout=0.5)
        net = "reached"
    except OSError as exc:
        net = f"errno {exc.errno}"
    raise RuntimeError(f"cwd={os.getcwd()} net={net}")
"""


def test_submission_runs_in_a_temporary_folder_without_network(tmp_path):
    (tmp_path / "probe.py").write_text(PROBE)
    code, _ = _grade(tmp_path, "--no-cache", "--json", str(tmp_path / "out.json"))
    assert code == 1
    (obj,) = json.loads((tmp_path / "out.json").read_text())
    assert obj["totals"]["crashes"] == obj["totals"]["cases"]
    message = obj["failures"][0]["message"]
    assert "cwd=<tmp>/" in message  # the worker's own folder, shown run-independently
    assert "net=reached" not in message
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.json", "probe.py"]


def test_interrupted_run_keeps_finished_results(tmp_path):
    folder = tmp_path / "subs"
    folder.mkdir()
    shutil.copy(CORRECT, folder / "a_first.py")
    shutil.copy(SUBMISSIONS / "hangs.py", folder / "b_hangs.py")
    args = [
        sys.executable,
        "-m",
        "ikcheck",
        "grade",
        "puma560",
        str(folder),
        *FAST,
        "--jobs",
        "1",
    ]
    # SIGINT as a terminal sends it, whatever this process inherited: a suite started in
    # the background (`nohup ... &`) ignores SIGINT, and so would grade.
    proc = subprocess.Popen(
        args,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        cache = folder / ".ikcheck-cache"
        deadline = time.monotonic() + NO_HANG
        while not (cache.is_dir() and any(cache.glob("*.json"))) and time.monotonic() < deadline:
            time.sleep(0.05)
        while not descendants(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.05)  # b_hangs's worker starts just after a_first is cached
        time.sleep(0.5)  # b_hangs is running now (it hangs for --submission-timeout, 300 s)
        workers = descendants(proc.pid)
        assert workers
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=NO_HANG)
    finally:
        if proc.poll() is None:  # never leave it running (its pipes) for a later test
            kill_tree(proc.pid)
            proc.communicate()
    assert proc.returncode == 130, err.decode()
    assert b"interrupted" in err
    assert _all_gone(workers)
    # what finished is in the cache, complete; nothing half-written
    entries = [json.loads(p.read_text()) for p in sorted(cache.iterdir())]
    assert [(e["result"]["submission"], e["result"]["passed"]) for e in entries] == [
        ("a_first", True)
    ]


def test_interrupt_before_the_last_result_is_collected_keeps_it(tmp_path, monkeypatch):
    """The scheduler starts the next worker before it collects the one that ended: an
    interrupt in between (here raised by ``on_start`` of the next) still caches the ended
    one's result, kills the new one, and leaves no folder of either behind."""
    folder = tmp_path / "subs"
    folder.mkdir()
    shutil.copy(CORRECT, folder / "a_first.py")
    shutil.copy(SUBMISSIONS / "hangs.py", folder / "b_hangs.py")
    cache = tmp_path / "cache"
    started = []

    def on_start(name: str) -> None:
        started.append(name)
        if name == "b_hangs":
            raise KeyboardInterrupt

    temp = tmp_path / "temp"  # the grader's own folders (workers', template's)
    temp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(temp))
    ours = set(descendants(os.getpid()))
    options = GradeOptions(samples=1, load_timeout=120)
    with pytest.raises(KeyboardInterrupt):
        grade(PUMA, folder, options=options, jobs=1, cache_dir=cache, on_start=on_start)
    assert started == ["a_first", "b_hangs"]
    entries = [json.loads(p.read_text()) for p in sorted(cache.iterdir())]
    assert [(e["result"]["submission"], e["result"]["passed"]) for e in entries] == [
        ("a_first", True)
    ]
    assert not list(temp.iterdir())
    assert set(descendants(os.getpid())) <= ours


def test_grading_worker_reaps_what_it_killed():
    """``_reap_children`` (the grading worker's end): every ended child is reaped, so its
    CPU time reaches the grader's ``RUSAGE_CHILDREN``; one that does not end is left after
    the given seconds, not waited for forever."""
    code = (
        "import os, signal, sys, time\n"
        "from ikcheck.grading.run import _reap_children\n"
        "kids = [os.fork() or os._exit(0) for _ in range(3)]\n"
        "stuck = os.fork()\n"
        "if stuck == 0:\n"
        "    time.sleep(60); os._exit(0)\n"
        "time.sleep(0.2)\n"
        "_reap_children(0.05)\n"
        "print(os.waitpid(-1, os.WNOHANG))\n"  # only the stuck one is left
        "os.kill(stuck, signal.SIGKILL)\n"
        "_reap_children(30)\n"
        "try:\n"
        "    os.waitpid(-1, os.WNOHANG)\n"
        "except ChildProcessError:\n"
        "    print('none left')\n"
        "_reap_children(0.0)\n"  # no child at all: returns at once
        "print('done')\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.stdout.splitlines() == ["(0, 0)", "none left", "done"], done.stderr


# ------------------------------------------------------------ hopeless runs, confinement words


def test_an_always_hanging_submission_is_judged_and_its_row_says_confined(tmp_path):
    """verify gives up after five timeouts in a row, well within --submission-timeout: the
    row has a report (every case a timeout, the reason why), its confinement report, and
    the table says "confined" instead of the "not confined" of a row killed from outside."""
    folder = tmp_path / "class"
    folder.mkdir()
    hang = "import time\n\n\ndef ik(T, robot):\n    time.sleep(1000)\n"
    (folder / "always_hangs.py").write_text(hang)
    shutil.copy(CORRECT, folder / "correct.py")
    args = ["grade", "puma560", str(folder), "--samples", "1", "--timeout", "0.3"]
    result = CliRunner().invoke(main, [*args, "--no-cache", "--json", str(tmp_path / "g.json")])
    assert result.exit_code == 1, result.output
    hangs, correct = json.loads((tmp_path / "g.json").read_text())
    assert "error" not in hangs and hangs["totals"]["timeouts"] == hangs["totals"]["cases"]
    assert hangs["stopped_early"]["calls_made"] == 5
    assert hangs["confinement"] == correct["confinement"]
    from ikcheck.cli.grade import confinement_words

    word = confinement_words(correct["confinement"])[0]
    table = [ln for ln in result.output.splitlines() if ln.startswith("│")]
    rows = [ln for ln in table if "always_hangs" in ln or "correct" in ln]
    assert len(rows) == 2 and all(f" {word} " in ln for ln in rows)
    assert "not confined" not in result.output


def test_confinement_words_read_right():
    from ikcheck.cli.grade import confinement_lines, confinement_words
    from ikcheck.sandbox.confine import PROTECTIONS, unconfined_report

    full = dict.fromkeys(PROTECTIONS, True)
    assert confinement_words(full) == ("confined", "confined (" + ", ".join(PROTECTIONS) + ")")
    part = {**full, "filesystem": False, "notes": ["no landlock in this kernel"]}
    assert confinement_words(part) == (
        "partly",
        "partly confined: filesystem off (no landlock in this kernel)",
    )
    assert confinement_words(unconfined_report("confinement failed: boom")) == (
        "no",
        "not confined (confinement failed: boom)",
    )
    assert confinement_words(full, requested=False) == ("no", "not confined (--no-confine)")
    cell, text = confinement_words(None)
    assert cell == "unknown" and "not confined" not in text and "stopped from outside" in text
    rows = [{"submission": "a", "confinement": full}, {"submission": "b"}]
    lines = confinement_lines(rows)
    assert lines[0].startswith("confinement of a: confined") and "confinement of b: " in lines[1]
    assert confinement_lines(rows[:1]) == [f"confinement: {confinement_words(full)[1]}"]


# ------------------------------------------------------------ shared cases, workers started ahead


@pytest.mark.parametrize(
    "names",
    [{}, {"solutions": "one", "start": "near:0.1"}, {"tol_translation": 1e-4}],
    ids=["all", "one-near", "tolerance"],
)
def test_shared_cases_are_those_each_worker_would_sample_and_give_the_same_report(names):
    """grade samples, solves and judges once (``shared_cases``); a report on those cases,
    with that judging, equals the one verify makes when it does all three itself, to the
    last number, whatever options the judging depends on."""
    import pickle

    from ikcheck.grading.run import shared_cases
    from ikcheck.verification.report import deterministic
    from ikcheck.verification.run import verify

    options = GradeOptions(samples=1, **names)
    cases, reference, judging = pickle.loads(shared_cases(PUMA, options))
    alone = verify(PUMA, f"{CORRECT}:ik", samples=1, **names)
    shared = verify(
        PUMA, f"{CORRECT}:ik", samples=1, cases=cases, reference=reference, judging=judging,
        **names,
    )  # fmt: skip
    assert json.dumps(deterministic(shared)) == json.dumps(deterministic(alone))
    with pytest.raises(IkcheckError, match="reference needs the cases"):
        verify(PUMA, f"{CORRECT}:ik", samples=1, reference=reference)
    with pytest.raises(IkcheckError, match="judging needs the cases and reference"):
        verify(PUMA, f"{CORRECT}:ik", samples=1, cases=cases, judging=judging)


def test_a_shared_judging_is_the_one_verify_makes():
    """The judging grade hands each worker (``case_judging``) is, field by field and bit
    for bit, what verify's checks compute for those cases and options themselves."""
    import numpy as np

    from ikcheck.solver.reference import solve
    from ikcheck.verification.checks import _StreamingChecks
    from ikcheck.verification.run import case_judging
    from ikcheck.verification.sampling import build_cases

    cases = build_cases(PUMA, 1, 0, solve=solve)
    reference = solve(PUMA, cases.T)
    for names, radius in (({}, 0.0), ({"solutions": "one", "start": "near:0.2"}, 0.2)):
        given = vars(case_judging(PUMA, cases, reference, **names))
        opts = VerifyOptions(**names)
        own = vars(
            _StreamingChecks(
                PUMA, cases, reference, opts.tol_translation, opts.tol_rotation,
                solutions=opts.solutions, near_radius=radius,
            ).judging
        )  # fmt: skip
        assert given.keys() == own.keys()
        for key, value in own.items():
            if value is None:
                assert given[key] is None, key
            else:
                a, b = np.asarray(given[key]), np.asarray(value)
                assert (a.dtype, a.shape, a.tobytes()) == (b.dtype, b.shape, b.tobytes()), key


def test_workers_started_ahead_are_all_gone_after_the_run(tmp_path, monkeypatch):
    """grade starts the next grading workers while others run (they import, then wait for
    a submission on their stdin); after a run none is left, nor its folder, and each row
    is right; an interrupted run kills the one waiting for a submission too."""
    import tempfile

    from ikcheck.grading.run import grade

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # the workers' folders
    folder = tmp_path / "class"
    folder.mkdir()
    for name in ("a", "b", "c"):
        shutil.copy(CORRECT, folder / f"{name}.py")
    options = GradeOptions(samples=1)

    def left() -> list[str]:
        mine = [p for p in os.listdir("/proc") if p.isdigit() and str(tmp_path) in _cmdline(int(p))]
        return mine + [str(p) for p in tmp_path.glob("ikcheck-grade-*")]

    for jobs in (1, 2):
        results = grade(PUMA, folder, options=options, jobs=jobs, use_cache=False)
        assert [(r.name, r.obj["passed"]) for r in results] == [(n, True) for n in "abc"]
        assert left() == []

    def interrupt(result, done, total):
        raise KeyboardInterrupt  # after the first: b is running, c's worker waits

    with pytest.raises(KeyboardInterrupt):
        grade(PUMA, folder, options=options, jobs=1, use_cache=False, progress=interrupt)
    assert left() == []


def test_grade_options_carry_verify_options_and_keep_their_cache_key():
    """GradeOptions holds a VerifyOptions (given whole or by name, read by name); its cache
    key is the one earlier versions made (literal dicts from before the change), so the
    entries cached by them stay valid."""
    options = GradeOptions(samples=3, seed=2)
    assert options.verify == VerifyOptions(samples=3, seed=2)
    assert GradeOptions(VerifyOptions(samples=3, seed=2)) == options
    assert (options.samples, options.seed, options.timeout) == (3, 2, 2.0)
    assert dataclasses.replace(options, helpers=("h.py",)).verify == options.verify
    assert GradeOptions().key() == {
        "samples": 10,
        "seed": 0,
        "timeout": 2.0,
        "load_timeout": 30.0,
        "memory_mb": 2048,
        "tol_translation": 1e-06,
        "tol_rotation": 1e-06,
        "strict": False,
        "function": "ik",
        "submission_timeout": 300.0,
        "allow_network": False,
        "confine": True,
        "forbid": [],
    }
    other = GradeOptions(
        solutions="one", start="near:0.1", min_success=90, forbid=("b", "a"), strict=True
    )
    assert other.key() == {
        "samples": 10,
        "seed": 0,
        "timeout": 2.0,
        "load_timeout": 30.0,
        "memory_mb": 2048,
        "tol_translation": 1e-06,
        "tol_rotation": 1e-06,
        "strict": True,
        "solutions": "one",
        "start": "near:0.1",
        "min_success": 90.0,
        "function": "ik",
        "submission_timeout": 300.0,
        "allow_network": False,
        "confine": True,
        "forbid": ["a", "b"],
    }
    with pytest.raises(IkcheckError, match="grade sets verify's give_up itself"):
        GradeOptions(VerifyOptions(give_up=False))
    with pytest.raises(TypeError, match="total_timeout"):
        GradeOptions(total_timeout=3.0)
