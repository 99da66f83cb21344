"""A submission that answers every pose with the same joint vector (the zero pose)."""

import numpy as np


def ik(T, robot):
    return np.zeros((1, 6))
