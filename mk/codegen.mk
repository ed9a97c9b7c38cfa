# Code generation (issue 3): robot file -> derive/ -> generated/ (C, numpy, CasADi),
# the C bindings for Python, and the byte-identical regeneration check.
# ROBOT=FILE drives every target: another robot goes into build/robots/<name>/, never generated/.
#   make generate          regenerate generated/ when derive/, templates/ or $(ROBOT) changed
#   make bindings          <out>/python/lib<robot>.so beside <out>/python/<robot>_c.py
#                          (python -m derive.bindings --out <out>; the same command for any folder)
#   make bindings-flags    print the compiler command of make bindings (derive/bindings.py's recipe)
#   make check-generated   regenerate under three PYTHONHASHSEEDs and diff with generated/
#   make codegen-bench     op counts, C vs Pinocchio timings, batched Python throughput
#   make bench-model-terms arm3_model_terms vs the separate and _sc calls (and SymForce, SYMFORCE_PY=python;
#                          default build/bench/venv's, mk/bench.mk)
#   (make bench, mk/bench.mk: every contender of these rules and the peers in one table, bench/results.json)
#   make bench-vector-trig the -DARM3_VECTOR_TRIG=sleef build vs the scalar one (VECTOR_TRIG=mvec: glibc's libmvec)

# The robot's C name, read from a robot file's top-level "name:" key (quotes stripped): the one parse of it
# in the make rules (mk/*.mk use $(call robot_name,FILE) and CODEGEN_ROBOT).
robot_name = $(shell sed -n 's/^name:[[:space:]]*["'\'']\{0,1\}\([A-Za-z_][A-Za-z0-9_]*\).*/\1/p' $(1) 2>/dev/null | head -n1)
CODEGEN_ROBOT := $(call robot_name,$(ROBOT))
# Only the Makefile's default robot is generated into the checked-in generated/; a ROBOT given on the
# command line (or in the environment) goes into a folder of its own under build/, so that trying another
# robot never rewrites generated/. The stamp lives beside that folder: inside it, it would be a file no
# manifest lists, and the next derive would refuse the folder.
ifeq ($(origin ROBOT),file)
CODEGEN_OUT := generated
CODEGEN_STAMP := build/codegen.stamp
else
CODEGEN_OUT := build/robots/$(CODEGEN_ROBOT)
CODEGEN_STAMP := build/robots/$(CODEGEN_ROBOT).stamp
endif
CODEGEN_GOALS := generate bindings bindings-flags check-generated codegen-bench
ifneq ($(filter $(CODEGEN_GOALS),$(MAKECMDGOALS)),)
ifeq ($(wildcard $(ROBOT)),)
$(error $(ROBOT): ROBOT: no such robot file)
else ifeq ($(CODEGEN_ROBOT),)
$(error $(ROBOT): name: no top-level "name: <C identifier>" line)
endif
endif
# The code templates only (templates/firmware and templates/sim belong to those tools); armgen/ holds the
# robot loader, the template environment and the output writer the generator runs.
CODEGEN_SOURCES := $(shell find derive armgen templates/c templates/python templates/casadi -type f \( -name '*.py' -o -name '*.j2' \) 2>/dev/null | sort) $(ROBOT)
CODEGEN_SEEDS := 0 1 4242
CODEGEN_CC ?= gcc
CODEGEN_MACRO = $(shell echo $(CODEGEN_ROBOT) | tr a-z A-Z)

# The bindings library, beside the bindings (<out>/python/<robot>_c.py loads it from there), built by
# derive/bindings.py, which holds the compiler flags (the SIMD unity build where GCC on x86-64 glibc has
# libmvec, else the portable one; BINDINGS_SIMD=0 or 1 forces one) and writes it through armgen/output.py
# as owner bindings-<robot>. It is gitignored (*.so, generated/.armgen/bindings-*.json).
BINDINGS_LIB := $(CODEGEN_OUT)/python/lib$(CODEGEN_ROBOT).so
BINDINGS_OPTIONS := --out $(CODEGEN_OUT) --robot $(CODEGEN_ROBOT) --cc $(CODEGEN_CC) --simd $(or $(BINDINGS_SIMD),auto)
# The options in use, rewritten only when they change: BINDINGS_SIMD=0 (or back) rebuilds the library.
BINDINGS_OPTIONS_STAMP := build/bindings-$(CODEGEN_ROBOT).options

.PHONY: generate bindings bindings-flags check-generated codegen-bench bindings-options-changed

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

$(BINDINGS_OPTIONS_STAMP): bindings-options-changed
	@mkdir -p $(@D)
	@echo '$(BINDINGS_OPTIONS)' | cmp -s - $@ || echo '$(BINDINGS_OPTIONS)' > $@

# An unchanged library keeps its mtime (armgen/output.py does not touch equal bytes): touch it for make.
$(BINDINGS_LIB): $(CODEGEN_STAMP) $(wildcard $(CODEGEN_OUT)/c/*.c $(CODEGEN_OUT)/c/*.h) derive/bindings.py \
                 $(BINDINGS_OPTIONS_STAMP) | $(VENV_STAMP)
	$(PY) -m derive.bindings $(BINDINGS_OPTIONS)
	@touch $@

# The compiler command `make bindings` runs (derive/bindings.py's recipe; the tests build the same way).
bindings-flags: $(CODEGEN_STAMP)
	@$(PY) -m derive.bindings $(BINDINGS_OPTIONS) --print

# The bindings' libraries (owner bindings-*) are built beside the code, not generated: not compared.
check-generated: | $(VENV_STAMP)
	@set -e; tmp=$$(mktemp -d); trap 'rm -rf "$$tmp"' EXIT; \
	for seed in $(CODEGEN_SEEDS); do \
	  PYTHONHASHSEED=$$seed $(PY) -m derive --robot $(ROBOT) --out "$$tmp/$$seed" > "$$tmp/log-$$seed" \
	    || { cat "$$tmp/log-$$seed"; exit 1; }; \
	  if ! diff -r -x __pycache__ -x 'lib*.so' -x 'bindings-*.json' "$(CODEGEN_OUT)" "$$tmp/$$seed" > "$$tmp/diff-$$seed"; then \
	    head -n 40 "$$tmp/diff-$$seed"; \
	    echo "check-generated: $(CODEGEN_OUT)/ differs from a regeneration of $(ROBOT) under PYTHONHASHSEED=$$seed (run make generate and commit)"; \
	    exit 1; fi; \
	  echo "check-generated: PYTHONHASHSEED=$$seed reproduces $(CODEGEN_OUT)/ byte for byte"; \
	done
	@mkdir -p $(dir $(CODEGEN_STAMP)) && touch $(CODEGEN_STAMP)

# Benchmarks (not part of make or make test): op counts, generated C against
# Pinocchio's C++ (headers and libraries from the pin wheel, Eigen from Debian),
# batched Python throughput against a loop over Pinocchio's Python bindings.
# The wheel's prefix is under the venv's own site-packages (asked of the venv's Python, on first use).
PIN_PREFIX = $(eval PIN_PREFIX := $(shell $(PY) -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/cmeel.prefix)$(PIN_PREFIX)
BENCH_DIR := build/bench/$(CODEGEN_ROBOT)
BENCH_C := $(CODEGEN_OUT)/c/$(CODEGEN_ROBOT).c
BENCH_H := $(CODEGEN_OUT)/c/$(CODEGEN_ROBOT).h
PIN_CXXFLAGS = -std=c++17 -O2 -DNDEBUG -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_MPL_LIMIT_LIST_SIZE=30 \
               -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -I$(PIN_PREFIX)/include -I/usr/include/eigen3 -I$(CODEGEN_OUT)/c
PIN_LDFLAGS = -L$(PIN_PREFIX)/lib -Wl,-rpath,$(abspath $(PIN_PREFIX)/lib) -lpinocchio_default -lm

$(BENCH_DIR)/bench_pinocchio.o: benchmarks/codegen/bench_pinocchio.cpp $(BENCH_H) | $(VENV_STAMP)
	@mkdir -p $(@D)
	$(CXX) $(PIN_CXXFLAGS) -c $< -o $@

$(BENCH_DIR)/model_params.o: $(BENCH_C) $(BENCH_H)
	@mkdir -p $(@D)
	$(CODEGEN_CC) -std=c99 -O2 -c $< -o $@

$(BENCH_DIR)/model_folded.o: $(BENCH_C) $(BENCH_H)
	@mkdir -p $(@D)
	$(CODEGEN_CC) -std=c99 -O2 -D$(CODEGEN_MACRO)_FOLD_PARAMS -c $< -o $@

$(BENCH_DIR)/bench_pinocchio_%: $(BENCH_DIR)/bench_pinocchio.o $(BENCH_DIR)/model_%.o
	$(CXX) $^ $(PIN_LDFLAGS) -o $@

codegen-bench: $(BENCH_DIR)/bench_pinocchio_params $(BENCH_DIR)/bench_pinocchio_folded $(BINDINGS_LIB)
	$(PY) benchmarks/codegen/op_counts.py $(ROBOT)
	$(BENCH_DIR)/bench_pinocchio_params 2000 101 "parameters from the struct"
	$(BENCH_DIR)/bench_pinocchio_folded 2000 101 "$(CODEGEN_MACRO)_FOLD_PARAMS"
	$(PY) benchmarks/codegen/bench_batch.py 20000 9

# The report's arm's model terms from q (benchmarks/codegen/bench_model_terms.c), every contender built
# with the same flags, -O2 and -O3 -march=native, parameters from the struct and folded. SymForce's
# contender needs a Python with symforce (SYMFORCE_PY=...; not a dependency of armgen): without it, it is left out.
MODEL_TERMS_DIR := build/bench/model_terms
MODEL_TERMS_STATES ?= 16384
MODEL_TERMS_ROUNDS ?= 41
SYMFORCE_PY ?=
.PHONY: bench-model-terms
bench-model-terms: benchmarks/codegen/bench_model_terms.c benchmarks/codegen/bench_harness.h generated/c/arm3.c generated/c/arm3.h
	@set -e; d=$(MODEL_TERMS_DIR); mkdir -p $$d; sf=""; \
	if [ -n "$(SYMFORCE_PY)" ]; then sf=-DBENCH_SYMFORCE; \
	  $(SYMFORCE_PY) benchmarks/codegen/symforce_model_terms.py generated/api/arm3.json $$d/sf_params; \
	  $(SYMFORCE_PY) benchmarks/codegen/symforce_model_terms.py generated/api/arm3.json $$d/sf_folded --fold; fi; \
	for opt in "-O2" "-O3 -march=native"; do for build in params folded; do \
	  fold=""; [ $$build = folded ] && fold=-DARM3_FOLD_PARAMS; tag=$$(echo "$$opt" | tr -d ' =-')_$$build; \
	  $(CODEGEN_CC) -std=c99 $$opt $$fold -Igenerated/c -c generated/c/arm3.c -o $$d/arm3_$$tag.o; \
	  $(CODEGEN_CC) -std=c99 $$opt $$fold $$sf -Igenerated/c -c $< -o $$d/bench_$$tag.o; \
	  objs="$$d/bench_$$tag.o $$d/arm3_$$tag.o"; \
	  if [ -n "$$sf" ]; then $(CXX) -std=c++17 $$opt -DNDEBUG -I/usr/include/eigen3 -Igenerated/c -I$$d/sf_$$build \
	    -c $$d/sf_$$build/symforce_model_terms.cc -o $$d/sf_$$tag.o; objs="$$objs $$d/sf_$$tag.o"; fi; \
	  $(CXX) $$objs -lm -o $$d/bench_$$tag; \
	  $$d/bench_$$tag $(MODEL_TERMS_STATES) $(MODEL_TERMS_ROUNDS) "gcc $$opt, $$build"; \
	done; done

ALL_TARGETS += generate bindings
TEST_PREREQS += check-generated bindings

# VECTOR_TRIG=sleef or mvec (issue 13): the host build whose plain entry points take all joints' sin/cos
# from vector calls (-DARM3_VECTOR_TRIG=<library>, docs/c_api.md), against the default scalar build,
# both -O3 -march=native and linked into one process (the vector object's globals renamed vt_*).
# Only where the generated file's own #error lines let the build through under -march=native (AVX2, and
# FMA for sleef), the header is there (sleef: <sleef.h>, libsleef-dev) and, for mvec, glibc's libmvec.so;
# elsewhere the reason in one line and exit status 2.
VECTOR_TRIG ?= sleef
VECTOR_TRIG_DIR := build/bench/vector_trig
.PHONY: bench-vector-trig
bench-vector-trig: benchmarks/codegen/bench_vector_trig.c benchmarks/codegen/bench_harness.h generated/c/arm3.c generated/c/arm3.h
	@set -e; d=$(VECTOR_TRIG_DIR)/$(VECTOR_TRIG); opt="-O3 -march=native"; vt=VECTOR_TRIG=$(VECTOR_TRIG); \
	case "$(VECTOR_TRIG)" in sleef) link=-lsleef;; mvec) link=-lmvec;; \
	  *) echo "bench-vector-trig: $$vt: unknown (the ones there are: sleef, mvec)"; exit 2;; esac; \
	mkdir -p $$d; \
	if ! $(CODEGEN_CC) -std=c99 $$opt -DARM3_$$vt -Igenerated/c -E -o /dev/null generated/c/arm3.c 2> $$d/probe.log; then \
	  echo "bench-vector-trig: $$vt: $$(grep -m1 -o 'error: .*' $$d/probe.log | sed 's/^error: //; s/^#error //; s/"//g')"; exit 2; fi; \
	if [ "$(VECTOR_TRIG)" = mvec ]; then \
	  [ -e "$$($(CODEGEN_CC) -print-file-name=libmvec.so)" ] || { echo "bench-vector-trig: $$vt: $(CODEGEN_CC) finds no libmvec.so (glibc on x86-64)"; exit 2; }; \
	fi; \
	for build in params folded; do \
	  fold=""; [ $$build = folded ] && fold=-DARM3_FOLD_PARAMS; \
	  $(CODEGEN_CC) -std=c99 $$opt $$fold -Igenerated/c -c generated/c/arm3.c -o $$d/scalar_$$build.o; \
	  $(CODEGEN_CC) -std=c99 $$opt $$fold -DARM3_$$vt -Igenerated/c -c generated/c/arm3.c -o $$d/vector_$$build.tmp.o; \
	  nm -g --defined-only $$d/vector_$$build.tmp.o | awk '{print $$3" vt_"$$3}' > $$d/vector_$$build.syms; \
	  objcopy --redefine-syms=$$d/vector_$$build.syms $$d/vector_$$build.tmp.o $$d/vector_$$build.o; \
	  $(CODEGEN_CC) -std=c99 $$opt $$fold -Igenerated/c -c $< -o $$d/bench_$$build.o; \
	  $(CODEGEN_CC) $$d/bench_$$build.o $$d/scalar_$$build.o $$d/vector_$$build.o $$link -lm -o $$d/bench_$$build; \
	  $$d/bench_$$build $(MODEL_TERMS_STATES) $(MODEL_TERMS_ROUNDS) "gcc $$opt, $$build, $$vt"; \
	done
