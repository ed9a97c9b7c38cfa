# The firmware's build rules (issue 5), for any robot and any generated folder: the generated C built
# for a Cortex-M4F, run under qemu-system-arm (mps2-an386), compared with the host's double precision
# and measured. Self-contained, so an installed armgen runs it too (python -m firmware, make -f):
# mk/firmware.mk includes it with the repository's defaults.
# Inputs (make variables):
#   FW_SRC       this folder (the driver's C, the linker script, the plugin)
#   FW_BUILD     the build folder: nothing outside it is written
#   FW_ROBOT     the robot's C name; FW_ROBOT_FILE its robot file (a spatial arm's URDF, with FW_ROBOT_FLAGS
#                the python -m derive flags that chose its chain: --tip, --lock, ...; empty for a planar arm)
#   FW_GEN_DIR   the generated C (DIR/c); FW_API its manifest (default DIR/api/<robot>.json)
#   FW_SCENARIO  the recorded run (a scenario with the momentum observer); FW_MAX_STEPS its rows
#   PY           the Python that runs armgen
# Optional prerequisites: FW_GEN_STAMP (regenerate first), FW_SIM_LIB (the loop library),
# FW_TOOL_SOURCES, FW_TEMPLATE_SOURCES (sources whose change re-records).

FW_MAX_STEPS ?= 401
FW_QEMU_TIMEOUT ?= 120
FW_VARIANTS := params folded
FW_MACRO = $(shell echo '$(FW_ROBOT)' | tr a-z A-Z)
FW_GEN_ROOT = $(patsubst %/c,%,$(FW_GEN_DIR))
FW_API ?= $(FW_GEN_ROOT)/api/$(FW_ROBOT).json
FW_ROBOT_FILE ?= $(ROBOT)
FW_ROBOT_FLAGS ?=

ARM_CC ?= arm-none-eabi-gcc
HOST_CC ?= gcc
FW_ARCH := -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16
FW_WARN := -pedantic -Wall -Wextra -Wconversion -Wdouble-promotion -Wshadow -Werror
FW_INC = -I$(FW_SRC) -I$(FW_GEN_DIR) -I$(FW_BUILD)/recording
FW_CFLAGS = -std=c99 $(FW_ARCH) -O2 $(FW_WARN) -ffunction-sections -fdata-sections -fstack-usage \
             -D$(FW_MACRO)_REAL=float $(FW_INC)
FW_VARIANT_FLAGS_params :=
FW_VARIANT_FLAGS_folded = -D$(FW_MACRO)_FOLD_PARAMS
# newlib-nano with semihosting (rdimon); -nostartfiles: firmware/startup.c is the entry.
FW_LDFLAGS := $(FW_ARCH) --specs=nano.specs --specs=rdimon.specs -nostartfiles \
              -T $(FW_SRC)/mps2_an386.ld -Wl,--gc-sections
# The host reference: the same driver and generated C in double. -ffp-contract=off
# keeps the host from fusing multiply-adds (so "double" means IEEE double steps).
FW_HOST_CFLAGS = -std=c99 -O2 $(FW_WARN) -ffp-contract=off -I$(FW_SRC) -I$(FW_GEN_DIR) -I$(FW_BUILD)/recording

FW_GEN_C := $(FW_GEN_DIR)/$(FW_ROBOT).c
FW_GEN_H := $(FW_GEN_DIR)/$(FW_ROBOT).h
FW_DRIVER_HEADERS := $(addprefix $(FW_SRC)/,fw_model.h fw_recording.h fw_region.h fw_stack.h fw_exit_codes.h)
# recording.c and fw_manifest.h, written together by firmware/record_inputs.py
FW_RECORDING := $(FW_BUILD)/recording/recording.c
FW_TRAJECTORY := $(FW_BUILD)/sim/trajectory.csv
FW_PLUGIN := $(FW_BUILD)/plugin/libinsn_count.so
FW_COMMON_OBJS := $(FW_BUILD)/common/startup.o $(FW_BUILD)/common/fw_region.o

FW_ELVES := $(foreach v,$(FW_VARIANTS),$(FW_BUILD)/$(v)/firmware.elf)
FW_CLOSURES := $(foreach v,$(FW_VARIANTS),$(FW_BUILD)/$(v)/model_closure.elf)
FW_SELFTESTS := $(FW_BUILD)/selftest/selftest.elf $(FW_BUILD)/selftest/fault.elf
FW_HOST_REF := $(FW_BUILD)/host/reference

.PHONY: firmware firmware-build

firmware-build: $(FW_ELVES) $(FW_CLOSURES) $(FW_SELFTESTS) $(FW_PLUGIN) $(FW_HOST_REF)

firmware: firmware-build
	$(PY) -m firmware.check --build $(FW_BUILD) --robot $(FW_ROBOT_FILE) $(FW_ROBOT_FLAGS) --api $(FW_API) \
	    --timeout $(FW_QEMU_TIMEOUT)

# ---------------------------------------------------------------- recording
# The scenario's run (by default Task 10's wall), simulated on the host, recorded for the target
# with the tables of the robot's manifest.
$(FW_TRAJECTORY): $(FW_SCENARIO) $(FW_SIM_LIB) $(FW_TOOL_SOURCES)
	@mkdir -p $(dir $@)
	$(PY) -m sim run $(FW_SCENARIO) --generated $(FW_GEN_ROOT) --out $(dir $@)

$(FW_RECORDING): $(FW_TRAJECTORY) $(FW_SCENARIO) $(FW_API) $(FW_GEN_STAMP) $(FW_SRC)/record_inputs.py \
        $(FW_TEMPLATE_SOURCES)
	$(PY) -m firmware.record_inputs --api $(FW_API) --scenario $(FW_SCENARIO) --trajectory $(FW_TRAJECTORY) \
	    --out $(dir $@) --max-steps $(FW_MAX_STEPS)

# ------------------------------------------------------------- target build
$(FW_BUILD)/common/%.o: $(FW_SRC)/%.c $(FW_DRIVER_HEADERS)
	@mkdir -p $(dir $@)
	$(ARM_CC) $(FW_CFLAGS) -c $< -o $@

$(FW_BUILD)/common/recording.o: $(FW_RECORDING) $(FW_SRC)/fw_recording.h
	@mkdir -p $(dir $@)
	$(ARM_CC) $(FW_CFLAGS) -c $< -o $@

define FW_VARIANT_RULES
$(FW_BUILD)/$(1)/$(FW_ROBOT).o: $(FW_GEN_C) $(FW_GEN_H) $(FW_GEN_STAMP)
	@mkdir -p $$(dir $$@)
	$(ARM_CC) $(FW_CFLAGS) $(FW_VARIANT_FLAGS_$(1)) -c $$< -o $$@

$(FW_BUILD)/$(1)/main.o: $(FW_SRC)/main.c $(FW_DRIVER_HEADERS) $(FW_GEN_H) $(FW_RECORDING)
	@mkdir -p $$(dir $$@)
	$(ARM_CC) $(FW_CFLAGS) $(FW_VARIANT_FLAGS_$(1)) -c $$< -o $$@

$(FW_BUILD)/$(1)/firmware.elf: $(FW_COMMON_OBJS) $(FW_BUILD)/common/recording.o \
        $(FW_BUILD)/$(1)/main.o $(FW_BUILD)/$(1)/$(FW_ROBOT).o $(FW_SRC)/mps2_an386.ld
	$(ARM_CC) $(FW_LDFLAGS) -Wl,-Map=$$(@:.elf=.map) $$(filter %.o,$$^) -lm -o $$@

# The generated object alone with the runtime library it pulls in (every
# generated function kept as a root): its map file separates the two.
$(FW_BUILD)/$(1)/model_closure.elf: $(FW_BUILD)/$(1)/$(FW_ROBOT).o $(FW_SRC)/mps2_an386.ld
	$(ARM_CC) $(FW_LDFLAGS) -Wl,-e,$(FW_ROBOT)_params_default \
	    $$$$(arm-none-eabi-nm --defined-only $$< | awk '$$$$2 == "T" {printf " -Wl,-u,%s", $$$$3}') \
	    -Wl,-Map=$$(@:.elf=.map) $$< -lm -o $$@
endef
$(foreach v,$(FW_VARIANTS),$(eval $(call FW_VARIANT_RULES,$(v))))

# ------------------------------------------------- plugin and its self-test
$(FW_PLUGIN): $(FW_SRC)/plugin/insn_count.c $(FW_SRC)/plugin/qemu_plugin_api.h
	@mkdir -p $(dir $@)
	$(HOST_CC) -std=c11 -O2 -fPIC -shared -fvisibility=hidden -pedantic -Wall -Wextra -Wconversion \
	    -Wshadow -Werror $< -o $@

$(FW_BUILD)/selftest/%.o: $(FW_SRC)/plugin/selftest.c $(FW_SRC)/fw_region.h
	@mkdir -p $(dir $@)
	$(ARM_CC) $(FW_CFLAGS) $(if $(filter fault,$*),-DFW_SELFTEST_FAULT) -c $< -o $@

$(FW_BUILD)/selftest/%.elf: $(FW_BUILD)/selftest/%.o $(FW_COMMON_OBJS) $(FW_SRC)/mps2_an386.ld
	$(ARM_CC) $(FW_LDFLAGS) $(filter %.o,$^) -o $@

.SECONDARY: $(FW_BUILD)/selftest/selftest.o $(FW_BUILD)/selftest/fault.o

# ------------------------------------------------------- host reference
$(FW_HOST_REF): $(FW_SRC)/main.c $(FW_SRC)/fw_region.c $(FW_DRIVER_HEADERS) $(FW_GEN_C) $(FW_GEN_H) \
        $(FW_GEN_STAMP) $(FW_RECORDING)
	@mkdir -p $(dir $@)
	$(HOST_CC) $(FW_HOST_CFLAGS) $(FW_SRC)/main.c $(FW_SRC)/fw_region.c $(FW_GEN_C) $(FW_RECORDING) -lm -o $@
