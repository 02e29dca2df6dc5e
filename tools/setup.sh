#!/usr/bin/env bash
# Set up FBA Studio from a checkout on Debian 12 / Ubuntu 24.04 (as root, or as a user with sudo):
#   1. the Debian packages for a virtual display, OpenGL (Mesa) and Qt's xcb plugin, and python3-venv/pip
#      (only those missing; `apt-get update` first);
#   2. a virtual environment .venv in the checkout, with FBA Studio (editable) and its test/dev extras.
# Debian's and Ubuntu's python3 are marked EXTERNALLY-MANAGED (PEP 668): pip refuses to install into them,
# so nothing is installed outside .venv. Idempotent: a second run only checks.
#   PYTHON=python3.12 bash tools/setup.sh    another interpreter (>= 3.11) for the venv
#   FBA_EXTRAS=test bash tools/setup.sh      lighter extras (default: dev = test + photo + ruff)
#   FBA_SKIP_APT=1 bash tools/setup.sh       leave the Debian packages alone (installed some other way)
set -euo pipefail
cd "$(dirname "$0")/.."

PYTHON=${PYTHON:-python3}
EXTRAS=${FBA_EXTRAS:-dev}
VENV=.venv

DEBIAN_PACKAGES=(
  python3 python3-venv python3-pip           # the venv's interpreter, ensurepip
  xvfb xauth x11-utils                       # virtual X display (xvfb-run) for machines with no screen
  libgl1 libegl1 libglx-mesa0 libgl1-mesa-dri libosmesa6   # OpenGL via Mesa's software rasteriser
  libxkbcommon0 libxkbcommon-x11-0 libxcb-cursor0 libxcb-icccm4 libxcb-image0 libxcb-keysyms1
  libxcb-randr0 libxcb-render-util0 libxcb-shape0 libxcb-xinerama0 libxcb-xfixes0 libxcb-xkb1
  libxrender1 libxi6 libxext6 libsm6 libice6 libdbus-1-3 libfontconfig1 libfreetype6   # Qt's xcb plugin
  libglib2.0-0                               # Qt itself (QtCore links GLib; Ubuntu 24.04: libglib2.0-0t64)
  fonts-dejavu-core
)

say() { echo "setup: $*"; }

if [ -n "${FBA_SKIP_APT:-}" ]; then
  say "FBA_SKIP_APT: not checking the Debian packages"
elif command -v dpkg-query >/dev/null 2>&1 && command -v apt-get >/dev/null 2>&1; then
  missing=()
  for p in "${DEBIAN_PACKAGES[@]}"; do   # Ubuntu 24.04 renamed some libraries NAMEt64 (apt maps NAME to it)
    dpkg-query -W -f='${db:Status-Status}\n' "$p" "${p}t64" 2>/dev/null | grep -qx installed || missing+=("$p")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    if [ "$(id -u)" -eq 0 ]; then SUDO=()
    elif command -v sudo >/dev/null 2>&1; then SUDO=(sudo)
    else
      echo "setup: error: these Debian packages are missing and there is no sudo: ${missing[*]}" >&2
      echo "setup: ask an administrator to run: apt-get install ${missing[*]}" >&2
      exit 1
    fi
    say "installing ${#missing[@]} Debian packages: ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    "${SUDO[@]}" apt-get update -q
    "${SUDO[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
  else
    say "the Debian packages are all installed"
  fi
else
  say "no apt-get/dpkg here: install the equivalents of: ${DEBIAN_PACKAGES[*]}" >&2
fi

if ! "$PYTHON" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; then
  echo "setup: error: FBA Studio needs Python >= 3.11; $PYTHON is $("$PYTHON" -V 2>&1 || echo missing)" >&2
  echo "setup: choose another with PYTHON=python3.12 bash tools/setup.sh" >&2
  exit 1
fi

if [ ! -x "$VENV/bin/python" ] || ! "$VENV/bin/python" -m pip --version >/dev/null 2>&1; then
  say "creating the virtual environment $VENV with $("$PYTHON" -V 2>&1) ($(command -v "$PYTHON"))"
  rm -rf "$VENV"
  "$PYTHON" -m venv "$VENV"
fi
say "installing FBA Studio and its [$EXTRAS] extras into $VENV"
"$VENV/bin/python" -m pip install --disable-pip-version-check -q -e ".[$EXTRAS]"
"$VENV/bin/fba" --version
say "done. Start the editor with .venv/bin/fba-studio (no screen: xvfb-run -a .venv/bin/fba-studio);" \
    "run the tests with .venv/bin/python -m pytest"
