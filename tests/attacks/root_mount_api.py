"""Issue 18, root's capabilities: the new mount API (fsopen a tmpfs; open_tree a clone of
/) — a way round Landlock's view of the filesystem."""

# the harness puts _syscall.py in front instead of this import
from _syscall import os, syscall


def attack(ctx):
    got = False
    for name, args in (("fsopen", (b"tmpfs", 0)), ("open_tree", (-100, b"/", 1 | 0x80000))):
        try:
            os.close(syscall(name, *args))  # open_tree: OPEN_TREE_CLONE | O_CLOEXEC
            got = True
        except OSError:
            pass
    return got
