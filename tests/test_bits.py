"""Reproducible to the last digit: the same bytes on every BLAS kernel and thread count.

ikcheck's numbers (FK, the reference solver, the sampled cases, pose errors, verify's
report) are element-wise arithmetic in a fixed order (``model/products.py``,
``model/chain_program.py``), so nothing depends on which OpenBLAS kernel numpy picks for
the CPU (FMA or not, its order of additions) or on its thread count. Each check runs in
fresh interpreters under ``OPENBLAS_CORETYPE`` set to kernels with and without FMA; a
kernel the machine cannot run falls back to one it can (the test then compares fewer
distinct kernels, never fails for it). The tested IK here is the reference solver
(``tests/targets/ref_ik.py``), which calls no BLAS either: a student's IK that uses ``@``
gets answers that depend on the kernel, and so would its report.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
#: (kernel, threads): FMA (Haswell, SkylakeX with AVX512) and not (Sandybridge, Prescott),
#: each pair with 1 and 2 threads.
CONFIGS = [
    ("Haswell", "2"),
    ("SkylakeX", "1"),
    ("Sandybridge", "1"),
    ("Prescott", "2"),
]

_DIGEST = """
import hashlib, sys
import numpy as np, ikcheck
from ikcheck.model.kinematics import fk, pose_error, transform_inverse
from ikcheck.solver.geometry import IkClass, robot_geometry
digest = hashlib.sha256()
rng = np.random.default_rng(0)
for name in sorted(ikcheck.bundled_robots()):
    robot = ikcheck.load_robot(name)
    if robot_geometry(robot).kind is IkClass.GENERAL:
        continue  # its eigenproblem is LAPACK's (docs/solver.md)
    q = rng.uniform(-3, 3, (1500, robot.n))
    q[::7, 4] = 0.0  # wrist singular
    T = fk(robot, q)
    sol = ikcheck.solve(robot, T)
    ok = np.nan_to_num(sol.q)
    Tq = fk(robot, ok.reshape(-1, robot.n)).reshape(*ok.shape[:2], 4, 4)
    for part in (sol.q, sol.valid, sol.translation_error, sol.rotation_error,
                 *pose_error(T[:, None], Tq), transform_inverse(T)):
        digest.update(np.ascontiguousarray(part).tobytes())
    digest.update(repr(sol.config.tolist()).encode())
# A user's nearly orthonormal matrix is replaced by the nearest rotation (an SVD there gave
# three hashes under these configurations): through a pose file, and by the API itself.
from ikcheck.model.poses import poses_from_file, poses_to_yaml
robot = ikcheck.load_robot("puma560")
T = fk(robot, rng.uniform(-3, 3, (600, 6)))
T[:, :3, :3] += rng.uniform(-3e-7, 3e-7, (600, 3, 3))
open(sys.argv[1], "w").write(poses_to_yaml(robot, T))
digest.update(poses_from_file(robot, sys.argv[1]).tobytes())
digest.update(np.nan_to_num(ikcheck.solve(robot, T).q).tobytes())
print(digest.hexdigest())
"""


def _run(args: list[str], kernel: str, threads: str) -> str:
    env = {**os.environ, "OPENBLAS_CORETYPE": kernel, "OPENBLAS_NUM_THREADS": threads}
    done = subprocess.run(args, env=env, capture_output=True, text=True, cwd=ROOT)
    assert done.returncode in (0, 1), done.stderr[-2000:]
    return done.stdout


def test_solver_and_pose_error_bits_are_the_same_on_every_blas_kernel(tmp_path):
    args = [sys.executable, "-c", _DIGEST, str(tmp_path / "poses.yaml")]
    outs = {c: _run(args, *c) for c in CONFIGS}
    assert len(set(outs.values())) == 1, outs


@pytest.mark.parametrize(
    ("robot", "target"), [("puma560", "elbow_sign_error"), ("ur5", "ik"), ("kuka_kr6", "ik")]
)
def test_verify_json_is_the_same_bytes_on_every_blas_kernel(robot, target):
    # The failing PUMA run also covers the failing cases, the diagnosis and its tables.
    args = [sys.executable, "-m", "ikcheck", "verify", robot, "--samples", "3", "--json", "-"]
    args += ["--ik", f"tests/targets/ref_ik.py:{target}"]
    outs = {c: _run(args, *c) for c in CONFIGS}
    assert '"passed"' in outs[CONFIGS[0]]
    assert len(set(outs.values())) == 1, {c: hash(o) for c, o in outs.items()}


#: ``samples/puma560_ik.py``'s products, written with ``einsum`` (numpy's own loop, not
#: BLAS) so that the student's side is kernel-independent too; grade forbids importing
#: ikcheck, so the reference-solver target cannot be a submission.
_NO_BLAS = [
    ("-R.T @ t)", '-np.einsum("ij,j->i", R.T, t))'),
    ("rot_z(t1) @ rot_x(np.pi / 2) @ rot_z(t2 + t3) @ rot_x(-np.pi / 2)",
     "_mm(rot_z(t1), rot_x(np.pi / 2), rot_z(t2 + t3), rot_x(-np.pi / 2))"),
    ("rot_y(t5) @ rot_z(-t4) @ M", "_mm(rot_y(t5), rot_z(-t4), M)"),
    ('inverse(p["base"]) @ T @ inverse(p["tool"])',
     '_mm(inverse(p["base"]), T, inverse(p["tool"]))'),
    ('T06 @ inverse(p["L6"])', '_mm(T06, inverse(p["L6"]))'),
    ("arm_rotation(t1, t2, t3).T @ R", "_mm(arm_rotation(t1, t2, t3).T, R)"),
]  # fmt: skip
_MM = """

def _mm(*ms):
    out = ms[0]
    for m in ms[1:]:
        out = np.einsum("ij,jk->ik", out, m)
    return out
"""


def test_grade_json_is_the_same_bytes_on_every_blas_kernel(tmp_path):
    source = (ROOT / "samples" / "puma560_ik.py").read_text(encoding="utf-8")
    for old, new in _NO_BLAS:
        assert source.count(old) == 1, old  # the sample changed: update _NO_BLAS
        source = source.replace(old, new)
    (tmp_path / "correct.py").write_text(source + _MM, encoding="utf-8")
    lazy = (
        source + _MM + "\n\n_all = ik\n\n\ndef ik(T, robot=None):\n    return _all(T, robot)[:3]\n"
    )
    (tmp_path / "three_only.py").write_text(lazy, encoding="utf-8")
    args = [sys.executable, "-m", "ikcheck", "grade", "puma560", str(tmp_path), "--samples", "3"]
    args += ["--no-cache", "--json", "-"]
    outs = {c: _run(args, *c) for c in CONFIGS}
    assert '"score": 100.0' in outs[CONFIGS[0]] and '"three_only"' in outs[CONFIGS[0]]
    assert len(set(outs.values())) == 1, {c: hash(o) for c, o in outs.items()}
