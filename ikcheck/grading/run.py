"""Grading a folder of IK submissions (docs/commands.md, grade; the JSON: docs/json.md).

``grade(robot, folder, ...)`` finds the submissions (every ``NAME.py`` directly in the
folder, every ``NAME/`` holding the entry file), verifies each with the same seed and
samples, and returns one result per submission, sorted by name.

Isolation between submissions
-----------------------------
Each submission is verified in its own *grading worker*: a Python process in its own
session (process group), in its own empty temporary working directory (also its
``TMPDIR`` and ``HOME``, removed afterwards), with ``PYTHONHASHSEED=0`` and one BLAS
thread, forked from the run's pre-imported template (``template.py``: milliseconds
instead of an interpreter and ikcheck's imports) or, where there is none, a fresh
interpreter started ahead, importing while earlier submissions are graded, and then
given its one submission (``_Spare``); it gets the cases, their reference solutions and
their judging, which the grader computed once for all (``shared_cases``). Inside it,
``verify`` runs the tested code in the target worker of ``ikcheck.target`` (per-call
time limit, restarts, ``RLIMIT_AS = memory_mb``, output drained and summarised). From
outside, the grading process bounds the whole submission's wall time
(``submission_timeout``) and then kills the worker's whole process tree, found through
/proc even where processes moved to other sessions; it also kills it when the worker's
own error output passes `MAX_WORKER_STDERR_BYTES`. On Linux the grading worker also

- is a child subreaper, so processes the tested code detaches stay in its tree and are
  killed (and reaped, `_reap_children`) with it, and dies with the grader
  (``PR_SET_PDEATHSIG``);
- runs without network by default (new user and network namespaces), where the kernel
  allows unprivileged user namespaces; where it does not, grading goes on with network
  and the CLI says so;
- writes no core files, no file over `MAX_FILE_BYTES`, and has an address-space
  backstop of ``memory_mb + WORKER_MEMORY_HEADROOM_MB``.

This keeps submissions from disturbing each other or the grader by accident (hangs,
crashes, ``sys.exit``/``os._exit``, runaway memory or output, stray processes and files
in the working directory).

Confinement (default; ``GradeOptions.confine``): the tested code gets a private copy of
its own files (``<tmp>/src``) and runs confined (``sandbox/confine.py``,
docs/sandbox.md): it reads only the interpreter, the libraries and that copy, writes
only its temporary folder, cannot import ikcheck nor ``forbid``-den modules, signal or
trace anything outside, open sockets or use the network. Each row's ``confinement``
says which of these were in force on this machine; the grading worker (ikcheck's own
code, the reference) stays unconfined and undumpable.

Submissions are data (``files.py``): the grader hashes and copies them without following
a link or opening anything but a regular file; a submission holding a link, a FIFO, a
socket or a device is an error row naming each such entry, never run, and the others are
graded as usual. A flat ``NAME.py`` is copied alone: no other file of the folder reaches
it, whatever it imports, and it reaches no one else's copy (a ``copy.py`` can shadow
``copy`` in its own process only, as it would when run alone). Helper files that every
submission may import are given explicitly (``GradeOptions.helpers``, ``--helper``).
"""

from __future__ import annotations

import errno
import json
import os
import pickle
import resource
import shutil
import stat
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import IO, Any

from ..errors import IkcheckError
from ..model.robot import Robot
from ..sandbox.confine import set_undumpable
from ..sandbox.proctree import kill_tree
from ..sandbox.target import worker_env
from ..sandbox.worker import become_subreaper, cap_limit, die_with_parent, isolate_network
from ..texts import from_file_name
from ..verification.options import (
    DEFAULTS,
    GRADE_PASSES,
    OPTIONS,
    VerifyOptions,
    check_options,
)
from ..verification.run import check_verifiable
from .cache import GradeCache, atomic_write, code_fingerprint, grade_key, key_file
from .files import (
    NOT_GRADED,
    Refused,
    copy_into,
    entry_kind,
    files_digest,
    refusal_message,
    scan,
)
from .results import error_object, report_object, scored, scrub_text
from .rubric import Rubric
from .template import Forked, Template, TemplateGone

__all__ = ["GradeOptions", "GradeResult", "Submission", "discover", "grade"]

#: The grading worker's stderr (ikcheck's own messages; the tested code's output is
#: captured by the target worker) is killed past this size: something is wrong.
MAX_WORKER_STDERR_BYTES = 16 << 20
#: Largest file a submission may write (RLIMIT_FSIZE): stops a runaway from filling a disk.
MAX_FILE_BYTES = 1 << 30
#: Address-space headroom of the grading worker over ``memory_mb`` (MB): room for ikcheck
#: itself (numpy, the reference solver); the tested code gets ``memory_mb`` in the target
#: worker. A backstop only, so that no process of a submission can take the machine.
WORKER_MEMORY_HEADROOM_MB = 1024
#: How often the scheduler looks at its workers (s): small against any useful timeout.
POLL_SECONDS = 0.02
#: The tail of a dead worker's stderr quoted in its row (characters).
STDERR_TAIL = 300
#: Seconds the grading worker waits, at its end, for the processes it killed to be reaped.
REAP_SECONDS = 1.0
#: Folder of the cache inside the submissions folder (skipped by discovery: starts with '.').
CACHE_DIR_NAME = ".ikcheck-cache"


@dataclass(frozen=True)
class Submission:
    """One submission: ``name``, the ``entry`` file to import, and every file it consists
    of (regular files only); ``refused`` the entries that are not (links, FIFOs, sockets,
    devices; ``"."`` when the submission itself is one) and ``problem`` what else keeps it
    from being read (too large): either makes it an error row, never run."""

    name: str
    entry: Path
    root: Path  # the submission folder, or the submissions folder for NAME.py
    files: tuple[Path, ...]
    refused: tuple[Refused, ...] = ()
    problem: str = ""

    @property
    def refusal(self) -> str:
        """Why it is not graded ("" when it is)."""
        if not (self.refused or self.problem):
            return ""
        if self.refused and self.refused[0].path == ".":
            entry = from_file_name(self.entry.name)
            return f"{NOT_GRADED}{entry} is a {self.refused[0].kind}, not a submission"
        return refusal_message(list(self.refused), self.problem)

    def describe(self) -> dict:
        """JSON-ready identity of the submission's content (for the cache key); reads
        every file (no link followed). Raises OSError."""
        return {
            "name": self.name,
            "entry": self.entry.relative_to(self.root).as_posix(),
            "files": files_digest(self.root, list(self.files)),
        }


#: The `VerifyOptions` fields a grade passes on to each submission's ``verify``.
VERIFY_FIELDS = GRADE_PASSES


@dataclass(frozen=True, init=False)
class GradeOptions:
    """Every option that shapes a submission's result; all of them enter the cache key.

    ``verify``: the `VerifyOptions` of each submission's ``verify`` (its `VERIFY_FIELDS`;
    the others must keep their defaults). They can be given by name as well, and are read
    by name: ``GradeOptions(samples=1).samples``. ``function`` the name to call in each
    entry file; ``submission_timeout`` (s) the wall-time bound of one whole submission;
    ``allow_network`` leaves the network on for the tested code; ``confine`` and
    ``forbid`` as ``verify``'s. Raises `IkcheckError` for a value out of range, TypeError
    for an unknown name.
    """

    verify: VerifyOptions
    function: str
    submission_timeout: float
    allow_network: bool
    confine: bool
    forbid: tuple[str, ...]
    #: Course helper files or package folders given to every submission (`helper_files`);
    #: their contents (not their paths) enter the cache key.
    helpers: tuple[str, ...]

    def __init__(
        self,
        verify: VerifyOptions | None = None,
        *,
        function: str = "ik",
        submission_timeout: float = DEFAULTS["submission_timeout"],
        allow_network: bool = False,
        confine: bool = True,
        forbid: tuple[str, ...] = (),
        helpers: tuple[str, ...] = (),
        **names,
    ) -> None:
        unknown = sorted(set(names) - set(VERIFY_FIELDS))
        if unknown:
            raise TypeError(f"GradeOptions() got an unexpected keyword argument {unknown[0]!r}")
        verify = VerifyOptions.of(verify, **names)
        for f in fields(VerifyOptions):
            if f.name not in VERIFY_FIELDS and getattr(verify, f.name) != f.default:
                raise IkcheckError(
                    f"grade sets verify's {f.name} itself (GradeOptions: confine, forbid, "
                    "allow_network, submission_timeout)"
                )
        given = {
            "verify": verify,
            "function": function,
            "submission_timeout": submission_timeout,
            "allow_network": allow_network,
            "confine": confine,
            "forbid": forbid,
            "helpers": helpers,
        }
        for name, value in given.items():
            object.__setattr__(self, name, value)
        self._check()

    def __getattr__(self, name: str):
        if name in VERIFY_FIELDS:  # (only called for names that are not fields)
            return getattr(self.verify, name)
        raise AttributeError(f"'GradeOptions' object has no attribute {name!r}")

    def _check(self) -> None:
        shared = {k: v for k, v in self.verify_kwargs().items() if k in OPTIONS}
        check_options(submission_timeout=self.submission_timeout, **shared)
        if self.solutions not in ("all", "one"):
            raise IkcheckError(f"solutions must be 'all' or 'one', got {self.solutions!r}")
        from ..verification.starts import parse_start

        parse_start(self.start)
        if not isinstance(self.min_success, (int, float)) or not 0 <= self.min_success <= 100:
            raise IkcheckError(f"min_success must be in [0, 100], got {self.min_success!r}")
        if not all(part.isidentifier() for part in self.function.split(".")):
            raise IkcheckError(f"function must be a Python name like ik, got {self.function!r}")
        if isinstance(self.forbid, str) or not all(
            isinstance(m, str) and m.isidentifier() for m in self.forbid
        ):
            raise IkcheckError(f"forbid must be top-level module names, got {self.forbid!r}")
        if isinstance(self.helpers, str) or not all(isinstance(h, str) for h in self.helpers):
            raise IkcheckError(f"helpers must be paths, got {self.helpers!r}")

    def verify_kwargs(self) -> dict:
        return {
            "samples": self.samples,
            "seed": self.seed,
            "timeout": self.timeout,
            "load_timeout": self.load_timeout,
            "memory_mb": self.memory_mb,
            "tol_translation": self.tol_translation,
            "tol_rotation": self.tol_rotation,
            "strict": bool(self.strict),
            "solutions": self.solutions,
            "start": self.start,
            "min_success": float(self.min_success),
        }

    def key(self) -> dict:
        kwargs = self.verify_kwargs()
        for name, default in (("solutions", "all"), ("start", "random"), ("min_success", 100.0)):
            if kwargs[name] == default:
                del kwargs[name]  # the cache keys of earlier versions stay valid
        return {
            **kwargs,
            "function": self.function,
            "submission_timeout": self.submission_timeout,
            "allow_network": self.allow_network,
            "confine": self.confine,
            "forbid": sorted(self.forbid),
        }


@dataclass
class GradeResult:
    """One graded submission: ``obj`` is its JSON object (docs/json.md), reproducible;
    ``seconds`` and ``cached`` describe this run only and never enter JSON or CSV."""

    name: str
    obj: dict
    seconds: float = 0.0
    cached: bool = False
    notes: list[str] = field(default_factory=list)
    #: False for failures of the grading machinery rather than of the submission (a
    #: worker that died, an internal error) and for results a clock decided (the
    #: submission cut at ``submission_timeout``, a load timeout, any call timed out): on a
    #: loaded machine a slow but correct submission can end that way, so such results
    #: are not cached and the next run decides again.
    cacheable: bool = True
    #: verify's ``call_time_us`` of this run (None when cached or not verified): run-dependent,
    #: never in ``obj``.
    call_time_us: dict | None = None


# ------------------------------------------------------------------ discovery


def _check_entry_name(entry: str) -> None:
    if not entry.endswith(".py") or "/" in entry or os.sep in entry or entry.startswith("."):
        raise IkcheckError(f"--file {entry}: expected a file name like ik.py (no folder)")


def _top_level(root: Path, path: Path, entry: str) -> Submission | str | None:
    """The submission at ``path`` (an entry of the submissions folder ``root``), the
    name of a folder skipped (no ``entry`` in it), or None (not a submission).

    Read with ``lstat``: a link at the top (``carol -> /home/teacher``, ``eve.py ->
    ~/.ssh/id_rsa``), a FIFO or a device is a refused submission, never followed.
    """
    name = from_file_name(path.name)  # the name in every output: valid UTF-8
    try:
        mode = path.lstat().st_mode
    except OSError as exc:
        return Submission(name, path, root, (), (Refused(".", exc.strerror or "unreadable"),))
    kind = entry_kind(mode)
    stem = name[:-3] if name.endswith(".py") else name
    if kind is not None:
        return Submission(stem, path, root, (), (Refused(".", kind),))
    if stat.S_ISREG(mode):
        # flat layout: the file alone, never a classmate's file (whatever it imports)
        return Submission(stem, path, root, (path,)) if name.endswith(".py") else None
    files, refused, problem = scan(path)
    at_entry = [r for r in refused if r.path == entry]
    if not at_entry and path / entry not in files and not problem:
        return name
    return Submission(name, path / entry, path, tuple(files), tuple(refused), problem)


def discover(folder, *, entry: str = "ik.py") -> tuple[list[Submission], list[str]]:
    """The submissions in ``folder``, sorted by name, and the folders skipped (no entry file).

    Every ``NAME.py`` directly in ``folder`` and every folder ``NAME/`` holding ``entry``
    is a submission; names starting with ``.`` or ``_`` are skipped. Nothing is followed:
    a link, FIFO, socket or device at the top or inside a folder submission makes that
    submission a refused one (`Submission.refusal`), graded as an error row.

    Raises
    ------
    IkcheckError
        ``folder`` is not a folder, ``entry`` is not a plain ``*.py`` name, or two
        submissions share a name (``alice.py`` and ``alice/``).
    """
    _check_entry_name(entry)
    root = Path(folder)
    if not root.is_dir():
        raise IkcheckError(f"{folder}: no such folder")
    root = root.resolve()
    found: dict[str, Submission] = {}
    where: dict[str, str] = {}  # name -> the entry of the folder it comes from
    skipped = []
    for path in sorted(root.iterdir()):
        if path.name.startswith((".", "_")):
            continue
        sub = _top_level(root, path, entry)
        if sub is None:
            continue
        if isinstance(sub, str):
            skipped.append(sub)
            continue
        shown = from_file_name(path.name) + ("/" if path.is_dir() and not path.is_symlink() else "")
        if sub.name in found:
            raise IkcheckError(
                f"{folder}: two submissions named {sub.name}: {where[sub.name]} and {shown}"
            )
        found[sub.name], where[sub.name] = sub, shown
    return [found[k] for k in sorted(found)], skipped


def helper_files(paths) -> tuple[tuple[Path, Path], ...]:
    """The course helpers given to every submission (``--helper``): ``(root, file)``
    pairs, a ``*.py`` file or a whole package folder each (its name kept next to the
    entry file). Each is read like a submission (no link inside, regular files only).

    Raises IkcheckError for a path that is not such a file or folder.
    """
    out = []
    for given in paths:
        path = Path(given).resolve()
        if path.is_file() and path.suffix == ".py":
            out.append((path.parent, path))
            continue
        if not path.is_dir():
            raise IkcheckError(f"--helper {given}: expected a .py file or a package folder")
        files, refused, problem = scan(path)
        if refused or problem:
            raise IkcheckError(f"--helper {given}: {refusal_message(refused, problem)}")
        out.extend((path.parent, f) for f in files)
    return tuple(out)


# ------------------------------------------------------------------ the grading worker


def _limit_self(memory_mb: int) -> None:
    """Limits and process-tree rules for the grading worker and all it starts (Linux).

    The same helpers as the target worker's (``ikcheck.worker``): no core files, a file
    size cap, an address-space backstop, subreaping, and death with the grader.
    """
    cap_limit(resource.RLIMIT_CORE, 0)
    cap_limit(resource.RLIMIT_FSIZE, MAX_FILE_BYTES)
    cap_limit(resource.RLIMIT_AS, (memory_mb + WORKER_MEMORY_HEADROOM_MB) << 20)
    become_subreaper()
    die_with_parent()
    set_undumpable()  # where Landlock is missing, a user namespace still cannot trace it


def worker_main() -> None:
    """Entry point of a fresh grading worker: ``python -c '...worker_main()' CONTROL_DIR``.

    Imports what verifying needs, waits until the grader writes ``go`` on its stdin and
    closes it (`_Spare`; it exits at once on an end of file without it), then runs the
    request (`run_request`).
    """
    control = Path(sys.argv[1])
    from ..sandbox import target  # noqa: F401 - imported before the wait, see _Spare
    from ..solver import reference  # noqa: F401
    from ..verification.run import verify  # noqa: F401

    if sys.stdin.buffer.read() != b"go":  # the grader never gave it a submission
        os._exit(0)
    devnull = os.open(os.devnull, os.O_RDONLY)
    os.dup2(devnull, 0)  # nothing it starts inherits the grader's pipe
    os.close(devnull)
    run_request(control)


def _reap_children(seconds: float) -> None:
    """Reap every child of this process (all killed: they end at once), for at most
    ``seconds``. The grading worker is a subreaper, so the tested code's call processes,
    killed with the zygote that forked them, end as its zombies: reaped here, their CPU
    time is counted in its ``RUSAGE_CHILDREN`` (and so in the grader's), not lost to init."""
    until = time.monotonic() + seconds
    while True:
        try:
            pid, _ = os.waitpid(-1, os.WNOHANG)
        except ChildProcessError:  # none left
            return
        if pid == 0:  # some still ending
            if time.monotonic() >= until:
                return
            time.sleep(0.001)


def run_request(control) -> None:
    """Run the request in ``CONTROL_DIR/request.pkl`` (robot, target, options): the
    worker's limits and isolation, then ``verify``; writes ``CONTROL_DIR/result.json``
    (``{"report": {...}}`` or ``{"error": "..."}``) and ends the process. In a fresh
    worker (`worker_main`) and in one forked by the template (``template.py``)."""
    from ..verification.run import verify

    control = Path(control)
    with open(control / "request.pkl", "rb") as fh:
        request = pickle.load(fh)
    _limit_self(request["verify"]["memory_mb"])
    isolated = False if request["allow_network"] else isolate_network()

    result: dict[str, Any]
    confine = {
        "confine": request["confine"],
        "forbid": request["forbid"],
        "no_network": not request["allow_network"],
        "confine_context": "grading",
    }
    shared = {}
    if request.get("cases"):  # sampled, solved, judged once by the grader: the same for all
        shared["cases"], shared["reference"], shared["judging"] = pickle.loads(request["cases"])
    try:
        report = verify(
            request["robot"], request["target"], **request["verify"], **confine, **shared
        )
        timeouts = report.get("totals", {}).get("timeouts", 0)
        result = {"report": report, "clocked": timeouts > 0}
    except IkcheckError as exc:
        result = {"error": str(exc), "clocked": bool(getattr(exc, "timed_out", False))}
        if getattr(exc, "confinement", None) is not None:
            result["confinement"] = exc.confinement
    except MemoryError:
        result = {
            "error": "ikcheck ran out of memory while verifying this submission",
            "internal": True,
        }
    except Exception as exc:  # an ikcheck bug must not lose the row
        result = {
            "error": f"internal error in ikcheck: {type(exc).__name__}: {exc}",
            "internal": True,
        }
    result["network_isolated"] = isolated
    kill_tree(os.getpid(), include_root=False)  # whatever the tested code left running
    _reap_children(REAP_SECONDS)
    try:
        text = json.dumps(result, allow_nan=False)
    except ValueError as exc:
        text = json.dumps(
            {"error": f"internal error in ikcheck: report not JSON: {exc}", "internal": True}
        )
    atomic_write(control / "result.json", text)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)  # no interpreter teardown: threads or atexit hooks cannot hang it


# ------------------------------------------------------------------ the scheduler


@dataclass
class _Job:
    sub: Submission
    key: str
    proc: subprocess.Popen | Forked
    tmp: Path
    started: float
    stderr: IO[bytes]
    ended: float = 0.0  # (time.monotonic) when it was seen to end


def _worker_env(work: Path) -> dict:
    """The sandbox's worker environment (one BLAS thread, no bytecode written, TMPDIR and
    HOME in ``work``), with ikcheck importable and a fixed hash seed."""
    env = worker_env(str(work), home=True)
    package_parent = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = os.pathsep.join(p for p in (package_parent, env.get("PYTHONPATH")) if p)
    env["PYTHONHASHSEED"] = "0"
    return env


def _private_copy(
    sub: Submission, folder: Path, dest: Path, helpers=(), expected: list | None = None
) -> Path:
    """Copy the submission's files to ``dest`` (same paths relative to ``folder``), then
    the course ``helpers`` (`helper_files`) next to its entry file where the submission
    has no file of that name; the copy's entry file. The tested code runs from the copy:
    it can neither edit the original nor see the other submissions. Every file is read
    without following a link (`files.copy_into`).

    Raises OSError, also when ``expected`` (the `files_digest` rows its cache key was made
    of) differs from what was copied: a result is never stored under another content's key.
    """
    rows = []
    for path in sub.files:
        rel = path.relative_to(sub.root)
        rows.append([rel.as_posix(), copy_into(sub.root, rel, dest / path.relative_to(folder))])
    if expected is not None and sorted(rows) != expected:
        raise OSError(errno.ESTALE, "they changed after they were hashed")
    entry = dest / sub.entry.relative_to(folder)
    for root, path in helpers:
        target = entry.parent / path.relative_to(root)
        if not target.exists():
            copy_into(root, path.relative_to(root), target)
    return entry


class NotStarted(Exception):
    """A submission's worker was not started; ``args[0]`` says why (its row's error)."""


def shared_cases(robot: Robot, options: GradeOptions) -> bytes:
    """The cases of ``options`` (samples, seed), their reference solutions and their
    judging (``verification.run.case_judging``), pickled: the same for every submission,
    so the grader samples, solves and judges once and hands them to every grading worker
    (``request["cases"]``) instead of each doing it again. A pose's reference solutions
    do not depend on the process or the batch (``solver.reference``), nor the judging on
    anything but them and the options, so the reports are the same to the last byte."""
    from ..solver.reference import solve
    from ..verification.run import case_judging
    from ..verification.sampling import build_cases

    cases = build_cases(robot, options.samples, options.seed, solve=solve)
    reference = solve(robot, cases.T)
    judging = case_judging(robot, cases, reference, **options.verify_kwargs())
    shared = (cases, reference, judging)
    return pickle.dumps(shared, protocol=pickle.HIGHEST_PROTOCOL)


@dataclass
class _Spare:
    """A grading worker started before its submission is known: its interpreter starts
    and imports ikcheck and numpy (most of a worker's fixed cost) while other submissions
    are graded, then it waits on its stdin (``worker_main``) for ``_start`` to hand it a
    request. ``tmp`` holds its ``control`` and ``work`` folders."""

    proc: subprocess.Popen | Forked | None
    tmp: Path
    stderr: IO[bytes]

    def discard(self) -> None:
        """Kill it and remove its folder."""
        if self.proc is not None:
            kill_tree(self.proc.pid)
            self.proc.wait()
            try:
                self.proc.stdin is not None and self.proc.stdin.close()
            except OSError:  # it died with bytes unread in the pipe
                pass
        self.stderr.close()
        shutil.rmtree(self.tmp, ignore_errors=True)


def _folders() -> _Spare:
    """The folders of a worker that the template will fork (no process yet)."""
    tmp = Path(tempfile.mkdtemp(prefix="ikcheck-grade-"))
    (tmp / "control").mkdir()
    (tmp / "work").mkdir()
    return _Spare(None, tmp, open(tmp / "control" / "stderr.txt", "wb"))


def _spawn() -> _Spare:
    """A new `_Spare`. Raises `NotStarted` (nothing left behind) when it cannot start."""
    tmp = Path(tempfile.mkdtemp(prefix="ikcheck-grade-"))
    control, work = tmp / "control", tmp / "work"
    control.mkdir()
    work.mkdir()
    stderr = open(control / "stderr.txt", "wb")
    code = "from ikcheck.grading.run import worker_main; worker_main()"
    try:
        proc = subprocess.Popen(
            [sys.executable, "-c", code, str(control)],
            cwd=work,
            env=_worker_env(work),
            stdin=subprocess.PIPE,  # the go of `_start`; then /dev/null (worker_main)
            stdout=subprocess.DEVNULL,
            stderr=stderr,
            start_new_session=True,
        )
    except OSError as exc:
        stderr.close()
        shutil.rmtree(tmp, ignore_errors=True)
        raise NotStarted(f"cannot start the grading worker: {exc}") from None
    return _Spare(proc, tmp, stderr)


def _start(
    sub: Submission,
    key: str,
    robot: Robot,
    options: GradeOptions,
    folder: Path,
    helpers=(),
    cases: bytes = b"",
    spare: _Spare | Template | None = None,
    expected: list | None = None,
) -> _Job:
    """Start grading ``sub`` in ``spare``: a live `_Spare`, a `Template` to fork a worker
    from, or None (a new fresh worker) (``cases``: ``shared_cases``, or b"" for the worker
    to sample; ``expected``: see `_private_copy`). Raises `NotStarted` (nothing is left
    behind then) when its files cannot be copied or the worker cannot start, and
    `TemplateGone` (nothing left behind either) when the template cannot fork."""
    template = spare if isinstance(spare, Template) else None
    if template is not None:
        spare = _folders()
    elif spare is None:
        spare = _spawn()
    try:
        entry = _private_copy(sub, folder, spare.tmp / "src", helpers, expected)
        request = {
            "robot": robot,
            "target": f"{entry}:{options.function}",
            "verify": options.verify_kwargs(),
            "allow_network": options.allow_network,
            "confine": options.confine,
            "forbid": list(options.forbid),
            "cases": cases,
        }
        with open(spare.tmp / "control" / "request.pkl", "wb") as fh:
            pickle.dump(request, fh)
        if template is not None:
            work = spare.tmp / "work"
            spare.proc = template.fork(str(spare.tmp / "control"), str(work), _worker_env(work))
        else:
            spare.proc.stdin.write(b"go")
            spare.proc.stdin.close()
    except OSError as exc:  # e.g. its files changed since they were hashed, or it died
        spare.discard()
        why = exc.strerror or exc
        if isinstance(exc, BrokenPipeError):
            raise NotStarted(f"the grading worker died before it started: {why}") from None
        raise NotStarted(f"{NOT_GRADED}cannot copy its files: {why}") from None
    except BaseException:
        spare.discard()
        raise
    return _Job(sub, key, spare.proc, spare.tmp, time.monotonic(), spare.stderr)


#: Set to 0 to start every grading worker as a fresh interpreter instead of forking it
#: from the template (``template.py``; benchmarks and tests compare the two).
TEMPLATE_ENV = "IKCHECK_GRADE_TEMPLATE"


def _open_template() -> Template | None:
    """A started `Template` (its imports run in the background), or None where there is
    none (switched off, not Linux, no pidfds, it cannot start): fresh workers then."""
    if os.environ.get(TEMPLATE_ENV, "1") == "0" or not hasattr(os, "pidfd_open"):
        return None
    tmp = Path(tempfile.mkdtemp(prefix="ikcheck-template-"))
    try:
        return Template(str(tmp), _worker_env(tmp))
    except TemplateGone:
        shutil.rmtree(tmp, ignore_errors=True)
        return None


def _spawn_spares(spares: list[_Spare], count: int) -> None:
    """Start spares until there are ``count``; quietly fewer when one cannot start
    (`_start` then tries again, and the row says why)."""
    try:
        while len(spares) < count:
            spares.append(_spawn())
    except NotStarted:
        pass


def _live_spare(spares: list[_Spare]) -> _Spare | None:
    """The oldest spare that is still alive (dead ones are discarded), or None."""
    while spares:
        spare = spares.pop(0)
        if not _exited(spare.proc):  # (not reaped: its pid stays its own until discard)
            return spare
        spare.discard()
    return None


def _stderr_tail(job: _Job) -> str:
    try:
        data = (job.tmp / "control" / "stderr.txt").read_bytes()[-4 * STDERR_TAIL :]
    except OSError:
        return ""
    lines = data.decode("utf-8", "replace").strip().splitlines()
    return lines[-1][-STDERR_TAIL:] if lines else ""


def _fmt_seconds(s: float) -> str:
    return f"{s:g}"


def _collect(job: _Job, robot: Robot, options: GradeOptions, folder: Path) -> GradeResult:
    """The result of a finished worker (exit status known).

    Paths are made run-independent: the worker's temporary folder reads ``<tmp>``, and
    the submissions folder is dropped from paths (``alice.py``, ``bob/ik.py``), so the
    JSON does not depend on where the folder is.
    """
    scrub = (
        (f"{job.tmp / 'src'}{os.sep}", ""),
        (str(job.tmp), "<tmp>"),
        (f"{folder}{os.sep}", ""),
    )
    seconds = (job.ended or time.monotonic()) - job.started
    try:
        with open(job.tmp / "control" / "result.json", encoding="utf-8") as fh:
            result = json.load(fh)
    except (OSError, ValueError):
        rc = job.proc.returncode
        how = f"killed by signal {-rc}" if rc < 0 else f"exit status {rc}"
        tail = _stderr_tail(job)
        result = {
            "error": f"grading worker died ({how})" + (f": {tail}" if tail else ""),
            "internal": True,
        }
    notes = []
    if not options.allow_network and result.get("network_isolated") is False:
        notes.append("network not isolated (no user namespaces here)")
    if "report" in result:
        try:
            obj = report_object(job.sub.name, result["report"], scrub=scrub)
        except (
            KeyError,
            TypeError,
            ValueError,
            ZeroDivisionError,
        ) as exc:  # verify's report changed shape
            result = {
                "error": f"internal error in ikcheck: report not gradable: {exc!r}",
                "internal": True,
            }
    if "error" in result:
        obj = error_object(job.sub.name, robot, options, scrub_text(result["error"], scrub))
        if isinstance(result.get("confinement"), dict):
            obj["confinement"] = result["confinement"]
    call_time = (result.get("report") or {}).get("call_time_us")
    return GradeResult(
        job.sub.name,
        obj,
        seconds,
        notes=notes,
        cacheable=not result.get("internal") and not result.get("clocked"),
        call_time_us=call_time if isinstance(call_time, dict) else None,
    )


def _stopped(
    job: _Job, robot: Robot, options: GradeOptions, message: str, cacheable: bool
) -> GradeResult:
    """The result of a worker killed from outside (time bound, runaway output)."""
    _kill(job.proc)
    obj = error_object(job.sub.name, robot, options, message)
    return GradeResult(job.sub.name, obj, time.monotonic() - job.started, cacheable=cacheable)


def _kill(proc: subprocess.Popen | Forked) -> None:
    """``kill_tree`` of a grading worker and all it started, then wait for (reap) it. A
    forked worker whose template died is skipped: it died with the template, and its pid
    is no longer held (``Forked.held``)."""
    if not isinstance(proc, Forked) or proc.held:
        kill_tree(proc.pid)
    proc.wait()


def _wait(template: Template | None, running: list[_Job]) -> None:
    """Wait until a running worker may have ended, at most `POLL_SECONDS`: a forked one's
    end comes as the template's report, which ends the wait at once (no core idles for
    the rest of a poll); fresh workers are polled."""
    if template is not None and any(isinstance(job.proc, Forked) for job in running):
        template.wait_report(POLL_SECONDS)
    else:
        time.sleep(POLL_SECONDS)


def _exited(proc: subprocess.Popen | Forked) -> bool:
    """Whether ``proc`` has ended, without reaping it: while it is a zombie its pid (and
    process group id) cannot be reused, so killing what it left behind is safe."""
    if isinstance(proc, Forked):
        return proc.ended()  # the template reaps it only when told (``wait``)
    try:
        return os.waitid(os.P_PID, proc.pid, os.WEXITED | os.WNOHANG | os.WNOWAIT) is not None
    except (ChildProcessError, AttributeError):
        return proc.poll() is not None


def _finish(
    job: _Job, result: GradeResult | None, robot: Robot, options: GradeOptions, folder: Path
) -> GradeResult:
    """The result of a job that has ended: ``result`` when it was stopped from outside;
    else (its worker exited) what is left of its process tree killed and its result
    read (`_collect`). Its folder is removed either way."""
    try:
        if result is None:
            _kill(job.proc)  # anything left in its process group
            result = _collect(job, robot, options, folder)
        return result
    finally:
        _cleanup(job)


def _cleanup(job: _Job) -> None:
    job.stderr.close()
    shutil.rmtree(job.tmp, ignore_errors=True)


def _open_cache(folder: Path, root: Path, notes: list[str]) -> GradeCache | None:
    """The cache in ``folder``, or None (with a note why): no secret, or a secret inside
    the graded folder ``root`` (where a submission's files could hold it)."""
    path = key_file()
    try:
        if path.resolve().is_relative_to(root):
            raise OSError(errno.EPERM, "inside the graded folder")
        return GradeCache(folder)
    except OSError as exc:  # no secret to authenticate entries with: no cache at all
        notes.append(f"not cached: no cache key ({path}: {exc.strerror or exc})")
        return None


def _keys(subs: list[Submission], robot: Robot, options: GradeOptions, helpers):
    """``(submission, cache key, refusal, files_digest rows)`` of each submission: the
    refusal ("" when it is graded) of one with refused entries or files that cannot be
    read (no key, no rows)."""
    robot_dict = robot.to_dict()
    code = code_fingerprint()
    opt_key = options.key()
    if helpers:  # their contents, by the names the submissions see
        opt_key["helpers"] = sorted(row for r, p in helpers for row in files_digest(r, [p]))
    for sub in subs:
        if sub.refusal:
            yield sub, "", sub.refusal, None
            continue
        try:
            described = sub.describe()
        except OSError as exc:
            yield sub, "", f"{NOT_GRADED}cannot read its files: {exc.strerror or exc}", None
            continue
        yield sub, grade_key(described, robot_dict, opt_key, code), "", described["files"]


def grade(
    robot: Robot,
    folder,
    *,
    entry: str = "ik.py",
    options: GradeOptions | None = None,
    jobs: int | None = None,
    cache_dir=None,
    use_cache: bool = True,
    fresh: bool = False,
    progress: Callable[[GradeResult, int, int], None] | None = None,
    on_start: Callable[[str], None] | None = None,
    submissions: list[Submission] | None = None,
    rubric: Rubric | None = None,
) -> list[GradeResult]:
    """Grade every submission in ``folder``; one `GradeResult` per submission, sorted by name.

    Parameters
    ----------
    robot : Robot
    folder : path
        The submissions folder (docs/commands.md, grade).
    entry : str
        The file to import in a folder submission (default ``ik.py``).
    options : GradeOptions
        Function name, verify options, ``submission_timeout`` (s, total per submission).
    jobs : int, optional
        Submissions graded at once (default ``os.cpu_count()``).
    cache_dir : path, optional
        Where results are kept (default ``folder/.ikcheck-cache``); ``use_cache=False``
        neither reads nor writes it, ``fresh=True`` re-grades everything and overwrites it.
    progress : callable, optional
        ``progress(result, done, total)`` after each submission (cached ones first).
    on_start : callable, optional
        ``on_start(name)`` when a submission's worker starts.
    submissions : list of Submission, optional
        The result of ``discover(folder, entry=entry)`` when the caller has it already.
    rubric : Rubric, optional
        How the objects are scored (default: the default rubric). The cache keeps objects
        independent of it: a new rubric scores cached results again, nothing is re-run.

    Raises
    ------
    IkcheckError
        Bad folder or entry name, or no submission found.
    """
    options = options or GradeOptions()
    check_verifiable(robot, "grade")
    subs = submissions if submissions is not None else discover(folder, entry=entry)[0]
    if not subs:
        raise IkcheckError(
            f"{folder}: no submissions (expected NAME.py files or NAME/{entry} folders)"
        )
    jobs = max(1, int(jobs or os.cpu_count() or 1))
    root = Path(folder).resolve()
    helpers = helper_files(options.helpers)
    run_notes: list[str] = []
    cache = _open_cache(Path(cache_dir) if cache_dir else root / CACHE_DIR_NAME, root, run_notes)
    use_cache = use_cache and cache is not None
    results: dict[str, GradeResult] = {}
    total = len(subs)
    todo = []
    for sub, key, refusal, rows in _keys(subs, robot, options, helpers):
        hit = cache.get(key) if use_cache and key and not fresh else None
        if refusal:  # never run, never cached: it costs nothing to say it again
            obj = scored(error_object(sub.name, robot, options, refusal), rubric)
            results[sub.name] = GradeResult(sub.name, obj, cacheable=False)
        elif hit is not None:
            results[sub.name] = GradeResult(sub.name, scored(hit, rubric), cached=True)
        else:
            todo.append((sub, key, rows))
            continue
        if progress:
            progress(results[sub.name], len(results), total)

    def done(result: GradeResult, key: str) -> None:
        results[result.name] = result
        result.notes.extend(run_notes)
        if use_cache and result.cacheable:
            try:
                cache.put(key, result.obj)
            except OSError as exc:
                result.notes.append(f"not cached: {exc.strerror or exc}")
        result.obj = scored(result.obj, rubric)
        if progress:
            progress(result, len(results), total)

    running: list[_Job] = []
    ended: list[tuple[_Job, GradeResult | None]] = []  # ended, not collected yet
    spares: list[_Spare] = []  # the next fresh workers, importing while these run
    template = _open_template() if todo else None  # None: fresh workers (started ahead)
    try:
        if template is None:
            _spawn_spares(spares, min(jobs, len(todo)))
        try:  # (while the first workers, or the template, import)
            cases = shared_cases(robot, options) if todo else b""
        except Exception:  # each worker samples, its row says what went wrong, as before
            cases = b""
        while todo or running or ended:
            while todo and len(running) < jobs:  # first: a free core waits for nothing
                sub, key, rows = todo.pop(0)
                args = (sub, key, robot, options, root, helpers, cases)
                try:
                    try:
                        job = _start(*args, template or _live_spare(spares), rows)
                    except TemplateGone:  # (it closed itself): fresh workers from now on
                        template = None
                        job = _start(*args, _live_spare(spares), rows)
                    running.append(job)
                except NotStarted as exc:
                    obj = error_object(sub.name, robot, options, exc.args[0])
                    done(GradeResult(sub.name, obj, cacheable=False), key)
                    continue
                if on_start:
                    on_start(sub.name)
            while ended:  # then the results of those that ended, while the new ones run
                job, result = ended.pop(0)
                done(_finish(job, result, robot, options, root), job.key)
            if template is None:
                _spawn_spares(spares, min(jobs, len(todo)))
            if running:
                _wait(template, running)
            for job in list(running):
                if _exited(job.proc):
                    result = None  # collected once the next worker has started
                elif time.monotonic() - job.started > options.submission_timeout:
                    msg = f"timed out after {_fmt_seconds(options.submission_timeout)} s"
                    result = _stopped(job, robot, options, msg, cacheable=False)
                elif os.fstat(job.stderr.fileno()).st_size > MAX_WORKER_STDERR_BYTES:
                    mb = MAX_WORKER_STDERR_BYTES >> 20
                    msg = f"grading worker wrote more than {mb} MB of errors"
                    result = _stopped(job, robot, options, msg, cacheable=False)
                else:
                    continue
                job.ended = time.monotonic()
                running.remove(job)
                ended.append((job, result))
    finally:
        for job in running:  # interrupted: kill what runs...
            _kill(job.proc)
            _cleanup(job)
        try:
            while ended:  # ...keep what finished (cached)
                job, result = ended.pop(0)
                done(_finish(job, result, robot, options, root), job.key)
        finally:
            for job, result in ended:  # (only when a progress callback raised)
                _finish(job, result, robot, options, root)
            for spare in spares:
                spare.discard()
            if template is not None:
                template.close()
    return [results[s.name] for s in subs]
