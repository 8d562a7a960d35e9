//! The pipeline, stage after stage (design.md section 1):
//! scene → voxelize → solid grid → accumulate → snow grid → render → image.
//! Each stage's memory is estimated before anything is allocated; each stage's output is
//! written (atomically) as soon as it exists, so a later failure loses nothing earlier.

use crate::error::CliError;
use crate::progress::StageBar;
use crate::report::Report;
use serde_json::json;
use snowscape_core::{Grid3, GridSpec, MemoryBudget, MemoryEstimate, SolidGrid, Vec3};
use snowscape_render::{RenderInput, RenderMode, RenderObject};
use snowscape_scene::Scene;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Which stages a run performs (voxelize always runs: every other stage stands on it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StageSet {
    /// Snow accumulation (chapter 3).
    pub accumulate: bool,
    /// Snow-cover rendering (chapter 6).
    pub render: bool,
}

impl StageSet {
    /// All the stages the scene configures.
    pub fn configured(scene: &Scene) -> Self {
        Self {
            accumulate: scene.snowfall.is_some(),
            render: true,
        }
    }

    /// Only rendering (with a snow grid from a file).
    pub fn render_only() -> Self {
        Self {
            accumulate: false,
            render: true,
        }
    }

    /// `--stages a,b,c`.
    pub fn parse(list: &[String], scene: &Scene) -> Result<Self, CliError> {
        let mut s = Self {
            accumulate: false,
            render: false,
        };
        for name in list.iter().map(|n| n.trim()).filter(|n| !n.is_empty()) {
            match name {
                "accumulate" => {
                    if scene.snowfall.is_none() {
                        return Err(CliError::Usage(format!(
                            "--stages: the scene '{}' has no [snowfall] table, so accumulate has nothing to do",
                            scene.name
                        )));
                    }
                    s.accumulate = true;
                }
                "render" => s.render = true,
                // Voxelize always runs; naming it alone runs only it.
                "voxelize" => {}
                "melt" | "snowfall" => {
                    return Err(CliError::Usage(format!(
                        "--stages: the {name} stage is not available in this version (available: accumulate, render)"
                    )));
                }
                other => {
                    return Err(CliError::Usage(format!(
                        "--stages: unknown stage '{other}'; expected a comma list of voxelize, accumulate, melt, render, snowfall"
                    )));
                }
            }
        }
        Ok(s)
    }
}

/// How a run is performed.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Output folder.
    pub out: PathBuf,
    /// Stages to run.
    pub stages: StageSet,
    /// Seed of every random stream.
    pub seed: u64,
    /// Memory budget.
    pub budget: MemoryBudget,
    /// Also write image.exr.
    pub exr: bool,
    /// A snow grid to render instead of accumulating one.
    pub snow_file: Option<PathBuf>,
}

/// What a run prints when done.
#[derive(Debug, Default)]
pub struct Summary {
    /// One line per stage.
    pub lines: Vec<String>,
}

/// The memory estimates of the stages that will run.
fn estimates(scene: &Scene, stages: &StageSet) -> Vec<MemoryEstimate> {
    let mut v = vec![snowscape_voxel::estimate_memory(&scene.domain)];
    if let (true, Some(p)) = (stages.accumulate, scene.snowfall.as_ref()) {
        v.push(snowscape_snowfall::estimate_memory(&scene.domain, p));
    }
    if stages.render {
        v.push(snowscape_render::estimate_memory(
            scene.domain.dims,
            &scene.render,
            &scene.camera,
        ));
    }
    v
}

/// The largest estimate (stages run one after another).
pub fn peak_memory(scene: &Scene, stages: &StageSet) -> u64 {
    estimates(scene, stages)
        .iter()
        .map(|e| e.bytes)
        .max()
        .unwrap_or(0)
}

/// Refuses a run whose estimate exceeds the budget, pointing at `domain.voxel`.
pub fn check_memory(
    scene: &Scene,
    stages: &StageSet,
    budget: MemoryBudget,
) -> Result<(), CliError> {
    for e in estimates(scene, stages) {
        if let Err(m) = budget.check(&e) {
            return Err(scene.error_at("domain.voxel", m.to_string()).into());
        }
    }
    Ok(())
}

/// Runs the stages of `opts` on `scene`, writing every file into `opts.out`.
pub fn run(scene: &Scene, opts: &RunOptions) -> Result<Summary, CliError> {
    check_memory(scene, &opts.stages, opts.budget)?;
    let out = &opts.out;
    std::fs::create_dir_all(out).map_err(CliError::write(out))?;
    let mut report = Report::new(scene, opts.seed);
    let mut summary = Summary::default();

    // Voxelize the ground and obstacles into the solid grid.
    let t0 = Instant::now();
    let bar = StageBar::new("voxelize");
    let solid = snowscape_voxel::voxelize(&scene.ground, &scene.objects, &scene.domain, &bar);
    bar.finish();
    let path = out.join("solid.npy");
    snowscape_io::npy::write_grid(&path, &solid.occupancy()).map_err(CliError::write(&path))?;
    let solid_voxels = solid.solid_count();
    let seconds = t0.elapsed().as_secs_f64();
    report.stage("voxelize", seconds, json!({ "solid_voxels": solid_voxels }));
    summary.lines.push(format!(
        "voxelize    {:>7.2} s  {} voxels, {solid_voxels} solid",
        seconds,
        scene.domain.dims.len()
    ));

    // Snow: accumulate it, or read it from a file.
    let snow = if let Some(file) = &opts.snow_file {
        Some(read_snow(file, &scene.domain, &solid)?)
    } else if opts.stages.accumulate {
        let params = scene
            .snowfall
            .as_ref()
            .ok_or_else(|| CliError::Usage("the scene has no [snowfall] table".into()))?;
        let t0 = Instant::now();
        let bar = StageBar::new("accumulate");
        let acc = snowscape_snowfall::accumulate(&solid, params, opts.seed, &bar)
            .map_err(|e| CliError::stage("accumulate")(e.to_string()))?;
        bar.finish();
        let path = out.join("snow.npy");
        snowscape_io::npy::write_grid(&path, &acc.snow).map_err(CliError::write(&path))?;
        let seconds = t0.elapsed().as_secs_f64();
        summary.lines.push(format!(
            "accumulate  {:>7.2} s  {} parcels, {:.3} m³ of snow",
            seconds, acc.report.parcels_launched, acc.report.snow_volume_m3
        ));
        report.stage("accumulate", seconds, &acc.report);
        Some(acc.snow)
    } else {
        None
    };

    // Render the snow cover with the obstacles and ground.
    if opts.stages.render {
        let t0 = Instant::now();
        let snow = snow.unwrap_or_else(|| Grid3::new(scene.domain.dims));
        let objects = render_objects(scene);
        let input = RenderInput {
            snow: &snow,
            spec: scene.domain,
            solid: Some(&solid),
            ground: Some(&scene.ground),
            objects: &objects,
            camera: scene.camera,
            sun: scene.sun,
            params: &scene.render,
            seed: opts.seed,
        };
        let bar = StageBar::new("render");
        let rendered = snowscape_render::render(&input, &bar)
            .map_err(|e| CliError::stage("render")(e.to_string()))?;
        bar.finish();
        let path = out.join("snow_surface.ply");
        snowscape_io::mesh_out::write_ply(&path, &rendered.snow_mesh)
            .map_err(CliError::write(&path))?;
        write_image(&out.join("image.png"), &rendered.image)?;
        if let Some(poly) = &rendered.polygon_image {
            write_image(&out.join("image_polygon.png"), poly)?;
        }
        if opts.exr {
            let path = out.join("image.exr");
            let img = &rendered.image;
            snowscape_io::image::write_exr_rgb32f(&path, img.width, img.height, &img.rgb)
                .map_err(CliError::write(&path))?;
        }
        let seconds = t0.elapsed().as_secs_f64();
        summary.lines.push(format!(
            "render      {:>7.2} s  {}×{}, {} triangles, mode {}",
            seconds,
            rendered.stats.width,
            rendered.stats.height,
            rendered.stats.triangles,
            mode_name(rendered.stats.mode)
        ));
        report.stage("render", seconds, &rendered.stats);
    }

    let path = out.join("report.json");
    report.write(&path).map_err(CliError::write(&path))?;
    Ok(summary)
}

fn mode_name(m: RenderMode) -> &'static str {
    match m {
        RenderMode::Full => "full",
        RenderMode::Polygon => "polygon",
        RenderMode::Both => "both",
    }
}

/// Obstacles and ground as triangle meshes for the renderer.
fn render_objects(scene: &Scene) -> Vec<RenderObject> {
    let h = scene.domain.voxel;
    let mut objects: Vec<RenderObject> = scene
        .objects
        .iter()
        .map(|o| RenderObject {
            mesh: o.tessellate(h),
            material: o.material.clone(),
        })
        .collect();
    // The ground inside the domain; outside it the renderer lays its surround of snow.
    let ground = scene
        .ground
        .tessellate(scene.domain.bounds(), (h * 4.0).max(0.02));
    if !ground.is_empty() {
        objects.push(RenderObject {
            mesh: ground,
            material: scene.ground_material.clone(),
        });
    }
    objects
}

fn write_image(path: &Path, img: &snowscape_render::LinearImage) -> Result<(), CliError> {
    let rgb8 = snowscape_render::to_srgb8(img);
    snowscape_io::image::write_png_rgb8(path, img.width, img.height, &rgb8)
        .map_err(CliError::write(path))
}

/// Reads a snow grid for `render --snow`: shape must match the scene's domain; values are
/// clamped to 0..1 and snow inside solids is removed.
fn read_snow(file: &Path, spec: &GridSpec, solid: &SolidGrid) -> Result<Grid3<f32>, CliError> {
    let mut g =
        snowscape_io::npy::read_grid_f32(file).map_err(|e| CliError::Input(e.to_string()))?;
    if g.dims() != spec.dims {
        return Err(CliError::Input(format!(
            "{}: expected a grid of shape ({}, {}, {}) to match the scene's domain, found ({}, {}, {})",
            file.display(),
            spec.dims.nx,
            spec.dims.ny,
            spec.dims.nz,
            g.dims().nx,
            g.dims().ny,
            g.dims().nz
        )));
    }
    for (v, &l) in g.as_mut_slice().iter_mut().zip(solid.labels.as_slice()) {
        *v = if l == SolidGrid::AIR {
            v.clamp(0.0, 1.0)
        } else {
            0.0
        };
    }
    Ok(g)
}

/// `snowscape mesh`: surface of a grid, in world coordinates, as PLY/OBJ/GLB.
pub fn mesh_command(
    file: &Path,
    out: &Path,
    blur: u32,
    threshold: f32,
    voxel: f32,
    origin: &[f32],
) -> Result<(), CliError> {
    if !(1..=3).contains(&blur) {
        return Err(CliError::Usage(format!(
            "--blur: expected 1..=3 passes (the seed's range), found {blur}"
        )));
    }
    if !(0.3..=0.7).contains(&threshold) {
        return Err(CliError::Usage(format!(
            "--threshold: expected 0.3..=0.7 (the seed's range), found {threshold}"
        )));
    }
    if !(voxel.is_finite() && voxel > 0.0) {
        return Err(CliError::Usage(format!(
            "--voxel: expected a positive size in metres, found {voxel}"
        )));
    }
    let ext = out
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    if !matches!(ext.as_str(), "ply" | "obj" | "glb") {
        return Err(CliError::Usage(format!(
            "--out: expected a .ply, .obj or .glb file, found '{}'",
            out.display()
        )));
    }
    let origin = Vec3::new(origin[0], origin[1], origin[2]);
    if !origin.is_finite() {
        return Err(CliError::Usage(
            "--origin: expected three finite numbers".into(),
        ));
    }
    let grid =
        snowscape_io::npy::read_grid_f32(file).map_err(|e| CliError::Input(e.to_string()))?;
    let spec = GridSpec {
        origin,
        voxel,
        dims: grid.dims(),
    };
    let mesh = snowscape_surface::extract_surface(&grid, &spec, blur, threshold)
        .map_err(|e| CliError::Input(format!("{}: {e}", file.display())))?;
    snowscape_io::mesh_out::write_mesh(out, &mesh).map_err(CliError::write(out))?;
    println!(
        "wrote {} ({} triangles, {} vertices)",
        out.display(),
        mesh.len(),
        mesh.positions.len()
    );
    Ok(())
}

/// `snowscape noise`: the 1/f noise 3-D texture as .npy.
pub fn noise_command(out: &Path, size: usize, beta: f32, seed: u64) -> Result<(), CliError> {
    if !(4..=512).contains(&size) {
        return Err(CliError::Usage(format!(
            "--size: expected 4..=512 texels, found {size}"
        )));
    }
    if !(beta.is_finite() && (0.0..=4.0).contains(&beta)) {
        return Err(CliError::Usage(format!(
            "--beta: expected a number in 0..=4, found {beta}"
        )));
    }
    let tex = snowscape_texture::NoiseTexture::generate(size, beta, seed)
        .map_err(|e| CliError::stage("noise")(e.to_string()))?;
    snowscape_io::npy::write_grid(out, &tex.into_grid()).map_err(CliError::write(out))?;
    println!("wrote {} ({size}³, β = {beta})", out.display());
    Ok(())
}
