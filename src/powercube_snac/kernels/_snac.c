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
#include <string.h>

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

/* ---------------------------------------------------------------------------
 * The baselines' laws (twins of kernels/numpy_pinv.py), for a 3 x N task
 * Jacobian J and joint weights w (D = diag(1 / w); identity without them):
 *   - the SVD route: a one-sided (Hestenes) Jacobi SVD of B = (J D^1/2)^T,
 *     N x 3: rotations of pairs of its columns until they are orthogonal,
 *     B V = [b_0 b_1 b_2] with sigma_i = |b_i|; then
 *     (J D^1/2)^+ v = sum_i b_i (V_i . v) / sigma_i^2, singular values
 *     sigma_i <= rcond * sigma_max dropped as the numpy tier's SVD (LAPACK's
 *     dgesdd) drops them, or sigma_i / (sigma_i^2 + d^2) when damped. Work:
 *     a few sweeps of 3 column pairs, O(N) each; no squared condition number;
 *   - the Cholesky route: the normal equations (J D J^T + d^2 I) y = v by a
 *     3 x 3 Cholesky factorisation, dtheta = D J^T y; where the matrix is not
 *     numerically positive definite (a pivot <= 0) the SVD route answers.
 */

/* Stack room for the SVD route's N x 3 work array up to this many joints; heap beyond. */
#define SMALL_NQ 64

/*
 * out[k] = base[k] + sqrt(D_k) sum_i c_i b_ik (base NULL: 0), from the
 * one-sided Jacobi SVD of B = (J D^1/2)^T held column-major in b (3 columns of nq).
 */
static void
svd_solve(PyArrayObject *J, PyArrayObject *weights, double damping_sq, double rcond, const double v[3],
          double *b, const double *base, double *out)
{
    npy_intp nq = PyArray_DIM(J, 1);
    for (npy_intp k = 0; k < nq; ++k) {
        double scale = weights == NULL ? 1.0 : 1.0 / sqrt(AT1(weights, k));
        for (int i = 0; i < 3; ++i) {
            b[i * nq + k] = AT2(J, i, k) * scale;
        }
    }
    double V[3][3] = {{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, 1.0}};
    static const int P[3] = {0, 0, 1}, Q[3] = {1, 2, 2};
    const double tolerance = (double)nq * 2.220446049250313e-16;
    for (int sweep = 0; sweep < 64; ++sweep) {
        int rotated = 0;
        for (int n = 0; n < 3; ++n) {
            double *bp = b + P[n] * nq, *bq = b + Q[n] * nq;
            double alpha = 0.0, beta = 0.0, gamma = 0.0;
            for (npy_intp k = 0; k < nq; ++k) {
                alpha += bp[k] * bp[k];
                beta += bq[k] * bq[k];
                gamma += bp[k] * bq[k];
            }
            if (!(fabs(gamma) > tolerance * sqrt(alpha * beta))) {
                continue; /* orthogonal to working precision (or a zero column) */
            }
            rotated = 1;
            /* The rotation that makes the pair orthogonal, t = tan of its angle (the smaller root). */
            double zeta = (beta - alpha) / (2.0 * gamma);
            double t = fabs(zeta) > 1e150 ? 0.5 / zeta
                                          : (zeta >= 0.0 ? 1.0 : -1.0) / (fabs(zeta) + sqrt(1.0 + zeta * zeta));
            double c = 1.0 / sqrt(1.0 + t * t), s = c * t;
            for (npy_intp k = 0; k < nq; ++k) {
                double x = bp[k], y = bq[k];
                bp[k] = c * x - s * y;
                bq[k] = s * x + c * y;
            }
            for (int k = 0; k < 3; ++k) {
                double x = V[k][P[n]], y = V[k][Q[n]];
                V[k][P[n]] = c * x - s * y;
                V[k][Q[n]] = s * x + c * y;
            }
        }
        if (!rotated) {
            break;
        }
    }
    double sigma_sq[3], top = 0.0, coefficient[3];
    for (int i = 0; i < 3; ++i) {
        double sum = 0.0;
        for (npy_intp k = 0; k < nq; ++k) {
            sum += b[i * nq + k] * b[i * nq + k];
        }
        sigma_sq[i] = sum;
        top = sum > top ? sum : top;
    }
    double cutoff = rcond * sqrt(top);
    for (int i = 0; i < 3; ++i) {
        double projection = V[0][i] * v[0] + V[1][i] * v[1] + V[2][i] * v[2];
        if (damping_sq != 0.0) {
            coefficient[i] = projection / (sigma_sq[i] + damping_sq);
        }
        else {
            coefficient[i] = sqrt(sigma_sq[i]) > cutoff ? projection / sigma_sq[i] : 0.0;
        }
    }
    for (npy_intp k = 0; k < nq; ++k) {
        double value = coefficient[0] * b[k] + coefficient[1] * b[nq + k] + coefficient[2] * b[2 * nq + k];
        if (weights != NULL) {
            value = value / sqrt(AT1(weights, k));
        }
        out[k] = base == NULL ? value : base[k] + value;
    }
}

/* A = J D J^T + damping_sq I; D from `weights` (NULL: identity). */
static void
normal_matrix(PyArrayObject *J, PyArrayObject *weights, double damping_sq, double A[3][3])
{
    npy_intp nq = PyArray_DIM(J, 1);
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            A[i][j] = 0.0;
        }
    }
    for (npy_intp k = 0; k < nq; ++k) {
        double d = weights == NULL ? 1.0 : 1.0 / AT1(weights, k);
        double c0 = AT2(J, 0, k), c1 = AT2(J, 1, k), c2 = AT2(J, 2, k);
        double s0 = c0 * d, s1 = c1 * d, s2 = c2 * d;
        A[0][0] += s0 * c0;
        A[0][1] += s0 * c1;
        A[0][2] += s0 * c2;
        A[1][1] += s1 * c1;
        A[1][2] += s1 * c2;
        A[2][2] += s2 * c2;
    }
    A[1][0] = A[0][1];
    A[2][0] = A[0][2];
    A[2][1] = A[1][2];
    for (int i = 0; i < 3; ++i) {
        A[i][i] += damping_sq;
    }
}

/* y = A^-1 v by Cholesky; 0, or -1 when a pivot is not positive. */
static int
cholesky_solve(double A[3][3], const double v[3], double y[3])
{
    double l00, l10, l20, l11, l21, l22, pivot;
    if (!(A[0][0] > 0.0)) {
        return -1;
    }
    l00 = sqrt(A[0][0]);
    l10 = A[1][0] / l00;
    l20 = A[2][0] / l00;
    pivot = A[1][1] - l10 * l10;
    if (!(pivot > 0.0)) {
        return -1;
    }
    l11 = sqrt(pivot);
    l21 = (A[2][1] - l20 * l10) / l11;
    pivot = A[2][2] - l20 * l20 - l21 * l21;
    if (!(pivot > 0.0)) {
        return -1;
    }
    l22 = sqrt(pivot);
    double z0 = v[0] / l00;
    double z1 = (v[1] - l10 * z0) / l11;
    double z2 = (v[2] - l20 * z0 - l21 * z1) / l22;
    y[2] = z2 / l22;
    y[1] = (z1 - l21 * y[2]) / l11;
    y[0] = (z0 - l10 * y[1] - l20 * y[2]) / l00;
    return 0;
}

/*
 * out = base + D J^T (J D J^T + damping_sq I)^+ v (base NULL: 0): by Cholesky if
 * asked or damped, else (or where Cholesky fails) by the SVD route. 0, or -1
 * with MemoryError set.
 */
static int
task_solve(PyArrayObject *J, PyArrayObject *weights, double damping_sq, double rcond, int cholesky,
           const double v[3], const double *base, double *out)
{
    npy_intp nq = PyArray_DIM(J, 1);
    if (cholesky || damping_sq != 0.0) {
        double A[3][3], y[3];
        normal_matrix(J, weights, damping_sq, A);
        if (cholesky_solve(A, v, y) == 0) {
            for (npy_intp k = 0; k < nq; ++k) {
                double value = y[0] * AT2(J, 0, k) + y[1] * AT2(J, 1, k) + y[2] * AT2(J, 2, k);
                if (weights != NULL) {
                    value = value / AT1(weights, k);
                }
                out[k] = base == NULL ? value : base[k] + value;
            }
            return 0;
        }
    }
    double small[3 * SMALL_NQ];
    double *b = nq <= SMALL_NQ ? small : (double *)PyMem_Malloc(3 * (size_t)nq * sizeof(double));
    if (b == NULL) {
        PyErr_NoMemory();
        return -1;
    }
    svd_solve(J, weights, damping_sq, rcond, v, b, base, out);
    if (b != small) {
        PyMem_Free(b);
    }
    return 0;
}

/* A Python number as a double; -1 with an exception set on failure. */
static int
as_double(PyObject *obj, double *out)
{
    *out = PyFloat_AsDouble(obj);
    return *out == -1.0 && PyErr_Occurred() ? -1 : 0;
}

/*
 * The task step v = gain * (x_d - x) from args[0..2] (x, x_d, gain) and J
 * (3 x nq, float64) from args[3]; nq in *nq. -1 with an exception set on
 * failure; *J is a new reference (or NULL).
 */
static int
task_and_jacobian(PyObject *const *args, double v[3], PyArrayObject **J, npy_intp *nq)
{
    double gain;
    *J = NULL;
    if (as_double(args[2], &gain) < 0) {
        return -1;
    }
    PyArrayObject *x = as_doubles(args[0], 1, "x");
    if (x == NULL || check_length(x, 3, "x") < 0) {
        Py_XDECREF(x);
        return -1;
    }
    PyArrayObject *x_d = as_doubles(args[1], 1, "x_d");
    if (x_d == NULL || check_length(x_d, 3, "x_d") < 0) {
        Py_DECREF(x);
        Py_XDECREF(x_d);
        return -1;
    }
    for (int i = 0; i < 3; ++i) {
        v[i] = gain * (AT1(x_d, i) - AT1(x, i));
    }
    Py_DECREF(x);
    Py_DECREF(x_d);
    *J = as_doubles(args[3], 2, "J");
    if (*J == NULL) {
        return -1;
    }
    if (PyArray_DIM(*J, 0) != 3 || PyArray_DIM(*J, 1) < 1) {
        PyErr_Format(PyExc_ValueError, "J must have 3 rows and at least 1 column, got shape (%zd, %zd)",
                     (Py_ssize_t)PyArray_DIM(*J, 0), (Py_ssize_t)PyArray_DIM(*J, 1));
        return -1;
    }
    *nq = PyArray_DIM(*J, 1);
    return 0;
}

/* Optional weights (None or a positive vector of length nq): new reference or NULL in *w. */
static int
as_weights(PyObject *obj, npy_intp nq, PyArrayObject **w)
{
    *w = NULL;
    if (obj == Py_None) {
        return 0;
    }
    *w = as_doubles(obj, 1, "weights");
    return *w == NULL || check_length(*w, nq, "weights") < 0 ? -1 : 0;
}

/*
 * task_step(x, x_d, gain, J, weights, damping_sq, rcond, cholesky) -> dtheta
 *
 * dtheta = D J^T (J D J^T + damping_sq I)^+ v for v = gain (x_d - x),
 * D = diag(1 / weights) (None: identity): the minimum-norm (damping_sq = 0),
 * damped least-squares and weighted least-norm laws.
 */
static PyObject *
task_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (check_nargs("task_step", nargs, 8) < 0) {
        return NULL;
    }
    PyObject *result = NULL;
    PyArrayObject *J = NULL, *weights = NULL;
    npy_intp nq;
    double damping_sq, rcond, v[3];
    int cholesky;
    if (as_double(args[5], &damping_sq) < 0 || as_double(args[6], &rcond) < 0 ||
        (cholesky = PyObject_IsTrue(args[7])) < 0) {
        return NULL;
    }
    if (task_and_jacobian(args, v, &J, &nq) < 0 || as_weights(args[4], nq, &weights) < 0) {
        goto done;
    }
    result = PyArray_SimpleNew(1, &nq, NPY_DOUBLE);
    if (result != NULL &&
        task_solve(J, weights, damping_sq, rcond, cholesky, v, NULL, (double *)PyArray_DATA((PyArrayObject *)result)) < 0) {
        Py_CLEAR(result);
    }
done:
    Py_XDECREF(J);
    Py_XDECREF(weights);
    return result;
}

/*
 * nullspace_step(x, x_d, gain, J, table, q, k0, max_self_motion, rcond, cholesky) -> dtheta
 *
 * Liegeois' gradient projection: z = -k0 dH/dtheta (scaled down so that no
 * joint moves more than max_self_motion), dtheta = z + J^+ (v - J z) for
 * v = gain (x_d - x).
 */
static PyObject *
nullspace_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (check_nargs("nullspace_step", nargs, 10) < 0) {
        return NULL;
    }
    PyObject *result = NULL;
    PyArrayObject *table = NULL, *q = NULL, *J = NULL;
    npy_intp nq, nj;
    double k0, limit, rcond, v[3];
    int cholesky;
    if (as_double(args[6], &k0) < 0 || as_double(args[7], &limit) < 0 || as_double(args[8], &rcond) < 0 ||
        (cholesky = PyObject_IsTrue(args[9])) < 0) {
        return NULL;
    }
    if (task_and_jacobian(args, v, &J, &nj) < 0 || as_table_and_q(args + 4, &table, &q, &nq) < 0) {
        goto done;
    }
    if (nj != nq) {
        PyErr_Format(PyExc_ValueError, "J has %zd columns, the table %zd joints", (Py_ssize_t)nj, (Py_ssize_t)nq);
        goto done;
    }
    result = PyArray_SimpleNew(1, &nq, NPY_DOUBLE);
    if (result == NULL) {
        goto done;
    }
    double *z = (double *)PyArray_DATA((PyArrayObject *)result); /* z first, dtheta in place */
    double largest = 0.0;
    for (npy_intp k = 0; k < nq; ++k) {
        z[k] = -k0 * gradient_at(table, AT1(q, k), k);
        largest = fabs(z[k]) > largest ? fabs(z[k]) : largest;
    }
    if (!(largest <= limit)) {
        double scale = limit / largest;
        for (npy_intp k = 0; k < nq; ++k) {
            z[k] = z[k] * scale;
        }
    }
    double r[3];
    for (int i = 0; i < 3; ++i) {
        double Jz = 0.0;
        for (npy_intp k = 0; k < nq; ++k) {
            Jz += AT2(J, i, k) * z[k];
        }
        r[i] = v[i] - Jz;
    }
    if (task_solve(J, NULL, 0.0, rcond, cholesky, r, z, z) < 0) {
        Py_CLEAR(result);
    }
done:
    Py_XDECREF(table);
    Py_XDECREF(q);
    Py_XDECREF(J);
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
 * With m = J dq and e = x_d - x: a = (e . m) / (m . m) minimises the
 * linearised error |e - a m|; the step is scaled by a when 0 < a < 1 (the
 * caller counts an activation when a copy comes back), returned as is when
 * a >= 1, and None comes back when e . m <= 0: the step does not reduce the
 * linearised error at all.
 * Sums run in index order, as numpy's 3-element dot products do.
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
    if (x == NULL || check_length(x, 3, "x") < 0) {
        goto done;
    }
    x_d = as_doubles(args[1], 1, "x_d");
    if (x_d == NULL || check_length(x_d, 3, "x_d") < 0) {
        goto done;
    }
    J = as_doubles(args[2], 2, "J");
    if (J == NULL || check_length(J, 3, "J") < 0) {
        goto done;
    }
    npy_intp nq = PyArray_DIM(J, 1);
    dq = as_doubles(args[3], 1, "dq");
    if (dq == NULL || check_length(dq, nq, "dq") < 0) {
        goto done;
    }
    double moved[3], along = 0.0, length_sq = 0.0;
    for (int i = 0; i < 3; ++i) {
        double m = 0.0;
        for (npy_intp k = 0; k < nq; ++k) {
            m += AT2(J, i, k) * AT1(dq, k);
        }
        moved[i] = m;
    }
    for (int i = 0; i < 3; ++i) {
        along += (AT1(x_d, i) - AT1(x, i)) * moved[i];
    }
    for (int i = 0; i < 3; ++i) {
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

static PyMethodDef methods[] = {
    {"snac_law", (PyCFunction)(void (*)(void))snac_law, METH_FASTCALL,
     "snac_law(params, cells, x, x_d, J, R, inverse) -> (dtheta, clamped): eq. (13), critic of eq. (12)."},
    {"joint_limit_gradient", (PyCFunction)(void (*)(void))joint_limit_gradient, METH_FASTCALL,
     "joint_limit_gradient(table, q) -> dH/dtheta of eq. (14)."},
    {"joint_limit_weights", (PyCFunction)(void (*)(void))joint_limit_weights, METH_FASTCALL,
     "joint_limit_weights(table, q, previous) -> (R, |dH/dtheta|), eq. (16)."},
    {"clip_step", (PyCFunction)(void (*)(void))clip_step, METH_FASTCALL,
     "clip_step(bounds, fraction, q, dq) -> dq or its clipped copy (LimitSafeguard)."},
    {"task_step", (PyCFunction)(void (*)(void))task_step, METH_FASTCALL,
     "task_step(x, x_d, gain, J, weights, damping_sq, rcond, cholesky) -> D J^T (J D J^T + d^2 I)^+ v."},
    {"nullspace_step", (PyCFunction)(void (*)(void))nullspace_step, METH_FASTCALL,
     "nullspace_step(x, x_d, gain, J, table, q, k0, max_self_motion, rcond, cholesky) -> z + J^+ (v - J z)."},
    {"overshoot_guard", (PyCFunction)(void (*)(void))overshoot_guard, METH_FASTCALL,
     "overshoot_guard(x, x_d, J, dq) -> dq, a copy scaled to the linearised error's minimiser, or None"},
    {"check_vector", (PyCFunction)(void (*)(void))check_vector, METH_FASTCALL,
     "check_vector(value, size) -> value if a finite float64 vector of that length, else None."},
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
