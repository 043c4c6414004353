/* swerve_planner.h: the evasive-steering planner (paper section III: collision areas eq. 12-14,
 * the closed-form manoeuvre of eq. 15-16, Algorithm 1, braking) as dependency-free C99.
 *
 * A faithful translation of swerve's numba kernels swerve.planning.kernels.plan_kernel and
 * steer_point_kernel: the same operations in the same order (less what need not be computed
 * again, and tests that bounds decide with room to spare: swerve_planner.c), so that a plan
 * agrees with the Python one to rounding (tests/export/test_c_planner.py). Shipped with swerve
 * (`swerve export c` writes it); do not edit one side without the other: the layout constants
 * below are checked against the Python ones (swerve.export.c_planner.layout_mismatches).
 *
 * C99; only <math.h>, <stdint.h>, <stdbool.h>, <stddef.h>; no heap, no recursion, no I/O, no
 * state at file scope: every buffer is a member of the caller's swerve_planner_work, sized at
 * compile time (SWERVE_MAX_OBSTACLES, SWERVE_MAX_PREFIX). The run-time configuration (friction,
 * T_min, T_r, the vehicle's size, the limits) comes in the ego, road and config rows, laid out
 * as swerve.planning.types builds EgoState._row, RoadLimits._row and PlannerConfig._row.
 */
#ifndef SWERVE_PLANNER_H
#define SWERVE_PLANNER_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ------------------------------------------------------------------ compile-time sizes */
/* Most obstacles one plan takes (more: SWERVE_E_TOO_MANY_OBSTACLES). */
#ifndef SWERVE_MAX_OBSTACLES
#define SWERVE_MAX_OBSTACLES 64
#endif
/* Most rows of the reference prefix on [0, t0] (more: SWERVE_E_PREFIX_TOO_LONG); at most 57,
 * so that a path (prefix, T1..T6, tail) has at most 64 rows, the station stack's reserve. */
#ifndef SWERVE_MAX_PREFIX
#define SWERVE_MAX_PREFIX 32
#endif
/* Rows of a path: the prefix, T1..T6 of eq. (15) and the tail. */
#define SWERVE_MAX_ROWS (SWERVE_MAX_PREFIX + 7)

/* ------------------------------------------------------------------ input rows */
/* ego = (v, y, psi, rho, length, width, a_brake (NaN: mu g)), EgoState._row */
#define SWERVE_EGO_N 7
/* road = (left, right, kappa, kappa_min, kappa_max), RoadLimits._row */
#define SWERVE_ROAD_N 5
/* cfg = (mu, T_min, y_safe, y_step, T_step, n_max, accel_margin, edge_margin, brake delay
 * (+ latency), brake jerk, station_tol, search (0 linear, 1 bisect), policy (0 steer-first,
 * 1 brake-first), side_hysteresis, rho_rate_max, rho_lock, lateral_horizon_s),
 * PlannerConfig._row */
#define SWERVE_CFG_N 17
/* one obstacle = (gap to bbox rear, L_bb, W_bb, y centre, v_x, v_y) */
#define SWERVE_OBS_N 6

/* ------------------------------------------------------------------ path rows (layout.py) */
/* A path is a table of rows [t_k, D_k, a, b, c, w, psi_k, y_k]: on tau = t - t_k in [0, D_k]
 * the relative curvature is r = a sin(w tau) + b cos(w tau) + c; the last row is the tail. */
#define SWERVE_NCOL 8
#define SWERVE_C_T 0
#define SWERVE_C_D 1
#define SWERVE_C_A 2
#define SWERVE_C_B 3
#define SWERVE_C_C 4
#define SWERVE_C_W 5
#define SWERVE_C_PSI 6
#define SWERVE_C_Y 7
/* vertices of a collision polygon (swept octagon: <= 10), per polygon meta entries */
#define SWERVE_MAXV 12
#define SWERVE_PMETA 8
/* station intervals of the footprint test (clearance.py STACK) */
#define SWERVE_STACK 256
/* scalars of one side's problem (algorithm.py SIDE_N) */
#define SWERVE_SIDE_N 23

/* ------------------------------------------------------------------ the output vector */
/* out = head (HEAD), the left and the right side's Algorithm 1 answer (SIDE_OUT each), then per
 * obstacle j its collision area (OBS_OUT entries from SWERVE_OBS0 + SWERVE_OBS_OUT j). */
#define SWERVE_HEAD 16
#define SWERVE_SIDE_OUT 24
#define SWERVE_OBS_OUT 12
#define SWERVE_OBS0 (SWERVE_HEAD + 2 * SWERVE_SIDE_OUT)
#define SWERVE_OUT_SIZE(k) (SWERVE_OBS0 + SWERVE_OBS_OUT * (k))
/* head entries */
#define SWERVE_H_CODE 0
#define SWERVE_H_SIDE 1
#define SWERVE_H_CRIT 2
#define SWERVE_H_TTC 3
#define SWERVE_H_LB 4
#define SWERVE_H_LS 5
#define SWERVE_H_IMP 6
#define SWERVE_H_RHOMAX 7
#define SWERVE_H_THI 8
#define SWERVE_H_Y0 9
#define SWERVE_H_P0 10
#define SWERVE_H_R0 11
#define SWERVE_H_NTHREAT 12
#define SWERVE_H_NSLOW 13
/* a side's entries (Algorithm 1: the accepted candidate, then the extreme c_0) */
#define SWERVE_O_FOUND 0
#define SWERVE_O_T 1
#define SWERVE_O_Y 2
#define SWERVE_O_CASE 3
#define SWERVE_O_R1 4
#define SWERVE_O_R2 5
#define SWERVE_O_T12 6
#define SWERVE_O_T22 7
#define SWERVE_O_NIT 8
#define SWERVE_O_PSI 9
#define SWERVE_O_XCASE 10
#define SWERVE_O_XR1 11
#define SWERVE_O_XR2 12
#define SWERVE_O_XT12 13
#define SWERVE_O_XT22 14
#define SWERVE_O_XCLEAR 15
#define SWERVE_O_XPSI 16
#define SWERVE_O_XT 17
#define SWERVE_O_XY 18
#define SWERVE_O_YSH 19
#define SWERVE_O_NSEQ 20
/* an obstacle's entries (its collision area, eq. 12-13) */
#define SWERVE_A_SLOW 0
#define SWERVE_A_SCS 1
#define SWERVE_A_SCE 2
#define SWERVE_A_YS 3
#define SWERVE_A_YE 4
#define SWERVE_A_TS 5
#define SWERVE_A_TE 6
#define SWERVE_A_THREAT 7
#define SWERVE_A_TTC 8
#define SWERVE_A_BEHIND 9
/* verdict codes in out[SWERVE_H_CODE] */
#define SWERVE_CODE_NO_SLOWER 0
#define SWERVE_CODE_NOT_ON_PATH 1
#define SWERVE_CODE_AVOID 2
#define SWERVE_CODE_BRAKE_NONE 3
#define SWERVE_CODE_BRAKE_POLICY 4

/* ------------------------------------------------------------------ constants */
#define SWERVE_G 9.81                     /* gravitational acceleration [m/s^2] */
#define SWERVE_V_STEER_MIN 1.3888888888888888 /* 5 km/h: no swerve below [m/s] */
#define SWERVE_T_CAP 60.0                 /* horizon of a collision window [s] */
#define SWERVE_PIECE_S 0.5                /* initial station interval of the footprint test [s] */
#define SWERVE_T_RATE_CAP 30.0            /* longest period tried for a steerable c_0 [s] */

/* ------------------------------------------------------------------ return codes */
#define SWERVE_OK 0
#define SWERVE_E_TOO_MANY_OBSTACLES (-1)  /* n_obs > SWERVE_MAX_OBSTACLES: nothing planned */
#define SWERVE_E_PREFIX_TOO_LONG (-2)     /* n_pre > SWERVE_MAX_PREFIX: nothing planned */
#define SWERVE_E_BAD_ARG (-3)             /* a NULL pointer, a negative count, prefer_side > 1,
                                             or (steer point) no critical obstacle in out */

/* What the last swerve_plan (or swerve_steer_point) call computed: its operation count, reset
 * by each call (the worst case over many plans is what a real-time budget needs).
 *
 * Worst case of one swerve_plan, with N = cfg n_max and K obstacles (both sides counted;
 * swerve.export.c_planner.op_bounds computes it, the tests hold every plan to it):
 *   solves   <= 2 (S + 2) + 2 Q,  polygons <= 2 K (S + 1),  clears <= 2 (S + 1),
 * S = N - 1 candidates for the linear search (cfg search 0), 1 + ceil(log2(N - 1)) bisecting;
 * Q = 0 without a steering-rate limit (cfg rho_rate_max inf), else the period search of c_0,
 * 14 + ceil(ln(30 s / T_min) / ln 1.25) + 1. The defaults (N = 50, linear, no rate limit, at
 * most 3 obstacles) give at most 102 solves, 300 polygons, 100 clears; each clear tests at most
 * K polygons, over station intervals halved down to the tolerance (no closed bound; measured:
 * at most 341 in one plan over the 10 000 of `swerve bench plan --impl c`, which prints them). */
typedef struct {
    uint32_t solves;    /* closed-form solves of eq. (15)-(16), one per candidate tried */
    uint32_t polygons;  /* collision polygons built (eq. 12-14) */
    uint32_t clears;    /* footprint tests of a whole path against the polygons */
    uint32_t intervals; /* station intervals tested (a footprint against one polygon) */
} swerve_planner_counts;

/* What a closed-form solve (eq. 15-16) computed that does not depend on its target y_lim, for
 * the next solve of the same start state, period and limits (key, bit for bit): Algorithm 1's
 * first candidates all have c_0's period. Internal to swerve_plan. */
typedef struct {
    double key[7];  /* y0, psi0, rho0, v, T, R1, R2 */
    double c3[7];   /* case 3: y00, p00, a11, a12, a21, a22, det */
    double c2a[5];  /* case 2 (first plateau): pa, d, f0, and the quadratic's A, B */
    double c2b[5];  /* case 2 (second plateau): the same */
    double c1[4];   /* case 1: p0, f0, A, B */
    int32_t have;   /* 0: empty; bit 0: keyed; bits 1..4: c3, c2a, c2b, c1 hold values */
} swerve_solve_memo;

/* Every buffer one plan needs, in one block the caller owns (a static, or on its stack):
 * about 97 kB with the default sizes. Its contents between calls mean nothing but counts. */
typedef struct {
    swerve_planner_counts counts;                 /* the last call's operation count */
    double segs[SWERVE_MAX_ROWS * SWERVE_NCOL];   /* a candidate's rows */
    double path[SWERVE_MAX_ROWS * SWERVE_NCOL];   /* the chosen (or c_0) path's rows */
    double pre_n[SWERVE_MAX_PREFIX * SWERVE_NCOL]; /* the prefix, side-normalised */
    double obs_n[SWERVE_MAX_OBSTACLES * SWERVE_OBS_N]; /* the obstacles, side-normalised */
    double P[SWERVE_MAX_OBSTACLES * SWERVE_MAXV * 6]; /* polygons for the extreme's peak */
    double meta[SWERVE_MAX_OBSTACLES * SWERVE_PMETA];
    double Pt[SWERVE_MAX_OBSTACLES * SWERVE_MAXV * 6]; /* ... and for a larger peak */
    double mt[SWERVE_MAX_OBSTACLES * SWERVE_PMETA];
    double rend[SWERVE_MAX_ROWS * 2];             /* |r| at the ends of every row */
    double stack[SWERVE_STACK * 2];               /* station intervals */
    double sp[SWERVE_SIDE_N];                     /* the scalars of one side's problem */
    double row[SWERVE_OBS_N];                     /* an obstacle moved (steer point) */
    swerve_solve_memo memo;                       /* the last solve's target-free part */
} swerve_planner_work;

/* Detection to verdict (section III; plan_kernel): collision areas (eq. 12-14), threats, both
 * sides of Algorithm 1 (eq. 15-18), braking. ego, road, cfg: the rows above; obs: n_obs rows of
 * SWERVE_OBS_N; pre: n_pre rows of SWERVE_NCOL, the reference on [0, t0] (real frame, relative
 * curvature; n_pre = 0: straight from the ego state); force_threat != 0: every slower obstacle is
 * a threat; prefer_side: -1 none, 0 left, 1 right (hysteresis). Writes out
 * (SWERVE_OUT_SIZE(n_obs) entries) and, when a side is chosen, the chosen path's n_pre + 7 rows
 * to segs_out. Returns SWERVE_OK, or a negative SWERVE_E_* code (then nothing is written). */
int swerve_plan(swerve_planner_work *wk, const double *ego, const double *road,
                const double *cfg, const double *obs, int32_t n_obs, const double *pre,
                int32_t n_pre, double t0, int32_t force_threat, int32_t prefer_side,
                double *out, double *segs_out);

/* last_point_to_steer (steer_point_kernel): the smallest gap of the critical obstacle that the
 * quickest manoeuvre (c_0) of either side still clears (bisection to 2 cm), NaN if none does;
 * out is the vector swerve_plan wrote for the same inputs. Returns SWERVE_OK (the gap in
 * *result) or a negative SWERVE_E_* code. */
int swerve_steer_point(swerve_planner_work *wk, const double *ego, const double *road,
                       const double *cfg, const double *obs, int32_t n_obs, const double *pre,
                       int32_t n_pre, double t0, const double *out, double *result);

/* sizeof(swerve_planner_work), for callers that cannot see the struct (ctypes). */
size_t swerve_planner_work_size(void);

#ifdef __cplusplus
}
#endif

#endif /* SWERVE_PLANNER_H */
