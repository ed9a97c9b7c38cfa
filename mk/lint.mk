# Lint, format and type checks of the hand-written Python (issue 11), run by `make test`:
#   make lint      ruff check + ruff format --check over the repository (generated/ excluded,
#                  pyproject.toml [tool.ruff]); mypy over derive/ and armgen/ ([tool.mypy])
#   make format    apply ruff's fixes and formatting

.PHONY: lint format

lint: | $(VENV_STAMP)
	$(VENV)/bin/ruff check --quiet .
	$(VENV)/bin/ruff format --check --quiet .
	$(VENV)/bin/mypy

format: | $(VENV_STAMP)
	$(VENV)/bin/ruff check --quiet --fix .
	$(VENV)/bin/ruff format --quiet .

TEST_PREREQS += lint
