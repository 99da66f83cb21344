/* The optional compiled FK of model/kinematics.py: a ChainProgram run in C.
 *
 * model/chain_program.py compiles a robot's canonical chain into a straight-line
 * program of + - * on the joints' cosines, sines and values; kinematics._frames_columns
 * runs it as numpy operations on columns (the reference). Here the same program is data
 * (model/fk_kernel.py encodes it): each operation is one IEEE operation of the numpy
 * program, in its order, each correctly rounded and never contracted into an FMA (built
 * with -ffp-contract=off), so the frame entries are the numpy program's bits.
 *
 * The cosines and sines are either the caller's (numpy's, one array each) or libm's
 * (cos_sin) called here; model/fk_kernel.py takes libm's only where they are
 * numpy's bits (numpy's float64 cos and sin call the same libm where it has no SIMD
 * loop of its own; checked when the module loads).
 *
 * Rows are processed in tiles of FK_TILE joint vectors: each operation is one loop over
 * the tile (its registers stay in cache, the loop vectorizes), then each vector's frames
 * are written as rows of the (N, F, 4, 4) result, the last row (0, 0, 0, 1).
 */
#define _GNU_SOURCE /* glibc's sincos */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "../_buffers.h"

#if !defined(FLT_EVAL_METHOD) || FLT_EVAL_METHOD != 0
#error "double expressions must be evaluated in double (no x87 extended precision)"
#endif
#if defined(__FAST_MATH__)
#error "built with -ffast-math: the FK's arithmetic would not be IEEE"
#endif

#define FK_TILE 64

/* libm's cosine and sine of x: glibc's sincos (one argument reduction for both; built
 * with -fno-builtin-sincos, so that the compiler does not split it into cos and sin
 * again), elsewhere cos and sin. */
static inline void
cos_sin(double x, double *c, double *s)
{
#if defined(__GLIBC__)
    sincos(x, s, c);
#else
    *c = cos(x);
    *s = sin(x);
#endif
}
static PyObject *
fail(Bufs *s, const char *what)
{
    bufs_release(s);
    PyErr_Format(PyExc_ValueError, "_fk: %s", what);
    return NULL;
}

/* The operations of code on a tile of w vectors (registers reg, FK_TILE doubles each).
 * Where the compiler can, also built for AVX2 and picked at load time (packed IEEE
 * operations round each element as the scalar ones do, and -ffp-contract=off keeps them
 * unfused: the same bits on every CPU). */
#if defined(__GNUC__) && defined(__x86_64__) && defined(__linux__) && !defined(__clang__)
__attribute__((target_clones("avx2", "default")))
#endif
static void
run_ops(const int32_t *code, Py_ssize_t K, const double *consts, double *reg, int w)
{
    for (Py_ssize_t i = 0; i < K; i++) {
        const int32_t *op = code + 4 * i;
        double *d = reg + (Py_ssize_t)op[0] * FK_TILE;
        const double *a = reg + (Py_ssize_t)op[1] * FK_TILE;
        if (op[2] >= 3) {
            double b = consts[op[3]];
            if (op[2] == 3)
                for (int j = 0; j < w; j++) d[j] = a[j] + b;
            else if (op[2] == 4)
                for (int j = 0; j < w; j++) d[j] = a[j] - b;
            else
                for (int j = 0; j < w; j++) d[j] = a[j] * b;
        } else {
            const double *b = reg + (Py_ssize_t)op[3] * FK_TILE;
            if (op[2] == 0)
                for (int j = 0; j < w; j++) d[j] = a[j] + b[j];
            else if (op[2] == 1)
                for (int j = 0; j < w; j++) d[j] = a[j] - b[j];
            else
                for (int j = 0; j < w; j++) d[j] = a[j] * b[j];
        }
    }
}

/* frames(code (K, 4) int32, consts float64, outs (E, 2) int32, revolute (n,) uint8,
 *        q (N, width) float64, out (N, E / 12, 4, 4) float64, c, s):
 * code: destination register, left register, operator, right operand of each operation
 * (operators 0 +, 1 -, 2 * of two registers; 3 +, 4 -, 5 * of a register and the
 * constant consts[right]); registers: cos q_k at k, sin q_k at n + k, q_k at 2 n + k
 * (k < n = count), then the operations' results (a register is reused once its value is
 * dead: model/fk_kernel.py allocates them). outs: register (or R + i for the constant
 * consts[i], R the register count) and sign (+-1) of each frame entry (R_00, R_01,
 * R_02, p_0, R_10, ..., p_2, frame after frame). c, s: None (libm's cos and sin of q),
 * or (n, N) float64 arrays of them. Returns whether every q_k (k < n) was finite. */
static PyObject *
fk_frames(PyObject *mod, PyObject *args)
{
    (void)mod;
    PyObject *o[9];
    if (!PyArg_UnpackTuple(args, "frames", 9, 9, &o[0], &o[1], &o[2], &o[3], &o[4], &o[5], &o[6],
                           &o[7], &o[8]))
        return NULL;
    Py_ssize_t R = PyLong_AsSsize_t(o[8]);
    if (R == -1 && PyErr_Occurred())
        return NULL;
    Bufs s = {.n = 0};
    void *p[8] = {NULL};
    Py_ssize_t cnt[8] = {0};
    const char *kinds = "idiBdD";
    for (int i = 0; i < 6; i++) {
        char kind = kinds[i] == 'D' ? 'd' : kinds[i];
        if (bufs_get(&s, o[i], kind, kinds[i] == 'D', &p[i], &cnt[i]) < 0) {
            bufs_release(&s);
            return NULL;
        }
    }
    int own_trig = o[6] == Py_None && o[7] == Py_None;
    if (!own_trig)
        for (int i = 6; i < 8; i++)
            if (bufs_get(&s, o[i], 'd', 0, &p[i], &cnt[i]) < 0) {
                bufs_release(&s);
                return NULL;
            }
    const int32_t *code = p[0], *outs = p[2];
    const double *consts = p[1], *q = p[4], *cq = p[6], *sq = p[7];
    const uint8_t *revolute = p[3];
    double *out = p[5];
    Py_ssize_t K = cnt[0] / 4, n = cnt[3], E = cnt[2] / 2, F = E / 12, C = cnt[1];
    Py_ssize_t N = F ? cnt[5] / (16 * F) : 0, width = N ? cnt[4] / N : 0;
    if (cnt[0] % 4 || cnt[2] % 2 || E % 12 || F == 0 || cnt[5] != N * 16 * F ||
        cnt[4] != N * width || (N && width < n) || R < 3 * n || R > 100000 ||
        (!own_trig && (cnt[6] != n * N || cnt[7] != n * N)))
        return fail(&s, "frames: shapes");
    for (Py_ssize_t i = 0; i < K; i++) {
        const int32_t *op = code + 4 * i;
        if (op[0] < 3 * n || op[0] >= R || op[1] < 0 || op[1] >= R || op[2] < 0 || op[2] > 5 ||
            op[3] < 0 || op[3] >= (op[2] < 3 ? R : C))
            return fail(&s, "frames: bad operation");
    }
    for (Py_ssize_t e = 0; e < E; e++)
        if (outs[2 * e] < 0 || outs[2 * e] >= R + C ||
            (outs[2 * e + 1] != 1 && outs[2 * e + 1] != -1))
            return fail(&s, "frames: bad output");
    double *reg = PyMem_Malloc((size_t)R * FK_TILE * sizeof(double));
    if (!reg) {
        bufs_release(&s);
        return PyErr_NoMemory();
    }
    int finite = 1;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t lo = 0; lo < N; lo += FK_TILE) {
        int w = (int)(N - lo < FK_TILE ? N - lo : FK_TILE);
        for (Py_ssize_t k = 0; k < n; k++) {
            double *c = reg + k * FK_TILE, *sn = reg + (n + k) * FK_TILE;
            double *qk = reg + (2 * n + k) * FK_TILE;
            for (int j = 0; j < w; j++) {
                double x = q[(lo + j) * width + k];
                qk[j] = x;
                finite &= isfinite(x) != 0;
            }
            if (!revolute[k])
                continue;
            if (own_trig)
                for (int j = 0; j < w; j++)
                    cos_sin(qk[j], c + j, sn + j);
            else
                for (int j = 0; j < w; j++) {
                    c[j] = cq[k * N + lo + j];
                    sn[j] = sq[k * N + lo + j];
                }
        }
        run_ops(code, K, consts, reg, w);
        for (int j = 0; j < w; j++) {
            double *row = out + (lo + j) * 16 * F;
            for (Py_ssize_t f = 0; f < F; f++) {
                double *fr = row + 16 * f;
                const int32_t *src = outs + 24 * f;
                for (int e = 0; e < 12; e++) {
                    Py_ssize_t r = src[2 * e];
                    double v = r < R ? reg[r * FK_TILE + j] : consts[r - R];
                    fr[e] = src[2 * e + 1] > 0 ? v : -v;
                }
                fr[12] = 0.0;
                fr[13] = 0.0;
                fr[14] = 0.0;
                fr[15] = 1.0;
            }
        }
    }
    Py_END_ALLOW_THREADS
    PyMem_Free(reg);
    bufs_release(&s);
    return PyBool_FromLong(finite);
}

/* trig(x float64, c float64, s float64): cos_sin of every x (model/fk_kernel.py checks
 * that they are numpy's bits). */
static PyObject *
fk_trig(PyObject *mod, PyObject *args)
{
    (void)mod;
    PyObject *o[3];
    if (!PyArg_UnpackTuple(args, "trig", 3, 3, &o[0], &o[1], &o[2]))
        return NULL;
    Bufs s = {.n = 0};
    void *p[3];
    Py_ssize_t cnt[3];
    const char *kinds = "dDD";
    for (int i = 0; i < 3; i++)
        if (bufs_get(&s, o[i], 'd', kinds[i] == 'D', &p[i], &cnt[i]) < 0) {
            bufs_release(&s);
            return NULL;
        }
    if (cnt[1] != cnt[0] || cnt[2] != cnt[0])
        return fail(&s, "trig: shapes");
    const double *x = p[0];
    double *c = p[1], *sn = p[2];
    for (Py_ssize_t i = 0; i < cnt[0]; i++)
        cos_sin(x[i], c + i, sn + i);
    bufs_release(&s);
    Py_RETURN_NONE;
}

static PyMethodDef fk_functions[] = {
    {"frames", fk_frames, METH_VARARGS, "kinematics._frames_columns in C (model/fk_kernel.py)."},
    {"trig", fk_trig, METH_VARARGS, "libm's cos and sin of an array."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef fk_module = {
    PyModuleDef_HEAD_INIT, "_fk",
    "The optional compiled FK of ikcheck (model/fk_kernel.py): a chain program run in C.", -1,
    fk_functions,
};

PyMODINIT_FUNC
PyInit__fk(void)
{
    return PyModule_Create(&fk_module);
}
