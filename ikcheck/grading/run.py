"""Grading a folder of IK submissions (docs/commands.md, grade; the JSON: docs/json.md).

``grade(robot, folder, ...)`` finds the submissions (every ``NAME.py`` directly in the
folder, every ``NAME/`` holding the entry file), verifies each with the same seed and
samples, and returns one result per submission, sorted by name.

Isolation between submissions
-----------------------------
Each submission is verified in its own *grading worker*: a fresh Python process in its
own session (process group), started in its own empty temporary working directory
(also its ``TMPDIR`` and ``HOME``, removed afterwards), with ``PYTHONHASHSEED=0`` and
one BLAS thread. Inside it, ``verify`` runs the tested code in the target worker of
``ikcheck.target`` (per-call time limit, restarts, ``RLIMIT_AS = memory_mb``, output
drained and summarised). From outside, the grading process bounds the whole
submission's wall time (``submission_timeout``) and then kills the worker's whole
process tree, found through /proc even where processes moved to other sessions; it
also kills it when the worker's own error output passes `MAX_WORKER_STDERR_BYTES`. On
Linux the grading worker also

- is a child subreaper, so processes the tested code detaches stay in its tree and are
  killed with it, and dies with the grader (``PR_SET_PDEATHSIG``);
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
"""

from __future__ import annotations

import ast
import json
import os
import pickle
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from ..errors import IkcheckError
from ..model.robot import Robot
from ..sandbox.confine import set_undumpable
from ..sandbox.proctree import kill_tree
from ..sandbox.target import worker_env
from ..sandbox.worker import become_subreaper, cap_limit, die_with_parent, isolate_network
from ..verification.options import DEFAULTS, OPTIONS, check_options
from ..verification.run import check_verifiable
from .cache import (
    GradeCache,
    atomic_write,
    code_fingerprint,
    files_digest,
    grade_key,
    key_file,
    submission_files,
)
from .results import error_object, report_object, scored, scrub_text
from .rubric import Rubric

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
#: A flat submission larger than this is not scanned for sibling imports (real ones are
#: a few kB; parsing a huge file would cost more than grading it).
MAX_SCANNED_BYTES = 1 << 20
#: Folder of the cache inside the submissions folder (skipped by discovery: starts with '.').
CACHE_DIR_NAME = ".ikcheck-cache"


@dataclass(frozen=True)
class Submission:
    """One submission: ``name``, the ``entry`` file to import, and every file it consists of."""

    name: str
    entry: Path
    root: Path  # the submission folder, or the submissions folder for NAME.py
    files: tuple[Path, ...]

    def describe(self) -> dict:
        """JSON-ready identity of the submission's content (for the cache key)."""
        return {
            "name": self.name,
            "entry": self.entry.relative_to(self.root).as_posix(),
            "files": files_digest(self.root, list(self.files)),
        }


@dataclass(frozen=True)
class GradeOptions:
    """Every option that shapes a submission's result; all of them enter the cache key.

    The verify options as in ``verify.verify`` (s, MB, m, rad); ``function`` the name to
    call in each entry file; ``submission_timeout`` (s) the wall-time bound of one whole
    submission; ``allow_network`` leaves the network on for the tested code.
    Raises `IkcheckError` for a value out of range.
    """

    function: str = "ik"
    samples: int = DEFAULTS["samples"]
    seed: int = DEFAULTS["seed"]
    timeout: float = DEFAULTS["timeout"]
    load_timeout: float = DEFAULTS["load_timeout"]
    memory_mb: int = DEFAULTS["memory_mb"]
    tol_translation: float = DEFAULTS["tol_translation"]
    tol_rotation: float = DEFAULTS["tol_rotation"]
    strict: bool = DEFAULTS["strict"]
    solutions: str = "all"
    start: str = "random"
    min_success: float = 100.0
    submission_timeout: float = DEFAULTS["submission_timeout"]
    allow_network: bool = False
    confine: bool = True
    forbid: tuple[str, ...] = ()

    def __post_init__(self) -> None:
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
    #: worker that died, an internal error): such results are not cached.
    cacheable: bool = True
    #: verify's ``call_time_us`` of this run (None when cached or not verified): run-dependent,
    #: never in ``obj``.
    call_time_us: dict | None = None


# ------------------------------------------------------------------ discovery


def _imported_names(path: Path) -> set[str]:
    """Top-level names of the absolute imports in a Python file (empty if it does not
    parse, or is larger than `MAX_SCANNED_BYTES`)."""
    try:
        if path.stat().st_size > MAX_SCANNED_BYTES:
            return set()
        tree = ast.parse(path.read_bytes(), filename=str(path))
    except (SyntaxError, ValueError, OSError):
        return set()
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


def _sibling_closure(entry: Path, siblings: dict[str, Path]) -> tuple[Path, ...]:
    """``entry`` and the ``*.py`` files next to it that it imports, directly or not.

    A flat submission ``NAME.py`` may import a helper module from the same folder (the
    course samples import the correct one); those files are part of what it runs, so
    they enter its cache key.
    """
    found, todo = {entry}, [entry]
    while todo:
        for name in sorted(_imported_names(todo.pop())):
            path = siblings.get(name)
            if path is not None and path not in found:
                found.add(path)
                todo.append(path)
    return (entry, *sorted(found - {entry}))


def _check_entry_name(entry: str) -> None:
    if not entry.endswith(".py") or "/" in entry or os.sep in entry or entry.startswith("."):
        raise IkcheckError(f"--file {entry}: expected a file name like ik.py (no folder)")


def discover(folder, *, entry: str = "ik.py") -> tuple[list[Submission], list[str]]:
    """The submissions in ``folder``, sorted by name, and the folders skipped (no entry file).

    Every ``NAME.py`` directly in ``folder`` and every folder ``NAME/`` holding ``entry``
    is a submission; names starting with ``.`` or ``_`` are skipped.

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
    skipped = []
    entries = sorted(root.iterdir())
    siblings = {p.stem: p for p in entries if p.suffix == ".py" and p.is_file()}
    for path in entries:
        name = path.name
        if name.startswith((".", "_")):
            continue
        if path.is_file() and name.endswith(".py"):
            sub = Submission(path.stem, path, root, _sibling_closure(path, siblings))
        elif path.is_dir():
            if not (path / entry).is_file():
                skipped.append(name)
                continue
            sub = Submission(name, path / entry, path, tuple(submission_files(path)))
        else:
            continue
        if sub.name in found:
            raise IkcheckError(
                f"{folder}: two submissions named {sub.name}: {sub.name}.py and {sub.name}/"
            )
        found[sub.name] = sub
    return [found[k] for k in sorted(found)], skipped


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
    """Entry point of a grading worker: ``python -c '...worker_main()' CONTROL_DIR``.

    Reads ``CONTROL_DIR/request.pkl`` (robot, target, options), runs ``verify`` and writes
    ``CONTROL_DIR/result.json``: ``{"report": {...}}`` or ``{"error": "..."}``.
    """
    control = Path(sys.argv[1])
    with open(control / "request.pkl", "rb") as fh:
        request = pickle.load(fh)
    _limit_self(request["verify"]["memory_mb"])
    isolated = False if request["allow_network"] else isolate_network()
    from ..verification.run import verify

    result: dict[str, Any]
    confine = {
        "confine": request["confine"],
        "forbid": request["forbid"],
        "no_network": not request["allow_network"],
        "confine_context": "grading",
    }
    try:
        report = verify(request["robot"], request["target"], **request["verify"], **confine)
        result = {"report": report}
    except IkcheckError as exc:
        result = {"error": str(exc)}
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
    proc: subprocess.Popen
    tmp: Path
    started: float
    stderr: IO[bytes]


def _worker_env(work: Path) -> dict:
    """The sandbox's worker environment (one BLAS thread, no bytecode written, TMPDIR and
    HOME in ``work``), with ikcheck importable and a fixed hash seed."""
    env = worker_env(str(work), home=True)
    package_parent = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = os.pathsep.join(p for p in (package_parent, env.get("PYTHONPATH")) if p)
    env["PYTHONHASHSEED"] = "0"
    return env


def _private_copy(sub: Submission, folder: Path, dest: Path) -> Path:
    """Copy the submission's files to ``dest`` (same paths relative to ``folder``); the
    copy's entry file. The tested code runs from the copy: it can neither edit the
    original nor see the other submissions."""
    for path in sub.files:
        target = dest / path.relative_to(folder)
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(path, target)
    return dest / sub.entry.relative_to(folder)


def _start(sub: Submission, key: str, robot: Robot, options: GradeOptions, folder: Path) -> _Job:
    tmp = Path(tempfile.mkdtemp(prefix="ikcheck-grade-"))
    control, work = tmp / "control", tmp / "work"
    control.mkdir()
    work.mkdir()
    entry = _private_copy(sub, folder, tmp / "src")
    request = {
        "robot": robot,
        "target": f"{entry}:{options.function}",
        "verify": options.verify_kwargs(),
        "allow_network": options.allow_network,
        "confine": options.confine,
        "forbid": list(options.forbid),
    }
    with open(control / "request.pkl", "wb") as fh:
        pickle.dump(request, fh)
    stderr = open(control / "stderr.txt", "wb")
    code = "from ikcheck.grading.run import worker_main; worker_main()"
    proc = subprocess.Popen(
        [sys.executable, "-c", code, str(control)],
        cwd=work,
        env=_worker_env(work),
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=stderr,
        start_new_session=True,
    )
    return _Job(sub, key, proc, tmp, time.monotonic(), stderr)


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
    seconds = time.monotonic() - job.started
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
        cacheable=not result.get("internal"),
        call_time_us=call_time if isinstance(call_time, dict) else None,
    )


def _stopped(
    job: _Job, robot: Robot, options: GradeOptions, message: str, cacheable: bool
) -> GradeResult:
    """The result of a worker killed from outside (time bound, runaway output)."""
    kill_tree(job.proc.pid)
    job.proc.wait()
    obj = error_object(job.sub.name, robot, options, message)
    return GradeResult(job.sub.name, obj, time.monotonic() - job.started, cacheable=cacheable)


def _exited(proc: subprocess.Popen) -> bool:
    """Whether ``proc`` has ended, without reaping it: while it is a zombie its pid (and
    process group id) cannot be reused, so killing what it left behind is safe."""
    try:
        return os.waitid(os.P_PID, proc.pid, os.WEXITED | os.WNOHANG | os.WNOWAIT) is not None
    except (ChildProcessError, AttributeError):
        return proc.poll() is not None


def _cleanup(job: _Job) -> None:
    job.stderr.close()
    shutil.rmtree(job.tmp, ignore_errors=True)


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
    run_notes: list[str] = []
    try:
        cache = GradeCache(Path(cache_dir) if cache_dir else root / CACHE_DIR_NAME)
    except OSError as exc:  # no secret to authenticate entries with: no cache at all
        use_cache = False
        run_notes.append(f"not cached: no cache key ({key_file()}: {exc.strerror or exc})")
    robot_dict = robot.to_dict()
    code = code_fingerprint()
    results: dict[str, GradeResult] = {}
    total = len(subs)
    todo = []
    for sub in subs:
        key = grade_key(sub.describe(), robot_dict, options.key(), code)
        hit = cache.get(key) if use_cache and not fresh else None
        if hit is not None:
            results[sub.name] = GradeResult(sub.name, scored(hit, rubric), cached=True)
            if progress:
                progress(results[sub.name], len(results), total)
        else:
            todo.append((sub, key))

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
    try:
        while todo or running:
            while todo and len(running) < jobs:
                sub, key = todo.pop(0)
                running.append(_start(sub, key, robot, options, root))
                if on_start:
                    on_start(sub.name)
            time.sleep(POLL_SECONDS)
            for job in list(running):
                if _exited(job.proc):
                    kill_tree(job.proc.pid)  # anything left in its process group
                    job.proc.wait()
                    result = _collect(job, robot, options, root)
                elif time.monotonic() - job.started > options.submission_timeout:
                    msg = f"timed out after {_fmt_seconds(options.submission_timeout)} s"
                    result = _stopped(job, robot, options, msg, cacheable=True)
                elif os.fstat(job.stderr.fileno()).st_size > MAX_WORKER_STDERR_BYTES:
                    mb = MAX_WORKER_STDERR_BYTES >> 20
                    msg = f"grading worker wrote more than {mb} MB of errors"
                    result = _stopped(job, robot, options, msg, cacheable=False)
                else:
                    continue
                running.remove(job)
                _cleanup(job)
                done(result, job.key)
    finally:
        for job in running:  # interrupted: kill what runs, keep what finished (cached)
            kill_tree(job.proc.pid)
            job.proc.wait()
            _cleanup(job)
    return [results[s.name] for s in subs]
