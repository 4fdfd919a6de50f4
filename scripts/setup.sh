#!/usr/bin/env bash
# Set up TrenchNav on a fresh machine: a virtualenv in .venv with the package and its extras.
#   bash scripts/setup.sh            # what the dashboard and the CLI need
#   bash scripts/setup.sh --test     # plus the test tools and the system Chromium for the browser tests
# Safe to re-run: it only installs what is missing.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
want_test=0
[ "${1:-}" = "--test" ] && want_test=1
stamp=".venv/.trenchnav-installed-$want_test-$(sha1sum pyproject.toml | cut -c1-12)"
if [ ! -f "$stamp" ]; then
  .venv/bin/python -m pip install -q --upgrade pip >/dev/null
  if [ "$want_test" = 1 ]; then
    .venv/bin/python -m pip install -q -e '.[all]'
  else
    .venv/bin/python -m pip install -q -e '.[plot]'
  fi
  touch "$stamp"
fi
if [ "$want_test" = 1 ] && ! command -v chromium >/dev/null 2>&1; then
  # Debian's Chromium for the Playwright browser tests (Playwright cannot download its own browsers here).
  if [ "$(id -u)" = 0 ]; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
  else
    sudo apt-get update -qq && sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
  fi
fi
# Compile every numba kernel into the cache now, so the first plan and the dashboard never wait for it.
.venv/bin/trenchnav warmup
