#!/usr/bin/env bash
# Runs the whole test suite on a fresh machine: set-up, the C++ unit tests (ctest), then pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
echo "== C++ unit tests (GoogleTest via ctest)"
.venv/bin/cmake -S . -B build/cpp-tests -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCELBOUND_BUILD_TESTS=ON -DCELBOUND_BUILD_PYTHON=OFF -DCMAKE_MAKE_PROGRAM="$PWD/.venv/bin/ninja" >/dev/null
.venv/bin/ninja -C build/cpp-tests
.venv/bin/ctest --test-dir build/cpp-tests --output-on-failure
echo "== Python tests (pytest)"
.venv/bin/python -m pytest tests "$@"
