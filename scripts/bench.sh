#!/usr/bin/env bash
# Whole-command benchmarks and peers, on this machine, in one run; prints each figure and
# the ratio to its peer. Not part of `cargo test`. Usage: scripts/bench.sh [--quick]
#
# Peers (numpy, scipy, scikit-image) are installed into /tmp/peer-venv from PyPI.
set -euo pipefail
# Read before the loops below reuse the positional parameters.
quick=${1:-}
cd "$(dirname "$0")/.."
root=$(pwd)
venv=/tmp/peer-venv
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/pip" install -q numpy scipy scikit-image >/dev/null

cargo build --release -q
bin="$root/target/release/snowscape"

# Best of N wall-clock seconds of a command.
best_of() {
  local n=$1; shift
  local best=""
  for _ in $(seq "$n"); do
    local t0 t1 dt
    t0=$(date +%s.%N)
    "$@" >/dev/null 2>&1
    t1=$(date +%s.%N)
    dt=$(echo "$t1 - $t0" | bc -l)
    if [ -z "$best" ] || [ "$(echo "$dt < $best" | bc -l)" = 1 ]; then best=$dt; fi
  done
  printf '%.3f' "$best"
}

echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')"
echo

# 1. Voxelize the lantern at 5 mm (about 480x320x480 here; issue 2 target < 2 s).
"$bin" new lantern | sed -E 's/^voxel *= *[0-9.]+/voxel = 0.005/' > "$work/lantern5mm.toml"
t=$(best_of 3 "$bin" run "$work/lantern5mm.toml" --stages voxelize --out "$work/v5")
dims=$(python3 -c "import json;print(json.load(open('$work/v5/report.json'))['grid']['dims'])")
vox=$(python3 -c "import json;print(json.load(open('$work/v5/report.json'))['stages']['voxelize']['seconds'])")
echo "voxelize lantern 5 mm $dims: stage ${vox} s (whole command ${t} s; target < 2 s)"

# 2. Accumulate the lantern: 1 cm (target <= 10 s, with 25 cm of snow) and preview 2 cm
#    (target <= 2 s): the built-in scene (20 cm), the same with 25 cm, and 25 cm in the
#    snowfall crate's benchmark weather (cloud -2 C, a 0.3 m/s wind and one vortex).
"$bin" new lantern | sed -E 's/^depth *= *[0-9.]+/depth = 0.25/' > "$work/lantern25.toml"
for case in "lantern final" "lantern preview" "$work/lantern25.toml final"; do
  set -- $case
  "$bin" run "$1" --quality "$2" --stages accumulate --out "$work/acc" >/dev/null
  python3 - "$work/acc/report.json" "$(basename "$1" .toml) $2" <<'PY'
import json, sys
r = json.load(open(sys.argv[1])); a = r['stages']['accumulate']
print(f"accumulate {sys.argv[2]:18s} dims {r['grid']['dims']}: {a['seconds']:.2f} s, "
      f"{a['parcels_launched']} parcels, {a['parcels_launched']/max(a['seconds'],1e-9):,.0f} parcels/s, "
      f"{a['wind_frames']} wind frames, open depth {a['mean_depth_open_m']:.3f} m")
PY
done
cargo run --release -q -p snowscape-snowfall --features bench --example acc_timing -- 1cm wind | sed 's/^/accumulate bench weather 25 cm /'

# 3. Render the lantern, full mode, 640x360 (target <= 1 s) and 1280x720 (target <= 3 s).
"$bin" run lantern --stages accumulate --out "$work/snow" >/dev/null
for size in "640 360" "1280 720"; do
  set -- $size
  "$bin" new lantern | python3 scripts/camera_size.py "$1" "$2" > "$work/lantern-$1.toml"
  "$bin" render "$work/lantern-$1.toml" --snow "$work/snow/snow.npy" --out "$work/r-$1" --mode full >/dev/null
  python3 -c "
import json; r=json.load(open('$work/r-$1/report.json'))['stages']['render']
print(f\"render lantern full {r['width']}x{r['height']}: {r['seconds']:.2f} s, {r['triangles']} triangles\")"
done

# 3b. Melt: 3 h of lantern-sunny's sun on the lantern's 1 cm snow (target <= 10 s), and the
# conduction's throughput beside the memory-bandwidth bound (about 9 GiB/s copied on the
# development machine, i.e. about 18 GiB/s of traffic; each update streams about 88 bytes).
"$bin" run lantern-sunny --stages accumulate --out "$work/sunny" >/dev/null
"$bin" new lantern-sunny | sed 's/^hours = 6.0 /hours = 3.0 /' > "$work/sunny3.toml"
"$bin" run "$work/sunny3.toml" --stages melt --snow "$work/sunny/snow.npy" --out "$work/melt3" >/dev/null
python3 -c "
import json; m=json.load(open('$work/melt3/report.json'))['stages']['melt']
ups = m['conduction_substeps'] * m['snow_voxels']
rate = ups / max(m['conduction_seconds'], 1e-9)
bound = 18 * 2**30 / 88
print(f\"melt lantern 1 cm 3 h: {m['seconds']:.2f} s (surface {m['surface_seconds']:.2f}, view {m['view_seconds']:.2f}, \"
      f\"energy {m['energy_seconds']:.2f}, conduction {m['conduction_seconds']:.2f}, water {m['water_seconds']:.2f}); \"
      f\"conduction {rate/1e6:.0f} M updates/s, {rate/bound:.2f} of the bandwidth bound ({bound/1e6:.0f} M/s)\")"

# 3c. The snowfall animation (issue 13 targets): 100 000 flakes simulated and drawn over the
# cached backdrop at 1280x720 in <= 1 s a frame, 20 000 at 640x360 in <= 0.2 s a frame (the
# hut's heavy snowfall, `count` flakes in its region, 48 frames, the steady frames: simulate
# + draw, the start apart). The region holds about 4.5 times the flakes in view, so the last
# two cases put 100 000 and 20 000 flakes in view (drawn). Then the lantern's time-lapse,
# 24 frames at preview, <= 60 s whole.
"$bin" run hut --stages accumulate --out "$work/hut" >/dev/null
for case in "1280 720 100000" "640 360 20000" "1280 720 450000" "640 360 90000"; do
  set -- $case
  "$bin" new hut | python3 scripts/camera_size.py "$1" "$2" |
    sed -e "s/^rate = 600.0 /count = $3 /" -e 's/^duration = 4.0 /duration = 2.0 /' \
        -e 's/^preview_width = 480 /preview_width = 0 /' >"$work/hut-$1.toml"
  "$bin" run "$work/hut-$1.toml" --stages snowfall --snow "$work/hut/snow.npy" --out "$work/sf-$1" >/dev/null
  python3 -c "
import json; s=json.load(open('$work/sf-$1/report.json'))['stages']['snowfall']; m=s['simulation']
n = s['frames_drawn']
print(f\"snowfall hut $1x$2 count $3: {(s['simulate_seconds'] + s['draw_seconds']) / (n - 1):.3f} s a frame \"
      f\"(simulate {s['simulate_seconds'] / (n - 1):.3f}, draw {s['draw_seconds'] / n:.3f}; {m['alive_mean']:.0f} alive, \"
      f\"{s['drawn_mean']:.0f} drawn, {s['marched_mean']:.0f} marched), start {s['start_seconds']:.2f} s, backdrop {s['backdrop_seconds']:.2f} s, \"
      f\"whole stage {s['seconds']:.2f} s for {n} frames\")"
done
t=$(best_of 1 "$bin" run lantern-timelapse --quality preview --out "$work/lapse")
echo "snowfall lantern-timelapse preview, 24 frames: ${t} s whole command (target <= 60 s)"

# 4. The demo end to end.
t=$(best_of 1 "$bin" demo --out "$work/demo")
echo "demo (lantern, final quality, all stages): ${t} s"
echo

# 5. Peers on the same inputs (each script prints its own figures and ratio inputs).
for p in scripts/peers/*.py; do
  [ -f "$p" ] || continue
  echo "== peer $(basename "$p")"
  "$venv/bin/python" "$p" || echo "(peer $p failed)"
done

# ---- Mitsuba 3 peer (issue 3: "volpath, 16 spp, about 38 s for a similar 640x360 snow volume") ----
# Renders the lantern's snow grid, solid grid, camera and sun with Mitsuba's volumetric path
# tracer and prints its render seconds over our render stage's, both on this machine now.
# Variant: MITSUBA_VARIANT (default scalar_rgb; llvm_ad_rgb needs a libLLVM newer than 15, named
# by DRJIT_LIBLLVM_PATH). Minutes of work, so --quick leaves it out.
if [ "$quick" != "--quick" ]; then
  echo
  echo "== peer mitsuba (volpath, ${MITSUBA_SPP:-16} spp, 640x360)"
  if "$venv/bin/pip" install -q mitsuba pillow >/dev/null; then
    "$bin" render "$work/lantern-640.toml" --snow "$work/snow/snow.npy" --out "$work/r-640-mi" \
      --mode full >/dev/null
    "$venv/bin/python" scripts/peers/mitsuba_snow.py --scene "$work/lantern-640.toml" \
      --snow "$work/snow/snow.npy" --solid "$work/snow/solid.npy" --ours "$work/r-640-mi/report.json" \
      --bin "$bin" --spp "${MITSUBA_SPP:-16}" --variant "${MITSUBA_VARIANT:-scalar_rgb}" \
      --out "${MITSUBA_PNG:-$work/mitsuba.png}" || echo "(peer mitsuba failed)"
  else
    echo "(could not install mitsuba from PyPI; peer skipped)"
  fi
fi
# ---- end of Mitsuba peer ----

if [ "$quick" != "--quick" ]; then
  echo
  echo "== criterion benches (ours; compare with the peers above)"
  # The benches sit behind each crate's `bench` feature, out of `cargo test`'s way.
  feats=$(for c in geometry render snowfall surface texture voxel; do printf 'snowscape-%s/bench,' "$c"; done)
  cargo bench --workspace --features "${feats%,}" -q 2>&1 | grep -E '^[a-z].*time:|^[A-Za-z0-9_/ -]+ +time:' || true
fi
