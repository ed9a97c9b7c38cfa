# Simulator (issue 4): the C inner loop (sim/csrc) compiled with the generated
# C of a robot into a library, loaded by sim/native.py. sim/build.py builds it
# on first use into build/sim/<robot>-<hash12>/ (hash of the sources, flags
# and compiler) and holds the compile flags; the rules here only call it.
#   make sim-lib     build the library of $(CODEGEN_ROBOT) (and copy it to build/sim/libsim_<robot>.so)
#   make report      run every scenario in sim/scenarios, write report/
#   make sim-bench   C closed-loop RK4 step vs MuJoCo RK4 mj_step, whole-report wall time
# SIM_NATIVE=0 builds the portable -O2 library, SIM_NATIVE=1 forces -march=native;
# unset, sim/build.py uses -march=native where the compiler takes it.

SIM_GEN_DIR ?= $(CODEGEN_OUT)
SIM_BUILD := build/sim
# Kept as an alias: a scenario naming any robot file builds its loop on first
# use; `make sim-lib SIM_EXTRA_ROBOTS=robots/planar4.yaml` only does it ahead.
SIM_EXTRA_ROBOTS ?=
SIM_ROBOTS ?= $(CODEGEN_ROBOT)
SIM_LIBS := $(foreach r,$(SIM_ROBOTS),$(SIM_BUILD)/libsim_$(r).so)
SIM_PY := $(shell find sim armgen -name '*.py' -not -path '*/__pycache__/*')
SIM_SCENARIOS := $(wildcard sim/scenarios/*.yaml)
SIM_NATIVE_ARG = $(if $(SIM_NATIVE),--native $(SIM_NATIVE))

.PHONY: sim-lib report sim-bench sim-clean sim-always

sim-lib: $(SIM_LIBS)
	$(foreach f,$(SIM_EXTRA_ROBOTS),$(PY) -m sim build --robot-file $(f) $(SIM_NATIVE_ARG) &&) true

# The copy in build/sim/ is rewritten only when the library's bytes change, so
# what depends on it (the report, the firmware's recording) reruns only then;
# the builder runs every time and finds an unchanged library in its cache.
$(SIM_BUILD)/libsim_%.so: sim-always | generate $(VENV_STAMP)
	@$(PY) -m sim build --generated $(SIM_GEN_DIR) --robot $* $(SIM_NATIVE_ARG) --copy-to $@ >/dev/null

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

ALL_TARGETS += report
TEST_PREREQS += $(SIM_LIBS)
