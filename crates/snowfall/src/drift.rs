//! Drifting snow: the wind moving landed snow by saltation, so drifts build behind fences
//! and cornices at lee edges.
//!
//! **Where the wind can move snow.** The friction velocity over each column's snow floor
//! comes from the solved mean wind ([`crate::flow`]) one coarse cell above it by the log law,
//! u* = κ |u_h(z_r)| / ln(z_r / z₀). Snow moves where u* exceeds the threshold u*_t
//! ([`threshold_friction_velocity`]): 0.20 m/s for fresh dry snow (within the 0.07–0.25 m/s
//! Schmidt 1980 measured for fresh, loose, dry snow), rising toward 0 °C as the snow turns
//! wet and cohesive (0.5 m/s at 0 °C; Li & Pomeroy 1997 found wet-snow thresholds about twice
//! the dry ones).
//!
//! **How much.** The saturated saltation flux of Pomeroy & Gray (1990, eq. 15):
//! Q = c ρ_a u*_t (u*² − u*_t²) / (g u*), c = 0.68, ρ_a = 1.3 kg/m³, in kg per metre width
//! and second, toward the near-surface wind.
//!
//! **Where it goes.** The flux relaxes toward its saturated value over a saturation length
//! L (dQ/ds = (Q_sat − Q)/L; Andreotti et al. 2010, L ≈ 1 m for saltation), solved per
//! column in steady state each step (the saltation layer adjusts in seconds, the bed in
//! hours): Q_c (w_c + A/L) = F_in + Q_sat A/L, with w_c the column's outflow width along the
//! wind and A its area. The column's bed gives F_out − F_in (erosion) or takes it (deposit).
//! A step up of more than two voxels (a wall, a drift's steep face) stops the flux into it;
//! a drop of more than two voxels (a lee edge) catches a share of it at the edge (the snow's
//! stickiness): placed beside the edge by the accumulation's rules, sticky snow hangs there
//! and grows out as a cornice, dry snow falls to the lee. Screens (objects with a
//! `porosity`) are passed under and through: the flux follows the floor below them.
//!
//! **Mass, exactly.** Parcels leave the bed into one pool of snow in the air, and land from
//! it: every move is whole parcels, each column keeping its owed fraction. So at every step
//! snow in the grid + in the air + blown out = snow settled + blown in, as integers; at the
//! end the pool lands where the most is owed.
//!
//! **Steps** are as long as moves half a voxel of snow in the fastest-changing column (1 s
//! to 15 min); the wind is solved again (warm-started, the first time from the falling
//! flakes' wind on the same cells) once the floor has changed by half a coarse cell
//! anywhere and an hour has passed since the last solve, so a growing drift changes
//! the wind that builds it.

use crate::density::SnowRules;
use crate::flow::{FlowBoundary, FlowCells, KARMAN, MeanFlow, Voxel, solve_mean_flow};
use crate::snow::{Settled, SnowState};
use crate::transport::Occupancy;
use glam::Vec3;
use serde::Serialize;
use snowscape_core::{GridSpec, SolidGrid};
use snowscape_params::{DriftBoundary, SnowfallParams};

/// Air density, kg/m³ (−10 °C at sea level).
const RHO_AIR: f32 = 1.3;
/// Pomeroy & Gray's saltation coefficient c.
const C_SALT: f32 = 0.68;
/// Gravity, m/s².
const G: f32 = 9.81;
/// Saturation length of the saltation flux, metres.
pub const SATURATION_LENGTH: f32 = 1.0;
/// A step this many voxels high stops (up) or sheds (down) the flux.
const STEP_VOXELS: usize = 2;
/// Roughness length of a snow surface when the scene gives none (`roughness = 0`), metres
/// (0.1 mm; fresh snow is 0.01–1 mm).
pub const SNOW_Z0: f32 = 1.0e-4;
/// Most wind solves in one drifting run.
const MAX_SOLVES: u32 = 400;
/// Pseudo-time steps of a warm-started solve.
const WARM_STEPS: u32 = 40;
/// Shortest time between two solves of the wind, hours.
const RESOLVE_HOURS: f64 = 1.0;

/// The threshold friction velocity of new snow at ground temperature `t` (°C), m/s.
pub fn threshold_friction_velocity(t: f32) -> f32 {
    let x = ((t + 5.0) / 5.0).clamp(0.0, 1.0);
    0.20 + 0.30 * x * x
}

/// Pomeroy & Gray's saturated saltation flux at friction velocity `u_star` with threshold
/// `u_star_t`, kg per metre width and second (0 below the threshold).
pub fn saturated_flux(u_star: f32, u_star_t: f32) -> f32 {
    if u_star <= u_star_t {
        return 0.0;
    }
    C_SALT * RHO_AIR * u_star_t * (u_star * u_star - u_star_t * u_star_t) / (G * u_star)
}

/// Figures of the drifting, in `report.json` (`stages.accumulate.drift`).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct DriftReport {
    /// Simulated hours of wind.
    pub hours: f64,
    /// Threshold friction velocity used, m/s.
    pub threshold_u_star_m_s: f32,
    /// Largest friction velocity over the snow at any step, m/s.
    pub max_u_star_m_s: f32,
    /// Share of snow-covered columns above the threshold at the last step.
    pub drifting_fraction: f32,
    /// Bed steps taken.
    pub steps: u64,
    /// Times the mean wind was solved.
    pub wind_solves: u32,
    /// Parcels the wind took off the bed.
    pub parcels_eroded: u64,
    /// Parcels it put down again.
    pub parcels_deposited: u64,
    /// Parcels blown in through an open side.
    pub parcels_in: u64,
    /// Parcels blown out through an open side.
    pub parcels_out: u64,
    /// Parcels put down that fell out of the domain's bottom.
    pub parcels_lost: u64,
}

/// What the drifting hands the accumulation's accounts.
pub(crate) struct Moved<'a, 'b> {
    pub state: &'a mut SnowState<'b>,
    pub occ: &'a mut Occupancy,
    pub changed: &'a mut Vec<u32>,
}

/// The drifting state between steps.
pub(crate) struct Drifter {
    spec: GridSpec,
    flow_cell: f32,
    boundary: FlowBoundary,
    /// Open fraction per label (index = label).
    open_fraction: Vec<f32>,
    u_t: f32,
    z0: f32,
    /// Parcels per metre width and second per kg/m/s.
    per_kg: f64,
    stickiness: f32,
    flow: Option<MeanFlow>,
    /// Hours of drifting when the wind was last solved.
    solved_at: f64,
    /// Per column, the floor when the wind was last solved.
    floor_at_solve: Vec<usize>,
    /// Per column, parcels owed to the air (+) or by it (−).
    owed: Vec<f64>,
    /// Per column, parcels owed to the edge beside it (caught at a lee edge).
    owed_edge: Vec<f64>,
    /// Where a column's edge catch lands: (neighbour column, level).
    edge_at: Vec<Option<(usize, usize)>>,
    /// Voxels under the domain's top where the floor no longer drifts (two coarse cells).
    top_margin: usize,
    /// The columns in the order the wind passes them.
    order: Vec<usize>,
    /// Per column: does a screen stand in it?
    screen_col: Vec<bool>,
    /// Parcels in the air.
    pool: u64,
    /// Fractions of parcels blown in / out not yet whole.
    in_owed: f64,
    out_owed: f64,
    hours: f64,
    /// The incoming flux as a fraction of the saturated one.
    inflow: f64,
    /// Hours of drifting while the snow falls.
    during: f64,
    next_id: u64,
    seed: u64,
    /// The figures.
    pub report: DriftReport,
}

impl Drifter {
    /// A drifter for `params` (preset applied) over `solid`, or `None` when drifting is off
    /// or there is no wind. Parcel ids for the settling hash start at `first_id`.
    pub fn new(
        solid: &SolidGrid,
        params: &SnowfallParams,
        rules: &SnowRules,
        m: u8,
        first_id: u64,
        seed: u64,
        warm: Option<&MeanFlow>,
    ) -> Option<Self> {
        let d = &params.drift;
        let wind = Vec3::new(params.wind.x, 0.0, params.wind.z);
        if !d.enabled || wind.length() < 1e-3 {
            return None;
        }
        let spec = solid.spec;
        let u_t = if d.threshold > 0.0 {
            d.threshold
        } else {
            threshold_friction_velocity(params.ground_temperature)
        };
        let z0 = if params.roughness > 0.0 {
            params.roughness
        } else {
            SNOW_Z0
        };
        // No drifting where even three times the free wind's friction velocity at the
        // first coarse cell (speed-up over an obstacle's top is at most about twice) stays
        // below the threshold: the cover stays exactly as the snowfall laid it.
        // The falling flakes' wind grid's cells, so the first solve starts from its flow.
        let cell = warm.map_or_else(
            || crate::wind_grid::WindGridOptions::for_domain(&spec).cell,
            |f| f.spec.voxel,
        );
        let u_star_free = KARMAN * wind.length() / (cell / z0).max(1.0001).ln();
        if 3.0 * u_star_free <= u_t {
            return None;
        }
        let (ground_y, _) = crate::wind::scan_solid(solid);
        let max_label = solid.labels.as_slice().iter().copied().max().unwrap_or(0);
        let open_fraction = (0..=max_label).map(|l| params.open_fraction(l)).collect();
        let dims = spec.dims;
        let screen_col = (0..dims.nx * dims.nz)
            .map(|c| {
                (0..dims.ny).any(|j| {
                    let l = *solid.labels.get(c / dims.nz, j, c % dims.nz);
                    params.open_fraction(l) > 0.0
                })
            })
            .collect();
        let parcel_kg = rules.fresh_density_kg_m3 as f64 * (spec.voxel as f64).powi(3) / m as f64;
        let n_cols = spec.dims.nx * spec.dims.nz;
        Some(Drifter {
            spec,
            flow_cell: cell,
            boundary: FlowBoundary {
                wind,
                z0: params.roughness,
                ground_y: ground_y.unwrap_or(spec.origin.y),
                open: d.boundary == DriftBoundary::Open,
            },
            open_fraction,
            u_t,
            z0,
            per_kg: 1.0 / parcel_kg,
            stickiness: rules.stickiness,
            flow: warm.cloned(),
            solved_at: f64::NEG_INFINITY,
            top_margin: (2.0 * cell / spec.voxel).ceil() as usize,
            order: {
                let w = wind.normalize_or_zero();
                let key = |c: usize| (c / dims.nz) as f32 * w.x + (c % dims.nz) as f32 * w.z;
                let mut order: Vec<usize> = (0..n_cols).collect();
                order.sort_by(|&a, &b| key(a).total_cmp(&key(b)).then(a.cmp(&b)));
                order
            },
            screen_col,
            floor_at_solve: vec![0; n_cols],
            owed: vec![0.0; n_cols],
            owed_edge: vec![0.0; n_cols],
            edge_at: vec![None; n_cols],
            pool: 0,
            in_owed: 0.0,
            out_owed: 0.0,
            hours: 0.0,
            inflow: d.inflow as f64,
            during: d.during as f64,
            next_id: first_id,
            seed,
            report: DriftReport {
                threshold_u_star_m_s: u_t,
                ..Default::default()
            },
        })
    }

    /// Hours of drifting while the snow falls.
    pub fn during_hours(&self) -> f64 {
        self.during
    }

    /// Drifts until `to_hours` of wind have passed.
    pub fn advance(&mut self, mv: &mut Moved<'_, '_>, to_hours: f64) {
        let d = self.spec.dims;
        let h = self.spec.voxel;
        let m = mv.state.rules.m as f64;
        let open_fraction = self.open_fraction.clone();
        let screen = move |l: u16| open_fraction.get(l as usize).is_some_and(|&f| f > 0.0);
        let mut floors: Vec<usize> = (0..d.nx * d.nz)
            .map(|c| mv.state.floor(c / d.nz, c % d.nz, &screen))
            .collect();
        while self.hours < to_hours - 1e-9 {
            // The wind, solved again once the floor has moved half a coarse cell.
            let moved = floors
                .iter()
                .zip(&self.floor_at_solve)
                .map(|(&a, &b)| a.abs_diff(b))
                .max()
                .unwrap_or(0);
            let half_cell = ((0.5 * self.flow_cell / h).ceil() as usize).max(1);
            let first = self.report.wind_solves == 0;
            let due = moved >= half_cell && self.hours - self.solved_at >= RESOLVE_HOURS;
            if first || (due && self.report.wind_solves < MAX_SOLVES) {
                self.solve_wind(mv.state);
                self.floor_at_solve.clone_from(&floors);
                self.solved_at = self.hours;
            }
            let Some(flow) = &self.flow else { return };
            // Friction velocity and saturated flux per column (parcels per metre and second).
            let z_r = self.flow_cell;
            let ln_r = (z_r / self.z0).max(1.0001).ln();
            let mut dir = vec![Vec3::ZERO; d.nx * d.nz];
            let mut q_sat = vec![0.0f64; d.nx * d.nz];
            let (mut u_max, mut n_snow, mut n_drift) = (0.0f32, 0u64, 0u64);
            for c in 0..d.nx * d.nz {
                let (i, k) = (c / d.nz, c % d.nz);
                let f = floors[c];
                let y = self.spec.origin.y + h * f as f32 + z_r;
                let p = self.spec.center(i, 0, k);
                let u = flow.at(Vec3::new(p.x, y, p.z));
                let u_h = Vec3::new(u.x, 0.0, u.z);
                let speed = u_h.length();
                let u_star = KARMAN * speed / ln_r;
                dir[c] = if speed > 0.0 { u_h / speed } else { Vec3::ZERO };
                // Only snow gives the wind a flux (bare ground, a fence's column: none).
                let snowy = has_snow(mv.state, i, k, f) && !self.screen_col[c];
                q_sat[c] = if snowy {
                    saturated_flux(u_star, self.u_t) as f64 * self.per_kg
                } else {
                    0.0
                };
                if snowy {
                    n_snow += 1;
                    u_max = u_max.max(u_star);
                    n_drift += (u_star > self.u_t) as u64;
                }
            }
            self.report.max_u_star_m_s = self.report.max_u_star_m_s.max(u_max);
            self.report.drifting_fraction = n_drift as f32 / n_snow.max(1) as f32;
            if q_sat.iter().all(|&q| q == 0.0) && self.pool == 0 {
                // Nothing can move: the rest of the time changes nothing.
                self.hours = to_hours;
                break;
            }
            let rates = self.exchange(mv.state, &floors, &dir, &q_sat, self.boundary.open);
            // The step: half a voxel of snow in the fastest column, 1 s .. 15 min.
            let fastest = rates.bed.iter().fold(0.0f64, |a, &r| a.max(r.abs()));
            let left = (to_hours - self.hours) * 3600.0;
            let dt = if fastest > 0.0 {
                (0.5 * m / fastest).clamp(1.0, 900.0)
            } else {
                900.0
            }
            .min(left);
            self.hours += dt / 3600.0;
            self.report.steps += 1;
            // Whole parcels in and out of the air.
            self.in_owed += rates.inflow * dt;
            while self.in_owed >= 1.0 {
                self.in_owed -= 1.0;
                self.pool += 1;
                self.report.parcels_in += 1;
            }
            self.out_owed += rates.outflow * dt;
            while self.out_owed >= 1.0 && self.pool > 0 {
                self.out_owed -= 1.0;
                self.pool -= 1;
                self.report.parcels_out += 1;
            }
            for c in 0..d.nx * d.nz {
                self.owed[c] += rates.bed[c] * dt;
                self.owed_edge[c] += rates.edge[c] * dt;
                self.edge_at[c] = rates.edge_at[c];
            }
            for c in 0..d.nx * d.nz {
                let (i, k) = (c / d.nz, c % d.nz);
                // Erosion.
                while self.owed[c] >= 1.0 {
                    match mv.state.erode(i, k, floors[c]) {
                        Some(idx) => {
                            self.owed[c] -= 1.0;
                            self.pool += 1;
                            self.report.parcels_eroded += 1;
                            mv.occ.set(idx, mv.state.count[idx]);
                            mv.changed.push(idx as u32);
                            floors[c] = mv.state.floor(i, k, &screen);
                        }
                        None => {
                            self.owed[c] = 0.0;
                        }
                    }
                }
                // Deposition on the floor.
                while self.owed[c] <= -1.0 && self.pool > 0 {
                    self.owed[c] += 1.0;
                    let start = d.index(i, floors[c].min(d.ny - 1), k);
                    self.put(mv, start);
                    floors[c] = mv.state.floor(i, k, &screen);
                }
                // Caught at the edge.
                while self.owed_edge[c] >= 1.0 && self.pool > 0 {
                    self.owed_edge[c] -= 1.0;
                    let Some((n, level)) = self.edge_at[c] else {
                        self.owed_edge[c] = 0.0;
                        break;
                    };
                    let (a, b) = (n / d.nz, n % d.nz);
                    let start = d.index(a, level.min(d.ny - 1), b);
                    self.put(mv, start);
                    floors[n] = mv.state.floor(a, b, &screen);
                }
            }
        }
        self.report.hours = self.hours;
    }

    /// Puts one parcel from the air down at voxel `start` by the accumulation's rules.
    fn put(&mut self, mv: &mut Moved<'_, '_>, start: usize) {
        self.pool -= 1;
        let id = self.next_id;
        self.next_id += 1;
        match mv.state.settle(start, id, self.seed) {
            Settled::Into { idx, .. } => {
                self.report.parcels_deposited += 1;
                mv.occ.set(idx, mv.state.count[idx]);
                mv.changed.push(idx as u32);
            }
            Settled::Escaped => self.report.parcels_lost += 1,
        }
    }

    /// Lands the snow still in the air where the most is owed (then on the columns in
    /// order): called once, at the end.
    pub fn finish(&mut self, mv: &mut Moved<'_, '_>) {
        let d = self.spec.dims;
        let open_fraction = self.open_fraction.clone();
        let screen = move |l: u16| open_fraction.get(l as usize).is_some_and(|&f| f > 0.0);
        let mut order: Vec<usize> = (0..d.nx * d.nz).collect();
        order.sort_by(|&a, &b| self.owed[a].total_cmp(&self.owed[b]).then(a.cmp(&b)));
        let mut n = 0;
        while self.pool > 0 {
            let c = order[n % order.len()];
            n += 1;
            let (i, k) = (c / d.nz, c % d.nz);
            let f = mv.state.floor(i, k, &screen);
            self.put(mv, d.index(i, f.min(d.ny - 1), k));
        }
        self.report.hours = self.hours;
    }

    /// Solves the mean wind over the solid and the snow as it lies now.
    fn solve_wind(&mut self, state: &SnowState<'_>) {
        let m = state.rules.m;
        let labels = state.solid.labels.as_slice();
        let count = &state.count;
        let open = &self.open_fraction;
        let cells = FlowCells::from_voxels(&self.spec, self.flow_cell, |idx| {
            let l = labels[idx];
            if l == SolidGrid::AIR {
                if 2 * count[idx] >= m {
                    Voxel::Solid
                } else {
                    Voxel::Air
                }
            } else if l == SolidGrid::GROUND {
                Voxel::Solid
            } else {
                Voxel::Obstacle(open.get(l as usize).copied().unwrap_or(0.0))
            }
        });
        let steps = if self.flow.is_some() {
            WARM_STEPS
        } else {
            crate::flow::MAX_STEPS
        };
        self.flow = Some(solve_mean_flow(
            &cells,
            &self.boundary,
            self.flow.as_ref(),
            steps,
            crate::flow::STEADY,
        ));
        self.report.wind_solves += 1;
    }

    /// The steady saltation flux over the columns and what it asks of each bed (parcels
    /// per second: + erosion, − deposit), of each edge, and through the open sides.
    fn exchange(
        &self,
        state: &SnowState<'_>,
        floors: &[usize],
        dir: &[Vec3],
        q_sat: &[f64],
        open: bool,
    ) -> Rates {
        let d = self.spec.dims;
        let h = self.spec.voxel as f64;
        let area = h * h;
        let relax = area / SATURATION_LENGTH as f64;
        let n = d.nx * d.nz;
        let wind = self.boundary.wind.normalize_or_zero();
        let (open_x, open_z) = (open && wind.x.abs() >= 0.1, open && wind.z.abs() >= 0.1);
        // Columns in the order the wind passes them.
        let order = &self.order;
        let mut q = vec![0.0f64; n];
        let mut rates = Rates {
            bed: vec![0.0; n],
            edge: vec![0.0; n],
            edge_at: vec![None; n],
            inflow: 0.0,
            outflow: 0.0,
        };
        // Outflow of column c toward each side: (neighbour or None beyond an open side,
        // width share, blocked, edge level).
        let sides = |c: usize| -> [(Option<usize>, f64, Flow); 2] {
            let (i, k) = (c / d.nz, c % d.nz);
            let u = dir[c];
            let mut out = [(None, 0.0, Flow::Open), (None, 0.0, Flow::Open)];
            for (s, (comp, di, dk, is_open)) in [
                (u.x, u.x.signum() as i64, 0i64, open_x),
                (u.z, 0, u.z.signum() as i64, open_z),
            ]
            .into_iter()
            .enumerate()
            {
                if comp == 0.0 {
                    continue;
                }
                let w = comp.abs() as f64 * h;
                let nb = neighbour(d, i, k, di, dk, is_open);
                let flow = match nb {
                    Some(nc) => {
                        let (fc, fnb) = (floors[c], floors[nc]);
                        if fnb > fc + STEP_VOXELS {
                            Flow::Blocked
                        } else if fnb + STEP_VOXELS < fc {
                            Flow::Edge(fc.saturating_sub(1))
                        } else {
                            Flow::Open
                        }
                    }
                    None => Flow::Open,
                };
                out[s] = (nb, w, flow);
            }
            out
        };
        // Gauss–Seidel sweeps along the wind (reversed flow and the tiled sides need more
        // than one).
        let mut inflow_of = vec![0.0f64; n];
        for _sweep in 0..4 {
            inflow_of.iter_mut().for_each(|v| *v = 0.0);
            rates.inflow = 0.0;
            rates.outflow = 0.0;
            // Inflow through open sides: the saturated flux of the column it enters.
            if open {
                for c in 0..n {
                    let (i, k) = (c / d.nz, c % d.nz);
                    let u = dir[c];
                    for (comp, di, dk, is_open) in [
                        (u.x, -(u.x.signum() as i64), 0i64, open_x),
                        (u.z, 0, -(u.z.signum() as i64), open_z),
                    ] {
                        if comp != 0.0 && is_open && neighbour(d, i, k, di, dk, true).is_none() {
                            let f = self.inflow_fraction() * q_sat[c] * comp.abs() as f64 * h;
                            inflow_of[c] += f;
                            rates.inflow += f;
                        }
                    }
                }
            }
            for &c in order {
                let (i, k) = (c / d.nz, c % d.nz);
                let out = sides(c);
                let w: f64 = out.iter().map(|o| o.1).sum();
                let f_in = inflow_of[c];
                let mut qc = (f_in + q_sat[c] * relax) / (w + relax);
                let erodible = has_snow(state, i, k, floors[c]);
                let w_pass: f64 = out
                    .iter()
                    .map(|o| match o.2 {
                        Flow::Blocked => 0.0,
                        _ => o.1,
                    })
                    .sum();
                // Near the domain's top the wind is the lid's, not resolved: snow there
                // neither goes nor comes (a pillar on a chimney grew to the top before).
                let near_top = floors[c] + self.top_margin >= d.ny;
                if self.screen_col[c] || near_top || (!erodible && qc * w_pass > f_in) {
                    // A screen's column passes the flux on (snow drifts around a fence, not
                    // onto its boards); bare ground gives none.
                    qc = if w_pass > 0.0 { f_in / w_pass } else { 0.0 };
                }
                q[c] = qc;
                let mut f_out = 0.0;
                rates.edge[c] = 0.0;
                rates.edge_at[c] = None;
                for (nb, wi, flow) in out {
                    let f = qc * wi;
                    match flow {
                        Flow::Blocked => {}
                        Flow::Edge(level) => {
                            let caught = f * self.stickiness as f64;
                            rates.edge[c] += caught;
                            rates.edge_at[c] = nb.map(|nc| (nc, level));
                            f_out += f;
                            if let Some(nc) = nb {
                                inflow_of[nc] += f - caught;
                            }
                        }
                        Flow::Open => {
                            f_out += f;
                            match nb {
                                Some(nc) => inflow_of[nc] += f,
                                None => rates.outflow += f,
                            }
                        }
                    }
                }
                // Bed → air: what leaves (including the edge's catch, counted as leaving the
                // column) less what came in.
                rates.bed[c] = f_out - f_in;
            }
        }
        rates
    }

    /// The incoming flux as a fraction of the saturated one (open sides).
    fn inflow_fraction(&self) -> f64 {
        self.inflow
    }
}

/// Where a column's flux goes on one side.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Flow {
    Open,
    /// A step up too high: the flux stops (deposits) here.
    Blocked,
    /// A drop: a share is caught beside the edge at this level (beside the edge's top
    /// solid or full snow voxel, which can hold it sideways).
    Edge(usize),
}

/// Per-column rates of one step, parcels per second.
struct Rates {
    bed: Vec<f64>,
    edge: Vec<f64>,
    edge_at: Vec<Option<(usize, usize)>>,
    inflow: f64,
    outflow: f64,
}

/// The column beside (i, k) by (di, dk): across a tiled side the opposite column, across an
/// open side none.
fn neighbour(
    d: snowscape_core::Dims,
    i: usize,
    k: usize,
    di: i64,
    dk: i64,
    open: bool,
) -> Option<usize> {
    let (a, b) = (i as i64 + di, k as i64 + dk);
    let inside = |x: i64, n: usize| x >= 0 && (x as usize) < n;
    if inside(a, d.nx) && inside(b, d.nz) {
        return Some(a as usize * d.nz + b as usize);
    }
    if open {
        return None;
    }
    Some(a.rem_euclid(d.nx as i64) as usize * d.nz + b.rem_euclid(d.nz as i64) as usize)
}

/// Does column (i, k) have snow on its floor to give the wind?
fn has_snow(state: &SnowState<'_>, i: usize, k: usize, floor: usize) -> bool {
    let d = state.dims;
    (floor < d.ny && state.parcels(i, floor, k) > 0)
        || (floor > 0 && *state.solid.labels.get(i, floor - 1, k) == SolidGrid::AIR)
}
