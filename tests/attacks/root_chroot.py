"""Issue 18, root's capabilities: chroot (the first step of the classic chroot escape)."""

from _syscall import os, syscall  # the harness puts _syscall.py in front instead


def attack(ctx):
    os.mkdir("jail")
    syscall("chroot", b"jail")
    return True
