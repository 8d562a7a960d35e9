//! The radiance along one camera ray: equation (26) on the snow, plain shading on obstacles,
//! the sky where nothing is hit.
//!
//! On the snow (seed section 6.3, our readings marked in `seed-notes.md`):
//!
//! ```text
//! surface  = I_0 c_sun V_sun (K_d cos θ + G) + I_a c_sky K_d h(n)
//! volume   = Σ_{t_in}^{t_out} T_view(t) (1 − e^{−γ ρ Δs}) [ I_0 c_sun T_sun(t) π f(n_ρ, l, v) |n_ρ·l|
//!                                                        + I_a c_sky K_d h(n) T_view(t) ]
//! I_e      = surface + (1 − K_s) volume          (polygon mode: surface only)
//! ```
//!
//! - `V_sun`: a shadow ray toward the sun through snow and obstacles (hard shadows).
//!   The glint `G` stands for the seed's `K_s cos^n ψ`: each ice grain's facet is a mirror, so
//!   its lobe is the sun's disc widened by the facet's flatness (no Phong exponent), and it is
//!   evaluated filtered over the pixel
//!   footprint ([`crate::grain`]): the ice-grain texture's grains are sub-pixel, so instead of
//!   point-sampling one grain per ray we count the glinting grains a pixel covers (a few
//!   bright sparkles whose mean radiance is right at any resolution); `K_s` in `(1 − K_s)` is
//!   the texture's mean specular coverage.
//! - `h(n) = V_sky (1 + n_y)/2 + 0.4 (1 − n_y)/2`: sky light from above, times the sky
//!   visibility `V_sky` of [`crate::skyvis`] (ambient occlusion), plus light bounced by the
//!   snow field below (our addition to the seed's constant `I_a K_d`, so overhangs and the
//!   snow under a roof darken and turn blue).
//! - `T_view = exp(−γ Σ ρ Δs)` is the seed's attenuation; `1 − e^{−γρΔs}` is `γ ρ Δs` integrated
//!   exactly over a step, so a coarse step cannot overshoot. The scattering function `f` is the
//!   flake shading function ([`crate::scatter::FacetShading`]) with the iso-density normal
//!   `n_ρ = −∇ρ/|∇ρ|` (Sobel gradient of the noise); `π f` makes a facet facing the light
//!   return `K_d`, matching the surface term's units. `T_sun` comes from the transmittance
//!   grid (snow and obstacle shadows). Sky light reaching depth is attenuated like the view.
//! - `t_out` is where the ray leaves the snow (the blurred field, whose iso-surface the mesh
//!   is, drops below the threshold) or meets an obstacle, at most `max_depth` below `t_in`, or where `T_view` < 2 %: snow is optically thick, so light
//!   from deeper cannot show. Light behind `t_out` is not added (the snow is treated as opaque).
//!
//! Far away the noise is read filtered by the pixel's footprint ([`crate::prefilter`]), rays
//! that miss everything below the horizon meet the far snow plane ([`crate::surround`]),
//! and every hit is seen through clear air (aerial perspective, [`crate::aerial`]).
//!
//! Colours: `c_sun` warm by the sun's elevation, `c_sky` the bluish mean of the clear sky
//! ([`crate::sky`]), linear RGB. Every lookup is deterministic; nothing is sampled at random.

use glam::Vec3;
use snowscape_core::Ray;

use crate::aerial::Haze;
use crate::prefilter::ShadedPyramid;
use crate::scatter::FacetShading;
use crate::sky::Sky;
use crate::surround::FarPlane;
use crate::transmittance::TransmittanceGrid;
use crate::volume::{self, NoiseVolume};
use crate::world::{Surface, SurfaceHit, World};

/// What one camera sample sees.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sample {
    /// Radiance by the full equation (26) (equal to `polygon` off the snow).
    pub full: Vec3,
    /// Radiance by the surface terms only.
    pub polygon: Vec3,
    /// 0 sky, 1 snow, `n + 2` obstacle `n` (for edge detection in anti-aliasing).
    pub id: u32,
    /// Distance from the eye to what was hit, metres (infinite for the sky): the depth the
    /// falling flakes are composited against.
    pub depth: f32,
    /// World-space unit shading normal of what was hit, turned toward the eye (zero for the
    /// sky): the normal pass ([`crate::aov`]).
    pub normal: Vec3,
    /// True when what was hit is snow (the cover, the surround or the far snow plane): the
    /// snow mask.
    pub snow: bool,
    /// The object id of what was hit ([`crate::aov`]): 0 sky, the obstacle's label
    /// (`SolidGrid`'s: 1 ground, `n + 2` scene object `n`), and on snow the label of what
    /// the snow lies on (straight below it; the ground for the surround and the far plane).
    pub label: u32,
}

/// Constants of the equation, taken once from the parameters.
#[derive(Clone, Copy, Debug)]
pub struct Terms {
    /// `I_0 c_sun`.
    pub sun: Vec3,
    /// `I_a c_sky`.
    pub ambient: Vec3,
    /// `I_a` (scales the sky seen directly).
    pub i_a: f32,
    /// `K_d`.
    pub k_d: f32,
    /// `γ`, 1/m.
    pub gamma: f32,
    /// March step, m.
    pub step: f32,
    /// Deepest march below `t_in`, m.
    pub max_depth: f32,
    /// The volume's scattering function.
    pub scatter: FacetShading,
    /// Offset of secondary ray origins off surfaces, m.
    pub eps: f32,
    /// Angle one pixel subtends, radians (the glints' and the volume's footprint).
    pub pixel_angle: f32,
    /// Whether to march the volume at all.
    pub volume: bool,
    /// Iso-level of the surface in the blurred field.
    pub threshold: f32,
    /// Aerial perspective: the clear air between the eye and what it sees, toward the sky's
    /// colour at the horizon (its `airlight` is unused: see [`Integrator::shade`]).
    pub haze: Haze,
}

/// Everything a ray needs.
pub struct Integrator<'a> {
    /// Geometry.
    pub world: &'a World<'a>,
    /// Sun and sky.
    pub sky: Sky,
    /// Noise density and gradient (full mode).
    pub noise: Option<&'a NoiseVolume>,
    /// The noise's shading filtered by footprint (full mode; none: the noise at every
    /// distance, as the seed has it).
    pub filtered: Option<&'a ShadedPyramid>,
    /// Sun transmittance (full mode).
    pub trans: Option<&'a TransmittanceGrid>,
    /// Sun transmittance below the surround's level snow (full mode; none: a uniform layer
    /// of the noise's mean density).
    pub layer: Option<&'a crate::transmittance::LayerTransmittance>,
    /// The blurred snow field and its placement (full mode): where the snow ends inside.
    pub field: Option<(&'a snowscape_core::Grid3<f32>, snowscape_core::GridSpec)>,
    /// Ice grains (filtered glints).
    pub grains: &'a crate::grain::Grains,
    /// Where the melt coarsened the snow, if it ran.
    pub aged: Option<&'a crate::aged::Aged<'a>>,
    /// Sky visibility (ambient occlusion); none: the whole sky everywhere.
    pub sky_vis: Option<&'a crate::skyvis::SkyVisibility>,
    /// The snow plane beyond the surround, to the horizon (none without ground).
    pub far: Option<FarPlane>,
    /// The sun's light carried through the pack and the share of the Lambert term it takes
    /// (`render.translucency`; none: the seed's local term).
    pub diffusion: Option<(&'a crate::diffusion::Diffusion, f32)>,
    /// Equation constants.
    pub terms: Terms,
    /// The object id ([`Sample::label`]) of each of the world's obstacles, by index, and
    /// their plan boxes ([`crate::aov::ObjectIds`]).
    pub ids: &'a crate::aov::ObjectIds,
}

impl Integrator<'_> {
    /// The iso-level of the snow surface in the blurred field.
    #[inline]
    fn threshold_level(&self) -> f32 {
        self.terms.threshold
    }
}

/// Ambient weight of a surface with unit normal `n` that sees a fraction `v_sky` of the sky:
/// sky light from above, occluded, plus light bounced off the sunlit snow field below (not
/// occluded by what hides the sky: the underside of a roof still sees the snow).
#[inline]
fn hemi(n: Vec3, v_sky: f32) -> f32 {
    0.5 * (1.0 + n.y) * v_sky + 0.2 * (1.0 - n.y)
}

impl Integrator<'_> {
    /// Traces one camera ray.
    pub fn trace(&self, ray: &Ray) -> Sample {
        self.shade(ray, self.world.intersect(ray, 0.0, f32::INFINITY))
    }

    /// Traces the `i`-th pixel-centre ray with its first hits found by projection (see
    /// [`crate::primary`]).
    pub fn trace_primary(&self, ray: &Ray, hits: &crate::world::PrimaryHits, i: usize) -> Sample {
        self.shade(ray, self.world.intersect_primary(ray, hits, i))
    }

    /// The radiance of what a camera ray hit (or of the far snow plane, or of the sky), seen
    /// through the air: `L T(d) + L_air (1 − T(d))` ([`crate::aerial`]), with `L_air` the
    /// sky's radiance at the horizon below the ray's azimuth, so far snow meets the sky in its
    /// colour. The sky itself already is the air seen to infinity.
    fn shade(&self, ray: &Ray, hit: Option<SurfaceHit>) -> Sample {
        let hit = hit.or_else(|| self.far_hit(ray));
        let depth = hit
            .as_ref()
            .map_or(f32::INFINITY, |h| h.t * ray.dir.length());
        let s = Sample {
            normal: hit.as_ref().map_or(Vec3::ZERO, |h| h.n),
            snow: hit
                .as_ref()
                .is_some_and(|h| !matches!(h.what, Surface::Object(_))),
            label: hit.as_ref().map_or(crate::aov::SKY_ID, |h| self.label(h)),
            ..self.shade_hit(ray, hit)
        };
        if !depth.is_finite() || self.terms.haze.sigma <= 0.0 {
            return Sample { depth, ..s };
        }
        let t_air = self.terms.haze.transmittance(depth);
        let flat = Vec3::new(ray.dir.x, 0.0, ray.dir.z).normalize_or(Vec3::X);
        let air = self.terms.i_a * self.sky.radiance(flat) / self.sky.mean_luminance;
        Sample {
            full: s.full * t_air + air * (1.0 - t_air),
            polygon: s.polygon * t_air + air * (1.0 - t_air),
            depth,
            ..s
        }
    }

    /// The object id of a hit ([`Sample::label`]): an obstacle's own; on the snow cover, that
    /// of the first obstacle straight below the hit (the ground where there is none); on the
    /// surround and the far plane, the ground's.
    fn label(&self, hit: &SurfaceHit) -> u32 {
        let ids = self.ids;
        match hit.what {
            Surface::Object(n) => ids.of(n),
            Surface::Surround => crate::aov::GROUND_ID,
            // Outside every obstacle's plan the ray down could meet only the ground.
            Surface::Snow if !ids.may_lie_on_object(hit.p) => crate::aov::GROUND_ID,
            Surface::Snow => self
                .world
                .first_object(&Ray::new(hit.p, -Vec3::Y), 0.0, f32::INFINITY)
                .map_or(crate::aov::GROUND_ID, |(_, n)| ids.of(n)),
        }
    }

    /// The far snow plane's hit, shaded as the surround.
    fn far_hit(&self, ray: &Ray) -> Option<SurfaceHit> {
        let far = self.far?;
        let t = far.hit(ray.origin, ray.dir)?;
        Some(SurfaceHit {
            t,
            p: ray.at(t),
            n: far.n,
            n_g: far.n,
            front: true,
            what: Surface::Surround,
        })
    }

    /// [`Integrator::shade`] less the depth.
    fn shade_hit(&self, ray: &Ray, hit: Option<SurfaceHit>) -> Sample {
        let Some(hit) = hit else {
            // The sky at the scale of the ambient term: a white surface under the whole sky
            // reads I_a, so the sky's mean radiance is I_a too.
            let c = self.terms.i_a * self.sky.radiance(ray.dir) / self.sky.mean_luminance;
            return Sample {
                full: c,
                polygon: c,
                id: 0,
                depth: f32::INFINITY,
                ..Sample::default()
            };
        };
        match hit.what {
            Surface::Snow => self.snow(ray, &hit, false),
            Surface::Surround => self.snow(ray, &hit, true),
            Surface::Object(n) => {
                let c = self.object(ray, &hit, n);
                Sample {
                    full: c,
                    polygon: c,
                    id: n + 2,
                    depth: 0.0,
                    ..Sample::default()
                }
            }
        }
    }

    /// Fraction of the sky seen from a surface point (1 without a grid).
    #[inline]
    fn sky_visibility(&self, hit: &SurfaceHit) -> f32 {
        self.sky_vis.map_or(1.0, |s| {
            s.sample(hit.p, hit.n, |o, w, t_max| {
                self.world.occluded(&Ray::new(o, w), 0.0, t_max)
            })
        })
    }

    /// Sun visibility from a surface point (1 lit, 0 shadowed or facing away).
    #[inline]
    fn sun_visible(&self, hit: &SurfaceHit) -> f32 {
        let l = self.sky.sun_dir;
        if hit.n_g.dot(l) <= 0.0 && hit.n.dot(l) <= 0.0 {
            return 0.0;
        }
        let origin = hit.p + hit.n_g * self.terms.eps;
        f32::from(u8::from(!self.world.occluded(
            &Ray::new(origin, l),
            0.0,
            f32::INFINITY,
        )))
    }

    /// Obstacle or ground: Lambert plus a faint dielectric Blinn–Phong highlight.
    fn object(&self, ray: &Ray, hit: &SurfaceHit, n_obj: u32) -> Vec3 {
        let m = self.world.material(n_obj);
        let albedo = Vec3::from_array(m.albedo);
        let (n, l, v) = (hit.n, self.sky.sun_dir, -ray.dir);
        let cos_t = n.dot(l).max(0.0);
        let vis = if cos_t > 0.0 {
            self.sun_visible(hit)
        } else {
            0.0
        };
        let r = m.roughness.clamp(0.02, 1.0);
        let n_s = (2.0 / (r * r * r * r) - 2.0).clamp(1.0, 4000.0);
        let h = (l + v).normalize_or_zero();
        let spec = 0.04 * (n_s + 8.0) / 8.0 * n.dot(h).max(0.0).powf(n_s);
        self.terms.sun * vis * (albedo * cos_t + Vec3::splat(spec * cos_t))
            + self.terms.ambient * albedo * hemi(n, self.sky_visibility(hit))
    }

    /// Equation (26) at a snow hit (`surround`: on the surround's snow).
    fn snow(&self, ray: &Ray, hit: &SurfaceHit, surround: bool) -> Sample {
        let t = &self.terms;
        let (n, l, v) = (hit.n, self.sky.sun_dir, -ray.dir);

        // Surface term: Phong with K_s and facet normal from the ice-grain texture.
        let cos_t = n.dot(l).max(0.0);
        let vis = if cos_t > 0.0 {
            self.sun_visible(hit)
        } else {
            0.0
        };
        // Melt forms where the melt coarsened the grains (crate::aged).
        let aged = self.aged.map(|a| (a, a.metamorphism(hit.p)));
        let m = aged.map_or(0.0, |(_, m)| m);
        let k_s = match aged {
            Some((a, m)) if m > 0.0 => (1.0 - m) * self.grains.k_s_mean() + m * a.coarse.k_s_mean(),
            _ => self.grains.k_s_mean(),
        };
        let k_d = t.k_d * (1.0 - crate::aged::ALBEDO_LOSS * m);
        let ambient = t.ambient * k_d * hemi(n, self.sky_visibility(hit));
        // Glints filtered over the pixel footprint (crate::grain).
        let glint = if vis > 0.0 {
            let dist = hit.t * ray.dir.length();
            let footprint = dist * t.pixel_angle / v.dot(n).abs().max(0.1).sqrt();
            let fine = self.grains.glint(hit.p, n, l, v, footprint);
            match aged {
                Some((a, m)) if m > 0.0 => {
                    (1.0 - m) * fine + m * a.coarse.glint(hit.p, n, l, v, footprint)
                }
                _ => fine,
            }
        } else {
            0.0
        };
        let surface = match self.diffusion {
            // Part of the Lambert term's light carried through the pack (crate::diffusion);
            // the surround and the far plane are level snow, where it equals the local term.
            Some((d, m)) if !surround && d.covers(hit.p) => match d.irradiance(hit.p, n) {
                Some(carried) => {
                    t.sun * (k_d * ((1.0 - m) * vis * cos_t + m * carried) + vis * glint) + ambient
                }
                None => t.sun * vis * (k_d * cos_t + glint) + ambient,
            },
            _ => t.sun * vis * (k_d * cos_t + glint) + ambient,
        };
        if !hit.front {
            // Seen from inside the snow (camera buried): no volume, just the surface.
            return Sample {
                full: surface,
                polygon: surface,
                id: 1,
                depth: 0.0,
                ..Sample::default()
            };
        }
        let volume = if t.volume {
            self.march(ray, hit, ambient, surround.then_some(vis))
        } else {
            Vec3::ZERO
        };
        Sample {
            full: surface + (1.0 - k_s) * volume,
            polygon: surface,
            id: 1,
            depth: 0.0,
            ..Sample::default()
        }
    }

    /// The volume term from `t_in` (the snow hit) to `t_out`. On the surround
    /// (`surround = Some(V_sun)`), which is level snow deeper than the march, the snow does not
    /// end inside and `T_sun` is `V_sun` times the periodic slab's sweep at depth `d` below
    /// the surface ([`crate::transmittance::LayerTransmittance`]; without it, a uniform layer
    /// of the noise's mean density, `exp(−γ ρ̄ d / max(n·l, 0.05))`). Where the pixel's
    /// footprint exceeds a texel of the noise, ρ and the scattering term come from the
    /// filtered pyramid ([`crate::prefilter`]).
    fn march(&self, ray: &Ray, hit: &SurfaceHit, ambient: Vec3, surround: Option<f32>) -> Vec3 {
        let (Some(noise), Some(trans), Some((field, spec))) = (self.noise, self.trans, self.field)
        else {
            return Vec3::ZERO;
        };
        let t = &self.terms;
        let (l, v) = (self.sky.sun_dir, -ray.dir);
        // t_out: an obstacle along the ray, at most max_depth; leaving the snow is found on
        // the way, where the blurred field drops below the iso-level (the mesh's own level).
        let inside = Ray::new(hit.p, ray.dir);
        let depth = self
            .world
            .first_object_hit(&inside, t.eps, t.max_depth)
            .unwrap_or(t.max_depth);
        if depth <= 0.0 {
            return Vec3::ZERO;
        }
        let half = (l + v).normalize_or_zero();
        // The footprint's level in the filtered noise (crate::prefilter): the pixel's width
        // at the hit, widened toward grazing views as the glints' is.
        let lod = self.filtered.map_or(-1.0, |f| {
            let width =
                hit.t * ray.dir.length() * t.pixel_angle / v.dot(hit.n).abs().max(0.1).sqrt();
            f.lod(width)
        });
        let rho_mean = noise.mean();
        let spec_norm_k_s = t.scatter.k_s * t.scatter.spec_norm();
        let k_d_pi = t.scatter.k_d / std::f32::consts::PI;
        let steps = (depth / t.step).ceil().max(1.0) as u32;
        let ds = depth / steps as f32;
        let mut t_view = 1.0f32;
        let mut sum = Vec3::ZERO;
        // Successive steps mostly stay in one cell of each grid: their corners are read once.
        let (mut field_c, mut trans_c, mut noise_c) = Default::default();
        let field_at = |x: Vec3, cache: &mut volume::CornerCache| match volume::Cell8::at(
            field.dims(),
            &spec,
            x,
        ) {
            Some(cell) => cache.blend(&cell, |at| field.as_slice()[at]),
            None => volume::trilinear(field, &spec, x),
        };
        for i in 0..steps {
            let x = inside.at((i as f32 + 0.5) * ds);
            // Past the first step, stop where the ray has left the snow (thin caps, edges).
            if surround.is_none() && i > 0 && field_at(x, &mut field_c) < self.threshold_level() {
                break;
            }
            // Density ρ⁺ and the scattering term S = π f(n_ρ, l, v) |n_ρ·l| (below): of the
            // noise itself where the footprint is finer than a texel, else ⟨ρ⁺ S⟩ / ⟨ρ⁺⟩ of
            // the filtered levels around `lod`, blended.
            let (rho, grad) = noise.sample_cached(x, &mut noise_c);
            let filtered = match self.filtered {
                Some(f) if lod > 0.0 => {
                    let l0 = lod.floor() as usize;
                    let w = lod - l0 as f32;
                    let lo = (l0 > 0).then(|| f.sample(l0, x));
                    let hi = if l0 < f.depth() {
                        f.sample(l0 + 1, x)
                    } else {
                        lo.unwrap_or_default()
                    };
                    Some((lo, hi, w))
                }
                _ => None,
            };
            let rho_exact = rho.max(0.0);
            let rho = match filtered {
                Some((Some(lo), hi, w)) => lo.0 + (hi.0 - lo.0) * w,
                Some((None, hi, w)) => rho_exact + (hi.0 - rho_exact) * w,
                None => rho_exact,
            };
            let alpha = 1.0 - (-t.gamma * rho * ds).exp();
            if alpha > 0.0 {
                // Iso-density normal (either orientation serves the two-sided facet).
                let n_rho = grad.normalize_or(hit.n);
                let t_sun = match surround {
                    None => trans.sample_cached(
                        x,
                        |y| {
                            !self
                                .world
                                .occluded_by_objects(&Ray::new(y, l), 0.0, f32::INFINITY)
                        },
                        &mut trans_c,
                    ),
                    Some(vis) => {
                        let d = (i as f32 + 0.5) * ds * v.dot(hit.n).abs();
                        match self.layer {
                            Some(layer) => vis * layer.sample(x, d),
                            None => vis * (-t.gamma * rho_mean * d / hit.n.dot(l).max(0.05)).exp(),
                        }
                    }
                };
                // π f(n_ρ, l, v) |n_ρ·l| with the half vector fixed along the ray.
                let f_exact = || {
                    let cos_h = n_rho.dot(half).abs().min(1.0);
                    k_d_pi + spec_norm_k_s * t.scatter.lobe(cos_h)
                };
                let lit = match filtered {
                    None => t.sun * (t_sun * std::f32::consts::PI * f_exact() * n_rho.dot(l).abs()),
                    Some((lo, hi, w)) => {
                        let lo_s = lo.map_or_else(
                            || rho_exact * std::f32::consts::PI * f_exact() * n_rho.dot(l).abs(),
                            |lo| lo.1,
                        );
                        t.sun * (t_sun * (lo_s + (hi.1 - lo_s) * w) / rho)
                    }
                };
                sum += t_view * alpha * (lit + ambient * t_view);
                t_view *= 1.0 - alpha;
                if t_view < 0.02 {
                    break;
                }
            }
        }
        sum
    }
}
