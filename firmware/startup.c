/* Reset and exception entry for QEMU mps2-an386 (Cortex-M4F), bare metal.
 *
 * Linked with -nostartfiles: this file replaces newlib's rdimon-crt0, whose
 * stack set-up trusts the debugger's SYS_HEAPINFO answer. Order at reset:
 * enable the FPU (before any instruction that might touch s0-s31), copy .data,
 * clear .bss, open the semihosting stdio handles, run main, exit(status) -
 * newlib's exit ends in a semihosting SYS_EXIT, whose status QEMU returns.
 */
#include <stdint.h>
#include <stdlib.h>

#include "fw_exit_codes.h"

extern uint32_t __data_load[], __data_start[], __data_end[];
extern uint32_t __bss_start[], __bss_end[];
extern uint32_t __stack_top[];

int main(void);
void initialise_monitor_handles(void);   /* librdimon: semihosting stdin/out/err */

void fw_reset_handler(void);
void fw_c_start(void);
static void fw_fault_handler(void);
static void fw_unexpected_irq(void);

typedef void (*fw_handler)(void);

/* ARMv7-M vector table: initial SP, 15 system exceptions, then the 32
 * external interrupts QEMU's AN385/AN386 NVIC has. */
struct fw_vector_table {
    uint32_t *initial_sp;
    fw_handler system[15];
    fw_handler irq[32];
};

__attribute__((section(".vectors"), used))
static const struct fw_vector_table fw_vectors = {
    __stack_top,
    {
        fw_reset_handler,   /* Reset */
        fw_fault_handler,   /* NMI */
        fw_fault_handler,   /* HardFault */
        fw_fault_handler,   /* MemManage */
        fw_fault_handler,   /* BusFault */
        fw_fault_handler,   /* UsageFault (also: FPU used while disabled) */
        0, 0, 0, 0,         /* reserved */
        fw_unexpected_irq,  /* SVCall */
        fw_unexpected_irq,  /* DebugMonitor */
        0,                  /* reserved */
        fw_unexpected_irq,  /* PendSV */
        fw_unexpected_irq,  /* SysTick */
    },
    {
        fw_unexpected_irq, fw_unexpected_irq, fw_unexpected_irq, fw_unexpected_irq,
        fw_unexpected_irq, fw_unexpected_irq, fw_unexpected_irq, fw_unexpected_irq,
        fw_unexpected_irq, fw_unexpected_irq, fw_unexpected_irq, fw_unexpected_irq,
        fw_unexpected_irq, fw_unexpected_irq, fw_unexpected_irq, fw_unexpected_irq,
        fw_unexpected_irq, fw_unexpected_irq, fw_unexpected_irq, fw_unexpected_irq,
        fw_unexpected_irq, fw_unexpected_irq, fw_unexpected_irq, fw_unexpected_irq,
        fw_unexpected_irq, fw_unexpected_irq, fw_unexpected_irq, fw_unexpected_irq,
        fw_unexpected_irq, fw_unexpected_irq, fw_unexpected_irq, fw_unexpected_irq,
    },
};

/* Written in assembly so that nothing the compiler schedules can run before
 * CPACR grants CP10/CP11 (the FPU) full access; a float instruction before
 * that is a UsageFault (NOCP). The DSB/ISB make the new CPACR value visible
 * to the next instruction, as the ARMv7-M ARM requires. */
__attribute__((naked, noreturn)) void fw_reset_handler(void)
{
    __asm__ volatile(
        "ldr r0, =0xE000ED88\n"      /* CPACR */
        "ldr r1, [r0]\n"
        "orr r1, r1, #(0xF << 20)\n" /* CP10, CP11: full access */
        "str r1, [r0]\n"
        "dsb\n"
        "isb\n"
        "b fw_c_start\n"
        ".ltorg\n");
}

void fw_c_start(void)
{
    const uint32_t *src = __data_load;
    uint32_t *dst;
    for (dst = __data_start; dst < __data_end; ++dst, ++src) {
        *dst = *src;
    }
    for (dst = __bss_start; dst < __bss_end; ++dst) {
        *dst = 0u;
    }
    initialise_monitor_handles();
    exit(main());
}

/* Raw semihosting (ARM DUI 0471): r0 = operation, r1 = argument, BKPT 0xAB
 * in Thumb state. Used only where stdio may be broken (fault handlers). */
static void fw_semihost_write0(const char *text)
{
    register uint32_t op __asm__("r0") = 0x04u;   /* SYS_WRITE0 */
    register const char *arg __asm__("r1") = text;
    __asm__ volatile("bkpt 0xab" : "+r"(op) : "r"(arg) : "memory");
}

static void fw_fault_handler(void)
{
    fw_semihost_write0("firmware: fault exception (HardFault/MemManage/BusFault/UsageFault/NMI)\n");
    _Exit(FW_EXIT_FAULT);
}

static void fw_unexpected_irq(void)
{
    fw_semihost_write0("firmware: unexpected interrupt or system exception\n");
    _Exit(FW_EXIT_FAULT);
}
