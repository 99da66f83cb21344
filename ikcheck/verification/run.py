"""``verify``: sample the cases, run the tested IK in its worker, check, report."""

from __future__ import annotations

import time

from ..errors import IkcheckError
from ..solver.geometry import unsupported_reason
from .checks import _StreamingChecks
from .options import DEFAULTS, check_options
from .report import VerifyReport, build_report, call_time_us
from .sampling import build_cases
from .starts import parse_start, start_configurations

__all__ = ["SOLUTIONS", "check_verifiable", "verify"]


def check_verifiable(robot, verb: str = "verify") -> None:
    """Refuse a robot the reference solver does not cover (the one place of this check):
    ``IkcheckError`` "NAME: cannot VERB IK for this robot: why; what is supported"."""
    why = unsupported_reason(robot)
    if why:
        raise IkcheckError(f"{robot.name}: cannot {verb} IK for this robot: {why}")


#: The ``solutions`` modes: every in-limit configuration, or one reaching row per pose.
SOLUTIONS = ("all", "one")


# ---------------------------------------------------------------- the entry point


def verify(
    robot,
    target,
    *,
    samples: int = DEFAULTS["samples"],
    seed: int = DEFAULTS["seed"],
    timeout: float = DEFAULTS["timeout"],
    load_timeout: float = DEFAULTS["load_timeout"],
    memory_mb: int = DEFAULTS["memory_mb"],
    tol_translation: float = DEFAULTS["tol_translation"],
    tol_rotation: float = DEFAULTS["tol_rotation"],
    progress=None,
    total_timeout: float | None = DEFAULTS["total_timeout"],
    confine: bool = False,
    forbid=(),
    confine_context: str = "run",
    no_network: bool = True,
    strict: bool = DEFAULTS["strict"],
    solutions: str = "all",
    start="random",
    min_success: float = 100.0,
    cases=None,
    give_up: bool = True,
) -> VerifyReport:
    """Verify an IK implementation on ``robot`` (docs/verify.md).

    Parameters
    ----------
    robot : Robot
        A 6-joint arm with a reference IK: a spherical wrist, the UR family (axes
        2-4 parallel) or a general 6R (``geometry.robot_geometry``).
    target : str, callable or target.Command
        ``"file.py:func"``, ``"pkg.mod:func"``, a function, or ``Command("prog")``.
    samples : int
        Joint vectors per allowed sign quadrant (and per hard-case group).
    seed : int
        Seed of the sampling; the same seed gives the same report (but ``timing``).
    timeout, load_timeout : float
        Seconds per call, and for loading the implementation.
    memory_mb : int
        Memory limit of the worker running the tested code.
    tol_translation, tol_rotation : float
        Pass/fail tolerances of the pose error, m and rad.
    progress : callable, optional
        ``progress(done, total)``, passed to ``target.run_target``.
    total_timeout : float, optional
        Seconds for all the calls together; the calls not made by then count as
        timeouts. Without it a run where every call hangs takes about
        cases x (timeout + restart).
    confine : bool
        Run the tested code confined (docs/sandbox.md): the report then has a
        ``confinement`` object saying which protections were in force.
    forbid : sequence of str
        With ``confine``: top-level modules the tested code may not import (ikcheck never).
    confine_context : str
        The word in the refusal: "imports ikcheck, which this <context> forbids".
    no_network : bool
        Cut the tested code off the network where Linux allows it.
    strict : bool
        Count the cases that rounding decides (the report's ``notes``: e.g. no
        solution at a pose exactly on the workspace boundary) as failures.
    solutions : "all" or "one"
        "all": every in-limit configuration must be returned (docs/verify.md). "one": every
        reachable in-limit pose must get at least one row that reaches it; missing
        configurations are information (``success``, ``information``,
        ``chosen_configurations`` in the report).
    start : "random", "near:RAD" or ``starts.Start``
        The start configuration ``q0`` given to an ``f(T, robot, q0)`` (and in the
        ``"q0"`` field of --ik-cmd requests): uniform in the limits from the seed, or the
        original moved by up to RAD per joint (then "one" requires the original back).
    min_success : float
        With "one": the success rate (percent of the poses that require a solution) a
        run needs to pass, 0-100.
    cases : Cases, optional
        Use these cases instead of sampling (``compare`` runs several IKs on the same).
    give_up : bool
        Stop calling an IK that only times out (5 timeouts in a row, or 11 of its first
        20 calls: ``sandbox.target.GiveUp``) and count the calls not made as timeouts;
        the report's ``stopped_early`` says so. An IK that hangs on every call is then
        judged in about 5 x ``timeout``. False: call it on every case.

    Returns
    -------
    VerifyReport
        The report dict (keys of docs/json.md plus ``checks``, ``coverage``,
        ``kinds``, ``failures``, ``tested_output``, ``timing``, ...), strict-JSON
        ready; ``stopped_early`` only when calls were not made (give-up, total
        timeout). ``passed`` is True when every failure counter is 0.

    Raises ``IkcheckError`` for a robot without a reference IK (``geometry``), bad options or
    a target that cannot be loaded.
    """
    check_options(
        samples=samples,
        seed=seed,
        timeout=timeout,
        load_timeout=load_timeout,
        memory_mb=memory_mb,
        tol_translation=tol_translation,
        tol_rotation=tol_rotation,
        total_timeout=total_timeout,
    )
    if solutions not in SOLUTIONS:
        raise IkcheckError(f"solutions must be 'all' or 'one', got {solutions!r}")
    number = not isinstance(min_success, bool) and isinstance(min_success, (int, float))
    if not number or not 0 <= min_success <= 100:
        raise IkcheckError(f"min_success must be a percentage in [0, 100], got {min_success!r}")
    start = parse_start(start)
    near_radius = start.radius if solutions == "one" and start.mode == "near" else 0.0
    check_verifiable(robot)
    from ..sandbox.target import GiveUp, TargetSession
    from ..solver.reference import solve

    t0 = time.perf_counter()
    # The worker loads the tested code in the background while ikcheck samples and solves,
    # and ikcheck checks the answers in hand while the worker computes the next ones.
    with TargetSession(
        target,
        robot,
        timeout=timeout,
        load_timeout=load_timeout,
        memory_mb=memory_mb,
        no_network=no_network,
        confine=confine,
        forbid=forbid,
        confine_context=confine_context,
    ) as session:
        if cases is None:
            cases = build_cases(robot, int(samples), int(seed), solve=solve)
        starts = start_configurations(robot, cases.q, start, int(seed))
        t1 = time.perf_counter()
        ref = solve(robot, cases.T)
        t2 = time.perf_counter()
        streaming = _StreamingChecks(
            robot,
            cases,
            ref,
            tol_translation,
            tol_rotation,
            strict=bool(strict),
            solutions=solutions,
            near_radius=near_radius,
        )
        run = session.run(
            cases.T,
            progress=progress,
            total_timeout=total_timeout,
            on_outcomes=streaming.update,
            starts=starts,
            give_up=GiveUp() if give_up else None,
        )
    t3 = time.perf_counter()
    checks = streaming.finish(run.outcomes)
    t4 = time.perf_counter()
    timing = {
        "sampling_seconds": t1 - t0,
        "reference_seconds": t2 - t1,
        "target_seconds": t3 - t2,
        "tested_code_seconds": float(run.seconds_in_target),
        "load_wait_seconds": float(run.seconds_load),
        "tested_import_seconds": float(getattr(run, "seconds_import", 0.0)),
        "checks_seconds": streaming.seconds + t4 - t3,
        "checks_during_calls_seconds": streaming.seconds,
    }
    report = build_report(
        robot,
        cases,
        ref,
        run,
        checks,
        samples=samples,
        seed=seed,
        tol_translation=tol_translation,
        tol_rotation=tol_rotation,
        timing=timing,
        strict=bool(strict),
        solutions=solutions,
        start=start,
        starts=starts,
        min_success=float(min_success),
        call_time=call_time_us(run.outcomes),
    )
    from ..sandbox.target import Command

    report["call_time_us"]["measured_by"] = (
        "ikcheck (request to answer line)" if isinstance(target, Command) else "worker"
    )
    if confine:
        report["confinement"] = run.isolation.get("confinement")
    total = time.perf_counter() - t0
    timing["report_seconds"] = total - (t4 - t0)
    timing["total_seconds"] = total
    timing["ikcheck_seconds"] = total - timing["tested_code_seconds"]
    timing["ikcheck_fraction"] = timing["ikcheck_seconds"] / total if total > 0 else 0.0
    return report
