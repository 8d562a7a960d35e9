//! From the document as written to a validated [`Scene`]: defaults, ranges, names,
//! materials, mesh and height-field files.
//!
//! Promise: every problem found is recorded with the key path of the offending text (all
//! of them in one pass, not just the first); if there is any, the result is one
//! [`SceneError`] at the earliest problem in the file with the others attached as related
//! diagnostics. Range rules (issue 2): sizes > 0; voxel smaller than the domain and at
//! most [`MAX_VOXELS`] voxels; temperatures −40..+5 °C, blur passes 1..3, threshold
//! 0.3..0.7 (checked by the stages' own `check`); camera not degenerate, nor any key of the
//! snowfall animation's camera path with the camera's up, fov and size; object names
//! unique; an object's `porosity` 0 ≤ φ < 0.95; mesh files readable; no NaN or infinity
//! anywhere. An object's `porosity` goes to the snowfall table's per-object list
//! ([`snowscape_params::SnowfallParams::porosity`], index n for object n).

use crate::doc::{
    DomainDoc, GroundDoc, HeightFieldDoc, MaterialRef, MaterialTable, MeshRef, ObjectDoc,
    SHAPE_KEYS, SceneDoc, ShapeDoc, SunDoc,
};
use crate::solar::{parse_time, solar_position};
use crate::{MAX_VOXELS, Quality, Scene, SceneError, SceneSource, SpanIndex, SunPlace};
use glam::{Vec2, Vec3};
use snowscape_core::{Camera, Checker, GridSpec, Material, Sun};
use snowscape_geometry::{Ground, HeightField, MeshShape, Object, Part, Shape, Transform};
use snowscape_params::AnimationParams;
use std::collections::{BTreeMap, HashMap};
use std::path::Path;
use std::sync::Arc;

/// Default sun when the scene has no `[sun]` table: south-south-east, 30° up.
pub(crate) const DEFAULT_SUN: (f32, f32) = (160.0, 30.0);
/// Default direct-beam irradiance, W/m² (clear winter sky at mid latitudes).
pub(crate) const DEFAULT_IRRADIANCE: f32 = 900.0;
/// Voxels along the longest side of the domain when `domain.voxel` is not given.
pub(crate) const DEFAULT_VOXELS_ALONG_LONGEST: f32 = 256.0;

/// Everything the checks need to know about the source.
pub(crate) struct Ctx<'a> {
    pub file: &'a str,
    pub path: Option<&'a Path>,
    pub text: Arc<str>,
    pub spans: SpanIndex,
    pub base_dir: &'a Path,
}

/// One problem: where (key path), what, and optionally what to do.
struct Problem {
    path: String,
    message: String,
    help: Option<String>,
    /// Point at the key rather than its value.
    at_key: bool,
    /// Text under the underline; the key path when absent.
    label: Option<String>,
}

#[derive(Default)]
struct Problems(Vec<Problem>);

impl Problems {
    fn add(&mut self, path: impl Into<String>, message: impl Into<String>) {
        self.0.push(Problem {
            path: path.into(),
            message: message.into(),
            help: None,
            at_key: false,
            label: None,
        });
    }

    fn add_help(
        &mut self,
        path: impl Into<String>,
        message: impl Into<String>,
        help: impl Into<String>,
    ) {
        self.0.push(Problem {
            path: path.into(),
            message: message.into(),
            help: Some(help.into()),
            at_key: false,
            label: None,
        });
    }

    fn add_at_key(
        &mut self,
        path: impl Into<String>,
        message: impl Into<String>,
        help: impl Into<String>,
    ) {
        self.0.push(Problem {
            path: path.into(),
            message: message.into(),
            help: Some(help.into()),
            at_key: true,
            label: None,
        });
    }

    /// Moves a checker's findings in, as "`path`: expected …".
    fn take(&mut self, c: Checker) {
        for f in c.found {
            let expected = tidy_found(&f.expected);
            self.0.push(Problem {
                message: format!("{}: expected {expected}", f.path),
                path: f.path,
                help: None,
                at_key: false,
                label: Some(format!("expected {expected}")),
            });
        }
    }

    /// Runs `f` on a fresh checker under `prefix` and takes its findings.
    fn check(&mut self, prefix: &str, f: impl FnOnce(&mut Checker)) {
        // Checker paths are the prefix segments joined with dots, so one level will do.
        let mut c = Checker::new();
        if prefix.is_empty() {
            f(&mut c);
        } else {
            c.within(prefix, f);
        }
        self.take(c);
    }

    fn into_error(self, ctx: &Ctx) -> Option<SceneError> {
        let mut located: Vec<(usize, SceneError)> = self
            .0
            .into_iter()
            .map(|p| {
                let found = ctx.spans.lookup(&p.path);
                let span = if p.at_key {
                    found.entry.key.clone().unwrap_or(found.entry.value.clone())
                } else {
                    found.entry.value.clone()
                };
                let start = span.start;
                let label = if found.path != p.path && !found.path.is_empty() {
                    format!("{} is missing here", &p.path[found.path.len() + 1..])
                } else if let Some(l) = p.label {
                    l
                } else if found.path == p.path {
                    p.path.clone()
                } else {
                    format!("{} is not written in the file", p.path)
                };
                let mut e = SceneError::at(ctx.file, &ctx.text, span, p.message, label);
                if let Some(h) = p.help {
                    e = e.with_help(h);
                }
                (start, e)
            })
            .collect();
        // Earliest in the file first; stable, so checks of one key keep their order.
        located.sort_by_key(|(s, _)| *s);
        let mut it = located.into_iter().map(|(_, e)| e);
        let first = it.next()?;
        Some(first.with_related(it.take(20).collect()))
    }
}

/// Turns the document into a scene, or the first problem (with the others related).
pub(crate) fn build(doc: SceneDoc, ctx: Ctx) -> Result<Scene, SceneError> {
    let mut p = Problems::default();

    let name = build_name(&doc, &ctx, &mut p);
    let seed = doc.seed.unwrap_or(1);
    let (domain, domain_size) = build_domain(&doc.domain, doc.ground.as_ref(), &mut p);
    let materials = build_materials(&doc.materials, &mut p);
    let (ground, ground_material) = build_ground(
        doc.ground.as_ref().unwrap_or(&GroundDoc::default()),
        &domain,
        domain_size,
        &materials,
        &ctx,
        &mut p,
    );
    refuse_ground_below(&ground, &domain, &ctx, &mut p);
    let (objects, part_paths) = build_objects(&doc.object, &materials, &ctx, &mut p);
    check_stage_tables(&doc, &mut p);
    let (sun, sun_place) = build_sun(doc.sun.as_ref(), &mut p);
    check_melt(&doc, &objects, &mut p);
    let camera = match &doc.camera {
        Some(cam) => {
            check_camera(cam, &mut p);
            *cam
        }
        None => default_camera(&domain, domain_size),
    };
    check_animation(&doc, &camera, &mut p);

    if let Some(e) = p.into_error(&ctx) {
        return Err(e);
    }
    Ok(Scene {
        name,
        description: doc.description.clone(),
        seed,
        domain,
        domain_size,
        ground,
        ground_material,
        objects,
        // The wind preset applied here, where it is known which keys the file wrote; the
        // animation's default rate with it, while the preset is still known.
        snowfall: doc.snowfall.as_ref().map(|s| {
            let mut sf = s.with_preset(|key| ctx.spans.contains(&format!("snowfall.{key}")));
            sf.porosity = porosity_of(&doc.object);
            if let Some(a) = &mut sf.animation
                && a.rate.is_none()
                && a.count.is_none()
            {
                a.rate = Some(AnimationParams::default_rate(s.preset));
            }
            sf
        }),
        sun,
        sun_place,
        melt: doc.melt.clone(),
        camera,
        render: doc.render.clone(),
        quality: Quality::Final,
        source: SceneSource {
            file: ctx.file.to_string(),
            path: ctx.path.map(Path::to_path_buf),
            base_dir: ctx.base_dir.to_path_buf(),
            text: ctx.text.clone(),
            spans: ctx.spans.clone(),
            part_paths,
        },
    })
}

/// `[melt]`: its ranges, and each `[[melt.heat]]` names an object of the scene (once).
fn check_melt(doc: &SceneDoc, objects: &[Object], p: &mut Problems) {
    let Some(m) = &doc.melt else { return };
    p.check("melt", |c| m.check(c));
    let names: Vec<&str> = objects.iter().map(|o| o.name.as_str()).collect();
    for (n, h) in m.heat.iter().enumerate() {
        let key = format!("melt.heat.{n}.object");
        if !names.contains(&h.object.as_str()) {
            p.add_help(
                &key,
                format!("melt.heat.{n}.object: no object is named \"{}\"", h.object),
                format!("name one of the scene's objects: {}", names.join(", ")),
            );
        } else if m.heat[..n].iter().any(|e| e.object == h.object) {
            p.add(
                &key,
                format!(
                    "melt.heat.{n}.object: \"{}\" is already warm (one entry per object)",
                    h.object
                ),
            );
        }
    }
}

/// `[snowfall.animation]`: each key of its camera path, with the scene camera's `up`, `fov`
/// and image size, must form an image (its own ranges are checked with the `[snowfall]`
/// table). Skipped when the scene camera itself is at fault (reported there).
fn check_animation(doc: &SceneDoc, camera: &Camera, p: &mut Problems) {
    let Some(a) = doc.snowfall.as_ref().and_then(|s| s.animation.as_ref()) else {
        return;
    };
    if camera.is_degenerate() {
        return;
    }
    for (n, k) in a.camera.iter().enumerate() {
        // A key that is not finite or looks at its own position is refused by its check.
        let d = k.look_at - k.position;
        if !(k.position.is_finite() && k.look_at.is_finite() && d.length() >= 1e-3) {
            continue;
        }
        let at = Camera {
            position: k.position,
            look_at: k.look_at,
            ..*camera
        };
        if at.is_degenerate() {
            let key = format!("snowfall.animation.camera.{n}");
            p.add_help(
                format!("{key}.look_at"),
                format!(
                    "{key}: the view direction {:?} is parallel to camera.up {:?}, so this key's \
                     image has no orientation",
                    d.normalize().to_array(),
                    camera.up.to_array()
                ),
                "tilt this key's view slightly, or set camera.up to a direction across the path's views",
            );
        }
    }
    // Between keys: the camera at every frame's time must form an image too (two keys
    // looking opposite ways from one place pass through a view that looks at the eye).
    if a.camera.len() < 2 || !a.duration.is_finite() || !a.fps.is_finite() || a.fps <= 0.0 {
        return;
    }
    for f in 0..a.frame_count().min(1_000_000) {
        let t = f as f32 / a.fps;
        let Some((position, look_at)) = a.camera_at(t) else {
            return;
        };
        let cam = Camera {
            position,
            look_at,
            ..*camera
        };
        if cam.is_degenerate() {
            // The key that ends the segment the frame lies in.
            let n = a
                .camera
                .iter()
                .position(|k| k.time >= t)
                .unwrap_or(a.camera.len() - 1);
            let key = format!("snowfall.animation.camera.{n}");
            p.add_help(
                format!("{key}.look_at"),
                format!(
                    "{key}: on the way to this key, at frame {f} ({t:.3} s), the camera looks at its own position or along camera.up and cannot form an image"
                ),
                "move this key's look_at so the view turns less between the two keys, or add a key between them",
            );
            return;
        }
    }
}

/// Refuses a ground that lies entirely below the domain, more than a voxel under its floor:
/// snow would have nothing to settle on. (Ground at or just under the floor is fine: the
/// floor's bottom layer stands for it.)
fn refuse_ground_below(ground: &Ground, domain: &GridSpec, ctx: &Ctx, p: &mut Problems) {
    let b = domain.bounds();
    let highest = match ground {
        Ground::None => return,
        Ground::Plane { .. } => [
            (b.min.x, b.min.z),
            (b.max.x, b.min.z),
            (b.min.x, b.max.z),
            (b.max.x, b.max.z),
        ]
        .iter()
        .map(|&(x, z)| ground.height_at(x, z))
        .fold(f32::NEG_INFINITY, f32::max),
        Ground::HeightField(hf) => hf.heights.iter().copied().fold(f32::NEG_INFINITY, f32::max),
    };
    if highest.is_finite() && highest < b.min.y - domain.voxel {
        let key = if ctx.spans.contains("domain.origin") {
            "domain.origin"
        } else {
            "ground"
        };
        p.add_help(
            key,
            format!(
                "{key}: the ground (highest point y = {highest} m) lies entirely below the domain \
                 (floor at y = {} m, domain.origin), so snow would fall through it",
                b.min.y
            ),
            "lower domain.origin's y to the ground's height or below it, or raise ground.height",
        );
    }
}

/// `name`: as written (not blank), else the file's stem, else `scene`.
fn build_name(doc: &SceneDoc, ctx: &Ctx, p: &mut Problems) -> String {
    match &doc.name {
        Some(n) if n.trim().is_empty() => {
            p.add("name", "name: expected a non-empty scene name");
            String::new()
        }
        Some(n) => n.clone(),
        None => ctx
            .path
            .and_then(|q| q.file_stem())
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scene".to_string()),
    }
}

/// `[[object]]`: every object with its unique name, material, transform and parts; and the
/// key path of each part (for messages of later stages).
fn build_objects(
    docs: &[ObjectDoc],
    materials: &BTreeMap<String, Material>,
    ctx: &Ctx,
    p: &mut Problems,
) -> (Vec<Object>, Vec<Vec<String>>) {
    let mut objects = Vec::with_capacity(docs.len());
    let mut part_paths = Vec::with_capacity(docs.len());
    let mut names: HashMap<String, usize> = HashMap::new();
    for (n, o) in docs.iter().enumerate() {
        let base = format!("object.{n}");
        let name = object_name(o, n, &mut names, p);
        let material = match &o.material {
            Some(r) => resolve_material(r, &format!("{base}.material"), materials, p),
            None => preset("stone"),
        };
        let transform = transform_of(o.translate, o.rotate, o.scale);
        p.check(&base, |c| transform.check(c));
        if let Some(phi) = o.porosity {
            check_porosity(phi, &base, p);
        }
        let (parts, paths) = object_parts(o, &base, ctx, p);
        objects.push(Object {
            name,
            parts,
            transform,
            material,
        });
        part_paths.push(paths);
    }
    (objects, part_paths)
}

/// The most open a porous object may be: beyond it a screen hardly stops the wind.
const MAX_POROSITY: f32 = 0.95;

/// `object.N.porosity`: an open-area fraction, 0 ≤ porosity < [`MAX_POROSITY`].
fn check_porosity(phi: f32, base: &str, p: &mut Problems) {
    if !(0.0..MAX_POROSITY).contains(&phi) {
        p.check(base, |c| {
            c.fail(
                "porosity",
                format!(
                    "an open-area fraction, 0 <= porosity < {MAX_POROSITY} (0 = solid, a slatted snow fence about 0.5), found {phi}"
                ),
            )
        });
    }
}

/// Each object's `porosity` in file order (index n for object n, `SolidGrid` label n + 2:
/// one `[[object]]` is one object, whatever its parts or mesh file hold), 0 where not written.
fn porosity_of(docs: &[ObjectDoc]) -> Vec<f32> {
    docs.iter().map(|o| o.porosity.unwrap_or(0.0)).collect()
}

/// Object `n`'s name: as written (not blank, not a duplicate), else `object-N`.
fn object_name(
    o: &ObjectDoc,
    n: usize,
    names: &mut HashMap<String, usize>,
    p: &mut Problems,
) -> String {
    let base = format!("object.{n}");
    let name = o
        .name
        .clone()
        .unwrap_or_else(|| format!("object-{}", n + 1));
    if name.trim().is_empty() {
        p.add(
            format!("{base}.name"),
            format!("{base}.name: expected a non-empty name"),
        );
    } else if let Some(&first) = names.get(&name) {
        p.add_help(
            format!("{base}.name"),
            format!("{base}.name: duplicate object name `{name}` (object.{first} has it too)"),
            "object names must be unique: other tables refer to objects by name",
        );
    } else {
        names.insert(name.clone(), n);
    }
    name
}

/// An object's parts: its one shape key, or its `[[object.part]]` entries (not both), each
/// with its key path.
fn object_parts(
    o: &ObjectDoc,
    base: &str,
    ctx: &Ctx,
    p: &mut Problems,
) -> (Vec<Part>, Vec<String>) {
    let shapes = o.shapes();
    let mut parts = Vec::new();
    let mut paths = Vec::new();
    match (&o.part, shapes.is_empty()) {
        (Some(list), true) if !list.is_empty() => {
            for (m, part) in list.iter().enumerate() {
                let pbase = format!("{base}.part.{m}");
                let t = transform_of(part.translate, part.rotate, part.scale);
                p.check(&pbase, |c| t.check(c));
                if let Some((key, shape)) = one_shape(part.shapes(), &pbase, "part", ctx, p) {
                    let path = format!("{pbase}.{key}");
                    if let Some(shape) = make_shape(shape, &path, ctx, p) {
                        parts.push(Part {
                            shape,
                            transform: t,
                        });
                        paths.push(path);
                    }
                }
            }
        }
        (Some(_), false) => {
            p.add_at_key(
                format!("{base}.{}", shapes[0].0),
                format!("{base}: an object has either one shape key or [[object.part]] entries, not both"),
                "move the shape into its own [[object.part]] entry",
            );
        }
        (_, _) => {
            if let Some((key, shape)) = one_shape(shapes, base, "object", ctx, p) {
                let path = format!("{base}.{key}");
                if let Some(shape) = make_shape(shape, &path, ctx, p) {
                    parts.push(Part {
                        shape,
                        transform: Transform::default(),
                    });
                    paths.push(path);
                }
            }
        }
    }
    (parts, paths)
}

/// Stage tables: their own range checks, prefixed with the table name.
fn check_stage_tables(doc: &SceneDoc, p: &mut Problems) {
    if let Some(s) = &doc.snowfall {
        p.check("snowfall", |c| s.check(c));
    }
    p.check("render", |c| doc.render.check(c));
}

/// Stages check `f32` values as `f64`, so "found 0.8999999761581421" means the `f32` 0.9:
/// print the shortest text that reads back as the same `f32`.
fn tidy_found(expected: &str) -> String {
    let Some(i) = expected.rfind("found ") else {
        return expected.to_string();
    };
    let (head, tail) = expected.split_at(i + 6);
    let end = tail
        .find(|c: char| !(c.is_ascii_digit() || matches!(c, '.' | '-' | 'e' | '+')))
        .unwrap_or(tail.len());
    let (num, rest) = tail.split_at(end);
    match num.parse::<f64>() {
        Ok(x) if x.is_finite() && (x as f32) as f64 == x => format!("{head}{}{rest}", x as f32),
        _ => expected.to_string(),
    }
}

fn preset(name: &str) -> Material {
    Material::preset(name).unwrap_or(Material {
        name: name.to_string(),
        albedo: [0.5; 3],
        roughness: 0.8,
        emissivity: 0.9,
    })
}

fn transform_of(t: Option<Vec3>, r: Option<Vec3>, s: Option<Vec3>) -> Transform {
    Transform {
        translate: t.unwrap_or(Vec3::ZERO),
        rotate: r.unwrap_or(Vec3::ZERO),
        scale: s.unwrap_or(Vec3::ONE),
    }
}

/// Exactly one shape key in a table; problems for none or several.
fn one_shape(
    mut shapes: Vec<(&'static str, ShapeDoc)>,
    base: &str,
    what: &str,
    ctx: &Ctx,
    p: &mut Problems,
) -> Option<(&'static str, ShapeDoc)> {
    match shapes.len() {
        0 => {
            let union = if what == "object" {
                " or [[object.part]] entries"
            } else {
                ""
            };
            p.add_help(
                base,
                format!(
                    "{base}: this {what} has no shape; expected one of {}{union}",
                    SHAPE_KEYS.join(", ")
                ),
                "e.g. sphere = { center = [0, 0.5, 0], radius = 0.2 }",
            );
            None
        }
        1 => shapes.pop(),
        _ => {
            // Report the second key in document order.
            let pos = |k: &str| {
                ctx.spans
                    .get(&format!("{base}.{k}"))
                    .map_or(usize::MAX, |e| e.value.start)
            };
            shapes.sort_by_key(|(k, _)| pos(k));
            let (a, b) = (shapes[0].0, shapes[1].0);
            let help = if what == "object" {
                "an object with several shapes is a union: give each shape its own [[object.part]] entry"
            } else {
                "give each shape its own [[object.part]] entry"
            };
            p.add_at_key(
                format!("{base}.{b}"),
                format!("{base}: one shape per {what}, found `{a}` and `{b}`"),
                help,
            );
            None
        }
    }
}

/// A shape ready for the scene: checked, and a mesh file read.
fn make_shape(shape: ShapeDoc, path: &str, ctx: &Ctx, p: &mut Problems) -> Option<Shape> {
    match shape {
        ShapeDoc::Ready(s) => {
            p.check(path, |c| s.check(c));
            Some(s)
        }
        ShapeDoc::Mesh(m) => load_mesh(&m, path, ctx, p).map(Shape::Mesh),
    }
}

fn load_mesh(m: &MeshRef, path: &str, ctx: &Ctx, p: &mut Problems) -> Option<MeshShape> {
    let key = if m.table {
        format!("{path}.path")
    } else {
        path.to_string()
    };
    if m.path.trim().is_empty() {
        p.add(
            key,
            format!("{path}: expected a mesh file path, found an empty string"),
        );
        return None;
    }
    let full = ctx.base_dir.join(&m.path);
    if !full.is_file() {
        p.add_help(
            key,
            format!(
                "{path}: mesh file `{}` not found (looked for {})",
                m.path,
                full.display()
            ),
            "mesh paths are relative to the folder of the scene file",
        );
        return None;
    }
    match snowscape_io::mesh_in::read_mesh(&full) {
        Ok(mesh) => Some(MeshShape {
            path: m.path.clone(),
            mesh,
        }),
        Err(e) => {
            p.add_help(
                key,
                format!("{path}: cannot use mesh file `{}`: {e}", m.path),
                "meshes are read from .obj, .gltf, .glb and .ply files",
            );
            None
        }
    }
}

/// Voxel layers of air the default domain leaves below the ground's reference height, so a
/// scene without `domain.origin` has its ground inside the grid, not on its floor.
pub(crate) const DEFAULT_LAYERS_BELOW_GROUND: f32 = 2.0;

/// `[domain]`: the grid. Without `origin` the domain is centred on x = z = 0 with its floor
/// [`DEFAULT_LAYERS_BELOW_GROUND`] voxels below the ground's reference height (the plane's
/// `height`, the height field's `base`, else 0).
fn build_domain(d: &DomainDoc, ground: Option<&GroundDoc>, p: &mut Problems) -> (GridSpec, Vec3) {
    let mut c = Checker::new();
    c.within("domain", |c| {
        for (n, s) in d.size.to_array().iter().enumerate() {
            c.positive(&format!("size.{n}"), *s as f64);
        }
        if let Some(o) = d.origin {
            c.finite("origin", &o.to_array());
        }
    });
    let size_ok = c.is_ok();
    p.take(c);
    let size = if size_ok { d.size } else { Vec3::ONE };
    let h = d
        .voxel
        .unwrap_or(size.max_element() / DEFAULT_VOXELS_ALONG_LONGEST);
    let ground_y = match ground {
        Some(g) if g.none == Some(true) => 0.0,
        Some(g) => match &g.heightfield {
            Some(hf) => hf.base.unwrap_or(0.0),
            None => g.height.unwrap_or(0.0),
        },
        None => 0.0,
    };
    let usable_h = h.is_finite() && h > 0.0 && h < size.min_element();
    let below = if ground.is_some_and(|g| g.none == Some(true)) || !usable_h {
        0.0
    } else {
        DEFAULT_LAYERS_BELOW_GROUND * h
    };
    let origin = d
        .origin
        .unwrap_or(Vec3::new(-0.5 * size.x, ground_y - below, -0.5 * size.z));
    let origin = if origin.is_finite() {
        origin
    } else {
        Vec3::ZERO
    };

    let fallback = GridSpec::from_domain(origin, size, size.max_element() / 16.0);
    if !(h.is_finite() && h > 0.0) {
        p.add(
            "domain.voxel",
            format!("domain.voxel: expected a positive voxel edge in metres, found {h}"),
        );
        return (fallback, size);
    }
    if !size_ok {
        return (fallback, size);
    }
    let min_side = size.min_element();
    if h >= min_side {
        p.add_help(
            "domain.voxel",
            format!("domain.voxel: expected a voxel edge smaller than the domain's smallest side ({min_side} m), found {h}"),
            "a voxel is a small cube; the domain is cut into many of them",
        );
        return (fallback, size);
    }
    // Voxel count, in floating point so absurd sizes cannot overflow.
    let n = |s: f32| ((s / h) as f64 - 1e-4).ceil().max(1.0);
    let (nx, ny, nz) = (n(size.x), n(size.y), n(size.z));
    let count = nx * ny * nz;
    if count > MAX_VOXELS as f64 {
        let h_min =
            ((size.x as f64 * size.y as f64 * size.z as f64) / MAX_VOXELS as f64).cbrt() * 1.001;
        p.add_help(
            "domain.voxel",
            format!(
                "domain.voxel: a voxel of {h} m gives {nx} × {ny} × {nz} = {count:.3e} voxels, more than the limit of 2^31 = {MAX_VOXELS}"
            ),
            format!("use domain.voxel = {} or larger (or a smaller domain.size); --quality preview doubles the voxel", round_up_3(h_min)),
        );
        return (fallback, size);
    }
    (GridSpec::from_domain(origin, size, h), size)
}

/// Rounds up to three significant figures.
fn round_up_3(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return x;
    }
    let e = 10f64.powi(x.log10().floor() as i32 - 2);
    (x / e).ceil() * e
}

fn build_materials(
    m: &BTreeMap<String, MaterialTable>,
    p: &mut Problems,
) -> BTreeMap<String, Material> {
    let mut out = BTreeMap::new();
    for (name, t) in m {
        let path = format!("materials.{name}");
        if Material::preset(name).is_some() {
            p.add_help(
                path.clone(),
                format!("{path}: `{name}` is a preset name"),
                format!("choose another name, e.g. [materials.my_{name}] with preset = \"{name}\""),
            );
        }
        out.insert(name.clone(), material_from_table(t, name, &path, p));
    }
    out
}

fn material_from_table(t: &MaterialTable, name: &str, path: &str, p: &mut Problems) -> Material {
    let mut m = match &t.preset {
        Some(pr) => match Material::preset(pr) {
            Some(m) => m,
            None => {
                p.add(
                    format!("{path}.preset"),
                    format!(
                        "{path}.preset: unknown preset `{pr}`; expected one of {}",
                        Material::PRESETS.join(", ")
                    ),
                );
                preset("stone")
            }
        },
        None => {
            if t.albedo.is_none() {
                p.add_help(
                    path,
                    format!("{path}: a material without a preset needs an albedo"),
                    "add albedo = [r, g, b] (linear, 0..1) or preset = \"stone\" (or wood, soil, grass, roof, metal, snow)",
                );
            }
            Material {
                name: name.to_string(),
                albedo: [0.5; 3],
                roughness: 0.8,
                emissivity: 0.9,
            }
        }
    };
    m.name = name.to_string();
    if let Some(a) = t.albedo {
        m.albedo = a;
    }
    if let Some(r) = t.roughness {
        m.roughness = r;
    }
    if let Some(e) = t.emissivity {
        m.emissivity = e;
    }
    p.check(path, |c| {
        for (n, a) in m.albedo.iter().enumerate() {
            if t.albedo.is_some() {
                c.range(&format!("albedo.{n}"), *a as f64, 0.0, 1.0);
            }
        }
        c.range("roughness", m.roughness as f64, 0.0, 1.0);
        c.range("emissivity", m.emissivity as f64, 0.0, 1.0);
    });
    m
}

fn resolve_material(
    r: &MaterialRef,
    path: &str,
    user: &BTreeMap<String, Material>,
    p: &mut Problems,
) -> Material {
    match r {
        MaterialRef::Name(n) => {
            if let Some(m) = user.get(n) {
                return m.clone();
            }
            if let Some(m) = Material::preset(n) {
                return m;
            }
            let mut known: Vec<&str> = Material::PRESETS.to_vec();
            known.extend(user.keys().map(String::as_str));
            p.add_help(
                path,
                format!("{path}: unknown material `{n}`; expected one of {}", known.join(", ")),
                "define your own under [materials.NAME], or write an inline table { preset = \"stone\", albedo = [r, g, b] }",
            );
            preset("stone")
        }
        MaterialRef::Table(t) => {
            let name = t.preset.clone().unwrap_or_else(|| "custom".to_string());
            material_from_table(t, &name, path, p)
        }
    }
}

fn build_ground(
    g: &GroundDoc,
    domain: &GridSpec,
    domain_size: Vec3,
    materials: &BTreeMap<String, Material>,
    ctx: &Ctx,
    p: &mut Problems,
) -> (Ground, Material) {
    let material = match &g.material {
        Some(r) => resolve_material(r, "ground.material", materials, p),
        None => preset("soil"),
    };
    let plane_keys = g.height.is_some() || g.slope.is_some();
    if g.none == Some(true) {
        if plane_keys || g.heightfield.is_some() {
            p.add_at_key(
                "ground.none",
                "ground: `none = true` cannot be combined with height, slope or heightfield",
                "keep one way of giving the ground",
            );
        }
        return (Ground::None, material);
    }
    if let Some(hf) = &g.heightfield {
        if plane_keys {
            let key = if g.height.is_some() {
                "ground.height"
            } else {
                "ground.slope"
            };
            p.add_at_key(
                key,
                "ground: a height field cannot be combined with `height` or `slope`",
                "use the height field's `base` and `height_scale`",
            );
        }
        return (
            build_heightfield(hf, domain, domain_size, ctx, p)
                .map_or(Ground::None, Ground::HeightField),
            material,
        );
    }
    let height = g.height.unwrap_or(0.0);
    let slope = g.slope.unwrap_or(Vec2::ZERO);
    let mut c = Checker::new();
    c.within("ground", |c| {
        c.finite("height", &[height]);
        c.range("slope.0", slope.x as f64, -3.0, 3.0);
        c.range("slope.1", slope.y as f64, -3.0, 3.0);
    });
    let ok = c.is_ok();
    p.take(c);
    if ok {
        // The plane must leave some of the domain above it.
        let b = domain.bounds();
        let lowest = [
            (b.min.x, b.min.z),
            (b.max.x, b.min.z),
            (b.min.x, b.max.z),
            (b.max.x, b.max.z),
        ]
        .iter()
        .map(|&(x, z)| height + slope.x * x + slope.y * z)
        .fold(f32::INFINITY, f32::min);
        if lowest >= b.max.y {
            let key = if g.height.is_some() {
                "ground.height"
            } else {
                "ground"
            };
            p.add_help(
                key,
                format!("ground: the ground plane (lowest point {lowest} m) lies above the whole domain (top at {} m)", b.max.y),
                "lower ground.height or raise domain.origin / domain.size",
            );
        }
    }
    (Ground::Plane { height, slope }, material)
}

fn build_heightfield(
    hf: &HeightFieldDoc,
    domain: &GridSpec,
    domain_size: Vec3,
    ctx: &Ctx,
    p: &mut Problems,
) -> Option<HeightField> {
    let path = "ground.heightfield";
    let size = hf.size.unwrap_or(Vec2::new(domain_size.x, domain_size.z));
    let origin = hf
        .origin
        .unwrap_or(Vec2::new(domain.origin.x, domain.origin.z));
    let scale = hf.height_scale.unwrap_or(1.0);
    let base = hf.base.unwrap_or(0.0);
    let mut c = Checker::new();
    c.within(path, |c| {
        c.positive("size.0", size.x as f64);
        c.positive("size.1", size.y as f64);
        c.finite("origin", &origin.to_array());
        c.positive("height_scale", scale as f64);
        c.finite("base", &[base]);
    });
    let ok = c.is_ok();
    p.take(c);
    let full = ctx.base_dir.join(&hf.path);
    if !full.is_file() {
        p.add_help(
            format!("{path}.path"),
            format!(
                "{path}.path: height-field file `{}` not found (looked for {})",
                hf.path,
                full.display()
            ),
            "the path is relative to the folder of the scene file",
        );
        return None;
    }
    let img = match snowscape_io::heightfield::read_heightfield_png(&full) {
        Ok(img) => img,
        Err(e) => {
            p.add_help(
                format!("{path}.path"),
                format!(
                    "{path}.path: cannot use height-field file `{}`: {e}",
                    hf.path
                ),
                "a height field is a 16-bit (or 8-bit) grayscale PNG, white = high",
            );
            return None;
        }
    };
    if img.width < 2 || img.height < 2 {
        p.add(
            format!("{path}.path"),
            format!(
                "{path}.path: expected an image of at least 2 × 2 pixels, found {} × {}",
                img.width, img.height
            ),
        );
        return None;
    }
    if !ok {
        return None;
    }
    let heights = img.values.iter().map(|v| base + scale * v).collect();
    Some(HeightField {
        origin,
        size,
        nx: img.width as usize,
        nz: img.height as usize,
        heights,
    })
}

fn build_sun(s: Option<&SunDoc>, p: &mut Problems) -> (Sun, Option<SunPlace>) {
    let Some(s) = s else {
        return (
            Sun::from_angles(DEFAULT_SUN.0, DEFAULT_SUN.1, DEFAULT_IRRADIANCE),
            None,
        );
    };
    let mut place = None;
    let irradiance = s.irradiance.unwrap_or(DEFAULT_IRRADIANCE);
    if !(irradiance.is_finite() && irradiance > 0.0 && irradiance <= 1500.0) {
        p.add(
            "sun.irradiance",
            format!("sun.irradiance: expected a number in (0, 1500] W/m², found {irradiance}"),
        );
    }
    let by_place = s.latitude.is_some() || s.longitude.is_some() || s.time.is_some();
    let (mut az, mut el) = DEFAULT_SUN;
    if by_place {
        if s.azimuth.is_some() || s.elevation.is_some() {
            let key = if s.azimuth.is_some() {
                "sun.azimuth"
            } else {
                "sun.elevation"
            };
            p.add_at_key(
                key,
                "sun: give either azimuth and elevation, or latitude, longitude and time, not both",
                "remove azimuth/elevation to compute them from the place and time",
            );
        }
        let missing: Vec<&str> = [
            ("latitude", s.latitude.is_none()),
            ("longitude", s.longitude.is_none()),
            ("time", s.time.is_none()),
        ]
        .iter()
        .filter(|(_, m)| *m)
        .map(|(k, _)| *k)
        .collect();
        if !missing.is_empty() {
            p.add(
                "sun",
                format!(
                    "sun: latitude, longitude and time go together; missing {}",
                    missing.join(", ")
                ),
            );
            return (Sun::from_angles(az, el, irradiance), None);
        }
        let (lat, lon) = (s.latitude.unwrap_or(0.0), s.longitude.unwrap_or(0.0));
        let mut c = Checker::new();
        c.within("sun", |c| {
            c.range("latitude", lat, -90.0, 90.0);
            c.range("longitude", lon, -180.0, 180.0);
        });
        let ok = c.is_ok();
        p.take(c);
        let text = s.time.as_ref().map(|t| t.0.clone()).unwrap_or_default();
        match parse_time(&text) {
            Err(e) => p.add("sun.time", format!("sun.time: {e}")),
            Ok(t) if ok => {
                let pos = solar_position(lat, lon, &t);
                if pos.elevation_deg <= 0.0 {
                    p.add_help(
                        "sun.time",
                        format!("sun.time: the sun is below the horizon then (elevation {:.1}°)", pos.elevation_deg),
                        "choose a daytime hour, and check the UTC offset and the sign of longitude (east positive)",
                    );
                } else {
                    az = pos.azimuth_deg as f32;
                    el = pos.elevation_deg as f32;
                    place = Some(SunPlace {
                        latitude: lat,
                        longitude: lon,
                        time: t,
                    });
                }
            }
            Ok(_) => {}
        }
    } else {
        az = s.azimuth.unwrap_or(DEFAULT_SUN.0);
        el = s.elevation.unwrap_or(DEFAULT_SUN.1);
        p.check("sun", |c| c.range("azimuth", az as f64, 0.0, 360.0));
        if !(el.is_finite() && el > 0.0 && el <= 90.0) {
            p.add(
                "sun.elevation",
                format!("sun.elevation: expected degrees above the horizon in (0, 90], found {el}"),
            );
        }
    }
    if !(az.is_finite() && el.is_finite()) {
        (az, el) = DEFAULT_SUN;
    }
    (Sun::from_angles(az, el, irradiance), place)
}

fn check_camera(cam: &Camera, p: &mut Problems) {
    let mut c = Checker::new();
    c.within("camera", |c| {
        c.finite("position", &cam.position.to_array());
        c.finite("look_at", &cam.look_at.to_array());
        c.finite("up", &cam.up.to_array());
        if !(cam.fov > 0.5 && cam.fov < 179.0) {
            c.fail(
                "fov",
                format!(
                    "a vertical field of view in degrees, 0.5 < fov < 179, found {}",
                    cam.fov
                ),
            );
        }
        c.range("width", cam.width as f64, 1.0, 16384.0);
        c.range("height", cam.height as f64, 1.0, 16384.0);
    });
    let ok = c.is_ok();
    p.take(c);
    if !ok {
        return;
    }
    let d = cam.look_at - cam.position;
    if d.length() < 1e-6 {
        p.add("camera.look_at", "camera.look_at: the camera looks at its own position; expected a point away from camera.position");
    } else if cam.up.length() < 1e-6 || d.normalize().cross(cam.up.normalize()).length() < 1e-4 {
        p.add_help(
            "camera.up",
            format!("camera.up: the view direction {:?} is parallel to up {:?}, so the image has no orientation", d.normalize().to_array(), cam.up.to_array()),
            "tilt the view slightly, or set up = [0, 0, -1] for a view straight down",
        );
    } else if cam.is_degenerate() {
        p.add("camera", "camera: the camera cannot form an image");
    }
}

/// A three-quarter view from the south-east, slightly from above, that frames the domain.
pub(crate) fn default_camera(domain: &GridSpec, size: Vec3) -> Camera {
    let look_at = domain.origin + size * Vec3::new(0.5, 0.25, 0.5);
    let fov: f32 = 35.0;
    let radius = 0.5 * Vec3::new(size.x, 0.6 * size.y, size.z).length();
    let distance = radius / (0.5 * fov.to_radians()).sin();
    let dir = Vec3::new(0.55, 0.42, 0.72).normalize();
    Camera {
        position: look_at + distance * dir,
        look_at,
        up: Vec3::Y,
        fov,
        width: 1280,
        height: 720,
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn found_values_print_as_f32() {
        assert_eq!(
            super::tidy_found("a number in 0.3..=0.7, found 0.8999999761581421"),
            "a number in 0.3..=0.7, found 0.9"
        );
        assert_eq!(
            super::tidy_found("a positive number, found -0.10000000149011612"),
            "a positive number, found -0.1"
        );
        assert_eq!(
            super::tidy_found("a positive number, found 0.1"),
            "a positive number, found 0.1"
        );
        assert_eq!(super::tidy_found("finite numbers"), "finite numbers");
        assert_eq!(super::tidy_found("x, found NaN"), "x, found NaN");
    }
}
