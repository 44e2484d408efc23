#!/usr/bin/env bash
# Sets up a fresh machine for beltcore; safe to run again (idempotent).
#   1. Debian packages the C++ core builds against, and chromium for the report test
#      (skipped when all are installed);
#   2. a virtual environment in .venv;
#   3. beltcore itself with its test extras (builds the C++ extension).
set -euo pipefail
cd "$(dirname "$0")/.."

DEBIAN_PACKAGES=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libsundials-dev libsuitesparse-dev nlohmann-json3-dev libgtest-dev libhdf5-dev
  libopenblas-dev
  clang-format python3-venv python3-dev
  clang libclang-rt-14-dev libomp-14-dev  # the sanitizer build and the spec fuzzer (libFuzzer)
  chromium  # the report test renders report.html headless
)

missing=()
for pkg in "${DEBIAN_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "bootstrap: installing Debian packages: ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

PYTHON="${PYTHON:-python3}"
if [ ! -x .venv/bin/python ]; then
  echo "bootstrap: creating .venv"
  "$PYTHON" -m venv .venv
fi
.venv/bin/python -m pip install -q --upgrade pip
echo "bootstrap: building and installing beltcore (C++ extension)"
.venv/bin/python -m pip install -q ".[test]"
echo "bootstrap: ready (.venv/bin/beltcore)"
