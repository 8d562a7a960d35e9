//! The entry point: snow grid, obstacles, camera and sun in; picture(s), the rendered snow
//! mesh and statistics out.
//!
//! [`render`] is the stage's pipeline: check the inputs; then, each step timed in
//! [`RenderStats`], in two branches at once, blur the snow ∪ solid field and extract its
//! surface ([`crate::cover`], seed 6.2) beside what does not depend on that surface (the
//! surround's depths, [`crate::surround`], the obstacles' BVH, the sky-visibility grid, the
//! ice grains and, unless in polygon mode, the 1/f noise); then the noise's footprint
//! pyramid ([`crate::prefilter`]); in two more, cut the snow's part out of the surface at the domain's
//! sides and bucket it in its lattice grid, the surround built on that cut's edge beside the
//! lattice (with its BVH and the far snow plane), beside, unless in polygon mode, the
//! sun-transmittance grid and the surround's slab sweep; trace the film; scale by the
//! exposure.

use glam::{Vec2, Vec3};
use rayon::prelude::*;
use serde::Serialize;
use snowscape_core::{
    Camera, Checker, Dims, Grid3, GridSpec, MemoryEstimate, Progress, Sun, TriMesh,
};
use std::time::Instant;

use crate::cover::RawCover;
use crate::error::RenderError;
use crate::film::{Film, render_film};
use crate::grain::Grains;
use crate::integrator::{Integrator, Terms};
use crate::lattice::LatticeGrid;
use crate::prefilter::ShadedPyramid;
use crate::scatter::FacetShading;
use crate::sky::Sky;
use crate::transmittance::TransmittanceGrid;
use crate::volume::{NoiseVolume, snow_fraction, trilinear};
use crate::world::{Obstacles, World};
use crate::{LinearImage, RenderMode, RenderParams};

/// An obstacle or the ground, in world coordinates, with its material.
#[derive(Clone, Debug)]
pub struct RenderObject {
    /// The triangles (counter-clockwise seen from outside).
    pub mesh: TriMesh,
    /// How it looks.
    pub material: snowscape_core::Material,
}

/// Everything a render needs.
pub struct RenderInput<'a> {
    /// Snow fill fraction per voxel, 0..1.
    pub snow: &'a Grid3<f32>,
    /// Where the snow grid sits.
    pub spec: GridSpec,
    /// The voxelized ground and obstacles on the same grid, if known: the surface is drawn
    /// from snow ∪ solid so thin snow on them survives the blur ([`crate::cover`]).
    pub solid: Option<&'a snowscape_core::SolidGrid>,
    /// The ground, if any: outside the domain it is covered by the surround's snow
    /// ([`crate::surround`]). The ground's own mesh (in `objects`) need only cover the domain.
    pub ground: Option<&'a snowscape_geometry::Ground>,
    /// Obstacles and ground.
    pub objects: &'a [RenderObject],
    /// The camera (its width and height are the picture's).
    pub camera: Camera,
    /// The sun (its direction is used; brightness is `params.i_0`).
    pub sun: Sun,
    /// The `[render]` table.
    pub params: &'a RenderParams,
    /// Seed of the noise, the grains and the anti-aliasing pattern.
    pub seed: u64,
    /// Mean ice-grain diameter per voxel of the snow grid, m (0 where there is none), as the
    /// melt stage leaves it (`melt_grain.npy`): where the grains are coarser than the scene's,
    /// the snow draws as wet, coarse melt forms ([`crate::aged`]). `None`: the scene's snow
    /// everywhere.
    pub grain: Option<&'a Grid3<f32>>,
}

/// Figures of one render, for `report.json`.
#[derive(Clone, Debug, Default, Serialize)]
pub struct RenderStats {
    /// Picture width, pixels.
    pub width: u32,
    /// Picture height, pixels.
    pub height: u32,
    /// Triangles of the snow surface.
    pub triangles: usize,
    /// Triangles of the surround.
    pub surround_triangles: usize,
    /// Snow depth of the surround (median of the domain's border columns), m.
    pub surround_depth: f32,
    /// full | polygon | both.
    pub mode: RenderMode,
    /// Field, blur, surface extraction and surround, s.
    pub surface_seconds: f64,
    /// Snow lattice grid and obstacle BVH builds, s.
    pub bvh_seconds: f64,
    /// Sky-visibility grid, s.
    pub sky_visibility_seconds: f64,
    /// Noise, grain texture and transmittance grid, s.
    pub volume_setup_seconds: f64,
    /// Tracing the film, s.
    pub trace_seconds: f64,
    /// Camera rays traced.
    pub camera_rays: u64,
    /// Pixels supersampled for anti-aliasing.
    pub refined_pixels: u64,
    /// Cells of the sun-transmittance grid.
    pub transmittance_cells: usize,
}

/// The result of a render.
pub struct RenderOutput {
    /// The picture of the requested mode (full for `both`), exposed linear RGB.
    pub image: LinearImage,
    /// The polygons-only picture in mode `both`.
    pub polygon_image: Option<LinearImage>,
    /// Per pixel (row-major from the top-left), the distance from the eye to the nearest
    /// surface any of its samples hit, metres; infinite for the sky ([`crate::film::Film`]).
    pub depth: Vec<f32>,
    /// The passes for compositing (camera-space depth, coverage, snow mask, normals, object
    /// id), per pixel like `depth`, from the same samples as `image` ([`crate::aov`]).
    pub passes: crate::aov::Passes,
    /// The surface that was rendered (world coordinates).
    pub snow_mesh: TriMesh,
    /// Figures.
    pub stats: RenderStats,
}

/// What the second branch of the first stage builds (see [`render`]): everything that does
/// not depend on the snow's surface.
struct Side<'a> {
    plan: Option<SurroundPlan<'a>>,
    surround_seconds: f64,
    /// The obstacles with their BVH; the surround is added once the snow's surface is known.
    obstacles: Obstacles<'a>,
    obstacle_seconds: f64,
    sky_vis: crate::skyvis::SkyVisibility,
    cells_seconds: f64,
    grains: Result<Grains, RenderError>,
    noise: Option<Result<NoiseVolume, RenderError>>,
    snow_near: SnowNear,
    texture_seconds: f64,
}

impl<'a> Side<'a> {
    /// The surround's depths, the obstacles' BVH, the sky-visibility cells, the ice
    /// grains, the 1/f noise (unless in polygon mode) and where snow is near, each timed.
    fn build(input: &RenderInput<'a>) -> Self {
        let t0 = Instant::now();
        let plan = SurroundPlan::new(input);
        let surround_seconds = t0.elapsed().as_secs_f64();
        let t0 = Instant::now();
        let obstacles = Obstacles::new(input.objects, TriMesh::default(), None);
        let obstacle_seconds = t0.elapsed().as_secs_f64();
        let t0 = Instant::now();
        let sky_vis = sky_visibility(input);
        let cells_seconds = t0.elapsed().as_secs_f64();
        let t0 = Instant::now();
        let grains = Grains::new(input.params, input.seed).map_err(RenderError::from);
        let noise = (input.params.mode != RenderMode::Polygon).then(|| noise_volume(input));
        let snow_near = SnowNear::new(input.snow);
        Side {
            plan,
            surround_seconds,
            obstacles,
            obstacle_seconds,
            sky_vis,
            cells_seconds,
            grains,
            noise,
            snow_near,
            texture_seconds: t0.elapsed().as_secs_f64(),
        }
    }
}

/// The snow's part of the surface and its lattice grid (the first branch of the second
/// stage, see [`render`]).
struct SnowSurface {
    mesh: TriMesh,
    grid: LatticeGrid,
    cut_seconds: f64,
    lattice_seconds: f64,
}

impl SnowSurface {
    /// Cuts the snow's triangles (`keep`) out of the whole iso-surface `mesh` of the field on
    /// `f_spec`, and buckets them in the lattice grid of the field's voxel centres.
    /// With `clip` (an xz rectangle: the domain, where a surround meets the snow), the surface
    /// is cut exactly at its sides ([`crate::cover::clip_to_plan`]): the field's margin
    /// beyond the domain (border columns repeated, for the blur) is the surround's place.
    /// `beside(mesh)` runs on the cut mesh while the lattice grid is built.
    fn build<R: Send>(
        mesh: TriMesh,
        keep: Option<&[bool]>,
        f_spec: &GridSpec,
        clip: Option<(Vec2, Vec2)>,
        beside: impl FnOnce(&TriMesh) -> R + Send,
    ) -> (Self, R) {
        let t0 = Instant::now();
        let mesh = match clip {
            Some((lo, hi)) => crate::cover::clip_kept_to_plan(mesh, keep, lo, hi),
            None => crate::cover::snow_part(mesh, keep),
        };
        let cut_seconds = t0.elapsed().as_secs_f64();
        let ((grid, lattice_seconds), r) = rayon::join(
            || {
                let t0 = Instant::now();
                let grid = LatticeGrid::build(
                    &mesh,
                    f_spec.origin + Vec3::splat(0.5 * f_spec.voxel),
                    f_spec.voxel,
                );
                (grid, t0.elapsed().as_secs_f64())
            },
            || beside(&mesh),
        );
        (
            SnowSurface {
                mesh,
                grid,
                cut_seconds,
                lattice_seconds,
            },
            r,
        )
    }
}

/// Most cells of the transmittance grid (64 MiB of f32); larger snow grids get coarser cells.
const MAX_TRANSMITTANCE_CELLS: usize = 1 << 24;

/// The first invalid entry of the `[render]` table, as an error.
fn first_invalid(params: &RenderParams) -> Result<(), RenderError> {
    let mut c = Checker::new();
    params.check(&mut c);
    match c.found.into_iter().next() {
        Some(i) => Err(RenderError::Param {
            path: i.path,
            expected: i.expected,
        }),
        None => Ok(()),
    }
}

/// The cells of the transmittance grid: the snow mesh's box grown by the march depth,
/// aligned with the snow grid, coarsened to stay within the cell budget.
fn transmittance_spec(mesh_bounds: snowscape_core::Aabb, spec: &GridSpec, margin: f32) -> GridSpec {
    let b = mesh_bounds
        .expand(margin + 2.0 * spec.voxel)
        .intersect(spec.bounds().expand(2.0 * spec.voxel));
    // Cells of two voxels: the grid carries depth attenuation and shadows of snow and
    // obstacles (the fine shading comes from the iso-density normals), 8× fewer cells.
    let mut h = 2.0 * spec.voxel;
    loop {
        let lo = ((b.min - spec.origin) / h).floor();
        let hi = ((b.max - spec.origin) / h).ceil();
        let n = (hi - lo).max(Vec3::ONE);
        let dims = Dims::new(n.x as usize, n.y as usize, n.z as usize);
        if dims.len() <= MAX_TRANSMITTANCE_CELLS {
            return GridSpec {
                origin: spec.origin + lo * h,
                voxel: h,
                dims,
            };
        }
        h *= 1.25;
    }
}

/// Where there is snow nearby: per voxel, whether it or one of its 26 neighbours holds snow
/// (fill over 1 %), on the grid padded by one voxel on every side.
struct SnowNear {
    /// Padded dims.
    n: [usize; 3],
    near: Vec<bool>,
}

impl SnowNear {
    /// The 3×3×3 dilation of `snow > 0.01`, one separable pass per axis.
    fn new(snow: &Grid3<f32>) -> Self {
        let d = snow.dims();
        let n = [d.nx + 2, d.ny + 2, d.nz + 2];
        let plane = n[1] * n[2];
        let mut a = vec![false; n[0] * plane];
        // Along z, then along y, within each padded plane.
        a.par_chunks_mut(plane).enumerate().for_each(|(pi, out)| {
            if pi == 0 || pi > d.nx {
                return;
            }
            let mut zs = vec![false; plane];
            let mut raw = vec![false; n[2] + 2];
            for j in 0..d.ny {
                let src = &snow.as_slice()[((pi - 1) * d.ny + j) * d.nz..][..d.nz];
                // raw[k + 2] is voxel k; padded voxel p reads raw[p .. p + 3].
                for (r, &v) in raw[2..2 + d.nz].iter_mut().zip(src) {
                    *r = v > 0.01;
                }
                let row = &mut zs[(j + 1) * n[2]..][..n[2]];
                for (p, o) in row.iter_mut().enumerate() {
                    *o = raw[p] | raw[p + 1] | raw[p + 2];
                }
            }
            for pj in 0..n[1] {
                let row = &mut out[pj * n[2]..][..n[2]];
                for q in pj.saturating_sub(1)..(pj + 2).min(n[1]) {
                    for (o, &z) in row.iter_mut().zip(&zs[q * n[2]..][..n[2]]) {
                        *o |= z;
                    }
                }
            }
        });
        // Along x.
        let mut near = vec![false; a.len()];
        near.par_chunks_mut(plane)
            .enumerate()
            .for_each(|(pi, out)| {
                for q in pi.saturating_sub(1)..(pi + 2).min(n[0]) {
                    for (o, &v) in out.iter_mut().zip(&a[q * plane..][..plane]) {
                        *o |= v;
                    }
                }
            });
        Self { n, near }
    }

    /// True when the voxel holding `x` (on `spec`, the snow's grid) or one of its 26
    /// neighbours holds snow.
    #[inline]
    fn at(&self, spec: &GridSpec, x: Vec3) -> bool {
        let f = spec.to_voxel(x);
        if !f.is_finite() {
            return false;
        }
        let (c, _) = crate::volume::floor_frac(f);
        let p = [c[0] + 1, c[1] + 1, c[2] + 1];
        if (0..3).any(|a| p[a] < 0 || p[a] as usize >= self.n[a]) {
            return false;
        }
        self.near[(p[0] as usize * self.n[1] + p[1] as usize) * self.n[2] + p[2] as usize]
    }
}

/// Renders the snow scene by equation (26) (see the crate documentation).
pub fn render(input: &RenderInput, progress: &dyn Progress) -> Result<RenderOutput, RenderError> {
    render_with(input, progress, |_, _| ()).map(|(out, ())| out)
}

/// Texels per side of the sun's shadow map a backdrop is rendered with.
pub const SHADOW_TEXELS: usize = 512;

/// [`render`] for the snowfall animation's backdrop: the picture with its depth
/// ([`RenderOutput::depth`]) and the shadow map toward the sun over everything that can cast
/// a shadow (the domain and the obstacles), for the flakes in the air.
pub fn render_backdrop(
    input: &RenderInput,
    progress: &dyn Progress,
) -> Result<(RenderOutput, crate::sun_shadow::SunShadow), RenderError> {
    let casters = input
        .objects
        .iter()
        .filter(|o| !o.mesh.is_empty())
        .fold(input.spec.bounds(), |b, o| b.union(o.mesh.bounds()));
    render_with(input, progress, |world, to_sun| {
        crate::sun_shadow::SunShadow::build(casters, to_sun, SHADOW_TEXELS, |r| {
            world
                .intersect(r, 0.0, f32::INFINITY)
                .map(|h| h.t * r.dir.length())
        })
    })
}

/// [`render`], then `with_world` on the traced world and the unit vector toward the sun
/// before the world is dropped.
fn render_with<T>(
    input: &RenderInput,
    progress: &dyn Progress,
    with_world: impl FnOnce(&World, Vec3) -> T,
) -> Result<(RenderOutput, T), RenderError> {
    let p = input.params;
    let sun_dir = check_input(input)?;

    // Two branches at once (one is mostly serial, so the other fills the idle core):
    // (a) the snow ∪ solid field, blur and the snow's surface (seed 6.2 steps 1-4);
    // (b) what does not depend on that surface (`Side`).
    let ((cover, cover_seconds), side) = rayon::join(|| raw_cover(input), || Side::build(input));
    let cover = cover?;
    let mesh_bounds = cover.kept_bounds();
    let has_mesh = mesh_bounds.min.x <= mesh_bounds.max.x;
    let grains = side.grains?;
    let aged = match input.grain {
        Some(g) if g.dims() == input.spec.dims => Some(crate::aged::Aged::new(
            g,
            input.spec,
            input.params,
            input.seed,
        )?),
        _ => None,
    };
    let noise = side.noise.transpose()?;
    let want_volume = noise.is_some() && has_mesh;
    let noise = noise.filter(|_| want_volume);
    let filtered = noise
        .as_ref()
        .filter(|_| p.filter)
        .map(|n| filtered_noise(n, input, sun_dir));

    // Two more at once: (a) the snow's part cut out of the surface, and the snow mesh in its
    // lattice grid; (b) the transmittance toward the sun (unless in polygon mode).
    let f_spec = cover.spec;
    let blurred = &cover.field;
    let mut obstacles = side.obstacles;
    let plan = side.plan.as_ref();
    let ((snow, (surround_tris, far, surround_secs)), trans) = rayon::join(
        || {
            let b = input.spec.bounds();
            let clip = plan.map(|_| (Vec2::new(b.min.x, b.min.z), Vec2::new(b.max.x, b.max.z)));
            // The surround (on the cut's edge heights) beside the snow's lattice grid.
            let obstacles = &mut obstacles;
            let (snow, (n, far, secs)) = SnowSurface::build(
                cover.mesh,
                cover.keep.as_deref(),
                &f_spec,
                clip,
                |snow_mesh| {
                    let t0 = Instant::now();
                    let (n, far) = match plan {
                        Some(plan) => {
                            let mesh = plan.mesh(input, blurred, &f_spec, snow_mesh);
                            let far = crate::surround::FarPlane::new(
                                plan.ground,
                                &input.spec,
                                &mesh,
                                plan.d,
                            );
                            let n = mesh.len();
                            obstacles.set_surround(mesh, Some(plan.hole(&input.spec)));
                            (n, far)
                        }
                        None => (0, None),
                    };
                    (n, far, t0.elapsed().as_secs_f64())
                },
            );
            (snow, (n, far, secs))
        },
        || {
            let noise = noise.as_ref()?;
            let (grid, secs) = sun_transmittance(
                input,
                sun_dir,
                blurred,
                &f_spec,
                noise,
                mesh_bounds,
                &side.snow_near,
            );
            let t0 = Instant::now();
            let layer =
                plan.map(|plan| layer_transmittance(input, plan, sun_dir, noise, grid.spec.voxel));
            Some(((grid, layer), secs + t0.elapsed().as_secs_f64()))
        },
    );
    let (trans, trans_seconds) = trans.unzip();
    let (trans, layer) = trans.unzip();
    let layer = layer.flatten();
    let world = World::from_parts(&snow.mesh, snow.grid, obstacles);
    // The sun's light carried through the pack (crate::diffusion), on the transmittance
    // grid's cells, when asked.
    let t0 = Instant::now();
    let diffusion = match (&trans, &noise) {
        (Some(tr), Some(nv)) if p.translucency > 0.0 => {
            Some(carried_light(input, &world, tr, nv, sun_dir))
        }
        _ => None,
    };
    let diffusion_seconds = t0.elapsed().as_secs_f64();

    // Trace. The sky visibility (ambient occlusion) and the obstacles' shadows in the
    // transmittance grid are computed as the trace reads their cells.
    let t0 = Instant::now();
    let sky = Sky::clear(sun_dir);
    let terms = terms(input, &sky, want_volume);
    let ids = crate::aov::ObjectIds::new(input.objects, input.ground);
    let integ = Integrator {
        world: &world,
        sky,
        noise: noise.as_ref(),
        filtered: filtered.as_ref(),
        trans: trans.as_ref(),
        layer: layer.as_ref(),
        field: want_volume.then_some((blurred, f_spec)),
        grains: &grains,
        aged: aged.as_ref(),
        sky_vis: Some(&side.sky_vis),
        far,
        diffusion: diffusion.as_ref().map(|d| (d, p.translucency)),
        terms,
        ids: &ids,
    };
    let mut film = render_film(
        &integ,
        &input.camera,
        p.samples,
        p.exposure,
        input.seed,
        progress,
    );
    let trace_seconds = t0.elapsed().as_secs_f64();
    let extra = with_world(&world, sun_dir);
    drop(world);

    let stats = RenderStats {
        width: input.camera.width,
        height: input.camera.height,
        triangles: snow.mesh.len(),
        surround_triangles: surround_tris,
        surround_depth: side.plan.as_ref().map_or(0.0, |p| p.d),
        mode: p.mode,
        surface_seconds: cover_seconds + snow.cut_seconds + side.surround_seconds + surround_secs,
        bvh_seconds: snow.lattice_seconds + side.obstacle_seconds,
        sky_visibility_seconds: side.cells_seconds,
        volume_setup_seconds: trans_seconds.map_or(0.0, |secs| side.texture_seconds + secs)
            + diffusion_seconds,
        trace_seconds,
        camera_rays: film.rays,
        refined_pixels: film.refined,
        transmittance_cells: trans.as_ref().map_or(0, |t| t.spec.dims.len()),
    };
    let depth = std::mem::take(&mut film.depth);
    let passes = std::mem::take(&mut film.passes);
    let (image, polygon_image) = expose(film, input);
    progress.set(1.0);
    Ok((
        RenderOutput {
            image,
            polygon_image,
            depth,
            passes,
            snow_mesh: snow.mesh,
            stats,
        },
        extra,
    ))
}

/// Checks the inputs: the `[render]` table, the camera, the snow grid against its spec, the
/// spec and the sun. Returns the unit direction toward the sun.
fn check_input(input: &RenderInput) -> Result<Vec3, RenderError> {
    let spec = input.spec;
    first_invalid(input.params)?;
    if input.camera.is_degenerate() {
        return Err(RenderError::Camera);
    }
    if input.snow.dims() != spec.dims {
        return Err(RenderError::Dims {
            grid: input.snow.dims().as_array(),
            spec: spec.dims.as_array(),
        });
    }
    if !(spec.voxel.is_finite() && spec.voxel > 0.0 && spec.origin.is_finite()) {
        return Err(RenderError::Spec {
            voxel: spec.voxel,
            origin: spec.origin.to_array(),
        });
    }
    let sun_dir = input.sun.direction;
    if !(sun_dir.is_finite() && sun_dir.length() > 1e-6) {
        return Err(RenderError::Sun(sun_dir.to_array()));
    }
    Ok(sun_dir.normalize())
}

/// The snow ∪ solid field, blurred, and its whole iso-surface with the snow's triangles
/// marked ([`crate::cover::snow_cover_raw`]), and the seconds it took.
fn raw_cover(input: &RenderInput) -> (Result<RawCover, RenderError>, f64) {
    let t0 = Instant::now();
    let p = input.params;
    let c = crate::cover::snow_cover_raw(
        input.snow,
        input.solid,
        &input.spec,
        p.blur_passes,
        p.threshold,
    );
    (c, t0.elapsed().as_secs_f64())
}

/// What the surround (the snow on the ground outside the domain, [`crate::surround`]) is made
/// from: the ground, the depth of snow per border column and the ground's offsets there, and
/// their median `d`, the level depth far out. None without a ground or without snow.
struct SurroundPlan<'a> {
    ground: &'a snowscape_geometry::Ground,
    depths: Vec<f32>,
    offsets: Vec<f32>,
    d: f32,
}

impl<'a> SurroundPlan<'a> {
    fn new(input: &RenderInput<'a>) -> Option<Self> {
        let spec = input.spec;
        let ground = input.ground?;
        if matches!(ground, snowscape_geometry::Ground::None) || spec.dims.is_empty() {
            return None;
        }
        let depths = crate::surround::column_depths(input.snow, input.solid, &spec);
        let offsets = crate::surround::column_ground_offsets(input.solid, ground, &spec);
        let d = crate::surround::median_border_depth(&depths, spec.dims.nx, spec.dims.nz);
        if d <= 0.0 && depths.iter().all(|&v| v <= 0.0) {
            return None;
        }
        Some(Self {
            ground,
            depths,
            offsets,
            d,
        })
    }

    /// The surround's mesh: at the domain's edge it starts where the snow mesh, cut there,
    /// ends (its vertices on the sides; elsewhere the surface of the blurred field), with a
    /// skirt tucked under the snow's edge against cracks between the two tessellations.
    fn mesh(
        &self,
        input: &RenderInput,
        field: &Grid3<f32>,
        f_spec: &GridSpec,
        snow_mesh: &TriMesh,
    ) -> TriMesh {
        let spec = input.spec;
        let d = spec.dims;
        let column = |x: f32, z: f32| {
            let c = spec.voxel_of(Vec3::new(x, spec.origin.y, z));
            let (i, k) = (
                c.x.clamp(0, d.nx as i32 - 1) as usize,
                c.z.clamp(0, d.nz as i32 - 1) as usize,
            );
            i * d.nz + k
        };
        let reach = 50.0 * spec.size().max_element();
        let b = spec.bounds();
        let edges = crate::surround::EdgeHeights::new(
            snow_mesh,
            Vec2::new(b.min.x, b.min.z),
            Vec2::new(b.max.x, b.max.z),
        );
        let top = |x: f32, z: f32| {
            let at = column(x, z);
            let ground_top = self.ground.height_at(x, z) + self.offsets[at];
            let cap = ground_top + self.depths[at] + 3.0 * spec.voxel;
            let y_lo = ground_top - spec.voxel;
            if let Some(y) = edges.at(x, z, (y_lo, cap), 2.0 * spec.voxel) {
                return y;
            }
            crate::surround::snow_top(
                field,
                f_spec,
                input.params.threshold,
                (x, z),
                (ground_top - spec.voxel, cap),
                ground_top + self.depths[at],
            )
        };
        crate::surround::surround_mesh_with(self.ground, &spec, self.d, reach, true, true, top)
    }

    /// The domain's plan less the skirt, and the distance beyond which the surround has
    /// settled: rays that keep away from the domain's edge skip the surround's BVH.
    fn hole(&self, spec: &GridSpec) -> ((Vec2, Vec2), f32) {
        let b = spec.bounds();
        // The skirt reaches one cell (at most 2.5 voxels) into the domain.
        let s = 2.5 * spec.voxel;
        let hole = (
            Vec2::new(b.min.x + s, b.min.z + s),
            Vec2::new(b.max.x - s, b.max.z - s),
        );
        let settled = crate::surround::blend_length(spec) + 4.0 * spec.voxel + s;
        (hole, settled)
    }
}

/// The sky-visibility grid (ambient occlusion), with the cells near a surface (matter: snow
/// over half full, or solid, beside air) still to compute.
fn sky_visibility(input: &RenderInput) -> crate::skyvis::SkyVisibility {
    let spec = input.spec;
    let sv_cell = (6.0 * spec.voxel).max(spec.size().max_element() / 48.0);
    let d = spec.dims;
    let matter_row = |i: usize, j: usize, row: &mut [u8]| {
        let at = (i * d.ny + j) * d.nz;
        let snow = &input.snow.as_slice()[at..at + d.nz];
        match input.solid {
            Some(s) => {
                let lab = &s.labels.as_slice()[at..at + d.nz];
                for ((m, &v), &l) in row.iter_mut().zip(snow).zip(lab) {
                    *m = u8::from(v > 0.5) | u8::from(l != snowscape_core::SolidGrid::AIR);
                }
            }
            None => {
                for (m, &v) in row.iter_mut().zip(snow) {
                    *m = u8::from(v > 0.5);
                }
            }
        }
    };
    let cells = crate::skyvis::surface_cells(&spec, sv_cell, matter_row);
    crate::skyvis::SkyVisibility::new(&spec, sv_cell, 16.0 * sv_cell, |i, j, k| {
        *cells.get(i, j, k)
    })
}

/// The tiled 1/f noise as a density-and-gradient volume.
fn noise_volume(input: &RenderInput) -> Result<NoiseVolume, RenderError> {
    let p = input.params;
    let tex = snowscape_texture::NoiseTexture::generate(
        p.noise_size as usize,
        p.beta,
        snowscape_core::rng::mix64(input.seed ^ 0x6e6f697365),
    )?;
    let tiled = snowscape_texture::TiledNoise::new(tex, p.tile_size)?;
    Ok(NoiseVolume::from_tiled(&tiled))
}

/// The noise's shading filtered by footprint ([`crate::prefilter`]) for the sun `sun_dir`,
/// its specular lobe about the half vector of the camera's axis.
fn filtered_noise(noise: &NoiseVolume, input: &RenderInput, sun_dir: Vec3) -> ShadedPyramid {
    let p = input.params;
    let scatter = FacetShading {
        k_d: p.k_d,
        k_s: p.scatter_k_s,
        n_s: p.scatter_n,
    };
    let c = &input.camera;
    let v0 = (c.position - c.look_at).normalize_or(Vec3::Y);
    let h0 = (sun_dir + v0).normalize_or_zero();
    ShadedPyramid::build(noise, |n| {
        std::f32::consts::PI * scatter.shade_with_half(n, sun_dir, h0)
    })
}

/// The transmittance toward the sun through the snow (the `blurred` field on `f_spec` times
/// the noise) over the snow mesh's box, and the seconds it took; the obstacles' shadows in it
/// are left to be found as the trace reads its cells, where light still reaches and there is
/// snow nearby.
fn sun_transmittance(
    input: &RenderInput,
    sun_dir: Vec3,
    blurred: &Grid3<f32>,
    f_spec: &GridSpec,
    noise: &NoiseVolume,
    mesh_bounds: snowscape_core::Aabb,
    snow_near: &SnowNear,
) -> (TransmittanceGrid, f64) {
    let t0 = Instant::now();
    let p = input.params;
    let t_spec = transmittance_spec(mesh_bounds, f_spec, p.max_depth);
    let (gamma, thr) = (p.gamma, p.threshold);
    let sigma_t = |x: Vec3| {
        let snow = snow_fraction(trilinear(blurred, f_spec, x), thr);
        if snow > 0.0 {
            gamma * snow * noise.sample(x).0.max(0.0)
        } else {
            0.0
        }
    };
    let mut trans = TransmittanceGrid::sweep(t_spec, sun_dir, sigma_t);
    trans.defer_visibility(|t, x| t > 1e-3 && snow_near.at(&input.spec, x));
    (trans, t0.elapsed().as_secs_f64())
}

/// The sun's light carried through the snow ([`crate::diffusion`]) on the cells of the
/// transmittance grid: snow where the snow grid's fill at a cell's centre exceeds 0.3 (beyond
/// the domain's sides, the border column's), solid where the solid grid is and below the
/// ground; the light on each surface cell is a shadow ray's (snow and
/// obstacles) times the cos to the cell-scale surface; σ_t is the render's γ times the
/// noise's mean density.
fn carried_light(
    input: &RenderInput,
    world: &World,
    trans: &TransmittanceGrid,
    noise: &NoiseVolume,
    sun_dir: Vec3,
) -> crate::diffusion::Diffusion {
    use crate::diffusion::{Cell, Diffusion};
    let spec = input.spec;
    let t_spec = trans.spec;
    let solid_at = |x: Vec3| {
        input.solid.is_some_and(|s| {
            let v = spec.voxel_of(x);
            let d = spec.dims;
            (0..d.nx as i32).contains(&v.x)
                && (0..d.ny as i32).contains(&v.y)
                && (0..d.nz as i32).contains(&v.z)
                && *s.labels.get(v.x as usize, v.y as usize, v.z as usize)
                    != snowscape_core::SolidGrid::AIR
        })
    };
    // Beyond the domain's sides the snow goes on (the border columns, as the blur's margin
    // and the surround have it), and below the ground is solid: only the snow's real surface
    // is a surface.
    let b = spec.bounds();
    let inset = 0.5 * spec.voxel;
    let cell = |i: usize, j: usize, k: usize| {
        let c = t_spec.center(i, j, k);
        let x = Vec3::new(
            c.x.clamp(b.min.x + inset, b.max.x - inset),
            c.y,
            c.z.clamp(b.min.z + inset, b.max.z - inset),
        );
        let below_ground = input.ground.is_some_and(|g| c.y < g.height_at(c.x, c.z));
        if below_ground || solid_at(x) {
            return Cell::Solid;
        }
        let s = trilinear(input.snow, &spec, x);
        if s > 0.3 {
            Cell::Snow(s.min(1.0))
        } else {
            Cell::Air
        }
    };
    // The sun on the surface at a surface cell: a shadow ray from a cell above it (in the
    // air), through snow and obstacles, times the cos to the cell-scale surface.
    let light = |x: Vec3, n_s: Vec3| {
        let cos = n_s.dot(sun_dir);
        if cos <= 0.0 {
            return 0.0;
        }
        let o = x + n_s * t_spec.voxel;
        let lit = !world.occluded(&snowscape_core::Ray::new(o, sun_dir), 0.0, f32::INFINITY);
        f32::from(u8::from(lit)) * cos
    };
    Diffusion::solve(t_spec, cell, light, input.params.gamma * noise.mean())
}

/// The sun's transmittance below the surround's level snow
/// ([`crate::transmittance::LayerTransmittance`]), on cells of `h` like the domain's grid.
fn layer_transmittance(
    input: &RenderInput,
    plan: &SurroundPlan,
    sun_dir: Vec3,
    noise: &NoiseVolume,
    h: f32,
) -> crate::transmittance::LayerTransmittance {
    let p = input.params;
    let c = input.spec.bounds().center();
    let y0 = plan.ground.height_at(c.x, c.z) + plan.d;
    crate::transmittance::LayerTransmittance::new(y0, p.max_depth, h, p.tile_size, sun_dir, |x| {
        p.gamma * noise.sample(x).0.max(0.0)
    })
}

/// The constants of equation (26) from the `[render]` table, the sky and the camera.
fn terms(input: &RenderInput, sky: &Sky, volume: bool) -> Terms {
    let p = input.params;
    Terms {
        sun: p.i_0 * sky.sun,
        ambient: p.i_a * sky.ambient,
        i_a: p.i_a,
        k_d: p.k_d,
        gamma: p.gamma,
        step: p.step,
        max_depth: p.max_depth,
        scatter: FacetShading {
            k_d: p.k_d,
            k_s: p.scatter_k_s,
            n_s: p.scatter_n,
        },
        eps: 0.02 * input.spec.voxel,
        pixel_angle: input.camera.fov.to_radians() / input.camera.height.max(1) as f32,
        volume,
        threshold: p.threshold,
        haze: crate::aerial::Haze {
            sigma: if p.visibility.is_finite() {
                50f32.ln() / p.visibility
            } else {
                0.0
            },
            start: 0.0,
            airlight: Vec3::ZERO,
        },
    }
}

/// The film's picture(s) of the requested mode, scaled by the exposure: the full one (or
/// the polygon one in polygon mode), and the polygon one in mode both.
fn expose(film: Film, input: &RenderInput) -> (LinearImage, Option<LinearImage>) {
    let p = input.params;
    let (w, h) = (input.camera.width, input.camera.height);
    let to_image = |v: Vec<Vec3>| LinearImage {
        width: w,
        height: h,
        rgb: v.into_iter().map(|c| (c * p.exposure).to_array()).collect(),
    };
    match p.mode {
        RenderMode::Full => (to_image(film.full), None),
        RenderMode::Polygon => (to_image(film.polygon), None),
        RenderMode::Both => (to_image(film.full), Some(to_image(film.polygon))),
    }
}

/// Peak memory of a render of a snow grid of `snow_dims` (besides the input grid itself).
pub fn estimate_memory(snow_dims: Dims, params: &RenderParams, camera: &Camera) -> MemoryEstimate {
    let n = snow_dims.len() as u64;
    let (nx, ny, nz) = (
        snow_dims.nx as u64,
        snow_dims.ny as u64,
        snow_dims.nz as u64,
    );
    // Snow ∪ solid field grown at the edges, the blurred snow alone and one blur scratch.
    let grown = 4 * (snow_dims.nx as u64 + 8) * snow_dims.ny as u64 * (snow_dims.nz as u64 + 8);
    let blur = 3 * grown;
    // Surface: about 6 triangles per surface voxel, surface ≤ twice the box's face area;
    // per triangle 12 B indices, ~0.5 vertex of 24 B, and ~64 B of BVH (nodes and copies).
    let tris = 6 * 2 * (nx * nz + nx * ny + ny * nz);
    let mesh = tris * (12 + 12 + 64 + 8);
    let volume = if params.mode == RenderMode::Polygon {
        0
    } else {
        let m = params.noise_size as u64;
        let noise = (m / 2 + 1) * m * m * 8 + m * m * m * (4 + 12 + 16);
        noise + 4 * (n.min(MAX_TRANSMITTANCE_CELLS as u64))
    };
    // Surround (a few ten thousand triangles and their BVH) and the sky-visibility grid.
    let surround = 8 << 20;
    let sky = 4 * 64 * 64 * 64;
    let pixels = camera.width as u64 * camera.height as u64;
    // Per pixel: the first pass's samples and display values, both pictures and the depth
    // by rows and gathered, and the passes by rows and gathered (crate::aov).
    let sample = std::mem::size_of::<crate::integrator::Sample>() as u64;
    let film = pixels * (sample + 8 + 24 + 24 + 2 * crate::aov::Passes::BYTES_PER_PIXEL);
    MemoryEstimate::new(
        "render",
        blur + mesh + volume + film + surround + sky,
        "a coarser domain.voxel or a smaller camera size",
    )
}
