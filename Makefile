# armgen: robot file -> SymPy derivation -> generated CasADi / C / Python -> simulation, firmware.
#   make        the main job: set up, regenerate (if sources changed), build, simulate, report
#   make test   the whole test suite
# Area rules live in mk/*.mk; this file holds the environment and the top-level targets.

SHELL := /bin/bash
.DEFAULT_GOAL := all
# The report's arm: the robot generated/ holds (mk/codegen.mk: any other ROBOT= builds under build/).
DEFAULT_ROBOT := robots/planar3.yaml
ROBOT ?= $(DEFAULT_ROBOT)
VENV := .venv
PY := $(VENV)/bin/python
VENV_STAMP := $(VENV)/.installed-$(shell sha1sum requirements.lock | cut -c1-12)
APT_PACKAGES := $(shell grep -v '^\#' .ci/apt-packages.txt)

.PHONY: all test deps venv clean

# System packages (compilers, Eigen, the ARM toolchain, QEMU). Installed with
# apt-get when missing and running as root; otherwise the command is printed.
deps:
	@missing=$$(for p in $(APT_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "installing system packages: $$missing"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing >/dev/null; \
	  else echo "missing system packages; run: sudo apt-get install --no-install-recommends $$missing"; exit 1; fi; \
	fi

$(VENV_STAMP): requirements.lock
	python3 -m venv $(VENV)
	$(VENV)/bin/pip install -q --disable-pip-version-check -r requirements.lock
	rm -f $(VENV)/.installed-*
	touch $@

venv: $(VENV_STAMP)

-include mk/*.mk

all: deps venv $(ALL_TARGETS)

# The suite runs on TEST_WORKERS pytest-xdist processes (default: the CPUs, at most 4; 0 runs it in this
# process), each test module on one worker (tests/conftest.py: the scopes).
TEST_WORKERS ?= $(shell n=$$(nproc 2>/dev/null || echo 1); echo $$(( n < 4 ? n : 4 )))
test: deps venv $(TEST_PREREQS)
	$(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadscope $(PYTEST_ARGS)

# Removes a build folder only when it lies inside build/ (SIM_BUILD=, FW_BUILD=
# may point elsewhere, at folders the tool does not own).
remove_build_dir = @case "$(abspath $(1))/" in "$(abspath build)/"*) rm -rf "$(1)";; \
    *) echo "refusing to remove $(1): only folders inside build/ are the tool's own"; exit 2;; esac

# build/ is the tool's private folder; report/ may hold the user's files too:
# only the files its manifest lists go (armgen/output.py, standard library only).
clean:
	rm -rf build
	python3 -m armgen.output remove report --owner sim-report
	python3 -m armgen.output remove generated --owner bindings-$(call robot_name,$(DEFAULT_ROBOT))
