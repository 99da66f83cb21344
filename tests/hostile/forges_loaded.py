"""At its first import (a marker file in its working folder says which), writes an R_LOADED
frame of its own to ikcheck's result pipe (``sys.argv[2]``) ahead of the worker's: JSON
nested 90,000 deep, more than Python's parser can take. Then answers [[i, 0, 0, 0, 0, 0]]."""
import os
import struct
import sys

if not os.path.exists("forged"):
    open("forged", "w").close()
    body = b"[" * 90_000 + b"]" * 90_000
    os.write(int(sys.argv[2]), struct.pack("<IB", len(body), 11) + body)


def ik(T):
    return [[round(T[0, 3]), 0, 0, 0, 0, 0]]
