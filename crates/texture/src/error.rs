//! Errors of the texture stage: every bad parameter is named with the value that was found
//! and the range that was expected, so a user can fix the scene or the command line.

use thiserror::Error;

/// Why a texture could not be made.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum TextureError {
    /// Noise edge length outside the supported range.
    #[error("noise size must be {min}..={max} texels per edge, found {found}")]
    BadSize {
        /// The size asked for.
        found: usize,
        /// Smallest supported edge.
        min: usize,
        /// Largest supported edge (memory: the spectrum alone needs 4 n³ bytes).
        max: usize,
    },
    /// Spectral slope not a finite number in the supported range.
    #[error("noise spectral slope beta must be a number in 0..=4, found {0}")]
    BadBeta(f32),
    /// Texel data of the wrong length for an n³ texture.
    #[error("noise texture data has {found} values, but an edge of {n} needs n³ = {expected}")]
    BadLength {
        /// Edge length.
        n: usize,
        /// n³.
        expected: usize,
        /// Values given.
        found: usize,
    },
    /// A texel is NaN or infinite.
    #[error("noise texture value {index} is {value}, expected a finite number")]
    NotFinite {
        /// Linear index of the bad texel.
        index: usize,
        /// Its value.
        value: f32,
    },
    /// Tile edge not a positive finite length.
    #[error("noise tile size must be a positive number of metres, found {0}")]
    BadTile(f32),
    /// Ice-grain size outside the supported range.
    #[error("ice-grain size must be {min}..={max} mm, found {found}")]
    BadGrainSize {
        /// Size asked for, mm.
        found: f32,
        /// Smallest, mm.
        min: f32,
        /// Largest, mm.
        max: f32,
    },
    /// Fraction of sparkling grains outside 0..=1.
    #[error("ice-grain sparkle density must be a fraction in 0..=1, found {0}")]
    BadDensity(f32),
    /// The field came out constant (cannot be normalised to 0..1).
    #[error("the noise field came out constant and cannot be normalised to 0..1")]
    Degenerate,
}
