//! Limits up front (docs/design.md section 4): before any stage runs, the run's time on this
//! machine and the bytes it writes are estimated from rates measured on the reference
//! machine (2 cores; BENCHMARKS.md, sessions 6–9), scaled by the cores here. A run estimated
//! above [`MAX_SECONDS`], or writing more than [`MAX_BYTES`] or 90 % of the free space of its
//! output folder's disk, is refused (exit status 2) with the estimate, the stage it comes
//! from and the setting that lowers it; `--force` runs it anyway. The memory guard
//! (`--max-memory`) is separate and is not lifted by `--force`.

use crate::error::CliError;
use crate::pipeline::{RunOptions, StageSet};
use crate::snowfall::FrameRange;
use snowscape_core::Stage;
use snowscape_core::memory::human_bytes;
use snowscape_scene::Scene;
use std::path::Path;

/// Longest estimated run that goes ahead without `--force`: 3 hours.
pub const MAX_SECONDS: f64 = 3.0 * 3600.0;
/// Most bytes a run writes without `--force`: 50 GB.
pub const MAX_BYTES: u64 = 50_000_000_000;

// Rates on the reference machine (2 cores), each from a measured run:
/// Accumulation, seconds per parcel (lantern preview: 576 000 parcels in 1.6–2.0 s).
const ACCUMULATE_S_PER_PARCEL: f64 = 3.5e-6;
/// Melt, seconds per snow voxel and simulated hour at 600 s steps (lantern-sunny, 1.15 M
/// snow voxels, 3 h in 9–10 s).
const MELT_S_PER_VOXEL_HOUR: f64 = 3.0e-6;
/// Render in full mode, seconds per pixel (lantern, 1280×720 in 1.75–2.0 s; polygon mode
/// costs less, so this is an upper figure).
const RENDER_S_PER_PIXEL: f64 = 2.2e-6;
/// Snowfall frames: seconds per flake in the region and per pixel (hut, 96 frames at
/// 1200×800 with about 400 000 flakes in its region: 0.85 s a frame).
const SNOWFALL_S_PER_FLAKE: f64 = 1.4e-6;
const SNOWFALL_S_PER_PIXEL: f64 = 0.35e-6;

/// One stage's share of a run: its seconds and bytes, and the settings that lower them.
#[derive(Clone, Debug)]
pub struct StageCost {
    /// The stage.
    pub stage: Stage,
    /// Estimated seconds on this machine.
    pub seconds: f64,
    /// Estimated bytes written.
    pub bytes: u64,
    /// The scene key the refusal points at.
    pub key: &'static str,
    /// What lowers it.
    pub lower: &'static str,
}

/// The estimate of a whole run.
#[derive(Clone, Debug)]
pub struct RunCost {
    /// Per stage that runs, in order.
    pub stages: Vec<StageCost>,
}

impl RunCost {
    /// Seconds in all.
    pub fn seconds(&self) -> f64 {
        self.stages.iter().map(|s| s.seconds).sum()
    }

    /// Bytes in all.
    pub fn bytes(&self) -> u64 {
        self.stages.iter().map(|s| s.bytes).sum()
    }

    /// A line such as `about 14 s on this machine (2 cores), about 31.2 MiB written`.
    pub fn describe(&self) -> String {
        format!(
            "about {} on this machine ({} cores), about {} written",
            human_seconds(self.seconds()),
            cores(),
            human_bytes(self.bytes())
        )
    }
}

/// Cores this process may use.
fn cores() -> usize {
    rayon::current_num_threads().max(1)
}

/// `s` as `12 s`, `4.2 min` or `3.1 h`.
pub fn human_seconds(s: f64) -> String {
    if s < 90.0 {
        format!("{s:.0} s")
    } else if s < 5400.0 {
        format!("{:.1} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

/// The estimate of `stages` on `scene` (with image.exr when `exr`, the snowfall's `frames`).
pub fn estimate(
    scene: &Scene,
    stages: &StageSet,
    exr: bool,
    frames: Option<FrameRange>,
) -> RunCost {
    let speed = 2.0 / cores() as f64;
    let d = scene.domain.dims;
    let (voxels, columns) = (d.len() as u64, (d.nx * d.nz) as u64);
    let h = scene.domain.voxel as f64;
    let pixels = scene.camera.width as u64 * scene.camera.height as u64;
    let depth = scene.snowfall.as_ref().map_or(0.5, |s| s.depth as f64);
    // Snow voxels: the open depth over the whole floor (caps and drifts add a little).
    let snow_voxels = ((depth / h).ceil() as u64 + 1) * columns;
    let mut v = vec![StageCost {
        stage: Stage::Voxelize,
        seconds: voxels as f64 * 2e-8 * speed,
        bytes: voxels * 3,
        key: "domain.voxel",
        lower: "a coarser domain.voxel",
    }];
    if let (true, Some(p)) = (stages.contains(Stage::Accumulate), &scene.snowfall) {
        let m = p.parcels_per_voxel.clamp(2, 8) as f64;
        let parcels = (depth / h * m * columns as f64).round();
        let lapse_covers = p
            .animation
            .as_ref()
            .filter(|a| a.timelapse && stages.contains(Stage::Snowfall))
            .map_or(0, |a| a.checkpoints.min(a.frame_count()) as u64);
        v.push(StageCost {
            stage: Stage::Accumulate,
            seconds: parcels * ACCUMULATE_S_PER_PARCEL * speed,
            // snow.npy, snow.vdb, the checkpoint, the time-lapse's covers.
            bytes: voxels * (4 + 2) + snow_voxels * 5 + lapse_covers * voxels * 4,
            key: "domain.voxel",
            lower: "a coarser domain.voxel, a thinner snowfall.depth or fewer snowfall.parcels_per_voxel (or --quality preview)",
        });
    }
    if let (true, Some(m)) = (stages.contains(Stage::Melt), &scene.melt) {
        let hours = m.hours as f64;
        let step_factor = (600.0 / m.step.max(1.0) as f64).sqrt().max(1.0);
        let frames = if m.frame_interval > 0.0 {
            (hours / m.frame_interval as f64).floor() as u64 + 1
        } else {
            0
        };
        v.push(StageCost {
            stage: Stage::Melt,
            seconds: (snow_voxels as f64 * hours * MELT_S_PER_VOXEL_HOUR * step_factor
                + frames as f64 * pixels as f64 * RENDER_S_PER_PIXEL)
                * speed,
            bytes: voxels * 20 + snow_voxels * 10 + frames * pixels * 3,
            key: "melt.hours",
            lower: "fewer melt.hours, a longer melt.step or melt.frame_interval, or a coarser domain.voxel",
        });
    }
    if stages.contains(Stage::Render) {
        let exr = if exr || scene.render.exr { 40 } else { 0 };
        let pictures = if scene.render.mode == snowscape_render::RenderMode::Both {
            2
        } else {
            1
        };
        v.push(StageCost {
            stage: Stage::Render,
            seconds: pixels as f64 * RENDER_S_PER_PIXEL * speed,
            // The pictures, and the snow surface twice (PLY, GLB) at about 4 triangles a column.
            bytes: pixels * (3 * pictures + exr) + columns * 4 * 2 * 40,
            key: "camera.width",
            lower: "a smaller camera.width and camera.height",
        });
    }
    if let (true, Some(p)) = (stages.contains(Stage::Snowfall), &scene.snowfall)
        && let Some(a) = &p.animation
    {
        let range = crate::snowfall::frame_range(a, frames).ok();
        let frames = range.map_or(a.frame_count(), |r| r.last - r.first + 1) as u64;
        let flakes =
            snowscape_snowfall::animation::expected_flakes(p, a, crate::snowfall::region(scene, a));
        let per_frame = flakes * SNOWFALL_S_PER_FLAKE + pixels as f64 * SNOWFALL_S_PER_PIXEL;
        v.push(StageCost {
            stage: Stage::Snowfall,
            seconds: (frames as f64 * per_frame) * speed,
            bytes: frames * pixels * 3 + pixels * 16,
            key: "snowfall.animation.duration",
            lower: "a shorter snowfall.animation.duration, a lower fps, rate or count, or --frames to split the animation into jobs",
        });
    }
    RunCost { stages: v }
}

/// Bytes free for `dir` (its nearest existing ancestor), if the system says.
#[cfg(unix)]
pub fn free_bytes(dir: &Path) -> Option<u64> {
    use std::os::unix::ffi::OsStrExt;
    let mut d = dir;
    while !d.as_os_str().is_empty() && !d.exists() {
        d = d.parent()?;
    }
    let d = if d.as_os_str().is_empty() {
        Path::new(".")
    } else {
        d
    };
    let c = std::ffi::CString::new(d.as_os_str().as_bytes()).ok()?;
    let mut st = std::mem::MaybeUninit::<libc::statvfs>::zeroed();
    // SAFETY: `c` is a NUL-terminated path and `st` a properly sized, writable statvfs that
    // the call fills in; it is read only when the call reports success.
    let ok = unsafe { libc::statvfs(c.as_ptr(), st.as_mut_ptr()) } == 0;
    if !ok {
        return None;
    }
    // SAFETY: statvfs returned 0, so it initialised the struct.
    let st = unsafe { st.assume_init() };
    // The fields are u64 here but narrower on 32-bit systems.
    #[allow(clippy::useless_conversion)]
    Some(u64::from(st.f_bavail).saturating_mul(u64::from(st.f_frsize)))
}

/// Bytes free: unknown on systems without statvfs.
#[cfg(not(unix))]
pub fn free_bytes(_dir: &Path) -> Option<u64> {
    None
}

/// Refuses a run above the limits unless `opts.force`.
pub fn check(scene: &Scene, opts: &RunOptions, cost: &RunCost) -> Result<(), CliError> {
    if opts.force {
        return Ok(());
    }
    let biggest = |f: &dyn Fn(&StageCost) -> f64| {
        cost.stages
            .iter()
            .max_by(|a, b| f(a).total_cmp(&f(b)))
            .cloned()
    };
    let seconds = cost.seconds();
    if seconds > MAX_SECONDS
        && let Some(s) = biggest(&|s| s.seconds)
    {
        return Err(scene
            .error_at(
                s.key,
                format!(
                    "this run would take {} on this machine ({} cores), above the {} limit; most of it is the {} stage ({}). {} lowers it; --force runs it anyway",
                    human_seconds(seconds),
                    cores(),
                    human_seconds(MAX_SECONDS),
                    s.stage,
                    human_seconds(s.seconds),
                    capitalise(s.lower)
                ),
            )
            .into());
    }
    let bytes = cost.bytes();
    // The files already in the folder (an earlier or interrupted run's) are overwritten.
    let free = free_bytes(&opts.out).map(|f| f.saturating_add(existing_bytes(&opts.out)));
    let over_free = free.is_some_and(|f| bytes as f64 > 0.9 * f as f64);
    if (bytes > MAX_BYTES || over_free)
        && let Some(s) = biggest(&|s| s.bytes as f64)
    {
        let limit = match free {
            Some(f) if over_free => format!(
                "more than 90 % of the {} free on {}'s disk",
                human_bytes(f),
                opts.out.display()
            ),
            _ => format!("above the {} limit", human_bytes(MAX_BYTES)),
        };
        return Err(scene
            .error_at(
                s.key,
                format!(
                    "this run would write about {}, {limit}; most of it is the {} stage ({}). {} lowers it; --force runs it anyway",
                    human_bytes(bytes),
                    s.stage,
                    human_bytes(s.bytes),
                    capitalise(s.lower)
                ),
            )
            .into());
    }
    Ok(())
}

/// Bytes of the files in `out` and `out/frames`.
fn existing_bytes(out: &Path) -> u64 {
    [out.to_path_buf(), out.join("frames")]
        .iter()
        .filter_map(|d| std::fs::read_dir(d).ok())
        .flat_map(|e| e.flatten())
        .filter_map(|e| e.metadata().ok())
        .filter(|m| m.is_file())
        .map(|m| m.len())
        .sum()
}

fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_space_is_known_here_and_times_read_well() {
        assert!(free_bytes(Path::new(".")).is_some_and(|b| b > 0));
        assert!(free_bytes(Path::new("no/such/folder/yet")).is_some());
        assert_eq!(human_seconds(12.0), "12 s");
        assert_eq!(human_seconds(600.0), "10.0 min");
        assert_eq!(human_seconds(3.0 * 3600.0), "3.0 h");
    }
}
