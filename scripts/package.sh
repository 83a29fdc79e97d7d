#!/usr/bin/env bash
# Builds dist/: the Blender add-on in both install formats, each carrying the compiled core.
#   dist/celbound-<version>-extension.zip    Blender 4.2+ extension: blender_manifest.toml + wheels/celbound-*.whl
#   dist/celbound_blender-<version>-legacy.zip  legacy add-on (bl_info) for Blender 3.4-4.1: the celbound package
#                                               (with _core) vendored in celbound_blender/lib/
# The core wheel is built by this machine's .venv Python (3.11: the Python of Debian's Blender 3.4 and of
# Blender 4.1-4.5), so both zips cover Python 3.11 on linux x86_64 only.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
VERSION=$(sed -n 's/^version = "\(.*\)"/\1/p' addon/celbound_blender/blender_manifest.toml)
WORK=$ROOT/build/package
rm -rf "$WORK" && mkdir -p "$WORK/wheels" dist
echo "package: building the core wheel"
.venv/bin/python -m pip wheel -q --disable-pip-version-check --no-build-isolation --no-deps . -w "$WORK/wheels"
WHEEL=$(cd "$WORK/wheels" && ls celbound-*.whl | head -n1)
echo "package: $WHEEL"
copy_addon() {  # copy_addon DEST: the add-on sources without caches
  mkdir -p "$1"
  (cd addon/celbound_blender && find . -name '__pycache__' -prune -o -type f ! -name '*.pyc' -print) |
    while read -r f; do mkdir -p "$1/$(dirname "$f")"; cp "addon/celbound_blender/$f" "$1/$f"; done
}
# Extension: files at the zip's root, the wheel listed in the manifest.
EXT=$WORK/extension
copy_addon "$EXT"
mkdir -p "$EXT/wheels" && cp "$WORK/wheels/$WHEEL" "$EXT/wheels/"
sed -i "s|^# CELBOUND_WHEELS$|platforms = [\"linux-x64\"]\nwheels = [\"./wheels/$WHEEL\"]|" "$EXT/blender_manifest.toml"
rm -f "dist/celbound-$VERSION-extension.zip"
(cd "$EXT" && "$ROOT/.venv/bin/python" -m zipfile -c "$ROOT/dist/celbound-$VERSION-extension.zip" ./*)
# Legacy: one top-level folder, the core unpacked into lib/.
LEG=$WORK/legacy/celbound_blender
copy_addon "$LEG"
rm -f "$LEG/blender_manifest.toml"
mkdir -p "$LEG/lib"
.venv/bin/python -m zipfile -e "$WORK/wheels/$WHEEL" "$WORK/unpacked"
cp -r "$WORK/unpacked/celbound" "$LEG/lib/"
rm -f "dist/celbound_blender-$VERSION-legacy.zip"
(cd "$WORK/legacy" && "$ROOT/.venv/bin/python" -m zipfile -c "$ROOT/dist/celbound_blender-$VERSION-legacy.zip" celbound_blender)
ls -l dist/
