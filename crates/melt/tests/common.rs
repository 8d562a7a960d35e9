//! Small worlds for the melt tests: level ground with a snow layer, boxes, spheres.

use snowscape_core::{Grid3, GridSpec, NoProgress, SolidGrid, Vec3};
use snowscape_melt::{Forcing, MeltInput, MeltParams, Melted, SunPath, WarmObject, melt};

/// A grid of `n = [nx, ny, nz]` voxels of edge `h` from the origin, ground in layer 0.
pub struct World {
    pub solid: SolidGrid,
    pub snow: Grid3<f32>,
}

impl World {
    /// Level ground (layer 0) under `depth` full layers of snow.
    pub fn level(n: [usize; 3], h: f32, depth: usize) -> World {
        let size = Vec3::new(n[0] as f32, n[1] as f32, n[2] as f32) * h;
        let spec = GridSpec::from_domain(Vec3::ZERO, size, h);
        assert_eq!(spec.dims.as_array(), n);
        let mut labels = Grid3::new(spec.dims);
        let mut snow = Grid3::new(spec.dims);
        for i in 0..n[0] {
            for k in 0..n[2] {
                *labels.get_mut(i, 0, k) = SolidGrid::GROUND;
                for j in 1..=depth {
                    *snow.get_mut(i, j, k) = 1.0;
                }
            }
        }
        World {
            solid: SolidGrid { spec, labels },
            snow,
        }
    }

    /// Marks voxels whose centre satisfies `inside` as object `n` (clearing their snow).
    pub fn object(&mut self, n: usize, inside: impl Fn(Vec3) -> bool) {
        let d = self.solid.spec.dims;
        for i in 0..d.nx {
            for j in 0..d.ny {
                for k in 0..d.nz {
                    if inside(self.solid.spec.center(i, j, k)) {
                        *self.solid.labels.get_mut(i, j, k) = SolidGrid::object_label(n);
                        *self.snow.get_mut(i, j, k) = 0.0;
                    }
                }
            }
        }
    }

    /// Runs the melt.
    pub fn melt(&self, params: &MeltParams, sun: SunPath, t_snow: f32, forcing: Forcing) -> Melted {
        self.melt_with(params, sun, t_snow, forcing, 200.0, vec![])
    }

    /// Runs the melt with a snow density and warm objects.
    pub fn melt_with(
        &self,
        params: &MeltParams,
        sun: SunPath,
        t_snow: f32,
        forcing: Forcing,
        density: f32,
        warm: Vec<WarmObject>,
    ) -> Melted {
        let input = MeltInput {
            snow: &self.snow,
            solid: &self.solid,
            params,
            sun,
            irradiance: 900.0,
            snow_density: density,
            snow_temperature: t_snow,
            grain_size: 5e-4,
            warm,
            emissivity: vec![0.9; 16],
            forcing,
        };
        melt(&input, &NoProgress).expect("the melt runs")
    }
}

/// A sun fixed toward `azimuth`, `elevation` degrees.
pub fn sun(azimuth: f32, elevation: f32) -> SunPath {
    SunPath::Fixed(snowscape_core::Sun::direction_from_angles(
        azimuth, elevation,
    ))
}

/// No sun at all (it stands below the horizon).
pub fn night() -> SunPath {
    SunPath::Fixed(-Vec3::Y)
}

/// Ice lost from the voxels whose centre satisfies `pick`, kg.
pub fn ice_lost(w: &World, m: &Melted, density: f32, pick: impl Fn(Vec3) -> bool) -> f64 {
    let spec = w.solid.spec;
    let d = spec.dims;
    let v = spec.voxel_volume();
    let mut lost = 0.0;
    for i in 0..d.nx {
        for j in 0..d.ny {
            for k in 0..d.nz {
                if !pick(spec.center(i, j, k)) {
                    continue;
                }
                let before = *w.snow.get(i, j, k) as f64 * density as f64;
                let after =
                    *m.state.fill.get(i, j, k) as f64 * *m.state.density.get(i, j, k) as f64;
                lost += (before - after) * v;
            }
        }
    }
    lost
}
