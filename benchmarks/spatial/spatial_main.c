/* make bench's spatial rows (benchmarks/spatial/spatial_bench.py builds and runs this, once per robot;
 * bench/README.md says what each row measures): our generated C for a spatial chain (Panda, UR5) against
 * Pinocchio C++ header-only, per state, from q (and dq, ddq or tau), six functions:
 *   rnea      ours <robot>_inverse_dynamics   Pinocchio rnea
 *   crba      ours <robot>_mass_matrix        Pinocchio crba (upper triangle compared)
 *   aba       ours <robot>_forward_dynamics   Pinocchio aba
 *   jacobian  ours <robot>_jacobian           Pinocchio computeFrameJacobian, LOCAL_WORLD_ALIGNED, tool frame
 *   coriolis  ours <robot>_coriolis_matrix    Pinocchio computeCoriolisMatrix
 *   gravity   ours <robot>_gravity_torque     Pinocchio computeGeneralizedGravity
 *
 * Method (as benchmarks/suite/suite_main.c and benchmarks/codegen/bench_harness.h): every contender in
 * another translation unit behind one signature; 16,384 seeded states by default (splitmix64; q uniform
 * in [-pi, pi], dq in [-2, 2], ddq / tau in [-5, 5]); before any timing every contender of a group is
 * checked on every state against Pinocchio's entry of the group to SP_TOL of the largest entry of
 * Pinocchio's output over the sample, and one that differs is reported and not timed; then rounds in
 * which each remaining contender of the group runs once over all states, the order rotated every round;
 * thread CPU time per state (median, min, max over rounds) beside the wall time (median).
 *
 * Usage: spatial time STATES ROUNDS ID...   the groups of these contenders (each group's pinocchio.<group>
 *                                           is its reference and must be listed); one JSON object on stdout
 *        spatial count ID [STATES]          ID once over the states, inside sp_count_loop (callgrind)
 *        spatial dump ID [STATES]           ID's output at the first states, one JSON object per line
 *        spatial list                       every contender's id
 * Compile-time: -DSP_HEADER='"<robot>.h"' -DSP_PREFIX=<robot> -DSP_N=<dof> -DSP_PIN_MODEL='"pin_model.h"'
 * (the robot's sp_pin_model SP_PIN_MODEL_DATA), -DSP_SLEEF, -DSP_MVEC (the VECTOR_TRIG=sleef, =mvec builds are linked).
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include SP_HEADER
#include "spatial_pin.h"
#include SP_PIN_MODEL

#define N SP_N
#define OUT_MAX (N * N > 6 * N ? N * N : 6 * N)
#define SP_TOL 1e-9
#define SP_PI 3.14159265358979323846
#define SP_PASTE2(a, b) a##b
#define SP_PASTE(a, b) SP_PASTE2(a, b)
typedef SP_PASTE(SP_PREFIX, _params) sp_params;

typedef void sp_fn(const double *q, const double *dq, const double *x, const void *p, double *out);

#define OURS(build)                                                                                                  \
    void build##_ours_params_default(void *p);                                                                     \
    sp_fn build##_ours_rnea, build##_ours_crba, build##_ours_aba, build##_ours_jacobian, build##_ours_coriolis,    \
        build##_ours_gravity;
OURS(params)
OURS(folded)
#ifdef SP_SLEEF
OURS(sleef_params)
OURS(sleef_folded)
#endif
#ifdef SP_MVEC
OURS(mvec_params)
OURS(mvec_folded)
#endif
int pin_setup(const sp_pin_model *m);
sp_fn pin_rnea, pin_crba, pin_aba, pin_jacobian, pin_coriolis, pin_gravity;

typedef struct {
    const char *id, *group;
    sp_fn *fn;
} sp_contender;

#define ROW(build, g) {"ours." #g "." #build, #g, build##_ours_##g}
#define BUILD_ROWS(build)                                                                                            \
    ROW(build, rnea), ROW(build, crba), ROW(build, aba), ROW(build, jacobian), ROW(build, coriolis),               \
        ROW(build, gravity)
static const sp_contender CONTENDERS[] = {
    {"pinocchio.rnea", "rnea", pin_rnea},
    {"pinocchio.crba", "crba", pin_crba},
    {"pinocchio.aba", "aba", pin_aba},
    {"pinocchio.jacobian", "jacobian", pin_jacobian},
    {"pinocchio.coriolis", "coriolis", pin_coriolis},
    {"pinocchio.gravity", "gravity", pin_gravity},
    BUILD_ROWS(params),
    BUILD_ROWS(folded),
#ifdef SP_SLEEF
    BUILD_ROWS(sleef_params),
    BUILD_ROWS(sleef_folded),
#endif
#ifdef SP_MVEC
    BUILD_ROWS(mvec_params),
    BUILD_ROWS(mvec_folded),
#endif
};
#define K ((int)(sizeof CONTENDERS / sizeof CONTENDERS[0]))
static const char *GROUPS[] = {"rnea", "crba", "aba", "jacobian", "coriolis", "gravity"};

typedef struct {
    int states, rounds;
    double *q, *dq, *x; /* states x N each */
    sp_params p;        /* the robot file's values */
} sp_run;

static int find(const char *id)
{
    int k;
    for (k = 0; k < K; ++k)
        if (strcmp(CONTENDERS[k].id, id) == 0)
            return k;
    return -1;
}

/* Output entries compared: crba's upper triangle (Pinocchio's crba fills only that), else all. */
static int compared(const char *group, int e)
{
    return strcmp(group, "crba") != 0 || e / N <= e % N;
}

static int out_size(const char *group)
{
    if (!strcmp(group, "crba") || !strcmp(group, "coriolis"))
        return N * N;
    return strcmp(group, "jacobian") ? N : 6 * N;
}

static double seconds(clockid_t clock)
{
    struct timespec t;
    clock_gettime(clock, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static double uniform(unsigned long long *state, double lo, double hi) /* splitmix64 */
{
    unsigned long long z = (*state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return lo + (hi - lo) * (double)(z >> 11) * (1.0 / 9007199254740992.0);
}

static int compare_doubles(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static int setup(sp_run *b, int states, int rounds)
{
    unsigned long long seed = 0x9E3779B97F4A7C15ull;
    int i, nv;
    b->states = states;
    b->rounds = rounds;
    if (states < 1 || rounds < 1) {
        fprintf(stderr, "spatial: states and rounds must be >= 1\n");
        return 2;
    }
    b->q = malloc(sizeof(double) * N * (size_t)states);
    b->dq = malloc(sizeof(double) * N * (size_t)states);
    b->x = malloc(sizeof(double) * N * (size_t)states);
    if (!b->q || !b->dq || !b->x) {
        fprintf(stderr, "spatial: out of memory\n");
        return 2;
    }
    for (i = 0; i < N * states; ++i) {
        b->q[i] = uniform(&seed, -SP_PI, SP_PI);
        b->dq[i] = uniform(&seed, -2.0, 2.0);
        b->x[i] = uniform(&seed, -5.0, 5.0);
    }
    params_ours_params_default(&b->p);
    nv = pin_setup(&SP_PIN_MODEL_DATA);
    if (nv != N) {
        fprintf(stderr, "spatial: Pinocchio's model has nv = %d, the generated code %d joints\n", nv, N);
        return 2;
    }
    return 0;
}

#define CALL(fn, b, i, out) (fn)((b)->q + N * (i), (b)->dq + N * (i), (b)->x + N * (i), &(b)->p, (out))

/* got against ref on every state; worst = largest difference over the largest |ref| entry. 0 or 1. */
static int check(const sp_run *b, const char *group, int ref, int got, double *worst)
{
    double r[OUT_MAX], g[OUT_MAX], scale = 0.0;
    const int n = out_size(group);
    int i, e;
    *worst = 0.0;
    for (i = 0; i < b->states; ++i) {
        CALL(CONTENDERS[ref].fn, b, i, r);
        for (e = 0; e < n; ++e)
            if (compared(group, e))
                scale = fmax(scale, fabs(r[e]));
    }
    if (scale == 0.0)
        scale = 1.0;
    for (i = 0; i < b->states; ++i) {
        CALL(CONTENDERS[ref].fn, b, i, r);
        CALL(CONTENDERS[got].fn, b, i, g);
        for (e = 0; e < n; ++e) {
            double err;
            if (!compared(group, e))
                continue;
            err = fabs(g[e] - r[e]) / scale;
            if (!(err <= *worst))
                *worst = err;
            if (!(err <= SP_TOL)) {
                fprintf(stderr, "spatial: %s differs from %s at state %d, entry %d: %.3g of %.3g\n",
                        CONTENDERS[got].id, CONTENDERS[ref].id, i, e, err, scale);
                return 1;
            }
        }
    }
    return 0;
}

/* Not inlined, so that callgrind's --toggle-collect=sp_count_loop counts exactly the calls. */
__attribute__((noinline)) double sp_count_loop(const sp_run *b, sp_fn *fn)
{
    double got[OUT_MAX], sink = 0.0;
    int i;
    for (i = 0; i < b->states; ++i) {
        CALL(fn, b, i, got);
        sink += got[0];
    }
    return sink;
}

/* The group's listed contenders (index[0..count-1], Pinocchio's first): checked, then timed. */
static int time_group(const sp_run *b, const char *group, const int *index, int count, int first)
{
    const int rounds = b->rounds;
    int live[K], ok[K], nlive = 0, ref = -1, failed = 0, c, r, i, k;
    double worst[K], *cpu, *wall, got[OUT_MAX], sink = 0.0;
    for (c = 0; c < count; ++c)
        if (!strncmp(CONTENDERS[index[c]].id, "pinocchio.", 10))
            ref = index[c];
    if (ref < 0) {
        fprintf(stderr, "spatial: group %s: pinocchio.%s not listed\n", group, group);
        exit(2);
    }
    for (c = 0; c < count; ++c) {
        ok[c] = index[c] == ref ? (worst[c] = 0.0, 1) : !check(b, group, ref, index[c], &worst[c]);
        if (ok[c])
            live[nlive++] = c;
        else
            failed = 1;
    }
    cpu = malloc(sizeof(double) * (size_t)(count * rounds));
    wall = malloc(sizeof(double) * (size_t)(count * rounds));
    if (!cpu || !wall) {
        fprintf(stderr, "spatial: out of memory\n");
        exit(2);
    }
    for (i = 0; i < b->states; ++i) /* warm-up: every live contender once over the states */
        for (k = 0; k < nlive; ++k) {
            CALL(CONTENDERS[index[live[k]]].fn, b, i, got);
            sink += got[0];
        }
    for (r = 0; r < rounds; ++r)
        for (k = 0; k < nlive; ++k) {
            const int j = live[(k + r) % nlive]; /* rotated order */
            sp_fn *fn = CONTENDERS[index[j]].fn;
            const double w0 = seconds(CLOCK_MONOTONIC), c0 = seconds(CLOCK_THREAD_CPUTIME_ID);
            for (i = 0; i < b->states; ++i) {
                CALL(fn, b, i, got);
                sink += got[0];
            }
            cpu[j * rounds + r] = (seconds(CLOCK_THREAD_CPUTIME_ID) - c0) * 1e9 / b->states;
            wall[j * rounds + r] = (seconds(CLOCK_MONOTONIC) - w0) * 1e9 / b->states;
        }
    printf("%s\n  \"%s\": {\"reference\": \"%s\", \"tolerance\": %.1e, \"rows\": [", first ? "" : ",", group,
           CONTENDERS[ref].id, SP_TOL);
    for (c = 0; c < count; ++c) {
        printf("%s\n    {\"id\": \"%s\", \"check\": {\"%s\": %.3e}", c ? "," : "", CONTENDERS[index[c]].id,
               CONTENDERS[index[c]].group, worst[c]);
        if (!ok[c]) {
            printf(", \"status\": \"differs from %s beyond %.0e: not timed\"}", CONTENDERS[ref].id, SP_TOL);
            continue;
        }
        qsort(cpu + c * rounds, (size_t)rounds, sizeof(double), compare_doubles);
        qsort(wall + c * rounds, (size_t)rounds, sizeof(double), compare_doubles);
        printf(", \"status\": \"ok\", \"cpu_ns\": {\"median\": %.3f, \"min\": %.3f, \"max\": %.3f}, "
               "\"wall_ns\": {\"median\": %.3f}}",
               cpu[c * rounds + rounds / 2], cpu[c * rounds], cpu[c * rounds + rounds - 1],
               wall[c * rounds + rounds / 2]);
    }
    printf("\n  ]}");
    if (sink == 12345.678) /* keeps the outputs live */
        fprintf(stderr, "%g\n", sink);
    free(cpu);
    free(wall);
    return failed;
}

static void free_run(sp_run *b)
{
    free(b->q);
    free(b->dq);
    free(b->x);
}

int main(int argc, char **argv)
{
    const char *mode = argc > 1 ? argv[1] : "";
    sp_run b;
    int k, g, failed = 0, first = 1;
    if (!strcmp(mode, "list")) {
        for (k = 0; k < K; ++k)
            printf("%s %s\n", CONTENDERS[k].id, CONTENDERS[k].group);
        return 0;
    }
    if ((!strcmp(mode, "count") || !strcmp(mode, "dump")) && argc > 2) {
        double out[OUT_MAX];
        int i, e;
        if ((k = find(argv[2])) < 0) {
            fprintf(stderr, "spatial: no contender %s (spatial list)\n", argv[2]);
            return 2;
        }
        if (setup(&b, argc > 3 ? atoi(argv[3]) : 1024, 1))
            return 2;
        if (!strcmp(mode, "count")) {
            CALL(CONTENDERS[k].fn, &b, 0, out); /* first call's lazy binding, outside the count */
            printf("%g\n", sp_count_loop(&b, CONTENDERS[k].fn));
        } else
            for (i = 0; i < b.states; ++i) {
                const char *names[] = {"q", "dq", "x"};
                const double *in[] = {b.q + N * i, b.dq + N * i, b.x + N * i};
                int a;
                memset(out, 0, sizeof out);
                CALL(CONTENDERS[k].fn, &b, i, out);
                printf("{");
                for (a = 0; a < 3; ++a) {
                    printf("\"%s\": [", names[a]);
                    for (e = 0; e < N; ++e)
                        printf("%s%.17g", e ? ", " : "", in[a][e]);
                    printf("], ");
                }
                printf("\"out\": [");
                for (e = 0; e < out_size(CONTENDERS[k].group); ++e)
                    printf("%s%.17g", e ? ", " : "", out[e]);
                printf("]}\n");
            }
        free_run(&b);
        return 0;
    }
    if (strcmp(mode, "time") || argc < 5) {
        fprintf(stderr, "usage: spatial time STATES ROUNDS ID... | spatial count ID [STATES] | spatial dump ID "
                        "[STATES] | spatial list\n");
        return 2;
    }
    for (k = 4; k < argc; ++k)
        if (find(argv[k]) < 0) {
            fprintf(stderr, "spatial: no contender %s (spatial list)\n", argv[k]);
            return 2;
        }
    if (setup(&b, atoi(argv[2]), atoi(argv[3])))
        return 2;
    printf("{\"states\": %d, \"rounds\": %d, \"groups\": {", b.states, b.rounds);
    for (g = 0; g < (int)(sizeof GROUPS / sizeof GROUPS[0]); ++g) {
        int index[K], count = 0, a;
        for (a = 4; a < argc; ++a) {
            const int c = find(argv[a]);
            if (!strcmp(CONTENDERS[c].group, GROUPS[g]))
                index[count++] = c;
        }
        if (count) {
            failed |= time_group(&b, GROUPS[g], index, count, first);
            first = 0;
        }
    }
    printf("\n}}\n");
    free_run(&b);
    return failed;
}
