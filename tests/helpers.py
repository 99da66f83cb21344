"""Helpers shared by the test modules: robot texts, samplers and exactness checks.

Test modules import them as ``from helpers import ...`` (pytest puts ``tests/`` on the
import path, as it does for conftest.py); fixtures live in conftest.py.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np

from ikcheck.model.kinematics import fk, pose_error
from ikcheck.model.robot import bundled_robots, load_robot
from ikcheck.solver.geometry import spherical_wrist

#: The correct IKs of tests/independent_iks/ that are ``ik(T, robot)`` modules, and the
#: bundled robot each solves.
INDEPENDENT_DIR = Path(__file__).resolve().parent / "independent_iks"
INDEPENDENT_IKS = {
    "puma_unclamped": "puma560",
    "puma_clamped": "puma560",
    "puma_distinct": "puma560",
    "puma_per_config": "puma560",
    "kuka_kr6": "kuka_kr6",
    "stanford": "stanford",
}
#: The exactness the reference promises for every solution it returns.
EXACT_M = 1e-9
EXACT_RAD = 1e-9
#: The bundled robots the reference solver covers.
SPHERICAL = [
    name for name, path in bundled_robots().items() if spherical_wrist(load_robot(path)).ok
]

PUMA_MM_DEG = """\
name: PUMA 560 (mm)
units: {length: mm, angle: deg}
base: {xyz: [10, -20, 300], rpy: [0, 0, 30]}
joints:
  - {a: 0,     alpha: 90,  d: 0,      limits: [-160, 160]}
  - {a: 431.8, alpha: 0,   d: 0,      limits: [-110, 110]}
  - {a: 20.3,  alpha: -90, d: 150.05, limits: [-135, 135]}
  - {a: 0,     alpha: 90,  d: 431.8,  limits: [-266, 266]}
  - {a: 0,     alpha: -90, d: 0,      limits: [-100, 100]}
  - {a: 0,     alpha: 0,   d: 0,      limits: [-266, 266]}
"""


SKEW_WRIST = """\
name: skew wrist
units: {length: m, angle: deg}
joints:
  - {a: 0.1,  alpha: -90, d: 0.5,  limits: [-170, 170]}
  - {a: 0.6,  alpha: 0,   d: 0,    theta: -90, limits: [-150, 150]}
  - {a: 0.1,  alpha: -90, d: 0,    limits: [-170, 170]}
  - {a: 0,    alpha: 60,  d: 0.55, limits: [-190, 190]}
  - {a: 0,    alpha: -80, d: 0,    limits: [-170, 170]}
  - {a: 0,    alpha: 0,   d: 0.1,  limits: [-360, 360]}
"""


def wrap(x):
    """Angles (rad) to (-pi, pi], written independently of ikcheck's own helper."""
    return np.pi - np.mod(np.pi - x, 2 * np.pi)


def quadrant_samples(robot, per_quadrant: int, seed: int = 0) -> np.ndarray:
    """Joint vectors inside the limits, ``per_quadrant`` in every sign quadrant they allow."""
    rng = np.random.default_rng(seed)
    lo, hi = robot.lower.copy(), robot.upper.copy()
    rev = robot.revolute
    lo = np.where(np.isfinite(lo), lo, np.where(rev, -np.pi, -1.0))
    hi = np.where(np.isfinite(hi), hi, np.where(rev, np.pi, 1.0))
    sides = []
    for j in range(robot.n):
        options = []
        if hi[j] >= 0:
            options.append((max(lo[j], 0.0), hi[j]))
        if lo[j] < 0:
            options.append((lo[j], min(hi[j], 0.0)))
        sides.append(options)
    blocks = []
    for combo in itertools.product(*sides):
        a = np.array([c[0] for c in combo])
        b = np.array([c[1] for c in combo])
        blocks.append(a + (b - a) * rng.uniform(0.02, 0.98, (per_quadrant, robot.n)))
    return np.concatenate(blocks)


def check_exact(robot, T, sol):
    """Every valid slot FKs back (recomputed here, not trusting the reported errors)."""
    idx = np.nonzero(sol.valid)
    dt, dr = pose_error(T[idx[0]], fk(robot, sol.q[idx]))
    assert dt.max(initial=0) <= EXACT_M
    assert dr.max(initial=0) <= EXACT_RAD
    assert np.allclose(
        sol.translation_error[idx], dt, rtol=0, atol=1e-13
    )  # same error, rounding apart
    assert np.allclose(sol.rotation_error[idx], dr, rtol=0, atol=1e-13)
    assert np.isnan(sol.q[~sol.valid]).all()


#: The peer IK libraries the tests ask where installed, and the module each needs.
PEER_MODULES = {"eaik": "eaik", "ik-geo": "ik_geo"}


def peer_adapter(peer: str, robot):
    """``benchmarks.peers``' adapter of ``peer`` for ``robot``; the test skips, with the
    reason, when the library is not installed or cannot model the robot."""
    import sys

    import pytest

    pytest.importorskip(PEER_MODULES[peer], reason=f"{peer} is not installed")
    root = str(Path(__file__).resolve().parents[1])
    if root not in sys.path:
        sys.path.insert(0, root)
    from benchmarks.peers import PeerUnsupported, build_peer

    try:
        return build_peer(peer, robot)
    except PeerUnsupported as exc:
        pytest.skip(str(exc))


def peer_exact(robot, adapter, T: np.ndarray, tol: float) -> list[np.ndarray]:
    """The peer's solutions of poses T (N, 4, 4) that reach them within ``tol`` (m and
    rad): a list of N arrays (k, n)."""
    got = adapter.solve(T)
    N, K, n = got.q.shape
    dt, dr = pose_error(np.repeat(T, K, 0), fk(robot, np.nan_to_num(got.q).reshape(-1, n)))
    exact = got.filled & (dt.reshape(N, K) <= tol) & (dr.reshape(N, K) <= tol)
    return [got.q[i][exact[i]] for i in range(N)]
