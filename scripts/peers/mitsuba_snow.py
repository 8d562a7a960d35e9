#!/usr/bin/env python3
"""Peer for the render stage (issue 3): Mitsuba 3's volumetric path tracer (`volpath`) on the
same snow grid, camera and sun as a `snowscape render`, timed and compared with our render
stage.

What it renders (the same inputs as ours, read from the run's files):
  - the snow: `snow.npy` (float32 fill fraction 0..1, shape (nx, ny, nz), C order, z fastest)
    as a heterogeneous medium, sigma_t = SIGMA_T * fill (m^-1), single-scattering albedo
    ALBEDO, isotropic phase function. SIGMA_T defaults to 200 1/m: light e-folds in 5 mm of
    full snow, like our view attenuation (render gamma 250 1/m times a mean noise density of
    about 0.5). The grid is split into boxes along y where layers hold no snow, each cropped to
    its snow (`snow_boxes`), so Mitsuba's one majorant per medium is not spent on empty air;
    no snow is dropped. Voxel (i, j, k) has its
    centre at origin + h (i + 0.5, j + 0.5, k + 0.5) (design.md section 2); Mitsuba's grid is
    cell-centred too and indexed [z, y, x], so the array is transposed to that order.
  - the obstacles and the ground inside the domain: `solid.npy` (0/1), lightly blurred and
    meshed with scikit-image's marching cubes at 0.5, one grey diffuse material (solid.npy
    does not say which voxel belongs to which object); where it lies in a snow box its outside
    is that box's medium, so paths that bounce off the ground or the lantern stay in the snow.
  - beyond the domain: a white diffuse plane at our render's surround depth (report.json
    `surround_depth`), where ours draws its snow surround; it is a surface, not a volume.
  - light: a directional sun from the scene's azimuth/elevation (via `snowscape check`) and a
    constant bluish sky.
  - camera: the scene's pinhole camera (position, look_at, up, vertical fov, width x height).

It times the scene load (mi.load_dict, including Mitsuba's BVH build) and the render call
(mi.render until the image is evaluated) separately, writes a tone-mapped sRGB PNG, and prints
the ratio of Mitsuba's render seconds to our render stage's seconds (from our report.json).

Usage:
  mitsuba_snow.py --scene S.toml --snow snow.npy --solid solid.npy --ours OURS/report.json \
      [--bin target/release/snowscape] [--out mitsuba.png] [--spp 16] [--max-depth 64] \
      [--variant scalar_rgb|llvm_ad_rgb] [--sigma-t 200] [--albedo 0.99] [--repeat 1]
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
    p.add_argument("--ours", help="report.json of our render (for the ratio and the grid)")
    p.add_argument("--bin", default="target/release/snowscape", help="snowscape binary (for the sun)")
    p.add_argument("--out", default="mitsuba.png", help="PNG to write")
    p.add_argument("--spp", type=int, default=16)
    p.add_argument("--max-depth", type=int, default=64)
    p.add_argument("--variant", default="scalar_rgb")
    p.add_argument("--sigma-t", type=float, default=200.0, help="extinction of full snow, 1/m")
    p.add_argument("--albedo", type=float, default=0.99)
    p.add_argument("--repeat", type=int, default=1, help="render calls; best and all are printed")
    return p.parse_args()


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
    """World-space triangles of the 0.5 level of the lightly blurred solid grid."""
    from scipy import ndimage
    from skimage import measure

    field = ndimage.gaussian_filter(solid.astype(np.float32), sigma=0.7)
    verts, faces, _, _ = measure.marching_cubes(field, level=0.5)
    # Index-space vertex v is at voxel-centre coordinates: world = origin + h (v + 0.5).
    world = origin + h * (verts + 0.5)
    # The winding does not matter: the solid's BSDF is two-sided. The mesh is open at the
    # domain's sides (no padding), half a voxel inside the snow boxes' faces, never on them.
    return world, faces


def aces(x):
    """Narkowicz's fit of the ACES filmic curve, then sRGB encoding."""
    y = np.clip((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0)
    return np.where(y <= 0.0031308, 12.92 * y, 1.055 * np.power(y, 1 / 2.4) - 0.055)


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
    ours = json.load(open(args.ours)) if args.ours else None
    if ours:
        grid = ours["grid"]
        origin, h = np.array(grid["origin"], float), float(grid["voxel"])
    else:
        dom = scene_toml["domain"]
        origin, h = np.array(dom["origin"], float), float(dom["voxel"])
    az, el = sun_from_check(args.bin, args.scene)
    sun = to_sun(az, el)

    snow = np.load(args.snow).astype(np.float32, copy=False)
    dims = np.array(snow.shape)
    boxes = snow_boxes(snow)
    surround = ours["stages"]["render"].get("surround_depth", 0.0) if ours else 0.0
    domain_min, domain_max = origin, origin + h * dims
    print(f"snow {args.snow}: dims {dims.tolist()}, in {len(boxes)} boxes "
          f"{[(lo.tolist(), (hi - lo).tolist()) for lo, hi in boxes]} (index lo, size), "
          f"mean fill {snow.mean():.4f}; sun azimuth {az:.1f}, elevation {el:.1f}; "
          f"variant {args.variant}; sigma_t {args.sigma_t:g}/m x fill, albedo {args.albedo}")

    T = mi.ScalarTransform4f
    # Light: a white Lambertian surface facing the sun gets radiance E / pi = 1.4 from it; with
    # the sky (about 0.25) open snow sits near 1 before the tone curve.
    sun_e = np.pi * 1.4
    scene = {
        "type": "scene",
        "integrator": {"type": "volpath", "max_depth": args.max_depth},
        "sensor": {
            "type": "perspective",
            "fov": float(cam.get("fov", 35.0)),
            "fov_axis": "y",
            "near_clip": 0.01,
            "to_world": T().look_at(origin=cam["position"], target=cam["look_at"],
                                    up=cam.get("up", [0.0, 1.0, 0.0])),
            "film": {"type": "hdrfilm", "width": int(cam["width"]), "height": int(cam["height"]),
                     "rfilter": {"type": "gaussian"}},
            "sampler": {"type": "independent", "sample_count": args.spp},
        },
        "sun": {"type": "directional", "direction": (-sun).tolist(),
                "irradiance": {"type": "rgb", "value": [sun_e * 1.0, sun_e * 0.96, sun_e * 0.9]}},
        "sky": {"type": "constant", "radiance": {"type": "rgb", "value": [0.2, 0.25, 0.32]}},
    }
    for n, (lo, hi) in enumerate(boxes):
        box_min, box_size = origin + h * lo, h * (hi - lo)
        crop = snow[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]]
        data = np.ascontiguousarray(crop.transpose(2, 1, 0)[..., None])  # Mitsuba's [z, y, x, 1]
        scene[f"snow{n}"] = {
            "type": "heterogeneous",
            "albedo": args.albedo,
            "scale": args.sigma_t,
            "sigma_t": {"type": "gridvolume", "grid": mi.VolumeGrid(data), "filter_type": "trilinear",
                        "to_world": T().translate(box_min.tolist()).scale(box_size.tolist())},
            "phase": {"type": "isotropic"},
        }
        scene[f"snowbox{n}"] = {
            "type": "cube",
            "to_world": T().translate((box_min + box_size / 2).tolist()).scale((box_size / 2).tolist()),
            "bsdf": {"type": "null"},
            "interior": {"type": "ref", "id": f"snow{n}"},
        }
    tmp = tempfile.mkdtemp(prefix="mitsuba_snow_")
    if args.solid:
        verts, faces = solid_mesh(np.load(args.solid), origin, h)
        # Each triangle whose centroid lies in a snow box has that box's medium outside it, so
        # paths that bounce off the ground or the lantern stay in the snow; the rest (in the
        # air between boxes) have none.
        centroid = verts[faces].mean(axis=1)
        owner = np.full(len(faces), -1)
        for n, (lo, hi) in enumerate(boxes):
            inside = np.all((centroid > origin + h * lo) & (centroid < origin + h * hi), axis=1)
            owner[inside & (owner < 0)] = n
        grey = {"type": "twosided", "bsdf": {"type": "diffuse",
                "reflectance": {"type": "rgb", "value": [0.33, 0.32, 0.30]}}}
        for n in range(-1, len(boxes)):
            part = faces[owner == n]
            if len(part) == 0:
                continue
            used, local = np.unique(part, return_inverse=True)
            ply = os.path.join(tmp, f"solid{n + 1}.ply")
            write_ply(ply, verts[used], local.reshape(part.shape))
            scene[f"solid{n + 1}"] = {"type": "ply", "filename": ply, "face_normals": False, "bsdf": grey}
            if n >= 0:
                scene[f"solid{n + 1}"]["exterior"] = {"type": "ref", "id": f"snow{n}"}
        print(f"solid {args.solid}: {len(faces)} triangles (one grey material), "
              f"{np.bincount(owner + 1).tolist()} in the air and in each box")
    else:
        scene["ground"] = {"type": "rectangle", "to_world": T().rotate([1, 0, 0], -90).scale(100),
                           "bsdf": {"type": "diffuse"}}
    # The snow surround beyond the domain: four white strips at the surround depth.
    far = 60.0
    y = float(scene_toml.get("ground", {}).get("height", 0.0)) + float(surround)
    white = {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.9, 0.9, 0.9]}}
    x0, x1, z0, z1 = domain_min[0], domain_max[0], domain_min[2], domain_max[2]
    strips = [(-far, x1, -far, z0), (x1, far, -far, z1), (x0, far, z1, far), (-far, x0, z0, far)]
    for n, (ax, bx, az_, bz) in enumerate(strips):
        cx, cz, sx, sz = (ax + bx) / 2, (az_ + bz) / 2, (bx - ax) / 2, (bz - az_) / 2
        scene[f"surround{n}"] = {"type": "rectangle", "bsdf": white,
                                 "to_world": T().translate([cx, y, cz]).rotate([1, 0, 0], -90)
                                 .scale([sx, sz, 1.0])}

    t0 = time.perf_counter()
    loaded = mi.load_dict(scene)
    t_load = time.perf_counter() - t0
    shutil.rmtree(tmp)

    times, cpu, img = [], [], None
    for r in range(max(args.repeat, 1)):
        t0, c0 = time.perf_counter(), time.process_time()
        img = mi.render(loaded, seed=r)
        dr.eval(img)
        arr = np.array(img)  # forces the render to finish on every backend
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    rgb = aces(np.clip(arr[..., :3], 0, None))
    from PIL import Image

    Image.fromarray((rgb * 255 + 0.5).astype(np.uint8)).save(args.out)
    best = min(times)
    load = os.getloadavg()
    print(f"mitsuba {mi.__version__} {args.variant} volpath max_depth {args.max_depth}, {args.spp} spp, "
          f"{cam['width']}x{cam['height']}: scene load {t_load:.2f} s, render "
          f"{', '.join(f'{t:.2f}' for t in times)} s (best {best:.2f} s; CPU {min(cpu):.1f} s over all "
          f"threads); wrote {args.out}")
    if ours:
        o = ours["stages"]["render"]["seconds"]
        print(f"ours render stage {o:.2f} s ({ours['stages']['render']['width']}x"
              f"{ours['stages']['render']['height']}); ratio mitsuba / ours = {best / o:.1f}x")
    print(f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} on {os.cpu_count()} cores")
    return 0


if __name__ == "__main__":
    sys.exit(main())
