/*
 * Training's batched critic work (twins of kernels/numpy_batch.py, which
 * are FuzzyCritic.firing, costate_from_firing and update written against
 * plain arrays): the costate of eq. (12) for a batch of tip positions and
 * errors, and the gradient step on the firing zones summed zone by zone.
 *
 * The arithmetic follows numpy's, operation for operation, so that training
 * through these kernels gives the numpy path's weights:
 *   - the memberships use exp(-a u^2) and exp(-a (1 - u)^2) normalised by
 *     their sum (numpy's float64 exp is libm's where numpy has no AVX-512
 *     loop), the 8 rule weights (x_a y_b) z_c;
 *   - sum_r w_r W_r runs over r from 0.0, as numpy's einsum reduces an axis
 *     that is not the innermost;
 *   - the product (sum_r w_r W_r)(K e) is numpy's einsum contraction of a
 *     contiguous axis: two accumulators (even and odd j, the two lanes of its
 *     128-bit SIMD loop) added at the end;
 *   - the update adds each zone's gradient sum, accumulated sample by sample
 *     in (sample, rule) order as numpy's bincount does, to the old weight.
 */
#define NO_IMPORT_ARRAY
#include "_snac.h"

/* Offsets into the critic's parameter vector (FuzzyCritic._kernel_params). */
enum { B_LOWER = 0, B_INV_SPACING = 3, B_TOP = 6, B_EXPONENT = 9, B_SIZE = 12 };

/*
 * The critic's weights (Z, m, m), C-contiguous float64 (FuzzyCritic.flat_weights),
 * borrowed; m in *m. NULL with ValueError set otherwise.
 */
static PyArrayObject *
as_weights_table(PyObject *obj, int writable, int *m)
{
    if (PyArray_Check(obj)) {
        PyArrayObject *a = (PyArrayObject *)obj;
        if (PyArray_TYPE(a) == NPY_DOUBLE && PyArray_NDIM(a) == 3 && PyArray_IS_C_CONTIGUOUS(a) &&
            PyArray_ISALIGNED(a) && !PyArray_ISBYTESWAPPED(a) && (!writable || PyArray_ISWRITEABLE(a)) &&
            PyArray_DIM(a, 1) == PyArray_DIM(a, 2) && PyArray_DIM(a, 1) >= 1 && PyArray_DIM(a, 1) <= MAX_TASK) {
            *m = (int)PyArray_DIM(a, 1);
            return a;
        }
    }
    PyErr_Format(PyExc_ValueError, "weights must be a C-contiguous%s float64 array of shape (zones, m, m), m <= %d",
                 writable ? ", writable" : "", MAX_TASK);
    return NULL;
}

/*
 * The firing of one tip position x[0..2] (FuzzyCritic.firing): zones and rule
 * weights of its 8 corners, and whether it was clamped; -1 on a NaN position.
 */
static int
firing_row(const double *p, const npy_intp grid[3], double x0, double x1, double x2, npy_int64 zones[8],
           double w[8], int *clamped)
{
    const double x[3] = {x0, x1, x2};
    double pair[3][2];
    npy_intp cell[3];
    *clamped = 0;
    for (int j = 0; j < 3; ++j) {
        double top = p[B_TOP + j];
        double t = (x[j] - p[B_LOWER + j]) * p[B_INV_SPACING + j];
        if (t < 0.0 || t > top) {
            *clamped = 1;
        }
        if (!(t == t)) {
            return -1; /* NaN: never index with it */
        }
        t = t < 0.0 ? 0.0 : t; /* np.clip(t, 0, top) */
        t = t > top ? top : t;
        npy_intp i = (npy_intp)t;
        if (i > grid[j] - 2) {
            i = grid[j] - 2;
        }
        double u = t - (double)i, v = 1.0 - u;
        double minus_a = -p[B_EXPONENT + j];
        double near = exp(minus_a * (u * u)), far = exp(minus_a * (v * v));
        double total = near + far;
        pair[j][0] = near / total;
        pair[j][1] = far / total;
        cell[j] = i;
    }
    npy_intp base = (cell[0] * grid[1] + cell[1]) * grid[2] + cell[2];
    for (int r = 0; r < 8; ++r) {
        int a = r >> 2, b = (r >> 1) & 1, c = r & 1;
        w[r] = pair[0][a] * pair[1][b] * pair[2][c];
        zones[r] = (npy_int64)(base + (a * grid[1] + b) * grid[2] + c);
    }
    return 0;
}

/*
 * costate_batch(params, weights, X, E, gain, zones, memberships, clamped, lam) -> None
 *
 * For each row b: the 8 rules firing at the tip position X[b, :3] (zones and
 * normalised memberships written into zones (B, 8) int64 and memberships
 * (B, 8) float64, clamped (B,) bool), and lambda_hat = sum_r w_r W_zr (K e_b)
 * of eq. (12) into lam (B, m). weights is the critic's (Z, m, m).
 */
PyObject *
snac_costate_batch(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    double gain;
    int m;
    if (check_nargs("costate_batch", nargs, 9) < 0 || as_double(args[4], &gain) < 0) {
        return NULL;
    }
    PyObject *result = NULL;
    PyArrayObject *weights, *zones, *memberships, *clamped, *lam, *X = NULL, *E = NULL;
    PyArrayObject *params = as_doubles(args[0], 1, "params");
    if (params == NULL || check_length(params, B_SIZE, "params") < 0 ||
        (weights = as_weights_table(args[1], 0, &m)) == NULL ||
        (zones = as_output(args[5], NPY_INT64, 2, "zones")) == NULL ||
        (memberships = as_output(args[6], NPY_DOUBLE, 2, "memberships")) == NULL ||
        (clamped = as_output(args[7], NPY_BOOL, 1, "clamped")) == NULL ||
        (lam = as_output(args[8], NPY_DOUBLE, 2, "lam")) == NULL || (X = as_doubles(args[2], 2, "X")) == NULL ||
        (E = as_doubles(args[3], 2, "E")) == NULL) {
        goto done;
    }
    const npy_intp n = PyArray_DIM(X, 0);
    const npy_intp rules[2] = {n, 8}, task[2] = {n, m}, one[1] = {n};
    if (PyArray_DIM(X, 1) < 3) {
        PyErr_SetString(PyExc_ValueError, "X must have the tip position in its first 3 columns");
        goto done;
    }
    if (check_shape(E, 2, task, "E", "(B, m), B the rows of X, m the weights'") < 0 ||
        check_shape(zones, 2, rules, "zones", "(B, 8)") < 0 ||
        check_shape(memberships, 2, rules, "memberships", "(B, 8)") < 0 ||
        check_shape(clamped, 1, one, "clamped", "(B,)") < 0 || check_shape(lam, 2, task, "lam", "(B, m)") < 0) {
        goto done;
    }
    const double *p = (const double *)PyArray_DATA(params);
    npy_intp grid[3], zone_count = 1;
    for (int j = 0; j < 3; ++j) {
        grid[j] = (npy_intp)p[B_TOP + j] + 1;
        if (!(p[B_TOP + j] >= 1.0) || (double)(grid[j] - 1) != p[B_TOP + j]) {
            PyErr_SetString(PyExc_ValueError, "params: the grid needs a whole number >= 2 of centres per axis");
            goto done;
        }
        zone_count *= grid[j];
    }
    if (zone_count != PyArray_DIM(weights, 0)) {
        PyErr_Format(PyExc_ValueError, "weights holds %zd zones, the grid has %zd", (Py_ssize_t)PyArray_DIM(weights, 0),
                     (Py_ssize_t)zone_count);
        goto done;
    }
    const double *W = (const double *)PyArray_DATA(weights);
    const int mm = m * m;
    for (npy_intp b = 0; b < n; ++b) {
        npy_int64 z[8];
        double w[8], M[MAX_TASK * MAX_TASK], s[MAX_TASK];
        int was_clamped;
        if (firing_row(p, grid, AT2(X, b, 0), AT2(X, b, 1), AT2(X, b, 2), z, w, &was_clamped) < 0) {
            PyErr_SetString(PyExc_ValueError, "X must be finite");
            goto done;
        }
        for (int r = 0; r < 8; ++r) {
            *(npy_int64 *)(PyArray_BYTES(zones) + b * PyArray_STRIDES(zones)[0] + r * PyArray_STRIDES(zones)[1]) = z[r];
            OUT2(memberships, b, r) = w[r];
        }
        *(npy_bool *)(PyArray_BYTES(clamped) + b * PyArray_STRIDES(clamped)[0]) = (npy_bool)was_clamped;
        for (int c = 0; c < mm; ++c) {
            double sum = 0.0;
            for (int r = 0; r < 8; ++r) {
                sum += w[r] * W[z[r] * mm + c];
            }
            M[c] = sum;
        }
        for (int j = 0; j < m; ++j) {
            s[j] = gain * AT2(E, b, j);
        }
        for (int i = 0; i < m; ++i) {
            double even = 0.0, odd = 0.0;
            for (int j = 0; j < m; j += 2) {
                even += M[m * i + j] * s[j];
                if (j + 1 < m) {
                    odd += M[m * i + j + 1] * s[j + 1];
                }
            }
            OUT2(lam, b, i) = (even + odd) + 0.0;
        }
    }
    result = Py_None;
    Py_INCREF(result);
done:
    Py_XDECREF(params);
    Py_XDECREF(X);
    Py_XDECREF(E);
    return result;
}

/*
 * update_batch(weights, zones, memberships, E, residual, step, gain) -> None
 *
 * FuzzyCritic.update in place: W_z += sum over the samples b and rules r
 * firing zone z of w_br (step_b residual_b) (K e_b)^T, the sums formed first
 * (in sample, rule order) and added to the touched zones only.
 */
PyObject *
snac_update_batch(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    double gain;
    int m;
    if (check_nargs("update_batch", nargs, 7) < 0 || as_double(args[6], &gain) < 0) {
        return NULL;
    }
    PyObject *result = NULL;
    double *sums = NULL;
    char *touched = NULL;
    PyArrayObject *zones = NULL, *memberships = NULL, *E = NULL, *residual = NULL, *step = NULL;
    PyArrayObject *weights = as_weights_table(args[0], 1, &m);
    if (weights == NULL || (zones = as_int64(args[1], 2, "zones")) == NULL) {
        goto done;
    }
    const npy_intp n = PyArray_DIM(zones, 0), Z = PyArray_DIM(weights, 0);
    const npy_intp rules[2] = {n, 8}, task[2] = {n, m};
    if ((memberships = as_doubles(args[2], 2, "memberships")) == NULL || (E = as_doubles(args[3], 2, "E")) == NULL ||
        (residual = as_doubles(args[4], 2, "residual")) == NULL || (step = as_doubles(args[5], 1, "step")) == NULL ||
        check_shape(zones, 2, rules, "zones", "(B, 8)") < 0 ||
        check_shape(memberships, 2, rules, "memberships", "(B, 8), B the rows of zones") < 0 ||
        check_shape(E, 2, task, "E", "(B, m), m the weights'") < 0 ||
        check_shape(residual, 2, task, "residual", "(B, m), m the weights'") < 0 ||
        check_length(step, n, "step") < 0) {
        goto done;
    }
    const int mm = m * m;
    sums = (double *)PyMem_Calloc((size_t)Z * (size_t)mm, sizeof(double));
    touched = (char *)PyMem_Calloc((size_t)Z, 1);
    if ((sums == NULL || touched == NULL) && Z > 0) {
        PyErr_NoMemory();
        goto done;
    }
    for (npy_intp b = 0; b < n; ++b) {
        double outer[MAX_TASK * MAX_TASK];
        for (int i = 0; i < m; ++i) {
            double scaled = AT1(step, b) * AT2(residual, b, i);
            for (int j = 0; j < m; ++j) {
                outer[m * i + j] = scaled * (gain * AT2(E, b, j));
            }
        }
        for (int r = 0; r < 8; ++r) {
            npy_int64 z = *(const npy_int64 *)(PyArray_BYTES(zones) + b * PyArray_STRIDES(zones)[0] +
                                               r * PyArray_STRIDES(zones)[1]);
            if (z < 0 || z >= Z) {
                PyErr_Format(PyExc_ValueError, "zones[%zd, %d] = %lld is not a zone of the %zd", (Py_ssize_t)b, r,
                             (long long)z, (Py_ssize_t)Z);
                goto done;
            }
            double w = AT2(memberships, b, r);
            double *row = sums + z * mm;
            for (int c = 0; c < mm; ++c) {
                row[c] += w * outer[c];
            }
            touched[z] = 1;
        }
    }
    double *W = (double *)PyArray_DATA(weights);
    for (npy_intp z = 0; z < Z; ++z) {
        if (touched[z]) {
            for (int c = 0; c < mm; ++c) {
                W[z * mm + c] += sums[z * mm + c];
            }
        }
    }
    result = Py_None;
    Py_INCREF(result);
done:
    PyMem_Free(sums);
    PyMem_Free(touched);
    Py_XDECREF(zones);
    Py_XDECREF(memberships);
    Py_XDECREF(E);
    Py_XDECREF(residual);
    Py_XDECREF(step);
    return result;
}
