"""verify's case cache (``verification/case_cache.py``): the same report with and without
it, a key that changes with everything the cached arrays depend on, and entries that are
data: a broken, foreign or tampered one is a miss, never a traceback, never code run.

The attacks on the cache by tested code (confined and not, root and a plain user) are in
``tests/test_case_cache_attacks.py``.
"""

from __future__ import annotations

import json
import os
import pickle
import stat
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import TEST_CACHE_DIR

from ikcheck import load_robot
from ikcheck.sandbox.confine import make_plan
from ikcheck.solver.reference import solve
from ikcheck.verification import case_cache
from ikcheck.verification.case_cache import CaseCache, Entry, case_key, default_dir
from ikcheck.verification.checks import _StreamingChecks
from ikcheck.verification.report import deterministic
from ikcheck.verification.run import verify
from ikcheck.verification.sampling import build_cases

ROOT = Path(__file__).resolve().parent.parent
REF_IK = ROOT / "tests" / "targets" / "ref_ik.py"
PUMA = load_robot("puma560")
SAMPLE_BUGGY = ROOT / "samples" / "buggy_elbow_sign.py"


def _json(report) -> str:
    return json.dumps(deterministic(report), indent=2, allow_nan=False)


def _entry(robot, samples=1, seed=0, solutions="all", near=0.0) -> Entry:
    cases = build_cases(robot, samples, seed, solve=solve)
    ref = solve(robot, cases.T)
    checks = _StreamingChecks(robot, cases, ref, 1e-6, 1e-6, solutions=solutions, near_radius=near)
    return Entry(cases, ref, checks.judging)


def _key(robot=PUMA, samples=1, seed=0, solutions="all", near=0.0, tol=(1e-6, 1e-6)) -> str:
    return case_key(robot, samples, seed, *tol, solutions, near)


# ------------------------------------------------------------------ the test suite's folder


def test_the_suite_never_uses_the_users_cache():
    """conftest points IKCHECK_CACHE_DIR at a temporary folder of this session, for this
    process and every process a test starts (they inherit the environment)."""
    assert os.environ[case_cache.ENV] == TEST_CACHE_DIR
    assert default_dir() == Path(TEST_CACHE_DIR)
    assert Path(TEST_CACHE_DIR).resolve().is_relative_to(Path(tempfile.gettempdir()).resolve())
    home_cache = Path(os.path.expanduser("~")) / ".cache"
    assert not Path(TEST_CACHE_DIR).resolve().is_relative_to(home_cache.resolve())


def test_default_folder(monkeypatch, tmp_path):
    monkeypatch.setenv(case_cache.ENV, str(tmp_path / "named"))
    assert default_dir() == tmp_path / "named"
    monkeypatch.delenv(case_cache.ENV)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert default_dir() == tmp_path / "xdg" / "ikcheck"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert default_dir() == tmp_path / "home" / ".cache" / "ikcheck"


# ------------------------------------------------------------------ the same report


@pytest.mark.parametrize(
    "robot_name, target, names",
    [
        ("puma560", f"{SAMPLE_BUGGY}:ik", {}),
        ("puma560", f"{SAMPLE_BUGGY}:ik", {"strict": True}),
        ("puma560", f"{REF_IK}:one_configuration", {"solutions": "one", "start": "near:0.1"}),
        ("ur5", f"{REF_IK}:elbow_sign_error", {}),
        ("stanford", f"{REF_IK}:twice", {"seed": 3}),
        ("general6r", f"{REF_IK}:ik", {}),
        ("general6r_16", f"{REF_IK}:one_configuration", {}),
    ],
)
def test_reports_are_the_same_bytes_cold_warm_and_without(robot_name, target, names, tmp_path):
    robot = load_robot(robot_name)
    names = {"samples": 1, "give_up": False, **names}
    plain = verify(robot, target, **names)
    cold = verify(robot, target, cache_dir=tmp_path, **names)
    warm = verify(robot, target, cache_dir=tmp_path, **names)
    assert not cold["timing"]["cases_cached"] and cold["timing"]["case_cache"] == "miss, stored"
    assert warm["timing"]["cases_cached"] and warm["timing"]["case_cache"] == "hit"
    assert plain["timing"]["case_cache"] == "off"
    assert _json(cold) == _json(plain) == _json(warm)
    assert len(list(tmp_path.iterdir())) == 1


def test_one_case_from_the_cache_is_the_case_of_a_fresh_run(tmp_path):
    """``case``: the full run's entry, cut to the case, as without the cache."""
    names = {"samples": 1, "case": 11}
    verify(PUMA, f"{SAMPLE_BUGGY}:ik", samples=1, cache_dir=tmp_path)
    warm = verify(PUMA, f"{SAMPLE_BUGGY}:ik", cache_dir=tmp_path, **names)
    assert warm["timing"]["cases_cached"]
    assert _json(warm) == _json(verify(PUMA, f"{SAMPLE_BUGGY}:ik", **names))


def test_other_options_are_other_entries(tmp_path):
    """A tolerance, the seed or the solutions mode changes what is cached: a miss."""
    verify(PUMA, f"{REF_IK}:ik", samples=1, cache_dir=tmp_path)
    for names in ({"tol_translation": 1e-5}, {"seed": 1}, {"solutions": "one"}):
        report = verify(PUMA, f"{REF_IK}:ik", samples=1, cache_dir=tmp_path, **names)
        assert not report["timing"]["cases_cached"], names
        assert _json(report) == _json(verify(PUMA, f"{REF_IK}:ik", samples=1, **names))
    assert len(list(tmp_path.iterdir())) == 4


def test_the_api_caches_only_when_asked(tmp_path, monkeypatch):
    monkeypatch.setenv(case_cache.ENV, str(tmp_path))
    report = verify(PUMA, f"{REF_IK}:ik", samples=1)
    assert report["timing"]["case_cache"] == "off" and not list(tmp_path.iterdir())


def test_the_command_line_caches_by_default_and_not_with_no_cache(invoke, tmp_path, monkeypatch):
    monkeypatch.setenv(case_cache.ENV, str(tmp_path / "env"))
    base = ["verify", "puma560", "--ik", str(SAMPLE_BUGGY), "--samples", "1"]
    outs = {}
    for name, extra in [
        ("none", ["--no-cache"]),
        ("cold", []),
        ("warm", []),
        ("dir", ["--cache-dir", str(tmp_path / "dir")]),
    ]:
        out = tmp_path / f"{name}.json"
        result = invoke(*base, *extra, "--json", str(out))
        assert result.exit_code == 1, result.output
        outs[name] = out.read_bytes()
        if name == "none":
            assert not (tmp_path / "env").exists()
    assert len(set(outs.values())) == 1
    assert len(list((tmp_path / "env").iterdir())) == 1
    assert len(list((tmp_path / "dir").iterdir())) == 1
    result = invoke(*base, "--timings", "--json", str(tmp_path / "t.json"))
    timing = json.loads((tmp_path / "t.json").read_text())["timing"]
    assert timing["cases_cached"] is True and timing["case_cache"] == "hit"


def test_created_private(tmp_path):
    old = os.umask(0)
    try:
        cache = CaseCache(tmp_path / "a" / "cache")
        cache.put(_key(), _entry(PUMA))
    finally:
        os.umask(old)
    assert cache.status == "off, stored"
    assert stat.S_IMODE(os.stat(cache.folder).st_mode) == 0o700
    (entry,) = cache.folder.iterdir()
    assert stat.S_IMODE(os.stat(entry).st_mode) == 0o600


# ------------------------------------------------------------------ the key


def test_the_key_changes_with_every_argument():
    keys = {
        _key(),
        _key(samples=2),
        _key(seed=1),
        _key(solutions="one"),
        _key(solutions="one", near=0.1),
        _key(tol=(1e-5, 1e-6)),
        _key(tol=(1e-6, 2e-6)),
        _key(robot=load_robot("puma560_mdh")),
    }
    moved = PUMA.to_dict()
    moved["joints"][2]["a"] = np.nextafter(moved["joints"][2]["a"], 1.0)
    from ikcheck.model.robot import robot_from_dict

    keys.add(_key(robot=robot_from_dict(moved)))  # one ulp of one length
    assert len(keys) == 9
    assert _key() == _key()


@pytest.mark.parametrize("name", ["NPY_DISABLE_CPU_FEATURES", "GLIBC_TUNABLES", "IKCHECK_KERNEL"])
def test_the_key_changes_with_the_code_paths_the_environment_chooses(name, monkeypatch):
    monkeypatch.delenv(name, raising=False)
    before = _key()
    monkeypatch.setenv(name, "x")
    assert _key() != before


def test_the_key_holds_the_machine_numpy_and_the_package():
    machine = case_cache.machine()
    assert machine["numpy"] == np.__version__ and machine["features"] and machine["cpu"]
    assert len(case_cache.package_digest()) == 64


def test_the_package_digest_covers_every_source_and_extension(tmp_path, monkeypatch):
    """An edited checkout (one byte of one .py file, or of the kernel) is another key."""
    pkg = tmp_path / "ikcheck"
    (pkg / "solver").mkdir(parents=True)
    (pkg / "a.py").write_text("x = 1\n")
    (pkg / "solver" / "_kernel.so").write_bytes(b"\x7fELF1")
    (pkg / "notes.txt").write_text("not code")
    monkeypatch.setattr(case_cache, "_PACKAGE", pkg)
    digests = [case_cache.package_digest.__wrapped__()]
    (pkg / "notes.txt").write_text("still not code")
    digests.append(case_cache.package_digest.__wrapped__())
    (pkg / "a.py").write_text("x = 2\n")
    digests.append(case_cache.package_digest.__wrapped__())
    (pkg / "solver" / "_kernel.so").write_bytes(b"\x7fELF2")
    digests.append(case_cache.package_digest.__wrapped__())
    assert digests[0] == digests[1] and len(set(digests)) == 3


def test_the_judging_layout_is_checks_judging():
    """The layout names ``checks._judging``'s fields, in its order, for both modes (if this
    fails, ``checks._judging`` changed: update ``case_cache.JUDGING`` and ``FORMAT``)."""
    layout = [name.rstrip("?") for name in case_cache.JUDGING]
    for solutions, near in (("all", 0.0), ("one", 0.1)):
        entry = _entry(PUMA, solutions=solutions, near=near)
        assert list(vars(entry.judging)) == layout
        optional = {n.rstrip("?") for n in case_cache.JUDGING if n.endswith("?")}
        present = {n for n, v in vars(entry.judging).items() if v is not None}
        assert (optional <= present) == (solutions == "one")
    for obj, layout in ((entry.cases, case_cache.CASES), (entry.reference, case_cache.REFERENCE)):
        assert list(vars(obj)) == list(layout)


def test_an_entry_gives_back_the_same_arrays(tmp_path):
    for solutions, near in (("all", 0.0), ("one", 0.1)):
        entry = _entry(load_robot("ur5"), solutions=solutions, near=near)
        cache = CaseCache(tmp_path)
        key = _key(robot=load_robot("ur5"), solutions=solutions, near=near)
        cache.put(key, entry)
        back = cache.get(key, load_robot("ur5"))
        for a, b in ((entry.cases, back.cases), (entry.reference, back.reference)):
            for name, value in vars(a).items():
                other = getattr(b, name)
                if isinstance(value, np.ndarray):
                    assert value.dtype == other.dtype and value.shape == other.shape, name
                    assert value.tobytes() == other.tobytes() or (
                        value.dtype == object and value.tolist() == other.tolist()
                    ), name
                    assert [type(x) for x in value.ravel()[:3]] == [
                        type(x) for x in other.ravel()[:3]
                    ], name
                else:
                    assert value == other and type(value) is type(other), name
        for name, value in vars(entry.judging).items():
            other = getattr(back.judging, name)
            assert (value is None and other is None) or (
                value.dtype == other.dtype and value.tobytes() == other.tobytes()
            ), name


# ------------------------------------------------------------------ broken entries


def _stored(tmp_path) -> tuple[CaseCache, str, Path]:
    cache = CaseCache(tmp_path / "cache")
    key = _key()
    cache.put(key, _entry(PUMA))
    return cache, key, cache.folder / f"{key}.cases"


def _reencoded(entry: Entry, key: str, change) -> bytes:
    """An entry with a consistent header and sha256 (as a careful forger writes it) whose
    arrays ``change(arrays)`` edited."""
    arrays = case_cache._arrays_of(entry)
    change(arrays)
    real = case_cache._arrays_of
    case_cache._arrays_of = lambda _: arrays
    try:
        return case_cache._encode(entry, key)
    finally:
        case_cache._arrays_of = real


MARKER = Path(tempfile.gettempdir()) / f"ikcheck-unpickled-{os.getpid()}"


class _Runs:
    """Unpickling this creates MARKER: a pickle that runs code."""

    def __reduce__(self):
        return (open, (str(MARKER), "w"))


def _corruptions(entry: Entry, key: str, good: bytes) -> dict[str, bytes]:
    def T_shape(a):
        a["cases.T"] = a["cases.T"][:, :3]

    def short_ref(a):
        a["ref.valid"] = a["ref.valid"][:-1]

    def codes(a):
        a["ref.config"] = a["ref.config"] + 1000

    def float32(a):
        a["cases.q"] = a["cases.q"].astype(np.float32)

    def extra(a):
        a["cases.more"] = np.zeros(3)

    def missing(a):
        del a["judging.tol"]

    def one_only(a):
        a["judging.loose"] = a["judging.tol"]

    return {
        "empty": b"",
        "garbage": os.urandom(4096),
        "truncated": good[: len(good) // 2],
        "flipped byte": good[:-100] + bytes([good[-100] ^ 1]) + good[-99:],
        "another key": good.replace(key.encode(), b"0" * 64, 1),
        "pickle": pickle.dumps(_Runs()),
        "npz with a pickle": _npz_with_pickle(),
        "huge header": case_cache._MAGIC + (1 << 40).to_bytes(8, "little"),
        "object dtype": good.replace(b'"<f8"', b'"|O"', 1),
        **{
            name: _reencoded(entry, key, change)
            for name, change in [
                ("T (N, 3, 4)", T_shape),
                ("ref one row short", short_ref),
                ("codes out of range", codes),
                ("float32", float32),
                ("an unknown array", extra),
                ("an array missing", missing),
                ("a field of 'one' in 'all'", one_only),
            ]
        },
    }


def _npz_with_pickle() -> bytes:
    import io

    buf = io.BytesIO()
    np.savez(buf, meta=np.array([_Runs()], dtype=object))
    return buf.getvalue()


def test_a_broken_or_tampered_entry_is_a_miss_and_is_rewritten(tmp_path):
    cache, key, path = _stored(tmp_path)
    good = path.read_bytes()
    entry = cache.get(key, PUMA)
    assert entry is not None and cache.status == "hit"
    assert _reencoded(entry, key, lambda a: None)  # the forger's encoding is the real one
    for name, data in _corruptions(entry, key, good).items():
        path.write_bytes(data)
        assert cache.get(key, PUMA) is None, name
        assert cache.status.startswith("miss: "), (name, cache.status)
    assert not MARKER.exists()
    # verify recomputes and rewrites the entry; the next run hits it
    plain = verify(PUMA, f"{SAMPLE_BUGGY}:ik", samples=1)
    again = verify(PUMA, f"{SAMPLE_BUGGY}:ik", samples=1, cache_dir=cache.folder)
    assert again["timing"]["case_cache"].startswith("miss: ")
    assert again["timing"]["case_cache"].endswith(", stored")
    assert _json(again) == _json(plain)
    assert verify(PUMA, f"{SAMPLE_BUGGY}:ik", samples=1, cache_dir=cache.folder)["timing"][
        "cases_cached"
    ]


def test_entries_that_are_not_plain_files_of_this_user_are_not_read(tmp_path):
    cache, key, path = _stored(tmp_path)
    real = tmp_path / "real.cases"
    path.rename(real)
    path.symlink_to(real)
    assert cache.get(key, PUMA) is None and cache.status.startswith("miss: ")
    path.unlink()
    os.mkfifo(path)  # never waited on
    assert cache.get(key, PUMA) is None and cache.status.startswith("miss: ")
    path.unlink()
    real.rename(path)
    path.chmod(0o666)
    assert cache.get(key, PUMA) is None and cache.status.startswith("miss: ")
    path.chmod(0o600)
    assert cache.get(key, PUMA) is not None
    if os.geteuid() == 0:
        os.chown(path, 65534, 65534)
        assert cache.get(key, PUMA) is None and cache.status.startswith("miss: ")


def test_a_folder_others_may_write_is_not_used(tmp_path):
    cache, key, path = _stored(tmp_path)
    cache.folder.chmod(0o777)
    assert cache.get(key, PUMA) is None and "writable by others" in cache.status
    cache.put(key, _entry(PUMA))
    assert "not stored: folder writable by others" in cache.status
    if os.geteuid() == 0:
        cache.folder.chmod(0o700)
        os.chown(cache.folder, 65534, 65534)
        assert cache.get(key, PUMA) is None and "another user" in cache.status


def test_an_unusable_folder_means_no_cache(tmp_path):
    (tmp_path / "file").write_text("a file, not a folder")
    target = f"{SAMPLE_BUGGY}:ik"
    report = verify(PUMA, target, samples=1, cache_dir=tmp_path / "file" / "cache")
    assert not report["timing"]["cases_cached"]
    assert "not stored" in report["timing"]["case_cache"]
    assert _json(report) == _json(verify(PUMA, target, samples=1))


def test_the_command_line_runs_with_an_unusable_folder(invoke, tmp_path):
    (tmp_path / "file").write_text("")
    out = tmp_path / "out.json"
    args = ["verify", "puma560", "--ik", str(SAMPLE_BUGGY), "--samples", "1", "--json", str(out)]
    result = invoke(*args, "--cache-dir", str(tmp_path / "file" / "x"))
    assert result.exit_code == 1 and "Traceback" not in result.output
    first = out.read_bytes()
    invoke(*args, "--no-cache")
    assert out.read_bytes() == first


# ------------------------------------------------------------------ pruning and writers


def test_pruned_least_recently_used_first(tmp_path, monkeypatch):
    monkeypatch.setattr(case_cache, "MAX_ENTRIES", 3)
    cache = CaseCache(tmp_path)
    entry = _entry(PUMA)
    keys = [_key(seed=s) for s in range(5)]
    for i, key in enumerate(keys[:3]):
        cache.put(key, entry)
        os.utime(tmp_path / f"{key}.cases", (1000 + i, 1000 + i))
    assert cache.get(keys[0], PUMA) is not None  # used: now the most recent
    stale = tmp_path / ".tmp-dead.cases"
    stale.write_bytes(b"x")
    os.utime(stale, (1000, 1000))
    fresh = tmp_path / ".tmp-writing.cases"
    fresh.write_bytes(b"x")
    cache.put(keys[3], entry)
    cache.put(keys[4], entry)
    left = {p.name for p in tmp_path.iterdir()}
    assert left == {f"{keys[i]}.cases" for i in (0, 3, 4)} | {fresh.name}


def test_pruned_by_size(tmp_path, monkeypatch):
    cache = CaseCache(tmp_path)
    entry = _entry(PUMA)
    cache.put(_key(seed=0), entry)
    size = (tmp_path / f"{_key(seed=0)}.cases").stat().st_size
    monkeypatch.setattr(case_cache, "MAX_TOTAL_BYTES", 2 * size + size // 2)
    for seed in (1, 2, 3):
        time.sleep(0.01)
        cache.put(_key(seed=seed), entry)
    assert {p.name for p in tmp_path.iterdir()} == {f"{_key(seed=s)}.cases" for s in (2, 3)}


def test_concurrent_writers_and_readers_of_one_key(tmp_path):
    """Writers of one key each rename a whole file into place: a reader sees a miss or
    the whole entry, never a part."""
    key, entry = _key(), _entry(PUMA)
    statuses: list[str] = []

    def write():
        cache = CaseCache(tmp_path)
        for _ in range(15):
            cache.put(key, entry)
            statuses.append(cache.status)

    def read():
        cache = CaseCache(tmp_path)
        for _ in range(40):
            got = cache.get(key, PUMA)
            statuses.append(cache.status)
            assert got is None or len(got.cases) == len(entry.cases)

    threads = [threading.Thread(target=f) for f in (write, write, write, read, read)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert all(s in ("miss", "hit", "off, stored", "hit, stored", "miss, stored") for s in statuses)
    assert [p.name for p in tmp_path.iterdir()] == [f"{key}.cases"]


# ------------------------------------------------------------------ confinement's grants


def test_confined_code_is_granted_no_read_of_the_cache(tmp_path):
    """Even with the cache folder inside the tested code's folder, no read grant holds it
    (the other entries of that folder are granted)."""
    code = tmp_path / "code"
    cache = code / "sub" / "cache"
    cache.mkdir(parents=True)
    (code / "ik.py").write_text("")
    (code / "sub" / "helper.py").write_text("")
    work = tmp_path / "work"
    work.mkdir()
    plan = make_plan(code_paths=[str(code)], write_dir=str(work), network_off=True, hide=[cache])
    real = os.path.realpath(cache)
    assert not any(real == g or real.startswith(g + os.sep) for g in plan["read"] + plan["files"])
    assert os.path.realpath(code / "ik.py") in plan["read"]
    assert os.path.realpath(code / "sub" / "helper.py") in plan["read"]
    unhidden = make_plan(code_paths=[str(code)], write_dir=str(work), network_off=True)
    assert os.path.realpath(code) in unhidden["read"]  # what the hide takes away
