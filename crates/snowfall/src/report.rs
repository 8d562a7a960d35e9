//! The figures of `stages.accumulate` in `report.json` (docs/design.md section 3).
//!
//! Besides the contract's figures (parcels launched / settled / escaped, snow volume, fresh
//! density, mean depth on open level ground) the report carries what the two virtual
//! temperatures made of the snow (habit, flake size, fall speed, stickiness, repose angle,
//! lateral support, overhang), so a user can see why the cover looks as it does.
//!
//! "Open level ground" is every column whose topmost solid is ground, with no object voxel
//! in it or within 5 voxels (or 5 cm) around it, and whose ground top is level with its 8
//! neighbours; the depth there is the snow in the column times the voxel edge.

use crate::accumulate::AccumulateCounts;
use crate::density::SnowRules;
use crate::habit::{FlakeType, Habit};
use crate::wind_grid::WindGrid;
use serde::Serialize;
use snowscape_core::{Grid3, SolidGrid, Warning};
use snowscape_params::SnowfallParams;

/// Figures of one accumulation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AccumulateReport {
    /// Parcels released.
    pub parcels_launched: u64,
    /// Parcels in the snow grid.
    pub parcels_settled: u64,
    /// Parcels that left the domain: out of the bottom where there is no ground, or never
    /// came down (the sides join up, so nothing leaves through them).
    pub parcels_escaped: u64,
    /// Of those, out through the floor where no ground is under it.
    pub parcels_escaped_bottom: u64,
    /// Of those, carried up and out over the top.
    pub parcels_escaped_top: u64,
    /// Parcels per voxel (each parcel is this fraction of a voxel's volume, inverted).
    pub parcels_per_voxel: u32,
    /// Flights traced again because snow of their batch crossed their path.
    pub parcels_retraced: u64,
    /// Parcels put down where they were after too many moves (should be 0).
    pub parcels_forced: u64,
    /// Volume of fresh snow, m³.
    pub snow_volume_m3: f64,
    /// Mass of snow, kg (volume × fresh density).
    pub snow_mass_kg: f64,
    /// Fresh-snow density (Anderson 1976), kg/m³.
    pub fresh_density_kg_m3: f32,
    /// Mean depth on open level ground, m (0 when there is none).
    pub mean_depth_open_m: f64,
    /// Columns counted as open level ground.
    pub open_columns: u64,
    /// Crystal habit from the cloud temperature.
    pub crystal_habit: Habit,
    /// Aggregation number.
    pub aggregation: f32,
    /// Flake diameter, m.
    pub flake_diameter_m: f32,
    /// Terminal fall speed, m/s.
    pub terminal_speed_m_s: f32,
    /// Drag relaxation time τ = v_T / g, s.
    pub flake_tau_s: f32,
    /// Stickiness 0 (dry) … 1 (wet), from the ground temperature.
    pub stickiness: f32,
    /// Angle of repose, degrees.
    pub repose_angle_deg: f32,
    /// Side neighbours needed to hold a parcel with nothing below it.
    pub lateral_support: u32,
    /// Maximum overhang of snow caps, m.
    pub max_overhang_m: f32,
    /// Maximum overhang of snow caps, voxels.
    pub max_overhang_voxels: u32,
    /// Height cohesive snow may stand in a vertical wall at an edge, m.
    pub standing_height_m: f32,
    /// Coarse wind grid cells and frames (0 in still air).
    pub wind_cells: u64,
    /// Frames of the wind.
    pub wind_frames: u32,
    /// Drifting snow, when it ran (`[snowfall.drift]`, wind above nothing: none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub drift: Option<crate::drift::DriftReport>,
}

impl AccumulateReport {
    /// Gathers the figures.
    pub(crate) fn new(
        solid: &SolidGrid,
        snow: &Grid3<f32>,
        params: &SnowfallParams,
        flake: &FlakeType,
        rules: &SnowRules,
        counts: AccumulateCounts,
        wind: Option<&WindGrid>,
    ) -> Self {
        let _ = params;
        let h = solid.spec.voxel;
        let m = counts.parcels_per_voxel as f64;
        let snow_volume_m3 = counts.settled as f64 / m * solid.spec.voxel_volume();
        let (mean_depth_open_m, open_columns) = mean_depth_open(solid, snow);
        AccumulateReport {
            parcels_launched: counts.launched,
            parcels_settled: counts.settled,
            parcels_escaped: counts.escaped,
            parcels_escaped_bottom: counts.escaped_bottom,
            parcels_escaped_top: counts.escaped_top,
            parcels_per_voxel: counts.parcels_per_voxel as u32,
            parcels_retraced: counts.retraced,
            parcels_forced: counts.forced,
            snow_volume_m3,
            snow_mass_kg: snow_volume_m3 * rules.fresh_density_kg_m3 as f64,
            fresh_density_kg_m3: rules.fresh_density_kg_m3,
            mean_depth_open_m,
            open_columns,
            crystal_habit: flake.habit,
            aggregation: flake.aggregation,
            flake_diameter_m: flake.diameter_m,
            terminal_speed_m_s: flake.terminal_speed,
            flake_tau_s: flake.tau,
            stickiness: rules.stickiness,
            repose_angle_deg: rules.repose_angle_deg,
            lateral_support: rules.lateral_support,
            max_overhang_m: rules.max_overhang_m,
            max_overhang_voxels: rules.max_overhang_voxels(h),
            standing_height_m: rules.standing_height_m,
            wind_cells: wind.map(|w| w.spec.dims.len() as u64).unwrap_or(0),
            wind_frames: wind.map(|w| w.frames.len() as u32).unwrap_or(0),
            drift: None,
        }
    }
}

/// More than this share of the parcels escaping is a warning.
const ESCAPED_TOO_MANY: f64 = 0.01;
/// Open level ground with less than this share of `depth` is a warning.
const OPEN_DEPTH_TOO_LOW: f64 = 0.9;

impl AccumulateReport {
    /// What the figures say went wrong, for a scene that asked for `depth` metres of snow and
    /// configures nothing that removes snow: more than 1 % of the parcels escaped, or open
    /// level ground holds less than 90 % of `depth`.
    pub fn warnings(&self, depth: f32) -> Vec<Warning> {
        let mut w = Vec::new();
        let launched = self.parcels_launched.max(1) as f64;
        let share = self.parcels_escaped as f64 / launched;
        if share > ESCAPED_TOO_MANY {
            let (bottom, top) = (self.parcels_escaped_bottom, self.parcels_escaped_top);
            let lost = self.parcels_escaped.saturating_sub(bottom + top);
            let mut why = Vec::new();
            if bottom > 0 {
                why.push(format!(
                    "{bottom} through the floor, where no ground is under it (`[ground] none`, \
                     or snow on objects with nothing below them): put ground under the domain"
                ));
            }
            if top > 0 {
                why.push(format!(
                    "{top} carried up and out over the top: calm the updrafts \
                     (`snowfall.vortex`, `snowfall.turbulence`) or make the domain taller"
                ));
            }
            if lost > 0 {
                why.push(format!(
                    "{lost} never came down within the step limit (a vortex holding them aloft)"
                ));
            }
            let key = if bottom >= top {
                "ground"
            } else {
                "snowfall.vortex"
            };
            w.push(Warning::after_run(
                "parcels-escaped",
                key,
                format!(
                    "{:.1} % of the snow ({} of {} parcels) left the domain instead of settling: {}",
                    100.0 * share,
                    self.parcels_escaped,
                    self.parcels_launched,
                    why.join("; ")
                ),
            ));
        }
        let target = depth as f64;
        if self.open_columns > 0 && self.mean_depth_open_m < OPEN_DEPTH_TOO_LOW * target {
            w.push(Warning::after_run(
                "open-ground-thin",
                "snowfall.depth",
                format!(
                    "open level ground holds {:.3} m of snow on average, {:.0} % of the {target} m \
                     asked for (`snowfall.depth`), though nothing in the scene removes snow: it \
                     went elsewhere (escaped, or blown into drifts; see parcels_escaped in \
                     report.json)",
                    self.mean_depth_open_m,
                    100.0 * self.mean_depth_open_m / target
                ),
            ));
        }
        w
    }
}

/// The open-level-ground mask: per column (i·nz + k), the ground top (one above the highest
/// ground voxel) where the column is open level ground.
pub fn open_level_ground(solid: &SolidGrid) -> Vec<Option<usize>> {
    let d = solid.spec.dims;
    let mut ground_top = vec![None; d.nx * d.nz];
    let mut object = vec![false; d.nx * d.nz];
    for i in 0..d.nx {
        for k in 0..d.nz {
            for j in 0..d.ny {
                let l = *solid.labels.get(i, j, k);
                if l == SolidGrid::GROUND {
                    ground_top[i * d.nz + k] = Some(j + 1);
                } else if l >= 2 {
                    object[i * d.nz + k] = true;
                }
            }
        }
    }
    let r = (0.05 / solid.spec.voxel).ceil().max(5.0) as i64;
    let mut open = vec![None; d.nx * d.nz];
    for i in 0..d.nx as i64 {
        for k in 0..d.nz as i64 {
            let Some(g) = ground_top[(i as usize) * d.nz + k as usize] else {
                continue;
            };
            let mut ok = true;
            'near: for a in (i - r).max(0)..(i + r + 1).min(d.nx as i64) {
                for b in (k - r).max(0)..(k + r + 1).min(d.nz as i64) {
                    let c = (a as usize) * d.nz + b as usize;
                    let near = (a - i).abs() <= 1 && (b - k).abs() <= 1;
                    if object[c] || (near && ground_top[c] != Some(g)) {
                        ok = false;
                        break 'near;
                    }
                }
            }
            if ok {
                open[(i as usize) * d.nz + k as usize] = Some(g);
            }
        }
    }
    open
}

/// Mean snow depth over open level ground, metres, and the number of such columns.
pub fn mean_depth_open(solid: &SolidGrid, snow: &Grid3<f32>) -> (f64, u64) {
    let d = solid.spec.dims;
    let open = open_level_ground(solid);
    let (mut sum, mut n) = (0.0f64, 0u64);
    for i in 0..d.nx {
        for k in 0..d.nz {
            if let Some(g) = open[i * d.nz + k] {
                let col: f64 = (g..d.ny).map(|j| *snow.get(i, j, k) as f64).sum();
                sum += col;
                n += 1;
            }
        }
    }
    if n == 0 {
        (0.0, 0)
    } else {
        (sum / n as f64 * solid.spec.voxel as f64, n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;
    use snowscape_core::NoProgress;

    /// Open ground at full depth and nothing escaped: no warning; the same figures with a
    /// thin cover or escaped parcels: the warning, naming where they went.
    #[test]
    fn warnings_name_thin_snow_and_where_parcels_went() {
        let solid = crate::testbed::ground(Vec3::new(0.4, 0.3, 0.4), 0.02, 0.04);
        let p = SnowfallParams {
            depth: 0.06,
            ..Default::default()
        };
        let r = crate::accumulate(&solid, &p, 3, &NoProgress)
            .unwrap()
            .report;
        assert_eq!(r.parcels_escaped, 0);
        assert!(r.warnings(p.depth).is_empty(), "{:?}", r.warnings(p.depth));
        let thin = AccumulateReport {
            mean_depth_open_m: 0.8 * p.depth as f64,
            ..r.clone()
        };
        let w = thin.warnings(p.depth);
        assert_eq!(w.len(), 1);
        assert_eq!(
            (w[0].code, w[0].key.as_str()),
            ("open-ground-thin", "snowfall.depth")
        );
        assert!(w[0].message.contains("80 %"), "{}", w[0].message);
        let escaped = AccumulateReport {
            parcels_escaped: r.parcels_launched / 10,
            parcels_escaped_top: r.parcels_launched / 10,
            ..r
        };
        let w = escaped.warnings(p.depth);
        assert_eq!(
            (w[0].code, w[0].key.as_str()),
            ("parcels-escaped", "snowfall.vortex")
        );
        assert!(w[0].message.contains("over the top"), "{}", w[0].message);
    }
}
