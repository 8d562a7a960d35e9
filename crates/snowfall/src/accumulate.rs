//! Snow accumulation: parcels released over the domain fall through the wind and settle.
//!
//! **Amount.** Each parcel is 1/m of a voxel of fresh snow (m = `parcels_per_voxel`). So
//! that open level ground gets `depth` metres, the parcels carry depth × (top area of the
//! domain): N = round(depth / h · m · nx · nz). They are released in rounds of one parcel per
//! top column (a scrambled order each round, a random point inside the column), so the
//! snowfall is even; with a mean wind the release plane is shifted upwind by the wind's drift
//! over the fall, and parcels enter through the upwind side.
//!
//! **Parallel and deterministic.** Parcels go in batches. Within a batch every flight is
//! traced in parallel against the grid as it was at the batch's start (parcel p's randomness
//! is `rng::stream(seed, "accumulate", p)`); then the parcels settle one after another in
//! index order. A parcel whose recorded path crossed a voxel that received snow earlier in
//! the batch, or used a clearance that such snow invalidated, is traced again at its turn,
//! against the grid as it then is. So the grid is exactly what a one-parcel-at-a-time run
//! gives, for any thread count.
//!
//! **Mass.** Every parcel is either settled (counted in the grid) or escaped (left through a
//! side or the bottom): launched = settled + escaped, exactly.

use crate::density::SnowRules;
use crate::error::SnowfallError;
use crate::habit::FlakeType;
use crate::params::SnowfallParams;
use crate::report::AccumulateReport;
use crate::snow::{Settled, SnowState, VoxelRules};
use crate::transport::{ClearMap, FAR, Landing, Release, Tracer};
use crate::wind::VortexField;
use crate::wind_grid::{WindGrid, WindGridOptions};
use glam::Vec3;
use rand::RngExt;
use rayon::prelude::*;
use snowscape_core::{Checker, Grid3, GridSpec, MemoryEstimate, Progress, SolidGrid, rng};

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

/// Accumulates snow from `source` on `solid`.
pub fn accumulate_from(
    solid: &SolidGrid,
    params: &SnowfallParams,
    seed: u64,
    source: Source,
    progress: &dyn Progress,
) -> Result<Accumulation, SnowfallError> {
    let mut c = Checker::new();
    params.check(&mut c);
    if !c.is_ok() {
        return Err(SnowfallError::Params(c.found));
    }
    let spec = solid.spec;
    let d = spec.dims;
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
    let p = params.effective();
    let h = spec.voxel;
    let m = p.parcels_per_voxel.clamp(2, 8) as u8;
    let flake = FlakeType::from_cloud(p.cloud_temperature, p.flutter);
    let rules = SnowRules::from_ground(p.ground_temperature);
    let mut state = SnowState::new(solid, VoxelRules::new(&rules, h, m));

    // The wind: vortex field sampled on a coarse grid (none in still air).
    let mut field = VortexField::for_solid(&p, solid, seed);
    let still = p.wind.length() < 1e-6 && !field.is_unsteady();
    let wind =
        (!still).then(|| WindGrid::build(&mut field, solid, &WindGridOptions::for_domain(&spec)));
    let period = wind
        .as_ref()
        .map(|w| w.dt_frame * w.frames.len() as f32)
        .unwrap_or(1.0);

    // How many parcels, released where.
    let top = spec.origin.y + spec.size().y;
    let n_cols = (d.nx * d.nz) as u64;
    let u_top = wind
        .as_ref()
        .map(|w| {
            let c = spec.origin + spec.size() * Vec3::new(0.5, 1.0, 0.5) - Vec3::Y * 0.5 * h;
            w.sample_frame(c, 0)
        })
        .unwrap_or(Vec3::ZERO);
    let (n_parcels, drift) = match source {
        Source::Sky => {
            let n = (p.depth as f64 / h as f64 * m as f64 * n_cols as f64).round() as u64;
            (n, fall_drift(&field, &flake, top, spec.origin.y))
        }
        Source::Point { parcels, .. } => (parcels, Vec3::ZERO),
    };
    if n_parcels > 4_000_000_000 {
        return Err(SnowfallError::Grid(format!(
            "{n_parcels} parcels are too many; use a larger domain.voxel"
        )));
    }
    let stride = scramble_stride(n_cols);
    // Sides the mean wind blows out through (> 0.1 m/s): parcels leaving there escape.
    let side = |u: f32| {
        if u > 0.1 {
            1.0
        } else if u < -0.1 {
            -1.0
        } else {
            0.0
        }
    };
    let downwind = Vec3::new(side(u_top.x), 0.0, side(u_top.z));
    let release = |pi: u64, r: &mut rng::Rng| -> Release {
        // Release time: parcels follow one another through the wind's period (the sky
        // snows all the time), so a work item's flights read the same few wind frames.
        let t0 = (((pi % SWEEP) as f32 + r.random::<f32>()) / SWEEP as f32) * period;
        match source {
            Source::Sky => {
                let round = pi / n_cols;
                let off = rng::mix64(seed ^ rng::mix64(round.wrapping_add(0x5EED))) % n_cols;
                let col = ((pi % n_cols) as u128 * stride as u128 + off as u128) % n_cols as u128;
                let (ci, ck) = (
                    (col as u64 / d.nz as u64) as f32,
                    (col as u64 % d.nz as u64) as f32,
                );
                let x = spec.origin
                    + h * Vec3::new(ci + r.random::<f32>(), 0.0, ck + r.random::<f32>());
                Release {
                    x: Vec3::new(x.x, top - 0.01 * h, x.z) - drift,
                    t0,
                }
            }
            Source::Point { at, .. } => Release { x: at, t0 },
        }
    };

    // Batches: parallel flights, then settling in index order.
    let mut stamps = vec![
        u32::MAX;
        d.nx.div_ceil(crate::transport::BRICK)
            * d.nz.div_ceil(crate::transport::BRICK)
    ];
    let (mut settled, mut escaped, mut retraced) = (0u64, 0u64, 0u64);
    let t_max = 20.0 * spec.size().y / flake.terminal_speed + 4.0 * period;
    let dt_far = flake.flutter_tau;
    let n_batches = n_parcels.div_ceil(BATCH as u64);
    for batch in 0..n_batches {
        let b0 = batch * BATCH as u64;
        let b1 = (b0 + BATCH as u64).min(n_parcels);
        let clear = ClearMap::build(d, &state.col_top);
        let tracer = Tracer {
            spec,
            labels: solid.labels.as_slice(),
            count: &state.count,
            clear: &clear,
            stale: None,
            wind: wind.as_ref(),
            flake,
            dt_far,
            t_max,
            downwind,
            m,
            col_top: &state.col_top,
        };
        // Flights, in parallel against the grid at the batch's start.
        let chunks: Vec<Flights> = (b0..b1)
            .step_by(CHUNK)
            .collect::<Vec<_>>()
            .into_par_iter()
            .map(|c0| {
                let c1 = (c0 + CHUNK as u64).min(b1);
                let mut path = Vec::with_capacity(64 * CHUNK);
                let mut out = Vec::with_capacity((c1 - c0) as usize);
                for pi in c0..c1 {
                    let mut r = rng::stream(seed, "accumulate", pi);
                    let rel = release(pi, &mut r);
                    let start = path.len() as u32;
                    let landing = tracer.trace(rel, &mut r, &mut path);
                    out.push((landing, start, path.len() as u32));
                }
                (c0, out, path)
            })
            .collect();
        // Settling, in index order; re-trace flights that snow of this batch would change.
        let stamp = batch as u32;
        let mut retrace_path = Vec::new();
        for (c0, out, path) in chunks {
            for (n, (landing, s, e)) in out.into_iter().enumerate() {
                let pi = c0 + n as u64;
                let stale = path[s as usize..e as usize].iter().any(|&v| {
                    if v & FAR != 0 {
                        stamps[(v & !FAR) as usize] == stamp
                    } else {
                        Landing::Voxel(v) != landing && state.count[v as usize] > 0
                    }
                });
                let landing = if stale {
                    retraced += 1;
                    let tracer = Tracer {
                        spec,
                        labels: solid.labels.as_slice(),
                        count: &state.count,
                        clear: &clear,
                        stale: Some((&stamps, stamp)),
                        wind: wind.as_ref(),
                        flake,
                        dt_far,
                        t_max,
                        downwind,
                        m,
                        col_top: &state.col_top,
                    };
                    let mut r = rng::stream(seed, "accumulate", pi);
                    let rel = release(pi, &mut r);
                    retrace_path.clear();
                    tracer.trace(rel, &mut r, &mut retrace_path)
                } else {
                    landing
                };
                match landing {
                    Landing::Escaped => escaped += 1,
                    Landing::Voxel(v) => match state.settle(v as usize, pi, seed) {
                        Settled::Escaped => escaped += 1,
                        Settled::Into { idx, first } => {
                            settled += 1;
                            if first {
                                // New snow: stamp the clearances it rises through.
                                let (i, j, k) = d.coords(idx);
                                for b in clear.around(i, k) {
                                    if (j + 1) as u16 > clear.clear[b] {
                                        stamps[b] = stamp;
                                    }
                                }
                            }
                        }
                    },
                }
            }
        }
        progress.set((b1 as f32 / n_parcels.max(1) as f32).min(1.0));
    }

    let snow = state.fill();
    let report = AccumulateReport::new(
        solid,
        &snow,
        &p,
        &flake,
        &rules,
        AccumulateCounts {
            launched: n_parcels,
            settled,
            escaped,
            retraced,
            forced: state.forced,
            parcels_per_voxel: m,
        },
        wind.as_ref(),
    );
    Ok(Accumulation { snow, report })
}

/// Parcel bookkeeping handed to the report.
#[derive(Clone, Copy, Debug)]
pub(crate) struct AccumulateCounts {
    pub launched: u64,
    pub settled: u64,
    pub escaped: u64,
    pub retraced: u64,
    pub forced: u64,
    pub parcels_per_voxel: u8,
}

/// Sideways drift of a flake falling in the free-air mean wind from `top` to the ground
/// (or the domain's bottom): the release plane is shifted upwind by this much.
fn fall_drift(field: &VortexField, flake: &FlakeType, top: f32, bottom: f32) -> Vec3 {
    let ground = field.boundary.map(|b| b.ground_y).unwrap_or(bottom);
    let still = FlakeType {
        flutter_sigma: 0.0,
        ..*flake
    };
    let x0 = Vec3::new(0.0, top, 0.0);
    let mut f = crate::flake::Flake::at_rest_in(x0, field.mean_velocity(x0), &still, Vec3::ZERO);
    let dt = 0.01;
    for _ in 0..100_000 {
        if f.x.y <= ground {
            break;
        }
        f.step(field.mean_velocity(f.x), &still, dt, Vec3::ZERO);
    }
    Vec3::new(f.x.x, 0.0, f.x.z)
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
    // Parcel counts and overhangs (1 + 1 B), the f32 snow grid (4 B), column tops.
    let grids = n * 6 + cols * 2;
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
