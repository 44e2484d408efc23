#!/usr/bin/env bash
# Runs every test: formatting and lint checks, the C++ suite (ctest), a sanitizer build
# (clang, ASan and UBSan) running the fast C++ tests and the spec reader's fuzz target, and
# the Python suite (pytest). Expects scripts/bootstrap.sh to have run.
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

echo "== sanitizer build (ASan, UBSan) and the fast ctest tests"
start=$SECONDS
cmake -S . -B build/sanitize -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_COMPILER=clang++ -DBELTCORE_SANITIZE=ON -DBELTCORE_FUZZ=ON \
  -DBELTCORE_BUILD_TESTS=ON >/dev/null
cmake --build build/sanitize -j "$JOBS"
ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --test-dir build/sanitize -L fast --output-on-failure -j "$JOBS"
echo "sanitizer build and tests: $((SECONDS - start)) s"

echo "== fuzz the spec reader (60 s, seeded; any crash or finding fails)"
start=$SECONDS
corpus=build/sanitize/fuzz-corpus
mkdir -p "$corpus"
if ! build/sanitize/bin/spec_fuzz "$corpus" tests/fuzz/corpus -dict=tests/fuzz/spec.dict \
  -seed=1 -max_total_time=60 -timeout=10 -print_final_stats=1 \
  -artifact_prefix=build/sanitize/ >build/sanitize/fuzz.log 2>&1; then
  tail -n 60 build/sanitize/fuzz.log
  echo "fuzzing found a failure (input saved in build/sanitize/)"
  exit 1
fi
grep -E "^Done|stat::number_of_executed_units" build/sanitize/fuzz.log
echo "fuzzing: $((SECONDS - start)) s"

echo "== pytest"
PATH="$PWD/build/cpp/bin:$PATH" .venv/bin/python -m pytest -q
