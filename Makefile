# peintre — the two commands: `make study` (the whole report) and `make test`.
# Each creates .venv with what it needs when missing; nothing else is required but Python 3.11.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
TSTAMP := $(VENV)/.installed-test
BSTAMP := $(VENV)/.installed-bench
OUT    ?= study-output
export MPLBACKEND := Agg

.PHONY: study test lint bench clean install

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

$(STAMP): pyproject.toml | $(PY)
	$(PY) -m pip install --quiet -e .
	touch $@

$(TSTAMP): pyproject.toml | $(PY)
	$(PY) -m pip install --quiet -e ".[test]"
	touch $(STAMP) $@

$(BSTAMP): pyproject.toml | $(PY)
	$(PY) -m pip install --quiet -e ".[test,bench]"
	touch $(STAMP) $(TSTAMP) $@

install: $(STAMP)

study: $(STAMP)
	$(VENV)/bin/peintre study --out $(OUT)

test: $(TSTAMP)
	$(PY) -m ruff check src tests benchmarks examples
	$(PY) -m pytest -n 2 -q

lint: $(TSTAMP)
	$(PY) -m ruff check src tests benchmarks examples

bench: $(BSTAMP)
	$(PY) benchmarks/run.py

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache
