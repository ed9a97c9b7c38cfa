/* The model terms a controller reads at one state (TCP pose, J, M, C dq, g), starting from q:
 * the combined entry arm3_model_terms against the separate plain entries
 * (arm3_mass_coriolis_gravity + arm3_fk_jacobian) and against the _sc path (sin/cos of each
 * joint here, fused by the compiler into one sincos per joint, + arm3_mass_coriolis_gravity_sc +
 * arm3_fk_jacobian_sc), optionally against SymForce's generated code for the same outputs
 * (-DBENCH_SYMFORCE, symforce_model_terms.cc from symforce_model_terms.py).
 *
 * Every contender sits behind one signature and calls into another translation unit (the
 * generated arm3.c, compiled with the same flags), so nothing is inlined into the timing loop.
 * Method: seeded states (enough that the branch predictor cannot learn libm's argument
 * reduction), every contender checked equal to the first to 2e-14 normwise before timing, then
 * rounds in which each contender runs once over all states, the order rotated every round;
 * thread CPU time per state as the headline (median, min, max over rounds), wall time beside it.
 *
 * Usage: bench_model_terms [states] [rounds] [label]
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "arm3.h"

#define N ARM3_DOF
#define OUT (3 + 3 * N + N * N + N + N) /* pose, J, M, c, g */
#define TOL 2e-14
#define PI 3.14159265358979323846

typedef void contender_fn(const double q[N], const double dq[N], const arm3_params *p, double out[OUT]);

static void combined(const double q[N], const double dq[N], const arm3_params *p, double out[OUT])
{
    arm3_model_terms(q, dq, p, out, out + 3, out + 3 + 3 * N, out + 3 + 3 * N + N * N, out + 3 + 3 * N + N * N + N);
}

static void separate(const double q[N], const double dq[N], const arm3_params *p, double out[OUT])
{
    arm3_mass_coriolis_gravity(q, dq, p, out + 3 + 3 * N, out + 3 + 3 * N + N * N, out + 3 + 3 * N + N * N + N);
    arm3_fk_jacobian(q, p, out, out + 3);
}

static void sincos_path(const double q[N], const double dq[N], const arm3_params *p, double out[OUT])
{
    double s[N], c[N];
    int i;
    for (i = 0; i < N; ++i) {
        s[i] = sin(q[i]);
        c[i] = cos(q[i]);
    }
    arm3_mass_coriolis_gravity_sc(s, c, q, dq, p, out + 3 + 3 * N, out + 3 + 3 * N + N * N,
                                  out + 3 + 3 * N + N * N + N);
    arm3_fk_jacobian_sc(s, c, q, p, out, out + 3);
}

#ifdef BENCH_SYMFORCE
void symforce_model_terms(const double q[N], const double dq[N], const arm3_params *p, double out[OUT]);
#endif

static const struct {
    const char *name;
    contender_fn *fn;
} CONTENDERS[] = {
    {"model_terms (one call, one sincos per joint)", combined},
    {"mass_coriolis_gravity + fk_jacobian", separate},
    {"3 libm sincos + mass_coriolis_gravity_sc + fk_jacobian_sc", sincos_path},
#ifdef BENCH_SYMFORCE
    {"SymForce 0.12 generated C++ (its own CSE)", symforce_model_terms},
#endif
};
#define K ((int)(sizeof CONTENDERS / sizeof CONTENDERS[0]))

static double seconds(clockid_t clock)
{
    struct timespec t;
    clock_gettime(clock, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static unsigned long long rng_state = 0x9E3779B97F4A7C15ull;

static double uniform(double lo, double hi) /* splitmix64: seeded, the same states every run */
{
    unsigned long long z = (rng_state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return lo + (hi - lo) * (double)(z >> 11) * (1.0 / 9007199254740992.0);
}

static int compare_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
    const int states = argc > 1 ? atoi(argv[1]) : 16384;
    const int rounds = argc > 2 ? atoi(argv[2]) : 41;
    const char *label = argc > 3 ? argv[3] : "";
    double *q = malloc(sizeof(double) * N * (size_t)states), *dq = malloc(sizeof(double) * N * (size_t)states);
    double *cpu = malloc(sizeof(double) * (size_t)(K * rounds)), *wall = malloc(sizeof(double) * (size_t)(K * rounds));
    double ref[OUT], got[OUT], sink = 0.0;
    arm3_params p;
    int i, k, r;
    if (!q || !dq || !cpu || !wall || states < 1 || rounds < 1) {
        fprintf(stderr, "bench_model_terms: usage: bench_model_terms [states >= 1] [rounds >= 1] [label]\n");
        return 2;
    }
    arm3_params_default(&p);
    for (i = 0; i < N * states; ++i) {
        q[i] = uniform(-PI, PI);
        dq[i] = uniform(-2.0, 2.0);
    }
    printf("%s: %d states, %d rounds, ns per state (thread CPU median [min, max]; wall median), all equal to %.0e of each block's largest entry\n",
           label, states, rounds, TOL);
    /* Correctness first: every contender equals the first at every state, each output block to TOL of
     * that block's largest entry over the sample (C dq cancels near small dq: per state it has no scale). */
    {
        static const int start[] = {0, 3, 3 + 3 * N, 3 + 3 * N + N * N, 3 + 3 * N + N * N + N, OUT};
        double scale[5] = {0}, worst[5] = {0};
        int b, e;
        for (i = 0; i < states; ++i) {
            CONTENDERS[0].fn(q + N * i, dq + N * i, &p, ref);
            for (b = 0; b < 5; ++b)
                for (e = start[b]; e < start[b + 1]; ++e)
                    scale[b] = fmax(scale[b], fabs(ref[e]));
        }
        for (i = 0; i < states; ++i) {
            CONTENDERS[0].fn(q + N * i, dq + N * i, &p, ref);
            for (k = 1; k < K; ++k) {
                CONTENDERS[k].fn(q + N * i, dq + N * i, &p, got);
                for (b = 0; b < 5; ++b)
                    for (e = start[b]; e < start[b + 1]; ++e) {
                        const double err = fabs(got[e] - ref[e]) / scale[b];
                        worst[b] = fmax(worst[b], err);
                        if (!(err <= TOL)) {
                            fprintf(stderr, "bench_model_terms: %s differs from %s at state %d, entry %d: %.3g\n",
                                    CONTENDERS[k].name, CONTENDERS[0].name, i, e, err);
                            return 1;
                        }
                    }
            }
        }
        printf("  largest difference from model_terms: pose %.1e J %.1e M %.1e "
               "c %.1e g %.1e\n", worst[0], worst[1], worst[2], worst[3], worst[4]);
    }
    for (r = 0; r < rounds; ++r) {
        for (k = 0; k < K; ++k) {
            const int c = (k + r) % K; /* rotated order: no contender always runs first or after another */
            double c0, w0;
            w0 = seconds(CLOCK_MONOTONIC);
            c0 = seconds(CLOCK_THREAD_CPUTIME_ID);
            for (i = 0; i < states; ++i) {
                CONTENDERS[c].fn(q + N * i, dq + N * i, &p, got);
                sink += got[OUT - 1];
            }
            cpu[c * rounds + r] = (seconds(CLOCK_THREAD_CPUTIME_ID) - c0) * 1e9 / states;
            wall[c * rounds + r] = (seconds(CLOCK_MONOTONIC) - w0) * 1e9 / states;
        }
    }
    for (k = 0; k < K; ++k) {
        qsort(cpu + k * rounds, (size_t)rounds, sizeof(double), compare_double);
        qsort(wall + k * rounds, (size_t)rounds, sizeof(double), compare_double);
    }
    for (k = 0; k < K; ++k) {
        const double *t = cpu + k * rounds, med = t[rounds / 2];
        printf("  %-58s %7.1f [%6.1f, %6.1f]  wall %7.1f  x%.2f of model_terms\n", CONTENDERS[k].name, med, t[0],
               t[rounds - 1], wall[k * rounds + rounds / 2], med / cpu[rounds / 2]);
    }
    if (sink == 12345.678) /* keeps the outputs live */
        printf("%g\n", sink);
    free(q);
    free(dq);
    free(cpu);
    free(wall);
    return 0;
}
