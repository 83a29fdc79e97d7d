#!/usr/bin/env bash
# Runs Blender headless (CELBOUND_WINDOW=1: with a window) with the Celbound add-on installed from this checkout:
#   bash scripts/blender_run.sh [blender arguments...]   e.g. --python scripts/blender_demo.py -- --output x.png
# It links addon/celbound_blender into a user scripts folder (build/blender-user) and the built celbound
# package (from .venv) onto Blender's Python path, then runs `blender -b --factory-startup --addons
# celbound_blender ...`. Blender is $BLENDER or Debian's `blender` (3.4, system Python 3.11). Without a
# Blender binary it falls back to the bpy wheel in .venv (Blender 4.5) for a `--python SCRIPT -- ARGS` call.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
USER_DIR=$ROOT/build/blender-user
mkdir -p "$USER_DIR/scripts/addons" "$USER_DIR/python"
ln -sfn "$ROOT/addon/celbound_blender" "$USER_DIR/scripts/addons/celbound_blender"
# CELBOUND_CORE_DIR: another build's celbound package (e.g. build/against-REV/celbound) for comparisons.
CORE_DIR=${CELBOUND_CORE_DIR:-$(.venv/bin/python -c "import celbound, os; print(os.path.dirname(os.path.realpath(celbound.__file__)))")}
ln -sfn "$CORE_DIR" "$USER_DIR/python/celbound"
BLENDER=${BLENDER:-blender}
if command -v "$BLENDER" >/dev/null 2>&1; then
  export BLENDER_USER_SCRIPTS=$USER_DIR/scripts
  export PYTHONPATH=$USER_DIR/python${PYTHONPATH:+:$PYTHONPATH}
  MODE=(-b)
  if [ -n "${CELBOUND_WINDOW:-}" ]; then  # a real window (under Xvfb: scripts/viewport_measure.sh)
    MODE=()
    # Blender shows its splash screen over the window unless a file is opened: where the arguments before
    # `--` name no .blend, open a saved factory start-up.
    opens_file=""
    for arg in "$@"; do
      [ "$arg" = "--" ] && break
      case $arg in *.blend) opens_file=1 ;; esac
    done
    if [ -z "$opens_file" ]; then
      STARTUP=$USER_DIR/startup.blend
      [ -f "$STARTUP" ] || "$BLENDER" -b --factory-startup \
        --python-expr "import bpy; bpy.ops.wm.save_as_mainfile(filepath='$STARTUP')" >/dev/null 2>&1 || true
      [ -f "$STARTUP" ] && set -- "$STARTUP" "$@"
    fi
  fi
  exec "$BLENDER" "${MODE[@]}" --factory-startup --addons celbound_blender "$@"
fi
echo "blender_run: no Blender binary ($BLENDER); using the bpy wheel" >&2
args=("$@")
for ((i = 0; i < ${#args[@]}; i++)); do
  if [ "${args[i]}" = "--python" ]; then
    script=${args[i + 1]}
    rest=("${args[@]:i+2}")
    [ "${rest[0]:-}" = "--" ] && rest=("${rest[@]:1}")
    CELBOUND_ADDON_PATH=$ROOT/addon exec .venv/bin/python "$script" "${rest[@]}"
  fi
done
echo "blender_run: the bpy fallback needs --python SCRIPT" >&2
exit 2
