/* SPDX-License-Identifier: GPL-2.0-or-later
 *
 * QEMU TCG plugin: exact count of guest instructions executed between two
 * marker functions of the firmware (fw_region_begin / fw_region_end).
 *
 *   qemu-system-arm ... -plugin libinsn_count.so,begin=0xADDR,end=0xADDR,out=FILE[,ranges=FILE]
 *
 * begin/end are the marker functions' first-instruction addresses (symbol
 * value with the Thumb bit cleared). The optional ranges file holds lines
 * "LO HI" (hex, HI exclusive), e.g. the runtime library's functions; the
 * instructions executed inside them are counted separately as well. Every executed instruction adds 1 to a
 * counter through an inline TCG op; the first instruction of each marker also
 * gets a callback that snapshots the counter. Within one instruction QEMU runs
 * the callback and the inline add in a fixed order, the same for both
 * markers, so end - begin is exactly the number of instructions from the
 * begin marker's first instruction up to the end marker's first instruction.
 * The firmware measures an empty region once to report that fixed overhead.
 *
 * Output (one line each): "region <count> <count in ranges>" per begin/end
 * pair in execution order, "error <what>" for a pairing error, and at exit
 * "total <count>".
 */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "qemu_plugin_api.h"

QEMU_PLUGIN_EXPORT int qemu_plugin_version = QEMU_PLUGIN_VERSION;

enum marker { MARK_BEGIN = 1, MARK_END = 2 };

#define MAX_RANGES 256

static uint64_t executed;          /* every guest instruction, via inline add */
static uint64_t executed_in_ranges;
static uint64_t region_start, region_start_in_ranges;
static uint64_t range_lo[MAX_RANGES], range_hi[MAX_RANGES];
static int n_ranges;
static int region_open;
static uint64_t begin_addr, end_addr;
static FILE *out;

static void on_marker(unsigned int vcpu_index, void *userdata)
{
    (void)vcpu_index;
    if ((enum marker)(uintptr_t)userdata == MARK_BEGIN) {
        if (region_open) {
            fputs("error begin marker reached inside an open region\n", out);
        }
        region_open = 1;
        region_start = executed;
        region_start_in_ranges = executed_in_ranges;
    } else if (!region_open) {
        fputs("error end marker reached without a begin marker\n", out);
    } else {
        region_open = 0;
        fprintf(out, "region %" PRIu64 " %" PRIu64 "\n", executed - region_start,
                executed_in_ranges - region_start_in_ranges);
    }
}

static int in_ranges(uint64_t pc)
{
    int i;
    for (i = 0; i < n_ranges; ++i) {
        if (pc >= range_lo[i] && pc < range_hi[i]) {
            return 1;
        }
    }
    return 0;
}

static void on_translate(qemu_plugin_id_t id, struct qemu_plugin_tb *tb)
{
    size_t i, n = qemu_plugin_tb_n_insns(tb);
    (void)id;
    for (i = 0; i < n; ++i) {
        struct qemu_plugin_insn *insn = qemu_plugin_tb_get_insn(tb, i);
        uint64_t pc = qemu_plugin_insn_vaddr(insn);
        qemu_plugin_register_vcpu_insn_exec_inline(insn, QEMU_PLUGIN_INLINE_ADD_U64, &executed, 1);
        if (in_ranges(pc)) {
            qemu_plugin_register_vcpu_insn_exec_inline(insn, QEMU_PLUGIN_INLINE_ADD_U64,
                                                       &executed_in_ranges, 1);
        }
        if (pc == begin_addr || pc == end_addr) {
            enum marker kind = pc == begin_addr ? MARK_BEGIN : MARK_END;
            qemu_plugin_register_vcpu_insn_exec_cb(insn, on_marker, QEMU_PLUGIN_CB_NO_REGS,
                                                   (void *)(uintptr_t)kind);
        }
    }
}

static void on_plugin_exit(qemu_plugin_id_t id, void *userdata)
{
    (void)id;
    (void)userdata;
    if (region_open) {
        fputs("error run ended inside an open region\n", out);
    }
    fprintf(out, "total %" PRIu64 "\n", executed);
    fclose(out);
    out = NULL;
}

static int parse_address(const char *text, uint64_t *value)
{
    char *stop;
    unsigned long long v = strtoull(text, &stop, 0);
    if (*text == '\0' || *stop != '\0') {
        return 0;
    }
    *value = (uint64_t)v;
    return 1;
}

static int read_ranges(const char *path)
{
    FILE *f = fopen(path, "r");
    unsigned long long lo, hi;
    int got;
    if (f == NULL) {
        return 0;
    }
    while ((got = fscanf(f, "%llx %llx", &lo, &hi)) == 2) {
        if (n_ranges == MAX_RANGES || hi <= lo) {
            fclose(f);
            return 0;
        }
        range_lo[n_ranges] = (uint64_t)lo;
        range_hi[n_ranges] = (uint64_t)hi;
        ++n_ranges;
    }
    fclose(f);
    return got == EOF;
}

static int fail(const char *message)
{
    qemu_plugin_outs("insn_count: ");
    qemu_plugin_outs(message);
    qemu_plugin_outs("\n");
    fprintf(stderr, "insn_count: %s\n", message);
    return 1;
}

QEMU_PLUGIN_EXPORT int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t *info,
                                           int argc, char **argv)
{
    const char *out_path = NULL, *ranges_path = NULL;
    int have_begin = 0, have_end = 0, i;
    (void)info;
    for (i = 0; i < argc; ++i) {
        const char *arg = argv[i];
        if (strncmp(arg, "begin=", 6) == 0) {
            have_begin = parse_address(arg + 6, &begin_addr);
            if (!have_begin) return fail("begin= is not a number");
        } else if (strncmp(arg, "end=", 4) == 0) {
            have_end = parse_address(arg + 4, &end_addr);
            if (!have_end) return fail("end= is not a number");
        } else if (strncmp(arg, "out=", 4) == 0) {
            out_path = arg + 4;
        } else if (strncmp(arg, "ranges=", 7) == 0) {
            ranges_path = arg + 7;
        } else {
            return fail("unknown argument (expected begin=, end=, out=, ranges=)");
        }
    }
    if (!have_begin || !have_end || out_path == NULL) {
        return fail("needs begin=ADDR,end=ADDR,out=FILE");
    }
    if (begin_addr == end_addr) {
        return fail("begin and end markers have the same address");
    }
    if (ranges_path != NULL && !read_ranges(ranges_path)) {
        return fail("ranges= file unreadable, malformed (lines \"LO HI\" in hex, LO < HI) or over 256 lines");
    }
    out = fopen(out_path, "w");
    if (out == NULL) {
        return fail("cannot open the out= file for writing");
    }
    qemu_plugin_register_vcpu_tb_trans_cb(id, on_translate);
    qemu_plugin_register_atexit_cb(id, on_plugin_exit, NULL);
    return 0;
}
