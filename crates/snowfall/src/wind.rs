//! The vortex field: mean wind, a boundary layer, and Lamb–Oseen vortex elements (chapter 2).
//!
//! Following the thesis (and Chiba et al. 1994, whose flames and smoke are tracers in a field
//! of vortices), the air velocity is kinematic, not a Navier–Stokes solve:
//!
//! ```text
//! u(x, t) = U(y) + Σ_i  w_i(s) · Γ_i(t) / (2π r²) · (1 − exp(−r² / R_i(t)²)) · (e_i × r_⊥)
//! ```
//!
//! - `U(y)` is the mean wind, scaled by a logarithmic boundary layer over the ground,
//!   U(y) = U ln(1 + h/z₀) / ln(1 + h_ref/z₀) with h the height above the ground and h_ref the
//!   domain's top (when `roughness` z₀ > 0).
//! - Each vortex element is a Lamb–Oseen tube: axis e, centre c, r_⊥ the distance vector from
//!   the axis, s the position along it, circulation Γ and core radius R. A finite tube tapers
//!   with w(s) = exp(−(s/L)⁴) (L the half span). Every term has the form e × r_⊥ g(|r_⊥|, s),
//!   whose divergence vanishes identically, so the field is divergence-free for any span.
//! - Elements are advected by the flow at their centre (mean wind plus the others), decay
//!   (Γ = Γ₀ exp(−t/T), and R² = R₀² + 4 ν t, the Lamb–Oseen viscous spreading with an eddy
//!   viscosity), and new ones are **shed in the lee of obstacles**: a horizontal roll from the
//!   top lee edge (axis ŷ × Û, so the flow behind an obstacle turns down and back) at the
//!   Strouhal frequency f = 0.2 U / H, and alternating vertical vortices from the two side lee
//!   edges (a Kármán street, f = 0.2 U / W). Γ = 0.5 U H per roll (an eddy turning at about
//!   the wind speed over the obstacle's height), R = 0.3 H.
//! - `turbulence` adds ambient eddies at random places, carried through the domain by the wind
//!   (wrapping around its sides) and reborn elsewhere when they die, all from seeded streams.
//!
//! Obstacles block the flow only in the sampled [`crate::wind_grid::WindGrid`], which projects
//! the mean wind to be divergence-free with no flow through solids and masks the vortex part
//! there; [`VortexField::velocity`] is the free-air field, usable by any stage (the snowfall
//! animation samples it too).

use crate::flow::FlowBoundary;
use glam::Vec3;
use rand::RngExt;
use snowscape_core::{Aabb, SolidGrid, rng};
use snowscape_params::{DriftBoundary, SnowfallParams};

/// What made a vortex element, which decides how it lives and dies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VortexKind {
    /// Given in the scene (`[[snowfall.vortex]]`).
    Scene,
    /// Shed in the lee of an obstacle; removed when it has decayed.
    Shed,
    /// An ambient eddy of `turbulence`; reborn elsewhere when it has decayed.
    Ambient,
}

/// One Lamb–Oseen vortex tube, as it is now.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VortexElement {
    /// Centre, metres.
    pub center: Vec3,
    /// Unit axis.
    pub axis: Vec3,
    /// Circulation now, m²/s.
    pub gamma: f32,
    /// Circulation at birth, m²/s.
    pub gamma0: f32,
    /// Core radius at birth, metres.
    pub radius0: f32,
    /// Half span L, metres (0 = unbounded).
    pub span: f32,
    /// Age, seconds.
    pub age: f32,
    /// Decay time T, seconds (0 = no decay).
    pub lifetime: f32,
    /// Eddy viscosity of the core's spreading, m²/s.
    pub nu: f32,
    /// Origin.
    pub kind: VortexKind,
}

impl VortexElement {
    /// The core radius now: R² = R₀² + 4 ν t.
    #[inline]
    pub fn radius(&self) -> f32 {
        (self.radius0 * self.radius0 + 4.0 * self.nu * self.age).sqrt()
    }

    /// Velocity this element induces at `p`.
    #[inline]
    pub fn velocity(&self, p: Vec3) -> Vec3 {
        let r = p - self.center;
        let s = r.dot(self.axis);
        let w = if self.span > 0.0 {
            let q = s / self.span;
            let q2 = q * q;
            if q2 > 9.0 {
                return Vec3::ZERO;
            }
            (-(q2 * q2)).exp()
        } else {
            1.0
        };
        let r_perp = r - s * self.axis;
        let r2 = r_perp.length_squared();
        let rc = self.radius();
        let x = r2 / (rc * rc);
        // (1 − e^{−x}) / r², with its finite limit 1/R² on the axis.
        let g = if x < 1e-4 {
            (1.0 - 0.5 * x) / (rc * rc)
        } else {
            (1.0 - (-x).exp()) / r2
        };
        (w * self.gamma * g / std::f32::consts::TAU) * self.axis.cross(r_perp)
    }
}

/// The logarithmic boundary layer over the ground.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundaryLayer {
    /// Height of the ground surface, metres.
    pub ground_y: f32,
    /// Height above the ground at which the mean wind has its full value, metres.
    pub h_ref: f32,
    /// Roughness length z₀, metres.
    pub z0: f32,
}

impl BoundaryLayer {
    /// The factor U(y) / U at height `y`.
    #[inline]
    pub fn factor(&self, y: f32) -> f32 {
        let h = y - self.ground_y;
        if h <= 0.0 {
            0.0
        } else {
            ((1.0 + h / self.z0).ln() / (1.0 + self.h_ref / self.z0).ln()).min(1.5)
        }
    }
}

/// An obstacle as the shedding sees it: its bounding box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obstacle {
    /// World bounding box.
    pub bounds: Aabb,
}

/// A source of lee vortices on one obstacle.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Shedder {
    roll_center: Vec3,
    roll_axis: Vec3,
    roll_span: f32,
    roll_period: f32,
    side_centers: [Vec3; 2],
    side_span: f32,
    side_period: f32,
    height: f32,
    width: f32,
    next_roll: f32,
    next_side: f32,
    side_parity: u32,
}

/// Mean wind, boundary layer and vortex elements, advanced in time by [`VortexField::step`].
#[derive(Clone, Debug)]
pub struct VortexField {
    /// Mean wind at the reference height, m/s.
    pub mean: Vec3,
    /// The boundary layer, when `roughness` > 0.
    pub boundary: Option<BoundaryLayer>,
    /// The vortex elements alive now.
    pub vortices: Vec<VortexElement>,
    /// The box the field lives in (ambient eddies wrap around its sides).
    pub bounds: Aabb,
    /// Time since the start, seconds.
    pub time: f32,
    shedders: Vec<Shedder>,
    /// What the mean wind is solved with ([`crate::flow`]): the wind at the top, the
    /// ground's roughness, tiled or open sides.
    pub flow_boundary: FlowBoundary,
    /// Open-area fraction per scene object (0 solid): screens the mean wind passes through.
    pub open_fraction: Vec<f32>,
    shedding: f32,
    turbulence: f32,
    seed: u64,
    births: u64,
}

impl VortexField {
    /// A field for `params` (with its preset applied) over `bounds`, ground at `ground_y`
    /// (for the boundary layer), shedding from `obstacles`; eddies seeded by `seed`.
    pub fn new(
        params: &SnowfallParams,
        bounds: Aabb,
        ground_y: Option<f32>,
        obstacles: &[Obstacle],
        seed: u64,
    ) -> Self {
        let p = params.effective();
        let boundary = match (ground_y, p.roughness > 0.0) {
            (Some(g), true) => Some(BoundaryLayer {
                ground_y: g,
                h_ref: (bounds.max.y - g).max(0.1),
                z0: p.roughness,
            }),
            _ => None,
        };
        let vortices = p
            .vortex
            .iter()
            .map(|v| VortexElement {
                center: v.center,
                axis: v.axis.normalize_or(Vec3::Z),
                gamma: v.strength,
                gamma0: v.strength,
                radius0: v.radius,
                span: v.span,
                age: 0.0,
                lifetime: p.vortex_lifetime,
                nu: 0.0,
                kind: VortexKind::Scene,
            })
            .collect();
        let mut field = VortexField {
            mean: p.wind,
            boundary,
            vortices,
            bounds,
            time: 0.0,
            shedders: Vec::new(),
            flow_boundary: FlowBoundary {
                wind: Vec3::new(p.wind.x, 0.0, p.wind.z),
                z0: p.roughness,
                ground_y: ground_y.unwrap_or(bounds.min.y),
                open: p.drift.boundary == DriftBoundary::Open,
            },
            open_fraction: p.porosity.clone(),
            shedding: p.shedding,
            turbulence: p.turbulence,
            seed,
            births: 0,
        };
        field.shedders = field.make_shedders(obstacles);
        let n_ambient = (16.0 * p.turbulence).ceil() as usize;
        for _ in 0..n_ambient {
            let e = field.ambient_eddy(true);
            field.vortices.push(e);
        }
        field
    }

    /// A field over the solid grid's domain: ground level and obstacle boxes from its labels.
    pub fn for_solid(params: &SnowfallParams, solid: &SolidGrid, seed: u64) -> Self {
        let (ground_y, obstacles) = scan_solid(solid);
        Self::new(params, solid.spec.bounds(), ground_y, &obstacles, seed)
    }

    /// True when the field changes in time (any vortex element now or later).
    pub fn is_unsteady(&self) -> bool {
        !self.vortices.is_empty() || !self.shedders.is_empty()
    }

    /// The mean wind (with its boundary layer) at `p`.
    #[inline]
    pub fn mean_velocity(&self, p: Vec3) -> Vec3 {
        match &self.boundary {
            Some(bl) => {
                let f = bl.factor(p.y);
                Vec3::new(self.mean.x * f, self.mean.y, self.mean.z * f)
            }
            None => self.mean,
        }
    }

    /// The part of the velocity the vortex elements induce at `p`.
    #[inline]
    pub fn vortex_velocity(&self, p: Vec3) -> Vec3 {
        self.vortices
            .iter()
            .fold(Vec3::ZERO, |u, v| u + v.velocity(p))
    }

    /// Air velocity at `p` now, in free air (obstacles are not seen here).
    #[inline]
    pub fn velocity(&self, p: Vec3) -> Vec3 {
        self.mean_velocity(p) + self.vortex_velocity(p)
    }

    /// Advances the field by `dt`: advect, decay, shed, renew eddies.
    pub fn step(&mut self, dt: f32) {
        // Advect every element by the flow at its centre, less its own (zero) self-induction.
        let moves: Vec<Vec3> = (0..self.vortices.len())
            .map(|i| {
                let c = self.vortices[i].center;
                let mut u = self.mean_velocity(c);
                for (j, v) in self.vortices.iter().enumerate() {
                    if j != i {
                        u += v.velocity(c);
                    }
                }
                u * dt
            })
            .collect();
        let b = self.bounds;
        for (v, d) in self.vortices.iter_mut().zip(moves) {
            v.center += d;
            v.age += dt;
            if v.lifetime > 0.0 {
                v.gamma = v.gamma0 * (-v.age / v.lifetime).exp();
            }
            if v.kind != VortexKind::Shed {
                // Scene vortices and eddies re-enter on the far side (a statistically steady wind).
                v.center.x = wrap(v.center.x, b.min.x, b.max.x);
                v.center.z = wrap(v.center.z, b.min.z, b.max.z);
            }
        }
        // Remove decayed shed vortices and those blown far out; renew dead eddies.
        let margin = 0.5 * b.size().max_element();
        self.vortices.retain(|v| {
            v.kind != VortexKind::Shed
                || (v.gamma.abs() > 0.05 * v.gamma0.abs() && b.expand(margin).contains(v.center))
        });
        for i in 0..self.vortices.len() {
            let v = self.vortices[i];
            if v.kind == VortexKind::Ambient && v.age > 3.0 * v.lifetime {
                self.vortices[i] = self.ambient_eddy(false);
            }
        }
        self.time += dt;
        self.shed();
    }

    /// Sheds the lee vortices that are due.
    fn shed(&mut self) {
        let u = self.mean.length();
        if self.shedding <= 0.0 || u < 0.05 {
            return;
        }
        let t = self.time;
        for s in &mut self.shedders {
            let gamma = self.shedding * 0.5 * u * s.height;
            while s.next_roll <= t {
                s.next_roll += s.roll_period;
                self.vortices.push(VortexElement {
                    center: s.roll_center,
                    axis: s.roll_axis,
                    gamma,
                    gamma0: gamma,
                    radius0: 0.3 * s.height,
                    span: s.roll_span,
                    age: 0.0,
                    lifetime: 2.0 * s.height / u,
                    nu: 0.01 * u * s.height,
                    kind: VortexKind::Shed,
                });
            }
            while s.next_side <= t {
                s.next_side += s.side_period;
                let side = (s.side_parity & 1) as usize;
                s.side_parity += 1;
                let sign = if side == 0 { 1.0 } else { -1.0 };
                let g = self.shedding * 0.5 * u * s.width;
                self.vortices.push(VortexElement {
                    center: s.side_centers[side],
                    axis: Vec3::Y,
                    gamma: sign * g,
                    gamma0: sign * g,
                    radius0: 0.3 * s.width,
                    span: s.side_span,
                    age: 0.0,
                    lifetime: 2.0 * s.width / u,
                    nu: 0.01 * u * s.width,
                    kind: VortexKind::Shed,
                });
            }
        }
    }

    /// The lee shedding sources of each obstacle for the current mean wind.
    fn make_shedders(&self, obstacles: &[Obstacle]) -> Vec<Shedder> {
        let u_h = Vec3::new(self.mean.x, 0.0, self.mean.z);
        let u = u_h.length();
        if u < 0.05 || self.shedding <= 0.0 {
            return Vec::new();
        }
        let d = u_h / u;
        let cross = Vec3::Y.cross(d); // the roll's axis: flow over the top turns down behind
        obstacles
            .iter()
            .filter(|o| !o.bounds.is_empty())
            .map(|o| {
                let b = o.bounds;
                let c = b.center();
                let half = 0.5 * b.size();
                // Extent of the box along the wind and across it.
                let along = half.x * d.x.abs() + half.z * d.z.abs();
                let across = half.x * cross.x.abs() + half.z * cross.z.abs();
                let height = b.size().y.max(1e-3);
                let width = (2.0 * across).max(1e-3);
                let lee = c + d * along;
                Shedder {
                    roll_center: Vec3::new(lee.x, b.max.y, lee.z) + d * 0.3 * height,
                    roll_axis: cross,
                    roll_span: across.max(0.1 * height),
                    roll_period: height / (0.2 * u),
                    side_centers: [
                        Vec3::new(lee.x, c.y, lee.z) + cross * across + d * 0.3 * width,
                        Vec3::new(lee.x, c.y, lee.z) - cross * across + d * 0.3 * width,
                    ],
                    side_span: 0.5 * height,
                    side_period: width / (0.2 * u),
                    height,
                    width,
                    next_roll: 0.0,
                    next_side: 0.5 * width / (0.2 * u),
                    side_parity: 0,
                }
            })
            .collect()
    }

    /// A new ambient eddy (at birth, ages spread so they do not all die together).
    fn ambient_eddy(&mut self, initial: bool) -> VortexElement {
        let mut r = rng::stream(self.seed, "wind-eddy", self.births);
        self.births += 1;
        let b = self.bounds;
        let size = b.size();
        let radius = (0.12 * size.y.min(size.x).min(size.z)).max(0.02);
        let u = self.mean.length();
        let v_max = 0.5 * self.turbulence * (u + 0.5);
        let gamma = v_max * std::f32::consts::TAU * radius / 0.72;
        let sign = if r.random::<bool>() { 1.0 } else { -1.0 };
        // Axes mostly horizontal: eddies of a sheared wind roll over.
        let axis = Vec3::new(
            r.random::<f32>() - 0.5,
            0.4 * (r.random::<f32>() - 0.5),
            r.random::<f32>() - 0.5,
        )
        .normalize_or(Vec3::Z);
        let center = b.min + size * Vec3::new(r.random(), r.random(), r.random());
        let lifetime = 1.0 + 2.0 * r.random::<f32>();
        VortexElement {
            center,
            axis,
            gamma: sign * gamma,
            gamma0: sign * gamma,
            radius0: radius,
            span: 2.5 * radius,
            age: if initial {
                3.0 * lifetime * r.random::<f32>()
            } else {
                0.0
            },
            lifetime,
            nu: 0.0,
            kind: VortexKind::Ambient,
        }
    }
}

/// `x` wrapped into `lo .. hi`.
fn wrap(x: f32, lo: f32, hi: f32) -> f32 {
    let w = hi - lo;
    if w <= 0.0 {
        x
    } else {
        lo + (x - lo).rem_euclid(w)
    }
}

/// The ground level (median height of the ground's top) and each object's bounding box.
pub fn scan_solid(solid: &SolidGrid) -> (Option<f32>, Vec<Obstacle>) {
    let d = solid.spec.dims;
    let h = solid.spec.voxel;
    let mut tops = Vec::new();
    let mut boxes: Vec<Aabb> = Vec::new();
    for i in 0..d.nx {
        for k in 0..d.nz {
            let mut top = None;
            for j in 0..d.ny {
                let l = *solid.labels.get(i, j, k);
                if l == SolidGrid::GROUND {
                    top = Some(j);
                } else if l >= 2 {
                    let n = (l - 2) as usize;
                    if boxes.len() <= n {
                        boxes.resize(n + 1, Aabb::EMPTY);
                    }
                    let lo = solid.spec.origin + h * Vec3::new(i as f32, j as f32, k as f32);
                    boxes[n] = boxes[n].grow(lo).grow(lo + Vec3::splat(h));
                }
            }
            if let Some(t) = top {
                tops.push(t);
            }
        }
    }
    let ground_y = if tops.is_empty() {
        None
    } else {
        let mid = tops.len() / 2;
        let (_, m, _) = tops.select_nth_unstable(mid);
        Some(solid.spec.origin.y + h * (*m as f32 + 1.0))
    };
    (
        ground_y,
        boxes
            .into_iter()
            .filter(|b| !b.is_empty())
            .map(|bounds| Obstacle { bounds })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use snowscape_params::Vortex;

    fn field() -> VortexField {
        let params = SnowfallParams {
            wind: Vec3::new(1.0, 0.0, 0.3),
            turbulence: 0.6,
            vortex: vec![
                Vortex {
                    center: Vec3::new(0.0, 0.5, 0.0),
                    axis: Vec3::Z,
                    strength: 0.8,
                    radius: 0.2,
                    span: 0.0,
                },
                Vortex {
                    center: Vec3::new(0.3, 0.4, 0.2),
                    axis: Vec3::new(1.0, 1.0, 0.0),
                    strength: -0.5,
                    radius: 0.1,
                    span: 0.3,
                },
            ],
            ..Default::default()
        };
        let b = Aabb::new(Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 1.5, 1.0));
        VortexField::new(&params, b, Some(0.0), &[], 3)
    }

    #[test]
    fn vortex_field_is_divergence_free() {
        let f = field();
        let eps = 1e-3f32;
        let mut rng = rng::stream(5, "test", 0);
        let mut worst = 0.0f32;
        for _ in 0..500 {
            let p = Vec3::new(
                rng.random::<f32>() * 2.0 - 1.0,
                rng.random::<f32>() * 1.4 + 0.05,
                rng.random::<f32>() * 2.0 - 1.0,
            );
            // Central differences of the vortex part: the Jacobian and its trace.
            let mut jac = [Vec3::ZERO; 3];
            for (a, e) in [Vec3::X, Vec3::Y, Vec3::Z].into_iter().enumerate() {
                jac[a] =
                    (f.vortex_velocity(p + eps * e) - f.vortex_velocity(p - eps * e)) / (2.0 * eps);
            }
            let div = jac[0].x + jac[1].y + jac[2].z;
            let grad =
                (jac[0].length_squared() + jac[1].length_squared() + jac[2].length_squared())
                    .sqrt();
            if grad > 1e-2 {
                worst = worst.max(div.abs() / grad);
            }
        }
        assert!(worst < 1e-3, "relative divergence {worst}");
    }

    #[test]
    fn lamb_oseen_profile_and_rotation_sense() {
        let v = VortexElement {
            center: Vec3::ZERO,
            axis: Vec3::Z,
            gamma: 1.0,
            gamma0: 1.0,
            radius0: 0.1,
            span: 0.0,
            age: 0.0,
            lifetime: 0.0,
            nu: 0.0,
            kind: VortexKind::Scene,
        };
        // Far from the core: Γ / (2π r); counter-clockwise about +z.
        let u = v.velocity(Vec3::new(1.0, 0.0, 0.0));
        assert!((u.y - 1.0 / std::f32::consts::TAU).abs() < 1e-4 && u.x.abs() < 1e-6);
        // On the axis: finite (zero).
        assert!(v.velocity(Vec3::ZERO).length() < 1e-6);
    }

    #[test]
    fn vortices_are_advected_and_shed_vortices_decay() {
        let params = SnowfallParams {
            wind: Vec3::new(2.0, 0.0, 0.0),
            ..Default::default()
        };
        let b = Aabb::new(Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 1.5, 1.0));
        let ob = Obstacle {
            bounds: Aabb::new(Vec3::new(-0.1, 0.0, -0.1), Vec3::new(0.1, 0.5, 0.1)),
        };
        let mut f = VortexField::new(&params, b, Some(0.0), &[ob], 1);
        for _ in 0..20 {
            f.step(0.02);
        }
        let roll = f
            .vortices
            .iter()
            .find(|v| v.axis.y.abs() < 0.5)
            .expect("a lee roll is shed");
        // Shed at the top lee edge, then carried downwind.
        assert!(
            roll.center.x > 0.1 && roll.center.y > 0.3,
            "{:?}",
            roll.center
        );
        // The roll turns the flow down behind the obstacle: below its centre the flow runs back.
        let below = roll.velocity(roll.center - Vec3::new(0.0, 0.5 * roll.radius(), 0.0));
        assert!(below.x < 0.0, "{below:?}");
        for _ in 0..400 {
            f.step(0.02);
        }
        assert!(
            f.vortices.iter().all(|v| v.age < 2.0),
            "old shed vortices are removed"
        );
    }
}
