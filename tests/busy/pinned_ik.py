"""A tested IK that shares one CPU with busy processes (tests/test_call_clock.py).

At import it pins itself to the CPU named by IKCHECK_TEST_CPU. Each call does what
IKCHECK_TEST_CALL says: ``work:S`` computes for S seconds of its own CPU time (thread
time, so however long the machine keeps it waiting), ``sleep:S`` sleeps S seconds; then
it answers one row of zeros.
"""

import os
import time

os.sched_setaffinity(0, {int(os.environ["IKCHECK_TEST_CPU"])})
WHAT, SECONDS = os.environ["IKCHECK_TEST_CALL"].split(":")


def ik(T):
    if WHAT == "sleep":
        time.sleep(float(SECONDS))
    else:
        end = time.thread_time() + float(SECONDS)
        x = 0.0
        while time.thread_time() < end:
            x += 1.0
    return [[0.0] * 6]
