/* The model terms a controller reads at one state (TCP pose, J, M, C dq, g), starting from q:
 * the combined entry arm3_model_terms against the separate plain entries
 * (arm3_mass_coriolis_gravity + arm3_fk_jacobian) and against the _sc path (sin/cos of each
 * joint here, fused by the compiler into one sincos per joint, + arm3_mass_coriolis_gravity_sc +
 * arm3_fk_jacobian_sc), optionally against SymForce's generated code for the same outputs
 * (-DBENCH_SYMFORCE, symforce_model_terms.cc from symforce_model_terms.py).
 *
 * Method: bench_harness.h (seeded states, every contender checked equal to the first to TOL of each
 * output block's largest entry before timing, rotated rounds, thread CPU time per state).
 */
/* Usage: bench_model_terms [states] [rounds] [label] */
#include "bench_harness.h"

#define N BENCH_N
#define OUT (3 + 3 * N + N * N + N + N) /* pose, J, M, c, g */
#define TOL 2e-14

static void combined(const double *q, const double *dq, const double *tau, const arm3_params *p, double *out)
{
    (void)tau;
    arm3_model_terms(q, dq, p, out, out + 3, out + 3 + 3 * N, out + 3 + 3 * N + N * N, out + 3 + 3 * N + N * N + N);
}

static void separate(const double *q, const double *dq, const double *tau, const arm3_params *p, double *out)
{
    (void)tau;
    arm3_mass_coriolis_gravity(q, dq, p, out + 3 + 3 * N, out + 3 + 3 * N + N * N, out + 3 + 3 * N + N * N + N);
    arm3_fk_jacobian(q, p, out, out + 3);
}

static void sincos_path(const double *q, const double *dq, const double *tau, const arm3_params *p, double *out)
{
    double s[N], c[N];
    int i;
    (void)tau;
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

static void symforce(const double *q, const double *dq, const double *tau, const arm3_params *p, double *out)
{
    (void)tau;
    symforce_model_terms(q, dq, p, out);
}
#endif

static const bench_contender CONTENDERS[] = {
    {"model_terms (one call, one sincos per joint)", combined},
    {"mass_coriolis_gravity + fk_jacobian", separate},
    {"3 libm sincos + mass_coriolis_gravity_sc + fk_jacobian_sc", sincos_path},
#ifdef BENCH_SYMFORCE
    {"SymForce 0.12 generated C++ (its own CSE)", symforce},
#endif
};
#define K ((int)(sizeof CONTENDERS / sizeof CONTENDERS[0]))

int main(int argc, char **argv)
{
    static const int start[] = {0, 3, 3 + 3 * N, 3 + 3 * N + N * N, 3 + 3 * N + N * N + N, OUT};
    const char *label = argc > 3 ? argv[3] : "";
    bench_run b;
    bench_timing t[K];
    int k;
    if (bench_setup(&b, argc, argv, "bench_model_terms"))
        return 2;
    printf("%s: %d states, %d rounds, ns per state (thread CPU median [min, max]; wall median), all equal to %.0e "
           "of each block's largest entry\n", label, b.states, b.rounds, TOL);
    for (k = 1; k < K; ++k) {
        double worst[5];
        if (bench_check(&b, &CONTENDERS[0], &CONTENDERS[k], start, 5, TOL, worst, "bench_model_terms"))
            return 1;
        printf("  %s: largest difference from model_terms: pose %.1e J %.1e M %.1e c %.1e g %.1e\n",
               CONTENDERS[k].name, worst[0], worst[1], worst[2], worst[3], worst[4]);
    }
    bench_time(&b, CONTENDERS, K, t);
    for (k = 0; k < K; ++k)
        printf("  %-58s %7.1f [%6.1f, %6.1f]  wall %7.1f  x%.2f of model_terms\n", CONTENDERS[k].name, t[k].median,
               t[k].min, t[k].max, t[k].wall_median, t[k].median / t[0].median);
    bench_free(&b);
    return 0;
}
