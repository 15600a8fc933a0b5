# symadapt: make demo | make test | make test-fast | make bench | make check | make notebooks | make docs
# make bench BENCH="check --afresh": only the benchmarks named, each with its options (python -m benchmarks --help)
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP_BASE := $(VENV)/.installed-base
STAMP_TEST := $(VENV)/.installed-test
STAMP_NB   := $(VENV)/.installed-notebooks
STAMP_DOCS := $(VENV)/.installed-docs
OUT    ?= build/paper
BENCH  ?=

.PHONY: demo test test-fast bench check compare notebooks docs lint clean

$(BIN)/python:
	@$(PYTHON) -m venv $(VENV)
	@$(BIN)/python -m pip install --quiet --upgrade pip > /dev/null 2>&1 || true

$(STAMP_BASE): pyproject.toml | $(BIN)/python
	@echo "installing symadapt into $(VENV) ..."
	@$(BIN)/python -m pip install --quiet -e . > $(VENV)/install.log 2>&1 || { cat $(VENV)/install.log; exit 1; }
	@touch $@

$(STAMP_TEST): pyproject.toml | $(BIN)/python
	@echo "installing symadapt[test,docs] into $(VENV) ..."
	@$(BIN)/python -m pip install --quiet -e ".[test,docs]" > $(VENV)/install.log 2>&1 || { cat $(VENV)/install.log; exit 1; }
	@touch $@ $(STAMP_BASE) $(STAMP_DOCS)

$(STAMP_DOCS): pyproject.toml | $(BIN)/python
	@echo "installing symadapt[docs] into $(VENV) ..."
	@$(BIN)/python -m pip install --quiet -e ".[docs]" > $(VENV)/install.log 2>&1 || { cat $(VENV)/install.log; exit 1; }
	@touch $@ $(STAMP_BASE)

$(STAMP_NB): pyproject.toml | $(BIN)/python
	@echo "installing symadapt[test,notebooks] into $(VENV) ..."
	@$(BIN)/python -m pip install --quiet -e ".[test,notebooks]" > $(VENV)/install.log 2>&1 || { cat $(VENV)/install.log; exit 1; }
	@touch $@ $(STAMP_TEST) $(STAMP_BASE)

demo: $(STAMP_BASE)
	@$(BIN)/symadapt paper --out $(OUT)

# both tiers (CI runs make test), the fast tests and those marked slow, in one run over
# TEST_JOBS pytest-xdist workers (default: one per logical CPU); each test file runs whole on
# one worker, so a file's fixtures are built once. TEST_JOBS=0 runs in this process.
TEST_JOBS ?= logical
test: $(STAMP_TEST)
	@$(BIN)/python -m pytest -q -n $(TEST_JOBS) --dist loadfile -m "slow or not slow"

test-fast: $(STAMP_TEST)
	@$(BIN)/python -m pytest -q -n $(TEST_JOBS) --dist loadfile -m "not slow"

bench: $(STAMP_TEST)
	@$(BIN)/python -m benchmarks $(BENCH)

compare: $(STAMP_BASE)
	@$(BIN)/symadapt compare --out build/compare

check: $(STAMP_BASE)
	@$(BIN)/symadapt check

notebooks: $(STAMP_NB)
	@$(BIN)/python notebooks/render.py

docs: $(STAMP_DOCS)
	@$(BIN)/python -m sphinx -b html -W --keep-going -q docs build/docs/html
	@echo "wrote build/docs/html/index.html"

lint: $(STAMP_TEST)
	@$(BIN)/ruff check .

clean:
	rm -rf build .pytest_cache
