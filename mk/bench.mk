# The benchmark suite (issue 13): one command, one table, bench/results.json. Not part of make or make test.
#   make bench          install the anchors, build and run every contender (benchmarks/bench.py), print the
#                       table and write bench/results.json (what each row measures: bench/README.md)
#   make bench-env      only the benchmark venv (build/bench/venv: SymForce, from pyproject.toml's bench extra)
# BENCH_ARGS passes options to benchmarks/bench.py (e.g. BENCH_ARGS="--only c --rounds 11").
# The anchors: pin and mujoco are the test extra's, in requirements.lock and so in .venv; SymForce and what it
# pulls in beyond the lock go into build/bench/venv (benchmarks/bench_env.py, the lock as constraints), so
# that .venv stays exactly requirements.lock and no test can come to depend on SymForce. Eigen: Debian's
# libeigen3-dev (make deps).
BENCH_VENV := build/bench/venv
BENCH_ENV_STAMP := $(BENCH_VENV)/.installed-$(shell cat pyproject.toml requirements.lock | sha1sum | cut -c1-12)
BENCH_ARGS ?=
# make bench-model-terms (mk/codegen.mk) takes SymForce from this venv once it exists (mk/*.mk are included in
# name order, so this ?= comes first).
SYMFORCE_PY ?= $(wildcard $(BENCH_VENV)/bin/python)

.PHONY: bench bench-env

$(BENCH_ENV_STAMP): pyproject.toml requirements.lock benchmarks/bench_env.py
	@mkdir -p build/bench
	python3 benchmarks/bench_env.py build/bench/requirements.txt
	rm -rf $(BENCH_VENV)
	python3 -m venv $(BENCH_VENV)
	$(BENCH_VENV)/bin/pip install -q --disable-pip-version-check -r build/bench/requirements.txt -c requirements.lock
	touch $@

bench-env: $(BENCH_ENV_STAMP)

bench: deps $(BENCH_ENV_STAMP) sim-lib | $(VENV_STAMP)
	$(PY) benchmarks/bench.py --symforce-python $(BENCH_VENV)/bin/python $(BENCH_ARGS)
