//! The `snowscape` command line: parses arguments, loads the scene, runs the pipeline and
//! turns errors into a message a user can act on and an exit status (docs/design.md section 4):
//! 0 done, 2 bad usage or bad scene, 1 anything else. Nothing here panics on user input.

mod args;
mod error;
mod interrupt;
mod limits;
mod pipeline;
mod progress;
mod report;
mod resume;
mod snowfall;

use args::{Cli, Command, ModeArg, QualityArg, RunFlags};
use clap::Parser;
use error::CliError;
use pipeline::{RunOptions, StageSet};
use snowscape_core::{MemoryBudget, Stage};
use snowscape_render::RenderMode;
use snowscape_scene::{Quality, Scene};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
        }
    };
    match run(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            report_error(&e);
            ExitCode::from(e.exit_code())
        }
    }
}

/// Prints an error: a plain first line naming file, line and column where there is one,
/// each cause on a line of its own, then for a scene error miette's report with the
/// offending text underlined.
fn report_error(e: &CliError) {
    let mut err = std::io::stderr().lock();
    let _ = writeln!(err, "error: {e}");
    if let CliError::Scene(scene_err) = e {
        let report = miette::Report::new(scene_err.as_ref().clone());
        let _ = writeln!(err, "{report:?}");
        return;
    }
    let mut cause = std::error::Error::source(e);
    while let Some(c) = cause {
        let _ = writeln!(err, "  caused by: {c}");
        cause = c.source();
    }
}

fn run(command: Command) -> Result<(), CliError> {
    match command {
        Command::Demo { out, run } => {
            let scene = load_scene("lantern", run.quality)?;
            let opts = run_options(&scene, out, None, &run)?;
            finish(pipeline::run(&scene, &opts)?, &opts)
        }
        Command::Scenes => {
            let mut out = std::io::stdout().lock();
            for (name, about) in snowscape_scene::builtins() {
                let _ = writeln!(out, "{name:<10} {about}");
            }
            Ok(())
        }
        Command::New { name } => {
            let text = snowscape_scene::builtin(&name).ok_or_else(|| {
                let names: Vec<&str> = snowscape_scene::builtins()
                    .iter()
                    .map(|(n, _)| *n)
                    .collect();
                CliError::Usage(format!(
                    "no built-in scene named '{name}'; the built-ins are: {}",
                    names.join(", ")
                ))
            })?;
            let _ = std::io::stdout().lock().write_all(text.as_bytes());
            Ok(())
        }
        Command::Check {
            scene,
            quality,
            max_memory,
            strict,
        } => {
            let scene = load_scene(&scene, quality)?;
            let budget = memory_budget(max_memory.as_deref())?;
            let stages = StageSet::configured(&scene);
            let mut warnings = scene.warnings();
            pipeline::check_memory(&scene, &stages, budget)?;
            // Voxelize (no file written) to show what each object fills.
            let solid = snowscape_voxel::voxelize(
                &scene.ground,
                &scene.objects,
                &scene.domain,
                &snowscape_core::NoProgress,
            );
            let voxels = solid.object_voxels(scene.objects.len());
            warnings.extend(scene.voxel_warnings(&voxels));
            let mut out = std::io::stdout().lock();
            let _ = writeln!(out, "{}", scene.describe_with_voxels(&voxels));
            let _ = writeln!(
                out,
                "memory: about {} at peak (budget {})",
                snowscape_core::memory::human_bytes(pipeline::peak_memory(&scene, &stages)),
                snowscape_core::memory::human_bytes(budget.max_bytes)
            );
            let _ = writeln!(
                out,
                "time and disk: {} (a run above {} or {} is refused without --force)",
                limits::estimate(&scene, &stages, scene.render.exr, None).describe(),
                limits::human_seconds(limits::MAX_SECONDS),
                snowscape_core::memory::human_bytes(limits::MAX_BYTES)
            );
            drop(out);
            pipeline::warn(&warnings, strict)
        }
        Command::Run {
            scene,
            out,
            stages,
            snow,
            frames,
            video,
            run,
        } => {
            let scene = load_scene(&scene, run.quality)?;
            let named = stages.is_some();
            let mut stages = match stages {
                Some(list) => StageSet::parse(&list, &scene)?,
                None => StageSet::configured(&scene),
            };
            if snow.is_some() {
                // The file is the snow: accumulate does not run, and naming it is a mistake.
                if named && stages.contains(Stage::Accumulate) {
                    return Err(CliError::Usage(
                        "--snow gives the snow, so --stages must not name accumulate".into(),
                    ));
                }
                stages = stages.without(Stage::Accumulate);
            }
            let mut opts = run_options(&scene, out, None, &run)?;
            opts.stages = stages;
            opts.snow_file = snow;
            opts.frames = frames;
            opts.video = video;
            finish(pipeline::run(&scene, &opts)?, &opts)
        }
        Command::Render {
            scene,
            snow,
            out,
            mode,
            run,
        } => {
            let mut scene = load_scene(&scene, run.quality)?;
            if let Some(m) = mode {
                scene.render.mode = match m {
                    ModeArg::Full => RenderMode::Full,
                    ModeArg::Polygon => RenderMode::Polygon,
                    ModeArg::Both => RenderMode::Both,
                };
            }
            let opts = run_options(&scene, out, Some(snow), &run)?;
            finish(pipeline::run(&scene, &opts)?, &opts)
        }
        Command::Mesh {
            file,
            out,
            blur,
            threshold,
            voxel,
            origin,
        } => pipeline::mesh_command(&file, &out, blur, threshold, voxel, &origin),
        Command::Noise {
            out,
            size,
            beta,
            seed,
        } => pipeline::noise_command(&out, size, beta, seed),
    }
}

fn load_scene(arg: &str, quality: QualityArg) -> Result<Scene, CliError> {
    let scene = snowscape_scene::resolve(arg)?;
    Ok(scene.with_quality(match quality {
        QualityArg::Preview => Quality::Preview,
        QualityArg::Final => Quality::Final,
    }))
}

fn memory_budget(arg: Option<&str>) -> Result<MemoryBudget, CliError> {
    match arg {
        None => Ok(MemoryBudget::default_for_machine()),
        Some(s) => snowscape_core::memory::parse_bytes(s)
            .map(|max_bytes| MemoryBudget { max_bytes })
            .ok_or_else(|| {
                CliError::Usage(format!(
                    "--max-memory: expected a size such as 12G or 512M, found '{s}'"
                ))
            }),
    }
}

fn run_options(
    scene: &Scene,
    out: Option<PathBuf>,
    snow_file: Option<PathBuf>,
    run: &RunFlags,
) -> Result<RunOptions, CliError> {
    if let Some(n) = run.threads {
        if n == 0 {
            return Err(CliError::Usage("--threads: expected at least 1".into()));
        }
        // The global pool can only be built once; a second build (never in this binary) is harmless.
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global();
    }
    if !(run.checkpoint_every.is_finite() && run.checkpoint_every >= 0.0) {
        return Err(CliError::Usage(format!(
            "--checkpoint-every: expected seconds >= 0, found {}",
            run.checkpoint_every
        )));
    }
    let mut stages = StageSet::configured(scene);
    if snow_file.is_some() {
        stages = StageSet::render_only();
    }
    Ok(RunOptions {
        out: out.unwrap_or_else(|| PathBuf::from("out").join(&scene.name)),
        stages,
        seed: run.seed.unwrap_or(scene.seed),
        budget: memory_budget(run.max_memory.as_deref())?,
        exr: run.exr,
        snow_file,
        strict: run.strict,
        frames: None,
        video: false,
        resume: run.resume,
        checkpoint_every: run.checkpoint_every,
        force: run.force,
    })
}

fn finish(summary: pipeline::Summary, opts: &RunOptions) -> Result<(), CliError> {
    let mut out = std::io::stdout().lock();
    for line in summary.lines {
        let _ = writeln!(out, "{line}");
    }
    let _ = writeln!(out, "wrote {}", opts.out.display());
    Ok(())
}
