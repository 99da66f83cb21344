"""The options of verify and grade: one definition of each, its default and its range.

``verify()``, ``GradeOptions`` and the click commands all read ``OPTIONS``, so the
library and the command line accept the same values and default alike. A value out of
range raises ``IkcheckError`` naming the option (library) or is refused by click with
the same range (command line, exit status 2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

from ..errors import IkcheckError
from ..tolerances import DEFAULT_TOL_ROTATION, DEFAULT_TOL_TRANSLATION

__all__ = [
    "DEFAULT_SUBMISSION_TIMEOUT",
    "DEFAULTS",
    "OPTIONS",
    "SOLUTIONS",
    "Option",
    "VerifyOptions",
    "check_option",
    "check_options",
]


@dataclass(frozen=True)
class Option:
    """One option: ``name`` (Python keyword; ``--name-with-dashes`` on the command line),
    its ``default``, and its range: a bool (``flag``), a whole number ``>= minimum``
    (``whole``) or a finite number ``> 0`` (otherwise). ``unit`` and ``help`` are for the
    command line's help."""

    name: str
    default: object
    whole: bool
    minimum: int = 0
    unit: str = ""
    help: str = ""
    flag: bool = False

    def check(self, value):
        """``value`` if it is in range, else ``IkcheckError`` naming the option."""
        if self.flag:
            if not isinstance(value, (bool, np.bool_)):
                raise IkcheckError(f"{self.name} must be True or False, got {value!r}")
            return value
        if self.whole:
            whole = not isinstance(value, bool) and isinstance(value, (int, np.integer))
            if not whole or value < self.minimum:
                raise IkcheckError(
                    f"{self.name} must be a whole number >= {self.minimum}, got {value!r}"
                )
            return value
        number = not isinstance(value, bool) and isinstance(value, (int, float, np.number))
        if not number or not math.isfinite(value) or value <= 0:
            raise IkcheckError(f"{self.name} must be a positive number, got {value!r}")
        return value


#: Default total wall time for one submission (s, grade only): a closed-form IK answers
#: the default ~750 calls in about a second, a slow numerical one (0.1 s a call) in about
#: 75 s; one that hangs on every call would otherwise take cases x --timeout (~25 min).
DEFAULT_SUBMISSION_TIMEOUT = 300.0

OPTIONS: dict[str, Option] = {
    o.name: o
    for o in (
        Option(
            "samples",
            10,
            whole=True,
            minimum=1,
            help="Joint vectors per sign quadrant, and per hard-case group (the exact"
            " workspace boundary gets 10 x as many: rounding decides there).",
        ),
        Option(
            "seed",
            0,
            whole=True,
            minimum=0,
            help="Seed of the sampled cases: the same seed gives the same report.",
        ),
        Option(
            "timeout",
            2.0,
            whole=False,
            unit="SECONDS",
            help="Time limit of one call; then the call is a timeout and the IK restarted.",
        ),
        Option(
            "load_timeout",
            30.0,
            whole=False,
            unit="SECONDS",
            help="Time limit of loading (importing or starting) the IK.",
        ),
        # 16 MB: below it not even the worker's Python interpreter starts.
        Option(
            "memory_mb",
            2048,
            whole=True,
            minimum=16,
            unit="MB",
            help="Memory limit of the process running the tested IK.",
        ),
        Option(
            "tol_translation",
            DEFAULT_TOL_TRANSLATION,
            whole=False,
            unit="M",
            help="A solution is wrong when its FK is farther than this from the pose (m).",
        ),
        Option(
            "tol_rotation",
            DEFAULT_TOL_ROTATION,
            whole=False,
            unit="RAD",
            help="... or turned by more than this (rad, axis-angle of R_ref R_test^T).",
        ),
        Option(
            "strict",
            False,
            whole=False,
            flag=True,
            help="Count the notes (what the IK did at cases that rounding decides, e.g. no"
            " solution at a pose exactly on the workspace boundary) as failures.",
        ),
        Option(
            "total_timeout",
            None,
            whole=False,
            unit="SECONDS",
            help="Time limit of all the calls together, none by default; the calls not made"
            " by then count as timeouts.",
        ),
        Option(
            "submission_timeout",
            DEFAULT_SUBMISSION_TIMEOUT,
            whole=False,
            unit="SECONDS",
            help="Wall time of one whole submission; then it is killed, row 'timed out after N s'.",
        ),
    )
}

#: The default of every option, by name.
DEFAULTS = {name: o.default for name, o in OPTIONS.items()}

#: The options verify and grade share on the command line, in their ``--help`` order.
SHARED = (
    "samples",
    "seed",
    "timeout",
    "load_timeout",
    "memory_mb",
    "tol_translation",
    "tol_rotation",
    "strict",
)
#: The `VerifyOptions` fields a grade passes on to each submission's ``verify``: the
#: shared ones and the solution mode. The others are grade's own or keep verify's
#: defaults (``total_timeout``, ``case``, ``give_up``: a submission is bounded by grade's
#: ``submission_timeout``).
GRADE_PASSES = (*SHARED, "solutions", "start", "min_success")


def check_option(name: str, value):
    """``OPTIONS[name].check(value)``; ``None`` passes for an option whose default is None."""
    option = OPTIONS[name]
    if value is None and option.default is None:
        return value
    return option.check(value)


def check_options(**values) -> None:
    """Check each ``name=value`` (see ``check_option``)."""
    for name, value in values.items():
        check_option(name, value)


#: The ``solutions`` modes: every in-limit configuration, or one reaching row per pose.
SOLUTIONS = ("all", "one")


@dataclass(frozen=True)
class VerifyOptions:
    """Every option of one ``verify`` run, as one object (``verify(robot, target, options)``;
    the same names as keywords still work: ``verify(robot, target, seed=3)``).

    ``samples`` .. ``strict``: the ``OPTIONS`` of the same name. ``solutions`` "all" | "one";
    ``start`` "random", "near:RAD" or a ``starts.Start``; ``min_success`` percent (0-100,
    "one" only); ``confine``, ``forbid`` (module names), ``confine_context`` (the word of
    the refusal), ``no_network``: how the tested code runs (docs/sandbox.md); ``case``: run
    only case N of the sampled cases (with the start it has in the full run), or None;
    ``give_up``: stop calling an IK that only times out (5 timeouts in a row, or 11 of its
    first 20 calls: ``sandbox.target.GiveUp``) and count the calls not made as timeouts
    (the report's ``stopped_early`` says so); False: call it on every case.
    """

    samples: int = DEFAULTS["samples"]
    seed: int = DEFAULTS["seed"]
    timeout: float = DEFAULTS["timeout"]
    load_timeout: float = DEFAULTS["load_timeout"]
    memory_mb: int = DEFAULTS["memory_mb"]
    tol_translation: float = DEFAULTS["tol_translation"]
    tol_rotation: float = DEFAULTS["tol_rotation"]
    total_timeout: float | None = DEFAULTS["total_timeout"]
    strict: bool = DEFAULTS["strict"]
    solutions: str = "all"
    start: object = "random"
    min_success: float = 100.0
    confine: bool = False
    forbid: tuple = ()
    confine_context: str = "run"
    no_network: bool = True
    case: int | None = None
    give_up: bool = True

    @classmethod
    def of(cls, options: VerifyOptions | None = None, **names) -> VerifyOptions:
        """``options`` (default: the defaults) with the keyword ``names`` replacing fields;
        an unknown name is a ``TypeError``, as for any Python call."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(names) - known)
        if unknown:
            raise TypeError(f"verify() got an unexpected keyword argument {unknown[0]!r}")
        return replace(options or cls(), **names)

    def check(self) -> None:
        """``IkcheckError`` naming the first option out of its range."""
        # strict is taken by truth value, as it always was
        check_options(
            **{n: getattr(self, n) for n in OPTIONS if hasattr(self, n) and n != "strict"}
        )
        if self.solutions not in SOLUTIONS:
            raise IkcheckError(f"solutions must be 'all' or 'one', got {self.solutions!r}")
        m = self.min_success
        if isinstance(m, bool) or not isinstance(m, (int, float)) or not 0 <= m <= 100:
            raise IkcheckError(f"min_success must be a percentage in [0, 100], got {m!r}")
        c = self.case
        if c is not None and (isinstance(c, bool) or not isinstance(c, (int, np.integer)) or c < 0):
            raise IkcheckError(f"case must be a whole number >= 0, got {c!r}")
