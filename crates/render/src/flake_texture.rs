//! A snowflake as a small 3-D texture (Kajiya & Kay 1989; the seed's chapter 5): an aggregate
//! of ice crystals rasterised into a cube of texels, each texel holding how much ice it holds
//! and how its ice is oriented — the *anisotropic* 3-D texture.
//!
//! **Shape.** A flake of the [`FlakeForm`] is `n_c` crystals (hexagonal plates, six-armed
//! dendrites with side branches, or hexagonal columns) stuck together: one crystal for single
//! crystals (aggregation A < 0.5), `round(2 + 1.2 A)` (at most 20) for aggregates, so the
//! large soft ぼたん雪 of a cloud near 0 °C (A ≈ 12) holds about sixteen. Each new crystal
//! touches a random earlier one at a random orientation; the cluster is then fitted into the
//! unit ball, the texture's `[−1, 1]³`.
//!
//! **Orientation data.** A plate's (or dendrite's) orientation is its face normal; a column's
//! is its axis, and it is shaded as a fibre (Kajiya–Kay). Two forms:
//! - [`FullTexture`], the basic method: per texel an `f32` ice fraction and an `f32` unit
//!   vector (16 bytes). Real crystals are not optically flat (the ridges along dendrite arms,
//!   the slight dishing of plates: Libbrecht 2005, Rep. Prog. Phys. 68, §4), so each texel's
//!   normal is its crystal's normal tilted by the local ridge or ripple (a few degrees);
//! - [`CompactTexture`], the improved method and the default: per texel a one-byte ice fraction
//!   and a one-byte crystal index into a palette of one unit vector per crystal (2 bytes, 8×
//!   less). What is lost is the ridges' few degrees and the fraction's rounding to 1/255.
//!
//! Both forms come from the same rasterisation of the same shape, so they differ only by
//! that loss (measured by the tests and BENCHMARKS.md). Deterministic: a shape is a function of
//! the form, the seed and its index.

use glam::{Mat3, Vec3};
use rayon::prelude::*;
use snowscape_core::{CrystalForm, FlakeForm, rng};
use std::f32::consts::PI;

/// Texels per edge of a flake texture.
pub const TEXELS: usize = 32;
/// Sub-samples per texel edge when rasterising (the ice fraction is their share inside).
const SUPER: usize = 3;

/// One crystal of an aggregate, in texture coordinates (the flake fills the unit ball).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crystal {
    /// Centre.
    pub center: Vec3,
    /// Local frame: columns are the crystal's two in-plane axes and its normal (plates,
    /// dendrites) or axis (columns).
    pub frame: Mat3,
    /// Radius of the hexagon's corners (plates, dendrites) or half length (columns).
    pub radius: f32,
}

/// The geometry of one flake: its crystals.
#[derive(Clone, Debug, PartialEq)]
pub struct FlakeShape {
    /// What the crystals are.
    pub form: CrystalForm,
    /// The crystals, fitted into the unit ball.
    pub crystals: Vec<Crystal>,
}

/// Crystals in a flake of aggregation `a`.
pub fn crystal_count(a: f32) -> usize {
    if a < 0.5 {
        1
    } else {
        ((2.0 + 1.2 * a).round() as usize).clamp(2, 20)
    }
}

/// A uniform number in [0, 1) from `(seed, index)`.
fn u01(seed: u64, i: u64) -> f32 {
    rng::hash01(seed, "flake-shape", i) as f32
}

/// A uniform unit vector from two uniforms.
fn unit(a: f32, b: f32) -> Vec3 {
    let z = 2.0 * a - 1.0;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * b;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// A frame whose third column is `n`, turned by `spin` about it.
fn frame_about(n: Vec3, spin: f32) -> Mat3 {
    let n = n.normalize();
    let a = if n.x.abs() < 0.9 { Vec3::X } else { Vec3::Y };
    let u0 = n.cross(a).normalize();
    let v0 = n.cross(u0);
    let (s, c) = spin.sin_cos();
    Mat3::from_cols(c * u0 + s * v0, -s * u0 + c * v0, n)
}

impl FlakeShape {
    /// The `index`-th shape of flakes of `form` under `seed`.
    pub fn new(form: &FlakeForm, seed: u64, index: u64) -> Self {
        let n_c = crystal_count(form.aggregation);
        let s = rng::mix64(seed ^ rng::mix64(index ^ 0x666c616b65));
        let mut k = 0u64;
        let mut next = || {
            k += 1;
            u01(s, k)
        };
        let mut crystals: Vec<Crystal> = Vec::with_capacity(n_c);
        for c in 0..n_c {
            // Radii vary by ±25 % about 1 (crystal units).
            let radius = 0.75 + 0.5 * next();
            let (center, normal) = if c == 0 {
                // A single crystal lies in the flake's own x–y plane (the tumbling frame
                // decides how it falls); the first crystal of an aggregate anywhere.
                let n = if n_c == 1 {
                    Vec3::Z
                } else {
                    unit(next(), next())
                };
                (Vec3::ZERO, n)
            } else {
                let j = ((next() * c as f32) as usize).min(c - 1);
                let d = unit(next(), next());
                let reach = (0.45 + 0.4 * next()) * (crystals[j].radius + radius);
                (crystals[j].center + d * reach, unit(next(), next()))
            };
            crystals.push(Crystal {
                center,
                frame: frame_about(normal, 2.0 * PI * next()),
                radius,
            });
        }
        // Fit into the unit ball: centre on the mean, scale the farthest extent to 0.95.
        let mean = crystals.iter().map(|c| c.center).sum::<Vec3>() / n_c as f32;
        let extent = crystals
            .iter()
            .map(|c| (c.center - mean).length() + c.radius)
            .fold(0.0f32, f32::max);
        let k = 0.95 / extent.max(1e-6);
        for c in &mut crystals {
            c.center = (c.center - mean) * k;
            c.radius *= k;
        }
        FlakeShape {
            form: form.crystal,
            crystals,
        }
    }

    /// Thickness of crystal `c` across its faces (plates, dendrites) or its diameter
    /// (columns), texture units: at least 1.5 texels so it rasterises without gaps.
    pub fn thickness(&self, c: &Crystal) -> f32 {
        let texel = 2.0 / TEXELS as f32;
        match self.form {
            CrystalForm::Plate | CrystalForm::Dendrite => (0.08 * c.radius).max(1.5 * texel),
            CrystalForm::Column => 2.0 * column_radius(c),
        }
    }

    /// How much of a sub-sample of edge `delta` (crystal units) at local point `q` (the
    /// crystal's frame, scaled by its radius) is ice of crystal `c` (the thin faces are box
    /// filtered across their thickness, so a plate's ice does not depend on where it falls
    /// between samples), and the tilt of its surface there (the ridges, radians about the
    /// local in-plane axes).
    fn inside(&self, c: &Crystal, q: Vec3, delta: f32) -> Option<(f32, (f32, f32))> {
        let half_t = 0.5 * self.thickness(c) / c.radius;
        let across = |z: f32| ((half_t + 0.5 * delta - z.abs()) / delta).clamp(0.0, 1.0);
        match self.form {
            CrystalForm::Plate => {
                let w = across(q.z);
                if w <= 0.0 || hex(q.x, q.y) > 1.0 {
                    return None;
                }
                // A shallow dish: the face tilts outward by up to 4° at the rim.
                let tilt = 0.07;
                Some((w, (tilt * q.y, -tilt * q.x)))
            }
            CrystalForm::Dendrite => {
                let w = across(q.z);
                if w <= 0.0 {
                    return None;
                }
                let (across, side) = dendrite_across(q.x, q.y)?;
                // A ridge along each arm: the two halves slope away by 6°.
                let tilt = 0.105 * side * (1.0 - (across / 0.09).min(1.0) * 0.3);
                let phi = q.y.atan2(q.x);
                let arm = (phi / (PI / 3.0)).round() * (PI / 3.0);
                // Tilt about the arm's direction.
                Some((w, (tilt * arm.cos(), tilt * arm.sin())))
            }
            CrystalForm::Column => {
                let r_c = column_radius(c) / c.radius;
                if q.z.abs() > 1.0 || hex(q.x / r_c, q.y / r_c) > 1.0 {
                    return None;
                }
                Some((1.0, (0.0, 0.0)))
            }
        }
    }
}

/// A column's radius, texture units (a third of its half length, aspect 3:1).
fn column_radius(c: &Crystal) -> f32 {
    0.33 * c.radius
}

/// The hexagon norm: 1 on the boundary of the regular hexagon with corners at distance 1 on
/// the x axis and every 60°.
#[inline]
fn hex(x: f32, y: f32) -> f32 {
    // Apothem directions at 30°, 90°, 150°.
    let c30 = 0.866_025_4;
    let a = (c30 * x + 0.5 * y).abs();
    let b = y.abs();
    let d = (c30 * x - 0.5 * y).abs();
    a.max(b).max(d) / c30
}

/// For a point in a dendrite's plane (crystal units), the distance across the arm or branch it
/// lies on and which side of that arm's centre line (±1); `None` off the crystal.
fn dendrite_across(x: f32, y: f32) -> Option<(f32, f32)> {
    let rho = (x * x + y * y).sqrt();
    if rho > 1.0 {
        return None;
    }
    // The hub.
    if hex(x, y) < 0.16 {
        return Some((0.0, 1.0));
    }
    let phi = y.atan2(x);
    let arm = (phi / (PI / 3.0)).round() * (PI / 3.0);
    let (s, c) = arm.sin_cos();
    let along = x * c + y * s;
    let across = -x * s + y * c;
    let w_arm = 0.07;
    if along > 0.0 && across.abs() < w_arm * (1.0 - 0.5 * along) {
        return Some((across.abs(), across.signum()));
    }
    // Side branches at 60° to the arm, from three points along it, shorter outward.
    for (k, &at) in [0.32f32, 0.52, 0.72].iter().enumerate() {
        let len = 0.34 - 0.08 * k as f32;
        for sign in [-1.0f32, 1.0] {
            let (bs, bc) = (sign * PI / 3.0).sin_cos();
            let (dx, dy) = (along - at, across);
            let b_along = dx * bc + dy * bs;
            let b_across = -dx * bs + dy * bc;
            if b_along > 0.0 && b_along < len && b_across.abs() < 0.045 {
                return Some((b_across.abs(), b_across.signum()));
            }
        }
    }
    None
}

/// The rasterised flake before it is stored in either form: per texel the ice fraction, the
/// crystal with most of it, and that crystal's ridge-tilted orientation.
struct Raster {
    fraction: Vec<f32>,
    crystal: Vec<u8>,
    orientation: Vec<Vec3>,
}

fn rasterise(shape: &FlakeShape) -> Raster {
    let n = TEXELS;
    let texel = 2.0 / n as f32;
    let mut fraction = vec![0.0f32; n * n * n];
    let mut crystal = vec![0u8; n * n * n];
    let mut orientation = vec![Vec3::ZERO; n * n * n];
    let mut best = vec![0.0f32; n * n * n];
    for (ci, c) in shape.crystals.iter().enumerate() {
        let inv = c.frame.transpose();
        let reach = c.radius + shape.thickness(c);
        let lo = |x: f32| (((x - reach + 1.0) / texel).floor().max(0.0) as usize).min(n - 1);
        let hi = |x: f32| (((x + reach + 1.0) / texel).ceil().max(0.0) as usize).min(n);
        let (i0, i1) = (lo(c.center.x), hi(c.center.x));
        let (j0, j1) = (lo(c.center.y), hi(c.center.y));
        let (k0, k1) = (lo(c.center.z), hi(c.center.z));
        for i in i0..i1 {
            for j in j0..j1 {
                for k in k0..k1 {
                    let mut inside = 0.0f32;
                    let mut tilt = (0.0f32, 0.0f32);
                    let delta = texel / (SUPER as f32 * c.radius);
                    for s in 0..SUPER * SUPER * SUPER {
                        let (a, b, e) = (s % SUPER, (s / SUPER) % SUPER, s / (SUPER * SUPER));
                        let p = Vec3::new(
                            (i as f32 + (a as f32 + 0.5) / SUPER as f32) * texel - 1.0,
                            (j as f32 + (b as f32 + 0.5) / SUPER as f32) * texel - 1.0,
                            (k as f32 + (e as f32 + 0.5) / SUPER as f32) * texel - 1.0,
                        );
                        let q = inv * (p - c.center) / c.radius;
                        if let Some((w, t)) = shape.inside(c, q, delta) {
                            inside += w;
                            tilt = t;
                        }
                    }
                    if inside <= 0.0 {
                        continue;
                    }
                    let at = (i * n + j) * n + k;
                    fraction[at] += inside / (SUPER * SUPER * SUPER) as f32;
                    if inside > best[at] {
                        best[at] = inside;
                        crystal[at] = ci as u8;
                        // The face normal tilted about the in-plane axes by the ridge.
                        let (u, v, w) = (c.frame.x_axis, c.frame.y_axis, c.frame.z_axis);
                        orientation[at] = match shape.form {
                            CrystalForm::Column => w,
                            _ => (w + tilt.0 * v - tilt.1 * u).normalize(),
                        };
                    }
                }
            }
        }
    }
    for f in &mut fraction {
        *f = f.min(1.0);
    }
    Raster {
        fraction,
        crystal,
        orientation,
    }
}

/// What a flake texture answers at a point: ice fraction and orientation.
pub trait FlakeVolume: Send + Sync {
    /// The crystals' form (how the orientation is shaded).
    fn form(&self) -> CrystalForm;
    /// Ice fraction (trilinear) and the orientation of the nearest texel's ice at texture
    /// point `p` in `[−1, 1]³`; `None` where there is no ice.
    fn sample(&self, p: Vec3) -> Option<(f32, Vec3)>;
    /// Bytes of texel data.
    fn bytes(&self) -> usize;
    /// The per-crystal summary for flakes too small to march: (orientation, area × the
    /// opacity of one crossing is applied by the caller), texture units².
    fn crystals(&self) -> &[CrystalSummary];
}

/// One crystal seen whole: its orientation and the area of its faces (plates) or its
/// broadside silhouette (columns), texture units².
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrystalSummary {
    /// Face normal (plates, dendrites) or axis (columns).
    pub orientation: Vec3,
    /// Face area, texture units².
    pub area: f32,
    /// Thickness across the faces (diameter for columns), texture units.
    pub thickness: f32,
}

/// Optical depth of one crossing of one crystal, straight through (our choice: a crystal's
/// branches, ridges and air pockets scatter most of the light crossing it, about 78 %, so
/// snowflakes read white in daylight and an aggregate of several crystals is nearly opaque).
pub const TAU_CROSSING: f32 = 1.5;

/// Extinction per unit ice fraction per texture unit of path (times the projection of the
/// orientation, see [`crate::flakes`]), so that crossing one crystal straight through has
/// optical depth [`TAU_CROSSING`]: τ / the crystals' area-weighted mean thickness.
pub fn crossing_sigma(crystals: &[CrystalSummary]) -> f32 {
    let (a, at) = crystals.iter().fold((0.0, 0.0), |(a, at), c| {
        (a + c.area, at + c.area * c.thickness)
    });
    if at > 0.0 { TAU_CROSSING * a / at } else { 0.0 }
}

/// Extinction toward the sun inside a flake, per texture unit of path: its ice spread evenly
/// over its ball (the crystals' volume Σ a t over 4π/3) at the crossing extinction, half of
/// it projected (random orientations, ⟨|o·l|⟩ = ½). A flake's far side from the sun sees the
/// sun through `exp(−κ s)`, `s` the way out of the ball toward it: across a ぼたん雪 aggregate
/// of sixteen crystals about e^−1.3, so it shades itself like the soft clump it is.
pub fn self_shadow(crystals: &[CrystalSummary]) -> f32 {
    let volume: f32 = crystals.iter().map(|c| c.area * c.thickness).sum();
    0.5 * crossing_sigma(crystals) * volume / (4.0 / 3.0 * std::f32::consts::PI)
}

fn summaries(shape: &FlakeShape, raster: &Raster) -> Vec<CrystalSummary> {
    let texel = 2.0 / TEXELS as f32;
    let v_texel = texel * texel * texel;
    let mut vol = vec![0.0f32; shape.crystals.len()];
    for (f, &c) in raster.fraction.iter().zip(&raster.crystal) {
        if *f > 0.0 {
            vol[c as usize] += f * v_texel;
        }
    }
    shape
        .crystals
        .iter()
        .zip(vol)
        .map(|(c, v)| CrystalSummary {
            orientation: c.frame.z_axis,
            area: v / shape.thickness(c),
            thickness: shape.thickness(c),
        })
        .collect()
}

#[inline]
fn texel_coords(p: Vec3) -> Option<(usize, usize, usize, Vec3)> {
    let n = TEXELS as f32;
    let q = (p + Vec3::ONE) * (0.5 * n) - Vec3::splat(0.5);
    if q.min_element() < 0.0 || q.max_element() >= n - 1.0 {
        return None;
    }
    let (i, j, k) = (q.x as usize, q.y as usize, q.z as usize);
    Some((i, j, k, q - Vec3::new(i as f32, j as f32, k as f32)))
}

#[inline]
fn trilinear(at: impl Fn(usize) -> f32, i: usize, j: usize, k: usize, t: Vec3) -> f32 {
    let n = TEXELS;
    let idx = |a: usize, b: usize, c: usize| (a * n + b) * n + c;
    let l = |a: f32, b: f32, w: f32| a + (b - a) * w;
    let c00 = l(at(idx(i, j, k)), at(idx(i + 1, j, k)), t.x);
    let c01 = l(at(idx(i, j, k + 1)), at(idx(i + 1, j, k + 1)), t.x);
    let c10 = l(at(idx(i, j + 1, k)), at(idx(i + 1, j + 1, k)), t.x);
    let c11 = l(at(idx(i, j + 1, k + 1)), at(idx(i + 1, j + 1, k + 1)), t.x);
    l(l(c00, c01, t.z), l(c10, c11, t.z), t.y)
}

#[inline]
fn nearest(i: usize, j: usize, k: usize, t: Vec3) -> usize {
    let n = TEXELS;
    let r = |a: usize, w: f32| a + usize::from(w >= 0.5);
    (r(i, t.x) * n + r(j, t.y)) * n + r(k, t.z)
}

/// The basic anisotropic 3-D texture: an `f32` ice fraction and an `f32` unit orientation per
/// texel (16 bytes a texel).
#[derive(Clone, Debug)]
pub struct FullTexture {
    form: CrystalForm,
    /// Per texel `[fraction, o_x, o_y, o_z]`.
    texels: Vec<[f32; 4]>,
    crystals: Vec<CrystalSummary>,
}

impl FullTexture {
    /// Rasterises `shape`.
    pub fn new(shape: &FlakeShape) -> Self {
        let r = rasterise(shape);
        let crystals = summaries(shape, &r);
        let texels = r
            .fraction
            .iter()
            .zip(&r.orientation)
            .map(|(&f, o)| [f, o.x, o.y, o.z])
            .collect();
        FullTexture {
            form: shape.form,
            texels,
            crystals,
        }
    }
}

impl FlakeVolume for FullTexture {
    fn form(&self) -> CrystalForm {
        self.form
    }

    #[inline]
    fn sample(&self, p: Vec3) -> Option<(f32, Vec3)> {
        let (i, j, k, t) = texel_coords(p)?;
        let f = trilinear(|a| self.texels[a][0], i, j, k, t);
        if f <= 1e-4 {
            return None;
        }
        let [_, x, y, z] = self.texels[nearest(i, j, k, t)];
        let o = Vec3::new(x, y, z);
        // The nearest texel may be empty at the crystal's edge: take the fullest corner's.
        let o = if o == Vec3::ZERO {
            let n = TEXELS;
            let mut best = (0.0, Vec3::Z);
            for c in 0..8 {
                let a = ((i + (c & 1)) * n + j + ((c >> 1) & 1)) * n + k + (c >> 2);
                let [f, x, y, z] = self.texels[a];
                if f > best.0 {
                    best = (f, Vec3::new(x, y, z));
                }
            }
            best.1
        } else {
            o
        };
        Some((f, o))
    }

    fn bytes(&self) -> usize {
        self.texels.len() * std::mem::size_of::<[f32; 4]>()
    }

    fn crystals(&self) -> &[CrystalSummary] {
        &self.crystals
    }
}

/// The improved (compact) anisotropic 3-D texture: a one-byte ice fraction and a one-byte
/// crystal index per texel, and one orientation per crystal (2 bytes a texel).
#[derive(Clone, Debug)]
pub struct CompactTexture {
    form: CrystalForm,
    fraction: Vec<u8>,
    crystal: Vec<u8>,
    crystals: Vec<CrystalSummary>,
}

impl CompactTexture {
    /// Rasterises `shape`.
    pub fn new(shape: &FlakeShape) -> Self {
        let r = rasterise(shape);
        let crystals = summaries(shape, &r);
        CompactTexture {
            form: shape.form,
            fraction: r
                .fraction
                .iter()
                .map(|&f| (f * 255.0).round() as u8)
                .collect(),
            crystal: r.crystal,
            crystals,
        }
    }
}

impl FlakeVolume for CompactTexture {
    fn form(&self) -> CrystalForm {
        self.form
    }

    #[inline]
    fn sample(&self, p: Vec3) -> Option<(f32, Vec3)> {
        let (i, j, k, t) = texel_coords(p)?;
        let f = trilinear(|a| self.fraction[a] as f32, i, j, k, t) * (1.0 / 255.0);
        if f <= 1e-4 {
            return None;
        }
        let mut at = nearest(i, j, k, t);
        if self.fraction[at] == 0 {
            let n = TEXELS;
            let mut best = 0u8;
            for c in 0..8 {
                let a = ((i + (c & 1)) * n + j + ((c >> 1) & 1)) * n + k + (c >> 2);
                if self.fraction[a] > best {
                    best = self.fraction[a];
                    at = a;
                }
            }
        }
        Some((f, self.crystals[self.crystal[at] as usize].orientation))
    }

    fn bytes(&self) -> usize {
        self.fraction.len()
            + self.crystal.len()
            + self.crystals.len() * std::mem::size_of::<CrystalSummary>()
    }

    fn crystals(&self) -> &[CrystalSummary] {
        &self.crystals
    }
}

/// Shapes per snowfall: each flake draws one by its id.
pub const PROTOTYPES: usize = 16;

/// The textures of one snowfall's flakes, in one form.
pub struct FlakeSet {
    /// The textures, [`PROTOTYPES`] of them.
    pub textures: Vec<Box<dyn FlakeVolume>>,
}

impl FlakeSet {
    /// [`PROTOTYPES`] shapes of `form` under `seed`, stored compact or full.
    pub fn new(form: &FlakeForm, seed: u64, compact: bool) -> Self {
        let textures = (0..PROTOTYPES as u64)
            .into_par_iter()
            .map(|i| {
                let shape = FlakeShape::new(form, seed, i);
                if compact {
                    Box::new(CompactTexture::new(&shape)) as Box<dyn FlakeVolume>
                } else {
                    Box::new(FullTexture::new(&shape)) as Box<dyn FlakeVolume>
                }
            })
            .collect();
        FlakeSet { textures }
    }

    /// Bytes of texel data over all textures.
    pub fn bytes(&self) -> usize {
        self.textures.iter().map(|t| t.bytes()).sum()
    }

    /// The texture of flake `id`.
    #[inline]
    pub fn of(&self, id: u64) -> &dyn FlakeVolume {
        &*self.textures[(rng::mix64(id ^ 0x70726f746f) % self.textures.len() as u64) as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn form(crystal: CrystalForm, aggregation: f32) -> FlakeForm {
        FlakeForm {
            crystal,
            crystal_diameter: 2e-3,
            aggregation,
        }
    }

    #[test]
    fn shapes_fit_the_ball_and_are_reproducible() {
        for f in [
            form(CrystalForm::Plate, 0.0),
            form(CrystalForm::Dendrite, 1.0),
            form(CrystalForm::Plate, 12.0),
            form(CrystalForm::Column, 3.0),
        ] {
            let a = FlakeShape::new(&f, 7, 3);
            assert_eq!(a, FlakeShape::new(&f, 7, 3));
            assert_ne!(a, FlakeShape::new(&f, 7, 4));
            assert_eq!(a.crystals.len(), crystal_count(f.aggregation));
            for c in &a.crystals {
                assert!(c.center.length() + c.radius <= 0.951, "{c:?}");
            }
        }
        assert_eq!(crystal_count(11.7), 16);
    }

    #[test]
    fn compact_holds_the_same_ice_in_an_eighth_of_the_bytes() {
        let shape = FlakeShape::new(&form(CrystalForm::Dendrite, 4.0), 1, 0);
        let full = FullTexture::new(&shape);
        let compact = CompactTexture::new(&shape);
        assert!(
            full.bytes() >= 7 * compact.bytes(),
            "{} vs {}",
            full.bytes(),
            compact.bytes()
        );
        let ice_full: f32 = full.texels.iter().map(|t| t[0]).sum();
        let ice_compact: f32 = compact.fraction.iter().map(|&f| f as f32 / 255.0).sum();
        assert!(ice_full > 20.0, "a flake of ice: {ice_full} texels");
        assert!((ice_full - ice_compact).abs() < 0.01 * ice_full);
        // The ridges tilt the full normals a few degrees off their crystal's.
        let mut max_angle = 0.0f32;
        for ((t, &c), &f) in full
            .texels
            .iter()
            .zip(&compact.crystal)
            .zip(&compact.fraction)
        {
            if f > 0 {
                let o = Vec3::new(t[1], t[2], t[3]);
                let a = o
                    .dot(compact.crystals[c as usize].orientation)
                    .abs()
                    .min(1.0)
                    .acos();
                max_angle = max_angle.max(a);
            }
        }
        assert!(
            max_angle > 2f32.to_radians() && max_angle < 10f32.to_radians(),
            "{}°",
            max_angle.to_degrees()
        );
    }

    #[test]
    fn a_single_plate_is_a_hexagon_of_the_right_area() {
        let shape = FlakeShape::new(&form(CrystalForm::Plate, 0.0), 2, 0);
        let t = CompactTexture::new(&shape);
        let c = shape.crystals[0];
        // Hexagon of corner radius r: area 3√3/2 r².
        let exact = 1.5 * 3f32.sqrt() * c.radius * c.radius;
        let area = t.crystals()[0].area;
        assert!((area - exact).abs() < 0.08 * exact, "{area} vs {exact}");
        // The face normal is the flake's z axis, and the plate is thin along it.
        assert!((t.crystals()[0].orientation - Vec3::Z).length() < 1e-6);
        assert!(t.sample(Vec3::new(0.0, 0.0, 0.5)).is_none());
        assert!(t.sample(Vec3::new(0.2, 0.1, 0.0)).is_some());
    }
}
