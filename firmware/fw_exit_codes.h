/* Exit statuses of the firmware, returned by QEMU through semihosting
 * SYS_EXIT; firmware/qemu_run.py names them in its error messages. */
#ifndef FW_EXIT_CODES_H
#define FW_EXIT_CODES_H

#define FW_EXIT_OK 0          /* every recorded step ran and was printed */
#define FW_EXIT_OUTPUT 2      /* writing to the semihosting stdout failed */
#define FW_EXIT_FAULT 3       /* a fault exception or an unexpected interrupt */

#endif
