#!/usr/bin/env python3
"""Peer for the render stage (issues 3 and 14): Mitsuba 3's volumetric path tracer (`volpath`)
on the same snow, obstacles, materials, sun, sky and camera as a `snowscape render`: timed
against our render stage (issue 3), and, with `--exr`, a fair reference image to compare our
render with (issue 14, item 4; `compare_reference.py` does the comparison).

What it renders (the same inputs as ours, read from the run's files):
  - the snow: a heterogeneous medium, isotropic phase function, single-scattering albedo
    ALBEDO (0.99), extinction sigma_t * density (1/m). sigma_t defaults to ours: the render's
    gamma (250 1/m) times the mean density of its 1/f noise, rho_bar (0.483 for the lantern's
    seed 7, so 120.7 1/m), read by regenerating the very noise our render uses (`snowscape
    noise` with the seed `mix64(run seed ^ 0x6e6f697365)`, crates/render/src/render.rs
    `noise_volume`; texels are min/max-normalised to 0..1, crates/texture/src/noise.rs) and
    averaging its texels as crates/render/src/volume.rs `NoiseVolume::mean` does. The density
    is, by default (`--snow-field cover`), our render's own snow: the field c = max(snow,
    solid) of crates/render/src/cover.rs, grown by blur_passes + 2 voxels on the four sides
    (border columns repeated), blurred blur_passes times by the 3x3x3 box filter (zeros
    outside, crates/surface/src/blur.rs), taken through our `snow_fraction` ramp
    clamp((c - threshold) / 0.2 + 0.5, 0, 1) (crates/render/src/volume.rs) and kept only where
    the blurred snow makes at least 30 % of c (cover.rs SNOW_SHARE; elsewhere the blurred
    solid alone would make a haze around bare stone). So the medium ends where our snow
    surface lies. `--snow-field raw` uses snow.npy's fill as the density instead (the old
    behaviour). The grid is split into boxes along y where layers hold no snow, each cropped
    to its snow (`snow_boxes`), so Mitsuba's one majorant per medium is not spent on empty
    air; no snow is dropped. Voxel (i, j, k) has its centre at origin + h (i + 0.5, j + 0.5,
    k + 0.5) (design.md section 2); Mitsuba's grid is cell-centred too and indexed [z, y, x],
    so the array is transposed to that order.
  - the obstacles and the ground inside the domain: with `--labels labels.npy` (the solid
    grid's labels: 0 air, 1 ground, n + 2 object n in scene order) each label's voxels,
    lightly blurred and meshed with scikit-image's marching cubes at 0.5, with a two-sided
    diffuse BSDF of that object's material albedo (linear RGB, resolved from the scene TOML:
    a preset, a [materials.NAME] table or an inline table; presets as in
    crates/core/src/material.rs); the ground gets the scene's ground material (soil by
    default). Without labels, `solid.npy` (0/1) as one grey material, as before. Where a
    triangle lies in a snow box its outside is that box's medium, so paths that bounce off the
    ground or the lantern stay in the snow.
  - beyond the domain (`--surround slab`, the default): our surround is level snow of the
    domain's median border depth (report.json `surround_depth`) on the ground; here it is a
    slab of the same medium, homogeneous at sigma_t (the noise's mean), from the ground to
    that depth (0.21 m, about 25 optical depths: as deep as snow needs to be), four boxes
    around the domain out to 60 m, 0.1 mm off the domain's walls (coincident medium
    boundaries would leak), on a plane of the ground's material. `--surround plane`: the old
    white diffuse strips.
  - light (`--sky clear`, the default): our sky exactly (crates/render/src/sky.rs
    `Sky::clear`, replicated below) as a lat-long `envmap`: sky radiance seen along d is
    I_a * radiance(d) / mean_luminance (crates/render/src/integrator.rs `shade_hit`), with
    the zenith/horizon gradient, the dim grey below the horizon and the aureole around the sun;
    and the sun as a `directional` emitter of our colour sun_color(elevation) with irradiance
    pi * I_0 * c_sun (so a Lambertian of albedo a facing it reads I_0 c_sun a, as in ours).
    I_0 and I_a are the scene's [render] i_0 and i_a (defaults 1 and 0.3). No exposure is
    applied: the EXR is at our scale before our exposure (1.15 by default). `--sky constant`:
    the old constant bluish sky and a 1.4 sun.
  - camera: the scene's pinhole camera (position, look_at, up, vertical fov, width x height),
    box pixel filter by default (ours averages samples inside each pixel).

It times the scene load (mi.load_dict, including Mitsuba's BVH build) and the render call
(mi.render until the image is evaluated) separately, writes a tone-mapped sRGB PNG, and prints
the ratio of Mitsuba's render seconds to our render stage's seconds (from our report.json).
With `--exr` it also writes the linear RGB float32 image (the mean of the `--repeat` renders,
seeds --seed, --seed + 1, ...) and prints the two-seed noise figure (the median over snow
pixels of |L1 - L2| / ((L1 + L2) / 2), luminance) when there are two renders. With `--masks DIR`
it writes, beside it, snow_mask.png and shadow_mask.png (0/255) and their source images, made
by two cheap Mitsuba renders of the same scene:
  - snow: the transmittance from the camera through the snow to whatever lies behind it (the
    media made purely absorbing, every solid and the sky emitting 1, nothing else); a pixel is
    snow where under 5 % of it is seen past the snow (`--snow-tmax`), so edge pixels that mix
    snow with sky or stone are left out;
  - shadow: the sun's single scattering alone (no sky, max_depth 2): a snow pixel is in shadow
    where it gets under 10 % (`--shadow-frac`) of the median over snow pixels, i.e. the sun
    does not reach the snow the pixel sees (cast shadows and faces turned from the sun).
`--meta FILE` writes how the reference was made (spp, seeds, sigma_t, albedo, times, noise).
With --repeat R > 2 the noise figure compares the mean of the first R/2 renders with that of
the rest (two independent halves). The far field is left out of the snow mask (`--far-mask`).

For the reference, paths run without Russian roulette to 256 events (`--max-depth 256
--rr-depth 256`): in snow of albedo 0.99 Mitsuba's roulette (survival 0.95 a step) makes rare
long paths of weight 100 and more, so at a few thousand spp most pixels sit below their mean
(the median pixel was 4 % low at 32 spp) while a few blaze; without it the pixels are
symmetric about the mean, and the 256-event cut changed the mean snow luminance by under
0.1 % against 1024 events (32 spp tests). scripts/peers/reference/regenerate.sh makes it.

Usage:
  mitsuba_snow.py --scene S.toml --snow snow.npy --solid solid.npy --ours OURS/report.json \
      [--labels labels.npy] [--bin target/release/snowscape] [--out mitsuba.png] [--spp 16] \
      [--max-depth 64] [--variant scalar_rgb|llvm_ad_rgb] [--sigma-t 1/m] [--albedo 0.99] \
      [--repeat 1] [--seed 0] [--exr ref.exr] [--masks DIR] [--meta ref.json] \
      [--sky clear|constant] [--surround slab|plane] [--snow-field cover|raw] \
      [--filter box|gaussian] [--rr-depth 5] [--save-each] [--mask-spp 128] [--far-mask 30]
The reference of scripts/peers/reference/ is made by scripts/peers/reference/regenerate.sh.
llvm_ad_rgb needs a libLLVM that Dr.Jit 1.5's code generates for: Debian 12's LLVM 15 aborts
("Cannot select: fminimum"), LLVM 19 works (set DRJIT_LIBLLVM_PATH); on 2 cores it was slower
than scalar_rgb here, so scalar_rgb is the default.
Without --scene it prints this note and exits 0 (scripts/bench.sh runs it with inputs in its
Mitsuba section; its generic peer loop calls every peer without arguments).
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib

import numpy as np


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scene", help="scene TOML that our render used")
    p.add_argument("--snow", help="snow.npy")
    p.add_argument("--solid", help="solid.npy (optional; without it the ground is a plane at y = 0)")
    p.add_argument("--labels", help="labels.npy (solid labels: 0 air, 1 ground, n + 2 object n); "
                   "gives each object its material")
    p.add_argument("--ours", help="report.json of our render (for the ratio, the grid, the seed)")
    p.add_argument("--bin", default="target/release/snowscape", help="snowscape binary (sun, noise)")
    p.add_argument("--out", default="mitsuba.png", help="PNG to write")
    p.add_argument("--exr", help="also write the linear RGB float32 image (mean of the renders)")
    p.add_argument("--save-each", action="store_true", help="with --exr: also each render "
                   "as NAME_seedS.exr")
    p.add_argument("--masks", help="folder for snow_mask.png and shadow_mask.png (extra renders)")
    p.add_argument("--mask-spp", type=int, default=128, help="samples per pixel of the mask renders")
    p.add_argument("--snow-tmax", type=float, default=0.05,
                   help="snow pixel: at most this much of it is seen past the snow")
    p.add_argument("--shadow-frac", type=float, default=0.1,
                   help="shadow pixel: direct sun under this fraction of the snow's median")
    p.add_argument("--far-mask", type=float, default=30.0, help="snow mask: leave out pixels "
                   "whose view reaches the surround's level beyond this distance, m")
    p.add_argument("--meta", help="JSON file describing how the image was made")
    p.add_argument("--spp", type=int, default=16)
    p.add_argument("--max-depth", type=int, default=64, help="path length (-1: unbounded, "
                   "Russian roulette only)")
    p.add_argument("--rr-depth", type=int, default=5, help="path length where Russian "
                   "roulette starts (Mitsuba's default 5; >= max-depth: none)")
    p.add_argument("--variant", default="scalar_rgb")
    p.add_argument("--sigma-t", type=float, default=None,
                   help="extinction of full snow, 1/m (default: ours, gamma x the noise's mean)")
    p.add_argument("--albedo", type=float, default=0.99)
    p.add_argument("--repeat", type=int, default=1, help="render calls (seeds seed, seed + 1, ...)")
    p.add_argument("--seed", type=int, default=0, help="sampler seed of the first render")
    p.add_argument("--sky", choices=["clear", "constant"], default="clear")
    p.add_argument("--sky-width", type=int, default=1024, help="envmap width (height: half)")
    p.add_argument("--surround", choices=["slab", "plane"], default="slab")
    p.add_argument("--snow-field", choices=["cover", "raw"], default="cover")
    p.add_argument("--sampler", default="independent", help="Mitsuba sampler plugin "
                   "(independent, stratified, multijitter, ldsampler, ...)")
    p.add_argument("--filter", choices=["box", "gaussian"], default="box")
    return p.parse_args()


# ---- the scene's sun, seed and materials ----------------------------------------------------

def sun_from_check(binary, scene):
    """Azimuth and elevation (degrees) as snowscape resolves them, from `snowscape check`."""
    out = subprocess.run([binary, "check", scene], capture_output=True, text=True, check=True).stdout
    for line in out.splitlines():
        if line.startswith("sun:"):
            # "sun: azimuth 154.9°, elevation 28.9°, 850 W/m²"
            parts = line.replace("°", "").replace(",", " ").split()
            return float(parts[parts.index("azimuth") + 1]), float(parts[parts.index("elevation") + 1])
    raise RuntimeError(f"no sun line in `{binary} check {scene}`")


def to_sun(azimuth_deg, elevation_deg):
    """Unit vector toward the sun: azimuth clockwise from north (-z), +x east, +y up."""
    a, e = np.radians(azimuth_deg), np.radians(elevation_deg)
    return np.array([np.sin(a) * np.cos(e), np.sin(e), -np.cos(a) * np.cos(e)])


M64 = (1 << 64) - 1


def mix64(z):
    """crates/core/src/rng.rs `mix64` (SplitMix64's finaliser)."""
    z = (z + 0x9E3779B97F4A7C15) & M64
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & M64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & M64
    return z ^ (z >> 31)


def noise_mean(binary, run_seed, size, beta):
    """rho_bar of our render's noise: the texture crates/render/src/render.rs `noise_volume`
    generates (seed mix64(run seed ^ 0x6e6f697365)), regenerated by `snowscape noise`, its
    texels averaged with negatives as 0 (volume.rs `NoiseVolume::mean`)."""
    seed = mix64(run_seed ^ 0x6E6F697365)
    tmp = tempfile.mkdtemp(prefix="mitsuba_noise_")
    try:
        path = os.path.join(tmp, "noise.npy")
        subprocess.run([binary, "noise", "--out", path, "--size", str(size), "--beta", str(beta),
                        "--seed", str(seed)], check=True, capture_output=True)
        return float(np.maximum(np.load(path), 0.0).astype(np.float64).mean())
    finally:
        shutil.rmtree(tmp)


# crates/core/src/material.rs `Material::preset` (docs/design.md 5.4): albedo, linear RGB.
PRESETS = {
    "stone": [0.32, 0.31, 0.29],
    "wood": [0.23, 0.14, 0.08],
    "soil": [0.12, 0.09, 0.07],
    "grass": [0.16, 0.17, 0.08],
    "roof": [0.10, 0.10, 0.11],
    "metal": [0.55, 0.56, 0.57],
    "snow": [0.90, 0.92, 0.95],
}


def albedo_of(material, materials, default):
    """Linear RGB albedo of a scene material: a preset name, a [materials.NAME] name or an
    inline table {preset, albedo, ...} (design.md 5.4); `default` when none is given."""
    if material is None:
        material = default
    if isinstance(material, str):
        if material in PRESETS:
            return list(PRESETS[material])
        material = materials[material]
    if "albedo" in material:
        return [float(a) for a in material["albedo"]]
    return list(PRESETS[material["preset"]])


def scene_albedos(scene_toml):
    """{label: (name, albedo)}: 1 the ground, n + 2 the n-th [[object]] (scene order)."""
    materials = scene_toml.get("materials", {})
    out = {1: ("ground", albedo_of(scene_toml.get("ground", {}).get("material"), materials, "soil"))}
    for n, obj in enumerate(scene_toml.get("object", [])):
        out[n + 2] = (obj.get("name", f"object-{n + 1}"),
                      albedo_of(obj.get("material"), materials, "stone"))
    return out


# ---- our sky (crates/render/src/sky.rs), replicated ------------------------------------------

LAMBDA_RGB = np.array([0.68, 0.55, 0.44])  # sky.rs LAMBDA_RGB, µm


def luminance(c):
    """sky.rs `luminance`: Rec. 709 luminance of linear RGB (last axis)."""
    c = np.asarray(c)
    return 0.2126 * c[..., 0] + 0.7152 * c[..., 1] + 0.0722 * c[..., 2]


def sun_color(elevation_deg):
    """sky.rs `sun_color`: Rayleigh (Hansen & Travis) + Ångström aerosol optical depths, air
    mass by Kasten & Young, relative to the sun at the zenith."""
    l = LAMBDA_RGB
    tau = 0.008569 * l ** -4 * (1 + 0.0113 * l ** -2 + 0.00013 * l ** -4) + 0.1 * (l / 0.55) ** -1.3
    e = float(np.clip(elevation_deg, -0.5, 90.0))
    m = 1.0 / (np.sin(np.radians(e)) + 0.50572 * (e + 6.07995) ** -1.6364)
    return np.exp(-tau * m) / np.exp(-tau)


class ClearSky:
    """sky.rs `Sky::clear` and `Sky::radiance` (relative to I_a = 1, before / mean_luminance)."""

    def __init__(self, sun_dir):
        self.sun_dir = sun_dir / np.linalg.norm(sun_dir)
        elevation = np.degrees(np.arcsin(np.clip(self.sun_dir[1], -1, 1)))
        self.sun = sun_color(max(elevation, 0.0))
        self.zenith = np.array([0.20, 0.36, 0.80])
        warm = (1.0 - np.clip(elevation / 30.0, 0.0, 1.0)) * 0.15
        self.horizon = np.array([0.62 + warm, 0.72 + 0.5 * warm, 0.88])
        n = 32
        mu = (np.arange(n) + 0.5) / n
        mean = (self.gradient(mu) * mu[:, None]).sum(axis=0) / (0.5 * n)
        self.mean_luminance = max(float(luminance(mean)), 1e-6)

    def gradient(self, up):
        t = np.clip(up, 0.0, 1.0) ** 0.5
        return self.horizon + (self.zenith - self.horizon) * t[..., None]

    def radiance(self, d):
        """Sky radiance along unit directions d (..., 3)."""
        dy = d[..., 1]
        below = self.horizon * (0.85 - 0.3 * np.minimum(-dy, 1.0))[..., None]
        base = np.where((dy >= 0)[..., None], self.gradient(dy), below)
        cos_sun = np.maximum(d @ self.sun_dir, 0.0)
        aureole = 0.6 * cos_sun ** 32 + 0.15 * cos_sun ** 4
        return base + self.sun * aureole[..., None]


def envmap_image(sky, i_a, width):
    """Lat-long image of I_a * radiance / mean_luminance in Mitsuba's envmap convention: pixel
    (i, j) centre u = (i + 0.5) / W, v = (j + 0.5) / H looks along theta = pi v, phi = 2 pi u,
    d = (sin phi sin theta, cos theta, -cos phi sin theta) (checked with a radiancemeter)."""
    h = width // 2
    u = (np.arange(width) + 0.5) / width
    v = (np.arange(h) + 0.5) / h
    phi, theta = np.meshgrid(2 * np.pi * u, np.pi * v)
    d = np.stack([np.sin(phi) * np.sin(theta), np.cos(theta), -np.cos(phi) * np.sin(theta)], -1)
    return (i_a * sky.radiance(d) / sky.mean_luminance).astype(np.float32)


# ---- geometry ---------------------------------------------------------------------------------

def cover_density(snow, solid, passes, threshold):
    """Our render's snow as a density 0..1 on the domain grid (crates/render/src/cover.rs):
    c = max(snow, solid), grown by passes + 2 voxels on the four sides with the border columns
    repeated, box-blurred `passes` times (3x3x3 mean, zeros outside), through snow_fraction
    (volume.rs), kept where the blurred snow makes >= SNOW_SHARE (0.3) of c."""
    from scipy import ndimage

    m = passes + 2
    s = np.clip(np.nan_to_num(snow, nan=0.0), 0, 1).astype(np.float32)
    c = np.maximum(s, (solid > 0).astype(np.float32))
    pad = ((m, m), (0, 0), (m, m))
    c_b, s_b = np.pad(c, pad, mode="edge"), np.pad(s, pad, mode="edge")
    for _ in range(passes):
        c_b = ndimage.uniform_filter(c_b, size=3, mode="constant", cval=0.0)
        s_b = ndimage.uniform_filter(s_b, size=3, mode="constant", cval=0.0)
    c_b, s_b = c_b[m:-m, :, m:-m], s_b[m:-m, :, m:-m]
    frac = np.clip((c_b - threshold) / 0.2 + 0.5, 0.0, 1.0)
    keep = (s_b >= 0.3 * np.maximum(c_b, 1e-6)) & (s_b > 0)
    return np.where(keep, frac, 0.0).astype(np.float32)


def snow_boxes(snow, min_gap=3):
    """Index boxes (lo, hi) that hold all of the snow: the y layers with snow, split where at
    least `min_gap` empty layers lie between them, each cropped to its own x/z extent with a
    one-voxel margin. Mitsuba's heterogeneous medium uses one majorant per medium, so air in a
    box costs null collisions at the full-snow extinction; separate tight boxes avoid most of
    that without dropping any snow (the gaps hold none)."""
    dims = np.array(snow.shape)
    occupied = snow > 0
    layers = np.flatnonzero(occupied.any(axis=(0, 2)))
    runs, start = [], layers[0]
    for prev, j in zip(layers[:-1], layers[1:]):
        if j - prev > min_gap:
            runs.append((start, prev))
            start = j
    runs.append((start, layers[-1]))
    boxes = []
    for j0, j1 in runs:
        sub = occupied[:, j0:j1 + 1, :]
        xs = np.flatnonzero(sub.any(axis=(1, 2)))
        zs = np.flatnonzero(sub.any(axis=(0, 1)))
        lo = np.maximum([xs[0] - 1, j0 - 1, zs[0] - 1], 0)
        hi = np.minimum([xs[-1] + 2, j1 + 2, zs[-1] + 2], dims)
        boxes.append((lo, hi))
    return boxes


def write_ply(path, verts, faces):
    """Binary little-endian PLY with float32 x, y, z and uint32 triangle indices."""
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        f"element vertex {len(verts)}\nproperty float x\nproperty float y\nproperty float z\n"
        f"element face {len(faces)}\nproperty list uchar uint vertex_indices\nend_header\n"
    )
    face_rec = np.zeros(len(faces), dtype=[("n", "u1"), ("i", "<u4", 3)])
    face_rec["n"] = 3
    face_rec["i"] = faces
    with open(path, "wb") as f:
        f.write(header.encode())
        f.write(np.ascontiguousarray(verts, dtype="<f4").tobytes())
        f.write(face_rec.tobytes())


def solid_mesh(solid, origin, h):
    """World-space triangles of the 0.5 level of the lightly blurred indicator `solid` (0/1),
    wound so that Mitsuba's face normals point out of the solid (for the one-sided emitters of
    the snow-mask render; the BSDFs are two-sided)."""
    from scipy import ndimage
    from skimage import measure

    field = ndimage.gaussian_filter(solid.astype(np.float32), sigma=0.7)
    verts, faces, _, _ = measure.marching_cubes(field, level=0.5)
    # Drop degenerate triangles (marching cubes makes some; their vertex normals are NaN).
    p = verts[faces]
    area = np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    faces = faces[area > 1e-10]
    # Index-space vertex v is at voxel-centre coordinates: world = origin + h (v + 0.5).
    world = origin + h * (verts + 0.5)
    # marching_cubes winds its triangles clockwise seen from outside (its normals point down
    # the gradient, out of the solid); Mitsuba's normal is (p1 - p0) x (p2 - p0): swap two.
    # The mesh is open at the domain's sides (no padding), half a voxel inside the snow
    # boxes' faces, never on them.
    return world, faces[:, [0, 2, 1]]


def aces(x):
    """Narkowicz's fit of the ACES filmic curve, then sRGB encoding."""
    y = np.clip((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0)
    return np.where(y <= 0.0031308, 12.92 * y, 1.055 * np.power(y, 1 / 2.4) - 0.055)


# ---- the Mitsuba scene ------------------------------------------------------------------------

def build_scene(mi, ctx, kind, spp, max_depth):
    """The scene dict. kind: "beauty" (the render), "transmittance" (snow mask: absorbing media,
    solids and sky emitting 1) or "sun" (shadow mask: the sun's single scattering alone)."""
    T = mi.ScalarTransform4f
    a = ctx["args"]
    cam, origin, h = ctx["cam"], ctx["origin"], ctx["h"]
    albedo = 0.0 if kind == "transmittance" else a.albedo
    integrator = {"type": "volpath", "max_depth": max_depth, "rr_depth": a.rr_depth}
    if kind == "sun":
        integrator = {"type": "volpath", "max_depth": 2, "hide_emitters": True}
    if kind == "transmittance":
        integrator = {"type": "volpath", "max_depth": 2}
    scene = {
        "type": "scene",
        "integrator": integrator,
        "sensor": {
            "type": "perspective",
            "fov": float(cam.get("fov", 35.0)),
            "fov_axis": "y",
            "near_clip": 0.01,
            "to_world": T().look_at(origin=cam["position"], target=cam["look_at"],
                                    up=cam.get("up", [0.0, 1.0, 0.0])),
            "film": {"type": "hdrfilm", "width": int(cam["width"]), "height": int(cam["height"]),
                     "rfilter": {"type": a.filter}},
            "sampler": {"type": a.sampler, "sample_count": spp},
        },
    }
    if kind == "transmittance":
        scene["sky"] = {"type": "constant", "radiance": {"type": "rgb", "value": [1.0, 1.0, 1.0]}}
    elif a.sky == "clear":
        scene["sun"] = {"type": "directional", "direction": (-ctx["sun"]).tolist(),
                        "irradiance": {"type": "rgb", "value": (np.pi * ctx["i_0"] * ctx["sky"].sun).tolist()}}
        if kind == "beauty":
            scene["sky"] = {"type": "envmap", "filename": ctx["envmap"]}
    else:
        # The old light: a white Lambertian facing the sun reads 1.4; a constant bluish sky.
        sun_e = np.pi * 1.4
        scene["sun"] = {"type": "directional", "direction": (-ctx["sun"]).tolist(),
                        "irradiance": {"type": "rgb", "value": [sun_e * 1.0, sun_e * 0.96, sun_e * 0.9]}}
        if kind == "beauty":
            scene["sky"] = {"type": "constant", "radiance": {"type": "rgb", "value": [0.2, 0.25, 0.32]}}

    density = ctx["density"]
    for n, (lo, hi) in enumerate(ctx["boxes"]):
        box_min, box_size = origin + h * lo, h * (hi - lo)
        crop = density[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]]
        data = np.ascontiguousarray(crop.transpose(2, 1, 0)[..., None])  # Mitsuba's [z, y, x, 1]
        scene[f"snow{n}"] = {
            "type": "heterogeneous",
            "albedo": albedo,
            "scale": ctx["sigma_t"],
            "sigma_t": {"type": "gridvolume", "grid": mi.VolumeGrid(data), "filter_type": "trilinear",
                        "to_world": T().translate(box_min.tolist()).scale(box_size.tolist())},
            "phase": {"type": "isotropic"},
        }
        # The box's six faces, outward normals, the snow inside. Where a side face lies on a
        # domain wall below the top of the surround's slab, the slab's medium is outside it:
        # one interface between the two media instead of two coincident boundaries (Mitsuba
        # offsets a ray past a face by more than a narrow gap, so a ray crossing two would
        # miss the second and run on in no medium).
        for m, (c, u, v, nrm, outside) in enumerate(box_faces(box_min, box_min + box_size, ctx)):
            scene[f"snowbox{n}_{m}"] = {"type": "rectangle", "to_world": rect_transform(mi, c, u, v, nrm),
                                        "bsdf": {"type": "null"},
                                        "interior": {"type": "ref", "id": f"snow{n}"}}
            if outside:
                scene[f"snowbox{n}_{m}"]["exterior"] = {"type": "ref", "id": "surround_snow"}
        if n == 0 and ctx["slab"]:
            for m, (verts, faces, outside) in enumerate(wall_faces(box_min, box_min + box_size, ctx)):
                ply = os.path.join(ctx["tmp"], f"wall{m}.ply")
                if not os.path.exists(ply):
                    write_ply(ply, verts, faces)
                scene[f"snowwall{m}"] = {"type": "ply", "filename": ply, "face_normals": True,
                                         "bsdf": {"type": "null"},
                                         "interior": {"type": "ref", "id": "snow0"}}
                if outside:
                    scene[f"snowwall{m}"]["exterior"] = {"type": "ref", "id": "surround_snow"}

    def surface(rgb):
        if kind == "transmittance":
            return {"bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.0, 0.0, 0.0]}},
                    "emitter": {"type": "area", "radiance": {"type": "rgb", "value": [1.0, 1.0, 1.0]}}}
        return {"bsdf": {"type": "twosided", "bsdf": {"type": "diffuse",
                "reflectance": {"type": "rgb", "value": [float(c) for c in rgb]}}}}

    for name, ply, rgb, medium in ctx["solids"]:
        scene[name] = {"type": "ply", "filename": ply, "face_normals": False, **surface(rgb)}
        if medium is not None:
            scene[name]["exterior"] = {"type": "ref", "id": medium}
    if not ctx["solids"]:
        scene["ground"] = {"type": "rectangle", "to_world": T().rotate([1, 0, 0], -90).scale(100),
                           **surface([0.5, 0.5, 0.5])}

    # Beyond the domain: the surround.
    far = 60.0
    y0, depth = ctx["ground_y"], ctx["surround"]
    dmin, dmax = ctx["domain_min"], ctx["domain_max"]
    x0, x1, z0, z1 = dmin[0], dmax[0], dmin[2], dmax[2]
    strips = [(-far, x1, -far, z0), (x1, far, -far, z1), (x0, far, z1, far), (-far, x0, z0, far)]
    if ctx["slab"]:
        # The slab: our surround's snow (surround_heights) from the ground up to its top
        # surface, as far as the surround reaches. Its top faces the air; its floor is the
        # ground (diffuse, the slab's medium above it); at the domain's walls it is closed by
        # the lowest snow box's wall faces (wall_faces), which have it outside; its far edge
        # is four walls of the settled depth D.
        scene["surround_snow"] = {"type": "homogeneous", "albedo": albedo,
                                  "sigma_t": ctx["sigma_t"] * ctx["rho_slab"],
                                  "phase": {"type": "isotropic"}}
        sr = ctx["surround_grid"]
        xs, zs = sr["xs"], sr["zs"]
        top_ply = os.path.join(ctx["tmp"], "surround_top.ply")
        if not os.path.exists(top_ply):
            write_ply(top_ply, *slab_top(ctx))
        scene["surround_top"] = {"type": "ply", "filename": top_ply, "face_normals": True,
                                 "bsdf": {"type": "null"}, "interior": {"type": "ref", "id": "surround_snow"}}
        up = np.array([0.0, 1.0, 0.0])
        ex, ez = max(abs(xs[0]), abs(xs[-1])), max(abs(zs[0]), abs(zs[-1]))
        d_top = y0 + sr["D"]
        x0, x1, z0, z1 = dmin[0], dmax[0], dmin[2], dmax[2]
        strips = [(xs[0], x1, zs[0], z0), (x1, xs[-1], zs[0], z1), (x0, xs[-1], z1, zs[-1]),
                  (xs[0], x0, z0, zs[-1])]
        for n, (ax, bx, az_, bz) in enumerate(strips):
            c = np.array([(ax + bx) / 2, y0, (az_ + bz) / 2])
            u, v = np.array([(bx - ax) / 2, 0, 0]), np.array([0, 0, (bz - az_) / 2])
            scene[f"surround_floor{n}"] = {"type": "rectangle", "to_world": rect_transform(mi, c, u, v, up),
                                           **surface(ctx["ground_albedo"]),
                                           "exterior": {"type": "ref", "id": "surround_snow"}}
        for n, (axis, at) in enumerate([(0, xs[0]), (0, xs[-1]), (2, zs[0]), (2, zs[-1])]):
            nrm = np.zeros(3)
            nrm[axis] = np.sign(at)
            c = np.array([0.0, (y0 + d_top) / 2, 0.0])
            c[axis] = at
            u = np.zeros(3)
            u[2 - axis] = ez if axis == 0 else ex
            scene[f"surround_side{n}"] = {"type": "rectangle",
                                          "to_world": rect_transform(mi, c, u, (d_top - y0) / 2 * up, nrm),
                                          "bsdf": {"type": "null"},
                                          "interior": {"type": "ref", "id": "surround_snow"}}
    else:
        y = y0 + depth
        for n, (ax, bx, az_, bz) in enumerate(strips):
            cx, cz, sx, sz = (ax + bx) / 2, (az_ + bz) / 2, (bx - ax) / 2, (bz - az_) / 2
            scene[f"surround{n}"] = {"type": "rectangle", **surface([0.9, 0.9, 0.9]),
                                     "to_world": T().translate([cx, y, cz]).rotate([1, 0, 0], -90)
                                     .scale([sx, sz, 1.0])}
    return scene


def surround_lines(lo, hi, step, reach):
    """crates/render/src/surround.rs `lines`: grid lines from lo to hi (n even steps) and out
    to `reach` beyond each end with steps growing by 1.2; with the indices of lo and hi."""
    outer, o, s = [], 0.0, step
    while o < reach:
        o += s
        s *= 1.2
        outer.append(o)
    n = max(int(np.ceil((hi - lo) / step)), 1)
    v = [lo - o for o in reversed(outer)]
    first = len(v)
    v += [lo + (hi - lo) * i / n for i in range(n + 1)]
    last = len(v) - 1
    v += [hi + o for o in outer]
    return np.array(v), first, last


def surround_heights(snow, labels, origin, h, ground_y, reach):
    """Our surround's top surface (crates/render/src/surround.rs, level ground at ground_y):
    per column the snow resting on the ground (`column_depths`), the grid's ground top above
    the true ground (`column_ground_offsets`), D = the median border depth, and the surface
    y = ground + offset + depth on `lines`, easing (smoothstep over `blend_length`) from the
    3x3-smoothed nearest border column to D and offset 0. Returns (xs, zs, Y, ix0, ix1, iz0,
    iz1, D): Y[a, b] is the height at (xs[a], zs[b]); the domain spans indices ix0..ix1,
    iz0..iz1."""
    nx, ny, nz = snow.shape
    v = np.clip(np.nan_to_num(snow, nan=0.0), 0, 1)
    solid = labels != 0
    # Phase per voxel, bottom up: ground until the first non-solid voxel, then snow until the
    # first solid one; only the snow phase counts.
    started = np.cumsum(~solid, axis=1) > 0
    done = np.cumsum(solid & started, axis=1) > 0
    depths = (v * (started & ~done)).sum(axis=1) * h
    layers = np.cumprod(labels == 1, axis=1).sum(axis=1)
    offsets = np.where(layers > 0, origin[1] + h * layers - ground_y, 0.0)
    border = np.concatenate([depths[0, :], depths[-1, :], depths[1:-1, 0], depths[1:-1, -1]])
    d_med = float(np.sort(border)[len(border) // 2])
    pad = lambda a: np.pad(a, 1, mode="constant")
    cnt = np.ones_like(depths)

    def smooth3(a):
        s, c = pad(a), pad(cnt)
        tot = sum(s[1 + di:1 + di + nx, 1 + dk:1 + dk + nz] for di in (-1, 0, 1) for dk in (-1, 0, 1))
        num = sum(c[1 + di:1 + di + nx, 1 + dk:1 + dk + nz] for di in (-1, 0, 1) for dk in (-1, 0, 1))
        return tot / num

    d_s, o_s = smooth3(depths), smooth3(offsets)
    bmin, bmax = origin, origin + h * np.array(snow.shape)
    step = 2 * h
    xs, ix0, ix1 = surround_lines(bmin[0], bmax[0], step, reach)
    zs, iz0, iz1 = surround_lines(bmin[2], bmax[2], step, reach)
    blend = max(0.25 * min(bmax[0] - bmin[0], bmax[2] - bmin[2]), 8 * h)
    X, Z = np.meshgrid(xs, zs, indexing="ij")
    cx, cz = np.clip(X, bmin[0], bmax[0]), np.clip(Z, bmin[2], bmax[2])
    w = np.clip(np.hypot(X - cx, Z - cz) / blend, 0, 1)
    w = w * w * (3 - 2 * w)
    ci = np.clip(np.floor((cx - origin[0]) / h).astype(int), 0, nx - 1)
    ck = np.clip(np.floor((cz - origin[2]) / h).astype(int), 0, nz - 1)
    Y = ground_y + o_s[ci, ck] * (1 - w) + d_s[ci, ck] * (1 - w) + d_med * w
    return xs, zs, Y, ix0, ix1, iz0, iz1, d_med


def oriented(verts, faces, toward):
    """faces with each triangle wound so that Mitsuba's normal (p1 - p0) x (p2 - p0) points
    along `toward` (one vector, or one per face)."""
    p = verts[faces]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    flip = (n * np.broadcast_to(toward, n.shape)).sum(axis=1) < 0
    faces = faces.copy()
    faces[flip] = faces[flip][:, [0, 2, 1]]
    return faces


def quad_strip(a, b):
    """Triangles joining two polylines a[i] and b[i] (same length) as one strip of quads."""
    n = len(a)
    verts = np.concatenate([a, b])
    i = np.arange(n - 1)
    faces = np.concatenate([np.stack([i, i + 1, n + i + 1], 1), np.stack([i, n + i + 1, n + i], 1)])
    return verts, faces


def rect_transform(mi, c, u, v, nrm):
    """to_world of Mitsuba's rectangle ([-1, 1]^2 in z = 0, normal +z) onto the rectangle
    c + s u + t v (s, t in [-1, 1]) with its normal along nrm."""
    u, v, nrm = (np.asarray(x, float) for x in (u, v, nrm))
    if np.dot(np.cross(u, v), nrm) < 0:
        u = -u
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = u, v, nrm / np.linalg.norm(nrm), c
    return mi.ScalarTransform4f(m.tolist())


def box_faces(lo, hi, ctx):
    """The faces of the box lo..hi as (centre, u, v, outward normal, slab outside); with a
    slab, the side faces on a domain wall are left to `wall_faces`."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    dmin, dmax = ctx["domain_min"], ctx["domain_max"]
    eps = 1e-6
    out = []
    for axis in range(3):
        for sign, at in [(-1, lo[axis]), (1, hi[axis])]:
            nrm = np.zeros(3)
            nrm[axis] = sign
            a1, a2 = [(1, 2), (0, 2), (0, 1)][axis]
            on_wall = axis != 1 and abs(at - (dmin[axis] if sign < 0 else dmax[axis])) < eps
            if on_wall and ctx["slab"]:
                continue  # wall_faces: split along the surround's profile
            pieces = [(lo[1], hi[1], False)]
            for y_lo, y_hi, slab in pieces:
                if y_hi - y_lo <= eps and axis != 1:
                    continue
                b_lo, b_hi = lo.copy(), hi.copy()
                if axis != 1:
                    b_lo[1], b_hi[1] = y_lo, y_hi
                c = (b_lo + b_hi) / 2
                c[axis] = at
                u, v = np.zeros(3), np.zeros(3)
                u[a1] = (b_hi[a1] - b_lo[a1]) / 2
                v[a2] = (b_hi[a2] - b_lo[a2]) / 2
                out.append((c, u, v, nrm, slab))
    return out


def wall_faces(lo, hi, ctx):
    """The side faces of the lowest snow box (lo..hi, the domain's whole plan) on the domain's
    four walls, each split along our surround's profile on that wall: below it the slab's
    medium is outside, above it the air. Returns [(verts, faces, slab outside)], wound with
    outward normals. The profile's points are the surround's own grid lines on the wall, so
    the slab's top (`slab_top`) meets the walls without a gap."""
    sr = ctx["surround_grid"]
    xs, zs, Y = sr["xs"], sr["zs"], sr["Y"]
    ix0, ix1, iz0, iz1 = sr["ix0"], sr["ix1"], sr["iz0"], sr["iz1"]
    out = []
    walls = [  # (points along the wall, their heights, outward normal)
        (np.stack([np.full(iz1 - iz0 + 1, xs[ix0]), zs[iz0:iz1 + 1]], 1), Y[ix0, iz0:iz1 + 1], [-1, 0, 0]),
        (np.stack([np.full(iz1 - iz0 + 1, xs[ix1]), zs[iz0:iz1 + 1]], 1), Y[ix1, iz0:iz1 + 1], [1, 0, 0]),
        (np.stack([xs[ix0:ix1 + 1], np.full(ix1 - ix0 + 1, zs[iz0])], 1), Y[ix0:ix1 + 1, iz0], [0, 0, -1]),
        (np.stack([xs[ix0:ix1 + 1], np.full(ix1 - ix0 + 1, zs[iz1])], 1), Y[ix0:ix1 + 1, iz1], [0, 0, 1]),
    ]
    for xz, y, nrm in walls:
        y = np.clip(y, lo[1], hi[1])
        at = lambda yy: np.stack([xz[:, 0], np.broadcast_to(yy, len(xz)), xz[:, 1]], 1)
        for a, b, slab in [(at(lo[1]), at(y), True), (at(y), at(hi[1]), False)]:
            verts, faces = quad_strip(a, b)
            p = verts[faces]
            area = np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
            faces = faces[area > 1e-12]
            if len(faces):
                out.append((verts, oriented(verts, faces, np.array(nrm, float)), slab))
    return out


def slab_top(ctx):
    """Our surround's top surface outside the domain, as (verts, faces) wound upward."""
    sr = ctx["surround_grid"]
    xs, zs, Y = sr["xs"], sr["zs"], sr["Y"]
    X, Z = np.meshgrid(xs, zs, indexing="ij")
    verts = np.stack([X, Y, Z], -1).reshape(-1, 3)
    nzl = len(zs)
    ia, ib = np.meshgrid(np.arange(len(xs) - 1), np.arange(nzl - 1), indexing="ij")
    inside = (ia >= sr["ix0"]) & (ia < sr["ix1"]) & (ib >= sr["iz0"]) & (ib < sr["iz1"])
    ia, ib = ia[~inside], ib[~inside]
    idx = lambda a, b: a * nzl + b
    faces = np.concatenate([np.stack([idx(ia, ib), idx(ia, ib + 1), idx(ia + 1, ib)], 1),
                            np.stack([idx(ia + 1, ib), idx(ia, ib + 1), idx(ia + 1, ib + 1)], 1)])
    return verts, oriented(verts, faces, np.array([0.0, 1.0, 0.0]))


def far_pixels(cam, y_level, far):
    """Pixels any of whose four corners' camera rays (crates/core/src/camera.rs `ray`) meet
    the level y = y_level beyond `far` metres (or never, looking above it)."""
    pos, look = np.array(cam["position"], float), np.array(cam["look_at"], float)
    up = np.array(cam.get("up", [0.0, 1.0, 0.0]), float)
    w, hgt, fov = int(cam["width"]), int(cam["height"]), float(cam.get("fov", 35.0))
    fwd = (look - pos) / np.linalg.norm(look - pos)
    right = np.cross(fwd, up)
    right /= np.linalg.norm(right)
    upv = np.cross(right, fwd)
    tan_half = np.tan(np.radians(fov) / 2)
    px, py = np.meshgrid(np.arange(w + 1), np.arange(hgt + 1))
    sx = (2 * px / w - 1) * tan_half * w / hgt
    sy = (1 - 2 * py / hgt) * tan_half
    d = fwd + sx[..., None] * right + sy[..., None] * upv
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    with np.errstate(divide="ignore"):
        t = np.where(d[..., 1] < 0, (y_level - pos[1]) / d[..., 1], np.inf)
    beyond = t > far
    return beyond[:-1, :-1] | beyond[1:, :-1] | beyond[:-1, 1:] | beyond[1:, 1:]


def file_sha256(path):
    import hashlib

    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def render_image(mi, dr, scene, seed):
    t0, c0 = time.perf_counter(), time.process_time()
    img = mi.render(scene, seed=seed)
    dr.eval(img)
    arr = np.array(img)[..., :3].astype(np.float32)  # forces the render to finish on every backend
    return arr, time.perf_counter() - t0, time.process_time() - c0


def save_png(path, rgb01):
    from PIL import Image

    Image.fromarray((np.clip(rgb01, 0, 1) * 255 + 0.5).astype(np.uint8)).save(path)


def main():
    args = parse_args()
    if not args.scene:
        print("mitsuba_snow.py needs --scene/--snow/--ours (scripts/bench.sh passes them in its "
              "Mitsuba section); nothing to do here.")
        return 0
    import mitsuba as mi

    mi.set_variant(args.variant)
    import drjit as dr

    scene_toml = tomllib.load(open(args.scene, "rb"))
    cam = scene_toml["camera"]
    rparams = scene_toml.get("render", {})
    ours = json.load(open(args.ours)) if args.ours else None
    if ours:
        grid = ours["grid"]
        origin, h = np.array(grid["origin"], float), float(grid["voxel"])
    else:
        dom = scene_toml["domain"]
        origin, h = np.array(dom["origin"], float), float(dom["voxel"])
    az, el = sun_from_check(args.bin, args.scene)
    sun = to_sun(az, el)
    i_0, i_a = float(rparams.get("i_0", 1.0)), float(rparams.get("i_a", 0.3))

    # Extinction: ours unless given.
    gamma = float(rparams.get("gamma", 250.0))
    run_seed = int(ours["seed"]) if ours else int(scene_toml.get("seed", 1))
    rho_bar = None
    if args.sigma_t is None:
        rho_bar = noise_mean(args.bin, run_seed, int(rparams.get("noise_size", 64)),
                             float(rparams.get("beta", 2.0)))
        sigma_t = gamma * rho_bar
    else:
        sigma_t = args.sigma_t

    snow = np.load(args.snow).astype(np.float32, copy=False)
    dims = np.array(snow.shape)
    labels = np.load(args.labels) if args.labels else None
    solid = labels if labels is not None else (np.load(args.solid) if args.solid else None)
    if args.snow_field == "cover":
        density = cover_density(snow, solid if solid is not None else np.zeros_like(snow),
                                int(rparams.get("blur_passes", 2)), float(rparams.get("threshold", 0.5)))
    else:
        density = snow
    boxes = snow_boxes(density)
    surround = ours["stages"]["render"].get("surround_depth", 0.0) if ours else 0.0
    tmp = tempfile.mkdtemp(prefix="mitsuba_snow_")
    ground_y = float(scene_toml.get("ground", {}).get("height", 0.0))
    print(f"snow {args.snow}: dims {dims.tolist()}, field {args.snow_field}, in {len(boxes)} boxes "
          f"{[(lo.tolist(), (hi - lo).tolist()) for lo, hi in boxes]} (index lo, size), "
          f"mean fill {snow.mean():.4f}, mean density {density.mean():.4f}; sun azimuth {az:.1f}, "
          f"elevation {el:.1f}; variant {args.variant}; sigma_t {sigma_t:.2f}/m"
          + (f" (gamma {gamma:g} x rho_bar {rho_bar:.4f})" if rho_bar is not None else "")
          + f" x density, albedo {args.albedo}; sky {args.sky}, surround {args.surround}")

    sky = ClearSky(sun)
    ctx = {"args": args, "cam": cam, "origin": origin, "h": h, "sun": sun, "sky": sky, "i_0": i_0,
           "density": density, "boxes": boxes, "sigma_t": sigma_t, "rho_slab": 1.0,
           "ground_y": ground_y, "surround": float(surround), "domain_min": origin,
           "domain_max": origin + h * dims, "solids": [], "ground_albedo": [0.9, 0.9, 0.9],
           "slab": args.surround == "slab" and surround > 0}
    ctx["tmp"] = tmp
    if ctx["slab"]:
        g = scene_toml.get("ground", {})
        if solid is None or any(k in g for k in ("heightfield", "none")) or any(g.get("slope", [0, 0])):
            raise SystemExit("--surround slab replicates our surround on level ground with a solid "
                             "grid only; use --surround plane")
        # Our surround out to its reach, 50 x the domain's largest side (render.rs `surround`).
        # Beyond it ours draws a level far plane to the horizon; Mitsuba's float32 ray offsets
        # (about 9e-5 x |p|) reach the snow's mean free path at about 100 m, so the slab stops
        # at the reach and the snow mask leaves out what lies beyond --far-mask.
        reach = 50.0 * float(h * dims.max())
        xs, zs, Y, ix0, ix1, iz0, iz1, d_med = surround_heights(
            snow, labels if labels is not None else solid.astype(np.uint16), origin, h, ground_y, reach)
        ctx["surround_grid"] = {"xs": xs, "zs": zs, "Y": Y, "ix0": ix0, "ix1": ix1, "iz0": iz0,
                                "iz1": iz1, "D": d_med}
        # The snow boxes must close the slab at the domain's walls: the lowest box has to span
        # the domain in x and z, from below the ground to above the slab's top at the walls.
        lo, hi = boxes[0]
        y_lo, y_hi = origin[1] + h * lo[1], origin[1] + h * hi[1]
        edge = np.concatenate([Y[ix0, iz0:iz1 + 1], Y[ix1, iz0:iz1 + 1], Y[ix0:ix1 + 1, iz0], Y[ix0:ix1 + 1, iz1]])
        if not (lo[0] == 0 and lo[2] == 0 and hi[0] == dims[0] and hi[2] == dims[2]
                and y_lo <= ground_y and y_hi >= edge.max()):
            raise SystemExit("--surround slab needs snow along the domain's walls up to the "
                             "surround's height there; use --surround plane")
        print(f"surround: our surround's top (D = {d_med:.4f} m; report.json says {surround:.4f}), "
              f"{edge.min():.3f}..{edge.max():.3f} m at the walls, a slab of the medium under it out "
              f"to {xs[-1]:.0f} m")
    if args.sky == "clear":
        ctx["envmap"] = os.path.join(tmp, "sky.exr")
        mi.Bitmap(envmap_image(sky, i_a, args.sky_width)).write(ctx["envmap"])
        print(f"sky: our clear sky (sky.rs) as a {args.sky_width}x{args.sky_width // 2} envmap, "
              f"I_a {i_a:g} / mean luminance {sky.mean_luminance:.4f}; sun colour "
              f"{np.round(sky.sun, 4).tolist()} x I_0 {i_0:g} (irradiance x pi)")
    albedos = scene_albedos(scene_toml)
    ctx["ground_albedo"] = albedos[1][1]

    if solid is not None:
        if labels is not None:
            parts = [(int(l), labels == l) for l in np.unique(labels) if l != 0]
        else:
            parts = [(0, solid > 0)]
        described = []
        for label, indicator in parts:
            name, rgb = albedos.get(label, ("solid", [0.33, 0.32, 0.30]))
            verts, faces = solid_mesh(indicator, origin, h)
            # Each triangle whose centroid lies in a snow box has that box's medium outside
            # it, so paths that bounce off the ground or the lantern stay in the snow; the
            # rest (in the air between boxes) have none.
            centroid = verts[faces].mean(axis=1)
            owner = np.full(len(faces), -1)
            for n, (lo, hi) in enumerate(boxes):
                inside = np.all((centroid > origin + h * lo) & (centroid < origin + h * hi), axis=1)
                owner[inside & (owner < 0)] = n
            for n in range(-1, len(boxes)):
                part = faces[owner == n]
                if len(part) == 0:
                    continue
                used, local = np.unique(part, return_inverse=True)
                ply = os.path.join(tmp, f"solid{label}_{n + 1}.ply")
                write_ply(ply, verts[used], local.reshape(part.shape))
                ctx["solids"].append((f"solid{label}_{n + 1}", ply, rgb,
                                      f"snow{n}" if n >= 0 else None))
            described.append(f"{name} {np.round(rgb, 3).tolist()} {len(faces)} triangles")
        print(f"solid {args.labels or args.solid}: " + "; ".join(described))

    t0 = time.perf_counter()
    loaded = mi.load_dict(build_scene(mi, ctx, "beauty", args.spp, args.max_depth))
    t_load = time.perf_counter() - t0

    meta = {"mitsuba": mi.__version__, "variant": args.variant, "integrator": "volpath",
            "max_depth": args.max_depth, "rr_depth": args.rr_depth, "sampler": args.sampler,
            "spp_per_render": args.spp, "width": int(cam["width"]),
            "height": int(cam["height"]), "pixel_filter": args.filter, "sigma_t_per_m": sigma_t,
            "gamma_per_m": gamma, "rho_bar": rho_bar, "albedo": args.albedo,
            "phase": "isotropic", "snow_field": args.snow_field, "sky": args.sky,
            "sky_envmap": f"{args.sky_width}x{args.sky_width // 2}", "i_0": i_0, "i_a": i_a,
            "sun_azimuth_deg": az, "sun_elevation_deg": el, "sun_color": sky.sun.tolist(),
            "sky_mean_luminance": sky.mean_luminance, "surround": args.surround,
            "surround_depth_m": float(surround), "exposure": "none (our image.exr includes ours)",
            "materials": {str(k): {"name": v[0], "albedo": v[1]} for k, v in albedos.items()},
            "load_seconds": t_load, "cores": os.cpu_count(), "scene": os.path.basename(args.scene),
            "snow_sha256": file_sha256(args.snow),
            "labels_sha256": file_sha256(args.labels) if args.labels else None,
            "inputs": "snowscape new lantern | scripts/camera_size.py 200 150; snowscape run --exr "
                      "(snow.npy, labels.npy, report.json); compare_reference.py warns when a run's "
                      "snow.npy differs from this one"}

    # The masks first (cheap), so a long reference run can be watched against them.
    snow_mask = None
    if args.masks:
        os.makedirs(args.masks, exist_ok=True)
        t0 = time.perf_counter()
        tr, _, _ = render_image(mi, dr, mi.load_dict(build_scene(mi, ctx, "transmittance",
                                                                 args.mask_spp, 2)), 1000)
        ss, _, _ = render_image(mi, dr, mi.load_dict(build_scene(mi, ctx, "sun",
                                                                 args.mask_spp, 2)), 2000)
        t_masks = time.perf_counter() - t0
        t_lum, s_lum = luminance(tr), luminance(ss)
        far = far_pixels(cam, ground_y + surround, args.far_mask)
        snow_mask = (t_lum < args.snow_tmax) & ~far
        med = float(np.median(s_lum[snow_mask])) if snow_mask.any() else 0.0
        shadow_mask = snow_mask & (s_lum < args.shadow_frac * med)
        from PIL import Image

        Image.fromarray((snow_mask * 255).astype(np.uint8)).save(os.path.join(args.masks, "snow_mask.png"))
        Image.fromarray((shadow_mask * 255).astype(np.uint8)).save(os.path.join(args.masks, "shadow_mask.png"))
        np.save(os.path.join(args.masks, "transmittance.npy"), t_lum.astype(np.float16))
        np.save(os.path.join(args.masks, "sun_single_scatter.npy"), s_lum.astype(np.float16))
        print(f"masks in {args.masks}: {int(snow_mask.sum())} snow pixels, {int(shadow_mask.sum())} "
              f"of them in shadow ({args.mask_spp} spp each, {t_masks:.1f} s)")
        meta["masks"] = {"spp": args.mask_spp, "seconds": t_masks, "snow_pixels": int(snow_mask.sum()),
                         "shadow_pixels": int(shadow_mask.sum()),
                         "snow": f"transmittance past the snow < {args.snow_tmax}, and no pixel "
                                 f"corner's view reaching y = ground + surround depth beyond "
                                 f"{args.far_mask} m ({int(far.sum())} pixels left out)",
                         "shadow": f"snow and sun single scattering < {args.shadow_frac} x its median "
                                   f"over snow ({med:.4g})"}

    times, cpu, imgs = [], [], []
    n_renders = max(args.repeat, 1)
    for r in range(n_renders):
        arr, t, c = render_image(mi, dr, loaded, args.seed + r)
        imgs.append(arr)
        times.append(t)
        cpu.append(c)
        if args.save_each and args.exr:
            mi.Bitmap(arr).write(args.exr.removesuffix(".exr") + f"_seed{args.seed + r}.exr")
        if n_renders > 2:
            print(f"render {r + 1}/{n_renders} (seed {args.seed + r}): {t:.1f} s", flush=True)
    mean_img = np.mean(imgs, axis=0).astype(np.float32)
    save_png(args.out, aces(np.clip(mean_img, 0, None)))
    best = min(times)
    print(f"mitsuba {mi.__version__} {args.variant} volpath max_depth {args.max_depth}, {args.spp} spp, "
          f"{cam['width']}x{cam['height']}: scene load {t_load:.2f} s, render "
          f"{', '.join(f'{t:.2f}' for t in times)} s (best {best:.2f} s; CPU {min(cpu):.1f} s over all "
          f"threads); wrote {args.out}")
    if args.exr:
        mi.Bitmap(mean_img).write(args.exr)
        print(f"wrote {args.exr} (linear RGB float32, mean of {len(imgs)} renders of {args.spp} spp, "
              f"seeds {args.seed}..{args.seed + len(imgs) - 1})")
    meta.update({"renders": len(imgs), "seeds": [args.seed + r for r in range(len(imgs))],
                 "spp_total": args.spp * len(imgs), "render_seconds": times, "cpu_seconds": cpu,
                 "render_seconds_total": float(sum(times))})

    if len(imgs) >= 2:
        # Two independent halves (two seeds, or two sets of seeds): the reference's own noise.
        half = len(imgs) // 2
        a, b = np.mean(imgs[:half], axis=0), np.mean(imgs[half:2 * half], axis=0)
        where = "snow pixels" if snow_mask is not None else "all pixels"
        mask = snow_mask if snow_mask is not None else np.ones(a.shape[:2], bool)
        l1, l2 = luminance(a), luminance(b)
        rel = np.abs(l1 - l2) / np.maximum((l1 + l2) / 2, 1e-9)
        noise = float(np.median(rel[mask]))
        print(f"two-seed noise: two independent halves of {half} x {args.spp} spp; median "
              f"|L1 - L2| / ((L1 + L2) / 2) over {where} = {100 * noise:.2f} % (mean "
              f"{100 * float(rel[mask].mean()):.2f} %); each half's own noise is about 1/sqrt 2 of "
              f"it, their mean's (the image written) about half")
        meta["two_seed"] = {"halves_spp": half * args.spp, "over": where,
                            "median_rel_diff": noise, "mean_rel_diff": float(rel[mask].mean()),
                            "seeds_a": [args.seed + r for r in range(half)],
                            "seeds_b": [args.seed + r for r in range(half, 2 * half)]}
    if args.meta:
        with open(args.meta, "w") as f:
            json.dump(meta, f, indent=1)
        print(f"wrote {args.meta}")
    shutil.rmtree(tmp)

    if ours:
        o = ours["stages"]["render"]["seconds"]
        print(f"ours render stage {o:.2f} s ({ours['stages']['render']['width']}x"
              f"{ours['stages']['render']['height']}); ratio mitsuba / ours = {best / o:.1f}x")
    load = os.getloadavg()
    print(f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} on {os.cpu_count()} cores")
    return 0


if __name__ == "__main__":
    sys.exit(main())
