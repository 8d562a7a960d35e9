//! The snowfall animation's simulation: flakes born at the top of the camera's region, flown
//! through the animation's wind with the accumulation's flake physics, stopped by the cover,
//! handed to the renderer frame by frame as [`FallingFlake`]s.
//!
//! **Flakes.** Each flake is the cloud's flake type ([`FlakeType::from_cloud`]) at its own
//! diameter ([`FlakeType::sized`]): ln D is normal about ln D₀ with σ = `size_spread`,
//! truncated at ±2.5 σ. It is born at the top of the region at a uniformly random
//! horizontal place (Poisson many per step, mean rate × top area × Δt; each at a random
//! depth within the slab it falls through in one step, so births form no sheets), moving
//! with the air at its terminal speed ([`Flake::at_rest_in`]) with its flutter drawn from
//! the Ornstein–Uhlenbeck process's stationary distribution (N(0, σ²) per component). It
//! moves by [`Flake::step_by`] (implicit drag, exact OU flutter), the wind read at the
//! step's predicted midpoint (as the accumulation's flights do, second order in Δt). Its
//! horizontal position wraps within the region's two horizontal sides (those of the box's
//! own frame, turned to the view: [`FlakeRegion::wrap`]), so no wind empties the box; the
//! flakes, the wind and the cover stay in world coordinates.
//! It disappears where its step enters the cover ([`CoverMask::stop`]), below the region, or
//! when older than the maximum age.
//!
//! **Amount.** Flakes arrive at R per second per square metre of ground (`rate`, else the
//! preset's [`AnimationParams::default_rate`]). In steady state a size class of birth
//! fraction p(D) falling at v_T(D) fills the air with R p(D) / v_T(D) flakes per m³, so the
//! number density is n = R ⟨1/v_T⟩ over the births (not R / ⟨v_T⟩, which undercounts the
//! slow small flakes). With `count` instead, n = count / region volume and R = n / ⟨1/v_T⟩.
//! The moments over the truncated log-normal are by Simpson's rule. Beyond `far` the
//! renderer draws a haze of the same density: [`Snowfall::number_density`],
//! [`Snowfall::mean_diameter`] and [`Snowfall::mean_square_diameter`] (over the flakes in the
//! air, each size weighted by 1/v_T).
//!
//! **Time.** A frame lasts 1/fps; it is cut into the fewest equal sub-steps of at most 1/60 s.
//! Frame f is at animation time f / fps. The simulation starts 1 s before frame 0 with the
//! region's air already filled as in steady state (uniformly, each size as many as the air
//! holds: the births weighted by 1 / v_T), so the flakes' speeds and flutter settle into the
//! wind before the first frame. A flake's maximum age is 1.5 × the region's height over the
//! slowest terminal speed (rounded up to whole frames).
//!
//! **Determinism.** Frame N is byte-identical whether computed alone, within a range or in
//! the whole sequence, for any thread count: a flake's randomness is its own stream
//! (`rng::stream(seed, "snowfall-flake", id)`, kept in the flake), the births of global step
//! s come from `rng::stream(seed, "snowfall-births", s)`, the wind and the cover depend only
//! on global time, and flakes do not interact, so a flake's state at step k depends only on
//! its birth step and id. To start at frame A the simulation begins at step
//! max(0, k_A − max age), with the first fill if that is step 0 and no flakes otherwise: any
//! older flake (the fill's included) would be dead by age at k_A in the full run too.
//! The population stays in birth order (removal keeps order); flakes are stepped in parallel
//! with rayon, each independently, and the counts are sums of integers.

use crate::animation_wind::{self, AnimationWind};
use crate::cover_mask::{CoverMask, CoverView, Stop};
use crate::error::SnowfallError;
use crate::flake::{Flake, FlutterStep, normals3};
use crate::habit::{FlakeType, Habit};
use crate::region::FlakeRegion;
use glam::Vec3;
use rand::RngExt;
use rayon::prelude::*;
use serde::Serialize;
use snowscape_core::rng::{self, Rng};
use snowscape_core::{
    Checker, CrystalForm, FallingFlake, FlakeForm, GridSpec, MemoryEstimate, SolidGrid,
};
use snowscape_params::{AnimationParams, SnowfallParams};

/// Longest sub-step, seconds.
pub const MAX_STEP: f32 = 1.0 / 60.0;
/// The flakes' maximum age over the slowest flake's time to fall through the region.
const MAX_AGE_FACTOR: f32 = 1.5;
/// Seconds simulated before frame 0 after the region is filled (the flakes' speeds and
/// flutter settle into the wind within a few drag and flutter times, 0.1–0.3 s).
const SPIN_UP: f64 = 1.0;
/// Truncation of the log-normal diameters, in standard deviations of ln D.
const SIZE_TRUNCATION: f64 = 2.5;
/// Intervals of Simpson's rule over the truncated normal (even).
const SIMPSON_INTERVALS: usize = 200;
/// The most flakes an animation may expect in its region (5 GB of them).
const MAX_FLAKES: f64 = 5.0e7;

/// The plan of one animation: time steps, amounts and the flakes' size moments (all that
/// follows from the parameters and the region, before any grid is read).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Plan {
    fps: f32,
    /// Sub-steps per frame.
    n_sub: u32,
    /// Sub-step, seconds: 1 / (fps · n_sub).
    dt: f64,
    /// Steps before frame 0 (whole frames): the spin-up after the region is filled.
    pre_steps: u64,
    /// The most steps a flake lives.
    max_age_steps: u64,
    frame_count: u32,
    /// Flakes per second per m² of ground.
    rate: f64,
    /// Flakes per m³ in the air.
    density: f64,
    /// Mean births per step over the region's top.
    births_per_step: f64,
    /// ⟨D / v_T⟩ / ⟨1 / v_T⟩ and ⟨D² / v_T⟩ / ⟨1 / v_T⟩ over the births: the flakes in the
    /// air's mean diameter and mean square diameter.
    mean_d: f64,
    mean_d2: f64,
    /// Slowest terminal speed of the truncated size range, m/s.
    v_min: f32,
    /// The region's volume, m³.
    volume: f64,
}

impl Plan {
    /// The plan for flakes like `base` (the cloud's), the animation `anim`, flakes arriving
    /// at `rate` per m² per second unless `anim.count` fixes their number, in `region`.
    fn new(base: &FlakeType, anim: &AnimationParams, rate: f64, region: &FlakeRegion) -> Plan {
        let fps = anim.fps;
        let n_sub = ((1.0 / fps as f64) / MAX_STEP as f64 - 1e-9)
            .ceil()
            .max(1.0) as u32;
        let dt = 1.0 / (fps as f64 * n_sub as f64);
        let (area, volume) = (region.top_area(), region.volume());
        // Size moments over the truncated normal z of ln D = ln D₀ + σ z (Simpson's rule).
        let sigma = anim.size_spread as f64;
        let (mut w_sum, mut inv_v, mut d_v, mut d2_v) = (0.0, 0.0, 0.0, 0.0);
        let mut v_min = f32::INFINITY;
        for i in 0..=SIMPSON_INTERVALS {
            let z = SIZE_TRUNCATION * (2.0 * i as f64 / SIMPSON_INTERVALS as f64 - 1.0);
            let simpson = if i == 0 || i == SIMPSON_INTERVALS {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let w = simpson * (-0.5 * z * z).exp();
            let ft = sized(base, sigma, z);
            let (d, v) = (ft.diameter_m as f64, ft.terminal_speed as f64);
            v_min = v_min.min(ft.terminal_speed);
            w_sum += w;
            inv_v += w / v;
            d_v += w * d / v;
            d2_v += w * d * d / v;
        }
        let inv_v = inv_v / w_sum;
        let (mean_d, mean_d2) = (d_v / w_sum / inv_v, d2_v / w_sum / inv_v);
        let (rate, density) = match anim.count {
            Some(n) => {
                let density = n as f64 / volume;
                (density / inv_v, density)
            }
            None => (rate, rate * inv_v),
        };
        let max_age = MAX_AGE_FACTOR * region.height() / v_min;
        let age_frames = (max_age as f64 * fps as f64).ceil().max(1.0) as u64;
        let pre_frames = (SPIN_UP * fps as f64).ceil().max(1.0) as u64;
        Plan {
            fps,
            n_sub,
            dt,
            pre_steps: pre_frames * n_sub as u64,
            max_age_steps: age_frames.max(pre_frames) * n_sub as u64,
            frame_count: anim.frame_count(),
            rate,
            density,
            births_per_step: rate * area * dt,
            mean_d,
            mean_d2,
            v_min,
            volume,
        }
    }

    /// Animation time of global step `s` (step 0 starts the pre-roll), seconds.
    #[inline]
    fn time(&self, s: u64) -> f32 {
        ((s as f64 - self.pre_steps as f64) * self.dt) as f32
    }

    /// The global step of frame `f`.
    #[inline]
    fn frame_step(&self, f: u32) -> u64 {
        self.pre_steps + f as u64 * self.n_sub as u64
    }

    /// The flakes expected in the region.
    fn expected(&self) -> f64 {
        self.density * self.volume
    }
}

/// The flake type of `base` at the diameter z standard deviations (of ln D, σ = `sigma`)
/// from its own.
fn sized(base: &FlakeType, sigma: f64, z: f64) -> FlakeType {
    if sigma == 0.0 {
        *base
    } else {
        base.sized((base.diameter_m as f64 * (sigma * z).exp()) as f32)
    }
}

/// One flake in the air.
#[derive(Clone, Debug)]
struct Live {
    f: Flake,
    ft: FlakeType,
    rng: Rng,
    id: u64,
    /// Global step of its birth.
    born: u64,
    /// Why it stopped this step, if it did.
    fate: Fate,
}

/// What became of a flake in a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Fate {
    Alive,
    Hit(Stop),
    /// Below the region.
    FellOut,
    /// Older than the maximum age.
    Expired,
    /// Left the numbers (not finite).
    Lost,
}

/// The snowfall animation's simulator: the plan, the wind and the flakes' type.
#[derive(Debug)]
pub struct Snowfall {
    plan: Plan,
    region: FlakeRegion,
    base: FlakeType,
    size_spread: f64,
    wind: AnimationWind,
    /// The flutter's coefficients for one sub-step (τ_f is the same for every size).
    flutter_step: FlutterStep,
    seed: u64,
}

/// Figures of one run of the animation (`report.json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AnimationReport {
    /// First frame reported.
    pub first_frame: u32,
    /// Last frame reported.
    pub last_frame: u32,
    /// Frames in the whole animation.
    pub frame_count: u32,
    /// Sub-steps per frame.
    pub steps_per_frame: u32,
    /// Sub-step, seconds.
    pub step_s: f64,
    /// Seconds simulated before frame 0, after the region is filled.
    pub pre_roll_s: f64,
    /// The flakes' maximum age, seconds (a run starting at a later frame begins this long
    /// before it).
    pub max_age_s: f64,
    /// Steps simulated in this run (the pre-roll's included).
    pub steps_simulated: u64,
    /// Flakes arriving per second per m² of ground.
    pub rate_per_m2_s: f64,
    /// Flakes per m³ in the air (also the haze's beyond `far`).
    pub number_density_per_m3: f64,
    /// Flakes expected in the region at once.
    pub expected_in_region: f64,
    /// Mean diameter of the flakes in the air, m.
    pub mean_diameter_m: f64,
    /// The cloud's flake diameter (the log-normal's median), m.
    pub median_diameter_m: f32,
    /// Slowest terminal speed of the size range, m/s (it sets the maximum age).
    pub slowest_terminal_speed_m_s: f32,
    /// Crystal habit.
    pub crystal_habit: Habit,
    /// The corners of the region's world bounds (the axis-aligned box around the turned
    /// one), m.
    pub region_min: [f32; 3],
    /// See `region_min`.
    pub region_max: [f32; 3],
    /// The region's turn about the vertical axis, degrees: its first horizontal side runs
    /// along (cos yaw, 0, sin yaw), the cameras' mean horizontal view direction.
    pub region_yaw_deg: f32,
    /// Flakes born in this run.
    pub flakes_born: u64,
    /// Mean flakes alive over the frames reported.
    pub alive_mean: f64,
    /// Most flakes alive in a frame reported.
    pub alive_max: u64,
    /// Flakes stopped by snow in the domain.
    pub hits_snow: u64,
    /// Flakes stopped by solids (ground, objects) in the domain.
    pub hits_solid: u64,
    /// Flakes stopped by the floor outside the domain.
    pub hits_floor: u64,
    /// Flakes that fell out of the bottom of the region.
    pub fell_out: u64,
    /// Flakes removed at the maximum age.
    pub expired: u64,
    /// Flakes lost to non-finite numbers (should be 0).
    pub lost: u64,
    /// Frames of the wind grid (0: still air; 1: steady).
    pub wind_frames: u32,
    /// Seconds between wind frames (0 without frames in time).
    pub wind_frame_s: f32,
    /// Seconds the wind frames cover before they repeat (0: nothing to repeat); at least
    /// the animation and 1 s before it.
    pub wind_period_s: f32,
    /// Bytes of the wind grid.
    pub wind_bytes: u64,
}

impl Snowfall {
    /// The animation `anim` of the weather `params` over `solid`'s domain, flakes in
    /// `region` (see [`crate::flake_region`]; an axis-aligned box converts with
    /// [`FlakeRegion::from`]), randomness from `seed`.
    ///
    /// `params` may still carry its preset (applied here with [`SnowfallParams::effective`]);
    /// without `anim.rate` or `anim.count` the rate is the preset's
    /// [`AnimationParams::default_rate`], read from `params` before the preset is applied (a
    /// scene's parameters have it applied already, and their `rate` filled in).
    pub fn new(
        solid: &SolidGrid,
        params: &SnowfallParams,
        anim: &AnimationParams,
        region: impl Into<FlakeRegion>,
        seed: u64,
    ) -> Result<Self, SnowfallError> {
        let region = region.into();
        check(solid, params, anim, &region)?;
        let p = params.effective();
        let base = FlakeType::from_cloud(p.cloud_temperature, p.flutter);
        let plan = Plan::new(&base, anim, rate_of(params, anim), &region);
        let fits = plan.expected() <= MAX_FLAKES && plan.births_per_step < u32::MAX as f64;
        if !fits {
            return Err(SnowfallError::Region(format!(
                "{:.3e} flakes expected in the region, more than {MAX_FLAKES:.0e}; lower \
                 snowfall.animation.rate or count, or far",
                plan.expected()
            )));
        }
        let wind = AnimationWind::new(&p, solid, anim.duration, seed);
        Ok(Snowfall {
            flutter_step: FlutterStep::new(&base, plan.dt as f32),
            plan,
            region,
            base,
            size_spread: anim.size_spread as f64,
            wind,
            seed,
        })
    }

    /// What the flakes are made of: the crystal form of the habit (plates and cold plates →
    /// plates; sector plates and dendrites → dendrites; needles and columns → columns), one
    /// crystal's diameter and the cloud's aggregation.
    pub fn form(&self) -> FlakeForm {
        let h = self.base.habit;
        FlakeForm {
            crystal: match h {
                Habit::Plate | Habit::ColdPlate => CrystalForm::Plate,
                Habit::SectorPlate | Habit::Dendrite => CrystalForm::Dendrite,
                Habit::Needle | Habit::Column | Habit::ColdColumn => CrystalForm::Column,
            },
            crystal_diameter: h.crystal_diameter(),
            aggregation: self.base.aggregation,
        }
    }

    /// The cloud's flake type (the median diameter's).
    pub fn flake_type(&self) -> &FlakeType {
        &self.base
    }

    /// The flake type of a flake of diameter `diameter_m` in this snowfall.
    pub fn flake_type_at(&self, diameter_m: f32) -> FlakeType {
        self.base.sized(diameter_m)
    }

    /// The wind the flakes fly through.
    pub fn wind(&self) -> &AnimationWind {
        &self.wind
    }

    /// The region the flakes live in.
    pub fn region(&self) -> FlakeRegion {
        self.region
    }

    /// Flakes expected in the region at once (number density × volume).
    pub fn flakes_in_region(&self) -> f64 {
        self.plan.expected()
    }

    /// Flakes per m³ in the air, in steady state: the haze's density beyond `far`.
    pub fn number_density(&self) -> f64 {
        self.plan.density
    }

    /// Flakes per second per m² of ground.
    pub fn rate(&self) -> f64 {
        self.plan.rate
    }

    /// Mean diameter of the flakes in the air, metres.
    pub fn mean_diameter(&self) -> f64 {
        self.plan.mean_d
    }

    /// Mean square diameter of the flakes in the air, m² (π/4 of it is their mean
    /// cross-section).
    pub fn mean_square_diameter(&self) -> f64 {
        self.plan.mean_d2
    }

    /// Seconds simulated before frame 0 (after the region is filled).
    pub fn pre_roll(&self) -> f64 {
        self.plan.pre_steps as f64 * self.plan.dt
    }

    /// The flakes' maximum age, seconds: how far back a run that starts at a later frame
    /// begins (1.5 × the region's height over the slowest terminal speed).
    pub fn max_age(&self) -> f64 {
        self.plan.max_age_steps as f64 * self.plan.dt
    }

    /// Sub-steps per frame and the sub-step, seconds.
    pub fn steps(&self) -> (u32, f64) {
        (self.plan.n_sub, self.plan.dt)
    }

    /// Frames in the whole animation.
    pub fn frame_count(&self) -> u32 {
        self.plan.frame_count
    }

    /// Calls `each(f, flakes)` for the frames f = `first` ..= `last` in order (just `first`
    /// when `last` < `first`), the flakes at animation time f / fps in birth order; returns
    /// the run's figures. Frame f is the same, byte for byte, whatever `first` and the thread
    /// count. Frames past the animation's end are allowed, but their wind wraps.
    pub fn frames(
        &self,
        first: u32,
        last: u32,
        mask: &CoverMask<'_>,
        mut each: impl FnMut(u32, &[FallingFlake]),
    ) -> AnimationReport {
        let mut run = self.run(first, mask);
        each(first, run.flakes());
        for f in first + 1..=last {
            run.advance();
            each(f, run.flakes());
        }
        run.report()
    }

    /// A run standing at frame `first`: the flakes simulated from the earliest step any of
    /// them could have been born at (see the module documentation), ready to step on.
    pub fn run<'s>(&'s self, first: u32, mask: &'s CoverMask<'s>) -> FrameRun<'s> {
        let target = self.plan.frame_step(first);
        let start = target.saturating_sub(self.plan.max_age_steps);
        let mut run = FrameRun {
            sim: self,
            mask,
            view: mask.view_at(self.plan.time(start)),
            flakes: Vec::new(),
            step: start,
            frame: first,
            out: Vec::new(),
            counts: Counts::default(),
            first,
            frames_seen: 0,
            alive_sum: 0,
            alive_max: 0,
        };
        run.born(start);
        while run.step < target {
            run.step_once();
        }
        run.publish();
        run
    }

    /// The flakes born at global step `s`, in order: at step 0 the air of the region filled
    /// as in steady state first, then at every step those entering at the top.
    fn births(&self, s: u64, out: &mut Vec<Live>) {
        if s == 0 {
            self.fill(out);
        }
        let mut r = rng::stream(self.seed, "snowfall-births", s);
        let n = poisson(&mut r, self.plan.births_per_step);
        let t = self.plan.time(s);
        let region = &self.region;
        for i in 0..n {
            let id = s << 32 | i;
            let mut fr = rng::stream(self.seed, "snowfall-flake", id);
            let z = truncated_normal(&mut fr, SIZE_TRUNCATION);
            let ft = sized(&self.base, self.size_spread, z);
            // At the top, at a random depth within one step's fall (no sheets of births).
            let (u, v, w) = (fr.random::<f32>(), fr.random::<f32>(), fr.random::<f32>());
            let mut x = region.sample_top(u, v);
            x.y -= w * ft.terminal_speed * self.plan.dt as f32;
            out.push(self.newborn(id, s, fr, ft, x, t));
        }
    }

    /// Flake `id` born at step `born` (animation time `t`) at `x`, of type `ft`, moving with
    /// the air at its terminal speed, its flutter drawn from the Ornstein–Uhlenbeck process's
    /// stationary distribution, N(0, σ²) per component, from its own stream `fr`.
    fn newborn(&self, id: u64, born: u64, mut fr: Rng, ft: FlakeType, x: Vec3, t: f32) -> Live {
        let a0 = ft.flutter_sigma * normals3(fr.random(), fr.random());
        Live {
            f: Flake::at_rest_in(x, self.wind.velocity(x, t), &ft, a0),
            ft,
            rng: fr,
            id,
            born,
            fate: Fate::Alive,
        }
    }

    /// The region's air at the start: Poisson many flakes (mean n × volume) at uniformly
    /// random places, each size drawn as the air holds them (the births' log-normal weighted
    /// by 1 / v_T, by rejection with probability v_min / v_T), at rest in the wind with
    /// stationary flutter. Ids have the top bit set, apart from the births'.
    fn fill(&self, out: &mut Vec<Live>) {
        let mut r = rng::stream(self.seed, "snowfall-fill", 0);
        let n = poisson(&mut r, self.plan.expected());
        let t = self.plan.time(0);
        let region = &self.region;
        for i in 0..n {
            let id = 1 << 63 | i;
            let mut fr = rng::stream(self.seed, "snowfall-flake", id);
            let ft = loop {
                let z = truncated_normal(&mut fr, SIZE_TRUNCATION);
                let ft = sized(&self.base, self.size_spread, z);
                if fr.random::<f32>() * ft.terminal_speed <= self.plan.v_min {
                    break ft;
                }
            };
            let (u, v, w) = (fr.random::<f32>(), fr.random::<f32>(), fr.random::<f32>());
            let x = region.sample_volume(u, v, w);
            out.push(self.newborn(id, 0, fr, ft, x, t));
        }
    }

    /// Steps `flake` from global step `s` to `s + 1`, the cover as `view`.
    #[inline]
    fn step_flake(&self, fl: &mut Live, s: u64, mask: &CoverMask<'_>, view: &CoverView) {
        let dt = self.plan.dt as f32;
        let t_mid = self.plan.time(s) + 0.5 * dt;
        let a = fl.f.x;
        let u = self.wind.velocity(a + 0.5 * dt * fl.f.v, t_mid);
        let xi = if fl.ft.flutter_sigma > 0.0 {
            normals3(fl.rng.random(), fl.rng.random())
        } else {
            Vec3::ZERO
        };
        fl.f.step_by(u, &fl.ft, &self.flutter_step, xi);
        let b = fl.f.x;
        fl.fate = if !b.is_finite() {
            Fate::Lost
        } else if let Some(stop) = mask.stop(view, a, b) {
            Fate::Hit(stop)
        } else if b.y < self.region.bottom() {
            Fate::FellOut
        } else if s + 1 - fl.born > self.plan.max_age_steps {
            Fate::Expired
        } else {
            Fate::Alive
        };
        // Round the region's sides (no wind empties it).
        fl.f.x = self.region.wrap(b);
    }

    /// The report's figures that follow from the set-up.
    fn report_base(&self) -> AnimationReport {
        let p = &self.plan;
        let bounds = self.region.bounds();
        AnimationReport {
            first_frame: 0,
            last_frame: 0,
            frame_count: p.frame_count,
            steps_per_frame: p.n_sub,
            step_s: p.dt,
            pre_roll_s: self.pre_roll(),
            max_age_s: self.max_age(),
            steps_simulated: 0,
            rate_per_m2_s: p.rate,
            number_density_per_m3: p.density,
            expected_in_region: p.expected(),
            mean_diameter_m: p.mean_d,
            median_diameter_m: self.base.diameter_m,
            slowest_terminal_speed_m_s: p.v_min,
            crystal_habit: self.base.habit,
            region_min: bounds.min.to_array(),
            region_max: bounds.max.to_array(),
            region_yaw_deg: self.region.yaw_degrees(),
            flakes_born: 0,
            alive_mean: 0.0,
            alive_max: 0,
            hits_snow: 0,
            hits_solid: 0,
            hits_floor: 0,
            fell_out: 0,
            expired: 0,
            lost: 0,
            wind_frames: self.wind.frames() as u32,
            wind_frame_s: self.wind.dt_frame(),
            wind_period_s: self.wind.period(),
            wind_bytes: self.wind.bytes(),
        }
    }
}

/// What happened to the flakes of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Counts {
    born: u64,
    snow: u64,
    solid: u64,
    floor: u64,
    fell_out: u64,
    expired: u64,
    lost: u64,
    steps: u64,
}

/// A run of the animation standing at one frame ([`Snowfall::run`]).
pub struct FrameRun<'s> {
    sim: &'s Snowfall,
    mask: &'s CoverMask<'s>,
    view: CoverView,
    flakes: Vec<Live>,
    /// The global step the flakes are at.
    step: u64,
    frame: u32,
    /// The flakes of `frame` as the renderer takes them.
    out: Vec<FallingFlake>,
    counts: Counts,
    first: u32,
    frames_seen: u64,
    alive_sum: u64,
    alive_max: u64,
}

impl FrameRun<'_> {
    /// The frame the run stands at.
    pub fn frame(&self) -> u32 {
        self.frame
    }

    /// The flakes at this frame, in birth order.
    pub fn flakes(&self) -> &[FallingFlake] {
        &self.out
    }

    /// Steps on to the next frame.
    pub fn advance(&mut self) {
        let target = self.sim.plan.frame_step(self.frame + 1);
        while self.step < target {
            self.step_once();
        }
        self.frame += 1;
        self.publish();
    }

    /// The run's figures so far.
    pub fn report(&self) -> AnimationReport {
        let c = &self.counts;
        AnimationReport {
            first_frame: self.first,
            last_frame: self.frame,
            steps_simulated: c.steps,
            flakes_born: c.born,
            alive_mean: self.alive_sum as f64 / self.frames_seen.max(1) as f64,
            alive_max: self.alive_max,
            hits_snow: c.snow,
            hits_solid: c.solid,
            hits_floor: c.floor,
            fell_out: c.fell_out,
            expired: c.expired,
            lost: c.lost,
            ..self.sim.report_base()
        }
    }

    /// The births of step `s` join the flakes.
    fn born(&mut self, s: u64) {
        let n0 = self.flakes.len();
        self.sim.births(s, &mut self.flakes);
        self.counts.born += (self.flakes.len() - n0) as u64;
    }

    /// All flakes from `step` to `step + 1` in parallel; the stopped ones removed (order
    /// kept), the new step's births added.
    fn step_once(&mut self) {
        let s = self.step;
        let (sim, mask) = (self.sim, self.mask);
        mask.advance(&mut self.view, sim.plan.time(s + 1));
        let view = &self.view;
        self.flakes
            .par_iter_mut()
            .with_min_len(512)
            .for_each(|fl| sim.step_flake(fl, s, mask, view));
        let c = &mut self.counts;
        self.flakes.retain(|fl| {
            match fl.fate {
                Fate::Alive => return true,
                Fate::Hit(Stop::Snow) => c.snow += 1,
                Fate::Hit(Stop::Solid) => c.solid += 1,
                Fate::Hit(Stop::Floor) => c.floor += 1,
                Fate::FellOut => c.fell_out += 1,
                Fate::Expired => c.expired += 1,
                Fate::Lost => c.lost += 1,
            }
            false
        });
        c.steps += 1;
        self.step = s + 1;
        self.born(s + 1);
    }

    /// The flakes as the renderer takes them, for the frame just reached.
    fn publish(&mut self) {
        let (s, dt) = (self.step, self.sim.plan.dt);
        self.flakes
            .par_iter()
            .with_min_len(1024)
            .map(|fl| FallingFlake {
                id: fl.id,
                position: fl.f.x,
                velocity: fl.f.v,
                diameter: fl.ft.diameter_m,
                age: ((s - fl.born) as f64 * dt) as f32,
            })
            .collect_into_vec(&mut self.out);
        let n = self.out.len() as u64;
        self.frames_seen += 1;
        self.alive_sum += n;
        self.alive_max = self.alive_max.max(n);
    }
}

/// The flakes per second per m² of `anim`: its `rate`, else the preset's default (read from
/// `params` before the preset is applied).
fn rate_of(params: &SnowfallParams, anim: &AnimationParams) -> f64 {
    anim.rate
        .unwrap_or_else(|| AnimationParams::default_rate(params.preset)) as f64
}

/// Refuses what accumulate refuses (out-of-range parameters, paths relative to
/// `[snowfall]`; a grid that does not match its labels or is too large to index), an
/// out-of-range animation table and a region that is empty or not finite.
fn check(
    solid: &SolidGrid,
    params: &SnowfallParams,
    anim: &AnimationParams,
    region: &FlakeRegion,
) -> Result<(), SnowfallError> {
    crate::accumulate::check_inputs(solid, params)?;
    let mut c = Checker::new();
    c.within("animation", |c| anim.check(c));
    if !c.is_ok() {
        return Err(SnowfallError::Params(c.found));
    }
    if !region.is_valid() {
        return Err(SnowfallError::Region(format!(
            "the flakes' region {region:?} is empty or not finite"
        )));
    }
    Ok(())
}

/// Memory the animation needs over the domain of `spec` for the weather `params` (its preset
/// applied here), `anim` and `region`: the flakes (the expected count and 10 % for the
/// Poisson numbers, each simulated and handed out), the wind frames (cells × 3 B × frames)
/// and the cover mask's bit grids.
pub fn estimate_memory(
    spec: &GridSpec,
    params: &SnowfallParams,
    anim: &AnimationParams,
    region: impl Into<FlakeRegion>,
) -> MemoryEstimate {
    let p = params.effective();
    let base = FlakeType::from_cloud(p.cloud_temperature, p.flutter);
    let plan = Plan::new(&base, anim, rate_of(params, anim), &region.into());
    let per_flake = (std::mem::size_of::<Live>() + std::mem::size_of::<FallingFlake>()) as f64;
    let flakes = (1.1 * plan.expected() * per_flake).min(u64::MAX as f64 / 2.0) as u64;
    let wind = animation_wind::estimate_bytes(spec, &p, anim.duration);
    // Solid, first, last and the stepping view: four bits per voxel.
    let mask = 4 * (spec.dims.len() as u64).div_ceil(64) * 8;
    MemoryEstimate::new(
        "snowfall animation: flakes and wind frames",
        flakes + wind + mask,
        "a lower snowfall.animation.rate or count, a shorter far or duration",
    )
}

/// The number of flakes the animation's region holds on average (what its time per frame
/// grows with).
pub fn expected_flakes(
    params: &SnowfallParams,
    anim: &AnimationParams,
    region: impl Into<FlakeRegion>,
) -> f64 {
    let p = params.effective();
    let base = FlakeType::from_cloud(p.cloud_temperature, p.flutter);
    Plan::new(&base, anim, rate_of(params, anim), &region.into()).expected()
}

/// A Poisson number of mean `mean`: multiplication of uniforms below 10 (Knuth, TAOCP vol.
/// 2, 3.4.1), above it the transformed rejection with squeeze PTRS (Hörmann 1993,
/// "The transformed rejection method for generating Poisson random variables", Insurance:
/// Mathematics and Economics 12, 39–45).
pub fn poisson(r: &mut Rng, mean: f64) -> u64 {
    if mean.is_nan() || mean <= 0.0 {
        return 0;
    }
    if mean < 10.0 {
        let limit = (-mean).exp();
        let (mut k, mut prod) = (0u64, r.random::<f64>());
        while prod > limit {
            k += 1;
            prod *= r.random::<f64>();
        }
        return k;
    }
    let smu = mean.sqrt();
    let b = 0.931 + 2.53 * smu;
    let a = -0.059 + 0.02483 * b;
    let inv_alpha = 1.1239 + 1.1328 / (b - 3.4);
    let v_r = 0.9277 - 3.6224 / (b - 2.0);
    let ln_mu = mean.ln();
    loop {
        let u = r.random::<f64>() - 0.5;
        let v = r.random::<f64>();
        let us = 0.5 - u.abs();
        let k = ((2.0 * a / us + b) * u + mean + 0.43).floor();
        if us >= 0.07 && v <= v_r {
            return k as u64;
        }
        if k < 0.0 || (us < 0.013 && v > us) {
            continue;
        }
        let lhs = (v * inv_alpha / (a / (us * us) + b)).ln();
        if lhs <= -mean + k * ln_mu - ln_factorial(k) {
            return k as u64;
        }
    }
}

/// ln k! (exact sums below 10, Stirling's series with three terms above: error < 10⁻¹⁰).
fn ln_factorial(k: f64) -> f64 {
    if k < 10.0 {
        (2..=k as u64).map(|i| (i as f64).ln()).sum()
    } else {
        let inv = 1.0 / k;
        (k + 0.5) * k.ln() - k + 0.5 * (std::f64::consts::TAU).ln() + inv / 12.0
            - inv.powi(3) / 360.0
            + inv.powi(5) / 1260.0
    }
}

/// A standard normal number truncated to ±`limit` (Box–Muller, the rejected redrawn).
fn truncated_normal(r: &mut Rng, limit: f64) -> f64 {
    loop {
        let u1 = 1.0 - r.random::<f64>(); // (0, 1]
        let u2 = r.random::<f64>();
        let z = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
        if z.abs() <= limit {
            return z;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poisson_has_its_mean_and_variance() {
        for mean in [0.3f64, 4.0, 12.0, 250.0, 5000.0] {
            let mut r = rng::stream(3, "test", mean.to_bits());
            let n = 20000;
            let xs: Vec<f64> = (0..n).map(|_| poisson(&mut r, mean) as f64).collect();
            let m = xs.iter().sum::<f64>() / n as f64;
            let var = xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64;
            // Standard error of the mean √(μ/n); of the variance about μ √(2/n).
            assert!(
                (m - mean).abs() < 4.0 * (mean / n as f64).sqrt(),
                "{mean}: mean {m}"
            );
            assert!(
                (var - mean).abs() < 0.06 * mean + 0.02,
                "{mean}: variance {var}"
            );
        }
        assert_eq!(poisson(&mut rng::stream(1, "test", 0), 0.0), 0);
        // ln 10! by the series against the product.
        let exact: f64 = (2..=10).map(|i| (i as f64).ln()).sum();
        assert!((ln_factorial(10.0) - exact).abs() < 1e-10);
    }

    #[test]
    fn density_is_the_rate_over_each_size_class_speed() {
        let base = FlakeType::from_cloud(-2.0, 1.0);
        let region = FlakeRegion::aligned(snowscape_core::Aabb::new(
            Vec3::ZERO,
            Vec3::new(4.0, 3.0, 2.0),
        ));
        let one = AnimationParams {
            size_spread: 0.0,
            ..Default::default()
        };
        let p = Plan::new(&base, &one, 300.0, &region);
        // One size: n = R / v_T exactly, its diameter the cloud's.
        assert!((p.density - 300.0 / base.terminal_speed as f64).abs() < 1e-3 * p.density);
        assert!((p.mean_d - base.diameter_m as f64).abs() < 1e-9);
        assert_eq!((p.n_sub, p.dt), (3, 1.0 / 72.0));
        // Maximum age: 1.5 × 3 m / v_T, rounded up to whole frames; 1 s of spin-up.
        let age = p.max_age_steps as f64 * p.dt;
        let want = 1.5 * 3.0 / base.terminal_speed as f64;
        assert!(age >= want && age < want + 1.0 / 24.0, "{age} vs {want}");
        assert!((p.pre_steps as f64 * p.dt - 1.0).abs() < 1e-9);
        // A spread of sizes: more flakes in the air than R / ⟨v⟩ (slow ones linger), and
        // the count mode inverts the rate mode.
        let spread = AnimationParams::default();
        let q = Plan::new(&base, &spread, 300.0, &region);
        assert!(q.density > p.density && q.v_min < base.terminal_speed);
        let counted = AnimationParams {
            count: Some((q.expected().round()) as u32),
            ..Default::default()
        };
        let c = Plan::new(&base, &counted, 1.0, &region);
        // (Up to the count's rounding to a whole flake.)
        assert!((c.rate - 300.0).abs() < 300.0 / q.expected(), "{}", c.rate);
    }
}
