//! A shadow map toward the sun: for flakes in the air, whether the snow, the ground or an
//! obstacle stands between them and the sun.
//!
//! Rays are cast from a plane beyond the domain on the sun's side, against the light, through
//! a grid of texels covering the domain's shadow-casting box seen from the sun; each texel
//! keeps the distance along the light to the first thing hit (Williams 1978). A point is in
//! shadow where it lies farther along the light than its texel's first hit. Lookups filter
//! the comparison over the four nearest texels (percentage-closer filtering, Reeves, Salesin
//! & Cook 1987), so a flake drifting across a shadow's edge dims smoothly instead of blinking.
//! Points outside the map are lit (only the domain casts shadows; the surround is level
//! snow that shades nothing above it).

use glam::{Vec2, Vec3};
use rayon::prelude::*;
use snowscape_core::{Aabb, Ray};

/// The distances to the first hit along the light, on a grid across it.
#[derive(Clone, Debug)]
pub struct SunShadow {
    /// Unit vector toward the sun.
    to_sun: Vec3,
    /// Two unit vectors across the light.
    e1: Vec3,
    e2: Vec3,
    /// The map's plane origin (on the sun's side of the box).
    origin: Vec3,
    /// Texel edge, metres.
    texel: f32,
    /// Texels per side.
    n: usize,
    /// Distance from the plane along −to_sun to the first hit, per texel (infinite: none).
    first: Vec<f32>,
}

impl SunShadow {
    /// Casts `n × n` rays against the light over the box `casters` (what can cast a shadow),
    /// `hit` giving the distance to the first surface along a ray.
    pub fn build(
        casters: Aabb,
        to_sun: Vec3,
        n: usize,
        hit: impl Fn(&Ray) -> Option<f32> + Sync,
    ) -> Self {
        let to_sun = to_sun.normalize();
        let a = if to_sun.y.abs() < 0.9 {
            Vec3::Y
        } else {
            Vec3::X
        };
        let e1 = to_sun.cross(a).normalize();
        let e2 = to_sun.cross(e1);
        // The box's corners across the light and along it.
        let corners = (0..8).map(|c| {
            Vec3::new(
                if c & 1 == 0 {
                    casters.min.x
                } else {
                    casters.max.x
                },
                if c & 2 == 0 {
                    casters.min.y
                } else {
                    casters.max.y
                },
                if c & 4 == 0 {
                    casters.min.z
                } else {
                    casters.max.z
                },
            )
        });
        let (mut lo, mut hi, mut far) = (Vec2::splat(f32::MAX), Vec2::splat(f32::MIN), f32::MIN);
        for p in corners {
            let q = Vec2::new(p.dot(e1), p.dot(e2));
            lo = lo.min(q);
            hi = hi.max(q);
            far = far.max(p.dot(to_sun));
        }
        let n = n.max(2);
        let texel = (hi - lo).max_element() / n as f32;
        let origin = lo.x * e1 + lo.y * e2 + (far + 0.01) * to_sun;
        let first = (0..n * n)
            .into_par_iter()
            .map(|t| {
                let (i, j) = (t % n, t / n);
                let o = origin + ((i as f32 + 0.5) * e1 + (j as f32 + 0.5) * e2) * texel;
                hit(&Ray::new(o, -to_sun)).unwrap_or(f32::INFINITY)
            })
            .collect();
        SunShadow {
            to_sun,
            e1,
            e2,
            origin,
            texel,
            n,
            first,
        }
    }

    /// Fraction of the sun seen from `p`, 0 (shadowed) … 1 (lit), filtered over four texels.
    pub fn light(&self, p: Vec3) -> f32 {
        let d = p - self.origin;
        let depth = -d.dot(self.to_sun);
        let u = d.dot(self.e1) / self.texel - 0.5;
        let v = d.dot(self.e2) / self.texel - 0.5;
        let n = self.n as f32;
        if !(u > -1.0 && v > -1.0 && u < n && v < n) {
            return 1.0;
        }
        let (i0, j0) = (u.floor(), v.floor());
        let (fu, fv) = (u - i0, v - j0);
        // A bias of one texel along the light keeps a surface from shading itself.
        let bias = self.texel;
        let lit = |i: f32, j: f32| -> f32 {
            if i < 0.0 || j < 0.0 || i >= n || j >= n {
                return 1.0;
            }
            let f = self.first[j as usize * self.n + i as usize];
            f32::from(u8::from(depth <= f + bias))
        };
        let a = lit(i0, j0) * (1.0 - fu) + lit(i0 + 1.0, j0) * fu;
        let b = lit(i0, j0 + 1.0) * (1.0 - fu) + lit(i0 + 1.0, j0 + 1.0) * fu;
        a * (1.0 - fv) + b * fv
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.first.len() * 4
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_roof_shades_what_is_under_it_and_nothing_else() {
        // A horizontal square roof at y = 2, x, z in -1..1, sun straight up at an angle.
        let to_sun = Vec3::new(0.3, 1.0, 0.0).normalize();
        let roof = |r: &Ray| -> Option<f32> {
            if r.dir.y.abs() < 1e-6 {
                return None;
            }
            let t = (2.0 - r.origin.y) / r.dir.y;
            let p = r.origin + r.dir * t;
            (t > 0.0 && p.x.abs() < 1.0 && p.z.abs() < 1.0).then_some(t)
        };
        let casters = Aabb {
            min: Vec3::new(-1.0, 1.9, -1.0),
            max: Vec3::new(1.0, 2.1, 1.0),
        };
        let map = SunShadow::build(casters, to_sun, 128, roof);
        // Under the roof, along the light: shadowed; above it and beside it: lit.
        let under = Vec3::new(0.0, 2.0, 0.0) - to_sun * 1.0;
        assert_eq!(map.light(under), 0.0);
        assert_eq!(map.light(Vec3::new(0.0, 2.5, 0.0)), 1.0);
        assert_eq!(map.light(Vec3::new(3.0, 1.0, 0.0)), 1.0);
        assert_eq!(map.light(Vec3::new(0.0, 1.0, 5.0)), 1.0);
    }
}
