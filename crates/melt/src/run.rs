//! The melt stage's loop: surface, energy, conduction, water, support, once per step.

use crate::balance::{Weather, add};
use crate::checkpoint::MeltCheckpoint;
use crate::conduct::{Links, conduct};
use crate::physics::{self, L_F};
use crate::rays::{Hit, Occluders};
use crate::state::Cells;
use crate::support::fall;
use crate::surface::{Field, Surface, View, view, warm_spheres};
use crate::water::{columns, phase_step};
use crate::{EnergyTerms, Forcing, MeltError, MeltInput, MeltReport, MeltState, Melted};
use glam::Vec3;
use rayon::prelude::*;
use snowscape_core::{Grid3, Progress, SolidGrid};
use std::ops::ControlFlow;
use std::time::Instant;

/// Simulated seconds between full recomputations of what every surface voxel sees. Between
/// them a voxel's view is recomputed when it newly becomes surface or its normal has turned
/// by more than [`VIEW_TURN_COS`] since its view was taken; a voxel uncovered by the melt of
/// the one above it starts from that one's view.
pub const VIEW_REFRESH_S: f64 = 6.0 * 3600.0;
/// Cosine of the turn of a surface normal that makes its cached view stale (about 15°).
pub const VIEW_TURN_COS: f32 = 0.966;

/// Melts the cover of `input` for `input.params.hours`.
pub fn melt(input: &MeltInput, progress: &dyn Progress) -> Result<Melted, MeltError> {
    melt_with_frames(input, progress, &mut |_, _| {})
}

/// [`melt`], handing `frame` the state every `params.frame_interval` hours from the start
/// (the start itself included) with the seconds since the start: a time-lapse.
pub fn melt_with_frames(
    input: &MeltInput,
    progress: &dyn Progress,
    frame: &mut dyn FnMut(f64, MeltState),
) -> Result<Melted, MeltError> {
    melt_resumable(
        input,
        progress,
        frame,
        MeltResume {
            from: None,
            hook: &mut |_| match progress.stop_requested() {
                true => ControlFlow::Break(()),
                false => ControlFlow::Continue(()),
            },
        },
    )
}

/// A resumable melt's start and its say between steps.
pub struct MeltResume<'a> {
    /// Go on from this checkpoint (of the same input) rather than from the start.
    pub from: Option<MeltCheckpoint>,
    /// Called before every step but the first: it may save [`MeltPoint::checkpoint`], and
    /// `ControlFlow::Break` stops the melt there with [`MeltError::Stopped`].
    pub hook: &'a mut dyn FnMut(&MeltPoint<'_>) -> ControlFlow<()>,
}

/// The point between two steps where the melt can be saved and stopped.
pub struct MeltPoint<'a> {
    m: &'a Melting<'a>,
    step: u64,
    steps: u64,
    frames: u64,
}

impl MeltPoint<'_> {
    /// Steps done.
    pub fn step(&self) -> u64 {
        self.step
    }

    /// Steps of the whole melt.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The state here, to save and resume from.
    pub fn checkpoint(&self) -> MeltCheckpoint {
        let m = self.m;
        MeltCheckpoint {
            step: self.step,
            steps: self.steps,
            frames: self.frames,
            cells: m.cells.clone(),
            views: m.views.clone(),
            candidates: m.candidates.clone(),
            last_refresh: m.last_refresh,
            emptied_since: m.emptied_since,
            report: m.report,
            accounts: [m.heat_before, m.melted, m.refrozen, m.drained, m.to_ground],
        }
    }
}

/// [`melt_with_frames`], resumable: from `resume.from` if given, asking `resume.hook` between
/// steps whether to go on. The state and report (apart from timings) are the uninterrupted
/// melt's, bit for bit; the frames before the checkpoint were handed out by the run that
/// saved it.
pub fn melt_resumable(
    input: &MeltInput,
    progress: &dyn Progress,
    frame: &mut dyn FnMut(f64, MeltState),
    resume: MeltResume<'_>,
) -> Result<Melted, MeltError> {
    let started = Instant::now();
    check(input)?;
    let mut m = Melting::new(input);
    let steps = input.params.steps();
    let dt = input.params.hours as f64 * 3600.0 / steps as f64;
    let every = input.params.frame_interval as f64 * 3600.0;
    let (first, mut frames) = match resume.from {
        Some(cp) => {
            let at = (cp.step, cp.frames);
            m.restore(cp, steps)?;
            at
        }
        None => (0, 0),
    };
    if every > 0.0 && first == 0 {
        frame(0.0, m.cells.to_state());
        frames += 1;
    }
    for s in first..steps {
        if s > first {
            let point = MeltPoint {
                m: &m,
                step: s,
                steps,
                frames,
            };
            if (resume.hook)(&point).is_break() {
                return Err(MeltError::Stopped { done: s, steps });
            }
        }
        let (t0, t1, t_mid) = (s as f64 * dt, (s + 1) as f64 * dt, (s as f64 + 0.5) * dt);
        m.see(t_mid);
        m.absorb(t_mid, dt);
        m.conduct(dt);
        let emptied = m.water(dt);
        m.settle(
            emptied,
            (t1 / 3600.0).floor() > (t0 / 3600.0).floor() || s + 1 == steps,
        );
        if every > 0.0 && (t1 / every + 1e-9).floor() > (t0 / every + 1e-9).floor() {
            frame(t1, m.cells.to_state());
            frames += 1;
        }
        progress.set((s + 1) as f32 / steps as f32);
    }
    let mut report = m.finish(steps);
    report.seconds = started.elapsed().as_secs_f64();
    Ok(Melted {
        state: m.cells.to_state(),
        report,
    })
}

/// Refuses inputs the stage cannot work with.
fn check(input: &MeltInput) -> Result<(), MeltError> {
    let dims = input.solid.labels.dims();
    if input.snow.dims() != dims {
        return Err(MeltError::Dims {
            snow: input.snow.dims().as_array(),
            solid: dims.as_array(),
        });
    }
    if !(input.snow_density > 0.0 && input.snow_density <= physics::RHO_ICE as f32) {
        return Err(MeltError::Input(format!(
            "snow density must lie in 0 < ρ <= 917 kg/m³, found {}",
            input.snow_density
        )));
    }
    Ok(())
}

/// A melt in progress: the cells and everything derived from them that steps keep.
struct Melting<'a> {
    input: &'a MeltInput<'a>,
    cells: Cells,
    /// What rays see (objects and half-full snow).
    occ: Occluders,
    /// Each warm object's bounding sphere.
    spheres: Vec<(Vec3, f32)>,
    /// Per cell, the view cached with the normal it was taken for.
    views: Vec<Option<(Vec3, View)>>,
    last_refresh: f64,
    surface: Surface,
    /// The cells of each column, top first (for the water).
    cols: Vec<((usize, usize), Vec<u32>)>,
    field: Field,
    links: Links,
    /// Cells whose ice or fill changed in the last water step.
    changed: Vec<u32>,
    /// Where the next surface can be (`None`: anywhere, after snow moved).
    candidates: Option<Vec<u32>>,
    /// Voxels emptied since support was last checked.
    emptied_since: u64,
    report: MeltReport,
    heat_before: f64,
    /// Per m³ of voxel, summed: ice melted, water refrozen, water drained, heat into solids.
    melted: f64,
    refrozen: f64,
    drained: f64,
    to_ground: f64,
}

impl<'a> Melting<'a> {
    fn new(input: &'a MeltInput<'a>) -> Self {
        let solid = input.solid;
        let cells = Cells::new(
            input.snow,
            solid.spec.voxel as f64,
            input.snow_density as f64,
            input.snow_temperature.min(0.0) as f64,
            input.grain_size as f64,
        );
        let report = MeltReport {
            hours: input.params.hours as f64,
            snow_volume_before_m3: cells.snow_volume(),
            ice_before_kg: cells.ice_kg(),
            snow_voxels: cells.len() as u64,
            ..Default::default()
        };
        Self {
            input,
            occ: Occluders::new(solid, input.snow),
            spheres: warm_spheres(solid, &input.warm),
            views: vec![None; cells.len()],
            last_refresh: f64::NEG_INFINITY,
            surface: Surface::default(),
            cols: columns(&cells),
            field: Field::new(&cells, solid),
            links: Links::new(&cells),
            changed: Vec::new(),
            candidates: None,
            emptied_since: 0,
            heat_before: cells.heat_j(),
            report,
            cells,
            melted: 0.0,
            refrozen: 0.0,
            drained: 0.0,
            to_ground: 0.0,
        }
    }

    /// Puts the melt as `cp` saved it (of a melt of `steps` steps on this input), building
    /// what rays see, the field, the links and the columns again from the cells.
    fn restore(&mut self, cp: MeltCheckpoint, steps: u64) -> Result<(), MeltError> {
        let c = &cp.cells;
        if c.dims != self.cells.dims || c.h.to_bits() != self.cells.h.to_bits() {
            return Err(MeltError::Checkpoint(format!(
                "grid {:?} of {} m, this melt's {:?} of {} m",
                c.dims.as_array(),
                c.h,
                self.cells.dims.as_array(),
                self.cells.h
            )));
        }
        if cp.steps != steps || cp.step == 0 || cp.step >= steps || cp.views.len() > c.len() {
            return Err(MeltError::Checkpoint(format!(
                "step {} of {}, this melt has {steps} steps",
                cp.step, cp.steps
            )));
        }
        let bad = |why: &str| Err(MeltError::Checkpoint(why.to_string()));
        let n = c.len();
        let mut index = vec![crate::state::NONE; c.dims.len()];
        for (cell, &v) in c.voxel.iter().enumerate() {
            match index.get_mut(v as usize) {
                Some(slot) if *slot == crate::state::NONE => *slot = cell as u32,
                _ => return bad("a cell outside the grid, or two in one voxel"),
            }
        }
        let warm = self.input.warm.len();
        if cp.views.iter().flatten().any(|(_, v)| v.warm.len() != warm)
            || cp.candidates.iter().flatten().any(|&k| k as usize >= n)
        {
            return bad("its views or surface candidates do not fit this melt");
        }
        let mut cp = cp;
        cp.cells.index = index;
        let c = &cp.cells;
        let solid = self.input.solid;
        // What rays see: snow where a voxel is at least half full, as the steps keep it.
        let mut fill = Grid3::<f32>::new(c.dims);
        for (&v, &f) in c.voxel.iter().zip(&c.fill) {
            fill.as_mut_slice()[v as usize] = f as f32;
        }
        self.occ = Occluders::new(solid, &fill);
        self.cols = columns(c);
        self.field = Field::new(c, solid);
        self.links = Links::new(c);
        self.cells = cp.cells;
        self.views = cp.views;
        self.candidates = cp.candidates;
        self.last_refresh = cp.last_refresh;
        self.emptied_since = cp.emptied_since;
        self.report = cp.report;
        [
            self.heat_before,
            self.melted,
            self.refrozen,
            self.drained,
            self.to_ground,
        ] = cp.accounts;
        Ok(())
    }

    /// Step 1: the surface and what it sees at `t_mid` seconds.
    fn see(&mut self, t_mid: f64) {
        let lap = Instant::now();
        self.surface = match &self.candidates {
            Some(c) => Surface::find_among(&self.cells, &self.field, c),
            None => Surface::find(&self.cells, &self.field),
        };
        self.report.surface_seconds += lap.elapsed().as_secs_f64();
        let lap = Instant::now();
        self.views.resize(self.cells.len(), None);
        if t_mid - self.last_refresh >= VIEW_REFRESH_S {
            self.last_refresh = t_mid;
            self.views.iter_mut().for_each(|v| *v = None);
        }
        refresh_views(
            &mut self.views,
            &self.surface,
            &self.occ,
            &self.cells,
            self.input,
            &self.spheres,
        );
        self.report.view_seconds += lap.elapsed().as_secs_f64();
    }

    /// Step 2: energy into the surface (and from the ground) over `dt`, as heat in the cells.
    fn absorb(&mut self, t_mid: f64, dt: f64) {
        let lap = Instant::now();
        let (gains, terms) = surface_energy(
            &self.surface,
            &self.views,
            &self.occ,
            &self.cells,
            self.input,
            t_mid,
            dt,
        );
        add(&mut self.report.energy, &terms, 1.0);
        let v = self.cells.volume();
        for (c, e) in gains {
            self.cells.heat[c as usize] += e / v;
        }
        self.report.energy_seconds += lap.elapsed().as_secs_f64();
    }

    /// Step 3: conduction for `dt`.
    fn conduct(&mut self, dt: f64) {
        let lap = Instant::now();
        self.report.conduction_substeps += conduct(&mut self.cells, &self.links, dt);
        self.report.conduction_seconds += lap.elapsed().as_secs_f64();
    }

    /// Step 4: melt, refreeze, percolate; wet grains grow over `dt`. Returns the voxels emptied.
    fn water(&mut self, dt: f64) -> u64 {
        let lap = Instant::now();
        self.changed.clear();
        let acc = phase_step(
            &mut self.cells,
            self.input.solid,
            &self.cols,
            &mut self.changed,
        );
        self.melted += acc.melted;
        self.refrozen += acc.refrozen;
        self.drained += acc.drained;
        self.to_ground += acc.to_ground;
        grow_grains(&mut self.cells, dt);
        self.report.water_seconds += lap.elapsed().as_secs_f64();
        acc.emptied
    }

    /// Step 5: the occluders, links and field follow the changed cells; when `check_support`
    /// and voxels have emptied since the last check, snow without support falls.
    fn settle(&mut self, emptied: u64, check_support: bool) {
        let lap = Instant::now();
        let cells = &self.cells;
        let mut changed = false;
        for c in 0..cells.len() {
            let v = cells.voxel[c] as usize;
            if occ_is_snow(&self.occ, v) != (cells.fill[c] >= 0.5) {
                self.occ.set_snow(v, cells.fill[c] as f32);
                changed = true;
            }
        }
        self.emptied_since += emptied;
        let mut fell = false;
        if self.emptied_since > 0 && check_support {
            self.emptied_since = 0;
            let moved = fall(&mut self.cells, self.input.solid);
            if moved > 0.0 {
                fell = true;
                self.report.fallen_kg += moved;
                for c in 0..self.cells.len() {
                    self.occ
                        .set_snow(self.cells.voxel[c] as usize, self.cells.fill[c] as f32);
                }
                changed = true;
                self.views.resize(self.cells.len(), None);
                self.cols = columns(&self.cells);
            }
        }
        if changed {
            self.occ.finish_updates();
        }
        // The next surface: this one, and the neighbours of the voxels that emptied.
        self.candidates =
            (!fell).then(|| next_candidates(&self.cells, &self.surface, &self.changed));
        // After a fall the cells' neighbours changed wholesale (and cells were added).
        if fell || self.cells.len() != self.links.next.len() {
            self.links = Links::new(&self.cells);
        } else {
            self.links.update(&self.cells);
        }
        self.field.update(&self.cells);
        self.report.water_seconds += lap.elapsed().as_secs_f64();
    }

    /// The account after `steps` steps.
    fn finish(&self, steps: u64) -> MeltReport {
        let v = self.cells.volume();
        let mut r = self.report;
        r.steps = steps;
        r.surface_voxels = self.surface.len() as u64;
        r.energy_absorbed_j = r.energy.net();
        r.sensible_heat_change_j = self.cells.heat_j() - self.heat_before;
        r.latent_melt_j = self.melted * v * L_F;
        r.latent_refreeze_j = self.refrozen * v * L_F;
        r.passed_to_ground_j = self.to_ground * v;
        r.meltwater_kg = self.melted * v;
        r.refrozen_kg = self.refrozen * v;
        r.drained_kg = self.drained * v;
        r.water_held_kg = self.cells.water_kg();
        r.ice_after_kg = self.cells.ice_kg();
        r.snow_volume_after_m3 = self.cells.snow_volume();
        r
    }
}

/// The cells that can be surface next step: the surface's cells and the face-neighbours of
/// the `changed` cells that have no ice left, in increasing order.
fn next_candidates(cells: &Cells, surface: &Surface, changed: &[u32]) -> Vec<u32> {
    let d = cells.dims;
    let mut out = surface.cells.clone();
    for &c in changed {
        if cells.has_snow(c as usize) {
            continue;
        }
        let (i, j, k) = d.coords(cells.voxel[c as usize] as usize);
        for &(di, dj, dk) in &crate::surface::NEIGHBOURS {
            let (ni, nj, nk) = (i as i64 + di, j as i64 + dj, k as i64 + dk);
            if ni < 0 || nj < 0 || nk < 0 {
                continue;
            }
            let (ni, nj, nk) = (ni as usize, nj as usize, nk as usize);
            if ni >= d.nx || nj >= d.ny || nk >= d.nz {
                continue;
            }
            let n = cells.index[d.index(ni, nj, nk)];
            if n != crate::state::NONE {
                out.push(n);
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

fn occ_is_snow(occ: &Occluders, v: usize) -> bool {
    occ.code_at(v) == crate::rays::SNOW
}

/// Computes the view of every surface voxel that has none cached.
fn refresh_views(
    views: &mut [Option<(Vec3, View)>],
    surface: &Surface,
    occ: &Occluders,
    cells: &Cells,
    input: &MeltInput,
    spheres: &[(Vec3, f32)],
) {
    if input.forcing != Forcing::Weather {
        return;
    }
    // A voxel that became surface because the one above it melted away sees what that one
    // saw, one voxel lower: it takes over its view when their normals agree.
    let d = cells.dims;
    for (&c, &n) in surface.cells.iter().zip(&surface.normal) {
        let c = c as usize;
        if views[c].is_some() {
            continue;
        }
        let (i, j, k) = d.coords(cells.voxel[c] as usize);
        if j + 1 >= d.ny {
            continue;
        }
        let above = cells.index[d.index(i, j + 1, k)];
        if above == crate::state::NONE || cells.has_snow(above as usize) {
            continue;
        }
        if let Some((n0, v)) = &views[above as usize]
            && n0.dot(n) >= VIEW_TURN_COS
        {
            views[c] = Some((*n0, v.clone()));
        }
    }
    let todo: Vec<(usize, Vec3)> = surface
        .cells
        .iter()
        .zip(&surface.normal)
        .filter(|&(c, n)| match &views[*c as usize] {
            Some((n0, _)) => n0.dot(*n) < VIEW_TURN_COS,
            None => true,
        })
        .map(|(&c, &n)| (c as usize, n))
        .collect();
    let fresh: Vec<(usize, View)> = todo
        .par_iter()
        .map(|&(c, n)| {
            (
                c,
                view(
                    occ,
                    cells,
                    c,
                    n,
                    input.params.sky_samples as usize,
                    &input.warm,
                    spheres,
                    &input.emissivity,
                ),
            )
        })
        .collect();
    for ((c, v), (_, n)) in fresh.into_iter().zip(&todo) {
        views[c] = Some((*n, v));
    }
}

/// The energy each surface cell (and each cell on the ground) takes in over the step, J, in
/// cell order, and the terms summed in that order.
fn surface_energy(
    surface: &Surface,
    views: &[Option<(Vec3, View)>],
    occ: &Occluders,
    cells: &Cells,
    input: &MeltInput,
    t_mid: f64,
    dt: f64,
) -> (Vec<(u32, f64)>, EnergyTerms) {
    let p = input.params;
    let v = cells.volume();
    let mut terms = EnergyTerms::default();
    let mut gains: Vec<(u32, f64)> = Vec::with_capacity(surface.len());
    match input.forcing {
        Forcing::Constant(q) => {
            for (&c, &a) in surface.cells.iter().zip(&surface.area) {
                let e = q * a * dt;
                terms.prescribed_j += e;
                gains.push((c, e));
            }
        }
        Forcing::Weather => {
            let (sun, elev) = input.sun.at(t_mid);
            let weather = Weather::new(p, input.irradiance as f64, sun, elev, &input.warm);
            let days = p.snow_age as f64 + t_mid / 86400.0;
            let per_cell: Vec<(u32, f64, EnergyTerms)> = (0..surface.len())
                .into_par_iter()
                .map(|s| {
                    let c = surface.cells[s] as usize;
                    let (n, a) = (surface.normal[s], surface.area[s]);
                    let lit = weather.direct_normal > 0.0 && n.dot(sun) > 0.0 && {
                        let o = crate::surface::ray_origin(cells, c, n);
                        occ.trace(o, sun, crate::surface::RAY_SKIP) == Hit::Sky
                    };
                    let albedo = physics::albedo(days, cells.wet[c]);
                    let capacity = physics::C_ICE * cells.ice[c] * v / a;
                    let view = &views[c].as_ref().expect("a view for every surface voxel").1;
                    let (e, t) =
                        weather.absorb(n, albedo, lit, view, cells.temperature(c), capacity, dt);
                    (c as u32, e * a, scaled(&t, a))
                })
                .collect();
            for (c, e, t) in per_cell {
                add(&mut terms, &t, 1.0);
                gains.push((c, e));
            }
            // The ground's heat into the snow lying on it.
            if p.ground_flux != 0.0 {
                let d = cells.dims;
                let e = p.ground_flux as f64 * cells.h * cells.h * dt;
                for c in 0..cells.len() {
                    if !cells.has_snow(c) {
                        continue;
                    }
                    let (i, j, k) = d.coords(cells.voxel[c] as usize);
                    if j > 0 && *input.solid.labels.get(i, j - 1, k) == SolidGrid::GROUND {
                        terms.ground_j += e;
                        gains.push((c as u32, e));
                    }
                }
            }
        }
    }
    (gains, terms)
}

fn scaled(t: &EnergyTerms, a: f64) -> EnergyTerms {
    let mut out = EnergyTerms::default();
    add(&mut out, t, a);
    out
}

/// Wet snow coarsens: melt forms of at least [`physics::MELT_FORM_GRAIN`], then Brun's growth,
/// while it holds liquid water.
fn grow_grains(cells: &mut Cells, dt: f64) {
    let (ice, water) = (&cells.ice, &cells.water);
    cells
        .grain
        .par_iter_mut()
        .enumerate()
        .for_each(|(c, grain)| {
            // Brun's law is for wet snow: grains grow while the voxel holds liquid water.
            if ice[c] <= 0.0 || water[c] <= 0.0 {
                return;
            }
            let theta = 100.0 * water[c] / (ice[c] + water[c]);
            let g = grain.max(physics::MELT_FORM_GRAIN);
            *grain = physics::wet_grain_growth(g, theta, dt);
        });
}
