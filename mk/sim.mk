# Simulator (issue 4): the C inner loop (sim/csrc) compiled with the generated
# C of each robot into build/sim/libsim_<robot>.so, loaded by sim/native.py.
#   make sim-lib     build the shared libraries
#   make report      run every scenario in sim/scenarios, write report/
#   make sim-bench   C closed-loop RK4 step vs MuJoCo RK4 mj_step, whole-report wall time

SIM_GEN_DIR ?= generated/c
SIM_BUILD := build/sim
# Robots beyond the checked-in one, as robot files: each is generated into
# $(SIM_BUILD)/gen/<name>/ (never into generated/) and gets its own
# libsim_<name>.so, e.g. `make sim-lib SIM_EXTRA_ROBOTS=robots/planar4.yaml`;
# a scenario file then names that robot file.
SIM_EXTRA_ROBOTS ?=
sim_robot_name = $(shell sed -n 's/^name:[[:space:]]*["'\'']\{0,1\}\([A-Za-z_][A-Za-z0-9_]*\).*/\1/p' $(1) | head -n1)
SIM_EXTRA_NAMES := $(foreach f,$(SIM_EXTRA_ROBOTS),$(call sim_robot_name,$(f)))
SIM_ROBOTS ?= $(CODEGEN_ROBOT) $(SIM_EXTRA_NAMES)
# Where robot $(1)'s generated C is, and what stands for it as a prerequisite.
sim_gen_dir = $(if $(filter $(1),$(SIM_EXTRA_NAMES)),$(SIM_BUILD)/gen/$(1)/c,$(SIM_GEN_DIR))
sim_gen_inputs = $(if $(filter $(1),$(SIM_EXTRA_NAMES)),$(SIM_BUILD)/gen/$(1).stamp,\
    $(SIM_GEN_DIR)/$(1).c $(SIM_GEN_DIR)/$(1).h $(SIM_GEN_DIR)/$(1)_batch.c $(SIM_GEN_DIR)/$(1)_batch.h $(SIM_GEN_STAMP))
SIM_CC ?= gcc
SIM_SRC := sim/csrc/sim_loop.c
SIM_HDR := sim/csrc/sim_loop.h sim/csrc/stage_trig.h
# No -ffast-math: the loop's NaN/Inf checks rely on IEEE semantics.
SIM_CFLAGS_PORTABLE := -std=c11 -O2 -fPIC -Wall -Wextra
# The library is host-only (the Python that ran `make` loads it), so by default
# it is built for this CPU: -march=native with fused multiply-add contraction.
# A step is one long chain of dependent multiply-adds (each RK4 stage waits on
# the previous stage's forward dynamics), and an FMA halves a multiply-add's
# latency: the wall row of `make sim-bench` went from 283 to 235 ns a step.
# The contraction changes results at rounding level only (every sim test's
# tolerance is far above it). SIM_NATIVE=0, or a compiler without
# -march=native, gives the portable -O2 build. Detected on first use only.
SIM_NATIVE_DETECTED = $(if $(shell echo 'int x;' | $(SIM_CC) -march=native -x c -c -o /dev/null - 2>/dev/null && echo y),1,0)
ifndef SIM_NATIVE
SIM_NATIVE = $(eval SIM_NATIVE := $(SIM_NATIVE_DETECTED))$(SIM_NATIVE)
endif
SIM_CFLAGS = $(if $(filter 1,$(SIM_NATIVE)),-std=c11 -O3 -march=native -ffp-contract=fast -fPIC -Wall -Wextra,$(SIM_CFLAGS_PORTABLE))
# The flags in use, rewritten only when they change: a prerequisite of every
# object, so SIM_NATIVE=0 (or back) rebuilds the library.
SIM_FLAGS_STAMP := $(SIM_BUILD)/cflags
SIM_LIBS := $(foreach r,$(SIM_ROBOTS),$(SIM_BUILD)/libsim_$(r).so)
SIM_PY := $(shell find sim armgen -name '*.py' -not -path '*/__pycache__/*')
SIM_SCENARIOS := $(wildcard sim/scenarios/*.yaml)

.PHONY: sim-lib report sim-bench sim-clean sim-flags-changed

$(SIM_FLAGS_STAMP): sim-flags-changed
	@mkdir -p $(@D)
	@echo '$(SIM_CFLAGS)' | cmp -s - $@ || echo '$(SIM_CFLAGS)' > $@

sim-lib: $(SIM_LIBS)

# The loop is compiled per robot: names come from -DSIM_ROBOT, the joint count
# from the generated <NAME>_DOF. Our own file builds with -Werror; the
# generated files are the codegen's and keep their own warning policy.
# `generate` (mk/codegen.mk) runs first; its stamp is a real prerequisite so a
# regeneration relinks, while the phony target itself would relink every time.
SIM_GEN_STAMP := $(CODEGEN_STAMP)

define SIM_EXTRA_ROBOT_RULE
# The stamp lives beside the output folder: inside it, it would be a file no
# manifest lists, and the next derive would refuse the folder.
$(SIM_BUILD)/gen/$(call sim_robot_name,$(1)).stamp: $(1) $(CODEGEN_SOURCES) | $(VENV_STAMP)
	$(PY) -m derive --robot $(1) --out $$(@:.stamp=)
	@touch $$@
endef
$(foreach f,$(SIM_EXTRA_ROBOTS),$(eval $(call SIM_EXTRA_ROBOT_RULE,$(f))))

# The report's own 3-link laws (complete_control_report) exist only for a
# 3-link arm; the loop leaves them out where the header does not declare them.
SIM_OPEN_PAREN := (
sim_report_laws = $(if $(shell grep -l '$(1)_complete_control_report_sc$(SIM_OPEN_PAREN)' $(call sim_gen_dir,$(1))/$(1).h 2>/dev/null),1,0)

.SECONDEXPANSION:
$(SIM_BUILD)/%/sim_loop.o: $(SIM_SRC) $(SIM_HDR) $$(call sim_gen_inputs,$$*) $(SIM_FLAGS_STAMP) | generate
	@mkdir -p $(dir $@)
	$(SIM_CC) $(SIM_CFLAGS) -Werror -I$(call sim_gen_dir,$*) -Isim/csrc -DSIM_ROBOT=$* \
	    -DSIM_DOF=$(shell echo $* | tr a-z A-Z)_DOF '-DSIM_ROBOT_HEADER="$*.h"' \
	    -DSIM_REPORT_LAWS=$(call sim_report_laws,$*) -c $< -o $@

$(SIM_BUILD)/%/model.o: $$(call sim_gen_inputs,$$*) $(SIM_FLAGS_STAMP) | generate
	@mkdir -p $(dir $@)
	$(SIM_CC) $(SIM_CFLAGS) -I$(call sim_gen_dir,$*) -c $(call sim_gen_dir,$*)/$*.c -o $@

$(SIM_BUILD)/%/model_batch.o: $$(call sim_gen_inputs,$$*) $(SIM_FLAGS_STAMP) | generate
	@mkdir -p $(dir $@)
	$(SIM_CC) $(SIM_CFLAGS) -I$(call sim_gen_dir,$*) -c $(call sim_gen_dir,$*)/$*_batch.c -o $@

# The same generated file with the robot file's values folded in
# (<NAME>_FOLD_PARAMS); sim_loop.c calls it when a run's parameters are those
# values. Its *_sc functions are renamed <fn>_folded while compiling, and
# objcopy makes every other global local, so both builds link into one library.
$(SIM_BUILD)/%/model_folded.o: $$(call sim_gen_inputs,$$*) $(SIM_FLAGS_STAMP) | generate
	@mkdir -p $(dir $@)
	@names=$$(grep -o '\b$*_[a-z0-9_]*_sc(' $(call sim_gen_dir,$*)/$*.h | tr -d '(' | sort -u); \
	test -n "$$names" || { echo "$(call sim_gen_dir,$*)/$*.h: no *_sc functions to fold"; exit 1; }; \
	cmd="$(SIM_CC) $(SIM_CFLAGS) -I$(call sim_gen_dir,$*) -D$$(echo $* | tr a-z A-Z)_FOLD_PARAMS"; \
	for f in $$names; do cmd="$$cmd -D$$f=$${f}_folded"; done; \
	echo "$$cmd -c $(call sim_gen_dir,$*)/$*.c -o $@.tmp  (+ objcopy: only *_sc_folded global)"; \
	$$cmd -c $(call sim_gen_dir,$*)/$*.c -o $@.tmp && \
	objcopy $$(for f in $$names; do printf ' --keep-global-symbol=%s_folded' $$f; done) $@.tmp $@ && rm -f $@.tmp

# Written to a temporary name and renamed: a failed link leaves no library.
$(SIM_BUILD)/libsim_%.so: $(SIM_BUILD)/%/sim_loop.o $(SIM_BUILD)/%/model.o $(SIM_BUILD)/%/model_folded.o \
                          $(SIM_BUILD)/%/model_batch.o
	$(SIM_CC) -shared -o $@.tmp $^ -lm && mv -f $@.tmp $@

# The main job's report: every scenario, figures, summary.json, index.html.
report/index.html: $(SIM_LIBS) $(SIM_PY) $(SIM_SCENARIOS) $(wildcard templates/sim/*.j2) $(wildcard robots/*.yaml) $(VENV_STAMP)
	$(PY) -m sim report --out report

report: report/index.html

sim-bench: $(SIM_LIBS)
	$(PY) benchmarks/sim/bench_step.py
	$(PY) benchmarks/sim/bench_report.py

sim-clean:
	$(call remove_build_dir,$(SIM_BUILD))
	python3 -m armgen.output remove report --owner sim-report

.PRECIOUS: $(SIM_BUILD)/%/sim_loop.o $(SIM_BUILD)/%/model.o $(SIM_BUILD)/%/model_folded.o $(SIM_BUILD)/%/model_batch.o

ALL_TARGETS += report
TEST_PREREQS += $(SIM_LIBS)
