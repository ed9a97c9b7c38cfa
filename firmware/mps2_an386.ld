/* Linker script for QEMU's mps2-an386 (Cortex-M4F on an MPS2 FPGA image).
 *
 * Memory map as QEMU 7.2 builds it (checked with `info mtree` on
 * qemu-system-arm -M mps2-an386; same as AN385):
 *   0x00000000 .. 0x003fffff  ZBT SSRAM1, 4 MiB  - the CPU fetches its vector
 *                                                  table from 0 at reset
 *   0x20000000 .. 0x203fffff  ZBT SSRAM2&3, 4 MiB - data, heap and stack
 *   0x21000000 .. 0x21ffffff  PSRAM, 16 MiB (unused)
 * SSRAM1 plays the part of flash: code, constants and the initial values of
 * .data live there, and the reset handler copies .data into SSRAM2&3, as it
 * would on a part with real flash.
 */
OUTPUT_FORMAT("elf32-littlearm")
OUTPUT_ARCH(arm)
ENTRY(fw_reset_handler)

MEMORY
{
    CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
    RAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

/* The stack gets a fixed region at the top of RAM so its high-water mark
 * can be measured by painting it (firmware/stack_meter.c). */
FW_STACK_SIZE = 32K;

SECTIONS
{
    .text :
    {
        KEEP(*(.vectors))
        *(.text .text.*)
        *(.rodata .rodata.*)
        . = ALIGN(4);
    } > CODE

    /* Unwind tables newlib's objects carry; kept so the link is complete. */
    .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > CODE
    .ARM.exidx :
    {
        __exidx_start = .;
        *(.ARM.exidx* .gnu.linkonce.armexidx.*)
        __exidx_end = .;
    } > CODE

    .init_array :
    {
        PROVIDE_HIDDEN(__init_array_start = .);
        KEEP(*(SORT(.init_array.*)))
        KEEP(*(.init_array))
        PROVIDE_HIDDEN(__init_array_end = .);
    } > CODE

    .data : ALIGN(4)
    {
        __data_start = .;
        *(.data .data.*)
        . = ALIGN(4);
        __data_end = .;
    } > RAM AT > CODE
    __data_load = LOADADDR(.data);

    .bss (NOLOAD) : ALIGN(4)
    {
        __bss_start = .;
        *(.bss .bss.*)
        *(COMMON)
        . = ALIGN(4);
        __bss_end = .;
    } > RAM

    /* newlib's _sbrk grows the heap upwards from `end`. */
    . = ALIGN(8);
    end = .;
    PROVIDE(_end = .);

    __stack_top = ORIGIN(RAM) + LENGTH(RAM);
    __stack_limit = __stack_top - FW_STACK_SIZE;
    ASSERT(end + 64K <= __stack_limit, "mps2_an386.ld: less than 64 KiB of heap left below the stack")
}
