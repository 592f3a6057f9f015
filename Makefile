# peintre — the two commands: `make study` (the whole report) and `make test`; `make docs` builds the site.
# Each creates .venv with what it needs when missing; nothing else is required but Python 3.11.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
TSTAMP := $(VENV)/.installed-test
BSTAMP := $(VENV)/.installed-bench
DSTAMP := $(VENV)/.installed-docs
OUT    ?= study-output
DOCS   ?= docs/_build
export MPLBACKEND := Agg

.PHONY: study test lint bench docs clean install

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

$(STAMP): pyproject.toml | $(PY)
	$(PY) -m pip install --quiet -e .
	touch $@

$(TSTAMP): pyproject.toml | $(PY)
	$(PY) -m pip install --quiet -e ".[test]"
	touch $(STAMP) $(DSTAMP) $@

$(DSTAMP): pyproject.toml | $(PY)
	$(PY) -m pip install --quiet -e ".[docs]"
	touch $(STAMP) $@

$(BSTAMP): pyproject.toml | $(PY)
	$(PY) -m pip install --quiet -e ".[test,bench]"
	touch $(STAMP) $(TSTAMP) $(DSTAMP) $@

install: $(STAMP)

study: $(STAMP)
	$(VENV)/bin/peintre study --out $(OUT)

test: $(TSTAMP)
	$(PY) -m ruff check src tests benchmarks examples docs
	$(PY) -m pytest -n 2 -q

lint: $(TSTAMP)
	$(PY) -m ruff check src tests benchmarks examples docs

# The site, offline, warnings as errors: the guides, the notebooks executed, the API from the docstrings,
# and the default study's report (run here without animations) linked as study-report/report.html.
docs: $(DSTAMP)
	rm -rf $(DOCS)/study $(DOCS)/extra
	$(VENV)/bin/peintre study --no-video --jobs 2 --out $(DOCS)/study
	mkdir -p $(DOCS)/extra/study-report
	cp $(DOCS)/study/report.html $(DOCS)/extra/study-report/
	PEINTRE_DOCS_EXTRA=$(DOCS)/extra $(PY) -m sphinx -b html -W --keep-going -q docs $(DOCS)/html
	@echo "the site: $(DOCS)/html/index.html"

bench: $(BSTAMP)
	$(PY) benchmarks/run.py

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache $(DOCS) docs/api docs/notebooks
