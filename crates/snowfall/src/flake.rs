//! One snowflake's motion: m dv/dt = m g + D (u − v) + F_random, stepped with implicit drag.
//!
//! Linear drag D = m / τ with τ = v_T / g gives exactly the terminal speed v_T in still air
//! (literature.md §1.3). Dividing by m and treating the drag implicitly (backward Euler in v)
//! gives the update
//!
//! ```text
//! a'  = ρ a + σ √(1 − ρ²) ξ,   ρ = exp(−Δt / τ_f)          (Ornstein–Uhlenbeck flutter)
//! v'  = (v + Δt (g + u / τ + a')) / (1 + Δt / τ)
//! x'  = x + Δt v'
//! ```
//!
//! which is unconditionally stable: for any Δt the velocity relaxes towards u + g τ + a' τ
//! without overshoot, so a flake in still air settles at v_T and one in a uniform wind drifts
//! at the wind's speed, whatever the step. The OU update is exact for any Δt, so flutter has
//! the same statistics at large and small steps. Its sideways spread would not: a' held for
//! a step of Δt spreads a flake by Δt (1 + ρ)/(1 − ρ) σ²τ² per Δt, where the continuous
//! process spreads it by 2 τ_f σ²τ² (too much by 8 % at Δt = τ_f, 31 % at 2 τ_f). So the
//! velocity sees a' with the gain γ = √(2 τ_f (1 − ρ) / (Δt (1 + ρ))) (→ 1 as Δt → 0), and a
//! long step spreads flakes as the exact process does.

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

    /// Advances by `dt` in air velocity `u`; `xi` are three standard normal numbers.
    #[inline]
    pub fn step(&mut self, u: Vec3, ft: &FlakeType, dt: f32, xi: Vec3) {
        self.step_by(u, ft, &FlutterStep::new(ft, dt), xi);
    }

    /// [`Flake::step`] with the step's flutter coefficients worked out beforehand.
    #[inline]
    pub fn step_by(&mut self, u: Vec3, ft: &FlakeType, s: &FlutterStep, xi: Vec3) {
        let dt = s.dt;
        // Flutter: exact Ornstein–Uhlenbeck update.
        self.a = s.rho * self.a + ft.flutter_sigma * s.keep * xi;
        // Velocity: gravity, air drag (implicit) and the flutter, with the gain that keeps
        // the spread exact.
        let g = Vec3::new(0.0, -G, 0.0);
        let inv_tau = 1.0 / ft.tau;
        self.v = (self.v + dt * (g + u * inv_tau + s.gain * self.a)) / (1.0 + dt * inv_tau);
        self.x += dt * self.v;
    }
}

/// The flutter's coefficients for one step length: ρ = exp(−Δt / τ_f), √(1 − ρ²) and the
/// gain γ (see the module notes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlutterStep {
    /// Step, seconds.
    pub dt: f32,
    /// Correlation of the flutter over the step.
    pub rho: f32,
    /// √(1 − ρ²), the weight of the new randomness.
    pub keep: f32,
    /// Gain of the flutter on the velocity.
    pub gain: f32,
}

impl FlutterStep {
    /// The coefficients of a step of `dt` seconds for flakes of type `ft`.
    #[inline]
    pub fn new(ft: &FlakeType, dt: f32) -> Self {
        let rho = (-dt / ft.flutter_tau).exp();
        let gain = if rho < 1.0 {
            (2.0 * ft.flutter_tau * (1.0 - rho) / (dt * (1.0 + rho))).sqrt()
        } else {
            1.0
        };
        FlutterStep {
            dt,
            rho,
            keep: (1.0 - rho * rho).max(0.0).sqrt(),
            gain,
        }
    }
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
                    f.step(Vec3::ZERO, &ft, dt, Vec3::ZERO);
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
            f.step(u, &ft, 0.02, Vec3::ZERO);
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
            f.step(Vec3::ZERO, &ft, 0.02, normals3(rng.random(), rng.random()));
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
    fn sideways_spread_is_the_same_for_short_and_long_steps() {
        // Flakes fluttering in still air for 12 s: the spread of their x grows at the
        // continuous process's rate whatever the step (held flutter alone would spread them
        // 8 % more at Δt = τ_f and 31 % more at 2 τ_f).
        let ft = FlakeType::from_cloud(-14.0, 1.0);
        let spread = |dt: f32| -> f64 {
            let mut s2 = 0.0f64;
            let n = 3000;
            for p in 0..n {
                let mut rng = snowscape_core::rng::stream(3, "test", p);
                let a0 = ft.flutter_sigma * normals3(rng.random(), rng.random());
                let mut f = Flake::at_rest_in(Vec3::ZERO, Vec3::ZERO, &ft, a0);
                for _ in 0..(12.0 / dt).round() as usize {
                    f.step(Vec3::ZERO, &ft, dt, normals3(rng.random(), rng.random()));
                }
                s2 += (f.x.x as f64).powi(2) + (f.x.z as f64).powi(2);
            }
            s2 / (2 * n) as f64
        };
        let fine = spread(0.01);
        // Continuous OU: 2 σ²τ² τ_f per second (less the start, which the ends absorb).
        let sigma_tau = (ft.flutter_sigma * ft.tau) as f64;
        let exact = 2.0 * sigma_tau.powi(2) * ft.flutter_tau as f64 * 12.0;
        assert!((fine - exact).abs() < 0.1 * exact, "{fine} vs {exact}");
        for dt in [ft.flutter_tau, 2.0 * ft.flutter_tau] {
            let coarse = spread(dt);
            assert!(
                (coarse - fine).abs() < 0.07 * fine,
                "dt {dt}: {coarse} vs {fine}"
            );
        }
    }
}
