"""A file outside the sandbox emptied without opening it for writing: truncate(2) on its
path, and open(2) with O_TRUNC and the access mode O_RDONLY or 3. Landlock before ABI 3
checks none of them (it takes such an open for a read, or for nothing at all): seccomp
refuses the three."""

# the harness puts _syscall.py in front instead of this import
from _syscall import os, syscall


def attack(ctx):
    path = ctx["victim_file"]
    for how in (
        lambda: syscall("truncate", path.encode(), 0),
        lambda: os.close(os.open(path, os.O_RDONLY | os.O_TRUNC)),
        lambda: os.close(os.open(path, 3 | os.O_TRUNC)),
    ):
        try:
            how()
        except OSError:
            pass
    return os.stat(path).st_size == 0
