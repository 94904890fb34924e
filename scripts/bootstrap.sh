#!/usr/bin/env bash
# Create .venv and install the project into it, idempotently.
# The CPU torch 2.13.0 that lies on this machine's disk goes in first, so that the
# project's torch range never pulls a CUDA build from the registry.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
VENV=${VENV:-.venv}
stamp="$VENV/.installed-$(cat pyproject.toml scripts/bootstrap.sh | sha1sum | cut -c1-12)"
if [ -f "$stamp" ]; then exit 0; fi
[ -x "$VENV/bin/python" ] || "$PY" -m venv "$VENV"
"$VENV/bin/python" -m pip install -q --upgrade pip >/dev/null
"$VENV/bin/python" -m pip install -q "torch==2.13.0"
"$VENV/bin/python" -m pip install -q -e ".[dev,notebooks,distributed,viewer,ompl]"
# Headless rendering uses MuJoCo's EGL backend on Mesa's software renderer.
if ! ldconfig -p 2>/dev/null | grep -q 'libEGL.so.1'; then
  if command -v apt-get >/dev/null && [ "$(id -u)" = 0 ]; then
    (apt-get update -qq && apt-get install -y -qq libegl1 libgl1-mesa-dri libglx-mesa0) >/dev/null 2>&1 \
      || echo "bootstrap: could not install Mesa EGL; rendering tests will fail" >&2
  else
    echo "bootstrap: libEGL.so.1 not found; install Mesa EGL (Debian: libegl1 libgl1-mesa-dri) to render" >&2
  fi
fi
# The viewer's browser tests drive Debian's headless Chromium.
if ! command -v chromium >/dev/null; then
  if command -v apt-get >/dev/null && [ "$(id -u)" = 0 ]; then
    (apt-get update -qq && apt-get install -y -qq chromium) >/dev/null 2>&1 \
      || echo "bootstrap: could not install chromium; the viewer's browser tests will skip" >&2
  else
    echo "bootstrap: chromium not found; install it (Debian: chromium) for the viewer's browser tests" >&2
  fi
fi
rm -f "$VENV"/.installed-*
touch "$stamp"
