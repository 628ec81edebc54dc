# Bad-input fuzzing (issues 7 and 17), included by the Makefile.
#   make fuzz                     the generators of tests/fuzz_support.py for 60 s,
#                                 one process a core (FUZZ_JOBS)
#   make fuzz FUZZ_SECONDS=600    longer; exits 1 on a crash, a state change after
#                                 an error, a file read, or a bad reply
.PHONY: fuzz

FUZZ_SECONDS ?= 60
FUZZ_JOBS ?= $(shell nproc 2>/dev/null || echo 1)

fuzz: $(STAMP)
	$(BIN)/python benchmarks/fuzz.py --seconds $(FUZZ_SECONDS) --jobs $(FUZZ_JOBS)
