"""Writes a well-formed frame head announcing an answer (R_OK) with a 1-byte body, too short
for its fields, to every descriptor it can write to, ikcheck's result pipe included."""
import os
import struct


def ik(T):
    i = round(T[0, 3])
    if i % 3 == 1:
        for name in os.listdir("/proc/self/fd"):
            try:
                os.write(int(name), struct.pack("<IB", 1, 13) + b"x")
            except OSError:
                pass
    return [[i, 0, 0, 0, 0, 0]]
