#!/usr/bin/env bash
# Install what FBA Studio needs on a fresh Debian/Ubuntu machine: the Debian packages for a
# virtual display, OpenGL (Mesa) and Qt's xcb plugin, then the Python package with its test
# and dev extras. Idempotent; uses sudo when not run as root.
set -euo pipefail
cd "$(dirname "$0")/.."

SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"

DEBIAN_PACKAGES=(
  xvfb xauth x11-utils                       # virtual X display (xvfb-run) for headless machines
  libgl1 libegl1 libglx-mesa0 libgl1-mesa-dri libosmesa6   # OpenGL via Mesa's software rasteriser
  libxkbcommon0 libxkbcommon-x11-0 libxcb-cursor0 libxcb-icccm4 libxcb-image0 libxcb-keysyms1
  libxcb-randr0 libxcb-render-util0 libxcb-shape0 libxcb-xinerama0 libxcb-xfixes0 libxcb-xkb1
  libxrender1 libxi6 libxext6 libsm6 libice6 libdbus-1-3 libfontconfig1 libfreetype6   # Qt's xcb plugin
  fonts-dejavu-core
)

if command -v apt-get >/dev/null 2>&1; then
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update
  $SUDO apt-get install -y --no-install-recommends "${DEBIAN_PACKAGES[@]}"
else
  echo "setup: no apt-get here; install the equivalents of: ${DEBIAN_PACKAGES[*]}" >&2
fi

python3 -m pip install --upgrade pip
python3 -m pip install -e ".[dev]"
