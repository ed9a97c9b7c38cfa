/* Step driver: feeds the recorded input sequence through the generated model,
 * the scenario's control law and the momentum observer, and prints every
 * output bit-exactly, one line per call.
 *
 * What it calls comes from fw_manifest.h (rendered from the robot's manifest
 * with the recording): every stateless generated function the recording has
 * inputs for, then the controller step. The same file builds for the
 * Cortex-M4F (fw_real = float, under QEMU) and for the host (fw_real =
 * double: the reference the target is compared with).
 * Output protocol, parsed by firmware/outputs.py:
 *   fw robot=<name> dof=<n> real_bytes=<4|8> fold=<0|1> steps=<k> controller=<fn> source=<...>
 *   r <step> <label>            a measured region ended (one per plugin count)
 *   o <step> <label> <hex>...   the outputs of that call, IEEE bits in hex
 *   s <label> <bytes>           deepest stack use over all steps (target only)
 *   fw-end
 * Each call runs between fw_region_begin() and fw_region_end(), so the
 * plugin's n-th count belongs to the n-th "r" line. The region "control_step"
 * is one full controller step as a control loop would run it: the joint
 * sines and cosines once, then the *_sc entry points that share them, the
 * controller (FW_CONTROLLER), whose torque feeds the observer step. Its
 * parts are also measured alone ("joint_trig", FW_CONTROLLER) on the same
 * inputs. Labels are the generated functions' names.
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

#define FW_STR_(x) #x
#define FW_STR(x) FW_STR_(x)

#define FW_CALL_LABEL_(fn, count, args) L_##fn,
#define FW_STATE_LABEL_(name, count) L_OBSERVER_##name,
#define FW_INIT_STATE_LABEL_(name, count) L_OBSERVER_INIT_##name,
enum fw_label {
    FW_CALLS(FW_CALL_LABEL_)
    L_JOINT_TRIG, L_CONTROLLER, L_OBSERVER_INIT, L_CONTROL_STEP, L_EMPTY,
    /* output lines only, not regions: */
    FW_OBSERVER_STATE(FW_STATE_LABEL_)
    FW_OBSERVER_STATE(FW_INIT_STATE_LABEL_)
    L_COUNT
};
#define L_OUTPUT_ONLY (L_EMPTY + 1)

#define FW_CALL_NAME_(fn, count, args) #fn,
#define FW_STATE_NAME_(name, count) "observer_" #name,
#define FW_INIT_STATE_NAME_(name, count) "observer_init_" #name,
static const char *const fw_label_names[L_COUNT] = {
    FW_CALLS(FW_CALL_NAME_)
    "joint_trig", FW_STR(FW_CONTROLLER), FW_STR(FW_OBSERVER_INIT), "control_step", "empty",
    FW_OBSERVER_STATE(FW_STATE_NAME_)
    FW_OBSERVER_STATE(FW_INIT_STATE_NAME_)
};

static uint32_t fw_stack_max[L_COUNT];

/* One step's inputs in the working precision (exact: float -> fw_real). */
#define FW_INPUT_ARRAY_(name, count) fw_real name[count];
#define FW_INPUT_SCALAR_(name) fw_real name;
struct fw_inputs {
    FW_RECORDED_FIELDS(FW_INPUT_ARRAY_, FW_INPUT_SCALAR_)
};

static void widen(fw_real *dst, const float *src, unsigned count)
{
    unsigned i;
    for (i = 0; i < count; ++i) {
        dst[i] = (fw_real)src[i];
    }
}

#define FW_LOAD_ARRAY_(name, count) widen(in->name, rec->name, count);
#define FW_LOAD_SCALAR_(name) in->name = (fw_real)rec->name;
static void load_step(const struct fw_step *rec, struct fw_inputs *in)
{
    FW_RECORDED_FIELDS(FW_LOAD_ARRAY_, FW_LOAD_SCALAR_)
}

/* The largest stateless output (all its output arrays, back to back). */
#define FW_CALL_SIZE_(fn, count, args) char fw_size_##fn[count];
union fw_output_sizes {
    FW_CALLS(FW_CALL_SIZE_)
    char controller[FW_CONTROLLER_OUTPUTS];
};
#define FW_OUT_MAX sizeof(union fw_output_sizes)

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

/* The names fw_manifest.h's argument lists are written in. */
#define FW_IN(name) in.name
#define FW_P params
#define FW_OUT(k) (out + (k))
#define FW_SIN_Q sin_q
#define FW_COS_Q cos_q
#define FW_TAU tau
#define FW_STATE (&observer)
#define FW_PRINT_INIT_STATE_(name, count) print_values(k, L_OBSERVER_INIT_##name, observer.name, count);
#define FW_PRINT_STATE_(name, count) print_values(k, L_OBSERVER_##name, observer.name, count);
#define FW_MEASURED_CALL_(fn, count, args) MEASURED_OUTPUT(k, L_##fn, out, count, FW(fn) args);

int main(void)
{
    fw_params params_storage;
    const fw_params *params = &params_storage;
    fw_observer_state observer;
    struct fw_inputs in;
    fw_real out[FW_OUT_MAX];
    fw_real tau[FW_CONTROLLER_OUTPUTS];
    fw_real sin_q[N], cos_q[N];  /* the joint trig the *_sc entry points share */
    unsigned k, label;

    FW(params_default)(&params_storage);
#if FW_FOLD_PARAMS
    params = NULL;           /* folded code must not read the struct (docs/c_api.md) */
#endif

    check_output(printf("fw robot=%s dof=%u real_bytes=%u fold=%d steps=%u controller=%s source=%s\n",
                        FW_ROBOT_NAME, (unsigned)N, (unsigned)sizeof(fw_real), FW_FOLD_PARAMS, fw_recording_steps,
                        FW_STR(FW_CONTROLLER), fw_recording_source));

    /* The markers' own cost: an empty region, counted once. */
    MEASURED(0u, L_EMPTY, (void)0);

    for (k = 0; k < fw_recording_steps; ++k) {
        load_step(&fw_recording[k], &in);

        FW_CALLS(FW_MEASURED_CALL_)

        if (k == 0u) {
            MEASURED(k, L_OBSERVER_INIT, FW_OBSERVER_INIT_CALL(FW(FW_OBSERVER_INIT)));
            FW_OBSERVER_STATE(FW_PRINT_INIT_STATE_)
        }

        /* The step's parts alone (no outputs: the step prints them), for the figures. */
        MEASURED(k, L_JOINT_TRIG, joint_trig(in.q, sin_q, cos_q));
        MEASURED(k, L_CONTROLLER, FW_CONTROLLER_CALL(FW(FW_CONTROLLER)));

        /* One full controller step: the joint trig once, shared by the law and
         * the observer, which sees the torque just commanded. */
        MEASURED(k, L_CONTROL_STEP,
                 joint_trig(in.q, sin_q, cos_q);
                 FW_CONTROLLER_CALL(FW(FW_CONTROLLER));
                 FW_OBSERVER_STEP_CALL(FW(FW_OBSERVER_STEP)));
        print_values(k, L_CONTROL_STEP, tau, FW_CONTROLLER_OUTPUTS);
        FW_OBSERVER_STATE(FW_PRINT_STATE_)
    }

    for (label = 0; FW_STACK_METER && label < L_OUTPUT_ONLY; ++label) {
        check_output(printf("s %s %lu\n", fw_label_names[label], (unsigned long)fw_stack_max[label]));
    }
    check_output(printf("fw-end\n"));
    return FW_EXIT_OK;
}
