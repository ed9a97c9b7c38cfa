/* Self-test firmware for the instruction-counting plugin: regions whose
 * instruction count is known from the instruction stream itself.
 *
 * Each region is one asm statement, so the compiler cannot place anything
 * inside it: "bl fw_region_begin", the body, "bl fw_region_end". The plugin
 * counts from the begin marker's first instruction (its "bx lr") up to the
 * end marker's first instruction, so a region counts 2 + (body instructions):
 * the marker's bx lr and the bl to the end marker.
 * The firmware prints "expect <count>" per region, in execution order;
 * tests/test_firmware.py checks the plugin's counts against them.
 * Built with -DFW_SELFTEST_FAULT it faults first instead (fault.elf).
 */
#include <stdio.h>

#include "fw_region.h"

#define NOP1 "nop\n"
#define NOP10 NOP1 NOP1 NOP1 NOP1 NOP1 NOP1 NOP1 NOP1 NOP1 NOP1
#define NOP100 NOP10 NOP10 NOP10 NOP10 NOP10 NOP10 NOP10 NOP10 NOP10 NOP10

#define CALLER_SAVED "r0", "r1", "r2", "r3", "r12", "lr", "cc", "memory"

#define REGION(body) \
    __asm__ volatile("bl fw_region_begin\n" body "bl fw_region_end\n" ::: CALLER_SAVED)

/* Loop body executed k times: "subs; bne" per iteration, after one "movw",
 * so 1 + 2k instructions; exercises a translation block that re-executes. */
#define LOOP_REGION(k) \
    __asm__ volatile("bl fw_region_begin\n"                               \
                     "movw r0, #" #k "\n"                                \
                     "1:\n"                                               \
                     "subs r0, r0, #1\n"                                  \
                     "bne 1b\n"                                           \
                     "bl fw_region_end\n" ::: CALLER_SAVED)

static int expect(unsigned long count)
{
    return printf("expect %lu\n", count) > 0;
}

int main(void)
{
    int ok = 1;
#ifdef FW_SELFTEST_FAULT
    /* Built as fault.elf: an undefined instruction, so the run must end in
     * startup.c's fault handler with FW_EXIT_FAULT, not hang or exit 0. */
    fflush(stdout);
    __asm__ volatile("udf #0");
#endif
    REGION("");
    ok &= expect(2ul);
    REGION(NOP1);
    ok &= expect(2ul + 1ul);
    REGION(NOP10);
    ok &= expect(2ul + 10ul);
    REGION(NOP100);
    ok &= expect(2ul + 100ul);
    LOOP_REGION(1);
    ok &= expect(2ul + 1ul + 2ul * 1ul);
    LOOP_REGION(7);
    ok &= expect(2ul + 1ul + 2ul * 7ul);
    LOOP_REGION(1000);
    ok &= expect(2ul + 1ul + 2ul * 1000ul);
    return ok ? 0 : 2;
}
