#!/usr/bin/env bash
# Embree reference for the primary-ray rate (benchmark only; Embree is not a dependency of Celbound):
#   apt-get install libembree-dev; bash bench/embree/run.sh [triangles] [width] [height] [repeats]
set -euo pipefail
cd "$(dirname "$0")/../.."
.venv/bin/cmake -S . -B build/embree-bench -G Ninja -DCMAKE_BUILD_TYPE=Release -DCELBOUND_BUILD_PYTHON=OFF \
  -DCMAKE_MAKE_PROGRAM="$PWD/.venv/bin/ninja" >/dev/null
.venv/bin/ninja -C build/embree-bench celbound >/dev/null
g++ -O2 -std=c++20 -ffp-contract=off -DGLM_FORCE_XYZW_ONLY -DGLM_ENABLE_EXPERIMENTAL -Inative/include \
  bench/embree/embree_primary.cpp build/embree-bench/libcelbound.a -lembree3 -lpthread -o build/embree-bench/embree_primary
build/embree-bench/embree_primary "$@"
