/* Joint sines and cosines at an RK4 stage angle y = x + d from those at x.
 *
 * The generated *_sc entry points take sin(q_i), cos(q_i) as inputs; libm's
 * sincos costs ~15 ns, more than the rest of a stage's trig. sin/cos of the
 * step's start x come from libm once per step; each stage angle y is x plus a
 * small offset d, so
 *     sin y = s + (s (cos d - 1) + c sin d),  cos y = c + (c (cos d - 1) - s sin d)
 * with sin d and cos d - 1 as Taylor polynomials. Written as "value at x plus
 * a small correction" the result carries one rounding of its own size plus
 * rounding errors of the correction's size (<= |d|), which is where the
 * angle-addition form sin(x) cos(d) + cos(x) sin(d) would lose up to an ulp
 * more.
 *
 * Bound: |d| <= STAGE_TRIG_TAYLOR_MAX = 1/32. The first omitted Taylor terms
 * are then d^9/9! <= 7.8e-20 (sin d) and d^10/10! <= 2.5e-22 (cos d - 1),
 * far below an ulp of any result >= 2^-10 in magnitude. At dt = 1 ms a stage
 * offset is at most dt |dq|, so this holds up to 31 rad/s; beyond it (and for
 * NaN/Inf, which fail the comparison) libm is called on y itself.
 *
 * d is taken as y - x of the rounded stage angle y: exact when |x| >= |d|
 * (Fast2Sum), else x and y are both below 1/16 and d is off by at most half
 * an ulp of 1/16. So the result is sin/cos of the angle the stage passes to
 * the model, as a libm call on y would give, not of the unrounded sum.
 */
#ifndef SIM_STAGE_TRIG_H
#define SIM_STAGE_TRIG_H

#include <math.h>

#define STAGE_TRIG_TAYLOR_MAX 0.03125

/* sin(x + d), cos(x + d) from s = sin x, c = cos x; requires |d| <= STAGE_TRIG_TAYLOR_MAX. */
static inline void stage_trig_shift(double s, double c, double d, double *sin_y, double *cos_y)
{
    /* sin d = d - d^3/3! + d^5/5! - d^7/7!;  cos d - 1 = -d^2/2! + d^4/4! - d^6/6! + d^8/8!.
     * Grouped in powers of d^4 (Estrin) rather than nested (Horner): the stage
     * angle is on the integrator's critical path, and this halves the chain. */
    const double d2 = d * d, d3 = d * d2, d4 = d2 * d2;
    const double sin_d = d + d3 * ((-1.0 / 6.0 + d2 * (1.0 / 120.0)) + d4 * (-1.0 / 5040.0));
    const double cos_d_m1 = -0.5 * d2 + d4 * ((1.0 / 24.0 + d2 * (-1.0 / 720.0)) + d4 * (1.0 / 40320.0));
    *sin_y = s + (s * cos_d_m1 + c * sin_d);
    *cos_y = c + (c * cos_d_m1 - s * sin_d);
}

/* sin/cos of n stage angles y from those of the start angles x. One branch
 * for all joints, so the common case is a straight loop the compiler can
 * vectorise; a joint beyond the bound sends the whole stage to libm. */
static inline void stage_trig(int n, const double *sin_x, const double *cos_x, const double *x, const double *y,
                              double *sin_y, double *cos_y)
{
    double d[n];
    int within = 1;
    for (int i = 0; i < n; ++i) {
        d[i] = y[i] - x[i];
        within &= fabs(d[i]) <= STAGE_TRIG_TAYLOR_MAX;
    }
    if (within) {
        for (int i = 0; i < n; ++i) stage_trig_shift(sin_x[i], cos_x[i], d[i], sin_y + i, cos_y + i);
    } else {
        for (int i = 0; i < n; ++i) {
            sin_y[i] = sin(y[i]);
            cos_y[i] = cos(y[i]);
        }
    }
}

#endif
