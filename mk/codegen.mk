# Code generation (issue 3): robot file -> derive/ -> generated/ (C, numpy, CasADi),
# the C bindings for Python, and the byte-identical regeneration check.
#   make generate          regenerate generated/ when derive/, templates/ or $(ROBOT) changed
#   make bindings          build/c/lib<robot>.so for generated/python/<robot>_c.py
#   make check-generated   regenerate under three PYTHONHASHSEEDs and diff with generated/
#   make codegen-bench     op counts, C vs Pinocchio timings, batched Python throughput

CODEGEN_OUT := generated
CODEGEN_STAMP := build/codegen.stamp
CODEGEN_SOURCES := $(shell find derive templates -type f \( -name '*.py' -o -name '*.j2' \) 2>/dev/null | sort) $(ROBOT)
# The robot's C name, read from the file's top-level "name:" key (quotes stripped).
CODEGEN_ROBOT := $(shell sed -n 's/^name:[[:space:]]*["'\'']\{0,1\}\([A-Za-z_][A-Za-z0-9_]*\).*/\1/p' $(ROBOT) | head -n1)
CODEGEN_SEEDS := 0 1 4242
CODEGEN_CC ?= gcc
CODEGEN_CFLAGS := -std=c99 -pedantic -Wall -Wextra -Wconversion -Wdouble-promotion -Wshadow -Werror -O2 -fPIC
BINDINGS_LIB := build/c/lib$(CODEGEN_ROBOT).so
CODEGEN_C := $(CODEGEN_OUT)/c/$(CODEGEN_ROBOT).c $(CODEGEN_OUT)/c/$(CODEGEN_ROBOT)_batch.c

.PHONY: generate bindings check-generated codegen-bench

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

$(BINDINGS_LIB): $(CODEGEN_STAMP) $(wildcard $(CODEGEN_OUT)/c/*.c $(CODEGEN_OUT)/c/*.h)
	@mkdir -p $(@D)
	$(CODEGEN_CC) $(CODEGEN_CFLAGS) -shared -o $@.tmp $(CODEGEN_C) -lm
	@mv $@.tmp $@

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
