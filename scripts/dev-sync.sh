#!/usr/bin/env bash
# Developer shortcut: copy the pure-Python sources over the installed package in .venv
# (after a first scripts/bootstrap.sh), so Python edits need no C++ rebuild.
set -euo pipefail
cd "$(dirname "$0")/.."
site=$(.venv/bin/python -c "import beltcore, pathlib; print(pathlib.Path(beltcore.__file__).parent)")
cp -r python/beltcore/. "$site/"
