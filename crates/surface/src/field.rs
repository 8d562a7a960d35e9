//! The scalar field the surface is drawn from (seed 6.2 steps 1 and 2).
//!
//! The seed writes 1.0 where there is snow and 0.0 where there is none. Our snow grid holds a
//! fill fraction per voxel, so the field is that fraction clamped to 0..1 (non-finite values
//! count as 0): a binary grid gives exactly the seed's array, and partly filled voxels move
//! the surface smoothly instead of in whole-voxel steps.

use rayon::prelude::*;
use snowscape_core::Grid3;

/// The field of seed 6.2: the fill fraction clamped to 0..1 (NaN and infinities give 0).
pub fn surface_field(snow: &Grid3<f32>) -> Grid3<f32> {
    let data: Vec<f32> = snow
        .as_slice()
        .par_iter()
        .map(|&v| {
            if v.is_finite() {
                v.clamp(0.0, 1.0)
            } else {
                0.0
            }
        })
        .collect();
    Grid3::from_vec(snow.dims(), data).expect("same length as the snow grid")
}

#[cfg(test)]
mod tests {
    use super::*;
    use snowscape_core::Dims;

    #[test]
    fn clamps_fill_fraction_and_cleans_non_finite() {
        let g = Grid3::from_vec(
            Dims::new(1, 1, 5),
            vec![-1.0, 0.25, 2.0, f32::NAN, f32::INFINITY],
        )
        .unwrap();
        assert_eq!(surface_field(&g).as_slice(), &[0.0, 0.25, 1.0, 0.0, 0.0]);
    }
}
