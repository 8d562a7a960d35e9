//! The flake shading function: reflection by a small face of ice, seen from either side.
//!
//! The seed (section 6.2) uses "the shading function for snowflakes (the thesis's eq. 17)"
//! as the scattering function of the snow volume, with the iso-density surfaces of the 1/f
//! noise as the faces. Eq. (17) is not in the seed's text, so this is our reconstruction: a
//! two-sided facet with a Lambertian lobe and a normalised Blinn–Phong lobe about the face
//! normal `n`, which may point either way (an iso-surface has no outside):
//!
//! ```text
//! f(l, v) = k_d / π + k_s N(n_s) |n·h|^n_s ,   h = normalize(l + v)
//! N(n_s) = (n_s + 2)(n_s + 4) / (8π (2^(−n_s/2) + n_s))
//! I = f(l, v) |n·l|                                     (light scattered toward v per unit light)
//! ```
//!
//! Promises: `f ≥ 0`; `f(l, v) = f(v, l)` (reciprocity: both lobes depend on `l` and `v` only
//! through `h` or not at all); for `k_d + k_s ≤ 1` the light scattered to one side of the face
//! never exceeds what arrives (directional albedo ≤ 1, tested by quadrature). The flake
//! renderer reuses [`FacetShading`] with its crystals' own faces.

use glam::Vec3;
use std::f32::consts::PI;

/// The flake (facet) shading function, see the module documentation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FacetShading {
    /// Weight of the diffuse (Lambertian) lobe.
    pub k_d: f32,
    /// Weight of the specular (normalised Blinn–Phong) lobe.
    pub k_s: f32,
    /// Phong exponent of the specular lobe.
    pub n_s: f32,
}

impl FacetShading {
    /// The BRDF-like value `f(l, v)` for unit light direction `l` (toward the light), unit
    /// view direction `v` (toward the eye) and unit face normal `n` (either orientation).
    #[inline]
    pub fn f(&self, n: Vec3, l: Vec3, v: Vec3) -> f32 {
        let diffuse = self.k_d * (1.0 / PI);
        let h = (l + v).normalize_or_zero();
        if h == Vec3::ZERO {
            return diffuse;
        }
        let cos_h = n.dot(h).abs().min(1.0);
        diffuse + self.k_s * self.spec_norm() * cos_h.powf(self.n_s)
    }

    /// Normalisation of the Blinn–Phong lobe, `(n+2)(n+4) / (8π (2^{−n/2} + n))`: exact
    /// energy conservation at normal incidence (Giesen 2009), below it elsewhere.
    #[inline]
    pub fn spec_norm(&self) -> f32 {
        let n = self.n_s;
        (n + 2.0) * (n + 4.0) / (8.0 * PI * ((-0.5 * n).exp2() + n))
    }

    /// [`FacetShading::shade`] with the half vector `h = normalize(l + v)` given (zero when
    /// `l = −v`), for a march whose `l` and `v` stay fixed along the ray.
    #[inline]
    pub fn shade_with_half(&self, n: Vec3, l: Vec3, h: Vec3) -> f32 {
        let diffuse = self.k_d * (1.0 / PI);
        let f = if h == Vec3::ZERO {
            diffuse
        } else {
            let cos_h = n.dot(h).abs().min(1.0);
            diffuse + self.k_s * self.spec_norm() * cos_h.powf(self.n_s)
        };
        f * n.dot(l).abs()
    }

    /// `x^n_s` for `x` in 0..=1: by repeated squaring when the exponent is a whole number up
    /// to 64 (the usual case; a few ulps from `powf`, several times faster), else `powf`.
    #[inline]
    pub fn lobe(&self, x: f32) -> f32 {
        let n = self.n_s;
        if (0.0..=64.0).contains(&n) && n.fract() == 0.0 {
            x.powi(n as i32)
        } else {
            x.powf(n)
        }
    }

    /// Light scattered toward `v` per unit light arriving from `l`: `f(l, v) |n·l|`.
    #[inline]
    pub fn shade(&self, n: Vec3, l: Vec3, v: Vec3) -> f32 {
        self.f(n, l, v) * n.dot(l).abs()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    fn unit(rng: &mut snowscape_core::rng::Rng) -> Vec3 {
        loop {
            let p = Vec3::new(
                rng.random::<f32>(),
                rng.random::<f32>(),
                rng.random::<f32>(),
            ) * 2.0
                - 1.0;
            if p.length_squared() > 1e-4 && p.length_squared() <= 1.0 {
                return p.normalize();
            }
        }
    }

    #[test]
    fn non_negative_and_reciprocal() {
        let s = FacetShading {
            k_d: 0.6,
            k_s: 0.4,
            n_s: 50.0,
        };
        let mut rng = snowscape_core::rng::stream(1, "test", 0);
        for _ in 0..2000 {
            let (n, l, v) = (unit(&mut rng), unit(&mut rng), unit(&mut rng));
            let a = s.f(n, l, v);
            assert!(a >= 0.0 && a.is_finite());
            assert!((a - s.f(n, v, l)).abs() <= 1e-5 * a.max(1.0));
            assert!(s.f(-n, l, v) == a, "two-sided");
            let h = (l + v).normalize_or_zero();
            assert!((s.shade_with_half(n, l, h) - s.shade(n, l, v)).abs() <= 1e-5 * a.max(1.0));
        }
    }

    /// Directional albedo ∫ f |n·l| dω_l over the hemisphere on the view side must stay ≤ 1
    /// (and reach about k_d + k_s at normal view), by midpoint quadrature.
    #[test]
    fn energy_is_conserved() {
        for n_s in [1.0f32, 10.0, 120.0, 1000.0] {
            let s = FacetShading {
                k_d: 0.5,
                k_s: 0.5,
                n_s,
            };
            let n = Vec3::Z;
            for view_deg in [0.0f32, 30.0, 60.0, 85.0] {
                let t = view_deg.to_radians();
                let v = Vec3::new(t.sin(), 0.0, t.cos());
                let (n_t, n_p) = (400, 200);
                let mut albedo = 0.0f64;
                for i in 0..n_t {
                    // Quadrature in cos θ (uniform in solid angle).
                    let mu = (i as f32 + 0.5) / n_t as f32;
                    let st = (1.0 - mu * mu).sqrt();
                    for j in 0..n_p {
                        let phi = 2.0 * PI * (j as f32 + 0.5) / n_p as f32;
                        let l = Vec3::new(st * phi.cos(), st * phi.sin(), mu);
                        albedo += (s.shade(n, l, v) * 2.0 * PI / (n_t * n_p) as f32) as f64;
                    }
                }
                assert!(
                    albedo <= 1.0 + 1e-3,
                    "n_s={n_s} view={view_deg}: albedo {albedo}"
                );
                if view_deg == 0.0 && n_s <= 120.0 {
                    assert!(albedo > 0.9, "n_s={n_s}: albedo {albedo} too low");
                }
            }
        }
    }
}
