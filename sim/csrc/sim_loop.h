/* Closed-loop fixed-step simulation of a generated planar arm (hand-written).
 *
 * Every model term, control law and the observer come from the generated
 * code (docs/c_api.md); this file only adds the plant's own terms - joint
 * viscous friction and a wall contact force applied as J^T F - holds the
 * controller output over each step, adds the measurement noise passed in,
 * and integrates with classic RK4. One call runs the whole scenario.
 *
 * Compiled once per robot with -DSIM_ROBOT=<name> -DSIM_DOF=<NAME>_DOF
 * -DSIM_ROBOT_HEADER='"<name>.h"'; the interface below has no size in it,
 * so Python reads the joint count from sim_dof().
 */
#ifndef SIM_LOOP_H
#define SIM_LOOP_H

#include <stddef.h>

/* Controllers: the generated function each one calls per step. */
enum sim_controller {
    SIM_CTRL_NONE = 0,                 /* tau = 0 */
    SIM_CTRL_GRAVITY_COMPENSATION = 1, /* gravity_compensation */
    SIM_CTRL_JOINT_PD = 2,             /* joint_pd */
    SIM_CTRL_JOINT_PD_UNCOMPENSATED = 3, /* joint_pd_uncompensated */
    SIM_CTRL_CARTESIAN_IMPEDANCE = 4,  /* cartesian_impedance */
    SIM_CTRL_COMPLETE_CONTROL = 5,     /* complete_control (dynamically consistent N) */
    SIM_CTRL_COMPLETE_CONTROL_STATIC = 6, /* complete_control_static */
    SIM_CTRL_COMPLETE_CONTROL_REPORT = 7, /* complete_control_report (static N, m = l1 l2 |sin q2|) */
    SIM_CTRL_OPERATIONAL_SPACE = 8     /* operational_space_control (extension: TCP decoupled from the nullspace) */
};

/* Status codes of sim_run (message says more). */
enum sim_status {
    SIM_OK = 0,
    SIM_BAD_CONFIG = 1,        /* missing array, dt <= 0, ... */
    SIM_NONFINITE_TORQUE = 2,  /* controller returned NaN/Inf (e.g. lam = 0 at a singularity) */
    SIM_NONFINITE_STATE = 3,   /* the integration diverged */
    SIM_NONFINITE_INPUT = 4    /* q0, dq0 or a noise sample is NaN/Inf */
};

typedef struct {
    double dt;                 /* step (s); controller and observer run once per step */
    long n_steps;              /* the run covers t = 0 .. n_steps dt */
    const double *params;      /* length[n], mass[n], com[n], inertia[n], gravity */
    const double *joint_damping; /* n, N m s/rad: plant friction -D dq */
    int controller;            /* enum sim_controller */
    const double *q_d;         /* n       joint_pd* */
    const double *K_p, *K_d;   /* n*n     joint_pd* (row-major) */
    const double *x_d;         /* 2       Cartesian laws */
    const double *K, *D;       /* 4       Cartesian laws */
    const double *D_null;      /* n*n     complete_control* */
    double k_s, m_threshold, eps, lam; /* complete_control*; lam also operational_space_control */
    const double *friction;    /* n       operational_space_control: the joint friction b it compensates */
    const double *K_I;         /* n*n observer gain, or NULL for no observer */
    int wall_enabled;
    double wall_point[2], wall_normal[2]; /* free space: (x - point) . normal >= 0; unit normal */
    double wall_stiffness, wall_damping;  /* N/m, N s/m */
    const double *noise_q, *noise_dq;     /* (n_steps + 1) * n samples added to the measurement, or NULL */
    int params_from_struct;    /* 1: call the build that reads params even when they are the robot file's
                                  values (otherwise those runs use the folded build; tests compare the two) */
} sim_config;

/* Row k of every array is t_k = k dt; each has n_steps + 1 rows. sim_run
 * fills the first group; sim_outputs derives the second from it afterwards,
 * so the loop itself does only what a step needs. */
typedef struct {
    double *q, *dq;            /* n  true state */
    double *q_meas, *dq_meas;  /* n  what controller and observer see (state + noise) */
    double *tau;               /* n  commanded torque, held over [t_k, t_k+1) */
    double *tau_hat;           /* n  observer estimate at t_k: updated with the measurement at t_k and the
                                      torque of [t_k-1, t_k] (0 without observer) */
    /* derived by sim_outputs: */
    double *tau_task;          /* n  the law without its nullspace torque (complete_control*: cartesian_impedance;
                                      operational_space_control: D_null = 0); = tau otherwise */
    double *tau_contact;       /* n  J^T F of the wall at the true state */
    double *tau_friction;      /* n  -D dq */
    double *pose;              /* 3  x, y, phi of the TCP */
    double *tcp_velocity;      /* 3  J dq */
    double *contact_force;     /* 2  F of the wall */
    double *penetration;       /* 1  depth behind the wall (m), 0 in free space */
    double *manipulability;    /* 2  exact sqrt(det(Jt Jt^T)), report l1 l2 |sin q2| */
} sim_record;

int sim_dof(void);

/* Runs the scenario from (q0, dq0) and fills rec. Returns enum sim_status;
 * *rows gets the rows written (n_steps + 1 on success, fewer on failure, the
 * failing row excluded); message gets one line on failure. */
int sim_run(const sim_config *cfg, const double *q0, const double *dq0,
            sim_record *rec, long *rows, char *message, size_t message_len);

/* Fills the derived arrays of rows 0 .. rows-1 from the state arrays: the
 * impedance part of the torque, friction and contact torques, contact force
 * and depth, TCP pose and velocity, both manipulability measures. */
int sim_outputs(const sim_config *cfg, long rows, sim_record *rec);

/* The loop's stage trig (stage_trig.h), exported for its tests: for each k,
 * sin_y[k], cos_y[k] = sin, cos of y[k] from sin_x[k] = sin x[k] and
 * cos_x[k] = cos x[k] (Taylor shift for |y - x| <= 1/32, libm beyond). */
void sim_stage_trig(long count, const double *sin_x, const double *cos_x, const double *x, const double *y,
                    double *sin_y, double *cos_y);

#endif
