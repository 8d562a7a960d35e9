#!/usr/bin/env bash
# Hashes of every output file of the three built-in scenes at preview quality, for checking
# that a restructuring changed no result:
#   scripts/output_hashes.sh [BIN] > hashes.txt     (BIN default target/release/snowscape)
# Each scene runs with --exr (so image.exr is covered) and the lantern is re-rendered with
# --mode both (image_polygon.png). report.json is left out: it holds timings.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${1:-$root/target/release/snowscape}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for scene in lantern hut garden; do
    "$bin" run "$scene" --quality preview --exr --out "$work/$scene" >/dev/null
done
"$bin" render lantern --quality preview --snow "$work/lantern/snow.npy" --mode both \
    --out "$work/lantern_both" >/dev/null
cd "$work"
find . -type f ! -name report.json | sort | xargs sha256sum
