/*
 * Shared by the translation units of the compiled kernel (_snac.c, the module
 * and the SNAC law; _snac_solve.c, the baselines' solves; _snac_pose.c, the
 * pose task's inputs; _snac_batch.c, training's batched critic work).
 *
 * Every function mirrors, operation for operation, its pure-numpy twin in
 * kernels/numpy_*.py; build with -ffp-contract=off so that no fused
 * multiply-add changes the rounding (the one deliberate fma() is documented
 * where it is used). The arguments are checked here (shapes, dtype, writable
 * outputs), because a wrong shape would otherwise read or write out of bounds.
 * No function keeps state between calls.
 */
#ifndef POWERCUBE_SNAC_KERNEL_H
#define POWERCUBE_SNAC_KERNEL_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <string.h>

#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
/* One numpy C-API table for the whole extension; only _snac.c imports it. */
#define PY_ARRAY_UNIQUE_SYMBOL powercube_snac_kernel_ARRAY_API
#include <numpy/arrayobject.h>

/* Inlined at each call: called with a constant task dimension m, the small loops unroll. */
#if defined(__GNUC__) || defined(__clang__)
#define SPECIALISED static inline __attribute__((always_inline))
#else
#define SPECIALISED static inline
#endif

/* f(m, ...) with a constant m where the position (3) or the pose (6) asks, so its loops unroll. */
#define BY_TASK_DIM(m, f, ...) ((m) == 3 ? f(3, __VA_ARGS__) : (m) == 6 ? f(6, __VA_ARGS__) : f((m), __VA_ARGS__))

/* Largest task dimension m the compiled laws solve (the pose task's 6). */
#define MAX_TASK 6

/* Stack room for the SVD route's N x m work array up to this many joints; heap beyond. */
#define SMALL_NQ 64

#define AT1(a, i) (*(const double *)(PyArray_BYTES(a) + (i) * PyArray_STRIDES(a)[0]))
#define AT2(a, i, j) \
    (*(const double *)(PyArray_BYTES(a) + (i) * PyArray_STRIDES(a)[0] + (j) * PyArray_STRIDES(a)[1]))
#define AT3(a, i, j, k)                                                                          \
    (*(const double *)(PyArray_BYTES(a) + (i) * PyArray_STRIDES(a)[0] + (j) * PyArray_STRIDES(a)[1] + \
                       (k) * PyArray_STRIDES(a)[2]))
/* The same entries, writable (outputs checked by as_output). */
#define OUT1(a, i) (*(double *)(PyArray_BYTES(a) + (i) * PyArray_STRIDES(a)[0]))
#define OUT2(a, i, j) \
    (*(double *)(PyArray_BYTES(a) + (i) * PyArray_STRIDES(a)[0] + (j) * PyArray_STRIDES(a)[1]))

/*
 * A float64 array of `ndim` dimensions, as a new reference: the object itself
 * when it already is one (the hot path: no copy, no conversion), else a
 * converted aligned copy. NULL with an exception set on failure.
 */
static inline PyArrayObject *
as_doubles(PyObject *obj, int ndim, const char *name)
{
    if (PyArray_Check(obj)) {
        PyArrayObject *array = (PyArrayObject *)obj;
        if (PyArray_TYPE(array) == NPY_DOUBLE && PyArray_NDIM(array) == ndim && PyArray_ISALIGNED(array) &&
            !PyArray_ISBYTESWAPPED(array)) {
            Py_INCREF(obj);
            return array;
        }
    }
    PyArrayObject *converted = (PyArrayObject *)PyArray_FROMANY(obj, NPY_DOUBLE, ndim, ndim, NPY_ARRAY_ALIGNED);
    if (converted == NULL) {
        PyErr_Clear();
        PyErr_Format(PyExc_ValueError, "%s must be a %d-D array of floats", name, ndim);
    }
    return converted;
}

/*
 * An output array the kernel writes into (borrowed): an aligned, writable,
 * native-order ndarray of `type` and `ndim` dimensions, never a converted copy
 * (writing into a copy would lose the result silently). NULL with ValueError set.
 */
static inline PyArrayObject *
as_output(PyObject *obj, int type, int ndim, const char *name)
{
    if (PyArray_Check(obj)) {
        PyArrayObject *array = (PyArrayObject *)obj;
        if (PyArray_TYPE(array) == type && PyArray_NDIM(array) == ndim && PyArray_ISALIGNED(array) &&
            PyArray_ISWRITEABLE(array) && !PyArray_ISBYTESWAPPED(array)) {
            return array;
        }
    }
    PyErr_Format(PyExc_ValueError, "%s must be a writable, aligned %d-D %s array (the kernel writes into it)",
                 name, ndim, type == NPY_DOUBLE ? "float64" : type == NPY_INT64 ? "int64" : "bool");
    return NULL;
}

/* An int64 array of `ndim` dimensions (new reference: the object itself when it is one, else converted). */
static inline PyArrayObject *
as_int64(PyObject *obj, int ndim, const char *name)
{
    if (PyArray_Check(obj)) {
        PyArrayObject *array = (PyArrayObject *)obj;
        if (PyArray_TYPE(array) == NPY_INT64 && PyArray_NDIM(array) == ndim && PyArray_ISALIGNED(array) &&
            !PyArray_ISBYTESWAPPED(array)) {
            Py_INCREF(obj);
            return array;
        }
    }
    PyArrayObject *a = (PyArrayObject *)PyArray_FROMANY(obj, NPY_INT64, ndim, ndim, NPY_ARRAY_ALIGNED);
    if (a == NULL) {
        PyErr_Clear();
        PyErr_Format(PyExc_ValueError, "%s must be a %d-D array of integers", name, ndim);
    }
    return a;
}

static inline int
check_length(PyArrayObject *a, npy_intp n, const char *name)
{
    if (PyArray_DIM(a, 0) != n) {
        PyErr_Format(PyExc_ValueError, "%s must have length %zd, got %zd", name, (Py_ssize_t)n,
                     (Py_ssize_t)PyArray_DIM(a, 0));
        return -1;
    }
    return 0;
}

/* 0 when `a` has the shape dims[0..ndim), else -1 with ValueError set. */
static inline int
check_shape(PyArrayObject *a, int ndim, const npy_intp *dims, const char *name, const char *shape)
{
    for (int i = 0; i < ndim; ++i) {
        if (PyArray_DIM(a, i) != dims[i]) {
            PyErr_Format(PyExc_ValueError, "%s must have shape %s", name, shape);
            return -1;
        }
    }
    return 0;
}

static inline int
check_nargs(const char *function, Py_ssize_t nargs, Py_ssize_t expected)
{
    if (nargs != expected) {
        PyErr_Format(PyExc_TypeError, "%s takes %zd arguments, got %zd", function, expected, nargs);
        return -1;
    }
    return 0;
}

/* A Python number as a double; -1 with an exception set on failure. */
static inline int
as_double(PyObject *obj, double *out)
{
    *out = PyFloat_AsDouble(obj);
    return *out == -1.0 && PyErr_Occurred() ? -1 : 0;
}

/* Rows of the joint-limit table (JointLimitCost._kernel_table). */
enum { T_LOWER = 0, T_UPPER, T_QUARTER_SPAN_SQ, T_MID_SUM, T_INNER_LOWER, T_INNER_UPPER, T_ROWS };

/* dH/dtheta_k of Zghal's criterion (eq. 14), joint k taken just inside its limits. */
static inline double
gradient_at(PyArrayObject *table, double q, npy_intp k)
{
    double lo = AT2(table, T_INNER_LOWER, k), hi = AT2(table, T_INNER_UPPER, k);
    /* np.clip(q, lo, hi) == minimum(maximum(q, lo), hi) */
    q = q < lo ? lo : q;
    q = q > hi ? hi : q;
    double product = (AT2(table, T_UPPER, k) - q) * (q - AT2(table, T_LOWER, k));
    return AT2(table, T_QUARTER_SPAN_SQ, k) * (2.0 * q - AT2(table, T_MID_SUM, k)) / (product * product);
}

/* _snac.c: args[0] as the joint-limit table and args[1] as q of its length (new references). */
int snac_table_and_q(PyObject *const *args, PyArrayObject **table, PyArrayObject **q, npy_intp *nq);

/* _snac_pose.c: Pinocchio's log3 of the 3 x 3 matrix R (row-major), into w. */
void snac_log3(const double R[3][3], double w[3]);
/* _snac_pose.c: the constants log3 needs (called once by the module init). */
void snac_pose_init(void);

/* The kernel's entry points (METH_FASTCALL), by translation unit. */
PyObject *snac_task_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs);
PyObject *snac_nullspace_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs);
PyObject *snac_check_pose(PyObject *self, PyObject *const *args, Py_ssize_t nargs);
PyObject *snac_log3_py(PyObject *self, PyObject *const *args, Py_ssize_t nargs);
PyObject *snac_pose_inputs(PyObject *self, PyObject *const *args, Py_ssize_t nargs);
PyObject *snac_pose_inputs_batch(PyObject *self, PyObject *const *args, Py_ssize_t nargs);
PyObject *snac_pose_inputs_from_data(PyObject *self, PyObject *const *args, Py_ssize_t nargs);
PyObject *snac_costate_batch(PyObject *self, PyObject *const *args, Py_ssize_t nargs);
PyObject *snac_update_batch(PyObject *self, PyObject *const *args, Py_ssize_t nargs);

#endif
