/* The timing harness of the codegen benchmarks (bench_model_terms.c, bench_vector_trig.c, and make bench's
 * benchmarks/suite/suite_main.c), for the report's arm.
 *
 * Method: seeded states (splitmix64; q uniform in [-pi, pi], enough states that the branch predictor
 * cannot learn libm's argument reduction), contenders checked equal block by block (each output block
 * to a tolerance of its largest entry over the sample: C dq cancels near small dq, so per state it has
 * no scale) before any timing, then rounds in which each contender runs once over all states, the
 * order rotated every round; thread CPU time per state (median, min, max over rounds) as the headline,
 * wall time beside it. Every contender sits behind one signature and calls into another translation
 * unit, so nothing is inlined into the timing loop.
 */
#ifndef BENCH_HARNESS_H
#define BENCH_HARNESS_H

#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "arm3.h"

#define BENCH_N ARM3_DOF
#define BENCH_PI 3.14159265358979323846

typedef void bench_fn(const double *q, const double *dq, const double *tau, const arm3_params *p, double *out);

typedef struct {
    const char *name;
    bench_fn *fn;
} bench_contender;

typedef struct {
    int states, rounds;
    double *q, *dq, *tau; /* states x BENCH_N each */
    arm3_params p;        /* the robot file's values */
} bench_run;

typedef struct {
    double median, min, max, wall_median; /* ns per state */
} bench_timing;

static double bench_seconds(clockid_t clock)
{
    struct timespec t;
    clock_gettime(clock, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static double bench_uniform(unsigned long long *state, double lo, double hi) /* splitmix64 */
{
    unsigned long long z = (*state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return lo + (hi - lo) * (double)(z >> 11) * (1.0 / 9007199254740992.0);
}

static int bench_compare(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* [states] [rounds] from argv (defaults 16384, 41) and the seeded states; 2 (after one line) on bad input. */
static int bench_setup(bench_run *b, int argc, char **argv, const char *tool)
{
    unsigned long long seed = 0x9E3779B97F4A7C15ull;
    const size_t n = (size_t)BENCH_N;
    int i;
    b->states = argc > 1 ? atoi(argv[1]) : 16384;
    b->rounds = argc > 2 ? atoi(argv[2]) : 41;
    b->q = b->dq = b->tau = NULL;
    if (b->states >= 1 && b->rounds >= 1) {
        b->q = malloc(sizeof(double) * n * (size_t)b->states);
        b->dq = malloc(sizeof(double) * n * (size_t)b->states);
        b->tau = malloc(sizeof(double) * n * (size_t)b->states);
    }
    if (!b->q || !b->dq || !b->tau) {
        fprintf(stderr, "%s: usage: %s [states >= 1] [rounds >= 1] [label]\n", tool, tool);
        return 2;
    }
    arm3_params_default(&b->p);
    for (i = 0; i < BENCH_N * b->states; ++i) {
        b->q[i] = bench_uniform(&seed, -BENCH_PI, BENCH_PI);
        b->dq[i] = bench_uniform(&seed, -2.0, 2.0);
        b->tau[i] = bench_uniform(&seed, -5.0, 5.0);
    }
    return 0;
}

static void bench_free(bench_run *b)
{
    free(b->q);
    free(b->dq);
    free(b->tau);
}

/* got equals ref at every state, output block k (entries start[k] .. start[k+1]-1, at most 8 blocks) to
 * tol of that block's largest entry of ref over the sample; worst[k] gets the largest such difference.
 * Returns 0, or 1 after one line naming the state and entry. */
static int bench_check(const bench_run *b, const bench_contender *ref, const bench_contender *got, const int *start,
                       int blocks, double tol, double *worst, const char *tool)
{
    double scale[8] = {0}, r[64], g[64];
    int i, k, e;
    for (k = 0; k < blocks; ++k)
        worst[k] = 0.0;
    for (i = 0; i < b->states; ++i) {
        ref->fn(b->q + BENCH_N * i, b->dq + BENCH_N * i, b->tau + BENCH_N * i, &b->p, r);
        for (k = 0; k < blocks; ++k)
            for (e = start[k]; e < start[k + 1]; ++e)
                scale[k] = fmax(scale[k], fabs(r[e]));
    }
    for (i = 0; i < b->states; ++i) {
        ref->fn(b->q + BENCH_N * i, b->dq + BENCH_N * i, b->tau + BENCH_N * i, &b->p, r);
        got->fn(b->q + BENCH_N * i, b->dq + BENCH_N * i, b->tau + BENCH_N * i, &b->p, g);
        for (k = 0; k < blocks; ++k)
            for (e = start[k]; e < start[k + 1]; ++e) {
                const double err = fabs(g[e] - r[e]) / scale[k];
                worst[k] = fmax(worst[k], err);
                if (!(err <= tol)) {
                    fprintf(stderr, "%s: %s differs from %s at state %d, entry %d: %.3g\n", tool, got->name,
                            ref->name, i, e, err);
                    return 1;
                }
            }
    }
    return 0;
}

/* The rotated rounds over the count contenders; out[k] their timings. */
static void bench_time(const bench_run *b, const bench_contender *contenders, int count, bench_timing *out)
{
    const int rounds = b->rounds;
    double *cpu = malloc(sizeof(double) * (size_t)(count * rounds)), *wall = malloc(sizeof(double) * (size_t)(count * rounds));
    double got[64], sink = 0.0;
    int i, k, r;
    if (!cpu || !wall) {
        fprintf(stderr, "bench_time: out of memory\n");
        exit(2);
    }
    for (r = 0; r < rounds; ++r) {
        for (k = 0; k < count; ++k) {
            const int c = (k + r) % count; /* rotated order: no contender always runs first or after another */
            const double w0 = bench_seconds(CLOCK_MONOTONIC), c0 = bench_seconds(CLOCK_THREAD_CPUTIME_ID);
            for (i = 0; i < b->states; ++i) {
                contenders[c].fn(b->q + BENCH_N * i, b->dq + BENCH_N * i, b->tau + BENCH_N * i, &b->p, got);
                sink += got[0];
            }
            cpu[c * rounds + r] = (bench_seconds(CLOCK_THREAD_CPUTIME_ID) - c0) * 1e9 / b->states;
            wall[c * rounds + r] = (bench_seconds(CLOCK_MONOTONIC) - w0) * 1e9 / b->states;
        }
    }
    for (k = 0; k < count; ++k) {
        const double *t = cpu + k * rounds;
        qsort(cpu + k * rounds, (size_t)rounds, sizeof(double), bench_compare);
        qsort(wall + k * rounds, (size_t)rounds, sizeof(double), bench_compare);
        out[k].median = t[rounds / 2];
        out[k].min = t[0];
        out[k].max = t[rounds - 1];
        out[k].wall_median = wall[k * rounds + rounds / 2];
    }
    if (sink == 12345.678) /* keeps the outputs live */
        printf("%g\n", sink);
    free(cpu);
    free(wall);
}

#endif
