/* Closed-loop fixed-step RK4 simulation over a generated arm model; see sim_loop.h.
 *
 * The loop calls the generated *_sc entry points, which take the joint sines
 * and cosines as inputs: libm computes them at the state every
 * SIM_TRIG_ANCHOR_STEPS steps (and at the measurement every step when noise
 * is added); the RK4 stages and the steps in between shift them to their
 * angles (stage_trig.h).
 *
 * The library holds two builds of the generated file (mk/sim.mk): parameters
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

#define SIM_CAT2(a, b) a##_##b
#define SIM_CAT(a, b) SIM_CAT2(a, b)
#define GEN(fn) SIM_CAT(SIM_ROBOT, fn) /* GEN(fk) -> arm3_fk */
#define FOLDED(fn) SIM_CAT(GEN(fn), folded) /* FOLDED(fk_sc) -> arm3_fk_sc_folded */

#define N SIM_DOF
typedef GEN(real) real_t;
typedef GEN(params) params_t;
typedef GEN(observer_state) observer_t;

/* The record and config are double; the generated code must be too. */
_Static_assert(sizeof(real_t) == sizeof(double), "build the generated code with double precision");

int sim_dof(void) { return N; }

/* The report's 3-link laws (complete_control_report, manipulability_report)
 * are generated for 3-link arms only; mk/sim.mk sets SIM_REPORT_LAWS from the
 * header, and without them that controller is refused and the report's
 * manipulability column is NaN. */
#ifndef SIM_REPORT_LAWS
#define SIM_REPORT_LAWS 1
#endif
#if SIM_REPORT_LAWS
#define SIM_REPORT_FUNCTIONS(X) X(complete_control_report_sc)
#else
#define SIM_REPORT_FUNCTIONS(X)
#endif

/* The generated functions the loop calls, from one of the two builds. */
#define SIM_MODEL_FUNCTIONS(X)                                                                       \
    X(fk_jacobian_sc) X(forward_dynamics_sc) X(gravity_compensation_sc) X(joint_pd_sc)              \
    X(joint_pd_uncompensated_sc) X(cartesian_impedance_sc) X(complete_control_sc)                   \
    X(complete_control_static_sc) X(operational_space_control_sc) X(observer_init_sc)               \
    X(observer_step_sc) SIM_REPORT_FUNCTIONS(X)

#define SIM_DECLARE_FOLDED(fn) extern __typeof__(GEN(fn)) FOLDED(fn);
SIM_MODEL_FUNCTIONS(SIM_DECLARE_FOLDED)

typedef struct {
#define SIM_POINTER(fn) __typeof__(GEN(fn)) *fn;
    SIM_MODEL_FUNCTIONS(SIM_POINTER)
} model_build;

#define SIM_PARAM_ENTRY(fn) GEN(fn),
#define SIM_FOLDED_ENTRY(fn) FOLDED(fn),
static const model_build PARAM_BUILD = {SIM_MODEL_FUNCTIONS(SIM_PARAM_ENTRY)};
static const model_build FOLDED_BUILD = {SIM_MODEL_FUNCTIONS(SIM_FOLDED_ENTRY)};

/* Whether p holds exactly the robot file's values (those the folded build has compiled in). */
static int params_are_the_robot_files(const params_t *p)
{
    params_t d;
    GEN(params_default)(&d);
    for (int i = 0; i < N; ++i)
        if (p->length[i] != d.length[i] || p->mass[i] != d.mass[i] || p->com[i] != d.com[i] ||
            p->inertia[i] != d.inertia[i])
            return 0;
    return p->gravity == d.gravity;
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

static void params_from_array(const double *a, params_t *p)
{
    for (int i = 0; i < N; ++i) {
        p->length[i] = a[i];
        p->mass[i] = a[N + i];
        p->com[i] = a[2 * N + i];
        p->inertia[i] = a[3 * N + i];
    }
    p->gravity = a[4 * N];
}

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
    if (!c->wall_enabled) return;
    /* Pose and Jacobian in one call: J shares the pose's terms. */
    double pose[3], jac[3 * N];
    m->fk_jacobian_sc(a->t.s, a->t.c, q, p, pose, jac);
    a->depth = -((pose[0] - c->wall_point[0]) * c->wall_normal[0] + (pose[1] - c->wall_point[1]) * c->wall_normal[1]);
    a->spring = c->wall_stiffness * a->depth;
    for (int j = 0; j < N; ++j) a->normal_jac[j] = jac[j] * c->wall_normal[0] + jac[N + j] * c->wall_normal[1];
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

/* One evaluation of the selected generated law at the measurement (q, dq), t = sin/cos of q. */
static void control(const sim_config *c, const model_build *m, const params_t *p, const joint_trig *t,
                    const double *q, const double *dq, double tau[N])
{
    const double *s = t->s, *co = t->c;
    switch (c->controller) {
    case SIM_CTRL_GRAVITY_COMPENSATION:
        m->gravity_compensation_sc(s, co, q, p, tau);
        break;
    case SIM_CTRL_JOINT_PD:
        m->joint_pd_sc(s, co, q, dq, c->q_d, c->K_p, c->K_d, p, tau);
        break;
    case SIM_CTRL_JOINT_PD_UNCOMPENSATED:
        m->joint_pd_uncompensated_sc(s, co, q, dq, c->q_d, c->K_p, c->K_d, p, tau);
        break;
    case SIM_CTRL_CARTESIAN_IMPEDANCE:
        m->cartesian_impedance_sc(s, co, q, dq, c->x_d, c->K, c->D, p, tau);
        break;
    case SIM_CTRL_COMPLETE_CONTROL:
        m->complete_control_sc(s, co, q, dq, c->x_d, c->K, c->D, c->D_null, c->k_s, c->m_threshold, c->eps,
                                 c->lam, p, tau);
        break;
    case SIM_CTRL_COMPLETE_CONTROL_STATIC:
        m->complete_control_static_sc(s, co, q, dq, c->x_d, c->K, c->D, c->D_null, c->k_s, c->m_threshold, c->eps,
                                        c->lam, p, tau);
        break;
#if SIM_REPORT_LAWS
    case SIM_CTRL_COMPLETE_CONTROL_REPORT:
        m->complete_control_report_sc(s, co, q, dq, c->x_d, c->K, c->D, c->D_null, c->k_s, c->m_threshold, c->eps,
                                        c->lam, p, tau);
        break;
#endif
    case SIM_CTRL_OPERATIONAL_SPACE:
        m->operational_space_control_sc(s, co, q, dq, c->x_d, c->K, c->D, c->friction, c->D_null, c->lam, p, tau);
        break;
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

static int check_config(const sim_config *c, const sim_record *r, char *message, size_t len)
{
    const char *missing = NULL;
    if (!c->params) missing = "params";
    else if (!c->joint_damping) missing = "joint_damping";
    else if ((c->controller == SIM_CTRL_JOINT_PD || c->controller == SIM_CTRL_JOINT_PD_UNCOMPENSATED) &&
             (!c->q_d || !c->K_p || !c->K_d)) missing = "q_d, K_p or K_d";
    else if (c->controller >= SIM_CTRL_CARTESIAN_IMPEDANCE && (!c->x_d || !c->K || !c->D)) missing = "x_d, K or D";
    else if (c->controller >= SIM_CTRL_COMPLETE_CONTROL && !c->D_null) missing = "D_null";
    else if (c->controller == SIM_CTRL_OPERATIONAL_SPACE && !c->friction) missing = "friction";
    else if (!r->q || !r->dq || !r->q_meas || !r->dq_meas || !r->tau || !r->tau_hat) missing = "a state record array";
    if (missing) {
        if (message && len) snprintf(message, len, "config: %s not given", missing);
        return SIM_BAD_CONFIG;
    }
    if (!(c->dt > 0.0) || c->n_steps < 0 || c->controller < SIM_CTRL_NONE ||
        c->controller > SIM_CTRL_OPERATIONAL_SPACE) {
        if (message && len) snprintf(message, len, "config: dt must be > 0, n_steps >= 0, controller known");
        return SIM_BAD_CONFIG;
    }
    if (!SIM_REPORT_LAWS && c->controller == SIM_CTRL_COMPLETE_CONTROL_REPORT) {
        if (message && len)
            snprintf(message, len, "config: complete_control_report is the report's 3-link law; this %d-link "
                     "robot has none (use complete_control)", N);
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
        control(c, m, &p, trig_m, qm, dqm, tau);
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
    params_from_array(c->params, &p);
    for (long k = 0; k < rows; ++k) {
        const double *q = r->q + k * N, *dq = r->dq + k * N;
        double *task = r->tau_task + k * N;
        if (c->controller == SIM_CTRL_OPERATIONAL_SPACE) {
            static const double no_damping[N * N];
            GEN(operational_space_control)(r->q_meas + k * N, r->dq_meas + k * N, c->x_d, c->K, c->D, c->friction,
                                           no_damping, c->lam, &p, task);
        } else if (c->controller >= SIM_CTRL_COMPLETE_CONTROL) /* every complete_control* law */
            GEN(cartesian_impedance)(r->q_meas + k * N, r->dq_meas + k * N, c->x_d, c->K, c->D, &p, task);
        else
            memcpy(task, r->tau + k * N, sizeof(double) * N);
        stage_angles aq;
        joint_trig_libm(q, &aq.t);
        angle_terms(c, &PARAM_BUILD, &p, q, &aq);
        r->penetration[k] = plant_torques(c, &aq, dq, r->tau_friction + k * N, r->tau_contact + k * N,
                                          r->contact_force + 2 * k);
        GEN(fk)(q, &p, r->pose + 3 * k);
        GEN(tcp_velocity)(q, dq, &p, r->tcp_velocity + 3 * k);
        GEN(manipulability)(q, &p, r->manipulability + 2 * k);
#if SIM_REPORT_LAWS
        GEN(manipulability_report)(q, &p, r->manipulability + 2 * k + 1);
#else
        r->manipulability[2 * k + 1] = NAN;
#endif
    }
    return SIM_OK;
}
