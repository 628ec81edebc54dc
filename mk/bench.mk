# Scale benchmarks (issue 8), included by the Makefile.
#   make bench                                   every tier (paper, S, M, L, XL): its part of BENCHMARKS.md
#   make bench BENCH_ARGS="--tiers paper,S,M --runs 3"
# xclingo 2 pins clingo 5.8.0, so it lives in a virtual environment of its own,
# created here when missing; bench.py runs it as a subprocess.
.PHONY: bench

XCLINGO_VENV := .venv-xclingo
BENCH_ARGS   ?=

$(XCLINGO_VENV)/bin/xclingo:
	$(PYTHON) -m venv $(XCLINGO_VENV)
	$(XCLINGO_VENV)/bin/python -m pip install --quiet --upgrade pip
	$(XCLINGO_VENV)/bin/python -m pip install --quiet xclingo

bench: $(STAMP) $(XCLINGO_VENV)/bin/xclingo
	mkdir -p build/bench
	$(BIN)/python benchmarks/bench.py --xclingo $(XCLINGO_VENV)/bin/xclingo --out BENCHMARKS.md $(BENCH_ARGS)
