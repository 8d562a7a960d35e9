#!/usr/bin/env bash
# Installs the independent readers that the interchange tests check snowscape's files with:
# Debian's OpenVDB for Python (snow.vdb), and Blender as a Python module (scene.glb; see
# scripts/blender/setup.sh). Each test says clearly when its reader is missing and skips only
# then; this script never fails the caller for a reader it could not install.
set -uo pipefail
cd "$(dirname "$0")/.."

if /usr/bin/python3 -c "import pyopenvdb" 2>/dev/null; then
    echo "python3-openvdb: present"
elif command -v apt-get >/dev/null; then
    SUDO=""
    [ "$(id -u)" -ne 0 ] && SUDO="sudo"
    { $SUDO apt-get update -qq && $SUDO apt-get install -y -qq python3-openvdb >/dev/null; } \
        && echo "python3-openvdb: installed" \
        || echo "python3-openvdb: could not be installed; the VDB read-back test will skip"
else
    echo "python3-openvdb: no apt-get here; the VDB read-back test will skip"
fi

if [ -f scripts/blender/setup.sh ]; then
    bash scripts/blender/setup.sh || echo "bpy: setup failed; the Blender import test will skip"
fi
exit 0
