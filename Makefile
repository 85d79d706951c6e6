# make demo | make test | make bench — each sets up .venv from the pinned lock first.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-$(shell cat requirements.lock pyproject.toml | sha256sum | cut -c1-12)
PIP    := $(BIN)/python -m pip install --quiet --disable-pip-version-check
QUIET  := 2>&1 | { grep -v "^WARNING: Location 'file:" || true; }  # this machine's local-index noise
SHELL  := bash
.SHELLFLAGS := -o pipefail -c
export PYTHONHASHSEED := 0

.PHONY: demo test test-slow bench lint browser clean screenshots

$(STAMP): requirements.lock pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(PIP) -r requirements.lock $(QUIET)
	$(PIP) --no-deps --no-build-isolation -e . $(QUIET)
	rm -f $(VENV)/.installed-* && touch $@

# Debian's chromium for the headless-browser tests (playwright drives it; no browser download).
browser:
	@command -v chromium >/dev/null 2>&1 || { \
	  echo "installing Debian's chromium for the browser tests"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; }

demo: $(STAMP)
	$(BIN)/workbench demo

test: $(STAMP) browser
	$(BIN)/python -m pytest -q -p no:cacheprovider

test-slow: $(STAMP) browser
	$(BIN)/python -m pytest -q -p no:cacheprovider -m slow

# bench_demo.py (the whole demo, old code vs new, ~10 min) runs only with BENCH_DEMO=1
bench: $(STAMP)
	@for b in benchmarks/bench_*.py; do \
	  if [ "$$b" = benchmarks/bench_demo.py ] && [ "$(BENCH_DEMO)" != 1 ]; then \
	    echo "== $$b skipped (~10 min): run it with 'make bench BENCH_DEMO=1' or '$(BIN)/python $$b'"; \
	    continue; fi; \
	  echo "== $$b"; $(BIN)/python $$b || exit 1; done

# docs/img/*.png for the README: three reports with small budgets, one screen each (< 1 min)
screenshots: $(STAMP) browser
	$(BIN)/python docs/screenshots.py

lint: $(STAMP)
	$(BIN)/ruff check workbench tests benchmarks docs/screenshots.py

clean:
	rm -rf $(VENV) reports/*/
