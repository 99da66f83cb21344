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

static struct PyModuleDef kernel_module = {
    PyModuleDef_HEAD_INIT, "_kernel",
    "The optional compiled kernel of ikcheck's small-batch path (solver/kernel.py).", -1,
    NULL,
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
