//! Snow-cover rendering by the seed's equation (26): Phong surface with ice-grain sparkle plus single-scattering volume
#![forbid(unsafe_code)]
#![warn(missing_docs)]
