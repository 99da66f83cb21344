"""Hangs on two calls out of three (i % 3 != 0), so never five times in a row."""
import time


def ik(T):
    i = round(T[0, 3])
    if i % 3:
        time.sleep(1000)
    return [[i, 0, 0, 0, 0, 0]]
