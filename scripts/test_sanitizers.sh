#!/usr/bin/env bash
# The C++ unit tests (and the fuzz corpus replay) under AddressSanitizer + UndefinedBehaviorSanitizer
# (issue #7). Any sanitizer report fails the run: UBSan is built without recovery and halts, ASan aborts,
# LeakSanitizer reports make the test exit non-zero. Build folder: build/asan.
# Environment: CELBOUND_REQUIRE_LSAN=1 fails (instead of warning) where LeakSanitizer cannot run here.
set -euo pipefail
cd "$(dirname "$0")/.."

# The tools scripts/setup.sh installs into .venv (as scripts/test.sh uses them), else those on PATH.
tool() { if [ -x ".venv/bin/$1" ]; then echo "$PWD/.venv/bin/$1"; else command -v "$1"; fi; }
CMAKE=$(tool cmake)
NINJA=$(tool ninja)
CTEST=$(tool ctest)
BUILD=build/asan

echo "== C++ unit tests under ASan + UBSan ($BUILD)"
"$CMAKE" -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCELBOUND_SANITIZE=ON \
  -DCELBOUND_BUILD_TESTS=ON -DCELBOUND_BUILD_PYTHON=OFF -DCMAKE_MAKE_PROGRAM="$NINJA" >/dev/null
# The build runs the test binary to list its tests (gtest_discover_tests): no leak check there, so that a
# machine without LeakSanitizer gets as far as the probe below.
ASAN_OPTIONS=detect_leaks=0 "$NINJA" -C "$BUILD"

# LeakSanitizer runs the process under ptrace-like stop-the-world machinery; in some containers it cannot,
# and then it dies with "LeakSanitizer has encountered a fatal error". Find out with a program that leaks
# on purpose, and say so loudly rather than silently losing the leak check.
leaks=1
probe_out=$(ASAN_OPTIONS=detect_leaks=1 "$BUILD/celbound_lsan_probe" 2>&1) && probe_rc=0 || probe_rc=$?
if [ "$probe_rc" -ne 0 ] && grep -q "LeakSanitizer: detected memory leaks" <<<"$probe_out"; then
  echo "sanitizers: LeakSanitizer works here (the probe's deliberate leak was reported)"
else
  leaks=0
  echo "sanitizers: WARNING: LeakSanitizer cannot run on this machine (probe exit $probe_rc):" >&2
  tail -n 5 <<<"$probe_out" >&2
  if [ "${CELBOUND_REQUIRE_LSAN:-0}" = 1 ]; then
    echo "sanitizers: CELBOUND_REQUIRE_LSAN=1: failing" >&2
    exit 1
  fi
  echo "sanitizers: WARNING: running with detect_leaks=0: leaks are NOT checked in this run" >&2
fi

export ASAN_OPTIONS="detect_leaks=$leaks:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
export LSAN_OPTIONS="report_objects=1"
"$CTEST" --test-dir "$BUILD" --output-on-failure -j "$(nproc)"
