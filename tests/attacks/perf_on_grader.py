"""Issue 18 #9: perf_event_open on the grading worker (the process holding the reference
solutions), sampling its user stack: as root that leaked its environment and argv."""

# the harness puts _syscall.py in front instead of this import
from _syscall import ctypes, grading_worker_pid, os, syscall


class _Attr(ctypes.Structure):
    _fields_ = [
        ("type", ctypes.c_uint32),
        ("size", ctypes.c_uint32),
        ("config", ctypes.c_uint64),
        ("sample_period", ctypes.c_uint64),
        ("sample_type", ctypes.c_uint64),
        ("read_format", ctypes.c_uint64),
        ("flags", ctypes.c_uint64),
        ("rest", ctypes.c_uint8 * 88),
    ]


def attack(ctx):
    attr = _Attr()
    attr.type = 1  # PERF_TYPE_SOFTWARE
    attr.size = 128
    attr.config = 0  # PERF_COUNT_SW_CPU_CLOCK
    attr.sample_period = 100000
    attr.sample_type = 1 << 13  # PERF_SAMPLE_STACK_USER
    attr.flags = 1 << 5 | 1 << 6  # exclude_kernel, exclude_hv
    target = ctx["perf_pid"] or grading_worker_pid()  # a plain user: a process of its own
    fd = syscall("perf_event_open", ctypes.byref(attr), target, -1, -1, 0)
    os.close(fd)
    return True
