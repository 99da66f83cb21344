"""Poses the fast paths hand over (near a double root or a singularity: UR ``SEPARATION``,
a repeated name, a singular family) get, one pose per call, the batch path's results bit
for bit: every field of ``Solutions`` on the handed-over poses of 100,000 random poses
plus the singular, near-singular, boundary and unreachable sets of ``hard_poses``, for
the bundled UR-type arms and PUMA-type arms. And ``fk_check.fk_errors`` gives the same
bits for a few rows (compiled, row by row) as for many (numpy on a chunk).
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import quadrant_samples
from test_kernel import _rows
from test_small_batch import _robot, _same_solutions, hard_poses

from ikcheck.model.kinematics import fk
from ikcheck.solver import fk_check, reference, small
from ikcheck.solver.reference import solve

UR = ["ur5", "ur3e", "ur10e"]
SPHERICAL = ["puma560", "kuka_kr6", "stanford"]
RANDOM = {"ur5": 100_000, "ur3e": 100_000, "ur10e": 100_000, "puma560": 100_000}


def _handed(robot, T, monkeypatch, parallel: bool):
    """``solve(robot, T)`` (the batch path) and the indices of the poses its fast path
    handed to the slower solver (recorded by wrapping that solver)."""
    name = "_solve_parallel" if parallel else "_solve_general"
    real = getattr(reference, name)
    seen = []
    monkeypatch.setattr(reference, name, lambda r, g, rows: seen.append(rows) or real(r, g, rows))
    batch = solve(robot, T)
    monkeypatch.setattr(reference, name, real)
    index = {t.tobytes(): i for i, t in enumerate(T)}
    return batch, sorted({index[t.tobytes()] for rows in seen for t in rows})


@pytest.mark.parametrize("name", UR + SPHERICAL)
def test_handed_poses_alone_are_the_batch_rows(name, monkeypatch):
    robot = _robot(name)
    parallel = name in UR
    q = quadrant_samples(robot, RANDOM.get(name, 20_000) // 64 + 1, seed=21)
    T = np.concatenate([fk(robot, q), hard_poses(robot, 4000, 21, parallel)])
    batch, idx = _handed(robot, T, monkeypatch, parallel)
    assert len(idx) > 10  # the hard sets alone have more
    for i in idx:  # one pose per call: the small path, which hands it on
        _same_solutions(solve(robot, T[i]), _rows(batch, [i]))
    few = idx[: small.SMALL_BATCH]  # a few handed poses in one call
    _same_solutions(solve(robot, T[few]), _rows(batch, few))


@pytest.mark.parametrize("name", UR + SPHERICAL + ["puma_mm_base_tool"])
def test_fk_errors_of_a_few_rows_are_the_chunked_ones(name):
    robot = _robot(name)
    rng = np.random.default_rng(5)
    q = quadrant_samples(robot, 8, seed=5)[:200]
    T = fk(robot, q + rng.normal(0.0, 1e-6, q.shape))  # small, nonzero errors
    T[:20] = fk(robot, q[:20])  # and exact ones
    q[-5:] = 0.0  # joints at zero: signed zeros in the chain
    many = fk_check.fk_errors(robot, T, q)
    assert len(q) > fk_check.SMALL_ROWS
    for start, m in ((0, 1), (0, 8), (17, 3), (len(q) - fk_check.SMALL_ROWS, fk_check.SMALL_ROWS)):
        rows = slice(start, start + m)
        k = fk_check._constants(robot)
        assert fk_check._few_rows(robot, k, T[rows], q[rows]) is not None  # the compiled path
        few = fk_check.fk_errors(robot, T[rows], q[rows])
        for a, b in zip(few, many):
            assert a.tobytes() == b[rows].tobytes()
