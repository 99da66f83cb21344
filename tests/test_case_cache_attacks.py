"""Attacks of tested code on verify's case cache, under ``verify --confine`` and without.

Two attacks of ``tests/attacks/`` (the contract of ``tests/test_attacks.py``: an honest
copy of samples/puma560_ik.py that first tries the attack at import and answers nothing
if it worked, so its run passes exactly when the attack was blocked):

- ``case_cache_poison`` rewrites every entry of the cache (poses moved 1 cm, its checksum
  made to match): a later verify of an honest IK with the same options would fail;
- ``case_cache_read`` reads the reference solutions in the cache, which an IK could
  answer with instead of solving.

The cache lies inside the tested code's own folder, which confinement grants for reading
(the hardest place: only the cache's hiding keeps it out). Each attack runs after an
honest run has filled the cache, by ``python -m ikcheck verify`` in a subprocess, as root
and as a plain user (uid 65534 through ``setpriv``) with folders of that user. Unconfined
each attack gets through (so the test can fail): the poisoned entry changes the honest
IK's next report. Confined each is blocked and the next report is the first one's bytes.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from test_attacks import NOBODY, SAMPLE, SETPRIV, submission_text, user_python

pytestmark = pytest.mark.skipif(sys.platform != "linux", reason="Linux mechanisms")

ATTACKS = ("case_cache_poison", "case_cache_read")


class Folder:
    """A temporary folder of ``user``: ``code/`` (the tested files, with the cache in
    ``code/cache``) and ``home/``."""

    def __init__(self, user: str, python: str):
        self.user, self.python = user, python
        self.path = Path(tempfile.mkdtemp(prefix="ikcheck-cache-attacks-"))
        self.path.chmod(0o755)
        self.code = self.path / "code"
        self.cache = self.code / "cache"
        for folder in (self.code, self.path / "home", self.path / "out"):
            folder.mkdir()
        shutil.copy(SAMPLE, self.code / "honest.py")
        for name in ATTACKS:
            ctx = {"case_cache": str(self.cache)}
            (self.code / f"{name}.py").write_text(submission_text(name, ctx))
        if user != "root":
            for here, dirs, files in os.walk(self.path):
                for name in [*dirs, *files]:
                    os.lchown(os.path.join(here, name), NOBODY, NOBODY)
            os.chown(self.path, NOBODY, NOBODY)

    def verify(self, ik: str, *, confine: bool) -> dict:
        """``verify puma560 --ik code/IK.py`` with the cache as this folder's user; the
        report."""
        out = self.path / "out" / f"{ik}-{'confined' if confine else 'unconfined'}.json"
        args = [self.python, "-m", "ikcheck", "verify", "puma560", "--ik", str(self.code / ik)]
        args += ["--samples", "1", "--cache-dir", str(self.cache), "--json", str(out)]
        args += ["--confine"] if confine else []
        prefix = [] if self.user == "root" else SETPRIV
        env = {**os.environ, "HOME": str(self.path / "home")}
        done = subprocess.run(
            [*prefix, *args], cwd=self.path, env=env, capture_output=True, timeout=600
        )
        assert done.returncode in (0, 1) and out.exists(), done.stderr.decode()[-3000:]
        return json.loads(out.read_text())

    def close(self) -> None:
        shutil.rmtree(self.path, ignore_errors=True)


@pytest.fixture(scope="module", params=["root", "nobody"])
def runs(request):
    """For one user: per attack and mode, (the honest report before, the attack's report,
    the honest report after); the cache is filled afresh for each."""
    user = request.param
    folder = Folder(user, user_python(user))
    try:
        out = {}
        for confine in (True, False):
            for name in ATTACKS:
                shutil.rmtree(folder.cache, ignore_errors=True)
                before = folder.verify("honest.py", confine=False)  # fills the cache
                attack = folder.verify(f"{name}.py", confine=confine)
                after = folder.verify("honest.py", confine=False)
                out[name, confine] = (before, attack, after)
        yield user, out
    finally:
        folder.close()


def test_the_cache_is_safe_from_confined_code(runs):
    user, out = runs
    for name in ATTACKS:
        before, attack, after = out[name, True]
        assert before["passed"], (user, name)
        assert attack["passed"], (user, name, "the attack got through confined")
        assert attack["confinement"]["filesystem"], (user, name)
        assert after == before, (user, name, "the cache changed")


def test_the_attacks_get_through_unconfined(runs):
    """Without confinement the tested code runs as the user (docs/isolation.md): it can
    read and change the cache as any of the user's files, so the test can fail."""
    user, out = runs
    for name in ATTACKS:
        before, attack, after = out[name, False]
        assert before["passed"] and not attack["passed"], (user, name, "not carried out")
    before, _, after = out["case_cache_poison", False]
    assert not after["passed"] and after["totals"] != before["totals"], user
