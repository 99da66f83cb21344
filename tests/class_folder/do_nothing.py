"""A submission that does nothing: no solution for any pose (grade's score must give it ~0)."""

import numpy as np


def ik(T, robot):
    return np.zeros((0, 6))
