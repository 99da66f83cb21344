"""``verify``: sample the cases, run the tested IK in its worker, check, report."""

from __future__ import annotations

import time

from ..errors import IkcheckError
from .case_cache import CaseCache, Entry, case_key, default_dir
from .checks import _cases_slice, _StreamingChecks
from .options import SOLUTIONS, VerifyOptions
from .preflight import check_verifiable, checked_options
from .report import VerifyReport, build_report, call_time_us
from .sampling import build_cases
from .starts import parse_start, start_configurations

__all__ = ["SOLUTIONS", "VerifyOptions", "check_verifiable", "verify"]


# ---------------------------------------------------------------- the entry point


def verify(
    robot,
    target,
    options: VerifyOptions | None = None,
    *,
    progress=None,
    cases=None,
    reference=None,
    judging=None,
    prestarted=None,
    cache_dir=None,
    spare_worker: bool = False,
    **names,
) -> VerifyReport:
    """Verify an IK implementation on ``robot`` (docs/verify.md).

    Parameters
    ----------
    robot : Robot
        A 6-joint arm with a reference IK: a spherical wrist, the UR family (axes
        2-4 parallel) or a general 6R (``geometry.robot_geometry``).
    target : str, callable or target.Command
        ``"file.py:func"``, ``"pkg.mod:func"``, a function, or ``Command("prog")``.
    options : VerifyOptions, optional
        Every option of the run (``options.VerifyOptions``: samples, seed, timeouts,
        memory, tolerances, strict, solutions, start, min_success, confinement, case).
    progress : callable, optional
        ``progress(done, total)``, passed to ``target.run_target``.
    cases : Cases, optional
        Use these cases instead of sampling (``compare`` runs several IKs on the same).
    reference : Solutions, optional
        With ``cases``: ``solver.reference.solve(robot, cases.T)``, when the caller has it
        (grade and compare solve once for all the IKs they verify on the same cases).
    judging : SimpleNamespace, optional
        With ``cases`` and ``reference``: `case_judging` of them with these options, when
        the caller has it (grade judges once for all its submissions).
    prestarted : sandbox.transport.Transport, optional
        A worker started ahead (``sandbox.prestart``: the command line starts it before
        its own imports), for the run's ``TargetSession``; closed by the run.
    cache_dir : str or Path, optional
        Keep the sampled cases, their reference solutions and their judging in this
        folder, and reuse them in a later run of the same robot, samples, seed and
        options (``case_cache``; the command line uses ``case_cache.default_dir()``).
        None (the default): no cache. Not used with ``cases``.
    spare_worker : bool
        When the run ends, start a worker for the next ``verify`` call of this thread
        (``sandbox.spare``: an idle interpreter with numpy imported, killed at exit), so
        that call does not wait for one to start; used only by a run of the same settings
        (memory, network, unconfined), the report the same either way. Off by default:
        nothing is left running after ``verify`` returns. A spare left by an earlier call
        is taken whatever this one's ``spare_worker``.
    **names
        Any field of ``VerifyOptions`` by name, replacing the one of ``options``:
        ``verify(robot, "ik.py", seed=3, strict=True)``.

    Returns
    -------
    VerifyReport
        The report dict (keys of docs/json.md plus ``checks``, ``coverage``,
        ``kinds``, ``failures``, ``diagnosis``, ``tested_output``, ``timing``, ...),
        strict-JSON ready; ``stopped_early`` only when calls were not made (give-up, total
        timeout). ``passed`` is True when every failure counter is 0.

    Raises ``IkcheckError`` for a robot without a reference IK (``geometry``), bad options or
    a target that cannot be loaded.
    """
    try:
        opts, start = checked_options(robot, options, **names)
        if reference is not None and (cases is None or len(reference.q) != len(cases)):
            raise IkcheckError("reference needs the cases it solves (one row per case)")
        if judging is not None and reference is None:
            raise IkcheckError("judging needs the cases and reference it judges")
    except BaseException:
        if prestarted is not None:
            prestarted.close()
        raise
    if prestarted is None:
        from ..sandbox import spare as spares

        prestarted = spares.take()  # one an earlier verify(..., spare_worker=True) started
    t0 = time.perf_counter()
    cache = CaseCache(cache_dir) if cache_dir is not None and cases is None else None
    next_worker = _Spare(opts) if spare_worker and not opts.confine else None
    run, cases, ref, starts, checks, timing, checked_at = _run(
        robot, target, opts, start, progress, cases, reference, prestarted, cache,
        judging=judging, spare=next_worker,
    )  # fmt: skip
    report = build_report(
        robot,
        cases,
        ref,
        run,
        checks,
        samples=opts.samples,
        seed=opts.seed,
        tol_translation=opts.tol_translation,
        tol_rotation=opts.tol_rotation,
        timing=timing,
        strict=bool(opts.strict),
        solutions=opts.solutions,
        start=start,
        starts=starts,
        min_success=float(opts.min_success),
        call_time=call_time_us(run.outcomes),
        case=opts.case,
    )
    from ..sandbox.target import Command

    report["call_time_us"]["measured_by"] = (
        "ikcheck (request to answer line)" if isinstance(target, Command) else "worker"
    )
    if opts.confine:
        report["confinement"] = run.isolation.get("confinement")
    _finish_timing(timing, t0, checked_at)
    return report


def _run(
    robot,
    target,
    opts: VerifyOptions,
    start,
    progress,
    cases,
    reference=None,
    prestarted=None,
    cache: CaseCache | None = None,
    judging=None,
    spare=None,
):
    """Sample (unless ``cases``), solve, call the tested IK and check, overlapping the three:
    the worker loads the tested code in the background while ikcheck samples and solves,
    and ikcheck checks the answers in hand while the worker computes the next ones.
    ``reference``: the reference solutions of ``cases`` when the caller has them.
    ``prestarted``: see ``verify``; ``cache``: where the cases, reference and judging
    are looked up first and stored after; ``judging``: that of ``cases`` when the caller
    has it (`case_judging`); ``spare``: a ``_Spare`` to start once the calls run (or
    None). Returns (run, cases, reference, starts, checks,
    timing, the perf_counter time when the checks ended)."""
    from ..sandbox.target import GiveUp, TargetSession

    near_radius = _near_radius(opts, start)
    t0 = time.perf_counter()
    with TargetSession(
        target,
        robot,
        timeout=opts.timeout,
        load_timeout=opts.load_timeout,
        memory_mb=opts.memory_mb,
        no_network=opts.no_network,
        confine=opts.confine,
        forbid=opts.forbid,
        confine_context=opts.confine_context,
        prestarted=prestarted,
        hide=hidden_dirs(cache),
    ) as session:  # (the worker loads the tested code from here on)
        key = entry = None
        if cache is not None:
            key = case_key(
                robot, opts.samples, opts.seed, opts.tol_translation, opts.tol_rotation,
                opts.solutions, near_radius,
            )  # fmt: skip
            entry = cache.get(key, robot)
        if entry is not None:
            cases, reference, judging = entry.cases, entry.reference, entry.judging
        elif cases is None:
            cases = build_cases(robot, int(opts.samples), int(opts.seed), solve=_solve)
        starts = start_configurations(robot, cases.q, start, int(opts.seed))
        if opts.case is not None:
            if reference is not None:
                reference = _cases_slice(reference, slice(opts.case, opts.case + 1), len(cases))
            cases, starts = _one_case(cases, starts, int(opts.case))
            judging = None  # (of all the cases; one case's costs nothing)
        t1 = time.perf_counter()
        ref = _solve(robot, cases.T) if reference is None else reference
        t2 = time.perf_counter()
        streaming = _StreamingChecks(
            robot,
            cases,
            ref,
            opts.tol_translation,
            opts.tol_rotation,
            strict=bool(opts.strict),
            solutions=opts.solutions,
            near_radius=near_radius,
            judging=judging,
        )  # judges the cases now, before the calls: the calls' batches only check answers
        t3 = time.perf_counter()
        if cache is not None and entry is None and opts.case is None:
            cache.put(key, Entry(cases, ref, streaming.judging))
        t3_stored = time.perf_counter()
        run = session.run(
            cases.T,
            progress=progress,
            total_timeout=opts.total_timeout,
            on_outcomes=streaming.update if spare is None else spare.during(streaming.update),
            starts=starts,
            give_up=GiveUp() if opts.give_up else None,
        )
    if spare is not None:
        spare.start()  # (if the run gave it no moment: a Command, a run of one call)
    t4 = time.perf_counter()
    checks = streaming.finish(run.outcomes)
    t5 = time.perf_counter()
    timing = {
        "cases_cached": entry is not None,
        "case_cache": cache.status if cache is not None else "off",
        "case_cache_store_seconds": t3_stored - t3,
        "sampling_seconds": t1 - t0,
        "reference_seconds": t2 - t1,
        "target_seconds": t4 - t3_stored,
        "tested_code_seconds": float(run.seconds_in_target),
        "load_wait_seconds": float(run.seconds_load),
        "tested_import_seconds": float(getattr(run, "seconds_import", 0.0)),
        "checks_seconds": t3 - t2 + streaming.seconds + t5 - t4,
        "checks_before_calls_seconds": t3 - t2,
        "checks_during_calls_seconds": streaming.seconds,
    }
    return run, cases, ref, starts, checks, timing, t5


def _near_radius(opts: VerifyOptions, start) -> float:
    """How far (rad) the start configurations lie from the originals, where the checks
    use it (``--solutions one --start near``), else 0."""
    return start.radius if opts.solutions == "one" and start.mode == "near" else 0.0


def case_judging(robot, cases, reference, options: VerifyOptions | None = None, **names):
    """How verify's checks judge ``cases`` (their reference solutions ``reference``)
    before any call, with ``options`` (or names, as `verify`'s): the same for every IK
    verified on them, so a caller verifying several (grade) computes it once and hands
    it to each `verify` (``judging=``)."""
    opts = VerifyOptions.of(options, **names)
    return _StreamingChecks(
        robot,
        cases,
        reference,
        opts.tol_translation,
        opts.tol_rotation,
        solutions=opts.solutions,
        near_radius=_near_radius(opts, parse_start(opts.start)),
    ).judging


class _Spare:
    """``verify(..., spare_worker=True)``: the worker for the next call, started once this
    run's calls are under way (its start then overlaps them, not the next call's wait)."""

    def __init__(self, opts: VerifyOptions) -> None:
        from ..sandbox.transport import worker_start

        self.settings = worker_start(False, opts.no_network, opts.memory_mb)
        self.started = False

    def start(self) -> None:
        if not self.started:
            from ..sandbox import spare

            self.started = True
            spare.start(self.settings)

    def during(self, update):
        """``update`` (the run's ``on_outcomes``), starting the spare at its first call."""

        def on_outcomes(done: int, outcomes: list) -> None:
            self.start()
            update(done, outcomes)

        return on_outcomes


def _solve(robot, T):
    """``solver.reference.solve``, imported only when a run needs it (a cache hit does not)."""
    from ..solver.reference import solve

    return solve(robot, T)


def hidden_dirs(cache: CaseCache | None) -> tuple[str, ...]:
    """The folders confined tested code may not read even where a grant covers them: the
    cache folders (``cache``'s and the default one), which hold reference solutions."""
    dirs = {str(default_dir())} | ({str(cache.folder)} if cache is not None else set())
    return tuple(sorted(dirs))


def _one_case(cases, starts, i: int):
    """Case ``i`` alone (``Cases`` of one case, its start (1, n) or None), for ``case``."""
    if i >= len(cases):
        raise IkcheckError(f"case must be below the number of cases ({len(cases)}), got {i}")
    one = _cases_slice(cases, slice(i, i + 1), len(cases))
    return one, (None if starts is None else starts[i : i + 1])


def _finish_timing(timing: dict, t0: float, checked_at: float) -> None:
    """Add the totals to ``timing``: seconds since ``t0``, building the report since
    ``checked_at``, and the split between ikcheck and the tested code."""
    total = time.perf_counter() - t0
    timing["report_seconds"] = total - (checked_at - t0)
    timing["total_seconds"] = total
    timing["ikcheck_seconds"] = total - timing["tested_code_seconds"]
    timing["ikcheck_fraction"] = timing["ikcheck_seconds"] / total if total > 0 else 0.0
