/* The one place that names the generated robot module, so the driver reads
 * FW(mass_matrix) for arm3_mass_matrix. Another robot: change these lines. */
#ifndef FW_MODEL_H
#define FW_MODEL_H

#include "arm3.h"

typedef arm3_real fw_real;
typedef arm3_params fw_params;
typedef arm3_observer_state fw_observer_state;
#define FW_DOF ARM3_DOF
#define FW_ROBOT_NAME "arm3"
#define FW(fn) arm3_##fn

/* sin and cos in the working precision (the *_sc entry points take them). */
#define FW_PASTE_(a, b) a##b
#define FW_PASTE(a, b) FW_PASTE_(a, b)
#define FW_REAL_IS_float 1
#if FW_PASTE(FW_REAL_IS_, ARM3_REAL)
#define FW_SIN sinf
#define FW_COS cosf
#else
#define FW_SIN sin
#define FW_COS cos
#endif

#ifdef ARM3_FOLD_PARAMS
#define FW_FOLD_PARAMS 1
#else
#define FW_FOLD_PARAMS 0
#endif

#endif
