#!/usr/bin/env bash
# Sets up a fresh machine for Celbound: system packages (Debian), a virtual environment in .venv with the
# pinned Python packages, and the celbound package built from this checkout. Safe to run again.
set -euo pipefail
cd "$(dirname "$0")/.."

# The C++ build and tests; clang and libclang-rt-dev (its sanitizer and libFuzzer runtimes) for scripts/fuzz.sh;
# Debian's Blender 3.4 (system Python 3.11) with numpy for `blender -b` runs; and the X11/GL client libraries
# that the bpy wheel (Blender 4.5 as a module) loads even headless; Xvfb (with xauth, which xvfb-run needs)
# for the tests and scripts that open a real Blender window (tests/blender/test_viewport_window.py,
# scripts/viewport_measure.sh; they skip or stop without it).
APT_PACKAGES=(build-essential libglm-dev libgtest-dev clang libclang-rt-dev
              blender python3-numpy ffmpeg
              libgl1 libglx0 libegl1 libx11-6 libxext6 libxfixes3 libxi6 libxrender1 libxxf86vm1 libxkbcommon0
              libsm6 libice6 xvfb xauth)
missing=()
for p in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing Debian packages: ${missing[*]}"
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

PYTHON=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  echo "setup: creating .venv"
  "$PYTHON" -m venv .venv
fi
.venv/bin/python -m pip install -q --disable-pip-version-check -r requirements-dev.txt
echo "setup: building and installing celbound"
.venv/bin/python -m pip install -q --disable-pip-version-check --no-build-isolation --no-deps .
