"""Accuracy of the rotation error (``pose_error``'s angle) against an exact evaluation.

For pairs of rotations (A, B) whose angle ``angle(A B^T)`` runs over 1e-16 .. pi (a
decade each, near pi too), the angle of the two float matrices taken as exact numbers
(mpmath, 600 bits: the skew part and the trace of ``A B^T`` are then exact, the atan2
correctly rounded) is compared with

* ``new``: ``kinematics.rotation_error`` (element-wise, ``E = B - A`` for the sine), and
* ``matmul``: main's before this change, ``rotation_angle(A @ B^T)`` (BLAS matmul, then
  atan2 of the skew part's norm and the trace), under this process's BLAS kernel.

Prints per decade the max absolute error (rad) and the max relative error (in ulp of
the exact angle). Needs mpmath (``pip install mpmath``; not a dependency of ikcheck).

    python benchmarks/rotation_error_accuracy.py [--pairs 300]
"""

from __future__ import annotations

import argparse

import numpy as np

from ikcheck.model.kinematics import (
    axis_angle_to_matrix,
    quat_to_matrix,
    rotation_angle,
    rotation_error,
)


def exact_angle(A: np.ndarray, B: np.ndarray) -> float:
    """Angle of ``A B^T`` for one pair of float (3, 3) matrices taken as exact, rounded once."""
    import mpmath

    mpmath.mp.prec = 600
    a = [[mpmath.mpf(float(x)) for x in row] for row in A]
    b = [[mpmath.mpf(float(x)) for x in row] for row in B]
    R = [[sum(a[i][k] * b[j][k] for k in range(3)) for j in range(3)] for i in range(3)]
    v = (R[2][1] - R[1][2], R[0][2] - R[2][0], R[1][0] - R[0][1])
    s = mpmath.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2) / 2
    c = (R[0][0] + R[1][1] + R[2][2] - 1) / 2
    return float(mpmath.atan2(s, c))


def pairs(rng, angle: np.ndarray):
    """Rotations A (uniform) and B = Rot(random axis, angle) A, both rounded: (N, 3, 3) x2."""
    A = quat_to_matrix(rng.standard_normal((len(angle), 4)))
    axis = rng.standard_normal((len(angle), 3))
    B = np.einsum("nij,njk->nik", axis_angle_to_matrix(axis, angle), A)
    return A, B


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--pairs", type=int, default=300, help="pairs per decade")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    print(f"{'angles':>18} {'new: abs':>10} {'ulp':>6} {'matmul: abs':>12} {'ulp':>8}")
    bands = [(10.0**k, 10.0 ** (k + 1)) for k in range(-16, 0)] + [(1.0, 3.0), (3.0, np.pi)]
    for lo, hi in bands:
        angle = np.exp(rng.uniform(np.log(lo), np.log(hi), args.pairs))
        A, B = pairs(rng, angle)
        exact = np.array([exact_angle(A[i], B[i]) for i in range(len(A))])
        new = rotation_error(A, B)
        old = rotation_angle(A @ np.swapaxes(B, -1, -2))
        ulp = np.spacing(exact)
        row = [f"{lo:8.0e}..{hi:<8.2g}"]
        for got in (new, old):
            err = np.abs(got - exact)
            row += [f"{err.max():10.2e}", f"{(err / ulp).max():6.3g}"]
        print(" ".join(row[:1] + row[1:3] + [f"{row[3]:>12}", f"{row[4]:>8}"]))


if __name__ == "__main__":
    main()
