//! Snow surface: 3x3x3 blur and marching tetrahedra (Doi and Koide's tetrahedral cell method)
#![forbid(unsafe_code)]
#![warn(missing_docs)]
