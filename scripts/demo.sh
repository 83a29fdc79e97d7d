#!/usr/bin/env bash
# Renders the bundled demo scene to out/demo.png and prints the statistics (set-up included).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/python -m celbound.demo --output out/demo.png "$@"
