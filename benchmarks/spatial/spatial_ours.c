/* Our entries behind the spatial rows' one signature (spatial_main.c), for one build of one robot's
 * generated C (python -m derive --robot <urdf> ... --out build/bench/spatial/gen/<robot>).
 *
 * benchmarks/spatial/spatial_bench.py compiles this file and <robot>.c with one build's flags (parameters
 * from the struct, -D<ROBOT>_FOLD_PARAMS, -D<ROBOT>_VECTOR_TRIG=sleef) and -DSP_HEADER='"<robot>.h"'
 * -DSP_PREFIX=<robot>, links the two into one relocatable object and prefixes every global it defines with
 * the build's name (objcopy --redefine-syms), so that every build sits in one process behind the same
 * signature. A translation unit apart from <robot>.c and from the timing loop: nothing is inlined across.
 *
 * Signature: (q, dq, x, p, out), x = ddq (inverse dynamics) or tau (forward dynamics), p the robot's
 * params struct (read by the params builds; the folded builds ignore it). Outputs row-major as the
 * generated API writes them.
 */
#include SP_HEADER

#define SP_PASTE2(a, b) a##b
#define SP_PASTE(a, b) SP_PASTE2(a, b)
#define F(suffix) SP_PASTE(SP_PREFIX, suffix)
typedef F(_params) sp_params;

void ours_params_default(void *p)
{
    F(_params_default)((sp_params *)p);
}

void ours_rnea(const double *q, const double *dq, const double *ddq, const void *p, double *out)
{
    F(_inverse_dynamics)(q, dq, ddq, (const sp_params *)p, out);
}

void ours_crba(const double *q, const double *dq, const double *x, const void *p, double *out)
{
    (void)dq;
    (void)x;
    F(_mass_matrix)(q, (const sp_params *)p, out);
}

void ours_aba(const double *q, const double *dq, const double *tau, const void *p, double *out)
{
    F(_forward_dynamics)(q, dq, tau, (const sp_params *)p, out);
}

void ours_jacobian(const double *q, const double *dq, const double *x, const void *p, double *out)
{
    (void)dq;
    (void)x;
    F(_jacobian)(q, (const sp_params *)p, out);
}

void ours_coriolis(const double *q, const double *dq, const double *x, const void *p, double *out)
{
    (void)x;
    F(_coriolis_matrix)(q, dq, (const sp_params *)p, out);
}

void ours_gravity(const double *q, const double *dq, const double *x, const void *p, double *out)
{
    (void)dq;
    (void)x;
    F(_gravity_torque)(q, (const sp_params *)p, out);
}
