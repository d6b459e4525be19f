#!/usr/bin/env bash
# Creates (once) a Python virtual environment with Mitsuba 3 from PyPI, the
# independent reference of the render tests and benchmarks:
#
#   scripts/mitsuba-venv.sh DIR     -> DIR/bin/python can `import mitsuba`
#
# Exits 0 with a message and no environment when PyPI cannot be reached, so
# that the tests needing it skip (saying so) rather than fail.
set -uo pipefail
dir=${1:?usage: mitsuba-venv.sh DIR}
if "$dir/bin/python" -c "import mitsuba, numpy" 2>/dev/null; then
  echo "mitsuba-venv: $dir is ready"
  exit 0
fi
rm -rf "$dir"
if ! python3 -m venv "$dir" >/dev/null 2>&1; then
  echo "mitsuba-venv: python3 -m venv failed (Debian package python3-venv); tests needing Mitsuba will skip"
  rm -rf "$dir"
  exit 0
fi
if ! "$dir/bin/pip" install -q --disable-pip-version-check mitsuba==3.9.1 drjit==1.5.0 numpy; then
  echo "mitsuba-venv: cannot install mitsuba from PyPI; tests needing Mitsuba will skip"
  rm -rf "$dir"
  exit 0
fi
echo "mitsuba-venv: installed mitsuba into $dir"
