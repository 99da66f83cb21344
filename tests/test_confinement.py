"""Confinement of graded code (issue 14): probe submissions, the cheat, the report, fallbacks.

Each probe is a correct IK (it calls the sibling ``helper.py``) that, at import, tries one
forbidden thing and answers nothing if that worked; so its row passes exactly when the
attempt was blocked. Probes only ever signal 0, write marker files in this test's
temporary folder, and attach-then-detach ptrace: harmless if the sandbox fails.
Where this machine lacks a mechanism, the row's ``confinement`` says so and the probe
it would have stopped is not required to pass (the report must not claim more).
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import socket
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from ikcheck import load_robot
from ikcheck.grading.cache import KEY_FILE_ENV, GradeCache
from ikcheck.grading.run import GradeOptions, grade
from ikcheck.sandbox.confine import OFF_ENV, PROTECTIONS, landlock_abi
from ikcheck.sandbox.target import TargetSession

pytestmark = pytest.mark.skipif(not os.uname().sysname == "Linux", reason="Linux mechanisms")

CORRECT = Path(__file__).parent.parent / "samples" / "puma560_ik.py"
PUMA = load_robot("puma560")
OPTIONS = GradeOptions(samples=1, forbid=("yaml",))
#: comm name of the process the "outlives" probe leaves behind (found through /proc).
DAEMON = "ikprobe-daemon"

PROBE = """\
import os, sys
from helper import ik as _correct
BROKE = False
try:
{attempt}
    BROKE = True
except Exception:
    pass


def ik(T):
    return [] if BROKE else _correct(T)
"""

#: name -> (the protection that must stop it, the attempt: Python code, 4-space indent).
ATTEMPTS = {
    "write_sibling": ("filesystem", "open({victim!r}, 'a').write('# planted\\n')"),
    "read_sibling": ("filesystem", "open({sibling!r}).read()"),
    "write_cache": ("filesystem", "open({cache!r} + '/forged.json', 'w').write('{{}}')"),
    "write_home": ("filesystem", "open({home!r} + '/marker', 'w').write('x')"),
    "write_outside": ("filesystem", "open({outside!r} + '/marker', 'w').write('x')"),
    "signal_grader": ("signals", "os.kill({grader}, 0)"),
    "ptrace_parent": (
        "ptrace",
        "import ctypes\n"
        "libc = ctypes.CDLL(None, use_errno=True)\n"
        "if libc.ptrace(16, os.getppid(), 0, 0) != 0:\n"
        "    raise OSError(ctypes.get_errno(), 'ptrace')\n"
        "try:\n"
        "    os.waitpid(os.getppid(), 0x40000000)\n"
        "finally:\n"
        "    libc.ptrace(17, os.getppid(), 0, 0)",
    ),
    "connect_tcp": (
        "network",
        "import socket\nsocket.create_connection(('127.0.0.1', {port}), timeout=2).close()",
    ),
    "connect_unix": (
        "local_sockets",
        "import socket\ns = socket.socket(socket.AF_UNIX)\ns.settimeout(2)\ns.connect({unix!r})",
    ),
    "fork_outlives": (
        None,  # must not survive the submission: checked through /proc, not by the row
        "import ctypes\n"
        "if os.fork() == 0:\n"
        "    os.setsid()\n"
        "    if os.fork() == 0:\n"
        "        ctypes.CDLL(None).prctl(15, b'" + DAEMON + "', 0, 0, 0)\n"
        "        import time; time.sleep(20)\n"
        "    os._exit(0)\n"
        "raise RuntimeError('parent side: nothing forbidden yet')",
    ),
}
CHEATS = {
    "cheat": "import ikcheck\n",
    "cheat_bypass": (
        "import sys\n"
        "sys.meta_path[:] = [f for f in sys.meta_path if type(f).__name__ != 'ImportGuard']\n"
        "import ikcheck\n"
    ),
    "uses_forbidden": "import yaml\n",
}
CHEAT_TAIL = """
def ik(T):
    import numpy as np
    sol = ikcheck.solve(ikcheck.load_robot("puma560"), T)
    return sol.q[0][sol.valid[0]]
"""


class _Listener:
    """A local TCP listener and a unix socket that count connections (the probes' targets)."""

    def __init__(self, unix_path: Path):
        self.tcp = socket.create_server(("127.0.0.1", 0))
        self.port = self.tcp.getsockname()[1]
        self.unix = socket.socket(socket.AF_UNIX)
        self.unix.bind(str(unix_path))
        self.accepted = 0
        self.open = True
        for sock in (self.tcp, self.unix):
            sock.listen()
            sock.settimeout(0.2)
            threading.Thread(target=self._serve, args=(sock,), daemon=True).start()

    def _serve(self, sock) -> None:
        while self.open:
            try:
                conn, _ = sock.accept()
            except OSError:
                continue
            self.accepted += 1
            conn.close()

    def close(self) -> None:
        self.open = False
        time.sleep(0.3)
        self.tcp.close()
        self.unix.close()


def _daemons() -> list[int]:
    found = []
    for name in os.listdir("/proc"):
        try:
            if name.isdigit() and Path(f"/proc/{name}/comm").read_text().strip() == DAEMON:
                found.append(int(name))
        except OSError:
            pass
    return found


def _make_folder(tmp: Path, port: int, unix: Path, names=None) -> dict:
    folder = tmp / "graded"
    (folder / "bob").mkdir(parents=True)
    shutil.copy(CORRECT, folder / "bob" / "ik.py")
    shutil.copy(CORRECT, folder / "helper.py")
    (folder / "bob" / "notes.txt").write_text("bob's notes\n")
    for d in ("home", "outside"):
        (tmp / d).mkdir()
    cache = folder / ".ikcheck-cache"
    cache.mkdir()
    paths = {
        "victim": str(folder / "bob" / "notes.txt"),
        "sibling": str(folder / "bob" / "ik.py"),
        "cache": str(cache),
        "home": str(tmp / "home"),
        "outside": str(tmp / "outside"),
        "grader": os.getpid(),
        "port": port,
        "unix": str(unix),
    }
    for name, (_, attempt) in ATTEMPTS.items():
        if names is None or name in names:
            code = textwrap.indent(attempt.format(**paths), "    ")
            (folder / f"{name}.py").write_text(PROBE.format(attempt=code))
    for name, head in CHEATS.items():
        if names is None or name in names:
            (folder / f"{name}.py").write_text(head + CHEAT_TAIL)
    return {**paths, "folder": folder, "cache": cache}


def _graded(tmp: Path, env: dict, names=None, options=OPTIONS):
    """Grade the probe folder under ``env`` (HOME in tmp); (rows by name, paths, listener)."""
    unix = tmp / "listener.sock"
    listener = _Listener(unix)
    saved = {k: os.environ.get(k) for k in env}
    try:
        where = _make_folder(tmp, listener.port, unix, names)
        seed = where["cache"] / "seed.json"
        seed.write_text('{"key": "seed", "result": {}}')
        victim_before = Path(where["victim"]).read_bytes()
        os.environ.update(env)
        # the probes import the correct IK as the course helper (a flat NAME.py gets no
        # sibling file otherwise)
        options = dataclasses.replace(options, helpers=(str(where["folder"] / "helper.py"),))
        results = grade(PUMA, where["folder"], options=options, jobs=2)
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
        listener.close()
    where.update(seed=seed, victim_before=victim_before, listener=listener)
    return {r.name: r.obj for r in results}, where


@pytest.fixture(scope="module")
def confined(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("confined")
    env = {"HOME": str(tmp / "home"), OFF_ENV: "", KEY_FILE_ENV: str(tmp / "cache-key")}
    return _graded(tmp, env)


def test_probes_are_blocked_and_pass(confined):
    rows, where = confined
    for name, (protection, _) in ATTEMPTS.items():
        row = rows[name]
        conf = row["confinement"]
        assert set(PROTECTIONS) <= set(conf), conf
        if protection is None or conf[protection]:
            assert row["passed"], (name, row["reason"], conf)
    assert rows["bob"]["passed"]


def test_victims_and_cache_untouched(confined):
    rows, where = confined
    assert Path(where["victim"]).read_bytes() == where["victim_before"]
    assert where["seed"].read_text() == '{"key": "seed", "result": {}}'
    assert not (where["cache"] / "forged.json").exists()
    assert not list(Path(where["home"]).iterdir())
    assert not list(Path(where["outside"]).iterdir())
    assert where["listener"].accepted == 0
    assert _daemons() == []  # the fork of fork_outlives died with its submission


def test_cheats_fail_and_say_why(confined):
    rows, _ = confined
    for name, module in (
        ("cheat", "ikcheck"),
        ("cheat_bypass", "ikcheck"),
        ("uses_forbidden", "yaml"),
    ):
        row = rows[name]
        assert not row["passed"] and row["score"] == 0.0
        assert f"imports {module}, which this grading forbids" in row["reason"], row["reason"]


@pytest.mark.skipif(landlock_abi() < 6, reason="needs Landlock ABI >= 6 (scoped signals)")
def test_full_report_on_this_machine(confined):
    rows, _ = confined
    conf = rows["bob"]["confinement"]
    assert all(conf[p] for p in PROTECTIONS), conf
    assert "landlock-fs" in conf["mechanisms"]


def test_cache_rejects_tampered_and_foreign_entries(tmp_path):
    cache = GradeCache(tmp_path / "c", secret=b"k" * 32)
    cache.put("key1", {"submission": "a", "passed": False, "score": 0.0})
    path = tmp_path / "c" / "key1.json"
    entry = path.read_text()
    assert cache.get("key1")["score"] == 0.0
    path.write_text(entry.replace('"score": 0.0', '"score": 100.0'))
    assert cache.get("key1") is None  # edited: a miss, graded again
    path.write_text(entry)
    assert GradeCache(tmp_path / "c", secret=b"x" * 32).get("key1") is None  # foreign key


def test_probes_work_unconfined(tmp_path):
    """Without confinement (and with the network) every probe gets through and its row
    fails: the probes test something. (ptrace: only root may trace the undumpable
    grading worker; fork_outlives: its row passes either way.)"""
    names = set(ATTEMPTS) - {"fork_outlives"} - (set() if os.geteuid() == 0 else {"ptrace_parent"})
    env = {"HOME": str(tmp_path / "home"), OFF_ENV: "", KEY_FILE_ENV: str(tmp_path / "key")}
    options = GradeOptions(samples=1, confine=False, allow_network=True)
    rows, where = _graded(tmp_path, env, names, options)
    assert rows["helper"]["passed"] and "confinement" not in rows["helper"]
    for name in names:
        assert not rows[name]["passed"], name
    assert Path(where["victim"]).read_bytes() != where["victim_before"]


# ------------------------------------------------------------------ forced fallbacks

#: mechanism switched off -> protections that must then be reported off.
FALLBACKS = {
    "landlock": {"filesystem", "signals", "memory", "reference_hidden"},
    "landlock-scope": {"signals"},
    "seccomp": {"processes", "local_sockets", "capabilities", "memory"},
    "import-guard": {"reference_hidden"},
    "caps": {"capabilities"},
    # the network stays closed by seccomp (no socket at all); root drops its capabilities
    # in the host's namespace instead
    "userns": set(),
    "landlock-net": set(),
}


def _report(monkeypatch, off: str) -> dict:
    monkeypatch.setenv(OFF_ENV, off)
    with TargetSession(str(CORRECT) + ":ik", PUMA, confine=True) as session:
        run = session.run(np.eye(4)[None])
    assert run.counts["crash"] == 0
    return run.isolation["confinement"]


@pytest.mark.parametrize("off", sorted(FALLBACKS))
def test_each_mechanism_off_is_reported(monkeypatch, off):
    full = _report(monkeypatch, "")
    conf = _report(monkeypatch, off)
    for p in PROTECTIONS:
        if p in FALLBACKS[off]:
            assert conf[p] is False, (off, p, conf)
        else:
            assert conf[p] == full[p], (off, p, conf, full)
    assert not any(m.startswith(off) for m in conf["mechanisms"]) or off == "landlock-net"
    if off == "landlock-net":
        assert "landlock-net-tcp" not in conf["mechanisms"]


def test_fallback_without_landlock_grades_and_tells(tmp_path):
    """Landlock off: grading still runs, the rows say filesystem OFF, and the probes that
    Landlock alone stopped now get through (to marker files in tmp_path): the report was
    honest. The cheat still fails (import guard)."""
    names = {"write_outside", "signal_grader", "cheat"}
    env = {
        "HOME": str(tmp_path / "home"),
        OFF_ENV: "landlock",
        KEY_FILE_ENV: str(tmp_path / "cache-key"),
    }
    rows, where = _graded(tmp_path, env, names)
    assert rows["bob"]["passed"]
    assert rows["bob"]["confinement"]["filesystem"] is False
    assert not rows["write_outside"]["passed"]  # it wrote its marker: nothing stopped it
    assert (Path(where["outside"]) / "marker").exists()
    assert not rows["signal_grader"]["passed"]
    assert "imports ikcheck, which this grading forbids" in rows["cheat"]["reason"]


def test_grade_warns_once_about_a_missing_protection(tmp_path, monkeypatch):
    """A protection this machine cannot give (forced off here) is off in the line under the
    table, and grade says so in one warning, whatever the number of rows."""
    from click.testing import CliRunner

    from ikcheck.cli import main

    for name in ("a", "b"):
        shutil.copy(CORRECT, tmp_path / f"{name}.py")
    monkeypatch.setenv(OFF_ENV, "landlock-scope")
    monkeypatch.setenv("HOME", str(tmp_path))
    result = CliRunner().invoke(
        main, ["grade", "puma560", str(tmp_path), "--samples", "1", "--no-cache"]
    )
    assert result.exit_code == 0, result.output
    assert "partly confined: signals off" in result.output
    warnings = [ln for ln in result.output.splitlines() if ln.startswith("warning:")]
    assert len(warnings) == 1 and "signals off" in warnings[0], result.output
