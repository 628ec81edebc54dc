# Quick start: `make demo` and `make test` work on a fresh machine with Python 3.11.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test lint bench clean readme

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/uatm replay transcripts/paper.txt

# Byte code is written even where PYTHONDONTWRITEBYTECODE is set (set empty, it is off):
# else every `uatm` the tests start compiles the package again (a quarter of a second
# each), and every worker rewrites and compiles every test module again (3-4 s each).
test: $(STAMP)
	PYTHONDONTWRITEBYTECODE= $(BIN)/python -m pytest -n auto --dist loadgroup

lint: $(STAMP)
	$(BIN)/ruff check assistant tests
	$(BIN)/ruff format --check assistant tests
	$(BIN)/mypy

# The table of sentence forms in README.md, from the grammar (tests/test_console.py compares it).
readme: $(STAMP)
	$(BIN)/python -c "from pathlib import Path; from assistant.dialogue.conversation import readme_with_forms as f; p = Path('README.md'); p.write_text(f(p.read_text()))"

clean:
	rm -rf $(VENV) build dist

include mk/audit.mk mk/fuzz.mk mk/bench.mk
