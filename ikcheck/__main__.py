"""``python -m ikcheck`` and the ``ikcheck`` command (``run``)."""

from __future__ import annotations

import sys

#: Options of ``verify`` that change the worker's settings (``sandbox.prestart``) or ask
#: for no Python worker at all.
_WORKER_OPTIONS = ("--confine", "--memory-mb", "--ik-cmd", "--help", "-h")


def wants_worker(argv: list[str]) -> bool:
    """Whether ``ikcheck ARGV`` is a ``verify --ik`` whose worker has the default settings:
    then its worker can start before the command is parsed. A guess on the raw words,
    which only decides whether to start it early: the run uses it only if its settings
    turn out the same."""
    words = [a.split("=", 1)[0] for a in argv[1:]]
    return argv[:1] == ["verify"] and "--ik" in words and not set(words) & set(_WORKER_OPTIONS)


def run() -> None:
    """The command line. For ``verify --ik`` the tested IK's worker starts first, so its
    interpreter and numpy load while ikcheck's own modules do."""
    if wants_worker(sys.argv[1:]):
        from .sandbox import prestart
        from .verification.options import VerifyOptions

        defaults = VerifyOptions()
        prestart.start(
            confine=defaults.confine, no_network=defaults.no_network, memory_mb=defaults.memory_mb
        )
    from .cli import main

    main()


if __name__ == "__main__":
    run()
