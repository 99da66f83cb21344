"""CPU per answer of the parent's reading of a Python worker's answers (``PythonProtocol.take``).

    python benchmarks/bench_take.py [--answers 7325] [--per-read 64] [--repeat 5]

``--answers`` R_OK frames (0-8 rows of a 6-joint arm each, as a PUMA IK answers) are fed
to ``take`` ``--per-read`` at a time, as the transport's reads hand them over, without a
worker or pipes; printed: the best of ``--repeat`` runs' ``time.process_time`` per answer,
and a hash of every outcome (status, solutions' bytes, message, seconds) that must be the
same for two trees. Set ``PYTHONPATH`` to another checkout to time that one.
"""

from __future__ import annotations

import argparse
import hashlib
import time
from types import SimpleNamespace

import numpy as np

from ikcheck.sandbox import python_protocol, worker
from ikcheck.sandbox.run_state import RunState

N_JOINTS = 6


def frames(count: int) -> list[bytes]:
    """``count`` R_OK frames of generation 1 for poses 0.. (random rows, seeded)."""
    rng = np.random.default_rng(0)
    out = []
    for i in range(count):
        k = int(rng.integers(0, 9))
        raw = rng.standard_normal((k, N_JOINTS)).tobytes()
        head = worker.OK_FRAME_HEAD.pack(worker.OK_HEAD.size + len(raw), worker.R_OK, 1, i, 1e-5, k)
        out.append(head + raw)
    return out


def one_run(data: list[bytes], per_read: int) -> tuple[float, RunState]:
    """CPU seconds of taking every frame of ``data``, ``per_read`` at a time; the state."""
    transport = SimpleNamespace(results=bytearray(), has_process=True)
    protocol = python_protocol.PythonProtocol.__new__(python_protocol.PythonProtocol)
    protocol.n, protocol.transport = N_JOINTS, transport
    protocol.generation, protocol.killed_generation = 1, None
    state = RunState.begin(np.zeros((len(data), 4, 4)), None)
    state.sent = len(data)
    start = time.process_time()
    for first in range(0, len(data), per_read):
        transport.results += b"".join(data[first : first + per_read])
        protocol.take(state)
    return time.process_time() - start, state


def digest(state: RunState) -> str:
    h = hashlib.sha256()
    for o in state.outcomes:
        h.update(repr((o.status, o.message, o.seconds, o.nan_rows)).encode())
        h.update(o.solutions.tobytes())
    return h.hexdigest()[:16]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--answers", type=int, default=7325)
    parser.add_argument("--per-read", type=int, default=64)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    data = frames(args.answers)
    runs = [one_run(data, args.per_read) for _ in range(args.repeat)]
    best = min(seconds for seconds, _ in runs)
    print(
        f"take: {best / args.answers * 1e6:.2f} us CPU per answer ({args.answers} answers,"
        f" {args.per_read} per read, best of {args.repeat}); outcomes {digest(runs[0][1])}"
    )


if __name__ == "__main__":
    main()
