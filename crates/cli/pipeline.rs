//! The pipeline, stage after stage (docs/design.md section 1):
//! scene → voxelize → solid grid → accumulate → snow grid → melt → melted snow grid → render
//! → image → snowfall (the flakes drawn over the cover, frame by frame).
//! Each stage's memory is estimated before anything is allocated; each stage's output is
//! written (atomically) as soon as it exists, so a later failure loses nothing earlier.

use crate::error::CliError;
use crate::progress::StageBar;
use crate::report::Report;
use crate::resume::{Manifest, StageRecord, WarningRecord};
use serde_json::json;
use snowscape_core::{
    Grid3, GridSpec, MemoryBudget, MemoryEstimate, SolidGrid, Stage, Vec3, Warning,
};
use snowscape_render::{RenderInput, RenderObject};
use snowscape_scene::Scene;
use std::collections::BTreeMap;
use std::io::Write;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

/// Which stages a run performs, in pipeline order (voxelize always: every other stage
/// stands on it).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StageSet(Vec<Stage>);

impl StageSet {
    /// All the stages the scene configures.
    pub fn configured(scene: &Scene) -> Self {
        Self(scene.stages())
    }

    /// Only rendering (with a snow grid from a file).
    pub fn render_only() -> Self {
        Self(vec![Stage::Voxelize, Stage::Render])
    }

    /// `--stages a,b,c`: each a stage this version can run and the scene configures.
    pub fn parse(list: &[String], scene: &Scene) -> Result<Self, CliError> {
        let mut stages = vec![Stage::Voxelize];
        for name in list.iter().map(|n| n.trim()).filter(|n| !n.is_empty()) {
            let stage: Stage = name
                .parse()
                .map_err(|e| CliError::Usage(format!("--stages: {e}")))?;
            if !stage.is_available() {
                return Err(CliError::Usage(format!(
                    "--stages: the {stage} stage is not available in this version (available: {})",
                    Stage::available_names()
                )));
            }
            if !scene.configures(stage) {
                let table = match stage {
                    Stage::Melt => "melt",
                    Stage::Snowfall => "snowfall.animation",
                    _ => "snowfall",
                };
                return Err(CliError::Usage(format!(
                    "--stages: the scene '{}' has no [{table}] table, so {stage} has nothing to do",
                    scene.name
                )));
            }
            stages.push(stage);
        }
        stages.sort();
        stages.dedup();
        Ok(Self(stages))
    }

    /// The same stages less `stage`.
    pub fn without(mut self, stage: Stage) -> Self {
        self.0.retain(|&s| s != stage);
        self
    }

    /// Whether the run performs `stage`.
    pub fn contains(&self, stage: Stage) -> bool {
        self.0.contains(&stage)
    }
}

/// The cover at a time-lapse's checkpoints, bare ground first and the whole cover last.
type LapseCovers = Vec<Grid3<f32>>;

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
    /// Also write image.exr (`--exr`; `render.exr` in the scene does the same).
    pub exr: bool,
    /// A snow grid to render instead of accumulating one.
    pub snow_file: Option<PathBuf>,
    /// Stop (exit 2) on warnings known before the snow falls.
    pub strict: bool,
    /// The snowfall animation's frames to draw (`--frames`; default all).
    pub frames: Option<crate::snowfall::FrameRange>,
    /// Also make `snowfall.mp4` with ffmpeg (`--video`).
    pub video: bool,
    /// Go on from the checkpoints in `out` (`--resume`).
    pub resume: bool,
    /// Seconds between the accumulation's and the melt's checkpoints (`--checkpoint-every`).
    pub checkpoint_every: f64,
    /// Run past the time and disk limits (`--force`).
    pub force: bool,
}

/// What a run prints when done.
#[derive(Debug, Default)]
pub struct Summary {
    /// One line per stage.
    pub lines: Vec<String>,
}

impl Summary {
    fn stage(&mut self, stage: Stage, seconds: f64, what: String) -> String {
        let line = format!("{:<11} {seconds:>7.2} s  {what}", stage.name());
        self.lines.push(line.clone());
        line
    }
}

/// The memory estimates of the stages that will run.
fn estimates(scene: &Scene, stages: &StageSet) -> Vec<MemoryEstimate> {
    let mut v = vec![snowscape_voxel::estimate_memory(&scene.domain)];
    if let (true, Some(p)) = (stages.contains(Stage::Accumulate), scene.snowfall.as_ref()) {
        v.push(snowscape_snowfall::estimate_memory(&scene.domain, p));
    }
    if stages.contains(Stage::Melt) {
        // Snow voxels: at most the open depth over the whole floor, twice over for caps.
        let d = scene.domain.dims;
        let depth = scene.snowfall.as_ref().map_or(0.5, |s| s.depth);
        let layers = ((depth / scene.domain.voxel).ceil() as u64 * 2).min(d.ny as u64);
        v.push(snowscape_melt::estimate_memory(
            d,
            layers * (d.nx * d.nz) as u64,
        ));
    }
    if stages.contains(Stage::Render) {
        v.push(snowscape_render::estimate_memory(
            scene.domain.dims,
            &scene.render,
            &scene.camera,
        ));
    }
    if let (true, Some(p)) = (stages.contains(Stage::Snowfall), scene.snowfall.as_ref()) {
        v.push(crate::snowfall::estimate_memory(scene, p));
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

/// One run in progress: the scene, its options, and what has been recorded so far.
struct Run<'a> {
    scene: &'a Scene,
    opts: &'a RunOptions,
    report: Report,
    summary: Summary,
    /// The sun the picture is lit by: the scene's, or where a moving sun stands when the
    /// melt ends (if it is still up then).
    render_sun: snowscape_core::Sun,
    /// The melt's grains for the renderer (melt ran, or `--snow` named a melted grid with its
    /// `melt_grain.npy` beside it).
    grain: Option<Grid3<f32>>,
    /// Lines for the summary that belong to no stage's figures.
    notes: Vec<String>,
    /// The render stage's picture with its depth and sun shadows, kept for the snowfall
    /// animation when it draws over the same cover from the same camera.
    backdrop: Option<(
        snowscape_render::flakes::Backdrop,
        snowscape_render::sun_shadow::SunShadow,
    )>,
    /// This run's `resume.json`: the stages completed so far.
    manifest: Manifest,
    /// What the interrupted run had completed (`--resume`): a stage of it is taken from its
    /// files while every stage before it was too.
    previous: Option<Manifest>,
    /// Whether this run goes on from an interrupted one (its in-stage checkpoints count).
    resuming: bool,
    /// Warnings the running stage raised.
    stage_warnings: Vec<WarningRecord>,
    /// When the run started.
    started: SystemTime,
}

/// Temporaries untouched this long, of no process running here, were left by a killed run
/// (checked as a run starts; as it ends, those untouched since it started).
const STALE_TEMP_AGE: Duration = Duration::from_secs(30);

/// What a run's results depend on: the scene's settings ([`Scene::settings`]) and the flags
/// that change what is written.
pub fn run_settings(scene: &Scene, opts: &RunOptions) -> BTreeMap<String, String> {
    let mut s = scene.settings();
    let names: Vec<&str> = Stage::ALL
        .iter()
        .filter(|&&st| opts.stages.contains(st))
        .map(|st| st.name())
        .collect();
    s.insert("run --seed".into(), opts.seed.to_string());
    s.insert("run --stages".into(), names.join(","));
    s.insert("run --exr".into(), opts.exr.to_string());
    s.insert("run --video".into(), opts.video.to_string());
    s.insert(
        "run --frames".into(),
        opts.frames
            .map_or("all".into(), |f| format!("{}..{}", f.first, f.last)),
    );
    // The snow given, by its contents (and a melted grid's grains beside it).
    let hash = |f: &Path| {
        std::fs::read(f)
            .map(|b| format!("fnv1a64:{:016x}", snowscape_core::rng::fnv1a(&b)))
            .unwrap_or_else(|_| "unreadable".into())
    };
    if let Some(f) = &opts.snow_file {
        s.insert("run --snow".into(), hash(f));
        let grain = f.with_file_name("melt_grain.npy");
        if f.file_name().and_then(|n| n.to_str()) == Some("snow_melted.npy") && grain.is_file() {
            s.insert("run --snow melt_grain.npy".into(), hash(&grain));
        }
    }
    s.insert("snowscape version".into(), env!("CARGO_PKG_VERSION").into());
    s
}

/// Prints warnings on stderr; with `strict`, refuses to go on if there are any.
pub fn warn(warnings: &[Warning], strict: bool) -> Result<(), CliError> {
    let mut err = std::io::stderr().lock();
    for w in warnings {
        let _ = writeln!(err, "{w}");
    }
    if strict && !warnings.is_empty() {
        return Err(CliError::Strict(warnings.len()));
    }
    Ok(())
}

/// Runs the stages of `opts` on `scene`, writing every file into `opts.out`; with
/// `opts.resume`, goes on from what an interrupted run there completed.
pub fn run(scene: &Scene, opts: &RunOptions) -> Result<Summary, CliError> {
    crate::interrupt::install();
    let mut run = Run {
        scene,
        opts,
        report: Report::new(scene, opts.seed),
        summary: Summary::default(),
        render_sun: scene.sun,
        grain: None,
        notes: Vec::new(),
        backdrop: None,
        manifest: Manifest::new(run_settings(scene, opts)),
        previous: None,
        resuming: false,
        stage_warnings: Vec::new(),
        started: SystemTime::now(),
    };
    run.warn(scene.warnings())?;
    // The snowfall's flags, before any stage runs.
    let anim = scene.snowfall.as_ref().and_then(|s| s.animation.as_ref());
    match anim.filter(|_| opts.stages.contains(Stage::Snowfall)) {
        Some(a) => {
            crate::snowfall::frame_range(a, opts.frames)?;
        }
        None if opts.frames.is_some() || opts.video => {
            return Err(CliError::Usage(
                "--frames and --video belong to the snowfall stage, which this run does not perform (the scene needs [snowfall.animation], and --stages must name snowfall)".into(),
            ));
        }
        None => {}
    }
    check_memory(scene, &opts.stages, opts.budget)?;
    let cost = crate::limits::estimate(scene, &opts.stages, opts.exr, opts.frames);
    crate::limits::check(scene, opts, &cost)?;
    std::fs::create_dir_all(&opts.out).map_err(CliError::write(&opts.out))?;
    run.start()?;

    let solid = match run.resumed(Stage::Voxelize, |r| r.load_solid()) {
        Some(solid) => solid,
        None => run.voxelize()?,
    };
    run.warn(scene.voxel_warnings(&solid.object_voxels(scene.objects.len())))?;
    // A time-lapse of the snowfall keeps the cover at its checkpoints as it grows.
    let lapse = opts
        .stages
        .contains(Stage::Snowfall)
        .then(|| scene.snowfall.as_ref()?.animation.as_ref())
        .flatten()
        .filter(|a| a.timelapse)
        .map(|a| a.checkpoints.min(a.frame_count()).max(2) as usize);
    let mut covers = None;
    let snow = match &opts.snow_file {
        Some(_) if lapse.is_some() => {
            return Err(CliError::Usage(
                "snowfall.animation.timelapse grows the cover from bare ground: run accumulate with it, without --snow".into(),
            ));
        }
        Some(file) => {
            run.grain = read_melt_grain(file, &scene.domain)?;
            Some(read_snow(file, &scene.domain, &solid)?)
        }
        None if opts.stages.contains(Stage::Accumulate) => {
            let (snow, lapse_covers) = match run.resumed(Stage::Accumulate, |r| r.load_snow(lapse))
            {
                Some(done) => done,
                None => run.accumulate(&solid, lapse)?,
            };
            covers = lapse_covers;
            Some(snow)
        }
        None if lapse.is_some() => {
            return Err(CliError::Usage(
                "snowfall.animation.timelapse grows the cover from bare ground: --stages must name accumulate too".into(),
            ));
        }
        None => None,
    };
    let snow = match snow {
        Some(snow) if opts.stages.contains(Stage::Melt) => {
            match run.resumed(Stage::Melt, |r| r.load_melted()) {
                Some(melted) => Some(melted),
                None => Some(run.melt(&solid, &snow)?),
            }
        }
        Some(snow) => Some(snow),
        None if opts.stages.contains(Stage::Melt) => {
            return Err(CliError::Usage(
                "--stages melt needs snow: run accumulate with it, or give --snow FILE".into(),
            ));
        }
        None => None,
    };
    let snow = snow.unwrap_or_else(|| {
        if opts.stages.contains(Stage::Snowfall) && !opts.stages.contains(Stage::Render) {
            run.notes.push(
                "snowfall: no snow cover given, so the flakes fall on bare ground (give --snow FILE to draw them over a cover)".into(),
            );
        }
        Grid3::new(scene.domain.dims)
    });
    // A snowfall still to draw over the render's own picture needs that picture in memory:
    // the render runs again then (the same bytes), rather than being taken from its files.
    let snowfall_to_draw = opts.stages.contains(Stage::Snowfall)
        && run
            .previous
            .as_ref()
            .is_none_or(|m| m.completed(Stage::Snowfall).is_none());
    if opts.stages.contains(Stage::Render)
        && ((snowfall_to_draw && snowfall_reuses_render(scene, opts))
            || run.resumed(Stage::Render, |r| r.check_rendered()).is_none())
    {
        run.render(&solid, &snow)?;
    }
    if opts.stages.contains(Stage::Snowfall)
        && run.resumed(Stage::Snowfall, |r| r.check_frames()).is_none()
    {
        run.snowfall(&solid, &snow, covers)?;
    }

    let path = opts.out.join("report.json");
    run.report.write(&path).map_err(CliError::write(&path))?;
    run.finish_checkpoints();
    run.summary.lines.append(&mut run.notes);
    Ok(run.summary)
}

impl Run<'_> {
    /// Prints and records warnings; `--strict` stops on those known before the snow falls.
    fn warn(&mut self, warnings: Vec<Warning>) -> Result<(), CliError> {
        let strict = self.opts.strict && warnings.iter().any(|w| w.before_run);
        warn(&warnings, strict)?;
        for w in warnings {
            let json = self.report.warning(&w);
            self.stage_warnings.push(WarningRecord {
                json,
                text: w.to_string(),
            });
        }
        Ok(())
    }

    /// Before the first stage: removes the temporaries of killed runs; with `--resume`, reads
    /// what the interrupted run completed (refusing other settings); otherwise clears it.
    fn start(&mut self) -> Result<(), CliError> {
        let out = &self.opts.out;
        let cutoff = SystemTime::now() - STALE_TEMP_AGE;
        let removed = remove_stale_temps(out, cutoff);
        if !removed.is_empty() {
            self.notes.push(format!(
                "removed {} temporary file(s) that a killed run left in {}",
                removed.len(),
                out.display()
            ));
        }
        let ckpt = crate::resume::checkpoint_dir(out);
        if self.opts.resume {
            match Manifest::read(out)? {
                Some(m) => {
                    let changes = crate::resume::differences(&m.settings, &self.manifest.settings);
                    if !changes.is_empty() {
                        return Err(crate::resume::changed_error(out, &changes));
                    }
                    self.resuming = true;
                    self.previous = Some(m);
                }
                None => self.notes.push(format!(
                    "--resume: {} holds no interrupted run ({} is missing), so this run started from the beginning",
                    out.display(),
                    crate::resume::MANIFEST
                )),
            }
        }
        if !self.resuming {
            // A fresh run: nothing of an earlier one may be taken for its own.
            let _ = std::fs::remove_dir_all(&ckpt);
        }
        self.manifest.write(out)
    }

    /// With `--resume`, `stage`'s result as the interrupted run left it (`load` reads its
    /// files), its figures, summary and warnings replayed; `None` when the stage has to run
    /// (it had not completed, or its files cannot be used: then every later stage runs too).
    fn resumed<T>(
        &mut self,
        stage: Stage,
        load: impl FnOnce(&mut Self) -> Result<T, String>,
    ) -> Option<T> {
        let record = self.previous.as_ref()?.completed(stage)?.clone();
        match load(self) {
            Ok(t) => {
                self.report
                    .stage_recorded(&record.stage, record.figures.clone());
                let mut err = std::io::stderr().lock();
                for w in &record.warnings {
                    let _ = writeln!(err, "{}", w.text);
                    self.report.warning_recorded(w.json.clone());
                }
                drop(err);
                self.summary
                    .lines
                    .push(format!("{}  (from the interrupted run)", record.summary));
                self.manifest.complete(record);
                match self.manifest.write(&self.opts.out) {
                    Ok(()) => Some(t),
                    Err(_) => {
                        self.previous = None;
                        None
                    }
                }
            }
            Err(why) => {
                self.notes.push(format!(
                    "--resume: the {stage} stage runs again ({why}), and every stage after it"
                ));
                self.previous = None;
                None
            }
        }
    }

    /// Records `stage` as complete (its files are written): its figures in the report, its
    /// line in the summary, and the manifest rewritten; then stops if a signal asked to.
    fn complete(
        &mut self,
        stage: Stage,
        seconds: f64,
        figures: impl serde::Serialize,
        what: String,
    ) -> Result<(), CliError> {
        let figures = self.report.stage(stage, seconds, figures);
        let summary = self.summary.stage(stage, seconds, what);
        self.manifest.complete(StageRecord {
            stage: stage.name().to_string(),
            figures,
            summary,
            warnings: std::mem::take(&mut self.stage_warnings),
        });
        self.manifest.write(&self.opts.out)?;
        match crate::interrupt::requested() {
            Some(signal) => Err(self.interrupted(signal, None)),
            None => Ok(()),
        }
    }

    /// The error of a run stopped by `signal`, saying what is complete and how to go on.
    fn interrupted(&self, signal: crate::interrupt::Signal, detail: Option<String>) -> CliError {
        let done: Vec<&str> = self
            .manifest
            .stages
            .iter()
            .map(|r| r.stage.as_str())
            .collect();
        let mut what = if done.is_empty() {
            "no stage is complete".to_string()
        } else {
            format!(
                "complete: {} (their files are in {})",
                done.join(", "),
                self.opts.out.display()
            )
        };
        if let Some(d) = detail {
            what.push_str("; ");
            what.push_str(&d);
        }
        what.push_str(". Run the same command with --resume to go on from there.");
        CliError::Interrupted { signal, what }
    }

    /// The solid grid from `labels.npy` (with `solid.npy` beside it).
    fn load_solid(&mut self) -> Result<SolidGrid, String> {
        let out = &self.opts.out;
        if !out.join("solid.npy").is_file() {
            return Err("solid.npy is missing".into());
        }
        let path = out.join("labels.npy");
        let g = snowscape_io::npy::read_grid_f32(&path).map_err(|e| e.to_string())?;
        let spec = self.scene.domain;
        if g.dims() != spec.dims {
            return Err(format!("{} does not match the grid", path.display()));
        }
        let mut labels = Grid3::<u16>::new(spec.dims);
        for (l, &v) in labels.as_mut_slice().iter_mut().zip(g.as_slice()) {
            if !(v >= 0.0 && v <= u16::MAX as f32 && v.fract() == 0.0) {
                return Err(format!("{} holds a label {v}", path.display()));
            }
            *l = v as u16;
        }
        Ok(SolidGrid { spec, labels })
    }

    /// The snow grid from `snow.npy`, and a time-lapse's covers from `checkpoint/`.
    fn load_snow(
        &mut self,
        lapse: Option<usize>,
    ) -> Result<(Grid3<f32>, Option<LapseCovers>), String> {
        let snow = self.load_grid(&self.opts.out.join("snow.npy"))?;
        if !self.opts.out.join("snow.vdb").is_file() {
            return Err("snow.vdb is missing".into());
        }
        let covers = match lapse {
            None => None,
            Some(k) => {
                let mut v = vec![Grid3::new(self.scene.domain.dims)];
                for i in 0..k.saturating_sub(2) {
                    v.push(self.load_cover(i)?);
                }
                if k > 1 {
                    v.push(snow.clone());
                }
                Some(v)
            }
        };
        Ok((snow, covers))
    }

    /// The melted grid and its grains; the sun the picture is lit by.
    fn load_melted(&mut self) -> Result<Grid3<f32>, String> {
        let out = &self.opts.out;
        let fill = self.load_grid(&out.join("snow_melted.npy"))?;
        for name in [
            "melt_density.npy",
            "melt_water.npy",
            "melt_temperature.npy",
            "snow_melted.vdb",
        ] {
            if !out.join(name).is_file() {
                return Err(format!("{name} is missing"));
            }
        }
        self.grain = Some(self.load_grid(&out.join("melt_grain.npy"))?);
        if let Some(params) = &self.scene.melt {
            self.render_sun = melt_end_sun(self.scene, params).0;
        }
        Ok(fill)
    }

    /// Whether the render stage's files are all there.
    fn check_rendered(&mut self) -> Result<(), String> {
        let out = &self.opts.out;
        let mut names = vec!["image.png", "snow_surface.ply", "scene.glb"];
        if self.scene.render.mode == snowscape_render::RenderMode::Both {
            names.push("image_polygon.png");
        }
        if self.opts.exr || self.scene.render.exr {
            names.push("image.exr");
        }
        match names.iter().find(|n| !out.join(n).is_file()) {
            Some(n) => Err(format!("{n} is missing")),
            None => Ok(()),
        }
    }

    /// Whether the snowfall's frames (and its preview, for the whole animation) are there.
    fn check_frames(&mut self) -> Result<(), String> {
        let anim = self
            .scene
            .snowfall
            .as_ref()
            .and_then(|s| s.animation.as_ref())
            .ok_or("the scene has no animation")?;
        let range =
            crate::snowfall::frame_range(anim, self.opts.frames).map_err(|e| e.to_string())?;
        let n = anim.frame_count();
        let frames = self.opts.out.join("frames");
        if let Some(f) = (range.first..=range.last)
            .find(|&f| !frames.join(crate::snowfall::frame_name(f, n)).is_file())
        {
            return Err(format!("frame {f} is missing"));
        }
        let whole = range.first == 0 && range.last + 1 == n;
        if whole && anim.preview_width > 0 && !self.opts.out.join("snowfall_preview.png").is_file()
        {
            return Err("snowfall_preview.png is missing".into());
        }
        Ok(())
    }

    /// The time-lapse cover `i` as [`write_cover`] kept it.
    fn load_cover(&self, i: usize) -> Result<Grid3<f32>, String> {
        let (counts, fill) = lapse_cover_paths(&self.opts.out, i);
        if !counts.is_file() {
            return self.load_grid(&fill);
        }
        let mut g = self.load_grid(&counts)?;
        let inv = 1.0 / self.parcels_per_voxel() as f32;
        g.as_mut_slice().iter_mut().for_each(|v| *v *= inv);
        Ok(g)
    }

    /// Parcels per voxel of the accumulation (as the stage clamps it).
    fn parcels_per_voxel(&self) -> u8 {
        self.scene
            .snowfall
            .as_ref()
            .map_or(4, |p| p.parcels_per_voxel.clamp(2, 8) as u8)
    }

    /// A grid of the scene's shape from `path`.
    fn load_grid(&self, path: &Path) -> Result<Grid3<f32>, String> {
        let g = snowscape_io::npy::read_grid_f32(path).map_err(|e| e.to_string())?;
        if g.dims() != self.scene.domain.dims {
            return Err(format!("{} does not match the grid", path.display()));
        }
        Ok(g)
    }

    /// After a complete run: the in-stage checkpoints are no longer needed.
    fn finish_checkpoints(&mut self) {
        let _ = std::fs::remove_dir_all(crate::resume::checkpoint_dir(&self.opts.out));
        remove_stale_temps(&self.opts.out, self.started);
    }

    /// Stage *voxelize*: the ground and obstacles into the solid grid (`solid.npy`).
    fn voxelize(&mut self) -> Result<SolidGrid, CliError> {
        let (scene, stage) = (self.scene, Stage::Voxelize);
        self.stage_warnings.clear();
        let t0 = Instant::now();
        let bar = StageBar::new(stage);
        let solid = snowscape_voxel::voxelize(&scene.ground, &scene.objects, &scene.domain, &bar);
        bar.finish();
        self.write_grid("solid.npy", &solid.occupancy())?;
        // The labels (0 air, 1 ground, n + 2 object n) as little-endian uint16.
        self.write_grid("labels.npy", &solid.labels)?;
        let solid_voxels = solid.solid_count();
        let seconds = t0.elapsed().as_secs_f64();
        self.complete(
            stage,
            seconds,
            json!({ "solid_voxels": solid_voxels }),
            format!("{} voxels, {solid_voxels} solid", scene.domain.dims.len()),
        )?;
        Ok(solid)
    }

    /// Stage *accumulate*: snow falls and settles into the snow grid (`snow.npy`); with
    /// `lapse = Some(k)`, also the cover at `k` checkpoints from bare ground to the end (for the
    /// snowfall's time-lapse).
    fn accumulate(
        &mut self,
        solid: &SolidGrid,
        lapse: Option<usize>,
    ) -> Result<(Grid3<f32>, Option<LapseCovers>), CliError> {
        let stage = Stage::Accumulate;
        let params = self
            .scene
            .snowfall
            .as_ref()
            .ok_or_else(|| CliError::Usage("the scene has no [snowfall] table".into()))?;
        self.stage_warnings.clear();
        let t0 = Instant::now();
        let bar = StageBar::new(stage);
        // Checkpoint c of k is the cover after c / (k − 1) of the snow: bare ground first,
        // the whole cover last.
        let fractions: Vec<f64> = match lapse {
            Some(k) if k > 2 => (1..k - 1).map(|c| c as f64 / (k - 1) as f64).collect(),
            _ => Vec::new(),
        };
        let out = self.opts.out.clone();
        let parcels_per_voxel = self.parcels_per_voxel();
        let ckpt_path = crate::resume::checkpoint_dir(&out).join("accumulate.ckpt");
        // An interrupted run's checkpoint, and the time-lapse covers it had handed out.
        let from = if self.resuming {
            self.read_checkpoint(
                &ckpt_path,
                snowscape_snowfall::AccumulateCheckpoint::from_bytes,
            )
        } else {
            None
        };
        let mut snapshots = Vec::new();
        let mut from = from;
        if let Some(cp) = &from {
            let kept: Result<Vec<_>, String> = (0..cp.next_snapshot as usize)
                .map(|i| self.load_cover(i))
                .collect();
            match kept {
                Ok(covers) => snapshots = covers,
                // Without the covers it handed out, the checkpoint cannot be used.
                Err(why) => {
                    self.notes.push(format!(
                        "--resume: a time-lapse cover is not usable ({why}); the accumulation started from bare ground"
                    ));
                    from = None;
                }
            }
        }
        let resumed_at = from.as_ref().map(|cp| (cp.parcels_done(), cp.n_parcels));
        let mut saver = Saver::new(&ckpt_path, self.opts.checkpoint_every);
        let mut hook =
            |pt: &snowscape_snowfall::ResumePoint<'_>| saver.at(|| pt.checkpoint().to_bytes());
        let mut snapshot_error = None;
        let result = snowscape_snowfall::accumulate_resumable(
            solid,
            params,
            self.opts.seed,
            &fractions,
            &bar,
            &mut |i, grid| {
                // Kept for a resumed run; the cover itself goes on to the snowfall.
                if let Err(e) = write_cover(&out, i, &grid, parcels_per_voxel) {
                    snapshot_error.get_or_insert(e);
                }
                snapshots.push(grid);
            },
            snowscape_snowfall::Resumable {
                from,
                hook: &mut hook,
            },
        );
        bar.finish();
        if let Some(e) = saver.failure.take().or(snapshot_error) {
            return Err(e);
        }
        let acc = match result {
            Ok(acc) => acc,
            Err(snowscape_snowfall::SnowfallError::Stopped { done, total }) => {
                let signal = crate::interrupt::requested().unwrap_or(crate::interrupt::Signal::Int);
                let pct = 100.0 * done as f64 / total.max(1) as f64;
                let detail = match saver.saved {
                    true => format!(
                        "accumulate stopped at {pct:.0} % of its {total} parcels, its checkpoint saved in {}",
                        ckpt_path.display()
                    ),
                    false => format!("accumulate stopped at {pct:.0} % of its {total} parcels"),
                };
                return Err(self.interrupted(signal, Some(detail)));
            }
            Err(e @ snowscape_snowfall::SnowfallError::Checkpoint(_)) => {
                return Err(checkpoint_error(&ckpt_path, &e));
            }
            Err(e) => return Err(CliError::stage(stage)(e)),
        };
        self.write_grid("snow.npy", &acc.snow)?;
        self.write_vdb("snow.vdb", &acc.snow)?;
        let seconds = t0.elapsed().as_secs_f64();
        // Nothing before the melt removes snow, so all of `depth` should lie.
        self.warn(acc.report.warnings(params.depth))?;
        if let Some((done, total)) = resumed_at {
            self.notes.push(format!(
                "accumulate: went on from the checkpoint at {done} of {total} parcels"
            ));
        }
        self.complete(
            stage,
            seconds,
            &acc.report,
            format!(
                "{} parcels, {:.3} m³ of snow",
                acc.report.parcels_launched, acc.report.snow_volume_m3
            ),
        )?;
        let _ = std::fs::remove_file(&ckpt_path);
        let covers = lapse.map(|k| {
            let mut v = Vec::with_capacity(k);
            v.push(Grid3::new(self.scene.domain.dims));
            if k > 1 {
                v.append(&mut snapshots);
                v.push(acc.snow.clone());
            }
            v
        });
        Ok((acc.snow, covers))
    }

    /// Stage *snowfall*: the flakes drawn over `snow` (or over the time-lapse's `covers`)
    /// frame by frame (`frames/snowfall_NNNN.png` and the files of [`crate::snowfall`]).
    fn snowfall(
        &mut self,
        solid: &SolidGrid,
        snow: &Grid3<f32>,
        covers: Option<Vec<Grid3<f32>>>,
    ) -> Result<(), CliError> {
        let (scene, stage) = (self.scene, Stage::Snowfall);
        let params = scene
            .snowfall
            .as_ref()
            .ok_or_else(|| CliError::Usage("the scene has no [snowfall] table".into()))?;
        self.stage_warnings.clear();
        let t0 = Instant::now();
        let objects = render_objects(scene);
        let grain = self.grain.as_ref().filter(|_| covers.is_none());
        let ctx = crate::snowfall::Context {
            scene,
            params,
            solid,
            covers: match covers {
                Some(v) => crate::snowfall::Covers::Growing(v),
                None => crate::snowfall::Covers::Fixed(snow),
            },
            grain,
            sun: self.render_sun,
            objects: &objects,
            out: &self.opts.out,
            seed: self.opts.seed,
            frames: self.opts.frames,
            video: self.opts.video,
            rendered: self.backdrop.take(),
        };
        let fig = match crate::snowfall::animate(&ctx) {
            Ok(fig) => fig,
            Err(CliError::Interrupted { signal, what }) => {
                return Err(self.interrupted(signal, Some(what)));
            }
            Err(e) => return Err(e),
        };
        let seconds = t0.elapsed().as_secs_f64();
        let per_frame =
            (fig.start_seconds + fig.simulate_seconds + fig.draw_seconds) / fig.frames_drawn as f64;
        let what = format!(
            "frames {}..{} of {}, {:.0} flakes drawn a frame, {:.3} s a frame for flakes, {}",
            fig.first_frame,
            fig.last_frame,
            fig.frame_count,
            fig.drawn_mean,
            per_frame,
            match (fig.backdrop_reused, fig.backdrops) {
                (true, _) => "over the render's picture".to_string(),
                (false, 1) => "1 backdrop".to_string(),
                (false, n) => format!("{n} backdrops"),
            }
        );
        if let Some(v) = &fig.video {
            self.notes.push(format!("snowfall: {v}"));
        }
        // A signal during the video's encoding: the stage is not complete without it.
        if let (Some(signal), true) = (crate::interrupt::requested(), self.opts.video) {
            return Err(self.interrupted(
                signal,
                Some("the snowfall's frames are drawn, its video was not made".into()),
            ));
        }
        self.complete(stage, seconds, &fig, what)
    }

    /// Stage *melt*: sun, sky, warm objects and conduction melt the cover
    /// (`snow_melted.npy` and the melt state: `melt_density.npy`, `melt_water.npy`,
    /// `melt_temperature.npy`, `melt_grain.npy`).
    fn melt(&mut self, solid: &SolidGrid, snow: &Grid3<f32>) -> Result<Grid3<f32>, CliError> {
        let (scene, stage) = (self.scene, Stage::Melt);
        let params = scene
            .melt
            .as_ref()
            .ok_or_else(|| CliError::Usage("the scene has no [melt] table".into()))?;
        self.stage_warnings.clear();
        let t0 = Instant::now();
        let warm = params
            .heat
            .iter()
            .filter_map(|h| {
                let n = scene.objects.iter().position(|o| o.name == h.object)?;
                Some(snowscape_melt::WarmObject {
                    label: SolidGrid::object_label(n),
                    temperature: h.temperature,
                    emissivity: scene.objects[n].material.emissivity,
                })
            })
            .collect();
        // Emissivity by solid label: 0 air (unused), 1 the ground, n + 2 object n.
        let emissivity = [0.0, scene.ground_material.emissivity]
            .into_iter()
            .chain(scene.objects.iter().map(|o| o.material.emissivity))
            .collect();
        let (render_sun, sun) = melt_end_sun(scene, params);
        self.render_sun = render_sun;
        // The snow as the accumulation made it: Anderson's fresh density at the ground's
        // virtual temperature, and no warmer than 0 °C.
        let t_ground = scene
            .snowfall
            .as_ref()
            .map_or(-1.0, |s| s.ground_temperature);
        let grain = snowscape_texture::GrainParams::for_type(scene.render.snow_type);
        let input = snowscape_melt::MeltInput {
            snow,
            solid,
            params,
            sun,
            irradiance: scene.sun.irradiance,
            snow_density: snowscape_snowfall::density::fresh_density(t_ground),
            snow_temperature: params.snow_temperature.unwrap_or(t_ground.min(0.0)),
            grain_size: if scene.render.grain_size > 0.0 {
                scene.render.grain_size
            } else {
                grain.grain_size_mm * 1e-3
            },
            warm,
            emissivity,
            forcing: snowscape_melt::Forcing::Weather,
        };
        let bar = StageBar::new(stage);
        let ckpt_path = crate::resume::checkpoint_dir(&self.opts.out).join("melt.ckpt");
        let from = if self.resuming {
            self.read_checkpoint(&ckpt_path, snowscape_melt::MeltCheckpoint::from_bytes)
        } else {
            None
        };
        let resumed_at = from.as_ref().map(|cp| (cp.step, cp.steps));
        let mut lapse = TimeLapse::new(self, solid, sun, params.frame_interval > 0.0)?;
        // The time-lapse frames the interrupted run wrote keep their numbers.
        lapse.count = from.as_ref().map_or(0, |cp| cp.frames as u32);
        let mut saver = Saver::new(&ckpt_path, self.opts.checkpoint_every);
        let melted = snowscape_melt::melt_resumable(
            &input,
            &bar,
            &mut |t, state| lapse.frame(t, &state),
            snowscape_melt::MeltResume {
                from,
                hook: &mut |pt| saver.at(|| pt.checkpoint().to_bytes()),
            },
        );
        bar.finish();
        if let Some(e) = saver.failure.take() {
            return Err(e);
        }
        let melted = match melted {
            Ok(m) => m,
            Err(snowscape_melt::MeltError::Stopped { done, steps }) => {
                let signal = crate::interrupt::requested().unwrap_or(crate::interrupt::Signal::Int);
                let kept = if saver.saved {
                    format!(", its checkpoint saved in {}", ckpt_path.display())
                } else {
                    String::new()
                };
                return Err(self.interrupted(
                    signal,
                    Some(format!(
                        "the melt stopped after {done} of its {steps} steps{kept}"
                    )),
                ));
            }
            Err(e @ snowscape_melt::MeltError::Checkpoint(_)) => {
                return Err(checkpoint_error(&ckpt_path, &e));
            }
            Err(e) => return Err(CliError::stage(stage)(e)),
        };
        lapse.finish()?;
        if let Some((step, steps)) = resumed_at {
            self.notes.push(format!(
                "melt: went on from the checkpoint after step {step} of {steps}"
            ));
        }
        let s = &melted.state;
        self.write_grid("snow_melted.npy", &s.fill)?;
        self.write_grid("melt_density.npy", &s.density)?;
        self.write_grid("melt_water.npy", &s.water)?;
        self.write_grid("melt_temperature.npy", &s.temperature)?;
        self.write_grid("melt_grain.npy", &s.grain)?;
        // The volume for other tools, as the melt left it.
        self.write_vdb("snow_melted.vdb", &s.fill)?;
        let seconds = t0.elapsed().as_secs_f64();
        let r = &melted.report;
        self.complete(
            stage,
            seconds,
            r,
            format!(
                "{} h, {:.2} kg of ice melted, snow {:.4} → {:.4} m³",
                r.hours, r.meltwater_kg, r.snow_volume_before_m3, r.snow_volume_after_m3
            ),
        )?;
        let _ = std::fs::remove_file(&ckpt_path);
        self.grain = Some(melted.state.grain);
        Ok(melted.state.fill)
    }

    /// Stage *render*: the snow cover with the obstacles and ground (`image.png`, the
    /// surface as `snow_surface.ply`, `image_polygon.png` in mode both, `image.exr` on request).
    fn render(&mut self, solid: &SolidGrid, snow: &Grid3<f32>) -> Result<(), CliError> {
        let (scene, stage) = (self.scene, Stage::Render);
        self.stage_warnings.clear();
        let t0 = Instant::now();
        let objects = render_objects(scene);
        let grain = self.grain.clone();
        let input = RenderInput {
            snow,
            spec: scene.domain,
            solid: Some(solid),
            ground: Some(&scene.ground),
            objects: &objects,
            camera: scene.camera,
            sun: self.render_sun,
            params: &scene.render,
            seed: self.opts.seed,
            grain: grain.as_ref(),
        };
        let bar = StageBar::new(stage);
        let keep = snowfall_reuses_render(scene, self.opts);
        let rendered = if keep {
            let (r, shadow) =
                snowscape_render::render_backdrop(&input, &bar).map_err(CliError::stage(stage))?;
            self.backdrop = Some((
                snowscape_render::flakes::Backdrop {
                    image: r.image.clone(),
                    depth: r.depth.clone(),
                },
                shadow,
            ));
            r
        } else {
            snowscape_render::render(&input, &bar).map_err(CliError::stage(stage))?
        };
        bar.finish();
        let out = &self.opts.out;
        let path = out.join("snow_surface.ply");
        snowscape_io::mesh_out::write_ply(&path, &rendered.snow_mesh)
            .map_err(CliError::write(&path))?;
        write_scene_glb(&out.join("scene.glb"), scene, &rendered.snow_mesh, &objects)?;
        write_image(&out.join("image.png"), &rendered.image)?;
        if let Some(poly) = &rendered.polygon_image {
            write_image(&out.join("image_polygon.png"), poly)?;
        }
        if self.opts.exr || scene.render.exr {
            let path = out.join("image.exr");
            // The beauty with the passes a compositor puts it over footage with.
            let img = &rendered.image;
            let p = &rendered.passes;
            snowscape_io::image::write_exr_layers(
                &path,
                img.width,
                img.height,
                &img.rgb,
                &snowscape_io::image::ExrPasses {
                    z: &p.z,
                    coverage: &p.coverage,
                    snow: &p.snow,
                    normal: &p.normal,
                    object_id: &p.object_id,
                },
            )
            .map_err(CliError::write(&path))?;
        }
        let seconds = t0.elapsed().as_secs_f64();
        let st = &rendered.stats;
        self.complete(
            stage,
            seconds,
            st,
            format!(
                "{}×{}, {} triangles, mode {}",
                st.width, st.height, st.triangles, st.mode
            ),
        )
    }

    /// A stage's checkpoint at `path` of the interrupted run, read by `parse`, if there is a
    /// usable one (a damaged one is noted, and the stage starts from its beginning).
    fn read_checkpoint<T, E: std::fmt::Display>(
        &mut self,
        path: &Path,
        parse: impl FnOnce(&[u8]) -> Result<T, E>,
    ) -> Option<T> {
        let bytes = std::fs::read(path).ok()?;
        match parse(&bytes) {
            Ok(cp) => Some(cp),
            Err(e) => {
                self.notes.push(format!(
                    "--resume: {} is not usable ({e}); its stage started from the beginning",
                    path.display()
                ));
                None
            }
        }
    }

    /// Writes `grid` as the OpenVDB file `name`: one float fog volume `density` in world
    /// units (the name Blender's volume shader reads).
    fn write_vdb(&self, name: &str, grid: &Grid3<f32>) -> Result<(), CliError> {
        let path = self.opts.out.join(name);
        let spec = self.scene.domain;
        let grids = [snowscape_io::vdb::VdbGrid::fog("density", grid, &spec)];
        snowscape_io::vdb::write_vdb(&path, &grids).map_err(CliError::write(&path))
    }

    /// Writes a grid of the run as `.npy` in the output folder.
    fn write_grid<T: snowscape_io::npy::NpyElement>(
        &self,
        name: &str,
        grid: &Grid3<T>,
    ) -> Result<(), CliError> {
        let path = self.opts.out.join(name);
        snowscape_io::npy::write_grid(&path, grid).map_err(CliError::write(&path))
    }
}

/// Saves a stage's checkpoints at its resumable points: every `every` seconds, and when a
/// signal asks the run to stop (then it stops the stage).
struct Saver<'p> {
    path: &'p Path,
    every: f64,
    last: Instant,
    /// Whether a checkpoint was saved.
    saved: bool,
    /// The write that failed (the stage is stopped then).
    failure: Option<CliError>,
}

impl<'p> Saver<'p> {
    fn new(path: &'p Path, every: f64) -> Self {
        Self {
            path,
            every,
            last: Instant::now(),
            saved: false,
            failure: None,
        }
    }

    /// At a resumable point: saves `bytes()` when it is time or a signal came; stops the
    /// stage on a signal or a failed write.
    fn at(&mut self, bytes: impl FnOnce() -> Vec<u8>) -> ControlFlow<()> {
        let stop = crate::interrupt::requested().is_some();
        if stop || self.last.elapsed().as_secs_f64() >= self.every {
            if let Err(e) = snowscape_io::atomic::write_bytes_atomic(self.path, &bytes()) {
                self.failure = Some(CliError::write(self.path)(e));
                return ControlFlow::Break(());
            }
            self.last = Instant::now();
            self.saved = true;
        }
        if stop {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}

/// The refusal of a checkpoint that reads but belongs to another run.
fn checkpoint_error(path: &Path, e: &dyn std::fmt::Display) -> CliError {
    CliError::input(format!(
        "--resume: {}: {e}; remove it to run its stage from the beginning, or run without --resume",
        path.display()
    ))
}

/// Removes killed runs' temporaries untouched since `before` in `out`, `out/frames` and
/// `out/checkpoint` (an unreadable folder is left as it is).
fn remove_stale_temps(out: &Path, before: SystemTime) -> Vec<PathBuf> {
    [
        out.to_path_buf(),
        out.join("frames"),
        crate::resume::checkpoint_dir(out),
    ]
    .iter()
    .flat_map(|d| snowscape_io::atomic::remove_stale_temps(d, 0, before).unwrap_or_default())
    .collect()
}

/// Whether the snowfall animation draws over the render stage's own picture (one cover, a
/// fixed camera), so the render hands it over in memory.
fn snowfall_reuses_render(scene: &Scene, opts: &RunOptions) -> bool {
    opts.stages.contains(Stage::Snowfall)
        && scene
            .snowfall
            .as_ref()
            .and_then(|s| s.animation.as_ref())
            .is_some_and(|a| !a.timelapse && a.camera.is_empty())
}

/// The files of time-lapse cover `i` (after the bare ground) as kept for a resumed run:
/// parcel counts (`uint8`), or the fill (`float32`) when counts would not give it back.
fn lapse_cover_paths(out: &Path, i: usize) -> (PathBuf, PathBuf) {
    let dir = crate::resume::checkpoint_dir(out);
    (
        dir.join(format!("lapse_cover_{i:03}.counts.npy")),
        dir.join(format!("lapse_cover_{i:03}.npy")),
    )
}

/// Keeps time-lapse cover `i` for a resumed run: as `uint8` parcel counts of `1 / m` voxel
/// (a quarter of the bytes) when every fill comes back from its count bit for bit, as the
/// accumulation makes them; as the `float32` fill otherwise.
fn write_cover(out: &Path, i: usize, grid: &Grid3<f32>, m: u8) -> Result<(), CliError> {
    let (counts_path, fill_path) = lapse_cover_paths(out, i);
    let inv = 1.0 / m as f32;
    let counts: Option<Vec<u8>> = grid
        .as_slice()
        .iter()
        .map(|&v| {
            let c = (v * m as f32).round();
            ((0.0..=255.0).contains(&c) && (c as u8) as f32 * inv == v).then_some(c as u8)
        })
        .collect();
    match counts.and_then(|c| Grid3::from_vec(grid.dims(), c)) {
        Some(c) => {
            snowscape_io::npy::write_grid(&counts_path, &c).map_err(CliError::write(&counts_path))
        }
        None => {
            snowscape_io::npy::write_grid(&fill_path, grid).map_err(CliError::write(&fill_path))
        }
    }
}

/// The sun the picture is lit by after the melt (where the moving sun stands at its end,
/// if it is still up then), and the sun's path through the melt.
fn melt_end_sun(
    scene: &Scene,
    params: &snowscape_params::MeltParams,
) -> (snowscape_core::Sun, snowscape_melt::SunPath) {
    let sun = match scene.sun_place {
        Some(p) => snowscape_melt::SunPath::Clock {
            latitude: p.latitude,
            longitude: p.longitude,
            start: p.time,
        },
        None => snowscape_melt::SunPath::Fixed(scene.sun.direction),
    };
    let mut render_sun = scene.sun;
    let (sun_end, elevation_end) = sun.at(params.hours as f64 * 3600.0);
    if elevation_end > 0.0 {
        render_sun.direction = sun_end;
    }
    (render_sun, sun)
}

/// The melt's time-lapse: each frame of the melt state rendered as `frames/melt_NNNN.png`
/// under the sun of its moment (the start's sun while the moving sun is down).
struct TimeLapse<'a> {
    scene: &'a Scene,
    solid: &'a SolidGrid,
    sun: snowscape_melt::SunPath,
    dir: PathBuf,
    seed: u64,
    objects: Vec<RenderObject>,
    count: u32,
    error: Option<CliError>,
}

impl<'a> TimeLapse<'a> {
    fn new(
        run: &Run<'a>,
        solid: &'a SolidGrid,
        sun: snowscape_melt::SunPath,
        on: bool,
    ) -> Result<Self, CliError> {
        let dir = run.opts.out.join("frames");
        if on {
            std::fs::create_dir_all(&dir).map_err(CliError::write(&dir))?;
        }
        Ok(Self {
            scene: run.scene,
            solid,
            sun,
            dir,
            seed: run.opts.seed,
            objects: if on {
                render_objects(run.scene)
            } else {
                Vec::new()
            },
            count: 0,
            error: None,
        })
    }

    /// Renders the melt state `state` of `t` seconds into the melt as the next frame.
    fn frame(&mut self, t: f64, state: &snowscape_melt::MeltState) {
        if self.error.is_some() {
            return;
        }
        let scene = self.scene;
        let mut sun = scene.sun;
        let (direction, elevation) = self.sun.at(t);
        if elevation > 0.0 {
            sun.direction = direction;
        }
        let input = RenderInput {
            snow: &state.fill,
            spec: scene.domain,
            solid: Some(self.solid),
            ground: Some(&scene.ground),
            objects: &self.objects,
            camera: scene.camera,
            sun,
            params: &scene.render,
            seed: self.seed,
            grain: Some(&state.grain),
        };
        let result = snowscape_render::render(&input, &snowscape_core::NoProgress)
            .map_err(CliError::stage(Stage::Melt))
            .and_then(|r| {
                write_image(
                    &self.dir.join(format!("melt_{:04}.png", self.count)),
                    &r.image,
                )
            });
        match result {
            Ok(()) => self.count += 1,
            Err(e) => self.error = Some(e),
        }
    }

    /// The first error of a frame, if any.
    fn finish(self) -> Result<(), CliError> {
        self.error.map_or(Ok(()), Err)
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

/// `scene.glb`: the snow surface (`snow`), every obstacle under its name and the ground
/// (`ground`) as separate meshes with their materials, metres, +y up.
fn write_scene_glb(
    path: &Path,
    scene: &Scene,
    snow: &snowscape_core::TriMesh,
    objects: &[RenderObject],
) -> Result<(), CliError> {
    use snowscape_io::scene_glb::{GlbMaterial, GlbNode};
    let material = |m: &snowscape_core::Material| GlbMaterial {
        name: m.name.clone(),
        base_color: m.albedo,
        roughness: m.roughness,
        metallic: if m.name == "metal" { 1.0 } else { 0.0 },
    };
    let snow_material = snowscape_core::Material::preset("snow").map(|m| GlbMaterial {
        name: "snow".into(),
        ..material(&m)
    });
    let mut nodes = Vec::with_capacity(objects.len() + 1);
    if let Some(m) = snow_material {
        nodes.push(GlbNode {
            name: "snow",
            mesh: snow,
            material: m,
        });
    }
    // render_objects lists the scene's objects in order, then the ground if it has any.
    for (i, o) in objects.iter().enumerate() {
        let name = scene.objects.get(i).map_or("ground", |ob| ob.name.as_str());
        nodes.push(GlbNode {
            name,
            mesh: &o.mesh,
            material: material(&o.material),
        });
    }
    snowscape_io::scene_glb::write_scene_glb(path, &nodes).map_err(CliError::write(path))
}

fn write_image(path: &Path, img: &snowscape_render::LinearImage) -> Result<(), CliError> {
    let rgb8 = snowscape_render::to_srgb8(img);
    snowscape_io::image::write_png_rgb8(path, img.width, img.height, &rgb8)
        .map_err(CliError::write(path))
}

/// The melt's grains beside a melted grid given with `--snow` (`snow_melted.npy` with its
/// `melt_grain.npy`), so the render shows the melted snow's state; `None` for other files.
fn read_melt_grain(file: &Path, spec: &GridSpec) -> Result<Option<Grid3<f32>>, CliError> {
    if file.file_name().and_then(|n| n.to_str()) != Some("snow_melted.npy") {
        return Ok(None);
    }
    let path = file.with_file_name("melt_grain.npy");
    if !path.exists() {
        return Ok(None);
    }
    let g = snowscape_io::npy::read_grid_f32(&path).map_err(CliError::unreadable(&path))?;
    if g.dims() != spec.dims {
        return Err(CliError::Usage(format!(
            "{}: shape {:?} does not match the scene's grid {:?}",
            path.display(),
            g.dims().as_array(),
            spec.dims.as_array()
        )));
    }
    Ok(Some(g))
}

/// Reads a snow grid for `render --snow`: shape must match the scene's domain; values are
/// clamped to 0..1 and snow inside solids is removed.
fn read_snow(file: &Path, spec: &GridSpec, solid: &SolidGrid) -> Result<Grid3<f32>, CliError> {
    let mut g = snowscape_io::npy::read_grid_f32(file).map_err(CliError::unreadable(file))?;
    if g.dims() != spec.dims {
        return Err(CliError::input(format!(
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
    let grid = snowscape_io::npy::read_grid_f32(file).map_err(CliError::unreadable(file))?;
    let spec = GridSpec {
        origin,
        voxel,
        dims: grid.dims(),
    };
    let mesh = snowscape_surface::extract_surface(&grid, &spec, blur, threshold)
        .map_err(CliError::unreadable(file))?;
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
    let tex = snowscape_texture::NoiseTexture::generate(size, beta, seed)?;
    snowscape_io::npy::write_grid(out, &tex.into_grid()).map_err(CliError::write(out))?;
    println!("wrote {} ({size}³, β = {beta})", out.display());
    Ok(())
}
