//! Snow textures: 1/f noise 3-D texture by inverse FFT, ice-grain specular 2-D texture
#![forbid(unsafe_code)]
#![warn(missing_docs)]
