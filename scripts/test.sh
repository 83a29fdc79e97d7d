#!/usr/bin/env bash
# Runs the whole test suite on a fresh machine: set-up, the C++ unit tests (ctest), the same under ASan +
# UBSan, a bounded fuzzing run, then pytest, and the in-process Blender tests again on Blender 5.0.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
echo "== C++ unit tests (GoogleTest via ctest)"
.venv/bin/cmake -S . -B build/cpp-tests -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCELBOUND_BUILD_TESTS=ON -DCELBOUND_BUILD_PYTHON=OFF -DCMAKE_MAKE_PROGRAM="$PWD/.venv/bin/ninja" >/dev/null
.venv/bin/ninja -C build/cpp-tests
.venv/bin/ctest --test-dir build/cpp-tests --output-on-failure
# Robustness (issue #7): the C++ tests under ASan + UBSan, then a bounded fuzzing run
# (CELBOUND_FUZZ_SECONDS, default 120; 0 skips it; CELBOUND_SANITIZERS=0 skips the sanitizer build).
# A failure here is reported at the end, after pytest has run too.
failed=()
if [ "${CELBOUND_SANITIZERS:-1}" != 0 ]; then
  bash scripts/test_sanitizers.sh || failed+=("sanitizers (scripts/test_sanitizers.sh)")
fi
if [ "${CELBOUND_FUZZ_SECONDS:-120}" != 0 ]; then
  bash scripts/fuzz.sh || failed+=("fuzzing (scripts/fuzz.sh)")
fi
echo "== Python tests (pytest)"
status=0
.venv/bin/python -m pytest tests "$@" || status=$?
# The bpy tests once more on Blender 5.0 (CELBOUND_BPY5=0 skips them).
if [ "${CELBOUND_BPY5:-1}" != 0 ]; then
  bash scripts/test_bpy5.sh -q || failed+=("Blender 5.0 tests (scripts/test_bpy5.sh)")
fi
if ((${#failed[@]})); then
  printf 'test: FAILED: %s\n' "${failed[@]}" >&2
  exit 1
fi
exit "$status"
