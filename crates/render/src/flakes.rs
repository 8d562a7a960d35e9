//! Falling flakes drawn over a rendered backdrop: each flake a 3-D texture ray-marched in its
//! own tumbling frame (the seed's chapter 5), motion-blurred along its velocity over the
//! shutter time, blurred into a soft disc away from the focus, hidden behind nearer surfaces
//! by the backdrop's depth, with the distant snow a haze of the same extinction.
//!
//! **Light.** A texel holding ice fraction ρ oriented `o` (a plate's normal, a column's axis)
//! is a cloud of small faces all facing `o` (Kajiya & Kay 1989's texel idea, with the cover
//! renderer's flake shading function [`FacetShading`]):
//!
//! ```text
//! dτ = σ₀ ρ g(o, v) ds                                 (extinction along the view ray)
//! S  = V_sun I_sun π f(n*, l, v) g(o, l) + I_a K_d     (light scattered toward the eye)
//! L  = Σ T S (1 − e^{−dτ}),   T = e^{−Σ dτ}
//! ```
//!
//! with the projection `g(o, w) = |o·w|` and face normal `n* = o` for plates (a plate seen or lit
//! edge-on intercepts nothing) and, for columns shaded as fibres, `g(o, w) = √(1 − (o·w)²)` and
//! `n*` the part of the half vector across the axis (Kajiya–Kay). So a flake flashes when its
//! plates face the sun at the mirror angle and dims when they turn edge-on. σ₀ makes one
//! straight crossing of a crystal an optical depth of [`TAU_CROSSING`]. `V_sun` is the
//! [`SunShadow`] at the flake's centre times the flake's own shade toward the sun
//! ([`self_shadow`]: its ice spread over its ball).
//!
//! **Drawing.** A flake whose disc is at least [`MARCH_RADIUS`] pixels and sharper than half
//! its size is marched per pixel at several moments across the shutter (motion blur) and
//! averaged; any other is splatted: its crystals summed (the same σ₀, S and g per crystal) into
//! an opaque area and a colour, spread over a disc of radius √(r² + c²) (r its own, c the
//! circle of confusion of a thin lens, `c = f_px A |1/z − 1/z_f| / 2`; by the tent filter when
//! that is under a pixel) swept along its motion, so its light is the same however it is
//! spread.
//! Flakes are composited back to front ("over") per tile of the image, each tile by one task
//! in a fixed order, so any thread count gives the same picture.

use glam::{Mat3, Vec3};
use rayon::prelude::*;
use snowscape_core::{Camera, CrystalForm, FallingFlake, rng};
use std::f32::consts::PI;

use crate::LinearImage;
use crate::aerial::Haze;
use crate::flake_texture::{FlakeSet, FlakeVolume, TAU_CROSSING, crossing_sigma, self_shadow};
use crate::scatter::FacetShading;
use crate::sky::Sky;
use crate::sun_shadow::SunShadow;

/// Specular weight of a crystal face: the reflectance of ice at moderate incidence
/// ([`crate::grain::F_ICE`], Fresnel with n = 1.31).
pub const FACE_K_S: f32 = crate::grain::F_ICE;
/// Phong exponent of a crystal face: a lobe about 4° wide (cos^n falls to 1/e at
/// √(2/n) rad), the sun's disc widened by faces that are not quite flat and by the tumbling
/// during the exposure; normalised, its peak is about n/8 times `FACE_K_S`, five times the
/// diffuse face: the flash of a plate turning through the mirror angle.
pub const FACE_N_S: f32 = 800.0;

/// Smallest disc radius, pixels, at which a flake is ray-marched rather than splatted.
pub const MARCH_RADIUS: f32 = 1.5;
/// Image tile edge, pixels (the unit of parallel work).
const TILE: usize = 32;
/// Nearest distance drawn, metres (a flake touching the lens is not drawn).
const NEAR: f32 = 0.05;

/// How the flakes are lit: the cover renderer's sun and sky terms and its flake shading.
#[derive(Clone, Copy, Debug)]
pub struct FlakeLight {
    /// Unit vector toward the sun.
    pub to_sun: Vec3,
    /// `I_0 c_sun`.
    pub sun: Vec3,
    /// `I_a c_sky`.
    pub ambient: Vec3,
    /// `K_d`.
    pub k_d: f32,
    /// The flake shading function.
    pub shading: FacetShading,
}

impl FlakeLight {
    /// The light of the `[render]` table `p` under a sun toward `to_sun` (the same terms as
    /// the cover's, see `render::terms`). The crystals' faces are the cover's facets with the
    /// cover's `K_d` and a mirror lobe of ice ([`FACE_K_S`], [`FACE_N_S`]): a crystal's face is
    /// flat, where the volume's iso-surfaces of noise are not.
    pub fn new(p: &crate::RenderParams, to_sun: Vec3) -> Self {
        let sky = Sky::clear(to_sun);
        FlakeLight {
            to_sun: sky.sun_dir,
            sun: p.i_0 * sky.sun,
            ambient: p.i_a * sky.ambient,
            k_d: p.k_d,
            shading: FacetShading {
                k_d: p.k_d,
                k_s: FACE_K_S,
                n_s: FACE_N_S,
            },
        }
    }
}

/// The camera's shutter and lens.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lens {
    /// Time the shutter is open, seconds (0: no motion blur).
    pub exposure_time: f32,
    /// Aperture diameter, metres (0: a pinhole).
    pub aperture: f32,
    /// Focus distance, metres.
    pub focus: f32,
}

/// A rendered backdrop: the scene without flakes, exposed, with its depth.
#[derive(Clone, Debug)]
pub struct Backdrop {
    /// The picture, exposed linear RGB.
    pub image: LinearImage,
    /// Per pixel, the distance to the nearest surface, metres (infinite: sky).
    pub depth: Vec<f32>,
}

/// One frame's flakes and how to draw them.
pub struct FlakeFrame<'a> {
    /// The camera (the backdrop's).
    pub camera: Camera,
    /// The flakes at the frame's time.
    pub flakes: &'a [FallingFlake],
    /// Their textures.
    pub set: &'a FlakeSet,
    /// Their light.
    pub light: FlakeLight,
    /// Shadows toward the sun, if any.
    pub shadow: Option<&'a SunShadow>,
    /// Shutter and lens.
    pub lens: Lens,
    /// Flakes farther than this are not drawn (the haze stands for them), metres.
    pub far: f32,
    /// The render's exposure.
    pub exposure: f32,
    /// The haze beyond `far`.
    pub haze: Haze,
    /// How a flake is turned at its age: [`tumble`] (tests turn flakes as they need).
    pub orient: fn(u64, f32, bool, CrystalForm) -> Mat3,
}

/// Figures of one frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct FlakeStats {
    /// Flakes handed in.
    pub flakes: usize,
    /// Flakes in view and drawn.
    pub drawn: usize,
    /// Of those, ray-marched.
    pub marched: usize,
}

/// How a flake tumbles: its frame (texture → world) `age` seconds after it appeared. Single
/// plates and dendrites fall broadside, their face turning slowly about the vertical and
/// rocking 15–30° at 0.8–2 Hz (the flutter of falling discs: Zhao, Zhang et al. and the
/// observations summarised by Kajikawa 1992); single columns fall with their axis level,
/// turning and rocking the same way; aggregates tumble freely at 1–4 rad/s about a fixed axis.
pub fn tumble(id: u64, age: f32, single: bool, form: CrystalForm) -> Mat3 {
    let h = |k: u64| rng::hash01(id, "flake-tumble", k) as f32;
    if single {
        let yaw = 2.0 * PI * h(0) + (h(1) - 0.5) * 2.0 * age;
        let amp = 0.26 + 0.26 * h(2);
        let rock = amp * (2.0 * PI * (0.8 + 1.2 * h(3)) * age + 2.0 * PI * h(4)).sin();
        // Texture z (the face normal) to world y for plates; level for columns.
        let base = match form {
            CrystalForm::Column => Mat3::IDENTITY,
            _ => Mat3::from_rotation_x(-0.5 * PI),
        };
        Mat3::from_rotation_y(yaw) * Mat3::from_rotation_x(rock) * base
    } else {
        let axis = {
            let z = 2.0 * h(5) - 1.0;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = 2.0 * PI * h(6);
            Vec3::new(r * phi.cos(), r * phi.sin(), z)
        };
        let start = Mat3::from_euler(
            glam::EulerRot::YXZ,
            2.0 * PI * h(7),
            (2.0 * h(8) - 1.0).acos(),
            2.0 * PI * h(9),
        );
        Mat3::from_axis_angle(axis, (1.0 + 3.0 * h(10)) * age + 2.0 * PI * h(11)) * start
    }
}

/// The projection `g(o, w)` and face normal of a texel oriented `o`.
#[inline]
fn project(form: CrystalForm, o: Vec3, w: Vec3) -> f32 {
    let c = o.dot(w);
    match form {
        CrystalForm::Column => (1.0 - c * c).max(0.0).sqrt(),
        _ => c.abs(),
    }
}

/// Light a texel oriented `o` scatters toward the eye, per unit of sun visibility and of
/// ambient (vectors in the texel's frame): `(sun part, ambient part)`, see the module notes.
#[inline]
fn source(form: CrystalForm, shading: &FacetShading, o: Vec3, l: Vec3, h: Vec3) -> f32 {
    let n = match form {
        CrystalForm::Column => (h - h.dot(o) * o).normalize_or_zero(),
        _ => o,
    };
    let spec = if h == Vec3::ZERO {
        0.0
    } else {
        shading.k_s * shading.spec_norm() * shading.lobe(n.dot(h).abs().min(1.0))
    };
    (shading.k_d + PI * spec) * project(form, o, l)
}

/// A flake too small or too blurred to march, as its crystals summed: its colour and its
/// opaque area in texture units² (the flake's radius is 1), for sun visibility `v_sun` and
/// the sun's, half and view vectors in the texture's frame.
fn splat_look(
    tex: &dyn FlakeVolume,
    light: &FlakeLight,
    v_sun: f32,
    l_loc: Vec3,
    h_loc: Vec3,
    v_loc: Vec3,
) -> (Vec3, f32) {
    let form = tex.form();
    let alpha = 1.0 - (-TAU_CROSSING).exp();
    // The flake's own shade toward the sun, averaged over its ball (the mean way out of a
    // unit ball along a fixed direction is 3/4).
    let v_sun = v_sun * (-0.75 * self_shadow(tex.crystals())).exp();
    let (mut area, mut colour) = (0.0f32, Vec3::ZERO);
    for c in tex.crystals() {
        let o = c.orientation;
        let a = c.area * project(form, o, v_loc) * alpha;
        let s = light.sun * (v_sun * source(form, &light.shading, o, l_loc, h_loc))
            + light.ambient * light.k_d;
        area += a;
        colour += a * s;
    }
    if area > 0.0 {
        (colour / area, area)
    } else {
        (Vec3::ZERO, 0.0)
    }
}

/// The haze that stands for the flakes beyond `start` (see [`crate::aerial`]): extinction
/// σ = n ⟨A⟩, `n` flakes per m³ of mean square diameter `mean_d2` (m²), ⟨A⟩ their opaque area
/// averaged over 64 tumbling orientations of every texture; its radiance the flakes' mean
/// colour in full sun, seen along `view` (unit, from the eye).
pub fn snowfall_haze(
    set: &FlakeSet,
    light: &FlakeLight,
    n: f32,
    mean_d2: f32,
    start: f32,
    view: Vec3,
) -> Haze {
    let (mut area, mut colour, mut count) = (0.0f32, Vec3::ZERO, 0usize);
    for tex in &set.textures {
        let single = tex.crystals().len() == 1;
        for k in 0..64u64 {
            let inv = tumble(k, 0.37 * k as f32, single, tex.form()).transpose();
            let (l, v) = (inv * light.to_sun, inv * -view);
            let (c, a) = splat_look(&**tex, light, 1.0, l, (l + v).normalize_or_zero(), v);
            area += a;
            colour += a * c;
            count += 1;
        }
    }
    let mean_area = area / count.max(1) as f32;
    let airlight = if area > 0.0 {
        colour / area
    } else {
        Vec3::ZERO
    };
    Haze::from_flakes(n, mean_area * 0.25 * mean_d2, start, airlight)
}

/// A flake ready to draw.
struct Prepared {
    id: u64,
    depth: f32,
    /// Screen position at the shutter's opening and closing, pixels.
    p0: (f32, f32),
    p1: (f32, f32),
    /// Disc radius (own and blurred), pixels.
    r_px: f32,
    r_eff: f32,
    march: bool,
    /// Splat with the tent filter (see [`FlakeFrame::prepare`]).
    tent: bool,
    bbox: (i64, i64, i64, i64),
    /// Splat: colour and opaque area (pixels²).
    colour: Vec3,
    area_px: f32,
    /// Splat: the normaliser of each point of the sweep.
    norms: Vec<f32>,
    /// March: world centre, velocity, radius (m), texture → world frame, the sun's and
    /// half vectors in the texture frame, sun visibility.
    center: Vec3,
    velocity: Vec3,
    radius: f32,
    frame: Mat3,
    l_loc: Vec3,
    h_loc: Vec3,
    v_sun: f32,
}

/// Projects world point `p`: pixel position and distance along the view axis.
#[inline]
fn to_screen(cam: &CameraBasis, p: Vec3) -> Option<((f32, f32), f32)> {
    let q = p - cam.eye;
    let z = q.dot(cam.forward);
    if z < NEAR {
        return None;
    }
    Some((
        (
            cam.cx + cam.f_px * q.dot(cam.right) / z,
            cam.cy - cam.f_px * q.dot(cam.up) / z,
        ),
        z,
    ))
}

/// The camera's frame, focal length in pixels and image centre.
struct CameraBasis {
    eye: Vec3,
    right: Vec3,
    up: Vec3,
    forward: Vec3,
    f_px: f32,
    cx: f32,
    cy: f32,
}

impl CameraBasis {
    fn new(c: &Camera) -> Self {
        let (right, up, forward) = c.frame();
        CameraBasis {
            eye: c.position,
            right,
            up,
            forward,
            f_px: 0.5 * c.height as f32 / (0.5 * c.fov.to_radians()).tan(),
            cx: 0.5 * c.width as f32,
            cy: 0.5 * c.height as f32,
        }
    }

    /// Unit direction of the ray through pixel position `(x, y)`.
    #[inline]
    fn dir(&self, x: f32, y: f32) -> Vec3 {
        (self.forward + ((x - self.cx) * self.right - (y - self.cy) * self.up) / self.f_px)
            .normalize()
    }
}

/// Kernel weight of a pixel centre at distance `d` from a splat point of radius `r`: a disc
/// with a one-pixel soft edge.
#[inline]
fn kernel(d: f32, r: f32) -> f32 {
    (r + 0.5 - d).clamp(0.0, 1.0)
}

/// Points along a splat's sweep.
#[inline]
fn sweep_points(p: &Prepared) -> usize {
    let len = ((p.p1.0 - p.p0.0).powi(2) + (p.p1.1 - p.p0.1).powi(2)).sqrt();
    ((len / (0.5 * p.r_eff).max(0.5)).ceil() as usize + 1).min(64)
}

#[inline]
fn sweep_at(p: &Prepared, m: usize, n: usize) -> (f32, f32) {
    let s = if n == 1 {
        0.5
    } else {
        m as f32 / (n - 1) as f32
    };
    (
        p.p0.0 + (p.p1.0 - p.p0.0) * s,
        p.p0.1 + (p.p1.1 - p.p0.1) * s,
    )
}

impl FlakeFrame<'_> {
    /// The frame's flakes drawn over `backdrop` (hazed by [`FlakeFrame::haze`]), exposed.
    pub fn composite(&self, backdrop: &Backdrop) -> (LinearImage, FlakeStats) {
        let (w, h) = (self.camera.width as usize, self.camera.height as usize);
        let cam = CameraBasis::new(&self.camera);
        let prepared: Vec<Prepared> = self
            .flakes
            .par_iter()
            .filter_map(|f| self.prepare(&cam, f))
            .collect();
        let mut order: Vec<u32> = (0..prepared.len() as u32).collect();
        // Back to front; ties by id, so the order is the flakes', not the threads'.
        order.sort_by(|&a, &b| {
            let (a, b) = (&prepared[a as usize], &prepared[b as usize]);
            b.depth.total_cmp(&a.depth).then(a.id.cmp(&b.id))
        });
        let (tx, ty) = (w.div_ceil(TILE), h.div_ceil(TILE));
        let mut bins: Vec<Vec<u32>> = vec![Vec::new(); tx * ty];
        for &i in &order {
            let (x0, y0, x1, y1) = prepared[i as usize].bbox;
            let (a0, a1) = (
                (x0.max(0) as usize) / TILE,
                ((x1.max(0) as usize) / TILE).min(tx - 1),
            );
            let (b0, b1) = (
                (y0.max(0) as usize) / TILE,
                ((y1.max(0) as usize) / TILE).min(ty - 1),
            );
            for b in b0..=b1 {
                for a in a0..=a1 {
                    bins[b * tx + a].push(i);
                }
            }
        }
        let tiles: Vec<Vec<Vec3>> = (0..tx * ty)
            .into_par_iter()
            .map(|t| self.tile(t % tx, t / tx, &bins[t], &prepared, backdrop, &cam))
            .collect();
        let mut rgb = vec![[0.0f32; 3]; w * h];
        for (t, px) in tiles.into_iter().enumerate() {
            let (x0, y0) = ((t % tx) * TILE, (t / tx) * TILE);
            let tw = (x0 + TILE).min(w) - x0;
            for (r, row) in px.chunks(tw).enumerate() {
                for (c, v) in row.iter().enumerate() {
                    rgb[(y0 + r) * w + x0 + c] = v.to_array();
                }
            }
        }
        let stats = FlakeStats {
            flakes: self.flakes.len(),
            drawn: prepared.len(),
            marched: prepared.iter().filter(|p| p.march).count(),
        };
        (
            LinearImage {
                width: self.camera.width,
                height: self.camera.height,
                rgb,
            },
            stats,
        )
    }

    /// Projection, size, blur, lighting and (for splats) colour of one flake; `None` when it
    /// is out of view or beyond `far`.
    fn prepare(&self, cam: &CameraBasis, f: &FallingFlake) -> Option<Prepared> {
        let depth = (f.position - cam.eye).length();
        if depth > self.far || !f.position.is_finite() {
            return None;
        }
        let half = 0.5 * self.lens.exposure_time;
        let (s0, _) = to_screen(cam, f.position - f.velocity * half)?;
        let (s1, _) = to_screen(cam, f.position + f.velocity * half)?;
        let (_, z) = to_screen(cam, f.position)?;
        let radius = 0.5 * f.diameter;
        let r_px = cam.f_px * radius / z;
        let lens = &self.lens;
        let coc = if lens.aperture > 0.0 {
            0.5 * cam.f_px * lens.aperture * (1.0 / z - 1.0 / lens.focus).abs()
        } else {
            0.0
        };
        let march = r_px >= MARCH_RADIUS && coc < 0.5 * r_px;
        // Splats no wider than a pixel are spread by the tent filter (a partition of unity
        // over the pixel centres: no normaliser needed), wider ones by a soft disc.
        let blur = (r_px * r_px + coc * coc).sqrt();
        let tent = !march && blur <= 1.0;
        let r_eff = if tent { 1.0 } else { blur.max(0.75) };
        let reach = if march {
            r_px + 1.0
        } else if tent {
            1.0
        } else {
            r_eff + 1.5
        };
        let bbox = (
            (s0.0.min(s1.0) - reach).floor() as i64,
            (s0.1.min(s1.1) - reach).floor() as i64,
            (s0.0.max(s1.0) + reach).ceil() as i64,
            (s0.1.max(s1.1) + reach).ceil() as i64,
        );
        let (w, h) = (self.camera.width as i64, self.camera.height as i64);
        if bbox.2 < 0 || bbox.3 < 0 || bbox.0 >= w || bbox.1 >= h {
            return None;
        }
        let tex = self.set.of(f.id);
        let form = tex.form();
        let single = tex.crystals().len() == 1;
        let frame = (self.orient)(f.id, f.age, single, form);
        let inv = frame.transpose();
        let v = (cam.eye - f.position).normalize();
        let l = self.light.to_sun;
        let (l_loc, v_loc) = (inv * l, inv * v);
        let h_loc = (l_loc + v_loc).normalize_or_zero();
        let v_sun = self.shadow.map_or(1.0, |s| s.light(f.position));
        let mut p = Prepared {
            id: f.id,
            depth,
            p0: s0,
            p1: s1,
            r_px,
            r_eff,
            march,
            tent,
            bbox,
            colour: Vec3::ZERO,
            area_px: 0.0,
            norms: Vec::new(),
            center: f.position,
            velocity: f.velocity,
            radius,
            frame,
            l_loc,
            h_loc,
            v_sun,
        };
        if !march {
            let (colour, area) = splat_look(tex, &self.light, v_sun, l_loc, h_loc, v_loc);
            p.colour = colour;
            p.area_px = (area * r_px * r_px).min(0.95 * PI * r_px * r_px);
            let n = sweep_points(&p);
            if tent {
                p.norms = vec![1.0 / n as f32; n];
                return Some(p);
            }
            p.norms = (0..n)
                .map(|m| {
                    let c = sweep_at(&p, m, n);
                    let r = p.r_eff;
                    let mut sum = 0.0;
                    let (xa, xb) = (
                        (c.0 - r - 1.0).floor() as i64,
                        (c.0 + r + 1.0).ceil() as i64,
                    );
                    let (ya, yb) = (
                        (c.1 - r - 1.0).floor() as i64,
                        (c.1 + r + 1.0).ceil() as i64,
                    );
                    for y in ya..=yb {
                        for x in xa..=xb {
                            let d = ((x as f32 + 0.5 - c.0).powi(2)
                                + (y as f32 + 0.5 - c.1).powi(2))
                            .sqrt();
                            sum += kernel(d, r);
                        }
                    }
                    if sum > 0.0 {
                        1.0 / (sum * n as f32)
                    } else {
                        0.0
                    }
                })
                .collect();
        }
        Some(p)
    }

    /// Composites the flakes `list` (back to front) over tile `(tx, ty)` of the backdrop.
    fn tile(
        &self,
        tx: usize,
        ty: usize,
        list: &[u32],
        prepared: &[Prepared],
        backdrop: &Backdrop,
        cam: &CameraBasis,
    ) -> Vec<Vec3> {
        let (w, h) = (self.camera.width as usize, self.camera.height as usize);
        let (x0, y0) = (tx * TILE, ty * TILE);
        let (x1, y1) = ((x0 + TILE).min(w), (y0 + TILE).min(h));
        let tw = x1 - x0;
        let mut px: Vec<Vec3> = Vec::with_capacity(tw * (y1 - y0));
        for y in y0..y1 {
            for x in x0..x1 {
                let i = y * w + x;
                px.push(self.haze.apply(
                    Vec3::from_array(backdrop.image.rgb[i]),
                    backdrop.depth[i],
                    self.exposure,
                ));
            }
        }
        for &fi in list {
            let p = &prepared[fi as usize];
            let (bx0, by0) = (
                p.bbox.0.max(x0 as i64) as usize,
                p.bbox.1.max(y0 as i64) as usize,
            );
            let (bx1, by1) = (
                (p.bbox.2 + 1).min(x1 as i64).max(0) as usize,
                (p.bbox.3 + 1).min(y1 as i64).max(0) as usize,
            );
            for y in by0..by1 {
                for x in bx0..bx1 {
                    if backdrop.depth[y * w + x] < p.depth - p.radius {
                        continue;
                    }
                    let (c, a) = if p.march {
                        self.march(p, x, y, cam)
                    } else {
                        self.splat(p, x, y)
                    };
                    if a > 0.0 {
                        let at = (y - y0) * tw + (x - x0);
                        px[at] = px[at] * (1.0 - a) + c * self.exposure;
                    }
                }
            }
        }
        px
    }

    /// A splat's premultiplied colour and opacity at pixel `(x, y)`.
    fn splat(&self, p: &Prepared, x: usize, y: usize) -> (Vec3, f32) {
        let n = p.norms.len();
        let (cx, cy) = (x as f32 + 0.5, y as f32 + 0.5);
        let mut wsum = 0.0;
        if p.tent {
            for (m, norm) in p.norms.iter().enumerate() {
                let c = sweep_at(p, m, n);
                let (dx, dy) = ((cx - c.0).abs(), (cy - c.1).abs());
                if dx < 1.0 && dy < 1.0 {
                    wsum += (1.0 - dx) * (1.0 - dy) * norm;
                }
            }
        } else {
            for (m, norm) in p.norms.iter().enumerate() {
                let c = sweep_at(p, m, n);
                let d = ((cx - c.0).powi(2) + (cy - c.1).powi(2)).sqrt();
                wsum += kernel(d, p.r_eff) * norm;
            }
        }
        let a = (p.area_px * wsum).min(0.98);
        (p.colour * a, a)
    }

    /// A marched flake's premultiplied colour and opacity at pixel `(x, y)`, averaged over
    /// moments across the shutter.
    fn march(&self, p: &Prepared, x: usize, y: usize, cam: &CameraBasis) -> (Vec3, f32) {
        let tex = self.set.of(p.id);
        let form = tex.form();
        let light = &self.light;
        let sigma0 = crossing_sigma(tex.crystals());
        let kappa = self_shadow(tex.crystals());
        let len = ((p.p1.0 - p.p0.0).powi(2) + (p.p1.1 - p.p0.1).powi(2)).sqrt();
        let n_t = ((len / (0.5 * p.r_px)).ceil() as usize).clamp(1, 12);
        let d = cam.dir(x as f32 + 0.5, y as f32 + 0.5);
        let inv = p.frame.transpose();
        let d_loc = inv * d / p.radius;
        let v_loc = -(inv * d);
        let ambient = light.ambient * light.k_d;
        let jitter = rng::hash01(p.id, "flake-shutter", (y as u64) << 32 | x as u64) as f32;
        let (mut colour, mut opacity) = (Vec3::ZERO, 0.0f32);
        for s in 0..n_t {
            let t = ((s as f32 + jitter) / n_t as f32 - 0.5) * self.lens.exposure_time;
            let c = p.center + p.velocity * t;
            // The ray against the flake's ball.
            let oc = c - cam.eye;
            let b = oc.dot(d);
            let dist2 = oc.length_squared() - b * b;
            let r2 = p.radius * p.radius;
            if dist2 >= r2 || b <= 0.0 {
                continue;
            }
            let half = (r2 - dist2).sqrt();
            let (t0, t1) = (b - half, b + half);
            // Texture coordinates along the ray: a + d_loc t.
            let a = inv * (cam.eye - c) / p.radius;
            let chord = (t1 - t0) / p.radius;
            let steps =
                ((chord * 0.5 * crate::flake_texture::TEXELS as f32).ceil() as usize).clamp(4, 48);
            let ds = chord / steps as f32;
            let (mut trans, mut l) = (1.0f32, Vec3::ZERO);
            for k in 0..steps {
                let tt = t0 + (k as f32 + 0.5) * (t1 - t0) / steps as f32;
                let q = a + d_loc * tt;
                let Some((rho, o)) = tex.sample(q) else {
                    continue;
                };
                let dtau = sigma0 * rho * project(form, o, v_loc) * ds;
                if dtau <= 0.0 {
                    continue;
                }
                // The sun through the flake's own ice: the way out of its ball toward l.
                let ql = q.dot(p.l_loc);
                let out = -ql + (ql * ql - q.length_squared() + 1.0).max(0.0).sqrt();
                let s_sun = p.v_sun
                    * (-kappa * out).exp()
                    * source(form, &light.shading, o, p.l_loc, p.h_loc);
                let absorbed = 1.0 - (-dtau).exp();
                l += trans * absorbed * (light.sun * s_sun + ambient);
                trans *= 1.0 - absorbed;
                if trans < 0.01 {
                    break;
                }
            }
            colour += l;
            opacity += 1.0 - trans;
        }
        (colour / n_t as f32, opacity / n_t as f32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use snowscape_core::FlakeForm;

    fn camera(size: u32) -> Camera {
        Camera {
            position: Vec3::ZERO,
            look_at: Vec3::new(0.0, 0.0, -1.0),
            up: Vec3::Y,
            fov: 20.0,
            width: size,
            height: size,
        }
    }

    fn backdrop(size: u32, depth: impl Fn(usize, usize) -> f32) -> Backdrop {
        let n = (size * size) as usize;
        Backdrop {
            image: LinearImage {
                width: size,
                height: size,
                rgb: vec![[0.1, 0.12, 0.15]; n],
            },
            depth: (0..n)
                .map(|i| depth(i % size as usize, i / size as usize))
                .collect(),
        }
    }

    fn light(to_sun: Vec3) -> FlakeLight {
        FlakeLight::new(&crate::RenderParams::default(), to_sun)
    }

    fn frame<'a>(
        cam: Camera,
        flakes: &'a [FallingFlake],
        set: &'a FlakeSet,
        l: FlakeLight,
        orient: fn(u64, f32, bool, CrystalForm) -> Mat3,
    ) -> FlakeFrame<'a> {
        FlakeFrame {
            camera: cam,
            flakes,
            set,
            light: l,
            shadow: None,
            lens: Lens {
                exposure_time: 0.0,
                aperture: 0.0,
                focus: 1.0,
            },
            far: 100.0,
            exposure: 1.0,
            haze: Haze::CLEAR,
            orient,
        }
    }

    /// Light the flake adds to the picture: Σ over pixels of (picture − backdrop).
    fn added(img: &LinearImage, bd: &Backdrop) -> f32 {
        img.rgb
            .iter()
            .zip(&bd.image.rgb)
            .map(|(a, b)| crate::sky::luminance(Vec3::from_array(*a) - Vec3::from_array(*b)))
            .sum()
    }

    fn plate() -> FlakeForm {
        FlakeForm {
            crystal: CrystalForm::Plate,
            crystal_diameter: 2e-3,
            aggregation: 0.0,
        }
    }

    #[test]
    fn a_plate_facing_the_sun_flashes_and_edge_on_it_dims() {
        // One single plate 1 m in front of the camera, the sun behind the camera: its face
        // toward the camera is at the mirror angle.
        let set = FlakeSet::new(&plate(), 1, true);
        let cam = camera(128);
        let bd = backdrop(128, |_, _| f32::INFINITY);
        let flake = [FallingFlake {
            id: 3,
            position: Vec3::new(0.0, 0.0, -1.0),
            velocity: Vec3::ZERO,
            diameter: 0.04,
            age: 0.0,
        }];
        // The sun 45° high behind the camera; the mirror normal is the half vector h, at
        // θ = 22.5° above the view axis.
        let l = light(Vec3::new(0.0, 1.0, 1.0).normalize());
        let look = |orient: fn(u64, f32, bool, CrystalForm) -> Mat3| {
            let f = frame(cam, &flake, &set, l, orient);
            let (img, stats) = f.composite(&bd);
            assert_eq!(stats.marched, 1);
            added(&img, &bd)
        };
        const THETA: f32 = PI / 8.0;
        let facing = look(|_, _, _, _| Mat3::from_rotation_x(-THETA));
        let tilted = look(|_, _, _, _| Mat3::from_rotation_x(-THETA - PI / 4.0));
        let edge_on = look(|_, _, _, _| Mat3::from_rotation_y(PI / 2.0));
        eprintln!("plate facing the sun {facing:.3}, turned 45° {tilted:.3}, edge-on {edge_on:.4}");
        // Facing: the diffuse face and the mirror flash; turned 45° away: less face toward
        // the eye and the sun, no flash; edge-on: only the rim and the ridges.
        // Measured: facing 4.7 times the 45° plate, which is about 2000 times the edge-on one.
        assert!(facing > 4.0 * tilted, "facing {facing} vs 45° {tilted}");
        assert!(
            tilted > 500.0 * edge_on,
            "45° {tilted} vs edge-on {edge_on}"
        );
    }

    #[test]
    fn a_small_flake_adds_the_same_light_sharp_streaked_or_blurred() {
        // A 3 mm aggregate 2.5 m away (under a pixel wide), sharp and still; streaked by a
        // fall of 2 m/s over 1/24 s; blurred into a disc by a 2 cm aperture focused at 10 m.
        let form = FlakeForm {
            crystal: CrystalForm::Dendrite,
            crystal_diameter: 1e-3,
            aggregation: 2.0,
        };
        let set = FlakeSet::new(&form, 4, true);
        let cam = camera(96);
        let bd = backdrop(96, |_, _| f32::INFINITY);
        let l = light(Vec3::new(0.3, 0.8, 0.5).normalize());
        let flake = [FallingFlake {
            id: 8,
            position: Vec3::new(0.05, 0.1, -2.5),
            velocity: Vec3::new(0.3, -2.0, 0.0),
            diameter: 0.003,
            age: 1.0,
        }];
        let look = |exposure_time: f32, aperture: f32| {
            let mut f = frame(cam, &flake, &set, l, tumble);
            f.lens = Lens {
                exposure_time,
                aperture,
                focus: 10.0,
            };
            let (img, stats) = f.composite(&bd);
            assert_eq!((stats.drawn, stats.marched), (1, 0));
            added(&img, &bd)
        };
        let sharp = look(0.0, 0.0);
        let streaked = look(1.0 / 24.0, 0.0);
        let blurred = look(0.0, 0.02);
        assert!(sharp > 0.0);
        for (what, v) in [("streaked", streaked), ("blurred", blurred)] {
            assert!(
                (v - sharp).abs() < 0.02 * sharp,
                "{what} {v} vs sharp {sharp}"
            );
        }
    }

    #[test]
    fn compact_orientation_data_loses_little() {
        // A few large aggregates in view, marched, drawn with both forms of the same shapes.
        let form = FlakeForm {
            crystal: CrystalForm::Dendrite,
            crystal_diameter: 3e-3,
            aggregation: 6.0,
        };
        let full = FlakeSet::new(&form, 5, false);
        let compact = FlakeSet::new(&form, 5, true);
        assert!(full.bytes() >= 4 * compact.bytes());
        let cam = camera(160);
        let bd = backdrop(160, |_, _| f32::INFINITY);
        let flakes: Vec<FallingFlake> = (0..12)
            .map(|i| FallingFlake {
                id: i,
                position: Vec3::new(
                    -0.12 + 0.08 * (i % 4) as f32,
                    -0.08 + 0.08 * (i / 4) as f32,
                    -1.2,
                ),
                velocity: Vec3::ZERO,
                diameter: 0.05,
                age: 0.3 * i as f32,
            })
            .collect();
        let l = light(Vec3::new(0.3, 0.8, 0.5).normalize());
        let (a, sa) = frame(cam, &flakes, &full, l, tumble).composite(&bd);
        let (b, sb) = frame(cam, &flakes, &compact, l, tumble).composite(&bd);
        assert_eq!(sa.marched, 12);
        assert_eq!(sb.marched, 12);
        // Per-pixel error over the pixels a flake covers, relative to the flakes' mean.
        let y = |c: &[f32; 3], d: &[f32; 3]| {
            crate::sky::luminance(Vec3::from_array(*c) - Vec3::from_array(*d))
        };
        let bg = bd.image.rgb[0];
        let mut errs = Vec::new();
        let mut mean = 0.0;
        for (pa, pb) in a.rgb.iter().zip(&b.rgb) {
            let la = y(pa, &bg);
            if la > 1e-3 {
                errs.push((la - y(pb, &bg)).abs());
                mean += la;
            }
        }
        mean /= errs.len() as f32;
        errs.sort_by(f32::total_cmp);
        let mean_err = errs.iter().sum::<f32>() / errs.len() as f32 / mean;
        let p99 = errs[errs.len() * 99 / 100] / mean;
        assert!(errs.len() > 500, "{} pixels", errs.len());
        // The same on screen: 8-bit codes after the tone curve.
        let a8 = crate::to_srgb8(&a);
        let b8 = crate::to_srgb8(&b);
        let mut codes: Vec<u8> = a8
            .chunks(3)
            .zip(b8.chunks(3))
            .zip(&a.rgb)
            .filter(|(_, p)| y(p, &bg) > 1e-3)
            .map(|((p, q), _)| (0..3).map(|c| p[c].abs_diff(q[c])).max().unwrap())
            .collect();
        codes.sort();
        let mean_codes = codes.iter().map(|&c| c as f32).sum::<f32>() / codes.len() as f32;
        eprintln!(
            "compact vs full over {} pixels: mean error {mean_err:.4}, 99th percentile {p99:.4} of the mean; {mean_codes:.2} codes of 255 mean, {} at the 99th percentile, {} at most",
            errs.len(),
            codes[codes.len() * 99 / 100],
            codes[codes.len() - 1]
        );
        // Measured (compact vs full, 12 dendrite aggregates, 1 122 pixels): 2.7 codes mean,
        // 16 at the 99th percentile, 77 at most (a ridge's flash the compact plate does not
        // make); in linear light 8.2 % of the flakes' mean. Bounds: on screen a mean under
        // 3.5 codes and 99 % of pixels within 20; in linear light a mean under 10 %.
        assert!(mean_codes < 3.5, "mean {mean_codes} codes");
        assert!(codes[codes.len() * 99 / 100] <= 20, "99th percentile");
        assert!(mean_err < 0.10, "mean error {mean_err}");
        assert!(
            p99 < 0.6,
            "99th percentile {p99} of the flakes' mean in linear light"
        );
    }

    #[test]
    fn flakes_hide_behind_nearer_surfaces_and_threads_do_not_matter() {
        // The left half of the picture is a wall 2 m away; flakes at 3 m must not show on it,
        // flakes at 1 m must.
        let form = FlakeForm {
            crystal: CrystalForm::Plate,
            crystal_diameter: 1e-3,
            aggregation: 8.0,
        };
        let set = FlakeSet::new(&form, 2, true);
        let size = 96u32;
        let cam = camera(size);
        let bd = backdrop(size, |x, _| if x < 48 { 2.0 } else { f32::INFINITY });
        let mut flakes = Vec::new();
        for i in 0..400u64 {
            let u = rng::hash01(9, "t", 2 * i) as f32 - 0.5;
            let v = rng::hash01(9, "t", 2 * i + 1) as f32 - 0.5;
            let z = if i % 2 == 0 { 3.0 } else { 1.0 };
            flakes.push(FallingFlake {
                id: i,
                position: Vec3::new(u * 0.35 * z, v * 0.35 * z, -z),
                velocity: Vec3::new(0.2, -1.0, 0.0),
                diameter: 0.01,
                age: i as f32 * 0.01,
            });
        }
        let l = light(Vec3::new(0.0, 1.0, 1.0).normalize());
        let mut f = frame(cam, &flakes, &set, l, tumble);
        f.lens.exposure_time = 1.0 / 48.0;
        let far: Vec<FallingFlake> = flakes
            .iter()
            .copied()
            .filter(|f| f.position.z < -2.0)
            .collect();
        let only_far = FlakeFrame {
            flakes: &far,
            ..frame(cam, &far, &set, l, tumble)
        };
        let (img, _) = only_far.composite(&bd);
        let w = size as usize;
        let mut right = 0.0;
        for (i, (a, b)) in img.rgb.iter().zip(&bd.image.rgb).enumerate() {
            let d = crate::sky::luminance(Vec3::from_array(*a) - Vec3::from_array(*b));
            if i % w < 48 {
                assert_eq!(a, b, "a far flake drew on the wall at pixel {i}");
            } else {
                right += d;
            }
        }
        assert!(
            right > 0.1,
            "the far flakes show where nothing hides them: {right}"
        );
        let (all, _) = f.composite(&bd);
        let left: f32 = all
            .rgb
            .iter()
            .zip(&bd.image.rgb)
            .enumerate()
            .filter(|(i, _)| i % w < 48)
            .map(|(_, (a, b))| crate::sky::luminance(Vec3::from_array(*a) - Vec3::from_array(*b)))
            .sum();
        assert!(left > 0.1, "near flakes draw over the wall: {left}");
        // Any thread count, the same picture.
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let (single, _) = one.install(|| f.composite(&bd));
        let bits = |i: &LinearImage| -> Vec<u32> {
            i.rgb.iter().flat_map(|p| p.map(f32::to_bits)).collect()
        };
        assert_eq!(bits(&single), bits(&all));
    }
}
