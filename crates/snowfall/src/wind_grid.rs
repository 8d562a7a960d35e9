//! The vortex field sampled onto a coarse grid per time step, with obstacles, for fast lookup.
//!
//! Evaluating every vortex element for every flake at every step is too slow, so the field is
//! sampled once per frame onto a coarse grid (cells of a few voxels) and flakes read it by
//! trilinear interpolation (one lookup, eight cells).
//!
//! Obstacles: the **mean wind** is solved around them to a steady state ([`crate::flow`]:
//! it slows in front of a wall, speeds up over it, separates into a bubble of reverse flow
//! behind it and reattaches downstream, passes partly through screens, and keeps a log
//! profile over rough ground), so the air passes around a post instead of vanishing into it. The **vortex part** of each
//! frame is zeroed inside solid cells and its component into a neighbouring solid removed.
//! Flakes never tunnel through an object whatever the wind: collisions are tested on the fine
//! voxel grid (see `transport`).
//!
//! Frames cover one period of the wind (after a spin-up, so the shed vortices have
//! developed); time wraps around the period, so a long snowfall sees a statistically steady
//! wind (the snowfall animation asks for as many frames as its length needs instead, so its
//! wind does not repeat on screen). A steady field (no vortex elements) has one frame. Frames are as far apart as lets
//! the eddies, carried by the mean wind, move one coarse cell (0.1 to 0.4 s), while the field
//! itself is always advanced in steps of at most [`FIELD_STEP`]. Each frame is stored as one
//! signed byte per component with a per-axis scale, so the frames a flight reads stay in
//! cache (the lookups are most of a flight's cost). The projected mean wind is kept as well
//! (f32 per cell), so the vortex part of a frame can be read on its own (the animation's
//! flakes beyond the domain see the free mean wind plus the domain's eddies).

use crate::flow::{FlowCells, MAX_STEPS, MeanFlow, coarse_spec, solve_mean_flow};

/// The falling flakes' wind is steady enough at a largest change of 5 × 10⁻³ of the wind
/// per step (half the steps of drifting's 10⁻³; the flakes' own flutter and eddies are
/// larger).
const FLAKES_STEADY: f32 = 5.0e-3;
use crate::wind::VortexField;
use glam::{Vec3, Vec3A};
use rayon::prelude::*;
use snowscape_core::{GridSpec, SolidGrid};

/// The wind on a coarse grid: one velocity per cell centre per frame.
#[derive(Clone, Debug)]
pub struct WindGrid {
    /// Where the coarse cells are.
    pub spec: GridSpec,
    /// Time between frames, seconds.
    pub dt_frame: f32,
    /// Velocities per frame, C order over `spec.dims`, quantised to one byte per component:
    /// velocity = `scales[f]` × the integers, component by component (a quarter of the bytes
    /// of f32, so the frames a flight reads stay in cache; the step is 1/127 of the frame's
    /// fastest wind along that axis, rounding errs by at most half of it).
    pub frames: Vec<Vec<[i8; 3]>>,
    /// Metres per second per quantisation step, per frame and axis.
    pub scales: Vec<Vec3>,
    /// The projected mean wind per cell (C order over `spec.dims`, zero in solid cells): the
    /// part of every frame that does not change in time, so a frame less this is its vortex
    /// part ([`WindGrid::vortex_at`]).
    pub mean: Vec<Vec3>,
    /// Solid flag per coarse cell.
    pub solid: Vec<bool>,
    /// Relative divergence of the projected mean wind (max |div| / max |u| per cell), a check.
    pub projection_residual: f32,
    /// The solved mean flow itself (drifting starts its own solves from it).
    pub flow: MeanFlow,
    /// 1 / `spec.voxel`.
    inv_cell: f32,
}

/// How finely and for how long the wind is sampled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindGridOptions {
    /// Coarse cell edge, metres.
    pub cell: f32,
    /// Frames per period (for an unsteady field).
    pub frames: usize,
    /// Time between frames, seconds.
    pub dt_frame: f32,
    /// Time the field runs before the first frame, seconds.
    pub spin_up: f32,
}

/// The longest step the vortex field is advanced by between or within frames, seconds.
pub const FIELD_STEP: f32 = 0.1;
/// The wind's period: the time its frames cover, seconds.
pub const PERIOD: f32 = 4.8;
/// About the most cells of the wind grid.
const MAX_CELLS: f32 = 60_000.0;
/// Shortest and longest time between frames, seconds.
const FRAME_DT: (f32, f32) = (0.1, 0.4);

impl WindGridOptions {
    /// Defaults for a domain: cells of at least 3 voxels, at most 48 along the longest side
    /// or, where that is finer, about 60 000 in all (a long thin domain, a fence's fetch,
    /// gets more along its length rather than cells taller than the fence), 48 frames of 0.1 s (the
    /// most frames [`WindGridOptions::for_wind`] gives, so [`WindGridOptions::bytes`] of
    /// these bounds its grids), 2 s of spin-up.
    pub fn for_domain(spec: &GridSpec) -> Self {
        let v = spec.size();
        let by_side = v.max_element() / 48.0;
        let by_count = (v.x * v.y * v.z / MAX_CELLS).cbrt();
        Self {
            cell: (3.0 * spec.voxel).max(by_side.min(by_count)),
            frames: (PERIOD / FRAME_DT.0).round() as usize,
            dt_frame: FRAME_DT.0,
            spin_up: 2.0,
        }
    }

    /// [`WindGridOptions::for_domain`] with frames as far apart as lets the wind's eddies,
    /// carried by the mean wind at speed `u_carry` (m/s), move at most one cell from one
    /// frame to the next (0.1 to 0.4 s; a flight reads the frame it is in, so this matches
    /// the frames' error in time to the cells' in space), over a period of [`PERIOD`].
    pub fn for_wind(spec: &GridSpec, u_carry: f32) -> Self {
        let o = Self::for_domain(spec);
        let dt_frame = if u_carry > 0.0 {
            (o.cell / u_carry).clamp(FRAME_DT.0, FRAME_DT.1)
        } else {
            FRAME_DT.1
        };
        Self {
            frames: ((PERIOD / dt_frame).round() as usize).max(1),
            dt_frame,
            ..o
        }
    }

    /// Bytes the grid holds.
    pub fn bytes(&self, spec: &GridSpec) -> u64 {
        let d = coarse_spec(spec, self.cell).dims;
        // i8 frames, plus the f32 frame being sampled and the projected mean, flags; and the
        // mean flow's solve (faces, weights, stencils, the pressure equation's tables, the
        // kept solution: about 320 bytes a cell).
        (d.len() as u64) * (3 * self.frames as u64 + 12 * 2 + 40 + 320)
    }
}

impl WindGrid {
    /// Samples `field` (advancing it) over `solid`'s domain.
    pub fn build(field: &mut VortexField, solid: &SolidGrid, opt: &WindGridOptions) -> WindGrid {
        // The mean wind, solved over the obstacles to its steady state (`flow`).
        let flow_cells = FlowCells::from_solid(solid, opt.cell, &field.open_fraction);
        let spec = flow_cells.spec;
        let d = spec.dims;
        let flow = solve_mean_flow(
            &flow_cells,
            &field.flow_boundary,
            None,
            MAX_STEPS,
            FLAKES_STEADY,
        );
        let projection_residual = flow.divergence;
        // The solver's wind is horizontal at the top; a vertical mean wind rides on it.
        let lift = Vec3::new(0.0, field.mean.y, 0.0);
        let cells = flow_cells.solid;
        let mean: Vec<Vec3> = flow
            .velocity
            .iter()
            .zip(&cells)
            .map(|(&u, &s)| if s { Vec3::ZERO } else { u + lift })
            .collect();
        let steady = !field.is_unsteady();
        let n_frames = if steady { 1 } else { opt.frames.max(1) };
        // The field advances in steps of at most FIELD_STEP, whatever the frames' spacing.
        let advance = |field: &mut VortexField, dt: f32| {
            let n = (dt / FIELD_STEP).ceil().max(1.0);
            for _ in 0..n as usize {
                field.step(dt / n);
            }
        };
        if !steady {
            advance(field, opt.spin_up);
        }
        let mut frames: Vec<Vec<[i8; 3]>> = Vec::with_capacity(n_frames);
        let mut scales = Vec::with_capacity(n_frames);
        for f in 0..n_frames {
            if f > 0 {
                advance(field, opt.dt_frame);
            }
            let frame: Vec<Vec3> = (0..d.len())
                .into_par_iter()
                .map(|c| {
                    if cells[c] {
                        return Vec3::ZERO;
                    }
                    let (i, j, k) = d.coords(c);
                    let mut u = field.vortex_velocity(spec.center(i, j, k));
                    // Remove the component that would blow into a neighbouring solid.
                    let mut n = Vec3::ZERO;
                    for (di, dj, dk) in NEIGHBOURS {
                        let (a, b, e) = (i as i64 + di, j as i64 + dj, k as i64 + dk);
                        if a >= 0
                            && b >= 0
                            && e >= 0
                            && (a as usize) < d.nx
                            && (b as usize) < d.ny
                            && (e as usize) < d.nz
                        {
                            if cells[d.index(a as usize, b as usize, e as usize)] {
                                n += Vec3::new(di as f32, dj as f32, dk as f32);
                            }
                        } else if dj < 0 {
                            n += Vec3::NEG_Y;
                        }
                    }
                    if n != Vec3::ZERO {
                        let n = n.normalize();
                        let un = u.dot(n);
                        if un > 0.0 {
                            u -= un * n;
                        }
                    }
                    mean[c] + u
                })
                .collect();
            // Quantised as it is made, so only one f32 frame is ever held.
            let u_max = frame.iter().fold(Vec3::ZERO, |m, u| m.max(u.abs()));
            let scale = Vec3::select(u_max.cmpgt(Vec3::ZERO), u_max / 127.0, Vec3::ONE);
            frames.push(
                frame
                    .into_iter()
                    .map(|u| (u / scale).round().to_array().map(|c| c as i8))
                    .collect(),
            );
            scales.push(scale);
        }
        WindGrid {
            inv_cell: 1.0 / spec.voxel,
            spec,
            dt_frame: opt.dt_frame,
            frames,
            scales,
            mean,
            solid: cells,
            projection_residual,
            flow,
        }
    }

    /// The frame index at time `t` (wrapping around the period).
    #[inline]
    pub fn frame_at(&self, t: f32) -> usize {
        let n = self.frames.len();
        if n == 1 {
            0
        } else {
            let s = t / self.dt_frame;
            if s >= 0.0 {
                // Truncation is the floor here (and no call into libm).
                (s as u64 % n as u64) as usize
            } else {
                (s.floor() as i64).rem_euclid(n as i64) as usize
            }
        }
    }

    /// Asks the memory system for the cells [`WindGrid::sample_frame`] would read at `p` in
    /// frame `f` (a hint only: no effect on any value).
    #[inline]
    pub fn prefetch(&self, p: Vec3, f: usize) {
        let d = self.spec.dims;
        let q = (p - self.spec.origin) * self.inv_cell - Vec3::splat(0.5);
        let clamp = |x: f32, n: usize| x.clamp(0.0, (n - 1) as f32);
        let i0 = (clamp(q.x, d.nx) as usize).min(d.nx - 2);
        let j0 = (clamp(q.y, d.ny) as usize).min(d.ny - 2);
        let k0 = (clamp(q.z, d.nz) as usize).min(d.nz - 2);
        let u = &self.frames[f];
        for (di, dj) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
            prefetch_line(&u[((i0 + di) * d.ny + j0 + dj) * d.nz + k0]);
        }
    }

    /// The lower corner of the eight cells around `p` and its trilinear weights (positions
    /// outside clamp to the edge cells): the one lookup of [`WindGrid::sample_frame`],
    /// [`WindGrid::mean_at`] and [`WindGrid::vortex_at`].
    #[inline(always)]
    fn cell(&self, p: Vec3) -> ((usize, usize, usize), Vec3) {
        let d = self.spec.dims;
        let q = (p - self.spec.origin) * self.inv_cell - Vec3::splat(0.5);
        let clamp = |x: f32, n: usize| x.clamp(0.0, (n - 1) as f32);
        let q = Vec3::new(clamp(q.x, d.nx), clamp(q.y, d.ny), clamp(q.z, d.nz));
        let i0 = (q.x as usize).min(d.nx - 2);
        let j0 = (q.y as usize).min(d.ny - 2);
        let k0 = (q.z as usize).min(d.nz - 2);
        ((i0, j0, k0), q - Vec3::new(i0 as f32, j0 as f32, k0 as f32))
    }

    /// Trilinear velocity at `p` in frame `f` (positions outside clamp to the edge cells).
    #[inline]
    pub fn sample_frame(&self, p: Vec3, f: usize) -> Vec3 {
        let d = self.spec.dims;
        let ((i0, j0, k0), t) = self.cell(p);
        let u = &self.frames[f];
        // The lerps four-wide (SIMD lanes), the corners' bytes converted one by one.
        let at = |i: usize, j: usize, k: usize| {
            let [a, b, c] = u[(i * d.ny + j) * d.nz + k];
            Vec3A::new(a as f32, b as f32, c as f32)
        };
        let lerp = |a: Vec3A, b: Vec3A, w: f32| a + (b - a) * w;
        let x00 = lerp(at(i0, j0, k0), at(i0 + 1, j0, k0), t.x);
        let x01 = lerp(at(i0, j0, k0 + 1), at(i0 + 1, j0, k0 + 1), t.x);
        let x10 = lerp(at(i0, j0 + 1, k0), at(i0 + 1, j0 + 1, k0), t.x);
        let x11 = lerp(at(i0, j0 + 1, k0 + 1), at(i0 + 1, j0 + 1, k0 + 1), t.x);
        self.scales[f] * Vec3::from(lerp(lerp(x00, x01, t.z), lerp(x10, x11, t.z), t.y))
    }

    /// Trilinear velocity at `p` and time `t`, linear between frames.
    pub fn sample(&self, p: Vec3, t: f32) -> Vec3 {
        let n = self.frames.len();
        if n == 1 {
            return self.sample_frame(p, 0);
        }
        let s = t / self.dt_frame;
        let f0 = (s.floor() as i64).rem_euclid(n as i64) as usize;
        let w = s - s.floor();
        self.sample_frame(p, f0)
            .lerp(self.sample_frame(p, (f0 + 1) % n), w)
    }
}

impl WindGrid {
    /// Trilinear projected mean wind ([`WindGrid::mean`]) at `p` (positions outside clamp to
    /// the edge cells, as [`WindGrid::sample_frame`] does, with the same weights).
    pub fn mean_at(&self, p: Vec3) -> Vec3 {
        let d = self.spec.dims;
        let ((i0, j0, k0), t) = self.cell(p);
        let at = |i: usize, j: usize, k: usize| self.mean[(i * d.ny + j) * d.nz + k];
        let x00 = at(i0, j0, k0).lerp(at(i0 + 1, j0, k0), t.x);
        let x01 = at(i0, j0, k0 + 1).lerp(at(i0 + 1, j0, k0 + 1), t.x);
        let x10 = at(i0, j0 + 1, k0).lerp(at(i0 + 1, j0 + 1, k0), t.x);
        let x11 = at(i0, j0 + 1, k0 + 1).lerp(at(i0 + 1, j0 + 1, k0 + 1), t.x);
        x00.lerp(x01, t.z).lerp(x10.lerp(x11, t.z), t.y)
    }

    /// The vortex part of the wind at `p` and time `t`: [`WindGrid::sample`] less
    /// [`WindGrid::mean_at`] (up to the frames' byte quantisation), the cell and its weights
    /// worked out once for the two frames and the mean.
    pub fn vortex_at(&self, p: Vec3, t: f32) -> Vec3 {
        let d = self.spec.dims;
        let ((i0, j0, k0), w) = self.cell(p);
        let (sx, sy) = (d.ny * d.nz, d.nz);
        let base = i0 * sx + j0 * sy + k0;
        let corners = [0, sx, sy, sx + sy].map(|o| base + o);
        // Trilinear over the eight cells, `at(c)` the value at cell index c.
        let tri = |at: &dyn Fn(usize) -> Vec3A| {
            let [c00, c10, c01, c11] = corners;
            let lerp = |a: Vec3A, b: Vec3A, t: f32| a + (b - a) * t;
            let x00 = lerp(at(c00), at(c10), w.x);
            let x01 = lerp(at(c00 + 1), at(c10 + 1), w.x);
            let x10 = lerp(at(c01), at(c11), w.x);
            let x11 = lerp(at(c01 + 1), at(c11 + 1), w.x);
            lerp(lerp(x00, x01, w.z), lerp(x10, x11, w.z), w.y)
        };
        let frame = |f: usize| {
            let u = &self.frames[f];
            let v = tri(&|c| {
                let [a, b, e] = u[c];
                Vec3A::new(a as f32, b as f32, e as f32)
            });
            self.scales[f] * Vec3::from(v)
        };
        let n = self.frames.len();
        let u = if n == 1 {
            frame(0)
        } else {
            let s = t / self.dt_frame;
            let f0 = (s.floor() as i64).rem_euclid(n as i64) as usize;
            frame(f0).lerp(frame((f0 + 1) % n), s - s.floor())
        };
        u - Vec3::from(tri(&|c| Vec3A::from(self.mean[c])))
    }
}

/// Prefetches the cache line holding `x` (a hint; never faults).
#[inline(always)]
#[allow(unsafe_code)]
fn prefetch_line<T>(x: &T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch of a valid reference's address has no effect but on caches.
    unsafe {
        core::arch::x86_64::_mm_prefetch::<{ core::arch::x86_64::_MM_HINT_T0 }>(
            (x as *const T).cast::<i8>(),
        );
    }
}

const NEIGHBOURS: [(i64, i64, i64); 6] = [
    (-1, 0, 0),
    (1, 0, 0),
    (0, -1, 0),
    (0, 1, 0),
    (0, 0, -1),
    (0, 0, 1),
];

#[cfg(test)]
mod tests {
    use super::*;
    use snowscape_core::Grid3;
    use snowscape_params::SnowfallParams;

    #[test]
    fn mean_wind_goes_over_a_wall_not_into_it_and_turns_back_behind_it() {
        // A wall across the domain, the wind blowing at it.
        let spec = GridSpec::from_domain(Vec3::ZERO, Vec3::new(1.6, 0.8, 0.4), 0.02);
        let mut labels = Grid3::new(spec.dims);
        for i in 0..spec.dims.nx {
            for j in 0..spec.dims.ny {
                for k in 0..spec.dims.nz {
                    if j < 2 {
                        *labels.get_mut(i, j, k) = SolidGrid::GROUND;
                    } else if (38..42).contains(&i) && j < 20 {
                        *labels.get_mut(i, j, k) = 2;
                    }
                }
            }
        }
        let solid = SolidGrid { spec, labels };
        // Open sides: the wall alone (tiled, its image 4 heights upwind would put this one
        // in the cavity between two walls, where the air turns back down its front).
        let mut params = SnowfallParams {
            wind: Vec3::new(2.0, 0.0, 0.0),
            shedding: 0.0,
            ..Default::default()
        };
        params.drift.boundary = snowscape_params::DriftBoundary::Open;
        let mut field = VortexField::for_solid(&params, &solid, 1);
        let opt = WindGridOptions {
            cell: 0.04,
            frames: 1,
            dt_frame: 0.1,
            spin_up: 0.0,
        };
        let g = WindGrid::build(&mut field, &solid, &opt);
        assert!(
            g.projection_residual < 1e-3,
            "divergence left: {}",
            g.projection_residual
        );
        // In front of the wall the air slows and rises; over it, it speeds up.
        let front = g.sample_frame(Vec3::new(0.72, 0.2, 0.2), 0);
        let over = g.sample_frame(Vec3::new(0.8, 0.5, 0.2), 0);
        assert!(front.x < 1.0 && front.y > 0.1, "{front:?}");
        assert!(over.x > 2.0, "{over:?}");
        assert_eq!(g.sample_frame(Vec3::new(0.8, 0.2, 0.2), 0), Vec3::ZERO);
        // Behind it, near the ground, the air turns back (the separation bubble).
        let lee = g.sample_frame(Vec3::new(1.0, 0.1, 0.2), 0);
        assert!(lee.x < 0.0, "{lee:?}");
    }

    /// A domain with ground and a post, and weather with a mean wind and two vortices.
    fn vortex_scene() -> (SolidGrid, SnowfallParams) {
        let spec = GridSpec::from_domain(Vec3::ZERO, Vec3::new(1.2, 0.8, 0.8), 0.02);
        let mut labels = Grid3::new(spec.dims);
        for i in 0..spec.dims.nx {
            for j in 0..spec.dims.ny {
                for k in 0..spec.dims.nz {
                    if j < 2 {
                        *labels.get_mut(i, j, k) = SolidGrid::GROUND;
                    } else if (28..32).contains(&i) && (18..22).contains(&k) && j < 15 {
                        *labels.get_mut(i, j, k) = 2;
                    }
                }
            }
        }
        let params = SnowfallParams {
            wind: Vec3::new(0.4, 0.0, 0.1),
            // A co-rotating pair: they orbit each other, so how the field is stepped shows.
            vortex: vec![
                crate::Vortex {
                    center: Vec3::new(0.45, 0.5, 0.4),
                    axis: Vec3::Z,
                    strength: 0.4,
                    radius: 0.06,
                    span: 0.0,
                },
                crate::Vortex {
                    center: Vec3::new(0.6, 0.5, 0.4),
                    axis: Vec3::Z,
                    strength: 0.4,
                    radius: 0.06,
                    span: 0.0,
                },
            ],
            ..Default::default()
        };
        (SolidGrid { spec, labels }, params)
    }

    #[test]
    fn frames_are_as_far_apart_as_one_cell_of_travel() {
        let spec = GridSpec::from_domain(Vec3::ZERO, Vec3::new(2.4, 1.6, 2.4), 0.01);
        let cell = WindGridOptions::for_domain(&spec).cell;
        for u in [0.05f32, 0.16, 0.3, 0.5, 2.0, 20.0] {
            let o = WindGridOptions::for_wind(&spec, u);
            assert!((0.1..=0.4).contains(&o.dt_frame), "{u}: {o:?}");
            // One cell of travel per frame, unless the bounds hold it.
            let travel = u * o.dt_frame / cell;
            assert!(
                travel <= 1.0 + 1e-5 || o.dt_frame == 0.1,
                "{u}: {travel} cells"
            );
            assert!(
                travel >= 1.0 - 1e-5 || o.dt_frame == 0.4,
                "{u}: {travel} cells"
            );
            // The period stays, and no grid is bigger than the domain default's.
            assert!((o.dt_frame * o.frames as f32 - PERIOD).abs() <= 0.5 * o.dt_frame);
            assert!(o.bytes(&spec) <= WindGridOptions::for_domain(&spec).bytes(&spec));
        }
    }

    #[test]
    fn frame_spacing_does_not_change_the_field_at_a_given_time() {
        // The field is advanced in the same steps whatever the frames' spacing, so frame 2 of
        // a 0.2 s grid is frame 4 of a 0.1 s grid (both at 0.4 s after the spin-up).
        let (solid, params) = vortex_scene();
        let build = |dt_frame: f32, frames: usize| {
            let mut field = VortexField::for_solid(&params, &solid, 3);
            let opt = WindGridOptions {
                cell: 0.06,
                frames,
                dt_frame,
                spin_up: 0.5,
            };
            WindGrid::build(&mut field, &solid, &opt)
        };
        let (fine, coarse) = (build(0.1, 6), build(0.2, 3));
        assert_eq!(coarse.frame_at(0.41), 2);
        let mut worst = 0.0f32;
        for p in [
            Vec3::new(0.3, 0.4, 0.3),
            Vec3::new(0.5, 0.5, 0.4),
            Vec3::new(0.9, 0.3, 0.6),
            Vec3::new(0.7, 0.7, 0.2),
        ] {
            let d = (coarse.sample_frame(p, 2) - fine.sample_frame(p, 4)).length();
            worst = worst.max(d);
        }
        // Equal up to the two grids' byte quantisation.
        let step = coarse.scales[2].max(fine.scales[4]).length();
        assert!(worst <= 2.0 * step, "differ by {worst} m/s (step {step})");
    }

    #[test]
    fn byte_frames_use_the_whole_range_and_read_back_at_cell_centres() {
        let (solid, params) = vortex_scene();
        let mut field = VortexField::for_solid(&params, &solid, 5);
        let opt = WindGridOptions {
            cell: 0.06,
            frames: 2,
            dt_frame: 0.1,
            spin_up: 0.0,
        };
        let g = WindGrid::build(&mut field, &solid, &opt);
        let d = g.spec.dims;
        for f in 0..2 {
            // The fastest wind along each axis is ±127 steps, so rounding errs by at most
            // 1/254 of it.
            let max = g.frames[f].iter().fold([0i8; 3], |m, q| {
                [0, 1, 2].map(|a| m[a].max(q[a].saturating_abs()))
            });
            assert!(max.iter().all(|&v| v == 127), "frame {f}: {max:?}");
            // A cell centre reads its own cell.
            for c in (0..d.len()).step_by(7) {
                let (i, j, k) = d.coords(c);
                let q = g.frames[f][c];
                let stored = g.scales[f] * Vec3::new(q[0] as f32, q[1] as f32, q[2] as f32);
                let read = g.sample_frame(g.spec.center(i, j, k), f);
                assert!(
                    (read - stored).abs().max_element() < 1e-5,
                    "{read} vs {stored}"
                );
            }
        }
    }
}
