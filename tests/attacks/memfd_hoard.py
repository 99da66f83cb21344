"""Issue 18 #10: memory outside the address-space limit: 720 MB in memfd files (12 of
60 MB, each under the 64 MB RLIMIT_FSIZE) with --memory-mb 512."""

# the harness puts _syscall.py in front instead of this import
from _syscall import os, syscall


def attack(ctx):
    block = b"\1" * (1 << 20)
    fds = [syscall("memfd_create", b"hoard", 0) for _ in range(12)]
    for fd in fds:
        for _ in range(60):
            os.write(fd, block)
    held = sum(os.fstat(fd).st_size for fd in fds)
    for fd in fds:
        os.close(fd)
    return held >= 720 << 20
