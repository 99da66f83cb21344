#!/usr/bin/env bash
# Gradescope runs this once, as root, when it builds the autograder image.
# It installs ikcheck into its own virtual environment: from a wheel put next to this
# file if there is one (pip wheel --no-deps -w . /path/to/ikcheck), else from the index.
set -euo pipefail
SOURCE="$(cd "$(dirname "$0")" && pwd)"
ROOT="${AUTOGRADER_ROOT:-/autograder}"
if ! python3 -m venv --help >/dev/null 2>&1; then
    apt-get install -y python3-venv
fi
python3 -m venv "$ROOT/venv"
"$ROOT/venv/bin/python" -m pip install --quiet --upgrade pip
shopt -s nullglob
wheels=("$SOURCE"/ikcheck-*.whl)
if [ ${#wheels[@]} -gt 0 ]; then
    "$ROOT/venv/bin/python" -m pip install --quiet "${wheels[-1]}"
else
    "$ROOT/venv/bin/python" -m pip install --quiet ikcheck
fi
"$ROOT/venv/bin/ikcheck" --version
