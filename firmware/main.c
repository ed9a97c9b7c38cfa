/* Step driver: feeds the recorded input sequence through the generated model,
 * the complete control law (Problem 2.5.7) and the momentum observer, and
 * prints every output bit-exactly, one line per call.
 *
 * The same file builds for the Cortex-M4F (fw_real = float, under QEMU) and
 * for the host (fw_real = double: the reference the target is compared with).
 * Output protocol, parsed by firmware/outputs.py:
 *   fw robot=<name> dof=<n> real_bytes=<4|8> fold=<0|1> steps=<k> source=<...>
 *   r <step> <label>            a measured region ended (one per plugin count)
 *   o <step> <label> <hex>...   the outputs of that call, IEEE bits in hex
 *   s <label> <bytes>           deepest stack use over all steps (target only)
 *   fw-end
 * Each call runs between fw_region_begin() and fw_region_end(), so the
 * plugin's n-th count belongs to the n-th "r" line. The region "control_step"
 * is one full controller step as a control loop would run it: the joint
 * sines and cosines once, then the *_sc entry points that share them,
 * complete_control_sc, whose torque feeds observer_step_sc. Its parts are
 * also measured alone ("joint_trig", "complete_control_sc") on the same inputs.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fw_exit_codes.h"
#include "fw_model.h"
#include "fw_recording.h"
#include "fw_region.h"
#include "fw_stack.h"

#if FW_RECORDING_DOF != FW_DOF
#error "the recorded input sequence was written for another number of links"
#endif

#define N FW_DOF

enum fw_label {
    L_FK, L_JACOBIAN, L_JACOBIAN_DOT, L_MASS_MATRIX, L_CORIOLIS_MATRIX, L_GRAVITY_TORQUE,
    L_MOMENTUM, L_FORWARD_DYNAMICS, L_MANIPULABILITY, L_MANIPULABILITY_REPORT,
    L_MANIPULABILITY_GRADIENT, L_PSEUDO_INVERSE, L_NULLSPACE_PROJECTOR,
    L_NULLSPACE_PROJECTOR_STATIC, L_GRAVITY_COMPENSATION, L_CARTESIAN_IMPEDANCE,
    L_NULLSPACE_DAMPING, L_NULLSPACE_DAMPING_STATIC, L_SINGULARITY_AVOIDANCE,
    L_SINGULARITY_AVOIDANCE_REPORT, L_COMPLETE_CONTROL, L_COMPLETE_CONTROL_STATIC,
    L_OPERATIONAL_SPACE_CONTROL, L_JOINT_TRIG, L_COMPLETE_CONTROL_SC, L_OBSERVER_INIT, L_CONTROL_STEP, L_EMPTY,
    /* output lines only, not regions: */
    L_OBSERVER_SIGMA, L_OBSERVER_TAU_HAT, L_OBSERVER_INIT_SIGMA, L_OBSERVER_INIT_TAU_HAT,
    L_COUNT
};

static const char *const fw_label_names[L_COUNT] = {
    "fk", "jacobian", "jacobian_dot", "mass_matrix", "coriolis_matrix", "gravity_torque",
    "momentum", "forward_dynamics", "manipulability", "manipulability_report",
    "manipulability_gradient", "pseudo_inverse", "nullspace_projector",
    "nullspace_projector_static", "gravity_compensation", "cartesian_impedance",
    "nullspace_damping", "nullspace_damping_static", "singularity_avoidance",
    "singularity_avoidance_report", "complete_control", "complete_control_static",
    "operational_space_control", "joint_trig", "complete_control_sc", "observer_init", "control_step", "empty",
    "observer_sigma", "observer_tau_hat", "observer_init_sigma", "observer_init_tau_hat",
};

static uint32_t fw_stack_max[L_COUNT];

/* One step's inputs in the working precision (exact: float -> fw_real). */
struct fw_inputs {
    fw_real q[N], dq[N], tau[N], x_d[2], K[4], D[4], D_null[N * N];
    fw_real k_s, m_threshold, eps, lam, b[N], K_I[N * N], dt;
};

static void widen(fw_real *dst, const float *src, unsigned count)
{
    unsigned i;
    for (i = 0; i < count; ++i) {
        dst[i] = (fw_real)src[i];
    }
}

static void load_step(const struct fw_step *rec, struct fw_inputs *in)
{
    widen(in->q, rec->q, N);
    widen(in->dq, rec->dq, N);
    widen(in->tau, rec->tau, N);
    widen(in->x_d, rec->x_d, 2);
    widen(in->K, rec->K, 4);
    widen(in->D, rec->D, 4);
    widen(in->D_null, rec->D_null, N * N);
    in->k_s = (fw_real)rec->k_s;
    in->m_threshold = (fw_real)rec->m_threshold;
    in->eps = (fw_real)rec->eps;
    in->lam = (fw_real)rec->lam;
    widen(in->b, rec->b, N);
    widen(in->K_I, rec->K_I, N * N);
    in->dt = (fw_real)rec->dt;
}

/* sin(q_i), cos(q_i) for the *_sc entry points: the only libm calls of a step. */
static void joint_trig(const fw_real *q, fw_real *sin_q, fw_real *cos_q)
{
    unsigned i;
    for (i = 0; i < N; ++i) {
        sin_q[i] = FW_SIN(q[i]);
        cos_q[i] = FW_COS(q[i]);
    }
}

static void check_output(int written)
{
    if (written < 0) {
        exit(FW_EXIT_OUTPUT);
    }
}

/* IEEE bits of each value in hex: 8 digits for float, 16 for double. */
static void print_values(unsigned step, enum fw_label label, const fw_real *v, unsigned count)
{
    unsigned i;
    check_output(printf("o %u %s", step, fw_label_names[label]));
    for (i = 0; i < count; ++i) {
        uint64_t bits = 0u;
        memcpy(&bits, &v[i], sizeof v[i]);
        if (sizeof v[i] == 4u) {
            check_output(printf(" %08lx", (unsigned long)(bits & 0xFFFFFFFFu)));
        } else {
            check_output(printf(" %08lx%08lx", (unsigned long)(bits >> 32), (unsigned long)(bits & 0xFFFFFFFFu)));
        }
    }
    check_output(printf("\n"));
}

static void region_done(unsigned step, enum fw_label label, uint32_t stack_bytes)
{
    if (stack_bytes > fw_stack_max[label]) {
        fw_stack_max[label] = stack_bytes;
    }
    check_output(printf("r %u %s\n", step, fw_label_names[label]));
}

/* Run one call as a measured region, with the stack painted around it. */
#define MEASURED(step, label, call)               \
    do {                                          \
        uint32_t stack_bytes_;                    \
        fw_stack_paint();                         \
        fw_region_begin();                        \
        call;                                     \
        fw_region_end();                          \
        stack_bytes_ = fw_stack_used();           \
        region_done((step), (label), stack_bytes_); \
    } while (0)

#define MEASURED_OUTPUT(step, label, out, count, call) \
    do {                                               \
        MEASURED(step, label, call);                   \
        print_values((step), (label), (out), (count)); \
    } while (0)

int main(void)
{
    fw_params params_storage;
    const fw_params *params = &params_storage;
    fw_observer_state observer;
    struct fw_inputs in;
    fw_real out[3 * N];      /* the largest output: the 3 x n Jacobian */
    fw_real tau[N];
    fw_real sin_q[N], cos_q[N];  /* the joint trig the *_sc entry points share */
    unsigned k, label;

    FW(params_default)(&params_storage);
#if FW_FOLD_PARAMS
    params = NULL;           /* folded code must not read the struct (docs/c_api.md) */
#endif

    check_output(printf("fw robot=%s dof=%u real_bytes=%u fold=%d steps=%u source=%s\n", FW_ROBOT_NAME,
                        (unsigned)N, (unsigned)sizeof(fw_real), FW_FOLD_PARAMS, fw_recording_steps,
                        fw_recording_source));

    /* The markers' own cost: an empty region, counted once. */
    MEASURED(0u, L_EMPTY, (void)0);

    for (k = 0; k < fw_recording_steps; ++k) {
        load_step(&fw_recording[k], &in);

        MEASURED_OUTPUT(k, L_FK, out, 3u, FW(fk)(in.q, params, out));
        MEASURED_OUTPUT(k, L_JACOBIAN, out, 3u * N, FW(jacobian)(in.q, params, out));
        MEASURED_OUTPUT(k, L_JACOBIAN_DOT, out, 3u * N, FW(jacobian_dot)(in.q, in.dq, params, out));
        MEASURED_OUTPUT(k, L_MASS_MATRIX, out, N * N, FW(mass_matrix)(in.q, params, out));
        MEASURED_OUTPUT(k, L_CORIOLIS_MATRIX, out, N * N, FW(coriolis_matrix)(in.q, in.dq, params, out));
        MEASURED_OUTPUT(k, L_GRAVITY_TORQUE, out, N, FW(gravity_torque)(in.q, params, out));
        MEASURED_OUTPUT(k, L_MOMENTUM, out, N, FW(momentum)(in.q, in.dq, params, out));
        MEASURED_OUTPUT(k, L_FORWARD_DYNAMICS, out, N, FW(forward_dynamics)(in.q, in.dq, in.tau, params, out));
        MEASURED_OUTPUT(k, L_MANIPULABILITY, out, 1u, FW(manipulability)(in.q, params, out));
        MEASURED_OUTPUT(k, L_MANIPULABILITY_REPORT, out, 1u, FW(manipulability_report)(in.q, params, out));
        MEASURED_OUTPUT(k, L_MANIPULABILITY_GRADIENT, out, N,
                        FW(manipulability_gradient)(in.q, in.eps, params, out));
        MEASURED_OUTPUT(k, L_PSEUDO_INVERSE, out, 2u * N, FW(pseudo_inverse)(in.q, in.lam, params, out));
        MEASURED_OUTPUT(k, L_NULLSPACE_PROJECTOR, out, N * N,
                        FW(nullspace_projector)(in.q, in.lam, params, out));
        MEASURED_OUTPUT(k, L_NULLSPACE_PROJECTOR_STATIC, out, N * N,
                        FW(nullspace_projector_static)(in.q, in.lam, params, out));
        MEASURED_OUTPUT(k, L_GRAVITY_COMPENSATION, out, N, FW(gravity_compensation)(in.q, params, out));
        MEASURED_OUTPUT(k, L_CARTESIAN_IMPEDANCE, out, N,
                        FW(cartesian_impedance)(in.q, in.dq, in.x_d, in.K, in.D, params, out));
        MEASURED_OUTPUT(k, L_NULLSPACE_DAMPING, out, N,
                        FW(nullspace_damping)(in.q, in.dq, in.D_null, in.lam, params, out));
        MEASURED_OUTPUT(k, L_NULLSPACE_DAMPING_STATIC, out, N,
                        FW(nullspace_damping_static)(in.q, in.dq, in.D_null, in.lam, params, out));
        MEASURED_OUTPUT(k, L_SINGULARITY_AVOIDANCE, out, N,
                        FW(singularity_avoidance)(in.q, in.k_s, in.m_threshold, in.eps, params, out));
        MEASURED_OUTPUT(k, L_SINGULARITY_AVOIDANCE_REPORT, out, N,
                        FW(singularity_avoidance_report)(in.q, in.k_s, in.m_threshold, in.eps, params, out));
        MEASURED_OUTPUT(k, L_COMPLETE_CONTROL, out, N,
                        FW(complete_control)(in.q, in.dq, in.x_d, in.K, in.D, in.D_null, in.k_s,
                                             in.m_threshold, in.eps, in.lam, params, out));
        MEASURED_OUTPUT(k, L_COMPLETE_CONTROL_STATIC, out, N,
                        FW(complete_control_static)(in.q, in.dq, in.x_d, in.K, in.D, in.D_null, in.k_s,
                                                    in.m_threshold, in.eps, in.lam, params, out));
        MEASURED_OUTPUT(k, L_OPERATIONAL_SPACE_CONTROL, out, N,
                        FW(operational_space_control)(in.q, in.dq, in.x_d, in.K, in.D, in.b, in.D_null, in.lam,
                                                      params, out));

        if (k == 0u) {
            MEASURED(k, L_OBSERVER_INIT, FW(observer_init)(in.q, in.dq, params, &observer));
            print_values(k, L_OBSERVER_INIT_SIGMA, observer.sigma, N);
            print_values(k, L_OBSERVER_INIT_TAU_HAT, observer.tau_hat, N);
        }

        /* The step's parts alone (no outputs: the step prints them), for the figures. */
        MEASURED(k, L_JOINT_TRIG, joint_trig(in.q, sin_q, cos_q));
        MEASURED(k, L_COMPLETE_CONTROL_SC,
                 FW(complete_control_sc)(sin_q, cos_q, in.q, in.dq, in.x_d, in.K, in.D, in.D_null, in.k_s,
                                         in.m_threshold, in.eps, in.lam, params, out));

        /* One full controller step: the joint trig once, shared by the law and
         * the observer, which sees the torque just commanded. */
        MEASURED(k, L_CONTROL_STEP,
                 joint_trig(in.q, sin_q, cos_q);
                 FW(complete_control_sc)(sin_q, cos_q, in.q, in.dq, in.x_d, in.K, in.D, in.D_null, in.k_s,
                                         in.m_threshold, in.eps, in.lam, params, tau);
                 FW(observer_step_sc)(sin_q, cos_q, in.q, in.dq, tau, in.K_I, in.dt, params, &observer));
        print_values(k, L_CONTROL_STEP, tau, N);
        print_values(k, L_OBSERVER_SIGMA, observer.sigma, N);
        print_values(k, L_OBSERVER_TAU_HAT, observer.tau_hat, N);
    }

    for (label = 0; FW_STACK_METER && label < L_OBSERVER_SIGMA; ++label) {
        check_output(printf("s %s %lu\n", fw_label_names[label], (unsigned long)fw_stack_max[label]));
    }
    check_output(printf("fw-end\n"));
    return FW_EXIT_OK;
}
