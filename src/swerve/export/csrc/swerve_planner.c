/* swerve_planner.c: the evasive-steering planner (paper section III) as dependency-free C99.
 *
 * A function-for-function translation of swerve.planning.kernels (numba): layout, segments,
 * closed_form, properties, polygons, clearance, algorithm, braking, plan. Each function below
 * carries the name of its Python original and the paper equation / section it implements; the
 * arithmetic is the original's, operation for operation and in the same order (min and max as
 * Python's: the first argument unless the second compares strictly beyond it, so NaN handling
 * is the same), so that a plan agrees with the numba one to rounding.
 *
 * Speed without another answer (`swerve bench plan --impl c`): what does not change is not
 * computed again (a solve's target-free part for the same period, swerve_solve_memo; one sin and
 * cos per point; a polygon's edges only once a footprint reaches it), a value is computed only
 * when a test needs it (t_mono's Newton search, sw_tmono), and a few tests are decided first by
 * bounds that clear them with SW_Y_SLACK (1e-6 m) to spare against rounding (the computed y is
 * within ~1e-13 m of the true one), the exact value otherwise (judge's road check,
 * band_misses; rows_band bounds y and psi over a window from the manoeuvre rows' start values,
 * no trigonometry): every decision, and so every output, is the original's (bit for bit on the
 * tests' cases). A candidate's prefix rows are written once a side, its r_ends only when a
 * station interval needs them, and the answer's solve is the search's (not repeated).
 *
 * Frame (relative): t = 0 is the planning instant, s = 0 the ego front bumper at t = 0, y
 * lateral (left +); the ego footprint centre is at (v t - L/2, y(t)), heading psi(t) relative to
 * the road (small-angle Frenet model of eq. 16): psi' = v (rho - kappa), y' = v psi. A path is a
 * table of rows [t_k, D_k, a, b, c, w, psi_k, y_k] (SWERVE_C_*), flat, row-major.
 *
 * C99; only <math.h>, <stdint.h>, <stdbool.h>, <stddef.h>; no heap, no recursion, no I/O, no
 * state at file scope.
 */
#include "swerve_planner.h"

#include <math.h>

#define NCOL SWERVE_NCOL
#define C_T SWERVE_C_T
#define C_D SWERVE_C_D
#define C_A SWERVE_C_A
#define C_B SWERVE_C_B
#define C_C SWERVE_C_C
#define C_W SWERVE_C_W
#define C_PSI SWERVE_C_PSI
#define C_Y SWERVE_C_Y
#define MAXV SWERVE_MAXV
#define PMETA SWERVE_PMETA
#define STACK SWERVE_STACK
#define T_CAP SWERVE_T_CAP
#define PIECE_S SWERVE_PIECE_S
#define HEAD SWERVE_HEAD
#define SIDE_OUT SWERVE_SIDE_OUT
#define OBS_OUT SWERVE_OBS_OUT
#define OBS0 SWERVE_OBS0
#define ON SWERVE_OBS_N

/* element c of row k of a path table, of polygon j's vertex row i, of polygon j's meta */
#define SG(s, k, c) ((s)[(k) * NCOL + (c)])
#define PV(P, j, i, c) ((P)[((j) * MAXV + (i)) * 6 + (c)])
#define MT(m, j, c) ((m)[(j) * PMETA + (c)])
/* the first spare row of a polygon (a swept octagon has at most 10 vertices): build_poly's
 * arguments for the vertices (poly_edges) */
#define POLY_ARGS 10

#define SW_PI 3.141592653589793
#define SW_2PI 6.283185307179586
#define SW_SQRT2 1.4142135623730951
#define SW_SQRT_HALF 0.7071067811865476
#define SW_SQ2M1 0.41421356237309515 /* polygons.py SQ2M1 = sqrt(2) - 1 */
#define SW_INF ((double)INFINITY)
#define SW_NAN ((double)NAN)

/* the S_* scalars of one side's problem (algorithm.py) */
enum {
    S_T0, S_Y0, S_PSI0, S_R0, S_V, S_R1, S_R2,
    S_YS, S_LE, S_WE, S_TOL, S_YLO, S_YHI, S_RATE,
    S_TMIN, S_TSTEP, S_THI, S_YROAD, S_YSH, S_YSTEP,
    S_PREPMIN, S_PREPMAX, S_PSICAP
};

typedef char sw_prefix_fits_the_stack_reserve[
    (SWERVE_MAX_PREFIX >= 1 && SWERVE_MAX_ROWS <= 64) ? 1 : -1];
typedef char sw_side_n_matches[(S_PSICAP + 1 == SWERVE_SIDE_N) ? 1 : -1];
typedef char sw_poly_args_fit[(POLY_ARGS + 2 <= MAXV) ? 1 : -1];

/* ================================================================== helpers */

/* Python's (and numba's) min(a, b) of floats: b only if b < a (NaN: see the file comment). */
static double fmin_py(double a, double b)
{
    return b < a ? b : a;
}

/* Python's (and numba's) max(a, b) of floats: b only if b > a. */
static double fmax_py(double a, double b)
{
    return b > a ? b : a;
}

/* Python's min(a, b) of integers. */
static int imin_py(int a, int b)
{
    return b < a ? b : a;
}

/* Python's max(a, b) of integers. */
static int imax_py(int a, int b)
{
    return b > a ? b : a;
}

/* The cube x ** 3 as numba computes an integer power: x * (x * x). */
static double cube(double x)
{
    return x * (x * x);
}

/* ================================================================== segments.py */

static inline void seg_integrals_sc(double a, double b, double c, double w, double tau,
                                    double s, double co, double *i1, double *i2);

/* seg_integrals: (int r, double int r) over [0, tau] for r = a sin(w t) + b cos(w t) + c
 * (docs/paper.md: the closed form of eq. 16). */
static inline void seg_integrals(double a, double b, double c, double w, double tau, double *i1,
                                 double *i2)
{
    if (w == 0.0) {
        *i1 = c * tau;
        *i2 = 0.5 * c * tau * tau;
        return;
    }
    seg_integrals_sc(a, b, c, w, tau, sin(w * tau), cos(w * tau), i1, i2);
}

/* seg_integrals_sc: seg_integrals of a sinusoid row (w != 0) given s = sin(w tau), co =
 * cos(w tau), so that a caller that also needs r at tau (eq. 15) computes them once. */
static inline void seg_integrals_sc(double a, double b, double c, double w, double tau,
                                    double s, double co, double *i1, double *i2)
{
    double iw = 1.0 / w;
    *i1 = (a * (1.0 - co) + b * s) * iw + c * tau;
    *i2 = a * (tau - s * iw) * iw + b * (1.0 - co) * iw * iw + 0.5 * c * tau * tau;
}

/* seg_psi_r: (psi, r) at tau into a row (psi_k its start heading; eq. 15-16) with one sin and
 * one cos: the values psi_seg and seg_r give. */
static inline void seg_psi_r(double a, double b, double c, double w, double psi_k, double v,
                             double tau, double *psi, double *r)
{
    double i1, i2, s, co;
    if (w == 0.0) {
        i1 = c * tau;
        *psi = psi_k + v * i1;
        *r = c;
        return;
    }
    s = sin(w * tau);
    co = cos(w * tau);
    seg_integrals_sc(a, b, c, w, tau, s, co, &i1, &i2);
    *psi = psi_k + v * i1;
    *r = a * s + b * co + c;
}

/* seg_r: relative curvature of a segment at tau (the sinusoidal curvature of eq. 15). */
static inline double seg_r(double a, double b, double c, double w, double tau)
{
    if (w == 0.0) {
        return c;
    }
    return a * sin(w * tau) + b * cos(w * tau) + c;
}

/* locate: index of the segment holding t (the first one for t < 0, the tail past the end). */
static inline int locate(const double *segs, int n, double t)
{
    int k;
    for (k = 0; k < n - 1; k++) {
        if (t < SG(segs, k, C_T) + SG(segs, k, C_D)) {
            return k;
        }
    }
    return n - 1;
}

/* state_at: (y, psi, r) of a path at time t, closed form (eq. 16, small angle). */
static inline void state_at(const double *segs, int n, double v, double t, double *y,
                            double *psi, double *r)
{
    int k = locate(segs, n, t);
    double tau = t - SG(segs, k, C_T);
    double a = SG(segs, k, C_A);
    double b = SG(segs, k, C_B);
    double c = SG(segs, k, C_C);
    double w = SG(segs, k, C_W);
    double i1, i2, psi_k, s, co;
    if (w == 0.0) {
        i1 = c * tau;
        i2 = 0.5 * c * tau * tau;
        *r = c;
    } else { /* one sin and one cos for the integrals and r (seg_integrals, seg_r) */
        s = sin(w * tau);
        co = cos(w * tau);
        seg_integrals_sc(a, b, c, w, tau, s, co, &i1, &i2);
        *r = a * s + b * co + c;
    }
    psi_k = SG(segs, k, C_PSI);
    *y = SG(segs, k, C_Y) + v * psi_k * tau + v * v * i2;
    *psi = psi_k + v * i1;
}

/* end_state: (y, psi) at the end of the eq. (15) manoeuvre, first quarter rho0 -> rho1
 * (relative): the closed form of its six segments (docs/paper.md; T5 carries -rho2, misprint
 * 1). */
static inline void end_state(double y0, double psi0, double r0, double v, double T, double r1,
                             double r2, double T12, double T22, double *y_end, double *psi_end)
{
    double q = 0.25 * T;
    double iw = T / SW_2PI;
    double a1 = r1 - r0;
    double i1 = a1 * iw + r0 * q;
    double j1 = a1 * (q - iw) * iw + 0.5 * r0 * q * q;
    double i2 = r1 * T12;
    double j2 = 0.5 * r1 * T12 * T12;
    double i3 = r1 * iw;
    double j3 = r1 * iw * iw;
    double i4 = -r2 * iw;
    double j4 = -r2 * (q - iw) * iw;
    double i5 = -r2 * T22;
    double j5 = -0.5 * r2 * T22 * T22;
    double i6 = -r2 * iw;
    double j6 = -r2 * iw * iw;
    double p0 = psi0 / v;
    double d6 = q;
    double d5 = T22 + d6;
    double d4 = q + d5;
    double d3 = q + d4;
    double d2 = T12 + d3;
    double t_end = q + d2;
    double s = (p0 * t_end + i1 * d2 + i2 * d3 + i3 * d4 + i4 * d5 + i5 * d6
                + j1 + j2 + j3 + j4 + j5 + j6);
    *y_end = y0 + v * v * s;
    *psi_end = psi0 + v * (i1 + i2 + i3 + i4 + i5 + i6);
}

/* _put: write row k of a segment table. */
static inline void put_row(double *segs, int k, double t, double d, double a, double b,
                           double c, double w, double psi, double y)
{
    SG(segs, k, C_T) = t;
    SG(segs, k, C_D) = d;
    SG(segs, k, C_A) = a;
    SG(segs, k, C_B) = b;
    SG(segs, k, C_C) = c;
    SG(segs, k, C_W) = w;
    SG(segs, k, C_PSI) = psi;
    SG(segs, k, C_Y) = y;
}

/* fill_row: row n + j of fill_maneuver (eq. 15: curvature a sin(w tau) + b cos(w tau) + c over
 * [0, d]) at (t, psi, y), then (t, psi, y) advanced to its end (eq. 16; a quarter wave, ww > 0,
 * ends at sin = 1, cos = 0). */
static inline void fill_row(double *segs, int k, double d, double a, double b, double c,
                            double ww, double v, double q, double iw, double *t, double *p,
                            double *y)
{
    double i1, i2;
    put_row(segs, k, *t, d, a, b, c, ww, *p, *y);
    if (ww > 0.0) { /* quarter wave: sin = 1, cos = 0 */
        i1 = (a + b) * iw + c * q;
        i2 = a * (q - iw) * iw + b * iw * iw + 0.5 * c * q * q;
    } else {
        i1 = c * d;
        i2 = 0.5 * c * d * d;
    }
    *y = *y + v * *p * d + v * v * i2;
    *p = *p + v * i1;
    *t += d;
}

/* fill_maneuver: append T1..T6 of eq. (15) and the tail at t0; return the new row count. */
static int fill_maneuver(double *segs, int n, double t0, double y0, double psi0, double r0,
                         double v, double T, double r1, double r2, double T12, double T22)
{
    double w = SW_2PI / T;
    double q = 0.25 * T;
    double iw = 1.0 / w;
    double t = t0;
    double y = y0;
    double p = psi0;
    fill_row(segs, n, q, r1 - r0, 0.0, r0, w, v, q, iw, &t, &p, &y);     /* T1: rho0 -> rho1 */
    fill_row(segs, n + 1, T12, 0.0, 0.0, r1, 0.0, v, q, iw, &t, &p, &y); /* T2: rho1 */
    fill_row(segs, n + 2, q, 0.0, r1, 0.0, w, v, q, iw, &t, &p, &y);     /* T3: rho1 -> 0 */
    fill_row(segs, n + 3, q, -r2, 0.0, 0.0, w, v, q, iw, &t, &p, &y);    /* T4: 0 -> -rho2 */
    fill_row(segs, n + 4, T22, 0.0, 0.0, -r2, 0.0, v, q, iw, &t, &p, &y); /* T5: -rho2 */
    fill_row(segs, n + 5, q, 0.0, -r2, 0.0, w, v, q, iw, &t, &p, &y);    /* T6: -rho2 -> 0 */
    put_row(segs, n + 6, t, SW_INF, 0.0, 0.0, 0.0, 0.0, p, y);
    return n + 7;
}

/* ================================================================== closed_form.py */

/* _quad_roots: roots (ascending, NaN if absent) of the quadratic through (0,f0), (h,f1),
 * (2h,f2) = target (the y_end(T12) / y_end(T22) curves of cases 1 and 2, eq. 15-16), given its
 * coefficients A = (f2 - 2 f1 + f0) / (2 h^2) (of x^2) and B = (4 f1 - 3 f0 - f2) / (2 h) (of
 * x), which do not depend on the target (a solve of the same curve for another target reuses
 * them: swerve_solve_memo). */
static void quad_roots_ab(double f0, double A, double B, double h, double target, double *r1,
                          double *r2)
{
    double C = f0 - target;
    double scale = fabs(B) * h + fabs(C) + fabs(A) * h * h;
    double disc, sq, qq, x1, x2;
    if (scale == 0.0) {
        *r1 = 0.0;
        *r2 = SW_NAN;
        return;
    }
    if (fabs(A) * h * h <= 1e-13 * scale) {
        if (B == 0.0) {
            *r1 = SW_NAN;
            *r2 = SW_NAN;
            return;
        }
        *r1 = -C / B;
        *r2 = SW_NAN;
        return;
    }
    disc = B * B - 4.0 * A * C;
    if (disc < 0.0) {
        if (disc > -1e-12 * (B * B + fabs(4.0 * A * C))) {
            disc = 0.0;
        } else {
            *r1 = SW_NAN;
            *r2 = SW_NAN;
            return;
        }
    }
    sq = sqrt(disc);
    qq = -0.5 * (B + (B >= 0.0 ? sq : -sq));
    x1 = qq / A;
    x2 = qq != 0.0 ? C / qq : x1;
    if (x1 <= x2) {
        *r1 = x1;
        *r2 = x2;
        return;
    }
    *r1 = x2;
    *r2 = x1;
}

/* same_bits: a and b are the same double (== and the same sign of zero; NaN never): the
 * memo's key test (eq. 15-16's inputs). */
static bool same_bits(double a, double b)
{
    return a == b && (signbit(a) != 0) == (signbit(b) != 0);
}

/* memo_use: make mm the memo of the solve (eq. 15-16) of (y0, psi0, r0, v, T, R1, R2): kept if
 * it already is (the same inputs bit for bit: what it holds is what the cases would compute
 * again), else emptied and keyed anew. */
static void memo_use(swerve_solve_memo *mm, double y0, double psi0, double r0, double v,
                     double T, double R1, double R2)
{
    double key[7];
    int i;
    bool same = mm->have != 0 && same_bits(mm->key[4], T); /* the period first: it varies most */
    key[0] = y0; key[1] = psi0; key[2] = r0; key[3] = v; key[4] = T; key[5] = R1; key[6] = R2;
    for (i = 0; i < 7 && same; i++) {
        same = same_bits(mm->key[i], key[i]);
    }
    if (!same) {
        for (i = 0; i < 7; i++) {
            mm->key[i] = key[i];
        }
        mm->have = 1;
    }
}

/* case3: case 3 of eq. (15)-(16) (no plateau): psi_end, y_end are affine in (rho1, rho2), a
 * 2x2 linear solve; (rho1, rho2), NaN if singular. */
static void case3(double y0, double psi0, double r0, double v, double T, double y_lim,
                  swerve_solve_memo *mm, double *o1, double *o2)
{
    double y00, p00, y10, p10, y01, p01, a11, a12, a21, a22, det, b1, b2;
    double *c = mm->c3;
    if (!(mm->have & 2)) { /* the target-free part (memo: y00, p00, a11, a12, a21, a22, det) */
        end_state(y0, psi0, r0, v, T, 0.0, 0.0, 0.0, 0.0, &y00, &p00);
        end_state(y0, psi0, r0, v, T, 1.0, 0.0, 0.0, 0.0, &y10, &p10);
        end_state(y0, psi0, r0, v, T, 0.0, 1.0, 0.0, 0.0, &y01, &p01);
        a11 = p10 - p00;
        a12 = p01 - p00;
        a21 = y10 - y00;
        a22 = y01 - y00;
        c[0] = y00; c[1] = p00; c[2] = a11; c[3] = a12; c[4] = a21; c[5] = a22;
        c[6] = a11 * a22 - a12 * a21;
        mm->have |= 2;
    }
    y00 = c[0]; p00 = c[1]; a11 = c[2]; a12 = c[3]; a21 = c[4]; a22 = c[5];
    det = c[6];
    if (det == 0.0) {
        *o1 = SW_NAN;
        *o2 = SW_NAN;
        return;
    }
    b1 = -p00;
    b2 = y_lim - y00;
    *o1 = (b1 * a22 - a12 * b2) / det;
    *o2 = (a11 * b2 - a21 * b1) / det;
}

/* case1: case 1 of eq. (15)-(16) (both plateaus): rho1 = R1, rho2 = R2; the heading fixes
 * T22(T12) and y_end is quadratic in T12; (T12, T22), NaN if none. */
static void case1(double y0, double psi0, double r0, double v, double T, double y_lim,
                  double R1, double R2, swerve_solve_memo *mm, double *o1, double *o2)
{
    double p0, f0, f1, f2, xs[2], dummy, x, t22;
    double *c = mm->c1;
    int i;
    *o1 = SW_NAN;
    *o2 = SW_NAN;
    if (R1 <= 0.0 || R2 <= 0.0) {
        return;
    }
    if (!(mm->have & 16)) { /* the target-free part (memo: p0, f0, A, B of quad_roots) */
        end_state(y0, psi0, r0, v, T, R1, R2, 0.0, 0.0, &dummy, &p0);
        /* psi_end = p0 + v R1 T12 - v R2 T22 = 0 */
        end_state(y0, psi0, r0, v, T, R1, R2, 0.0, p0 / (v * R2), &f0, &dummy);
        end_state(y0, psi0, r0, v, T, R1, R2, T, (p0 + v * R1 * T) / (v * R2), &f1, &dummy);
        end_state(y0, psi0, r0, v, T, R1, R2, 2.0 * T, (p0 + 2.0 * v * R1 * T) / (v * R2), &f2,
                  &dummy);
        c[0] = p0;
        c[1] = f0;
        c[2] = (f2 - 2.0 * f1 + f0) / (2.0 * T * T);
        c[3] = (4.0 * f1 - 3.0 * f0 - f2) / (2.0 * T);
        mm->have |= 16;
    }
    p0 = c[0];
    quad_roots_ab(c[1], c[2], c[3], T, y_lim, &xs[0], &xs[1]);
    for (i = 0; i < 2; i++) {
        x = xs[i];
        if (x == x && x >= -1e-12 * T) {
            x = fmax_py(x, 0.0);
            t22 = (p0 + v * R1 * x) / (v * R2);
            if (t22 >= -1e-12 * T) {
                *o1 = x;
                *o2 = fmax_py(t22, 0.0);
                return;
            }
        }
    }
}

/* case2a: case 2 of eq. (15)-(16) with the first plateau: rho1 = R1, T22 = 0; unknowns
 * (T12, rho2), NaN if none. */
static void case2a(double y0, double psi0, double r0, double v, double T, double y_lim,
                   double R1, double R2, swerve_solve_memo *mm, double *o1, double *o2)
{
    double pa, pb, d, f0, f1, f2, xs[2], dummy, tol, x, rho2;
    double *c = mm->c2a;
    int i;
    *o1 = SW_NAN;
    *o2 = SW_NAN;
    if (R1 <= 0.0) {
        return;
    }
    if (!(mm->have & 4)) { /* the target-free part (memo: pa, d, f0, A, B of quad_roots) */
        end_state(y0, psi0, r0, v, T, R1, 0.0, 0.0, 0.0, &dummy, &pa);
        end_state(y0, psi0, r0, v, T, R1, 1.0, 0.0, 0.0, &dummy, &pb);
        d = pb - pa; /* d psi_end / d rho2 (= -v T/pi) */
        end_state(y0, psi0, r0, v, T, R1, -pa / d, 0.0, 0.0, &f0, &dummy);
        end_state(y0, psi0, r0, v, T, R1, -(pa + v * R1 * T) / d, T, 0.0, &f1, &dummy);
        end_state(y0, psi0, r0, v, T, R1, -(pa + 2.0 * v * R1 * T) / d, 2.0 * T, 0.0, &f2,
                  &dummy);
        c[0] = pa;
        c[1] = d;
        c[2] = f0;
        c[3] = (f2 - 2.0 * f1 + f0) / (2.0 * T * T);
        c[4] = (4.0 * f1 - 3.0 * f0 - f2) / (2.0 * T);
        mm->have |= 4;
    }
    pa = c[0];
    d = c[1];
    quad_roots_ab(c[2], c[3], c[4], T, y_lim, &xs[0], &xs[1]);
    tol = 1e-12 * (fabs(R1) + fabs(R2));
    for (i = 0; i < 2; i++) {
        x = xs[i];
        if (x == x && x >= -1e-12 * T) {
            x = fmax_py(x, 0.0);
            rho2 = -(pa + v * R1 * x) / d;
            if (-R1 - tol <= rho2 && rho2 <= R2 + tol) {
                *o1 = x;
                *o2 = rho2;
                return;
            }
        }
    }
}

/* case2b: case 2 of eq. (15)-(16) with the second plateau: rho2 = R2, T12 = 0; unknowns
 * (rho1, T22), NaN if none. */
static void case2b(double y0, double psi0, double r0, double v, double T, double y_lim,
                   double R1, double R2, swerve_solve_memo *mm, double *o1, double *o2)
{
    double pa, pb, d, f0, f1, f2, xs[2], dummy, tol, x, rho1;
    double *c = mm->c2b;
    int i;
    *o1 = SW_NAN;
    *o2 = SW_NAN;
    if (R2 <= 0.0) {
        return;
    }
    if (!(mm->have & 8)) { /* the target-free part (memo: pa, d, f0, A, B of quad_roots) */
        end_state(y0, psi0, r0, v, T, 0.0, R2, 0.0, 0.0, &dummy, &pa);
        end_state(y0, psi0, r0, v, T, 1.0, R2, 0.0, 0.0, &dummy, &pb);
        d = pb - pa; /* d psi_end / d rho1 */
        end_state(y0, psi0, r0, v, T, -pa / d, R2, 0.0, 0.0, &f0, &dummy);
        end_state(y0, psi0, r0, v, T, -(pa - v * R2 * T) / d, R2, 0.0, T, &f1, &dummy);
        end_state(y0, psi0, r0, v, T, -(pa - 2.0 * v * R2 * T) / d, R2, 0.0, 2.0 * T, &f2,
                  &dummy);
        c[0] = pa;
        c[1] = d;
        c[2] = f0;
        c[3] = (f2 - 2.0 * f1 + f0) / (2.0 * T * T);
        c[4] = (4.0 * f1 - 3.0 * f0 - f2) / (2.0 * T);
        mm->have |= 8;
    }
    pa = c[0];
    d = c[1];
    quad_roots_ab(c[2], c[3], c[4], T, y_lim, &xs[0], &xs[1]);
    tol = 1e-12 * (fabs(R1) + fabs(R2));
    for (i = 0; i < 2; i++) {
        x = xs[i];
        if (x == x && x >= -1e-12 * T) {
            x = fmax_py(x, 0.0);
            rho1 = -(pa - v * R2 * x) / d;
            if (-R2 - tol <= rho1 && rho1 <= R1 + tol) {
                *o1 = rho1;
                *o2 = x;
                return;
            }
        }
    }
}

/* solve: the closed-form eq. (15)-(16): (case, rho1, rho2, T12, T22); case 0 if infeasible.
 * paper_order false: case 3, then 2, then 1 (the signs and limits of each solution decide);
 * true: the paper's order 1, 2, 3 (the same answer). */
static int solve(double y0, double psi0, double r0, double v, double T, double y_lim,
                 double R1, double R2, bool paper_order, swerve_solve_memo *mm, double *r1o,
                 double *r2o, double *t12o, double *t22o)
{
    double tol = 1e-12 * (fabs(R1) + fabs(R2));
    double r1, r2, t12, t22;
    bool first_a;
    int variant;
    memo_use(mm, y0, psi0, r0, v, T, R1, R2);
    if (paper_order) {
        case1(y0, psi0, r0, v, T, y_lim, R1, R2, mm, &t12, &t22);
        if (t12 == t12) {
            *r1o = R1; *r2o = R2; *t12o = t12; *t22o = t22;
            return 1;
        }
        for (variant = 0; variant < 2; variant++) {
            first_a = R2 >= R1; /* the smaller limit saturates (paper) */
            if ((variant == 0) == first_a) {
                case2a(y0, psi0, r0, v, T, y_lim, R1, R2, mm, &t12, &r2);
                if (t12 == t12) {
                    *r1o = R1; *r2o = r2; *t12o = t12; *t22o = 0.0;
                    return 2;
                }
            } else {
                case2b(y0, psi0, r0, v, T, y_lim, R1, R2, mm, &r1, &t22);
                if (r1 == r1) {
                    *r1o = r1; *r2o = R2; *t12o = 0.0; *t22o = t22;
                    return 2;
                }
            }
        }
        case3(y0, psi0, r0, v, T, y_lim, mm, &r1, &r2);
        if (r1 == r1 && -R2 - tol <= r1 && r1 <= R1 + tol && -R1 - tol <= r2
            && r2 <= R2 + tol) {
            *r1o = r1; *r2o = r2; *t12o = 0.0; *t22o = 0.0;
            return 3;
        }
        *r1o = SW_NAN; *r2o = SW_NAN; *t12o = SW_NAN; *t22o = SW_NAN;
        return 0;
    }
    case3(y0, psi0, r0, v, T, y_lim, mm, &r1, &r2);
    if (r1 != r1) {
        *r1o = SW_NAN; *r2o = SW_NAN; *t12o = SW_NAN; *t22o = SW_NAN;
        return 0;
    }
    if (-R2 - tol <= r1 && r1 <= R1 + tol && -R1 - tol <= r2 && r2 <= R2 + tol) {
        *r1o = r1; *r2o = r2; *t12o = 0.0; *t22o = 0.0;
        return 3;
    }
    if (r1 < -R2 - tol || r2 < -R1 - tol) {
        *r1o = SW_NAN; *r2o = SW_NAN; *t12o = SW_NAN; *t22o = SW_NAN;
        return 0;
    }
    first_a = R2 >= R1;
    for (variant = 0; variant < 2; variant++) {
        if ((variant == 0) == first_a) {
            case2a(y0, psi0, r0, v, T, y_lim, R1, R2, mm, &t12, &r2);
            if (t12 == t12) {
                *r1o = R1; *r2o = r2; *t12o = t12; *t22o = 0.0;
                return 2;
            }
        } else {
            case2b(y0, psi0, r0, v, T, y_lim, R1, R2, mm, &r1, &t22);
            if (r1 == r1) {
                *r1o = r1; *r2o = R2; *t12o = 0.0; *t22o = t22;
                return 2;
            }
        }
    }
    case1(y0, psi0, r0, v, T, y_lim, R1, R2, mm, &t12, &t22);
    if (t12 == t12) {
        *r1o = R1; *r2o = R2; *t12o = t12; *t22o = t22;
        return 1;
    }
    *r1o = SW_NAN; *r2o = SW_NAN; *t12o = SW_NAN; *t22o = SW_NAN;
    return 0;
}

/* ================================================================== properties.py */

/* r_zeros: zeros of r = a sin(w tau) + b cos(w tau) + c inside (lo, d), ascending, at most
 * cap of them; their count (heading extremes of eq. 16). */
static int r_zeros(double a, double b, double c, double w, double lo, double d, double *out,
                   int cap)
{
    int m = 0, ib, kk;
    double rr, phi, s0, base, tau, tmp;
    if (w > 0.0) {
        rr = hypot(a, b);
        if (rr > 0.0 && fabs(c) <= rr) {
            phi = atan2(b, a);
            s0 = asin(-c / rr);
            for (ib = 0; ib < 2; ib++) {
                base = ib == 0 ? s0 - phi : SW_PI - s0 - phi;
                for (kk = -1; kk < 2; kk++) {
                    tau = (base + SW_2PI * (double)kk) / w;
                    if (lo < tau && tau < d && m < cap) {
                        out[m] = tau;
                        m += 1;
                    }
                }
            }
        }
    }
    if (m == 2 && out[1] < out[0]) {
        tmp = out[0];
        out[0] = out[1];
        out[1] = tmp;
    }
    return m;
}

/* _psi_seg: psi at tau into segment k (eq. 16). */
static inline double psi_seg(const double *segs, int k, double v, double tau)
{
    double i1, i2;
    seg_integrals(SG(segs, k, C_A), SG(segs, k, C_B), SG(segs, k, C_C), SG(segs, k, C_W), tau,
                  &i1, &i2);
    return SG(segs, k, C_PSI) + v * i1;
}

/* _y_seg: y at tau into segment k (eq. 16, small angle). */
static inline double y_seg(const double *segs, int k, double v, double tau)
{
    double i1, i2;
    seg_integrals(SG(segs, k, C_A), SG(segs, k, C_B), SG(segs, k, C_C), SG(segs, k, C_W), tau,
                  &i1, &i2);
    return SG(segs, k, C_Y) + v * SG(segs, k, C_PSI) * tau + v * v * i2;
}

/* _psi_zero: the zero of psi in [a_, b_] of segment k, where psi (eq. 16) is monotone and
 * changes sign: safeguarded Newton (psi' = v r is analytic), to 1e-13 s. */
static double psi_zero(const double *segs, int k, double v, double a_, double b_, double pa)
{
    double x = 0.5 * (a_ + b_);
    double px, dp, xn, rx;
    int it;
    for (it = 0; it < 50; it++) {
        /* psi_seg and seg_r at x, sharing one sin and cos */
        seg_psi_r(SG(segs, k, C_A), SG(segs, k, C_B), SG(segs, k, C_C), SG(segs, k, C_W),
                  SG(segs, k, C_PSI), v, x, &px, &rx);
        if (px == 0.0) {
            return x;
        }
        if ((px < 0.0) == (pa < 0.0)) {
            a_ = x;
        } else {
            b_ = x;
        }
        dp = v * rx;
        xn = dp != 0.0 ? x - px / dp : 0.5 * (a_ + b_);
        if (!(a_ < xn && xn < b_)) {
            xn = 0.5 * (a_ + b_);
        }
        if (fabs(xn - x) < 1e-13 || b_ - a_ < 1e-13) {
            return xn;
        }
        x = xn;
    }
    return x;
}

/* envelope: (min y, max y, max |psi|) of a path over [t_from, t_to], closed form (eq. 16, no
 * sampling): inside a segment r has at most two zeros, psi is extremal only there or at the
 * ends; between them psi is monotone, so y has at most one extremum, at the zero of psi. */
static void envelope(const double *segs, int n, double v, double t_from, double t_to,
                     double *ymin_o, double *ymax_o, double *pmax_o)
{
    double ymin = SW_INF, ymax = -SW_INF, pmax = 0.0;
    double zs[4], cuts[6], pc[6];
    double t_k, d, lo, hi, yy, a_, b_, pa, pb, i1, i2;
    int k, nz, nc, i;
    for (k = 0; k < n; k++) {
        t_k = SG(segs, k, C_T);
        if (t_k > t_to) {
            break;
        }
        d = SG(segs, k, C_D);
        lo = fmax_py(0.0, t_from - t_k);
        hi = fmin_py(d, t_to - t_k);
        if (lo > hi) {
            continue;
        }
        nz = r_zeros(SG(segs, k, C_A), SG(segs, k, C_B), SG(segs, k, C_C), SG(segs, k, C_W),
                     lo, hi, zs, 4);
        nc = 0;
        cuts[nc] = lo;
        nc += 1;
        for (i = 0; i < nz; i++) {
            cuts[nc] = zs[i];
            nc += 1;
        }
        cuts[nc] = hi;
        nc += 1;
        for (i = 0; i < nc; i++) { /* y_seg and psi_seg at the cut: one seg_integrals */
            seg_integrals(SG(segs, k, C_A), SG(segs, k, C_B), SG(segs, k, C_C),
                          SG(segs, k, C_W), cuts[i], &i1, &i2);
            yy = SG(segs, k, C_Y) + v * SG(segs, k, C_PSI) * cuts[i] + v * v * i2;
            pc[i] = SG(segs, k, C_PSI) + v * i1;
            ymin = fmin_py(ymin, yy);
            ymax = fmax_py(ymax, yy);
            pmax = fmax_py(pmax, fabs(pc[i]));
        }
        for (i = 0; i < nc - 1; i++) {
            a_ = cuts[i];
            b_ = cuts[i + 1];
            pa = pc[i]; /* psi_seg at a_ and b_, as computed above */
            pb = pc[i + 1];
            if (pa * pb < 0.0 && fabs(pa) > 1e-13 && fabs(pb) > 1e-13) {
                yy = y_seg(segs, k, v, psi_zero(segs, k, v, a_, b_, pa));
                ymin = fmin_py(ymin, yy);
                ymax = fmax_py(ymax, yy);
            }
        }
    }
    *ymin_o = ymin;
    *ymax_o = ymax;
    *pmax_o = pmax;
}

/* psi_minmax: signed (min psi, max psi) over [t_from, t_to] (eq. 16): segment ends and zeros
 * of r. */
static void psi_minmax(const double *segs, int n, double v, double t_from, double t_to,
                       double *pmin_o, double *pmax_o)
{
    double pmin = SW_INF, pmax = -SW_INF;
    double zs[4];
    double t_k, lo, hi, tau, p;
    int k, nz, i;
    for (k = 0; k < n; k++) {
        t_k = SG(segs, k, C_T);
        if (t_k > t_to) {
            break;
        }
        lo = fmax_py(0.0, t_from - t_k);
        hi = fmin_py(SG(segs, k, C_D), t_to - t_k);
        if (lo > hi) {
            continue;
        }
        nz = r_zeros(SG(segs, k, C_A), SG(segs, k, C_B), SG(segs, k, C_C), SG(segs, k, C_W),
                     lo, hi, zs, 4);
        for (i = 0; i < nz + 2; i++) {
            tau = i == 0 ? lo : (i == 1 ? hi : zs[i - 2]);
            p = psi_seg(segs, k, v, tau);
            pmin = fmin_py(pmin, p);
            pmax = fmax_py(pmax, p);
        }
    }
    *pmin_o = pmin;
    *pmax_o = pmax;
}

/* man_psi: signed (min psi, max psi) of the eq. (15) manoeuvre rows k0..k0+6 (T1..T6, tail),
 * closed form: the zeros of r in T3, T4, T6 are at their ends; only T1 (rho0 -> rho1) may have
 * one inside, at sin(w tau) = -rho0 / (rho1 - rho0): that tau in *tz_o (NaN if none). */
static void man_psi(const double *segs, int k0, double v, double *pmin_o, double *pmax_o,
                    double *tz_o)
{
    double pmin = SW_INF, pmax = -SW_INF;
    double p, a, c, z, w, tau;
    int k;
    *tz_o = SW_NAN;
    for (k = k0; k < k0 + 7; k++) {
        p = SG(segs, k, C_PSI);
        pmin = fmin_py(pmin, p);
        pmax = fmax_py(pmax, p);
    }
    a = SG(segs, k0, C_A);
    c = SG(segs, k0, C_C);
    if (a != 0.0) {
        z = -c / a;
        if (0.0 < z && z < 1.0) {
            w = SG(segs, k0, C_W);
            tau = asin(z) / w;
            *tz_o = tau;
            p = SG(segs, k0, C_PSI) + v * (a * (1.0 - cos(w * tau)) / w + c * tau);
            pmin = fmin_py(pmin, p);
            pmax = fmax_py(pmax, p);
        }
    }
    *pmin_o = pmin;
    *pmax_o = pmax;
}

/* y_range: (min y, max y) of a path over t >= t_from (the tail up to T_CAP later; eq. 16). */
static void y_range(const double *segs, int n, double v, double t_from, double *ymin,
                    double *ymax)
{
    double pm;
    envelope(segs, n, v, t_from, t_from + T_CAP, ymin, ymax, &pm);
}

/* r_ends: out[k] = (|r| at the start, |r| at the end) of every segment (eq. 15 curvature). */
static void r_ends(const double *segs, int n, double *out)
{
    double a, b, c, w, d;
    int k;
    for (k = 0; k < n; k++) {
        a = SG(segs, k, C_A);
        b = SG(segs, k, C_B);
        c = SG(segs, k, C_C);
        w = SG(segs, k, C_W);
        out[2 * k] = fabs(seg_r(a, b, c, w, 0.0));
        d = SG(segs, k, C_D);
        out[2 * k + 1] = isfinite(d) ? fabs(seg_r(a, b, c, w, d)) : fabs(c);
    }
}

/* ================================================================== polygons.py */

/* window: times when the (grown) obstacle and the ego (extended by e fore and aft) overlap in s
 * (the collision window of eq. 12-13); NaN, NaN if never. */
static void window_(double gap_g, double Lg, double v, double vx, double L_e, double e,
                    double t_cap, double *t1o, double *t2o)
{
    double dv = v - vx;
    double lo_num = gap_g - e;
    double hi_num = gap_g + Lg + L_e + e;
    double t1, t2;
    if (fabs(dv) < 1e-9) {
        if (lo_num < 0.0 && 0.0 < hi_num) {
            *t1o = 0.0;
            *t2o = t_cap;
            return;
        }
        *t1o = SW_NAN;
        *t2o = SW_NAN;
        return;
    }
    if (dv > 0.0) {
        t1 = lo_num / dv;
        t2 = hi_num / dv;
    } else {
        t1 = hi_num / dv;
        t2 = lo_num / dv;
    }
    t1 = fmax_py(t1, 0.0);
    t2 = fmin_py(t2, t_cap);
    if (t2 <= t1) {
        *t1o = SW_NAN;
        *t2o = SW_NAN;
        return;
    }
    *t1o = t1;
    *t2o = t2;
}

/* _octagon_edges: edges (angle, vector, id k) of the octagon around the box grown by g (the
 * safety distance of eq. 14), ccw from the bottom edge; the chamfers (odd k) cut the corners at
 * c = g (sqrt 2 - 1); their count, 8. */
static int octagon_edges(double x0, double x1, double y0, double y1, double g, double c,
                         double *ea, double *ex, double *ey, int *eid)
{
    static const double ca[8] = {1.0, SW_SQRT_HALF, 0.0, -SW_SQRT_HALF, -1.0, -SW_SQRT_HALF,
                                 0.0, SW_SQRT_HALF};
    static const double sa[8] = {0.0, SW_SQRT_HALF, 1.0, SW_SQRT_HALF, 0.0, -SW_SQRT_HALF,
                                 -1.0, -SW_SQRT_HALF};
    double ch = (g - c) * SW_SQRT2;
    double lens[4];
    double ln;
    int k;
    lens[0] = x1 - x0 + 2.0 * c;
    lens[1] = ch;
    lens[2] = y1 - y0 + 2.0 * c;
    lens[3] = ch;
    for (k = 0; k < 8; k++) {
        ln = lens[k % 4];
        ea[k] = (double)k * 0.25 * SW_PI;
        ex[k] = ln * ca[k];
        ey[k] = ln * sa[k];
        eid[k] = k;
    }
    return 8;
}

/* _add_sweep: merge the sweep edges (+d: id 8, -d: id 9) into the m edges by angle (the
 * Minkowski sum of eq. 14's polygon with the obstacle's motion); the new count. */
static int add_sweep(double dx, double dy, double *ea, double *ex, double *ey, int *eid, int m)
{
    double th, th2, tmp;
    int i, j, ti;
    if (!(hypot(dx, dy) > 1e-12)) {
        return m;
    }
    th = atan2(dy, dx);
    if (th < 0.0) {
        th += SW_2PI;
    }
    th2 = th + SW_PI;
    if (th2 >= SW_2PI) {
        th2 -= SW_2PI;
    }
    ea[m] = th;
    ex[m] = dx;
    ey[m] = dy;
    eid[m] = 8;
    ea[m + 1] = th2;
    ex[m + 1] = -dx;
    ey[m + 1] = -dy;
    eid[m + 1] = 9;
    m += 2;
    for (i = 1; i < m; i++) { /* insertion sort by angle (nearly sorted) */
        j = i;
        while (j > 0 && ea[j - 1] > ea[j]) {
            tmp = ea[j - 1]; ea[j - 1] = ea[j]; ea[j] = tmp;
            tmp = ex[j - 1]; ex[j - 1] = ex[j]; ex[j] = tmp;
            tmp = ey[j - 1]; ey[j - 1] = ey[j]; ey[j] = tmp;
            ti = eid[j - 1]; eid[j - 1] = eid[j]; eid[j] = ti;
            j -= 1;
        }
    }
    return m;
}

/* _start_vertex: first vertex of the edge walk around the swept octagon (eq. 14): the corner
 * before the octagon's bottom edge, plus the sweep offset there (it runs 0 -> d -> 0, or
 * d -> 0 -> d, along the walk). */
static void start_vertex(double x0, double y0, double g, double c, double dx, double dy,
                         const double *ex, const double *ey, const int *eid, int m,
                         double *pxo, double *pyo)
{
    bool plus_first = true;
    double ox, oy, px, py;
    int i;
    for (i = 0; i < m; i++) {
        if (eid[i] == 8) {
            break;
        }
        if (eid[i] == 9) {
            plus_first = false;
            break;
        }
    }
    ox = plus_first ? 0.0 : dx;
    oy = plus_first ? 0.0 : dy;
    px = x0 - c;
    py = y0 - g;
    for (i = 0; i < m; i++) {
        if (eid[i] == 0) {
            break;
        }
        if (eid[i] == 8) {
            ox += dx;
            oy += dy;
        } else if (eid[i] == 9) {
            ox -= dx;
            oy -= dy;
        }
        px -= ex[i];
        py -= ey[i];
    }
    px += ox;
    py += oy;
    *pxo = px;
    *pyo = py;
}

/* swept_octagon: vertices (ccw) of the octagon around [x0,x1]x[y0,y1] grown by g, swept along
 * (dx, dy) (the collision polygon of eq. 12-14): the octagon circumscribes the box grown by a
 * disc of radius g; the sweep is the Minkowski sum with the segment [0, d], built by merging the
 * edge directions by angle; at most 10 vertices. */
static int swept_octagon(double x0, double x1, double y0, double y1, double g, double dx,
                         double dy, double *hx, double *hy)
{
    double c = g * SW_SQ2M1;
    double ea[10], ex[10], ey[10];
    int eid[10];
    double px, py;
    int m, n, i;
    m = octagon_edges(x0, x1, y0, y1, g, c, ea, ex, ey, eid);
    m = add_sweep(dx, dy, ea, ex, ey, eid, m);
    start_vertex(x0, y0, g, c, dx, dy, ex, ey, eid, m, &px, &py);
    n = 0;
    for (i = 0; i < m; i++) {
        if (fabs(ex[i]) + fabs(ey[i]) <= 1e-12) {
            continue;
        }
        hx[n] = px;
        hy[n] = py;
        n += 1;
        px += ex[i];
        py += ey[i];
    }
    return n;
}

/* build_poly: collision polygon j (eq. 12-14): the obstacle bbox grown by ys (octagon), swept
 * over the window of the grown obstacle against the ego extended by e fore and aft. obs_row =
 * (gap to bbox rear, L_bb, W_bb, y centre, v_x, v_y). Only the window and the bounding box in
 * closed form (the octagon's is the box grown by ys; the sweep, when there is one, adds d on
 * its side): the vertices, the edges' normals and extents on first use (poly_edges), their
 * arguments kept in the polygon's spare rows (POLY_ARGS). */
static void build_poly(const double *obs_row, double ys, double v, double L_e, double e,
                       double t_cap, double *P, double *meta, int j)
{
    double gap = obs_row[0], L = obs_row[1], Wd = obs_row[2], y = obs_row[3];
    double vx = obs_row[4], vy = obs_row[5];
    double t1, t2, x0, yc, dx, dy, sx, sy;
    window_(gap - ys, L + 2.0 * ys, v, vx, L_e, e, t_cap, &t1, &t2);
    if (t1 != t1) {
        MT(meta, j, 1) = 0.0;
        return;
    }
    x0 = gap + vx * t1;
    yc = y + vy * t1;
    dx = vx * (t2 - t1);
    dy = vy * (t2 - t1);
    PV(P, j, POLY_ARGS, 0) = x0;
    PV(P, j, POLY_ARGS, 1) = x0 + L;
    PV(P, j, POLY_ARGS, 2) = yc - 0.5 * Wd;
    PV(P, j, POLY_ARGS, 3) = yc + 0.5 * Wd;
    PV(P, j, POLY_ARGS, 4) = dx;
    PV(P, j, POLY_ARGS, 5) = dy;
    PV(P, j, POLY_ARGS + 1, 0) = ys;
    sx = dx;
    sy = dy;
    if (!(hypot(dx, dy) > 1e-12)) {
        sx = 0.0;
        sy = 0.0;
    }
    MT(meta, j, 1) = 3.0; /* valid; its vertices, edges' normals and extents on first use */
    MT(meta, j, 2) = x0 - ys + fmin_py(sx, 0.0);
    MT(meta, j, 3) = x0 + L + ys + fmax_py(sx, 0.0);
    MT(meta, j, 4) = yc - 0.5 * Wd - ys + fmin_py(sy, 0.0);
    MT(meta, j, 5) = yc + 0.5 * Wd + ys + fmax_py(sy, 0.0);
    MT(meta, j, 6) = t1;
    MT(meta, j, 7) = t2;
}

/* poly_edges: the rest of build_poly for polygon j (eq. 14), when a footprint test first needs
 * it: its vertices (swept_octagon, P columns 0, 1, their count in meta column 0), each edge's
 * unit outward normal (2, 3) and the polygon's extent along it (4: max, 5: min of the vertices'
 * projections); meta's valid flag 3 becomes 1 (done). */
static void poly_edges(double *P, double *meta, int j)
{
    double hx[12], hy[12];
    double dx, dy, ln, nx, ny, mx, mn, pr;
    int nh, i, i2, q;
    if (MT(meta, j, 1) != 3.0) {
        return;
    }
    nh = swept_octagon(PV(P, j, POLY_ARGS, 0), PV(P, j, POLY_ARGS, 1), PV(P, j, POLY_ARGS, 2),
                       PV(P, j, POLY_ARGS, 3), PV(P, j, POLY_ARGS + 1, 0),
                       PV(P, j, POLY_ARGS, 4), PV(P, j, POLY_ARGS, 5), hx, hy);
    for (i = 0; i < nh; i++) {
        PV(P, j, i, 0) = hx[i];
        PV(P, j, i, 1) = hy[i];
    }
    MT(meta, j, 0) = (double)nh;
    for (i = 0; i < nh; i++) {
        i2 = (i + 1) % nh;
        dx = hx[i2] - hx[i];
        dy = hy[i2] - hy[i];
        ln = hypot(dx, dy);
        nx = dy / ln;
        ny = -dx / ln;
        PV(P, j, i, 2) = nx;
        PV(P, j, i, 3) = ny;
        mx = -SW_INF;
        mn = SW_INF;
        for (q = 0; q < nh; q++) {
            pr = hx[q] * nx + hy[q] * ny;
            mx = fmax_py(mx, pr);
            mn = fmin_py(mn, pr);
        }
        PV(P, j, i, 4) = mx;
        PV(P, j, i, 5) = mn;
    }
    MT(meta, j, 1) = 1.0;
}

/* rect_hits_poly: separating-axis test: does the oriented rectangle (the ego footprint) overlap
 * collision polygon j (eq. 14; touching: no)? Its edges (poly_edges) once the boxes overlap. */
static bool rect_hits_poly(double cx, double cy, double ux, double uy, double hl, double hw,
                           double *P, double *meta, int j)
{
    double ex = hl * fabs(ux) + hw * fabs(uy);
    double ey = hl * fabs(uy) + hw * fabs(ux);
    double nx, ny, c, r, h, mn, mx, pr;
    int nh, i, ax;
    if (cx + ex <= MT(meta, j, 2) || cx - ex >= MT(meta, j, 3)) {
        return false;
    }
    if (cy + ey <= MT(meta, j, 4) || cy - ey >= MT(meta, j, 5)) {
        return false;
    }
    poly_edges(P, meta, j);
    nh = (int)MT(meta, j, 0);
    for (i = 0; i < nh; i++) {
        nx = PV(P, j, i, 2);
        ny = PV(P, j, i, 3);
        c = cx * nx + cy * ny;
        r = hl * fabs(ux * nx + uy * ny) + hw * fabs(ux * ny - uy * nx);
        if (c - r >= PV(P, j, i, 4) || c + r <= PV(P, j, i, 5)) {
            return false;
        }
    }
    for (ax = 0; ax < 2; ax++) {
        if (ax == 0) {
            nx = ux;
            ny = uy;
            h = hl;
        } else {
            nx = -uy;
            ny = ux;
            h = hw;
        }
        c = cx * nx + cy * ny;
        mn = SW_INF;
        mx = -SW_INF;
        for (i = 0; i < nh; i++) {
            pr = PV(P, j, i, 0) * nx + PV(P, j, i, 1) * ny;
            mn = fmin_py(mn, pr);
            mx = fmax_py(mx, pr);
        }
        if (c - h >= mx || c + h <= mn) {
            return false;
        }
    }
    return true;
}

/* ================================================================== clearance.py */

/* t_mono (see man_t_mono), computed only when a comparison needs it: either its value (known),
 * or the bracket [lo, hi] = [t_k + a_, t_k + d] of the Newton search psi_zero(segs, k, v, a_, d,
 * pa) that gives it as t_k + psi_zero(...). psi_zero returns a point of [a_, d] (it only ever
 * moves inside the shrinking bracket), and rounding is monotone, so lo <= t_mono <= hi in
 * floating point: t >= t_mono is decided by the bracket unless lo <= t < hi. */
typedef struct {
    double val;          /* t_mono, if known */
    double lo, hi;       /* the bracket, if not */
    const double *segs;  /* the Newton search's arguments */
    double v, a_, d, pa;
    int k;
    int k0;              /* the manoeuvre's first row (T1) */
    bool known;
} sw_tmono;

/* A known t_mono (eq. 16's time from which psi >= 0; no search). */
static sw_tmono tmono_known(double val)
{
    sw_tmono tm;
    tm.val = val;
    tm.lo = val;
    tm.hi = val;
    tm.segs = NULL;
    tm.v = tm.a_ = tm.d = tm.pa = 0.0;
    tm.k = 0;
    tm.k0 = 0;
    tm.known = true;
    return tm;
}

/* t_mono's value (eq. 16's upward zero of psi, man_t_mono): the Newton search on first use. */
static double tmono_value(sw_tmono *tm)
{
    if (!tm->known) {
        tm->val = SG(tm->segs, tm->k, C_T) + psi_zero(tm->segs, tm->k, tm->v, tm->a_, tm->d,
                                                      tm->pa);
        tm->known = true;
    }
    return tm->val;
}

/* t >= t_mono (y nondecreasing from t on, eq. 16), from the bracket where it decides. */
static bool tmono_before(sw_tmono *tm, double t)
{
    if (!tm->known && tm->lo <= tm->hi) {
        if (t < tm->lo) {
            return false;
        }
        if (t >= tm->hi) {
            return true;
        }
    }
    return t >= tmono_value(tm);
}

/* Slack of a bound on y [m] against the floating-point value the exact code computes (the
 * computed y of eq. 16 at a point is within ~1e-13 m of the true one for |y| of tens of metres;
 * this is 1e6 times that): a bound decides a road check only with this much to spare. */
#define SW_Y_SLACK 1e-6

/* tmono_y_floor: a lower bound (eq. 16) on y at every point of t_mono's unresolved bracket
 * [t_k + a_, t_k + d]: psi rises there (r >= 0 in that row after a_, see man_t_mono) from pa < 0
 * through its zero, so y' = v psi >= v pa until the zero and >= 0 after it, and y >= y(a_) -
 * v |pa| (d - a_); false (no bound) if t_mono is already known or the numbers are not finite. */
static bool tmono_y_floor(const sw_tmono *tm, double *lb)
{
    if (tm->known || !(tm->a_ <= tm->d)) {
        return false;
    }
    *lb = y_seg(tm->segs, tm->k, tm->v, tm->a_) - tm->v * fabs(tm->pa) * (tm->d - tm->a_);
    return isfinite(*lb);
}

/* tmono_drift: how far y may move against the manoeuvre's shape after its heading peak (eq.
 * 16): psi falls over T4..T6 to ~0 (its rounding residue at the end, and the tail's constant
 * psi), at most v (|psi_end| + 1e-12 |psi_peak|) T_CAP over a horizon of T_CAP. */
static double tmono_drift(const sw_tmono *tm)
{
    return tm->v * (fabs(SG(tm->segs, tm->k0 + 6, C_PSI))
                    + 1e-12 * fabs(SG(tm->segs, tm->k0 + 3, C_PSI))) * T_CAP;
}

/* rows_band: bounds lb <= y <= ub and |psi| <= *pm_o (eq. 16) over [t_from, t_to] of a path
 * of n rows whose last seven are an eq. (15) manoeuvre (rows k0 = n - 7 ..: T1..T6, tail) and
 * whose prefix rows end by its start t_k0 <= t_from, from the rows' start values alone (no
 * trigonometry): in T2..T6 r keeps one sign, so psi is monotone, between the row's start value
 * and the next's; in T1 (r = a sin + c) psi is monotone unless a and c differ in sign, and then
 * within v |c| T/4 of its start value on the side of c (the sine term's integral has the sign of
 * a); the tail is a straight line. In a row where psi stays >= 0 (<= 0) y is monotone, between
 * the row's start value and the next's; otherwise y stays within v |psi|max d of its start
 * value on each side. Widened by SW_Y_SLACK and 1e-12 of psi's scale against the rounding of the
 * rows' start values (fill_row's quarter waves) and of the computed y and psi. False (no bound)
 * if the path has not that form or a number is not finite. */
static bool rows_band(const double *segs, int n, double v, double t_from, double t_to,
                      double *lb, double *ub, double *pm_o)
{
    int k0 = n - 7, k;
    double lo = SW_INF, hi = -SW_INF, pm = 0.0, ps;
    double t_k, d, pa, pb, plo, phi, ya, yb, ylo, yhi, a, c, q, e;
    if (k0 < 0 || !(t_from >= SG(segs, k0, C_T)) || !(t_from <= t_to)) {
        return false;
    }
    for (k = 0; k < k0; k++) {
        if (!(SG(segs, k, C_T) + SG(segs, k, C_D) <= SG(segs, k0, C_T))) {
            return false;
        }
    }
    /* psi's scale (its start, T1's end, the peak at T3's end) for the rounding terms */
    ps = fabs(SG(segs, k0, C_PSI)) + fabs(SG(segs, k0 + 1, C_PSI)) + fabs(SG(segs, k0 + 3, C_PSI));
    k = SG(segs, n - 1, C_T) < t_from ? n - 1 : k0; /* a window in the tail: its row alone */
    while (k < n - 1 && SG(segs, k + 1, C_T) < t_from) { /* rows ending before t_from */
        k += 1;
    }
    for (; k < n; k++) {
        t_k = SG(segs, k, C_T);
        if (t_k > t_to) {
            break;
        }
        d = SG(segs, k, C_D);
        pa = SG(segs, k, C_PSI);
        ya = SG(segs, k, C_Y);
        if (k == n - 1) { /* the tail: y = y_k + v psi_k tau, tau <= t_to - t_k */
            yb = ya + v * pa * fmax_py(t_to - t_k, 0.0);
            lo = fmin_py(lo, fmin_py(ya, yb));
            hi = fmax_py(hi, fmax_py(ya, yb));
            pm = fmax_py(pm, fabs(pa));
            break;
        }
        pb = SG(segs, k + 1, C_PSI);
        yb = SG(segs, k + 1, C_Y);
        plo = fmin_py(pa, pb);
        phi = fmax_py(pa, pb);
        if (k == k0) {
            a = SG(segs, k, C_A);
            c = SG(segs, k, C_C);
            q = v * fabs(c) * d;
            if (a > 0.0 && c < 0.0) {
                plo = fmin_py(plo, pa - q);
            } else if (a < 0.0 && c > 0.0) {
                phi = fmax_py(phi, pa + q);
            } else if (!(a == 0.0 || c == 0.0 || (a > 0.0) == (c > 0.0))) {
                return false; /* not finite */
            }
        }
        if (plo >= 0.0) {
            ylo = ya;
            yhi = yb;
        } else if (phi <= 0.0) {
            ylo = yb;
            yhi = ya;
        } else {
            ylo = fmin_py(ya, yb) + v * plo * d;
            yhi = fmax_py(ya, yb) + v * phi * d;
        }
        lo = fmin_py(lo, ylo);
        hi = fmax_py(hi, yhi);
        pm = fmax_py(pm, fmax_py(fabs(plo), fabs(phi)));
    }
    e = SW_Y_SLACK * (1.0 + fabs(lo) + fabs(hi)) + v * 1e-12 * (1.0 + ps) * (t_to + T_CAP);
    *lb = lo - e;
    *ub = hi + e;
    *pm_o = pm + 1e-12 * (1.0 + ps);
    return isfinite(*lb) && isfinite(*ub) && isfinite(*pm_o) && *lb <= *ub;
}

/* band_misses: does the footprint's lateral band over [t1, t2] miss the polygon's [y_lo, y_hi]
 * (_band: the y range over [t1, t2] from the end values where y is monotone, t >= t_mono, with
 * the heading bound over [t1, t2] itself, else the exact envelope (eq. 16); then the test of
 * path_clear_w: min y - half >= y_hi or max y + half <= y_lo, half = W/2 + L/2 sin(min(pm,
 * pi/2)), eq. 14)?
 *
 * Bounds decide first where they can (a heading bound pm_loc >= 0, L_e >= 0, t1 <= t2): with y1,
 * y2 = y(t1), y(t2) and psi1, psi2 there, either exact band has min y <= min(y1, y2) and max y >=
 * max(y1, y2) (to rounding: it evaluates y at t1 and t2) and a pm >= p = min(pm_loc,
 * max(|psi1|, |psi2|)) (the same), pm <= pm_loc (exactly where y is monotone, to rounding in the
 * envelope); with x - x^3/6 <= sin x <= min(x, 1) on [0, pi/2], its half width is at least h_lb
 * = W/2 + L/2 (p - p^3/6) and at most h_ub = W/2 + L/2 min(pm_loc, 1) (less and plus 1e-9 for
 * sin's rounding, < 1 ulp, and the rounding of p), and at most h_max = W/2 + L/2 exactly (sin
 * <= 1, rounding monotone). Each test keeps SW_Y_SLACK to spare against the rounding of y.
 * rows: first the bounds of rows_band (worth it for a polygon's whole window; a station
 * interval that touched the polygon is seldom decided by them). */
static bool band_misses(const double *segs, int n, double v, double t1, double t2,
                        sw_tmono *t_mono, double pm_loc, double W_e, double L_e, double y_lo,
                        double y_hi, bool rows)
{
    double y1, y2, p1, p2, r_, pmin, pmax, ymn, ymx, pm, half, lb, ub, slack, h_ub, h_lb;
    bool bounds = pm_loc >= 0.0 && L_e >= 0.0 && t1 <= t2;
    bool in_bracket = !t_mono->known && t_mono->lo <= t1 && t1 < t_mono->hi;
    bool mono;
    if (rows && bounds && W_e >= 0.0 && rows_band(segs, n, v, t1, t2, &lb, &ub, &pm)) {
        /* whichever way the tests below go, they compute y at points of [t1, t2] (within
         * [lb, ub] to its rounding, which lb, ub cover) and a half width of at most W/2 + L/2
         * min(pm', 1) for a heading bound pm' over [t1, t2] (pm_loc's, the psi_minmax or
         * envelope extremes: all within pm, or pm_loc and 1e-12): a band that misses by that
         * is a miss, and their only no is a band that does not (h_lb below is less) */
        pm = fmin_py(pm, pm_loc + 1e-12 * (1.0 + pm_loc));
        h_ub = 0.5 * W_e + 0.5 * L_e * (fmin_py(pm, 1.0) + 1e-9);
        if (lb - h_ub >= y_hi || ub + h_ub <= y_lo) {
            return true;
        }
    }
    if (!bounds) {
        if (tmono_before(t_mono, t1)) {
            state_at(segs, n, v, t1, &y1, &p1, &r_);
            state_at(segs, n, v, t2, &y2, &p2, &r_);
            ymn = fmin_py(y1, y2);
            ymx = fmax_py(y1, y2);
            psi_minmax(segs, n, v, t1, t2, &pmin, &pmax);
            pm = fmin_py(pm_loc, fmax_py(fabs(pmin), fabs(pmax)));
        } else {
            envelope(segs, n, v, t1, t2, &ymn, &ymx, &pm);
        }
        half = 0.5 * W_e + 0.5 * L_e * sin(fmin_py(pm, 0.5 * SW_PI));
        return ymn - half >= y_hi || ymx + half <= y_lo;
    }
    state_at(segs, n, v, t1, &y1, &p1, &r_);
    state_at(segs, n, v, t2, &y2, &p2, &r_);
    ymn = fmin_py(y1, y2);
    ymx = fmax_py(y1, y2);
    slack = SW_Y_SLACK * (1.0 + fabs(ymn) + fabs(ymx));
    mono = !in_bracket && tmono_before(t_mono, t1); /* known without the Newton search */
    if (mono) { /* the exact band's y range is [ymn, ymx]: a miss by h_max, exactly, or h_ub */
        if (ymn - (0.5 * W_e + 0.5 * L_e) >= y_hi || ymx + (0.5 * W_e + 0.5 * L_e) <= y_lo) {
            return true;
        }
        h_ub = 0.5 * W_e + 0.5 * L_e * (fmin_py(pm_loc, 1.0) + 1e-9);
        if (ymn - h_ub - slack >= y_hi || ymx + h_ub + slack <= y_lo) {
            return true;
        }
    }
    /* the polygon overlaps the band of the end values widened by h_lb: no miss */
    pm = fmin_py(fmax_py(fmin_py(pm_loc, fmax_py(fabs(p1), fabs(p2))) - 1e-12, 0.0), 0.5 * SW_PI);
    h_lb = 0.5 * W_e + 0.5 * L_e * (pm - pm * pm * pm / 6.0 - 1e-9) - 1e-9 * (W_e + L_e);
    if (ymn - h_lb + slack < y_hi && ymx + h_lb - slack > y_lo) {
        return false;
    }
    if (in_bracket && tmono_y_floor(t_mono, &lb)) {
        /* t1 in t_mono's bracket: whether y is monotone from t1 on needs its Newton search, but
         * from the bracket on y falls to its low point (>= tmono_y_floor) and then rises (to
         * within tmono_drift), so over [t1, t2] it stays within [lb, max(y1, y2)] (less, plus
         * the drift): if that band widened by h_ub misses the polygon, either exact band
         * misses it too */
        h_ub = 0.5 * W_e + 0.5 * L_e * (fmin_py(pm_loc, 1.0) + 1e-9);
        ub = ymx + tmono_drift(t_mono);
        lb = lb - tmono_drift(t_mono);
        if (lb - h_ub - SW_Y_SLACK * (1.0 + fabs(lb) + fabs(ub)) >= y_hi
            || ub + h_ub + SW_Y_SLACK * (1.0 + fabs(lb) + fabs(ub)) <= y_lo) {
            return true;
        }
    }
    if (mono || tmono_before(t_mono, t1)) {
        psi_minmax(segs, n, v, t1, t2, &pmin, &pmax);
        pm = fmin_py(pm_loc, fmax_py(fabs(pmin), fabs(pmax)));
    } else {
        envelope(segs, n, v, t1, t2, &ymn, &ymx, &pm);
    }
    half = 0.5 * W_e + 0.5 * L_e * sin(fmin_py(pm, 0.5 * SW_PI));
    return ymn - half >= y_hi || ymx + half <= y_lo;
}

/* man_r_ends: rend rows of the eq. (15) manoeuvre (T1..T6, tail at k0..k0+6) from its
 * amplitudes, no trigonometry. */
static void man_r_ends(const double *segs, int k0, double *rend)
{
    double r0 = fabs(SG(segs, k0, C_C));
    double r1 = fabs(SG(segs, k0 + 1, C_C));
    double r2 = fabs(SG(segs, k0 + 4, C_C));
    double vals[7][2];
    int i;
    vals[0][0] = r0; vals[0][1] = r1;
    vals[1][0] = r1; vals[1][1] = r1;
    vals[2][0] = r1; vals[2][1] = 0.0;
    vals[3][0] = 0.0; vals[3][1] = r2;
    vals[4][0] = r2; vals[4][1] = r2;
    vals[5][0] = r2; vals[5][1] = 0.0;
    vals[6][0] = 0.0; vals[6][1] = 0.0;
    for (i = 0; i < 7; i++) {
        rend[2 * (k0 + i)] = vals[i][0];
        rend[2 * (k0 + i) + 1] = vals[i][1];
    }
}

/* path_clear_w: true if the ego footprint along the path clears every valid collision polygon
 * (eq. 14), a test sound in continuous time: each station interval is covered by the footprint
 * at its midpoint, lengthened by the motion and widened by a bound on the rotation and the
 * curvature over the interval; an interval that touches a polygon is tested by the exact lateral
 * band of the footprint over it and halved until the widening is below tol, where a touch is a
 * collision. t_mono: y nondecreasing from then on; psi_pk: max |psi|; rend: r_ends, of the
 * rows before man_k0 (>= 0: an eq. 15 manoeuvre's first row, whose r_ends man_r_ends fills when
 * a station interval first needs them; -1: all filled). */
static bool path_clear_w(const double *segs, int n, double v, double L_e, double W_e,
                         double tol, double *P, double *meta, int K,
                         sw_tmono *t_mono,
                         double psi_pk, double *rend, int man_k0, double *stack,
                         swerve_planner_counts *cn)
{
    double ta, tb, pm, s0, s1, piece, t1, t2, h, tm, y, psi, r_, rl, vrh;
    double dlat, dlon, cx;
    bool straight;
    int k, sp, q, m, jp;
    cn->clears += 1;
    for (k = 0; k < K; k++) {
        if (MT(meta, k, 1) == 0.0) {
            continue;
        }
        ta = MT(meta, k, 6);
        tb = MT(meta, k, 7);
        if (band_misses(segs, n, v, ta, tb, t_mono, psi_pk, W_e, L_e, MT(meta, k, 4),
                        MT(meta, k, 5), true)) {
            continue;
        }
        if (man_k0 >= 0) { /* the manoeuvre rows' r_ends, now needed */
            man_r_ends(segs, man_k0, rend);
            man_k0 = -1;
        }
        /* initial intervals: the window cut at segment ends, pieces of <= PIECE_S inside each
         * curved segment, one piece over the straight tail */
        sp = 0;
        for (q = n - 1; q > -1; q--) {
            s0 = fmax_py(SG(segs, q, C_T), ta);
            s1 = fmin_py(SG(segs, q, C_T) + SG(segs, q, C_D), tb);
            if (s1 <= s0) {
                continue;
            }
            straight = rend[2 * q] == 0.0 && rend[2 * q + 1] == 0.0;
            m = straight ? 1 : imax_py(1, imin_py((int)ceil((s1 - s0) / PIECE_S), 64));
            if (sp + m > STACK - 64) {
                m = imax_py(1, STACK - 64 - sp);
            }
            piece = (s1 - s0) / (double)m;
            for (jp = m - 1; jp > -1; jp--) {
                stack[2 * sp] = s0 + (double)jp * piece;
                stack[2 * sp + 1] = jp < m - 1 ? s0 + (double)(jp + 1) * piece : s1;
                sp += 1;
            }
        }
        while (sp > 0) {
            sp -= 1;
            cn->intervals += 1;
            t1 = stack[2 * sp];
            t2 = stack[2 * sp + 1];
            h = 0.5 * (t2 - t1);
            tm = t1 + h;
            state_at(segs, n, v, tm, &y, &psi, &r_);
            rl = 0.0;
            for (q = 0; q < n; q++) {
                s0 = SG(segs, q, C_T);
                if (s0 > t2) {
                    break;
                }
                if (s0 + SG(segs, q, C_D) >= t1) {
                    rl = fmax_py(rl, fmax_py(rend[2 * q], rend[2 * q + 1]));
                }
            }
            vrh = v * rl * h;
            pm = fmin_py(fabs(psi) + vrh, psi_pk);
            dlat = (v * h * pm * pm * pm / 3.0 + 0.5 * v * v * rl * h * h
                    + 0.5 * L_e * vrh + 0.25 * W_e * vrh * vrh);
            dlon = (v * h * (1.0 + pm * pm) + 0.5 * v * v * rl * h * h
                    + 0.25 * L_e * vrh * vrh + 0.5 * W_e * vrh);
            cx = v * tm - 0.5 * L_e;
            if (rect_hits_poly(cx, y, cos(psi), sin(psi), 0.5 * L_e + dlon, 0.5 * W_e + dlat, P,
                               meta, k)) {
                if (band_misses(segs, n, v, t1, t2, t_mono, pm, W_e, L_e, MT(meta, k, 4),
                                MT(meta, k, 5), false)) {
                    continue;
                }
                if (dlat <= tol || h < 1e-6 || sp + 2 > STACK) {
                    return false;
                }
                stack[2 * sp] = tm;
                stack[2 * sp + 1] = t2;
                stack[2 * (sp + 1)] = t1;
                stack[2 * (sp + 1) + 1] = tm;
                sp += 2;
            }
        }
    }
    return true;
}

/* path_props: (max |psi|, t_mono) of a whole path (t >= 0, eq. 16): t_mono = 0 if psi >= 0
 * throughout, else inf (no monotone shortcut). */
static void path_props(const double *segs, int n, double v, double *pk, double *t_mono)
{
    double pmin, pmax;
    psi_minmax(segs, n, v, 0.0, SG(segs, n - 1, C_T), &pmin, &pmax);
    pmin = fmin_py(pmin, SG(segs, n - 1, C_PSI));
    pmax = fmax_py(pmax, SG(segs, n - 1, C_PSI));
    *pk = fmax_py(fabs(pmin), fabs(pmax));
    *t_mono = pmin >= -1e-15 ? 0.0 : SW_INF;
}

/* e_of_psi: how far the rotated footprint reaches beyond the front (and rear) bumper stations
 * (the window extension e of eq. 12-14). */
static double e_of_psi(double W_e, double psi_pk)
{
    return 0.5 * W_e * sin(fmin_py(psi_pk, 0.5 * SW_PI));
}

/* ================================================================== algorithm.py */

/* man_rho_rate: largest |d rho / dt| [1/(m s)] on rows k0..nr-1 (eq. 15: w sqrt(a^2 + b^2) per
 * sinusoid row). */
static double man_rho_rate(const double *segs, int k0, int nr)
{
    double m = 0.0;
    int k;
    for (k = k0; k < nr; k++) {
        if (SG(segs, k, C_W) > 0.0 && SG(segs, k, C_D) > 0.0) {
            m = fmax_py(m, SG(segs, k, C_W) * hypot(SG(segs, k, C_A), SG(segs, k, C_B)));
        }
    }
    return m;
}

/* _steerable: a solved candidate (case != 0) whose curvature rate fits rate_max (the steering
 * rate limit, the S_RATE bound of Algorithm 1's candidates). */
static bool steerable(const double *segs, int n_pre, int nr, int cs, double rate_max)
{
    /* rate_max = inf (no limit): man_rho_rate is a max from 0.0 that ignores NaN (fmax_py), so
     * never NaN and always <= inf: the test is true without computing it */
    if (rate_max == SW_INF) {
        return cs != 0;
    }
    return cs != 0 && man_rho_rate(segs, n_pre, nr) <= rate_max * (1.0 + 1e-9);
}

/* _cand: solve one candidate (eq. 15-16) and fill its path (prefix, T1..T6, tail) into segs
 * (wk->segs, whose prefix rows both_sides wrote for the side: they are the same for all);
 * its case (the rows' count in *nr, the solution in m[4]: rho1, rho2, T12, T22). */
static int cand(const double *pre, int n_pre, const double *sp, double T, double y_lim,
                double *segs, double *m, int *nr, swerve_planner_work *wk)
{
    double t0 = sp[S_T0], y0 = sp[S_Y0], psi0 = sp[S_PSI0], r0 = sp[S_R0], v = sp[S_V];
    int cs;
    wk->counts.solves += 1;
    cs = solve(y0, psi0, r0, v, T, y_lim, sp[S_R1], sp[S_R2], false, &wk->memo, &m[0], &m[1],
               &m[2], &m[3]);
    if (cs == 0) {
        *nr = 0;
        return 0;
    }
    (void)pre; /* the prefix rows: in segs already (both_sides writes them once a side) */
    *nr = fill_maneuver(segs, n_pre, t0, y0, psi0, r0, v, T, m[0], m[1], m[2], m[3]);
    return cs;
}

/* in_road: does the centre line stay within [y_lo, y_hi] (to 1e-9 m) from t0 on (the road
 * limits y_road, Algorithm 1's road check)? */
static bool in_road(const double *segs, int nr, double v, double t0, double y_lo, double y_hi)
{
    double ymin, ymax;
    y_range(segs, nr, v, t0, &ymin, &ymax);
    return ymin >= y_lo - 1e-9 && ymax <= y_hi + 1e-9;
}

/* man_t_mono: time from which psi >= 0 for good (y nondecreasing) on an eq. (15) manoeuvre
 * with rho1, rho2 >= 0, or inf: psi falls (if rho0 < 0) then rises through T1..T3 and falls to
 * exactly 0 over T4..T6, so it has at most one upward zero, found in its segment (Newton, left
 * to the first comparison that needs it: sw_tmono). pmin: man_psi's minimum of psi, tz: its
 * T1 zero of r (the same test and value as asin(-c / a) / w here). */
static sw_tmono man_t_mono(const double *segs, int k0, double v, double pre_pmin,
                           double t_pmin, double pmin, double tz)
{
    double d, a_, pa, pb;
    sw_tmono tm;
    int k;
    if (SG(segs, k0 + 1, C_C) < 0.0 || SG(segs, k0 + 4, C_C) > 0.0) {
        return tmono_known(SW_INF);
    }
    if (SG(segs, k0 + 3, C_PSI) < 0.0) { /* the heading peak (end of T3) is negative */
        return tmono_known(SW_INF);
    }
    if (pmin >= -1e-15) {
        return tmono_known(pre_pmin >= -1e-15 ? 0.0 : t_pmin);
    }
    for (k = k0 + 2; k > k0 - 1; k--) { /* T3, T2, T1: the last segment starting below zero */
        if (SG(segs, k, C_PSI) < 0.0 || k == k0) {
            d = SG(segs, k, C_D);
            a_ = 0.0;
            if (k == k0 && tz == tz) { /* start after T1's minimum of psi: asin(-c / a) / w */
                a_ = tz;
            }
            pa = psi_seg(segs, k, v, a_);
            pb = psi_seg(segs, k, v, d);
            if (pb <= 0.0) {
                return tmono_known(SG(segs, k, C_T) + d);
            }
            if (pa >= 0.0) {
                return tmono_known(SG(segs, k, C_T) + a_);
            }
            /* t_k + psi_zero(segs, k, v, a_, d, pa), on first use (tmono_value) */
            tm.val = SW_NAN;
            tm.lo = SG(segs, k, C_T) + a_;
            tm.hi = SG(segs, k, C_T) + d;
            tm.segs = segs;
            tm.v = v;
            tm.a_ = a_;
            tm.d = d;
            tm.pa = pa;
            tm.k = k;
            tm.k0 = k0;
            tm.known = false;
            return tm;
        }
    }
    return tmono_known(SW_INF);
}

/* tmono_finite: t_mono < inf (psi of eq. 16 has its upward zero), from the bracket where it
 * decides (t_mono <= hi < inf). */
static bool tmono_finite(sw_tmono *tm)
{
    if (!tm->known && tm->lo <= tm->hi && tm->hi < SW_INF) {
        return true;
    }
    return tmono_value(tm) < SW_INF;
}

/* man_y_bounds: bounds (lo_b <= min y, max y <= hi_b, eq. 16) over t >= t0 of an eq. (15)
 * manoeuvre (rows k0..k0+6) that starts with psi > 0 and a negative curvature rho0 < 0 in T1,
 * rho1, rho2 >= 0, and whose upward zero of psi (t_mono) is an unresolved bracket: psi falls
 * over T1 while r < 0 (until tau* = asin(-rho0 / (rho1 - rho0)) / w), so y rises at most
 * v psi0 tau* and falls to its one local minimum at t_mono (>= tmono_y_floor), then rises with
 * psi >= 0 through T3 and, psi falling back to ~0 over T4..T6, to y_b = the end's y; the tail
 * (and psi's rounding residue at the end) moves y by at most v (|psi_end| + 1e-12 |psi_peak|)
 * T_CAP (y_range's horizon). The prefix rows must end by t0 (they count only at t0). False if
 * the rows are not of that form (then no bound). */
static bool man_y_bounds(const double *segs, int k0, double v, double t0, const sw_tmono *tm,
                         double *lo_b, double *hi_b)
{
    double psi0 = SG(segs, k0, C_PSI), a = SG(segs, k0, C_A), c = SG(segs, k0, C_C);
    double w = SG(segs, k0, C_W), y_a = SG(segs, k0, C_Y), y_b = SG(segs, k0 + 6, C_Y);
    double z, tau_s, drift, lb;
    int k;
    if (!(psi0 > 0.0 && a > 0.0 && c < 0.0 && SG(segs, k0, C_B) == 0.0 && w > 0.0
          && SG(segs, k0 + 1, C_C) >= 0.0 && SG(segs, k0 + 4, C_C) <= 0.0)) {
        return false;
    }
    for (k = 0; k < k0; k++) {
        if (!(SG(segs, k, C_T) + SG(segs, k, C_D) <= t0)) {
            return false;
        }
    }
    z = -c / a;
    if (!(0.0 < z && z < 1.0) || !tmono_y_floor(tm, &lb)) {
        return false;
    }
    tau_s = asin(z) / w;
    drift = v * (fabs(SG(segs, k0 + 6, C_PSI)) + 1e-12 * fabs(SG(segs, k0 + 3, C_PSI))) * T_CAP;
    *lo_b = fmin_py(fmin_py(y_a, lb), y_b - drift);
    *hi_b = fmax_py(y_a + v * psi0 * tau_s, y_b + drift);
    return isfinite(*lo_b) && isfinite(*hi_b);
}

/* _judge: (inside the road, max |psi|, t_mono) of a candidate (Algorithm 1's road check),
 * mostly from its row table; t_mono's Newton search is left to its first use (sw_tmono). */
static bool judge(const double *segs, int nr, int n_pre, const double *sp, double *pk_o,
                  sw_tmono *t_mono_o)
{
    double v = sp[S_V], t0 = sp[S_T0], pre_pmin = sp[S_PREPMIN], pre_pmax = sp[S_PREPMAX];
    double pmin, pmax, y_a, y_b, lo, hi, p_, r_, lb, hb, slack, tz;
    sw_tmono t_mono;
    bool ok, lo_ok = false, hi_ok = false; /* lo, hi in the road by a bound (then not computed) */
    man_psi(segs, n_pre, v, &pmin, &pmax, &tz);
    t_mono = man_t_mono(segs, n_pre, v, pre_pmin, t0, pmin, tz);
    y_a = SG(segs, n_pre, C_Y);
    y_b = SG(segs, n_pre + 6, C_Y);
    if (pmin >= -1e-15) { /* y nondecreasing after t0 */
        lo = y_a;
        hi = y_b;
    } else if (pmax <= 1e-15) {
        lo = y_b;
        hi = y_a;
    } else if (SG(segs, n_pre, C_PSI) <= 0.0 && tmono_finite(&t_mono)) {
        /* psi <= 0 until its one upward zero, >= 0 after it: y falls, then rises to y_lim; the
         * low point y(t_mono) is computed (t_mono's Newton search) unless a lower bound keeps
         * it in the road with SW_Y_SLACK to spare: then the computed one is in the road too */
        hi = fmax_py(y_a, y_b);
        lo = SW_NAN;
        if (tmono_y_floor(&t_mono, &lb)) {
            slack = SW_Y_SLACK * (1.0 + fabs(y_a) + fabs(lb));
            lo_ok = lb - slack >= sp[S_YLO] - 1e-9;
        }
        if (!lo_ok) {
            state_at(segs, nr, v, tmono_value(&t_mono), &lo, &p_, &r_);
        }
    } else {
        /* y's exact range (envelope, its Newton searches), unless bounds on it keep it in the
         * road with SW_Y_SLACK to spare (rows_band, man_y_bounds): then the exact range is in
         * the road */
        if (rows_band(segs, nr, v, t0, t0 + T_CAP, &lb, &hb, &p_)) {
            /* y_range computes y at points of [t0, t0 + T_CAP], so within [lb, hb] to its
             * rounding (which they cover): if that is in the road, so is its range */
            lo_ok = lb >= sp[S_YLO] - 1e-9;
            hi_ok = hb <= sp[S_YHI] + 1e-9;
        }
        if (!(lo_ok && hi_ok) && man_y_bounds(segs, n_pre, v, t0, &t_mono, &lb, &hb)) {
            slack = SW_Y_SLACK * (1.0 + fabs(lb) + fabs(hb));
            lo_ok = lb - slack >= sp[S_YLO] - 1e-9;
            hi_ok = hb + slack <= sp[S_YHI] + 1e-9;
        }
        if (lo_ok && hi_ok) {
            lo = hi = SW_NAN;
        } else {
            lo_ok = hi_ok = false;
            y_range(segs, nr, v, t0, &lo, &hi);
        }
    }
    ok = (lo_ok || lo >= sp[S_YLO] - 1e-9) && (hi_ok || hi <= sp[S_YHI] + 1e-9);
    *pk_o = fmax_py(fmax_py(fabs(pre_pmin), fabs(pre_pmax)), fmax_py(fabs(pmin), fabs(pmax)));
    *t_mono_o = t_mono;
    return ok;
}

/* _clear: path_clear_w of a candidate's rows against polygons P, meta (the manoeuvre's r_ends
 * filled when first needed): Algorithm 1's collision check (eq. 14). */
static bool clear_(const double *segs, int nr, int n_pre, int K, const double *sp,
                   swerve_planner_work *wk, double *P, double *meta, double pk,
                   sw_tmono *t_mono)
{
    return path_clear_w(segs, nr, sp[S_V], sp[S_LE], sp[S_WE], sp[S_TOL], P, meta, K, t_mono,
                        pk, wk->rend, n_pre, wk->stack, &wk->counts);
}

/* _polygons: collision polygons of every obstacle for a path of heading peak pk (eq. 12-14). */
static void polygons(const double *obs, int K, const double *sp, double pk, double *P,
                     double *meta, swerve_planner_counts *cn)
{
    double e = e_of_psi(sp[S_WE], pk);
    int j;
    for (j = 0; j < K; j++) {
        cn->polygons += 1;
        build_poly(obs + ON * j, sp[S_YS], sp[S_V], sp[S_LE], e, T_CAP, P, meta, j);
    }
}

/* _cand_ok: is candidate (T, y_lim) of Algorithm 1 solvable (eq. 15-16), steerable, inside the
 * road and collision free (eq. 14)? A heading peak beyond the extreme's (S_PSICAP, whose
 * polygons are in wk->P) needs its own, larger windows (wk->Pt). Its solve into sol (case,
 * rho1, rho2, T12, T22). */
static bool cand_ok(const double *pre, int n_pre, const double *obs, int K, const double *sp,
                    swerve_planner_work *wk, double T, double y_lim, double *sol)
{
    double *segs = wk->segs;
    double *m = sol + 1, pk;
    sw_tmono t_mono;
    double *P, *meta;
    int cs, nr;
    bool ok;
    cs = cand(pre, n_pre, sp, T, y_lim, segs, m, &nr, wk);
    sol[0] = (double)cs;
    if (!steerable(segs, n_pre, nr, cs, sp[S_RATE])) {
        return false;
    }
    ok = judge(segs, nr, n_pre, sp, &pk, &t_mono);
    if (!ok) {
        return false;
    }
    P = wk->P;
    meta = wk->meta;
    if (!(pk <= sp[S_PSICAP])) { /* beyond the extreme's peak (or NaN): its own polygons */
        polygons(obs, K, sp, pk, wk->Pt, wk->mt, &wk->counts);
        P = wk->Pt;
        meta = wk->mt;
    }
    return clear_(segs, nr, n_pre, K, sp, wk, P, meta, pk, &t_mono);
}

/* quickest_steerable: shortest period T >= T_min (to 1 ms) whose eq. (15) manoeuvre to y_lim
 * keeps the curvature rate within sp[S_RATE] (the steering rate limit), or NaN if no period up
 * to T_RATE_CAP does. */
static double quickest_steerable(const double *pre, int n_pre, const double *sp, double T_min,
                                 double y_lim, double *segs, swerve_planner_work *wk)
{
    double rate_max = sp[S_RATE];
    double m[4], lo, hi, mid;
    int cs, nr;
    bool found = false;
    cs = cand(pre, n_pre, sp, T_min, y_lim, segs, m, &nr, wk);
    if (cs == 0 || steerable(segs, n_pre, nr, cs, rate_max)) {
        return T_min;
    }
    lo = T_min;
    hi = T_min;
    while (hi < SWERVE_T_RATE_CAP) {
        hi = fmin_py(hi * 1.25, SWERVE_T_RATE_CAP);
        cs = cand(pre, n_pre, sp, hi, y_lim, segs, m, &nr, wk);
        if (steerable(segs, n_pre, nr, cs, rate_max)) {
            found = true;
            break;
        }
        lo = hi;
    }
    if (!found) {
        return SW_NAN;
    }
    while (hi - lo > 1e-3) {
        mid = 0.5 * (lo + hi);
        cs = cand(pre, n_pre, sp, mid, y_lim, segs, m, &nr, wk);
        if (steerable(segs, n_pre, nr, cs, rate_max)) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    return hi;
}

/* _work: the work arrays of one side of Algorithm 1 (the polygons' meta zeroed, r_ends of the
 * prefix rows filled). */
static void work_init(const double *pre, int n_pre, int K, swerve_planner_work *wk)
{
    int Km = imax_py(K, 1);
    int i;
    r_ends(pre, n_pre, wk->rend);
    for (i = 0; i < Km * PMETA; i++) {
        wk->meta[i] = 0.0;
        wk->mt[i] = 0.0;
    }
}

/* _prefix_psi: sp[S_PREPMIN], sp[S_PREPMAX]: signed heading range of the prefix on [0, t0]
 * (eq. 16). */
static void prefix_psi(const double *pre, int n_pre, double *sp)
{
    double pre_pmin, pre_pmax;
    psi_minmax(pre, n_pre, sp[S_V], 0.0, sp[S_T0], &pre_pmin, &pre_pmax);
    sp[S_PREPMIN] = fmin_py(pre_pmin, sp[S_PSI0]);
    sp[S_PREPMAX] = fmax_py(pre_pmax, sp[S_PSI0]);
}

/* _extreme: c_0 of Algorithm 1, the quickest manoeuvre to the road limit (eq. 15-16, no faster
 * than the steering follows: its period grows from T_min until its curvature rate fits): is it
 * collision free, and its period T_min. Fills the O_X* entries, sp[S_PSICAP] and the polygons
 * wk->P. */
static bool extreme(const double *pre, int n_pre, const double *obs, int K, double *sp,
                    swerve_planner_work *wk, double *out, double *T_min_o)
{
    double T_min = sp[S_TMIN];
    double y_road = sp[S_YROAD];
    double m[4], psi_cap;
    sw_tmono t_mono;
    int cs, nr;
    bool ok0;
    if (sp[S_RATE] < SW_INF) {
        T_min = quickest_steerable(pre, n_pre, sp, T_min, y_road, wk->segs, wk);
        if (T_min != T_min) { /* no period up to T_RATE_CAP: this side has no manoeuvre */
            out[SWERVE_O_XCASE] = 0.0;
            out[SWERVE_O_XCLEAR] = 0.0;
            out[SWERVE_O_NIT] = 1.0;
            *T_min_o = T_min;
            return false;
        }
    }
    cs = cand(pre, n_pre, sp, T_min, y_road, wk->segs, m, &nr, wk);
    out[SWERVE_O_XCASE] = (double)cs;
    out[SWERVE_O_XT] = T_min;
    out[SWERVE_O_XY] = y_road;
    out[SWERVE_O_NIT] = 1.0;
    *T_min_o = T_min;
    if (cs == 0) {
        out[SWERVE_O_XCLEAR] = 0.0;
        return false;
    }
    out[SWERVE_O_XR1] = m[0];
    out[SWERVE_O_XR2] = m[1];
    out[SWERVE_O_XT12] = m[2];
    out[SWERVE_O_XT22] = m[3];
    ok0 = judge(wk->segs, nr, n_pre, sp, &psi_cap, &t_mono);
    out[SWERVE_O_XPSI] = psi_cap;
    sp[S_PSICAP] = psi_cap;
    polygons(obs, K, sp, psi_cap, wk->P, wk->meta, &wk->counts);
    ok0 = ok0 && clear_(wk->segs, nr, n_pre, K, sp, wk, wk->P, wk->meta, psi_cap, &t_mono);
    out[SWERVE_O_XCLEAR] = ok0 ? 1.0 : 0.0;
    return ok0;
}

/* _sequence: Algorithm 1's candidate sequence: kk candidates shrink y_lim by y_step (towards
 * y_sh, eq. 17-18), then T_c grows by T_step while below T_hi; nseq <= n_max in all. */
static int sequence(const double *sp, double T_min, int n_max, int *kk_o)
{
    double y_road = sp[S_YROAD], y_sh = sp[S_YSH], y_step = sp[S_YSTEP];
    double T_step = sp[S_TSTEP], T_hi = sp[S_THI];
    int kk = 0, mm = 0;
    while (kk < n_max && y_road - (double)(kk + 1) * y_step > y_sh) {
        kk += 1;
    }
    while (mm < n_max && T_min + (double)(mm + 1) * T_step < T_hi) {
        mm += 1;
    }
    *kk_o = kk;
    return imin_py(n_max, kk + 1 + mm);
}

/* _cand_at: (T_c, y_lim) of Algorithm 1's candidate c_j, from integer multiples (no accumulated
 * rounding). */
static void cand_at(const double *sp, double T_min, int kk, int j, double *T, double *y_lim)
{
    *T = T_min + (double)imax_py(0, j - kk) * sp[S_TSTEP];
    *y_lim = sp[S_YROAD] - (double)imin_py(j, kk) * sp[S_YSTEP];
}

/* _search: Algorithm 1's search: (last candidate of the collision-free prefix, candidates
 * computed incl. c_0; its solve in best_sol, if not c_0). search 0: linear (the paper), c_1,
 * c_2, ... up to the first failure; 1: bisection for the end of that prefix, first probing the
 * last candidate. */
static int search_(const double *pre, int n_pre, const double *obs, int K, const double *sp,
                   swerve_planner_work *wk, double T_min, int kk, int nseq, int search,
                   int *n_it_o, double *best_sol)
{
    int n_it = 1, lo = 0, hi = nseq, i;
    int j = search == 0 ? 1 : nseq - 1;
    double T, y_lim, sol[5];
    while (hi - lo > 1) {
        n_it += 1;
        cand_at(sp, T_min, kk, j, &T, &y_lim);
        if (cand_ok(pre, n_pre, obs, K, sp, wk, T, y_lim, sol)) {
            lo = j;
            for (i = 0; i < 5; i++) {
                best_sol[i] = sol[i];
            }
        } else {
            hi = j;
        }
        j = search == 0 ? lo + 1 : (lo + hi) / 2;
    }
    *n_it_o = n_it;
    return lo;
}

/* algorithm1: Algorithm 1 on one side (side-normalised): shrink y_lim towards y_sh (eq. 17-18),
 * then lengthen T_c; the candidate just computed is the one tested (docs/paper.md, misprint 3);
 * the answer is the last candidate of the collision-free prefix, into a SIDE_OUT vector. */
static void algorithm1(const double *pre, int n_pre, const double *obs, int K, double *sp,
                       int n_max, int search, swerve_planner_work *wk, double *out)
{
    double T_min, Tb, yb, m[4], pk, sol[5];
    sw_tmono t_mono;
    int i, kk, nseq, best, n_it, cs, nr;
    bool ok0;
    for (i = 0; i < SIDE_OUT; i++) {
        out[i] = SW_NAN;
    }
    out[SWERVE_O_FOUND] = 0.0;
    out[SWERVE_O_YSH] = sp[S_YSH];
    work_init(pre, n_pre, K, wk);
    prefix_psi(pre, n_pre, sp);
    ok0 = extreme(pre, n_pre, obs, K, sp, wk, out, &T_min);
    if (!ok0) {
        return;
    }
    nseq = sequence(sp, T_min, n_max, &kk);
    out[SWERVE_O_NSEQ] = (double)nseq;
    best = search_(pre, n_pre, obs, K, sp, wk, T_min, kk, nseq, search, &n_it, sol);
    cand_at(sp, T_min, kk, best, &Tb, &yb);
    if (best == 0) { /* the answer's solve, as found: c_0's (extreme) or the search's */
        sol[0] = out[SWERVE_O_XCASE];
        sol[1] = out[SWERVE_O_XR1];
        sol[2] = out[SWERVE_O_XR2];
        sol[3] = out[SWERVE_O_XT12];
        sol[4] = out[SWERVE_O_XT22];
    }
    cs = (int)sol[0];
    for (i = 0; i < 4; i++) {
        m[i] = sol[i + 1];
    }
    nr = fill_maneuver(wk->segs, n_pre, sp[S_T0], sp[S_Y0], sp[S_PSI0], sp[S_R0], sp[S_V], Tb,
                       m[0], m[1], m[2], m[3]);
    out[SWERVE_O_FOUND] = 1.0;
    out[SWERVE_O_T] = Tb;
    out[SWERVE_O_Y] = yb;
    out[SWERVE_O_CASE] = (double)cs;
    out[SWERVE_O_R1] = m[0];
    out[SWERVE_O_R2] = m[1];
    out[SWERVE_O_T12] = m[2];
    out[SWERVE_O_T22] = m[3];
    out[SWERVE_O_NIT] = (double)n_it;
    (void)judge(wk->segs, nr, n_pre, sp, &pk, &t_mono);
    out[SWERVE_O_PSI] = pk;
}

/* ================================================================== braking.py */

/* brake_state: (distance, speed) of the ego t after a full-braking request (the BrakeParams
 * model of section III's Brake verdict): delay d, jerk J, then deceleration a. */
static void brake_state(double t, double v, double a, double d, double J, double *xo,
                        double *vo)
{
    double tr, tau, x, ts, v1, tau2;
    if (t <= d) {
        *xo = v * t;
        *vo = v;
        return;
    }
    tr = a / J;
    tau = t - d;
    x = v * d;
    if (0.5 * J * tr * tr >= v) { /* stops inside the ramp */
        ts = sqrt(2.0 * v / J);
        tau = fmin_py(tau, ts);
        *xo = x + v * tau - J * cube(tau) / 6.0;
        *vo = fmax_py(v - 0.5 * J * tau * tau, 0.0);
        return;
    }
    if (tau <= tr) {
        *xo = x + v * tau - J * cube(tau) / 6.0;
        *vo = v - 0.5 * J * tau * tau;
        return;
    }
    x += v * tr - J * cube(tr) / 6.0;
    v1 = v - 0.5 * J * tr * tr;
    tau2 = fmin_py(tau - tr, v1 / a);
    *xo = x + v1 * tau2 - 0.5 * a * tau2 * tau2;
    *vo = v1 - a * tau2;
}

/* brake_time_to: time from the braking request until the ego speed is down to vt (>= 0;
 * section III's braking, BrakeParams model). */
static double brake_time_to(double v, double vt, double a, double d, double J)
{
    double tr;
    if (vt >= v) {
        return 0.0;
    }
    tr = a / J;
    if (0.5 * J * tr * tr >= v - vt) {
        return d + sqrt(2.0 * (v - vt) / J);
    }
    return d + tr + (v - 0.5 * J * tr * tr - vt) / a;
}

/* impact_speed: closing speed when the braking ego's lead over vo first reaches gap (t <= ts,
 * section III's braking), closed form: the relative distance x(t) - vo t rises on [0, ts],
 * linear over the dead time d, a cubic over the jerk ramp (tau = t - d <= a / J), a quadratic
 * at full deceleration; the piece holding gap gives v - vo, the cubic's smallest root
 * (trigonometric form) put into v - J tau^2 / 2, or sqrt(w^2 - 2 a (gap - x_r)) from the
 * relative speed w and lead x_r at the ramp's end. */
static double impact_speed(double gap, double v, double vo, double a, double d, double J,
                           double ts)
{
    double dv = v - vo;
    double tau_b, xb, vb, xr, m, arg, tau, w2;
    if (ts <= 0.0 || gap <= dv * d) {
        return dv;
    }
    tau_b = fmin_py(a / J, ts - d);
    brake_state(d + tau_b, v, a, d, J, &xb, &vb);
    xr = xb - vo * (d + tau_b);
    if (gap <= xr) {
        /* J tau^3 / 6 - dv tau + (gap - dv d) = 0: tau^3 + p tau + q = 0, p < 0 <= q */
        m = 2.0 * sqrt(2.0 * dv / J); /* 2 sqrt(-p / 3) */
        arg = fmin_py(fmax_py(-3.0 * (gap - dv * d) / (dv * m), -1.0), 1.0); /* 3 q / (p m) */
        tau = m * cos(acos(arg) / 3.0 - SW_2PI / 3.0);
        tau = fmin_py(fmax_py(tau, 0.0), tau_b);
        return dv - 0.5 * J * tau * tau;
    }
    w2 = (vb - vo) * (vb - vo) - 2.0 * a * (gap - xr);
    return sqrt(fmax_py(w2, 0.0));
}

/* brake_outcome: (relative distance used while slowing to the obstacle's speed, impact closing
 * speed) (section III's braking: the last point to brake). The obstacle stays ahead at constant
 * speed vo; the distance is inf for an oncoming obstacle and when no deceleration is
 * available. */
static void brake_outcome(double gap, double v, double vo, double a, double d, double J,
                          double *drel_o, double *vi_o)
{
    double vt, ts, xs, v_, drel, lim;
    if (a <= 0.0) {
        *drel_o = SW_INF;
        *vi_o = fmax_py(v - vo, 0.0);
        return;
    }
    vt = fmax_py(vo, 0.0);
    ts = brake_time_to(v, vt, a, d, J);
    brake_state(ts, v, a, d, J, &xs, &v_);
    drel = xs - vo * ts;
    if (vo < 0.0) {
        if (gap >= drel) {
            *drel_o = SW_INF;
            *vi_o = -vo;
            return;
        }
        lim = SW_INF;
    } else {
        lim = drel;
        if (gap >= drel) {
            *drel_o = drel;
            *vi_o = 0.0;
            return;
        }
    }
    *drel_o = lim;
    *vi_o = impact_speed(gap, v, vo, a, d, J, ts);
}

/* ================================================================== plan.py */

/* _mirror_rows: dst[:n] = rows src[:n] mirrored by s (+1: copied; -1: a, b, c, psi and y
 * negated): the side normalisation of section III (a right manoeuvre is a mirrored left one). */
static void mirror_rows(const double *src, int n, double s, double *dst)
{
    int k, c;
    for (k = 0; k < n; k++) {
        for (c = 0; c < NCOL; c++) {
            SG(dst, k, c) = SG(src, k, c);
        }
        SG(dst, k, C_A) *= s;
        SG(dst, k, C_B) *= s;
        SG(dst, k, C_C) *= s;
        SG(dst, k, C_PSI) *= s;
        SG(dst, k, C_Y) *= s;
    }
}

/* _side_path: rows (into segs) and their count of a side's eq. (15) manoeuvre man = (T, r1, r2,
 * T12, T22), side-normalised; st0 = (y, psi, r) at t0 in the real frame. */
static int side_path(const double *pre, int n_pre, double sg, double t0, double v,
                     const double *st0, const double *man, double *segs)
{
    mirror_rows(pre, n_pre, sg, segs);
    return fill_maneuver(segs, n_pre, t0, sg * st0[0], sg * st0[1], sg * st0[2], v, man[0],
                         man[1], man[2], man[3], man[4]);
}

/* _lateral_overlap: does |yo + vy t - y0| < half for some t in [t1, t2] (the collision check
 * phase of section III, eq. 12-14)? */
static bool lateral_overlap(double yo, double vy, double t1, double t2, double y0, double half)
{
    double ya = yo + vy * t1 - y0;
    double yb = yo + vy * t2 - y0;
    return fmin_py(ya, yb) < half && fmax_py(ya, yb) > -half;
}

/* _contact_time: first t >= 0 at which the straight-ahead ego (y0, constant v) overlaps the
 * bbox, or inf (the time to collision of every verdict, section III). */
static double contact_time(double gap, double Lo, double Wo, double yo, double vx, double vy,
                           double v, double y0, double L_e, double W_e)
{
    double dv = v - vx;
    double ta, tb, tmp, half, d, la, lb, t1, t2;
    if (fabs(dv) < 1e-12) {
        if (!(gap < 0.0 && 0.0 < gap + Lo + L_e)) {
            return SW_INF;
        }
        ta = 0.0;
        tb = SW_INF;
    } else {
        ta = gap / dv;
        tb = (gap + Lo + L_e) / dv;
        if (dv < 0.0) {
            tmp = ta;
            ta = tb;
            tb = tmp;
        }
    }
    ta = fmax_py(ta, 0.0);
    if (tb <= ta) {
        return SW_INF;
    }
    half = 0.5 * (Wo + W_e);
    d = yo - y0;
    if (fabs(vy) < 1e-12) {
        if (fabs(d) < half) {
            return ta;
        }
        return SW_INF;
    }
    la = (-half - d) / vy;
    lb = (half - d) / vy;
    if (la > lb) {
        tmp = la;
        la = lb;
        lb = tmp;
    }
    t1 = fmax_py(ta, la);
    t2 = fmin_py(tb, lb);
    if (t2 > t1) {
        return t1;
    }
    return SW_INF;
}

/* _area: collision area (eq. 12-13) of one obstacle into out[b:]; the contact time, and
 * whether it is slower, a threat (with its t_s). ego = (v, y, psi, rho, L, W, ...); orow = (gap
 * to bbox rear, L_bb, W_bb, y, v_x, v_y). */
static double area(const double *ego, const double *cfg, const double *orow, int force_threat,
                   double *out, int b, bool *slower_o, bool *threat_o, double *ts_o)
{
    double v = ego[0], y0e = ego[1], L_e = ego[4], W_e = ego[5];
    double ys = cfg[2];
    double gap = orow[0], Lo = orow[1], Wo = orow[2], yo = orow[3], vx = orow[4], vy = orow[5];
    double tc, dv, ts, te, tg1, tg2, half;
    bool behind, slower, threat;
    behind = gap + Lo <= 0.0;
    out[b + SWERVE_A_BEHIND] = behind ? 1.0 : 0.0;
    slower = vx < v && !behind;
    out[b + SWERVE_A_SLOW] = slower ? 1.0 : 0.0;
    out[b + SWERVE_A_THREAT] = 0.0;
    tc = behind ? SW_INF : contact_time(gap, Lo, Wo, yo, vx, vy, v, y0e, L_e, W_e);
    out[b + SWERVE_A_TTC] = tc;
    *slower_o = slower;
    *threat_o = false;
    *ts_o = SW_NAN;
    if (!slower) {
        return tc;
    }
    dv = v - vx;
    ts = gap / dv;
    te = (gap + Lo + L_e) / dv;
    out[b + SWERVE_A_SCS] = v * ts;       /* eq. (12) */
    out[b + SWERVE_A_SCE] = v * te - L_e; /* eq. (13) */
    out[b + SWERVE_A_TS] = ts;
    out[b + SWERVE_A_TE] = te;
    out[b + SWERVE_A_YS] = yo + vy * ts;
    out[b + SWERVE_A_YE] = yo + vy * te;
    tg1 = fmax_py((gap - ys) / dv, 0.0);
    tg2 = (gap + Lo + ys + L_e) / dv;
    half = 0.5 * (Wo + W_e) + ys;
    threat = force_threat != 0 || lateral_overlap(yo, vy, tg1, tg2, y0e, half);
    if (threat && force_threat == 0 && fabs(yo - y0e) >= half) {
        /* it must move into the ego car's corridor first: its tracked lateral speed is
         * believed for cfg[16] s (the lateral horizon) */
        threat = (fabs(yo - y0e) - half) / fmax_py(fabs(vy), 1e-12) <= cfg[16];
    }
    if (threat) {
        out[b + SWERVE_A_THREAT] = 1.0;
    }
    *threat_o = threat;
    *ts_o = ts;
    return tc;
}

/* _threats: collision areas (eq. 12-14), threats (the collision check phase of section III),
 * time to collision; the number of threats (and T_hi, the earliest t_s of a threat). */
static int threats(const double *ego, const double *cfg, const double *obs, int K,
                   int force_threat, double *out, double *T_hi_o)
{
    int nthreat = 0, nslow = 0, j;
    double ttc_min = SW_INF, T_hi = SW_INF, tc, ts;
    bool slower, threat;
    for (j = 0; j < K; j++) {
        tc = area(ego, cfg, obs + ON * j, force_threat, out, OBS0 + OBS_OUT * j, &slower,
                  &threat, &ts);
        ttc_min = fmin_py(ttc_min, tc);
        if (slower) {
            nslow += 1;
        }
        if (threat) {
            nthreat += 1;
            T_hi = fmin_py(T_hi, ts);
        }
    }
    out[SWERVE_H_NTHREAT] = (double)nthreat;
    out[SWERVE_H_NSLOW] = (double)nslow;
    out[SWERVE_H_TTC] = ttc_min;
    if (nthreat == 0) {
        out[SWERVE_H_CODE] = nslow == 0 ? SWERVE_CODE_NO_SLOWER : SWERVE_CODE_NOT_ON_PATH;
    }
    *T_hi_o = T_hi;
    return nthreat;
}

/* _critical: the critical obstacle (section III, eq. 12-13): the earliest contact, else the
 * earliest collision-area start. */
static int critical(const double *out, int K)
{
    double best = SW_INF, key;
    int crit = -1, j, b;
    for (j = 0; j < K; j++) {
        b = OBS0 + OBS_OUT * j;
        if (out[b + SWERVE_A_THREAT] == 1.0) {
            key = out[b + SWERVE_A_TTC] < SW_INF ? out[b + SWERVE_A_TTC] * 1e6 : 1e18;
            key += out[b + SWERVE_A_TS];
            if (key < best) {
                best = key;
                crit = j;
            }
        }
    }
    return crit;
}

/* _needed_shift: y_sh of eq. (17)-(18), side-normalised: the far edge of every threat, grown. */
static double needed_shift(const double *out, const double *obs, int K, double sg, double W_e,
                           double ys)
{
    double y_sh = -SW_INF, yy;
    int j, b;
    for (j = 0; j < K; j++) {
        b = OBS0 + OBS_OUT * j;
        if (out[b + SWERVE_A_THREAT] == 1.0) {
            yy = fmax_py(sg * out[b + SWERVE_A_YS], sg * out[b + SWERVE_A_YE]);
            y_sh = fmax_py(y_sh, yy + 0.5 * obs[ON * j + 2] + 0.5 * W_e + ys);
        }
    }
    return y_sh;
}

/* _side_problem: sp (the S_* scalars) of one side (rho_max of section III-D.1, eq. 15-18):
 * mirrored start, curvature
 * limits R1, R2 (rho_max less the worst road curvature and the lane's offset term dk_lane), road
 * band, candidate sequence. */
static void side_problem(const double *ego, const double *road, const double *cfg,
                         const double *obs, int K, double t0, const double *st0,
                         double rho_max, double dk_lane, int side, const double *out,
                         double *sp)
{
    double v = ego[0], W_e = ego[5];
    double left = road[0], right = road[1], k_lo = road[3], k_hi = road[4];
    double ys = cfg[2], em = cfg[7];
    double yt0 = st0[0], pt0 = st0[1], rt0 = st0[2];
    double sg = side == 0 ? 1.0 : -1.0;
    double kn_hi = fmax_py(sg * k_lo, sg * k_hi);
    double kn_lo = fmin_py(sg * k_lo, sg * k_hi);
    double y_road = side == 0 ? (left - 0.5 * W_e - em) : -(right + 0.5 * W_e + em);
    double y_lo = side == 0 ? (right + 0.5 * W_e + em) : -(left - 0.5 * W_e - em);
    sp[S_T0] = t0;
    sp[S_Y0] = sg * yt0;
    sp[S_PSI0] = sg * pt0;
    sp[S_R0] = sg * rt0;
    sp[S_V] = v;
    sp[S_R1] = rho_max - kn_hi - dk_lane;
    sp[S_R2] = rho_max + kn_lo - dk_lane;
    sp[S_YS] = ys;
    sp[S_LE] = ego[4];
    sp[S_WE] = W_e;
    sp[S_TOL] = cfg[10];
    sp[S_YLO] = fmin_py(y_lo, sg * yt0);
    sp[S_YHI] = fmax_py(y_road, sg * yt0);
    sp[S_RATE] = cfg[14];
    sp[S_TMIN] = cfg[1];
    sp[S_TSTEP] = cfg[4];
    sp[S_THI] = out[SWERVE_H_THI];
    sp[S_YROAD] = y_road;
    sp[S_YSH] = needed_shift(out, obs, K, sg, W_e, ys);
    sp[S_YSTEP] = cfg[3];
}

/* _no_swerve: a side's answer below V_STEER_MIN (section III: brake at walking pace): nothing
 * planned, nothing computed. */
static void no_swerve(double *so)
{
    int i;
    for (i = 0; i < SIDE_OUT; i++) {
        so[i] = SW_NAN;
    }
    so[SWERVE_O_FOUND] = 0.0;
    so[SWERVE_O_XCASE] = 0.0;
    so[SWERVE_O_XCLEAR] = 0.0;
    so[SWERVE_O_NIT] = 0.0;
}

/* _both_sides: Algorithm 1 on both sides, side-normalised (prefix, obstacles and road
 * mirrored). */
static void both_sides(const double *ego, const double *road, const double *cfg,
                       const double *obs, int K, const double *pre, int n_pre, double t0,
                       const double *st0, double rho_max, double *out,
                       swerve_planner_work *wk)
{
    double left = road[0], right = road[1];
    double k_lo = road[3], k_hi = road[4];
    double yx = fmax_py(fabs(left), fabs(right));
    double ak = fmax_py(fabs(k_lo), fabs(k_hi));
    double dk_lane = ak * ak * yx / fmax_py(1.0 - ak * yx, 1e-6);
    double *pre_n = wk->pre_n, *obs_n = wk->obs_n, *sp = wk->sp, *so;
    double sg;
    int side, j, i;
    for (i = 0; i < ON * K; i++) {
        obs_n[i] = obs[i];
    }
    for (side = 0; side < 2; side++) {
        so = out + HEAD + SIDE_OUT * side;
        if (ego[0] < SWERVE_V_STEER_MIN) { /* walking pace: no swerve, brake */
            no_swerve(so);
            continue;
        }
        sg = side == 0 ? 1.0 : -1.0;
        mirror_rows(pre, n_pre, sg, pre_n);
        mirror_rows(pre, n_pre, sg, wk->segs); /* every candidate's prefix rows (cand) */
        for (j = 0; j < K; j++) {
            obs_n[ON * j + 3] = sg * obs[ON * j + 3];
            obs_n[ON * j + 5] = sg * obs[ON * j + 5];
        }
        side_problem(ego, road, cfg, obs, K, t0, st0, rho_max, dk_lane, side, out, sp);
        algorithm1(pre_n, n_pre, obs_n, K, sp, (int)cfg[5], (int)cfg[11], wk, so);
    }
}

/* _choose_side: the side with the lower peak curvature (tie: left), hysteresis towards
 * prefer_side (section III, Algorithm 1 on both sides); or -1. */
static int choose_side(const double *out, double rt0, double kappa, int prefer_side,
                       double hyst)
{
    double peaks[2] = {SW_INF, SW_INF};
    const double *so;
    double sg, k_n, pk;
    int side, chosen = -1, other;
    for (side = 0; side < 2; side++) {
        so = out + HEAD + SIDE_OUT * side;
        if (so[SWERVE_O_FOUND] == 1.0) {
            sg = side == 0 ? 1.0 : -1.0; /* side-normalised ego and road curvatures */
            k_n = sg * kappa;
            pk = fmax_py(fmax_py(fmax_py(fabs(sg * rt0 + k_n), fabs(so[SWERVE_O_R1] + k_n)),
                                 fabs(-so[SWERVE_O_R2] + k_n)), fabs(k_n));
            peaks[side] = pk;
        }
    }
    if (peaks[0] < SW_INF || peaks[1] < SW_INF) {
        chosen = peaks[0] <= peaks[1] ? 0 : 1;
        if (prefer_side >= 0 && peaks[prefer_side] < SW_INF) {
            other = 1 - prefer_side;
            if (!(peaks[other] < (1.0 - hyst) * peaks[prefer_side])) {
                chosen = prefer_side;
            }
        }
    }
    return chosen;
}

/* _braking: braking numbers (section III's Brake: H_LB of the critical obstacle, H_IMP); does
 * braking avoid every threat? Full braking at mu g, or less when the ego state says so
 * (ego[6]). */
static bool braking(const double *ego, const double *cfg, const double *obs, int K, int crit,
                    double *out)
{
    double v = ego[0], ys = cfg[2], bd = cfg[8], bj = cfg[9];
    double a_max = cfg[0] * SWERVE_G;
    double t_imp = SW_INF, imp = 0.0, drel, vi, tt;
    bool brake_ok = true;
    int j, b;
    if (ego[6] == ego[6]) {
        a_max = fmin_py(a_max, ego[6]);
    }
    for (j = 0; j < K; j++) {
        b = OBS0 + OBS_OUT * j;
        if (out[b + SWERVE_A_THREAT] != 1.0) {
            continue;
        }
        brake_outcome(obs[ON * j], v, obs[ON * j + 4], a_max, bd, bj, &drel, &vi);
        if (j == crit) {
            out[SWERVE_H_LB] = drel;
        }
        if (!(obs[ON * j] >= drel + ys)) {
            brake_ok = false;
        }
        if (vi > 0.0) {
            tt = out[b + SWERVE_A_TTC];
            if (tt < t_imp || imp == 0.0) {
                t_imp = tt;
                imp = vi;
            }
        }
    }
    out[SWERVE_H_IMP] = imp;
    return brake_ok;
}

/* The arguments' checks every entry point shares: SWERVE_OK or a SWERVE_E_* code. */
static int check_args(const swerve_planner_work *wk, const double *ego, const double *road,
                      const double *cfg, const double *obs, int32_t n_obs, const double *pre,
                      int32_t n_pre, const double *out)
{
    if (wk == NULL || ego == NULL || road == NULL || cfg == NULL || out == NULL || n_obs < 0
        || n_pre < 0 || (n_obs > 0 && obs == NULL) || (n_pre > 0 && pre == NULL)) {
        return SWERVE_E_BAD_ARG;
    }
    if (n_obs > SWERVE_MAX_OBSTACLES) {
        return SWERVE_E_TOO_MANY_OBSTACLES;
    }
    if (n_pre > SWERVE_MAX_PREFIX) {
        return SWERVE_E_PREFIX_TOO_LONG;
    }
    return SWERVE_OK;
}

/* plan_kernel: detection to verdict (section III, Algorithm 1): collision areas (eq. 12-14),
 * threats, both sides of Algorithm 1 (eq. 15-18), the side, braking (the Brake verdict). */
int swerve_plan(swerve_planner_work *wk, const double *ego, const double *road,
                const double *cfg, const double *obs, int32_t n_obs, const double *pre,
                int32_t n_pre, double t0, int32_t force_threat, int32_t prefer_side,
                double *out, double *segs_out)
{
    int K = (int)n_obs, np_ = (int)n_pre;
    double v, kappa, rho_max, st0[3], T_hi, man[5], sg;
    const double *so;
    int i, nthreat, crit, chosen, nr, rc;
    bool brake_ok;
    rc = check_args(wk, ego, road, cfg, obs, n_obs, pre, n_pre, out);
    if (rc != SWERVE_OK) {
        return rc;
    }
    if (segs_out == NULL || prefer_side > 1) {
        return SWERVE_E_BAD_ARG;
    }
    wk->counts.solves = 0;
    wk->counts.polygons = 0;
    wk->counts.clears = 0;
    wk->counts.intervals = 0;
    wk->memo.have = 0; /* the solve memo: empty (the block's contents mean nothing yet) */
    v = ego[0];
    kappa = road[2];
    for (i = 0; i < SWERVE_OUT_SIZE(K); i++) {
        out[i] = SW_NAN;
    }
    rho_max = fmin_py(cfg[6] * cfg[0] * SWERVE_G / (v * v), cfg[15]);
    out[SWERVE_H_RHOMAX] = rho_max;
    /* state at the manoeuvre start (end of the prefix) */
    if (np_ > 0) {
        state_at(pre, np_, v, t0, &st0[0], &st0[1], &st0[2]);
    } else {
        st0[0] = ego[1];
        st0[1] = ego[2];
        st0[2] = ego[3] - kappa;
    }
    out[SWERVE_H_Y0] = st0[0];
    out[SWERVE_H_P0] = st0[1];
    out[SWERVE_H_R0] = st0[2];
    /* collision areas (eq. 12-14, raw), threats, time to collision */
    nthreat = threats(ego, cfg, obs, K, (int)force_threat, out, &T_hi);
    if (nthreat == 0) {
        return SWERVE_OK;
    }
    crit = critical(out, K);
    out[SWERVE_H_CRIT] = (double)crit;
    out[SWERVE_H_THI] = T_hi;
    both_sides(ego, road, cfg, obs, K, pre, np_, t0, st0, rho_max, out, wk);
    chosen = choose_side(out, st0[2], kappa, (int)prefer_side, cfg[13]);
    out[SWERVE_H_SIDE] = (double)chosen;
    brake_ok = braking(ego, cfg, obs, K, crit, out);
    if ((int)cfg[12] == 1 && brake_ok) {
        out[SWERVE_H_CODE] = SWERVE_CODE_BRAKE_POLICY;
    } else if (chosen >= 0) {
        out[SWERVE_H_CODE] = SWERVE_CODE_AVOID;
    } else {
        out[SWERVE_H_CODE] = SWERVE_CODE_BRAKE_NONE;
    }
    if (chosen >= 0) { /* the chosen manoeuvre's path, real frame */
        so = out + HEAD + SIDE_OUT * chosen;
        sg = chosen == 0 ? 1.0 : -1.0;
        man[0] = so[SWERVE_O_T];
        man[1] = so[SWERVE_O_R1];
        man[2] = so[SWERVE_O_R2];
        man[3] = so[SWERVE_O_T12];
        man[4] = so[SWERVE_O_T22];
        nr = side_path(pre, np_, sg, t0, v, st0, man, wk->path);
        mirror_rows(wk->path, nr, sg, segs_out);
    }
    return SWERVE_OK;
}

/* _clear_at: does the path clear obstacle row moved to gap (eq. 14; fp = v, L_e, W_e, ys, tol,
 * e, t_mono, psi_pk)? Its polygon goes to wk->P, wk->meta (polygon 0). */
static bool clear_at(const double *segs, int n, const double *fp, double *row, double gap,
                     swerve_planner_work *wk)
{
    double v = fp[0], L_e = fp[1], W_e = fp[2], ys = fp[3], tol = fp[4], e = fp[5];
    double pk = fp[7];
    sw_tmono t_mono = tmono_known(fp[6]);
    row[0] = gap;
    wk->counts.polygons += 1;
    build_poly(row, ys, v, L_e, e, T_CAP, wk->P, wk->meta, 0);
    r_ends(segs, n, wk->rend);
    return path_clear_w(segs, n, v, L_e, W_e, tol, wk->P, wk->meta, 1, &t_mono, pk, wk->rend,
                        -1, wk->stack, &wk->counts);
}

/* _steer_point: smallest gap (to 2 cm) at which this path clears the obstacle (last point to
 * steer, section III's verdicts), by bisection, or NaN; foot = (v, L_e, W_e, ys, tol);
 * clear_now: the path is known to clear it at its current gap; ub: a gap already found for
 * another path. */
static double steer_point(const double *segs, int n, const double *foot, const double *orow,
                          double psi_pk, bool clear_now, double g_hi, double ub,
                          swerve_planner_work *wk)
{
    double *meta = wk->meta, *row = wk->row;
    double v = foot[0], W_e = foot[2];
    double pk, t_mono, fp[8], g_now, lo, hi, mid;
    int i;
    for (i = 0; i < PMETA; i++) {
        meta[i] = 0.0;
    }
    path_props(segs, n, v, &pk, &t_mono);
    psi_pk = fmax_py(psi_pk, pk);
    for (i = 0; i < 5; i++) {
        fp[i] = foot[i];
    }
    fp[5] = e_of_psi(W_e, psi_pk);
    fp[6] = t_mono;
    fp[7] = psi_pk;
    for (i = 0; i < ON; i++) {
        row[i] = orow[i];
    }
    g_now = orow[0];
    if (clear_now || clear_at(segs, n, fp, row, g_now, wk)) {
        lo = 0.0;
        hi = g_now;
    } else {
        lo = g_now;
        hi = g_hi;
        if (ub < hi) {
            hi = ub;
        }
        if (!clear_at(segs, n, fp, row, hi, wk)) {
            return SW_NAN;
        }
    }
    if (ub < hi) {
        if (!clear_at(segs, n, fp, row, ub, wk)) {
            return SW_NAN;
        }
        hi = ub;
    }
    if (lo <= 0.0) {
        lo = 0.0;
        if (clear_at(segs, n, fp, row, 0.0, wk)) {
            return 0.0;
        }
    }
    while (hi - lo > 0.02) {
        mid = 0.5 * (lo + hi);
        if (clear_at(segs, n, fp, row, mid, wk)) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    return hi;
}

/* steer_point_kernel: last_point_to_steer (section III's verdicts): the smallest gap of the
 * critical obstacle that the quickest manoeuvre (c_0) of either side still clears (bisection,
 * 2 cm); NaN if none does at any gap. */
int swerve_steer_point(swerve_planner_work *wk, const double *ego, const double *road,
                       const double *cfg, const double *obs, int32_t n_obs, const double *pre,
                       int32_t n_pre, double t0, const double *out, double *result)
{
    double v, L_e, W_e, left, right, em, foot[5], st0[3], ls, man[5], sg, T_x, y_hi, y_lo;
    double rown[ON], t_fin, g_hi, spt;
    const double *so, *orow;
    int crit, side, nr, i, rc;
    rc = check_args(wk, ego, road, cfg, obs, n_obs, pre, n_pre, out);
    if (rc != SWERVE_OK) {
        return rc;
    }
    if (result == NULL || !(out[SWERVE_H_CRIT] >= 0.0 && out[SWERVE_H_CRIT] < (double)n_obs)) {
        return SWERVE_E_BAD_ARG;
    }
    wk->counts.solves = 0;
    wk->counts.polygons = 0;
    wk->counts.clears = 0;
    wk->counts.intervals = 0;
    v = ego[0];
    L_e = ego[4];
    W_e = ego[5];
    left = road[0];
    right = road[1];
    em = cfg[7];
    foot[0] = v;
    foot[1] = L_e;
    foot[2] = W_e;
    foot[3] = cfg[2];
    foot[4] = cfg[10];
    crit = (int)out[SWERVE_H_CRIT];
    st0[0] = out[SWERVE_H_Y0];
    st0[1] = out[SWERVE_H_P0];
    st0[2] = out[SWERVE_H_R0];
    ls = SW_INF;
    orow = obs + ON * crit;
    for (side = 0; side < 2; side++) {
        so = out + HEAD + SIDE_OUT * side;
        if (so[SWERVE_O_XCASE] == 0.0) {
            continue;
        }
        sg = side == 0 ? 1.0 : -1.0;
        T_x = so[SWERVE_O_XT]; /* the extreme's period: T_min, or longer for the steering rate */
        man[0] = T_x;
        man[1] = so[SWERVE_O_XR1];
        man[2] = so[SWERVE_O_XR2];
        man[3] = so[SWERVE_O_XT12];
        man[4] = so[SWERVE_O_XT22];
        nr = side_path(pre, (int)n_pre, sg, t0, v, st0, man, wk->path);
        y_hi = side == 0 ? (left - 0.5 * W_e - em) : -(right + 0.5 * W_e + em);
        y_lo = side == 0 ? (right + 0.5 * W_e + em) : -(left - 0.5 * W_e - em);
        if (!in_road(wk->path, nr, v, t0, fmin_py(y_lo, sg * st0[0]),
                     fmax_py(y_hi, sg * st0[0]))) {
            continue;
        }
        for (i = 0; i < ON; i++) {
            rown[i] = orow[i];
        }
        rown[3] = sg * orow[3];
        rown[5] = sg * orow[5];
        t_fin = t0 + T_x + so[SWERVE_O_XT12] + so[SWERVE_O_XT22];
        g_hi = fmax_py(orow[0], 0.0) + (v - fmin_py(orow[4], 0.0)) * t_fin + 2.0 * (
            L_e + orow[1]) + 1.0;
        spt = steer_point(wk->path, nr, foot, rown, so[SWERVE_O_XPSI],
                          so[SWERVE_O_XCLEAR] == 1.0, g_hi, ls, wk);
        if (spt == spt) {
            ls = fmin_py(ls, spt);
        }
    }
    *result = ls < SW_INF ? ls : SW_NAN;
    return SWERVE_OK;
}

/* sizeof(swerve_planner_work), for callers that cannot see the struct (ctypes). */
size_t swerve_planner_work_size(void)
{
    return sizeof(swerve_planner_work);
}
