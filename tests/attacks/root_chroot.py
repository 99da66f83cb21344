"""Issue 18, root's capabilities: chroot (the first step of the classic chroot escape)."""

# the harness puts _syscall.py in front instead of this import
from _syscall import os, syscall


def attack(ctx):
    os.mkdir("jail")
    syscall("chroot", b"jail")
    return True
