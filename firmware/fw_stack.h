/* Stack high-water meter for the Cortex-M4 target (measured, callees included).
 *
 * fw_stack_paint() fills FW_STACK_PAINT_BYTES below the caller's stack
 * pointer with a pattern; after a call, fw_stack_used() finds the deepest
 * word that no longer holds it. Both are always inlined, so they work on the
 * caller's own stack pointer: the number is the depth the called function
 * and everything it calls (libm included) reached below the caller's frame.
 * Valid because nothing else runs in between (no interrupts are enabled).
 * On the host both are no-ops and the driver prints no stack lines.
 */
#ifndef FW_STACK_H
#define FW_STACK_H

#include <stdint.h>

#define FW_STACK_PAINT_BYTES 4096u
#define FW_STACK_PATTERN 0xC5A3E1F7u   /* odd, not a plausible float, pointer or count */

#if defined(__arm__)
#define FW_STACK_METER 1

static inline __attribute__((always_inline)) volatile uint32_t *fw_stack_pointer(void)
{
    uintptr_t sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    return (volatile uint32_t *)sp;
}

static inline __attribute__((always_inline)) void fw_stack_paint(void)
{
    volatile uint32_t *sp = fw_stack_pointer();
    uint32_t i;
    for (i = 1u; i <= FW_STACK_PAINT_BYTES / 4u; ++i) {
        sp[-(int32_t)i] = FW_STACK_PATTERN;
    }
}

/* Bytes used below the caller's stack pointer; FW_STACK_PAINT_BYTES means
 * the painted area was exhausted, i.e. at least that much. */
static inline __attribute__((always_inline)) uint32_t fw_stack_used(void)
{
    volatile uint32_t *sp = fw_stack_pointer();
    uint32_t i;
    for (i = FW_STACK_PAINT_BYTES / 4u; i >= 1u; --i) {
        if (sp[-(int32_t)i] != FW_STACK_PATTERN) {
            return 4u * i;
        }
    }
    return 0u;
}
#else
#define FW_STACK_METER 0
static inline void fw_stack_paint(void) {}
static inline uint32_t fw_stack_used(void) { return 0u; }
#endif

#endif
