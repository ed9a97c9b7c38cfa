/* The recorded input sequence, one entry per controller step.
 *
 * Written by firmware/record_inputs.py from a host simulation; every value is
 * an exact float (so the target and the host reference see identical inputs).
 * Matrices are flat and row-major, as in docs/c_api.md. The members are the
 * manifest's input names the run gives values for (fw_manifest.h).
 */
#ifndef FW_RECORDING_H
#define FW_RECORDING_H

#include "fw_manifest.h"

#define FW_STEP_ARRAY_(name, count) float name[count];
#define FW_STEP_SCALAR_(name) float name;
struct fw_step {
    FW_RECORDED_FIELDS(FW_STEP_ARRAY_, FW_STEP_SCALAR_)
};

extern const struct fw_step fw_recording[];
extern const unsigned fw_recording_steps;
extern const char fw_recording_source[];   /* where the sequence came from */

#endif
