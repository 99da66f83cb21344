"""Returns a different odd output for each pose index (``CASES[i][0]``), with what ikcheck
must make of it (``CASES[i][1:]``: the status, and for "ok" the solutions' shape, else a
word of the message; None where only "counted against it" is required).

It covers what the worker's result checks see: every dtype kind, shapes, memory layouts,
byte order, ndarray subclasses (one lying about its shape, one whose tobytes raises),
objects with an odd ``__array__``, ``__len__`` or ``__iter__``, nested lists of every
element type, NaN slots and mixed NaN, inf and overflow, too many solutions, and objects
that are no array at all. The worker's fast path (an exact float64 ndarray) and its slow
path (``check_solutions``) must keep judging each exactly so.
"""

import warnings

import numpy as np


class Sub(np.ndarray):
    pass


class LyingShape(np.ndarray):
    @property
    def shape(self):
        return (1, 6)


class BadBytes(np.ndarray):
    def tobytes(self, order="C"):
        raise RuntimeError("no bytes")


class ArrayLike:
    def __array__(self, dtype=None, copy=None):
        return np.full((2, 6), 0.25)


class RaisingArray:
    def __array__(self, dtype=None, copy=None):
        raise ValueError("hostile __array__")


class NotArray:
    def __array__(self, dtype=None, copy=None):
        return "not an array"


class BadLen(list):
    def __len__(self):
        raise RuntimeError("hostile __len__")


class HugeLen(list):
    def __len__(self):
        return 10**30


class BadIter(list):
    def __iter__(self):
        raise RuntimeError("hostile __iter__")


class Floatable:
    def __float__(self):
        return 0.5


A = np.arange(24, dtype=float).reshape(4, 6) / 7
NAN_SLOT = A.copy()
NAN_SLOT[1] = np.nan
NAN_MIXED = A.copy()
NAN_MIXED[1, 2] = np.nan
INF = A.copy()
INF[0, 0] = np.inf
with np.errstate(over="ignore"):
    OVERFLOW = np.array([[1e308] * 6]) * 10
with warnings.catch_warnings():
    warnings.simplefilter("ignore", PendingDeprecationWarning)
    MATRIX = np.asmatrix(A)

CASES = [
    (A, "ok", (4, 6)),
    (A.astype(np.float32), "ok", (4, 6)),
    (A.astype(int), "ok", (4, 6)),
    (A.astype(np.int8), "ok", (4, 6)),
    (A.astype(np.uint64), "ok", (4, 6)),
    (np.asfortranarray(A), "ok", (4, 6)),
    (np.repeat(A, 2, axis=1)[:, ::2], "ok", (4, 6)),  # not contiguous
    (A.astype(">f8"), "ok", (4, 6)),
    (A.view(Sub), "ok", (4, 6)),
    (MATRIX, "ok", (4, 6)),
    (np.ma.masked_array(A), "ok", (4, 6)),
    (np.empty(0), "ok", (0, 6)),
    (np.empty((0, 6)), "ok", (0, 6)),
    (np.zeros((4096, 6)), "ok", (4096, 6)),
    (NAN_SLOT, "ok", (3, 6)),  # an empty slot, dropped
    (np.full((2, 6), np.nan), "ok", (0, 6)),
    (A.tolist(), "ok", (4, 6)),
    ([tuple(r) for r in A.tolist()], "ok", (4, 6)),
    (tuple(A.tolist()), "ok", (4, 6)),
    ([], "ok", (0, 6)),
    ((), "ok", (0, 6)),
    ([[1, 2, 3, 4, 5, 6]], "ok", (1, 6)),
    ([[True, 0.5, 0, 0, 0, 0]], "ok", (1, 6)),  # numpy makes it float
    ([[np.float32(0.1)] * 6], "ok", (1, 6)),
    ([[np.int64(3)] * 6], "ok", (1, 6)),
    ([list(A[0])], "ok", (1, 6)),
    ([[Floatable()] * 6], "invalid", "objects"),
    ([A[0], A[1]], "ok", (2, 6)),
    ([[float("nan")] * 6], "ok", (0, 6)),
    (ArrayLike(), "ok", (2, 6)),
    (A > 1, "invalid", "booleans"),
    (A.astype(complex), "invalid", "complex"),
    (A.astype(object), "invalid", "objects"),
    (A.astype(str), "invalid", "strings"),
    (np.zeros(12).view([("x", float)]), "invalid", "dtype"),
    (np.empty((0, 5)), "invalid", "shape (0, 5)"),
    (np.empty((3, 0)), "invalid", "shape (3, 0)"),
    (A[0], "invalid", "shape (6,)"),
    (A[:, :5], "invalid", "shape (4, 5)"),
    (A.reshape(2, 2, 6), "invalid", "shape (2, 2, 6)"),
    (np.float64(1.0), "invalid", "shape ()"),
    (np.zeros((4097, 6)), "invalid", "more than the 4096"),
    (NAN_MIXED, "invalid", "NaN or inf in solution 1 of 4"),
    (INF, "invalid", "NaN or inf in solution 0 of 4"),
    (OVERFLOW, "invalid", "NaN or inf"),
    ([[float("inf")] * 6], "invalid", "NaN or inf"),
    ([[1e308 * 10] * 6], "invalid", "NaN or inf"),
    ([[]], "invalid", "shape (1, 0)"),
    ([[True] * 6], "invalid", "booleans"),
    ([[1, 2, 3]], "invalid", "shape (1, 3)"),
    ([[1, 2, 3, 4, 5, 6], [1, 2]], "invalid", "ragged"),
    ([np.zeros(6), np.zeros(5)], "invalid", "ragged"),
    ([[None] * 6], "invalid", "objects"),
    ([["1"] * 6], "invalid", "strings"),
    ([[1j] * 6], "invalid", "complex"),
    ([[2**70] * 6], "invalid", "objects"),
    ([[10**400] * 6], "invalid", "objects"),
    (RaisingArray(), "invalid", "hostile __array__"),
    (NotArray(), "invalid", "could not read the output"),
    (BadLen([[0.0] * 6]), "invalid", "hostile __len__"),
    (HugeLen([[0.0] * 6]), "invalid", "could not read the output"),
    (BadIter([[0.0] * 6]), "invalid", "hostile __iter__"),
    (None, "invalid", "NoneType"),
    ("string", "invalid", "returned a str"),
    (b"bytes", "invalid", "returned a bytes"),
    (3, "invalid", "returned a int"),
    (2.5, "invalid", "returned a float"),
    ({"a": 1}, "invalid", "returned a dict"),
    ((x for x in range(3)), "invalid", "returned a generator"),
    ({1, 2}, "invalid", "returned a set"),
    (memoryview(A.tobytes()), "invalid", "returned a memoryview"),
    (bytearray(48), "invalid", "returned a bytearray"),
    # counted against it, with the call process replaced; the calls after go on
    (A.view(LyingShape), "crash", None),
    (A.view(BadBytes), "crash", None),
    (A, "ok", (4, 6)),
]


def ik(T):
    return CASES[round(T[0, 3])][0]


def ik_robot(T, robot):
    return CASES[round(T[0, 3])][0]
