#!/usr/bin/env bash
# Line coverage of the core (native/src) by the fuzz corpus: the committed seeds, plus what the last
# scripts/fuzz.sh run found (build/fuzz/corpus) when there is one. Not part of CI; run it to see what the
# fuzzer reaches. Builds build/fuzz-cov with clang's source-based coverage.
set -euo pipefail
cd "$(dirname "$0")/.."

tool() { if [ -x ".venv/bin/$1" ]; then echo "$PWD/.venv/bin/$1"; else command -v "$1"; fi; }
CMAKE=$(tool cmake)
NINJA=$(tool ninja)
CLANGXX=${CLANGXX:-$(command -v clang++)}
PROFDATA=$(command -v llvm-profdata || ls /usr/lib/llvm-*/bin/llvm-profdata | tail -n 1)
COV=$(command -v llvm-cov || ls /usr/lib/llvm-*/bin/llvm-cov | tail -n 1)
BUILD=build/fuzz-cov

"$CMAKE" -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER="$CLANGXX" \
  -DCMAKE_CXX_FLAGS="-fprofile-instr-generate -fcoverage-mapping" -DCMAKE_EXE_LINKER_FLAGS="-fprofile-instr-generate" \
  -DCELBOUND_BUILD_TESTS=ON -DCELBOUND_BUILD_PYTHON=OFF -DCMAKE_MAKE_PROGRAM="$NINJA" >/dev/null
"$NINJA" -C "$BUILD" celbound_fuzz_replay

inputs=(native/fuzz/corpus)
[ -d build/fuzz/corpus ] && [ -n "$(ls -A build/fuzz/corpus)" ] && inputs+=(build/fuzz/corpus)
rm -f "$BUILD"/*.profraw
LLVM_PROFILE_FILE="$BUILD/replay-%p.profraw" "$BUILD/celbound_fuzz_replay" "${inputs[@]}" 2>/dev/null
"$PROFDATA" merge -sparse "$BUILD"/*.profraw -o "$BUILD/replay.profdata"
echo "== coverage of native/src by ${inputs[*]}"
"$COV" report "$BUILD/celbound_fuzz_replay" -instr-profile="$BUILD/replay.profdata" native/src
