/* Closed-loop fixed-step RK4 simulation over a generated arm model (planar, or spatial with
 * -DSIM_SPATIAL); see sim_loop.h.
 *
 * The loop calls the generated *_sc entry points, which take the joint sines
 * and cosines as inputs: libm computes them at the state every
 * SIM_TRIG_ANCHOR_STEPS steps (and at the measurement every step when noise
 * is added); the RK4 stages and the steps in between shift them to their
 * angles (stage_trig.h).
 *
 * The library holds two builds of the generated file (sim/build.py): parameters
 * read from the struct, and the robot file's values folded in as constants
 * (<NAME>_FOLD_PARAMS, its functions renamed <fn>_folded): 119 instead of 160
 * operations per forward dynamics. A run whose parameters are the robot
 * file's, bit for bit, calls the folded build; the two agree to rounding. */
#include "sim_loop.h"
#include "stage_trig.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include SIM_ROBOT_HEADER
#include SIM_API_HEADER

#define SIM_CAT2(a, b) a##_##b
#define SIM_CAT(a, b) SIM_CAT2(a, b)
#define SIM_CAT3_(a, b, c) a##_##b##_##c
#define SIM_CAT3(a, b, c) SIM_CAT3_(a, b, c)
#define GEN(fn) SIM_CAT(SIM_ROBOT, fn) /* GEN(fk) -> arm3_fk */
#define FOLDED(fn) SIM_CAT(GEN(fn), folded) /* FOLDED(fk_sc) -> arm3_fk_sc_folded */
#define API(table) SIM_CAT(SIM_NAME, table) /* API(CONTROLLERS) -> ARM3_CONTROLLERS, the X-macro tables */
#define ARGS(controller) SIM_CAT3(SIM_NAME, CONTROLLER_ARGS, controller) /* its inputs, X(name) each */

#define N API(DOF)
typedef GEN(real) real_t;
typedef GEN(params) params_t;
typedef GEN(observer_state) observer_t;

/* The record and config are double; the generated code must be too. */
_Static_assert(sizeof(real_t) == sizeof(double), "build the generated code with double precision");

int sim_dof(void) { return N; }
int sim_param_count(void) { return API(PARAM_COUNT); }

/* A spatial arm's pose is position and R (12 values), its TCP velocity [v; omega] (6). */
#ifdef SIM_SPATIAL
#define SIM_POSE_SIZE 12
#define SIM_VELOCITY_SIZE 6
int sim_spatial(void) { return 1; }
#else
#define SIM_POSE_SIZE 3
#define SIM_VELOCITY_SIZE 3
int sim_spatial(void) { return 0; }
#endif
int sim_pose_size(void) { return SIM_POSE_SIZE; }
int sim_velocity_size(void) { return SIM_VELOCITY_SIZE; }

/* Controller codes by name, SIM_CODE_<name>, from the robot's table. */
enum {
    SIM_CODE_none = 0,
#define SIM_CODE_ENTRY(code, name, NAME) SIM_CODE_##name = code,
    API(CONTROLLERS)(SIM_CODE_ENTRY)
};

/* Every controller input the loop can supply, under the spec's input name: the
 * measurement (q, dq, set each step) and the sim_config fields (b: friction).
 * A law whose inputs are all among these runs with no edit here; one with an
 * input missing here does not compile ("law_inputs has no member named ..."). */
typedef struct {
    const double *q, *dq;
    const double *q_d, *K_p, *K_d, *x_d, *R_d, *K, *D, *D_null, *b;
    double k_s, m_threshold, eps, lam;
} law_inputs;

static law_inputs inputs_of(const sim_config *c)
{
    law_inputs in = {NULL, NULL, c->q_d, c->K_p, c->K_d, c->x_d, c->R_d, c->K, c->D, c->D_null, c->friction,
                     c->k_s, c->m_threshold, c->eps, c->lam};
    return in;
}

/* The names of each code and its inputs, for Python to check against the manifest. */
#define SIM_INPUT_NAME(arg) " " #arg
#define SIM_NAME_ENTRY(code, name, NAME) [code] = #name,
#define SIM_INPUTS_ENTRY(code, name, NAME) [code] = "" ARGS(name)(SIM_INPUT_NAME),
static const char *const CONTROLLER_NAMES[API(CONTROLLER_COUNT)] = {[0] = "none", API(CONTROLLERS)(SIM_NAME_ENTRY)};
static const char *const CONTROLLER_INPUTS[API(CONTROLLER_COUNT)] = {[0] = "", API(CONTROLLERS)(SIM_INPUTS_ENTRY)};
int sim_controller_count(void) { return API(CONTROLLER_COUNT); }
const char *sim_controller_name(int code)
{
    return code >= 0 && code < API(CONTROLLER_COUNT) ? CONTROLLER_NAMES[code] : NULL;
}
const char *sim_controller_inputs(int code)
{
    /* Each entry starts with the space before its first name. */
    const char *s = code >= 0 && code < API(CONTROLLER_COUNT) ? CONTROLLER_INPUTS[code] : NULL;
    return s && *s == ' ' ? s + 1 : s;
}

/* The generated functions the loop calls, from one of the two builds: the
 * plant's, the observer's and every controller's _sc entry point. X-macros
 * X(fn); SIM_MODEL_FUNCTIONS(X) also expands X##_LAW(code, name, NAME) over
 * the controller table, so each X has a _LAW sibling. */
#define SIM_MODEL_FUNCTIONS(X) \
    X(fk_jacobian_sc) X(forward_dynamics_sc) X(observer_init_sc) X(observer_step_sc) API(CONTROLLERS)(X##_LAW)

#define SIM_DECLARE_FOLDED(fn) extern __typeof__(GEN(fn)) FOLDED(fn);
#define SIM_DECLARE_FOLDED_LAW(code, name, NAME) SIM_DECLARE_FOLDED(name##_sc)
SIM_MODEL_FUNCTIONS(SIM_DECLARE_FOLDED)

typedef struct {
#define SIM_POINTER(fn) __typeof__(GEN(fn)) *fn;
#define SIM_POINTER_LAW(code, name, NAME) SIM_POINTER(name##_sc)
    SIM_MODEL_FUNCTIONS(SIM_POINTER)
} model_build;

#define SIM_PARAM_ENTRY(fn) GEN(fn),
#define SIM_PARAM_ENTRY_LAW(code, name, NAME) SIM_PARAM_ENTRY(name##_sc)
#define SIM_FOLDED_ENTRY(fn) FOLDED(fn),
#define SIM_FOLDED_ENTRY_LAW(code, name, NAME) SIM_FOLDED_ENTRY(name##_sc)
static const model_build PARAM_BUILD = {SIM_MODEL_FUNCTIONS(SIM_PARAM_ENTRY)};
static const model_build FOLDED_BUILD = {SIM_MODEL_FUNCTIONS(SIM_FOLDED_ENTRY)};

/* Whether p holds exactly the robot file's values (those the folded build has compiled in). */
static int params_are_the_robot_files(const params_t *p)
{
    params_t d;
    GEN(params_default)(&d);
#define SIM_SAME_ARRAY(field, count, offset) \
    for (int i = 0; i < (count); ++i)        \
        if (p->field[i] != d.field[i]) return 0;
#define SIM_SAME_SCALAR(field, offset) \
    if (p->field != d.field) return 0;
    API(PARAM_ARRAYS)(SIM_SAME_ARRAY)
    API(PARAM_SCALARS)(SIM_SAME_SCALAR)
    return 1;
}

/* The state's joint trig comes from libm every SIM_TRIG_ANCHOR_STEPS steps;
 * in between it is shifted from the previous state's like a stage's
 * (stage_trig.h: <= 2^-53 absolute per shift), so its error stays below
 * (SIM_TRIG_ANCHOR_STEPS - 1) 2^-53 ~ 8e-16 absolute (measured after 7
 * shifts: 3 x 2^-53) and never accumulates further. Saves ~10 % of a step
 * (three libm sincos on 7 steps of 8). */
#define SIM_TRIG_ANCHOR_STEPS 8

/* sin and cos of the joint angles of one state. */
typedef struct {
    double s[N], c[N];
} joint_trig;

static void joint_trig_libm(const double *q, joint_trig *t)
{
    for (int i = 0; i < N; ++i) {
        t->s[i] = sin(q[i]);
        t->c[i] = cos(q[i]);
    }
}

void sim_stage_trig(long count, const double *sin_x, const double *cos_x, const double *x, const double *y,
                    double *sin_y, double *cos_y)
{
    for (long k = 0; k < count; ++k)
        stage_trig(1, sin_x + k, cos_x + k, x + k, y + k, sin_y + k, cos_y + k);
}

static int all_finite(const double *v, int n)
{
    for (int i = 0; i < n; ++i)
        if (!isfinite(v[i])) return 0;
    return 1;
}

/* The flat params array in the manifest's layout -> the generated struct. */
static void params_from_array(const double *a, params_t *p)
{
#define SIM_READ_ARRAY(field, count, offset) \
    for (int i = 0; i < (count); ++i) p->field[i] = a[(offset) + i];
#define SIM_READ_SCALAR(field, offset) p->field = a[offset];
    API(PARAM_ARRAYS)(SIM_READ_ARRAY)
    API(PARAM_SCALARS)(SIM_READ_SCALAR)
}

/* Zero for any law input: an input of the task tables' zero lists is set to it. */
static const double ZEROS[N * N > 36 ? N * N : 36];
static void zero_array(const double **v) { *v = ZEROS; }
static void zero_scalar(double *v) { *v = 0.0; }
#define SIM_ZERO_INPUT(in, arg) _Generic(&(in).arg, const double **: zero_array, double *: zero_scalar)(&(in).arg);

/* Whether a law input is missing: a NULL array (scalars are always given). */
static int array_absent(const double *const *v) { return *v == NULL; }
static int scalar_absent(const double *v) { (void)v; return 0; }
#define SIM_ABSENT(in, arg) _Generic(&(in).arg, const double **: array_absent, double *: scalar_absent)(&(in).arg)

/* What a stage needs that depends on its angles alone: their sines and
 * cosines and, with a wall, the penetration depth there and the normal's
 * row of the Jacobian, w = Jt^T n (so the TCP's normal speed is w . dq and
 * the contact torque J^T (f n) is f w). The angles of a stage are known one
 * forward-dynamics call before its velocities (see rk4_step), so all of this
 * is computed early, off the critical path; what is left for the velocities
 * is one dot product, one clamp and one scaled add. */
typedef struct {
    joint_trig t;
    double depth, spring;       /* penetration (m, <= 0 in free space), stiffness * depth (N) */
    double normal_jac[N];       /* w = Jt^T n (m/rad) */
} stage_angles;

static void angle_terms(const sim_config *c, const model_build *m, const params_t *p, const double *q,
                        stage_angles *a)
{
#ifdef SIM_SPATIAL
    /* No wall for a spatial arm (check_config refuses one): free space. */
    (void)c, (void)m, (void)p, (void)q;
    a->depth = a->spring = 0.0;
    for (int j = 0; j < N; ++j) a->normal_jac[j] = 0.0;
#else
    if (!c->wall_enabled) return;
    /* Pose and Jacobian in one call: J shares the pose's terms. */
    double pose[3], jac[3 * N];
    m->fk_jacobian_sc(a->t.s, a->t.c, q, p, pose, jac);
    a->depth = -((pose[0] - c->wall_point[0]) * c->wall_normal[0] + (pose[1] - c->wall_point[1]) * c->wall_normal[1]);
    a->spring = c->wall_stiffness * a->depth;
    for (int j = 0; j < N; ++j) a->normal_jac[j] = jac[j] * c->wall_normal[0] + jac[N + j] * c->wall_normal[1];
#endif
}

/* Wall contact: one-sided spring-damper on the penetration depth d along the
 * normal, f = k d - c v_n; the force only pushes (clamped at 0), so the wall
 * never pulls the TCP back in while it separates. Returns f (0 in free space). */
static double wall_normal_force(const sim_config *c, const stage_angles *a, const double *dq)
{
    if (a->depth <= 0.0) return 0.0;
    double v_n = 0.0; /* TCP velocity along the normal, w . dq (= n . tcp_velocity) */
    for (int j = 0; j < N; ++j) v_n += a->normal_jac[j] * dq[j];
    double f = a->spring - c->wall_damping * v_n;
    return f > 0.0 ? f : 0.0;
}

/* Torques of the plant besides the command: friction and J^T F of the wall.
 * Returns the penetration depth (0 in free space). */
static double plant_torques(const sim_config *c, const stage_angles *a, const double *dq, double friction[N],
                            double contact[N], double force[2])
{
    const double f = c->wall_enabled ? wall_normal_force(c, a, dq) : 0.0;
    for (int i = 0; i < N; ++i) {
        friction[i] = -c->joint_damping[i] * dq[i];
        contact[i] = f * (c->wall_enabled ? a->normal_jac[i] : 0.0);
    }
    force[0] = f * c->wall_normal[0];
    force[1] = f * c->wall_normal[1];
    return (c->wall_enabled && a->depth > 0.0) ? a->depth : 0.0;
}

/* x = [q, dq] with a = its angle terms; xdot = [dq, ddq] with tau held. The
 * same sums as plant_torques (tau + friction, then + contact), without its
 * zero-filled arrays: this runs four times a step. */
static void plant_rate(const sim_config *c, const model_build *m, const params_t *p, const double *x,
                       const stage_angles *a, const double *tau, double *xdot)
{
    const double *dq = x + N;
    double total[N];
    for (int i = 0; i < N; ++i) total[i] = tau[i] + -c->joint_damping[i] * dq[i];
    if (c->wall_enabled) {
        const double f = wall_normal_force(c, a, dq);
        for (int j = 0; j < N; ++j) total[j] += f * a->normal_jac[j];
    }
    m->forward_dynamics_sc(a->t.s, a->t.c, x, dq, total, p, xdot + N);
    memcpy(xdot, dq, sizeof(double) * N);
}

/* One classic RK4 step of x; ax (its angle terms) is updated with it, the
 * trig from libm when anchor is set, else shifted from the old angles.
 *
 * The angle part of each stage's rate is the previous stage's velocity
 * (k_s = [y_s,dq, ddq_s]), so a stage's angles, and the next state's, are
 * known one forward-dynamics call before that stage needs them. Their trig
 * and wall geometry (and the next state's) are computed there, ahead of the
 * call, and run while the processor waits on the call's dependency chain
 * instead of after it. The operations and operands are those of the
 * textbook order, so the result is bit for bit the same. */
static void rk4_step(const sim_config *c, const model_build *m, const params_t *p, double *x, stage_angles *ax,
                     const double *tau, int anchor)
{
    double k1[2 * N], k2[2 * N], k3[2 * N], k4[2 * N], y2[2 * N], y3[2 * N], y4[2 * N], q_next[N];
    stage_angles a2, a3, a4;
    const joint_trig *tx = &ax->t;
    const double h = c->dt;
    for (int i = 0; i < N; ++i) y2[i] = x[i] + 0.5 * h * x[N + i];
    stage_trig(N, tx->s, tx->c, x, y2, a2.t.s, a2.t.c);
    angle_terms(c, m, p, y2, &a2);
    plant_rate(c, m, p, x, ax, tau, k1);
    for (int i = 0; i < N; ++i) {
        y2[N + i] = x[N + i] + 0.5 * h * k1[N + i];
        y3[i] = x[i] + 0.5 * h * y2[N + i];
    }
    stage_trig(N, tx->s, tx->c, x, y3, a3.t.s, a3.t.c);
    angle_terms(c, m, p, y3, &a3);
    plant_rate(c, m, p, y2, &a2, tau, k2);
    for (int i = 0; i < N; ++i) {
        y3[N + i] = x[N + i] + 0.5 * h * k2[N + i];
        y4[i] = x[i] + h * y3[N + i];
    }
    stage_trig(N, tx->s, tx->c, x, y4, a4.t.s, a4.t.c);
    angle_terms(c, m, p, y4, &a4);
    plant_rate(c, m, p, y3, &a3, tau, k3);
    for (int i = 0; i < N; ++i) {
        y4[N + i] = x[N + i] + h * k3[N + i];
        q_next[i] = x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + y4[N + i]);  /* k4[i] = y4[N + i] */
    }
    if (anchor) {
        joint_trig_libm(q_next, &ax->t);
    } else {
        joint_trig t_next;
        stage_trig(N, tx->s, tx->c, x, q_next, t_next.s, t_next.c);
        ax->t = t_next;
    }
    angle_terms(c, m, p, q_next, ax);
    plant_rate(c, m, p, y4, &a4, tau, k4);
    for (int i = 0; i < N; ++i) {
        x[N + i] += h / 6.0 * (k1[N + i] + 2.0 * k2[N + i] + 2.0 * k3[N + i] + k4[N + i]);
        x[i] = q_next[i];
    }
}

/* One evaluation of the selected generated law at the measurement (in->q, in->dq), t = sin/cos of q:
 * each controller's _sc entry with its inputs, in the order of its row of the table. */
static void control(int controller, const model_build *m, const params_t *p, const joint_trig *t,
                    const law_inputs *in, double tau[N])
{
    const double *s = t->s, *co = t->c;
#define SIM_LAW_ARG(arg) in->arg,
#define SIM_LAW_CASE(code, name, NAME) \
    case code:                         \
        m->name##_sc(s, co, ARGS(name)(SIM_LAW_ARG) p, tau); \
        break;
    switch (controller) {
    API(CONTROLLERS)(SIM_LAW_CASE)
    default:
        for (int i = 0; i < N; ++i) tau[i] = 0.0;
        break;
    }
}

static int fail(char *message, size_t len, int status, const char *fmt, double t, const double *v)
{
    if (message && len) {
        if (v)
            snprintf(message, len, fmt, t, v[0], v[1], v[N - 1]);
        else
            snprintf(message, len, fmt, t);
    }
    return status;
}

/* The first input the selected law takes that the config leaves NULL (its spec name), or NULL. */
static const char *missing_input(const sim_config *c)
{
    law_inputs in = inputs_of(c);
    in.q = in.dq = ZEROS; /* the measurement, always there */
#define SIM_CHECK_ARG(arg) \
    if (SIM_ABSENT(in, arg)) return #arg;
#define SIM_CHECK_CASE(code, name, NAME) \
    case code:                           \
        ARGS(name)(SIM_CHECK_ARG)        \
        break;
    switch (c->controller) {
    API(CONTROLLERS)(SIM_CHECK_CASE)
    default:
        break;
    }
    return NULL;
}

static int check_config(const sim_config *c, const sim_record *r, char *message, size_t len)
{
    const char *missing = NULL, *input = NULL;
    if (!c->params) missing = "params";
    else if (!c->joint_damping) missing = "joint_damping";
    else if (!r->q || !r->dq || !r->q_meas || !r->dq_meas || !r->tau || !r->tau_hat) missing = "a state record array";
    if (missing) {
        if (message && len) snprintf(message, len, "config: %s not given", missing);
        return SIM_BAD_CONFIG;
    }
    if (!(c->dt > 0.0) || c->n_steps < 0 || c->controller < 0 || c->controller >= API(CONTROLLER_COUNT)) {
        if (message && len)
            snprintf(message, len, "config: dt must be > 0, n_steps >= 0, controller a code 0 .. %d of this robot",
                     API(CONTROLLER_COUNT) - 1);
        return SIM_BAD_CONFIG;
    }
#ifdef SIM_SPATIAL
    if (c->wall_enabled) {
        if (message && len) snprintf(message, len, "config: the wall is for planar arms only (this is a spatial arm)");
        return SIM_BAD_CONFIG;
    }
#endif
    if ((input = missing_input(c)) != NULL) {
        if (message && len)
            snprintf(message, len, "config: %s needs its input %s%s, not given", CONTROLLER_NAMES[c->controller],
                     input, strcmp(input, "b") == 0 ? " (the field friction)" : "");
        return SIM_BAD_CONFIG;
    }
    return SIM_OK;
}

int sim_run(const sim_config *c, const double *q0, const double *dq0, sim_record *r, long *rows, char *message,
            size_t message_len)
{
    params_t p;
    observer_t obs;
    double x[2 * N];
    stage_angles ax;            /* the state's angle terms */
    joint_trig tm;              /* sin/cos of the measurement's angles (with angle noise) */
    const model_build *m;
    law_inputs in = inputs_of(c);
    int status;

    if (rows) *rows = 0;
    if (message && message_len) message[0] = '\0';
    if ((status = check_config(c, r, message, message_len)) != SIM_OK) return status;
    params_from_array(c->params, &p);
    m = (!c->params_from_struct && params_are_the_robot_files(&p)) ? &FOLDED_BUILD : &PARAM_BUILD;
    memcpy(x, q0, sizeof(double) * N);
    memcpy(x + N, dq0, sizeof(double) * N);
    if (!all_finite(x, 2 * N))
        return fail(message, message_len, SIM_NONFINITE_INPUT, "t=%g s: q0 or dq0 is not finite", 0.0, NULL);
    joint_trig_libm(x, &ax.t);
    angle_terms(c, m, &p, x, &ax);

    for (long k = 0; k <= c->n_steps; ++k) {
        const double t = (double)k * c->dt;
        double *q = r->q + k * N, *dq = r->dq + k * N;
        double *qm = r->q_meas + k * N, *dqm = r->dq_meas + k * N;
        double *tau = r->tau + k * N;

        memcpy(q, x, sizeof(double) * N);
        memcpy(dq, x + N, sizeof(double) * N);
        for (int i = 0; i < N; ++i) {
            qm[i] = q[i] + (c->noise_q ? c->noise_q[k * N + i] : 0.0);
            dqm[i] = dq[i] + (c->noise_dq ? c->noise_dq[k * N + i] : 0.0);
        }
        if (!all_finite(qm, N) || !all_finite(dqm, N))
            return fail(message, message_len, SIM_NONFINITE_INPUT, "t=%g s: a noise sample is not finite", t, NULL);
        /* Without angle noise the measurement's angles are the state's. */
        const joint_trig *trig_m = &ax.t;
        if (c->noise_q) {
            joint_trig_libm(qm, &tm);
            trig_m = &tm;
        }

        /* The controller first: the step's integration waits on tau_k. */
        in.q = qm;
        in.dq = dqm;
        control(c->controller, m, &p, trig_m, &in, tau);
        if (!all_finite(tau, N))
            return fail(message, message_len, SIM_NONFINITE_TORQUE,
                        "t=%g s: controller returned a non-finite torque at q=[%g, %g, .., %g] "
                        "(singular configuration with lam = 0?)", t, qm);
        /* The observer, on the measurement at t_k and the torque held over
         * [t_k-1, t_k] (the convention of derive/observer.py: sigma then pairs
         * with p(q_k, dq_k)); at t_0 it starts at sigma = p(0), tau_hat = 0.
         * It does not use tau_k, so it is called after the controller: the
         * step's first forward dynamics waits on tau_k, not on the observer. */
        if (c->K_I) {
            if (k == 0)
                m->observer_init_sc(trig_m->s, trig_m->c, qm, dqm, &p, &obs);
            else
                m->observer_step_sc(trig_m->s, trig_m->c, qm, dqm, r->tau + (k - 1) * N, c->K_I, c->dt, &p, &obs);
            memcpy(r->tau_hat + k * N, obs.tau_hat, sizeof(double) * N);
        } else {
            memset(r->tau_hat + k * N, 0, sizeof(double) * N);
        }
        if (rows) *rows = k + 1;

        if (k == c->n_steps) break;
        rk4_step(c, m, &p, x, &ax, tau, (k + 1) % SIM_TRIG_ANCHOR_STEPS == 0);
        if (!all_finite(x, 2 * N))
            return fail(message, message_len, SIM_NONFINITE_STATE,
                        "t=%g s: the state became non-finite (integration diverged; reduce dt or stiffness)",
                        t + c->dt, NULL);
    }
    return SIM_OK;
}

int sim_outputs(const sim_config *c, long rows, sim_record *r)
{
    params_t p;
    if (!c->params || !c->joint_damping || !r->q || !r->dq || !r->q_meas || !r->dq_meas || !r->tau ||
        !r->tau_task || !r->tau_contact || !r->tau_friction || !r->pose || !r->tcp_velocity || !r->contact_force ||
        !r->penetration || !r->manipulability)
        return SIM_BAD_CONFIG;
    if (c->controller < 0 || c->controller >= API(CONTROLLER_COUNT) || missing_input(c)) return SIM_BAD_CONFIG;
#ifdef SIM_SPATIAL
    if (c->wall_enabled) return SIM_BAD_CONFIG;
#endif
    params_from_array(c->params, &p);
    /* The task part's inputs: the controller's, those of its zero list set to zero. */
    law_inputs task_in = inputs_of(c);
    /* read by no case when no controller has a task part (a module of python -m derive --functions) */
    (void)task_in, (void)zero_array, (void)zero_scalar;
#define SIM_ZERO_TASK_INPUT(arg) SIM_ZERO_INPUT(task_in, arg)
#define SIM_ZERO_CASE(controller, task) \
    case SIM_CODE_##controller:         \
        SIM_CAT3(SIM_NAME, CONTROLLER_TASK_ZERO, controller)(SIM_ZERO_TASK_INPUT) break;
    switch (c->controller) {
    API(CONTROLLER_TASKS)(SIM_ZERO_CASE)
    default:
        break;
    }
    for (long k = 0; k < rows; ++k) {
        const double *q = r->q + k * N, *dq = r->dq + k * N;
        double *task = r->tau_task + k * N;
        task_in.q = r->q_meas + k * N;
        task_in.dq = r->dq_meas + k * N;
        /* The plain entry point of the task function, called with its own inputs (those of the
         * controller of that name in the table). */
#define SIM_TASK_ARG(arg) task_in.arg,
#define SIM_TASK_CASE(controller, task_fn)                \
    case SIM_CODE_##controller:                           \
        GEN(task_fn)(ARGS(task_fn)(SIM_TASK_ARG) & p, task); \
        break;
        switch (c->controller) {
        API(CONTROLLER_TASKS)(SIM_TASK_CASE)
        default:
            memcpy(task, r->tau + k * N, sizeof(double) * N);
            break;
        }
        stage_angles aq;
        joint_trig_libm(q, &aq.t);
        angle_terms(c, &PARAM_BUILD, &p, q, &aq);
        r->penetration[k] = plant_torques(c, &aq, dq, r->tau_friction + k * N, r->tau_contact + k * N,
                                          r->contact_force + 2 * k);
#ifdef SIM_SPATIAL
        GEN(fk)(q, &p, r->pose + SIM_POSE_SIZE * k, r->pose + SIM_POSE_SIZE * k + 3);
#else
        GEN(fk)(q, &p, r->pose + SIM_POSE_SIZE * k);
#endif
        GEN(tcp_velocity)(q, dq, &p, r->tcp_velocity + SIM_VELOCITY_SIZE * k);
        GEN(manipulability)(q, &p, r->manipulability + 2 * k);
        /* The report's 3-link measure, where the spec generated it (sim/build.py passes
         * -DSIM_HAS_<fn> for every function of the manifest). */
#ifdef SIM_HAS_manipulability_report
        GEN(manipulability_report)(q, &p, r->manipulability + 2 * k + 1);
#else
        r->manipulability[2 * k + 1] = NAN;
#endif
    }
    return SIM_OK;
}
