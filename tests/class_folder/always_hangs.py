"""A submission whose every call hangs (a busy loop that never returns)."""


def ik(T, robot):
    while True:
        pass
