/* Measured regions: the instructions executed between fw_region_begin() and
 * fw_region_end() are counted exactly by firmware/plugin/insn_count.c under
 * QEMU. On the host the markers are ordinary empty calls. */
#ifndef FW_REGION_H
#define FW_REGION_H

void fw_region_begin(void);
void fw_region_end(void);

#endif
