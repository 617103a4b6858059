/*
 * The baselines' laws (twins of kernels/numpy_pinv.py), for an m x N task
 * Jacobian J, 1 <= m <= MAX_TASK (3 for the tip position, 6 for the pose),
 * and joint weights w (D = diag(1 / w); identity without them):
 *   - the SVD route: a one-sided (Hestenes) Jacobi SVD of B = (J D^1/2)^T,
 *     N x m: rotations of pairs of its columns until they are orthogonal,
 *     B V = [b_0 .. b_m-1] with sigma_i = |b_i|; then
 *     (J D^1/2)^+ v = sum_i b_i (V_i . v) / sigma_i^2, singular values
 *     sigma_i <= rcond * sigma_max dropped as the numpy tier's SVD (LAPACK's
 *     dgesdd) drops them, or sigma_i / (sigma_i^2 + d^2) when damped. Work:
 *     a few sweeps of m (m - 1) / 2 column pairs, O(N) each; no squared
 *     condition number (for m > 3 with the savings of svd_solve_tracked);
 *   - the QR route (m > 3, undamped): a Householder QR of B = Q R and
 *     Q R^-T v, where R proves that the SVD route would drop no singular
 *     value (qr_route says how); the SVD route answers elsewhere;
 *   - the Cholesky route: the normal equations (J D J^T + d^2 I) y = v by an
 *     m x m Cholesky factorisation, dtheta = D J^T y; where the matrix is not
 *     numerically positive definite (a pivot <= 0) the SVD route answers.
 *
 * Every sum runs in index order starting from its first term (or from 0.0
 * where the 3-D kernel did), the Cholesky factor is built row by row, and for
 * m <= 3 the Jacobi pairs are visited (0, 1), (0, 2), (1, 2) with all three
 * dot products per pair (svd_solve): for m = 3 this is, operation for
 * operation, the 3 x 3 kernel the paper's Tables III/IV were measured with
 * (tests/test_kernel_m3.py compares its recorded outputs bit for bit). For
 * m > 3, svd_solve_tracked does the same work in less time (its comment says how).
 */
#define NO_IMPORT_ARRAY
#include "_snac.h"

/*
 * b = B = (J D^1/2)^T, column-major (m columns of nq): the matrix both SVD routes
 * orthogonalise and the QR route factors; roots (NULL: not kept) receives sqrt(w_k),
 * 1 without weights, the D_k^-1/2 the QR route divides its step by.
 */
static void
scaled_transpose(const int m, PyArrayObject *J, PyArrayObject *weights, double *b, double *roots)
{
    npy_intp nq = PyArray_DIM(J, 1);
    for (npy_intp k = 0; k < nq; ++k) {
        double root = weights == NULL ? 1.0 : sqrt(AT1(weights, k)), scale = weights == NULL ? 1.0 : 1.0 / root;
        if (roots != NULL) {
            roots[k] = root;
        }
        for (int i = 0; i < m; ++i) {
            b[i * nq + k] = AT2(J, i, k) * scale;
        }
    }
}

/*
 * The end of both SVD routes: out[k] = base[k] + sqrt(D_k) sum_i c_i b_ik
 * (base NULL: 0) with sigma_i = |b_i| and c_i = u_i / sigma_i^2, u_i = V_i . v,
 * dropped (0) where sigma_i <= rcond * sigma_max; u_i / (sigma_i^2 + d^2) when damped.
 */
static void
svd_finish(const int m, npy_intp nq, const double *b, const double *u, PyArrayObject *weights, double damping_sq,
           double rcond, const double *base, double *out)
{
    double sigma_sq[MAX_TASK], top = 0.0, coefficient[MAX_TASK];
    for (int i = 0; i < m; ++i) {
        double sum = 0.0;
        for (npy_intp k = 0; k < nq; ++k) {
            sum += b[i * nq + k] * b[i * nq + k];
        }
        sigma_sq[i] = sum;
        top = sum > top ? sum : top;
    }
    double cutoff = rcond * sqrt(top);
    for (int i = 0; i < m; ++i) {
        if (damping_sq != 0.0) {
            coefficient[i] = u[i] / (sigma_sq[i] + damping_sq);
        }
        else {
            coefficient[i] = sqrt(sigma_sq[i]) > cutoff ? u[i] / sigma_sq[i] : 0.0;
        }
    }
    for (npy_intp k = 0; k < nq; ++k) {
        double value = coefficient[0] * b[k];
        for (int i = 1; i < m; ++i) {
            value += coefficient[i] * b[i * nq + k];
        }
        if (weights != NULL) {
            value = value / sqrt(AT1(weights, k));
        }
        out[k] = base == NULL ? value : base[k] + value;
    }
}

/*
 * out[k] = base[k] + sqrt(D_k) sum_i c_i b_ik (base NULL: 0), from the
 * one-sided Jacobi SVD of B = (J D^1/2)^T held column-major in b (m columns of nq).
 */
static void
svd_solve(const int m, PyArrayObject *J, PyArrayObject *weights, double damping_sq, double rcond,
          const double *v, double *b, const double *base, double *out)
{
    npy_intp nq = PyArray_DIM(J, 1);
    scaled_transpose(m, J, weights, b, NULL);
    double V[MAX_TASK][MAX_TASK];
    for (int i = 0; i < m; ++i) {
        for (int j = 0; j < m; ++j) {
            V[i][j] = i == j ? 1.0 : 0.0;
        }
    }
    const double tolerance = (double)nq * 2.220446049250313e-16;
    for (int sweep = 0; sweep < 64; ++sweep) {
        int rotated = 0;
        for (int p = 0; p < m - 1; ++p) {
            for (int q = p + 1; q < m; ++q) {
                double *bp = b + p * nq, *bq = b + q * nq;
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
                double t = fabs(zeta) > 1e150
                               ? 0.5 / zeta
                               : (zeta >= 0.0 ? 1.0 : -1.0) / (fabs(zeta) + sqrt(1.0 + zeta * zeta));
                double c = 1.0 / sqrt(1.0 + t * t), s = c * t;
                for (npy_intp k = 0; k < nq; ++k) {
                    double x = bp[k], y = bq[k];
                    bp[k] = c * x - s * y;
                    bq[k] = s * x + c * y;
                }
                for (int k = 0; k < m; ++k) {
                    double x = V[k][p], y = V[k][q];
                    V[k][p] = c * x - s * y;
                    V[k][q] = s * x + c * y;
                }
            }
        }
        if (!rotated) {
            break;
        }
    }
    double projection[MAX_TASK];
    for (int i = 0; i < m; ++i) {
        double sum = V[0][i] * v[0];
        for (int j = 1; j < m; ++j) {
            sum += V[j][i] * v[j];
        }
        projection[i] = sum;
    }
    svd_finish(m, nq, b, projection, weights, damping_sq, rcond, base, out);
}

/*
 * The round-robin schedule of the m (m - 1) / 2 column pairs: rounds of
 * disjoint pairs (the circle method: column 0 fixed, the others turning; a
 * column sits out a round when m is odd). Returns the number of rounds.
 */
static int
round_robin(const int m, int pairs[MAX_TASK][MAX_TASK / 2][2], int *per_round)
{
    int players[MAX_TASK + 1], n = m + (m % 2);
    for (int i = 0; i < n; ++i) {
        players[i] = i < m ? i : -1; /* -1: the bye of an odd m */
    }
    for (int round = 0; round < n - 1; ++round) {
        int count = 0;
        for (int i = 0; i < n / 2; ++i) {
            int a = players[i], b = players[n - 1 - i];
            if (a >= 0 && b >= 0) {
                pairs[round][count][0] = a < b ? a : b;
                pairs[round][count][1] = a < b ? b : a;
                ++count;
            }
        }
        per_round[round] = count;
        int last = players[n - 1];
        for (int i = n - 1; i > 1; --i) {
            players[i] = players[i - 1];
        }
        players[1] = last;
    }
    return n - 1;
}

/*
 * svd_solve for m > 3: the same rotations, stopping rule and cutoff at less
 * cost, which only changes the rounding:
 *   - the pairs are visited in round-robin order, each round's pairs disjoint,
 *     so that their dot products and rotation parameters (square roots and
 *     divisions: the long-latency part) proceed side by side; a round of fewer
 *     than 3 pairs (m = 4, 5) pairs a zero column with itself for the others;
 *   - the rotation's parameters take two square roots and one division in a
 *     chain (the comment in the loop derives them), not two and three;
 *   - the squared column norms are computed at each sweep's start and
 *     carried through its rotations (|b_p'|^2 = |b_p|^2 - t gamma,
 *     |b_q'|^2 = |b_q|^2 + t gamma, exact for the rotation that zeroes gamma),
 *     so a pair costs one dot product instead of three. (Carried over whole
 *     runs they lose their accuracy to cancellation on badly scaled weighted
 *     Jacobians, whose sweeps then stall: hence the fresh start each sweep.)
 *   - the stopping test compares squares (no square root);
 *   - u = V^T v is rotated along instead of V (4 flops a rotation, not 4 m).
 * The singular values of the cutoff are computed from the final columns, as
 * in svd_solve. (m <= 3 keeps svd_solve: the 3-D figures' arithmetic.)
 */
static void
svd_solve_tracked(const int m, PyArrayObject *J, PyArrayObject *weights, double damping_sq, double rcond,
                  const double *v, double *b, const double *base, double *out)
{
    npy_intp nq = PyArray_DIM(J, 1);
    scaled_transpose(m, J, weights, b, NULL);
    int pairs[MAX_TASK][MAX_TASK / 2][2], per_round[MAX_TASK];
    const int rounds = round_robin(m, pairs, per_round);
    double *zero = b + m * nq; /* the caller's b has room for one more column */
    for (npy_intp k = 0; k < nq; ++k) {
        zero[k] = 0.0;
    }
    double u[MAX_TASK], norm_sq[MAX_TASK];
    for (int i = 0; i < m; ++i) {
        u[i] = v[i];
    }
    const double tolerance = (double)nq * 2.220446049250313e-16;
    const double tolerance_sq = tolerance * tolerance;
    for (int sweep = 0; sweep < 64; ++sweep) {
        for (int i = 0; i < m; ++i) {
            double sum = 0.0;
            for (npy_intp k = 0; k < nq; ++k) {
                sum += b[i * nq + k] * b[i * nq + k];
            }
            norm_sq[i] = sum;
        }
        int rotated = 0;
        for (int round = 0; round < rounds; ++round) {
            const int count = per_round[round];
            double gamma[MAX_TASK / 2] = {0.0, 0.0, 0.0}, c[MAX_TASK / 2], s[MAX_TASK / 2], t[MAX_TASK / 2];
            int turn[MAX_TASK / 2];
            /* Three accumulators side by side; a round of fewer pairs reads a zero column pair. */
            const double *p0 = b + pairs[round][0][0] * nq, *q0 = b + pairs[round][0][1] * nq;
            const double *p1 = count > 1 ? b + pairs[round][1][0] * nq : zero;
            const double *q1 = count > 1 ? b + pairs[round][1][1] * nq : zero;
            const double *p2 = count > 2 ? b + pairs[round][2][0] * nq : zero;
            const double *q2 = count > 2 ? b + pairs[round][2][1] * nq : zero;
            for (npy_intp k = 0; k < nq; ++k) {
                gamma[0] += p0[k] * q0[k];
                gamma[1] += p1[k] * q1[k];
                gamma[2] += p2[k] * q2[k];
            }
            for (int r = 0; r < count; ++r) {
                double alpha = norm_sq[pairs[round][r][0]], beta = norm_sq[pairs[round][r][1]];
                turn[r] = gamma[r] * gamma[r] > tolerance_sq * (alpha * beta);
                if (!turn[r]) {
                    continue; /* orthogonal to working precision (or a zero column) */
                }
                /*
                 * The same rotation as svd_solve's (t = tan of the smaller angle that
                 * zeroes gamma), with d = beta - alpha and g = 2 gamma written as
                 * t = sign(d) g / h, h = |d| + sqrt(d^2 + g^2), c = h / w, s = sign(d) g / w,
                 * w = sqrt(h^2 + g^2): three long-latency operations in a chain, not five.
                 * Where the squares would overflow, the zeta form answers.
                 */
                double d = beta - alpha, g = 2.0 * gamma[r], signed_g = d >= 0.0 ? g : -g;
                double h = fabs(d) + sqrt(d * d + g * g), w = sqrt(h * h + g * g);
                if (isfinite(w)) {
                    double inverse = 1.0 / w;
                    t[r] = signed_g / h;
                    c[r] = h * inverse;
                    s[r] = signed_g * inverse;
                }
                else {
                    double zeta = d / g;
                    t[r] = fabs(zeta) > 1e150 ? 0.5 / zeta
                                              : (zeta >= 0.0 ? 1.0 : -1.0) / (fabs(zeta) + sqrt(1.0 + zeta * zeta));
                    c[r] = 1.0 / sqrt(1.0 + t[r] * t[r]);
                    s[r] = c[r] * t[r];
                }
            }
            for (int r = 0; r < count; ++r) {
                if (!turn[r]) {
                    continue;
                }
                rotated = 1;
                const int p = pairs[round][r][0], q = pairs[round][r][1];
                double *restrict bp = b + p * nq, *restrict bq = b + q * nq;
                for (npy_intp k = 0; k < nq; ++k) {
                    double x = bp[k], y = bq[k];
                    bp[k] = c[r] * x - s[r] * y;
                    bq[k] = s[r] * x + c[r] * y;
                }
                norm_sq[p] = norm_sq[p] - t[r] * gamma[r];
                norm_sq[q] = norm_sq[q] + t[r] * gamma[r];
                double x = u[p], y = u[q];
                u[p] = c[r] * x - s[r] * y;
                u[q] = s[r] * x + c[r] * y;
            }
        }
        if (!rotated) {
            break;
        }
    }
    svd_finish(m, nq, b, u, weights, damping_sq, rcond, base, out);
}

/* A = J D J^T + damping_sq I (m x m, both triangles); D from `weights` (NULL: identity). */
SPECIALISED void
normal_matrix(const int m, PyArrayObject *J, PyArrayObject *weights, double damping_sq,
              double A[MAX_TASK][MAX_TASK])
{
    npy_intp nq = PyArray_DIM(J, 1);
    for (int i = 0; i < m; ++i) {
        for (int j = 0; j < m; ++j) {
            A[i][j] = 0.0;
        }
    }
    for (npy_intp k = 0; k < nq; ++k) {
        double d = weights == NULL ? 1.0 : 1.0 / AT1(weights, k);
        double c[MAX_TASK];
        for (int i = 0; i < m; ++i) {
            c[i] = AT2(J, i, k);
        }
        for (int i = 0; i < m; ++i) {
            double s = c[i] * d;
            for (int j = i; j < m; ++j) {
                A[i][j] += s * c[j];
            }
        }
    }
    for (int i = 1; i < m; ++i) {
        for (int j = 0; j < i; ++j) {
            A[i][j] = A[j][i];
        }
    }
    for (int i = 0; i < m; ++i) {
        A[i][i] += damping_sq;
    }
}

/*
 * y = A^-1 v by Cholesky (A = L L^T, L row by row); 0, or -1 when a pivot is
 * not positive (A not numerically positive definite).
 */
SPECIALISED int
cholesky_solve(const int m, double A[MAX_TASK][MAX_TASK], const double *v, double *y)
{
    double L[MAX_TASK][MAX_TASK], z[MAX_TASK];
    for (int i = 0; i < m; ++i) {
        for (int j = 0; j < i; ++j) {
            double s = A[i][j];
            for (int k = 0; k < j; ++k) {
                s -= L[i][k] * L[j][k];
            }
            L[i][j] = s / L[j][j];
        }
        double pivot = A[i][i];
        for (int k = 0; k < i; ++k) {
            pivot -= L[i][k] * L[i][k];
        }
        if (!(pivot > 0.0)) {
            return -1;
        }
        L[i][i] = sqrt(pivot);
    }
    for (int i = 0; i < m; ++i) {
        double s = v[i];
        for (int k = 0; k < i; ++k) {
            s -= L[i][k] * z[k];
        }
        z[i] = s / L[i][i];
    }
    for (int i = m - 1; i >= 0; --i) {
        double s = z[i];
        for (int k = i + 1; k < m; ++k) {
            s -= L[k][i] * y[k];
        }
        y[i] = s / L[i][i];
    }
    return 0;
}

/*
 * The position task's 3 x 3 normal matrix and Cholesky solve, as the 3-D kernel had them: six
 * named accumulators the compiler keeps in registers (the m x m loops keep theirs in memory,
 * 10 % slower at m = 3). The same arithmetic as normal_matrix and cholesky_solve at m = 3.
 */
/* A = J D J^T + damping_sq I; D from `weights` (NULL: identity). */
static void
normal_matrix3(PyArrayObject *J, PyArrayObject *weights, double damping_sq, double A[3][3])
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
cholesky_solve3(double A[3][3], const double v[3], double y[3])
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
 * The SVD route with its work array: on the stack up to SMALL_NQ joints, else
 * on the heap. A function of its own, so that the Cholesky route's frame
 * stays small (a large frame costs a stack probe per page on hardened builds).
 * 0, or -1 with MemoryError set.
 */
static int
svd_route(const int m, PyArrayObject *J, PyArrayObject *weights, double damping_sq, double rcond, const double *v,
          const double *base, double *out)
{
    npy_intp nq = PyArray_DIM(J, 1);
    double small[(MAX_TASK + 1) * SMALL_NQ]; /* m columns and a zero one (svd_solve_tracked) */
    double *b = nq <= SMALL_NQ ? small : (double *)PyMem_Malloc((size_t)(m + 1) * (size_t)nq * sizeof(double));
    if (b == NULL) {
        PyErr_NoMemory();
        return -1;
    }
    if (m <= 3) {
        svd_solve(m, J, weights, damping_sq, rcond, v, b, base, out);
    }
    else {
        svd_solve_tracked(m, J, weights, damping_sq, rcond, v, b, base, out);
    }
    if (b != small) {
        PyMem_Free(b);
    }
    return 0;
}

/*
 * The QR route, for m > 3 and undamped (m = 3 keeps the paper's arithmetic): a
 * Householder QR of B = (J D^1/2)^T = Q R (N x m, N <= SMALL_NQ; D = W^-1 the
 * inverse joint weights, I without), then D J^T (J D J^T)^-1 v = D^1/2 B (B^T B)^-1 v
 * = D^1/2 Q R^-T v. Taken only where R proves that
 * the SVD route would keep every singular value: sigma_max <= |R|_F and
 * sigma_min >= 1 / |R^-1|_F, so |R|_F |R^-1|_F <= 1 / (2 rcond) gives
 * sigma_min >= 2 rcond sigma_max. The rounding of R and of the SVD's singular
 * values (about N m eps sigma_max each) is far inside that factor 2 for
 * rcond >= QR_MIN_RCOND, so both routes make the same decision (keep all) and
 * give the same step to rounding (eps kappa: no normal equations). Joint weights
 * near a limit span decades and make B ill-conditioned; there the proof fails
 * and the SVD route answers. 1 when it
 * declines (near-singular, rank-deficient, many joints or a tiny rcond): the
 * SVD route answers; 0 when `out` holds the step.
 */
#define QR_MIN_RCOND 1e-12

static int
qr_route(const int m, PyArrayObject *J, PyArrayObject *weights, double rcond, const double *v, const double *base,
         double *out)
{
    const npy_intp nq = PyArray_DIM(J, 1);
    if (nq < m || nq > SMALL_NQ || !(rcond >= QR_MIN_RCOND)) {
        return 1;
    }
    double b[MAX_TASK * SMALL_NQ], R[MAX_TASK][MAX_TASK], beta[MAX_TASK], roots[SMALL_NQ];
    scaled_transpose(m, J, weights, b, roots);
    for (int j = 0; j < m; ++j) {
        /* The reflector of column j below row j, kept in place: x - alpha e_j, beta = 2 / |x - alpha e_j|^2. */
        double *x = b + j * nq, norm_sq = 0.0;
        for (npy_intp k = j; k < nq; ++k) {
            norm_sq += x[k] * x[k];
        }
        double norm = sqrt(norm_sq);
        if (!(norm > 0.0 && norm_sq < 1e300)) {
            return 1;
        }
        double alpha = x[j] >= 0.0 ? -norm : norm;
        beta[j] = 1.0 / (norm_sq + fabs(x[j]) * norm);
        x[j] -= alpha;
        R[j][j] = alpha;
        for (int c = j + 1; c < m; ++c) {
            double *y = b + c * nq, dot = 0.0;
            for (npy_intp k = j; k < nq; ++k) {
                dot += x[k] * y[k];
            }
            dot *= beta[j];
            for (npy_intp k = j; k < nq; ++k) {
                y[k] -= dot * x[k];
            }
            R[j][c] = y[j];
        }
    }
    /* |R|_F |R^-1|_F, R^-1 column by column (back substitution). */
    double fro = 0.0, inverse_fro = 0.0;
    for (int c = 0; c < m; ++c) {
        double column[MAX_TASK];
        for (int i = c; i >= 0; --i) {
            double sum = i == c ? 1.0 : 0.0;
            for (int k = i + 1; k <= c; ++k) {
                sum -= R[i][k] * column[k];
            }
            column[i] = sum / R[i][i];
            inverse_fro += column[i] * column[i];
            fro += R[i][c] * R[i][c];
        }
    }
    if (!(sqrt(fro * inverse_fro) <= 0.5 / rcond)) {
        return 1;
    }
    /* z = R^-T v (forward substitution), y = Q [z; 0] = H_0 ... H_m-1 [z; 0]. */
    double y[SMALL_NQ];
    for (int i = 0; i < m; ++i) {
        double sum = v[i];
        for (int k = 0; k < i; ++k) {
            sum -= R[k][i] * y[k];
        }
        y[i] = sum / R[i][i];
    }
    for (npy_intp k = m; k < nq; ++k) {
        y[k] = 0.0;
    }
    for (int j = m - 1; j >= 0; --j) {
        const double *x = b + j * nq;
        double dot = 0.0;
        for (npy_intp k = j; k < nq; ++k) {
            dot += x[k] * y[k];
        }
        dot *= beta[j];
        for (npy_intp k = j; k < nq; ++k) {
            y[k] -= dot * x[k];
        }
    }
    for (npy_intp k = 0; k < nq; ++k) {
        double value = weights == NULL ? y[k] : y[k] / roots[k];
        out[k] = base == NULL ? value : base[k] + value;
    }
    return 0;
}

/*
 * out = base + D J^T (J D J^T + damping_sq I)^+ v (base NULL: 0): by Cholesky if
 * asked or damped, else (or where Cholesky fails) by the SVD route. 0, or -1
 * with MemoryError set.
 */
SPECIALISED int
task_solve(const int m, PyArrayObject *J, PyArrayObject *weights, double damping_sq, double rcond, int cholesky,
           const double *v, const double *base, double *out)
{
    npy_intp nq = PyArray_DIM(J, 1);
    if (cholesky || damping_sq != 0.0) {
        double A[MAX_TASK][MAX_TASK], A3[3][3], y[MAX_TASK];
        int solved;
        if (m == 3) {
            normal_matrix3(J, weights, damping_sq, A3);
            solved = cholesky_solve3(A3, v, y);
        }
        else {
            normal_matrix(m, J, weights, damping_sq, A);
            solved = cholesky_solve(m, A, v, y);
        }
        if (solved == 0) {
            for (npy_intp k = 0; k < nq; ++k) {
                double value = y[0] * AT2(J, 0, k);
                for (int i = 1; i < m; ++i) {
                    value += y[i] * AT2(J, i, k);
                }
                if (weights != NULL) {
                    value = value / AT1(weights, k);
                }
                out[k] = base == NULL ? value : base[k] + value;
            }
            return 0;
        }
    }
    if (m > 3 && damping_sq == 0.0 && qr_route(m, J, weights, rcond, v, base, out) == 0) {
        return 0;
    }
    return svd_route(m, J, weights, damping_sq, rcond, v, base, out);
}

/*
 * task_solve with m a constant where it is the position's 3 or the pose's 6
 * (the small loops then unroll), the same arithmetic either way.
 */
static int
task_solve_m(int m, PyArrayObject *J, PyArrayObject *weights, double damping_sq, double rcond, int cholesky,
             const double *v, const double *base, double *out)
{
    return BY_TASK_DIM(m, task_solve, J, weights, damping_sq, rcond, cholesky, v, base, out);
}

/*
 * The task step v = gain * (x_d - x) from args[0..2] (x, x_d, gain; m = the
 * length of x, 1 <= m <= MAX_TASK) and J (m x nq, float64) from args[3]; m
 * and nq in *m, *nq. -1 with an exception set on failure; *J is a new
 * reference (or NULL).
 */
static int
task_and_jacobian(PyObject *const *args, double v[MAX_TASK], PyArrayObject **J, int *m, npy_intp *nq)
{
    double gain;
    *J = NULL;
    if (as_double(args[2], &gain) < 0) {
        return -1;
    }
    PyArrayObject *x = as_doubles(args[0], 1, "x");
    if (x == NULL) {
        return -1;
    }
    if (PyArray_DIM(x, 0) < 1 || PyArray_DIM(x, 0) > MAX_TASK) {
        PyErr_Format(PyExc_ValueError, "x must have length 1 to %d (the task's dimension), got %zd", MAX_TASK,
                     (Py_ssize_t)PyArray_DIM(x, 0));
        Py_DECREF(x);
        return -1;
    }
    *m = (int)PyArray_DIM(x, 0);
    PyArrayObject *x_d = as_doubles(args[1], 1, "x_d");
    if (x_d == NULL || check_length(x_d, *m, "x_d") < 0) {
        Py_DECREF(x);
        Py_XDECREF(x_d);
        return -1;
    }
    for (int i = 0; i < *m; ++i) {
        v[i] = gain * (AT1(x_d, i) - AT1(x, i));
    }
    Py_DECREF(x);
    Py_DECREF(x_d);
    *J = as_doubles(args[3], 2, "J");
    if (*J == NULL) {
        return -1;
    }
    if (PyArray_DIM(*J, 0) != *m || PyArray_DIM(*J, 1) < 1) {
        PyErr_Format(PyExc_ValueError, "J must have %d rows and at least 1 column, got shape (%zd, %zd)", *m,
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
 * damped least-squares and weighted least-norm laws, for a task of any
 * dimension m <= 6 (the length of x).
 */
PyObject *
snac_task_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (check_nargs("task_step", nargs, 8) < 0) {
        return NULL;
    }
    PyObject *result = NULL;
    PyArrayObject *J = NULL, *weights = NULL;
    npy_intp nq;
    int m, cholesky;
    double damping_sq, rcond, v[MAX_TASK];
    if (as_double(args[5], &damping_sq) < 0 || as_double(args[6], &rcond) < 0 ||
        (cholesky = PyObject_IsTrue(args[7])) < 0) {
        return NULL;
    }
    if (task_and_jacobian(args, v, &J, &m, &nq) < 0 || as_weights(args[4], nq, &weights) < 0) {
        goto done;
    }
    result = PyArray_SimpleNew(1, &nq, NPY_DOUBLE);
    if (result != NULL && task_solve_m(m, J, weights, damping_sq, rcond, cholesky, v, NULL,
                                       (double *)PyArray_DATA((PyArrayObject *)result)) < 0) {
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
 * v = gain (x_d - x), for a task of any dimension m <= 6.
 */
PyObject *
snac_nullspace_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (check_nargs("nullspace_step", nargs, 10) < 0) {
        return NULL;
    }
    PyObject *result = NULL;
    PyArrayObject *table = NULL, *q = NULL, *J = NULL;
    npy_intp nq, nj;
    int m, cholesky;
    double k0, limit, rcond, v[MAX_TASK];
    if (as_double(args[6], &k0) < 0 || as_double(args[7], &limit) < 0 || as_double(args[8], &rcond) < 0 ||
        (cholesky = PyObject_IsTrue(args[9])) < 0) {
        return NULL;
    }
    if (task_and_jacobian(args, v, &J, &m, &nj) < 0 || snac_table_and_q(args + 4, &table, &q, &nq) < 0) {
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
    double r[MAX_TASK];
    for (int i = 0; i < m; ++i) {
        double Jz = 0.0;
        for (npy_intp k = 0; k < nq; ++k) {
            Jz += AT2(J, i, k) * z[k];
        }
        r[i] = v[i] - Jz;
    }
    if (task_solve_m(m, J, NULL, 0.0, rcond, cholesky, r, z, z) < 0) {
        Py_CLEAR(result);
    }
done:
    Py_XDECREF(table);
    Py_XDECREF(q);
    Py_XDECREF(J);
    return result;
}
