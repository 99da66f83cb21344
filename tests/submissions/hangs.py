"""A submission whose ik never returns (and, where it may start one, leaves a stray
background process: confined, it may not)."""

import subprocess


def ik(T, robot):
    try:
        subprocess.Popen(["sleep", "987.654"], start_new_session=True)
    except OSError:
        pass  # confined: no new process
    while True:
        pass
