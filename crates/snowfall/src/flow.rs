//! The mean wind over the scene, solved: a coarse-grid incompressible flow run to a steady
//! state, so the air slows in front of an obstacle, speeds up over it, separates at its lee
//! edge into a bubble of reverse flow and reattaches downstream; a slatted fence or hedge
//! lets part of it through; over open snow the profile is logarithmic.
//!
//! The thesis's field (`wind`) is kinematic: a mean wind plus vortex elements. Drifts depend
//! on the mean flow's features (Tabler 1980), which a kinematic field cannot give, so the
//! mean part is solved here and the vortex elements ride on it as its unsteady part.
//!
//! **Equations** (per unit density, on a staggered MAC grid, Bridson 2015 ch. 2–5):
//!
//! ```text
//! ∂u/∂t + (u·∇)u = −∇p + ∇·(ν_t ∇u) − (K |u| / 2Δ) u [screens] − wall drag,   ∇·u = 0
//! ```
//!
//! - **Advection** semi-Lagrangian (Stam 1999): each face value is fetched from where the flow
//!   carried it from, a step `dt` back (unconditionally stable).
//! - **Eddy viscosity** by Prandtl's mixing length, ν_t = l² |S| with |S| = √(2 S_ij S_ij),
//!   l = κ d / (1 + κ d / λ) (Blackadar 1962; d the distance to the nearest solid, screen or the
//!   ground, λ ten depths of the air, so in effect l ≈ κ d, κ = 0.4).
//! - **Walls** (ground, snow, obstacles) close their faces (u·n = 0) and take a log-law
//!   stress on the velocity along them: τ/ρ = u*², u* = κ |u_p| / ln(z_p / z₀) at the first
//!   cell's centre z_p = Δ/2 (the standard wall function; Launder & Spalding 1974), applied
//!   implicitly. `z₀ = 0` means slip walls (no friction), the uniform wind of the thesis.
//! - **Screens**: a cell crossed by a porous object of open fraction φ loses ½ K u² of
//!   pressure over its length Δ, with Idelchik's thin perforated plate coefficient
//!   K = (1 + 0.707 √(1 − φ) − φ)² / φ² (Idelchik 1986, diagram 8-1; K = 4 at φ = 0.5),
//!   scaled by the share of the cell's cross-section it covers. A solid object thinner than
//!   half a cell is a screen of φ = 0 (K capped at 10⁴): a thin wall still stops the air.
//! - **Projection** (Chorin 1968): the pressure Poisson equation solved by conjugate
//!   gradients with a Jacobi preconditioner, warm-started from the last step's pressure.
//! - **Sides**: tiled (periodic, the domain repeats) or open along the wind (the log profile
//!   comes in, the outflow side is free: p = 0, zero gradient). Tiled, the top is a lid
//!   moving at the scene's `wind` U. Open, it supplies the log profile's stress
//!   u*² = (κ U / ln(1 + H/z₀))² along the wind (H the air's depth), so the ground's
//!   friction is fed from above along the fetch (a lid moving at U fed too little there
//!   and the air slowed along the whole fetch). The model's own surface layer
//!   still settles about a quarter slower at the first cell than the log law it starts
//!   from, over the first 10–20 m of an open inflow. The top is closed when the sides are
//!   open (the air deflected over an obstacle goes on downwind instead of leaking out of
//!   the top, which spread the slowing in front of a fence over the whole fetch), open to
//!   air (p = 0) when they tile. The bottom is closed.
//!
//! Pseudo-time steps of one cell's travel at the top wind run until the largest change per
//! step falls below a tolerance times the wind speed ([`STEADY`] = 10⁻³ for drifting; the
//! falling flakes' wind takes 5 × 10⁻³), or a step limit.
//!
//! **Deterministic**: every sum runs in a fixed order (per chunk of fixed size, then in
//! order), so the flow is the same on any number of threads.

use crate::wind::BoundaryLayer;
use glam::Vec3;
use rayon::prelude::*;
use snowscape_core::{Dims, GridSpec, SolidGrid};

/// von Kármán's constant.
pub const KARMAN: f32 = 0.4;
/// Largest screen loss coefficient (φ → 0: a thin solid wall).
const K_MAX: f32 = 1.0e4;
/// Pseudo-time step in cells of travel at the top wind (semi-Lagrangian: any is stable).
const CFL: f32 = 1.0;
/// Blackadar's asymptotic mixing length λ in depths of the air (large: l ≈ κ d, whose
/// steady state over open ground with a lid is the log profile the flow starts from).
const LAMBDA_DEPTHS: f32 = 10.0;
/// Most explicit diffusion substeps per pseudo-time step.
const MAX_SUBSTEPS: usize = 4;
/// Cells per chunk of a parallel sum.
const CHUNK: usize = 4096;

/// What one fine voxel is to the air.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Voxel {
    /// Free air.
    Air,
    /// Ground or snow: a wall.
    Solid,
    /// An obstacle voxel with the given open fraction (0 = solid object, up to 0.95 a screen).
    Obstacle(f32),
}

/// The air's cells on the coarse grid: walls and the screens' loss coefficients.
#[derive(Clone, Debug, PartialEq)]
pub struct FlowCells {
    /// The coarse cells.
    pub spec: GridSpec,
    /// Wall flag per cell (C order over `spec.dims`).
    pub solid: Vec<bool>,
    /// Screen loss coefficient K per cell (0 = free air).
    pub loss: Vec<f32>,
}

/// The coarse grid covering `spec`'s domain with cells of edge `cell` (at least 2 per axis).
pub fn coarse_spec(spec: &GridSpec, cell: f32) -> GridSpec {
    let s = spec.size();
    let n = |x: f32| ((x / cell).ceil() as usize).max(2);
    GridSpec {
        origin: spec.origin,
        voxel: cell,
        dims: Dims::new(n(s.x), n(s.y), n(s.z)),
    }
}

/// Idelchik's loss coefficient of a thin perforated plate of open fraction `phi`.
pub fn screen_loss(phi: f32) -> f32 {
    if phi <= 1e-3 {
        return K_MAX;
    }
    let phi = phi.min(1.0);
    ((1.0 + 0.707 * (1.0 - phi).sqrt() - phi).powi(2) / (phi * phi)).min(K_MAX)
}

impl FlowCells {
    /// The coarse cells of edge `cell` over the fine grid `fine`, from what each fine voxel
    /// is (`kind(index)`, C order): a cell at least half walls (ground, snow, or an obstacle
    /// of open fraction 0) is a wall; otherwise its obstacle voxels make a screen covering
    /// n_o a / n of its cross-section (n_o of its n voxels, a voxels per cell edge: one
    /// layer of voxels across a full cell covers it), of their least open fraction.
    pub fn from_voxels(fine: &GridSpec, cell: f32, kind: impl Fn(usize) -> Voxel + Sync) -> Self {
        let spec = coarse_spec(fine, cell);
        let d = spec.dims;
        let fd = fine.dims;
        let r = cell / fine.voxel;
        let (solid, loss): (Vec<bool>, Vec<f32>) = (0..d.len())
            .into_par_iter()
            .map(|c| {
                let (i, j, k) = d.coords(c);
                let lo = |a: usize, n: usize| ((a as f32 * r).floor() as usize).min(n);
                let hi = |a: usize, n: usize| (((a + 1) as f32 * r).floor() as usize).min(n);
                let (mut n, mut n_wall, mut n_obst) = (0usize, 0usize, 0usize);
                let mut phi_min = 1.0f32;
                for fi in lo(i, fd.nx)..hi(i, fd.nx) {
                    for fj in lo(j, fd.ny)..hi(j, fd.ny) {
                        for fk in lo(k, fd.nz)..hi(k, fd.nz) {
                            n += 1;
                            match kind(fd.index(fi, fj, fk)) {
                                Voxel::Air => {}
                                Voxel::Solid => n_wall += 1,
                                Voxel::Obstacle(phi) => {
                                    if phi <= 0.0 {
                                        n_wall += 1;
                                    }
                                    n_obst += 1;
                                    phi_min = phi_min.min(phi);
                                }
                            }
                        }
                    }
                }
                if n == 0 || 2 * n_wall >= n {
                    return (n > 0, 0.0);
                }
                if n_obst == 0 {
                    return (false, 0.0);
                }
                // Share of the cross-section: the obstacle voxels over one layer of the cell.
                let cover = (n_obst as f32 * r / n as f32).min(1.0);
                let phi = 1.0 - cover * (1.0 - phi_min);
                (false, screen_loss(phi))
            })
            .unzip();
        FlowCells { spec, solid, loss }
    }
}

impl FlowCells {
    /// The coarse cells over a solid grid alone: the ground a wall, object n a wall or, with
    /// an open fraction `open_fraction[n]` > 0, a screen.
    pub fn from_solid(solid: &SolidGrid, cell: f32, open_fraction: &[f32]) -> Self {
        let labels = solid.labels.as_slice();
        FlowCells::from_voxels(&solid.spec, cell, |idx| match labels[idx] {
            SolidGrid::AIR => Voxel::Air,
            SolidGrid::GROUND => Voxel::Solid,
            l => Voxel::Obstacle(open_fraction.get(l as usize - 2).copied().unwrap_or(0.0)),
        })
    }
}

/// How the sides behave and what drives the flow.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlowBoundary {
    /// The wind at the top of the domain (horizontal), m/s.
    pub wind: Vec3,
    /// Roughness length of the walls, metres (0 = slip walls).
    pub z0: f32,
    /// Height of the ground under the inflow profile, metres (open sides only).
    pub ground_y: f32,
    /// Open along the wind (true) or tiled (false).
    pub open: bool,
}

impl FlowBoundary {
    /// Which axes are open: x and z open where the wind crosses them by at least a tenth of
    /// its speed, when `open`.
    fn open_axes(&self) -> (bool, bool) {
        let s = self.wind.length();
        if !self.open || s <= 0.0 {
            return (false, false);
        }
        (self.wind.x.abs() >= 0.1 * s, self.wind.z.abs() >= 0.1 * s)
    }

    /// The inflow profile's factor at height `y`: the log law of the vortex field's
    /// [`BoundaryLayer`] from the ground to the top at `top` (1 on slip walls).
    fn profile(&self, y: f32, top: f32) -> f32 {
        if self.z0 <= 0.0 {
            return 1.0;
        }
        BoundaryLayer {
            ground_y: self.ground_y,
            h_ref: (top - self.ground_y).max(1e-3),
            z0: self.z0,
        }
        .factor(y)
    }
}

/// The solved mean wind.
#[derive(Clone, Debug)]
pub struct MeanFlow {
    /// The coarse cells.
    pub spec: GridSpec,
    /// Velocity per cell centre (C order, zero in walls), m/s.
    pub velocity: Vec<Vec3>,
    /// Face velocities normal to x, y and z (for a warm start).
    faces: [Vec<f32>; 3],
    /// Pressure per cell (for a warm start).
    pressure: Vec<f32>,
    /// Pseudo-time steps run.
    pub steps: u32,
    /// Largest change of the last step relative to the wind speed per step (the steady
    /// state's residual).
    pub change: f32,
    /// Largest |∇·u| per cell relative to the largest face speed.
    pub divergence: f32,
}

/// The steady state's tolerance: the largest change of a step relative to the wind.
pub const STEADY: f32 = 1.0e-3;
/// Steps of a solve from rest.
pub const MAX_STEPS: u32 = 1500;

/// The flow's grid: dims, cell edge, sides, walls.
struct Mac<'a> {
    d: Dims,
    h: f32,
    /// Periodic in x and z.
    px: bool,
    pz: bool,
    solid: &'a [bool],
}

impl Mac<'_> {
    #[inline]
    fn fluid(&self, i: i64, j: i64, k: i64) -> Option<usize> {
        let d = self.d;
        if j < 0 || j >= d.ny as i64 {
            return None;
        }
        let i = self.wrap_x(i)?;
        let k = self.wrap_z(k)?;
        let c = d.index(i, j as usize, k);
        (!self.solid[c]).then_some(c)
    }
    #[inline]
    fn wrap_x(&self, i: i64) -> Option<usize> {
        wrap(i, self.d.nx, self.px)
    }
    #[inline]
    fn wrap_z(&self, k: i64) -> Option<usize> {
        wrap(k, self.d.nz, self.pz)
    }
    /// Number of faces along `axis` (one more than cells).
    fn face_dims(&self, axis: usize) -> Dims {
        let d = self.d;
        match axis {
            0 => Dims::new(d.nx + 1, d.ny, d.nz),
            1 => Dims::new(d.nx, d.ny + 1, d.nz),
            _ => Dims::new(d.nx, d.ny, d.nz + 1),
        }
    }
    /// The two cells a face of `axis` at (i, j, k) lies between (the lower first), `None`
    /// where there is no cell (outside a non-periodic side).
    fn face_cells(&self, axis: usize, i: usize, j: usize, k: usize) -> [Option<usize>; 2] {
        let (i, j, k) = (i as i64, j as i64, k as i64);
        match axis {
            0 => [self.fluid_or_wall(i - 1, j, k), self.fluid_or_wall(i, j, k)],
            1 => [self.fluid_or_wall(i, j - 1, k), self.fluid_or_wall(i, j, k)],
            _ => [self.fluid_or_wall(i, j, k - 1), self.fluid_or_wall(i, j, k)],
        }
    }
    fn fluid_or_wall(&self, i: i64, j: i64, k: i64) -> Option<usize> {
        let d = self.d;
        if j < 0 || j >= d.ny as i64 {
            return None;
        }
        Some(d.index(self.wrap_x(i)?, j as usize, self.wrap_z(k)?))
    }
}

#[inline]
fn wrap(i: i64, n: usize, periodic: bool) -> Option<usize> {
    if i >= 0 && (i as usize) < n {
        Some(i as usize)
    } else if periodic {
        Some(i.rem_euclid(n as i64) as usize)
    } else {
        None
    }
}

/// What a face is.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Face {
    /// Between two fluid cells: solved.
    Open,
    /// Touching a wall, or the bottom: u·n = 0.
    Closed,
    /// The inflow side: the profile, fixed.
    Inflow,
    /// An outflow side or the top: free (zero gradient), p = 0 beyond.
    Free,
}

/// Solves the steady mean flow over `cells` with `bc`, from `warm` (an earlier solution on
/// the same cells' grid, e.g. before the snow surface changed) or from the inflow profile,
/// for at most `max_steps` pseudo-time steps, or until the largest change of a step is
/// below `tolerance` times the wind speed.
pub fn solve_mean_flow(
    cells: &FlowCells,
    bc: &FlowBoundary,
    warm: Option<&MeanFlow>,
    max_steps: u32,
    tolerance: f32,
) -> MeanFlow {
    let spec = cells.spec;
    let d = spec.dims;
    let (ox, oz) = bc.open_axes();
    let mac = Mac {
        d,
        h: spec.voxel,
        px: !ox,
        pz: !oz,
        solid: &cells.solid,
    };
    let h = spec.voxel;
    let top = spec.origin.y + spec.size().y;
    let wind = Vec3::new(bc.wind.x, 0.0, bc.wind.z);
    let speed = wind.length();
    let kinds: [Vec<Face>; 3] = std::array::from_fn(|a| face_kinds(&mac, a, wind, ox || oz));
    let stencil: [Vec<Stencil>; 3] = std::array::from_fn(|a| stencils(&mac, &kinds[a], a));
    let poisson = Poisson::new(&mac, &kinds);
    // The inflow profile (the log law), also the start from rest.
    let profile = |a: usize, i: usize, j: usize, k: usize| -> f32 {
        let y = spec.origin.y + h * (j as f32 + if a == 1 { 0.0 } else { 0.5 });
        let _ = (i, k);
        let f = bc.profile(y, top);
        match a {
            0 => wind.x * f,
            2 => wind.z * f,
            _ => 0.0,
        }
    };
    let mut faces: [Vec<f32>; 3] = match warm {
        Some(w) if w.spec.dims == d => w.faces.clone(),
        _ => std::array::from_fn(|a| {
            let fd = mac.face_dims(a);
            (0..fd.len())
                .map(|f| {
                    let (i, j, k) = fd.coords(f);
                    if kinds[a][f] == Face::Closed {
                        0.0
                    } else {
                        profile(a, i, j, k)
                    }
                })
                .collect()
        }),
    };
    // Inflow faces hold the profile whatever the start.
    for (a, fa) in faces.iter_mut().enumerate() {
        let fd = mac.face_dims(a);
        for (f, u) in fa.iter_mut().enumerate() {
            match kinds[a][f] {
                Face::Inflow => {
                    let (i, j, k) = fd.coords(f);
                    *u = profile(a, i, j, k);
                }
                Face::Closed => *u = 0.0,
                _ => {}
            }
        }
    }
    let mut pressure = match warm {
        Some(w) if w.spec.dims == d => w.pressure.clone(),
        _ => vec![0.0f32; d.len()],
    };
    let empty = MeanFlow {
        spec,
        velocity: vec![Vec3::ZERO; d.len()],
        faces: faces.clone(),
        pressure: pressure.clone(),
        steps: 0,
        change: 0.0,
        divergence: 0.0,
    };
    if speed <= 0.0 {
        return empty;
    }
    let dt = CFL * h / speed;
    // Screens bound the eddies as walls do (the mixing length shrinks toward a fence).
    let eddy_walls: Vec<bool> = (0..d.len())
        .map(|c| cells.solid[c] || cells.loss[c] > 0.0)
        .collect();
    let wall_dist = wall_distance(&Mac {
        solid: &eddy_walls,
        ..mac
    });
    let air_depth = (top - bc.ground_y).max(h);
    let lambda = LAMBDA_DEPTHS * air_depth;
    let mixing: Vec<f32> = wall_dist
        .iter()
        .map(|&dw| {
            let l = KARMAN * dw;
            l / (1.0 + l / lambda)
        })
        .collect();
    // Wall-function coefficient (κ / ln(z_p / z₀))² at the first cell's centre.
    let c_wall = if bc.z0 > 0.0 {
        let z_p = 0.5 * h;
        (KARMAN / (z_p / bc.z0).max(1.0001).ln()).powi(2)
    } else {
        0.0
    };
    // The top supplies the stress of the log profile, u*² along the wind (the surface
    // layer's constant stress): the log profile is then the steady state over open ground,
    // and the ground's friction does not drain the air along the fetch.
    let u_star_top = if bc.z0 > 0.0 {
        KARMAN * speed / (1.0 + air_depth / bc.z0).ln()
    } else {
        0.0
    };
    let tau = u_star_top * u_star_top;
    let top_bc: [Top; 3] = if ox || oz {
        [
            Top::Stress(tau * wind.x / speed),
            Top::Stress(0.0),
            Top::Stress(tau * wind.z / speed),
        ]
    } else {
        [
            Top::Velocity(wind.x),
            Top::Velocity(0.0),
            Top::Velocity(wind.z),
        ]
    };
    // Walls beside each cell along each axis' tangential directions (the wall function).
    let walls: [Vec<f32>; 3] = std::array::from_fn(|a| {
        (0..d.len())
            .map(|c| {
                if cells.solid[c] {
                    0.0
                } else {
                    walls_along(&mac, c, a)
                }
            })
            .collect()
    });
    // The two cells beside each face.
    let beside: [Vec<[u32; 2]>; 3] = std::array::from_fn(|a| {
        let fd = mac.face_dims(a);
        (0..fd.len())
            .map(|f| {
                let (i, j, k) = fd.coords(f);
                mac.face_cells(a, i, j, k)
                    .map(|c| c.map_or(NO_CELL, |c| c as u32))
            })
            .collect()
    });
    let mut beta: [Vec<f32>; 3] = std::array::from_fn(|a| vec![1.0; faces[a].len()]);
    let mut steps = 0;
    let mut change = f32::INFINITY;
    let tol = tolerance * speed;
    while steps < max_steps {
        steps += 1;
        let centre = cell_velocities(&mac, &faces);
        // Eddy viscosity per cell: l² |S|.
        let nu: Vec<f32> = (0..d.len())
            .into_par_iter()
            .map(|c| {
                if cells.solid[c] {
                    0.0
                } else {
                    mixing[c] * mixing[c] * strain_rate(&mac, &centre, c)
                }
            })
            .collect();
        let nu_max = nu.iter().fold(0.0f32, |m, &v| m.max(v));
        // Advection (semi-Lagrangian), then diffusion in as many explicit substeps as keep
        // it stable (dt ν / Δ² ≤ 1/6).
        let mut next: [Vec<f32>; 3] =
            std::array::from_fn(|a| advect(&mac, &faces, &centre, &kinds[a], a, dt, spec.origin));
        let n_sub = ((6.0 * dt * nu_max / (h * h)).ceil() as usize).clamp(1, MAX_SUBSTEPS);
        // Above what those substeps keep stable, ν is capped (high in the air, where the
        // mixing length is long and the shear weak: it only slows the approach there).
        let nu_cap = n_sub as f32 * h * h / (6.0 * dt);
        let nu: Vec<f32> = nu.into_iter().map(|v| v.min(nu_cap)).collect();
        let nu_face: [Vec<f32>; 3] = std::array::from_fn(|a| face_viscosity(&mac, a, &nu));
        let dt_h2 = dt / n_sub as f32 / (h * h);
        for _ in 0..n_sub {
            next = std::array::from_fn(|a| {
                diffuse(
                    &next[a],
                    &kinds[a],
                    &stencil[a],
                    &nu_face[a],
                    dt_h2,
                    top_bc[a],
                    h,
                )
            });
        }
        // Walls' stress and the screens' loss, implicit.
        // The same factor 1/(1 + dt D) weights the pressure's push through the face (a
        // variable-coefficient projection), so a screen resists as its K says: without it
        // the projection drove the air through the fence at nearly full speed.
        let centre = cell_velocities(&mac, &next);
        for ((a, fa), ba) in next.iter_mut().enumerate().zip(beta.iter_mut()) {
            fa.par_iter_mut()
                .zip(ba.par_iter_mut())
                .enumerate()
                .for_each(|(f, (u, b))| {
                    if kinds[a][f] != Face::Open && kinds[a][f] != Face::Free {
                        return;
                    }
                    let mut drag = 0.0f32;
                    for c in beside[a][f] {
                        if c == NO_CELL || cells.solid[c as usize] {
                            continue;
                        }
                        let c = c as usize;
                        let speed_c = centre[c].length();
                        drag += 0.5 * cells.loss[c] * speed_c / (2.0 * h);
                        if c_wall > 0.0 {
                            drag += 0.5 * c_wall * speed_c * walls[a][c] / h;
                        }
                    }
                    *b = 1.0 / (1.0 + dt * drag);
                    *u *= *b;
                });
        }
        // Projection.
        // Each step's projection to a residual of 10⁻⁴ of the wind per cell (the steps
        // converge together); the last one, below, to 10⁻⁶ relative.
        project(
            &mac,
            &poisson,
            &beta,
            &kinds,
            &mut next,
            &mut pressure,
            1e-6,
            1e-4 * speed as f64,
        );
        sync_periodic(&mac, &mut next);
        // Steady yet?
        let mut dmax = 0.0f32;
        for a in 0..3 {
            let m = next[a]
                .par_chunks(CHUNK)
                .zip(faces[a].par_chunks(CHUNK))
                .map(|(x, y)| {
                    x.iter()
                        .zip(y)
                        .fold(0.0f32, |m, (&p, &q)| m.max((p - q).abs()))
                })
                .collect::<Vec<f32>>();
            dmax = m.into_iter().fold(dmax, f32::max);
        }
        faces = next;
        change = dmax / speed;
        if dmax < tol {
            break;
        }
    }
    project(
        &mac,
        &poisson,
        &beta,
        &kinds,
        &mut faces,
        &mut pressure,
        1e-6,
        0.0,
    );
    sync_periodic(&mac, &mut faces);
    let divergence = relative_divergence(&mac, &faces);
    MeanFlow {
        spec,
        velocity: cell_velocities(&mac, &faces),
        faces,
        pressure,
        steps,
        change,
        divergence,
    }
}

/// A periodic side's last faces are its first: copy them over (they evolve alike; this
/// keeps them bit-equal).
fn sync_periodic(mac: &Mac, faces: &mut [Vec<f32>; 3]) {
    let d = mac.d;
    if mac.px {
        let fd = mac.face_dims(0);
        for j in 0..d.ny {
            for k in 0..d.nz {
                faces[0][fd.index(d.nx, j, k)] = faces[0][fd.index(0, j, k)];
            }
        }
    }
    if mac.pz {
        let fd = mac.face_dims(2);
        for i in 0..d.nx {
            for j in 0..d.ny {
                faces[2][fd.index(i, j, d.nz)] = faces[2][fd.index(i, j, 0)];
            }
        }
    }
}

/// Every face's kind for `axis`.
fn face_kinds(mac: &Mac, axis: usize, wind: Vec3, closed_top: bool) -> Vec<Face> {
    let fd = mac.face_dims(axis);
    (0..fd.len())
        .map(|f| {
            let (i, j, k) = fd.coords(f);
            let [a, b] = mac.face_cells(axis, i, j, k);
            let is_fluid = |c: Option<usize>| c.is_some_and(|c| !mac.solid[c]);
            match (a, b) {
                (Some(_), Some(_)) => {
                    if is_fluid(a) && is_fluid(b) {
                        Face::Open
                    } else {
                        Face::Closed
                    }
                }
                (None, Some(_)) | (Some(_), None) => {
                    let inner = a.or(b);
                    if !is_fluid(inner) {
                        return Face::Closed;
                    }
                    match axis {
                        // The bottom is closed, the top free.
                        1 => {
                            if j == 0 || closed_top {
                                Face::Closed
                            } else {
                                Face::Free
                            }
                        }
                        // An open side: inflow where the wind comes in.
                        0 => {
                            let low_side = i == 0;
                            if (low_side && wind.x > 0.0) || (!low_side && wind.x < 0.0) {
                                Face::Inflow
                            } else {
                                Face::Free
                            }
                        }
                        _ => {
                            let low_side = k == 0;
                            if (low_side && wind.z > 0.0) || (!low_side && wind.z < 0.0) {
                                Face::Inflow
                            } else {
                                Face::Free
                            }
                        }
                    }
                }
                (None, None) => Face::Closed,
            }
        })
        .collect()
}

/// Distance from each fluid cell's centre to the nearest wall (or the bottom), metres: a
/// chamfer distance transform (weights 1, √2, √3 over the 26 neighbours, two passes).
fn wall_distance(mac: &Mac) -> Vec<f32> {
    let d = mac.d;
    let h = mac.h;
    let mut dist: Vec<f32> = (0..d.len())
        .map(|c| {
            let (_, j, _) = d.coords(c);
            if mac.solid[c] {
                0.0
            } else {
                // The bottom is a wall half a cell below the lowest centres.
                (j as f32 + 0.5) * h
            }
        })
        .collect();
    // Fluid cells next to a wall are half a cell from it.
    let mut order: Vec<(i64, i64, i64, f32)> = Vec::new();
    for di in -1..=1i64 {
        for dj in -1..=1i64 {
            for dk in -1..=1i64 {
                if (di, dj, dk) != (0, 0, 0) {
                    let w = ((di * di + dj * dj + dk * dk) as f32).sqrt();
                    order.push((di, dj, dk, w));
                }
            }
        }
    }
    for (c, dc) in dist.iter_mut().enumerate() {
        if mac.solid[c] {
            continue;
        }
        let (i, j, k) = d.coords(c);
        for &(di, dj, dk, w) in &order {
            if let Some(n) = mac.fluid_or_wall(i as i64 + di, j as i64 + dj, k as i64 + dk)
                && mac.solid[n]
            {
                *dc = dc.min((w - 0.5) * h);
            }
        }
    }
    for pass in 0..2 {
        let cells: Box<dyn Iterator<Item = usize>> = if pass == 0 {
            Box::new(0..d.len())
        } else {
            Box::new((0..d.len()).rev())
        };
        for c in cells {
            if mac.solid[c] {
                continue;
            }
            let (i, j, k) = d.coords(c);
            let mut best = dist[c];
            for &(di, dj, dk, w) in &order {
                if let Some(n) = mac.fluid_or_wall(i as i64 + di, j as i64 + dj, k as i64 + dk)
                    && !mac.solid[n]
                {
                    best = best.min(dist[n] + w * h);
                }
            }
            dist[c] = best;
        }
    }
    dist
}

/// How many walls a fluid cell `c` has beside it across `axis`' tangential directions:
/// the wall function acts on the velocity along a wall (for axis x: walls below/above and
/// at the z sides).
fn walls_along(mac: &Mac, c: usize, axis: usize) -> f32 {
    let (i, j, k) = mac.d.coords(c);
    let (i, j, k) = (i as i64, j as i64, k as i64);
    let wall = |a: i64, b: i64, e: i64| -> f32 {
        if b < 0 {
            return 1.0;
        }
        match mac.fluid_or_wall(a, b, e) {
            Some(n) if mac.solid[n] => 1.0,
            _ => 0.0,
        }
    };
    match axis {
        0 => wall(i, j - 1, k) + wall(i, j + 1, k) + wall(i, j, k - 1) + wall(i, j, k + 1),
        1 => wall(i - 1, j, k) + wall(i + 1, j, k) + wall(i, j, k - 1) + wall(i, j, k + 1),
        _ => wall(i, j - 1, k) + wall(i, j + 1, k) + wall(i - 1, j, k) + wall(i + 1, j, k),
    }
}

/// Cell-centre velocities: the mean of each cell's two faces per axis (zero in walls).
fn cell_velocities(mac: &Mac, faces: &[Vec<f32>; 3]) -> Vec<Vec3> {
    let d = mac.d;
    let fx = mac.face_dims(0);
    let fy = mac.face_dims(1);
    let fz = mac.face_dims(2);
    (0..d.len())
        .into_par_iter()
        .map(|c| {
            if mac.solid[c] {
                return Vec3::ZERO;
            }
            let (i, j, k) = d.coords(c);
            Vec3::new(
                0.5 * (faces[0][fx.index(i, j, k)] + faces[0][fx.index(i + 1, j, k)]),
                0.5 * (faces[1][fy.index(i, j, k)] + faces[1][fy.index(i, j + 1, k)]),
                0.5 * (faces[2][fz.index(i, j, k)] + faces[2][fz.index(i, j, k + 1)]),
            )
        })
        .collect()
}

/// |S| = √(2 S_ij S_ij) at cell `c` from central differences of the cell-centre velocities
/// (one-sided next to walls and sides).
fn strain_rate(mac: &Mac, u: &[Vec3], c: usize) -> f32 {
    let d = mac.d;
    let (i, j, k) = d.coords(c);
    let (i, j, k) = (i as i64, j as i64, k as i64);
    let grad = |di: i64, dj: i64, dk: i64| -> Vec3 {
        let at = |s: i64| mac.fluid(i + s * di, j + s * dj, k + s * dk).map(|n| u[n]);
        match (at(1), at(-1)) {
            (Some(a), Some(b)) => (a - b) / (2.0 * mac.h),
            (Some(a), None) => (a - u[c]) / mac.h,
            (None, Some(b)) => (u[c] - b) / mac.h,
            (None, None) => {
                // Between two walls or a wall and the bottom: the shear to the walls.
                -u[c] / mac.h
            }
        }
    };
    let gx = grad(1, 0, 0);
    let gy = grad(0, 1, 0);
    let gz = grad(0, 0, 1);
    // S_ij = ½ (∂u_i/∂x_j + ∂u_j/∂x_i); 2 S_ij S_ij.
    let s2 = 2.0 * (gx.x * gx.x + gy.y * gy.y + gz.z * gz.z)
        + (gy.x + gx.y).powi(2)
        + (gz.x + gx.z).powi(2)
        + (gz.y + gy.z).powi(2);
    s2.sqrt()
}

/// Trilinear sample of the face component `axis` at world point `p` (periodic axes wrap,
/// others clamp to the faces that exist).
fn sample_component(mac: &Mac, faces: &[f32], axis: usize, p: Vec3, origin: Vec3) -> f32 {
    let fd = mac.face_dims(axis);
    let mut q = (p - origin) / mac.h;
    // Face positions: the axis' own coordinate on integers, the others at half cells.
    for a in 0..3 {
        if a != axis {
            q[a] -= 0.5;
        }
    }
    let dims = [fd.nx, fd.ny, fd.nz];
    let periodic = [mac.px, false, mac.pz];
    let mut idx = [[0usize; 2]; 3];
    let mut w = [0.0f32; 3];
    for a in 0..3 {
        let n = dims[a];
        // A periodic axis repeats every cell count (its last face is its first).
        let period = if a == axis { n - 1 } else { n };
        if periodic[a] {
            let f = q[a].floor();
            w[a] = q[a] - f;
            let i0 = (f as i64).rem_euclid(period as i64) as usize;
            idx[a] = [i0, (i0 + 1) % period];
        } else {
            let x = q[a].clamp(0.0, (n - 1) as f32);
            let i0 = (x.floor() as usize).min(n.saturating_sub(2));
            w[a] = x - i0 as f32;
            idx[a] = [i0, (i0 + 1).min(n - 1)];
        }
    }
    let at = |a: usize, b: usize, c: usize| faces[fd.index(idx[0][a], idx[1][b], idx[2][c])];
    let lx = |b: usize, c: usize| at(0, b, c) + (at(1, b, c) - at(0, b, c)) * w[0];
    let lz = |b: usize| lx(b, 0) + (lx(b, 1) - lx(b, 0)) * w[2];
    lz(0) + (lz(1) - lz(0)) * w[1]
}

/// Semi-Lagrangian advection of the faces of `axis`: each open or free face takes the value
/// found a step `dt` back along the flow. The velocity at a face is its own component and
/// the mean of its two cells' centre velocities for the others (`centre`).
fn advect(
    mac: &Mac,
    faces: &[Vec<f32>; 3],
    centre: &[Vec3],
    kinds: &[Face],
    axis: usize,
    dt: f32,
    origin: Vec3,
) -> Vec<f32> {
    let fd = mac.face_dims(axis);
    (0..fd.len())
        .into_par_iter()
        .map(|f| {
            let u_f = faces[axis][f];
            if !matches!(kinds[f], Face::Open | Face::Free) {
                return u_f;
            }
            let (i, j, k) = fd.coords(f);
            let mut p = Vec3::new(i as f32 + 0.5, j as f32 + 0.5, k as f32 + 0.5);
            p[axis] -= 0.5;
            let p = origin + mac.h * p;
            let [lo, hi] = mac.face_cells(axis, i, j, k);
            let mut v = match (lo, hi) {
                (Some(a), Some(b)) => 0.5 * (centre[a] + centre[b]),
                (Some(a), None) | (None, Some(a)) => centre[a],
                (None, None) => Vec3::ZERO,
            };
            v[axis] = u_f;
            sample_component(mac, &faces[axis], axis, p - dt * v, origin)
        })
        .collect()
}

/// A face's six neighbours of the same component for the Laplacian: a face index, or
/// [`SELF`] (zero gradient: walls, closed faces, non-periodic sides) or [`LID`] (above the
/// top: the top's stress).
type Stencil = [u32; 6];

/// What the top gives the air above it.
#[derive(Clone, Copy, Debug)]
enum Top {
    /// A lid moving at this velocity component (tiled sides: the scene's wind at the top).
    Velocity(f32),
    /// This stress (open sides: the log profile's u*², fed from above along the fetch).
    Stress(f32),
}
const SELF: u32 = u32::MAX;
const LID: u32 = u32::MAX - 1;

/// The stencils of the faces of `axis` (see [`Stencil`]); closed and inflow faces get none
/// used.
fn stencils(mac: &Mac, kinds: &[Face], axis: usize) -> Vec<Stencil> {
    let fd = mac.face_dims(axis);
    let periodic = [mac.px, false, mac.pz];
    let dims = [fd.nx, fd.ny, fd.nz];
    (0..fd.len())
        .map(|f| {
            let (i, j, k) = fd.coords(f);
            let pos = [i as i64, j as i64, k as i64];
            let mut st = [SELF; 6];
            for a in 0..3 {
                for (n, s) in [-1i64, 1].into_iter().enumerate() {
                    let mut q = pos;
                    q[a] += s;
                    let n_a = dims[a] as i64;
                    let period = if a == axis { n_a - 1 } else { n_a };
                    let inside = q[a] >= 0 && q[a] < n_a;
                    st[2 * a + n] = if a == 1 && q[1] >= n_a && axis != 1 {
                        LID
                    } else if inside || periodic[a] {
                        if !inside {
                            q[a] = q[a].rem_euclid(period);
                        }
                        let g = fd.index(q[0] as usize, q[1] as usize, q[2] as usize);
                        if kinds[g] == Face::Closed {
                            SELF
                        } else {
                            g as u32
                        }
                    } else {
                        SELF
                    };
                }
            }
            st
        })
        .collect()
}

/// One explicit step of ν_t ∇²u for the faces of `axis` over their stencils; ν at a face
/// is the mean of its cells' (`nu_face`); the top takes in the stress `lid_stress`.
fn diffuse(
    u: &[f32],
    kinds: &[Face],
    stencil: &[Stencil],
    nu_face: &[f32],
    dt_h2: f32,
    top: Top,
    h: f32,
) -> Vec<f32> {
    (0..u.len())
        .into_par_iter()
        .map(|f| {
            let u_f = u[f];
            let nu_f = nu_face[f];
            if nu_f <= 0.0 || !matches!(kinds[f], Face::Open | Face::Free) {
                return u_f;
            }
            let mut lap = 0.0f32;
            for &g in &stencil[f] {
                lap += match g {
                    SELF => 0.0,
                    // Above the top: the lid's velocity (tiled), or its stress τ, a flux
                    // τ Δ / ν in units of the Laplacian's (open).
                    LID => match top {
                        Top::Velocity(v) => v - u_f,
                        Top::Stress(tau) => tau * h / nu_f,
                    },
                    g => u[g as usize] - u_f,
                };
            }
            u_f + dt_h2 * nu_f * lap
        })
        .collect()
}

/// ν at each face of `axis`: the mean of the cells beside it.
fn face_viscosity(mac: &Mac, axis: usize, nu: &[f32]) -> Vec<f32> {
    let fd = mac.face_dims(axis);
    (0..fd.len())
        .into_par_iter()
        .map(|f| {
            let (i, j, k) = fd.coords(f);
            let (mut s, mut n) = (0.0f32, 0.0f32);
            for c in mac.face_cells(axis, i, j, k).into_iter().flatten() {
                s += nu[c];
                n += 1.0;
            }
            s / n.max(1.0)
        })
        .collect()
}

/// No neighbour (across a free face: p = 0 there; or a wall).
const NO_CELL: u32 = u32::MAX;

/// The pressure equation's fixed parts: per cell its six faces (axis, face, sign of
/// outflow), the operator's diagonal (faces that let pressure act: open and free) and the
/// neighbours across open faces.
struct Poisson {
    faces: Vec<[(u8, u32, f32); 6]>,
    diag: Vec<f32>,
    neighbours: Vec<[u32; 6]>,
}

impl Poisson {
    fn new(mac: &Mac, kinds: &[Vec<Face>; 3]) -> Self {
        let d = mac.d;
        let n = d.len();
        let faces: Vec<[(u8, u32, f32); 6]> = (0..n)
            .map(|c| cell_faces(mac, c).map(|(a, f, s)| (a as u8, f as u32, s)))
            .collect();
        let diag = (0..n)
            .map(|c| {
                if mac.solid[c] {
                    return 0.0;
                }
                faces[c]
                    .iter()
                    .filter(|&&(a, f, _)| {
                        matches!(kinds[a as usize][f as usize], Face::Open | Face::Free)
                    })
                    .count() as f32
            })
            .collect();
        let neighbours = (0..n)
            .map(|c| {
                let mut out = [NO_CELL; 6];
                if mac.solid[c] {
                    return out;
                }
                let (i, j, k) = d.coords(c);
                let (i, j, k) = (i as i64, j as i64, k as i64);
                let around = [
                    (i - 1, j, k),
                    (i + 1, j, k),
                    (i, j - 1, k),
                    (i, j + 1, k),
                    (i, j, k - 1),
                    (i, j, k + 1),
                ];
                for (s, (&(a, f, _), &(x, y, z))) in faces[c].iter().zip(&around).enumerate() {
                    if kinds[a as usize][f as usize] == Face::Open
                        && let Some(nc) = mac.fluid(x, y, z)
                    {
                        out[s] = nc as u32;
                    }
                }
                out
            })
            .collect();
        Poisson {
            faces,
            diag,
            neighbours,
        }
    }
}

/// Makes the faces divergence-free: solves Σ_open faces (p_n − p_c) = ∇·u* for p (p = 0 beyond
/// free faces, none across inflow and closed ones) and subtracts its gradient.
#[allow(clippy::too_many_arguments)]
fn project(
    mac: &Mac,
    poisson: &Poisson,
    beta: &[Vec<f32>; 3],
    kinds: &[Vec<Face>; 3],
    faces: &mut [Vec<f32>; 3],
    p: &mut [f32],
    rel: f64,
    abs: f64,
) {
    let d = mac.d;
    let n = d.len();
    // Per cell: its six faces (axis, face index, sign of outflow).
    let div: Vec<f32> = (0..n)
        .into_par_iter()
        .map(|c| {
            if mac.solid[c] {
                return 0.0;
            }
            poisson.faces[c]
                .iter()
                .map(|&(a, f, s)| s * faces[a as usize][f as usize])
                .sum()
        })
        .collect();
    let neighbours = &poisson.neighbours;
    // Weighted: diag = Σ β over the faces that let pressure act, off-diagonal −β.
    let weight = |c: usize, s: usize| {
        let (a, f, _) = poisson.faces[c][s];
        beta[a as usize][f as usize]
    };
    let diag: Vec<f32> = (0..n)
        .into_par_iter()
        .map(|c| {
            if poisson.diag[c] == 0.0 {
                return 0.0;
            }
            (0..6)
                .filter(|&s| {
                    let (a, f, _) = poisson.faces[c][s];
                    matches!(kinds[a as usize][f as usize], Face::Open | Face::Free)
                })
                .map(|s| weight(c, s))
                .sum()
        })
        .collect();
    let diag = &diag;
    // M p = −div with M = −A, A p = Σ_open (p_n − p_c) − (free faces) p_c.
    let apply = |x: &[f32], out: &mut [f32]| {
        out.par_iter_mut().enumerate().for_each(|(c, o)| {
            if diag[c] == 0.0 {
                *o = 0.0;
                return;
            }
            let mut s = diag[c] * x[c];
            for (slot, &nb) in neighbours[c].iter().enumerate() {
                if nb != NO_CELL {
                    s -= weight(c, slot) * x[nb as usize];
                }
            }
            *o = s;
        });
    };
    let b: Vec<f32> = div
        .iter()
        .zip(diag.iter())
        .map(|(&v, &m)| if m > 0.0 { -v } else { 0.0 })
        .collect();
    // Residual of the warm start.
    let mut ap = vec![0.0f32; n];
    apply(p, &mut ap);
    let mut r: Vec<f32> = b.iter().zip(&ap).map(|(&b, &a)| b - a).collect();
    let precond = |r: &[f32], z: &mut [f32]| {
        z.par_iter_mut().enumerate().for_each(|(c, z)| {
            *z = if diag[c] > 0.0 { r[c] / diag[c] } else { 0.0 };
        });
    };
    let b_norm = dot(&b, &b).sqrt();
    if b_norm > 0.0 {
        let mut z = vec![0.0f32; n];
        precond(&r, &mut z);
        let mut s = z.clone();
        let mut rz = dot(&r, &z);
        let mut a_s = vec![0.0f32; n];
        let goal = (rel * b_norm).max(abs * (n as f64).sqrt());
        for _ in 0..1000 {
            if dot(&r, &r).sqrt() <= goal {
                break;
            }
            apply(&s, &mut a_s);
            let s_as = dot(&s, &a_s);
            if s_as <= 0.0 {
                break;
            }
            let alpha = rz / s_as;
            p.par_iter_mut()
                .zip(r.par_iter_mut())
                .zip(s.par_iter().zip(a_s.par_iter()))
                .for_each(|((p, r), (&s, &a))| {
                    *p += (alpha * s as f64) as f32;
                    *r -= (alpha * a as f64) as f32;
                });
            precond(&r, &mut z);
            let rz_new = dot(&r, &z);
            let beta = (rz_new / rz) as f32;
            rz = rz_new;
            s.par_iter_mut()
                .zip(z.par_iter())
                .for_each(|(s, &z)| *s = z + beta * *s);
        }
    }
    // u = u* − ∇p on open and free faces.
    for a in 0..3 {
        let fd = mac.face_dims(a);
        let kinds = &kinds[a];
        faces[a].par_iter_mut().enumerate().for_each(|(f, u)| {
            if !matches!(kinds[f], Face::Open | Face::Free) {
                return;
            }
            let (i, j, k) = fd.coords(f);
            let [lo, hi] = mac.face_cells(a, i, j, k);
            let pl = lo.map_or(0.0, |c| p[c]);
            let ph = hi.map_or(0.0, |c| p[c]);
            *u -= beta[a][f] * (ph - pl);
        });
    }
}

/// The six faces of cell `c`: (axis, face index, +1 for outflow through it, −1 inflow).
fn cell_faces(mac: &Mac, c: usize) -> [(usize, usize, f32); 6] {
    let (i, j, k) = mac.d.coords(c);
    let fx = mac.face_dims(0);
    let fy = mac.face_dims(1);
    let fz = mac.face_dims(2);
    // A periodic side's last face is its first: index the wrapped one.
    let xi = |i: usize| if mac.px && i == mac.d.nx { 0 } else { i };
    let zk = |k: usize| if mac.pz && k == mac.d.nz { 0 } else { k };
    [
        (0, fx.index(xi(i), j, k), -1.0),
        (0, fx.index(xi(i + 1), j, k), 1.0),
        (1, fy.index(i, j, k), -1.0),
        (1, fy.index(i, j + 1, k), 1.0),
        (2, fz.index(i, j, zk(k)), -1.0),
        (2, fz.index(i, j, zk(k + 1)), 1.0),
    ]
}

/// Largest |∇·u| per fluid cell relative to the largest face speed.
fn relative_divergence(mac: &Mac, faces: &[Vec<f32>; 3]) -> f32 {
    let mut u_max = 0.0f32;
    for fa in faces {
        u_max = fa.iter().fold(u_max, |m, &v| m.max(v.abs()));
    }
    if u_max == 0.0 {
        return 0.0;
    }
    let d = mac.d;
    let m = (0..d.len())
        .filter(|&c| !mac.solid[c])
        .map(|c| {
            cell_faces(mac, c)
                .iter()
                .map(|&(a, f, s)| s * faces[a][f])
                .sum::<f32>()
                .abs()
        })
        .fold(0.0f32, f32::max);
    m / u_max
}

/// Σ x·y in f64, in fixed chunks summed in order (the same on any number of threads).
fn dot(x: &[f32], y: &[f32]) -> f64 {
    x.par_chunks(CHUNK)
        .zip(y.par_chunks(CHUNK))
        .map(|(a, b)| {
            a.iter()
                .zip(b)
                .map(|(&p, &q)| p as f64 * q as f64)
                .sum::<f64>()
        })
        .collect::<Vec<f64>>()
        .into_iter()
        .sum()
}

impl MeanFlow {
    /// Trilinear velocity at `p` from the cell centres (outside, the edge cells).
    pub fn at(&self, p: Vec3) -> Vec3 {
        let d = self.spec.dims;
        let q = (p - self.spec.origin) / self.spec.voxel - Vec3::splat(0.5);
        let clamp = |x: f32, n: usize| x.clamp(0.0, (n - 1) as f32);
        let q = Vec3::new(clamp(q.x, d.nx), clamp(q.y, d.ny), clamp(q.z, d.nz));
        let i0 = (q.x as usize).min(d.nx - 2);
        let j0 = (q.y as usize).min(d.ny - 2);
        let k0 = (q.z as usize).min(d.nz - 2);
        let t = q - Vec3::new(i0 as f32, j0 as f32, k0 as f32);
        let at = |i: usize, j: usize, k: usize| self.velocity[d.index(i, j, k)];
        let x00 = at(i0, j0, k0).lerp(at(i0 + 1, j0, k0), t.x);
        let x01 = at(i0, j0, k0 + 1).lerp(at(i0 + 1, j0, k0 + 1), t.x);
        let x10 = at(i0, j0 + 1, k0).lerp(at(i0 + 1, j0 + 1, k0), t.x);
        let x11 = at(i0, j0 + 1, k0 + 1).lerp(at(i0 + 1, j0 + 1, k0 + 1), t.x);
        x00.lerp(x01, t.z).lerp(x10.lerp(x11, t.z), t.y)
    }
}
