"""The template that forks grading workers (``grading/template.py``, issue 21) hands the
tested code nothing a fresh grading worker would not have.

A probe submission (the correct sample plus a prelude, graded ``--no-confine`` so that it
can write) records, at import, everything its process inherited that a forked grading
worker could have passed on: environment, signal dispositions and mask, resource limits,
its descriptors, umask, priority, affinity, capabilities, seccomp and no_new_privs,
``sys.modules``, ``sys.path``, ``sys.flags``, the hash seed, the working folder; and, where
it may look (root), the descriptors of its grading worker. Its record under a forked
worker must equal its record under a fresh one (``IKCHECK_GRADE_TEMPLATE=0``), as this
user and as uid 65534. The test can fail: a template that carries state (an environment
variable, an ignored and a blocked signal, an open file, a cached temporary folder) and
forks its workers without `template.become_worker` hands that state on, and the probe
sees it; with `become_worker` it does not. The reference never reaches the tested code: a
fork of a process holding ikcheck (the "fork" kind of ``sandbox.target``) has it in
``sys.modules``; the tested code of a forked grading worker (a fresh interpreter) does not.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from test_grade import _cmdline, _zombie
from test_trusted_side import USERS, _grade, world  # noqa: F401 - world: a fixture

from ikcheck import load_robot
from ikcheck.grading import run as run_module
from ikcheck.grading import template as template_module
from ikcheck.grading.run import TEMPLATE_ENV, GradeOptions, grade
from ikcheck.model.kinematics import fk
from ikcheck.sandbox.proctree import descendants
from ikcheck.sandbox.target import run_target

pytestmark = pytest.mark.skipif(
    not sys.platform.startswith("linux") or not hasattr(os, "pidfd_open"),
    reason="the template needs Linux pidfds",
)

ROOT = Path(__file__).resolve().parent.parent
CORRECT = ROOT / "samples" / "puma560_ik.py"
PUMA = load_robot("puma560")

#: What the probe records (prepended to the correct sample; OUT: where it writes).
PROBE = """
import json as _json, os as _os, resource as _resource, sys as _sys


def _norm(text):
    import re

    text = re.sub(r"ikcheck-(target|grade|template)-[A-Za-z0-9_]+", "<tmp>", str(text))
    return re.sub(r"/proc/[0-9]+/", "/proc/<pid>/", text)


def _fds(pid):
    out = []
    try:
        names = sorted(_os.listdir(f"/proc/{pid}/fd"), key=int)
    except OSError:
        return None
    for name in names:
        try:
            target = _os.readlink(f"/proc/{pid}/fd/{name}")
        except OSError:
            continue
        kind = target.split(":")[0] if ":[" in target else target
        out.append(_norm(kind))
    return sorted(out)


def _status():
    keep = ("SigBlk", "SigIgn", "SigCgt", "NoNewPrivs", "Seccomp", "CapInh", "CapPrm",
            "CapEff", "CapBnd", "CapAmb", "Umask", "Cpus_allowed_list")
    with open("/proc/self/status") as f:
        rows = [ln.split(":", 1) for ln in f.read().splitlines() if ":" in ln]
    return {k: v.strip() for k, v in rows if k in keep}


def _record():
    limits = {n: _resource.getrlimit(getattr(_resource, n)) for n in dir(_resource)
              if n.startswith("RLIMIT_")}
    limits["RLIMIT_NPROC"] = limits["RLIMIT_NPROC"][1]  # the soft one: this user's tasks + 64
    grading_worker = int(open(f"/proc/{_os.getppid()}/stat").read().rsplit(")", 1)[1].split()[1])
    with open("/proc/self/oom_score_adj") as f:
        oom = f.read().strip()
    return {
        "env": {k: _norm(v) for k, v in sorted(_os.environ.items())},
        "status": _status(),
        "limits": limits,
        "fds": _fds("self"),
        "grading_worker_fds": _fds(grading_worker) if _os.geteuid() == 0 else None,
        "priority": _os.getpriority(_os.PRIO_PROCESS, 0),
        "oom_score_adj": oom,
        "modules": sorted(m for m in _sys.modules if not m.startswith("_ikcheck_target")),
        "path": [_norm(p) for p in _sys.path],
        "flags": repr(_sys.flags),
        "hash": hash("ikcheck"),
        "cwd": _norm(_os.getcwd()),
        "session_is_zygote": _os.getsid(0) == _os.getppid(),
        "ikcheck_loaded": any(m == "ikcheck" or m.startswith("ikcheck.") for m in _sys.modules),
    }


_RECORD = _record()
with open(OUT, "w") as _f:
    _json.dump(_RECORD, _f, sort_keys=True)
"""


def _probe(folder: Path, out: Path, name: str = "probe") -> None:
    text = CORRECT.read_text().replace("from __future__ import annotations\n", "")
    prelude = f"from __future__ import annotations\nOUT = {str(out)!r}\n"
    (folder / f"{name}.py").write_text(prelude + PROBE + text)


def _record(out: Path) -> dict:
    """What the probe recorded (less the switch itself, which differs on purpose)."""
    record = json.loads(out.read_text())
    record["env"].pop(TEMPLATE_ENV, None)
    return record


def _differences(a: dict, b: dict) -> list:
    """(key, subkey, a's value, b's value) of every difference of two records."""
    out = []
    for key in sorted(set(a) | set(b)):
        x, y = a.get(key), b.get(key)
        if isinstance(x, dict) and isinstance(y, dict):
            out += [
                (key, k, x.get(k), y.get(k))
                for k in sorted(set(x) | set(y))
                if x.get(k) != y.get(k)
            ]
        elif x != y:
            out.append((key, None, x, y))
    return out


# ------------------------------------------------------------------ results


def test_the_same_results_forked_and_fresh(tmp_path, monkeypatch):
    """Every row the same, to the byte, whether the workers are forked or fresh, and the
    template really forked them (its workers are its children)."""
    folder = tmp_path / "subs"
    folder.mkdir()
    for name in ("puma560_ik.py", "buggy_elbow_sign.py"):
        shutil.copy(ROOT / "samples" / name, folder / name)
    (folder / "crashes.py").write_text("def ik(T):\n    raise ValueError('no')\n")
    (folder / "exits.py").write_text("import os\nos._exit(3)\n")
    options = GradeOptions(samples=1)
    forked_pids = []
    real_fork = template_module.Template.fork

    def fork(self, *args):
        forked = real_fork(self, *args)
        forked_pids.append(forked.pid)
        return forked

    monkeypatch.setattr(template_module.Template, "fork", fork)
    forked = grade(PUMA, folder, options=options, jobs=2, use_cache=False)
    assert len(forked_pids) == 4
    monkeypatch.setenv(TEMPLATE_ENV, "0")
    fresh = grade(PUMA, folder, options=options, jobs=2, use_cache=False)
    assert len(forked_pids) == 4  # none forked
    assert [json.dumps(r.obj) for r in forked] == [json.dumps(r.obj) for r in fresh]


# ------------------------------------------------------------------ what the tested code gets


@pytest.mark.parametrize("user", USERS)
def test_the_tested_code_inherits_the_same_forked_and_fresh(world, user, monkeypatch):  # noqa: F811
    folder = world / "subs"
    folder.mkdir()
    records = {}
    for mode in ("1", "0"):
        out = world / f"record-{mode}.json"
        _probe(folder, out)
        out.touch()
        out.chmod(0o666)
        monkeypatch.setenv(TEMPLATE_ENV, mode)
        _, rows = _grade(folder, world, user, "--no-confine", "--no-cache")
        assert rows["probe"]["passed"], rows["probe"]
        records[mode] = _record(out)
    assert not _differences(records["1"], records["0"])
    assert not records["1"]["ikcheck_loaded"]


#: A template that holds state a fresh worker does not have, recorded after `FreshState`
#: (what the template was started with) and before it serves. With ``WEAK``, it forks its
#: workers without `become_worker`'s reset (only the working folder and stderr set).
LEAKY_TEMPLATE = """
import os, signal, tempfile
import ikcheck.grading.template as t
fresh = t.FreshState()
os.environ["IKCHECK_LEAK"] = "from the template"
signal.signal(signal.SIGUSR1, signal.SIG_IGN)
signal.pthread_sigmask(signal.SIG_BLOCK, [signal.SIGUSR2])
leaked = os.open({marker!r}, os.O_RDONLY)
os.set_inheritable(leaked, True)
tempfile.tempdir = {marker_dir!r}
if {weak!r}:
    def weak(control, work, env, fresh):
        os.chdir(work)
        os.dup2(os.open(os.path.join(control, "stderr.txt"), os.O_WRONLY), 2)
    t.become_worker = weak
t.serve(fresh)
"""


@pytest.mark.skipif(os.geteuid() != 0, reason="reads the grading worker's descriptors: root")
def test_state_of_the_template_reaches_the_tested_code_only_without_the_reset(
    tmp_path, monkeypatch
):
    folder = tmp_path / "subs"
    folder.mkdir()
    marker = tmp_path / "template-marker.txt"
    marker.write_text("the template's open file")
    options = GradeOptions(samples=1, confine=False)
    records = {}
    for mode in ("fresh", "reset", "weak"):
        out = tmp_path / f"record-{mode}.json"
        _probe(folder, out)
        code = LEAKY_TEMPLATE.format(
            marker=str(marker), marker_dir=str(tmp_path), weak=mode == "weak"
        )
        monkeypatch.setattr(template_module, "CODE", code + "# worker_main")
        monkeypatch.setenv(TEMPLATE_ENV, "0" if mode == "fresh" else "1")
        (row,) = grade(PUMA, folder, options=options, jobs=1, use_cache=False)
        assert row.obj["passed"], row.obj
        records[mode] = _record(out)
    assert not _differences(records["reset"], records["fresh"])
    weak = records["weak"]
    # the attack works on the weakened template: the probe sees its state
    assert weak["env"].get("IKCHECK_LEAK") == "from the template"
    usr1, usr2 = 1 << (signal.SIGUSR1 - 1), 1 << (signal.SIGUSR2 - 1)
    assert int(weak["status"]["SigIgn"], 16) & usr1
    assert int(weak["status"]["SigBlk"], 16) & usr2
    assert str(marker) in weak["grading_worker_fds"]
    assert str(marker) not in records["reset"]["grading_worker_fds"]
    assert not int(records["reset"]["status"]["SigIgn"], 16) & usr1
    assert not int(records["reset"]["status"]["SigBlk"], 16) & usr2


def test_the_reference_reaches_a_fork_of_ikcheck_but_not_the_graded_code(tmp_path):
    """A process forked from one holding ikcheck has it (the attack works there: this is
    why the tested code is never run in a fork of the template); the tested code of a
    forked grading worker does not."""

    def probe(T):  # a closure: run in a fork of this process
        return [[float(any(m.startswith("ikcheck") for m in sys.modules))] * 6]

    run = run_target(probe, PUMA, fk(PUMA, np.zeros((1, 6))))
    assert run.outcomes[0].solutions[0][0] == 1.0  # ikcheck is there, reference and all
    folder = tmp_path / "subs"
    folder.mkdir()
    out = tmp_path / "record.json"
    _probe(folder, out)
    (row,) = grade(PUMA, folder, options=GradeOptions(samples=1, confine=False), use_cache=False)
    assert row.obj["passed"]
    assert not _record(out)["ikcheck_loaded"]


# ------------------------------------------------------------------ the process tree


def _template_of(pid: int) -> int | None:
    for child in descendants(pid):
        try:
            with open(f"/proc/{child}/cmdline", "rb") as f:
                cmd = f.read()
            with open(f"/proc/{child}/stat", "rb") as f:
                ppid = int(f.read().rsplit(b")", 1)[1].split()[1])
        except (OSError, ValueError):
            continue
        if b"grading.template" in cmd and ppid == pid:
            return child
    return None


def test_a_worker_is_reaped_only_when_the_grader_says(tmp_path):
    """An ended worker stays a zombie of the template (its pid cannot be reused, so the
    grader's kill_tree never hits a stranger) until ``reap``."""
    tmp = tmp_path / "t"
    tmp.mkdir()
    template = template_module.Template(str(tmp), run_module._worker_env(tmp))
    try:
        control, work = tmp_path / "control", tmp_path / "work"
        control.mkdir()
        work.mkdir()
        (control / "stderr.txt").touch()
        # no request.pkl: the worker fails at once (its exit status says so)
        forked = template.fork(str(control), str(work), run_module._worker_env(work))
        deadline = time.monotonic() + 60
        while not forked.ended() and time.monotonic() < deadline:
            time.sleep(0.02)
        assert forked.returncode == 70
        with open(f"/proc/{forked.pid}/stat", "rb") as f:
            assert f.read().rsplit(b")", 1)[1].split()[0] == b"Z"  # not reaped
        assert forked.wait() == 70
        deadline = time.monotonic() + 60
        while os.path.exists(f"/proc/{forked.pid}") and time.monotonic() < deadline:
            time.sleep(0.02)
        assert not os.path.exists(f"/proc/{forked.pid}")  # reaped now
    finally:
        template.close()
    assert not tmp.exists()


def test_a_dead_template_costs_its_rows_only(tmp_path, monkeypatch):
    """The template killed while it serves: the submission running says its worker died,
    the ones after it are graded by fresh workers; the dead worker's pid, no longer held
    once its template is gone (init reaps it), is never signalled."""
    forked, killed = [], []
    real_fork, real_kill = template_module.Template.fork, run_module.kill_tree
    monkeypatch.setattr(
        template_module.Template, "fork", lambda *a: forked.append(real_fork(*a)) or forked[-1]
    )
    monkeypatch.setattr(
        run_module, "kill_tree", lambda pid, **k: killed.append(pid) or real_kill(pid, **k)
    )
    folder = tmp_path / "subs"
    folder.mkdir()
    (folder / "a_hangs.py").write_text("import time\ntime.sleep(300)\n")
    for name in ("b_ok.py", "c_ok.py"):
        shutil.copy(CORRECT, folder / name)

    def on_start(name: str) -> None:
        if name == "a_hangs":
            pid = _template_of(os.getpid())
            assert pid is not None
            os.kill(pid, signal.SIGKILL)

    options = GradeOptions(samples=1, load_timeout=120)
    rows = grade(PUMA, folder, options=options, jobs=1, use_cache=False, on_start=on_start)
    by_name = {r.name: r.obj for r in rows}
    assert "grading worker died" in by_name["a_hangs"]["error"], by_name["a_hangs"]
    assert by_name["b_ok"]["passed"] and by_name["c_ok"]["passed"]
    assert len(forked) == 1 and not forked[0].held
    assert forked[0].pid not in killed


def test_the_grader_kills_a_forked_workers_whole_tree(tmp_path):
    """A submission over its time bound: its forked worker, the tested code's worker and
    whatever that started are all gone afterwards (the same kill_tree as for a fresh one)."""
    folder = tmp_path / "subs"
    folder.mkdir()
    stray = f"986.{os.getpid()}"
    (folder / "hangs.py").write_text(
        "import subprocess, time\n"
        f"subprocess.Popen(['sleep', '{stray}'], start_new_session=True)\n"
        "time.sleep(300)\n"
    )
    options = GradeOptions(samples=1, confine=False, load_timeout=300, submission_timeout=4)
    (row,) = grade(PUMA, folder, options=options, use_cache=False)
    assert "timed out after 4 s" in row.obj["error"]
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        strays = [
            p
            for p in os.listdir("/proc")
            if p.isdigit() and _cmdline(int(p)) == f"sleep {stray} " and not _zombie(int(p))
        ]
        if not strays:
            break
        time.sleep(0.05)
    assert not strays


def test_the_switch_and_the_command_line(monkeypatch):
    """``IKCHECK_GRADE_TEMPLATE=0`` starts fresh workers; the template's command line names
    ``worker_main`` (tests/attacks find the grading worker by it, forked or fresh)."""
    monkeypatch.setenv(TEMPLATE_ENV, "0")
    assert run_module._open_template() is None
    assert "worker_main" in template_module.CODE
    assert re.search(r"ikcheck\.grading\.template", template_module.CODE)
