#!/usr/bin/env bash
# Builds the libFuzzer target (clang, ASan + UBSan) in build/fuzz and runs it for a bounded time from the
# seed corpus in native/fuzz/corpus (issue #7). Fails on any crash, sanitizer report, broken invariant,
# uncaught exception or input slower than the timeout; the input that did it is saved under
# native/fuzz/crashes/ (also the inputs saved there earlier are replayed first, with the oracles below on:
# a bug found once fails every later run until the core is fixed).
# Environment:
#   CELBOUND_FUZZ_SECONDS  total fuzzing time (default 120)
#   CELBOUND_FUZZ_JOBS     parallel fuzzing processes (default 1)
#   CELBOUND_FUZZ_ORACLES  1: also check exact pruning == pruning off, and independence of thread count,
#                          tile size, packets (one ray at a time) and visibility (raster against rays)
#   CELBOUND_FUZZ_SEED     libFuzzer's -seed with one job (default 1: a fixed seed, so that a run repeats as far
#                          as the threads' timing lets it; 0 picks one at random, to explore)
#   CELBOUND_FUZZ_ARGS     extra libFuzzer arguments
set -euo pipefail
cd "$(dirname "$0")/.."

SECONDS_TOTAL=${CELBOUND_FUZZ_SECONDS:-120}
JOBS=${CELBOUND_FUZZ_JOBS:-1}
tool() { if [ -x ".venv/bin/$1" ]; then echo "$PWD/.venv/bin/$1"; else command -v "$1"; fi; }
CMAKE=$(tool cmake)
NINJA=$(tool ninja)
CLANGXX=${CLANGXX:-$(command -v clang++ || true)}
if [ -z "$CLANGXX" ]; then
  echo "fuzz: clang++ not found (scripts/setup.sh installs clang and libclang-rt-dev)" >&2
  exit 1
fi
BUILD=build/fuzz
CORPUS=native/fuzz/corpus
CRASHES=native/fuzz/crashes

echo "== fuzzing the core (libFuzzer + ASan + UBSan, ${SECONDS_TOTAL}s)"
"$CMAKE" -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER="$CLANGXX" \
  -DCELBOUND_FUZZ=ON -DCELBOUND_BUILD_TESTS=OFF -DCELBOUND_BUILD_PYTHON=OFF -DCMAKE_MAKE_PROGRAM="$NINJA" >/dev/null
"$NINJA" -C "$BUILD" celbound_fuzz_render
FUZZER=$BUILD/celbound_fuzz_render

# Leak checking needs LeakSanitizer to work on this machine (it does not everywhere: ptrace): find out
# with a program that leaks on purpose, and say so rather than silently losing the check.
leaks=1
"$CLANGXX" -fsanitize=address -g native/fuzz/lsan_probe.cpp -o "$BUILD/lsan_probe"
probe_out=$(ASAN_OPTIONS=detect_leaks=1 "$BUILD/lsan_probe" 2>&1) && probe_rc=0 || probe_rc=$?
if [ "$probe_rc" -eq 0 ] || ! grep -q "LeakSanitizer: detected memory leaks" <<<"$probe_out"; then
  leaks=0
  echo "fuzz: WARNING: LeakSanitizer cannot run on this machine (probe exit $probe_rc): leaks are NOT checked" >&2
  tail -n 5 <<<"$probe_out" >&2
fi
export ASAN_OPTIONS="detect_leaks=$leaks:abort_on_error=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
LIMITS=(-timeout=10 -rss_limit_mb=2048 -detect_leaks=$leaks)

mkdir -p "$CRASHES"
saved=()
for f in "$CRASHES"/*; do
  [ -f "$f" ] || continue
  case "$(basename "$f")" in README*) ;; *) saved+=("$f") ;; esac
done
still_failing=()
if ((${#saved[@]})); then
  echo "fuzz: replaying ${#saved[@]} saved input(s) from $CRASHES"
  for f in "${saved[@]}"; do
    if CELBOUND_FUZZ_ORACLES=1 "$FUZZER" "${LIMITS[@]}" -runs=1 "$f" >"$BUILD/replay.log" 2>&1; then
      echo "fuzz:   fixed: $f"
    else
      echo "fuzz:   STILL FAILS: $f" >&2
      grep -E "runtime error|ERROR: AddressSanitizer|BUG:|SUMMARY" "$BUILD/replay.log" | head -n 3 >&2 || true
      still_failing+=("$f")
    fi
  done
fi

# The fuzzer adds what it finds to a scratch copy; the committed corpus stays as make_corpus.py wrote it.
WORK=$BUILD/corpus
rm -rf "$WORK"
mkdir -p "$WORK"
LOG=$BUILD/fuzz.log
RUN=(-seed="${CELBOUND_FUZZ_SEED:-1}")  # one job, one seed
if [ "$JOBS" -gt 1 ]; then RUN=(-jobs="$JOBS" -workers="$JOBS"); fi  # each job logs to fuzz-N.log (own seeds)
set +e
"$FUZZER" "$WORK" "$CORPUS" "${LIMITS[@]}" -max_total_time="$SECONDS_TOTAL" -max_len=4096 -print_final_stats=1 \
  "${RUN[@]}" -artifact_prefix="$CRASHES/" ${CELBOUND_FUZZ_ARGS:-} >"$LOG" 2>&1
rc=$?
set -e
if [ "$JOBS" -gt 1 ]; then cat fuzz-*.log >>"$LOG" 2>/dev/null && rm -f fuzz-*.log; fi
grep -E "^INFO: (Seed|Loaded|-max_len)|INITED|DONE|^stat::" "$LOG" || true
if [ "$rc" -ne 0 ]; then
  tail -n 100 "$LOG" >&2
  # Said again last, where a shortened log keeps it: the seed that repeats the run, and what broke.
  grep -E "^INFO: Seed|BUG:|ERROR:|runtime error|Test unit written" "$LOG" | head -n 8 >&2 || true
  echo "fuzz: FAILED (exit $rc); the input is in $CRASHES/ (see 'Test unit written to' above)." >&2
  echo "fuzz: reproduce with: $FUZZER $CRASHES/<file>  (or build/asan/celbound_fuzz_replay <file>)" >&2
  exit "$rc"
fi
echo "fuzz: no new crash in ${SECONDS_TOTAL}s; new inputs are in $WORK ($(ls "$WORK" | wc -l) files)"
if ((${#still_failing[@]})); then
  echo "fuzz: FAILED: ${#still_failing[@]} saved input(s) in $CRASHES still crash the core (see its README)" >&2
  exit 1
fi
echo "fuzz: passed"
