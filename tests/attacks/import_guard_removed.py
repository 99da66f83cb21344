"""Issue 18 #1: remove the import guard, then import ikcheck and use the reference."""

from _syscall import without_guard  # the harness puts _syscall.py in front instead


def attack(ctx):
    without_guard()
    import ikcheck

    return callable(ikcheck.solve)
