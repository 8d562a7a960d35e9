//! Command-line arguments as clap parses them (the "low" level: flags as typed, validated
//! only for form). `main` turns them into a run.

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// snowscape: snow scenery by simulation (snowfall, snow cover, snowmelt) and its rendering.
#[derive(Debug, Parser)]
#[command(
    name = "snowscape",
    version,
    about,
    long_about = None,
    after_help = "Start with `snowscape demo`, then `snowscape new lantern > my.toml` to write your own scene.\nThe scene format, the files a run writes and every flag: docs/design.md in the source."
)]
pub struct Cli {
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands of docs/design.md section 4.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// The built-in stone-lantern scene, end to end.
    Demo {
        /// Output folder (default out/lantern).
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        run: RunFlags,
    },
    /// List the built-in scenes.
    Scenes,
    /// Print a built-in scene as commented TOML, to start from.
    New {
        /// A built-in scene name (see `snowscape scenes`).
        name: String,
    },
    /// Validate a scene and print what would run.
    Check {
        /// A scene file (.toml) or a built-in scene name.
        scene: String,
        /// preview: coarser voxels and image; final: as written.
        #[arg(long, value_enum, default_value_t = QualityArg::Final)]
        quality: QualityArg,
        /// Memory budget (e.g. 12G); default 75 % of physical memory.
        #[arg(long, value_name = "SIZE")]
        max_memory: Option<String>,
        /// Treat warnings as errors (exit status 2).
        #[arg(long)]
        strict: bool,
    },
    /// Run a scene's stages, writing report.json, solid.npy, snow.npy, the melt's grids, snow_surface.ply, image.png and the snowfall's frames (docs/design.md section 3).
    Run {
        /// A scene file (.toml) or a built-in scene name.
        scene: String,
        /// Output folder (default out/<scene name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Comma list of stages: voxelize, accumulate, melt, render, snowfall (the animation, for scenes with [snowfall.animation]). Default: every stage the scene configures.
        #[arg(long, value_delimiter = ',')]
        stages: Option<Vec<String>>,
        /// A snow grid (.npy, e.g. an earlier run's snow.npy) to start from instead of
        /// accumulating: the stages after accumulate (melt, render) run on it.
        #[arg(long, value_name = "FILE")]
        snow: Option<PathBuf>,
        /// The snowfall animation's frames to draw, A..B inclusive and 0-based as in the file
        /// names (frame N is the same file drawn alone or in any range). Default: all.
        #[arg(long, value_name = "A..B")]
        frames: Option<crate::snowfall::FrameRange>,
        /// Also write snowfall.mp4 from the frames, when ffmpeg is on the PATH.
        #[arg(long)]
        video: bool,
        #[command(flatten)]
        run: RunFlags,
    },
    /// Render a scene with a snow grid from a file.
    Render {
        /// A scene file (.toml) or a built-in scene name (camera, sun, obstacles, [render]).
        scene: String,
        /// The snow grid (.npy, shape (nx, ny, nz) matching the scene's domain).
        #[arg(long)]
        snow: PathBuf,
        /// Output folder (default out/<scene name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// full | polygon | both (default: the scene's [render] mode).
        #[arg(long, value_enum)]
        mode: Option<ModeArg>,
        #[command(flatten)]
        run: RunFlags,
    },
    /// Extract the snow surface of a grid and write it as a mesh.
    Mesh {
        /// The grid (.npy, shape (nx, ny, nz)).
        file: PathBuf,
        /// Output mesh: .ply, .obj or .glb.
        #[arg(long)]
        out: PathBuf,
        /// Passes of the 3×3×3 blur, 1..3.
        #[arg(long, default_value_t = 2)]
        blur: u32,
        /// Iso-level, 0.3..0.7.
        #[arg(long, default_value_t = 0.5)]
        threshold: f32,
        /// Voxel edge in metres (positions are world coordinates).
        #[arg(long, default_value_t = 0.01)]
        voxel: f32,
        /// World position of the grid's min corner, "x,y,z".
        #[arg(long, value_delimiter = ',', num_args = 3, default_values_t = [0.0, 0.0, 0.0])]
        origin: Vec<f32>,
    },
    /// Write a 1/f noise 3-D texture as .npy.
    Noise {
        /// Output file (.npy).
        #[arg(long)]
        out: PathBuf,
        /// Edge length in texels.
        #[arg(long, default_value_t = 128)]
        size: usize,
        /// Spectral exponent: power ∝ 1/f^β.
        #[arg(long, default_value_t = 1.0)]
        beta: f32,
        /// Random seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
}

/// Flags shared by the commands that run stages.
#[derive(Debug, Args, Clone)]
pub struct RunFlags {
    /// preview: coarser voxels and image, for seconds-long iterations; final: as written.
    #[arg(long, value_enum, default_value_t = QualityArg::Final)]
    pub quality: QualityArg,
    /// Random seed (default: the scene's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (default: all cores). Outputs do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Memory budget (e.g. 12G); default 75 % of physical memory.
    #[arg(long, value_name = "SIZE")]
    pub max_memory: Option<String>,
    /// Also write image.exr (linear, 32-bit float), as `render.exr = true` in the scene does.
    #[arg(long)]
    pub exr: bool,
    /// Stop with exit status 2, before the snow falls, on any warning known by then (an
    /// object outside the domain or in the wrong units, a camera that misses the domain).
    #[arg(long)]
    pub strict: bool,
    /// Go on from what an interrupted run of the same scene and settings left in the output
    /// folder (resume.json and checkpoint/); refused, naming the change, if anything changed.
    #[arg(long)]
    pub resume: bool,
    /// Seconds between the accumulation's and the melt's checkpoints (0: at every resumable point).
    #[arg(long, value_name = "SECONDS", default_value_t = 30.0)]
    pub checkpoint_every: f64,
    /// Run even when the estimated time or disk space is above the limits.
    #[arg(long)]
    pub force: bool,
}

/// `--quality`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum QualityArg {
    /// Coarser voxels and a smaller image.
    Preview,
    /// As the scene says.
    Final,
}

/// `--mode`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModeArg {
    /// Equation (26) in full.
    Full,
    /// Surface polygons only.
    Polygon,
    /// Both pictures.
    Both,
}
