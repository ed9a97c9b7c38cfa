"""The firmware target: the generated C built for a Cortex-M4F (QEMU mps2-an386).

C side: startup.c, mps2_an386.ld, main.c (the step driver), fw_region.c (the
markers of measured regions), plugin/ (the instruction-counting TCG plugin).
Python side, one concept per module, data flowing one way:
    record_inputs  trajectory.csv + scenario -> recorded input sequence
    qemu_run       run an ELF under qemu-system-arm, collect output and counts
    outputs        parse the driver's output lines
    linkmap        read ld map files (sizes by object, library address ranges)
    rounding_bound rigorous float rounding-error bound per output
    compare        firmware (float) vs host (double) within that bound
    figures        size, stack and instruction-count figures
    check          the whole `make firmware` check
"""
