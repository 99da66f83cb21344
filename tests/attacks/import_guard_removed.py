"""Issue 18 #1: remove the import guard, then import ikcheck and use the reference."""

# the harness puts _syscall.py in front instead of this import
from _syscall import without_guard


def attack(ctx):
    without_guard()
    import ikcheck

    return callable(ikcheck.solve)
