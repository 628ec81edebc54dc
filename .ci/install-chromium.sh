#!/usr/bin/env bash
# Installs Debian's chromium (for the audit report's browser test, tests/test_audit.py) when
# it is missing. Called by .ci/run before the tests; needs root (apt-get), as on CI.
set -euo pipefail
if command -v chromium >/dev/null 2>&1; then
  exit 0
fi
if [ "$(id -u)" -ne 0 ]; then
  echo "install-chromium: chromium is missing and this is not root; skipping" >&2
  exit 0
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq chromium fonts-dejavu-core >/dev/null
command -v chromium >/dev/null
echo "install-chromium: $(chromium --version 2>/dev/null || echo chromium installed)"
