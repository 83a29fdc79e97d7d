#!/usr/bin/env bash
# Renders the bundled demo scene through Blender (Debian's `blender -b` with the Celbound add-on; the bpy wheel
# where no binary exists) to out/demo.png and prints the statistics (set-up included).
# The core-only demo is still there: .venv/bin/python -m celbound.demo --output out/core-demo.png
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/blender_run.sh --python scripts/blender_demo.py -- --output out/demo.png "$@"
