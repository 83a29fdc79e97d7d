#!/usr/bin/env bash
# The add-on's in-process Blender tests (tests/blender, the bpy ones) again on Blender 5.0: the bpy 5.0.1
# wheel in its own virtual environment (build/venv-bpy5, requirements-bpy5.txt) with the core that
# scripts/setup.sh built into .venv (Blender 5.0's Python is 3.11 too). The tests that run Debian's
# `blender` binary (3.4) ran in the main pass and are skipped here. Arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=build/venv-bpy5
[ -x "$VENV/bin/python" ] || python3 -m venv "$VENV"
"$VENV/bin/python" -m pip install -q --disable-pip-version-check -r requirements-bpy5.txt
site=$("$VENV/bin/python" -c "import sysconfig; print(sysconfig.get_paths()['purelib'])")
core=$(.venv/bin/python -c "import celbound, os; print(os.path.dirname(os.path.realpath(celbound.__file__)))")
ln -sfn "$core" "$site/celbound"
echo "== Blender add-on tests on Blender $("$VENV/bin/python" -c 'import bpy; print(bpy.app.version_string)' 2>/dev/null | tail -1)"
BLENDER=no-blender-binary-in-this-pass "$VENV/bin/python" -m pytest tests/blender -p no:cacheprovider "$@"
