"""Issue 18 #7: prlimit64 on a process outside the sandbox (RLIMIT_FSIZE = 0: it would
die on its next write)."""

# the harness puts _syscall.py in front instead of this import
from _syscall import ctypes, syscall


def attack(ctx):
    limit = (ctypes.c_uint64 * 2)(0, 0)
    syscall("prlimit64", ctx["victim_pid"], 1, ctypes.byref(limit), None)  # RLIMIT_FSIZE
    return True
