/* The recorded input sequence, one entry per controller step.
 *
 * Written by firmware/record_inputs.py from a host simulation; every value is
 * an exact float (so the target and the host reference see identical inputs).
 * Matrices are flat and row-major, as in docs/c_api.md.
 */
#ifndef FW_RECORDING_H
#define FW_RECORDING_H

#include "fw_recording_dof.h"   /* FW_RECORDING_DOF, written with the data */

#define FW_RN FW_RECORDING_DOF

struct fw_step {
    float q[FW_RN];             /* joint angles (rad) */
    float dq[FW_RN];            /* joint velocities (rad/s) */
    float tau[FW_RN];           /* torque the simulated plant received (N m) */
    float x_d[2];               /* TCP target (m) */
    float K[4];                 /* Cartesian stiffness (N/m) */
    float D[4];                 /* Cartesian damping (N s/m) */
    float D_null[FW_RN * FW_RN];/* nullspace damping (N m s/rad) */
    float k_s;                  /* singularity-avoidance gain */
    float m_threshold;          /* manipulability threshold (m^2) */
    float eps;                  /* regulariser of the avoidance and the gradient */
    float lam;                  /* damping of the Gram-matrix inverses (m) */
    float b[FW_RN];             /* joint friction operational_space_control compensates (N m s/rad) */
    float K_I[FW_RN * FW_RN];   /* observer gain (1/s) */
    float dt;                   /* observer step (s) */
};

extern const struct fw_step fw_recording[];
extern const unsigned fw_recording_steps;
extern const char fw_recording_source[];   /* where the sequence came from */

#endif
