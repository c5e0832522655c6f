#!/usr/bin/env bash
# The README's test command: installs everything the tests need (Graphviz and Chromium from
# the system's packages, then the package with its test extras) and runs the whole suite.
# `.ci/run` runs exactly this. Works on a clean clone; exits non-zero on any failure.
# Arguments go to pytest (e.g. `bash tools/test.sh -k safety`).
set -euo pipefail
cd "$(dirname "$0")/.."

# Graphviz renders the diagram pictures (assistive-drake render); the tests render one.
if ! command -v dot >/dev/null 2>&1; then
    if command -v apt-get >/dev/null 2>&1; then
        SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
        $SUDO apt-get install -y -qq graphviz >/dev/null 2>&1 \
            || { $SUDO apt-get update -qq >/dev/null 2>&1 && $SUDO apt-get install -y -qq graphviz >/dev/null; } \
            || echo "warning: could not install graphviz; the render test will check the .dot fallback"
    fi
fi

# Chromium opens the replays in a real browser (tests/test_browser.py); without it those
# tests fail with that reason.
if ! command -v chromium >/dev/null 2>&1 && ! command -v chromium-browser >/dev/null 2>&1; then
    if command -v apt-get >/dev/null 2>&1; then
        SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
        $SUDO apt-get install -y -qq chromium >/dev/null 2>&1 \
            || { $SUDO apt-get update -qq >/dev/null 2>&1 && $SUDO apt-get install -y -qq chromium >/dev/null; } \
            || echo "warning: could not install chromium; the browser tests will fail"
    fi
fi

pip install -e '.[test]'
pytest "$@"
