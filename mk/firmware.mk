# Firmware target (issue 5): the generated C built for a Cortex-M4F, run under
# qemu-system-arm (mps2-an386), compared with the host's double precision and
# measured (size, stack, instructions per controller step). The rules are in
# firmware/build.mk (shipped with the package); this file sets the repository's defaults.
#   make firmware          build, run under QEMU, compare, print the figures
#   make firmware-build    only build (ELFs, plugin, host reference, recording)
# Any robot, from any generated folder (see firmware/README.md):
#   make firmware ROBOT=my.yaml FW_GEN_DIR=DIR/c FW_BUILD=B FW_SCENARIO=S.yaml
# with DIR written by `python -m derive --robot my.yaml --out DIR` (DIR/api/<robot>.json is the manifest
# the driver's tables are rendered from); nothing outside B is written.
# Two builds of the same driver: parameters passed in the struct ("params")
# and folded in as constants ("folded", -D<ROBOT>_FOLD_PARAMS).

FW_SRC := firmware
FW_BUILD ?= build/firmware
# The robot's C name (mk/codegen.mk parses it from $(ROBOT)) and its macro prefix.
FW_ROBOT ?= $(CODEGEN_ROBOT)
# Default: the folder mk/codegen.mk generates $(ROBOT) into (generated/, or build/robots/<name>/).
FW_GEN_DIR ?= $(CODEGEN_OUT)/c
# That folder is regenerated first when the derivation changed (mk/codegen.mk's stamp), and its loop
# library built by mk/sim.mk; another folder is the user's, taken as it is (the sim builds its loop).
FW_GEN_STAMP ?= $(if $(filter $(CODEGEN_OUT)/c,$(FW_GEN_DIR)),$(CODEGEN_STAMP))
FW_SIM_LIB ?= $(if $(filter $(CODEGEN_OUT)/c,$(FW_GEN_DIR)),build/sim/libsim_$(FW_ROBOT).so)
FW_SCENARIO ?= $(FW_SRC)/scenarios/task10_wall_complete_control.yaml
FW_TOOL_SOURCES := $(wildcard sim/*.py)
FW_TEMPLATE_SOURCES := $(wildcard templates/firmware/*.j2)

include $(FW_SRC)/build.mk

firmware-clean:
	$(call remove_build_dir,$(FW_BUILD))

.PHONY: firmware-clean
ALL_TARGETS += firmware
TEST_PREREQS += firmware-build

