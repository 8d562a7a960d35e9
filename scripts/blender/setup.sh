#!/usr/bin/env bash
# Sets up Blender as a Python module (bpy) for the Blender import test (tests/blender.rs) and
# scripts/blender/render_demo.py: a virtual environment at ${SNOWSCAPE_BPY_VENV:-target/bpy-venv}
# (relative to the repository root) with bpy==5.0.1 from PyPI, which needs CPython 3.11.
#
# Promises: idempotent (a venv whose python already imports bpy 5.0.1 is left as it is, in
# about a second); prints what it did; never fails its caller. When python3.11, the venv
# module, PyPI or the wheel is unavailable it says why and exits 0, and the test then skips
# with a message naming this script.
#
# Environment: SNOWSCAPE_BPY_VENV (where the venv goes), SNOWSCAPE_PYTHON311 (the CPython
# 3.11 to build it from; default: python3.11 on the PATH).
set -u
cd "$(dirname "$0")/../.." || exit 0

BPY_VERSION="5.0.1"
VENV="${SNOWSCAPE_BPY_VENV:-target/bpy-venv}"
PY311="${SNOWSCAPE_PYTHON311:-python3.11}"

say() { echo "blender setup: $*"; }
give_up() {
    say "$*"
    say "bpy is not installed; the Blender import test will be skipped."
    exit 0
}

if [ -x "$VENV/bin/python" ] &&
    "$VENV/bin/python" -c "import bpy, sys; sys.exit(0 if bpy.app.version_string.split()[0] == '$BPY_VERSION' else 1)" >/dev/null 2>&1; then
    ver=$("$VENV/bin/python" -c "import bpy; print(bpy.app.version_string)" 2>/dev/null)
    say "bpy $ver already installed in $VENV; nothing to do."
    exit 0
fi

if ! command -v "$PY311" >/dev/null 2>&1; then
    give_up "no $PY311 on the PATH (bpy $BPY_VERSION needs CPython 3.11; set SNOWSCAPE_PYTHON311 to one)."
fi
pyver=$("$PY311" -c 'import sys; print("%d.%d" % sys.version_info[:2])' 2>/dev/null) ||
    give_up "$PY311 does not run."
if [ "$pyver" != "3.11" ]; then
    give_up "$PY311 is Python $pyver, but bpy $BPY_VERSION needs 3.11."
fi

if [ ! -x "$VENV/bin/python" ]; then
    say "creating a virtual environment in $VENV with $PY311 ($("$PY311" --version 2>&1))"
    mkdir -p "$(dirname "$VENV")"
    "$PY311" -m venv "$VENV" || give_up "could not create the venv in $VENV (python3.11 -m venv failed)."
fi

say "installing bpy==$BPY_VERSION into $VENV (a ~400 MB wheel; a few minutes the first time)"
start=$(date +%s)
if ! "$VENV/bin/python" -m pip install --disable-pip-version-check --quiet "bpy==$BPY_VERSION"; then
    give_up "pip install bpy==$BPY_VERSION failed (no network, PyPI unreachable, or no wheel for this platform)."
fi
if ! ver=$("$VENV/bin/python" -c "import bpy; print(bpy.app.version_string)" 2>&1); then
    give_up "bpy was installed but does not import: $(echo "$ver" | tail -n 1)"
fi
say "installed bpy $ver in $VENV in $(($(date +%s) - start)) s."
exit 0
