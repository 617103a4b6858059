/*
 * Compiled hot path of powercube-snac: the SNAC control law of eq. (13) in one
 * call, and the per-step joint-limit helpers every joint-limit method shares
 * (Zghal's gradient, the growth rule of eq. 16, the limit safeguard).
 *
 * Each function mirrors, operation for operation, its pure-numpy twin in
 * kernels/numpy_.py; build with -ffp-contract=off so that no fused
 * multiply-add changes the rounding. The arguments are checked here (shapes,
 * dtype), because a wrong shape would otherwise read out of bounds.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>

#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

/* Offsets into the critic's parameter vector (FuzzyCritic._kernel_params). */
enum { P_LOWER = 0, P_INV_SPACING = 3, P_TOP = 6, P_EXPONENT = 9, P_SIZE = 12 };

/*
 * A float64 array of `ndim` dimensions, as a new reference: the object itself
 * when it already is one (the hot path: no copy, no conversion), else a
 * converted aligned copy. NULL with an exception set on failure.
 */
static PyArrayObject *
as_doubles(PyObject *obj, int ndim, const char *name)
{
    if (PyArray_Check(obj)) {
        PyArrayObject *array = (PyArrayObject *)obj;
        if (PyArray_TYPE(array) == NPY_DOUBLE && PyArray_NDIM(array) == ndim &&
            PyArray_ISALIGNED(array) && !PyArray_ISBYTESWAPPED(array)) {
            Py_INCREF(obj);
            return array;
        }
    }
    PyArrayObject *converted =
        (PyArrayObject *)PyArray_FROMANY(obj, NPY_DOUBLE, ndim, ndim, NPY_ARRAY_ALIGNED);
    if (converted == NULL) {
        PyErr_Clear();
        PyErr_Format(PyExc_ValueError, "%s must be a %d-D array of floats", name, ndim);
    }
    return converted;
}

#define AT1(a, i) (*(const double *)(PyArray_BYTES(a) + (i) * PyArray_STRIDES(a)[0]))
#define AT2(a, i, j) \
    (*(const double *)(PyArray_BYTES(a) + (i) * PyArray_STRIDES(a)[0] + (j) * PyArray_STRIDES(a)[1]))

static int
check_length(PyArrayObject *a, npy_intp n, const char *name)
{
    if (PyArray_DIM(a, 0) != n) {
        PyErr_Format(PyExc_ValueError, "%s must have length %zd, got %zd", name, (Py_ssize_t)n,
                     (Py_ssize_t)PyArray_DIM(a, 0));
        return -1;
    }
    return 0;
}

static int
check_nargs(const char *function, Py_ssize_t nargs, Py_ssize_t expected)
{
    if (nargs != expected) {
        PyErr_Format(PyExc_TypeError, "%s takes %zd arguments, got %zd", function, expected, nargs);
        return -1;
    }
    return 0;
}

/*
 * snac_law(params, cells, x, x_d, J, R, inverse) -> (dtheta, clamped)
 *
 * lambda_hat = sum_r w_r (K W_r) e over the 8 firing rules (eq. 12, the cells
 * hold K W already), dtheta = (J^T lambda_hat) / R (eq. 13), or
 * (J^T lambda_hat) * R when `inverse` is true (R then holds R^-1: a constant
 * R is inverted once, not every step). With J and R both None it returns
 * (lambda_hat, clamped) instead.
 */
static PyObject *
snac_law(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (check_nargs("snac_law", nargs, 7) < 0) {
        return NULL;
    }
    int inverse = PyObject_IsTrue(args[6]);
    if (inverse < 0) {
        return NULL;
    }
    PyArrayObject *params = NULL, *cells = NULL, *x = NULL, *x_d = NULL, *J = NULL, *R = NULL;
    PyObject *result = NULL;
    int costate_only = (args[4] == Py_None && args[5] == Py_None);

    params = as_doubles(args[0], 1, "params");
    if (params == NULL || check_length(params, P_SIZE, "params") < 0) {
        goto done;
    }
    if (!PyArray_Check(args[1]) || PyArray_TYPE((PyArrayObject *)args[1]) != NPY_DOUBLE ||
        PyArray_NDIM((PyArrayObject *)args[1]) != 3 ||
        !PyArray_IS_C_CONTIGUOUS((PyArrayObject *)args[1]) ||
        PyArray_DIM((PyArrayObject *)args[1], 1) != 8 || PyArray_DIM((PyArrayObject *)args[1], 2) != 9) {
        PyErr_SetString(PyExc_ValueError, "cells must be a C-contiguous float64 array of shape (n, 8, 9)");
        goto done;
    }
    cells = (PyArrayObject *)args[1];
    Py_INCREF(cells);
    x = as_doubles(args[2], 1, "x");
    if (x == NULL || check_length(x, 3, "x") < 0) {
        goto done;
    }
    x_d = as_doubles(args[3], 1, "x_d");
    if (x_d == NULL || check_length(x_d, 3, "x_d") < 0) {
        goto done;
    }
    npy_intp nq = 3;
    if (!costate_only) {
        J = as_doubles(args[4], 2, "J");
        if (J == NULL) {
            goto done;
        }
        if (PyArray_DIM(J, 0) != 3) {
            PyErr_Format(PyExc_ValueError, "J must have 3 rows, got %zd", (Py_ssize_t)PyArray_DIM(J, 0));
            goto done;
        }
        nq = PyArray_DIM(J, 1);
        R = as_doubles(args[5], 1, "R");
        if (R == NULL || check_length(R, nq, "R") < 0) {
            goto done;
        }
    }

    const double *p = (const double *)PyArray_DATA(params);
    double pair[3][2];
    npy_intp cell = 0, cell_count = 1;
    int clamped = 0;
    for (int j = 0; j < 3; ++j) {
        double value = AT1(x, j);
        double top = p[P_TOP + j];
        double t = (value - p[P_LOWER + j]) * p[P_INV_SPACING + j];
        if (t < 0.0) {
            t = 0.0;
            clamped = 1;
        }
        else if (t > top) {
            t = top;
            clamped = 1;
        }
        else if (!(t >= 0.0)) { /* NaN: the public boundary refuses it; never index with it */
            PyErr_SetString(PyExc_ValueError, "x must be finite");
            goto done;
        }
        npy_intp cells_j = (npy_intp)top;
        if (cells_j < 1) {
            PyErr_SetString(PyExc_ValueError, "params: the grid needs at least 2 centres per axis");
            goto done;
        }
        npy_intp i = (npy_intp)t;
        if (i > cells_j - 1) {
            i = cells_j - 1;
        }
        double u = t - (double)i;
        double a = p[P_EXPONENT + j];
        double near = exp(-a * u * u);
        double far = exp(-a * (1.0 - u) * (1.0 - u));
        double total = near + far;
        pair[j][0] = near / total;
        pair[j][1] = far / total;
        cell = cell * cells_j + i;
        cell_count *= cells_j;
    }
    if (cell_count != PyArray_DIM(cells, 0)) {
        PyErr_Format(PyExc_ValueError, "cells holds %zd cells, the grid has %zd",
                     (Py_ssize_t)PyArray_DIM(cells, 0), (Py_ssize_t)cell_count);
        goto done;
    }

    double w[8];
    for (int r = 0; r < 8; ++r) {
        w[r] = pair[0][r >> 2] * pair[1][(r >> 1) & 1] * pair[2][r & 1];
    }
    const double *block = (const double *)PyArray_DATA(cells) + cell * 72;
    double M[9];
    for (int c = 0; c < 9; ++c) {
        double s = 0.0;
        for (int r = 0; r < 8; ++r) {
            s += w[r] * block[9 * r + c];
        }
        M[c] = s;
    }
    double e[3], lam[3];
    for (int j = 0; j < 3; ++j) {
        e[j] = AT1(x_d, j) - AT1(x, j);
    }
    for (int i = 0; i < 3; ++i) {
        lam[i] = M[3 * i] * e[0] + M[3 * i + 1] * e[1] + M[3 * i + 2] * e[2];
    }

    PyArrayObject *out = (PyArrayObject *)PyArray_SimpleNew(1, &nq, NPY_DOUBLE);
    if (out == NULL) {
        goto done;
    }
    double *dq = (double *)PyArray_DATA(out);
    if (costate_only) {
        dq[0] = lam[0];
        dq[1] = lam[1];
        dq[2] = lam[2];
    }
    else if (PyArray_STRIDES(J)[1] == sizeof(double) && PyArray_STRIDES(R)[0] == sizeof(double)) {
        /* Pinocchio's layout: contiguous rows, a loop the compiler vectorises. */
        npy_intp row = PyArray_STRIDES(J)[0];
        const double *restrict j0 = (const double *)PyArray_BYTES(J);
        const double *restrict j1 = (const double *)(PyArray_BYTES(J) + row);
        const double *restrict j2 = (const double *)(PyArray_BYTES(J) + 2 * row);
        const double *restrict r = (const double *)PyArray_DATA(R);
        double *restrict d = dq;
        double l0 = lam[0], l1 = lam[1], l2 = lam[2];
        if (inverse) {
            for (npy_intp k = 0; k < nq; ++k) {
                d[k] = (l0 * j0[k] + l1 * j1[k] + l2 * j2[k]) * r[k];
            }
        }
        else {
            for (npy_intp k = 0; k < nq; ++k) {
                d[k] = (l0 * j0[k] + l1 * j1[k] + l2 * j2[k]) / r[k];
            }
        }
    }
    else {
        for (npy_intp k = 0; k < nq; ++k) {
            double v = lam[0] * AT2(J, 0, k) + lam[1] * AT2(J, 1, k) + lam[2] * AT2(J, 2, k);
            dq[k] = inverse ? v * AT1(R, k) : v / AT1(R, k);
        }
    }
    result = PyTuple_Pack(2, (PyObject *)out, clamped ? Py_True : Py_False);
    Py_DECREF(out);

done:
    Py_XDECREF(params);
    Py_XDECREF(cells);
    Py_XDECREF(x);
    Py_XDECREF(x_d);
    Py_XDECREF(J);
    Py_XDECREF(R);
    return result;
}

/* Rows of the joint-limit table (JointLimitCost._kernel_table). */
enum { T_LOWER = 0, T_UPPER, T_QUARTER_SPAN_SQ, T_MID_SUM, T_INNER_LOWER, T_INNER_UPPER, T_ROWS };

static PyArrayObject *
as_table(PyObject *obj)
{
    PyArrayObject *table = as_doubles(obj, 2, "table");
    if (table != NULL && PyArray_DIM(table, 0) != T_ROWS) {
        PyErr_Format(PyExc_ValueError, "table must have %d rows, got %zd", T_ROWS,
                     (Py_ssize_t)PyArray_DIM(table, 0));
        Py_DECREF(table);
        return NULL;
    }
    return table;
}

/*
 * args[0] as the joint-limit table and args[1] as q of its length (nq): new
 * references in *table and *q (NULL where not made), -1 with an exception set
 * on failure.
 */
static int
as_table_and_q(PyObject *const *args, PyArrayObject **table, PyArrayObject **q, npy_intp *nq)
{
    *table = as_table(args[0]);
    if (*table == NULL) {
        return -1;
    }
    *nq = PyArray_DIM(*table, 1);
    *q = as_doubles(args[1], 1, "q");
    return *q == NULL || check_length(*q, *nq, "q") < 0 ? -1 : 0;
}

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

/* joint_limit_gradient(table, q) -> dH/dtheta */
static PyObject *
joint_limit_gradient(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (check_nargs("joint_limit_gradient", nargs, 2) < 0) {
        return NULL;
    }
    PyObject *result = NULL;
    PyArrayObject *table = NULL, *q = NULL;
    npy_intp nq;
    if (as_table_and_q(args, &table, &q, &nq) < 0) {
        goto done;
    }
    result = PyArray_SimpleNew(1, &nq, NPY_DOUBLE);
    if (result != NULL) {
        double *g = (double *)PyArray_DATA((PyArrayObject *)result);
        for (npy_intp k = 0; k < nq; ++k) {
            g[k] = gradient_at(table, AT1(q, k), k);
        }
    }
done:
    Py_XDECREF(table);
    Py_XDECREF(q);
    return result;
}

/*
 * joint_limit_weights(table, q, previous) -> (R, magnitude)
 *
 * R_k = 1 + |dH/dtheta_k| unless |dH/dtheta_k| shrank since the previous step
 * (eq. 16); previous is None or NaN before the first step (every joint grows).
 */
static PyObject *
joint_limit_weights(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (check_nargs("joint_limit_weights", nargs, 3) < 0) {
        return NULL;
    }
    PyObject *result = NULL;
    PyArrayObject *table = NULL, *q = NULL, *previous = NULL, *R = NULL, *magnitude = NULL;
    npy_intp nq;
    if (as_table_and_q(args, &table, &q, &nq) < 0) {
        goto done;
    }
    if (args[2] != Py_None) {
        previous = as_doubles(args[2], 1, "previous");
        if (previous == NULL || check_length(previous, nq, "previous") < 0) {
            goto done;
        }
    }
    R = (PyArrayObject *)PyArray_SimpleNew(1, &nq, NPY_DOUBLE);
    magnitude = (PyArrayObject *)PyArray_SimpleNew(1, &nq, NPY_DOUBLE);
    if (R == NULL || magnitude == NULL) {
        goto done;
    }
    double *r = (double *)PyArray_DATA(R), *m = (double *)PyArray_DATA(magnitude);
    for (npy_intp k = 0; k < nq; ++k) {
        m[k] = fabs(gradient_at(table, AT1(q, k), k));
        int growing = previous == NULL || !(m[k] < AT1(previous, k));
        r[k] = growing ? 1.0 + m[k] : 1.0;
    }
    result = PyTuple_Pack(2, (PyObject *)R, (PyObject *)magnitude);
done:
    Py_XDECREF(table);
    Py_XDECREF(q);
    Py_XDECREF(previous);
    Py_XDECREF(R);
    Py_XDECREF(magnitude);
    return result;
}

/* The steps joint k may take from q: [low, high], with low <= 0 <= high. */
static inline void
step_window(PyArrayObject *bounds, double fraction, double q, npy_intp k, double *low, double *high)
{
    double l = fraction * (AT2(bounds, 0, k) - q), h = fraction * (AT2(bounds, 1, k) - q);
    *low = l < 0.0 ? l : 0.0;
    *high = h > 0.0 ? h : 0.0;
}

/*
 * clip_step(bounds, fraction, q, dq) -> dq itself, or a clipped copy
 *
 * The LimitSafeguard: each joint may cover at most `fraction` of its way to
 * a bound (bounds = [lower + margin; upper - margin]); one already outside may
 * only move back in. The caller counts an activation when a copy comes back.
 */
static PyObject *
clip_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (check_nargs("clip_step", nargs, 4) < 0) {
        return NULL;
    }
    PyObject *result = NULL;
    PyArrayObject *q = NULL, *dq = NULL;
    double fraction = PyFloat_AsDouble(args[1]);
    if (fraction == -1.0 && PyErr_Occurred()) {
        return NULL;
    }
    PyArrayObject *bounds = as_doubles(args[0], 2, "bounds");
    if (bounds == NULL) {
        goto done;
    }
    npy_intp nq = PyArray_DIM(bounds, 1);
    if (PyArray_DIM(bounds, 0) != 2) {
        PyErr_SetString(PyExc_ValueError, "bounds must have 2 rows (lower, upper)");
        goto done;
    }
    q = as_doubles(args[2], 1, "q");
    if (q == NULL || check_length(q, nq, "q") < 0) {
        goto done;
    }
    dq = as_doubles(args[3], 1, "dq");
    if (dq == NULL || check_length(dq, nq, "dq") < 0) {
        goto done;
    }
    int inside = 1;
    for (npy_intp k = 0; k < nq && inside; ++k) {
        double low, high, v = AT1(dq, k);
        step_window(bounds, fraction, AT1(q, k), k, &low, &high);
        inside = v >= low && v <= high;
    }
    if (inside) {
        result = args[3];
        Py_INCREF(result);
        goto done;
    }
    result = PyArray_SimpleNew(1, &nq, NPY_DOUBLE);
    if (result != NULL) {
        double *out = (double *)PyArray_DATA((PyArrayObject *)result);
        for (npy_intp k = 0; k < nq; ++k) {
            double low, high, v = AT1(dq, k);
            step_window(bounds, fraction, AT1(q, k), k, &low, &high);
            /* np.clip: minimum(maximum(v, low), high), NaN stays NaN */
            v = v < low ? low : v;
            out[k] = v > high ? high : v;
        }
    }
done:
    Py_XDECREF(bounds);
    Py_XDECREF(q);
    Py_XDECREF(dq);
    return result;
}

static PyMethodDef methods[] = {
    {"snac_law", (PyCFunction)(void (*)(void))snac_law, METH_FASTCALL,
     "snac_law(params, cells, x, x_d, J, R, inverse) -> (dtheta, clamped): eq. (13), critic of eq. (12)."},
    {"joint_limit_gradient", (PyCFunction)(void (*)(void))joint_limit_gradient, METH_FASTCALL,
     "joint_limit_gradient(table, q) -> dH/dtheta of eq. (14)."},
    {"joint_limit_weights", (PyCFunction)(void (*)(void))joint_limit_weights, METH_FASTCALL,
     "joint_limit_weights(table, q, previous) -> (R, |dH/dtheta|), eq. (16)."},
    {"clip_step", (PyCFunction)(void (*)(void))clip_step, METH_FASTCALL,
     "clip_step(bounds, fraction, q, dq) -> dq or its clipped copy (LimitSafeguard)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_snac", "Compiled SNAC hot path (see kernels/numpy_.py for the reference).",
    -1, methods,
};

PyMODINIT_FUNC
PyInit__snac(void)
{
    import_array();
    return PyModule_Create(&module);
}
