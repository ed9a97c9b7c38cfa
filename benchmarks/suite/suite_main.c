/* make bench's C contenders (benchmarks/bench.py builds and runs this; bench/README.md says what each
 * row measures), for the report's arm (generated/c/arm3.*): the model terms a controller reads at one
 * state (TCP pose, J, M, C dq, g) and the forward dynamics, per state, from q.
 *
 * Method: benchmarks/codegen/bench_harness.h. Every contender sits in another translation unit behind
 * the one bench_fn signature; 16,384 seeded states by default (q uniform in [-pi, pi]: enough that the
 * branch predictor cannot learn libm's argument reduction); every contender is checked against our
 * reference entry (the first of its group) on every state before any timing, to TOL of each output
 * block's largest entry over the sample, and a contender that differs is reported and not timed; then
 * rounds in which each remaining contender of the group runs once over all states, the order rotated
 * every round; thread CPU time per state (median, min, max over rounds) beside the wall time (median).
 * Model-terms blocks compared: pose, J, M, C dq + g (a contender may return C dq + g in the C dq slot
 * and zero in the g slot: Pinocchio's nonLinearEffects does).
 *
 * Usage: suite time [states] [rounds]      every group; one JSON object on stdout
 *        suite count ID [states]           contender ID once over the states, in suite_count_loop
 *                                          (valgrind --tool=callgrind --toggle-collect=suite_count_loop)
 *        suite list                        the contenders' ids
 * Compile-time: -DBENCH_SLEEF, -DBENCH_MVEC, -DBENCH_SYMFORCE, -DBENCH_CASADI, -DBENCH_PINOCCHIO add those contenders.
 */
#include "bench_harness.h"

#include <string.h>

#define N BENCH_N
#define OUT (3 + 3 * N + N * N + N + N)
#define TOL 2e-14

#define OURS(build)                                                                                                  \
    bench_fn build##_ours_model_terms, build##_ours_sc, build##_ours_mcg_fkj, build##_ours_plain,                  \
        build##_ours_forward_dynamics;
OURS(params)
OURS(folded)
#ifdef BENCH_SLEEF
OURS(sleef_params)
OURS(sleef_folded)
#endif
#ifdef BENCH_MVEC
OURS(mvec_params)
OURS(mvec_folded)
#endif
#ifdef BENCH_SYMFORCE
void symforce_model_terms_params(const double *q, const double *dq, const arm3_params *p, double *out);
void symforce_model_terms_folded(const double *q, const double *dq, const arm3_params *p, double *out);
void symforce_forward_dynamics_params(const double *q, const double *dq, const double *tau, const arm3_params *p,
                                      double *out);
void symforce_forward_dynamics_folded(const double *q, const double *dq, const double *tau, const arm3_params *p,
                                      double *out);
static void sf_mt_params(const double *q, const double *dq, const double *tau, const arm3_params *p, double *out)
{
    (void)tau;
    symforce_model_terms_params(q, dq, p, out);
}
static void sf_mt_folded(const double *q, const double *dq, const double *tau, const arm3_params *p, double *out)
{
    (void)tau;
    symforce_model_terms_folded(q, dq, p, out);
}
#endif
#ifdef BENCH_CASADI
void casadi_setup(void);
bench_fn casadi_model_terms_params, casadi_model_terms_folded, casadi_forward_dynamics_params,
    casadi_forward_dynamics_folded;
#endif
#ifdef BENCH_PINOCCHIO
void pin_setup(const arm3_params *p);
bench_fn pin_model_terms, pin_aba;
#endif

typedef struct {
    const char *id, *group; /* group: "model_terms" or "forward_dynamics" */
    bench_fn *fn;
} suite_contender;

/* The first of each group is the reference every other one of the group is checked against. */
static const suite_contender CONTENDERS[] = {
    {"ours.model_terms.params", "model_terms", params_ours_model_terms},
    {"ours.model_terms.folded", "model_terms", folded_ours_model_terms},
    {"ours.sc.params", "model_terms", params_ours_sc},
    {"ours.sc.folded", "model_terms", folded_ours_sc},
    {"ours.mcg_fkj.params", "model_terms", params_ours_mcg_fkj},
    {"ours.mcg_fkj.folded", "model_terms", folded_ours_mcg_fkj},
    {"ours.plain.params", "model_terms", params_ours_plain},
    {"ours.plain.folded", "model_terms", folded_ours_plain},
#ifdef BENCH_SLEEF
    {"ours.model_terms.sleef_params", "model_terms", sleef_params_ours_model_terms},
    {"ours.model_terms.sleef_folded", "model_terms", sleef_folded_ours_model_terms},
#endif
#ifdef BENCH_MVEC
    {"ours.model_terms.mvec_params", "model_terms", mvec_params_ours_model_terms},
    {"ours.model_terms.mvec_folded", "model_terms", mvec_folded_ours_model_terms},
#endif
#ifdef BENCH_SYMFORCE
    {"symforce.model_terms.params", "model_terms", sf_mt_params},
    {"symforce.model_terms.folded", "model_terms", sf_mt_folded},
#endif
#ifdef BENCH_CASADI
    {"casadi.model_terms.params", "model_terms", casadi_model_terms_params},
    {"casadi.model_terms.folded", "model_terms", casadi_model_terms_folded},
#endif
#ifdef BENCH_PINOCCHIO
    {"pinocchio.crba_nle_jacobian.params", "model_terms", pin_model_terms},
#endif
    {"ours.forward_dynamics.params", "forward_dynamics", params_ours_forward_dynamics},
    {"ours.forward_dynamics.folded", "forward_dynamics", folded_ours_forward_dynamics},
#ifdef BENCH_SLEEF
    {"ours.forward_dynamics.sleef_params", "forward_dynamics", sleef_params_ours_forward_dynamics},
    {"ours.forward_dynamics.sleef_folded", "forward_dynamics", sleef_folded_ours_forward_dynamics},
#endif
#ifdef BENCH_MVEC
    {"ours.forward_dynamics.mvec_params", "forward_dynamics", mvec_params_ours_forward_dynamics},
    {"ours.forward_dynamics.mvec_folded", "forward_dynamics", mvec_folded_ours_forward_dynamics},
#endif
#ifdef BENCH_SYMFORCE
    {"symforce.forward_dynamics.params", "forward_dynamics", symforce_forward_dynamics_params},
    {"symforce.forward_dynamics.folded", "forward_dynamics", symforce_forward_dynamics_folded},
#endif
#ifdef BENCH_CASADI
    {"casadi.forward_dynamics.params", "forward_dynamics", casadi_forward_dynamics_params},
    {"casadi.forward_dynamics.folded", "forward_dynamics", casadi_forward_dynamics_folded},
#endif
#ifdef BENCH_PINOCCHIO
    {"pinocchio.aba.params", "forward_dynamics", pin_aba},
#endif
};
#define K ((int)(sizeof CONTENDERS / sizeof CONTENDERS[0]))

/* The check compares C dq + g: these wrap a contender and fold its g slot into its C dq slot. */
static bench_fn *check_ref, *check_got;
static void summed(bench_fn *fn, const double *q, const double *dq, const double *tau, const arm3_params *p,
                   double *out)
{
    int i;
    fn(q, dq, tau, p, out);
    for (i = 0; i < N; ++i) {
        out[3 + 3 * N + N * N + i] += out[3 + 3 * N + N * N + N + i];
        out[3 + 3 * N + N * N + N + i] = 0.0;
    }
}
static void summed_ref(const double *q, const double *dq, const double *tau, const arm3_params *p, double *out)
{
    summed(check_ref, q, dq, tau, p, out);
}
static void summed_got(const double *q, const double *dq, const double *tau, const arm3_params *p, double *out)
{
    summed(check_got, q, dq, tau, p, out);
}

static void setup(const bench_run *b)
{
    (void)b;
#ifdef BENCH_CASADI
    casadi_setup();
#endif
#ifdef BENCH_PINOCCHIO
    pin_setup(&b->p);
#endif
}

/* Not inlined, so that callgrind's --toggle-collect=suite_count_loop counts exactly the calls. */
__attribute__((noinline)) double suite_count_loop(const bench_run *b, bench_fn *fn)
{
    double got[64], sink = 0.0;
    int i;
    for (i = 0; i < b->states; ++i) {
        fn(b->q + N * i, b->dq + N * i, b->tau + N * i, &b->p, got);
        sink += got[0];
    }
    return sink;
}

static int time_group(const bench_run *b, const char *group, int first)
{
    static const int mt_start[] = {0, 3, 3 + 3 * N, 3 + 3 * N + N * N, 3 + 3 * N + N * N + N};
    static const int fd_start[] = {0, N};
    static const char *mt_blocks[] = {"pose", "J", "M", "C dq + g"}, *fd_blocks[] = {"ddq"};
    const int is_mt = strcmp(group, "model_terms") == 0, blocks = is_mt ? 4 : 1;
    bench_contender timed[K];
    int index[K], ok[K], count = 0, ref = -1, k, e;
    double worst[K][8];
    bench_timing t[K];
    for (k = 0; k < K; ++k) {
        if (strcmp(CONTENDERS[k].group, group) != 0)
            continue;
        if (ref < 0)
            ref = k;
        check_ref = CONTENDERS[ref].fn;
        check_got = CONTENDERS[k].fn;
        {
            const bench_contender r = {CONTENDERS[ref].id, is_mt ? summed_ref : CONTENDERS[ref].fn};
            const bench_contender g = {CONTENDERS[k].id, is_mt ? summed_got : CONTENDERS[k].fn};
            ok[k] = !bench_check(b, &r, &g, is_mt ? mt_start : fd_start, blocks, TOL, worst[k], "suite");
        }
        if (!ok[k]) {
            fprintf(stderr, "suite: FAIL %s: differs from %s beyond %.0e: not timed\n", CONTENDERS[k].id,
                    CONTENDERS[ref].id, TOL);
            continue;
        }
        timed[count].name = CONTENDERS[k].id;
        timed[count].fn = CONTENDERS[k].fn;
        index[count++] = k;
    }
    bench_time(b, timed, count, t);
    printf("%s\n  \"%s\": {\"reference\": \"%s\", \"tolerance\": %.1e, \"rows\": [", first ? "" : ",", group,
           CONTENDERS[ref].id, TOL);
    for (k = 0, e = 0; k < K; ++k) {
        int j, c = -1;
        if (strcmp(CONTENDERS[k].group, group) != 0)
            continue;
        for (j = 0; j < count; ++j)
            if (index[j] == k)
                c = j;
        printf("%s\n    {\"id\": \"%s\", \"check\": {", e++ ? "," : "", CONTENDERS[k].id);
        for (j = 0; j < blocks; ++j)
            printf("%s\"%s\": %.3e", j ? ", " : "", is_mt ? mt_blocks[j] : fd_blocks[j], worst[k][j]);
        if (c < 0)
            printf("}, \"status\": \"differs from the reference beyond the tolerance: not timed\"}");
        else
            printf("}, \"status\": \"ok\", \"cpu_ns\": {\"median\": %.3f, \"min\": %.3f, \"max\": %.3f}, "
                   "\"wall_ns\": {\"median\": %.3f}}",
                   t[c].median, t[c].min, t[c].max, t[c].wall_median);
    }
    printf("\n  ]}");
    for (k = 0; k < K; ++k)
        if (strcmp(CONTENDERS[k].group, group) == 0 && !ok[k])
            return 1;
    return 0;
}

int main(int argc, char **argv)
{
    const char *mode = argc > 1 ? argv[1] : "";
    bench_run b;
    int k, failed;
    if (strcmp(mode, "list") == 0) {
        for (k = 0; k < K; ++k)
            printf("%s %s\n", CONTENDERS[k].id, CONTENDERS[k].group);
        return 0;
    }
    if (strcmp(mode, "count") == 0 && argc > 2) {
        char *args[] = {argv[0], argc > 3 ? argv[3] : "1024", "1"};
        for (k = 0; k < K && strcmp(CONTENDERS[k].id, argv[2]) != 0; ++k)
            ;
        if (k == K) {
            fprintf(stderr, "suite: no contender %s (suite list)\n", argv[2]);
            return 2;
        }
        if (bench_setup(&b, 3, args, "suite"))
            return 2;
        setup(&b);
        CONTENDERS[k].fn(b.q, b.dq, b.tau, &b.p, (double[64]){0}); /* first call's lazy binding, outside */
        printf("%g\n", suite_count_loop(&b, CONTENDERS[k].fn));
        bench_free(&b);
        return 0;
    }
    if (strcmp(mode, "time") != 0) {
        fprintf(stderr, "usage: suite time [states] [rounds] | suite count ID [states] | suite list\n");
        return 2;
    }
    if (bench_setup(&b, argc - 1, argv + 1, "suite"))
        return 2;
    setup(&b);
    printf("{\"states\": %d, \"rounds\": %d, \"groups\": {", b.states, b.rounds);
    failed = time_group(&b, "model_terms", 1);
    failed |= time_group(&b, "forward_dynamics", 0);
    printf("\n}}\n");
    bench_free(&b);
    return failed;
}
