//! The wind the animation's flakes fly through: the accumulation's vortex field and wind
//! grid, but with frames for the whole animation (no repeat on screen) and defined beyond
//! the domain.
//!
//! Promises:
//!
//! - **No loop within the animation.** The accumulation's grid ([`WindGridOptions::for_wind`])
//!   covers one period of 4.8 s and wraps, which flakes on screen would show as a repeating
//!   gust. Here the same options get as many frames as cover the animation and [`LEAD`]
//!   seconds before it: wind time is animation time + [`LEAD`], so from 1 s before frame 0 to
//!   the end the field is continuous and never repeats. Anything earlier (a run of
//!   `--frames A..B` starts up to the flakes' maximum age before A, which may reach before
//!   the 1 s spin-up) wraps around the same frames: there the flakes only need a statistically
//!   steady wind, and no flake on screen at frame 0 has felt the wrap in its last second (ten
//!   or more drag times τ = v_T / g). Memory therefore grows with the duration only:
//!   cells × (3 B × frames + 12 B for the mean).
//!   The same seed gives the accumulation's field, frame for frame, over its first period.
//! - **Inside the domain**: [`WindGrid::sample`], trilinear in space and linear between
//!   frames, so the flakes see a smooth wind that flows around the obstacles.
//! - **Outside the domain** (the flakes' region is much larger than the simulated domain):
//!   the free mean wind [`VortexField::mean_velocity`] (the boundary layer over the ground, no
//!   obstacles) plus the vortex part of the grid, [`WindGrid::vortex_at`], read at the
//!   position wrapped into the domain horizontally (the domain tiles the plane, as the cover
//!   beyond it does) with the height clamped to the domain's (above the top, the top cells'
//!   eddies).
//! - Still air (no mean wind, no vortex element) has no grid: the velocity is zero.

use crate::wind::VortexField;
use crate::wind_grid::{WindGrid, WindGridOptions};
use glam::Vec3;
use snowscape_core::{Aabb, GridSpec, SolidGrid};
use snowscape_params::SnowfallParams;

/// Seconds of continuous wind before animation time 0 (the wrap lies before it).
pub const LEAD: f32 = 1.0;

/// The wind of one animation: its grid (none in still air), the free field's mean wind and
/// the domain the grid covers.
#[derive(Clone, Debug)]
pub struct AnimationWind {
    grid: Option<WindGrid>,
    /// The field after sampling: its mean wind and boundary layer are the free air's.
    field: VortexField,
    /// The solid grid's domain, which the grid covers and which tiles the plane.
    domain: Aabb,
}

impl AnimationWind {
    /// The wind of `params` (with its preset applied) over `solid`'s domain for an
    /// animation of `duration` seconds, eddies seeded by `seed` (the accumulation's seed
    /// gives the accumulation's field).
    pub fn new(params: &SnowfallParams, solid: &SolidGrid, duration: f32, seed: u64) -> Self {
        let p = params.effective();
        let mut field = VortexField::for_solid(&p, solid, seed);
        let grid = options(&solid.spec, &p, &field, duration)
            .map(|opt| WindGrid::build(&mut field, solid, &opt));
        AnimationWind {
            grid,
            field,
            domain: solid.spec.bounds(),
        }
    }

    /// Air velocity at `p` at animation time `t` (seconds; negative in the pre-roll).
    #[inline]
    pub fn velocity(&self, p: Vec3, t: f32) -> Vec3 {
        let Some(g) = &self.grid else {
            return Vec3::ZERO;
        };
        let t_wind = t + LEAD;
        let d = &self.domain;
        if p.cmpge(d.min).all() && p.cmplt(d.max).all() {
            return g.sample(p, t_wind);
        }
        // Into the domain's tile (floor, not fmod: this runs per flake per step; a result
        // on the far face by rounding reads the edge cells, as the clamp would).
        let size = d.max - d.min;
        let wrap = |x: f32, lo: f32, w: f32| {
            let r = (x - lo) / w;
            lo + (r - r.floor()) * w
        };
        let q = Vec3::new(
            wrap(p.x, d.min.x, size.x),
            p.y.clamp(d.min.y, d.max.y),
            wrap(p.z, d.min.z, size.z),
        );
        self.field.mean_velocity(p) + g.vortex_at(q, t_wind)
    }

    /// The sampled grid, none in still air.
    pub fn grid(&self) -> Option<&WindGrid> {
        self.grid.as_ref()
    }

    /// Frames in the grid (0 in still air, 1 for a steady wind).
    pub fn frames(&self) -> usize {
        self.grid.as_ref().map_or(0, |g| g.frames.len())
    }

    /// The time the frames cover before they wrap, seconds (0 for still air or a steady
    /// wind, which has nothing to repeat).
    pub fn period(&self) -> f32 {
        match &self.grid {
            Some(g) if g.frames.len() > 1 => g.dt_frame * g.frames.len() as f32,
            _ => 0.0,
        }
    }

    /// Seconds between frames (0 without frames in time).
    pub fn dt_frame(&self) -> f32 {
        match &self.grid {
            Some(g) if g.frames.len() > 1 => g.dt_frame,
            _ => 0.0,
        }
    }

    /// Bytes the grid holds: 3 per cell per frame, the f32 mean and the flags.
    pub fn bytes(&self) -> u64 {
        self.grid.as_ref().map_or(0, |g| {
            let cells = g.spec.dims.len() as u64;
            cells * (3 * g.frames.len() as u64 + 12 + 1)
        })
    }
}

/// The grid options of the animation's wind, none in still air: the accumulation's
/// ([`WindGridOptions::for_wind`], frames as far apart as the wind at the top carries the
/// eddies one cell) with frames for [`LEAD`] + `duration` seconds and two more (linear
/// interpolation reads the next frame; rounding), or one frame for a steady field.
fn options(
    spec: &GridSpec,
    p: &SnowfallParams,
    field: &VortexField,
    duration: f32,
) -> Option<WindGridOptions> {
    // As the accumulation's `sample_wind`: no grid in still air.
    if p.wind.length() < 1e-6 && !field.is_unsteady() {
        return None;
    }
    let u = field.mean_velocity(spec.origin + spec.size() * Vec3::new(0.5, 1.0, 0.5));
    let mut opt = WindGridOptions::for_wind(spec, Vec3::new(u.x, 0.0, u.z).length());
    opt.frames = if field.is_unsteady() {
        frames_for(duration, opt.dt_frame)
    } else {
        1
    };
    Some(opt)
}

/// Frames covering [`LEAD`] + `duration` seconds at `dt_frame` without a wrap: the last
/// time read, LEAD + duration, lies between two frames below the last index.
fn frames_for(duration: f32, dt_frame: f32) -> usize {
    ((LEAD + duration) / dt_frame).ceil() as usize + 2
}

/// Bytes the animation's wind grid will hold over the domain of `spec` for `params` (with
/// its preset applied) and `duration` seconds (an upper bound: an unsteady field assumed
/// unless the air is still and has no vortex elements), for the memory guard.
pub fn estimate_bytes(spec: &GridSpec, params: &SnowfallParams, duration: f32) -> u64 {
    let p = params.effective();
    let eddies = p.turbulence > 0.0 || !p.vortex.is_empty();
    if p.wind.length() < 1e-6 && !eddies {
        return 0;
    }
    let u = Vec3::new(p.wind.x, 0.0, p.wind.z).length();
    let mut opt = WindGridOptions::for_wind(spec, u);
    // Shedding makes any wind unsteady (when there are obstacles).
    opt.frames = frames_for(duration, opt.dt_frame);
    opt.bytes(spec)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testbed::ground;

    #[test]
    fn frames_cover_the_animation_and_the_lead_without_a_wrap() {
        for (duration, dt) in [(4.0f32, 0.1f32), (10.0, 0.4), (0.5, 0.25), (600.0, 0.1)] {
            let n = frames_for(duration, dt);
            // The last time read, LEAD + duration, interpolates frames f0 and f0 + 1 < n.
            let f0 = ((LEAD + duration) / dt).floor() as usize;
            assert!(f0 + 1 < n, "{duration} s at {dt}: {n} frames");
            assert!(n as f32 * dt <= LEAD + duration + 3.0 * dt);
        }
    }

    #[test]
    fn outside_the_domain_the_free_mean_wind_plus_the_domain_eddies() {
        let solid = ground(Vec3::new(1.2, 0.8, 1.2), 0.04, 0.08);
        let params = SnowfallParams {
            wind: Vec3::new(1.5, 0.0, 0.5),
            roughness: 0.02,
            turbulence: 0.5,
            ..Default::default()
        };
        let w = AnimationWind::new(&params, &solid, 2.0, 4);
        let g = w.grid().expect("a grid");
        assert!(g.frames.len() > 1 && w.period() >= LEAD + 2.0);
        let p_in = Vec3::new(0.3, 0.4, 0.7);
        let t = 0.37;
        // Inside: the grid, read at wind time t + LEAD.
        assert_eq!(w.velocity(p_in, t), g.sample(p_in, t + LEAD));
        // Three tiles east and one north, at the same height above the same ground.
        let p_out = p_in + Vec3::new(3.0 * 1.2, 0.0, -1.2);
        let eddy = w.velocity(p_out, t) - w.field.mean_velocity(p_out);
        let eddy_in = g.sample(p_in, t + LEAD) - g.mean_at(p_in);
        assert!((eddy - eddy_in).length() < 1e-4, "{eddy} vs {eddy_in}");
        // Far above: the free boundary layer (its cap, 1.5 U) and the top cells' eddies.
        let high = Vec3::new(0.3, 5.0, 0.7);
        let top = Vec3::new(0.3, 0.8, 0.7);
        let v = w.velocity(high, t);
        let expect = w.field.mean_velocity(high) + g.vortex_at(top, t + LEAD);
        assert!((v - expect).length() < 1e-5, "{v} vs {expect}");
        assert!((w.field.mean_velocity(high).x - 1.5 * 1.5).abs() < 1e-4);
        // The vortex part is the eddies: present somewhere and bounded.
        assert!(g.vortex_at(p_in, t + LEAD).length() < 5.0);
    }

    #[test]
    fn still_air_has_no_grid() {
        let solid = ground(Vec3::new(0.4, 0.4, 0.4), 0.04, 0.08);
        let w = AnimationWind::new(&SnowfallParams::default(), &solid, 2.0, 1);
        assert!(w.grid().is_none() && w.frames() == 0 && w.bytes() == 0);
        assert_eq!(w.velocity(Vec3::new(9.0, 3.0, -7.0), 1.0), Vec3::ZERO);
        assert_eq!(
            estimate_bytes(&solid.spec, &SnowfallParams::default(), 2.0),
            0
        );
    }
}
