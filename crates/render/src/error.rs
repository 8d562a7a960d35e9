//! Why a render can fail: bad parameters, a camera that cannot form an image, empty or
//! mismatched inputs, or a texture that could not be made. Never a panic.

use thiserror::Error;

/// A render that could not be made, with what to change.
#[derive(Debug, Error)]
pub enum RenderError {
    /// A `[render]` parameter is out of range (path and expectation).
    #[error("render.{path}: expected {expected}")]
    Param {
        /// Key inside the `[render]` table.
        path: String,
        /// What was expected.
        expected: String,
    },
    /// The camera cannot form an image.
    #[error(
        "the camera cannot form an image (eye on the target, up along the view, fov outside 0..180 or zero size)"
    )]
    Camera,
    /// The snow grid's data does not match its spec.
    #[error("the snow grid has dims {grid:?} but its spec says {spec:?}")]
    Dims {
        /// Dims of the grid data.
        grid: [usize; 3],
        /// Dims of the spec.
        spec: [usize; 3],
    },
    /// The grid spec is not usable (voxel edge not positive and finite, origin not finite).
    #[error("the snow grid's spec is not usable: voxel {voxel}, origin {origin:?}")]
    Spec {
        /// Voxel edge, metres.
        voxel: f32,
        /// Origin.
        origin: [f32; 3],
    },
    /// The sun direction is not a finite non-zero vector.
    #[error("the sun direction {0:?} is not a finite non-zero vector")]
    Sun([f32; 3]),
    /// The surface could not be extracted.
    #[error("the snow surface could not be extracted")]
    Surface(#[from] snowscape_surface::SurfaceError),
    /// The noise or grain texture could not be made.
    #[error("the snow's textures could not be made")]
    Texture(#[from] snowscape_texture::TextureError),
}
