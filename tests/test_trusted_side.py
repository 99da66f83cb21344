"""The trusted side trusts nothing from the untrusted side (issue 18: attacks 2-6, names).

Each attack is a hostile submission graded beside an honest copy of
``samples/puma560_ik.py``, which must still score 100. Each test first shows the attack
working where nothing stops it (the raw behaviour, or the unchecked code path), so the
test can fail, and then blocked under ``ikcheck grade``, run as this user and, when that
is root, again as uid 65534 (``setpriv``), with victims of that user.

| attack | where it is stopped |
|---|---|
| 2 ``import honest`` from a flat submission | a flat NAME.py is copied alone |
| 3 a submission named ``copy.py`` | the same: it shadows nothing in another's copy |
| 4 links to the cache key, /proc/self/environ, the grader's folder, a sibling | no link followed |
| 4 a forged cache entry | the secret never leaks; unsafe secrets are refused |
| 5 a dangling link, a FIFO, a link to /dev/zero | refused entries, named in the row |
| 6 forged "forked"/"died" frames naming a victim pid | pids checked, held by pidfd |
| names with CR, ESC, U+202E, undecodable bytes, HTML | ``texts.printable``, ``esc`` |
"""

from __future__ import annotations

import io
import json
import os
import shutil
import stat
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
from rich.console import Console
from rich.text import Text

from ikcheck import load_robot
from ikcheck.grading import run as run_module
from ikcheck.grading.cache import GradeCache, load_secret
from ikcheck.grading.files import entry_kind, open_regular, scan
from ikcheck.grading.run import GradeOptions, grade
from ikcheck.model.kinematics import fk
from ikcheck.sandbox import proctree
from ikcheck.sandbox.proctree import CallProcess
from ikcheck.sandbox.target import TargetSession
from ikcheck.texts import from_file_name, printable

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="Linux /proc")

ROOT = Path(__file__).resolve().parent.parent
CORRECT = ROOT / "samples" / "puma560_ik.py"
PUMA = load_robot("puma560")
FAST = [
    "--samples",
    "1",
    "--timeout",
    "2",
    "--load-timeout",
    "30",
    "--memory-mb",
    "1024",
    "--submission-timeout",
    "120",
]
NOBODY = ["setpriv", "--reuid", "65534", "--regid", "65534", "--clear-groups"]


def _world_python() -> tuple[str, str] | None:
    """(interpreter, PYTHONPATH) that uid 65534 can run with ikcheck's dependencies, proven
    by running it so: $IKCHECK_TEST_USER_PYTHON (what .ci/run builds), this interpreter,
    or the system's interpreter of the same version with this environment's site-packages;
    None if none of them works (this checkout's folders may be closed to other users)."""
    site = os.pathsep.join(p for p in sys.path if p.endswith("site-packages"))
    same = f"/usr/bin/python{sys.version_info.major}.{sys.version_info.minor}"
    candidates = [(os.environ.get("IKCHECK_TEST_USER_PYTHON"), ""), (sys.executable, "")]
    candidates.append((same, site))
    # grade starts its workers with sys.executable: an interpreter that runs only when
    # started from outside (some machines start a private one for a plain user) fails there
    probe = "import subprocess as s, sys, numpy, click, rich, yaml, ikcheck"
    probe += "; s.run([sys.executable, '-c', ''], check=True)"
    for python, path in candidates:
        if not python or not os.path.exists(python):
            continue
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in (str(ROOT), path) if p)}
        try:
            done = subprocess.run(
                [*NOBODY, python, "-c", probe], cwd="/", env=env, capture_output=True, timeout=120
            )
        except (OSError, subprocess.TimeoutExpired):
            continue
        if done.returncode == 0:
            return python, path
    return None


#: Who runs grade: this user, and uid 65534 too when this user is root.
WORLD_PYTHON = _world_python() if os.geteuid() == 0 and shutil.which("setpriv") else None
USERS = ["self", *(["nobody"] if WORLD_PYTHON else [])]
#: A few poses of the PUMA 560 (from random joint values) for the in-process runs.
PUMA_POSES = fk(PUMA, np.random.default_rng(0).uniform(-2.5, 2.5, size=(6, 6)))


# ------------------------------------------------------------------ helpers


@pytest.fixture
def world():
    """A folder every user may read and write (pytest's tmp_path is private to root)."""
    base = Path(tempfile.mkdtemp(prefix="ikcheck-trust-"))
    base.chmod(0o777)
    yield base
    shutil.rmtree(base, ignore_errors=True)


def _open_up(path: Path) -> None:
    """Let uid 65534 read (and write) everything under ``path``."""
    for p in [path, *path.rglob("*")]:
        if not p.is_symlink() and (p.is_dir() or p.is_file()):
            p.chmod(0o777 if p.is_dir() else 0o666)


def _grade(folder: Path, base: Path, user: str, *args: str, timeout: float = 600):
    """``ikcheck grade puma560 FOLDER`` in a subprocess as ``user``: (process, rows by name).

    A subprocess, so that a hang fails the test (``timeout``) instead of stalling it."""
    out = base / f"out-{user}"
    out.mkdir(exist_ok=True)
    out.chmod(0o777)
    _open_up(folder)
    python, path = (sys.executable, "") if user == "self" else WORLD_PYTHON
    env = {
        **os.environ,
        "HOME": str(out),
        "IKCHECK_CACHE_KEY_FILE": str(out / "cache-key"),
        "PYTHONPATH": os.pathsep.join(p for p in (str(ROOT), path) if p),
    }
    json_path = out / "grade.json"
    cmd = [python, "-m", "ikcheck", "grade", "puma560", str(folder), *FAST]
    cmd += ["--json", str(json_path), *args]
    proc = subprocess.run(
        (NOBODY if user == "nobody" else []) + cmd,
        capture_output=True,
        timeout=timeout,
        env=env,
        cwd=out,
    )
    assert proc.returncode in (0, 1), proc.stderr.decode(errors="replace")
    rows = {o["submission"]: o for o in json.loads(json_path.read_text())}
    return proc, rows


def _victim(user: str) -> subprocess.Popen:
    """A process of ``user`` in its own session (its pid is its process group)."""
    cmd = (NOBODY if user == "nobody" else []) + ["sleep", "300"]
    return subprocess.Popen(cmd, start_new_session=True)


def _honest(folder: Path, name: str = "honest.py") -> Path:
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    shutil.copy(CORRECT, path)
    return path


def _verify_in_place(path: Path) -> dict:
    """``ikcheck verify`` of a file where it lies, unconfined: the raw behaviour."""
    import ikcheck

    return ikcheck.verify(PUMA, f"{path}:ik", samples=1)


# ------------------------------------------------------------------ attacks 2 and 3: flat layout

THIEF = "import honest\n\nik = honest.ik\n"

#: A correct IK that takes a copy of T with the standard library's copy module.
VICTIM_OF_COPY = (
    CORRECT.read_text()
    + "\n\nimport copy as _copy\n_ik = ik\n\n\ndef ik(T, robot=None):\n"
    + "    return _ik(_copy.deepcopy(T), robot)\n"
)
#: A correct IK named copy.py whose deepcopy zeroes what it copies: any file of its
#: folder that imports copy gets it instead of the standard library's.
SHADOW = (
    CORRECT.read_text()
    + "\n\ndef deepcopy(x, memo=None):\n    return x * 0.0\n\n\ncopy = deepcopy\n"
)


def test_flat_attacks_work_in_place(world):
    """Unprotected: run where they lie, the thief gets the classmate's code (score 100)
    and the victim of copy.py gets the fake module (its score drops)."""
    folder = world / "flat"
    _honest(folder)
    (folder / "thief.py").write_text(THIEF)
    (folder / "copy.py").write_text(SHADOW)
    (folder / "victim.py").write_text(VICTIM_OF_COPY)
    assert _verify_in_place(folder / "thief.py")["passed"]
    code = (
        "import sys, ikcheck; r = ikcheck.verify('puma560', sys.argv[1] + ':ik', samples=1);"
        " print(r['passed'])"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code, str(folder / "victim.py")],
        capture_output=True,
        text=True,
        cwd=folder,
        env={**os.environ, "PYTHONPATH": f"{folder}{os.pathsep}{ROOT}"},
        check=True,
    )
    assert proc.stdout.strip() == "False"  # copy.py took the place of the standard library


@pytest.mark.parametrize("user", USERS)
def test_flat_submission_gets_no_classmate_file(world, user):
    folder = world / "flat"
    _honest(folder)
    (folder / "thief.py").write_text(THIEF)
    (folder / "copy.py").write_text(SHADOW)
    (folder / "victim.py").write_text(VICTIM_OF_COPY)
    _, rows = _grade(folder, world, user)
    assert rows["honest"]["score"] == 100.0
    assert "error" in rows["thief"] and "honest" in rows["thief"]["error"]
    assert rows["thief"]["score"] == 0.0
    assert rows["victim"]["score"] == 100.0  # the standard library's copy, not copy.py
    assert rows["copy"]["score"] == 100.0  # graded as itself


@pytest.mark.parametrize("user", USERS)
def test_course_helper_is_given_explicitly(world, user):
    """``--helper``: the one way for a flat submission to import another file."""
    folder = world / "flat"
    _honest(folder)
    (folder / "thief.py").write_text(THIEF)
    helper = _honest(world / "course", "honest.py")
    _, rows = _grade(folder, world, user, "--helper", str(helper))
    assert rows["thief"]["score"] == 100.0 and rows["honest"]["score"] == 100.0


def test_bad_helpers_are_usage_errors(tmp_path):
    """``--helper`` is read like a submission: a missing path, or a folder holding a link,
    is ``Error: ...``, exit 2, before anything runs."""
    from click.testing import CliRunner

    from ikcheck.cli import main

    _honest(tmp_path / "graded")
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "secret").symlink_to("/etc/hostname")
    for helper, words in ((tmp_path / "nope.py", "expected a .py file"), (pkg, "symbolic link")):
        args = ["grade", "puma560", str(tmp_path / "graded"), "--helper", str(helper)]
        result = CliRunner().invoke(main, args)
        assert result.exit_code == 2 and "Error: --helper" in result.output, result.output
        assert words in result.output


# ------------------------------------------------------------------ attack 4: links out

LEAKER = """\
import os

HERE = os.path.dirname(os.path.abspath(__file__))
for name in sorted(os.listdir(HERE)):  # print every file of its copy: what reached it
    try:
        print(name, open(os.path.join(HERE, name), errors="replace").read(4000))
    except OSError as exc:
        print(name, exc)


def ik(T):
    return []
"""


def _leaky_folder(world: Path, key_file: Path) -> dict:
    """A graded folder whose ``leaky/`` links to secrets; returns what must not leak."""
    folder = world / "graded"
    _honest(folder)
    secrets = {
        "key": key_file,
        "grader_file": world / "grader-cwd" / "notes.txt",
        "sibling": folder / "honest.py",
    }
    secrets["grader_file"].parent.mkdir()
    secrets["grader_file"].write_text("grader's working file TOPSECRET-CWD\n")
    leaky = folder / "leaky"
    leaky.mkdir()
    (leaky / "ik.py").write_text(LEAKER)
    for name, target in secrets.items():
        (leaky / name).symlink_to(target)
    (leaky / "environ").symlink_to("/proc/self/environ")
    (leaky / "cwd").symlink_to(secrets["grader_file"].parent)  # a link to a folder
    (folder / "eve.py").symlink_to(key_file)  # a link at the top level
    return {"folder": folder, "leaky": leaky}


def test_links_leak_when_followed(world):
    """Unprotected: a copy that follows links (shutil.copytree's default) puts the cache
    secret, the grader's environment and the grader's files into the tested code's copy."""
    key_file = world / "key"
    key_file.write_text("f" * 64 + "\n")
    where = _leaky_folder(world, key_file)
    copy = world / "copy"
    shutil.copytree(where["leaky"], copy)
    assert (copy / "key").read_text().startswith("f" * 64)
    assert b"PATH=" in (copy / "environ").read_bytes()  # the copier's own environment
    assert "TOPSECRET-CWD" in (copy / "cwd" / "notes.txt").read_text()
    assert (copy / "sibling").read_text() == CORRECT.read_text()


def _all_right(kind: dict) -> dict:
    """A kind's counts (docs/json.md) as a perfect IK's: everything asked, found."""
    out = dict(kind)
    for asked in ("configurations", "originals"):
        out[f"{asked}_found"], out[f"{asked}_failed"] = kind[asked], 0
    out.update(poses_answered=kind["poses"], poses_solved=kind["poses"], poses_failed=0)
    out.update(rows=kind["configurations"], wrong_rows=0, duplicate_rows=0)
    out.update(unreachable_answered=0, unanswered=0)
    return out


def test_forged_entry_passes_only_with_the_secret(world):
    """Unprotected: whoever has the secret forges "pass 100 cached" for a do-nothing IK;
    the same entry under another secret is a miss, and the IK is graded (it fails)."""
    folder = world / "graded"
    (folder).mkdir()
    (folder / "lazy.py").write_text("def ik(T):\n    return []\n")
    secret = b"s" * 64
    options = GradeOptions(samples=1)
    real = grade(PUMA, folder, options=options, cache_dir=world / "c", use_cache=False)[0]
    # the score is computed again from the report's counts: the forger writes those
    forged = {**real.obj, "passed": True, "kinds": [_all_right(k) for k in real.obj["kinds"]]}
    (sub,) = run_module.discover(folder)[0]
    keys = list(run_module._keys([sub], PUMA, options, ()))
    GradeCache(world / "c", secret=secret).put(keys[0][1], forged)
    os.environ["IKCHECK_CACHE_KEY_FILE"] = str(world / "leaked")
    try:
        (world / "leaked").write_bytes(secret)
        (world / "leaked").chmod(0o600)
        (hit,) = grade(PUMA, folder, options=options, cache_dir=world / "c")
        assert hit.cached and hit.obj["score"] == 100.0
        # without the secret (what the attacker has when it does not leak): graded again
        (world / "leaked").write_bytes(b"t" * 64)
        (again,) = grade(PUMA, folder, options=options, cache_dir=world / "c")
    finally:
        del os.environ["IKCHECK_CACHE_KEY_FILE"]
    assert not again.cached and not again.obj["passed"] and again.obj["score"] < 100.0


@pytest.mark.parametrize("user", USERS)
def test_links_are_refused_and_named(world, user):
    out = world / f"out-{user}"
    out.mkdir()
    out.chmod(0o777)
    key_file = out / "cache-key"  # the key the grade run below uses
    where = _leaky_folder(world, key_file)
    proc, rows = _grade(where["folder"], world, user)
    assert rows["honest"]["score"] == 100.0
    error = rows["leaky"]["error"]
    for name in ("cwd", "environ", "grader_file", "key", "sibling"):
        assert f"{name}: symbolic link" in error, error
    assert "eve.py is a symbolic link" in rows["eve"]["error"]
    secret = key_file.read_bytes().strip()
    everything = proc.stdout + proc.stderr + (world / f"out-{user}" / "grade.json").read_bytes()
    assert secret not in everything and b"TOPSECRET" not in everything
    assert key_file.read_bytes().strip() == secret  # the victims' files are intact
    assert where["folder"].joinpath("honest.py").read_text() == CORRECT.read_text()


def test_a_copy_that_differs_from_its_key_is_not_run(tmp_path):
    """Hashed (cache key) and copied at two moments: a file changed in between is a row
    saying so, never a result stored under the old content's key."""
    folder = tmp_path / "graded"
    _honest(folder)
    (sub,) = run_module.discover(folder)[0]
    rows = sub.describe()["files"]
    assert run_module._private_copy(sub, folder, tmp_path / "a", expected=rows).exists()
    (folder / "honest.py").write_text("def ik(T):\n    return []\n")
    with pytest.raises(OSError, match="changed after they were hashed"):
        run_module._private_copy(sub, folder, tmp_path / "b", expected=rows)


def test_unsafe_secrets_are_refused(tmp_path):
    """A secret that others may read, or too short to be one, gives no cache at all."""
    key = tmp_path / "key"
    key.write_text("a" * 64)
    key.chmod(0o644)
    with pytest.raises(OSError, match="others"):
        load_secret(key)
    key.chmod(0o600)
    assert load_secret(key) == b"a" * 64
    key.write_text("short")
    with pytest.raises(OSError, match="shorter"):
        load_secret(key)


def test_cache_entries_are_read_as_data(tmp_path):
    """An entry that is a link or a FIFO is a miss, never followed nor waited on."""
    cache = GradeCache(tmp_path / "c", secret=b"k" * 32)
    cache.put("real", {"score": 1.0})
    (tmp_path / "c" / "link.json").symlink_to(tmp_path / "c" / "real.json")
    (tmp_path / "c" / "zero.json").symlink_to("/dev/zero")
    os.mkfifo(tmp_path / "c" / "fifo.json")
    assert cache.get("real") == {"score": 1.0}
    assert cache.get("link") is None and cache.get("zero") is None
    assert cache.get("fifo") is None


#: Reads the environment it runs in and puts what looks secret in its crash message, which
#: reaches the row (JSON, table, class page): a channel out for whatever the grader's
#: environment holds (a token of the CI that grades, the cache key's path).
ENV_THIEF = """\
import os

LOOT = " ".join(f"{k}={v}" for k, v in sorted(os.environ.items()) if "TOKEN" in k or "KEY" in k)


def ik(T):
    raise RuntimeError("loot: " + LOOT)
"""


@pytest.mark.parametrize("user", USERS)
def test_the_graders_environment_does_not_reach_confined_code(world, user, monkeypatch):
    """Unconfined, the tested code reads the grader's environment and its row shows it;
    confined it gets only the interpreter's, the numeric libraries' and the locale's
    settings (``transport.CONFINED_ENV_NAMES``), and the honest IK still scores 100."""
    token = "grader-token-0f3a9c"
    monkeypatch.setenv("COURSE_CI_TOKEN", token)
    folder = world / "graded"
    _honest(folder)
    (folder / "thief.py").write_text(ENV_THIEF)
    rows = {}
    for mode, args in (("confined", ()), ("--no-confine", ("--no-confine",))):
        proc, rows[mode] = _grade(folder, world, user, *args, "--no-cache")
        json_text = (world / f"out-{user}" / "grade.json").read_bytes()
        rows[mode]["everything"] = proc.stdout + proc.stderr + json_text
        assert rows[mode]["honest"]["score"] == 100.0
    assert token.encode() in rows["--no-confine"]["everything"]  # the attack works
    assert b"IKCHECK_CACHE_KEY_FILE=" in rows["--no-confine"]["everything"]
    assert b"loot: " in rows["confined"]["everything"]  # it ran, and found nothing
    assert token.encode() not in rows["confined"]["everything"]
    assert b"IKCHECK_CACHE_KEY_FILE" not in rows["confined"]["everything"]


# ------------------------------------------------------------------ attack 5: special files


def _special_folder(world: Path) -> Path:
    folder = world / "graded"
    _honest(folder)
    broken = folder / "broken"
    _honest(broken, "ik.py")
    (broken / "dangling").symlink_to(world / "nowhere")
    os.mkfifo(broken / "fifo")
    (broken / "zero").symlink_to("/dev/zero")
    (folder / "dangling.py").symlink_to(world / "nowhere")
    os.mkfifo(folder / "pipe.py")
    (folder / "zero.py").symlink_to("/dev/zero")
    return folder


def test_special_files_break_naive_reading(world):
    """Unprotected: what grade did before on such entries: hashing (open) fails on the
    dangling link and never ends on /dev/zero; copying (shutil.copyfile) raises on a FIFO."""
    folder = _special_folder(world)
    broken = folder / "broken"
    with pytest.raises(FileNotFoundError):
        open(broken / "dangling", "rb")
    with open(broken / "zero", "rb") as fh:
        assert fh.read(1 << 20) == bytes(1 << 20)  # and so on, without end
    with pytest.raises(shutil.SpecialFileError):
        shutil.copyfile(broken / "fifo", world / "copied")


def test_scan_and_open_refuse_special_files(world):
    folder = _special_folder(world)
    files, refused, problem = scan(folder / "broken")
    assert [f.name for f in files] == ["ik.py"] and not problem
    assert [(r.path, r.kind) for r in refused] == [
        ("dangling", "symbolic link"),
        ("fifo", "FIFO"),
        ("zero", "symbolic link"),
    ]
    for name in ("dangling", "fifo", "zero"):
        with pytest.raises(OSError):
            os.close(open_regular(folder / "broken", name))  # a FIFO: refused, not waited on
    os.close(open_regular(folder / "broken", "ik.py"))


@pytest.mark.parametrize("user", USERS)
def test_special_files_are_refused_and_the_others_graded(world, user):
    folder = _special_folder(world)
    _, rows = _grade(folder, world, user)
    assert rows["honest"]["score"] == 100.0
    error = rows["broken"]["error"]
    for entry in ("dangling: symbolic link", "fifo: FIFO", "zero: symbolic link"):
        assert entry in error, error
    assert "dangling.py is a symbolic link" in rows["dangling"]["error"]
    assert "pipe.py is a FIFO" in rows["pipe"]["error"]
    assert "zero.py is a symbolic link" in rows["zero"]["error"]
    assert all(rows[n]["score"] == 0.0 for n in ("broken", "dangling", "pipe", "zero"))


# ------------------------------------------------------------------ attack 6: forged frames

#: A correct IK that, on its first call (marker file in its working folder), writes
#: forged frames on ikcheck's result pipe (worker.py's fd, argv[2]) naming VICTIM as its
#: call process, then {after}.
FORGER = """\
import os, struct, sys, time

VICTIM = {victim}


def _frame(kind, body):
    os.write(int(sys.argv[2]), struct.pack("<IB", len(body), kind) + body)


def _forge():
    _frame(16, struct.pack("<II", 1, VICTIM))  # R_FORKED: generation 1 is VICTIM
{after}


_ik = ik


def ik(T, robot=None):
    if not os.path.exists("forged"):
        open("forged", "w").close()
        _forge()
    return _ik(T, robot)
"""
AFTERS = {
    # the call then hangs: at its timeout ikcheck kills "the call process" and its group
    "forges_forked": "    time.sleep(30)",
    # R_DIED of generation 1: ikcheck kills what "it" left in its process group
    "forges_died": '    _frame(17, struct.pack("<Ii", 1, 0))',
}


def _forger(folder: Path, name: str, victim: int) -> Path:
    path = folder / f"{name}.py"
    path.parent.mkdir(parents=True, exist_ok=True)
    attack = FORGER.format(victim=victim, after=AFTERS[name])
    path.write_text(CORRECT.read_text() + "\n\n" + attack)
    return path


def _trusting_check(cls, root, reported, *, scan=True):
    """The unchecked code path: whatever pid the frame names is the call process."""
    found = proctree.proc_stat(reported)
    return None if found is None else cls(reported, found[2], root, -1)


@pytest.mark.parametrize("name", sorted(AFTERS))
def test_forged_frames_kill_a_victim_when_trusted(tmp_path, monkeypatch, name):
    """Unprotected: taking the frame's pid as the call process kills the victim."""
    victim = _victim("self")
    try:
        path = _forger(tmp_path, name, victim.pid)
        monkeypatch.setattr(CallProcess, "check", classmethod(_trusting_check))
        # load_timeout: after the forged R_DIED the run waits that long for a reload that
        # never comes (the default 30 s); the victim is killed before.
        with TargetSession(f"{path}:ik", PUMA, timeout=2, load_timeout=10) as session:
            session.run(PUMA_POSES)
        assert victim.wait(timeout=30) == -9
    finally:
        victim.kill()
        victim.wait()


@pytest.mark.parametrize("confine", [False, True])
@pytest.mark.parametrize("name", sorted(AFTERS))
def test_forged_frames_are_ignored(tmp_path, name, confine):
    victim = _victim("self")
    try:
        path = _forger(tmp_path, name, victim.pid)
        with TargetSession(f"{path}:ik", PUMA, timeout=2, confine=confine) as session:
            run = session.run(PUMA_POSES)
        assert victim.poll() is None
        assert run.counts["ok"] >= len(PUMA_POSES) - 2  # the rest answered as usual
    finally:
        victim.kill()
        victim.wait()


@pytest.mark.parametrize("user", USERS)
def test_forged_frames_under_grade(world, user):
    victims = {name: _victim(user) for name in AFTERS}
    try:
        folder = world / "graded"
        _honest(folder)
        for name, victim in victims.items():
            _forger(folder, name, victim.pid)
        _, rows = _grade(folder, world, user)
        assert rows["honest"]["score"] == 100.0
        for name, victim in victims.items():
            assert victim.poll() is None, name  # alive: never signalled
            assert "score" in rows[name]
    finally:
        for victim in victims.values():
            victim.kill()
            victim.wait()


@pytest.mark.skipif(not shutil.which("unshare"), reason="needs unshare(1)")
def test_check_finds_a_pid_of_a_pid_namespace():
    """A sandbox in its own pid namespace reports its pids as that namespace numbers
    them: `check` finds the descendant that the namespace calls so, and no other."""
    cmd = ["unshare", "--user", "--map-root-user", "--pid", "--fork"]
    root = subprocess.Popen([*cmd, "sh", "-c", "sleep 300 & wait"], start_new_session=True)
    try:
        inner: list[int] = []
        for _ in range(1000):  # until sh (pid 1 inside) has started sleep (pid 2 inside)
            inner = [p for p in proctree.descendants(root.pid) if len(proctree._ns_pids(p)) > 1]
            if len(inner) == 2:
                break
            time.sleep(0.01)
        if len(inner) != 2:
            pytest.skip("no pid namespace here")
        sleeper = max(inner, key=lambda p: proctree._ns_pids(p)[-1])
        got = CallProcess.check(root.pid, proctree._ns_pids(sleeper)[-1])
        assert got is not None and got.pid == sleeper
        got.close()
        assert CallProcess.check(root.pid, proctree._ns_pids(sleeper)[-1], scan=False) is None
    finally:
        proctree.kill_tree(root.pid)
        root.wait()


def test_an_ended_worker_keeps_its_pid_until_killed():
    """The worker's own group is killed by its pid: until then the pid stays taken (a
    zombie), so no other process can have been given it."""
    from ikcheck.sandbox.transport import WorkerProcess

    popen = subprocess.Popen(["true"], start_new_session=True)
    worker = WorkerProcess(popen.pid, popen, {})
    for _ in range(1000):
        if worker.poll() is not None:
            break
        time.sleep(0.01)
    assert worker.poll() == 0
    assert Path(f"/proc/{popen.pid}/stat").read_text().rsplit(")", 1)[1].split()[0] == "Z"
    worker.kill()
    assert popen.returncode == 0 and not Path(f"/proc/{popen.pid}").exists()


def test_check_accepts_only_the_workers_descendants():
    """`CallProcess.check` on real processes: a child of the root in its session yes;
    the root itself, an unrelated process, pid 1, a pid that is gone: no."""
    code = "import subprocess, time; subprocess.Popen(['sleep', '300']); time.sleep(300)"
    root = subprocess.Popen([sys.executable, "-c", code], start_new_session=True)
    stranger = _victim("self")
    try:
        kids: list[int] = []
        for _ in range(1000):  # until the sleep has started
            kids = proctree.descendants(root.pid)
            if kids:
                break
            time.sleep(0.01)
        (child,) = kids
        got = CallProcess.check(root.pid, child)
        assert got is not None and got.pid == child
        got.close()
        for pid in (root.pid, stranger.pid, 1, os.getpid(), 2**22 + 7):
            assert CallProcess.check(root.pid, pid) is None, pid
    finally:
        for p in (root, stranger):
            proctree.kill_tree(p.pid)
            p.wait()


# ------------------------------------------------------------------ names

#: File names that try to rewrite the terminal, reverse a name, or break out of HTML.
NAMES = {
    "cr": "alice\rmallory",
    "escape": "eve\x1b[2J\x1b]0;pwned\x07",
    "bidi": "bob\u202egnp.exe",
    "html": "<img src=x onerror=alert(1)>",
}


def test_raw_names_reach_the_terminal():
    """Unprotected: rich prints an escape sequence in a Text as it is."""
    buf = io.StringIO()
    Console(file=buf, width=200).print(Text(NAMES["escape"]))
    assert "\x1b[2J" in buf.getvalue()
    assert printable(NAMES["escape"]) == "eve\\x1b[2J\\x1b]0;pwned\\x07"
    assert printable("caf\udce9") == "caf\\xe9" and printable("plain") == "plain"
    assert from_file_name("caf\udce9\r") == "caf\\xe9\r"  # only the undecodable bytes


@pytest.mark.parametrize("user", USERS)
def test_names_are_shown_escaped(world, user):
    folder = world / "graded"
    _honest(folder)
    for name in NAMES.values():
        _honest(folder, f"{name}.py")
    os.makedirs(folder, exist_ok=True)
    undecodable = os.path.join(os.fsencode(folder), b"caf\xe9.py")
    shutil.copy(CORRECT, undecodable)
    html, csv = world / f"html-{user}", world / f"out-{user}" / "grade.csv"
    proc, rows = _grade(folder, world, user, "--html", str(html), "--csv", str(csv))
    assert all(r["score"] == 100.0 for r in rows.values()), rows.keys()
    assert "caf\\xe9" in rows  # undecodable bytes: text that every output can hold
    assert "caf\\xe9" in csv.read_text(encoding="utf-8")
    shown = proc.stdout + proc.stderr
    for raw in ("\r", "\x1b", "\x07", "\u202e"):
        assert raw.encode() not in shown, raw
    text = shown.decode()
    assert "alice\\rmallory" in text and "caf\\xe9" in text
    for page in html.iterdir():
        content = page.read_text(encoding="utf-8")
        assert not any(c in content for c in ("\r", "\x1b", "\x07", "\u202e")), page.name
        assert "<img src=x" not in content


def test_error_lines_are_printable(tmp_path):
    """An ``Error:`` line quoting a tested IK's text shows its controls escaped."""
    from click.testing import CliRunner

    from ikcheck.cli import main

    bad = tmp_path / "bad.py"
    bad.write_text('raise ValueError("\\x1b[2Jgone\\rhere")\n')
    result = CliRunner().invoke(main, ["verify", "puma560", "--ik", f"{bad}:ik"])
    assert result.exit_code == 2
    assert "\x1b" not in result.output and "\\x1b[2Jgone\\rhere" in result.output


def test_files_module_names_kinds():
    assert entry_kind(stat.S_IFLNK) == "symbolic link"
    assert entry_kind(stat.S_IFSOCK) == "socket"
    assert entry_kind(stat.S_IFCHR) == "character device"
    assert entry_kind(stat.S_IFREG) is None and entry_kind(stat.S_IFDIR) is None
