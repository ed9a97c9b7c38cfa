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

#ifdef ARM3_FOLD_PARAMS
#define FW_FOLD_PARAMS 1
#else
#define FW_FOLD_PARAMS 0
#endif

#endif
