#!/usr/bin/env bash
# Regenerates the Mitsuba 3 reference of the render stage (issue 14, item 4) in this folder:
# lantern_200x150.exr (linear RGB float32, no exposure), lantern_200x150.png (a preview),
# lantern_200x150.json (how it was made), snow_mask.png and shadow_mask.png (0/255) with the
# mask renders' sources (transmittance.npy, sun_single_scatter.npy), then compares our render
# with it (compare_reference.py: exposure-matched error over snow pixels, snow in shadow,
# side_by_side.png). A benchmark, not a CI test: the reference takes hours on 2 cores.
#
# Usage: scripts/peers/reference/regenerate.sh [SPP_PER_RENDER [RENDERS]]
#   defaults 256 and 16: seeds 1..16, 4096 spp in all; the two-seed noise figure compares the
#   mean of seeds 1..8 with that of seeds 9..16 (2048 spp each).
# Or, from scripts/bench.sh, source this file and call `mitsuba_reference "$bin" "$venv"`
# (regenerate) or `mitsuba_reference_compare "$bin" "$venv"` (compare only, seconds).

mitsuba_reference() {
  local bin=$1 venv=$2 spp=${3:-256} renders=${4:-16}
  local root ref work
  root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)
  ref="$root/scripts/peers/reference"
  work=$(mktemp -d)
  "$venv/bin/pip" install -q mitsuba numpy scipy scikit-image pillow >/dev/null
  # The lantern at 200x150 (its 1280x960 camera's 4:3), our render with its linear EXR, and
  # the solid grid's labels (each object's material).
  "$bin" new lantern | python3 "$root/scripts/camera_size.py" 200 150 >"$work/lantern-200.toml"
  "$bin" run "$work/lantern-200.toml" --out "$work/ours" --exr >/dev/null
  # Mitsuba renders under nice: the machine is shared.
  nice -n 19 "$venv/bin/python" "$root/scripts/peers/mitsuba_snow.py" \
    --scene "$work/lantern-200.toml" --snow "$work/ours/snow.npy" --solid "$work/ours/solid.npy" \
    --labels "$work/ours/labels.npy" --ours "$work/ours/report.json" --bin "$bin" \
    --spp "$spp" --max-depth 256 --rr-depth 256 --repeat "$renders" --seed 1 \
    --out "$ref/lantern_200x150.png" --exr "$ref/lantern_200x150.exr" \
    --masks "$ref" --mask-spp 128 --meta "$ref/lantern_200x150.json"
  "$venv/bin/python" "$root/scripts/peers/compare_reference.py" --ours "$work/ours/image.exr" \
    --ref "$ref/lantern_200x150.exr" --masks "$ref" --out "$ref/side_by_side.png" \
    --json "$ref/comparison.json"
  rm -rf "$work"
}

# Our render against the committed reference (seconds, not hours): the same 200x150 lantern,
# our linear EXR, the comparison; warns if our snow.npy is no longer the reference's.
# Usage: source this file; mitsuba_reference_compare "$bin" "$venv" [OUT_PNG]
mitsuba_reference_compare() {
  local bin=$1 venv=$2 out=${3:-}
  local root ref work
  root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)
  ref="$root/scripts/peers/reference"
  work=$(mktemp -d)
  "$venv/bin/pip" install -q mitsuba numpy pillow >/dev/null
  "$bin" new lantern | python3 "$root/scripts/camera_size.py" 200 150 >"$work/lantern-200.toml"
  "$bin" run "$work/lantern-200.toml" --out "$work/ours" --exr >/dev/null
  "$venv/bin/python" "$root/scripts/peers/compare_reference.py" --ours "$work/ours/image.exr" \
    --ref "$ref/lantern_200x150.exr" --masks "$ref" --snow "$work/ours/snow.npy" \
    --out "${out:-$work/side_by_side.png}"
  rm -rf "$work"
}

# Run when executed, not when sourced.
if [ "${BASH_SOURCE[0]}" = "$0" ]; then
  set -euo pipefail
  root=$(cd "$(dirname "$0")/../../.." && pwd)
  venv=/tmp/peer-venv
  [ -x "$venv/bin/python" ] || python3 -m venv "$venv"
  (cd "$root" && cargo build --release -q)
  mitsuba_reference "$root/target/release/snowscape" "$venv" "${1:-256}" "${2:-16}"
fi
