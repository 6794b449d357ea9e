# Two entry points for a fresh machine: `make demo` and `make test`.
PY ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test install browser clean

$(BIN)/python:
	@command -v $(PY) >/dev/null 2>&1 || { echo "need $(PY) on PATH"; exit 1; }
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/pip install -q -e '.[test,learn,cluster]'
	@touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/glare demo

test: $(STAMP) browser
	$(BIN)/python -m pytest -q

# The annotator's end-to-end test drives Debian's Chromium; it skips with a reason without it.
browser:
	@if [ -x /usr/bin/chromium ]; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	  { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; } \
	  || echo "note: could not install chromium; the annotator's browser test will skip"; \
	else echo "note: 'apt-get install -y chromium' (as root) to run the annotator's browser test"; fi

clean:
	rm -rf $(VENV) build src/*.egg-info
