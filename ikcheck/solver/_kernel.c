/* The optional compiled kernel of the small-batch path (solver/kernel.py).
 *
 * It runs a fast path's traced formulas (solver/trace.py) as data: a program of
 * operations over a register file of doubles, the same program for every robot of a
 * family, only its numbers differ. Each operation is one IEEE operation of the batch
 * path, in the batch path's order (+ - * / and sqrt correctly rounded; no contraction
 * into FMA: built with -ffp-contract=off), numpy's rules for maximum/minimum/where, and
 * numpy's own arctan2 (called through Python between two parts of the program: numpy's
 * SIMD kernel rounds differently from libm). So the results are the batch path's bits.
 *
 * Booleans are 0.0 / 1.0 and the integer codes small integers, exact in a double.
 * A division by zero or the square root of a negative number (where the pure-Python
 * trace raises, and the batch path warns) ends the run: the caller then takes the
 * pure-Python path for that pose, which hands it to the batch path.
 *
 * solve() also does what solver/small.py does after the formulas (acceptance, the
 * poses handed to the slower solver, singular flags, valid slots first, names) and
 * builds the Solutions; anything it does not handle returns None (the Python path).
 */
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
#error "built with -ffast-math: the kernel's arithmetic would not be IEEE"
#endif

enum {
    OP_ADD, OP_SUB, OP_MUL, OP_DIV, OP_LT, OP_LE, OP_GT, OP_GE, OP_EQ, OP_NE,
    OP_AND, OP_OR, OP_BAND, OP_BOR, OP_MAX, OP_MIN, OP_NEG, OP_ABS, OP_SQRT,
    OP_ISFINITE, OP_CEIL, OP_FLOOR, OP_NOT, OP_WHERE, OP_ATAN2, OP_COUNT
};

/* The program is a stream of runs: a header (opcode, n) and n operations of that opcode,
 * each (d, a, b, c): r[d] = op(r[a], r[b], r[c]) (b and c unused by some). The
 * operations of a run do not depend on each other (solver/kernel.py groups the
 * operations of one dependency level by opcode), so one dispatch serves n of them.
 * OP_ATAN2's header is (OP_ATAN2, group index), with no operations after it. */

/* The arctan2 calls of one depth: y, x and result registers, and the numpy arrays
 * (n doubles each) they go through. */
typedef struct {
    Py_ssize_t n;
    int32_t *y, *x, *dst;
    Py_buffer by, bx, bo;
} Group;

/* Registers of the outputs solve() reads (-1: the family has none). */
enum { FLD_OK, FLD_TERR, FLD_RERR, FLD_Q, FLD_WITHIN, FLD_CODE, FLD_SINT, FLD_AXIS1, FLD_BOUNDARY,
       FLD_FALLBACK, FLD_COUNT };
static const int FLD_LEN[FLD_COUNT] = {8, 8, 8, 48, 8, 8, 4, 1, 1, 1};

typedef struct {
    PyObject_HEAD
    int32_t *code;
    Py_ssize_t n_code, n_ops, n_regs;
    double *regs; /* constants in place; the rest overwritten by each run */
    int busy;     /* a run is under way (the registers are in use) */
    Group *groups;
    Py_ssize_t n_groups;
    PyObject *arctan2;
    int32_t *leaves; /* registers of the flat results, and their kinds (f, b, i) */
    char *kinds;
    Py_ssize_t n_leaves;
    int parallel; /* the finish of parallel_fast (UR) rather than fast */
    int32_t field[FLD_COUNT][48];
    double accept_t, accept_r, project_tol, shoulder_tol, wrist_tol, flag_tol, pad_nan;
    PyObject *names;   /* tuple of str: configuration name of each code */
    PyObject *reasons; /* (REACHABLE, OUT_OF_REACH) */
    PyObject *make;    /* Solutions */
    PyObject *method;
    PyObject *empty;   /* numpy.empty */
    PyObject *shapes[5]; /* argument tuples of numpy.empty: (1,8,6) f8, (1,8) f8, (1,8) ?, (1,) ?, (1,8) O; (1,) O */
    PyObject *reason_args;
} Program;

static int
copy_ints(PyObject *obj, int32_t **out, Py_ssize_t *n)
{
    Py_buffer b;
    if (PyObject_GetBuffer(obj, &b, PyBUF_SIMPLE) < 0)
        return -1;
    if (b.len % 4) {
        PyBuffer_Release(&b);
        PyErr_SetString(PyExc_ValueError, "int32 array expected");
        return -1;
    }
    *n = b.len / 4;
    *out = PyMem_Malloc(b.len ? b.len : 1);
    if (!*out) {
        PyBuffer_Release(&b);
        PyErr_NoMemory();
        return -1;
    }
    memcpy(*out, b.buf, b.len);
    PyBuffer_Release(&b);
    return 0;
}

static void
Program_dealloc(Program *self)
{
    for (Py_ssize_t g = 0; g < self->n_groups; g++) {
        Group *gr = &self->groups[g];
        PyMem_Free(gr->y);
        PyMem_Free(gr->x);
        PyMem_Free(gr->dst);
        if (gr->by.obj) PyBuffer_Release(&gr->by);
        if (gr->bx.obj) PyBuffer_Release(&gr->bx);
        if (gr->bo.obj) PyBuffer_Release(&gr->bo);
    }
    PyMem_Free(self->groups);
    PyMem_Free(self->code);
    PyMem_Free(self->regs);
    PyMem_Free(self->leaves);
    PyMem_Free(self->kinds);
    Py_XDECREF(self->arctan2);
    Py_XDECREF(self->names);
    Py_XDECREF(self->reasons);
    Py_XDECREF(self->make);
    Py_XDECREF(self->method);
    Py_XDECREF(self->empty);
    for (int i = 0; i < 5; i++) Py_XDECREF(self->shapes[i]);
    Py_XDECREF(self->reason_args);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static int
writable_doubles(PyObject *arr, Py_buffer *b, Py_ssize_t n)
{
    if (PyObject_GetBuffer(arr, b, PyBUF_WRITABLE | PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0)
        return -1;
    if (b->len != n * (Py_ssize_t)sizeof(double) || !b->format || strcmp(b->format, "d")) {
        PyBuffer_Release(b);
        b->obj = NULL;
        PyErr_SetString(PyExc_ValueError, "arctan2 buffers: n contiguous float64 expected");
        return -1;
    }
    return 0;
}

/* Program(ops, regs, groups, arctan2, leaves, kinds, finish)
 *   ops: int32 bytes, 5 per operation; regs: float64 bytes, the initial registers;
 *   groups: tuple of (y, x, dst int32 bytes, yarr, xarr, outarr float64 arrays);
 *   leaves: int32 bytes, the register of each flat result; kinds: bytes (f, b, i);
 *   finish: None (run() only) or a tuple
 *     (parallel, fields: tuple of FLD_COUNT int32 bytes (empty: absent),
 *      (accept_t, accept_r, project_tol, shoulder_tol, wrist_tol, flag_tol, nan),
 *      names, reasons, make, method, empty, shapes (5 tuples), reason_args) */
static int
Program_init(Program *self, PyObject *args, PyObject *kw)
{
    PyObject *ops, *regs, *groups, *arctan2, *leaves, *kinds, *finish;
    if (!PyArg_ParseTuple(args, "OOO!OOSO", &ops, &regs, &PyTuple_Type, &groups, &arctan2,
                          &leaves, &kinds, &finish))
        return -1;
    if (self->code) {
        PyErr_SetString(PyExc_RuntimeError, "Program already initialised");
        return -1;
    }
    if (copy_ints(ops, &self->code, &self->n_code) < 0)
        return -1;
    Py_buffer b;
    if (PyObject_GetBuffer(regs, &b, PyBUF_SIMPLE) < 0)
        return -1;
    self->n_regs = b.len / (Py_ssize_t)sizeof(double);
    self->regs = PyMem_Malloc(b.len ? b.len : 1);
    if (!self->regs) {
        PyBuffer_Release(&b);
        PyErr_NoMemory();
        return -1;
    }
    memcpy(self->regs, b.buf, b.len);
    PyBuffer_Release(&b);
    if (copy_ints(leaves, &self->leaves, &self->n_leaves) < 0)
        return -1;
    if (PyBytes_GET_SIZE(kinds) != self->n_leaves) {
        PyErr_SetString(PyExc_ValueError, "one kind per leaf expected");
        return -1;
    }
    self->kinds = PyMem_Malloc(self->n_leaves + 1);
    if (!self->kinds)
        return PyErr_NoMemory(), -1;
    memcpy(self->kinds, PyBytes_AS_STRING(kinds), self->n_leaves);
    Py_INCREF(arctan2);
    self->arctan2 = arctan2;
    self->n_groups = PyTuple_GET_SIZE(groups);
    self->groups = PyMem_Calloc(self->n_groups ? self->n_groups : 1, sizeof(Group));
    if (!self->groups)
        return PyErr_NoMemory(), -1;
    for (Py_ssize_t g = 0; g < self->n_groups; g++) {
        PyObject *t = PyTuple_GET_ITEM(groups, g);
        Group *gr = &self->groups[g];
        Py_ssize_t ny, nx, nd;
        if (!PyTuple_Check(t) || PyTuple_GET_SIZE(t) != 6) {
            PyErr_SetString(PyExc_ValueError, "group: 6-tuple expected");
            return -1;
        }
        if (copy_ints(PyTuple_GET_ITEM(t, 0), &gr->y, &ny) < 0 ||
            copy_ints(PyTuple_GET_ITEM(t, 1), &gr->x, &nx) < 0 ||
            copy_ints(PyTuple_GET_ITEM(t, 2), &gr->dst, &nd) < 0)
            return -1;
        if (ny != nx || ny != nd) {
            PyErr_SetString(PyExc_ValueError, "group: lengths differ");
            return -1;
        }
        gr->n = ny;
        if (writable_doubles(PyTuple_GET_ITEM(t, 3), &gr->by, ny) < 0 ||
            writable_doubles(PyTuple_GET_ITEM(t, 4), &gr->bx, ny) < 0 ||
            writable_doubles(PyTuple_GET_ITEM(t, 5), &gr->bo, ny) < 0)
            return -1;
    }
    /* every run complete, every opcode known, every register index in range */
    self->n_ops = 0;
    for (Py_ssize_t i = 0; i < self->n_code;) {
        if (i + 2 > self->n_code) {
            PyErr_SetString(PyExc_ValueError, "bad operation: truncated run");
            return -1;
        }
        int32_t op = self->code[i], n = self->code[i + 1];
        i += 2;
        if (op == OP_ATAN2) {
            if (n < 0 || n >= self->n_groups) {
                PyErr_SetString(PyExc_ValueError, "bad arctan2 group");
                return -1;
            }
            self->n_ops += self->groups[n].n;
            continue;
        }
        if (op < 0 || op >= OP_COUNT || n < 0 || n > (self->n_code - i) / 4) {
            PyErr_SetString(PyExc_ValueError, "bad operation");
            return -1;
        }
        for (int32_t k = 0; k < 4 * n; k++, i++)
            if (self->code[i] < 0 || self->code[i] >= self->n_regs) {
                PyErr_SetString(PyExc_ValueError, "bad operand");
                return -1;
            }
        self->n_ops += n;
    }
    for (Py_ssize_t g = 0; g < self->n_groups; g++)
        for (Py_ssize_t k = 0; k < self->groups[g].n; k++) {
            Group *gr = &self->groups[g];
            if (gr->y[k] < 0 || gr->y[k] >= self->n_regs || gr->x[k] < 0 ||
                gr->x[k] >= self->n_regs || gr->dst[k] < 0 || gr->dst[k] >= self->n_regs) {
                PyErr_SetString(PyExc_ValueError, "bad arctan2 operand");
                return -1;
            }
        }
    for (Py_ssize_t i = 0; i < self->n_leaves; i++)
        if (self->leaves[i] < 0 || self->leaves[i] >= self->n_regs) {
            PyErr_SetString(PyExc_ValueError, "bad leaf");
            return -1;
        }
    if (finish == Py_None)
        return 0;
    PyObject *fields, *shapes;
    if (!PyArg_ParseTuple(finish, "pO!(ddddddd)O!O!OOOO!O", &self->parallel, &PyTuple_Type,
                          &fields, &self->accept_t, &self->accept_r, &self->project_tol,
                          &self->shoulder_tol, &self->wrist_tol, &self->flag_tol,
                          &self->pad_nan, &PyTuple_Type, &self->names, &PyTuple_Type,
                          &self->reasons, &self->make, &self->method, &self->empty,
                          &PyTuple_Type, &shapes, &self->reason_args))
        return -1;
    Py_INCREF(self->names);
    Py_INCREF(self->reasons);
    Py_INCREF(self->make);
    Py_INCREF(self->method);
    Py_INCREF(self->empty);
    Py_INCREF(self->reason_args);
    if (PyTuple_GET_SIZE(fields) != FLD_COUNT || PyTuple_GET_SIZE(shapes) != 5 ||
        PyTuple_GET_SIZE(self->reasons) != 2) {
        PyErr_SetString(PyExc_ValueError, "finish: bad fields, shapes or reasons");
        return -1;
    }
    for (int i = 0; i < 5; i++) {
        self->shapes[i] = PyTuple_GET_ITEM(shapes, i);
        Py_INCREF(self->shapes[i]);
    }
    for (int f = 0; f < FLD_COUNT; f++) {
        int32_t *idx;
        Py_ssize_t m;
        if (copy_ints(PyTuple_GET_ITEM(fields, f), &idx, &m) < 0)
            return -1;
        int ok = m == FLD_LEN[f] || (m == 0 && self->parallel &&
                                   (f == FLD_SINT || f == FLD_AXIS1 || f == FLD_BOUNDARY));
        for (Py_ssize_t k = 0; ok && k < m; k++)
            ok = idx[k] >= 0 && idx[k] < self->n_regs;
        for (Py_ssize_t k = 0; k < 48; k++)
            self->field[f][k] = k < m ? idx[k] : -1;
        PyMem_Free(idx);
        if (!ok) {
            PyErr_SetString(PyExc_ValueError, "finish: bad field registers");
            return -1;
        }
    }
    for (Py_ssize_t i = 0; i < PyTuple_GET_SIZE(self->names); i++)
        if (!PyUnicode_Check(PyTuple_GET_ITEM(self->names, i))) {
            PyErr_SetString(PyExc_ValueError, "finish: names must be str");
            return -1;
        }
    return 0;
}

/* Run the program on registers r (inputs in r[0..11]). 0: done; 1: an arithmetic
 * exception (the pure-Python path takes the pose); -1: a Python error. */
#define RUN(expr)                                                                          \
    for (; x < next; x += 4) {                                                             \
        double A = r[x[1]], B = r[x[2]];                                                   \
        (void)B;                                                                           \
        r[x[0]] = (expr);                                                                  \
    }                                                                                      \
    break;

static int
execute(Program *self, double *r)
{
    const int32_t *p = self->code, *end = self->code + self->n_code;
    while (p < end) {
        int32_t op = p[0], n = p[1];
        const int32_t *x = p + 2, *next = op == OP_ATAN2 ? x : x + 4 * n;
        p = next;
        switch (op) {
        case OP_ADD: RUN(A + B)
        case OP_SUB: RUN(A - B)
        case OP_MUL: RUN(A * B)
        case OP_DIV:
            for (; x < next; x += 4) {
                double B = r[x[2]];
                if (B == 0.0) return 1; /* Python: ZeroDivisionError */
                r[x[0]] = r[x[1]] / B;
            }
            break;
        case OP_LT: RUN(A < B)
        case OP_LE: RUN(A <= B)
        case OP_GT: RUN(A > B)
        case OP_GE: RUN(A >= B)
        case OP_EQ: RUN(A == B)
        case OP_NE: RUN(A != B)
        case OP_AND: RUN(A != 0.0 && B != 0.0)
        case OP_OR: RUN(A != 0.0 || B != 0.0)
        case OP_BAND: RUN((double)((long long)A & (long long)B))
        case OP_BOR: RUN((double)((long long)A | (long long)B))
        /* numpy: NaN propagates, on a tie the second operand */
        case OP_MAX: RUN((A > B || A != A) ? A : B)
        case OP_MIN: RUN((A < B || A != A) ? A : B)
        case OP_NEG: RUN(-A)
        case OP_ABS: RUN(fabs(A))
        case OP_SQRT:
            for (; x < next; x += 4) {
                double A = r[x[1]];
                if (A < 0.0) return 1; /* Python: ValueError (math domain error) */
                r[x[0]] = sqrt(A);
            }
            break;
        case OP_ISFINITE: RUN(isfinite(A) ? 1.0 : 0.0)
        case OP_CEIL: RUN(ceil(A))
        case OP_FLOOR: RUN(floor(A))
        case OP_NOT: RUN(A == 0.0)
        case OP_WHERE: RUN(A != 0.0 ? B : r[x[3]])
        case OP_ATAN2: {
            Group *g = &self->groups[n];
            double *y = g->by.buf, *xs = g->bx.buf, *out = g->bo.buf;
            for (Py_ssize_t k = 0; k < g->n; k++) {
                y[k] = r[g->y[k]];
                xs[k] = r[g->x[k]];
            }
            PyObject *res = PyObject_CallFunctionObjArgs(self->arctan2, g->by.obj, g->bx.obj,
                                                         g->bo.obj, NULL);
            if (!res) return -1;
            Py_DECREF(res);
            for (Py_ssize_t k = 0; k < g->n; k++) r[g->dst[k]] = out[k];
            break;
        }
        }
    }
    return 0;
}
#undef RUN

/* The 16 doubles of a (4, 4) float64 buffer, row-major; 0 if obj is not one. */
static int
read_pose(PyObject *obj, double *T)
{
    Py_buffer b;
    if (!PyObject_CheckBuffer(obj))
        return 0;
    if (PyObject_GetBuffer(obj, &b, PyBUF_RECORDS_RO) < 0) {
        PyErr_Clear();
        return 0;
    }
    int ok = b.ndim == 2 && b.shape[0] == 4 && b.shape[1] == 4 && b.itemsize == 8 &&
             b.format && (!strcmp(b.format, "d") || !strcmp(b.format, "<d") ||
                          !strcmp(b.format, "=d"));
    if (ok)
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 4; j++)
                memcpy(&T[4 * i + j], (char *)b.buf + i * b.strides[0] + j * b.strides[1], 8);
    PyBuffer_Release(&b);
    return ok;
}

/* small._clean_pose on T: finite, last row 0 0 0 1, orthonormal to PROJECT_TOL,
 * determinant > 0 (the same expressions, in the same order). */
static int
clean_pose(const Program *self, const double *T)
{
    double s = 0.0;
    for (int i = 0; i < 3; i++) {
        double row = 0.0; /* sum(): 0 + a + b + c + d */
        for (int j = 0; j < 4; j++) row += T[4 * i + j];
        s = i ? s + row : row;
    }
    if (!isfinite(s) || T[12] != 0.0 || T[13] != 0.0 || T[14] != 0.0 || T[15] != 1.0)
        return 0;
    for (int i = 0; i < 3; i++)
        for (int j = i; j < 3; j++) {
            const double *a = T + 4 * i, *b = T + 4 * j;
            double dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
            if (!(fabs(dot - (i == j ? 1.0 : 0.0)) <= self->project_tol))
                return 0;
        }
    const double *a = T, *b = T + 4, *c = T + 8;
    return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
               a[2] * (b[0] * c[1] - b[1] * c[0]) > 0;
}

/* The registers for one run: the program's own, or (while another run uses them) a copy. */
static double *
take_regs(Program *self)
{
    if (!self->busy) {
        self->busy = 1;
        return self->regs;
    }
    return NULL;
}

static void
give_regs(Program *self, double *r)
{
    if (r == self->regs) self->busy = 0;
}

/* run(T) -> the flat results (trace.Compiled.function's tuple), or None on an
 * arithmetic exception or when T is not a (4, 4) float64 array. */
static PyObject *
Program_run(Program *self, PyObject *T_obj)
{
    double T[16];
    if (!read_pose(T_obj, T))
        Py_RETURN_NONE;
    double *r = take_regs(self);
    if (!r)
        Py_RETURN_NONE;
    for (int i = 0; i < 12; i++) r[i] = T[i];
    int rc = execute(self, r);
    if (rc) {
        give_regs(self, r);
        if (rc < 0) return NULL;
        Py_RETURN_NONE;
    }
    PyObject *out = PyTuple_New(self->n_leaves);
    for (Py_ssize_t i = 0; out && i < self->n_leaves; i++) {
        double v = r[self->leaves[i]];
        PyObject *x = self->kinds[i] == 'f' ? PyFloat_FromDouble(v)
                      : self->kinds[i] == 'b' ? PyBool_FromLong(v != 0.0)
                                              : PyLong_FromDouble(v);
        if (!x) {
            Py_CLEAR(out);
            break;
        }
        PyTuple_SET_ITEM(out, i, x);
    }
    give_regs(self, r);
    return out;
}

/* One pose's row, as small._row makes it. */
typedef struct {
    double q[48], t_err[8], r_err[8];
    char valid[8], within[8], reachable, wrist, shoulder, boundary;
    long code[8];
} Row;

/* small._finish_spherical / _finish_parallel on the registers: 0 done, 1 the pose is
 * handed to the slower solver or needs the Python path. */
static int
finish(const Program *self, const double *r, Row *row)
{
    const int32_t(*f)[48] = self->field;
    int valid[8], n_valid = 0;
    double codes[8];
    long n_names = (long)PyTuple_GET_SIZE(self->names);
    for (int k = 0; k < 8; k++) {
        valid[k] = r[f[FLD_OK][k]] != 0.0 && r[f[FLD_TERR][k]] <= self->accept_t &&
                   r[f[FLD_RERR][k]] <= self->accept_r;
        double c = r[f[FLD_CODE][k]];
        if (!(c >= 0.0 && c < (double)n_names && c == floor(c)))
            return 1; /* the Python path says what happens */
        row->code[k] = (long)c;
        if (valid[k]) codes[n_valid++] = c;
    }
    if (r[f[FLD_FALLBACK][0]] != 0.0)
        return 1;
    for (int i = 0; i < n_valid; i++)
        for (int j = i + 1; j < n_valid; j++)
            if (codes[i] == codes[j]) return 1; /* a repeated configuration */
    int wrist = 0, shoulder = 0, boundary = 0;
    if (self->parallel) {
        if (!n_valid) return 1;
    } else {
        double axis1 = r[f[FLD_AXIS1][0]];
        if (axis1 <= self->shoulder_tol) return 1;
        double s[4], m;
        for (int i = 0; i < 4; i++) s[i] = r[f[FLD_SINT][i]];
        m = s[0]; /* Python's min(): the first, replaced by a smaller one */
        for (int i = 1; i < 4; i++)
            if (s[i] < m) m = s[i];
        if (m < self->wrist_tol)
            for (int k = 0; k < 8; k++)
                if (valid[k] && r[f[FLD_WITHIN][k]] == 0.0 && s[k / 2] < self->wrist_tol)
                    return 1;
        int reachable = n_valid > 0;
        if (m <= self->flag_tol)
            for (int k = 0; k < 8; k++)
                if (valid[k] && s[k / 2] <= self->flag_tol) wrist = 1;
        shoulder = axis1 <= self->flag_tol && reachable;
        boundary = r[f[FLD_BOUNDARY][0]] != 0.0 && reachable;
    }
    int n = 0;
    for (int k = 0; k < 8; k++) {
        if (!valid[k]) continue;
        for (int j = 0; j < 6; j++) row->q[6 * n + j] = r[f[FLD_Q][6 * k + j]];
        row->valid[n] = 1;
        row->within[n] = r[f[FLD_WITHIN][k]] != 0.0;
        row->t_err[n] = r[f[FLD_TERR][k]];
        row->r_err[n] = r[f[FLD_RERR][k]];
        row->code[n] = row->code[k]; /* n <= k: not read again */
        n++;
    }
    for (int k = n; k < 8; k++) {
        for (int j = 0; j < 6; j++) row->q[6 * k + j] = self->pad_nan;
        row->valid[k] = row->within[k] = 0;
        row->t_err[k] = row->r_err[k] = self->pad_nan;
        row->code[k] = -1;
    }
    row->reachable = n > 0;
    row->wrist = wrist;
    row->shoulder = shoulder;
    row->boundary = boundary;
    return 0;
}

/* numpy.empty(*args) filled with n bytes from src (ndarray buffers: C-contiguous). */
static PyObject *
filled(Program *self, int shape, const void *src, Py_ssize_t n)
{
    PyObject *a = PyObject_Call(self->empty, self->shapes[shape], NULL);
    if (!a) return NULL;
    Py_buffer b;
    if (PyObject_GetBuffer(a, &b, PyBUF_WRITABLE | PyBUF_C_CONTIGUOUS) < 0) {
        Py_DECREF(a);
        return NULL;
    }
    if (b.len != n) {
        PyBuffer_Release(&b);
        Py_DECREF(a);
        PyErr_SetString(PyExc_ValueError, "unexpected array size");
        return NULL;
    }
    memcpy(b.buf, src, n);
    PyBuffer_Release(&b);
    return a;
}

/* An object array from numpy.empty(*args) (all None) with its items set to items[i]. */
static PyObject *
objects(Program *self, PyObject *args, PyObject *const *items, Py_ssize_t n)
{
    PyObject *a = PyObject_Call(self->empty, args, NULL);
    if (!a) return NULL;
    Py_buffer b;
    if (PyObject_GetBuffer(a, &b, PyBUF_WRITABLE | PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
        Py_DECREF(a);
        return NULL;
    }
    if (b.len != n * (Py_ssize_t)sizeof(PyObject *) || !b.format || strcmp(b.format, "O")) {
        PyBuffer_Release(&b);
        Py_DECREF(a);
        PyErr_SetString(PyExc_ValueError, "object array expected");
        return NULL;
    }
    PyObject **slot = b.buf;
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *old = slot[i];
        Py_INCREF(items[i]);
        slot[i] = items[i];
        Py_XDECREF(old);
    }
    PyBuffer_Release(&b);
    return a;
}

/* solve(T) -> Solutions of the one pose T ((4, 4) float64), or None: T is not such an
 * array or not clean, an arithmetic exception, a pose handed to the slower solver, or
 * another run under way; the caller then takes the Python path. */
static PyObject *
Program_solve(Program *self, PyObject *T_obj)
{
    double T[16];
    Row row;
    if (!self->make) {
        PyErr_SetString(PyExc_TypeError, "this Program has no finish");
        return NULL;
    }
    if (!read_pose(T_obj, T) || !clean_pose(self, T))
        Py_RETURN_NONE;
    double *r = take_regs(self);
    if (!r)
        Py_RETURN_NONE;
    for (int i = 0; i < 12; i++) r[i] = T[i];
    int rc = execute(self, r);
    if (!rc) rc = finish(self, r, &row);
    give_regs(self, r);
    if (rc) {
        if (rc < 0) return NULL;
        Py_RETURN_NONE;
    }
    PyObject *empty_name = NULL;
    PyObject *names[8];
    for (int k = 0; k < 8; k++) {
        if (row.code[k] < 0) {
            if (!empty_name && !(empty_name = PyUnicode_FromStringAndSize("", 0)))
                return NULL;
            names[k] = empty_name;
        } else {
            names[k] = PyTuple_GET_ITEM(self->names, row.code[k]);
        }
    }
    PyObject *reason = PyTuple_GET_ITEM(self->reasons, row.reachable ? 0 : 1);
    PyObject *a[11] = {NULL};
    a[0] = filled(self, 0, row.q, sizeof row.q);
    a[1] = filled(self, 2, row.valid, 8);
    a[2] = filled(self, 2, row.within, 8);
    a[3] = objects(self, self->shapes[4], names, 8);
    a[4] = filled(self, 1, row.t_err, sizeof row.t_err);
    a[5] = filled(self, 1, row.r_err, sizeof row.r_err);
    a[6] = filled(self, 3, &row.reachable, 1);
    a[7] = objects(self, self->reason_args, &reason, 1);
    a[8] = filled(self, 3, &row.wrist, 1);
    a[9] = filled(self, 3, &row.shoulder, 1);
    a[10] = filled(self, 3, &row.boundary, 1);
    Py_XDECREF(empty_name);
    PyObject *sol = NULL;
    for (int i = 0; i < 11; i++)
        if (!a[i]) goto done;
    PyObject *argv[12];
    for (int i = 0; i < 11; i++) argv[i] = a[i];
    argv[11] = self->method;
    sol = PyObject_Vectorcall(self->make, argv, 12, NULL);
done:
    for (int i = 0; i < 11; i++) Py_XDECREF(a[i]);
    return sol;
}

static PyMethodDef Program_methods[] = {
    {"run", (PyCFunction)Program_run, METH_O,
     "run(T) -> the flat results of the formulas for the (4, 4) float64 pose T, or None."},
    {"solve", (PyCFunction)Program_solve, METH_O,
     "solve(T) -> the Solutions of the (4, 4) float64 pose T, or None (the Python path)."},
    {NULL, NULL, 0, NULL},
};

static PyObject *
Program_size(Program *self, void *closure)
{
    (void)closure;
    return Py_BuildValue("(nn)", self->n_ops, self->n_regs);
}

static PyGetSetDef Program_getset[] = {
    {"size", (getter)Program_size, NULL, "(operations, registers)", NULL},
    {NULL, NULL, NULL, NULL, NULL},
};

static PyTypeObject ProgramType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "ikcheck.solver._kernel.Program",
    .tp_doc = "A traced fast path compiled to operations on doubles (solver/kernel.py).",
    .tp_basicsize = sizeof(Program),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Program_init,
    .tp_dealloc = (destructor)Program_dealloc,
    .tp_methods = Program_methods,
    .tp_getset = Program_getset,
};

/* ------------------------------------------------------------------ general 6R rows
 *
 * The general 6R solver's arithmetic per candidate root (solver/general_rows.py: its
 * numpy functions are the reference, these the same IEEE operations in the same
 * order). Between them the caller takes cos, sin, arctan and arctan2 from numpy. Every
 * sum runs ((0 + t_0) + t_1) + ..., left to right; maximum / minimum follow numpy's
 * rules (NaN propagates); the systems are solved by Gaussian elimination with partial
 * pivoting (the first row of the largest |pivot|, as np.argmax picks it: a NaN first)
 * and back substitution, as model/products.solve. Each row (candidate) on its own: a
 * row's result does not depend on its batch. Arrays come as C-contiguous buffers;
 * shapes are checked against each other, indices against their ranges. */

/* one call's buffers (../_buffers.h) */
typedef Bufs G6rBufs;
#define g6r_release bufs_release
#define g6r_get bufs_get

/* The arguments args as buffers, one kind per character of spec (g6r_get's; 'D' a
 * float64 buffer written to): their pointers and item counts. 0, or -1 with an error
 * set and every buffer released. */
static int
g6r_args(PyObject *args, const char *spec, G6rBufs *s, void **ptr, Py_ssize_t *count)
{
    Py_ssize_t k = (Py_ssize_t)strlen(spec);
    if (k > BUFS_MAX || PyTuple_GET_SIZE(args) != k) {
        PyErr_Format(PyExc_TypeError, "g6r: %zd arguments expected", k);
        return -1;
    }
    for (Py_ssize_t i = 0; i < k; i++) {
        char kind = spec[i] == 'D' ? 'd' : spec[i];
        if (g6r_get(s, PyTuple_GET_ITEM(args, i), kind, spec[i] == 'D', &ptr[i], &count[i]) < 0) {
            g6r_release(s);
            return -1;
        }
    }
    return 0;
}

static PyObject *
g6r_shape_error(G6rBufs *s, const char *what)
{
    g6r_release(s);
    PyErr_Format(PyExc_ValueError, "g6r: %s", what);
    return NULL;
}

/* Whether every one of the k row indices is in [0, n); else a ValueError, released. */
static int
g6r_rows_ok(G6rBufs *s, const int64_t *rows, Py_ssize_t k, Py_ssize_t n, const char *what)
{
    for (Py_ssize_t i = 0; i < k; i++)
        if (rows[i] < 0 || rows[i] >= n) {
            g6r_release(s);
            PyErr_Format(PyExc_ValueError, "g6r: %s: row index out of range", what);
            return 0;
        }
    return 1;
}

/* numpy's maximum(a, b) / minimum(a, b) for a constant b that is not NaN */
static inline double
g6r_max(double a, double b)
{
    return (isnan(a) || a >= b) ? a : b;
}

static inline double
g6r_min(double a, double b)
{
    return (isnan(a) || a <= b) ? a : b;
}

/* A x = b for one n x n system, in place (A row-major, destroyed; x holds b). */
static void
g6r_solve(double *A, double *x, int n)
{
    for (int k = 0; k < n; k++) {
        int p = k;
        double best = fabs(A[k * n + k]);
        if (!isnan(best))
            for (int i = k + 1; i < n; i++) {
                double a = fabs(A[i * n + k]);
                if (isnan(a) || a > best) {
                    p = i;
                    best = a;
                    if (isnan(a))
                        break;
                }
            }
        if (p != k) {
            for (int j = 0; j < n; j++) {
                double t = A[k * n + j];
                A[k * n + j] = A[p * n + j];
                A[p * n + j] = t;
            }
            double t = x[k];
            x[k] = x[p];
            x[p] = t;
        }
        double pivot = A[k * n + k];
        for (int i = k + 1; i < n; i++) {
            double f = A[i * n + k] / pivot;
            for (int j = k; j < n; j++)
                A[i * n + j] = A[i * n + j] - f * A[k * n + j];
            x[i] = x[i] - f * x[k];
        }
    }
    for (int k = n - 1; k >= 0; k--) {
        double acc = x[k];
        for (int j = k + 1; j < n; j++)
            acc = acc - A[k * n + j] * x[j];
        x[k] = acc / A[k * n + k];
    }
}

/* g6r_null(E (3, N, 6, 12), n (M,) int64, z (M,), flipped (M,) uint8, start (12,),
 * out (M, 12)): general_rows._null_vectors. */
static PyObject *
g6r_null(PyObject *mod, PyObject *args)
{
    (void)mod;
    G6rBufs s = {.n = 0};
    void *p[6];
    Py_ssize_t n_[6];
    if (g6r_args(args, "dqdBdD", &s, p, n_) < 0)
        return NULL;
    const double *E = p[0];
    const int64_t *rows = p[1];
    const double *z = p[2];
    const uint8_t *flipped = p[3];
    const double *start = p[4];
    double *out = p[5];
    Py_ssize_t cE = n_[0], cn = n_[1], cz = n_[2], cf = n_[3], cs = n_[4], co = n_[5];
    if (cE % 216 || cz != cn || cf != cn || cs != 12 || co != 12 * cn)
        return g6r_shape_error(&s, "null: shapes");
    Py_ssize_t N = cE / 216;
    if (!g6r_rows_ok(&s, rows, cn, N, "null"))
        return NULL;
    for (Py_ssize_t m = 0; m < cn; m++) {
        const double *E1 = E + (N + rows[m]) * 72;
        const double *Ehi = E + ((flipped[m] ? 0 : 2) * N + rows[m]) * 72;
        const double *Elo = E + ((flipped[m] ? 2 : 0) * N + rows[m]) * 72;
        double zz = z[m], top[72], A[144], x[12], big = 0.0;
        for (int i = 0; i < 72; i++) {
            double t = Ehi[i] * zz + E1[i];
            t = t * zz;
            top[i] = t + Elo[i];
            double a = fabs(top[i]);
            if (!isnan(big) && (isnan(a) || a > big))
                big = a;
        }
        double shift = 1e-13 * big;
        memset(A, 0, sizeof A);
        for (int r = 0; r < 6; r++)
            for (int c = 0; c < 12; c++) {
                A[r * 12 + c] = top[r * 12 + c];
                if (c < 9)
                    A[(6 + r) * 12 + 3 + c] = top[r * 12 + c];
            }
        for (int d = 0; d < 12; d++)
            A[d * 13] = A[d * 13] + shift;
        memcpy(x, start, sizeof x);
        g6r_solve(A, x, 12);
        double ss = 0.0;
        for (int i = 0; i < 12; i++)
            ss = ss + x[i] * x[i];
        double norm = sqrt(ss);
        for (int i = 0; i < 12; i++)
            out[m * 12 + i] = x[i] / norm;
    }
    g6r_release(&s);
    Py_RETURN_NONE;
}

/* g6r_ratios(v (M, 12), out (2, M, 2)): general_rows._ratios. */
static PyObject *
g6r_ratios(PyObject *mod, PyObject *args)
{
    (void)mod;
    G6rBufs s = {.n = 0};
    void *p[2];
    Py_ssize_t n_[2];
    if (g6r_args(args, "dD", &s, p, n_) < 0)
        return NULL;
    const double *v = p[0];
    double *out = p[1];
    Py_ssize_t cv = n_[0], co = n_[1];
    Py_ssize_t M = cv / 12;
    if (cv % 12 || co != 4 * M)
        return g6r_shape_error(&s, "ratios: shapes");
    for (Py_ssize_t m = 0; m < M; m++) {
        const double *V = v + 12 * m; /* V[i][j] = V[3 i + j]: x4^i x5^j */
        for (int col = 0; col < 2; col++) {
            double cross = 0.0, den = 0.0, num = 0.0;
            int rows = col ? 4 : 3, cols = col ? 2 : 3;
            for (int i = 0; i < rows; i++)
                for (int j = 0; j < cols; j++) {
                    double a = col ? V[3 * i + j + 1] : V[3 * (i + 1) + j];
                    double d = V[3 * i + j];
                    cross = cross + a * d;
                    den = den + d * d;
                    num = num + a * a;
                }
            out[2 * m + col] = cross / g6r_max(den, 1e-300);
            out[2 * (M + m) + col] = cross / g6r_max(num, 1e-300);
        }
    }
    g6r_release(&s);
    Py_RETURN_NONE;
}

/* g6r_m12(c (M, 3), s (M, 3), P27 (27, 14), Q0 (N, 14), pinv (N, 4, 14), n (M,) int64,
 * out (M, 4)): general_rows._m12. */
static PyObject *
g6r_m12(PyObject *mod, PyObject *args)
{
    (void)mod;
    G6rBufs s = {.n = 0};
    void *p[7];
    Py_ssize_t n_[7];
    if (g6r_args(args, "dddddqD", &s, p, n_) < 0)
        return NULL;
    const double *c = p[0];
    const double *sn = p[1];
    const double *P27 = p[2];
    const double *Q0 = p[3];
    const double *pinv = p[4];
    const int64_t *rows = p[5];
    double *out = p[6];
    Py_ssize_t cc = n_[0], cs = n_[1], cp = n_[2], cq = n_[3], ci = n_[4], cn = n_[5], co = n_[6];
    Py_ssize_t N = cq / 14;
    if (cc != 3 * cn || cs != cc || cp != 27 * 14 || cq % 14 || ci != 56 * N || co != 4 * cn)
        return g6r_shape_error(&s, "m12: shapes");
    if (!g6r_rows_ok(&s, rows, cn, N, "m12"))
        return NULL;
    for (Py_ssize_t m = 0; m < cn; m++) {
        double t[3][3], m45[9], t3m45[27], rhs[14];
        for (int k = 0; k < 3; k++) {
            t[k][0] = 1.0;
            t[k][1] = c[3 * m + k];
            t[k][2] = sn[3 * m + k];
        }
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++)
                m45[3 * a + b] = t[1][a] * t[2][b];
        for (int a = 0; a < 3; a++)
            for (int j = 0; j < 9; j++)
                t3m45[9 * a + j] = t[0][a] * m45[j];
        const double *q0 = Q0 + 14 * rows[m], *P = pinv + 56 * rows[m];
        for (int e = 0; e < 14; e++) {
            double acc = 0.0;
            for (int k = 0; k < 27; k++)
                acc = acc + t3m45[k] * P27[14 * k + e];
            rhs[e] = acc - q0[e];
        }
        for (int i = 0; i < 4; i++) {
            double acc = 0.0;
            for (int e = 0; e < 14; e++)
                acc = acc + P[14 * i + e] * rhs[e];
            out[4 * m + i] = acc;
        }
    }
    g6r_release(&s);
    Py_RETURN_NONE;
}

/* g6r_th6(c (M, 5), s (M, 5), ca (5,), sa (5,), h0 (N, 3), n (M,) int64, out (2, M)):
 * general_rows._th6_axis. */
static PyObject *
g6r_th6(PyObject *mod, PyObject *args)
{
    (void)mod;
    G6rBufs s = {.n = 0};
    void *p[7];
    Py_ssize_t n_[7];
    if (g6r_args(args, "dddddqD", &s, p, n_) < 0)
        return NULL;
    const double *c = p[0];
    const double *sn = p[1];
    const double *ca = p[2];
    const double *sa = p[3];
    const double *h0 = p[4];
    const int64_t *rows = p[5];
    double *out = p[6];
    Py_ssize_t cc = n_[0], cs = n_[1], cca = n_[2], csa = n_[3], ch = n_[4], cn = n_[5], co = n_[6];
    Py_ssize_t N = ch / 3;
    if (cc != 5 * cn || cs != cc || cca != 5 || csa != 5 || ch % 3 || co != 2 * cn)
        return g6r_shape_error(&s, "th6: shapes");
    if (!g6r_rows_ok(&s, rows, cn, N, "th6"))
        return NULL;
    for (Py_ssize_t m = 0; m < cn; m++) {
        double v0 = h0[3 * rows[m]], v1 = h0[3 * rows[m] + 1], v2 = h0[3 * rows[m] + 2];
        for (int i = 0; i < 5; i++) {
            double ci = c[5 * m + i], si = sn[5 * m + i];
            double n0 = ci * v0 + si * v1, w1 = ci * v1 - si * v0;
            double n1 = ca[i] * w1 + sa[i] * v2, n2 = ca[i] * v2 - sa[i] * w1;
            v0 = n0;
            v1 = n1;
            v2 = n2;
        }
        out[m] = v1;
        out[cn + m] = v0;
    }
    g6r_release(&s);
    Py_RETURN_NONE;
}

/* Rows of g6r_frames run together: each operation of the chain program is one loop
 * over a tile of rows (registers of the tile stay in cache; no branch per row). */
#define G6R_TILE 32

/* g6r_frames(ops (K, 4) int32, consts float64, outs (84, 2) int32, c (6, m), s (6, m),
 * Tc (4, 3, n), rows (m,) int64, G (16, 3, m), R (9, m)): general_rows._frames, the chain
 * program (general_rows.chain_code) run on the rows, the residual to Tc[..., rows]. */
static PyObject *
g6r_frames(PyObject *mod, PyObject *args)
{
    (void)mod;
    G6rBufs s = {.n = 0};
    void *p[10];
    Py_ssize_t n_[10];
    if (g6r_args(args, "ididddqDD", &s, p, n_) < 0)
        return NULL;
    const int32_t *ops = p[0];
    const double *consts = p[1];
    const int32_t *outs = p[2];
    const double *c = p[3];
    const double *sn = p[4];
    const double *Tc = p[5];
    const int64_t *rows = p[6];
    double *G = p[7];
    double *R = p[8];
    Py_ssize_t cops = n_[0], ck = n_[1], couts = n_[2], cc = n_[3], cs = n_[4], ct = n_[5], cn = n_[6], cg = n_[7], cr = n_[8];
    Py_ssize_t m = cn, n = ct / 12, K = cops / 4, nvars = 12 + K;
    if (cops % 4 || couts != 168 || cc != 6 * m || cs != cc || ct % 12 || cg != 48 * m ||
        cr != 9 * m)
        return g6r_shape_error(&s, "frames: shapes");
    if (!g6r_rows_ok(&s, rows, m, n, "frames"))
        return NULL;
    for (Py_ssize_t i = 0; i < K; i++)
        if (ops[4 * i] != 12 + i || ops[4 * i + 1] < 0 || ops[4 * i + 1] >= 12 + i ||
            ops[4 * i + 2] < 0 || ops[4 * i + 2] > 2 || ops[4 * i + 3] < 0 ||
            ops[4 * i + 3] >= nvars + ck || (ops[4 * i + 3] >= 12 + i && ops[4 * i + 3] < nvars))
            return g6r_shape_error(&s, "frames: bad operation");
    for (int i = 0; i < 84; i++)
        if (outs[2 * i] < 0 || outs[2 * i] >= nvars + ck ||
            (outs[2 * i + 1] != 1 && outs[2 * i + 1] != -1))
            return g6r_shape_error(&s, "frames: bad output");
    double *reg = PyMem_Malloc(nvars * G6R_TILE * sizeof(double));
    if (!reg) {
        g6r_release(&s);
        return PyErr_NoMemory();
    }
    /* the entries G keeps: (output, row of G): frames 0-5 z axis and origin, the TCP's 4 columns */
    int keep[48][2];
    for (int f = 0, k = 0; f < 7; f++)
        for (int rr = 0; rr < 3; rr++)
            for (int col = f < 6 ? 2 : 0; col < 4; col++, k++) {
                keep[k][0] = 12 * f + 4 * rr + col;
                keep[k][1] = 3 * (f < 6 ? (col == 2 ? f : 6 + f) : 12 + col) + rr;
            }
    for (Py_ssize_t lo = 0; lo < m; lo += G6R_TILE) {
        int w = (int)(m - lo < G6R_TILE ? m - lo : G6R_TILE);
        for (int k = 0; k < 6; k++)
            for (int j = 0; j < w; j++) {
                reg[k * G6R_TILE + j] = c[k * m + lo + j];
                reg[(6 + k) * G6R_TILE + j] = sn[k * m + lo + j];
            }
        for (Py_ssize_t i = 0; i < K; i++) {
            const int32_t *op = ops + 4 * i;
            double *d = reg + (Py_ssize_t)op[0] * G6R_TILE;
            const double *a = reg + (Py_ssize_t)op[1] * G6R_TILE;
            if (op[3] >= nvars) {
                double b = consts[op[3] - nvars];
                if (op[2] == 0)
                    for (int j = 0; j < w; j++) d[j] = a[j] + b;
                else if (op[2] == 1)
                    for (int j = 0; j < w; j++) d[j] = a[j] - b;
                else
                    for (int j = 0; j < w; j++) d[j] = a[j] * b;
            } else {
                const double *b = reg + (Py_ssize_t)op[3] * G6R_TILE;
                if (op[2] == 0)
                    for (int j = 0; j < w; j++) d[j] = a[j] + b[j];
                else if (op[2] == 1)
                    for (int j = 0; j < w; j++) d[j] = a[j] - b[j];
                else
                    for (int j = 0; j < w; j++) d[j] = a[j] * b[j];
            }
        }
        for (int k = 0; k < 48; k++) {
            int32_t src = outs[2 * keep[k][0]], sign = outs[2 * keep[k][0] + 1];
            double *dst = G + (Py_ssize_t)keep[k][1] * m + lo;
            if (src >= nvars) {
                double v = sign > 0 ? consts[src - nvars] : -consts[src - nvars];
                for (int j = 0; j < w; j++) dst[j] = v;
            } else if (sign > 0) {
                for (int j = 0; j < w; j++) dst[j] = reg[src * G6R_TILE + j];
            } else {
                for (int j = 0; j < w; j++) dst[j] = -reg[src * G6R_TILE + j];
            }
        }
        for (int j = 0; j < w; j++) {
            Py_ssize_t row = lo + j, at = rows[row];
            double F[4][3], T[4][3];
            for (int k = 0; k < 4; k++)
                for (int rr = 0; rr < 3; rr++) {
                    F[k][rr] = G[(3 * (12 + k) + rr) * m + row];
                    T[k][rr] = Tc[(3 * k + rr) * n + at];
                }
            double dR[3][3];
            for (int i = 0; i < 3; i++)
                for (int jj = 0; jj < 3; jj++)
                    dR[i][jj] = T[0][i] * F[0][jj] + T[1][i] * F[1][jj] + T[2][i] * F[2][jj];
            double w0 = 0.5 * (dR[2][1] - dR[1][2]);
            double w1 = 0.5 * (dR[0][2] - dR[2][0]);
            double w2 = 0.5 * (dR[1][0] - dR[0][1]);
            double dp[3];
            for (int i = 0; i < 3; i++) {
                dp[i] = T[3][i] - F[3][i];
                R[i * m + row] = dp[i];
            }
            R[3 * m + row] = w0;
            R[4 * m + row] = w1;
            R[5 * m + row] = w2;
            R[6 * m + row] = sqrt(w0 * w0 + w1 * w1 + w2 * w2);
            R[7 * m + row] = 0.5 * (dR[0][0] + dR[1][1] + dR[2][2] - 1.0);
            R[8 * m + row] = sqrt(dp[0] * dp[0] + dp[1] * dp[1] + dp[2] * dp[2]);
        }
    }
    PyMem_Free(reg);
    g6r_release(&s);
    Py_RETURN_NONE;
}

/* g6r_step(G (16, 3, m), R (9, m), angle (m,), rows (k,) int64, out (k, 6)):
 * general_rows._newton_step of the rows. */
static PyObject *
g6r_step(PyObject *mod, PyObject *args)
{
    (void)mod;
    G6rBufs s = {.n = 0};
    void *p[5];
    Py_ssize_t n_[5];
    if (g6r_args(args, "dddqD", &s, p, n_) < 0)
        return NULL;
    const double *G = p[0];
    const double *R = p[1];
    const double *angle = p[2];
    const int64_t *rows = p[3];
    double *out = p[4];
    Py_ssize_t cg = n_[0], cr = n_[1], ca = n_[2], cn = n_[3], co = n_[4];
    Py_ssize_t m = ca;
    if (cg != 48 * m || cr != 9 * m || co != 6 * cn)
        return g6r_shape_error(&s, "step: shapes");
    if (!g6r_rows_ok(&s, rows, cn, m, "step"))
        return NULL;
    for (Py_ssize_t at = 0; at < cn; at++) {
        Py_ssize_t row = rows[at];
#define GV(g, k) G[(3 * (g) + (k)) * m + row]
        double sin = R[6 * m + row], e[6], A[6][6], JtJ[36], g[6];
        double factor = sin > 1e-12 ? angle[row] / g6r_max(sin, 1e-300) : 1.0;
        for (int k = 0; k < 3; k++) {
            e[k] = R[k * m + row];
            e[3 + k] = R[(3 + k) * m + row] * factor;
        }
        for (int i = 0; i < 6; i++) {
            double z0 = GV(i, 0), z1 = GV(i, 1), z2 = GV(i, 2);
            double r0 = GV(15, 0) - GV(6 + i, 0), r1 = GV(15, 1) - GV(6 + i, 1),
                   r2 = GV(15, 2) - GV(6 + i, 2);
            A[i][0] = z1 * r2 - z2 * r1;
            A[i][1] = z2 * r0 - z0 * r2;
            A[i][2] = z0 * r1 - z1 * r0;
            A[i][3] = z0;
            A[i][4] = z1;
            A[i][5] = z2;
        }
#undef GV
        for (int i = 0; i < 6; i++)
            for (int j = 0; j <= i; j++) { /* a b = b a: the same sum either way */
                double acc = 0.0;
                for (int k = 0; k < 6; k++)
                    acc = acc + A[i][k] * A[j][k];
                JtJ[6 * i + j] = JtJ[6 * j + i] = acc;
            }
        double ss = 0.0;
        for (int k = 0; k < 6; k++)
            ss = ss + e[k] * e[k];
        double lam = g6r_min(sqrt(ss), 1e-1);
        lam = lam * lam + 1e-15;
        for (int i = 0; i < 6; i++) {
            JtJ[7 * i] = JtJ[7 * i] + lam;
            double acc = 0.0;
            for (int k = 0; k < 6; k++)
                acc = acc + A[i][k] * e[k];
            g[i] = acc;
        }
        g6r_solve(JtJ, g, 6);
        for (int i = 0; i < 6; i++)
            out[6 * at + i] = g[i];
    }
    g6r_release(&s);
    Py_RETURN_NONE;
}

/* ------------------------------------------------------------------ eigenvalues
 *
 * The eigenvalues of the general 6R's companion matrices (solver/general_rows.py,
 * KERNEL.eigvals), written for these small dense matrices (16 x 16; 24 x 24 without the
 * deflation): balancing by powers of 2 (exact), Householder reduction to upper
 * Hessenberg form, then implicit double-shift (Francis) QR steps on the unreduced
 * window at the bottom, a subdiagonal entry negligible next to its two diagonal
 * neighbours splitting the window off. Only the window is transformed (the eigenvalues
 * of a block triangular matrix are its diagonal blocks'). A matrix that does not converge
 * in 30 n steps is reported, and the caller takes LAPACK's eigenvalues for it. Not
 * LAPACK's bits (dgeev orders its work differently): the roots agree to rounding, and
 * Newton polishes every candidate on the full FK anyway. */

/* The eigenvalues (wr + i wi) of the n x n matrix A (row-major; destroyed). 1: done; 0: no
 * convergence or a value not finite. */
static int
g6r_eig1(double *A, int n, double *wr, double *wi)
{
#define H(i, j) A[(i) * n + (j)]
    /* balance: scale row i by 1/f and column i by f (f a power of 2) while that makes
     * the off-diagonal norms of row and column i much closer */
    for (int sweep = 0, again = 1; again && sweep < 64; sweep++) {
        again = 0;
        for (int i = 0; i < n; i++) {
            double c = 0.0, r = 0.0;
            for (int j = 0; j < n; j++)
                if (j != i) {
                    c += fabs(H(j, i));
                    r += fabs(H(i, j));
                }
            if (!(c > 0.0) || !(r > 0.0) || !isfinite(c + r))
                continue;
            double f = 1.0, cf = c; /* cf = c f^2 */
            while (cf < 0.5 * r && f < 0x1p500) {
                f *= 2.0;
                cf *= 4.0;
            }
            while (cf >= 2.0 * r && f > 0x1p-500) {
                f *= 0.5;
                cf *= 0.25;
            }
            if ((cf + r) / f < 0.95 * (c + r)) {
                again = 1;
                for (int j = 0; j < n; j++) {
                    H(i, j) /= f;
                    H(j, i) *= f;
                }
            }
        }
    }
    /* Hessenberg: a reflector per column zeroes its entries below the subdiagonal */
    double v[32];
    for (int k = 0; k < n - 2; k++) {
        double scale = 0.0;
        for (int i = k + 1; i < n; i++)
            scale += fabs(H(i, k));
        if (scale == 0.0)
            continue;
        double ss = 0.0;
        for (int i = k + 1; i < n; i++) {
            v[i] = H(i, k) / scale;
            ss += v[i] * v[i];
        }
        double norm = sqrt(ss), x0 = v[k + 1];
        double beta = x0 >= 0.0 ? -norm : norm;
        v[k + 1] = x0 - beta; /* no cancellation: beta has the other sign */
        double vv = 0.0;
        for (int i = k + 1; i < n; i++)
            vv += v[i] * v[i];
        double tau = 2.0 / vv;
        for (int j = k + 1; j < n; j++) { /* from the left: rows k+1.. */
            double p = 0.0;
            for (int i = k + 1; i < n; i++)
                p += v[i] * H(i, j);
            p *= tau;
            for (int i = k + 1; i < n; i++)
                H(i, j) -= p * v[i];
        }
        for (int i = 0; i < n; i++) { /* from the right: columns k+1.. */
            double p = 0.0;
            for (int j = k + 1; j < n; j++)
                p += H(i, j) * v[j];
            p *= tau;
            for (int j = k + 1; j < n; j++)
                H(i, j) -= p * v[j];
        }
        H(k + 1, k) = beta * scale;
        for (int i = k + 2; i < n; i++)
            H(i, k) = 0.0;
    }
    double norm = 0.0; /* for a window whose diagonal is 0 */
    for (int i = 0; i < n; i++)
        for (int j = i > 0 ? i - 1 : 0; j < n; j++)
            norm += fabs(H(i, j));
    int u = n - 1, its = 0, steps = 0;
    while (u >= 0) {
        int l = u; /* the window l..u: H(l, l-1) negligible */
        for (; l > 0; l--) {
            double s = fabs(H(l - 1, l - 1)) + fabs(H(l, l));
            if (s == 0.0)
                s = norm;
            if (fabs(H(l, l - 1)) <= DBL_EPSILON * s) {
                H(l, l - 1) = 0.0;
                break;
            }
        }
        if (l == u) {
            wr[u] = H(u, u);
            wi[u] = 0.0;
            u -= 1;
            its = 0;
            continue;
        }
        if (l == u - 1) { /* a 2 x 2 block: two real eigenvalues or a conjugate pair */
            double a = H(u - 1, u - 1), b = H(u - 1, u), c = H(u, u - 1), d = H(u, u);
            double p = 0.5 * (a - d), q = p * p + b * c;
            if (q >= 0.0) {
                double z = p + copysign(sqrt(q), p);
                wr[u - 1] = d + z;
                wr[u] = z != 0.0 ? d - (b / z) * c : d + z;
                wi[u - 1] = wi[u] = 0.0;
            } else {
                wr[u - 1] = wr[u] = d + p;
                wi[u - 1] = sqrt(-q);
                wi[u] = -wi[u - 1];
            }
            u -= 2;
            its = 0;
            continue;
        }
        if (steps++ >= 30 * n)
            return 0;
        its++;
        double s, t; /* sum and product of the two shifts */
        if (its % 10 == 0) { /* exceptional shifts: out of a cycle */
            double w = fabs(H(u, u - 1)) + fabs(H(u - 1, u - 2));
            s = 1.5 * w;
            t = w * w;
        } else { /* the eigenvalues of the trailing 2 x 2 */
            double a = H(u - 1, u - 1), b = H(u - 1, u), c = H(u, u - 1), d = H(u, u);
            s = a + d;
            t = a * d - b * c;
        }
        /* the first column of (H - s1)(H - s2) = H^2 - s H + t, then chase the bulge */
        double h00 = H(l, l), h10 = H(l + 1, l);
        double x = h00 * h00 + H(l, l + 1) * h10 - s * h00 + t;
        double y = h10 * (h00 + H(l + 1, l + 1) - s);
        double z = h10 * H(l + 2, l + 1);
        for (int k = l; k < u; k++) {
            int three = k < u - 1;
            if (k > l) {
                x = H(k, k - 1);
                y = H(k + 1, k - 1);
                z = three ? H(k + 2, k - 1) : 0.0;
            }
            double scale = fabs(x) + fabs(y) + fabs(z);
            if (scale == 0.0)
                continue;
            x /= scale;
            y /= scale;
            z /= scale;
            double r = sqrt(x * x + y * y + z * z);
            double beta = x >= 0.0 ? -r : r;
            double v1 = y / (x - beta), v2 = z / (x - beta), tau = (beta - x) / beta;
            for (int j = k > l ? k - 1 : l; j <= u; j++) { /* from the left */
                double p = H(k, j) + v1 * H(k + 1, j);
                if (three)
                    p += v2 * H(k + 2, j);
                p *= tau;
                H(k, j) -= p;
                H(k + 1, j) -= p * v1;
                if (three)
                    H(k + 2, j) -= p * v2;
            }
            int last = k + 3 < u ? k + 3 : u;
            for (int i = l; i <= last; i++) { /* from the right */
                double p = H(i, k) + v1 * H(i, k + 1);
                if (three)
                    p += v2 * H(i, k + 2);
                p *= tau;
                H(i, k) -= p;
                H(i, k + 1) -= p * v1;
                if (three)
                    H(i, k + 2) -= p * v2;
            }
            if (k > l) {
                H(k, k - 1) = beta * scale;
                H(k + 1, k - 1) = 0.0;
                if (three)
                    H(k + 2, k - 1) = 0.0;
            }
        }
    }
    for (int i = 0; i < n; i++)
        if (!isfinite(wr[i]) || !isfinite(wi[i]))
            return 0;
    return 1;
#undef H
}

/* g6r_pencil(Q (N, 14, 9), PW (3, 14, 12), const (3, 12), C (3, N, 12, 12),
 * E (3, N, 6, 12), rank (N,), pinv (N, 4, 14)): general._pencil and the pseudo-inverse
 * rows of general._roots, per pose: Householder QR of Q's 8 non-constant columns (as
 * LAPACK's dgeqr2 / dorg2r, unblocked: the complete 14 x 14 U), R^-1 by back
 * substitution (inf where a diagonal entry is exactly 0, as general._safe_inv), Q's rank
 * ratio 1 / (|R| |R^-1|) (Frobenius; 0 where not finite), the left null space null^T =
 * U[:, 8:]^T, E_k = null^T PW_k - (null^T Q0) const_k, C_k = [E_k; E_k times x4], and
 * rows c2, s2, c1, s1 (0, 1, 2, 5) of R^-1 U[:, :8]^T. Not LAPACK's and BLAS's bits: the
 * same matrices to rounding. */
static PyObject *
g6r_pencil(PyObject *mod, PyObject *args)
{
    (void)mod;
    G6rBufs s = {.n = 0};
    void *p[7];
    Py_ssize_t n_[7];
    if (g6r_args(args, "dddDDDD", &s, p, n_) < 0)
        return NULL;
    const double *Qs = p[0], *PW = p[1], *cst = p[2];
    double *C = p[3], *E = p[4], *rank = p[5], *pinv = p[6];
    Py_ssize_t N = n_[5];
    if (n_[0] != N * 126 || n_[1] != 3 * 168 || n_[2] != 36 || n_[3] != 3 * N * 144 ||
        n_[4] != 3 * N * 72 || n_[6] != N * 56)
        return g6r_shape_error(&s, "pencil: shapes");
    static const int SEL[4] = {0, 1, 2, 5};
    for (Py_ssize_t n = 0; n < N; n++) {
        const double *Q = Qs + n * 126;
        double A[14][8], V[8][14], tau[8], U[14][14];
        for (int i = 0; i < 14; i++)
            for (int j = 0; j < 8; j++)
                A[i][j] = Q[i * 9 + 1 + j];
        for (int k = 0; k < 8; k++) { /* the reflector zeroing A[k+1:, k] */
            double alpha = A[k][k], ss = 0.0;
            for (int i = k + 1; i < 14; i++)
                ss += A[i][k] * A[i][k];
            double xnorm = sqrt(ss);
            for (int i = 0; i < 14; i++)
                V[k][i] = 0.0;
            V[k][k] = 1.0;
            if (xnorm == 0.0) {
                tau[k] = 0.0;
                continue;
            }
            double beta = -copysign(hypot(alpha, xnorm), alpha);
            tau[k] = (beta - alpha) / beta;
            double scale = 1.0 / (alpha - beta);
            for (int i = k + 1; i < 14; i++)
                V[k][i] = A[i][k] * scale;
            A[k][k] = beta;
            for (int i = k + 1; i < 14; i++)
                A[i][k] = 0.0;
            for (int j = k + 1; j < 8; j++) {
                double w = 0.0;
                for (int i = k; i < 14; i++)
                    w += V[k][i] * A[i][j];
                w *= tau[k];
                for (int i = k; i < 14; i++)
                    A[i][j] -= w * V[k][i];
            }
        }
        for (int i = 0; i < 14; i++) /* U = H_0 ... H_7 */
            for (int j = 0; j < 14; j++)
                U[i][j] = i == j ? 1.0 : 0.0;
        for (int k = 7; k >= 0; k--)
            for (int j = 0; j < 14; j++) {
                double w = 0.0;
                for (int i = k; i < 14; i++)
                    w += V[k][i] * U[i][j];
                w *= tau[k];
                for (int i = k; i < 14; i++)
                    U[i][j] -= w * V[k][i];
            }
        double Ri[8][8];
        int singular = 0;
        for (int j = 7; j >= 0 && !singular; j--) { /* R^-1, column by column from the end */
            if (A[j][j] == 0.0) {
                singular = 1;
                break;
            }
            for (int i = 0; i < 8; i++)
                Ri[i][j] = 0.0;
            Ri[j][j] = 1.0 / A[j][j];
            for (int i = j - 1; i >= 0; i--) {
                double acc = 0.0;
                for (int c = i + 1; c <= j; c++)
                    acc += A[i][c] * Ri[c][j];
                Ri[i][j] = -acc / A[i][i];
            }
        }
        double rr = 0.0, ri = 0.0;
        for (int i = 0; i < 8; i++)
            for (int j = 0; j < 8; j++) {
                if (singular)
                    Ri[i][j] = INFINITY;
                rr += A[i][j] * A[i][j];
                ri += Ri[i][j] * Ri[i][j];
            }
        double cond = sqrt(rr) * sqrt(ri);
        rank[n] = isfinite(cond) ? 1.0 / cond : 0.0;
        double c0[6];
        for (int r = 0; r < 6; r++) {
            double acc = 0.0;
            for (int i = 0; i < 14; i++)
                acc += U[i][8 + r] * Q[i * 9];
            c0[r] = acc;
        }
        for (int k = 0; k < 3; k++) {
            double *e = E + (k * N + n) * 72, *c = C + (k * N + n) * 144;
            for (int r = 0; r < 6; r++)
                for (int m = 0; m < 12; m++) {
                    double acc = 0.0;
                    for (int i = 0; i < 14; i++)
                        acc += U[i][8 + r] * PW[k * 168 + i * 12 + m];
                    e[r * 12 + m] = acc - c0[r] * cst[k * 12 + m];
                }
            for (int r = 0; r < 6; r++)
                for (int m = 0; m < 12; m++) {
                    c[r * 12 + m] = e[r * 12 + m];
                    c[(6 + r) * 12 + m] = m < 3 ? 0.0 : e[r * 12 + m - 3];
                }
        }
        for (int a = 0; a < 4; a++)
            for (int i = 0; i < 14; i++) {
                double acc = 0.0;
                for (int c = 0; c < 8; c++)
                    acc += Ri[SEL[a]][c] * U[i][c];
                pinv[(n * 4 + a) * 14 + i] = acc;
            }
    }
    g6r_release(&s);
    Py_RETURN_NONE;
}

/* The inverse of the 12 x 12 matrix A (row-major; destroyed) into X by Gauss-Jordan
 * elimination with partial pivoting; 0 where a pivot is exactly 0 (X is then inf, as
 * general._safe_inv gives an exactly singular matrix). */
static int
g6r_inv12(double *A, double *X)
{
    for (int i = 0; i < 144; i++)
        X[i] = (i % 13 == 0) ? 1.0 : 0.0;
    for (int k = 0; k < 12; k++) {
        int p = k;
        double big = fabs(A[k * 12 + k]);
        for (int i = k + 1; i < 12; i++)
            if (fabs(A[i * 12 + k]) > big) {
                big = fabs(A[i * 12 + k]);
                p = i;
            }
        if (!(big > 0.0)) {
            for (int i = 0; i < 144; i++)
                X[i] = INFINITY;
            return 0;
        }
        if (p != k)
            for (int j = 0; j < 12; j++) {
                double t = A[k * 12 + j];
                A[k * 12 + j] = A[p * 12 + j];
                A[p * 12 + j] = t;
                t = X[k * 12 + j];
                X[k * 12 + j] = X[p * 12 + j];
                X[p * 12 + j] = t;
            }
        double inv = 1.0 / A[k * 12 + k];
        for (int j = 0; j < 12; j++) {
            A[k * 12 + j] *= inv;
            X[k * 12 + j] *= inv;
        }
        for (int i = 0; i < 12; i++) {
            double f = A[i * 12 + k];
            if (i == k || f == 0.0)
                continue;
            for (int j = 0; j < 12; j++) {
                A[i * 12 + j] -= f * A[k * 12 + j];
                X[i * 12 + j] -= f * X[k * 12 + j];
            }
        }
    }
    return 1;
}

/* The Frobenius norm of the n doubles of A. */
static double
g6r_fro(const double *A, int n)
{
    double ss = 0.0;
    for (int i = 0; i < n; i++)
        ss += A[i] * A[i];
    return sqrt(ss);
}

/* The inverse of C (12 x 12) into X and its Frobenius condition estimate (inf where
 * singular or not finite), as general._safe_inv and general._cond. */
static double
g6r_inv_cond(const double *C, double *X)
{
    double A[144];
    memcpy(A, C, sizeof A);
    g6r_inv12(A, X);
    double c = g6r_fro(C, 144) * g6r_fro(X, 144);
    return isfinite(c) ? c : INFINITY;
}

/* g6r_companion(C (3, N, 12, 12), deflate (2, 24, 16), cond_pick (1,), K (N, 16, 16),
 * flipped (N,) uint8, cond (N,)): general._companion with the deflation, per pose: C2
 * inverted (Gauss-Jordan), C0 instead where C2's condition estimate is above cond_pick
 * and C0's is lower (the reversed polynomial), then K = Za^T Zb - Zb^T L^-1 (low Za +
 * C1 Zb) with Zp = [Za; Zb] = deflate[flipped]. Not numpy's bits (LAPACK's inverse, BLAS
 * products): the same roots to rounding. */
static PyObject *
g6r_companion(PyObject *mod, PyObject *args)
{
    (void)mod;
    G6rBufs s = {.n = 0};
    void *p[6];
    Py_ssize_t n_[6];
    if (g6r_args(args, "dddDBD", &s, p, n_) < 0)
        return NULL;
    const double *C = p[0], *Z = p[1], pick = n_[2] == 1 ? *(const double *)p[2] : 0.0;
    double *K = p[3], *cond = p[5];
    uint8_t *flipped = p[4];
    Py_ssize_t N = n_[5];
    if (n_[0] != 3 * N * 144 || n_[1] != 2 * 24 * 16 || n_[2] != 1 || n_[3] != N * 256 ||
        n_[4] != N)
        return g6r_shape_error(&s, "companion: shapes");
    double ZZ[2][256]; /* Za^T Zb of each side */
    for (int side = 0; side < 2; side++)
        for (int i = 0; i < 16; i++)
            for (int j = 0; j < 16; j++) {
                double acc = 0.0;
                for (int r = 0; r < 12; r++)
                    acc += Z[side * 384 + r * 16 + i] * Z[side * 384 + (12 + r) * 16 + j];
                ZZ[side][i * 16 + j] = acc;
            }
    for (Py_ssize_t n = 0; n < N; n++) {
        const double *C0 = C + n * 144, *C1 = C + (N + n) * 144, *C2 = C + (2 * N + n) * 144;
        double X[144], X0[144], G[192], Y[192];
        const double *low = C0, *Li = X;
        double c = g6r_inv_cond(C2, X);
        int flip = 0;
        if (c > pick) {
            double c0 = g6r_inv_cond(C0, X0);
            if (c0 < c) {
                flip = 1;
                c = c0;
                low = C2;
                Li = X0;
            }
        }
        flipped[n] = (uint8_t)flip;
        cond[n] = c;
        const double *Za = Z + flip * 384, *Zb = Za + 12 * 16;
        for (int i = 0; i < 12; i++) { /* G = low Za + C1 Zb */
            double *g = G + i * 16;
            for (int j = 0; j < 16; j++)
                g[j] = 0.0;
            for (int r = 0; r < 12; r++) {
                double a = low[i * 12 + r], b = C1[i * 12 + r];
                for (int j = 0; j < 16; j++)
                    g[j] += a * Za[r * 16 + j] + b * Zb[r * 16 + j];
            }
        }
        for (int i = 0; i < 12; i++) { /* Y = L^-1 G */
            double *y = Y + i * 16;
            for (int j = 0; j < 16; j++)
                y[j] = 0.0;
            for (int r = 0; r < 12; r++) {
                double a = Li[i * 12 + r];
                for (int j = 0; j < 16; j++)
                    y[j] += a * G[r * 16 + j];
            }
        }
        double *k = K + n * 256;
        memcpy(k, ZZ[flip], sizeof ZZ[0]);
        for (int r = 0; r < 12; r++) /* K -= Zb^T Y */
            for (int i = 0; i < 16; i++) {
                double a = Zb[r * 16 + i];
                for (int j = 0; j < 16; j++)
                    k[i * 16 + j] -= a * Y[r * 16 + j];
            }
    }
    g6r_release(&s);
    Py_RETURN_NONE;
}

/* g6r_eigvals(K (N, n, n), wr (N, n), wi (N, n), ok (N,) uint8): g6r_eig1 of each matrix;
 * ok[i] = 0 where it did not converge. */
static PyObject *
g6r_eigvals(PyObject *mod, PyObject *args)
{
    (void)mod;
    G6rBufs s = {.n = 0};
    void *p[4];
    Py_ssize_t n_[4];
    if (g6r_args(args, "dDDB", &s, p, n_) < 0)
        return NULL;
    const double *K = p[0];
    double *wr = p[1], *wi = p[2];
    uint8_t *ok = p[3];
    Py_ssize_t N = n_[3], n = N ? n_[1] / N : 0;
    if (n_[1] != N * n || n_[2] != n_[1] || n_[0] != n_[1] * n || n > 32)
        return g6r_shape_error(&s, "eigvals: shapes");
    double A[32 * 32];
    for (Py_ssize_t i = 0; i < N; i++) {
        memcpy(A, K + i * n * n, n * n * sizeof(double));
        ok[i] = (uint8_t)g6r_eig1(A, (int)n, wr + i * n, wi + i * n);
    }
    g6r_release(&s);
    Py_RETURN_NONE;
}

static PyMethodDef kernel_functions[] = {
    {"g6r_null", g6r_null, METH_VARARGS, "general_rows._null_vectors in C."},
    {"g6r_ratios", g6r_ratios, METH_VARARGS, "general_rows._ratios in C."},
    {"g6r_m12", g6r_m12, METH_VARARGS, "general_rows._m12 in C."},
    {"g6r_th6", g6r_th6, METH_VARARGS, "general_rows._th6_axis in C."},
    {"g6r_frames", g6r_frames, METH_VARARGS, "general_rows._frames in C."},
    {"g6r_step", g6r_step, METH_VARARGS, "general_rows._newton_step in C."},
    {"g6r_pencil", g6r_pencil, METH_VARARGS, "general._pencil in C."},
    {"g6r_companion", g6r_companion, METH_VARARGS, "general._companion with the deflation in C."},
    {"g6r_eigvals", g6r_eigvals, METH_VARARGS, "Eigenvalues of small real matrices (KERNEL.eigvals)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef kernel_module = {
    PyModuleDef_HEAD_INIT, "_kernel",
    "The optional compiled kernel of ikcheck's small-batch path (solver/kernel.py) and of"
    " the general 6R solver's rows (solver/general_rows.py).", -1,
    kernel_functions,
};

PyMODINIT_FUNC
PyInit__kernel(void)
{
    if (PyType_Ready(&ProgramType) < 0)
        return NULL;
    PyObject *m = PyModule_Create(&kernel_module);
    if (!m)
        return NULL;
    Py_INCREF(&ProgramType);
    if (PyModule_AddObject(m, "Program", (PyObject *)&ProgramType) < 0) {
        Py_DECREF(&ProgramType);
        Py_DECREF(m);
        return NULL;
    }
    if (PyModule_AddIntConstant(m, "OP_COUNT", OP_COUNT) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
