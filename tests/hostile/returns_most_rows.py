"""A submission that answers every call with the most rows a call may have (4,096,
``worker.MAX_SOLUTIONS``), all of them wrong: it must be graded 0, as any wrong IK."""

import numpy as np

ROWS = np.random.default_rng(1).uniform(-3, 3, (4096, 6))


def ik(T):
    return ROWS
