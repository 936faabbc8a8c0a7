# The two set-up commands: `make demo` and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-slow test-hold bench lint format clean install docs docs-serve

$(BIN)/python:
	$(PY) -m venv $(VENV)

# torch first, pinned: an open range would pull a multi-GB CUDA build.
$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -c "import torch" 2>/dev/null || $(BIN)/pip install -q torch==2.13.0
	$(BIN)/pip install -q -e '.[dev]'
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/insertctl run recipes/quickstart.yaml --out results

# on every core (pytest-xdist); each test's seeds and folders are its own, whatever its worker
test: $(STAMP)
	$(BIN)/python -m pytest -q -n auto

# heavy runs: kill-anywhere resume, 1,000+ fuzzing cases, the quickstart on a two-node Ray
# cluster, a Ray cluster losing its last node, an SB3 agent, the hold test with finger perturbations
test-slow: $(STAMP)
	$(BIN)/python -m pytest -q -m 'slow and not hold' -rP

# the hold test with Table II's vertical press and arm tilts too (finger perturbations run above)
test-hold: $(STAMP)
	$(BIN)/python -m pytest -q -m hold -rP

bench: $(STAMP)
	$(BIN)/python -m insertctl.bench --out-dir results/bench

# the documentation site into site/: the generated reference pages and the committed
# results are read at build time; --strict makes a broken link or a missing file an error
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict

docs-serve: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs serve

lint: $(STAMP)
	$(BIN)/ruff check insertctl tests
	$(BIN)/ruff format --check insertctl tests
	$(BIN)/lint-imports

format: $(STAMP)
	$(BIN)/ruff format insertctl tests
	$(BIN)/ruff check --fix insertctl tests

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache site
