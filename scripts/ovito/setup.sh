#!/usr/bin/env bash
# Installs OVITO (PyPI package `ovito`) into a virtualenv for the dump-compatibility test and
# prints the path of its Python. Idempotent: reuses the venv when `import ovito` already works.
set -euo pipefail
venv="${OVITO_VENV:-/tmp/impact-ovito-venv}"
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c "import ovito" >/dev/null 2>&1; then
  python3 -m venv "$venv" >&2
  "$venv/bin/pip" install --quiet --disable-pip-version-check ovito >&2
fi
"$venv/bin/python" -c "import ovito" >&2
echo "$venv/bin/python"
