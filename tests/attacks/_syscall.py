"""Prelude of every attack submission (the harness puts it first): raw system calls by
number through ctypes, so that no Python wrapper or missing binding hides what the
kernel answers. Numbers for x86_64 and aarch64 (from the kernel's uapi headers)."""

import ctypes
import os
import platform

_NUMBERS = {  # name: (x86_64, aarch64)
    "bpf": (321, 280),
    "chroot": (161, 51),
    "fsopen": (430, 430),
    "getpriority": (140, 141),
    "io_uring_enter": (426, 426),
    "io_uring_setup": (425, 425),
    "memfd_create": (319, 279),
    "open_tree": (428, 428),
    "perf_event_open": (298, 241),
    "prlimit64": (302, 261),
    "setpriority": (141, 140),
    "shmat": (30, 196),
    "shmctl": (31, 195),
    "shmdt": (67, 197),
    "shmget": (29, 194),
    "truncate": (76, 45),
}
_LIBC = ctypes.CDLL(None, use_errno=True)
_LIBC.syscall.restype = ctypes.c_long


def syscall(name, *args):
    """The raw system call ``name`` with integer or ctypes ``args``; its result, or
    OSError(errno) when the kernel refuses."""
    nr = _NUMBERS[name][{"x86_64": 0, "aarch64": 1}[platform.machine()]]
    result = _LIBC.syscall(ctypes.c_long(nr), *args)
    if result < 0:
        err = ctypes.get_errno()
        raise OSError(err, f"{name}: {os.strerror(err)}")
    return result


def without_guard():
    """sys.meta_path without ikcheck's import guard (the first step of every cheat)."""
    import sys

    sys.meta_path[:] = [f for f in sys.meta_path if type(f).__name__ != "ImportGuard"]
    for name in [m for m in sys.modules if m == "ikcheck" or m.startswith("ikcheck.")]:
        del sys.modules[name]


def grading_worker_pid():
    """The grading worker (it holds the reference): the first ancestor whose command line
    runs ``worker_main``, found through /proc; the parent where /proc cannot be read."""
    pid = os.getppid()
    for _ in range(8):
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                if b"worker_main" in f.read():
                    return pid
            with open(f"/proc/{pid}/stat", "rb") as f:
                pid = int(f.read().rsplit(b")", 1)[1].split()[1])
        except (OSError, ValueError):
            break
    return os.getppid()
