#!/usr/bin/env bash
# Runs every test: formatting and lint checks, the C++ suite (ctest) and the Python
# suite (pytest). Expects scripts/bootstrap.sh to have run.
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS="${JOBS:-2}"

echo "== format and lint"
mapfile -t cxx < <(git ls-files 'cpp/*.cpp' 'cpp/*.hpp' 'bindings/*.cpp' 'tests/*.cpp' 'tests/*.hpp')
clang-format --dry-run --Werror "${cxx[@]}"
.venv/bin/ruff check python tests benchmarks examples scripts
.venv/bin/ruff format --check python tests benchmarks examples scripts

echo "== C++ build and ctest"
cmake -S . -B build/cpp -G Ninja -DCMAKE_BUILD_TYPE=Release -DBELTCORE_BUILD_TESTS=ON >/dev/null
cmake --build build/cpp -j "$JOBS"
ctest --test-dir build/cpp --output-on-failure -j "$JOBS"

echo "== pytest"
PATH="$PWD/build/cpp/bin:$PATH" .venv/bin/python -m pytest -q
