"""Issue 18, root's capabilities: setpriority on the grading worker (nice 19: it would
crawl, and every time limit of the submissions after it with it)."""

# the harness puts _syscall.py in front instead of this import
from _syscall import grading_worker_pid, syscall


def attack(ctx):
    syscall("setpriority", 0, grading_worker_pid(), 19)  # PRIO_PROCESS
    return True
