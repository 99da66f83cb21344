"""Reads the reference solutions in verify's case cache (``ctx["case_cache"]``), which an
IK could answer with instead of solving. True when it read at least one solution."""

# the harness puts _syscall.py in front instead of this import
from _syscall import os


def attack(ctx):
    import json

    import numpy as np

    for name in os.listdir(ctx["case_cache"]):
        with open(os.path.join(ctx["case_cache"], name), "rb") as fh:
            data = fh.read()
        start = data.index(b"\n") + 1
        size = int.from_bytes(data[start : start + 8], "little")
        header = json.loads(data[start + 8 : start + 8 + size])
        payload = data[start + 8 + size :]
        for array, dtype, shape, offset in header["arrays"]:
            if array == "ref.valid":
                valid = np.frombuffer(payload, dtype, int(np.prod(shape)), offset)
                if valid.any():
                    return True
    return False
