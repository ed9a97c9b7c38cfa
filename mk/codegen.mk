# Code generation (issue 3): robot file -> derive/ -> generated/ (C, numpy, CasADi),
# the C bindings for Python, and the byte-identical regeneration check.
#   make generate          regenerate generated/ when derive/, templates/ or $(ROBOT) changed
#   make bindings          build/c/lib<robot>.so for generated/python/<robot>_c.py
#   make bindings-flags    print how that library is built (the tests build it the same way)
#   make check-generated   regenerate under three PYTHONHASHSEEDs and diff with generated/
#   make codegen-bench     op counts, C vs Pinocchio timings, batched Python throughput

CODEGEN_OUT := generated
CODEGEN_STAMP := build/codegen.stamp
# The code templates only (templates/firmware and templates/sim belong to those tools); armgen/ holds the
# robot loader, the template environment and the output writer the generator runs.
CODEGEN_SOURCES := $(shell find derive armgen templates/c templates/python templates/casadi -type f \( -name '*.py' -o -name '*.j2' \) 2>/dev/null | sort) $(ROBOT)
# The robot's C name, read from the file's top-level "name:" key (quotes stripped).
CODEGEN_ROBOT := $(shell sed -n 's/^name:[[:space:]]*["'\'']\{0,1\}\([A-Za-z_][A-Za-z0-9_]*\).*/\1/p' $(ROBOT) | head -n1)
CODEGEN_SEEDS := 0 1 4242
CODEGEN_CC ?= gcc
CODEGEN_CFLAGS := -std=c99 -pedantic -Wall -Wextra -Wconversion -Wdouble-promotion -Wshadow -Werror -O2 -fPIC
BINDINGS_LIB := build/c/lib$(CODEGEN_ROBOT).so
CODEGEN_C := $(CODEGEN_OUT)/c/$(CODEGEN_ROBOT).c $(CODEGEN_OUT)/c/$(CODEGEN_ROBOT)_batch.c
CODEGEN_MACRO = $(shell echo $(CODEGEN_ROBOT) | tr a-z A-Z)

# The bindings library is host-only: Python loads it on the machine that ran
# `make`, so it is built for that machine. With GCC on x86-64 glibc (libmvec
# present) it is the SIMD unity build of <robot>_batch.c (see that file's head):
# -march=native selects the widest vector sin/cos this CPU runs (AVX-512: 8
# states per call); -fno-builtin-{sin,cos}{,f} keeps GCC from fusing sin and
# cos into sincos, which has no vector variant; -fno-semantic-interposition
# and the inlining limit let every per-state function inline into its batch
# loop (-fPIC alone forbids it); -ffp-contract=off (also -std=c99's default)
# keeps the arithmetic the portable build's. Only sin/cos differ: libmvec,
# <= 4 ulp. Elsewhere (or BINDINGS_SIMD=0) it is the portable build.
# Detected on first use only (the $(eval) caches it), so other targets pay nothing.
BINDINGS_SIMD_DETECTED = $(if $(and \
    $(filter x86_64-%,$(filter %-gnu,$(shell $(CODEGEN_CC) -dumpmachine 2>/dev/null))), \
    $(filter-out libmvec.so,$(shell $(CODEGEN_CC) -print-file-name=libmvec.so 2>/dev/null)), \
    $(filter __clang__,$(shell echo __clang__ | $(CODEGEN_CC) -E -P - 2>/dev/null))),1,0)
ifndef BINDINGS_SIMD
BINDINGS_SIMD = $(eval BINDINGS_SIMD := $(BINDINGS_SIMD_DETECTED))$(BINDINGS_SIMD)
endif
BINDINGS_SIMD_CFLAGS = -O3 -march=native -ffp-contract=off -fno-math-errno \
    -fno-builtin-sin -fno-builtin-cos -fno-builtin-sinf -fno-builtin-cosf \
    -fno-semantic-interposition --param max-inline-insns-auto=1000 -D$(CODEGEN_MACRO)_BATCH_SIMD
BINDINGS_CFLAGS = $(if $(filter 1,$(BINDINGS_SIMD)),$(filter-out -O2,$(CODEGEN_CFLAGS)) $(BINDINGS_SIMD_CFLAGS),$(CODEGEN_CFLAGS))
# The SIMD build compiles <robot>_batch.c alone (it includes <robot>.c).
BINDINGS_SOURCES = $(if $(filter 1,$(BINDINGS_SIMD)),$(CODEGEN_OUT)/c/$(CODEGEN_ROBOT)_batch.c,$(CODEGEN_C))
BINDINGS_LDLIBS = -lm $(if $(filter 1,$(BINDINGS_SIMD)),-lmvec)

.PHONY: generate bindings bindings-flags check-generated codegen-bench

generate: $(CODEGEN_STAMP)

# Under `make test` the drift check runs first (it compares against generated/
# as checked out, so it must not follow a regeneration); it refreshes the stamp.
ifneq ($(filter test check-generated,$(MAKECMDGOALS)),)
$(CODEGEN_STAMP): | check-generated
endif

$(CODEGEN_STAMP): $(CODEGEN_SOURCES) | $(VENV_STAMP)
	$(PY) -m derive --robot $(ROBOT) --out $(CODEGEN_OUT)
	@mkdir -p $(@D) && touch $@

bindings: $(BINDINGS_LIB)

# The flags are a prerequisite too: a change of BINDINGS_SIMD or of the flags relinks.
$(BINDINGS_LIB): $(CODEGEN_STAMP) $(wildcard $(CODEGEN_OUT)/c/*.c $(CODEGEN_OUT)/c/*.h) mk/codegen.mk
	@mkdir -p $(@D)
	$(CODEGEN_CC) $(BINDINGS_CFLAGS) -shared -o $@.tmp $(BINDINGS_SOURCES) $(BINDINGS_LDLIBS)
	@mv $@.tmp $@

# One "key: value" per line, read by tests/codegen_helpers.py (ROBOT=... for another robot).
bindings-flags:
	@echo 'simd: $(BINDINGS_SIMD)'
	@echo 'cc: $(CODEGEN_CC)'
	@echo 'cflags: $(BINDINGS_CFLAGS)'
	@echo 'sources: $(notdir $(BINDINGS_SOURCES))'
	@echo 'ldlibs: $(BINDINGS_LDLIBS)'

check-generated: | $(VENV_STAMP)
	@set -e; tmp=$$(mktemp -d); trap 'rm -rf "$$tmp"' EXIT; \
	for seed in $(CODEGEN_SEEDS); do \
	  PYTHONHASHSEED=$$seed $(PY) -m derive --robot $(ROBOT) --out "$$tmp/$$seed" > "$$tmp/log-$$seed" \
	    || { cat "$$tmp/log-$$seed"; exit 1; }; \
	  if ! diff -r -x __pycache__ "$(CODEGEN_OUT)" "$$tmp/$$seed" > "$$tmp/diff-$$seed"; then \
	    head -n 40 "$$tmp/diff-$$seed"; \
	    echo "check-generated: $(CODEGEN_OUT)/ differs from a regeneration of $(ROBOT) under PYTHONHASHSEED=$$seed (run make generate and commit)"; \
	    exit 1; fi; \
	  echo "check-generated: PYTHONHASHSEED=$$seed reproduces $(CODEGEN_OUT)/ byte for byte"; \
	done
	@mkdir -p $(dir $(CODEGEN_STAMP)) && touch $(CODEGEN_STAMP)

# Benchmarks (not part of make or make test): op counts, generated C against
# Pinocchio's C++ (headers and libraries from the pin wheel, Eigen from Debian),
# batched Python throughput against a loop over Pinocchio's Python bindings.
PIN_PREFIX := $(VENV)/lib/python3.11/site-packages/cmeel.prefix
BENCH_DIR := build/bench
PIN_CXXFLAGS := -std=c++17 -O2 -DNDEBUG -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_MPL_LIMIT_LIST_SIZE=30 \
                -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -I$(PIN_PREFIX)/include -I/usr/include/eigen3 -I$(CODEGEN_OUT)/c
PIN_LDFLAGS := -L$(PIN_PREFIX)/lib -Wl,-rpath,$(abspath $(PIN_PREFIX)/lib) -lpinocchio_default -lm

$(BENCH_DIR)/bench_pinocchio.o: benchmarks/codegen/bench_pinocchio.cpp $(CODEGEN_OUT)/c/arm3.h | $(VENV_STAMP)
	@mkdir -p $(@D)
	$(CXX) $(PIN_CXXFLAGS) -c $< -o $@

$(BENCH_DIR)/arm3_params.o: $(CODEGEN_OUT)/c/arm3.c $(CODEGEN_OUT)/c/arm3.h
	@mkdir -p $(@D)
	$(CODEGEN_CC) -std=c99 -O2 -c $< -o $@

$(BENCH_DIR)/arm3_folded.o: $(CODEGEN_OUT)/c/arm3.c $(CODEGEN_OUT)/c/arm3.h
	@mkdir -p $(@D)
	$(CODEGEN_CC) -std=c99 -O2 -DARM3_FOLD_PARAMS -c $< -o $@

$(BENCH_DIR)/bench_pinocchio_%: $(BENCH_DIR)/bench_pinocchio.o $(BENCH_DIR)/arm3_%.o
	$(CXX) $^ $(PIN_LDFLAGS) -o $@

codegen-bench: $(BENCH_DIR)/bench_pinocchio_params $(BENCH_DIR)/bench_pinocchio_folded $(BINDINGS_LIB)
	$(PY) benchmarks/codegen/op_counts.py $(ROBOT)
	$(BENCH_DIR)/bench_pinocchio_params 2000 101 "parameters from the struct"
	$(BENCH_DIR)/bench_pinocchio_folded 2000 101 "ARM3_FOLD_PARAMS"
	$(PY) benchmarks/codegen/bench_batch.py 20000 9

ALL_TARGETS += generate bindings
TEST_PREREQS += check-generated bindings
