# Audit report examples (issue 6), included by the Makefile.
#   make examples      regenerate docs/examples/paper-audit.md (tests/test_audit.py compares it)
#   make audit-report  the paper transcript's HTML report at build/paper-audit.html
.PHONY: examples audit-report

AUDIT_JOURNAL := build/paper-audit.jsonl

$(AUDIT_JOURNAL): $(STAMP) transcripts/paper.txt
	mkdir -p build
	rm -f $@
	$(BIN)/uatm replay transcripts/paper.txt --journal $@ > /dev/null

examples: $(STAMP)
	mkdir -p build docs/examples
	rm -f $(AUDIT_JOURNAL)
	$(BIN)/uatm replay transcripts/paper.txt --journal $(AUDIT_JOURNAL) > /dev/null
	$(BIN)/uatm audit report $(AUDIT_JOURNAL) -o docs/examples/paper-audit.md

audit-report: $(AUDIT_JOURNAL)
	$(BIN)/uatm audit report $(AUDIT_JOURNAL) -o build/paper-audit.html
