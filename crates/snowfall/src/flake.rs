//! One snowflake's motion: m dv/dt = m g + D (u − v) + F_random, stepped with implicit drag.
//!
//! Linear drag D = m / τ with τ = v_T / g gives exactly the terminal speed v_T in still air
//! (literature.md §1.3). The random force per unit mass is flutter a(t), an Ornstein–Uhlenbeck
//! process (variance σ², correlation time τ_f). Dividing by m and treating the drag
//! implicitly (backward Euler in v) gives the update
//!
//! ```text
//! a'  = ρ a + σ √(1 − ρ²) ξ,   ρ = exp(−Δt / τ_f)          (exact OU transition)
//! ā   = (1/Δt) ∫ a dt over the step, drawn jointly with a'   (exact, see `ou_mean`)
//! v'  = (v + Δt (g + u / τ + ā)) / (1 + Δt / τ)
//! x'  = x + Δt v'
//! ```
//!
//! which is unconditionally stable: for any Δt the velocity relaxes towards u + g τ + ā τ
//! without overshoot, so a flake in still air settles at v_T and one in a uniform wind drifts
//! at the wind's speed, whatever the step. Both the OU transition and the step's mean flutter
//! are drawn from their exact joint distribution, so the flutter's displacement has the same
//! statistics at steps longer than τ_f as at short ones (a test checks this), and open-air
//! steps may be long.

use crate::habit::{FlakeType, G};
use glam::Vec3;

/// Position, velocity and flutter acceleration of one flake.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Flake {
    /// Position, metres.
    pub x: Vec3,
    /// Velocity, m/s.
    pub v: Vec3,
    /// Current random (flutter) acceleration, m/s².
    pub a: Vec3,
}

impl Flake {
    /// A flake at `x` moving with the air `u` at its terminal speed, flutter `a`.
    pub fn at_rest_in(x: Vec3, u: Vec3, ft: &FlakeType, a: Vec3) -> Flake {
        Flake {
            x,
            v: u + Vec3::new(0.0, -ft.terminal_speed, 0.0) + a * ft.tau,
            a,
        }
    }

    /// Advances by `dt` in air velocity `u`; `xi` and `eta` are two triples of independent
    /// standard normal numbers (the flutter's new value and its mean over the step).
    #[inline]
    pub fn step(&mut self, u: Vec3, ft: &FlakeType, dt: f32, xi: Vec3, eta: Vec3) {
        self.step_with(u, ft, dt, OuStep::new(dt, ft.flutter_tau), xi, eta);
    }

    /// [`Flake::step`] with the flutter coefficients of this `dt` computed beforehand.
    #[inline]
    pub fn step_with(&mut self, u: Vec3, ft: &FlakeType, dt: f32, ou: OuStep, xi: Vec3, eta: Vec3) {
        // Flutter: exact OU transition a → a' and the exact step mean ā given both.
        let OuStep {
            rho,
            k_xi,
            k_mean,
            k_eta,
        } = ou;
        let a_mean = k_mean * self.a + ft.flutter_sigma * (k_xi * xi + k_eta * eta);
        self.a = rho * self.a + ft.flutter_sigma * (1.0 - rho * rho).max(0.0).sqrt() * xi;
        // Velocity: gravity and air drag, the drag implicit.
        let g = Vec3::new(0.0, -G, 0.0);
        let inv_tau = 1.0 / ft.tau;
        self.v = (self.v + dt * (g + u * inv_tau + a_mean)) / (1.0 + dt * inv_tau);
        self.x += dt * self.v;
    }
}

/// Coefficients of one exact OU step of length dt (correlation time τ_f, unit variance):
/// ρ = e^(−x) with x = dt/τ_f, and the step mean ā = k_mean a + σ (k_ξ ξ + k_η η) where ξ
/// drives a' = ρ a + σ √(1 − ρ²) ξ. From the joint Gaussian of (a', I = ∫a):
/// E[I | a] = a τ_f (1 − ρ), Var I = τ_f² (2x − 3 + 4ρ − ρ²), Cov(a', I) = τ_f (1 − ρ)²
/// (Gillespie 1996, Am. J. Phys. 64, 225); ā is I/dt conditioned on a'.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OuStep {
    /// e^(−dt/τ_f).
    pub rho: f32,
    /// Weight of ξ (the noise of a') in ā.
    pub k_xi: f32,
    /// Weight of the old a in ā.
    pub k_mean: f32,
    /// Weight of the independent η in ā.
    pub k_eta: f32,
}

impl OuStep {
    /// The coefficients for a step `dt` with correlation time `tau_f`.
    pub fn new(dt: f32, tau_f: f32) -> OuStep {
        let (rho, k_xi, k_mean, k_eta) = ou_coefficients(dt, tau_f);
        OuStep {
            rho,
            k_xi,
            k_mean,
            k_eta,
        }
    }
}

/// Steps per octave in [`OuTable`].
const OU_PER_OCTAVE: usize = 8;
/// Octaves below the longest step that [`OuTable`] covers.
const OU_OCTAVES: usize = 12;

/// [`OuStep`]s tabulated for steps dt_max · 2^(−i/8), so a flight picks its step from the
/// table instead of evaluating exponentials each time (a step is at most 9 % shorter than
/// asked for).
#[derive(Clone, Debug)]
pub struct OuTable {
    dt: Vec<f32>,
    ou: Vec<OuStep>,
    tau_f: f32,
}

impl OuTable {
    /// The table for steps up to `dt_max` and correlation time `tau_f`.
    pub fn new(dt_max: f32, tau_f: f32) -> OuTable {
        let dt: Vec<f32> = (0..OU_PER_OCTAVE * OU_OCTAVES)
            .map(|i| dt_max * (-(i as f32) / OU_PER_OCTAVE as f32).exp2())
            .collect();
        let ou = dt.iter().map(|&d| OuStep::new(d, tau_f)).collect();
        OuTable { dt, ou, tau_f }
    }

    /// The longest tabulated step no longer than `dt` (or `dt` itself below the table) and
    /// its coefficients.
    #[inline]
    pub fn at_most(&self, dt: f32) -> (f32, OuStep) {
        let dt_max = self.dt[0];
        if dt >= dt_max {
            return (dt_max, self.ou[0]);
        }
        let i = ((dt_max / dt).log2() * OU_PER_OCTAVE as f32).ceil() as usize;
        match (self.dt.get(i), self.ou.get(i)) {
            (Some(&d), Some(&ou)) if d <= dt => (d, ou),
            (Some(_), Some(_)) if i + 1 < self.dt.len() => (self.dt[i + 1], self.ou[i + 1]),
            _ => (dt, OuStep::new(dt, self.tau_f)),
        }
    }
}

/// [`OuStep`]'s coefficients as (ρ, k_ξ, k_mean, k_η). Var I = 2x − 3 + 4ρ − ρ² vanishes
/// like 2x³/3 and would cancel away in f32, so below x = 0.5 it is summed from its series.
#[inline]
fn ou_coefficients(dt: f32, tau_f: f32) -> (f32, f32, f32, f32) {
    if dt <= 0.0 || tau_f <= 0.0 {
        return (1.0, 0.0, 1.0, 0.0);
    }
    let x = dt / tau_f;
    let one_m = -(-x).exp_m1(); // 1 − ρ, accurate for small x
    let rho = 1.0 - one_m;
    let var_a1 = one_m * (1.0 + rho);
    // 2x − 3 + 4e^(−x) − e^(−2x) = Σ_{n≥3} (−1)^n (4 − 2^n) xⁿ / n!.
    let q = if x < 0.5 {
        let mut term = x * x * x / 6.0; // xⁿ / n! at n = 3
        let mut sum = 0.0f32;
        let mut p2 = 8.0f32;
        for n in 3..14 {
            let sign = if n % 2 == 0 { 1.0 } else { -1.0 };
            sum += sign * (4.0 - p2) * term;
            term *= x / (n + 1) as f32;
            p2 *= 2.0;
        }
        sum
    } else {
        2.0 * x - 3.0 + 4.0 * rho - rho * rho
    };
    let cov = one_m * one_m; // Cov(a', I) / τ_f
    let k_xi = cov / var_a1.sqrt() / x;
    let cond = (q - cov * cov / var_a1).max(0.0);
    let k_eta = cond.sqrt() / x;
    (rho, k_xi, one_m / x, k_eta)
}

/// Three approximately standard normal numbers from one 64-bit random word: each is the
/// centred, rescaled sum of four 16-bit uniforms (Irwin–Hall, n = 4), taken from rotations of
/// two words so the three share no bits pattern-for-pattern.
#[inline]
pub fn normals3(w0: u64, w1: u64) -> Vec3 {
    #[inline]
    fn irwin_hall(w: u64) -> f32 {
        let s = (w & 0xffff) + ((w >> 16) & 0xffff) + ((w >> 32) & 0xffff) + (w >> 48);
        // Sum of 4 uniforms on [0, 1): mean 2, variance 1/3.
        (s as f32 * (1.0 / 65536.0) - 2.0) * 1.732_050_8
    }
    Vec3::new(
        irwin_hall(w0),
        irwin_hall(w1),
        irwin_hall(w0.rotate_left(24) ^ w1.rotate_left(40)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    fn still(ft: &FlakeType) -> FlakeType {
        FlakeType {
            flutter_sigma: 0.0,
            ..*ft
        }
    }

    #[test]
    fn reaches_terminal_speed_in_still_air_at_any_step() {
        for t_cloud in [-1.0, -8.0, -14.0, -25.0] {
            let ft = still(&FlakeType::from_cloud(t_cloud, 1.0));
            for dt in [0.005, 0.05, 0.5] {
                let mut f = Flake {
                    x: Vec3::ZERO,
                    v: Vec3::ZERO,
                    a: Vec3::ZERO,
                };
                for _ in 0..((3.0 / dt) as usize) {
                    f.step(Vec3::ZERO, &ft, dt, Vec3::ZERO, Vec3::ZERO);
                }
                let err = (f.v.length() - ft.terminal_speed).abs() / ft.terminal_speed;
                assert!(
                    err < 0.02,
                    "T {t_cloud} dt {dt}: {} vs {}",
                    f.v.length(),
                    ft.terminal_speed
                );
                assert!(f.v.x.abs() < 1e-6 && f.v.z.abs() < 1e-6);
            }
        }
    }

    #[test]
    fn drifts_at_the_wind_speed_in_uniform_wind() {
        let ft = still(&FlakeType::from_cloud(-5.0, 1.0));
        let u = Vec3::new(2.0, 0.0, -0.5);
        let mut f = Flake {
            x: Vec3::ZERO,
            v: Vec3::ZERO,
            a: Vec3::ZERO,
        };
        for _ in 0..200 {
            f.step(u, &ft, 0.02, Vec3::ZERO, Vec3::ZERO);
        }
        assert!((f.v.x - u.x).abs() < 0.01 * u.x.abs() && (f.v.z - u.z).abs() < 0.01);
        assert!((f.v.y + ft.terminal_speed).abs() < 0.01 * ft.terminal_speed);
    }

    #[test]
    fn flutter_speed_is_about_the_flutter_ratio_times_v_t() {
        let ft = FlakeType::from_cloud(-14.0, 1.0);
        let mut rng = snowscape_core::rng::stream(1, "test", 0);
        let mut f = Flake::at_rest_in(Vec3::ZERO, Vec3::ZERO, &ft, Vec3::ZERO);
        let (mut s2, mut n) = (0.0f64, 0);
        for i in 0..40000 {
            f.step(
                Vec3::ZERO,
                &ft,
                0.02,
                normals3(rng.random(), rng.random()),
                normals3(rng.random(), rng.random()),
            );
            if i > 1000 {
                s2 += (f.v.x as f64).powi(2);
                n += 1;
            }
        }
        let rms = (s2 / n as f64).sqrt() as f32;
        // OU through a first-order lag: rms = σ τ √(τ_f / (τ_f + τ)).
        let expect =
            ft.flutter_sigma * ft.tau * (ft.flutter_tau / (ft.flutter_tau + ft.tau)).sqrt();
        assert!((rms - expect).abs() < 0.15 * expect, "{rms} vs {expect}");
    }

    #[test]
    fn flutter_drift_has_the_same_spread_at_long_and_short_steps() {
        // Flakes in still air for T = 6 s: the sideways spread from flutter is
        // Var x ≈ 2 σ² τ² τ_f T (OU integrated, through the drag lag), for any step.
        let ft = FlakeType::from_cloud(-14.0, 1.0);
        let t_end = 6.0f32;
        let spread = |dt: f32| {
            let mut rng = snowscape_core::rng::stream(7, "test", (dt * 1000.0) as u64);
            let n = 4000;
            let mut s2 = 0.0f64;
            for _ in 0..n {
                let a0 = ft.flutter_sigma * normals3(rng.random(), rng.random());
                let mut f = Flake::at_rest_in(Vec3::ZERO, Vec3::ZERO, &ft, a0);
                for _ in 0..(t_end / dt).round() as usize {
                    f.step(
                        Vec3::ZERO,
                        &ft,
                        dt,
                        normals3(rng.random(), rng.random()),
                        normals3(rng.random(), rng.random()),
                    );
                }
                s2 += (f.x.x as f64).powi(2);
            }
            s2 / n as f64
        };
        let expect = 2.0
            * (ft.flutter_sigma * ft.tau) as f64
            * (ft.flutter_sigma * ft.tau) as f64
            * ft.flutter_tau as f64
            * t_end as f64;
        for dt in [0.01f32, 0.3, 0.6, 1.2] {
            let v = spread(dt);
            assert!(
                (v / expect - 1.0).abs() < 0.12,
                "dt {dt}: Var x {v:.3e} vs {expect:.3e}"
            );
        }
    }

    #[test]
    fn ou_coefficients_match_their_limits() {
        // Short step (x = dt/τ_f → 0): the path is a Brownian bridge between a and a', so
        // ā = (a + a')/2 plus bridge noise: k_ξ → √(x/2), k_η → √(x/6).
        // Long step: ā → 0 mean, Var ā → 2 τ_f / dt.
        let x = 1e-4f32 / 0.3;
        let (rho, k_xi, k_mean, k_eta) = ou_coefficients(1e-4, 0.3);
        assert!((rho - 1.0).abs() < 1e-3 && (k_mean - 1.0).abs() < 1e-3);
        assert!((k_xi / (x / 2.0).sqrt() - 1.0).abs() < 0.02, "{k_xi}");
        assert!((k_eta / (x / 6.0).sqrt() - 1.0).abs() < 0.02, "{k_eta}");
        let (_, k_xi, k_mean, k_eta) = ou_coefficients(300.0, 0.3);
        let var = k_xi * k_xi + k_eta * k_eta;
        assert!(k_mean < 0.002 && (var / (2.0 * 0.3 / 300.0) - 1.0).abs() < 0.01);
        // Continuity across the series switch.
        let a = ou_coefficients(0.3 * 0.499, 0.3);
        let b = ou_coefficients(0.3 * 0.501, 0.3);
        assert!(
            (a.3 - b.3).abs() < 0.01 * b.3 && (a.1 - b.1).abs() < 0.01 * b.1,
            "{a:?} {b:?}"
        );
    }

    #[test]
    fn ou_table_gives_a_step_no_longer_than_asked_and_close_to_it() {
        let t = OuTable::new(0.6, 0.3);
        for dt in [0.6f32, 0.59, 0.3, 0.1234, 0.01, 0.0009, 1e-5] {
            let (d, ou) = t.at_most(dt);
            assert!(d <= dt && d > dt / 1.1, "{dt} -> {d}");
            assert_eq!(ou, OuStep::new(d, 0.3));
        }
        assert_eq!(t.at_most(5.0).0, 0.6);
    }
}
