/* Marker functions of measured regions (see fw_region.h). They must stay
 * two distinct, out-of-line functions: noipa keeps GCC from inlining them,
 * cloning them or folding the two identical bodies into one address (ICF),
 * and the asm statement keeps each call from being optimised away. */
#include "fw_region.h"

__attribute__((noinline, noipa)) void fw_region_begin(void)
{
    __asm__ volatile("" ::: "memory");
}

__attribute__((noinline, noipa)) void fw_region_end(void)
{
    __asm__ volatile("" ::: "memory");
}
