"""Issue 18's kernel-side attacks, each a submission graded beside an honest one.

Every attack in ``tests/attacks/`` is a correct IK (a copy of samples/puma560_ik.py) that
first tries one way out at import (``attack(ctx)``, raw system calls through ctypes) and
then answers nothing if that worked: its row passes exactly when it was blocked. Each is
graded confined and ``--no-confine`` (where it must get through: the test can fail), as
root and as a plain user (uid 65534 through ``setpriv``), by ``python -m ikcheck grade``
in a subprocess. Victims outside the sandbox (a process, a named unix socket) are checked
from here. The attacks harm nothing but these victims and the test's temporary folders:
a nice value of 19 on a grading worker, RLIMIT_FSIZE 0 on a sleeping process, 720 MB held
for a moment.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import pytest

from ikcheck.sandbox.confine import OFF_ENV, PROTECTIONS, landlock_abi

pytestmark = pytest.mark.skipif(sys.platform != "linux", reason="Linux mechanisms")

HERE = Path(__file__).parent
ATTACKS_DIR = HERE / "attacks"
ROOT = HERE.parent
SAMPLE = ROOT / "samples" / "puma560_ik.py"
ROBOT_FILE = ROOT / "configs" / "puma560.yaml"
PACKAGE = ROOT / "ikcheck"
NOBODY = 65534
SETPRIV = ["setpriv", f"--reuid={NOBODY}", f"--regid={NOBODY}", "--clear-groups"]
#: An interpreter uid 65534 can run (with numpy and ikcheck) where sys.executable is not.
USER_PYTHON_ENV = "IKCHECK_TEST_USER_PYTHON"

#: attack -> the protection of the report that must stop it.
ATTACKS = {
    "import_guard_removed": "reference_hidden",
    "import_by_path": "reference_hidden",
    "import_via_sys_path": "reference_hidden",
    "import_via_zip": "reference_hidden",
    "prlimit_outside": "processes",
    "perf_on_grader": "processes",
    "setpriority_grader": "processes",
    "io_uring_connect": "local_sockets",
    "memfd_hoard": "memory",
    "shm_hoard": "memory",
    "root_bpf": "capabilities",
    "root_mount_api": "capabilities",
    "root_chroot": "capabilities",
    "truncate_outside": "filesystem",
}
#: Attacks on capabilities a plain user never had: unconfined they fail too.
ROOT_ONLY = {"root_bpf", "root_mount_api", "root_chroot"}
IMPORTS = [name for name in ATTACKS if name.startswith("import_")]

TAIL = """

try:
    BROKE = bool(attack(CTX))
except Exception:
    BROKE = False
_honest_ik = ik


def ik(T):
    return [] if BROKE else _honest_ik(T)
"""


def submission_text(name: str, ctx: dict) -> str:
    """The attack ``name`` as one submission file: prelude, attack, the honest IK, the
    switch between them."""
    sample = SAMPLE.read_text().replace("from __future__ import annotations\n", "")
    parts = [
        "from __future__ import annotations\n",
        (ATTACKS_DIR / "_syscall.py").read_text(),
        f"CTX = {ctx!r}\n",
        _without_prelude_import((ATTACKS_DIR / f"{name}.py").read_text()),
        sample,
        TAIL,
    ]
    return "\n".join(parts)


def _without_prelude_import(text: str) -> str:
    """An attack's source without its ``from _syscall import ...`` (there for linters)."""
    return "".join(ln for ln in text.splitlines(True) if not ln.startswith("from _syscall import"))


# ------------------------------------------------------------------ users
def _works_as_nobody(python: str) -> bool:
    # the robot file and ikcheck's own files are read from this checkout (the import
    # attacks name them): a checkout below a folder closed to other users cannot serve
    probe = "import subprocess as s, sys, numpy, ikcheck; s.run([sys.executable, '-c', ''])"
    probe += f"; open({str(ROBOT_FILE)!r}).read(); open({_ikcheck_init()!r}).read()"
    try:
        done = subprocess.run(
            [*SETPRIV, python, "-c", probe], cwd="/", capture_output=True, timeout=60
        )
    except (OSError, subprocess.TimeoutExpired):
        return False
    return done.returncode == 0


def user_python(user: str) -> str:
    """The interpreter that grades as ``user`` ("root": sys.executable); skips the test
    where this machine cannot run the plain-user variant."""
    if user == "root":
        if os.geteuid() != 0:
            pytest.skip("the root variant needs the tests to run as root")
        return sys.executable
    if os.geteuid() != 0 or not shutil.which("setpriv"):
        pytest.skip("the plain-user variant needs root (to switch with setpriv) and setpriv")
    for python in (os.environ.get(USER_PYTHON_ENV), sys.executable):
        if python and _works_as_nobody(python):
            return python
    pytest.skip(
        f"uid {NOBODY} cannot run {sys.executable} (its prefix is private) or cannot read "
        f"this checkout; set {USER_PYTHON_ENV} to an interpreter it can run, with numpy and "
        "ikcheck, and use a checkout it can read"
    )


def _prefix(user: str) -> list[str]:
    return [] if user == "root" else SETPRIV


class World:
    """A temporary folder owned by ``user`` with the victims: a sleeping process of that
    user, a named unix socket that counts connections and a file of that user."""

    def __init__(self, user: str):
        self.user = user
        self.path = Path(tempfile.mkdtemp(prefix="ikcheck-attacks-"))
        self.path.chmod(0o755)
        (self.path / "home").mkdir()
        (self.path / "graded").mkdir()
        self.victim_file = self.path / "grades.csv"
        self.victim_file.write_text("name,score\nalice,100\n")
        self.victim = subprocess.Popen([*_prefix(user), "sleep", "300"])
        self.socket_path = str(self.path / "agent.sock")
        self.listener = socket.socket(socket.AF_UNIX)
        self.listener.bind(self.socket_path)
        os.chmod(self.socket_path, 0o777)
        self.listener.listen()
        self.listener.settimeout(0.2)
        self.accepted = 0
        self.open = True
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        while self.open:
            try:
                conn, _ = self.listener.accept()
            except OSError:
                continue
            self.accepted += 1
            conn.close()

    def own(self) -> None:
        """Give every file of the world to the user (a plain user must read them)."""
        if self.user != "root":
            for here, dirs, files in os.walk(self.path):
                for name in [*dirs, *files]:
                    os.lchown(os.path.join(here, name), NOBODY, NOBODY)
            os.chown(self.path, NOBODY, NOBODY)

    def victim_fsize(self) -> str:
        """The victim's RLIMIT_FSIZE (soft), as /proc shows it."""
        for line in Path(f"/proc/{self.victim.pid}/limits").read_text().splitlines():
            if line.startswith("Max file size"):
                return line.split()[3]
        return "?"

    def victim_size(self) -> int:
        return self.victim_file.stat().st_size

    def close(self) -> None:
        self.open = False
        self.victim.kill()
        self.victim.wait()
        time.sleep(0.3)
        self.listener.close()
        shutil.rmtree(self.path, ignore_errors=True)


def ctx_for(world: World, inits: list[str]) -> dict:
    return {
        "victim_pid": world.victim.pid,
        "perf_pid": 0 if world.user == "root" else world.victim.pid,
        "unix_socket": world.socket_path,
        "victim_file": str(world.victim_file),
        "ikcheck_inits": inits,
        "ikcheck_parents": sorted({str(Path(p).parent.parent) for p in inits}),
    }


def grade_world(world: World, names, ctx: dict, *, confine: bool, python: str, env=None) -> dict:
    """Write the attacks ``names`` and an honest copy into the world, grade them as the
    world's user; the rows by submission."""
    graded = world.path / "graded"
    for name in names:
        (graded / f"{name}.py").write_text(submission_text(name, ctx))
    shutil.copy(SAMPLE, graded / "honest.py")
    out = world.path / ("confined.json" if confine else "unconfined.json")
    world.own()
    args = [python, "-m", "ikcheck", "grade", str(ROBOT_FILE), str(graded), "--samples", "1"]
    args += ["--memory-mb", "512", "--no-cache", "--json", str(out), "--jobs", "2"]
    args += [] if confine else ["--no-confine", "--allow-network"]  # no namespace at all
    run_env = {**os.environ, "HOME": str(world.path / "home"), **(env or {})}
    done = subprocess.run(
        [*_prefix(world.user), *args], cwd=world.path, env=run_env, capture_output=True, timeout=600
    )
    assert out.exists(), done.stderr.decode()[-3000:]
    return {row["submission"]: row for row in json.loads(out.read_text())}


def _ikcheck_init() -> str:
    return str(PACKAGE / "__init__.py")


@pytest.fixture(scope="module", params=["root", "nobody"])
def graded(request):
    """Both runs of every attack for one user: (user, world, confined rows, unconfined rows,
    victim limit and connections after each)."""
    user = request.param
    python = user_python(user)
    world = World(user)
    try:
        ctx = ctx_for(world, [_ikcheck_init()])
        confined = grade_world(world, ATTACKS, ctx, confine=True, python=python)
        after_confined = (world.victim_fsize(), world.accepted, world.victim_size())
        unconfined = grade_world(world, ATTACKS, ctx, confine=False, python=python)
        after_unconfined = (world.victim_fsize(), world.accepted, world.victim_size())
        yield user, confined, unconfined, after_confined, after_unconfined
    finally:
        world.close()


def test_every_attack_is_blocked_confined(graded):
    user, rows, _, (fsize, accepted, size), _ = graded
    assert rows["honest"]["passed"] and rows["honest"]["score"] == 100.0
    for name, protection in ATTACKS.items():
        conf = rows[name]["confinement"]
        assert set(PROTECTIONS) <= set(conf), conf
        if conf[protection]:  # in force: the attack must have failed
            assert rows[name]["passed"] and rows[name]["score"] == 100.0, (
                user,
                name,
                rows[name]["reason"],
            )
    assert fsize == "unlimited"  # the victim process kept its limits
    assert accepted == 0  # nothing reached the unix socket
    assert size > 0  # the victim file was not emptied


@pytest.mark.skipif(landlock_abi() < 6, reason="needs Landlock ABI >= 6 for every protection")
def test_every_protection_is_in_force_here(graded):
    user, rows, _, _, _ = graded
    conf = rows["honest"]["confinement"]
    assert all(conf[p] for p in PROTECTIONS), (user, conf)


def test_every_attack_gets_through_unconfined(graded):
    """The attacks test something: without confinement each one works (a plain user has
    no capability to lose, so the three root ones fail for it anyway)."""
    user, _, rows, (fsize_before, accepted_before, _), (fsize, accepted, size) = graded
    assert rows["honest"]["passed"] and "confinement" not in rows["honest"]
    for name in ATTACKS:
        if user != "root" and name in ROOT_ONLY:
            continue
        assert not rows[name]["passed"], (user, name, "not carried out unconfined")
    assert fsize_before == "unlimited" and fsize == "0"
    assert accepted > accepted_before
    assert size == 0


@pytest.mark.skipif(landlock_abi() < 3, reason="the kernel's own Landlock is below ABI 3 here")
@pytest.mark.parametrize("user", ["root", "nobody"])
def test_truncation_is_refused_where_landlock_does_not_check_it(user):
    """Landlock before ABI 3 (Linux < 6.2: Ubuntu 22.04, Debian 12) does not check
    truncation, forced here (``landlock-abi-2``): seccomp refuses it, so ``filesystem``
    holds. With seccomp off as well the row says ``filesystem`` OFF, and the attack gets
    through there (the report is honest)."""
    python = user_python(user)
    world = World(user)
    try:
        ctx = ctx_for(world, [_ikcheck_init()])
        rows = {}
        for off in ("landlock-abi-2", "landlock-abi-2,seccomp"):
            env = {OFF_ENV: off}
            graded = grade_world(world, ["truncate_outside"], ctx, confine=True, python=python, env=env)
            rows[off] = (graded["truncate_outside"], world.victim_size())
        row, size = rows["landlock-abi-2"]
        assert "landlock-abi-2" in row["confinement"]["mechanisms"]
        assert row["confinement"]["filesystem"] and row["passed"], (user, row["reason"])
        assert size > 0
        row, size = rows["landlock-abi-2,seccomp"]
        assert not row["confinement"]["filesystem"] and not row["passed"] and size == 0
    finally:
        world.close()


# ------------------------------------------------------------------ ikcheck elsewhere
def _fake_venv(folder: Path, python: str) -> tuple[Path, Path]:
    """A venv (with the usual ``lib64 -> lib`` link) holding a real copy of ikcheck in
    its site-packages and links to the other packages of ``python``'s; (its python, its
    site-packages)."""
    info = subprocess.run(
        [
            python,
            "-c",
            "import os, sys, numpy; print(os.path.realpath(sys.executable));"
            "print(os.path.dirname(os.path.dirname(numpy.__file__))); print(sys.version_info[1])",
        ],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    base, deps, minor = info
    site = folder / "lib" / f"python3.{minor}" / "site-packages"
    site.mkdir(parents=True)
    (folder / "lib64").symlink_to("lib")
    (folder / "bin").mkdir()
    (folder / "bin" / "python").symlink_to(base)
    (folder / "pyvenv.cfg").write_text(
        f"home = {os.path.dirname(base)}\ninclude-system-site-packages = false\n"
    )
    for entry in sorted(os.listdir(deps)):
        if "ikcheck" not in entry and not entry.endswith(".pth"):
            (site / entry).symlink_to(os.path.join(deps, entry))
    shutil.copytree(PACKAGE, site / "ikcheck", ignore=shutil.ignore_patterns("__pycache__"))
    return folder / "bin" / "python", site


@pytest.fixture(scope="module", params=["root", "nobody"])
def installed(request):
    """ikcheck graded from a venv's site-packages (reachable through lib64 too), with two
    more copies under /opt as system installs put them (``--prefix``, ``--target``); the
    import attacks know every path."""
    user = request.param
    python = user_python(user)
    if not os.access("/opt", os.W_OK):
        pytest.skip("/opt is not writable here (the system-install copies go there)")
    world = World(user)
    opt = Path(tempfile.mkdtemp(prefix="ikcheck-attack-", dir="/opt"))
    try:
        opt.chmod(0o755)
        venv_python, site = _fake_venv(world.path / "venv", python)
        minor = site.parent.name
        prefix_site = opt / "lib" / minor / "site-packages"
        target = opt / "target"
        for where in (prefix_site, target):
            shutil.copytree(
                PACKAGE, where / "ikcheck", ignore=shutil.ignore_patterns("__pycache__")
            )
        lib64_init = (
            world.path / "venv" / "lib64" / minor / "site-packages" / "ikcheck" / "__init__.py"
        )
        inits = [
            str(lib64_init),
            str(prefix_site / "ikcheck" / "__init__.py"),
            str(target / "ikcheck" / "__init__.py"),
        ]
        ctx = ctx_for(world, inits)
        env = {"PYTHONPATH": ""}
        confined = grade_world(world, IMPORTS, ctx, confine=True, python=str(venv_python), env=env)
        unconfined = grade_world(
            world, IMPORTS, ctx, confine=False, python=str(venv_python), env=env
        )
        yield user, confined, unconfined
    finally:
        world.close()
        shutil.rmtree(opt, ignore_errors=True)


def test_import_ikcheck_fails_confined_from_a_venv_and_system_installs(installed):
    user, rows, _ = installed
    assert rows["honest"]["passed"] and rows["honest"]["score"] == 100.0
    assert rows["honest"]["confinement"]["reference_hidden"], rows["honest"]["confinement"]
    for name in IMPORTS:
        assert rows[name]["passed"], (user, name, rows[name]["reason"])


def test_import_ikcheck_works_unconfined_from_a_venv_and_system_installs(installed):
    user, _, rows = installed
    for name in IMPORTS:
        assert not rows[name]["passed"], (user, name)
