/* Buffers of numpy arrays for ikcheck's optional C extensions (solver/_kernel.c,
 * model/_fk.c): a set of C-contiguous buffers taken from Python objects, checked for
 * their kind, and released together. Included by each extension (static functions). */
#ifndef IKCHECK_BUFFERS_H
#define IKCHECK_BUFFERS_H

#include <Python.h>
#include <string.h>

#define BUFS_MAX 10

typedef struct {
    Py_buffer b[BUFS_MAX];
    int n;
} Bufs;

static void
bufs_release(Bufs *s)
{
    for (int i = 0; i < s->n; i++)
        PyBuffer_Release(&s->b[i]);
    s->n = 0;
}

/* The C-contiguous buffer of obj: kind 'd' float64, 'q' int64, 'i' int32, 'B' uint8 (or
 * bool); its pointer and item count. 0, or -1 with an error set (the buffers taken so far
 * stay in s: the caller releases them). */
static int
bufs_get(Bufs *s, PyObject *obj, char kind, int writable, void **ptr, Py_ssize_t *count)
{
    if (s->n >= BUFS_MAX) {
        PyErr_SetString(PyExc_ValueError, "too many buffers");
        return -1;
    }
    Py_buffer *b = &s->b[s->n];
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, b, flags) < 0)
        return -1;
    s->n++;
    const char *f = b->format ? b->format : "B";
    if (*f == '<' || *f == '=' || *f == '@')
        f++;
    int ok;
    switch (kind) {
    case 'd': ok = !strcmp(f, "d"); break;
    case 'q': ok = b->itemsize == 8 && (!strcmp(f, "q") || !strcmp(f, "l")); break;
    case 'i': ok = b->itemsize == 4 && (!strcmp(f, "i") || !strcmp(f, "l")); break;
    default: ok = b->itemsize == 1 && (!strcmp(f, "B") || !strcmp(f, "?")); break;
    }
    if (!ok) {
        PyErr_Format(PyExc_ValueError, "buffer of kind %c expected, got format %s", kind, f);
        return -1;
    }
    *ptr = b->buf;
    *count = b->len / b->itemsize;
    return 0;
}

#endif
