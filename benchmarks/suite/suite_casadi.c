/* CasADi's CodeGenerator output of our saved functions (generated/casadi/arm3/model_terms.casadi and
 * forward_dynamics.casadi, casadi.Function.load, then casadi.CodeGenerator to C: benchmarks/bench.py writes
 * casadi_arm3.c / .h) behind the suite's one signature (suite_main.c), called through CasADi's generated
 * API (arg / res pointer arrays, iw / w work arrays sized by its _work function, checked at setup).
 * Builds: casadi_*_params take the 13 parameters as the function's third input; casadi_*_folded were
 * built by calling the loaded function on the robot file's values (CasADi's SX folds the constants),
 * so they take q, dq (, tau) only. CasADi stores matrices column-major: J is transposed here into the
 * suite's row-major layout (M is symmetric).
 */
#include <stdio.h>
#include <stdlib.h>

#include "arm3.h"
#include "casadi_arm3.h"

#define N ARM3_DOF
#define WORK 4096

static casadi_real w[WORK];
static casadi_int iw[WORK];

typedef int work_fn(casadi_int *, casadi_int *, casadi_int *, casadi_int *);

static void fits(const char *name, work_fn *work)
{
    casadi_int sz_arg, sz_res, sz_iw, sz_w;
    work(&sz_arg, &sz_res, &sz_iw, &sz_w);
    if (sz_arg > 8 || sz_res > 8 || sz_iw > WORK || sz_w > WORK) {
        fprintf(stderr, "suite_casadi: %s needs arg %lld res %lld iw %lld w %lld: more than this wrapper holds\n",
                name, (long long)sz_arg, (long long)sz_res, (long long)sz_iw, (long long)sz_w);
        exit(2);
    }
}

void casadi_setup(void)
{
    fits("casadi_mt_params", casadi_mt_params_work);
    fits("casadi_mt_folded", casadi_mt_folded_work);
    fits("casadi_fd_params", casadi_fd_params_work);
    fits("casadi_fd_folded", casadi_fd_folded_work);
}

static void flat_params(const arm3_params *p, double v[13])
{
    int i;
    for (i = 0; i < N; ++i) {
        v[i] = p->length[i];
        v[N + i] = p->mass[i];
        v[2 * N + i] = p->com[i];
        v[3 * N + i] = p->inertia[i];
    }
    v[4 * N] = p->gravity;
}

static void row_major_jacobian(const double *col, double *out)
{
    int i, j;
    for (i = 0; i < 3; ++i)
        for (j = 0; j < N; ++j)
            out[3 + N * i + j] = col[3 * j + i];
}

void casadi_model_terms_params(const double *q, const double *dq, const double *tau, const arm3_params *p,
                               double *out)
{
    double v[13], jc[9];
    const casadi_real *arg[8] = {q, dq, v};
    casadi_real *res[8] = {out, jc, out + 3 + 3 * N, out + 3 + 3 * N + N * N, out + 3 + 3 * N + N * N + N};
    (void)tau;
    flat_params(p, v);
    casadi_mt_params(arg, res, iw, w, 0);
    row_major_jacobian(jc, out);
}

void casadi_model_terms_folded(const double *q, const double *dq, const double *tau, const arm3_params *p,
                               double *out)
{
    double jc[9];
    const casadi_real *arg[8] = {q, dq};
    casadi_real *res[8] = {out, jc, out + 3 + 3 * N, out + 3 + 3 * N + N * N, out + 3 + 3 * N + N * N + N};
    (void)tau;
    (void)p;
    casadi_mt_folded(arg, res, iw, w, 0);
    row_major_jacobian(jc, out);
}

void casadi_forward_dynamics_params(const double *q, const double *dq, const double *tau, const arm3_params *p,
                                    double *out)
{
    double v[13];
    const casadi_real *arg[8] = {q, dq, tau, v};
    casadi_real *res[8] = {out};
    flat_params(p, v);
    casadi_fd_params(arg, res, iw, w, 0);
}

void casadi_forward_dynamics_folded(const double *q, const double *dq, const double *tau, const arm3_params *p,
                                    double *out)
{
    const casadi_real *arg[8] = {q, dq, tau};
    casadi_real *res[8] = {out};
    (void)p;
    casadi_fd_folded(arg, res, iw, w, 0);
}
