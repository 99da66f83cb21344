"""CPU per call of the worker's call loop (``worker.serve``) for near-instant tested IKs.

    python benchmarks/bench_serve.py [--calls 40000] [--repeat 5] [--steps] [--close N]

A child process runs ``worker.serve`` (generation 1, as a call process does) with a tested
function that costs next to nothing; this process sends it ``--calls`` poses in chunks of
``python_protocol.CHUNK`` and drains the answers. Printed per IK style: the child's CPU
time per call (user + system, from ``os.wait4``; the median of ``--repeat`` runs) and the
part of it inside the tested function (the worker's own timer), so "loop" is what ikcheck's
worker spends per call around the call: the pose copy, the robot copy for ``f(T, robot)``,
the clock reads, the result's checks and conversion, the frame and its write.

``--steps`` also times each step alone (``timeit``, best of 5): the floor of each item,
and what a shared-memory answer ring would put in the place of the pipe write (the copy of
the frame into an mmap shared with the parent and the store of its end, which the parent
would read: no system call per answer), to weigh that design against the write it saves.
``--close N`` also times, N times, the stop of a worker after a short run
(``TargetSession.close``, which every verify pays once, after its last call): the medians
of its wall and CPU time.
Set ``PYTHONPATH`` to another checkout to time that one (alternate the two: the machine is
shared, and CPU time varies by tens of percent between minutes).
"""

from __future__ import annotations

import argparse
import fcntl
import mmap
import os
import statistics
import struct
import time
import timeit

import numpy as np

import ikcheck
from ikcheck.sandbox import worker as w
from ikcheck.sandbox.python_protocol import CHUNK, _chunk_frame

N_JOINTS = 6
ANSWER = np.random.default_rng(0).standard_normal((4, N_JOINTS))  # 4 solutions (k, n)
ROWS = ANSWER.tolist()

#: style -> (tested function, its call form: 1 for f(T), 2 for f(T, robot)).
STYLES = {
    "array, f(T)": (lambda T: ANSWER, 1),
    "lists, f(T)": (lambda T: ROWS, 1),
    "array, f(T, robot)": (lambda T, robot: ANSWER, 2),
    "lists, f(T, robot)": (lambda T, robot: ROWS, 2),
    "empty list, f(T)": (lambda T: [], 1),
    "int array, f(T)": (lambda T: ANSWER.astype(int), 1),
}


def one_run(func, nargs: int, robot: dict, calls: int) -> tuple[float, float]:
    """(CPU s per call of the serving child, s per call inside ``func``) for ``calls`` poses."""
    cmd_r, cmd_w = os.pipe()
    res_r, res_w = os.pipe()
    pid = os.fork()
    if pid == 0:
        os.close(cmd_w)
        os.close(res_r)
        w.serve(np, func, nargs, robot, N_JOINTS, cmd_r, res_w, 1)
        os._exit(0)
    os.close(cmd_r)
    os.close(res_w)
    poses = np.tile(np.eye(4), (calls, 1, 1))
    data = b"".join(_chunk_frame(1, i, poses[i : i + CHUNK]) for i in range(0, calls, CHUNK))
    os.set_blocking(cmd_w, False)
    os.set_blocking(res_r, False)
    got, view = bytearray(), memoryview(data)
    while view:
        try:
            view = view[os.write(cmd_w, view) :]
        except BlockingIOError:
            pass
        try:
            got += os.read(res_r, 1 << 16)
        except BlockingIOError:
            time.sleep(0.001)
    os.close(cmd_w)  # the child ends at end of file (EXIT_EOF)
    os.set_blocking(res_r, True)
    while part := os.read(res_r, 1 << 16):
        got += part
    os.close(res_r)
    _, _, usage = os.wait4(pid, 0)
    inside, pos = 0.0, 0
    while pos < len(got):
        size, _ = w.FRAME_HEAD.unpack_from(got, pos)
        inside += w.MSG_HEAD.unpack_from(got, pos + w.FRAME_HEAD.size)[2]  # seconds
        pos += w.FRAME_HEAD.size + size
    return (usage.ru_utime + usage.ru_stime) / calls, inside / calls


def steps(robot: dict) -> None:
    """Each step of a call alone, best of 5 (us)."""
    r, wfd = os.pipe()
    os.set_blocking(r, False)
    poses = np.tile(np.eye(4), (CHUNK, 1, 1))
    frame = w.OK_FRAME_HEAD.pack(w.OK_HEAD.size + ANSWER.nbytes, w.R_OK, 1, 5, 1e-5, 4)
    names = {
        "np": np,
        "poses": poses,
        "perf": time.perf_counter,
        "fresh": w.fresh_copier(robot),
        "A": ANSWER,
        "L": ROWS,
        "f64": np.dtype(np.float64),
        "w": w,
        "head": w.OK_FRAME_HEAD.pack,
        "data": frame + ANSWER.tobytes(),
        "wfd": wfd,
        "r": r,
    }
    table = {
        "pose copy (T = poses[i].copy())": "poses[5].copy()",
        "one clock read (perf_counter)": "perf()",
        "robot copy (f(T, robot))": "fresh()",
        "array fast-path checks": (
            "type(A) is np.ndarray and A.dtype is f64 and A.ndim == 2 and A.shape[1] == 6"
            " and A.shape[0] <= 4096"
        ),
        "check_solutions of lists": "w.check_solutions(np, L, 6, finite=False)",
        "  of which np.asarray(lists)": "np.asarray(L)",
        "tobytes + frame head + join": "head(212, 13, 1, 5, 1e-5, 4) + A.tobytes()",
    }
    for label, stmt in table.items():
        best = min(timeit.repeat(stmt, globals={"os": os, **names}, number=20000, repeat=5))
        print(f"  {label:38s} {best / 20000 * 1e6:6.3f} us")
    # the write of one answer frame to a pipe with room (drained between repeats)
    fcntl.fcntl(wfd, getattr(fcntl, "F_SETPIPE_SZ", 1031), 1 << 20)
    number = (1 << 19) // len(names["data"])
    best = min(
        timeit.repeat(
            "os.write(wfd, data)", setup="drain()", number=number, repeat=5,
            globals={"os": os, "drain": lambda: _drain(r), **names},
        )
    )  # fmt: skip
    print(f"  {'write of one answer (212 B)':38s} {best / number * 1e6:6.3f} us")
    os.close(r)
    os.close(wfd)
    # the ring's steps: the frame copied into a shared mapping, its end stored after it (the
    # parent reads up to that end), and the test of a "parent asleep" flag (a doorbell)
    ring = mmap.mmap(-1, 1 << 20)
    ring_names = {**names, "ring": ring, "end": struct.Struct("<Q").pack_into,
                  "size": len(names["data"])}  # fmt: skip
    for label, stmt in {
        "ring: copy one answer into an mmap": "ring[64 : 64 + size] = data",
        "ring: store its end (struct pack_into)": "end(ring, 0, 64 + size)",
        "ring: read a doorbell flag": "ring[8]",
    }.items():
        best = min(timeit.repeat(stmt, globals=ring_names, number=20000, repeat=5))
        print(f"  {label:38s} {best / 20000 * 1e6:6.3f} us")
    ring.close()


def _drain(fd: int) -> None:
    try:
        while os.read(fd, 1 << 20):
            pass
    except BlockingIOError:
        pass


def close_times(robot_name: str, count: int) -> tuple[float, float]:
    """Medians of the wall and CPU seconds of ``TargetSession.close`` after a 100-pose run
    of an instant file IK, ``count`` times."""
    import tempfile

    from ikcheck.sandbox.target import TargetSession

    robot = ikcheck.load_robot(robot_name)
    poses = np.tile(np.eye(4), (100, 1, 1))
    walls, cpus = [], []
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "instant_ik.py")
        with open(path, "w") as f:
            f.write("import numpy as np\n\ndef ik(T):\n    return np.zeros((1, 6))\n")
        for _ in range(count):
            session = TargetSession(f"{path}:ik", robot)
            session.run(poses)
            wall, cpu = time.perf_counter(), time.process_time()
            session.close()
            walls.append(time.perf_counter() - wall)
            cpus.append(time.process_time() - cpu)
    return statistics.median(walls), statistics.median(cpus)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=40000)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--steps", action="store_true", help="Also time each step alone.")
    parser.add_argument("--close", type=int, default=0, help="Also time N worker stops.")
    args = parser.parse_args()
    robot = ikcheck.load_robot("puma560").to_dict()
    print(f"{ikcheck.__file__}; {args.calls} calls, median of {args.repeat}; load average"
          f" {os.getloadavg()[0]:.2f}")
    print(f"{'style':22s} {'cpu/call':>9s} {'inside':>7s} {'loop':>7s}  (us)")
    for style, (func, nargs) in STYLES.items():
        runs = [one_run(func, nargs, robot, args.calls) for _ in range(args.repeat)]
        cpu = statistics.median(c for c, _ in runs) * 1e6
        inside = statistics.median(i for _, i in runs) * 1e6
        print(f"{style:22s} {cpu:9.2f} {inside:7.2f} {cpu - inside:7.2f}")
    if args.steps:
        print("steps alone (best of 5):")
        steps(robot)
    if args.close:
        wall, cpu = close_times("puma560", args.close)
        print(f"worker stop after a run (median of {args.close}): wall {wall * 1e3:.2f} ms,"
              f" CPU {cpu * 1e3:.2f} ms")


if __name__ == "__main__":
    main()
