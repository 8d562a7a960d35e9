//! Stage *snowfall*: the snowfall animation (the seed's chapters 2 and 5, figures 39–40).
//!
//! The snowfall crate moves the flakes through the animation's wind; the render crate draws
//! the cover once as a backdrop with its depth and sun shadows (once per stage of the cover in
//! a time-lapse, once per frame for a moving camera), and each frame draws only the flakes over
//! it. Files: `frames/snowfall_NNNN.png`; for a fixed camera and cover the cached backdrop
//! `snowfall_background.exr` (exposed linear RGB) and `snowfall_depth.npy` (float32,
//! (height, width), metres from the eye, infinite for the sky); the animated preview
//! `snowfall_preview.png` (APNG) when the whole animation is drawn; `snowfall.mp4` with
//! `--video` when `ffmpeg` is on the PATH.
//!
//! Promise: frame N is the same file whether it is drawn alone (`--frames N..N`), in a range
//! or in the whole sequence, on any number of threads (the simulation starts each range from
//! the flakes' births, see `snowscape_snowfall::animation`; the drawing is per tile in a fixed
//! order).

use crate::error::CliError;
use crate::progress::StageBar;
use snowscape_core::{Camera, Grid3, Progress, SolidGrid, Stage};
use snowscape_params::{AnimationParams, OrientationData, SnowfallParams};
use snowscape_render::flake_texture::FlakeSet;
use snowscape_render::flakes::{Backdrop, FlakeFrame, FlakeLight, Lens, snowfall_haze, tumble};
use snowscape_render::sun_shadow::SunShadow;
use snowscape_render::{RenderInput, RenderObject};
use snowscape_scene::Scene;
use snowscape_snowfall::{CoverMask, Snowfall};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Codes of 255 by which the animated preview may leave a pixel as the frame before showed
/// it (see `snowscape_io::apng`): the faint shimmer of far flakes costs no bytes.
const PREVIEW_TOLERANCE: u8 = 3;

/// Frames of the animation to draw, inclusive and 0-based (`--frames A..B`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameRange {
    /// First frame.
    pub first: u32,
    /// Last frame.
    pub last: u32,
}

impl std::str::FromStr for FrameRange {
    type Err = String;

    /// `A..B` (inclusive) or a single frame `N`.
    fn from_str(s: &str) -> Result<Self, String> {
        let num = |t: &str| {
            t.trim().parse::<u32>().map_err(|_| {
                format!("expected A..B with whole frame numbers (e.g. 0..95), found '{s}'")
            })
        };
        let (first, last) = match s.split_once("..") {
            Some((a, b)) => (num(a)?, num(b.trim_start_matches('='))?),
            None => {
                let n = num(s)?;
                (n, n)
            }
        };
        if last < first {
            return Err(format!(
                "the last frame {last} comes before the first {first}"
            ));
        }
        Ok(FrameRange { first, last })
    }
}

/// The stages of the cover over the frames: one cover throughout, or a time-lapse's.
pub enum Covers<'a> {
    /// The cover the run made (or bare ground, or `--snow`'s) throughout.
    Fixed(&'a Grid3<f32>),
    /// A time-lapse: the covers at the checkpoints, from bare ground to the final depth.
    Growing(Vec<Grid3<f32>>),
}

/// What the stage needs from the run.
pub struct Context<'a> {
    /// The scene.
    pub scene: &'a Scene,
    /// The weather (with the animation table).
    pub params: &'a SnowfallParams,
    /// The voxel world.
    pub solid: &'a SolidGrid,
    /// The cover(s).
    pub covers: Covers<'a>,
    /// The melt's grains for the cover's look, if it ran.
    pub grain: Option<&'a Grid3<f32>>,
    /// The sun the cover is lit by.
    pub sun: snowscape_core::Sun,
    /// The obstacles and ground as meshes.
    pub objects: &'a [RenderObject],
    /// Output folder.
    pub out: &'a Path,
    /// Seed.
    pub seed: u64,
    /// `--frames`.
    pub frames: Option<FrameRange>,
    /// `--video`.
    pub video: bool,
    /// The render stage's picture of the same cover from the same camera, with its depth and
    /// sun shadows, when it ran just before (a fixed cover and camera reuse it).
    pub rendered: Option<(Backdrop, SunShadow)>,
}

/// What the stage did, for the summary and `report.json`.
#[derive(Debug, serde::Serialize)]
pub struct Figures {
    /// Frames drawn.
    pub frames_drawn: u32,
    /// First and last frame drawn.
    pub first_frame: u32,
    /// See `first_frame`.
    pub last_frame: u32,
    /// Frames in the whole animation.
    pub frame_count: u32,
    /// Backdrops rendered by this stage.
    pub backdrops: u32,
    /// Whether the render stage's picture served as the backdrop.
    pub backdrop_reused: bool,
    /// Seconds rendering backdrops.
    pub backdrop_seconds: f64,
    /// Seconds simulating the flakes up to the first frame drawn (the region's fill, the
    /// spin-up, and for a later first frame the flakes' lives before it).
    pub start_seconds: f64,
    /// Seconds simulating flakes from frame to frame after the first.
    pub simulate_seconds: f64,
    /// Seconds drawing and compositing flakes.
    pub draw_seconds: f64,
    /// Seconds writing frames.
    pub write_seconds: f64,
    /// Mean flakes drawn per frame and of those ray-marched.
    pub drawn_mean: f64,
    /// See `drawn_mean`.
    pub marched_mean: f64,
    /// Bytes of the flake textures.
    pub texture_bytes: usize,
    /// Orientation data of the textures.
    pub orientation: &'static str,
    /// The haze beyond `far`: extinction 1/m and visibility m.
    pub haze_sigma_per_m: f32,
    /// See `haze_sigma_per_m`.
    pub visibility_m: f32,
    /// The simulation's figures.
    pub simulation: snowscape_snowfall::AnimationReport,
    /// The preview written, if any.
    pub preview: Option<String>,
    /// The video written, or why not.
    pub video: Option<String>,
}

/// The digits of frame numbers in file names: at least four.
pub fn frame_digits(frame_count: u32) -> usize {
    (frame_count.saturating_sub(1).max(1).ilog10() as usize + 1).max(4)
}

/// The file name of frame `f`.
pub fn frame_name(f: u32, frame_count: u32) -> String {
    format!("snowfall_{f:0w$}.png", w = frame_digits(frame_count))
}

/// The camera at animation time `t`: the scene's, moved along the path if there is one.
fn camera_at(scene: &Scene, anim: &AnimationParams, t: f32) -> Camera {
    let mut c = scene.camera;
    if let Some((position, look_at)) = anim.camera_at(t) {
        c.position = position;
        c.look_at = look_at;
    }
    c
}

/// The snow depth outside the domain for a cover (the renderer's surround depth).
fn outside_depth(scene: &Scene, solid: &SolidGrid, snow: &Grid3<f32>) -> f32 {
    let spec = scene.domain;
    let depths = snowscape_render::surround::column_depths(snow, Some(solid), &spec);
    snowscape_render::surround::median_border_depth(&depths, spec.dims.nx, spec.dims.nz)
}

/// The flakes' region for the scene's camera (or camera path) up to `far`.
pub fn region(scene: &Scene, anim: &AnimationParams) -> snowscape_snowfall::FlakeRegion {
    // Along a path, the camera at every frame's time (a pan's middle views are not any key's).
    let cameras: Vec<Camera> = if anim.camera.is_empty() {
        vec![scene.camera]
    } else {
        (0..anim.frame_count())
            .map(|f| camera_at(scene, anim, f as f32 / anim.fps))
            .chain(anim.camera.iter().map(|k| camera_at(scene, anim, k.time)))
            .collect()
    };
    let b = scene.domain.bounds();
    // The floor: the lowest ground under the region (over a first region floored well below
    // the domain), so no air under the ground is filled with flakes.
    let first = snowscape_snowfall::flake_region(&cameras, anim.far, b.min.y - 50.0, b.max.y);
    let mut floor = f32::INFINITY;
    for i in 0..=8 {
        for k in 0..=8 {
            let p = first.sample_top(i as f32 / 8.0, k as f32 / 8.0);
            floor = floor.min(scene.ground.height_at(p.x, p.z));
        }
    }
    let floor = if floor.is_finite() {
        floor.min(b.min.y)
    } else {
        b.min.y - 1.0
    };
    snowscape_snowfall::flake_region(&cameras, anim.far, floor - 0.05, b.max.y)
}

/// The frames to draw: `--frames` (checked against the animation's frame count), else all.
pub fn frame_range(
    anim: &AnimationParams,
    frames: Option<FrameRange>,
) -> Result<FrameRange, CliError> {
    let n_frames = anim.frame_count();
    let range = frames.unwrap_or(FrameRange {
        first: 0,
        last: n_frames - 1,
    });
    if range.last >= n_frames {
        return Err(CliError::Usage(format!(
            "--frames {}..{}: the animation has {n_frames} frames, 0..{}",
            range.first,
            range.last,
            n_frames - 1
        )));
    }
    Ok(range)
}

/// Peak memory of the stage: the flakes and wind frames, a backdrop render, the frame's
/// buffers and, in a time-lapse, the covers of every checkpoint.
pub fn estimate_memory(scene: &Scene, params: &SnowfallParams) -> snowscape_core::MemoryEstimate {
    let Some(anim) = params.animation.as_ref() else {
        return snowscape_core::MemoryEstimate::new("snowfall animation", 0, "");
    };
    let sim = snowscape_snowfall::animation::estimate_memory(
        &scene.domain,
        params,
        anim,
        region(scene, anim),
    );
    let render = snowscape_render::estimate_memory(scene.domain.dims, &scene.render, &scene.camera);
    let pixels = scene.camera.width as u64 * scene.camera.height as u64;
    // Backdrop (12 B colour, 4 B depth), the composite and its 8-bit copy, the preview.
    let frame = pixels * (16 + 12 + 3) + (1 << 20);
    // The preview's frames are held until the end (at most the image's width).
    let pw = (anim.preview_width.min(scene.camera.width)) as u64;
    let ph = pw * scene.camera.height as u64 / scene.camera.width.max(1) as u64;
    let preview = anim.frame_count() as u64 * pw * ph * 3;
    let covers = if anim.timelapse {
        let k = anim.checkpoints.min(anim.frame_count()) as u64;
        k * 4 * scene.domain.dims.len() as u64
    } else {
        0
    };
    snowscape_core::MemoryEstimate::new(
        "snowfall animation",
        sim.bytes + render.bytes + frame + covers + preview,
        "a lower snowfall.animation.rate or count, a shorter far, fewer checkpoints or a coarser domain.voxel",
    )
}

/// Runs the stage (see the module documentation).
pub fn animate(ctx: &Context) -> Result<Figures, CliError> {
    let (scene, params) = (ctx.scene, ctx.params);
    let stage_err = CliError::stage(Stage::Snowfall);
    let anim = params
        .animation
        .as_ref()
        .ok_or_else(|| CliError::Usage("the scene has no [snowfall.animation] table".into()))?;
    let n_frames = anim.frame_count();
    let range = frame_range(anim, ctx.frames)?;
    let fps = anim.fps;
    let time_of = |f: u32| f as f32 / fps;

    // The flakes' region holds every camera of the path up to `far`.
    let region = region(scene, anim);
    let sim = Snowfall::new(ctx.solid, params, anim, region, ctx.seed).map_err(stage_err)?;

    // What stops a flake, stage by stage of the cover; which cover each frame shows.
    let ground = &scene.ground;
    let mut mask = CoverMask::new(scene.domain, move |x, z| ground.height_at(x, z));
    let cover_of: Box<dyn Fn(u32) -> usize> = match &ctx.covers {
        Covers::Fixed(snow) => {
            mask.push_stage(
                -1.0e9,
                ctx.solid,
                snow,
                outside_depth(scene, ctx.solid, snow),
            )
            .map_err(CliError::stage(Stage::Snowfall))?;
            Box::new(|_| 0)
        }
        Covers::Growing(covers) => {
            let k = covers.len() as u64;
            let n = n_frames as u64;
            // Frame f shows cover ⌊f k / n⌋; cover c is first shown at frame ⌈c n / k⌉.
            for (c, snow) in covers.iter().enumerate() {
                let first = (c as u64 * n).div_ceil(k) as u32;
                let t = if c == 0 {
                    -1.0e9
                } else {
                    time_of(first) - 0.5 / fps
                };
                mask.push_stage(t, ctx.solid, snow, outside_depth(scene, ctx.solid, snow))
                    .map_err(CliError::stage(Stage::Snowfall))?;
            }
            Box::new(move |f| ((f as u64 * k) / n) as usize)
        }
    };

    let compact = anim.orientation == OrientationData::Compact;
    let set = FlakeSet::new(&sim.form(), ctx.seed, compact);
    let light = FlakeLight::new(&scene.render, ctx.sun.direction);
    let first_camera = camera_at(scene, anim, time_of(range.first));
    let view = (first_camera.look_at - first_camera.position).normalize();
    let haze = snowfall_haze(
        &set,
        &light,
        sim.number_density() as f32,
        sim.mean_square_diameter() as f32,
        anim.far,
        view,
    );

    let frames_dir = ctx.out.join("frames");
    std::fs::create_dir_all(&frames_dir).map_err(CliError::write(&frames_dir))?;
    let bar = StageBar::new(Stage::Snowfall);
    let whole = range.first == 0 && range.last == n_frames - 1;
    let mut preview = Preview::new(if whole { anim.preview_width } else { 0 });
    let (mut t_sim, mut t_draw, mut t_write) = (0.0, 0.0, 0.0);
    let (mut drawn, mut marched) = (0u64, 0u64);
    let moving = !anim.camera.is_empty();
    let mut backdrops = Backdrops::new(ctx, moving)?;

    let t0 = Instant::now();
    let mut run = sim.run(range.first, &mask);
    let t_start = t0.elapsed().as_secs_f64();
    for f in range.first..=range.last {
        if let Some(signal) = crate::interrupt::requested() {
            let what = match f.checked_sub(1).filter(|&l| l >= range.first) {
                Some(last) => format!(
                    "the snowfall stopped after frame {last}: frames {}..{last} are complete (--resume draws the stage again; --frames {f}..{} draws the rest)",
                    range.first, range.last
                ),
                None => "the snowfall stopped before its first frame".to_string(),
            };
            return Err(CliError::Interrupted { signal, what });
        }
        if f > range.first {
            let t0 = Instant::now();
            run.advance();
            t_sim += t0.elapsed().as_secs_f64();
        }
        let t = time_of(f);
        let camera = camera_at(scene, anim, t);
        let (bd, shadow) = backdrops.at(ctx, f, cover_of(f), camera)?;
        let t0 = Instant::now();
        let frame = FlakeFrame {
            camera,
            flakes: run.flakes(),
            set: &set,
            light,
            shadow: Some(shadow),
            lens: Lens {
                exposure_time: anim.shutter / fps,
                aperture: anim.aperture,
                focus: anim
                    .focus
                    .unwrap_or_else(|| (camera.look_at - camera.position).length()),
            },
            far: anim.far,
            exposure: scene.render.exposure,
            haze,
            orient: tumble,
        };
        let (img, stats) = frame.composite(bd);
        drawn += stats.drawn as u64;
        marched += stats.marched as u64;
        t_draw += t0.elapsed().as_secs_f64();
        let t0 = Instant::now();
        let rgb8 = snowscape_render::to_srgb8(&img);
        let path = frames_dir.join(frame_name(f, n_frames));
        snowscape_io::image::write_png_rgb8(&path, img.width, img.height, &rgb8)
            .map_err(CliError::write(&path))?;
        preview.push(&rgb8, img.width, img.height);
        t_write += t0.elapsed().as_secs_f64();
        bar.set((f - range.first + 1) as f32 / (range.last - range.first + 1) as f32);
    }
    bar.finish();
    let simulation = run.report();

    let preview_name = preview.write(&ctx.out.join("snowfall_preview.png"), fps)?;
    let video = ctx
        .video
        .then(|| make_video(ctx.out, &frames_dir, n_frames, fps));
    let n = (range.last - range.first + 1) as f64;
    Ok(Figures {
        frames_drawn: range.last - range.first + 1,
        first_frame: range.first,
        last_frame: range.last,
        frame_count: n_frames,
        backdrops: backdrops.rendered,
        backdrop_reused: backdrops.reused,
        backdrop_seconds: backdrops.seconds,
        start_seconds: t_start,
        simulate_seconds: t_sim,
        draw_seconds: t_draw,
        write_seconds: t_write,
        drawn_mean: drawn as f64 / n,
        marched_mean: marched as f64 / n,
        texture_bytes: set.bytes(),
        orientation: if compact { "compact" } else { "full" },
        haze_sigma_per_m: haze.sigma,
        visibility_m: haze.visibility(),
        simulation,
        preview: preview_name,
        video: video.transpose()?,
    })
}

/// The backdrops of the frames: the cover (of its checkpoint) rendered from the frame's
/// camera, once for as long as neither changes; the render stage's picture when it is the
/// same view. The first of a fixed cover and camera is written as the cached backdrop.
struct Backdrops {
    /// The checkpoint and (along a camera path) the frame of `current`.
    key: Option<(usize, Option<u32>)>,
    current: Option<(Backdrop, SunShadow)>,
    moving: bool,
    fixed_view: bool,
    /// Backdrops rendered here, seconds spent, whether the render stage's served.
    rendered: u32,
    seconds: f64,
    reused: bool,
}

impl Backdrops {
    fn new(ctx: &Context, moving: bool) -> Result<Self, CliError> {
        let fixed_view = !moving && matches!(ctx.covers, Covers::Fixed(_));
        let reused = fixed_view && ctx.rendered.is_some();
        let current = if reused { ctx.rendered.clone() } else { None };
        if let Some((bd, _)) = &current {
            write_backdrop(ctx.out, bd)?;
        }
        Ok(Backdrops {
            key: reused.then_some((0, None)),
            current,
            moving,
            fixed_view,
            rendered: 0,
            seconds: 0.0,
            reused,
        })
    }

    /// The backdrop of frame `f`, showing checkpoint `c` from `camera`.
    fn at(
        &mut self,
        ctx: &Context,
        f: u32,
        c: usize,
        camera: Camera,
    ) -> Result<&(Backdrop, SunShadow), CliError> {
        let want = (c, self.moving.then_some(f));
        if self.key != Some(want) || self.current.is_none() {
            let t0 = Instant::now();
            let snow = match &ctx.covers {
                Covers::Fixed(s) => *s,
                Covers::Growing(v) => &v[c],
            };
            let b = backdrop(ctx, snow, camera)?;
            self.rendered += 1;
            if self.rendered == 1 && self.fixed_view {
                write_backdrop(ctx.out, &b.0)?;
            }
            self.current = Some(b);
            self.key = Some(want);
            self.seconds += t0.elapsed().as_secs_f64();
        }
        Ok(self.current.as_ref().expect("set above"))
    }
}

/// The animated preview: each frame scaled to `width` (at most the frame's own) as it is
/// drawn, written as an APNG at the end; width 0 makes none.
struct Preview {
    width: u32,
    size: (u32, u32),
    frames: Vec<Vec<u8>>,
}

impl Preview {
    fn new(width: u32) -> Self {
        Preview {
            width,
            size: (0, 0),
            frames: Vec::new(),
        }
    }

    /// Adds a frame (8-bit sRGB, `w × h`).
    fn push(&mut self, rgb8: &[u8], w: u32, h: u32) {
        if self.width == 0 {
            return;
        }
        let pw = self.width.min(w);
        let ph = ((h as u64 * pw as u64) / w as u64).max(1) as u32;
        self.size = (pw, ph);
        self.frames
            .push(snowscape_io::image::resize_rgb8(rgb8, w, h, pw, ph));
    }

    /// Writes the preview to `path` at `fps`; its name, or `None` when there is none.
    fn write(&self, path: &Path, fps: f32) -> Result<Option<String>, CliError> {
        if self.frames.is_empty() {
            return Ok(None);
        }
        snowscape_io::apng::write_apng(
            path,
            self.size.0,
            self.size.1,
            &self.frames,
            fps,
            0,
            PREVIEW_TOLERANCE,
        )
        .map_err(CliError::stage(Stage::Snowfall))?;
        Ok(Some(path.display().to_string()))
    }
}

/// The cover `snow` rendered as a backdrop from `camera`: picture, depth and sun shadows.
fn backdrop(
    ctx: &Context,
    snow: &Grid3<f32>,
    camera: Camera,
) -> Result<(Backdrop, SunShadow), CliError> {
    let scene = ctx.scene;
    let input = RenderInput {
        snow,
        spec: scene.domain,
        solid: Some(ctx.solid),
        ground: Some(&scene.ground),
        objects: ctx.objects,
        camera,
        sun: ctx.sun,
        params: &scene.render,
        seed: ctx.seed,
        grain: ctx.grain,
    };
    let (out, shadow) = snowscape_render::render_backdrop(&input, &snowscape_core::NoProgress)
        .map_err(CliError::stage(Stage::Snowfall))?;
    Ok((
        Backdrop {
            image: out.image,
            depth: out.depth,
        },
        shadow,
    ))
}

/// Writes the cached backdrop: `snowfall_background.exr` and `snowfall_depth.npy`.
fn write_backdrop(out: &Path, b: &Backdrop) -> Result<(), CliError> {
    let img = &b.image;
    let path = out.join("snowfall_background.exr");
    snowscape_io::image::write_exr_rgb32f(&path, img.width, img.height, &img.rgb)
        .map_err(CliError::write(&path))?;
    let path = out.join("snowfall_depth.npy");
    snowscape_io::npy::write_array_f32(&path, &[img.height as usize, img.width as usize], &b.depth)
        .map_err(CliError::write(&path))
}

/// `snowfall.mp4` from every frame in `frames_dir` with `ffmpeg` (H.264, yuv420p, so players
/// and browsers open it), or the reason there is none.
fn make_video(out: &Path, frames_dir: &Path, n_frames: u32, fps: f32) -> Result<String, CliError> {
    let missing: Vec<u32> = (0..n_frames)
        .filter(|&f| !frames_dir.join(frame_name(f, n_frames)).exists())
        .collect();
    if let Some(&m) = missing.first() {
        return Ok(format!(
            "no video: {} of {n_frames} frames are missing (the first is {})",
            missing.len(),
            frames_dir.join(frame_name(m, n_frames)).display()
        ));
    }
    let ffmpeg = find_on_path("ffmpeg");
    let Some(ffmpeg) = ffmpeg else {
        return Ok("no video: ffmpeg is not on the PATH; the frames are written".into());
    };
    let path = out.join("snowfall.mp4");
    let tmp = snowscape_io::atomic::temp_path(&path);
    let pattern = frames_dir.join(format!("snowfall_%0{}d.png", frame_digits(n_frames)));
    let mut command = std::process::Command::new(&ffmpeg);
    // Its own process group: a Ctrl-C at the terminal asks snowscape to stop, which then
    // stops cleanly after the video, rather than killing the encoder half-way.
    #[cfg(unix)]
    std::os::unix::process::CommandExt::process_group(&mut command, 0);
    let status = command
        .args(["-y", "-loglevel", "error", "-framerate"])
        .arg(format!("{fps}"))
        .arg("-i")
        .arg(&pattern)
        .args([
            // yuv420p needs even sizes: pad an odd width or height by a pixel.
            "-vf",
            "pad=ceil(iw/2)*2:ceil(ih/2)*2",
            "-c:v",
            "libx264",
            "-pix_fmt",
            "yuv420p",
            "-crf",
            "18",
            "-movflags",
            "+faststart",
            "-f",
            "mp4",
        ])
        .arg(&tmp)
        .status();
    match status {
        Ok(s) if s.success() => {
            std::fs::rename(&tmp, &path).map_err(CliError::write(&path))?;
            Ok(path.display().to_string())
        }
        Ok(s) => {
            let _ = std::fs::remove_file(&tmp);
            Ok(format!("no video: {} exited with {s}", ffmpeg.display()))
        }
        Err(e) => Ok(format!("no video: could not run {}: {e}", ffmpeg.display())),
    }
}

/// The first executable called `name` in the PATH.
fn find_on_path(name: &str) -> Option<PathBuf> {
    std::env::var_os("PATH").and_then(|paths| {
        std::env::split_paths(&paths)
            .map(|d| d.join(name))
            .find(|p| p.is_file())
    })
}
