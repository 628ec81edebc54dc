# Bad-input fuzzing (issue 7), included by the Makefile.
#   make fuzz                     the generators of tests/test_fuzz.py for 60 s
#   make fuzz FUZZ_SECONDS=600    longer; exits 1 on a crash or a state change
.PHONY: fuzz

FUZZ_SECONDS ?= 60

fuzz: $(STAMP)
	$(BIN)/python benchmarks/fuzz.py --seconds $(FUZZ_SECONDS)
