#!/usr/bin/env bash
# Frame times of this checkout's build against git revision REV's, alternating in one run:
#   bash scripts/bench_against.sh REV [--width W --height H --repeats N --scene pan,layered,crowd,dense --first-frame | --session N]
# Builds REV into build/against-REV (a pip --target directory) from a temporary worktree, then runs
# python -m celbound.bench.against (median per scene and mode, and the ratio new / old).
set -euo pipefail
cd "$(dirname "$0")/.."
rev=${1:?usage: bench_against.sh REV [options of python -m celbound.bench.against]}
shift
sha=$(git rev-parse --short "$rev")
site="build/against-$sha"
if [ ! -d "$site/celbound" ]; then
  tree=$(mktemp -d)
  git worktree add -q --detach "$tree" "$sha"
  .venv/bin/python -m pip install -q --disable-pip-version-check --no-build-isolation --no-deps --target "$site" "$tree"
  git worktree remove --force "$tree"
fi
.venv/bin/python -m celbound.bench.against --old "$PWD/$site" --label "$sha" "$@"
