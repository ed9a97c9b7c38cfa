/* The vector-trig build (-DARM3_VECTOR_TRIG=sleef or =mvec: all joints' sin/cos in vector calls) against
 * the default scalar build (one libm sincos per joint), both from q: arm3_model_terms (pose, J, M,
 * C dq, g) and arm3_forward_dynamics, per state.
 *
 * Both builds of the generated arm3.c are linked into this one process: the vector build's object
 * has every global symbol renamed vt_<name> (objcopy --redefine-syms, see mk/codegen.mk), so both
 * sit behind the same signatures in other translation units, compiled with the same flags.
 * Method: bench_harness.h; each vector entry checked against its scalar twin to TOL of each output
 * block's largest entry before timing; the vector/scalar ratio of medians.
 */
/* Usage: bench_vector_trig [states] [rounds] [label] */
#include "bench_harness.h"

#define N BENCH_N
#define OUT (3 + 3 * N + N * N + N + N) /* pose, J, M, c, g; forward dynamics uses the first N */
#define TOL 2e-14

void vt_arm3_model_terms(const arm3_real q[3], const arm3_real dq[3], const arm3_params *p, arm3_real pose[3],
                         arm3_real J[9], arm3_real M[9], arm3_real c[3], arm3_real g[3]);
void vt_arm3_forward_dynamics(const arm3_real q[3], const arm3_real dq[3], const arm3_real tau[3],
                              const arm3_params *p, arm3_real ddq[3]);

static void mt_scalar(const double *q, const double *dq, const double *tau, const arm3_params *p, double *out)
{
    (void)tau;
    arm3_model_terms(q, dq, p, out, out + 3, out + 3 + 3 * N, out + 3 + 3 * N + N * N, out + 3 + 3 * N + N * N + N);
}

static void mt_vector(const double *q, const double *dq, const double *tau, const arm3_params *p, double *out)
{
    (void)tau;
    vt_arm3_model_terms(q, dq, p, out, out + 3, out + 3 + 3 * N, out + 3 + 3 * N + N * N, out + 3 + 3 * N + N * N + N);
}

static void fd_scalar(const double *q, const double *dq, const double *tau, const arm3_params *p, double *out)
{
    arm3_forward_dynamics(q, dq, tau, p, out);
}

static void fd_vector(const double *q, const double *dq, const double *tau, const arm3_params *p, double *out)
{
    vt_arm3_forward_dynamics(q, dq, tau, p, out);
}

/* Pairs: contender 2k is the scalar build, 2k + 1 the vector build of the same entry. */
static const bench_contender CONTENDERS[] = {
    {"model_terms, scalar build (3 libm sincos)", mt_scalar},
    {"model_terms, vector build (the label names its library)", mt_vector},
    {"forward_dynamics, scalar build", fd_scalar},
    {"forward_dynamics, vector build", fd_vector},
};
#define K ((int)(sizeof CONTENDERS / sizeof CONTENDERS[0]))

int main(int argc, char **argv)
{
    /* the output blocks of each pair: model_terms' five, forward dynamics' one */
    static const int mt_start[] = {0, 3, 3 + 3 * N, 3 + 3 * N + N * N, 3 + 3 * N + N * N + N, OUT};
    static const int fd_start[] = {0, N};
    const char *label = argc > 3 ? argv[3] : "";
    bench_run b;
    bench_timing t[K];
    int k;
    if (bench_setup(&b, argc, argv, "bench_vector_trig"))
        return 2;
    printf("%s: %d states, %d rounds, ns per state (thread CPU median [min, max]; wall median)\n", label, b.states,
           b.rounds);
    for (k = 0; k < K; k += 2) {
        const int blocks = k == 0 ? 5 : 1;
        double worst[5], largest = 0.0;
        int e;
        if (bench_check(&b, &CONTENDERS[k], &CONTENDERS[k + 1], k == 0 ? mt_start : fd_start, blocks, TOL, worst,
                        "bench_vector_trig"))
            return 1;
        for (e = 0; e < blocks; ++e)
            largest = fmax(largest, worst[e]);
        printf("  %s: largest difference from the scalar build %.1e of its block's largest entry\n",
               CONTENDERS[k + 1].name, largest);
    }
    bench_time(&b, CONTENDERS, K, t);
    for (k = 0; k < K; ++k) {
        printf("  %-52s %7.1f [%6.1f, %6.1f]  wall %7.1f", CONTENDERS[k].name, t[k].median, t[k].min, t[k].max,
               t[k].wall_median);
        if (k % 2)
            printf("  x%.2f of the scalar build", t[k].median / t[k - 1].median);
        printf("\n");
    }
    bench_free(&b);
    return 0;
}
