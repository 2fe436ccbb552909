#!/usr/bin/env bash
# Install everything the tests need (Debian chromium for the browser tests, the package with
# its test extra in .venv) and run the test suite. Used by README.md and by .ci/run.
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v chromium >/dev/null 2>&1; then
    if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null 2>&1; then
        echo "installing Debian chromium for the browser tests" >&2
        apt-get update -qq >/dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null \
            || echo "WARNING: chromium could not be installed; browser tests will be skipped" >&2
    else
        echo "WARNING: chromium is missing and apt-get is not usable; browser tests will be skipped" >&2
    fi
fi
PY=${PYTHON:-python3}
[ -x .venv/bin/python ] || "$PY" -m venv .venv
# The install is done again only when it is not there: a stamp names the checkout and the
# pyproject.toml it was made from, and pinmm must import from this checkout (an install of
# another copy, e.g. a non-editable one, is replaced). Each pip call takes 3-15 s even when
# there is nothing to do; PINMM_REINSTALL=1 forces the install.
STAMP=.venv/.pinmm-test-install
WANT="$(pwd) $(sha256sum pyproject.toml | cut -d' ' -f1)"
if [ "${PINMM_REINSTALL:-0}" != "0" ] || [ "$(cat "$STAMP" 2>/dev/null)" != "$WANT" ] \
        || ! .venv/bin/python -I -c "import os, sys, pinmm
sys.exit(os.path.dirname(os.path.realpath(pinmm.__file__)) != os.path.realpath(sys.argv[1]))" \
        "$(pwd)/pinmm" 2>/dev/null; then
    rm -f "$STAMP"
    .venv/bin/python -m pip install -q --upgrade pip
    .venv/bin/python -m pip install -q -e '.[test]'
    echo "$WANT" > "$STAMP"
fi
# Python may write its bytecode caches (__pycache__, ignored by git) even where the environment
# says PYTHONDONTWRITEBYTECODE: without them every pytest worker compiles and assertion-rewrites
# every module again on each run (about 6 CPU-s a worker) and so does every pinmm subprocess
# that the tests start.
unset PYTHONDONTWRITEBYTECODE
exec .venv/bin/python -m pytest "$@"
