#!/usr/bin/env bash
# The console's screenshot in the README and docs/console.md (docs/figures/console.png), taken
# by the browser test's own run (Playwright driving Debian's chromium).
set -euo pipefail
cd "$(dirname "$0")/.."
HUT_WRITE_FIGURES=1 python -m pytest -q tests/test_console_browser.py
echo "wrote docs/figures/console.png"
