/* Our entries behind the suite's one signature (suite_main.c), for one build of the generated arm3.c.
 *
 * benchmarks/bench.py compiles this file and generated/c/arm3.c with one build's flags (parameters from the
 * struct, -DARM3_FOLD_PARAMS, -DARM3_VECTOR_TRIG=sleef), links the two into one relocatable object and
 * prefixes every global it defines with the build's name (objcopy --redefine-syms), so that every build
 * sits in one process behind the same signatures. This file is a translation unit apart from arm3.c and
 * from the timing loop: nothing is inlined across them.
 *
 * Model-terms outputs (27): pose[3], J[9], M[9], C dq[3], g[3], row-major; forward dynamics: ddq[3].
 */
#include <math.h>

#include "arm3.h"

#define N ARM3_DOF
#define O_J 3
#define O_M (3 + 3 * N)
#define O_C (3 + 3 * N + N * N)
#define O_G (3 + 3 * N + N * N + N)

/* arm3_model_terms: pose, J, M, C dq, g in one call with one sincos per joint. */
void ours_model_terms(const double *q, const double *dq, const double *tau, const arm3_params *p, double *out)
{
    (void)tau;
    arm3_model_terms(q, dq, p, out, out + O_J, out + O_M, out + O_C, out + O_G);
}

/* libm sin/cos of each joint (fused into one sincos per joint by GCC) + the _sc entries. */
void ours_sc(const double *q, const double *dq, const double *tau, const arm3_params *p, double *out)
{
    double s[N], c[N];
    int i;
    (void)tau;
    for (i = 0; i < N; ++i) {
        s[i] = sin(q[i]);
        c[i] = cos(q[i]);
    }
    arm3_mass_coriolis_gravity_sc(s, c, q, dq, p, out + O_M, out + O_C, out + O_G);
    arm3_fk_jacobian_sc(s, c, q, p, out, out + O_J);
}

/* The two combined plain entries from q, each with its own trig. */
void ours_mcg_fkj(const double *q, const double *dq, const double *tau, const arm3_params *p, double *out)
{
    (void)tau;
    arm3_mass_coriolis_gravity(q, dq, p, out + O_M, out + O_C, out + O_G);
    arm3_fk_jacobian(q, p, out, out + O_J);
}

/* The four single plain entries from q, each with its own trig. */
void ours_plain(const double *q, const double *dq, const double *tau, const arm3_params *p, double *out)
{
    (void)tau;
    arm3_mass_matrix(q, p, out + O_M);
    arm3_coriolis_torque(q, dq, p, out + O_C);
    arm3_gravity_torque(q, p, out + O_G);
    arm3_fk_jacobian(q, p, out, out + O_J);
}

/* arm3_forward_dynamics: M^-1 (tau - C dq - g) from q. */
void ours_forward_dynamics(const double *q, const double *dq, const double *tau, const arm3_params *p, double *out)
{
    arm3_forward_dynamics(q, dq, tau, p, out);
}
