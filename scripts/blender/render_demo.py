"""Renders a run's snow scene in Blender (Cycles on the CPU), from the scene file's camera and sun.

Usage:
  target/bpy-venv/bin/python scripts/blender/render_demo.py OUTDIR IMAGE
      [--scene crates/scene/scenes/lantern.toml] [--width 960] [--samples 64] [--exposure -0.5]

OUTDIR is a run's output folder (`snowscape demo --out OUTDIR`): OUTDIR/scene.glb is imported
with Blender's glTF importer; OUTDIR/snow.vdb, when there, is added as a volume object hidden
from the render (for a look in the viewport of a saved .blend, not drawn). IMAGE is written
as PNG, or as JPEG when its name ends in .jpg/.jpeg.

The view is the scene file's: the [camera] table (`position`, `look_at`, `up`, vertical `fov`;
the format's defaults where keys are left out; its width:height aspect at --width pixels
wide), and the [sun] table (`azimuth`/`elevation`, or `latitude`/`longitude`/`time` through the
same NOAA general solar-position formulas as crates/params/src/solar.rs). Our world is +y up,
+x east, +z south, metres; Blender's glTF importer brings it in as Blender (x, y, z) =
ours (x, -z, y), so the camera and sun are turned the same way. Light: a sun lamp along the
sun's direction and a physical sky (Blender's multiple-scattering sky, the old Nishita, when
available; else a plain blue world), AgX view transform. Beyond the domain a level plane
of the snow's material (`snow_far`, joined to the snow mesh's open edges on the domain's
sides) goes on to the horizon, as the pipeline's own render does. Cycles on the CPU with
OpenImageDenoise. The materials are the file's (the snow: base colour 0.90/0.92/0.95,
roughness 0.9), unchanged. Run with the venv of scripts/blender/setup.sh.
"""

import argparse
import datetime
import math
import os
import sys
import time
import tomllib

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def to_blender(v):
    """Our +y-up (x, y, z) as Blender's glTF importer places it: (x, -z, y)."""
    return (v[0], -v[2], v[1])


def solar_position(lat_deg, lon_deg, when):
    """(azimuth clockwise from north, elevation), degrees: NOAA general solar position
    (Spencer 1971), the formulas of crates/params/src/solar.rs. `when` is an aware datetime."""
    utc = when.astimezone(datetime.timezone.utc)
    year_days = 366 if (utc.year % 4 == 0 and (utc.year % 100 != 0 or utc.year % 400 == 0)) else 365
    utc_min = utc.hour * 60 + utc.minute + (utc.second + utc.microsecond * 1e-6) / 60
    doy = utc.timetuple().tm_yday
    g = 2 * math.pi / year_days * (doy - 1 + (utc_min / 60 - 12) / 24)
    eqtime = 229.18 * (0.000075 + 0.001868 * math.cos(g) - 0.032077 * math.sin(g)
                       - 0.014615 * math.cos(2 * g) - 0.040849 * math.sin(2 * g))
    decl = (0.006918 - 0.399912 * math.cos(g) + 0.070257 * math.sin(g)
            - 0.006758 * math.cos(2 * g) + 0.000907 * math.sin(2 * g)
            - 0.002697 * math.cos(3 * g) + 0.00148 * math.sin(3 * g))
    true_solar = utc_min + eqtime + 4 * lon_deg
    ha_deg = (true_solar / 4 - 180 + 540) % 360 - 180
    lat, ha = math.radians(lat_deg), math.radians(ha_deg)
    cos_zen = max(-1.0, min(1.0, math.sin(lat) * math.sin(decl)
                            + math.cos(lat) * math.cos(decl) * math.cos(ha)))
    elevation = 90 - math.degrees(math.acos(cos_zen))
    az_south = math.atan2(math.sin(ha), math.cos(ha) * math.sin(lat) - math.tan(decl) * math.cos(lat))
    return (math.degrees(az_south) + 180) % 360, elevation


def sun_angles(table):
    """The [sun] table's azimuth and elevation, degrees (docs/design.md 5.8)."""
    if "latitude" in table:
        t = table["time"]
        if isinstance(t, str):
            t = datetime.datetime.fromisoformat(t.replace(" ", "T", 1))
        if t.tzinfo is None:
            sys.exit("render_demo: [sun] time needs its UTC offset")
        return solar_position(float(table["latitude"]), float(table["longitude"]), t)
    return float(table.get("azimuth", 160.0)), float(table.get("elevation", 30.0))


def sun_direction(azimuth_deg, elevation_deg):
    """Unit vector toward the sun in our axes (north -z, east +x), as crates/core/src/sun.rs."""
    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    return (math.sin(az) * math.cos(el), math.sin(el), -math.cos(az) * math.cos(el))


def look_matrix(eye, target, up):
    """Blender camera matrix (looks along local -Z, local +Y up) from eye, target and up."""
    from mathutils import Matrix, Vector

    eye, target, up = Vector(eye), Vector(target), Vector(up)
    f = (target - eye).normalized()
    r = f.cross(up).normalized()
    u = r.cross(f)
    m = Matrix.Identity(4)
    for i in range(3):
        m[i][0], m[i][1], m[i][2], m[i][3] = r[i], u[i], -f[i], eye[i]
    return m


def setup_world(scene, sun_dir_b, elevation_deg):
    import bpy

    world = bpy.data.worlds.new("sky")
    scene.world = world
    if bpy.app.version < (5, 0, 0):
        world.use_nodes = True  # always on from Blender 5.0
    nodes, links = world.node_tree.nodes, world.node_tree.links
    bg = next(n for n in nodes if n.type == "BACKGROUND")
    sky = nodes.new("ShaderNodeTexSky")
    kinds = [i.identifier for i in sky.bl_rna.properties["sky_type"].enum_items]
    for kind in ("MULTIPLE_SCATTERING", "SINGLE_SCATTERING", "NISHITA"):
        if kind in kinds:
            sky.sky_type = kind
            # The sun lamp lights the scene; the sky's own disc would light it twice.
            sky.sun_disc = False
            sky.sun_elevation = math.radians(elevation_deg)
            # Cycles puts the sky's sun at (-cos e sin r, cos e cos r, sin e).
            sky.sun_rotation = math.atan2(-sun_dir_b[0], sun_dir_b[1]) % (2 * math.pi)
            links.new(sky.outputs["Color"], bg.inputs["Color"])
            bg.inputs["Strength"].default_value = 0.2
            return kind
    nodes.remove(sky)
    bg.inputs["Color"].default_value = (0.45, 0.6, 0.85, 1.0)
    bg.inputs["Strength"].default_value = 0.6
    return "plain colour"


def add_far_snow(scene, ramp=0.3, extent=300.0):
    """Level snow from the domain's edge out to the horizon (the pipeline's render stage draws
    one too): a strip from each open edge of the snow mesh on the domain's sides, `ramp`
    metres outward to the far height (the median height of those edges, 2 mm lower), then a
    plane with a hole over the domain, so no gap shows and nothing pokes through the snow.
    Returns the far height."""
    import bpy
    import statistics
    from collections import Counter

    snow = scene.objects.get("snow")
    if snow is None or snow.type != "MESH" or len(snow.data.vertices) == 0:
        return None
    mw = snow.matrix_world
    pts = [(mw @ v.co).to_tuple() for v in snow.data.vertices]
    x0, x1 = min(p[0] for p in pts), max(p[0] for p in pts)
    y0, y1 = min(p[1] for p in pts), max(p[1] for p in pts)
    tol = 1e-4
    # Sides: (axis, coordinate, outward sign).
    sides = [(0, x0, -1), (0, x1, 1), (1, y0, -1), (1, y1, 1)]

    def on(p, side):
        return abs(p[side[0]] - side[1]) < tol

    uses = Counter(k for poly in snow.data.polygons for k in poly.edge_keys)
    open_edges = [k for k, n in uses.items() if n == 1]
    edge_z = [pts[i][2] for k in open_edges for i in k if any(on(pts[i], s) for s in sides)]
    if not edge_z:
        return None
    z = statistics.median(edge_z) - 0.002
    verts, faces, index = [], [], {}

    def vert(p):
        if p not in index:
            index[p] = len(verts)
            verts.append(p)
        return index[p]

    def out(p, side):
        q = list(p)
        q[side[0]] = side[1] + side[2] * ramp
        q[2] = z
        return tuple(q)

    for a, b in open_edges:
        for side in sides:
            if on(pts[a], side) and on(pts[b], side):
                faces.append((vert(pts[a]), vert(pts[b]), vert(out(pts[b], side)), vert(out(pts[a], side))))
    # Corners: from the snow's vertex nearest each corner to the strips' far corner.
    for sx in sides[:2]:
        for sy in sides[2:]:
            c = min(pts, key=lambda p: (p[0] - sx[1]) ** 2 + (p[1] - sy[1]) ** 2)
            cx, cy = out(c, sx), out(c, sy)
            far = (sx[1] + sx[2] * ramp, sy[1] + sy[2] * ramp, z)
            faces.append((vert(c), vert(cx), vert(far), vert(cy)))
    # The plane beyond, its hole the strips' outer square.
    e, (a0, a1, b0, b1) = extent, (x0 - ramp, x1 + ramp, y0 - ramp, y1 + ramp)
    o = [vert(p) for p in [(-e, -e, z), (e, -e, z), (e, e, z), (-e, e, z)]]
    i = [vert(p) for p in [(a0, b0, z), (a1, b0, z), (a1, b1, z), (a0, b1, z)]]
    faces += [(o[0], o[1], i[1], i[0]), (o[1], o[2], i[2], i[1]),
              (o[2], o[3], i[3], i[2]), (o[3], o[0], i[0], i[3])]
    mesh = bpy.data.meshes.new("snow_far")
    mesh.from_pydata(verts, [], faces)
    mesh.update()
    mesh.materials.append(snow.active_material)
    obj = bpy.data.objects.new("snow_far", mesh)
    scene.collection.objects.link(obj)
    return z


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("outdir")
    ap.add_argument("image")
    ap.add_argument("--scene", default=os.path.join(REPO, "crates/scene/scenes/lantern.toml"))
    ap.add_argument("--width", type=int, default=960)
    ap.add_argument("--samples", type=int, default=64)
    ap.add_argument("--exposure", type=float, default=-0.5, help="stops, AgX")
    ap.add_argument("--threads", type=int, default=0, help="0: all cores")
    args = ap.parse_args()

    import bpy

    t0 = time.time()
    with open(args.scene, "rb") as f:
        spec = tomllib.load(f)
    cam_t = spec.get("camera")
    if cam_t is None:
        sys.exit("render_demo: the scene has no [camera] table (its default view is not reproduced here)")
    eye, target = cam_t["position"], cam_t["look_at"]
    up = cam_t.get("up", [0.0, 1.0, 0.0])
    fov = float(cam_t.get("fov", 35.0))
    aspect = float(cam_t.get("width", 1280)) / float(cam_t.get("height", 720))
    azimuth, elevation = sun_angles(spec.get("sun", {}))
    sun_dir = sun_direction(azimuth, elevation)

    bpy.ops.wm.read_factory_settings(use_empty=True)
    glb = os.path.join(args.outdir, "scene.glb")
    if not os.path.isfile(glb):
        sys.exit(f"render_demo: no {glb} (run `snowscape demo --out {args.outdir}` first)")
    bpy.ops.import_scene.gltf(filepath=glb)
    scene = bpy.context.scene
    names = sorted(o.name for o in scene.objects if o.type == "MESH")

    far = add_far_snow(scene)

    vdb = os.path.join(args.outdir, "snow.vdb")
    if os.path.isfile(vdb):
        try:
            bpy.ops.object.volume_import(filepath=vdb)
            vol = bpy.context.active_object
            vol.name = "snow_density"
            vol.rotation_euler = (math.pi / 2, 0.0, 0.0)  # +y up -> +z up, as the importer does
            vol.hide_render = True
            print(f"render_demo: added {vdb} as the volume object snow_density (hidden from render)")
        except Exception as e:  # an optional extra: never fail the picture for it
            print(f"render_demo: could not add {vdb}: {e}")

    cam_data = bpy.data.cameras.new("camera")
    cam_data.sensor_fit = "VERTICAL"
    cam_data.sensor_height = 24.0
    cam_data.lens = 12.0 / math.tan(math.radians(fov) / 2)
    cam_data.clip_start, cam_data.clip_end = 0.01, 1000.0
    cam = bpy.data.objects.new("camera", cam_data)
    scene.collection.objects.link(cam)
    cam.matrix_world = look_matrix(to_blender(eye), to_blender(target), to_blender(up))
    scene.camera = cam

    from mathutils import Vector

    sun_b = Vector(to_blender(sun_dir))
    lamp = bpy.data.lights.new("sun", "SUN")
    lamp.energy = 5.0  # W/m²
    lamp.angle = math.radians(0.53)
    lamp.color = (1.0, 0.96, 0.9)
    sun = bpy.data.objects.new("sun", lamp)
    scene.collection.objects.link(sun)
    sun.rotation_euler = sun_b.to_track_quat("Z", "Y").to_euler()  # lights along its -Z
    sky = setup_world(scene, sun_b, elevation)

    r = scene.render
    r.engine = "CYCLES"
    r.resolution_x = args.width
    r.resolution_y = round(args.width / aspect)
    r.resolution_percentage = 100
    r.film_transparent = False
    if args.threads > 0:
        r.threads_mode, r.threads = "FIXED", args.threads
    c = scene.cycles
    c.device = "CPU"
    c.samples = args.samples
    c.use_adaptive_sampling = True
    c.max_bounces = 6
    denoiser = "none"
    try:
        c.use_denoising = True
        c.denoiser = "OPENIMAGEDENOISE"
        denoiser = "OpenImageDenoise"
    except (TypeError, AttributeError) as e:
        c.use_denoising = False
        print(f"render_demo: no denoiser ({e})")
    for vt in ("AgX", "Filmic", "Standard"):
        try:
            scene.view_settings.view_transform = vt
            break
        except TypeError:
            continue
    scene.view_settings.exposure = args.exposure

    ext = os.path.splitext(args.image)[1].lower()
    if ext in (".jpg", ".jpeg"):
        r.image_settings.file_format = "JPEG"
        r.image_settings.quality = 90
    else:
        r.image_settings.file_format = "PNG"
        r.image_settings.color_mode = "RGB"
        r.image_settings.compression = 90
    r.filepath = os.path.abspath(args.image)
    os.makedirs(os.path.dirname(r.filepath) or ".", exist_ok=True)
    print(f"render_demo: objects {names}; sun azimuth {azimuth:.1f}°, elevation {elevation:.1f}°; "
          f"sky {sky}; far snow plane at z {far if far is None else round(far, 3)} m; camera fov {fov}° at {eye} -> {target}; "
          f"{r.resolution_x}x{r.resolution_y}, {args.samples} samples, denoiser {denoiser}")
    t1 = time.time()
    bpy.ops.render.render(write_still=True)
    t2 = time.time()
    print(f"render_demo: wrote {args.image} (setup {t1 - t0:.1f} s, render {t2 - t1:.1f} s)")


if __name__ == "__main__":
    main()
