/* swerve_planner_bench.c: the benchmark harness of the C planner (`swerve bench plan --impl c`).
 *
 * Times each swerve_plan call with clock_gettime(CLOCK_MONOTONIC) and keeps its operation
 * count. Compiled only to benchmark, beside swerve_planner.c: never part of the exported planner
 * (which makes no system call). C99 with POSIX clocks.
 */
#define _POSIX_C_SOURCE 199309L

#include <time.h>

#include "swerve_planner.h"

/* A monotonic clock reading [ns]. */
static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

/* Plan n scenarios back to back, each timed alone: scenario i has the rows ego + 7 i, road +
 * 5 i, cfg + 17 i, the obstacles obs rows [obs_off[i], obs_off[i + 1]) and the prefix pre rows
 * [pre_off[i], pre_off[i + 1]), t0[i]; no forced threat, no preferred side (as swerve's plan).
 * Writes ns[i] (the call's wall time), code[i] (its verdict code) and counts[4 i ..] (solves,
 * polygons, clears, intervals). Returns SWERVE_OK or the first negative code. */
int swerve_bench_plans(swerve_planner_work *wk, int32_t n, const double *ego, const double *road,
                       const double *cfg, const double *obs, const int32_t *obs_off,
                       const double *pre, const int32_t *pre_off, const double *t0, double *ns,
                       double *code, uint32_t *counts);

int swerve_bench_plans(swerve_planner_work *wk, int32_t n, const double *ego, const double *road,
                       const double *cfg, const double *obs, const int32_t *obs_off,
                       const double *pre, const int32_t *pre_off, const double *t0, double *ns,
                       double *code, uint32_t *counts)
{
    double out[SWERVE_OUT_SIZE(SWERVE_MAX_OBSTACLES)];
    double segs[SWERVE_MAX_ROWS * SWERVE_NCOL];
    double t_a, t_b;
    int32_t i;
    int rc;
    for (i = 0; i < n; i++) {
        t_a = now_ns();
        rc = swerve_plan(wk, ego + SWERVE_EGO_N * i, road + SWERVE_ROAD_N * i,
                         cfg + SWERVE_CFG_N * i, obs + SWERVE_OBS_N * obs_off[i],
                         obs_off[i + 1] - obs_off[i], pre + SWERVE_NCOL * pre_off[i],
                         pre_off[i + 1] - pre_off[i], t0[i], 0, -1, out, segs);
        t_b = now_ns();
        if (rc != SWERVE_OK) {
            return rc;
        }
        ns[i] = t_b - t_a;
        code[i] = out[SWERVE_H_CODE];
        counts[4 * i] = wk->counts.solves;
        counts[4 * i + 1] = wk->counts.polygons;
        counts[4 * i + 2] = wk->counts.clears;
        counts[4 * i + 3] = wk->counts.intervals;
    }
    return SWERVE_OK;
}
