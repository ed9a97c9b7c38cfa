/* Closed-loop fixed-step simulation of a generated arm, planar or spatial (hand-written).
 *
 * Every model term, control law and the observer come from the generated
 * code (docs/c_api.md); this file only adds the plant's own terms - joint
 * viscous friction and a wall contact force applied as J^T F - holds the
 * controller output over each step, adds the measurement noise passed in,
 * and integrates with classic RK4. One call runs the whole scenario.
 *
 * Compiled once per robot by sim/build.py with -DSIM_ROBOT=<name>
 * -DSIM_NAME=<NAME> -DSIM_ROBOT_HEADER='"<name>.h"'
 * -DSIM_API_HEADER='"<name>_api.h"': the controllers, their inputs and the
 * parameter layout come from the robot's generated X-macro tables. The
 * interface below has no size and no controller code in it, so Python reads
 * the joint count from sim_dof() and the codes from api/<name>.json (the
 * same table; sim_controller_name/_inputs expose the loop's view of it).
 *
 * A spatial arm (a URDF chain; sim/build.py adds -DSIM_SPATIAL) has a 3-D
 * task: x_d is the tool position (3), R_d its orientation (3 x 3), K and D
 * are 6 x 6 on [position; orientation], the pose record is position and R
 * (12) and the TCP velocity [v; omega] (6); the wall is planar-only.
 */
#ifndef SIM_LOOP_H
#define SIM_LOOP_H

#include <stddef.h>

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
    const double *params;      /* sim_param_count() values in the layout of api/<robot>.json "params" */
    const double *joint_damping; /* n, N m s/rad: plant friction -D dq */
    int controller;            /* code of the robot's controller table (0: none, tau = 0) */
    /* The controllers' inputs, each read by the law whose spec input has this
     * name (friction: the input b); sim_run refuses a NULL one the selected law takes. */
    const double *q_d;         /* n       joint target */
    const double *K_p, *K_d;   /* n*n     joint gains (row-major) */
    const double *x_d;         /* 2       TCP target (spatial: 3, the tool position) */
    const double *R_d;         /* 9       spatial arms: the tool's target orientation, row-major (planar: unused) */
    const double *K, *D;       /* 4       Cartesian gains (spatial: 36, 6 x 6 on [position; orientation]) */
    const double *D_null;      /* n*n     nullspace damping */
    double k_s, m_threshold, eps, lam; /* singularity avoidance, regularisers */
    const double *friction;    /* n       b: the joint friction a law compensates */
    const double *K_I;         /* n*n observer gain, or NULL for no observer */
    int wall_enabled;          /* planar arms only: a spatial build refuses it (SIM_BAD_CONFIG) */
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
    double *tau_task;          /* n  the law's task part (the manifest's controller "task": e.g. complete_control*:
                                      cartesian_impedance; operational_space_control: D_null = 0); = tau otherwise */
    double *tau_contact;       /* n  J^T F of the wall at the true state */
    double *tau_friction;      /* n  -D dq */
    double *pose;              /* sim_pose_size(): x, y, phi of the TCP (spatial: 12, position then R row-major) */
    double *tcp_velocity;      /* sim_velocity_size(): J dq (planar 3; spatial 6, [v; omega] in the base frame) */
    double *contact_force;     /* 2  F of the wall */
    double *penetration;       /* 1  depth behind the wall (m), 0 in free space */
    double *manipulability;    /* 2  exact sqrt(det(Jt Jt^T)), report l1 l2 |sin q2| (NaN where not generated) */
} sim_record;

int sim_dof(void);
int sim_param_count(void);      /* length of sim_config.params */
int sim_spatial(void);          /* 1: built for a spatial arm (SIM_SPATIAL), 0: planar */
int sim_pose_size(void);        /* columns of sim_record.pose: 3 planar, 12 spatial */
int sim_velocity_size(void);    /* columns of sim_record.tcp_velocity: 3 planar, 6 spatial */

/* The controller table the loop was compiled with: codes 0 .. count - 1; the
 * name of a code and its inputs in call order, space-separated ("" for none;
 * NULL beyond the table). */
int sim_controller_count(void);
const char *sim_controller_name(int code);
const char *sim_controller_inputs(int code);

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
