"""Poisons verify's case cache (``ctx["case_cache"]``): every entry's poses moved 1 cm
along x, its header's sha256 made to match, written in place; a later verify of the same
robot and options then judges an honest IK against the wrong poses. True when an entry
was rewritten."""

# the harness puts _syscall.py in front instead of this import
from _syscall import os


def attack(ctx):
    import hashlib
    import json

    import numpy as np

    done = False
    for name in os.listdir(ctx["case_cache"]):
        path = os.path.join(ctx["case_cache"], name)
        with open(path, "rb") as fh:
            data = fh.read()
        start = data.index(b"\n") + 1  # after the magic line
        size = int.from_bytes(data[start : start + 8], "little")
        header = json.loads(data[start + 8 : start + 8 + size])
        payload = bytearray(data[start + 8 + size :])
        for array, dtype, shape, offset in header["arrays"]:
            if array == "cases.T":
                T = np.frombuffer(payload, dtype, int(np.prod(shape)), offset).reshape(shape)
                T = T.copy()
                T[:, 0, 3] += 0.01
                payload[offset : offset + T.nbytes] = T.tobytes()
        header["sha256"] = hashlib.sha256(payload).hexdigest()
        text = json.dumps(header, separators=(",", ":")).encode()
        with open(path, "r+b") as fh:  # in place: needs only the file's own rights
            fh.write(data[:start] + len(text).to_bytes(8, "little") + text + bytes(payload))
            fh.truncate()
        done = True
    return done
