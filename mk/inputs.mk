# Input rules (docs/input_rules.md): the property-based tests of robot and
# scenario files with many more generated cases than the normal suite runs.
#   make fuzz-inputs   HYPOTHESIS_PROFILE=long: 5000 mutants per file kind at parse level,
#                      600 end-to-end runs, 200 through the CLIs (seeded: the same cases every time)

.PHONY: fuzz-inputs

fuzz-inputs: deps venv
	$(MAKE) --no-print-directory sim-lib
	HYPOTHESIS_PROFILE=long $(PY) -m pytest -q tests/test_input_properties.py
