//! The melt stage's loop: surface, energy, conduction, water, support, once per step.

use crate::balance::{Weather, add};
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
use snowscape_core::{Progress, SolidGrid};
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
    let started = Instant::now();
    let (solid, p) = (input.solid, input.params);
    let dims = solid.labels.dims();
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
    let h = solid.spec.voxel as f64;
    let mut cells = Cells::new(
        input.snow,
        h,
        input.snow_density as f64,
        input.snow_temperature.min(0.0) as f64,
        input.grain_size as f64,
    );
    let v = cells.volume();
    let mut occ = Occluders::new(solid, input.snow);
    let spheres = warm_spheres(solid, &input.warm);
    let mut views: Vec<Option<(Vec3, View)>> = vec![None; cells.len()];
    let mut report = MeltReport {
        hours: p.hours as f64,
        snow_volume_before_m3: cells.snow_volume(),
        ice_before_kg: cells.ice_kg(),
        snow_voxels: cells.len() as u64,
        ..Default::default()
    };
    let heat_before = cells.heat_j();
    let steps = p.steps();
    let dt = p.hours as f64 * 3600.0 / steps as f64;
    let mut last_refresh = f64::NEG_INFINITY;
    let (mut melted, mut refrozen, mut drained, mut to_ground) = (0.0, 0.0, 0.0, 0.0);
    let mut surface = Surface::default();
    let mut cols = columns(&cells);
    let mut field = Field::new(&cells, solid);
    let mut links = Links::new(&cells);
    let every = p.frame_interval as f64 * 3600.0;
    if every > 0.0 {
        frame(0.0, cells.to_state());
    }
    let mut changed_cells: Vec<u32> = Vec::new();
    let mut emptied_since = 0u64;

    for s in 0..steps {
        let t_mid = (s as f64 + 0.5) * dt;
        // 1. The surface and what it sees.
        let lap = Instant::now();
        surface = Surface::find(&cells, &field);
        report.surface_seconds += lap.elapsed().as_secs_f64();
        let lap = Instant::now();
        views.resize(cells.len(), None);
        if t_mid - last_refresh >= VIEW_REFRESH_S {
            last_refresh = t_mid;
            views.iter_mut().for_each(|v| *v = None);
        }
        refresh_views(&mut views, &surface, &occ, &cells, input, &spheres);
        report.view_seconds += lap.elapsed().as_secs_f64();
        let lap = Instant::now();

        // 2. Energy into the surface (and from the ground), as a heat change per cell.
        let (gains, terms) = surface_energy(&surface, &views, &occ, &cells, input, t_mid, dt);
        add(&mut report.energy, &terms, 1.0);
        for (c, e) in gains {
            cells.heat[c as usize] += e / v;
        }

        report.energy_seconds += lap.elapsed().as_secs_f64();

        // 3. Conduction.
        let lap = Instant::now();
        report.conduction_substeps += conduct(&mut cells, &links, dt);
        report.conduction_seconds += lap.elapsed().as_secs_f64();
        let lap = Instant::now();

        // 4. Melt, refreeze, percolate.
        let fallen_before = report.fallen_kg;
        changed_cells.clear();
        let acc = phase_step(&mut cells, solid, &cols, &mut changed_cells);
        melted += acc.melted;
        refrozen += acc.refrozen;
        drained += acc.drained;
        to_ground += acc.to_ground;
        grow_grains(&mut cells, dt);

        // 5. Occluders follow the fill; snow without support falls.
        let mut changed = false;
        for c in 0..cells.len() {
            let before = occ_is_snow(&occ, cells.voxel[c] as usize);
            let after = cells.fill[c] >= 0.5;
            if before != after {
                occ.set_snow(cells.voxel[c] as usize, cells.fill[c] as f32);
                changed = true;
            }
        }
        // Support is checked once per simulated hour (and at the last step) when voxels
        // have emptied since the last check: a walk over every snow voxel.
        emptied_since += acc.emptied;
        let hour = ((s + 1) as f64 * dt / 3600.0).floor() > (s as f64 * dt / 3600.0).floor();
        if emptied_since > 0 && (hour || s + 1 == steps) {
            emptied_since = 0;
            let moved = fall(&mut cells, solid);
            if moved > 0.0 {
                report.fallen_kg += moved;
                for c in 0..cells.len() {
                    occ.set_snow(cells.voxel[c] as usize, cells.fill[c] as f32);
                }
                changed = true;
                views.resize(cells.len(), None);
                cols = columns(&cells);
            }
        }
        if changed {
            occ.finish_updates();
        }
        // After a fall the cells' neighbours changed wholesale (and cells were added).
        if cells.len() != links.next.len() || report.fallen_kg > fallen_before {
            links = Links::new(&cells);
        } else {
            links.refresh(&cells, &changed_cells);
        }
        field.update(&cells);
        report.water_seconds += lap.elapsed().as_secs_f64();
        if every > 0.0 {
            let (t0, t1) = (s as f64 * dt, (s + 1) as f64 * dt);
            if (t1 / every + 1e-9).floor() > (t0 / every + 1e-9).floor() {
                frame(t1, cells.to_state());
            }
        }
        progress.set((s + 1) as f32 / steps as f32);
    }

    report.steps = steps;
    report.surface_voxels = surface.len() as u64;
    report.energy_absorbed_j = report.energy.net();
    report.sensible_heat_change_j = cells.heat_j() - heat_before;
    report.latent_melt_j = melted * v * L_F;
    report.latent_refreeze_j = refrozen * v * L_F;
    report.passed_to_ground_j = to_ground * v;
    report.meltwater_kg = melted * v;
    report.refrozen_kg = refrozen * v;
    report.drained_kg = drained * v;
    report.water_held_kg = cells.water_kg();
    report.ice_after_kg = cells.ice_kg();
    report.snow_volume_after_m3 = cells.snow_volume();
    report.seconds = started.elapsed().as_secs_f64();
    Ok(Melted {
        state: cells.to_state(),
        report,
    })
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
                        let (i, j, k) = cells.dims.coords(cells.voxel[c] as usize);
                        let o = Vec3::new(i as f32 + 0.5, j as f32 + 0.5, k as f32 + 0.5);
                        occ.trace(o, sun, 0.9) == Hit::Sky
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
