/*
 * The pose task's per-step work after Pinocchio's pass (twins of
 * kernels/numpy_pose.py): the target check, Pinocchio's log3, and the task
 * inputs x = [p, 0], x_d = [p_d, l log3(R_d R^T)], J = [J_v; l J_w], written
 * into the caller's buffers (no allocation on the step's path).
 *
 * Two deliberate roundings:
 *   - log3 follows Pinocchio's log3_impl (spatial/log.hxx, Pinocchio 3.x)
 *     expression by expression, its branches near 0 and near pi included:
 *     the renormalisation of R, the trace, acos or its expansion, the
 *     theta / sin(theta) factor or its Taylor series, the axis from the largest
 *     diagonal entry near pi. Pinocchio's Python wheels are built without FMA,
 *     as this file is (-ffp-contract=off), so both round alike;
 *   - the products R_d R^T and R^T R are the one place that fuses: numpy's
 *     matmul calls OpenBLAS's dgemm, which on x86-64 with FMA forms each entry
 *     as fma(a2, b2, fma(a1, b1, a0 b0)) (measured bit for bit); dot3_fused
 *     does the same, so the compiled pose inputs equal the numpy twin's where
 *     numpy rounds so, and agree to rounding elsewhere.
 */
#define NO_IMPORT_ARRAY
#include "_snac.h"

#include <float.h>

/* Pinocchio's TaylorSeriesExpansion<double>::precision<2>() = eps^(1/3), set once at import. */
static double log3_precision;

void
snac_pose_init(void)
{
    log3_precision = pow(DBL_EPSILON, 1.0 / 3.0);
}

/* a . b as numpy's matmul rounds a 3-term inner product (see the file comment). */
static inline double
dot3_fused(double a0, double a1, double a2, double b0, double b1, double b2)
{
    return fma(a2, b2, fma(a1, b1, a0 * b0));
}

/* c = a x b, in Eigen's expression order (MatrixBase::cross). */
static inline void
cross3(const double a[3], const double b[3], double c[3])
{
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
}

/*
 * Near theta = pi (log3's singular branch): the axis from the column of the
 * largest 2 N_kk - tr + 1 (compute_theta_axis in Pinocchio), times the angle.
 */
static void
log3_near_pi(const double N[3][3], double tr, double w[3])
{
    const double eps = DBL_EPSILON;
    double val[3];
    for (int k = 0; k < 3; ++k) {
        val[k] = 2.0 * N[k][k] - tr + 1.0;
    }
    int i0 = val[0] >= val[1] ? (val[0] >= val[2] ? 0 : 2) : (val[1] >= val[2] ? 1 : 2);
    int i1 = (i0 + 1) % 3, i2 = (i0 + 2) % 3;
    /* eps + eps^2 keeps the root real and s non-zero, as Pinocchio's does. */
    double s = sqrt(val[i0] + eps + eps * eps) * (N[i2][i1] >= N[i1][i2] ? 1.0 : -1.0);
    double axis[3];
    axis[i0] = s / 2.0;
    axis[i1] = 1.0 / (2.0 * s) * (N[i1][i0] + N[i0][i1]);
    axis[i2] = 1.0 / (2.0 * s) * (N[i2][i0] + N[i0][i2]);
    double cosine_part = 1.0 / (2.0 * s) * (N[i2][i1] - N[i1][i2]);
    double norm = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
    double angle = 2.0 * atan2(norm, cosine_part);
    for (int k = 0; k < 3; ++k) {
        w[k] = angle * (axis[k] / norm);
    }
}

void
snac_log3(const double R[3][3], double w[3])
{
    const double eps = DBL_EPSILON, prec = log3_precision;
    /* Pinocchio's renormalize_rotation_matrix: columns 0 and 1 normalised, then crossed twice. */
    double n0 = sqrt(R[0][0] * R[0][0] + R[1][0] * R[1][0] + R[2][0] * R[2][0]);
    double n1 = sqrt(R[0][1] * R[0][1] + R[1][1] * R[1][1] + R[2][1] * R[2][1]);
    double c0[3], c1[3], c2[3], N[3][3];
    for (int i = 0; i < 3; ++i) {
        c0[i] = R[i][0] / n0;
        c1[i] = R[i][1] / n1;
    }
    cross3(c0, c1, c2);
    cross3(c1, c2, c0);
    for (int i = 0; i < 3; ++i) {
        N[i][0] = c0[i];
        N[i][1] = c1[i];
        N[i][2] = c2[i];
    }
    /* Eigen's unrolled sum of 3 terms splits in halves: a0 + (a1 + a2). */
    double tr = N[0][0] + (N[1][1] + N[2][2]);
    double cos_value = (tr - 1.0) / 2.0;
    if (!(cos_value >= -1.0 + prec)) {
        log3_near_pi(N, tr, w);
        return;
    }
    /* theta: acos, or sqrt(2 (1 - cos)) where acos loses its accuracy near 0 (and near pi). */
    double expansion = sqrt(2.0 * (1.0 - cos_value) + eps * eps);
    double theta;
    if (tr <= 3.0 - prec) {
        theta = tr >= -1.0 + prec ? acos(cos_value) : M_PI - expansion;
    }
    else {
        theta = expansion;
    }
    double anti[3] = {0.5 * (N[2][1] - N[1][2]), 0.5 * (N[0][2] - N[2][0]), 0.5 * (N[1][0] - N[0][1])};
    double n2 = anti[0] * anti[0] + anti[1] * anti[1] + anti[2] * anti[2];
    /* theta / sin(theta), or its Taylor series in |anti|^2 = sin^2 theta below prec. */
    double t = theta >= prec ? theta / sin(theta) : 1.0 + n2 / 6.0 + n2 * n2 * 3.0 / 40.0;
    for (int k = 0; k < 3; ++k) {
        w[k] = t * anti[k];
    }
}

/* A read-only (4, 4) float64 array (new reference), or NULL with ValueError set. */
static PyArrayObject *
as_transform(PyObject *obj, const char *name)
{
    static const npy_intp dims[2] = {4, 4};
    PyArrayObject *a = as_doubles(obj, 2, name);
    if (a != NULL && check_shape(a, 2, dims, name, "(4, 4)") < 0) {
        Py_CLEAR(a);
    }
    return a;
}

/*
 * check_pose(value, tolerance) -> value itself, or None
 *
 * value itself when it is an aligned, native-order float64 ndarray of shape
 * (4, 4) (any strides) with finite entries, a translation of at most 1e150 m
 * per axis, the last row exactly [0, 0, 0, 1], and a rotation block R with
 * max |R^T R - I| <= tolerance and |det R - 1| <= tolerance; None otherwise,
 * and the caller's validator converts it or says what is wrong (as for
 * check_vector). det R is the cofactor expansion here, LAPACK's LU in the
 * numpy twin: the two may decide differently only within a few ulps of the
 * tolerance.
 */
PyObject *
snac_check_pose(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    double tolerance;
    if (check_nargs("check_pose", nargs, 2) < 0 || as_double(args[1], &tolerance) < 0) {
        return NULL;
    }
    if (!(tolerance >= 0.0) || !isfinite(tolerance)) {
        PyErr_SetString(PyExc_ValueError, "tolerance must be a finite number >= 0");
        return NULL;
    }
    PyObject *obj = args[0];
    if (!PyArray_CheckExact(obj)) {
        Py_RETURN_NONE;
    }
    PyArrayObject *a = (PyArrayObject *)obj;
    if (PyArray_TYPE(a) != NPY_DOUBLE || PyArray_NDIM(a) != 2 || PyArray_DIM(a, 0) != 4 ||
        PyArray_DIM(a, 1) != 4 || !PyArray_ISALIGNED(a) || PyArray_ISBYTESWAPPED(a)) {
        Py_RETURN_NONE;
    }
    double H[4][4];
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) {
            H[i][j] = AT2(a, i, j);
            if (!isfinite(H[i][j])) {
                Py_RETURN_NONE;
            }
        }
    }
    if (fabs(H[0][3]) > 1e150 || fabs(H[1][3]) > 1e150 || fabs(H[2][3]) > 1e150 || H[3][0] != 0.0 ||
        H[3][1] != 0.0 || H[3][2] != 0.0 || H[3][3] != 1.0) {
        Py_RETURN_NONE;
    }
    double drift = 0.0;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            double g = dot3_fused(H[0][i], H[1][i], H[2][i], H[0][j], H[1][j], H[2][j]);
            double d = fabs(g - (i == j ? 1.0 : 0.0));
            drift = d > drift ? d : drift;
        }
    }
    double det = H[0][0] * (H[1][1] * H[2][2] - H[1][2] * H[2][1]) -
                 H[0][1] * (H[1][0] * H[2][2] - H[1][2] * H[2][0]) +
                 H[0][2] * (H[1][0] * H[2][1] - H[1][1] * H[2][0]);
    if (drift > tolerance || fabs(det - 1.0) > tolerance) {
        Py_RETURN_NONE;
    }
    Py_INCREF(obj);
    return obj;
}

/* log3(rotation) -> rotation vector (3,): Pinocchio's log3 of the 3 x 3 float64 matrix. */
PyObject *
snac_log3_py(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    static const npy_intp dims[2] = {3, 3};
    if (check_nargs("log3", nargs, 1) < 0) {
        return NULL;
    }
    PyArrayObject *rotation = as_doubles(args[0], 2, "rotation");
    if (rotation == NULL || check_shape(rotation, 2, dims, "rotation", "(3, 3)") < 0) {
        Py_XDECREF(rotation);
        return NULL;
    }
    double R[3][3];
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            R[i][j] = AT2(rotation, i, j);
        }
    }
    Py_DECREF(rotation);
    npy_intp three = 3;
    PyObject *out = PyArray_SimpleNew(1, &three, NPY_DOUBLE);
    if (out != NULL) {
        snac_log3(R, (double *)PyArray_DATA((PyArrayObject *)out));
    }
    return out;
}

/*
 * One row of the pose inputs: from the tool's rotation R and translation p
 * and the target G (4 x 4), x = [p, 0], x_d = [p_d, l log3(R_d R^T)]. Each
 * array is given by its first element and byte strides.
 */
static void
pose_row(const char *rot, npy_intp r0, npy_intp r1, const char *tr, npy_intp t0, const char *g, npy_intp g0,
         npy_intp g1, double length, double *x, npy_intp xs, double *x_d, npy_intp xds)
{
#define R_(i, j) (*(const double *)(rot + (i) * r0 + (j) * r1))
#define G_(i, j) (*(const double *)(g + (i) * g0 + (j) * g1))
    double relative[3][3], w[3];
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            relative[i][j] = dot3_fused(G_(i, 0), G_(i, 1), G_(i, 2), R_(j, 0), R_(j, 1), R_(j, 2));
        }
    }
    snac_log3(relative, w);
    for (int i = 0; i < 3; ++i) {
        *(double *)((char *)x + i * xs) = *(const double *)(tr + i * t0);
        *(double *)((char *)x + (i + 3) * xs) = 0.0;
        *(double *)((char *)x_d + i * xds) = G_(i, 3);
        *(double *)((char *)x_d + (i + 3) * xds) = length * w[i];
    }
#undef R_
#undef G_
}

/* pose_row from a 4 x 4 homogeneous placement H (byte strides h0, h1). */
static void
pose_row_homogeneous(const char *h, npy_intp h0, npy_intp h1, const char *g, npy_intp g0, npy_intp g1,
                     double length, double *x, npy_intp xs, double *x_d, npy_intp xds)
{
    pose_row(h, h0, h1, h + 3 * h1, h0, g, g0, g1, length, x, xs, x_d, xds);
}

/* J[3:6, :] *= length, J a (6, nq) block at `j` with byte strides j0, j1. */
static void
scale_angular_rows(char *j, npy_intp j0, npy_intp j1, npy_intp nq, double length)
{
    for (int i = 3; i < 6; ++i) {
        for (npy_intp k = 0; k < nq; ++k) {
            double *entry = (double *)(j + i * j0 + k * j1);
            *entry = *entry * length;
        }
    }
}

/*
 * pose_inputs(placement, J, target, length, x, x_d) -> None
 *
 * The pose task's (x, J, x_d) after one Pinocchio pass, in place: placement
 * is the tool's 4 x 4 homogeneous transform (Pinocchio's SE3.homogeneous),
 * J its 6 x nq world-aligned Jacobian, scaled here to [J_v; l J_w]; target
 * the checked 4 x 4 goal (check_pose); x and x_d are (6,) float64 buffers the
 * results are written into (distinct arrays). Nothing is allocated.
 */
PyObject *
snac_pose_inputs(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    double length;
    if (check_nargs("pose_inputs", nargs, 6) < 0 || as_double(args[3], &length) < 0) {
        return NULL;
    }
    PyObject *result = NULL;
    PyArrayObject *J, *x, *x_d, *target = NULL;
    PyArrayObject *placement = as_transform(args[0], "placement");
    if (placement == NULL || (J = as_output(args[1], NPY_DOUBLE, 2, "J")) == NULL ||
        (x = as_output(args[4], NPY_DOUBLE, 1, "x")) == NULL ||
        (x_d = as_output(args[5], NPY_DOUBLE, 1, "x_d")) == NULL) {
        goto done;
    }
    if (PyArray_DIM(J, 0) != 6 || check_length(x, 6, "x") < 0 || check_length(x_d, 6, "x_d") < 0) {
        if (!PyErr_Occurred()) {
            PyErr_Format(PyExc_ValueError, "J must have 6 rows (the pose task's), got %zd",
                         (Py_ssize_t)PyArray_DIM(J, 0));
        }
        goto done;
    }
    if (PyArray_DATA(x) == PyArray_DATA(x_d)) {
        PyErr_SetString(PyExc_ValueError, "x and x_d must be distinct arrays");
        goto done;
    }
    target = as_transform(args[2], "target");
    if (target == NULL) {
        goto done;
    }
    pose_row_homogeneous(PyArray_BYTES(placement), PyArray_STRIDES(placement)[0], PyArray_STRIDES(placement)[1],
             PyArray_BYTES(target), PyArray_STRIDES(target)[0], PyArray_STRIDES(target)[1], length,
             (double *)PyArray_DATA(x), PyArray_STRIDES(x)[0], (double *)PyArray_DATA(x_d),
             PyArray_STRIDES(x_d)[0]);
    scale_angular_rows(PyArray_BYTES(J), PyArray_STRIDES(J)[0], PyArray_STRIDES(J)[1], PyArray_DIM(J, 1), length);
    result = Py_None;
    Py_INCREF(result);
done:
    Py_XDECREF(placement);
    Py_XDECREF(target);
    return result;
}

/*
 * pose_inputs_batch(placements, J, goals, length, X, X_d) -> None
 *
 * pose_inputs for n rows at once (training's batches): placements and goals
 * (n, 4, 4), J (n, 6, nq) scaled in place, X and X_d (n, 6) written.
 */
PyObject *
snac_pose_inputs_batch(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    double length;
    if (check_nargs("pose_inputs_batch", nargs, 6) < 0 || as_double(args[3], &length) < 0) {
        return NULL;
    }
    PyObject *result = NULL;
    PyArrayObject *J, *X, *X_d, *goals = NULL;
    PyArrayObject *placements = as_doubles(args[0], 3, "placements");
    if (placements == NULL || (goals = as_doubles(args[2], 3, "goals")) == NULL ||
        (J = as_output(args[1], NPY_DOUBLE, 3, "J")) == NULL || (X = as_output(args[4], NPY_DOUBLE, 2, "X")) == NULL ||
        (X_d = as_output(args[5], NPY_DOUBLE, 2, "X_d")) == NULL) {
        goto done;
    }
    npy_intp n = PyArray_DIM(placements, 0), nq = PyArray_DIM(J, 2);
    const npy_intp transform[3] = {n, 4, 4}, jacobian[3] = {n, 6, nq}, task[2] = {n, 6};
    if (check_shape(placements, 3, transform, "placements", "(n, 4, 4)") < 0 ||
        check_shape(goals, 3, transform, "goals", "(n, 4, 4), n the placements'") < 0 ||
        check_shape(J, 3, jacobian, "J", "(n, 6, nq), n the placements'") < 0 ||
        check_shape(X, 2, task, "X", "(n, 6), n the placements'") < 0 ||
        check_shape(X_d, 2, task, "X_d", "(n, 6), n the placements'") < 0) {
        goto done;
    }
    if (n > 0 && PyArray_DATA(X) == PyArray_DATA(X_d)) {
        PyErr_SetString(PyExc_ValueError, "X and X_d must be distinct arrays");
        goto done;
    }
    const npy_intp *ps = PyArray_STRIDES(placements), *gs = PyArray_STRIDES(goals), *js = PyArray_STRIDES(J);
    const npy_intp *xs = PyArray_STRIDES(X), *xds = PyArray_STRIDES(X_d);
    for (npy_intp r = 0; r < n; ++r) {
        pose_row_homogeneous(PyArray_BYTES(placements) + r * ps[0], ps[1], ps[2], PyArray_BYTES(goals) + r * gs[0], gs[1],
                 gs[2], length, (double *)(PyArray_BYTES(X) + r * xs[0]), xs[1],
                 (double *)(PyArray_BYTES(X_d) + r * xds[0]), xds[1]);
        scale_angular_rows(PyArray_BYTES(J) + r * js[0], js[1], js[2], nq, length);
    }
    result = Py_None;
    Py_INCREF(result);
done:
    Py_XDECREF(placements);
    Py_XDECREF(goals);
    return result;
}

/*
 * The parsed arguments of pose_inputs_from_data: where its row of each array is.
 */
typedef struct {
    PyArrayObject *joint, *rotation, *translation, *columns, *target; /* new references */
    PyArrayObject *J, *x, *x_d;                                       /* borrowed outputs */
    const char *goal;                                                 /* the row's target */
    char *jacobian, *x_row, *x_d_row;                                 /* the row's outputs */
    npy_intp goal_strides[2], jacobian_strides[2], x_stride, x_d_stride;
} FromData;

/* Parse and check pose_inputs_from_data's arguments into *a; -1 with ValueError set. */
static int
from_data_arguments(PyObject *const *args, FromData *a)
{
    const int batch = args[9] != Py_None;
    npy_intp row = 0;
    if (batch && ((row = PyLong_AsSsize_t(args[9])) == -1 && PyErr_Occurred())) {
        return -1;
    }
    if ((a->joint = as_doubles(args[0], 2, "joint_jacobians")) == NULL ||
        (a->rotation = as_doubles(args[1], 2, "rotation")) == NULL ||
        (a->translation = as_doubles(args[2], 1, "translation")) == NULL ||
        (a->columns = as_int64(args[3], 1, "columns")) == NULL ||
        (a->target = as_doubles(args[4], batch ? 3 : 2, batch ? "goals" : "target")) == NULL ||
        (a->J = as_output(args[6], NPY_DOUBLE, batch ? 3 : 2, "J")) == NULL ||
        (a->x = as_output(args[7], NPY_DOUBLE, batch ? 2 : 1, "x")) == NULL ||
        (a->x_d = as_output(args[8], NPY_DOUBLE, batch ? 2 : 1, "x_d")) == NULL) {
        return -1;
    }
    const npy_intp nv = PyArray_DIM(a->joint, 1), n = batch ? PyArray_DIM(a->J, 0) : 1;
    const npy_intp joint[2] = {6, nv}, rotation[2] = {3, 3}, three[1] = {3};
    const npy_intp goals[3] = {n, 4, 4}, jacobians[3] = {n, 6, nv}, task[2] = {n, 6};
    const int b = batch;
    if (check_shape(a->joint, 2, joint, "joint_jacobians", "(6, nv)") < 0 ||
        check_shape(a->rotation, 2, rotation, "rotation", "(3, 3)") < 0 ||
        check_shape(a->translation, 1, three, "translation", "(3,)") < 0 ||
        check_shape(a->target, 2 + b, goals + 1 - b, batch ? "goals" : "target", batch ? "(n, 4, 4)" : "(4, 4)") < 0 ||
        check_shape(a->J, 2 + b, jacobians + 1 - b, "J", batch ? "(n, 6, nv), nv the joint Jacobians'" : "(6, nv)") < 0 ||
        check_shape(a->x, 1 + b, task + 1 - b, "x", batch ? "(n, 6)" : "(6,)") < 0 ||
        check_shape(a->x_d, 1 + b, task + 1 - b, "x_d", batch ? "(n, 6)" : "(6,)") < 0) {
        return -1;
    }
    if (row < 0 || row >= n) {
        PyErr_Format(PyExc_ValueError, "row %zd is not a row of the %zd", (Py_ssize_t)row, (Py_ssize_t)n);
        return -1;
    }
    if (PyArray_DATA(a->x) == PyArray_DATA(a->x_d)) {
        PyErr_SetString(PyExc_ValueError, "x and x_d must be distinct arrays");
        return -1;
    }
    const npy_int64 *columns = (const npy_int64 *)PyArray_DATA(a->columns);
    for (npy_intp i = 0; i < PyArray_DIM(a->columns, 0); ++i) {
        npy_int64 c = *(const npy_int64 *)((const char *)columns + i * PyArray_STRIDES(a->columns)[0]);
        if (c < 0 || c >= nv) {
            PyErr_Format(PyExc_ValueError, "columns[%zd] = %lld is not a column of the %zd", (Py_ssize_t)i,
                         (long long)c, (Py_ssize_t)nv);
            return -1;
        }
    }
    const npy_intp *ts = PyArray_STRIDES(a->target), *js = PyArray_STRIDES(a->J);
    a->goal = PyArray_BYTES(a->target) + (batch ? row * ts[0] : 0);
    a->goal_strides[0] = ts[b];
    a->goal_strides[1] = ts[b + 1];
    a->jacobian = PyArray_BYTES(a->J) + (batch ? row * js[0] : 0);
    a->jacobian_strides[0] = js[b];
    a->jacobian_strides[1] = js[b + 1];
    a->x_row = PyArray_BYTES(a->x) + (batch ? row * PyArray_STRIDES(a->x)[0] : 0);
    a->x_stride = PyArray_STRIDES(a->x)[b];
    a->x_d_row = PyArray_BYTES(a->x_d) + (batch ? row * PyArray_STRIDES(a->x_d)[0] : 0);
    a->x_d_stride = PyArray_STRIDES(a->x_d)[b];
    return 0;
}

/*
 * pose_inputs_from_data(joint_jacobians, rotation, translation, columns, target, length, J, x, x_d, row) -> None
 *
 * pose_inputs read straight from Pinocchio's Data, without a copy out of it:
 * joint_jacobians is data.J after computeJointJacobians (6 x nv, world
 * frame), rotation and translation the views of data.oMf[frame] after
 * updateFramePlacement, columns the velocity columns of the joints that move
 * the frame (int64). The frame's world-aligned Jacobian is Pinocchio's
 * getFrameJacobian(..., LOCAL_WORLD_ALIGNED), formed as it forms it (bit for
 * bit): J_v - p x J_w on those columns, 0 elsewhere; written into J as
 * [J_v - p x J_w; l J_w], with x and x_d as pose_inputs writes them. With row
 * None, target is (4, 4), J (6, nv), x and x_d (6,); with row an int, they
 * are training's batch arrays (n, 4, 4), (n, 6, nv), (n, 6) and row `row` is written.
 */
PyObject *
snac_pose_inputs_from_data(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    double length;
    if (check_nargs("pose_inputs_from_data", nargs, 10) < 0 || as_double(args[5], &length) < 0) {
        return NULL;
    }
    FromData a = {NULL};
    PyObject *result = NULL;
    if (from_data_arguments(args, &a) < 0) {
        goto done;
    }
    const npy_intp nv = PyArray_DIM(a.joint, 1), j0 = a.jacobian_strides[0], j1 = a.jacobian_strides[1];
    for (int i = 0; i < 6; ++i) {
        for (npy_intp k = 0; k < nv; ++k) {
            *(double *)(a.jacobian + i * j0 + k * j1) = 0.0;
        }
    }
    const double p[3] = {AT1(a.translation, 0), AT1(a.translation, 1), AT1(a.translation, 2)};
    for (npy_intp i = 0; i < PyArray_DIM(a.columns, 0); ++i) {
        npy_int64 c = *(const npy_int64 *)(PyArray_BYTES(a.columns) + i * PyArray_STRIDES(a.columns)[0]);
        const double w[3] = {AT2(a.joint, 3, c), AT2(a.joint, 4, c), AT2(a.joint, 5, c)};
        double moment[3];
        cross3(p, w, moment); /* Pinocchio: v_out.linear() -= placement.translation().cross(v_in.angular()) */
        for (int r = 0; r < 3; ++r) {
            *(double *)(a.jacobian + r * j0 + c * j1) = AT2(a.joint, r, c) - moment[r];
            *(double *)(a.jacobian + (r + 3) * j0 + c * j1) = w[r] * length;
        }
    }
    pose_row(PyArray_BYTES(a.rotation), PyArray_STRIDES(a.rotation)[0], PyArray_STRIDES(a.rotation)[1],
             PyArray_BYTES(a.translation), PyArray_STRIDES(a.translation)[0], a.goal, a.goal_strides[0],
             a.goal_strides[1], length, (double *)a.x_row, a.x_stride, (double *)a.x_d_row, a.x_d_stride);
    result = Py_None;
    Py_INCREF(result);
done:
    Py_XDECREF(a.joint);
    Py_XDECREF(a.rotation);
    Py_XDECREF(a.translation);
    Py_XDECREF(a.columns);
    Py_XDECREF(a.target);
    return result;
}
