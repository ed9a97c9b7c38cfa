/* The generated robot module as the driver sees it. Which module, its C
 * names and the recording's layout come from fw_manifest.h, which
 * firmware/record_inputs.py renders from the robot's manifest into the build
 * folder: the driver names no robot. */
#ifndef FW_MODEL_H
#define FW_MODEL_H

#include "fw_manifest.h"

/* sin and cos in the working precision (the *_sc entry points take them). */
#define FW_PASTE_(a, b) a##b
#define FW_PASTE(a, b) FW_PASTE_(a, b)
#define FW_REAL_IS_float 1
#if FW_PASTE(FW_REAL_IS_, FW_MODEL_REAL)
#define FW_SIN sinf
#define FW_COS cosf
#else
#define FW_SIN sin
#define FW_COS cos
#endif

#endif
