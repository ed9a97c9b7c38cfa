/* The vector-trig build (-DARM3_VECTOR_TRIG=sleef: all joints' sin/cos in one SLEEF call) against
 * the default scalar build (one libm sincos per joint), both from q: arm3_model_terms (pose, J, M,
 * C dq, g) and arm3_forward_dynamics, per state.
 *
 * Both builds of the generated arm3.c are linked into this one process: the vector build's object
 * has every global symbol renamed vt_<name> (objcopy --redefine-syms, see mk/codegen.mk), so both
 * sit behind the same signatures in other translation units, compiled with the same flags.
 * Method as bench_model_terms.c: seeded states (q uniform in [-pi, pi], enough states that the
 * branch predictor cannot learn libm's argument reduction), each vector entry checked against its
 * scalar twin to TOL of each output block's largest entry before timing, rounds in which each
 * contender runs once over all states, order rotated every round; thread CPU time per state
 * (median [min, max] over rounds), wall median beside it, and the vector/scalar ratio of medians.
 *
 * Usage: bench_vector_trig [states] [rounds] [label]
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "arm3.h"

#define N ARM3_DOF
#define OUT (3 + 3 * N + N * N + N + N) /* pose, J, M, c, g; forward dynamics uses the first N */
#define TOL 2e-14
#define PI 3.14159265358979323846

void vt_arm3_model_terms(const arm3_real q[3], const arm3_real dq[3], const arm3_params *p, arm3_real pose[3],
                         arm3_real J[9], arm3_real M[9], arm3_real c[3], arm3_real g[3]);
void vt_arm3_forward_dynamics(const arm3_real q[3], const arm3_real dq[3], const arm3_real tau[3],
                              const arm3_params *p, arm3_real ddq[3]);

typedef void contender_fn(const double q[N], const double dq[N], const double tau[N], const arm3_params *p,
                          double out[OUT]);

static void mt_scalar(const double q[N], const double dq[N], const double tau[N], const arm3_params *p, double out[OUT])
{
    (void)tau;
    arm3_model_terms(q, dq, p, out, out + 3, out + 3 + 3 * N, out + 3 + 3 * N + N * N, out + 3 + 3 * N + N * N + N);
}

static void mt_vector(const double q[N], const double dq[N], const double tau[N], const arm3_params *p, double out[OUT])
{
    (void)tau;
    vt_arm3_model_terms(q, dq, p, out, out + 3, out + 3 + 3 * N, out + 3 + 3 * N + N * N, out + 3 + 3 * N + N * N + N);
}

static void fd_scalar(const double q[N], const double dq[N], const double tau[N], const arm3_params *p, double out[OUT])
{
    arm3_forward_dynamics(q, dq, tau, p, out);
}

static void fd_vector(const double q[N], const double dq[N], const double tau[N], const arm3_params *p, double out[OUT])
{
    vt_arm3_forward_dynamics(q, dq, tau, p, out);
}

/* Pairs: contender 2k is the scalar build, 2k + 1 the vector build of the same entry. */
static const struct {
    const char *name;
    contender_fn *fn;
    int blocks;          /* output blocks checked */
    int start[6];        /* block boundaries */
} CONTENDERS[] = {
    {"model_terms, scalar build (3 libm sincos)", mt_scalar, 5, {0, 3, 3 + 3 * N, 3 + 3 * N + N * N, 3 + 3 * N + N * N + N, OUT}},
    {"model_terms, VECTOR_TRIG=sleef (1 sincosd4_u10avx2)", mt_vector, 5, {0, 3, 3 + 3 * N, 3 + 3 * N + N * N, 3 + 3 * N + N * N + N, OUT}},
    {"forward_dynamics, scalar build", fd_scalar, 1, {0, N}},
    {"forward_dynamics, VECTOR_TRIG=sleef", fd_vector, 1, {0, N}},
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
    double *tau = malloc(sizeof(double) * N * (size_t)states);
    double *cpu = malloc(sizeof(double) * (size_t)(K * rounds)), *wall = malloc(sizeof(double) * (size_t)(K * rounds));
    double ref[OUT], got[OUT], sink = 0.0;
    arm3_params p;
    int i, k, r;
    if (!q || !dq || !tau || !cpu || !wall || states < 1 || rounds < 1) {
        fprintf(stderr, "bench_vector_trig: usage: bench_vector_trig [states >= 1] [rounds >= 1] [label]\n");
        return 2;
    }
    arm3_params_default(&p);
    for (i = 0; i < N * states; ++i) {
        q[i] = uniform(-PI, PI);
        dq[i] = uniform(-2.0, 2.0);
        tau[i] = uniform(-5.0, 5.0);
    }
    printf("%s: %d states, %d rounds, ns per state (thread CPU median [min, max]; wall median)\n", label, states,
           rounds);
    /* Correctness first: each vector entry equals its scalar twin, each block to TOL of its largest entry. */
    for (k = 0; k < K; k += 2) {
        double scale[5] = {0}, worst = 0.0;
        int b, e;
        for (i = 0; i < states; ++i) {
            CONTENDERS[k].fn(q + N * i, dq + N * i, tau + N * i, &p, ref);
            for (b = 0; b < CONTENDERS[k].blocks; ++b)
                for (e = CONTENDERS[k].start[b]; e < CONTENDERS[k].start[b + 1]; ++e)
                    scale[b] = fmax(scale[b], fabs(ref[e]));
        }
        for (i = 0; i < states; ++i) {
            CONTENDERS[k].fn(q + N * i, dq + N * i, tau + N * i, &p, ref);
            CONTENDERS[k + 1].fn(q + N * i, dq + N * i, tau + N * i, &p, got);
            for (b = 0; b < CONTENDERS[k].blocks; ++b)
                for (e = CONTENDERS[k].start[b]; e < CONTENDERS[k].start[b + 1]; ++e) {
                    const double err = fabs(got[e] - ref[e]) / scale[b];
                    worst = fmax(worst, err);
                    if (!(err <= TOL)) {
                        fprintf(stderr, "bench_vector_trig: %s differs from %s at state %d, entry %d: %.3g\n",
                                CONTENDERS[k + 1].name, CONTENDERS[k].name, i, e, err);
                        return 1;
                    }
                }
        }
        printf("  %s: largest difference from the scalar build %.1e of its block's largest entry\n",
               CONTENDERS[k + 1].name, worst);
    }
    for (r = 0; r < rounds; ++r) {
        for (k = 0; k < K; ++k) {
            const int c = (k + r) % K; /* rotated order: no contender always runs first or after another */
            double c0, w0;
            w0 = seconds(CLOCK_MONOTONIC);
            c0 = seconds(CLOCK_THREAD_CPUTIME_ID);
            for (i = 0; i < states; ++i) {
                CONTENDERS[c].fn(q + N * i, dq + N * i, tau + N * i, &p, got);
                sink += got[0];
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
        printf("  %-52s %7.1f [%6.1f, %6.1f]  wall %7.1f", CONTENDERS[k].name, med, t[0], t[rounds - 1],
               wall[k * rounds + rounds / 2]);
        if (k % 2)
            printf("  x%.2f of the scalar build", med / cpu[(k - 1) * rounds + rounds / 2]);
        printf("\n");
    }
    if (sink == 12345.678) /* keeps the outputs live */
        printf("%g\n", sink);
    free(q);
    free(dq);
    free(tau);
    free(cpu);
    free(wall);
    return 0;
}
