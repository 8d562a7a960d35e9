//! Snow accumulation: parcels released over the domain fall through the wind and settle.
//!
//! **Amount.** Each parcel is 1/m of a voxel of fresh snow (m = `parcels_per_voxel`). So
//! that open level ground gets `depth` metres, the parcels carry depth × (top area of the
//! domain): N = round(depth / h · m · nx · nz). They are released in rounds of one parcel per
//! top column (a scrambled order each round, a random point inside the column), so the
//! snowfall is even.
//!
//! **Sides.** The domain tiles the plane, as the snow surround beyond it does: a flake that
//! leaves through a side comes in through the opposite one, at the same height above the
//! ground there; settling sees the columns across a side; obstacle wakes go on from the
//! upwind side (`tiling`, `wind`). So the wind carries as much snow in as out on every side,
//! and open ground gets the same depth up to the domain's edges whatever the wind.
//!
//! **Parallel and deterministic.** Parcels go in batches, pipelined: while batch n − 1
//! settles on one thread (one parcel after another, in index order), the flights of batch n
//! are traced in parallel against the grid as it was after batch n − 2 (parcel p's randomness
//! is `rng::stream(seed, "accumulate", p)`). A parcel whose recorded path crossed a voxel
//! that has received snow since, or used a clearance that such snow invalidated, is traced
//! again at its turn against the live grid. So a parcel flies through the grid as it is when
//! it settles, and the grid depends only on the seed, never on the thread count. (One
//! approximation: a flight that ended on partly filled snow which filled meanwhile settles
//! on top of it rather than being traced again.)
//!
//! **Resumable.** Every [`RESUMABLE_EVERY`] batches the pipeline drains: the batch before
//! settles alone, and the next is traced against the grid it left. There the whole state is
//! the live grid and its accounts, an [`AccumulateCheckpoint`] the caller may save; a run
//! resumed from it goes on exactly as the uninterrupted one (every run drains at the same
//! batches). The caller may also stop the accumulation there ([`Resumable::hook`]).
//!
//! **Mass.** Every parcel is either settled (counted in the grid) or escaped (fell out of the
//! bottom where there is no ground, or never came down): launched = settled + escaped, exactly.

use crate::checkpoint::{AccumulateCheckpoint, RESUMABLE_EVERY};
use crate::density::SnowRules;
use crate::drift::{DriftReport, Drifter, Moved};
use crate::error::SnowfallError;
use crate::habit::FlakeType;
use crate::report::AccumulateReport;
use crate::snow::{Settled, SnowState, VoxelRules};
use crate::tiling::Tiling;
use crate::transport::{ClearMap, Exit, FAR, Landing, Occupancy, Release, Tracer};
use crate::wind::VortexField;
use crate::wind_grid::{WindGrid, WindGridOptions};
use glam::Vec3;
use rand::RngExt;
use rayon::prelude::*;
use snowscape_core::{Checker, Dims, Grid3, GridSpec, MemoryEstimate, Progress, SolidGrid, rng};
use snowscape_params::SnowfallParams;
use std::ops::ControlFlow;

/// The result of accumulation: the snow grid and its figures.
#[derive(Clone, Debug)]
pub struct Accumulation {
    /// Fill fraction 0..1 per voxel, same dims as the solid grid.
    pub snow: Grid3<f32>,
    /// Figures for `report.json` (`stages.accumulate`).
    pub report: AccumulateReport,
}

/// Where the snow comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Source {
    /// Snowfall over the whole domain top (the normal case), `depth` metres of it.
    Sky,
    /// A pour: `parcels` parcels released just above `(x, z)` at height `y` (world metres),
    /// with the weather's flakes and wind; `depth` is ignored.
    Point {
        /// Release point, metres.
        at: Vec3,
        /// Number of parcels.
        parcels: u64,
    },
}

/// One work item's flights: first parcel, (landing, path start, path end) per parcel, paths.
type Flights = (u64, Vec<(Landing, u32, u32)>, Vec<u32>);

/// Parcels traced in parallel per batch.
const BATCH: usize = 8192;
/// Parcels per parallel work item.
const CHUNK: usize = 256;
/// Parcels released per period of the wind.
const SWEEP: u64 = 4099;

/// Accumulates the snowfall of `params` on `solid` (a snowfall over the domain top).
pub fn accumulate(
    solid: &SolidGrid,
    params: &SnowfallParams,
    seed: u64,
    progress: &dyn Progress,
) -> Result<Accumulation, SnowfallError> {
    accumulate_from(solid, params, seed, Source::Sky, progress)
}

/// [`accumulate`], handing `snapshot(i, cover)` the cover as it stands once a fraction
/// `fractions[i]` (increasing, in 0..1) of the parcels has settled: the stages of a growing
/// cover for the snowfall's time-lapse. A snapshot is taken at the end of the first batch
/// (8192 parcels) that reaches its fraction, so the covers and the final grid are the same
/// whatever the fractions (and the thread count); fractions closer than a batch share one.
pub fn accumulate_with_snapshots(
    solid: &SolidGrid,
    params: &SnowfallParams,
    seed: u64,
    fractions: &[f64],
    progress: &dyn Progress,
    snapshot: &mut (dyn FnMut(usize, Grid3<f32>) + Send),
) -> Result<Accumulation, SnowfallError> {
    accumulate_inner(
        solid,
        params,
        seed,
        Source::Sky,
        progress,
        fractions,
        snapshot,
        Resumable {
            from: None,
            hook: &mut |_| ControlFlow::Continue(()),
        },
    )
}

/// A resumable accumulation's start and its say at each resumable point.
pub struct Resumable<'a> {
    /// Go on from this checkpoint (of the same solid grid, weather and seed) rather than
    /// from bare ground.
    pub from: Option<AccumulateCheckpoint>,
    /// Called at every resumable point after the start (every [`RESUMABLE_EVERY`] batches):
    /// it may save [`ResumePoint::checkpoint`], and `ControlFlow::Break` stops the
    /// accumulation there with [`SnowfallError::Stopped`].
    pub hook: &'a mut dyn FnMut(&ResumePoint<'_>) -> ControlFlow<()>,
}

/// A point where the accumulation can be saved and stopped.
pub struct ResumePoint<'a> {
    settler: &'a Settler<'a>,
    batch: u64,
    n_parcels: u64,
    m: u8,
    next_snapshot: usize,
}

impl ResumePoint<'_> {
    /// Parcels settled or escaped so far.
    pub fn parcels_done(&self) -> u64 {
        self.settler.settled + self.settler.escaped
    }

    /// Parcels of the whole accumulation.
    pub fn parcels(&self) -> u64 {
        self.n_parcels
    }

    /// The state here, to save and resume from.
    pub fn checkpoint(&self) -> AccumulateCheckpoint {
        let st = &self.settler;
        let d = st.state.dims;
        AccumulateCheckpoint {
            batch: self.batch,
            n_parcels: self.n_parcels,
            dims: [d.nx as u64, d.ny as u64, d.nz as u64],
            m: self.m,
            next_snapshot: self.next_snapshot as u64,
            count: st.state.count.clone(),
            over: st.state.over.clone(),
            col_top: st.state.col_top.clone(),
            stamps: st.stamps.clone(),
            forced: st.state.forced,
            settled: st.settled,
            escaped: st.escaped,
            escaped_bottom: st.escaped_bottom,
            escaped_top: st.escaped_top,
            retraced: st.retraced,
        }
    }
}

/// [`accumulate_with_snapshots`], resumable: from `resume.from` if given, asking
/// `resume.hook` at every resumable point whether to go on. The grid, report and snapshots
/// are the same as an uninterrupted run's, bit for bit (snapshots before the checkpoint were
/// handed out by the run that saved it).
pub fn accumulate_resumable(
    solid: &SolidGrid,
    params: &SnowfallParams,
    seed: u64,
    fractions: &[f64],
    progress: &dyn Progress,
    snapshot: &mut (dyn FnMut(usize, Grid3<f32>) + Send),
    resume: Resumable<'_>,
) -> Result<Accumulation, SnowfallError> {
    accumulate_inner(
        solid,
        params,
        seed,
        Source::Sky,
        progress,
        fractions,
        snapshot,
        resume,
    )
}

/// Accumulates snow from `source` on `solid`.
///
/// The steps: check the inputs, derive the flakes and the snow rules from the two
/// temperatures, sample the wind, count the parcels and where they start, then fly and
/// settle them batch by batch (see the module documentation) and report.
pub fn accumulate_from(
    solid: &SolidGrid,
    params: &SnowfallParams,
    seed: u64,
    source: Source,
    progress: &dyn Progress,
) -> Result<Accumulation, SnowfallError> {
    accumulate_inner(
        solid,
        params,
        seed,
        source,
        progress,
        &[],
        &mut |_, _| {},
        Resumable {
            from: None,
            hook: &mut |_| ControlFlow::Continue(()),
        },
    )
}

/// [`accumulate_from`] with snapshots (see [`accumulate_with_snapshots`]), resumable (see
/// [`accumulate_resumable`]).
#[allow(clippy::too_many_arguments)]
fn accumulate_inner(
    solid: &SolidGrid,
    params: &SnowfallParams,
    seed: u64,
    source: Source,
    progress: &dyn Progress,
    fractions: &[f64],
    snapshot: &mut (dyn FnMut(usize, Grid3<f32>) + Send),
    resume: Resumable<'_>,
) -> Result<Accumulation, SnowfallError> {
    check_inputs(solid, params)?;
    let spec = solid.spec;
    let p = params.effective();
    let m = p.parcels_per_voxel.clamp(2, 8) as u8;
    let flake = FlakeType::from_cloud(p.cloud_temperature, p.flutter);
    let rules = SnowRules::from_ground(p.ground_temperature);
    let tiling = Tiling::new(solid);
    let state = SnowState::new(solid, &tiling, VoxelRules::new(&rules, spec.voxel, m));
    let (wind, period) = sample_wind(&p, solid, seed);
    let n_parcels = count_parcels(&spec, &p, m, source)?;
    let releases = Releases::new(&spec, source, seed, period);
    let ctx = Flying {
        spec,
        wind: wind.as_ref(),
        flake,
        dt_far: 2.0 * flake.flutter_tau,
        t_max: 20.0 * spec.size().y / flake.terminal_speed + 4.0 * period,
        m,
        seed,
        release: &releases,
        tiling: &tiling,
    };
    let mut settler = Settler::new(solid, state);
    // Drifting, interleaved with the snowfall at its drained points, then after it.
    let mut drifter = match source {
        Source::Sky => Drifter::new(
            solid,
            &p,
            &rules,
            m,
            n_parcels,
            seed,
            wind.as_ref().map(|w| &w.flow),
        ),
        Source::Point { .. } => None,
    };
    let start = match &resume.from {
        Some(cp) => {
            settler.restore(cp, solid, n_parcels, m, fractions.len())?;
            (cp.batch, cp.next_snapshot as usize)
        }
        None => (0, 0),
    };
    let run = Schedule {
        n_parcels,
        start,
        fractions,
    };
    fly_and_settle(
        &ctx,
        &mut settler,
        &run,
        progress,
        snapshot,
        resume.hook,
        drifter.as_mut(),
    )?;
    let drift = drifter.map(|mut dr| {
        let mut mv = settler.moved();
        dr.advance(&mut mv, p.drift.hours() as f64);
        dr.finish(&mut mv);
        settler.account_drift(&dr.report);
        dr.report
    });
    let mut acc = settler.finish(&ctx, solid, &p, &rules, n_parcels);
    acc.report.drift = drift;
    Ok(acc)
}

/// Refuses parameters out of range and a grid that does not match its labels or is too
/// large to index (column tops are `u16`, voxel indices `u32`).
pub(crate) fn check_inputs(
    solid: &SolidGrid,
    params: &SnowfallParams,
) -> Result<(), SnowfallError> {
    let mut c = Checker::new();
    params.check(&mut c);
    if !c.is_ok() {
        return Err(SnowfallError::Params(c.found));
    }
    let d = solid.spec.dims;
    if d.is_empty() || solid.labels.dims() != d {
        return Err(SnowfallError::Grid(format!(
            "labels {:?} do not match the spec {:?}",
            solid.labels.dims(),
            d
        )));
    }
    if d.ny > u16::MAX as usize - 16 || d.len() >= (1usize << 31) {
        return Err(SnowfallError::Grid(format!("grid {:?} is too large", d)));
    }
    Ok(())
}

/// The wind: the vortex field sampled on a coarse grid ([`WindGrid::build`]), none in still
/// air, with frames as far apart as the mean wind at the top, which carries the eddies,
/// allows ([`WindGridOptions::for_wind`]). Returns it and its period, seconds (1 s in still
/// air).
fn sample_wind(p: &SnowfallParams, solid: &SolidGrid, seed: u64) -> (Option<WindGrid>, f32) {
    let spec = solid.spec;
    let mut field = VortexField::for_solid(p, solid, seed);
    let still = p.wind.length() < 1e-6 && !field.is_unsteady();
    let u_carry = {
        let u = field.mean_velocity(spec.origin + spec.size() * Vec3::new(0.5, 1.0, 0.5));
        Vec3::new(u.x, 0.0, u.z).length()
    };
    let wind_opt = WindGridOptions::for_wind(&spec, u_carry);
    let wind = (!still).then(|| WindGrid::build(&mut field, solid, &wind_opt));
    let period = wind
        .as_ref()
        .map(|w| w.dt_frame * w.frames.len() as f32)
        .unwrap_or(1.0);
    (wind, period)
}

/// The wind an accumulation of `params` with `seed` over `solid` flies its parcels through
/// (`None` in still air): for measuring what the flakes meet (tests, diagnostics).
pub fn accumulation_wind(
    solid: &SolidGrid,
    params: &SnowfallParams,
    seed: u64,
) -> Option<WindGrid> {
    sample_wind(&params.effective(), solid, seed).0
}

/// How many parcels fall: from the sky, enough for `depth` on open level ground,
/// N = round(depth / h · m · nx · nz) (see the module documentation); from a point, as
/// many as it pours. At most 4 × 10⁹.
fn count_parcels(
    spec: &GridSpec,
    p: &SnowfallParams,
    m: u8,
    source: Source,
) -> Result<u64, SnowfallError> {
    let n_cols = (spec.dims.nx * spec.dims.nz) as u64;
    let n_parcels = match source {
        Source::Sky => {
            (p.depth as f64 / spec.voxel as f64 * m as f64 * n_cols as f64).round() as u64
        }
        Source::Point { parcels, .. } => parcels,
    };
    if n_parcels > 4_000_000_000 {
        return Err(SnowfallError::Grid(format!(
            "{n_parcels} parcels are too many; use a larger domain.voxel"
        )));
    }
    Ok(n_parcels)
}

/// Where and when each parcel starts.
struct Releases {
    source: Source,
    spec: GridSpec,
    seed: u64,
    /// The wind's period, seconds.
    period: f32,
    /// Release height for the sky, metres: just under the domain top.
    top: f32,
    /// Top columns, nx · nz.
    n_cols: u64,
    /// [`scramble_stride`] of `n_cols`.
    stride: u64,
}

impl Releases {
    fn new(spec: &GridSpec, source: Source, seed: u64, period: f32) -> Self {
        let n_cols = (spec.dims.nx * spec.dims.nz) as u64;
        Self {
            source,
            spec: *spec,
            seed,
            period,
            top: spec.origin.y + spec.size().y - 0.01 * spec.voxel,
            n_cols,
            stride: scramble_stride(n_cols),
        }
    }

    /// Parcel `pi`'s release, its random numbers drawn from `r`. From the sky: round
    /// pi / (nx · nz), a column of that round's scrambled order (a stride coprime with the
    /// column count, from an offset drawn per round), a uniform point inside the column.
    #[inline]
    fn release(&self, pi: u64, r: &mut rng::Rng) -> Release {
        let (spec, n_cols) = (&self.spec, self.n_cols);
        // Release time: parcels follow one another through the wind's period (the sky
        // snows all the time), so a work item's flights read the same few wind frames.
        let t0 = (((pi % SWEEP) as f32 + r.random::<f32>()) / SWEEP as f32) * self.period;
        match self.source {
            Source::Sky => {
                let round = pi / n_cols;
                let off = rng::mix64(self.seed ^ rng::mix64(round.wrapping_add(0x5EED))) % n_cols;
                let col =
                    ((pi % n_cols) as u128 * self.stride as u128 + off as u128) % n_cols as u128;
                let nz = spec.dims.nz as u64;
                let (ci, ck) = ((col as u64 / nz) as f32, (col as u64 % nz) as f32);
                let x = spec.origin
                    + spec.voxel * Vec3::new(ci + r.random::<f32>(), 0.0, ck + r.random::<f32>());
                Release {
                    x: Vec3::new(x.x, self.top, x.z),
                    t0,
                }
            }
            Source::Point { at, .. } => Release { x: at, t0 },
        }
    }
}

/// Which parcels a run flies: all `n_parcels`, from batch `start.0` on with the time-lapse's
/// snapshots from `start.1` on.
struct Schedule<'a> {
    n_parcels: u64,
    start: (u64, usize),
    fractions: &'a [f64],
}

/// Flies and settles parcels 0..n_parcels in batches, pipelined: the flights of batch n are
/// traced in parallel while batch n − 1 settles (in index order) on one thread, so the
/// serial settling hides behind tracing. Batch n is traced against the grid as it was after
/// batch n − 2 (the view), and a flight that snow of batches n − 1 or n would change is
/// traced again at its turn. Every [`RESUMABLE_EVERY`] batches the pipeline drains (batch
/// n − 1 settles first, and batch n sees its snow): there `hook` is asked.
fn fly_and_settle<'s>(
    ctx: &Flying<'_>,
    settler: &mut Settler<'s>,
    run: &Schedule<'_>,
    progress: &dyn Progress,
    snapshot: &mut (dyn FnMut(usize, Grid3<f32>) + Send),
    hook: &mut dyn FnMut(&ResumePoint<'_>) -> ControlFlow<()>,
    mut drifter: Option<&mut Drifter>,
) -> Result<(), SnowfallError> {
    let (n_parcels, fractions) = (run.n_parcels, run.fractions);
    let (first, mut next_snapshot) = run.start;
    let d = ctx.spec.dims;
    let mut view = View {
        occ: settler.occ.clone(),
        top: settler.state.col_top.clone(),
    };
    let n_batches = n_parcels.div_ceil(BATCH as u64);
    let range = |b: u64| (b * BATCH as u64, ((b + 1) * BATCH as u64).min(n_parcels));
    // Settles a traced batch, then hands out the snapshots its parcels complete.
    let mut settle = |settler: &mut Settler<'s>,
                      (b, clear_b, flights): (u64, ClearMap, Vec<Flights>),
                      next_snapshot: &mut usize| {
        settler.settle_batch(ctx, b, &clear_b, flights);
        let settled = range(b).1 as f64 / n_parcels.max(1) as f64;
        while *next_snapshot < fractions.len() && fractions[*next_snapshot] <= settled {
            snapshot(*next_snapshot, settler.state.fill());
            *next_snapshot += 1;
        }
    };
    // (batch, its clearance map, its flights) waiting to settle.
    let mut pending: Option<(u64, ClearMap, Vec<Flights>)> = None;
    for batch in first..=n_batches {
        if batch > first && batch < n_batches && batch.is_multiple_of(RESUMABLE_EVERY) {
            // A resumable point: drain the pipeline.
            if let Some(p) = pending.take() {
                settle(settler, p, &mut next_snapshot);
            }
            view.catch_up(settler, d);
            if let Some(dr) = drifter.as_deref_mut() {
                // Drifting while it snows, up to the share of the snowfall settled; the
                // drifting state is not in a checkpoint, so no resumable point is offered.
                let done = range(batch - 1).1 as f64 / n_parcels.max(1) as f64;
                dr.advance(&mut settler.moved(), dr.during_hours() * done);
                view.catch_up(settler, d);
            } else {
                let point = ResumePoint {
                    settler,
                    batch,
                    n_parcels,
                    m: ctx.m,
                    next_snapshot,
                };
                if hook(&point).is_break() {
                    return Err(SnowfallError::Stopped {
                        done: point.parcels_done(),
                        total: n_parcels,
                    });
                }
            }
        }
        let clear = ClearMap::build(d, &view.top);
        let (traced, ()) = rayon::join(
            || {
                (batch < n_batches).then(|| {
                    let tracer = ctx.tracer(&view.occ, &clear, None);
                    let (b0, b1) = range(batch);
                    trace_batch(ctx, &tracer, b0, b1)
                })
            },
            || {
                if let Some(p) = pending.take() {
                    settle(settler, p, &mut next_snapshot);
                }
            },
        );
        view.catch_up(settler, d);
        if let Some(flights) = traced {
            pending = Some((batch, clear, flights));
        }
        let done = range(batch.min(n_batches.saturating_sub(1))).1;
        progress.set((done as f32 / n_parcels.max(1) as f32).min(1.0));
    }
    Ok(())
}

/// The grid as the flights of the next batch see it: the live grid as it was two batches
/// ago.
struct View {
    occ: Occupancy,
    /// Column tops, as [`SnowState::col_top`].
    top: Vec<u16>,
}

impl View {
    /// Catches up with the batch just settled: copies the voxels that received snow
    /// (`settler.changed`, emptied) and their columns' tops from the live grid.
    fn catch_up(&mut self, settler: &mut Settler<'_>, d: Dims) {
        for &idx in &settler.changed {
            self.occ.copy_from(&settler.occ, idx as usize);
            let col = (idx as usize / (d.ny * d.nz)) * d.nz + idx as usize % d.nz;
            self.top[col] = settler.state.col_top[col];
        }
        settler.changed.clear();
    }
}

/// Parcel bookkeeping handed to the report.
#[derive(Clone, Copy, Debug)]
pub(crate) struct AccumulateCounts {
    pub launched: u64,
    pub settled: u64,
    pub escaped: u64,
    /// Of `escaped`, out through the floor.
    pub escaped_bottom: u64,
    /// Of `escaped`, out over the top.
    pub escaped_top: u64,
    pub retraced: u64,
    pub forced: u64,
    pub parcels_per_voxel: u8,
}

/// What every flight of one accumulation shares.
struct Flying<'a> {
    spec: GridSpec,
    wind: Option<&'a WindGrid>,
    flake: FlakeType,
    /// Longest step in open air, seconds.
    dt_far: f32,
    /// Wind and flutter end after this flight time, seconds.
    t_max: f32,
    m: u8,
    seed: u64,
    /// Parcel index → its start.
    release: &'a Releases,
    /// How the domain's sides join.
    tiling: &'a Tiling,
}

impl Flying<'_> {
    /// A tracer over occupancy `occ`.
    fn tracer<'t>(
        &'t self,
        occ: &'t Occupancy,
        clear: &'t ClearMap,
        stale: Option<(&'t [u32], u32)>,
    ) -> Tracer<'t> {
        Tracer {
            spec: self.spec,
            inv_h: 1.0 / self.spec.voxel,
            occ,
            clear,
            stale,
            wind: self.wind,
            flake: self.flake,
            dt_far: self.dt_far,
            t_max: self.t_max,
            m: self.m,
            tiling: self.tiling,
        }
    }

    /// Parcel `pi`'s release, and its random stream after the release has been drawn.
    fn start(&self, pi: u64) -> (Release, rng::Rng) {
        let mut r = rng::stream(self.seed, "accumulate", pi);
        let rel = self.release.release(pi, &mut r);
        (rel, r)
    }
}

/// Flights of parcels b0..b1, traced in parallel work items of [`CHUNK`] parcels.
fn trace_batch(ctx: &Flying<'_>, tracer: &Tracer<'_>, b0: u64, b1: u64) -> Vec<Flights> {
    (b0..b1)
        .step_by(CHUNK)
        .collect::<Vec<_>>()
        .into_par_iter()
        .map(|c0| {
            let c1 = (c0 + CHUNK as u64).min(b1);
            let mut path = Vec::with_capacity(64 * CHUNK);
            let mut out = Vec::with_capacity((c1 - c0) as usize);
            for pi in c0..c1 {
                let (rel, mut r) = ctx.start(pi);
                let start = path.len() as u32;
                let landing = tracer.trace(rel, &mut r, &mut path);
                out.push((landing, start, path.len() as u32));
            }
            (c0, out, path)
        })
        .collect()
}

/// The serial half of the pipeline: the live snow grid and its bookkeeping.
struct Settler<'a> {
    state: SnowState<'a>,
    /// The live grid's occupancy.
    occ: Occupancy,
    /// Per brick column: the last batch (numbered from 1) whose snow rose above its clearance.
    stamps: Vec<u32>,
    settled: u64,
    escaped: u64,
    escaped_bottom: u64,
    escaped_top: u64,
    retraced: u64,
    /// Voxels that received snow since the view was last brought up to date.
    changed: Vec<u32>,
}

impl<'a> Settler<'a> {
    /// The live grid as drifting moves it.
    fn moved(&mut self) -> Moved<'_, 'a> {
        Moved {
            state: &mut self.state,
            occ: &mut self.occ,
            changed: &mut self.changed,
        }
    }

    /// Takes drifting's moves into the accounts: launched + blown in = settled + escaped +
    /// blown out.
    fn account_drift(&mut self, r: &DriftReport) {
        self.settled = self.settled + r.parcels_deposited - r.parcels_eroded;
        self.escaped += r.parcels_lost;
    }
}

impl Settler<'_> {
    /// Counts a parcel that left the domain through `exit`.
    fn escape(&mut self, exit: Exit) {
        self.escaped += 1;
        match exit {
            Exit::Bottom => self.escaped_bottom += 1,
            Exit::Top => self.escaped_top += 1,
            Exit::Lost => {}
        }
    }
}

impl<'a> Settler<'a> {
    /// A settler over `state`, the occupancy read from `solid` and the state's counts.
    fn new(solid: &SolidGrid, state: SnowState<'a>) -> Self {
        let d = solid.spec.dims;
        let n_bricks =
            d.nx.div_ceil(crate::transport::BRICK) * d.nz.div_ceil(crate::transport::BRICK);
        Settler {
            occ: Occupancy::new(solid.labels.as_slice(), &state.count),
            state,
            stamps: vec![0u32; n_bricks],
            settled: 0,
            escaped: 0,
            escaped_bottom: 0,
            escaped_top: 0,
            retraced: 0,
            changed: Vec::new(),
        }
    }

    /// Puts the live grid and its accounts as `cp` saved them (for `n_parcels` parcels of
    /// `m` per voxel, with `snapshots` time-lapse fractions); refuses a checkpoint of another
    /// accumulation.
    fn restore(
        &mut self,
        cp: &AccumulateCheckpoint,
        solid: &SolidGrid,
        n_parcels: u64,
        m: u8,
        snapshots: usize,
    ) -> Result<(), SnowfallError> {
        let d = self.state.dims;
        let dims = [d.nx as u64, d.ny as u64, d.nz as u64];
        let bad = |why: String| Err(SnowfallError::Checkpoint(why));
        if cp.dims != dims {
            return bad(format!("grid {:?}, this accumulation's {dims:?}", cp.dims));
        }
        if cp.n_parcels != n_parcels || cp.m != m {
            return bad(format!(
                "{} parcels of 1/{} voxel, this accumulation has {n_parcels} of 1/{m}",
                cp.n_parcels, cp.m
            ));
        }
        let n_batches = n_parcels.div_ceil(BATCH as u64);
        if !cp.batch.is_multiple_of(RESUMABLE_EVERY) || cp.batch > n_batches {
            return bad(format!("batch {} is not a resumable point", cp.batch));
        }
        if cp.count.len() != d.len()
            || cp.over.len() != d.len()
            || cp.col_top.len() != d.nx * d.nz
            || cp.stamps.len() != self.stamps.len()
            || cp.next_snapshot as usize > snapshots
        {
            return bad("its arrays do not fit this grid".into());
        }
        if cp.count.iter().any(|&c| c > m)
            || cp.col_top.iter().any(|&t| t as usize > d.ny)
            || cp.stamps.iter().any(|&s| u64::from(s) > cp.batch + 1)
            || cp
                .settled
                .checked_add(cp.escaped)
                .is_none_or(|p| p > n_parcels)
        {
            return bad("its values are out of range for this accumulation".into());
        }
        self.state.count.copy_from_slice(&cp.count);
        self.state.over.copy_from_slice(&cp.over);
        self.state.col_top.copy_from_slice(&cp.col_top);
        self.state.forced = cp.forced;
        self.occ = Occupancy::new(solid.labels.as_slice(), &self.state.count);
        self.stamps.copy_from_slice(&cp.stamps);
        self.settled = cp.settled;
        self.escaped = cp.escaped;
        self.escaped_bottom = cp.escaped_bottom;
        self.escaped_top = cp.escaped_top;
        self.retraced = cp.retraced;
        Ok(())
    }

    /// The snow grid (fill fractions) and the report, once every parcel of `launched` has
    /// settled or escaped.
    fn finish(
        self,
        ctx: &Flying<'_>,
        solid: &SolidGrid,
        p: &SnowfallParams,
        rules: &SnowRules,
        launched: u64,
    ) -> Accumulation {
        let snow = self.state.fill();
        let counts = AccumulateCounts {
            launched,
            settled: self.settled,
            escaped: self.escaped,
            escaped_bottom: self.escaped_bottom,
            escaped_top: self.escaped_top,
            retraced: self.retraced,
            forced: self.state.forced,
            parcels_per_voxel: ctx.m,
        };
        let report = AccumulateReport::new(solid, &snow, p, &ctx.flake, rules, counts, ctx.wind);
        Accumulation { snow, report }
    }

    /// Settles the flights of batch `batch` (traced with clearance map `clear` against the
    /// grid after batch − 2) in parcel order; a flight that snow settled since would have
    /// changed is traced again against the live grid.
    fn settle_batch(
        &mut self,
        ctx: &Flying<'_>,
        batch: u64,
        clear: &ClearMap,
        flights: Vec<Flights>,
    ) {
        let d = ctx.spec.dims;
        let stamp = batch as u32 + 1;
        // Snow of batches batch − 1 and batch is newer than the view the flights saw.
        let since = stamp.saturating_sub(1).max(1);
        let mut retrace_path = Vec::new();
        for (c0, out, path) in flights {
            for (n, (landing, s, e)) in out.into_iter().enumerate() {
                let pi = c0 + n as u64;
                let stale = path[s as usize..e as usize].iter().any(|&v| {
                    if v & FAR != 0 {
                        self.stamps[(v & !FAR) as usize] >= since
                    } else {
                        // Free when it was walked (never solid): snow there since?
                        Landing::Voxel(v) != landing && self.occ.nonempty(v as usize)
                    }
                });
                let landing = if stale {
                    self.retraced += 1;
                    let tracer = ctx.tracer(&self.occ, clear, Some((&self.stamps, since)));
                    let (rel, mut r) = ctx.start(pi);
                    retrace_path.clear();
                    tracer.trace(rel, &mut r, &mut retrace_path)
                } else {
                    landing
                };
                match landing {
                    Landing::Escaped(exit) => self.escape(exit),
                    Landing::Voxel(v) => match self.state.settle(v as usize, pi, ctx.seed) {
                        Settled::Escaped => self.escape(Exit::Bottom),
                        Settled::Into { idx, first } => {
                            self.settled += 1;
                            self.occ.set(idx, self.state.count[idx]);
                            self.changed.push(idx as u32);
                            if first {
                                // New snow: stamp the clearances it rises through.
                                let (i, j, k) = d.coords(idx);
                                for b in clear.around(i, k) {
                                    if (j + 1) as u16 > clear.clear[b] {
                                        self.stamps[b] = stamp;
                                    }
                                }
                            }
                        }
                    },
                }
            }
        }
    }
}

/// A stride coprime with `n` near n/φ, so consecutive parcels of a round land far apart.
fn scramble_stride(n: u64) -> u64 {
    if n <= 2 {
        return 1;
    }
    let gcd = |mut a: u64, mut b: u64| {
        while b != 0 {
            (a, b) = (b, a % b);
        }
        a
    };
    let mut s = ((n as f64) * 0.618_033_988_75) as u64 | 1;
    while gcd(s, n) != 1 {
        s += 2;
    }
    s
}

/// Memory the accumulation holds at its peak (besides the solid grid it reads).
pub fn estimate_memory(spec: &GridSpec, params: &SnowfallParams) -> MemoryEstimate {
    let n = spec.dims.len() as u64;
    let cols = (spec.dims.nx * spec.dims.nz) as u64;
    // Parcel counts and overhangs (1 + 1 B), the f32 snow grid (4 B), the flights' live and
    // viewed occupancy (1 + 1 B and their bits), column tops live and viewed.
    let grids = n * 8 + n.div_ceil(4) + cols * 4;
    let p = params.effective();
    let wind = if p.wind.length() > 0.0 || !p.vortex.is_empty() || p.turbulence > 0.0 {
        WindGridOptions::for_domain(spec).bytes(spec)
    } else {
        0
    };
    // Paths of one batch of flights.
    let paths = (BATCH as u64) * 4 * (2 * spec.dims.ny as u64 + 64);
    MemoryEstimate::new(
        "accumulate: snow and wind grids",
        grids + wind + paths,
        "a larger domain.voxel",
    )
}
