/*
 * Compiled hot path of powercube-snac: the SNAC control law of eq. (13) in one
 * call, and the per-step joint-limit helpers every joint-limit method shares
 * (Zghal's gradient, the growth rule of eq. 16, the limit safeguard), the
 * input check and the overshoot guard; the rpc critic's law (a Chebyshev
 * polynomial in J R^-1 J^T, kernels/numpy_rpc.py); the module table of the whole kernel.
 *
 * The laws take a task of dimension m: 3 for the tip position (the paper's
 * task), up to 6 for the pose (_snac.h says how the files share the work).
 * Each function mirrors, operation for operation, its pure-numpy twin in
 * kernels/numpy_.py; for m = 3 the arithmetic is, operation for operation,
 * the 3-D kernel's that the paper's position figures were measured with.
 */
#include "_snac.h"

/* Offsets into the critic's parameter vector (FuzzyCritic._kernel_params). */
enum { P_LOWER = 0, P_INV_SPACING = 3, P_TOP = 6, P_EXPONENT = 9, P_SIZE = 12 };

/*
 * The task dimension m of the critic's regrouped weights `cells`: a
 * C-contiguous float64 array of shape (n, 8, m * m), 3 <= m <= MAX_TASK (the
 * firing reads the tip position, the first 3 entries of x). 0 with ValueError
 * set otherwise.
 */
static int
cells_dimension(PyObject *obj)
{
    if (PyArray_Check(obj)) {
        PyArrayObject *a = (PyArrayObject *)obj;
        if (PyArray_TYPE(a) == NPY_DOUBLE && PyArray_NDIM(a) == 3 && PyArray_IS_C_CONTIGUOUS(a) &&
            PyArray_ISALIGNED(a) && !PyArray_ISBYTESWAPPED(a) && PyArray_DIM(a, 1) == 8) {
            for (int m = 3; m <= MAX_TASK; ++m) {
                if (PyArray_DIM(a, 2) == m * m) {
                    return m;
                }
            }
        }
    }
    PyErr_SetString(PyExc_ValueError,
                    "cells must be a C-contiguous float64 array of shape (n, 8, m * m), 3 <= m <= 6: "
                    "(n, 8, 9) for the position task, (n, 8, 36) for the pose");
    return 0;
}

/*
 * dq[k] = (sum_i lam_i J_ik) * R_k if `inverse`, else / R_k, the sum in row
 * order. Called with a constant m, so that the row sum unrolls; on
 * Pinocchio's layout (contiguous rows) the column loop vectorises.
 */
static inline void
weighted_transpose(const int m, PyArrayObject *J, const double *lam, PyArrayObject *R, int inverse,
                   double *restrict dq)
{
    npy_intp nq = PyArray_DIM(J, 1);
    if (PyArray_STRIDES(J)[1] == sizeof(double) && PyArray_STRIDES(R)[0] == sizeof(double)) {
        const double *rows[MAX_TASK];
        for (int i = 0; i < m; ++i) {
            rows[i] = (const double *)(PyArray_BYTES(J) + i * PyArray_STRIDES(J)[0]);
        }
        const double *restrict r = (const double *)PyArray_DATA(R);
        if (inverse) {
            for (npy_intp k = 0; k < nq; ++k) {
                double s = lam[0] * rows[0][k];
                for (int i = 1; i < m; ++i) {
                    s += lam[i] * rows[i][k];
                }
                dq[k] = s * r[k];
            }
        }
        else {
            for (npy_intp k = 0; k < nq; ++k) {
                double s = lam[0] * rows[0][k];
                for (int i = 1; i < m; ++i) {
                    s += lam[i] * rows[i][k];
                }
                dq[k] = s / r[k];
            }
        }
        return;
    }
    for (npy_intp k = 0; k < nq; ++k) {
        double s = lam[0] * AT2(J, 0, k);
        for (int i = 1; i < m; ++i) {
            s += lam[i] * AT2(J, i, k);
        }
        dq[k] = inverse ? s * AT1(R, k) : s / AT1(R, k);
    }
}

/*
 * The 8 normalised rule weights firing at the tip position x[0..2] and the
 * flat index of their cell; -1 with ValueError set on a NaN position or a
 * grid of fewer than 2 centres per axis.
 */
static int
firing_point(const double *p, PyArrayObject *x, double w[8], npy_intp *cell_out, npy_intp *cell_count,
             int *clamped)
{
    double pair[3][2];
    npy_intp cell = 0, count = 1;
    *clamped = 0;
    for (int j = 0; j < 3; ++j) {
        double value = AT1(x, j);
        double top = p[P_TOP + j];
        double t = (value - p[P_LOWER + j]) * p[P_INV_SPACING + j];
        if (t < 0.0) {
            t = 0.0;
            *clamped = 1;
        }
        else if (t > top) {
            t = top;
            *clamped = 1;
        }
        else if (!(t >= 0.0)) { /* NaN: the public boundary refuses it; never index with it */
            PyErr_SetString(PyExc_ValueError, "x must be finite");
            return -1;
        }
        npy_intp cells_j = (npy_intp)top;
        if (cells_j < 1) {
            PyErr_SetString(PyExc_ValueError, "params: the grid needs at least 2 centres per axis");
            return -1;
        }
        npy_intp i = (npy_intp)t;
        if (i > cells_j - 1) {
            i = cells_j - 1;
        }
        double u = t - (double)i;
        /*
         * One exp per axis (derived at normalised_pair in kernels/numpy_.py):
         * with s = a (1 - 2u), far / near = exp(-s), so the normalised pair is
         * (1, exp(-s)) / (1 + exp(-s)); for s < 0 it is written with exp(s) <= 1.
         */
        double a = p[P_EXPONENT + j];
        double s = a * (1.0 - 2.0 * u);
        if (s >= 0.0) {
            double g = exp(-s);
            pair[j][0] = 1.0 / (1.0 + g);
            pair[j][1] = g * pair[j][0];
        }
        else {
            double g = exp(s);
            pair[j][1] = 1.0 / (1.0 + g);
            pair[j][0] = g * pair[j][1];
        }
        cell = cell * cells_j + i;
        count *= cells_j;
    }
    for (int r = 0; r < 8; ++r) {
        w[r] = pair[0][r >> 2] * pair[1][(r >> 1) & 1] * pair[2][r & 1];
    }
    *cell_out = cell;
    *cell_count = count;
    return 0;
}

/*
 * snac_law(params, cells, x, x_d, J, R, inverse) -> (dtheta, clamped)
 *
 * lambda_hat = sum_r w_r (K W_r) e over the 8 firing rules (eq. 12, the cells
 * hold K W already, m x m flattened), dtheta = (J^T lambda_hat) / R (eq. 13),
 * or (J^T lambda_hat) * R when `inverse` is true (R then holds R^-1: a constant
 * R is inverted once, not every step). m comes from the cells; x and x_d have
 * length m, the tip position first. With J and R both None it returns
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
    const int m = cells_dimension(args[1]);
    if (m == 0) {
        goto done;
    }
    cells = (PyArrayObject *)args[1];
    Py_INCREF(cells);
    x = as_doubles(args[2], 1, "x");
    if (x == NULL || check_length(x, m, "x") < 0) {
        goto done;
    }
    x_d = as_doubles(args[3], 1, "x_d");
    if (x_d == NULL || check_length(x_d, m, "x_d") < 0) {
        goto done;
    }
    npy_intp nq = m;
    if (!costate_only) {
        J = as_doubles(args[4], 2, "J");
        if (J == NULL) {
            goto done;
        }
        if (PyArray_DIM(J, 0) != m) {
            PyErr_Format(PyExc_ValueError, "J must have %d rows, got %zd", m, (Py_ssize_t)PyArray_DIM(J, 0));
            goto done;
        }
        nq = PyArray_DIM(J, 1);
        R = as_doubles(args[5], 1, "R");
        if (R == NULL || check_length(R, nq, "R") < 0) {
            goto done;
        }
    }

    double w[8];
    npy_intp cell, cell_count;
    int clamped;
    if (firing_point((const double *)PyArray_DATA(params), x, w, &cell, &cell_count, &clamped) < 0) {
        goto done;
    }
    if (cell_count != PyArray_DIM(cells, 0)) {
        PyErr_Format(PyExc_ValueError, "cells holds %zd cells, the grid has %zd",
                     (Py_ssize_t)PyArray_DIM(cells, 0), (Py_ssize_t)cell_count);
        goto done;
    }
    const int mm = m * m;
    const double *block = (const double *)PyArray_DATA(cells) + cell * 8 * mm;
    double M[MAX_TASK * MAX_TASK];
    for (int c = 0; c < mm; ++c) {
        double s = 0.0;
        for (int r = 0; r < 8; ++r) {
            s += w[r] * block[mm * r + c];
        }
        M[c] = s;
    }
    double e[MAX_TASK], lam[MAX_TASK];
    for (int j = 0; j < m; ++j) {
        e[j] = AT1(x_d, j) - AT1(x, j);
    }
    for (int i = 0; i < m; ++i) {
        double s = M[m * i] * e[0];
        for (int j = 1; j < m; ++j) {
            s += M[m * i + j] * e[j];
        }
        lam[i] = s;
    }

    PyArrayObject *out = (PyArrayObject *)PyArray_SimpleNew(1, &nq, NPY_DOUBLE);
    if (out == NULL) {
        goto done;
    }
    double *dq = (double *)PyArray_DATA(out);
    if (costate_only) {
        memcpy(dq, lam, (size_t)m * sizeof(double));
    }
    else if (m == 3) {
        weighted_transpose(3, J, lam, R, inverse, dq);
    }
    else if (m == 6) {
        weighted_transpose(6, J, lam, R, inverse, dq);
    }
    else {
        weighted_transpose(m, J, lam, R, inverse, dq);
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
int
snac_table_and_q(PyObject *const *args, PyArrayObject **table, PyArrayObject **q, npy_intp *nq)
{
    *table = as_table(args[0]);
    if (*table == NULL) {
        return -1;
    }
    *nq = PyArray_DIM(*table, 1);
    *q = as_doubles(args[1], 1, "q");
    return *q == NULL || check_length(*q, *nq, "q") < 0 ? -1 : 0;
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
    if (snac_table_and_q(args, &table, &q, &nq) < 0) {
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
    if (snac_table_and_q(args, &table, &q, &nq) < 0) {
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

/*
 * check_vector(value, size) -> value, or None
 *
 * value itself when it is a float64 ndarray of shape (size,) whose entries
 * are finite (by the test validation.as_vector uses: a finite dot product);
 * None otherwise, and the caller's validator converts it or says what is wrong.
 */
static PyObject *
check_vector(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (check_nargs("check_vector", nargs, 2) < 0) {
        return NULL;
    }
    Py_ssize_t size = PyLong_AsSsize_t(args[1]);
    if (size == -1 && PyErr_Occurred()) {
        return NULL;
    }
    PyObject *obj = args[0];
    if (PyArray_CheckExact(obj)) {
        PyArrayObject *a = (PyArrayObject *)obj;
        if (PyArray_TYPE(a) == NPY_DOUBLE && PyArray_NDIM(a) == 1 && PyArray_DIM(a, 0) == size &&
            PyArray_ISALIGNED(a) && !PyArray_ISBYTESWAPPED(a)) {
            double s = 0.0;
            for (Py_ssize_t k = 0; k < size; ++k) {
                double x = AT1(a, k);
                s += x * x;
            }
            if (isfinite(s)) {
                Py_INCREF(obj);
                return obj;
            }
        }
    }
    Py_RETURN_NONE;
}

/*
 * overshoot_guard(x, x_d, J, dq) -> dq itself, a scaled copy, or None
 *
 * With m = J dq and e = x_d - x (task dimension: the length of x, at most
 * MAX_TASK): a = (e . m) / (m . m) minimises the linearised error |e - a m|;
 * the step is scaled by a when 0 < a < 1 (the caller counts an activation when
 * a copy comes back), returned as is when a >= 1, and None comes back when
 * e . m <= 0: the step does not reduce the linearised error at all.
 * Sums run in index order, as numpy's small dot products do.
 */
static PyObject *
overshoot_guard(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (check_nargs("overshoot_guard", nargs, 4) < 0) {
        return NULL;
    }
    PyObject *result = NULL;
    PyArrayObject *x_d = NULL, *J = NULL, *dq = NULL;
    PyArrayObject *x = as_doubles(args[0], 1, "x");
    if (x == NULL) {
        goto done;
    }
    npy_intp m = PyArray_DIM(x, 0);
    if (m < 1 || m > MAX_TASK) {
        PyErr_Format(PyExc_ValueError, "x must have length 1 to %d (the task's dimension), got %zd", MAX_TASK,
                     (Py_ssize_t)m);
        goto done;
    }
    x_d = as_doubles(args[1], 1, "x_d");
    if (x_d == NULL || check_length(x_d, m, "x_d") < 0) {
        goto done;
    }
    J = as_doubles(args[2], 2, "J");
    if (J == NULL || check_length(J, m, "J") < 0) {
        goto done;
    }
    npy_intp nq = PyArray_DIM(J, 1);
    dq = as_doubles(args[3], 1, "dq");
    if (dq == NULL || check_length(dq, nq, "dq") < 0) {
        goto done;
    }
    double moved[MAX_TASK], along = 0.0, length_sq = 0.0;
    for (npy_intp i = 0; i < m; ++i) {
        double s = 0.0;
        for (npy_intp k = 0; k < nq; ++k) {
            s += AT2(J, i, k) * AT1(dq, k);
        }
        moved[i] = s;
    }
    for (npy_intp i = 0; i < m; ++i) {
        along += (AT1(x_d, i) - AT1(x, i)) * moved[i];
    }
    for (npy_intp i = 0; i < m; ++i) {
        length_sq += moved[i] * moved[i];
    }
    if (!(0.0 < along)) { /* not a descent step of the linearised error (or NaN): the caller decides */
        result = Py_None;
        Py_INCREF(result);
        goto done;
    }
    if (!(along < length_sq)) {
        result = args[3];
        Py_INCREF(result);
        goto done;
    }
    result = PyArray_SimpleNew(1, &nq, NPY_DOUBLE);
    if (result != NULL) {
        double *out = (double *)PyArray_DATA((PyArrayObject *)result);
        double scale = along / length_sq;
        for (npy_intp k = 0; k < nq; ++k) {
            out[k] = AT1(dq, k) * scale;
        }
    }
done:
    Py_XDECREF(x);
    Py_XDECREF(x_d);
    Py_XDECREF(J);
    Py_XDECREF(dq);
    return result;
}

/* Offsets into the rpc critic's parameters (kernels/numpy_rpc.py, rpc_params). */
enum { RP_START = 0, RP_SPACING, RP_LAST, RP_EXPONENT, RP_FOUR_OVER_SCALE, RP_SIZE };

/* Largest number of Chebyshev coefficients per zone (critic_rpc.MAX_DEGREE + 1). */
#define RPC_MAX_TERMS 33

/*
 * One rpc step (numpy_rpc.rpc_step): JR = J * ir (scratch, m x nq, row-major),
 * M = JR J^T, lambda = p(M) e with p blended at the Rayleigh quotient of e
 * (zone_blend) and evaluated by Clenshaw's recurrence in 2 M / s - I
 * (rpc_costate), dq = lambda^T JR. -1 with ValueError set when the quotient
 * is NaN (numpy's int() of it raises too).
 */
SPECIALISED int
rpc_step(const int m, PyArrayObject *J, npy_intp nq, const double *ir, const double *e, const double *p,
         PyArrayObject *coefficients, double *restrict JR, double *restrict dq)
{
    for (int i = 0; i < m; ++i) {
        for (npy_intp k = 0; k < nq; ++k) {
            JR[i * nq + k] = AT2(J, i, k) * ir[k];
        }
    }
    double M[MAX_TASK * MAX_TASK], X2[MAX_TASK * MAX_TASK];
    for (int i = 0; i < m; ++i) {
        for (int j = 0; j < m; ++j) {
            double s = 0.0;
            for (npy_intp k = 0; k < nq; ++k) {
                s += JR[i * nq + k] * AT2(J, j, k);
            }
            M[i * m + j] = s;
        }
    }
    double ee = 0.0, eMe = 0.0;
    for (int i = 0; i < m; ++i) {
        double s = 0.0;
        for (int j = 0; j < m; ++j) {
            s += M[i * m + j] * e[j];
        }
        ee += e[i] * e[i];
        eMe += e[i] * s;
    }
    double rho = ee > 0.0 ? eMe / ee : 1.0;
    double t = rho > 0.0 ? (log10(rho) - p[RP_START]) / p[RP_SPACING] : 0.0;
    if (isnan(t)) {
        PyErr_SetString(PyExc_ValueError, "the error's Rayleigh quotient is not a number (non-finite inputs)");
        return -1;
    }
    /* min(max(t, 0.0), last), then the lower zone of the firing pair */
    double last = p[RP_LAST];
    t = 0.0 > t ? 0.0 : t;
    t = last < t ? last : t;
    npy_intp zone = (npy_intp)t, top = (npy_intp)last - 1;
    zone = zone > top ? top : zone;
    double u = t - (double)zone, v = 1.0 - u, a = p[RP_EXPONENT];
    double near = exp(-a * u * u), far = exp(-a * (v * v));
    double total = near + far;
    const npy_intp terms = PyArray_DIM(coefficients, 1);
    double c[RPC_MAX_TERMS];
    for (npy_intp k = 0; k < terms; ++k) {
        c[k] = (near * AT2(coefficients, zone, k) + far * AT2(coefficients, zone + 1, k)) / total;
    }
    for (int i = 0; i < m * m; ++i) {
        X2[i] = M[i] * p[RP_FOUR_OVER_SCALE];
    }
    for (int i = 0; i < m; ++i) {
        X2[i * m + i] -= 2.0;
    }
    /* b_k = (X2 b_{k+1} - b_{k+2}) + c_k e; lambda = (c_0 e + 0.5 X2 b_1) - b_2 */
    double b1[MAX_TASK], b2[MAX_TASK], next[MAX_TASK], lam[MAX_TASK];
    for (int i = 0; i < m; ++i) {
        b1[i] = c[terms - 1] * e[i];
        b2[i] = 0.0;
    }
    for (npy_intp k = terms - 2; k > 0; --k) {
        for (int i = 0; i < m; ++i) {
            double s = 0.0;
            for (int j = 0; j < m; ++j) {
                s += X2[i * m + j] * b1[j];
            }
            next[i] = (s - b2[i]) + c[k] * e[i];
        }
        for (int i = 0; i < m; ++i) {
            b2[i] = b1[i];
            b1[i] = next[i];
        }
    }
    for (int i = 0; i < m; ++i) {
        double s = 0.0;
        for (int j = 0; j < m; ++j) {
            s += X2[i * m + j] * b1[j];
        }
        lam[i] = (c[0] * e[i] + 0.5 * s) - b2[i];
    }
    for (npy_intp k = 0; k < nq; ++k) {
        double s = lam[0] * JR[k];
        for (int i = 1; i < m; ++i) {
            s += lam[i] * JR[i * nq + k];
        }
        dq[k] = s;
    }
    return 0;
}

/* 0 when the rpc critic's params and coefficients (zones = last + 1, 2 to 33 terms) fit; else -1, ValueError. */
static int
check_rpc_critic(PyArrayObject *params, PyArrayObject *coefficients)
{
    if (check_length(params, RP_SIZE, "params") < 0) {
        return -1;
    }
    double last = AT1(params, RP_LAST);
    npy_intp zones = PyArray_DIM(coefficients, 0), terms = PyArray_DIM(coefficients, 1);
    if (!(last >= 1.0 && last == (double)(zones - 1)) || terms < 2 || terms > RPC_MAX_TERMS) {
        PyErr_Format(PyExc_ValueError,
                     "coefficients must have shape (zones, terms) with zones = params[2] + 1 >= 2 and "
                     "2 <= terms <= %d, got (%zd, %zd)", RPC_MAX_TERMS, (Py_ssize_t)zones, (Py_ssize_t)terms);
        return -1;
    }
    return 0;
}

/*
 * rpc_law(params, coefficients, bounds, q, x, x_d, J, R, inverse) -> (dtheta, False)
 *
 * The rpc critic's SNAC step (numpy_rpc.rpc_law): rpc_step with R^-1 (R itself
 * when `inverse`, else 1 / R), then, if a joint at or past `bounds` (2 x nq:
 * lower, upper) steps further out, again with those joints' R^-1 at 0. The
 * False is the step law's `clamped` (the critic has no box to leave).
 */
static PyObject *
rpc_law(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (check_nargs("rpc_law", nargs, 9) < 0) {
        return NULL;
    }
    int inverse = PyObject_IsTrue(args[8]);
    if (inverse < 0) {
        return NULL;
    }
    PyObject *result = NULL;
    PyArrayObject *params = NULL, *coefficients = NULL, *bounds = NULL, *q = NULL, *x = NULL, *x_d = NULL,
                  *J = NULL, *R = NULL;
    double stack[(MAX_TASK + 1) * SMALL_NQ], *scratch = stack;
    params = as_doubles(args[0], 1, "params");
    coefficients = as_doubles(args[1], 2, "coefficients");
    if (params == NULL || coefficients == NULL || check_rpc_critic(params, coefficients) < 0) {
        goto done;
    }
    x = as_doubles(args[4], 1, "x");
    if (x == NULL) {
        goto done;
    }
    const npy_intp m = PyArray_DIM(x, 0);
    if (m < 1 || m > MAX_TASK) {
        PyErr_Format(PyExc_ValueError, "x must have length 1 to %d (the task's dimension), got %zd", MAX_TASK,
                     (Py_ssize_t)m);
        goto done;
    }
    x_d = as_doubles(args[5], 1, "x_d");
    J = as_doubles(args[6], 2, "J");
    if (x_d == NULL || check_length(x_d, m, "x_d") < 0 || J == NULL || check_length(J, m, "J") < 0) {
        goto done;
    }
    const npy_intp nq = PyArray_DIM(J, 1);
    const npy_intp bounds_shape[2] = {2, nq};
    q = as_doubles(args[3], 1, "q");
    R = as_doubles(args[7], 1, "R");
    bounds = as_doubles(args[2], 2, "bounds");
    if (q == NULL || check_length(q, nq, "q") < 0 || R == NULL || check_length(R, nq, "R") < 0 ||
        bounds == NULL || check_shape(bounds, 2, bounds_shape, "bounds", "(2, nq)") < 0) {
        goto done;
    }
    if (nq > SMALL_NQ) {
        scratch = PyMem_Malloc((size_t)((m + 1) * nq) * sizeof(double));
        if (scratch == NULL) {
            PyErr_NoMemory();
            goto done;
        }
    }
    double *ir = scratch, *JR = scratch + nq, e[MAX_TASK];
    for (npy_intp k = 0; k < nq; ++k) {
        ir[k] = inverse ? AT1(R, k) : 1.0 / AT1(R, k);
    }
    for (npy_intp i = 0; i < m; ++i) {
        e[i] = AT1(x_d, i) - AT1(x, i);
    }
    PyArrayObject *out = (PyArrayObject *)PyArray_SimpleNew(1, &nq, NPY_DOUBLE);
    if (out == NULL) {
        goto done;
    }
    double *dq = (double *)PyArray_DATA(out);
    const double *p = (const double *)PyArray_DATA(params);
    int status = BY_TASK_DIM((int)m, rpc_step, J, nq, ir, e, p, coefficients, JR, dq), blocked = 0;
    for (npy_intp k = 0; k < nq && status == 0; ++k) {
        double qk = AT1(q, k);
        if ((qk >= AT2(bounds, 1, k) && dq[k] > 0.0) || (qk <= AT2(bounds, 0, k) && dq[k] < 0.0)) {
            ir[k] = 0.0;
            blocked = 1;
        }
    }
    if (status == 0 && blocked) {
        status = BY_TASK_DIM((int)m, rpc_step, J, nq, ir, e, p, coefficients, JR, dq);
    }
    if (status < 0) {
        Py_DECREF(out);
        goto done;
    }
    result = PyTuple_Pack(2, (PyObject *)out, Py_False);
    Py_DECREF(out);

done:
    if (scratch != stack) {
        PyMem_Free(scratch);
    }
    Py_XDECREF(params);
    Py_XDECREF(coefficients);
    Py_XDECREF(bounds);
    Py_XDECREF(q);
    Py_XDECREF(x);
    Py_XDECREF(x_d);
    Py_XDECREF(J);
    Py_XDECREF(R);
    return result;
}

#define FAST(name, function, doc) {name, (PyCFunction)(void (*)(void))function, METH_FASTCALL, doc}

static PyMethodDef methods[] = {
    FAST("snac_law", snac_law,
         "snac_law(params, cells, x, x_d, J, R, inverse) -> (dtheta, clamped): eq. (13), critic of eq. (12)."),
    FAST("joint_limit_gradient", joint_limit_gradient, "joint_limit_gradient(table, q) -> dH/dtheta of eq. (14)."),
    FAST("joint_limit_weights", joint_limit_weights,
         "joint_limit_weights(table, q, previous) -> (R, |dH/dtheta|), eq. (16)."),
    FAST("clip_step", clip_step, "clip_step(bounds, fraction, q, dq) -> dq or its clipped copy (LimitSafeguard)."),
    FAST("task_step", snac_task_step,
         "task_step(x, x_d, gain, J, weights, damping_sq, rcond, cholesky) -> D J^T (J D J^T + d^2 I)^+ v."),
    FAST("nullspace_step", snac_nullspace_step,
         "nullspace_step(x, x_d, gain, J, table, q, k0, max_self_motion, rcond, cholesky) -> z + J^+ (v - J z)."),
    FAST("overshoot_guard", overshoot_guard,
         "overshoot_guard(x, x_d, J, dq) -> dq, a copy scaled to the linearised error's minimiser, or None"),
    FAST("check_vector", check_vector,
         "check_vector(value, size) -> value if a finite float64 vector of that length, else None."),
    FAST("check_pose", snac_check_pose,
         "check_pose(value, tolerance) -> value if a float64 4 x 4 rigid transform, else None."),
    FAST("log3", snac_log3_py, "log3(rotation) -> the rotation vector (Pinocchio's log3, same formulas)."),
    FAST("pose_inputs", snac_pose_inputs,
         "pose_inputs(placement, J, target, length, x, x_d) -> None: the pose task's (x, J, x_d) in place."),
    FAST("pose_inputs_batch", snac_pose_inputs_batch,
         "pose_inputs_batch(placements, J, goals, length, X, X_d) -> None: pose_inputs row by row."),
    FAST("pose_inputs_from_data", snac_pose_inputs_from_data,
         "pose_inputs_from_data(joint_jacobians, rotation, translation, columns, target, length, J, x, x_d, row)"
         " -> None: pose_inputs from views of Pinocchio's Data."),
    FAST("costate_batch", snac_costate_batch,
         "costate_batch(params, weights, X, E, gain, zones, memberships, clamped, lam) -> None: eq. (12)."),
    FAST("update_batch", snac_update_batch,
         "update_batch(weights, zones, memberships, E, residual, step, gain) -> None: the critic's update."),
    FAST("rpc_law", rpc_law,
         "rpc_law(params, coefficients, bounds, q, x, x_d, J, R, inverse) -> (dtheta, False): the rpc step."),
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
    snac_pose_init();
    PyObject *m = PyModule_Create(&module);
    /* The largest task dimension the laws solve: the controllers ask it before they pick this kernel. */
    if (m != NULL && PyModule_AddIntConstant(m, "MAX_TASK", MAX_TASK) < 0) {
        Py_CLEAR(m);
    }
    return m;
}
