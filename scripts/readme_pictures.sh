#!/usr/bin/env bash
# Renders the README's pictures (docs/images/*.jpg) from the built-in scenes:
#   scripts/readme_pictures.sh [python]
# `python` (default python3) needs Pillow, for the scaling to 800 pixels and the JPEG.
# Takes a few minutes on 2 cores; the scenes and the edits are the README's captions.
set -euo pipefail
py=${1:-python3}
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
cargo build --release --quiet
bin=target/release/snowscape
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# The demo: full and polygons-only renders of the built-in lantern (wet snow).
"$bin" demo --out "$work/lantern"
"$bin" render lantern --snow "$work/lantern/snow.npy" --mode both --out "$work/lantern_both"
# The lantern in dry, cold snow.
"$bin" new lantern |
    sed -e 's/^ground_temperature = [-0-9.]*/ground_temperature = -9.0/' \
        -e 's/^cloud_temperature = [-0-9.]*/cloud_temperature = -14.0/' >"$work/lantern_dry.toml"
"$bin" run "$work/lantern_dry.toml" --out "$work/lantern_dry"
# The hut in its own weather and in wet snow; the garden.
"$bin" run hut --out "$work/hut"
"$bin" new hut |
    sed -e 's/^ground_temperature = [-0-9.]*/ground_temperature = -0.5/' >"$work/hut_wet.toml"
"$bin" run "$work/hut_wet.toml" --out "$work/hut_wet"
"$bin" run garden --out "$work/garden"
# The hut in a south-westerly gale: six hours of drifting snow (the thesis's future work).
"$bin" new hut |
    sed -e 's/^wind = \[0.5, 0.0, 0.2\]/wind = [4.0, 0.0, -2.0]/' \
        -e 's/^# roughness = 0.0 .*/roughness = 0.02/' \
        -e 's/^ground_temperature = -3.0/ground_temperature = -1.5/' >"$work/hut_gale.toml"
printf '\n[snowfall.drift]\nduring = 4.0\nafter = 2.0\nthreshold = 0.25\n' >>"$work/hut_gale.toml"
"$bin" run "$work/hut_gale.toml" --stages voxelize,accumulate,render --out "$work/hut_gale"
# Snowmelt: the lantern before and after a sunny day (before: its snow, lit at the melt's
# start), the hut's chimney melting the roof's snow.
"$bin" run lantern-sunny --out "$work/sunny"
"$bin" render lantern-sunny --snow "$work/sunny/snow.npy" --out "$work/sunny_before"
"$bin" run hut-chimney --out "$work/chimney"

# Falling snow (the seed's chapter 5): the hut in heavy snowfall (two of its four seconds, for
# the README's animation), and the lantern's cover growing under ぼたん雪 (its time-lapse).
"$bin" new hut |
    sed -e 's/^duration = 4.0 /duration = 2.0 /' \
        -e 's/^preview_width = 480 /preview_width = 360 /' >"$work/hut_snowfall.toml"
"$bin" run "$work/hut_snowfall.toml" --out "$work/hut_snowfall"
"$bin" new lantern-timelapse |
    sed -e 's/^# preview_width = 480 /preview_width = 360 /' >"$work/lantern_lapse.toml"
"$bin" run "$work/lantern_lapse.toml" --out "$work/lantern_lapse"

mkdir -p docs/images
# Single flakes, large, as the animation draws them (the render crate's gallery example).
cargo run --release --quiet -p snowscape-render --features bench --example flake_gallery -- \
    docs/images/flake_gallery.png
# The animated previews as the program writes them (APNG).
cp "$work/hut_snowfall/snowfall_preview.png" docs/images/hut_snowfall.png
cp "$work/lantern_lapse/snowfall_preview.png" docs/images/lantern_timelapse.png
"$py" - "$work" <<'EOF'
import sys
from PIL import Image

work = sys.argv[1]
for src, dst in [
    ("lantern/image.png", "lantern_full"),
    ("lantern_both/image_polygon.png", "lantern_polygon"),
    ("lantern_dry/image.png", "lantern_dry"),
    ("hut/image.png", "hut"),
    ("hut_wet/image.png", "hut_wet"),
    ("garden/image.png", "garden"),
    ("hut_gale/image.png", "hut_gale"),
    ("sunny_before/image.png", "lantern_sunny_before"),
    ("sunny/image.png", "lantern_sunny_after"),
    ("chimney/image.png", "hut_chimney"),
    ("hut_snowfall/frames/snowfall_0024.png", "hut_snowfall"),
    ("lantern_lapse/frames/snowfall_0023.png", "lantern_snowfall"),
]:
    im = Image.open(f"{work}/{src}").convert("RGB")
    im = im.resize((800, round(800 * im.height / im.width)), Image.LANCZOS)
    im.save(f"docs/images/{dst}.jpg", quality=90)
    print(f"docs/images/{dst}.jpg", im.size)
EOF
